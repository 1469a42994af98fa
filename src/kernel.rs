//! The kernel table: one line per kernel, tying its shader
//! (`shaders/<name>.comp`) to its CPU twin (`src/cpu/<name>.rs`).
//!
//! With the `gpu` feature, each line is checked at compile time against what
//! `build.rs` reflected from the SPIR-V (number of bindings, element widths,
//! which are written, the status binding, the push-constant size), so a
//! shader and its Rust binding cannot drift apart: a mismatch is a build
//! error that names the shader file.

/// An element layout: how many scalars one element of a binding holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Elem {
    /// One scalar (an angle, a time).
    Real,
    /// A point or vector `x, y, z`.
    Vec3,
    /// A quaternion `x, y, z, w`.
    Quat,
    /// A 3×3 matrix, nine scalars in row-major order.
    Mat3,
}

impl Elem {
    /// Scalars per element.
    pub const fn width(self) -> usize {
        match self {
            Elem::Real => 1,
            Elem::Vec3 => 3,
            Elem::Quat => 4,
            Elem::Mat3 => 9,
        }
    }
}

/// The most inputs or outputs one kernel has.
pub const MAX_IO: usize = 4;

/// The layout of a table: a binding bound *whole* in every chunk (keyframe
/// times, keys, offsets), rather than split per element as inputs are.
/// Tables are bound after the status buffer, in table order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Column {
    /// Elements of a floating-point layout in the job's precision.
    Elem(Elem),
    /// `u32` indices (offsets into other tables).
    Index,
}

impl Column {
    /// Scalars per element.
    pub const fn width(self) -> usize {
        match self {
            Column::Elem(e) => e.width(),
            Column::Index => 1,
        }
    }
}

/// The data of one table argument, bound whole.
#[derive(Debug, Clone, Copy)]
pub enum Table<'a, R> {
    /// Scalars in the job's precision ([`Column::Elem`]).
    Real(&'a [R]),
    /// Indices ([`Column::Index`]).
    Index(&'a [u32]),
}

impl<R: bytemuck::Pod> Table<'_, R> {
    /// The table's bytes as the device sees them.
    pub fn bytes(&self) -> &[u8] {
        match self {
            Table::Real(d) => bytemuck::cast_slice(d),
            Table::Index(d) => bytemuck::cast_slice(d),
        }
    }

    /// The scalars, if this is a [`Table::Real`] table (else empty).
    pub fn reals(&self) -> &[R] {
        match self {
            Table::Real(d) => d,
            Table::Index(_) => &[],
        }
    }

    /// The indices, if this is a [`Table::Index`] table (else empty).
    pub fn indices(&self) -> &[u32] {
        match self {
            Table::Real(_) => &[],
            Table::Index(d) => d,
        }
    }
}

/// The CPU twin of a kernel with tables: as [`ElementFn`], plus the
/// element's index in the whole job (`index`) and every table whole.
pub type TableFn<R> = fn(
    flags: u32,
    index: usize,
    tables: &[Table<'_, R>],
    inputs: &[&[R]],
    outputs: &mut [&mut [R]],
) -> u32;

/// A CPU twin for one element: `flags` is the kernel-specific option word
/// (the shader's `pc.flags`), `inputs[k]` holds input k's element (`width`
/// scalars), `outputs[k]` receives output k's; returns the status bits.
/// Invalid elements' outputs are overwritten with NaN by the caller.
pub type ElementFn<R> = fn(flags: u32, inputs: &[&[R]], outputs: &mut [&mut [R]]) -> u32;

/// Everything the engine knows about a kernel.
#[derive(Debug, Clone, Copy)]
pub struct KernelSpec {
    /// The kernel's name: its shader's file stem and its twin's module.
    pub name: &'static str,
    /// Input layouts, in binding order.
    pub inputs: &'static [Elem],
    /// Output layouts, bound after the inputs; the status buffer comes last.
    pub outputs: &'static [Elem],
    /// The f32 CPU twin.
    pub twin_f32: ElementFn<f32>,
    /// The f64 CPU twin.
    pub twin_f64: ElementFn<f64>,
    /// Tables, bound whole after the status buffer (empty for most kernels).
    pub tables: &'static [Column],
    /// The twins of a kernel with tables (f32, f64); `twin_f32` and
    /// `twin_f64` are then placeholders that only flag the element invalid.
    pub table_twins: Option<(TableFn<f32>, TableFn<f64>)>,
}

#[cfg(feature = "gpu")]
mod reflected {
    /// One binding as the SPIR-V declares it.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct ReflectedBinding {
        pub width: u32,
        pub scalar: &'static str,
        pub writable: bool,
    }

    /// A kernel as `build.rs` compiled and reflected it.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct Reflected {
        pub file: &'static str,
        pub spirv_f32: &'static [u32],
        pub spirv_f64: &'static [u32],
        pub bindings: &'static [ReflectedBinding],
        pub workgroup_size: [u32; 3],
        pub push_constant_size: u32,
    }

    include!(concat!(env!("OUT_DIR"), "/kernels.rs"));

    /// Compile-time check of a table line against its shader; `ok` is false
    /// on any disagreement (the caller's `assert!` names the file).
    pub(crate) const fn matches(
        r: &Reflected,
        inputs: &[super::Elem],
        outputs: &[super::Elem],
        tables: &[super::Column],
    ) -> bool {
        let n = inputs.len() + outputs.len();
        if r.bindings.len() != n + 1 + tables.len() || r.push_constant_size != 16 {
            return false;
        }
        let mut k = 0;
        while k < n {
            let (elem, writable) = if k < inputs.len() {
                (inputs[k], false)
            } else {
                (outputs[k - inputs.len()], true)
            };
            let b = r.bindings[k];
            if b.width as usize != elem.width() || b.writable != writable {
                return false;
            }
            k += 1;
        }
        let s = r.bindings[n];
        let mut ok =
            s.width == 1 && s.writable && s.scalar.len() == 3 && s.scalar.as_bytes()[0] == b'u';
        let mut t = 0;
        while t < tables.len() {
            let b = r.bindings[n + 1 + t];
            let index = matches!(tables[t], super::Column::Index);
            ok = ok
                && b.width as usize == tables[t].width()
                && !b.writable
                && (b.scalar.as_bytes()[0] == b'u') == index;
            t += 1;
        }
        ok
    }
}
#[cfg(feature = "gpu")]
pub(crate) use reflected::Reflected;

/// `Index` or an [`Elem`] name, as a [`Column`].
macro_rules! column {
    (Index) => {
        Column::Index
    };
    ($e:ident) => {
        Column::Elem(Elem::$e)
    };
}

macro_rules! kernel_table {
    (
        tables {
            $( $(#[$tdoc:meta])* $tvariant:ident = $tname:ident ( $($tinput:ident),* )
                whole ( $($table:ident),* ) -> ( $($toutput:ident),* ); )*
        }
        $( $(#[$doc:meta])* $variant:ident = $name:ident ( $($input:ident),* ) -> ( $($output:ident),* ); )*
    ) => {
        /// Every kernel orient has, named after its shader file.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[non_exhaustive]
        pub enum Kernel {
            $( $(#[$tdoc])* $tvariant, )*
            $( $(#[$doc])* $variant, )*
        }

        impl Kernel {
            /// Every kernel whose bindings are all per element, in table
            /// order: what the demo, the benches and the generic tests
            /// iterate. Kernels with tables are in [`Kernel::WITH_TABLES`].
            pub const ALL: &'static [Kernel] = &[$(Kernel::$variant),*];

            /// The kernels that also bind tables whole (see [`Column`]);
            /// they run through [`Engine::run_tables`](crate::Engine::run_tables).
            pub const WITH_TABLES: &'static [Kernel] = &[$(Kernel::$tvariant),*];

            /// The kernel's table entry.
            pub const fn spec(self) -> &'static KernelSpec {
                match self {
                    $( Kernel::$tvariant => &KernelSpec {
                        name: stringify!($tname),
                        inputs: &[$(Elem::$tinput),*],
                        outputs: &[$(Elem::$toutput),*],
                        twin_f32: crate::cpu::needs_tables::<f32>,
                        twin_f64: crate::cpu::needs_tables::<f64>,
                        tables: &[$(column!($table)),*],
                        table_twins: Some((crate::cpu::$tname::f32::element, crate::cpu::$tname::f64::element)),
                    }, )*
                    $( Kernel::$variant => &KernelSpec {
                        name: stringify!($name),
                        inputs: &[$(Elem::$input),*],
                        outputs: &[$(Elem::$output),*],
                        twin_f32: crate::cpu::$name::f32::element,
                        twin_f64: crate::cpu::$name::f64::element,
                        tables: &[],
                        table_twins: None,
                    }, )*
                }
            }

            /// The shader file the kernel is compiled from, e.g.
            /// `shaders/rotate.comp`.
            #[cfg(feature = "gpu")]
            pub const fn shader_file(self) -> &'static str {
                self.reflected().file
            }

            /// The kernel's SPIR-V words (f64 variant if `f64`), as build.rs
            /// compiled and validated them.
            #[cfg(feature = "gpu")]
            pub const fn spirv(self, f64: bool) -> &'static [u32] {
                let r = self.reflected();
                if f64 { r.spirv_f64 } else { r.spirv_f32 }
            }

            /// The compiled and reflected shader behind the kernel.
            #[cfg(feature = "gpu")]
            pub(crate) const fn reflected(self) -> &'static Reflected {
                match self {
                    $( Kernel::$tvariant => &reflected::$tname, )*
                    $( Kernel::$variant => &reflected::$name, )*
                }
            }
        }

        #[cfg(feature = "gpu")]
        const _: () = {
            $( assert!(
                reflected::matches(&reflected::$tname, &[$(Elem::$tinput),*], &[$(Elem::$toutput),*],
                    &[$(column!($table)),*]),
                concat!("shaders/", stringify!($tname), ".comp does not match its line in src/kernel.rs \
                         (inputs, outputs, a uint status buffer, then the read-only tables; 16-byte push constants)")
            ); )*
            $( assert!(
                reflected::matches(&reflected::$name, &[$(Elem::$input),*], &[$(Elem::$output),*], &[]),
                concat!("shaders/", stringify!($name), ".comp does not match its line in src/kernel.rs \
                         (inputs, then outputs, then a uint status buffer; 16-byte push constants)")
            ); )*
            assert!(reflected::ALL.len() == [$(stringify!($tname),)* $(stringify!($name)),*].len(),
                "a shader in shaders/ has no line in the kernel table of src/kernel.rs");
        };
    };
}

kernel_table! {
    tables {
        /// Keyframe sampling: per sample a time; tables: key times, keys,
        /// key offsets (T+1), sample offsets (T+1). Flags: the method.
        Sample = sample(Real) whole (Real, Quat, Index, Index) -> (Quat);
        /// [`Kernel::Sample`] writing row-major matrices.
        SampleMatrix = sample_matrix(Real) whole (Real, Quat, Index, Index) -> (Mat3);
    }
    /// Interpolate `a` to `b` at `t` (flags: method, Euler sequence,
    /// orthonormalization; see `orient::interp`).
    Interpolate = interpolate(Quat, Quat, Real) -> (Quat);
    /// The rotation raised to `t` (angle scaled by t, as scipy's `__pow__`).
    Power = power(Quat, Real) -> (Quat);
    /// Rotate points by quaternions (one, or one per point): `q p q*`.
    Rotate = rotate(Vec3, Quat) -> (Vec3);
    /// Rigid transform `R(q) p + t`.
    RigidQuat = rigid_quat(Vec3, Quat, Vec3) -> (Vec3);
    /// Rigid transform `M p + t`, M row-major.
    RigidMatrix = rigid_matrix(Vec3, Mat3, Vec3) -> (Vec3);
    /// Compose `a * b` (b applied first).
    Compose = compose(Quat, Quat) -> (Quat);
    /// Invert (conjugate of the normalized quaternion).
    Invert = invert(Quat) -> (Quat);
    /// Normalize to unit length, sign kept.
    Normalize = normalize(Quat) -> (Quat);
    /// Quaternion to row-major rotation matrix.
    QuatToMatrix = quat_to_matrix(Quat) -> (Mat3);
    /// Rotation matrix to canonical quaternion (largest pivot).
    MatrixToQuat = matrix_to_quat(Mat3) -> (Quat);
    /// Rotation angle in [0, π].
    Magnitude = magnitude(Quat) -> (Real);
}

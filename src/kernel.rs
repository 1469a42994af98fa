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
    ) -> bool {
        let n = inputs.len() + outputs.len();
        if r.bindings.len() != n + 1 || r.push_constant_size != 16 {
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
        s.width == 1 && s.writable && s.scalar.len() == 3 && s.scalar.as_bytes()[0] == b'u'
    }
}
#[cfg(feature = "gpu")]
pub(crate) use reflected::Reflected;

macro_rules! kernel_table {
    ($( $(#[$doc:meta])* $variant:ident = $name:ident ( $($input:ident),* ) -> ( $($output:ident),* ); )*) => {
        /// Every kernel orient has, named after its shader file.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[non_exhaustive]
        pub enum Kernel {
            $( $(#[$doc])* $variant, )*
        }

        impl Kernel {
            /// Every kernel, in table order.
            pub const ALL: &'static [Kernel] = &[$(Kernel::$variant),*];

            /// The kernel's table entry.
            pub const fn spec(self) -> &'static KernelSpec {
                match self {
                    $( Kernel::$variant => &KernelSpec {
                        name: stringify!($name),
                        inputs: &[$(Elem::$input),*],
                        outputs: &[$(Elem::$output),*],
                        twin_f32: crate::cpu::$name::f32::element,
                        twin_f64: crate::cpu::$name::f64::element,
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
                    $( Kernel::$variant => &reflected::$name, )*
                }
            }
        }

        #[cfg(feature = "gpu")]
        const _: () = {
            $( assert!(
                reflected::matches(&reflected::$name, &[$(Elem::$input),*], &[$(Elem::$output),*]),
                concat!("shaders/", stringify!($name), ".comp does not match its line in src/kernel.rs \
                         (inputs, then outputs, then a uint status buffer; 16-byte push constants)")
            ); )*
            assert!(reflected::ALL.len() == [$(stringify!($name)),*].len(),
                "a shader in shaders/ has no line in the kernel table of src/kernel.rs");
        };
    };
}

kernel_table! {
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
    /// Convert rotation vectors or Euler angles to rotation vectors or Euler angles (flags: see [`crate::rep`]).
    ConvertVec3Vec3 = convert_vec3_vec3(Vec3) -> (Vec3);
    /// Convert rotation vectors or Euler angles to quaternions or axis-angle (flags: see [`crate::rep`]).
    ConvertVec3Quat = convert_vec3_quat(Vec3) -> (Quat);
    /// Convert rotation vectors or Euler angles to matrices (flags: see [`crate::rep`]).
    ConvertVec3Mat3 = convert_vec3_mat3(Vec3) -> (Mat3);
    /// Convert quaternions or axis-angle to rotation vectors or Euler angles (flags: see [`crate::rep`]).
    ConvertQuatVec3 = convert_quat_vec3(Quat) -> (Vec3);
    /// Convert quaternions or axis-angle to quaternions or axis-angle (flags: see [`crate::rep`]).
    ConvertQuatQuat = convert_quat_quat(Quat) -> (Quat);
    /// Convert quaternions or axis-angle to matrices (flags: see [`crate::rep`]).
    ConvertQuatMat3 = convert_quat_mat3(Quat) -> (Mat3);
    /// Convert matrices to rotation vectors or Euler angles (flags: see [`crate::rep`]).
    ConvertMat3Vec3 = convert_mat3_vec3(Mat3) -> (Vec3);
    /// Convert matrices to quaternions or axis-angle (flags: see [`crate::rep`]).
    ConvertMat3Quat = convert_mat3_quat(Mat3) -> (Quat);
    /// Convert matrices to matrices (flags: see [`crate::rep`]).
    ConvertMat3Mat3 = convert_mat3_mat3(Mat3) -> (Mat3);
    /// Angle in [0, π] of the rotation between a and b.
    Distance = distance(Quat, Quat) -> (Real);
}

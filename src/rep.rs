//! Rotation representations and the conversions between them.
//!
//! | [`Rep`] | element | meaning |
//! |---|---|---|
//! | `quat` | 4 | `x, y, z, w` unit quaternion (normalized on input) |
//! | `matrix` | 9 | row-major rotation matrix, `out = M v` |
//! | `rotvec` | 3 | axis × angle; any length in, length ≤ π out |
//! | `axis-angle` | 4 | unit axis `x, y, z`, then the angle in [0, π]; axis (1, 0, 0) at angle 0; at exactly π (the quaternion's w exactly 0) the axis whose first nonzero component is positive; an angle that only rounds to π keeps its axis's sign |
//! | `euler:SEQ` | 3 | three angles about the axes of `SEQ`, one of the 12 orders, lower case extrinsic, upper case intrinsic (scipy's naming) |
//!
//! Euler conventions as scipy's `Rotation.from_euler`: `XYZ`(a, b, c) =
//! Rx(a)·Ry(b)·Rz(c) (intrinsic: each turn about the already turned axes)
//! and `xyz`(a, b, c) = Rz(c)·Ry(b)·Rx(a) (extrinsic: fixed axes), so
//! `XYZ`(a, b, c) ≡ `zyx`(c, b, a). Output angles follow scipy's `as_euler`:
//! the first and third in [−π, π], the second in [−π/2, π/2] (Tait-Bryan,
//! three different axes) or [0, π] (proper Euler, first axis = third); at
//! gimbal lock the third angle is 0 and status bit
//! [`GIMBAL_LOCK`](crate::status::GIMBAL_LOCK) is set.
//!
//! Every direction runs as one kernel dispatch: the `convert_<in>_<out>`
//! kernels (one per pair of element widths) read the representation, turn
//! it into a unit quaternion and write the other, as the option word
//! [`convert_flags`] says. Quaternions are written canonical (w ≥ 0; at
//! w = 0 the first nonzero of x, y, z positive).
//!
//! Matrix input is made a rotation first ([`Orthonormalize`]): by default
//! the nearest rotation (the polar factor, as scipy's `from_matrix`), found
//! by Higham's scaled Newton iteration (quadratic convergence: one step for
//! an orthogonal matrix, at most ~10 for condition numbers up to 1e12).
//!
//! ```
//! use orient::{Backend, Engine};
//! use orient::rep::{ConvertOptions, EulerSeq, Rep};
//! let engine = Engine::new(Backend::Reference)?;
//! let zyx: EulerSeq = "zyx".parse()?;
//! let xyz_intrinsic: EulerSeq = "XYZ".parse()?;
//! let opts = ConvertOptions { degrees: true, ..Default::default() };
//! // XYZ(10, 20, 30) is zyx(30, 20, 10).
//! let mut out = [0.0f64; 3];
//! let st = engine.convert(Rep::Euler(xyz_intrinsic), Rep::Euler(zyx), &opts,
//!                         &[10.0, 20.0, 30.0], &mut out)?;
//! st.check()?;
//! assert!((out[0] - 30.0).abs() < 1e-12 && (out[2] - 10.0).abs() < 1e-12);
//! # Ok::<(), orient::Error>(())
//! ```

use crate::engine::ArgNames;
use crate::kernel::Elem;
use crate::status::Status;
use crate::{Engine, Error, Kernel, Real, Result};

/// The layout of the `convert_*` kernels' option word (`pc.flags`),
/// mirrored in `shaders/lib/rep.glsl`.
pub mod flags {
    /// Bits 0-4: the input's Euler sequence ([`EulerSeq::code`](super::EulerSeq::code)).
    pub const IN_SEQ_SHIFT: u32 = 0;
    /// Bits 5-9: the output's Euler sequence.
    pub const OUT_SEQ_SHIFT: u32 = 5;
    /// The input is Euler angles (3 wide) or axis-angle (4 wide) rather
    /// than a rotation vector or a quaternion.
    pub const IN_ALT: u32 = 1 << 10;
    /// The same for the output.
    pub const OUT_ALT: u32 = 1 << 11;
    /// Angles in and out are in degrees.
    pub const DEGREES: u32 = 1 << 12;
    /// Bits 13-14: how a matrix input is made a rotation.
    pub const ORTHO_SHIFT: u32 = 13;
    /// Nearest rotation (polar factor / SVD).
    pub const ORTHO_SVD: u32 = 0;
    /// The lecture's cross-product method, sign corrected.
    pub const ORTHO_CROSS: u32 = 1;
    /// As given.
    pub const ORTHO_NONE: u32 = 2;
}

const SEQUENCES: [&str; 12] = [
    "xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz",
];

/// One of the 24 Euler conventions: 12 axis orders, extrinsic or intrinsic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EulerSeq {
    index: u8,
    intrinsic: bool,
}

impl EulerSeq {
    /// Every convention: the 12 extrinsic orders, then the 12 intrinsic.
    pub fn all() -> impl Iterator<Item = EulerSeq> {
        (0..24u8).map(|k| EulerSeq {
            index: k % 12,
            intrinsic: k >= 12,
        })
    }

    /// Whether the axes move with the body (upper-case names).
    pub fn intrinsic(self) -> bool {
        self.intrinsic
    }

    /// Whether the first and third axes are the same (proper Euler angles,
    /// e.g. `zxz`) rather than three different axes (Tait-Bryan).
    pub fn proper(self) -> bool {
        self.index >= 6
    }

    /// The axes in order, 0 = x, 1 = y, 2 = z.
    pub fn axes(self) -> [usize; 3] {
        let s = SEQUENCES[self.index as usize].as_bytes();
        [0, 1, 2].map(|k| (s[k] - b'x') as usize)
    }

    /// The 5-bit code the kernels read: order index 0..11, bit 4 intrinsic.
    pub fn code(self) -> u32 {
        u32::from(self.index) | if self.intrinsic { 16 } else { 0 }
    }

    /// The name, e.g. `xyz` or `ZXZ`.
    pub fn name(self) -> String {
        let s = SEQUENCES[self.index as usize];
        if self.intrinsic {
            s.to_uppercase()
        } else {
            s.to_string()
        }
    }
}

impl std::str::FromStr for EulerSeq {
    type Err = Error;

    /// Parses `xyz` (extrinsic) or `XYZ` (intrinsic), any of the 12 orders.
    fn from_str(s: &str) -> Result<EulerSeq> {
        let bad = || {
            Error::Config(format!(
                "Euler sequence {s:?}: expected three of x, y, z with no axis twice in a row \
                 (e.g. xyz, zxz), lower case extrinsic or upper case intrinsic"
            ))
        };
        let lower = s.to_lowercase();
        let intrinsic = if s == lower {
            false
        } else if s == s.to_uppercase() {
            true
        } else {
            return Err(bad());
        };
        let index = SEQUENCES.iter().position(|&q| q == lower).ok_or_else(bad)?;
        Ok(EulerSeq {
            index: index as u8,
            intrinsic,
        })
    }
}

impl std::fmt::Display for EulerSeq {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

/// A way to write a rotation down (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Rep {
    /// Unit quaternion `x, y, z, w`.
    Quat,
    /// Row-major 3×3 rotation matrix.
    Matrix,
    /// Rotation vector: axis × angle.
    Rotvec,
    /// Unit axis and angle, `x, y, z, angle`.
    AxisAngle,
    /// Euler angles in the given convention.
    Euler(EulerSeq),
}

impl Rep {
    /// Parses `quat`, `matrix`, `rotvec`, `axis-angle` or `euler:SEQ`.
    pub fn parse(s: &str) -> Result<Rep> {
        Ok(match s {
            "quat" => Rep::Quat,
            "matrix" => Rep::Matrix,
            "rotvec" => Rep::Rotvec,
            "axis-angle" => Rep::AxisAngle,
            _ => match s.strip_prefix("euler:") {
                Some(seq) => Rep::Euler(seq.parse()?),
                None => {
                    return Err(Error::Config(format!(
                        "representation {s:?}: expected quat, matrix, rotvec, axis-angle or \
                         euler:SEQ (e.g. euler:xyz, euler:ZYX)"
                    )))
                }
            },
        })
    }

    /// The name [`Rep::parse`] takes.
    pub fn name(self) -> String {
        match self {
            Rep::Quat => "quat".into(),
            Rep::Matrix => "matrix".into(),
            Rep::Rotvec => "rotvec".into(),
            Rep::AxisAngle => "axis-angle".into(),
            Rep::Euler(s) => format!("euler:{s}"),
        }
    }

    /// The element layout (3, 4 or 9 scalars).
    pub fn elem(self) -> Elem {
        match self {
            Rep::Quat | Rep::AxisAngle => Elem::Quat,
            Rep::Matrix => Elem::Mat3,
            Rep::Rotvec | Rep::Euler(_) => Elem::Vec3,
        }
    }

    fn alt(self) -> bool {
        matches!(self, Rep::AxisAngle | Rep::Euler(_))
    }

    fn seq_code(self) -> u32 {
        match self {
            Rep::Euler(s) => s.code(),
            _ => 0,
        }
    }
}

/// How a matrix read as a rotation is made one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Orthonormalize {
    /// The nearest rotation in the Frobenius norm (the polar factor, which
    /// for det > 0 is the SVD projection U Vᵀ), as scipy's `from_matrix`.
    #[default]
    Svd,
    /// The lecture's method with its sign corrected, on the columns:
    /// a = a′/|a′|, b = (c′ × a′)/|c′ × a′|, c = a × b; status bit
    /// [`SINGULAR`](crate::status::SINGULAR) where it fails.
    Cross,
    /// As given (the largest-pivot quaternion of the raw matrix, normalized);
    /// bit [`NON_ORTHOGONAL`](crate::status::NON_ORTHOGONAL) still warns.
    None,
}

impl Orthonormalize {
    /// Parses `svd`, `cross` or `none`.
    pub fn parse(s: &str) -> Option<Orthonormalize> {
        match s {
            "svd" => Some(Orthonormalize::Svd),
            "cross" => Some(Orthonormalize::Cross),
            "none" => Some(Orthonormalize::None),
            _ => None,
        }
    }
}

/// Options of a conversion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ConvertOptions {
    /// Angles read and written in degrees (Euler angles, axis-angle's
    /// angle, a rotation vector's length).
    pub degrees: bool,
    /// How matrix input is made a rotation.
    pub orthonormalize: Orthonormalize,
}

/// The kernel that converts `from` to `to` in one dispatch.
pub fn convert_kernel(from: Rep, to: Rep) -> Kernel {
    match (from.elem(), to.elem()) {
        (Elem::Vec3, Elem::Vec3) => Kernel::ConvertVec3Vec3,
        (Elem::Vec3, Elem::Quat) => Kernel::ConvertVec3Quat,
        (Elem::Vec3, _) => Kernel::ConvertVec3Mat3,
        (Elem::Quat, Elem::Vec3) => Kernel::ConvertQuatVec3,
        (Elem::Quat, Elem::Quat) => Kernel::ConvertQuatQuat,
        (Elem::Quat, _) => Kernel::ConvertQuatMat3,
        (_, Elem::Vec3) => Kernel::ConvertMat3Vec3,
        (_, Elem::Quat) => Kernel::ConvertMat3Quat,
        _ => Kernel::ConvertMat3Mat3,
    }
}

/// The option word of [`convert_kernel`]`(from, to)` (layout in [`flags`]).
pub fn convert_flags(from: Rep, to: Rep, opts: &ConvertOptions) -> u32 {
    let mut f = (from.seq_code() << flags::IN_SEQ_SHIFT) | (to.seq_code() << flags::OUT_SEQ_SHIFT);
    if from.alt() {
        f |= flags::IN_ALT;
    }
    if to.alt() {
        f |= flags::OUT_ALT;
    }
    if opts.degrees {
        f |= flags::DEGREES;
    }
    let mode = match opts.orthonormalize {
        Orthonormalize::Svd => flags::ORTHO_SVD,
        Orthonormalize::Cross => flags::ORTHO_CROSS,
        Orthonormalize::None => flags::ORTHO_NONE,
    };
    f | (mode << flags::ORTHO_SHIFT)
}

impl Engine {
    /// Converts rotations from `from` to `to` in one kernel dispatch:
    /// `input` holds `n` elements of `from` back to back (or one, which
    /// gives one output), `out` exactly as many of `to`.
    pub fn convert<R: Real>(
        &self,
        from: Rep,
        to: Rep,
        opts: &ConvertOptions,
        input: &[R],
        out: &mut [R],
    ) -> Result<Status> {
        let kernel = convert_kernel(from, to);
        let flags = convert_flags(from, to, opts);
        let names = ArgNames::new(&["input"], &["out"]);
        self.run_typed(kernel, flags, &[input], &mut [out], names)
    }

    /// [`Engine::convert`] into a new `Vec`.
    pub fn convert_vec<R: Real>(
        &self,
        from: Rep,
        to: Rep,
        opts: &ConvertOptions,
        input: &[R],
    ) -> Result<(Vec<R>, Status)> {
        let (wi, wo) = (from.elem().width(), to.elem().width());
        if input.len() % wi != 0 {
            return Err(Error::Config(format!(
                "{} scalars are not a whole number of {}-scalar {} elements",
                input.len(),
                wi,
                from.name()
            )));
        }
        let mut out = vec![R::default(); input.len() / wi * wo];
        let st = self.convert(from, to, opts, input, &mut out)?;
        Ok((out, st))
    }
}

/// Makes a sequence of Euler angle triples (rows of `angles`, 3 scalars
/// each, in `seq`) continuous: each row becomes the equivalent triple
/// nearest the previous row, over both angle families and all multiples of
/// 2π (360 with `degrees`). Rows with a NaN are left as they are and do not
/// move the reference. The angles then leave `as_euler`'s ranges, as
/// animation data needs. An `angles` whose length is not a multiple of 3
/// is an [`Error::Config`], and nothing is changed.
pub fn unwrap_euler<R: Real>(angles: &mut [R], seq: EulerSeq, degrees: bool) -> crate::Result<()> {
    if angles.len() % 3 != 0 {
        return Err(crate::Error::Config(format!(
            "unwrap_euler: {} angles are not whole rows of 3",
            angles.len()
        )));
    }
    let (pi, tau) = if degrees {
        (180.0, 360.0)
    } else {
        (std::f64::consts::PI, std::f64::consts::TAU)
    };
    let near = |x: f64, r: f64| x - tau * ((x - r) / tau).round();
    let mut prev: Option<[f64; 3]> = None;
    for row in angles.chunks_exact_mut(3) {
        let a = [row[0].to_f64(), row[1].to_f64(), row[2].to_f64()];
        if a.iter().any(|x| !x.is_finite()) {
            continue;
        }
        let Some(p) = prev else {
            prev = Some(a);
            continue;
        };
        // The other family: (a + π, π − b, c + π) for Tait-Bryan orders,
        // (a + π, −b, c + π) for proper Euler orders.
        let b2 = if seq.proper() { -a[1] } else { pi - a[1] };
        let mut best = a;
        let mut best_d = f64::INFINITY;
        for cand in [a, [a[0] + pi, b2, a[2] + pi]] {
            let c = [
                near(cand[0], p[0]),
                near(cand[1], p[1]),
                near(cand[2], p[2]),
            ];
            let d = (0..3).map(|k| (c[k] - p[k]).powi(2)).sum::<f64>();
            if d < best_d {
                best_d = d;
                best = c;
            }
        }
        for k in 0..3 {
            row[k] = R::from_f64(best[k]);
        }
        prev = Some(best);
    }
    Ok(())
}

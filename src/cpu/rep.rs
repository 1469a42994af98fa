//! Twin of `shaders/lib/rep.glsl`: every representation to and from a unit
//! quaternion, operation for operation as the shader does it. The option
//! word's layout is [`crate::rep`]'s (`flags` of the `convert_*` kernels).

crate::cpu::twin! {
    use crate::status::{GIMBAL_LOCK, INVALID, NONFINITE, NON_UNIT, ZERO_NORM, ZERO_NORM2};
    use crate::rep::flags::{IN_ALT, OUT_ALT, DEGREES, ORTHO_SHIFT, ORTHO_SVD, ORTHO_CROSS};

    const PI: R = core::f64::consts::PI as R;
    const HALF_PI: R = core::f64::consts::FRAC_PI_2 as R;
    const SEQ_FIRST: u32 = 0xa50a50;
    const SEQ_SECOND: u32 = 0x489489;
    const SEQ_THIRD: u32 = 0xa50126;
    /// Gimbal-lock threshold on the middle angle (scipy's 1e-7 in f64).
    pub const GIMBAL_TOL: R = if <R as crate::Real>::IS_F64 { 1e-7 as R } else { 1e-6 as R };
    /// Angle below which the rotation-vector scale factors take their series.
    pub const SMALL_ANGLE: R = 1e-3;
    /// Radians per degree.
    pub const DEG: R = (core::f64::consts::PI / 180.0) as R;
    /// Degrees per radian.
    pub const RAD_TO_DEG: R = (180.0 / core::f64::consts::PI) as R;

    fn seq_axis(packed: u32, seq: u32) -> usize {
        ((packed >> (2 * (seq & 15).min(11))) & 3) as usize
    }

    /// The Hamilton product a b on `[x, y, z, w]` scalars: a.w b.v + b.w
    /// a.v + a.v × b.v, a.w b.w - a.v · b.v, summed left to right.
    #[inline(always)]
    fn qmul(a: [R; 4], b: [R; 4]) -> [R; 4] {
        let c = [a[1] * b[2] - b[1] * a[2], a[2] * b[0] - b[2] * a[0], a[0] * b[1] - b[0] * a[1]];
        let v: [R; 3] = std::array::from_fn(|k| (a[3] * b[k] + b[3] * a[k]) + c[k]);
        [v[0], v[1], v[2], a[3] * b[3] - (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])]
    }

    fn xyz(q: V4) -> V3 {
        V3::new(q.x, q.y, q.z)
    }

    /// The rotation by `angle` about coordinate axis `axis` (0-2), by
    /// selects (the same for every element of a job).
    #[inline(always)]
    fn elementary(axis: usize, angle: R) -> [R; 4] {
        let (s, c) = trig::sincos_poly(0.5 * angle);
        let on = |k: usize| if axis == k { s } else { 0.0 };
        [on(0), on(1), on(2), c]
    }

    /// An Euler sequence's axes as [`euler_quat`] takes them: the same for
    /// every element of a job.
    #[derive(Clone, Copy)]
    pub struct EulerInAxes {
        axes: [usize; 3],
        intrinsic: bool,
    }

    /// The axes of input sequence `seq` (`rep`'s encoding: bits 0-3 the
    /// order, bit 4 intrinsic).
    pub fn euler_in_axes(seq: u32) -> EulerInAxes {
        EulerInAxes {
            axes: [seq_axis(SEQ_FIRST, seq), seq_axis(SEQ_SECOND, seq), seq_axis(SEQ_THIRD, seq)],
            intrinsic: seq & 16 != 0,
        }
    }

    /// Euler angles `a`, `b`, `c` (radians) of sequence `ax` to a unit
    /// quaternion `[x, y, z, w]` (see `euler_to_quat` in rep.glsl): the
    /// product of the three elementary rotations, q_a q_b q_c intrinsic,
    /// q_c q_b q_a extrinsic. Without branches on the element, so the
    /// CPU's lane loop vectorizes this very function.
    #[inline(always)]
    pub fn euler_quat(ax: EulerInAxes, a: R, b: R, c: R) -> [R; 4] {
        let (qa, qb, qc) = (elementary(ax.axes[0], a), elementary(ax.axes[1], b), elementary(ax.axes[2], c));
        if ax.intrinsic { qmul(qmul(qa, qb), qc) } else { qmul(qc, qmul(qb, qa)) }
    }

    /// Euler angles to a quaternion (see `euler_to_quat` in rep.glsl).
    pub fn euler_to_quat(seq: u32, ang: V3) -> V4 {
        V4::from(euler_quat(euler_in_axes(seq), ang.x, ang.y, ang.z))
    }

    /// `x` in [-π, π] for an `x` in [-3π, 3π] (one turn added or taken).
    #[inline(always)]
    fn wrap_pi(x: R) -> R {
        if x < -PI {
            x + 2.0 * PI
        } else if x > PI {
            x - 2.0 * PI
        } else {
            x
        }
    }

    /// An Euler sequence's axes as [`euler_of`] takes them (see
    /// `quat_to_euler` in rep.glsl): the same for every element of a job.
    #[derive(Clone, Copy)]
    pub struct EulerAxes {
        /// Quaternion components (0-2 for x, y, z) read as q_i, q_j, q_k.
        pub i: usize,
        /// See `i`.
        pub j: usize,
        /// See `i`.
        pub k: usize,
        proper: bool,
        extrinsic: bool,
        sgn: R,
    }

    /// The axes of sequence `seq` (`rep`'s encoding: bits 0-3 the order,
    /// bit 4 intrinsic).
    pub fn euler_axes(seq: u32) -> EulerAxes {
        let extrinsic = seq & 16 == 0;
        let mut i = seq_axis(SEQ_FIRST, seq);
        let j = seq_axis(SEQ_SECOND, seq);
        let mut k = seq_axis(SEQ_THIRD, seq);
        if !extrinsic {
            std::mem::swap(&mut i, &mut k);
        }
        let proper = i == k;
        if proper {
            k = 3 - i - j;
        }
        let (ii, jj, kk) = (i as i32, j as i32, k as i32);
        let sgn = ((ii - jj) * (jj - kk) * (kk - ii) / 2) as R;
        EulerAxes { i, j, k, proper, extrinsic, sgn }
    }

    /// The Euler angles of a canonical unit quaternion whose components
    /// `ax.i`, `ax.j`, `ax.k` are `qi`, `qj`, `qk` and whose w is `w`,
    /// with the gimbal-lock bit: Bernardes and Viollet (2022), scipy's
    /// ranges and gimbal-lock rule. Every branch but the sequence's picks
    /// a value (no early exit), so the CPU's lane loop vectorizes this very
    /// function.
    #[inline(always)]
    pub fn euler_of(ax: EulerAxes, w: R, qi: R, qj: R, qk: R) -> ([R; 3], u32) {
        let qk = qk * ax.sgn;
        let (a, b, c, d) = if ax.proper {
            (w, qi, qj, qk)
        } else {
            (w - qj, qi + qk, qj + w, qk - qi)
        };
        let mut e1 = 2.0 * trig::atan2_poly((c * c + d * d).sqrt(), (a * a + b * b).sqrt());
        let lock = if e1.abs() <= GIMBAL_TOL {
            1
        } else if (e1 - PI).abs() <= GIMBAL_TOL {
            2
        } else {
            0
        };
        let hs = trig::atan2_poly(b, a);
        let hd = trig::atan2_poly(d, c);
        let (mut e0, mut e2);
        if lock == 0 {
            e0 = hs - hd;
            e2 = hs + hd;
        } else {
            let v = if lock == 1 { 2.0 * hs } else { 2.0 * hd };
            if ax.extrinsic {
                e0 = if lock == 1 { v } else { -v };
                e2 = 0.0;
            } else {
                e0 = 0.0;
                e2 = v;
            }
        }
        if !ax.proper {
            e2 *= ax.sgn;
            e1 -= HALF_PI;
        }
        if !ax.extrinsic {
            std::mem::swap(&mut e0, &mut e2);
        }
        let st = if lock != 0 { GIMBAL_LOCK } else { 0 };
        ([wrap_pi(e0), e1, wrap_pi(e2)], st)
    }

    /// A unit quaternion to Euler angles, Bernardes and Viollet (2022), with
    /// scipy's ranges and gimbal-lock rule (see `quat_to_euler` in rep.glsl).
    pub fn quat_to_euler(seq: u32, q: V4) -> (V3, u32) {
        let ax = euler_axes(seq);
        let (e, st) = euler_of(ax, q.w, q[ax.i], q[ax.j], q[ax.k]);
        (V3::from(e), st)
    }

    /// A rotation vector (any length) to a unit quaternion.
    pub fn rotvec_to_quat(r: V3) -> V4 {
        V4::from(rotvec_quat(r.x, r.y, r.z))
    }

    /// [`rotvec_to_quat`] on the components x, y, z, as scalars (the CPU's
    /// lane loop vectorizes this very function).
    #[inline(always)]
    pub fn rotvec_quat(x: R, y: R, z: R) -> [R; 4] {
        let t2 = x * x + y * y + z * z;
        let t = t2.sqrt();
        let (s, c) = trig::sincos_poly(0.5 * t);
        let k = if t < SMALL_ANGLE { 0.5 - t2 / 48.0 + t2 * t2 / 3840.0 } else { s / t };
        [k * x, k * y, k * z, c]
    }

    /// A unit-length (or any nonzero) axis x, y, z and an angle in radians
    /// to a unit quaternion, with |axis|²: the axis is divided by its
    /// length (see `rep_to_quat` in rep.glsl; the caller deals with a zero
    /// or non-finite axis). The CPU's lane loop vectorizes this very
    /// function.
    #[inline(always)]
    pub fn axis_angle_quat(x: R, y: R, z: R, angle: R) -> ([R; 4], R) {
        let n2 = x * x + y * y + z * z;
        let (s, c) = trig::sincos_poly(0.5 * angle);
        let k = s / n2.sqrt();
        ([x * k, y * k, z * k, c], n2)
    }

    /// A canonical unit quaternion x, y, z, w to its unit axis (x for the
    /// identity) and its angle in [0, π], unscaled (the CPU's lane loop
    /// vectorizes this very function).
    #[inline(always)]
    pub fn axis_angle_of(x: R, y: R, z: R, w: R) -> [R; 4] {
        // |v| summed as glam's Vec3 length, the angle as quat_angle.
        let n = (x * x + y * y + z * z).sqrt();
        let angle = 2.0 * trig::atan2_poly(n, w);
        let pos = n > 0.0;
        let d = if pos { n } else { 1.0 };
        [if pos { x / d } else { 1.0 }, if pos { y / d } else { 0.0 }, if pos { z / d } else { 0.0 }, angle]
    }

    /// The rotation angle in [0, π] of a canonical unit quaternion.
    pub fn quat_angle(q: V4) -> R {
        2.0 * trig::atan2_poly(xyz(q).length(), q.w)
    }

    /// A canonical unit quaternion to its rotation vector, |r| ≤ π.
    pub fn quat_to_rotvec(q: V4) -> V3 {
        V3::from(rotvec_of(q.x, q.y, q.z, q.w))
    }

    /// [`quat_to_rotvec`] on the components x, y, z, w, as scalars (the
    /// CPU's lane loop vectorizes this very function).
    #[inline(always)]
    pub fn rotvec_of(x: R, y: R, z: R, w: R) -> [R; 3] {
        // |v| summed as glam's Vec3 length, the angle as quat_angle.
        let len = (x * x + y * y + z * z).sqrt();
        let angle = 2.0 * trig::atan2_poly(len, w);
        let a2 = angle * angle;
        let k = if angle < SMALL_ANGLE {
            2.0 + a2 / 12.0 + 7.0 * a2 * a2 / 2880.0
        } else {
            angle / len
        };
        [k * x, k * y, k * z]
    }

    fn rows_flat(r: &[V3; 3]) -> [R; 9] {
        [r[0].x, r[0].y, r[0].z, r[1].x, r[1].y, r[1].z, r[2].x, r[2].y, r[2].z]
    }

    /// Any representation (its width is `e.len()`: 3, 4 or 9) to a unit
    /// quaternion, with the status bits (see `rep_to_quat` in rep.glsl).
    pub fn rep_to_quat(flags: u32, e: &[R]) -> (V4, u32) {
        let nan = V4::splat(R::NAN);
        let alt = flags & IN_ALT != 0;
        let scale = if flags & DEGREES != 0 { DEG } else { 1.0 };
        match e.len() {
            3 => {
                let v = load3(e);
                if !v.is_finite() {
                    return (nan, NONFINITE);
                }
                let q = if alt { euler_to_quat(flags & 31, scale * v) } else { rotvec_to_quat(scale * v) };
                (q, 0)
            }
            4 if !alt => {
                let (q, st) = quat_check(load4(e));
                (V4::from(q.to_array()), st)
            }
            4 => {
                let axis = load3(e);
                if !axis.is_finite() || !e[3].is_finite() {
                    return (nan, NONFINITE);
                }
                let n2 = axis.dot(axis);
                let angle = scale * e[3];
                if n2 < ZERO_NORM2 as R {
                    if angle != 0.0 {
                        return (nan, ZERO_NORM);
                    }
                    return (V4::new(0.0, 0.0, 0.0, 1.0), 0);
                }
                let st = if (n2 - 1.0).abs() > UNIT_TOL_R { NON_UNIT } else { 0 };
                (V4::from(axis_angle_quat(axis.x, axis.y, axis.z, angle).0), st)
            }
            _ => {
                let mut st = matrix_check(mat3_from_rows(e));
                if st & INVALID != 0 {
                    return (nan, st);
                }
                let mut r = [load3(&e[0..3]), load3(&e[3..6]), load3(&e[6..9])];
                let mode = (flags >> ORTHO_SHIFT) & 3;
                if mode == ORTHO_SVD {
                    polar_rows(&mut r);
                } else if mode == ORTHO_CROSS {
                    st |= cross_rows(&mut r);
                }
                if st & INVALID != 0 {
                    return (nan, st);
                }
                let q = shepperd(&rows_flat(&r));
                (V4::from(q.to_array()), st)
            }
        }
    }

    /// A unit quaternion to the representation of width `o.len()`, written
    /// into `o`; returns status bits (gimbal lock).
    pub fn quat_to_rep(flags: u32, q: V4, o: &mut [R]) -> u32 {
        let alt = flags & OUT_ALT != 0;
        let scale = if flags & DEGREES != 0 { RAD_TO_DEG } else { 1.0 };
        let q = V4::from(canonical(Q::from_vec4(q)).to_array());
        match o.len() {
            3 => {
                if alt {
                    let (e, st) = quat_to_euler((flags >> 5) & 31, q);
                    store(o, &(scale * e).to_array());
                    st
                } else {
                    store(o, &(scale * quat_to_rotvec(q)).to_array());
                    0
                }
            }
            4 if !alt => {
                store(o, &q.to_array());
                0
            }
            4 => {
                let [x, y, z, angle] = axis_angle_of(q.x, q.y, q.z, q.w);
                store(o, &[x, y, z, scale * angle]);
                0
            }
            _ => {
                mat3_to_rows(M3::from_quat(Q::from_vec4(q)), o);
                0
            }
        }
    }

    /// One `convert_*` element: `input` to `output`, widths from the slices.
    pub fn convert(flags: u32, input: &[R], output: &mut [R]) -> u32 {
        let (q, st) = rep_to_quat(flags, input);
        let out_st = quat_to_rep(flags, q, output);
        if st & INVALID != 0 { st } else { st | out_st }
    }
}

/// Instantiates a `convert_*` kernel's twin: both precisions call
/// [`convert`](f32::convert) with the kernel's input and output element.
macro_rules! convert_twin {
    ($doc:literal) => {
        #[doc = $doc]
        pub mod f32 {
            /// One element: `i[0]` converted into `o[0]` as `flags` says.
            pub fn element(flags: u32, i: &[&[f32]], o: &mut [&mut [f32]]) -> u32 {
                crate::cpu::rep::f32::convert(flags, i[0], o[0])
            }
        }
        #[doc = $doc]
        pub mod f64 {
            /// One element: `i[0]` converted into `o[0]` as `flags` says.
            pub fn element(flags: u32, i: &[&[f64]], o: &mut [&mut [f64]]) -> u32 {
                crate::cpu::rep::f64::convert(flags, i[0], o[0])
            }
        }
    };
}
pub(crate) use convert_twin;

//! Checks and conversions shared by the twins, mirroring
//! `shaders/lib/{common,quat,matrix}.glsl` (same formulas, same thresholds).

crate::cpu::twin! { @base
    use crate::status::*;

    /// Non-unit threshold for this precision.
    pub const UNIT_TOL_R: R = if <R as crate::Real>::IS_F64 { UNIT_TOL.1 as R } else { UNIT_TOL.0 as R };
    /// Non-orthogonality threshold for this precision.
    pub const ORTHO_TOL_R: R = if <R as crate::Real>::IS_F64 { ORTHO_TOL.1 as R } else { ORTHO_TOL.0 as R };

    /// A point from three scalars.
    pub fn load3(s: &[R]) -> V3 {
        V3::new(s[0], s[1], s[2])
    }

    /// A quaternion from four scalars stored x, y, z, w (not normalized).
    pub fn load4(s: &[R]) -> V4 {
        V4::new(s[0], s[1], s[2], s[3])
    }

    /// Writes a vector's components.
    pub fn store(out: &mut [R], v: &[R]) {
        out.copy_from_slice(v);
    }

    /// Checks a quaternion read as a rotation (see `quat_check` in
    /// quat.glsl) and returns its normalized form with the status bits.
    pub fn quat_check(q: V4) -> (Q, u32) {
        if !q.is_finite() {
            return (Q::from_vec4(V4::splat(R::NAN)), NONFINITE);
        }
        let n2 = q.dot(q);
        if n2 < ZERO_NORM2 as R {
            return (Q::from_vec4(V4::splat(R::NAN)), ZERO_NORM);
        }
        if (n2 - 1.0).abs() > UNIT_TOL_R {
            (Q::from_vec4(q / n2.sqrt()), NON_UNIT)
        } else {
            (Q::from_vec4(q), 0)
        }
    }

    /// Canonical sign: w > 0, or at w = 0 the first nonzero of x, y, z positive.
    pub fn canonical(q: Q) -> Q {
        let flip = q.w < 0.0
            || (q.w == 0.0 && (q.x < 0.0 || (q.x == 0.0 && (q.y < 0.0 || (q.y == 0.0 && q.z < 0.0)))));
        if flip { -q } else { q }
    }

    /// The one place a row-major `[R; 9]` becomes a glam (column-major) matrix.
    pub fn mat3_from_rows(s: &[R]) -> M3 {
        M3::from_cols_array(&[s[0], s[3], s[6], s[1], s[4], s[7], s[2], s[5], s[8]])
    }

    /// The one place a glam matrix becomes row-major scalars.
    pub fn mat3_to_rows(m: M3, out: &mut [R]) {
        out.copy_from_slice(&m.transpose().to_cols_array());
    }

    /// Checks a matrix read as a rotation (see `matrix_check` in matrix.glsl).
    pub fn matrix_check(m: M3) -> u32 {
        if !m.is_finite() {
            return NONFINITE;
        }
        let det = m.determinant();
        if det.abs() < SINGULAR_TOL as R {
            return SINGULAR;
        }
        if det < 0.0 {
            return REFLECTION;
        }
        let e = (m * m.transpose() - M3::IDENTITY).abs().to_cols_array().into_iter().fold(0.0, R::max);
        if e > ORTHO_TOL_R { NON_ORTHOGONAL } else { 0 }
    }
}

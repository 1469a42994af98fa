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
        if !n2.is_finite() {
            // |q|² overflowed: normalize q scaled by its largest component.
            let s = q / q.abs().max_element();
            return (Q::from_vec4(s / s.dot(s).sqrt()), NON_UNIT);
        }
        if (n2 - 1.0).abs() > UNIT_TOL_R {
            (Q::from_vec4(q / n2.sqrt()), NON_UNIT)
        } else {
            (Q::from_vec4(q), 0)
        }
    }

    /// Canonical sign: w > 0, or at w = 0 the first nonzero of x, y, z positive.
    pub fn canonical(q: Q) -> Q {
        if flips(q.x, q.y, q.z, q.w) { -q } else { q }
    }

    /// Whether [`canonical`] negates the quaternion x, y, z, w (bitwise
    /// operators, not short-circuits, so that a lane loop vectorizes it).
    #[inline(always)]
    pub fn flips(x: R, y: R, z: R, w: R) -> bool {
        (w < 0.0) | ((w == 0.0) & ((x < 0.0) | ((x == 0.0) & ((y < 0.0) | ((y == 0.0) & (z < 0.0))))))
    }

    /// The one place a row-major `[R; 9]` becomes a glam (column-major) matrix.
    pub fn mat3_from_rows(s: &[R]) -> M3 {
        M3::from_cols_array(&[s[0], s[3], s[6], s[1], s[4], s[7], s[2], s[5], s[8]])
    }

    /// The one place a glam matrix becomes row-major scalars.
    pub fn mat3_to_rows(m: M3, out: &mut [R]) {
        out.copy_from_slice(&m.transpose().to_cols_array());
    }

    /// `a b - c d` to within about two roundings of the result, also where
    /// the two products cancel: the rounding error of `c d`, recovered
    /// exactly by a fused multiply-add, is added back (W. Kahan's method;
    /// C.-P. Jeannerod, N. Louvet, J.-M. Muller, "Further analysis of
    /// Kahan's algorithm for the accurate computation of 2x2
    /// determinants", Math. Comp. 82, 2013). The shaders' twin,
    /// `diff_of_products` in matrix.glsl, gets the same accuracy from
    /// Dekker's two-product in plain arithmetic, as Vulkan does not
    /// promise a fused fma.
    #[inline(always)]
    pub fn diff_of_products(a: R, b: R, c: R, d: R) -> R {
        let w = d * c;
        let e = (-d).mul_add(c, w);
        let f = a.mul_add(b, -w);
        let r = f + e;
        // A product that overflows: the plain expression, as the shaders.
        if r.is_finite() { r } else { a * b - w }
    }

    /// `x × y`, each component by [`diff_of_products`].
    #[inline(always)]
    pub fn cross_accurate(x: [R; 3], y: [R; 3]) -> [R; 3] {
        [
            diff_of_products(x[1], y[2], y[1], x[2]),
            diff_of_products(x[2], y[0], y[2], x[0]),
            diff_of_products(x[0], y[1], y[0], x[1]),
        ]
    }

    /// The determinant of the matrix with rows `r`, `r0 · (r1 × r2)` with
    /// the cofactors by [`cross_accurate`]: its relative error stays near
    /// the unit roundoff times the condition number, where plain
    /// arithmetic's grows with the largest singular value squared over
    /// the two others' product and gave the wrong sign to well-defined
    /// rotations of condition 1e12 (f64) and 1e6 (f32). See `det_rows` in
    /// matrix.glsl.
    #[inline(always)]
    pub fn det_rows(r: [[R; 3]; 3]) -> R {
        let c = cross_accurate(r[1], r[2]);
        r[0][0] * c[0] + r[0][1] * c[1] + r[0][2] * c[2]
    }

    /// The plain determinant `r0 · (r1 × r2)` of the rows `r`, with a
    /// bound on its rounding error: 16 unit roundoffs times the permanent
    /// (the same sum with every product's absolute value), above Shewchuk's
    /// (7 + 56ε)ε for this expression ("Adaptive Precision Floating-Point
    /// Arithmetic and Fast Robust Geometric Predicates", 1997, orient3d's
    /// first bound), plus 4 times the smallest normal number per unit of
    /// |r0|'s entries (and one), for products that underflow (or are
    /// flushed to zero on a GPU). See `det_checked` in matrix.glsl.
    #[inline(always)]
    pub fn det_plain(r: [[R; 3]; 3]) -> (R, R) {
        let [a, b, c] = r;
        let p = [[b[1] * c[2], b[2] * c[1]], [b[2] * c[0], b[0] * c[2]], [b[0] * c[1], b[1] * c[0]]];
        let det = a[0] * (p[0][0] - p[0][1]) + a[1] * (p[1][0] - p[1][1]) + a[2] * (p[2][0] - p[2][1]);
        let perm = a[0].abs() * (p[0][0].abs() + p[0][1].abs())
            + a[1].abs() * (p[1][0].abs() + p[1][1].abs())
            + a[2].abs() * (p[2][0].abs() + p[2][1].abs());
        let tiny = 4.0 * R::MIN_POSITIVE * (a[0].abs() + a[1].abs() + a[2].abs() + 1.0);
        (det, 8.0 * R::EPSILON * perm + tiny)
    }

    /// The determinant [`matrix_check`] decides on: the plain one where its
    /// rounding cannot change a decision (|det| above SINGULAR_TOL by more
    /// than the error bound, so its sign is right too), else the accurate
    /// [`det_rows`], which a well-conditioned rotation never needs.
    #[inline(always)]
    pub fn det_checked(r: [[R; 3]; 3]) -> R {
        let (det, bound) = det_plain(r);
        // Written so that NaN takes the accurate path, as before.
        if det.abs() - bound > SINGULAR_TOL as R { det } else { det_rows(r) }
    }

    /// Checks a matrix read as a rotation (see `matrix_check` in matrix.glsl).
    pub fn matrix_check(m: M3) -> u32 {
        if !m.is_finite() {
            return NONFINITE;
        }
        let t = m.transpose();
        let det = det_checked([t.x_axis.to_array(), t.y_axis.to_array(), t.z_axis.to_array()]);
        if det.abs() < SINGULAR_TOL as R {
            return SINGULAR;
        }
        if det < 0.0 {
            return REFLECTION;
        }
        let e = (m * m.transpose() - M3::IDENTITY).abs().to_cols_array().into_iter().fold(0.0, R::max);
        if e > ORTHO_TOL_R { NON_ORTHOGONAL } else { 0 }
    }

    /// Shepperd's largest-pivot method on a row-major matrix, normalized;
    /// see `matrix_to_quat` in shaders/lib/matrix.glsl. Shared by every
    /// twin that turns a matrix into a quaternion.
    pub fn shepperd(m: &[R]) -> Q {
        let [m00, m01, m02, m10, m11, m12, m20, m21, m22] = [m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]];
        let tr = m00 + m11 + m22;
        let q = if tr >= m00 && tr >= m11 && tr >= m22 {
            V4::new(m21 - m12, m02 - m20, m10 - m01, 1.0 + tr)
        } else if m00 >= m11 && m00 >= m22 {
            V4::new(1.0 + m00 - m11 - m22, m01 + m10, m02 + m20, m21 - m12)
        } else if m11 >= m22 {
            V4::new(m01 + m10, 1.0 + m11 - m00 - m22, m12 + m21, m02 - m20)
        } else {
            V4::new(m02 + m20, m12 + m21, 1.0 + m22 - m00 - m11, m10 - m01)
        };
        Q::from_vec4(q / q.dot(q).sqrt())
    }


    /// Polar iteration stops when a step changes the matrix by less than
    /// this (squared Frobenius norm); see matrix.glsl.
    pub const POLAR_TOL2: R = if <R as crate::Real>::IS_F64 { 1e-16 as R } else { 1e-8 as R };

    /// The polar factor (nearest rotation) of a matrix with det > 0, by
    /// Higham's scaled Newton iteration (see `polar_rows` in matrix.glsl):
    /// [`polar_step`] until a step changes the rows by less than
    /// [`POLAR_TOL2`], at most 20 steps.
    pub fn polar_rows(r: &mut [V3; 3]) {
        let mut a = r.map(|v| v.to_array());
        for _ in 0..20 {
            let (n, delta) = polar_step(a);
            a = n;
            if delta < POLAR_TOL2 {
                break;
            }
        }
        *r = a.map(V3::from);
    }

    /// One step of [`polar_rows`] on the rows `r`: (g r + h cof(r)) / 2,
    /// scaled by g = (|cof r| / |r| / |det r|)^½ and h = 1 / (g det r), with
    /// the step's squared change (Frobenius). The cofactors, and so the
    /// determinant, are those of [`det_rows`]. On scalars, without
    /// branches, so the CPU's lane loop runs this very function.
    #[inline(always)]
    pub fn polar_step(r: [[R; 3]; 3]) -> ([[R; 3]; 3], R) {
        let dot = |a: [R; 3], b: [R; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let c = [cross_accurate(r[1], r[2]), cross_accurate(r[2], r[0]), cross_accurate(r[0], r[1])];
        let det = dot(r[0], c[0]);
        let nx = dot(r[0], r[0]) + dot(r[1], r[1]) + dot(r[2], r[2]);
        let nc = dot(c[0], c[0]) + dot(c[1], c[1]) + dot(c[2], c[2]);
        let g = ((nc / nx).sqrt() / det.abs()).sqrt();
        let h = 1.0 / (g * det);
        let n: [[R; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|k| 0.5 * (g * r[i][k] + h * c[i][k])));
        let d: [[R; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|k| n[i][k] - r[i][k]));
        (n, dot(d[0], d[0]) + dot(d[1], d[1]) + dot(d[2], d[2]))
    }

    /// The lecture's cross-product re-orthonormalization with the sign
    /// corrected (see `cross_rows` in matrix.glsl); `SINGULAR` where it fails.
    pub fn cross_rows(r: &mut [V3; 3]) -> u32 {
        let ca = V3::new(r[0].x, r[1].x, r[2].x);
        let cc = V3::new(r[0].z, r[1].z, r[2].z);
        let cb = cc.cross(ca);
        let (na, nb) = (ca.dot(ca), cb.dot(cb));
        let tol = SINGULAR_TOL as R;
        if na < ZERO_NORM2 as R || nb <= tol * tol * na * cc.dot(cc) {
            return SINGULAR;
        }
        let a = ca * (1.0 / na.sqrt());
        let b = cb * (1.0 / nb.sqrt());
        let c = a.cross(b);
        *r = [V3::new(a.x, b.x, c.x), V3::new(a.y, b.y, c.y), V3::new(a.z, b.z, c.z)];
        0
    }

}

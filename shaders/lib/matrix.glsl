// Rotation-matrix helpers. Matrices arrive as nine scalars in row-major
// order and act on column vectors (out = M v); they are kept as three row
// vectors here, never as a GLSL mat3 (column-major, padded in std430).
#ifndef ORIENT_MATRIX_GLSL
#define ORIENT_MATRIX_GLSL
#include "common.glsl"

#define LOAD_ROWS(BUF, J, R0, R1, R2) \
    R0 = VEC3(BUF[J].v[0], BUF[J].v[1], BUF[J].v[2]); \
    R1 = VEC3(BUF[J].v[3], BUF[J].v[4], BUF[J].v[5]); \
    R2 = VEC3(BUF[J].v[6], BUF[J].v[7], BUF[J].v[8]);

#define STORE_ROWS(BUF, J, R0, R1, R2) { \
    BUF[J].v[0] = R0.x; BUF[J].v[1] = R0.y; BUF[J].v[2] = R0.z; \
    BUF[J].v[3] = R1.x; BUF[J].v[4] = R1.y; BUF[J].v[5] = R1.z; \
    BUF[J].v[6] = R2.x; BUF[J].v[7] = R2.y; BUF[J].v[8] = R2.z; }

// Veltkamp's splitting constant 2^s + 1, s = half the significand's bits
// rounded up: a = hi + lo exactly, each half short enough that the
// product of two halves is exact.
#ifdef ORIENT_F64
const REAL SPLITTER = REAL(134217729.0);
#else
const REAL SPLITTER = REAL(4097.0);
#endif

// a*b - c*d to within about two roundings of the result, also where the
// products cancel. Each product is split exactly into its rounded value and
// its rounding error (Dekker's two-product, T. J. Dekker, "A floating-point
// technique for extending the available precision", Numer. Math. 18, 1971;
// plain multiplies and adds, `precise` so that none is contracted or
// reordered: Vulkan does not promise a fused fma, and lavapipe's is not).
// The rounded values are within a factor of two of each other where they
// cancel, so their difference is exact (Sterbenz) and the errors' difference
// is added back. Where a split overflows (entries near the range's top),
// the plain expression. The CPU twin, common::diff_of_products, gets the
// same accuracy from its fused fma.
REAL diff_of_products(REAL a, REAL b, REAL c, REAL d) {
    precise REAL ta = SPLITTER * a, tb = SPLITTER * b, tc = SPLITTER * c, td = SPLITTER * d;
    precise REAL ah = ta - (ta - a), bh = tb - (tb - b), ch = tc - (tc - c), dh = td - (td - d);
    precise REAL al = a - ah, bl = b - bh, cl = c - ch, dl = d - dh;
    precise REAL p = a * b, q = c * d;
    precise REAL ep = ((ah * bh - p) + ah * bl + al * bh) + al * bl;
    precise REAL eq = ((ch * dh - q) + ch * dl + cl * dh) + cl * dl;
    precise REAL r = (p - q) + (ep - eq);
    return nonfinite(r) ? p - q : r;
}

// x cross y, each component by diff_of_products.
VEC3 cross_accurate(VEC3 x, VEC3 y) {
    return VEC3(diff_of_products(x.y, y.z, y.y, x.z),
                diff_of_products(x.z, y.x, y.z, x.x),
                diff_of_products(x.x, y.y, y.x, x.y));
}

// The determinant r0 . (r1 x r2) with accurate cofactors: its relative
// error stays near the unit roundoff times the condition number, where
// plain arithmetic gave the wrong sign to rotations of condition 1e12
// (f64) and 1e6 (f32). The CPU twin is common::det_rows.
REAL det_rows(VEC3 r0, VEC3 r1, VEC3 r2) {
    return dot(r0, cross_accurate(r1, r2));
}

// 16 unit roundoffs: the plain determinant's error is below this times
// its permanent (Shewchuk's bound for orient3d is (7 + 56 eps) eps; J. R.
// Shewchuk, "Adaptive Precision Floating-Point Arithmetic and Fast Robust
// Geometric Predicates", 1997), plus DET_TINY (4 times the smallest normal
// number) per unit of |r0|'s entries and one, for products that underflow
// or are flushed to zero. The CPU twin is common::det_plain.
#ifdef ORIENT_F64
const REAL DET_ERR = REAL(1.7763568394002505e-15);
const REAL DET_TINY = 8.900295434028806e-308lf;
#else
const REAL DET_ERR = REAL(9.5367431640625e-07);
const REAL DET_TINY = REAL(4.70197740328915e-38);
#endif

// The determinant matrix_check decides on: the plain r0 . (r1 x r2) where
// its rounding cannot change a decision (|det| above SINGULAR_TOL by more
// than its error bound, so its sign is right too), else det_rows, which a
// well-conditioned rotation never needs: in the usual case no lane takes
// the branch, and lavapipe skips it. The CPU twin is common::det_checked.
//
// `e` is matrix_check's orthogonality error. Where it is within ORTHO_TOL
// and the plain |det| above 1/2 (a rotation: the usual case), the bound is
// not computed, since the test passes for sure: rows of squared length
// within ORTHO_TOL of 1 are at most 1.00005 long, so each of |pa| + |pb|'s
// components is at most |r1| |r2| (Cauchy-Schwarz on two of their
// components), dot(|r0|, |pa| + |pb|) at most sqrt(3) 1.00005^3 < 1.74, and
// the bound below 1.7e-6 in f32 (2e-15 in f64), far from 1/2 -
// SINGULAR_TOL. The decision, and the twin's, are the same either way.
REAL det_checked(VEC3 r0, VEC3 r1, VEC3 r2, REAL e) {
    VEC3 pa = r1.yzx * r2.zxy, pb = r1.zxy * r2.yzx;
    REAL det = dot(r0, pa - pb);
    // Written so that NaN takes the accurate path.
    if (!(e <= ORTHO_TOL && abs(det) > REAL(0.5))) {
        REAL bound = DET_ERR * dot(abs(r0), abs(pa) + abs(pb))
            + DET_TINY * (abs(r0.x) + abs(r0.y) + abs(r0.z) + REAL(1));
        if (!(abs(det) - bound > SINGULAR_TOL)) det = det_rows(r0, r1, r2);
    }
    return det;
}

// Checks a matrix read as a rotation: non-finite, singular, reflection,
// non-orthogonal (see the thresholds in common.glsl).
uint matrix_check(VEC3 r0, VEC3 r1, VEC3 r2) {
    // Every test is computed and the first that applies picked by selects,
    // in the order non-finite, singular, reflection, non-orthogonal.
    // (Non-finite rows make det and e NaN or infinite, whose comparisons
    // the non-finite test then overrides.)
    // M M^T = I is equivalent to M^T M = I for square M; rows are at hand.
    REAL e = max(max(abs(dot(r0, r0) - REAL(1)), abs(dot(r1, r1) - REAL(1))),
                 abs(dot(r2, r2) - REAL(1)));
    e = max(e, max(max(abs(dot(r0, r1)), abs(dot(r0, r2))), abs(dot(r1, r2))));
    REAL det = det_checked(r0, r1, r2, e);
    uint st = e > ORTHO_TOL ? ST_NON_ORTHOGONAL : 0u;
    st = det < REAL(0) ? ST_REFLECTION : st;
    st = abs(det) < SINGULAR_TOL ? ST_SINGULAR : st;
    return nonfinite3(r0) || nonfinite3(r1) || nonfinite3(r2) ? ST_NONFINITE : st;
}

// Largest-pivot (Shepperd) matrix to quaternion: picks the biggest of
// 4w^2, 4x^2, 4y^2, 4z^2 (from the trace and the diagonal) as the divisor, so
// it stays accurate at 180 degrees and never takes sqrt of a negative
// number. Shepperd, "Quaternion from rotation matrix", J. Guidance and
// Control 1(3), 1978. The result is normalized (and so well defined for
// slightly non-orthogonal input).
VEC4 matrix_to_quat(VEC3 r0, VEC3 r1, VEC3 r2) {
    REAL m00 = r0.x, m01 = r0.y, m02 = r0.z;
    REAL m10 = r1.x, m11 = r1.y, m12 = r1.z;
    REAL m20 = r2.x, m21 = r2.y, m22 = r2.z;
    REAL tr = m00 + m11 + m22;
    // The four candidates' components, then the pivot's picked by selects
    // (lanes of one vector take different pivots on general input).
    REAL d0 = m21 - m12, d1 = m02 - m20, d2 = m10 - m01;
    REAL a01 = m01 + m10, a02 = m02 + m20, a12 = m12 + m21;
    bool pw = tr >= m00 && tr >= m11 && tr >= m22;
    bool px = !pw && m00 >= m11 && m00 >= m22;
    bool py = !pw && !px && m11 >= m22;
    VEC4 q = VEC4(a02, a12, REAL(1) + m22 - m00 - m11, d2);
    q = py ? VEC4(a01, REAL(1) + m11 - m00 - m22, a12, d1) : q;
    q = px ? VEC4(REAL(1) + m00 - m11 - m22, a01, a02, d0) : q;
    q = pw ? VEC4(d0, d1, d2, REAL(1) + tr) : q;
    return q * inversesqrt(dot(q, q));
}

// Polar iteration stops when a step changes the matrix by less than this
// (squared Frobenius norm).
#ifdef ORIENT_F64
const REAL POLAR_TOL2 = REAL(1e-16);
#else
const REAL POLAR_TOL2 = REAL(1e-8);
#endif

// Higham's Frobenius-norm scaling g = sqrt(|X^-1|_F / |X|_F) (N. J. Higham,
// "Computing the polar decomposition, with applications", SIAM J. Sci. Stat.
// Comput. 7(4), 1986). For det > 0 the polar factor equals the SVD
// projection U V^T that scipy's from_matrix uses. Convergence is quadratic
// once close (error after a step ~ (step)^2 / 2): an orthogonal input takes
// one step, 1% off takes 3, and condition numbers up to 1e12 take at most
// ~10; the loop stops when a step changes the matrix by less than 1e-8
// (f64) or 1e-4 (f32) in Frobenius norm, and after 20 steps in any case.
// Rows r0, r1, r2; X^-T has rows (r1 x r2, r2 x r0, r0 x r1) / det.
void polar_rows(inout VEC3 r0, inout VEC3 r1, inout VEC3 r2) {
    for (int it = 0; it < 20; ++it) {
        VEC3 c0 = cross_accurate(r1, r2), c1 = cross_accurate(r2, r0), c2 = cross_accurate(r0, r1);
        REAL det = dot(r0, c0);
        REAL nx = dot(r0, r0) + dot(r1, r1) + dot(r2, r2);
        REAL nc = dot(c0, c0) + dot(c1, c1) + dot(c2, c2);
        REAL g = sqrt(sqrt(nc / nx) / abs(det));
        REAL h = REAL(1) / (g * det);
        VEC3 n0 = REAL(0.5) * (g * r0 + h * c0);
        VEC3 n1 = REAL(0.5) * (g * r1 + h * c1);
        VEC3 n2 = REAL(0.5) * (g * r2 + h * c2);
        VEC3 d0 = n0 - r0, d1 = n1 - r1, d2 = n2 - r2;
        REAL delta = dot(d0, d0) + dot(d1, d1) + dot(d2, d2);
        r0 = n0; r1 = n1; r2 = n2;
        if (delta < POLAR_TOL2) break;
    }
}

// The lecture's re-orthonormalization with its sign corrected, on the
// columns a', b', c': a = a'/|a'|, b = (c' x a')/|c' x a'|, c = a x b.
// Returns ST_SINGULAR where it cannot (a zero column, or a' parallel to c').
uint cross_rows(inout VEC3 r0, inout VEC3 r1, inout VEC3 r2) {
    VEC3 ca = VEC3(r0.x, r1.x, r2.x);
    VEC3 cc = VEC3(r0.z, r1.z, r2.z);
    VEC3 cb = cross(cc, ca);
    REAL na = dot(ca, ca), nb = dot(cb, cb);
    if (na < ZERO_NORM2 || nb <= SINGULAR_TOL * SINGULAR_TOL * na * dot(cc, cc)) return ST_SINGULAR;
    VEC3 a = ca * inversesqrt(na);
    VEC3 b = cb * inversesqrt(nb);
    VEC3 c = cross(a, b);
    r0 = VEC3(a.x, b.x, c.x);
    r1 = VEC3(a.y, b.y, c.y);
    r2 = VEC3(a.z, b.z, c.z);
    return 0u;
}

#endif

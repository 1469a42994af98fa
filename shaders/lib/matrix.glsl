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

// Checks a matrix read as a rotation: non-finite, singular, reflection,
// non-orthogonal (see the thresholds in common.glsl).
uint matrix_check(VEC3 r0, VEC3 r1, VEC3 r2) {
    if (nonfinite3(r0) || nonfinite3(r1) || nonfinite3(r2)) return ST_NONFINITE;
    REAL det = dot(r0, cross(r1, r2));
    if (abs(det) < SINGULAR_TOL) return ST_SINGULAR;
    if (det < REAL(0)) return ST_REFLECTION;
    // M M^T = I is equivalent to M^T M = I for square M; rows are at hand.
    REAL e = max(max(abs(dot(r0, r0) - REAL(1)), abs(dot(r1, r1) - REAL(1))),
                 abs(dot(r2, r2) - REAL(1)));
    e = max(e, max(max(abs(dot(r0, r1)), abs(dot(r0, r2))), abs(dot(r1, r2))));
    return e > ORTHO_TOL ? ST_NON_ORTHOGONAL : 0u;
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
    VEC4 q;
    if (tr >= m00 && tr >= m11 && tr >= m22) {
        REAL s = REAL(1) + tr;
        q = VEC4(m21 - m12, m02 - m20, m10 - m01, s);
    } else if (m00 >= m11 && m00 >= m22) {
        REAL s = REAL(1) + m00 - m11 - m22;
        q = VEC4(s, m01 + m10, m02 + m20, m21 - m12);
    } else if (m11 >= m22) {
        REAL s = REAL(1) + m11 - m00 - m22;
        q = VEC4(m01 + m10, s, m12 + m21, m02 - m20);
    } else {
        REAL s = REAL(1) + m22 - m00 - m11;
        q = VEC4(m02 + m20, m12 + m21, s, m10 - m01);
    }
    return q * inversesqrt(dot(q, q));
}

#endif

// Quaternion helpers. Storage order x,y,z,w (w is the scalar part); Hamilton
// product; a point rotates as v' = q v q*. See src/cpu/ for the glam twins.
#ifndef ORIENT_QUAT_GLSL
#define ORIENT_QUAT_GLSL
#include "common.glsl"

// Hamilton product a*b (b applied first).
VEC4 quat_mul(VEC4 a, VEC4 b) {
    return VEC4(a.w * b.xyz + b.w * a.xyz + cross(a.xyz, b.xyz),
                a.w * b.w - dot(a.xyz, b.xyz));
}

VEC4 quat_conj(VEC4 q) { return VEC4(-q.xyz, q.w); }

// Whether quat_check(q, unit) would return 0 with unit = q: |q|^2 within
// UNIT_TOL of 1 (a non-finite or overflowing q makes the difference NaN or
// infinite, and the comparison false). No branch: the kernels' usual case.
bool quat_unit(VEC4 q) { return unit_norm2(dot(q, q)); }

// Checks a quaternion read as a rotation and returns its status bits;
// `unit` receives the normalized quaternion (NaN when invalid).
uint quat_check(VEC4 q, out VEC4 unit) {
    // The usual case first, in one branch: |q|^2 within UNIT_TOL of 1
    // (which a non-finite, zero or overflowing q never is). Lanes that
    // take it cost no square root and no divisions.
    REAL n2 = dot(q, q);
    unit = q;
    if (unit_norm2(n2)) return 0u;
    if (nonfinite4(q)) { unit = nan4(); return ST_NONFINITE; }
    if (n2 < ZERO_NORM2) { unit = nan4(); return ST_ZERO_NORM; }
    if (nonfinite(n2)) {
        // |q|^2 overflowed (components above ~1.8e19 in f32): normalize the
        // quaternion scaled by its largest component instead.
        VEC4 s = q / max(max(abs(q.x), abs(q.y)), max(abs(q.z), abs(q.w)));
        unit = s / sqrt(dot(s, s));
        return ST_NON_UNIT;
    }
    unit = q / sqrt(n2);
    return ST_NON_UNIT;
}

// Whether quat_canonical negates q.
bool quat_flips(VEC4 q) {
    return q.w < REAL(0) ||
        (q.w == REAL(0) && (q.x < REAL(0) || (q.x == REAL(0) && (q.y < REAL(0) ||
        (q.y == REAL(0) && q.z < REAL(0))))));
}

// Canonical sign: w > 0, or at w == 0 the first nonzero of x, y, z positive.
VEC4 quat_canonical(VEC4 q) {
    return quat_flips(q) ? -q : q;
}

// Unit quaternion to the rotation matrix, returned as three rows.
void quat_to_rows(VEC4 q, out VEC3 r0, out VEC3 r1, out VEC3 r2) {
    REAL x = q.x, y = q.y, z = q.z, w = q.w;
    REAL x2 = x + x, y2 = y + y, z2 = z + z;
    REAL xx = x * x2, yy = y * y2, zz = z * z2;
    REAL xy = x * y2, xz = x * z2, yz = y * z2;
    REAL wx = w * x2, wy = w * y2, wz = w * z2;
    r0 = VEC3(REAL(1) - (yy + zz), xy - wz, xz + wy);
    r1 = VEC3(xy + wz, REAL(1) - (xx + zz), yz - wx);
    r2 = VEC3(xz - wy, yz + wx, REAL(1) - (xx + yy));
}

// The matrix of v -> q v q* for the point kernels, as rows: |q|^2 R(q/|q|)
// (diagonal w^2 + x^2 - y^2 - z^2, ...), glam's `mul_vec3` (w^2 - |u|^2) v
// + 2 (u.v) u + 2w (u x v) as a matrix. A quaternion inside the unit
// tolerance is not normalized, and then this is what the twin computes;
// quat_to_rows' 1 - 2(y^2 + z^2) form differs from it by (1 - |q|^2) v,
// up to UNIT_TOL |v| (five times the f32 kernels' test tolerance).
void quat_point_rows(VEC4 q, out VEC3 r0, out VEC3 r1, out VEC3 r2) {
    REAL x = q.x, y = q.y, z = q.z, w = q.w;
    REAL xx = x * x, yy = y * y, zz = z * z, ww = w * w;
    REAL x2 = x + x, y2 = y + y, z2 = z + z;
    REAL xy = x2 * y, xz = x2 * z, yz = y2 * z;
    REAL wx = w * x2, wy = w * y2, wz = w * z2;
    r0 = VEC3((ww + xx) - (yy + zz), xy - wz, xz + wy);
    r1 = VEC3(xy + wz, (ww + yy) - (xx + zz), yz - wx);
    r2 = VEC3(xz - wy, yz + wx, (ww + zz) - (xx + yy));
}

// The matrix of rows r0, r1, r2 times v.
VEC3 rows_mul(VEC3 r0, VEC3 r1, VEC3 r2, VEC3 v) {
    return VEC3(dot(r0, v), dot(r1, v), dot(r2, v));
}

#endif

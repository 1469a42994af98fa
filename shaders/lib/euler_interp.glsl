// Euler angles for the euler-lerp interpolation method, in any of the 24
// sequences. code = i | j << 2 | k << 4 | intrinsic << 6 with axes
// 0 = x, 1 = y, 2 = z as written (uppercase = intrinsic, as scipy).
// quat_to_euler follows Bernardes & Viollet, "Quaternion to Euler angles
// conversion: a direct, general and computationally efficient method",
// PLoS ONE 17(11), 2022, with scipy's conventions: first and third angles
// in [-pi, pi], at gimbal lock the third angle 0. Twin: src/cpu/interp.rs.
#ifndef ORIENT_EULER_INTERP_GLSL
#define ORIENT_EULER_INTERP_GLSL
#include "quat.glsl"
#include "trig.glsl"

#ifdef ORIENT_F64
const REAL GIMBAL_TOL = REAL(1e-7);
#else
const REAL GIMBAL_TOL = REAL(1e-4);
#endif

REAL quat_comp(VEC4 q, uint i) { return i == 0u ? q.x : (i == 1u ? q.y : (i == 2u ? q.z : q.w)); }

VEC4 axis_quat(uint axis, REAL angle) {
    REAL s, c;
    sincos_poly(angle * REAL(0.5), s, c);
    return VEC4(axis == 0u ? s : REAL(0), axis == 1u ? s : REAL(0), axis == 2u ? s : REAL(0), c);
}

REAL wrap_pi(REAL a) { return a < -PI ? a + REAL(2) * PI : (a > PI ? a - REAL(2) * PI : a); }

VEC3 quat_to_euler(VEC4 q, uint code, out bool gimbal) {
    bool intrinsic = ((code >> 6) & 1u) == 1u;
    uint i = code & 3u, j = (code >> 2) & 3u, k = (code >> 4) & 3u;
    if (intrinsic) { uint tmp = i; i = k; k = tmp; }
    bool symmetric = i == k;
    if (symmetric) k = 3u - i - j;
    int ii = int(i), jj = int(j), kk = int(k);
    REAL sign = REAL((ii - jj) * (jj - kk) * (kk - ii) / 2);
    REAL a, b, c, d;
    if (symmetric) {
        a = q.w; b = quat_comp(q, i); c = quat_comp(q, j); d = quat_comp(q, k) * sign;
    } else {
        a = q.w - quat_comp(q, j);
        b = quat_comp(q, i) + quat_comp(q, k) * sign;
        c = quat_comp(q, j) + q.w;
        d = quat_comp(q, k) * sign - quat_comp(q, i);
    }
    REAL mid = REAL(2) * atan2_poly(sqrt(c * c + d * d), sqrt(a * a + b * b));
    REAL half_sum = atan2_poly(b, a);
    REAL half_diff = atan2_poly(d, c);
    bool at0 = abs(mid) <= GIMBAL_TOL;
    bool at_pi = abs(mid - PI) <= GIMBAL_TOL;
    REAL first, third;
    if (!(at0 || at_pi)) {
        first = half_sum - half_diff;
        third = half_sum + half_diff;
    } else {
        REAL whole = at0 ? REAL(2) * half_sum : (intrinsic ? REAL(2) * half_diff : REAL(-2) * half_diff);
        if (intrinsic) { first = REAL(0); third = whole; } else { first = whole; third = REAL(0); }
    }
    if (!symmetric) {
        third *= sign;
        mid -= HALF_PI;
    }
    first = wrap_pi(first);
    third = wrap_pi(third);
    gimbal = at0 || at_pi;
    return intrinsic ? VEC3(third, mid, first) : VEC3(first, mid, third);
}

// Extrinsic: q_k(e2) q_j(e1) q_i(e0); intrinsic: q_i(e0) q_j(e1) q_k(e2).
VEC4 euler_to_quat(VEC3 e, uint code) {
    VEC4 qi = axis_quat(code & 3u, e.x);
    VEC4 qj = axis_quat((code >> 2) & 3u, e.y);
    VEC4 qk = axis_quat((code >> 4) & 3u, e.z);
    return ((code >> 6) & 1u) == 1u ? quat_mul(quat_mul(qi, qj), qk) : quat_mul(quat_mul(qk, qj), qi);
}

#endif

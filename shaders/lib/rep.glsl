// Every rotation representation to and from a unit quaternion, for the
// convert_* kernels. Mirrored operation for operation by src/cpu/rep.rs.
//
// A generic element is three VEC3 words e0, e1, e2 (nine scalars): a Vec3
// element (rotation vector or Euler angles) is e0; a Quat-wide element
// (quaternion x,y,z,w or axis-angle x,y,z,angle) is e0 = xyz, e1.x = w or
// the angle; a matrix is its three rows.
//
// The option word pc.flags (layout mirrored in src/rep.rs):
//   bits 0-4    Euler sequence of the input (bits 0-3: index 0..11 into
//               xyz xzy yxz yzx zxy zyx xyx xzx yxy yzy zxz zyz; bit 4 set:
//               intrinsic, upper-case)
//   bits 5-9    Euler sequence of the output, same encoding
//   bit 10      input is the alternative of its width: Euler angles instead
//               of a rotation vector (3 wide), axis-angle instead of a
//               quaternion (4 wide)
//   bit 11      the same for the output
//   bit 12      angles are in degrees (Euler angles, axis-angle's angle and a
//               rotation vector's length), in and out
//   bits 13-14  matrix input: 0 nearest rotation (polar / SVD), 1 the
//               lecture's cross-product method, 2 as given
// Zero is a valid word: rotation vectors, quaternions, matrices, `xyz`.
#ifndef ORIENT_REP_GLSL
#define ORIENT_REP_GLSL
#include "common.glsl"
#include "quat.glsl"
#include "matrix.glsl"
#include "trig.glsl"

const uint F_IN_ALT = 1024u;
const uint F_OUT_ALT = 2048u;
const uint F_DEGREES = 4096u;
const uint ORTHO_SVD = 0u;
const uint ORTHO_CROSS = 1u;
const uint ORTHO_NONE = 2u;

// The axes (0 x, 1 y, 2 z) of the 12 sequences, two bits per sequence.
const uint SEQ_FIRST = 0xa50a50u;
const uint SEQ_SECOND = 0x489489u;
const uint SEQ_THIRD = 0xa50126u;

// Gimbal lock: the middle angle of the paper's formulation within GIMBAL_TOL
// of 0 or pi. f64 uses scipy's 1e-7; f32 cannot resolve 1e-7 (rounding puts
// ~3e-7 of noise on that angle), so it uses 1e-6.
// Rotation vectors: below SMALL_ANGLE, series replace sin(t/2)/t and t/sin(t/2).
#ifdef ORIENT_F64
const REAL GIMBAL_TOL = REAL(1e-7);
#else
const REAL GIMBAL_TOL = REAL(1e-6);
#endif
const REAL SMALL_ANGLE = REAL(1e-3);
const REAL DEG = REAL(0.017453292519943295769);
const REAL RAD_TO_DEG = REAL(57.295779513082320877);

uint seq_axis(uint packed, uint seq) { return (packed >> (2u * min(seq & 15u, 11u))) & 3u; }

REAL comp3(VEC3 v, uint i) { return i == 0u ? v.x : (i == 1u ? v.y : v.z); }

// The quaternion of a rotation by `angle` about coordinate axis `axis`.
VEC4 elementary(uint axis, REAL angle) {
    REAL s, c;
    sincos_poly(REAL(0.5) * angle, s, c);
    return VEC4(axis == 0u ? s : REAL(0), axis == 1u ? s : REAL(0), axis == 2u ? s : REAL(0), c);
}

// Euler angles to a quaternion, as products of half-angle elementary
// quaternions: extrinsic ijk(a,b,c) = R_k(c) R_j(b) R_i(a), intrinsic
// IJK(a,b,c) = R_i(a) R_j(b) R_k(c) (scipy's from_euler).
VEC4 euler_to_quat(uint seq, VEC3 ang) {
    VEC4 qa = elementary(seq_axis(SEQ_FIRST, seq), ang.x);
    VEC4 qb = elementary(seq_axis(SEQ_SECOND, seq), ang.y);
    VEC4 qc = elementary(seq_axis(SEQ_THIRD, seq), ang.z);
    return (seq & 16u) != 0u ? quat_mul(quat_mul(qa, qb), qc) : quat_mul(qc, quat_mul(qb, qa));
}

REAL wrap_pi(REAL x) {
    if (x < -PI) return x + REAL(2) * PI;
    if (x > PI) return x - REAL(2) * PI;
    return x;
}

// A unit quaternion to Euler angles: Bernardes and Viollet, "Quaternion to
// Euler angles conversion: a direct, general and computationally efficient
// method", PLoS ONE 17(11), 2022 (the method scipy's as_euler uses). Ranges
// as scipy: first and third in [-pi, pi], second in [-pi/2, pi/2]
// (Tait-Bryan) or [0, pi] (proper Euler). At gimbal lock the third angle is
// 0 and ST_GIMBAL_LOCK is returned. Only atan2 is used: never NaN.
VEC3 quat_to_euler(uint seq, VEC4 q, out uint st) {
    bool extrinsic = (seq & 16u) == 0u;
    uint i = seq_axis(SEQ_FIRST, seq);
    uint j = seq_axis(SEQ_SECOND, seq);
    uint k = seq_axis(SEQ_THIRD, seq);
    // The paper is written for extrinsic sequences: an intrinsic one is the
    // reversed extrinsic sequence with the angles reversed.
    if (!extrinsic) { uint t = i; i = k; k = t; }
    bool proper = i == k;
    if (proper) k = 3u - i - j;
    REAL sgn = REAL((int(i) - int(j)) * (int(j) - int(k)) * (int(k) - int(i)) / 2);
    REAL qi = comp3(q.xyz, i), qj = comp3(q.xyz, j), qk = comp3(q.xyz, k) * sgn;
    REAL a, b, c, d;
    if (proper) {
        a = q.w; b = qi; c = qj; d = qk;
    } else {
        a = q.w - qj; b = qi + qk; c = qj + q.w; d = qk - qi;
    }
    REAL e1 = REAL(2) * atan2_poly(sqrt(c * c + d * d), sqrt(a * a + b * b));
    uint lock = abs(e1) <= GIMBAL_TOL ? 1u : (abs(e1 - PI) <= GIMBAL_TOL ? 2u : 0u);
    REAL hs = atan2_poly(b, a);
    REAL hd = atan2_poly(d, c);
    REAL e0, e2;
    if (lock == 0u) {
        e0 = hs - hd;
        e2 = hs + hd;
    } else {
        // Only e0 + e2 (lock 1) or e2 - e0 (lock 2) is determined: the
        // sequence's third angle (e2 extrinsic, e0 intrinsic) becomes 0.
        REAL v = lock == 1u ? REAL(2) * hs : REAL(2) * hd;
        if (extrinsic) { e0 = lock == 1u ? v : -v; e2 = REAL(0); }
        else { e0 = REAL(0); e2 = v; }
    }
    if (!proper) { e2 *= sgn; e1 -= HALF_PI; }
    if (!extrinsic) { REAL t = e0; e0 = e2; e2 = t; }
    st = lock != 0u ? ST_GIMBAL_LOCK : 0u;
    return VEC3(wrap_pi(e0), e1, wrap_pi(e2));
}

// Rotation vector (axis times angle, any length) to a unit quaternion.
VEC4 rotvec_to_quat(VEC3 r) {
    REAL t2 = dot(r, r);
    REAL t = sqrt(t2);
    REAL s, c;
    sincos_poly(REAL(0.5) * t, s, c);
    // sin(t/2)/t = 1/2 - t^2/48 + t^4/3840 - ...
    REAL k = t < SMALL_ANGLE ? REAL(0.5) - t2 / REAL(48) + t2 * t2 / REAL(3840) : s / t;
    return VEC4(k * r, c);
}

// The rotation angle in [0, pi] of a canonical (w >= 0) unit quaternion.
REAL quat_angle(VEC4 q) { return REAL(2) * atan2_poly(length(q.xyz), q.w); }

// A canonical unit quaternion to its rotation vector, |r| <= pi.
VEC3 quat_to_rotvec(VEC4 q) {
    REAL angle = quat_angle(q);
    REAL a2 = angle * angle;
    // t / sin(t/2) = 2 + t^2/12 + 7 t^4/2880 + ...
    REAL k = angle < SMALL_ANGLE ? REAL(2) + a2 / REAL(12) + REAL(7) * a2 * a2 / REAL(2880)
                                 : angle / length(q.xyz);
    return k * q.xyz;
}

// Nearest rotation (Frobenius norm) of a matrix with det > 0: its polar
// factor U of M = U S, by Newton's iteration X <- (g X + X^-T / g) / 2 with
// Any representation of width `w` (3, 4 or 9) to a unit quaternion; NaN
// where the returned status is invalid.
uint rep_to_quat(uint flags, uint w, VEC3 e0, VEC3 e1, VEC3 e2, out VEC4 q) {
    bool alt = (flags & F_IN_ALT) != 0u;
    REAL scale = (flags & F_DEGREES) != 0u ? DEG : REAL(1);
    uint st = 0u;
    if (w == 3u) {
        if (nonfinite3(e0)) { q = nan4(); return ST_NONFINITE; }
        q = alt ? euler_to_quat(flags & 31u, scale * e0) : rotvec_to_quat(scale * e0);
    } else if (w == 4u && !alt) {
        st = quat_check(VEC4(e0, e1.x), q);
    } else if (w == 4u) {
        // Axis-angle: the axis is normalized (ST_NON_UNIT when it was not
        // unit); a zero axis is valid only with a zero angle.
        if (nonfinite3(e0) || nonfinite(e1.x)) { q = nan4(); return ST_NONFINITE; }
        REAL n2 = dot(e0, e0);
        REAL angle = scale * e1.x;
        if (n2 < ZERO_NORM2) {
            if (angle != REAL(0)) { q = nan4(); return ST_ZERO_NORM; }
            q = VEC4(0, 0, 0, 1);
            return 0u;
        }
        // n2 is finite or +infinity here (e0 is finite).
        if (!unit_norm2(n2)) st = ST_NON_UNIT;
        REAL s, c;
        sincos_poly(REAL(0.5) * angle, s, c);
        q = VEC4(e0 * (s / sqrt(n2)), c);
    } else {
        st = matrix_check(e0, e1, e2);
        if ((st & ST_INVALID) != 0u) { q = nan4(); return st; }
        uint mode = (flags >> 13) & 3u;
        if (mode == ORTHO_SVD) polar_rows(e0, e1, e2);
        else if (mode == ORTHO_CROSS) st |= cross_rows(e0, e1, e2);
        if ((st & ST_INVALID) != 0u) { q = nan4(); return st; }
        q = matrix_to_quat(e0, e1, e2);
    }
    return st;
}

// A unit quaternion to the representation of width `w`; returns status bits
// (gimbal lock).
uint quat_to_rep(uint flags, uint w, VEC4 q, out VEC3 o0, out VEC3 o1, out VEC3 o2) {
    bool alt = (flags & F_OUT_ALT) != 0u;
    REAL scale = (flags & F_DEGREES) != 0u ? RAD_TO_DEG : REAL(1);
    q = quat_canonical(q);
    o1 = VEC3(0);
    o2 = VEC3(0);
    uint st = 0u;
    if (w == 3u) {
        o0 = alt ? scale * quat_to_euler((flags >> 5) & 31u, q, st) : scale * quat_to_rotvec(q);
    } else if (w == 4u && !alt) {
        o0 = q.xyz;
        o1.x = q.w;
    } else if (w == 4u) {
        REAL n = length(q.xyz);
        o0 = n > REAL(0) ? q.xyz / n : VEC3(1, 0, 0);
        o1.x = scale * quat_angle(q);
    } else {
        quat_to_rows(q, o0, o1, o2);
    }
    return st;
}

#endif

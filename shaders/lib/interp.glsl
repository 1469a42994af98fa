// Interpolation of rotations: slerp (a series over half the arc), nlerp,
// the long arc, matrix lerp (polar factor or cross-product frame), Euler
// lerp (the Euler conversions of rep.glsl), the axis-angle method, powers and squad's
// control points. Twin: src/cpu/interp.rs (same operations, same
// thresholds). Flags: bits 0-3 method, bit 4 cross orthonormalization,
// bits 8-12 Euler sequence (rep.glsl's encoding).
#ifndef ORIENT_INTERP_GLSL
#define ORIENT_INTERP_GLSL
#include "quat.glsl"
#include "matrix.glsl"
#include "trig.glsl"
#include "rep.glsl"

const uint M_LERP = 0u;
const uint M_NLERP = 1u;
const uint M_SLERP = 2u;
const uint M_SLERP_LONG = 3u;
const uint M_MATRIX_LERP = 4u;
const uint M_EULER_LERP = 5u;
const uint M_AXIS_ANGLE = 6u;
const uint M_SQUAD = 7u;
const uint LERP_ORTHO_CROSS = 16u;

// Status bits 256 and 512 (src/status.rs).
const uint ST_KEY_ORDER = 256u;
const uint ST_CLAMPED = 512u;

// SINC_SERIES: below it sinc uses 1 - x^2/6 + x^4/120 (next term < 2e-22
// in f64, < 1.3e-14 in f32). ARC_TOL: arc below which the long arc is
// undefined. AXIS_TOL: |n1 x n2| below which axes are (anti)parallel.
#ifdef ORIENT_F64
const REAL SINC_SERIES = REAL(1e-3);
const REAL ARC_TOL = REAL(1e-7);
const REAL AXIS_TOL = REAL(1e-7);
#else
const REAL SINC_SERIES = REAL(2e-2);
const REAL ARC_TOL = REAL(1e-3);
const REAL AXIS_TOL = REAL(1e-3);
#endif

// sinc's series, 1 - x^2/6 + x^4/120 (for |x| below SINC_SERIES).
REAL sinc_series(REAL x) {
    REAL x2 = x * x;
    return REAL(1) - x2 * (REAL(1.0 / 6.0) - x2 * REAL(1.0 / 120.0));
}

REAL sinc(REAL x) {
    if (abs(x) < SINC_SERIES) return sinc_series(x);
    REAL s, c;
    sincos_poly(x, s, c);
    return s / x;
}

// The weights of q^t for q = (v, w), w >= 0, |v| = len: q^t = (v f, c)
// with h = atan2(len, w), f = sin(t h) / sin h and c = cos(t h), from one
// sine and cosine of t h: f is sin(t h) / len, or below SINC_SERIES
// t sinc(t h) / sinc h by the series (exactly t at h = 0). Selects, no
// branch. Twin: power_weights in src/cpu/interp.rs.
void power_weights(REAL len, REAL w, REAL t, out REAL f, out REAL c) {
    REAL h = atan2_poly(len, w);
    REAL th = t * h;
    REAL s;
    sincos_poly(th, s, c);
    REAL sinc_th = abs(th) < SINC_SERIES ? sinc_series(th) : s / th;
    f = h < SINC_SERIES ? t * sinc_th / sinc_series(h) : s / len;
}

// The angle between unit 4-vectors, 2 atan2(|a - b|, |a + b|), in [0, pi]:
// half the rotation angle between the two rotations when a.b >= 0.
REAL arc(VEC4 a, VEC4 b) { return REAL(2) * atan2_poly(length(a - b), length(a + b)); }

// Along the great circle from a to b (arc W < pi) at t, no sign
// alignment: a sin((1-t)W)/sin W + b sin(tW)/sin W. With m = |a - b| and
// p = |a + b| (2 sin W/2 and 2 cos W/2 for unit a, b), sin W = 2mp/(m²+p²)
// and cos W = (p²-m²)/(m²+p²), so one sincos of tW gives both
// coefficients: sin((1-t)W) = sin W cos tW - cos W sin tW (its cancellation
// costs absolute, not relative, error: an ulp or two of the result). Below
// SINC_SERIES the sinc form, (1-t) sinc((1-t)W) / sinc W, finite as W -> 0.
VEC4 slerp_arc(VEC4 a, VEC4 b, REAL t) {
    // Exactly the ends (squad passes through its keys).
    if (t == REAL(0)) return a;
    if (t == REAL(1)) return b;
    REAL m = length(a - b), p = length(a + b);
    REAL w = REAL(2) * atan2_poly(m, p);
    if (w < SINC_SERIES) {
        REAL sw = sinc(w);
        REAL u = REAL(1) - t;
        return a * (u * sinc(u * w) / sw) + b * (t * sinc(t * w) / sw);
    }
    REAL d = REAL(1) / (m * m + p * p);
    REAL sin_w = REAL(2) * m * p * d, cos_w = (p * p - m * m) * d;
    REAL s, c;
    sincos_poly(t * w, s, c);
    return (a * (sin_w * c - cos_w * s) + b * s) / sin_w;
}

// b, or -b, whichever makes the rotation from a to it, conj(a) b, canonical:
// a . b >= 0, and at a . b = 0 (ends 180 degrees apart, where both arcs are
// shortest) the first nonzero of its vector part positive, so that the path
// is a function of the two rotations, as scipy's Slerp (the canonical
// rotation vector of a^-1 b). The CPU twin is interp::align.
VEC4 align(VEC4 a, VEC4 b) {
    VEC3 v = a.w * b.xyz - b.w * a.xyz - cross(a.xyz, b.xyz);
    return quat_flips(VEC4(v, dot(a, b))) ? -b : b;
}
VEC4 normalized(VEC4 v) { return v / sqrt(dot(v, v)); }

// One step of sin_ratios, for term I with its factor scaled by N / D (see
// there): the same factor of x - 1 serves both series.
#define SIN_RATIO_TERM_MU(I, N, D) { \
    REAL k = xm1 * (REAL(N) / REAL((D) * (I) * (2 * (I) + 1))); \
    REAL i2 = REAL((I) * (I)); \
    fu = REAL(1) + (u2 - i2) * k * fu; \
    fv = REAL(1) + (v2 - i2) * k * fv; \
}
#define SIN_RATIO_TERM(I) SIN_RATIO_TERM_MU(I, 1, 1)

// sin(uH)/sin H and sin(vH)/sin H for u, v in [0, 1], from xm1 = cos H - 1
// with H <= pi/4, by the series in cos H - 1 of Eberly ("A Fast and Accurate
// Estimate for SLERP", 2011): sin(uH)/sin H = u (1 + c_1 (x - 1) (1 + c_2
// (x - 1) (1 + ...))) with c_i = (u^2 - i^2) / (i (2i + 1)), x = cos H,
// summed inside out. Over H <= pi/4 each term is at most ~0.14 of the one
// before, and, as Eberly does, the last term's factor is scaled by mu to
// stand for the tail: 6 terms with mu = 23/20 in f32, 16 with mu = 93/80 in
// f64 (fitted against 40-digit sin ratios over the whole (u, H) square:
// truncation error 8.6e-9 and 1.0e-17, below the rounding of the result;
// without mu it takes 7 and 18 terms). Exactly u at x = 1, exactly 0 at
// u = 0 and 1 at u = 1 (c_1 vanishes). Only multiplies and adds: no
// division, square root or branch. Twin: src/cpu/interp.rs.
void sin_ratios(REAL u, REAL v, REAL xm1, out REAL fu, out REAL fv) {
    REAL u2 = u * u, v2 = v * v;
    fu = REAL(1);
    fv = REAL(1);
#ifdef ORIENT_F64
    SIN_RATIO_TERM_MU(16, 93, 80) SIN_RATIO_TERM(15) SIN_RATIO_TERM(14) SIN_RATIO_TERM(13)
    SIN_RATIO_TERM(12) SIN_RATIO_TERM(11) SIN_RATIO_TERM(10) SIN_RATIO_TERM(9)
    SIN_RATIO_TERM(8) SIN_RATIO_TERM(7) SIN_RATIO_TERM(6)
#else
    SIN_RATIO_TERM_MU(6, 23, 20)
#endif
    SIN_RATIO_TERM(5) SIN_RATIO_TERM(4) SIN_RATIO_TERM(3) SIN_RATIO_TERM(2)
    SIN_RATIO_TERM(1)
    fu *= u;
    fv *= v;
}

// Shortest-arc slerp of unit a, b: b into a's hemisphere, so the arc W
// between them is at most pi/2, then the half of the arc that holds t,
// from a to the midpoint m = (a + b)/|a + b| for t < 1/2 (at 2t), else from
// m to b (at 2t - 1), both exact. Its arc H = W/2 <= pi/4 has
// cos H = |a + b|/2, and sin_ratios gives the two weights without any
// trigonometry: no singularity at identical or antipodal ends (|a + b| >=
// sqrt 2) and no series branch. Exactly a at t = 0 and b at t = 1: the
// weights are exactly 1 and 0 there. Not normalized again: for unit a and b
// the weights are exact to the series' 8.6e-9, so |r| is 1 within the
// rounding of the sum (2.6e-7 in f32 over 2 M random slerps, 1.7e-7 with a
// normalization), and an end inside the unit tolerance gives a result
// inside it. Without the normalization and the selects that kept the ends
// exact through it, slerp ran 1.12-1.16x (docs/performance-notes.md).
VEC4 slerp(VEC4 a, VEC4 b, REAL t) {
    b = align(a, b);
    VEC4 s = a + b;
    REAL p = length(s);
    VEC4 m = s * (REAL(1) / p);
    bool lower = t < REAL(0.5);
    REAL h = lower ? REAL(2) * t : REAL(2) * t - REAL(1);
    REAL fu, fh;
    sin_ratios(REAL(1) - h, h, REAL(0.5) * p - REAL(1), fu, fh);
    return (lower ? a : m) * fu + (lower ? m : b) * fh;
}

VEC4 nlerp(VEC4 a, VEC4 b, REAL t) {
    b = align(a, b);
    return normalized(a * (REAL(1) - t) + b * t);
}

VEC4 slerp_long(VEC4 a, VEC4 b, REAL t, inout uint st) {
    b = align(a, b);
    if (arc(a, b) < ARC_TOL) {
        REAL s, c;
        sincos_poly(PI * t, s, c);
        st |= ST_DEGENERATE;
        return quat_mul(a, VEC4(REAL(0), REAL(0), s, c));
    }
    if (t == REAL(0)) return a;
    if (t == REAL(1)) return -b;
    return normalized(slerp_arc(a, -b, t));
}

VEC4 matrix_lerp(VEC4 a, VEC4 b, REAL t, uint flags, inout uint st) {
    VEC3 a0, a1, a2, b0, b1, b2;
    quat_to_rows(a, a0, a1, a2);
    quat_to_rows(b, b0, b1, b2);
    REAL u = REAL(1) - t;
    VEC3 m0 = a0 * u + b0 * t, m1 = a1 * u + b1 * t, m2 = a2 * u + b2 * t;
    // The same orthonormalizations as `convert` (matrix.glsl); a lerped
    // matrix that is (nearly) singular is the degenerate case.
    bool ok;
    if ((flags & LERP_ORTHO_CROSS) != 0u) {
        ok = cross_rows(m0, m1, m2) == 0u;
    } else {
        ok = dot(m0, cross(m1, m2)) >= SINGULAR_TOL;
        if (ok) polar_rows(m0, m1, m2);
    }
    if (!ok) { st |= ST_DEGENERATE; return slerp(a, b, t); }
    return matrix_to_quat(m0, m1, m2);
}

VEC3 unit_perpendicular(VEC3 n) {
    VEC3 a = abs(n);
    VEC3 e = (a.x <= a.y && a.x <= a.z) ? VEC3(1, 0, 0) : (a.y <= a.z ? VEC3(0, 1, 0) : VEC3(0, 0, 1));
    return normalize(cross(n, e));
}

// The lecture's axis-angle method: the axis turns from n1 to n2 about
// n1 x n2 while the angle is lerped; antiparallel axes turn about a fixed
// perpendicular axis (bit 128).
VEC4 axis_angle(VEC4 a, VEC4 b, REAL t, inout uint st) {
    VEC4 ca = quat_canonical(a);
    VEC4 cb = quat_canonical(b);
    VEC3 va = ca.xyz, vb = cb.xyz;
    REAL ta = REAL(2) * atan2_poly(length(va), ca.w);
    REAL tb = REAL(2) * atan2_poly(length(vb), cb.w);
    bool ida = dot(va, va) < ZERO_NORM2;
    bool idb = dot(vb, vb) < ZERO_NORM2;
    VEC3 na = ida ? VEC3(0, 0, 1) : normalize(va);
    VEC3 nb = idb ? na : normalize(vb);
    if (ida) na = nb;
    if (ida && idb) { na = VEC3(0, 0, 1); nb = na; }
    REAL u = REAL(1) - t;
    VEC3 cr = cross(na, nb);
    REAL sphi = length(cr);
    REAL cphi = dot(na, nb);
    VEC3 n;
    if (sphi < AXIS_TOL) {
        if (cphi > REAL(0)) {
            n = normalize(na * u + nb * t);
        } else {
            st |= ST_DEGENERATE;
            VEC3 p = unit_perpendicular(na);
            REAL s, c;
            sincos_poly(PI * t, s, c);
            n = na * c + p * s;
        }
    } else {
        REAL phi = atan2_poly(sphi, cphi);
        VEC3 w = cr / sphi;
        REAL s, c;
        sincos_poly(t * phi, s, c);
        n = na * c + cross(w, na) * s;
    }
    REAL s, c;
    sincos_poly((u * ta + t * tb) * REAL(0.5), s, c);
    return VEC4(n * s, c);
}

VEC4 euler_lerp(VEC4 a, VEC4 b, REAL t, uint seq, inout uint st) {
    uint sa, sb;
    VEC3 ea = quat_to_euler(seq, a, sa);
    VEC3 eb = quat_to_euler(seq, b, sb);
    st |= sa | sb;
    return euler_to_quat(seq, ea * (REAL(1) - t) + eb * t);
}

// One interpolation of unit a, b at t in [0, 1].
VEC4 interpolate_unit(VEC4 a, VEC4 b, REAL t, uint flags, inout uint st) {
    uint m = flags & 15u;
    if (m == M_LERP) {
        VEC4 r = a * (REAL(1) - t) + b * t;
        if (dot(r, r) < ZERO_NORM2) st |= ST_DEGENERATE;
        return r;
    }
    if (m == M_NLERP) return nlerp(a, b, t);
    if (m == M_SLERP) return slerp(a, b, t);
    if (m == M_SLERP_LONG) return slerp_long(a, b, t, st);
    VEC4 q;
    if (m == M_MATRIX_LERP) q = matrix_lerp(a, b, t, flags, st);
    else if (m == M_EULER_LERP) q = euler_lerp(a, b, t, (flags >> 8) & 31u, st);
    else q = axis_angle(a, b, t, st);
    // Signs continuous in t: into the hemisphere of the aligned lerp.
    VEC4 h = a * (REAL(1) - t) + align(a, b) * t;
    return dot(q, h) < REAL(0) ? -q : q;
}

// log of a unit quaternion on its shortest branch (canonical: at w = 0 the
// first nonzero of x, y, z positive), as a vector.
VEC3 qlog(VEC4 q) {
    q = quat_canonical(q);
    REAL h = atan2_poly(length(q.xyz), q.w);
    return q.xyz / sinc(h);
}

VEC4 qexp(VEC3 u) {
    REAL h = length(u);
    REAL s, c;
    sincos_poly(h, s, c);
    return VEC4(u * sinc(h), c);
}

// Shoemake's inner control point of key q between its neighbours qm, qp.
VEC4 squad_control(VEC4 qm, VEC4 q, VEC4 qp) {
    VEC4 inv = quat_conj(q);
    VEC3 l = qlog(quat_mul(inv, qp)) + qlog(quat_mul(inv, qm));
    return quat_mul(q, qexp(l * REAL(-0.25)));
}

#endif

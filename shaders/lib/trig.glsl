// Range-reduced polynomial transcendentals for both precisions.
//
// GLSL.std.450 has no double-precision atan/sin/cos/acos, and lavapipe's f32
// built-ins are off by ~6e-5 in places, so kernels use these instead. Each
// has a CPU twin in src/cpu/trig.rs that performs the same operations.
//
// atan: two half-angle steps atan(x) = 2 atan(x / (1 + sqrt(1 + x^2))) take
// |x| <= 1 to |x| <= tan(pi/16) ~ 0.199, then the Taylor series. The first
// omitted term bounds the truncation error: f64 stops after x^21
// (0.199^23 / 23 ~ 3e-18), f32 after x^9 (0.199^11 / 11 ~ 1.8e-9), so the
// rounding of the few operations dominates: measured max error vs the libm
// atan2 about 4e-16 (f64) and 1.2e-7 (f32), see tests/trig.rs.
#ifndef ORIENT_TRIG_GLSL
#define ORIENT_TRIG_GLSL
#include "common.glsl"

const REAL PI = REAL(3.14159265358979323846);
const REAL HALF_PI = REAL(1.57079632679489661923);

// atan(x) for |x| <= 1.
REAL atan_unit(REAL x) {
    x = x / (REAL(1) + sqrt(REAL(1) + x * x));
    x = x / (REAL(1) + sqrt(REAL(1) + x * x));
    REAL x2 = x * x;
#ifdef ORIENT_F64
    REAL p = REAL(1.0 / 21.0);
    p = p * -x2 + REAL(1.0 / 19.0);
    p = p * -x2 + REAL(1.0 / 17.0);
    p = p * -x2 + REAL(1.0 / 15.0);
    p = p * -x2 + REAL(1.0 / 13.0);
    p = p * -x2 + REAL(1.0 / 11.0);
    p = p * -x2 + REAL(1.0 / 9.0);
#else
    REAL p = REAL(1.0 / 9.0);
#endif
    p = p * -x2 + REAL(1.0 / 7.0);
    p = p * -x2 + REAL(1.0 / 5.0);
    p = p * -x2 + REAL(1.0 / 3.0);
    p = p * -x2 + REAL(1);
    return REAL(4) * x * p;
}

// atan2(y, x) in [-pi, pi]; atan2(0, 0) = 0.
REAL atan2_poly(REAL y, REAL x) {
    REAL ax = abs(x), ay = abs(y);
    REAL hi = max(ax, ay), lo = min(ax, ay);
    if (hi == REAL(0)) return REAL(0);
    REAL r = atan_unit(lo / hi);
    if (ay > ax) r = HALF_PI - r;
    if (x < REAL(0)) r = PI - r;
    return y < REAL(0) ? -r : r;
}

#endif

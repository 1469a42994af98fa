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

// sin and cos together. Cody-Waite reduction by pi/2 (the constant split
// in three parts whose leading products k*C are exact for |k| < 2^20 in f64,
// 2^8 in f32 after the first), then Taylor polynomials on |r| <= pi/4: f64
// through r^17 (sin) and r^18 (cos), first omitted term < 1e-19; f32 through
// r^9 and r^10, first omitted term < 2e-9. Accurate to a few ulp for
// |x| < 1e5 (f64) and |x| < 1e3 (f32): rotation angles, never huge.
void sincos_poly(REAL x, out REAL s, out REAL c) {
    REAL k = floor(x * REAL(0.63661977236758134308) + REAL(0.5));
#ifdef ORIENT_F64
    REAL r = ((x - k * REAL(1.57079632673412561417e+00)) - k * REAL(6.07710050630396597660e-11))
             - k * REAL(2.02226624879595063154e-21);
#else
    REAL r = ((x - k * REAL(1.5703125)) - k * REAL(4.837512969970703125e-4))
             - k * REAL(7.54978995489188216e-8);
#endif
    REAL r2 = r * r;
#ifdef ORIENT_F64
    REAL ps = REAL(1.0 / 355687428096000.0);          // 1/17!
    ps = ps * -r2 + REAL(1.0 / 1307674368000.0);      // 1/15!
    ps = ps * -r2 + REAL(1.0 / 6227020800.0);         // 1/13!
    ps = ps * -r2 + REAL(1.0 / 39916800.0);           // 1/11!
    ps = ps * -r2 + REAL(1.0 / 362880.0);             // 1/9!
    REAL pc = REAL(1.0 / 6402373705728000.0);         // 1/18!
    pc = pc * -r2 + REAL(1.0 / 20922789888000.0);     // 1/16!
    pc = pc * -r2 + REAL(1.0 / 87178291200.0);        // 1/14!
    pc = pc * -r2 + REAL(1.0 / 479001600.0);          // 1/12!
    pc = pc * -r2 + REAL(1.0 / 3628800.0);            // 1/10!
#else
    REAL ps = REAL(1.0 / 362880.0);
    REAL pc = REAL(1.0 / 3628800.0);
#endif
    ps = ps * -r2 + REAL(1.0 / 5040.0);
    ps = ps * -r2 + REAL(1.0 / 120.0);
    ps = ps * -r2 + REAL(1.0 / 6.0);
    REAL sr = r - r * r2 * ps;
    pc = pc * -r2 + REAL(1.0 / 40320.0);
    pc = pc * -r2 + REAL(1.0 / 720.0);
    pc = pc * -r2 + REAL(1.0 / 24.0);
    pc = pc * -r2 + REAL(0.5);
    REAL cr = REAL(1) - r2 * pc;
    // The quadrant k mod 4 (0, 1, 2 or 3 exactly), by comparisons and
    // selects: lavapipe converts a float to an int one lane at a time.
    REAL q = k - REAL(4) * floor(k * REAL(0.25));
    bool odd = q == REAL(1) || q == REAL(3);
    REAL a = odd ? cr : sr;
    REAL b = odd ? sr : cr;
    s = q >= REAL(2) ? -a : a;
    c = (q == REAL(1) || q == REAL(2)) ? -b : b;
}

// asin and acos of x clamped to [-1, 1] (never NaN for |x| a hair above 1),
// through atan2_poly: asin x = atan2(x, sqrt(1 - x^2)).
REAL asin_poly(REAL x) {
    x = clamp(x, REAL(-1), REAL(1));
    return atan2_poly(x, sqrt(max(REAL(0), (REAL(1) - x) * (REAL(1) + x))));
}
REAL acos_poly(REAL x) {
    x = clamp(x, REAL(-1), REAL(1));
    return atan2_poly(sqrt(max(REAL(0), (REAL(1) - x) * (REAL(1) + x))), x);
}

#endif

#version 460
#define ELEMS_PER_INVOCATION 8
// interpolate: a[i] to b[i] at t[i] (clamped to [0, 1], bit 512) by the
// method in pc.flags (see lib/interp.glsl). Not canonicalized.
#include "lib/interp.glsl"

INPUT(0, QuatElem, starts)
INPUT(1, QuatElem, ends)
INPUT(2, RealElem, ts)
OUTPUT(3, QuatElem, result)
STATUS(4)

void main() {
    FOR_EACH_ELEMENT(i)
        VEC4 a, b;
        uint st = quat_check(LOAD4(starts, at(0, i)), a) | quat_check(LOAD4(ends, at(1, i)), b);
        REAL t = ts[at(2, i)].v[0];
        if (nonfinite(t)) st |= ST_NONFINITE;
        if (t < REAL(0) || t > REAL(1)) { st |= ST_CLAMPED; t = clamp(t, REAL(0), REAL(1)); }
        VEC4 q = nan4();
        if ((st & ST_INVALID) == 0u) q = interpolate_unit(a, b, t, pc.flags, st);
        STORE4(result, i, q);
        status_out[i] = st;
    END_ELEMENTS
}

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
        VEC4 ra = LOAD4(starts, at(0, i)), rb = LOAD4(ends, at(1, i));
        REAL t = ts[at(2, i)].v[0];
        VEC4 q = VEC4(0);
        uint st = 0u;
        bool usual = false;
        // Slerp of unit a and b at t in [0, 1], the usual case: status 0
        // and the very result of the general path below, without a branch.
        if ((pc.flags & 15u) == M_SLERP) {
            bool ua = quat_unit(ra), ub = quat_unit(rb);
            bool inside = t >= REAL(0) && t <= REAL(1);
            usual = ua && ub && inside;
            q = slerp(ra, rb, t);
        }
        if (!usual) {
            VEC4 a, b;
            st = quat_check(ra, a) | quat_check(rb, b);
            if (nonfinite(t)) st |= ST_NONFINITE;
            if (t < REAL(0) || t > REAL(1)) { st |= ST_CLAMPED; t = clamp(t, REAL(0), REAL(1)); }
            q = nan4();
            if ((st & ST_INVALID) == 0u) q = interpolate_unit(a, b, t, pc.flags, st);
        }
        STORE4(result, i, q);
        status_out[i] = st;
    END_ELEMENTS
}

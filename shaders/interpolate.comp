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

// The checks of both ends and of t: their status; `a` and `b` come back
// unit (NaN when invalid), `t` clamped to [0, 1].
uint check_ends(VEC4 ra, VEC4 rb, inout REAL t, out VEC4 a, out VEC4 b) {
    uint st = quat_check(ra, a) | quat_check(rb, b);
    if (nonfinite(t)) st |= ST_NONFINITE;
    if (t < REAL(0) || t > REAL(1)) { st |= ST_CLAMPED; t = clamp(t, REAL(0), REAL(1)); }
    return st;
}

void main() {
    // Slerp has a loop of its own (a uniform branch) that holds none of
    // the other methods' code (1.04-1.2x at 4 M). Its usual case, unit a
    // and b at t in [0, 1], gives status 0 and the very result of the
    // general path without a branch.
    if ((pc.flags & 15u) == M_SLERP) {
        FOR_EACH_ELEMENT(i)
            VEC4 ra = LOAD4(starts, at(0, i)), rb = LOAD4(ends, at(1, i));
            REAL t = ts[at(2, i)].v[0];
            bool usual = quat_unit(ra) && quat_unit(rb) && t >= REAL(0) && t <= REAL(1);
            VEC4 q = slerp(ra, rb, t);
            uint st = 0u;
            if (!usual) {
                VEC4 a, b;
                st = check_ends(ra, rb, t, a, b);
                q = (st & ST_INVALID) == 0u ? slerp(a, b, t) : nan4();
            }
            STORE4(result, i, q);
            status_out[i] = st;
        END_ELEMENTS
        return;
    }
    FOR_EACH_ELEMENT(i)
        VEC4 ra = LOAD4(starts, at(0, i)), rb = LOAD4(ends, at(1, i));
        REAL t = ts[at(2, i)].v[0];
        VEC4 a, b;
        uint st = check_ends(ra, rb, t, a, b);
        VEC4 q = nan4();
        if ((st & ST_INVALID) == 0u) q = interpolate_unit(a, b, t, pc.flags, st);
        STORE4(result, i, q);
        status_out[i] = st;
    END_ELEMENTS
}

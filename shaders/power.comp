#version 460
#define ELEMS_PER_INVOCATION 8
// power: q[i]^t[i], the rotation angle scaled by t on q's shortest branch
// (w >= 0, as scipy's Rotation.__pow__). Not canonicalized.
#include "lib/interp.glsl"

INPUT(0, QuatElem, quats)
INPUT(1, RealElem, ts)
OUTPUT(2, QuatElem, result)
STATUS(3)

void main() {
    FOR_EACH_ELEMENT(i)
        VEC4 q;
        uint st = quat_check(LOAD4(quats, at(0, i)), q);
        REAL t = ts[at(1, i)].v[0];
        if (nonfinite(t)) st |= ST_NONFINITE;
        VEC4 r = nan4();
        if ((st & ST_INVALID) == 0u) {
            VEC4 c = quat_canonical(q);
            REAL f, ch;
            power_weights(length(c.xyz), c.w, t, f, ch);
            r = VEC4(c.xyz * f, ch);
        }
        STORE4(result, i, r);
        status_out[i] = st;
    END_ELEMENTS
}

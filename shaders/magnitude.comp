#version 460
#define ELEMS_PER_INVOCATION 8
// magnitude: rotation angle in [0, pi] of q[i], 2 atan2(|v|, |w|) (accurate
// near 0 and pi, unlike 2 acos(w)).
#include "lib/quat.glsl"
#include "lib/trig.glsl"

INPUT(0, QuatElem, quats)
OUTPUT(1, RealElem, result)
STATUS(2)

void main() {
    FOR_EACH_ELEMENT(i)
        VEC4 q;
        uint st = quat_check(LOAD4(quats, at(0, i)), q);
        REAL angle = REAL(2) * atan2_poly(length(q.xyz), abs(q.w));
        result[i].v[0] = (st & ST_INVALID) != 0u ? real_nan() : angle;
        status_out[i] = st;
    END_ELEMENTS
}

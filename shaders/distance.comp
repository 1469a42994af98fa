#version 460
#define ELEMS_PER_INVOCATION 8
// distance: the angle in [0, pi] of the rotation between a[i] and b[i]
// (the magnitude of conj(a) * b), 2 atan2(|v|, |w|) of the normalized inputs.
#include "lib/quat.glsl"
#include "lib/trig.glsl"

INPUT(0, QuatElem, lefts)
INPUT(1, QuatElem, rights)
OUTPUT(2, RealElem, result)
STATUS(3)

void main() {
    FOR_EACH_ELEMENT(i)
        VEC4 qa, qb;
        uint st = quat_check(LOAD4(lefts, at(0, i)), qa) | quat_check(LOAD4(rights, at(1, i)), qb);
        VEC4 d = quat_mul(quat_conj(qa), qb);
        REAL angle = REAL(2) * atan2_poly(length(d.xyz), abs(d.w));
        result[i].v[0] = (st & ST_INVALID) != 0u ? real_nan() : angle;
        status_out[i] = st;
    END_ELEMENTS
}

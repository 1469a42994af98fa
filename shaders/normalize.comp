#version 460
#define ELEMS_PER_INVOCATION 8
// normalize: out[i] = q[i] / |q[i]| (sign kept).
#include "lib/quat.glsl"

INPUT(0, QuatElem, quats)
OUTPUT(1, QuatElem, result)
STATUS(2)

void main() {
    FOR_EACH_ELEMENT(i)
        VEC4 q;
        uint st = quat_check(LOAD4(quats, at(0, i)), q);
        STORE4(result, i, q);
        status_out[i] = st;
    END_ELEMENTS
}

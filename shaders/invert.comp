#version 460
#define ELEMS_PER_INVOCATION 8
// invert: out[i] = conj(normalize(q[i])), the inverse rotation.
#include "lib/quat.glsl"

INPUT(0, QuatElem, quats)
OUTPUT(1, QuatElem, result)
STATUS(2)

void main() {
    FOR_EACH_ELEMENT(i)
        VEC4 q;
        uint st = quat_check(LOAD4(quats, at(0, i)), q);
        STORE4(result, i, (st & ST_INVALID) != 0u ? nan4() : quat_conj(q));
        status_out[i] = st;
    END_ELEMENTS
}

#version 460
#define ELEMS_PER_INVOCATION 8
// compose: out[i] = a[i] * b[i] (Hamilton product of the normalized inputs;
// b is applied first, like scipy's `a * b`).
#include "lib/quat.glsl"

INPUT(0, QuatElem, lefts)
INPUT(1, QuatElem, rights)
OUTPUT(2, QuatElem, result)
STATUS(3)

void main() {
    FOR_EACH_ELEMENT(i)
        VEC4 qa, qb;
        uint st = quat_check(LOAD4(lefts, at(0, i)), qa) | quat_check(LOAD4(rights, at(1, i)), qb);
        STORE4(result, i, (st & ST_INVALID) != 0u ? nan4() : quat_mul(qa, qb));
        status_out[i] = st;
    END_ELEMENTS
}

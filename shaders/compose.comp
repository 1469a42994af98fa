#version 460
// compose: out[i] = a[i] * b[i] (Hamilton product of the normalized inputs;
// b is applied first, like scipy's `a * b`).
#include "lib/quat.glsl"

INPUT(0, QuatElem, a)
INPUT(1, QuatElem, b)
OUTPUT(2, QuatElem, result)
STATUS(3)

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) return;
    VEC4 qa, qb;
    uint st = quat_check(LOAD4(a, at(0, i)), qa) | quat_check(LOAD4(b, at(1, i)), qb);
    STORE4(result, i, (st & ST_INVALID) != 0u ? nan4() : quat_mul(qa, qb));
    status_out[i] = st;
}

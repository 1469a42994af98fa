#version 460
// compose: out[i] = a[i] * b[i] (Hamilton product of the normalized inputs;
// b is applied first, like scipy's `a * b`).
// Packed (lib/packed.glsl): 8 per invocation, status as uvec4 words.
#define ELEMS_PER_INVOCATION 8
#include "lib/quat.glsl"
#include "lib/packed.glsl"

INPUT(0, QuatElem, lefts)
INPUT(1, QuatElem, rights)
OUTPUT(2, QuatElem, result)
STATUS4(3)

void main() {
    FOR_EACH_GROUP(g)
        uint s[4];
        [[unroll]] for (uint j = 0u; j < 4u; j++) {
            uint e = element(g, j);
            VEC4 qa, qb;
            uint st = quat_check(LOAD4(lefts, at(0, e)), qa) | quat_check(LOAD4(rights, at(1, e)), qb);
            if (4u * g + j < pc.count) STORE4(result, e, (st & ST_INVALID) != 0u ? nan4() : quat_mul(qa, qb));
            s[j] = st;
        }
        STORE_STATUS4(g, uvec4(s[0], s[1], s[2], s[3]))
    END_GROUPS
}

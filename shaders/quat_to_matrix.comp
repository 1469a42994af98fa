#version 460
// quat_to_matrix: the row-major rotation matrix of normalize(q[i]).
// Packed (lib/packed.glsl): 8 per invocation, matrices as vec4 words.
#define ELEMS_PER_INVOCATION 8
#include "lib/quat.glsl"
#include "lib/matrix.glsl"
#include "lib/packed.glsl"

INPUT(0, QuatElem, quats)
OUTPUT(1, WORD4, result)
STATUS4(2)

void main() {
    FOR_EACH_GROUP(g)
        VEC3 r0[4], r1[4], r2[4];
        uint s[4];
        [[unroll]] for (uint j = 0u; j < 4u; j++) {
            VEC4 q;
            uint st = quat_check(LOAD4(quats, at(0, element(g, j))), q);
            quat_to_rows(q, r0[j], r1[j], r2[j]);
            if ((st & ST_INVALID) != 0u) { r0[j] = nan3(); r1[j] = nan3(); r2[j] = nan3(); }
            s[j] = st;
        }
        STORE_GROUP9(result, g, r0, r1, r2)
        STORE_STATUS4(g, uvec4(s[0], s[1], s[2], s[3]))
    END_GROUPS
}

#version 460
// matrix_to_quat: canonical unit quaternion of the row-major matrix m[i]
// (largest-pivot method; non-orthogonal input is flagged, not projected).
// Packed (lib/packed.glsl): 8 per invocation, matrices as vec4 words.
#define ELEMS_PER_INVOCATION 8
#include "lib/quat.glsl"
#include "lib/matrix.glsl"
#include "lib/packed.glsl"

INPUT(0, WORD4, matrices)
OUTPUT(1, QuatElem, result)
STATUS4(2)

void main() {
    FOR_EACH_GROUP(g)
        VEC3 r0[4], r1[4], r2[4];
        LOAD_GROUP9(matrices, 0, g, r0, r1, r2)
        uint s[4];
        [[unroll]] for (uint j = 0u; j < 4u; j++) {
            uint st = matrix_check(r0[j], r1[j], r2[j]);
            VEC4 q = (st & ST_INVALID) != 0u ? nan4() : quat_canonical(matrix_to_quat(r0[j], r1[j], r2[j]));
            uint e = 4u * g + j;
            if (e < pc.count) STORE4(result, e, q);
            s[j] = st;
        }
        STORE_STATUS4(g, uvec4(s[0], s[1], s[2], s[3]))
    END_GROUPS
}

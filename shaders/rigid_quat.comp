#version 460
// rigid_quat: out[i] = R(q[i]) p[i] + t[i], q normalized.
// Packed (lib/packed.glsl): 8 points per invocation, points and
// translations as vec4 words.
#define ELEMS_PER_INVOCATION 8
#include "lib/quat.glsl"
#include "lib/packed.glsl"

INPUT(0, WORD4, points)
INPUT(1, QuatElem, quats)
INPUT(2, WORD4, translations)
OUTPUT(3, WORD4, result)
STATUS4(4)

void main() {
    // A broadcast quaternion is checked once per invocation, not per point.
    bool one_q = ((pc.bcast >> 1) & 1u) != 0u;
    VEC4 q1;
    uint st1 = quat_check(LOAD4(quats, 0), q1);
    FOR_EACH_GROUP(g)
        VEC3 p[4];
        LOAD_GROUP3(points, 0, g, p)
        VEC3 t[4];
        LOAD_GROUP3(translations, 2, g, t)
        VEC3 r[4];
        uint s[4];
        [[unroll]] for (uint j = 0u; j < 4u; j++) {
            VEC4 q = q1;
            uint st = st1;
            if (!one_q) st = quat_check(LOAD4(quats, element(g, j)), q);
            if (nonfinite3(p[j]) || nonfinite3(t[j])) st |= ST_NONFINITE;
            r[j] = (st & ST_INVALID) != 0u ? nan3() : quat_rotate(q, p[j]) + t[j];
            s[j] = st;
        }
        STORE_GROUP3(result, g, r)
        STORE_STATUS4(g, uvec4(s[0], s[1], s[2], s[3]))
    END_GROUPS
}

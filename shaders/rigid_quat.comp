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

// This invocation's groups. main passes `one` as a constant where the
// quaternion and the translation are both broadcast, so that case is a
// loop of its own: q1 and t1 read and checked once (status st1), no
// per-point quaternion or translation code, q1's matrix (m0-m2) made
// once. Points rotate by their quaternion's matrix, as in rotate.comp.
void rigid_groups(bool one, VEC4 q1, VEC3 t1, uint st1) {
    bool one_q = one || ((pc.bcast >> 1) & 1u) != 0u;
    VEC3 m0, m1, m2;
    quat_point_rows(q1, m0, m1, m2);
    FOR_EACH_GROUP(g)
        VEC3 p[4];
        LOAD_GROUP3(points, 0, g, p)
        VEC3 t[4] = VEC3[4](t1, t1, t1, t1);
        if (!one) LOAD_GROUP3(translations, 2, g, t)
        VEC3 r[4];
        uint s[4];
        [[unroll]] for (uint j = 0u; j < 4u; j++) {
            VEC3 a0 = m0, a1 = m1, a2 = m2;
            uint st = st1;
            if (!one_q) {
                VEC4 q;
                st = quat_check(LOAD4(quats, element(g, j)), q);
                quat_point_rows(q, a0, a1, a2);
            }
            if (nonfinite3(p[j]) || (!one && nonfinite3(t[j]))) st |= ST_NONFINITE;
            r[j] = (st & ST_INVALID) != 0u ? nan3() : rows_mul(a0, a1, a2, p[j]) + t[j];
            s[j] = st;
        }
        STORE_GROUP3(result, g, r)
        STORE_STATUS4(g, uvec4(s[0], s[1], s[2], s[3]))
    END_GROUPS
}

void main() {
    VEC4 q1;
    uint st1 = quat_check(LOAD4(quats, 0), q1);
    if ((pc.bcast & 6u) == 6u) {
        VEC3 t1 = LOAD4(translations, 0).xyz;
        if (nonfinite3(t1)) st1 |= ST_NONFINITE;
        rigid_groups(true, q1, t1, st1);
    } else {
        rigid_groups(false, q1, VEC3(0), st1);
    }
}

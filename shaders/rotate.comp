#version 460
// rotate: out[i] = q[i] p[i] q[i]*, q normalized (broadcast q for "rotate by one":
// R(q) p).
// Packed (lib/packed.glsl): 8 points per invocation, points as vec4 words.
#define ELEMS_PER_INVOCATION 8
#include "lib/quat.glsl"
#include "lib/packed.glsl"

INPUT(0, WORD4, points)
INPUT(1, QuatElem, quats)
OUTPUT(2, WORD4, result)
STATUS4(3)

// This invocation's groups. main passes `one_q` as a constant, so each
// call is a loop of its own: with one quaternion (q1, checked once, its
// status st1) the loop holds no per-point quaternion code, and rotates by
// q1's matrix (rows m0-m2, made once): 15 operations a point where q p q*
// takes 27, which lavapipe's code here is bound by (rotate-by-one
// 1.05-1.44x at 16 M, docs/performance-notes.md).
void rotate_groups(bool one_q, VEC4 q1, uint st1) {
    VEC3 m0, m1, m2;
    quat_to_rows(q1, m0, m1, m2);
    FOR_EACH_GROUP(g)
        VEC3 p[4];
        LOAD_GROUP3(points, 0, g, p)
        VEC3 r[4];
        uint s[4];
        [[unroll]] for (uint j = 0u; j < 4u; j++) {
            VEC4 q = q1;
            uint st = st1;
            if (!one_q) st = quat_check(LOAD4(quats, element(g, j)), q);
            if (nonfinite3(p[j])) st |= ST_NONFINITE;
            r[j] = (st & ST_INVALID) != 0u ? nan3() : (one_q ? rows_mul(m0, m1, m2, p[j]) : quat_rotate(q, p[j]));
            s[j] = st;
        }
        STORE_GROUP3(result, g, r)
        STORE_STATUS4(g, uvec4(s[0], s[1], s[2], s[3]))
    END_GROUPS
}

void main() {
    VEC4 q1;
    uint st1 = quat_check(LOAD4(quats, 0), q1);
    if (((pc.bcast >> 1) & 1u) != 0u) rotate_groups(true, q1, st1);
    else rotate_groups(false, q1, st1);
}

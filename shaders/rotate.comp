#version 460
// rotate: out[i] = q[i] p[i] q[i]*, q normalized (broadcast q for "rotate by one"),
// as the matrix of q times p.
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
// status st1) the loop holds no per-point quaternion code. Points rotate
// by their quaternion's matrix (quat_point_rows), made once for q1 (15
// operations a point where q p q* took 27: rotate-by-one 1.16x in
// medians, docs/performance-notes.md) and per point otherwise (no slower
// than q p q*), so that a point's result does not depend on whether its
// quaternion was broadcast (a streamed chunk of one element is not).
void rotate_groups(bool one_q, VEC4 q1, uint st1) {
    VEC3 m0, m1, m2;
    quat_point_rows(q1, m0, m1, m2);
    FOR_EACH_GROUP(g)
        VEC3 p[4];
        LOAD_GROUP3(points, 0, g, p)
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
            if (nonfinite3(p[j])) st |= ST_NONFINITE;
            r[j] = (st & ST_INVALID) != 0u ? nan3() : rows_mul(a0, a1, a2, p[j]);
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

#version 460
// rigid_matrix: out[i] = M[i] p[i] + t[i], M row-major, applied as given
// (a non-orthogonal M is flagged, not corrected).
// Packed (lib/packed.glsl): 8 points per invocation, points,
// translations and matrices as vec4 words.
#define ELEMS_PER_INVOCATION 8
#include "lib/matrix.glsl"
#include "lib/packed.glsl"

INPUT(0, WORD4, points)
INPUT(1, WORD4, matrices)
INPUT(2, WORD4, translations)
OUTPUT(3, WORD4, result)
STATUS4(4)

// This invocation's groups. main passes `one` as a constant where the
// matrix and the translation are both broadcast, so that case is a loop
// of its own: m0-m2 and t1 read and checked once (status st1), no
// per-point matrix or translation code.
void rigid_groups(bool one, VEC3 m0, VEC3 m1, VEC3 m2, VEC3 t1, uint st1) {
    bool one_m = one || ((pc.bcast >> 1) & 1u) != 0u;
    FOR_EACH_GROUP(g)
        VEC3 p[4];
        LOAD_GROUP3(points, 0, g, p)
        VEC3 t[4] = VEC3[4](t1, t1, t1, t1);
        if (!one) LOAD_GROUP3(translations, 2, g, t)
        VEC3 a0[4] = VEC3[4](m0, m0, m0, m0);
        VEC3 a1[4] = VEC3[4](m1, m1, m1, m1);
        VEC3 a2[4] = VEC3[4](m2, m2, m2, m2);
        if (!one_m) LOAD_GROUP9(matrices, 1, g, a0, a1, a2)
        VEC3 r[4];
        uint s[4];
        [[unroll]] for (uint j = 0u; j < 4u; j++) {
            VEC3 r0 = a0[j], r1 = a1[j], r2 = a2[j];
            uint st = one_m ? st1 : matrix_check(r0, r1, r2);
            if (nonfinite3(p[j]) || (!one && nonfinite3(t[j]))) st |= ST_NONFINITE;
            VEC3 o = VEC3(dot(r0, p[j]), dot(r1, p[j]), dot(r2, p[j])) + t[j];
            r[j] = (st & ST_INVALID) != 0u ? nan3() : o;
            s[j] = st;
        }
        STORE_GROUP3(result, g, r)
        STORE_STATUS4(g, uvec4(s[0], s[1], s[2], s[3]))
    END_GROUPS
}

void main() {
    // A broadcast matrix is read and checked once per invocation.
    VEC3 m0, m1, m2;
    LOAD_ONE9(matrices, m0, m1, m2)
    uint st1 = matrix_check(m0, m1, m2);
    if ((pc.bcast & 6u) == 6u) {
        VEC3 t1 = LOAD4(translations, 0).xyz;
        if (nonfinite3(t1)) st1 |= ST_NONFINITE;
        rigid_groups(true, m0, m1, m2, t1, st1);
    } else {
        rigid_groups(false, m0, m1, m2, VEC3(0), st1);
    }
}

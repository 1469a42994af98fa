#version 460
#define ELEMS_PER_INVOCATION 8
// rigid_matrix: out[i] = M[i] p[i] + t[i], M row-major, applied as given
// (a non-orthogonal M is flagged, not corrected).
#include "lib/matrix.glsl"

INPUT(0, Vec3Elem, points)
INPUT(1, Mat3Elem, matrices)
INPUT(2, Vec3Elem, translations)
OUTPUT(3, Vec3Elem, result)
STATUS(4)

void main() {
    FOR_EACH_ELEMENT(i)
        VEC3 p = LOAD3(points, at(0, i));
        VEC3 t = LOAD3(translations, at(2, i));
        VEC3 r0, r1, r2;
        uint j = at(1, i);
        LOAD_ROWS(matrices, j, r0, r1, r2)
        uint st = matrix_check(r0, r1, r2);
        if (nonfinite3(p) || nonfinite3(t)) st |= ST_NONFINITE;
        VEC3 o = VEC3(dot(r0, p), dot(r1, p), dot(r2, p)) + t;
        STORE3(result, i, (st & ST_INVALID) != 0u ? nan3() : o);
        status_out[i] = st;
    END_ELEMENTS
}

#version 460
#define ELEMS_PER_INVOCATION 8
// matrix_to_quat: canonical unit quaternion of the row-major matrix m[i]
// (largest-pivot method; non-orthogonal input is flagged, not projected).
#include "lib/quat.glsl"
#include "lib/matrix.glsl"

INPUT(0, Mat3Elem, matrices)
OUTPUT(1, QuatElem, result)
STATUS(2)

void main() {
    FOR_EACH_ELEMENT(i)
        VEC3 r0, r1, r2;
        uint j = at(0, i);
        LOAD_ROWS(matrices, j, r0, r1, r2)
        uint st = matrix_check(r0, r1, r2);
        VEC4 q = (st & ST_INVALID) != 0u ? nan4() : quat_canonical(matrix_to_quat(r0, r1, r2));
        STORE4(result, i, q);
        status_out[i] = st;
    END_ELEMENTS
}

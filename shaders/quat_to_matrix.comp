#version 460
#define ELEMS_PER_INVOCATION 8
// quat_to_matrix: the row-major rotation matrix of normalize(q[i]).
#include "lib/quat.glsl"
#include "lib/matrix.glsl"

INPUT(0, QuatElem, quats)
OUTPUT(1, Mat3Elem, result)
STATUS(2)

void main() {
    FOR_EACH_ELEMENT(i)
        VEC4 q;
        uint st = quat_check(LOAD4(quats, at(0, i)), q);
        VEC3 r0, r1, r2;
        quat_to_rows(q, r0, r1, r2);
        if ((st & ST_INVALID) != 0u) { r0 = nan3(); r1 = nan3(); r2 = nan3(); }
        STORE_ROWS(result, i, r0, r1, r2)
        status_out[i] = st;
    END_ELEMENTS
}

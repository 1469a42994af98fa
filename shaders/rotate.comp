#version 460
// rotate: out[i] = q[i] p[i] q[i]*, q normalized (broadcast q for "rotate by one").
#include "lib/quat.glsl"

INPUT(0, Vec3Elem, points)
INPUT(1, QuatElem, quats)
OUTPUT(2, Vec3Elem, result)
STATUS(3)

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) return;
    VEC3 p = LOAD3(points, at(0, i));
    VEC4 q;
    uint st = quat_check(LOAD4(quats, at(1, i)), q);
    if (nonfinite3(p)) st |= ST_NONFINITE;
    STORE3(result, i, (st & ST_INVALID) != 0u ? nan3() : quat_rotate(q, p));
    status_out[i] = st;
}

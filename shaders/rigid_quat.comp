#version 460
// rigid_quat: out[i] = R(q[i]) p[i] + t[i], q normalized.
#include "lib/quat.glsl"

INPUT(0, Vec3Elem, points)
INPUT(1, QuatElem, quats)
INPUT(2, Vec3Elem, translations)
OUTPUT(3, Vec3Elem, result)
STATUS(4)

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) return;
    VEC3 p = LOAD3(points, at(0, i));
    VEC3 t = LOAD3(translations, at(2, i));
    VEC4 q;
    uint st = quat_check(LOAD4(quats, at(1, i)), q);
    if (nonfinite3(p) || nonfinite3(t)) st |= ST_NONFINITE;
    STORE3(result, i, (st & ST_INVALID) != 0u ? nan3() : quat_rotate(q, p) + t);
    status_out[i] = st;
}

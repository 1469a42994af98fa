#version 460
#define ELEMS_PER_INVOCATION 8
// convert_quat_mat3: quaternions or axis-angle to matrices, as pc.flags says
// (see lib/rep.glsl).
#define IN_W 4
#define OUT_W 9
#include "lib/convert_kernel.glsl"

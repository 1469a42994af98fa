#version 460
#define ELEMS_PER_INVOCATION 8
// convert_mat3_quat: matrices to quaternions or axis-angle, as pc.flags says
// (see lib/rep.glsl).
#define IN_W 9
#define OUT_W 4
#include "lib/convert_kernel.glsl"

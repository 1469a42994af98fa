#version 460
// convert_mat3_quat: matrices to quaternions or axis-angle, as pc.flags says
// (see lib/rep.glsl).
#define IN_W 9
#define OUT_W 4
#include "lib/convert_kernel.glsl"

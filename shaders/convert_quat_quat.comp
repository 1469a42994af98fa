#version 460
#define ELEMS_PER_INVOCATION 8
// convert_quat_quat: quaternions or axis-angle to quaternions or axis-angle, as pc.flags says
// (see lib/rep.glsl).
#define IN_W 4
#define OUT_W 4
#include "lib/convert_kernel.glsl"

#version 460
#define ELEMS_PER_INVOCATION 8
// convert_mat3_mat3: matrices to matrices, as pc.flags says
// (see lib/rep.glsl).
#define IN_W 9
#define OUT_W 9
#include "lib/convert_kernel.glsl"

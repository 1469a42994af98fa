#version 460
#define ELEMS_PER_INVOCATION 8
// convert_vec3_mat3: rotation vectors or Euler angles to matrices, as pc.flags says
// (see lib/rep.glsl).
#define IN_W 3
#define OUT_W 9
#include "lib/convert_kernel.glsl"

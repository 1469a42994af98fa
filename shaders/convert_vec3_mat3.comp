#version 460
// convert_vec3_mat3: rotation vectors or Euler angles to matrices, as pc.flags says
// (see lib/rep.glsl).
#define IN_W 3
#define OUT_W 9
#include "lib/convert_kernel.glsl"

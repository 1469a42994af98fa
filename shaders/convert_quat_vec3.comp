#version 460
#define ELEMS_PER_INVOCATION 8
// convert_quat_vec3: quaternions or axis-angle to rotation vectors or Euler angles, as pc.flags says
// (see lib/rep.glsl).
#define IN_W 4
#define OUT_W 3
#include "lib/convert_kernel.glsl"

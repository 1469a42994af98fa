#version 460
// sample: keyframe tracks sampled to quaternions (see lib/sample.glsl).
#define ELEMS_PER_INVOCATION 16
#include "lib/sample.glsl"

#version 460
// sample: keyframe tracks sampled to quaternions (see lib/sample.glsl).
#include "lib/sample.glsl"

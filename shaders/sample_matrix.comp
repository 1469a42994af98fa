#version 460
// sample_matrix: keyframe tracks sampled to row-major matrices in the same
// dispatch (see lib/sample.glsl).
#define SAMPLE_MATRIX
#include "lib/matrix.glsl"
#include "lib/sample.glsl"

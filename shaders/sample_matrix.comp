#version 460
// sample_matrix: keyframe tracks sampled to row-major matrices in the same
// dispatch (see lib/sample.glsl).
#define SAMPLE_MATRIX
#define ELEMS_PER_INVOCATION 16
#include "lib/matrix.glsl"
#include "lib/sample.glsl"

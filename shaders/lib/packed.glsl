// Packed kernels: 3-vectors (points, translations) are bound as arrays of
// vec4 words, 4 elements in 3 words, and the status as uvec4 words, one per
// group of 4 elements. Each invocation handles GROUPS groups, block-strided
// over its workgroup (lane l of workgroup w takes groups
// w * GROUPS * 256 + l, then + 256, ...), so the 8 lanes lavapipe runs as
// one SIMD vector read neighbouring words.
//
// A kernel's `#define ELEMS_PER_INVOCATION N` (a multiple of 4) comes
// before its includes. build.rs reads that line from the kernel's source
// and marks the kernel packed from its uvec4 status; the host sizes the
// dispatch by N and rounds every binding's byte range up to a whole vec4
// word (src/vk: `binding_bytes`); the tail group of a chunk reads and
// writes only the words that exist. Words go through LOAD4 and STORE4
// (two 64-bit halves in the addressed f32 variant, common.glsl).
//
// Measured on lavapipe (Mesa 25, 2 cores): bound, one whole vector load
// per lane costs far less than three or four scalar ones (bounds-checked
// per scalar), and 32 points per invocation were best; addressed, 8 points
// per invocation beat 32 (rotate 1.2x, rigid_quat 1.3x, rotate-by-one the
// same or better), which both variants now use.
#ifndef ORIENT_PACKED_GLSL
#define ORIENT_PACKED_GLSL
#include "common.glsl"

#define GROUPS (ELEMS_PER_INVOCATION / 4)
#ifdef WORDS64
#define STATUS4(B) BLOCK(B, , StatusBuffer, Word4, status_out4)
#define STORE_STATUS4(G, S) { status_out4[G] = bits_word(S); }
#else
#define STATUS4(B) BLOCK(B, , StatusBuffer, uvec4, status_out4)
#define STORE_STATUS4(G, S) { status_out4[G] = (S); }
#endif

// Vec4 words that hold the chunk's 3-vectors.
uint packed_words() { return (3u * pc.count + 3u) / 4u; }

// Element j of group g, clamped into the chunk (for per-element reads of
// the tail group's missing lanes, whose results land in padding).
uint element(uint g, uint j) { return min(4u * g + j, pc.count - 1u); }

// Runs its body for each group G of this invocation.
#define FOR_EACH_GROUP(G) \
    uint groups_ = (pc.count + 3u) / 4u; \
    uint base_ = gl_WorkGroupID.x * (uint(GROUPS) * gl_WorkGroupSize.x) + gl_LocalInvocationID.x; \
    [[unroll]] for (uint k_ = 0u; k_ < uint(GROUPS); k_++) { \
        uint G = base_ + k_ * gl_WorkGroupSize.x; \
        if (G >= groups_) break;
#define END_GROUPS }

// The 4 3-vectors of group G of binding K (all equal when K is broadcast).
#define LOAD_GROUP3(BUF, K, G, P) \
    if (((pc.bcast >> K) & 1u) != 0u) { \
        VEC3 one_ = LOAD4(BUF, 0).xyz; \
        P[0] = one_; P[1] = one_; P[2] = one_; P[3] = one_; \
    } else { \
        uint w_ = 3u * (G); \
        uint nw_ = packed_words(); \
        VEC4 a_ = LOAD4(BUF, w_); \
        VEC4 b_ = VEC4(0); \
        VEC4 c_ = VEC4(0); \
        if (w_ + 2u < nw_) { b_ = LOAD4(BUF, w_ + 1u); c_ = LOAD4(BUF, w_ + 2u); } \
        else if (w_ + 1u < nw_) { b_ = LOAD4(BUF, w_ + 1u); } \
        P[0] = a_.xyz; P[1] = VEC3(a_.w, b_.xy); P[2] = VEC3(b_.zw, c_.x); P[3] = c_.yzw; \
    }

// Writes the 4 3-vectors R of group G (only the words that exist).
#define STORE_GROUP3(BUF, G, R) { \
        uint w_ = 3u * (G); \
        uint nw_ = packed_words(); \
        STORE4(BUF, w_, VEC4(R[0], R[1].x)) \
        if (w_ + 1u < nw_) STORE4(BUF, w_ + 1u, VEC4(R[1].yz, R[2].xy)) \
        if (w_ + 2u < nw_) STORE4(BUF, w_ + 2u, VEC4(R[2].z, R[3])) \
    }

#endif

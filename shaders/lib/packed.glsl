// Packed kernels: 3-vectors (points, translations) and matrices are bound
// as arrays of vec4 words, 4 elements in 3 words (matrices: in 9), and the
// status as uvec4 words, one per group of 4 elements. Each invocation
// handles GROUPS groups per unit of the element loop, block-strided (lane
// l of a unit takes its groups l, then + the unit's lanes, ...; see
// BLOCK_STRIDED in common.glsl), so the 8 lanes lavapipe runs as one SIMD
// vector read neighbouring words.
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

// Vec4 words that hold the chunk's elements of `width` scalars (3-vectors:
// 3, matrices: 9).
uint packed_words(uint width) { return (width * pc.count + 3u) / 4u; }

// Element j of group g, clamped into the chunk (for per-element reads of
// the tail group's missing lanes, whose results land in padding).
uint element(uint g, uint j) { return min(4u * g + j, pc.count - 1u); }

// Runs its body for each group G of this invocation.
#define FOR_EACH_GROUP(G) BLOCK_STRIDED(G, GROUPS, (pc.count + 3u) / 4u)
#define END_GROUPS }

// The rows of the one matrix in words 0-2 of binding BUF (a broadcast one).
#define LOAD_ONE9(BUF, R0, R1, R2) { \
        VEC4 a_ = LOAD4(BUF, 0), b_ = LOAD4(BUF, 1), c_ = LOAD4(BUF, 2); \
        R0 = a_.xyz; R1 = VEC3(a_.w, b_.xy); R2 = VEC3(b_.zw, c_.x); \
    }

// The 4 3-vectors of group G of binding K (all equal when K is broadcast).
#define LOAD_GROUP3(BUF, K, G, P) \
    if (((pc.bcast >> K) & 1u) != 0u) { \
        VEC3 one_ = LOAD4(BUF, 0).xyz; \
        P[0] = one_; P[1] = one_; P[2] = one_; P[3] = one_; \
    } else { \
        uint w_ = 3u * (G); \
        uint nw_ = packed_words(3u); \
        VEC4 a_ = LOAD4(BUF, w_); \
        VEC4 b_ = VEC4(0); \
        VEC4 c_ = VEC4(0); \
        if (w_ + 2u < nw_) { b_ = LOAD4(BUF, w_ + 1u); c_ = LOAD4(BUF, w_ + 2u); } \
        else if (w_ + 1u < nw_) { b_ = LOAD4(BUF, w_ + 1u); } \
        P[0] = a_.xyz; P[1] = VEC3(a_.w, b_.xy); P[2] = VEC3(b_.zw, c_.x); P[3] = c_.yzw; \
    }

// The 4 matrices of group G of binding K, 4 matrices (36 scalars) in 9
// words, as rows R0[j], R1[j], R2[j] (all equal when K is broadcast: its
// one matrix is words 0-2). The tail group's missing words repeat the last
// one (no branch per word): they fill lanes whose results land nowhere.
// Measured: packing matrices pays where they are written (quat_to_matrix
// 1.2-1.3x) and, once the pivot was picked by selects, where they are read
// (matrix_to_quat 1.1-1.15x; rigid_matrix about the same either way).
#define LOAD_GROUP9(BUF, K, G, R0, R1, R2) \
    if (((pc.bcast >> K) & 1u) != 0u) { \
        VEC3 r0_, r1_, r2_; \
        LOAD_ONE9(BUF, r0_, r1_, r2_) \
        R0[0] = r0_; R0[1] = r0_; R0[2] = r0_; R0[3] = r0_; \
        R1[0] = r1_; R1[1] = r1_; R1[2] = r1_; R1[3] = r1_; \
        R2[0] = r2_; R2[1] = r2_; R2[2] = r2_; R2[3] = r2_; \
    } else { \
        uint w_ = 9u * (G); \
        uint nw_ = packed_words(9u); \
        REAL m_[36]; \
        [[unroll]] for (uint k_ = 0u; k_ < 9u; k_++) { \
            VEC4 x_ = LOAD4(BUF, min(w_ + k_, nw_ - 1u)); \
            m_[4u * k_] = x_.x; m_[4u * k_ + 1u] = x_.y; m_[4u * k_ + 2u] = x_.z; m_[4u * k_ + 3u] = x_.w; \
        } \
        [[unroll]] for (uint j_ = 0u; j_ < 4u; j_++) { \
            R0[j_] = VEC3(m_[9u * j_], m_[9u * j_ + 1u], m_[9u * j_ + 2u]); \
            R1[j_] = VEC3(m_[9u * j_ + 3u], m_[9u * j_ + 4u], m_[9u * j_ + 5u]); \
            R2[j_] = VEC3(m_[9u * j_ + 6u], m_[9u * j_ + 7u], m_[9u * j_ + 8u]); \
        } \
    }

// Writes the 4 matrices (rows R0[j], R1[j], R2[j]) of group G, 9 words
// (only the words that exist).
#define STORE_GROUP9(BUF, G, R0, R1, R2) { \
        REAL m_[36]; \
        [[unroll]] for (uint j_ = 0u; j_ < 4u; j_++) { \
            uint e_ = 9u * j_; \
            m_[e_] = R0[j_].x; m_[e_ + 1u] = R0[j_].y; m_[e_ + 2u] = R0[j_].z; \
            m_[e_ + 3u] = R1[j_].x; m_[e_ + 4u] = R1[j_].y; m_[e_ + 5u] = R1[j_].z; \
            m_[e_ + 6u] = R2[j_].x; m_[e_ + 7u] = R2[j_].y; m_[e_ + 8u] = R2[j_].z; \
        } \
        uint w_ = 9u * (G); \
        uint nw_ = packed_words(9u); \
        [[unroll]] for (uint k_ = 0u; k_ < 9u; k_++) { \
            if (w_ + k_ < nw_) \
                STORE4(BUF, w_ + k_, VEC4(m_[4u * k_], m_[4u * k_ + 1u], m_[4u * k_ + 2u], m_[4u * k_ + 3u])) \
        } \
    }

// Writes the 4 3-vectors R of group G (only the words that exist).
#define STORE_GROUP3(BUF, G, R) { \
        uint w_ = 3u * (G); \
        uint nw_ = packed_words(3u); \
        STORE4(BUF, w_, VEC4(R[0], R[1].x)) \
        if (w_ + 1u < nw_) STORE4(BUF, w_ + 1u, VEC4(R[1].yz, R[2].xy)) \
        if (w_ + 2u < nw_) STORE4(BUF, w_ + 2u, VEC4(R[2].z, R[3])) \
    }

#endif

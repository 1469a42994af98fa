// Shared prelude of every orient kernel: precision, element layouts,
// push constants, broadcasting and the status bits.
//
// Each kernel is compiled twice from the same source: once as is (f32) and
// once with ORIENT_F64 defined (f64). Elements are structs of scalars so that
// std430 packs them tightly (a point is 3 scalars, a quaternion 4, a matrix 9
// in row-major order) and so that build.rs can reflect each binding's
// element width from the SPIR-V array stride.
#ifndef ORIENT_COMMON_GLSL
#define ORIENT_COMMON_GLSL

#extension GL_EXT_control_flow_attributes : enable
// Subgroup broadcasts: core Vulkan 1.1, in the addressed variants (the
// element loop's claims, below; the engine runs those only where the
// device offers ballot) and in the kernels with tables (sample.glsl).
#extension GL_KHR_shader_subgroup_basic : enable
#extension GL_KHR_shader_subgroup_ballot : enable

#ifdef ORIENT_F64
#define REAL double
#define VEC2 dvec2
#define VEC3 dvec3
#define VEC4 dvec4
#define MAT3 dmat3
#else
#define REAL float
#define VEC2 vec2
#define VEC3 vec3
#define VEC4 vec4
#define MAT3 mat3
#endif

// One workgroup size for every kernel; the host reads it back from the SPIR-V.
layout(local_size_x = 256, local_size_y = 1, local_size_z = 1) in;

// count: elements in this chunk; bcast: bit k set when binding k holds one
// element shared by all; flags: kernel-specific options; first: index of the
// chunk's first element in the whole job (for kernels with tables).
//
// Addressed variant (ORIENT_ADDRESS, compiled by build.rs beside the bound
// one from the same source): the push constants also carry the address of
// the chunk's claim counter (claims, 0 for fixed shares; see
// BLOCK_STRIDED) and each binding's buffer device address (binding k at
// addr[k]; addresses as two 32-bit halves, low first), and
// the bindings are buffer references instead of descriptors, with each
// binding's length in elements at len[k] (a buffer reference's runtime
// array has no length()). lavapipe (Mesa 25.0) accesses a storage buffer
// one lane and one scalar at a time, each bounds checked, but gathers and
// scatters through buffer references with vector instructions (measured:
// rotate-by-one 1.6-1.7x, quat_to_matrix 1.25-1.5x).
#ifdef ORIENT_ADDRESS
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require
layout(push_constant) uniform Push {
    uint count;
    uint bcast;
    uint flags;
    uint first;
    uvec2 claims;
    uvec2 addr[ORIENT_BINDINGS];
    uint len[ORIENT_BINDINGS];
} pc;
// The chunk's claim counter (see BLOCK_STRIDED), zeroed by the host.
layout(buffer_reference, std430, buffer_reference_align = 4) buffer Claims { uint next; };
#else
layout(push_constant) uniform Push {
    uint count;
    uint bcast;
    uint flags;
    uint first;
} pc;
#endif

struct Vec3Elem { REAL v[3]; };
// A quaternion is one 16-byte (f64: 32-byte) vector: std430 packs a vec4
// array tightly, and lavapipe loads a whole vector per lane far faster than
// four scalars (measured: a quaternion copy kernel 94 -> 164 M/s).
//
// Addressed f32 (WORDS64): 4-scalar words are read and written as two
// 64-bit halves, since lavapipe gathers and scatters a 64-bit element for
// the cost of a 32-bit one: half the accesses per quaternion or packed
// word. Bound, and in f64, a word is a VEC4. Code reads and writes words
// through LOAD4 and STORE4 (STORE_STATUS4 for packed status) only.
#if defined(ORIENT_ADDRESS) && !defined(ORIENT_F64)
#define WORDS64
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
struct Word4 { uint64_t lo; uint64_t hi; };
#define WORD4 Word4
#else
#define WORD4 VEC4
#endif
#define QuatElem WORD4
struct Mat3Elem { REAL v[9]; };
struct RealElem { REAL v[1]; };

// Bindings: BLOCK(B, access, block name, element type, array name). Bound,
// the array is a global; addressed, the block is a buffer reference type
// and build.rs defines the array's name as `Block(pc.addr[B]).v`, so a
// kernel's code reads the same in both variants.
#ifdef ORIENT_ADDRESS
#define BLOCK(B, ACCESS, BLOCK_NAME, T, NAME) \
    layout(buffer_reference, std430, buffer_reference_align = 4) ACCESS buffer BLOCK_NAME { T v[]; };
#else
#define BLOCK(B, ACCESS, BLOCK_NAME, T, NAME) \
    layout(std430, binding = B) ACCESS buffer BLOCK_NAME { T NAME[]; };
#endif
// The elements in binding B, whose array is NAME.
#ifdef ORIENT_ADDRESS
#define LENGTH(NAME, B) pc.len[B]
#else
#define LENGTH(NAME, B) uint(NAME.length())
#endif
#define INPUT(B, T, NAME) BLOCK(B, readonly, Input##B, T, NAME)
#define OUTPUT(B, T, NAME) BLOCK(B, , Output##B, T, NAME)
#define STATUS(B) BLOCK(B, , StatusBuffer, uint, status_out)
// Tables: bound whole in every chunk, after the status buffer.
#define TABLE(B, T, NAME) BLOCK(B, readonly, Table##B, T, NAME)
#define INDEX_TABLE(B, NAME) BLOCK(B, readonly, Table##B, uint, NAME)

// The element loop of a kernel's main(): FOR_EACH_ELEMENT(i) body
// END_ELEMENTS runs the body for each of the invocation's elements,
// ELEMS_PER_INVOCATION of them per unit (defined by the kernel before its
// includes; build.rs reads it and the host sizes the dispatch by it).
// Several elements per invocation spread lavapipe's per-invocation cost
// (addressed kernels 1.2-1.6x at 8, 4 about the same, slerp unchanged);
// lavapipe's x86 code keeps it a loop (eight guarded calls unrolled by
// hand measured 1.0-1.1x for slerp, 0.85-0.9x for matrix_to_quat).
#ifndef ELEMS_PER_INVOCATION
#define ELEMS_PER_INVOCATION 1
#endif
// BLOCK_STRIDED, the loop itself: index I takes the invocation's PER
// indices per unit below COUNT (packed.glsl's FOR_EACH_GROUP runs it over
// groups). A unit is W * PER indices, block-strided so that neighbouring
// lanes take neighbouring indices: lane l of unit u takes u * W * PER + l,
// then + W, ... With fixed shares (the bound variant, or a claims address
// of 0: GPUs) a unit is a workgroup's (W = 256), workgroup w takes unit w
// and the host dispatches one workgroup per unit (no grid stride:
// gl_NumWorkGroups would need a constant buffer of its own in naga's HLSL).
// Claiming (the addressed variant on a CPU device), a unit is a
// subgroup's (W = its size, 8 on lavapipe), and each subgroup claims
// CLAIM_UNITS units at a time from the chunk's counter (one atomic per
// claim, broadcast) until none are left; this needs full subgroups of one
// size that reconverge after the innermost loop, as lavapipe's SIMD lanes
// are (GPUs keep fixed shares by default). lavapipe splits a dispatch's
// workgroups into one fixed share per thread, so a core the machine slows
// down held up every dispatch; claimed, it is left fewer units (measured
// at 16 M on 2 cores: slerp 1.6x, matrix_to_quat 1.1-1.35x, rotate
// 1.05-1.2x; with another process busy on one core, rotate-by-one 1.3x).
#define CLAIM_UNITS 64u
#ifdef ORIENT_ADDRESS
bool claiming_() { return pc.claims != uvec2(0u); }
// The next claim of this subgroup (the same for all its lanes).
uint claim_() {
    uint c = 0u;
    if (gl_SubgroupInvocationID == subgroupBroadcastFirst(gl_SubgroupInvocationID))
        c = atomicAdd(Claims(pc.claims).next, 1u);
    return subgroupBroadcastFirst(c);
}
// The loop's lane and the lanes of a unit.
uint unit_lane_(bool claiming) { return claiming ? gl_SubgroupInvocationID : gl_LocalInvocationID.x; }
uint unit_width_(bool claiming) { return claiming ? gl_SubgroupSize : gl_WorkGroupSize.x; }
#else
bool claiming_() { return false; }
uint claim_() { return 0u; }
uint unit_lane_(bool claiming) { return gl_LocalInvocationID.x; }
uint unit_width_(bool claiming) { return gl_WorkGroupSize.x; }
#endif
#define BLOCK_STRIDED(I, PER, COUNT) \
    bool claiming_k_ = claiming_(); \
    uint lane_ = unit_lane_(claiming_k_); \
    uint width_ = unit_width_(claiming_k_); \
    uint runs_ = claiming_k_ ? CLAIM_UNITS : 1u; \
    uint units_ = ((COUNT) + width_ * uint(PER) - 1u) / (width_ * uint(PER)); \
    for (uint c_ = claiming_k_ ? claim_() : gl_WorkGroupID.x; c_ * runs_ < units_; \
         c_ = claiming_k_ ? claim_() : units_) \
    for (uint u_ = c_ * runs_; u_ < min(c_ * runs_ + runs_, units_); u_++) \
    [[unroll]] for (uint k_ = 0u; k_ < uint(PER); k_++) { \
        uint I = (u_ * uint(PER) + k_) * width_ + lane_; \
        if (I >= (COUNT)) break;
// The first index of I's run of neighbouring lanes (the same for all of them).
#define RUN_START(I) ((I) - lane_)
#define FOR_EACH_ELEMENT(I) BLOCK_STRIDED(I, ELEMS_PER_INVOCATION, pc.count)
#define END_ELEMENTS }

// Index into binding k for element i (0 when k is broadcast).
uint at(uint k, uint i) { return ((pc.bcast >> k) & 1u) != 0u ? 0u : i; }

#define LOAD3(BUF, J) VEC3(BUF[J].v[0], BUF[J].v[1], BUF[J].v[2])
#define STORE3(BUF, J, X) { VEC3 s_ = (X); BUF[J].v[0] = s_.x; BUF[J].v[1] = s_.y; BUF[J].v[2] = s_.z; }
#ifdef WORDS64
uvec4 word_bits(Word4 w) { return uvec4(unpackUint2x32(w.lo), unpackUint2x32(w.hi)); }
Word4 bits_word(uvec4 x) { return Word4(packUint2x32(x.xy), packUint2x32(x.zw)); }
#define LOAD4(BUF, J) uintBitsToFloat(word_bits(BUF[J]))
#define STORE4(BUF, J, X) { BUF[J] = bits_word(floatBitsToUint(X)); }
#else
#define LOAD4(BUF, J) (BUF[J])
#define STORE4(BUF, J, X) { BUF[J] = (X); }
#endif

// Status bits: the same values as `orient::status` on the host.
const uint ST_NONFINITE = 1u;
const uint ST_ZERO_NORM = 2u;
const uint ST_NON_UNIT = 4u;
const uint ST_NON_ORTHOGONAL = 8u;
const uint ST_REFLECTION = 16u;
const uint ST_SINGULAR = 32u;
const uint ST_GIMBAL_LOCK = 64u;
const uint ST_DEGENERATE = 128u;
const uint ST_INVALID = ST_NONFINITE | ST_ZERO_NORM | ST_REFLECTION | ST_SINGULAR | 256u;

// Thresholds, mirrored in src/status.rs. A quaternion is zero-norm when
// |q|^2 < ZERO_NORM2 and non-unit when | |q|^2 - 1 | > UNIT_TOL. A matrix is
// singular when |det| < SINGULAR_TOL, a reflection when det < 0, and
// non-orthogonal when max |(M^T M - I)_ij| > ORTHO_TOL.
const REAL ZERO_NORM2 = REAL(1e-24);
const REAL SINGULAR_TOL = REAL(1e-6);
#ifdef ORIENT_F64
const REAL UNIT_TOL = REAL(1e-12);
const REAL ORTHO_TOL = REAL(1e-9);
#else
const REAL UNIT_TOL = REAL(1e-5);
const REAL ORTHO_TOL = REAL(1e-4);
#endif
// Whether |v|^2 = n2 is unit within UNIT_TOL (false for NaN or infinity).
bool unit_norm2(REAL n2) { return abs(n2 - REAL(1)) <= UNIT_TOL; }

// NaN is built at run time (from a push constant, masked to 0):
// glslang would fold a constant NaN into a literal, which naga rejects.
// Non-finite test without isnan/isinf (which WGSL lacks, so naga could not
// export the kernels): NaN fails every comparison, and infinity exceeds the
// largest finite value.
#ifdef ORIENT_F64
REAL real_nan() { return double(uintBitsToFloat(0x7fc00000u | (pc.first & 0u))); }
bool nonfinite(REAL x) { return !(abs(x) <= 1.7976931348623157e308lf); }
#else
REAL real_nan() { return uintBitsToFloat(0x7fc00000u | (pc.first & 0u)); }
bool nonfinite(REAL x) { return !(abs(x) <= 3.40282347e38); }
#endif
VEC3 nan3() { REAL n = real_nan(); return VEC3(n, n, n); }
VEC4 nan4() { REAL n = real_nan(); return VEC4(n, n, n, n); }
bool nonfinite3(VEC3 v) { return nonfinite(v.x) || nonfinite(v.y) || nonfinite(v.z); }
bool nonfinite4(VEC4 v) { return nonfinite(v.x) || nonfinite(v.y) || nonfinite(v.z) || nonfinite(v.w); }

#endif

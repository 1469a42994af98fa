// The body of the keyframe-sampling kernels sample.comp (quaternions) and
// sample_matrix.comp (SAMPLE_MATRIX defined: row-major matrices). Twin:
// src/cpu/interp.rs (sample_one).
//
// Per element: one sample time. Tables, bound whole in every chunk:
// key_times and keys (all tracks back to back, keys sign-aligned along each
// track by the host), key_offsets and sample_offsets (T+1 each: track t owns
// keys key_offsets[t] .. key_offsets[t+1] and samples sample_offsets[t] ..).
// Each sample finds its track, then its segment, by first guesses (the
// track of the first of the consecutive samples its unit's lanes take in
// one step of the element loop, RUN_START: 256 for a workgroup's fixed
// share, a subgroup's lanes (8 on lavapipe here) when claiming, see
// common.glsl; then tracks of equal sample
// counts; evenly spaced keys) checked against their neighbours, then
// binary search in what the guesses left. The offsets never decrease (the
// engine checks), so the track is the one holding the sample however good
// the guess, and with increasing times so is the segment (measured on
// lavapipe, 1600 random-time samples per track of 32 keys: 14 -> 21 M/s
// against binary search alone). That block's track (its offsets and end
// times) is read by one lane of each subgroup and broadcast, and the
// guesses turn floats into indices without a float-to-int conversion
// (lavapipe does those one lane at a time): 1.15-1.35x together, back to
// back. 16 samples per invocation (8 before work was claimed; 16 then
// measured 1.07-1.18x for `sample` at 16 M, `sample_matrix` the same),
// with the block's track read again only when its guess changes (1.12x),
// both times and both keys of the guessed segment read at once, before
// the check needs them (1.15x together with 1 / span computed once per
// block). Times
// outside a track clamp to its end keys (bit 512); a segment whose times do
// not increase sets bit 256. Methods: slerp, nlerp, squad (Shoemake, with
// the end keys as their own neighbours).
#include "interp.glsl"

INPUT(0, RealElem, at_times)
#ifdef SAMPLE_MATRIX
OUTPUT(1, Mat3Elem, result)
#else
OUTPUT(1, QuatElem, result)
#endif
STATUS(2)
TABLE(3, RealElem, key_times)
TABLE(4, QuatElem, keys)
INDEX_TABLE(5, key_offsets)
INDEX_TABLE(6, sample_offsets)

// floor(x) for 0 <= x < 2^23, at most `hi`, from the bits of floor(x) + 2^23
// (a larger x, or a rounded one in f64, gives some other index up to hi:
// these are guesses that the callers check). lavapipe converts a float to
// an integer one lane at a time, with saturation; this stays in vectors.
uint guess_index(REAL x, uint hi) {
    return min(floatBitsToUint(floor(float(x)) + 8388608.0) - 0x4B000000u, hi);
}

// The track of sample g if all `tracks` had equal sample counts (`rate`
// tracks per sample), within 0 .. tracks - 1.
uint track_guess(uint g, REAL rate, uint tracks) {
    return guess_index(REAL(g) * rate, tracks - 1u);
}

// Keys k0 .. k1 (x, y) of a track whose key offsets are o0 and o1,
// clamped to the `nkeys` keys the tables hold.
uvec2 key_range(uint o0, uint o1, uint nkeys) {
    uint k1 = min(o1, nkeys);
    return uvec2(min(o0, k1), k1);
}

// The times of the first and last of keys k (0, 0 for no keys).
VEC2 end_times(uvec2 k) {
    return k.y > k.x ? VEC2(key_times[k.x].v[0], key_times[k.y - 1u].v[0]) : VEC2(0);
}

// The track of a block of consecutive samples (a run of the element
// loop's lanes): the one that holds
// them if every track had the same number of samples (wt), its sample
// range, its keys (span), their end times and 1 / (last - first time).
// Everything in it is the same for the whole subgroup, so one lane reads
// it and broadcasts it: lavapipe loads per lane even at a uniform address.
// (subgroupElect, which naga cannot read yet, as the first active lane.)
struct BlockTrack { uint wt; uvec2 samples; uvec2 span; VEC2 times; REAL inv_span; };

BlockTrack block_track(uint wt, uint nkeys) {
    bool elect = gl_SubgroupInvocationID == subgroupBroadcastFirst(gl_SubgroupInvocationID);
    uvec2 ws = uvec2(0u);
    uvec2 k = uvec2(0u);
    VEC2 times = VEC2(0);
    if (elect) {
        ws = uvec2(sample_offsets[wt], sample_offsets[wt + 1u]);
        k = key_range(key_offsets[wt], key_offsets[wt + 1u], nkeys);
        times = end_times(k);
    }
    times = subgroupBroadcastFirst(times);
    return BlockTrack(wt, subgroupBroadcastFirst(ws), subgroupBroadcastFirst(k), times, REAL(1) / (times.y - times.x));
}

// Sample g (of the whole job) at time s, `bt` the track of its block.
VEC4 sample_one(uint m, uint g, REAL s, BlockTrack bt, REAL rate, uint tracks, uint nkeys, out uint st) {
    st = 0u;
    uvec2 k = bt.span;
    VEC2 times = bt.times;
    REAL inv_span = bt.inv_span;
    if (!(bt.samples.x <= g && g < bt.samples.y)) {
        // Otherwise this sample's own guess, checked with its neighbours,
        // then binary search in what that left.
        uint tg = track_guess(g, rate, tracks);
        uint lo = 0u;
        uint hi = tracks;
        if (sample_offsets[tg] <= g) {
            lo = tg;
            if (sample_offsets[tg + 1u] > g) hi = tg + 1u;
            else if (tg + 2u <= tracks && sample_offsets[tg + 2u] > g) { lo = tg + 1u; hi = tg + 2u; }
        } else {
            hi = tg;
            if (tg > 0u && sample_offsets[tg - 1u] <= g) lo = tg - 1u;
        }
        while (hi - lo > 1u) {
            uint mid = (lo + hi) / 2u;
            if (sample_offsets[mid] <= g) lo = mid; else hi = mid;
        }
        k = key_range(key_offsets[lo], key_offsets[lo + 1u], nkeys);
        times = end_times(k);
        inv_span = REAL(1) / (times.y - times.x);
    }
    uint k0 = k.x, k1 = k.y;
    REAL t0 = times.x, tl = times.y;
    if (k1 == k0) { st = ST_KEY_ORDER; return nan4(); }
    if (nonfinite(s)) st |= ST_NONFINITE;
    uint j;
    REAL h;
    // The keys of the guessed segment, read with its times (see below).
    uint jg = 0xFFFFFFFFu;
    VEC4 g0 = VEC4(0), g1 = VEC4(0);
    if (k1 - k0 == 1u) {
        j = k0;
        h = REAL(0);
        if (s != t0) st |= ST_CLAMPED;
    } else if (s < t0) {
        j = k0;
        h = REAL(0);
        st |= ST_CLAMPED;
    } else if (s > tl) {
        j = k1 - 2u;
        h = REAL(1);
        st |= ST_CLAMPED;
    } else {
        // The segment: a guess from evenly spaced keys, then binary search
        // in what it left, keeping the times at both ends (ta <= s, and
        // s < tb or b is the last key). r is NaN for a NaN s: no guess
        // then. The guess only saves steps: any guess gives the same segment.
        uint a = k0, b = k1 - 1u;
        REAL ta = t0, tb = tl;
        REAL r = (s - t0) * inv_span;
        if (r >= REAL(0) && r <= REAL(1)) {
            jg = k0 + guess_index(r * REAL(b - k0), b - k0 - 1u);
            // Both times and both keys of the guessed segment at once (jg + 1
            // <= b is in the track): the gathers overlap, and when the guess
            // is the segment (the usual case) its keys are at hand.
            REAL tg = key_times[jg].v[0];
            REAL tn = key_times[jg + 1u].v[0];
            g0 = LOAD4(keys, jg);
            g1 = LOAD4(keys, jg + 1u);
            if (tg <= s) {
                a = jg;
                ta = tg;
                if (tn > s) { b = jg + 1u; tb = tn; }
            } else {
                b = jg;
                tb = tg;
            }
        }
        while (b - a > 1u) {
            uint mid = (a + b) / 2u;
            REAL tm = key_times[mid].v[0];
            if (tm <= s) { a = mid; ta = tm; } else { b = mid; tb = tm; }
        }
        j = a;
        REAL dt = tb - ta;
        if (!(dt > REAL(0))) st |= ST_KEY_ORDER;
        h = clamp((s - ta) / dt, REAL(0), REAL(1));
    }
    // j1 = min(j + 1, k1 - 1) is jg + 1 when j = jg <= k1 - 2.
    VEC4 q0 = g0, q1 = g1;
    uint j1 = min(j + 1u, k1 - 1u);
    if (j != jg) {
        q0 = LOAD4(keys, j);
        q1 = LOAD4(keys, j1);
    }
    // Unit keys (the usual case) without quat_check's branches.
    bool u0 = quat_unit(q0), u1 = quat_unit(q1);
    if (!(u0 && u1)) st |= quat_check(q0, q0) | quat_check(q1, q1);
    if (m == M_NLERP) return nlerp(q0, q1, h);
    if (m == M_SQUAD) {
        VEC4 qm, qp;
        st |= quat_check(LOAD4(keys, j > k0 ? j - 1u : k0), qm);
        st |= quat_check(LOAD4(keys, min(j1 + 1u, k1 - 1u)), qp);
        VEC4 c0 = squad_control(qm, q0, q1);
        VEC4 c1 = squad_control(q0, q1, qp);
        return slerp_arc(slerp_arc(q0, q1, h), slerp_arc(c0, c1, h), REAL(2) * h * (REAL(1) - h));
    }
    return slerp(q0, q1, h);
}

// One element's result: its quaternion, or (sample_matrix) its rows.
void store_sample(uint i, VEC4 q, uint st) {
#ifdef SAMPLE_MATRIX
    VEC3 r0, r1, r2;
    quat_to_rows(q / sqrt(dot(q, q)), r0, r1, r2);
    STORE_ROWS(result, i, r0, r1, r2)
#else
    STORE4(result, i, q);
#endif
    status_out[i] = st;
}

// This invocation's samples by method m. main passes slerp as a
// constant, so that call is a loop of its own without the other methods'
// code (squad's above all): 1.07-1.11x at 4 M.
void sample_elements(uint m, bool tables_ok, REAL rate, uint tracks, uint nkeys) {
    BlockTrack bt = BlockTrack(0xFFFFFFFFu, uvec2(0u), uvec2(0u), VEC2(0), REAL(0));
    FOR_EACH_ELEMENT(i)
        uint st = ST_KEY_ORDER;
        VEC4 q = nan4();
        if (tables_ok) {
            uint block = pc.first + RUN_START(i);
            uint wt = track_guess(block, rate, tracks);
            if (wt != bt.wt) bt = block_track(wt, nkeys);
            q = sample_one(m, pc.first + i, at_times[i].v[0], bt, rate, tracks, nkeys, st);
        }
        if ((st & ST_INVALID) != 0u) q = nan4();
        store_sample(i, q, st);
    END_ELEMENTS
}

void main() {
    // Per invocation: the tables' shape and the samples per track, read by
    // one lane and broadcast; then per block of consecutive samples (a
    // run of the loop's lanes) its track, read again only when the block's
    // guessed track changes (an invocation's blocks mostly fall in one
    // track).
    uint nsoff = LENGTH(sample_offsets, 6);
    uint nkoff = LENGTH(key_offsets, 5);
    bool tables_ok = nsoff >= 2u && nkoff >= nsoff;
    uint nkeys = min(LENGTH(key_times, 3), LENGTH(keys, 4));
    uint tracks = max(nsoff, 1u) - 1u;
    REAL rate = REAL(0);
    if (tables_ok) {
        bool elect = gl_SubgroupInvocationID == subgroupBroadcastFirst(gl_SubgroupInvocationID);
        uint total = 0u;
        if (elect) total = sample_offsets[tracks];
        total = subgroupBroadcastFirst(total);
        rate = REAL(tracks) / REAL(max(total, 1u));
    }
    uint m = pc.flags & 15u;
    if (m == M_SLERP) sample_elements(M_SLERP, tables_ok, rate, tracks, nkeys);
    else sample_elements(m, tables_ok, rate, tracks, nkeys);
}

// The body of the keyframe-sampling kernels sample.comp (quaternions) and
// sample_matrix.comp (SAMPLE_MATRIX defined: row-major matrices). Twin:
// src/cpu/interp.rs (sample_one).
//
// Per element: one sample time. Tables, bound whole in every chunk:
// key_times and keys (all tracks back to back, keys sign-aligned along each
// track by the host), key_offsets and sample_offsets (T+1 each: track t owns
// keys key_offsets[t] .. key_offsets[t+1] and samples sample_offsets[t] ..).
// Each sample finds its track, then its segment, by first guesses (the
// track of the first of the 256 consecutive samples the workgroup takes
// in one step of its element loop, then tracks of equal sample
// counts; evenly spaced keys) checked against their neighbours, then
// binary search in what the guesses left. The offsets never decrease (the
// engine checks), so the track is the one holding the sample however good
// the guess, and with increasing times so is the segment (measured on
// lavapipe, 1600 random-time samples per track of 32 keys: 14 -> 21 M/s
// against binary search alone). That block's track (its offsets and end
// times) is read by one lane of each subgroup and broadcast, and the
// guesses turn floats into indices without a float-to-int conversion
// (lavapipe does those one lane at a time): 1.15-1.35x together, back to
// back. Times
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

// Sample g (of the whole job) at time s; `block` is the first sample of
// the 256 this iteration of the workgroup's element loop takes.
VEC4 sample_one(uint g, uint block, REAL s, out uint st) {
    st = 0u;
    uint nsoff = LENGTH(sample_offsets, 6);
    uint nkoff = LENGTH(key_offsets, 5);
    if (nsoff < 2u || nkoff < nsoff) { st = ST_KEY_ORDER; return nan4(); }
    uint nkeys = min(LENGTH(key_times, 3), LENGTH(keys, 4));
    // The track: first the one holding the block's first sample,
    // guessed from equal sample counts per track. Everything read for it is
    // the same for the whole subgroup, so one lane reads it and broadcasts
    // it: lavapipe loads per lane even at a uniform address.
    // (subgroupElect, which naga cannot read yet, as the first active lane.)
    uint tracks = nsoff - 1u;
    bool elect = gl_SubgroupInvocationID == subgroupBroadcastFirst(gl_SubgroupInvocationID);
    uint total = 0u;
    if (elect) total = sample_offsets[tracks];
    total = subgroupBroadcastFirst(total);
    REAL rate = REAL(tracks) / REAL(max(total, 1u));
    uint wt = track_guess(block, rate, tracks);
    // The block's track: its sample range, its keys and their end times.
    uvec2 wsamples = uvec2(0u);
    uvec2 k = uvec2(0u);
    VEC2 times = VEC2(0);
    if (elect) {
        wsamples = uvec2(sample_offsets[wt], sample_offsets[wt + 1u]);
        k = key_range(key_offsets[wt], key_offsets[wt + 1u], nkeys);
        times = end_times(k);
    }
    wsamples = subgroupBroadcastFirst(wsamples);
    k = subgroupBroadcastFirst(k);
    times = subgroupBroadcastFirst(times);
    if (!(wsamples.x <= g && g < wsamples.y)) {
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
    }
    uint k0 = k.x, k1 = k.y;
    REAL t0 = times.x, tl = times.y;
    if (k1 == k0) { st = ST_KEY_ORDER; return nan4(); }
    if (nonfinite(s)) st |= ST_NONFINITE;
    uint j;
    REAL h;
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
        // s < tb or b is the last key). r is NaN for a NaN s or an infinite
        // span: no guess then.
        uint a = k0, b = k1 - 1u;
        REAL ta = t0, tb = tl;
        REAL r = (s - t0) / (tl - t0);
        if (r >= REAL(0) && r <= REAL(1)) {
            uint jg = k0 + guess_index(r * REAL(b - k0), b - k0 - 1u);
            REAL tg = key_times[jg].v[0];
            if (tg <= s) {
                a = jg;
                ta = tg;
                REAL tn = key_times[jg + 1u].v[0];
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
    uint j1 = min(j + 1u, k1 - 1u);
    VEC4 q0 = LOAD4(keys, j), q1 = LOAD4(keys, j1);
    // Unit keys (the usual case) without quat_check's branches.
    bool u0 = quat_unit(q0), u1 = quat_unit(q1);
    if (!(u0 && u1)) st |= quat_check(q0, q0) | quat_check(q1, q1);
    uint m = pc.flags & 15u;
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

void main() {
    FOR_EACH_ELEMENT(i)
        uint st;
        uint block = pc.first + i - gl_LocalInvocationID.x;
        VEC4 q = sample_one(pc.first + i, block, at_times[i].v[0], st);
        if ((st & ST_INVALID) != 0u) q = nan4();
#ifdef SAMPLE_MATRIX
        VEC3 r0, r1, r2;
        quat_to_rows(q / sqrt(dot(q, q)), r0, r1, r2);
        STORE_ROWS(result, i, r0, r1, r2)
#else
        STORE4(result, i, q);
#endif
        status_out[i] = st;
    END_ELEMENTS
}

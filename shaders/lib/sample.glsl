// The body of the keyframe-sampling kernels sample.comp (quaternions) and
// sample_matrix.comp (SAMPLE_MATRIX defined: row-major matrices). Twin:
// src/cpu/interp.rs (sample_one).
//
// Per element: one sample time. Tables, bound whole in every chunk:
// key_times and keys (all tracks back to back, keys sign-aligned along each
// track by the host), key_offsets and sample_offsets (T+1 each: track t owns
// keys key_offsets[t] .. key_offsets[t+1] and samples sample_offsets[t] ..).
// Each sample finds its track, then its segment, by binary search. Times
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

VEC4 sample_one(uint g, REAL s, out uint st) {
    st = 0u;
    uint nsoff = uint(sample_offsets.length());
    uint nkoff = uint(key_offsets.length());
    if (nsoff < 2u || nkoff < nsoff) { st = ST_KEY_ORDER; return nan4(); }
    uint lo = 0u, hi = nsoff - 1u;
    while (hi - lo > 1u) {
        uint mid = (lo + hi) / 2u;
        if (sample_offsets[mid] <= g) lo = mid; else hi = mid;
    }
    uint nkeys = min(uint(key_times.length()), uint(keys.length()));
    uint k1 = min(key_offsets[lo + 1u], nkeys);
    uint k0 = min(key_offsets[lo], k1);
    if (k1 == k0) { st = ST_KEY_ORDER; return nan4(); }
    if (nonfinite(s)) st |= ST_NONFINITE;
    uint j;
    REAL h;
    if (k1 - k0 == 1u) {
        j = k0;
        h = REAL(0);
        if (s != key_times[k0].v[0]) st |= ST_CLAMPED;
    } else if (s < key_times[k0].v[0]) {
        j = k0;
        h = REAL(0);
        st |= ST_CLAMPED;
    } else if (s > key_times[k1 - 1u].v[0]) {
        j = k1 - 2u;
        h = REAL(1);
        st |= ST_CLAMPED;
    } else {
        uint a = k0, b = k1 - 1u;
        while (b - a > 1u) {
            uint mid = (a + b) / 2u;
            if (key_times[mid].v[0] <= s) a = mid; else b = mid;
        }
        j = a;
        REAL dt = key_times[j + 1u].v[0] - key_times[j].v[0];
        if (!(dt > REAL(0))) st |= ST_KEY_ORDER;
        h = clamp((s - key_times[j].v[0]) / dt, REAL(0), REAL(1));
    }
    uint j1 = min(j + 1u, k1 - 1u);
    VEC4 q0, q1;
    st |= quat_check(LOAD4(keys, j), q0) | quat_check(LOAD4(keys, j1), q1);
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
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) return;
    uint st;
    VEC4 q = sample_one(pc.first + i, at_times[i].v[0], st);
    if ((st & ST_INVALID) != 0u) q = nan4();
#ifdef SAMPLE_MATRIX
    VEC3 r0, r1, r2;
    quat_to_rows(q / sqrt(dot(q, q)), r0, r1, r2);
    STORE_ROWS(result, i, r0, r1, r2)
#else
    STORE4(result, i, q);
#endif
    status_out[i] = st;
}

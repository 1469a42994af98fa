// The body shared by the nine convert_<in>_<out> kernels: the including
// shader defines IN_W and OUT_W (3, 4 or 9 scalars per element) and gets
// its bindings (input 0, output 1, status 2) and main() from here. Which
// representation of that width is read and written, the Euler sequences,
// degrees and the matrix method come from pc.flags (see rep.glsl), so every
// direction runs in one dispatch.
#include "rep.glsl"

#if IN_W == 3
INPUT(0, Vec3Elem, src)
#elif IN_W == 4
INPUT(0, QuatElem, src)
#else
INPUT(0, Mat3Elem, src)
#endif
#if OUT_W == 3
OUTPUT(1, Vec3Elem, dst)
#elif OUT_W == 4
OUTPUT(1, QuatElem, dst)
#else
OUTPUT(1, Mat3Elem, dst)
#endif
STATUS(2)

void main() {
    FOR_EACH_ELEMENT(i)
        uint j = at(0, i);
        VEC3 e0 = VEC3(0), e1 = VEC3(0), e2 = VEC3(0);
    #if IN_W == 3
        e0 = LOAD3(src, j);
    #elif IN_W == 4
        VEC4 x = LOAD4(src, j);
        e0 = x.xyz;
        e1.x = x.w;
    #else
        LOAD_ROWS(src, j, e0, e1, e2)
    #endif
        VEC4 q;
        uint st = rep_to_quat(pc.flags, uint(IN_W), e0, e1, e2, q);
        VEC3 o0, o1, o2;
        uint out_st = quat_to_rep(pc.flags, uint(OUT_W), q, o0, o1, o2);
        if ((st & ST_INVALID) != 0u) { o0 = nan3(); o1 = nan3(); o2 = nan3(); }
        else st |= out_st;
    #if OUT_W == 3
        STORE3(dst, i, o0);
    #elif OUT_W == 4
        STORE4(dst, i, VEC4(o0, o1.x));
    #else
        STORE_ROWS(dst, i, o0, o1, o2)
    #endif
        status_out[i] = st;
    END_ELEMENTS
}

//! Blocks of interleaved elements (`x y z x y z ...`, as every array of
//! orient holds them) moved to and from lane arrays (`[x; 8]`, `[y; 8]`,
//! ...), the shape the fast CPU loops compute on.
//!
//! The compiler builds lane arrays from interleaved memory one scalar at a
//! time (a load and an insert per scalar, all on the one shuffle port), which
//! made this move, not the arithmetic, the cost of the point loops. With
//! AVX2, [`Aos`] moves 8 f32 elements of 3 scalars with 3 vector loads, 6
//! blends and 3 permutes (the reverse to store), and 8 quaternions with 8
//! half-vector loads and 8 shuffles, through pulp's safe intrinsics: no
//! `unsafe`. The moves are exact (they copy bits), so results do not depend
//! on the path. f64 and machines without AVX2 take the plain scalar moves.

#[cfg(target_arch = "x86_64")]
use pulp::x86::V3;

/// How a loop moves its blocks: [`Io::Plain`] anywhere, or AVX2 shuffles
/// where the CPU has them (the token proves it, see [`simd`]).
#[derive(Clone, Copy)]
pub(crate) enum Io {
    /// Scalar loads and stores, vectorized as the compiler can.
    Plain,
    /// AVX2 (x86-64-v3), detected at run time.
    #[cfg(target_arch = "x86_64")]
    Avx2(V3),
}

/// Runs `f` compiled for the widest instruction set found on this CPU at run
/// time (x86-64-v3, AVX2 and FMA, where there is one; else the baseline),
/// telling it which [`Io`] it may use. `f` and what it calls per block must
/// be `#[inline(always)]` to be compiled for that set. Results are the same
/// bit for bit either way: Rust never contracts a multiply and an add into
/// an FMA. Every lane loop of `cpu::fast` runs under it. AVX2 alone (before
/// these moves) gave the point loops 1.07-1.29x at 1 M back to back; the
/// other lane loops then ran slower under it (power 0.37x), because they
/// were handed over as function items, whose call shim was not inlined
/// into the AVX2 function: as inlined closures they gain 1.1-1.9x.
#[inline(always)]
pub(crate) fn simd<T>(f: impl FnOnce(Io) -> T) -> T {
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = V3::try_new() {
        return pulp::Simd::vectorize(
            v3,
            #[inline(always)]
            move || f(Io::Avx2(v3)),
        );
    }
    pulp::Arch::new().dispatch(
        #[inline(always)]
        || f(Io::Plain),
    )
}

/// `N` elements of `K` scalars, back to back, as lane arrays (`a[k][j]` is
/// scalar k of element j), one scalar at a time.
#[inline(always)]
pub(crate) fn gather<R: Copy, const N: usize, const K: usize>(s: &[R]) -> [[R; N]; K] {
    let s = &s[..K * N];
    std::array::from_fn(|k| std::array::from_fn(|j| s[K * j + k]))
}

/// Lane arrays of `K` scalars back to their interleaved places, one scalar
/// at a time.
#[inline(always)]
pub(crate) fn scatter<R: Copy, const N: usize, const K: usize>(o: &mut [R], v: &[[R; N]; K]) {
    let o = &mut o[..K * N];
    for j in 0..N {
        for c in 0..K {
            o[K * j + c] = v[c][j];
        }
    }
}

/// Moves blocks of `N` interleaved elements of `K` scalars to lane arrays
/// and back: with [`Io::Avx2`], blocks of 8 f32 of 3 or 4 scalars by
/// shuffles, else (and by default) [`gather`] and [`scatter`].
pub(crate) trait Aos: Copy {
    /// `N` elements of `K` scalars (the first `K N` of `s`) as lanes.
    #[inline(always)]
    fn load<const N: usize, const K: usize>(_io: Io, s: &[Self]) -> [[Self; N]; K] {
        gather(s)
    }
    /// `N` elements of `K` scalars from lanes into the first `K N` of `o`.
    #[inline(always)]
    fn store<const N: usize, const K: usize>(_io: Io, o: &mut [Self], v: &[[Self; N]; K]) {
        scatter(o, v)
    }
}

impl Aos for f64 {}

/// Lane arrays `[[f32; M]; J]` as `[[f32; N]; K]`, where the shapes are
/// equal (the identity, which the compiler removes; only called where they
/// are).
#[inline(always)]
#[cfg(target_arch = "x86_64")]
fn resize<const J: usize, const M: usize, const K: usize, const N: usize>(
    a: &[[f32; M]; J],
) -> [[f32; N]; K] {
    std::array::from_fn(|k| std::array::from_fn(|j| a[k][j]))
}

impl Aos for f32 {
    #[inline(always)]
    fn load<const N: usize, const K: usize>(io: Io, s: &[f32]) -> [[f32; N]; K] {
        match io {
            #[cfg(target_arch = "x86_64")]
            Io::Avx2(v3) if N == 8 && K == 3 => resize(&avx2::gather3(v3, s)),
            #[cfg(target_arch = "x86_64")]
            Io::Avx2(v3) if N == 8 && K == 4 => resize(&avx2::gather4(v3, s)),
            _ => gather(s),
        }
    }
    #[inline(always)]
    fn store<const N: usize, const K: usize>(io: Io, o: &mut [f32], v: &[[f32; N]; K]) {
        match io {
            #[cfg(target_arch = "x86_64")]
            Io::Avx2(v3) if N == 8 && K == 3 => avx2::scatter3(v3, o, &resize(v)),
            #[cfg(target_arch = "x86_64")]
            Io::Avx2(v3) if N == 8 && K == 4 => avx2::scatter4(v3, o, &resize(v)),
            _ => scatter(o, v),
        }
    }
}

/// The AVX2 moves of 8 f32 elements.
///
/// Three vectors `a b c` hold 8 points of `x y z`: `a = x0 y0 z0 x1 y1 z1
/// x2 y2`, `b = z2 x3 y3 z3 x4 y4 z4 x5`, `c = y5 z5 x6 y6 z6 x7 y7 z7`.
/// Each coordinate sits at positions 0, 3, 6 of one vector, 1, 4, 7 of
/// another and 2, 5 of the third, so two blends collect all 8 of it in one
/// vector (x: `x0 x3 x6 x1 x4 x7 x2 x5`) and one permute puts them in order.
/// Storing runs the same steps backwards.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use pulp::bytemuck::cast;
    use pulp::x86::V3;
    use std::arch::x86_64::{__m256, __m256i};

    /// Blend masks: the lanes at positions 1, 4, 7; 2, 5; 0, 3, 6.
    const P147: i32 = 0b1001_0010;
    const P25: i32 = 0b0010_0100;
    const P036: i32 = 0b0100_1001;

    /// Which coordinate's element sits at each position of the blended
    /// vector of x (`x0 x3 x6 x1 x4 x7 x2 x5`), y (`y5 y0 y3 y6 y1 y4 y7
    /// y2`) and z (`z2 z5 z0 z3 z6 z1 z4 z7`).
    const HELD: [[i32; 8]; 3] = [
        [0, 3, 6, 1, 4, 7, 2, 5],
        [5, 0, 3, 6, 1, 4, 7, 2],
        [2, 5, 0, 3, 6, 1, 4, 7],
    ];

    /// Where element j of each coordinate sits in its blended vector (the
    /// inverse of [`HELD`]).
    const PLACE: [[i32; 8]; 3] = {
        let mut p = [[0; 8]; 3];
        let mut c = 0;
        while c < 3 {
            let mut k = 0;
            while k < 8 {
                p[c][HELD[c][k] as usize] = k as i32;
                k += 1;
            }
            c += 1;
        }
        p
    };

    #[inline(always)]
    fn load8(s: &[f32]) -> __m256 {
        let a: [f32; 8] = s[..8].try_into().expect("eight scalars");
        cast(a)
    }

    #[inline(always)]
    fn index(i: [i32; 8]) -> __m256i {
        cast(i)
    }

    /// 8 points of 3 scalars (the first 24 of `s`) as lanes.
    #[inline(always)]
    pub(super) fn gather3(v3: V3, s: &[f32]) -> [[f32; 8]; 3] {
        let s = &s[..24];
        let (a, b, c) = (load8(&s[0..]), load8(&s[8..]), load8(&s[16..]));
        let avx = v3.avx;
        let x = avx._mm256_blend_ps::<P25>(avx._mm256_blend_ps::<P147>(a, b), c);
        let y = avx._mm256_blend_ps::<P036>(avx._mm256_blend_ps::<P25>(a, b), c);
        let z = avx._mm256_blend_ps::<P147>(avx._mm256_blend_ps::<P036>(a, b), c);
        let sort = |v: __m256, c: usize| -> [f32; 8] {
            cast(v3.avx2._mm256_permutevar8x32_ps(v, index(PLACE[c])))
        };
        [sort(x, 0), sort(y, 1), sort(z, 2)]
    }

    /// 8 points of 3 scalars from lanes into the first 24 of `o`.
    #[inline(always)]
    pub(super) fn scatter3(v3: V3, o: &mut [f32], v: &[[f32; 8]; 3]) {
        let avx = v3.avx;
        let spread =
            |c: usize| -> __m256 { v3.avx2._mm256_permutevar8x32_ps(cast(v[c]), index(HELD[c])) };
        let (x, y, z) = (spread(0), spread(1), spread(2));
        let a: [f32; 8] = cast(avx._mm256_blend_ps::<P25>(avx._mm256_blend_ps::<P147>(x, y), z));
        let b: [f32; 8] = cast(avx._mm256_blend_ps::<P036>(avx._mm256_blend_ps::<P25>(x, y), z));
        let c: [f32; 8] = cast(avx._mm256_blend_ps::<P147>(avx._mm256_blend_ps::<P036>(x, y), z));
        let o = &mut o[..24];
        o[0..8].copy_from_slice(&a);
        o[8..16].copy_from_slice(&b);
        o[16..24].copy_from_slice(&c);
    }

    /// 8 quaternions (the first 32 of `s`) as lanes: quaternions j and
    /// j + 4 loaded into the halves of one vector, then transposed 4 by 4
    /// within the halves.
    #[inline(always)]
    pub(super) fn gather4(v3: V3, s: &[f32]) -> [[f32; 8]; 4] {
        let s = &s[..32];
        let avx = v3.avx;
        let pair = |j: usize| -> __m256 {
            let lo: [f32; 4] = s[4 * j..4 * j + 4].try_into().expect("four scalars");
            let hi: [f32; 4] = s[4 * j + 16..4 * j + 20].try_into().expect("four scalars");
            avx._mm256_set_m128(cast(hi), cast(lo))
        };
        let (p0, p1, p2, p3) = (pair(0), pair(1), pair(2), pair(3));
        // x0 x1 y0 y1 | x4 x5 y4 y5, and so on.
        let xy01 = avx._mm256_unpacklo_ps(p0, p1);
        let xy23 = avx._mm256_unpacklo_ps(p2, p3);
        let zw01 = avx._mm256_unpackhi_ps(p0, p1);
        let zw23 = avx._mm256_unpackhi_ps(p2, p3);
        [
            cast(avx._mm256_shuffle_ps::<0x44>(xy01, xy23)),
            cast(avx._mm256_shuffle_ps::<0xEE>(xy01, xy23)),
            cast(avx._mm256_shuffle_ps::<0x44>(zw01, zw23)),
            cast(avx._mm256_shuffle_ps::<0xEE>(zw01, zw23)),
        ]
    }

    /// 8 quaternions from lanes into the first 32 of `o`: [`gather4`]
    /// backwards (quaternions j and j + 4 come out in the halves of one
    /// vector).
    #[inline(always)]
    pub(super) fn scatter4(v3: V3, o: &mut [f32], v: &[[f32; 8]; 4]) {
        let avx = v3.avx;
        let [x, y, z, w]: [__m256; 4] = v.map(cast);
        // x0 y0 x1 y1 | x4 y4 x5 y5, and so on.
        let xy01 = avx._mm256_unpacklo_ps(x, y);
        let xy23 = avx._mm256_unpackhi_ps(x, y);
        let zw01 = avx._mm256_unpacklo_ps(z, w);
        let zw23 = avx._mm256_unpackhi_ps(z, w);
        let pairs: [[f32; 8]; 4] = [
            cast(avx._mm256_shuffle_ps::<0x44>(xy01, zw01)),
            cast(avx._mm256_shuffle_ps::<0xEE>(xy01, zw01)),
            cast(avx._mm256_shuffle_ps::<0x44>(xy23, zw23)),
            cast(avx._mm256_shuffle_ps::<0xEE>(xy23, zw23)),
        ];
        let o = &mut o[..32];
        for (j, p) in pairs.iter().enumerate() {
            o[4 * j..4 * j + 4].copy_from_slice(&p[..4]);
            o[4 * j + 16..4 * j + 20].copy_from_slice(&p[4..]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every path moves every scalar to its place and back, for f32 with
    /// and without AVX2 and for f64.
    #[test]
    fn moves_are_exact() {
        let s: Vec<f32> = (0..32).map(|i| i as f32 + 0.5).collect();
        let mut ios = vec![Io::Plain];
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = V3::try_new() {
            ios.push(Io::Avx2(v3));
        }
        for io in ios {
            let g3 = f32::load::<8, 3>(io, &s);
            let g4 = f32::load::<8, 4>(io, &s);
            for j in 0..8 {
                for c in 0..3 {
                    assert_eq!(g3[c][j], s[3 * j + c]);
                }
                for c in 0..4 {
                    assert_eq!(g4[c][j], s[4 * j + c]);
                }
            }
            let mut o = vec![-1.0f32; 33];
            f32::store(io, &mut o, &g3);
            assert_eq!(&o[..24], &s[..24]);
            assert_eq!(o[24], -1.0, "wrote past the block");
            f32::store(io, &mut o, &g4);
            assert_eq!(&o[..32], &s[..32]);
            assert_eq!(o[32], -1.0, "wrote past the block");
            let one = f32::load::<1, 3>(io, &s[3..]);
            assert_eq!(one, [[3.5], [4.5], [5.5]]);
        }
        let d: Vec<f64> = (0..32).map(|i| i as f64).collect();
        let g = f64::load::<8, 4>(Io::Plain, &d);
        assert_eq!(g[3][7], 31.0);
        let mut o = vec![0.0; 24];
        f64::store(Io::Plain, &mut o, &f64::load::<8, 3>(Io::Plain, &d));
        assert_eq!(o, d[..24]);
    }
}

//! Twin of `shaders/lib/trig.glsl`: the same range-reduced polynomials,
//! operation for operation, so tests can hold both to the same accuracy.

crate::cpu::twin! { @base
    /// floor(v), exactly, without a library call. x86-64's baseline (SSE2)
    /// has no rounding instruction, so `R::floor` is a call into libm there
    /// (two per sincos; without them rotation vector -> quaternion ran 1.7x
    /// faster on the CPU backend, 2.4x on the reference). Zeros, NaN,
    /// infinities and magnitudes from 2^52 (f32: 2^23) on, which are
    /// integers already, come back as they are; below that, adding and
    /// subtracting 2^52 (2^23) with v's sign rounds v to an integer
    /// exactly (to nearest), then one is taken off where that went up. A
    /// lane loop vectorizes that without the fix-ups of a saturating
    /// integer conversion, which held an eighth of squad sampling's time
    /// (the early return stays: without it the one-thread reference ran
    /// 0.85x).
    #[inline(always)]
    pub fn floor(v: R) -> R {
        let f64 = <R as crate::Real>::IS_F64;
        let integral: R = if f64 { 4_503_599_627_370_496.0 } else { 8_388_608.0 };
        if v == 0.0 || v.is_nan() || v.abs() >= integral {
            return v;
        }
        let m = integral.copysign(v);
        let t = (v + m) - m;
        if t > v { t - 1.0 } else { t }
    }

    /// atan(x) for |x| <= 1: two half-angle steps, then Taylor.
    pub fn atan_unit(x: R) -> R {
        let x = x / (1.0 + (1.0 + x * x).sqrt());
        let x = x / (1.0 + (1.0 + x * x).sqrt());
        let x2 = x * x;
        let coeffs: &[R] = if <R as crate::Real>::IS_F64 {
            &[1.0 / 21.0, 1.0 / 19.0, 1.0 / 17.0, 1.0 / 15.0, 1.0 / 13.0, 1.0 / 11.0, 1.0 / 9.0,
              1.0 / 7.0, 1.0 / 5.0, 1.0 / 3.0, 1.0]
        } else {
            &[1.0 / 9.0, 1.0 / 7.0, 1.0 / 5.0, 1.0 / 3.0, 1.0]
        };
        let mut p = coeffs[0];
        for &c in &coeffs[1..] {
            p = p * -x2 + c;
        }
        4.0 * x * p
    }

    /// atan2(y, x) in [-π, π]; atan2(0, 0) = 0. Written with selects and
    /// no early return (at hi = 0, lo / hi is NaN and the last select
    /// gives 0), so that a loop over lanes (`cpu::fast`) vectorizes it:
    /// with the return, the magnitude lanes ran 1.5x the twin loop, without
    /// it 7x, and the twins that call it (quat→Euler) ran 2.5-3x faster
    /// too. The same results as the shader's early return.
    pub fn atan2_poly(y: R, x: R) -> R {
        let (ax, ay) = (x.abs(), y.abs());
        let (hi, lo) = (ax.max(ay), ax.min(ay));
        let r = atan_unit(lo / hi);
        let r = if ay > ax { core::f64::consts::FRAC_PI_2 as R - r } else { r };
        let r = if x < 0.0 { core::f64::consts::PI as R - r } else { r };
        let r = if y < 0.0 { -r } else { r };
        if hi == 0.0 { 0.0 } else { r }
    }

    /// sin and cos of `x` together (see `sincos_poly` in trig.glsl).
    #[allow(clippy::excessive_precision)] // fdlibm's split of pi/2, digit for digit
    pub fn sincos_poly(x: R) -> (R, R) {
        let f64 = <R as crate::Real>::IS_F64;
        let k = floor(x * core::f64::consts::FRAC_2_PI as R + 0.5);
        let (c1, c2, c3): (R, R, R) = if f64 {
            (1.570_796_326_734_125_6 as R, 6.077_100_506_303_966e-11 as R, 2.022_266_248_795_950_6e-21 as R)
        } else {
            (1.5703125, 4.837_512_969_970_703e-4 as R, 7.549_789_954_891_882e-8 as R)
        };
        let r = ((x - k * c1) - k * c2) - k * c3;
        let r2 = r * r;
        let (sin_c, cos_c): (&[R], &[R]) = if f64 {
            (
                &[1.0 / 355_687_428_096_000.0, 1.0 / 1_307_674_368_000.0, 1.0 / 6_227_020_800.0,
                  1.0 / 39_916_800.0, 1.0 / 362_880.0, 1.0 / 5040.0, 1.0 / 120.0, 1.0 / 6.0],
                &[1.0 / 6_402_373_705_728_000.0, 1.0 / 20_922_789_888_000.0, 1.0 / 87_178_291_200.0,
                  1.0 / 479_001_600.0, 1.0 / 3_628_800.0, 1.0 / 40320.0, 1.0 / 720.0, 1.0 / 24.0, 0.5],
            )
        } else {
            (
                &[1.0 / 362_880.0, 1.0 / 5040.0, 1.0 / 120.0, 1.0 / 6.0],
                &[1.0 / 3_628_800.0, 1.0 / 40320.0, 1.0 / 720.0, 1.0 / 24.0, 0.5],
            )
        };
        let horner = |c: &[R]| c[1..].iter().fold(c[0], |p, &a| p * -r2 + a);
        let sr = r - r * r2 * horner(sin_c);
        let cr = 1.0 - r2 * horner(cos_c);
        // The quadrant, 0 to 3 (NaN for a non-finite x, taken as 0), by
        // selects on the float.
        let q = k - 4.0 * floor(k * 0.25);
        let (s, c) = if q == 1.0 { (cr, -sr) } else { (sr, cr) };
        let (s, c) = if q == 2.0 { (-sr, -cr) } else { (s, c) };
        if q == 3.0 { (-cr, sr) } else { (s, c) }
    }

    /// asin of `x` clamped to [-1, 1].
    pub fn asin_poly(x: R) -> R {
        let x = x.clamp(-1.0, 1.0);
        atan2_poly(x, ((1.0 - x) * (1.0 + x)).max(0.0).sqrt())
    }

    /// acos of `x` clamped to [-1, 1].
    pub fn acos_poly(x: R) -> R {
        let x = x.clamp(-1.0, 1.0);
        atan2_poly(((1.0 - x) * (1.0 + x)).max(0.0).sqrt(), x)
    }
}

#[cfg(test)]
mod tests {
    /// The library-call-free floor is `floor`, bit for bit (sign of zero,
    /// NaN and infinities included), at the edges and on a sweep of
    /// magnitudes across the range where the integer conversion is used.
    /// atan2_poly against the library's atan2 in every quadrant, on the
    /// axes and at signed zeros (0 at x = y = 0). Its callers check for
    /// NaN first (`quat_check`), so it promises nothing there.
    #[test]
    fn atan2_poly_is_atan2() {
        let v = [
            0.0, -0.0, 1e-30, -1e-30, 0.3, -0.3, 1.0, -1.0, 2.5, -2.5, 1e30, -1e30,
        ];
        for &y in &v {
            for &x in &v {
                let got = super::f64::atan2_poly(y, x);
                if x == 0.0 && y == 0.0 {
                    assert_eq!(got.to_bits(), 0.0f64.to_bits(), "atan2({y}, {x})");
                    continue;
                }
                // y = -0 counts as +0 (atan2(-0, -1) is π here, not -π).
                let want = f64::atan2(if y == 0.0 { 0.0 } else { y }, x);
                assert!(
                    (got - want).abs() < 1e-15,
                    "atan2({y}, {x}): {got} against {want}"
                );
                let got32 = super::f32::atan2_poly(y as f32, x as f32);
                assert!(
                    (got32 as f64 - want).abs() < 1e-6,
                    "f32 atan2({y}, {x}): {got32}"
                );
            }
        }
    }

    #[test]
    fn floor_is_floor_bit_for_bit() {
        let mut xs: Vec<f64> = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1.5,
            -1.5,
            2.5,
            -2.5,
            1e-300,
            -1e-300,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MAX,
            f64::MIN,
            4_503_599_627_370_496.0,
            -4_503_599_627_370_496.0,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            8_388_608.0,
            -8_388_607.5,
            8_388_607.5,
            2_147_483_648.5,
            -2_147_483_648.5,
            9.3e18,
            -9.3e18,
        ];
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let mag = 2f64.powi((s % 60) as i32 - 8);
            let frac = (s >> 11) as f64 / (1u64 << 53) as f64;
            xs.push(
                if s & (1 << 63) != 0 {
                    -mag * frac
                } else {
                    mag * frac
                } * 4.0,
            );
        }
        for &x in &xs {
            let (got, want) = (super::f64::floor(x), x.floor());
            assert_eq!(got.to_bits(), want.to_bits(), "f64 floor({x:e})");
            let y = x as f32;
            let (got, want) = (super::f32::floor(y), y.floor());
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "f32 floor({y:e}): {got:e} vs {want:e}"
            );
        }
    }
}

//! Twin of `shaders/lib/trig.glsl`: the same range-reduced polynomials,
//! operation for operation, so tests can hold both to the same accuracy.

crate::cpu::twin! { @base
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

    /// atan2(y, x) in [-π, π]; atan2(0, 0) = 0.
    pub fn atan2_poly(y: R, x: R) -> R {
        let (ax, ay) = (x.abs(), y.abs());
        let (hi, lo) = (ax.max(ay), ax.min(ay));
        if hi == 0.0 {
            return 0.0;
        }
        let mut r = atan_unit(lo / hi);
        if ay > ax {
            r = core::f64::consts::FRAC_PI_2 as R - r;
        }
        if x < 0.0 {
            r = core::f64::consts::PI as R - r;
        }
        if y < 0.0 { -r } else { r }
    }
}

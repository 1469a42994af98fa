//! Twins of `shaders/lib/interp.glsl`, `shaders/lib/sample.glsl` and the
//! kernels `interpolate`, `power`,
//! `sample` and `sample_matrix`, written once for both precisions. The
//! kernel modules (`cpu::interpolate`, ...) re-export the element functions.
//!
//! Flags (the shader's `pc.flags`), as [`crate::interp`] builds them: bits
//! 0-3 the method, bit 4 `cross` orthonormalization (else the polar factor),
//! bits 8-12 an Euler sequence ([`crate::rep::EulerSeq::code`]; the Euler
//! conversions are [`crate::cpu::rep`]'s, as the shader uses rep.glsl's).

crate::cpu::twin! {
    use crate::status::*;
    use crate::kernel::Table;

    const PI: R = core::f64::consts::PI as R;
    const F64: bool = <R as crate::Real>::IS_F64;
    /// Below this |x|, sinc uses 1 - x²/6 + x⁴/120 (next term < 2e-22 / 1.3e-14).
    pub const SINC_SERIES: R = if F64 { 1e-3 } else { 2e-2 };
    /// Arc (half rotation angle) below which the long arc is undefined.
    pub const ARC_TOL: R = if F64 { 1e-7 } else { 1e-3 };
    /// |n₁ × n₂| below which two axes count as parallel or antiparallel.
    pub const AXIS_TOL: R = if F64 { 1e-7 } else { 1e-3 };

    /// Method codes (flags bits 0-3).
    pub const LERP: u32 = 0;
    /// Sign-aligned normalized lerp.
    pub const NLERP: u32 = 1;
    /// Shortest-arc slerp.
    pub const SLERP: u32 = 2;
    /// Long-arc slerp.
    pub const SLERP_LONG: u32 = 3;
    /// Lerp of the matrices, then orthonormalized.
    pub const MATRIX_LERP: u32 = 4;
    /// Lerp of raw Euler angles.
    pub const EULER_LERP: u32 = 5;
    /// Axis rotated, angle lerped.
    pub const AXIS_ANGLE: u32 = 6;
    /// Shoemake's squad (sampling only).
    pub const SQUAD: u32 = 7;
    /// Flags bit: orthonormalize by cross products (else the polar factor).
    pub const LERP_ORTHO_CROSS: u32 = 16;

    fn v4(q: Q) -> V4 { V4::new(q.x, q.y, q.z, q.w) }
    fn q4(v: V4) -> Q { Q::from_xyzw(v.x, v.y, v.z, v.w) }

    /// sin(x)/x, with its series near 0. Both are computed and one is
    /// selected, so a loop over lanes (`cpu::fast`) vectorizes it.
    #[inline(always)]
    pub fn sinc(x: R) -> R {
        let full = trig::sincos_poly(x).0 / x;
        if x.abs() < SINC_SERIES { sinc_series(x) } else { full }
    }

    /// sinc's series, 1 - x²/6 + x⁴/120 (for |x| below SINC_SERIES).
    #[inline(always)]
    pub fn sinc_series(x: R) -> R {
        let x2 = x * x;
        1.0 - x2 * (1.0 / 6.0 - x2 * (1.0 / 120.0))
    }

    /// The weights of q^t for q = (v, w) with w ≥ 0 and |v| = `len`:
    /// q^t = (v f, c) with h = atan2(len, w) (half the angle), f = sin(t h)
    /// / sin h and c = cos(t h), from one sine and cosine of t h: f is
    /// sin(t h) / len, or below SINC_SERIES t sinc(t h) / sinc h by the
    /// series (exactly t at h = 0). Both sides of each choice are computed
    /// and one is selected, so the CPU's lane loop vectorizes this very
    /// function (see `power` in interp.glsl).
    #[inline(always)]
    pub fn power_weights(len: R, w: R, t: R) -> (R, R) {
        let h = trig::atan2_poly(len, w);
        let th = t * h;
        let (s, c) = trig::sincos_poly(th);
        let sinc_th = if th.abs() < SINC_SERIES { sinc_series(th) } else { s / th };
        let f = if h < SINC_SERIES { t * sinc_th / sinc_series(h) } else { s / len };
        (f, c)
    }

    /// The angle between unit 4-vectors, 2 atan2(|a − b|, |a + b|), in [0, π].
    pub fn arc(a: V4, b: V4) -> R {
        2.0 * trig::atan2_poly((a - b).length(), (a + b).length())
    }

    /// Along the great circle from a to b (arc W < π) at t in [0, 1]; no
    /// sign alignment: one sincos of tW, with sin W and cos W from |a ∓ b|
    /// (see slerp_arc in interp.glsl); the sinc form below SINC_SERIES;
    /// exactly a at t = 0 and b at t = 1. Through [`slerp_arc4`].
    pub fn slerp_arc(a: V4, b: V4, t: R) -> V4 {
        V4::from_array(slerp_arc4(a.to_array(), b.to_array(), t))
    }

    /// [`slerp_arc`] on arrays (x, y, z, w), written with selects (both
    /// forms computed, one kept) and with its sums in a fixed order, so
    /// that the CPU's lane loop (`cpu::fast`'s squad) vectorizes this very
    /// function. The sinc form's arguments uW and tW (u = 1 − t) are below
    /// SINC_SERIES with W for t in [0, 1] (its callers clamp t), so their
    /// sincs are the series, as the shader's `sinc` picks there.
    #[inline(always)]
    pub fn slerp_arc4(a: [R; 4], b: [R; 4], t: R) -> [R; 4] {
        let sq = |v: [R; 4]| (v[0] * v[0] + v[1] * v[1]) + (v[2] * v[2] + v[3] * v[3]);
        let m = sq([a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]).sqrt();
        let p = sq([a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]).sqrt();
        let w = 2.0 * trig::atan2_poly(m, p);
        // The sinc form: a (u sinc uW / sinc W) + b (t sinc tW / sinc W).
        let u = 1.0 - t;
        let sw = sinc_series(w);
        let (su, st) = (u * sinc_series(u * w) / sw, t * sinc_series(t * w) / sw);
        // The trigonometric form: (a (sin W cos tW − cos W sin tW) + b sin tW) / sin W.
        let d = 1.0 / (m * m + p * p);
        let (sin_w, cos_w) = (2.0 * m * p * d, (p * p - m * m) * d);
        let (s, c) = trig::sincos_poly(t * w);
        let series = w < SINC_SERIES;
        let fa = if series { su } else { sin_w * c - cos_w * s };
        let fb = if series { st } else { s };
        // (Division by exactly 1 in the sinc form leaves its bits.)
        let div = if series { 1.0 } else { sin_w };
        let mut r = [0.0; 4];
        for k in 0..4 {
            let v = (a[k] * fa + b[k] * fb) / div;
            r[k] = if t == 0.0 { a[k] } else if t == 1.0 { b[k] } else { v };
        }
        r
    }

    /// b, or −b, whichever makes the rotation from a to it, conj(a) b,
    /// canonical: a · b ≥ 0, and at a · b = 0 (ends 180° apart, where both
    /// arcs are shortest) the first nonzero of its vector part positive, so
    /// that the path is a function of the two rotations, as scipy's Slerp
    /// (the canonical rotation vector of a⁻¹ b). See align in interp.glsl.
    pub fn align(a: V4, b: V4) -> V4 { if joins_negated(a.to_array(), b.to_array(), a.dot(b)) { -b } else { b } }

    /// Whether [`align`] negates b, given d = a · b as the caller summed
    /// it (the CPU's lane loops sum it in their own order): the vector part
    /// of conj(a) b is a_w b_v − b_w a_v − a_v × b_v, its w is d.
    #[inline(always)]
    pub fn joins_negated(a: [R; 4], b: [R; 4], d: R) -> bool {
        let v = [
            a[3] * b[0] - b[3] * a[0] - (a[1] * b[2] - a[2] * b[1]),
            a[3] * b[1] - b[3] * a[1] - (a[2] * b[0] - a[0] * b[2]),
            a[3] * b[2] - b[3] * a[2] - (a[0] * b[1] - a[1] * b[0]),
        ];
        flips(v[0], v[1], v[2], d)
    }

    fn normalized(v: V4) -> V4 { v / v.dot(v).sqrt() }

    /// Terms of the [`sin_ratios`] series: 6 (f32), 16 (f64).
    pub const SIN_RATIO_TERMS: usize = if F64 { 16 } else { 6 };
    /// The last term's factor is scaled by μ = N / D to stand for the tail
    /// (Eberly's correction): 23/20 (f32), 93/80 (f64), fitted against
    /// 40-digit sin ratios.
    const SIN_RATIO_MU: (u32, u32) = if F64 { (93, 80) } else { (23, 20) };

    /// (i², μᵢ / (i (2i + 1))) for i from [`SIN_RATIO_TERMS`] down to 1,
    /// μᵢ = μ for the first (the last term), else 1.
    const SIN_RATIO_TABLE: [(R, R); SIN_RATIO_TERMS] = {
        let mut table = [(0.0, 0.0); SIN_RATIO_TERMS];
        let mut j = 0;
        while j < SIN_RATIO_TERMS {
            let i = (SIN_RATIO_TERMS - j) as u32;
            let (n, d) = if j == 0 { SIN_RATIO_MU } else { (1, 1) };
            table[j] = ((i * i) as R, n as R / (d * i * (2 * i + 1)) as R);
            j += 1;
        }
        table
    };

    /// sin(uH)/sin H and sin(vH)/sin H for u, v in [0, 1], from
    /// `xm1` = cos H − 1 with H ≤ π/4: Eberly's series in cos H − 1 ("A Fast
    /// and Accurate Estimate for SLERP", 2011), sin(uH)/sin H = u (1 + c₁ (x
    /// − 1) (1 + c₂ (x − 1) (1 + …))) with cᵢ = (u² − i²) / (i (2i + 1)),
    /// summed inside out over [`SIN_RATIO_TERMS`] terms, the last one's
    /// factor scaled by μ (truncation error 8.6e-9 in f32, 1.0e-17 in f64
    /// over the whole square; see sin_ratios in interp.glsl). Exactly u at
    /// x = 1, 0 at u = 0, 1 at u = 1.
    #[inline(always)]
    pub fn sin_ratios(u: R, v: R, xm1: R) -> (R, R) {
        let (u2, v2) = (u * u, v * v);
        let (mut fu, mut fv) = (1.0, 1.0);
        for &(i2, c) in &SIN_RATIO_TABLE {
            let k = xm1 * c;
            fu = 1.0 + (u2 - i2) * k * fu;
            fv = 1.0 + (v2 - i2) * k * fv;
        }
        (fu * u, fv * v)
    }

    /// Shortest-arc slerp: b into a's hemisphere (arc W ≤ π/2), then the
    /// half of the arc that holds t, a to the midpoint m = (a + b)/|a + b|
    /// at 2t or m to b at 2t − 1, whose arc H = W/2 has cos H = |a + b|/2,
    /// weighted by [`sin_ratios`]: no trigonometry, no singularity at
    /// identical or antipodal ends (see slerp in interp.glsl). Exactly a at
    /// t = 0 and b at t = 1, where the weights are exactly 1 and 0; not
    /// normalized again (for unit ends |r| is 1 within the rounding of the
    /// sum, and ends inside the unit tolerance give a result inside it).
    pub fn slerp(a: V4, b: V4, t: R) -> V4 {
        let b = align(a, b);
        let s = a + b;
        let p = s.length();
        let m = s * (1.0 / p);
        let lower = t < 0.5;
        let h = if lower { 2.0 * t } else { 2.0 * t - 1.0 };
        let (fu, fh) = sin_ratios(1.0 - h, h, 0.5 * p - 1.0);
        if lower { a * fu + m * fh } else { m * fu + b * fh }
    }

    /// Sign-aligned normalized lerp.
    pub fn nlerp(a: V4, b: V4, t: R) -> V4 {
        let b = align(a, b);
        normalized(a * (1.0 - t) + b * t)
    }

    /// The long arc; bit 128 and a full turn about a's z axis when a = ±b.
    pub fn slerp_long(a: V4, b: V4, t: R) -> (V4, u32) {
        let b = align(a, b);
        if arc(a, b) < ARC_TOL {
            let (s, c) = trig::sincos_poly(PI * t);
            return (v4(q4(a) * Q::from_xyzw(0.0, 0.0, s, c)), DEGENERATE);
        }
        if t == 0.0 { return (a, 0); }
        if t == 1.0 { return (-b, 0); }
        (normalized(slerp_arc(a, -b, t)), 0)
    }

    /// Rows of a unit quaternion's matrix (see quat_to_rows in quat.glsl).
    pub fn rows(q: V4) -> [V3; 3] {
        let (x, y, z, w) = (q.x, q.y, q.z, q.w);
        let (x2, y2, z2) = (x + x, y + y, z + z);
        let (xx, yy, zz) = (x * x2, y * y2, z * z2);
        let (xy, xz, yz) = (x * y2, x * z2, y * z2);
        let (wx, wy, wz) = (w * x2, w * y2, w * z2);
        [
            V3::new(1.0 - (yy + zz), xy - wz, xz + wy),
            V3::new(xy + wz, 1.0 - (xx + zz), yz - wx),
            V3::new(xz - wy, yz + wx, 1.0 - (xx + yy)),
        ]
    }

    /// Lerp of the two matrices, orthonormalized; slerp and bit 128 where that fails.
    pub fn matrix_lerp(a: V4, b: V4, t: R, flags: u32) -> (V4, u32) {
        let (ra, rb) = (rows(a), rows(b));
        let u = 1.0 - t;
        let m = [ra[0] * u + rb[0] * t, ra[1] * u + rb[1] * t, ra[2] * u + rb[2] * t];
        // The same orthonormalizations as `convert` (common.rs).
        let mut f = m;
        let ok = if flags & LERP_ORTHO_CROSS != 0 {
            cross_rows(&mut f) == 0
        } else {
            let det = f[0].dot(f[1].cross(f[2]));
            let ok = det >= SINGULAR_TOL as R;
            if ok {
                polar_rows(&mut f);
            }
            ok
        };
        if !ok {
            return (slerp(a, b, t), DEGENERATE);
        }
        let flat = [f[0].x, f[0].y, f[0].z, f[1].x, f[1].y, f[1].z, f[2].x, f[2].y, f[2].z];
        (V4::from(shepperd(&flat)), 0)
    }

    fn unit_perpendicular(n: V3) -> V3 {
        let a = n.abs();
        let e = if a.x <= a.y && a.x <= a.z { V3::X } else if a.y <= a.z { V3::Y } else { V3::Z };
        n.cross(e).normalize()
    }

    /// The lecture's axis-angle method: the axis turns from n₁ to n₂ about
    /// n₁ × n₂, the angle is lerped; antiparallel axes turn about a fixed
    /// perpendicular (bit 128).
    pub fn axis_angle(a: V4, b: V4, t: R) -> (V4, u32) {
        // Each end canonical, so that q and -q give one result (at w = 0
        // too, where the axis's sign is otherwise the caller's).
        let ca = if flips(a.x, a.y, a.z, a.w) { -a } else { a };
        let cb = if flips(b.x, b.y, b.z, b.w) { -b } else { b };
        let (va, vb) = (ca.truncate(), cb.truncate());
        let (ta, tb) = (2.0 * trig::atan2_poly(va.length(), ca.w), 2.0 * trig::atan2_poly(vb.length(), cb.w));
        let ida = va.dot(va) < ZERO_NORM2 as R;
        let idb = vb.dot(vb) < ZERO_NORM2 as R;
        let mut na = if ida { V3::Z } else { va.normalize() };
        let mut nb = if idb { na } else { vb.normalize() };
        if ida { na = nb; }
        if ida && idb { na = V3::Z; nb = V3::Z; }
        let u = 1.0 - t;
        let cr = na.cross(nb);
        let sphi = cr.length();
        let cphi = na.dot(nb);
        let mut st = 0;
        let n = if sphi < AXIS_TOL {
            if cphi > 0.0 {
                (na * u + nb * t).normalize()
            } else {
                st = DEGENERATE;
                let p = unit_perpendicular(na);
                let (s, c) = trig::sincos_poly(PI * t);
                na * c + p * s
            }
        } else {
            let phi = trig::atan2_poly(sphi, cphi);
            let w = cr / sphi;
            let (s, c) = trig::sincos_poly(t * phi);
            na * c + w.cross(na) * s
        };
        let (s, c) = trig::sincos_poly((u * ta + t * tb) * 0.5);
        (V4::new(n.x * s, n.y * s, n.z * s, c), st)
    }

    /// Lerp of raw Euler angles in the sequence `seq`
    /// ([`crate::rep::EulerSeq::code`]); bit 64 when an end is at gimbal
    /// lock.
    pub fn euler_lerp(a: V4, b: V4, t: R, seq: u32) -> (V4, u32) {
        let (ea, sa) = rep::quat_to_euler(seq, a);
        let (eb, sb) = rep::quat_to_euler(seq, b);
        (rep::euler_to_quat(seq, ea * (1.0 - t) + eb * t), sa | sb)
    }

    /// One interpolation; a, b unit; t in [0, 1].
    pub fn interpolate_unit(a: V4, b: V4, t: R, flags: u32) -> (V4, u32) {
        let (q, st) = match flags & 15 {
            LERP => {
                let r = a * (1.0 - t) + b * t;
                return (r, if r.dot(r) < ZERO_NORM2 as R { DEGENERATE } else { 0 });
            }
            NLERP => return (nlerp(a, b, t), 0),
            SLERP => return (slerp(a, b, t), 0),
            SLERP_LONG => return slerp_long(a, b, t),
            MATRIX_LERP => matrix_lerp(a, b, t, flags),
            EULER_LERP => euler_lerp(a, b, t, (flags >> 8) & 31),
            _ => axis_angle(a, b, t),
        };
        // Signs continuous in t: into the hemisphere of the aligned lerp.
        let m = a * (1.0 - t) + align(a, b) * t;
        (if q.dot(m) < 0.0 { -q } else { q }, st)
    }

    /// Element of `interpolate`: inputs a, b, t; output the quaternion.
    pub fn interpolate(flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let (a, sa) = quat_check(load4(i[0]));
        let (b, sb) = quat_check(load4(i[1]));
        let mut st = sa | sb;
        let mut t = i[2][0];
        if !t.is_finite() { st |= NONFINITE; }
        if !(0.0..=1.0).contains(&t) && !t.is_nan() { st |= OUT_OF_RANGE; t = t.clamp(0.0, 1.0); }
        if st & INVALID != 0 { return st; }
        let (q, s) = interpolate_unit(v4(a), v4(b), t, flags);
        store(o[0], &q.to_array());
        st | s
    }

    /// Element of `power`: q^t, the angle scaled by t on q's shortest
    /// branch (q canonical: w ≥ 0, and at w = 0 the first nonzero of x, y,
    /// z positive, so that q and −q give one result, as scipy's
    /// `Rotation.__pow__`).
    pub fn power(_flags: u32, i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let (q, mut st) = quat_check(load4(i[0]));
        let t = i[1][0];
        if !t.is_finite() { st |= NONFINITE; }
        let q = v4(q);
        let c = v4(canonical(Q::from_vec4(q)));
        let v = c.truncate();
        let (f, ch) = power_weights(v.length(), c.w, t);
        store(o[0], &[v.x * f, v.y * f, v.z * f, ch]);
        st
    }

    /// log of a unit quaternion on its shortest branch (canonical, see
    /// [`power`]), as a vector.
    pub fn qlog(q: V4) -> V3 {
        let q = v4(canonical(Q::from_vec4(q)));
        let v = q.truncate();
        let h = trig::atan2_poly(v.length(), q.w);
        v / sinc(h)
    }

    /// exp of a pure vector.
    pub fn qexp(u: V3) -> V4 {
        let h = u.length();
        let (_, c) = trig::sincos_poly(h);
        let s = sinc(h);
        V4::new(u.x * s, u.y * s, u.z * s, c)
    }

    /// Shoemake's inner control point of key q between qm and qp.
    pub fn squad_control(qm: V4, q: V4, qp: V4) -> V4 {
        let inv = q4(q).conjugate();
        let l = qlog(v4(inv * q4(qp))) + qlog(v4(inv * q4(qm)));
        v4(q4(q) * q4(qexp(l * -0.25)))
    }

    /// Where sample `g` at time `s` falls on its track (see
    /// shaders/lib/sample.glsl): between keys `j` and `j1` at weight `h`,
    /// on the track whose keys are `k0..k1`, with the search's status bits
    /// `st` (NONFINITE, OUT_OF_RANGE, KEYS_NOT_INCREASING).
    #[derive(Clone, Copy)]
    pub struct Span {
        /// The key before the sample.
        pub j: usize,
        /// The key after it (`j` itself on a track of one key).
        pub j1: usize,
        /// The weight of key `j1`, in [0, 1] (NaN for a NaN time).
        pub h: R,
        /// The track's first key.
        pub k0: usize,
        /// The track's end (one past its last key).
        pub k1: usize,
        /// The search's status bits.
        pub st: u32,
    }

    /// The [`Span`] of sample `g` at time `s`, or `None` when its track has
    /// no keys or the tables are malformed (the sample is then NaN with
    /// KEYS_NOT_INCREASING).
    pub fn sample_span(g: usize, tables: &[Table<'_, R>], s: R) -> Option<Span> {
        let times = tables[0].reals();
        let (koff, soff) = (tables[2].indices(), tables[3].indices());
        if soff.len() < 2 || koff.len() < soff.len() {
            return None;
        }
        let (k0, k1) = track_keys(tables, sample_track(g, soff));
        let mut st = 0;
        if k1 == k0 {
            return None;
        }
        if !s.is_finite() { st |= NONFINITE; }
        let (t0, tl) = (times[k0], times[k1 - 1]);
        let (j, h);
        if k1 - k0 == 1 {
            j = k0;
            h = 0.0;
            if s != t0 { st |= OUT_OF_RANGE; }
        } else if s < t0 {
            j = k0;
            h = 0.0;
            st |= OUT_OF_RANGE;
        } else if s > tl {
            j = k1 - 2;
            h = 1.0;
            st |= OUT_OF_RANGE;
        } else {
            // A guess from evenly spaced keys, then binary search, keeping
            // the times at both ends (as the shader).
            let (mut a, mut b) = (k0, k1 - 1);
            let (mut ta, mut tb) = (t0, tl);
            let r = (s - t0) / (tl - t0);
            if (0.0..=1.0).contains(&r) {
                let jg = k0 + ((r * (b - k0) as R) as usize).min(b - k0 - 1);
                let tg = times[jg];
                if tg <= s {
                    (a, ta) = (jg, tg);
                    let tn = times[jg + 1];
                    if tn > s { (b, tb) = (jg + 1, tn); }
                } else {
                    (b, tb) = (jg, tg);
                }
            }
            while b - a > 1 {
                let mid = (a + b) / 2;
                let tm = times[mid];
                if tm <= s { (a, ta) = (mid, tm); } else { (b, tb) = (mid, tm); }
            }
            j = a;
            let dt = tb - ta;
            if dt.is_nan() || dt <= 0.0 {
                st |= KEYS_NOT_INCREASING;
            }
            h = ((s - ta) / dt).clamp(0.0, 1.0);
        }
        Some(Span { j, j1: (j + 1).min(k1 - 1), h, k0, k1, st })
    }

    /// The track of sample `g`: the last one whose first sample is at most
    /// `g` (track 0 if none), from the sample offsets `soff` (at least two,
    /// not decreasing: the engine checks that). The shader first tries the
    /// track of its workgroup's first sample, which gives the same track;
    /// then it searches as here: a guess from equal sample counts, checked
    /// with its neighbours, then binary search.
    pub fn sample_track(g: usize, soff: &[u32]) -> usize {
        let tracks = soff.len() - 1;
        let rate = tracks as R / soff[tracks].max(1) as R;
        let tg = (g as R * rate).min((tracks - 1) as R) as usize;
        let (mut lo, mut hi) = (0usize, tracks);
        let at = |k: usize| soff[k] as usize;
        if at(tg) <= g {
            lo = tg;
            if at(tg + 1) > g {
                hi = tg + 1;
            } else if tg + 2 <= tracks && at(tg + 2) > g {
                (lo, hi) = (tg + 1, tg + 2);
            }
        } else {
            hi = tg;
            if tg > 0 && at(tg - 1) <= g { lo = tg - 1; }
        }
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if at(mid) <= g { lo = mid; } else { hi = mid; }
        }
        lo
    }

    /// The keys `k0..k1` of track `track`, clamped into the keys and
    /// times tables.
    pub fn track_keys(tables: &[Table<'_, R>], track: usize) -> (usize, usize) {
        let koff = tables[2].indices();
        let nkeys = tables[0].reals().len().min(tables[1].reals().len() / 4);
        let k1 = (koff[track + 1] as usize).min(nkeys);
        (((koff[track] as usize).min(k1)), k1)
    }

    /// Key `k` of the keys table: 4 scalars, NaN past its end.
    pub fn key(keys: &[R], k: usize) -> V4 {
        match keys.get(k * 4..k * 4 + 4) {
            Some(s) => load4(s),
            None => V4::splat(R::NAN),
        }
    }

    /// Element `g` of `sample` (see shaders/lib/sample.glsl), as a unit
    /// quaternion with its status.
    pub fn sample_one(flags: u32, g: usize, tables: &[Table<'_, R>], s: R) -> (V4, u32) {
        let Some(Span { j, j1, h, k0, k1, mut st }) = sample_span(g, tables, s) else {
            return (V4::splat(R::NAN), KEYS_NOT_INCREASING);
        };
        let keys = tables[1].reals();
        if flags & 15 == SQUAD {
            let (k, ks) = squad_keys(keys, j, j1, k0, k1);
            return (squad_at(&k, h), st | ks);
        }
        let (q0, s0) = quat_check(key(keys, j));
        let (q1, s1) = quat_check(key(keys, j1));
        st |= s0 | s1;
        let (q0, q1) = (v4(q0), v4(q1));
        let q = if flags & 15 == NLERP { nlerp(q0, q1, h) } else { slerp(q0, q1, h) };
        (q, st)
    }

    /// Squad's four quaternions on the span from key `j` to key `j1` of
    /// the track whose keys are `k0..k1`: the two keys, then Shoemake's
    /// inner control points of each (from its neighbours, the track's ends
    /// repeated), with the four keys' quat_check bits. They depend on the
    /// span only, not on where in it a sample falls.
    pub fn squad_keys(keys: &[R], j: usize, j1: usize, k0: usize, k1: usize) -> ([V4; 4], u32) {
        let (q0, s0) = quat_check(key(keys, j));
        let (q1, s1) = quat_check(key(keys, j1));
        let (qm, sm) = quat_check(key(keys, if j > k0 { j - 1 } else { k0 }));
        let (qp, sp) = quat_check(key(keys, (j1 + 1).min(k1 - 1)));
        let (q0, q1) = (v4(q0), v4(q1));
        let c0 = squad_control(v4(qm), q0, q1);
        let c1 = squad_control(q0, q1, v4(qp));
        ([q0, q1, c0, c1], s0 | s1 | sm | sp)
    }

    /// Squad at weight `h` on a span whose [`squad_keys`] are `k`.
    pub fn squad_at(k: &[V4; 4], h: R) -> V4 {
        V4::from_array(squad_at4(std::array::from_fn(|i| k[i].to_array()), h))
    }

    /// [`squad_at`] on arrays: three [`slerp_arc4`]s (vectorized by the
    /// CPU's lane loop).
    #[inline(always)]
    pub fn squad_at4(k: [[R; 4]; 4], h: R) -> [R; 4] {
        slerp_arc4(slerp_arc4(k[0], k[1], h), slerp_arc4(k[2], k[3], h), 2.0 * h * (1.0 - h))
    }

    /// The row-major matrix `sample_matrix` writes for a sampled
    /// quaternion `q`: [`rows`] of q normalized.
    pub fn unit_matrix(q: V4) -> [R; 9] {
        let r = rows(q / q.dot(q).sqrt());
        [r[0].x, r[0].y, r[0].z, r[1].x, r[1].y, r[1].z, r[2].x, r[2].y, r[2].z]
    }

    /// Element of `sample`: input the sample time; output its quaternion.
    pub fn sample(flags: u32, g: usize, tables: &[Table<'_, R>], i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let (q, st) = sample_one(flags, g, tables, i[0][0]);
        store(o[0], &q.to_array());
        st
    }

    /// Element of `sample_matrix`: as `sample`, writing the row-major matrix.
    pub fn sample_matrix(flags: u32, g: usize, tables: &[Table<'_, R>], i: &[&[R]], o: &mut [&mut [R]]) -> u32 {
        let (q, st) = sample_one(flags, g, tables, i[0][0]);
        store(o[0], &unit_matrix(q));
        st
    }
}

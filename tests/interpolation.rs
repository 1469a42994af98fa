//! Interpolation methods and `power`: the slerp edge cases of the field
//! notes (identical, 1e-6 rad apart, opposite signs, near 180°), exact
//! ends, constant angular speed, the fallbacks (bit 128), the Euler
//! conversions behind euler-lerp in all 24 sequences, slerp = p (p⁻¹q)^t,
//! and the GPU against the reference for every method in f32 and f64.

mod common;

use orient::interp::{EulerSeq, Method, Ortho};
use orient::status::{DEGENERATE, GIMBAL_LOCK, INVALID, NONFINITE, OUT_OF_RANGE};
use orient::Engine;
#[cfg(feature = "gpu")]
use orient::Real;

/// Every method, with Euler lerp in a Tait-Bryan and a proper sequence.
fn methods() -> Vec<Method> {
    vec![
        Method::Lerp,
        Method::Nlerp,
        Method::Slerp,
        Method::SlerpLong,
        Method::MatrixLerp(Ortho::Svd),
        Method::MatrixLerp(Ortho::Cross),
        Method::EulerLerp("xyz".parse().unwrap()),
        Method::EulerLerp("ZXZ".parse().unwrap()),
        Method::AxisAngle,
    ]
}

fn axis_angle(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let (s, c) = (angle / 2.0).sin_cos();
    [axis[0] / n * s, axis[1] / n * s, axis[2] / n * s, c]
}

fn dot(a: [f64; 4], b: [f64; 4]) -> f64 {
    a.iter().zip(&b).map(|(x, y)| x * y).sum()
}

/// Rotation angle between two unit quaternions, in [0, π]:
/// 4 atan2(|a − s b|, |a + s b|) with s the sign of a·b.
fn angle_between(a: [f64; 4], b: [f64; 4]) -> f64 {
    let s = if dot(a, b) < 0.0 { -1.0 } else { 1.0 };
    let norm = |f: &dyn Fn(f64, f64) -> f64| {
        a.iter()
            .zip(&b)
            .map(|(x, y)| f(*x, s * y).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    4.0 * norm(&|x, y| x - y).atan2(norm(&|x, y| x + y))
}

/// The hard pairs: identical, 1e-6 rad apart, opposite signs, near 180°,
/// exactly 180°, a generic pair, and antiparallel axes.
fn hard_pairs() -> Vec<([f64; 4], [f64; 4])> {
    let a = axis_angle([1.0, 2.0, 3.0], 0.7);
    vec![
        (a, a),
        (a, axis_angle([1.0, 2.0, 3.0], 0.7 + 1e-6)),
        (a, a.map(|c| -c)),
        (
            axis_angle([0.0, 0.0, 1.0], 0.1),
            axis_angle([0.0, 0.0, 1.0], 0.1 + std::f64::consts::PI - 1e-6),
        ),
        ([0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0]),
        (a, axis_angle([-2.0, 0.5, 1.0], 2.5)),
        (
            axis_angle([0.0, 0.0, 1.0], 1.0),
            axis_angle([0.0, 0.0, -1.0], 0.5),
        ),
    ]
}

/// The reference, the CPU backend and (with the `gpu` feature) the GPU,
/// with the validation layer on.
fn every_backend() -> Vec<Engine> {
    #[cfg_attr(not(feature = "gpu"), allow(unused_mut))]
    let mut engines = vec![
        common::reference(),
        Engine::new(orient::Backend::Cpu).unwrap(),
    ];
    #[cfg(feature = "gpu")]
    engines.push(common::gpu(Default::default()));
    engines
}

fn interp(engine: &Engine, a: [f64; 4], b: [f64; 4], t: f64, m: Method) -> ([f64; 4], u32) {
    let mut out = [[0.0f64; 4]];
    let st = engine.interpolate(&[a], &[b], &[t], m, &mut out).unwrap();
    (out[0], st.bits()[0])
}

#[test]
fn slerp_edge_cases_are_finite_unit_exact_at_the_ends_and_constant_speed() {
    let engines = [common::reference()];
    for engine in &engines {
        for (a, b) in hard_pairs() {
            let total = angle_between(a, b);
            let (q0, _) = interp(engine, a, b, 0.0, Method::Slerp);
            assert_eq!(q0, a, "t = 0 gives a exactly");
            let (q1, _) = interp(engine, a, b, 1.0, Method::Slerp);
            let b_aligned = if dot(a, b) < 0.0 { b.map(|c| -c) } else { b };
            assert_eq!(q1, b_aligned, "t = 1 gives b exactly (sign-aligned)");
            for k in 0..=20 {
                let t = k as f64 / 20.0;
                let (q, st) = interp(engine, a, b, t, Method::Slerp);
                assert_eq!(st, 0);
                assert!(q.iter().all(|c| c.is_finite()), "{q:?}");
                assert!((dot(q, q) - 1.0).abs() < 1e-14, "unit at t={t}: {q:?}");
                let d = angle_between(a, q);
                assert!(
                    (d - t * total).abs() < 1e-9,
                    "constant speed: t={t} d={d} total={total}"
                );
            }
        }
    }
}

#[cfg(feature = "gpu")]
#[test]
fn gpu_slerp_edge_cases_agree_with_the_f64_reference() {
    let gpu = common::gpu(Default::default());
    let reference = common::reference();
    for (a, b) in hard_pairs() {
        for k in 0..=16 {
            let t = k as f64 / 16.0;
            let (r, _) = interp(&reference, a, b, t, Method::Slerp);
            let (g, st) = interp(&gpu, a, b, t, Method::Slerp);
            assert_eq!(st, 0);
            let e = (0..4).map(|i| (g[i] - r[i]).abs()).fold(0.0, f64::max);
            assert!(e < 1e-14, "f64 gpu {g:?} vs reference {r:?}");
            let mut g32 = [[0.0f32; 4]];
            let st = gpu
                .interpolate(
                    &[a.map(|c| c as f32)],
                    &[b.map(|c| c as f32)],
                    &[t as f32],
                    Method::Slerp,
                    &mut g32,
                )
                .unwrap();
            assert_eq!(st.bits()[0] & !4, 0);
            let e = (0..4)
                .map(|i| (f64::from(g32[0][i]) - r[i]).abs())
                .fold(0.0, f64::max);
            assert!(
                e < 1e-6,
                "f32 gpu {:?} vs f64 reference {r:?}: {e:e}",
                g32[0]
            );
        }
    }
    common::assert_no_validation_messages(&gpu);
}

#[test]
fn slerp_equals_p_times_p_inverse_q_to_the_t() {
    let engine = common::reference();
    for (p, q) in hard_pairs() {
        for k in 0..=8 {
            let t = k as f64 / 8.0;
            let (s, _) = interp(&engine, p, q, t, Method::Slerp);
            let mut inv = [[0.0; 4]];
            engine.invert(&[p], &mut inv).unwrap();
            let mut d = [[0.0; 4]];
            engine.compose(&inv, &[q], &mut d).unwrap();
            let mut pw = [[0.0; 4]];
            engine.power(&d, &[t], &mut pw).unwrap();
            let mut r = [[0.0; 4]];
            engine.compose(&[p], &pw, &mut r).unwrap();
            let sign = if dot(s, r[0]) < 0.0 { -1.0 } else { 1.0 };
            let e = (0..4)
                .map(|i| (s[i] - sign * r[0][i]).abs())
                .fold(0.0, f64::max);
            assert!(e < 1e-12, "slerp {s:?} vs p (p^-1 q)^t {:?} at t={t}", r[0]);
        }
    }
}

#[test]
fn power_scales_the_angle_on_the_shortest_branch() {
    let engine = common::reference();
    let q = axis_angle([0.0, 1.0, 0.0], 2.0);
    let mut out = [[0.0; 4]; 3];
    let st = engine
        .power(
            &[q, q.map(|c| -c), [0.0, 0.0, 0.0, 1.0]],
            &[0.5, 0.5, 3.0],
            &mut out,
        )
        .unwrap();
    assert_eq!(st.union(), 0);
    let half = axis_angle([0.0, 1.0, 0.0], 1.0);
    for o in &out[..2] {
        assert!((0..4).all(|i| (o[i] - half[i]).abs() < 1e-15), "{o:?}");
    }
    assert_eq!(out[2], [0.0, 0.0, 0.0, 1.0]);
}

#[test]
fn long_arc_goes_the_other_way_and_flags_a_equal_b() {
    let engine = common::reference();
    let (a, b) = (
        axis_angle([0.0, 0.0, 1.0], 0.0),
        axis_angle([0.0, 0.0, 1.0], 1.0),
    );
    let (mid, st) = interp(&engine, a, b, 0.5, Method::SlerpLong);
    assert_eq!(st, 0);
    // Halfway round the long way: 0.5 - pi about z.
    let want = axis_angle([0.0, 0.0, 1.0], 0.5 - std::f64::consts::PI);
    assert!(dot(mid, want).abs() > 1.0 - 1e-12, "{mid:?}");
    for b in [a, a.map(|c| -c)] {
        let (q, st) = interp(&engine, a, b, 0.25, Method::SlerpLong);
        assert_eq!(st, DEGENERATE);
        assert!((dot(q, q) - 1.0).abs() < 1e-12);
    }
}

#[test]
fn fallbacks_set_bit_128() {
    let engine = common::reference();
    let id = [0.0, 0.0, 0.0, 1.0];
    let flip = [0.0, 0.0, 1.0, 0.0];
    for o in [Ortho::Svd, Ortho::Cross] {
        let (q, st) = interp(&engine, id, flip, 0.5, Method::MatrixLerp(o));
        assert_eq!(st, DEGENERATE, "{o:?}");
        assert!(q.iter().all(|c| c.is_finite()));
        let (_, st) = interp(&engine, id, flip, 0.25, Method::MatrixLerp(o));
        assert_eq!(st, 0, "{o:?}");
    }
    let (_, st) = interp(
        &engine,
        axis_angle([0.0, 0.0, 1.0], 1.0),
        axis_angle([0.0, 0.0, -1.0], 1.0),
        0.5,
        Method::AxisAngle,
    );
    assert_eq!(st, DEGENERATE);
    let (q, st) = interp(&engine, id, id.map(|c| -c), 0.5, Method::Lerp);
    assert_eq!((q, st), ([0.0; 4], DEGENERATE));
    let (_, st) = interp(&engine, id, flip, 1.5, Method::Slerp);
    assert_eq!(st, OUT_OF_RANGE);
    let (q, st) = interp(&engine, id, flip, f64::NAN, Method::Slerp);
    assert!(st & NONFINITE != 0 && q[0].is_nan());
}

#[test]
fn euler_conversions_round_trip_in_all_24_sequences() {
    // The conversions euler-lerp uses: the convert kernels' (rep.glsl).
    use orient::cpu::rep::f64::{euler_to_quat, quat_to_euler};
    let seqs: Vec<EulerSeq> = EulerSeq::all().collect();
    assert_eq!(seqs.len(), 24);
    let mut quats: Vec<[f64; 4]> = (0..200)
        .map(|i| {
            let f = i as f64;
            axis_angle(
                [(f * 0.37).sin(), (f * 1.3).cos(), (f * 0.11).sin() + 0.1],
                f * 0.1,
            )
        })
        .collect();
    for seq in &seqs {
        // Gimbal-locked rotations of this sequence: middle angle 0, ±π/2 or π.
        for mid in if seq.proper() {
            [0.0, std::f64::consts::PI]
        } else {
            [std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2]
        } {
            let q = euler_to_quat(seq.code(), glam::DVec3::new(0.3, mid, -0.4));
            quats.push(q.to_array());
        }
    }
    for seq in &seqs {
        for q in &quats {
            let qv = glam::DVec4::from_array(*q);
            let (e, st) = quat_to_euler(seq.code(), qv);
            let gimbal = st & orient::status::GIMBAL_LOCK != 0;
            let back = euler_to_quat(seq.code(), e);
            let d = dot(back.to_array(), *q).abs();
            assert!(
                d > 1.0 - 1e-12,
                "{seq:?} q={q:?} e={e:?} back={back:?} gimbal={gimbal}"
            );
            assert!(e.x.abs() <= std::f64::consts::PI && e.z.abs() <= std::f64::consts::PI);
            if gimbal {
                assert_eq!(e.z, 0.0, "third angle 0 at gimbal lock");
            }
        }
    }
}

#[test]
fn every_method_hits_the_ends() {
    let engine = common::reference();
    for m in methods() {
        for (a, b) in hard_pairs() {
            for (t, end) in [(0.0, a), (1.0, b)] {
                let (q, st) = interp(&engine, a, b, t, m);
                if st & (DEGENERATE | INVALID) != 0 || (m == Method::SlerpLong) {
                    continue;
                }
                let _ = st & GIMBAL_LOCK;
                let end_n: f64 = dot(end, end).sqrt();
                let d = dot(q, end).abs() / end_n / dot(q, q).sqrt();
                assert!(d > 1.0 - 1e-9, "{m:?} t={t}: {q:?} vs {end:?}");
            }
        }
    }
}

#[cfg(feature = "gpu")]
/// GPU against the reference for every method on seeded random pairs plus
/// the hard pairs, t in [0, 1] (some outside), in f32 and f64.
fn gpu_vs_reference<R: Real>(tol: f64) {
    gpu_vs_reference_for::<R>(&methods(), 700, tol);
}

#[cfg(feature = "gpu")]
/// The 24 Euler sequences, as euler-lerp methods.
fn every_euler_lerp() -> Vec<Method> {
    EulerSeq::all().map(Method::EulerLerp).collect()
}

#[cfg(feature = "gpu")]
#[test]
fn gpu_vs_reference_euler_lerp_in_all_24_sequences() {
    gpu_vs_reference_for::<f32>(&every_euler_lerp(), 150, 2e-5);
    gpu_vs_reference_for::<f64>(&every_euler_lerp(), 150, 1e-12);
}

#[cfg(feature = "gpu")]
fn gpu_vs_reference_for<R: Real>(methods: &[Method], n: usize, tol: f64) {
    let gpu = common::gpu(Default::default());
    let reference = common::reference();
    let inputs = common::kernel_inputs::<R>(orient::Kernel::Interpolate, n, 11);
    let mut a: Vec<[R; 4]> = inputs[0]
        .chunks(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect();
    let mut b: Vec<[R; 4]> = inputs[1]
        .chunks(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect();
    for (k, (x, y)) in hard_pairs().into_iter().enumerate() {
        a[k] = x.map(R::from_f64);
        b[k] = y.map(R::from_f64);
    }
    let t: Vec<R> = (0..n)
        .map(|i| R::from_f64((i as f64 * 0.618_034) % 1.2 - 0.1))
        .collect();
    for &m in methods {
        let mut g = vec![[R::default(); 4]; n];
        let mut r = g.clone();
        let sg = gpu.interpolate(&a, &b, &t, m, &mut g).unwrap();
        let sr = reference.interpolate(&a, &b, &t, m, &mut r).unwrap();
        common::assert_no_validation_messages(&gpu);
        for i in 0..n {
            assert_eq!(
                sg.bits()[i],
                sr.bits()[i],
                "{m:?} {} status of {i}: a={:?} b={:?} t={:?}",
                R::NAME,
                a[i],
                b[i],
                t[i]
            );
            let e = (0..4).fold(0.0f64, |e, c| {
                let (x, y) = (g[i][c].to_f64(), r[i][c].to_f64());
                if x.is_nan() && y.is_nan() {
                    e
                } else {
                    e.max((x - y).abs())
                }
            });
            assert!(
                e <= tol,
                "{m:?} {} element {i}: gpu {:?} vs reference {:?} ({e:e}) a={:?} b={:?} t={:?}",
                R::NAME,
                g[i],
                r[i],
                a[i],
                b[i],
                t[i]
            );
        }
    }
}

#[cfg(feature = "gpu")]
#[test]
fn gpu_vs_reference_every_method_f32() {
    gpu_vs_reference::<f32>(2e-5);
}

#[cfg(feature = "gpu")]
#[test]
fn gpu_vs_reference_every_method_f64() {
    gpu_vs_reference::<f64>(1e-12);
}

/// At exactly 180° (w = 0 for `power`, a · b = 0 for slerp and for a track's
/// keys) both signs of a quaternion are one rotation and both arcs are
/// shortest: every backend takes the one of the canonical rotation (as
/// scipy does), so q and −q give one result. Square roots of a half turn
/// about x are +90° about x; slerp halfway from either sign of the
/// identity to either sign of that half turn, and a track's sample there,
/// are too.
#[test]
fn half_turns_give_one_result_for_both_signs() {
    let x_half = [1.0, 0.0, 0.0, 0.0];
    let id = [0.0, 0.0, 0.0, 1.0];
    let want = axis_angle([1.0, 0.0, 0.0], std::f64::consts::FRAC_PI_2);
    let neg = |q: [f64; 4]| q.map(|c| -c);
    for engine in &every_backend() {
        let mut out = [[0.0; 4]; 4];
        engine
            .power(
                &[
                    x_half,
                    neg(x_half),
                    [0.0, -1.0, 0.0, 0.0],
                    [0.0, 0.0, -1.0, -0.0],
                ],
                &[0.5; 4],
                &mut out,
            )
            .unwrap();
        let roots = [
            want,
            want,
            axis_angle([0.0, 1.0, 0.0], std::f64::consts::FRAC_PI_2),
            axis_angle([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2),
        ];
        for (o, w) in out.iter().zip(roots) {
            assert!(angle_between(*o, w) < 1e-12, "power: {o:?}, want {w:?}");
        }
        for (a, b) in [
            (id, x_half),
            (neg(id), x_half),
            (id, neg(x_half)),
            (neg(id), neg(x_half)),
        ] {
            let (q, _) = interp(engine, a, b, 0.5, Method::Slerp);
            assert!(angle_between(q, want) < 1e-12, "slerp {a:?} {b:?}: {q:?}");
        }
        // The axis-angle method: a half turn's axis by its canonical sign.
        let z_quarter = axis_angle([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2);
        let (first, _) = interp(engine, z_quarter, x_half, 0.5, Method::AxisAngle);
        for b in [
            x_half,
            neg(x_half),
            [0.0, -1.0, 0.0, -0.0],
            [0.0, 1.0, 0.0, 0.0],
        ] {
            for a in [z_quarter, neg(z_quarter)] {
                let (q, _) = interp(engine, a, b, 0.5, Method::AxisAngle);
                let (r, _) = interp(engine, a, neg(b), 0.5, Method::AxisAngle);
                assert!(
                    angle_between(q, r) < 1e-12,
                    "axis-angle {a:?} {b:?}: {q:?} {r:?}"
                );
                if b[0] != 0.0 {
                    assert!(
                        angle_between(q, first) < 1e-12,
                        "axis-angle {a:?} {b:?}: {q:?}"
                    );
                }
            }
        }
        let tracks = orient::interp::Tracks::new(&[0.0, 1.0], &[id, neg(x_half)], &[0, 2]).unwrap();
        let mut s = [[0.0; 4]];
        engine
            .sample(
                &tracks,
                orient::interp::SampleMethod::Slerp,
                &[0.5],
                &[0, 1],
                &mut s,
            )
            .unwrap();
        assert!(angle_between(s[0], want) < 1e-12, "sample: {:?}", s[0]);
        #[cfg(feature = "gpu")]
        common::assert_no_validation_messages(engine);
    }
}

/// Slerp does not normalize its result again: for ends that are unit to
/// f32's rounding, |q| must still be 1 within a few ulp (2.6e-7 measured
/// over 2 M random slerps), at every t and on every backend, the CPU's
/// lane loop included (4099 elements: whole blocks and a tail), and both
/// ends are exact (a, and b brought into a's hemisphere).
#[test]
fn f32_slerp_is_unit_to_rounding_and_exact_at_the_ends() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
    let n = 4099;
    let mut unit = || {
        let q: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let l = dot(q, q).sqrt();
        q.map(|c| (c / l) as f32)
    };
    let a: Vec<[f32; 4]> = (0..n).map(|_| unit()).collect();
    let b: Vec<[f32; 4]> = (0..n).map(|_| unit()).collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(32);
    // Random t, and every 7th element at an end or at the middle.
    let t: Vec<f32> = (0..n)
        .map(|i| match i % 7 {
            0 => 0.0,
            1 => 1.0,
            2 => 0.5,
            _ => rng.random_range(0.0..1.0),
        })
        .collect();
    for engine in &every_backend() {
        let mut out = vec![[0.0f32; 4]; n];
        let st = engine
            .interpolate(&a, &b, &t, Method::Slerp, &mut out)
            .unwrap();
        for i in 0..n {
            assert_eq!(st.bits()[i], 0, "{:?} element {i}", engine.backend());
            let q = out[i].map(f64::from);
            let e = (dot(q, q).sqrt() - 1.0).abs();
            assert!(
                e < 5e-7,
                "{:?} element {i}: |q| - 1 = {e:e} for {q:?}",
                engine.backend()
            );
            let ab = dot(a[i].map(f64::from), b[i].map(f64::from));
            let b_aligned = if ab < 0.0 { b[i].map(|c| -c) } else { b[i] };
            if t[i] == 0.0 {
                assert_eq!(out[i], a[i], "{:?} element {i} at t = 0", engine.backend());
            } else if t[i] == 1.0 {
                assert_eq!(
                    out[i],
                    b_aligned,
                    "{:?} element {i} at t = 1",
                    engine.backend()
                );
            }
        }
        #[cfg(feature = "gpu")]
        common::assert_no_validation_messages(engine);
    }
}

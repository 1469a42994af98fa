//! Every conversion between rotation representations: GPU against the glam
//! twin for every direction and convention (hard cases included), round
//! trips, known answers that pin the conventions, and the error table of the
//! README (`cargo test --release --test conversions error_table -- --ignored
//! --nocapture`).

mod common;

use common::*;
use orient::rep::{self, ConvertOptions, EulerSeq, Orthonormalize, Rep};
use orient::status::{
    GIMBAL_LOCK, INVALID, NONFINITE, NON_ORTHOGONAL, REFLECTION, SINGULAR, ZERO_NORM,
};
use orient::{Engine, Real};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_2, PI};

fn all_reps() -> Vec<Rep> {
    let mut r = vec![Rep::Quat, Rep::Matrix, Rep::Rotvec, Rep::AxisAngle];
    r.extend(EulerSeq::all().map(Rep::Euler));
    r
}

fn opts() -> ConvertOptions {
    ConvertOptions::default()
}

/// Unit quaternions: the hard rotations (identity, 180° about each axis and
/// a diagonal, 1e-7 rad, π − 1e-7), then uniform random ones.
fn rotations(n: usize, seed: u64) -> Vec<f64> {
    let s = 1.0 / 3f64.sqrt();
    let t = 0.5e-7f64;
    let near_pi = 0.5 * (PI - 1e-7);
    let mut q = vec![
        [0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [s, s, s, 0.0],
        [-s, s, -s, 0.0],
        [t.sin(), 0.0, 0.0, t.cos()],
        [0.0, t.sin() * s, t.sin(), t.cos()],
        [near_pi.sin(), 0.0, 0.0, near_pi.cos()],
        [0.0, 0.0, -near_pi.sin(), near_pi.cos()],
        [0.5, 0.5, 0.5, 0.5],
        [-0.5, -0.5, -0.5, -0.5],
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    while q.len() < n {
        let v: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let n2: f64 = v.iter().map(|x| x * x).sum();
        if n2 > 1e-4 && n2 <= 1.0 {
            q.push(v.map(|x| x / n2.sqrt()));
        }
    }
    q.truncate(n);
    q.concat()
}

/// The hard inputs of one representation beyond converted rotations.
fn hard_inputs(rep: Rep) -> Vec<Vec<f64>> {
    let nan = f64::NAN;
    match rep {
        Rep::Quat => vec![
            vec![0.0, 0.0, 3.0, 3.0],
            vec![0.1, 0.2, 0.3, 0.4],
            vec![0.0, 0.0, 0.0, 0.0],
            vec![1e-13, 0.0, 0.0, 0.0],
            vec![nan, 0.0, 0.0, 1.0],
        ],
        Rep::Matrix => {
            let e = 1.0000001;
            vec![
                // Entries a hair beyond ±1: 180° about x, 90° about z.
                vec![e, 0.0, 0.0, 0.0, -e, 0.0, 0.0, 0.0, -e],
                vec![0.0, -e, 0.0, e, 0.0, 0.0, 0.0, 0.0, e],
                vec![-e, 0.0, 0.0, 0.0, -e, 0.0, 0.0, 0.0, e],
                // Non-orthogonal: scaled, sheared, general.
                vec![1.01, 0.1, 0.0, 0.0, 1.01, 0.0, 0.0, 0.0, 1.01],
                vec![2.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0],
                vec![0.9, 0.3, -0.2, -0.1, 1.1, 0.4, 0.3, -0.5, 0.8],
                // Reflection, singular, non-finite.
                vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0],
                vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
                vec![1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0],
                vec![nan, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            ]
        }
        Rep::Rotvec => vec![
            vec![0.0, 0.0, 0.0],
            vec![1e-7, 0.0, 0.0],
            vec![PI, 0.0, 0.0],
            vec![0.0, -PI, 0.0],
            vec![100.0, -50.0, 30.0],
            vec![0.0, nan, 0.0],
        ],
        Rep::AxisAngle => vec![
            vec![1.0, 0.0, 0.0, 0.0],
            vec![0.0, 0.0, 0.0, 0.0],
            vec![0.0, 0.0, 2.0, 1.0],
            vec![0.0, -1.0, 0.0, PI],
            vec![0.0, 0.0, 1.0, -0.5],
            vec![0.0, 0.0, 0.0, 1.0],
            vec![1.0, 0.0, 0.0, f64::INFINITY],
        ],
        Rep::Euler(seq) => {
            // Gimbal lock in this order, exactly and 1e-5 away, and NaN.
            let locks = if seq.proper() {
                [0.0, PI]
            } else {
                [FRAC_PI_2, -FRAC_PI_2]
            };
            let mut v = Vec::new();
            for (k, &l) in locks.iter().enumerate() {
                for d in [0.0f64, 1e-5, -1e-5] {
                    let mid = if seq.proper() && k == 0 {
                        l + d.abs()
                    } else {
                        l + d
                    };
                    v.push(vec![0.3 + d, mid, -1.2]);
                    v.push(vec![-2.5, mid, 2.9]);
                }
            }
            v.push(vec![4.0, 5.0, -7.0]);
            v.push(vec![nan, 0.0, 0.0]);
            v
        }
    }
}

/// Inputs in `rep` (f64): the hard inputs, then `n` rotations converted.
fn inputs(rep: Rep, n: usize, seed: u64) -> Vec<f64> {
    let reference = reference();
    let q = rotations(n, seed);
    let (mut v, st) = reference.convert_vec(Rep::Quat, rep, &opts(), &q).unwrap();
    st.check().unwrap();
    let hard: Vec<f64> = hard_inputs(rep).concat();
    v.splice(0..0, hard);
    v
}

/// The angle of the rotation between two unit quaternions (f64).
fn angle_between(a: &[f64], b: &[f64]) -> f64 {
    let d = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3])
        .abs()
        .min(1.0);
    // 2 atan2(|a - b|, |a + b|) on the sign-aligned pair: accurate near 0.
    let s = if a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0.0 {
        -1.0
    } else {
        1.0
    };
    let (mut dm, mut dp) = (0.0, 0.0);
    for k in 0..4 {
        dm += (a[k] - s * b[k]).powi(2);
        dp += (a[k] + s * b[k]).powi(2);
    }
    let _ = d;
    4.0 * dm.sqrt().atan2(dp.sqrt())
}

/// Output values of `rep` recomposed to f64 unit quaternions (reference).
fn as_quats<R: Real>(rep: Rep, v: &[R]) -> Vec<f64> {
    let v: Vec<f64> = v.iter().map(|x| x.to_f64()).collect();
    let o = ConvertOptions {
        orthonormalize: Orthonormalize::None,
        ..opts()
    };
    reference().convert_vec(rep, Rep::Quat, &o, &v).unwrap().0
}

fn tol<R: Real>() -> f64 {
    // Angle of the rotation between GPU and reference outputs. f32 near
    // gimbal lock (1e-5 away) is where Euler angles are ill-conditioned.
    if R::IS_F64 {
        1e-14
    } else {
        2e-6
    }
}

/// Every direction on `gpu` (or any backend) against the reference twin:
/// equal status, NaN exactly where invalid, finite elsewhere, the same
/// rotation within [`tol`].
fn gpu_vs_reference<R: Real>(gpu: &Engine) {
    let reference = reference();
    let reps = all_reps();
    for (k, &from) in reps.iter().enumerate() {
        let input = cast::<R>(&inputs(from, 70, k as u64));
        for &to in &reps {
            let (a, sa) = gpu.convert_vec(from, to, &opts(), &input).unwrap();
            let (b, sb) = reference.convert_vec(from, to, &opts(), &input).unwrap();
            assert_no_validation_messages(gpu);
            let w = to.elem().width();
            let (qa, qb) = (as_quats(to, &a), as_quats(to, &b));
            for i in 0..sa.bits().len() {
                let what = || {
                    format!(
                        "{} -> {} {} element {i}: gpu {:?} reference {:?}",
                        from.name(),
                        to.name(),
                        R::NAME,
                        &a[i * w..(i + 1) * w],
                        &b[i * w..(i + 1) * w]
                    )
                };
                assert_eq!(sa.bits()[i], sb.bits()[i], "status of {}", what());
                if sa.bits()[i] & INVALID != 0 {
                    assert!(
                        a[i * w..(i + 1) * w].iter().all(|x| x.to_f64().is_nan()),
                        "{}",
                        what()
                    );
                    continue;
                }
                assert!(
                    a[i * w..(i + 1) * w].iter().all(|x| x.to_f64().is_finite()),
                    "{}",
                    what()
                );
                let e = angle_between(&qa[i * 4..i * 4 + 4], &qb[i * 4..i * 4 + 4]);
                assert!(e <= tol::<R>(), "error angle {e:.2e}: {}", what());
            }
        }
    }
}

#[cfg(feature = "gpu")]
#[test]
fn gpu_matches_reference_every_direction_f32() {
    gpu_vs_reference::<f32>(&gpu(Default::default()));
}

#[cfg(feature = "gpu")]
#[test]
fn gpu_matches_reference_every_direction_f64() {
    gpu_vs_reference::<f64>(&gpu(Default::default()));
}

/// The multi-threaded CPU backend on the same inputs (and the CPU-only
/// build's check that no hard case panics or leaks NaN).
#[test]
fn cpu_matches_reference_every_direction() {
    let cpu = Engine::new(orient::Backend::Cpu).unwrap();
    gpu_vs_reference::<f32>(&cpu);
    gpu_vs_reference::<f64>(&cpu);
}

/// A → B → A on random and hard rotations recomposes to the exact rotation.
fn round_trips<R: Real>(engine: &Engine) {
    let reps = all_reps();
    // Two conversions and three roundings of the stored values.
    let bound: f64 = if R::IS_F64 { 1e-14 } else { 2e-6 };
    for (k, &a) in reps.iter().enumerate() {
        let exact = rotations(200, 100 + k as u64);
        let (input, _) = reference()
            .convert_vec(Rep::Quat, a, &opts(), &exact)
            .unwrap();
        let input = cast::<R>(&input);
        // The input as a rotation (Euler input may have met the lock rule).
        let exact = as_quats(a, &input);
        for &b in &reps {
            let (mid, st1) = engine.convert_vec(a, b, &opts(), &input).unwrap();
            let (back, st2) = engine.convert_vec(b, a, &opts(), &mid).unwrap();
            assert!(st1.check().is_ok() && st2.check().is_ok());
            let q = as_quats(a, &back);
            for i in 0..exact.len() / 4 {
                let e = angle_between(&q[i * 4..i * 4 + 4], &exact[i * 4..i * 4 + 4]);
                // Within the lock threshold of gimbal lock the third angle is
                // set to 0 (as scipy does), which moves the rotation by up to
                // about 1.5 times the threshold (1e-7 f64, 1e-6 f32).
                let locked = (st1.bits()[i] | st2.bits()[i]) & GIMBAL_LOCK != 0;
                let bound = if locked {
                    bound.max(if R::IS_F64 { 1.5e-7 } else { 1.5e-6 } * 1.5)
                } else {
                    bound
                };
                assert!(
                    e <= bound,
                    "{} -> {} -> {} {} element {i}: error {e:.2e}",
                    a.name(),
                    b.name(),
                    a.name(),
                    R::NAME
                );
            }
        }
    }
}

#[test]
fn round_trips_reference() {
    round_trips::<f32>(&reference());
    round_trips::<f64>(&reference());
}

#[cfg(feature = "gpu")]
#[test]
fn round_trips_gpu() {
    let gpu = gpu(Default::default());
    round_trips::<f32>(&gpu);
    round_trips::<f64>(&gpu);
    assert_no_validation_messages(&gpu);
}

fn conv(from: Rep, to: Rep, o: &ConvertOptions, v: &[f64]) -> (Vec<f64>, u32) {
    let (out, st) = reference().convert_vec(from, to, o, v).unwrap();
    (out, st.union())
}

fn euler(s: &str) -> Rep {
    Rep::Euler(s.parse().unwrap())
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

/// Row-major product of 3×3 matrices.
fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    (0..9)
        .map(|k| (0..3).map(|m| a[k / 3 * 3 + m] * b[m * 3 + k % 3]).sum())
        .collect()
}

fn elementary(axis: usize, t: f64) -> Vec<f64> {
    let (s, c) = t.sin_cos();
    match axis {
        0 => vec![1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c],
        1 => vec![c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c],
        _ => vec![c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0],
    }
}

#[test]
fn euler_conventions_pinned() {
    let (a, b, c) = (0.3, -0.7, 1.1);
    for seq in EulerSeq::all() {
        let ax = seq.axes();
        let m = if seq.intrinsic() {
            mul(
                &mul(&elementary(ax[0], a), &elementary(ax[1], b)),
                &elementary(ax[2], c),
            )
        } else {
            mul(
                &mul(&elementary(ax[2], c), &elementary(ax[1], b)),
                &elementary(ax[0], a),
            )
        };
        let (got, st) = conv(Rep::Euler(seq), Rep::Matrix, &opts(), &[a, b, c]);
        assert_eq!(st, 0);
        assert!(close(&got, &m, 1e-15), "{seq}: {got:?} vs {m:?}");
        // XYZ(a, b, c) is zyx(c, b, a), and the other way round.
        let rev: String = seq.name().chars().rev().collect();
        let flipped: String = if seq.intrinsic() {
            rev.to_lowercase()
        } else {
            rev.to_uppercase()
        };
        let (m2, _) = conv(euler(&flipped), Rep::Matrix, &opts(), &[c, b, a]);
        assert!(close(&m2, &m, 1e-15), "{seq} vs {flipped}");
    }
    // The lecture's airplane: yaw α about y, pitch β about x, roll γ about z,
    // R = R_y(α) R_x(β) R_z(γ): intrinsic YXZ.
    let m = mul(
        &mul(&elementary(1, a), &elementary(0, b)),
        &elementary(2, c),
    );
    let (q, _) = conv(Rep::Matrix, Rep::Quat, &opts(), &m);
    let (e, st) = conv(Rep::Quat, euler("YXZ"), &opts(), &q);
    assert_eq!(st, 0);
    assert!(close(&e, &[a, b, c], 1e-14), "{e:?}");
    // Degrees in and out.
    let deg = ConvertOptions {
        degrees: true,
        ..opts()
    };
    let (e, _) = conv(euler("zyx"), euler("XYZ"), &deg, &[10.0, 20.0, 30.0]);
    assert!(close(&e, &[30.0, 20.0, 10.0], 1e-12), "{e:?}");
    let (aa, _) = conv(Rep::Rotvec, Rep::AxisAngle, &deg, &[0.0, 90.0, 0.0]);
    assert!(close(&aa, &[0.0, 1.0, 0.0, 90.0], 1e-12), "{aa:?}");
}

#[test]
fn euler_ranges_and_gimbal_lock() {
    let q = rotations(500, 9);
    for seq in EulerSeq::all() {
        let (e, st) = conv(Rep::Quat, Rep::Euler(seq), &opts(), &q);
        assert_eq!(st & INVALID, 0);
        let (lo, hi) = if seq.proper() {
            (0.0, PI)
        } else {
            (-FRAC_PI_2, FRAC_PI_2)
        };
        for t in e.chunks(3) {
            assert!(
                t[0].abs() <= PI && t[2].abs() <= PI && t[1] >= lo && t[1] <= hi,
                "{seq}: {t:?}"
            );
        }
        // Exactly at the lock: status 64, third angle 0, recomposes.
        for mid in if seq.proper() {
            [0.0, PI]
        } else {
            [FRAC_PI_2, -FRAC_PI_2]
        } {
            let input = [0.4, mid, -0.9];
            let (out, st) = conv(Rep::Euler(seq), Rep::Euler(seq), &opts(), &input);
            assert_eq!(st, GIMBAL_LOCK, "{seq} {input:?}");
            assert_eq!(out[2], 0.0, "{seq}: {out:?}");
            let (q1, _) = conv(Rep::Euler(seq), Rep::Quat, &opts(), &input);
            let (q2, _) = conv(Rep::Euler(seq), Rep::Quat, &opts(), &out);
            assert!(angle_between(&q1, &q2) < 1e-14, "{seq}");
            for r in [Rep::Quat, Rep::Matrix] {
                let (v, _) = conv(Rep::Euler(seq), r, &opts(), &input);
                let (_, st) = conv(r, Rep::Euler(seq), &opts(), &v);
                assert_eq!(st, GIMBAL_LOCK, "{seq} via {}", r.name());
            }
            // In f32 too, on the GPU and the twin alike (tested elsewhere).
            let input32 = input.map(|x| x as f32);
            let (o32, st32) = reference()
                .convert_vec(Rep::Euler(seq), Rep::Euler(seq), &opts(), &input32)
                .unwrap();
            assert_eq!(st32.union(), GIMBAL_LOCK, "{seq} f32: {o32:?}");
        }
    }
}

#[test]
fn rotvec_and_axis_angle_edges() {
    // 180° about x: the axis whose first nonzero is positive, |rotvec| = π.
    for q in [[1.0, 0.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0]] {
        let (aa, _) = conv(Rep::Quat, Rep::AxisAngle, &opts(), &q);
        assert_eq!(aa, vec![1.0, 0.0, 0.0, PI]);
        let (rv, _) = conv(Rep::Quat, Rep::Rotvec, &opts(), &q);
        assert_eq!(rv, vec![PI, 0.0, 0.0]);
    }
    let (aa, _) = conv(Rep::Quat, Rep::AxisAngle, &opts(), &[0.0, -1.0, 0.0, 0.0]);
    assert_eq!(aa, vec![0.0, 1.0, 0.0, PI]);
    // Identity: axis (1, 0, 0), angle 0; rotvec 0.
    let (aa, _) = conv(Rep::Quat, Rep::AxisAngle, &opts(), &[0.0, 0.0, 0.0, -1.0]);
    assert_eq!(aa, vec![1.0, 0.0, 0.0, 0.0]);
    // 1e-7 rad: series, full relative precision, both ways.
    let (q, _) = conv(Rep::Rotvec, Rep::Quat, &opts(), &[0.0, 1e-7, 0.0]);
    assert!(
        (q[1] - 0.5e-7).abs() < 1e-22 && (q[3] - 0.5e-7f64.cos()).abs() < 2e-16,
        "{q:?}"
    );
    let (rv, _) = conv(Rep::Quat, Rep::Rotvec, &opts(), &q);
    assert!((rv[1] - 1e-7).abs() < 1e-22, "{rv:?}");
    let (aa32, _) = reference()
        .convert_vec(Rep::Rotvec, Rep::AxisAngle, &opts(), &[0.0f32, 0.0, 1e-7])
        .unwrap();
    assert!((aa32[3] - 1e-7).abs() < 1e-13 && aa32[2] == 1.0, "{aa32:?}");
    // Long rotation vectors come back with |r| <= π.
    let (rv, _) = conv(Rep::Rotvec, Rep::Rotvec, &opts(), &[0.0, 0.0, 1.5 * PI]);
    assert!(close(&rv, &[0.0, 0.0, -0.5 * PI], 1e-14), "{rv:?}");
    // Axis-angle input: zero axis valid only at angle 0; non-unit axis normalized.
    assert_eq!(
        conv(Rep::AxisAngle, Rep::Quat, &opts(), &[0.0; 4]),
        (vec![0.0, 0.0, 0.0, 1.0], 0)
    );
    let (_, st) = conv(Rep::AxisAngle, Rep::Quat, &opts(), &[0.0, 0.0, 0.0, 1.0]);
    assert_eq!(st, ZERO_NORM);
    let (q, st) = conv(
        Rep::AxisAngle,
        Rep::Quat,
        &opts(),
        &[0.0, 0.0, 2.0, FRAC_PI_2],
    );
    assert_eq!(st, orient::status::NON_UNIT);
    assert!(close(&q, &[0.0, 0.0, 0.5f64.sqrt(), 0.5f64.sqrt()], 1e-15));
}

#[test]
fn matrices_orthonormalized_or_rejected() {
    // scipy's from_matrix of this sheared matrix (its polar factor).
    let m = [1.01, 0.1, 0.0, 0.0, 1.01, 0.0, 0.0, 0.0, 1.01];
    let (r, st) = conv(Rep::Matrix, Rep::Matrix, &opts(), &m);
    assert_eq!(st, NON_ORTHOGONAL);
    let t = 0.1f64.atan2(2.02);
    let want = [t.cos(), t.sin(), 0.0, -t.sin(), t.cos(), 0.0, 0.0, 0.0, 1.0];
    assert!(close(&r, &want, 1e-15), "{r:?}");
    // Cross method: a = a'/|a'|, b = normalize(c' x a'), c = a x b.
    let cross = ConvertOptions {
        orthonormalize: Orthonormalize::Cross,
        ..opts()
    };
    let (r, st) = conv(Rep::Matrix, Rep::Matrix, &cross, &m);
    assert_eq!(st, NON_ORTHOGONAL);
    assert!(
        close(&r, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], 1e-15),
        "{r:?}"
    );
    // As given: the largest-pivot quaternion of the raw matrix.
    let none = ConvertOptions {
        orthonormalize: Orthonormalize::None,
        ..opts()
    };
    let (q, st) = conv(Rep::Matrix, Rep::Quat, &none, &m);
    assert_eq!(st, NON_ORTHOGONAL);
    assert!(
        close(
            &q,
            &[
                0.0,
                0.0,
                -0.1 / (0.1f64.powi(2) + 4.03f64.powi(2)).sqrt(),
                4.03 / (0.1f64.powi(2) + 4.03f64.powi(2)).sqrt()
            ],
            1e-15
        ),
        "{q:?}"
    );
    // A scaled rotation projects back onto it; strongly anisotropic too.
    let rot = elementary(2, 0.8);
    let scaled: Vec<f64> = rot.iter().map(|x| 3.0 * x).collect();
    let (r, _) = conv(Rep::Matrix, Rep::Matrix, &opts(), &scaled);
    assert!(close(&r, &rot, 1e-15));
    let aniso = mul(&rot, &[1e3, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1e-3]);
    let (r, _) = conv(Rep::Matrix, Rep::Matrix, &opts(), &aniso);
    assert!(close(&r, &rot, 1e-13), "{r:?}");
    // Entries a hair beyond ±1: never NaN, in every representation.
    let e = 1.0000001;
    for m in [
        [e, 0.0, 0.0, 0.0, -e, 0.0, 0.0, 0.0, -e],
        [-e, 0.0, 0.0, 0.0, -e, 0.0, 0.0, 0.0, e],
    ] {
        for to in all_reps() {
            for o in [opts(), cross, none] {
                let (v, st) = conv(Rep::Matrix, to, &o, &m);
                assert_eq!(st & INVALID, 0);
                assert!(v.iter().all(|x| x.is_finite()), "{} {v:?}", to.name());
            }
        }
    }
    // Reflections and singular matrices are rejected, whatever the method.
    for o in [opts(), cross, none] {
        let (v, st) = conv(
            Rep::Matrix,
            Rep::Quat,
            &o,
            &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0],
        );
        assert_eq!(st, REFLECTION);
        assert!(v.iter().all(|x| x.is_nan()));
        let (_, st) = conv(
            Rep::Matrix,
            Rep::Quat,
            &o,
            &[1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0],
        );
        assert_eq!(st, SINGULAR);
    }
    let (_, st) = conv(Rep::Matrix, euler("xyz"), &opts(), &[f64::NAN; 9]);
    assert_eq!(st, NONFINITE);
}

#[test]
fn quaternions_written_canonical() {
    let (q, st) = conv(Rep::Quat, Rep::Quat, &opts(), &[0.0, -0.6, 0.0, -0.8]);
    assert_eq!((q, st), (vec![0.0, 0.6, 0.0, 0.8], 0));
    let (q, _) = conv(Rep::Quat, Rep::Quat, &opts(), &[0.0, -0.6, 0.8, 0.0]);
    assert_eq!(q, vec![0.0, 0.6, -0.8, 0.0]);
    let (_, st) = conv(Rep::Quat, Rep::Matrix, &opts(), &[0.0; 4]);
    assert_eq!(st, ZERO_NORM);
}

#[test]
fn unwrap_makes_sequences_continuous() {
    let seq: EulerSeq = "xyz".parse().unwrap();
    // A turn about x past ±π: wraps in as_euler, continuous after unwrap.
    let steps: Vec<f64> = (0..40).map(|k| -3.0 + 0.2 * k as f64).collect();
    let input: Vec<f64> = steps.iter().flat_map(|&t| [t, 0.2, -0.1]).collect();
    let (mut e, _) = conv(Rep::Euler(seq), Rep::Euler(seq), &opts(), &input);
    assert!(e
        .chunks(3)
        .zip(e.chunks(3).skip(1))
        .any(|(a, b)| (a[0] - b[0]).abs() > 6.0));
    rep::unwrap_euler(&mut e, seq, false).unwrap();
    for (a, b) in e.chunks(3).zip(e.chunks(3).skip(1)) {
        assert!(
            (a[0] - b[0]).abs() < 0.21 && (a[1] - b[1]).abs() < 1e-9,
            "{a:?} {b:?}"
        );
    }
    assert!(close(&e, &input, 1e-12), "unwrapped angles are the input's");
    // Through the pitch limit: the other family keeps it continuous.
    let input: Vec<f64> = (0..30)
        .flat_map(|k| [0.1, 1.2 + 0.03 * k as f64, 0.2])
        .collect();
    let (mut e, _) = conv(Rep::Euler(seq), Rep::Euler(seq), &opts(), &input);
    rep::unwrap_euler(&mut e, seq, false).unwrap();
    assert!(close(&e, &input, 1e-12), "{e:?}");
    // A partial row is refused, and nothing is changed.
    let mut partial = e[..4].to_vec();
    assert!(matches!(
        rep::unwrap_euler(&mut partial, seq, false),
        Err(orient::Error::Config(_))
    ));
    assert_eq!(partial, e[..4]);
}

/// The README's table: the error-rotation angle of each conversion against
/// the exact (f64) rotation, GPU and CPU, f32 and f64, on 20,000 uniform
/// random rotations (Euler rows: the worst of the 24 conventions). Inputs
/// are the exact rotations written in the source representation and
/// rounded to the precision, so f32 figures include that rounding.
#[cfg(feature = "gpu")]
#[test]
#[ignore]
fn error_table() {
    let gpu = gpu(Default::default());
    let cpu = orient::Engine::new(orient::Backend::Cpu).unwrap();
    let classes: Vec<(&str, Vec<Rep>)> = vec![
        ("quat", vec![Rep::Quat]),
        ("matrix", vec![Rep::Matrix]),
        ("rotvec", vec![Rep::Rotvec]),
        ("axis-angle", vec![Rep::AxisAngle]),
        ("euler (24)", EulerSeq::all().map(Rep::Euler).collect()),
    ];
    // Uniform random rotations only (the hard ones of `rotations` come first).
    let exact = rotations(20_012, 2024).split_off(12 * 4);
    fn worst<R: Real>(e: &Engine, from: Rep, to: Rep, exact: &[f64]) -> f64 {
        let (input, _) = reference()
            .convert_vec(Rep::Quat, from, &opts(), exact)
            .unwrap();
        let (out, _) = e
            .convert_vec(from, to, &opts(), &cast::<R>(&input))
            .unwrap();
        let q = as_quats(to, &out);
        (0..exact.len() / 4)
            .map(|i| angle_between(&q[i * 4..i * 4 + 4], &exact[i * 4..i * 4 + 4]))
            .fold(0.0, f64::max)
    }
    let mut table = String::from(
        "| from → to | GPU f32 | CPU f32 | GPU f64 | CPU f64 |\n|---|---:|---:|---:|---:|\n",
    );
    for (fname, froms) in &classes {
        for (tname, tos) in &classes {
            let mut m = [0.0f64; 4];
            for &f in froms {
                for &t in tos {
                    // euler → euler: each sequence to itself and to its
                    // reversed twin (XYZ ↔ zyx), 48 pairs.
                    if let (Rep::Euler(a), Rep::Euler(b)) = (f, t) {
                        let rev: String = a.name().chars().rev().collect();
                        let twin = if a.intrinsic() {
                            rev.to_lowercase()
                        } else {
                            rev.to_uppercase()
                        };
                        if a != b && b.name() != twin {
                            continue;
                        }
                    }
                    m[0] = m[0].max(worst::<f32>(&gpu, f, t, &exact));
                    m[1] = m[1].max(worst::<f32>(&cpu, f, t, &exact));
                    m[2] = m[2].max(worst::<f64>(&gpu, f, t, &exact));
                    m[3] = m[3].max(worst::<f64>(&cpu, f, t, &exact));
                }
            }
            table.push_str(&format!(
                "| {fname} → {tname} | {:.1e} | {:.1e} | {:.1e} | {:.1e} |\n",
                m[0], m[1], m[2], m[3]
            ));
        }
    }
    // Per-angle Euler error of quat → euler in f32, away from gimbal lock
    // (middle angle more than 0.01 rad from it), against the f64 angles.
    let mut m = [0.0f64; 2];
    for seq in EulerSeq::all() {
        let to = Rep::Euler(seq);
        let (ex, _) = reference()
            .convert_vec(Rep::Quat, to, &opts(), &exact)
            .unwrap();
        for (k, e) in [&gpu, &cpu].into_iter().enumerate() {
            let got = e
                .convert_vec(Rep::Quat, to, &opts(), &cast::<f32>(&exact))
                .unwrap()
                .0;
            for (g, x) in got.chunks(3).zip(ex.chunks(3)) {
                let lock = if seq.proper() {
                    x[1].min(PI - x[1])
                } else {
                    FRAC_PI_2 - x[1].abs()
                };
                if lock > 0.01 {
                    for j in 0..3 {
                        let d = (f64::from(g[j]) - x[j]).abs();
                        m[k] = m[k].max(d.min(2.0 * PI - d));
                    }
                }
            }
        }
    }
    table.push_str(&format!(
        "| quat → euler (24), largest per-angle error, ≥ 0.01 rad from gimbal lock | {:.1e} | {:.1e} | – | – |\n",
        m[0], m[1]
    ));
    println!("{table}");
    assert_no_validation_messages(&gpu);
}

/// Writes inputs and orient's outputs for `scripts/scipy_check_reps.py`, which
/// compares them with scipy's `Rotation` (offline; not part of CI):
/// `ORIENT_SCIPY_DIR=DIR cargo test --test conversions scipy_dump --
/// --ignored && python3 scripts/scipy_check_reps.py DIR`.
#[test]
#[ignore]
fn scipy_dump() {
    let dir = std::env::var("ORIENT_SCIPY_DIR").expect("set ORIENT_SCIPY_DIR");
    std::fs::create_dir_all(&dir).unwrap();
    let save = |name: &str, shape: &[usize], d: &[f64]| {
        let mut f = std::fs::File::create(format!("{dir}/{name}.npy")).unwrap();
        orient::npy::write(&mut f, shape, d).unwrap();
    };
    let e = reference();
    let n = 300;
    let q = rotations(n, 1);
    save("q", &[n, 4], &q);
    for seq in EulerSeq::all() {
        let (a, _) = e
            .convert_vec(Rep::Quat, Rep::Euler(seq), &opts(), &q)
            .unwrap();
        save(&format!("e_{}", seq.name()), &[n, 3], &a);
        // Exactly at gimbal lock: orient's angles (third 0) and quaternion.
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let g: Vec<f64> = (0..20)
            .flat_map(|k| {
                let lock = match (seq.proper(), k % 2) {
                    (true, 0) => 0.0,
                    (true, _) => PI,
                    (false, 0) => FRAC_PI_2,
                    (false, _) => -FRAC_PI_2,
                };
                [
                    rng.random_range(-3.0..3.0),
                    lock,
                    rng.random_range(-3.0..3.0),
                ]
            })
            .collect();
        save(&format!("gin_{}", seq.name()), &[20, 3], &g);
        let (gq, _) = e
            .convert_vec(Rep::Euler(seq), Rep::Quat, &opts(), &g)
            .unwrap();
        save(&format!("gq_{}", seq.name()), &[20, 4], &gq);
        let (ge, st) = e
            .convert_vec(Rep::Euler(seq), Rep::Euler(seq), &opts(), &g)
            .unwrap();
        assert!(st.bits().iter().all(|b| b & GIMBAL_LOCK != 0));
        save(&format!("ge_{}", seq.name()), &[20, 3], &ge);
    }
    for (name, rep) in [
        ("rv", Rep::Rotvec),
        ("aa", Rep::AxisAngle),
        ("m", Rep::Matrix),
    ] {
        let (v, _) = e.convert_vec(Rep::Quat, rep, &opts(), &q).unwrap();
        let shape = if rep == Rep::Matrix {
            vec![n, 3, 3]
        } else {
            vec![n, rep.elem().width()]
        };
        save(name, &shape, &v);
    }
    // Non-orthogonal matrices (det > 0) and their nearest rotations.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (m, _) = e.convert_vec(Rep::Quat, Rep::Matrix, &opts(), &q).unwrap();
    let noisy: Vec<f64> = m.iter().map(|x| x + rng.random_range(-0.2..0.2)).collect();
    save("mn", &[n, 3, 3], &noisy);
    let (mq, _) = e
        .convert_vec(Rep::Matrix, Rep::Quat, &opts(), &noisy)
        .unwrap();
    save("mnq", &[n, 4], &mq);
}

/// Matrices M = U diag(σ) Vᵀ of large condition numbers and det > 0, whose
/// nearest rotation (the polar factor) is U Vᵀ: every backend returns it,
/// within the precision the condition allows, and none calls a matrix a
/// reflection. The determinant by cofactors in plain arithmetic lost its
/// sign here (condition 1e12 in f64, 1e6 in f32), which sent the polar
/// iteration to a rotation about π away or flagged bit 16.
fn ill_conditioned<R: Real>(engine: &Engine) {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut quat = || {
        let v: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        glam::DQuat::from_array(v.map(|x| x / n))
    };
    let (spectra, eps): (&[[f64; 3]], f64) = if R::IS_F64 {
        let s: &[[f64; 3]] = &[[1e10, 1e2, 1e-2], [1e11, 10.0, 1.0], [1e12, 1e6, 1.0]];
        (s, f64::EPSILON / 2.0)
    } else {
        (
            &[[1e3, 1.0, 1e-3], [1e5, 1.0, 0.1]],
            f64::from(f32::EPSILON) / 2.0,
        )
    };
    for &sigma in spectra {
        let tol = 8.0 * eps * sigma[0] / (sigma[1] + sigma[2]);
        let (mut m, mut want) = (Vec::new(), Vec::new());
        for _ in 0..40 {
            let (u, v) = (
                glam::DMat3::from_quat(quat()),
                glam::DMat3::from_quat(quat()),
            );
            let a = u * glam::DMat3::from_diagonal(glam::DVec3::from(sigma)) * v.transpose();
            // Row-major scalars of a (glam is column-major).
            m.extend(a.transpose().to_cols_array());
            let q = glam::DQuat::from_mat3(&(u * v.transpose())).to_array();
            want.extend(q);
        }
        let (q, st) = engine
            .convert_vec(Rep::Matrix, Rep::Quat, &opts(), &cast::<R>(&m))
            .unwrap();
        let q: Vec<f64> = q.iter().map(|x| x.to_f64()).collect();
        for i in 0..40 {
            let bits = st.bits()[i];
            assert_eq!(
                bits & !NON_ORTHOGONAL,
                0,
                "σ {sigma:?} {} element {i}: status {bits}",
                R::NAME
            );
            let e = angle_between(&q[4 * i..4 * i + 4], &want[4 * i..4 * i + 4]);
            assert!(
                e < tol,
                "σ {sigma:?} {} element {i}: {e:.2e} rad from U Vᵀ",
                R::NAME
            );
        }
    }
    // Finite entries whose plain determinant (and its error bound)
    // overflows, where the accurate one is -1e307: a reflection on every
    // backend, the CPU's lanes included (64 copies). f64 only: in f32 the
    // entries themselves overflow.
    if R::IS_F64 {
        let m = overflowing_det_matrix().repeat(64);
        let (_, st) = engine
            .convert_vec(Rep::Matrix, Rep::Quat, &opts(), &cast::<R>(&m))
            .unwrap();
        assert!(
            st.bits().iter().all(|&b| b == REFLECTION),
            "{:?}",
            st.bits()
        );
    }
}

#[test]
fn ill_conditioned_matrices_keep_their_rotation() {
    for backend in [orient::Backend::Reference, orient::Backend::Cpu] {
        let engine = Engine::new(backend).unwrap();
        ill_conditioned::<f32>(&engine);
        ill_conditioned::<f64>(&engine);
    }
    #[cfg(feature = "gpu")]
    {
        let g = gpu(Default::default());
        ill_conditioned::<f32>(&g);
        ill_conditioned::<f64>(&g);
        assert_no_validation_messages(&g);
    }
}

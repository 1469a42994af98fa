//! The oracle itself, checked against independent math (so a wrong twin
//! cannot pass the GPU diff by agreeing with a wrong kernel), on the CPU
//! backends only: no GPU needed.

mod common;

use common::*;
use orient::{status, Backend, Engine, Kernel};

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn rotation_conventions() {
    let e = reference();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    // 90 degrees about z (x,y,z,w) takes x to y: active, right-handed.
    let (out, st) = e
        .rotate_vec(&[[1.0f64, 0.0, 0.0]], &[[0.0, 0.0, h, h]])
        .unwrap();
    assert_eq!(st.bits(), vec![0]);
    assert!(close(&out[0], &[0.0, 1.0, 0.0], 1e-15), "{out:?}");
    // The matrix acts on column vectors, stored row-major: row 1 is (1,0,0)... for Rz(90).
    let mut m = [[0.0f64; 9]];
    e.quat_to_matrix(&[[0.0, 0.0, h, h]], &mut m).unwrap();
    assert!(
        close(
            &m[0],
            &[0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            1e-15
        ),
        "{m:?}"
    );
    // a * b applies b first: Rx(90) then Rz(90) takes y to z, then z stays z.
    let rx = [h, 0.0, 0.0, h];
    let rz = [0.0, 0.0, h, h];
    let mut ab = [[0.0f64; 4]];
    e.compose(&[rz], &[rx], &mut ab).unwrap();
    let (p, _) = e.rotate_vec(&[[0.0, 1.0, 0.0]], &ab).unwrap();
    assert!(close(&p[0], &[0.0, 0.0, 1.0], 1e-15), "{p:?}");
}

#[test]
fn round_trips_and_inverses() {
    let e = reference();
    let n = 2000;
    let q = kernel_inputs::<f64>(Kernel::Normalize, n, 1).swap_remove(0);
    let qs: Vec<[f64; 4]> = q.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
    let mut unit = vec![[0.0; 4]; n];
    let st = e.normalize(&qs, &mut unit).unwrap();
    let mut m = vec![[0.0; 9]; n];
    e.quat_to_matrix(&qs, &mut m).unwrap();
    let mut back = vec![[0.0; 4]; n];
    e.matrix_to_quat(&m, &mut back).unwrap();
    let mut inv = vec![[0.0; 4]; n];
    e.invert(&qs, &mut inv).unwrap();
    let mut ident = vec![[0.0; 4]; n];
    e.compose(&qs, &inv, &mut ident).unwrap();
    for i in 0..n {
        if st.bits()[i] & status::INVALID != 0 {
            assert!(back[i][0].is_nan() && unit[i][0].is_nan());
            continue;
        }
        let u = unit[i];
        let canon = if u[3] < 0.0 { u.map(|x| -x) } else { u };
        let b = back[i];
        let same =
            close(&b, &canon, 1e-12) || (u[3].abs() < 1e-9 && close(&b, &canon.map(|x| -x), 1e-12));
        assert!(same, "element {i}: {u:?} -> matrix -> {b:?}");
        assert!(b[3] >= 0.0);
        let id = ident[i];
        assert!(
            close(
                &[id[0], id[1], id[2], id[3].abs()],
                &[0.0, 0.0, 0.0, 1.0],
                1e-12
            ),
            "{id:?}"
        );
    }
}

#[test]
fn status_bits_on_bad_input() {
    let e = reference();
    let q = hard_quats();
    let mut out = vec![[0.0f64; 4]; q.len()];
    let st = e.normalize(&q, &mut out).unwrap();
    let bits = |i: usize| st.bits()[i];
    assert_eq!(bits(0), 0);
    assert_eq!(bits(11), status::NON_UNIT);
    assert_eq!(bits(13), status::ZERO_NORM);
    assert_eq!(bits(14), status::ZERO_NORM);
    assert_eq!(bits(15), status::NONFINITE);
    assert_eq!(bits(16), status::NONFINITE);
    assert!(out[14].iter().all(|x| x.is_nan()));
    assert!(matches!(
        st.check(),
        Err(orient::Error::InvalidElement { index: 13, .. })
    ));
    let m = hard_matrices();
    let mut mq = vec![[0.0f64; 4]; m.len()];
    let st = e.matrix_to_quat(&m, &mut mq).unwrap();
    let k = m.len();
    assert_eq!(
        &st.bits()[k - 4..],
        &[
            status::NON_ORTHOGONAL,
            status::REFLECTION,
            status::SINGULAR,
            status::NONFINITE
        ]
    );
    assert!(
        st.bits()[..k - 4].iter().all(|&b| b == 0),
        "{:?}",
        st.bits()
    );
}

#[test]
fn magnitude_is_accurate_near_zero_and_pi() {
    let e = reference();
    for &angle in &[
        0.0f64,
        1e-12,
        1e-7,
        0.3,
        1.0,
        2.0,
        3.0,
        std::f64::consts::PI - 1e-9,
        std::f64::consts::PI,
    ] {
        let q = [(angle / 2.0).sin(), 0.0, 0.0, (angle / 2.0).cos()];
        let mut out = [0.0f64];
        e.magnitude(&[q], &mut out).unwrap();
        assert!(
            (out[0] - angle).abs() <= 4e-16 * angle.max(1.0),
            "{angle}: {}",
            out[0]
        );
        let q32 = q.map(|x| x as f32);
        let mut o32 = [0.0f32];
        e.magnitude(&[q32], &mut o32).unwrap();
        assert!(
            (f64::from(o32[0]) - angle).abs() <= 3e-7 * angle.max(1.0),
            "{angle}: {}",
            o32[0]
        );
    }
}

/// The polynomial atan2 that shaders/lib/trig.glsl and src/cpu/trig.rs
/// share, against libm over a dense sweep of angles.
#[test]
fn polynomial_atan2_accuracy() {
    let mut worst64 = 0.0f64;
    let mut worst32 = 0.0f64;
    for i in 0..=200_000 {
        let t = -std::f64::consts::PI + i as f64 * (std::f64::consts::TAU / 200_000.0);
        let (y, x) = (t.sin() * 3.0, t.cos() * 3.0);
        worst64 = worst64.max((orient::cpu::trig::f64::atan2_poly(y, x) - y.atan2(x)).abs());
        let (y32, x32) = (y as f32, x as f32);
        let exact = f64::from(y32).atan2(f64::from(x32));
        worst32 =
            worst32.max((f64::from(orient::cpu::trig::f32::atan2_poly(y32, x32)) - exact).abs());
    }
    assert!(worst64 < 1.5e-15, "f64 atan2 max error {worst64:e}");
    assert!(worst32 < 6e-7, "f32 atan2 max error {worst32:e}");
    assert_eq!(orient::cpu::trig::f64::atan2_poly(0.0, 0.0), 0.0);
}

/// The kernels with a fast CPU path for their default option word (see
/// `orient::cpu::fast`; `interpolate`'s is for slerp, nlerp and lerp).
const FAST: [Kernel; 21] = [
    Kernel::Interpolate,
    Kernel::Normalize,
    Kernel::Invert,
    Kernel::Distance,
    Kernel::Rotate,
    Kernel::RigidQuat,
    Kernel::RigidMatrix,
    Kernel::Power,
    Kernel::Magnitude,
    Kernel::QuatToMatrix,
    Kernel::Compose,
    Kernel::MatrixToQuat,
    Kernel::ConvertQuatQuat,
    Kernel::ConvertQuatVec3,
    Kernel::ConvertQuatMat3,
    Kernel::ConvertVec3Quat,
    Kernel::ConvertVec3Vec3,
    Kernel::ConvertVec3Mat3,
    Kernel::ConvertMat3Quat,
    Kernel::ConvertMat3Vec3,
    Kernel::ConvertMat3Mat3,
];

/// `kernel` on `engine` over `inputs` (`n` elements), into fresh zeroed
/// outputs: the outputs and the status.
fn run_fresh(
    engine: &Engine,
    kernel: Kernel,
    inputs: &[Vec<f32>],
    n: usize,
) -> (Vec<Vec<f32>>, orient::Status) {
    let ins: Vec<&[f32]> = inputs.iter().map(|v| v.as_slice()).collect();
    let mut out: Vec<Vec<f32>> = kernel
        .spec()
        .outputs
        .iter()
        .map(|e| vec![0.0; n * e.width()])
        .collect();
    let st = engine
        .run(
            kernel,
            &ins,
            &mut out.iter_mut().map(|v| v.as_mut_slice()).collect::<Vec<_>>(),
        )
        .unwrap()
        .status;
    (out, st)
}

/// The same bits, or both NaN.
fn same_bits(x: f32, y: f32) -> bool {
    x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan())
}

#[test]
fn cpu_backend_equals_reference() {
    let cpu = Engine::with_config(
        Backend::Cpu,
        orient::EngineConfig {
            threads: Some(3),
            ..Default::default()
        },
    )
    .unwrap();
    for &kernel in Kernel::ALL {
        let n = 10_007;
        let inputs = kernel_inputs::<f32>(kernel, n, 99);
        if FAST.contains(&kernel) {
            // Other arithmetic: the GPU's tolerance, identical status bits.
            diff_kernel(&cpu, kernel, &inputs, n);
            continue;
        }
        // Bit-identical: same twin, only the threading differs.
        let (a, sa) = run_fresh(&cpu, kernel, &inputs, n);
        let (b, sb) = run_fresh(&reference(), kernel, &inputs, n);
        assert_eq!(sa, sb);
        for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
            assert!(same_bits(*x, *y));
        }
    }
}

/// Splitting a job among the CPU backend's threads changes no bit: every
/// kernel on 2 and 3 threads gives the one-thread results, at sizes on
/// either side of the smallest part (4096 elements) and of two and three
/// parts, where the parts' edges fall inside and at the end of a block.
#[test]
fn cpu_parts_give_the_one_thread_bits() {
    let one = cpu(1);
    let many = [cpu(2), cpu(3)];
    for &kernel in Kernel::ALL {
        if !kernel.spec().tables.is_empty() {
            continue; // sampling: tests/sampling.rs runs 1-3 threads
        }
        for n in [4095usize, 4096, 4097, 8191, 8193, 12_289] {
            let inputs = kernel_inputs::<f32>(kernel, n, 7 + n as u64);
            let (want, ws) = run_fresh(&one, kernel, &inputs, n);
            for e in &many {
                let (got, gs) = run_fresh(e, kernel, &inputs, n);
                let first_diff = gs.bits().iter().zip(ws.bits()).position(|(a, b)| a != b);
                assert_eq!(
                    first_diff, None,
                    "{kernel:?} n {n}: status differs from one thread's"
                );
                for (i, (x, y)) in got.iter().flatten().zip(want.iter().flatten()).enumerate() {
                    assert!(
                        same_bits(*x, *y),
                        "{kernel:?} n {n} scalar {i}: {x} against one thread's {y}"
                    );
                }
            }
        }
    }
}

/// Callers on several threads share one CPU engine's workers: each call
/// gets its own results, bit for bit those of a one-thread engine, and
/// none waits for ever on parts another call holds.
#[test]
fn cpu_engine_shared_by_threads() {
    let shared = cpu(2);
    let one = cpu(1);
    let n = 20_011;
    let jobs: Vec<(Kernel, Vec<Vec<f32>>)> = [Kernel::Rotate, Kernel::Compose, Kernel::Interpolate]
        .iter()
        .enumerate()
        .map(|(k, &kernel)| (kernel, kernel_inputs::<f32>(kernel, n, 40 + k as u64)))
        .collect();
    let want: Vec<_> = jobs
        .iter()
        .map(|(k, i)| run_fresh(&one, *k, i, n))
        .collect();
    std::thread::scope(|s| {
        for _ in 0..3 {
            s.spawn(|| {
                for _ in 0..4 {
                    for ((kernel, inputs), (w_out, w_st)) in jobs.iter().zip(&want) {
                        let (out, st) = run_fresh(&shared, *kernel, inputs, n);
                        assert_eq!(&st, w_st, "{kernel:?}");
                        let same = out
                            .iter()
                            .flatten()
                            .zip(w_out.iter().flatten())
                            .all(|(x, y)| same_bits(*x, *y));
                        assert!(same, "{kernel:?}: results differ from one thread's");
                    }
                }
            });
        }
    });
}

/// The matrix → quaternion twin agrees with glam's own `from_mat3` on
/// rotation matrices, the 180-degree hard cases included.
#[test]
fn matrix_to_quat_agrees_with_glam() {
    let e = reference();
    let mut m = hard_matrices();
    m.truncate(m.len() - 4); // rotations only
    let q = kernel_inputs::<f64>(Kernel::Normalize, 500, 4).swap_remove(0);
    let qs: Vec<[f64; 4]> = q
        .chunks(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .take(400)
        .collect();
    let mut more = vec![[0.0; 9]; qs.len()];
    let st = e.quat_to_matrix(&qs, &mut more).unwrap();
    m.extend(
        more.into_iter()
            .zip(st.bits())
            .filter(|(_, b)| **b & status::INVALID == 0)
            .map(|(m, _)| m),
    );
    let mut out = vec![[0.0; 4]; m.len()];
    e.matrix_to_quat(&m, &mut out).unwrap();
    for (mi, q) in m.iter().zip(&out) {
        let g = glam::DQuat::from_mat3(&glam::DMat3::from_cols_array(mi).transpose()).normalize();
        let d = (glam::DQuat::from_array(*q).dot(g)).abs();
        assert!((d - 1.0).abs() < 1e-12, "{mi:?}: {q:?} vs glam {g:?}");
    }
}

/// The half-arc slerp weights (interp.glsl's sin_ratios and its twin)
/// against libm's sin(uH)/sin H over the whole square they serve, u in
/// [0, 1] and H in (0, π/4], and exactly u at H = 0.
#[test]
fn slerp_weight_series_accuracy() {
    use orient::cpu::interp::{f32 as i32, f64 as i64};
    let (mut w64, mut w32) = (0.0f64, 0.0f64);
    for i in 0..=400 {
        let u = i as f64 / 400.0;
        for j in 1..=400 {
            let h = std::f64::consts::FRAC_PI_4 * j as f64 / 400.0;
            let exact = (u * h).sin() / h.sin();
            let (fu, fv) = i64::sin_ratios(u, 1.0 - u, h.cos() - 1.0);
            w64 = w64
                .max((fu - exact).abs())
                .max((fv - ((1.0 - u) * h).sin() / h.sin()).abs());
            let (u32_, c32) = (u as f32, h.cos() as f32);
            let h32 = f64::from(c32).acos();
            let exact32 = (f64::from(u32_) * h32).sin() / h32.sin();
            let (fu32, _) = i32::sin_ratios(u32_, 0.5, c32 - 1.0);
            w32 = w32.max((f64::from(fu32) - exact32).abs());
        }
        assert_eq!(i64::sin_ratios(u, 1.0 - u, 0.0), (u, 1.0 - u));
    }
    assert!(w64 < 4e-16, "f64 slerp weights max error {w64:e}");
    assert!(w32 < 2e-7, "f32 slerp weights max error {w32:e}");
    assert_eq!(i32::sin_ratios(0.0, 1.0, -0.25), (0.0, 1.0));
}

/// The polynomial sin/cos/asin/acos shared by shaders and twins, against libm.
#[test]
fn polynomial_sincos_asin_acos_accuracy() {
    use orient::cpu::trig::{f32 as t32, f64 as t64};
    let (mut w64, mut w32) = (0.0f64, 0.0f64);
    for i in 0..=200_000 {
        let x = -50.0 + i as f64 * (100.0 / 200_000.0);
        let (s, c) = t64::sincos_poly(x);
        w64 = w64.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        let x32 = (x / 5.0) as f32;
        let (s, c) = t32::sincos_poly(x32);
        let e = f64::from(x32);
        w32 = w32
            .max((f64::from(s) - e.sin()).abs())
            .max((f64::from(c) - e.cos()).abs());
    }
    assert!(w64 < 2e-15, "f64 sin/cos max error {w64:e}");
    assert!(w32 < 3e-7, "f32 sin/cos max error {w32:e}");
    let (mut a64, mut a32) = (0.0f64, 0.0f64);
    for i in 0..=100_000 {
        let x = -1.0 + i as f64 * (2.0 / 100_000.0);
        a64 = a64
            .max((t64::asin_poly(x) - x.asin()).abs())
            .max((t64::acos_poly(x) - x.acos()).abs());
        let x32 = x as f32;
        let e = f64::from(x32);
        a32 = a32
            .max((f64::from(t32::asin_poly(x32)) - e.asin()).abs())
            .max((f64::from(t32::acos_poly(x32)) - e.acos()).abs());
    }
    assert!(a64 < 2e-15, "f64 asin/acos max error {a64:e}");
    assert!(a32 < 6e-7, "f32 asin/acos max error {a32:e}");
    // A hair outside [-1, 1] clamps instead of giving NaN.
    assert_eq!(t64::acos_poly(1.000_000_1), 0.0);
    assert!(!t32::asin_poly(-1.000_000_1).is_nan());
}

fn cpu(threads: usize) -> Engine {
    Engine::with_config(
        Backend::Cpu,
        orient::EngineConfig {
            threads: Some(threads),
            ..Default::default()
        },
    )
    .unwrap()
}

/// The CPU fast paths with broadcast rotations and translations agree with
/// the twins (status bits identical; `rigid_matrix`, whose arithmetic is
/// the twin's, bit for bit), on every hard rotation.
fn fast_paths_with_broadcast<R: orient::Real>() {
    let cpu = cpu(2);
    let n = 9001;
    let cast = cast::<R>;
    let mut pts = kernel_inputs::<R>(Kernel::Rotate, n, 5).swap_remove(0);
    // Negative zeros (a result of -0 must stay -0, bit for bit) and an
    // infinite coordinate, in the first block and in the tail.
    for i in [1, n - 2] {
        pts[3 * i..3 * i + 3].copy_from_slice(&cast(&[-0.0, -0.0, -0.0]));
        pts[3 * i + 3..3 * i + 6].copy_from_slice(&cast(&[f64::INFINITY, 1.0, -1.0]));
    }
    let each_t = kernel_inputs::<R>(Kernel::Rotate, n, 6).swap_remove(0);
    let mut cases: Vec<(Kernel, Vec<R>)> = hard_quats()
        .iter()
        .map(|q| (Kernel::Rotate, cast(q)))
        .collect();
    cases.extend(hard_quats().iter().map(|q| (Kernel::RigidQuat, cast(q))));
    cases.extend(
        hard_matrices()
            .iter()
            .map(|m| (Kernel::RigidMatrix, cast(m))),
    );
    for (kernel, rot) in &cases {
        for t in [
            None,
            Some(cast(&[1.0, -2.0, 0.5])),
            Some(cast(&[-0.0; 3])),
            Some(each_t.clone()),
        ] {
            let ins: Vec<Vec<R>> = match (&t, kernel) {
                (None, Kernel::Rotate) => vec![pts.clone(), rot.clone()],
                (None, _) => continue,
                (Some(_), Kernel::Rotate) => continue,
                (Some(t), _) => vec![pts.clone(), rot.clone(), t.clone()],
            };
            let fast = diff_kernel(&cpu, *kernel, &ins, n);
            if *kernel == Kernel::RigidMatrix {
                let refs: Vec<&[R]> = ins.iter().map(|v| v.as_slice()).collect();
                let mut a = vec![R::default(); n * 3];
                let mut b = vec![R::default(); n * 3];
                cpu.run(*kernel, &refs, &mut [&mut a]).unwrap();
                let rb = reference().run(*kernel, &refs, &mut [&mut b]).unwrap();
                assert_eq!(fast.status, rb.status);
                for (x, y) in a.iter().zip(&b) {
                    let (x, y) = (x.to_f64(), y.to_f64());
                    assert!(
                        x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                        "{rot:?}: {x} vs {y}"
                    );
                }
            }
        }
    }
}

#[test]
fn cpu_fast_paths_with_broadcast_agree_with_reference() {
    fast_paths_with_broadcast::<f32>();
    fast_paths_with_broadcast::<f64>();
}

/// A quaternion per point, with |q|² on either side of the non-unit
/// threshold (of one, two and four nonzero components), overflowing, zero and non-finite: the lanes the fast loop
/// cannot decide are redone by the twin, so the status bits are the
/// reference's exactly.
#[test]
fn cpu_fast_path_status_at_the_thresholds() {
    let cpu = cpu(2);
    let mut qs: Vec<[f32; 4]> = Vec::new();
    for k in -40..=40 {
        // |q|² = 1 ± 1e-5 (the f32 threshold) in steps of about one ulp.
        let n2 = 1.0f64 + 1e-5 * (1.0 + k as f64 * 1e-4);
        let m2 = 1.0f64 - 1e-5 * (1.0 + k as f64 * 1e-4);
        qs.push([0.0, 0.0, 0.0, n2.sqrt() as f32]);
        qs.push([0.0, 0.0, 0.0, m2.sqrt() as f32]);
        qs.push([0.5, 0.5, 0.5, (n2 - 0.75).sqrt() as f32]);
    }
    // Random components at the threshold: the fast loop sums |q|² in
    // another order than glam, so some of these land on either side.
    let at_threshold = common::quats_at_unit_threshold(256, status::UNIT_TOL.0);
    qs.extend(at_threshold.iter().map(|q| q.map(|c| c as f32)));
    qs.extend([
        [1e20, 1.6, -1.02, 0.0],
        [3e-13, 0.0, 0.0, 0.0],
        [1e-12, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [f32::NAN, 0.0, 0.0, 1.0],
        [0.0, 0.0, f32::NEG_INFINITY, 1.0],
    ]);
    let n = qs.len();
    let pts: Vec<[f32; 3]> = (0..n).map(|i| [i as f32, 1.0, -2.0]).collect();
    let flat_q: Vec<f32> = qs.iter().flatten().copied().collect();
    let flat_p: Vec<f32> = pts.iter().flatten().copied().collect();
    let run = diff_kernel(&cpu, Kernel::Rotate, &[flat_p.clone(), flat_q.clone()], n);
    assert!(run.status.count(status::NON_UNIT) > 0 && run.status.count(status::ZERO_NORM) == 2);
    let t: Vec<f32> = vec![0.5; 3 * n];
    diff_kernel(&cpu, Kernel::RigidQuat, &[flat_p, flat_q, t], n);
}

#[test]
fn cpu_point_kernels_by_nearly_unit_quats() {
    let cpu = Engine::new(Backend::Cpu).unwrap();
    common::point_kernels_by_nearly_unit_quats::<f32>(&cpu);
    common::point_kernels_by_nearly_unit_quats::<f64>(&cpu);
}

/// The fast paths give the same bits whatever the thread count, so whatever
/// the lane blocks a thread's range starts with, for sizes around the block
/// of 8 points.
#[test]
fn cpu_fast_paths_do_not_depend_on_threads() {
    for n in [0usize, 1, 7, 8, 9, 17, 4095, 4097, 20_011] {
        for (kernel, one) in [
            (Kernel::Rotate, false),
            (Kernel::Rotate, true),
            (Kernel::RigidQuat, false),
            (Kernel::RigidQuat, true),
            (Kernel::RigidMatrix, true),
        ] {
            let mut ins = kernel_inputs::<f32>(kernel, n.max(1), n as u64);
            for v in ins.iter_mut().skip(1) {
                if one {
                    let w = v.len() / n.max(1);
                    v.truncate(w);
                } else {
                    v.truncate(v.len() / n.max(1) * n);
                }
            }
            ins[0].truncate(3 * n);
            let refs: Vec<&[f32]> = ins.iter().map(|v| v.as_slice()).collect();
            let outs: Vec<(Vec<u32>, Vec<u32>)> = [1, 2, 3]
                .iter()
                .map(|&t| {
                    let mut o = vec![0.0f32; 3 * n];
                    let r = cpu(t).run(kernel, &refs, &mut [&mut o]).unwrap();
                    (o.iter().map(|x| x.to_bits()).collect(), r.status.into_vec())
                })
                .collect();
            assert!(
                outs.windows(2).all(|w| w[0] == w[1]),
                "{kernel:?} n={n} one={one}"
            );
        }
    }
}

/// A quaternion whose |q|² overflows f32 (a component of 1e20) is still
/// normalized correctly, identically on the GPU and the CPU backends.
#[test]
fn huge_quaternion_components_normalize() {
    let p = [[-2.37f32, 1.61, -0.36]];
    let q = [[1e20f32, 1.6, -1.02, 0.0]];
    let mut engines = vec![reference(), Engine::new(Backend::Cpu).unwrap()];
    if cfg!(feature = "gpu") {
        engines.push(Engine::new(Backend::Gpu).unwrap());
    }
    for e in &engines {
        let (out, st) = e.rotate_vec(&p, &q).unwrap();
        assert_eq!(st.bits(), vec![status::NON_UNIT]);
        // 180 degrees about x: (x, y, z) -> (x, -y, -z).
        let want = [-2.37f32, -1.61, 0.36];
        assert!(
            out[0].iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-5),
            "{:?}: {out:?}",
            e.backend()
        );
    }
}

/// `kernel` with `flags` on the CPU backend at 1, 2 and 3 threads and on
/// the reference: asserts that the thread counts give the same bits and
/// that the status bits are the reference's; returns the CPU's output, the
/// reference's and its status.
fn cpu_against_reference<R: orient::Real>(
    kernel: Kernel,
    flags: u32,
    ins: &[Vec<R>],
    n: usize,
) -> (Vec<R>, Vec<R>, Vec<u32>) {
    let run = |engine: &Engine| {
        let refs: Vec<&[R]> = ins.iter().map(|v| v.as_slice()).collect();
        let mut o = vec![R::default(); kernel.spec().outputs[0].width() * n];
        let info = engine
            .run_with(kernel, flags, &refs, &mut [&mut o])
            .unwrap();
        (o, info.status.into_vec())
    };
    let (want, want_st) = run(&reference());
    let runs: Vec<_> = [1, 2, 3].iter().map(|&t| run(&cpu(t))).collect();
    let name = kernel.spec().name;
    for r in &runs[1..] {
        assert!(
            r.1 == runs[0].1
                && r.0
                    .iter()
                    .zip(&runs[0].0)
                    .all(|(x, y)| x.to_f64().to_bits() == y.to_f64().to_bits()),
            "{name} {} n={n}: threads change the result",
            R::NAME
        );
    }
    let (got, got_st) = runs.into_iter().next().expect("three runs");
    assert_eq!(got_st, want_st, "{name} {} n={n}: status", R::NAME);
    (got, want, want_st)
}

/// `interpolate` by `method` (slerp, nlerp or lerp) on the CPU backend
/// (its lane loops, see `orient::cpu::fast`) against the reference twin:
/// identical status bits, values within the GPU tolerance, the ends exact
/// (slerp and lerp), the same bits at every thread count. Inputs: the hard
/// quaternions and t values (0, 1, outside [0, 1], NaN) of
/// `kernel_inputs`, pairs at the hazards (equal, antipodal, so that lerp
/// passes through zero, a hair apart, a · b = 0 exactly, near 180°), a, b
/// or t broadcast, sizes around the block of 8.
fn interpolate_fast_path<R: orient::Real>(method: orient::interp::Method) {
    let slerp = method.flags();
    let exact_ends = method != orient::interp::Method::Nlerp;
    let tol = tolerance::<R>(Kernel::Interpolate);
    let cast = |q: [f64; 4]| q.map(R::from_f64).to_vec();
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let hazards: Vec<([f64; 4], [f64; 4])> = vec![
        ([0.0, 0.0, s, s], [0.0, 0.0, s, s]),
        ([0.0, 0.0, s, s], [0.0, 0.0, -s, -s]),
        ([0.0, 0.0, s, s], [0.0, 1e-7, s, s]),
        ([0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0]),
        ([0.0, 0.0, s, s], [0.0, 0.0, s, -s]),
        ([0.5, 0.5, 0.5, 0.5], [-0.5, 0.5, -0.5, 0.5 + 1e-6]),
        ([0.0, 0.0, 0.0, 2.0], [0.0, 3.0, 0.0, 0.0]),
    ];
    // Pairs with a · b within rounding of 0 whose sign depends on the
    // order of the sum: the lane loop must leave them to the twin, or it
    // could take the other hemisphere.
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    // R's arithmetic, emulated: each product and sum rounded to R.
    let r = |x: f64| R::from_f64(x).to_f64();
    let mut ties = Vec::new();
    while ties.len() < 16 {
        let a: [f64; 4] = std::array::from_fn(|_| next());
        let b: [f64; 4] = std::array::from_fn(|_| next());
        // b minus its component along a: a · b is then rounding noise.
        let k = (0..4).map(|i| a[i] * b[i]).sum::<f64>() / (0..4).map(|i| a[i] * a[i]).sum::<f64>();
        let b: [f64; 4] = std::array::from_fn(|i| b[i] - k * a[i]);
        let unit = |q: [f64; 4]| {
            let l = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            q.map(|x| r(x / l))
        };
        let (a, b) = (unit(a), unit(b));
        let p: [f64; 4] = std::array::from_fn(|i| r(a[i] * b[i]));
        let orders = [
            r(r(p[0] + p[1]) + r(p[2] + p[3])),
            r(r(p[0] + p[2]) + r(p[1] + p[3])),
            r(r(r(p[0] + p[1]) + p[2]) + p[3]),
        ];
        if orders.iter().any(|&d| d < 0.0) && orders.iter().any(|&d| d >= 0.0) {
            ties.push((a, b));
        }
    }
    let hazards: Vec<([f64; 4], [f64; 4])> = hazards.into_iter().chain(ties).collect();
    for n in [0usize, 1, 7, 8, 9, 17, 4097] {
        let mut each = kernel_inputs::<R>(Kernel::Interpolate, n, 7 + n as u64);
        // The hazards at every t, after the hard cases.
        let ts = [0.0, 1e-7, 0.25, 0.5, 1.0 - 1e-7, 1.0, -0.5, 1.5];
        let mut i = n.min(200);
        'fill: for (a, b) in &hazards {
            for &t in &ts {
                if i >= n {
                    break 'fill;
                }
                each[0].splice(4 * i..4 * i + 4, cast(*a));
                each[1].splice(4 * i..4 * i + 4, cast(*b));
                each[2][i] = R::from_f64(t);
                i += 1;
            }
        }
        let mut cases = vec![each.clone()];
        if n > 0 {
            for k in 0..3 {
                // Input k broadcast: its element from the random tail.
                let mut one = each.clone();
                let w = if k == 2 { 1 } else { 4 };
                let keep = one[k].len() - w;
                one[k].drain(..keep);
                cases.push(one);
            }
        }
        for ins in &cases {
            let (got, want, want_st) = cpu_against_reference(Kernel::Interpolate, slerp, ins, n);
            for i in 0..n {
                let (g, w) = (&got[4 * i..4 * i + 4], &want[4 * i..4 * i + 4]);
                let ok = g.iter().zip(w).all(|(x, y)| {
                    let (x, y) = (x.to_f64(), y.to_f64());
                    (x.is_nan() && y.is_nan()) || (x - y).abs() <= tol
                });
                assert!(ok, "{} n={n} element {i}: {g:?} vs {w:?}", R::NAME);
                let t = if ins[2].len() == 1 {
                    ins[2][0]
                } else {
                    ins[2][i]
                }
                .to_f64();
                // (A non-unit input is normalized with |q|² summed in another order.)
                let unit = want_st[i] & (status::INVALID | status::NON_UNIT) == 0;
                if exact_ends && unit && (t <= 0.0 || t >= 1.0) {
                    assert_eq!(g, w, "{} n={n} element {i}: exact end at t={t}", R::NAME);
                }
            }
        }
    }
}

#[test]
fn cpu_interpolate_fast_paths_agree_with_reference() {
    use orient::interp::Method;
    for method in [Method::Slerp, Method::Nlerp, Method::Lerp] {
        interpolate_fast_path::<f32>(method);
        interpolate_fast_path::<f64>(method);
    }
}

/// `power` on the CPU backend (its lane loop) against the reference twin:
/// identical status bits, the same bits for unit quaternions (the lane
/// loop does the twin's arithmetic in the twin's order), within the GPU
/// tolerance otherwise, the same bits at every thread count; q or t
/// broadcast, sizes around the block of 8, the hard quaternions and t
/// values of `kernel_inputs` (NaN, infinite, negative, large).
fn power_fast_path<R: orient::Real>() {
    let special = [
        -3.5,
        0.0,
        1.0,
        2.0,
        17.25,
        -0.25,
        1e3,
        0.5,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    quat_fast_path::<R>(Kernel::Power, true, |each, n| {
        for (i, t) in each[1].iter_mut().enumerate().take(n.min(66)) {
            // Large, negative and non-finite exponents, against every kind
            // of quaternion of the hard cases.
            *t = R::from_f64(special[i % special.len()]);
        }
    });
}

/// A CPU lane loop of a kernel on quaternions (and scalars) against the
/// reference twin ([`cpu_against_reference`]), on `kernel_inputs` (then
/// `adjust`ed) at sizes around the block of 8, and with each input in
/// turn broadcast (when there are several): identical status bits, values within the GPU
/// tolerance, and with `exact_unit` the same bits where the inputs are
/// unit quaternions.
fn quat_fast_path<R: orient::Real>(
    kernel: Kernel,
    exact_unit: bool,
    adjust: impl Fn(&mut [Vec<R>], usize),
) {
    quat_fast_path_with::<R>(kernel, 0, exact_unit, adjust)
}

/// [`quat_fast_path`] with the option word `flags`.
fn quat_fast_path_with<R: orient::Real>(
    kernel: Kernel,
    flags: u32,
    exact_unit: bool,
    adjust: impl Fn(&mut [Vec<R>], usize),
) {
    // Angles in degrees: the tolerance in radians, in degrees.
    let deg = if flags & orient::rep::flags::DEGREES != 0 {
        180.0 / std::f64::consts::PI
    } else {
        1.0
    };
    let tol = tolerance::<R>(kernel) * deg;
    let spec = kernel.spec();
    let w = spec.outputs[0].width();
    for n in [0usize, 1, 7, 8, 9, 17, 4097] {
        let mut each = kernel_inputs::<R>(kernel, n, 11 + n as u64);
        adjust(&mut each, n);
        let mut cases = vec![each.clone()];
        // One input broadcast against the others' n elements.
        if n > 0 && spec.inputs.len() > 1 {
            for (k, e) in spec.inputs.iter().enumerate() {
                let mut one = each.clone();
                let keep = one[k].len() - e.width();
                one[k].drain(..keep);
                cases.push(one);
            }
        }
        for ins in &cases {
            let (got, want, want_st) = cpu_against_reference(kernel, flags, ins, n);
            for i in 0..n {
                let (g, w) = (&got[w * i..w * i + w], &want[w * i..w * i + w]);
                let unit = want_st[i] & (status::INVALID | status::NON_UNIT) == 0;
                let ok = g.iter().zip(w).all(|(x, y)| {
                    let (x, y) = (x.to_f64(), y.to_f64());
                    if exact_unit && unit {
                        x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan())
                    } else {
                        (x.is_nan() && y.is_nan()) || (x - y).abs() <= tol * y.abs().max(1.0)
                    }
                });
                assert!(
                    ok,
                    "{} {} flags {flags:#x} n={n} element {i}: {g:?} vs {w:?} (status {})",
                    spec.name,
                    R::NAME,
                    want_st[i]
                );
            }
        }
    }
}

/// `quat_to_matrix` (glam's `Mat3::from_quat` per lane, bit for bit for
/// unit quaternions) and `compose` (its products summed in pairs: within
/// tolerance) on the CPU backend against the reference twins.
#[test]
fn cpu_matrix_and_compose_fast_paths_agree_with_reference() {
    quat_fast_path::<f32>(Kernel::QuatToMatrix, true, |_, _| ());
    quat_fast_path::<f64>(Kernel::QuatToMatrix, true, |_, _| ());
    quat_fast_path::<f32>(Kernel::Compose, false, |_, _| ());
    quat_fast_path::<f64>(Kernel::Compose, false, |_, _| ());
}

/// `normalize` and `invert` (quat_check's arithmetic per lane, bit for bit
/// for unit quaternions) and `distance` (the angle of conj(a) b, its
/// product summed in pairs: within tolerance) on the CPU backend against
/// the reference twins.
#[test]
fn cpu_normalize_invert_distance_fast_paths_agree_with_reference() {
    for kernel in [Kernel::Normalize, Kernel::Invert] {
        quat_fast_path::<f32>(kernel, true, |_, _| ());
        quat_fast_path::<f64>(kernel, true, |_, _| ());
    }
    quat_fast_path::<f32>(Kernel::Distance, false, |_, _| ());
    quat_fast_path::<f64>(Kernel::Distance, false, |_, _| ());
}

/// `matrix_to_quat` on the CPU backend (Shepperd's pivot by selects)
/// against the reference twin, on the hard matrices (180° turns,
/// reflections, singular, non-finite) and on rotations scaled so that
/// |M Mᵀ - I| falls on either side of ORTHO_TOL and the determinant on
/// either side of SINGULAR_TOL, by a hair and by more.
fn matrix_to_quat_fast_path<R: orient::Real>() {
    let tol = if R::IS_F64 {
        status::ORTHO_TOL.1
    } else {
        status::ORTHO_TOL.0
    };
    // M Mᵀ = s² I: the error is |s² - 1|; the determinant s³.
    let mut scales = Vec::new();
    for f in [0.5, 0.999, 0.9999, 1.0001, 1.001, 2.0] {
        scales.push((1.0 + tol * f).sqrt());
        scales.push((1.0 - tol * f).sqrt());
    }
    for f in [0.5, 0.9999, 1.0001, 2.0] {
        scales.push((status::SINGULAR_TOL * f).cbrt());
    }
    // Finite entries whose products overflow (f32: the determinant is
    // NaN), and entries that overflow R themselves.
    scales.extend([1e20, 1e200]);
    quat_fast_path::<R>(Kernel::MatrixToQuat, false, |each, n| {
        if n < 40 {
            return;
        }
        // Scaled copies of the last (random) rotation, from element 20 on.
        let last: Vec<R> = each[0][9 * (n - 1)..].to_vec();
        for (i, &s) in scales.iter().enumerate() {
            for (k, x) in last.iter().enumerate() {
                each[0][9 * (20 + i) + k] = R::from_f64(x.to_f64() * s);
            }
        }
        // Finite entries whose plain determinant overflows.
        let at = 20 + scales.len();
        for (k, x) in overflowing_det_matrix().iter().enumerate() {
            each[0][9 * at + k] = R::from_f64(*x);
        }
    });
}

#[test]
fn cpu_matrix_to_quat_fast_path_agrees_with_reference() {
    matrix_to_quat_fast_path::<f32>();
    matrix_to_quat_fast_path::<f64>();
}

#[test]
fn cpu_magnitude_fast_path_agrees_with_reference() {
    quat_fast_path::<f32>(Kernel::Magnitude, true, |_, _| {});
    quat_fast_path::<f64>(Kernel::Magnitude, true, |_, _| {});
}

/// Quaternions at the gimbal lock of Euler sequence `seq` and a hair to
/// either side of its threshold (so the GIMBAL_LOCK bit flips among
/// them), as elements of `from`.
fn near_lock<R: orient::Real>(seq: orient::rep::EulerSeq, from: orient::rep::Rep) -> Vec<R> {
    use orient::rep::{ConvertOptions, Rep};
    use std::f64::consts::{FRAC_PI_2, PI};
    // rep's GIMBAL_TOL on the middle angle.
    let lock_tol = if R::IS_F64 { 1e-7 } else { 1e-6 };
    let mids = if seq.proper() {
        [0.0, PI]
    } else {
        [FRAC_PI_2, -FRAC_PI_2]
    };
    let mut angles = Vec::new();
    for mid in mids {
        for off in [0.0, 0.5, -0.5, 2.0, -2.0, 1e3] {
            for (a, c) in [(0.4, -0.9), (2.9, 1.3)] {
                angles.extend([a, mid + off * lock_tol, c]);
            }
        }
    }
    let opts = ConvertOptions::default();
    let e = if from == Rep::Euler(seq) {
        angles
    } else {
        reference()
            .convert_vec(Rep::Euler(seq), from, &opts, &angles)
            .unwrap()
            .0
    };
    e.iter().map(|&x: &f64| R::from_f64(x)).collect()
}

/// Every `convert_*` kernel on the CPU backend (lane loops from
/// quaternions, axis-angle, rotation vectors, Euler angles and matrices
/// taken as given, to each of them and matrices; the polar and
/// cross-product methods through the twin loop) against the reference
/// twin, in radians and degrees: the hard cases, random elements and,
/// where Euler angles are written, rotations at the sequence's gimbal
/// lock and a hair to either side of its threshold. The lanes call the
/// twin's own functions, so results are the twin's bits wherever the
/// status is not NON_UNIT (matrices: within tolerance, as
/// `matrix_to_quat`).
fn convert_fast_paths<R: orient::Real>() {
    use orient::kernel::Elem;
    use orient::rep::{
        convert_flags, convert_kernel, ConvertOptions, EulerSeq, Orthonormalize, Rep,
    };
    let seqs: Vec<EulerSeq> = EulerSeq::all().collect();
    let reps = |e: Elem| -> Vec<Rep> {
        match e {
            Elem::Quat => vec![Rep::Quat, Rep::AxisAngle],
            Elem::Vec3 => vec![Rep::Rotvec, Rep::Euler(seqs[0])],
            _ => vec![Rep::Matrix],
        }
    };
    let mut pairs: Vec<(Rep, Rep)> = Vec::new();
    for a in [Elem::Quat, Elem::Vec3, Elem::Mat3] {
        for b in [Elem::Quat, Elem::Vec3, Elem::Mat3] {
            for from in reps(a) {
                for to in reps(b) {
                    pairs.push((from, to));
                }
            }
        }
    }
    // Every sequence on either side of a rotation vector, and Euler to
    // Euler of the same and of other sequences.
    for (i, &seq) in seqs.iter().enumerate() {
        pairs.extend([
            (Rep::Rotvec, Rep::Euler(seq)),
            (Rep::Euler(seq), Rep::Rotvec),
        ]);
        pairs.push((Rep::Euler(seq), Rep::Euler(seq)));
        pairs.push((Rep::Euler(seqs[(7 * i + 3) % 24]), Rep::Euler(seq)));
    }
    for degrees in [false, true] {
        for &(from, to) in &pairs {
            let orthos = if from == Rep::Matrix {
                vec![
                    Orthonormalize::None,
                    Orthonormalize::Svd,
                    Orthonormalize::Cross,
                ]
            } else {
                vec![Orthonormalize::default()]
            };
            for orthonormalize in orthos {
                let opts = ConvertOptions {
                    degrees,
                    orthonormalize,
                };
                let tail = match to {
                    Rep::Euler(seq) => near_lock::<R>(seq, from),
                    _ => Vec::new(),
                };
                let kernel = convert_kernel(from, to);
                let flags = convert_flags(from, to, &opts);
                quat_fast_path_with::<R>(kernel, flags, from != Rep::Matrix, |each, n| {
                    // The last elements (up to all of them) near the lock.
                    let w = kernel.spec().inputs[0].width();
                    let k = (tail.len() / w).min(n);
                    let at = each[0].len() - w * k;
                    each[0][at..].copy_from_slice(&tail[..w * k]);
                });
            }
        }
    }
}

#[test]
fn cpu_convert_fast_paths_agree_with_reference() {
    convert_fast_paths::<f32>();
    convert_fast_paths::<f64>();
}

#[test]
fn cpu_power_fast_path_agrees_with_reference() {
    power_fast_path::<f32>();
    power_fast_path::<f64>();
}

/// The engine keeps the words of a status it handed out once that status
/// is dropped, and its next call writes them: the same memory, every word
/// rewritten (bits set by the first call are gone, and set again where the
/// second call's elements are invalid), never while the first status is
/// alive, and a status may outlive its engine.
#[test]
fn dropped_status_words_are_reused_and_rewritten() {
    let n = 1 << 19;
    for e in [cpu(2), reference()] {
        let good = vec![[0.0f32, 0.0, 0.6, 0.8]; n];
        let mut bad = good.clone();
        for i in (0..n).step_by(1001) {
            bad[i] = [0.0; 4];
        }
        let mut out = vec![[0.0f32; 9]; n];
        let first = e.quat_to_matrix(&bad, &mut out).unwrap();
        assert_eq!(first.count(status::ZERO_NORM), n.div_ceil(1001));
        let p = first.bits().as_ptr();
        // Alive: the next call gets other words.
        let second = e.quat_to_matrix(&good, &mut out).unwrap();
        assert_ne!(second.bits().as_ptr(), p, "{:?}", e.backend());
        // Dropped: the first one's words are kept (the second's are no
        // larger) and come back, written whole.
        drop(first);
        drop(second);
        let third = e.quat_to_matrix(&good, &mut out).unwrap();
        assert_eq!(third.bits().as_ptr(), p, "{:?}", e.backend());
        assert!(third.bits().iter().all(|&b| b == 0), "{:?}", e.backend());
        drop(third);
        let fourth = e.quat_to_matrix(&bad, &mut out).unwrap();
        assert_eq!(fourth.count(status::ZERO_NORM), n.div_ceil(1001));
        let p = fourth.bits().as_ptr();
        drop(fourth);
        // An allocation of the same size now would take freed words; the
        // engine's are not freed.
        let other = vec![1u32; n];
        let fifth = e.quat_to_matrix(&good, &mut out).unwrap();
        assert_eq!(
            fifth.bits().as_ptr(),
            p,
            "{:?}: the words are reused",
            e.backend()
        );
        assert_ne!(other.as_ptr(), p);
        drop(e);
        assert_eq!(fifth.len(), n);
        drop(fifth);
    }
}

/// An output slice of the wrong size names the output once and its room
/// in elements; one that is not whole elements says so.
#[test]
fn output_length_errors_name_the_output() {
    let engine = orient::Engine::new(orient::Backend::Cpu).unwrap();
    let q = [0.0f64, 0.0, 0.0, 1.0];
    let mut two = [0.0f64; 18];
    let e = engine
        .run(orient::Kernel::QuatToMatrix, &[&q], &mut [&mut two])
        .unwrap_err();
    assert!(matches!(e, orient::Error::OutputLength { .. }), "{e}");
    assert_eq!(
        e.to_string(),
        "output 0 has room for 2 elements, expected 1"
    );
    let mut partial = [0.0f64; 10];
    let e = engine
        .run(orient::Kernel::QuatToMatrix, &[&q], &mut [&mut partial])
        .unwrap_err();
    assert!(matches!(e, orient::Error::Config(_)), "{e}");
    assert!(
        e.to_string().contains(
            "output 0 of quat_to_matrix: 10 scalars is not a whole number of 9-scalar elements"
        ),
        "{e}"
    );
}

/// The typed methods name their arguments by their parameters in length
/// errors (the generic `run` says `input k` and `output k`).
#[test]
fn typed_methods_name_their_arguments_in_length_errors() {
    use orient::interp::Method;
    use orient::rep::{ConvertOptions, Rep};
    let engine = orient::Engine::new(orient::Backend::Cpu).unwrap();
    let p = vec![[1.0f64, 2.0, 3.0]; 10];
    let q = vec![[0.0f64, 0.0, 0.0, 1.0]; 10];
    let mut out3 = vec![[0.0f64; 3]; 10];
    let mut out4 = vec![[0.0f64; 4]; 10];
    let msg = |r: orient::Result<orient::Status>| r.unwrap_err().to_string();
    assert_eq!(
        msg(engine.rotate(&p, &q[..5], &mut out3)),
        "length mismatch: rotations has 5 elements, expected 10 or 1"
    );
    assert_eq!(
        msg(engine.rotate(&p, &q, &mut out3[..3])),
        "out has room for 3 elements, expected 10"
    );
    assert_eq!(
        msg(engine.rigid_quat(&p, &q, &p[..2], &mut out3)),
        "length mismatch: translations has 2 elements, expected 10 or 1"
    );
    let m = vec![[1.0f64, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]; 10];
    assert_eq!(
        msg(engine.rigid_matrix(&p, &m[..4], &p, &mut out3)),
        "length mismatch: matrices has 4 elements, expected 10 or 1"
    );
    assert_eq!(
        msg(engine.compose(&q, &q[..7], &mut out4)),
        "length mismatch: b has 7 elements, expected 10 or 1"
    );
    assert_eq!(
        msg(engine.invert(&q, &mut out4[..9])),
        "out has room for 9 elements, expected 10"
    );
    let mut angles = vec![0.0f64; 10];
    assert_eq!(
        msg(engine.distance(&q[..3], &q, &mut angles)),
        "length mismatch: b has 10 elements, expected 3 or 1"
    );
    assert_eq!(
        msg(engine.matrix_to_quat(&m, &mut out4[..2])),
        "out has room for 2 elements, expected 10"
    );
    let t = [0.5f64; 4];
    assert_eq!(
        msg(engine.interpolate(&q, &q, &t, Method::Slerp, &mut out4)),
        "length mismatch: t has 4 elements, expected 10 or 1"
    );
    assert_eq!(
        msg(engine.power(&q, &t, &mut out4)),
        "length mismatch: t has 4 elements, expected 10 or 1"
    );
    let flat: Vec<f64> = q.iter().flatten().copied().collect();
    let mut out_m = vec![0.0f64; 9 * 3];
    assert_eq!(
        msg(engine.convert(
            Rep::Quat,
            Rep::Matrix,
            &ConvertOptions::default(),
            &flat,
            &mut out_m
        )),
        "out has room for 3 elements, expected 10"
    );
    // The generic call keeps its positional names.
    let e = engine
        .run(
            orient::Kernel::Rotate,
            &[p.as_flattened(), q[..5].as_flattened()],
            &mut [out3.as_flattened_mut()],
        )
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "length mismatch: input 1 has 5 elements, expected 10 or 1"
    );
}

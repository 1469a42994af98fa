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
    assert_eq!(st.bits, vec![0]);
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
        if st.bits[i] & status::INVALID != 0 {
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
    let bits = |i: usize| st.bits[i];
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
        &st.bits[k - 4..],
        &[
            status::NON_ORTHOGONAL,
            status::REFLECTION,
            status::SINGULAR,
            status::NONFINITE
        ]
    );
    assert!(st.bits[..k - 4].iter().all(|&b| b == 0), "{:?}", st.bits);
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
        // Bit-identical: same twin, only the threading differs.
        let spec = kernel.spec();
        let ins: Vec<&[f32]> = inputs.iter().map(|v| v.as_slice()).collect();
        let mut a: Vec<Vec<f32>> = spec
            .outputs
            .iter()
            .map(|e| vec![0.0; n * e.width()])
            .collect();
        let mut b = a.clone();
        let ra = cpu
            .run(
                kernel,
                &ins,
                &mut a.iter_mut().map(|v| v.as_mut_slice()).collect::<Vec<_>>(),
            )
            .unwrap();
        let rb = reference()
            .run(
                kernel,
                &ins,
                &mut b.iter_mut().map(|v| v.as_mut_slice()).collect::<Vec<_>>(),
            )
            .unwrap();
        assert_eq!(ra.status, rb.status);
        for (x, y) in a.iter().flatten().zip(b.iter().flatten()) {
            assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()));
        }
    }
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
            .zip(&st.bits)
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

/// The CPU fast paths with broadcast rotations and translations equal the
/// twins bit for bit (hard-case rotations included).
#[test]
fn cpu_fast_paths_with_broadcast_equal_reference() {
    let cpu = Engine::with_config(
        Backend::Cpu,
        orient::EngineConfig {
            threads: Some(2),
            ..Default::default()
        },
    )
    .unwrap();
    let n = 9001;
    let pts = kernel_inputs::<f64>(Kernel::Rotate, n, 5).swap_remove(0);
    for q in hard_quats() {
        for t in [
            None,
            Some(vec![1.0, -2.0, 0.5]),
            Some(kernel_inputs::<f64>(Kernel::Rotate, n, 6).swap_remove(0)),
        ] {
            let (kernel, ins): (Kernel, Vec<&[f64]>) = match &t {
                None => (Kernel::Rotate, vec![&pts, &q]),
                Some(t) => (Kernel::RigidQuat, vec![&pts, &q, t]),
            };
            let mut a = vec![0.0; n * 3];
            let mut b = vec![0.0; n * 3];
            let ra = cpu.run(kernel, &ins, &mut [&mut a]).unwrap();
            let rb = reference().run(kernel, &ins, &mut [&mut b]).unwrap();
            assert_eq!(ra.status, rb.status, "{q:?}");
            for (x, y) in a.iter().zip(&b) {
                assert!(
                    x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                    "{q:?}: {x} vs {y}"
                );
            }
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
        assert_eq!(st.bits, vec![status::NON_UNIT]);
        // 180 degrees about x: (x, y, z) -> (x, -y, -z).
        let want = [-2.37f32, -1.61, 0.36];
        assert!(
            out[0].iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-5),
            "{:?}: {out:?}",
            e.backend()
        );
    }
}

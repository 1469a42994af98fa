//! Shared test support: seeded inputs with the hard cases, engines with the
//! validation layer on, and an approximate-equality check that prints both
//! sides and the difference.
#![allow(dead_code)]

use orient::kernel::Elem;
use orient::{Backend, Engine, EngineConfig, Kernel, Real};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A GPU engine with the Khronos validation layer on. Panics (fails the
/// test) when there is no Vulkan device: the test command installs lavapipe.
pub fn gpu(config: EngineConfig) -> Engine {
    let config = EngineConfig {
        validation: true,
        ..config
    };
    Engine::with_config(Backend::Gpu, config)
        .expect("a Vulkan device with the validation layer (run scripts/setup.sh)")
}

/// Fails the test if the validation layer said anything.
pub fn assert_no_validation_messages(engine: &Engine) {
    let messages = engine.validation_messages();
    assert!(
        messages.is_empty(),
        "validation messages:\n{}",
        messages.join("\n")
    );
}

pub fn reference() -> Engine {
    Engine::new(Backend::Reference).expect("reference engine")
}

/// Hard-case quaternions x,y,z,w: identity, 180 degrees about each axis and
/// a diagonal, 1e-7 rad, q vs -q, non-unit, and invalid ones last.
pub fn hard_quats() -> Vec<[f64; 4]> {
    let s = 1.0 / 3f64.sqrt();
    let tiny = 0.5e-7f64; // half of a 1e-7 rad rotation
    vec![
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, -1.0],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [s, s, s, 0.0],
        [-s, s, -s, 0.0],
        [tiny.sin(), 0.0, 0.0, tiny.cos()],
        [0.0, tiny.sin() * s, tiny.sin(), tiny.cos()],
        [0.5, 0.5, 0.5, 0.5],
        [-0.5, -0.5, -0.5, -0.5],
        [0.0, 0.0, 3.0, 3.0],      // non-unit, 90 degrees about z
        [0.1, 0.2, 0.3, 0.4],      // non-unit
        [1e-13, 0.0, 0.0, 0.0],    // zero norm
        [0.0, 0.0, 0.0, 0.0],      // zero norm
        [f64::NAN, 0.0, 0.0, 1.0], // non-finite
        [0.0, f64::INFINITY, 0.0, 1.0],
    ]
}

/// `n` quaternions of seeded random components (a fixed xorshift) with
/// |q|² exactly 1 + `tol` and 1 − `tol` in turn (in f64): rounded to a
/// precision whose non-unit threshold is `tol`, or summed in another order
/// than glam's, some of them land on either side of it.
pub fn quats_at_unit_threshold(n: usize, tol: f64) -> Vec<[f64; 4]> {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..n)
        .map(|k| {
            let v = [next(), next(), next(), next()];
            let n2: f64 = v.iter().map(|c| c * c).sum();
            let target = if k % 2 == 0 { 1.0 + tol } else { 1.0 - tol };
            v.map(|c| c * (target / n2).sqrt())
        })
        .collect()
}

/// `rotate` and `rigid_quat` on `engine` against the twin by quaternions
/// inside the unit tolerance, so not normalized (|q|² = 1 ± half of it,
/// where the two usual forms of q p q* differ by (1 − |q|²) p, up to five
/// times the f32 tolerance): one per point, and each of the first two
/// (above and below 1) shared by all points, with and without a shared
/// translation.
pub fn point_kernels_by_nearly_unit_quats<R: Real>(engine: &Engine) {
    let unit_tol = if R::IS_F64 {
        orient::status::UNIT_TOL.1
    } else {
        orient::status::UNIT_TOL.0
    };
    let n = 2 * 257;
    let q: Vec<R> = quats_at_unit_threshold(n, 0.5 * unit_tol)
        .iter()
        .flatten()
        .map(|&c| R::from_f64(c))
        .collect();
    let each = kernel_inputs::<R>(Kernel::RigidQuat, n, 31);
    let (p, t) = (&each[0], &each[2]);
    let run = diff_kernel::<R>(engine, Kernel::Rotate, &[p.clone(), q.clone()], n);
    assert_eq!(run.status.count(orient::status::NON_UNIT), 0);
    diff_kernel::<R>(
        engine,
        Kernel::RigidQuat,
        &[p.clone(), q.clone(), t.clone()],
        n,
    );
    for one in [&q[..4], &q[4..8]] {
        diff_kernel::<R>(engine, Kernel::Rotate, &[p.clone(), one.to_vec()], n);
        diff_kernel::<R>(
            engine,
            Kernel::RigidQuat,
            &[p.clone(), one.to_vec(), t[3..6].to_vec()],
            n,
        );
    }
}

/// Hard-case row-major matrices: rotations from the valid hard quaternions,
/// then a non-orthogonal one, a reflection, a singular one and a NaN.
pub fn hard_matrices() -> Vec<[f64; 9]> {
    let reference = reference();
    let q: Vec<[f64; 4]> = hard_quats().into_iter().take(13).collect();
    let mut m = vec![[0.0; 9]; q.len()];
    reference.quat_to_matrix(&q, &mut m).unwrap();
    let mut scaled = m[9];
    scaled.iter_mut().for_each(|x| *x *= 1.01);
    m.push(scaled);
    m.push([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0]);
    m.push([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    m.push([f64::NAN, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    m
}

/// A row-major matrix of finite entries whose plain determinant (and its
/// error bound) overflows to infinity, where the accurate one is -1e307:
/// a reflection (in f32 the entries themselves overflow).
pub fn overflowing_det_matrix() -> [f64; 9] {
    [
        2.5e307,
        -1.1920928688624605e300,
        0.0,
        0.0,
        134217730.0,
        134217731.0,
        1.0,
        134217728.0,
        134217729.0 + 2f64.powi(-25),
    ]
}

/// `v` converted to `R`.
pub fn cast<R: Real>(v: &[f64]) -> Vec<R> {
    v.iter().map(|&x| R::from_f64(x)).collect()
}

pub fn hard_points() -> Vec<[f64; 3]> {
    vec![
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0],
        [1e6, -2e6, 3e6],
        [1e-20, 1e-20, -1e-20],
        [-1.5, 2.5, -3.5],
        [f64::NAN, 0.0, 0.0],
    ]
}

fn random_elem(elem: Elem, rng: &mut ChaCha8Rng, reference: &Engine) -> Vec<f64> {
    match elem {
        Elem::Real => vec![rng.random_range(-1.0..1.0)],
        Elem::Vec3 => (0..3).map(|_| rng.random_range(-10.0..10.0)).collect(),
        Elem::Quat => {
            // Random direction, random norm in [0.5, 2): non-unit on purpose.
            let v: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let n = v.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-3);
            let scale = if rng.random_bool(0.5) {
                1.0
            } else {
                rng.random_range(0.5..2.0)
            };
            v.map(|x| x / n * scale).to_vec()
        }
        Elem::Mat3 => {
            let q = random_elem(Elem::Quat, rng, reference);
            let mut m = [0.0f64; 9];
            reference
                .quat_to_matrix(&[[q[0], q[1], q[2], q[3]]], std::slice::from_mut(&mut m))
                .unwrap();
            m.to_vec()
        }
    }
}

fn hard_elems(elem: Elem) -> Vec<Vec<f64>> {
    match elem {
        Elem::Real => vec![vec![0.0], vec![1.0], vec![-1.0], vec![0.5]],
        Elem::Vec3 => hard_points().into_iter().map(|p| p.to_vec()).collect(),
        Elem::Quat => hard_quats().into_iter().map(|q| q.to_vec()).collect(),
        Elem::Mat3 => hard_matrices().into_iter().map(|m| m.to_vec()).collect(),
    }
}

/// Inputs for `kernel` with `n` elements each: the hard cases first (input k
/// cycles through its list offset by k, so cases meet different partners),
/// then seeded random ones. Converted to `R`.
pub fn kernel_inputs<R: Real>(kernel: Kernel, n: usize, seed: u64) -> Vec<Vec<R>> {
    let reference = reference();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let spec = kernel.spec();
    let mut hard_total = 1;
    for e in spec.inputs {
        hard_total = hard_total.max(hard_elems(*e).len());
    }
    let hard_n = hard_total * spec.inputs.len().max(1);
    spec.inputs
        .iter()
        .enumerate()
        .map(|(k, &e)| {
            let hard = hard_elems(e);
            let mut v = Vec::with_capacity(n * e.width());
            for i in 0..n {
                let elem = if i < hard_n {
                    hard[(i + k * (i / hard.len())) % hard.len()].clone()
                } else {
                    random_elem(e, &mut rng, &reference)
                };
                v.extend(elem.into_iter().map(R::from_f64));
            }
            v
        })
        .collect()
}

/// `each` (inputs of `kernel`, one element per point) with every input but
/// the first cut to its last element: a valid rotation (and translation)
/// from the random tail, broadcast to every point.
pub fn broadcast_after_first<R: Real>(kernel: Kernel, each: &[Vec<R>]) -> Vec<Vec<R>> {
    let mut one = each.to_vec();
    for (k, v) in one.iter_mut().enumerate().skip(1) {
        let w = kernel.spec().inputs[k].width();
        v.drain(..v.len() - w);
    }
    one
}

/// The tolerance of each kernel, relative to max(1, largest |component|)
/// of the reference element.
pub fn tolerance<R: Real>(kernel: Kernel) -> f64 {
    let (f32_tol, f64_tol) = match kernel {
        Kernel::Magnitude => (4e-7, 2e-15),
        _ => (2e-6, 4e-15),
    };
    if R::IS_F64 {
        f64_tol
    } else {
        f32_tol
    }
}

/// Runs `kernel` on both engines and asserts equal status bits, NaN in the
/// same places and every component within tolerance. Returns the GPU run.
pub fn diff_kernel<R: Real>(
    gpu: &Engine,
    kernel: Kernel,
    inputs: &[Vec<R>],
    n: usize,
) -> orient::RunInfo {
    let reference = reference();
    let spec = kernel.spec();
    let ins: Vec<&[R]> = inputs.iter().map(|v| v.as_slice()).collect();
    let mut a: Vec<Vec<R>> = spec
        .outputs
        .iter()
        .map(|e| vec![R::default(); n * e.width()])
        .collect();
    let mut b = a.clone();
    let ra = {
        let mut o: Vec<&mut [R]> = a.iter_mut().map(|v| v.as_mut_slice()).collect();
        gpu.run(kernel, &ins, &mut o).expect("gpu run")
    };
    let rb = {
        let mut o: Vec<&mut [R]> = b.iter_mut().map(|v| v.as_mut_slice()).collect();
        reference.run(kernel, &ins, &mut o).expect("reference run")
    };
    assert_no_validation_messages(gpu);
    for i in 0..n {
        assert_eq!(
            ra.status.bits()[i],
            rb.status.bits()[i],
            "{} {}: status of element {i} differs (gpu {:#x}, reference {:#x}), inputs {:?}",
            spec.name,
            R::NAME,
            ra.status.bits()[i],
            rb.status.bits()[i],
            ins.iter()
                .zip(spec.inputs)
                .map(|(d, e)| {
                    let w = e.width();
                    let j = if d.len() == w { 0 } else { i };
                    d[j * w..(j + 1) * w].to_vec()
                })
                .collect::<Vec<_>>()
        );
    }
    let tol = tolerance::<R>(kernel);
    for (o, elem) in spec.outputs.iter().enumerate() {
        let w = elem.width();
        for i in 0..n {
            let ga: Vec<f64> = a[o][i * w..(i + 1) * w]
                .iter()
                .map(|x| x.to_f64())
                .collect();
            let gb: Vec<f64> = b[o][i * w..(i + 1) * w]
                .iter()
                .map(|x| x.to_f64())
                .collect();
            // A canonical quaternion with w ~ 0 may legitimately differ in
            // sign between two correct methods; compare those up to sign.
            let up_to_sign = kernel == Kernel::MatrixToQuat && gb[3].abs() < 1e-5;
            // R p + t rounds relative to |p| and |t|, which can be far
            // larger than the result: the point kernels scale by them too.
            let point_inputs: Vec<f64> = if spec.inputs[0] == Elem::Vec3 {
                ins.iter()
                    .zip(spec.inputs)
                    .filter(|(_, e)| **e == Elem::Vec3)
                    .flat_map(|(d, _)| {
                        let j = if d.len() == 3 { 0 } else { i };
                        d[j * 3..j * 3 + 3].iter().map(|x| x.to_f64())
                    })
                    .collect()
            } else {
                Vec::new()
            };
            let scale = gb
                .iter()
                .chain(&point_inputs)
                .filter(|x| x.is_finite())
                .fold(1.0f64, |m, x| m.max(x.abs()));
            let err = |s: f64| {
                ga.iter().zip(&gb).fold(0.0f64, |m, (x, y)| {
                    if x.is_nan() && y.is_nan() {
                        m
                    } else if x.is_nan() || y.is_nan() {
                        f64::INFINITY
                    } else {
                        m.max((x - s * y).abs() / scale)
                    }
                })
            };
            let e = if up_to_sign {
                err(1.0).min(err(-1.0))
            } else {
                err(1.0)
            };
            assert!(
                e <= tol,
                "{} {}: element {i} output {o}: gpu {ga:?} vs reference {gb:?}, err/scale {e:.3e} > {tol:.1e}",
                spec.name,
                R::NAME
            );
        }
    }
    ra
}

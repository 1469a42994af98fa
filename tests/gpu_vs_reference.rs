//! Every kernel on the GPU (lavapipe in CI) against its glam twin: seeded
//! random inputs plus the hard cases, at the sizes where indexing and
//! chunking go wrong, in f32 and f64, with the validation layer on.
#![cfg(feature = "gpu")]

mod common;

use common::*;
use orient::{EngineConfig, Error, Kernel, Real};

const SIZES: [usize; 11] = [0, 1, 7, 8, 9, 100, 255, 256, 257, 1000, 4099];

fn every_kernel<R: Real>() {
    let engine = gpu(EngineConfig::default());
    for &kernel in Kernel::ALL {
        for &n in &SIZES {
            let inputs = kernel_inputs::<R>(kernel, n, 7 + n as u64);
            diff_kernel::<R>(&engine, kernel, &inputs, n);
        }
    }
}

#[test]
fn every_kernel_f32() {
    every_kernel::<f32>();
}

#[test]
fn every_kernel_f64() {
    every_kernel::<f64>();
}

/// The bound variant of every kernel (buffers through descriptor sets, as
/// `Engine::record` and devices without buffer device addresses run
/// them) against the twins; the tests above run the addressed variant
/// where the device offers it, as lavapipe does.
#[test]
fn every_kernel_bound_variant() {
    let addressed = gpu(EngineConfig::default());
    let info = addressed.device().unwrap();
    if info.name.contains("llvmpipe") {
        assert!(
            info.buffer_device_address && info.shader_int64,
            "lavapipe offers bufferDeviceAddress and shaderInt64"
        );
    }
    let engine = gpu(EngineConfig {
        descriptor_bindings: true,
        ..Default::default()
    });
    for &kernel in Kernel::ALL {
        let per = 256 * kernel.elems_per_invocation() as usize;
        for n in [0, 1, 9, per - 1, per + 1] {
            let inputs = kernel_inputs::<f32>(kernel, n, 70 + n as u64);
            diff_kernel::<f32>(&engine, kernel, &inputs, n);
            let inputs = kernel_inputs::<f64>(kernel, n, 80 + n as u64);
            diff_kernel::<f64>(&engine, kernel, &inputs, n);
        }
    }
}

/// Both ways the addressed kernels share a dispatch's work: subgroups
/// that claim runs of it from a counter while they run (the default on CPU
/// devices such as lavapipe) and workgroups that take fixed shares (the
/// default on GPUs). Sizes sit at the ends of a claim (64 units of a
/// subgroup's lanes times the elements per invocation; lavapipe's
/// subgroups here are 8 lanes) and of a workgroup's fixed share, and
/// span several claims, in f32 and f64.
#[test]
fn claimed_and_fixed_shares_of_the_work() {
    for claim_work in [true, false] {
        let engine = gpu(EngineConfig {
            claim_work: Some(claim_work),
            ..Default::default()
        });
        // Only the addressed variant claims: on lavapipe it runs unless the
        // bound one is forced.
        let info = engine.device().unwrap();
        if info.name.contains("llvmpipe") {
            assert!(info.buffer_device_address && info.shader_int64 && info.subgroup_ballot);
            assert_ne!(
                std::env::var("ORIENT_DESCRIPTOR_BINDINGS").as_deref(),
                Ok("1"),
                "this test needs the addressed variant"
            );
        }
        // A claim is 64 units (CLAIM_UNITS in shaders/lib/common.glsl) of
        // one subgroup's lanes.
        let lanes = info.subgroup_size as usize;
        assert!(lanes >= 1, "{info:?}");
        for &kernel in Kernel::ALL {
            let per = kernel.elems_per_invocation() as usize;
            let claim = 64 * lanes * per;
            let share = 256 * per;
            for n in [share + 1, claim - 1, claim + 1, 3 * claim + 7] {
                let inputs = kernel_inputs::<f32>(kernel, n, 90 + n as u64);
                diff_kernel::<f32>(&engine, kernel, &inputs, n);
            }
            let n = 2 * claim + 1;
            let inputs = kernel_inputs::<f64>(kernel, n, 91);
            diff_kernel::<f64>(&engine, kernel, &inputs, n);
        }
    }
}

/// Lowered limits force many chunks; sizes sit at the chunk boundary ±1.
#[test]
fn chunk_boundaries_with_lowered_limits() {
    // Two workgroups of 256 per dispatch: chunks of 512 elements (times
    // the elements per invocation of the packed kernels).
    let engine = gpu(EngineConfig {
        max_workgroup_count: Some(2),
        ..Default::default()
    });
    for &kernel in Kernel::ALL {
        let chunk = 512 * kernel.elems_per_invocation() as usize;
        assert_eq!(engine.chunk_elements::<f32>(kernel), Some(chunk));
        for n in [
            chunk - 1,
            chunk,
            chunk + 1,
            2 * chunk - 1,
            2 * chunk,
            2 * chunk + 1,
        ] {
            let inputs = kernel_inputs::<f32>(kernel, n, n as u64);
            let run = diff_kernel::<f32>(&engine, kernel, &inputs, n);
            assert_eq!(run.chunks, n.div_ceil(chunk), "{kernel:?} n={n}");
        }
    }
    // A 100-matrix binding limit: matrices (9 x 8 bytes in f64) set the
    // chunk; a packed kernel (matrices read or written as words) keeps a
    // word of slack for its rounded ranges.
    let engine = gpu(EngineConfig {
        max_storage_buffer_range: Some(72 * 100),
        ..Default::default()
    });
    for (kernel, chunk) in [
        (Kernel::ConvertMat3Quat, 100),
        (Kernel::MatrixToQuat, 99),
        (Kernel::QuatToMatrix, 99),
    ] {
        assert_eq!(engine.chunk_elements::<f64>(kernel), Some(chunk));
        for n in [chunk - 1, chunk, chunk + 1, 3 * chunk + 1] {
            let inputs = kernel_inputs::<f64>(kernel, n, 3);
            let run = diff_kernel::<f64>(&engine, kernel, &inputs, n);
            assert_eq!(run.chunks, n.div_ceil(chunk), "{kernel:?} n={n}");
        }
    }
    // A memory budget: rotate f32 needs 12 + 16 + 12 + 4 = 44 bytes/element.
    let engine = gpu(EngineConfig {
        memory_budget: Some(44 * 300),
        ..Default::default()
    });
    assert_eq!(engine.chunk_elements::<f32>(Kernel::Rotate), Some(300));
    let inputs = kernel_inputs::<f32>(Kernel::Rotate, 901, 5);
    assert_eq!(
        diff_kernel::<f32>(&engine, Kernel::Rotate, &inputs, 901).chunks,
        4
    );
}

/// One rotation (and one translation) broadcast over many points, across
/// chunks: the broadcast element must reach every chunk.
#[test]
fn broadcast_across_chunks() {
    let engine = gpu(EngineConfig {
        max_workgroup_count: Some(1),
        ..Default::default()
    });
    // One workgroup of 256 invocations of 8 points: chunks of 2048.
    let n = 3 * 2048 + 5;
    let pts = kernel_inputs::<f32>(Kernel::Rotate, n, 11).swap_remove(0);
    let q = vec![0.0f32, 0.0, 0.6, 0.8];
    let run = diff_kernel::<f32>(&engine, Kernel::Rotate, &[pts.clone(), q.clone()], n);
    assert_eq!(run.chunks, 4);
    let t = vec![1.0f32, -2.0, 3.0];
    diff_kernel::<f32>(&engine, Kernel::RigidQuat, &[pts, q, t], n);
}

/// Caller slices of 4 MiB and more are copied into and out of mapped
/// memory in parts by the engine's copy threads (`copy_bytes` in
/// src/vk): a job past that size, on two and on three threads, whose last
/// part is shorter than the others, must still match the reference
/// everywhere. Per-point rotation: 12 + 16 bytes in, 12 out per point.
#[test]
fn slices_copied_in_parts() {
    let n = (1 << 19) + 3;
    let inputs = kernel_inputs::<f32>(Kernel::Rotate, n, 23);
    assert!(inputs[0].len() * 4 > 4 << 20, "the points pass 4 MiB");
    for threads in [2, 3] {
        let engine = gpu(EngineConfig {
            threads: Some(threads),
            ..Default::default()
        });
        let chunk = engine.chunk_elements::<f32>(Kernel::Rotate);
        assert!(chunk.is_some_and(|c| c >= n), "one chunk: {chunk:?}");
        diff_kernel::<f32>(&engine, Kernel::Rotate, &inputs, n);
    }
}

/// Every set of a point kernel's inputs after the points broadcast, with
/// the broadcast elements random, the first of them all zero (an invalid
/// rotation, or a valid zero translation) or the last with a NaN: the
/// kernels run one rotation with one translation in a loop of their own,
/// and every other set in the general one.
fn each_set_of_broadcast_inputs<R: orient::Real>() {
    let engine = gpu(EngineConfig::default());
    let n = 2049;
    for kernel in [Kernel::Rotate, Kernel::RigidQuat, Kernel::RigidMatrix] {
        let each = kernel_inputs::<R>(kernel, n, 77);
        let k = each.len();
        for mask in 1u32..(1 << (k - 1)) {
            let set: Vec<usize> = (1..k).filter(|j| mask >> (j - 1) & 1 == 1).collect();
            for case in 0..3 {
                let mut ins = each.clone();
                // The last element: a random rotation (and translation),
                // not the hard cases' identity, which hides a transposed
                // matrix.
                for &j in &set {
                    let w = kernel.spec().inputs[j].width();
                    let len = ins[j].len();
                    ins[j].drain(..len - w);
                }
                match case {
                    1 => ins[set[0]].iter_mut().for_each(|x| *x = R::from_f64(0.0)),
                    2 => ins[*set.last().unwrap()][0] = R::from_f64(f64::NAN),
                    _ => {}
                }
                let run = diff_kernel::<R>(&engine, kernel, &ins, n);
                // A zero rotation or a NaN broadcast makes every element
                // invalid (a zero translation is valid).
                if case == 2 || (case == 1 && set[0] == 1) {
                    assert!(
                        run.status
                            .bits()
                            .iter()
                            .all(|b| b & orient::status::INVALID != 0),
                        "{kernel:?} broadcast {set:?} case {case}"
                    );
                }
            }
        }
    }
}

/// Points that are not finite (each component infinite or NaN in turn,
/// both signs), signed zeros and huge ones, by every hard rotation (and
/// hard matrix) and by seeded random ones, shared by all points (with and
/// without a shared translation): NaN in every component of a non-finite
/// point's result and NONFINITE. (The sign of a zero result is not
/// compared: by the matrix, the GPU keeps -0 through the identity where
/// glam's mul_vec3 gives +0.)
fn nonfinite_points_by_one_rotation<R: orient::Real>() {
    let engine = gpu(EngineConfig::default());
    let cast = cast::<R>;
    let mut pts = Vec::new();
    for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
        for c in 0..3 {
            let mut p = [0.5, -2.0, 3.0];
            p[c] = bad;
            pts.extend(p);
        }
    }
    pts.extend([-0.0, -0.0, -0.0, 0.0, -0.0, 0.0, 1e30, -1e30, 1e-30]);
    let n = pts.len() / 3;
    let pts = cast(&pts);
    let mut rots: Vec<Vec<R>> = hard_quats().iter().map(|q| cast(q)).collect();
    for k in 0..32 {
        let k = f64::from(k);
        let axis = [
            (1.3 * k + 0.2).sin(),
            (0.7 * k + 1.1).cos(),
            (2.9 * k).sin(),
        ];
        let len = axis.iter().map(|a| a * a).sum::<f64>().sqrt();
        let (s, c) = (0.225 * k + 0.025).sin_cos();
        rots.push(cast(&[
            axis[0] / len * s,
            axis[1] / len * s,
            axis[2] / len * s,
            c,
        ]));
    }
    for q in &rots {
        let run = diff_kernel::<R>(&engine, Kernel::Rotate, &[pts.clone(), q.clone()], n);
        assert!(run.status.bits()[..9]
            .iter()
            .all(|b| b & orient::status::NONFINITE != 0));
        diff_kernel::<R>(
            &engine,
            Kernel::RigidQuat,
            &[pts.clone(), q.clone(), cast(&[1.0, -0.0, 2.0])],
            n,
        );
    }
    for m in hard_matrices() {
        let run = diff_kernel::<R>(
            &engine,
            Kernel::RigidMatrix,
            &[pts.clone(), cast(&m), cast(&[1.0, -0.0, 2.0])],
            n,
        );
        assert!(run.status.bits()[..9]
            .iter()
            .all(|b| b & orient::status::NONFINITE != 0));
    }
}

#[test]
fn gpu_nonfinite_points_by_one_rotation() {
    nonfinite_points_by_one_rotation::<f32>();
    nonfinite_points_by_one_rotation::<f64>();
}

#[test]
fn gpu_point_kernels_by_nearly_unit_quats() {
    let engine = gpu(EngineConfig::default());
    point_kernels_by_nearly_unit_quats::<f32>(&engine);
    point_kernels_by_nearly_unit_quats::<f64>(&engine);
}

#[test]
fn point_kernels_with_each_set_of_broadcast_inputs() {
    each_set_of_broadcast_inputs::<f32>();
    each_set_of_broadcast_inputs::<f64>();
}

/// The packed kernels (4 points in 3 vec4 words, 8 per invocation) at
/// every size around a group of 4, an invocation of 8 and a workgroup of
/// 2048 points, per-point and broadcast, in both precisions: the tail
/// group reads and writes only the words that exist.
fn packed_sizes<R: orient::Real>() {
    let engine = gpu(EngineConfig::default());
    let packed: Vec<Kernel> = Kernel::ALL.iter().copied().filter(|k| k.packed()).collect();
    // The six that `orient::embed`'s docs name.
    let mut names: Vec<&str> = packed.iter().map(|k| k.spec().name).collect();
    names.sort_unstable();
    assert_eq!(
        names,
        [
            "compose",
            "matrix_to_quat",
            "quat_to_matrix",
            "rigid_matrix",
            "rigid_quat",
            "rotate"
        ]
    );
    for kernel in packed {
        for n in [1usize, 2, 3, 4, 5, 6, 7, 8, 9, 15, 16, 17, 2047, 2048, 2049] {
            let each = kernel_inputs::<R>(kernel, n, 40 + n as u64);
            diff_kernel::<R>(&engine, kernel, &each, n);
            diff_kernel::<R>(&engine, kernel, &broadcast_after_first(kernel, &each), n);
        }
    }
}

#[test]
fn packed_kernels_at_group_boundaries() {
    packed_sizes::<f32>();
    packed_sizes::<f64>();
}

#[test]
fn length_errors_are_typed() {
    let engine = gpu(EngineConfig::default());
    let mut out = vec![[0.0f32; 3]; 3];
    let e = engine
        .rotate(&[[0.0f32; 3]; 3], &[[0.0, 0.0, 0.0, 1.0]; 2], &mut out)
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::LengthMismatch {
                expected: 3,
                found: 2,
                ..
            }
        ),
        "{e}"
    );
    let mut short = vec![[0.0f32; 3]; 2];
    let e = engine
        .rotate(&[[0.0f32; 3]; 3], &[[0.0, 0.0, 0.0, 1.0]], &mut short)
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::OutputLength {
                expected: 3,
                found: 2,
                ..
            }
        ),
        "{e}"
    );
    assert_no_validation_messages(&engine);
}

/// The same engine serves many jobs and threads (Send + Sync).
#[test]
fn engine_is_shared_between_threads() {
    let engine = gpu(EngineConfig::default());
    std::thread::scope(|s| {
        for t in 0..4u64 {
            let engine = &engine;
            s.spawn(move || {
                let inputs = kernel_inputs::<f32>(Kernel::Compose, 777, t);
                diff_kernel::<f32>(engine, Kernel::Compose, &inputs, 777);
            });
        }
    });
}

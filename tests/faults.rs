//! Faults and full-size limits on the GPU: a forced device allocation
//! failure is a typed `OutOfMemory` and leaves the engine usable; a job
//! over more than 65,535 workgroups and more than 128 MiB per binding runs
//! at the device's real limits.
#![cfg(feature = "gpu")]

mod common;

use common::*;
use orient::{EngineConfig, Error, Kernel};

fn points(n: usize) -> Vec<[f32; 3]> {
    (0..n)
        .map(|i| {
            let x = (i % 1009) as f32 * 0.001 - 0.5;
            [x, 1.0 - x, (i % 7) as f32]
        })
        .collect()
}

#[test]
fn forced_allocation_failure_is_out_of_memory_and_the_engine_recovers() {
    const LIMIT: u64 = 1 << 20;
    let engine = gpu(EngineConfig {
        fail_allocations_over: Some(LIMIT),
        ..Default::default()
    });
    let q = [[0.0f32, 0.0, 0.6, 0.8]];
    // 200,000 points: a 2.4 MB binding, over the forced limit.
    let big = points(200_000);
    let mut out = vec![[0.0f32; 3]; big.len()];
    for _ in 0..2 {
        let e = engine.rotate(&big, &q, &mut out).unwrap_err();
        assert!(matches!(e, Error::OutOfMemory(_)), "{e}");
        assert!(e.to_string().contains("out of memory"), "{e}");
        // The same engine runs the next (smaller) job, correctly.
        let small = points(1000);
        let (got, st) = engine.rotate_vec(&small, &q).unwrap();
        let (want, _) = reference().rotate_vec(&small, &q).unwrap();
        st.check().unwrap();
        for (a, b) in got.iter().zip(&want) {
            assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5));
        }
    }
    assert_no_validation_messages(&engine);
    // A budget under the failing size: the big job is chunked and runs.
    let engine = gpu(EngineConfig {
        fail_allocations_over: Some(LIMIT),
        memory_budget: Some(LIMIT),
        ..Default::default()
    });
    let inputs = vec![big.as_flattened().to_vec(), q.as_flattened().to_vec()];
    let run = diff_kernel::<f32>(&engine, Kernel::Rotate, &inputs, big.len());
    assert!(run.chunks > 1, "{} chunks", run.chunks);
}

/// 17,000,000 points through `rigid_matrix` (8 points per invocation) and
/// the packed `rotate` (8 per invocation): 204 MB per point binding, more
/// than 128 MiB, so the binding range sets their chunks; then 17,000,000
/// keyframe samples (16 per invocation), 68 MB of output quaternions, in
/// chunks the engine's real limits set, checked on both sides of every
/// chunk boundary. (Every kernel runs 8 or 16 elements per invocation, so on
/// lavapipe the binding range always binds before the 65,535 workgroups of
/// one dispatch; the tests with a smaller `max_workgroup_count` split
/// dispatches by workgroups.)
#[test]
fn chunks_of_128_mib_per_binding_at_full_size() {
    let engine = gpu(EngineConfig::default());
    let n: usize = 17_000_000;
    let info = engine.device().unwrap().clone();
    let pts = points(n);
    let q = [[0.0f32, 0.0, 0.6, 0.8]];
    let mut m = [[0.0f32; 9]];
    reference().quat_to_matrix(&q, &mut m).unwrap();
    let t = [0.0f32; 3];
    for kernel in [Kernel::RigidMatrix, Kernel::Rotate] {
        // The elements of a one-workgroup dispatch.
        let wg = gpu(EngineConfig {
            max_workgroup_count: Some(1),
            ..Default::default()
        })
        .chunk_elements::<f32>(kernel)
        .unwrap();
        assert_eq!(wg, 256 * kernel.elems_per_invocation() as usize);
        assert!(n * 12 > 128 << 20);
        let mut out = vec![[0.0f32; 3]; n];
        let ins: Vec<&[f32]> = if kernel == Kernel::Rotate {
            vec![pts.as_flattened(), q.as_flattened()]
        } else {
            vec![pts.as_flattened(), m.as_flattened(), &t]
        };
        let run = engine
            .run(kernel, &ins, &mut [out.as_flattened_mut()])
            .unwrap();
        let per_dispatch = (info.max_workgroup_count[0] as usize * wg)
            .min(info.max_storage_buffer_range as usize / 12);
        assert!(
            run.chunks >= n.div_ceil(per_dispatch),
            "{kernel:?}: {} chunks",
            run.chunks
        );
        assert!(run.chunks >= 2);
        run.status.check().unwrap();
        // Check a sample (every 997th element, and both sides of each chunk
        // boundary) against the reference.
        let chunk = engine.chunk_elements::<f32>(kernel).unwrap();
        let mut idx: Vec<usize> = (0..n).step_by(997).collect();
        for b in (chunk..n).step_by(chunk) {
            idx.extend([b - 1, b]);
        }
        idx.push(n - 1);
        let sample: Vec<[f32; 3]> = idx.iter().map(|&i| pts[i]).collect();
        let (want, _) = reference().rotate_vec(&sample, &q).unwrap();
        for (k, &i) in idx.iter().enumerate() {
            let d = out[i]
                .iter()
                .zip(&want[k])
                .fold(0.0f32, |m, (x, y)| m.max((x - y).abs()));
            assert!(
                d < 1e-5,
                "{kernel:?} element {i}: {:?} vs {:?}",
                out[i],
                want[k]
            );
        }
    }
    // One track from the identity to a half turn about z over [0, 1],
    // sampled at n evenly spaced times.
    let chunk = engine.chunk_elements::<f32>(Kernel::Sample).unwrap();
    assert!(chunk < n, "one chunk of {chunk}");
    let keys = [[0.0f32, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.0]];
    let tracks = orient::interp::Tracks::new(&[0.0f32, 1.0], &keys, &[0, 2]).unwrap();
    let at: Vec<f32> = (0..n).map(|i| i as f32 / (n - 1) as f32).collect();
    let mut out = vec![[0.0f32; 4]; n];
    let status = engine
        .sample(
            &tracks,
            orient::interp::SampleMethod::Slerp,
            &at,
            &[0, n],
            &mut out,
        )
        .unwrap();
    status.check().unwrap();
    let boundaries = (chunk..n).step_by(chunk).flat_map(|b| [b - 1, b]);
    for i in (0..n).step_by(997).chain(boundaries).chain([n - 1]) {
        // slerp(identity, z half turn, t) = (0, 0, sin(t pi/2), cos(t pi/2)).
        let h = f64::from(at[i]) * std::f64::consts::FRAC_PI_2;
        let want = [0.0, 0.0, h.sin(), h.cos()];
        let d = out[i]
            .iter()
            .zip(want)
            .fold(0.0f64, |m, (&x, y)| m.max((f64::from(x) - y).abs()));
        assert!(d < 1e-5, "sample {i}: {:?} vs {want:?}", out[i]);
    }
    assert_no_validation_messages(&engine);
}

/// A submission that outlives the fence timeout is `Error::Timeout`; the
/// engine then refuses further work with `Error::DeviceLost` (it cannot know
/// what the device still does), frees everything on drop, and a new engine
/// works.
#[cfg(feature = "gpu")]
#[test]
fn fence_timeout_is_typed_and_a_new_engine_works() {
    use orient::{Backend, Engine, EngineConfig, Error};
    let n = 1 << 23;
    let pts = vec![[1.0f32, 2.0, 3.0]; n];
    let q = [[0.0f32, 0.0, 1.0, 0.0]];
    let slow = Engine::with_config(
        Backend::Gpu,
        EngineConfig {
            validation: true,
            fence_timeout_ms: Some(0),
            ..Default::default()
        },
    )
    .unwrap();
    let mut out = vec![[0.0f32; 3]; n];
    let e = slow.rotate(&pts, &q, &mut out).unwrap_err();
    assert!(matches!(e, Error::Timeout(0)), "{e}");
    let e = slow.rotate(&pts[..10], &q, &mut out[..10]).unwrap_err();
    assert!(matches!(e, Error::DeviceLost(_)), "{e}");
    drop(slow);
    let fresh = Engine::with_config(
        Backend::Gpu,
        EngineConfig {
            validation: true,
            ..Default::default()
        },
    )
    .unwrap();
    let (out, st) = fresh.rotate_vec(&pts[..1000], &q).unwrap();
    st.check().unwrap();
    assert_eq!(out[999], [-1.0, -2.0, 3.0]);
    assert!(fresh.validation_messages().is_empty());
}

//! Jobs on engine-allocated buffers (`Engine::alloc`, `run_buffers`): on
//! the GPU they bind the buffers in place, chunk after chunk at offsets;
//! the results must equal the reference's, with no validation message.
#![cfg(feature = "gpu")]

mod common;

use common::*;
use orient::{Backend, Engine, EngineConfig, HostBuffer, Kernel, Real, Status};

/// Runs `kernel` through `run_buffers` on `engine` and through `run` on
/// the reference; asserts equal status and outputs within tolerance.
fn same_as_reference<R: Real>(
    engine: &Engine,
    kernel: Kernel,
    inputs: &[Vec<R>],
    n: usize,
) -> orient::RunInfo {
    let spec = kernel.spec();
    let bufs: Vec<HostBuffer<R>> = inputs
        .iter()
        .map(|v| {
            let mut b = engine.alloc::<R>(v.len()).unwrap();
            b.copy_from_slice(v);
            b
        })
        .collect();
    let mut outs: Vec<HostBuffer<R>> = spec
        .outputs
        .iter()
        .map(|e| engine.alloc::<R>(n * e.width()).unwrap())
        .collect();
    let ins: Vec<&HostBuffer<R>> = bufs.iter().collect();
    let mut out_refs: Vec<&mut HostBuffer<R>> = outs.iter_mut().collect();
    let run = engine
        .run_buffers(kernel, 0, &ins, &[], &mut out_refs, Status::default())
        .unwrap();
    // The same job through plain slices on the same engine, then compared
    // with the reference by the shared differential check.
    let slices = diff_kernel::<R>(engine, kernel, inputs, n);
    assert_eq!(run.status, slices.status, "{kernel:?} n={n}");
    let mut want: Vec<Vec<R>> = spec
        .outputs
        .iter()
        .map(|e| vec![R::default(); n * e.width()])
        .collect();
    {
        let ins: Vec<&[R]> = inputs.iter().map(|v| v.as_slice()).collect();
        let mut o: Vec<&mut [R]> = want.iter_mut().map(|v| v.as_mut_slice()).collect();
        engine.run(kernel, &ins, &mut o).unwrap();
    }
    for (got, want) in outs.iter().zip(&want) {
        let same = got.iter().zip(want).all(|(a, b)| {
            a.to_f64().to_bits() == b.to_f64().to_bits() || (a.is_nan_r() && b.is_nan_r())
        });
        assert!(
            same,
            "{kernel:?} n={n}: in place differs from the slice run"
        );
    }
    assert_no_validation_messages(engine);
    run
}

trait NanR {
    fn is_nan_r(&self) -> bool;
}
impl<R: Real> NanR for R {
    fn is_nan_r(&self) -> bool {
        self.to_f64().is_nan()
    }
}

fn kernels() -> [Kernel; 5] {
    [
        Kernel::Rotate,
        Kernel::RigidQuat,
        Kernel::QuatToMatrix,
        Kernel::Compose,
        Kernel::RigidMatrix,
    ]
}

#[test]
fn gpu_buffers_are_device_memory_and_equal_the_slice_path() {
    let engine = gpu(EngineConfig::default());
    assert!(engine.alloc::<f32>(10).unwrap().is_device_memory());
    assert!(engine.alloc::<f32>(0).unwrap().is_empty());
    for kernel in kernels() {
        for n in [0usize, 1, 5, 255, 256, 257, 8193] {
            same_as_reference::<f32>(
                &engine,
                kernel,
                &kernel_inputs::<f32>(kernel, n, n as u64),
                n,
            );
            same_as_reference::<f64>(
                &engine,
                kernel,
                &kernel_inputs::<f64>(kernel, n, 7 + n as u64),
                n,
            );
        }
    }
}

/// Lowered limits force many chunks, each binding the caller's buffers at
/// an offset; broadcast inputs are bound whole in every chunk.
#[test]
fn gpu_buffers_in_chunks_at_offsets() {
    let engine = gpu(EngineConfig {
        max_workgroup_count: Some(1),
        ..Default::default()
    });
    for kernel in kernels() {
        let chunk = engine.chunk_elements::<f32>(kernel).unwrap();
        for n in [chunk - 1, chunk, chunk + 1, 3 * chunk + 7] {
            let each = kernel_inputs::<f32>(kernel, n, 3 + n as u64);
            let run = same_as_reference::<f32>(&engine, kernel, &each, n);
            assert_eq!(run.chunks, n.div_ceil(chunk), "{kernel:?} n={n}");
            // Everything but the first input broadcast.
            let one = broadcast_after_first(kernel, &each);
            same_as_reference::<f32>(&engine, kernel, &one, n);
        }
    }
}

/// Buffers of another engine, or of the CPU backend, still work (through
/// the slice path), and the CPU backend's buffers are ordinary memory.
#[test]
fn foreign_and_cpu_buffers_fall_back_to_slices() {
    let a = gpu(EngineConfig::default());
    let b = gpu(EngineConfig::default());
    let cpu = Engine::new(Backend::Cpu).unwrap();
    assert!(!cpu.alloc::<f32>(3).unwrap().is_device_memory());
    let n = 1000;
    let ins = kernel_inputs::<f32>(Kernel::Rotate, n, 1);
    let mut p = b.alloc::<f32>(3 * n).unwrap();
    p.copy_from_slice(&ins[0]);
    let mut q = cpu.alloc::<f32>(4 * n).unwrap();
    q.copy_from_slice(&ins[1]);
    let mut out = a.alloc::<f32>(3 * n).unwrap();
    let run = a
        .run_buffers(
            Kernel::Rotate,
            0,
            &[&p, &q],
            &[],
            &mut [&mut out],
            Status::default(),
        )
        .unwrap();
    let mut want = vec![0.0f32; 3 * n];
    let r = a
        .run(Kernel::Rotate, &[&ins[0], &ins[1]], &mut [&mut want])
        .unwrap();
    assert_eq!(run.status, r.status);
    let same = out
        .iter()
        .zip(&want)
        .all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
    assert!(same, "foreign buffers: output differs from the slice run");
    // A length error is the same typed error as for slices.
    let mut short = a.alloc::<f32>(3 * n - 3).unwrap();
    let e = a
        .run_buffers(
            Kernel::Rotate,
            0,
            &[&p, &q],
            &[],
            &mut [&mut short],
            Status::default(),
        )
        .unwrap_err();
    assert!(matches!(e, orient::Error::OutputLength { .. }), "{e}");
    assert_no_validation_messages(&a);
}

/// A kernel with tables (keyframe sampling) on engine buffers, in many
/// chunks: the tables are bound whole in every chunk, and the result is
/// the slice path's bit for bit and the reference's within tolerance.
#[test]
fn gpu_buffers_with_tables_in_chunks() {
    // Bindings of at most 4096 bytes: 256 quaternions per chunk.
    let engine = gpu(EngineConfig {
        max_storage_buffer_range: Some(4096),
        ..Default::default()
    });
    // Three tracks of 5, 1 and 9 keys (unevenly spaced times); 700, 0 and
    // 1301 samples, some outside their track's times.
    let key_offsets = [0u32, 5, 6, 15];
    let sample_offsets = [0u32, 700, 700, 2001];
    let n = 2001;
    let times: Vec<f32> = (0..15)
        .map(|k| {
            [
                0.0, 0.5, 2.0, 2.25, 4.0, 1.0, -1.0, 0.0, 0.1, 0.2, 1.0, 3.0, 3.5, 7.0, 8.0,
            ][k]
        })
        .collect();
    let mut keys = Vec::new();
    for k in 0..15 {
        let (s, c) = (0.3 * k as f32).sin_cos();
        keys.extend([0.6 * s, 0.0, 0.8 * s, c]);
    }
    let at: Vec<f32> = (0..n)
        .map(|i| ((i * 7919) % 1000) as f32 / 100.0 - 1.5)
        .collect();
    let tables = [
        orient::kernel::Table::Real(&times),
        orient::kernel::Table::Real(&keys),
        orient::kernel::Table::Index(&key_offsets),
        orient::kernel::Table::Index(&sample_offsets),
    ];
    let kernel = Kernel::Sample;
    let flags = orient::interp::SampleMethod::Slerp.flags();
    let mut at_buf = engine.alloc::<f32>(n).unwrap();
    at_buf.copy_from_slice(&at);
    let mut out = engine.alloc::<f32>(4 * n).unwrap();
    let run = engine
        .run_buffers(
            kernel,
            flags,
            &[&at_buf],
            &tables,
            &mut [&mut out],
            Status::default(),
        )
        .unwrap();
    assert!(run.chunks > 2, "{} chunks", run.chunks);
    let mut want = vec![0.0f32; 4 * n];
    let slices = engine
        .run_tables(kernel, flags, &[&at], &tables, &mut [&mut want])
        .unwrap();
    assert_eq!(run.status, slices.status);
    assert!(out
        .iter()
        .zip(&want)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    let mut refd = vec![0.0f32; 4 * n];
    let r = reference()
        .run_tables(kernel, flags, &[&at], &tables, &mut [&mut refd])
        .unwrap();
    assert_eq!(run.status, r.status);
    let tol = tolerance::<f32>(kernel);
    for i in 0..n {
        for c in 0..4 {
            let (g, w) = (out[4 * i + c], refd[4 * i + c]);
            assert!((g - w).abs() as f64 <= tol, "sample {i}: {g} vs {w}");
        }
    }
    assert_no_validation_messages(&engine);
}

/// The status of a GPU `run_buffers` call is the engine's device memory,
/// written in place; passed back, the next call writes into the same words
/// when they are enough (else into fresh ones), and the words always equal
/// the slice path's. Another engine's or backend's call takes it as
/// ordinary reuse.
#[test]
fn gpu_buffers_status_is_device_memory_and_reused() {
    let a = gpu(EngineConfig::default());
    let b = gpu(EngineConfig::default());
    let run = |engine: &Engine, n: usize, seed: u64, reuse: Status| {
        let ins = kernel_inputs::<f32>(Kernel::Rotate, n, seed);
        let mut p = engine.alloc::<f32>(3 * n).unwrap();
        p.copy_from_slice(&ins[0]);
        let mut q = engine.alloc::<f32>(4 * n).unwrap();
        q.copy_from_slice(&ins[1]);
        let mut out = engine.alloc::<f32>(3 * n).unwrap();
        let info = engine
            .run_buffers(Kernel::Rotate, 0, &[&p, &q], &[], &mut [&mut out], reuse)
            .unwrap();
        let mut want = vec![0.0f32; 3 * n];
        let slices = engine
            .run(Kernel::Rotate, &[&ins[0], &ins[1]], &mut [&mut want])
            .unwrap();
        assert_eq!(info.status, slices.status, "n={n} seed={seed}");
        assert_eq!(info.status.len(), n);
        info.status
    };
    let first = run(&a, 1000, 1, Status::default());
    assert!(first.is_device_memory());
    // Hard cases are among the inputs, so some words are set.
    assert!(first.union() != 0, "{:?}", first.union());
    let ptr = first.bits().as_ptr();
    let again = run(&a, 1000, 2, first);
    assert!(again.is_device_memory());
    assert_eq!(again.bits().as_ptr(), ptr, "the same words are reused");
    let fewer = run(&a, 500, 3, again);
    assert_eq!(fewer.bits().as_ptr(), ptr, "a shorter call reuses them too");
    let more = run(&a, 5000, 4, fewer);
    assert!(more.is_device_memory());
    // Another engine allocates its own; the slice path and the CPU give
    // ordinary memory back.
    let other = run(&b, 1000, 5, more.clone());
    assert!(other.is_device_memory());
    assert_ne!(other.bits().as_ptr(), more.bits().as_ptr());
    let ins = kernel_inputs::<f32>(Kernel::Rotate, 300, 6);
    let mut out = vec![0.0f32; 900];
    let refs: Vec<&[f32]> = ins.iter().map(|v| v.as_slice()).collect();
    let sliced = a
        .run_reusing(Kernel::Rotate, 0, &refs, &[], &mut [&mut out], more)
        .unwrap();
    assert!(!sliced.status.is_device_memory());
    let want = reference()
        .run(Kernel::Rotate, &refs, &mut [&mut out])
        .unwrap();
    assert_eq!(sliced.status, want.status);
    // Device words are writable and copy out as they are.
    let mut s = run(&a, 10, 7, Status::default());
    s.bits_mut()[3] |= orient::status::DEGENERATE;
    let copy = s.clone();
    assert!(!copy.is_device_memory());
    assert_eq!(copy, s);
    assert_eq!(s.into_vec(), copy.bits());
    assert_no_validation_messages(&a);
    assert_no_validation_messages(&b);
}

/// A buffer whose bytes do not fit the address space is an out-of-memory
/// error on every backend, never a smaller buffer or a panic: (2^61 - 1)
/// f64 is 2^64 - 8 bytes, which padding to a whole line would wrap to 0.
#[test]
fn buffers_too_large_for_memory_are_errors() {
    let engines = [
        gpu(EngineConfig::default()),
        Engine::new(Backend::Cpu).unwrap(),
        Engine::new(Backend::Reference).unwrap(),
    ];
    for engine in &engines {
        for r in [
            engine.alloc::<f64>((1 << 61) - 1).map(|b| b.len()),
            engine.alloc::<f64>(1 << 61).map(|b| b.len()),
        ] {
            assert!(
                matches!(r, Err(orient::Error::OutOfMemory(_))),
                "{:?}: {r:?}",
                engine.backend()
            );
        }
        let r = engine.alloc::<f32>(usize::MAX).map(|b| b.len());
        assert!(
            matches!(r, Err(orient::Error::OutOfMemory(_))),
            "{:?}: {r:?}",
            engine.backend()
        );
        assert_eq!(engine.alloc::<f32>(5).unwrap().len(), 5);
    }
}

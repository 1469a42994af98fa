//! Criterion benchmarks of every kernel on every backend, f32, seeded
//! inputs, `Throughput::Elements`. Engines are built once per binary (the
//! GPU's first dispatch, which compiles the kernel, happens in warm-up).
//!
//! `cargo bench --bench kernels -- rotate` runs one kernel's group.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use orient::{Backend, Engine, Kernel};

const N: usize = 1 << 20;

fn seeded(n: usize, width: usize, seed: u64) -> Vec<f32> {
    let mut s = seed;
    (0..n * width)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        })
        .collect()
}

fn kernels(c: &mut Criterion) {
    let mut engines = vec![
        ("cpu", Engine::new(Backend::Cpu).expect("cpu engine")),
        (
            "reference",
            Engine::new(Backend::Reference).expect("reference engine"),
        ),
    ];
    match Engine::new(Backend::Gpu) {
        Ok(e) => engines.insert(0, ("gpu", e)),
        Err(e) => eprintln!("no GPU backend ({e}); benchmarking the CPU only"),
    }
    for &kernel in Kernel::ALL {
        let spec = kernel.spec();
        let inputs: Vec<Vec<f32>> = spec
            .inputs
            .iter()
            .enumerate()
            .map(|(k, e)| seeded(N, e.width(), k as u64 + 1))
            .collect();
        let ins: Vec<&[f32]> = inputs.iter().map(|v| v.as_slice()).collect();
        let mut outputs: Vec<Vec<f32>> = spec
            .outputs
            .iter()
            .map(|e| vec![0.0; N * e.width()])
            .collect();
        let mut group = c.benchmark_group(spec.name);
        group.throughput(Throughput::Elements(N as u64));
        group.sample_size(10);
        for (name, engine) in &engines {
            // Status words reused from call to call, as the outputs are.
            let mut status = orient::Status::default();
            group.bench_function(BenchmarkId::new(*name, N), |b| {
                b.iter(|| {
                    let mut outs: Vec<&mut [f32]> =
                        outputs.iter_mut().map(|v| v.as_mut_slice()).collect();
                    let reuse = std::mem::take(&mut status);
                    let info = engine
                        .run_reusing(kernel, 0, &ins, &[], &mut outs, reuse)
                        .expect("run");
                    status = info.status;
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, kernels);
criterion_main!(benches);

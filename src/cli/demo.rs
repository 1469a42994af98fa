//! `orient demo [--n N]`: every kernel on the GPU (or, without one, the
//! multi-threaded CPU) and on the glam reference, on N seeded random
//! elements, with the max difference and the throughput of each.

use std::time::{Duration, Instant};

use super::rng::Rng;
use super::{Args, Failure};
use orient::kernel::Elem;
use orient::{Backend, Engine, Kernel, Real};

/// Seeded inputs for one element layout (quaternions uniform over SO(3),
/// matrices from them, points and scalars uniform in [-1, 1)).
pub fn inputs<R: Real>(
    elem: Elem,
    n: usize,
    rng: &mut Rng,
    reference: &Engine,
) -> Result<Vec<R>, Failure> {
    let mut v = super::io::reserved(n.saturating_mul(elem.width()), "the inputs")?;
    match elem {
        Elem::Real | Elem::Vec3 => {
            for _ in 0..n * elem.width() {
                v.push(R::from_f64(rng.unit() * 2.0 - 1.0));
            }
        }
        Elem::Quat => {
            for _ in 0..n {
                v.extend(rng.quat().map(R::from_f64));
            }
        }
        Elem::Mat3 => {
            let q: Vec<R> = inputs(Elem::Quat, n, rng, reference)?;
            v.resize(n * 9, R::default());
            reference.run(Kernel::QuatToMatrix, &[&q], &mut [&mut v])?;
        }
    }
    Ok(v)
}

fn median(mut t: Vec<Duration>) -> Duration {
    t.sort();
    t[t.len() / 2]
}

fn rate(n: usize, t: Option<Duration>) -> String {
    match t {
        Some(t) if t > Duration::ZERO => format!("{:.1}", n as f64 / t.as_secs_f64() / 1e6),
        _ => "-".into(),
    }
}

fn row<R: Real>(
    kernel: Kernel,
    n: usize,
    engine: &Engine,
    reference: &Engine,
) -> Result<(), Failure> {
    let spec = kernel.spec();
    let mut rng = Rng::new(0x000D_1E57 ^ n as u64);
    let ins: Vec<Vec<R>> = spec
        .inputs
        .iter()
        .map(|&e| inputs::<R>(e, n, &mut rng, reference))
        .collect::<Result<_, _>>()?;
    let in_refs: Vec<&[R]> = ins.iter().map(|v| v.as_slice()).collect();
    let outputs = || -> Result<Vec<Vec<R>>, Failure> {
        spec.outputs
            .iter()
            .map(|e| super::io::zeroed(n.saturating_mul(e.width()), "the outputs"))
            .collect()
    };
    let mut gpu_out = outputs()?;
    let mut ref_out = outputs()?;
    // Warm up: the first dispatch compiles the kernel (lavapipe JIT).
    {
        let mut outs: Vec<&mut [R]> = gpu_out.iter_mut().map(|v| v.as_mut_slice()).collect();
        engine.run(kernel, &in_refs, &mut outs)?;
    }
    let mut walls = Vec::new();
    let mut kernels = Vec::new();
    for _ in 0..3 {
        let mut outs: Vec<&mut [R]> = gpu_out.iter_mut().map(|v| v.as_mut_slice()).collect();
        let t = Instant::now();
        let info = engine.run(kernel, &in_refs, &mut outs)?;
        walls.push(t.elapsed());
        if let Some(k) = info.kernel_time {
            kernels.push(k);
        }
    }
    let t = Instant::now();
    {
        let mut outs: Vec<&mut [R]> = ref_out.iter_mut().map(|v| v.as_mut_slice()).collect();
        reference.run(kernel, &in_refs, &mut outs)?;
    }
    let ref_time = t.elapsed();
    let max_err = gpu_out
        .iter()
        .zip(&ref_out)
        .flat_map(|(a, b)| a.iter().zip(b))
        .map(|(a, b)| (a.to_f64() - b.to_f64()).abs())
        .fold(0.0, f64::max);
    let wall = median(walls);
    let kern = (!kernels.is_empty()).then(|| median(kernels));
    let speedup = match kern {
        Some(k) if k > Duration::ZERO => {
            format!("{:.2}x", ref_time.as_secs_f64() / k.as_secs_f64())
        }
        _ => format!("{:.2}x", ref_time.as_secs_f64() / wall.as_secs_f64()),
    };
    println!(
        "{:<16} {:<4} {:>11.2e} {:>12} {:>12} {:>12} {:>9}",
        spec.name,
        R::NAME,
        max_err,
        rate(n, kern),
        rate(n, Some(wall)),
        rate(n, Some(ref_time)),
        speedup
    );
    Ok(())
}

/// `orient demo --help`, with every kernel's name.
pub fn help() -> String {
    let names: Vec<&str> = Kernel::ALL.iter().map(|k| k.spec().name).collect();
    format!(
        "\
orient demo: every kernel (or those named) on the GPU (the CPU backend where
there is none) and on the glam reference, on N seeded random elements: the
largest difference and the throughputs (medians of 3 after a warm-up)

usage: orient demo [--n N] [--kernels K,...]
  --n N          elements per kernel (default 4194304; 1000, 1e6, 2^22)
  --kernels K    kernel names, comma-separated (default: every kernel)
example: orient demo --n 1e6 --kernels rotate,interpolate

kernels:
{}
",
        super::name_list(&names)
    )
}

pub fn run(mut args: Args) -> Result<(), Failure> {
    let n = match args.value("--n")? {
        None => 4_194_304,
        Some(s) => super::count("--n", &s)?,
    };
    let only: Option<Vec<String>> = args
        .value("--kernels")?
        .map(|s| s.split(',').map(|k| k.trim().to_string()).collect());
    if let Some(names) = &only {
        for name in names {
            if !Kernel::ALL.iter().any(|k| k.spec().name == name) {
                return Err(Failure::usage(format!(
                    "--kernels: no kernel named {name:?}"
                )));
            }
        }
    }
    args.finish()?;
    let engine = match Engine::new(Backend::Gpu) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("orient: no GPU backend ({e}); comparing the CPU backend instead");
            Engine::new(Backend::Cpu)?
        }
    };
    let reference = Engine::new(Backend::Reference)?;
    let device = engine.device().map_or_else(
        || "CPU (all cores)".to_string(),
        |d| format!("{} [{}]", d.name, d.driver),
    );
    println!("orient demo: {n} random elements per kernel, seeded");
    println!(
        "backend: {} on {device}; reference: glam, one thread",
        engine.backend().name()
    );
    println!("throughput in million elements per second (medians of 3 after a warm-up)");
    println!(
        "{:<16} {:<4} {:>11} {:>12} {:>12} {:>12} {:>9}",
        "kernel", "prec", "max |diff|", "kernel M/s", "call M/s", "ref M/s", "vs ref"
    );
    let f64_ok = engine.device().is_none_or(|d| d.shader_f64);
    for &kernel in Kernel::ALL {
        if only
            .as_ref()
            .is_some_and(|o| !o.iter().any(|n| n == kernel.spec().name))
        {
            continue;
        }
        row::<f32>(kernel, n, &engine, &reference)?;
        if f64_ok {
            row::<f64>(kernel, n, &engine, &reference)?;
        }
    }
    println!("kernel M/s: GPU timestamps; call M/s: the whole call from caller slices and back;");
    println!("vs ref: reference time over kernel time (or call time without timestamps)");
    Ok(())
}

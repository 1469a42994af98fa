//! Keyframe sampling against plain interpolation, per backend, in one
//! run: 16 M samples over 10,000 tracks of 32 keys, against 16 M
//! independent interpolations by the same method (slerp for squad, which
//! `interpolate` does not have); whole calls on caller slices, medians of
//! 3 after a warm-up.
//!
//! ```text
//! cargo run --release --example sampling_speed [slerp|nlerp|squad]
//! ```

use orient::interp::{Method, Ortho, SampleMethod, Tracks};
use orient::{Backend, Engine, Kernel};
use std::time::Instant;

fn median(mut f: impl FnMut()) -> f64 {
    f();
    let mut ts: Vec<f64> = (0..3)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .collect();
    ts.sort_by(f64::total_cmp);
    ts[1]
}

fn main() -> orient::Result<()> {
    let (tracks, keys_per, per_track) = (10_000usize, 32usize, 1_600usize);
    let n = tracks * per_track;
    let times: Vec<f32> = (0..tracks * keys_per)
        .map(|i| (i % keys_per) as f32)
        .collect();
    let keys: Vec<[f32; 4]> = (0..tracks * keys_per)
        .map(|i| {
            let (s, c) = (i as f32 * 0.185).sin_cos();
            [0.0, 0.0, s, c]
        })
        .collect();
    let tr = Tracks::equal(&times, &keys, tracks)?;
    let span = (keys_per - 1) as f32 / per_track as f32;
    let at: Vec<f32> = (0..n).map(|i| (i % per_track) as f32 * span).collect();
    let offsets: Vec<usize> = (0..=tracks).map(|t| t * per_track).collect();
    let a: Vec<f32> = keys.iter().cycle().take(n).flatten().copied().collect();
    let b: Vec<f32> = keys
        .iter()
        .cycle()
        .skip(1)
        .take(n)
        .flatten()
        .copied()
        .collect();
    let t: Vec<f32> = (0..n).map(|i| (i % 97) as f32 / 96.0).collect();
    let name = std::env::args().nth(1).unwrap_or_else(|| "slerp".into());
    let Some(method) = SampleMethod::parse(&name) else {
        eprintln!("sampling_speed: unknown method {name:?} (slerp, nlerp or squad)");
        std::process::exit(2);
    };
    // Squad has no two-ended form: compare it with slerp.
    let pair = if method == SampleMethod::Squad {
        "slerp"
    } else {
        name.as_str()
    };
    let pair_flags = Method::parse(pair, Ortho::default())
        .expect("slerp and nlerp are interpolate methods")
        .flags();
    let mut out = vec![[0.0f32; 4]; n];
    let mut flat = vec![0.0f32; 4 * n];
    println!(
        "{n} samples by {name} over {tracks} tracks of {keys_per} keys vs {n} {pair}s (f32, whole calls)"
    );
    for backend in [Backend::Gpu, Backend::Cpu, Backend::Reference] {
        let Ok(e) = Engine::new(backend) else {
            println!("{backend:?}: not available");
            continue;
        };
        let ts = median(|| {
            e.sample(&tr, method, &at, &offsets, &mut out)
                .expect("sample");
        });
        let tl = median(|| {
            e.run_with(
                Kernel::Interpolate,
                pair_flags,
                &[&a, &b, &t],
                &mut [&mut flat],
            )
            .expect("interpolate");
        });
        println!(
            "{backend:?}: sampling {:.1} M/s, {pair} {:.1} M/s, ratio {:.2}",
            n as f64 / ts / 1e6,
            n as f64 / tl / 1e6,
            tl / ts
        );
    }
    Ok(())
}

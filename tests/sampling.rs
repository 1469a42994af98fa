//! Keyframe sampling: tracks with 1 and 2 keys, samples exactly on keys,
//! before the first and after the last (bit 512), non-increasing times
//! (an error naming track and key; bit 256), sign alignment along a track,
//! slerp sampling = interpolate on the segment, squad through its keys,
//! GPU = CPU for every method over unequal tracks and across chunks, the
//! CPU backend's lane loops = the reference twin (on random tracks and on
//! the hard keys), the table limits, and 1,000,000 samples over 10,000
//! tracks in one call.

mod common;

use orient::interp::{Method, SampleMethod, Tracks};
use orient::status::{KEYS_NOT_INCREASING, NONFINITE, OUT_OF_RANGE};
use orient::{Backend, EngineConfig, Real};
use orient::{Engine, Error};

/// The reference, the CPU backend (its lane loops), and the GPU
/// when built with it.
#[allow(unused_mut)]
fn engines() -> Vec<Engine> {
    let mut e = vec![common::reference(), Engine::new(Backend::Cpu).unwrap()];
    #[cfg(feature = "gpu")]
    e.push(common::gpu(Default::default()));
    e
}

const METHODS: [SampleMethod; 3] = [
    SampleMethod::Slerp,
    SampleMethod::Nlerp,
    SampleMethod::Squad,
];

fn aa(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let (s, c) = (angle / 2.0).sin_cos();
    [axis[0] / n * s, axis[1] / n * s, axis[2] / n * s, c]
}

fn dot(a: [f64; 4], b: [f64; 4]) -> f64 {
    a.iter().zip(&b).map(|(x, y)| x * y).sum()
}

fn one_track(
    engine: &Engine,
    times: &[f64],
    keys: &[[f64; 4]],
    at: &[f64],
    m: SampleMethod,
) -> (Vec<[f64; 4]>, Vec<u32>) {
    let tracks = Tracks::new(times, keys, &[0, keys.len()]).unwrap();
    let mut out = vec![[0.0; 4]; at.len()];
    let st = engine
        .sample(&tracks, m, at, &[0, at.len()], &mut out)
        .unwrap();
    (out, st.into_vec())
}

#[test]
fn one_and_two_keys_on_keys_and_outside() {
    for engine in engines() {
        let q = aa([1.0, 1.0, 0.0], 0.8);
        for m in METHODS {
            let (out, st) = one_track(&engine, &[2.0], &[q], &[1.0, 2.0, 3.0], m);
            assert_eq!(st, vec![OUT_OF_RANGE, 0, OUT_OF_RANGE], "{m:?}");
            assert!(out.iter().all(|o| *o == q), "{m:?} {out:?}");
            let r = aa([0.0, 0.0, 1.0], 2.0);
            let (out, st) = one_track(
                &engine,
                &[0.0, 1.0],
                &[q, r],
                &[-1.0, 0.0, 0.5, 1.0, 7.0],
                m,
            );
            assert_eq!(st, vec![OUT_OF_RANGE, 0, 0, 0, OUT_OF_RANGE], "{m:?}");
            assert_eq!(out[0], q);
            assert_eq!(out[1], q);
            assert_eq!(out[3], r);
            assert_eq!(out[4], r);
        }
        common::assert_no_validation_messages(&engine);
    }
}

#[test]
fn samples_on_every_key_give_the_key() {
    let keys: Vec<[f64; 4]> = (0..6)
        .map(|k| aa([1.0, k as f64, 2.0], 0.5 * k as f64))
        .collect();
    let times = [0.0, 0.5, 1.5, 2.0, 4.0, 4.5];
    for m in METHODS {
        let (out, st) = one_track(&common::reference(), &times, &keys, &times, m);
        assert!(st.iter().all(|&s| s == 0));
        for (o, k) in out.iter().zip(&keys) {
            assert!(dot(*o, *k).abs() > 1.0 - 1e-15, "{m:?}: {o:?} vs {k:?}");
        }
    }
}

#[test]
fn keys_are_sign_aligned_and_slerp_sampling_is_interpolate_on_the_segment() {
    let reference = common::reference();
    let a = aa([0.0, 1.0, 0.0], 0.3);
    let b = aa([1.0, 0.0, 0.0], 1.9).map(|c| -c); // opposite hemisphere
    let c = aa([0.0, 0.0, 1.0], -2.5);
    let keys = [a, b, c];
    let tracks = Tracks::new(&[0.0, 1.0, 3.0], &keys, &[0, 3]).unwrap();
    let k = tracks.keys();
    assert!(dot([k[0], k[1], k[2], k[3]], [k[4], k[5], k[6], k[7]]) >= 0.0);
    assert!(dot([k[4], k[5], k[6], k[7]], [k[8], k[9], k[10], k[11]]) >= 0.0);
    let at = [0.25, 0.75, 1.5, 2.9];
    let (out, _) = one_track(
        &reference,
        &[0.0, 1.0, 3.0],
        &keys,
        &at,
        SampleMethod::Slerp,
    );
    let seg = |i: usize| -> [f64; 4] { [k[4 * i], k[4 * i + 1], k[4 * i + 2], k[4 * i + 3]] };
    for (s, o) in at.iter().zip(&out) {
        let (j, h) = if *s < 1.0 {
            (0, *s)
        } else {
            (1, (s - 1.0) / 2.0)
        };
        let mut want = [[0.0; 4]];
        reference
            .interpolate(&[seg(j)], &[seg(j + 1)], &[h], Method::Slerp, &mut want)
            .unwrap();
        assert!(
            (0..4).all(|c| (o[c] - want[0][c]).abs() < 1e-15),
            "{o:?} vs {want:?}"
        );
    }
    // Continuous signs: consecutive samples in one hemisphere.
    let at: Vec<f64> = (0..=300).map(|i| i as f64 * 0.01).collect();
    for m in METHODS {
        let (out, _) = one_track(&reference, &[0.0, 1.0, 3.0], &keys, &at, m);
        assert!(out.windows(2).all(|w| dot(w[0], w[1]) > 0.9), "{m:?}");
    }
}

#[test]
fn non_increasing_times_name_track_and_key() {
    let q = [0.0, 0.0, 0.0, 1.0];
    let tracks = Tracks::new(&[0.0, 1.0, 2.0, 0.0, 1.0, 1.0], &[q; 6], &[0, 3, 6]).unwrap();
    match tracks.check() {
        Err(Error::KeysNotIncreasing { track: 1, key: 2 }) => {}
        other => panic!("{other:?}"),
    }
    for engine in engines() {
        let mut out = vec![[0.0f64; 4]; 4];
        let st = engine
            .sample(
                &tracks,
                SampleMethod::Slerp,
                &[0.5, 1.5, 0.5, 0.7],
                &[0, 2, 4],
                &mut out,
            )
            .unwrap();
        assert_eq!(st.bits()[..2], [0, 0]);
        assert!(st.bits()[2..].iter().all(|b| b & KEYS_NOT_INCREASING != 0));
        assert!(out[2][0].is_nan() && out[3][3].is_nan());
    }
    assert!(
        Tracks::new(&[0.0], &[q], &[0, 0, 1]).is_err(),
        "empty track"
    );
    assert!(
        Tracks::new(&[0.0, 1.0], &[q], &[0, 1]).is_err(),
        "length mismatch"
    );
}

#[test]
fn squad_passes_through_its_keys_and_is_smooth_at_them() {
    let keys: Vec<[f64; 4]> = (0..5)
        .map(|k| aa([1.0, (k as f64).sin(), 0.5], 0.6 * k as f64))
        .collect();
    let times = [0.0, 1.0, 2.0, 3.0, 4.0];
    let eps = 1e-5;
    let at = [1.0 - eps, 1.0, 1.0 + eps, 2.0 - eps, 2.0, 2.0 + eps];
    let (out, _) = one_track(
        &common::reference(),
        &times,
        &keys,
        &at,
        SampleMethod::Squad,
    );
    for c in [0, 3] {
        // Equal one-sided derivatives at the key (C1).
        let d1: Vec<f64> = (0..4).map(|i| (out[c + 1][i] - out[c][i]) / eps).collect();
        let d2: Vec<f64> = (0..4)
            .map(|i| (out[c + 2][i] - out[c + 1][i]) / eps)
            .collect();
        assert!(
            (0..4).all(|i| (d1[i] - d2[i]).abs() < 1e-3),
            "{d1:?} vs {d2:?}"
        );
    }
}

/// Unequal tracks (1, 2, 3 and 40 keys, one with no samples), times in and
/// out of range and on keys, non-unit keys.
fn random_tracks<R: Real>(seed: u64) -> (Tracks<R>, Vec<R>, Vec<usize>) {
    let lens = [1usize, 2, 40, 3, 17, 1, 9];
    let per_track = [5usize, 9, 300, 0, 77, 3, 50];
    let mut times = Vec::new();
    let mut keys = Vec::new();
    let mut offsets = vec![0];
    let mut at = Vec::new();
    let mut at_offsets = vec![0];
    let mut x = seed as f64;
    let mut rnd = || {
        x = (x * 16807.0 + 0.5) % 2147483647.0;
        x / 2147483647.0
    };
    for (&k, &m) in lens.iter().zip(&per_track) {
        let mut t = rnd() * 3.0 - 1.0;
        for _ in 0..k {
            times.push(R::from_f64(t));
            t += 0.05 + rnd();
            let q = [rnd() - 0.5, rnd() - 0.5, rnd() - 0.5, rnd() - 0.5];
            keys.push(q.map(|c| R::from_f64(c * (0.9 + 0.2 * rnd()))));
        }
        offsets.push(keys.len());
        let (t0, t1) = (times[offsets[offsets.len() - 2]].to_f64(), t);
        for i in 0..m {
            let s = if i % 7 == 0 {
                times[offsets[offsets.len() - 2] + (i / 7) % k].to_f64()
            } else {
                t0 - 0.5 + rnd() * (t1 - t0 + 1.0)
            };
            at.push(R::from_f64(s));
        }
        at_offsets.push(at.len());
    }
    (
        Tracks::new(&times, &keys, &offsets).unwrap(),
        at,
        at_offsets,
    )
}

/// The CPU backend (slerp, nlerp and squad by its lane loops)
/// against the reference twin at 1, 2 and 3 threads: identical status
/// bits, values within `tol`, and the same bits at every thread count, on
/// the unequal tracks of [`random_tracks`] (444 samples: blocks of 8, their
/// tails, ranges that start mid-block) with NaN and infinite times mixed
/// in; then the low-level call with non-increasing key times and with
/// malformed offsets (flagged alike).
fn cpu_vs_reference<R: Real>(tol: f64) {
    let reference = common::reference();
    let (tracks, mut at, at_offsets) = random_tracks::<R>(7);
    for (i, s) in at.iter_mut().enumerate().skip(3).step_by(37) {
        *s = R::from_f64([f64::NAN, f64::INFINITY, f64::NEG_INFINITY][i % 3]);
    }
    let bits = |v: &[R]| -> Vec<u64> { v.iter().map(|x| x.to_f64().to_bits()).collect() };
    let close = |g: R, w: R, tol: f64| {
        let (g, w) = (g.to_f64(), w.to_f64());
        (g.is_nan() && w.is_nan()) || (g - w).abs() <= tol
    };
    for m in METHODS {
        let mut want = vec![[R::default(); 4]; at.len()];
        let sr = reference
            .sample(&tracks, m, &at, &at_offsets, &mut want)
            .unwrap();
        assert!(sr.bits().iter().any(|&b| b & NONFINITE != 0));
        let mut want_m = vec![[R::default(); 9]; at.len()];
        let srm = reference
            .sample_matrix(&tracks, m, &at, &at_offsets, &mut want_m)
            .unwrap();
        assert_eq!(srm.bits(), sr.bits());
        let mut first: Option<(Vec<u64>, Vec<u64>)> = None;
        for threads in [1, 2, 3] {
            let cpu = Engine::with_config(
                Backend::Cpu,
                EngineConfig {
                    threads: Some(threads),
                    ..Default::default()
                },
            )
            .unwrap();
            let mut got = vec![[R::default(); 4]; at.len()];
            let sc = cpu.sample(&tracks, m, &at, &at_offsets, &mut got).unwrap();
            assert_eq!(sc.bits(), sr.bits(), "{m:?} {} threads {threads}", R::NAME);
            let mut got_m = vec![[R::default(); 9]; at.len()];
            let scm = cpu
                .sample_matrix(&tracks, m, &at, &at_offsets, &mut got_m)
                .unwrap();
            assert_eq!(scm.bits(), sr.bits(), "{m:?} {} matrices", R::NAME);
            for i in 0..at.len() {
                let ok = (0..4).all(|c| close(got[i][c], want[i][c], tol));
                assert!(
                    ok,
                    "{m:?} {} sample {i}: {:?} vs {:?}",
                    R::NAME,
                    got[i],
                    want[i]
                );
                let ok = (0..9).all(|c| close(got_m[i][c], want_m[i][c], 2.0 * tol));
                assert!(
                    ok,
                    "{m:?} {} matrix {i}: {:?} vs {:?}",
                    R::NAME,
                    got_m[i],
                    want_m[i]
                );
            }
            let these = (bits(got.as_flattened()), bits(got_m.as_flattened()));
            if m == SampleMethod::Squad {
                // The CPU's squad lanes keep a span's control points, and
                // otherwise run the twin's own functions: its very bits.
                let want_bits = (bits(want.as_flattened()), bits(want_m.as_flattened()));
                assert!(these == want_bits, "squad {}: not the twin's bits", R::NAME);
            }
            match &first {
                None => first = Some(these),
                Some(f) => assert!(f == &these, "{m:?} {}: threads change the result", R::NAME),
            }
        }
        // Key times that are not increasing (a NaN one), and offsets that
        // hold no track, through the low-level call (Tracks refuses both).
        let times: Vec<R> = [0.0, f64::NAN, 2.0, 3.0].map(R::from_f64).to_vec();
        let keys: Vec<R> = tracks.keys()[..16].to_vec();
        let s: Vec<R> = [0.5, 1.0, 1.5, 1.0, 0.25, 2.0, 1.7, 0.9, 1.2]
            .map(R::from_f64)
            .to_vec();
        for offsets in [[0u32, 4], [0, 0]] {
            let tables = [
                orient::kernel::Table::Real(&times),
                orient::kernel::Table::Real(&keys),
                orient::kernel::Table::Index(&offsets),
                orient::kernel::Table::Index(&[0, s.len() as u32]),
            ];
            let run = |e: &Engine| {
                let mut o = vec![R::default(); 4 * s.len()];
                let info = e
                    .run_tables(
                        orient::Kernel::Sample,
                        m.flags(),
                        &[&s],
                        &tables,
                        &mut [&mut o],
                    )
                    .unwrap();
                (o, info.status.into_vec())
            };
            let (o_ref, st_ref) = run(&reference);
            let (o_cpu, st_cpu) = run(&Engine::new(Backend::Cpu).unwrap());
            assert!(st_ref.iter().any(|&b| b & KEYS_NOT_INCREASING != 0));
            assert_eq!(st_cpu, st_ref, "{m:?} {} offsets {offsets:?}", R::NAME);
            for (g, w) in o_cpu.iter().zip(&o_ref) {
                let (g, w) = (g.to_f64(), w.to_f64());
                assert!(
                    (g.is_nan() && w.is_nan()) || (g - w).abs() <= tol,
                    "{m:?}: {g} vs {w}"
                );
            }
        }
    }
}

#[test]
fn cpu_vs_reference_every_method() {
    cpu_vs_reference::<f32>(2e-6);
    cpu_vs_reference::<f64>(1e-12);
}

#[cfg(feature = "gpu")]
fn gpu_vs_reference<R: Real>(config: EngineConfig, tol: f64) -> usize {
    let gpu = common::gpu(config);
    let reference = common::reference();
    let (tracks, at, at_offsets) = random_tracks::<R>(5);
    let mut chunks = 0;
    for m in METHODS {
        let mut g = vec![[R::default(); 4]; at.len()];
        let mut r = g.clone();
        let sg = gpu.sample(&tracks, m, &at, &at_offsets, &mut g).unwrap();
        let sr = reference
            .sample(&tracks, m, &at, &at_offsets, &mut r)
            .unwrap();
        let mut gm = vec![[R::default(); 9]; at.len()];
        let mut rm = gm.clone();
        let smg = gpu
            .sample_matrix(&tracks, m, &at, &at_offsets, &mut gm)
            .unwrap();
        reference
            .sample_matrix(&tracks, m, &at, &at_offsets, &mut rm)
            .unwrap();
        common::assert_no_validation_messages(&gpu);
        assert_eq!(sg.bits(), sr.bits(), "{m:?} {}", R::NAME);
        assert_eq!(smg.bits(), sr.bits(), "{m:?} {}", R::NAME);
        assert!(sr.bits().iter().any(|&b| b & OUT_OF_RANGE != 0));
        for i in 0..at.len() {
            let e = (0..4).fold(0.0f64, |e, c| {
                e.max((g[i][c].to_f64() - r[i][c].to_f64()).abs())
            });
            assert!(
                e <= tol,
                "{m:?} {} sample {i}: {:?} vs {:?}",
                R::NAME,
                g[i],
                r[i]
            );
            let e = (0..9).fold(0.0f64, |e, c| {
                e.max((gm[i][c].to_f64() - rm[i][c].to_f64()).abs())
            });
            assert!(
                e <= 2.0 * tol,
                "{m:?} {} matrix {i}: {:?} vs {:?}",
                R::NAME,
                gm[i],
                rm[i]
            );
        }
        // The matrix output is the quaternion output's matrix.
        let mut m2 = vec![[R::default(); 9]; at.len()];
        let mut unit = r.clone();
        reference.normalize(&r, &mut unit).unwrap();
        reference.quat_to_matrix(&unit, &mut m2).unwrap();
        for i in 0..at.len() {
            let e = (0..9).fold(0.0f64, |e, c| {
                e.max((m2[i][c].to_f64() - rm[i][c].to_f64()).abs())
            });
            assert!(e <= 2.0 * tol, "matrix of sample {i}");
        }
        let info = gpu
            .run_tables(
                orient::Kernel::Sample,
                m.flags(),
                &[&at],
                &[
                    orient::kernel::Table::Real(&at),
                    orient::kernel::Table::Real(tracks.keys()),
                    orient::kernel::Table::Index(&[0]),
                    orient::kernel::Table::Index(&[0]),
                ],
                &mut [g.as_flattened_mut()],
            )
            .unwrap();
        // Malformed offsets on the low-level call: flagged, never a crash.
        assert!(info
            .status
            .bits()
            .iter()
            .all(|&b| b & KEYS_NOT_INCREASING != 0));
        chunks = info.chunks;
    }
    common::assert_no_validation_messages(&gpu);
    chunks
}

#[cfg(feature = "gpu")]
#[test]
fn gpu_vs_reference_every_method_f32() {
    gpu_vs_reference::<f32>(EngineConfig::default(), 3e-6);
}

#[cfg(feature = "gpu")]
#[test]
fn gpu_vs_reference_every_method_f64() {
    gpu_vs_reference::<f64>(EngineConfig::default(), 1e-13);
}

/// The bound variant (tables and buffers through descriptor sets, their
/// lengths from the bindings), which the tests above do not run on a
/// device with buffer device addresses.
#[cfg(feature = "gpu")]
#[test]
fn gpu_vs_reference_bound_variant() {
    let bound = || EngineConfig {
        descriptor_bindings: true,
        ..Default::default()
    };
    gpu_vs_reference::<f32>(bound(), 3e-6);
    gpu_vs_reference::<f64>(bound(), 1e-13);
}

/// The addressed variant with workgroups that take fixed shares of the
/// work (the default on GPUs), which the tests above do not run on a CPU
/// device: there they claim it while they run.
#[cfg(feature = "gpu")]
#[test]
fn gpu_vs_reference_fixed_shares() {
    let fixed = || EngineConfig {
        claim_work: Some(false),
        ..Default::default()
    };
    gpu_vs_reference::<f32>(fixed(), 3e-6);
    gpu_vs_reference::<f64>(fixed(), 1e-13);
}

#[cfg(feature = "gpu")]
#[test]
fn tables_are_bound_whole_in_every_chunk() {
    // Bindings of at most 4096 bytes, 256 quaternions: the 461 samples take
    // two chunks (sample_matrix five), each binding the whole key table
    // (under 4096 bytes) and finding tracks from pc.first.
    let chunks = gpu_vs_reference::<f32>(
        EngineConfig {
            max_storage_buffer_range: Some(4096),
            ..Default::default()
        },
        3e-6,
    );
    assert_eq!(chunks, 2);
}

#[cfg(feature = "gpu")]
#[test]
fn a_table_over_the_binding_limit_is_a_typed_error() {
    let gpu = common::gpu(EngineConfig {
        max_storage_buffer_range: Some(4096),
        ..Default::default()
    });
    let n = 2000; // 2000 keys x 16 bytes > 4096
    let keys = vec![[0.0f32, 0.0, 0.0, 1.0]; n];
    let times: Vec<f32> = (0..n).map(|i| i as f32).collect();
    let tracks = Tracks::new(&times, &keys, &[0, n]).unwrap();
    let mut out = vec![[0.0f32; 4]; 3];
    match gpu.sample(
        &tracks,
        SampleMethod::Slerp,
        &[0.5, 1.0, 2.0],
        &[0, 3],
        &mut out,
    ) {
        Err(Error::TableTooLarge {
            what,
            bytes: 8000,
            limit: 4096,
        }) => {
            assert_eq!(what, "the table of key times")
        }
        other => panic!("{other:?}"),
    }
}

#[cfg(feature = "gpu")]
#[test]
fn a_million_samples_over_ten_thousand_tracks_in_one_call() {
    let (t, k, m) = (10_000usize, 16usize, 100usize);
    let mut keys = Vec::with_capacity(t * k);
    for i in 0..t * k {
        let f = i as f32;
        keys.push([
            (f * 0.1).sin(),
            (f * 0.37).cos(),
            (f * 0.05).sin(),
            1.0 + (f * 0.2).cos(),
        ]);
    }
    let times: Vec<f32> = (0..k).map(|j| j as f32 * 0.5).collect();
    let tracks = Tracks::equal(&times, &keys, t).unwrap();
    let at: Vec<f32> = (0..t * m).map(|i| (i % m) as f32 * 0.076 - 0.1).collect();
    let at_offsets: Vec<usize> = (0..=t).map(|i| i * m).collect();
    let gpu = common::gpu(Default::default());
    let cpu = Engine::new(Backend::Cpu).unwrap();
    let mut g = vec![[0.0f32; 4]; t * m];
    let mut c = g.clone();
    let sg = gpu
        .sample(&tracks, SampleMethod::Slerp, &at, &at_offsets, &mut g)
        .unwrap();
    let sc = cpu
        .sample(&tracks, SampleMethod::Slerp, &at, &at_offsets, &mut c)
        .unwrap();
    common::assert_no_validation_messages(&gpu);
    assert_eq!(sg.bits(), sc.bits());
    let e = g.iter().zip(&c).fold(0.0f32, |e, (a, b)| {
        (0..4).fold(e, |e, i| e.max((a[i] - b[i]).abs()))
    });
    assert!(e < 3e-6, "max diff {e}");
}

/// The searches' first guesses (the track of the lanes' run, equal sample
/// counts, evenly spaced keys) may be wrong by one or more; whatever they
/// guess, every backend finds the segment a linear scan finds. Tracks of
/// 1599 or 1600 samples (the guess drifts), short and empty tracks, evenly
/// and unevenly spaced keys, samples exactly on keys, many workgroups and
/// chunks; the sample equals slerp on the scanned segment.
#[test]
fn first_guesses_never_change_the_segment() {
    let lens: Vec<usize> = (0..40).map(|t| [32, 32, 5, 1, 32, 2][t % 6]).collect();
    let counts: Vec<usize> = (0..40)
        .map(|t| [1599, 1600, 7, 0, 1600, 300][t % 6])
        .collect();
    let (mut times, mut keys, mut offsets) = (Vec::new(), Vec::new(), vec![0]);
    let (mut at, mut at_offsets) = (Vec::new(), vec![0]);
    let mut x = 0.25f64;
    let mut rnd = || {
        x = (x * 16807.0 + 0.5) % 2147483647.0;
        x / 2147483647.0
    };
    for (t, (&k, &m)) in lens.iter().zip(&counts).enumerate() {
        let t0 = offsets[t];
        for j in 0..k {
            // Every third track unevenly spaced.
            let tj = if t % 3 == 2 {
                (j * j) as f64 * 0.5
            } else {
                j as f64
            };
            times.push(tj);
            keys.push(aa([rnd(), rnd() - 0.5, 1.0], 3.0 * rnd()));
        }
        offsets.push(keys.len());
        let span = times[keys.len() - 1] - times[t0];
        for i in 0..m {
            at.push(if i % 5 == 0 {
                times[t0 + i % k]
            } else {
                times[t0] + rnd() * span
            });
        }
        at_offsets.push(at.len());
    }
    let tracks = Tracks::new(&times, &keys, &offsets).unwrap();
    let k = tracks.keys();
    let key = |i: usize| -> [f64; 4] { [k[4 * i], k[4 * i + 1], k[4 * i + 2], k[4 * i + 3]] };
    let reference = common::reference();
    let (mut a, mut b, mut h) = (Vec::new(), Vec::new(), Vec::new());
    for t in 0..lens.len() {
        let (k0, k1) = (offsets[t], offsets[t + 1]);
        for &s in &at[at_offsets[t]..at_offsets[t + 1]] {
            let j = if k1 - k0 == 1 {
                k0
            } else {
                (k0..k1 - 1).rev().find(|&j| times[j] <= s).unwrap()
            };
            let j1 = (j + 1).min(k1 - 1);
            let hh = if j1 == j {
                0.0
            } else {
                ((s - times[j]) / (times[j1] - times[j])).clamp(0.0, 1.0)
            };
            a.push(key(j));
            b.push(key(j1));
            h.push(hh);
        }
    }
    let mut want = vec![[0.0; 4]; at.len()];
    reference
        .interpolate(&a, &b, &h, Method::Slerp, &mut want)
        .unwrap();
    #[allow(unused_mut)]
    let mut runs = vec![(engines(), 1e-12)];
    #[cfg(feature = "gpu")]
    runs.push((
        vec![
            common::gpu(EngineConfig {
                max_workgroup_count: Some(7),
                ..Default::default()
            }),
            // Fixed shares (what GPUs run) across many workgroups; the
            // engines above claim their work on a CPU device.
            common::gpu(EngineConfig {
                claim_work: Some(false),
                ..Default::default()
            }),
        ],
        1e-12,
    ));
    for (es, tol) in runs {
        for e in es {
            let mut out = vec![[0.0; 4]; at.len()];
            let st = e
                .sample(&tracks, SampleMethod::Slerp, &at, &at_offsets, &mut out)
                .unwrap();
            assert!(st.bits().iter().all(|&s| s == 0), "{:?}", e.backend());
            for i in 0..at.len() {
                let d = (0..4).fold(0.0f64, |d, c| d.max((out[i][c] - want[i][c]).abs()));
                assert!(
                    d <= tol,
                    "{:?} sample {i}: {:?} vs {:?}",
                    e.backend(),
                    out[i],
                    want[i]
                );
            }
            common::assert_no_validation_messages(&e);
        }
    }
}

/// Offsets tables that decrease are refused before a job runs, naming the
/// table and the entry.
#[test]
fn decreasing_offsets_are_a_typed_error() {
    for e in engines() {
        let times = [0.0f32, 1.0];
        let keys = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let at = [0.5f32; 3];
        let mut out = [0.0f32; 12];
        let err = e
            .run_tables(
                orient::Kernel::Sample,
                SampleMethod::Slerp.flags(),
                &[&at],
                &[
                    orient::kernel::Table::Real(&times),
                    orient::kernel::Table::Real(&keys),
                    orient::kernel::Table::Index(&[0, 2]),
                    orient::kernel::Table::Index(&[0, 3, 2]),
                ],
                &mut [&mut out],
            )
            .unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(err, Error::Config(_))
                && msg.contains("table 3")
                && msg.contains("entry 2 is 2"),
            "{msg}"
        );
    }
}

/// Runs `kernel` (`Sample` or `SampleMatrix`) by `m` through the low-level
/// call on raw tables: the output scalars and status words.
#[allow(clippy::too_many_arguments)]
fn run_raw<R: Real>(
    e: &Engine,
    kernel: orient::Kernel,
    m: SampleMethod,
    s: &[R],
    times: &[R],
    keys: &[R],
    koff: &[u32],
    soff: &[u32],
) -> orient::Result<(Vec<R>, Vec<u32>)> {
    let w = if kernel == orient::Kernel::Sample {
        4
    } else {
        9
    };
    let tables = [
        orient::kernel::Table::Real(times),
        orient::kernel::Table::Real(keys),
        orient::kernel::Table::Index(koff),
        orient::kernel::Table::Index(soff),
    ];
    let mut o = vec![R::default(); w * s.len()];
    let info = e.run_tables(kernel, m.flags(), &[s], &tables, &mut [&mut o])?;
    Ok((o, info.status.into_vec()))
}

/// The CPU backend's sampling lanes against the reference twin on the
/// hard keys, as given (no sign alignment): identity, a 180° turn from
/// it (a · b = 0, the hemisphere tie), −identity (q against −q), spans of
/// 5e-5 rad and 1e-7 rad (the series forms), a repeated key and its
/// negation, keys at the non-unit threshold; on
/// one track and on four (one of them empty), with samples
/// on keys, between them and outside, at n = 0, 1, 7, 8, 9, 16, 17 and
/// 100 (blocks of 8 ± 1 and tails) and 1-3 threads, both outputs, every
/// method: identical status bits, values within `tol`, squad the twin's
/// very bits. Then offsets tables that hold no track for the lanes (fewer
/// key offsets than sample offsets): NaN with KEYS_NOT_INCREASING alike.
fn cpu_lanes_on_hard_keys<R: Real>(tol: f64) {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let tiny: f64 = 0.5e-4;
    let raw: [[f64; 4]; 12] = [
        [0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, -1.0],
        [tiny.sin(), 0.0, 0.0, tiny.cos()],
        [(2.0 * tiny).sin(), 0.0, 0.0, (2.0 * tiny).cos()],
        [0.0, 0.0, h, h],
        [0.0, 0.0, h, h],
        [0.0, 0.0, -h, -h],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 1e-7, 1.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    let mut keys: Vec<R> = raw.iter().flatten().map(|&c| R::from_f64(c)).collect();
    // Then keys with |q|² at the non-unit threshold, above 1 and below, of
    // random components: the lanes sum |q|² in another order than the
    // twin, so for some of them the two land on either side (the lanes
    // redo these; without the redo their status bits differ).
    let (tol32, tol64) = orient::status::UNIT_TOL;
    let at_threshold = common::quats_at_unit_threshold(64, if R::IS_F64 { tol64 } else { tol32 });
    keys.extend(at_threshold.iter().flatten().map(|&c| R::from_f64(c)));
    let nk = keys.len() / 4;
    let times: Vec<R> = (0..nk)
        .map(|k| R::from_f64(k as f64 * 0.5 + (k % 3) as f64 * 0.1))
        .collect();
    let t_end = times[nk - 1].to_f64();
    let reference = common::reference();
    let cpus: Vec<Engine> = (1..=3)
        .map(|threads| {
            let config = EngineConfig {
                threads: Some(threads),
                ..Default::default()
            };
            Engine::with_config(Backend::Cpu, config).unwrap()
        })
        .collect();
    let kernels = [orient::Kernel::Sample, orient::Kernel::SampleMatrix];
    let mut inside = 0;
    for koff in [vec![0, nk as u32], vec![0, 1, 3, 3, nk as u32]] {
        let tracks = koff.len() - 1;
        for n in [0usize, 1, 7, 8, 9, 16, 17, 100] {
            // Every fifth sample on a key, the rest spread over the range
            // and half a unit past either end.
            let s: Vec<R> = (0..n)
                .map(|i| {
                    let x = (i as f64 * 0.618_033_988_7).fract() * (t_end + 1.0) - 0.5;
                    R::from_f64(if i % 5 == 0 {
                        times[i % nk].to_f64()
                    } else {
                        x
                    })
                })
                .collect();
            let soff: Vec<u32> = (0..=tracks).map(|t| (t * n / tracks) as u32).collect();
            for m in METHODS {
                for k in kernels {
                    let (want, sw) =
                        run_raw(&reference, k, m, &s, &times, &keys, &koff, &soff).unwrap();
                    inside += sw.iter().filter(|&&b| b & OUT_OF_RANGE == 0).count();
                    for (threads, cpu) in cpus.iter().enumerate() {
                        let at = format!("{m:?} {k:?} {} n {n} tracks {tracks}", R::NAME);
                        let (got, sg) =
                            run_raw(cpu, k, m, &s, &times, &keys, &koff, &soff).unwrap();
                        assert_eq!(sg, sw, "{at} threads {}: status", threads + 1);
                        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                            let (g, w) = (g.to_f64(), w.to_f64());
                            let same = g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan());
                            assert!(
                                same || (m != SampleMethod::Squad && (g - w).abs() <= tol),
                                "{at} scalar {i}: {g} vs {w}"
                            );
                        }
                    }
                }
            }
        }
    }
    assert!(inside > 0, "no sample inside a track");
    // No track for the lanes: the table twin's NaN, flagged, on both.
    let s: Vec<R> = [0.5, 1.0, 2.5].map(R::from_f64).to_vec();
    for m in METHODS {
        let run = |e: &Engine| {
            run_raw(
                e,
                orient::Kernel::Sample,
                m,
                &s,
                &times,
                &keys,
                &[0],
                &[0, 3],
            )
            .unwrap()
        };
        let ((o_ref, st_ref), (o_cpu, st_cpu)) = (run(&reference), run(&cpus[0]));
        assert!(st_ref.iter().all(|&b| b & KEYS_NOT_INCREASING != 0));
        assert!(o_ref.iter().all(|x| x.to_f64().is_nan()));
        assert_eq!(st_cpu, st_ref, "{m:?} {}", R::NAME);
        assert!(o_cpu.iter().all(|x| x.to_f64().is_nan()));
    }
}

#[test]
fn cpu_lanes_on_hard_keys_every_method() {
    cpu_lanes_on_hard_keys::<f32>(2e-6);
    cpu_lanes_on_hard_keys::<f64>(1e-12);
}

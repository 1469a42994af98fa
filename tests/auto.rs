//! `Backend::Auto`: small jobs never start Vulkan; the first large job of a
//! kernel (per option word and set of broadcast inputs) calibrates the
//! crossover once and caches it; a new engine reads
//! the cache and decides without measuring again. One test function: it
//! sets the process's cache directory.
#![cfg(feature = "gpu")]

use orient::{Backend, Engine, Kernel};

#[test]
fn auto_calibrates_once_and_caches() {
    let dir = std::env::temp_dir().join(format!("orient-auto-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::env::set_var("ORIENT_CACHE_DIR", &dir);
    let file = dir.join("calibration-v2.txt");

    let auto = Engine::new(Backend::Auto).unwrap();
    let small = vec![[1.0f32, 0.0, 0.0]; 100];
    let q = [[0.0f32, 0.0, 1.0, 0.0]];
    let (_, st) = auto.rotate_vec(&small, &q).unwrap();
    st.check().unwrap();
    assert!(auto.device().is_none(), "a small job must not start Vulkan");
    assert!(!file.exists(), "nor calibrate");

    let n = 1 << 16;
    let big: Vec<[f32; 3]> = (0..n).map(|i| [i as f32, 1.0, 2.0]).collect();
    let mut out = vec![[0.0f32; 3]; n];
    let info = auto
        .run(
            Kernel::Rotate,
            &[big.as_flattened(), q.as_flattened()],
            &mut [out.as_flattened_mut()],
        )
        .unwrap();
    let text = std::fs::read_to_string(&file).expect("calibration cached");
    // Rotating by one quaternion (input 1 broadcast) has its own entry.
    let line = text
        .lines()
        .find(|l| l.contains(" rotate@2 f32 "))
        .expect("rotate@2 f32 entry");
    assert!(!text.contains(" rotate f32 "), "{text}");
    let threshold: u64 = line.rsplit(' ').next().unwrap().parse().unwrap();
    let want = if n as u64 >= threshold {
        Backend::Gpu
    } else {
        Backend::Cpu
    };
    assert_eq!(
        info.backend, want,
        "decision follows the crossover {threshold}"
    );
    assert_eq!(out[5], [-5.0, -1.0, 2.0]);

    // A fresh engine uses the cache: the file is not rewritten.
    let before = std::fs::metadata(&file).unwrap().modified().unwrap();
    let again = Engine::new(Backend::Auto).unwrap();
    let info = again
        .run(
            Kernel::Rotate,
            &[big.as_flattened(), q.as_flattened()],
            &mut [out.as_flattened_mut()],
        )
        .unwrap();
    assert_eq!(info.backend, want);
    assert_eq!(
        std::fs::metadata(&file).unwrap().modified().unwrap(),
        before
    );
    if want == Backend::Cpu {
        assert!(
            again.device().is_none(),
            "the CPU won: Vulkan was never started"
        );
    }

    // One quaternion per point is calibrated apart from one for all.
    let qs_each = [[0.0f32, 0.0, 1.0, 0.0]].repeat(n);
    again
        .run(
            Kernel::Rotate,
            &[big.as_flattened(), qs_each.as_flattened()],
            &mut [out.as_flattened_mut()],
        )
        .unwrap();
    assert_eq!(out[5], [-5.0, -1.0, 2.0]);
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(
        text.contains(" rotate f32 ") && text.contains(" rotate@2 f32 "),
        "{text}"
    );

    // A kernel's cost depends on its option word: slerp is calibrated
    // apart from interpolate's default (lerp).
    let slerp = orient::interp::Method::Slerp.flags();
    let a = [0.0f32, 0.0, 0.0, 1.0].repeat(n);
    let b = [0.0f32, 0.0, 1.0, 0.0].repeat(n);
    let t = vec![0.5f32; n];
    let mut qs = vec![0.0f32; 4 * n];
    again
        .run_with(Kernel::Interpolate, slerp, &[&a, &b, &t], &mut [&mut qs])
        .unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(
        text.contains(&format!(" interpolate:{slerp} f32 ")),
        "slerp has its own entry:\n{text}"
    );
    assert!((qs[2] - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-6);

    // Keyframe sampling (a kernel with tables) is calibrated too, on
    // tracks of its own, and the decision follows that entry.
    let method = orient::interp::SampleMethod::Slerp;
    let tracks = orient::interp::Tracks::equal(
        &[0.0f32, 1.0],
        &[[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.0]],
        1,
    )
    .unwrap();
    let at: Vec<f32> = (0..n).map(|i| i as f32 / n as f32).collect();
    let mut sampled = vec![[0.0f32; 4]; n];
    again
        .sample(&tracks, method, &at, &[0, n], &mut sampled)
        .unwrap()
        .check()
        .unwrap();
    let text = std::fs::read_to_string(&file).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains(&format!(" sample:{} f32 ", method.flags())))
        .unwrap_or_else(|| panic!("sample has its own entry:\n{text}"));
    let threshold: u64 = line.rsplit(' ').next().unwrap().parse().unwrap();
    assert!(threshold >= 4096, "{line}");
    let half = sampled[n / 2];
    assert!(
        (half[2] - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-6,
        "{half:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    auto_runs_on_the_cpu_what_the_gpu_cannot_hold();
}

/// A job `Auto` sends to the GPU that the GPU cannot hold (here keyframe
/// tables over a lowered binding limit) runs on the CPU instead, with the
/// same results, and the engine's notice says so. Run by the test above
/// (both set the process's cache directory).
fn auto_runs_on_the_cpu_what_the_gpu_cannot_hold() {
    use orient::interp::{SampleMethod, Tracks};
    let dir = std::env::temp_dir().join(format!("orient-auto-big-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::env::set_var("ORIENT_CACHE_DIR", &dir);
    let keys: Vec<[f32; 4]> = (0..100)
        .map(|k| {
            let h = k as f32 * 0.01;
            [0.0, 0.0, h.sin(), h.cos()]
        })
        .collect();
    let times: Vec<f32> = (0..100).map(|k| k as f32).collect();
    let tracks = Tracks::equal(&times, &keys, 1).unwrap();
    let n = 1 << 14;
    let at: Vec<f32> = (0..n).map(|i| 99.0 * i as f32 / n as f32).collect();
    let method = SampleMethod::Slerp;
    let mut want = vec![[0.0f32; 4]; n];
    Engine::new(Backend::Cpu)
        .unwrap()
        .sample(&tracks, method, &at, &[0, n], &mut want)
        .unwrap()
        .check()
        .unwrap();
    let limited = || {
        Engine::with_config(
            Backend::Auto,
            orient::EngineConfig {
                max_storage_buffer_range: Some(1024),
                ..Default::default()
            },
        )
        .unwrap()
    };
    // The job on `engine` gives the CPU backend's results.
    let sample_on = |engine: &Engine| {
        let mut got = vec![[0.0f32; 4]; n];
        engine
            .sample(&tracks, method, &at, &[0, n], &mut got)
            .unwrap()
            .check()
            .unwrap();
        assert_eq!(got, want);
    };
    // A limited engine's calibration of sampling fails (its tables do not
    // fit): the CPU runs the job, nothing is cached, and the notice says so.
    let engine = limited();
    sample_on(&engine);
    let notice = engine.notice().expect("a notice");
    assert!(notice.contains("calibration of sample failed"), "{notice}");
    let cached = std::fs::read_to_string(dir.join("calibration-v2.txt")).unwrap_or_default();
    assert!(!cached.contains(" sample:"), "{cached}");
    // A first engine (without the limit: a limited one's calibration
    // fails, and a failed one is not cached) calibrates sampling and
    // caches its crossover; the cache is then edited to send jobs from
    // 4096 samples on to the GPU, where this job's 1600-byte key table
    // cannot fit a 1024-byte binding.
    sample_on(&Engine::new(Backend::Auto).unwrap());
    let file = dir.join("calibration-v2.txt");
    let text = std::fs::read_to_string(&file).expect("calibration cached");
    let forced: String = text
        .lines()
        .map(|l| {
            if l.contains(&format!(" sample:{} f32 ", method.flags())) {
                let (head, _) = l.rsplit_once(' ').unwrap();
                format!("{head} 4096\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    assert!(forced.contains(" 4096\n"), "{text}");
    std::fs::write(&file, forced).unwrap();
    let engine = limited();
    sample_on(&engine);
    let notice = engine.notice().expect("a notice");
    assert!(
        notice.contains("could not take a sample job")
            && notice.contains("(the table of ")
            && notice.contains("the CPU ran it"),
        "{notice}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

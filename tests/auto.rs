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
}

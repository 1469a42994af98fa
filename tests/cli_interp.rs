//! The real binary: `interpolate`, `power` and `sample` on `.npy` files,
//! following the #3 contract (shapes, broadcasting, dtypes, scalar-first,
//! status, strict/lenient, exit codes, every backend agreeing).

mod support;

use support::*;

use orient::interp::{Method, Ortho, SampleMethod, Tracks};
use orient::npy::{self, Data};
use orient::{Backend, Engine};

fn fails(args: &[&str], code: i32, text: &str) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "orient {args:?}: {err}");
    assert!(
        err.contains(text),
        "orient {args:?}: {err:?} lacks {text:?}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

fn load_f64(path: &str) -> (Vec<usize>, Vec<f64>) {
    let a = npy::read_path(path).unwrap();
    (a.shape, a.data.to_f64())
}

/// Every backend this build has.
fn backends() -> Vec<&'static str> {
    let mut b = vec!["cpu", "reference"];
    if cfg!(feature = "gpu") {
        b.push("gpu");
    }
    b
}

fn quats(n: usize, seed: u32) -> Vec<[f64; 4]> {
    (0..n)
        .map(|i| {
            let f = (i as u32 * 7 + seed) as f64;
            let q = [
                (f * 0.7).sin(),
                (f * 1.1).cos(),
                (f * 0.3).sin(),
                (f * 0.9).cos() + 0.1,
            ];
            let l = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            q.map(|x| x / l)
        })
        .collect()
}

#[test]
fn interpolate_and_power_match_the_library_on_every_backend() {
    let d = Dir::new("interp");
    let (a, b) = (quats(9, 1), quats(9, 2));
    save(&d.p("a.npy"), &[9, 4], a.as_flattened());
    save(&d.p("b.npy"), &[9, 4], b.as_flattened());
    let t: Vec<f64> = (0..9).map(|i| i as f64 / 8.0).collect();
    save(&d.p("t.npy"), &[9], &t);
    let reference = Engine::new(Backend::Reference).unwrap();
    // The two orthonormalizations of matrix-lerp differ on these inputs,
    // so the table below tells whether --orthonormalize reached the kernel.
    let by = |o| {
        let mut r = vec![[0.0; 4]; 9];
        reference
            .interpolate(&a, &b, &t, Method::MatrixLerp(o), &mut r)
            .unwrap();
        r
    };
    let (svd, cross) = (by(Ortho::Svd), by(Ortho::Cross));
    assert!(max_diff(svd.as_flattened(), cross.as_flattened()) > 1e-3);
    for (name, extra, method) in [
        ("slerp", &[][..], Method::Slerp),
        ("nlerp", &[], Method::Nlerp),
        ("lerp", &[], Method::Lerp),
        ("slerp-long", &[], Method::SlerpLong),
        ("matrix-lerp", &[], Method::MatrixLerp(Ortho::Svd)),
        (
            "matrix-lerp",
            &["--orthonormalize", "cross"],
            Method::MatrixLerp(Ortho::Cross),
        ),
        (
            "euler-lerp:ZYX",
            &[],
            Method::parse("euler-lerp:ZYX", Default::default()).unwrap(),
        ),
        ("axis-angle", &[], Method::AxisAngle),
    ] {
        let mut want = vec![[0.0; 4]; 9];
        reference
            .interpolate(&a, &b, &t, method, &mut want)
            .unwrap();
        let (pa, pb, pt) = (d.p("a.npy"), d.p("b.npy"), d.p("t.npy"));
        for backend in backends() {
            let out = d.p(&format!("{name}{}-{backend}.npy", extra.len()));
            let mut args = vec![
                "interpolate",
                "-a",
                &pa,
                "-b",
                &pb,
                "--t",
                &pt,
                "--method",
                name,
                "--backend",
                backend,
                "-o",
                &out,
                "--quiet",
            ];
            args.extend(extra);
            ok(&args);
            let (shape, got) = load_f64(&out);
            assert_eq!(shape, vec![9, 4]);
            let e = got
                .iter()
                .zip(want.as_flattened())
                .fold(0.0f64, |e, (x, y)| e.max((x - y).abs()));
            assert!(e < 1e-12, "{name} on {backend}: {e:e}");
        }
    }
    // A number for --t broadcasts; bare inputs give a bare output.
    save(&d.p("a1.npy"), &[4], &a[0]);
    save(&d.p("b1.npy"), &[4], &b[0]);
    ok(&[
        "interpolate",
        "-a",
        &d.p("a1.npy"),
        "-b",
        &d.p("b1.npy"),
        "--t",
        "0.5",
        "-o",
        &d.p("one.npy"),
    ]);
    assert_eq!(load_f64(&d.p("one.npy")).0, vec![4]);
    ok(&[
        "interpolate",
        "-a",
        &d.p("a1.npy"),
        "-b",
        &d.p("b.npy"),
        "--t",
        "-0.5",
        "-o",
        &d.p("clamp.npy"),
        "--status",
        &d.p("st.npy"),
    ]);
    let st = npy::read_path(&d.p("st.npy")).unwrap();
    assert!(matches!(st.data, Data::U32(ref v) if v.iter().all(|&b| b == 512)));
    // power, f32 in gives f32 out.
    let a32: Vec<f32> = a.as_flattened().iter().map(|&x| x as f32).collect();
    save(&d.p("a32.npy"), &[9, 4], &a32);
    ok(&[
        "power",
        "-i",
        &d.p("a32.npy"),
        "--t",
        "0.5",
        "-o",
        &d.p("half.npy"),
    ]);
    let half = npy::read_path(&d.p("half.npy")).unwrap();
    assert_eq!(half.data.dtype(), npy::Dtype::F32);
    // Scalar-first in and out: the same numbers, reordered.
    let sf: Vec<f64> = a.iter().flat_map(|q| [q[3], q[0], q[1], q[2]]).collect();
    save(&d.p("sf.npy"), &[9, 4], &sf);
    ok(&[
        "power",
        "-i",
        &d.p("sf.npy"),
        "--t",
        "0.5",
        "-o",
        &d.p("sfh.npy"),
        "--scalar-first",
    ]);
    ok(&[
        "power",
        "-i",
        &d.p("a.npy"),
        "--t",
        "0.5",
        "-o",
        &d.p("h.npy"),
    ]);
    let (_, x) = load_f64(&d.p("sfh.npy"));
    let (_, y) = load_f64(&d.p("h.npy"));
    for (p, q) in x.chunks(4).zip(y.chunks(4)) {
        assert!((p[0] - q[3]).abs() < 1e-15 && (p[1] - q[0]).abs() < 1e-15);
    }
}

#[test]
fn interpolate_errors_follow_the_contract() {
    let d = Dir::new("interp-err");
    save(&d.p("a.npy"), &[3, 4], quats(3, 1).as_flattened());
    save(&d.p("b.npy"), &[2, 4], quats(2, 1).as_flattened());
    save(&d.p("m.npy"), &[3, 3, 3], &[0.0f64; 27]);
    save(&d.p("t.npy"), &[5], &[0.5f64; 5]);
    let a = d.p("a.npy");
    fails(
        &[
            "interpolate",
            "-a",
            &a,
            "-b",
            &d.p("b.npy"),
            "--t",
            "0.5",
            "-o",
            &d.p("o.npy"),
        ],
        3,
        "b.npy",
    );
    fails(
        &[
            "interpolate",
            "-a",
            &a,
            "-b",
            &d.p("m.npy"),
            "--t",
            "0.5",
            "-o",
            &d.p("o.npy"),
        ],
        3,
        "m.npy: shape (3, 3, 3)",
    );
    fails(
        &[
            "interpolate",
            "-a",
            &a,
            "-b",
            &a,
            "--t",
            &d.p("t.npy"),
            "-o",
            &d.p("o.npy"),
        ],
        3,
        "t.npy: 5 elements",
    );
    fails(
        &[
            "interpolate",
            "-a",
            &a,
            "-b",
            &a,
            "--t",
            "0.5",
            "--method",
            "cubic",
            "-o",
            &d.p("o.npy"),
        ],
        2,
        "--method",
    );
    fails(
        &[
            "interpolate",
            "-a",
            &a,
            "-b",
            &a,
            "--t",
            "0.5",
            "--method",
            "euler-lerp:xxy",
            "-o",
            &d.p("o.npy"),
        ],
        2,
        "--method",
    );
    fails(
        &["interpolate", "-a", &a, "-b", &a, "--t", "0.5", "-o", &a],
        2,
        "also an input",
    );
    // --orthonormalize is matrix-lerp's, and only svd or cross.
    let o = d.p("o.npy");
    let base = ["interpolate", "-a", &a, "-b", &a, "--t", "0.5", "-o", &o];
    for (extra, text) in [
        (
            &["--orthonormalize", "cross"][..],
            "--orthonormalize applies to --method matrix-lerp only",
        ),
        (
            &["--method", "matrix-lerp", "--orthonormalize", "none"],
            "--orthonormalize expects svd or cross",
        ),
    ] {
        fails(&[&base[..], extra].concat(), 2, text);
    }
    fails(
        &["power", "-i", &a, "--t", "0.5,0.5", "-o", &o],
        2,
        "--t expects one number or an .npy file of them, got \"0.5,0.5\"",
    );
    let mut bad = quats(3, 1);
    bad[1] = [0.0; 4];
    save(&d.p("z.npy"), &[3, 4], bad.as_flattened());
    fails(
        &[
            "interpolate",
            "-a",
            &a,
            "-b",
            &d.p("z.npy"),
            "--t",
            "0.5",
            "-o",
            &d.p("o.npy"),
        ],
        3,
        "first at index 1 in",
    );
    assert!(!std::path::Path::new(&d.p("o.npy")).exists());
    ok(&[
        "interpolate",
        "-a",
        &a,
        "-b",
        &d.p("z.npy"),
        "--t",
        "0.5",
        "-o",
        &d.p("o.npy"),
        "--lenient",
        "--quiet",
    ]);
    let (_, v) = load_f64(&d.p("o.npy"));
    assert!(v[4].is_nan() && v[0].is_finite());
}

#[test]
fn sample_shapes_methods_matrix_and_key_order() {
    let d = Dir::new("sample");
    let (t, k, m) = (3usize, 5usize, 7usize);
    let keys = quats(t * k, 3);
    let times: Vec<f64> = (0..k).map(|i| i as f64).collect();
    let at: Vec<f64> = (0..m).map(|i| i as f64 * 0.7 - 0.5).collect();
    save(&d.p("kq.npy"), &[t, k, 4], keys.as_flattened());
    save(&d.p("kt.npy"), &[k], &times);
    save(&d.p("s.npy"), &[m], &at);
    let reference = Engine::new(Backend::Reference).unwrap();
    let tracks = Tracks::equal(&times, &keys, t).unwrap();
    let all_at: Vec<f64> = at.iter().cycle().take(t * m).copied().collect();
    let offsets: Vec<usize> = (0..=t).map(|i| i * m).collect();
    for (name, method) in [
        ("slerp", SampleMethod::Slerp),
        ("nlerp", SampleMethod::Nlerp),
        ("squad", SampleMethod::Squad),
    ] {
        let mut want = vec![[0.0; 4]; t * m];
        reference
            .sample(&tracks, method, &all_at, &offsets, &mut want)
            .unwrap();
        for backend in backends() {
            let out = d.p(&format!("{name}-{backend}.npy"));
            ok(&[
                "sample",
                "--times",
                &d.p("kt.npy"),
                "--keys",
                &d.p("kq.npy"),
                "--at",
                &d.p("s.npy"),
                "--method",
                name,
                "--backend",
                backend,
                "-o",
                &out,
                "--quiet",
            ]);
            let (shape, got) = load_f64(&out);
            assert_eq!(shape, vec![t, m, 4]);
            let e = got
                .iter()
                .zip(want.as_flattened())
                .fold(0.0f64, |e, (x, y)| e.max((x - y).abs()));
            assert!(e < 1e-12, "{name} {backend} {e:e}");
        }
    }
    ok(&[
        "sample",
        "--times",
        &d.p("kt.npy"),
        "--keys",
        &d.p("kq.npy"),
        "--at",
        &d.p("s.npy"),
        "--matrix",
        "-o",
        &d.p("mat.npy"),
        "--status",
        &d.p("st.npy"),
        "--quiet",
    ]);
    assert_eq!(load_f64(&d.p("mat.npy")).0, vec![t, m, 3, 3]);
    assert_eq!(npy::read_path(&d.p("st.npy")).unwrap().shape, vec![t, m]);
    // One track: (K,) (K,4) (M,) -> (M,4).
    save(&d.p("kq1.npy"), &[k, 4], &keys.as_flattened()[..k * 4]);
    ok(&[
        "sample",
        "--times",
        &d.p("kt.npy"),
        "--keys",
        &d.p("kq1.npy"),
        "--at",
        &d.p("s.npy"),
        "-o",
        &d.p("one.npy"),
        "--quiet",
    ]);
    assert_eq!(load_f64(&d.p("one.npy")).0, vec![m, 4]);
    // Shape errors name the file.
    fails(
        &[
            "sample",
            "--times",
            &d.p("s.npy"),
            "--keys",
            &d.p("kq.npy"),
            "--at",
            &d.p("s.npy"),
            "-o",
            &d.p("x.npy"),
        ],
        3,
        "s.npy: shape (7,)",
    );
    fails(
        &[
            "sample",
            "--times",
            &d.p("kt.npy"),
            "--keys",
            &d.p("kt.npy"),
            "--at",
            &d.p("s.npy"),
            "-o",
            &d.p("x.npy"),
        ],
        3,
        "kt.npy: shape (5,) does not fit --keys",
    );
    // Non-increasing key times: exit 3 naming track and key; --lenient writes NaN there.
    let mut bad_times: Vec<f64> = (0..t * k).map(|i| (i % k) as f64).collect();
    bad_times[k + 3] = 1.0;
    save(&d.p("bad.npy"), &[t, k], &bad_times);
    fails(
        &[
            "sample",
            "--times",
            &d.p("bad.npy"),
            "--keys",
            &d.p("kq.npy"),
            "--at",
            &d.p("s.npy"),
            "-o",
            &d.p("x.npy"),
        ],
        3,
        "bad.npy: key times not increasing in track 1 at key 3",
    );
    assert!(!std::path::Path::new(&d.p("x.npy")).exists());
    let o = ok(&[
        "sample",
        "--times",
        &d.p("bad.npy"),
        "--keys",
        &d.p("kq.npy"),
        "--at",
        &d.p("s.npy"),
        "-o",
        &d.p("x.npy"),
        "--lenient",
    ]);
    let (_, v) = load_f64(&d.p("x.npy"));
    assert!(v[m * 4].is_nan() && v[0].is_finite() && v[2 * m * 4].is_finite());
    // The warning names the track and the sample, not a flat index.
    assert!(
        stderr(&o).contains(&format!(
            "{m} invalid element(s) written as NaN; first at sample 0 of track 1"
        )),
        "{}",
        stderr(&o)
    );
    // A key time or sample time that is not finite names its file and
    // place (a NaN key time is not reported as out of order).
    let mut nan_times = bad_times.clone();
    nan_times[k + 3] = f64::NAN;
    save(&d.p("nan_kt.npy"), &[t, k], &nan_times);
    let mut nan_at: Vec<f64> = all_at.clone();
    nan_at[2 * m + 4] = f64::INFINITY;
    save(&d.p("nan_s.npy"), &[t, m], &nan_at);
    for (times, at, text) in [
        (
            "nan_kt.npy",
            "s.npy",
            "nan_kt.npy: key time 3 of track 1 is not finite",
        ),
        (
            "kt.npy",
            "nan_s.npy",
            "nan_s.npy: sample time 4 of track 2 is not finite",
        ),
    ] {
        fails(
            &[
                "sample",
                "--times",
                &d.p(times),
                "--keys",
                &d.p("kq.npy"),
                "--at",
                &d.p(at),
                "-o",
                &d.p("x.npy"),
                "--force",
            ],
            3,
            text,
        );
    }
    // An invalid key names the file, track and key.
    let mut zero = keys.clone();
    zero[k + 2] = [0.0; 4];
    save(&d.p("kz.npy"), &[t, k, 4], zero.as_flattened());
    fails(
        &[
            "sample",
            "--times",
            &d.p("kt.npy"),
            "--keys",
            &d.p("kz.npy"),
            "--at",
            &d.p("s.npy"),
            "-o",
            &d.p("y.npy"),
        ],
        3,
        "kz.npy: key 2 of track 1",
    );
    fails(
        &[
            "sample",
            "--times",
            &d.p("kt.npy"),
            "--keys",
            &d.p("kq.npy"),
            "--at",
            &d.p("s.npy"),
            "--method",
            "cubic",
            "-o",
            &d.p("y.npy"),
        ],
        2,
        "--method",
    );
    let h = ok(&["sample", "--help"]);
    assert!(String::from_utf8_lossy(&h.stdout).contains("own"));
}

/// `--t -` reads the times from stdin, as a file named by `--t` would be
/// read.
#[test]
fn power_reads_t_from_stdin() {
    use std::io::Write;
    let d = Dir::new("t-stdin");
    save(&d.p("q.npy"), &[3, 4], quats(3, 4).as_flattened());
    save(&d.p("t.npy"), &[3], &[0.25f64, 0.5, 2.0]);
    ok(&[
        "power",
        "-i",
        &d.p("q.npy"),
        "--t",
        &d.p("t.npy"),
        "-o",
        &d.p("file.npy"),
    ]);
    let mut child = bin()
        .args([
            "power",
            "-i",
            &d.p("q.npy"),
            "--t",
            "-",
            "-o",
            &d.p("stdin.npy"),
        ])
        .stdin(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(&std::fs::read(d.p("t.npy")).unwrap())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(load_f64(&d.p("stdin.npy")), load_f64(&d.p("file.npy")));
}

//! The streaming CLI: with the chunk lowered to a few elements
//! (`ORIENT_STREAM_CHUNK`), every element-wise command (rotate, convert,
//! compose, interpolate, power, ...) gives byte-identical
//! output to the whole-file run, across C and Fortran order, both byte
//! orders, broadcast operands, `--scalar-first`, `--unwrap`, `--status`
//! and stdout; a strict failure in a later chunk leaves nothing behind.

mod support;

use std::path::Path;
use std::process::{Command, Output, Stdio};

use support::*;

use orient::npy;

fn backends() -> &'static [&'static str] {
    if cfg!(feature = "gpu") {
        &["gpu", "cpu", "reference"]
    } else {
        &["cpu", "reference"]
    }
}

/// The binary with chunks of `chunk` elements (the default when `None`).
fn chunked(chunk: Option<usize>) -> Command {
    let mut c = bin();
    match chunk {
        Some(k) => c.env("ORIENT_STREAM_CHUNK", k.to_string()),
        None => c.env_remove("ORIENT_STREAM_CHUNK"),
    };
    c
}

fn run_in(chunk: Option<usize>, args: &[&str]) -> Output {
    chunked(chunk).args(args).output().expect("run orient")
}

/// Runs `args` whole and in chunks of 1, 3 and 4 elements (output file
/// `{out}` and, when given, status `{st}` substituted) and asserts
/// byte-identical files.
fn same_in_chunks(d: &Dir, tag: &str, args: &[&str]) {
    let mut first: Option<(Vec<u8>, Option<Vec<u8>>)> = None;
    for chunk in [None, Some(1), Some(3), Some(4)] {
        let out = d.p(&format!("{tag}-{chunk:?}.npy"));
        let st = d.p(&format!("{tag}-{chunk:?}-st.npy"));
        let full: Vec<&str> = args
            .iter()
            .map(|a| match *a {
                "{out}" => out.as_str(),
                "{st}" => st.as_str(),
                a => a,
            })
            .collect();
        let o = run_in(chunk, &full);
        assert!(o.status.success(), "{tag} {chunk:?}: {}", stderr(&o));
        let got = (std::fs::read(&out).unwrap(), std::fs::read(&st).ok());
        // Every output is a valid .npy.
        npy::parse(&got.0, &out).unwrap();
        match &first {
            None => first = Some(got),
            Some(f) => assert!(
                *f == got,
                "{tag}: chunk {chunk:?} differs from the whole run"
            ),
        }
    }
}

#[test]
fn chunked_runs_equal_whole_runs() {
    let d = Dir::new("equal");
    let n = 11;
    let pts = seeded(n * 3, 1);
    let mut quats = seeded(n * 4, 2);
    quats[4 * 5..4 * 5 + 4].copy_from_slice(&[0.0, 0.0, 0.0, 2.0]); // non-unit
    let trans = seeded(n * 3, 3);
    for (k, (big, fortran)) in [(false, false), (true, false), (false, true), (true, true)]
        .into_iter()
        .enumerate()
    {
        save_raw(&d.p(&format!("p{k}.npy")), &[n, 3], &pts, big, fortran);
        save_raw(&d.p(&format!("q{k}.npy")), &[n, 4], &quats, big, fortran);
    }
    save_raw(&d.p("t.npy"), &[n, 3], &trans, false, true);
    save_raw(&d.p("q1.npy"), &[1, 4], &[0.1, 0.2, 0.3, 0.9], true, false);
    save_raw(
        &d.p("m1.npy"),
        &[3, 3],
        &[0., -1., 0., 1., 0., 0., 0., 0., 1.],
        false,
        true,
    );
    // A slowly turning sequence whose Euler angles wrap: --unwrap must
    // stay continuous across chunk boundaries.
    let turning: Vec<f64> = (0..n)
        .flat_map(|i| {
            let a = 0.9 * i as f64;
            [0.0, 0.0, (a / 2.0).sin(), (a / 2.0).cos()]
        })
        .collect();
    save_raw(&d.p("turn.npy"), &[n, 4], &turning, false, false);
    // Interpolation parameters, some outside [0, 1] (clamped, bit 512).
    let ts: Vec<f64> = (0..n).map(|i| i as f64 / 8.0 - 0.2).collect();
    save_raw(&d.p("tt.npy"), &[n], &ts, true, false);
    for backend in backends() {
        for (tag, args) in [
            (
                "slerp",
                vec![
                    "interpolate",
                    "-a",
                    "{q0}",
                    "-b",
                    "{q3}",
                    "--t",
                    "{tt}",
                    "--status",
                    "{st}",
                ],
            ),
            (
                "euler-lerp",
                vec![
                    "interpolate",
                    "-a",
                    "{q1}",
                    "-b",
                    "{q2}",
                    "--t",
                    "0.3",
                    "--method",
                    "euler-lerp:ZXZ",
                    "--scalar-first",
                ],
            ),
            (
                "power",
                vec!["power", "-i", "{q2}", "--t", "{tt}", "--lenient"],
            ),
        ] {
            let files: Vec<String> = args
                .iter()
                .map(|a| match *a {
                    "{q0}" | "{q1}" | "{q2}" | "{q3}" => d.p(&format!("q{}.npy", &a[2..3])),
                    "{tt}" => d.p("tt.npy"),
                    a => a.to_string(),
                })
                .collect();
            let mut full: Vec<&str> = files.iter().map(|s| s.as_str()).collect();
            full.extend(["-o", "{out}", "--backend", backend]);
            same_in_chunks(&d, &format!("{tag}-{backend}"), &full);
        }
        for k in 0..4 {
            let (p, q) = (d.p(&format!("p{k}.npy")), d.p(&format!("q{k}.npy")));
            same_in_chunks(
                &d,
                &format!("rot-{backend}-{k}"),
                &[
                    "rotate",
                    "-i",
                    &p,
                    "--rotations",
                    &q,
                    "--translations",
                    &d.p("t.npy"),
                    "-o",
                    "{out}",
                    "--status",
                    "{st}",
                    "--backend",
                    backend,
                ],
            );
            same_in_chunks(
                &d,
                &format!("conv-{backend}-{k}"),
                &[
                    "convert",
                    "--from",
                    "quat",
                    "--to",
                    "matrix",
                    "-i",
                    &q,
                    "-o",
                    "{out}",
                    "--scalar-first",
                    "--backend",
                    backend,
                ],
            );
        }
        let p = d.p("p2.npy");
        same_in_chunks(
            &d,
            &format!("bcast-{backend}"),
            &[
                "rotate",
                "-i",
                &p,
                "--rotations",
                &d.p("q1.npy"),
                "--translation",
                "1,-2,3",
                "-o",
                "{out}",
                "--backend",
                backend,
            ],
        );
        same_in_chunks(
            &d,
            &format!("matrix-{backend}"),
            &[
                "rotate",
                "-i",
                &p,
                "--rep",
                "matrix",
                "--rotations",
                &d.p("m1.npy"),
                "-o",
                "{out}",
                "--backend",
                backend,
            ],
        );
        same_in_chunks(
            &d,
            &format!("unwrap-{backend}"),
            &[
                "convert",
                "--from",
                "quat",
                "--to",
                "euler:xyz",
                "--unwrap",
                "-i",
                &d.p("turn.npy"),
                "-o",
                "{out}",
                "--backend",
                backend,
            ],
        );
        same_in_chunks(
            &d,
            &format!("compose-{backend}"),
            &[
                "compose",
                "-a",
                &d.p("q3.npy"),
                "-b",
                &d.p("q1.npy"),
                "--scalar-first",
                "-o",
                "{out}",
                "--status",
                "{st}",
                "--backend",
                backend,
            ],
        );
        same_in_chunks(
            &d,
            &format!("distance-{backend}"),
            &[
                "distance",
                "-a",
                &d.p("q0.npy"),
                "-b",
                &d.p("q2.npy"),
                "--degrees",
                "-o",
                "{out}",
                "--backend",
                backend,
            ],
        );
    }
    // --unwrap in chunks really is continuous: no jump near 2 pi.
    let out = npy::read_path(&d.p("unwrap-reference-Some(1).npy")).unwrap();
    let z: Vec<f64> = out.data.to_f64().chunks(3).map(|e| e[2]).collect();
    assert!(
        z.windows(2).all(|w| (w[1] - w[0] - 0.9).abs() < 1e-9),
        "{z:?}"
    );
    // -o - through the spill file, in chunks.
    let o = run_in(
        Some(2),
        &[
            "rotate",
            "-i",
            &d.p("p1.npy"),
            "--quat",
            "0,0,1,0",
            "-o",
            "-",
            "--backend",
            "cpu",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let a = npy::parse(&o.stdout, "stdout").unwrap();
    let want: Vec<f64> = pts.chunks(3).flat_map(|p| [-p[0], -p[1], p[2]]).collect();
    assert_eq!(a.shape, vec![n, 3]);
    assert!(a
        .data
        .to_f64()
        .iter()
        .zip(&want)
        .all(|(x, y)| (x - y).abs() < 1e-12));
}

#[test]
fn strict_failure_in_a_later_chunk_leaves_nothing() {
    let d = Dir::new("strict");
    let n = 10;
    let mut pts = seeded(n * 3, 4);
    pts[3 * 7] = f64::NAN;
    save_raw(&d.p("p.npy"), &[n, 3], &pts, false, false);
    let before = d.names();
    for backend in backends() {
        let o = run_in(
            Some(3),
            &[
                "rotate",
                "-i",
                &d.p("p.npy"),
                "--quat",
                "0,0,0,1",
                "-o",
                &d.p("o.npy"),
                "--status",
                &d.p("s.npy"),
                "--backend",
                backend,
            ],
        );
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        let msg = stderr(&o);
        assert!(
            msg.contains("index 7") && msg.contains("non-finite") && msg.contains("p.npy"),
            "{msg}"
        );
        assert_eq!(msg.lines().count(), 1, "{msg}");
        assert_eq!(
            d.names(),
            before,
            "no output, status or temporary file is left"
        );
        // stdout: not a byte before the check has passed.
        let o = chunked(Some(3))
            .args([
                "rotate",
                "-i",
                &d.p("p.npy"),
                "--quat",
                "0,0,0,1",
                "-o",
                "-",
                "--backend",
                backend,
            ])
            .stdin(Stdio::null())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(3));
        assert!(o.stdout.is_empty());
        // Lenient: NaN there, the status bit at the right global index.
        let o = run_in(
            Some(3),
            &[
                "rotate",
                "-i",
                &d.p("p.npy"),
                "--quat",
                "0,0,0,1",
                "-o",
                &d.p("o.npy"),
                "--status",
                &d.p("s.npy"),
                "--lenient",
                "--force",
                "--backend",
                backend,
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stderr(&o).contains("first at index 7"), "{}", stderr(&o));
        let st = npy::read_path(&d.p("s.npy")).unwrap().data.to_f64();
        let want: Vec<f64> = (0..n).map(|i| if i == 7 { 1.0 } else { 0.0 }).collect();
        assert_eq!(st, want);
        let out = npy::read_path(&d.p("o.npy")).unwrap().data.to_f64();
        assert!(out[21..24].iter().all(|x| x.is_nan()));
        assert!(out[..21].iter().chain(&out[24..]).all(|x| x.is_finite()));
        std::fs::remove_file(d.p("o.npy")).unwrap();
        std::fs::remove_file(d.p("s.npy")).unwrap();
    }
    assert!(Path::new(&d.p("p.npy")).exists());
}

/// For each explicit backend, `LP_NUM_THREADS=1` and `2` (lavapipe's
/// threads, read when Vulkan starts, so set on the spawned binary) and
/// repeated runs give bit-identical output.
#[test]
fn deterministic_across_threads_and_runs() {
    let d = Dir::new("determinism");
    let n = 5000;
    save_raw(&d.p("p.npy"), &[n, 3], &seeded(n * 3, 8), false, false);
    save_raw(&d.p("q.npy"), &[n, 4], &seeded(n * 4, 9), false, false);
    for backend in backends() {
        for cmd in [
            vec!["rotate", "-i", "p.npy", "--rotations", "q.npy"],
            vec![
                "convert",
                "--from",
                "quat",
                "--to",
                "euler:ZYX",
                "-i",
                "q.npy",
            ],
        ] {
            let mut first: Option<Vec<u8>> = None;
            for (k, threads) in ["1", "2", "1", "2"].into_iter().enumerate() {
                let out = d.p(&format!("o-{backend}-{k}.npy"));
                let args: Vec<String> = cmd
                    .iter()
                    .map(|a| {
                        if a.ends_with(".npy") {
                            d.p(a)
                        } else {
                            a.to_string()
                        }
                    })
                    .chain([
                        "-o".into(),
                        out.clone(),
                        "--backend".into(),
                        backend.to_string(),
                    ])
                    .chain(["--lenient".into(), "--quiet".into(), "--force".into()])
                    .collect();
                let o = chunked(None)
                    .env("LP_NUM_THREADS", threads)
                    .args(&args)
                    .output()
                    .unwrap();
                assert!(o.status.success(), "{}", stderr(&o));
                let bytes = std::fs::read(&out).unwrap();
                match &first {
                    None => first = Some(bytes),
                    Some(f) => assert!(
                        *f == bytes,
                        "{backend} {cmd:?}: LP_NUM_THREADS={threads} run {k} differs"
                    ),
                }
            }
        }
    }
}

/// Invalid elements deep inside a chunk (past the status tally's blocks of
/// 256 words) are counted and located exactly, whole and chunked.
#[test]
fn invalid_elements_past_the_first_tally_block() {
    let d = Dir::new("tally");
    let n = 1000;
    let mut pts = seeded(n * 3, 5);
    for i in [700usize, 901] {
        pts[3 * i + 1] = f64::NAN;
    }
    save_raw(&d.p("p.npy"), &[n, 3], &pts, false, false);
    let (p, o_path) = (d.p("p.npy"), d.p("o.npy"));
    let strict = [
        "rotate", "-i", &p, "--quat", "0,0,0,1", "-o", &o_path, "--force",
    ];
    let lenient = [&strict[..], &["--lenient"]].concat();
    for chunk in [None, Some(300), Some(701)] {
        let o = run_in(chunk, &strict);
        assert_eq!(o.status.code(), Some(3), "{chunk:?}");
        let err = stderr(&o);
        // The index, and the operand that holds it.
        assert!(
            err.contains("first at index 700 in ") && err.contains("p.npy"),
            "{chunk:?}: {err}"
        );
        let o = run_in(chunk, &lenient);
        let err = stderr(&o);
        assert!(o.status.success(), "{chunk:?}: {err}");
        assert!(
            err.contains("2 invalid element(s)") && err.contains("first at index 700"),
            "{err}"
        );
    }
}

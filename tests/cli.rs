//! The real `orient` binary on real `.npy` files: the contract of every
//! command (shapes, broadcasting, dtypes, byte orders, memory orders,
//! scalar-first, stdin/stdout, atomic output, status and exit codes).

mod support;

use std::path::Path;
use std::process::{Command, Stdio};

use support::*;

use orient::npy::{self, Data};
use orient::{Backend, Engine};

/// The backends this build has (the GPU first when built with it).
fn backends() -> &'static [&'static str] {
    if cfg!(feature = "gpu") {
        &["gpu", "cpu", "reference", "auto"]
    } else {
        &["cpu", "reference", "auto"]
    }
}

fn load(path: &str) -> npy::Array {
    npy::read_path(path).unwrap()
}

fn unit_quats(n: usize, seed: u64) -> Vec<f64> {
    let v = seeded(n * 4, seed);
    v.chunks(4)
        .flat_map(|q| {
            let l = q.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-6);
            q.iter().map(move |x| x / l).collect::<Vec<_>>()
        })
        .collect()
}

fn reference_rotate(points: &[f64], quats: &[f64]) -> Vec<f64> {
    let e = Engine::new(Backend::Reference).unwrap();
    let p: Vec<[f64; 3]> = points.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let q: Vec<[f64; 4]> = quats.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
    e.rotate_vec(&p, &q).unwrap().0.into_flattened()
}

#[test]
fn rotate_dtypes_orders_and_backends() {
    let d = Dir::new("rotate");
    let n = 1000;
    let pts = seeded(n * 3, 1);
    let qs = unit_quats(n, 2);
    let want = reference_rotate(&pts, &qs);
    let p32: Vec<f32> = pts.iter().map(|&x| x as f32).collect();
    let q32: Vec<f32> = qs.iter().map(|&x| x as f32).collect();
    save(&d.p("p32.npy"), &[n, 3], &p32);
    save(&d.p("q32.npy"), &[n, 4], &q32);
    save_raw(&d.p("p_be_f.npy"), &[n, 3], &pts, true, true);
    save_raw(&d.p("q_le_f.npy"), &[n, 4], &qs, false, true);
    save_raw(&d.p("q_be_c.npy"), &[n, 4], &qs, true, false);
    for backend in backends() {
        let out = d.p(&format!("out32-{backend}.npy"));
        ok(&[
            "rotate",
            "-i",
            &d.p("p32.npy"),
            "--rotations",
            &d.p("q32.npy"),
            "-o",
            &out,
            "--backend",
            backend,
        ]);
        let a = load(&out);
        assert_eq!(a.shape, vec![n, 3]);
        assert!(matches!(a.data, Data::F32(_)), "f32 in, f32 out");
        assert!(max_diff(&a.data.to_f64(), &want) < 1e-5, "{backend}");
        // f64 inputs (big-endian, Fortran order) give f64 output.
        let out = d.p(&format!("out64-{backend}.npy"));
        ok(&[
            "rotate",
            "-i",
            &d.p("p_be_f.npy"),
            "--rotations",
            &d.p("q_le_f.npy"),
            "-o",
            &out,
            "--backend",
            backend,
        ]);
        let a = load(&out);
        assert!(matches!(a.data, Data::F64(_)), "f64 in, f64 out");
        assert!(max_diff(&a.data.to_f64(), &want) < 1e-13, "{backend}");
    }
    // Mixed: an f64 rotation file makes the job f64; --dtype f32 overrides.
    ok(&[
        "rotate",
        "-i",
        &d.p("p32.npy"),
        "--rotations",
        &d.p("q_be_c.npy"),
        "-o",
        &d.p("mixed.npy"),
    ]);
    assert!(matches!(load(&d.p("mixed.npy")).data, Data::F64(_)));
    ok(&[
        "rotate",
        "-i",
        &d.p("p_be_f.npy"),
        "--rotations",
        &d.p("q_be_c.npy"),
        "-o",
        &d.p("forced.npy"),
        "--dtype",
        "f32",
    ]);
    assert!(matches!(load(&d.p("forced.npy")).data, Data::F32(_)));
}

#[test]
fn broadcasting_bare_shapes_and_literals() {
    let d = Dir::new("bcast");
    let pts = seeded(30, 3);
    save_raw(&d.p("p.npy"), &[10, 3], &pts, false, false);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    // --quat with a negative component, and --translation.
    ok(&[
        "rotate",
        "-i",
        &d.p("p.npy"),
        "--quat",
        &format!("0,0,-{h},{h}"),
        "--translation",
        "1,-2,3.5",
        "-o",
        &d.p("o.npy"),
    ]);
    let want = reference_rotate(&pts, &[0.0, 0.0, -h, h]);
    let got = load(&d.p("o.npy")).data.to_f64();
    for i in 0..10 {
        let w = [
            want[3 * i] + 1.0,
            want[3 * i + 1] - 2.0,
            want[3 * i + 2] + 3.5,
        ];
        assert!(max_diff(&got[3 * i..3 * i + 3], &w) < 1e-12);
    }
    // --scalar-first: the same rotation written w,x,y,z (flag before the command too).
    ok(&[
        "--scalar-first",
        "rotate",
        "-i",
        &d.p("p.npy"),
        "--quat",
        &format!("{h},0,0,-{h}"),
        "-o",
        &d.p("sf.npy"),
    ]);
    assert!(max_diff(&load(&d.p("sf.npy")).data.to_f64(), &want) < 1e-12);
    // A (1,4) rotation file broadcasts; a bare (3,) point with a bare (4,) quat gives (3,).
    save_raw(&d.p("q1.npy"), &[1, 4], &[0.0, 0.0, -h, h], false, false);
    ok(&[
        "rotate",
        "-i",
        &d.p("p.npy"),
        "--rotations",
        &d.p("q1.npy"),
        "-o",
        &d.p("b.npy"),
    ]);
    assert_eq!(load(&d.p("b.npy")).shape, vec![10, 3]);
    save(&d.p("p1.npy"), &[3], &[1.0f32, 0.0, 0.0]);
    save(&d.p("q0.npy"), &[4], &[0.0f32, 0.0, h as f32, h as f32]);
    ok(&[
        "rotate",
        "-i",
        &d.p("p1.npy"),
        "--rotations",
        &d.p("q0.npy"),
        "-o",
        &d.p("one.npy"),
        "--status",
        &d.p("st.npy"),
    ]);
    let one = load(&d.p("one.npy"));
    assert_eq!(one.shape, vec![3]);
    assert!(max_diff(&one.data.to_f64(), &[0.0, 1.0, 0.0]) < 1e-6);
    assert_eq!(load(&d.p("st.npy")).shape, Vec::<usize>::new());
    // Mismatched lengths: exit 3, naming both files.
    save(&d.p("q3.npy"), &[3, 4], &[0.0f32, 0.0, 0.0, 1.0].repeat(3));
    let o = run(&[
        "rotate",
        "-i",
        &d.p("p.npy"),
        "--rotations",
        &d.p("q3.npy"),
        "-o",
        &d.p("x.npy"),
    ]);
    assert_eq!(code(&o), 3, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("q3.npy") && stderr(&o).contains("p.npy"),
        "{}",
        stderr(&o)
    );
    assert!(!Path::new(&d.p("x.npy")).exists());
}

#[test]
fn stdin_and_stdout() {
    let d = Dir::new("stdio");
    let pts: Vec<f32> = seeded(12, 5).iter().map(|&x| x as f32).collect();
    let mut bytes = Vec::new();
    npy::write(&mut bytes, &[4, 3], &pts).unwrap();
    let mut child = bin()
        .args(["rotate", "-i", "-", "--quat", "0,0,1,0", "-o", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write;
        child.stdin.take().unwrap().write_all(&bytes).unwrap();
    }
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let a = npy::parse(&o.stdout, "stdout").unwrap();
    let got = a.data.to_f64();
    for i in 0..4 {
        // 180 degrees about z: (x, y, z) -> (-x, -y, z).
        let p = &pts[3 * i..3 * i + 3];
        assert!(
            max_diff(
                &got[3 * i..3 * i + 3],
                &[-f64::from(p[0]), -f64::from(p[1]), f64::from(p[2])]
            ) < 1e-6
        );
    }
    let _ = d;
}

#[test]
fn outputs_are_never_clobbered() {
    let d = Dir::new("clobber");
    save(
        &d.p("q.npy"),
        &[2, 4],
        &[0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 2.0],
    );
    std::fs::write(d.p("exists.npy"), b"precious").unwrap();
    let o = run(&["normalize", "-i", &d.p("q.npy"), "-o", &d.p("exists.npy")]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("--force"));
    assert_eq!(std::fs::read(d.p("exists.npy")).unwrap(), b"precious");
    let o = run(&[
        "normalize",
        "-i",
        &d.p("q.npy"),
        "-o",
        &d.p("q.npy"),
        "--force",
    ]);
    assert_eq!(
        code(&o),
        2,
        "output equal to input is refused: {}",
        stderr(&o)
    );
    ok(&[
        "normalize",
        "-i",
        &d.p("q.npy"),
        "-o",
        &d.p("exists.npy"),
        "--force",
        "--quiet",
    ]);
    let a = load(&d.p("exists.npy"));
    assert_eq!(
        a.data.to_f64(),
        vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    );
    // --no-sync replaces it the same way, without waiting for the disk.
    save(&d.p("q2.npy"), &[1, 4], &[0.0f32, 0.0, 3.0, 0.0]);
    ok(&[
        "normalize",
        "-i",
        &d.p("q2.npy"),
        "-o",
        &d.p("exists.npy"),
        "--force",
        "--no-sync",
        "--quiet",
    ]);
    assert_eq!(
        load(&d.p("exists.npy")).data.to_f64(),
        vec![0.0, 0.0, 1.0, 0.0]
    );
    // No temporary files are left behind.
    let names: Vec<String> = std::fs::read_dir(&d.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
}

/// With `--status`, a job whose main output cannot be written leaves an
/// existing status file as it was, with no temporary left: `random`
/// stages its status file before it writes the array through the device
/// and renames the status only after; `rotate` (streamed) copies its
/// output to the device before it renames the status file. The ordering
/// of two renamed files is tested in src/cli/stream.rs.
#[test]
fn a_failed_output_leaves_the_status_file_alone() {
    let d = Dir::new("staged");
    save(
        &d.p("p.npy"),
        &[3, 3],
        &[1.0f32, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    );
    // An output whose folder does not exist is refused before any work.
    let missing = d.p("missing/out.npy");
    let o = run(&["random", "--n", "5", "-o", &missing]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
    // A full device (written through, not replaced) fails the write.
    let full = "/dev/full";
    for args in [
        vec!["rotate", "-i", &d.p("p.npy"), "--quat", "0,0,0.6,0.8"],
        vec!["random", "--n", "5"],
    ] {
        std::fs::write(d.p("st.npy"), b"precious").unwrap();
        let status = d.p("st.npy");
        let mut a = args.clone();
        a.extend(["-o", full, "--status", &status, "--force"]);
        let o = run(&a);
        assert_eq!(code(&o), 4, "{}: {}", args[0], stderr(&o));
        assert!(stderr(&o).contains("/dev/full"), "{}", stderr(&o));
        assert_eq!(
            std::fs::read(d.p("st.npy")).unwrap(),
            b"precious",
            "{}: the status file was replaced though the output failed",
            args[0]
        );
        let names: Vec<String> = std::fs::read_dir(&d.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
    }
}

#[test]
fn invalid_elements_strict_and_lenient() {
    let d = Dir::new("invalid");
    let q = [
        0.0f64,
        0.0,
        0.0,
        1.0,
        0.0,
        0.0,
        0.0,
        0.0,
        f64::NAN,
        0.0,
        0.0,
        1.0,
        0.0,
        0.0,
        0.0,
        3.0,
    ];
    save(&d.p("q.npy"), &[4, 4], &q);
    let o = run(&[
        "invert",
        "-i",
        &d.p("q.npy"),
        "-o",
        &d.p("o.npy"),
        "--backend",
        backends()[0],
    ]);
    assert_eq!(code(&o), 3);
    let msg = stderr(&o);
    assert!(
        msg.contains("2 invalid")
            && msg.contains("index 1")
            && msg.contains("zero-norm")
            && msg.contains("q.npy"),
        "{msg}"
    );
    assert!(!Path::new(&d.p("o.npy")).exists());
    for backend in backends() {
        let (out, st) = (
            d.p(&format!("o-{backend}.npy")),
            d.p(&format!("s-{backend}.npy")),
        );
        let o = run(&[
            "invert",
            "-i",
            &d.p("q.npy"),
            "-o",
            &out,
            "--lenient",
            "--status",
            &st,
            "--backend",
            backend,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("non-unit"),
            "warning summary: {}",
            stderr(&o)
        );
        let v = load(&out).data.to_f64();
        assert_eq!(&v[..4], &[0.0, 0.0, 0.0, 1.0]);
        assert!(v[4..12].iter().all(|x| x.is_nan()));
        assert_eq!(&v[12..], &[0.0, 0.0, 0.0, 1.0]);
        match load(&st).data {
            Data::U32(s) => assert_eq!(s, vec![0, 2, 1, 4], "{backend}"),
            other => panic!("status is uint32, got {other:?}"),
        }
    }
}

#[test]
fn bad_files_are_exit_3_with_one_line() {
    let d = Dir::new("badfiles");
    std::fs::write(d.p("text.npy"), b"hello, world").unwrap();
    let mut truncated = Vec::new();
    npy::write(&mut truncated, &[100, 3], &vec![0.0f32; 300]).unwrap();
    truncated.truncate(truncated.len() - 10);
    std::fs::write(d.p("short.npy"), &truncated).unwrap();
    let mut huge = npy::header(&[usize::MAX / 2, 3], npy::Dtype::F32);
    huge.extend([0u8; 64]);
    std::fs::write(d.p("huge.npy"), &huge).unwrap();
    save(&d.p("ints.npy"), &[2, 3], &[1u32, 2, 3, 4, 5, 6]);
    // Hand-made headers: a key given twice; a shape whose bytes overflow.
    for (name, dict) in [
        (
            "twice.npy",
            "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), 'shape': (1, 3), }",
        ),
        (
            "overflow.npy",
            "{'descr': '<f8', 'fortran_order': False, 'shape': (576460752303423489, 4), }",
        ),
    ] {
        let mut bytes = npy_prefix(dict);
        bytes.extend([0u8; 64]);
        std::fs::write(d.p(name), bytes).unwrap();
    }
    save(
        &d.p("q.npy"),
        &[2, 4],
        &[0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    );
    let cases = [
        (d.p("missing.npy"), "cannot read"),
        (d.p("text.npy"), "not a .npy file"),
        (d.p("short.npy"), "shorter than the header"),
        (d.p("huge.npy"), "shape"),
        (d.p("twice.npy"), "key \"shape\" given twice"),
        (d.p("overflow.npy"), "shape overflows"),
        (d.p("ints.npy"), "uint32"),
        (d.p("q.npy"), "does not fit points"),
    ];
    for (file, expect) in cases {
        let o = run(&[
            "rotate",
            "-i",
            &file,
            "--quat",
            "0,0,0,1",
            "-o",
            &d.p("o.npy"),
        ]);
        assert_eq!(code(&o), 3, "{file}: {}", stderr(&o));
        let msg = stderr(&o);
        assert!(
            msg.contains(expect) && msg.lines().count() == 1,
            "{file}: {msg}"
        );
        assert!(!msg.contains("panicked"));
    }
    // A representation mismatch names the file, the shape and the --rep.
    let o = run(&[
        "convert",
        "--from",
        "matrix",
        "--to",
        "quat",
        "-i",
        &d.p("q.npy"),
        "-o",
        &d.p("o.npy"),
    ]);
    assert_eq!(code(&o), 3);
    assert!(
        stderr(&o).contains("(2, 4)") && stderr(&o).contains("--from matrix"),
        "{}",
        stderr(&o)
    );
    // Usage errors are exit 2.
    assert_eq!(code(&run(&["rotate", "-i", &d.p("q.npy")])), 2);
    assert_eq!(code(&run(&["frobnicate"])), 2);
    assert_eq!(
        code(&run(&[
            "rotate",
            "-i",
            "x",
            "--quat",
            "1,2",
            "-o",
            &d.p("o.npy")
        ])),
        2
    );
}

#[test]
fn conversions_compose_invert_normalize() {
    let d = Dir::new("convert");
    let n = 257;
    let qs = unit_quats(n, 9);
    save_raw(&d.p("q.npy"), &[n, 4], &qs, false, false);
    ok(&[
        "convert",
        "--from",
        "quat",
        "--to",
        "matrix",
        "-i",
        &d.p("q.npy"),
        "-o",
        &d.p("m.npy"),
    ]);
    assert_eq!(load(&d.p("m.npy")).shape, vec![n, 3, 3]);
    ok(&[
        "convert",
        "--from",
        "matrix",
        "--to",
        "quat",
        "-i",
        &d.p("m.npy"),
        "-o",
        &d.p("q2.npy"),
    ]);
    let back = load(&d.p("q2.npy")).data.to_f64();
    for (a, b) in qs.chunks(4).zip(back.chunks(4)) {
        let s = if a[3] < 0.0 { -1.0 } else { 1.0 };
        assert!(b[3] >= 0.0, "canonical");
        assert!(max_diff(&a.iter().map(|x| s * x).collect::<Vec<_>>(), b) < 1e-12);
    }
    // compose(q, invert(q)) is the identity, in both representations.
    for rep in ["quat", "matrix"] {
        let src = if rep == "quat" {
            d.p("q.npy")
        } else {
            d.p("m.npy")
        };
        let inv = d.p(&format!("inv-{rep}.npy"));
        let id = d.p(&format!("id-{rep}.npy"));
        ok(&["invert", "--rep", rep, "-i", &src, "-o", &inv]);
        ok(&["compose", "--rep", rep, "-a", &src, "-b", &inv, "-o", &id]);
        let v = load(&id).data.to_f64();
        let ident: Vec<f64> = if rep == "quat" {
            v.chunks(4)
                .flat_map(|q| [q[0], q[1], q[2], q[3].abs()])
                .collect()
        } else {
            v.clone()
        };
        let want: Vec<f64> = if rep == "quat" {
            [0.0, 0.0, 0.0, 1.0].repeat(n)
        } else {
            [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0].repeat(n)
        };
        assert!(max_diff(&ident, &want) < 1e-12, "{rep}");
    }
    // Scalar-first output of convert.
    ok(&[
        "convert",
        "--scalar-first",
        "--from",
        "matrix",
        "--to",
        "quat",
        "-i",
        &d.p("m.npy"),
        "-o",
        &d.p("q_sf.npy"),
    ]);
    let sf = load(&d.p("q_sf.npy")).data.to_f64();
    for (a, b) in back.chunks(4).zip(sf.chunks(4)) {
        assert_eq!([a[3], a[0], a[1], a[2]], [b[0], b[1], b[2], b[3]]);
    }
}

#[test]
fn help_and_version() {
    for cmd in ["rotate", "compose", "invert", "normalize", "convert"] {
        let o = ok(&[cmd, "--help"]);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            text.contains("usage: orient") && text.contains("exit codes"),
            "{cmd}: {text}"
        );
    }
    let o = ok(&["--version"]);
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("orient "));
}

/// Ten million points through `rotate` on the GPU backend (lavapipe in CI).
#[cfg(feature = "gpu")]
#[test]
fn ten_million_points_on_the_gpu() {
    let d = Dir::new("ten-million");
    let n = 10_000_000;
    let pts: Vec<f32> = (0..n * 3)
        .map(|i| ((i % 1000) as f32) * 0.001 - 0.5)
        .collect();
    save(&d.p("p.npy"), &[n, 3], &pts);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let o = run(&[
        "rotate",
        "-i",
        &d.p("p.npy"),
        "--quat",
        &format!("0,0,{h},{h}"),
        "-o",
        &d.p("o.npy"),
        "--backend",
        "gpu",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = load(&d.p("o.npy"));
    assert_eq!(a.shape, vec![n, 3]);
    let Data::F32(v) = a.data else {
        panic!("f32 expected")
    };
    // 90 degrees about z: (x, y, z) -> (-y, x, z).
    for i in (0..n).step_by(9973).chain([n - 1]) {
        let p = &pts[3 * i..3 * i + 3];
        let q = &v[3 * i..3 * i + 3];
        assert!(
            (q[0] + p[1]).abs() < 1e-6 && (q[1] - p[0]).abs() < 1e-6 && (q[2] - p[2]).abs() < 1e-6,
            "{i}"
        );
    }
}

#[test]
fn info_and_demo() {
    let o = ok(&["info", "--json"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with('{') && text.contains("\"devices\"") && text.contains("\"chosen\""),
        "{text}"
    );
    #[cfg(feature = "gpu")]
    assert!(text.contains("\"max_storage_buffer_range\""), "{text}");
    let o = ok(&["demo", "--n", "5000"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for k in orient::Kernel::ALL {
        assert!(
            text.contains(k.spec().name),
            "demo lists {}: {text}",
            k.spec().name
        );
    }
    assert_eq!(code(&run(&["demo", "--n", "many"])), 2);
    // Each has its own help page.
    for (cmd, says) in [("demo", "--kernels"), ("info", "\"chosen\"")] {
        let o = ok(&[cmd, "--help"]);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            text.starts_with(&format!("orient {cmd}:")) && text.contains(says),
            "{text}"
        );
    }
    // A job too large for memory is exit 4 and says so (no abort).
    let o = run(&["demo", "--n", "2^62", "--kernels", "rotate"]);
    assert_eq!(code(&o), 4, "{}", stderr(&o));
    assert!(stderr(&o).contains("out of memory"), "{}", stderr(&o));
}

/// `orient bench --json`: one result per op, size and backend, with
/// bytes/s and the fraction of the ceiling measured in the same run
/// (before and after the runs, the higher of the two)
/// consistent with elements/s and the documented bytes per element; the
/// `sample` op runs on real tracks (its status would fail the run
/// otherwise); the plot is an SVG written through a temporary file.
#[test]
fn bench_json_and_plot() {
    let d = Dir::new("bench");
    let svg = d.p("b.svg");
    std::fs::write(&svg, "old").unwrap();
    let o = ok(&[
        "bench",
        "--ops",
        "rotate_one,sample",
        "--n",
        "1000,2^11",
        "--json",
        "--quiet",
        "--reps",
        "1",
        "--plot",
        &svg,
    ]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let num = |obj: &str, key: &str| -> f64 {
        let at = obj
            .find(&format!("\"{key}\":"))
            .unwrap_or_else(|| panic!("{key} in {obj}"));
        let rest = &obj[at + key.len() + 3..];
        let end = rest.find([',', '}']).unwrap();
        rest[..end].parse().unwrap()
    };
    let ceiling = &text[text.find("\"ceiling\"").unwrap()..];
    let triad = num(ceiling, "triad_gbs");
    assert!(triad > 0.1 && num(&text, "copy_gbs") > 0.1, "{text}");
    // Measured before and after the runs; fractions are of the higher.
    let (before, after) = (
        num(ceiling, "triad_before_gbs"),
        num(ceiling, "triad_after_gbs"),
    );
    assert_eq!(triad, before.max(after), "{ceiling}");
    let mut backends = vec!["cpu", "reference", "auto"];
    if cfg!(feature = "gpu") {
        backends.extend(["gpu-kernel", "gpu-slice", "gpu-e2e"]);
    }
    for (op, bytes) in [("rotate_one", 28.0), ("sample", 24.0)] {
        for n in [1000, 2048] {
            for b in &backends {
                let key = format!("{{\"op\":\"{op}\",\"n\":{n},\"backend\":\"{b}\",");
                assert_eq!(text.matches(&key).count(), 1, "{key} in {text}");
                let obj = &text[text.find(&key).unwrap()..];
                let obj = &obj[..obj.find('}').unwrap() + 1];
                let (eps, gbs) = (num(obj, "elems_per_s"), num(obj, "gbs"));
                assert!(eps.is_finite() && eps > 0.0, "{obj}");
                assert!(
                    (gbs - eps * bytes / 1e9).abs() <= 1e-9 * gbs.max(1.0),
                    "{obj}"
                );
                assert!(
                    (num(obj, "fraction_of_triad") - gbs / triad).abs() < 1e-9,
                    "{obj}"
                );
            }
        }
    }
    assert!(
        text.contains("\"latency\":[") && text.contains("\"compile\":"),
        "{text}"
    );
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.contains("<svg") && plot.contains("sample"), "{plot}");
    assert!(
        std::fs::read_dir(&d.0).unwrap().count() == 1,
        "no temporary left"
    );
    assert_eq!(code(&run(&["bench", "--ops", "nope"])), 2);
    // A rate over no elements means nothing (and the plot's axis is
    // logarithmic): refused before any work.
    let o = run(&["bench", "--ops", "magnitude", "--n", "0,10"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("at least 1"), "{}", stderr(&o));
    for bad in [&["--reps", "0"][..], &["--plot", "-"]] {
        let o = run(&[&["bench", "--ops", "magnitude", "--n", "10"][..], bad].concat());
        assert_eq!(code(&o), 2, "{bad:?}: {}", stderr(&o));
    }
    let o = ok(&["bench", "--help"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("--reps") && text.contains("rigid_quat_one"),
        "{text}"
    );
    assert_eq!(
        code(&run(&[
            "bench",
            "--ops",
            "sample",
            "--plot",
            &d.0.to_string_lossy()
        ])),
        2
    );
}

/// A loader with no usable driver: `--backend gpu` fails with exit 4 and
/// says how to fix it; `auto` falls back to the CPU with a one-line notice.
#[cfg(feature = "gpu")]
#[test]
fn no_driver_fails_gpu_and_auto_falls_back() {
    let d = Dir::new("nodriver");
    // Large enough that `auto` tries the GPU (small jobs never start Vulkan).
    let n = 5000;
    save(
        &d.p("p.npy"),
        &[n, 3],
        &[1.0f32, 0.0, 0.0, 0.0, 1.0, 0.0].repeat(n / 2),
    );
    let with_driver = |driver: &str, backend: &str, out: &str| {
        bin()
            .env("VK_DRIVER_FILES", driver)
            .env("VK_ICD_FILENAMES", driver)
            .args([
                "rotate",
                "-i",
                &d.p("p.npy"),
                "--quat",
                "0,0,1,0",
                "-o",
                out,
                "--backend",
                backend,
            ])
            .output()
            .unwrap()
    };
    let cmd = |backend: &str, out: &str| with_driver(&d.p("no-such-driver.json"), backend, out);
    let o = cmd("gpu", &d.p("gpu.npy"));
    assert_eq!(code(&o), 4, "{}", stderr(&o));
    let msg = stderr(&o);
    assert!(
        msg.contains("mesa-vulkan-drivers") && msg.contains("--backend cpu"),
        "{msg}"
    );
    assert_eq!(msg.lines().count(), 1, "{msg}");
    assert!(!Path::new(&d.p("gpu.npy")).exists());
    let o = cmd("auto", &d.p("auto.npy"));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o).lines().count(), 1, "one notice: {}", stderr(&o));
    assert!(stderr(&o).contains("using the CPU"));
    assert_eq!(
        load(&d.p("auto.npy")).data.to_f64(),
        [-1.0, 0.0, 0.0, 0.0, -1.0, 0.0].repeat(n / 2)
    );
    // A damaged driver manifest: bookworm's loader reports it as host
    // memory run out, which the message then explains (a loader that
    // skips the file finds no driver instead).
    let damaged = d.p("damaged.json");
    std::fs::write(&damaged, "{\"file_format_version\": \"1.0.0\", \"ICD\": {").unwrap();
    let o = with_driver(&damaged, "gpu", &d.p("damaged.npy"));
    assert_eq!(code(&o), 4, "{}", stderr(&o));
    let msg = stderr(&o);
    assert!(
        msg.contains("VK_DRIVER_FILES") || msg.contains("mesa-vulkan-drivers"),
        "{msg}"
    );
    assert!(
        !msg.contains("out of memory") || msg.contains("manifest it cannot parse"),
        "{msg}"
    );
    assert_eq!(msg.lines().count(), 1, "{msg}");
    assert!(!Path::new(&d.p("damaged.npy")).exists());
}

/// Ctrl-C, SIGTERM or SIGHUP while waiting for input: exit 130 and
/// nothing written.
#[test]
fn interrupt_while_reading_stdin() {
    for signal in ["-INT", "-TERM", "-HUP"] {
        interrupt_while_reading_stdin_by(signal);
    }
}

fn interrupt_while_reading_stdin_by(signal: &str) {
    let d = Dir::new(&format!("interrupt-stdin{signal}"));
    let mut child = bin()
        .args([
            "rotate",
            "-i",
            "-",
            "--quat",
            "0,0,0,1",
            "-o",
            &d.p("o.npy"),
        ])
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let _stdin = child.stdin.take(); // held open: the command waits for data
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert!(Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap()
        .success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(code(&o), 130, "{signal}: {}", stderr(&o));
    assert!(stderr(&o).contains("interrupted"));
    assert_eq!(std::fs::read_dir(&d.0).unwrap().count(), 0);
}

/// Ctrl-C at some point of a large job: either it stopped (exit 130, only
/// the inputs remain, no temporary file) or it had finished (exit 0, the
/// whole output). Never a partial file.
#[test]
fn interrupt_never_leaves_partial_output() {
    let d = Dir::new("interrupt");
    let n = 6_000_000;
    save(&d.p("p.npy"), &[n, 3], &vec![0.5f32; n * 3]);
    save(&d.p("q.npy"), &[n, 4], &[0.0f32, 0.0, 0.0, 1.0].repeat(n));
    for delay_ms in [150, 400, 700] {
        let _ = std::fs::remove_file(d.p("o.npy"));
        let child = bin()
            .args([
                "rotate",
                "-i",
                &d.p("p.npy"),
                "--rotations",
                &d.p("q.npy"),
                "-o",
                &d.p("o.npy"),
                "--backend",
                "reference",
            ])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        let _ = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status();
        let o = child.wait_with_output().unwrap();
        let names: Vec<String> = std::fs::read_dir(&d.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        match code(&o) {
            130 => assert_eq!(names.len(), 2, "only the inputs remain: {names:?}"),
            0 => {
                assert_eq!(names.len(), 3, "{names:?}");
                assert_eq!(load(&d.p("o.npy")).shape, vec![n, 3]);
            }
            c => panic!("exit {c}: {}", stderr(&o)),
        }
    }
}

/// An output named by another spelling, a link or a device: `--status`
/// and `-o` naming one file by two spellings, or `-o` a hard link to an
/// input, are refused; a dangling symbolic link is not replaced; a link
/// to a file is kept and its target replaced, with the target's
/// permissions; a named pipe (as `/dev/null` or `/dev/stdout` would be)
/// is written through, never replaced, and not named twice; a block
/// device is refused; a file name near the 255-byte limit still gets its
/// temporary file.
#[test]
fn outputs_by_other_spellings_links_and_pipes() {
    use std::os::unix::fs::{FileTypeExt, PermissionsExt};
    let d = Dir::new("spellings");
    save(
        &d.p("q.npy"),
        &[2, 4],
        &[0.0f32, 0.0, 0.0, 2.0, 0.0, 3.0, 0.0, 0.0],
    );
    let normalized = vec![0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0];
    let q = d.p("q.npy");
    let dotted = format!("{}/./o.npy", d.0.display());
    let o = run(&[
        "normalize",
        "-i",
        &q,
        "-o",
        &d.p("o.npy"),
        "--status",
        &dotted,
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("same file"), "{}", stderr(&o));
    std::fs::hard_link(&q, d.p("h.npy")).unwrap();
    let o = run(&["normalize", "-i", &q, "-o", &d.p("h.npy"), "--force"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("also an input"), "{}", stderr(&o));
    std::os::unix::fs::symlink("nowhere.npy", d.p("dangling.npy")).unwrap();
    let dangling = d.p("dangling.npy");
    for force in [&[][..], &["--force"][..]] {
        let o = run(&[&["normalize", "-i", &q, "-o", &dangling][..], force].concat());
        assert_eq!(code(&o), 2, "{}", stderr(&o));
        assert!(
            stderr(&o).contains("symbolic link to nothing"),
            "{}",
            stderr(&o)
        );
        let kind = std::fs::symlink_metadata(d.p("dangling.npy")).unwrap();
        assert!(kind.file_type().is_symlink());
    }
    std::fs::write(d.p("target.npy"), b"old").unwrap();
    std::fs::set_permissions(d.p("target.npy"), std::fs::Permissions::from_mode(0o600)).unwrap();
    std::os::unix::fs::symlink("target.npy", d.p("link.npy")).unwrap();
    ok(&[
        "normalize",
        "-i",
        &q,
        "-o",
        &d.p("link.npy"),
        "--force",
        "--quiet",
    ]);
    let link = std::fs::symlink_metadata(d.p("link.npy")).unwrap();
    assert!(link.file_type().is_symlink(), "the link is kept");
    assert_eq!(load(&d.p("target.npy")).data.to_f64(), normalized);
    let mode = std::fs::metadata(d.p("target.npy"))
        .unwrap()
        .permissions()
        .mode();
    assert_eq!(
        mode & 0o777,
        0o600,
        "the replaced file's permissions are kept"
    );
    // A named pipe: written through (no --force needed: nothing is replaced).
    let fifo = d.p("pipe");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    ok(&["normalize", "-i", &q, "-o", &fifo, "--quiet"]);
    let bytes = reader.join().unwrap();
    assert_eq!(
        npy::parse(&bytes, "pipe").unwrap().data.to_f64(),
        normalized
    );
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    // One stream named twice, by two spellings, is refused before anything
    // is written (two arrays would run together in it).
    let dotted_fifo = format!("{}/./pipe", d.0.display());
    for (out, status) in [(&fifo[..], &dotted_fifo[..]), ("-", "/dev/stdout")] {
        let o = run(&["normalize", "-i", &q, "-o", out, "--status", status]);
        assert_eq!(code(&o), 2, "{out} {status}: {}", stderr(&o));
        assert!(o.stdout.is_empty());
    }
    // A block device is never written (a mistyped disk), with or without --force.
    let blk = d.p("blk");
    if Command::new("mknod")
        .args([&blk, "b", "7", "250"])
        .status()
        .is_ok_and(|s| s.success())
    {
        for force in [&[][..], &["--force"][..]] {
            let o = run(&[&["normalize", "-i", &q, "-o", &blk][..], force].concat());
            assert_eq!(code(&o), 2, "{}", stderr(&o));
            assert!(stderr(&o).contains("block device"), "{}", stderr(&o));
        }
        std::fs::remove_file(&blk).unwrap();
    }
    let long = d.p(&format!("{}.npy", "a".repeat(250)));
    ok(&["normalize", "-i", &q, "-o", &long, "--quiet"]);
    assert_eq!(load(&long).data.to_f64(), normalized);
    let names = d.names();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
}

/// Inputs that are streams: `/dev/stdin` and a named pipe are read like
/// `-`, as far as the header says; stdin named for two inputs is refused
/// before any work.
#[test]
fn inputs_from_pipes() {
    let d = Dir::new("pipes");
    save(
        &d.p("q.npy"),
        &[2, 4],
        &[0.0f32, 0.0, 0.0, 2.0, 0.0, 3.0, 0.0, 0.0],
    );
    let bytes = std::fs::read(d.p("q.npy")).unwrap();
    let normalized = vec![0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0];
    let o = within_a_minute(
        &[
            "normalize",
            "-i",
            "/dev/stdin",
            "-o",
            &d.p("a.npy"),
            "--quiet",
        ],
        Some(&bytes),
        false,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(load(&d.p("a.npy")).data.to_f64(), normalized);
    let fifo = d.p("in-pipe");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let writer = {
        let (fifo, bytes) = (fifo.clone(), bytes.clone());
        std::thread::spawn(move || std::fs::write(fifo, bytes).unwrap())
    };
    ok(&["normalize", "-i", &fifo, "-o", &d.p("b.npy"), "--quiet"]);
    writer.join().unwrap();
    assert_eq!(load(&d.p("b.npy")).data.to_f64(), normalized);
    let o = run(&["compose", "-a", "-", "-b", "-", "-o", &d.p("c.npy")]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("one input only"), "{}", stderr(&o));
    // One stream by two names, refused before anything is read.
    let c = d.p("c.npy");
    let o = within_a_minute(
        &["compose", "-a", "-", "-b", "/dev/stdin", "-o", &c],
        Some(&bytes),
        false,
    );
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("are one stream"), "{}", stderr(&o));
    let fifo_again = d.0.join(".").join("in-pipe");
    let o = run(&[
        "compose",
        "-a",
        &fifo,
        "-b",
        fifo_again.to_str().unwrap(),
        "-o",
        &c,
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("are one stream"), "{}", stderr(&o));
    // Stdin is read no further than its array: a second reader of the
    // same stdin (a file here, its offset shared) gets the next one.
    save(&d.p("other.npy"), &[1, 4], &[0.0f32, 2.0, 0.0, 0.0]);
    let two = d.p("two.npy");
    std::fs::write(
        &two,
        [bytes.clone(), std::fs::read(d.p("other.npy")).unwrap()].concat(),
    )
    .unwrap();
    let stdin = std::fs::File::open(&two).unwrap();
    for (name, want) in [
        ("s1.npy", normalized.clone()),
        ("s2.npy", vec![0.0, 1.0, 0.0, 0.0]),
    ] {
        let o = bin()
            .args(["normalize", "-i", "-", "-o", &d.p(name), "--quiet"])
            .stdin(stdin.try_clone().unwrap())
            .output()
            .unwrap();
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert_eq!(load(&d.p(name)).data.to_f64(), want);
    }

    // A stream is read as far as its header says, and no further: an
    // endless one ends at its first bytes or after the array.
    let out = d.p("d.npy");
    let o = within_a_minute(&["normalize", "-i", "/dev/zero", "-o", &out], None, false);
    assert_eq!(code(&o), 3, "{}", stderr(&o));
    assert!(stderr(&o).contains("bad magic"), "{}", stderr(&o));
    let o = within_a_minute(
        &["normalize", "-i", "-", "-o", &out, "--quiet"],
        Some(&bytes),
        true,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(load(&out).data.to_f64(), normalized);
    // A header whose data cannot be held, and one whose data is short.
    // A bad stream on stdin (followed by zeros when `endless`): its exit
    // code and the words of its message.
    let refused = |input: &[u8], endless: bool, exit, words: &str| {
        let o = within_a_minute(
            &["normalize", "-i", "-", "-o", &d.p("e.npy")],
            Some(input),
            endless,
        );
        assert_eq!(code(&o), exit, "{}", stderr(&o));
        assert!(stderr(&o).contains(words), "{}", stderr(&o));
    };
    let huge =
        npy_prefix("{'descr': '<f4', 'fortran_order': False, 'shape': (1000000000000000, 4), }");
    refused(&huge, true, 4, "out of memory");
    // A header longer than any array's is refused before it is read.
    let long_header = [&npy::MAGIC[..], &[2, 0], &(1u32 << 31).to_le_bytes()].concat();
    refused(&long_header, true, 3, "header length 2147483648 exceeds");
    refused(
        &bytes[..bytes.len() - 4],
        false,
        3,
        "needs 32 bytes, found 28",
    );
}

/// Runs orient with `head` (when given) on its stdin, followed by zeros
/// until orient stops reading when `endless`; fails if it takes more than
/// a minute.
fn within_a_minute(args: &[&str], head: Option<&[u8]>, endless: bool) -> std::process::Output {
    use std::io::Write as _;
    let mut child = bin()
        .args(args)
        .stdin(if head.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let writer = child.stdin.take().map(|mut stdin| {
        let head = head.unwrap_or_default().to_vec();
        std::thread::spawn(move || {
            // Endless, it ends when orient closes its end (a broken pipe).
            if stdin.write_all(&head).is_ok() && endless {
                while stdin.write_all(&[0u8; 1 << 16]).is_ok() {}
            }
        })
    });
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > std::time::Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("orient {args:?} still reading after a minute");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    if let Some(w) = writer {
        w.join().unwrap();
    }
    o
}

/// Arguments that are not UTF-8, numbers that are not finite or overflow
/// float32, and jobs too large for memory: one line, the right exit code,
/// no panic or abort.
#[test]
fn odd_arguments_and_sizes() {
    use std::os::unix::ffi::OsStrExt;
    let d = Dir::new("odd");
    save(&d.p("q.npy"), &[3, 4], &[0.0f32, 0.0, 0.0, 1.0].repeat(3));
    save(
        &d.p("big.npy"),
        &[3, 4],
        &[1e300f64, 0.0, 0.0, 1.0].repeat(3),
    );
    let raw = std::ffi::OsStr::from_bytes(b"\xff.npy");
    let o = bin()
        .args(["normalize".as_ref(), "-i".as_ref(), raw])
        .args(["-o", &d.p("x.npy")])
        .output()
        .unwrap();
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("argument 3 is not valid UTF-8"),
        "{}",
        stderr(&o)
    );
    let q = d.p("q.npy");
    let cases: [(&[&str], i32, &str); 4] = [
        (
            &["rotate", "-i", &q, "--quat", "1e400,0,0,1"],
            2,
            "finite numbers",
        ),
        (
            &["power", "-i", &q, "--t", "1e39"],
            3,
            "--t (a value beyond float32's range",
        ),
        (
            &["normalize", "-i", &d.p("big.npy"), "--dtype", "f32"],
            3,
            "big.npy (a value beyond float32's range",
        ),
        (&["random", "--n", "1000000000000"], 4, "out of memory"),
    ];
    for (args, want, text) in cases {
        let out = d.p("x.npy");
        let o = bin().args(args).args(["-o", &out]).output().unwrap();
        assert_eq!(code(&o), want, "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(text), "{args:?}: {}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    }
    assert_eq!(d.names(), ["big.npy", "q.npy"]);
}

/// Arguments are read once, left to right: the word after an option that
/// takes a value is that value, whatever it looks like, so a flag's name
/// there is a file name and never turns the flag on, and `-h` there is
/// not a request for help. An input is never overwritten, whatever its
/// name. An option given twice, an empty value or a malformed count is a
/// usage error before any work.
#[test]
fn arguments_are_read_left_to_right() {
    let d = Dir::new("args");
    let pts = [1.0f32, 0.0, 0.0, 0.0, 1.0, 0.0];
    let want: Vec<f64> = pts.iter().map(|&x| f64::from(x)).collect();
    save(&d.p("--in.npy"), &[2, 3], &pts);
    save(&d.p("p.npy"), &[2, 3], &pts);
    let orient = |args: &[&str]| bin().current_dir(&d.0).args(args).output().unwrap();
    let rotate = ["rotate", "-i", "p.npy", "--quat", "0,0,0,1"];
    // An input whose name starts with `--` is still an input.
    let own = ["rotate", "-i", "--in.npy", "--quat", "0,0,0,1", "--force"];
    for extra in [
        &["-o", "--in.npy"][..],
        &["-o", "o.npy", "--status", "--in.npy"],
    ] {
        let o = orient(&[&own[..], extra].concat());
        assert_eq!(code(&o), 2, "{extra:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("inputs are never overwritten"),
            "{}",
            stderr(&o)
        );
    }
    assert_eq!(load(&d.p("--in.npy")).data.to_f64(), want);
    // A file named `--force`: written, and replaced only with the flag
    // (refused without it below).
    let o = orient(&[&rotate[..], &["-o", "--force"]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(load(&d.p("--force")).data.to_f64(), want);
    let o = orient(&[&rotate[..], &["-o=--force", "--force"]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // `-h` as a value is a file name, not a request for help.
    let o = orient(&[&rotate[..], &["-o", "-h"]].concat());
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(o.stdout.is_empty());
    assert_eq!(load(&d.p("-h")).data.to_f64(), want);
    // Usage errors (2) before any work, even where the work would fail
    // on an invalid element (3): nothing is written. After -o,
    // `--scalar-first` is the output's name: the word after it is left
    // over, and the quaternion is never read as w,x,y,z.
    let with = |extra: &[&'static str]| [&rotate[..], extra].concat();
    for (args, text) in [
        (
            with(&["-o", "--scalar-first", "o.npy"]),
            "unexpected argument \"o.npy\"",
        ),
        (with(&["-o", "--force"]), "pass --force to replace it"),
        (
            with(&["-o", "a.npy", "-o", "b.npy"]),
            "-o is given more than once",
        ),
        (with(&["-o", ""]), "-o needs a value, got an empty one"),
        (
            vec!["rotate", "-i", "p.npy", "--quat", "0,0,0,0", "-o="],
            "-o needs a value, got an empty one",
        ),
        (with(&["-o"]), "-o needs a value"),
        (
            vec!["rotate", "-i", "p.npy", "--quat=", "-o", "a.npy"],
            "--quat needs a value",
        ),
        (
            vec!["random", "--n", "_10_", "-o", "a.npy"],
            "\"_10_\" is not a count",
        ),
        (
            vec!["random", "--n", "1__0", "-o", "a.npy"],
            "\"1__0\" is not a count",
        ),
    ] {
        let o = orient(&args);
        assert_eq!(code(&o), 2, "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(text), "{args:?}: {}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    }
    assert_eq!(d.names(), ["--force", "--in.npy", "-h", "p.npy"]);
    // Options before the command, values and all.
    ok(&[
        "random",
        "--n",
        "1_000",
        "--seed",
        "7",
        "-o",
        &d.p("r1.npy"),
    ]);
    ok(&["--seed", "7", "--n", "1000", "random", "-o", &d.p("r2.npy")]);
    assert_eq!(
        std::fs::read(d.p("r1.npy")).unwrap(),
        std::fs::read(d.p("r2.npy")).unwrap()
    );
    // `orient help CMD` is `orient CMD --help`.
    let h = ok(&["help", "rotate"]);
    assert_eq!(h.stdout, ok(&["rotate", "--help"]).stdout);
    assert_eq!(h.stdout, ok(&["--backend", "cpu", "help", "rotate"]).stdout);
    assert_eq!(ok(&["--quiet", "help"]).stdout, ok(&["--help"]).stdout);
    assert!(String::from_utf8_lossy(&h.stdout).contains("--quat"));
}

/// Stdin read from the output's file, or stdout written to an input's
/// file, is that file by another name: refused (exit 2) before any work,
/// the file unchanged. So are an output ending in `/` and one inside a
/// file, each with its own reason.
#[test]
fn stdin_and_stdout_redirected_to_an_input_are_refused() {
    let d = Dir::new("redirected");
    let p = d.p("in.npy");
    save(&p, &[2, 3], &[1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let before = std::fs::read(&p).unwrap();
    let args = ["rotate", "--quat", "0,0,0.6,0.8", "--backend", "cpu"];
    let o = bin()
        .args(args)
        .args(["-i", "-", "-o", &p, "--force"])
        .stdin(std::fs::File::open(&p).unwrap())
        .output()
        .unwrap();
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("also an input (stdin)"),
        "{}",
        stderr(&o)
    );
    let rw = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(&p)
        .unwrap();
    let o = bin()
        .args(args)
        .args(["-i", &p, "-o", "-"])
        .stdout(rw)
        .output()
        .unwrap();
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("is the file of input"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(&p).unwrap(), before);
    // Stdout to another file is written as ever.
    let other = std::fs::File::create(d.p("other.npy")).unwrap();
    let o = bin()
        .args(args)
        .args(["-i", &p, "-o", "-"])
        .stdout(other)
        .output()
        .unwrap();
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert_eq!(load(&d.p("other.npy")).shape, [2, 3]);
    for (out, why) in [
        (d.p("new/"), "names a folder"),
        (format!("{p}/x.npy"), "is not a folder"),
        (d.p("missing/x.npy"), "does not exist"),
    ] {
        let o = run(&[&args[..], &["-i", &p, "-o", &out]].concat());
        assert_eq!(code(&o), 2, "{out}: {}", stderr(&o));
        assert!(stderr(&o).contains(why), "{out}: {}", stderr(&o));
    }
    assert!(!std::path::Path::new(&d.p("new")).exists());
}

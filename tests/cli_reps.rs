//! The real `orient` binary with every rotation representation: `convert`
//! in every direction, `--degrees`, `--unwrap`, `--orthonormalize`, `--rep`
//! on the rotation commands (rigid transforms included), `magnitude`,
//! `distance` and `random`.

mod support;

use support::*;

use orient::npy;
use orient::rep::{ConvertOptions, EulerSeq, Rep};
use orient::{Backend, Engine};

fn fails(args: &[&str], code: i32, needle: &str) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "orient {args:?}: {err}");
    assert!(
        err.contains(needle),
        "orient {args:?}: {err:?} lacks {needle:?}"
    );
    // One line (besides the CPU-only build's fallback notice).
    let lines = err
        .lines()
        .filter(|l| !l.contains("no GPU backend"))
        .count();
    assert_eq!(lines, 1, "{err}");
}

fn load(path: &str) -> (Vec<usize>, Vec<f64>) {
    let a = npy::read_path(path).unwrap();
    (a.shape.clone(), a.data.to_f64())
}

fn reference(from: Rep, to: Rep, degrees: bool, v: &[f64]) -> Vec<f64> {
    let e = Engine::new(Backend::Reference).unwrap();
    let o = ConvertOptions {
        degrees,
        ..Default::default()
    };
    e.convert_vec(from, to, &o, v).unwrap().0
}

fn shape_of(rep: Rep, n: usize) -> Vec<usize> {
    match rep {
        Rep::Matrix => vec![n, 3, 3],
        r => vec![n, r.elem().width()],
    }
}

#[test]
fn convert_every_direction_matches_the_library() {
    let d = Dir::new("convert");
    let n = 50;
    ok(&[
        "random",
        "--n",
        "50",
        "--seed",
        "5",
        "--dtype",
        "f64",
        "-o",
        &d.p("q.npy"),
    ]);
    let (shape, q) = load(&d.p("q.npy"));
    assert_eq!(shape, vec![n, 4]);
    let mut reps = vec![Rep::Quat, Rep::Matrix, Rep::Rotvec, Rep::AxisAngle];
    reps.extend(["ZYX", "zxz"].map(|s| Rep::Euler(s.parse().unwrap())));
    for &from in &reps {
        let src = d.p(&format!("in-{}.npy", from.name()));
        save(
            &src,
            &shape_of(from, n),
            &reference(Rep::Quat, from, true, &q),
        );
        for &to in &reps {
            let out = d.p(&format!("{}-{}.npy", from.name(), to.name()));
            let (f, t) = (from.name(), to.name());
            ok(&[
                "convert",
                "--degrees",
                "--from",
                &f,
                "--to",
                &t,
                "-i",
                &src,
                "-o",
                &out,
                "--quiet",
            ]);
            let (s, got) = load(&out);
            assert_eq!(s, shape_of(to, n));
            let want = reference(Rep::Quat, to, true, &q);
            assert!(max_diff(&got, &want) < 1e-9, "{f} -> {t}");
        }
    }
}

#[test]
fn random_is_seeded_uniform_and_canonical() {
    let d = Dir::new("random");
    ok(&["random", "--n", "20000", "--seed", "1", "-o", &d.p("a.npy")]);
    ok(&["random", "--n", "20000", "--seed", "1", "-o", &d.p("b.npy")]);
    let a = npy::read_path(&d.p("a.npy")).unwrap();
    assert_eq!(a.data.dtype(), npy::Dtype::F32);
    let (_, va) = load(&d.p("a.npy"));
    let (_, vb) = load(&d.p("b.npy"));
    assert_eq!(va, vb);
    // Uniform over SO(3): E[w^2] = 1/4 per component, and w >= 0.
    let mut m = [0.0f64; 4];
    for q in va.chunks(4) {
        assert!(q[3] >= 0.0);
        for k in 0..4 {
            m[k] += q[k] * q[k] / 20000.0;
        }
    }
    assert!(m.iter().all(|x| (x - 0.25).abs() < 0.01), "{m:?}");
    ok(&[
        "random",
        "--n",
        "3",
        "--rep",
        "euler:XYZ",
        "--dtype",
        "f64",
        "-o",
        &d.p("e.npy"),
    ]);
    assert_eq!(load(&d.p("e.npy")).0, vec![3, 3]);
    fails(&["random", "--n", "x", "-o", &d.p("z.npy")], 2, "--n");
    fails(
        &["random", "--n", "3", "--rep", "rigid", "-o", &d.p("z.npy")],
        2,
        "--rep",
    );
}

#[test]
fn rigid_transforms_compose_invert_and_apply() {
    let d = Dir::new("rigid");
    let n = 20;
    ok(&[
        "random",
        "--n",
        "20",
        "--seed",
        "2",
        "--rep",
        "matrix",
        "--dtype",
        "f64",
        "-o",
        &d.p("r.npy"),
    ]);
    let (_, r) = load(&d.p("r.npy"));
    let t: Vec<f64> = (0..n * 3).map(|k| (k as f64 * 0.37).sin() * 5.0).collect();
    let mut t44 = Vec::new();
    let mut t34 = Vec::new();
    for i in 0..n {
        for row in 0..3 {
            let e = [
                r[i * 9 + row * 3],
                r[i * 9 + row * 3 + 1],
                r[i * 9 + row * 3 + 2],
                t[i * 3 + row],
            ];
            t44.extend(e);
            t34.extend(e);
        }
        t44.extend([0.0, 0.0, 0.0, 1.0]);
    }
    save(&d.p("t44.npy"), &[n, 4, 4], &t44);
    save(&d.p("t34.npy"), &[n, 3, 4], &t34);
    let mat = |v: &[f64], i: usize, rows: usize| -> [[f64; 4]; 4] {
        let mut m = [
            [0.0, 0.0, 0.0, 0.0],
            [0.0; 4],
            [0.0; 4],
            [0.0, 0.0, 0.0, 1.0],
        ];
        for (rr, row) in m.iter_mut().enumerate().take(rows.min(3)) {
            row.copy_from_slice(&v[i * rows * 4 + rr * 4..i * rows * 4 + rr * 4 + 4]);
        }
        m
    };
    let mul = |a: [[f64; 4]; 4], b: [[f64; 4]; 4]| -> [[f64; 4]; 4] {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..4).map(|k| a[i][k] * b[k][j]).sum()))
    };
    ok(&[
        "compose",
        "--rep",
        "rigid",
        "-a",
        &d.p("t44.npy"),
        "-b",
        &d.p("t34.npy"),
        "-o",
        &d.p("c.npy"),
    ]);
    ok(&[
        "invert",
        "--rep",
        "rigid",
        "-i",
        &d.p("t34.npy"),
        "-o",
        &d.p("i.npy"),
    ]);
    let (cs, c) = load(&d.p("c.npy"));
    let (is, inv) = load(&d.p("i.npy"));
    assert_eq!((cs, is), (vec![n, 4, 4], vec![n, 3, 4]));
    for i in 0..n {
        let a = mat(&t44, i, 4);
        let want = mul(a, a);
        let got = mat(&c, i, 4);
        assert!(max_diff(got.as_flattened(), want.as_flattened()) < 1e-12);
        // T^-1 T = I.
        let id = mul(mat(&inv, i, 3), a);
        let eye = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        assert!(max_diff(id.as_flattened(), eye.as_flattened()) < 1e-12);
    }
    // rotate applies R p + t.
    let p: Vec<f64> = (0..n * 3).map(|k| (k as f64 * 0.11).cos()).collect();
    save(&d.p("p.npy"), &[n, 3], &p);
    ok(&[
        "rotate",
        "--rep",
        "rigid",
        "-i",
        &d.p("p.npy"),
        "--rotations",
        &d.p("t44.npy"),
        "-o",
        &d.p("o.npy"),
    ]);
    let (_, o) = load(&d.p("o.npy"));
    for i in 0..n {
        let m = mat(&t44, i, 4);
        for row in 0..3 {
            let want: f64 = (0..3).map(|k| m[row][k] * p[i * 3 + k]).sum::<f64>() + m[row][3];
            assert!((o[i * 3 + row] - want).abs() < 1e-12);
        }
    }
    // A 4x4 with a wrong bottom row, and a shape that fits neither.
    let mut bad = t44.clone();
    bad[14] = 0.5;
    save(&d.p("bad.npy"), &[n, 4, 4], &bad);
    fails(
        &[
            "invert",
            "--rep",
            "rigid",
            "-i",
            &d.p("bad.npy"),
            "-o",
            &d.p("x.npy"),
        ],
        3,
        "bottom row",
    );
    fails(
        &[
            "invert",
            "--rep",
            "rigid",
            "-i",
            &d.p("r.npy"),
            "-o",
            &d.p("x.npy"),
        ],
        3,
        "(N, 4, 4), (N, 3, 4)",
    );
    fails(
        &[
            "rotate",
            "--rep",
            "rigid",
            "-i",
            &d.p("p.npy"),
            "--rotations",
            &d.p("t44.npy"),
            "--translation",
            "1,2,3",
            "-o",
            &d.p("x.npy"),
        ],
        2,
        "translations",
    );
}

#[test]
fn magnitude_distance_and_other_reps_in_commands() {
    let d = Dir::new("angles");
    // 90 degrees about z, as Euler angles in degrees.
    save(&d.p("e.npy"), &[2, 3], &[90.0, 0.0, 0.0, 0.0, 0.0, 30.0]);
    ok(&[
        "magnitude",
        "--rep",
        "euler:zyx",
        "--degrees",
        "-i",
        &d.p("e.npy"),
        "-o",
        &d.p("m.npy"),
    ]);
    let (s, m) = load(&d.p("m.npy"));
    assert_eq!(s, vec![2]);
    assert!(max_diff(&m, &[90.0, 30.0]) < 1e-12, "{m:?}");
    ok(&[
        "distance",
        "--rep",
        "euler:zyx",
        "--degrees",
        "-a",
        &d.p("e.npy"),
        "-b",
        &d.p("e.npy"),
        "-o",
        &d.p("z.npy"),
    ]);
    assert!(load(&d.p("z.npy")).1.iter().all(|&x| x.abs() < 1e-12));
    // compose in Euler angles: zyx(90,0,0) * zyx(90,0,0) = zyx(180,0,0).
    save(&d.p("one.npy"), &[3], &[90.0, 0.0, 0.0]);
    ok(&[
        "compose",
        "--rep",
        "euler:zyx",
        "--degrees",
        "-a",
        &d.p("one.npy"),
        "-b",
        &d.p("one.npy"),
        "-o",
        &d.p("two.npy"),
    ]);
    let (s, two) = load(&d.p("two.npy"));
    assert_eq!(s, vec![3]);
    assert!(max_diff(&two, &[180.0, 0.0, 0.0]) < 1e-9, "{two:?}");
    // invert and normalize in rotvec and axis-angle.
    save(&d.p("rv.npy"), &[1, 3], &[0.0, 0.0, 1.0]);
    ok(&[
        "invert",
        "--rep",
        "rotvec",
        "-i",
        &d.p("rv.npy"),
        "-o",
        &d.p("rvi.npy"),
    ]);
    assert!(max_diff(&load(&d.p("rvi.npy")).1, &[0.0, 0.0, -1.0]) < 1e-12);
    save(&d.p("aa.npy"), &[1, 4], &[0.0, 0.0, 2.0, 0.5]);
    ok(&[
        "normalize",
        "--rep",
        "axis-angle",
        "-i",
        &d.p("aa.npy"),
        "-o",
        &d.p("aan.npy"),
        "--quiet",
    ]);
    assert!(max_diff(&load(&d.p("aan.npy")).1, &[0.0, 0.0, 1.0, 0.5]) < 1e-12);
}

#[test]
fn gimbal_unwrap_orthonormalize_and_errors() {
    let d = Dir::new("euler");
    // Gimbal lock warns (bit 64) but succeeds; the status file says so.
    save(
        &d.p("g.npy"),
        &[1, 3],
        &[0.3, std::f64::consts::FRAC_PI_2, 0.2],
    );
    let o = ok(&[
        "convert",
        "--from",
        "euler:XYZ",
        "--to",
        "euler:XYZ",
        "-i",
        &d.p("g.npy"),
        "-o",
        &d.p("g2.npy"),
        "--status",
        &d.p("st.npy"),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("gimbal lock"));
    let st = npy::read_path(&d.p("st.npy")).unwrap().data.to_f64();
    assert_eq!(st, vec![64.0]);
    let (_, g2) = load(&d.p("g2.npy"));
    assert!(
        max_diff(&g2, &[0.5, std::f64::consts::FRAC_PI_2, 0.0]) < 1e-12,
        "{g2:?}"
    );
    // --unwrap: a spin about x through ±180 stays continuous.
    let rows: Vec<f64> = (0..30)
        .flat_map(|k| [170.0 + 2.0 * k as f64, 10.0, 5.0])
        .collect();
    save(&d.p("spin.npy"), &[30, 3], &rows);
    ok(&[
        "convert",
        "--degrees",
        "--from",
        "euler:xyz",
        "--to",
        "euler:xyz",
        "--unwrap",
        "-i",
        &d.p("spin.npy"),
        "-o",
        &d.p("u.npy"),
    ]);
    assert!(max_diff(&load(&d.p("u.npy")).1, &rows) < 1e-9);
    ok(&[
        "convert",
        "--degrees",
        "--from",
        "euler:xyz",
        "--to",
        "euler:xyz",
        "-i",
        &d.p("spin.npy"),
        "-o",
        &d.p("w.npy"),
    ]);
    assert!(load(&d.p("w.npy")).1.iter().all(|x| x.abs() <= 180.0));
    // --orthonormalize: svd (default) projects, none keeps, reflection fails.
    save(
        &d.p("shear.npy"),
        &[3, 3],
        &[1.01, 0.1, 0.0, 0.0, 1.01, 0.0, 0.0, 0.0, 1.01],
    );
    ok(&[
        "convert",
        "--from",
        "matrix",
        "--to",
        "matrix",
        "-i",
        &d.p("shear.npy"),
        "-o",
        &d.p("svd.npy"),
        "--quiet",
    ]);
    let t = 0.1f64.atan2(2.02);
    assert!(
        max_diff(
            &load(&d.p("svd.npy")).1,
            &[t.cos(), t.sin(), 0.0, -t.sin(), t.cos(), 0.0, 0.0, 0.0, 1.0]
        ) < 1e-12
    );
    for m in ["svd", "cross", "none"] {
        ok(&[
            "convert",
            "--orthonormalize",
            m,
            "--from",
            "matrix",
            "--to",
            "quat",
            "-i",
            &d.p("shear.npy"),
            "-o",
            &d.p(&format!("o-{m}.npy")),
            "--quiet",
        ]);
    }
    save(
        &d.p("refl.npy"),
        &[3, 3],
        &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0],
    );
    fails(
        &[
            "convert",
            "--from",
            "matrix",
            "--to",
            "euler:zyx",
            "-i",
            &d.p("refl.npy"),
            "-o",
            &d.p("x.npy"),
        ],
        3,
        "reflection",
    );
    fails(
        &[
            "convert",
            "--from",
            "euler:xyy",
            "--to",
            "quat",
            "-i",
            &d.p("g.npy"),
            "-o",
            &d.p("x.npy"),
        ],
        2,
        "--from",
    );
    fails(
        &[
            "convert",
            "--orthonormalize",
            "qr",
            "--from",
            "matrix",
            "--to",
            "quat",
            "-i",
            &d.p("g.npy"),
            "-o",
            &d.p("x.npy"),
        ],
        2,
        "--orthonormalize",
    );
    fails(
        &[
            "convert",
            "--from",
            "quat",
            "--to",
            "rotvec",
            "--unwrap",
            "-i",
            &d.p("g.npy"),
            "-o",
            &d.p("x.npy"),
        ],
        2,
        "--unwrap",
    );
    fails(
        &[
            "convert",
            "--from",
            "axis-angle",
            "--to",
            "quat",
            "-i",
            &d.p("g.npy"),
            "-o",
            &d.p("x.npy"),
        ],
        3,
        "(N, 4)",
    );
    for cmd in ["magnitude", "distance", "random", "convert"] {
        let o = ok(&[cmd, "--help"]);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            text.contains("usage: orient") && text.contains("euler:SEQ"),
            "{cmd}"
        );
    }
    let _ = EulerSeq::all().count();
}

//! Helpers shared by the tests that run the real `orient` binary: the
//! command (validation on, a per-process calibration cache), a scratch
//! directory, `.npy` writers (including hand-made big-endian and Fortran
//! files) and seeded values.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

use orient::npy;

/// The binary with the validation layer on and `auto`'s calibration cache
/// in a directory of this test process (never the user's).
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_orient"));
    c.env("ORIENT_VALIDATION", "1");
    c.env(
        "ORIENT_CACHE_DIR",
        std::env::temp_dir().join(format!(
            "orient-{}-cache-{}",
            env!("CARGO_CRATE_NAME"),
            std::process::id()
        )),
    );
    c
}

pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run orient")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `args` and requires success.
pub fn ok(args: &[&str]) -> Output {
    let o = run(args);
    assert!(o.status.success(), "orient {args:?} failed: {}", stderr(&o));
    o
}

pub fn code(o: &Output) -> i32 {
    o.status.code().unwrap_or(-1)
}

/// A scratch directory, removed when dropped.
pub struct Dir(pub PathBuf);

impl Dir {
    pub fn new(name: &str) -> Dir {
        let d = std::env::temp_dir().join(format!(
            "orient-{}-{name}-{}",
            env!("CARGO_CRATE_NAME"),
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }

    /// The path of `f` in the directory.
    pub fn p(&self, f: &str) -> String {
        self.0.join(f).to_string_lossy().into_owned()
    }

    /// The names of the files in the directory, sorted.
    pub fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Writes `data` with orient's own writer (little-endian, C order).
pub fn save<T: npy::Element>(path: &str, shape: &[usize], data: &[T]) {
    let mut f = std::fs::File::create(path).unwrap();
    npy::write(&mut f, shape, data).unwrap();
}

/// The start of a version 1.0 `.npy` file whose header dictionary is
/// `dict` as given (padded as numpy pads it): for hand-made files.
pub fn npy_prefix(dict: &str) -> Vec<u8> {
    let mut text = dict.to_string();
    while (10 + text.len() + 1) % 64 != 0 {
        text.push(' ');
    }
    text.push('\n');
    let mut bytes = npy::MAGIC.to_vec();
    bytes.extend([1, 0]);
    bytes.extend((text.len() as u16).to_le_bytes());
    bytes.extend(text.as_bytes());
    bytes
}

/// A float64 `.npy` written by hand: big-endian and/or Fortran order.
pub fn save_raw(path: &str, shape: &[usize], c_order: &[f64], big: bool, fortran: bool) {
    let dims = shape
        .iter()
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let mut bytes = npy_prefix(&format!(
        "{{'descr': '{}f8', 'fortran_order': {}, 'shape': ({dims},), }}",
        if big { '>' } else { '<' },
        if fortran { "True" } else { "False" }
    ));
    // Fortran: the multi-index with the first axis fastest.
    let count = c_order.len();
    let order: Vec<f64> = if fortran {
        (0..count)
            .map(|f| {
                let (mut rem, mut c, mut stride) = (f, 0, 1);
                let mut strides = vec![0; shape.len()];
                for ax in (0..shape.len()).rev() {
                    strides[ax] = stride;
                    stride *= shape[ax];
                }
                for (ax, &d) in shape.iter().enumerate() {
                    c += (rem % d) * strides[ax];
                    rem /= d;
                }
                c_order[c]
            })
            .collect()
    } else {
        c_order.to_vec()
    };
    for x in order {
        bytes.extend(if big {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        });
    }
    std::fs::write(path, bytes).unwrap();
}

/// `n` seeded values in [-1, 1).
pub fn seeded(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect()
}

/// The largest |a - b| (the slices must be equally long).
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

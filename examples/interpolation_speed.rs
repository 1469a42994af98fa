//! Samples three hard paths with every interpolation method and writes an
//! SVG plot of angular speed over t (each method's speed over its own mean,
//! so uniform speed is a flat line at 1), so one sees at a glance which methods
//! keep a uniform speed (slerp, and the long arc) and where the others
//! speed up, slow down or jump (Euler lerp through gimbal lock).
//!
//! ```text
//! cargo run --example interpolation_speed [OUT.svg]
//! ```
//! The paths: a turn toward the gimbal lock of the `xyz` sequence (pitch
//! 40° to 88°, with roll and yaw that nearly cancel there, so Euler lerp
//! sweeps far and unevenly), a near-180° pair (matrix lerp nearly singular
//! halfway), and a pair whose quaternions have opposite signs (raw lerp
//! passes near zero).

use std::fmt::Write as _;

use orient::interp::{EulerSeq, Method, Ortho};
use orient::{Backend, Engine};

const STEPS: usize = 400;

fn axis_angle(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let n = axis.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (s, c) = (angle / 2.0).sin_cos();
    [axis[0] / n * s, axis[1] / n * s, axis[2] / n * s, c]
}

/// Hamilton product a * b.
fn mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[3] * b[0] + b[3] * a[0] + a[1] * b[2] - a[2] * b[1],
        a[3] * b[1] + b[3] * a[1] + a[2] * b[0] - a[0] * b[2],
        a[3] * b[2] + b[3] * a[2] + a[0] * b[1] - a[1] * b[0],
        a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2],
    ]
}

/// Extrinsic xyz Euler angles to a quaternion: q_z(c) q_y(b) q_x(a).
fn xyz(a: f64, b: f64, c: f64) -> [f64; 4] {
    let (x, y, z) = (
        axis_angle([1.0, 0.0, 0.0], a),
        axis_angle([0.0, 1.0, 0.0], b),
        axis_angle([0.0, 0.0, 1.0], c),
    );
    mul(z, mul(y, x))
}

/// Rotation angle between two quaternions (any norm), in [0, π].
fn angle(a: [f64; 4], b: [f64; 4]) -> f64 {
    let n = |q: [f64; 4]| q.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (a, b) = (a.map(|x| x / n(a)), b.map(|x| x / n(b)));
    let d: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
    let s = if d < 0.0 { -1.0 } else { 1.0 };
    let diff = n(std::array::from_fn(|i| a[i] - s * b[i]));
    let sum = n(std::array::from_fn(|i| a[i] + s * b[i]));
    4.0 * diff.atan2(sum)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "interpolation_speed.svg".into());
    let engine = Engine::new(Backend::Auto)?;
    let deg = std::f64::consts::PI / 180.0;
    let a_near = axis_angle([1.0, 1.0, 0.0], 0.0);
    let paths = [
        (
            "toward gimbal lock (xyz: (0°, 40°, 0°) to (120°, 88°, 120°))",
            xyz(0.0, 40.0 * deg, 0.0),
            xyz(120.0 * deg, 88.0 * deg, 120.0 * deg),
        ),
        (
            "near-180° pair (179.9° about (1,1,0))",
            a_near,
            axis_angle([1.0, 1.0, 0.0], 179.9 * deg),
        ),
        (
            "opposite signs (b = −(60° about z))",
            axis_angle([0.0, 0.0, 1.0], 10.0 * deg),
            axis_angle([0.0, 0.0, 1.0], 70.0 * deg).map(|x| -x),
        ),
    ];
    let xyz_seq: EulerSeq = "xyz".parse()?;
    let methods: [(&str, Method, &str); 8] = [
        ("slerp", Method::Slerp, "#1f77b4"),
        ("slerp-long", Method::SlerpLong, "#17becf"),
        ("nlerp", Method::Nlerp, "#2ca02c"),
        ("lerp", Method::Lerp, "#98df8a"),
        ("matrix-lerp svd", Method::MatrixLerp(Ortho::Svd), "#ff7f0e"),
        (
            "matrix-lerp cross",
            Method::MatrixLerp(Ortho::Cross),
            "#d62728",
        ),
        ("euler-lerp:xyz", Method::EulerLerp(xyz_seq), "#9467bd"),
        ("axis-angle", Method::AxisAngle, "#8c564b"),
    ];
    let t: Vec<f64> = (0..=STEPS).map(|i| i as f64 / STEPS as f64).collect();
    let (w, h, pad) = (900.0, 300.0, 60.0);
    let mut svg = String::new();
    let height = paths.len() as f64 * h + 60.0;
    writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{height}" font-family="sans-serif" font-size="12">"#
    )?;
    writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#)?;
    writeln!(
        svg,
        r#"<text x="{pad}" y="24" font-size="16">Angular speed over t relative to each method's mean (1 = uniform; clipped at 3); backend {}</text>"#,
        engine.backend().name()
    )?;
    for (p, (title, a, b)) in paths.iter().enumerate() {
        let y0 = 40.0 + p as f64 * h;
        let (pw, ph) = (w - pad - 200.0, h - 70.0);
        let speeds: Vec<Vec<f64>> = methods
            .iter()
            .map(|(_, m, _)| -> Result<Vec<f64>, orient::Error> {
                let mut q = vec![[0.0; 4]; t.len()];
                engine.interpolate(&[*a], &[*b], &t, *m, &mut q)?;
                Ok(q.windows(2)
                    .map(|s| angle(s[0], s[1]) * STEPS as f64)
                    .collect())
            })
            .collect::<Result<_, _>>()?;
        // Each method's speed over its own mean: 1 everywhere is uniform.
        let relative: Vec<Vec<f64>> = speeds
            .iter()
            .map(|s| {
                let mean = (s.iter().sum::<f64>() / s.len() as f64).max(1e-300);
                s.iter().map(|v| v / mean).collect()
            })
            .collect();
        let top = 3.0;
        writeln!(
            svg,
            r#"<text x="{pad}" y="{}" font-size="14">{title}</text>"#,
            y0 + 16.0
        )?;
        let (gx, gy) = (pad, y0 + 30.0);
        writeln!(
            svg,
            r##"<rect x="{gx}" y="{gy}" width="{pw}" height="{ph}" fill="none" stroke="#888"/>"##
        )?;
        for k in 0..=4 {
            let v = top * k as f64 / 4.0;
            let y = gy + ph - ph * k as f64 / 4.0;
            writeln!(
                svg,
                r##"<line x1="{gx}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="#eee"/><text x="{}" y="{:.1}" text-anchor="end">{v:.2}</text>"##,
                gx + pw,
                gx - 4.0,
                y + 4.0
            )?;
        }
        for k in 0..=4 {
            let x = gx + pw * k as f64 / 4.0;
            writeln!(
                svg,
                r#"<text x="{x:.1}" y="{}" text-anchor="middle">t = {:.2}</text>"#,
                gy + ph + 16.0,
                k as f64 / 4.0
            )?;
        }
        for ((name, _, color), s) in methods.iter().zip(&relative) {
            let mut d = String::new();
            for (i, v) in s.iter().enumerate() {
                let x = gx + pw * (i as f64 + 0.5) / STEPS as f64;
                let y = gy + ph - ph * (v / top).clamp(0.0, 1.0);
                write!(d, "{}{x:.1},{y:.1} ", if i == 0 { "M" } else { "L" })?;
            }
            writeln!(
                svg,
                r#"<path d="{d}" fill="none" stroke="{color}" stroke-width="1.5"><title>{name}</title></path>"#
            )?;
        }
        for (k, (name, _, color)) in methods.iter().enumerate() {
            let (lx, ly) = (gx + pw + 16.0, gy + 12.0 + 18.0 * k as f64);
            writeln!(
                svg,
                r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{color}" stroke-width="3"/><text x="{}" y="{}">{name}</text>"#,
                lx + 20.0,
                lx + 26.0,
                ly + 4.0
            )?;
        }
        let uneven: Vec<String> = methods
            .iter()
            .zip(&speeds)
            .map(|((name, _, _), s)| {
                let (lo, hi) = s
                    .iter()
                    .fold((f64::MAX, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
                format!("{name} {lo:.3}..{hi:.3} rad")
            })
            .collect();
        println!("{title}: speed min..max per method: {}", uneven.join(", "));
    }
    writeln!(svg, "</svg>")?;
    std::fs::write(&out, svg)?;
    println!("wrote {out}");
    Ok(())
}

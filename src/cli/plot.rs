//! A hand-written SVG: GB/s against N (both log scale), one panel per op,
//! one line per backend, the triad ceiling as a dashed line, so the
//! CPU/GPU crossover is visible at a glance.

use super::bench::{Ceiling, Point};

const COLORS: [(&str, &str); 6] = [
    ("gpu-kernel", "#d62728"),
    ("gpu-slice", "#ff7f0e"),
    ("cpu", "#1f77b4"),
    ("reference", "#7f7f7f"),
    ("auto", "#2ca02c"),
    ("gpu-e2e", "#9467bd"),
];

fn color(backend: &str) -> &'static str {
    COLORS
        .iter()
        .find(|(b, _)| *b == backend)
        .map_or("#000000", |(_, c)| c)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The plot as SVG text.
pub fn throughput_svg(points: &[Point], ceil: &Ceiling, device: &str, dtype: &str) -> String {
    let mut ops: Vec<&str> = Vec::new();
    for p in points {
        if !ops.contains(&p.op.as_str()) {
            ops.push(&p.op);
        }
    }
    let cols = 3usize.min(ops.len().max(1));
    let rows = ops.len().div_ceil(cols).max(1);
    let (pw, ph, margin) = (360.0, 240.0, 50.0);
    let width = cols as f64 * pw + 20.0;
    let height = rows as f64 * ph + 90.0;
    let nmin = points.iter().map(|p| p.n).min().unwrap_or(1).max(1) as f64;
    let nmax = points.iter().map(|p| p.n).max().unwrap_or(10).max(2) as f64;
    let ymax = points.iter().map(|p| p.gbs).fold(ceil.copy_gbs, f64::max) * 1.5;
    let ymin = (points
        .iter()
        .map(|p| p.gbs)
        .filter(|g| *g > 0.0)
        .fold(f64::MAX, f64::min)
        / 1.5)
        .max(1e-4);
    let (lx0, lx1) = (nmin.log10(), nmax.log10().max(nmin.log10() + 1.0));
    let (ly0, ly1) = (ymin.log10(), ymax.log10());
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" font-family=\"sans-serif\" font-size=\"11\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"10\" y=\"20\" font-size=\"14\">orient bench ({dtype}): GB/s vs N on {} — dashed: triad ceiling {:.1} GB/s, dotted: copy {:.1} GB/s</text>\n",
        escape(device),
        ceil.triad_gbs,
        ceil.copy_gbs
    );
    let mut backends: Vec<&str> = Vec::new();
    for p in points {
        if !backends.contains(&p.backend) {
            backends.push(p.backend);
        }
    }
    for (i, b) in backends.iter().enumerate() {
        let x = 10.0 + i as f64 * 110.0;
        s += &format!(
            "<line x1=\"{x}\" y1=\"38\" x2=\"{}\" y2=\"38\" stroke=\"{}\" stroke-width=\"2.5\"/><text x=\"{}\" y=\"42\">{b}</text>\n",
            x + 20.0,
            color(b),
            x + 25.0
        );
    }
    for (k, op) in ops.iter().enumerate() {
        let ox = 10.0 + (k % cols) as f64 * pw;
        let oy = 60.0 + (k / cols) as f64 * ph;
        let (x0, x1, y0, y1) = (ox + margin, ox + pw - 15.0, oy + ph - 35.0, oy + 20.0);
        let fx = |n: f64| x0 + (n.log10() - lx0) / (lx1 - lx0) * (x1 - x0);
        let fy = |g: f64| y0 - (g.max(ymin).log10() - ly0) / (ly1 - ly0) * (y0 - y1);
        s += &format!(
            "<rect x=\"{x0}\" y=\"{y1}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#999\"/>\n<text x=\"{}\" y=\"{}\" font-size=\"13\">{}</text>\n",
            x1 - x0,
            y0 - y1,
            x0 + 5.0,
            y1 - 5.0,
            escape(op)
        );
        // Decade grid and labels.
        let mut e = lx0.floor() as i32;
        while f64::from(e) <= lx1 {
            let n = 10f64.powi(e);
            if n >= nmin / 1.01 {
                let x = fx(n);
                s += &format!(
                    "<line x1=\"{x}\" y1=\"{y0}\" x2=\"{x}\" y2=\"{y1}\" stroke=\"#eee\"/><text x=\"{x}\" y=\"{}\" text-anchor=\"middle\">1e{e}</text>\n",
                    y0 + 14.0
                );
            }
            e += 1;
        }
        let mut e = ly0.floor() as i32;
        while f64::from(e) <= ly1 {
            let g = 10f64.powi(e);
            if g >= ymin {
                let y = fy(g);
                s += &format!(
                    "<line x1=\"{x0}\" y1=\"{y}\" x2=\"{x1}\" y2=\"{y}\" stroke=\"#eee\"/><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{g}</text>\n",
                    x0 - 4.0,
                    y + 4.0
                );
            }
            e += 1;
        }
        s += &format!(
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">N (elements)</text>\n",
            (x0 + x1) / 2.0,
            y0 + 28.0
        );
        for (g, dash) in [(ceil.triad_gbs, "6,4"), (ceil.copy_gbs, "2,3")] {
            let y = fy(g);
            s += &format!("<line x1=\"{x0}\" y1=\"{y}\" x2=\"{x1}\" y2=\"{y}\" stroke=\"#000\" stroke-dasharray=\"{dash}\"/>\n");
        }
        for b in &backends {
            let mut pts: Vec<&Point> = points
                .iter()
                .filter(|p| p.op == *op && p.backend == *b)
                .collect();
            pts.sort_by_key(|p| p.n);
            if pts.is_empty() {
                continue;
            }
            let path: Vec<String> = pts
                .iter()
                .map(|p| format!("{:.1},{:.1}", fx(p.n as f64), fy(p.gbs)))
                .collect();
            s += &format!(
                "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"2\"/>\n",
                path.join(" "),
                color(b)
            );
            for p in &pts {
                s += &format!(
                    "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"2.5\" fill=\"{}\"/>\n",
                    fx(p.n as f64),
                    fy(p.gbs),
                    color(b)
                );
            }
        }
    }
    s += "</svg>\n";
    s
}

//! A static, self-contained HTML report of a recording (`bragg report`): shape
//! snapshots, the tip trajectory, curvature per node over time, and error statistics
//! against a truth. Inline SVG, no scripts, no network assets.

use std::fmt::Write as _;

/// Most snapshots drawn.
pub const MAX_SNAPSHOTS: usize = 8;
/// Most points per drawn series (longer series are thinned evenly).
pub const MAX_SERIES_POINTS: usize = 2000;

/// One reconstructed frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportFrame {
    /// Its id.
    pub frame: String,
    /// Its `time_s`.
    pub time_s: Option<f64>,
    /// Tip, mm (z = 0 for planar sensors).
    pub tip_mm: [f64; 3],
    /// Centreline, mm.
    pub centerline_mm: Vec<[f64; 3]>,
    /// Curvature magnitude per node, 1/mm.
    pub curvature_per_mm: Vec<f64>,
}

/// One true frame (from `bragg simulate --truth`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TruthFrame {
    /// Its id.
    pub frame: String,
    /// Tip, mm.
    pub tip_mm: [f64; 3],
    /// Centreline, mm.
    pub centerline_mm: Vec<[f64; 3]>,
}

/// What a report shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportInput {
    /// Title (the recording's name).
    pub title: String,
    /// Node ids, in the order of `curvature_per_mm`.
    pub nodes: Vec<String>,
    /// Good frames, in order.
    pub frames: Vec<ReportFrame>,
    /// Error records in the recording.
    pub rejected: usize,
    /// The truth, when given.
    pub truth: Option<Vec<TruthFrame>>,
}

/// Errors against the truth over the frames found in both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorStats {
    /// Frames matched by id.
    pub matched: usize,
    /// Mean tip error, mm.
    pub tip_mean_mm: f64,
    /// RMS tip error, mm.
    pub tip_rms_mm: f64,
    /// Largest tip error, mm.
    pub tip_max_mm: f64,
    /// Mean over frames of the RMS point error of the centreline (frames whose point
    /// counts agree), mm.
    pub shape_rms_mm: Option<f64>,
    /// Largest point error of any centreline, mm.
    pub shape_max_mm: Option<f64>,
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Tip and shape errors of `frames` against `truth`, frames matched by id; `None` when
/// no frame matches.
pub fn error_stats(frames: &[ReportFrame], truth: &[TruthFrame]) -> Option<ErrorStats> {
    let by_id: std::collections::HashMap<&str, &TruthFrame> =
        truth.iter().map(|t| (t.frame.as_str(), t)).collect();
    let (mut n, mut sum, mut sq, mut max) = (0usize, 0.0, 0.0, 0.0f64);
    let (mut shapes, mut shape_sum, mut shape_max) = (0usize, 0.0, 0.0f64);
    for f in frames {
        let Some(t) = by_id.get(f.frame.as_str()) else {
            continue;
        };
        let e = dist(f.tip_mm, t.tip_mm);
        n += 1;
        sum += e;
        sq += e * e;
        max = max.max(e);
        if f.centerline_mm.len() == t.centerline_mm.len() && !f.centerline_mm.is_empty() {
            let mut s = 0.0;
            for (a, b) in f.centerline_mm.iter().zip(&t.centerline_mm) {
                let d = dist(*a, *b);
                s += d * d;
                shape_max = shape_max.max(d);
            }
            shape_sum += (s / f.centerline_mm.len() as f64).sqrt();
            shapes += 1;
        }
    }
    (n > 0).then(|| ErrorStats {
        matched: n,
        tip_mean_mm: sum / n as f64,
        tip_rms_mm: (sq / n as f64).sqrt(),
        tip_max_mm: max,
        shape_rms_mm: (shapes > 0).then(|| shape_sum / shapes as f64),
        shape_max_mm: (shapes > 0).then_some(shape_max),
    })
}

/// Evenly spaced indices into `0..len`, at most `max`, first and last included.
fn thin(len: usize, max: usize) -> Vec<usize> {
    if len <= max {
        return (0..len).collect();
    }
    let max = max.max(2);
    (0..max).map(|i| i * (len - 1) / (max - 1)).collect()
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A plot: data bounds mapped onto a fixed SVG box, y up.
struct Plot {
    out: String,
    x: (f64, f64),
    y: (f64, f64),
}

const W: f64 = 520.0;
const H: f64 = 360.0;
const PAD: f64 = 40.0;
const COLOURS: [&str; 8] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

impl Plot {
    fn new(title: &str, x: (f64, f64), y: (f64, f64), equal: bool, labels: (&str, &str)) -> Plot {
        let fix = |(lo, hi): (f64, f64)| {
            if !(hi > lo) || !lo.is_finite() || !hi.is_finite() {
                (lo.min(0.0) - 1.0, hi.max(0.0) + 1.0)
            } else {
                let m = 0.05 * (hi - lo);
                (lo - m, hi + m)
            }
        };
        let mut p = Plot {
            out: String::new(),
            x: fix(x),
            y: fix(y),
        };
        if equal {
            // The same mm per pixel on both axes.
            let sx = (p.x.1 - p.x.0) / (W - 2.0 * PAD);
            let sy = (p.y.1 - p.y.0) / (H - 2.0 * PAD);
            let s = sx.max(sy);
            let cx = 0.5 * (p.x.0 + p.x.1);
            let cy = 0.5 * (p.y.0 + p.y.1);
            p.x = (
                cx - s * (W - 2.0 * PAD) / 2.0,
                cx + s * (W - 2.0 * PAD) / 2.0,
            );
            p.y = (
                cy - s * (H - 2.0 * PAD) / 2.0,
                cy + s * (H - 2.0 * PAD) / 2.0,
            );
        }
        let _ = write!(
            p.out,
            r##"<figure><figcaption>{}</figcaption><svg width="{W}" height="{H}" viewBox="0 0 {W} {H}" role="img"><rect x="{PAD}" y="{PAD}" width="{}" height="{}" fill="none" stroke="#999"/><text x="{}" y="{}" font-size="12" text-anchor="middle">{}</text><text x="12" y="{}" font-size="12" transform="rotate(-90 12 {})" text-anchor="middle">{}</text><text x="{PAD}" y="{}" font-size="10">{:.3}</text><text x="{}" y="{}" font-size="10" text-anchor="end">{:.3}</text><text x="{}" y="{}" font-size="10" text-anchor="end">{:.3}</text><text x="{}" y="{}" font-size="10" text-anchor="end">{:.3}</text>"##,
            escape(title),
            W - 2.0 * PAD,
            H - 2.0 * PAD,
            W / 2.0,
            H - 8.0,
            escape(labels.0),
            H / 2.0,
            H / 2.0,
            escape(labels.1),
            H - PAD + 14.0,
            p.x.0,
            W - PAD,
            H - PAD + 14.0,
            p.x.1,
            PAD - 4.0,
            H - PAD,
            p.y.0,
            PAD - 4.0,
            PAD + 10.0,
            p.y.1,
        );
        p
    }

    fn map(&self, x: f64, y: f64) -> (f64, f64) {
        (
            PAD + (x - self.x.0) / (self.x.1 - self.x.0) * (W - 2.0 * PAD),
            H - PAD - (y - self.y.0) / (self.y.1 - self.y.0) * (H - 2.0 * PAD),
        )
    }

    fn line(&mut self, points: impl Iterator<Item = (f64, f64)>, colour: &str, dashed: bool) {
        let mut d = String::new();
        for (x, y) in points {
            let (px, py) = self.map(x, y);
            let _ = write!(d, "{px:.2},{py:.2} ");
        }
        let dash = if dashed {
            r#" stroke-dasharray="5 3""#
        } else {
            ""
        };
        let _ = write!(
            self.out,
            r#"<polyline fill="none" stroke="{colour}" stroke-width="1.5"{dash} points="{}"/>"#,
            d.trim_end()
        );
    }

    fn legend(&mut self, i: usize, text: &str, colour: &str) {
        let y = PAD + 14.0 + 14.0 * i as f64;
        let _ = write!(
            self.out,
            r#"<text x="{}" y="{y}" font-size="11" fill="{colour}">{}</text>"#,
            PAD + 6.0,
            escape(text)
        );
    }

    fn finish(mut self) -> String {
        self.out.push_str("</svg></figure>\n");
        self.out
    }
}

fn bounds(points: impl Iterator<Item = (f64, f64)>) -> ((f64, f64), (f64, f64)) {
    let mut b = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    for (x, y) in points.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        b.0 = (b.0.0.min(x), b.0.1.max(x));
        b.1 = (b.1.0.min(y), b.1.1.max(y));
    }
    b
}

/// The whole page.
pub fn render_html(input: &ReportInput) -> String {
    let mut html = String::new();
    let title = escape(&input.title);
    let _ = write!(
        html,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Bragg report — {title}</title><style>body{{font:14px system-ui,sans-serif;margin:24px;color:#222}}figure{{display:inline-block;margin:8px}}figcaption{{font-weight:600}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:4px 8px;text-align:right}}</style></head><body>\n<h1>Bragg report — {title}</h1>\n<p>{} good frames, {} rejected.</p>\n",
        input.frames.len(),
        input.rejected
    );
    let truth_by_id: std::collections::HashMap<&str, &TruthFrame> = input
        .truth
        .iter()
        .flatten()
        .map(|t| (t.frame.as_str(), t))
        .collect();
    if let Some(truth) = &input.truth {
        html.push_str("<h2>Errors against the truth</h2>\n");
        match error_stats(&input.frames, truth) {
            Some(s) => {
                let opt = |v: Option<f64>| v.map_or("–".to_owned(), |v| format!("{v:.4}"));
                let _ = writeln!(
                    html,
                    "<table id=\"errors\"><tr><th>frames matched</th><th>tip mean, mm</th><th>tip RMS, mm</th><th>tip max, mm</th><th>shape RMS (mean over frames), mm</th><th>shape max, mm</th></tr><tr><td>{}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td><td>{}</td><td>{}</td></tr></table>",
                    s.matched,
                    s.tip_mean_mm,
                    s.tip_rms_mm,
                    s.tip_max_mm,
                    opt(s.shape_rms_mm),
                    opt(s.shape_max_mm)
                );
            }
            None => html.push_str("<p>No frame of the recording is in the truth.</p>\n"),
        }
    }
    if input.frames.is_empty() {
        html.push_str("<p>Nothing to draw.</p></body></html>\n");
        return html;
    }
    // Shape snapshots (x across, y along the sensor), truth dashed.
    let picks = thin(input.frames.len(), MAX_SNAPSHOTS);
    let all = picks.iter().flat_map(|&i| {
        let f = &input.frames[i];
        let t = truth_by_id.get(f.frame.as_str());
        f.centerline_mm
            .iter()
            .chain(t.into_iter().flat_map(|t| t.centerline_mm.iter()))
            .map(|p| (p[0], p[1]))
    });
    let (bx, by) = bounds(all);
    let mut plot = Plot::new("Shape snapshots", bx, by, true, ("x, mm", "y, mm"));
    for (k, &i) in picks.iter().enumerate() {
        let f = &input.frames[i];
        let c = COLOURS[k % COLOURS.len()];
        plot.line(f.centerline_mm.iter().map(|p| (p[0], p[1])), c, false);
        if let Some(t) = truth_by_id.get(f.frame.as_str()) {
            plot.line(t.centerline_mm.iter().map(|p| (p[0], p[1])), c, true);
        }
        plot.legend(k, &format!("frame {}", f.frame), c);
    }
    html.push_str(&plot.finish());
    // Tip trajectory.
    let idx = thin(input.frames.len(), MAX_SERIES_POINTS);
    let tips = || idx.iter().map(|&i| input.frames[i].tip_mm);
    let (bx, by) = bounds(tips().map(|t| (t[0], t[1])));
    let mut plot = Plot::new("Tip trajectory", bx, by, true, ("x, mm", "y, mm"));
    plot.line(tips().map(|t| (t[0], t[1])), COLOURS[0], false);
    if !truth_by_id.is_empty() {
        let truth_tips: Vec<(f64, f64)> = idx
            .iter()
            .filter_map(|&i| truth_by_id.get(input.frames[i].frame.as_str()))
            .map(|t| (t.tip_mm[0], t.tip_mm[1]))
            .collect();
        plot.line(truth_tips.into_iter(), COLOURS[3], true);
        plot.legend(0, "reconstructed", COLOURS[0]);
        plot.legend(1, "truth", COLOURS[3]);
    }
    html.push_str(&plot.finish());
    // Curvature per node over time (time_s when every frame has one, else frame index).
    let timed = input.frames.iter().all(|f| f.time_s.is_some());
    let at = |i: usize| {
        if timed {
            input.frames[i].time_s.unwrap_or(0.0)
        } else {
            i as f64
        }
    };
    let nodes = input.nodes.len();
    let (bx, by) = bounds(idx.iter().flat_map(|&i| {
        input.frames[i]
            .curvature_per_mm
            .iter()
            .map(move |&k| (at(i), k))
    }));
    let by = (by.0.min(0.0), by.1);
    let xlabel = if timed { "time, s" } else { "frame index" };
    let mut plot = Plot::new("Curvature per node", bx, by, false, (xlabel, "|κ|, 1/mm"));
    for j in 0..nodes {
        let c = COLOURS[j % COLOURS.len()];
        plot.line(
            idx.iter()
                .filter_map(|&i| input.frames[i].curvature_per_mm.get(j).map(|&k| (at(i), k))),
            c,
            false,
        );
        plot.legend(j, &format!("node {}", input.nodes[j]), c);
    }
    html.push_str(&plot.finish());
    html.push_str("</body></html>\n");
    html
}

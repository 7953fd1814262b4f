//! `bragg demo`: the paper's experiments, simulated on the embedded reference sensor.
//!
//! The experiments are [`bragg_eval::demo`]'s (the protocol, its noise streams and its
//! working noise level are documented there); this module renders the report as markdown
//! and draws the SVG of reconstructed against true centrelines. The paper's published
//! figures ([`bragg_eval::paper`]) are printed beside ours as anchors: they come from a
//! real sensor with real calibration and camera errors, so they are not targets to tune
//! to.

use std::fmt::Write as _;
use std::path::PathBuf;

use bragg_eval::demo::{Errors, FreeBending, Obstacles, Settings};
use bragg_eval::paper;

use crate::reconstruct::Fatal;

pub use bragg_eval::demo::Drawn;
pub use bragg_eval::{DESIGN_SENSOR, REFERENCE_SENSOR};

/// What `bragg demo` was asked to do.
#[derive(Debug, Clone)]
pub struct Request {
    /// Interrogator noise levels, pm.
    pub noise_pm: Vec<f64>,
    /// Noisy trials per shape (the paper sampled five times per step).
    pub trials: usize,
    /// Seed of the noise.
    pub seed: u64,
    /// Where to write the SVG of reconstructed against true centrelines (None: none).
    pub svg: Option<PathBuf>,
}

/// Run the demo; returns the markdown report and the frames to draw.
pub fn report(request: &Request) -> Result<(String, Vec<Drawn>), Fatal> {
    let settings = Settings {
        noise_pm: request.noise_pm.clone(),
        trials: request.trials,
        seed: request.seed,
    };
    let report = bragg_eval::demo::run(&settings).map_err(|e| Fatal(e.to_string()))?;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Bragg demo: the paper's experiments on the reference sensor, simulated\n\nSensor `{}` (embedded), reconstructed with itself: the errors below come from interrogator noise, the\nminimum-norm projection of the two-core node matrices and the three-node curvature profile — not from\ncalibration or camera error, which the paper's figures also contain. Seed {}.",
        report.sensor, report.seed
    );
    crate::demo_calibration::render(&mut out, &report.calibration);
    for level in &report.free_bending {
        free_bending(&mut out, level);
    }
    paper_table_iv(&mut out);
    obstacles(&mut out, &report.obstacles);
    Ok((out, report.drawn))
}

fn step_cells(e: &Errors) -> String {
    format!(
        "{} | {} | {} | {} | {}",
        mm(e.shape_mean_mm),
        mm(e.shape_std_mm),
        mm(e.shape_max_mm),
        mm(e.tip_mean_mm),
        mm(e.tip_std_mm)
    )
}

/// Free bending and straightening at one noise level (Table IV).
fn free_bending(out: &mut String, level: &FreeBending) {
    let _ = writeln!(
        out,
        "\n### Free bending and straightening, σ = {} pm ({} trials per step) — Table IV\n",
        level.sigma_pm, level.trials
    );
    let _ = writeln!(
        out,
        "| cycle | step | tip angle | + shape mean | + std | + max | + tip mean | + tip std | − shape mean | − std | − max | − tip mean | − tip std |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for row in &level.rows {
        let _ = writeln!(
            out,
            "| {} | {} | {}° | {} | {} |",
            row.cycle.name(),
            row.step,
            row.tip_angle_deg,
            step_cells(&row.positive),
            step_cells(&row.negative)
        );
    }
    for (sign, ours, mechanics, theirs) in [
        (
            "positive",
            &level.positive,
            &level.mechanics_positive,
            paper::TABLE_IV_POSITIVE,
        ),
        (
            "negative",
            &level.negative,
            &level.mechanics_negative,
            paper::TABLE_IV_NEGATIVE,
        ),
    ] {
        let m = &mechanics.errors;
        let _ = writeln!(
            out,
            "{}Overall, {sign}: shape {} ± {} mm, tip {} ± {} mm (paper: {} ± {}, {} ± {}; mechanics reconstruction: shape {} ± {} mm, tip {} ± {} mm{}).",
            if sign == "positive" { "\n" } else { "" },
            mm(ours.shape_mean_mm),
            mm(ours.shape_std_mm),
            mm(ours.tip_mean_mm),
            mm(ours.tip_std_mm),
            theirs.shape_mm.mean,
            theirs.shape_mm.std,
            theirs.tip_mm.mean,
            theirs.tip_mm.std,
            mm(m.shape_mean_mm),
            mm(m.shape_std_mm),
            mm(m.tip_mean_mm),
            mm(m.tip_std_mm),
            fell_back(mechanics)
        );
    }
}

/// The paper's Table IV per step.
fn paper_table_iv(out: &mut String) {
    let _ = writeln!(
        out,
        "\nThe paper's Table IV per step, for comparison (positive | negative: shape mean, std, max, tip mean, std):\n"
    );
    let values = |e: &paper::StepErrors| {
        format!(
            "{:.3}, {:.3}, {:.3}, {:.3}, {:.3}",
            e.shape_mean_mm, e.shape_std_mm, e.shape_max_mm, e.tip_mean_mm, e.tip_std_mm
        )
    };
    for row in &paper::TABLE_IV {
        let _ = writeln!(
            out,
            "- {} {}: {} | {}",
            row.cycle.name(),
            row.step,
            values(&row.positive),
            values(&row.negative)
        );
    }
}

/// Obstacles and contacts (Table V).
fn obstacles(out: &mut String, o: &Obstacles) {
    let _ = writeln!(
        out,
        "\n### Obstacles and contacts, σ = {} pm, {} shapes from −90° to +90° each — Table V\n",
        o.sigma_pm, o.steps
    );
    let _ = writeln!(
        out,
        "| case | + shape mean ± std | + max | + tip mean ± std | − shape mean ± std | − max | − tip mean ± std | all: shape | all: tip | paper: shape | paper: tip | mechanics: shape | mechanics: tip |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for row in &o.rows {
        let (paper_shape, paper_tip) = match &row.paper {
            Some(v) => (
                format!("{} ± {}", v.errors.shape_mm.mean, v.errors.shape_mm.std),
                format!("{} ± {}", v.errors.tip_mm.mean, v.errors.tip_mm.std),
            ),
            None => ("—".to_owned(), "—".to_owned()),
        };
        let (p, q, a) = (&row.positive, &row.negative, &row.all);
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {paper_shape} | {paper_tip} | {} | {}{} |",
            row.case,
            pm(p, true),
            mm(p.shape_max_mm),
            pm(p, false),
            pm(q, true),
            mm(q.shape_max_mm),
            pm(q, false),
            pm(a, true),
            pm(a, false),
            pm(&row.mechanics.errors, true),
            pm(&row.mechanics.errors, false),
            fell_back(&row.mechanics)
        );
    }
    let _ = writeln!(
        out,
        "\nThe obstacle cases are idealised (κ = 0 on a 10 mm segment, a kink at each end): a parabola through three\nnode curvatures cannot follow them — the three-node limit of the reference model. The contact cases are\nKirchhoff-rod shapes under the cable moment and a point obstacle: smooth, closer to what a real obstacle does.\nThe mechanics columns reconstruct the same frames with `sensors/reference-cdm-mechanics.yaml` (`interpolation:\nmechanics`: the rod equilibrium that agrees with the node curvatures, README \"Mechanics reconstruction\")."
    );
}

/// `, N of M fell back` when some mechanics fits fell back to the interpolated profile.
fn fell_back(m: &bragg_eval::demo::MechanicsErrors) -> String {
    if m.fell_back == 0 {
        String::new()
    } else {
        format!("; {} of {} fell back", m.fell_back, m.frames)
    }
}

fn mm(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "—".to_owned()
    }
}

fn pm(o: &Errors, shape: bool) -> String {
    if shape {
        format!("{} ± {}", mm(o.shape_mean_mm), mm(o.shape_std_mm))
    } else {
        format!("{} ± {}", mm(o.tip_mean_mm), mm(o.tip_std_mm))
    }
}

/// |angle| of a label such as `+36°`, in hundredths of a degree (0 when it has none).
fn magnitude(label: &str) -> u64 {
    label
        .trim_end_matches('°')
        .trim_start_matches(['+', '-', '−'])
        .parse::<f64>()
        .map_or(0, |v| (v * 100.0).round() as u64)
}

/// x and y ranges around `points` (padded) with equal scales for a plotting area of
/// `width` × `height` pixels: the shorter side is widened about its centre.
fn equal_ranges(
    points: impl Iterator<Item = (f64, f64)>,
    width: f64,
    height: f64,
) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let (mut x0, mut x1, mut y0, mut y1) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (x, y) in points.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    let pad = 0.1 * (x1 - x0).max(y1 - y0).max(1.0);
    let (mut x0, mut x1, mut y0, mut y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let (mm_x, mm_y) = ((x1 - x0) / width, (y1 - y0) / height);
    if mm_x < mm_y {
        let extra = 0.5 * (mm_y * width - (x1 - x0));
        (x0, x1) = (x0 - extra, x1 + extra);
    } else {
        let extra = 0.5 * (mm_x * height - (y1 - y0));
        (y0, y1) = (y0 - extra, y1 + extra);
    }
    (x0..x1, y0..y1)
}

/// Write the SVG of reconstructed (dashed) against true (solid) centrelines: free bending
/// in one panel, the obstacles and contacts in another with their tip errors; every
/// reconstruction in its shape's colour, equal axis scales, labels beside the tips. The
/// SVG is drawn in memory and written with [`crate::write_output`].
pub fn plot(path: &std::path::Path, drawn: &[Drawn]) -> Result<(), crate::Failure> {
    let mut svg = String::new();
    draw(&mut svg, path, drawn)?;
    crate::write_output(path, svg.as_bytes())
}

fn draw(svg: &mut String, path: &std::path::Path, drawn: &[Drawn]) -> Result<(), Fatal> {
    use bragg_eval::demo::DrawnGroup;
    use plotters::prelude::*;
    let fail = |e: &dyn std::fmt::Display| Fatal(format!("cannot draw {}: {e}", path.display()));
    let (panel_w, panel_h) = (620u32, 700u32);
    let root = SVGBackend::with_string(svg, (2 * panel_w, panel_h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let panels = root.split_evenly((1, 2));
    let groups = [
        (DrawnGroup::FreeBending, "Free bending (Table IV)"),
        (DrawnGroup::Obstacles, "Obstacles and contacts (Table V)"),
    ];
    // Plotting area: the panel less its margins, caption and label areas.
    let (area_w, area_h) = (
        f64::from(panel_w) - 20.0 - 55.0,
        f64::from(panel_h) - 20.0 - 60.0 - 45.0,
    );
    for (panel, (group, title)) in panels.iter().zip(groups) {
        let shapes: Vec<&Drawn> = drawn.iter().filter(|d| d.group == group).collect();
        let sigma = shapes.first().map_or(0.0, |d| d.noise_pm);
        let (xr, yr) = equal_ranges(
            shapes
                .iter()
                .flat_map(|d| d.truth.iter().chain(&d.reconstructed).copied()),
            area_w,
            area_h,
        );
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!("{title}, σ = {sigma} pm wavelength noise"),
                ("sans-serif", 17),
            )
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(xr.clone(), yr.clone())
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .x_desc("x (mm), toward the sensor channel")
            .y_desc("y (mm), along the straight manipulator")
            .draw()
            .map_err(|e| fail(&e))?;
        let offset = 0.015 * (xr.end - xr.start);
        let line = 0.04 * (yr.end - yr.start);
        chart
            .draw_series(std::iter::once(Text::new(
                "solid: true centreline; dashed: reconstructed",
                (xr.start + offset, yr.start + line),
                ("sans-serif", 13).into_font(),
            )))
            .map_err(|e| fail(&e))?;
        // Free bending: one colour per bend angle, ± on either side of the axis.
        let mut magnitudes: Vec<u64> = shapes.iter().map(|d| magnitude(&d.label)).collect();
        magnitudes.sort_unstable();
        magnitudes.dedup();
        for (i, d) in shapes.iter().enumerate() {
            let k = match group {
                DrawnGroup::FreeBending => magnitudes
                    .iter()
                    .position(|&m| m == magnitude(&d.label))
                    .unwrap_or(i),
                DrawnGroup::Obstacles => i,
            };
            let color = crate::figure::color(k);
            chart
                .draw_series(LineSeries::new(
                    d.truth.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(|e| fail(&e))?;
            chart
                .draw_series(DashedLineSeries::new(
                    d.reconstructed.iter().copied(),
                    6,
                    4,
                    color.stroke_width(2),
                ))
                .map_err(|e| fail(&e))?;
            // Obstacles: a list in the upper left (the +90° shapes bend to +x), with
            // the tip errors; free bending: the angle beside each true tip.
            if group == DrawnGroup::Obstacles {
                let at = (xr.start + offset, yr.end - line * (i as f64 + 1.0));
                let text = format!("{}: tip error {:.2} mm", d.label, d.tip_error_mm);
                let style = ("sans-serif", 13).into_font().color(&color);
                chart
                    .draw_series(std::iter::once(Text::new(text, at, style)))
                    .map_err(|e| fail(&e))?;
            } else if let Some(&(x, y)) = d.truth.last() {
                let text = d.label.clone();
                let right = x >= 0.0;
                let anchor = if right {
                    (x + offset, y)
                } else {
                    (x - offset, y)
                };
                let style = ("sans-serif", 13).into_font().color(&color).pos(
                    plotters::style::text_anchor::Pos::new(
                        if right {
                            plotters::style::text_anchor::HPos::Left
                        } else {
                            plotters::style::text_anchor::HPos::Right
                        },
                        plotters::style::text_anchor::VPos::Center,
                    ),
                );
                chart
                    .draw_series(std::iter::once(Text::new(text, anchor, style)))
                    .map_err(|e| fail(&e))?;
            }
        }
    }
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

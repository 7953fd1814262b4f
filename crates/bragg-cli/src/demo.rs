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
    for (sign, ours, theirs) in [
        ("positive", &level.positive, paper::TABLE_IV_POSITIVE),
        ("negative", &level.negative, paper::TABLE_IV_NEGATIVE),
    ] {
        let _ = writeln!(
            out,
            "{}Overall, {sign}: shape {} ± {} mm, tip {} ± {} mm (paper: {} ± {}, {} ± {}).",
            if sign == "positive" { "\n" } else { "" },
            mm(ours.shape_mean_mm),
            mm(ours.shape_std_mm),
            mm(ours.tip_mean_mm),
            mm(ours.tip_std_mm),
            theirs.shape_mm.mean,
            theirs.shape_mm.std,
            theirs.tip_mm.mean,
            theirs.tip_mm.std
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
        "| case | + shape mean ± std | + max | + tip mean ± std | − shape mean ± std | − max | − tip mean ± std | all: shape | all: tip | paper: shape | paper: tip |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|");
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
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {paper_shape} | {paper_tip} |",
            row.case,
            pm(p, true),
            mm(p.shape_max_mm),
            pm(p, false),
            pm(q, true),
            mm(q.shape_max_mm),
            pm(q, false),
            pm(a, true),
            pm(a, false)
        );
    }
    let _ = writeln!(
        out,
        "\nThe obstacle cases are idealised (κ = 0 on a 10 mm segment, a kink at each end): a parabola through three\nnode curvatures cannot follow them — the three-node limit of the reference model. The contact cases are\nKirchhoff-rod shapes under the cable moment and a point obstacle: smooth, closer to what a real obstacle does."
    );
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

/// Write the SVG of reconstructed (dashed) against true (solid) centrelines.
/// The SVG is drawn in memory and written with [`crate::write_output`].
pub fn plot(path: &std::path::Path, drawn: &[Drawn]) -> Result<(), crate::Failure> {
    let mut svg = String::new();
    draw(&mut svg, path, drawn)?;
    crate::write_output(path, svg.as_bytes())
}

fn draw(svg: &mut String, path: &std::path::Path, drawn: &[Drawn]) -> Result<(), Fatal> {
    use plotters::prelude::*;
    let fail = |e: &dyn std::fmt::Display| Fatal(format!("cannot draw {}: {e}", path.display()));
    let root = SVGBackend::with_string(svg, (900, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Bragg demo: true (solid) and reconstructed (dashed) centrelines",
            ("sans-serif", 20),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-30.0..30.0, -2.0..37.0)
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("x (mm), toward the sensor channel")
        .y_desc("y (mm), along the straight manipulator")
        .draw()
        .map_err(|e| fail(&e))?;
    for (i, d) in drawn.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(
                d.truth.iter().copied(),
                color.stroke_width(2),
            ))
            .map_err(|e| fail(&e))?
            .label(d.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        for pair in d.reconstructed.chunks(6) {
            if pair.len() >= 3 {
                chart
                    .draw_series(LineSeries::new(
                        pair[..3].iter().copied(),
                        BLACK.stroke_width(1),
                    ))
                    .map_err(|e| fail(&e))?;
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

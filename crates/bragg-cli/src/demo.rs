//! `bragg demo`: the paper's experiments, simulated on the embedded reference sensor.
//!
//! Every frame is made by the forward model (`bragg-sim`, written apart from the
//! reconstruction) from a known manipulator shape, with seeded interrogator noise, then
//! reconstructed by the engine and scored with the paper's metrics. The paper's published
//! figures are printed beside ours as anchors: they come from a real sensor with real
//! calibration and camera errors, so they are not targets to tune to.

use std::fmt::Write as _;
use std::path::PathBuf;

use bragg_engine::Engine;
use bragg_model::Sensor;
use bragg_sim::{ForwardOptions, FrameMetrics, Noise, Overall, Profile};

use crate::reconstruct::Fatal;

/// The reference sensor, embedded so the demo needs no file.
pub const REFERENCE_SENSOR: &str = include_str!("../../../sensors/reference-cdm.yaml");

/// The uncalibrated (design-form) reference sensor, embedded for the calibration demo.
pub const DESIGN_SENSOR: &str = include_str!("../../../sensors/reference-cdm-design.yaml");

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

/// One reconstructed frame kept for the plot.
pub struct Drawn {
    /// Legend label.
    pub label: String,
    /// The true centreline (x, y).
    pub truth: Vec<(f64, f64)>,
    /// The reconstructed centreline (x, y).
    pub reconstructed: Vec<(f64, f64)>,
}

/// Load an embedded sensor.
pub fn embedded(yaml: &str) -> Result<Sensor, Fatal> {
    bragg_model::load(yaml.as_bytes())
        .map(|v| v.sensor)
        .map_err(|d| Fatal(format!("embedded sensor does not validate: {d:?}")))
}

/// A scored frame: its metrics, the true and the reconstructed centrelines.
type Scored = (FrameMetrics, Vec<[f64; 3]>, Vec<[f64; 3]>);

/// Simulate `profile` on `truth` with noise, reconstruct with `engine`, score it.
fn score(
    engine: &mut Engine,
    truth: &Sensor,
    profile: &Profile,
    noise: &mut Noise,
) -> Result<Scored, String> {
    let sim = bragg_sim::simulate(truth, profile, &ForwardOptions::default())
        .map_err(|e| e.to_string())?;
    let mut wavelengths = sim.wavelengths_nm;
    noise.apply(&mut wavelengths);
    let frame = engine
        .reconstruct(&wavelengths)
        .map_err(|e| e.to_string())?;
    let metrics = bragg_sim::frame_metrics(
        &sim.truth.centerline,
        sim.truth.tip,
        &frame.centerline,
        frame.tip,
    );
    Ok((metrics, sim.truth.centerline, frame.centerline.clone()))
}

fn xy(points: &[[f64; 3]]) -> Vec<(f64, f64)> {
    points.iter().map(|p| (p[0], p[1])).collect()
}

/// The paper's Table IV rows (positive, negative): shape mean, std, max; tip mean, std.
const TABLE_IV: [(&str, u32, [f64; 5], [f64; 5]); 9] = [
    (
        "bending",
        1,
        [0.126, 0.065, 0.261, 0.204, 0.003],
        [0.227, 0.122, 0.407, 0.302, 0.001],
    ),
    (
        "bending",
        2,
        [0.167, 0.072, 0.281, 0.153, 0.007],
        [0.218, 0.129, 0.467, 0.064, 0.006],
    ),
    (
        "bending",
        3,
        [0.163, 0.063, 0.280, 0.211, 0.028],
        [0.252, 0.118, 0.488, 0.201, 0.014],
    ),
    (
        "bending",
        4,
        [0.166, 0.066, 0.283, 0.250, 0.017],
        [0.291, 0.125, 0.511, 0.390, 0.037],
    ),
    (
        "bending",
        5,
        [0.191, 0.077, 0.305, 0.249, 0.019],
        [0.357, 0.159, 0.617, 0.559, 0.110],
    ),
    (
        "straightening",
        4,
        [0.271, 0.071, 0.292, 0.187, 0.003],
        [0.296, 0.190, 0.656, 0.656, 0.004],
    ),
    (
        "straightening",
        3,
        [0.139, 0.064, 0.276, 0.188, 0.009],
        [0.214, 0.093, 0.386, 0.213, 0.003],
    ),
    (
        "straightening",
        2,
        [0.169, 0.057, 0.263, 0.184, 0.001],
        [0.204, 0.104, 0.377, 0.170, 0.004],
    ),
    (
        "straightening",
        1,
        [0.142, 0.008, 0.267, 0.185, 0.004],
        [0.210, 0.105, 0.361, 0.238, 0.003],
    ),
];

/// The paper's Table V overall figures per obstacle place: shape mean ± std, tip mean ± std.
const TABLE_V: [(&str, [f64; 4]); 3] = [
    ("proximal", [0.436, 0.370, 0.811, 0.383]),
    ("middle", [0.485, 0.418, 1.040, 0.327]),
    ("distal", [0.312, 0.261, 0.680, 0.422]),
];

/// Free bending and straightening (Table IV): the tip angle steps 18°, 36°, …, 90° and
/// back, each step a constant-curvature bend sampled `trials` times with noise.
fn free_bending(
    out: &mut String,
    engine: &mut Engine,
    truth: &Sensor,
    request: &Request,
    drawn: &mut Vec<Drawn>,
) -> Result<(), Fatal> {
    let length = truth.manipulator.flexible_length_mm;
    for (n, &sigma) in request.noise_pm.iter().enumerate() {
        let _ = writeln!(
            out,
            "\n### Free bending and straightening, σ = {sigma} pm ({} trials per step) — Table IV\n",
            request.trials
        );
        let _ = writeln!(
            out,
            "| cycle | step | tip angle | + shape mean | + std | + max | + tip mean | + tip std | − shape mean | − std | − max | − tip mean | − tip std |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        let mut pooled: [Vec<FrameMetrics>; 2] = [Vec::new(), Vec::new()];
        for (cycle, step, _, _) in TABLE_IV {
            let angle_deg = 18.0 * f64::from(step);
            let mut cells = Vec::new();
            for (side, sign) in [1.0_f64, -1.0].into_iter().enumerate() {
                let profile = Profile::Constant(sign * angle_deg.to_radians() / length);
                let mut noise = Noise::new(sigma, request.seed, stream(n, step, side))
                    .map_err(|e| Fatal(format!("noise {}: not a valid σ", e.0)))?;
                let mut frames = Vec::new();
                for trial in 0..request.trials {
                    let (m, t, r) = score(engine, truth, &profile, &mut noise)
                        .map_err(|e| Fatal(format!("free bending {angle_deg}°: {e}")))?;
                    if n + 1 == request.noise_pm.len() && trial == 0 && cycle == "bending" {
                        drawn.push(Drawn {
                            label: format!("{:+}° at {sigma} pm", sign * angle_deg),
                            truth: xy(&t),
                            reconstructed: xy(&r),
                        });
                    }
                    frames.push(m);
                }
                let o = bragg_sim::overall(&frames);
                cells.push(format!(
                    "{} | {} | {} | {} | {}",
                    mm(o.shape_mean_mm),
                    mm(o.shape_std_mm),
                    mm(o.shape_max_mm),
                    mm(o.tip_mean_mm),
                    mm(o.tip_std_mm)
                ));
                pooled[side].extend(frames);
            }
            let _ = writeln!(
                out,
                "| {cycle} | {step} | {angle_deg}° | {} | {} |",
                cells[0], cells[1]
            );
        }
        let (p, q) = (
            bragg_sim::overall(&pooled[0]),
            bragg_sim::overall(&pooled[1]),
        );
        let _ = writeln!(
            out,
            "\nOverall, positive: shape {} ± {} mm, tip {} ± {} mm (paper: 0.175 ± 0.081, 0.197 ± 0.094).",
            mm(p.shape_mean_mm),
            mm(p.shape_std_mm),
            mm(p.tip_mean_mm),
            mm(p.tip_std_mm)
        );
        let _ = writeln!(
            out,
            "Overall, negative: shape {} ± {} mm, tip {} ± {} mm (paper: 0.262 ± 0.144, 0.339 ± 0.202).",
            mm(q.shape_mean_mm),
            mm(q.shape_std_mm),
            mm(q.tip_mean_mm),
            mm(q.tip_std_mm)
        );
    }
    let _ = writeln!(
        out,
        "\nThe paper's Table IV per step, for comparison (positive | negative: shape mean, std, max, tip mean, std):\n"
    );
    for (cycle, step, pos, neg) in TABLE_IV {
        let _ = writeln!(out, "- {cycle} {step}: {pos:?} | {neg:?}");
    }
    Ok(())
}

/// A distinct noise stream per (noise level, step, side, case).
fn stream(level: usize, step: u32, side: usize) -> u64 {
    16 + ((level as u64) << 20) + (u64::from(step) << 4) + side as u64
}

/// Obstacles and contacts (Table V): each case's family swept over both deflections.
fn obstacles(
    out: &mut String,
    engine: &mut Engine,
    truth: &Sensor,
    request: &Request,
    drawn: &mut Vec<Drawn>,
) -> Result<(), Fatal> {
    let sigma = request
        .noise_pm
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .min(1.0);
    let length = truth.manipulator.flexible_length_mm;
    let steps = 10;
    let _ = writeln!(
        out,
        "\n### Obstacles and contacts, σ = {sigma} pm, {steps} shapes from −90° to +90° each — Table V\n"
    );
    let _ = writeln!(
        out,
        "| case | + shape mean ± std | + max | + tip mean ± std | − shape mean ± std | − max | − tip mean ± std | all: shape | all: tip | paper: shape | paper: tip |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|");
    let cases = [
        "obstacle-proximal",
        "obstacle-middle",
        "obstacle-distal",
        "contact-proximal",
        "contact-middle",
        "contact-distal",
    ];
    for (c, case) in cases.iter().enumerate() {
        let profiles = bragg_sim::family(case, steps, length, request.seed)
            .map_err(|e| Fatal(format!("{case}: {e}")))?;
        let mut noise = Noise::new(sigma, request.seed, 1_000 + c as u64)
            .map_err(|e| Fatal(format!("noise {}: not a valid σ", e.0)))?;
        let mut sides: [Vec<FrameMetrics>; 2] = [Vec::new(), Vec::new()];
        for (i, profile) in profiles.iter().enumerate() {
            let (m, t, r) = score(engine, truth, profile, &mut noise)
                .map_err(|e| Fatal(format!("{case}: {e}")))?;
            let side = usize::from(t.last().is_some_and(|p| p[0] < 0.0));
            if i + 1 == profiles.len() && matches!(c, 0 | 3) {
                drawn.push(Drawn {
                    label: format!("{case}, +90°"),
                    truth: xy(&t),
                    reconstructed: xy(&r),
                });
            }
            sides[side].push(m);
        }
        let all: Vec<FrameMetrics> = sides.iter().flatten().copied().collect();
        let (p, q, a) = (
            bragg_sim::overall(&sides[0]),
            bragg_sim::overall(&sides[1]),
            bragg_sim::overall(&all),
        );
        let place = case.split('-').nth(1).unwrap_or("");
        let paper = TABLE_V.iter().find(|(name, _)| *name == place);
        let (paper_shape, paper_tip) = match (case.starts_with("obstacle"), paper) {
            (true, Some((_, v))) => (
                format!("{} ± {}", v[0], v[1]),
                format!("{} ± {}", v[2], v[3]),
            ),
            _ => ("—".to_owned(), "—".to_owned()),
        };
        let _ = writeln!(
            out,
            "| {case} | {} | {} | {} | {} | {} | {} | {} | {} | {paper_shape} | {paper_tip} |",
            pm(&p, true),
            mm(p.shape_max_mm),
            pm(&p, false),
            pm(&q, true),
            mm(q.shape_max_mm),
            pm(&q, false),
            pm(&a, true),
            pm(&a, false)
        );
    }
    let _ = writeln!(
        out,
        "\nThe obstacle cases are idealised (κ = 0 on a 10 mm segment, a kink at each end): a parabola through three\nnode curvatures cannot follow them — the three-node limit of the reference model. The contact cases are\nKirchhoff-rod shapes under the cable moment and a point obstacle: smooth, closer to what a real obstacle does."
    );
    Ok(())
}

fn mm(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3}")
    } else {
        "—".to_owned()
    }
}

fn pm(o: &Overall, shape: bool) -> String {
    if shape {
        format!("{} ± {}", mm(o.shape_mean_mm), mm(o.shape_std_mm))
    } else {
        format!("{} ± {}", mm(o.tip_mean_mm), mm(o.tip_std_mm))
    }
}

/// Run the demo; returns the markdown report and the frames to draw.
pub fn report(request: &Request) -> Result<(String, Vec<Drawn>), Fatal> {
    let truth = embedded(REFERENCE_SENSOR)?;
    let mut engine = Engine::new(bragg_compile::compile(&truth));
    let mut out = String::new();
    let mut drawn = Vec::new();
    let _ = writeln!(
        out,
        "# Bragg demo: the paper's experiments on the reference sensor, simulated\n\nSensor `{}` (embedded), reconstructed with itself: the errors below come from interrogator noise, the\nminimum-norm projection of the two-core node matrices and the three-node curvature profile — not from\ncalibration or camera error, which the paper's figures also contain. Seed {}.",
        truth.name, request.seed
    );
    crate::demo_calibration::report(&mut out, request)?;
    free_bending(&mut out, &mut engine, &truth, request, &mut drawn)?;
    obstacles(&mut out, &mut engine, &truth, request, &mut drawn)?;
    Ok((out, drawn))
}

/// Write the SVG of reconstructed (dashed) against true (solid) centrelines.
pub fn plot(path: &std::path::Path, drawn: &[Drawn]) -> Result<(), Fatal> {
    use plotters::prelude::*;
    let fail = |e: &dyn std::fmt::Display| Fatal(format!("cannot draw {}: {e}", path.display()));
    let root = SVGBackend::new(path, (900, 700)).into_drawing_area();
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

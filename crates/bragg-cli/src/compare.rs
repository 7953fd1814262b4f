//! `bragg compare`: several candidate layouts side by side on the same case suite.
//!
//! Every layout runs the same cases — shape families of the forward model (`bragg-sim`),
//! each made for the layout's own flexible length L (tip-angle sweeps of ±90°, obstacle and
//! contact positions scaled by L/35) — through its own forward model (the truth sensor is
//! the layout itself) and its own engine, so that what differs between the rows is the
//! layout alone: how many nodes and cores, where, and with which node matrices.
//!
//! The default suite is [`DEFAULT_CASES`] (planar families, [`bragg_sim::family`]); when
//! any layout is spatial it also has the spatial families [`bragg_sim::SPATIAL_SHAPES`]
//! (`bend-direction`, `bend-twisting`, `helix`, `s-curve-3d`, `random-smooth-3d`,
//! [`bragg_sim::spatial_family`], simulated by [`bragg_sim::simulate_shape`]). A spatial
//! layout runs the planar families too (bent in its channel plane); a planar layout
//! cannot carry a spatial case and says so in that cell (`cannot carry: `…` bends out of
//! the plane and the layout is planar`), as for any other case it cannot carry. `--cases`
//! takes any of [`bragg_sim::ALL_SHAPES`].
//!
//! Per layout × case (over the case's frames and the noisy trials of each, at the
//! *first* `--noise-pm` value, the working noise level):
//!
//! - shape error mean and max (distance of each true centreline point to the
//!   reconstructed centreline) and tip error mean and max, mm, as `bragg evaluate`;
//! - the bias: the same errors of the noise-free frames, `noise_free_tip_mean_mm` (mean
//!   tip error) and `noise_free_shape_max_mm` (largest shape error), mm — what the layout
//!   gets wrong with a perfect interrogator;
//! - the tip's Monte-Carlo spread: per frame the standard deviation of the reconstructed
//!   tip over the trials (√ of the trace of its population covariance), RMS over the
//!   frames, mm;
//! - the peak true strain of the noise-free frames (from the forward model's
//!   wavelengths), % of the strain limit;
//! - or, instead of numbers, why the layout cannot carry the case: a shape the forward
//!   model cannot place (1 − d·κ ≤ 0), a noise-free frame whose true strain or whose
//!   reconstructed strain at a node (`FrameDiagnostics::max_strain`) is over the strain limit,
//!   or a frame the engine rejects (1 + d·k ≤ 0, arc order, wavelengths outside the
//!   plausible window), noise-free or in any trial at any noise level.
//!
//! Per layout:
//!
//! - `strain_limit_curvature_per_mm`: the smallest over nodes of the validated model's
//!   `max_curvature_per_mm` (the sensor's curvature at which a core reaches the strain
//!   limit), and `strain_limit_manipulator_curvature_per_mm`, [`bragg_sim::strain_bound`]
//!   (the manipulator curvature that does so, with gains, twist and channel offset);
//! - `worst_condition_number`: the largest plain (2-norm) node condition number (null when
//!   infinite). It is in the units of the columns — mm-scaled bending columns against the
//!   unitless temperature column — and does not compare designs (the same cores read
//!   differently with `common_mode` and with `none`);
//! - `worst_scaled_condition_number`: the largest node condition number of the matrix
//!   with unit-norm columns (unit free, 1 for orthogonal columns; null when infinite):
//!   spatial layouts the model's `NodeSystem::scaled_condition_number`; planar layouts
//!   over the unknowns a planar reconstruction needs, the in-plane curvature (the bending
//!   columns turned by the node's twist offset, sin φ_t·A₀ + cos φ_t·A₁) and K_T·ΔT — the
//!   model's figure over all three columns is infinite for every two-core `common_mode`
//!   node;
//! - `noise_gain`: the layout's linearised spread for σ = 1 pm on every grating at the
//!   straight frame (`Engine::noise_gain`, the figure `bragg check` prints):
//!   `tip_mm_per_pm`, `tip_angle_deg_per_pm`, `max_point_mm_per_pm`; and the worst node's
//!   (`bragg_model::Node::noise`) `curvature_per_mm_per_pm` (in-plane curvature for planar
//!   layouts, the curvature vector for spatial ones) and `temperature_k_per_pm` (null when
//!   no node solves for ΔT). Unit free in the sense that matters: it compares layouts
//!   whatever their lever arms or temperature model;
//! - the worst-case bias beside it, so that a layout that is precise but wrong cannot look
//!   best: `worst_bias_tip_mean_mm` and `worst_bias_shape_max_mm`, the largest
//!   `noise_free_tip_mean_mm` and `noise_free_shape_max_mm` over the cases the layout
//!   carries, with their cases (`worst_bias_tip_case`, `worst_bias_shape_case`), and
//!   `cases_carried` (null figures when it carries none);
//! - `us_per_frame`: the median wall time of one `Engine::reconstruct` call over every
//!   frame the suite reconstructed (noise-free and noisy, carried cases or not), µs;
//! - `temperature_leakage_per_mm_k`: a straight sensor heated by each `--temperature-k`
//!   ΔT, noise-free; the largest reconstructed node curvature |κ| divided by |ΔT|, the
//!   largest over the ΔT values, 1/(mm·K); `temperature_tip_mm_per_k` the tip's
//!   displacement from the straight tip divided by |ΔT|, likewise;
//!   `temperature_gradient_leakage_per_mm_k` and `temperature_gradient_tip_mm_per_k` the
//!   same for a linear gradient, `Temperature::Gradient` from 0 K at the sensor tip to ΔT
//!   at s = L (each node at ΔT·s_j/L), per |ΔT| (every layout: one that does not model
//!   temperature shows what a gradient costs it);
//! - `noise_tip_std_mm_per_pm`: at each `--noise-pm` σ > 0 the tip spread above, RMS over
//!   every frame of every case the layout carries, divided by σ; the largest over the σ
//!   values (each is also listed under `noise`);
//! - `predicted_tip_std_mm_per_pm`: the same from the linearised uncertainty
//!   (`Engine::uncertainty`, `Spread::tip_std_mm`, also √ of the trace of the tip
//!   covariance) at each noise-free frame of the same cases — **averaged (RMS) over the
//!   suite's frames**, not at the straight pose — divided by σ, the largest over the σ
//!   values. Per case, `predicted_tip_noise_std_mm` stands beside `tip_noise_std_mm`.
//!
//! JSON (`--format json`):
//!
//! ```json
//! {
//!   "settings": { "cases": ["constant", …], "steps": 7, "noise_pm": [1.0], "trials": 20,
//!                 "temperature_k": [10.0], "seed": 0, "same_length": true },
//!   "layouts": [
//!     { "sensor": "reference-cdm", "file": "sensors/reference-cdm.yaml", "length_mm": 35.0,
//!       "nodes": 3, "cores": 6,
//!       "strain_limit_curvature_per_mm": 0.066, "strain_limit_manipulator_curvature_per_mm": 0.058,
//!       "spatial": false,
//!       "worst_condition_number": 12.3, "worst_scaled_condition_number": 1.03,
//!       "noise_gain": { "tip_mm_per_pm": 0.0027, "tip_angle_deg_per_pm": 0.0059,
//!                       "max_point_mm_per_pm": 0.0027, "curvature_per_mm_per_pm": 4.3e-6,
//!                       "temperature_k_per_pm": 0.07 },
//!       "cases_carried": 9, "worst_bias_tip_mean_mm": 12.1, "worst_bias_tip_case": "obstacle-proximal",
//!       "worst_bias_shape_max_mm": 26.8, "worst_bias_shape_case": "obstacle-proximal",
//!       "us_per_frame": 4.1, "peak_strain_percent_of_limit": 61.0,
//!       "temperature_leakage_per_mm_k": 8.5e-7, "temperature_tip_mm_per_k": 1e-9,
//!       "temperature": [{ "temperature_k": 10.0, "curvature_per_mm_k": 8.5e-7, "tip_mm_per_k": 1e-9 }],
//!       "temperature_gradient_leakage_per_mm_k": 4e-7, "temperature_gradient_tip_mm_per_k": 1e-9,
//!       "temperature_gradient": [{ "temperature_k": 10.0, "curvature_per_mm_k": 4e-7, "tip_mm_per_k": 1e-9 }],
//!       "noise_tip_std_mm_per_pm": 0.01, "predicted_tip_std_mm_per_pm": 0.01,
//!       "noise": [{ "noise_pm": 1.0, "frames": 63, "tip_std_mm": 0.01, "tip_std_mm_per_pm": 0.01,
//!                   "predicted_tip_std_mm": 0.01, "predicted_tip_std_mm_per_pm": 0.01 }],
//!       "cases": [
//!         { "case": "constant", "status": "ok", "frames": 7, "trials": 20,
//!           "shape_mean_mm": …, "shape_max_mm": …, "tip_mean_mm": …, "tip_max_mm": …,
//!           "tip_noise_std_mm": …, "predicted_tip_noise_std_mm": …,
//!           "strain_percent_of_limit": …, "noise_free_tip_mean_mm": …, "noise_free_shape_max_mm": … },
//!         { "case": "contact-distal", "status": "cannot carry: …", "shape_mean_mm": null, … }
//!       ] }
//!   ]
//! }
//! ```
//!
//! Figures that could not be computed are `null`. `--format csv` writes one row per
//! layout × case with the layout's figures repeated on each of its rows (the noise gain
//! as `noise_gain_tip_mm_per_pm`, `noise_gain_tip_angle_deg_per_pm`,
//! `noise_gain_max_point_mm_per_pm`, `noise_gain_curvature_per_mm_per_pm`,
//! `noise_gain_temperature_k_per_pm`). The markdown report opens with a **Figures of
//! merit** table: per layout the cases carried, the worst bias (tip, shape, with the case)
//! next to the noise gain (tip, worst node curvature) and the worst scaled condition
//! number; the **Layouts** table shows both condition numbers (`scaled, plain`) and the
//! uniform and gradient temperature figures.

use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use bragg_engine::Engine;
use bragg_model::{ManipulatorKind, Sensor};
use bragg_sim::{ForwardOptions, FrameMetrics, Noise, Profile, Shape, Simulated, Temperature};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::reconstruct::Fatal;

/// The default case suite (planar families); a suite with a spatial layout adds
/// [`bragg_sim::SPATIAL_SHAPES`] ([`default_cases`]).
pub const DEFAULT_CASES: [&str; 9] = [
    "constant",
    "s-curve",
    "obstacle-proximal",
    "obstacle-middle",
    "obstacle-distal",
    "contact-proximal",
    "contact-middle",
    "contact-distal",
    "random-smooth",
];

/// Default frames per case.
pub const DEFAULT_STEPS: usize = 7;

/// The ChaCha8 streams of the trials' noise: this plus the case's index in
/// [`bragg_sim::ALL_SHAPES`] (the planar families first, as in [`bragg_sim::SHAPES`]). Every noise level of a case uses the same stream, so the levels
/// see the same standard-normal draws, scaled.
const NOISE_STREAM_BASE: u64 = 0x100;

/// Report format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReportFormat {
    /// Markdown tables.
    Markdown,
    /// One JSON object.
    Json,
    /// One CSV row per layout × case.
    Csv,
}

/// What `bragg compare` was asked to do.
#[derive(Debug, Clone)]
pub struct Request {
    /// The layouts' sensor descriptions.
    pub sensors: Vec<PathBuf>,
    /// Case names (shape families, planar or spatial); empty: [`default_cases`].
    pub cases: Vec<String>,
    /// Frames per case.
    pub steps: usize,
    /// Noise levels σ, pm; the first is the working level of the case errors.
    pub noise_pm: Vec<f64>,
    /// Temperature changes of the leakage test, K (non-zero).
    pub temperature_k: Vec<f64>,
    /// Noisy trials per frame (σ > 0).
    pub trials: usize,
    /// Seed of the noise and of `random-smooth`.
    pub seed: u64,
    /// Report format.
    pub format: ReportFormat,
    /// SVG bar chart to write.
    pub plot: Option<PathBuf>,
}

/// The settings echoed in the JSON report.
#[derive(Debug, Serialize)]
struct Settings {
    cases: Vec<String>,
    steps: usize,
    noise_pm: Vec<f64>,
    trials: usize,
    temperature_k: Vec<f64>,
    seed: u64,
    /// Do all layouts have the same flexible length?
    same_length: bool,
}

/// One ΔT of the temperature test.
#[derive(Debug, Clone, Serialize)]
struct TemperatureOut {
    temperature_k: f64,
    curvature_per_mm_k: Option<f64>,
    tip_mm_per_k: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
}

/// The layout's noise gain: the linearised spread for σ = 1 pm on every grating, at the
/// straight frame (`Engine::noise_gain`) and per node (`bragg_model::Node::noise`).
#[derive(Debug, Clone, Serialize)]
struct NoiseGainOut {
    /// RMS radial tip spread, mm per pm.
    tip_mm_per_pm: Option<f64>,
    /// RMS tip direction spread, degrees per pm.
    tip_angle_deg_per_pm: Option<f64>,
    /// The largest RMS spread of a centreline point, mm per pm.
    max_point_mm_per_pm: Option<f64>,
    /// The worst node's curvature spread, 1/mm per pm.
    curvature_per_mm_per_pm: f64,
    /// The worst node's temperature spread, K per pm (null when no node solves for ΔT).
    temperature_k_per_pm: Option<f64>,
}

/// One noise level of the sensitivity test.
#[derive(Debug, Clone, Serialize)]
struct NoiseOut {
    noise_pm: f64,
    /// Frames the spread was taken over.
    frames: usize,
    tip_std_mm: Option<f64>,
    tip_std_mm_per_pm: Option<f64>,
    /// The linearised prediction (`Engine::uncertainty`), RMS over the same frames.
    predicted_tip_std_mm: Option<f64>,
    predicted_tip_std_mm_per_pm: Option<f64>,
}

/// One layout × case.
#[derive(Debug, Clone, Serialize)]
struct CaseOut {
    case: String,
    status: String,
    frames: usize,
    trials: usize,
    shape_mean_mm: Option<f64>,
    shape_max_mm: Option<f64>,
    tip_mean_mm: Option<f64>,
    tip_max_mm: Option<f64>,
    tip_noise_std_mm: Option<f64>,
    predicted_tip_noise_std_mm: Option<f64>,
    strain_percent_of_limit: Option<f64>,
    /// The bias: mean tip error of the noise-free frames, mm.
    noise_free_tip_mean_mm: Option<f64>,
    /// The bias: largest shape error of the noise-free frames, mm.
    noise_free_shape_max_mm: Option<f64>,
}

impl CaseOut {
    fn ok(&self) -> bool {
        self.status == "ok"
    }
}

/// One layout.
#[derive(Debug, Clone, Serialize)]
struct LayoutOut {
    sensor: String,
    file: String,
    length_mm: f64,
    nodes: usize,
    cores: usize,
    strain_limit_curvature_per_mm: f64,
    strain_limit_manipulator_curvature_per_mm: f64,
    /// Is the manipulator spatial?
    spatial: bool,
    /// The plain 2-norm condition number of the worst node (null when infinite): in the
    /// units of the columns, not comparable across designs.
    worst_condition_number: Option<f64>,
    /// The largest column-scaled (unit-free) node condition number (null when infinite).
    worst_scaled_condition_number: Option<f64>,
    noise_gain: NoiseGainOut,
    /// Cases the layout carries, of the suite's.
    cases_carried: usize,
    /// The largest noise-free mean tip error over the carried cases, mm, and its case.
    worst_bias_tip_mean_mm: Option<f64>,
    worst_bias_tip_case: Option<String>,
    /// The largest noise-free shape error over the carried cases, mm, and its case.
    worst_bias_shape_max_mm: Option<f64>,
    worst_bias_shape_case: Option<String>,
    us_per_frame: Option<f64>,
    peak_strain_percent_of_limit: Option<f64>,
    temperature_leakage_per_mm_k: Option<f64>,
    temperature_tip_mm_per_k: Option<f64>,
    temperature: Vec<TemperatureOut>,
    /// The same with a linear gradient ΔT(s) = ΔT·s/L (0 at the sensor tip).
    temperature_gradient_leakage_per_mm_k: Option<f64>,
    temperature_gradient_tip_mm_per_k: Option<f64>,
    temperature_gradient: Vec<TemperatureOut>,
    noise_tip_std_mm_per_pm: Option<f64>,
    predicted_tip_std_mm_per_pm: Option<f64>,
    noise: Vec<NoiseOut>,
    cases: Vec<CaseOut>,
}

#[derive(Debug, Serialize)]
struct Report {
    settings: Settings,
    layouts: Vec<LayoutOut>,
}

/// Run the command; returns the exit status. A case a layout cannot carry is a result,
/// not a failure: the status is 0 whenever every description is valid.
pub fn run(request: &Request) -> Result<u8, Fatal> {
    let request = normalised(request)?;
    let mut sensors = Vec::with_capacity(request.sensors.len());
    let mut invalid = String::new();
    let color = std::io::stderr().is_terminal();
    for path in &request.sensors {
        let checked = crate::check::check_file(path);
        match checked.result {
            Ok(validated) => sensors.push((path.clone(), validated.sensor)),
            Err(_) => invalid.push_str(&checked.text(color)),
        }
    }
    if !invalid.is_empty() {
        return Err(Fatal(invalid));
    }
    let mut request = request;
    if request.cases.is_empty() {
        request.cases = default_cases(sensors.iter().any(|(_, s)| is_spatial(s)));
    }

    let progress = progress_bar((sensors.len() * (request.cases.len() + 1)) as u64);
    let layouts: Vec<LayoutOut> = sensors
        .iter()
        .map(|(path, sensor)| compare_layout(path, sensor, &request, &progress))
        .collect();
    progress.finish_and_clear();

    let first_length = layouts.first().map_or(0.0, |l| l.length_mm);
    let report = Report {
        settings: Settings {
            cases: request.cases.clone(),
            steps: request.steps,
            noise_pm: request.noise_pm.clone(),
            trials: request.trials,
            temperature_k: request.temperature_k.clone(),
            seed: request.seed,
            same_length: layouts.iter().all(|l| l.length_mm == first_length),
        },
        layouts,
    };
    let text = match request.format {
        ReportFormat::Json => {
            let mut text = serde_json::to_string_pretty(&report)
                .map_err(|e| Fatal(format!("cannot format the report: {e}")))?;
            text.push('\n');
            text
        }
        ReportFormat::Markdown => markdown(&report),
        ReportFormat::Csv => csv_table(&report)?,
    };
    if let Some(path) = &request.plot {
        plot(path, &report)?;
    }
    let mut stdout = std::io::stdout().lock();
    // Stdout closed (e.g. piped into `head`): nothing more to say.
    let _ = stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush());
    Ok(crate::EXIT_OK)
}

/// The default suite: [`DEFAULT_CASES`], then the spatial families
/// ([`bragg_sim::SPATIAL_SHAPES`]) when some layout is spatial.
pub fn default_cases(any_spatial: bool) -> Vec<String> {
    let spatial: &[&str] = if any_spatial {
        &bragg_sim::SPATIAL_SHAPES
    } else {
        &[]
    };
    DEFAULT_CASES
        .iter()
        .chain(spatial)
        .map(|&s| s.to_owned())
        .collect()
}

fn is_spatial(sensor: &Sensor) -> bool {
    matches!(sensor.manipulator.kind, ManipulatorKind::Spatial { .. })
}

/// The request with defaults filled in (but the case suite, which depends on the layouts)
/// and every value checked.
fn normalised(request: &Request) -> Result<Request, Fatal> {
    let mut r = request.clone();
    if r.sensors.is_empty() {
        return Err(Fatal("at least one sensor description is needed".into()));
    }
    let mut seen = Vec::new();
    for case in &r.cases {
        if !bragg_sim::ALL_SHAPES.contains(&case.as_str()) {
            return Err(Fatal(format!(
                "unknown case `{case}`; the planar cases are {}; the spatial cases are {}",
                bragg_sim::SHAPES.join(", "),
                bragg_sim::SPATIAL_SHAPES.join(", ")
            )));
        }
        if !seen.contains(case) {
            seen.push(case.clone());
        }
    }
    r.cases = seen;
    if r.noise_pm.is_empty() {
        r.noise_pm = vec![1.0];
    }
    if let Some(bad) = r.noise_pm.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
        return Err(Fatal(format!(
            "--noise-pm {bad}: a standard deviation is finite and non-negative"
        )));
    }
    if r.temperature_k.is_empty() {
        r.temperature_k = vec![10.0];
    }
    if let Some(bad) = r
        .temperature_k
        .iter()
        .find(|t| !(t.is_finite() && **t != 0.0))
    {
        return Err(Fatal(format!(
            "--temperature-k {bad}: a temperature change is finite and not 0"
        )));
    }
    if r.trials == 0 || r.steps == 0 {
        return Err(Fatal("--trials and --steps are at least 1".into()));
    }
    Ok(r)
}

/// A bar on stderr when it is a terminal; nothing otherwise.
fn progress_bar(len: u64) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    if let Ok(style) =
        ProgressStyle::with_template("compare [{bar:30}] {pos}/{len} {msg} ({elapsed})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Per-layout accumulators filled by the cases it carries.
struct Tally {
    /// Wall time of every `reconstruct` call.
    times: Vec<Duration>,
    /// Per noise level, over the frames of the carried cases.
    noise: Vec<NoiseSums>,
}

/// Σ over frames of the tip variance (Monte Carlo and predicted), and the frame counts.
#[derive(Debug, Clone, Copy, Default)]
struct NoiseSums {
    variance: f64,
    frames: usize,
    predicted_variance: f64,
    predicted_frames: usize,
}

impl NoiseSums {
    fn add(&mut self, other: NoiseSums) {
        self.variance += other.variance;
        self.frames += other.frames;
        self.predicted_variance += other.predicted_variance;
        self.predicted_frames += other.predicted_frames;
    }

    /// RMS of the Monte-Carlo and of the predicted tip spreads, mm.
    fn rms(&self) -> (Option<f64>, Option<f64>) {
        let rms = |sum: f64, n: usize| (n > 0).then(|| (sum / n as f64).sqrt());
        (
            rms(self.variance, self.frames),
            rms(self.predicted_variance, self.predicted_frames),
        )
    }
}

fn compare_layout(
    path: &Path,
    sensor: &Sensor,
    request: &Request,
    progress: &ProgressBar,
) -> LayoutOut {
    let mut engine = Engine::new(bragg_compile::compile(sensor));
    let mut tally = Tally {
        times: Vec::new(),
        noise: vec![NoiseSums::default(); request.noise_pm.len()],
    };
    let mut cases = Vec::with_capacity(request.cases.len());
    for case in &request.cases {
        progress.set_message(format!("{}: {case}", sensor.name));
        cases.push(run_case(&mut engine, sensor, case, request, &mut tally));
        progress.inc(1);
    }
    progress.set_message(format!("{}: temperature", sensor.name));
    let temperature: Vec<TemperatureOut> = request
        .temperature_k
        .iter()
        .map(|&dt| heated(&mut engine, sensor, dt, Temperature::Uniform(dt)))
        .collect();
    let temperature_gradient: Vec<TemperatureOut> = request
        .temperature_k
        .iter()
        .map(|&dt| {
            let gradient = Temperature::Gradient {
                tip_k: 0.0,
                base_k: dt,
            };
            heated(&mut engine, sensor, dt, gradient)
        })
        .collect();
    let layout_gain = engine.noise_gain().ok();
    progress.inc(1);

    let noise: Vec<NoiseOut> = request
        .noise_pm
        .iter()
        .zip(&tally.noise)
        .map(|(&sigma, sums)| {
            let (std, predicted) = if sigma > 0.0 {
                sums.rms()
            } else {
                (None, None)
            };
            NoiseOut {
                noise_pm: sigma,
                frames: sums.frames,
                tip_std_mm: std,
                tip_std_mm_per_pm: std.map(|s| s / sigma),
                predicted_tip_std_mm: predicted,
                predicted_tip_std_mm_per_pm: predicted.map(|s| s / sigma),
            }
        })
        .collect();
    let largest = |values: &mut dyn Iterator<Item = f64>| values.reduce(f64::max);
    let worst_condition = sensor
        .nodes
        .iter()
        .map(|n| n.system.condition_number)
        .fold(0.0, f64::max);
    let worst_scaled = sensor
        .nodes
        .iter()
        .map(|n| scaled_condition(sensor, n))
        .fold(0.0, f64::max);
    let noise_gain = NoiseGainOut {
        tip_mm_per_pm: layout_gain.map(|g| g.tip_mm_per_pm),
        tip_angle_deg_per_pm: layout_gain.map(|g| g.tip_angle_deg_per_pm),
        max_point_mm_per_pm: layout_gain.map(|g| g.max_point_mm_per_pm),
        curvature_per_mm_per_pm: sensor
            .nodes
            .iter()
            .map(|n| n.noise.curvature_per_mm_per_pm)
            .fold(0.0, f64::max),
        temperature_k_per_pm: largest(
            &mut sensor
                .nodes
                .iter()
                .filter_map(|n| n.noise.temperature_k_per_pm),
        ),
    };
    let bias = worst_bias(&cases);
    LayoutOut {
        sensor: sensor.name.clone(),
        file: path.display().to_string(),
        length_mm: sensor.manipulator.flexible_length_mm,
        nodes: sensor.nodes.len(),
        cores: sensor.nodes.iter().map(|n| n.cores.len()).sum(),
        strain_limit_curvature_per_mm: sensor
            .nodes
            .iter()
            .map(|n| n.max_curvature_per_mm)
            .fold(f64::INFINITY, f64::min),
        strain_limit_manipulator_curvature_per_mm: bragg_sim::strain_bound(sensor),
        spatial: is_spatial(sensor),
        worst_condition_number: worst_condition.is_finite().then_some(worst_condition),
        worst_scaled_condition_number: worst_scaled.is_finite().then_some(worst_scaled),
        noise_gain,
        cases_carried: cases.iter().filter(|c| c.ok()).count(),
        worst_bias_tip_mean_mm: bias.tip.as_ref().map(|b| b.0),
        worst_bias_tip_case: bias.tip.map(|b| b.1),
        worst_bias_shape_max_mm: bias.shape.as_ref().map(|b| b.0),
        worst_bias_shape_case: bias.shape.map(|b| b.1),
        us_per_frame: median_us(&mut tally.times),
        peak_strain_percent_of_limit: largest(
            &mut cases.iter().filter_map(|c| c.strain_percent_of_limit),
        ),
        temperature_leakage_per_mm_k: largest(
            &mut temperature.iter().filter_map(|t| t.curvature_per_mm_k),
        ),
        temperature_tip_mm_per_k: largest(&mut temperature.iter().filter_map(|t| t.tip_mm_per_k)),
        temperature,
        temperature_gradient_leakage_per_mm_k: largest(
            &mut temperature_gradient
                .iter()
                .filter_map(|t| t.curvature_per_mm_k),
        ),
        temperature_gradient_tip_mm_per_k: largest(
            &mut temperature_gradient.iter().filter_map(|t| t.tip_mm_per_k),
        ),
        temperature_gradient,
        noise_tip_std_mm_per_pm: largest(&mut noise.iter().filter_map(|n| n.tip_std_mm_per_pm)),
        predicted_tip_std_mm_per_pm: largest(
            &mut noise.iter().filter_map(|n| n.predicted_tip_std_mm_per_pm),
        ),
        noise,
        cases,
    }
}

/// A node's unit-free condition number, over the unknowns the layout solves for.
///
/// Spatial: the model's column-scaled condition number
/// (`NodeSystem::scaled_condition_number`: every column of A_j, unit-normed). Planar: the
/// same for the matrix of the unknowns a planar reconstruction needs — the in-plane
/// curvature, whose column is the bending columns turned by the node's twist offset
/// φ_t (sin φ_t·A₀ + cos φ_t·A₁), and K_T·ΔT when the node solves for it. The model's
/// figure is infinite for every planar node with fewer cores than unknowns (two cores and
/// `common_mode`: the out-of-plane column is then parallel to the temperature column or
/// zero); the planar engine's in-plane curvature does not depend on that direction.
fn scaled_condition(sensor: &Sensor, node: &bragg_model::Node) -> f64 {
    if is_spatial(sensor) || node.system.matrix.ncols() < 2 {
        return node.system.scaled_condition_number;
    }
    bragg_model::node_matrix::in_plane_scaled_condition_number(
        &node.system.matrix,
        node.twist_offset_rad,
    )
}

/// A layout's worst bias: the largest noise-free figure over the cases it carries, with
/// the case's name.
#[derive(Debug, Clone, PartialEq, Default)]
struct WorstBias {
    /// The largest noise-free mean tip error, mm.
    tip: Option<(f64, String)>,
    /// The largest noise-free shape error, mm.
    shape: Option<(f64, String)>,
}

fn worst_bias(cases: &[CaseOut]) -> WorstBias {
    let worst = |pick: fn(&CaseOut) -> Option<f64>| {
        cases
            .iter()
            .filter(|c| c.ok())
            .filter_map(|c| pick(c).map(|v| (v, c.case.clone())))
            // The first of equal figures; a NaN (never produced) would not win.
            .fold(None, |best: Option<(f64, String)>, (v, case)| match best {
                Some(b) if !(v > b.0) => Some(b),
                _ => Some((v, case)),
            })
    };
    WorstBias {
        tip: worst(|c| c.noise_free_tip_mean_mm),
        shape: worst(|c| c.noise_free_shape_max_mm),
    }
}

/// The median of the durations, µs.
fn median_us(times: &mut [Duration]) -> Option<f64> {
    if times.is_empty() {
        return None;
    }
    times.sort_unstable();
    let n = times.len();
    let mid = if n % 2 == 1 {
        times[n / 2]
    } else {
        (times[n / 2 - 1] + times[n / 2]) / 2
    };
    Some(mid.as_secs_f64() * 1e6)
}

/// The straight sensor heated by `temperature` (whose size is `dt`: the uniform ΔT, or the
/// gradient's ΔT at s = L), noise-free.
fn heated(
    engine: &mut Engine,
    sensor: &Sensor,
    dt: f64,
    temperature: Temperature,
) -> TemperatureOut {
    let failed = |error: String| TemperatureOut {
        temperature_k: dt,
        curvature_per_mm_k: None,
        tip_mm_per_k: None,
        error: Some(error),
    };
    let options = ForwardOptions {
        temperature,
        ..ForwardOptions::default()
    };
    let sim = match bragg_sim::simulate(sensor, &Profile::Constant(0.0), &options) {
        Ok(sim) => sim,
        Err(e) => return failed(e.to_string()),
    };
    let plan = engine.plan().clone();
    match engine.reconstruct(&sim.wavelengths_nm) {
        Err(e) => failed(format!(
            "rejected: {}",
            crate::reconstruct::describe_frame_error(&e, &plan)
        )),
        Ok(frame) => {
            let kappa = frame
                .nodes
                .iter()
                .map(|n| n.curvature_per_mm.abs())
                .fold(0.0, f64::max);
            TemperatureOut {
                temperature_k: dt,
                curvature_per_mm_k: Some(kappa / dt.abs()),
                tip_mm_per_k: Some(distance(frame.tip, sim.truth.tip) / dt.abs()),
                error: None,
            }
        }
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The population variance of points about their mean: the trace of their covariance.
fn spread(points: &[[f64; 3]]) -> f64 {
    let n = points.len() as f64;
    let mut mean = [0.0; 3];
    for p in points {
        for c in 0..3 {
            mean[c] += p[c] / n;
        }
    }
    points
        .iter()
        .map(|&p| distance(p, mean).powi(2))
        .sum::<f64>()
        / n
}

/// One case on one layout.
fn run_case(
    engine: &mut Engine,
    sensor: &Sensor,
    case: &str,
    request: &Request,
    tally: &mut Tally,
) -> CaseOut {
    let mut out = CaseOut {
        case: case.to_owned(),
        status: "ok".to_owned(),
        frames: 0,
        trials: 0,
        shape_mean_mm: None,
        shape_max_mm: None,
        tip_mean_mm: None,
        tip_max_mm: None,
        tip_noise_std_mm: None,
        predicted_tip_noise_std_mm: None,
        strain_percent_of_limit: None,
        noise_free_tip_mean_mm: None,
        noise_free_shape_max_mm: None,
    };
    let cannot = |mut out: CaseOut, reason: String| {
        out.status = format!("cannot carry: {reason}");
        out
    };
    let length = sensor.manipulator.flexible_length_mm;
    // Each frame's shape, and for a spatial family the label of its sweep value.
    let profiles: Vec<(Option<String>, Shape)> = if bragg_sim::is_spatial_shape(case) {
        if !is_spatial(sensor) {
            return cannot(
                out,
                format!(
                    "`{case}` bends out of the plane and the layout is planar (manipulator kind: planar)"
                ),
            );
        }
        match bragg_sim::spatial_family(case, request.steps, length, request.seed) {
            Ok(frames) => frames
                .into_iter()
                .map(|f| (Some(f.label), Shape::Spatial(f.profile)))
                .collect(),
            Err(e) => return cannot(out, format!("the case cannot be made: {e}")),
        }
    } else {
        match bragg_sim::family(case, request.steps, length, request.seed) {
            Ok(p) => p.into_iter().map(|p| (None, Shape::Planar(p))).collect(),
            Err(e) => return cannot(out, format!("the case cannot be made: {e}")),
        }
    };
    out.frames = profiles.len();
    let plan = engine.plan().clone();

    // Noise-free: can the layout carry every frame, and how close to its strain limit?
    // The true strain comes from the forward model (ΔT = 0 here): ε = (λ/λ₀ − 1)/K_ε.
    let reference = bragg_sim::straight_reference(sensor);
    let limit = sensor.optics.strain_limit;
    let k_strain = sensor.optics.strain_coefficient;
    let mut clean: Vec<Simulated> = Vec::with_capacity(profiles.len());
    let mut clean_metrics: Vec<FrameMetrics> = Vec::with_capacity(profiles.len());
    let mut peak_strain: f64 = 0.0;
    let mut failure = None;
    for (i, (label, shape)) in profiles.iter().enumerate() {
        let sim = match bragg_sim::simulate_shape(sensor, shape, &ForwardOptions::default()) {
            Ok(sim) => sim,
            Err(e) => {
                failure = Some(format!("frame {i}: {e}"));
                break;
            }
        };
        // Which frame: the spatial family's sweep value, or the tip angle, rounded here so
        // that a tip angle of −0.3° does not print as −0°.
        let angle = label.clone().unwrap_or_else(|| {
            format!(
                "tip {:+.0}°",
                sim.truth.tip_angle_rad.to_degrees().round() + 0.0
            )
        });
        let (column, strain) = sim
            .wavelengths_nm
            .iter()
            .zip(&reference)
            .map(|(l, l0)| ((l / l0 - 1.0) / k_strain).abs())
            .enumerate()
            .fold(
                (0, 0.0),
                |best, (c, e)| if e > best.1 { (c, e) } else { best },
            );
        peak_strain = peak_strain.max(strain / limit);
        if strain > limit && failure.is_none() {
            failure = Some(format!(
                "frame {i} ({angle}) strains `{}` to {:.3} %, over the limit {:.3} %",
                plan.columns.get(column).map_or("?", String::as_str),
                100.0 * strain,
                100.0 * limit
            ));
        }
        let start = Instant::now();
        let result = engine.reconstruct(&sim.wavelengths_nm);
        let elapsed = start.elapsed();
        match result {
            Err(e) => {
                if failure.is_none() {
                    failure = Some(format!(
                        "frame {i} ({angle}) rejected: {}",
                        crate::reconstruct::describe_frame_error(&e, &plan)
                    ));
                }
            }
            Ok(frame) => {
                tally.times.push(elapsed);
                clean_metrics.push(bragg_sim::frame_metrics(
                    &sim.truth.centerline,
                    sim.truth.tip,
                    &frame.centerline,
                    frame.tip,
                ));
                let d = frame.diagnostics;
                // A strain the gratings read, not an extrapolated profile running away:
                // that is the reconstruction's failure, which the errors show.
                if d.max_strain > d.strain_limit && failure.is_none() {
                    failure = Some(format!(
                        "frame {i} ({angle}) reads a strain of {:.3} % in `{}`, over the limit {:.3} %",
                        100.0 * d.max_strain,
                        plan.columns
                            .get(d.max_strain_column)
                            .map_or("?", String::as_str),
                        100.0 * d.strain_limit
                    ));
                }
            }
        }
        clean.push(sim);
    }
    if clean.len() == profiles.len() {
        out.strain_percent_of_limit = Some(100.0 * peak_strain);
    }
    if let Some(reason) = failure {
        return cannot(out, reason);
    }
    // The bias: what the layout gets wrong without any noise.
    let noise_free = bragg_sim::overall(&clean_metrics);
    out.noise_free_tip_mean_mm = Some(noise_free.tip_mean_mm);
    out.noise_free_shape_max_mm = Some(noise_free.shape_max_mm);

    // Noisy trials at every level; the first level gives the case's errors.
    let shape_index = bragg_sim::ALL_SHAPES
        .iter()
        .position(|&s| s == case)
        .unwrap_or(0) as u64;
    let mut metrics: Vec<FrameMetrics> = Vec::new();
    let mut noise_sums = vec![NoiseSums::default(); request.noise_pm.len()];
    let mut buffer = vec![0.0; plan.columns.len()];
    let mut tips = Vec::with_capacity(request.trials);
    for (level, &sigma) in request.noise_pm.iter().enumerate() {
        let Ok(mut noise) = Noise::new(sigma, request.seed, NOISE_STREAM_BASE + shape_index) else {
            return cannot(out, format!("σ = {sigma} pm is not a valid noise level"));
        };
        let trials = if sigma > 0.0 { request.trials } else { 1 };
        if level == 0 {
            out.trials = trials;
        }
        for (i, sim) in clean.iter().enumerate() {
            tips.clear();
            for trial in 0..trials {
                buffer.copy_from_slice(&sim.wavelengths_nm);
                noise.apply(&mut buffer);
                let start = Instant::now();
                let result = engine.reconstruct(&buffer);
                let elapsed = start.elapsed();
                match result {
                    Err(e) => {
                        return cannot(
                            out,
                            format!(
                                "frame {i}, trial {trial} at σ = {sigma} pm rejected: {}",
                                crate::reconstruct::describe_frame_error(&e, &plan)
                            ),
                        );
                    }
                    Ok(frame) => {
                        tally.times.push(elapsed);
                        tips.push(frame.tip);
                        if level == 0 {
                            metrics.push(bragg_sim::frame_metrics(
                                &sim.truth.centerline,
                                sim.truth.tip,
                                &frame.centerline,
                                frame.tip,
                            ));
                        }
                    }
                }
            }
            if sigma > 0.0 && trials >= 2 {
                noise_sums[level].variance += spread(&tips);
                noise_sums[level].frames += 1;
            }
            // The linearised prediction at the noise-free frame (not timed: it runs
            // `reconstruct` itself, then the pipeline on dual numbers).
            if sigma > 0.0
                && let Ok(predicted) = engine.uncertainty(&sim.wavelengths_nm, sigma)
            {
                noise_sums[level].predicted_variance += predicted.tip_std_mm.powi(2);
                noise_sums[level].predicted_frames += 1;
            }
        }
    }
    let overall = bragg_sim::overall(&metrics);
    out.shape_mean_mm = Some(overall.shape_mean_mm);
    out.shape_max_mm = Some(overall.shape_max_mm);
    out.tip_mean_mm = Some(overall.tip_mean_mm);
    out.tip_max_mm = Some(metrics.iter().map(|m| m.tip_mm).fold(0.0, f64::max));
    (out.tip_noise_std_mm, out.predicted_tip_noise_std_mm) = noise_sums[0].rms();
    // Only a carried case counts toward the layout's noise figures.
    for (total, sums) in tally.noise.iter_mut().zip(noise_sums) {
        total.add(sums);
    }
    out
}

/// A length in mm for a table: four decimals, or three significant digits below 10⁻³.
fn mm(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-3 {
        format!("{v:.2e}")
    } else {
        format!("{v:.4}")
    }
}

/// A small figure in scientific notation; – when absent.
fn sci(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_owned(), |v| format!("{v:.2e}"))
}

/// Table labels: the description names, with the file where two layouts share a name.
fn labels(layouts: &[LayoutOut]) -> Vec<String> {
    layouts
        .iter()
        .map(|l| {
            let shared = layouts.iter().filter(|o| o.sensor == l.sensor).count() > 1;
            if shared {
                format!("{} ({})", l.sensor, l.file)
            } else {
                l.sensor.clone()
            }
        })
        .collect()
}

fn cell_text(text: &str) -> String {
    text.replace('|', "\\|")
}

fn markdown(report: &Report) -> String {
    let s = &report.settings;
    let layouts = &report.layouts;
    let names = labels(layouts);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Layout comparison: {} layouts × {} cases\n",
        layouts.len(),
        s.cases.len()
    );
    let working = s.noise_pm[0];
    let trials = if working > 0.0 { s.trials } else { 1 };
    let _ = writeln!(
        out,
        "Each layout reconstructs its own forward model's frames (truth sensor = the layout): \
         {} frames per case (`--steps`), each with σ = {working} pm interrogator noise in {trials} \
         trial(s) (seed {}); errors are over frames and trials, in mm.",
        s.steps, s.seed
    );
    let lengths: Vec<String> = layouts.iter().map(|l| format!("{}", l.length_mm)).collect();
    if s.same_length {
        let _ = writeln!(
            out,
            "All layouts sit on a {} mm flexible segment.\n",
            lengths.first().map_or("?", String::as_str)
        );
    } else {
        let _ = writeln!(
            out,
            "**The layouts' manipulators differ in length** ({} mm): each runs the cases scaled \
             to its own length L (tip-angle sweeps of ±90° over L, obstacle and contact \
             positions × L/35), so the errors compare like with like but are not in the same \
             absolute geometry.\n",
            lengths.join(", ")
        );
    }

    let _ = writeln!(out, "## Figures of merit\n");
    let _ = writeln!(
        out,
        "| layout | cases carried | worst bias: mean tip error (mm) | worst bias: max shape error (mm) | noise gain: tip (mm/pm) | noise gain: worst node κ (1/mm per pm) | worst scaled cond. |"
    );
    let _ = writeln!(out, "| --- | ---: | ---: | ---: | ---: | ---: | ---: |");
    let with_case = |v: Option<f64>, case: &Option<String>| match (v, case) {
        (Some(v), Some(case)) => format!("{} ({case})", mm(v)),
        (Some(v), None) => mm(v),
        _ => "–".to_owned(),
    };
    for (l, name) in layouts.iter().zip(&names) {
        let _ = writeln!(
            out,
            "| {} | {} / {} | {} | {} | {} | {} | {} |",
            cell_text(name),
            l.cases_carried,
            l.cases.len(),
            with_case(l.worst_bias_tip_mean_mm, &l.worst_bias_tip_case),
            with_case(l.worst_bias_shape_max_mm, &l.worst_bias_shape_case),
            l.noise_gain
                .tip_mm_per_pm
                .map_or_else(|| "–".to_owned(), mm),
            sci(Some(l.noise_gain.curvature_per_mm_per_pm)),
            l.worst_scaled_condition_number
                .map_or_else(|| "∞".to_owned(), |v| format!("{v:.3}")),
        );
    }

    let _ = writeln!(out, "\n## Layouts\n");
    let _ = writeln!(
        out,
        "| layout | L (mm) | nodes / cores | strain-limit κ: sensor, manipulator (1/mm) | peak strain (% of limit) | cond.: scaled, plain | µs / frame | temperature leakage: uniform, gradient (1/(mm·K)) | tip drift: uniform, gradient (mm/K) | tip std / σ: Monte Carlo (mm/pm) | predicted (mm/pm) |"
    );
    let _ = writeln!(
        out,
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    for (l, name) in layouts.iter().zip(&names) {
        // One figure per noise level above 0, labelled when there are several.
        let per_level = |pick: fn(&NoiseOut) -> Option<f64>| -> String {
            let levels = l.noise.iter().filter(|n| n.noise_pm > 0.0).count();
            let cells: Vec<String> = l
                .noise
                .iter()
                .filter_map(|n| {
                    pick(n).map(|v| {
                        if levels > 1 {
                            format!("{} at {} pm", mm(v), n.noise_pm)
                        } else {
                            mm(v)
                        }
                    })
                })
                .collect();
            if cells.is_empty() {
                "–".to_owned()
            } else {
                cells.join(", ")
            }
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} / {} | {:.4}, {:.4} | {} | {}, {} | {} | {}, {} | {}, {} | {} | {} |",
            cell_text(name),
            l.length_mm,
            l.nodes,
            l.cores,
            l.strain_limit_curvature_per_mm,
            l.strain_limit_manipulator_curvature_per_mm,
            l.peak_strain_percent_of_limit
                .map_or_else(|| "–".to_owned(), |v| format!("{v:.1}")),
            l.worst_scaled_condition_number
                .map_or_else(|| "∞".to_owned(), |v| format!("{v:.3}")),
            l.worst_condition_number
                .map_or_else(|| "∞".to_owned(), |v| format!("{v:.1}")),
            l.us_per_frame
                .map_or_else(|| "–".to_owned(), |v| format!("{v:.2}")),
            sci(l.temperature_leakage_per_mm_k),
            sci(l.temperature_gradient_leakage_per_mm_k),
            sci(l.temperature_tip_mm_per_k),
            sci(l.temperature_gradient_tip_mm_per_k),
            per_level(|n| n.tip_std_mm_per_pm),
            per_level(|n| n.predicted_tip_std_mm_per_pm),
        );
    }

    let header = |out: &mut String, title: &str| {
        let _ = writeln!(out, "\n## {title}\n");
        let _ = write!(out, "| case |");
        for name in &names {
            let _ = write!(out, " {} |", cell_text(name));
        }
        let _ = write!(out, "\n| --- |");
        for _ in &names {
            let _ = write!(out, " ---: |");
        }
        let _ = writeln!(out);
    };
    type Pick = fn(&CaseOut) -> (Option<f64>, Option<f64>);
    let tables: [(&str, Pick); 2] = [
        ("Tip error (mm): mean / max", |c| {
            (c.tip_mean_mm, c.tip_max_mm)
        }),
        ("Shape error (mm): mean / max", |c| {
            (c.shape_mean_mm, c.shape_max_mm)
        }),
    ];
    for (title, pick) in tables {
        header(&mut out, &format!("{title} (best mean in bold)"));
        for (k, case) in s.cases.iter().enumerate() {
            let cells: Vec<Option<&CaseOut>> = layouts.iter().map(|l| l.cases.get(k)).collect();
            let best = cells
                .iter()
                .filter_map(|c| c.filter(|c| c.ok()).and_then(|c| pick(c).0))
                .reduce(f64::min);
            let _ = write!(out, "| {case} |");
            for c in cells {
                let text = match c {
                    Some(c) if c.ok() => match pick(c) {
                        (Some(mean), Some(max)) => {
                            let m = mm(mean);
                            if layouts.len() > 1 && Some(mean) == best {
                                format!("**{m}** / {}", mm(max))
                            } else {
                                format!("{m} / {}", mm(max))
                            }
                        }
                        _ => "–".to_owned(),
                    },
                    Some(c) => cell_text(&c.status),
                    None => "–".to_owned(),
                };
                let _ = write!(out, " {text} |");
            }
            let _ = writeln!(out);
        }
    }

    let temperatures: Vec<String> = s.temperature_k.iter().map(|t| format!("{t} K")).collect();
    let noises: Vec<String> = s
        .noise_pm
        .iter()
        .filter(|&&v| v > 0.0)
        .map(|v| format!("{v} pm"))
        .collect();
    let _ = writeln!(out, "\nWhat the columns mean:\n");
    let _ = writeln!(
        out,
        "- **worst bias**: per case, the reconstruction of its noise-free frames against the \
         truth (mean tip error; largest shape error); the largest over the cases the layout \
         carries, with that case. A layout that is precise but wrong shows it here, beside \
         its noise gain. **Cases carried** counts the cases with figures."
    );
    let _ = writeln!(
        out,
        "- **noise gain**: the linearised spread for σ = 1 pm on every grating at the \
         straight frame (`Engine::noise_gain`, as `bragg check`): the tip's RMS radial \
         spread, and the worst node's curvature spread. **Scaled cond.**: the worst node's \
         condition number with unit-norm columns — unit free, so it compares designs \
         (1 for orthogonal columns); the plain condition number (**cond.** plain) mixes the \
         mm-scaled bending columns with the unitless temperature column and does not."
    );
    let _ = writeln!(
        out,
        "- **strain-limit κ**: the sensor curvature at which the first core of any node reaches \
         the strain limit (the model's `max_curvature_per_mm`, smallest node), and the \
         manipulator curvature that puts it there (with gains, twist and the channel offset). \
         **Peak strain**: the largest true core strain (forward model) of the suite's \
         noise-free frames, cases it cannot carry included."
    );
    let _ = writeln!(
        out,
        "- **temperature leakage**: a straight sensor heated by ΔT = {} (noise-free), \
         uniformly and as a gradient ΔT·s/L from 0 at the sensor tip: the largest \
         reconstructed node curvature per kelvin of ΔT; **tip drift** the tip's \
         displacement per kelvin (largest over the ΔT values).",
        temperatures.join(", ")
    );
    if noises.is_empty() {
        let _ = writeln!(
            out,
            "- **tip std / σ**: not measured (no noise level above 0 pm)."
        );
    } else {
        let _ = writeln!(
            out,
            "- **tip std / σ**: at σ = {}, the Monte-Carlo standard deviation of the \
             reconstructed tip over {} trials (√ trace of its covariance), RMS over every \
             frame of the cases the layout carries, divided by σ; **predicted**: the \
             linearised spread (`Engine::uncertainty`, √ trace of the tip covariance) at \
             each of the same noise-free frames, RMS over them (not at the straight pose), \
             divided by σ.",
            noises.join(", "),
            s.trials
        );
    }
    let _ = writeln!(
        out,
        "- **µs / frame**: median wall time of one `Engine::reconstruct` call over the suite's \
         frames (this machine, now; compare within one run)."
    );
    out
}

fn csv_table(report: &Report) -> Result<String, Fatal> {
    let fail = |e: csv::Error| Fatal(format!("cannot format the CSV: {e}"));
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "sensor",
        "file",
        "length_mm",
        "case",
        "status",
        "frames",
        "trials",
        "shape_mean_mm",
        "shape_max_mm",
        "tip_mean_mm",
        "tip_max_mm",
        "tip_noise_std_mm",
        "predicted_tip_noise_std_mm",
        "strain_percent_of_limit",
        "noise_free_tip_mean_mm",
        "noise_free_shape_max_mm",
        "strain_limit_curvature_per_mm",
        "strain_limit_manipulator_curvature_per_mm",
        "spatial",
        "worst_condition_number",
        "worst_scaled_condition_number",
        "noise_gain_tip_mm_per_pm",
        "noise_gain_tip_angle_deg_per_pm",
        "noise_gain_max_point_mm_per_pm",
        "noise_gain_curvature_per_mm_per_pm",
        "noise_gain_temperature_k_per_pm",
        "cases_carried",
        "worst_bias_tip_mean_mm",
        "worst_bias_tip_case",
        "worst_bias_shape_max_mm",
        "worst_bias_shape_case",
        "us_per_frame",
        "temperature_leakage_per_mm_k",
        "temperature_tip_mm_per_k",
        "temperature_gradient_leakage_per_mm_k",
        "temperature_gradient_tip_mm_per_k",
        "noise_tip_std_mm_per_pm",
        "predicted_tip_std_mm_per_pm",
    ])
    .map_err(fail)?;
    let num = |v: Option<f64>| v.map_or_else(String::new, |v| v.to_string());
    for l in &report.layouts {
        for c in &l.cases {
            w.write_record([
                l.sensor.clone(),
                l.file.clone(),
                l.length_mm.to_string(),
                c.case.clone(),
                c.status.clone(),
                c.frames.to_string(),
                c.trials.to_string(),
                num(c.shape_mean_mm),
                num(c.shape_max_mm),
                num(c.tip_mean_mm),
                num(c.tip_max_mm),
                num(c.tip_noise_std_mm),
                num(c.predicted_tip_noise_std_mm),
                num(c.strain_percent_of_limit),
                num(c.noise_free_tip_mean_mm),
                num(c.noise_free_shape_max_mm),
                l.strain_limit_curvature_per_mm.to_string(),
                l.strain_limit_manipulator_curvature_per_mm.to_string(),
                l.spatial.to_string(),
                num(l.worst_condition_number),
                num(l.worst_scaled_condition_number),
                num(l.noise_gain.tip_mm_per_pm),
                num(l.noise_gain.tip_angle_deg_per_pm),
                num(l.noise_gain.max_point_mm_per_pm),
                l.noise_gain.curvature_per_mm_per_pm.to_string(),
                num(l.noise_gain.temperature_k_per_pm),
                l.cases_carried.to_string(),
                num(l.worst_bias_tip_mean_mm),
                l.worst_bias_tip_case.clone().unwrap_or_default(),
                num(l.worst_bias_shape_max_mm),
                l.worst_bias_shape_case.clone().unwrap_or_default(),
                num(l.us_per_frame),
                num(l.temperature_leakage_per_mm_k),
                num(l.temperature_tip_mm_per_k),
                num(l.temperature_gradient_leakage_per_mm_k),
                num(l.temperature_gradient_tip_mm_per_k),
                num(l.noise_tip_std_mm_per_pm),
                num(l.predicted_tip_std_mm_per_pm),
            ])
            .map_err(fail)?;
        }
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Fatal(format!("cannot format the CSV: {e}")))?;
    String::from_utf8(bytes).map_err(|e| Fatal(format!("cannot format the CSV: {e}")))
}

/// An SVG bar chart of the mean tip error per case, grouped by layout (log scale; a case
/// a layout cannot carry is marked × at the axis).
fn plot(path: &Path, report: &Report) -> Result<(), Fatal> {
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};

    let fail = |e: &dyn std::fmt::Display| Fatal(format!("cannot draw {}: {e}", path.display()));
    let cases = &report.settings.cases;
    let layouts = &report.layouts;
    let names = labels(layouts);
    let n = layouts.len().max(1);
    let values: Vec<f64> = layouts
        .iter()
        .flat_map(|l| {
            l.cases
                .iter()
                .filter(|c| c.ok())
                .filter_map(|c| c.tip_mean_mm)
        })
        .filter(|v| *v > 0.0 && v.is_finite())
        .collect();
    let high = values.iter().copied().fold(1e-3, f64::max) * 2.0;
    let low = values.iter().copied().fold(high, f64::min).max(high * 1e-9) / 2.0;
    let width = (160 * cases.len() as u32).max(480) + 120;
    let root = SVGBackend::new(path, (width, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Mean tip error per case (mm, log scale; × = cannot carry)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..cases.len().max(1) as f64, (low..high).log_scale())
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .y_desc("tip error, mm")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(|e| fail(&e))?;
    let slot = 0.8 / n as f64;
    for (k, (layout, name)) in layouts.iter().zip(&names).enumerate() {
        let color = Palette99::pick(k).to_rgba();
        let bars: Vec<Rectangle<(f64, f64)>> = layout
            .cases
            .iter()
            .enumerate()
            .filter(|(_, c)| c.ok())
            .filter_map(|(i, c)| {
                let v = c.tip_mean_mm?.max(low);
                let x0 = i as f64 + 0.1 + k as f64 * slot;
                Some(Rectangle::new(
                    [(x0, low), (x0 + slot * 0.9, v)],
                    color.filled(),
                ))
            })
            .collect();
        chart
            .draw_series(bars)
            .map_err(|e| fail(&e))?
            .label(name.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], color.filled()));
        let marks: Vec<Text<(f64, f64), String>> = layout
            .cases
            .iter()
            .enumerate()
            .filter(|(_, c)| !c.ok())
            .map(|(i, _)| {
                let x = i as f64 + 0.1 + (k as f64 + 0.45) * slot;
                Text::new(
                    "×".to_owned(),
                    (x, low),
                    ("sans-serif", 16)
                        .into_font()
                        .color(&color)
                        .pos(Pos::new(HPos::Center, VPos::Bottom)),
                )
            })
            .collect();
        chart.draw_series(marks).map_err(|e| fail(&e))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| fail(&e))?;
    // Case names under each group, split at the first hyphen onto two lines.
    let style = ("sans-serif", 13)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    for (i, case) in cases.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(i as f64 + 0.5, low));
        let (first, second) = case.split_once('-').unwrap_or((case.as_str(), ""));
        root.draw(&Text::new(first.to_owned(), (x, y + 6), style.clone()))
            .map_err(|e| fail(&e))?;
        if !second.is_empty() {
            root.draw(&Text::new(second.to_owned(), (x, y + 22), style.clone()))
                .map_err(|e| fail(&e))?;
        }
    }
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Sensor {
        bragg_model::load(text.as_bytes())
            .expect("a shipped sensor is valid")
            .sensor
    }

    fn case(name: &str, status: &str, tip: Option<f64>, shape: Option<f64>) -> CaseOut {
        CaseOut {
            case: name.to_owned(),
            status: status.to_owned(),
            frames: 1,
            trials: 1,
            shape_mean_mm: None,
            shape_max_mm: None,
            tip_mean_mm: None,
            tip_max_mm: None,
            tip_noise_std_mm: None,
            predicted_tip_noise_std_mm: None,
            strain_percent_of_limit: None,
            noise_free_tip_mean_mm: tip,
            noise_free_shape_max_mm: shape,
        }
    }

    #[test]
    fn worst_bias_is_the_largest_over_the_carried_cases() {
        let cases = [
            case("constant", "ok", Some(1e-12), Some(3.0)),
            case("s-curve", "ok", Some(2.0), Some(1.0)),
            // Not carried: its figures (none here, but never counted) do not compete.
            case("helix", "cannot carry: planar", Some(50.0), Some(50.0)),
            case("obstacle-middle", "ok", Some(0.5), Some(2.5)),
        ];
        let bias = worst_bias(&cases);
        assert_eq!(bias.tip, Some((2.0, "s-curve".to_owned())));
        assert_eq!(bias.shape, Some((3.0, "constant".to_owned())));
        // Ties keep the first case.
        let tied = [
            case("a", "ok", Some(1.0), Some(1.0)),
            case("b", "ok", Some(1.0), Some(1.0)),
        ];
        assert_eq!(worst_bias(&tied).tip, Some((1.0, "a".to_owned())));
        let none = [case("helix", "cannot carry: planar", None, None)];
        assert_eq!(worst_bias(&none), WorstBias::default());
    }

    #[test]
    fn spatial_layouts_add_the_spatial_families() {
        assert_eq!(default_cases(false), DEFAULT_CASES);
        let all = default_cases(true);
        assert_eq!(all[..DEFAULT_CASES.len()], DEFAULT_CASES);
        assert_eq!(all[DEFAULT_CASES.len()..], bragg_sim::SPATIAL_SHAPES);
        // Every default case is a family the simulator knows.
        assert!(
            all.iter()
                .all(|c| bragg_sim::ALL_SHAPES.contains(&c.as_str()))
        );
    }

    /// cond of a two-column matrix with unit-normed columns u, v: the singular values are
    /// √(1 ± |cos θ|), cos θ = u·v, so cond = √((1 + |c|)/(1 − |c|)).
    fn two_column_condition(a: &[f64], b: &[f64]) -> f64 {
        let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
        let na = a.iter().map(|x| x * x).sum::<f64>().sqrt();
        let nb = b.iter().map(|x| x * x).sum::<f64>().sqrt();
        let c = (dot / (na * nb)).abs();
        ((1.0 + c) / (1.0 - c)).sqrt()
    }

    #[test]
    fn planar_scaled_condition_is_over_the_in_plane_and_temperature_columns() {
        for text in [
            include_str!("../../../sensors/reference-cdm.yaml"),
            include_str!("../../../sensors/reference-cdm-design.yaml"),
        ] {
            let sensor = load(text);
            for node in &sensor.nodes {
                let a = &node.system.matrix;
                assert_eq!((a.nrows(), a.ncols()), (2, 3), "two cores, common mode");
                // The model's figure over all three columns is infinite (two cores, three
                // unknowns): not a figure to compare.
                assert!(node.system.scaled_condition_number.is_infinite());
                let (sin, cos) = node.twist_offset_rad.sin_cos();
                let in_plane: Vec<f64> =
                    (0..2).map(|i| sin * a[(i, 0)] + cos * a[(i, 1)]).collect();
                let temperature: Vec<f64> = (0..2).map(|i| a[(i, 2)]).collect();
                let expected = two_column_condition(&in_plane, &temperature);
                let got = scaled_condition(&sensor, node);
                assert!(
                    (got / expected - 1.0).abs() < 1e-9,
                    "{}: {got} vs closed form {expected}",
                    node.id
                );
                assert!(got >= 1.0);
            }
        }
        // Three cores 120° apart about the neutral axis: orthogonal columns, exactly 1.
        let three = load(include_str!("../../../sensors/three-fiber-120.yaml"));
        for node in &three.nodes {
            assert!((scaled_condition(&three, node) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn spatial_scaled_condition_is_the_models() {
        let needle = load(include_str!("../../../sensors/needle-three-fiber.yaml"));
        assert!(is_spatial(&needle));
        for node in &needle.nodes {
            assert_eq!(
                scaled_condition(&needle, node),
                node.system.scaled_condition_number
            );
        }
    }
}

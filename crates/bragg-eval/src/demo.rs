//! The paper's experiments, simulated on the embedded reference sensor (what `bragg demo`
//! prints).
//!
//! Every frame is made by the forward model (`bragg-sim`, written apart from the
//! reconstruction) from a known manipulator shape, with seeded interrogator noise, then
//! reconstructed by the engine and scored with the paper's metrics. The paper's published
//! figures ([`crate::paper`]) stand beside ours as anchors: they come from a real sensor
//! with real calibration and camera errors, so they are not targets to tune to.
//!
//! Three experiments, in this order ([`run`]):
//!
//! 1. **Calibration protocol** (§IV-C, Tables II and III, [`calibration`]): the shipped
//!    calibrated sensor plays the built one; the design-form sensor is what a lab starts
//!    from. Node geometry (eq. 21) from the sensing unit alone in grooves, then friction
//!    gains (eq. 22) from the manipulator with the sensor in its channel, on the
//!    geometry-calibrated sensor. Fit on grooves −90°…90° every 10°, validate on −85°…85°
//!    every 10°, as the paper does; each groove's arc is the manipulator's flexible length
//!    L (the paper's jig: 35 mm = its L).
//! 2. **Free bending and straightening** (Table IV): at each requested noise level, the
//!    tip angle steps 18°, 36°, …, 90° and back, each step a constant-curvature bend of
//!    both signs sampled `trials` times.
//! 3. **Obstacles and contacts** (Table V): the `obstacle-*` and `contact-*` shape
//!    families, 10 shapes each from −90° to +90°, split by the sign of the tip's x.
//!
//! Experiments 2 and 3 also reconstruct every frame with the mechanics reconstruction
//! (`sensors/reference-cdm-mechanics.yaml`: the same sensor with `manipulator.mechanics`
//! and `interpolation: mechanics`), the same noisy wavelengths, beside the paper's
//! three-node interpolation; the reports carry its pooled errors and how many frames fell
//! back to the interpolated profile.
//!
//! **The working noise level.** Experiments 1 and 3 run once, at one σ:
//! [`working_noise_pm`], the largest requested level capped at [`WORKING_NOISE_CAP_PM`]
//! (1 pm). Asking the demo for 0, 1 and 5 pm shows how free bending degrades with a noisy
//! interrogator; the calibration and the obstacle sweep stay at a realistic interrogator's
//! level rather than being re-run at each. The reports carry the σ they used and whether
//! the cap applied.
//!
//! **Noise streams** (ChaCha8 streams of the seed, so each experiment's draws are its
//! own): free bending at level n, step s, side k (0 positive, 1 negative) draws from
//! [`free_bending_stream`]; obstacle case c (in [`OBSTACLE_CASES`] order) from
//! [`OBSTACLE_STREAM_BASE`] + c; the calibration's four jigs (geometry fit and validation,
//! gains fit and validation, in that order) share stream [`CALIBRATION_STREAM`].

use std::fmt;

use bragg_calibrate::{Calibration, Fitted, Groove, Jig};
use bragg_engine::{Engine, MechanicsStatus};
use bragg_model::Sensor;
use bragg_sim::{ForwardOptions, FrameMetrics, Noise, Overall, Profile};
use serde::Serialize;

use crate::jig::alone;
use crate::paper;

/// The largest σ of the calibration and obstacle experiments, pm ([`working_noise_pm`]).
pub const WORKING_NOISE_CAP_PM: f64 = 1.0;

/// The noise stream of the calibration jigs.
pub const CALIBRATION_STREAM: u64 = 2_000;

/// The first noise stream of the obstacle cases (case c draws from this + c).
pub const OBSTACLE_STREAM_BASE: u64 = 1_000;

/// The shape families of the obstacle experiment (Table V), in order.
pub const OBSTACLE_CASES: [&str; 6] = [
    "obstacle-proximal",
    "obstacle-middle",
    "obstacle-distal",
    "contact-proximal",
    "contact-middle",
    "contact-distal",
];

/// Shapes per obstacle case.
pub const OBSTACLE_STEPS: usize = 10;

/// The noise stream of free bending at noise level `level` (index into the requested
/// levels), Table IV step `step` and side `side` (0 positive, 1 negative).
pub fn free_bending_stream(level: usize, step: u32, side: usize) -> u64 {
    16 + ((level as u64) << 20) + (u64::from(step) << 4) + side as u64
}

/// The σ of the calibration and obstacle experiments: the largest of `levels` (0 when
/// there are none), at most [`WORKING_NOISE_CAP_PM`]; and whether the cap applied.
pub fn working_noise_pm(levels: &[f64]) -> (f64, bool) {
    let largest = levels.iter().copied().fold(0.0, f64::max);
    if largest > WORKING_NOISE_CAP_PM {
        (WORKING_NOISE_CAP_PM, true)
    } else {
        (largest, false)
    }
}

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Interrogator noise levels of the free-bending experiment, pm.
    pub noise_pm: Vec<f64>,
    /// Noisy trials per shape (the paper sampled five times per step); at least one is
    /// run.
    pub trials: usize,
    /// Seed of the noise.
    pub seed: u64,
}

/// Why the demo could not run.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DemoError {
    /// An embedded sensor does not validate (a build defect).
    EmbeddedSensor(Vec<String>),
    /// A noise level the noise model refuses, pm.
    BadNoise(f64),
    /// A step of an experiment failed: what it was, and why.
    Experiment {
        /// The step (`free bending 18°`, `obstacle-middle`, `jig groove 10°`, …).
        what: String,
        /// Why.
        reason: String,
    },
}

impl fmt::Display for DemoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DemoError::EmbeddedSensor(d) => {
                write!(f, "embedded sensor does not validate: {}", d.join("; "))
            }
            DemoError::BadNoise(sigma) => write!(f, "noise {sigma}: not a valid σ"),
            DemoError::Experiment { what, reason } => write!(f, "{what}: {reason}"),
        }
    }
}

impl std::error::Error for DemoError {}

fn failed(what: impl Into<String>) -> impl FnOnce(String) -> DemoError {
    let what = what.into();
    move |reason| DemoError::Experiment { what, reason }
}

/// Load an embedded sensor.
pub fn embedded(yaml: &str) -> Result<Sensor, DemoError> {
    bragg_model::load(yaml.as_bytes())
        .map(|v| v.sensor)
        .map_err(|d| DemoError::EmbeddedSensor(d.iter().map(ToString::to_string).collect()))
}

fn noise(sigma: f64, seed: u64, stream: u64) -> Result<Noise, DemoError> {
    Noise::new(sigma, seed, stream).map_err(|e| DemoError::BadNoise(e.0))
}

/// Shape and tip errors over a set of frames, mm (the paper's metrics,
/// `bragg_sim::overall`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Errors {
    /// Shape error mean.
    pub shape_mean_mm: f64,
    /// Shape error standard deviation.
    pub shape_std_mm: f64,
    /// Shape error maximum.
    pub shape_max_mm: f64,
    /// Tip error mean.
    pub tip_mean_mm: f64,
    /// Tip error standard deviation.
    pub tip_std_mm: f64,
}

impl From<Overall> for Errors {
    fn from(o: Overall) -> Errors {
        Errors {
            shape_mean_mm: o.shape_mean_mm,
            shape_std_mm: o.shape_std_mm,
            shape_max_mm: o.shape_max_mm,
            tip_mean_mm: o.tip_mean_mm,
            tip_std_mm: o.tip_std_mm,
        }
    }
}

fn errors(frames: &[FrameMetrics]) -> Errors {
    bragg_sim::overall(frames).into()
}

/// One reconstructed frame kept for a plot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Drawn {
    /// Which experiment it comes from (the figure draws each in a panel of its own).
    pub group: DrawnGroup,
    /// Label: the shape (`+36°`, `obstacle-proximal, +90°`).
    pub label: String,
    /// The wavelength noise σ it was reconstructed under, pm.
    pub noise_pm: f64,
    /// Its tip error, mm.
    pub tip_error_mm: f64,
    /// The true centreline (x, y), mm.
    pub truth: Vec<(f64, f64)>,
    /// The reconstructed centreline (x, y), mm.
    pub reconstructed: Vec<(f64, f64)>,
}

/// The experiment a drawn shape comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum DrawnGroup {
    /// Free bending (Table IV).
    FreeBending,
    /// Obstacles and contacts (Table V).
    Obstacles,
}

/// The whole demo.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The reference sensor's name.
    pub sensor: String,
    /// Seed of the noise.
    pub seed: u64,
    /// Tables II and III.
    pub calibration: CalibrationReport,
    /// Table IV, one per requested noise level.
    pub free_bending: Vec<FreeBending>,
    /// Table V.
    pub obstacles: Obstacles,
    /// Frames to draw: the first trial of each bending step at the last noise level, and
    /// the +90° shape of `obstacle-proximal` and `contact-proximal`.
    pub drawn: Vec<Drawn>,
}

/// Run the three experiments.
pub fn run(settings: &Settings) -> Result<Report, DemoError> {
    let truth = embedded(crate::REFERENCE_SENSOR)?;
    let mut engines = Engines {
        interpolated: Engine::new(bragg_compile::compile(&truth)),
        mechanics: Engine::new(bragg_compile::compile(&embedded(crate::MECHANICS_SENSOR)?)),
    };
    let mut drawn = Vec::new();
    let calibration = calibration(settings)?;
    let free_bending = free_bending(&mut engines, &truth, settings, &mut drawn)?;
    let obstacles = obstacles(&mut engines, &truth, settings, &mut drawn)?;
    Ok(Report {
        sensor: truth.name().to_owned(),
        seed: settings.seed,
        calibration,
        free_bending,
        obstacles,
        drawn,
    })
}

/// The reference sensor's two reconstructions: its own (the paper's three-node
/// interpolation) and the mechanics reconstruction of `reference-cdm-mechanics.yaml`
/// (the same sensor with `manipulator.mechanics`), run on the same noisy frames.
struct Engines {
    interpolated: Engine,
    mechanics: Engine,
}

/// A scored frame: its metrics, the true and the reconstructed centrelines; and the
/// mechanics reconstruction's metrics of the same frame, with whether its fit fell back.
struct Scored {
    metrics: FrameMetrics,
    truth: Vec<[f64; 3]>,
    reconstructed: Vec<[f64; 3]>,
    mechanics: FrameMetrics,
    fell_back: bool,
}

/// Simulate `profile` on `truth` with noise, reconstruct with both engines, score them.
fn score(
    engines: &mut Engines,
    truth: &Sensor,
    profile: &Profile,
    noise: &mut Noise,
) -> Result<Scored, String> {
    let sim = bragg_sim::simulate(truth, profile, &ForwardOptions::default())
        .map_err(|e| e.to_string())?;
    let mut wavelengths = sim.wavelengths_nm;
    noise.apply(&mut wavelengths);
    let frame = engines
        .interpolated
        .reconstruct(&wavelengths)
        .map_err(|e| e.to_string())?;
    let metrics = bragg_sim::frame_metrics(
        &sim.truth.centerline,
        sim.truth.tip,
        &frame.centerline,
        frame.tip,
    );
    let reconstructed = frame.centerline.clone();
    let frame = engines
        .mechanics
        .reconstruct(&wavelengths)
        .map_err(|e| format!("mechanics: {e}"))?;
    let mechanics = bragg_sim::frame_metrics(
        &sim.truth.centerline,
        sim.truth.tip,
        &frame.centerline,
        frame.tip,
    );
    let fell_back = matches!(frame.mechanics.status, MechanicsStatus::FellBack(_));
    Ok(Scored {
        metrics,
        truth: sim.truth.centerline,
        reconstructed,
        mechanics,
        fell_back,
    })
}

/// The mechanics reconstruction's errors over a set of frames, and how many fell back.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MechanicsErrors {
    /// Shape and tip errors, as [`Errors`].
    pub errors: Errors,
    /// Frames whose fit fell back to the interpolated profile.
    pub fell_back: usize,
    /// Frames in all.
    pub frames: usize,
}

fn mechanics_errors(scored: &[(FrameMetrics, bool)]) -> MechanicsErrors {
    let frames: Vec<FrameMetrics> = scored.iter().map(|(m, _)| *m).collect();
    MechanicsErrors {
        errors: errors(&frames),
        fell_back: scored.iter().filter(|(_, f)| *f).count(),
        frames: scored.len(),
    }
}

fn xy(points: &[[f64; 3]]) -> Vec<(f64, f64)> {
    points.iter().map(|p| (p[0], p[1])).collect()
}

/// Table IV at one noise level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeBending {
    /// σ, pm.
    pub sigma_pm: f64,
    /// Trials per step and side.
    pub trials: usize,
    /// One per row of the paper's Table IV, in its order.
    pub rows: Vec<FreeBendingRow>,
    /// All positive-deflection frames pooled.
    pub positive: Errors,
    /// All negative-deflection frames pooled.
    pub negative: Errors,
    /// The same frames reconstructed with the reference sensor's mechanics: positive
    /// deflections pooled.
    pub mechanics_positive: MechanicsErrors,
    /// Negative deflections pooled.
    pub mechanics_negative: MechanicsErrors,
}

/// One step of Table IV, simulated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeBendingRow {
    /// Bending or straightening.
    pub cycle: paper::Cycle,
    /// Step n.
    pub step: u32,
    /// Tip angle 18°·n, degrees.
    pub tip_angle_deg: f64,
    /// Positive deflection.
    pub positive: Errors,
    /// Negative deflection.
    pub negative: Errors,
    /// The paper's row.
    pub paper: paper::TableIvRow,
}

/// Free bending and straightening (Table IV) at every requested noise level.
fn free_bending(
    engines: &mut Engines,
    truth: &Sensor,
    settings: &Settings,
    drawn: &mut Vec<Drawn>,
) -> Result<Vec<FreeBending>, DemoError> {
    let length = truth.manipulator().flexible_length_mm;
    let mut levels = Vec::with_capacity(settings.noise_pm.len());
    for (n, &sigma) in settings.noise_pm.iter().enumerate() {
        let mut rows = Vec::with_capacity(paper::TABLE_IV.len());
        let mut pooled: [Vec<FrameMetrics>; 2] = [Vec::new(), Vec::new()];
        let mut pooled_mechanics: [Vec<(FrameMetrics, bool)>; 2] = [Vec::new(), Vec::new()];
        for row in paper::TABLE_IV {
            let angle_deg = row.tip_angle_deg();
            let mut sides = Vec::with_capacity(2);
            for (side, sign) in [1.0_f64, -1.0].into_iter().enumerate() {
                let profile = Profile::Constant(sign * angle_deg.to_radians() / length);
                let mut noise =
                    noise(sigma, settings.seed, free_bending_stream(n, row.step, side))?;
                let mut frames = Vec::new();
                for trial in 0..settings.trials {
                    let scored = score(engines, truth, &profile, &mut noise)
                        .map_err(failed(format!("free bending {angle_deg}°")))?;
                    pooled_mechanics[side].push((scored.mechanics, scored.fell_back));
                    let (m, t, r) = (scored.metrics, scored.truth, scored.reconstructed);
                    if n + 1 == settings.noise_pm.len()
                        && trial == 0
                        && row.cycle == paper::Cycle::Bending
                    {
                        drawn.push(Drawn {
                            group: DrawnGroup::FreeBending,
                            label: format!("{:+}°", sign * angle_deg),
                            noise_pm: sigma,
                            tip_error_mm: m.tip_mm,
                            truth: xy(&t),
                            reconstructed: xy(&r),
                        });
                    }
                    frames.push(m);
                }
                sides.push(errors(&frames));
                pooled[side].extend(frames);
            }
            rows.push(FreeBendingRow {
                cycle: row.cycle,
                step: row.step,
                tip_angle_deg: angle_deg,
                positive: sides[0],
                negative: sides[1],
                paper: row,
            });
        }
        levels.push(FreeBending {
            sigma_pm: sigma,
            trials: settings.trials,
            rows,
            positive: errors(&pooled[0]),
            negative: errors(&pooled[1]),
            mechanics_positive: mechanics_errors(&pooled_mechanics[0]),
            mechanics_negative: mechanics_errors(&pooled_mechanics[1]),
        });
    }
    Ok(levels)
}

/// Table V, simulated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Obstacles {
    /// σ, pm ([`working_noise_pm`]).
    pub sigma_pm: f64,
    /// Was σ capped at [`WORKING_NOISE_CAP_PM`]?
    pub sigma_capped: bool,
    /// Shapes per case.
    pub steps: usize,
    /// One per case of [`OBSTACLE_CASES`].
    pub rows: Vec<ObstacleRow>,
}

/// One obstacle or contact case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObstacleRow {
    /// The shape family.
    pub case: String,
    /// The shapes whose true tip has x ≥ 0.
    pub positive: Errors,
    /// The shapes whose true tip has x < 0.
    pub negative: Errors,
    /// All shapes.
    pub all: Errors,
    /// The paper's Table V row (the `obstacle-*` cases).
    pub paper: Option<paper::TableVRow>,
    /// All shapes reconstructed with the reference sensor's mechanics.
    pub mechanics: MechanicsErrors,
}

/// Obstacles and contacts (Table V): each case's family swept over both deflections.
fn obstacles(
    engines: &mut Engines,
    truth: &Sensor,
    settings: &Settings,
    drawn: &mut Vec<Drawn>,
) -> Result<Obstacles, DemoError> {
    let (sigma, capped) = working_noise_pm(&settings.noise_pm);
    let length = truth.manipulator().flexible_length_mm;
    let mut rows = Vec::with_capacity(OBSTACLE_CASES.len());
    for (c, case) in OBSTACLE_CASES.iter().enumerate() {
        let profiles = bragg_sim::family(case, OBSTACLE_STEPS, length, settings.seed)
            .map_err(|e| failed(*case)(e.to_string()))?;
        let mut noise = noise(sigma, settings.seed, OBSTACLE_STREAM_BASE + c as u64)?;
        let mut sides: [Vec<FrameMetrics>; 2] = [Vec::new(), Vec::new()];
        let mut mechanics = Vec::with_capacity(profiles.len());
        for (i, profile) in profiles.iter().enumerate() {
            let scored = score(engines, truth, profile, &mut noise).map_err(failed(*case))?;
            mechanics.push((scored.mechanics, scored.fell_back));
            let (m, t, r) = (scored.metrics, scored.truth, scored.reconstructed);
            let side = usize::from(t.last().is_some_and(|p| p[0] < 0.0));
            if i + 1 == profiles.len() && matches!(c, 0 | 3) {
                drawn.push(Drawn {
                    group: DrawnGroup::Obstacles,
                    label: format!("{case}, +90°"),
                    noise_pm: sigma,
                    tip_error_mm: m.tip_mm,
                    truth: xy(&t),
                    reconstructed: xy(&r),
                });
            }
            sides[side].push(m);
        }
        let all: Vec<FrameMetrics> = sides.iter().flatten().copied().collect();
        let place = case.split('-').nth(1).unwrap_or("");
        rows.push(ObstacleRow {
            case: (*case).to_owned(),
            positive: errors(&sides[0]),
            negative: errors(&sides[1]),
            all: errors(&all),
            paper: case
                .starts_with("obstacle")
                .then(|| paper::table_v(place).copied())
                .flatten(),
            mechanics: mechanics_errors(&mechanics),
        });
    }
    Ok(Obstacles {
        sigma_pm: sigma,
        sigma_capped: capped,
        steps: OBSTACLE_STEPS,
        rows,
    })
}

/// Tables II and III, simulated: the calibration protocol.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationReport {
    /// σ of the jig frames, pm ([`working_noise_pm`]).
    pub sigma_pm: f64,
    /// Was σ capped at [`WORKING_NOISE_CAP_PM`]?
    pub sigma_capped: bool,
    /// Noisy frames per groove.
    pub trials: usize,
    /// Each groove's arc length, mm (the manipulator's flexible length).
    pub arc_mm: f64,
    /// Node geometry (eq. 21), one row per node and core.
    pub geometry: Vec<GeometryRow>,
    /// The geometry-calibrated sensor on the validation grooves.
    pub geometry_validation: Option<Validation>,
    /// The calibration's notes.
    pub geometry_notes: Vec<String>,
    /// Friction gains (eq. 22), one row per node.
    pub gains: Vec<GainsRow>,
    /// The gains-calibrated sensor on the validation grooves.
    pub gains_validation: Option<Validation>,
    /// The calibration's notes.
    pub gains_notes: Vec<String>,
}

/// One core of one node: the fitted lever arm against the truth (Table II).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeometryRow {
    /// Node id.
    pub node: String,
    /// Fiber id.
    pub fiber: String,
    /// Fitted ℓx, mm.
    pub fitted_lever_x_mm: f64,
    /// True ℓx (Table II), mm.
    pub true_lever_x_mm: f64,
    /// Fitted ℓz, mm.
    pub fitted_lever_z_mm: f64,
    /// True ℓz, mm.
    pub true_lever_z_mm: f64,
    /// Parameter combinations the grooves fix (rank of the Jacobian at ideal data).
    pub structural_rank: usize,
    /// Parameters of the node.
    pub parameters: usize,
    /// The Jacobian's condition number (None when infinite).
    pub condition_number: Option<f64>,
}

/// One node's friction gains: fitted against the truth (Table III).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GainsRow {
    /// Node id.
    pub node: String,
    /// Fitted C_p.
    pub fitted_positive: f64,
    /// True C_p.
    pub true_positive: f64,
    /// Fitted C_n.
    pub fitted_negative: f64,
    /// True C_n.
    pub true_negative: f64,
}

/// A calibrated sensor's errors on the validation grooves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Validation {
    /// Mean |κ error|, 1/mm.
    pub curvature_mean_per_mm: f64,
    /// Standard deviation of |κ error|, 1/mm.
    pub curvature_std_per_mm: f64,
    /// Mean |φ error|, degrees.
    pub direction_mean_deg: f64,
    /// Standard deviation of |φ error|, degrees.
    pub direction_std_deg: f64,
}

impl From<&bragg_calibrate::ErrorStats> for Validation {
    fn from(v: &bragg_calibrate::ErrorStats) -> Validation {
        Validation {
            curvature_mean_per_mm: v.curvature_mean_per_mm,
            curvature_std_per_mm: v.curvature_std_per_mm,
            direction_mean_deg: v.direction_mean_rad.to_degrees(),
            direction_std_deg: v.direction_std_rad.to_degrees(),
        }
    }
}

/// Groove angles from `from` to `to` every 10°.
fn grooves(from: i32, to: i32) -> Vec<f64> {
    (from..=to).step_by(10).map(f64::from).collect()
}

/// A jig of `trials` noisy frames per groove: `truth` bent to constant curvature
/// groove/arc by the forward model.
fn jig(
    truth: &Sensor,
    model: &Sensor,
    angles: &[f64],
    arc: f64,
    trials: usize,
    noise: &mut Noise,
) -> Result<Jig, DemoError> {
    let reference = Jig::reference_wavelengths(model);
    let mut rows = Vec::new();
    for &angle in angles {
        let profile = Profile::Constant(angle.to_radians() / arc);
        let sim = bragg_sim::simulate(truth, &profile, &ForwardOptions::default())
            .map_err(|e| failed(format!("jig groove {angle}°"))(e.to_string()))?;
        for _ in 0..trials {
            let mut w = sim.wavelengths_nm.clone();
            noise.apply(&mut w);
            rows.push((Groove::new(angle, arc), w));
        }
    }
    Jig::from_wavelengths(model, rows, &reference).map_err(|e| failed("jig")(e.to_string()))
}

fn calibrate(
    kind: bragg_calibrate::Kind,
    model: &Sensor,
    fit: &Jig,
    validate: &Jig,
) -> Result<Calibration, DemoError> {
    bragg_calibrate::calibrate(kind, model, fit, Some(validate))
        .map_err(|e| failed(format!("{} calibration", kind.name()))(e.to_string()))
}

/// The calibration protocol (Tables II and III).
pub fn calibration(settings: &Settings) -> Result<CalibrationReport, DemoError> {
    let truth = embedded(crate::REFERENCE_SENSOR)?;
    let design = embedded(crate::DESIGN_SENSOR)?;
    let (sigma, capped) = working_noise_pm(&settings.noise_pm);
    let trials = settings.trials.max(1);
    // The jig's grooves are cut for the manipulator: each bends its flexible length.
    let arc = design.manipulator().flexible_length_mm;
    // Node geometry (eq. 21): the sensing unit alone in the grooves.
    let mut noise = noise(sigma, settings.seed, CALIBRATION_STREAM)?;
    let bare = alone(&truth).map_err(|e| failed("the jig")(e.to_string()))?;
    let fit = jig(&bare, &design, &grooves(-90, 90), arc, trials, &mut noise)?;
    let val = jig(&bare, &design, &grooves(-85, 85), arc, trials, &mut noise)?;
    let geometry = calibrate(bragg_calibrate::Kind::Geometry, &design, &fit, &val)?;
    let mut geometry_rows = Vec::new();
    for n in &geometry.nodes {
        if let Fitted::Geometry(g) = &n.fitted {
            for (k, arm) in g.lever_arms.iter().enumerate() {
                let core = &truth.nodes()[n.node].cores()[k];
                let cond = g.identifiability.condition_number;
                geometry_rows.push(GeometryRow {
                    node: n.id.clone(),
                    fiber: truth.fibers()[core.fiber()].id().to_owned(),
                    fitted_lever_x_mm: arm.x,
                    true_lever_x_mm: core.lever_arm().x,
                    fitted_lever_z_mm: arm.y,
                    true_lever_z_mm: core.lever_arm().y,
                    structural_rank: g.identifiability.structural_rank,
                    parameters: g.identifiability.parameters,
                    condition_number: cond.is_finite().then_some(cond),
                });
            }
        }
    }
    // Friction gains (eq. 22): the manipulator with the sensor in its channel.
    let model = &geometry.sensor;
    let fit = jig(&truth, model, &grooves(-90, 90), arc, trials, &mut noise)?;
    let val = jig(&truth, model, &grooves(-85, 85), arc, trials, &mut noise)?;
    let gains = calibrate(bragg_calibrate::Kind::Gains, model, &fit, &val)?;
    let gains_rows = gains
        .nodes
        .iter()
        .filter_map(|n| match &n.fitted {
            Fitted::Gains(g) => {
                let t = truth.nodes()[n.node].friction();
                Some(GainsRow {
                    node: n.id.clone(),
                    fitted_positive: g.gains.positive,
                    true_positive: t.positive,
                    fitted_negative: g.gains.negative,
                    true_negative: t.negative,
                })
            }
            _ => None,
        })
        .collect();
    Ok(CalibrationReport {
        sigma_pm: sigma,
        sigma_capped: capped,
        trials,
        arc_mm: arc,
        geometry: geometry_rows,
        geometry_validation: geometry.validation.as_ref().map(Validation::from),
        geometry_notes: geometry.notes.clone(),
        gains: gains_rows,
        gains_validation: gains.validation.as_ref().map(Validation::from),
        gains_notes: gains.notes.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mechanics columns are the mechanics sensor's reconstructions of the very frames
    /// the interpolated columns score: recomputed here frame by frame from the family, the
    /// forward model and a fresh engine of `reference-cdm-mechanics.yaml` (noise-free).
    #[test]
    fn the_mechanics_columns_score_the_same_frames_with_the_mechanics_sensor() {
        let truth = embedded(crate::REFERENCE_SENSOR).expect("valid");
        let mechanics_sensor = embedded(crate::MECHANICS_SENSOR).expect("valid");
        let mut engines = Engines {
            interpolated: Engine::new(bragg_compile::compile(&truth)),
            mechanics: Engine::new(bragg_compile::compile(&mechanics_sensor)),
        };
        let settings = Settings {
            noise_pm: vec![0.0],
            trials: 1,
            seed: 0,
        };
        let report = obstacles(&mut engines, &truth, &settings, &mut Vec::new()).expect("runs");
        let length = truth.manipulator().flexible_length_mm;
        let mut engine = Engine::new(bragg_compile::compile(&mechanics_sensor));
        for (row, case) in report.rows.iter().zip(OBSTACLE_CASES) {
            let mut frames = Vec::new();
            let mut fell_back = 0;
            for profile in bragg_sim::family(case, OBSTACLE_STEPS, length, 0).expect("a family") {
                let sim = bragg_sim::simulate(&truth, &profile, &ForwardOptions::default())
                    .expect("simulates");
                let frame = engine
                    .reconstruct(&sim.wavelengths_nm)
                    .expect("reconstructs");
                fell_back += usize::from(matches!(
                    frame.mechanics.status,
                    MechanicsStatus::FellBack(_)
                ));
                frames.push(bragg_sim::frame_metrics(
                    &sim.truth.centerline,
                    sim.truth.tip,
                    &frame.centerline,
                    frame.tip,
                ));
            }
            let want = errors(&frames);
            let got = &row.mechanics;
            assert_eq!(got.frames, OBSTACLE_STEPS, "{case}");
            assert_eq!(got.fell_back, fell_back, "{case}");
            // The warm start carries over between frames in both runs alike.
            assert!(
                (got.errors.tip_mean_mm - want.tip_mean_mm).abs() <= 1e-9
                    && (got.errors.shape_mean_mm - want.shape_mean_mm).abs() <= 1e-9,
                "{case}: {got:?} against {want:?}"
            );
        }
        // The rod models a point contact: on `contact-middle` it beats the three-node
        // parabola (README, "Mechanics reconstruction": 0.49 → 0.19 mm over 19 shapes).
        let middle = &report.rows[OBSTACLE_CASES
            .iter()
            .position(|c| *c == "contact-middle")
            .expect("a case")];
        assert!(
            middle.mechanics.errors.tip_mean_mm < 0.6 * middle.all.tip_mean_mm,
            "{middle:?}"
        );
    }

    #[test]
    fn the_working_noise_level_is_the_largest_capped_at_one_pm() {
        assert_eq!(working_noise_pm(&[0.0, 1.0, 5.0]), (1.0, true));
        assert_eq!(working_noise_pm(&[0.5, 0.25]), (0.5, false));
        assert_eq!(working_noise_pm(&[1.0]), (1.0, false));
        assert_eq!(working_noise_pm(&[]), (0.0, false));
    }

    /// Noise-free jig frames of the calibrated sensor: eq. (22) gives back the paper's
    /// Table III gains (the truth of this simulation), and in-plane grooves fix two of the
    /// four lever-arm parameters of each node (docs/reference-model.md, §IV-C).
    #[test]
    fn the_noise_free_calibration_recovers_table_iii() {
        let report = calibration(&Settings {
            noise_pm: vec![0.0],
            trials: 1,
            seed: 0,
        })
        .expect("runs");
        assert_eq!((report.sigma_pm, report.sigma_capped), (0.0, false));
        assert_eq!(report.arc_mm, paper::JIG_ARC_MM);
        assert_eq!(report.gains.len(), paper::TABLE_III.len());
        for (row, table) in report.gains.iter().zip(&paper::TABLE_III) {
            assert_eq!(row.node, format!("aa{}", table.node));
            assert_eq!(
                (row.true_positive, row.true_negative),
                (table.positive, table.negative)
            );
            assert!(
                (row.fitted_positive - table.positive).abs() < 5e-5,
                "{row:?}"
            );
            assert!(
                (row.fitted_negative - table.negative).abs() < 5e-5,
                "{row:?}"
            );
        }
        assert_eq!(report.geometry.len(), 6);
        assert!(
            report
                .geometry
                .iter()
                .all(|r| (r.structural_rank, r.parameters) == (2, 4))
        );
        let json = serde_json::to_value(&report).expect("serialises");
        assert_eq!(json["gains"][2]["true_negative"], 0.655);
    }
}

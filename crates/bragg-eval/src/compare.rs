//! The layout comparison suite behind `bragg compare`: several candidate layouts side by
//! side on the same cases, as a typed [`Report`] (serde-serialisable; `bragg compare
//! --format json` prints it as it is).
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
//! *first* noise level of the [`Suite`] (`--noise-pm`), the working noise level):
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
//!
//! The noise of the trials: case i of [`bragg_sim::ALL_SHAPES`] draws from ChaCha8 stream
//! [`NOISE_STREAM_BASE`] + i of the seed, the same stream at every noise level (the levels
//! see the same standard-normal draws, scaled), so a case's figures do not depend on which
//! other cases run or in which order.
//!
//! A case's status is a [`CaseStatus`]: carried, or [`CannotCarry`] with the reason and
//! its values; it serialises as the words `bragg compare` prints (`"ok"`,
//! `"cannot carry: …"`).

use std::fmt;
use std::time::{Duration, Instant};

use bragg_engine::{Engine, FrameError};
use bragg_model::{ManipulatorKind, Sensor};
use bragg_sim::{
    ForwardError, ForwardOptions, FrameMetrics, Noise, Profile, Shape, ShapeError, Simulated,
    Temperature,
};
use serde::{Serialize, Serializer};

use crate::describe_frame_error;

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
pub const NOISE_STREAM_BASE: u64 = 0x100;

/// The case suite every layout runs: what `bragg compare` was asked, checked
/// ([`Suite::new`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    /// Case names (shape families of [`bragg_sim::ALL_SHAPES`], no repeats); empty:
    /// [`default_cases`] for the layouts ([`Suite::for_layouts`]).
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
}

/// Why a [`Suite`] cannot run.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SuiteError {
    /// A case that is not a shape family.
    UnknownCase(String),
    /// A noise level that is not finite and non-negative, pm.
    BadNoise(f64),
    /// A temperature change that is not finite and non-zero, K.
    BadTemperature(f64),
    /// No trials or no steps.
    NoTrialsOrSteps,
}

impl fmt::Display for SuiteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SuiteError::UnknownCase(case) => write!(
                f,
                "unknown case `{case}`; the planar cases are {}; the spatial cases are {}",
                bragg_sim::SHAPES.join(", "),
                bragg_sim::SPATIAL_SHAPES.join(", ")
            ),
            SuiteError::BadNoise(bad) => write!(
                f,
                "--noise-pm {bad}: a standard deviation is finite and non-negative"
            ),
            SuiteError::BadTemperature(bad) => write!(
                f,
                "--temperature-k {bad}: a temperature change is finite and not 0"
            ),
            SuiteError::NoTrialsOrSteps => write!(f, "--trials and --steps are at least 1"),
        }
    }
}

impl std::error::Error for SuiteError {}

/// The settings echoed in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settings {
    /// The cases run, in order.
    pub cases: Vec<String>,
    /// Frames per case.
    pub steps: usize,
    /// Noise levels, pm.
    pub noise_pm: Vec<f64>,
    /// Noisy trials per frame.
    pub trials: usize,
    /// Temperature changes of the leakage test, K.
    pub temperature_k: Vec<f64>,
    /// Seed.
    pub seed: u64,
    /// Do all layouts have the same flexible length?
    pub same_length: bool,
}

/// One ΔT of the temperature test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TemperatureOut {
    /// ΔT (uniform), or the gradient's ΔT at s = L, K.
    pub temperature_k: f64,
    /// The largest reconstructed node |κ| per |ΔT|, 1/(mm·K).
    pub curvature_per_mm_k: Option<f64>,
    /// The tip's displacement from the straight tip per |ΔT|, mm/K.
    pub tip_mm_per_k: Option<f64>,
    /// Why the figures are missing.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The layout's noise gain: the linearised spread for σ = 1 pm on every grating, at the
/// straight frame (`Engine::noise_gain`) and per node (`bragg_model::Node::noise`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseGainOut {
    /// RMS radial tip spread, mm per pm.
    pub tip_mm_per_pm: Option<f64>,
    /// RMS tip direction spread, degrees per pm.
    pub tip_angle_deg_per_pm: Option<f64>,
    /// The largest RMS spread of a centreline point, mm per pm.
    pub max_point_mm_per_pm: Option<f64>,
    /// The worst node's curvature spread, 1/mm per pm.
    pub curvature_per_mm_per_pm: f64,
    /// The worst node's temperature spread, K per pm (null when no node solves for ΔT).
    pub temperature_k_per_pm: Option<f64>,
}

/// One noise level of the sensitivity test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseOut {
    /// σ, pm.
    pub noise_pm: f64,
    /// Frames the spread was taken over.
    pub frames: usize,
    /// Monte-Carlo tip spread, RMS over the frames, mm.
    pub tip_std_mm: Option<f64>,
    /// The same per pm of σ.
    pub tip_std_mm_per_pm: Option<f64>,
    /// The linearised prediction (`Engine::uncertainty`), RMS over the same frames, mm.
    pub predicted_tip_std_mm: Option<f64>,
    /// The same per pm of σ.
    pub predicted_tip_std_mm_per_pm: Option<f64>,
}

/// Whether a layout carries a case.
#[derive(Debug, Clone, PartialEq)]
pub enum CaseStatus {
    /// Every frame placed, within the strain limit, and reconstructed, noise-free and in
    /// every trial: the case has figures.
    Carried,
    /// The layout cannot carry the case; the figures that could be made stay.
    CannotCarry(CannotCarry),
}

impl CaseStatus {
    /// Does the layout carry the case?
    pub fn is_carried(&self) -> bool {
        matches!(self, CaseStatus::Carried)
    }
}

impl fmt::Display for CaseStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CaseStatus::Carried => f.write_str("ok"),
            CaseStatus::CannotCarry(why) => write!(f, "cannot carry: {why}"),
        }
    }
}

/// Serialised as its words: `"ok"` or `"cannot carry: …"`.
impl Serialize for CaseStatus {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

/// Why a layout cannot carry a case. Frames are numbered from 0; `label` names the frame
/// (the spatial family's sweep value, or the true tip angle, e.g. `tip +90°`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum CannotCarry {
    /// A spatial case on a planar layout.
    OutOfPlane {
        /// The case.
        case: String,
    },
    /// The family could not be made for the layout's length.
    CaseNotMade(ShapeError),
    /// The forward model cannot place a frame (1 − d·κ ≤ 0, …).
    Unplaceable {
        /// The frame.
        frame: usize,
        /// The forward model's reason.
        error: ForwardError,
    },
    /// A noise-free frame strains a core past the strain limit (forward model).
    TrueStrain {
        /// The frame.
        frame: usize,
        /// Which frame, in words.
        label: String,
        /// The grating column.
        column: String,
        /// The strain, as a fraction.
        strain: f64,
        /// The strain limit, as a fraction.
        limit: f64,
    },
    /// The engine rejects a noise-free frame.
    Rejected {
        /// The frame.
        frame: usize,
        /// Which frame, in words.
        label: String,
        /// The engine's reason.
        error: FrameError,
        /// The reason in words, with the plan's names ([`describe_frame_error`]).
        detail: String,
    },
    /// A noise-free frame's reconstructed strain at a node is over the strain limit.
    ReadStrain {
        /// The frame.
        frame: usize,
        /// Which frame, in words.
        label: String,
        /// The grating column.
        column: String,
        /// The strain, as a fraction.
        strain: f64,
        /// The strain limit, as a fraction.
        limit: f64,
    },
    /// The engine rejects a noisy trial.
    NoisyRejected {
        /// The frame.
        frame: usize,
        /// The trial.
        trial: usize,
        /// σ, pm.
        sigma_pm: f64,
        /// The engine's reason.
        error: FrameError,
        /// The reason in words, with the plan's names.
        detail: String,
    },
    /// A noise level the noise model refuses.
    BadNoise {
        /// σ, pm.
        sigma_pm: f64,
    },
}

impl fmt::Display for CannotCarry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CannotCarry::OutOfPlane { case } => write!(
                f,
                "`{case}` bends out of the plane and the layout is planar (manipulator kind: planar)"
            ),
            CannotCarry::CaseNotMade(e) => write!(f, "the case cannot be made: {e}"),
            CannotCarry::Unplaceable { frame, error } => write!(f, "frame {frame}: {error}"),
            CannotCarry::TrueStrain {
                frame,
                label,
                column,
                strain,
                limit,
            } => write!(
                f,
                "frame {frame} ({label}) strains `{column}` to {:.3} %, over the limit {:.3} %",
                100.0 * strain,
                100.0 * limit
            ),
            CannotCarry::Rejected {
                frame,
                label,
                detail,
                ..
            } => write!(f, "frame {frame} ({label}) rejected: {detail}"),
            CannotCarry::ReadStrain {
                frame,
                label,
                column,
                strain,
                limit,
            } => write!(
                f,
                "frame {frame} ({label}) reads a strain of {:.3} % in `{column}`, over the limit {:.3} %",
                100.0 * strain,
                100.0 * limit
            ),
            CannotCarry::NoisyRejected {
                frame,
                trial,
                sigma_pm,
                detail,
                ..
            } => write!(
                f,
                "frame {frame}, trial {trial} at σ = {sigma_pm} pm rejected: {detail}"
            ),
            CannotCarry::BadNoise { sigma_pm } => {
                write!(f, "σ = {sigma_pm} pm is not a valid noise level")
            }
        }
    }
}

/// One layout × case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseOut {
    /// The case.
    pub case: String,
    /// Carried, or why not.
    pub status: CaseStatus,
    /// Frames of the case.
    pub frames: usize,
    /// Trials per frame at the working noise level.
    pub trials: usize,
    /// Shape error mean at the working noise level, mm.
    pub shape_mean_mm: Option<f64>,
    /// Largest shape error, mm.
    pub shape_max_mm: Option<f64>,
    /// Tip error mean, mm.
    pub tip_mean_mm: Option<f64>,
    /// Largest tip error, mm.
    pub tip_max_mm: Option<f64>,
    /// Monte-Carlo tip spread, RMS over the frames, mm.
    pub tip_noise_std_mm: Option<f64>,
    /// The linearised tip spread, RMS over the frames, mm.
    pub predicted_tip_noise_std_mm: Option<f64>,
    /// The peak true strain of the noise-free frames, % of the strain limit.
    pub strain_percent_of_limit: Option<f64>,
    /// The bias: mean tip error of the noise-free frames, mm.
    pub noise_free_tip_mean_mm: Option<f64>,
    /// The bias: largest shape error of the noise-free frames, mm.
    pub noise_free_shape_max_mm: Option<f64>,
}

impl CaseOut {
    /// Does the layout carry the case?
    pub fn ok(&self) -> bool {
        self.status.is_carried()
    }
}

/// One layout.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LayoutOut {
    /// The description's name.
    pub sensor: String,
    /// Where the description came from (a path, as given).
    pub file: String,
    /// Flexible length L, mm.
    pub length_mm: f64,
    /// Nodes.
    pub nodes: usize,
    /// Cores with a grating at a node, over the nodes.
    pub cores: usize,
    /// The smallest node `max_curvature_per_mm` (sensor curvature at the strain limit).
    pub strain_limit_curvature_per_mm: f64,
    /// The manipulator curvature at the strain limit ([`bragg_sim::strain_bound`]).
    pub strain_limit_manipulator_curvature_per_mm: f64,
    /// Is the manipulator spatial?
    pub spatial: bool,
    /// The plain 2-norm condition number of the worst node (null when infinite): in the
    /// units of the columns, not comparable across designs.
    pub worst_condition_number: Option<f64>,
    /// The largest column-scaled (unit-free) node condition number (null when infinite).
    pub worst_scaled_condition_number: Option<f64>,
    /// The noise gain.
    pub noise_gain: NoiseGainOut,
    /// Cases the layout carries, of the suite's.
    pub cases_carried: usize,
    /// The largest noise-free mean tip error over the carried cases, mm.
    pub worst_bias_tip_mean_mm: Option<f64>,
    /// Its case.
    pub worst_bias_tip_case: Option<String>,
    /// The largest noise-free shape error over the carried cases, mm.
    pub worst_bias_shape_max_mm: Option<f64>,
    /// Its case.
    pub worst_bias_shape_case: Option<String>,
    /// Median wall time of one `Engine::reconstruct` call, µs.
    pub us_per_frame: Option<f64>,
    /// The largest peak strain over the cases, % of the limit.
    pub peak_strain_percent_of_limit: Option<f64>,
    /// Uniform ΔT: the largest curvature leakage, 1/(mm·K).
    pub temperature_leakage_per_mm_k: Option<f64>,
    /// Uniform ΔT: the largest tip drift, mm/K.
    pub temperature_tip_mm_per_k: Option<f64>,
    /// Per uniform ΔT.
    pub temperature: Vec<TemperatureOut>,
    /// The same with a linear gradient ΔT(s) = ΔT·s/L (0 at the sensor tip).
    pub temperature_gradient_leakage_per_mm_k: Option<f64>,
    /// Gradient: the largest tip drift, mm/K.
    pub temperature_gradient_tip_mm_per_k: Option<f64>,
    /// Per gradient ΔT.
    pub temperature_gradient: Vec<TemperatureOut>,
    /// Monte-Carlo tip spread per pm, the largest over the noise levels.
    pub noise_tip_std_mm_per_pm: Option<f64>,
    /// Linearised tip spread per pm, the largest over the noise levels.
    pub predicted_tip_std_mm_per_pm: Option<f64>,
    /// Per noise level.
    pub noise: Vec<NoiseOut>,
    /// Per case, in the suite's order.
    pub cases: Vec<CaseOut>,
}

/// The whole comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// What ran.
    pub settings: Settings,
    /// One per layout, in the order given.
    pub layouts: Vec<LayoutOut>,
}

/// A step of [`compare_layout`], for a progress display.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress<'a> {
    /// Starting a case (by name) or the temperature test (`"temperature"`).
    Starting(&'a str),
    /// That step is done.
    Done,
}

impl Suite {
    /// The suite with defaults filled in (noise 1 pm, ΔT 10 K; the case list stays empty
    /// when none is given: [`Suite::for_layouts`]) and every value checked; repeated cases
    /// run once.
    pub fn new(
        cases: &[String],
        steps: usize,
        noise_pm: &[f64],
        temperature_k: &[f64],
        trials: usize,
        seed: u64,
    ) -> Result<Suite, SuiteError> {
        let mut seen: Vec<String> = Vec::new();
        for case in cases {
            if !bragg_sim::ALL_SHAPES.contains(&case.as_str()) {
                return Err(SuiteError::UnknownCase(case.clone()));
            }
            if !seen.contains(case) {
                seen.push(case.clone());
            }
        }
        let noise_pm = if noise_pm.is_empty() {
            vec![1.0]
        } else {
            noise_pm.to_vec()
        };
        if let Some(&bad) = noise_pm.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
            return Err(SuiteError::BadNoise(bad));
        }
        let temperature_k = if temperature_k.is_empty() {
            vec![10.0]
        } else {
            temperature_k.to_vec()
        };
        if let Some(&bad) = temperature_k
            .iter()
            .find(|t| !(t.is_finite() && **t != 0.0))
        {
            return Err(SuiteError::BadTemperature(bad));
        }
        if trials == 0 || steps == 0 {
            return Err(SuiteError::NoTrialsOrSteps);
        }
        Ok(Suite {
            cases: seen,
            steps,
            noise_pm,
            temperature_k,
            trials,
            seed,
        })
    }

    /// The suite for these layouts: an empty case list becomes [`default_cases`] (with the
    /// spatial families when a layout is spatial).
    pub fn for_layouts(mut self, sensors: &[&Sensor]) -> Suite {
        if self.cases.is_empty() {
            self.cases = default_cases(sensors.iter().any(|s| is_spatial(s)));
        }
        self
    }
}

/// Run the suite on every layout (`(file, sensor)`, in order) and gather the report.
/// `progress` is told of every step.
pub fn compare(
    layouts: &[(String, Sensor)],
    suite: &Suite,
    progress: &mut dyn FnMut(&str, Progress<'_>),
) -> Report {
    let sensors: Vec<&Sensor> = layouts.iter().map(|(_, s)| s).collect();
    let suite = suite.clone().for_layouts(&sensors);
    let layouts: Vec<LayoutOut> = layouts
        .iter()
        .map(|(file, sensor)| {
            compare_layout(file, sensor, &suite, &mut |step| {
                progress(sensor.name(), step)
            })
        })
        .collect();
    let first_length = layouts.first().map_or(0.0, |l| l.length_mm);
    Report {
        settings: Settings {
            cases: suite.cases.clone(),
            steps: suite.steps,
            noise_pm: suite.noise_pm.clone(),
            trials: suite.trials,
            temperature_k: suite.temperature_k.clone(),
            seed: suite.seed,
            same_length: layouts.iter().all(|l| l.length_mm == first_length),
        },
        layouts,
    }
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

/// Is the layout's manipulator spatial?
pub fn is_spatial(sensor: &Sensor) -> bool {
    matches!(sensor.manipulator().kind, ManipulatorKind::Spatial { .. })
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

/// Run the suite on one layout (`file` names where its description came from). `progress`
/// hears [`Progress::Starting`] and [`Progress::Done`] around every case and the
/// temperature test.
pub fn compare_layout(
    file: &str,
    sensor: &Sensor,
    suite: &Suite,
    progress: &mut dyn FnMut(Progress<'_>),
) -> LayoutOut {
    let request = suite;
    let mut engine = Engine::new(bragg_compile::compile(sensor));
    let mut tally = Tally {
        times: Vec::new(),
        noise: vec![NoiseSums::default(); request.noise_pm.len()],
    };
    let mut cases = Vec::with_capacity(request.cases.len());
    for case in &request.cases {
        progress(Progress::Starting(case));
        cases.push(run_case(&mut engine, sensor, case, request, &mut tally));
        progress(Progress::Done);
    }
    progress(Progress::Starting("temperature"));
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
    progress(Progress::Done);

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
        .nodes()
        .iter()
        .map(|n| n.system().condition_number)
        .fold(0.0, f64::max);
    let worst_scaled = sensor
        .nodes()
        .iter()
        .map(|n| scaled_condition(sensor, n))
        .fold(0.0, f64::max);
    let noise_gain = NoiseGainOut {
        tip_mm_per_pm: layout_gain.map(|g| g.tip_mm_per_pm),
        tip_angle_deg_per_pm: layout_gain.map(|g| g.tip_angle_deg_per_pm),
        max_point_mm_per_pm: layout_gain.map(|g| g.max_point_mm_per_pm),
        curvature_per_mm_per_pm: sensor
            .nodes()
            .iter()
            .map(|n| n.noise().curvature_per_mm_per_pm)
            .fold(0.0, f64::max),
        temperature_k_per_pm: largest(
            &mut sensor
                .nodes()
                .iter()
                .filter_map(|n| n.noise().temperature_k_per_pm),
        ),
    };
    let bias = worst_bias(&cases);
    LayoutOut {
        sensor: sensor.name().to_owned(),
        file: file.to_owned(),
        length_mm: sensor.manipulator().flexible_length_mm,
        nodes: sensor.nodes().len(),
        cores: sensor.nodes().iter().map(|n| n.cores().len()).sum(),
        strain_limit_curvature_per_mm: sensor
            .nodes()
            .iter()
            .map(|n| n.max_curvature_per_mm())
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
    if is_spatial(sensor) || node.system().matrix.ncols() < 2 {
        return node.system().scaled_condition_number;
    }
    bragg_model::node_matrix::in_plane_scaled_condition_number(
        &node.system().matrix,
        node.twist_offset_rad(),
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
        Err(e) => failed(format!("rejected: {}", describe_frame_error(&e, &plan))),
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
    request: &Suite,
    tally: &mut Tally,
) -> CaseOut {
    let mut out = CaseOut {
        case: case.to_owned(),
        status: CaseStatus::Carried,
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
    let cannot = |mut out: CaseOut, reason: CannotCarry| {
        out.status = CaseStatus::CannotCarry(reason);
        out
    };
    let length = sensor.manipulator().flexible_length_mm;
    // Each frame's shape, and for a spatial family the label of its sweep value.
    let profiles: Vec<(Option<String>, Shape)> = if bragg_sim::is_spatial_shape(case) {
        if !is_spatial(sensor) {
            return cannot(
                out,
                CannotCarry::OutOfPlane {
                    case: case.to_owned(),
                },
            );
        }
        match bragg_sim::spatial_family(case, request.steps, length, request.seed) {
            Ok(frames) => frames
                .into_iter()
                .map(|f| (Some(f.label), Shape::Spatial(f.profile)))
                .collect(),
            Err(e) => return cannot(out, CannotCarry::CaseNotMade(e)),
        }
    } else {
        match bragg_sim::family(case, request.steps, length, request.seed) {
            Ok(p) => p.into_iter().map(|p| (None, Shape::Planar(p))).collect(),
            Err(e) => return cannot(out, CannotCarry::CaseNotMade(e)),
        }
    };
    out.frames = profiles.len();
    let plan = engine.plan().clone();

    // Noise-free: can the layout carry every frame, and how close to its strain limit?
    // The true strain comes from the forward model (ΔT = 0 here): ε = (λ/λ₀ − 1)/K_ε.
    let reference = bragg_sim::straight_reference(sensor);
    let limit = sensor.optics().strain_limit;
    let k_strain = sensor.optics().strain_coefficient;
    let mut clean: Vec<Simulated> = Vec::with_capacity(profiles.len());
    let mut clean_metrics: Vec<FrameMetrics> = Vec::with_capacity(profiles.len());
    let mut peak_strain: f64 = 0.0;
    let mut failure = None;
    for (i, (label, shape)) in profiles.iter().enumerate() {
        let sim = match bragg_sim::simulate_shape(sensor, shape, &ForwardOptions::default()) {
            Ok(sim) => sim,
            Err(error) => {
                failure = Some(CannotCarry::Unplaceable { frame: i, error });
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
            failure = Some(CannotCarry::TrueStrain {
                frame: i,
                label: angle.clone(),
                column: plan
                    .columns()
                    .get(column)
                    .map_or("?", String::as_str)
                    .to_owned(),
                strain,
                limit,
            });
        }
        let start = Instant::now();
        let result = engine.reconstruct(&sim.wavelengths_nm);
        let elapsed = start.elapsed();
        match result {
            Err(e) => {
                if failure.is_none() {
                    failure = Some(CannotCarry::Rejected {
                        frame: i,
                        label: angle.clone(),
                        detail: describe_frame_error(&e, &plan),
                        error: e,
                    });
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
                    failure = Some(CannotCarry::ReadStrain {
                        frame: i,
                        label: angle.clone(),
                        column: plan
                            .columns()
                            .get(d.max_strain_column)
                            .map_or("?", String::as_str)
                            .to_owned(),
                        strain: d.max_strain,
                        limit: d.strain_limit,
                    });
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
    let mut buffer = vec![0.0; plan.columns().len()];
    let mut tips = Vec::with_capacity(request.trials);
    for (level, &sigma) in request.noise_pm.iter().enumerate() {
        let Ok(mut noise) = Noise::new(sigma, request.seed, NOISE_STREAM_BASE + shape_index) else {
            return cannot(out, CannotCarry::BadNoise { sigma_pm: sigma });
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
                            CannotCarry::NoisyRejected {
                                frame: i,
                                trial,
                                sigma_pm: sigma,
                                detail: describe_frame_error(&e, &plan),
                                error: e,
                            },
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
#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Sensor {
        bragg_model::load(text.as_bytes())
            .expect("a shipped sensor is valid")
            .sensor
    }

    fn case(name: &str, status: CaseStatus, tip: Option<f64>, shape: Option<f64>) -> CaseOut {
        CaseOut {
            case: name.to_owned(),
            status,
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

    fn out_of_plane() -> CaseStatus {
        CaseStatus::CannotCarry(CannotCarry::OutOfPlane {
            case: "helix".to_owned(),
        })
    }

    #[test]
    fn worst_bias_is_the_largest_over_the_carried_cases() {
        let cases = [
            case("constant", CaseStatus::Carried, Some(1e-12), Some(3.0)),
            case("s-curve", CaseStatus::Carried, Some(2.0), Some(1.0)),
            // Not carried: its figures (none here, but never counted) do not compete.
            case("helix", out_of_plane(), Some(50.0), Some(50.0)),
            case("obstacle-middle", CaseStatus::Carried, Some(0.5), Some(2.5)),
        ];
        let bias = worst_bias(&cases);
        assert_eq!(bias.tip, Some((2.0, "s-curve".to_owned())));
        assert_eq!(bias.shape, Some((3.0, "constant".to_owned())));
        // Ties keep the first case.
        let tied = [
            case("a", CaseStatus::Carried, Some(1.0), Some(1.0)),
            case("b", CaseStatus::Carried, Some(1.0), Some(1.0)),
        ];
        assert_eq!(worst_bias(&tied).tip, Some((1.0, "a".to_owned())));
        let none = [case("helix", out_of_plane(), None, None)];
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
            for node in sensor.nodes() {
                let a = &node.system().matrix;
                assert_eq!((a.nrows(), a.ncols()), (2, 3), "two cores, common mode");
                // The model's figure over all three columns is infinite (two cores, three
                // unknowns): not a figure to compare.
                assert!(node.system().scaled_condition_number.is_infinite());
                let (sin, cos) = node.twist_offset_rad().sin_cos();
                let in_plane: Vec<f64> =
                    (0..2).map(|i| sin * a[(i, 0)] + cos * a[(i, 1)]).collect();
                let temperature: Vec<f64> = (0..2).map(|i| a[(i, 2)]).collect();
                let expected = two_column_condition(&in_plane, &temperature);
                let got = scaled_condition(&sensor, node);
                assert!(
                    (got / expected - 1.0).abs() < 1e-9,
                    "{}: {got} vs closed form {expected}",
                    node.id()
                );
                assert!(got >= 1.0);
            }
        }
        // Three cores 120° apart about the neutral axis: orthogonal columns, exactly 1.
        let three = load(include_str!("../../../sensors/three-fiber-120.yaml"));
        for node in three.nodes() {
            assert!((scaled_condition(&three, node) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn spatial_scaled_condition_is_the_models() {
        let needle = load(include_str!("../../../sensors/needle-three-fiber.yaml"));
        assert!(is_spatial(&needle));
        for node in needle.nodes() {
            assert_eq!(
                scaled_condition(&needle, node),
                node.system().scaled_condition_number
            );
        }
    }

    fn suite(cases: &[&str]) -> Suite {
        let cases: Vec<String> = cases.iter().map(|c| (*c).to_owned()).collect();
        Suite::new(&cases, 2, &[1.0], &[10.0], 2, 0).expect("a valid suite")
    }

    #[test]
    fn the_suite_checks_its_values_and_fills_defaults() {
        let s = Suite::new(&[], 3, &[], &[], 4, 7).expect("valid");
        assert_eq!(
            (s.noise_pm.clone(), s.temperature_k.clone()),
            (vec![1.0], vec![10.0])
        );
        let reference = load(include_str!("../../../sensors/reference-cdm.yaml"));
        let needle = load(include_str!("../../../sensors/needle-three-fiber.yaml"));
        assert_eq!(s.clone().for_layouts(&[&reference]).cases, DEFAULT_CASES);
        assert_eq!(
            s.for_layouts(&[&reference, &needle]).cases.len(),
            DEFAULT_CASES.len() + bragg_sim::SPATIAL_SHAPES.len()
        );
        let twice = ["constant".to_owned(), "constant".to_owned()];
        assert_eq!(
            Suite::new(&twice, 1, &[], &[], 1, 0).map(|s| s.cases),
            Ok(vec!["constant".to_owned()])
        );
        let bad = ["no-such-case".to_owned()];
        assert_eq!(
            Suite::new(&bad, 1, &[], &[], 1, 0),
            Err(SuiteError::UnknownCase("no-such-case".to_owned()))
        );
        assert!(matches!(
            Suite::new(&[], 1, &[f64::NAN], &[], 1, 0),
            Err(SuiteError::BadNoise(v)) if v.is_nan()
        ));
        assert!(matches!(
            Suite::new(&[], 1, &[-1.0], &[], 1, 0),
            Err(SuiteError::BadNoise(v)) if v == -1.0
        ));
        assert_eq!(
            Suite::new(&[], 1, &[], &[0.0], 1, 0),
            Err(SuiteError::BadTemperature(0.0))
        );
        assert_eq!(
            Suite::new(&[], 0, &[], &[], 1, 0),
            Err(SuiteError::NoTrialsOrSteps)
        );
    }

    /// A planar shipped layout on a planar and a spatial case: the case list in order, the
    /// planar case carried with figures, the spatial one refused for being out of plane,
    /// and the report's JSON the words `bragg compare` prints.
    #[test]
    fn a_shipped_planar_layout_carries_the_planar_case_and_not_the_helix() {
        let sensor = load(include_str!("../../../sensors/reference-cdm.yaml"));
        let mut steps = Vec::new();
        let report = compare(
            &[("reference-cdm.yaml".to_owned(), sensor)],
            &suite(&["constant", "helix"]),
            &mut |name, step| steps.push(format!("{name}: {step:?}")),
        );
        assert_eq!(report.settings.cases, ["constant", "helix"]);
        // Each case and the temperature test, started and done.
        assert_eq!(
            steps,
            [
                "reference-cdm: Starting(\"constant\")",
                "reference-cdm: Done",
                "reference-cdm: Starting(\"helix\")",
                "reference-cdm: Done",
                "reference-cdm: Starting(\"temperature\")",
                "reference-cdm: Done",
            ]
        );
        let layout = &report.layouts[0];
        assert_eq!((layout.nodes, layout.cores, layout.spatial), (3, 6, false));
        let names: Vec<&str> = layout.cases.iter().map(|c| c.case.as_str()).collect();
        assert_eq!(names, ["constant", "helix"]);
        let (constant, helix) = (&layout.cases[0], &layout.cases[1]);
        assert_eq!(constant.status, CaseStatus::Carried);
        assert_eq!((constant.frames, constant.trials), (2, 2));
        assert!(constant.tip_mean_mm.is_some_and(|v| v > 0.0));
        assert_eq!(
            helix.status,
            CaseStatus::CannotCarry(CannotCarry::OutOfPlane {
                case: "helix".to_owned()
            })
        );
        assert!(helix.tip_mean_mm.is_none());
        assert_eq!(layout.cases_carried, 1);
        assert_eq!(layout.worst_bias_tip_case.as_deref(), Some("constant"));
        let json = serde_json::to_value(&report).expect("serialises");
        assert_eq!(json["layouts"][0]["cases"][0]["status"], "ok");
        assert_eq!(
            json["layouts"][0]["cases"][1]["status"],
            "cannot carry: `helix` bends out of the plane and the layout is planar (manipulator kind: planar)"
        );
    }

    /// With a strain limit of 0.01 % the ±90° constant bend strains a core past it: the
    /// case is refused at its first frame with the strain and the limit as values.
    #[test]
    fn a_layout_over_its_strain_limit_says_which_frame_and_core() {
        let yaml = include_str!("../../../sensors/reference-cdm.yaml")
            .replace("strain_limit_percent: 1.5", "strain_limit_percent: 0.01");
        let sensor = load(&yaml);
        let out = compare_layout("x", &sensor, &suite(&["constant"]), &mut |_| {});
        match &out.cases[0].status {
            CaseStatus::CannotCarry(CannotCarry::TrueStrain {
                frame,
                column,
                strain,
                limit,
                ..
            }) => {
                assert_eq!(*frame, 0);
                assert!((limit - 1e-4).abs() < 1e-18, "{limit}");
                assert!(strain > limit, "{strain}");
                assert!(
                    column.ends_with(".aa1")
                        || column.ends_with(".aa2")
                        || column.ends_with(".aa3")
                );
            }
            other => panic!("{other:?}"),
        }
        assert!(!out.cases[0].ok());
        assert_eq!(out.cases_carried, 0);
        assert!(
            out.cases[0]
                .status
                .to_string()
                .starts_with("cannot carry: frame 0 (tip -90°) strains `")
        );
    }
}

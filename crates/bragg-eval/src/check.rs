//! `bragg check --format json`'s report: what the model derives from a description (the
//! neutral axis, the bending stiffness, each node's matrix, SVD and noise gain, the
//! layout's noise gain), or every diagnostic of an invalid one — as typed, serialisable
//! data, so the command line and the Python package report the same thing.

use bragg_model::{Diagnostic, Sensor, Severity, Validated};
use serde::Serialize;

/// The JSON contract of one checked file.
#[derive(Debug, Serialize)]
pub struct CheckReport {
    /// The file as given on the command line.
    pub file: String,
    /// The description's name, when it parsed.
    pub name: Option<String>,
    /// No errors?
    pub valid: bool,
    /// Neutral axis (modulus-weighted centroid) in the section frame.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub neutral_axis: Option<NeutralAxis>,
    /// Bending stiffness for in-plane bending (φ = 0), N·mm².
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bending_stiffness_n_mm2: Option<f64>,
    /// The full bending stiffness tensor about the neutral axis, N·mm².
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bending_stiffness_tensor_n_mm2: Option<StiffnessTensor>,
    /// Per node.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub nodes: Vec<NodeReport>,
    /// The layout's spread under 1 pm of independent noise on every grating, at the
    /// straight frame.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_gain: Option<LayoutNoise>,
    /// The `acquisition` section: per interrogator channel the gratings' peak windows, in
    /// ascending wavelength (absent without the section).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub acquisition: Option<Vec<ChannelReport>>,
    /// Errors (empty when valid).
    pub errors: Vec<DiagnosticReport>,
    /// Warnings.
    pub warnings: Vec<DiagnosticReport>,
}

/// One interrogator channel of the `acquisition` section.
#[derive(Debug, Serialize)]
pub struct ChannelReport {
    /// The channel, 1-based.
    pub channel: u32,
    /// Its gratings' windows, ascending.
    pub windows: Vec<WindowReport>,
}

/// A grating's peak window.
#[derive(Debug, Serialize)]
pub struct WindowReport {
    /// The frame column its peak feeds.
    pub column: String,
    /// The grating (node or reference grating id).
    pub grating: String,
    /// λ₀, nm.
    pub reference_nm: f64,
    /// Lower edge (inside), nm.
    pub low_nm: f64,
    /// Upper edge (outside), nm.
    pub high_nm: f64,
    /// Given in the description (not derived)?
    pub explicit: bool,
}

/// The channel map of `sensor`'s acquisition section, if it has one.
pub fn acquisition_report(sensor: &Sensor) -> Option<Vec<ChannelReport>> {
    sensor.acquisition().map(|map| {
        map.channels()
            .iter()
            .map(|c| ChannelReport {
                channel: c.channel,
                windows: c
                    .windows
                    .iter()
                    .map(|w| WindowReport {
                        column: w.column.clone(),
                        grating: w.grating.clone(),
                        reference_nm: w.reference_nm,
                        low_nm: w.low_nm,
                        high_nm: w.high_nm,
                        explicit: w.explicit,
                    })
                    .collect(),
            })
            .collect()
    })
}

/// Neutral axis position.
#[derive(Debug, Serialize)]
pub struct NeutralAxis {
    /// x, mm.
    pub x_mm: f64,
    /// z, mm.
    pub z_mm: f64,
}

/// Bending stiffness tensor.
#[derive(Debug, Serialize)]
pub struct StiffnessTensor {
    /// Σ E (I + A (z − z_c)²).
    pub about_x: f64,
    /// Σ E (I + A (x − x_c)²).
    pub about_z: f64,
    /// Σ E A (x − x_c)(z − z_c).
    pub product: f64,
}

/// One node of a valid description.
#[derive(Debug, Serialize)]
pub struct NodeReport {
    /// Node id.
    pub id: String,
    /// Arc position from the sensor tip, mm.
    pub arc_position_mm: f64,
    /// Fiber ids of the matrix rows.
    pub fibers: Vec<String>,
    /// A_j, rows in fiber order; columns κ·sin φ, κ·cos φ (, K_T·ΔT) (, τ).
    pub matrix: Vec<Vec<f64>>,
    /// Does the node estimate the fiber's twist rate τ (the last column)?
    pub estimates_twist: bool,
    /// The solve map: A_j⁺, or with `reference_core` the two-stage map (temperature from
    /// the reference cores, then bending from the others).
    pub pseudo_inverse: Vec<Vec<f64>>,
    /// Numerical rank.
    pub rank: usize,
    /// Singular values, non-increasing.
    pub singular_values: Vec<f64>,
    /// 2-norm condition number (null when infinite).
    pub condition_number: f64,
    /// Condition number of the matrix with unit-norm columns (null when infinite): unit
    /// free, comparable across designs.
    pub scaled_condition_number: f64,
    /// Spread of the node's solution under 1 pm of independent noise per core.
    pub noise_gain: NodeNoise,
    /// Largest curvature before any core reaches the strain limit, 1/mm.
    pub max_curvature_per_mm: f64,
}

/// The layout's noise gain (`bragg_engine::NoiseGain`).
#[derive(Debug, Serialize)]
pub struct LayoutNoise {
    /// RMS radial tip spread, mm per pm.
    pub tip_mm_per_pm: f64,
    /// RMS tip direction spread, degrees per pm.
    pub tip_angle_deg_per_pm: f64,
    /// Largest RMS spread of a centreline point, mm per pm.
    pub max_point_mm_per_pm: f64,
}

/// A node's noise gain (`bragg_model::NoiseGain`).
#[derive(Debug, Serialize)]
pub struct NodeNoise {
    /// Curvature spread, 1/mm per pm: in-plane curvature (planar) or curvature vector
    /// (spatial).
    pub curvature_per_mm_per_pm: f64,
    /// Temperature spread, K per pm (when the node solves for temperature).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub temperature_k_per_pm: Option<f64>,
    /// Twist-rate spread, rad/mm per pm (when the node solves for twist).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub twist_rad_per_mm_per_pm: Option<f64>,
}

/// A diagnostic in the JSON report.
#[derive(Debug, Serialize)]
pub struct DiagnosticReport {
    /// Field path (empty for the whole document).
    pub path: String,
    /// What is wrong.
    pub message: String,
    /// What to do.
    pub hint: Option<String>,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// 1-based column, when known.
    pub column: Option<usize>,
}

impl From<&Diagnostic> for DiagnosticReport {
    fn from(d: &Diagnostic) -> Self {
        DiagnosticReport {
            path: d.path.clone(),
            message: d.message.clone(),
            hint: d.hint.clone(),
            line: d.location.map(|l| l.line),
            column: d.location.map(|l| l.column),
        }
    }
}

fn rows(m: &bragg_model::math::DMat) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

impl CheckReport {
    /// The report on `file` (named as the user gave it), from the outcome of loading it.
    pub fn new<D>(file: &str, result: &Result<Validated, D>) -> CheckReport
    where
        D: std::ops::Deref<Target = [Diagnostic]>,
    {
        match result {
            Ok(v) => {
                let s = &v.sensor;
                let p = &s.section().properties;
                CheckReport {
                    file: file.to_owned(),
                    name: Some(s.name().to_owned()),
                    valid: true,
                    neutral_axis: Some(NeutralAxis {
                        x_mm: p.centroid.x,
                        z_mm: p.centroid.y,
                    }),
                    bending_stiffness_n_mm2: Some(p.bending.in_direction(0.0)),
                    bending_stiffness_tensor_n_mm2: Some(StiffnessTensor {
                        about_x: p.bending.about_x,
                        about_z: p.bending.about_z,
                        product: p.bending.product,
                    }),
                    nodes: node_reports(s),
                    noise_gain: layout_noise(s).map(|g| LayoutNoise {
                        tip_mm_per_pm: g.tip_mm_per_pm,
                        tip_angle_deg_per_pm: g.tip_angle_deg_per_pm,
                        max_point_mm_per_pm: g.max_point_mm_per_pm,
                    }),
                    acquisition: acquisition_report(s),
                    errors: Vec::new(),
                    warnings: v.warnings.iter().map(DiagnosticReport::from).collect(),
                }
            }
            Err(diagnostics) => CheckReport {
                file: file.to_owned(),
                name: None,
                valid: false,
                neutral_axis: None,
                bending_stiffness_n_mm2: None,
                bending_stiffness_tensor_n_mm2: None,
                nodes: Vec::new(),
                noise_gain: None,
                acquisition: None,
                errors: of_severity(diagnostics, Severity::Error),
                warnings: of_severity(diagnostics, Severity::Warning),
            },
        }
    }
}

/// The layout's noise gain, from the engine at the straight frame.
pub fn layout_noise(s: &Sensor) -> Option<bragg_engine::NoiseGain> {
    bragg_engine::Engine::new(bragg_compile::compile(s))
        .noise_gain()
        .ok()
}

fn node_reports(s: &Sensor) -> Vec<NodeReport> {
    s.nodes()
        .iter()
        .map(|n| NodeReport {
            id: n.id().to_owned(),
            arc_position_mm: n.arc_position_mm(),
            fibers: n
                .cores()
                .iter()
                .map(|c| s.fibers()[c.fiber()].id().to_owned())
                .collect(),
            matrix: rows(&n.system().matrix),
            estimates_twist: n.estimates_twist(),
            pseudo_inverse: rows(&n.system().pseudo_inverse),
            rank: n.system().rank,
            singular_values: n.system().singular_values.clone(),
            condition_number: n.system().condition_number,
            scaled_condition_number: n.system().scaled_condition_number,
            noise_gain: NodeNoise {
                curvature_per_mm_per_pm: n.noise().curvature_per_mm_per_pm,
                temperature_k_per_pm: n.noise().temperature_k_per_pm,
                twist_rad_per_mm_per_pm: n.noise().twist_rad_per_mm_per_pm,
            },
            max_curvature_per_mm: n.max_curvature_per_mm(),
        })
        .collect()
}

fn of_severity(diagnostics: &[Diagnostic], severity: Severity) -> Vec<DiagnosticReport> {
    diagnostics
        .iter()
        .filter(|d| d.severity == severity)
        .map(DiagnosticReport::from)
        .collect()
}

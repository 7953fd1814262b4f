//! # bragg-calibrate — calibration from jig data (paper §IV-C)
//!
//! A side stage of the data flow: it takes a validated [`bragg_model::Sensor`] and the
//! observations of a calibration jig — grooves of known bend angle over a known arc
//! length, each with the relative wavelength shifts Λ of every grating — and fits what the
//! reference model leaves to calibration:
//!
//! - [`geometry`]: each node's polar lever arms (r, α) per core, eq. (21), by
//!   Levenberg–Marquardt, with residuals, standard errors and an identifiability analysis
//!   (Jacobian singular values, rank, condition number, and which combinations of the
//!   lever arms the grooves fix);
//! - [`matrix`]: the two bending columns of each node matrix A_j by linear least squares
//!   (the well-posed alternative to eq. 21 when grooves bend in two directions);
//! - [`gains`]: the friction gains C_p, C_n of eq. (22), in closed form;
//! - [`twist`]: the twist offsets φ_t, as circular means.
//!
//! Each returns a [`Calibration`]: the calibrated [`Sensor`] (a model equal to what the
//! validator builds from the written-back description), the fitted values per node and
//! the errors of the calibrated model on the fit jig and, optionally, on a validation jig
//! (the paper's metric: mean ± std of |κ error| in 1/mm and of |φ error| in degrees).
//! [`Calibration::determination`] decides whether the result may be written as calibrated:
//! a node the grooves determine nothing of, or gains from a jig whose signs look flipped,
//! is a [`Refused`] (the second unless [`Allow::sign_flip`]).
//!
//! Ground truth, as the reference model defines it: a groove of bend angle g over arc
//! length a has curvature g/a. For [`geometry`], [`matrix`] and [`twist`] the sensing unit
//! lies in the groove alone ([`Groove::sensor_truth`]); for [`gains`] the manipulator
//! with the sensor in its channel does, and the sensor's curvature is
//! k = κ_g/(1 − d·κ_g) ([`Groove::manipulator_truth`]), so that the gains model friction
//! alone.
//!
//! Not for: reading or writing files, YAML or CSV (the CLI maps jig files onto [`Jig`] and
//! writes fitted values back into the description), nor per-frame reconstruction (the
//! engine's; this crate computes B = A⁺Λ itself from the model's matrices).

mod determination;
mod error;
mod gains;
mod geometry;
mod jig;
mod linalg;
mod matrix;
mod report;
mod twist;

pub use bragg_model::Sensor;
pub use determination::{Allow, Refusal, Refused};
pub use error::CalibrationError;
pub use gains::{GainsFit, SignFit, gains};
pub use geometry::{Combination, GeometryFit, Identifiability, PolarArm, PolarError, geometry};
pub use jig::{Column, Groove, Jig, Observation, Truth};
pub use matrix::{MatrixFit, matrix};
pub use report::{ErrorStats, Evaluation, GrooveError};
pub use twist::{TwistFit, twist};

/// What a calibration fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Polar lever arms per core (eq. 21).
    Geometry,
    /// The bending columns of each node matrix (linear least squares).
    Matrix,
    /// Friction gains C_p, C_n per node (eq. 22).
    Gains,
    /// Twist offsets φ_t per node.
    Twist,
}

impl Kind {
    /// Lower-case name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Geometry => "geometry",
            Kind::Matrix => "matrix",
            Kind::Gains => "gains",
            Kind::Twist => "twist",
        }
    }

    /// What lies in the grooves for this calibration, and so which ground truth applies.
    pub fn setup(self) -> Setup {
        match self {
            Kind::Gains => Setup::InManipulator,
            Kind::Geometry | Kind::Matrix | Kind::Twist => Setup::SensorAlone,
        }
    }
}

/// What lies in the jig's grooves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setup {
    /// The sensing unit alone: every node sees the groove's curvature and direction.
    SensorAlone,
    /// The manipulator with the sensor in its channel: the sensor, at offset d, sees
    /// k = κ_g/(1 − d·κ_g); the model's curvature is taken with the friction gains.
    InManipulator,
}

/// The result of one calibration.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// What was calibrated.
    pub kind: Kind,
    /// The calibrated model: the input sensor with the fitted values in place (node
    /// matrices re-analysed), equal to what validating the written-back description gives.
    pub sensor: Sensor,
    /// Per node, in the sensor's node order.
    pub nodes: Vec<NodeCalibration>,
    /// Errors of the calibrated model on the fit jig, pooled over the nodes.
    pub fit: ErrorStats,
    /// Errors of the calibrated model on the validation jig, pooled over the nodes.
    pub validation: Option<ErrorStats>,
    /// Things the user should know about this calibration (identifiability, partial fits,
    /// limits of the model); one sentence each.
    pub notes: Vec<String>,
}

/// The calibration of one node.
#[derive(Debug, Clone)]
pub struct NodeCalibration {
    /// Index into the sensor's nodes.
    pub node: usize,
    /// Node id.
    pub id: String,
    /// The fitted values and what the fit says about them.
    pub fitted: Fitted,
    /// The calibrated node on the fit jig.
    pub fit: Evaluation,
    /// The calibrated node on the validation jig.
    pub validation: Option<Evaluation>,
}

/// The fitted values of one node, by kind of calibration.
#[derive(Debug, Clone)]
pub enum Fitted {
    /// Polar lever arms.
    Geometry(GeometryFit),
    /// Node matrix bending columns.
    Matrix(MatrixFit),
    /// Friction gains.
    Gains(GainsFit),
    /// Twist offset.
    Twist(TwistFit),
}

/// Run the calibration of `kind`: [`geometry`], [`matrix`], [`gains`] or [`twist`].
pub fn calibrate(
    kind: Kind,
    sensor: &Sensor,
    jig: &Jig,
    validation: Option<&Jig>,
) -> Result<Calibration, CalibrationError> {
    match kind {
        Kind::Geometry => geometry(sensor, jig, validation),
        Kind::Matrix => matrix(sensor, jig, validation),
        Kind::Gains => gains(sensor, jig, validation),
        Kind::Twist => twist(sensor, jig, validation),
    }
}

/// Assemble a [`Calibration`] from the calibrated sensor and the fitted values per node:
/// evaluate every node on the fit and validation jigs and pool the errors.
pub(crate) fn finish(
    kind: Kind,
    sensor: Sensor,
    fitted: Vec<Fitted>,
    jig: &Jig,
    validation: Option<&Jig>,
    notes: Vec<String>,
) -> Result<Calibration, CalibrationError> {
    if let Some(v) = validation {
        v.check_columns(&sensor)?;
    }
    let setup = kind.setup();
    let mut nodes = Vec::with_capacity(fitted.len());
    for (j, fitted) in fitted.into_iter().enumerate() {
        let fit = report::evaluate(&sensor, j, jig, setup)?;
        let validation = validation
            .map(|v| report::evaluate(&sensor, j, v, setup))
            .transpose()?;
        nodes.push(NodeCalibration {
            node: j,
            id: sensor.nodes()[j].id().to_owned(),
            fitted,
            fit,
            validation,
        });
    }
    let fit = ErrorStats::pooled(nodes.iter().map(|n| &n.fit));
    let validation =
        validation.map(|_| ErrorStats::pooled(nodes.iter().filter_map(|n| n.validation.as_ref())));
    Ok(Calibration {
        kind,
        sensor,
        nodes,
        fit,
        validation,
        notes,
    })
}

/// Put lever arms `arms` (fiber order) into node `j` of `sensor` through
/// [`Sensor::with_lever_arms`]: the validator's rules rebuild the node (per-core K_ε and
/// K_T, temperature-reference cores, the twist column, reference gratings), so the model
/// equals the written-back file's; a node they refuse is [`CalibrationError::Degenerate`].
pub(crate) fn set_lever_arms(
    sensor: Sensor,
    j: usize,
    arms: &[bragg_model::math::Vec2],
    form: bragg_model::LeverArmForm,
) -> Result<Sensor, CalibrationError> {
    let node = node_id(&sensor, j);
    sensor
        .with_lever_arms(j, arms, form)
        .map_err(|d| CalibrationError::Degenerate {
            node,
            why: problems(&d),
        })
}

/// The id of node `j` (empty if there is none).
pub(crate) fn node_id(sensor: &Sensor, j: usize) -> String {
    sensor
        .nodes()
        .get(j)
        .map_or_else(String::new, |n| n.id().to_owned())
}

/// The errors of a refused edit, in one line.
pub(crate) fn problems(d: &bragg_model::Diagnostics) -> String {
    d.errors()
        .map(|e| format!("{}: {}", e.path, e.message))
        .collect::<Vec<_>>()
        .join("; ")
}

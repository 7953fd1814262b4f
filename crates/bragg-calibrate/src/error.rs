//! Why a calibration could not be done.

/// A calibration that cannot be carried out, with what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrationError {
    /// An observation has the wrong number of strain values for the sensor.
    #[error("observation {index} has {found} strain values, the sensor has {expected} gratings")]
    Columns {
        /// 0-based index of the observation as given.
        index: usize,
        /// Gratings of the sensor.
        expected: usize,
        /// Values given.
        found: usize,
    },
    /// A value that must be a finite number is not (or out of range).
    #[error("observation {index}: {message}")]
    BadValue {
        /// 0-based index of the observation as given.
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// The jig has no observations.
    #[error("the jig has no observations")]
    Empty,
    /// Grooves in one bending direction only, where two are needed.
    #[error(
        "node `{node}`: every groove bends in one direction (±{direction_deg}°), so the κ·sin φ and κ·cos φ columns cannot both be fitted"
    )]
    OneDirection {
        /// Node id.
        node: String,
        /// The one direction, in degrees.
        direction_deg: f64,
    },
    /// No groove of the jig can be used for this calibration.
    #[error("node `{node}`: no usable grooves: {why}")]
    NoUsableGrooves {
        /// Node id.
        node: String,
        /// Why none could be used.
        why: String,
    },
    /// In the manipulator, the sensor would cross the centreline (1 − d·κ_g ≤ 0).
    #[error(
        "groove {groove_deg}° over {arc_length_mm} mm: at channel offset {channel_offset_mm} mm the sensor would cross the manipulator centreline (1 − d·κ ≤ 0)"
    )]
    CrossesCentreline {
        /// Groove angle, degrees.
        groove_deg: f64,
        /// Arc length, mm.
        arc_length_mm: f64,
        /// Channel offset d, mm.
        channel_offset_mm: f64,
    },
    /// A fit produced a node whose matrix cannot resolve curvature and direction.
    #[error("node `{node}`: the fitted node matrix is degenerate ({why})")]
    Degenerate {
        /// Node id.
        node: String,
        /// What is degenerate.
        why: String,
    },
    /// A fitted value that the model's rules refuse (a friction gain not greater than
    /// zero, a non-finite twist offset).
    #[error("node `{node}`: the fitted value is not a valid model ({why})")]
    Refused {
        /// Node id.
        node: String,
        /// The rules it breaks.
        why: String,
    },
    /// A node whose minimum-norm solution cannot reproduce out-of-plane grooves.
    #[error(
        "node `{node}`: with {cores} cores and {unknowns} unknowns (the common-mode temperature column), B = A⁺Λ is a minimum-norm solution that reads most of an out-of-plane bend as temperature, so no lever arms reproduce this jig's out-of-plane grooves"
    )]
    Underdetermined {
        /// Node id.
        node: String,
        /// Cores at the node.
        cores: usize,
        /// Unknowns of its matrix.
        unknowns: usize,
    },
    /// The nonlinear solver stopped without a usable result.
    #[error("node `{node}`: the least-squares solver failed: {reason}")]
    Solver {
        /// Node id.
        node: String,
        /// The solver's termination reason.
        reason: String,
    },
}

impl CalibrationError {
    /// What to change, when there is a standard remedy.
    pub fn hint(&self) -> Option<&'static str> {
        match self {
            CalibrationError::Columns { .. } => Some(
                "give one relative shift (or wavelength) per grating, in the order of Jig::columns",
            ),
            CalibrationError::BadValue { .. } => None,
            CalibrationError::Empty => Some(
                "the paper's jig bends the sensor in grooves from −90° to 90° every 10° over 35 mm",
            ),
            CalibrationError::OneDirection { .. } => Some(
                "add grooves with `direction_deg` other than 0 or 180 (for example 90), or calibrate the polar geometry (`geometry`), which works from in-plane grooves with a rank-deficient fit",
            ),
            CalibrationError::NoUsableGrooves { .. } => Some(
                "this calibration uses in-plane grooves (direction 0 or 180°) with a non-zero bend angle",
            ),
            CalibrationError::CrossesCentreline { .. } => Some(
                "check the groove angle and arc length (degrees and mm) and the description's channel_offset_mm",
            ),
            CalibrationError::Degenerate { .. } => Some(
                "the grooves cannot support this fit; check the jig data, or start from other lever arms",
            ),
            CalibrationError::Refused { .. } => Some(
                "the grooves cannot support this fit; check the jig data (groove signs and angles)",
            ),
            CalibrationError::Underdetermined { .. } => Some(
                "fit the geometry from in-plane grooves only (two of the four parameters per node are then fixed, and reported), fit the node matrix instead (`bragg calibrate matrix`), or add a core",
            ),
            CalibrationError::Solver { .. } => None,
        }
    }
}

//! Calibration-jig data from the forward model: what a lab records when it lays a built
//! sensor into grooves of known bend angle, for `bragg calibrate` to fit.
//!
//! A groove bends its arc length `a` by the angle `g` (signed) toward the direction `δ`
//! in the sensor frame (0° the in-plane positive direction, 90° toward +z out of plane):
//! constant curvature κ = g/a. [`Setup::SensorAlone`]: the sensing unit lies in the
//! groove by itself (no channel offset, no friction), so every node sees κ in direction
//! δ — the jig of `calibrate geometry | matrix | twist`. [`Setup::InManipulator`]: the
//! manipulator with the sensor in its channel lies in an in-plane groove, so the sensor
//! sees κ/(1 − d·κ) through the friction gains of its nodes — the jig of `calibrate
//! gains`. Each groove is recorded `trials` times with independent, seeded wavelength
//! noise, as an interrogator would give them.

use std::fmt;

use bragg_calibrate::Setup;
use bragg_model::Sensor;
use bragg_sim::{ForwardOptions, Noise, Profile, SpatialProfile};

/// The noise stream of jig frames (apart from the frame and reference streams of
/// `bragg-sim`, so that a jig and a simulation with one seed are independent).
pub const JIG_STREAM: u64 = 3;

/// Most rows a jig may have (grooves × directions × trials), checked before anything is
/// simulated.
pub const MAX_ROWS: usize = 100_000;

/// What to record.
#[derive(Debug, Clone, PartialEq)]
pub struct JigSpec {
    /// The grooves' whole bend angles, degrees, signed.
    pub grooves_deg: Vec<f64>,
    /// The bending directions, degrees, each groove cut in every one (in-plane: `[0.0]`).
    pub directions_deg: Vec<f64>,
    /// The arc length each groove bends, mm (`None`: the manipulator's flexible length,
    /// as the paper's 35 mm jig for its 35 mm segment).
    pub arc_length_mm: Option<f64>,
    /// Recordings per groove.
    pub trials: usize,
    /// Wavelength noise σ, pm.
    pub noise_pm: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// What lies in the grooves.
    pub setup: Setup,
}

/// One recorded trial.
#[derive(Debug, Clone, PartialEq)]
pub struct JigRow {
    /// The groove's bend angle, degrees.
    pub groove_deg: f64,
    /// Its arc length, mm.
    pub arc_length_mm: f64,
    /// Its bending direction, degrees.
    pub direction_deg: f64,
    /// Which recording of the groove (0, 1, …).
    pub trial: usize,
    /// The wavelengths, nm, in [`JigTable::columns`] order.
    pub wavelengths_nm: Vec<f64>,
}

/// A recorded jig: the grating columns and one row per trial.
#[derive(Debug, Clone, PartialEq)]
pub struct JigTable {
    /// The grating columns (`<fiber>.<node>` or `<fiber>.<core>.<node>`).
    pub columns: Vec<String>,
    /// The trials, groove by groove, each groove's directions in turn.
    pub rows: Vec<JigRow>,
}

/// Why a jig cannot be recorded.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum JigError {
    /// No grooves, directions or trials.
    Empty(&'static str),
    /// More rows than [`MAX_ROWS`].
    TooLarge {
        /// Rows asked for.
        rows: usize,
    },
    /// An angle or length is not a finite number (or the arc not positive).
    BadValue(String),
    /// A groove out of the plane with the manipulator in it, on a planar manipulator
    /// (its channel bends in its plane only).
    OutOfPlane {
        /// The direction, degrees.
        direction_deg: f64,
    },
    /// The forward model refused a groove.
    Forward {
        /// The groove, degrees.
        groove_deg: f64,
        /// Its direction, degrees.
        direction_deg: f64,
        /// Why.
        reason: String,
    },
    /// The noise model refused σ.
    BadNoise(f64),
}

impl fmt::Display for JigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            JigError::Empty(what) => write!(f, "the jig has no {what}"),
            JigError::TooLarge { rows } => write!(
                f,
                "{rows} jig rows (grooves × directions × trials) exceed the limit of {MAX_ROWS}"
            ),
            JigError::BadValue(m) => f.write_str(m),
            JigError::OutOfPlane { direction_deg } => write!(
                f,
                "a groove in direction {direction_deg}° with the manipulator in it: a planar manipulator bends in its plane only (use the sensor alone for out-of-plane grooves)"
            ),
            JigError::Forward {
                groove_deg,
                direction_deg,
                reason,
            } => write!(f, "groove {groove_deg}° toward {direction_deg}°: {reason}"),
            JigError::BadNoise(s) => write!(f, "noise σ = {s} pm is not a valid σ"),
        }
    }
}

impl std::error::Error for JigError {}

/// The groove angles `from`, `from + step`, … up to `to` (inclusive, within round-off),
/// degrees; `None` for a step that is not positive or a range too long.
pub fn groove_range(from: f64, to: f64, step: f64) -> Option<Vec<f64>> {
    if !(step > 0.0) || !from.is_finite() || !to.is_finite() || to < from {
        return None;
    }
    let count = ((to - from) / step + 1e-9).floor();
    if count >= MAX_ROWS as f64 {
        return None;
    }
    Some(
        (0..=count as usize)
            .map(|i| from + i as f64 * step)
            .collect(),
    )
}

/// Record the jig of `spec` with `truth` (the built sensor the frames come from).
pub fn record(truth: &Sensor, spec: &JigSpec) -> Result<JigTable, JigError> {
    if spec.grooves_deg.is_empty() {
        return Err(JigError::Empty("grooves"));
    }
    if spec.directions_deg.is_empty() {
        return Err(JigError::Empty("directions"));
    }
    if spec.trials == 0 {
        return Err(JigError::Empty("trials"));
    }
    let rows = spec
        .grooves_deg
        .len()
        .saturating_mul(spec.directions_deg.len())
        .saturating_mul(spec.trials);
    if rows > MAX_ROWS {
        return Err(JigError::TooLarge { rows });
    }
    let arc = spec
        .arc_length_mm
        .unwrap_or(truth.manipulator().flexible_length_mm);
    if !(arc > 0.0 && arc.is_finite()) {
        return Err(JigError::BadValue(format!(
            "the groove arc length must be a positive number of mm, got {arc}"
        )));
    }
    if let Some(v) = spec
        .grooves_deg
        .iter()
        .chain(&spec.directions_deg)
        .find(|v| !v.is_finite())
    {
        return Err(JigError::BadValue(format!(
            "a groove angle or direction is not a finite number: {v}"
        )));
    }
    let spatial = matches!(
        truth.manipulator().kind,
        bragg_model::ManipulatorKind::Spatial { .. }
    );
    let sensor = match spec.setup {
        Setup::SensorAlone => alone(truth)?,
        Setup::InManipulator => {
            if let (false, Some(&d)) = (spatial, spec.directions_deg.iter().find(|&&d| d != 0.0)) {
                return Err(JigError::OutOfPlane { direction_deg: d });
            }
            truth.clone()
        }
    };
    let mut noise = Noise::new(spec.noise_pm, spec.seed, JIG_STREAM)
        .map_err(|_| JigError::BadNoise(spec.noise_pm))?;
    let mut out = Vec::with_capacity(rows);
    for &groove_deg in &spec.grooves_deg {
        let kappa = groove_deg.to_radians() / arc;
        for &direction_deg in &spec.directions_deg {
            let options = ForwardOptions::default();
            let sim = if direction_deg == 0.0 {
                bragg_sim::simulate(&sensor, &Profile::Constant(kappa), &options)
            } else {
                let profile = SpatialProfile::constant(kappa, direction_deg.to_radians());
                bragg_sim::simulate_spatial(&sensor, &profile, &options)
            }
            .map_err(|e| JigError::Forward {
                groove_deg,
                direction_deg,
                reason: e.to_string(),
            })?;
            for trial in 0..spec.trials {
                let mut w = sim.wavelengths_nm.clone();
                noise.apply(&mut w);
                out.push(JigRow {
                    groove_deg,
                    arc_length_mm: arc,
                    direction_deg,
                    trial,
                    wavelengths_nm: w,
                });
            }
        }
    }
    Ok(JigTable {
        columns: bragg_sim::columns(truth),
        rows: out,
    })
}

/// The sensing unit alone in a groove: no channel offset, no friction (through the
/// model's editors, so the nodes are rebuilt by the validator's rules for d = 0).
pub(crate) fn alone(truth: &Sensor) -> Result<Sensor, JigError> {
    truth
        .clone()
        .with_channel_offset_mm(0.0)
        .and_then(|s| {
            s.with_friction_everywhere(bragg_model::FrictionGains {
                positive: 1.0,
                negative: 1.0,
            })
        })
        .map_err(|d| {
            JigError::BadValue(format!(
                "the sensing unit alone (no channel offset, no friction) is not a valid model: {d}"
            ))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groove_ranges_include_their_ends() {
        let g = groove_range(-90.0, 90.0, 10.0).expect("a range");
        assert_eq!(g.len(), 19);
        assert_eq!(g[0], -90.0);
        assert_eq!(g[18], 90.0);
        assert_eq!(groove_range(-85.0, 85.0, 10.0).expect("a range").len(), 18);
        assert_eq!(groove_range(0.0, 0.0, 5.0), Some(vec![0.0]));
        assert_eq!(groove_range(0.0, 1.0, 0.0), None);
        assert_eq!(groove_range(1.0, 0.0, 1.0), None);
        assert_eq!(groove_range(0.0, 1e9, 1e-3), None);
    }
}

//! Friction gains (eq. 22): C_p and C_n per node, in closed form.
//!
//! The manipulator with the sensor in its channel lies in each in-plane groove; the sensor
//! then has curvature |k| = |κ_g/(1 − d·κ_g)|, and friction makes the gratings read less.
//! Per node and per deflection sign (cos φ ≥ 0 with φ = φ' − φ_t, as in step 6), the
//! one-parameter least squares min Σ (C κ' − |k|)² has the closed form
//! C = Σ κ'|k| / Σ κ'². Straight grooves carry no information on a gain and are left out.

use bragg_model::{FrictionGains, Sensor};

use crate::error::CalibrationError;
use crate::jig::Jig;
use crate::linalg::read;
use crate::{Calibration, Fitted, Kind, finish, problems};

/// One sign's gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignFit {
    /// The gain C.
    pub gain: f64,
    /// Grooves used.
    pub grooves: usize,
    /// Its standard error, sqrt(RSS/(n − 1) / Σκ'²); `None` with one groove.
    pub standard_error: Option<f64>,
    /// RMS of C κ' − |k|, 1/mm.
    pub residual_rms_per_mm: f64,
}

/// The gains fit of one node.
#[derive(Debug, Clone, PartialEq)]
pub struct GainsFit {
    /// The gains before calibration.
    pub previous: FrictionGains,
    /// The gains after: fitted where the jig has grooves of that sign, else the previous.
    pub gains: FrictionGains,
    /// The positive-deflection fit (cos φ ≥ 0), if any groove had that sign.
    pub positive: Option<SignFit>,
    /// The negative-deflection fit, if any groove had that sign.
    pub negative: Option<SignFit>,
    /// Grooves whose deflection the model reads with the other sign than the groove's.
    pub sign_mismatches: usize,
}

#[derive(Default)]
struct Sums {
    kk: f64,
    kt: f64,
    tt: f64,
    n: usize,
}

impl Sums {
    fn fit(&self) -> Option<SignFit> {
        if self.n == 0 || !(self.kk > 0.0) {
            return None;
        }
        let gain = self.kt / self.kk;
        // Σ (C κ' − t)² = C² Σκ'² − 2C Σκ't + Σt².
        let rss = (gain * gain * self.kk - 2.0 * gain * self.kt + self.tt).max(0.0);
        Some(SignFit {
            gain,
            grooves: self.n,
            standard_error: (self.n > 1).then(|| (rss / (self.n - 1) as f64 / self.kk).sqrt()),
            residual_rms_per_mm: (rss / self.n as f64).sqrt(),
        })
    }
}

/// Calibrate every node's friction gains from in-plane grooves with the manipulator (and
/// the sensor in its channel) in the grooves. A sign without grooves keeps its gain.
pub fn gains(
    sensor: &Sensor,
    jig: &Jig,
    validation: Option<&Jig>,
) -> Result<Calibration, CalibrationError> {
    jig.check_columns(sensor)?;
    let d = sensor.manipulator().channel_offset_mm;
    let mut calibrated = sensor.clone();
    let mut fitted = Vec::with_capacity(sensor.nodes().len());
    let mut notes = Vec::new();
    for (j, node) in sensor.nodes().iter().enumerate() {
        let (mut pos, mut neg) = (Sums::default(), Sums::default());
        let mut sign_mismatches = 0;
        for o in jig.observations() {
            let Some(truth) = o.groove.manipulator_truth(d)? else {
                continue;
            };
            if truth.curvature_per_mm == 0.0 {
                continue;
            }
            let reading = read(node, jig.node_strain(o, j));
            let positive = reading.twisted(node.twist_offset_rad()).cos() >= 0.0;
            if positive != (truth.direction_rad == 0.0) {
                sign_mismatches += 1;
            }
            let s = if positive { &mut pos } else { &mut neg };
            s.kk += reading.curvature * reading.curvature;
            s.kt += reading.curvature * truth.curvature_per_mm;
            s.tt += truth.curvature_per_mm * truth.curvature_per_mm;
            s.n += 1;
        }
        let (positive, negative) = (pos.fit(), neg.fit());
        if positive.is_none() && negative.is_none() {
            return Err(CalibrationError::NoUsableGrooves {
                node: node.id().to_owned(),
                why: "no in-plane groove with a non-zero bend angle".to_owned(),
            });
        }
        for (fit, which) in [(&positive, "positive (C_p)"), (&negative, "negative (C_n)")] {
            if fit.is_none() {
                notes.push(format!(
                    "node `{}`: no grooves read with {which} deflection; that gain is kept",
                    node.id()
                ));
            }
        }
        if sign_mismatches > 0 {
            notes.push(format!(
                "node `{}`: {sign_mismatches} groove(s) read with the other deflection sign than the groove's; their gain follows the model's sign (step 6)",
                node.id()
            ));
        }
        let gains = FrictionGains {
            positive: positive.map_or(node.friction().positive, |f| f.gain),
            negative: negative.map_or(node.friction().negative, |f| f.gain),
        };
        calibrated = calibrated
            .with_friction(j, gains)
            .map_err(|d| CalibrationError::Refused {
                node: node.id().to_owned(),
                why: problems(&d),
            })?;
        fitted.push(Fitted::Gains(GainsFit {
            previous: node.friction(),
            gains,
            positive,
            negative,
            sign_mismatches,
        }));
    }
    finish(Kind::Gains, calibrated, fitted, jig, validation, notes)
}

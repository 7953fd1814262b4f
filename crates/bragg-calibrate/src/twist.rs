//! Twist offsets: φ_t per node, the circular mean of φ' − φ_gt over in-plane grooves.
//!
//! With the sensing unit alone in each in-plane groove of non-zero bend angle, the model's
//! raw direction φ' should be φ_gt (0 or π); a twist of the sensor, or the model's own
//! direction error (the minimum-norm projection of a two-core node with a temperature
//! column, reference model "Known limits"), shifts it. The offset is the circular mean
//! atan2(Σ sin δ, Σ cos δ) of δ = wrap(φ' − φ_gt). [`TwistFit::sensitivity`] tells
//! which of the two it can be: how far φ' moves per radian of a real twist.

use bragg_model::Sensor;
use bragg_model::math::wrap_angle;

use crate::error::CalibrationError;
use crate::jig::Jig;
use crate::linalg::{Reading, bending_matrix, read};
use crate::{Calibration, Fitted, Kind, finish, problems};

/// Below this sensitivity dφ'/dφ a note says the offset is not a physical twist.
const LOW_SENSITIVITY: f64 = 0.5;

/// The twist fit of one node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwistFit {
    /// φ_t before calibration, rad.
    pub previous_rad: f64,
    /// The fitted φ_t, rad, in (−π, π].
    pub offset_rad: f64,
    /// Grooves used (in-plane, non-zero bend angle).
    pub grooves: usize,
    /// Circular standard deviation of δ = φ' − φ_gt, sqrt(−2 ln R), rad.
    pub circular_std_rad: f64,
    /// dφ'/dφ at φ = 0 for the node's model: 1 when a twist of the sensor shows in φ' in
    /// full (three cores, or no temperature column); about K_ε²ℓz² for two cores with the
    /// common-mode column, which reads an out-of-plane component as temperature.
    pub sensitivity: f64,
}

/// How far the model's φ' moves per radian of bending direction at φ = 0, with the
/// node's own lever arms as the truth.
fn sensitivity(sensor: &Sensor, j: usize) -> f64 {
    let node = &sensor.nodes()[j];
    let arms: Vec<_> = node.cores().iter().map(|c| c.lever_arm()).collect();
    let a = bending_matrix(&arms, sensor.optics().strain_coefficient);
    let at = |b1: f64, b2: f64| -> Vec<f64> {
        (0..a.nrows())
            .map(|k| a[(k, 0)] * b1 + a[(k, 1)] * b2)
            .collect()
    };
    let Reading { bending: b, .. } = read(node, &at(0.0, 1.0));
    let Reading { bending: db, .. } = read(node, &at(1.0, 0.0));
    (b[1] * db[0] - b[0] * db[1]) / (b[0] * b[0] + b[1] * b[1])
}

/// Calibrate every node's twist offset from in-plane grooves of non-zero bend angle, the
/// sensing unit lying in the grooves alone. Other grooves are skipped.
pub fn twist(
    sensor: &Sensor,
    jig: &Jig,
    validation: Option<&Jig>,
) -> Result<Calibration, CalibrationError> {
    jig.check_columns(sensor)?;
    let mut calibrated = sensor.clone();
    let mut fitted = Vec::with_capacity(sensor.nodes().len());
    let mut notes = Vec::new();
    for (j, node) in sensor.nodes().iter().enumerate() {
        let (mut s, mut c, mut n) = (0.0, 0.0, 0usize);
        for o in jig.observations() {
            let truth = o.groove.sensor_truth();
            if !o.groove.is_in_plane() || truth.curvature_per_mm == 0.0 {
                continue;
            }
            let reading = read(node, jig.node_strain(o, j));
            let delta = wrap_angle(reading.direction - truth.direction_rad);
            s += delta.sin();
            c += delta.cos();
            n += 1;
        }
        if n == 0 {
            return Err(CalibrationError::NoUsableGrooves {
                node: node.id().to_owned(),
                why: "no in-plane groove with a non-zero bend angle".to_owned(),
            });
        }
        let offset_rad = wrap_angle(s.atan2(c));
        let r = (s.hypot(c) / n as f64).min(1.0);
        let sensitivity = sensitivity(sensor, j);
        if sensitivity.abs() < LOW_SENSITIVITY {
            notes.push(format!(
                "node `{}`: a twist of the sensor moves φ' by only {sensitivity:.4} of itself here (minimum-norm projection with the temperature column), so the offset corrects the model's own direction error rather than measuring a twist",
                node.id()
            ));
        }
        calibrated = calibrated
            .with_twist_offset_rad(j, offset_rad)
            .map_err(|d| CalibrationError::Refused {
                node: node.id().to_owned(),
                why: problems(&d),
            })?;
        fitted.push(Fitted::Twist(TwistFit {
            previous_rad: node.twist_offset_rad(),
            offset_rad,
            grooves: n,
            circular_std_rad: (-2.0 * r.ln()).max(0.0).sqrt(),
            sensitivity,
        }));
    }
    finish(Kind::Twist, calibrated, fitted, jig, validation, notes)
}

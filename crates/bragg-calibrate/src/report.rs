//! Errors of a (calibrated) model on a jig: per groove and summarised as the paper does.

use bragg_model::Sensor;
use bragg_model::math::wrap_angle;

use crate::Setup;
use crate::error::CalibrationError;
use crate::jig::{Groove, Jig, Truth};
use crate::linalg::read;

/// The model against the ground truth at one groove and one node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrooveError {
    /// The groove.
    pub groove: Groove,
    /// Trials averaged at this groove.
    pub trials: usize,
    /// The ground truth.
    pub truth: Truth,
    /// The model's curvature, 1/mm: κ' for the sensor alone, C·κ' in the manipulator.
    pub curvature_per_mm: f64,
    /// The model's direction φ = φ' − φ_t, rad.
    pub direction_rad: f64,
    /// Curvature minus ground truth, 1/mm.
    pub curvature_error_per_mm: f64,
    /// Direction minus ground truth, wrapped into (−π, π], rad; `None` at a straight
    /// groove, where the direction is undefined.
    pub direction_error_rad: Option<f64>,
}

/// Summary of errors over grooves: the paper's mean ± standard deviation of the absolute
/// errors (Tables IV–V, §IV-C), plus the largest and the signed mean (bias).
///
/// Standard deviations are sample ones (n − 1), as MATLAB's `std`; 0 for one value.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorStats {
    /// Grooves (node × groove pairs when pooled) with a curvature error.
    pub grooves: usize,
    /// Mean of |κ error|, 1/mm.
    pub curvature_mean_per_mm: f64,
    /// Standard deviation of |κ error|, 1/mm.
    pub curvature_std_per_mm: f64,
    /// Largest |κ error|, 1/mm.
    pub curvature_max_per_mm: f64,
    /// Mean signed κ error, 1/mm.
    pub curvature_bias_per_mm: f64,
    /// Grooves with a direction error (the curved ones).
    pub directions: usize,
    /// Mean of |φ error|, rad.
    pub direction_mean_rad: f64,
    /// Standard deviation of |φ error|, rad.
    pub direction_std_rad: f64,
    /// Largest |φ error|, rad.
    pub direction_max_rad: f64,
    /// Mean signed φ error, rad.
    pub direction_bias_rad: f64,
}

/// One node's errors on a jig.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Per groove, in jig order (grooves the calibration cannot use are left out).
    pub grooves: Vec<GrooveError>,
    /// Their summary.
    pub stats: ErrorStats,
}

fn mean_std_max(values: &[f64]) -> (f64, f64, f64, f64) {
    let n = values.len();
    if n == 0 {
        return (0.0, 0.0, 0.0, 0.0);
    }
    let abs: Vec<f64> = values.iter().map(|v| v.abs()).collect();
    let mean = abs.iter().sum::<f64>() / n as f64;
    let std = if n > 1 {
        (abs.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    let max = abs.iter().copied().fold(0.0, f64::max);
    let bias = values.iter().sum::<f64>() / n as f64;
    (mean, std, max, bias)
}

impl ErrorStats {
    /// Summarise per-groove errors.
    pub fn of<'a>(grooves: impl IntoIterator<Item = &'a GrooveError>) -> ErrorStats {
        let grooves: Vec<&GrooveError> = grooves.into_iter().collect();
        let kappa: Vec<f64> = grooves.iter().map(|g| g.curvature_error_per_mm).collect();
        let phi: Vec<f64> = grooves
            .iter()
            .filter_map(|g| g.direction_error_rad)
            .collect();
        let (km, ks, kx, kb) = mean_std_max(&kappa);
        let (pm, ps, px, pb) = mean_std_max(&phi);
        ErrorStats {
            grooves: kappa.len(),
            curvature_mean_per_mm: km,
            curvature_std_per_mm: ks,
            curvature_max_per_mm: kx,
            curvature_bias_per_mm: kb,
            directions: phi.len(),
            direction_mean_rad: pm,
            direction_std_rad: ps,
            direction_max_rad: px,
            direction_bias_rad: pb,
        }
    }

    /// Pool several nodes' evaluations into one summary.
    pub fn pooled<'a>(evaluations: impl IntoIterator<Item = &'a Evaluation>) -> ErrorStats {
        ErrorStats::of(evaluations.into_iter().flat_map(|e| e.grooves.iter()))
    }

    /// Mean |φ error| in degrees.
    pub fn direction_mean_deg(&self) -> f64 {
        self.direction_mean_rad.to_degrees()
    }

    /// Standard deviation of |φ error| in degrees.
    pub fn direction_std_deg(&self) -> f64 {
        self.direction_std_rad.to_degrees()
    }
}

/// The ground truth of observation `groove` for `setup`; `None` if the setup cannot use
/// the groove (out of plane in the manipulator).
pub(crate) fn truth(
    sensor: &Sensor,
    groove: &Groove,
    setup: Setup,
) -> Result<Option<Truth>, CalibrationError> {
    match setup {
        Setup::SensorAlone => Ok(Some(groove.sensor_truth())),
        Setup::InManipulator => groove.manipulator_truth(sensor.manipulator().channel_offset_mm),
    }
}

/// Node `j` of `sensor` on `jig`: κ', φ = φ' − φ_t (steps 3–5) and, in the manipulator,
/// the friction gain of step 6.
pub(crate) fn evaluate(
    sensor: &Sensor,
    j: usize,
    jig: &Jig,
    setup: Setup,
) -> Result<Evaluation, CalibrationError> {
    let node = &sensor.nodes()[j];
    let mut grooves = Vec::with_capacity(jig.observations().len());
    for o in jig.observations() {
        let Some(truth) = truth(sensor, &o.groove, setup)? else {
            continue;
        };
        let reading = read(node, jig.node_strain(o, j));
        let direction = reading.twisted(node.twist_offset_rad());
        let curvature = match setup {
            Setup::SensorAlone => reading.curvature,
            Setup::InManipulator => {
                let gain = if direction.cos() >= 0.0 {
                    node.friction().positive
                } else {
                    node.friction().negative
                };
                gain * reading.curvature
            }
        };
        grooves.push(GrooveError {
            groove: o.groove,
            trials: o.trials,
            truth,
            curvature_per_mm: curvature,
            direction_rad: direction,
            curvature_error_per_mm: curvature - truth.curvature_per_mm,
            direction_error_rad: (truth.curvature_per_mm > 0.0)
                .then(|| wrap_angle(direction - truth.direction_rad)),
        });
    }
    let stats = ErrorStats::of(&grooves);
    Ok(Evaluation { grooves, stats })
}

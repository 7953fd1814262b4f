//! Node matrix calibration: the bending columns of A_j by linear least squares.
//!
//! With the sensing unit alone in each groove, B_gt = (κ_gt sin φ_gt, κ_gt cos φ_gt) is
//! known, and eq. (8) says Λ_k = a_k1·B1 + a_k2·B2 + K_T ΔT for row k. At the jig's
//! constant temperature (ΔT = 0) each row is an independent linear least-squares problem
//! over the grooves, G a_k ≈ Λ_k with G = [B1 B2] (one row per groove), solved by QR
//! (faer). The temperature column stays 1. G has rank 2 only if the grooves bend in at
//! least two directions: in-plane grooves alone leave the κ·sin φ column undetermined.
//! The fitted rows are written back as lever arms, ℓx = a_k2/K_ε and ℓz = −a_k1/K_ε.

use bragg_model::math::{DMat, Vec2};
use bragg_model::{LeverArmForm, Sensor};
use faer::linalg::solvers::SolveLstsq;

use crate::error::CalibrationError;
use crate::jig::Jig;
use crate::linalg::right_svd;
use crate::{Calibration, Fitted, Kind, finish, set_lever_arms};

/// The matrix fit of one node.
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixFit {
    /// A_j before calibration.
    pub previous: DMat,
    /// The fitted A_j (bending columns fitted, temperature column, if any, 1).
    pub matrix: DMat,
    /// The fitted lever arms (ℓx, ℓz) = (a_k2/K_ε, −a_k1/K_ε), mm, fiber order.
    pub lever_arms: Vec<Vec2>,
    /// Standard errors of the fitted bending entries (cores × 2): σ̂_k²(GᵀG)⁻¹ with
    /// σ̂_k² = RSS_k/(n − 2); `None` with two grooves or fewer.
    pub standard_errors: Option<DMat>,
    /// RMS residual of each row, relative shift (multiply by λ₀ for nm).
    pub residual_rms: Vec<f64>,
    /// Singular values of the design matrix G = [κ sin φ, κ cos φ], 1/mm.
    pub design_singular_values: Vec<f64>,
    /// Their ratio: how well the groove directions separate the two columns.
    pub design_condition_number: f64,
    /// Grooves used.
    pub grooves: usize,
}

/// Calibrate every node matrix's bending columns from grooves in two or more directions,
/// the sensing unit lying in the grooves alone.
pub fn matrix(
    sensor: &Sensor,
    jig: &Jig,
    validation: Option<&Jig>,
) -> Result<Calibration, CalibrationError> {
    jig.check_columns(sensor)?;
    let observations = jig.observations();
    let n = observations.len();
    let truths: Vec<[f64; 2]> = observations
        .iter()
        .map(|o| o.groove.sensor_truth().bending())
        .collect();
    let design = DMat::from_fn(n, 2, |g, c| truths[g][c]);
    let svd = right_svd(&design).ok_or_else(|| CalibrationError::BadValue {
        index: 0,
        message: "the groove curvatures are not finite".to_owned(),
    })?;
    let mut calibrated = sensor.clone();
    let mut fitted = Vec::with_capacity(sensor.nodes().len());
    for (j, node) in sensor.nodes().iter().enumerate() {
        if svd.rank() < 2 {
            let direction_deg = observations
                .iter()
                .map(|o| o.groove.sensor_truth())
                .find(|t| t.curvature_per_mm > 0.0)
                .map_or(0.0, |t| t.direction_rad.to_degrees().rem_euclid(180.0));
            return Err(CalibrationError::OneDirection {
                node: node.id().to_owned(),
                direction_deg,
            });
        }
        let m = node.cores().len();
        let g = faer::Mat::<f64>::from_fn(n, 2, |i, c| design[(i, c)]);
        let rhs = faer::Mat::<f64>::from_fn(n, m, |i, k| jig.node_strain(&observations[i], j)[k]);
        let solution = g.qr().solve_lstsq(&rhs);
        let mut residual_rms = Vec::with_capacity(m);
        let mut errors = DMat::zeros(m, 2);
        for k in 0..m {
            let rss: f64 = (0..n)
                .map(|i| {
                    let fit = design[(i, 0)] * solution[(0, k)] + design[(i, 1)] * solution[(1, k)];
                    (rhs[(i, k)] - fit).powi(2)
                })
                .sum();
            residual_rms.push((rss / n as f64).sqrt());
            if n > 2 {
                let s2 = rss / (n - 2) as f64;
                for c in 0..2 {
                    // (GᵀG)⁻¹ = V diag(1/σ²) Vᵀ.
                    let var: f64 = (0..2)
                        .map(|l| (svd.v[(c, l)] / svd.values[l]).powi(2))
                        .sum();
                    errors[(k, c)] = (s2 * var).sqrt();
                }
            }
        }
        let lever_arms: Vec<Vec2> = (0..m)
            .map(|k| {
                // A row's bending entries are its own core's K_ε times its lever arm.
                let k_eps = node.cores()[k].strain_coefficient();
                Vec2::new(solution[(1, k)] / k_eps, -solution[(0, k)] / k_eps)
            })
            .collect();
        calibrated = set_lever_arms(calibrated, j, &lever_arms, LeverArmForm::Cartesian)?;
        let mut matrix = calibrated.nodes()[j].system().matrix.clone();
        for k in 0..m {
            matrix[(k, 0)] = solution[(0, k)];
            matrix[(k, 1)] = solution[(1, k)];
        }
        fitted.push(Fitted::Matrix(MatrixFit {
            previous: node.system().matrix.clone(),
            matrix,
            lever_arms,
            standard_errors: (n > 2).then_some(errors),
            residual_rms,
            design_singular_values: svd.values.clone(),
            design_condition_number: svd.condition_number(2),
            grooves: n,
        }));
    }
    let mut notes = Vec::new();
    let out_of_plane = observations
        .iter()
        .any(|o| !o.groove.is_in_plane() && o.groove.curvature_per_mm() != 0.0);
    for node in sensor.nodes() {
        let unknowns = node.system().matrix.ncols();
        if out_of_plane && node.cores().len() < unknowns {
            notes.push(format!(
                "node `{}`: the matrix fits the jig, but with {} cores and {unknowns} unknowns B = A⁺Λ reads most of an out-of-plane bend as temperature: the errors on out-of-plane grooves are the model's (minimum-norm projection), not the fit's",
                node.id(),
                node.cores().len()
            ));
        }
    }
    finish(Kind::Matrix, calibrated, fitted, jig, validation, notes)
}

//! The linear system of one active area (reference-model steps 2–3, eqs. 8–9).
//!
//! Row k of A_j is `[−K_ε·ℓz_k, K_ε·ℓx_k (, 1)]`: the relative wavelength shift of core k
//! is K_ε·κ·(ℓx cos φ − ℓz sin φ) + K_T·ΔT, with unknowns B = (κ sin φ, κ cos φ, K_T ΔT).
//! The pseudo-inverse is taken once, by SVD (faer), when the model is built.

use crate::math::{DMat, Vec2};
use crate::sensor::TemperatureModel;

/// A node matrix with its singular values, rank, condition number and pseudo-inverse.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeSystem {
    /// A_j: one row per core (fiber order), 2 or 3 columns.
    pub matrix: DMat,
    /// Singular values, non-increasing.
    pub singular_values: Vec<f64>,
    /// Numerical rank: singular values above σ_max·max(m, n)·ε.
    pub rank: usize,
    /// σ_max / σ_min over the min(m, n) singular values; infinite when rank-deficient.
    pub condition_number: f64,
    /// The condition number of A_j with every column scaled to unit 2-norm (infinite
    /// when rank-deficient). The bending columns are in mm and the temperature column is
    /// unitless, so the plain condition number changes with the units; this one does not,
    /// and compares designs (1 for orthogonal columns).
    pub scaled_condition_number: f64,
    /// A basis of the null space of A_j (unit vectors over the unknowns): the
    /// combinations of unknowns no core sees. Empty when every unknown is determined.
    pub null_space: Vec<Vec<f64>>,
    /// The solve map, unknowns × cores: A_j⁺ (eq. 9: B = A⁺Λ, the minimum-norm
    /// least-squares solution), or with `reference_core` compensation the two-stage map
    /// of [`reference_core_solve`].
    pub pseudo_inverse: DMat,
}

/// A_j for lever arms `arms` (fiber order).
pub fn node_matrix(arms: &[Vec2], strain_coefficient: f64, temperature: TemperatureModel) -> DMat {
    let cols = if temperature.has_column() { 3 } else { 2 };
    DMat::from_fn(arms.len(), cols, |i, j| match j {
        0 => -strain_coefficient * arms[i].y,
        1 => strain_coefficient * arms[i].x,
        _ => 1.0,
    })
}

/// One row of a node matrix in general: a core's lever arm, its own K_ε, the weight of
/// the temperature term (its K_T over the global K_T), whether it sees temperature only,
/// and its response to the fiber's twist.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoreRow {
    /// Lever arm (ℓx, ℓz), mm.
    pub lever_arm: Vec2,
    /// K_ε of the core.
    pub strain_coefficient: f64,
    /// K_T,k / K_T: the temperature column's entry.
    pub temperature_weight: f64,
    /// A strain-free reference: no bending terms.
    pub temperature_only: bool,
    /// ∂Λ/∂τ, mm: the relative wavelength shift per rad/mm of twist
    /// ([`twist_coefficient`]; 0 for a straight core).
    pub twist_coefficient: f64,
}

/// The twist column's entry of a helically wound core: K_ε·r²ω/(1 + r²ω²), mm.
///
/// A core at radius r wound at ω rad/mm about the fiber's axis is r·ω long per mm of axis
/// around and 1 along, √(1 + r²ω²) in all; a twist of the fiber at τ rad/mm winds it at
/// ω + τ, so its axial strain is √(1 + r²(ω + τ)²)/√(1 + r²ω²) − 1 = r²ωτ/(1 + r²ω²) to
/// first order in τ. A straight core (ω = 0) does not see twist to first order; the
/// bending terms do not change with τ (the helix stays on its radius).
pub fn twist_coefficient(strain_coefficient: f64, radius_mm: f64, rate_rad_per_mm: f64) -> f64 {
    let rw = radius_mm * rate_rad_per_mm;
    strain_coefficient * radius_mm * rw / (1.0 + rw * rw)
}

/// The twist rate τ that winds a helix of radius r (mm) at rate ω (rad/mm) to the
/// stretch the linear model reads as `linear` (the solve's τ, through the column
/// r²ω/(1 + r²ω²) of [`twist_coefficient`]): exact where the first-order column is not,
/// whose relative bias is τ/(2ω) (0.6 % at τ = 0.005 rad/mm on a 15 mm pitch).
///
/// The solve gives the helix's stretch ε = linear·r²ω/(1 + r²ω²); a helix wound at ω + τ
/// is stretched by √(1 + r²(ω + τ)²)/√(1 + r²ω²) − 1, so
/// (ω + τ)² = ((1 + ε)²(1 + r²ω²) − 1)/r², taken as
/// τ = sgn ω·(2ε + ε²)(1 + r²ω²)/(r²(√q + |ω|)), q = (ω + τ)², free of cancellation.
/// Returns (τ, ∂τ/∂linear) — the slope (1 + ε)ω/(ω + τ) — or the linear value and 1 when
/// r or ω is zero; a stretch below the fully unwound helix's (q < 0) gives NaN.
pub fn twist_rate_exact(linear: f64, radius_mm: f64, rate_rad_per_mm: f64) -> (f64, f64) {
    let (r2, w) = (radius_mm * radius_mm, rate_rad_per_mm);
    if r2 == 0.0 || w == 0.0 {
        return (linear, 1.0);
    }
    let a = r2 * w * w;
    let e = linear * r2 * w / (1.0 + a);
    let q = ((1.0 + e) * (1.0 + e) * (1.0 + a) - 1.0) / r2;
    if !(q >= 0.0) {
        return (f64::NAN, f64::NAN);
    }
    let tau = w.signum() * (2.0 * e + e * e) * (1.0 + a) / (r2 * (q.sqrt() + w.abs()));
    (tau, (1.0 + e) * w / (w + tau))
}

/// sin x / x, and its derivative, with the series near 0.
fn sinc(x: f64) -> (f64, f64) {
    if x.abs() < 1e-4 {
        let x2 = x * x;
        (1.0 - x2 / 6.0 + x2 * x2 / 120.0, -x / 3.0 + x * x2 / 30.0)
    } else {
        let (s, c) = x.sin_cos();
        (s / x, (x * c - s) / (x * x))
    }
}

/// The factor that turns a bend read through helical lever arms averaged at the design
/// rate ω into the bend itself when the fiber twists at τ: a grating of length ℓ averages
/// a helix wound at ω + τ, whose mean lever arm is sinc((ω + τ)ℓ/2)/sinc(ωℓ/2) times the
/// model's ([`CoreHelix::mean_position`](crate::CoreHelix::mean_position)), so the solve
/// reads the bend scaled by that ratio and this undoes it: sinc(ωℓ/2)/sinc((ω + τ)ℓ/2).
/// Exact when the node's bending rows are helical cores of one rate and grating length
/// (a spun multicore fiber); 0.5 % at τ = 0.005 rad/mm, 15 mm pitch, 5 mm gratings.
/// Returns the factor and its derivative in τ.
pub fn helix_bending_factor(rate_rad_per_mm: f64, tau: f64, grating_length_mm: f64) -> (f64, f64) {
    let half = 0.5 * grating_length_mm;
    let (design, _) = sinc(rate_rad_per_mm * half);
    let (actual, slope) = sinc((rate_rad_per_mm + tau) * half);
    let f = design / actual;
    (f, -f / actual * slope * half)
}

/// A_j for general rows: `[−K_ε,k·ℓz, K_ε,k·ℓx (, w_k) (, c_k)]`, a temperature-only row
/// `[0, 0 (, w_k) (, 0)]`; the twist column c when `twist`. With one K_ε, unit weights, no
/// reference rows and no twist this is [`node_matrix`] exactly.
pub fn node_matrix_rows(rows: &[CoreRow], temperature: TemperatureModel, twist: bool) -> DMat {
    let temp = temperature.has_column();
    let cols = 2 + usize::from(temp) + usize::from(twist);
    DMat::from_fn(rows.len(), cols, |i, j| {
        let r = &rows[i];
        match j {
            0 | 1 if r.temperature_only => 0.0,
            0 => -r.strain_coefficient * r.lever_arm.y,
            1 => r.strain_coefficient * r.lever_arm.x,
            2 if temp => r.temperature_weight,
            _ if r.temperature_only => 0.0,
            _ => r.twist_coefficient,
        }
    })
}

/// The columns other than the temperature term (column 2): the bending terms and, where
/// modelled, the twist — what the second stage of a reference solve determines.
fn stage_columns(n: usize) -> Vec<usize> {
    (0..n).filter(|&c| c != 2).collect()
}

/// The solve map of `reference_core` compensation (unknowns × m): the temperature term
/// from the temperature-only rows alone, B3 = Σ_r w_r Λ_r / Σ_r w_r² (their least
/// squares), then the other unknowns (bending, and twist where modelled) from the other
/// rows with it subtracted, (B1, B2[, B4]) = P·(Λ_o − w_o·B3), P the pseudo-inverse of
/// their columns. A left inverse of A_j whenever those columns have full rank. `None`
/// without a reference row or without another row, or when `temperature_only` does not
/// have one entry per row.
pub fn reference_core_solve(matrix: &DMat, temperature_only: &[bool]) -> Option<DMat> {
    let (m, n) = matrix.shape();
    if temperature_only.len() != m {
        return None;
    }
    let refs: Vec<usize> = (0..m).filter(|&i| temperature_only[i]).collect();
    let others: Vec<usize> = (0..m).filter(|&i| !temperature_only[i]).collect();
    if refs.is_empty() || others.is_empty() || n < 3 {
        return None;
    }
    let norm: f64 = refs.iter().map(|&r| matrix[(r, 2)].powi(2)).sum();
    if !(norm > 0.0) {
        return None;
    }
    let stage = stage_columns(n);
    let block = DMat::from_fn(others.len(), stage.len(), |i, j| {
        matrix[(others[i], stage[j])]
    });
    let p = analyse(block)?.pseudo_inverse; // stage × others
    let mut map = DMat::zeros(n, m);
    for &r in &refs {
        let t = matrix[(r, 2)] / norm; // ∂B3/∂Λ_r
        map[(2, r)] = t;
        for (row, &u) in stage.iter().enumerate() {
            // −P·w_o·t: the temperature estimate subtracted from the other rows.
            let pw: f64 = others
                .iter()
                .enumerate()
                .map(|(i, &o)| p[(row, i)] * matrix[(o, 2)])
                .sum();
            map[(u, r)] = -pw * t;
        }
    }
    for (i, &o) in others.iter().enumerate() {
        for (row, &u) in stage.iter().enumerate() {
            map[(u, o)] = p[(row, i)];
        }
    }
    Some(map)
}

/// The solve map of `reference_grating` compensation: the node's own part M (unknowns ×
/// m) and the part R (unknowns × refs) on the reference gratings' columns, with
/// B = M·Λ + R·Λ_ref: B3 = Σ_r w_r Λ_r / Σ_r w_r² over the reference gratings (weights
/// `reference_weights`), then (B1, B2[, B4]) = P·(Λ_o − w_o·B3) from the node's rows that
/// bend (P the pseudo-inverse of their columns other than the temperature term;
/// temperature-only rows take no part). `None` without references or bending rows, or
/// when `temperature_only` does not have one entry per row.
pub fn reference_grating_solve(
    matrix: &DMat,
    temperature_only: &[bool],
    reference_weights: &[f64],
) -> Option<(DMat, DMat)> {
    let (m, n) = matrix.shape();
    if temperature_only.len() != m {
        return None;
    }
    let others: Vec<usize> = (0..m).filter(|&i| !temperature_only[i]).collect();
    let norm: f64 = reference_weights.iter().map(|w| w * w).sum();
    if others.is_empty() || reference_weights.is_empty() || !(norm > 0.0) || n < 3 {
        return None;
    }
    let stage = stage_columns(n);
    let block = DMat::from_fn(others.len(), stage.len(), |i, j| {
        matrix[(others[i], stage[j])]
    });
    let p = analyse(block)?.pseudo_inverse;
    let mut map = DMat::zeros(n, m);
    for (i, &o) in others.iter().enumerate() {
        for (row, &u) in stage.iter().enumerate() {
            map[(u, o)] = p[(row, i)];
        }
    }
    let mut reference = DMat::zeros(n, reference_weights.len());
    for (r, &w) in reference_weights.iter().enumerate() {
        let t = w / norm;
        reference[(2, r)] = t;
        for (row, &u) in stage.iter().enumerate() {
            let pw: f64 = others
                .iter()
                .enumerate()
                .map(|(i, &o)| p[(row, i)] * matrix[(o, 2)])
                .sum();
            reference[(u, r)] = -pw * t;
        }
    }
    Some((map, reference))
}

/// Singular values, rank, condition number and pseudo-inverse of `matrix`.
///
/// Returns `None` only if the SVD does not converge (non-finite entries).
pub fn analyse(matrix: DMat) -> Option<NodeSystem> {
    let (m, n) = matrix.shape();
    if m == 0 || n == 0 || matrix.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let a = faer::Mat::<f64>::from_fn(m, n, |i, j| matrix[(i, j)]);
    let svd = a.thin_svd().ok()?;
    let singular_values: Vec<f64> = svd.S().column_vector().iter().copied().collect();
    let largest = singular_values.first().copied().unwrap_or(0.0);
    let tolerance = largest * (m.max(n) as f64) * f64::EPSILON;
    let rank = singular_values.iter().filter(|&&s| s > tolerance).count();
    let smallest = singular_values.last().copied().unwrap_or(0.0);
    let condition_number = if rank == singular_values.len() && smallest > 0.0 {
        largest / smallest
    } else {
        f64::INFINITY
    };
    let pinv = svd.pseudoinverse();
    let pseudo_inverse = DMat::from_fn(n, m, |i, j| pinv[(i, j)]);
    // The full SVD's right singular vectors beyond the rank span the null space.
    let full = a.svd().ok()?;
    let v = full.V();
    let null_space = (rank..n)
        .map(|c| (0..n).map(|r| v[(r, c)]).collect())
        .collect();
    Some(NodeSystem {
        scaled_condition_number: scaled_condition_number(&matrix),
        matrix,
        singular_values,
        rank,
        condition_number,
        null_space,
        pseudo_inverse,
    })
}

/// The column-scaled condition number of what a planar reconstruction solves for: the
/// in-plane column sin φ_t·A₀ + cos φ_t·A₁ (φ_t the node's twist offset) and, if present,
/// the temperature column. The full matrix of two cores with a temperature column is
/// rank-deficient by construction (∞); this says how well the in-plane curvature and the
/// temperature are told apart.
pub fn in_plane_scaled_condition_number(matrix: &DMat, twist_rad: f64) -> f64 {
    if matrix.ncols() < 2 {
        return f64::INFINITY;
    }
    let (sin, cos) = twist_rad.sin_cos();
    let planar = DMat::from_fn(matrix.nrows(), matrix.ncols() - 1, |i, j| {
        if j == 0 {
            sin * matrix[(i, 0)] + cos * matrix[(i, 1)]
        } else {
            matrix[(i, j + 1)]
        }
    });
    scaled_condition_number(&planar)
}

/// The condition number of `matrix` with its columns scaled to unit 2-norm; infinite when
/// a column is zero or the scaled matrix is rank-deficient.
pub fn scaled_condition_number(matrix: &DMat) -> f64 {
    let (m, n) = matrix.shape();
    let norms: Vec<f64> = (0..n).map(|j| matrix.column(j).norm()).collect();
    if norms.iter().any(|&c| !(c > 0.0)) || m == 0 {
        return f64::INFINITY;
    }
    let a = faer::Mat::<f64>::from_fn(m, n, |i, j| matrix[(i, j)] / norms[j]);
    let Ok(svd) = a.thin_svd() else {
        return f64::INFINITY;
    };
    let s: Vec<f64> = svd.S().column_vector().iter().copied().collect();
    let largest = s.first().copied().unwrap_or(0.0);
    let smallest = s.last().copied().unwrap_or(0.0);
    let tolerance = largest * (m.max(n) as f64) * f64::EPSILON;
    if s.len() == n && smallest > tolerance {
        largest / smallest
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_solves_refuse_a_row_flag_list_of_another_length() {
        let matrix = DMat::from_fn(3, 3, |i, j| if j == 2 { 1.0 } else { (i + j) as f64 });
        assert!(reference_core_solve(&matrix, &[true]).is_none());
        assert!(reference_core_solve(&matrix, &[]).is_none());
        assert!(reference_grating_solve(&matrix, &[false; 5], &[1.0]).is_none());
    }

    #[test]
    fn square_system_inverts_exactly() {
        // Two cores at ±x: A = K·[[0, a], [0, −a]] has rank 1; add z offsets for rank 2.
        let arms = [Vec2::new(0.1, 0.05), Vec2::new(-0.1, 0.05)];
        let sys = analyse(node_matrix(&arms, 0.78, TemperatureModel::None)).expect("svd");
        assert_eq!(sys.rank, 2);
        let identity = &sys.pseudo_inverse * &sys.matrix;
        assert!((identity - DMat::identity(2, 2)).norm() < 1e-12);
        // Orthogonal columns of norms K·0.05·√2 and K·0.1·√2: cond = 2.
        assert!((sys.condition_number - 2.0).abs() < 1e-12);
    }

    #[test]
    fn collinear_cores_have_rank_one() {
        let arms = [Vec2::new(0.1, 0.0), Vec2::new(-0.1, 0.0)];
        let sys = analyse(node_matrix(&arms, 0.78, TemperatureModel::None)).expect("svd");
        assert_eq!(sys.rank, 1);
        assert!(sys.condition_number.is_infinite());
    }

    #[test]
    fn underdetermined_pseudo_inverse_is_a_right_inverse() {
        let arms = [Vec2::new(0.13, 0.17), Vec2::new(-0.12, 0.16)];
        let sys = analyse(node_matrix(&arms, 0.78, TemperatureModel::CommonMode)).expect("svd");
        assert_eq!(sys.rank, 2);
        let right = &sys.matrix * &sys.pseudo_inverse;
        assert!((right - DMat::identity(2, 2)).norm() < 1e-12);
        // Minimum norm: A⁺ = Aᵀ(AAᵀ)⁻¹ for full row rank.
        let a = &sys.matrix;
        let gram = (a * a.transpose()).try_inverse().expect("full row rank");
        assert!((a.transpose() * gram - &sys.pseudo_inverse).norm() < 1e-10);
    }
}

//! Small dense helpers: B = A⁺Λ and its derivatives, and SVDs by faer.

use bragg_model::math::{DMat, Vec2, wrap_angle};
use bragg_model::node_matrix::node_matrix;
use bragg_model::{Node, TemperatureModel};

/// Singular values at or below σ_max times this count as zero (rank, null spaces).
pub const RANK_TOLERANCE: f64 = 1e-9;

/// What the model reads from one node's strain ratios (reference-model steps 3–4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// (B1, B2) = (κ' sin φ', κ' cos φ').
    pub bending: [f64; 2],
    /// Raw curvature κ' = hypot(B1, B2), 1/mm.
    pub curvature: f64,
    /// Raw direction φ' = atan2(B1, B2), rad.
    pub direction: f64,
}

impl Reading {
    /// From the first two unknowns of B.
    pub fn from_bending(b1: f64, b2: f64) -> Reading {
        Reading {
            bending: [b1, b2],
            curvature: b1.hypot(b2),
            direction: b1.atan2(b2),
        }
    }

    /// The direction after the twist offset, wrapped into (−π, π] (step 5).
    pub fn twisted(&self, twist_rad: f64) -> f64 {
        wrap_angle(self.direction - twist_rad)
    }
}

/// B = A⁺Λ for one node of the model, with the pseudo-inverse the model took by SVD.
pub fn read(node: &Node, strain: &[f64]) -> Reading {
    let p = &node.system().pseudo_inverse;
    let row = |i: usize| -> f64 { (0..p.ncols()).map(|k| p[(i, k)] * strain[k]).sum() };
    Reading::from_bending(row(0), row(1))
}

/// The bending-only node matrix for lever arms `arms` (the strain law without temperature).
pub fn bending_matrix(arms: &[Vec2], strain_coefficient: f64) -> DMat {
    node_matrix(arms, strain_coefficient, TemperatureModel::None)
}

/// A thin description of an SVD: singular values (non-increasing) and the right singular
/// vectors as the columns of an n × n matrix.
pub struct RightSvd {
    /// Singular values, non-increasing; min(m, n) of them.
    pub values: Vec<f64>,
    /// Right singular vectors, columns, n × n (the last n − rank span the null space).
    pub v: DMat,
}

impl RightSvd {
    /// Numerical rank at [`RANK_TOLERANCE`].
    pub fn rank(&self) -> usize {
        let largest = self.values.first().copied().unwrap_or(0.0);
        self.values
            .iter()
            .filter(|&&s| s > largest * RANK_TOLERANCE && s > 0.0)
            .count()
    }

    /// σ_max/σ_min over n singular values (infinite when fewer than n are non-zero).
    pub fn condition_number(&self, n: usize) -> f64 {
        let largest = self.values.first().copied().unwrap_or(0.0);
        if self.values.len() < n {
            return f64::INFINITY;
        }
        let smallest = self.values[n - 1];
        if smallest > 0.0 {
            largest / smallest
        } else {
            f64::INFINITY
        }
    }
}

/// Full SVD of `a` by faer (right singular vectors only). `None` if it does not converge.
pub fn right_svd(a: &DMat) -> Option<RightSvd> {
    let (m, n) = a.shape();
    if m == 0 || n == 0 || a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let f = faer::Mat::<f64>::from_fn(m, n, |i, j| a[(i, j)]);
    let svd = f.svd().ok()?;
    let values: Vec<f64> = svd.S().column_vector().iter().copied().collect();
    let vf = svd.V();
    let v = DMat::from_fn(n, n, |i, j| vf[(i, j)]);
    Some(RightSvd { values, v })
}

/// Moore–Penrose pseudo-inverse by SVD (nalgebra), singular values below
/// σ_max·max(m, n)·ε dropped, as the model does. `None` for non-finite input.
pub fn pseudo_inverse(a: &DMat) -> Option<DMat> {
    if a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let (m, n) = a.shape();
    let svd = a.clone().svd(true, true);
    let largest = svd.singular_values.iter().copied().fold(0.0, f64::max);
    let tolerance = largest * (m.max(n) as f64) * f64::EPSILON;
    svd.pseudo_inverse(tolerance).ok()
}

/// Sign convention for singular vectors: the entry of largest magnitude is positive.
pub fn canonical_sign(v: &mut [f64]) {
    let big = v
        .iter()
        .copied()
        .fold(0.0f64, |a, x| if x.abs() > a.abs() { x } else { a });
    if big < 0.0 {
        for x in v {
            *x = -*x;
        }
    }
}

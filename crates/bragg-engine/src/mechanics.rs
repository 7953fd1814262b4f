//! The mechanics reconstruction (`reconstruction.interpolation: mechanics`): per frame, the
//! cable moment and the loads of a planar Kirchhoff rod whose curvature at the nodes
//! agrees with the measured curvatures within their noise, as a maximum a posteriori
//! (Tikhonov-regularised) Gauss–Newton fit warm-started from the previous frame; the
//! frame's profile is the fitted rod's curvature (docs/reference-model.md, "The mechanics
//! reconstruction").
//!
//! The rod, clamped at s' = 0 along +y, θ from +y toward +x, EI(s) piecewise constant:
//!
//! ```text
//! θ' = (m_c(s) + F(s)) / EI(s),   F' = −cos θ · N_x(s),   θ(0) = 0,  F(0) = μ,  F(L) = 0
//! m_c(s) = M·e^{−c(L − s)}        (the cable moment; c the friction model's decay)
//! N_x(s) = Σ_i p_i·(a_i + b_i·s)  (the lateral resultant of the loads distal to s)
//! ```
//!
//! F is the moment of the dead loads about the point s of the rod, μ its value at the
//! clamp (the shooting unknown). The parameters are whitened, u_i = p_i/σ_i (the cable
//! moment M first, with a weak prior), and the MAP estimate minimises
//!
//! ```text
//! Σ_j ((κ(s'_j; u) − κ_j)/σ_j)² + Σ_i u_i²    subject to F(L; u, μ) = 0.
//! ```
//!
//! Each iteration integrates θ, F and their derivatives with respect to μ and every u_i by
//! the classical Runge–Kutta method on the plan's grid (steps ≤ 1 mm, cut at every load
//! and stiffness break) with the nodes' arcs inserted, so that κ at the nodes is a grid
//! value. The constraint is linearised and μ eliminated: with c = F(L), the data residual
//! r and their derivatives,
//!
//! ```text
//! δμ = −(c + c_u·δu)/c_μ,   r̃ = r − r_μ·c/c_μ,   J̃ = r_u − r_μ·c_u/c_μ,
//! (J̃ᵀJ̃ + I)·δu = −(J̃ᵀr̃ + u)   (Cholesky)
//! ```
//!
//! until the step is below 10⁻⁴ (whitened) — then the profile is the last integration's:
//! cubic Hermite pieces between the grid points from κ = (m_c + F)/EI and
//! κ' = (m_c' + F')/EI on each side, so the curvature's jumps (stiffness) and kinks (point
//! forces) stay where they are.

use bragg_compile::{LoadBasis, MechanicsPlan};
use bragg_numeric::spline::{Extrapolation, PiecewiseCubic};

use crate::frame::{MechanicsFailure, MechanicsFit, MechanicsStatus};

/// Most Gauss–Newton iterations per frame.
pub const MAX_ITERATIONS: usize = 50;

/// Convergence: the largest whitened step.
const TOLERANCE: f64 = 1e-4;

/// A fitted load beyond this many σ of its prior makes the frame fall back.
pub const IMPLAUSIBLE: f64 = 6.0;

/// The longest whitened step taken in one iteration.
const MAX_STEP: f64 = 6.0;

/// The fit's state and scratch space, sized in [`MechanicsScratch::new`].
#[derive(Debug, Clone)]
pub(crate) struct MechanicsScratch {
    /// Parameters p (the cable moment and the loads).
    params: usize,
    /// Whitened parameters (the warm start).
    u: Vec<f64>,
    /// F(0), N·mm.
    mu: f64,
    /// Per-frame grid: the plan's with the nodes' arcs inserted.
    arcs: Vec<f64>,
    /// Per step of `arcs`: the plan's interval.
    interval: Vec<usize>,
    /// Per active node in s' order: its index in `arcs`.
    node_point: Vec<usize>,
    /// θ and F at the grid points.
    theta: Vec<f64>,
    moment: Vec<f64>,
    /// dF/dv and dθ/dv at the grid points, v = μ then u (points × (1 + p)).
    dmoment: Vec<f64>,
    dtheta: Vec<f64>,
    /// The constraint's derivatives at the last iterate: ∂F(L)/∂v, v = μ then u.
    constraint: Vec<f64>,
    /// The Runge–Kutta state and stages: [θ, F, dθ_v…, dF_v…].
    z: Vec<f64>,
    stage: Vec<f64>,
    k: [Vec<f64>; 4],
    /// Physical parameters σ_i·u_i.
    p: Vec<f64>,
    /// The Gauss–Newton target point w = u + δ.
    w: Vec<f64>,
    /// Gauss–Newton: reduced Jacobian (nodes × p), residuals, normal matrix, right side.
    jac: Vec<f64>,
    resid: Vec<f64>,
    normal: Vec<f64>,
    rhs: Vec<f64>,
    /// Hermite pieces of the profile.
    ends: Vec<[f64; 4]>,
}

impl MechanicsScratch {
    pub(crate) fn new(plan: &MechanicsPlan, nodes: usize) -> MechanicsScratch {
        let p = plan.parameters();
        let d = 1 + p;
        let points = plan.grid.len() + nodes;
        MechanicsScratch {
            params: p,
            u: vec![0.0; p],
            mu: 0.0,
            arcs: Vec::with_capacity(points),
            interval: Vec::with_capacity(points),
            node_point: Vec::with_capacity(nodes),
            theta: Vec::with_capacity(points),
            moment: Vec::with_capacity(points),
            dmoment: Vec::with_capacity(points * d),
            dtheta: Vec::with_capacity(points * d),
            constraint: vec![0.0; d],
            z: vec![0.0; 2 + 2 * d],
            stage: vec![0.0; 2 + 2 * d],
            k: std::array::from_fn(|_| vec![0.0; 2 + 2 * d]),
            p: vec![0.0; p],
            w: vec![0.0; p],
            jac: vec![0.0; nodes * p],
            resid: vec![0.0; nodes],
            normal: vec![0.0; p.max(nodes) * p.max(nodes)],
            rhs: vec![0.0; p.max(nodes)],
            ends: Vec::with_capacity(points),
        }
    }

    /// Most knots the profile needs.
    pub(crate) fn profile_capacity(plan: &MechanicsPlan, nodes: usize) -> usize {
        plan.grid.len() + nodes
    }

    /// Forget the warm start (after a failed fit, or when the caller asks).
    pub(crate) fn reset(&mut self) {
        self.u.iter_mut().for_each(|u| *u = 0.0);
        self.mu = 0.0;
    }
}

/// The right-hand side at arc `s` of interval `k`: z = [θ, F, dθ_v (d), dF_v (d)].
#[allow(clippy::too_many_arguments)]
fn rhs(plan: &MechanicsPlan, length: f64, p: &[f64], k: usize, s: f64, z: &[f64], out: &mut [f64]) {
    let d = 1 + p.len();
    let loads = p.len() - 1;
    let inv_ei = plan.inv_stiffness[k];
    let decay = if plan.cable_decay_per_mm == 0.0 {
        1.0
    } else {
        (-plan.cable_decay_per_mm * (length - s)).exp()
    };
    let row = &plan.resultant[k * loads..(k + 1) * loads];
    let mut n = 0.0;
    for (i, &[a, b]) in row.iter().enumerate() {
        n += p[1 + i] * (a + b * s);
    }
    let (sin, cos) = z[0].sin_cos();
    out[0] = (p[0] * decay + z[1]) * inv_ei;
    out[1] = -cos * n;
    let (dtheta, dmoment) = z[2..].split_at(d);
    let (otheta, omoment) = out[2..].split_at_mut(d);
    let sn = sin * n;
    for v in 0..d {
        // Only u_0 (v = 1) moves the cable moment; only u_i, i ≥ 1 (v ≥ 2), the resultant.
        let cable = if v == 1 { plan.sigma[0] * decay } else { 0.0 };
        otheta[v] = (cable + dmoment[v]) * inv_ei;
        let dn = if v >= 2 {
            let [a, b] = row[v - 2];
            plan.sigma[v - 1] * (a + b * s)
        } else {
            0.0
        };
        omoment[v] = sn * dtheta[v] - cos * dn;
    }
}

impl MechanicsScratch {
    /// Integrate the rod for the current (u, μ), storing θ, F and dF/dv at the grid points.
    #[allow(clippy::needless_range_loop)] // four arrays indexed alike
    fn integrate(&mut self, plan: &MechanicsPlan, length: f64) {
        let d = 1 + self.params;
        let w = 2 + 2 * d;
        for i in 0..self.params {
            self.p[i] = plan.sigma[i] * self.u[i];
        }
        self.z.iter_mut().for_each(|v| *v = 0.0);
        self.z[1] = self.mu;
        self.z[2 + d] = 1.0; // dF/dμ at the clamp
        self.theta.clear();
        self.moment.clear();
        self.dmoment.clear();
        self.dtheta.clear();
        let store = |s: &mut MechanicsScratch| {
            s.theta.push(s.z[0]);
            s.moment.push(s.z[1]);
            let dm = &s.z[2 + d..2 + 2 * d];
            s.dmoment.extend_from_slice(dm);
            let dt = &s.z[2..2 + d];
            s.dtheta.extend_from_slice(dt);
        };
        store(self);
        for g in 0..self.arcs.len() - 1 {
            let (s0, h) = (self.arcs[g], self.arcs[g + 1] - self.arcs[g]);
            let k = self.interval[g];
            let [k1, k2, k3, k4] = &mut self.k;
            rhs(plan, length, &self.p, k, s0, &self.z, k1);
            for i in 0..w {
                self.stage[i] = self.z[i] + 0.5 * h * k1[i];
            }
            rhs(plan, length, &self.p, k, s0 + 0.5 * h, &self.stage, k2);
            for i in 0..w {
                self.stage[i] = self.z[i] + 0.5 * h * k2[i];
            }
            rhs(plan, length, &self.p, k, s0 + 0.5 * h, &self.stage, k3);
            for i in 0..w {
                self.stage[i] = self.z[i] + h * k3[i];
            }
            rhs(plan, length, &self.p, k, s0 + h, &self.stage, k4);
            for i in 0..w {
                self.z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            store(self);
        }
    }

    /// The per-frame grid: the plan's with the nodes' arcs `knots` (sorted) inserted.
    fn build_grid(&mut self, plan: &MechanicsPlan, knots: &[f64]) {
        self.arcs.clear();
        self.interval.clear();
        self.node_point.clear();
        let grid = &plan.grid;
        let length = grid[grid.len() - 1];
        let close = 1e-9 * length;
        let mut next = 0;
        for k in 0..grid.len() - 1 {
            self.arcs.push(grid[k]);
            self.interval.push(k);
            while next < knots.len() && knots[next] < grid[k + 1] - close {
                let s = knots[next];
                if s <= grid[k] + close {
                    // On (or before) this grid point.
                    self.node_point.push(self.arcs.len() - 1);
                } else {
                    self.arcs.push(s);
                    self.interval.push(k);
                    self.node_point.push(self.arcs.len() - 1);
                }
                next += 1;
            }
        }
        self.arcs.push(length);
        // Nodes on or past the last grid point read the tip.
        while next < knots.len() {
            self.node_point.push(self.arcs.len() - 1);
            next += 1;
        }
    }

    /// m_c at `s` over M (the cable's shape), and κ's pieces for interval `k` at point `g`.
    fn decay(plan: &MechanicsPlan, length: f64, s: f64) -> f64 {
        if plan.cable_decay_per_mm == 0.0 {
            1.0
        } else {
            (-plan.cable_decay_per_mm * (length - s)).exp()
        }
    }
}

/// Fit the rod to the active nodes (`knots` s'_j sorted, `values` κ_cm,j, `order` their
/// plan indices) and, when it converges, write its curvature into `profile`; returns the
/// outcome (into `fit`). On failure `profile` is left as it was (the fallback).
pub(crate) fn fit(
    plan: &MechanicsPlan,
    scratch: &mut MechanicsScratch,
    knots: &[f64],
    values: &[f64],
    order: &[usize],
    profile: &mut PiecewiseCubic,
    fit: &mut MechanicsFit,
) {
    let length = plan.grid[plan.grid.len() - 1];
    let pn = scratch.params;
    let d = 1 + pn;
    let n = knots.len();
    scratch.build_grid(plan, knots);
    let last = scratch.arcs.len() - 1;
    let mut status = MechanicsStatus::FellBack(MechanicsFailure::NoConvergence);
    let mut iterations = 0;
    let mut chi2 = f64::NAN;
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        scratch.integrate(plan, length);
        let c = scratch.moment[last];
        let dc = &scratch.dmoment[last * d..(last + 1) * d];
        let c_mu = dc[0];
        scratch.constraint.copy_from_slice(dc);
        if !(c.is_finite() && c_mu.is_finite() && c_mu.abs() > 1e-12) {
            status = MechanicsStatus::FellBack(MechanicsFailure::NonFinite);
            break;
        }
        // Data residuals and the reduced Jacobian.
        chi2 = 0.0;
        for i in 0..n {
            let g = scratch.node_point[i];
            let k = scratch.interval[g.min(last - 1)];
            let inv_ei = plan.inv_stiffness[k];
            let decay = MechanicsScratch::decay(plan, length, scratch.arcs[g]);
            let sigma = plan.node_sigma_per_mm[order[i]];
            let kappa = (scratch.p[0] * decay + scratch.moment[g]) * inv_ei;
            let r = (kappa - values[i]) / sigma;
            chi2 += r * r;
            let dm = &scratch.dmoment[g * d..(g + 1) * d];
            let r_mu = dm[0] * inv_ei / sigma;
            scratch.resid[i] = r - r_mu * c / c_mu;
            for v in 0..pn {
                let cable = if v == 0 { plan.sigma[0] * decay } else { 0.0 };
                let r_v = (cable + dm[1 + v]) * inv_ei / sigma;
                scratch.jac[i * pn + v] = r_v - r_mu * dc[1 + v] / c_mu;
            }
        }
        if !solve_step(scratch, n, pn) {
            status = MechanicsStatus::FellBack(MechanicsFailure::Singular);
            break;
        }
        let mut largest = 0.0_f64;
        let mut d_mu = c;
        for v in 0..pn {
            let step = scratch.rhs[v];
            largest = largest.max(step.abs());
            d_mu += scratch.dmoment[last * d + 1 + v] * step;
        }
        let d_mu = -d_mu / c_mu;
        if !(largest.is_finite() && d_mu.is_finite()) {
            status = MechanicsStatus::FellBack(MechanicsFailure::NonFinite);
            break;
        }
        let converged = largest <= TOLERANCE && c.abs() <= TOLERANCE * plan.sigma[0];
        if converged {
            // A fit that needs a load beyond IMPLAUSIBLE σ of its prior is not the least
            // unlikely loading (a far stationary point, or mechanics the model lacks).
            status = if scratch.u.iter().all(|u| u.abs() <= IMPLAUSIBLE) {
                MechanicsStatus::Fitted
            } else {
                MechanicsStatus::FellBack(MechanicsFailure::Implausible)
            };
            break;
        }
        // A step longer than MAX_STEP (whitened) is shortened: far from the solution the
        // linearisation does not hold (a cold start at a large bend).
        let shorten = if largest > MAX_STEP {
            MAX_STEP / largest
        } else {
            1.0
        };
        for v in 0..pn {
            scratch.u[v] += shorten * scratch.rhs[v];
        }
        scratch.mu += shorten * d_mu;
    }
    fit.iterations = iterations;
    fit.chi_squared = chi2;
    if status == MechanicsStatus::Fitted && write_profile(plan, scratch, length, profile) {
        fit.status = status;
        fit.cable_moment_nmm = scratch.p[0];
        fit.cable_tension_n = scratch.p[0] / plan.cable_offset_mm;
        fit.loads.copy_from_slice(&scratch.p[1..]);
    } else {
        fit.status = if status == MechanicsStatus::Fitted {
            MechanicsStatus::FellBack(MechanicsFailure::NonFinite)
        } else {
            status
        };
        fit.cable_moment_nmm = f64::NAN;
        fit.cable_tension_n = f64::NAN;
        fit.loads.iter_mut().for_each(|l| *l = f64::NAN);
        scratch.reset();
    }
}

/// The Gauss–Newton step into `rhs` from the reduced Jacobian `jac` (n × p) and residuals
/// `resid`: minimise ‖r̃ + J̃δ‖² + ‖u + δ‖². With w = u + δ and b = r̃ − J̃u, the minimiser is
/// w = −(J̃ᵀJ̃ + I)⁻¹J̃ᵀb = −J̃ᵀ(J̃J̃ᵀ + I)⁻¹b; the second (n × n) form is taken when there
/// are fewer nodes than parameters. The data weigh ~10¹⁰ more than the prior, so in the
/// first form the identity would be lost to rounding in the directions the data do not
/// see; in the second it is added to a full-rank J̃J̃ᵀ.
fn solve_step(s: &mut MechanicsScratch, n: usize, pn: usize) -> bool {
    // b = r̃ − J̃u, into `resid`.
    for i in 0..n {
        let mut b = s.resid[i];
        for v in 0..pn {
            b -= s.jac[i * pn + v] * s.u[v];
        }
        s.resid[i] = b;
    }
    if n < pn {
        // (J̃J̃ᵀ + I)·y = b, w = −J̃ᵀy.
        for a in 0..n {
            for b in 0..=a {
                let mut sum = if a == b { 1.0 } else { 0.0 };
                for v in 0..pn {
                    sum += s.jac[a * pn + v] * s.jac[b * pn + v];
                }
                s.normal[a * n + b] = sum;
            }
            s.rhs[a] = s.resid[a];
        }
        if !cholesky_solve(&mut s.normal[..n * n], &mut s.rhs[..n], n) {
            return false;
        }
        for v in 0..pn {
            let mut w = 0.0;
            for i in 0..n {
                w -= s.jac[i * pn + v] * s.rhs[i];
            }
            s.w[v] = w;
        }
    } else {
        // (J̃ᵀJ̃ + I)·w = −J̃ᵀb.
        for a in 0..pn {
            for b in 0..=a {
                let mut sum = if a == b { 1.0 } else { 0.0 };
                for i in 0..n {
                    sum += s.jac[i * pn + a] * s.jac[i * pn + b];
                }
                s.normal[a * pn + b] = sum;
            }
            let mut g = 0.0;
            for i in 0..n {
                g -= s.jac[i * pn + a] * s.resid[i];
            }
            s.rhs[a] = g;
        }
        if !cholesky_solve(&mut s.normal[..pn * pn], &mut s.rhs[..pn], pn) {
            return false;
        }
        for v in 0..pn {
            s.w[v] = s.rhs[v];
        }
    }
    // δ = w − u, into `rhs`.
    for v in 0..pn {
        s.rhs[v] = s.w[v] - s.u[v];
    }
    true
}

/// The fitted rod's profile, linearised at a converged fit: its Hermite pieces, their
/// derivatives with respect to the parameters v = (μ, u), and the derivatives of the
/// fitted v with respect to the fit's data (the node curvatures κ_j and their arcs s'_j),
/// for [`Engine::uncertainty`](crate::Engine::uncertainty). Allocates.
///
/// At the MAP estimate the Gauss–Newton stationarity J̃ᵀr̃ + u = 0 holds; differentiated
/// with respect to the data (Gauss–Newton, the curvature of r̃ neglected as in the fit),
///
/// ```text
/// (J̃ᵀJ̃ + I)·du = J̃ᵀ·diag(1/σ_j)·(dκ_j − κ'(s'_j)·ds'_j),   dμ = −(c_u·du)/c_μ
/// ```
///
/// (a node's residual moves with its curvature and, through the rod's slope κ', with its
/// arc), taken as J̃ᵀ(J̃J̃ᵀ + I)⁻¹ as the fit takes its steps when there are fewer nodes
/// than parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearised {
    /// The profile's knots (the frame's grid), mm.
    pub arcs: Vec<f64>,
    /// Per piece its ends [κ(s_g⁺), κ(s_{g+1}⁻), κ'(s_g⁺), κ'(s_{g+1}⁻)].
    pub ends: Vec<[f64; 4]>,
    /// Per piece g and parameter v: ∂ends/∂v at `g·params + v`.
    pub dends: Vec<[f64; 4]>,
    /// ∂v/∂κ_j at `v·nodes + j` (the fit's node order: ascending arc).
    pub dv_dvalue: Vec<f64>,
    /// ∂v/∂s'_j at `v·nodes + j`.
    pub dv_dknot: Vec<f64>,
    /// Parameters v: μ, then the whitened u.
    pub params: usize,
    /// Nodes fitted.
    pub nodes: usize,
}

/// The end values and slopes of piece `g` (at points g and g + 1, with the stiffness and
/// the load rows of its interval): [κ(s_g⁺), κ(s_{g+1}⁻), κ'(s_g⁺), κ'(s_{g+1}⁻)], from
/// κ = (m_c + F)/EI and κ' = (c·m_c − cos θ·N_x)/EI; with `dends`, their derivatives with
/// respect to v too.
fn piece_ends(
    plan: &MechanicsPlan,
    s: &MechanicsScratch,
    length: f64,
    g: usize,
    mut dends: Option<&mut [[f64; 4]]>,
) -> [f64; 4] {
    let d = 1 + s.params;
    let loads = s.params - 1;
    let k = s.interval[g];
    let inv_ei = plan.inv_stiffness[k];
    let row = &plan.resultant[k * loads..(k + 1) * loads];
    let mut out = [0.0; 4];
    for (side, point) in [g, g + 1].into_iter().enumerate() {
        let arc = s.arcs[point];
        let decay = MechanicsScratch::decay(plan, length, arc);
        let cable = s.p[0] * decay;
        let mut n = 0.0;
        for (i, &[a, b]) in row.iter().enumerate() {
            n += s.p[1 + i] * (a + b * arc);
        }
        let (sin, cos) = s.theta[point].sin_cos();
        let c = plan.cable_decay_per_mm;
        out[side] = (cable + s.moment[point]) * inv_ei;
        out[2 + side] = (c * cable - cos * n) * inv_ei;
        let Some(dends) = dends.as_deref_mut() else {
            continue;
        };
        for v in 0..d {
            let cable_v = if v == 1 { plan.sigma[0] * decay } else { 0.0 };
            let dn = if v >= 2 {
                let [a, b] = row[v - 2];
                plan.sigma[v - 1] * (a + b * arc)
            } else {
                0.0
            };
            let dm = s.dmoment[point * d + v];
            let dt = s.dtheta[point * d + v];
            dends[v][side] = (cable_v + dm) * inv_ei;
            dends[v][2 + side] = (c * cable_v + sin * dt * n - cos * dn) * inv_ei;
        }
    }
    out
}

/// [`Linearised`] for the fit just made (`knots`, `order` as given to [`fit`]); `None`
/// unless it converged (its state is still in `scratch`).
pub(crate) fn linearise(
    plan: &MechanicsPlan,
    scratch: &MechanicsScratch,
    knots: &[f64],
    order: &[usize],
) -> Option<Linearised> {
    let length = plan.grid[plan.grid.len() - 1];
    let pn = scratch.params;
    let d = 1 + pn;
    let n = knots.len();
    let pieces = scratch.arcs.len() - 1;
    let mut ends = Vec::with_capacity(pieces);
    let mut dends = vec![[0.0; 4]; pieces * d];
    for g in 0..pieces {
        ends.push(piece_ends(
            plan,
            scratch,
            length,
            g,
            Some(&mut dends[g * d..(g + 1) * d]),
        ));
    }
    // κ'(s'_j): the slope of the piece that starts at the node's point (ends there, at
    // the tip).
    let slope_at = |j: usize| -> f64 {
        let g = scratch.node_point[j];
        if g < pieces {
            ends[g][2]
        } else {
            ends[pieces - 1][3]
        }
    };
    // G = J̃J̃ᵀ + I (n × n), its Cholesky factor; then column j of J̃ᵀG⁻¹ is J̃ᵀG⁻¹e_j.
    let jac = &scratch.jac[..n * pn];
    let mut g = vec![0.0; n * n];
    for a in 0..n {
        for b in 0..=a {
            let mut sum = if a == b { 1.0 } else { 0.0 };
            for v in 0..pn {
                sum += jac[a * pn + v] * jac[b * pn + v];
            }
            g[a * n + b] = sum;
        }
    }
    let mut dv_dvalue = vec![0.0; d * n];
    let mut dv_dknot = vec![0.0; d * n];
    for j in 0..n {
        let mut factor = g.clone();
        let mut y = vec![0.0; n];
        y[j] = 1.0;
        if !cholesky_solve(&mut factor, &mut y, n) {
            return None;
        }
        let sigma = plan.node_sigma_per_mm[order[j]];
        let slope = slope_at(j);
        let mut dmu_value = 0.0;
        for v in 0..pn {
            let mut w = 0.0;
            for i in 0..n {
                w += jac[i * pn + v] * y[i];
            }
            let du = w / sigma; // ∂u_v/∂κ_j
            dv_dvalue[(1 + v) * n + j] = du;
            dv_dknot[(1 + v) * n + j] = -du * slope;
            dmu_value -= scratch.constraint[1 + v] * du;
        }
        let c_mu = scratch.constraint[0];
        dv_dvalue[j] = dmu_value / c_mu;
        dv_dknot[j] = -dmu_value / c_mu * slope;
    }
    let all_finite = dv_dvalue
        .iter()
        .chain(&dv_dknot)
        .chain(dends.iter().flatten())
        .chain(ends.iter().flatten())
        .all(|x| x.is_finite());
    all_finite.then(|| Linearised {
        arcs: scratch.arcs.clone(),
        ends,
        dends,
        dv_dvalue,
        dv_dknot,
        params: d,
        nodes: n,
    })
}

/// The fitted rod's curvature as Hermite pieces on the frame's grid; false if the spline
/// refuses it (non-finite values).
fn write_profile(
    plan: &MechanicsPlan,
    s: &mut MechanicsScratch,
    length: f64,
    profile: &mut PiecewiseCubic,
) -> bool {
    s.ends.clear();
    for g in 0..s.arcs.len() - 1 {
        let ends = piece_ends(plan, s, length, g, None);
        s.ends.push(ends);
    }
    profile
        .fit_hermite(Extrapolation::Extend, &s.arcs, &s.ends)
        .is_ok()
}

/// Solve A·x = b in place (A symmetric positive definite, lower triangle given, n × n);
/// false when A is not positive definite.
fn cholesky_solve(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut diag = a[j * n + j];
        for k in 0..j {
            diag -= a[j * n + k] * a[j * n + k];
        }
        if !(diag > 0.0) {
            return false;
        }
        let diag = diag.sqrt();
        a[j * n + j] = diag;
        for i in j + 1..n {
            let mut v = a[i * n + j];
            for k in 0..j {
                v -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = v / diag;
        }
    }
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= a[i * n + k] * b[k];
        }
        b[i] = v / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..n {
            v -= a[k * n + i] * b[k];
        }
        b[i] = v / a[i * n + i];
    }
    true
}

/// What each fitted load is, for reports: the plan's load basis.
pub fn describe_load(load: &LoadBasis) -> (&'static str, f64, f64) {
    match *load {
        LoadBasis::Point { arc_mm, .. } => ("force_n", arc_mm, arc_mm),
        LoadBasis::Distributed { from_mm, to_mm, .. } => ("load_n_per_mm", from_mm, to_mm),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_small_system() {
        // A = [[4, 2], [2, 3]], b = [2, 1] → x = [0.5, 0].
        let mut a = [4.0, 0.0, 2.0, 3.0];
        let mut b = [2.0, 1.0];
        assert!(cholesky_solve(&mut a, &mut b, 2));
        assert!((b[0] - 0.5).abs() < 1e-15 && b[1].abs() < 1e-15);
        let mut a = [-1.0];
        assert!(!cholesky_solve(&mut a, &mut [1.0], 1));
    }
}

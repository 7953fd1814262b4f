//! How far any reconstruction **linear in the node curvatures** can get on a three-node
//! layout: the lower end of what issue 15's accuracy targets ask of a method, found by
//! fitting the estimator's free part to the very families it is scored on.
//!
//! With three active nodes s₁ < s₂ < s₃ and their curvatures κ_j, every profile linear in
//! the κ_j is κ̂(s) = Σ_j b_j(s)·κ_j for some functions b_j. It reproduces constant and
//! linear curvature exactly (the classic `constant` and `linear` families, which
//! not-a-knot gets to a few micrometres and the targets allow 10 % on) if and only if
//! Σ_j b_j = 1 and Σ_j b_j·s_j = s. Those two conditions leave one free function:
//!
//! ```text
//! κ̂(s) = P(s) + Δ₂·w(s),    Δ₂ = κ[s₁, s₂, s₃]  (the second divided difference)
//! ```
//!
//! with P the parabola through the nodes (not-a-knot's three-node profile, w = 0) and w any
//! function of arc length ([`Class::KeepsLines`]). Without the two conditions the three b_j
//! are free ([`Class::AnyLinear`]: κ̂ = P + Σ_j κ_j·w_j). A zero-mean Gaussian prior's
//! posterior mean, a Tikhonov fit, an interpolating spline and, in the small-deflection
//! limit, a Gaussian-prior rod fit are linear in the data with weights fixed in arc
//! length (the second class), and in the first when they keep lines exact. On the sliding
//! mount the node arcs move a little from frame to frame: P and Δ₂ follow them, the w do
//! not.
//!
//! [`linear_bound`] represents w (or the w_j) by hat functions every `knot_spacing_mm` and
//! minimises the summed mean tip error over the `objective` families by iteratively
//! reweighted Levenberg–Marquardt (the weights 1/|e| turn the sum of distances into least
//! squares; a step is taken only if the sum falls), from several starts. The tip is
//! θ = ∫κ̂, x = ∫sin θ, y = ∫cos θ by the trapezoid rule on `grid` points, with its exact
//! derivatives. The noise-free frames come from the layout's forward model; the node arcs
//! and curvatures are the not-a-knot engine's (steps 1–10), so w = 0 is that engine.
//!
//! This is an optimisation over the class, not a proof: the tip is not convex in w. The
//! answer is the best the optimiser found from every start (each start's figure is kept).

use bragg_compile::compile;
use bragg_engine::Engine;
use bragg_model::Sensor;
use bragg_sim::ForwardOptions;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::mechanics::{Error, UNASSUMED};

/// The smoothing of the distances in the fit, mm.
const SMOOTHING_MM: f64 = 1e-4;

/// The estimator class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// κ̂ = P + Δ₂·w: exact on constant and linear curvature.
    KeepsLines,
    /// κ̂ = P + Σ_j κ_j·w_j: any profile linear in the node curvatures.
    AnyLinear,
}

/// What to fit and report.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundSuite {
    /// Every case reported ([`crate::mechanics::UNASSUMED`] and
    /// [`crate::mechanics::CLASSIC`] names).
    pub cases: Vec<String>,
    /// The cases whose mean tip errors are summed and minimised (a subset of `cases`).
    pub objective: Vec<String>,
    /// Frames per case.
    pub steps: usize,
    /// The estimator class.
    pub class: Class,
    /// Hat-function spacing of w, mm.
    pub knot_spacing_mm: f64,
    /// Integration points over the flexible length (trapezoid rule).
    pub grid: usize,
    /// Most Levenberg–Marquardt iterations per start.
    pub iterations: usize,
    /// Starts: the first from w = 0 (not-a-knot), the others from fixed oscillating w.
    pub starts: usize,
}

impl BoundSuite {
    /// The issue-15 suite: the five unassumed families summed, every family reported.
    pub fn issue_15(steps: usize, class: Class) -> BoundSuite {
        BoundSuite {
            cases: UNASSUMED
                .iter()
                .chain(&crate::mechanics::CLASSIC)
                .map(|s| (*s).to_owned())
                .collect(),
            objective: UNASSUMED.iter().map(|s| (*s).to_owned()).collect(),
            steps,
            class,
            knot_spacing_mm: 1.0,
            grid: 1401,
            iterations: 400,
            starts: 4,
        }
    }
}

/// One case: mean tip errors of not-a-knot and of the fitted estimator.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundRow {
    /// Case name.
    pub case: String,
    /// Frames the not-a-knot engine reconstructed with three active nodes (a rejected
    /// frame, or one whose proximal node slid off the segment, is left out of every figure
    /// of its row).
    pub frames: usize,
    /// The not-a-knot engine's own mean tip error, mm (its centreline walk).
    pub engine_tip_mean_mm: f64,
    /// w = 0 through this module's integration, mm (agrees with `engine_tip_mean_mm` to the
    /// trapezoid rule's error: the check that the two see the same frames).
    pub baseline_tip_mean_mm: f64,
    /// The fitted estimator's mean tip error, mm.
    pub bound_tip_mean_mm: f64,
}

/// The fit's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundReport {
    /// The layout's name.
    pub layout: String,
    /// The class fitted.
    pub class: Class,
    /// Per case, in suite order.
    pub rows: Vec<BoundRow>,
    /// Σ over the objective cases of not-a-knot's mean tip error (this module's
    /// integration), mm.
    pub objective_baseline_mm: f64,
    /// The least sum found, mm.
    pub objective_bound_mm: f64,
    /// The sum each start ended at, mm.
    pub start_objectives_mm: Vec<f64>,
    /// The iterations each start took (below `iterations`: it stopped where no step
    /// lowered the sum by more than 10⁻¹² of it).
    pub start_iterations: Vec<usize>,
    /// The fitted free functions at the knots (class order: w, or w₁ w₂ w₃).
    pub knots_mm: Vec<f64>,
    /// Their values, one row of `knots_mm.len()` per function.
    pub shape: Vec<Vec<f64>>,
}

/// One noise-free frame as the estimator sees it.
struct Sample {
    case: usize,
    /// P(s) on the grid.
    base: Vec<f64>,
    /// The coefficients multiplying the free functions (Δ₂, or κ₁ κ₂ κ₃).
    coef: Vec<f64>,
    truth: [f64; 2],
}

/// Tip of κ on the uniform grid of step h (trapezoid), and with `jac` its derivative by
/// every κ_g: row 0 d x/dκ_g, row 1 d y/dκ_g.
fn tip(kappa: &[f64], h: f64, theta: &mut [f64], jac: Option<&mut [Vec<f64>; 2]>) -> [f64; 2] {
    let n = kappa.len();
    theta[0] = 0.0;
    for i in 1..n {
        theta[i] = theta[i - 1] + 0.5 * h * (kappa[i - 1] + kappa[i]);
    }
    let tw = |i: usize| if i == 0 || i == n - 1 { 0.5 * h } else { h };
    let (mut x, mut y) = (0.0, 0.0);
    for (i, t) in theta.iter().enumerate() {
        let (s, c) = t.sin_cos();
        x += tw(i) * s;
        y += tw(i) * c;
    }
    if let Some([jx, jy]) = jac {
        // θ_i depends on κ_g with h/2 for g < i and h/2 for 1 ≤ g ≤ i, so with the suffix
        // sums C_g = Σ_{i>g} tw_i·cos θ_i (S_g with sin): dx/dκ_g = h/2·(C_g + C_{g−1}).
        let (mut c_after, mut s_after) = (0.0, 0.0);
        for g in (0..n).rev() {
            // Σ_{i>g}
            let (c_g, s_g) = (c_after, s_after);
            let (s, c) = theta[g].sin_cos();
            c_after += tw(g) * c;
            s_after += tw(g) * s;
            // Σ_{i≥g} = Σ_{i>g−1}: the g − 1 term, used for g ≥ 1.
            let (c_gm1, s_gm1) = if g >= 1 {
                (c_after, s_after)
            } else {
                (0.0, 0.0)
            };
            jx[g] = 0.5 * h * (c_g + c_gm1);
            jy[g] = -0.5 * h * (s_g + s_gm1);
        }
    }
    [x, y]
}

/// The two hat functions of the uniform knots (spacing `dk`) that are nonzero at s:
/// (k, t) for knots k and k + 1, with weights 1 − t and t.
fn hats(s: f64, dk: f64, knots: usize) -> (usize, f64) {
    let t = (s / dk).clamp(0.0, (knots - 1) as f64);
    let k = (t.floor() as usize).min(knots - 2);
    (k, t - k as f64)
}

/// Fit the free part of the class to the suite's objective families (see the module doc).
pub fn linear_bound(sensor: &Sensor, suite: &BoundSuite) -> Result<BoundReport, Error> {
    let length = sensor.manipulator().flexible_length_mm;
    if !(suite.grid >= 3
        && suite.steps >= 1
        && suite.knot_spacing_mm > 0.0
        && suite.knot_spacing_mm < length
        && suite.grid <= 100_001)
    {
        return Err(Error::Bound(
            "a bound needs ≥ 3 grid points (≤ 100 001), ≥ 1 frame and a knot spacing below the length"
                .to_owned(),
        ));
    }
    if let Some(missing) = suite.objective.iter().find(|o| !suite.cases.contains(o)) {
        return Err(Error::Bound(format!(
            "the objective case `{missing}` is not among the cases"
        )));
    }
    if sensor.nodes().len() != 3 {
        return Err(Error::Bound(format!(
            "it is for three-node layouts; `{}` has {} nodes",
            sensor.name(),
            sensor.nodes().len()
        )));
    }
    let mut engine = Engine::new(compile(sensor));
    let h = length / (suite.grid - 1) as f64;
    let arcs: Vec<f64> = (0..suite.grid).map(|g| g as f64 * h).collect();
    let mut samples = Vec::new();
    let mut engine_sum = vec![(0.0, 0usize); suite.cases.len()];
    for (c, case) in suite.cases.iter().enumerate() {
        let shapes = crate::mechanics::profiles(case, suite.steps, length, 7)?;
        for p in &shapes {
            let sim = bragg_sim::simulate(sensor, p, &ForwardOptions::default())
                .map_err(|e| Error::Forward(e.to_string()))?;
            let Ok(frame) = engine.reconstruct(&sim.wavelengths_nm) else {
                continue;
            };
            let mut nodes: Vec<(f64, f64)> = frame
                .nodes
                .iter()
                .filter(|n| n.in_segment)
                .map(|n| (n.cdm_arc_mm, n.cdm_curvature_vector[0]))
                .collect();
            if nodes.len() != 3 {
                continue;
            }
            nodes.sort_by(|a, b| a.0.total_cmp(&b.0));
            let [(s1, k1), (s2, k2), (s3, k3)] = [nodes[0], nodes[1], nodes[2]];
            let d12 = (k2 - k1) / (s2 - s1);
            let d23 = (k3 - k2) / (s3 - s2);
            let d2 = (d23 - d12) / (s3 - s1);
            let base = arcs
                .iter()
                .map(|&s| k1 + d12 * (s - s1) + d2 * (s - s1) * (s - s2))
                .collect();
            let coef = match suite.class {
                Class::KeepsLines => vec![d2],
                Class::AnyLinear => vec![k1, k2, k3],
            };
            let truth = [sim.truth.tip[0], sim.truth.tip[1]];
            let e = ((frame.tip[0] - truth[0]).powi(2) + (frame.tip[1] - truth[1]).powi(2)).sqrt();
            engine_sum[c].0 += e;
            engine_sum[c].1 += 1;
            samples.push(Sample {
                case: c,
                base,
                coef,
                truth,
            });
        }
    }
    let knots = ((length / suite.knot_spacing_mm).ceil() as usize) + 1;
    let dk = length / (knots - 1) as f64;
    let functions = match suite.class {
        Class::KeepsLines => 1,
        Class::AnyLinear => 3,
    };
    let params = functions * knots;
    // Objective weight per sample: 1/(frames of its case) for objective cases.
    let counts: Vec<usize> = (0..suite.cases.len())
        .map(|c| samples.iter().filter(|s| s.case == c).count())
        .collect();
    let in_objective: Vec<bool> = suite
        .cases
        .iter()
        .map(|c| suite.objective.contains(c))
        .collect();
    let weight: Vec<f64> = samples
        .iter()
        .map(|s| {
            if in_objective[s.case] {
                1.0 / counts[s.case] as f64
            } else {
                0.0
            }
        })
        .collect();
    let hat: Vec<(usize, f64)> = arcs.iter().map(|&s| hats(s, dk, knots)).collect();
    let mut kappa = vec![0.0; suite.grid];
    let mut theta = vec![0.0; suite.grid];
    let mut jk = [vec![0.0; suite.grid], vec![0.0; suite.grid]];
    // Every sample's tip error at a (and with `jac`, its Jacobian by a, 2 × params).
    let mut errors = |a: &[f64], mut jac: Option<&mut Vec<[Vec<f64>; 2]>>| -> Vec<[f64; 2]> {
        let mut out = Vec::with_capacity(samples.len());
        for (i, smp) in samples.iter().enumerate() {
            for (g, k) in kappa.iter_mut().enumerate() {
                let (kn, t) = hat[g];
                let mut v = smp.base[g];
                for (f, coef) in smp.coef.iter().enumerate() {
                    let w = a[f * knots + kn] * (1.0 - t) + a[f * knots + kn + 1] * t;
                    v += coef * w;
                }
                *k = v;
            }
            let want_jac = jac.is_some();
            let p = tip(&kappa, h, &mut theta, want_jac.then_some(&mut jk));
            out.push([p[0] - smp.truth[0], p[1] - smp.truth[1]]);
            if let Some(j) = jac.as_deref_mut() {
                let row = &mut j[i];
                for r in 0..2 {
                    row[r].iter_mut().for_each(|x| *x = 0.0);
                    for g in 0..suite.grid {
                        let (kn, t) = hat[g];
                        let d = jk[r][g];
                        for (f, coef) in smp.coef.iter().enumerate() {
                            row[r][f * knots + kn] += d * coef * (1.0 - t);
                            row[r][f * knots + kn + 1] += d * coef * t;
                        }
                    }
                }
            }
        }
        out
    };
    let norm = |e: &[f64; 2]| (e[0] * e[0] + e[1] * e[1]).sqrt();
    let total = |e: &[[f64; 2]]| -> f64 { e.iter().zip(&weight).map(|(e, w)| w * norm(e)).sum() };
    // The fit minimises the smooth Σ w·√(|e|² + η²), within η per case of the sum; the
    // figures are the sum itself.
    let smooth = |e: &[[f64; 2]]| -> f64 {
        e.iter()
            .zip(&weight)
            .map(|(e, w)| w * (e[0] * e[0] + e[1] * e[1] + SMOOTHING_MM * SMOOTHING_MM).sqrt())
            .sum()
    };
    let zero = vec![0.0; params];
    let base_errors = errors(&zero, None);
    let objective_baseline_mm = total(&base_errors);
    let mut jac: Vec<[Vec<f64>; 2]> = (0..samples.len())
        .map(|_| [vec![0.0; params], vec![0.0; params]])
        .collect();
    let mut best = (f64::INFINITY, zero.clone());
    let mut start_objectives_mm = Vec::with_capacity(suite.starts);
    let mut start_iterations = Vec::with_capacity(suite.starts);
    for start in 0..suite.starts.max(1) {
        // Fixed oscillating starts of growing amplitude (w in mm² for KeepsLines, the w_j
        // dimensionless for AnyLinear), each moving the tip by millimetres.
        let mut a: Vec<f64> = (0..params)
            .map(|k| {
                if start == 0 {
                    0.0
                } else {
                    let amp = match suite.class {
                        Class::KeepsLines => 30.0 * start as f64,
                        Class::AnyLinear => 0.1 * start as f64,
                    };
                    amp * (1.7 * (k as f64 + 1.0) * start as f64).sin()
                }
            })
            .collect();
        let mut e = errors(&a, Some(&mut jac));
        let mut f = smooth(&e);
        let mut lambda = 1e-3;
        let mut used = 0;
        for _ in 0..suite.iterations {
            used += 1;
            // IRLS weights: Σ w·|e| ≈ Σ (w/|e₀|)·|e|² near the iterate.
            let mut hmat = DMatrix::<f64>::zeros(params, params);
            let mut grad = DVector::<f64>::zeros(params);
            for ((err, j), w) in e.iter().zip(&jac).zip(&weight) {
                if *w == 0.0 {
                    continue;
                }
                let omega = w / (norm(err).powi(2) + SMOOTHING_MM * SMOOTHING_MM).sqrt();
                for r in 0..2 {
                    let row = &j[r];
                    for p in 0..params {
                        if row[p] == 0.0 {
                            continue;
                        }
                        grad[p] += omega * row[p] * err[r];
                        for q in p..params {
                            hmat[(p, q)] += omega * row[p] * row[q];
                        }
                    }
                }
            }
            for p in 0..params {
                for q in 0..p {
                    hmat[(p, q)] = hmat[(q, p)];
                }
            }
            let scale = (0..params).map(|p| hmat[(p, p)]).fold(0.0, f64::max);
            let mut improved = false;
            while lambda < 1e12 {
                let mut m = hmat.clone();
                for p in 0..params {
                    m[(p, p)] += lambda * (hmat[(p, p)] + 1e-9 * scale.max(1e-300));
                }
                let Some(ch) = m.cholesky() else {
                    lambda *= 4.0;
                    continue;
                };
                let step = ch.solve(&(-&grad));
                let trial: Vec<f64> = a.iter().zip(step.iter()).map(|(a, d)| a + d).collect();
                let te = errors(&trial, None);
                let tf = smooth(&te);
                if tf.is_finite() && tf < f {
                    let gain = f - tf;
                    a = trial;
                    e = errors(&a, Some(&mut jac));
                    f = tf;
                    lambda = (lambda / 3.0).max(1e-9);
                    improved = gain > 1e-12 * f.max(1e-300);
                    break;
                }
                lambda *= 4.0;
            }
            if !improved {
                break;
            }
        }
        let f = total(&e);
        start_objectives_mm.push(f);
        start_iterations.push(used);
        if f < best.0 {
            best = (f, a);
        }
    }
    let fitted = errors(&best.1, None);
    let mut rows = Vec::with_capacity(suite.cases.len());
    for (c, case) in suite.cases.iter().enumerate() {
        let mean = |errs: &[[f64; 2]]| {
            let (sum, n) = samples
                .iter()
                .zip(errs)
                .filter(|(s, _)| s.case == c)
                .fold((0.0, 0usize), |(sum, n), (_, e)| (sum + norm(e), n + 1));
            sum / n.max(1) as f64
        };
        rows.push(BoundRow {
            case: case.clone(),
            frames: counts[c],
            engine_tip_mean_mm: engine_sum[c].0 / engine_sum[c].1.max(1) as f64,
            baseline_tip_mean_mm: mean(&base_errors),
            bound_tip_mean_mm: mean(&fitted),
        });
    }
    Ok(BoundReport {
        layout: sensor.name().to_owned(),
        class: suite.class,
        rows,
        objective_baseline_mm,
        objective_bound_mm: best.0,
        start_objectives_mm,
        start_iterations,
        knots_mm: (0..knots).map(|k| k as f64 * dk).collect(),
        shape: best.1.chunks(knots).map(<[f64]>::to_vec).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tip_is_the_arc_of_a_constant_curvature_and_its_jacobian_the_differences() {
        let (l, k, n) = (35.0, 0.03, 701);
        let h = l / (n - 1) as f64;
        let mut theta = vec![0.0; n];
        let mut jac = [vec![0.0; n], vec![0.0; n]];
        let kappa = vec![k; n];
        let p = tip(&kappa, h, &mut theta, Some(&mut jac));
        // x = (1 − cos κL)/κ, y = sin κL/κ; the trapezoid rule's error is h²L·κ²/12 ≈ 8e-6.
        let want = [(1.0 - (k * l).cos()) / k, (k * l).sin() / k];
        assert!(
            (p[0] - want[0]).abs() < 2e-5 && (p[1] - want[1]).abs() < 2e-5,
            "{p:?}"
        );
        // The analytic Jacobian against central differences, on a varying profile.
        let kappa: Vec<f64> = (0..n).map(|g| 0.04 * (g as f64 * h / 9.0).sin()).collect();
        tip(&kappa, h, &mut theta, Some(&mut jac));
        for g in [0, 1, 250, 699, 700] {
            let step = 1e-5;
            let mut plus = kappa.clone();
            plus[g] += step;
            let mut minus = kappa.clone();
            minus[g] -= step;
            let a = tip(&plus, h, &mut theta, None);
            let b = tip(&minus, h, &mut theta, None);
            for r in 0..2 {
                let fd = (a[r] - b[r]) / (2.0 * step);
                assert!(
                    (fd - jac[r][g]).abs() < 1e-8,
                    "g {g} r {r}: {fd} vs {}",
                    jac[r][g]
                );
            }
        }
    }

    fn reference() -> Sensor {
        let desc = bragg_desc::parse(crate::REFERENCE_SENSOR.as_bytes()).expect("parses");
        bragg_model::validate(&desc).expect("valid").sensor
    }

    #[test]
    fn the_best_linear_estimator_keeps_lines_and_stays_above_half_of_not_a_knot() {
        let mut suite = BoundSuite::issue_15(5, Class::KeepsLines);
        suite.cases.truncate(7); // the five unassumed families, constant, linear
        suite.grid = 351;
        suite.iterations = 60;
        suite.starts = 1;
        let r = linear_bound(&reference(), &suite).expect("fits");
        assert_eq!(r.rows.len(), 7);
        for row in &r.rows {
            assert_eq!(row.frames, 5, "{row:?}");
            // The engine's centreline walk and this module's trapezoid rule see the same
            // frames: not-a-knot's error agrees to the rule's error at 0.1 mm.
            assert!(
                (row.engine_tip_mean_mm - row.baseline_tip_mean_mm).abs() < 2e-3,
                "{row:?}"
            );
        }
        // Exact on constant and linear curvature whatever w is (Δ₂ vanishes there).
        for row in &r.rows[5..] {
            assert!(
                row.bound_tip_mean_mm <= row.baseline_tip_mean_mm + 1e-6,
                "{row:?}"
            );
            assert!(row.bound_tip_mean_mm < 0.01, "{row:?}");
        }
        // The fit lowers the sum, and not to half of not-a-knot's.
        let ratio = r.objective_bound_mm / r.objective_baseline_mm;
        assert!(ratio < 0.95 && ratio > 0.5, "{ratio}: {r:?}");
        let summed: f64 = r.rows[..5].iter().map(|row| row.bound_tip_mean_mm).sum();
        assert!((summed - r.objective_bound_mm).abs() < 1e-9 * summed);
        assert_eq!(r.shape.len(), 1);
        assert_eq!(r.shape[0].len(), r.knots_mm.len());
    }

    #[test]
    fn a_layout_without_three_nodes_and_a_bad_suite_are_refused() {
        let desc = bragg_desc::parse(crate::FIVE_NODE_SENSOR.as_bytes()).expect("parses");
        let five = bragg_model::validate(&desc).expect("valid").sensor;
        let err = linear_bound(&five, &BoundSuite::issue_15(3, Class::KeepsLines))
            .expect_err("five nodes");
        assert!(err.to_string().contains("three-node"), "{err}");
        let mut suite = BoundSuite::issue_15(3, Class::KeepsLines);
        suite.grid = 2;
        assert!(matches!(
            linear_bound(&reference(), &suite),
            Err(Error::Bound(_))
        ));
        let mut suite = BoundSuite::issue_15(3, Class::KeepsLines);
        suite.cases.truncate(2);
        let err = linear_bound(&reference(), &suite).expect_err("objective outside the cases");
        assert!(err.to_string().contains("rod-opposing"), "{err}");
    }
}

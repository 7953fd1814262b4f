//! Node geometry (eq. 21): polar lever arms per core by nonlinear least squares.
//!
//! Each core k of a node has the paper's polar parameters (r_k, α_k), with lever arm
//! ℓx = r sin α, ℓz = z_c + r cos α (z_c the section centroid's z). The model reads
//! B = A(p)⁺Λ and κ' = hypot(B1, B2), φ' = atan2(B1, B2); the fit makes (κ', φ' − φ_t)
//! match the jig's (κ_gt, φ_gt). The residuals of one groove are, both in 1/mm,
//!
//! - κ' − κ_gt (radial), and
//! - κ_gt·wrap(φ' − φ_t − φ_gt) (tangential: a direction error at curvature κ moves B by
//!   κ times it),
//!
//! so that a straight groove, where the direction is undefined, weighs on the curvature
//! alone, and |B − B_gt|² ≈ the sum of their squares. The Jacobian is analytic: the
//! derivative of the pseudo-inverse (constant rank),
//! dB = −A⁺ dA B + A⁺A⁺ᵀ dAᵀ (Λ − AB) + (I − A⁺A) dAᵀ A⁺ᵀ B.
//!
//! # What in-plane grooves can fix
//!
//! In a groove at φ ∈ {0, π} the strain law gives Λ_k = K_ε κ ℓx_k: only the ℓx of each
//! core (r_k sin α_k) enters the data, two numbers s_k = K_ε ℓx_k per node whatever the
//! number of grooves (every groove is a multiple of the same vector). So at most two
//! combinations of the four parameters are fixed — the Jacobian has rank 2 of 4 — and
//! which two depends on the model:
//!
//! - without a temperature column A is square and A⁻¹Λ reproduces the groove exactly when
//!   ℓx_k = s_k/K_ε: the grooves fix ℓx_1 and ℓx_2; ℓz_1, ℓz_2 (r cos α) are free.
//! - with the common-mode column, B = A⁺Λ is the minimum-norm solution of 2 equations in
//!   3 unknowns. It equals (0, κ, t) exactly when K_ε ℓx_k + t = s_k for both cores and
//!   (0, 1, t) is orthogonal to A's null vector n = a_1 × a_2, i.e.
//!   (ℓz_1 − ℓz_2) + K_ε t D = 0 with D = ℓx_1 ℓz_2 − ℓx_2 ℓz_1. The grooves fix the
//!   differential arm ℓx_1 − ℓx_2 (the curvature scale) and, to first order at t = 0,
//!   (ℓz_1 − ℓz_2) − K_ε² D (ℓx_1 + ℓx_2)/2 (the direction): a common ℓx shift is read as
//!   temperature, and a difference of ℓz tilts φ' through the projection. Free: the common
//!   ℓz and the common-mode ℓx shift along the curve above.
//!
//! [`Identifiability`] reports this numerically: the singular values of the Jacobian with
//! respect to the lever arms (ℓx_k, ℓz_k) — in mm, and an orthogonal change of variables
//! from (r_k, r_k·α_k), so rank and condition are those of the polar fit with α measured
//! as arc — at the data and at ideal data (the strain law at the fitted arms, no noise),
//! whose rank is what the groove set can identify at best, and the fixed and free
//! combinations as unit vectors over (ℓx_1, ℓz_1, ℓx_2, ℓz_2, …).
//!
//! Grooves in a second direction (say 90°) bring ℓz into the data. Without a temperature
//! column that makes all four parameters identifiable. With it and two cores, no lever
//! arms reproduce an out-of-plane bend — the minimum-norm solution reads most of it as
//! temperature (a real twist moves φ' by only ~K_ε²ℓz² of itself) — and a fit only runs
//! off to lever arms of a millimetre that read nothing out of plane, so [`geometry`]
//! refuses such a jig ([`CalibrationError::Underdetermined`]); the node matrix fit
//! ([`crate::matrix`]) is the well-posed calibration for it.
//!
//! # Solver
//!
//! Levenberg–Marquardt (the `levenberg-marquardt` crate) over (r_k, α_k), with a weak pull
//! toward the starting lever arms so that, where the grooves leave combinations free, the
//! fit takes the lever arms nearest the start; then minimum-norm Gauss–Newton steps
//! without the pull, over the structurally fixed directions only, to remove the pull's
//! bias. An identifiable node ends at the plain least-squares optimum.

use bragg_model::math::{DMat, Vec2, wrap_angle};
use bragg_model::node_matrix::node_matrix;
use bragg_model::{LeverArmForm, Sensor, TemperatureModel};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::storage::Owned;
use nalgebra::{DVector, Dyn};

use crate::error::CalibrationError;
use crate::jig::{Jig, Truth};
use crate::linalg::{RightSvd, bending_matrix, canonical_sign, pseudo_inverse, right_svd};
use crate::{Calibration, Fitted, Kind, finish, set_lever_arms};

/// A core's lever arm in the paper's polar form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarArm {
    /// Index into the sensor's fibers.
    pub fiber: usize,
    /// r, mm (> 0).
    pub radius_mm: f64,
    /// Signed angle α = σ_k θ_k, rad, in (−π, π].
    pub angle_rad: f64,
}

impl PolarArm {
    /// The lever arm (ℓx, ℓz) = (r sin α, z_c + r cos α), mm.
    pub fn lever_arm(&self, centroid_z_mm: f64) -> Vec2 {
        let (s, c) = self.angle_rad.sin_cos();
        Vec2::new(self.radius_mm * s, centroid_z_mm + self.radius_mm * c)
    }

    /// The polar form of lever arm `arm`.
    pub fn from_lever_arm(fiber: usize, arm: Vec2, centroid_z_mm: f64) -> PolarArm {
        let dz = arm.y - centroid_z_mm;
        PolarArm {
            fiber,
            radius_mm: arm.x.hypot(dz),
            angle_rad: arm.x.atan2(dz),
        }
    }

    /// α in degrees (the description's `angle_deg`).
    pub fn angle_deg(&self) -> f64 {
        self.angle_rad.to_degrees()
    }
}

/// Standard errors of one core's polar parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarError {
    /// Of r, mm.
    pub radius_mm: f64,
    /// Of α, rad.
    pub angle_rad: f64,
}

/// A linear combination of a node's lever-arm coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Combination {
    /// Unit coefficients over [`Identifiability::names`] (ℓx_1, ℓz_1, ℓx_2, ℓz_2, …).
    pub coefficients: Vec<f64>,
    /// Its value at the fitted lever arms, mm.
    pub value_mm: f64,
    /// Its standard error, mm (fixed combinations with residual degrees of freedom only).
    pub standard_error_mm: Option<f64>,
}

/// What the grooves can and cannot fix at one node.
#[derive(Debug, Clone, PartialEq)]
pub struct Identifiability {
    /// Number of parameters (2 per core).
    pub parameters: usize,
    /// The coordinates the combinations run over: `ℓx[f1]`, `ℓz[f1]`, `ℓx[f2]`, …
    pub names: Vec<String>,
    /// Singular values of the Jacobian at the data, w.r.t. the lever arms (1/mm per mm).
    pub singular_values: Vec<f64>,
    /// Their numerical rank (σ > σ_max·10⁻⁹).
    pub rank: usize,
    /// σ_max/σ_min (infinite when rank-deficient).
    pub condition_number: f64,
    /// Singular values at ideal data (the strain law at the fitted arms, noise-free).
    pub structural_singular_values: Vec<f64>,
    /// Their rank: how many combinations these grooves can fix at best.
    pub structural_rank: usize,
    /// The combinations the grooves fix: the right singular vectors of the Jacobian at
    /// the data for its [`Identifiability::structural_rank`] largest singular values.
    pub fixed: Vec<Combination>,
    /// The combinations they leave free (the remaining right singular vectors): the fit
    /// keeps these at their starting values (to a second-order trace of the first
    /// stage's pull, ~10⁻⁷ mm).
    pub free: Vec<Combination>,
}

impl Identifiability {
    /// Are all parameters fixed by the grooves?
    pub fn is_identifiable(&self) -> bool {
        self.structural_rank == self.parameters
    }

    /// A combination written out, e.g. `+0.7071 ℓx[f1] −0.7071 ℓx[f2]` (terms below 10⁻³
    /// left out).
    pub fn describe(&self, c: &Combination) -> String {
        let mut out = String::new();
        for (a, name) in c.coefficients.iter().zip(&self.names) {
            if a.abs() >= 1e-3 {
                if !out.is_empty() {
                    out.push(' ');
                }
                out.push_str(&format!("{a:+.4} {name}"));
            }
        }
        out
    }
}

/// The geometry fit of one node.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometryFit {
    /// Where the fit started: the sensor's lever arms in polar form.
    pub start: Vec<PolarArm>,
    /// The fitted polar arms, fiber order.
    pub arms: Vec<PolarArm>,
    /// The fitted lever arms (ℓx, ℓz), mm.
    pub lever_arms: Vec<Vec2>,
    /// RMS of the residual vector (both kinds), 1/mm.
    pub residual_rms_per_mm: f64,
    /// The solver's termination reason.
    pub termination: String,
    /// Did the solver converge (to machine precision counts)?
    pub converged: bool,
    /// Residual evaluations used.
    pub evaluations: usize,
    /// Standard errors of (r, α) per core: σ̂²(JᵀJ)⁻¹ with σ̂² = SSR/(m − n); `None` when
    /// the parameters are not identifiable (infinite along the free combinations) or there
    /// are no residual degrees of freedom.
    pub standard_errors: Option<Vec<PolarError>>,
    /// Rank, condition and the fixed and free combinations.
    pub identifiability: Identifiability,
}

/// One groove as the fit sees it.
struct Sample {
    truth: Truth,
    strain: Vec<f64>,
}

/// B and its derivatives with respect to each core's ℓx and ℓz at one groove.
struct Linearised {
    b: [f64; 2],
    /// Per core: (dB/dℓx, dB/dℓz), first two components.
    d: Vec<([f64; 2], [f64; 2])>,
}

/// The node's model as a function of its lever arms.
#[derive(Clone, Copy)]
struct Model {
    k: f64,
    zc: f64,
    temperature: TemperatureModel,
    twist: f64,
}

impl Model {
    fn arms(&self, p: &[f64]) -> Vec<Vec2> {
        p.chunks_exact(2)
            .map(|rc| {
                let (s, c) = rc[1].sin_cos();
                Vec2::new(rc[0] * s, self.zc + rc[0] * c)
            })
            .collect()
    }

    /// B = A⁺Λ and dB per lever-arm coordinate for every strain vector.
    fn linearise<'a>(
        &self,
        arms: &[Vec2],
        strains: impl Iterator<Item = &'a [f64]>,
    ) -> Option<Vec<Linearised>> {
        let a = node_matrix(arms, self.k, self.temperature);
        let (m, nu) = a.shape();
        let p = pseudo_inverse(&a)?;
        let pa = &p * &a;
        let null = DMat::identity(nu, nu) - pa;
        let ppt = &p * p.transpose();
        // Row derivatives: d(row)/dℓx = (0, K, 0), d(row)/dℓz = (−K, 0, 0).
        let mut ax = DVector::zeros(nu);
        ax[1] = self.k;
        let mut az = DVector::zeros(nu);
        az[0] = -self.k;
        let (ppt_ax, ppt_az) = (&ppt * &ax, &ppt * &az);
        let (null_ax, null_az) = (&null * &ax, &null * &az);
        let mut out = Vec::new();
        for strain in strains {
            let lambda = DVector::from_column_slice(strain);
            let b = &p * &lambda;
            let r = &lambda - &a * &b;
            let w = p.transpose() * &b;
            let mut d = Vec::with_capacity(m);
            for c in 0..m {
                let col = p.column(c);
                let db = |arow: &DVector<f64>, ppt_a: &DVector<f64>, null_a: &DVector<f64>| {
                    let ab = arow.dot(&b);
                    let v = -col * ab + ppt_a * r[c] + null_a * w[c];
                    [v[0], v[1]]
                };
                d.push((db(&ax, &ppt_ax, &null_ax), db(&az, &ppt_az, &null_az)));
            }
            out.push(Linearised { b: [b[0], b[1]], d });
        }
        Some(out)
    }

    /// Residuals and their Jacobian w.r.t. the lever arms (ℓx_1, ℓz_1, …), from `lin`.
    fn residuals(&self, samples: &[Sample], lin: &[Linearised]) -> (DVector<f64>, DMat) {
        let n = lin.first().map_or(0, |l| 2 * l.d.len());
        let mut res = DVector::zeros(2 * samples.len());
        let mut jac = DMat::zeros(2 * samples.len(), n);
        for (g, (s, l)) in samples.iter().zip(lin).enumerate() {
            let [b1, b2] = l.b;
            let kappa = b1.hypot(b2);
            let phi = b1.atan2(b2) - self.twist;
            let kgt = s.truth.curvature_per_mm;
            res[2 * g] = kappa - kgt;
            res[2 * g + 1] = kgt * wrap_angle(phi - s.truth.direction_rad);
            if kappa > 0.0 {
                for (c, (dx, dz)) in l.d.iter().enumerate() {
                    for (col, db) in [(2 * c, dx), (2 * c + 1, dz)] {
                        jac[(2 * g, col)] = (b1 * db[0] + b2 * db[1]) / kappa;
                        jac[(2 * g + 1, col)] = kgt * (b2 * db[0] - b1 * db[1]) / (kappa * kappa);
                    }
                }
            }
        }
        (res, jac)
    }

    /// The Cartesian Jacobian taken to polar parameters (r_k, α_k).
    fn to_polar(p: &[f64], cart: &DMat) -> DMat {
        let mut out = DMat::zeros(cart.nrows(), cart.ncols());
        for (c, rc) in p.chunks_exact(2).enumerate() {
            let (s, co) = rc[1].sin_cos();
            let r = rc[0];
            for i in 0..cart.nrows() {
                let (jx, jz) = (cart[(i, 2 * c)], cart[(i, 2 * c + 1)]);
                out[(i, 2 * c)] = s * jx + co * jz;
                out[(i, 2 * c + 1)] = r * co * jx - r * s * jz;
            }
        }
        out
    }
}

/// The least-squares problem of one node for the Levenberg–Marquardt solver.
struct Problem<'a> {
    model: Model,
    samples: &'a [Sample],
    params: DVector<f64>,
    /// A weak pull toward these lever arms (ℓx_1, ℓz_1, …) with this weight, 1/mm²:
    /// residuals w·(ℓ − ℓ₀) appended to the data's.
    prior: Option<(Vec<f64>, f64)>,
}

impl Problem<'_> {
    fn evaluate(&self) -> Option<(DVector<f64>, DMat)> {
        let p = self.params.as_slice();
        let arms = self.model.arms(p);
        let lin = self
            .model
            .linearise(&arms, self.samples.iter().map(|s| s.strain.as_slice()))?;
        let (res, cart) = self.model.residuals(self.samples, &lin);
        let (res, cart) = match &self.prior {
            None => (res, cart),
            Some((start, w)) => {
                let (m, n) = cart.shape();
                let mut r = DVector::zeros(m + n);
                let mut j = DMat::zeros(m + n, n);
                r.rows_mut(0, m).copy_from(&res);
                j.view_mut((0, 0), (m, n)).copy_from(&cart);
                for (c, a) in arms.iter().enumerate() {
                    r[m + 2 * c] = w * (a.x - start[2 * c]);
                    r[m + 2 * c + 1] = w * (a.y - start[2 * c + 1]);
                    j[(m + 2 * c, 2 * c)] = *w;
                    j[(m + 2 * c + 1, 2 * c + 1)] = *w;
                }
                (r, j)
            }
        };
        Some((res, Model::to_polar(p, &cart)))
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.params.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.params.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        self.evaluate().map(|(r, _)| r)
    }

    fn jacobian(&self) -> Option<DMat> {
        self.evaluate().map(|(_, j)| j)
    }
}

/// Calibrate every node's polar lever arms (eq. 21) so that the model's (κ', φ' − φ_t)
/// match the grooves' ground truth, the sensing unit lying in the grooves alone.
///
/// Starts from the sensor's lever arms (any form) and writes the polar form. Nodes the
/// grooves cannot fully identify (in-plane grooves: rank 2 of 4) are still fitted — the
/// result reproduces the jig — with a note: of all lever arms that fit, the solver takes
/// those nearest to the start, so the free combinations keep their starting values; see
/// the module documentation for which combinations are fixed.
///
/// Fails with [`CalibrationError::Underdetermined`] for out-of-plane grooves on a node
/// with fewer cores than unknowns (two cores and the common-mode column).
pub fn geometry(
    sensor: &Sensor,
    jig: &Jig,
    validation: Option<&Jig>,
) -> Result<Calibration, CalibrationError> {
    jig.check_columns(sensor)?;
    let zc = sensor.section().properties.centroid.y;
    let mut calibrated = sensor.clone();
    let mut fitted = Vec::with_capacity(sensor.nodes().len());
    let mut notes = Vec::new();
    let out_of_plane = jig
        .observations()
        .iter()
        .any(|o| !o.groove.is_in_plane() && o.groove.curvature_per_mm() != 0.0);
    for (j, node) in sensor.nodes().iter().enumerate() {
        let unknowns = node.system().matrix.ncols();
        if out_of_plane && node.cores().len() < unknowns {
            return Err(CalibrationError::Underdetermined {
                node: node.id().to_owned(),
                cores: node.cores().len(),
                unknowns,
            });
        }
        let samples: Vec<Sample> = jig
            .observations()
            .iter()
            .map(|o| Sample {
                truth: o.groove.sensor_truth(),
                strain: jig.node_strain(o, j).to_vec(),
            })
            .collect();
        let model = Model {
            k: sensor.optics().strain_coefficient,
            zc,
            temperature: sensor.optics().temperature,
            twist: node.twist_offset_rad(),
        };
        let start: Vec<PolarArm> = node
            .cores()
            .iter()
            .map(|c| PolarArm::from_lever_arm(c.fiber(), c.lever_arm(), zc))
            .collect();
        let params = DVector::from_iterator(
            2 * start.len(),
            start.iter().flat_map(|a| [a.radius_mm, a.angle_rad]),
        );
        let start_arms: Vec<f64> = node
            .cores()
            .iter()
            .flat_map(|c| [c.lever_arm().x, c.lever_arm().y])
            .collect();
        let solved = solve(model, &samples, params, start_arms).map_err(|reason| {
            CalibrationError::Solver {
                node: node.id().to_owned(),
                reason,
            }
        })?;
        let converged =
            solved.projected && !matches!(solved.termination, TerminationReason::LostPatience);
        if !converged {
            notes.push(format!(
                "node `{}`: the solver stopped at its iteration limit before converging",
                node.id()
            ));
        }
        // Normalise to r > 0, α in (−π, π].
        let arms: Vec<PolarArm> = solved
            .params
            .as_slice()
            .chunks_exact(2)
            .zip(node.cores())
            .map(|(rc, core)| {
                let (r, a) = if rc[0] < 0.0 {
                    (-rc[0], rc[1] + std::f64::consts::PI)
                } else {
                    (rc[0], rc[1])
                };
                PolarArm {
                    fiber: core.fiber(),
                    radius_mm: r,
                    angle_rad: wrap_angle(a),
                }
            })
            .collect();
        let lever_arms: Vec<Vec2> = arms.iter().map(|a| a.lever_arm(zc)).collect();
        let names: Vec<String> = node
            .cores()
            .iter()
            .flat_map(|c| {
                let f = &sensor.fibers()[c.fiber()].id();
                [format!("ℓx[{f}]"), format!("ℓz[{f}]")]
            })
            .collect();
        let analysis = analyse(&model, &samples, &arms, &lever_arms, names).ok_or_else(|| {
            CalibrationError::Degenerate {
                node: node.id().to_owned(),
                why: "the fitted lever arms give no usable pseudo-inverse".to_owned(),
            }
        })?;
        if !analysis.identifiability.is_identifiable() {
            notes.push(format!(
                "node `{}`: these grooves fix {} of the {} lever-arm parameters (Jacobian rank {} of {}); the fit reproduces the jig with the lever arms nearest the starting ones, and the free combinations are not measured — add grooves in a second direction to fix them",
                node.id(),
                analysis.identifiability.structural_rank,
                analysis.identifiability.parameters,
                analysis.identifiability.structural_rank,
                analysis.identifiability.parameters
            ));
        }
        calibrated = set_lever_arms(calibrated, j, &lever_arms, LeverArmForm::Polar)?;
        fitted.push(Fitted::Geometry(GeometryFit {
            start,
            arms,
            lever_arms,
            residual_rms_per_mm: analysis.rms,
            termination: format!("{:?}", solved.termination),
            converged,
            evaluations: solved.evaluations,
            standard_errors: analysis.standard_errors,
            identifiability: analysis.identifiability,
        }));
    }
    finish(Kind::Geometry, calibrated, fitted, jig, validation, notes)
}

/// Weight of the pull toward the starting lever arms in the first stage, relative to the
/// largest singular value of the data Jacobian at the start: small enough to leave the
/// data in charge, large enough that the solver resolves the directions only it fixes.
const PRIOR_WEIGHT: f64 = 1e-2;

/// Largest number of runs of the first stage.
const RESTARTS: usize = 5;

/// Largest number of Gauss–Newton steps of the second stage.
const PROJECTION_STEPS: usize = 50;

/// The solver's outcome for one node.
struct Solved {
    /// (r_1, α_1, r_2, α_2, …).
    params: DVector<f64>,
    /// The Levenberg–Marquardt stage's termination.
    termination: TerminationReason,
    /// Its residual evaluations.
    evaluations: usize,
    /// Did the second stage converge?
    projected: bool,
}

/// Fit one node in two stages.
///
/// 1. Levenberg–Marquardt over the polar parameters, with a weak pull toward the
///    starting lever arms (residuals w·(ℓ − ℓ₀)). Among lever arms that fit the data
///    equally well it picks those nearest to the start; at its optimum ℓ − ℓ₀ has no
///    component along the Jacobian's null space.
/// 2. Gauss–Newton in lever-arm coordinates without the pull, each step the minimum-norm
///    solution over the Jacobian's `k` largest singular directions (k = the structural
///    rank), δ = −J_k⁺ r. It removes the pull's small bias from the fixed combinations;
///    minimum-norm steps have no component along the free ones, which stay where the
///    first stage put them. For an identifiable node it is a plain Gauss–Newton polish
///    of the least-squares optimum.
fn solve(
    model: Model,
    samples: &[Sample],
    params: DVector<f64>,
    start: Vec<f64>,
) -> Result<Solved, String> {
    let unusable = || "the lever arms give no usable pseudo-inverse".to_owned();
    let jacobian = |arms: &[Vec2]| -> Option<(DVector<f64>, DMat)> {
        let lin = model.linearise(arms, samples.iter().map(|s| s.strain.as_slice()))?;
        Some(model.residuals(samples, &lin))
    };
    let (_, cart) = jacobian(&model.arms(params.as_slice())).ok_or_else(unusable)?;
    let scale = right_svd(&cart)
        .and_then(|s| s.values.first().copied())
        .unwrap_or(0.0);
    // The pull's directions are weakly curved (weight² against the data's σ²): restart
    // the solver from its own result, with a fresh trust region, until it stops moving.
    let mut params = params;
    let mut evaluations = 0;
    let mut termination = TerminationReason::NoParameters;
    for _ in 0..RESTARTS {
        let (pulled, report) = LevenbergMarquardt::new().minimize(Problem {
            model,
            samples,
            params: params.clone(),
            prior: (scale > 0.0).then(|| (start.clone(), PRIOR_WEIGHT * scale)),
        });
        accept(&report.termination)?;
        evaluations += report.number_of_evaluations;
        termination = report.termination;
        let moved = (&pulled.params - &params).norm();
        params = pulled.params;
        if moved <= 1e-14 * params.norm() {
            break;
        }
    }
    let mut arms = model.arms(params.as_slice());
    let k = structural_rank(&model, samples, &arms).ok_or_else(unusable)?;
    // Minimum-norm Gauss–Newton steps over the k fixed directions; stop when the step is
    // at round-off or the residual no longer falls (the floor of the data's round-off),
    // keeping the best iterate.
    let mut projected = false;
    let (mut best, mut best_norm) = (arms.clone(), f64::INFINITY);
    for _ in 0..PROJECTION_STEPS {
        let (r, j) = jacobian(&arms).ok_or_else(unusable)?;
        let norm = r.norm();
        if norm < best_norm {
            (best, best_norm) = (arms.clone(), norm);
        } else {
            projected = true;
            break;
        }
        let svd = right_svd(&j).ok_or_else(unusable)?;
        let g = j.transpose() * &r;
        let x = DVector::from_iterator(2 * arms.len(), arms.iter().flat_map(|a| [a.x, a.y]));
        let mut step = DVector::zeros(x.len());
        for i in 0..k.min(svd.values.len()) {
            if svd.values[i] > 0.0 {
                let v = svd.v.column(i);
                step -= v * (v.dot(&g) / (svd.values[i] * svd.values[i]));
            }
        }
        if step.norm() <= 1e-15 + 1e-13 * x.norm() {
            projected = true;
            break;
        }
        let next = &x + &step;
        arms = next
            .as_slice()
            .chunks_exact(2)
            .map(|c| Vec2::new(c[0], c[1]))
            .collect();
    }
    let arms = best;
    let params = DVector::from_iterator(
        2 * arms.len(),
        arms.iter().flat_map(|a| {
            let p = PolarArm::from_lever_arm(0, *a, model.zc);
            [p.radius_mm, p.angle_rad]
        }),
    );
    Ok(Solved {
        params,
        termination,
        evaluations,
        projected,
    })
}

/// Strain ratios of ideal data: the strain law at lever arms `arms` for each groove's
/// ground truth, without temperature or noise.
fn ideal_strains(model: &Model, samples: &[Sample], arms: &[Vec2]) -> Vec<Vec<f64>> {
    let bending = bending_matrix(arms, model.k);
    samples
        .iter()
        .map(|s| {
            let [b1, b2] = s.truth.bending();
            (0..bending.nrows())
                .map(|k| bending[(k, 0)] * b1 + bending[(k, 1)] * b2)
                .collect()
        })
        .collect()
}

/// The Jacobian at ideal data, by SVD: what these grooves can fix at best.
fn structural_svd(model: &Model, samples: &[Sample], arms: &[Vec2]) -> Option<RightSvd> {
    let ideal = ideal_strains(model, samples, arms);
    let lin = model.linearise(arms, ideal.iter().map(Vec::as_slice))?;
    let (_, jac) = model.residuals(samples, &lin);
    right_svd(&jac)
}

fn structural_rank(model: &Model, samples: &[Sample], arms: &[Vec2]) -> Option<usize> {
    structural_svd(model, samples, arms).map(|s| s.rank())
}

/// Is a termination usable? Machine-precision stops count as converged.
fn accept(t: &TerminationReason) -> Result<(), String> {
    match t {
        t if t.was_successful() => Ok(()),
        TerminationReason::NoImprovementPossible(_) | TerminationReason::LostPatience => Ok(()),
        other => Err(format!("{other:?}")),
    }
}

struct Analysis {
    rms: f64,
    standard_errors: Option<Vec<PolarError>>,
    identifiability: Identifiability,
}

/// Residuals, standard errors and identifiability at the fitted arms.
fn analyse(
    model: &Model,
    samples: &[Sample],
    arms: &[PolarArm],
    lever_arms: &[Vec2],
    names: Vec<String>,
) -> Option<Analysis> {
    let n = 2 * arms.len();
    let lin = model.linearise(lever_arms, samples.iter().map(|s| s.strain.as_slice()))?;
    let (res, cart) = model.residuals(samples, &lin);
    let m = res.len();
    let ssr = res.norm_squared();
    let rms = (ssr / m as f64).sqrt();
    let empirical = right_svd(&cart)?;
    let structural = structural_svd(model, samples, lever_arms)?;
    let structural_rank = structural.rank();
    let sigma2 = (m > structural_rank).then(|| ssr / (m - structural_rank) as f64);
    let x = DVector::from_iterator(n, lever_arms.iter().flat_map(|a| [a.x, a.y]));
    let combination = |i: usize, with_error: bool| {
        let mut v: Vec<f64> = empirical.v.column(i).iter().copied().collect();
        canonical_sign(&mut v);
        let value = v.iter().zip(x.iter()).map(|(a, b)| a * b).sum();
        let standard_error = if with_error {
            sigma2.map(|s2| combination_error(&empirical, structural_rank, &v, s2))
        } else {
            None
        };
        Combination {
            coefficients: v,
            value_mm: value,
            standard_error_mm: standard_error,
        }
    };
    let fixed = (0..structural_rank).map(|i| combination(i, true)).collect();
    let free = (structural_rank..n)
        .map(|i| combination(i, false))
        .collect();
    let identifiable = structural_rank == n && empirical.rank() == n;
    let standard_errors = match (identifiable, sigma2) {
        (true, Some(s2)) => {
            let p: Vec<f64> = arms
                .iter()
                .flat_map(|a| [a.radius_mm, a.angle_rad])
                .collect();
            let polar = right_svd(&Model::to_polar(&p, &cart))?;
            let var = |i: usize| -> f64 {
                (0..n)
                    .map(|l| (polar.v[(i, l)] / polar.values[l]).powi(2))
                    .sum::<f64>()
                    * s2
            };
            Some(
                (0..arms.len())
                    .map(|c| PolarError {
                        radius_mm: var(2 * c).sqrt(),
                        angle_rad: var(2 * c + 1).sqrt(),
                    })
                    .collect(),
            )
        }
        _ => None,
    };
    Some(Analysis {
        rms,
        standard_errors,
        identifiability: Identifiability {
            parameters: n,
            names,
            rank: empirical.rank(),
            condition_number: empirical.condition_number(n),
            singular_values: empirical.values,
            structural_rank,
            structural_singular_values: structural.values,
            fixed,
            free,
        },
    })
}

/// Standard error of vᵀℓ from the SVD of the Jacobian at the data, truncated to its `k`
/// largest values (the noise-only directions beyond the structural rank left out).
fn combination_error(svd: &RightSvd, k: usize, v: &[f64], sigma2: f64) -> f64 {
    let var: f64 = (0..k.min(svd.values.len()))
        .filter(|&l| svd.values[l] > 0.0)
        .map(|l| {
            let dot: f64 = v.iter().enumerate().map(|(i, a)| a * svd.v[(i, l)]).sum();
            (dot / svd.values[l]).powi(2)
        })
        .sum();
    (sigma2 * var).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The analytic Jacobian against central differences, with and without the
    /// temperature column, on noisy-looking data (so every term of dB is exercised).
    #[test]
    fn analytic_jacobian_matches_finite_differences() {
        for temperature in [TemperatureModel::CommonMode, TemperatureModel::None] {
            let model = Model {
                k: 0.78,
                zc: 0.0955,
                temperature,
                twist: 0.01,
            };
            let samples: Vec<Sample> = [(0.03, 0.2), (-0.02, 1.9), (0.04, -1.0)]
                .iter()
                .map(|&(k, phi): &(f64, f64)| Sample {
                    truth: Truth {
                        curvature_per_mm: k.abs(),
                        direction_rad: phi,
                    },
                    strain: vec![1e-3 * k * 37.0, -2e-3 * k * 29.0 + 1e-5],
                })
                .collect();
            let p = [0.159, 1.06, 0.15, -1.0];
            let f = |p: &[f64]| -> (DVector<f64>, DMat) {
                let arms = model.arms(p);
                let lin = model
                    .linearise(&arms, samples.iter().map(|s| s.strain.as_slice()))
                    .expect("pinv");
                let (r, cart) = model.residuals(&samples, &lin);
                (r, Model::to_polar(p, &cart))
            };
            let (_, jac) = f(&p);
            for i in 0..4 {
                let h = 1e-6;
                let (mut up, mut down) = (p, p);
                up[i] += h;
                down[i] -= h;
                let numeric = (f(&up).0 - f(&down).0) / (2.0 * h);
                let scale = jac.column(i).norm().max(1e-12);
                let diff = (&numeric - jac.column(i)).norm();
                assert!(
                    diff < 1e-7 * scale,
                    "{temperature:?} parameter {i}: analytic {} numeric {numeric}",
                    jac.column(i)
                );
            }
        }
    }
}

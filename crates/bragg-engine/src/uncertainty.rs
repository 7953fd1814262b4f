//! Linearised uncertainty of a frame: how the interrogator's wavelength noise spreads the
//! reconstructed tip and centreline.
//!
//! With independent Gaussian noise of standard deviation σ on every wavelength, the
//! first-order covariance of any output vector y(λ) is
//!
//! ```text
//! Σ_y = σ²·J·Jᵀ,   J = ∂y/∂λ  (outputs × columns),
//! ```
//!
//! [`Engine::jacobian`] computes J for the tip, the tip tangent and angle and every
//! centreline point by **forward-mode differentiation**: steps 1–13 of the reference model
//! run once more on [`Dual`] numbers (a value plus its derivatives with respect to the
//! wavelengths: one lane per column, up to eight per pass, more columns in passes of
//! eight), the profile of step 11 is fitted by [`GenericCubic`], the same spline
//! equations as the engine's, with knots s'_j that are themselves duals — so the motion of
//! the nodes along the manipulator (D3) enters the derivatives exactly — and the
//! centreline is the same Euler–Maclaurin corrected trapezoid (planar; its derivatives
//! written out lane by lane, which halves the cost) or Bishop-frame / Simpson quadrature
//! (spatial) the engine uses, differentiated as it stands. J is therefore the derivative
//! of exactly what [`Engine::reconstruct`] computes, not of an idealised continuous model:
//! central differences of `reconstruct` agree to a few 1e-9 relative (their own error;
//! the tests require 1e-6). [`Engine::uncertainty`] turns it into a [`Spread`]; no finite
//! differences are taken outside the tests.
//!
//! **Mechanics plans.** Where the rod fit converged, the profile of step 11 is the rod's:
//! its Hermite pieces on duals, their derivatives those of the fitted parameters through
//! the fit's data (the nodes' curvature and arc duals), by the implicit-function theorem
//! at the MAP estimate (`mechanics::linearise`; docs/reference-model.md, "The mechanics
//! reconstruction"). A frame whose fit fell back is linearised on the interpolated
//! profile, which is the one it used.
//!
//! Scope and caveats:
//!
//! * The linearisation point is this frame, with the engine's current reference
//!   wavelengths ([`Engine::reference_nm`]); noise on the reference itself (a recorded
//!   straight reference is a mean of noisy frames too) is **not** included. Noise is
//!   independent per grating and the same σ for all.
//! * First order only: the spread is linear in σ. At σ ≈ 1 pm the neglected terms are
//!   tiny (the curvature noise is ~10⁻⁵ 1/mm against a nonlinearity scale of ~10⁻² 1/mm);
//!   a 4000-trial Monte Carlo on the reference sensor agrees within its own 1–2 % sampling
//!   error.
//! * **The friction-gain switch (step 6).** The gain jumps from C_p to C_n where the
//!   in-plane curvature k_j changes sign, so k_j = C(sign)·κ' cos φ has a kink there — at
//!   the straight pose, exactly — and no derivative. [`Engine::jacobian`] differentiates
//!   the branch the engine takes (C_p at exactly zero: the one-sided derivative).
//!   [`Engine::uncertainty`] instead uses, for each node, the slope whose square is the
//!   variance of the piecewise-linear gain under the node's own noise,
//!   Var(C(u)·u)/s² for u ~ N(κ'_j cos φ_j, s²), s the standard deviation of the in-plane
//!   term from the node's own columns (closed form in Φ and φ), which is C_p or C_n to
//!   within 10⁻¹⁵ once the node is more than 8 noise standard deviations from the switch
//!   and, at the straight pose, ≈ √((C_p² + C_n²)/2 − (C_p − C_n)²/2π). Nodes have disjoint
//!   columns, so their noises are independent and this gives the exact covariance of the
//!   kinked model there. At the straight pose the one-sided Jacobian would overstate the
//!   reference sensor's tip spread by about 17 %. Near (not at) a switch the spread is
//!   therefore not quite linear in σ.
//!   (Spatial manipulators: the same slope is applied to both curvature components; the
//!   out-of-plane component of a spatial node also *jumps* at the switch, which no
//!   linearisation represents.)

use bragg_compile::{Geometry, Mount, Plan};
use bragg_model::node_matrix::{helix_bending_factor, twist_rate_exact};
use bragg_numeric::Extrapolation;
use bragg_numeric::SplineError;
use bragg_numeric::dual::Dual;
use bragg_numeric::generic_spline::{GenericCubic, GenericJet};
use bragg_numeric::rotation::cis;

use crate::error::FrameError;
use crate::mechanics::{Linearised, MechanicsScratch};
use crate::run::Engine;

/// The linearised spread of one frame's shape under wavelength noise σ (see the
/// [module documentation](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct Spread {
    /// Covariance of the tip position (x, y, z), mm², in the manipulator frame {cm_p}.
    pub tip_covariance_mm2: [[f64; 3]; 3],
    /// √(trace of the tip covariance), mm: the RMS radial spread of the tip.
    pub tip_std_mm: f64,
    /// Per output point (the centreline grid, in order), √(trace of its covariance), mm.
    /// The first point is the fixed base: 0.
    pub point_std_mm: Vec<f64>,
    /// √(trace of the covariance of the tip's unit tangent), rad: the RMS angle by which
    /// the tip direction moves. For planar manipulators this is exactly the standard
    /// deviation of the tip angle θ(L).
    pub tip_angle_std_rad: f64,
}

/// ∂(outputs)/∂(wavelengths) of one frame, per nm; see [`Engine::jacobian`].
#[derive(Debug, Clone, PartialEq)]
pub struct Jacobian {
    /// Number of input columns m.
    pub columns: usize,
    /// Row k: ∂tip_k/∂λ_c, mm/nm, c = 0 … m − 1 (k = x, y, z).
    pub tip_mm_per_nm: [Vec<f64>; 3],
    /// Row k: ∂t_k/∂λ_c of the tip's unit tangent, 1/nm.
    pub tip_tangent_per_nm: [Vec<f64>; 3],
    /// ∂(tip angle)/∂λ_c, rad/nm. Planar: of θ(L). Spatial: of the angle between the tip
    /// and base tangents, which has no derivative at a straight tip (NaN there; use the
    /// tangent rows instead).
    pub tip_angle_rad_per_nm: Vec<f64>,
    /// Centreline: entry `i·m + c` is ∂p_i/∂λ_c, mm/nm, for output point i.
    pub centerline_mm_per_nm: Vec<[f64; 3]>,
}

impl Jacobian {
    /// Zeros; with `points` false the centreline rows are left empty (a spread needs only
    /// their squares, summed as the chunks come: O(columns + samples) where the rows are
    /// O(columns × samples)).
    fn zeros(columns: usize, samples: usize, points: bool) -> Self {
        let row = || vec![0.0; columns];
        Jacobian {
            columns,
            tip_mm_per_nm: [row(), row(), row()],
            tip_tangent_per_nm: [row(), row(), row()],
            tip_angle_rad_per_nm: row(),
            centerline_mm_per_nm: vec![[0.0; 3]; if points { columns * samples } else { 0 }],
        }
    }

    /// ∂p_i/∂λ_c of output point `i`, mm/nm.
    pub fn point(&self, i: usize, column: usize) -> [f64; 3] {
        self.centerline_mm_per_nm[i * self.columns + column]
    }

    /// The spread for noise σ (nm) on every column: σ²·J·Jᵀ for the tip, √trace per point.
    pub fn spread(&self, sigma_nm: f64) -> Spread {
        let m = self.columns;
        let squares: Vec<f64> = self
            .centerline_mm_per_nm
            .chunks(m.max(1))
            .map(|point| point.iter().flat_map(|p| p.iter()).map(|g| g * g).sum())
            .collect();
        self.spread_with(sigma_nm, &squares)
    }

    /// [`spread`](Self::spread) with each point's Σ_c |∂p_i/∂λ_c|² given.
    fn spread_with(&self, sigma_nm: f64, point_squares: &[f64]) -> Spread {
        let var = sigma_nm * sigma_nm;
        let mut tip = [[0.0; 3]; 3];
        for (a, row) in tip.iter_mut().enumerate() {
            for (b, value) in row.iter_mut().enumerate() {
                let dot: f64 = self.tip_mm_per_nm[a]
                    .iter()
                    .zip(&self.tip_mm_per_nm[b])
                    .map(|(p, q)| p * q)
                    .sum();
                *value = var * dot;
            }
        }
        let squares = |rows: &[Vec<f64>; 3]| -> f64 {
            rows.iter().flat_map(|r| r.iter()).map(|g| g * g).sum()
        };
        let point_std_mm = point_squares.iter().map(|s| sigma_nm * s.sqrt()).collect();
        Spread {
            tip_covariance_mm2: tip,
            tip_std_mm: (tip[0][0] + tip[1][1] + tip[2][2]).sqrt(),
            point_std_mm,
            tip_angle_std_rad: sigma_nm * squares(&self.tip_tangent_per_nm).sqrt(),
        }
    }
}

/// How much independent wavelength noise moves a layout's reconstruction: the spread of
/// the straight frame (the reference wavelengths themselves) under σ = 1 pm on every
/// grating — a figure that compares layouts whatever their lever arms, node count or
/// temperature model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseGain {
    /// RMS radial tip spread, mm per pm.
    pub tip_mm_per_pm: f64,
    /// RMS angle by which the tip direction moves, degrees per pm.
    pub tip_angle_deg_per_pm: f64,
    /// The largest RMS spread of any centreline point, mm per pm.
    pub max_point_mm_per_pm: f64,
}

impl Engine {
    /// The layout's [`NoiseGain`]: the linearised spread at the straight frame for 1 pm of
    /// noise (the spread is linear in σ). Errors only if the reference frame itself is
    /// rejected, which a validated plan excludes.
    pub fn noise_gain(&mut self) -> Result<NoiseGain, FrameError> {
        let straight = self.reference_nm().to_vec();
        let spread = self.uncertainty(&straight, 1.0)?;
        Ok(NoiseGain {
            tip_mm_per_pm: spread.tip_std_mm,
            tip_angle_deg_per_pm: spread.tip_angle_std_rad.to_degrees(),
            max_point_mm_per_pm: spread.point_std_mm.iter().copied().fold(0.0, f64::max),
        })
    }
}

/// How the friction gain's derivative is taken.
#[derive(Clone, Copy)]
enum GainSlope {
    /// The gain of the branch the engine takes.
    Branch,
    /// The noise-averaged slope for this σ (nm); see the module documentation.
    NoiseAveraged(f64),
}

impl Engine {
    /// The Jacobian of this frame's tip, tip tangent, tip angle and centreline with respect
    /// to the input wavelengths, by forward-mode differentiation of the pipeline at this
    /// frame (with the current reference wavelengths held fixed).
    ///
    /// Rejects exactly the frames [`reconstruct`](Self::reconstruct) rejects (it runs it
    /// first, so [`frame`](Self::frame) holds this frame afterwards). At a node's friction
    /// gain switch the derivative is one-sided (the branch `reconstruct` takes). Allocates.
    pub fn jacobian(&mut self, wavelengths_nm: &[f64]) -> Result<Jacobian, FrameError> {
        self.reconstruct(wavelengths_nm)?;
        let rod = self.mechanics_linearised();
        linearise(
            self.plan(),
            self.reference_nm(),
            wavelengths_nm,
            GainSlope::Branch,
            self.frame().active_nodes,
            rod.as_ref(),
            None,
        )
    }

    /// The linearised spread of this frame's tip and centreline under independent
    /// Gaussian wavelength noise of `sigma_pm` picometres on every grating: Σ = σ²·J·Jᵀ
    /// with J from [`jacobian`](Self::jacobian), except that within a few σ of a node's
    /// friction-gain switch its slope is noise-averaged (see the
    /// [module documentation](crate::uncertainty)). Noise on the reference wavelengths is
    /// not included.
    ///
    /// Errors: those of [`reconstruct`](Self::reconstruct), and
    /// [`FrameError::BadNoise`] for a σ that is not finite and non-negative.
    pub fn uncertainty(
        &mut self,
        wavelengths_nm: &[f64],
        sigma_pm: f64,
    ) -> Result<Spread, FrameError> {
        if !(sigma_pm.is_finite() && sigma_pm >= 0.0) {
            return Err(FrameError::BadNoise { sigma_pm });
        }
        let sigma_nm = sigma_pm * 1e-3;
        self.reconstruct(wavelengths_nm)?;
        let rod = self.mechanics_linearised();
        let mut squares = Vec::new();
        let jacobian = linearise(
            self.plan(),
            self.reference_nm(),
            wavelengths_nm,
            GainSlope::NoiseAveraged(sigma_nm),
            self.frame().active_nodes,
            rod.as_ref(),
            Some(&mut squares),
        )?;
        Ok(jacobian.spread_with(sigma_nm, &squares))
    }
}

/// Steps 1–13 on duals, one chunk of columns at a time. The frame has passed
/// `reconstruct`, so the checks there hold; `active` is how many nodes it found on the
/// flexible segment (a locally constant choice, so its derivative is that of the branch).
fn linearise(
    plan: &Plan,
    reference_nm: &[f64],
    wavelengths_nm: &[f64],
    slope: GainSlope,
    active: usize,
    rod: Option<&Linearised>,
    squares: Option<&mut Vec<f64>>,
) -> Result<Jacobian, FrameError> {
    // Gradient width: the column count rounded up to an even number (whole SIMD pairs),
    // chunks of eight beyond that.
    let (p, r, w) = (plan, reference_nm, wavelengths_nm);
    match plan.columns().len() {
        0..=2 => linearise_in::<2>(p, r, w, slope, active, rod, squares),
        3..=4 => linearise_in::<4>(p, r, w, slope, active, rod, squares),
        5..=6 => linearise_in::<6>(p, r, w, slope, active, rod, squares),
        _ => linearise_in::<8>(p, r, w, slope, active, rod, squares),
    }
}

#[allow(clippy::too_many_arguments)]
fn linearise_in<const N: usize>(
    plan: &Plan,
    reference_nm: &[f64],
    wavelengths_nm: &[f64],
    slope: GainSlope,
    active: usize,
    rod: Option<&Linearised>,
    squares: Option<&mut Vec<f64>>,
) -> Result<Jacobian, FrameError> {
    let m = plan.columns().len();
    let mut jacobian = Jacobian::zeros(m, plan.samples().get(), squares.is_none());
    let mut work = Work::<N>::new(plan);
    let mut squares = squares;
    if let Some(sq) = squares.as_deref_mut() {
        sq.clear();
        sq.resize(plan.samples().get(), 0.0);
    }
    for start in (0..m).step_by(N) {
        work.run(
            plan,
            reference_nm,
            wavelengths_nm,
            start,
            slope,
            active,
            rod,
        )?;
        work.store(start, m, &mut jacobian, squares.as_deref_mut());
    }
    Ok(jacobian)
}

/// Scratch and results of one chunk.
struct Work<const N: usize> {
    ratio: Vec<Dual<N>>,
    curvature: Vec<[Dual<N>; 2]>,
    along: Vec<Dual<N>>,
    arc: Vec<Dual<N>>,
    /// The nodes' sensor arc positions (constants) and the spline of the channel
    /// curvature over them (`Engine::manipulator_nodes`).
    sensor_arcs: Vec<Dual<N>>,
    sensor_profile: GenericCubic<Dual<N>>,
    order: Vec<usize>,
    knots: Vec<Dual<N>>,
    values: Vec<Dual<N>>,
    values_z: Vec<Dual<N>>,
    profile: GenericCubic<Dual<N>>,
    /// The profile's value at its last knot (a constant extrapolation's).
    profile_last: Dual<N>,
    profile_z: GenericCubic<Dual<N>>,
    /// Per node: the twist rate (0 where not estimated), and its profile.
    twist: Vec<Dual<N>>,
    profile_twist: GenericCubic<Dual<N>>,
    /// Output grid s' = i·h, ends exact (as the engine's).
    grid: Vec<f64>,
    /// Midpoint-refined grid (spatial).
    half_grid: Vec<f64>,
    points: Vec<[Dual<N>; 3]>,
    tip_tangent: [Dual<N>; 3],
    tip_angle: Dual<N>,
}

impl<const N: usize> Work<N> {
    fn new(plan: &Plan) -> Self {
        let n = plan.nodes().len();
        let points = 2 * plan.samples().get() - 1;
        let half_step = 0.5 * plan.step_mm();
        let mut half_grid: Vec<f64> = (0..points).map(|i| i as f64 * half_step).collect();
        half_grid[points - 1] = plan.length_mm();
        let grid: Vec<f64> = half_grid.iter().step_by(2).copied().collect();
        let zero = Dual::<N>::constant(0.0);
        Work {
            ratio: vec![zero; plan.columns().len()],
            curvature: vec![[zero; 2]; n],
            along: vec![zero; n],
            arc: vec![zero; n],
            sensor_arcs: plan
                .nodes()
                .iter()
                .map(|node| Dual::<N>::constant(node.arc_position_mm()))
                .collect(),
            sensor_profile: GenericCubic::with_capacity(n),
            order: (0..n).collect(),
            knots: vec![zero; n],
            values: vec![zero; n],
            values_z: vec![zero; n],
            // With mechanics the profile is the fitted rod's, on the frame's grid.
            profile: GenericCubic::with_capacity(
                plan.mechanics()
                    .map_or(n, |m| n.max(MechanicsScratch::profile_capacity(m, n))),
            ),
            profile_last: zero,
            profile_z: GenericCubic::with_capacity(n),
            twist: vec![zero; n],
            profile_twist: GenericCubic::with_capacity(n),
            grid,
            half_grid,
            points: vec![[zero; 3]; plan.samples().get()],
            tip_tangent: [zero; 3],
            tip_angle: zero,
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn run(
        &mut self,
        plan: &Plan,
        reference_nm: &[f64],
        wavelengths_nm: &[f64],
        start: usize,
        slope: GainSlope,
        active: usize,
        rod: Option<&Linearised>,
    ) -> Result<(), FrameError> {
        // Step 1: Λ = (λ − λ₀)/λ₀, lane c − start seeded with ∂Λ_c/∂λ_c = 1/λ₀.
        for (c, r) in self.ratio.iter_mut().enumerate() {
            let inv = 1.0 / reference_nm[c];
            let value = (wavelengths_nm[c] - reference_nm[c]) * inv;
            *r = Dual::<N>::variable(value, c.wrapping_sub(start)).chain(value, inv);
        }
        // Steps 3–7.
        for (j, node) in plan.nodes().iter().enumerate() {
            let ratio = &self.ratio[node.columns()];
            let m = ratio.len();
            let refs = &self.ratio[plan.reference_columns()];
            let n_ref = refs.len();
            let row = |r: usize| -> Dual<N> {
                let mut sum = Dual::<N>::constant(0.0);
                for (p, l) in node.pseudo_inverse()[r * m..(r + 1) * m].iter().zip(ratio) {
                    sum += *p * *l;
                }
                // `reference_grating`: the reference columns' part of the solve map.
                if n_ref > 0 {
                    for (p, l) in node.reference_map()[r * n_ref..(r + 1) * n_ref]
                        .iter()
                        .zip(refs)
                    {
                        sum += *p * *l;
                    }
                }
                sum
            };
            let (b1, b2) = (row(0), row(1));
            // `Engine::node_states`: the exact twist rate and the helix's bending factor.
            self.twist[j] = if node.twist() {
                let linear = row(node.unknowns() - 1);
                let [r, w, _] = node.twist_helix();
                let (tau, slope) = twist_rate_exact(linear.value, r, w);
                linear.chain(tau, slope)
            } else {
                Dual::<N>::constant(0.0)
            };
            let (b1, b2) = if node.twist() {
                let [_, w, length] = node.twist_helix();
                let tau = self.twist[j];
                let (f, df) = helix_bending_factor(w, tau.value, length);
                let f = tau.chain(f, df);
                (b1 * f, b2 * f)
            } else {
                (b1, b2)
            };
            let in_plane = b2 * node.twist_cos() + b1 * node.twist_sin();
            let out_of_plane = b1 * node.twist_cos() - b2 * node.twist_sin();
            let gain = if in_plane.value >= 0.0 {
                node.gain_positive()
            } else {
                node.gain_negative()
            };
            let factor = match slope {
                GainSlope::Branch => gain,
                GainSlope::NoiseAveraged(sigma_nm) => {
                    // Standard deviation of the in-plane term from this node's columns.
                    let c0 = node.columns().start;
                    let mut var = 0.0;
                    for i in 0..m {
                        let d = (node.pseudo_inverse()[m + i] * node.twist_cos()
                            + node.pseudo_inverse()[i] * node.twist_sin())
                            / reference_nm[c0 + i];
                        var += d * d;
                    }
                    let r0 = plan.reference_columns().start;
                    for i in 0..n_ref {
                        let d = (node.reference_map()[n_ref + i] * node.twist_cos()
                            + node.reference_map()[i] * node.twist_sin())
                            / reference_nm[r0 + i];
                        var += d * d;
                    }
                    let s = sigma_nm * var.sqrt();
                    noise_averaged_gain(
                        in_plane.value / s,
                        node.gain_positive(),
                        node.gain_negative(),
                    )
                }
            };
            let k = [
                in_plane.chain(gain * in_plane.value, factor),
                out_of_plane.chain(gain * out_of_plane.value, factor),
            ];
            self.curvature[j] = k;
            self.along[j] = match plan.geometry() {
                Geometry::Planar => k[0],
                Geometry::Spatial {
                    channel_cos,
                    channel_sin,
                } => k[0] * channel_cos + k[1] * channel_sin,
            };
        }
        // Steps 9–10, over the nodes `reconstruct` found on the flexible segment.
        let d = plan.offset_mm();
        let sliding = plan.mount() == Mount::TipFixedSliding;
        let mut hint = 0;
        let base = if sliding {
            let fitted = self.sensor_profile.fit(
                plan.interpolation(),
                plan.extrapolation(),
                &self.sensor_arcs[..active],
                &self.along[..active],
            );
            if fitted.is_err() {
                // `reconstruct` fitted the same values; only an overflowing derivative
                // can get here.
                return Err(FrameError::ArcOrder { node: 0 });
            }
            self.sensor_profile.jet(0.0, &mut hint).integral
        } else {
            Dual::<N>::constant(0.0)
        };
        for j in 0..active {
            let stretch = 1.0 + d * self.along[j];
            let s = plan.nodes()[j].arc_position_mm();
            let s_cm = if sliding {
                let integral = self.sensor_profile.jet(s, &mut hint).integral - base;
                s + d * integral
            } else {
                Dual::<N>::constant(s)
            };
            self.arc[j] = plan.length_mm() - s_cm;
            let k = self.curvature[j];
            self.curvature[j] = match plan.geometry() {
                Geometry::Planar => [k[0] / stretch, Dual::<N>::constant(0.0)],
                Geometry::Spatial { .. } => [k[0] / stretch, k[1] / stretch],
            };
        }
        // Step 11.
        let arc = &self.arc;
        self.order.clear();
        self.order.extend((0..active).rev());
        for i in 1..self.order.len() {
            let mut p = i;
            while p > 0 && arc[self.order[p - 1]].value > arc[self.order[p]].value {
                self.order.swap(p - 1, p);
                p -= 1;
            }
        }
        for (i, &j) in self.order.iter().enumerate() {
            self.knots[i] = self.arc[j];
            self.values[i] = self.curvature[j][0];
            self.values_z[i] = self.curvature[j][1];
        }
        let (kind, extrapolation) = (plan.interpolation(), plan.extrapolation());
        if plan.twist() {
            // `Engine::untwist`: the curvature vectors into the manipulator's frame, turned
            // by ψ_j = −∫₀^{s'_j} τ (the knots are fixed: twist needs no channel offset).
            for (i, &j) in self.order.iter().enumerate() {
                self.values[i] = self.twist[j];
            }
            if self
                .profile_twist
                .fit(
                    kind,
                    extrapolation,
                    &self.knots[..active],
                    &self.values[..active],
                )
                .is_err()
            {
                return Err(FrameError::ArcOrder { node: 0 });
            }
            let mut hint = 0;
            let base = self.profile_twist.jet(0.0, &mut hint).integral;
            for (i, &j) in self.order.iter().enumerate() {
                let at = self
                    .profile_twist
                    .jet(self.knots[i].value, &mut hint)
                    .integral;
                let psi = base - at;
                let (sin, cos) = psi.value.sin_cos();
                let (s, c) = (psi.chain(sin, cos), psi.chain(cos, -sin));
                let [k1, k2] = self.curvature[j];
                self.curvature[j] = [k1 * c + k2 * s, k2 * c - k1 * s];
                self.values[i] = self.curvature[j][0];
                self.values_z[i] = self.curvature[j][1];
            }
        }
        let spatial = matches!(plan.geometry(), Geometry::Spatial { .. });
        if let Some(rod) = rod {
            // The mechanics fit converged: the profile is the rod's, its derivatives those
            // of the fitted parameters through the fit's data (`mechanics::linearise`).
            if rod.nodes != active {
                return Err(FrameError::ArcOrder { node: 0 });
            }
            let fitted = self.fit_rod(rod, active).is_ok();
            if !fitted {
                return Err(FrameError::ArcOrder { node: 0 });
            }
            self.integrate_planar(plan);
            return Ok(());
        }
        self.profile_last = self.values[active - 1];
        let fitted = self
            .profile
            .fit(
                kind,
                extrapolation,
                &self.knots[..active],
                &self.values[..active],
            )
            .is_ok()
            && (!spatial
                || self
                    .profile_z
                    .fit(
                        kind,
                        extrapolation,
                        &self.knots[..active],
                        &self.values_z[..active],
                    )
                    .is_ok());
        if !fitted {
            // `reconstruct` accepted the same knots and values; only a derivative that
            // overflows can get here.
            return Err(FrameError::ArcOrder { node: 0 });
        }
        if spatial {
            self.integrate_spatial(plan);
        } else {
            self.integrate_planar(plan);
        }
        Ok(())
    }

    /// The rod's Hermite pieces on duals: each end value and slope plus
    /// Σ_v ∂end/∂v · dv, with dv = Σ_j ∂v/∂κ_j·dκ_j + ∂v/∂s'_j·ds'_j from the nodes'
    /// curvature and arc duals (their gradients only: the values are the fit's).
    fn fit_rod(&mut self, rod: &Linearised, active: usize) -> Result<(), SplineError> {
        let zero = Dual::<N>::constant(0.0);
        let grad = |d: Dual<N>| d - Dual::<N>::constant(d.value);
        let mut dv = vec![zero; rod.params];
        for (v, dv) in dv.iter_mut().enumerate() {
            for j in 0..active {
                *dv += grad(self.values[j]) * rod.dv_dvalue[v * rod.nodes + j]
                    + grad(self.knots[j]) * rod.dv_dknot[v * rod.nodes + j];
            }
        }
        let arcs: Vec<Dual<N>> = rod.arcs.iter().map(|&a| Dual::<N>::constant(a)).collect();
        let ends: Vec<[Dual<N>; 4]> = rod
            .ends
            .iter()
            .enumerate()
            .map(|(g, e)| {
                std::array::from_fn(|c| {
                    let mut x = Dual::<N>::constant(e[c]);
                    for (v, &d) in dv.iter().enumerate() {
                        x += d * rod.dends[g * rod.params + v][c];
                    }
                    x
                })
            })
            .collect();
        self.profile_last = ends[ends.len() - 1][1];
        self.profile
            .fit_hermite(Extrapolation::Extend, &arcs, &ends)
    }

    /// Steps 12–13, planar: `Engine::integrate_planar`'s Euler–Maclaurin corrected
    /// trapezoid with f = e^{iθ} carried by the same small-angle steps, and its
    /// derivatives written out lane by lane (forward mode by hand: this loop is most of
    /// the cost, and dual numbers would spend it on products whose value parts are
    /// already known). With ∂f = i·f·∂θ, f' = iκ·f and f‴ = g·f, g = −3κκ' + i(κ'' − κ³):
    ///
    /// ```text
    /// ∂f' = i·f·(∂κ + iκ·∂θ)
    /// ∂f‴ = (∂g + i·g·∂θ)·f,   ∂g = −3(κ'·∂κ + κ·∂κ') + i(∂κ'' − 3κ²·∂κ)
    /// ```
    ///
    /// and the profile's θ, κ, κ', κ'' and their derivatives come from [`Walker`].
    fn integrate_planar(&mut self, plan: &Plan) {
        let h = plan.step_mm();
        let c2 = h * h / 12.0;
        let c4 = h * h * h * h / 720.0;
        let constant = plan.extrapolation() == Extrapolation::Constant;
        let mut walker = Walker::new(&self.profile, self.profile_last, constant);
        // The engine's f' and f‴ of f = (c, s), values only.
        let ends = |k: f64, slope: f64, curvature: f64, c: f64, s: f64| {
            let (a, b) = (-3.0 * k * slope, curvature - k * k * k);
            ((-k * s, k * c), (a * c - b * s, a * s + b * c))
        };
        let first = walker.at(self.grid[0]);
        let (base, d_base) = (first.value[0], first.grad[0]);
        let (d1_0, d3_0) = ends(first.value[1], first.value[2], first.value[3], 1.0, 0.0);
        // ∂f'_0 = (0, ∂κ_0) and ∂f‴_0 = (∂a_0, ∂b_0): θ_0 ≡ 0, f_0 = 1.
        let mut g1_0 = [0.0; N];
        let mut g3_0 = [[0.0; N]; 2];
        {
            let [_, k, k1, _] = first.value;
            let [_, dk, dk1, dk2] = &first.grad;
            for l in 0..N {
                g1_0[l] = dk[l];
                g3_0[0][l] = -3.0 * (k1 * dk[l] + k * dk1[l]);
                g3_0[1][l] = dk2[l] - 3.0 * k * k * dk[l];
            }
        }
        let (mut cos_t, mut sin_t) = (1.0_f64, 0.0_f64);
        let (mut sum_c, mut sum_s) = (0.5, 0.0);
        let (mut g_sum_c, mut g_sum_s) = ([0.0; N], [0.0; N]);
        let mut theta_prev = 0.0;
        let mut d_theta = [0.0; N];
        let zero = Dual::<N>::constant(0.0);
        self.points[0] = [zero; 3];
        for i in 1..self.grid.len() {
            let point = walker.at(self.grid[i]);
            let [integral, k, k1, k2] = point.value;
            let theta = integral - base;
            let (c, s) = cis(theta - theta_prev);
            (cos_t, sin_t) = (cos_t * c - sin_t * s, sin_t * c + cos_t * s);
            sum_c += cos_t;
            sum_s += sin_t;
            let (d1, d3) = ends(k, k1, k2, cos_t, sin_t);
            let y = h * (sum_c - 0.5 * cos_t) - c2 * (d1.0 - d1_0.0) + c4 * (d3.0 - d3_0.0);
            let x = h * (sum_s - 0.5 * sin_t) - c2 * (d1.1 - d1_0.1) + c4 * (d3.1 - d3_0.1);
            let (c, s) = (cos_t, sin_t);
            let (a, b) = (-3.0 * k * k1, k2 - k * k * k);
            // i·g·f's real and imaginary parts per unit ∂θ, negated and as is.
            let (ga, gb) = (a * s + b * c, a * c - b * s);
            let three_k2 = 3.0 * k * k;
            let [da, dk, dk1, dk2] = &point.grad;
            let (mut gx, mut gy) = ([0.0; N], [0.0; N]);
            for l in 0..N {
                let dt = da[l] - d_base[l];
                d_theta[l] = dt;
                g_sum_c[l] -= s * dt;
                g_sum_s[l] += c * dt;
                let f1_re = -(dk[l] * s + k * c * dt);
                let f1_im = dk[l] * c - k * s * dt;
                let d_a = -3.0 * (k1 * dk[l] + k * dk1[l]);
                let d_b = dk2[l] - three_k2 * dk[l];
                let f3_re = d_a * c - d_b * s - ga * dt;
                let f3_im = d_a * s + d_b * c + gb * dt;
                gy[l] = h * (g_sum_c[l] + 0.5 * s * dt) - c2 * f1_re + c4 * (f3_re - g3_0[0][l]);
                gx[l] = h * (g_sum_s[l] - 0.5 * c * dt) - c2 * (f1_im - g1_0[l])
                    + c4 * (f3_im - g3_0[1][l]);
            }
            self.points[i] = [
                Dual { value: x, grad: gx },
                Dual { value: y, grad: gy },
                zero,
            ];
            theta_prev = theta;
        }
        let theta = Dual {
            value: theta_prev,
            grad: d_theta,
        };
        self.tip_tangent = [theta.chain(sin_t, cos_t), theta.chain(cos_t, -sin_t), zero];
        self.tip_angle = theta;
    }

    /// Steps 12–13, spatial, point by point on duals: the frame (N₁, T, N₂) advanced over
    /// each output step by the sixth-order Magnus rotation from the profiles' jets, the
    /// position by the Euler–Maclaurin corrected trapezoidal rule on T. This is the walk
    /// `Engine::integrate_spatial` used before its Taylor series (crate::spatial); the two
    /// agree within 3e-11 mm at 351 samples (both within that of an RK4 reference), far
    /// below what the derivatives are used for (spreads of micrometres and more).
    fn integrate_spatial(&mut self, plan: &Plan) {
        let h = plan.step_mm();
        let zero = Dual::<N>::constant(0.0);
        let one = Dual::<N>::constant(1.0);
        let (mut hint, mut hint_z) = (0, 0);
        let (c2, c4) = (h * h / 12.0, h * h * h * h / 720.0);
        let h3 = h * h * h;
        let h5 = h3 * h * h;
        // −h²/12·β₁ + h⁴/720·β₃ in (N₁, T, N₂), and the jet, at grid point q.
        let body = |q: usize, hint: &mut usize, hint_z: &mut usize| {
            let x = self.half_grid[2 * q];
            let (j1, j2) = (self.profile.jet(x, hint), self.profile_z.jet(x, hint_z));
            let kk = j1.value * j1.value + j2.value * j2.value;
            let c = [
                c4 * (j1.curvature - j1.value * kk) - c2 * j1.value,
                -3.0 * c4 * (j1.value * j1.slope + j2.value * j2.slope),
                c4 * (j2.curvature - j2.value * kk) - c2 * j2.value,
            ];
            (j1, j2, c)
        };
        let (mut prev1, mut prev2, c0) = body(0, &mut hint, &mut hint_z);
        let mut t = [zero, one, zero];
        let mut n1 = [one, zero, zero];
        let mut n2 = [zero, zero, one];
        // p_i = h·(Σ_{k≤i} T_k − (T_0 + T_i)/2) + R_i·c_i − R_0·c_0.
        let mut sum = [0.5 * t[0], 0.5 * t[1], 0.5 * t[2]];
        self.points[0] = [zero; 3];
        for i in 1..self.points.len() {
            let (j1, j2, c) = body(i, &mut hint, &mut hint_z);
            let coefficients = |b: &GenericJet<Dual<N>>, a: &GenericJet<Dual<N>>| {
                let a3 = (b.curvature - a.curvature) * (1.0 / (6.0 * h));
                let a2 = 0.25 * (b.curvature + a.curvature);
                let a1 = (b.value - a.value) * (1.0 / h) - 0.25 * h * h * a3;
                let a0 = 0.5 * (b.value + a.value) - 0.25 * h * h * a2;
                [a0, a1, a2, a3]
            };
            let (pc, rc) = (coefficients(&j1, &prev1), coefficients(&j2, &prev2));
            let tt = |i: usize, j: usize| pc[j] * rc[i] - pc[i] * rc[j];
            let (t01, t02, t03, t12, t23) = (tt(0, 1), tt(0, 2), tt(0, 3), tt(1, 2), tt(2, 3));
            let (i1, i2) = (j1.integral - prev1.integral, j2.integral - prev2.integral);
            let (u0, u1) = (h5 / 360.0 * t02, -h5 / 240.0 * t01);
            let kk0 = pc[0] * pc[0] + rc[0] * rc[0];
            let o = [
                i2 + u0 * pc[0] + u1 * pc[1],
                h3 / 12.0 * t01 + h5 / 80.0 * t03 - h5 / 240.0 * t12
                    + h5 / 720.0 * t01 * kk0
                    + h5 * h * h / 1344.0 * t23,
                u0 * rc[0] + u1 * rc[1] - i1,
            ];
            // The rotation vector in {cm_p}: Ω₁N₁ + Ω₂T + Ω₃N₂.
            let w: [Dual<N>; 3] =
                std::array::from_fn(|r| o[0] * n1[r] + o[1] * t[r] + o[2] * n2[r]);
            let (f1, f2) = rodrigues_factors(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            t = rotate(t, w, f1, f2);
            n1 = rotate(n1, w, f1, f2);
            n2 = rotate(n2, w, f1, f2);
            for r in 0..3 {
                sum[r] += t[r];
                let rc_i = c[0] * n1[r] + c[1] * t[r] + c[2] * n2[r];
                // R_0 = I.
                let rc_0 = [c0[0], c0[1], c0[2]][r];
                self.points[i][r] = h * (sum[r] - 0.5 * t[r]) + rc_i - rc_0;
            }
            (prev1, prev2) = (j1, j2);
        }
        self.tip_tangent = t;
        // angle = atan2(|t × base|, t·base) with |t × base| = √(t_x² + t_z²).
        let cross = (t[0] * t[0] + t[2] * t[2]).value.sqrt();
        let angle = cross.atan2(t[1].value);
        let mut grad = [f64::NAN; N];
        if cross > 0.0 {
            let r2 = cross * cross + t[1].value * t[1].value;
            for (k, g) in grad.iter_mut().enumerate() {
                let d_cross = (t[0].value * t[0].grad[k] + t[2].value * t[2].grad[k]) / cross;
                *g = (t[1].value * d_cross - cross * t[1].grad[k]) / r2;
            }
        }
        self.tip_angle = Dual { value: angle, grad };
    }

    /// Copy the derivatives of lanes `start …` into the Jacobian.
    fn store(
        &self,
        start: usize,
        m: usize,
        jacobian: &mut Jacobian,
        squares: Option<&mut Vec<f64>>,
    ) {
        let lanes = (m - start).min(N);
        let tip = self.points[self.points.len() - 1];
        for lane in 0..lanes {
            let c = start + lane;
            for (k, (p, t)) in tip.iter().zip(&self.tip_tangent).enumerate() {
                jacobian.tip_mm_per_nm[k][c] = p.grad[lane];
                jacobian.tip_tangent_per_nm[k][c] = t.grad[lane];
            }
            jacobian.tip_angle_rad_per_nm[c] = self.tip_angle.grad[lane];
        }
        if let Some(squares) = squares {
            for (point, sum) in self.points.iter().zip(squares.iter_mut()) {
                // In the order of `spread`'s sum over the stored rows: the same bits.
                for lane in 0..lanes {
                    for p in point {
                        *sum += p.grad[lane] * p.grad[lane];
                    }
                }
            }
            return;
        }
        // Point by point, so both sides are read and written in order.
        for (point, out) in self
            .points
            .iter()
            .zip(jacobian.centerline_mm_per_nm.chunks_exact_mut(m))
        {
            for (lane, o) in out[start..start + lanes].iter_mut().enumerate() {
                *o = [
                    point[0].grad[lane],
                    point[1].grad[lane],
                    point[2].grad[lane],
                ];
            }
        }
    }
}

/// The profile's θ-integral A(x), κ, κ' and κ'' at fixed grid points, with their
/// derivatives. In piece i, with its knot x_i = b + δ (δ carrying the knot's derivatives)
/// and u = x − b, each coefficient c_r is differentiated as a function of the inputs and
/// t = u − δ moves with the knot: ∂p(x) = Σ_r ∂c_r·u^r − p'(x)·∂x_i, and likewise for A
/// (whose t-derivative is p), p' and p''. The values are the engine's to the bit. A
/// piece's coefficient lanes are unpacked once, when the walk enters it.
struct Walker<'a, const N: usize> {
    profile: &'a GenericCubic<Dual<N>>,
    last_value: Dual<N>,
    constant: bool,
    /// The unpacked piece (usize::MAX before the first).
    piece: usize,
    base: f64,
    d_knot: [f64; N],
    /// [I_i, c0, c1/2, c2/3, c3/4], values and lanes.
    primitive: [f64; 5],
    d_primitive: [[f64; N]; 5],
    coeffs: [f64; 4],
    d_coeffs: [[f64; N]; 4],
}

/// [A, κ, κ', κ''] at a point and their derivatives.
struct ProfilePoint<const N: usize> {
    value: [f64; 4],
    grad: [[f64; N]; 4],
}

impl<'a, const N: usize> Walker<'a, N> {
    fn new(profile: &'a GenericCubic<Dual<N>>, last_value: Dual<N>, constant: bool) -> Self {
        Walker {
            profile,
            last_value,
            constant,
            piece: usize::MAX,
            base: 0.0,
            d_knot: [0.0; N],
            primitive: [0.0; 5],
            d_primitive: [[0.0; N]; 5],
            coeffs: [0.0; 4],
            d_coeffs: [[0.0; N]; 4],
        }
    }

    fn at(&mut self, x: f64) -> ProfilePoint<N> {
        let knots = self.profile.knots();
        let n = knots.len();
        let mut grad = [[0.0; N]; 4];
        if self.constant {
            // Held end values (`Extrapolation::Constant`): A = y_0·(x − x_0) below,
            // I_{n−1} + y_{n−1}·(x − x_{n−1}) above; κ constant.
            let (x0, xl) = (knots[0], knots[n - 1]);
            let below = x < x0.value;
            if below || x > xl.value {
                let (knot, y, start) = if below {
                    (x0, self.profile.pieces()[0][0], Dual::<N>::constant(0.0))
                } else {
                    (
                        xl,
                        self.last_value,
                        self.profile.cumulative_integrals()[n - 1],
                    )
                };
                let u = x - knot.value;
                grad[0] =
                    std::array::from_fn(|l| start.grad[l] + y.grad[l] * u - y.value * knot.grad[l]);
                grad[1] = y.grad;
                let integral = if below {
                    y.value * u
                } else {
                    start.value + y.value * u
                };
                return ProfilePoint {
                    value: [integral, y.value, 0.0, 0.0],
                    grad,
                };
            }
        }
        let hint = if self.piece == usize::MAX {
            0
        } else {
            self.piece
        };
        let i = self.profile.locate_from(x, hint);
        if i != self.piece {
            self.load(i);
        }
        let u = x - self.base;
        let p = self.primitive;
        let [c0, c1, c2, c3] = self.coeffs;
        let value = c0 + u * (c1 + u * (c2 + u * c3));
        let slope = c1 + u * (2.0 * c2 + u * (3.0 * c3));
        let curvature = 2.0 * c2 + u * (6.0 * c3);
        let third = 6.0 * c3;
        let (dp, dc, dk) = (&self.d_primitive, &self.d_coeffs, &self.d_knot);
        for l in 0..N {
            grad[0][l] = dp[0][l] + u * (dp[1][l] + u * (dp[2][l] + u * (dp[3][l] + u * dp[4][l])))
                - value * dk[l];
            grad[1][l] = dc[0][l] + u * (dc[1][l] + u * (dc[2][l] + u * dc[3][l])) - slope * dk[l];
            grad[2][l] = dc[1][l] + u * (2.0 * dc[2][l] + u * (3.0 * dc[3][l])) - curvature * dk[l];
            grad[3][l] = 2.0 * dc[2][l] + u * (6.0 * dc[3][l]) - third * dk[l];
        }
        ProfilePoint {
            value: [
                p[0] + u * (p[1] + u * (p[2] + u * (p[3] + u * p[4]))),
                value,
                slope,
                curvature,
            ],
            grad,
        }
    }

    fn load(&mut self, i: usize) {
        let knot = self.profile.knots()[i];
        let [c0, c1, c2, c3] = self.profile.pieces()[i];
        let start = self.profile.cumulative_integrals()[i];
        // As `GenericCubic::fit` forms them: [I_i, c0, c1·0.5, c2/3, c3·0.25].
        let primitive = [start, c0, c1 * 0.5, c2 / 3.0, c3 * 0.25];
        self.piece = i;
        self.base = knot.value;
        self.d_knot = knot.grad;
        for (r, q) in primitive.iter().enumerate() {
            self.primitive[r] = q.value;
            self.d_primitive[r] = q.grad;
        }
        for (r, q) in [c0, c1, c2, c3].iter().enumerate() {
            self.coeffs[r] = q.value;
            self.d_coeffs[r] = q.grad;
        }
    }
}

/// sin α/α and (1 − cos α)/α² as duals of u = α² = |w|², smooth through α = 0 (the
/// rotation v + (sin α/α)·w×v + ((1 − cos α)/α²)·w×(w×v) is Rodrigues' with k = w/α).
fn rodrigues_factors<const N: usize>(u: Dual<N>) -> (Dual<N>, Dual<N>) {
    let x = u.value;
    let alpha = x.sqrt();
    if alpha < 0.1 {
        // Taylor series in u; the first omitted terms are below 1e-17 at α = 0.1.
        let f1 = 1.0 + x * (-1.0 / 6.0 + x * (1.0 / 120.0 + x * (-1.0 / 5040.0 + x / 362_880.0)));
        let df1 = -1.0 / 6.0 + x * (2.0 / 120.0 + x * (-3.0 / 5040.0 + x * 4.0 / 362_880.0));
        let f2 =
            0.5 + x * (-1.0 / 24.0 + x * (1.0 / 720.0 + x * (-1.0 / 40_320.0 + x / 3_628_800.0)));
        let df2 = -1.0 / 24.0 + x * (2.0 / 720.0 + x * (-3.0 / 40_320.0 + x * 4.0 / 3_628_800.0));
        (u.chain(f1, df1), u.chain(f2, df2))
    } else {
        let (s, c) = alpha.sin_cos();
        let one_minus_c = if c > 0.0 { s * s / (1.0 + c) } else { 1.0 - c };
        let f1 = s / alpha;
        let f2 = one_minus_c / x;
        let df1 = (alpha * c - s) / (2.0 * alpha * x);
        let df2 = (alpha * s - 2.0 * one_minus_c) / (2.0 * x * x);
        (u.chain(f1, df1), u.chain(f2, df2))
    }
}

fn rotate<const N: usize>(
    v: [Dual<N>; 3],
    w: [Dual<N>; 3],
    f1: Dual<N>,
    f2: Dual<N>,
) -> [Dual<N>; 3] {
    let wxv = cross(w, v);
    let wxwxv = cross(w, wxv);
    [
        v[0] + f1 * wxv[0] + f2 * wxwxv[0],
        v[1] + f1 * wxv[1] + f2 * wxwxv[1],
        v[2] + f1 * wxv[2] + f2 * wxwxv[2],
    ]
}

fn cross<const N: usize>(a: [Dual<N>; 3], b: [Dual<N>; 3]) -> [Dual<N>; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The slope g with g² = Var(C(u)·u)/s² for u ~ N(μ, s²), z = μ/s, C(u) = C_p for u ≥ 0
/// and C_n for u < 0: the noise-averaged friction gain.
///
/// Written around the branch the mean lies on, so that far from the switch only
/// exponentially small terms are added: for z ≥ 0, C(u)·u = C_p·u − Δ·min(u, 0) with
/// Δ = C_p − C_n, and Var/s² = C_p² − 2C_pΔ·Q + Δ²·Var(min(ζ, 0)) with ζ ~ N(z, 1),
/// Q = P(ζ < 0) = Φ(−z) (Stein: Cov(ζ, min(ζ, 0)) = Q), E[min] = zQ − φ(z),
/// E[min²] = (z² + 1)Q − zφ(z); mirrored for z < 0. s = 0 (no noise) or |z| > 8 gives the
/// branch's gain.
fn noise_averaged_gain(z: f64, positive: f64, negative: f64) -> f64 {
    let delta = positive - negative;
    if delta == 0.0 || !(z.abs() <= 8.0) {
        // Includes z = ±∞ (s = 0) and NaN (0/0: no curvature and no noise).
        return if z >= 0.0 || z.is_nan() {
            positive
        } else {
            negative
        };
    }
    let density = (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let variance = if z >= 0.0 {
        let q = 0.5 * erfc(z / std::f64::consts::SQRT_2);
        let mean = z * q - density;
        let var_min = (z * z + 1.0) * q - z * density - mean * mean;
        positive * positive - 2.0 * positive * delta * q + delta * delta * var_min
    } else {
        let p = 0.5 * erfc(-z / std::f64::consts::SQRT_2);
        let mean = z * p + density;
        let var_max = (z * z + 1.0) * p + z * density - mean * mean;
        negative * negative + 2.0 * negative * delta * p + delta * delta * var_max
    };
    variance.max(0.0).sqrt()
}

/// The complementary error function, fractional error below 1.2e-7 (Chebyshev fit,
/// Numerical Recipes' `erfcc`): ample for a noise-averaged gain.
fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

#[cfg(test)]
mod tests {
    use super::*;

    type D = Dual<8>;

    /// The noise-averaged gain against a brute-force Gaussian expectation.
    #[test]
    fn noise_averaged_gain_is_the_variance_of_the_kinked_gain() {
        let (cp, cn) = (0.985, 0.655);
        for z in [-9.0, -3.0, -1.0, -0.2, 0.0, 0.3, 1.5, 4.0, 9.0] {
            // E over ζ ~ N(z, 1) by the trapezoid on ±12 around z.
            let steps = 200_000;
            let (a, b) = (z - 12.0, z + 12.0);
            let dx = (b - a) / steps as f64;
            let (mut m1, mut m2) = (0.0, 0.0);
            for i in 0..=steps {
                let u: f64 = a + i as f64 * dx;
                let w = if i == 0 || i == steps { 0.5 } else { 1.0 };
                let p =
                    w * dx * (-0.5 * (u - z) * (u - z)).exp() / (2.0 * std::f64::consts::PI).sqrt();
                let g = if u >= 0.0 { cp * u } else { cn * u };
                m1 += p * g;
                m2 += p * g * g;
            }
            let want = (m2 - m1 * m1).sqrt();
            let got = noise_averaged_gain(z, cp, cn);
            assert!((got - want).abs() < 1e-6, "z = {z}: {got} vs {want}");
        }
        let at_zero = ((cp * cp + cn * cn) / 2.0
            - (cp - cn) * (cp - cn) / (2.0 * std::f64::consts::PI))
            .sqrt();
        assert!((noise_averaged_gain(0.0, cp, cn) - at_zero).abs() < 1e-7);
        assert_eq!(noise_averaged_gain(f64::INFINITY, cp, cn), cp);
        assert_eq!(noise_averaged_gain(f64::NEG_INFINITY, cp, cn), cn);
        assert_eq!(noise_averaged_gain(f64::NAN, cp, cn), cp);
        assert_eq!(noise_averaged_gain(0.1, 0.9, 0.9), 0.9);
    }

    #[test]
    fn erfc_is_accurate() {
        // erfc(0) = 1, erfc(1) = 0.157299207050285, erfc(2) = 0.004677734981047266.
        for (x, want) in [
            (0.0, 1.0),
            (1.0, 0.157_299_207_050_285),
            (2.0, 0.004_677_734_981_047_266),
            (-1.0, 1.842_700_792_949_715),
        ] {
            let got: f64 = erfc(x);
            assert!((got - want).abs() <= 1.2e-7 * want, "{x}: {got} vs {want}");
        }
    }

    #[test]
    fn rodrigues_factors_are_smooth_across_the_series_switch() {
        for alpha in [0.0, 1e-4, 0.0999999, 0.1, 0.5, 2.0] {
            let u = D::variable(alpha * alpha, 0);
            let (f1, f2) = rodrigues_factors(u);
            if alpha > 0.0 {
                assert!((f1.value - alpha.sin() / alpha).abs() < 1e-15);
                // 1 − cos α = 2 sin²(α/2), without the cancellation.
                let half = (0.5 * alpha).sin();
                assert!((f2.value - 2.0 * half * half / (alpha * alpha)).abs() < 1e-15);
                let e = 1e-6;
                let f = |u: f64| {
                    let h = (0.5 * u.sqrt()).sin();
                    (u.sqrt().sin() / u.sqrt(), 2.0 * h * h / u)
                };
                let x = alpha * alpha;
                if x > 2.0 * e {
                    let (p, q) = (f(x + e), f(x - e));
                    assert!((f1.grad[0] - (p.0 - q.0) / (2.0 * e)).abs() < 1e-6);
                    assert!((f2.grad[0] - (p.1 - q.1) / (2.0 * e)).abs() < 1e-5);
                }
            } else {
                assert_eq!((f1.value, f2.value), (1.0, 0.5));
                assert_eq!((f1.grad[0], f2.grad[0]), (-1.0 / 6.0, -1.0 / 24.0));
            }
        }
    }
}

//! The per-frame pipeline (reference-model steps 1–13).

use bragg_compile::Mount;
use bragg_compile::{Geometry, Plan};
use bragg_model::math::wrap_angle;
use bragg_model::node_matrix::{helix_bending_factor, twist_rate_exact};
use bragg_numeric::spline::PiecewiseCubic;

use crate::error::FrameError;
use crate::frame::{Frame, FrameDiagnostics, MechanicsFit, MechanicsStatus, NodeState};
use crate::mechanics::{self, MechanicsScratch};
use crate::planar::{self, PlanarScratch};
use crate::spatial::{self, SpatialScratch};

/// A compiled plan with the scratch space to run it. Create one per thread.
#[derive(Debug, Clone)]
pub struct Engine {
    plan: Plan,
    reference_nm: Vec<f64>,
    inv_reference: Vec<f64>,
    low_nm: Vec<f64>,
    high_nm: Vec<f64>,
    /// Λ per column (step 1).
    ratio: Vec<f64>,
    /// Per node: the curvature component along the channel direction (planar: k_j).
    along: Vec<f64>,
    /// Node indices sorted by manipulator arc position.
    order: Vec<usize>,
    /// Nodes still on the flexible segment this frame (a prefix of the node list).
    active: usize,
    /// The nodes' sensor arc positions s_j, mm (the knots of `sensor_profile`).
    sensor_arcs: Vec<f64>,
    /// The curvature along the channel over the sensor arc, through the nodes on the
    /// segment (step 9: its integrals give how far each node slides).
    sensor_profile: PiecewiseCubic,
    knots: Vec<f64>,
    values: Vec<f64>,
    values_z: Vec<f64>,
    profile: PiecewiseCubic,
    profile_z: PiecewiseCubic,
    /// The twist rate τ(s') through the nodes, when they estimate it.
    profile_twist: PiecewiseCubic,
    /// The centreline walk's scratch, of the plan's geometry (a planar engine carries no
    /// spatial series, ~90 KB, and the reverse).
    walk: Walk,
    /// The mechanics fit's state and scratch (with `interpolation: mechanics`).
    mechanics: Option<MechanicsScratch>,
    frame: Frame,
}

/// The centreline walk's scratch, for the plan's geometry.
#[derive(Debug, Clone)]
enum Walk {
    /// The planar walk's columns (θ, κ_cm, κ_cm', κ_cm'' on the padded grid).
    Planar(PlanarScratch),
    /// The spatial walk's intervals and series (boxed: it is the larger).
    Spatial(Box<SpatialScratch>),
}

impl Engine {
    /// An engine for `plan`, with every buffer a frame needs allocated now.
    pub fn new(plan: Plan) -> Engine {
        let n = plan.nodes().len();
        let columns = plan.columns().len();
        let points = 2 * plan.samples().get() - 1;
        let half_step = 0.5 * plan.step_mm();
        let mut half_grid: Vec<f64> = (0..points).map(|i| i as f64 * half_step).collect();
        half_grid[points - 1] = plan.length_mm();
        let grid: Vec<f64> = half_grid.iter().step_by(2).copied().collect();
        let mechanics = plan.mechanics().map(|m| MechanicsScratch::new(m, n));
        let profile_capacity = plan
            .mechanics()
            .map_or(n, |m| MechanicsScratch::profile_capacity(m, n).max(n));
        let fit = MechanicsFit {
            loads: vec![f64::NAN; plan.mechanics().map_or(0, |m| m.parameters() - 1)],
            ..MechanicsFit::default()
        };
        let mut engine = Engine {
            reference_nm: vec![0.0; columns],
            inv_reference: vec![0.0; columns],
            low_nm: vec![0.0; columns],
            high_nm: vec![0.0; columns],
            ratio: vec![0.0; columns],
            along: vec![0.0; n],
            order: (0..n).collect(),
            active: n,
            sensor_arcs: plan
                .nodes()
                .iter()
                .map(|node| node.arc_position_mm())
                .collect(),
            sensor_profile: PiecewiseCubic::with_capacity(n),
            knots: vec![0.0; n],
            values: vec![0.0; n],
            values_z: vec![0.0; n],
            profile: PiecewiseCubic::with_capacity(profile_capacity),
            profile_z: PiecewiseCubic::with_capacity(n),
            profile_twist: PiecewiseCubic::with_capacity(n),
            walk: match plan.geometry() {
                Geometry::Planar => Walk::Planar(PlanarScratch::new(&grid)),
                Geometry::Spatial { .. } => Walk::Spatial(Box::new(SpatialScratch::new(
                    &grid,
                    profile_capacity.max(n),
                ))),
            },
            mechanics,
            frame: Frame {
                nodes: vec![NodeState::default(); n],
                centerline: vec![[0.0; 3]; plan.samples().get()],
                mechanics: fit,
                ..Frame::default()
            },
            plan,
        };
        let reference = engine.plan.reference_nm().to_vec();
        // The description's wavelengths were validated finite and positive.
        let _ = engine.set_reference(&reference);
        engine
    }

    /// The plan this engine runs.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The last frame [`reconstruct`](Self::reconstruct) produced (borrow it together with
    /// [`plan`](Self::plan) to label the results). After a rejected frame its contents are
    /// unspecified.
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    /// The reference wavelengths λ₀ in use, nm, in column order.
    pub fn reference_nm(&self) -> &[f64] {
        &self.reference_nm
    }

    /// Replace the reference wavelengths (for example the mean of a recorded straight
    /// reference) — one finite positive value per column.
    pub fn set_reference(&mut self, reference_nm: &[f64]) -> Result<(), FrameError> {
        if reference_nm.len() != self.reference_nm.len() {
            return Err(FrameError::WrongLength {
                expected: self.reference_nm.len(),
                got: reference_nm.len(),
            });
        }
        if let Some((column, &value_nm)) = reference_nm
            .iter()
            .enumerate()
            .find(|&(_, &v)| !(v.is_finite() && v > 0.0))
        {
            return Err(FrameError::BadReference { column, value_nm });
        }
        let window = self.plan.plausible_relative_shift();
        for (c, &r) in reference_nm.iter().enumerate() {
            self.reference_nm[c] = r;
            self.inv_reference[c] = 1.0 / r;
            self.low_nm[c] = r * (1.0 - window);
            self.high_nm[c] = r * (1.0 + window);
        }
        Ok(())
    }

    /// Forget what earlier frames left for the next one to start from — the mechanics
    /// fit's warm start (`interpolation: mechanics`; nothing else carries over) — so that
    /// the next frame's result is a fresh engine's. A batch cut into runs that start so
    /// gives the same results however the runs are shared out between engines.
    pub fn forget_warm_start(&mut self) {
        if let Some(scratch) = self.mechanics.as_mut() {
            scratch.reset();
        }
    }

    /// Reconstruct one frame of wavelengths (nm, in the plan's column order).
    ///
    /// Allocates nothing. On error the engine is unchanged but for scratch space, and the
    /// next frame runs normally.
    pub fn reconstruct(&mut self, wavelengths_nm: &[f64]) -> Result<&Frame, FrameError> {
        self.strain_ratios(wavelengths_nm)?;
        self.node_states();
        self.manipulator_nodes()?;
        self.fit_profiles()?;
        self.fit_mechanics();
        self.profile_diagnostics();
        match &mut self.walk {
            Walk::Planar(scratch) => {
                Self::integrate_planar(&self.plan, &self.profile, scratch, &mut self.frame)
            }
            Walk::Spatial(scratch) => {
                Self::integrate_spatial(&self.profile, &self.profile_z, scratch, &mut self.frame)
            }
        }
        Ok(&self.frame)
    }

    /// Step 1: Λ = (λ − λ₀)/λ₀, with the plausibility checks.
    fn strain_ratios(&mut self, wavelengths_nm: &[f64]) -> Result<(), FrameError> {
        if wavelengths_nm.len() != self.ratio.len() {
            return Err(FrameError::WrongLength {
                expected: self.ratio.len(),
                got: wavelengths_nm.len(),
            });
        }
        for (c, &value) in wavelengths_nm.iter().enumerate() {
            if !value.is_finite() {
                return Err(FrameError::NonFinite { column: c, value });
            }
            if !(value >= self.low_nm[c] && value <= self.high_nm[c]) {
                return Err(FrameError::Implausible {
                    column: c,
                    value_nm: value,
                    low_nm: self.low_nm[c],
                    high_nm: self.high_nm[c],
                });
            }
            self.ratio[c] = (value - self.reference_nm[c]) * self.inv_reference[c];
        }
        Ok(())
    }

    /// Steps 3–7 per node: B = A⁺Λ, curvature, direction, twist, friction gain, the
    /// signed curvature vector; and the strain diagnostics.
    fn node_states(&mut self) {
        let plan = &self.plan;
        let mut diagnostics = FrameDiagnostics {
            strain_limit: plan.strain_limit(),
            ..FrameDiagnostics::default()
        };
        for (j, node) in plan.nodes().iter().enumerate() {
            let ratio = &self.ratio[node.columns()];
            let m = ratio.len();
            let row = |r: usize| -> f64 {
                node.pseudo_inverse()[r * m..(r + 1) * m]
                    .iter()
                    .zip(ratio)
                    .map(|(p, l)| p * l)
                    .sum()
            };
            // `reference_grating`: the reference gratings' part of the solve map.
            let refs = &self.ratio[plan.reference_columns()];
            let reference = |r: usize| -> f64 {
                if refs.is_empty() {
                    return 0.0;
                }
                let n = refs.len();
                node.reference_map()[r * n..(r + 1) * n]
                    .iter()
                    .zip(refs)
                    .map(|(p, l)| p * l)
                    .sum()
            };
            let (b1, b2) = if refs.is_empty() {
                (row(0), row(1))
            } else {
                (row(0) + reference(0), row(1) + reference(1))
            };
            let solved = |r: usize| -> f64 {
                if refs.is_empty() {
                    row(r)
                } else {
                    row(r) + reference(r)
                }
            };
            let b3 = if plan.temperature() { solved(2) } else { 0.0 };
            // The solve is linear in the helix's stretch; the rate that makes it, exactly,
            // and the bend its gratings averaged over the helix wound at ω + τ.
            let (twist_rate, b1, b2) = if node.twist() {
                let [r, w, length] = node.twist_helix();
                let tau = twist_rate_exact(solved(node.unknowns() - 1), r, w).0;
                let (f, _) = helix_bending_factor(w, tau, length);
                (tau, b1 * f, b2 * f)
            } else {
                (0.0, b1, b2)
            };
            // √(B1² + B2²): hypot without its overflow guard, which curvatures never need.
            let raw_curvature = (b1 * b1 + b2 * b2).sqrt();
            let raw_direction = b1.atan2(b2);
            // κ'·cos φ and κ'·sin φ with φ = φ' − φ_t, without a round trip through angles.
            let in_plane = b2 * node.twist_cos() + b1 * node.twist_sin();
            let out_of_plane = b1 * node.twist_cos() - b2 * node.twist_sin();
            let gain = if in_plane >= 0.0 {
                node.gain_positive()
            } else {
                node.gain_negative()
            };
            let k = [gain * in_plane, gain * out_of_plane];
            self.frame.nodes[j] = NodeState {
                raw_curvature_per_mm: raw_curvature,
                raw_direction_rad: raw_direction,
                curvature_per_mm: gain * raw_curvature,
                direction_rad: wrap_angle(raw_direction - node.twist_rad()),
                curvature_vector: k,
                temperature_term: b3,
                twist_rate_rad_per_mm: twist_rate,
                twist_angle_rad: 0.0,
                sensor_arc_mm: node.arc_position_mm(),
                cdm_arc_mm: 0.0,
                cdm_curvature_vector: [0.0; 2],
                in_segment: true,
            };
            self.along[j] = match plan.geometry() {
                Geometry::Planar => k[0],
                Geometry::Spatial {
                    channel_cos,
                    channel_sin,
                } => k[0] * channel_cos + k[1] * channel_sin,
            };
            diagnostics.max_out_of_plane_per_mm =
                diagnostics.max_out_of_plane_per_mm.max(k[1].abs());
            for (i, &l) in ratio.iter().enumerate() {
                let c = node.columns().start + i;
                if plan.column_temperature_only()[c] {
                    continue; // strain-free by description
                }
                // (Λ − w·B3)/K_ε with the core's own coefficients (w = 1 and the global
                // K_ε for a sensor with one set of optics: the same bits as before).
                let strain = ((l - plan.column_temperature_weight()[c] * b3)
                    * plan.column_inverse_strain_coefficient()[c])
                    .abs();
                if strain > diagnostics.max_strain {
                    diagnostics.max_strain = strain;
                    diagnostics.max_strain_column = c;
                }
            }
        }
        self.frame.diagnostics = diagnostics;
    }

    /// Steps 9–10: where each node sits on the manipulator and its curvature there.
    fn manipulator_nodes(&mut self) -> Result<(), FrameError> {
        let plan = &self.plan;
        let d = plan.offset_mm();
        let n = plan.nodes().len();
        for j in 0..n {
            let a = self.along[j];
            let stretch = 1.0 + d * a;
            if !(stretch > 0.0) {
                return Err(FrameError::OffsetExceeded {
                    node: j,
                    curvature_per_mm: a,
                    offset_mm: d,
                });
            }
            let k = self.frame.nodes[j].curvature_vector;
            // Eq. (20) with κ·cos φ → the channel component: κ_cm = k / (1 + d·k).
            self.frame.nodes[j].cdm_curvature_vector = match plan.geometry() {
                Geometry::Planar => [k[0] / stretch, 0.0],
                Geometry::Spatial { .. } => [k[0] / stretch, k[1] / stretch],
            };
            self.frame.nodes[j].in_segment = true;
        }
        // s_cm,j = ∫₀^{s_j} (1 + d·k_ss) ds = s_j + d·∫₀^{s_j} S[k] (D3), S[k] the spline
        // over the sensor arc through the nodes still on the flexible segment: on a
        // sliding mount a bend toward the channel pulls the proximal nodes past it onto
        // the straight shaft, where they read nothing of the segment's shape. One fit of
        // the nodes on the segment per pass, O(n).
        let sliding = plan.mount() == Mount::TipFixedSliding;
        let mut active = n;
        loop {
            if sliding {
                let fitted = self.sensor_profile.fit(
                    plan.interpolation(),
                    plan.extrapolation(),
                    &self.sensor_arcs[..active],
                    &self.along[..active],
                );
                if fitted.is_err() {
                    // Validated arcs are finite and strictly increasing and the curvatures
                    // finite: only an overflow of the coefficients can get here.
                    return Err(FrameError::ArcOrder { node: 0 });
                }
            }
            let mut hint = 0;
            let base = if sliding {
                self.sensor_profile.antiderivative_hinted(0.0, &mut hint)
            } else {
                0.0
            };
            for j in 0..active {
                let s = self.sensor_arcs[j];
                let s_cm = if sliding {
                    s + d * (self.sensor_profile.antiderivative_hinted(s, &mut hint) - base)
                } else {
                    s
                };
                self.frame.nodes[j].cdm_arc_mm = plan.length_mm() - s_cm;
            }
            if active > 1 && self.frame.nodes[active - 1].cdm_arc_mm < 0.0 {
                // Off the segment: it keeps the s' < 0 that shows it (where it would sit if
                // the segment went on) and its converted reading, and leaves the profile.
                self.frame.nodes[active - 1].in_segment = false;
                active -= 1;
            } else {
                break;
            }
        }
        self.active = active;
        self.frame.active_nodes = active;
        Ok(())
    }

    /// Step 11: the manipulator's curvature profile(s) through the nodes sorted by s'.
    fn fit_profiles(&mut self) -> Result<(), FrameError> {
        let nodes = &self.frame.nodes;
        let active = self.active;
        // Insertion sort of the nodes on the segment: n is small, the order is nearly
        // sorted already (s' falls as s grows), and `order` keeps its capacity.
        self.order.clear();
        self.order.extend((0..active).rev());
        for i in 1..self.order.len() {
            let mut p = i;
            while p > 0 && nodes[self.order[p - 1]].cdm_arc_mm > nodes[self.order[p]].cdm_arc_mm {
                self.order.swap(p - 1, p);
                p -= 1;
            }
        }
        for (i, &j) in self.order.iter().enumerate() {
            self.knots[i] = nodes[j].cdm_arc_mm;
            self.values[i] = nodes[j].cdm_curvature_vector[0];
            self.values_z[i] = nodes[j].cdm_curvature_vector[1];
            if i > 0 && !(self.knots[i] > self.knots[i - 1]) {
                return Err(FrameError::ArcOrder { node: j });
            }
        }
        let (kind, extrapolation) = (self.plan.interpolation(), self.plan.extrapolation());
        if self.plan.twist() {
            self.untwist(kind, extrapolation)?;
        }
        let (knots, values, values_z) = (
            &self.knots[..active],
            &self.values[..active],
            &self.values_z[..active],
        );
        let fitted = self.profile.fit(kind, extrapolation, knots, values).is_ok();
        let fitted_z = match self.plan.geometry() {
            Geometry::Planar => true,
            Geometry::Spatial { .. } => self
                .profile_z
                .fit(kind, extrapolation, knots, values_z)
                .is_ok(),
        };
        if fitted && fitted_z {
            Ok(())
        } else {
            // Knots are finite and strictly increasing here, values finite: a failed fit
            // can only mean non-finite curvatures, which the checks above exclude.
            Err(FrameError::ArcOrder { node: 0 })
        }
    }

    /// The last frame's converged mechanics fit, linearised for the uncertainty (`None`
    /// without mechanics, or when the fit fell back to the interpolated profile).
    pub(crate) fn mechanics_linearised(&self) -> Option<mechanics::Linearised> {
        let (Some(plan), Some(scratch)) = (self.plan.mechanics(), self.mechanics.as_ref()) else {
            return None;
        };
        if self.frame.mechanics.status != MechanicsStatus::Fitted {
            return None;
        }
        let active = self.active;
        mechanics::linearise(plan, scratch, &self.knots[..active], &self.order[..active])
    }

    /// With `interpolation: mechanics` (planar): the rod fitted to the nodes on the segment
    /// replaces the interpolated profile, which stays where the fit fails.
    fn fit_mechanics(&mut self) {
        let (Some(plan), Some(scratch)) = (self.plan.mechanics(), self.mechanics.as_mut()) else {
            return;
        };
        let active = self.active;
        mechanics::fit(
            plan,
            scratch,
            &self.knots[..active],
            &self.values[..active],
            &self.order[..active],
            &mut self.profile,
            &mut self.frame.mechanics,
        );
        if self.frame.mechanics.status != MechanicsStatus::Fitted {
            // The fallback: the interpolated profile of step 11, fitted again (the fit
            // may have left the spline half-written).
            let kind = self.plan.interpolation();
            let extrapolation = self.plan.extrapolation();
            let _ = self.profile.fit(
                kind,
                extrapolation,
                &self.knots[..active],
                &self.values[..active],
            );
        }
    }

    /// With twist estimated: the nodes' curvature vectors, read in the fiber's own
    /// (twisting) frame, turned into the manipulator's (Bishop) frame.
    ///
    /// τ is the rate of the section's turn per mm of sensor arc from the tip (the helix's
    /// convention, dψ/ds = τ); the fiber is held at the manipulator's base (s' = 0,
    /// ψ = 0), and with no channel offset s' = L − s, so the section at node j has turned
    /// by ψ_j = −∫₀^{s'_j} τ ds' — the integral of the spline through the nodes' τ (the
    /// curvature profile's interpolation and extrapolation), exact. A core at lever arm ℓ
    /// in the fiber's frame sits at R(ψ)ℓ in the manipulator's, so the solve read
    /// u = (k₁, −k₂) as R(−ψ)u: the manipulator-frame vector is
    /// (k₁ cos ψ + k₂ sin ψ, −k₁ sin ψ + k₂ cos ψ), which is what the profiles interpolate.
    fn untwist(
        &mut self,
        kind: bragg_numeric::spline::SplineKind,
        extrapolation: bragg_numeric::spline::Extrapolation,
    ) -> Result<(), FrameError> {
        let active = self.active;
        for (i, &j) in self.order.iter().enumerate() {
            self.values[i] = self.frame.nodes[j].twist_rate_rad_per_mm;
        }
        self.profile_twist
            .fit(
                kind,
                extrapolation,
                &self.knots[..active],
                &self.values[..active],
            )
            .map_err(|_| FrameError::ArcOrder { node: 0 })?;
        for (i, &j) in self.order.iter().enumerate() {
            let node = &mut self.frame.nodes[j];
            let psi = -self.profile_twist.integral(0.0, self.knots[i]);
            let (sin, cos) = psi.sin_cos();
            let [k1, k2] = node.cdm_curvature_vector;
            node.twist_angle_rad = psi;
            node.cdm_curvature_vector = [k1 * cos + k2 * sin, k2 * cos - k1 * sin];
            self.values[i] = node.cdm_curvature_vector[0];
            self.values_z[i] = node.cdm_curvature_vector[1];
        }
        Ok(())
    }

    /// The whole profile against the strain limit, and how much of it is extrapolated.
    fn profile_diagnostics(&mut self) {
        let plan = &self.plan;
        let (length, d) = (plan.length_mm(), plan.offset_mm());
        let active = self.active;
        let (first, last) = (self.knots[0], self.knots[active - 1]);
        // The sensor's curvature for the manipulator's κ: κ/(1 − d·κ_along), infinite
        // where 1 − d·κ_along ≤ 0 (the sensor's curve would not exist).
        let sensor = |kappa: f64, along: f64| -> f64 {
            let stretch = 1.0 - d * along;
            if stretch > 0.0 {
                kappa / stretch
            } else {
                f64::INFINITY
            }
        };
        let max_curvature = match plan.geometry() {
            Geometry::Planar => {
                let (lo, hi) = self.profile.range_on(0.0, length);
                // κ/(1 − dκ) increases with κ below 1/d: the extremes map to extremes.
                sensor(hi, hi).abs().max(sensor(lo, lo).abs())
            }
            Geometry::Spatial {
                channel_cos,
                channel_sin,
            } => {
                let limit = plan.curvature_limit_per_mm();
                let (p1, p2) = (&self.profile, &self.profile_z);
                // √(k₁² + k₂²): hypot without its overflow guard (as the nodes' curvature),
                // which curvatures never need and which costs more than the rest here.
                let at = |s: f64| -> f64 {
                    let (k1, k2) = (p1.eval(s), p2.eval(s));
                    sensor(
                        (k1 * k1 + k2 * k2).sqrt(),
                        k1 * channel_cos + k2 * channel_sin,
                    )
                };
                let mut best = 0.0_f64;
                // Both components are fitted on the same knots, so their parts coincide.
                p1.for_each_part(0.0, length, |_, u, v| {
                    let (l1, h1) = p1.range_on(u, v);
                    let (l2, h2) = p2.range_on(u, v);
                    let m1 = l1.abs().max(h1.abs());
                    let m2 = l2.abs().max(h2.abs());
                    let bound = (m1 * m1 + m2 * m2).sqrt();
                    best = best.max(at(u)).max(at(v));
                    if sensor(bound, bound) >= limit {
                        const POINTS: usize = 33;
                        for i in 1..POINTS - 1 {
                            let s = u + (v - u) * i as f64 / (POINTS - 1) as f64;
                            best = best.max(at(s));
                        }
                    }
                });
                best
            }
        };
        let diagnostics = &mut self.frame.diagnostics;
        diagnostics.extrapolated_proximal_mm = first.max(0.0);
        diagnostics.extrapolated_distal_mm = (length - last).max(0.0);
        diagnostics.profile_max_curvature_per_mm = max_curvature;
        diagnostics.profile_max_strain = if plan.curvature_limit_per_mm().is_finite() {
            max_curvature / plan.curvature_limit_per_mm() * plan.strain_limit()
        } else {
            0.0
        };
    }

    /// Steps 12–13, planar: θ(s') = ∫₀^{s'} κ_cm exactly (the spline's antiderivative),
    /// with κ_cm, κ_cm' and κ_cm'' on the output grid in one sorted walk; then
    /// x = ∫ sin θ, y = ∫ cos θ by the Euler–Maclaurin corrected trapezoidal rule with
    /// f = e^{iθ}:
    ///
    /// ```text
    /// ∫₀^{s_i} f = h·[Σ_{k≤i} f_k − (f_0 + f_i)/2] − h²/12·(f'_i − f'_0) + h⁴/720·(f'''_i − f'''_0)
    /// f' = iκ·f,   f''' = (i(κ'' − κ³) − 3κκ')·f
    /// ```
    ///
    /// whose error is O(h⁶) (≈1e-13 mm at the reference grid). e^{iθ} is carried along the
    /// grid by multiplying with e^{iΔθ} (a short series for the small Δθ of a fine grid),
    /// so a frame costs no trigonometric calls; [`planar`] runs the walk eight points at a
    /// time.
    fn integrate_planar(
        plan: &Plan,
        profile: &PiecewiseCubic,
        scratch: &mut PlanarScratch,
        frame: &mut Frame,
    ) {
        let tip = planar::integrate(profile, scratch, plan.step_mm(), &mut frame.centerline);
        frame.tip = frame.centerline[frame.centerline.len() - 1];
        frame.tip_tangent = [tip.sin, tip.cos, 0.0];
        // The rotation by θ from +y toward +x, about −z: x ↦ (cos θ, −sin θ, 0).
        frame.tip_rotation = [
            [tip.cos, tip.sin, 0.0],
            [-tip.sin, tip.cos, 0.0],
            [0.0, 0.0, 1.0],
        ];
        frame.tip_angle_rad = tip.angle_rad;
    }

    /// Steps 12–13, spatial: a rotation-minimising (Bishop) frame (T, N₁, N₂) with
    /// T' = k₁N₁ + k₂N₂, N₁' = −k₁T, N₂' = −k₂T, as its Taylor series on intervals between
    /// the profiles' breaks (the curvature a cubic on each), cut where a majorant bounds
    /// the rest below a rounding, and the position as the series' integral: no step-size
    /// error; see [`spatial`].
    fn integrate_spatial(
        profile: &PiecewiseCubic,
        profile_z: &PiecewiseCubic,
        scratch: &mut SpatialScratch,
        frame: &mut Frame,
    ) {
        let tip = spatial::integrate(profile, profile_z, scratch, &mut frame.centerline);
        let (r, t) = (tip.rotation, tip.tangent());
        frame.tip = frame.centerline[frame.centerline.len() - 1];
        frame.tip_tangent = t;
        frame.tip_rotation = r;
        let cross = (t[0] * t[0] + t[2] * t[2]).sqrt();
        frame.tip_angle_rad = cross.atan2(t[1]);
    }
}

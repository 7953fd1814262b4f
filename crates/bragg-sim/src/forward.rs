//! The forward model: from a manipulator curvature profile and a *truth* sensor to the
//! wavelengths its gratings reflect, and the ground truth to compare a reconstruction with.
//!
//! Per node j at sensor arc s_j (from the sensor tip):
//!
//! 1. **Placement.** Tip-fixed sliding mount: the sensor runs at the channel offset d, on
//!    the inside of positive bends, so ds = (1 − d·κ_cm) ds'; s'_j solves
//!    s_j = ∫_{s'_j}^{L} (1 − d·κ_cm(u)) du (root finding). A node beyond the flexible
//!    segment (s_j > ∫₀^L (1 − d·κ_cm)) sits on the straight proximal shaft at
//!    s'_j = ∫₀^L (1 − d·κ_cm) − s_j < 0, where κ_cm = 0. Bonded mount: s'_j = L − s_j.
//! 2. **Sensor curvature** k = κ_cm/(1 − d·κ_cm) (signed in the bending plane); a profile
//!    with 1 − d·κ_cm ≤ 0 anywhere on [0, L] is an error, never a NaN.
//! 3. **Raw reading.** The compensated direction is φ = φ_c for k ≥ 0 and φ_c + π
//!    otherwise (φ_c = 0 for planar manipulators, the channel direction for spatial
//!    ones); the friction gain C = C_p if cos φ ≥ 0, else C_n; the raw curvature
//!    κ' = |k|/C and raw direction φ' = φ + φ_t (the node's twist offset).
//! 4. **Strain** of each core (eqs. 4–7, the node-matrix convention of reference-model
//!    step 2): ε = κ'·(ℓx cos φ' − ℓz sin φ'), and Δλ/λ₀ = K_ε·ε + K_T·ΔT, λ₀ the truth
//!    sensor's reference wavelength. By default ε is the point value at the grating centre
//!    s_j; optionally its mean over s ∈ [s_j − ℓ/2, s_j + ℓ/2] along the sensor (clipped
//!    at the sensor tip s = 0), with the curvature at each point.
//!
//! A planar [`Profile`] on a spatial manipulator ([`simulate`]) bends in the plane through
//! the channel direction φ_c: the truth centreline is (X cos φ_c, Y, X sin φ_c) for the
//! planar curve (X, Y), which is how the engine's frame orients the φ = 90° direction
//! along z.
//!
//! ## Spatial manipulators ([`simulate_spatial`])
//!
//! The manipulator's curvature vector κ(s') = (κ₁, κ₂) is given in its Bishop frame
//! (T, N₁, N₂), which starts at the base as (+y, +x, +z) — the sensor section frame's φ = 0
//! and φ = 90° directions and the engine's output frame ([`crate::SpatialProfile`]).
//!
//! 1. **Placement.** The sensor runs at the constant offset d·(cos φ_c N₁ + sin φ_c N₂)
//!    from the centreline r(s'): a Bishop frame does not turn about T, so the offset is
//!    constant in it and d/ds' [r + d(cos φ_c N₁ + sin φ_c N₂)] = (1 − d·κ_along)·T with
//!    κ_along = κ₁ cos φ_c + κ₂ sin φ_c = |κ| cos(ψ − φ_c), the component of the curvature
//!    along the channel. So ds = (1 − d·κ_along) ds', and the sensor's tangent and frame are
//!    the manipulator's. The sliding mount solves s_j = ∫_{s'_j}^{L} (1 − d·κ_along) for
//!    s'_j by root finding exactly as in the planar case (nodes past the segment sit on the
//!    straight shaft, κ = 0); bonded: s'_j = L − s_j. 1 − d·κ_along ≤ 0 anywhere is an
//!    error.
//! 2. **Sensor curvature.** With the shared frame, dT/ds = (dT/ds')/(1 − d·κ_along): the
//!    sensor's curvature vector is k = κ/(1 − d·κ_along), in the same (N₁, N₂) components.
//! 3. **Raw reading.** Direction φ = atan2(k₂, k₁), gain C = C_p if cos φ ≥ 0 else C_n,
//!    κ' = |k|/C, φ' = φ + φ_t (exactly step 3 above with the direction now free).
//! 4. **Strain** ε = κ'(ℓx cos φ' − ℓz sin φ') and the wavelength as in step 4 above;
//!    with grating averaging, the mean over the grating of the strain of the curvature
//!    vector at each point.
//! 5. **Truth.** The centreline integrates the frame ODE T' = κ₁N₁ + κ₂N₂, N₁' = −κ₁T,
//!    N₂' = −κ₂T, p' = T by Gauss–Legendre collocation
//!    ([`crate::SpatialProfile::centerline`]); the tip angle is the (unsigned) angle
//!    between the tip tangent and the base tangent +y, as the engine reports it.
//!
//! With κ = κ(s')·(cos φ_c, sin φ_c) this is the planar model in the channel plane.
//!
//! Temperature: [`Temperature::Uniform`], one value per node, or a linear gradient along
//! the sensor ([`Temperature::Gradient`]), each node at its grating centre.

use std::fmt;

use bragg_model::{ManipulatorKind, Mount, Sensor};

use crate::profile::{PlanarCurve, Profile};
use crate::quadrature;
use crate::spatial::SpatialProfile;

/// Temperature change ΔT of the gratings against the reference, K.
#[derive(Debug, Clone, PartialEq)]
pub enum Temperature {
    /// The same ΔT at every node.
    Uniform(f64),
    /// One ΔT per node, in node order.
    PerNode(Vec<f64>),
    /// A linear gradient along the sensor: ΔT(s) = tip + (base − tip)·s/L at each node's
    /// sensor arc s_j, L the flexible length (so `base_k` is the ΔT a node at s = L would
    /// see: the proximal end of the flexible segment for a straight or bonded sensor).
    Gradient {
        /// ΔT at the sensor tip s = 0, K.
        tip_k: f64,
        /// ΔT at s = L, K.
        base_k: f64,
    },
}

impl Default for Temperature {
    fn default() -> Self {
        Temperature::Uniform(0.0)
    }
}

/// Options of the forward model.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ForwardOptions {
    /// ΔT per node (default 0).
    pub temperature: Temperature,
    /// Average the strain over each grating's length (default: the point value at the
    /// grating centre).
    pub grating_average: bool,
    /// A twist of the fiber at this constant rate τ, rad per mm of sensor arc (spatial
    /// frames; default 0): the section turns by ψ(s) = −τ·(s_b − s) at sensor arc s (from
    /// the tip; s_b the arc at the manipulator's base, where the fiber is held), from +x
    /// toward +z, so every core's lever arm turns with it, and a helically wound core's
    /// helix winds at ω + τ — the strain of its changed length, exactly.
    pub twist_rate_rad_per_mm: f64,
}

/// Why a frame cannot be simulated.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ForwardError {
    /// 1 − d·κ_cm ≤ 0: the bend radius is not larger than the channel offset, so the
    /// sensor's curve does not exist.
    OffsetExceeded {
        /// Where, s' in mm.
        arc_mm: f64,
        /// κ_cm there, 1/mm.
        curvature_per_mm: f64,
        /// d, mm.
        offset_mm: f64,
    },
    /// The profile is not a finite number somewhere on [0, L].
    NonFinite {
        /// Where, s' in mm.
        arc_mm: f64,
    },
    /// [`Temperature::PerNode`] with the wrong number of values.
    TemperatureCount {
        /// Nodes of the sensor.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A temperature change is not a finite number.
    NonFiniteTemperature,
    /// A twist rate with a planar profile: the twist turns the section out of the
    /// bending plane, so it needs a spatial shape (and a spatial sensor).
    TwistNeedsSpatialShape,
    /// The twist rate is not a finite number.
    NonFiniteTwist,
}

impl fmt::Display for ForwardError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ForwardError::OffsetExceeded {
                arc_mm,
                curvature_per_mm,
                offset_mm,
            } => write!(
                f,
                "at s' = {arc_mm:.4} mm the curvature {curvature_per_mm:.6} 1/mm bends tighter than the channel offset {offset_mm} mm allows (1 − d·κ ≤ 0)"
            ),
            ForwardError::NonFinite { arc_mm } => {
                write!(f, "the curvature profile is not finite at s' = {arc_mm} mm")
            }
            ForwardError::TemperatureCount { expected, got } => {
                write!(f, "{got} temperature changes given for {expected} nodes")
            }
            ForwardError::NonFiniteTemperature => {
                write!(f, "a temperature change is not a finite number")
            }
            ForwardError::TwistNeedsSpatialShape => write!(
                f,
                "a twist rate needs a spatial shape family (bend-direction, bend-twisting, helix, s-curve-3d, random-smooth-3d) on a spatial sensor"
            ),
            ForwardError::NonFiniteTwist => write!(f, "the twist rate is not a finite number"),
        }
    }
}

impl std::error::Error for ForwardError {}

/// The ground truth of one node.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeTruth {
    /// Node id.
    pub id: String,
    /// Sensor arc s_j from the sensor tip, mm.
    pub sensor_arc_mm: f64,
    /// Where it sits on the manipulator, s'_j from the proximal end, mm.
    pub cdm_arc_mm: f64,
    /// κ_cm(s'_j), 1/mm: signed in the bending plane for a planar profile, the magnitude
    /// |κ| for a spatial one.
    pub cdm_curvature_per_mm: f64,
    /// The sensor's curvature k_j = κ_cm/(1 − d·κ_cm), 1/mm: signed for a planar profile,
    /// the magnitude |k| = |κ|/(1 − d·κ_along) for a spatial one.
    pub sensor_curvature_per_mm: f64,
    /// The manipulator's curvature vector (κ₁, κ₂) at s'_j in the Bishop frame (along +x
    /// and +z at the base), 1/mm; a planar profile's is κ_cm·(cos φ_c, sin φ_c).
    pub cdm_curvature_vector: [f64; 2],
    /// The sensor's curvature vector k = κ/(1 − d·κ_along) in the same components, 1/mm:
    /// what the engine's `curvature_vector` should find.
    pub sensor_curvature_vector: [f64; 2],
    /// ΔT, K.
    pub temperature_k: f64,
}

/// The ground truth of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    /// Arc s' of each centreline point, mm: `samples` points evenly on [0, L].
    pub arc_mm: Vec<f64>,
    /// The manipulator centreline in {cm_p}, mm (z = 0 for planar manipulators).
    pub centerline: Vec<[f64; 3]>,
    /// The tip, mm.
    pub tip: [f64; 3],
    /// The unit tangent at the tip.
    pub tip_tangent: [f64; 3],
    /// Planar profiles: the signed tip angle θ(L) in the bending plane, rad, from +y
    /// toward the positive bending direction (for spatial manipulators the engine reports
    /// |θ(L)|). Spatial profiles: the angle between the tip tangent and the base tangent,
    /// in [0, π].
    pub tip_angle_rad: f64,
    /// Per node, in node order.
    pub nodes: Vec<NodeTruth>,
}

/// A simulated frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulated {
    /// Wavelengths, nm, in [`columns`] order.
    pub wavelengths_nm: Vec<f64>,
    /// What the reconstruction should find.
    pub truth: Truth,
}

/// The frame's column names in the engine's order: nodes in order, within a node its
/// cores in fiber order, each `<fiber id>.<node id>`.
pub fn columns(sensor: &Sensor) -> Vec<String> {
    sensor
        .nodes()
        .iter()
        .flat_map(|node| {
            node.cores()
                .iter()
                .map(move |core| format!("{}.{}", sensor.fibers()[core.fiber()].id(), node.id()))
        })
        .chain(
            sensor
                .reference_gratings()
                .iter()
                .map(|r| format!("{}.{}", sensor.fibers()[r.fiber()].id(), r.id())),
        )
        .collect()
}

/// The wavelengths of the straight sensor at the reference temperature, nm, in
/// [`columns`] order: the reference wavelengths λ₀.
pub fn straight_reference(sensor: &Sensor) -> Vec<f64> {
    sensor
        .nodes()
        .iter()
        .flat_map(|n| n.cores().iter().map(|c| c.reference_wavelength_nm()))
        .chain(
            sensor
                .reference_gratings()
                .iter()
                .map(|r| r.reference_wavelength_nm()),
        )
        .collect()
}

/// The wavelengths of the strain-free reference gratings (after the nodes' columns):
/// λ₀·(1 + K_T·ΔT) with ΔT where each sits — the uniform value, the gradient at its arc
/// position (continued past the flexible length), or, for per-node values, that of the
/// most proximal node.
fn reference_wavelengths(sensor: &Sensor, temperature: &Temperature, out: &mut Vec<f64>) {
    for r in sensor.reference_gratings() {
        let dt = match temperature {
            Temperature::Uniform(t) => *t,
            Temperature::PerNode(values) => values.last().copied().unwrap_or(0.0),
            &Temperature::Gradient { tip_k, base_k } => {
                tip_k
                    + (base_k - tip_k) * r.arc_position_mm()
                        / sensor.manipulator().flexible_length_mm
            }
        };
        out.push(r.reference_wavelength_nm() * (1.0 + r.temperature_coefficient_per_k() * dt));
    }
}

/// The direction φ_c of the bending plane in the sensor frame.
fn channel_direction(sensor: &Sensor) -> f64 {
    match sensor.manipulator().kind {
        ManipulatorKind::Planar => 0.0,
        ManipulatorKind::Spatial {
            channel_direction_rad,
        } => channel_direction_rad,
    }
}

/// The largest |ℓx cos φ' − ℓz sin φ'| of the node's cores for raw direction φ': the
/// strain per unit raw curvature of the farthest core.
fn reach(node: &bragg_model::Node, raw: f64) -> f64 {
    let (s, c) = raw.sin_cos();
    node.cores()
        .iter()
        .map(|core| (core.lever_arm().x * c - core.lever_arm().y * s).abs())
        .fold(0.0, f64::max)
}

/// The largest |κ_cm| (1/mm) for which no core of `sensor` exceeds its strain limit, for
/// either sign of the bend (temperature not counted); at most below 1/d.
pub fn strain_bound(sensor: &Sensor) -> f64 {
    let d = sensor.manipulator().channel_offset_mm;
    let limit = sensor.optics().strain_limit;
    let phi_c = channel_direction(sensor);
    let mut bound = f64::INFINITY;
    for node in sensor.nodes() {
        for (sign, phi) in [(1.0, phi_c), (-1.0, phi_c + std::f64::consts::PI)] {
            let gain = gain(node, phi);
            let raw = phi + node.twist_offset_rad();
            let reach = reach(node, raw);
            if reach == 0.0 {
                continue;
            }
            // Largest |k| of the sensor, then the κ_cm that gives it: k = κ/(1 − dκ).
            let k = limit * gain / reach;
            let kappa = if sign > 0.0 {
                k / (1.0 + d * k)
            } else if d * k < 1.0 {
                k / (1.0 - d * k)
            } else {
                f64::INFINITY
            };
            bound = bound.min(kappa);
        }
    }
    if d > 0.0 { bound.min(1.0 / d) } else { bound }
}

/// The largest |κ| (1/mm) of a bend in *any* direction ψ for which no core of `sensor`
/// exceeds its strain limit (temperature not counted); at most below 1/d.
///
/// Per direction the bound is closed-form — the largest sensor curvature
/// k = ε_max·C(ψ)/max_core |ℓx cos(ψ + φ_t) − ℓz sin(ψ + φ_t)| and κ = k/(1 + d·k·cos(ψ − φ_c))
/// — and this takes its minimum over 3600 directions 0.1° apart plus φ_c and φ_c + π
/// (so it may overstate the exact minimum by the variation within 0.1°).
pub fn strain_bound_any_direction(sensor: &Sensor) -> f64 {
    let d = sensor.manipulator().channel_offset_mm;
    let limit = sensor.optics().strain_limit;
    let phi_c = channel_direction(sensor);
    let mut bound = f64::INFINITY;
    let directions = (0..3600)
        .map(|i| (i as f64 * 0.1).to_radians())
        .chain([phi_c, phi_c + std::f64::consts::PI]);
    for psi in directions {
        for node in sensor.nodes() {
            let raw = psi + node.twist_offset_rad();
            let reach = reach(node, raw);
            if reach == 0.0 {
                continue;
            }
            let k = limit * gain(node, psi) / reach;
            let stretch = 1.0 + d * k * (psi - phi_c).cos();
            let kappa = if stretch > 0.0 {
                k / stretch
            } else {
                f64::INFINITY
            };
            bound = bound.min(kappa);
        }
    }
    if d > 0.0 { bound.min(1.0 / d) } else { bound }
}

/// The friction gain for compensated direction φ (reference-model step 6).
fn gain(node: &bragg_model::Node, phi: f64) -> f64 {
    if phi.cos() >= 0.0 {
        node.friction().positive
    } else {
        node.friction().negative
    }
}

/// The sensor arc ↔ manipulator arc map of one profile, through κ_along(s'), the
/// component of the manipulator's curvature along the channel direction (the signed
/// κ_cm for planar profiles).
struct ArcMap<'a> {
    along: &'a (dyn Fn(f64) -> f64 + 'a),
    breaks: Vec<f64>,
    offset: f64,
    length: f64,
    mount: Mount,
    /// Increasing knots on [0, L] (every ≤ 0.25 mm and at the break points).
    knots: Vec<f64>,
    /// ∫_{knot}^{L} (1 − d·κ_along), decreasing to 0 at L.
    remaining: Vec<f64>,
}

impl<'a> ArcMap<'a> {
    /// Build the map, checking 1 − d·κ_along > 0 and finiteness at every quadrature node
    /// (`along` returns NaN where the profile is not finite).
    fn new(
        along: &'a (dyn Fn(f64) -> f64 + 'a),
        breaks: Vec<f64>,
        sensor: &Sensor,
    ) -> Result<ArcMap<'a>, ForwardError> {
        let m = &sensor.manipulator();
        let (length, offset) = (m.flexible_length_mm, m.channel_offset_mm);
        let mut knots = Vec::new();
        quadrature::pieces(0.0, length, &breaks, 0.25, |a, _| knots.push(a));
        knots.push(length);
        let mut remaining = vec![0.0; knots.len()];
        let mut failure = None;
        let mut stretch = |s: f64| -> f64 {
            let k = along(s);
            let value = 1.0 - offset * k;
            if failure.is_none() {
                if !k.is_finite() {
                    failure = Some(ForwardError::NonFinite { arc_mm: s });
                } else if !(value > 0.0) {
                    failure = Some(ForwardError::OffsetExceeded {
                        arc_mm: s,
                        curvature_per_mm: k,
                        offset_mm: offset,
                    });
                }
            }
            value
        };
        for &s in &knots {
            stretch(s);
        }
        // Neumaier-compensated running sum from the tip: the arcs stay at round-off.
        let (mut sum, mut carry) = (0.0_f64, 0.0_f64);
        for i in (0..knots.len() - 1).rev() {
            let term = quadrature::panel(&mut stretch, knots[i], knots[i + 1]);
            let next = sum + term;
            carry += if sum.abs() >= term.abs() {
                (sum - next) + term
            } else {
                (term - next) + sum
            };
            sum = next;
            remaining[i] = sum + carry;
        }
        if let Some(error) = failure {
            return Err(error);
        }
        Ok(ArcMap {
            along,
            breaks,
            offset,
            length,
            mount: m.mount,
            knots,
            remaining,
        })
    }

    fn stretch(&self, s: f64) -> f64 {
        1.0 - self.offset * (self.along)(s)
    }

    /// The sensor arc of the manipulator point s' ∈ [0, L].
    fn sensor_arc(&self, cdm: f64) -> f64 {
        match self.mount {
            Mount::Bonded => self.length - cdm,
            Mount::TipFixedSliding => {
                let cdm = cdm.clamp(0.0, self.length);
                let i = self.knots.partition_point(|&k| k <= cdm).saturating_sub(1);
                let i = i.min(self.knots.len() - 2);
                self.remaining[i + 1]
                    + quadrature::panel(&mut |u| self.stretch(u), cdm, self.knots[i + 1])
            }
        }
    }

    /// The manipulator arc s' of sensor arc s (s ≥ 0; < 0 on the proximal shaft).
    fn cdm_arc(&self, s: f64) -> f64 {
        match self.mount {
            Mount::Bonded => self.length - s,
            Mount::TipFixedSliding => {
                let total = self.remaining[0];
                if s >= total {
                    return total - s;
                }
                if s <= 0.0 {
                    return self.length;
                }
                // remaining is decreasing: the first knot index with remaining < s.
                let upper = self
                    .remaining
                    .partition_point(|&r| r >= s)
                    .min(self.knots.len() - 1);
                let (lo, hi) = (self.knots[upper - 1], self.knots[upper]);
                let base = self.remaining[upper];
                let g = |u: f64| {
                    let value = base + quadrature::panel(&mut |v| self.stretch(v), u, hi) - s;
                    (value, -self.stretch(u))
                };
                quadrature::find_root(g, lo, hi, 1e-15 * self.length).unwrap_or(0.5 * (lo + hi))
            }
        }
    }

    /// Is s' on the flexible segment (elsewhere the manipulator is straight)?
    fn on_segment(&self, cdm: f64) -> bool {
        (0.0..=self.length).contains(&cdm)
    }
}

/// The strain ε of `core` of `node` when the sensor's signed curvature is k.
fn core_strain(
    node: &bragg_model::Node,
    core: &bragg_model::NodeCore,
    s_arc: f64,
    phi_c: f64,
    k: f64,
) -> f64 {
    let phi = if k >= 0.0 {
        phi_c
    } else {
        phi_c + std::f64::consts::PI
    };
    let raw_curvature = k.abs() / gain(node, phi);
    let raw_direction = phi + node.twist_offset_rad();
    let (s, c) = raw_direction.sin_cos();
    let arm = core.lever_arm_at(s_arc);
    raw_curvature * (arm.x * c - arm.y * s)
}

/// The strain ε of `core` of `node` when the sensor's curvature vector is k = (k₁, k₂):
/// its direction φ = atan2(k₂, k₁), the gain C(φ), κ' = |k|/C, φ' = φ + φ_t and
/// ε = κ'(ℓx cos φ' − ℓz sin φ').
/// A helical core's lever arm is taken at sensor arc `s_arc`.
///
/// For a fiber twisting at rate τ whose section has turned by ψ at `s_arc`: the lever arm turned by ψ (about the neutral axis), plus for a helically wound
/// core (radius r, rate ω) the strain of its helix wound at ω + τ instead of ω,
/// √(1 + r²(ω + τ)²)/√(1 + r²ω²) − 1 (a straight core keeps its length).
fn core_strain_twisted(
    node: &bragg_model::Node,
    core: &bragg_model::NodeCore,
    s_arc: f64,
    k: [f64; 2],
    tau: f64,
    psi: f64,
) -> f64 {
    let twist = match &core.helix() {
        Some(h) if tau != 0.0 => {
            let (r, w) = (h.radius_mm, h.rate_rad_per_mm);
            ((1.0 + (r * (w + tau)).powi(2)) / (1.0 + (r * w).powi(2))).sqrt() - 1.0
        }
        _ => 0.0,
    };
    let magnitude = k[0].hypot(k[1]);
    if magnitude == 0.0 {
        return twist;
    }
    let phi = k[1].atan2(k[0]);
    let raw_curvature = magnitude / gain(node, phi);
    let raw_direction = phi + node.twist_offset_rad();
    let (s, c) = raw_direction.sin_cos();
    let a = core.lever_arm_at(s_arc);
    let (sp, cp) = psi.sin_cos();
    let arm = bragg_model::math::Vec2::new(a.x * cp - a.y * sp, a.x * sp + a.y * cp);
    raw_curvature * (arm.x * c - arm.y * s) + twist
}

/// ΔT per node from the options, checked.
fn temperatures(sensor: &Sensor, temperature: &Temperature) -> Result<Vec<f64>, ForwardError> {
    let n = sensor.nodes().len();
    let values = match temperature {
        Temperature::Uniform(t) => vec![*t; n],
        Temperature::PerNode(values) => {
            if values.len() != n {
                return Err(ForwardError::TemperatureCount {
                    expected: n,
                    got: values.len(),
                });
            }
            values.clone()
        }
        &Temperature::Gradient { tip_k, base_k } => {
            let length = sensor.manipulator().flexible_length_mm;
            sensor
                .nodes()
                .iter()
                .map(|node| tip_k + (base_k - tip_k) * node.arc_position_mm() / length)
                .collect()
        }
    };
    if values.iter().any(|t| !t.is_finite()) {
        return Err(ForwardError::NonFiniteTemperature);
    }
    Ok(values)
}

/// The wavelength of `core` at strain ε and temperature change ΔT, with the core's own
/// K_ε and K_T (eq. 3). A temperature-reference core is strain-free: it sees ΔT only.
fn wavelength(_sensor: &Sensor, core: &bragg_model::NodeCore, strain: f64, dt: f64) -> f64 {
    let strain = if core.temperature_only() { 0.0 } else { strain };
    let ratio = core.strain_coefficient() * strain + core.temperature_coefficient_per_k() * dt;
    core.reference_wavelength_nm() * (1.0 + ratio)
}

/// The grating window [lo, hi] of `core` at node arc s_j, clipped at the sensor tip, if
/// the strain is to be averaged over it.
fn grating_window(
    options: &ForwardOptions,
    core: &bragg_model::NodeCore,
    s_j: f64,
) -> Option<(f64, f64)> {
    (options.grating_average && core.grating_length_mm() > 0.0).then(|| {
        let lo = (s_j - 0.5 * core.grating_length_mm()).max(0.0);
        (lo, s_j + 0.5 * core.grating_length_mm())
    })
}

/// Simulate one frame of `sensor` bent by the planar `profile` (in the channel plane of a
/// spatial manipulator).
pub fn simulate(
    sensor: &Sensor,
    profile: &Profile,
    options: &ForwardOptions,
) -> Result<Simulated, ForwardError> {
    let n = sensor.nodes().len();
    if options.twist_rate_rad_per_mm != 0.0 {
        return Err(if options.twist_rate_rad_per_mm.is_finite() {
            ForwardError::TwistNeedsSpatialShape
        } else {
            ForwardError::NonFiniteTwist
        });
    }
    let temperatures = temperatures(sensor, &options.temperature)?;
    let along = |s: f64| profile.curvature(s);
    let map = ArcMap::new(&along, profile.breaks(), sensor)?;
    let d = sensor.manipulator().channel_offset_mm;
    let phi_c = channel_direction(sensor);
    let curvature = |cdm: f64| {
        if map.on_segment(cdm) {
            profile.curvature(cdm)
        } else {
            0.0
        }
    };
    let sensor_curvature = |cdm: f64| {
        let kappa = curvature(cdm);
        kappa / (1.0 - d * kappa)
    };
    // Break points of the profile in sensor arc, for the grating averages.
    let sensor_breaks: Vec<f64> = map
        .breaks
        .iter()
        .filter(|&&b| b > 0.0 && b < map.length)
        .map(|&b| map.sensor_arc(b))
        .collect();
    let (sin_c, cos_c) = plane_direction(phi_c);
    let mut wavelengths = Vec::with_capacity(columns(sensor).len());
    let mut nodes = Vec::with_capacity(n);
    for (node, &dt) in sensor.nodes().iter().zip(&temperatures) {
        let s_j = node.arc_position_mm();
        let cdm = map.cdm_arc(s_j);
        let kappa = curvature(cdm);
        let k = kappa / (1.0 - d * kappa);
        for core in node.cores() {
            let strain = match grating_window(options, core, s_j) {
                Some((lo, hi)) => {
                    let total = quadrature::integrate(
                        |s| core_strain(node, core, s, phi_c, sensor_curvature(map.cdm_arc(s))),
                        lo,
                        hi,
                        &sensor_breaks,
                    );
                    total / (hi - lo)
                }
                None => core_strain(node, core, s_j, phi_c, k),
            };
            wavelengths.push(wavelength(sensor, core, strain, dt));
        }
        nodes.push(NodeTruth {
            id: node.id().to_owned(),
            sensor_arc_mm: s_j,
            cdm_arc_mm: cdm,
            cdm_curvature_per_mm: kappa,
            sensor_curvature_per_mm: k,
            cdm_curvature_vector: [kappa * cos_c, kappa * sin_c],
            sensor_curvature_vector: [k * cos_c, k * sin_c],
            temperature_k: dt,
        });
    }
    reference_wavelengths(sensor, &options.temperature, &mut wavelengths);
    let curve = profile.centerline(
        sensor.manipulator().flexible_length_mm,
        sensor.reconstruction().samples.get(),
    );
    Ok(Simulated {
        wavelengths_nm: wavelengths,
        truth: truth(curve, phi_c, nodes),
    })
}

/// Simulate one frame of a spatial manipulator's `sensor` bent by the curvature-vector
/// profile `profile` (see the module documentation). On a planar sensor (φ_c = 0) the
/// channel component is κ₁ and the out-of-plane κ₂ still reaches the cores: the
/// wavelengths are what such a bend would make, whatever a planar reconstruction makes of
/// them.
pub fn simulate_spatial(
    sensor: &Sensor,
    profile: &SpatialProfile,
    options: &ForwardOptions,
) -> Result<Simulated, ForwardError> {
    let n = sensor.nodes().len();
    let temperatures = temperatures(sensor, &options.temperature)?;
    let phi_c = channel_direction(sensor);
    let (sin_c, cos_c) = plane_direction(phi_c);
    let along = |s: f64| {
        let k = profile.curvature(s);
        if k[0].is_finite() && k[1].is_finite() {
            k[0] * cos_c + k[1] * sin_c
        } else {
            f64::NAN
        }
    };
    let map = ArcMap::new(&along, profile.breaks(), sensor)?;
    let d = sensor.manipulator().channel_offset_mm;
    let curvature = |cdm: f64| {
        if map.on_segment(cdm) {
            profile.curvature(cdm)
        } else {
            [0.0; 2]
        }
    };
    // k = κ/(1 − d·κ_along): the offset curve shares the manipulator's tangent and frame.
    let sensor_curvature = |kappa: [f64; 2]| {
        let stretch = 1.0 - d * (kappa[0] * cos_c + kappa[1] * sin_c);
        [kappa[0] / stretch, kappa[1] / stretch]
    };
    let sensor_breaks: Vec<f64> = map
        .breaks
        .iter()
        .filter(|&&b| b > 0.0 && b < map.length)
        .map(|&b| map.sensor_arc(b))
        .collect();
    let mut wavelengths = Vec::with_capacity(columns(sensor).len());
    let mut nodes = Vec::with_capacity(n);
    let tau = options.twist_rate_rad_per_mm;
    if !tau.is_finite() {
        return Err(ForwardError::NonFiniteTwist);
    }
    let s_base = map.sensor_arc(0.0);
    let psi = |s: f64| -tau * (s_base - s);
    for (node, &dt) in sensor.nodes().iter().zip(&temperatures) {
        let s_j = node.arc_position_mm();
        let cdm = map.cdm_arc(s_j);
        let kappa = curvature(cdm);
        let k = sensor_curvature(kappa);
        for core in node.cores() {
            let strain = match grating_window(options, core, s_j) {
                Some((lo, hi)) => {
                    let total = quadrature::integrate(
                        |s| {
                            core_strain_twisted(
                                node,
                                core,
                                s,
                                sensor_curvature(curvature(map.cdm_arc(s))),
                                tau,
                                psi(s),
                            )
                        },
                        lo,
                        hi,
                        &sensor_breaks,
                    );
                    total / (hi - lo)
                }
                None => core_strain_twisted(node, core, s_j, k, tau, psi(s_j)),
            };
            wavelengths.push(wavelength(sensor, core, strain, dt));
        }
        nodes.push(NodeTruth {
            id: node.id().to_owned(),
            sensor_arc_mm: s_j,
            cdm_arc_mm: cdm,
            cdm_curvature_per_mm: kappa[0].hypot(kappa[1]),
            sensor_curvature_per_mm: k[0].hypot(k[1]),
            cdm_curvature_vector: kappa,
            sensor_curvature_vector: k,
            temperature_k: dt,
        });
    }
    reference_wavelengths(sensor, &options.temperature, &mut wavelengths);
    let curve = profile.centerline(
        sensor.manipulator().flexible_length_mm,
        sensor.reconstruction().samples.get(),
    );
    let tip_angle_rad = curve.tip_angle();
    let tip = curve.tip();
    let tip_tangent = curve.tip_tangent();
    Ok(Simulated {
        wavelengths_nm: wavelengths,
        truth: Truth {
            arc_mm: curve.arc,
            centerline: curve.points,
            tip,
            tip_tangent,
            tip_angle_rad,
            nodes,
        },
    })
}

/// A frame's shape: a planar profile or a spatial one.
#[derive(Debug, Clone)]
pub enum Shape {
    /// Bends in the channel plane ([`simulate`]).
    Planar(Profile),
    /// A curvature vector in the Bishop frame ([`simulate_spatial`]).
    Spatial(SpatialProfile),
}

impl Shape {
    /// Does it need a spatial manipulator?
    pub fn is_spatial(&self) -> bool {
        matches!(self, Shape::Spatial(_))
    }
}

/// [`simulate`] or [`simulate_spatial`], whichever `shape` is.
pub fn simulate_shape(
    sensor: &Sensor,
    shape: &Shape,
    options: &ForwardOptions,
) -> Result<Simulated, ForwardError> {
    match shape {
        Shape::Planar(profile) => simulate(sensor, profile, options),
        Shape::Spatial(profile) => simulate_spatial(sensor, profile, options),
    }
}

/// (sin φ_c, cos φ_c), exactly (0, 1) for φ_c = 0.
fn plane_direction(phi_c: f64) -> (f64, f64) {
    if phi_c == 0.0 {
        (0.0, 1.0)
    } else {
        phi_c.sin_cos()
    }
}

fn truth(curve: PlanarCurve, phi_c: f64, nodes: Vec<NodeTruth>) -> Truth {
    let (s, c) = plane_direction(phi_c);
    let centerline: Vec<[f64; 3]> = curve
        .points
        .iter()
        .map(|&[x, y]| [x * c, y, x * s])
        .collect();
    let tip = centerline.last().copied().unwrap_or([0.0; 3]);
    let tip_angle_rad = curve.tip_angle();
    let (sin_t, cos_t) = tip_angle_rad.sin_cos();
    Truth {
        arc_mm: curve.arc,
        centerline,
        tip,
        tip_tangent: [sin_t * c, cos_t, sin_t * s],
        tip_angle_rad,
        nodes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference() -> Sensor {
        let text = include_str!("../../../sensors/reference-cdm.yaml");
        bragg_model::load(text.as_bytes())
            .expect("the reference sensor is valid")
            .sensor
    }

    #[test]
    fn columns_follow_the_engine_order() {
        assert_eq!(
            columns(&reference()),
            ["f1.aa1", "f2.aa1", "f1.aa2", "f2.aa2", "f1.aa3", "f2.aa3"]
        );
        assert_eq!(
            straight_reference(&reference()),
            [1535.0, 1540.0, 1545.0, 1550.0, 1555.0, 1560.0]
        );
    }

    #[test]
    fn straight_and_heated() {
        let sensor = reference();
        let options = ForwardOptions {
            temperature: Temperature::Uniform(10.0),
            ..ForwardOptions::default()
        };
        let sim = simulate(&sensor, &Profile::Constant(0.0), &options).expect("simulates");
        let kt = sensor.optics().temperature_coefficient_per_k;
        for (got, l0) in sim.wavelengths_nm.iter().zip(straight_reference(&sensor)) {
            assert!((got - l0 * (1.0 + 10.0 * kt)).abs() < 1e-12);
        }
        for (j, node) in sim.truth.nodes.iter().enumerate() {
            assert!((node.cdm_arc_mm - (35.0 - [5.0, 15.0, 25.0][j])).abs() < 1e-13);
        }
    }

    #[test]
    fn offset_exceeded_is_an_error_not_nan() {
        let sensor = reference();
        let d = sensor.manipulator().channel_offset_mm;
        let err = simulate(
            &sensor,
            &Profile::Constant(1.0 / d),
            &ForwardOptions::default(),
        )
        .expect_err("too tight");
        assert!(matches!(err, ForwardError::OffsetExceeded { .. }), "{err}");
        let err = simulate(
            &sensor,
            &Profile::custom(|s| if s > 30.0 { f64::NAN } else { 0.0 }, vec![]),
            &ForwardOptions::default(),
        )
        .expect_err("NaN");
        assert!(matches!(err, ForwardError::NonFinite { .. }), "{err}");
        let err = simulate(
            &sensor,
            &Profile::Constant(0.0),
            &ForwardOptions {
                temperature: Temperature::PerNode(vec![1.0]),
                ..ForwardOptions::default()
            },
        )
        .expect_err("count");
        assert_eq!(
            err,
            ForwardError::TemperatureCount {
                expected: 3,
                got: 1
            }
        );
    }
}

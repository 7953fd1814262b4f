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
//! Spatial manipulators bend in the plane through the channel direction φ_c: the truth
//! centreline is (X cos φ_c, Y, X sin φ_c) for the planar curve (X, Y), which is how the
//! engine's frame orients the φ = 90° direction along z.

use std::fmt;

use bragg_model::{ManipulatorKind, Mount, Sensor};

use crate::profile::{PlanarCurve, Profile};
use crate::quadrature;

/// Temperature change ΔT of the gratings against the reference, K.
#[derive(Debug, Clone, PartialEq)]
pub enum Temperature {
    /// The same ΔT at every node.
    Uniform(f64),
    /// One ΔT per node, in node order.
    PerNode(Vec<f64>),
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
    /// κ_cm(s'_j), 1/mm.
    pub cdm_curvature_per_mm: f64,
    /// The sensor's signed curvature k_j = κ_cm/(1 − d·κ_cm), 1/mm.
    pub sensor_curvature_per_mm: f64,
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
    /// The signed tip angle θ(L) in the bending plane, rad, from +y toward the positive
    /// bending direction (for spatial manipulators the engine reports |θ(L)|).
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
        .nodes
        .iter()
        .flat_map(|node| {
            node.cores
                .iter()
                .map(move |core| format!("{}.{}", sensor.fibers[core.fiber].id, node.id))
        })
        .collect()
}

/// The wavelengths of the straight sensor at the reference temperature, nm, in
/// [`columns`] order: the reference wavelengths λ₀.
pub fn straight_reference(sensor: &Sensor) -> Vec<f64> {
    sensor
        .nodes
        .iter()
        .flat_map(|n| n.cores.iter().map(|c| c.reference_wavelength_nm))
        .collect()
}

/// The direction φ_c of the bending plane in the sensor frame.
fn channel_direction(sensor: &Sensor) -> f64 {
    match sensor.manipulator.kind {
        ManipulatorKind::Planar => 0.0,
        ManipulatorKind::Spatial {
            channel_direction_rad,
        } => channel_direction_rad,
    }
}

/// The largest |κ_cm| (1/mm) for which no core of `sensor` exceeds its strain limit, for
/// either sign of the bend (temperature not counted); at most below 1/d.
pub fn strain_bound(sensor: &Sensor) -> f64 {
    let d = sensor.manipulator.channel_offset_mm;
    let limit = sensor.optics.strain_limit;
    let phi_c = channel_direction(sensor);
    let mut bound = f64::INFINITY;
    for node in &sensor.nodes {
        for (sign, phi) in [(1.0, phi_c), (-1.0, phi_c + std::f64::consts::PI)] {
            let gain = gain(node, phi);
            let raw = phi + node.twist_offset_rad;
            let reach = node
                .cores
                .iter()
                .map(|c| (c.lever_arm.x * raw.cos() - c.lever_arm.y * raw.sin()).abs())
                .fold(0.0, f64::max);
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

/// The friction gain for compensated direction φ (reference-model step 6).
fn gain(node: &bragg_model::Node, phi: f64) -> f64 {
    if phi.cos() >= 0.0 {
        node.friction.positive
    } else {
        node.friction.negative
    }
}

/// The sensor arc ↔ manipulator arc map of one profile.
struct ArcMap<'a> {
    profile: &'a Profile,
    breaks: Vec<f64>,
    offset: f64,
    length: f64,
    mount: Mount,
    /// Increasing knots on [0, L] (every ≤ 0.25 mm and at the break points).
    knots: Vec<f64>,
    /// ∫_{knot}^{L} (1 − d·κ_cm), decreasing to 0 at L.
    remaining: Vec<f64>,
}

impl<'a> ArcMap<'a> {
    /// Build the map, checking 1 − d·κ_cm > 0 and finiteness at every quadrature node.
    fn new(profile: &'a Profile, sensor: &Sensor) -> Result<ArcMap<'a>, ForwardError> {
        let m = &sensor.manipulator;
        let (length, offset) = (m.flexible_length_mm, m.channel_offset_mm);
        let breaks = profile.breaks();
        let mut knots = Vec::new();
        quadrature::pieces(0.0, length, &breaks, 0.25, |a, _| knots.push(a));
        knots.push(length);
        let mut remaining = vec![0.0; knots.len()];
        let mut failure = None;
        let mut stretch = |s: f64| -> f64 {
            let k = profile.curvature(s);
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
            profile,
            breaks,
            offset,
            length,
            mount: m.mount,
            knots,
            remaining,
        })
    }

    fn stretch(&self, s: f64) -> f64 {
        1.0 - self.offset * self.profile.curvature(s)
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

    /// κ_cm at s' (0 off the flexible segment).
    fn curvature(&self, cdm: f64) -> f64 {
        if (0.0..=self.length).contains(&cdm) {
            self.profile.curvature(cdm)
        } else {
            0.0
        }
    }
}

/// The strain ε of `core` of `node` when the sensor's signed curvature is k.
fn core_strain(node: &bragg_model::Node, core: &bragg_model::NodeCore, phi_c: f64, k: f64) -> f64 {
    let phi = if k >= 0.0 {
        phi_c
    } else {
        phi_c + std::f64::consts::PI
    };
    let raw_curvature = k.abs() / gain(node, phi);
    let raw_direction = phi + node.twist_offset_rad;
    let (s, c) = raw_direction.sin_cos();
    raw_curvature * (core.lever_arm.x * c - core.lever_arm.y * s)
}

/// Simulate one frame of `sensor` bent by `profile`.
pub fn simulate(
    sensor: &Sensor,
    profile: &Profile,
    options: &ForwardOptions,
) -> Result<Simulated, ForwardError> {
    let n = sensor.nodes.len();
    let temperatures = match &options.temperature {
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
    };
    if temperatures.iter().any(|t| !t.is_finite()) {
        return Err(ForwardError::NonFiniteTemperature);
    }
    let map = ArcMap::new(profile, sensor)?;
    let d = sensor.manipulator.channel_offset_mm;
    let phi_c = channel_direction(sensor);
    let optics = &sensor.optics;
    let sensor_curvature = |cdm: f64| {
        let kappa = map.curvature(cdm);
        kappa / (1.0 - d * kappa)
    };
    // Break points of the profile in sensor arc, for the grating averages.
    let sensor_breaks: Vec<f64> = map
        .breaks
        .iter()
        .filter(|&&b| b > 0.0 && b < map.length)
        .map(|&b| map.sensor_arc(b))
        .collect();
    let mut wavelengths = Vec::with_capacity(columns(sensor).len());
    let mut nodes = Vec::with_capacity(n);
    for (node, &dt) in sensor.nodes.iter().zip(&temperatures) {
        let s_j = node.arc_position_mm;
        let cdm = map.cdm_arc(s_j);
        let kappa = map.curvature(cdm);
        let k = kappa / (1.0 - d * kappa);
        for core in &node.cores {
            let strain = if options.grating_average && core.grating_length_mm > 0.0 {
                let lo = (s_j - 0.5 * core.grating_length_mm).max(0.0);
                let hi = s_j + 0.5 * core.grating_length_mm;
                let total = quadrature::integrate(
                    |s| core_strain(node, core, phi_c, sensor_curvature(map.cdm_arc(s))),
                    lo,
                    hi,
                    &sensor_breaks,
                );
                total / (hi - lo)
            } else {
                core_strain(node, core, phi_c, k)
            };
            let ratio =
                optics.strain_coefficient * strain + optics.temperature_coefficient_per_k * dt;
            wavelengths.push(core.reference_wavelength_nm * (1.0 + ratio));
        }
        nodes.push(NodeTruth {
            id: node.id.clone(),
            sensor_arc_mm: s_j,
            cdm_arc_mm: cdm,
            cdm_curvature_per_mm: kappa,
            sensor_curvature_per_mm: k,
            temperature_k: dt,
        });
    }
    let curve = profile.centerline(
        sensor.manipulator.flexible_length_mm,
        sensor.reconstruction.samples,
    );
    Ok(Simulated {
        wavelengths_nm: wavelengths,
        truth: truth(curve, phi_c, nodes),
    })
}

fn truth(curve: PlanarCurve, phi_c: f64, nodes: Vec<NodeTruth>) -> Truth {
    let (s, c) = if phi_c == 0.0 {
        (0.0, 1.0)
    } else {
        phi_c.sin_cos()
    };
    let centerline: Vec<[f64; 3]> = curve
        .points
        .iter()
        .map(|&[x, y]| [x * c, y, x * s])
        .collect();
    let tip = centerline.last().copied().unwrap_or([0.0; 3]);
    let tip_angle_rad = curve.tip_angle();
    Truth {
        arc_mm: curve.arc,
        centerline,
        tip,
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
        let kt = sensor.optics.temperature_coefficient_per_k;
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
        let d = sensor.manipulator.channel_offset_mm;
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

//! The description types: plain serde structs, one per YAML mapping.
//!
//! Every field carries its unit in its name and a doc comment that becomes the JSON-schema
//! description an editor shows. Alternatives are tagged with `kind`; nothing is guessed
//! from which fields happen to be present. The only defaults are choices with an obvious
//! standard (interpolation, extrapolation, sample count, the fiber strain limit), and the
//! schema states them.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A fiber Bragg grating shape sensor and the manipulator it is mounted in.
///
/// Frames: the cross-section frame {n} has its origin at a point of the designer's choice
/// (the reference sensor uses the NiTi rod centre), +x toward fiber 1 and +z across. Arc
/// length `s` along the sensor runs from its distal tip toward the proximal end. In the
/// right-handed output frame (x the φ = 0 bending direction, toward the channel of a planar
/// manipulator; y along the straight base tangent; z the φ = 90° direction) a section point
/// (x_mm, z_mm) lies at (−x_mm, z_mm): the section drawn with x_mm to the right and z_mm up
/// is seen from the distal tip looking toward the base, and a bend toward output +x
/// stretches a core on the section's +x side of the neutral axis (docs/reference-model.md,
/// "Units and frames").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SensorDescription {
    /// Short identifier of the design, used in reports (for example `reference-cdm`).
    pub name: String,
    /// One or two sentences on what this sensor is.
    #[serde(default)]
    pub description: String,
    /// Where the values come from: paper, drawing, calibration run. Calibration commands
    /// append to it.
    #[serde(default)]
    pub provenance: Vec<String>,
    /// Length of the sensing unit from its distal tip, in mm. Every grating must lie
    /// within it.
    pub sensor_length_mm: f64,
    /// Optical response of the gratings: strain and temperature coefficients.
    pub optics: Optics,
    /// The sensing unit's cross-section: circular solids, holes and fiber cores.
    pub cross_section: CrossSection,
    /// The optical fibers, each with one core element and its gratings.
    pub fibers: Vec<Fiber>,
    /// The active areas (nodes): arc positions, lever arms and compensation.
    pub nodes: Vec<Node>,
    /// The manipulator the sensor sits in and how it is mounted.
    #[serde(deserialize_with = "crate::located::tagged")]
    pub manipulator: Manipulator,
    /// Reconstruction choices; each has a standard default.
    #[serde(default)]
    pub reconstruction: Reconstruction,
    /// How the gratings reach an interrogator (channels and peak windows); needed to
    /// read a live interrogator, optional otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acquisition: Option<crate::Acquisition>,
}

/// Optical response of the gratings (eq. 3: Δλ/λ₀ = K_ε·ε + K_T·ΔT).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Optics {
    /// Strain response K_ε, given directly or through the photo-elastic coefficient.
    #[serde(deserialize_with = "crate::located::tagged")]
    pub strain_response: StrainResponse,
    /// Temperature coefficient K_T, relative wavelength shift per kelvin, in 1/K.
    pub temperature_coefficient_per_k: f64,
    /// How temperature enters the node equations: `none`, or `common_mode` (one ΔT per
    /// active area shared by all its cores: the third column of eq. 8).
    pub temperature_compensation: TemperatureCompensation,
    /// Largest axial strain a fiber may carry, in percent. Default 1.5 %.
    #[serde(default = "default_strain_limit_percent")]
    #[schemars(default = "default_strain_limit_percent")]
    pub strain_limit_percent: f64,
    /// Smallest spacing of two reference wavelengths in one fiber that the interrogator
    /// can tell apart, in nm. Default 1.0 nm: a few times the 0.1–0.3 nm bandwidth of a
    /// millimetre-long grating, so that two peaks stay resolved at rest.
    #[serde(default = "default_min_peak_spacing_nm")]
    #[schemars(default = "default_min_peak_spacing_nm")]
    pub min_peak_spacing_nm: f64,
}

fn default_strain_limit_percent() -> f64 {
    1.5
}

fn default_min_peak_spacing_nm() -> f64 {
    1.0
}

/// The strain coefficient K_ε of eq. (3), in one of two equivalent forms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum StrainResponse {
    /// K_ε given directly (dimensionless; about 0.78 for silica).
    StrainCoefficient {
        /// K_ε, dimensionless.
        strain_coefficient: f64,
    },
    /// K_ε = 1 − p_ε from the effective photo-elastic coefficient p_ε.
    PhotoElastic {
        /// p_ε, dimensionless (about 0.22 for silica).
        photo_elastic_coefficient: f64,
    },
}

/// Temperature handling in the node equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TemperatureCompensation {
    /// No temperature term: node matrices have only the two bending columns.
    None,
    /// One common-mode term K_T·ΔT per active area (eq. 8's third column of ones),
    /// solved for by least squares together with the bending terms.
    CommonMode,
    /// The temperature term of each active area is read from its `temperature_reference`
    /// cores alone (cores that see temperature only, such as the central core of a
    /// multicore fiber, or a fiber loose in its lumen), and subtracted from the others
    /// before their bending terms are solved for.
    ReferenceCore,
    /// The temperature term of every active area is read from the fibers'
    /// `reference_gratings` (strain-free gratings anywhere along a fiber, such as in the
    /// handle, outside the flexible length), assumed to see the same ΔT.
    ReferenceGrating,
}

/// A strain-free grating used as a temperature reference (`reference_grating`
/// compensation): packaged loose or placed where the fiber does not bend.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReferenceGrating {
    /// Id, unique within its fiber; its column is `<fiber id>.<id>` (or
    /// `<fiber id>.<core id>.<id>`).
    pub id: String,
    /// Where it sits along the fiber from the sensor's distal tip, in mm; it may lie
    /// beyond the sensor and the flexible length (in the handle).
    pub arc_position_mm: f64,
    /// Nominal Bragg wavelength at the reference temperature, in nm.
    pub reference_wavelength_nm: f64,
    /// Grating length, in mm.
    pub length_mm: f64,
}

/// The cross-section: a list of circular elements, the truth from which the neutral axis,
/// bending stiffness and design lever arms are computed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CrossSection {
    /// Circular elements. A hole removes material from its host; a solid or core adds its
    /// own. Elements may sit inside a host (a fiber in a lumen), which is checked.
    #[serde(deserialize_with = "crate::located::tagged_seq")]
    pub elements: Vec<Element>,
}

/// A point in the cross-section frame {n}, drawn with x_mm to the right and z_mm up as
/// seen from the sensor's distal tip looking toward the base.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Point {
    /// x coordinate in mm (toward fiber 1 in the reference sensor). Section +x points along
    /// the output frame's −x: a bend toward output +x (φ = 0) stretches a core on the +x
    /// side of the neutral axis.
    pub x_mm: f64,
    /// z coordinate in mm (toward the tube centre in the reference sensor). Section +z
    /// points along the output frame's +z: a bend toward output +z (φ = 90°) compresses a
    /// core on the +z side of the neutral axis.
    pub z_mm: f64,
}

/// One circular element of the cross-section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Element {
    /// Solid material (tube body, stiffening rod).
    Solid {
        /// Unique element id.
        id: String,
        /// Diameter in mm.
        diameter_mm: f64,
        /// Centre in the section frame.
        center: Point,
        /// Young's modulus in GPa.
        youngs_modulus_gpa: f64,
        /// Optional element this one sits inside (a rod in a lumen); checked for containment.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        host: Option<String>,
    },
    /// A hole (lumen) cut from its host; it removes the host's material.
    Hole {
        /// Unique element id.
        id: String,
        /// Diameter in mm.
        diameter_mm: f64,
        /// Centre in the section frame.
        center: Point,
        /// The solid this hole is cut from; its modulus is the one removed.
        host: String,
    },
    /// A multicore fiber: a glass cladding (a solid circle) holding several cores at
    /// given positions from its centre. A fiber names it with `multicore:` and lists its
    /// cores with their gratings.
    Multicore {
        /// Unique element id; a fiber names it as its `multicore` element.
        id: String,
        /// Diameter of the cladding (with its coating if that carries load), in mm.
        diameter_mm: f64,
        /// Centre of the fiber in the section frame.
        center: Point,
        /// Young's modulus of the fiber, in GPa.
        youngs_modulus_gpa: f64,
        /// Optional element this one sits inside (the lumen it is glued in); checked.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        host: Option<String>,
        /// The cores, each by its position relative to the fiber centre.
        #[serde(deserialize_with = "crate::located::tagged_seq")]
        cores: Vec<MulticoreCore>,
    },
    /// An optical fiber (its coated cross-section, as a solid) whose centre is a core.
    Core {
        /// Unique element id; a fiber names it as its core.
        id: String,
        /// Diameter in mm (the coated fiber, which carries load).
        diameter_mm: f64,
        /// Centre in the section frame: where the core and its gratings sit.
        center: Point,
        /// Young's modulus in GPa.
        youngs_modulus_gpa: f64,
        /// Optional element this one sits inside (the lumen it is glued in); checked.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        host: Option<String>,
    },
}

impl Element {
    /// The element's id.
    pub fn id(&self) -> &str {
        match self {
            Element::Solid { id, .. }
            | Element::Hole { id, .. }
            | Element::Core { id, .. }
            | Element::Multicore { id, .. } => id,
        }
    }
}

/// One core of a multicore fiber, placed relative to the fiber's centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MulticoreCore {
    /// At radius r and angle α from the fiber centre: offset (r cos α, r sin α) in the
    /// section frame (α from +x toward +z). r = 0 is the central core.
    Polar {
        /// Core id, unique within its fiber.
        id: String,
        /// Distance from the fiber centre, in mm (≥ 0).
        radius_mm: f64,
        /// Angle from the section's +x axis toward +z, in degrees (at the sensor's distal
        /// tip, s = 0, for a helical core).
        angle_deg: f64,
        /// The core is wound helically about the fiber axis (a spun multicore fiber).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        helix: Option<Helix>,
    },
    /// At offset (x, z) from the fiber centre.
    Cartesian {
        /// Core id, unique within its fiber.
        id: String,
        /// x offset from the fiber centre, in mm (at s = 0 for a helical core).
        x_mm: f64,
        /// z offset from the fiber centre, in mm (at s = 0 for a helical core).
        z_mm: f64,
        /// The core is wound helically about the fiber axis (a spun multicore fiber).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        helix: Option<Helix>,
    },
}

/// A helically wound core: its angle about the fiber axis turns with arc length,
/// θ(s) = θ₀ + phase ± 2π·s/pitch (+ for right-handed), s from the sensor's distal tip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Helix {
    /// Length of one full turn, in mm (> 0).
    pub pitch_mm: f64,
    /// Sense of the winding.
    pub handedness: Handedness,
    /// Extra angle added to the core's position at s = 0, in degrees. Default 0.
    #[serde(default)]
    pub phase_deg: f64,
}

/// Sense of a helical winding, seen along growing s (from the tip toward the base).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Handedness {
    /// The angle grows with s (from +x toward +z).
    Right,
    /// The angle falls with s.
    Left,
}

impl MulticoreCore {
    /// The core's id.
    pub fn id(&self) -> &str {
        match self {
            MulticoreCore::Polar { id, .. } | MulticoreCore::Cartesian { id, .. } => id,
        }
    }

    /// The core's helix, if it is wound.
    pub fn helix(&self) -> Option<&Helix> {
        match self {
            MulticoreCore::Polar { helix, .. } | MulticoreCore::Cartesian { helix, .. } => {
                helix.as_ref()
            }
        }
    }
}

/// Optical coefficients of one fiber or core where they differ from `optics`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OpticsOverride {
    /// K_ε of this fiber or core, dimensionless (default: the global one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strain_coefficient: Option<f64>,
    /// K_T of this fiber or core, 1/K (default: the global one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature_coefficient_per_k: Option<f64>,
}

/// A core of a multicore fiber with its gratings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FiberCore {
    /// Id of the core in the fiber's `multicore` element. Its grating columns are
    /// `<fiber id>.<core id>.<node id>`, and lever-arm lists name it `<fiber id>.<core id>`.
    pub core: String,
    /// Does this core see temperature only (a strain-free reference: the central core of
    /// a multicore fiber on the neutral axis)? Used by `reference_core` compensation.
    #[serde(default)]
    pub temperature_reference: bool,
    /// Optical coefficients of this core where they differ from the fiber's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optics: Option<OpticsOverride>,
    /// The gratings written in this core, one per node it covers.
    pub gratings: Vec<Grating>,
    /// Strain-free temperature-reference gratings in this core.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reference_gratings: Vec<ReferenceGrating>,
}

/// An optical fiber: a single-core fiber (`core` and `gratings`) or a multicore fiber
/// (`multicore` and `cores`, each with its gratings).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Fiber {
    /// Unique fiber id; grating columns in frame files are `<fiber id>.<node id>`
    /// (single core) or `<fiber id>.<core id>.<node id>` (multicore).
    pub id: String,
    /// Single-core fiber: id of the `core` element of the cross-section it is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub core: Option<String>,
    /// Multicore fiber: id of its `multicore` element.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub multicore: Option<String>,
    /// Single-core fiber: does it see temperature only (loose in its lumen)? Used by
    /// `reference_core` compensation.
    #[serde(default)]
    pub temperature_reference: bool,
    /// Optical coefficients of this fiber where they differ from `optics`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optics: Option<OpticsOverride>,
    /// Single-core fiber: the gratings written in it, one per node it covers.
    #[serde(default)]
    pub gratings: Vec<Grating>,
    /// Multicore fiber: its cores with their gratings.
    #[serde(default)]
    pub cores: Vec<FiberCore>,
    /// Single-core fiber: strain-free temperature-reference gratings in it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reference_gratings: Vec<ReferenceGrating>,
}

/// One grating (FBG) of a fiber.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Grating {
    /// Id of the node (active area) this grating belongs to.
    pub node: String,
    /// Nominal Bragg wavelength of the straight, unstrained grating, in nm.
    pub reference_wavelength_nm: f64,
    /// Grating length along the fiber, in mm, centred on the node's arc position.
    pub length_mm: f64,
}

/// An active area: the gratings of several cores at one arc position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Node {
    /// Unique node id.
    pub id: String,
    /// Arc position of the node centre, measured from the sensor's distal tip, in mm.
    pub arc_position_mm: f64,
    /// Lever arm of each core about the neutral axis at this node.
    #[serde(deserialize_with = "crate::located::tagged")]
    pub lever_arms: LeverArms,
    /// Friction and twist compensation of this node (eqs. 12–13).
    pub compensation: Compensation,
}

/// Lever arms of the cores at a node, in one of three tagged forms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LeverArms {
    /// Design form: each core's lever arm is its element centre minus the
    /// modulus-weighted centroid of the cross-section.
    CrossSection,
    /// Explicit lever arms (what matrix calibration writes), relative to the neutral axis.
    Cartesian {
        /// One entry per core with a grating at this node.
        cores: Vec<CartesianArm>,
    },
    /// The paper's calibrated polar form (Table II): ℓx = r·sin α, ℓz = z_c + r·cos α, with
    /// z_c the centroid's z. The paper's θ_kj with fiber sign σ_k gives α = σ_k·θ_kj.
    Polar {
        /// One entry per core with a grating at this node.
        cores: Vec<PolarArm>,
    },
}

/// An explicit lever arm of one core.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CartesianArm {
    /// Fiber id.
    pub fiber: String,
    /// Lever arm x component (core x minus neutral-axis x), in mm.
    pub lever_x_mm: f64,
    /// Lever arm z component (core z minus neutral-axis z), in mm.
    pub lever_z_mm: f64,
}

/// A polar lever arm of one core, in the paper's calibrated parametrisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PolarArm {
    /// Fiber id.
    pub fiber: String,
    /// Radial distance r_kj in mm.
    pub radius_mm: f64,
    /// Signed angle α = σ_k·θ_kj in degrees.
    pub angle_deg: f64,
}

/// Compensation models of one node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Compensation {
    /// Friction gain applied to the raw curvature (eq. 12).
    #[serde(deserialize_with = "crate::located::tagged")]
    pub friction: Friction,
    /// Twist offset φ_t subtracted from the raw bending direction (eq. 13), in degrees.
    pub twist_offset_deg: f64,
}

/// Friction gain model (eq. 12).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Friction {
    /// No friction compensation (gain 1).
    None,
    /// One gain per deflection sign: C_p when cos φ ≥ 0, C_n otherwise.
    PerSign {
        /// Gain C_p for positive deflection, dimensionless, > 0.
        positive: f64,
        /// Gain C_n for negative deflection, dimensionless, > 0.
        negative: f64,
    },
}

/// How the sensor is mounted in the manipulator's channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Mount {
    /// Glued at the manipulator tip and free to slide in its channel (the paper).
    TipFixedSliding,
    /// Bonded along its length: sensor arc length equals manipulator arc length.
    Bonded,
}

/// The manipulator the sensor sits in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Manipulator {
    /// Bends in one plane; the channel lies in that plane on the +x side.
    Planar {
        /// Length of the flexible segment, in mm.
        flexible_length_mm: f64,
        /// Distance of the sensor channel from the manipulator centreline, in mm (≥ 0).
        channel_offset_mm: f64,
        /// How the sensor is mounted.
        mount: Mount,
        /// Largest curvature the manipulator is meant to reach, in 1/mm (optional; used
        /// to warn when a fiber would exceed its strain limit below it).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_curvature_per_mm: Option<f64>,
        /// The manipulator's mechanics (optional): stiffness, actuation and what may load
        /// it. Needed by `reconstruction.interpolation: mechanics`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        mechanics: Option<Mechanics>,
    },
    /// Bends in space; the channel sits at an angle in the sensor cross-section.
    Spatial {
        /// Length of the flexible segment, in mm.
        flexible_length_mm: f64,
        /// Distance of the sensor channel from the manipulator centreline, in mm (≥ 0).
        channel_offset_mm: f64,
        /// Direction from the manipulator centreline to the sensor, as a bending direction
        /// φ in the sensor frame, in degrees (0 = the in-plane positive direction).
        channel_direction_deg: f64,
        /// How the sensor is mounted.
        mount: Mount,
        /// Largest curvature the manipulator is meant to reach, in 1/mm (optional).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_curvature_per_mm: Option<f64>,
        /// The manipulator's mechanics (optional; the mechanics reconstruction is planar
        /// only, so a spatial manipulator with this section is refused for now).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        mechanics: Option<Mechanics>,
    },
}

/// Curvature interpolation between nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// Not-a-knot cubic spline (MATLAB `spline`): a parabola through three nodes.
    #[default]
    NotAKnot,
    /// Natural cubic spline (zero second derivative at the end nodes).
    Natural,
    /// Piecewise linear.
    Linear,
    /// The equilibrium of the manipulator's rod model (`manipulator.mechanics`) under
    /// the cable moment and the least unlikely loads that agree with the node curvatures
    /// within their noise; falls back to `not_a_knot`, with a diagnostic, when the fit
    /// fails. Planar manipulators with a `mechanics` section only.
    Mechanics,
}

/// What the curvature profile does past the end nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Extrapolation {
    /// Extend the end polynomial piece (the reference model).
    #[default]
    Extend,
    /// Hold the end node's value.
    Constant,
}

/// Whether the reconstruction estimates the fiber's twist rate at each node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Twist {
    /// Estimate it at every node whose layout determines it (helically wound cores of a
    /// fiber on the neutral axis, with a straight central core or another core that tells
    /// the twist from the temperature term), assume zero elsewhere; `bragg check` says
    /// which.
    #[default]
    Auto,
    /// Assume the fiber does not twist.
    Zero,
    /// Estimate it at every node; a node whose layout does not determine it is an error.
    Estimate,
}

/// Reconstruction choices.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Reconstruction {
    /// Curvature interpolation. Default `not_a_knot`.
    #[serde(default)]
    pub interpolation: Interpolation,
    /// Behaviour past the end nodes. Default `extend`.
    #[serde(default)]
    pub extrapolation: Extrapolation,
    /// Number of centreline points, evenly spaced over the flexible length, ends
    /// included. Default 351 (every 0.1 mm over 35 mm).
    #[serde(default = "default_samples")]
    #[schemars(default = "default_samples", range(min = 2))]
    pub samples: u32,
    /// Twist of the fiber. Default `auto`.
    #[serde(default)]
    pub twist: Twist,
}

fn default_samples() -> u32 {
    351
}

impl Default for Reconstruction {
    fn default() -> Self {
        Reconstruction {
            interpolation: Interpolation::default(),
            extrapolation: Extrapolation::default(),
            samples: default_samples(),
            twist: Twist::default(),
        }
    }
}

/// The mechanics of a planar manipulator's flexible segment, for the mechanics
/// reconstruction: a Kirchhoff rod (inextensible, unshearable) clamped at the proximal end
/// of the segment, bent by the cable moment and by loads fixed in space
/// (docs/reference-model.md, "The mechanics reconstruction"). Only loads over stiffness
/// shape the rod: what matters is that the stiffness and the load priors are stated in
/// the same units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Mechanics {
    /// Bending stiffness EI along the segment.
    #[serde(deserialize_with = "crate::located::tagged")]
    pub stiffness: Stiffness,
    /// How the segment is actuated.
    pub actuation: Actuation,
    /// What may load the segment besides the cable, as priors (zero-mean, independent,
    /// Gaussian). Default: none (the cable moment alone).
    #[serde(default)]
    pub loads: LoadPriors,
    /// Wavelength noise the node curvatures are weighed by, in pm (each node's noise gain
    /// times this is its curvature's standard deviation). Default 1 pm.
    #[serde(default = "default_measurement_noise_pm")]
    #[schemars(default = "default_measurement_noise_pm")]
    pub measurement_noise_pm: f64,
    /// How far the rod model may miss a node's curvature, in 1/mm: added in quadrature
    /// to the measurement noise (the model is an idealisation; without this term a
    /// 1 pm noise asks the rod to match every node to ~10⁻⁵ 1/mm). Default 2·10⁻⁴ 1/mm.
    #[serde(default = "default_model_error_per_mm")]
    #[schemars(default = "default_model_error_per_mm")]
    pub model_error_per_mm: f64,
}

fn default_measurement_noise_pm() -> f64 {
    1.0
}

fn default_model_error_per_mm() -> f64 {
    2e-4
}

/// Bending stiffness of the flexible segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Stiffness {
    /// One EI over the whole segment.
    Uniform {
        /// EI, in N·mm².
        bending_stiffness_n_mm2: f64,
    },
    /// EI piecewise constant in the arc length s' from the proximal end of the segment.
    Piecewise {
        /// The pieces, each from its `from_mm` to the next one's (the first from 0).
        pieces: Vec<StiffnessPiece>,
    },
    /// The sensor's own cross-section (`cross_section`), in the bending plane: for a
    /// sensor that is the manipulator.
    FromSection,
}

/// One piece of a piecewise stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StiffnessPiece {
    /// Where the piece starts, s' in mm from the proximal end of the segment.
    pub from_mm: f64,
    /// EI of the piece, in N·mm².
    pub bending_stiffness_n_mm2: f64,
}

/// The actuation: a cable (tendon) terminated at the tip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Actuation {
    /// Distance of the cable from the segment's centreline, in mm: the cable moment is
    /// the tension times this (reported as the fitted tension).
    pub cable_offset_mm: f64,
    /// How the cable's moment varies along the sheath. Default `none` (uniform).
    #[serde(default, deserialize_with = "crate::located::tagged")]
    pub friction: CableFriction,
}

/// Friction of the cable along its sheath, as a model (not a number per frame).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CableFriction {
    /// The cable moment is the same along the whole segment.
    #[default]
    None,
    /// The cable moment decays exponentially from the tip toward the base:
    /// m(s') = M·exp(−c·(L − s')).
    Exponential {
        /// c, in 1/mm (≥ 0).
        decay_per_mm: f64,
    },
}

/// Priors on the loads, each a zero-mean Gaussian with the stated standard deviation;
/// forces are lateral (perpendicular to the straight base tangent) and fixed in space.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LoadPriors {
    /// A lateral force at the tip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_force: Option<ForcePrior>,
    /// Point contacts somewhere on an arc range (each modelled by four candidate forces
    /// evenly spread over the range, each with the stated σ).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub point_contacts: Vec<ContactPrior>,
    /// Uniform lateral loads over arc spans.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub distributed: Vec<DistributedPrior>,
}

/// The prior of one force.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ForcePrior {
    /// Standard deviation of the force, in N.
    pub sigma_n: f64,
}

/// A point contact somewhere on [from, to].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ContactPrior {
    /// Start of the range, s' in mm from the proximal end.
    pub from_mm: f64,
    /// End of the range, mm (≥ `from_mm`; equal: a contact at one known place).
    pub to_mm: f64,
    /// Standard deviation of the contact force, in N.
    pub sigma_n: f64,
}

/// A uniform lateral load over [from, to].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DistributedPrior {
    /// Start of the span, s' in mm from the proximal end.
    pub from_mm: f64,
    /// End of the span, mm (> `from_mm`).
    pub to_mm: f64,
    /// Standard deviation of the load per length, in N/mm.
    pub sigma_n_per_mm: f64,
}

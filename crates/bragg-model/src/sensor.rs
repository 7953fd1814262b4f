//! The validated sensor model: names resolved to indices, quantities in engine units,
//! derived mechanics and node matrices computed.

use crate::limits::Samples;
use crate::math::{DMat, Vec2};
use crate::node_matrix::NodeSystem;
use crate::section::{SectionElement, SectionProperties};

/// A validated sensor and manipulator. Build one with [`crate::load`] or
/// [`crate::validate`]; it is valid by construction: its parts are read through
/// accessors, and changed only through the editors (`with_*`), which re-run the
/// validator's rules on what they change and refuse an invalid result with the same
/// diagnostics a description would get.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Design name.
    pub(crate) name: String,
    /// Free-text description.
    pub(crate) description: String,
    /// Provenance notes.
    pub(crate) provenance: Vec<String>,
    /// Length of the sensing unit from its distal tip, mm.
    pub(crate) sensor_length_mm: f64,
    /// Optical coefficients.
    pub(crate) optics: Optics,
    /// Cross-section elements and their derived properties.
    pub(crate) section: Section,
    /// Fibers, in description order (the row order of every node matrix).
    pub(crate) fibers: Vec<Fiber>,
    /// Nodes, in description order (strictly increasing arc position from the tip).
    pub(crate) nodes: Vec<Node>,
    /// The manipulator.
    pub(crate) manipulator: Manipulator,
    /// Reconstruction choices.
    pub(crate) reconstruction: Reconstruction,
    /// Strain-free temperature-reference gratings (`reference_grating` compensation), in
    /// fiber order; their columns follow the nodes' in a frame.
    pub(crate) reference_gratings: Vec<ReferenceGrating>,
    /// The `acquisition` section, checked and resolved: each column's interrogator
    /// channel and peak window (`None` without the section). Read it with
    /// [`Sensor::acquisition`].
    pub(crate) acquisition: Option<crate::acquisition::PeakMap>,
    /// The manipulator's mechanics (`manipulator.mechanics`), when described.
    pub(crate) mechanics: Option<crate::mechanics::Mechanics>,
}

impl Sensor {
    /// Design name.
    #[inline]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Free-text description.
    #[inline]
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Provenance notes.
    #[inline]
    pub fn provenance(&self) -> &[String] {
        &self.provenance
    }

    /// Length of the sensing unit from its distal tip, mm.
    #[inline]
    pub fn sensor_length_mm(&self) -> f64 {
        self.sensor_length_mm
    }

    /// Optical coefficients.
    #[inline]
    pub fn optics(&self) -> Optics {
        self.optics
    }

    /// Cross-section elements and their derived properties.
    #[inline]
    pub fn section(&self) -> &Section {
        &self.section
    }

    /// Fibers, in description order (the row order of every node matrix).
    #[inline]
    pub fn fibers(&self) -> &[Fiber] {
        &self.fibers
    }

    /// Nodes, in description order (strictly increasing arc position from the tip).
    #[inline]
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The manipulator.
    #[inline]
    pub fn manipulator(&self) -> Manipulator {
        self.manipulator
    }

    /// Reconstruction choices.
    #[inline]
    pub fn reconstruction(&self) -> Reconstruction {
        self.reconstruction
    }

    /// Strain-free temperature-reference gratings (`reference_grating` compensation), in
    /// fiber order; their columns follow the nodes' in a frame.
    #[inline]
    pub fn reference_gratings(&self) -> &[ReferenceGrating] {
        &self.reference_gratings
    }
}

impl Sensor {
    /// Which interrogator channel carries each frame column's peak, in which wavelength
    /// window: the validated `acquisition` section, `None` when the description has none.
    pub fn acquisition(&self) -> Option<&crate::acquisition::PeakMap> {
        self.acquisition.as_ref()
    }

    /// The manipulator's mechanics (`manipulator.mechanics`), when described.
    pub fn mechanics(&self) -> Option<&crate::mechanics::Mechanics> {
        self.mechanics.as_ref()
    }

    /// The same sensor with `samples` output samples: the only part of a validated model
    /// that a sample count changes.
    pub fn with_samples(mut self, samples: Samples) -> Sensor {
        self.reconstruction.samples = samples;
        self
    }
}

/// A strain-free grating that reads temperature only.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceGrating {
    /// Its id within its fiber.
    pub(crate) id: String,
    /// Index into [`Sensor::fibers`] (the core it is written in).
    pub(crate) fiber: usize,
    /// Position along the fiber from the sensor tip, mm (may lie beyond the sensor).
    pub(crate) arc_position_mm: f64,
    /// λ₀, nm.
    pub(crate) reference_wavelength_nm: f64,
    /// Grating length, mm.
    pub(crate) length_mm: f64,
    /// K_T of its core, 1/K.
    pub(crate) temperature_coefficient_per_k: f64,
    /// Its entry in the temperature column, K_T,core / K_T.
    pub(crate) temperature_weight: f64,
}

impl ReferenceGrating {
    /// Its id within its fiber.
    #[inline]
    pub fn id(&self) -> &str {
        &self.id
    }

    /// Index into [`Sensor::fibers`] (the core it is written in).
    #[inline]
    pub fn fiber(&self) -> usize {
        self.fiber
    }

    /// Position along the fiber from the sensor tip, mm (may lie beyond the sensor).
    #[inline]
    pub fn arc_position_mm(&self) -> f64 {
        self.arc_position_mm
    }

    /// λ₀, nm.
    #[inline]
    pub fn reference_wavelength_nm(&self) -> f64 {
        self.reference_wavelength_nm
    }

    /// Grating length, mm.
    #[inline]
    pub fn length_mm(&self) -> f64 {
        self.length_mm
    }

    /// K_T of its core, 1/K.
    #[inline]
    pub fn temperature_coefficient_per_k(&self) -> f64 {
        self.temperature_coefficient_per_k
    }

    /// Its entry in the temperature column, K_T,core / K_T.
    #[inline]
    pub fn temperature_weight(&self) -> f64 {
        self.temperature_weight
    }
}

/// Temperature handling (eq. 8).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TemperatureModel {
    /// Bending columns only.
    None,
    /// A common-mode column of ones: one K_T·ΔT per node.
    CommonMode,
    /// The same column, but the term is read from the node's temperature-reference cores
    /// alone and subtracted from the others before their bending terms are solved for.
    ReferenceCore,
    /// The same column, read from the sensor's strain-free reference gratings.
    ReferenceGrating,
}

impl TemperatureModel {
    /// Does the node system carry a temperature unknown?
    pub fn has_column(self) -> bool {
        !matches!(self, TemperatureModel::None)
    }
}

/// Optical coefficients in engine units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Optics {
    /// K_ε, dimensionless.
    pub strain_coefficient: f64,
    /// K_T, 1/K.
    pub temperature_coefficient_per_k: f64,
    /// Temperature handling.
    pub temperature: TemperatureModel,
    /// Largest admissible axial strain (a fraction: 0.015 for 1.5 %).
    pub strain_limit: f64,
}

/// The cross-section.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Elements in description order.
    pub elements: Vec<SectionElement>,
    /// Neutral axis and stiffness.
    pub properties: SectionProperties,
}

/// One optical core: a single-core fiber, or one core of a multicore fiber (the rows of
/// the node matrices, in description order).
#[derive(Debug, Clone, PartialEq)]
pub struct Fiber {
    /// Id: the fiber's, or `<fiber id>.<core id>` for a core of a multicore fiber.
    pub(crate) id: String,
    /// Index of its core (or multicore) element in [`Section::elements`].
    pub(crate) core_element: usize,
    /// Core centre in the section frame, mm.
    pub(crate) core_center: Vec2,
    /// K_ε of this core (the global one unless overridden).
    pub(crate) strain_coefficient: f64,
    /// K_T of this core, 1/K (the global one unless overridden).
    pub(crate) temperature_coefficient_per_k: f64,
    /// Does this core see temperature only (a strain-free reference)?
    pub(crate) temperature_reference: bool,
    /// The helix of a helically wound core of a multicore fiber (`core_center` is then
    /// its position at s = 0).
    pub(crate) helix: Option<CoreHelix>,
}

impl Fiber {
    /// Id: the fiber's, or `<fiber id>.<core id>` for a core of a multicore fiber.
    #[inline]
    pub fn id(&self) -> &str {
        &self.id
    }

    /// Index of its core (or multicore) element in [`Section::elements`].
    #[inline]
    pub fn core_element(&self) -> usize {
        self.core_element
    }

    /// Core centre in the section frame, mm.
    #[inline]
    pub fn core_center(&self) -> Vec2 {
        self.core_center
    }

    /// K_ε of this core (the global one unless overridden).
    #[inline]
    pub fn strain_coefficient(&self) -> f64 {
        self.strain_coefficient
    }

    /// K_T of this core, 1/K (the global one unless overridden).
    #[inline]
    pub fn temperature_coefficient_per_k(&self) -> f64 {
        self.temperature_coefficient_per_k
    }

    /// Does this core see temperature only (a strain-free reference)?
    #[inline]
    pub fn temperature_reference(&self) -> bool {
        self.temperature_reference
    }

    /// The helix of a helically wound core of a multicore fiber (`core_center` is then
    /// its position at s = 0).
    #[inline]
    pub fn helix(&self) -> Option<CoreHelix> {
        self.helix
    }
}

/// A helically wound core: at sensor arc s (from the tip) it sits at angle
/// θ(s) = θ₀ + ω·s about its fiber's axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoreHelix {
    /// Centre of the fiber (the helix axis) in the section frame, mm.
    pub axis: Vec2,
    /// Distance of the core from the axis, mm.
    pub radius_mm: f64,
    /// θ₀: the angle at s = 0 from +x toward +z, rad.
    pub angle_at_tip_rad: f64,
    /// ω = ±2π/pitch, rad/mm (+ right-handed).
    pub rate_rad_per_mm: f64,
}

impl CoreHelix {
    /// The core's position at sensor arc s, section frame, mm.
    pub fn position(&self, s: f64) -> Vec2 {
        let a = self.angle_at_tip_rad + self.rate_rad_per_mm * s;
        self.axis + Vec2::new(self.radius_mm * a.cos(), self.radius_mm * a.sin())
    }

    /// The mean of the position over [s − ℓ/2, s + ℓ/2]: the axis plus the radius vector at
    /// s shrunk by sinc(ωℓ/2) = sin(ωℓ/2)/(ωℓ/2) — the lever arm a grating of length ℓ
    /// reads under a curvature constant over it.
    pub fn mean_position(&self, s: f64, length_mm: f64) -> Vec2 {
        let half = 0.5 * self.rate_rad_per_mm * length_mm;
        let shrink = if half.abs() < 1e-8 {
            1.0 - half * half / 6.0
        } else {
            half.sin() / half
        };
        let a = self.angle_at_tip_rad + self.rate_rad_per_mm * s;
        self.axis + shrink * Vec2::new(self.radius_mm * a.cos(), self.radius_mm * a.sin())
    }
}

/// One row of a node's system: a core with a grating at the node.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeCore {
    /// Index into [`Sensor::fibers`].
    pub(crate) fiber: usize,
    /// Lever arm ℓ = (ℓx, ℓz) about the neutral axis, mm.
    pub(crate) lever_arm: Vec2,
    /// Nominal reference wavelength λ₀, nm.
    pub(crate) reference_wavelength_nm: f64,
    /// Grating length, mm.
    pub(crate) grating_length_mm: f64,
    /// K_ε of the core.
    pub(crate) strain_coefficient: f64,
    /// K_T of the core, 1/K.
    pub(crate) temperature_coefficient_per_k: f64,
    /// Does the core see temperature only? Its row has no bending terms.
    pub(crate) temperature_only: bool,
    /// For a helically wound core with design (`cross_section`) lever arms: the helix
    /// about the neutral axis (axis = fiber centre − centroid), so that the forward model
    /// can follow the core along the grating. `lever_arm` is then the grating-averaged
    /// arm ([`CoreHelix::mean_position`]).
    pub(crate) helix: Option<CoreHelix>,
}

impl NodeCore {
    /// Index into [`Sensor::fibers`].
    #[inline]
    pub fn fiber(&self) -> usize {
        self.fiber
    }

    /// Lever arm ℓ = (ℓx, ℓz) about the neutral axis, mm.
    #[inline]
    pub fn lever_arm(&self) -> Vec2 {
        self.lever_arm
    }

    /// Nominal reference wavelength λ₀, nm.
    #[inline]
    pub fn reference_wavelength_nm(&self) -> f64 {
        self.reference_wavelength_nm
    }

    /// Grating length, mm.
    #[inline]
    pub fn grating_length_mm(&self) -> f64 {
        self.grating_length_mm
    }

    /// K_ε of the core.
    #[inline]
    pub fn strain_coefficient(&self) -> f64 {
        self.strain_coefficient
    }

    /// K_T of the core, 1/K.
    #[inline]
    pub fn temperature_coefficient_per_k(&self) -> f64 {
        self.temperature_coefficient_per_k
    }

    /// Does the core see temperature only? Its row has no bending terms.
    #[inline]
    pub fn temperature_only(&self) -> bool {
        self.temperature_only
    }

    /// For a helically wound core with design (`cross_section`) lever arms: the helix
    /// about the neutral axis (axis = fiber centre − centroid), so that the forward model
    /// can follow the core along the grating. `lever_arm` is then the grating-averaged
    /// arm ([`CoreHelix::mean_position`]).
    #[inline]
    pub fn helix(&self) -> Option<CoreHelix> {
        self.helix
    }
}

impl NodeCore {
    /// The core's lever arm at sensor arc s: the helix's position there for a helical
    /// core, else the fixed lever arm.
    pub fn lever_arm_at(&self, s: f64) -> Vec2 {
        match &self.helix {
            Some(h) => h.position(s),
            None => self.lever_arm,
        }
    }
}

/// Friction gains of one node (eq. 12); both 1 when the description says `none`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionGains {
    /// C_p, used when cos φ ≥ 0.
    pub positive: f64,
    /// C_n, used when cos φ < 0.
    pub negative: f64,
}

/// How a node's lever arms were given (kept for reports and calibration write-back).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LeverArmForm {
    /// From the cross-section geometry.
    CrossSection,
    /// Explicit Cartesian lever arms.
    Cartesian,
    /// The paper's polar parametrisation.
    Polar,
}

/// An active area.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Node id.
    pub(crate) id: String,
    /// Arc position s_j from the sensor tip, mm.
    pub(crate) arc_position_mm: f64,
    /// The cores with a grating here, in fiber order.
    pub(crate) cores: Vec<NodeCore>,
    /// The form the lever arms came in.
    pub(crate) lever_arm_form: LeverArmForm,
    /// Friction gains.
    pub(crate) friction: FrictionGains,
    /// Twist offset φ_t, rad.
    pub(crate) twist_offset_rad: f64,
    /// Does the node solve for the fiber's twist rate τ (rad/mm, the last unknown)?
    pub(crate) estimates_twist: bool,
    /// The node matrix A_j and its analysis.
    pub(crate) system: NodeSystem,
    /// With `reference_grating` compensation, the solve map's part on the reference
    /// gratings' columns (unknowns × reference gratings): B = M·Λ_node + R·Λ_ref.
    pub(crate) reference_map: Option<DMat>,
    /// Largest curvature (1/mm) before any core here reaches the strain limit: in the
    /// bending plane for planar manipulators, in the worst direction for spatial ones.
    pub(crate) max_curvature_per_mm: f64,
    /// How much independent wavelength noise moves this node's solution.
    pub(crate) noise: NoiseGain,
}

impl Node {
    /// Node id.
    #[inline]
    pub fn id(&self) -> &str {
        &self.id
    }

    /// Arc position s_j from the sensor tip, mm.
    #[inline]
    pub fn arc_position_mm(&self) -> f64 {
        self.arc_position_mm
    }

    /// The cores with a grating here, in fiber order.
    #[inline]
    pub fn cores(&self) -> &[NodeCore] {
        &self.cores
    }

    /// The form the lever arms came in.
    #[inline]
    pub fn lever_arm_form(&self) -> LeverArmForm {
        self.lever_arm_form
    }

    /// Friction gains.
    #[inline]
    pub fn friction(&self) -> FrictionGains {
        self.friction
    }

    /// Twist offset φ_t, rad.
    #[inline]
    pub fn twist_offset_rad(&self) -> f64 {
        self.twist_offset_rad
    }

    /// Does the node solve for the fiber's twist rate τ (rad/mm, the last unknown)?
    #[inline]
    pub fn estimates_twist(&self) -> bool {
        self.estimates_twist
    }

    /// The node matrix A_j and its analysis.
    #[inline]
    pub fn system(&self) -> &NodeSystem {
        &self.system
    }

    /// With `reference_grating` compensation, the solve map's part on the reference
    /// gratings' columns (unknowns × reference gratings): B = M·Λ_node + R·Λ_ref.
    #[inline]
    pub fn reference_map(&self) -> Option<&DMat> {
        self.reference_map.as_ref()
    }

    /// Largest curvature (1/mm) before any core here reaches the strain limit: in the
    /// bending plane for planar manipulators, in the worst direction for spatial ones.
    #[inline]
    pub fn max_curvature_per_mm(&self) -> f64 {
        self.max_curvature_per_mm
    }

    /// How much independent wavelength noise moves this node's solution.
    #[inline]
    pub fn noise(&self) -> NoiseGain {
        self.noise
    }
}

/// The noise gain of a node: the standard deviation of its solution under independent
/// wavelength noise of 1 pm (σ) on each of its cores. Unit-free in the sense that matters:
/// it compares designs whatever their lever-arm scale or temperature model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseGain {
    /// Curvature spread, 1/mm per pm: of the in-plane curvature k (planar) or of the
    /// curvature vector (spatial, √(σ₁² + σ₂²)), friction gain included.
    pub curvature_per_mm_per_pm: f64,
    /// Temperature spread, K per pm, when the node solves for temperature.
    pub temperature_k_per_pm: Option<f64>,
    /// Twist-rate spread, rad/mm per pm, when the node solves for twist.
    pub twist_rad_per_mm_per_pm: Option<f64>,
}

impl Node {
    /// The node matrix A_j (rows in fiber order; columns κ sin φ, κ cos φ[, K_T ΔT][, τ]).
    pub fn matrix(&self) -> &DMat {
        &self.system.matrix
    }
}

/// The manipulator's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ManipulatorKind {
    /// Bends in one plane.
    Planar,
    /// Bends in space; the channel sits at this bending direction (rad) in the sensor frame.
    Spatial {
        /// φ of the channel direction, rad.
        channel_direction_rad: f64,
    },
}

/// Mount of the sensor in its channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mount {
    /// Tip glued, free to slide (the paper).
    TipFixedSliding,
    /// Bonded along its length.
    Bonded,
}

/// The manipulator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Manipulator {
    /// Planar or spatial.
    pub kind: ManipulatorKind,
    /// Flexible length L, mm.
    pub flexible_length_mm: f64,
    /// Channel offset d, mm.
    pub channel_offset_mm: f64,
    /// Mount.
    pub mount: Mount,
    /// Stated largest curvature, 1/mm.
    pub max_curvature_per_mm: Option<f64>,
}

/// Interpolation of curvature between nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Not-a-knot cubic spline.
    NotAKnot,
    /// Natural cubic spline.
    Natural,
    /// Piecewise linear.
    Linear,
    /// The rod equilibrium of [`Sensor::mechanics`] (which validation made sure exists),
    /// not-a-knot where the fit fails.
    Mechanics,
}

/// Behaviour past the end nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extrapolation {
    /// Extend the end piece.
    Extend,
    /// Hold the end value.
    Constant,
}

/// Reconstruction choices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reconstruction {
    /// Interpolation.
    pub interpolation: Interpolation,
    /// Extrapolation.
    pub extrapolation: Extrapolation,
    /// Output samples along the flexible length, ends included (2 to
    /// [`MAX_SAMPLES`](crate::MAX_SAMPLES)).
    pub samples: Samples,
    /// Whether the nodes estimate the fiber's twist rate.
    pub twist: TwistEstimate,
}

/// The description's `reconstruction.twist`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TwistEstimate {
    /// Where the layout determines it.
    Auto,
    /// Never: the fiber is taken not to twist.
    Zero,
    /// At every node (validation made sure each one determines it).
    Estimate,
}

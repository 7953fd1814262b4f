//! The result of one frame.

/// Per-node results of a frame (reference-model steps 1–10).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NodeState {
    /// Raw curvature κ'_j = √(B1² + B2²), 1/mm (eq. 10).
    pub raw_curvature_per_mm: f64,
    /// Raw bending direction φ'_j = atan2(B1, B2), rad (eq. 11).
    pub raw_direction_rad: f64,
    /// Compensated curvature κ_j = C·κ'_j, 1/mm (eq. 12).
    pub curvature_per_mm: f64,
    /// Compensated direction φ_j = wrap(φ'_j − φ_t) in (−π, π], rad (eq. 13).
    pub direction_rad: f64,
    /// Curvature vector (κ cos φ, κ sin φ), 1/mm: the first component is the signed
    /// in-plane curvature k_j of planar manipulators (D2), the second the out-of-plane
    /// component (a diagnostic for planar manipulators).
    pub curvature_vector: [f64; 2],
    /// Common-mode term B3 = K_T·ΔT (0 without the temperature column).
    pub temperature_term: f64,
    /// The fiber's twist rate τ, rad per mm of sensor arc (the section turns from +x
    /// toward +z as s grows from the tip); 0 where the node does not estimate it.
    pub twist_rate_rad_per_mm: f64,
    /// The angle ψ_j the section has turned by at the node since the manipulator's base,
    /// rad (0 without twist). `curvature_vector` is in the fiber's own frame,
    /// `cdm_curvature_vector` in the manipulator's (turned by ψ_j).
    pub twist_angle_rad: f64,
    /// Arc position from the sensor tip, mm.
    pub sensor_arc_mm: f64,
    /// Arc position s'_j on the manipulator from its proximal end, mm (step 9, D3).
    pub cdm_arc_mm: f64,
    /// Curvature vector of the manipulator centreline at the node, 1/mm (step 10); for
    /// planar manipulators the second component is 0 (out-of-plane stays out of the shape).
    pub cdm_curvature_vector: [f64; 2],
    /// Is the node on the flexible segment? On a sliding mount a bend toward the channel
    /// can pull proximal nodes onto the straight shaft; such a node keeps the s' < 0 that
    /// placed it there (with the spline through all nodes) and its converted reading, and
    /// takes no part in the profile.
    pub in_segment: bool,
}

/// Per-frame diagnostics, apart from failure.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameDiagnostics {
    /// Largest |mechanical strain| of any core, (Λ − B3)/K_ε.
    pub max_strain: f64,
    /// Column of that core.
    pub max_strain_column: usize,
    /// The plan's strain limit.
    pub strain_limit: f64,
    /// Largest |out-of-plane curvature| κ·|sin φ| over the nodes, 1/mm (planar: how far
    /// the measurement leaves the bending plane).
    pub max_out_of_plane_per_mm: f64,
    /// Arc length of the manipulator between its proximal end and the most proximal node
    /// on the segment, mm: where the profile is extrapolated, not measured.
    pub extrapolated_proximal_mm: f64,
    /// Arc length between the most distal node and the manipulator tip, mm.
    pub extrapolated_distal_mm: f64,
    /// Largest sensor curvature anywhere on the reconstructed profile over [0, L], the
    /// extrapolated parts included, 1/mm (infinite where the profile bends tighter than
    /// the channel offset allows). Planar: exact (the cubic pieces' extremes). Spatial:
    /// the largest magnitude found at the pieces' ends and the components' extremes, and,
    /// on pieces whose bound reaches the limit, at 33 points per piece.
    pub profile_max_curvature_per_mm: f64,
    /// The strain that curvature gives the core farthest from the neutral axis (of any
    /// node): the strain check of the whole profile.
    pub profile_max_strain: f64,
}

impl FrameDiagnostics {
    /// Has a core exceeded the strain limit, at a node or anywhere on the reconstructed
    /// profile (extrapolated parts included)?
    pub fn strain_exceeded(&self) -> bool {
        self.max_strain > self.strain_limit || self.profile_strain_exceeded()
    }

    /// Does the reconstructed profile, somewhere on [0, L], bend the sensor beyond the
    /// strain limit (typically an extrapolation that runs away)?
    pub fn profile_strain_exceeded(&self) -> bool {
        !(self.profile_max_strain <= self.strain_limit)
    }
}

/// One reconstructed frame. Buffers are owned by the engine and reused.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// Per node, in the plan's node order.
    pub nodes: Vec<NodeState>,
    /// Centreline points at the output grid s' = i·L/(N−1), mm, in the manipulator frame
    /// {cm_p}: x the φ = 0 bending direction (toward the channel, positive deflection,
    /// for planar manipulators; for spatial ones the channel sits at its own direction),
    /// y along the straight tangent, z = the φ = 90° bending direction (0 for planar
    /// manipulators). The section frame maps onto it as (x_n, z_n) → (−x, z); see
    /// docs/reference-model.md, "Units and frames".
    pub centerline: Vec<[f64; 3]>,
    /// Tip position, mm.
    pub tip: [f64; 3],
    /// Unit tangent at the tip.
    pub tip_tangent: [f64; 3],
    /// The tip frame, row-major: its columns are the images of the manipulator axes x, y
    /// (the tangent, so column 1 is [`Frame::tip_tangent`]) and z carried along the
    /// centreline without turning about it — the rotation-minimising (Bishop) frame of the
    /// walk. Planar: the rotation by the tip angle θ about −z.
    pub tip_rotation: [[f64; 3]; 3],
    /// Planar: the tip angle θ(L) (signed, rad, from +y toward +x). Spatial: the angle
    /// between the tip tangent and the base tangent (≥ 0).
    pub tip_angle_rad: f64,
    /// Diagnostics.
    pub diagnostics: FrameDiagnostics,
    /// How many nodes (the first ones) are on the flexible segment and shape the profile.
    pub active_nodes: usize,
    /// The mechanics reconstruction's fit ([`MechanicsStatus::NotUsed`] unless the plan
    /// reconstructs with its mechanics).
    pub mechanics: MechanicsFit,
}

/// The mechanics reconstruction's result for one frame (see the engine's `mechanics`
/// module and docs/reference-model.md, "The mechanics reconstruction").
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MechanicsFit {
    /// Fitted, fell back to the interpolated profile, or not used.
    pub status: MechanicsStatus,
    /// Gauss–Newton iterations taken (each one rod integration).
    pub iterations: usize,
    /// Σ_j ((κ_model(s'_j) − κ_j)/σ_j)² over the nodes on the segment, at the fit: how
    /// well the rod agrees with the node curvatures, in units of their noise.
    pub chi_squared: f64,
    /// The fitted cable moment at the tip, N·mm (NaN when the fit fell back).
    pub cable_moment_nmm: f64,
    /// The cable tension it implies, moment / cable offset, N.
    pub cable_tension_n: f64,
    /// The fitted loads, in the plan's `mechanics.loads` order: N for a force, N/mm for a
    /// distributed load (NaN when the fit fell back).
    pub loads: Vec<f64>,
}

/// Whether the mechanics fit made the frame's profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MechanicsStatus {
    /// The plan does not reconstruct with its mechanics.
    #[default]
    NotUsed,
    /// The profile is the fitted rod's curvature.
    Fitted,
    /// The fit failed; the profile is the interpolation through the nodes (not-a-knot).
    FellBack(MechanicsFailure),
}

/// Why a mechanics fit failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum MechanicsFailure {
    /// No convergence within the iteration limit.
    NoConvergence,
    /// The normal equations were not positive definite.
    Singular,
    /// The rod integration or a step was not finite.
    NonFinite,
    /// The fit converged to a load beyond 6σ of its prior
    /// ([`crate::mechanics::IMPLAUSIBLE`]).
    Implausible,
}

impl std::fmt::Display for MechanicsFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            MechanicsFailure::NoConvergence => "no convergence",
            MechanicsFailure::Singular => "singular normal equations",
            MechanicsFailure::NonFinite => "non-finite rod",
            MechanicsFailure::Implausible => "implausible loads",
        })
    }
}

/// `fitted`, `fell back: <why>` or `not used`: the words of `bragg reconstruct`'s JSON and
/// of the Python package.
impl std::fmt::Display for MechanicsStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MechanicsStatus::Fitted => f.write_str("fitted"),
            MechanicsStatus::FellBack(why) => write!(f, "fell back: {why}"),
            MechanicsStatus::NotUsed => f.write_str("not used"),
        }
    }
}

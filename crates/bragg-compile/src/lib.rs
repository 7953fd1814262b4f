//! # bragg-compile — from a validated sensor to a reconstruction plan
//!
//! Third stage of the data flow. [`compile`] takes a [`bragg_model::Sensor`] and
//! precomputes everything a frame does not change: the column layout of a frame, each
//! node's pseudo-inverse (already taken by SVD in the model) laid out flat, the
//! compensation constants and the output grid. Everything it holds is O(n) in the number
//! of nodes n (each node's solve map is its own cores' block); the sensor-arc integrals of
//! reference-model step 9 are a dense n×n map ([`Plan::arc_weights`]) that the engine does
//! not store but evaluates per frame by one spline fit, O(n). The result,
//! a [`Plan`], is immutable and can be shared between threads; the per-frame work and its
//! scratch space belong to `bragg-engine`.
//!
//! Not for: running frames, reading files, or validation (a `Sensor` is valid by
//! construction; compilation of a valid sensor cannot fail).

mod mechanics;

use std::fmt::Write as _;
use std::ops::Range;

pub use bragg_model::Mount;
use bragg_model::{
    Extrapolation as ModelExtrapolation, Interpolation, ManipulatorKind, Samples, Sensor,
};
use bragg_numeric::spline::{Extrapolation, PiecewiseCubic, SplineKind};
pub use mechanics::{LoadBasis, MechanicsPlan, ROD_STEP_MM};

/// How far (relative shift |Δλ/λ₀|) a wavelength may move before it is implausible: twice
/// the shift of a core at the strain limit, plus 300 K of temperature. A lost peak that an
/// interrogator reports as 0 nm is far outside.
fn plausible_relative_shift(sensor: &Sensor) -> f64 {
    let o = &sensor.optics();
    // The largest coefficients of any core (per-core optics may differ from the global).
    let (k, kt) = sensor.fibers().iter().fold(
        (o.strain_coefficient, o.temperature_coefficient_per_k.abs()),
        |(k, kt), f| {
            (
                k.max(f.strain_coefficient()),
                kt.max(f.temperature_coefficient_per_k().abs()),
            )
        },
    );
    2.0 * k * o.strain_limit + 300.0 * kt
}

/// One node of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct NodePlan {
    /// Node id.
    id: String,
    /// Arc position s_j from the sensor tip, mm.
    arc_position_mm: f64,
    /// The node's columns in a frame (its cores, in fiber order).
    columns: Range<usize>,
    /// Unknowns: 2 (bending), then the temperature term (row 2) where modelled and the
    /// twist rate (the last row) where the node estimates it.
    unknowns: usize,
    /// Does the node estimate the twist rate τ (rad/mm, row `unknowns − 1`)?
    twist: bool,
    /// The radius (mm), rate (rad/mm) and grating length (mm) of the node's first
    /// helically wound core, for [`bragg_model::node_matrix::twist_rate_exact`] and
    /// [`bragg_model::node_matrix::helix_bending_factor`] (zeros without twist).
    twist_helix: [f64; 3],
    /// A_j⁺, `unknowns` rows × `columns.len()` columns, row-major.
    pseudo_inverse: Vec<f64>,
    /// With `reference_grating` compensation: the solve map's part on the plan's
    /// reference columns, `unknowns` rows × `Plan::reference_columns.len()`, row-major
    /// (empty otherwise): B = A⁺·Λ_node + R·Λ_ref.
    reference_map: Vec<f64>,
    /// Friction gain for cos φ ≥ 0 (eq. 12).
    gain_positive: f64,
    /// Friction gain for cos φ < 0.
    gain_negative: f64,
    /// Twist offset φ_t, rad (eq. 13).
    twist_rad: f64,
    /// cos φ_t.
    twist_cos: f64,
    /// sin φ_t.
    twist_sin: f64,
}

impl NodePlan {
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

    /// The node's columns in a frame (its cores, in fiber order).
    #[inline]
    pub fn columns(&self) -> Range<usize> {
        self.columns.clone()
    }

    /// Unknowns: 2 (bending), then the temperature term (row 2) where modelled and the
    /// twist rate (the last row) where the node estimates it.
    #[inline]
    pub fn unknowns(&self) -> usize {
        self.unknowns
    }

    /// Does the node estimate the twist rate τ (rad/mm, row `unknowns − 1`)?
    #[inline]
    pub fn twist(&self) -> bool {
        self.twist
    }

    /// The radius (mm), rate (rad/mm) and grating length (mm) of the node's first
    /// helically wound core, for [`bragg_model::node_matrix::twist_rate_exact`] and
    /// [`bragg_model::node_matrix::helix_bending_factor`] (zeros without twist).
    #[inline]
    pub fn twist_helix(&self) -> [f64; 3] {
        self.twist_helix
    }

    /// A_j⁺, `unknowns` rows × `columns.len()` columns, row-major.
    #[inline]
    pub fn pseudo_inverse(&self) -> &[f64] {
        &self.pseudo_inverse
    }

    /// With `reference_grating` compensation: the solve map's part on the plan's
    /// reference columns, `unknowns` rows × `Plan::reference_columns.len()`, row-major
    /// (empty otherwise): B = A⁺·Λ_node + R·Λ_ref.
    #[inline]
    pub fn reference_map(&self) -> &[f64] {
        &self.reference_map
    }

    /// Friction gain for cos φ ≥ 0 (eq. 12).
    #[inline]
    pub fn gain_positive(&self) -> f64 {
        self.gain_positive
    }

    /// Friction gain for cos φ < 0.
    #[inline]
    pub fn gain_negative(&self) -> f64 {
        self.gain_negative
    }

    /// Twist offset φ_t, rad (eq. 13).
    #[inline]
    pub fn twist_rad(&self) -> f64 {
        self.twist_rad
    }

    /// cos φ_t.
    #[inline]
    pub fn twist_cos(&self) -> f64 {
        self.twist_cos
    }

    /// sin φ_t.
    #[inline]
    pub fn twist_sin(&self) -> f64 {
        self.twist_sin
    }
}

/// Geometry of the manipulator as the engine needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Geometry {
    /// Planar: signed in-plane curvature, 2-D centreline.
    Planar,
    /// Spatial: curvature vectors, Bishop frame, 3-D centreline; the channel sits at
    /// bending direction φ_c in the sensor frame.
    Spatial {
        /// cos φ_c.
        channel_cos: f64,
        /// sin φ_c.
        channel_sin: f64,
    },
}

/// The compiled, immutable reconstruction plan of one sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Sensor name.
    name: String,
    /// Frame columns, `<fiber id>.<node id>`, grouped by node in node order.
    columns: Vec<String>,
    /// The description's reference wavelengths λ₀ per column, nm.
    reference_nm: Vec<f64>,
    /// Largest plausible |Δλ/λ₀| of a wavelength.
    plausible_relative_shift: f64,
    /// Nodes in order of increasing sensor arc position.
    nodes: Vec<NodePlan>,
    /// Planar or spatial.
    geometry: Geometry,
    /// Mount of the sensor.
    mount: Mount,
    /// Flexible length L, mm.
    length_mm: f64,
    /// Channel offset d, mm.
    offset_mm: f64,
    /// Interpolation of curvature profiles.
    interpolation: SplineKind,
    /// Extrapolation past the end nodes.
    extrapolation: Extrapolation,
    /// Output samples on [0, L], ends included (2 to [`bragg_model::MAX_SAMPLES`] by
    /// construction of [`Samples`]).
    samples: Samples,
    /// K_ε.
    strain_coefficient: f64,
    /// K_T, 1/K.
    temperature_coefficient_per_k: f64,
    /// Temperature column present (`common_mode` or `reference_core`)?
    temperature: bool,
    /// Does any node estimate the twist rate (so the frame turns the nodes' curvature
    /// vectors into the manipulator's frame)?
    twist: bool,
    /// Per column: 1/K_ε of the core (the global K_ε unless overridden).
    column_inverse_strain_coefficient: Vec<f64>,
    /// Per column: the temperature column's entry w = K_T,core / K_T.
    column_temperature_weight: Vec<f64>,
    /// Per column: a temperature-reference core (strain-free, no bending terms).
    column_temperature_only: Vec<bool>,
    /// The columns of the strain-free reference gratings (after every node's), empty
    /// unless the compensation is `reference_grating`.
    reference_columns: Range<usize>,
    /// Strain limit (fraction).
    strain_limit: f64,
    /// The sensor curvature at which the first core of any node reaches the strain limit,
    /// 1/mm (in the bending plane for planar manipulators, in the worst direction for
    /// spatial ones): the limit the whole reconstructed profile is checked against.
    curvature_limit_per_mm: f64,
    /// With `interpolation: mechanics`: the rod model the engine fits per frame (the
    /// `interpolation` field then holds the fallback, not-a-knot).
    mechanics: Option<MechanicsPlan>,
}

impl Plan {
    /// Sensor name.
    #[inline]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Frame columns, `<fiber id>.<node id>`, grouped by node in node order.
    #[inline]
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The description's reference wavelengths λ₀ per column, nm.
    #[inline]
    pub fn reference_nm(&self) -> &[f64] {
        &self.reference_nm
    }

    /// Largest plausible |Δλ/λ₀| of a wavelength.
    #[inline]
    pub fn plausible_relative_shift(&self) -> f64 {
        self.plausible_relative_shift
    }

    /// Nodes in order of increasing sensor arc position.
    #[inline]
    pub fn nodes(&self) -> &[NodePlan] {
        &self.nodes
    }

    /// Planar or spatial.
    #[inline]
    pub fn geometry(&self) -> Geometry {
        self.geometry
    }

    /// Mount of the sensor.
    #[inline]
    pub fn mount(&self) -> Mount {
        self.mount
    }

    /// Flexible length L, mm.
    #[inline]
    pub fn length_mm(&self) -> f64 {
        self.length_mm
    }

    /// Channel offset d, mm.
    #[inline]
    pub fn offset_mm(&self) -> f64 {
        self.offset_mm
    }

    /// Interpolation of curvature profiles.
    #[inline]
    pub fn interpolation(&self) -> SplineKind {
        self.interpolation
    }

    /// Extrapolation past the end nodes.
    #[inline]
    pub fn extrapolation(&self) -> Extrapolation {
        self.extrapolation
    }

    /// Output samples on [0, L], ends included (2 to [`bragg_model::MAX_SAMPLES`] by
    /// construction of [`Samples`]).
    #[inline]
    pub fn samples(&self) -> Samples {
        self.samples
    }

    /// K_ε.
    #[inline]
    pub fn strain_coefficient(&self) -> f64 {
        self.strain_coefficient
    }

    /// K_T, 1/K.
    #[inline]
    pub fn temperature_coefficient_per_k(&self) -> f64 {
        self.temperature_coefficient_per_k
    }

    /// Temperature column present (`common_mode` or `reference_core`)?
    #[inline]
    pub fn temperature(&self) -> bool {
        self.temperature
    }

    /// Does any node estimate the twist rate (so the frame turns the nodes' curvature
    /// vectors into the manipulator's frame)?
    #[inline]
    pub fn twist(&self) -> bool {
        self.twist
    }

    /// Per column: 1/K_ε of the core (the global K_ε unless overridden).
    #[inline]
    pub fn column_inverse_strain_coefficient(&self) -> &[f64] {
        &self.column_inverse_strain_coefficient
    }

    /// Per column: the temperature column's entry w = K_T,core / K_T.
    #[inline]
    pub fn column_temperature_weight(&self) -> &[f64] {
        &self.column_temperature_weight
    }

    /// Per column: a temperature-reference core (strain-free, no bending terms).
    #[inline]
    pub fn column_temperature_only(&self) -> &[bool] {
        &self.column_temperature_only
    }

    /// The columns of the strain-free reference gratings (after every node's), empty
    /// unless the compensation is `reference_grating`.
    #[inline]
    pub fn reference_columns(&self) -> Range<usize> {
        self.reference_columns.clone()
    }

    /// Strain limit (fraction).
    #[inline]
    pub fn strain_limit(&self) -> f64 {
        self.strain_limit
    }

    /// The sensor curvature at which the first core of any node reaches the strain limit,
    /// 1/mm (in the bending plane for planar manipulators, in the worst direction for
    /// spatial ones): the limit the whole reconstructed profile is checked against.
    #[inline]
    pub fn curvature_limit_per_mm(&self) -> f64 {
        self.curvature_limit_per_mm
    }

    /// With `interpolation: mechanics`: the rod model the engine fits per frame
    /// ([`Plan::interpolation`] then holds the fallback, not-a-knot).
    #[inline]
    pub fn mechanics(&self) -> Option<&MechanicsPlan> {
        self.mechanics.as_ref()
    }
}

impl Plan {
    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Output grid spacing, mm.
    pub fn step_mm(&self) -> f64 {
        self.length_mm / self.samples.steps() as f64
    }

    /// Row-major n×n: ∫₀^{s_j} k_ss(s) ds = Σ_i `W[j·n + i]`·k_i (reference-model step 9,
    /// for the plan's interpolation and extrapolation, all nodes on the segment): the
    /// spline over the fixed sensor arc positions is linear in its values, so its
    /// integrals are a matrix. For reports: the engine fits the spline per frame instead
    /// (O(n), where this is O(n²) in time and memory).
    pub fn arc_weights(&self) -> Vec<f64> {
        let arcs: Vec<f64> = self.nodes.iter().map(|n| n.arc_position_mm).collect();
        arc_weights(&arcs, self.interpolation, self.extrapolation)
    }

    /// A human-readable description of the plan (`bragg compile`).
    pub fn describe(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "plan for `{}`", self.name);
        let geometry = match self.geometry {
            Geometry::Planar => "planar".to_owned(),
            Geometry::Spatial {
                channel_cos,
                channel_sin,
            } => format!(
                "spatial, channel at φ_c = {:.6}°",
                channel_sin.atan2(channel_cos).to_degrees()
            ),
        };
        let mount = match self.mount {
            Mount::TipFixedSliding => "tip fixed, sliding",
            Mount::Bonded => "bonded",
        };
        let _ = writeln!(
            out,
            "  manipulator: {geometry}; L = {} mm, channel offset d = {} mm, mount {mount}",
            self.length_mm, self.offset_mm
        );
        let _ = writeln!(
            out,
            "  optics: K_ε = {:.6}, K_T = {:e} 1/K, temperature column {}, strain limit {:.4} %",
            self.strain_coefficient,
            self.temperature_coefficient_per_k,
            if self.temperature { "on" } else { "off" },
            100.0 * self.strain_limit
        );
        let _ = writeln!(
            out,
            "  input: {} columns [{}]; plausible |Δλ/λ₀| ≤ {:.6}",
            self.columns.len(),
            self.columns.join(", "),
            self.plausible_relative_shift
        );
        let _ = writeln!(
            out,
            "  profile: {} interpolation, {} extrapolation; output {} samples every {:.6} mm",
            // as the description spells them
            match self.interpolation {
                SplineKind::NotAKnot => "not_a_knot",
                SplineKind::Natural => "natural",
                SplineKind::Linear => "linear",
            },
            match self.extrapolation {
                Extrapolation::Extend => "extend",
                Extrapolation::Constant => "constant",
            },
            self.samples,
            self.step_mm()
        );
        if let Some(m) = &self.mechanics {
            let _ = writeln!(
                out,
                "  mechanics: the profile is the fitted rod ({} parameters: the cable moment and {} loads; {} grid intervals); the interpolation above is its fallback",
                m.parameters(),
                m.loads.len(),
                m.intervals()
            );
        }
        for n in &self.nodes {
            let _ = writeln!(
                out,
                "  node {} at s = {} mm: columns {:?}, {} unknowns, gains C_p = {}, C_n = {}, twist {}°",
                n.id,
                n.arc_position_mm,
                n.columns,
                n.unknowns,
                n.gain_positive,
                n.gain_negative,
                n.twist_rad.to_degrees()
            );
            let m = n.columns.len();
            for r in 0..n.unknowns {
                let row: Vec<String> = n.pseudo_inverse[r * m..(r + 1) * m]
                    .iter()
                    .map(|&v| format!("{:>14.9}", tidy(v)))
                    .collect();
                let label = match r {
                    0 => "B1 = κ'·sin φ'",
                    1 => "B2 = κ'·cos φ'",
                    _ if n.twist && r + 1 == n.unknowns => "B4 = τ (linear)",
                    _ => "B3 = K_T·ΔT",
                };
                let _ = writeln!(out, "    {label:<15} = [{} ]·Λ", row.join(""));
            }
        }
        let n = self.nodes.len();
        let _ = writeln!(out, "  sensor-arc integrals ∫₀^s_j k_ss ds = W·k:");
        let weights = self.arc_weights();
        for j in 0..n {
            let row: Vec<String> = weights[j * n..(j + 1) * n]
                .iter()
                .map(|&v| format!("{:>14.9}", tidy(v)))
                .collect();
            let _ = writeln!(out, "    {:<15} = [{} ]·k", self.nodes[j].id, row.join(""));
        }
        out
    }
}

/// A value for a 9-decimal table: round-off below the last digit prints as 0, not −0.
fn tidy(v: f64) -> f64 {
    if v.abs() < 5e-10 { 0.0 } else { v }
}

/// Compile a validated sensor into a plan.
pub fn compile(sensor: &Sensor) -> Plan {
    let mut columns = Vec::new();
    let mut reference_nm = Vec::new();
    let mut column_inverse_strain_coefficient = Vec::new();
    let mut column_temperature_weight = Vec::new();
    let mut column_temperature_only = Vec::new();
    let kt = sensor.optics().temperature_coefficient_per_k;
    let mut nodes = Vec::with_capacity(sensor.nodes().len());
    for node in sensor.nodes() {
        let start = columns.len();
        for core in node.cores() {
            columns.push(format!(
                "{}.{}",
                sensor.fibers()[core.fiber()].id(),
                node.id()
            ));
            reference_nm.push(core.reference_wavelength_nm());
            column_inverse_strain_coefficient.push(1.0 / core.strain_coefficient());
            column_temperature_weight.push(if kt == 0.0 {
                1.0
            } else {
                core.temperature_coefficient_per_k() / kt
            });
            column_temperature_only.push(core.temperature_only());
        }
        let pinv = &node.system().pseudo_inverse;
        let (unknowns, m) = pinv.shape();
        let mut pseudo_inverse = Vec::with_capacity(unknowns * m);
        for r in 0..unknowns {
            for c in 0..m {
                pseudo_inverse.push(pinv[(r, c)]);
            }
        }
        let reference_map = node.reference_map().as_ref().map_or_else(Vec::new, |r| {
            let mut flat = Vec::with_capacity(r.nrows() * r.ncols());
            for row in 0..r.nrows() {
                for c in 0..r.ncols() {
                    flat.push(r[(row, c)]);
                }
            }
            flat
        });
        nodes.push(NodePlan {
            reference_map,
            id: node.id().to_owned(),
            arc_position_mm: node.arc_position_mm(),
            columns: start..columns.len(),
            unknowns,
            twist: node.estimates_twist(),
            twist_helix: node
                .cores()
                .iter()
                .filter(|_| node.estimates_twist())
                .find_map(|c| {
                    sensor.fibers()[c.fiber()]
                        .helix()
                        .map(|h| [h.radius_mm, h.rate_rad_per_mm, c.grating_length_mm()])
                })
                .unwrap_or([0.0; 3]),
            pseudo_inverse,
            gain_positive: node.friction().positive,
            gain_negative: node.friction().negative,
            twist_rad: node.twist_offset_rad(),
            twist_cos: node.twist_offset_rad().cos(),
            twist_sin: node.twist_offset_rad().sin(),
        });
    }
    let reference_start = columns.len();
    for r in sensor.reference_gratings() {
        columns.push(format!("{}.{}", sensor.fibers()[r.fiber()].id(), r.id()));
        reference_nm.push(r.reference_wavelength_nm());
        column_inverse_strain_coefficient.push(1.0 / sensor.optics().strain_coefficient);
        column_temperature_weight.push(r.temperature_weight());
        column_temperature_only.push(true);
    }
    let reference_columns = reference_start..columns.len();
    let interpolation = match sensor.reconstruction().interpolation {
        Interpolation::NotAKnot => SplineKind::NotAKnot,
        Interpolation::Natural => SplineKind::Natural,
        Interpolation::Linear => SplineKind::Linear,
        // The fallback profile (and the node placement of step 9) of the mechanics fit.
        Interpolation::Mechanics => SplineKind::NotAKnot,
    };
    let extrapolation = match sensor.reconstruction().extrapolation {
        ModelExtrapolation::Extend => Extrapolation::Extend,
        ModelExtrapolation::Constant => Extrapolation::Constant,
    };
    let m = &sensor.manipulator();
    let geometry = match m.kind {
        ManipulatorKind::Planar => Geometry::Planar,
        ManipulatorKind::Spatial {
            channel_direction_rad,
        } => Geometry::Spatial {
            channel_cos: channel_direction_rad.cos(),
            channel_sin: channel_direction_rad.sin(),
        },
    };
    Plan {
        name: sensor.name().to_owned(),
        columns,
        reference_nm,
        plausible_relative_shift: plausible_relative_shift(sensor),
        nodes,
        geometry,
        mount: m.mount,
        length_mm: m.flexible_length_mm,
        offset_mm: m.channel_offset_mm,
        interpolation,
        extrapolation,
        samples: sensor.reconstruction().samples,
        strain_coefficient: sensor.optics().strain_coefficient,
        temperature_coefficient_per_k: sensor.optics().temperature_coefficient_per_k,
        temperature: sensor.optics().temperature.has_column(),
        twist: sensor.nodes().iter().any(|n| n.estimates_twist()),
        column_inverse_strain_coefficient,
        column_temperature_weight,
        column_temperature_only,
        reference_columns,
        strain_limit: sensor.optics().strain_limit,
        curvature_limit_per_mm: sensor
            .nodes()
            .iter()
            .map(|n| n.max_curvature_per_mm())
            .fold(f64::INFINITY, f64::min),
        mechanics: mechanics::compile(sensor),
    }
}

/// W with ∫₀^{s_j} S[k](s) ds = Σ_i W_ji k_i, where S[k] is the spline through (s_i, k_i):
/// the spline is linear in its values, so column i is the integrals of the spline through
/// the i-th unit vector.
fn arc_weights(arcs: &[f64], kind: SplineKind, extrapolation: Extrapolation) -> Vec<f64> {
    let n = arcs.len();
    let mut weights = vec![0.0; n * n];
    let mut spline = PiecewiseCubic::with_capacity(n);
    let mut unit = vec![0.0; n];
    for i in 0..n {
        unit.iter_mut().for_each(|u| *u = 0.0);
        unit[i] = 1.0;
        // Validated arcs are strictly increasing and finite, so the fit cannot fail.
        if spline.fit(kind, extrapolation, arcs, &unit).is_ok() {
            for j in 0..n {
                weights[j * n + i] = spline.integral(0.0, arcs[j]);
            }
        }
    }
    weights
}

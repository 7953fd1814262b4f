//! # bragg-sim — the forward model and the evaluation metrics
//!
//! Simulation for checking the reconstruction: given a manipulator curvature profile
//! κ_cm(s') and a *truth* sensor (which may differ from the one used to reconstruct —
//! miscalibrated lever arms, gains, twist), [`simulate`] places every node on the
//! manipulator, derives the sensor's curvature, the raw reading the friction gain and twist
//! imply, each core's strain and its wavelength (with optional temperature and grating
//! averaging), in the engine's column order, together with the ground truth: the
//! centreline, the tip and the per-node values. [`shapes`] names the families of profiles
//! the paper's experiments and the reference model's limits call for (constant, linear,
//! S-curve, obstacles, bend–straighten, Kirchhoff-rod contacts, random smooth), [`Noise`]
//! adds seeded interrogator noise, and [`metrics`] computes the shape and tip errors of the
//! paper's Tables IV–V.
//!
//! **Spatial manipulators** bend in space: a [`SpatialProfile`] gives the manipulator's
//! curvature vector (κ₁, κ₂) along its arc in the rotation-minimising (Bishop) frame that
//! starts at the base as the sensor's section frame (+x the φ = 0 direction, +z φ = 90°,
//! base tangent +y — the engine's output frame). [`simulate_spatial`] keeps the sensor at
//! the constant offset d in the channel direction φ_c of that frame, so ds = (1 −
//! d·κ_along) ds' with κ_along = |κ| cos(ψ − φ_c) the curvature's component along the
//! channel, the sensor's curvature vector is κ/(1 − d·κ_along), the raw reading is its
//! magnitude and direction through the node's gain and twist, and the truth centreline is
//! the frame ODE integrated by Gauss–Legendre collocation (module docs of
//! `forward` and [`spatial`]). [`shapes::spatial_family_with`] names the spatial families
//! (a bend in each direction, a turning bend, helices, a two-direction S-curve, random
//! smooth curvature vectors); [`Shape`] and [`simulate_shape`] take either kind.
//!
//! This crate is written **apart from the reconstruction path** so that each checks the
//! other: it depends on `bragg-model` for the validated [`bragg_model::Sensor`] only, never
//! on `bragg-compile`, `bragg-engine` or `bragg-numeric`, and does its own quadrature
//! (composite Gauss–Legendre, [`quadrature`]), root finding and rod shooting. The physics
//! is the inverse of docs/reference-model.md steps 1–13, derived from the model (not from
//! the engine's code): the exact offset-curve metric ds = (1 − d·κ_cm) ds' of deviation
//! D3, the signed in-plane curvature of D2.
//!
//! Not for: reconstruction, calibration, files or formatting (the CLI's `bragg simulate`
//! and `bragg evaluate` read and write them); nothing here is on a real-time path.

mod forward;
pub mod kirchhoff;
pub mod metrics;
mod noise;
mod profile;
pub mod quadrature;
pub mod rod;
pub mod shapes;
pub mod spatial;

pub use forward::{
    ForwardError, ForwardOptions, NodeTruth, Shape, Simulated, Temperature, Truth, columns,
    simulate, simulate_shape, simulate_spatial, straight_reference, strain_bound,
    strain_bound_any_direction,
};
pub use kirchhoff::{
    LoadedRod, MECHANICS_SHAPES, MechanicsShapeError, RodSpec, mechanics_family, mechanics_rod,
};
pub use metrics::{FrameMetrics, Overall, frame_metrics, overall};
pub use noise::{BadSigma, FRAME_STREAM, Noise, REFERENCE_STREAM};
pub use profile::{PlanarCurve, Profile};
pub use rod::{ContactRod, RodError};
pub use shapes::{
    ALL_SHAPES, MAX_STEPS, SHAPES, SPATIAL_SHAPES, ShapeError, SpatialFrame, UnknownShape, family,
    family_with, is_spatial_shape, spatial_family, spatial_family_with,
};
pub use spatial::{SpatialCurve, SpatialProfile};

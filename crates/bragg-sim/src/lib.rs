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
pub mod metrics;
mod noise;
mod profile;
pub mod quadrature;
pub mod rod;
pub mod shapes;

pub use forward::{
    ForwardError, ForwardOptions, NodeTruth, Simulated, Temperature, Truth, columns, simulate,
    straight_reference, strain_bound,
};
pub use metrics::{FrameMetrics, Overall, frame_metrics, overall};
pub use noise::{BadSigma, FRAME_STREAM, Noise, REFERENCE_STREAM};
pub use profile::{PlanarCurve, Profile};
pub use rod::{ContactRod, RodError};
pub use shapes::{SHAPES, ShapeError, UnknownShape, family, family_with};

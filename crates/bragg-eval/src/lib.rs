//! # bragg-eval — the experiment protocols
//!
//! What Bragg runs to evaluate a sensor design or to reproduce the paper, as library calls
//! that return typed reports (structs for rows, enums for statuses, all
//! serde-serialisable). `bragg compare`, `bragg demo`, `bragg bench` and
//! `bragg calibrate` parse their arguments, call this crate and render what it returns;
//! `bragg evaluate` feeds [`evaluation`] its rows and renders its typed report (whose
//! JSON shape is the CLI's).
//!
//! - [`check`]: what `bragg check --format json` reports on a description (derived
//!   mechanics, node matrices, noise gains, or every diagnostic);
//! - [`compare`]: the layout comparison suite (shape families through each layout's own
//!   forward model and engine, Monte Carlo noise trials against the linearised spread,
//!   heated straight frames, peak strain, condition numbers, the noise gain);
//! - [`demo`]: the paper's experiments on the reference sensor, simulated — the
//!   calibration protocol (Tables II and III), free bending (Table IV), obstacles and
//!   contacts (Table V);
//! - [`simulate`]: a named shape family through a truth sensor's forward model, with
//!   seeded noise (`bragg simulate`);
//! - [`evaluation`]: `bragg evaluate`'s protocol (frames matched to a truth by id,
//!   reconstructed and scored; the overall figures);
//! - [`frames`]: synthetic frames from the forward model for timing;
//! - [`jig`]: calibration-jig recordings from the forward model (`bragg simulate --jig`);
//! - [`jig_file`]: the jig CSV of `bragg calibrate`, bytes to a `Jig`;
//! - [`truth_file`]: the truth JSON of `bragg simulate`, bytes to a `Truth` for
//!   `bragg evaluate`;
//! - [`writeback`]: a calibration's fitted values put back into the description;
//! - [`paper`]: the paper's published data (Tables II–V, §II-B, §IV-C), cited.
//!
//! The frames come from `bragg-sim` (the forward model written apart from the
//! reconstruction), the reconstructions from `bragg-engine`, the fits from
//! `bragg-calibrate`; this crate holds the protocols that combine them and nothing
//! numeric of its own beyond the statistics of the reports.

pub mod bound;
pub mod check;
pub mod compare;
pub mod demo;
mod describe;
pub mod evaluation;
pub mod frames;
pub mod jig;
pub mod jig_file;
pub mod mechanics;
pub mod paper;
pub mod simulate;
pub mod truth_file;
pub mod writeback;

pub use describe::{coarse_grid_warning, describe_frame_error};

/// The shipped calibrated reference sensor (`sensors/reference-cdm.yaml`: Tables II and
/// III), embedded so the demo needs no file.
pub const REFERENCE_SENSOR: &str = include_str!("../../../sensors/reference-cdm.yaml");

/// The shipped design-form reference sensor (`sensors/reference-cdm-design.yaml`: lever
/// arms from the lumen geometry, gains 1), the calibration demo's starting point.
pub const DESIGN_SENSOR: &str = include_str!("../../../sensors/reference-cdm-design.yaml");

/// The reference sensor with its manipulator's mechanics and `interpolation: mechanics`
/// (`sensors/reference-cdm-mechanics.yaml`).
pub const MECHANICS_SENSOR: &str = include_str!("../../../sensors/reference-cdm-mechanics.yaml");

/// The five-node two-fiber design (`sensors/two-fiber-five-node.yaml`).
pub const FIVE_NODE_SENSOR: &str = include_str!("../../../sensors/two-fiber-five-node.yaml");

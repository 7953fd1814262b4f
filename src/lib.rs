//! # bragg — fiber Bragg grating shape sensing
//!
//! The facade crate: one dependency that brings the stages of the data flow, each its own
//! crate (see ARCHITECTURE.md):
//!
//! - [`desc`]: the YAML description language and its JSON schema;
//! - [`model`]: validation, cross-section mechanics and node matrices;
//! - [`compile`]: the immutable reconstruction plan;
//! - [`engine`]: the allocation-free per-frame engine;
//! - [`sim`]: the forward model, shape families and error metrics;
//! - [`calibrate`]: calibration from jig data;
//! - [`eval`]: the experiment protocols (layout comparison, the paper's experiments,
//!   synthetic frames, calibration write-back) as typed reports, and the paper's data.
//!
//! The `bragg` binary of this package is the command-line tool (`bragg --help`), behind
//! the default feature `cli`. A library user who wants none of the command line's
//! dependencies (clap, miette, plotters, indicatif, csv) depends on
//! `bragg = { version = "…", default-features = false }`.

pub use bragg_calibrate as calibrate;
pub use bragg_compile as compile;
pub use bragg_desc as desc;
pub use bragg_engine as engine;
pub use bragg_eval as eval;
pub use bragg_model as model;
pub use bragg_sim as sim;

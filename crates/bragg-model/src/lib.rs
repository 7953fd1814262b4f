//! # bragg-model — the validated sensor model
//!
//! Second stage of the data flow: takes a [`bragg_desc::SensorDescription`], resolves every
//! name to an index, checks every quantity (all problems in one pass, each with its field
//! path and a hint), converts to engine units (mm, N, rad), and derives what the physics
//! fixes: the neutral axis and bending stiffness of the cross-section ([`section`]), each
//! core's lever arm, and each node's matrix A_j with its SVD analysis and pseudo-inverse
//! ([`node_matrix`], eqs. 8–9).
//!
//! Not for: per-frame work (that is the compiled pipeline's and the engine's), files or
//! formatting (the CLI's). The YAML types stay in `bragg-desc`; nothing of serde leaks out
//! of this crate's API except through [`validate`]'s input.

pub mod acquisition;
mod edit;
pub mod limits;
pub mod math;
pub mod mechanics;
pub mod node_matrix;
pub mod section;
mod sensor;
mod validate;

pub use bragg_desc::{Diagnostic, Diagnostics, Location, Severity};
pub use limits::{MAX_COLUMNS, MAX_NODES, MAX_SAMPLES, MIN_SAMPLES, Samples, SamplesError};
pub use node_matrix::NodeSystem;
pub use sensor::*;
pub use validate::{Validated, load, max_curvature, validate};

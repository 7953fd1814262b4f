//! # bragg-engine — one frame of wavelengths in, a shape out
//!
//! Fourth stage of the data flow. An [`Engine`] owns a compiled [`Plan`] and the scratch
//! space its frames need, sized once in [`Engine::new`]; [`Engine::reconstruct`] then runs
//! reference-model steps 1–13 on one frame without allocating and returns a borrowed
//! [`Frame`] (or a [`FrameError`] naming what made the frame unusable — never a NaN shape).
//!
//! Planar manipulators follow the reference model exactly, with deviations D2 (signed
//! in-plane curvature k = κ·cos φ instead of eq. 16's cos φ(s) factor) and D3 (CDM arc
//! length by the offset-curve metric ds_cm = (1 + d·k) ds instead of eq. 19's fit).
//! Spatial manipulators keep the curvature vector, apply the channel offset along the
//! channel direction and integrate a rotation-minimising (Bishop) frame.
//!
//! [`Engine::uncertainty`] gives the linearised spread of a frame's tip and centreline
//! under wavelength noise ([`Spread`]), from the pipeline's Jacobian by forward-mode
//! differentiation ([`Engine::jacobian`]; see [`uncertainty`]).
//!
//! Not for: parsing, files or formatting (the CLI's), compile-time precomputation (the
//! compiler's), or simulation (the forward model lives apart so each checks the other).

mod error;
mod frame;
pub mod mechanics;
mod planar;
mod run;
mod spatial;
pub mod uncertainty;

pub use bragg_compile::{Geometry, Plan};
pub use error::FrameError;
pub use frame::{
    Frame, FrameDiagnostics, MechanicsFailure, MechanicsFit, MechanicsStatus, NodeState,
};
pub use planar::Simd;
pub use run::Engine;
pub use uncertainty::{Jacobian, NoiseGain, Spread};

//! # bragg-numeric — allocation-free numeric kernels for the per-frame pipeline
//!
//! Small, dependency-free building blocks that the real-time shape reconstruction runs at
//! kHz frame rates inside a budget of a few microseconds: interpolation of scattered samples
//! (curvatures at the gratings) as a piecewise cubic with its exact derivatives and integrals
//! ([`spline`], matching MATLAB `spline` and SciPy `CubicSpline`), and advancing a unit
//! complex number e^{iθ} along a fine grid by a cheap small-angle `cis` ([`rotation`]).
//! Everything allocates once, at construction, and never on the per-frame path.
//!
//! For linearised uncertainty, [`dual`] has forward-mode dual numbers and
//! [`generic_spline`] the same spline fits over any [`Real`] scalar, so a profile can be
//! differentiated with respect to its (moving) knots and values.
//!
//! Not for: anything that knows about sensors, cores, gratings, files, units or serde —
//! that is `bragg-model`'s and the engine's business. This crate sees only `f64` slices.

pub mod dual;
pub mod generic_spline;
pub mod rotation;
pub mod spline;

pub use dual::{Dual, Real};
pub use generic_spline::{GenericCubic, GenericJet};
pub use rotation::{cis, cmul, renormalize};
pub use spline::{Extrapolation, Jet, PiecewiseCubic, SplineError, SplineKind};

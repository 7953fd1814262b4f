//! # bragg-acq — live acquisition
//!
//! Frames of wavelengths from wherever they come from, as one [`Source`]: a frames file,
//! standard input, a Micron Optics / Luna x30 core interrogator (`sm130://HOST[:PORT]`)
//! or a Luna Hyperion x55 (`hyperion://HOST[:PORT]`). A source yields [`Item`]s: a
//! [`Frame`] (wavelengths in the plan's column order, with the interrogator's timestamp,
//! serial number and counter), a [`Rejected`] record (a frame that cannot be used, naming
//! its channel and grating; the stream goes on), or an [`Event`] (a reconnection, a
//! timeout, lost frames: diagnostics, never a silent gap).
//!
//! - [`assign`]: the pure peak-to-grating assignment (missing peaks, two peaks in one
//!   window, ghost peaks outside every window).
//! - [`client`]: blocking interrogator clients over `std::net`, around `bragg-wire`'s
//!   codecs: timeouts, reconnection with backoff, counter gaps.
//! - [`server`]: the simulator servers behind `bragg serve`, with fault injection.
//! - [`reference`](mod@reference): a straight reference captured from any source (the mean of N frames),
//!   refused when their spread says the sensor moved.
//! - [`pacing`]: when a replayed recording's rows are due (their `time_s`, else a
//!   default rate).
//!
//! Not for: decoding bytes (that is `bragg-wire`, sans I/O), reconstruction (the engine)
//! or rendering (the CLI).

pub mod assign;
pub mod client;
pub mod pacing;
pub mod reference;
pub mod server;
mod source;
mod spec;

pub use source::{Event, Frame, Item, Limits, Rejected, Source};
pub use spec::{Protocol, Sm130Mode, SourceSpec};

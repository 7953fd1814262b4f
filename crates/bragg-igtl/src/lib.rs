//! # bragg-igtl — the shape in 3D Slicer, over OpenIGTLink
//!
//! A live output stage beside the engine: reconstructed shapes in, OpenIGTLink messages
//! out.
//!
//! - [`codec`]: pure bytes ↔ messages. The 58-byte header (header version 1, big-endian,
//!   CRC-64 ECMA-182 of the body from the `crc` crate), `TRANSFORM` and `POLYDATA`
//!   bodies, and a bounded decoder ([`codec::decode`]) for tests and fuzzing.
//! - [`shape`]: a shape as messages — the centreline as a `POLYDATA` polyline with a
//!   curvature point attribute, the tip pose as a `TRANSFORM`; the device names.
//! - [`stream`]: the transports. A [`Publisher`] takes shapes from the reconstruction
//!   loop without waiting on the network; sender threads write the latest shape to a
//!   server (`--igtl HOST:PORT`) or to every client of a listener (`--igtl-listen`) at a
//!   bounded display rate, counting the display frames they skip, and survive peers that
//!   stall, leave and come back.
//!
//! Not for: reconstruction (the engine's), flags and printing (the CLI's), or reading
//! OpenIGTLink streams in production (the decoder reads what Bragg writes, for tests).

pub mod codec;
pub mod shape;
pub mod stream;

pub use codec::{DeviceName, PolyData, Timestamp, Transform};
pub use shape::{Devices, Shape};
pub use stream::{Config, Event, Publisher, Rate, Stats, Target};

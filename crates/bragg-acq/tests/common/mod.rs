//! What the loopback and reference-capture tests share: the reference sensor's channel
//! map and columns, its reference wavelengths, a loopback server's options and bounded
//! limits.
#![allow(dead_code)]

use std::net::SocketAddr;
use std::time::Duration;

use bragg_acq::Limits;
use bragg_acq::server::{Faults, ServeOptions};
use bragg_model::acquisition::PeakMap;

pub const REFERENCE: &str = include_str!("../../../../sensors/reference-cdm.yaml");
/// The reference sensor's reference wavelengths, nm, in column order.
pub const REF_NM: [f64; 6] = [1535.0, 1540.0, 1545.0, 1550.0, 1555.0, 1560.0];

/// The reference sensor's channel map (its `acquisition` section, validated).
pub fn map() -> PeakMap {
    let d = bragg_desc::parse(REFERENCE.as_bytes()).expect("parses");
    bragg_model::validate(&d)
        .expect("valid")
        .sensor
        .acquisition()
        .expect("present")
        .clone()
}

/// The plan's column order for the reference sensor: by node, fibers within.
pub fn columns() -> Vec<String> {
    ["f1.aa1", "f2.aa1", "f1.aa2", "f2.aa2", "f1.aa3", "f2.aa3"]
        .map(str::to_owned)
        .to_vec()
}

/// A simulator on a free loopback port, as fast as the client asks, once through.
pub fn options(faults: Faults) -> ServeOptions {
    ServeOptions {
        bind: SocketAddr::from(([127, 0, 0, 1], 0)),
        rate_hz: None,
        looping: false,
        faults,
    }
}

/// `frames` frames, with a 10 s duration and a 500 ms timeout as guards.
pub fn limits(frames: u64) -> Limits {
    Limits {
        frames: Some(frames),
        duration: Some(Duration::from_secs(10)),
        timeout: Some(Duration::from_millis(500)),
    }
}

//! Guarded extrapolation (issue 9, item 7): the strain check covers the whole
//! reconstructed profile, extrapolated parts included, and each frame reports how much of
//! the manipulator lies beyond its outer nodes.
//!
//! The sensor is three-fiber-120 bonded with no channel offset, so the manipulator's
//! curvature is the sensor's and s' = L − s: nodes at s = 5, 15, 25 mm sit at s' = 30, 20,
//! 10 mm of the 35 mm segment. Readings k = 0.05, 0.01, 0.05 1/mm make the not-a-knot
//! profile the parabola k(s') = 0.01 + 4·10⁻⁴·(s' − 20)², whose extension reaches
//! k(0) = 0.01 + 4·10⁻⁴·400 = 0.17 1/mm at the base — beyond the 0.15 1/mm at which a core
//! of this sensor (radius 0.1 mm, 1.5 % strain) reaches the limit, while every node reads
//! only a third of it.

mod common;

use bragg_engine::Engine;
use common::*;

fn bonded(extrapolation: &str) -> bragg_model::Sensor {
    let yaml = THREE_FIBER
        .replace("channel_offset_mm: 2.45", "channel_offset_mm: 0.0")
        .replace("mount: tip_fixed_sliding", "mount: bonded")
        .replace("extrapolation: extend", extrapolation);
    sensor(&yaml)
}

fn spatial(extrapolation: &str) -> bragg_model::Sensor {
    let yaml = THREE_FIBER
        .replace("extrapolation: extend", extrapolation)
        .replace("channel_offset_mm: 2.45", "channel_offset_mm: 0.0")
        .replace("mount: tip_fixed_sliding", "mount: bonded")
        .replace(
            "  kind: planar\n",
            "  kind: spatial\n  channel_direction_deg: 0.0\n",
        );
    sensor(&yaml)
}

const EXTEND: &str = "extrapolation: extend";

const READINGS: [(f64, f64); 3] = [(0.05, 0.0), (0.01, 0.0), (0.05, 0.0)];

#[test]
fn an_extended_profile_beyond_the_limit_is_flagged() {
    for s in [bonded(EXTEND), spatial(EXTEND)] {
        let mut engine = Engine::new(bragg_compile::compile(&s));
        let limit = engine.plan().curvature_limit_per_mm();
        assert!((limit - 0.015 / 0.1).abs() < 1e-12, "{limit}");
        let frame = engine
            .reconstruct(&wavelengths(&s, &READINGS, 0.0))
            .expect("frame");
        let d = frame.diagnostics;
        // Every node is well inside the limit: a third of it.
        assert!(d.max_strain < d.strain_limit / 2.0, "{d:?}");
        assert!(
            (d.profile_max_curvature_per_mm - 0.17).abs() < 1e-12,
            "{d:?}"
        );
        assert!((d.profile_max_strain - 0.17 / limit * 0.015).abs() < 1e-12);
        assert!(d.profile_strain_exceeded() && d.strain_exceeded(), "{d:?}");
        assert!((d.extrapolated_proximal_mm - 10.0).abs() < 1e-12, "{d:?}");
        assert!((d.extrapolated_distal_mm - 5.0).abs() < 1e-12, "{d:?}");
    }
}

#[test]
fn constant_extrapolation_holds_the_end_values() {
    let constant = "extrapolation: constant";
    for s in [bonded(constant), spatial(constant)] {
        let mut engine = Engine::new(bragg_compile::compile(&s));
        let frame = engine
            .reconstruct(&wavelengths(&s, &READINGS, 0.0))
            .expect("frame");
        let d = frame.diagnostics;
        // Held at 0.05 beyond the end nodes; between them the parabola stays below.
        assert!(
            (d.profile_max_curvature_per_mm - 0.05).abs() < 1e-12,
            "{d:?}"
        );
        assert!(!d.strain_exceeded(), "{d:?}");
    }
}

/// A bend whose direction varies along the length: 0.02 1/mm toward 0°, 90° and 180° at
/// the three nodes; the magnitude of the spatial profile is largest at the base.
#[test]
fn spatial_magnitude_is_checked_between_the_nodes() {
    let s = spatial(EXTEND);
    let mut engine = Engine::new(bragg_compile::compile(&s));
    let readings = [
        (0.02, 0.0),
        (0.02, std::f64::consts::FRAC_PI_2),
        (0.02, std::f64::consts::PI),
    ];
    let frame = engine
        .reconstruct(&wavelengths(&s, &readings, 0.0))
        .expect("frame");
    let d = frame.diagnostics;
    // Component 1 (κ cos φ) through (s' = 30, 0.02), (20, 0), (10, −0.02): the line
    // 0.002·(s' − 20); component 2 (κ sin φ) through 0, 0.02, 0: 0.02 − 2·10⁻⁴(s' − 20)².
    // At the base s' = 0: (−0.04, 0.02 − 0.08) = (−0.04, −0.06), |κ| = √0.0052.
    let base = (0.04_f64 * 0.04 + 0.06 * 0.06).sqrt();
    let brute = (0..=35_000)
        .map(|i| {
            let x = i as f64 * 1e-3;
            let (k1, k2) = (0.002 * (x - 20.0), 0.02 - 2e-4 * (x - 20.0).powi(2));
            k1.hypot(k2)
        })
        .fold(0.0, f64::max);
    assert!((brute - base).abs() < 1e-12, "the maximum is at the base");
    assert!(
        (d.profile_max_curvature_per_mm - base).abs() < 1e-12,
        "{} vs {base}",
        d.profile_max_curvature_per_mm
    );
}

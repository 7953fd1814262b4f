//! Property tests: invariants of the reconstruction on arbitrary frames.

mod common;

use bragg_engine::Engine;
use common::*;
use proptest::prelude::*;
use std::f64::consts::PI;

fn any_wavelength() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 1500.0..1600.0f64,
        1 => prop::num::f64::ANY,
        1 => Just(0.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Any frame either reconstructs to a finite unit-speed curve or is rejected.
    #[test]
    fn arbitrary_frames_never_panic_and_good_ones_are_unit_speed(
        w in prop::collection::vec(any_wavelength(), 6),
        spatial in any::<bool>(),
    ) {
        let yaml = if spatial {
            REFERENCE.replace("  kind: planar\n", "  kind: spatial\n  channel_direction_deg: 0.0\n")
        } else {
            REFERENCE.to_owned()
        };
        let s = sensor(&yaml);
        let mut engine = Engine::new(bragg_compile::compile(&s));
        if let Ok(frame) = engine.reconstruct(&w) {
            let h = 35.0 / 350.0;
            let mut length = 0.0;
            for pair in frame.centerline.windows(2) {
                let step = ((pair[1][0] - pair[0][0]).powi(2)
                    + (pair[1][1] - pair[0][1]).powi(2)
                    + (pair[1][2] - pair[0][2]).powi(2)).sqrt();
                // A chord is never longer than its arc, up to the quadrature error, which
                // grows like (κh)⁴/720: still ~1e-9 at κ = 0.3 1/mm, beyond any fiber.
                prop_assert!(step.is_finite() && step <= h * (1.0 + 1e-6));
                length += step;
            }
            // A chord of an arc of angle a is shorter by about a²/24 relative.
            prop_assert!(length > 35.0 * (1.0 - 1e-3), "polyline length {length}");
        }
    }

    /// With no channel offset, mirrored readings (φ' → φ' + π) give the mirrored curve.
    #[test]
    fn reversal_mirrors_the_centreline(k in prop::collection::vec(-0.05..0.05f64, 3)) {
        let s = sensor(&DESIGN.replace("channel_offset_mm: 2.45", "channel_offset_mm: 0.0"));
        let mut engine = Engine::new(bragg_compile::compile(&s));
        let readings: Vec<(f64, f64)> = k.iter().map(|&k| (k.abs(), if k < 0.0 { PI } else { 0.0 })).collect();
        let mirrored: Vec<(f64, f64)> = readings.iter().map(|&(a, p)| (a, p + PI)).collect();
        let a = engine.reconstruct(&wavelengths(&s, &readings, 0.0)).expect("frame").clone();
        let b = engine.reconstruct(&wavelengths(&s, &mirrored, 0.0)).expect("frame");
        // Wavelengths λ₀(1 ± Λ) round differently on each side: Λ carries ~1e-16/|Λ|
        // relative error, ~1e-13 here, which the 35 mm curve turns into ~1e-12 mm.
        for (p, q) in a.centerline.iter().zip(&b.centerline) {
            prop_assert!((p[0] + q[0]).abs() < 1e-10 && (p[1] - q[1]).abs() < 1e-10);
        }
    }

    /// Rotating the section (a twist offset on every node) and the readings by the same
    /// angle changes nothing: the reconstruction is equivariant under rotations about the
    /// sensor axis.
    #[test]
    fn twist_offsets_are_rotation_equivariant(
        k in prop::collection::vec(-0.05..0.05f64, 3),
        twist_deg in -180.0..180.0f64,
    ) {
        let plain = design_2x2();
        let twisted = sensor(&DESIGN
            .replace("temperature_compensation: common_mode", "temperature_compensation: none")
            .replace("twist_offset_deg: 0.0", &format!("twist_offset_deg: {twist_deg}")));
        let readings: Vec<(f64, f64)> = k.iter().map(|&k| (k.abs(), if k < 0.0 { PI } else { 0.0 })).collect();
        let rotated: Vec<(f64, f64)> = readings.iter().map(|&(a, p)| (a, p + twist_deg.to_radians())).collect();
        let mut e1 = Engine::new(bragg_compile::compile(&plain));
        let mut e2 = Engine::new(bragg_compile::compile(&twisted));
        let a = e1.reconstruct(&wavelengths(&plain, &readings, 0.0)).expect("frame").clone();
        let b = e2.reconstruct(&wavelengths(&twisted, &rotated, 0.0)).expect("frame");
        for (p, q) in a.centerline.iter().zip(&b.centerline) {
            prop_assert!((p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9, "{:?} {:?}", p, q);
        }
    }
}

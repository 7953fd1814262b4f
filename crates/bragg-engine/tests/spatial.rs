//! Spatial manipulators: the Bishop-frame path against closed forms.

mod common;

use bragg_engine::Engine;
use common::*;
use std::f64::consts::PI;

fn spatial(yaml: &str, channel_deg: f64) -> bragg_model::Sensor {
    sensor(&yaml.replace(
        "  kind: planar\n",
        &format!("  kind: spatial\n  channel_direction_deg: {channel_deg}\n"),
    ))
}

#[test]
fn in_plane_readings_give_the_planar_centreline() {
    let planar = sensor(THREE_FIBER);
    let space = spatial(THREE_FIBER, 0.0);
    let mut a = Engine::new(bragg_compile::compile(&planar));
    let mut b = Engine::new(bragg_compile::compile(&space));
    let readings = [(0.03, 0.0), (0.01, PI), (0.02, 0.0)];
    let w = wavelengths(&planar, &readings, 3.0);
    let fa = a.reconstruct(&w).expect("planar").clone();
    let fb = b.reconstruct(&w).expect("spatial");
    // Two walks (planar: e^{iθ} from the exact θ; spatial: the Magnus frame, exact for a
    // bend in one plane) with the same O(h⁶) quadrature: they agree to rounding.
    for (p, q) in fa.centerline.iter().zip(&fb.centerline) {
        for c in 0..3 {
            assert!((p[c] - q[c]).abs() < 1e-11, "{p:?} {q:?}");
        }
    }
    assert!((fa.tip_angle_rad.abs() - fb.tip_angle_rad).abs() < 1e-12);
}

/// A manipulator bent to constant curvature κ in direction ψ (in the sensor frame) with the
/// channel at φ_c = 0 and offset d: the offset curve has the same tangent, so the sensor's
/// curvature vector is κ/(1 − d·κ·cos ψ) in the same direction; the centreline is the
/// circle p(s) = (1 − cos κs)/κ·(cos ψ, 0, sin ψ) + sin(κs)/κ·(0, 1, 0).
#[test]
fn constant_curvature_in_any_direction_gives_the_circle() {
    let s = spatial(THREE_FIBER, 0.0);
    let d = s.manipulator().channel_offset_mm;
    let mut engine = Engine::new(bragg_compile::compile(&s));
    for (kappa, psi_deg) in [
        (0.03, 90.0_f64),
        (0.02, 30.0),
        (0.04, -135.0),
        (0.01, 180.0),
    ] {
        let psi = psi_deg.to_radians();
        let k_sensor = kappa / (1.0 - d * kappa * psi.cos());
        let readings = vec![(k_sensor, psi); 3];
        let frame = engine
            .reconstruct(&wavelengths(&s, &readings, 0.0))
            .expect("frame");
        let n = frame.centerline.len();
        for (i, p) in frame.centerline.iter().enumerate() {
            let arc = 35.0 * i as f64 / (n - 1) as f64;
            let lateral = (1.0 - (kappa * arc).cos()) / kappa;
            let expected = [
                lateral * psi.cos(),
                (kappa * arc).sin() / kappa,
                lateral * psi.sin(),
            ];
            for c in 0..3 {
                assert!(
                    (p[c] - expected[c]).abs() < 1e-11,
                    "ψ {psi_deg}°: {p:?} vs {expected:?}"
                );
            }
        }
        assert!((frame.tip_angle_rad - kappa * 35.0).abs() < 1e-12);
    }
}

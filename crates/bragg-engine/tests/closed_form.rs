//! Independent numeric checks of the per-frame pipeline against closed forms.

mod common;

use bragg_engine::Engine;
use common::*;

#[test]
fn straight_sensor_gives_the_straight_line() {
    for yaml in [REFERENCE, DESIGN, THREE_FIBER, FIVE_NODE] {
        let s = sensor(yaml);
        let mut engine = Engine::new(bragg_compile::compile(&s));
        let reference = engine.reference_nm().to_vec();
        let frame = engine.reconstruct(&reference).expect("straight frame");
        let n = frame.centerline.len();
        for (i, p) in frame.centerline.iter().enumerate() {
            let s_expected = 35.0 * i as f64 / (n - 1) as f64;
            assert!(p[0].abs() < 1e-15 && p[2].abs() < 1e-15, "{p:?}");
            assert!((p[1] - s_expected).abs() < 1e-12, "{p:?} vs {s_expected}");
        }
        assert!(frame.tip_angle_rad.abs() < 1e-15);
    }
}

#[test]
fn constant_curvature_round_trip_is_exact_with_square_node_matrices() {
    let s = design_2x2();
    let mut engine = Engine::new(bragg_compile::compile(&s));
    for tip_deg in [-90.0_f64, -45.0, -10.0, 5.0, 30.0, 60.0, 90.0] {
        let kappa = tip_deg.to_radians() / 35.0;
        let w = wavelengths(&s, &constant_curvature_readings(&s, kappa), 0.0);
        let frame = engine.reconstruct(&w).expect("good frame");
        let (x, y) = arc(kappa, 35.0);
        let err = ((frame.tip[0] - x).powi(2) + (frame.tip[1] - y).powi(2)).sqrt();
        assert!(err < 1e-9, "tip {tip_deg}°: error {err:e} mm");
        assert!((frame.tip_angle_rad - kappa * 35.0).abs() < 1e-12);
        let n = frame.centerline.len();
        for (i, p) in frame.centerline.iter().enumerate() {
            let (x, y) = arc(kappa, 35.0 * i as f64 / (n - 1) as f64);
            assert!((p[0] - x).abs() < 1e-9 && (p[1] - y).abs() < 1e-9);
        }
    }
}

//! The known limits of the reference model (docs/reference-model.md), derived here
//! independently of the engine and checked against it.

mod common;

use bragg_engine::Engine;
use common::*;

/// The minimum-norm solution B = Aᵀ(AAᵀ)⁻¹Λ of a 2×3 system, with the 2×2 inverse written
/// out: a second method beside the model's SVD pseudo-inverse.
fn min_norm(a: [[f64; 3]; 2], l: [f64; 2]) -> [f64; 3] {
    let g = |i: usize, j: usize| (0..3).map(|c| a[i][c] * a[j][c]).sum::<f64>();
    let (g00, g01, g11) = (g(0, 0), g(0, 1), g(1, 1));
    let det = g00 * g11 - g01 * g01;
    let y = [
        (g11 * l[0] - g01 * l[1]) / det,
        (g00 * l[1] - g01 * l[0]) / det,
    ];
    [0, 1, 2].map(|c| a[0][c] * y[0] + a[1][c] * y[1])
}

#[test]
fn in_plane_bend_reads_with_the_projection_error_at_aa2() {
    // Table II at AA2 (r, θ) for fibers 1 and 2, σ = +1, −1, K_ε = 0.78, z_c by eq. (2).
    let zc = (3.0 * 70.0 * 0.12_f64.powi(2) + 2.6 * (0.25 - 3.0 * 0.0225)) * 0.1
        / (75.0 * 0.125_f64.powi(2) + 2.0 * 70.0 * 0.0144 + 2.6 * (0.25 - 3.0 * 0.0225));
    let k = 0.78;
    let theta = 60.790_f64.to_radians();
    let row = |r: f64, sigma: f64| {
        [
            -k * (zc + r * theta.cos()),
            sigma * k * r * theta.sin(),
            1.0,
        ]
    };
    let a = [row(0.150, 1.0), row(0.158, -1.0)];
    let b = 0.03; // an in-plane bend: B = (0, b, 0)
    let lambda = [a[0][1] * b, a[1][1] * b];
    let rec = min_norm(a, lambda);
    let rel = rec[0].hypot(rec[1]) / b - 1.0;
    let phi = rec[0].atan2(rec[1]).to_degrees();
    // The figures of the reference model: −1.054e-4 relative and +0.8175°.
    assert!(
        (rel + 1.054e-4).abs() < 5e-8,
        "relative curvature error {rel:e}"
    );
    assert!((phi - 0.8175).abs() < 5e-5, "direction error {phi}°");

    // The engine on the same in-plane readings gives exactly the closed form.
    let s = sensor(REFERENCE);
    let mut engine = Engine::new(bragg_compile::compile(&s));
    let readings = vec![(b, 0.0); 3];
    let frame = engine
        .reconstruct(&wavelengths(&s, &readings, 0.0))
        .expect("frame");
    let aa2 = &frame.nodes[1];
    assert!((aa2.raw_curvature_per_mm - rec[0].hypot(rec[1])).abs() < 1e-15);
    assert!((aa2.raw_direction_rad.to_degrees() - phi).abs() < 1e-9);
    // At AA1 r₁cos θ₁ = r₂cos θ₂: no projection error.
    let aa1 = &frame.nodes[0];
    assert!((aa1.raw_curvature_per_mm - b).abs() < 1e-15);
    assert!(aa1.raw_direction_rad.abs() < 1e-12);
}

#[test]
fn projection_error_moves_the_noise_free_tip_by_millimetre_thousandths() {
    // Reference model: "up to ≈ 6e-3 mm at −90°". Readings of an exact constant-curvature
    // bend (gains inverted), reconstructed against the closed-form arc.
    let s = sensor(REFERENCE);
    let mut engine = Engine::new(bragg_compile::compile(&s));
    let mut worst: f64 = 0.0;
    for tip_deg in (-90..=90).step_by(10) {
        let kappa = f64::from(tip_deg).to_radians() / 35.0;
        let w = wavelengths(&s, &constant_curvature_readings(&s, kappa), 0.0);
        let frame = engine.reconstruct(&w).expect("frame");
        let (x, y) = arc(kappa, 35.0);
        let err = (frame.tip[0] - x).hypot(frame.tip[1] - y);
        worst = worst.max(err);
        if tip_deg == -90 {
            assert!((4e-3..8e-3).contains(&err), "tip error at −90°: {err:e} mm");
        }
    }
    assert!(worst < 8e-3, "worst tip error {worst:e} mm");
}

#[test]
fn uniform_heating_of_a_straight_sensor_stays_out_of_the_shape() {
    // +10 K on every grating: Λ = K_T·10 on both cores. With symmetric rows [a, ±b, 1]
    // (AA1), the min-norm solution is B = (a, 0, 1)·2Λ/(2a² + 2): out of plane only.
    let s = sensor(REFERENCE);
    let mut engine = Engine::new(bragg_compile::compile(&s));
    let w = wavelengths(&s, &[(0.0, 0.0); 3], 10.0);
    let frame = engine.reconstruct(&w).expect("frame");
    let l = 6.45e-6 * 10.0;
    let a = s.nodes()[0].system().matrix[(0, 0)];
    let expected = a * l / (a * a + 1.0);
    let aa1 = &frame.nodes[0];
    assert!((aa1.raw_curvature_per_mm - expected.abs()).abs() < 1e-15);
    // B2 = 0 counts as cos φ ≥ 0: the positive gain C_p = 1.024 applies.
    assert!((aa1.curvature_vector[1] - 1.024 * expected).abs() < 1e-15);
    assert!((8e-6..9e-6).contains(&expected.abs()), "{expected:e}");
    // AA1's rows are symmetric: nothing leaks in-plane. AA2 and AA3 are not quite, so a
    // little does (about 1.2e-7 1/mm at AA2 against 8e-6 out of plane).
    assert!(aa1.curvature_vector[0].abs() < 1e-15);
    for n in &frame.nodes {
        assert!(n.curvature_vector[0].abs() < 0.02 * n.curvature_vector[1].abs());
    }
    // Step 7 keeps the out-of-plane part out of the planar shape: the tip moves by the
    // in-plane leak only, well below a tenth of a micrometre.
    assert!(frame.tip[0].abs() < 1e-4, "tip x {:e}", frame.tip[0]);
}

#[test]
fn mirrored_deflections_give_mirrored_centrelines_when_gains_are_equal() {
    // Without a channel offset the mapping is odd in the curvature: any readings and
    // their mirror image (φ' = 0 ↔ π) give centrelines mirrored in x.
    let s = sensor(&DESIGN.replace("channel_offset_mm: 2.45", "channel_offset_mm: 0.0"));
    let mut engine = Engine::new(bragg_compile::compile(&s));
    let readings = [(0.03, 0.0), (0.02, 0.0), (0.045, 0.0)];
    let mirrored: Vec<(f64, f64)> = readings
        .iter()
        .map(|&(k, _)| (k, std::f64::consts::PI))
        .collect();
    let a = engine
        .reconstruct(&wavelengths(&s, &readings, 0.0))
        .expect("frame")
        .clone();
    let b = engine
        .reconstruct(&wavelengths(&s, &mirrored, 0.0))
        .expect("frame");
    for (p, q) in a.centerline.iter().zip(&b.centerline) {
        assert!(
            (p[0] + q[0]).abs() < 1e-12 && (p[1] - q[1]).abs() < 1e-12,
            "{p:?} {q:?}"
        );
    }
    // With the offset, the sensor sits inside one bend and outside the other, so the
    // readings differ; mirrored manipulator bends still reconstruct mirrored.
    let s = design_2x2();
    let mut engine = Engine::new(bragg_compile::compile(&s));
    for tip_deg in [15.0_f64, 60.0, 90.0] {
        let kappa = tip_deg.to_radians() / 35.0;
        let w = wavelengths(&s, &constant_curvature_readings(&s, kappa), 0.0);
        let a = engine.reconstruct(&w).expect("frame").clone();
        let w = wavelengths(&s, &constant_curvature_readings(&s, -kappa), 0.0);
        let b = engine.reconstruct(&w).expect("frame");
        for (p, q) in a.centerline.iter().zip(&b.centerline) {
            assert!(
                (p[0] + q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9,
                "{p:?} {q:?}"
            );
        }
    }
}

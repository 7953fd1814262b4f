//! `reference_grating` temperature compensation (issue 9, item 3): a strain-free grating
//! anywhere along a fiber — here in the needle's handle, 35 mm beyond its 165 mm — gives
//! the temperature term of every node. Expected values from the strain law written here.

use bragg_engine::Engine;

const NEEDLE: &str = include_str!("../sensors/needle-three-fiber.yaml");

/// The shipped needle with a handle grating on f1 at 200 mm (beyond the needle), 1560 nm.
fn needle_with_handle_grating() -> String {
    NEEDLE
        .replace(
            "temperature_compensation: common_mode   # one K_T·ΔT per active area (eq. 8)",
            "temperature_compensation: reference_grating",
        )
        .replace(
            "      - { node: aa4, reference_wavelength_nm: 1547.0, length_mm: 5.0 }\n",
            "      - { node: aa4, reference_wavelength_nm: 1547.0, length_mm: 5.0 }\n    reference_gratings:\n      - { id: handle, arc_position_mm: 200.0, reference_wavelength_nm: 1560.0, length_mm: 5.0 }\n",
        )
}

fn load(yaml: &str) -> bragg_model::Sensor {
    match bragg_model::load(yaml.as_bytes()) {
        Ok(v) => v.sensor,
        Err(d) => panic!("does not load: {d:#?}"),
    }
}

/// Wavelengths of a constant bend κ toward ψ plus ΔT: cores by the strain law with their
/// lever arms, the handle grating by temperature alone.
fn frame(s: &bragg_model::Sensor, kappa: f64, psi: f64, dt: f64) -> Vec<f64> {
    let (k, kt) = (
        s.optics().strain_coefficient,
        s.optics().temperature_coefficient_per_k,
    );
    let mut out: Vec<f64> = s
        .nodes()
        .iter()
        .flat_map(|n| n.cores().iter())
        .map(|c| {
            let l = c.lever_arm();
            let strain = kappa * (l.x * psi.cos() - l.y * psi.sin());
            c.reference_wavelength_nm() * (1.0 + k * strain + kt * dt)
        })
        .collect();
    out.push(1560.0 * (1.0 + kt * dt));
    out
}

#[test]
fn the_handle_grating_is_a_column_and_gives_the_temperature() {
    let s = load(&needle_with_handle_grating());
    let plan = bragg_compile::compile(&s);
    assert_eq!(plan.columns().last().map(String::as_str), Some("f1.handle"));
    assert_eq!(plan.reference_columns(), 12..13);
    let kt = s.optics().temperature_coefficient_per_k;
    let mut engine = Engine::new(plan);
    for (kappa, psi_deg, dt) in [
        (0.0, 0.0, 20.0),
        (0.01, 30.0_f64, 20.0),
        (0.005, -120.0, -7.5),
    ] {
        let f = engine
            .reconstruct(&frame(&s, kappa, psi_deg.to_radians(), dt))
            .expect("frame");
        for n in &f.nodes {
            assert!((n.temperature_term / kt - dt).abs() < 1e-9, "{n:?}");
            assert!((n.curvature_per_mm - kappa).abs() < 1e-12, "{n:?}");
        }
        // The circle of radius 1/κ (a straight needle for κ = 0).
        let len = 165.0;
        let expected = if kappa == 0.0 {
            [0.0, len, 0.0]
        } else {
            let lateral = (1.0 - (kappa * len).cos()) / kappa;
            let psi = psi_deg.to_radians();
            [
                lateral * psi.cos(),
                (kappa * len).sin() / kappa,
                lateral * psi.sin(),
            ]
        };
        for c in 0..3 {
            assert!(
                (f.tip[c] - expected[c]).abs() < 1e-8,
                "{:?} vs {expected:?}",
                f.tip
            );
        }
    }
}

/// One reference grating: σ_T = σ_Λ/K_T with σ_Λ = 1 pm/1560 nm; the bending spread of a
/// symmetric three-core node does not see it (the outer rows' temperature weights sum
/// against bending to zero).
#[test]
fn the_temperature_noise_is_the_reference_gratings() {
    let s = load(&needle_with_handle_grating());
    let kt = s.optics().temperature_coefficient_per_k;
    let mut engine = Engine::new(bragg_compile::compile(&s));
    let straight = engine.reference_nm().to_vec();
    let j = engine.jacobian(&straight).expect("jacobian");
    // Finite differences of the tip against the handle column: zero (temperature alone
    // does not bend the symmetric nodes), and against a core column: as the Jacobian.
    let column = 12;
    let h = 1e-6;
    let mut plus = straight.clone();
    plus[column] += h;
    let tip_plus = engine.reconstruct(&plus).expect("frame").tip;
    let mut minus = straight.clone();
    minus[column] -= h;
    let tip_minus = engine.reconstruct(&minus).expect("frame").tip;
    for c in 0..3 {
        let fd = (tip_plus[c] - tip_minus[c]) / (2.0 * h);
        assert!(
            (fd - j.tip_mm_per_nm[c][column]).abs() < 1e-6,
            "{c}: {fd} vs {}",
            j.tip_mm_per_nm[c][column]
        );
    }
    let mut heated = straight.clone();
    heated[column] += 1e-3; // 1 pm
    let f = engine.reconstruct(&heated).expect("frame");
    let expected = 1e-3 / 1560.0 / kt;
    for n in &f.nodes {
        assert!((n.temperature_term / kt - expected).abs() < 1e-12, "{n:?}");
    }
}

//! Twist of a fiber with helically wound cores (issue 9, item 4): where the layout
//! determines it, each node estimates the twist rate and the reconstruction turns the
//! nodes' curvature vectors from the fiber's (twisting) frame into the manipulator's.
//!
//! The expected values are written here from the geometry of a helix and the strain law,
//! and the frames come from the independent forward model (`bragg-sim`), which turns each
//! core's lever arm with the section and lengthens a helical core's helix exactly.

use bragg_engine::Engine;
use bragg_model::{Diagnostic, Sensor};
use bragg_sim::{ForwardOptions, SpatialProfile};

const SEVEN: &str = include_str!("../sensors/mcf-7core-helical.yaml");

/// K_ε, outer-core radius (mm) and helix rate (rad/mm) of the shipped 7-core fiber.
const K: f64 = 0.78;
const R: f64 = 0.035;
const OMEGA: f64 = std::f64::consts::TAU / 15.0;

fn load(yaml: &str) -> Result<(Sensor, Vec<Diagnostic>), Vec<Diagnostic>> {
    bragg_model::load(yaml.as_bytes())
        .map(|v| (v.sensor, v.warnings))
        .map_err(Vec::from)
}

fn seven(twist: &str) -> Sensor {
    let yaml = SEVEN.replace(
        "samples: 801 }",
        &format!("samples: 801, twist: {twist} }}"),
    );
    let (sensor, warnings) = load(&yaml).expect("valid");
    if twist == "zero" {
        assert_eq!(warnings.len(), 1, "{warnings:#?}");
        assert!(
            warnings[0].message.contains("assumes it does not twist"),
            "{warnings:#?}"
        );
    } else {
        assert!(warnings.is_empty(), "{warnings:#?}");
    }
    sensor
}

/// The six outer cores without the straight centre: their common response to twist is a
/// multiple of the temperature term's, so twist is not determined.
fn six_outer(twist: &str) -> String {
    let start = SEVEN.find("      - core: c0\n").expect("c0");
    let end = SEVEN.find("      - core: c1\n").expect("c1");
    let mut yaml = SEVEN[..start].to_owned() + &SEVEN[end..];
    yaml = yaml.replace(
        "temperature_compensation: reference_core",
        "temperature_compensation: common_mode",
    );
    yaml = yaml.replace(
        "        - { kind: polar, id: c0, radius_mm: 0.0, angle_deg: 0.0 }\n",
        "",
    );
    yaml.replace(
        "samples: 801 }",
        &format!("samples: 801, twist: {twist} }}"),
    )
}

/// A helix of radius r wound at ω is √(1 + r²ω²) long per mm of axis; wound at ω + τ it
/// stretches by r²ωτ/(1 + r²ω²) to first order: the twist column, times K_ε.
#[test]
fn the_twist_column_is_the_helix_closed_form() {
    let s = seven("auto");
    let expected = K * R * R * OMEGA / (1.0 + (R * OMEGA).powi(2));
    for node in s.nodes() {
        assert!(node.estimates_twist(), "{}", node.id());
        let a = node.matrix();
        assert_eq!(a.ncols(), 4, "κ sin φ, κ cos φ, K_T ΔT, τ");
        for (row, core) in node.cores().iter().enumerate() {
            let want = if core.temperature_only() {
                0.0
            } else {
                expected
            };
            assert!(
                (a[(row, 3)] - want).abs() < 1e-18,
                "{} row {row}: {} vs {want}",
                node.id(),
                a[(row, 3)]
            );
        }
        let gain = node.noise().twist_rad_per_mm_per_pm.expect("twist noise");
        // Six outer cores see τ alike (their bending terms cancel in the sum) after the
        // centre core's temperature is taken off: σ_τ² = (σ₀² + σ²/6)/c², σ = 1 pm/λ.
        let lambda: Vec<f64> = node
            .cores()
            .iter()
            .map(|c| c.reference_wavelength_nm())
            .collect();
        let sigma = 1e-3 / lambda[1];
        let sigma0 = 1e-3 / lambda[0];
        let closed = (sigma0 * sigma0 + sigma * sigma / 6.0).sqrt() / expected;
        assert!((gain / closed - 1.0).abs() < 1e-9, "{gain} vs {closed}");
    }
}

/// A fiber twisting at 0.005 rad/mm (the section turns by 2 rad over the 400 mm) under a
/// constant bend, gratings averaged: each node reads the twist rate and the section's
/// turn, and the centreline is the circle to round-off. Read as untwisted (`twist:
/// zero`), the same frames give a shape 170 mm off: the bend direction turns with the
/// section.
#[test]
fn a_twisting_fiber_reads_its_twist_and_keeps_the_shape() {
    let tau = 0.005;
    let (kappa, direction) = (0.004_f64, 0.6_f64);
    let estimate = seven("auto");
    let frames = bragg_sim::simulate_spatial(
        &estimate,
        &SpatialProfile::constant(kappa, direction),
        &ForwardOptions {
            grating_average: true,
            twist_rate_rad_per_mm: tau,
            ..ForwardOptions::default()
        },
    )
    .expect("simulated");
    let circle = |arc: f64| {
        let lateral = (1.0 - (kappa * arc).cos()) / kappa;
        [
            lateral * direction.cos(),
            (kappa * arc).sin() / kappa,
            lateral * direction.sin(),
        ]
    };
    let error = |f: &bragg_engine::Frame| -> f64 {
        let n = f.centerline.len();
        f.centerline
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let want = circle(400.0 * i as f64 / (n - 1) as f64);
                (0..3).map(|c| (p[c] - want[c]).abs()).fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    };
    let mut engine = Engine::new(bragg_compile::compile(&estimate));
    let f = engine.reconstruct(&frames.wavelengths_nm).expect("frame");
    for node in &f.nodes {
        // Exact, not to first order: the linear column alone reads τ·(1 + τ/(2ω)), 0.6 %
        // high, and the gratings' lever arms 0.5 % short (they average a helix wound at
        // ω + τ).
        assert!(
            (node.twist_rate_rad_per_mm / tau - 1.0).abs() < 1e-9,
            "{}: τ {} vs {tau}",
            node.sensor_arc_mm,
            node.twist_rate_rad_per_mm
        );
        // ψ = −τ·(L − s), the section's turn since the base.
        let psi = -tau * (400.0 - node.sensor_arc_mm);
        assert!(
            (node.twist_angle_rad - psi).abs() < 1e-9,
            "{} vs {psi}",
            node.twist_angle_rad
        );
    }
    let with_twist = error(f);
    let mut zero = Engine::new(bragg_compile::compile(&seven("zero")));
    let without = error(zero.reconstruct(&frames.wavelengths_nm).expect("frame"));
    // Measured: 2.8e-10 mm, and 170 mm.
    assert!(with_twist < 1e-8, "estimated: {with_twist} mm");
    assert!(without > 100.0, "assumed zero: {without} mm");
}

/// Without twist the estimate is zero to round-off and the shape is the untwisted one.
#[test]
fn an_untwisted_fiber_reads_no_twist() {
    let s = seven("auto");
    let frames = bragg_sim::simulate_spatial(
        &s,
        &SpatialProfile::helix(0.003, 0.01, 0.2),
        &ForwardOptions::default(),
    )
    .expect("simulated");
    let mut engine = Engine::new(bragg_compile::compile(&s));
    let f = engine.reconstruct(&frames.wavelengths_nm).expect("frame");
    for node in &f.nodes {
        assert!(
            node.twist_rate_rad_per_mm.abs() < 1e-9,
            "{}",
            node.twist_rate_rad_per_mm
        );
    }
    let mut zero = Engine::new(bragg_compile::compile(&seven("zero")));
    let g = zero.reconstruct(&frames.wavelengths_nm).expect("frame");
    let gap = f
        .centerline
        .iter()
        .zip(&g.centerline)
        .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs()))
        .fold(0.0, f64::max);
    assert!(gap < 1e-6, "{gap} mm");
}

/// Six helical outer cores and a temperature term: the twist column is a multiple of the
/// temperature column. `auto` assumes zero and says why; `estimate` is an error at the
/// node.
#[test]
fn a_layout_that_cannot_tell_twist_from_temperature_does_not_estimate_it() {
    let (s, warnings) = load(&six_outer("auto")).expect("valid");
    assert!(s.nodes().iter().all(|n| !n.estimates_twist()));
    assert_eq!(warnings.len(), 1, "{warnings:#?}");
    assert_eq!(warnings[0].path, "fibers[0]");
    assert!(
        warnings[0].message.contains("assumes it does not twist")
            && warnings[0].message.contains("rank-deficient"),
        "{}",
        warnings[0].message
    );
    let errors = load(&six_outer("estimate")).expect_err("invalid");
    assert_eq!(errors.len(), 20, "one per node: {errors:#?}");
    assert_eq!(errors[0].path, "nodes[0].lever_arms");
    assert!(errors[0].message.contains("cannot estimate the twist rate"));
}

/// `estimate` on a planar manipulator or a layout without helical cores is an error.
#[test]
fn estimate_needs_a_helical_layout_on_a_spatial_manipulator() {
    let planar = SEVEN
        .replace("  kind: spatial\n", "  kind: planar\n")
        .replace("  channel_direction_deg: 0.0\n", "")
        .replace("samples: 801 }", "samples: 801, twist: estimate }");
    let errors = load(&planar).expect_err("invalid");
    assert!(
        errors
            .iter()
            .any(|e| e.message.contains("the manipulator is planar")),
        "{errors:#?}"
    );
    let straight = include_str!("../sensors/mcf-4core-catheter.yaml")
        .replace("reconstruction: {", "reconstruction: { twist: estimate,");
    let errors = load(&straight).expect_err("invalid");
    assert!(
        errors
            .iter()
            .any(|e| e.message.contains("no helically wound core")),
        "{errors:#?}"
    );
}

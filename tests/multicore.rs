//! Multicore fibers (issue 9, item 3): a `multicore` element, its cores as rows, per-core
//! optics, and `reference_core` temperature compensation, checked against closed forms
//! written here from the geometry and the strain law, not from the model's code.

use bragg_engine::Engine;

const MCF: &str = include_str!("../sensors/mcf-4core-catheter.yaml");

fn load(yaml: &str) -> bragg_model::Sensor {
    match bragg_model::load(yaml.as_bytes()) {
        Ok(v) => {
            assert!(v.warnings.is_empty(), "{:#?}", v.warnings);
            v.sensor
        }
        Err(d) => panic!("does not load: {d:#?}"),
    }
}

const K: f64 = 0.78;
const R: f64 = 0.035;

/// The outer cores at 35 µm, 0°/120°/240° from +x toward +z, and the centre core; the
/// section is symmetric, so the neutral axis is the fiber centre.
fn core_position(k: usize) -> (f64, f64) {
    if k == 0 {
        (0.0, 0.0)
    } else {
        let a = (120.0 * (k - 1) as f64).to_radians();
        (R * a.cos(), R * a.sin())
    }
}

#[test]
fn rows_are_the_cores_and_the_map_reads_temperature_from_the_centre() {
    let s = load(MCF);
    assert_eq!(s.nodes().len(), 10);
    let ids: Vec<&str> = s.fibers().iter().map(|f| f.id()).collect();
    assert_eq!(ids, ["mcf.c0", "mcf.c1", "mcf.c2", "mcf.c3"]);
    let plan = bragg_compile::compile(&s);
    assert_eq!(
        plan.columns()[..4],
        ["mcf.c0.aa1", "mcf.c1.aa1", "mcf.c2.aa1", "mcf.c3.aa1"]
    );
    for node in s.nodes() {
        let a = node.matrix();
        for k in 0..4 {
            let (x, z) = core_position(k);
            // Row [−K·ℓz, K·ℓx, 1]; the reference core has no bending terms.
            let expected = if k == 0 {
                [0.0, 0.0, 1.0]
            } else {
                [-K * z, K * x, 1.0]
            };
            for c in 0..3 {
                assert!(
                    (a[(k, c)] - expected[c]).abs() < 1e-15,
                    "{} row {k}",
                    node.id()
                );
            }
        }
        // The solve map is a left inverse of A, and B3 depends on the centre core alone.
        let m = &node.system().pseudo_inverse;
        let identity = m * a;
        assert!((identity - bragg_model::math::DMat::identity(3, 3)).norm() < 1e-12);
        for k in 1..4 {
            assert!(m[(2, k)].abs() < 1e-15, "B3 reads only the reference core");
        }
        assert!((m[(2, 0)] - 1.0).abs() < 1e-15);
    }
}

/// Three cores at radius r, 120° apart: the bending unknowns have σ = σ_Λ/(K·r·√(3/2)),
/// so the curvature vector spreads by √2 of that; the temperature comes from the centre
/// core alone: σ_T = σ_Λ/K_T. With `common_mode` the same rows are solved together: the
/// temperature term is then the mean of four rows (the outer rows' bending parts sum to
/// zero), σ_T = σ_Λ/(2·K_T), and the bending spread is unchanged.
#[test]
fn noise_gains_are_the_closed_forms() {
    for (yaml, temperature_share) in [
        (MCF.to_owned(), 1.0),
        (
            MCF.replace(
                "temperature_compensation: reference_core",
                "temperature_compensation: common_mode",
            ),
            0.5,
        ),
    ] {
        let s = load(&yaml);
        let kt = s.optics().temperature_coefficient_per_k;
        for node in s.nodes() {
            let lambda = node.cores()[0].reference_wavelength_nm(); // one λ₀ per node here
            let sigma = 1e-3 / lambda;
            let bending = sigma / (K * R * 1.5_f64.sqrt()) * 2.0_f64.sqrt();
            let g = node.noise();
            assert!(
                (g.curvature_per_mm_per_pm / bending - 1.0).abs() < 1e-12,
                "{g:?}"
            );
            let t = g.temperature_k_per_pm.expect("a temperature term");
            assert!(
                (t / (temperature_share * sigma / kt) - 1.0).abs() < 1e-12,
                "{t}"
            );
        }
    }
}

/// Per-core optics: the centre core in another glass (K_T = 8e-6 1/K). A heated straight
/// catheter, ΔT = 20 K, makes λ = λ₀·(1 + K_T,core·ΔT) in every core (computed here): the
/// reconstruction reads no curvature and 20 K at every node.
#[test]
fn a_per_core_temperature_coefficient_is_used() {
    let yaml = MCF.replace(
        "temperature_reference: true   # on the neutral axis: sees temperature only",
        "temperature_reference: true\n        optics: { temperature_coefficient_per_k: 8.0e-6 }",
    );
    let s = load(&yaml);
    let mut engine = Engine::new(bragg_compile::compile(&s));
    let kt = s.optics().temperature_coefficient_per_k;
    let frame: Vec<f64> = s
        .nodes()
        .iter()
        .flat_map(|n| n.cores().iter())
        .map(|c| {
            let k_t = if s.fibers()[c.fiber()].id() == "mcf.c0" {
                8.0e-6
            } else {
                kt
            };
            c.reference_wavelength_nm() * (1.0 + k_t * 20.0)
        })
        .collect();
    let f = engine.reconstruct(&frame).expect("frame");
    for n in &f.nodes {
        assert!(n.curvature_per_mm < 1e-12, "{n:?}");
        // B3 = K_T·ΔT with the global K_T (the centre row's weight is 8e-6/K_T).
        assert!((n.temperature_term / kt - 20.0).abs() < 1e-9, "{n:?}");
    }
    assert!(f.tip[0].abs() < 1e-9 && (f.tip[1] - 200.0).abs() < 1e-9);
}

/// A constant bend κ toward ψ in the section frame, written from the geometry: each outer
/// core's strain is κ·(ℓx cos ψ − ℓz sin ψ) (docs/reference-model.md, "Units and frames"),
/// the centre core none; plus 15 K. The reconstruction is the circle of radius 1/κ.
#[test]
fn a_heated_constant_bend_in_any_direction_is_the_circle() {
    let s = load(MCF);
    let mut engine = Engine::new(bragg_compile::compile(&s));
    let kt = s.optics().temperature_coefficient_per_k;
    for (kappa, psi_deg) in [(0.01, 30.0_f64), (0.005, -135.0), (0.02, 90.0)] {
        let psi = psi_deg.to_radians();
        let frame: Vec<f64> = s
            .nodes()
            .iter()
            .flat_map(|n| n.cores().iter())
            .map(|c| {
                let k = s.fibers()[c.fiber()].id()[5..]
                    .parse::<usize>()
                    .expect("core index");
                let (x, z) = core_position(k);
                let strain = kappa * (x * psi.cos() - z * psi.sin());
                c.reference_wavelength_nm() * (1.0 + K * strain + kt * 15.0)
            })
            .collect();
        let f = engine.reconstruct(&frame).expect("frame");
        let n = f.centerline.len();
        for (i, p) in f.centerline.iter().enumerate() {
            let arc = 200.0 * i as f64 / (n - 1) as f64;
            let lateral = (1.0 - (kappa * arc).cos()) / kappa;
            let expected = [
                lateral * psi.cos(),
                (kappa * arc).sin() / kappa,
                lateral * psi.sin(),
            ];
            for c in 0..3 {
                assert!(
                    (p[c] - expected[c]).abs() < 1e-8,
                    "ψ {psi_deg}: {p:?} vs {expected:?}"
                );
            }
        }
        for node in &f.nodes {
            assert!((node.temperature_term / kt - 15.0).abs() < 1e-9);
        }
    }
}

/// The grating-averaged lever arm of a helical core, sinc(ωℓ/2) times the radius vector at
/// the grating centre, against a brute-force mean of the position over the window.
#[test]
fn helical_mean_lever_arm_is_the_sinc_closed_form() {
    // It estimates twist (tests/twist.rs), so it loads without the twist warning.
    let s = load(include_str!("../sensors/mcf-7core-helical.yaml"));
    let core = s.nodes()[3].cores()[2].clone(); // mcf.c2 at node aa4
    let h = core.helix().expect("a helical core");
    assert!((h.rate_rad_per_mm - std::f64::consts::TAU / 15.0).abs() < 1e-15);
    let (s_j, length) = (s.nodes()[3].arc_position_mm(), core.grating_length_mm());
    let n = 200_000;
    let mut mean = bragg_model::math::Vec2::zeros();
    for i in 0..n {
        let u = s_j - length / 2.0 + length * (i as f64 + 0.5) / n as f64;
        mean += h.position(u) / n as f64;
    }
    assert!(
        (core.lever_arm() - mean).norm() < 1e-12,
        "{:?} vs {mean:?}",
        core.lever_arm()
    );
    // 120° of helix under a 5 mm grating: |mean| = 0.035·sin(60°)/(π/3).
    let expected = 0.035 * (60.0_f64.to_radians().sin() / (std::f64::consts::PI / 3.0));
    assert!((core.lever_arm().norm() - expected).abs() < 1e-12);
}

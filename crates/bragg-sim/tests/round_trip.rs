//! The forward model against closed forms, and simulate → reconstruct round trips through
//! the engine (a dev-dependency only: the library itself never sees it).
//!
//! Expected values are derived here by hand from the reference model, not from either
//! implementation's output.

use std::f64::consts::FRAC_PI_2;

use bragg_engine::Engine;
use bragg_model::Sensor;
use bragg_sim::{ForwardOptions, Profile, Temperature, family, frame_metrics, metrics, simulate};

fn sensor_text(name: &str) -> String {
    let path = format!("{}/../../sensors/{name}.yaml", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn load(text: &str) -> Sensor {
    match bragg_model::load(text.as_bytes()) {
        Ok(v) => v.sensor,
        Err(d) => panic!("invalid sensor: {d:?}"),
    }
}

/// The design sensor with a 2×2 node matrix: two cores, no temperature column.
fn design_2x2() -> String {
    let text = sensor_text("reference-cdm-design");
    let replaced = text.replace(
        "temperature_compensation: common_mode",
        "temperature_compensation: none",
    );
    assert_ne!(text, replaced);
    replaced
}

fn engine(sensor: &Sensor) -> Engine {
    Engine::new(bragg_compile::compile(sensor))
}

/// Largest pointwise distance between two centrelines on the same grid.
fn max_pointwise(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(p, q)| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max)
}

#[test]
fn constant_family_round_trip_is_exact_with_a_square_node_matrix() {
    let sensor = load(&design_2x2());
    let mut engine = engine(&sensor);
    let mut worst: f64 = 0.0;
    for profile in family("constant", 19, 35.0, 0).expect("constant") {
        let sim = simulate(&sensor, &profile, &ForwardOptions::default()).expect("simulates");
        let frame = engine
            .reconstruct(&sim.wavelengths_nm)
            .expect("reconstructs");
        worst = worst.max(max_pointwise(&sim.truth.centerline, &frame.centerline));
        for (truth, node) in sim.truth.nodes.iter().zip(&frame.nodes) {
            assert!((truth.cdm_arc_mm - node.cdm_arc_mm).abs() < 1e-11);
            assert!((truth.sensor_curvature_per_mm - node.curvature_vector[0]).abs() < 1e-13);
            assert!((truth.cdm_curvature_per_mm - node.cdm_curvature_vector[0]).abs() < 1e-13);
        }
        assert!((sim.truth.tip_angle_rad - frame.tip_angle_rad).abs() < 1e-12);
    }
    println!("design 2×2, constant family: largest point distance {worst:.3e} mm");
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn reference_two_by_three_matrix_has_the_known_tip_error() {
    // Reference model, "Minimum-norm projection": AA2 reads a perfect in-plane bend with a
    // relative curvature error ≈ −1.05·10⁻⁴ and a direction error ≈ +0.82°, moving the
    // noise-free tip by up to about 6·10⁻³ mm at −90°.
    let sensor = load(&sensor_text("reference-cdm"));
    let mut engine = engine(&sensor);
    let profiles = family("constant", 19, 35.0, 0).expect("constant");
    let mut tips = Vec::new();
    for profile in &profiles {
        let sim = simulate(&sensor, profile, &ForwardOptions::default()).expect("simulates");
        let frame = engine
            .reconstruct(&sim.wavelengths_nm)
            .expect("reconstructs");
        let m = frame_metrics(
            &sim.truth.centerline,
            sim.truth.tip,
            &frame.centerline,
            frame.tip,
        );
        tips.push(m.tip_mm);
        let aa2 = &frame.nodes[1];
        let k = sim.truth.nodes[1].sensor_curvature_per_mm;
        if k.abs() > 1e-3 {
            let relative = aa2.curvature_per_mm / k.abs() - 1.0;
            assert!(
                (relative + 1.05e-4).abs() < 0.01e-4,
                "AA2 relative error {relative:e}"
            );
            let ideal = if k > 0.0 { 0.0 } else { std::f64::consts::PI };
            let tilt = bragg_model::math::wrap_angle(aa2.direction_rad - ideal).to_degrees();
            assert!((tilt - 0.82).abs() < 0.005, "AA2 direction error {tilt}°");
        }
    }
    println!("reference 2×3, constant family tip errors (mm): {tips:?}");
    let at_minus_90 = tips[0];
    assert!((4.5e-3..7.5e-3).contains(&at_minus_90), "{at_minus_90}");
    assert!(tips.iter().all(|&t| t <= at_minus_90 + 1e-12));
    assert!(tips[9] < 1e-12, "straight: {}", tips[9]);
}

#[test]
fn node_placement_matches_the_closed_form_for_constant_curvature() {
    // ∫_{s'}^{L} (1 − dκ) du = (L − s')(1 − dκ) = s_j  ⇒  s'_j = L − s_j/(1 − dκ), and the
    // sensor's curvature k = κ/(1 − dκ).
    let sensor = load(&sensor_text("reference-cdm"));
    let (l, d) = (35.0, 2.45);
    for kappa in [-FRAC_PI_2 / l, -0.01, 0.0, 0.02, FRAC_PI_2 / l] {
        let sim = simulate(
            &sensor,
            &Profile::Constant(kappa),
            &ForwardOptions::default(),
        )
        .expect("simulates");
        for node in &sim.truth.nodes {
            let want = l - node.sensor_arc_mm / (1.0 - d * kappa);
            assert!(
                (node.cdm_arc_mm - want).abs() < 1e-12,
                "{} vs {want}",
                node.cdm_arc_mm
            );
            assert_eq!(node.cdm_curvature_per_mm, kappa);
            let k = kappa / (1.0 - d * kappa);
            assert!((node.sensor_curvature_per_mm - k).abs() < 1e-15);
        }
    }
}

#[test]
fn node_placement_matches_the_closed_form_for_linear_curvature() {
    // κ = a + b·u: ∫_{s'}^{L} (1 − dκ) = (L − s')(1 − da) − db(L² − s'²)/2 = s_j, a
    // quadratic in s': (db/2)s'² − (1 − da)s' + (L(1 − da) − dbL²/2 − s_j) = 0.
    let sensor = load(&sensor_text("reference-cdm"));
    let (l, d) = (35.0, 2.45);
    let (a, b) = (0.08, -0.08 / l);
    let profile = Profile::Linear {
        base_per_mm: a,
        slope_per_mm2: b,
    };
    let sim = simulate(&sensor, &profile, &ForwardOptions::default()).expect("simulates");
    for node in &sim.truth.nodes {
        let (qa, qb) = (d * b / 2.0, -(1.0 - d * a));
        let qc = l * (1.0 - d * a) - d * b * l * l / 2.0 - node.sensor_arc_mm;
        let disc = (qb * qb - 4.0 * qa * qc).sqrt();
        // The root on the manipulator, [0, L].
        let roots = [(-qb - disc) / (2.0 * qa), (-qb + disc) / (2.0 * qa)];
        let want = roots
            .into_iter()
            .find(|r| (0.0..=l).contains(r))
            .expect("a root on the manipulator");
        assert!(
            (node.cdm_arc_mm - want).abs() < 1e-11,
            "{} vs {want}",
            node.cdm_arc_mm
        );
        assert!((node.cdm_curvature_per_mm - (a + b * want)).abs() < 1e-14);
    }
}

#[test]
fn bonded_mount_places_nodes_at_l_minus_s() {
    let text = sensor_text("reference-cdm").replace("mount: tip_fixed_sliding", "mount: bonded");
    let sensor = load(&text);
    let sim = simulate(
        &sensor,
        &Profile::Constant(0.03),
        &ForwardOptions::default(),
    )
    .expect("simulates");
    for node in &sim.truth.nodes {
        assert_eq!(node.cdm_arc_mm, 35.0 - node.sensor_arc_mm);
    }
}

#[test]
fn grating_average_against_a_closed_form_mean() {
    // Bonded mount, linear κ(s') = a + b s', so along a grating κ runs linearly in s and
    // the strain is proportional to g(κ) = κ/(1 − dκ) (one sign: one gain). Its mean over
    // the grating is (G(κ_hi) − G(κ_lo))/(κ_hi − κ_lo) with G(v) = −v/d − ln(1 − dv)/d².
    let text =
        sensor_text("reference-cdm-design").replace("mount: tip_fixed_sliding", "mount: bonded");
    let sensor = load(&text);
    let (l, d) = (35.0, 2.45);
    let (a, b) = (0.01, 0.06 / l);
    let profile = Profile::Linear {
        base_per_mm: a,
        slope_per_mm2: b,
    };
    let point = simulate(&sensor, &profile, &ForwardOptions::default()).expect("point");
    let averaged = simulate(
        &sensor,
        &profile,
        &ForwardOptions {
            grating_average: true,
            ..ForwardOptions::default()
        },
    )
    .expect("averaged");
    let big_g = |v: f64| -v / d - (1.0 - d * v).ln() / (d * d);
    let mut c = 0;
    for node in sensor.nodes() {
        for core in node.cores() {
            let s = node.arc_position_mm();
            let half = 0.5 * core.grating_length_mm();
            let (k_lo, k_hi) = (a + b * (l - s - half), a + b * (l - s + half));
            let mean_g = (big_g(k_hi) - big_g(k_lo)) / (k_hi - k_lo);
            let g_centre = {
                let k = a + b * (l - s);
                k / (1.0 - d * k)
            };
            // Wavelength shifts scale with g: Δλ_avg/Δλ_point = mean g / g(centre).
            let l0 = core.reference_wavelength_nm();
            let ratio = (averaged.wavelengths_nm[c] - l0) / (point.wavelengths_nm[c] - l0);
            assert!(
                (ratio - mean_g / g_centre).abs() < 1e-11,
                "{ratio} vs {}",
                mean_g / g_centre
            );
            assert!(ratio > 1.0); // g is convex for κ > 0
            c += 1;
        }
    }
    // A constant curvature averages to its point value.
    let constant = Profile::Constant(0.02);
    let p = simulate(&sensor, &constant, &ForwardOptions::default()).expect("p");
    let q = simulate(
        &sensor,
        &constant,
        &ForwardOptions {
            grating_average: true,
            ..ForwardOptions::default()
        },
    )
    .expect("q");
    for (x, y) in p.wavelengths_nm.iter().zip(&q.wavelengths_nm) {
        assert!((x - y).abs() < 1e-10);
    }
}

#[test]
fn gains_and_twist_round_trip_when_truth_and_model_agree() {
    // Friction gains and a twist offset in both sensors: the forward model inverts
    // reference-model steps 3–7 exactly, so the 2×2 engine recovers every node's sensor
    // curvature (its placement on the manipulator then follows the engine's spline, which
    // an S-curve does not match exactly).
    let text = design_2x2().replace(
        "friction: { kind: none }\n      twist_offset_deg: 0.0",
        "friction: { kind: per_sign, positive: 1.05, negative: 0.8 }\n      twist_offset_deg: 7.0",
    );
    let sensor = load(&text);
    assert!((sensor.nodes()[1].twist_offset_rad() - 7f64.to_radians()).abs() < 1e-15);
    let mut engine = engine(&sensor);
    for profile in family("s-curve", 5, 35.0, 0).expect("s-curve") {
        let sim = simulate(&sensor, &profile, &ForwardOptions::default()).expect("simulates");
        let frame = engine
            .reconstruct(&sim.wavelengths_nm)
            .expect("reconstructs");
        for (truth, node) in sim.truth.nodes.iter().zip(&frame.nodes) {
            assert!((truth.sensor_curvature_per_mm - node.curvature_vector[0]).abs() < 1e-13);
            assert!(node.curvature_vector[1].abs() < 1e-13);
        }
    }
    // A truth twist the model does not know tilts the reading out of the plane by it.
    let truth = load(&design_2x2().replace("twist_offset_deg: 0.0", "twist_offset_deg: 5.0"));
    let model = load(&design_2x2());
    let mut engine = Engine::new(bragg_compile::compile(&model));
    let sim = simulate(&truth, &Profile::Constant(0.03), &ForwardOptions::default()).expect("sim");
    let frame = engine
        .reconstruct(&sim.wavelengths_nm)
        .expect("reconstructs");
    for node in &frame.nodes {
        assert!((node.direction_rad - 5f64.to_radians()).abs() < 1e-12);
    }
}

#[test]
fn three_cores_separate_temperature_exactly() {
    let sensor = load(&sensor_text("three-fiber-120"));
    let mut engine = engine(&sensor);
    let kt = sensor.optics().temperature_coefficient_per_k;
    let options = ForwardOptions {
        temperature: Temperature::PerNode(vec![10.0, -5.0, 2.0]),
        ..ForwardOptions::default()
    };
    for profile in family("linear", 5, 35.0, 0).expect("linear") {
        let sim = simulate(&sensor, &profile, &options).expect("simulates");
        let frame = engine
            .reconstruct(&sim.wavelengths_nm)
            .expect("reconstructs");
        for (node, dt) in frame.nodes.iter().zip([10.0, -5.0, 2.0]) {
            assert!((node.temperature_term - kt * dt).abs() < 1e-15);
        }
        for (truth, node) in sim.truth.nodes.iter().zip(&frame.nodes) {
            assert!((truth.sensor_curvature_per_mm - node.curvature_vector[0]).abs() < 1e-12);
        }
    }
}

#[test]
fn spatial_manipulator_bends_in_the_channel_plane() {
    let text = sensor_text("three-fiber-120").replace(
        "  kind: planar\n",
        "  kind: spatial\n  channel_direction_deg: 30.0\n",
    );
    let sensor = load(&text);
    let mut engine = engine(&sensor);
    for profile in family("constant", 5, 35.0, 0).expect("constant") {
        let sim = simulate(&sensor, &profile, &ForwardOptions::default()).expect("simulates");
        let frame = engine
            .reconstruct(&sim.wavelengths_nm)
            .expect("reconstructs");
        let worst = max_pointwise(&sim.truth.centerline, &frame.centerline);
        assert!(worst < 1e-6, "{worst}");
        // The tip lies in the plane through y and the 30° direction.
        let [x, _, z] = sim.truth.tip;
        assert!((z - x * 30f64.to_radians().tan()).abs() < 1e-12);
    }
}

#[test]
fn rod_profile_quadrature_matches_the_rod_integration() {
    // Two independent integrations of the same equilibrium: the rod's own Runge–Kutta
    // state and the nested Gauss–Legendre centreline of its curvature.
    for name in ["contact-proximal", "contact-middle", "contact-distal"] {
        for profile in family(name, 7, 35.0, 0).expect(name) {
            let Profile::Rod(rod) = &profile else {
                panic!("{name}: not a rod")
            };
            let curve = profile.centerline(35.0, 351);
            for (s, p) in curve.arc.iter().zip(&curve.points) {
                let [_, x, y] = rod.state(*s);
                assert!(
                    (p[0] - x).abs() < 1e-11 && (p[1] - y).abs() < 1e-11,
                    "{name} at {s}"
                );
            }
            if rod.in_contact() {
                let at = rod.contact_arc_mm();
                let i = (at / 0.1).round() as usize;
                assert!(
                    curve.points[i][0].abs() < 1e-11,
                    "{name}: x(s_c) = {}",
                    curve.points[i][0]
                );
            }
        }
    }
}

#[test]
fn contact_sweep_converges_everywhere() {
    // The contact families depend only on M·L/EI ∈ [−π/2, π/2] and s_c/L: a fine sweep of
    // each covers every frame any length or step count can ask for, up to interpolation.
    for name in ["contact-proximal", "contact-middle", "contact-distal"] {
        let frames = family(name, 181, 35.0, 0).expect(name);
        assert_eq!(frames.len(), 181);
    }
}

#[test]
fn metrics_of_a_reconstruction_with_a_coarser_grid() {
    // Reconstruct a straight sensor on 11 samples; the truth on 351 lies on its segments.
    let mut sensor = load(&design_2x2());
    let sim = simulate(&sensor, &Profile::Constant(0.0), &ForwardOptions::default()).expect("sim");
    sensor = sensor.with_samples(bragg_model::Samples::new(11).expect("a valid sample count"));
    let mut engine = engine(&sensor);
    let frame = engine
        .reconstruct(&sim.wavelengths_nm)
        .expect("reconstructs");
    let m = metrics::frame_metrics(
        &sim.truth.centerline,
        sim.truth.tip,
        &frame.centerline,
        frame.tip,
    );
    assert_eq!(m.points, 351);
    assert!(m.shape_max_mm < 1e-12 && m.tip_mm < 1e-12);
}

#[test]
fn grating_average_on_the_sliding_mount_against_a_brute_force_mean() {
    // Sliding mount, κ = a + b·u: a sensor point at arc s sits where
    // (L − u)(1 − da) − db(L² − u²)/2 = s (a quadratic in u); the strain is proportional
    // to k = κ/(1 − dκ). A 20 000-point midpoint rule over the grating gives the mean.
    let sensor = load(&sensor_text("reference-cdm-design"));
    let (l, d) = (35.0, 2.45);
    let (a, b) = (0.005, 0.05 / l);
    let profile = Profile::Linear {
        base_per_mm: a,
        slope_per_mm2: b,
    };
    let placed = |s: f64| {
        let (qa, qb) = (d * b / 2.0, -(1.0 - d * a));
        let qc = l * (1.0 - d * a) - d * b * l * l / 2.0 - s;
        let disc = (qb * qb - 4.0 * qa * qc).sqrt();
        [(-qb - disc) / (2.0 * qa), (-qb + disc) / (2.0 * qa)]
            .into_iter()
            .find(|r| (0.0..=l).contains(r))
            .expect("on the manipulator")
    };
    let k_at = |s: f64| {
        let kappa = a + b * placed(s);
        kappa / (1.0 - d * kappa)
    };
    let point = simulate(&sensor, &profile, &ForwardOptions::default()).expect("point");
    let averaged = simulate(
        &sensor,
        &profile,
        &ForwardOptions {
            grating_average: true,
            ..ForwardOptions::default()
        },
    )
    .expect("averaged");
    let mut c = 0;
    for node in sensor.nodes() {
        let s = node.arc_position_mm();
        for core in node.cores() {
            let half = 0.5 * core.grating_length_mm();
            let n = 20_000;
            let mean = (0..n)
                .map(|i| k_at(s - half + (i as f64 + 0.5) * 2.0 * half / n as f64))
                .sum::<f64>()
                / n as f64;
            let l0 = core.reference_wavelength_nm();
            let ratio = (averaged.wavelengths_nm[c] - l0) / (point.wavelengths_nm[c] - l0);
            // Midpoint rule error ~ h²/24·k'' ≈ 1e-12 relative here.
            assert!(
                (ratio - mean / k_at(s)).abs() < 1e-9,
                "{ratio} vs {}",
                mean / k_at(s)
            );
            c += 1;
        }
    }
}

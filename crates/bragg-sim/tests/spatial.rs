//! The spatial forward model against closed forms and hand integrals.
//!
//! Every expected value is derived here from the geometry (helix and circle closed forms,
//! the offset-curve metric integrated by hand, the strain law with the lever arms of the
//! symmetric three-fiber section), never from the crate's own output.

use std::f64::consts::{FRAC_PI_2, PI};

use bragg_model::Sensor;
use bragg_sim::{
    ForwardOptions, Profile, SpatialProfile, Temperature, family, simulate, simulate_spatial,
};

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

/// The three-fiber sensor on a spatial manipulator with the channel at `channel_deg`.
fn spatial(channel_deg: f64, bonded: bool) -> Sensor {
    let mut text = sensor_text("three-fiber-120").replace(
        "  kind: planar\n",
        &format!("  kind: spatial\n  channel_direction_deg: {channel_deg}\n"),
    );
    if bonded {
        text = text.replace("mount: tip_fixed_sliding", "mount: bonded");
    }
    load(&text)
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The helix with Bishop curvature vector κ(cos(τs + ψ₀), sin(τs + ψ₀)) from the base
/// frame T = +y, N₁ = +x, N₂ = +z, in closed form.
///
/// Its Frenet normal is N = cos θ N₁ + sin θ N₂ (θ = τs + ψ₀) with curvature κ, and
/// N' = −κT + τ(−sin θ N₁ + cos θ N₂). The base frame (y, x, z) is left-handed
/// (y × x = −z), so B = T × N = −(−sin θ N₁ + cos θ N₂) and the Frenet torsion is −τ.
/// The canonical helix h(s) = (a cos ωs, a sin ωs, bωs), a = κ/(κ² + τ²),
/// b = −τ/(κ² + τ²), ω = √(κ² + τ²), has curvature aω² = κ and torsion bω² = −τ, and the
/// Frenet frame T_h = (0, aω, bω), N_h = (−1, 0, 0), B_h = (0, −bω, aω) at s = 0. The
/// rotation Q = [T₀ N₀ B₀]·[T_h N_h B_h]ᵀ with T₀ = (0, 1, 0),
/// N₀ = (cos ψ₀, 0, sin ψ₀), B₀ = T₀ × N₀ = (sin ψ₀, 0, −cos ψ₀) carries it onto ours:
/// p(s) = Q·(h(s) − h(0)).
fn helix_closed_form(kappa: f64, tau: f64, psi0: f64, s: f64) -> [f64; 3] {
    let w2 = kappa * kappa + tau * tau;
    let (a, b, w) = (kappa / w2, -tau / w2, w2.sqrt());
    let h = [a * (w * s).cos() - a, a * (w * s).sin(), b * w * s];
    let th = [0.0, a * w, b * w];
    let nh = [-1.0, 0.0, 0.0];
    let bh = [0.0, -b * w, a * w];
    let (sp, cp) = psi0.sin_cos();
    let t0 = [0.0, 1.0, 0.0];
    let n0 = [cp, 0.0, sp];
    let b0 = [sp, 0.0, -cp];
    // Coordinates of h in the canonical Frenet frame, then in ours.
    let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let (ct, cn, cb) = (dot(h, th), dot(h, nh), dot(h, bh));
    [0, 1, 2].map(|i| ct * t0[i] + cn * n0[i] + cb * b0[i])
}

#[test]
fn helix_centreline_is_the_closed_form_helix() {
    let l = 35.0;
    for (kappa, tau, psi0) in [
        (FRAC_PI_2 / l, 2.0 * PI / l, 0.0),
        (0.06, 0.3, 0.7),
        (0.03, -0.1, -2.0),
        (0.08, 0.0, 1.2),
    ] {
        let profile = SpatialProfile::helix(kappa, tau, psi0);
        let curve = profile.centerline(l, 351);
        let mut worst: f64 = 0.0;
        for (&s, &p) in curve.arc.iter().zip(&curve.points) {
            worst = worst.max(distance(p, helix_closed_form(kappa, tau, psi0, s)));
        }
        println!("helix κ {kappa} τ {tau}: largest distance {worst:.2e} mm");
        assert!(worst < 1e-12, "κ {kappa} τ {tau}: {worst:e}");
        // Radius and pitch: the distance from the axis is κ/(κ² + τ²) everywhere, and
        // one turn advances 2π|τ|/(κ² + τ²) along it (checked on the closed form's axis).
        let w2 = kappa * kappa + tau * tau;
        let radius = kappa / w2;
        if tau != 0.0 {
            // The axis direction is the Darboux vector ∝ τT + κB at s = 0 (unit), through
            // the centre p(0) + radius·N₀.
            let (sp, cp) = psi0.sin_cos();
            let (t0, b0) = ([0.0, 1.0, 0.0], [sp, 0.0, -cp]);
            let tf = -tau; // Frenet torsion
            let norm = w2.sqrt();
            let axis = [0, 1, 2].map(|i| (tf * t0[i] + kappa * b0[i]) / norm);
            let centre = [radius * cp, 0.0, radius * sp];
            for (&s, &p) in curve.arc.iter().zip(&curve.points).step_by(25) {
                let rel = [p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]];
                let along = rel[0] * axis[0] + rel[1] * axis[1] + rel[2] * axis[2];
                let off = distance(rel, axis.map(|a| a * along));
                assert!(
                    (off - radius).abs() < 1e-11,
                    "radius at {s}: {off} vs {radius}"
                );
                // Advance along the axis: |τ|/(κ²+τ²)·ω·s … = pitch/(2π)·(ωs).
                let pitch = 2.0 * PI * tau.abs() / w2;
                let want = pitch / (2.0 * PI) * norm * s;
                assert!((along.abs() - want).abs() < 1e-11, "pitch at {s}");
            }
        }
    }
}

#[test]
fn collocation_converges_at_sixth_order() {
    // Error against the closed form with the step halved: order 6 divides it by ≈ 64
    // until round-off.
    let l = 35.0;
    let (kappa, tau, psi0) = (0.09, 0.35, 0.3);
    let profile = SpatialProfile::helix(kappa, tau, psi0);
    let error = |step: f64| {
        let curve = profile.centerline_with_step(l, 8, step);
        curve
            .arc
            .iter()
            .zip(&curve.points)
            .map(|(&s, &p)| distance(p, helix_closed_form(kappa, tau, psi0, s)))
            .fold(0.0, f64::max)
    };
    let errors: Vec<f64> = [5.0, 2.5, 1.25, 0.625, bragg_sim::spatial::STEP_MM]
        .into_iter()
        .map(error)
        .collect();
    println!("collocation errors (mm) at 5, 2.5, 1.25, 0.625 mm and the default step: {errors:?}");
    for pair in errors[..4].windows(2) {
        let ratio = pair[0] / pair[1];
        assert!((40.0..90.0).contains(&ratio), "ratio {ratio}: {errors:?}");
    }
    assert!(errors[4] < 1e-12, "{errors:?}");
}

#[test]
fn constant_curvature_in_any_direction_is_the_circle() {
    let l = 35.0;
    for (kappa, psi_deg) in [
        (0.03, 90.0_f64),
        (0.02, 30.0),
        (0.04, -135.0),
        (0.045, 180.0),
    ] {
        let psi = psi_deg.to_radians();
        let curve = SpatialProfile::constant(kappa, psi).centerline(l, 351);
        for (&s, &p) in curve.arc.iter().zip(&curve.points) {
            let lateral = (1.0 - (kappa * s).cos()) / kappa;
            let want = [
                lateral * psi.cos(),
                (kappa * s).sin() / kappa,
                lateral * psi.sin(),
            ];
            assert!(distance(p, want) < 1e-12, "ψ {psi_deg}: {p:?} vs {want:?}");
        }
        assert!((curve.tip_angle() - kappa * l).abs() < 1e-13);
        let t = curve.tip_tangent();
        let (sk, ck) = (kappa * l).sin_cos();
        assert!(distance(t, [sk * psi.cos(), ck, sk * psi.sin()]) < 1e-14);
    }
}

#[test]
fn fixed_direction_profiles_equal_the_planar_profile_frames() {
    // A planar profile bent toward the channel direction, given as a spatial profile, must
    // reproduce the planar path's frame: wavelengths, node truth, centreline (two
    // integrators: nested Gauss–Legendre in the plane, collocation in space) and |θ(L)|.
    let options = [
        ForwardOptions::default(),
        ForwardOptions {
            grating_average: true,
            temperature: Temperature::PerNode(vec![3.0, -1.0, 0.5]),
            ..ForwardOptions::default()
        },
    ];
    let profiles: Vec<(&str, Profile)> = [
        "constant",
        "linear",
        "s-curve",
        "obstacle-middle",
        "contact-distal",
    ]
    .into_iter()
    .flat_map(|name| {
        family(name, 3, 35.0, 0)
            .expect(name)
            .into_iter()
            .map(move |p| (name, p))
    })
    .collect();
    for (bonded, channel, options) in [
        (false, 30.0, &options[..]),
        (true, -120.0, &options[..1]),
        (false, 0.0, &options[..1]),
    ] {
        let sensor = spatial(channel, bonded);
        let phi_c = f64::to_radians(channel);
        for (name, profile) in &profiles {
            let as_spatial = SpatialProfile::Directed {
                profile: profile.clone(),
                direction_rad: phi_c,
            };
            for option in options {
                let a = simulate(&sensor, profile, option).expect("planar");
                let b = simulate_spatial(&sensor, &as_spatial, option).expect("spatial");
                for (x, y) in a.wavelengths_nm.iter().zip(&b.wavelengths_nm) {
                    assert!((x - y).abs() < 1e-11, "{name}: {x} vs {y}");
                }
                for (p, q) in a.truth.centerline.iter().zip(&b.truth.centerline) {
                    assert!(distance(*p, *q) < 1e-11, "{name}: {p:?} vs {q:?}");
                }
                assert!(distance(a.truth.tip_tangent, b.truth.tip_tangent) < 1e-13);
                assert!((a.truth.tip_angle_rad.abs() - b.truth.tip_angle_rad).abs() < 1e-12);
                for (m, n) in a.truth.nodes.iter().zip(&b.truth.nodes) {
                    assert!((m.cdm_arc_mm - n.cdm_arc_mm).abs() < 1e-11);
                    assert!(
                        (m.sensor_curvature_per_mm.abs() - n.sensor_curvature_per_mm).abs() < 1e-14
                    );
                    let (u, v) = (m.sensor_curvature_vector, n.sensor_curvature_vector);
                    for c in 0..2 {
                        assert!((u[c] - v[c]).abs() < 1e-14, "{u:?} {v:?}");
                    }
                    assert_eq!(m.temperature_k, n.temperature_k);
                }
            }
        }
    }
}

/// The design lever arms of the symmetric three-fiber section: by symmetry the
/// modulus-weighted centroid is the tube centre, so each core's lever arm is its centre.
fn three_fiber_lever_arms() -> [(f64, f64); 3] {
    let (r, c, s) = (0.1, 0.5, 3f64.sqrt() / 2.0);
    [(r, 0.0), (-r * c, r * s), (-r * c, -r * s)]
}

#[test]
fn core_strain_for_a_known_bend_direction() {
    // Constant κ toward ψ, channel at φ_c, bonded: k = κ/(1 − dκ cos(ψ − φ_c)) in the
    // direction ψ; with gains C_p/C_n and twist φ_t, κ' = k/C(ψ) and
    // ε = κ'(ℓx cos(ψ + φ_t) − ℓz sin(ψ + φ_t)); Δλ = λ₀·K_ε·ε.
    let text = sensor_text("three-fiber-120")
        .replace(
            "  kind: planar\n",
            "  kind: spatial\n  channel_direction_deg: 40.0\n",
        )
        .replace("mount: tip_fixed_sliding", "mount: bonded")
        .replace(
            "friction: { kind: none }, twist_offset_deg: 0.0",
            "friction: { kind: per_sign, positive: 1.1, negative: 0.9 }, twist_offset_deg: 6.0",
        );
    let sensor = load(&text);
    let arms = three_fiber_lever_arms();
    for node in sensor.nodes() {
        for (core, (x, z)) in node.cores().iter().zip(arms) {
            assert!(
                (core.lever_arm().x - x).abs() < 1e-15 && (core.lever_arm().y - z).abs() < 1e-15
            );
        }
    }
    let d = 2.45;
    let k_eps = 0.78; // 1 − p_ε with p_ε = 0.22
    let (phi_c, twist) = (40f64.to_radians(), 6f64.to_radians());
    for (kappa, psi_deg) in [
        (0.03, 10.0_f64),
        (0.04, 135.0),
        (0.02, -100.0),
        (0.045, 220.0),
    ] {
        let psi = psi_deg.to_radians();
        let sim = simulate_spatial(
            &sensor,
            &SpatialProfile::constant(kappa, psi),
            &ForwardOptions::default(),
        )
        .expect("simulates");
        let k = kappa / (1.0 - d * kappa * (psi - phi_c).cos());
        let gain = if psi.cos() >= 0.0 { 1.1 } else { 0.9 };
        let raw = psi + twist;
        let mut c = 0;
        for (j, node) in sensor.nodes().iter().enumerate() {
            let truth = &sim.truth.nodes[j];
            assert!((truth.cdm_arc_mm - (35.0 - node.arc_position_mm())).abs() < 1e-14);
            assert!((truth.sensor_curvature_per_mm - k).abs() < 1e-15);
            let v = truth.sensor_curvature_vector;
            assert!((v[0] - k * psi.cos()).abs() < 1e-15 && (v[1] - k * psi.sin()).abs() < 1e-15);
            for (core, (x, z)) in node.cores().iter().zip(arms) {
                let strain = k / gain * (x * raw.cos() - z * raw.sin());
                let want = core.reference_wavelength_nm() * (1.0 + k_eps * strain);
                let got = sim.wavelengths_nm[c];
                assert!((got - want).abs() < 1e-11, "ψ {psi_deg}: {got} vs {want}");
                c += 1;
            }
        }
    }
}

/// s' of the sensor point at arc s on the sliding mount for the helix κ(cos(τu + ψ₀),
/// sin(τu + ψ₀)) with the channel at φ_c: ∫_{s'}^{L} (1 − dκ cos(τu + α)) du = s with
/// α = ψ₀ − φ_c, i.e. (L − s') − (dκ/τ)(sin(τL + α) − sin(τs' + α)) = s, decreasing in s';
/// solved by bisection.
fn helix_sliding_arc(l: f64, d: f64, kappa: f64, tau: f64, alpha: f64, s: f64) -> f64 {
    let f = |u: f64| {
        (l - u) - d * kappa / tau * ((tau * l + alpha).sin() - (tau * u + alpha).sin()) - s
    };
    let (mut lo, mut hi) = (0.0_f64, l);
    assert!(f(lo) > 0.0 && f(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn node_placement_against_hand_integrals() {
    let (l, d) = (35.0, 2.45);
    for (kappa, tau, psi0, channel) in [
        (0.045, 0.1, 0.3, 0.0_f64),
        (0.06, -0.2, 2.0, 75.0),
        (0.03, 0.4, -1.0, -150.0),
    ] {
        let profile = SpatialProfile::helix(kappa, tau, psi0);
        let phi_c = channel.to_radians();
        for bonded in [false, true] {
            let sensor = spatial(channel, bonded);
            let sim = simulate_spatial(&sensor, &profile, &ForwardOptions::default()).expect("sim");
            for node in &sim.truth.nodes {
                let s = node.sensor_arc_mm;
                let want = if bonded {
                    l - s
                } else {
                    helix_sliding_arc(l, d, kappa, tau, psi0 - phi_c, s)
                };
                assert!(
                    (node.cdm_arc_mm - want).abs() < 1e-11,
                    "bonded {bonded}: {} vs {want}",
                    node.cdm_arc_mm
                );
                // The curvature vector there and the sensor's, k = κ/(1 − dκ_along).
                let theta = tau * want + psi0;
                let along = kappa * (theta - phi_c).cos();
                let v = node.sensor_curvature_vector;
                let k = kappa / (1.0 - d * along);
                assert!(
                    (v[0] - k * theta.cos()).abs() < 1e-12
                        && (v[1] - k * theta.sin()).abs() < 1e-12
                );
                assert!((node.cdm_curvature_per_mm - kappa).abs() < 1e-15);
            }
        }
    }
    // Constant curvature toward ψ on the sliding mount: s'_j = L − s_j/(1 − dκ cos(ψ − φ_c)).
    let sensor = spatial(20.0, false);
    for psi_deg in [0.0_f64, 20.0, 110.0, 200.0] {
        let kappa = 0.04;
        let psi = psi_deg.to_radians();
        let sim = simulate_spatial(
            &sensor,
            &SpatialProfile::constant(kappa, psi),
            &ForwardOptions::default(),
        )
        .expect("sim");
        for node in &sim.truth.nodes {
            let want =
                l - node.sensor_arc_mm / (1.0 - d * kappa * (psi - 20f64.to_radians()).cos());
            assert!((node.cdm_arc_mm - want).abs() < 1e-12);
        }
    }
}

#[test]
fn grating_average_against_quadrature() {
    // The mean strain over each grating, computed here by composite Simpson (4000
    // intervals) of the closed-form strain of the helix at each sensor point: bonded
    // s' = L − s, sliding s' by bisection on the hand integral.
    let (l, d) = (35.0, 2.45);
    let (kappa, tau, psi0, channel) = (0.05, 0.15, 0.4, 25.0_f64);
    let phi_c = channel.to_radians();
    let profile = SpatialProfile::helix(kappa, tau, psi0);
    let arms = three_fiber_lever_arms();
    for bonded in [true, false] {
        let sensor = spatial(channel, bonded);
        let averaged = simulate_spatial(
            &sensor,
            &profile,
            &ForwardOptions {
                grating_average: true,
                ..ForwardOptions::default()
            },
        )
        .expect("averaged");
        let strain = |s: f64, (x, z): (f64, f64)| {
            let u = if bonded {
                l - s
            } else {
                helix_sliding_arc(l, d, kappa, tau, psi0 - phi_c, s)
            };
            let theta = tau * u + psi0;
            let k = kappa / (1.0 - d * kappa * (theta - phi_c).cos());
            k * (x * theta.cos() - z * theta.sin())
        };
        let mut c = 0;
        for node in sensor.nodes() {
            let s = node.arc_position_mm();
            for (core, arm) in node.cores().iter().zip(arms) {
                let (lo, hi) = (
                    s - 0.5 * core.grating_length_mm(),
                    s + 0.5 * core.grating_length_mm(),
                );
                let n = 4000;
                let h = (hi - lo) / n as f64;
                let mut sum = strain(lo, arm) + strain(hi, arm);
                for i in 1..n {
                    sum += if i % 2 == 1 { 4.0 } else { 2.0 } * strain(lo + i as f64 * h, arm);
                }
                let mean = sum * h / 3.0 / (hi - lo);
                let want = core.reference_wavelength_nm() * (1.0 + 0.78 * mean);
                let got = averaged.wavelengths_nm[c];
                assert!(
                    (got - want).abs() < 1e-10,
                    "bonded {bonded}: {got} vs {want}"
                );
                c += 1;
            }
        }
    }
}

#[test]
fn temperature_gradient_along_the_sensor() {
    // ΔT_j = tip + (base − tip)·s_j/L at s_j = 5, 15, 25 mm of L = 35 mm.
    let sensor = spatial(0.0, false);
    let sim = simulate_spatial(
        &sensor,
        &SpatialProfile::constant(0.0, 0.0),
        &ForwardOptions {
            temperature: Temperature::Gradient {
                tip_k: 7.0,
                base_k: 0.0,
            },
            ..ForwardOptions::default()
        },
    )
    .expect("sim");
    let want = [6.0, 4.0, 2.0];
    let kt = 6.45e-6;
    let mut c = 0;
    for (node, dt) in sensor.nodes().iter().zip(want) {
        for core in node.cores() {
            let l0 = core.reference_wavelength_nm();
            assert!((sim.wavelengths_nm[c] - l0 * (1.0 + kt * dt)).abs() < 1e-12);
            c += 1;
        }
    }
    for (node, dt) in sim.truth.nodes.iter().zip(want) {
        assert!((node.temperature_k - dt).abs() < 1e-14);
    }
    // The planar path reads the same gradient.
    let planar = simulate(
        &sensor,
        &Profile::Constant(0.0),
        &ForwardOptions {
            temperature: Temperature::Gradient {
                tip_k: 7.0,
                base_k: 0.0,
            },
            ..ForwardOptions::default()
        },
    )
    .expect("planar");
    assert_eq!(planar.wavelengths_nm, sim.wavelengths_nm);
    let bad = simulate_spatial(
        &sensor,
        &SpatialProfile::constant(0.0, 0.0),
        &ForwardOptions {
            temperature: Temperature::Gradient {
                tip_k: f64::NAN,
                base_k: 0.0,
            },
            ..ForwardOptions::default()
        },
    );
    assert!(bad.is_err());
}

#[test]
fn offset_and_non_finite_errors_are_errors() {
    let sensor = spatial(60.0, false);
    let d = 2.45;
    // Along the channel 1/d is too tight; perpendicular to it the same magnitude is fine.
    let tight = SpatialProfile::constant(1.0 / d, 60f64.to_radians());
    assert!(matches!(
        simulate_spatial(&sensor, &tight, &ForwardOptions::default()),
        Err(bragg_sim::ForwardError::OffsetExceeded { .. })
    ));
    let across = SpatialProfile::constant(0.5 / d, 150f64.to_radians());
    assert!(simulate_spatial(&sensor, &across, &ForwardOptions::default()).is_ok());
    let nan = SpatialProfile::custom(
        |s| if s > 20.0 { [0.0, f64::NAN] } else { [0.0; 2] },
        vec![],
    );
    assert!(matches!(
        simulate_spatial(&sensor, &nan, &ForwardOptions::default()),
        Err(bragg_sim::ForwardError::NonFinite { .. })
    ));
}

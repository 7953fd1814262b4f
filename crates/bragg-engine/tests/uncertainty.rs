//! Linearised uncertainty (`Engine::jacobian`, `Engine::uncertainty`): the forward-mode
//! Jacobian against central finite differences of `Engine::reconstruct`, the predicted
//! spread against a seeded Monte Carlo, linearity in σ, and the straight pose.

mod common;

use bragg_engine::{Engine, FrameError, Jacobian, Spread};
use bragg_model::Sensor;
use common::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn engine(s: &Sensor) -> Engine {
    Engine::new(bragg_compile::compile(s))
}

/// Wavelengths of a constant-curvature bend with tip angle `tip_deg` (the strain law of
/// eqs. 3–7, as the other engine tests build them).
fn bend(s: &Sensor, tip_deg: f64) -> Vec<f64> {
    let kappa = tip_deg.to_radians() / s.manipulator().flexible_length_mm;
    wavelengths(s, &constant_curvature_readings(s, kappa), 0.0)
}

/// Outputs compared by finite differences: tip x, y, z, tip angle, tip tangent, and a few
/// centreline points (x, y, z each).
fn outputs(engine: &mut Engine, w: &[f64], points: &[usize]) -> Vec<f64> {
    let f = engine.reconstruct(w).expect("frame within reach");
    let mut out = vec![f.tip[0], f.tip[1], f.tip[2], f.tip_angle_rad];
    out.extend_from_slice(&f.tip_tangent);
    for &i in points {
        out.extend_from_slice(&f.centerline[i]);
    }
    out
}

fn analytic(j: &Jacobian, c: usize, points: &[usize]) -> Vec<f64> {
    let mut out = vec![
        j.tip_mm_per_nm[0][c],
        j.tip_mm_per_nm[1][c],
        j.tip_mm_per_nm[2][c],
        j.tip_angle_rad_per_nm[c],
        j.tip_tangent_per_nm[0][c],
        j.tip_tangent_per_nm[1][c],
        j.tip_tangent_per_nm[2][c],
    ];
    for &i in points {
        out.extend_from_slice(&j.point(i, c));
    }
    out
}

/// Every column's derivatives against central differences with a 0.1 pm step; returns
/// the largest relative disagreement (relative to the largest derivative of the column,
/// so components that vanish are held to the same absolute standard).
fn worst_fd_error(s: &Sensor, w: &[f64]) -> f64 {
    let mut e = engine(s);
    let samples = e.plan().samples().get();
    let points = [1, samples / 7, samples / 2, 5 * samples / 6, samples - 2];
    fd_disagreement(&mut e, w, &points, 1e-4, 1e-6)
}

/// The Jacobian of `w` against central differences of `reconstruct` with `step` (nm)
/// for the outputs of [`outputs`] at `points`; every disagreement below `tolerance`
/// (relative to the largest derivative of its column); returns the largest.
fn fd_disagreement(e: &mut Engine, w: &[f64], points: &[usize], step: f64, tolerance: f64) -> f64 {
    let jacobian = e.jacobian(w).expect("frame within reach");
    let mut worst = 0.0_f64;
    for c in 0..w.len() {
        let (mut plus, mut minus) = (w.to_vec(), w.to_vec());
        plus[c] += step;
        minus[c] -= step;
        let (p, m) = (outputs(e, &plus, points), outputs(e, &minus, points));
        let ad = analytic(&jacobian, c, points);
        let fd: Vec<f64> = p
            .iter()
            .zip(&m)
            .map(|(p, m)| (p - m) / (2.0 * step))
            .collect();
        let scale = fd.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        assert!(scale > 0.0, "column {c} moves nothing");
        for (k, (a, f)) in ad.iter().zip(&fd).enumerate() {
            if k == 3 && a.is_nan() {
                continue; // spatial tip angle at a straight tip
            }
            let err = (a - f).abs() / scale;
            assert!(
                err < tolerance,
                "column {c}, output {k}: forward mode {a:e} vs finite differences {f:e} (scale {scale:e})"
            );
            worst = worst.max(err);
        }
    }
    worst
}

#[test]
fn jacobian_matches_central_differences_of_reconstruct() {
    let s = sensor(REFERENCE);
    let mut worst = 0.0_f64;
    for tip_deg in [-90.0, -60.0, -20.0, 15.0, 60.0, 90.0] {
        worst = worst.max(worst_fd_error(&s, &bend(&s, tip_deg)));
    }
    // Off the bending plane, with temperature, different per node.
    let readings = [(0.012, 0.08), (0.02, -0.05), (0.03, 0.03)];
    worst = worst.max(worst_fd_error(&s, &wavelengths(&s, &readings, 4.0)));
    // An S shape (the gain switches sign along the length).
    let readings = [(0.02, 0.0), (0.004, std::f64::consts::PI), (0.015, 0.0)];
    worst = worst.max(worst_fd_error(&s, &wavelengths(&s, &readings, 0.0)));
    eprintln!("reference sensor: worst relative FD disagreement {worst:e}");
}

#[test]
fn jacobian_matches_finite_differences_for_every_spline_and_mount() {
    let variants = [
        ("interpolation: not_a_knot", "interpolation: natural"),
        ("interpolation: not_a_knot", "interpolation: linear"),
        ("extrapolation: extend", "extrapolation: constant"),
        ("mount: tip_fixed_sliding", "mount: bonded"),
    ];
    for yaml in [REFERENCE, FIVE_NODE] {
        for (from, to) in variants {
            assert!(yaml.contains(from), "fixture lacks `{from}`");
            let s = sensor(&yaml.replace(from, to));
            for tip_deg in [-70.0, 45.0] {
                let worst = worst_fd_error(&s, &bend(&s, tip_deg));
                eprintln!("{to}, {tip_deg}°: {worst:e}");
            }
        }
    }
    // Three fibers (3×3 node matrices), five nodes (n ≥ 5 not-a-knot system).
    for yaml in [THREE_FIBER, FIVE_NODE, DESIGN] {
        let s = sensor(yaml);
        worst_fd_error(&s, &bend(&s, 50.0));
    }
}

#[test]
fn spatial_jacobian_matches_finite_differences() {
    let s = sensor(&THREE_FIBER.replace(
        "  kind: planar\n",
        "  kind: spatial\n  channel_direction_deg: 30.0\n",
    ));
    for (kappa, psi_deg) in [(0.02, 40.0_f64), (0.03, -120.0), (0.01, 90.0)] {
        let readings = vec![(kappa, psi_deg.to_radians()); 3];
        let worst = worst_fd_error(&s, &wavelengths(&s, &readings, 1.0));
        eprintln!("spatial κ = {kappa}, ψ = {psi_deg}°: {worst:e}");
    }
    // Varying along the length, so the two profiles differ.
    let readings = [(0.02, 0.3), (0.01, 1.2), (0.025, -0.4)];
    worst_fd_error(&s, &wavelengths(&s, &readings, 0.0));
}

/// Sample statistics of `trials` noisy reconstructions: √trace of the tip covariance,
/// the tip-angle std, the per-axis tip std and the std of the midpoint.
struct MonteCarlo {
    tip_std_mm: f64,
    tip_angle_std_rad: f64,
    axis_std_mm: [f64; 3],
    mid_std_mm: f64,
}

fn monte_carlo(e: &mut Engine, w: &[f64], sigma_pm: f64, trials: usize, seed: u64) -> MonteCarlo {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mid = e.plan().samples().get() / 2;
    let mut noisy = w.to_vec();
    // Running sums of tip (x, y, z), angle and midpoint (x, y).
    let mut sum = [0.0; 6];
    let mut sum2 = [0.0; 6];
    for _ in 0..trials {
        for (n, &v) in noisy.iter_mut().zip(w) {
            let z: f64 = StandardNormal.sample(&mut rng);
            *n = v + sigma_pm * 1e-3 * z;
        }
        let f = e.reconstruct(&noisy).expect("noisy frame within reach");
        let sample = [
            f.tip[0],
            f.tip[1],
            f.tip[2],
            f.tip_angle_rad,
            f.centerline[mid][0],
            f.centerline[mid][1],
        ];
        for k in 0..6 {
            sum[k] += sample[k];
            sum2[k] += sample[k] * sample[k];
        }
    }
    let n = trials as f64;
    let var: Vec<f64> = (0..6)
        .map(|k| ((sum2[k] - sum[k] * sum[k] / n) / (n - 1.0)).max(0.0))
        .collect();
    MonteCarlo {
        tip_std_mm: (var[0] + var[1] + var[2]).sqrt(),
        tip_angle_std_rad: var[3].sqrt(),
        axis_std_mm: [var[0].sqrt(), var[1].sqrt(), var[2].sqrt()],
        mid_std_mm: (var[4] + var[5]).sqrt(),
    }
}

/// The reference sensor at σ = 1 pm: predicted spread against 4000 seeded trials
/// (the sampling error of a standard deviation from 4000 trials is about 1.1 %).
#[test]
fn predicted_spread_agrees_with_monte_carlo() {
    let mut s = sensor(REFERENCE);
    // Fewer output samples keep the debug-build Monte Carlo fast; the spread of the tip
    // does not depend on them beyond the quadrature error.
    s = s.with_samples(bragg_model::Samples::new(71).expect("a valid sample count"));
    let mut e = engine(&s);
    let mid = e.plan().samples().get() / 2;
    for (tip_deg, seed) in [(0.0, 1), (60.0, 2), (-60.0, 3)] {
        let w = bend(&s, tip_deg);
        let spread = e.uncertainty(&w, 1.0).expect("frame within reach");
        let mc = monte_carlo(&mut e, &w, 1.0, 4000, seed);
        let ratio = spread.tip_std_mm / mc.tip_std_mm;
        let angle = spread.tip_angle_std_rad / mc.tip_angle_std_rad;
        let middle = spread.point_std_mm[mid] / mc.mid_std_mm;
        eprintln!(
            "{tip_deg:>4}°: tip std {:.4e} mm predicted, {:.4e} mm Monte Carlo (ratio {ratio:.4}); \
             angle {:.4e} vs {:.4e} rad ({angle:.4}); midpoint ratio {middle:.4}",
            spread.tip_std_mm, mc.tip_std_mm, spread.tip_angle_std_rad, mc.tip_angle_std_rad
        );
        for (what, r) in [("tip", ratio), ("tip angle", angle), ("midpoint", middle)] {
            assert!(
                (r - 1.0).abs() < 0.10,
                "{tip_deg}°: {what} spread predicted/Monte Carlo = {r}"
            );
        }
        if tip_deg == 0.0 {
            // The plain (one-sided) Jacobian takes every node's gain as C_p at the straight
            // pose, where noise flips the sign of the in-plane curvature half the time: it
            // overestimates the spread (≈ 17 %), hence the noise-averaged gain.
            let plain = e.jacobian(&w).expect("frame").spread(1e-3);
            let r = plain.tip_std_mm / mc.tip_std_mm;
            eprintln!(
                "   0°: one-sided Jacobian would predict {:.4e} mm (ratio {r:.4})",
                plain.tip_std_mm
            );
            assert!(r > 1.1, "{r}");
        }
        // Per axis too: the diagonal of the tip covariance.
        for k in 0..2 {
            let predicted = spread.tip_covariance_mm2[k][k].sqrt();
            if tip_deg != 0.0 || k == 0 {
                let r = predicted / mc.axis_std_mm[k];
                assert!((r - 1.0).abs() < 0.10, "{tip_deg}°: axis {k} ratio {r}");
            }
        }
    }
}

/// At a bend every node is far from its gain switch: the spread is σ²·J·Jᵀ of the plain
/// Jacobian, and exactly linear in σ.
#[test]
fn spread_is_linear_in_sigma() {
    let s = sensor(REFERENCE);
    let mut e = engine(&s);
    for tip_deg in [0.0, 60.0, -60.0] {
        let w = bend(&s, tip_deg);
        let one = e.uncertainty(&w, 1.0).expect("frame");
        let three = e.uncertainty(&w, 3.0).expect("frame");
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
        assert!(close(three.tip_std_mm, 3.0 * one.tip_std_mm));
        assert!(close(three.tip_angle_std_rad, 3.0 * one.tip_angle_std_rad));
        for (a, b) in three.point_std_mm.iter().zip(&one.point_std_mm) {
            assert!(close(*a, 3.0 * b), "{a} vs 3·{b}");
        }
        for a in 0..3 {
            for b in 0..3 {
                let (p, q) = (three.tip_covariance_mm2[a][b], one.tip_covariance_mm2[a][b]);
                assert!((p - 9.0 * q).abs() <= 1e-12 * (9.0 * q).abs().max(1e-30));
            }
        }
        let zero = e.uncertainty(&w, 0.0).expect("frame");
        assert_eq!(zero.tip_std_mm, 0.0);
        assert!(zero.point_std_mm.iter().all(|&v| v == 0.0));
        if tip_deg != 0.0 {
            let plain = e.jacobian(&w).expect("frame").spread(1e-3);
            assert!(close(plain.tip_std_mm, one.tip_std_mm));
        }
    }
}

/// The straight pose: θ = 0 everywhere, so to first order noise moves the centreline
/// only sideways (∂y = −∫ sin θ·∂θ = 0, z = 0 for a planar manipulator): the tip
/// covariance has a single non-zero entry, x–x; and the spread grows along the length.
#[test]
fn straight_pose_spreads_sideways_only() {
    let s = sensor(REFERENCE);
    let mut e = engine(&s);
    let w = e.reference_nm().to_vec();
    let spread: Spread = e.uncertainty(&w, 1.0).expect("straight frame");
    let c = spread.tip_covariance_mm2;
    assert!(c[0][0] > 0.0);
    for (a, b) in [(0, 1), (1, 1), (0, 2), (1, 2), (2, 2)] {
        assert_eq!(c[a][b], 0.0, "entry ({a}, {b}) of {c:?}");
        assert_eq!(c[b][a], 0.0);
    }
    assert_eq!(spread.tip_std_mm, c[0][0].sqrt());
    assert_eq!(spread.point_std_mm[0], 0.0);
    for pair in spread.point_std_mm.windows(2) {
        assert!(pair[1] > pair[0], "{pair:?}");
    }
    // In the Monte Carlo the y spread is second order: x dominates by orders of magnitude.
    let mut small = s.clone();
    small = small.with_samples(bragg_model::Samples::new(71).expect("a valid sample count"));
    let mut e = engine(&small);
    let mc = monte_carlo(&mut e, &w, 1.0, 1000, 7);
    eprintln!(
        "straight: Monte Carlo tip std per axis {:?} mm",
        mc.axis_std_mm
    );
    assert!(mc.axis_std_mm[1] < 1e-3 * mc.axis_std_mm[0]);
    assert_eq!(mc.axis_std_mm[2], 0.0);
}

#[test]
fn bad_input_is_rejected_and_the_engine_goes_on() {
    let s = sensor(REFERENCE);
    let mut e = engine(&s);
    let w = bend(&s, 30.0);
    for sigma in [f64::NAN, -1.0, f64::INFINITY] {
        match e.uncertainty(&w, sigma) {
            Err(FrameError::BadNoise { sigma_pm }) => {
                assert!(sigma_pm.is_nan() || sigma_pm == sigma)
            }
            other => panic!("σ = {sigma}: {other:?}"),
        }
    }
    assert!(matches!(
        e.uncertainty(&w[..3], 1.0),
        Err(FrameError::WrongLength {
            expected: 6,
            got: 3
        })
    ));
    let mut lost = w.clone();
    lost[2] = 0.0;
    assert!(matches!(
        e.uncertainty(&lost, 1.0),
        Err(FrameError::Implausible { column: 2, .. })
    ));
    let tip = e.reconstruct(&w).expect("frame").tip;
    let spread = e.uncertainty(&w, 1.0).expect("frame");
    assert_eq!(
        e.frame().tip,
        tip,
        "uncertainty leaves this frame in the engine"
    );
    assert_eq!(spread.point_std_mm.len(), s.reconstruction().samples.get());
    assert!(
        FrameError::BadNoise { sigma_pm: -1.0 }
            .to_string()
            .contains("-1 pm")
    );
}

mod arbitrary {
    use super::*;
    use proptest::prelude::*;

    fn any_wavelength() -> impl Strategy<Value = f64> {
        prop_oneof![
            4 => 1500.0..1600.0f64,
            1 => prop::num::f64::ANY,
            1 => Just(0.0),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

        /// Any frame: `uncertainty` rejects exactly what `reconstruct` rejects, and a
        /// good frame's spread is finite and non-negative (planar and spatial).
        #[test]
        fn uncertainty_accepts_what_reconstruct_accepts(
            w in prop::collection::vec(any_wavelength(), 6),
            sigma in 0.0..10.0f64,
            spatial in any::<bool>(),
        ) {
            let yaml = if spatial {
                REFERENCE.replace("  kind: planar\n", "  kind: spatial\n  channel_direction_deg: 0.0\n")
            } else {
                REFERENCE.to_owned()
            };
            let s = sensor(&yaml);
            let mut e = engine(&s);
            let plain = e.reconstruct(&w).map(|_| ());
            match e.uncertainty(&w, sigma) {
                Ok(spread) => {
                    prop_assert!(plain.is_ok());
                    prop_assert!(spread.tip_std_mm.is_finite() && spread.tip_std_mm >= 0.0);
                    prop_assert!(spread.tip_angle_std_rad.is_finite());
                    prop_assert!(spread.point_std_mm.iter().all(|v| v.is_finite() && *v >= 0.0));
                }
                // Compared as text: a NaN in the error is not equal to itself.
                Err(err) => prop_assert_eq!(plain.map_err(|e| e.to_string()), Err(err.to_string())),
            }
        }
    }
}

/// A seed per pose, so that the poses' Monte Carlo draws are independent.
fn c_seed(tip_deg: f64) -> u64 {
    (tip_deg + 180.0) as u64
}

/// The reference sensor with its mechanics (`interpolation: mechanics`): the spread is
/// the fitted rod's — the derivative of the converged fit through its data (the node
/// curvatures and arcs) — against central differences of `reconstruct` (each a fresh fit,
/// warm-started) and a seeded Monte Carlo, and not the interpolated profile's.
#[test]
fn the_mechanics_reconstruction_has_the_fitted_rods_spread() {
    let text = include_str!("../../../sensors/reference-cdm-mechanics.yaml");
    let s = bragg_model::load(text.as_bytes()).expect("valid").sensor;
    let s = s.with_samples(bragg_model::Samples::new(71).expect("a valid sample count"));
    let mut e = engine(&s);
    let points = [1, 20, 35, 60, 69];
    for tip_deg in [-60.0, 30.0, 75.0] {
        let w = bend(&s, tip_deg);
        let jacobian = e.jacobian(&w).expect("frame within reach");
        assert_eq!(
            e.frame().mechanics.status,
            bragg_engine::MechanicsStatus::Fitted,
            "{tip_deg}°"
        );
        // 10 pm steps (the tip moves 0.03 mm). Each difference is of two fits stopped at
        // the fit's tolerance (a whitened step of 1e-4), which limits the agreement to
        // about 2e-3 of the largest derivative; with the tolerance at 1e-11 the same
        // comparison agrees to 4e-5 (30°, 75°) and 5e-4 (−60°).
        let worst = fd_disagreement(&mut e, &w, &points, 1e-2, 5e-3);
        // And not the interpolated profile's: the plain sensor's Jacobian differs.
        let plain = engine(
            &sensor(REFERENCE)
                .with_samples(bragg_model::Samples::new(71).expect("a valid sample count")),
        )
        .jacobian(&w)
        .expect("frame");
        let differs = (0..w.len()).any(|c| {
            (plain.tip_mm_per_nm[0][c] - jacobian.tip_mm_per_nm[0][c]).abs()
                > 1e-3 * jacobian.tip_mm_per_nm[0][c].abs().max(1e-9)
        });
        let spread = e.uncertainty(&w, 1.0).expect("frame");
        let mc = monte_carlo(&mut e, &w, 1.0, 4000, 11 + c_seed(tip_deg));
        let ratio = spread.tip_std_mm / mc.tip_std_mm;
        eprintln!(
            "mechanics {tip_deg:>4}°: worst FD disagreement {worst:e}; tip std {:.4e} predicted, \
             {:.4e} Monte Carlo (ratio {ratio:.4}); differs from the interpolated: {differs}",
            spread.tip_std_mm, mc.tip_std_mm
        );
        // 4000 trials: the sampling error of a standard deviation is about 1.1 %.
        assert!(
            (ratio - 1.0).abs() < 0.06,
            "{tip_deg}°: predicted/Monte Carlo {ratio}"
        );
        assert!(differs, "{tip_deg}°: the interpolated profile's Jacobian");
    }
}

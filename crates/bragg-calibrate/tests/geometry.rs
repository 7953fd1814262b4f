//! Node geometry (eq. 21) against jig data from the strain law for Table II, including
//! the identifiability analysis: which combinations in-plane grooves fix, and that a
//! second direction fixes the rest when the model has no temperature column.

mod common;

use bragg_calibrate::{Fitted, GeometryFit, geometry};
use bragg_model::math::Vec2;
use common::*;

fn fits(cal: &bragg_calibrate::Calibration) -> Vec<&GeometryFit> {
    cal.nodes
        .iter()
        .map(|n| match &n.fitted {
            Fitted::Geometry(g) => g,
            _ => panic!("geometry fit"),
        })
        .collect()
}

/// Is `v` in the span of the orthonormalised `basis` (residual of its projection)?
fn distance_to_span(v: &[f64], basis: &[Vec<f64>]) -> f64 {
    // Gram–Schmidt.
    let mut q: Vec<Vec<f64>> = Vec::new();
    for b in basis {
        let mut u = b.clone();
        for e in &q {
            let d: f64 = u.iter().zip(e).map(|(a, b)| a * b).sum();
            for (x, y) in u.iter_mut().zip(e) {
                *x -= d * y;
            }
        }
        let n = u.iter().map(|x| x * x).sum::<f64>().sqrt();
        q.push(u.into_iter().map(|x| x / n).collect());
    }
    let mut r = v.to_vec();
    for e in &q {
        let d: f64 = r.iter().zip(e).map(|(a, b)| a * b).sum();
        for (x, y) in r.iter_mut().zip(e) {
            *x -= d * y;
        }
    }
    r.iter().map(|x| x * x).sum::<f64>().sqrt() / v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn print(cal: &bragg_calibrate::Calibration) {
    for (node, fit) in cal.nodes.iter().zip(fits(cal)) {
        let id = &fit.identifiability;
        eprintln!(
            "{} {}: rms {:.3e}, {} after {} evals; sv {:?} rank {} cond {:.3e}; structural sv {:?} rank {}",
            cal.sensor.name(),
            node.id,
            fit.residual_rms_per_mm,
            fit.termination,
            fit.evaluations,
            id.singular_values,
            id.rank,
            id.condition_number,
            id.structural_singular_values,
            id.structural_rank
        );
        for c in &id.fixed {
            eprintln!(
                "   fixed {} = {:.6} ± {:?}",
                id.describe(c),
                c.value_mm,
                c.standard_error_mm
            );
        }
        for c in &id.free {
            eprintln!("   free  {} = {:.6}", id.describe(c), c.value_mm);
        }
        for a in &fit.arms {
            eprintln!("   r {:.6} α {:.4}°", a.radius_mm, a.angle_deg());
        }
        eprintln!("   se {:?}", fit.standard_errors);
        eprintln!("   fit {:?}", node.fit.stats);
        if let Some(v) = &node.validation {
            eprintln!("   val {:?}", v.stats);
        }
    }
    eprintln!("notes {:#?}", cal.notes);
}

/// The fit's inputs: start from the design sensor (other lever arms entirely), jig data
/// from Table II, fit grooves −90…90 and validation grooves −85…85 every 10°.
fn run(
    temperature: bool,
    directions: &[f64],
    noise_pm: f64,
) -> (
    bragg_model::Sensor,
    Vec<Vec<Vec2>>,
    Result<bragg_calibrate::Calibration, bragg_calibrate::CalibrationError>,
) {
    let start = sensor(DESIGN, |d| {
        if !temperature {
            without_temperature(d);
        }
    });
    let zc = start.section().properties.centroid.y;
    let truth = table_ii_arms(zc);
    let g: Vec<_> = directions.iter().flat_map(|d| fit_grooves(*d)).collect();
    let v: Vec<_> = directions
        .iter()
        .flat_map(|d| validation_grooves(*d))
        .collect();
    let rows = wavelength_rows(&start, &truth, &g, &alone(0.0), noise_pm, 3);
    let vrows = wavelength_rows(&start, &truth, &v, &alone(0.0), noise_pm, 4);
    let cal = geometry(&start, &jig(&start, rows), Some(&jig(&start, vrows)));
    (start, truth, cal)
}

/// In-plane grooves, common-mode column (the reference sensor): the fit reproduces the
/// jig to round-off, the Jacobian has rank 2 of 4, and the fixed combinations are the
/// ones derived in the module documentation. With t = s_1 − K ℓx_1 (s_k = K ℓx_k of
/// Table II: the strain per unit curvature) the fitted arms satisfy exactly
/// ℓx_1 − ℓx_2 = s_1/K − s_2/K and (ℓz_1 − ℓz_2) + K t D = 0, D = ℓx_1 ℓz_2 − ℓx_2 ℓz_1,
/// and the fixed combinations span the gradients of these two conditions,
/// (1, 0, −1, 0) and (−K²D + K t ℓz_2, 1 − K t ℓx_2, −K t ℓz_1, −1 + K t ℓx_1).
/// The free combinations keep the design values the fit started from.
#[test]
fn in_plane_grooves_fix_two_combinations_per_node() {
    let (start, truth, cal) = run(true, &[0.0], 0.0);
    let cal = cal.expect("geometry");
    print(&cal);
    for (j, fit) in fits(&cal).into_iter().enumerate() {
        assert!(fit.converged, "{}", fit.termination);
        assert!(
            fit.residual_rms_per_mm < 1e-13,
            "rms {}",
            fit.residual_rms_per_mm
        );
        let id = &fit.identifiability;
        assert_eq!((id.parameters, id.structural_rank, id.rank), (4, 2, 2));
        assert!(!id.is_identifiable());
        assert!(id.condition_number > 1e12);
        assert!(fit.standard_errors.is_none());
        let [a1, a2] = [fit.lever_arms[0], fit.lever_arms[1]];
        let s1 = K_EPS * truth[j][0].x;
        let s2 = K_EPS * truth[j][1].x;
        let t = s1 - K_EPS * a1.x;
        let d = a1.x * a2.y - a2.x * a1.y;
        assert!(((a1.x - a2.x) - (s1 - s2) / K_EPS).abs() < 1e-12);
        assert!(((a1.y - a2.y) + K_EPS * t * d).abs() < 1e-12);
        let grad1 = vec![1.0, 0.0, -1.0, 0.0];
        let grad2 = vec![
            -K_EPS * K_EPS * d + K_EPS * t * a2.y,
            1.0 - K_EPS * t * a2.x,
            -K_EPS * t * a1.y,
            -1.0 + K_EPS * t * a1.x,
        ];
        for c in &id.fixed {
            let dist = distance_to_span(&c.coefficients, &[grad1.clone(), grad2.clone()]);
            assert!(
                dist < 1e-7,
                "node {j}: {} off the derived span by {dist:e}",
                id.describe(c)
            );
        }
        let start_arms: Vec<f64> = start.nodes()[j]
            .cores()
            .iter()
            .flat_map(|c| [c.lever_arm().x, c.lever_arm().y])
            .collect();
        for c in &id.free {
            let at_start: f64 = c
                .coefficients
                .iter()
                .zip(&start_arms)
                .map(|(a, b)| a * b)
                .sum();
            assert!(
                (c.value_mm - at_start).abs() < 1e-9,
                "free {} moved: {} vs {at_start}",
                id.describe(c),
                c.value_mm
            );
        }
        let node = &cal.nodes[j];
        assert!(node.fit.stats.curvature_max_per_mm < 1e-13);
        assert!(node.fit.stats.direction_max_rad < 1e-12);
        let v = node.validation.as_ref().expect("validation").stats;
        assert!(
            v.curvature_max_per_mm < 1e-13 && v.direction_max_rad < 1e-12,
            "{v:?}"
        );
    }
    assert_eq!(cal.notes.len(), 3);
    assert!(
        cal.notes.iter().all(|n| n.contains("fix 2 of the 4")),
        "{:?}",
        cal.notes
    );
    // The written-back form: polar arms reproduce the fitted lever arms.
    let zc = start.section().properties.centroid.y;
    for fit in fits(&cal) {
        for (a, l) in fit.arms.iter().zip(&fit.lever_arms) {
            assert!(a.radius_mm > 0.0 && (a.lever_arm(zc) - l).norm() < 1e-15);
        }
    }
}

/// Without the temperature column A is square and in-plane grooves fix exactly
/// ℓx_1 = r_1 sin α_1 and ℓx_2 = r_2 sin α_2: the fixed combinations are the ℓx axes,
/// ℓx comes out as Table II's, and ℓz stays at the start (to 10⁻⁶ mm).
#[test]
fn in_plane_grooves_without_temperature_fix_each_lx() {
    let (start, truth, cal) = run(false, &[0.0], 0.0);
    let cal = cal.expect("geometry");
    print(&cal);
    for (j, fit) in fits(&cal).into_iter().enumerate() {
        let id = &fit.identifiability;
        assert_eq!(id.structural_rank, 2);
        for c in &id.fixed {
            let dist = distance_to_span(
                &c.coefficients,
                &[vec![1.0, 0.0, 0.0, 0.0], vec![0.0, 0.0, 1.0, 0.0]],
            );
            assert!(
                dist < 1e-9,
                "{} off by {dist:e}: {:?}",
                id.describe(c),
                c.coefficients
            );
        }
        for (k, (arm, core)) in fit
            .lever_arms
            .iter()
            .zip(start.nodes()[j].cores())
            .enumerate()
        {
            assert!((arm.x - truth[j][k].x).abs() < 1e-12);
            let dz = arm.y - core.lever_arm().y;
            // The first stage's pull leaves a second-order trace along the free
            // directions (its data residual, ~w², turns them slightly): ~10⁻⁷ mm here.
            assert!(dz.abs() < 1e-6, "node {j} core {k}: ℓz moved by {dz:e}");
        }
    }
}

/// Grooves in two directions (0° and 90°) without the temperature column: all four
/// parameters are identifiable (rank 4, well conditioned) and Table II comes back.
#[test]
fn two_directions_without_temperature_recover_table_ii() {
    let (_, _, cal) = run(false, &[0.0, 90.0], 0.0);
    let cal = cal.expect("geometry");
    for (j, fit) in fits(&cal).into_iter().enumerate() {
        let id = &fit.identifiability;
        assert_eq!((id.structural_rank, id.rank), (4, 4));
        assert!(
            id.is_identifiable() && id.condition_number < 2.0,
            "{}",
            id.condition_number
        );
        let (r1, t1, r2, t2) = TABLE_II[j];
        let expected = [(r1, t1.to_radians()), (r2, -t2.to_radians())];
        for (a, (r, alpha)) in fit.arms.iter().zip(expected) {
            assert!((a.radius_mm - r).abs() < 1e-9, "r {} vs {r}", a.radius_mm);
            assert!(
                (a.angle_rad - alpha).abs() < 1e-9,
                "α {} vs {alpha}",
                a.angle_rad
            );
        }
        let se = fit.standard_errors.as_ref().expect("standard errors");
        assert!(
            se.iter()
                .all(|e| e.radius_mm < 1e-12 && e.angle_rad < 1e-12)
        );
    }
    assert!(cal.notes.is_empty(), "{:?}", cal.notes);
}

/// Out-of-plane grooves on a two-core node with the common-mode column: refused, with a
/// hint (no lever arms can reproduce them; see the module documentation).
#[test]
fn out_of_plane_grooves_with_common_mode_are_refused() {
    let (_, _, cal) = run(true, &[0.0, 90.0], 0.0);
    let err = cal.expect_err("underdetermined");
    assert!(
        matches!(
            err,
            bragg_calibrate::CalibrationError::Underdetermined {
                cores: 2,
                unknowns: 3,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.hint().is_some_and(|h| h.contains("matrix")));
}

/// Seeded Gaussian noise of 1 and 10 pm on every wavelength, in-plane grooves, the
/// reference (common-mode) model. The scale of the errors is set by the truth's A⁺
/// (written out): one groove's κ' scatters by σ_κ = σ_Λ·|row 2 of A⁺| and its φ' by
/// σ_B1/κ with σ_B1 = σ_Λ·|row 1 of A⁺| (σ_Λ = σ_λ/λ₀). The fit adds at most about
/// 1/sqrt(Σκ²/κ²) ≈ 0.4 of that at the largest groove (19 grooves fix the two
/// combinations), so each validation groove's error is within ~1.1 of the per-groove
/// scatter: the mean |error| (expected ≈ 0.8 of it for a Gaussian) must stay below 2 of
/// it and the largest of 54 below 5, in units of the per-groove scale. The identifiability
/// verdict is structural and must not change with noise (rank 2 of 4), although noise
/// lifts the Jacobian's rank at the data to 4 with a condition number ≳ 10³.
#[test]
fn in_plane_under_noise() {
    for noise_pm in [1.0, 10.0] {
        let (start, truth, cal) = run(true, &[0.0], noise_pm);
        let cal = cal.expect("geometry");
        for (j, (node, fit)) in cal.nodes.iter().zip(fits(&cal)).enumerate() {
            let id = &fit.identifiability;
            assert_eq!(id.structural_rank, 2);
            assert!(!id.is_identifiable());
            assert!(id.condition_number > 1e3, "{}", id.condition_number);
            let e1 = min_norm(&truth[j], true, &[1.0, 0.0]);
            let e2 = min_norm(&truth[j], true, &[0.0, 1.0]);
            let sigma = strain_noise(noise_pm);
            let sigma_kappa = sigma * e1[1].hypot(e2[1]);
            let sigma_b1 = sigma * e1[0].hypot(e2[0]);
            let v = node.validation.as_ref().expect("validation");
            let kappa: Vec<f64> = v
                .grooves
                .iter()
                .map(|g| g.curvature_error_per_mm.abs() / sigma_kappa)
                .collect();
            let phi: Vec<f64> = v
                .grooves
                .iter()
                .filter_map(|g| {
                    g.direction_error_rad
                        .map(|e| e.abs() * g.truth.curvature_per_mm / sigma_b1)
                })
                .collect();
            let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
            let max = |x: &[f64]| x.iter().copied().fold(0.0, f64::max);
            assert!(
                mean(&kappa) < 2.0 && max(&kappa) < 5.0,
                "node {j} κ: {kappa:?}"
            );
            assert!(mean(&phi) < 2.0 && max(&phi) < 5.0, "node {j} φ: {phi:?}");
            eprintln!(
                "geometry noise {noise_pm} pm {}: σ_κ {sigma_kappa:.2e}, σ_B1 {sigma_b1:.2e}; validation |κ err| {:.3e} ± {:.3e} 1/mm, |φ err| {:.4} ± {:.4}°; rank at data {} cond {:.2e}",
                node.id,
                v.stats.curvature_mean_per_mm,
                v.stats.curvature_std_per_mm,
                v.stats.direction_mean_deg(),
                v.stats.direction_std_deg(),
                id.rank,
                id.condition_number
            );
        }
        let pooled = cal.validation.expect("validation");
        eprintln!(
            "geometry noise {noise_pm} pm pooled validation: |κ err| {:.3e} ± {:.3e} 1/mm, |φ err| {:.4} ± {:.4}° (paper: 4.704e-4 ± 5.730e-4, 0.057 ± 0.019°)",
            pooled.curvature_mean_per_mm,
            pooled.curvature_std_per_mm,
            pooled.direction_mean_deg(),
            pooled.direction_std_deg()
        );
        let _ = start;
    }
}

/// Two directions without the temperature column under 1 pm: every polar parameter lies
/// within 5 of its reported standard errors of Table II, and those are of the size the
/// noise predicts (r to ~10⁻⁵ mm).
#[test]
fn two_directions_under_noise() {
    let (_, _, cal) = run(false, &[0.0, 90.0], 1.0);
    let cal = cal.expect("geometry");
    for (j, fit) in fits(&cal).into_iter().enumerate() {
        let se = fit.standard_errors.as_ref().expect("identifiable");
        let (r1, t1, r2, t2) = TABLE_II[j];
        let expected = [(r1, t1.to_radians()), (r2, -t2.to_radians())];
        for ((a, e), (r, alpha)) in fit.arms.iter().zip(se).zip(expected) {
            assert!(
                (a.radius_mm - r).abs() < 5.0 * e.radius_mm,
                "r {} vs {r} ± {}",
                a.radius_mm,
                e.radius_mm
            );
            assert!((a.angle_rad - alpha).abs() < 5.0 * e.angle_rad);
            assert!(e.radius_mm < 1e-4 && e.angle_rad < 1e-3, "{e:?}");
            eprintln!(
                "geometry 2-dir noise node {j}: r {:.6} ± {:.1e} (Table II {r}), α {:.4}° ± {:.1e}°",
                a.radius_mm,
                e.radius_mm,
                a.angle_deg(),
                e.angle_rad.to_degrees()
            );
        }
    }
}

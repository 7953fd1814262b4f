//! Matrix, gains and twist calibration against jig data generated from the strain law for
//! known parameters (the paper's Tables II and III, the design values, a known twist).

mod common;

use bragg_calibrate::{CalibrationError, Fitted, Jig, gains, matrix, twist};
use bragg_model::math::Vec2;
use common::*;

fn two_directions(second_deg: f64) -> Vec<bragg_calibrate::Groove> {
    let mut g = fit_grooves(0.0);
    g.extend(fit_grooves(second_deg));
    g
}

#[test]
fn jig_columns_are_node_by_node_in_fiber_order() {
    let s = sensor(REFERENCE, |_| {});
    let names: Vec<String> = Jig::columns(&s).into_iter().map(|c| c.name).collect();
    assert_eq!(
        names,
        ["f1.aa1", "f2.aa1", "f1.aa2", "f2.aa2", "f1.aa3", "f2.aa3"]
    );
}

/// Trials at one groove are averaged (−0° and 0° are one groove); grooves keep the order
/// of their first trial; a row of the wrong length is an error naming it.
#[test]
fn jig_averages_trials() {
    let s = sensor(REFERENCE, |_| {});
    let g = bragg_calibrate::Groove::new(30.0, ARC_MM);
    let z = bragg_calibrate::Groove::new(-0.0, ARC_MM);
    let rows = vec![
        (g, vec![1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3]),
        (z, vec![0.0; 6]),
        (g, vec![3e-3, 2e-3, 1e-3, 0.0, -1e-3, -2e-3]),
        (bragg_calibrate::Groove::new(0.0, ARC_MM), vec![2e-6; 6]),
    ];
    let jig = Jig::from_strain(&s, rows).expect("jig");
    let o = jig.observations();
    assert_eq!(o.len(), 2);
    assert_eq!((o[0].trials, o[1].trials), (2, 2));
    let expected = [2e-3, 2e-3, 2e-3, 2e-3, 2e-3, 2e-3];
    assert!(
        o[0].strain
            .iter()
            .zip(expected)
            .all(|(a, b)| (a - b).abs() < 1e-18)
    );
    assert!(o[1].strain.iter().all(|a| (a - 1e-6).abs() < 1e-18));
    assert_eq!(jig.node_strain(&o[0], 1), &o[0].strain[2..4]);
    let err = Jig::from_strain(&s, vec![(g, vec![0.0; 5])]).expect_err("short row");
    assert!(matches!(
        err,
        CalibrationError::Columns {
            index: 0,
            expected: 6,
            found: 5
        }
    ));
}

/// Noise-free grooves in two directions give back A_j = [−K ℓz, K ℓx, 1] of Table II to
/// round-off, starting from the design sensor (other lever arms entirely).
#[test]
fn matrix_recovers_table_ii_noise_free() {
    let start = sensor(DESIGN, |_| {});
    let zc = start.section().properties.centroid.y;
    let truth = table_ii_arms(zc);
    for second in [90.0, 45.0, -30.0] {
        let grooves = two_directions(second);
        let rows = wavelength_rows(&start, &truth, &grooves, &alone(0.0), 0.0, 0);
        let cal = matrix(&start, &jig(&start, rows), None).expect("calibrates");
        for (j, node) in cal.nodes.iter().enumerate() {
            let Fitted::Matrix(fit) = &node.fitted else {
                panic!("matrix fit")
            };
            for (k, arm) in truth[j].iter().enumerate() {
                let expected = [-K_EPS * arm.y, K_EPS * arm.x, 1.0];
                for (c, e) in expected.iter().enumerate() {
                    let got = fit.matrix[(k, c)];
                    assert!(
                        (got - e).abs() < 1e-9,
                        "direction {second}: node {j} row {k} col {c}: {got} vs {e}"
                    );
                    // The calibrated model carries the same matrix.
                    let model = cal.sensor.nodes()[j].system().matrix[(k, c)];
                    assert!((model - e).abs() < 1e-9);
                }
                assert!((fit.lever_arms[k] - arm).norm() < 1e-9);
            }
            assert!(fit.residual_rms.iter().all(|r| *r < 1e-12));
        }
    }
}

/// In-plane grooves alone cannot fix the κ·sin φ column: an error with a hint.
#[test]
fn matrix_needs_two_directions() {
    let s = sensor(DESIGN, |_| {});
    let zc = s.section().properties.centroid.y;
    let rows = wavelength_rows(
        &s,
        &table_ii_arms(zc),
        &fit_grooves(0.0),
        &alone(0.0),
        0.0,
        0,
    );
    let err = matrix(&s, &jig(&s, rows), None).expect_err("one direction");
    assert!(
        matches!(err, CalibrationError::OneDirection { .. }),
        "{err}"
    );
    assert!(err.hint().is_some_and(|h| h.contains("direction_deg")));
}

/// Under 1 pm of noise (σ_Λ ≈ 6.45·10⁻⁷ at 1550 nm) the entries' errors are the linear
/// least-squares ones: SE = σ_Λ·sqrt((GᵀG)⁻¹_cc). With 19 grooves of κ up to π/70 per
/// direction, Σκ² = 57000·(π/180/35)² ≈ 0.0142, so SE ≈ 6.45e-7·sqrt(1/0.0142) ≈ 5.4e-6.
/// Every entry must lie within 5 SE of the truth (a 5σ bound over 12 entries fails with
/// probability ~10⁻⁵), and the reported SE must be that size (within a factor 2: 19
/// residual degrees of freedom put σ̂/σ within ±0.35 at 3σ).
#[test]
fn matrix_under_noise_stays_within_its_standard_errors() {
    let start = sensor(REFERENCE, |_| {});
    let zc = start.section().properties.centroid.y;
    let truth = table_ii_arms(zc);
    let grooves = two_directions(90.0);
    let rows = wavelength_rows(&start, &truth, &grooves, &alone(0.0), 1.0, 7);
    let cal = matrix(&start, &jig(&start, rows), None).expect("calibrates");
    let sum_k2: f64 = fit_grooves(0.0)
        .iter()
        .map(|g| (g.groove_deg.to_radians() / ARC_MM).powi(2))
        .sum();
    for (j, node) in cal.nodes.iter().enumerate() {
        let Fitted::Matrix(fit) = &node.fitted else {
            panic!("matrix fit")
        };
        let se = fit.standard_errors.as_ref().expect("standard errors");
        for (k, arm) in truth[j].iter().enumerate() {
            let l0 = start.nodes()[j].cores()[k].reference_wavelength_nm();
            let expected_se = 1e-3 / l0 / sum_k2.sqrt();
            let expected = [-K_EPS * arm.y, K_EPS * arm.x];
            for c in 0..2 {
                let err = (fit.matrix[(k, c)] - expected[c]).abs();
                assert!(
                    err < 5.0 * expected_se,
                    "node {j} row {k} col {c}: error {err:e}"
                );
                let ratio = se[(k, c)] / expected_se;
                assert!((0.5..2.0).contains(&ratio), "reported SE ratio {ratio}");
            }
        }
        eprintln!(
            "matrix noise: node {} max |ΔA| = {:.3e}, SE ≈ {:.3e}",
            node.id,
            (0..2)
                .flat_map(|k| (0..2).map(move |c| (k, c)))
                .map(|(k, c)| {
                    let arm = truth[j][k];
                    let e = [-K_EPS * arm.y, K_EPS * arm.x][c];
                    (fit.matrix[(k, c)] - e).abs()
                })
                .fold(0.0, f64::max),
            se[(0, 0)]
        );
    }
}

/// Gains on the design sensor: its cores are symmetric (ℓz_1 = ℓz_2), so A⁺ reads an
/// in-plane bend exactly, and C_p, C_n of Table III come back to round-off.
#[test]
fn gains_recover_table_iii_noise_free() {
    let start = sensor(DESIGN, |_| {});
    let zc = start.section().properties.centroid.y;
    let arms = design_arms(zc);
    let rows = wavelength_rows(
        &start,
        &arms,
        &fit_grooves(0.0),
        &in_manipulator(TABLE_III.to_vec()),
        0.0,
        0,
    );
    let val = wavelength_rows(
        &start,
        &arms,
        &validation_grooves(0.0),
        &in_manipulator(TABLE_III.to_vec()),
        0.0,
        0,
    );
    let (fit_jig, val_jig) = (jig(&start, rows), jig(&start, val));
    let cal = gains(&start, &fit_jig, Some(&val_jig)).expect("calibrates");
    for (j, node) in cal.nodes.iter().enumerate() {
        let Fitted::Gains(fit) = &node.fitted else {
            panic!("gains fit")
        };
        let (cp, cn) = TABLE_III[j];
        assert!(
            (fit.gains.positive - cp).abs() < 1e-6,
            "C_p {}",
            fit.gains.positive
        );
        assert!(
            (fit.gains.negative - cn).abs() < 1e-6,
            "C_n {}",
            fit.gains.negative
        );
        assert!((fit.gains.positive - cp).abs() < 1e-12);
        assert_eq!(fit.positive.map(|p| p.grooves), Some(9));
        assert_eq!(fit.negative.map(|p| p.grooves), Some(9));
        assert_eq!(fit.sign_mismatches, 0);
        assert_eq!(cal.sensor.nodes()[j].friction(), fit.gains);
    }
    let v = cal.validation.expect("validation");
    assert_eq!(v.grooves, 3 * 18);
    assert!(v.curvature_max_per_mm < 1e-12, "{v:?}");
}

/// On Table II geometry the minimum-norm projection makes AA2 read an in-plane bend
/// slightly short (RM "Known limits": about −1.05e-4), and the gain absorbs it: the
/// expected gain is C·κ'_true/κ'_model with κ'_model from Aᵀ(AAᵀ)⁻¹ written out.
#[test]
fn gains_absorb_the_projection_error_of_table_ii() {
    let start = sensor(REFERENCE, |_| {});
    let zc = start.section().properties.centroid.y;
    let arms = table_ii_arms(zc);
    let rows = wavelength_rows(
        &start,
        &arms,
        &fit_grooves(0.0),
        &in_manipulator(TABLE_III.to_vec()),
        0.0,
        0,
    );
    let cal = gains(&start, &jig(&start, rows), None).expect("calibrates");
    for (j, node) in cal.nodes.iter().enumerate() {
        let Fitted::Gains(fit) = &node.fitted else {
            panic!("gains fit")
        };
        // Unit in-plane bend: Λ = K ℓx.
        let lambda: Vec<f64> = arms[j].iter().map(|a| K_EPS * a.x).collect();
        let b = min_norm(&arms[j], true, &lambda);
        let ratio = b[0].hypot(b[1]);
        let (cp, cn) = TABLE_III[j];
        assert!((fit.gains.positive - cp / ratio).abs() < 1e-9);
        assert!((fit.gains.negative - cn / ratio).abs() < 1e-9);
        if j == 1 {
            assert!((ratio - 1.0 + 1.054e-4).abs() < 1e-6, "AA2 ratio {ratio}");
        }
    }
}

/// 1 pm of noise: the κ' of one groove scatters by σ_κ = σ_Λ·|row 2 of A⁺| ≈
/// √2·6.45e-7/(K_ε·0.1732) ≈ 6.8e-6 1/mm on the design sensor, and
/// C = Σκ'|k|/Σκ'² then by SE ≈ C·σ_κ/sqrt(Σκ'²) with Σκ'² ≈ Σκ²/2/C² ≈ 0.0071/C² for
/// one sign: about 8e-5·C². Bound: |C − C_true| < 5 SE, reported SE within a factor 2.
#[test]
fn gains_under_noise_stay_within_their_standard_errors() {
    let start = sensor(DESIGN, |_| {});
    let zc = start.section().properties.centroid.y;
    let rows = wavelength_rows(
        &start,
        &design_arms(zc),
        &fit_grooves(0.0),
        &in_manipulator(TABLE_III.to_vec()),
        1.0,
        11,
    );
    let cal = gains(&start, &jig(&start, rows), None).expect("calibrates");
    let x = design_arms(zc)[0][0].x;
    let sigma_kappa = 2f64.sqrt() * strain_noise(1.0) / (K_EPS * 2.0 * x);
    for (j, node) in cal.nodes.iter().enumerate() {
        let Fitted::Gains(fit) = &node.fitted else {
            panic!("gains fit")
        };
        let (cp, cn) = TABLE_III[j];
        for (got, truth, sign) in [(fit.positive, cp, 1.0), (fit.negative, cn, -1.0)] {
            let got = got.expect("fitted");
            let sum: f64 = fit_grooves(0.0)
                .iter()
                .map(|g| g.groove_deg.to_radians() / ARC_MM)
                .filter(|k| k * sign > 0.0)
                .map(|kg| (kg / (1.0 - OFFSET_MM * kg) / truth).powi(2))
                .sum();
            let se = truth * sigma_kappa / sum.sqrt();
            let err = (got.gain - truth).abs();
            assert!(
                err < 5.0 * se,
                "node {j}: gain {} vs {truth}, SE {se:e}",
                got.gain
            );
            let ratio = got.standard_error.expect("se") / se;
            assert!((0.5..2.0).contains(&ratio), "SE ratio {ratio}");
            eprintln!("gains noise: node {j} sign {sign}: |ΔC| = {err:.2e}, SE {se:.2e}");
        }
    }
}

/// Without the temperature column A is square and a twist shows in φ' in full: a known
/// 2.5° offset comes back to round-off, and the twist-corrected model reads the
/// validation grooves' directions exactly.
#[test]
fn twist_recovers_a_known_offset() {
    let twist_rad = 2.5f64.to_radians();
    for yaml in [DESIGN, REFERENCE] {
        let start = sensor(yaml, without_temperature);
        let zc = start.section().properties.centroid.y;
        let arms: Vec<Vec<Vec2>> = start
            .nodes()
            .iter()
            .map(|n| n.cores().iter().map(|c| c.lever_arm()).collect())
            .collect();
        // The arms the model holds are the truth here (design or Table II).
        let expected = if yaml == DESIGN {
            design_arms(zc)
        } else {
            table_ii_arms(zc)
        };
        for (a, e) in arms.iter().flatten().zip(expected.iter().flatten()) {
            assert!((a - e).norm() < 1e-12);
        }
        let rows = wavelength_rows(&start, &arms, &fit_grooves(0.0), &alone(twist_rad), 0.0, 0);
        let val = wavelength_rows(
            &start,
            &arms,
            &validation_grooves(0.0),
            &alone(twist_rad),
            0.0,
            0,
        );
        let cal = twist(&start, &jig(&start, rows), Some(&jig(&start, val))).expect("twist");
        for node in &cal.nodes {
            let Fitted::Twist(fit) = &node.fitted else {
                panic!("twist fit")
            };
            assert!(
                (fit.offset_rad - twist_rad).abs() < 1e-9,
                "{}",
                fit.offset_rad
            );
            assert_eq!(fit.grooves, 18);
            assert!((fit.sensitivity - 1.0).abs() < 1e-9);
        }
        let v = cal.validation.expect("validation");
        assert!(
            v.direction_max_rad < 1e-9 && v.curvature_max_per_mm < 1e-12,
            "{v:?}"
        );
        assert!(cal.notes.is_empty(), "{:?}", cal.notes);
    }
}

/// With two cores and the common-mode column, the minimum-norm solution reads most of
/// an out-of-plane component as temperature: a 2.5° twist moves φ' by only
/// K²ℓz²/(1 + K²ℓz²)·2.5° on the symmetric design (first component of the projection of
/// (sin φ, cos φ, 0) onto A's row space, null vector ∝ (1, 0, K ℓz)). The calibrated
/// offset is the model's own φ' (from Aᵀ(AAᵀ)⁻¹ written out), with a note; on Table II
/// without twist it is AA2's projection error, about +0.82° (RM "Known limits").
#[test]
fn twist_with_common_mode_is_the_projection_direction() {
    let twist_rad = 2.5f64.to_radians();
    for (yaml, twisted) in [
        (DESIGN, twist_rad),
        (REFERENCE, 0.0),
        (REFERENCE, twist_rad),
    ] {
        let start = sensor(yaml, |_| {});
        let zc = start.section().properties.centroid.y;
        let arms = if yaml == DESIGN {
            design_arms(zc)
        } else {
            table_ii_arms(zc)
        };
        let rows = wavelength_rows(&start, &arms, &fit_grooves(0.0), &alone(twisted), 0.0, 0);
        let cal = twist(&start, &jig(&start, rows), None).expect("twist");
        for (j, node) in cal.nodes.iter().enumerate() {
            let Fitted::Twist(fit) = &node.fitted else {
                panic!("twist fit")
            };
            let lambda: Vec<f64> = arms[j].iter().map(|a| strain(*a, 1.0, twisted)).collect();
            let b = min_norm(&arms[j], true, &lambda);
            let expected = b[0].atan2(b[1]);
            assert!(
                (fit.offset_rad - expected).abs() < 1e-9,
                "node {j}: {} vs {expected}",
                fit.offset_rad
            );
            if yaml == DESIGN {
                let kz2 = (K_EPS * arms[j][0].y).powi(2);
                assert!((fit.sensitivity - kz2 / (1.0 + kz2)).abs() < 1e-9);
                assert!(fit.offset_rad.to_degrees() < 0.005);
            }
            if yaml == REFERENCE && twisted == 0.0 && j == 1 {
                assert!((fit.offset_rad.to_degrees() - 0.8175).abs() < 1e-3);
            }
            eprintln!(
                "twist common-mode: {} twist {:.1}° node {j}: offset {:.5}°, sensitivity {:.5}",
                start.name(),
                twisted.to_degrees(),
                fit.offset_rad.to_degrees(),
                fit.sensitivity
            );
        }
        assert_eq!(cal.notes.len(), 3, "{:?}", cal.notes);
    }
}

/// 1 pm of noise, no temperature column, design sensor: per groove δ scatters by
/// σ_B1/κ with σ_B1 = σ_Λ·|row 1 of A⁻¹| = σ_Λ·√2/(2 K ℓz) ≈ 1.07e-5, so the mean over
/// the 18 curved grooves by sqrt(Σ 1/κ²)·σ_B1/18 ≈ 2.1e-4 rad. Bound: 5 of those.
#[test]
fn twist_under_noise() {
    let twist_rad = 2.5f64.to_radians();
    let start = sensor(DESIGN, without_temperature);
    let zc = start.section().properties.centroid.y;
    let arms = design_arms(zc);
    let rows = wavelength_rows(&start, &arms, &fit_grooves(0.0), &alone(twist_rad), 1.0, 5);
    let cal = twist(&start, &jig(&start, rows), None).expect("twist");
    let sigma_b1 = strain_noise(1.0) * 2f64.sqrt() / (2.0 * K_EPS * arms[0][0].y);
    let inv: f64 = fit_grooves(0.0)
        .iter()
        .filter(|g| g.groove_deg != 0.0)
        .map(|g| (ARC_MM / g.groove_deg.to_radians()).powi(2))
        .sum();
    let se = inv.sqrt() * sigma_b1 / 18.0;
    for node in &cal.nodes {
        let Fitted::Twist(fit) = &node.fitted else {
            panic!("twist fit")
        };
        let err = (fit.offset_rad - twist_rad).abs();
        assert!(err < 5.0 * se, "{}: error {err:e}, SE {se:e}", node.id);
        eprintln!(
            "twist noise: {} |Δφ_t| = {err:.2e} rad (SE {se:.2e})",
            node.id
        );
    }
}

//! Why Bragg departs from the printed paper at D2 and D3 (docs/reference-model.md): each
//! test shows the printed form failing where the deviation is exact.
#![allow(clippy::needless_range_loop)] // index loops read like the linear algebra they do

mod common;

use bragg_engine::Engine;
use common::*;
use std::f64::consts::PI;

/// Composite 5-point Gauss–Legendre quadrature of f on [a, b] with `m` panels: an
/// integrator independent of the engine's Simpson rule.
fn gauss(f: impl Fn(f64) -> f64, a: f64, b: f64, m: usize) -> f64 {
    let nodes = [
        (0.0, 128.0 / 225.0),
        (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    let h = (b - a) / m as f64;
    (0..m)
        .map(|i| {
            let c = a + (i as f64 + 0.5) * h;
            nodes
                .iter()
                .map(|&(x, w)| w * f(c + 0.5 * h * x))
                .sum::<f64>()
                * 0.5
                * h
        })
        .sum()
}

/// An S-shaped manipulator profile κ(s') = 0.04·(20 − s')/10 + 2e-4·(s' − 20)², which
/// changes sign at s' = 20 mm; θ(s') is its exact integral.
fn s_profile(s: f64) -> f64 {
    0.004 * (20.0 - s) + 2e-4 * (s - 20.0).powi(2)
}
fn s_theta(s: f64) -> f64 {
    0.004 * (20.0 * s - s * s / 2.0) + 2e-4 / 3.0 * ((s - 20.0).powi(3) + 8000.0)
}

#[test]
fn d2_signed_curvature_follows_an_s_shape_where_eq_16_cannot() {
    // Bonded, no offset: s' = L − s and κ_cm = k, so the not-a-knot parabola through the
    // three nodes is the profile itself and the truth is known in closed form.
    let yaml = design_2x2_yaml()
        .replace("mount: tip_fixed_sliding", "mount: bonded")
        .replace("channel_offset_mm: 2.45", "channel_offset_mm: 0.0");
    let s = sensor(&yaml);
    let readings: Vec<(f64, f64)> = s
        .nodes()
        .iter()
        .map(|n| {
            let k = s_profile(35.0 - n.arc_position_mm());
            (k.abs(), if k >= 0.0 { 0.0 } else { PI })
        })
        .collect();
    assert!(readings.iter().any(|r| r.1 == 0.0) && readings.iter().any(|r| r.1 == PI));
    let mut engine = Engine::new(bragg_compile::compile(&s));
    let frame = engine
        .reconstruct(&wavelengths(&s, &readings, 0.0))
        .expect("frame");
    let n = frame.centerline.len();
    let mut worst: f64 = 0.0;
    for (i, p) in frame.centerline.iter().enumerate() {
        let sp = 35.0 * i as f64 / (n - 1) as f64;
        let x = gauss(|u| s_theta(u).sin(), 0.0, sp, 200);
        let y = gauss(|u| s_theta(u).cos(), 0.0, sp, 200);
        worst = worst.max((p[0] - x).hypot(p[1] - y));
    }
    // The quadrature is O(h⁶) (Euler–Maclaurin through the h⁴ term): far below 1e-11 mm
    // even with κ up to 0.16 1/mm here.
    assert!(worst < 1e-11, "D2 reconstruction error {worst:e} mm");

    // Eq. (16) literally: θ from the unsigned curvature, the whole x-integral multiplied
    // by cos φ(s) with φ interpolated through the nodes' directions.
    let arcs: Vec<f64> = s
        .nodes()
        .iter()
        .map(|n| 35.0 - n.arc_position_mm())
        .collect();
    let kappa: Vec<f64> = readings.iter().map(|r| r.0).collect();
    let phi: Vec<f64> = readings.iter().map(|r| r.1).collect();
    let parabola = |ys: &[f64], x: f64| -> f64 {
        // Lagrange form through the three nodes: the not-a-knot spline for n = 3.
        (0..3)
            .map(|i| {
                let mut w = ys[i];
                for j in 0..3 {
                    if j != i {
                        w *= (x - arcs[j]) / (arcs[i] - arcs[j]);
                    }
                }
                w
            })
            .sum()
    };
    let theta = |sp: f64| gauss(|u| parabola(&kappa, u), 0.0, sp, 20);
    let x16 = gauss(|u| theta(u).sin(), 0.0, 35.0, 50) * parabola(&phi, 35.0).cos();
    let x_true = gauss(|u| s_theta(u).sin(), 0.0, 35.0, 200);
    // The printed form misses the tip by a fraction of a millimetre — seven orders of
    // magnitude above D2's round-off.
    assert!(
        (x16 - x_true).abs() > 0.1,
        "eq. (16) tip x {x16} against the true {x_true}: expected a gross error"
    );
}

fn design_2x2_yaml() -> String {
    DESIGN.replace(
        "temperature_compensation: common_mode",
        "temperature_compensation: none",
    )
}

#[test]
fn d3_offset_metric_places_the_nodes_exactly_where_eq_19_is_ill_posed() {
    let s = design_2x2();
    let d = s.manipulator().channel_offset_mm;
    let mut engine = Engine::new(bragg_compile::compile(&s));
    let mut conditions = Vec::new();
    for tip_deg in [0.01_f64, 0.1, 1.0, 10.0, 45.0, 90.0] {
        let kappa = tip_deg.to_radians() / 35.0;
        let w = wavelengths(&s, &constant_curvature_readings(&s, kappa), 0.0);
        let frame = engine.reconstruct(&w).expect("frame");
        let k = kappa / (1.0 - d * kappa); // the sensor's own curvature
        let mut cdm_arcs = Vec::new();
        for (node, state) in s.nodes().iter().zip(&frame.nodes) {
            // The offset curve: ds_cm = (1 + d·k) ds, so s_cm = s·(1 + d·k).
            let s_cm = node.arc_position_mm() * (1.0 + d * k);
            assert!((state.cdm_arc_mm - (35.0 - s_cm)).abs() < 1e-12);
            cdm_arcs.push(s_cm);
        }
        // Eq. (19) works in the distal frame {cm_d}, whose y axis is the tip tangent: the
        // nodes sit at x = (1 − cos κu)/κ, y = sin(κu)/κ. A fit y = f(x) through the tip
        // and the nodes needs f'(0) = ∞ (x grows like u², y like u); a cubic through the
        // four points cannot, and its Vandermonde matrix degrades as the bend vanishes.
        let pts: Vec<(f64, f64)> = std::iter::once(0.0)
            .chain(cdm_arcs.iter().copied())
            .map(|u| ((1.0 - (kappa * u).cos()) / kappa, (kappa * u).sin() / kappa))
            .collect();
        let c = cubic_through(&pts);
        let fprime = |x: f64| c[1] + 2.0 * c[2] * x + 3.0 * c[3] * x * x;
        let arc19 = |x: f64| gauss(|t| (1.0 + fprime(t).powi(2)).sqrt(), 0.0, x, 400);
        let worst = pts[1..]
            .iter()
            .zip(&cdm_arcs)
            .map(|(&(x, _), &u)| (arc19(x) - u).abs())
            .fold(0.0, f64::max);
        // Checked with NumPy/SciPy (numpy.linalg.solve + scipy.integrate.quad): at 90° the
        // fitted arc to AA3 is 46.3 mm against the true 28.1 mm.
        assert!(worst > 1.0, "tip {tip_deg}°: eq. (19) arc error {worst} mm");
        conditions.push(vandermonde_condition(&pts));
    }
    // As the bend vanishes the fit's Vandermonde matrix becomes singular (all nodes
    // crowd onto x ≈ 0): about 1e11 at 0.01°, growing like 1/κ³.
    assert!(
        conditions[0] > 1e10 && conditions[1] > 1e7,
        "{conditions:?}"
    );
    assert!(conditions[0] > 500.0 * conditions[1]);
}

/// Coefficients of the cubic through four points (Gaussian elimination, partial pivoting).
fn cubic_through(p: &[(f64, f64)]) -> [f64; 4] {
    let mut m: Vec<[f64; 5]> = p
        .iter()
        .map(|&(x, y)| [1.0, x, x * x, x * x * x, y])
        .collect();
    for col in 0..4 {
        let pivot = (col..4)
            .max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))
            .unwrap_or(col);
        m.swap(col, pivot);
        for r in col + 1..4 {
            let f = m[r][col] / m[col][col];
            for c in col..5 {
                m[r][c] -= f * m[col][c];
            }
        }
    }
    let mut c = [0.0; 4];
    for r in (0..4).rev() {
        let s: f64 = (r + 1..4).map(|k| m[r][k] * c[k]).sum();
        c[r] = (m[r][4] - s) / m[r][r];
    }
    c
}

/// 1-norm condition number of the 4×4 Vandermonde matrix of the points' x.
fn vandermonde_condition(p: &[(f64, f64)]) -> f64 {
    let v: Vec<[f64; 4]> = p.iter().map(|&(x, _)| [1.0, x, x * x, x * x * x]).collect();
    let norm1 = |m: &[[f64; 4]]| {
        (0..4)
            .map(|c| m.iter().map(|r| r[c].abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    // Inverse column by column with the same elimination.
    let mut inv = vec![[0.0; 4]; 4];
    for col in 0..4 {
        let pts: Vec<(f64, f64)> = (0..4)
            .map(|r| (p[r].0, if r == col { 1.0 } else { 0.0 }))
            .collect();
        let c = cubic_through(&pts);
        for r in 0..4 {
            inv[r][col] = c[r];
        }
    }
    norm1(&v) * norm1(&inv)
}

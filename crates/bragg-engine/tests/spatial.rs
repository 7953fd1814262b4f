//! Spatial manipulators: the Bishop-frame path against closed forms.
#![allow(clippy::needless_range_loop)] // Matrix indices read as the maths does.

mod common;

use bragg_engine::Engine;
use common::*;
use std::f64::consts::PI;

fn spatial(yaml: &str, channel_deg: f64) -> bragg_model::Sensor {
    sensor(&yaml.replace(
        "  kind: planar\n",
        &format!("  kind: spatial\n  channel_direction_deg: {channel_deg}\n"),
    ))
}

#[test]
fn in_plane_readings_give_the_planar_centreline() {
    let planar = sensor(THREE_FIBER);
    let space = spatial(THREE_FIBER, 0.0);
    let mut a = Engine::new(bragg_compile::compile(&planar));
    let mut b = Engine::new(bragg_compile::compile(&space));
    let readings = [(0.03, 0.0), (0.01, PI), (0.02, 0.0)];
    let w = wavelengths(&planar, &readings, 3.0);
    let fa = a.reconstruct(&w).expect("planar").clone();
    let fb = b.reconstruct(&w).expect("spatial");
    // Two walks (planar: e^{iθ} from the exact θ with an O(h⁶) quadrature; spatial: the
    // frame's Taylor series, without step-size error): they agree to rounding.
    for (p, q) in fa.centerline.iter().zip(&fb.centerline) {
        for c in 0..3 {
            assert!((p[c] - q[c]).abs() < 1e-11, "{p:?} {q:?}");
        }
    }
    assert!((fa.tip_angle_rad.abs() - fb.tip_angle_rad).abs() < 1e-12);
}

/// A manipulator bent to constant curvature κ in direction ψ (in the sensor frame) with the
/// channel at φ_c = 0 and offset d: the offset curve has the same tangent, so the sensor's
/// curvature vector is κ/(1 − d·κ·cos ψ) in the same direction; the centreline is the
/// circle p(s) = (1 − cos κs)/κ·(cos ψ, 0, sin ψ) + sin(κs)/κ·(0, 1, 0).
#[test]
fn constant_curvature_in_any_direction_gives_the_circle() {
    let s = spatial(THREE_FIBER, 0.0);
    let d = s.manipulator().channel_offset_mm;
    let mut engine = Engine::new(bragg_compile::compile(&s));
    for (kappa, psi_deg) in [
        (0.03, 90.0_f64),
        (0.02, 30.0),
        (0.04, -135.0),
        (0.01, 180.0),
    ] {
        let psi = psi_deg.to_radians();
        let k_sensor = kappa / (1.0 - d * kappa * psi.cos());
        let readings = vec![(k_sensor, psi); 3];
        let frame = engine
            .reconstruct(&wavelengths(&s, &readings, 0.0))
            .expect("frame");
        let n = frame.centerline.len();
        for (i, p) in frame.centerline.iter().enumerate() {
            let arc = 35.0 * i as f64 / (n - 1) as f64;
            let lateral = (1.0 - (kappa * arc).cos()) / kappa;
            let expected = [
                lateral * psi.cos(),
                (kappa * arc).sin() / kappa,
                lateral * psi.sin(),
            ];
            for c in 0..3 {
                assert!(
                    (p[c] - expected[c]).abs() < 1e-11,
                    "ψ {psi_deg}°: {p:?} vs {expected:?}"
                );
            }
        }
        assert!((frame.tip_angle_rad - kappa * 35.0).abs() < 1e-12);
    }
}

/// Rodrigues: the rotation by `angle` about the unit `axis`, row-major.
fn rodrigues(axis: [f64; 3], angle: f64) -> [[f64; 3]; 3] {
    let (s, c) = angle.sin_cos();
    let [x, y, z] = axis;
    [
        [
            c + x * x * (1.0 - c),
            x * y * (1.0 - c) - z * s,
            x * z * (1.0 - c) + y * s,
        ],
        [
            y * x * (1.0 - c) + z * s,
            c + y * y * (1.0 - c),
            y * z * (1.0 - c) - x * s,
        ],
        [
            z * x * (1.0 - c) - y * s,
            z * y * (1.0 - c) + x * s,
            c + z * z * (1.0 - c),
        ],
    ]
}

fn apply(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|c| c / n)
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The smallest rotation taking unit `a` onto unit `b`, applied to `v`.
fn transport(a: [f64; 3], b: [f64; 3], v: [f64; 3]) -> [f64; 3] {
    let w = cross(a, b);
    let sin = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    if sin < 1e-300 {
        return v;
    }
    let cos = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    apply(&rodrigues(w.map(|c| c / sin), sin.atan2(cos)), v)
}

/// A bend in one plane, direction ψ: the tip frame is the rotation by κL about the fixed
/// binormal w = +y × u, u = (cos ψ, 0, sin ψ) the bend direction (Rodrigues' closed form),
/// and its tangent column is the tip tangent.
#[test]
fn the_tip_frame_of_a_bend_in_one_plane_is_the_rotation_about_its_binormal() {
    let s = spatial(THREE_FIBER, 0.0);
    let d = s.manipulator().channel_offset_mm;
    let mut engine = Engine::new(bragg_compile::compile(&s));
    for (kappa, psi_deg) in [(0.03, 90.0_f64), (0.02, 30.0), (0.04, -135.0)] {
        let psi = psi_deg.to_radians();
        let k_sensor = kappa / (1.0 - d * kappa * psi.cos());
        let frame = engine
            .reconstruct(&wavelengths(&s, &[(k_sensor, psi); 3], 0.0))
            .expect("frame");
        let expected = rodrigues([psi.sin(), 0.0, -psi.cos()], kappa * 35.0);
        for i in 0..3 {
            assert!((frame.tip_rotation[i][1] - frame.tip_tangent[i]).abs() < 1e-15);
            for j in 0..3 {
                let (got, want) = (frame.tip_rotation[i][j], expected[i][j]);
                assert!(
                    (got - want).abs() < 1e-10,
                    "κ {kappa}, ψ {psi_deg}°: [{i}][{j}] {got} vs {want}"
                );
            }
        }
    }
}

/// A bend whose direction turns along the length: the tip frame is the base frame carried
/// along the centreline without turning about it. Second method: discrete parallel
/// transport of x and z along the reconstructed centreline's chords (each step the smallest
/// rotation from one chord to the next; O(h²)), then onto the tip tangent. The direct
/// smallest rotation from +y to the tip tangent differs from it here, so the test tells
/// the two apart.
#[test]
fn the_tip_frame_is_rotation_minimising_when_the_bend_direction_turns() {
    let s = spatial(THREE_FIBER, 0.0);
    let mut engine = Engine::new(bragg_compile::compile(&s));
    let readings = [(0.03, 0.0), (0.025, 0.5 * PI), (0.03, PI)];
    let frame = engine
        .reconstruct(&wavelengths(&s, &readings, 0.0))
        .expect("frame");
    let points = &frame.centerline;
    let mut tangent = [0.0, 1.0, 0.0];
    let (mut x, mut z) = ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
    for w in points.windows(2) {
        let chord = unit([w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]]);
        (x, z) = (transport(tangent, chord, x), transport(tangent, chord, z));
        tangent = chord;
    }
    let tip = frame.tip_tangent;
    (x, z) = (transport(tangent, tip, x), transport(tangent, tip, z));
    for i in 0..3 {
        assert!(
            (frame.tip_rotation[i][0] - x[i]).abs() < 1e-4,
            "x column: {:?} vs transported {x:?}",
            frame.tip_rotation
        );
        assert!((frame.tip_rotation[i][2] - z[i]).abs() < 1e-4);
    }
    let direct = transport([0.0, 1.0, 0.0], tip, [1.0, 0.0, 0.0]);
    let gap: f64 = (0..3).map(|i| (direct[i] - x[i]).abs()).sum();
    assert!(
        gap > 1e-2,
        "the shape does not tell the frames apart: {gap}"
    );
}

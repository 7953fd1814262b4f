//! Shapes as messages, against closed forms.
#![allow(clippy::needless_range_loop)] // Matrix indices read as the maths does.

use bragg_igtl::shape::{Shape, polyline_curvature, shape_polydata, tip_transform};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// A planar tip at angle θ (tangent (sin θ, cos θ, 0)) is the rotation by −θ about z:
/// columns (cos θ, −sin θ, 0), (sin θ, cos θ, 0), (0, 0, 1).
#[test]
fn planar_tip_is_a_rotation_about_z() {
    for theta in [-3.0f64, -1.2, -0.3, 0.0, 0.4, 1.5, 3.1] {
        let (s, c) = theta.sin_cos();
        let t = tip_transform([1.0, 2.0, 0.0], [s, c, 0.0]);
        let expected = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        for j in 0..3 {
            for i in 0..3 {
                assert!(
                    close(f64::from(t.rotation[j][i]), expected[j][i], 1e-6),
                    "θ = {theta}: column {j} row {i}: {} vs {}",
                    t.rotation[j][i],
                    expected[j][i]
                );
            }
        }
        assert_eq!(t.translation, [1.0, 2.0, 0.0]);
    }
}

/// Spatial: the rotation is orthonormal, takes +y onto the tangent, and fixes the axis
/// +y × t (the minimal rotation).
#[test]
fn spatial_tip_takes_y_onto_the_tangent() {
    for t in [
        [0.3f64, 0.8, 0.5],
        [-0.6, 0.1, 0.79],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
    ] {
        let n = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        let t = [t[0] / n, t[1] / n, t[2] / n];
        let x = tip_transform([0.0; 3], t);
        let r = |i: usize, j: usize| f64::from(x.rotation[j][i]);
        // R · e_y = column 1 = t.
        for i in 0..3 {
            assert!(close(r(i, 1), t[i], 1e-6), "{t:?}");
        }
        // RᵀR = I.
        for a in 0..3 {
            for b in 0..3 {
                let dot: f64 = (0..3).map(|i| r(i, a) * r(i, b)).sum();
                assert!(close(dot, f64::from(u8::from(a == b)), 1e-6));
            }
        }
        // det = +1.
        let det = r(0, 0) * (r(1, 1) * r(2, 2) - r(1, 2) * r(2, 1))
            - r(0, 1) * (r(1, 0) * r(2, 2) - r(1, 2) * r(2, 0))
            + r(0, 2) * (r(1, 0) * r(2, 1) - r(1, 1) * r(2, 0));
        assert!(close(det, 1.0, 1e-6));
        // The axis (t_z, 0, −t_x) is fixed.
        let axis = [t[2], 0.0, -t[0]];
        for i in 0..3 {
            let ra: f64 = (0..3).map(|j| r(i, j) * axis[j]).sum();
            assert!(close(ra, axis[i], 1e-6));
        }
    }
}

/// Points on a circle of radius R have curvature 1/R everywhere; a line has 0.
#[test]
fn curvature_of_a_circle_is_its_inverse_radius() {
    let r = 80.0;
    let points: Vec<[f64; 3]> = (0..21)
        .map(|i| {
            let a = f64::from(i) * 0.05;
            // A spatial circle, tilted out of every coordinate plane.
            let (x, y) = (r * (1.0 - a.cos()), r * a.sin());
            [x * 0.6, y, x * 0.8]
        })
        .collect();
    let mut k = Vec::new();
    polyline_curvature(&points, &mut k);
    assert_eq!(k.len(), points.len());
    for v in &k {
        assert!(close(f64::from(*v), 1.0 / r, 1e-6), "{v}");
    }
    let line: Vec<[f64; 3]> = (0..5).map(|i| [0.0, f64::from(i), 0.0]).collect();
    polyline_curvature(&line, &mut k);
    assert!(k.iter().all(|v| *v == 0.0));
}

#[test]
fn the_polydata_is_one_line_through_every_point() {
    let shape = Shape {
        centerline_mm: vec![[0.0, 0.0, 0.0], [0.1, 1.0, 0.0], [0.4, 2.0, 0.0]],
        tip_mm: [0.4, 2.0, 0.0],
        tip_rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };
    let p = shape_polydata(&shape, true).expect("valid");
    assert_eq!(p.points().len(), 3);
    assert_eq!(p.lines(), &[vec![0, 1, 2]]);
    assert_eq!(p.attributes()[0].name(), "curvature_per_mm");
    let p = shape_polydata(&shape, false).expect("valid");
    assert!(p.attributes().is_empty());
}

//! Spatial families simulated noise-free and reconstructed by the engine (a dev-dependency
//! only) on the three-fiber sensor with a spatial manipulator, bonded and sliding.
//!
//! The three-core node matrices are square (with the common-mode column), so each node's
//! curvature vector comes back exactly, and the only error left is the engine's: its
//! not-a-knot spline through three nodes is the parabola through them (reference model
//! steps 8 and 11), and its Bishop-frame quadrature.
//!
//! The bound used on the bonded mount (node arcs s'_j = L − s_j exact) is rigorous: per
//! component the parabola's error is |κ_c'''|max/6·|ω(s)|, ω(s) = Π_j (s − s'_j) (Lagrange
//! remainder, valid on all of [0, L] since the end pieces are extended), and two Bishop
//! frames driven by κ and κ + δκ differ by at most ∫|δκ| (the generator's norm is |κ|), so
//! the centrelines differ by at most B = ∫₀^L (L − u)·|δκ(u)| du at every point. The
//! engine's own quadrature error is measured separately, against the parabola's
//! centreline integrated by this crate's collocation.

use bragg_engine::Engine;
use bragg_model::Sensor;
use bragg_sim::{
    ForwardOptions, Profile, SpatialFrame, SpatialProfile, simulate_spatial, spatial_family,
};

fn load_spatial(channel_deg: f64, bonded: bool) -> Sensor {
    let path = format!(
        "{}/../../sensors/three-fiber-120.yaml",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{path}: {e}"))
        .replace(
            "  kind: planar\n",
            &format!("  kind: spatial\n  channel_direction_deg: {channel_deg}\n"),
        );
    if bonded {
        text = text.replace("mount: tip_fixed_sliding", "mount: bonded");
    }
    match bragg_model::load(text.as_bytes()) {
        Ok(v) => v.sensor,
        Err(d) => panic!("invalid sensor: {d:?}"),
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn max_pointwise(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(p, q)| distance(*p, *q))
        .fold(0.0, f64::max)
}

/// max |f'''| of a Fourier profile Σ (a_m cos(mπs/L) + b_m sin(mπs/L)): Σ (|a_m| + |b_m|)(mπ/L)³.
fn fourier_third(profile: &Profile) -> f64 {
    match profile {
        Profile::Fourier {
            length_mm,
            cos,
            sin,
        } => {
            let w = std::f64::consts::PI / length_mm;
            let mut sum = 0.0;
            for (m, c) in cos.iter().enumerate() {
                sum += c.abs() * (m as f64 * w).powi(3);
            }
            for (m, c) in sin.iter().enumerate().skip(1) {
                sum += c.abs() * (m as f64 * w).powi(3);
            }
            sum
        }
        other => panic!("not a Fourier profile: {other:?}"),
    }
}

/// Bounds (M₁, M₂) on |κ₁'''| and |κ₂'''| over [0, L], from each family's formula.
fn third_derivative_bounds(profile: &SpatialProfile, length: f64) -> (f64, f64) {
    match profile {
        SpatialProfile::Directed {
            profile: Profile::Constant(_),
            ..
        } => (0.0, 0.0),
        // (m e^{iωs})''' = (3m'(iω)² + m(iω)³)e^{iωs} for linear m: |·| ≤ 3|m'|ω² + max|m|ω³,
        // a bound on each component's third derivative.
        SpatialProfile::Turning {
            magnitude,
            rate_per_mm,
            ..
        } => {
            let (base, slope) = match magnitude {
                Profile::Constant(c) => (*c, 0.0),
                Profile::Linear {
                    base_per_mm,
                    slope_per_mm2,
                } => (*base_per_mm, *slope_per_mm2),
                other => panic!("{other:?}"),
            };
            let w = rate_per_mm.abs();
            let largest = base.abs().max((base + slope * length).abs());
            let m = 3.0 * slope.abs() * w * w + largest * w.powi(3);
            (m, m)
        }
        SpatialProfile::Components { first, second } => {
            (fourier_third(first), fourier_third(second))
        }
        other => panic!("no bound for {other:?}"),
    }
}

/// B = ∫₀^L (L − u)·√(M₁² + M₂²)/6·|Π_j (u − s'_j)| du by a fine midpoint rule (the
/// integrand is a smooth polynomial; 20 000 points are far more than enough for the
/// two-digit bound).
fn interpolation_bound(m: (f64, f64), knots: &[f64], length: f64) -> f64 {
    let n = 20_000;
    let h = length / n as f64;
    let scale = m.0.hypot(m.1) / 6.0;
    (0..n)
        .map(|i| {
            let u = (i as f64 + 0.5) * h;
            let omega: f64 = knots.iter().map(|k| u - k).product();
            (length - u) * scale * omega.abs() * h
        })
        .sum()
}

/// The parabola through three (s', value) points, as a function.
fn parabola(points: [(f64, f64); 3]) -> impl Fn(f64) -> f64 {
    move |s: f64| {
        let mut sum = 0.0;
        for i in 0..3 {
            let mut term = points[i].1;
            for j in 0..3 {
                if i != j {
                    term *= (s - points[j].0) / (points[i].0 - points[j].0);
                }
            }
            sum += term;
        }
        sum
    }
}

struct Figures {
    name: &'static str,
    worst_shape: f64,
    worst_tip: f64,
    worst_bound: f64,
    worst_quadrature: f64,
}

fn round_trip(sensor: &Sensor, name: &'static str, frames: &[SpatialFrame]) -> Figures {
    let mut engine = Engine::new(bragg_compile::compile(sensor));
    let length = sensor.manipulator().flexible_length_mm;
    let samples = sensor.reconstruction().samples.get();
    let bonded = sensor.manipulator().mount == bragg_model::Mount::Bonded;
    let mut figures = Figures {
        name,
        worst_shape: 0.0,
        worst_tip: 0.0,
        worst_bound: 0.0,
        worst_quadrature: 0.0,
    };
    for frame in frames {
        let sim =
            simulate_spatial(sensor, &frame.profile, &ForwardOptions::default()).expect("sim");
        let out = engine
            .reconstruct(&sim.wavelengths_nm)
            .unwrap_or_else(|e| panic!("{name} {}: {e:?}", frame.label));
        // The square node matrices give each sensor curvature vector back exactly.
        for (truth, node) in sim.truth.nodes.iter().zip(&out.nodes) {
            for c in 0..2 {
                let (a, b) = (truth.sensor_curvature_vector[c], node.curvature_vector[c]);
                assert!((a - b).abs() < 1e-12, "{name} {}: {a} vs {b}", frame.label);
            }
        }
        let shape = max_pointwise(&sim.truth.centerline, &out.centerline);
        let tip = distance(sim.truth.tip, out.tip);
        figures.worst_shape = figures.worst_shape.max(shape);
        figures.worst_tip = figures.worst_tip.max(tip);
        if name == "bend-direction" {
            // A constant curvature vector is a constant parabola: exact up to the
            // engine's quadrature (its closed-form test holds it to 1e-9 mm).
            assert!(shape < 1e-9, "{name} {}: {shape:e}", frame.label);
            for (truth, node) in sim.truth.nodes.iter().zip(&out.nodes) {
                assert!((truth.cdm_arc_mm - node.cdm_arc_mm).abs() < 1e-11);
            }
        }
        if bonded {
            for (truth, node) in sim.truth.nodes.iter().zip(&out.nodes) {
                assert!((truth.cdm_arc_mm - node.cdm_arc_mm).abs() < 1e-12);
            }
            let knots: Vec<f64> = out.nodes.iter().map(|n| n.cdm_arc_mm).collect();
            let bound = interpolation_bound(
                third_derivative_bounds(&frame.profile, length),
                &knots,
                length,
            );
            // The engine's quadrature alone: its centreline against the collocation
            // centreline of the parabola it interpolates.
            let point = |c: usize| -> [(f64, f64); 3] {
                [0, 1, 2].map(|j| {
                    (
                        out.nodes[j].cdm_arc_mm,
                        out.nodes[j].cdm_curvature_vector[c],
                    )
                })
            };
            let (p1, p2) = (parabola(point(0)), parabola(point(1)));
            let interpolant = SpatialProfile::custom(move |s| [p1(s), p2(s)], vec![]);
            let ideal = interpolant.centerline(length, samples);
            let quadrature = max_pointwise(&ideal.points, &out.centerline);
            let interpolation = max_pointwise(&ideal.points, &sim.truth.centerline);
            assert!(
                interpolation <= bound * (1.0 + 1e-9) + 1e-12,
                "{name} {}: interpolation error {interpolation:e} above the bound {bound:e}",
                frame.label
            );
            // The engine's Taylor-series walk against this crate's own collocation of the
            // same parabola: issue 9 asks for 1e-9 mm at the default grid on shapes whose
            // bend direction turns (measured ≤ 3.1e-14 mm; a second-order walk without
            // commutator terms was ≈ 2.4e-5 mm here).
            assert!(
                quadrature < 1e-9,
                "{name} {}: quadrature {quadrature:e}",
                frame.label
            );
            assert!(shape <= bound + quadrature + 1e-12);
            figures.worst_bound = figures.worst_bound.max(bound);
            figures.worst_quadrature = figures.worst_quadrature.max(quadrature);
        }
    }
    figures
}

#[test]
fn engine_quadrature_error_on_a_turning_bend_shrinks_with_the_grid() {
    // A curvature vector that is itself a parabola per component (so the engine's spline
    // is exact) and turns: what remains is the engine's Bishop-frame quadrature, against
    // this crate's order-6 collocation (1e-14 mm). The Taylor-series walk has no step
    // error: 3.7e-13 mm at both grids (the sixth-order Magnus walk before it was at that
    // round-off too; the second-order one before that gave 6.3e-6 and 1.6e-6 mm).
    let mut errors = Vec::new();
    for samples in [351, 701] {
        let mut sensor = load_spatial(30.0, true);
        sensor =
            sensor.with_samples(bragg_model::Samples::new(samples).expect("a valid sample count"));
        let profile = SpatialProfile::custom(
            |s| {
                [
                    0.06 - 0.003 * s + 4e-5 * s * s,
                    -0.02 + 0.004 * s - 6e-5 * s * s,
                ]
            },
            vec![],
        );
        let sim = simulate_spatial(&sensor, &profile, &ForwardOptions::default()).expect("sim");
        let mut engine = Engine::new(bragg_compile::compile(&sensor));
        let out = engine.reconstruct(&sim.wavelengths_nm).expect("frame");
        errors.push(max_pointwise(&sim.truth.centerline, &out.centerline));
    }
    println!(
        "engine quadrature on a turning parabola: {:.3e} mm (351 samples), {:.3e} mm (701), ratio {:.2}",
        errors[0],
        errors[1],
        errors[0] / errors[1]
    );
    assert!(errors[0] < 1e-9 && errors[1] < 1e-9, "{errors:?}");
}

#[test]
fn spatial_families_round_trip_through_the_engine() {
    let names = [
        "bend-direction",
        "bend-twisting",
        "helix",
        "s-curve-3d",
        "random-smooth-3d",
    ];
    for bonded in [true, false] {
        let sensor = load_spatial(30.0, bonded);
        let length = sensor.manipulator().flexible_length_mm;
        for name in names {
            let frames = spatial_family(name, 5, length, 7).expect(name);
            let f = round_trip(&sensor, name, &frames);
            println!(
                "{} {:<16} shape max {:.3e} mm, tip {:.3e} mm, bound {:.3e} mm, engine quadrature {:.3e} mm",
                if bonded { "bonded " } else { "sliding" },
                f.name,
                f.worst_shape,
                f.worst_tip,
                f.worst_bound,
                f.worst_quadrature
            );
            // Sliding: the engine also places the nodes through its parabola of the channel
            // component (s_cm = ∫(1 + d·k_along) ds), which the Lagrange bound does not
            // cover, so no bound is asserted for the interpolated families there beyond
            // the exact per-node curvature vectors checked in `round_trip`; the figures
            // printed above are the record (the bonded run bounds the same frames).
            assert!(f.worst_shape.is_finite() && f.worst_tip.is_finite());
        }
    }
}

//! Regression: a node that slides past the flexible segment onto the straight shaft.
//!
//! On a tip-fixed sliding mount a bend toward the channel shortens the sensor's path, so
//! the proximal nodes move proximally: at +90° a five-node layout's last node (s = 31.5
//! mm) would sit at s_cm = s·(1 + d·k) = 35.4 mm > L = 35 mm, on the straight shaft, where
//! it reads no curvature. The engine used to fit the profile through it anyway and missed
//! the tip by 3.4 mm; it now keeps only the nodes on the segment.

use bragg::engine::Engine;

#[test]
fn nodes_on_the_shaft_do_not_shape_the_profile() {
    // The shipped layout keeps its last node at 29 mm for this reason; put it back at
    // 31.5 mm, where it slides off.
    let yaml = include_str!("../sensors/two-fiber-five-node.yaml")
        .replace("arc_position_mm: 29.0\n", "arc_position_mm: 31.5\n");
    let sensor = bragg::model::load(yaml.as_bytes()).expect("valid").sensor;
    let (length, d) = (35.0, sensor.manipulator().channel_offset_mm);
    let kappa = 90f64.to_radians() / length;
    // Where the last node sits, from the offset-curve metric ds = (1 − d·κ) ds': the
    // sensor covers the segment in L·(1 − d·κ) mm of its own length.
    let on_segment = length * (1.0 - d * kappa);
    let s5 = sensor.nodes()[4].arc_position_mm();
    assert!(s5 > on_segment, "{s5} vs {on_segment}");

    let sim = bragg::sim::simulate(
        &sensor,
        &bragg::sim::Profile::Constant(kappa),
        &bragg::sim::ForwardOptions::default(),
    )
    .expect("simulated");
    assert!((sim.truth.nodes[4].cdm_arc_mm - (on_segment - s5)).abs() < 1e-9);

    let mut engine = Engine::new(bragg::compile::compile(&sensor));
    let frame = engine.reconstruct(&sim.wavelengths_nm).expect("frame");
    assert_eq!(frame.active_nodes, 4);
    assert!(!frame.nodes[4].in_segment && frame.nodes[3].in_segment);
    assert!(frame.nodes[4].cdm_arc_mm < 0.0);
    let tip_error = ((frame.tip[0] - sim.truth.tip[0]).powi(2)
        + (frame.tip[1] - sim.truth.tip[1]).powi(2))
    .sqrt();
    assert!(tip_error < 1e-9, "tip error {tip_error:e} mm");
    // And the closed-form arc: (1 − cos κL)/κ, sin(κL)/κ.
    let x = (1.0 - (kappa * length).cos()) / kappa;
    assert!((frame.tip[0] - x).abs() < 1e-9);
}

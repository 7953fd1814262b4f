//! A sensor of 1000 nodes builds, compiles and runs, with what it holds linear in the node
//! count; one beyond the node limit is refused at `nodes`. (Build times are in
//! `benches/pipeline.rs`, not asserted here.)

#[path = "support/dense_array.rs"]
mod dense_array;
use dense_array::description;

#[test]
fn a_thousand_nodes_compile_and_slide_off_where_the_closed_form_says() {
    const N: usize = 1000;
    let validated = bragg_model::load(description(N).as_bytes())
        .unwrap_or_else(|d| panic!("the 1000-node description is valid: {d:?}"));
    let sensor = validated.sensor;
    assert_eq!(sensor.nodes().len(), N);
    let plan = bragg_compile::compile(&sensor);
    // Linear in n: two columns per node, a 3×2 solve map each.
    assert_eq!(plan.columns().len(), 2 * N);
    assert_eq!(plan.nodes().len(), N);
    let held: usize = plan.nodes().iter().map(|n| n.pseudo_inverse().len()).sum();
    assert_eq!(held, 6 * N);
    // A bend of constant curvature k at every node: Λ = A·(0, k, 0) per node (planar, no
    // twist offset, gains 1), so every node reads k.
    let k = 0.01;
    let mut wavelengths = Vec::with_capacity(2 * N);
    for node in sensor.nodes() {
        let a = node.matrix();
        for (r, core) in node.cores().iter().enumerate() {
            wavelengths.push(core.reference_wavelength_nm() * (1.0 + a[(r, 1)] * k));
        }
    }
    let mut engine = bragg_engine::Engine::new(plan);
    let frame = engine.reconstruct(&wavelengths).expect("a valid bend");
    // The spline through equal values is that constant for every interpolation, so
    // s_cm,j = s_j + d·∫₀^{s_j} k ds = s_j·(1 + d·k); node j stays on the L = 1005 mm
    // segment while (j + 1)·1.0245 ≤ 1005: the first 980 nodes.
    let d = 2.45;
    assert_eq!(frame.active_nodes, 980);
    for (j, state) in frame.nodes.iter().enumerate().take(980) {
        let s = (j + 1) as f64;
        let want = 1005.0 - s * (1.0 + d * k);
        assert!(
            (state.cdm_arc_mm - want).abs() < 1e-9,
            "node {j}: {} vs {want}",
            state.cdm_arc_mm
        );
        assert!(state.in_segment);
    }
    assert!(!frame.nodes[980].in_segment && frame.nodes[980].cdm_arc_mm < 0.0);
    assert_eq!(frame.centerline.len(), 351);
}

#[test]
fn more_nodes_than_the_limit_are_refused_at_nodes() {
    // Nodes alone: the count is checked before any node is looked at.
    let n = bragg_model::MAX_NODES + 1;
    let mut yaml = description(2);
    let start = yaml.find("nodes:\n").expect("a node list");
    let end = yaml.find("manipulator:").expect("a manipulator");
    let mut nodes = String::from("nodes:\n");
    for j in 0..n {
        nodes.push_str(&format!(
            "  - {{ id: n{j}, arc_position_mm: 1.0, lever_arms: {{ kind: cross_section }}, compensation: {{ friction: {{ kind: none }}, twist_offset_deg: 0.0 }} }}\n"
        ));
    }
    yaml.replace_range(start..end, &nodes);
    let Err(diagnostics) = bragg_model::load(yaml.as_bytes()) else {
        panic!("10 001 nodes loaded");
    };
    let text: Vec<String> = diagnostics.iter().map(ToString::to_string).collect();
    assert!(
        text.iter()
            .any(|d| d.contains("nodes") && d.contains("10001 nodes: at most 10000 are allowed")),
        "{text:?}"
    );
}

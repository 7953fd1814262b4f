//! Frames (docs/reference-model.md, "Units and frames"): how the cross-section frame {n}
//! of a description maps onto the output frame {cm_p}, checked from the physics.
//!
//! The documented mapping: a point (x_n, z_n) of the cross-section sits at output
//! (x, z) = (−x_n, z_n) — {n} is {cm_p} turned half a turn about z, its third axis along
//! the sensor's arc s (toward the base), and a description's drawing (x_mm to the right,
//! z_mm up) is the section seen from the tip looking toward the base. The wavelengths here
//! come from that mapping and the geometry of bending alone — a core is stretched by κ
//! times its distance from the neutral axis away from the centre of curvature — never from
//! the node-matrix formula; the engine must then put the tip where the bend goes.

mod common;

use bragg_desc::Element;
use bragg_engine::Engine;
use bragg_model::Sensor;
use common::{DESIGN, THREE_FIBER, sensor};

/// Where the channel is, as the description names it.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Planar,
    /// `kind: spatial` with this `channel_direction_deg`.
    Spatial(f64),
}

#[derive(Debug, Clone, Copy)]
enum Mount {
    Sliding,
    Bonded,
}

/// A bend of the manipulator toward one output axis: the tip moves that way, and the
/// centre of curvature lies that way from the centreline.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Bend {
    PlusX,
    MinusX,
    PlusZ,
    MinusZ,
}

const BENDS: [Bend; 4] = [Bend::PlusX, Bend::MinusX, Bend::PlusZ, Bend::MinusZ];

impl Bend {
    /// Unit vector (x, z) of the output frame toward the centre of curvature.
    fn toward(self) -> (f64, f64) {
        match self {
            Bend::PlusX => (1.0, 0.0),
            Bend::MinusX => (-1.0, 0.0),
            Bend::PlusZ => (0.0, 1.0),
            Bend::MinusZ => (0.0, -1.0),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Bend::PlusX => "+x",
            Bend::MinusX => "−x",
            Bend::PlusZ => "+z",
            Bend::MinusZ => "−z",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Strain {
    Stretched,
    Compressed,
    /// On the neutral plane of this bend.
    Neutral,
}
use Strain::{Compressed as C, Neutral as N, Stretched as S};

fn classify(strain: f64) -> Strain {
    if strain > 1e-12 {
        S
    } else if strain < -1e-12 {
        C
    } else {
        N
    }
}

/// The documented mapping of a cross-section point onto the output frame's (x, z).
fn to_output((x_n, z_n): (f64, f64)) -> (f64, f64) {
    (-x_n, z_n)
}

/// The description with the manipulator kind and mount replaced.
fn variant(yaml: &str, kind: Kind, mount: Mount) -> String {
    let yaml = match kind {
        Kind::Planar => yaml.to_string(),
        Kind::Spatial(deg) => yaml.replace(
            "  kind: planar",
            &format!("  kind: spatial\n  channel_direction_deg: {deg:?}"),
        ),
    };
    match mount {
        Mount::Sliding => yaml,
        Mount::Bonded => yaml.replace("mount: tip_fixed_sliding", "mount: bonded"),
    }
}

/// Each fiber's core centre relative to the neutral axis, in the section frame {n}, from
/// the description's circles: the neutral axis is the modulus-weighted centroid (solids
/// and cores add E·A, a hole removes its host's).
fn section_lever_arms(yaml: &str) -> Vec<(String, (f64, f64))> {
    let desc = bragg_desc::parse(yaml.as_bytes()).expect("description parses");
    let modulus = |id: &str| -> f64 {
        desc.cross_section
            .elements
            .iter()
            .find_map(|e| match e {
                Element::Solid {
                    id: i,
                    youngs_modulus_gpa,
                    ..
                }
                | Element::Core {
                    id: i,
                    youngs_modulus_gpa,
                    ..
                } if i == id => Some(*youngs_modulus_gpa),
                _ => None,
            })
            .expect("host is a solid")
    };
    let (mut ea, mut eax, mut eaz) = (0.0, 0.0, 0.0);
    for e in &desc.cross_section.elements {
        let (weight, d, c) = match e {
            Element::Solid {
                diameter_mm,
                center,
                youngs_modulus_gpa,
                ..
            }
            | Element::Core {
                diameter_mm,
                center,
                youngs_modulus_gpa,
                ..
            } => (*youngs_modulus_gpa, diameter_mm, center),
            Element::Hole {
                diameter_mm,
                center,
                host,
                ..
            } => (-modulus(host), diameter_mm, center),
            Element::Multicore { .. } => panic!("the frame tests use single-core fibers"),
        };
        let a = weight * std::f64::consts::PI * d * d / 4.0;
        ea += a;
        eax += a * c.x_mm;
        eaz += a * c.z_mm;
    }
    let (xc, zc) = (eax / ea, eaz / ea);
    desc.fibers
        .iter()
        .map(|f| {
            let c = desc
                .cross_section
                .elements
                .iter()
                .find_map(|e| match e {
                    Element::Core { id, center, .. } if f.core.as_ref() == Some(id) => {
                        Some(*center)
                    }
                    _ => None,
                })
                .expect("fiber core");
            (f.id.clone(), (c.x_mm - xc, c.z_mm - zc))
        })
        .collect()
}

/// The output direction (x, z) from the manipulator centreline to the sensor.
fn channel(kind: Kind) -> (f64, f64) {
    match kind {
        Kind::Planar => (1.0, 0.0),
        Kind::Spatial(deg) => (deg.to_radians().cos(), deg.to_radians().sin()),
    }
}

/// Each core's bending strain when the manipulator bends to constant curvature κ toward
/// `bend`: the sensor runs at offset d toward `channel(kind)`, so its centreline is the
/// concentric circle of radius 1/κ − d·(channel · toward) and its curvature
/// κ_s = κ/(1 − d·κ·(channel · toward)); a core at output (x, z) from the sensor's neutral
/// axis, at distance p = (x, z) · toward toward the centre of curvature, has ε = −κ_s·p.
fn core_strains(
    arms: &[(String, (f64, f64))],
    kind: Kind,
    d: f64,
    kappa: f64,
    bend: Bend,
) -> Vec<(String, f64)> {
    let u = bend.toward();
    let c = channel(kind);
    let k_sensor = kappa / (1.0 - d * kappa * (c.0 * u.0 + c.1 * u.1));
    arms.iter()
        .map(|(fiber, arm)| {
            let (x, z) = to_output(*arm);
            (fiber.clone(), -k_sensor * (x * u.0 + z * u.1))
        })
        .collect()
}

/// Wavelengths in the plan's column order (nodes in order, their cores within):
/// λ = λ₀·(1 + K_ε·ε), the same strain at every node (constant curvature).
fn wavelengths(s: &Sensor, strains: &[(String, f64)]) -> Vec<f64> {
    let mut out = Vec::new();
    for node in s.nodes() {
        for core in node.cores() {
            let fiber = &s.fibers()[core.fiber()].id();
            let eps = strains.iter().find(|(f, _)| f == fiber).expect("fiber").1;
            out.push(core.reference_wavelength_nm() * (1.0 + s.optics().strain_coefficient * eps));
        }
    }
    out
}

/// Reconstruct a constant-curvature bend and check the tip against the circle of radius
/// 1/κ toward `bend` (planar: the in-plane part of it, the rest a diagnostic) and each
/// core's strain against `expected` (fiber id, strain), as the engine's own reading
/// implies it too.
fn check(yaml: &str, kind: Kind, mount: Mount, bend: Bend, expected: &[(&str, Strain)]) {
    let text = variant(yaml, kind, mount);
    let s = sensor(&text);
    let arms = section_lever_arms(&text);
    let kappa = 0.02;
    let length = s.manipulator().flexible_length_mm;
    let strains = core_strains(&arms, kind, s.manipulator().channel_offset_mm, kappa, bend);
    let label = format!("{kind:?}, {mount:?} mount, bend toward {}", bend.name());

    // (b) The geometry gives the documented strain signs.
    for &(fiber, want) in expected {
        let eps = strains.iter().find(|(f, _)| f == fiber).expect("fiber").1;
        assert_eq!(
            classify(eps),
            want,
            "{label}: fiber {fiber} should be {want:?}, the bend gives ε = {eps:e}"
        );
    }

    let mut engine = Engine::new(bragg_compile::compile(&s));
    let frame = engine
        .reconstruct(&wavelengths(&s, &strains))
        .unwrap_or_else(|e| panic!("{label}: frame rejected: {e}"));

    // (a) The tip goes where the bend goes: the circle's tip
    // (1 − cos κL)/κ · toward + sin(κL)/κ · ŷ; planar manipulators keep only x.
    let u = bend.toward();
    let lateral = (1.0 - (kappa * length).cos()) / kappa;
    let planar = matches!(kind, Kind::Planar);
    let want = [
        lateral * u.0,
        if planar && u.0 == 0.0 {
            length
        } else {
            (kappa * length).sin() / kappa
        },
        if planar { 0.0 } else { lateral * u.1 },
    ];
    let tip = frame.tip;
    for c in 0..3 {
        assert!(
            (tip[c] - want[c]).abs() < 1e-6,
            "{label}: tip {tip:?}, expected {want:?}"
        );
    }
    let along = tip[0] * u.0 + tip[2] * u.1;
    if planar && u.0 == 0.0 {
        // Out of the plane: a straight centreline, and the out-of-plane diagnostic
        // κ·sin φ has the sign of the bend's z.
        for n in &frame.nodes {
            let out = n.curvature_vector[1];
            assert!(
                out * u.1 > 0.0 && n.curvature_vector[0].abs() < 1e-9,
                "{label}: node curvature vector {:?}",
                n.curvature_vector
            );
        }
    } else {
        assert!(along > 5.0, "{label}: tip {tip:?} does not move that way");
    }

    // The engine's reading, through the node-matrix convention
    // ε = κ'(ℓx cos φ' − ℓz sin φ'), gives back each core's strain.
    for (node, state) in s.nodes().iter().zip(&frame.nodes) {
        let (k, phi) = (state.raw_curvature_per_mm, state.raw_direction_rad);
        for core in node.cores() {
            let fiber = &s.fibers()[core.fiber()].id();
            let l = core.lever_arm();
            let read = k * (l.x * phi.cos() - l.y * phi.sin());
            let truth = strains.iter().find(|(f, _)| f == fiber).expect("fiber").1;
            assert!(
                (read - truth).abs() < 1e-9,
                "{label}, node {}: fiber {fiber} reads ε = {read:e}, geometry {truth:e}",
                node.id()
            );
        }
    }
}

/// three-fiber-120: f1 at section (0.1, 0), f2 at (−0.05, +0.087), f3 at (−0.05, −0.087)
/// about the tube centre, its neutral axis. In the output frame f1 sits at −x, f2 at
/// (+0.05, +0.087), f3 at (+0.05, −0.087).
const THREE_FIBER_TABLE: [(Bend, [(&str, Strain); 3]); 4] = [
    (Bend::PlusX, [("f1", S), ("f2", C), ("f3", C)]),
    (Bend::MinusX, [("f1", C), ("f2", S), ("f3", S)]),
    (Bend::PlusZ, [("f1", N), ("f2", C), ("f3", S)]),
    (Bend::MinusZ, [("f1", N), ("f2", S), ("f3", C)]),
];

#[test]
fn spatial_three_fiber_bends_toward_each_output_axis() {
    for kind in [
        Kind::Spatial(0.0),
        Kind::Spatial(30.0),
        Kind::Spatial(-120.0),
    ] {
        for mount in [Mount::Sliding, Mount::Bonded] {
            for (bend, table) in THREE_FIBER_TABLE {
                check(THREE_FIBER, kind, mount, bend, &table);
            }
        }
    }
}

#[test]
fn planar_three_fiber_bends_toward_x_and_reads_z_out_of_plane() {
    for mount in [Mount::Sliding, Mount::Bonded] {
        for (bend, table) in THREE_FIBER_TABLE {
            check(THREE_FIBER, Kind::Planar, mount, bend, &table);
        }
    }
}

/// The reference design: core-1 (fiber f1) at section (+0.087, 0.15), core-2 (f2) at
/// (−0.087, 0.15), the neutral axis at z_c ≈ 0.0955 on the rod side. Only in-plane bends:
/// two cores and the temperature column cannot read ±z exactly (reference-model limits).
#[test]
fn planar_reference_design_bends_toward_x() {
    for mount in [Mount::Sliding, Mount::Bonded] {
        check(
            DESIGN,
            Kind::Planar,
            mount,
            Bend::PlusX,
            &[("f1", S), ("f2", C)],
        );
        check(
            DESIGN,
            Kind::Planar,
            mount,
            Bend::MinusX,
            &[("f1", C), ("f2", S)],
        );
    }
}

/// Four cores on the section axes: `px` at section +x, `pz` at +z, `mx` at −x, `mz` at −z,
/// about the tube centre (the neutral axis by symmetry).
const FOUR_CORES: &str = r#"
name: four-cores-on-the-axes
sensor_length_mm: 70.0
optics:
  strain_response: { kind: strain_coefficient, strain_coefficient: 0.78 }
  temperature_coefficient_per_k: 6.45e-6
  temperature_compensation: common_mode
cross_section:
  elements:
    - { kind: solid, id: tube, diameter_mm: 0.5, center: { x_mm: 0.0, z_mm: 0.0 }, youngs_modulus_gpa: 2.6 }
    - { kind: hole, id: l-px, diameter_mm: 0.15, center: { x_mm: 0.12, z_mm: 0.0 }, host: tube }
    - { kind: hole, id: l-pz, diameter_mm: 0.15, center: { x_mm: 0.0, z_mm: 0.12 }, host: tube }
    - { kind: hole, id: l-mx, diameter_mm: 0.15, center: { x_mm: -0.12, z_mm: 0.0 }, host: tube }
    - { kind: hole, id: l-mz, diameter_mm: 0.15, center: { x_mm: 0.0, z_mm: -0.12 }, host: tube }
    - { kind: core, id: c-px, diameter_mm: 0.12, center: { x_mm: 0.12, z_mm: 0.0 }, youngs_modulus_gpa: 70.0, host: l-px }
    - { kind: core, id: c-pz, diameter_mm: 0.12, center: { x_mm: 0.0, z_mm: 0.12 }, youngs_modulus_gpa: 70.0, host: l-pz }
    - { kind: core, id: c-mx, diameter_mm: 0.12, center: { x_mm: -0.12, z_mm: 0.0 }, youngs_modulus_gpa: 70.0, host: l-mx }
    - { kind: core, id: c-mz, diameter_mm: 0.12, center: { x_mm: 0.0, z_mm: -0.12 }, youngs_modulus_gpa: 70.0, host: l-mz }
fibers:
  - { id: px, core: c-px, gratings: [ { node: aa1, reference_wavelength_nm: 1530.0, length_mm: 5.0 }, { node: aa2, reference_wavelength_nm: 1540.0, length_mm: 5.0 } ] }
  - { id: pz, core: c-pz, gratings: [ { node: aa1, reference_wavelength_nm: 1532.0, length_mm: 5.0 }, { node: aa2, reference_wavelength_nm: 1542.0, length_mm: 5.0 } ] }
  - { id: mx, core: c-mx, gratings: [ { node: aa1, reference_wavelength_nm: 1534.0, length_mm: 5.0 }, { node: aa2, reference_wavelength_nm: 1544.0, length_mm: 5.0 } ] }
  - { id: mz, core: c-mz, gratings: [ { node: aa1, reference_wavelength_nm: 1536.0, length_mm: 5.0 }, { node: aa2, reference_wavelength_nm: 1546.0, length_mm: 5.0 } ] }
nodes:
  - { id: aa1, arc_position_mm: 5.0, lever_arms: { kind: cross_section }, compensation: { friction: { kind: none }, twist_offset_deg: 0.0 } }
  - { id: aa2, arc_position_mm: 20.0, lever_arms: { kind: cross_section }, compensation: { friction: { kind: none }, twist_offset_deg: 0.0 } }
manipulator:
  kind: planar
  flexible_length_mm: 35.0
  channel_offset_mm: 2.45
  mount: tip_fixed_sliding
"#;

/// The documented rule for the cores on the section axes: a bend toward output +x
/// stretches the core at section +x (it sits at output −x, on the outside) and compresses
/// the one at −x; a bend toward output +z compresses the core at section +z (it sits at
/// output +z, on the inside).
#[test]
fn cores_on_the_section_axes() {
    let table = [
        (Bend::PlusX, [("px", S), ("pz", N), ("mx", C), ("mz", N)]),
        (Bend::MinusX, [("px", C), ("pz", N), ("mx", S), ("mz", N)]),
        (Bend::PlusZ, [("px", N), ("pz", C), ("mx", N), ("mz", S)]),
        (Bend::MinusZ, [("px", N), ("pz", S), ("mx", N), ("mz", C)]),
    ];
    assert_eq!(table.map(|(b, _)| b), BENDS);
    for kind in [Kind::Spatial(0.0), Kind::Spatial(90.0)] {
        for mount in [Mount::Sliding, Mount::Bonded] {
            for (bend, row) in &table {
                check(FOUR_CORES, kind, mount, *bend, row);
            }
        }
    }
    for (bend, row) in &table {
        check(FOUR_CORES, Kind::Planar, Mount::Sliding, *bend, row);
    }
}

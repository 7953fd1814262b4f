//! `manipulator.mechanics` and `interpolation: mechanics`: validation with field paths and
//! places, and the engine's rod fit against the simulator's rod (written apart: the
//! simulator shoots on the load moment with its own Runge–Kutta grid; the engine fits the
//! loads to the node curvatures), through the reference sensor's forward model.

use std::sync::Arc;

use bragg::compile::compile;
use bragg::engine::{Engine, MechanicsStatus};
use bragg::sim::kirchhoff::{Load, LoadedRod, RodSpec};
use bragg::sim::{ForwardOptions, frame_metrics, simulate};

const MECHANICS: &str = include_str!("../sensors/reference-cdm-mechanics.yaml");
const REFERENCE: &str = include_str!("../sensors/reference-cdm.yaml");

fn errors(yaml: &str) -> Vec<(String, String, usize)> {
    match bragg::model::load(yaml.as_bytes()) {
        Ok(_) => Vec::new(),
        Err(d) => d
            .iter()
            .filter(|d| d.is_error())
            .map(|d| {
                (
                    d.path().to_owned(),
                    d.message().to_owned(),
                    d.line().unwrap_or(0),
                )
            })
            .collect(),
    }
}

#[test]
fn the_shipped_mechanics_sensor_validates_and_compiles_its_rod() {
    let s = bragg::model::load(MECHANICS.as_bytes())
        .expect("valid")
        .sensor;
    let m = s.mechanics().expect("mechanics");
    assert_eq!(m.stiffness.len(), 1);
    assert_eq!(m.stiffness[0].bending_stiffness_n_mm2, 500.0);
    let plan = compile(&s);
    let mp = plan.mechanics().expect("a mechanics plan");
    // The cable moment, the tip force, four contact candidates, one distributed load.
    assert_eq!(mp.parameters(), 1 + 1 + 4 + 1);
    assert_eq!(*mp.grid.first().expect("grid"), 0.0);
    assert_eq!(*mp.grid.last().expect("grid"), 35.0);
    assert!(
        mp.grid
            .windows(2)
            .all(|w| w[1] > w[0] && w[1] - w[0] <= 1.0 + 1e-12)
    );
    // The contact candidates at 3, 13, 23, 33 mm are grid points.
    for a in [3.0, 13.0, 23.0, 33.0] {
        assert!(mp.grid.iter().any(|&g| (g - a).abs() < 1e-9), "{a}");
    }
}

#[test]
fn mechanics_interpolation_needs_a_planar_mechanics_section() {
    let without = REFERENCE.replace("interpolation: not_a_knot", "interpolation: mechanics");
    let e = errors(&without);
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!(e[0].0, "reconstruction.interpolation");
    assert!(e[0].1.contains("manipulator.mechanics"), "{}", e[0].1);
    let line = without
        .lines()
        .position(|l| l.contains("interpolation: mechanics"))
        .expect("the line")
        + 1;
    assert_eq!(e[0].2, line);
    let spatial = MECHANICS.replace(
        "  kind: planar ",
        "  kind: spatial\n  channel_direction_deg: 0.0\n ",
    );
    let e = errors(&spatial);
    assert!(
        e.iter()
            .any(|(p, m, _)| p == "manipulator.mechanics" && m.contains("planar")),
        "{e:?}"
    );
}

#[test]
fn bad_mechanics_are_reported_by_field_path() {
    let bad = MECHANICS
        .replace(
            "stiffness: { kind: uniform, bending_stiffness_n_mm2: 500.0 }",
            "stiffness:\n      kind: piecewise\n      pieces:\n        - { from_mm: 1.0, bending_stiffness_n_mm2: 800.0 }\n        - { from_mm: 0.5, bending_stiffness_n_mm2: -1.0 }",
        )
        .replace("cable_offset_mm: 1.5", "cable_offset_mm: 0.0")
        .replace("{ kind: none }     #", "{ kind: exponential, decay_per_mm: -0.1 } #")
        .replace("{ from_mm: 3.0, to_mm: 33.0, sigma_n: 0.4 }", "{ from_mm: 20.0, to_mm: 10.0, sigma_n: 0.4 }")
        .replace("sigma_n_per_mm: 0.012", "sigma_n_per_mm: .nan");
    let paths: Vec<String> = errors(&bad).into_iter().map(|e| e.0).collect();
    let base = "manipulator.mechanics";
    for want in [
        format!("{base}.stiffness.pieces[0].from_mm"),
        format!("{base}.stiffness.pieces[1].from_mm"),
        format!("{base}.stiffness.pieces[1].bending_stiffness_n_mm2"),
        format!("{base}.actuation.cable_offset_mm"),
        format!("{base}.actuation.friction.decay_per_mm"),
        format!("{base}.loads.point_contacts[0].to_mm"),
        format!("{base}.loads.distributed[0].sigma_n_per_mm"),
    ] {
        assert!(paths.contains(&want), "{want} not in {paths:?}");
    }
    let unknown = MECHANICS.replace("kind: uniform,", "kind: uniform, youngs: 3,");
    let e = errors(&unknown);
    assert!(e.iter().any(|(_, m, _)| m.contains("youngs")), "{e:?}");
}

/// A rod the fit can represent exactly (uniform EI as described, no friction, a tip force
/// as the only load) is recovered: the fitted cable moment and tip force are the truth's
/// and the shape follows, far better than the parabola through three nodes.
#[test]
fn the_fit_recovers_a_rod_it_can_represent() {
    let only_tip = MECHANICS
        .replace(
            "      point_contacts:\n        - { from_mm: 3.0, to_mm: 33.0, sigma_n: 0.4 }\n",
            "",
        )
        .replace(
            "      distributed:\n        - { from_mm: 0.0, to_mm: 35.0, sigma_n_per_mm: 0.012 }\n",
            "",
        );
    let sensor = bragg::model::load(only_tip.as_bytes())
        .expect("valid")
        .sensor;
    let baseline = bragg::model::load(REFERENCE.as_bytes())
        .expect("valid")
        .sensor;
    let ei = 500.0;
    let mut engine = Engine::new(compile(&sensor));
    let mut plain = Engine::new(compile(&baseline));
    assert_eq!(
        engine.plan().mechanics().expect("mechanics").parameters(),
        2
    );
    for (moment, force) in [(15.0, -0.3), (-10.0, 0.25), (20.0, 0.2)] {
        let spec = RodSpec {
            length_mm: 35.0,
            stiffness: vec![(0.0, ei)],
            cable_moment_nmm: moment,
            cable_decay_per_mm: 0.0,
            loads: vec![Load::Point {
                arc_mm: 35.0,
                force_n: [force, 0.0],
            }],
        };
        let rod = Arc::new(LoadedRod::solve(spec).expect("solves"));
        let sim = simulate(&baseline, &rod.profile(), &ForwardOptions::default()).expect("sim");
        let frame = engine.reconstruct(&sim.wavelengths_nm).expect("frame");
        assert_eq!(frame.mechanics.status, MechanicsStatus::Fitted);
        // The node curvatures carry the sensor's own model errors (the minimum-norm
        // projection at AA2, ~2·10⁻⁴ relative; node placement from the sensor-arc spline),
        // so the loads agree to a few per cent, not to round-off.
        let fit = &frame.mechanics;
        assert!(
            (fit.cable_moment_nmm - moment).abs() < 0.02 * moment.abs(),
            "{fit:?}"
        );
        assert!((fit.loads[0] - force).abs() < 0.05 * force.abs(), "{fit:?}");
        assert!((fit.cable_tension_n - fit.cable_moment_nmm / 1.5).abs() < 1e-12);
        let t = &sim.truth;
        let m = frame_metrics(&t.centerline, t.tip, &frame.centerline, frame.tip);
        let frame = plain.reconstruct(&sim.wavelengths_nm).expect("frame");
        let p = frame_metrics(&t.centerline, t.tip, &frame.centerline, frame.tip);
        assert!(m.tip_mm < 0.05, "mechanics tip error {} mm", m.tip_mm);
        assert!(
            m.tip_mm < p.tip_mm,
            "{} vs not-a-knot {}",
            m.tip_mm,
            p.tip_mm
        );
    }
}

/// `bragg reconstruct --format jsonl` reports the fit per frame: its status, the cable
/// moment and every load the plan fits, labelled.
#[test]
fn json_lines_carry_the_fitted_loads() {
    let dir = std::env::temp_dir().join(format!("bragg-mechanics-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let frames = dir.join("frames.csv");
    let sensor = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/sensors/reference-cdm-mechanics.yaml"
    );
    let bin = env!("CARGO_BIN_EXE_bragg");
    let sim = std::process::Command::new(bin)
        .args([
            "simulate",
            "--shape",
            "contact-middle",
            "--steps",
            "3",
            "--output",
        ])
        .arg(&frames)
        .arg(sensor)
        .output()
        .expect("simulate");
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let out = std::process::Command::new(bin)
        .args(["reconstruct", sensor])
        .arg(&frames)
        .args(["--format", "jsonl"])
        .output()
        .expect("reconstruct");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("json"))
        .collect();
    assert_eq!(lines.len(), 3);
    for line in &lines {
        let m = &line["mechanics"];
        assert_eq!(m["status"], "fitted", "{m}");
        assert!(m["cable_moment_nmm"].is_f64());
        let loads = m["loads"].as_array().expect("loads");
        // The tip force, four contact candidates on 3–33 mm, one distributed load.
        assert_eq!(loads.len(), 6);
        assert_eq!(loads[0]["kind"], "force_n");
        assert_eq!(loads[0]["from_mm"], 35.0);
        assert_eq!(loads[5]["kind"], "load_n_per_mm");
        assert_eq!(loads[5]["to_mm"], 35.0);
    }
    // The straight frame (the middle of the sweep) needs no load at all.
    assert!(
        lines[1]["mechanics"]["cable_moment_nmm"]
            .as_f64()
            .expect("f64")
            .abs()
            < 1e-6
    );
    let _ = std::fs::remove_dir_all(&dir);
}

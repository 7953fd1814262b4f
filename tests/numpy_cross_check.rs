//! Cross-check of the engine against an independent NumPy/SciPy implementation of the
//! reference model (benches/numpy/pipeline.py, written from docs/reference-model.md
//! alone). The fixtures in tests/fixtures/numpy/ hold frames of wavelengths synthesised
//! from the strain law and what the NumPy pipeline makes of them; see the README there.
//!
//! Two independent implementations of steps 1–13 must agree to round-off: node
//! quantities to 1e-12 (relative for curvatures, absolute in rad and mm), centreline
//! points to 1e-11 mm. Node quantities do agree to round-off (≤ 4e-17 1/mm, 6e-14 rad);
//! the centreline agrees to below 1e-12 mm since the engine's quadrature carries the h⁴
//! Euler–Maclaurin term (O(h⁶); with only the h² term it differed by 9.4e-10 mm — the
//! NumPy pipeline integrates to 1e-14 mm, see benches/numpy/README.md).
//!
//! Round-off-ambiguous cases are compared for what is defined: a node with κ' = 0 has no
//! direction; a node with |cos φ| < 1e-9 (a heated straight sensor, RM D2) may take either
//! friction gain; and φ = ±π are the same direction (angles are compared wrapped).

use std::f64::consts::PI;
use std::fmt::Write as _;

use serde_json::Value;

const REFERENCE: &str = include_str!("../sensors/reference-cdm.yaml");
const FIVE_NODE: &str = include_str!("../sensors/two-fiber-five-node.yaml");
const FRAMES: &str = include_str!("fixtures/numpy/frames.csv");
const EXPECTED: &str = include_str!("fixtures/numpy/expected.json");
const FRAMES_FIVE: &str = include_str!("fixtures/numpy/frames-five-node.csv");
const EXPECTED_FIVE: &str = include_str!("fixtures/numpy/expected-five-node.json");

/// Relative tolerance of curvatures (1/mm), with an absolute floor for values at zero.
const CURVATURE_REL: f64 = 1e-12;
const CURVATURE_FLOOR: f64 = 1e-16;
/// Absolute tolerance of angles, rad.
const ANGLE_ABS: f64 = 1e-12;
/// Absolute tolerance of arc positions, mm.
const ARC_ABS: f64 = 1e-12;
/// Absolute tolerance of centreline points and the tip, mm.
const POINT_ABS: f64 = 1e-11;
/// Absolute tolerance of the tip angle, rad.
const TIP_ANGLE_ABS: f64 = 1e-11;

/// One CSV fixture: column names and frames (wavelengths, nm).
struct Frames {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn parse_csv(text: &str) -> Frames {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(|s| s.trim().to_owned())
        .collect();
    assert_eq!(header[0], "frame", "first column is the frame index");
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        assert_eq!(
            cells.len(),
            header.len(),
            "row {i} has {} cells",
            cells.len()
        );
        assert_eq!(
            cells[0].parse::<usize>().ok(),
            Some(i),
            "frame index of row {i}"
        );
        rows.push(
            cells[1..]
                .iter()
                .map(|c| c.parse::<f64>().expect("wavelength"))
                .collect(),
        );
    }
    Frames {
        columns: header[1..].to_vec(),
        rows,
    }
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}

fn flag(v: &Value, key: &str) -> bool {
    v[key]
        .as_bool()
        .unwrap_or_else(|| panic!("{key} is not a bool in {v}"))
}

/// Difference of two angles wrapped into (−π, π].
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    if d > PI { d - 2.0 * PI } else { d }
}

/// Largest differences seen, and the failures.
#[derive(Default)]
struct Tally {
    worst: Vec<(&'static str, f64)>,
    failures: Vec<String>,
    checks: usize,
}

impl Tally {
    /// Record |got − want| for `what`, failing above `tol`; the difference reported is
    /// the raw one, the tolerance already scaled.
    fn check(
        &mut self,
        what: &'static str,
        context: &str,
        got: f64,
        want: f64,
        diff: f64,
        tol: f64,
    ) {
        self.checks += 1;
        match self.worst.iter_mut().find(|(w, _)| *w == what) {
            Some((_, m)) => *m = m.max(diff),
            None => self.worst.push((what, diff)),
        }
        if !(diff <= tol) {
            self.failures.push(format!(
                "{context}: {what}: engine {got:.17e}, numpy {want:.17e}, |diff| {diff:.3e} > {tol:.1e}"
            ));
        }
    }

    fn curvature(&mut self, what: &'static str, ctx: &str, got: f64, want: f64) {
        let tol = CURVATURE_REL * want.abs().max(CURVATURE_FLOOR / CURVATURE_REL);
        self.check(what, ctx, got, want, (got - want).abs(), tol);
    }

    fn report(&self, name: &str) -> String {
        let mut out = format!("{name}: {} comparisons\n", self.checks);
        for (what, m) in &self.worst {
            let _ = writeln!(out, "  max |diff| {what:<34} {m:.3e}");
        }
        out
    }
}

fn cross_check(name: &str, yaml: &str, csv: &str, json: &str) -> Tally {
    let sensor = match bragg_model::load(yaml.as_bytes()) {
        Ok(v) => v.sensor,
        Err(d) => panic!("{name} does not validate: {d:?}"),
    };
    let plan = bragg_compile::compile(&sensor);
    let gains: Vec<(f64, f64)> = plan
        .nodes
        .iter()
        .map(|n| (n.gain_positive, n.gain_negative))
        .collect();
    let node_ids: Vec<String> = plan.nodes.iter().map(|n| n.id.clone()).collect();
    let samples = plan.samples;
    let mut engine = bragg_engine::Engine::new(plan);

    let frames = parse_csv(csv);
    let expected: Value = serde_json::from_str(json).expect("expected JSON");
    let exp_frames = expected["frames"].as_array().expect("frames");
    assert_eq!(
        frames.rows.len(),
        exp_frames.len(),
        "CSV and JSON frame counts"
    );
    assert!(!frames.rows.is_empty());

    // map the CSV's columns onto the plan's column order, by name
    let plan_columns = engine.plan().columns.clone();
    assert_eq!(frames.columns.len(), plan_columns.len(), "column count");
    let index: Vec<usize> = plan_columns
        .iter()
        .map(|c| {
            frames
                .columns
                .iter()
                .position(|f| f == c)
                .unwrap_or_else(|| panic!("plan column {c} missing from the CSV"))
        })
        .collect();
    assert_eq!(
        expected["samples"].as_u64(),
        Some(samples as u64),
        "sample count"
    );

    let mut t = Tally::default();
    for (row, exp) in frames.rows.iter().zip(exp_frames) {
        let fname = exp["name"].as_str().expect("name").to_owned();
        let wavelengths: Vec<f64> = index.iter().map(|&i| row[i]).collect();
        let frame = match engine.reconstruct(&wavelengths) {
            Ok(f) => f.clone(),
            Err(e) => {
                t.failures.push(format!(
                    "{name} / {fname}: engine rejected the frame: {e:?}"
                ));
                continue;
            }
        };
        let exp_nodes = exp["nodes"].as_array().expect("nodes");
        assert_eq!(frame.nodes.len(), exp_nodes.len());
        for (j, (got, want)) in frame.nodes.iter().zip(exp_nodes).enumerate() {
            assert_eq!(
                want["id"].as_str(),
                Some(node_ids[j].as_str()),
                "node order"
            );
            let ctx = format!("{name} / {fname} / {}", node_ids[j]);
            let kappa_raw = num(want, "kappa_raw_per_mm");
            t.curvature(
                "raw curvature κ' (1/mm)",
                &ctx,
                got.raw_curvature_per_mm,
                kappa_raw,
            );
            if flag(want, "direction_defined") {
                for (what, g, w) in [
                    (
                        "raw direction φ' (rad)",
                        got.raw_direction_rad,
                        num(want, "phi_raw_rad"),
                    ),
                    ("direction φ (rad)", got.direction_rad, num(want, "phi_rad")),
                ] {
                    t.check(what, &ctx, g, w, angle_diff(g, w).abs(), ANGLE_ABS);
                }
            }
            let kappa = num(want, "kappa_per_mm");
            if flag(want, "gain_ambiguous") {
                // either gain is right: cos φ is round-off
                let (cp, cn) = gains[j];
                let d = (got.curvature_per_mm - cp * kappa_raw)
                    .abs()
                    .min((got.curvature_per_mm - cn * kappa_raw).abs());
                let tol = CURVATURE_REL * kappa.abs().max(CURVATURE_FLOOR / CURVATURE_REL);
                t.check(
                    "curvature κ (1/mm)",
                    &ctx,
                    got.curvature_per_mm,
                    kappa,
                    d,
                    tol,
                );
            } else {
                t.curvature("curvature κ (1/mm)", &ctx, got.curvature_per_mm, kappa);
            }
            t.curvature(
                "in-plane curvature k (1/mm)",
                &ctx,
                got.curvature_vector[0],
                num(want, "k_per_mm"),
            );
            let sp = num(want, "s_prime_mm");
            t.check(
                "CDM arc s' (mm)",
                &ctx,
                got.cdm_arc_mm,
                sp,
                (got.cdm_arc_mm - sp).abs(),
                ARC_ABS,
            );
            t.curvature(
                "CDM curvature κ_cm (1/mm)",
                &ctx,
                got.cdm_curvature_vector[0],
                num(want, "kappa_cm_per_mm"),
            );
        }

        let ctx = format!("{name} / {fname}");
        let line = exp["centerline_mm"].as_array().expect("centerline");
        assert_eq!(
            frame.centerline.len(),
            line.len(),
            "{ctx}: centreline length"
        );
        for (i, (p, q)) in frame.centerline.iter().zip(line).enumerate() {
            let (qx, qy) = (q[0].as_f64().expect("x"), q[1].as_f64().expect("y"));
            let d = (p[0] - qx).hypot(p[1] - qy);
            if d > POINT_ABS {
                let c = format!("{ctx} / point {i}");
                t.check("centreline point (mm)", &c, p[0], qx, d, POINT_ABS);
            } else {
                t.check("centreline point (mm)", &ctx, p[0], qx, d, POINT_ABS);
            }
            t.check("centreline z (mm)", &ctx, p[2], 0.0, p[2].abs(), 0.0);
        }
        let tip = &exp["tip_mm"];
        let (tx, ty) = (tip[0].as_f64().expect("x"), tip[1].as_f64().expect("y"));
        let d = (frame.tip[0] - tx).hypot(frame.tip[1] - ty);
        t.check("tip (mm)", &ctx, frame.tip[0], tx, d, POINT_ABS);
        let ta = num(exp, "tip_angle_rad");
        let d = (frame.tip_angle_rad - ta).abs();
        t.check(
            "tip angle (rad)",
            &ctx,
            frame.tip_angle_rad,
            ta,
            d,
            TIP_ANGLE_ABS,
        );
    }
    println!("{}", t.report(name));
    t
}

fn assert_agrees(name: &str, yaml: &str, csv: &str, json: &str) {
    let t = cross_check(name, yaml, csv, json);
    assert!(
        t.failures.is_empty(),
        "{} disagreement(s) with the NumPy pipeline:\n{}\n{}",
        t.failures.len(),
        t.failures
            .iter()
            .take(40)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n"),
        t.report(name)
    );
}

#[test]
fn reference_sensor_agrees_with_numpy() {
    assert_agrees("reference-cdm", REFERENCE, FRAMES, EXPECTED);
}

#[test]
fn five_node_sensor_agrees_with_numpy() {
    assert_agrees("two-fiber-five-node", FIVE_NODE, FRAMES_FIVE, EXPECTED_FIVE);
}

#[test]
fn fixtures_name_their_sensor_and_columns() {
    for (json, sensor, csv) in [
        (EXPECTED, "sensors/reference-cdm.yaml", FRAMES),
        (
            EXPECTED_FIVE,
            "sensors/two-fiber-five-node.yaml",
            FRAMES_FIVE,
        ),
    ] {
        let v: Value = serde_json::from_str(json).expect("JSON");
        assert_eq!(v["sensor"].as_str(), Some(sensor));
        let cols: Vec<&str> = v["columns"]
            .as_array()
            .expect("columns")
            .iter()
            .map(|c| c.as_str().expect("column"))
            .collect();
        assert_eq!(parse_csv(csv).columns, cols);
    }
}

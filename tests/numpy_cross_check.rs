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
const NEEDLE: &str = include_str!("../sensors/needle-three-fiber.yaml");
const FRAMES: &str = include_str!("fixtures/numpy/frames.csv");
const EXPECTED: &str = include_str!("fixtures/numpy/expected.json");
const FRAMES_FIVE: &str = include_str!("fixtures/numpy/frames-five-node.csv");
const EXPECTED_FIVE: &str = include_str!("fixtures/numpy/expected-five-node.json");
const FRAMES_NEEDLE: &str = include_str!("fixtures/numpy/frames-needle.csv");
const EXPECTED_NEEDLE: &str = include_str!("fixtures/numpy/expected-needle.json");
const MCF4: &str = include_str!("../sensors/mcf-4core-catheter.yaml");
const MCF7: &str = include_str!("../sensors/mcf-7core-helical.yaml");
const FRAMES_MCF4: &str = include_str!("fixtures/numpy/frames-mcf4.csv");
const EXPECTED_MCF4: &str = include_str!("fixtures/numpy/expected-mcf4.json");
const FRAMES_MCF4_OPTICS: &str = include_str!("fixtures/numpy/frames-mcf4-core-optics.csv");
const FRAMES_MCF7: &str = include_str!("fixtures/numpy/frames-mcf7-helical.csv");
const EXPECTED_MCF7: &str = include_str!("fixtures/numpy/expected-mcf7-helical.json");
const EXPECTED_MCF7_ZERO: &str = include_str!("fixtures/numpy/expected-mcf7-twist-zero.json");

/// The planar variants: (fixture, base sensor, its frames, text replacements, expected).
/// The replacements are the ones `VARIANTS` in benches/numpy/pipeline.py applies (the
/// JSON records them and `variants_are_the_ones_numpy_reconstructed` compares).
type Variant = (
    &'static str,
    &'static str,
    &'static str,
    &'static [(&'static str, &'static str)],
    &'static str,
);
const VARIANTS: &[Variant] = &[
    (
        "natural",
        REFERENCE,
        FRAMES,
        &[("interpolation", "natural")],
        include_str!("fixtures/numpy/expected-natural.json"),
    ),
    (
        "linear",
        REFERENCE,
        FRAMES,
        &[("interpolation", "linear")],
        include_str!("fixtures/numpy/expected-linear.json"),
    ),
    (
        "constant",
        REFERENCE,
        FRAMES,
        &[("extrapolation", "constant")],
        include_str!("fixtures/numpy/expected-constant.json"),
    ),
    (
        "linear-constant",
        REFERENCE,
        FRAMES,
        &[("interpolation", "linear"), ("extrapolation", "constant")],
        include_str!("fixtures/numpy/expected-linear-constant.json"),
    ),
    (
        "bonded",
        REFERENCE,
        FRAMES,
        &[("mount", "bonded")],
        include_str!("fixtures/numpy/expected-bonded.json"),
    ),
    (
        "no-temperature",
        REFERENCE,
        FRAMES,
        &[("temperature", "none")],
        include_str!("fixtures/numpy/expected-no-temperature.json"),
    ),
    (
        "five-node-natural",
        FIVE_NODE,
        FRAMES_FIVE,
        &[("interpolation", "natural")],
        include_str!("fixtures/numpy/expected-five-node-natural.json"),
    ),
    (
        "five-node-linear-constant",
        FIVE_NODE,
        FRAMES_FIVE,
        &[("interpolation", "linear"), ("extrapolation", "constant")],
        include_str!("fixtures/numpy/expected-five-node-linear-constant.json"),
    ),
];

/// The spatial multicore variants of sensors/mcf-4core-catheter.yaml: (fixture, its
/// frames, text replacements, expected), as `MCF_VARIANTS` in benches/numpy/pipeline.py.
/// `mcf4-core-optics` gives the centre (reference) core its own optics; its K_T changes
/// what that core reads, so its frames are synthesised with it (their own CSV).
type SpatialVariant = (
    &'static str,
    &'static str,
    &'static [(&'static str, &'static str)],
    &'static str,
);
const MCF_VARIANTS: &[SpatialVariant] = &[
    (
        "mcf4-common-mode",
        FRAMES_MCF4,
        &[("reference_temperature", "common_mode")],
        include_str!("fixtures/numpy/expected-mcf4-common-mode.json"),
    ),
    (
        "mcf4-core-optics",
        FRAMES_MCF4_OPTICS,
        &[(
            "c0_optics",
            "{ strain_coefficient: 0.8, temperature_coefficient_per_k: 8.1e-6 }",
        )],
        include_str!("fixtures/numpy/expected-mcf4-core-optics.json"),
    ),
];

/// The sensor text with one text replaced for each change, as benches/numpy/pipeline.py's
/// `variant_yaml` does; each replaced text must occur exactly once: the reference files'
/// `interpolation: not_a_knot`, `extrapolation: extend`, `mount: tip_fixed_sliding` and
/// `temperature_compensation: common_mode` (→ `key: value`), the multicore files'
/// `temperature_compensation: reference_core` (→ `temperature_compensation: value`), and
/// `- core: c0` with its newline (→ the same line and `        optics: value`).
fn variant_yaml(text: &str, changes: &[(&str, &str)]) -> String {
    let mut text = text.to_owned();
    for &(key, value) in changes {
        let (old, new) = match key {
            "interpolation" => (
                "interpolation: not_a_knot",
                format!("interpolation: {value}"),
            ),
            "extrapolation" => ("extrapolation: extend", format!("extrapolation: {value}")),
            "mount" => ("mount: tip_fixed_sliding", format!("mount: {value}")),
            "temperature" => (
                "temperature_compensation: common_mode",
                format!("temperature_compensation: {value}"),
            ),
            "reference_temperature" => (
                "temperature_compensation: reference_core",
                format!("temperature_compensation: {value}"),
            ),
            "c0_optics" => (
                "- core: c0\n",
                format!("- core: c0\n        optics: {value}\n"),
            ),
            "twist" => ("samples: 801 }", format!("samples: 801, twist: {value} }}")),
            other => panic!("no variant key {other}"),
        };
        assert_eq!(text.matches(old).count(), 1, "{old} occurs once");
        text = text.replace(old, &new);
    }
    text
}

/// Relative tolerance of curvatures (1/mm), with an absolute floor for values at zero.
const CURVATURE_REL: f64 = 1e-12;
const CURVATURE_FLOOR: f64 = 1e-16;
/// Absolute floor of the twist rate's tolerance, rad/mm: τ is read through a column
/// ~4·10⁻⁴ of the bending columns' scale (K_ε·r²ω/(1 + r²ω²) for r = 35 µm on a 15 mm
/// pitch), so the solve's row for τ has entries ~400 and an ulp of the wavelength ratios
/// (~1.5·10⁻¹⁶) becomes ~10⁻¹³ rad/mm of round-off in a τ that is zero; the two
/// implementations sum it in different orders.
const TWIST_FLOOR: f64 = 1e-14;
/// Absolute tolerance of angles, rad.
const ANGLE_ABS: f64 = 1e-12;
/// Absolute tolerance of arc positions, mm.
const ARC_ABS: f64 = 1e-12;
/// Absolute tolerance of centreline points and the tip, mm (planar manipulators).
const POINT_ABS: f64 = 1e-11;
/// Absolute tolerance of the tip angle and the tip tangent, rad (planar manipulators).
const TIP_ANGLE_ABS: f64 = 1e-11;
/// Absolute tolerance of centreline points and the tip of planar manipulators whose
/// curvature profile has a kink (linear interpolation: at every node; constant
/// extrapolation: at the end nodes), mm. The NumPy side splits its Gauss–Legendre rule at
/// every breakpoint (1e-14 mm); the engine's end-corrected trapezoidal rule assumes a
/// smooth integrand, and across a jump of κ_cm' its error falls only as h²–h³ (measured
/// on these fixtures at 351 / 701 / 1401 samples: 4.0e-8 / 4.7e-9 / 9.1e-10 mm, converging
/// on the NumPy values). Largest difference now 4.0e-8 mm, inside the reference model's
/// 1e-6 mm.
const KINKED_POINT_ABS: f64 = 1e-7;
/// Absolute tolerance of centreline points and the tip of spatial manipulators, mm.
/// The NumPy side integrates the Bishop frame by Gauss–Legendre collocation to ~1e-12 mm
/// (checked against the closed-form circle and DOP853, benches/numpy/README.md); the
/// engine's Taylor-series walk agrees to 1.6e-12 mm on the needle fixture (random bends
/// whose direction turns between nodes), 2.4e-12 and 6.2e-12 mm on the 4- and 7-core
/// catheters (the sixth-order Magnus walk before it: 7.7e-12 mm on the needle). The
/// second-order walk before that differed by 5.9e-5 mm there (2.3e-4 / 5.9e-5 / 1.5e-5 /
/// 3.7e-6 mm at 166 / 331 / 661 / 1321 samples).
const SPATIAL_POINT_ABS: f64 = 1e-10;
/// Absolute tolerance of the tip tangent and tip angle of spatial manipulators, rad;
/// measured 2.4e-13 (tangent) and 2.2e-13 (angle).
const SPATIAL_TANGENT_ABS: f64 = 1e-11;

/// Tolerances of the centreline, the tip and its tangent for one fixture.
#[derive(Clone, Copy)]
struct ShapeTolerance {
    /// Points and tip, mm.
    point: f64,
    /// Tip tangent and tip angle, rad.
    tangent: f64,
}

const PLANAR: ShapeTolerance = ShapeTolerance {
    point: POINT_ABS,
    tangent: TIP_ANGLE_ABS,
};
const PLANAR_KINKED: ShapeTolerance = ShapeTolerance {
    point: KINKED_POINT_ABS,
    tangent: TIP_ANGLE_ABS,
};
const SPATIAL: ShapeTolerance = ShapeTolerance {
    point: SPATIAL_POINT_ABS,
    tangent: SPATIAL_TANGENT_ABS,
};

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

    /// A component of a curvature vector, relative to the vector's magnitude: the second
    /// component κ sin φ of a near-in-plane bend is a small difference, whose absolute
    /// error is that of κ times the direction's (~1e-14 rad), not its own relative one.
    fn component(&mut self, what: &'static str, ctx: &str, got: f64, want: f64, magnitude: f64) {
        let tol = CURVATURE_REL * magnitude.abs().max(CURVATURE_FLOOR / CURVATURE_REL);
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

fn cross_check(name: &str, yaml: &str, csv: &str, json: &str, tol: ShapeTolerance) -> Tally {
    let sensor = match bragg_model::load(yaml.as_bytes()) {
        Ok(v) => v.sensor,
        Err(d) => panic!("{name} does not validate: {d:?}"),
    };
    let plan = bragg_compile::compile(&sensor);
    let gains: Vec<(f64, f64)> = plan
        .nodes()
        .iter()
        .map(|n| (n.gain_positive(), n.gain_negative()))
        .collect();
    let node_ids: Vec<String> = plan.nodes().iter().map(|n| n.id().to_owned()).collect();
    let samples = plan.samples().get();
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
    let plan_columns = engine.plan().columns();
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

    let spatial = expected["spatial"].as_bool().expect("spatial flag");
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
            let kv = &want["curvature_vector_per_mm"];
            let kcm = &want["cdm_curvature_vector_per_mm"];
            let (k1, k2) = (kv[0].as_f64().expect("k1"), kv[1].as_f64().expect("k2"));
            let (c1, c2) = (kcm[0].as_f64().expect("c1"), kcm[1].as_f64().expect("c2"));
            t.component(
                "second curvature component κ sin φ (1/mm)",
                &ctx,
                got.curvature_vector[1],
                k2,
                k1.hypot(k2),
            );
            t.component(
                "second CDM curvature component (1/mm)",
                &ctx,
                got.cdm_curvature_vector[1],
                c2,
                c1.hypot(c2),
            );
            // B3 = K_T·ΔT (0 without the temperature column); fixtures written before
            // the key existed do not carry it
            if let Some(b3) = want.get("temperature_term").and_then(Value::as_f64) {
                t.curvature(
                    "temperature term B3 = K_T·ΔT",
                    &ctx,
                    got.temperature_term,
                    b3,
                );
            }
            // τ and the accumulated twist ψ (0 where the twist is not estimated)
            if let Some(tau) = want.get("twist_rate_rad_per_mm").and_then(Value::as_f64) {
                let got = got.twist_rate_rad_per_mm;
                let tol = CURVATURE_REL * tau.abs().max(TWIST_FLOOR / CURVATURE_REL);
                t.check(
                    "twist rate τ (rad/mm)",
                    &ctx,
                    got,
                    tau,
                    (got - tau).abs(),
                    tol,
                );
            }
            if let Some(psi) = want.get("twist_angle_rad").and_then(Value::as_f64) {
                t.check(
                    "twist angle ψ (rad)",
                    &ctx,
                    got.twist_angle_rad,
                    psi,
                    (got.twist_angle_rad - psi).abs(),
                    ANGLE_ABS,
                );
            }
        }

        let ctx = format!("{name} / {fname}");
        let line = exp["centerline_mm"].as_array().expect("centerline");
        assert_eq!(
            frame.centerline.len(),
            line.len(),
            "{ctx}: centreline length"
        );
        let (point_tol, tangent_tol) = (tol.point, tol.tangent);
        let (point_what, tangent_what) = if spatial {
            ("spatial centreline point (mm)", "spatial tip tangent (rad)")
        } else {
            ("centreline point (mm)", "tip tangent (rad)")
        };
        let xyz = |q: &Value| -> [f64; 3] {
            let c = |i: usize| q.get(i).map_or(0.0, |v| v.as_f64().expect("coordinate"));
            [c(0), c(1), c(2)]
        };
        let dist = |p: &[f64; 3], q: &[f64; 3]| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        };
        for (i, (p, q)) in frame.centerline.iter().zip(line).enumerate() {
            let q = xyz(q);
            let d = dist(p, &q);
            if d > point_tol {
                let c = format!("{ctx} / point {i}");
                t.check(point_what, &c, p[0], q[0], d, point_tol);
            } else {
                t.check(point_what, &ctx, p[0], q[0], d, point_tol);
            }
            if !spatial {
                t.check("centreline z (mm)", &ctx, p[2], 0.0, p[2].abs(), 0.0);
            }
        }
        let tip = xyz(&exp["tip_mm"]);
        let d = dist(&frame.tip, &tip);
        let tip_what = if spatial {
            "spatial tip (mm)"
        } else {
            "tip (mm)"
        };
        t.check(tip_what, &ctx, frame.tip[0], tip[0], d, point_tol);
        let tangent = xyz(&exp["tip_tangent"]);
        let d = dist(&frame.tip_tangent, &tangent);
        t.check(
            tangent_what,
            &ctx,
            frame.tip_tangent[0],
            tangent[0],
            d,
            tangent_tol,
        );
        let ta = num(exp, "tip_angle_rad");
        let d = (frame.tip_angle_rad - ta).abs();
        let angle_what = if spatial {
            "spatial tip angle (rad)"
        } else {
            "tip angle (rad)"
        };
        t.check(angle_what, &ctx, frame.tip_angle_rad, ta, d, tangent_tol);
    }
    println!(
        "{}  (shape tolerances: points {:.0e} mm, tangent {:.0e} rad)",
        t.report(name).trim_end(),
        tol.point,
        tol.tangent
    );
    t
}

fn assert_agrees(name: &str, yaml: &str, csv: &str, json: &str, tol: ShapeTolerance) {
    let t = cross_check(name, yaml, csv, json, tol);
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
    assert_agrees("reference-cdm", REFERENCE, FRAMES, EXPECTED, PLANAR);
}

#[test]
fn five_node_sensor_agrees_with_numpy() {
    assert_agrees(
        "two-fiber-five-node",
        FIVE_NODE,
        FRAMES_FIVE,
        EXPECTED_FIVE,
        PLANAR,
    );
}

#[test]
fn spatial_bonded_needle_agrees_with_numpy() {
    assert_agrees(
        "needle-three-fiber",
        NEEDLE,
        FRAMES_NEEDLE,
        EXPECTED_NEEDLE,
        SPATIAL,
    );
}

#[test]
fn multicore_catheter_agrees_with_numpy() {
    assert_agrees(
        "mcf-4core-catheter",
        MCF4,
        FRAMES_MCF4,
        EXPECTED_MCF4,
        SPATIAL,
    );
}

#[test]
fn helical_multicore_agrees_with_numpy() {
    // The shipped sensor estimates the twist at every node (`twist: auto`); among the
    // frames, three of a twisting fiber.
    assert_agrees(
        "mcf-7core-helical",
        MCF7,
        FRAMES_MCF7,
        EXPECTED_MCF7,
        SPATIAL,
    );
}

#[test]
fn helical_multicore_read_without_twist_agrees_with_numpy() {
    // The same frames with the twist assumed zero: both implementations misread the
    // twisting frames alike (and `expected-mcf7-twist-zero.json` records the change).
    let v: Value = serde_json::from_str(EXPECTED_MCF7_ZERO).expect("JSON");
    assert_eq!(v["variant"]["changes"]["twist"].as_str(), Some("zero"));
    let yaml = variant_yaml(MCF7, &[("twist", "zero")]);
    assert_agrees(
        "mcf7-twist-zero",
        &yaml,
        FRAMES_MCF7,
        EXPECTED_MCF7_ZERO,
        SPATIAL,
    );
}

#[test]
fn multicore_variants_agree_with_numpy() {
    for &(name, csv, changes, json) in MCF_VARIANTS {
        let yaml = variant_yaml(MCF4, changes);
        assert_agrees(name, &yaml, csv, json, SPATIAL);
    }
}

#[test]
fn planar_variants_agree_with_numpy() {
    let mut failed = Vec::new();
    for &(name, base, csv, changes, json) in VARIANTS {
        let yaml = variant_yaml(base, changes);
        // linear interpolation and constant extrapolation put kinks in κ_cm(s')
        let kinked = changes
            .iter()
            .any(|&(k, v)| (k, v) == ("interpolation", "linear") || k == "extrapolation");
        let tol = if kinked { PLANAR_KINKED } else { PLANAR };
        let t = cross_check(name, &yaml, csv, json, tol);
        if !t.failures.is_empty() {
            failed.push(format!(
                "{name}: {} disagreement(s):\n{}",
                t.failures.len(),
                t.failures
                    .iter()
                    .take(20)
                    .cloned()
                    .collect::<Vec<_>>()
                    .join("\n")
            ));
        }
    }
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

#[test]
fn variants_are_the_ones_numpy_reconstructed() {
    for &(name, base, _, changes, json) in VARIANTS {
        let v: Value = serde_json::from_str(json).expect("JSON");
        let recorded = v["variant"]["changes"]
            .as_object()
            .expect("variant changes");
        assert_eq!(recorded.len(), changes.len(), "{name}");
        for &(key, value) in changes {
            assert_eq!(recorded[key].as_str(), Some(value), "{name}: {key}");
        }
        let sensor = v["sensor"].as_str().expect("sensor");
        let want = if std::ptr::eq(base, REFERENCE) {
            "sensors/reference-cdm.yaml"
        } else {
            "sensors/two-fiber-five-node.yaml"
        };
        assert_eq!(sensor, want, "{name}");
        // the variant really differs from its base, and still validates
        let yaml = variant_yaml(base, changes);
        assert_ne!(yaml, base);
        assert!(bragg_model::load(yaml.as_bytes()).is_ok(), "{name}");
    }
    for &(name, csv, changes, json) in MCF_VARIANTS {
        let v: Value = serde_json::from_str(json).expect("JSON");
        let recorded = v["variant"]["changes"]
            .as_object()
            .expect("variant changes");
        assert_eq!(recorded.len(), changes.len(), "{name}");
        for &(key, value) in changes {
            assert_eq!(recorded[key].as_str(), Some(value), "{name}: {key}");
        }
        assert_eq!(
            v["sensor"].as_str(),
            Some("sensors/mcf-4core-catheter.yaml"),
            "{name}"
        );
        let cols: Vec<&str> = v["columns"]
            .as_array()
            .expect("columns")
            .iter()
            .map(|c| c.as_str().expect("column"))
            .collect();
        assert_eq!(parse_csv(csv).columns, cols, "{name}");
        let yaml = variant_yaml(MCF4, changes);
        assert_ne!(yaml, MCF4);
        assert!(bragg_model::load(yaml.as_bytes()).is_ok(), "{name}");
    }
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
        (
            EXPECTED_NEEDLE,
            "sensors/needle-three-fiber.yaml",
            FRAMES_NEEDLE,
        ),
        (
            EXPECTED_MCF4,
            "sensors/mcf-4core-catheter.yaml",
            FRAMES_MCF4,
        ),
        (EXPECTED_MCF7, "sensors/mcf-7core-helical.yaml", FRAMES_MCF7),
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

//! `bragg compare`, end to end through the binary: the JSON contract for every layout ×
//! case, an exact noise-free round trip on the 2×2 design sensor, temperature separated
//! exactly by three cores and only approximately by two, a layout that cannot carry a case
//! saying so, the markdown and CSV tables' shapes, the length-scaling note and the SVG.
//!
//! Expected numbers come from the contract and the reference model (a square node matrix
//! inverts the forward model exactly; docs/reference-model.md gives the reference's
//! temperature leakage), never from the program's own output. Suites are kept tiny
//! (`--cases constant --steps 3 --trials 3`) so the file runs in seconds in debug.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_bragg");

fn repo(relative: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(relative)
        .to_str()
        .expect("UTF-8 repository path")
        .to_owned()
}

/// A fresh path in this test binary's scratch directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("compare_cli");
    std::fs::create_dir_all(&dir).expect("create the scratch directory");
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

/// A shipped sensor with textual substitutions, written to the scratch directory.
fn variant(sensor: &str, name: &str, replacements: &[(&str, &str)]) -> String {
    let mut text = std::fs::read_to_string(repo(sensor)).expect("read the sensor");
    for (from, to) in replacements {
        assert!(text.contains(from), "{sensor} has no `{from}`");
        text = text.replace(from, to);
    }
    let path = scratch(name);
    std::fs::write(&path, text).expect("write the variant");
    path.to_str().expect("UTF-8 scratch path").to_owned()
}

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

fn bragg(args: &[&str]) -> Run {
    let output = Command::new(BIN).args(args).output().expect("run bragg");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "bragg panicked:\n{stderr}");
    Run {
        code: output.status.code().expect("bragg exited normally"),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr,
    }
}

fn compare_json(args: &[&str]) -> Value {
    let mut all = vec!["compare"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--format", "json"]);
    let run = bragg(&all);
    assert_eq!(run.code, 0, "{}", run.stderr);
    serde_json::from_str(&run.stdout).expect("one JSON object")
}

fn number(value: &Value, key: &str) -> f64 {
    value[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {value}"))
}

const LAYOUT_KEYS: [&str; 26] = [
    "sensor",
    "file",
    "length_mm",
    "nodes",
    "cores",
    "strain_limit_curvature_per_mm",
    "strain_limit_manipulator_curvature_per_mm",
    "spatial",
    "worst_condition_number",
    "worst_scaled_condition_number",
    "noise_gain",
    "cases_carried",
    "worst_bias_tip_mean_mm",
    "worst_bias_tip_case",
    "worst_bias_shape_max_mm",
    "worst_bias_shape_case",
    "temperature_gradient_leakage_per_mm_k",
    "temperature_gradient_tip_mm_per_k",
    "temperature_gradient",
    "us_per_frame",
    "peak_strain_percent_of_limit",
    "temperature_leakage_per_mm_k",
    "temperature_tip_mm_per_k",
    "noise_tip_std_mm_per_pm",
    "predicted_tip_std_mm_per_pm",
    "cases",
];

const CASE_KEYS: [&str; 13] = [
    "case",
    "status",
    "frames",
    "trials",
    "shape_mean_mm",
    "shape_max_mm",
    "tip_mean_mm",
    "tip_max_mm",
    "tip_noise_std_mm",
    "predicted_tip_noise_std_mm",
    "strain_percent_of_limit",
    "noise_free_tip_mean_mm",
    "noise_free_shape_max_mm",
];

#[test]
fn json_contract_for_every_layout_and_case() {
    let sensors = [
        repo("sensors/reference-cdm.yaml"),
        repo("sensors/reference-cdm-design.yaml"),
        repo("sensors/three-fiber-120.yaml"),
        repo("sensors/two-fiber-five-node.yaml"),
    ];
    let mut args: Vec<&str> = sensors.iter().map(String::as_str).collect();
    args.extend_from_slice(&[
        "--cases",
        "constant,contact-distal",
        "--steps",
        "3",
        "--trials",
        "3",
    ]);
    let report = compare_json(&args);
    let layouts = report["layouts"].as_array().expect("layouts");
    assert_eq!(layouts.len(), 4);
    let names: Vec<&str> = layouts
        .iter()
        .map(|l| l["sensor"].as_str().expect("sensor name"))
        .collect();
    assert_eq!(
        names,
        [
            "reference-cdm",
            "reference-cdm-design",
            "three-fiber-120",
            "two-fiber-five-node"
        ]
    );
    for layout in layouts {
        for key in LAYOUT_KEYS {
            assert!(
                layout.get(key).is_some(),
                "layout without `{key}`: {layout}"
            );
        }
        for key in [
            "strain_limit_curvature_per_mm",
            "worst_condition_number",
            "us_per_frame",
            "temperature_leakage_per_mm_k",
            "noise_tip_std_mm_per_pm",
            "predicted_tip_std_mm_per_pm",
        ] {
            assert!(number(layout, key) >= 0.0, "{key}");
        }
        assert!(number(layout, "worst_condition_number") >= 1.0);
        assert!(number(layout, "worst_scaled_condition_number") >= 1.0);
        let cases = layout["cases"].as_array().expect("cases");
        let case_names: Vec<&str> = cases
            .iter()
            .map(|c| c["case"].as_str().expect("case name"))
            .collect();
        assert_eq!(case_names, ["constant", "contact-distal"]);
        // The reference layouts carry both cases.
        if layout["sensor"]
            .as_str()
            .is_some_and(|n| n.starts_with("reference"))
        {
            assert!(cases.iter().all(|c| c["status"] == "ok"), "{layout}");
        }
        for case in cases {
            for key in CASE_KEYS {
                assert!(case.get(key).is_some(), "case without `{key}`: {case}");
            }
            assert_eq!(case["frames"], 3);
            let status = case["status"].as_str().expect("status");
            if status != "ok" {
                // The contract allows it (e.g. a node that slides off the segment).
                assert!(status.starts_with("cannot carry: "), "{case}");
                assert!(case["tip_mean_mm"].is_null(), "{case}");
                continue;
            }
            assert_eq!(case["trials"], 3);
            let (mean, max) = (number(case, "tip_mean_mm"), number(case, "tip_max_mm"));
            assert!(0.0 <= mean && mean <= max, "{case}");
            assert!(number(case, "shape_mean_mm") <= number(case, "shape_max_mm"));
        }
    }
    // The per-layout strain limit is the model's smallest node limit (`bragg check`).
    let check = bragg(&["check", &sensors[0], "--format", "json"]);
    let checked: Value = serde_json::from_str(&check.stdout).expect("check JSON");
    let smallest = checked["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .map(|n| number(n, "max_curvature_per_mm"))
        .fold(f64::INFINITY, f64::min);
    assert_eq!(
        number(&layouts[0], "strain_limit_curvature_per_mm"),
        smallest
    );
}

#[test]
fn noise_free_constant_round_trips_on_a_2x2_sensor() {
    let sensor = variant(
        "sensors/reference-cdm-design.yaml",
        "design-2x2.yaml",
        &[(
            "temperature_compensation: common_mode",
            "temperature_compensation: none",
        )],
    );
    let report = compare_json(&[&sensor, "--cases", "constant", "--noise-pm", "0"]);
    let case = &report["layouts"][0]["cases"][0];
    assert_eq!(case["status"], "ok", "{case}");
    assert_eq!(case["trials"], 1, "σ = 0 needs one trial");
    for key in ["shape_mean_mm", "shape_max_mm", "tip_mean_mm", "tip_max_mm"] {
        assert!(number(case, key) < 1e-6, "{key}: {case}");
    }
    // No noise level above 0: no noise figure.
    assert!(report["layouts"][0]["noise_tip_std_mm_per_pm"].is_null());
}

#[test]
fn three_cores_separate_temperature_two_do_not() {
    let report = compare_json(&[
        &repo("sensors/reference-cdm.yaml"),
        &repo("sensors/three-fiber-120.yaml"),
        "--cases",
        "constant",
        "--steps",
        "1",
        "--trials",
        "2",
        "--temperature-k",
        "10,-5",
    ]);
    let reference = &report["layouts"][0];
    let three = &report["layouts"][1];
    // Square 3×3 node matrices invert ΔT exactly (round-off only).
    let exact = number(three, "temperature_leakage_per_mm_k");
    assert!(exact < 1e-9, "three-fiber leakage {exact}");
    assert!(number(three, "temperature_tip_mm_per_k") < 1e-9);
    // docs/reference-model.md: +10 K reads as ≈ 8.5e-6 1/mm of out-of-plane curvature
    // per node (raw), i.e. ≈ 8.5e-7 1/(mm·K), times the friction gain (≤ 1.024).
    let leak = number(reference, "temperature_leakage_per_mm_k");
    assert!(
        (7.5e-7..=9.5e-7).contains(&leak),
        "reference leakage {leak}"
    );
    assert!(leak > 1e6 * exact.max(1e-18));
    let per_dt = reference["temperature"].as_array().expect("per ΔT");
    assert_eq!(per_dt.len(), 2);
    assert_eq!(per_dt[1]["temperature_k"], -5.0);
}

/// Monte-Carlo trials per frame and frames of the spread check below.
const MC_TRIALS: usize = 200;
const MC_FRAMES: usize = 3;

/// The tolerance of the Monte-Carlo spread against the linearised one, from the sampling
/// error of the estimate rather than a round number.
///
/// Per frame the tip spread is the population variance (÷ n) of `MC_TRIALS` reconstructed
/// tips about their mean, and the reported figure the RMS over `MC_FRAMES` frames: a
/// variance estimate with ν = MC_FRAMES·(MC_TRIALS − 1) degrees of freedom. For Gaussian
/// draws a variance estimated from ν degrees of freedom has relative standard error
/// √(2/ν), so its square root (the std) has ≈ √(1/(2ν)); the tip covariance's trace
/// (x and y) has at most that relative error (the sum of two independent χ² terms is
/// relatively tighter than one). Allowed: 4 of those standard errors, plus the bias of
/// the ÷ n estimator, 1 − √((n − 1)/n), plus 0.5 % for the linearisation itself: σ ≤ 2 pm
/// is ~1.7·10⁻⁶ of strain against bends of ~10⁻³, so the second-order terms the
/// prediction leaves out are far below that.
fn mc_tolerance() -> f64 {
    let n = MC_TRIALS as f64;
    let dof = MC_FRAMES as f64 * (n - 1.0);
    4.0 * (1.0 / (2.0 * dof)).sqrt() + (1.0 - ((n - 1.0) / n).sqrt()) + 0.005
}

#[test]
fn monte_carlo_tip_spread_matches_the_linearised_prediction() {
    let (steps, trials) = (MC_FRAMES.to_string(), MC_TRIALS.to_string());
    let report = compare_json(&[
        &repo("sensors/reference-cdm.yaml"),
        &repo("sensors/three-fiber-120.yaml"),
        "--cases",
        "constant",
        "--steps",
        &steps,
        "--trials",
        &trials,
        "--noise-pm",
        "2,1",
    ]);
    let tolerance = mc_tolerance();
    // ν = 597: 4 × 2.89 % + 0.25 % + 0.5 %, about 12.3 % (400 trials would give 8.8 %
    // at twice the run time of this debug-built test).
    assert!((0.12..0.125).contains(&tolerance), "{tolerance}");
    for layout in report["layouts"].as_array().expect("layouts") {
        let levels = layout["noise"].as_array().expect("per noise level");
        assert_eq!(levels.len(), 2);
        for level in levels {
            let mc = number(level, "tip_std_mm_per_pm");
            let predicted = number(level, "predicted_tip_std_mm_per_pm");
            assert!(predicted > 0.0, "{level}");
            assert!(
                (mc / predicted - 1.0).abs() < tolerance,
                "{level}: off by more than {tolerance}"
            );
            assert_eq!(level["frames"], MC_FRAMES);
        }
        // The headline is the largest over the levels; the case's spread is at the first.
        let headline = number(layout, "predicted_tip_std_mm_per_pm");
        let largest = levels
            .iter()
            .map(|l| number(l, "predicted_tip_std_mm_per_pm"))
            .fold(0.0, f64::max);
        assert_eq!(headline, largest);
        let case = &layout["cases"][0];
        assert_eq!(
            number(case, "predicted_tip_noise_std_mm"),
            number(&levels[0], "predicted_tip_std_mm")
        );
    }
}

#[test]
fn a_layout_that_cannot_carry_a_case_says_so() {
    let tiny = variant(
        "sensors/reference-cdm-design.yaml",
        "tiny-strain-limit.yaml",
        &[("strain_limit_percent: 1.5", "strain_limit_percent: 0.01")],
    );
    let args = [
        tiny.as_str(),
        "--cases",
        "constant",
        "--steps",
        "3",
        "--trials",
        "3",
    ];
    let report = compare_json(&args);
    let case = &report["layouts"][0]["cases"][0];
    let status = case["status"].as_str().expect("status");
    assert!(status.starts_with("cannot carry: "), "{status}");
    assert!(status.contains("strain"), "{status}");
    for key in ["shape_mean_mm", "shape_max_mm", "tip_mean_mm", "tip_max_mm"] {
        assert!(case[key].is_null(), "{key} should be null: {case}");
    }
    assert!(number(case, "strain_percent_of_limit") > 100.0);
    let mut md_args = vec!["compare"];
    md_args.extend_from_slice(&args);
    let md = bragg(&md_args);
    assert_eq!(md.code, 0, "{}", md.stderr);
    assert!(
        md.stdout.contains("| constant | cannot carry: "),
        "{}",
        md.stdout
    );
}

/// Data rows of the markdown table under `## {title}`, each split into its cells.
fn md_table<'a>(text: &'a str, title: &str) -> Vec<Vec<&'a str>> {
    let start = text
        .find(&format!("## {title}"))
        .unwrap_or_else(|| panic!("no table `{title}` in\n{text}"));
    let rows: Vec<Vec<&str>> = text[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.trim_matches('|').split(" | ").map(str::trim).collect())
        .collect();
    let width = rows[0].len();
    for row in &rows {
        assert_eq!(row.len(), width, "ragged row {row:?} in `{title}`");
    }
    assert!(
        rows[1].iter().all(|c| c.starts_with("---")),
        "{:?}",
        rows[1]
    );
    rows[2..].to_vec()
}

/// Fields of one CSV line (RFC 4180 quoting).
fn csv_fields(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                chars.next();
                fields.last_mut().expect("a field").push('"');
            }
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(String::new()),
            c => fields.last_mut().expect("a field").push(c),
        }
    }
    fields
}

#[test]
fn markdown_csv_and_plot() {
    let long = variant(
        "sensors/reference-cdm-design.yaml",
        "design-50mm.yaml",
        &[
            ("name: reference-cdm-design", "name: design-50mm"),
            ("flexible_length_mm: 35.0", "flexible_length_mm: 50.0"),
        ],
    );
    let reference = repo("sensors/reference-cdm.yaml");
    let svg = scratch("compare.svg");
    let svg_path = svg.to_str().expect("UTF-8 scratch path");
    let common = [
        "--cases",
        "constant,obstacle-distal",
        "--steps",
        "3",
        "--trials",
        "3",
    ];
    let mut md_args = vec!["compare", reference.as_str(), long.as_str()];
    md_args.extend_from_slice(&common);
    md_args.extend_from_slice(&["--plot", svg_path]);
    let md = bragg(&md_args);
    assert_eq!(md.code, 0, "{}", md.stderr);
    assert!(
        md.stderr.is_empty(),
        "no progress bar when piped: {}",
        md.stderr
    );
    let layouts = md_table(&md.stdout, "Layouts");
    assert_eq!(layouts.len(), 2);
    assert_eq!(layouts[0][0], "reference-cdm");
    assert_eq!(layouts[1][..2], ["design-50mm", "50"]);
    for title in ["Tip error", "Shape error"] {
        let rows = md_table(&md.stdout, title);
        assert_eq!(rows.len(), 2, "{title}");
        assert_eq!(rows[0][0], "constant");
        assert_eq!(rows[1][0], "obstacle-distal");
        assert_eq!(rows[0].len(), 3, "case + one column per layout");
    }
    assert!(
        md.stdout.contains("differ in length") && md.stdout.contains("L/35"),
        "the table says the cases are scaled:\n{}",
        md.stdout
    );
    let text = std::fs::read_to_string(&svg).expect("the SVG was written");
    assert!(text.starts_with("<svg"), "{}", &text[..text.len().min(80)]);
    assert!(text.contains("obstacle") && text.contains("design-50mm"));
    // The figure says what its bars are and uses the Okabe–Ito colours (blue, vermillion).
    assert!(
        text.contains("σ = 1 pm wavelength noise, 3 trials × 3 frames per case"),
        "the noise is stated as σ"
    );
    assert!(text.contains("#0072B2") && text.contains("#D55E00"));

    let mut csv_args = vec!["compare", reference.as_str(), long.as_str()];
    csv_args.extend_from_slice(&common);
    csv_args.extend_from_slice(&["--format", "csv"]);
    let csv = bragg(&csv_args);
    assert_eq!(csv.code, 0, "{}", csv.stderr);
    let lines: Vec<&str> = csv.stdout.lines().collect();
    assert_eq!(lines.len(), 1 + 2 * 2, "header + layouts × cases");
    let header = csv_fields(lines[0]);
    for key in [
        "sensor",
        "case",
        "status",
        "shape_mean_mm",
        "tip_max_mm",
        "us_per_frame",
    ] {
        assert!(header.iter().any(|h| h == key), "no `{key}` in {header:?}");
    }
    let column = |key: &str| header.iter().position(|h| h == key).expect("column");
    for line in &lines[1..] {
        let row = csv_fields(line);
        assert_eq!(row.len(), header.len(), "{line}");
        assert_eq!(row[column("status")], "ok", "{line}");
        let tip: f64 = row[column("tip_mean_mm")].parse().expect("a number");
        assert!(tip.is_finite() && tip >= 0.0);
    }
    assert_eq!(csv_fields(lines[3])[column("sensor")], "design-50mm");
    assert_eq!(csv_fields(lines[3])[column("length_mm")], "50");
}

#[test]
fn usage_and_invalid_inputs() {
    let reference = repo("sensors/reference-cdm.yaml");
    let unknown = bragg(&["compare", &reference, "--cases", "spiral"]);
    assert_eq!(unknown.code, 2, "{}", unknown.stderr);
    let zero = bragg(&["compare", &reference, "--temperature-k", "0"]);
    assert_eq!(zero.code, 2, "{}", zero.stderr);
    let none = bragg(&["compare"]);
    assert_eq!(none.code, 2, "{}", none.stderr);
    let missing = bragg(&[
        "compare",
        &reference,
        &repo("sensors/no-such-sensor.yaml"),
        "--cases",
        "constant",
    ]);
    assert_eq!(missing.code, 1, "{}", missing.stderr);
    assert!(
        missing.stderr.contains("no-such-sensor.yaml"),
        "{}",
        missing.stderr
    );
    assert!(missing.stdout.is_empty());
}

/// `bragg check --format json` of a description.
fn check_json(sensor: &str) -> Value {
    let check = bragg(&["check", sensor, "--format", "json"]);
    assert_eq!(check.code, 0, "{}", check.stderr);
    serde_json::from_str(&check.stdout).expect("check JSON")
}

/// The largest of a per-node figure in `bragg check --format json`.
fn node_max(checked: &Value, pick: impl Fn(&Value) -> f64) -> f64 {
    checked["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .map(pick)
        .fold(0.0, f64::max)
}

#[test]
fn noise_gain_and_bias_in_every_format() {
    let design = repo("sensors/reference-cdm-design.yaml");
    let three = repo("sensors/three-fiber-120.yaml");
    let common = [
        "--cases",
        "constant,s-curve",
        "--steps",
        "3",
        "--trials",
        "2",
    ];
    let mut args = vec![design.as_str(), three.as_str()];
    args.extend_from_slice(&common);
    let report = compare_json(&args);
    let layouts = report["layouts"].as_array().expect("layouts");
    for (layout, file) in layouts.iter().zip([&design, &three]) {
        // The layout's noise gain is `bragg check`'s (the engine's straight-frame figure),
        // the node figure its worst node's.
        let checked = check_json(file);
        let gain = &layout["noise_gain"];
        for key in [
            "tip_mm_per_pm",
            "tip_angle_deg_per_pm",
            "max_point_mm_per_pm",
        ] {
            assert_eq!(
                number(gain, key),
                number(&checked["noise_gain"], key),
                "{key}"
            );
        }
        assert_eq!(
            number(gain, "curvature_per_mm_per_pm"),
            node_max(&checked, |n| number(
                &n["noise_gain"],
                "curvature_per_mm_per_pm"
            ))
        );
        assert_eq!(
            number(gain, "temperature_k_per_pm"),
            node_max(&checked, |n| number(
                &n["noise_gain"],
                "temperature_k_per_pm"
            ))
        );
        // The plain condition number stays `bragg check`'s worst node's.
        assert_eq!(
            number(layout, "worst_condition_number"),
            node_max(&checked, |n| number(n, "condition_number"))
        );
        // A constant curvature on three nodes is reconstructed exactly without noise
        // (the not-a-knot cubic through three equal values is that constant): the bias is
        // round-off, while the s-curve's cosine is not a cubic and shows a real bias.
        let cases = layout["cases"].as_array().expect("cases");
        assert_eq!(cases[0]["case"], "constant");
        assert!(
            number(&cases[0], "noise_free_tip_mean_mm") < 1e-9,
            "{layout}"
        );
        assert!(
            number(&cases[0], "noise_free_shape_max_mm") < 1e-9,
            "{layout}"
        );
        let s_curve = number(&cases[1], "noise_free_tip_mean_mm");
        assert!(s_curve > 0.1, "{s_curve}");
        assert_eq!(layout["cases_carried"], 2);
        assert_eq!(number(layout, "worst_bias_tip_mean_mm"), s_curve);
        assert_eq!(layout["worst_bias_tip_case"], "s-curve");
        assert_eq!(
            number(layout, "worst_bias_shape_max_mm"),
            number(&cases[1], "noise_free_shape_max_mm")
        );
        assert_eq!(layout["worst_bias_shape_case"], "s-curve");
    }
    // Three cores 120° apart: orthogonal unit-scaled columns, the scaled condition number
    // is 1 whatever the plain one (18.1: mm-scaled bending columns against the unitless
    // temperature column) says.
    let scaled = number(&layouts[1], "worst_scaled_condition_number");
    assert!((scaled - 1.0).abs() < 1e-9, "{scaled}");
    assert!(number(&layouts[1], "worst_condition_number") > 10.0);

    // σ = 0: the case errors are themselves noise-free, computed in the trial loop: they
    // must equal the bias figures.
    let mut clean_args = args.clone();
    clean_args.extend_from_slice(&["--noise-pm", "0"]);
    let clean = compare_json(&clean_args);
    for layout in clean["layouts"].as_array().expect("layouts") {
        for case in layout["cases"].as_array().expect("cases") {
            assert_eq!(
                number(case, "noise_free_tip_mean_mm"),
                number(case, "tip_mean_mm")
            );
            assert_eq!(
                number(case, "noise_free_shape_max_mm"),
                number(case, "shape_max_mm")
            );
        }
    }

    // Markdown: the figures of merit, bias beside noise gain.
    let mut md_args = vec!["compare"];
    md_args.extend_from_slice(&args);
    let md = bragg(&md_args);
    assert_eq!(md.code, 0, "{}", md.stderr);
    let rows = md_table(&md.stdout, "Figures of merit");
    assert_eq!(rows.len(), 2);
    for (row, layout) in rows.iter().zip(layouts) {
        assert_eq!(row[0], layout["sensor"].as_str().expect("name"));
        assert_eq!(row[1], "2 / 2");
        assert!(row[2].ends_with("(s-curve)"), "{row:?}");
        let tip = format!("{:.4}", number(&layout["noise_gain"], "tip_mm_per_pm"));
        assert_eq!(row[4], tip, "{row:?}");
    }
    assert!(md.stdout.contains("worst bias"), "{}", md.stdout);
    let layout_rows = md_table(&md.stdout, "Layouts");
    assert!(
        layout_rows[1][5].starts_with("1.000, 18.1"),
        "{:?}",
        layout_rows[1]
    );

    // CSV: the same figures on every row of the layout.
    let mut csv_args = vec!["compare"];
    csv_args.extend_from_slice(&args);
    csv_args.extend_from_slice(&["--format", "csv"]);
    let csv = bragg(&csv_args);
    assert_eq!(csv.code, 0, "{}", csv.stderr);
    let lines: Vec<&str> = csv.stdout.lines().collect();
    let header = csv_fields(lines[0]);
    let column = |key: &str| {
        header
            .iter()
            .position(|h| h == key)
            .unwrap_or_else(|| panic!("no `{key}` in {header:?}"))
    };
    for (k, line) in lines[1..].iter().enumerate() {
        let row = csv_fields(line);
        let layout = &layouts[k / 2];
        let case = &layout["cases"][k % 2];
        let parsed = |key: &str| -> f64 { row[column(key)].parse().expect("a number") };
        assert_eq!(
            parsed("noise_gain_tip_mm_per_pm"),
            number(&layout["noise_gain"], "tip_mm_per_pm")
        );
        assert_eq!(
            parsed("noise_gain_curvature_per_mm_per_pm"),
            number(&layout["noise_gain"], "curvature_per_mm_per_pm")
        );
        assert_eq!(
            parsed("worst_scaled_condition_number"),
            number(layout, "worst_scaled_condition_number")
        );
        assert_eq!(
            parsed("worst_bias_tip_mean_mm"),
            number(layout, "worst_bias_tip_mean_mm")
        );
        assert_eq!(row[column("worst_bias_tip_case")], "s-curve");
        assert_eq!(
            parsed("noise_free_tip_mean_mm"),
            number(case, "noise_free_tip_mean_mm")
        );
    }
}

#[test]
fn spatial_layouts_run_the_spatial_cases() {
    let planar = repo("sensors/three-fiber-120.yaml");
    let spatial = variant(
        "sensors/three-fiber-120.yaml",
        "three-fiber-spatial.yaml",
        &[
            ("name: three-fiber-120", "name: three-fiber-spatial"),
            (
                "kind: planar",
                "kind: spatial\n  channel_direction_deg: 0.0",
            ),
        ],
    );
    let needle = repo("sensors/needle-three-fiber.yaml");
    // The default suite: a spatial layout brings the spatial families in.
    let report = compare_json(&[&planar, &spatial, &needle, "--steps", "1", "--trials", "2"]);
    let cases: Vec<&str> = report["settings"]["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .map(|c| c.as_str().expect("case name"))
        .collect();
    let spatial_families = [
        "bend-direction",
        "bend-twisting",
        "helix",
        "s-curve-3d",
        "random-smooth-3d",
    ];
    assert_eq!(cases.len(), 9 + 5, "{cases:?}");
    assert_eq!(cases[..2], ["constant", "s-curve"]);
    assert_eq!(cases[9..], spatial_families);
    let layouts = report["layouts"].as_array().expect("layouts");
    assert_eq!(layouts[0]["spatial"], false);
    assert_eq!(layouts[1]["spatial"], true);
    for case in layouts[0]["cases"].as_array().expect("cases") {
        let status = case["status"].as_str().expect("status");
        if spatial_families.contains(&case["case"].as_str().expect("name")) {
            // The documented status: a planar layout cannot carry a spatial case.
            assert!(status.starts_with("cannot carry: "), "{status}");
            assert!(status.contains("planar"), "{status}");
            assert!(case["tip_mean_mm"].is_null() && case["noise_free_tip_mean_mm"].is_null());
        }
    }
    for layout in &layouts[1..] {
        let by_name = |name: &str| {
            layout["cases"]
                .as_array()
                .expect("cases")
                .iter()
                .find(|c| c["case"] == name)
                .unwrap_or_else(|| panic!("no case {name}"))
                .clone()
        };
        for name in ["bend-direction", "helix", "s-curve-3d"] {
            let case = by_name(name);
            assert_eq!(case["status"], "ok", "{}: {case}", layout["sensor"]);
            assert_eq!(case["frames"], 1);
            assert!(number(&case, "tip_mean_mm").is_finite());
        }
    }
    // The planar layout carries 9 of 14 at most; its bias is over those only.
    assert!(layouts[0]["cases_carried"].as_u64().expect("count") <= 9);

    // A constant curvature toward ψ = 0°, 90°, 180°, 270° on three nodes: the spatial
    // engine reconstructs it exactly (constant components through the not-a-knot spline,
    // an exact rotation per step), so the bias is round-off — in every direction.
    let exact = compare_json(&[
        &spatial,
        "--cases",
        "bend-direction",
        "--steps",
        "4",
        "--trials",
        "2",
    ]);
    let layout = &exact["layouts"][0];
    let case = &layout["cases"][0];
    assert_eq!(case["status"], "ok", "{case}");
    assert_eq!(case["frames"], 4);
    assert!(number(case, "noise_free_tip_mean_mm") < 1e-6, "{case}");
    assert!(number(case, "noise_free_shape_max_mm") < 1e-6, "{case}");
    // The spatial variant's noise gain is `bragg check`'s.
    let checked = check_json(&spatial);
    assert_eq!(
        number(&layout["noise_gain"], "tip_mm_per_pm"),
        number(&checked["noise_gain"], "tip_mm_per_pm")
    );
    assert_eq!(
        number(layout, "worst_scaled_condition_number"),
        node_max(&checked, |n| number(n, "scaled_condition_number"))
    );

    // A planar-only comparison keeps the planar suite.
    let planar_only = compare_json(&[&planar, "--steps", "1", "--trials", "2"]);
    assert_eq!(
        planar_only["settings"]["cases"]
            .as_array()
            .expect("cases")
            .len(),
        9
    );
    // Asked for explicitly, a spatial case on a planar layout is a per-cell status, not
    // a usage error.
    let run = bragg(&["compare", &planar, "--cases", "helix", "--steps", "1"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stdout.contains("| helix | cannot carry: "),
        "{}",
        run.stdout
    );
}

#[test]
fn a_temperature_gradient_is_separated_by_three_cores() {
    let report = compare_json(&[
        &repo("sensors/reference-cdm.yaml"),
        &repo("sensors/three-fiber-120.yaml"),
        "--cases",
        "constant",
        "--steps",
        "1",
        "--trials",
        "2",
        "--temperature-k",
        "10,-5",
    ]);
    let reference = &report["layouts"][0];
    let three = &report["layouts"][1];
    // Each node solves for its own K_T·ΔT: a gradient is a different ΔT per node, which a
    // square 3×3 node matrix still inverts exactly.
    assert!(number(three, "temperature_gradient_leakage_per_mm_k") < 1e-9);
    assert!(number(three, "temperature_gradient_tip_mm_per_k") < 1e-9);
    // Two cores leak in proportion to each node's ΔT; the gradient ΔT·s/L is below ΔT at
    // every node, so it leaks less than the uniform ΔT, but not nothing.
    let uniform = number(reference, "temperature_leakage_per_mm_k");
    let gradient = number(reference, "temperature_gradient_leakage_per_mm_k");
    assert!(
        0.0 < gradient && gradient < uniform,
        "{gradient} vs {uniform}"
    );
    let per_dt = reference["temperature_gradient"]
        .as_array()
        .expect("per ΔT");
    assert_eq!(per_dt.len(), 2);
    assert_eq!(per_dt[1]["temperature_k"], -5.0);
}

/// The mechanics reconstruction as a layout beside the interpolated one: the same sensor
/// compared on a rod-contact case, where the rod (which models a point contact) has the
/// smaller noise-free tip error (README, "Mechanics reconstruction": 0.49 → 0.19 mm), and
/// on a constant bend (the rod's exact solution under the cable moment), which both
/// reconstruct to the reference matrices' minimum-norm projection error (≈ 6e-3 mm at the
/// tip at −90°, docs/reference-model.md).
#[test]
fn the_mechanics_reconstruction_compares_as_a_layout() {
    let v = compare_json(&[
        &repo("sensors/reference-cdm.yaml"),
        &repo("sensors/reference-cdm-mechanics.yaml"),
        "--cases",
        "contact-middle,constant",
        "--steps",
        "5",
        "--trials",
        "2",
    ]);
    let layouts = v["layouts"].as_array().expect("layouts");
    assert_eq!(layouts.len(), 2);
    assert_eq!(layouts[1]["sensor"], "reference-cdm-mechanics");
    let bias = |l: &Value, case: &str| {
        let c = l["cases"]
            .as_array()
            .expect("cases")
            .iter()
            .find(|c| c["case"] == case)
            .expect("the case");
        number(c, "noise_free_tip_mean_mm")
    };
    let (interpolated, mechanics) = (
        bias(&layouts[0], "contact-middle"),
        bias(&layouts[1], "contact-middle"),
    );
    assert!(
        mechanics < 0.6 * interpolated,
        "{mechanics} against {interpolated}"
    );
    assert!(bias(&layouts[1], "constant") < 6e-3, "{v}");
    assert!(bias(&layouts[0], "constant") < 6e-3, "{v}");
}

//! `bragg simulate` and `bragg evaluate`, end to end through the binary: the frames file
//! is `bragg reconstruct`'s input, the noise-free constant family on the 2×2 design sensor
//! reconstructs to round-off, the JSON report keeps its contract, seeds reproduce, and the
//! exit statuses are the CLI's (0 ok, 1 unusable input, 2 usage, 3 frames rejected).
//!
//! Expected numbers come from the contract and the reference model (a square node matrix
//! inverts the forward model exactly), never from the program's own output.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_bragg");

fn repo(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// A fresh path in this test binary's scratch directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("simulate_cli");
    std::fs::create_dir_all(&dir).expect("create the scratch directory");
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

/// The design sensor with a 2×2 node matrix (no temperature column).
fn design_2x2() -> PathBuf {
    let text = std::fs::read_to_string(repo("sensors/reference-cdm-design.yaml"))
        .expect("read the design sensor");
    let text = text.replace(
        "temperature_compensation: common_mode",
        "temperature_compensation: none",
    );
    let path = scratch("design-2x2.yaml");
    std::fs::write(&path, text).expect("write the 2×2 sensor");
    path
}

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

fn bragg<I, S>(args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let output = Command::new(BIN).args(args).output().expect("run bragg");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "bragg panicked:\n{stderr}");
    Run {
        code: output.status.code().expect("bragg exited normally"),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr,
    }
}

fn path_str(p: &Path) -> &str {
    p.to_str().expect("UTF-8 scratch path")
}

/// `bragg simulate SENSOR --shape SHAPE EXTRA… -o FRAMES --truth TRUTH`; the two paths.
fn simulate(sensor: &Path, shape: &str, tag: &str, extra: &[&str]) -> (PathBuf, PathBuf) {
    let frames = scratch(&format!("{tag}.csv"));
    let truth = scratch(&format!("{tag}.json"));
    let mut args = vec![
        "simulate",
        path_str(sensor),
        "--shape",
        shape,
        "-o",
        path_str(&frames),
        "--truth",
        path_str(&truth),
    ];
    args.extend_from_slice(extra);
    let run = bragg(&args);
    assert_eq!(run.code, 0, "simulate failed:\n{}", run.stderr);
    (frames, truth)
}

fn evaluate_json(sensor: &Path, frames: &Path, truth: &Path, extra: &[&str]) -> (i32, Value) {
    let mut args = vec![
        "evaluate",
        path_str(sensor),
        path_str(frames),
        "--truth",
        path_str(truth),
        "--format",
        "json",
    ];
    args.extend_from_slice(extra);
    let run = bragg(&args);
    let value = serde_json::from_str(&run.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}):\n{}\n{}", run.stdout, run.stderr));
    (run.code, value)
}

fn number(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number in {v}"))
}

#[test]
fn constant_family_on_the_square_design_sensor_is_exact_end_to_end() {
    let sensor = design_2x2();
    let (frames, truth) = simulate(&sensor, "constant", "exact", &["--steps", "7"]);
    let (code, report) = evaluate_json(&sensor, &frames, &truth, &[]);
    assert_eq!(code, 0);
    let per_frame = report["frames"].as_array().expect("frames array");
    assert_eq!(per_frame.len(), 7);
    for (i, f) in per_frame.iter().enumerate() {
        assert_eq!(f["frame"], i);
        for key in [
            "shape_mean_mm",
            "shape_std_mm",
            "shape_max_mm",
            "tip_error_mm",
        ] {
            let v = number(f, key);
            assert!((0.0..1e-6).contains(&v), "frame {i} {key} = {v}");
        }
        let angle = number(f, "tip_angle_deg");
        assert!((angle - (-90.0 + 30.0 * i as f64)).abs() < 1e-9, "{angle}");
    }
    let overall = &report["overall"];
    let keys: Vec<&str> = overall
        .as_object()
        .expect("overall object")
        .keys()
        .map(String::as_str)
        .collect();
    let mut sorted = keys.clone();
    sorted.sort_unstable();
    assert_eq!(
        sorted,
        [
            "shape_max_mm",
            "shape_mean_mm",
            "shape_std_mm",
            "tip_mean_mm",
            "tip_std_mm"
        ]
    );
    for key in keys {
        let v = number(overall, key);
        assert!((0.0..1e-6).contains(&v), "overall {key} = {v}");
    }
}

#[test]
fn frames_file_is_the_input_of_reconstruct() {
    let sensor = repo("sensors/reference-cdm.yaml");
    let (frames, _) = simulate(&sensor, "s-curve", "for-reconstruct", &["--steps", "4"]);
    let text = std::fs::read_to_string(&frames).expect("frames");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("frame,f1.aa1,f2.aa1,f1.aa2,f2.aa2,f1.aa3,f2.aa3")
    );
    assert_eq!(lines.count(), 4);
    let run = bragg(["reconstruct", path_str(&sensor), path_str(&frames)]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let ids: Vec<Value> = run
        .stdout
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).expect("JSON line")["frame"].clone())
        .collect();
    assert_eq!(ids, [0, 1, 2, 3]);
}

#[test]
fn truth_file_has_its_documented_shape() {
    let sensor = repo("sensors/reference-cdm.yaml");
    let (_, truth) = simulate(&sensor, "constant", "truth-shape", &["--steps", "3"]);
    let truth: Value =
        serde_json::from_str(&std::fs::read_to_string(truth).expect("read")).expect("JSON");
    assert_eq!(truth["shape"], "constant");
    assert_eq!(truth["samples"], 351);
    let frame = &truth["frames"][2];
    assert_eq!(frame["frame"], 2);
    let centerline = frame["centerline_mm"].as_array().expect("points");
    assert_eq!(centerline.len(), 351);
    assert_eq!(centerline[0], serde_json::json!([0.0, 0.0]));
    // +90° of constant curvature over 35 mm: the tip at (L/θ)(1 − cos θ, sin θ).
    let r = 35.0 / std::f64::consts::FRAC_PI_2;
    let tip = frame["tip_mm"].as_array().expect("tip");
    assert!((tip[0].as_f64().expect("x") - r).abs() < 1e-10);
    assert!((tip[1].as_f64().expect("y") - r).abs() < 1e-10);
    let node = &frame["nodes"][0];
    assert_eq!(node["id"], "aa1");
    // s'_j = L − s_j/(1 − dκ).
    let kappa = std::f64::consts::FRAC_PI_2 / 35.0;
    let want = 35.0 - 5.0 / (1.0 - 2.45 * kappa);
    assert!((number(node, "cdm_arc_mm") - want).abs() < 1e-10);
}

#[test]
fn seeded_noise_reproduces_and_the_reference_has_one_row() {
    let sensor = repo("sensors/reference-cdm.yaml");
    let reference = scratch("noisy-ref.csv");
    let args = |seed: &'static str| -> Vec<String> {
        vec![
            "--noise-pm".into(),
            "5".into(),
            "--seed".into(),
            seed.into(),
            "--reference-out".into(),
            path_str(&reference).into(),
        ]
    };
    let run = |tag: &str, seed: &'static str| {
        let a = args(seed);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let (frames, _) = simulate(&sensor, "random-smooth", tag, &a);
        (
            std::fs::read_to_string(frames).expect("frames"),
            std::fs::read_to_string(&reference).expect("reference"),
        )
    };
    let (a, ref_a) = run("noise-a", "11");
    let (b, ref_b) = run("noise-b", "11");
    let (c, _) = run("noise-c", "12");
    assert_eq!(a, b);
    assert_eq!(ref_a, ref_b);
    assert_ne!(a, c);
    let rows: Vec<&str> = ref_a.lines().collect();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0], "f1.aa1,f2.aa1,f1.aa2,f2.aa2,f1.aa3,f2.aa3");
    // Noisy, but within a few σ = 5 pm of the description's λ₀.
    let nominal = [1535.0, 1540.0, 1545.0, 1550.0, 1555.0, 1560.0];
    for (v, l0) in rows[1].split(',').zip(nominal) {
        let v: f64 = v.parse().expect("number");
        assert!(v != l0 && (v - l0).abs() < 0.03, "{v} vs {l0}");
    }
}

#[test]
fn miscalibrated_truth_sensor_shows_up_as_error() {
    // The calibrated reference sensor makes the wavelengths, the uncalibrated design
    // sensor reconstructs them: its gains of 1 misread every bend.
    let model = repo("sensors/reference-cdm-design.yaml");
    let truth_sensor = repo("sensors/reference-cdm.yaml");
    let (frames, truth) = simulate(
        &model,
        "constant",
        "miscalibrated",
        &["--steps", "5", "--truth-sensor", path_str(&truth_sensor)],
    );
    let (code, report) = evaluate_json(&model, &frames, &truth, &[]);
    assert_eq!(code, 0);
    assert!(number(&report["overall"], "tip_mean_mm") > 0.1, "{report}");
    // A truth sensor with other gratings is unusable input.
    let other = repo("sensors/three-fiber-120.yaml");
    let out = scratch("other.csv");
    let run = bragg([
        "simulate",
        path_str(&model),
        "--shape",
        "constant",
        "--truth-sensor",
        path_str(&other),
        "-o",
        path_str(&out),
    ]);
    assert_eq!(run.code, 1);
    assert!(run.stderr.contains("gratings"), "{}", run.stderr);
}

#[test]
fn markdown_report_and_rejected_frames() {
    let sensor = repo("sensors/reference-cdm.yaml");
    let (frames, truth) = simulate(&sensor, "bend-straighten", "markdown", &["--steps", "5"]);
    let run = bragg([
        "evaluate",
        path_str(&sensor),
        path_str(&frames),
        "--truth",
        path_str(&truth),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stdout
            .contains("| frame | tip angle (°) | shape mean | shape std | shape max | tip error |")
    );
    assert!(
        run.stdout
            .contains("| shape mean ± std | shape max | tip mean ± std |")
    );
    assert!(
        run.stdout
            .contains("## Overall (5 of 5 frames, 1755 points)")
    );
    // A lost peak (0 nm) in frame 1: that frame is rejected, the rest evaluated.
    let text = std::fs::read_to_string(&frames).expect("frames");
    let broken: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with("1,") {
                let mut fields: Vec<&str> = l.split(',').collect();
                fields[3] = "0";
                fields.join(",")
            } else {
                l.to_owned()
            }
        })
        .collect();
    let broken_path = scratch("broken.csv");
    std::fs::write(&broken_path, broken.join("\n") + "\n").expect("write");
    let (code, report) = evaluate_json(&sensor, &broken_path, &truth, &[]);
    assert_eq!(code, 3);
    let per_frame = report["frames"].as_array().expect("frames");
    assert_eq!(per_frame.len(), 5);
    assert!(
        per_frame[1]["error"]
            .as_str()
            .expect("an error")
            .contains("f1.aa2")
    );
    assert!(number(&report["overall"], "tip_mean_mm").is_finite());
    // A frame the truth does not have is unusable input.
    let truth_text = std::fs::read_to_string(&truth).expect("truth");
    let mut value: Value = serde_json::from_str(&truth_text).expect("JSON");
    value["frames"].as_array_mut().expect("frames").truncate(2);
    let short = scratch("short-truth.json");
    std::fs::write(&short, value.to_string()).expect("write");
    let run = bragg([
        "evaluate",
        path_str(&sensor),
        path_str(&frames),
        "--truth",
        path_str(&short),
    ]);
    assert_eq!(run.code, 1);
    assert!(
        run.stderr.contains("frame 2 is not in the truth file"),
        "{}",
        run.stderr
    );
}

#[test]
fn usage_errors_exit_2() {
    let sensor = repo("sensors/reference-cdm.yaml");
    let out = scratch("usage.csv");
    for bad in [
        vec!["--shape", "spiral"],
        vec!["--shape", "constant", "--steps", "0"],
        vec!["--shape", "constant", "--noise-pm", "-1"],
        vec!["--shape", "constant", "--noise-pm", "nan"],
        vec!["--shape", "constant", "--temperature-k", "inf"],
    ] {
        let mut args = vec!["simulate", path_str(&sensor), "-o", path_str(&out)];
        args.extend(bad.iter().copied());
        let run = bragg(&args);
        assert_eq!(run.code, 2, "{bad:?}: {}", run.stderr);
    }
    let run = bragg([
        "simulate",
        path_str(&sensor),
        "--shape",
        "spiral",
        "-o",
        "x.csv",
    ]);
    assert!(
        run.stderr.contains("random-smooth"),
        "lists the shapes: {}",
        run.stderr
    );
    // An invalid sensor is unusable input.
    let bad = scratch("bad.yaml");
    std::fs::write(&bad, "name: [").expect("write");
    let run = bragg([
        "simulate",
        path_str(&bad),
        "--shape",
        "constant",
        "-o",
        path_str(&out),
    ]);
    assert_eq!(run.code, 1);
}

/// The three-fiber sensor on a spatial manipulator, channel at 30°.
fn three_fiber_spatial() -> PathBuf {
    let text = std::fs::read_to_string(repo("sensors/three-fiber-120.yaml"))
        .expect("read the three-fiber sensor");
    let text = text.replace(
        "  kind: planar\n",
        "  kind: spatial\n  channel_direction_deg: 30.0\n",
    );
    let path = scratch("three-fiber-spatial.yaml");
    std::fs::write(&path, text).expect("write the spatial sensor");
    path
}

#[test]
fn spatial_families_on_a_spatial_sensor() {
    let sensor = three_fiber_spatial();
    // Constant curvature in every direction: the three-core node matrices invert the
    // forward model exactly and a constant curvature vector is what the spline holds.
    let (frames, truth) = simulate(
        &sensor,
        "bend-direction",
        "bend-direction",
        &["--steps", "4"],
    );
    let (code, report) = evaluate_json(&sensor, &frames, &truth, &[]);
    assert_eq!(code, 0);
    let per_frame = report["frames"].as_array().expect("frames");
    assert_eq!(per_frame.len(), 4);
    for f in per_frame {
        assert!(number(f, "shape_max_mm") < 1e-6, "{f}");
        // 90° of turning over L in every direction.
        assert!((number(f, "tip_angle_deg") - 90.0).abs() < 1e-9, "{f}");
    }
    let truth: Value =
        serde_json::from_str(&std::fs::read_to_string(truth).expect("read")).expect("JSON");
    let frame = &truth["frames"][1];
    assert_eq!(frame["label"], "ψ = 90.0°");
    // ψ = 90°: the bend lies in the y–z plane; the tip at (0, R, R), R = L/(π/2).
    let r = 35.0 / std::f64::consts::FRAC_PI_2;
    let tip: Vec<f64> = frame["tip_mm"]
        .as_array()
        .expect("tip")
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect();
    assert_eq!(tip.len(), 3);
    assert!(tip[0].abs() < 1e-10 && (tip[1] - r).abs() < 1e-10 && (tip[2] - r).abs() < 1e-10);
    let vector = frame["nodes"][0]["cdm_curvature_vector_per_mm"]
        .as_array()
        .expect("a curvature vector");
    let k = std::f64::consts::FRAC_PI_2 / 35.0;
    assert!(vector[0].as_f64().expect("κ₁").abs() < 1e-15);
    assert!((vector[1].as_f64().expect("κ₂") - k).abs() < 1e-15);
    // Every spatial family writes frames `bragg reconstruct` reads.
    for shape in ["bend-twisting", "helix", "s-curve-3d", "random-smooth-3d"] {
        let (frames, _) = simulate(&sensor, shape, shape, &["--steps", "3"]);
        let run = bragg(["reconstruct", path_str(&sensor), path_str(&frames)]);
        assert_eq!(run.code, 0, "{shape}: {}", run.stderr);
        assert_eq!(run.stdout.lines().count(), 3, "{shape}");
    }
}

#[test]
fn spatial_family_on_a_planar_sensor_is_unusable_input() {
    let planar = repo("sensors/three-fiber-120.yaml");
    let out = scratch("planar-helix.csv");
    let run = bragg([
        "simulate",
        path_str(&planar),
        "--shape",
        "helix",
        "-o",
        path_str(&out),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(
        run.stderr.contains("needs a spatial manipulator") && run.stderr.contains("planar"),
        "{}",
        run.stderr
    );
    // A planar reconstruction sensor with a spatial truth sensor is refused too.
    let run = bragg([
        "simulate",
        path_str(&planar),
        "--shape",
        "helix",
        "--truth-sensor",
        path_str(&three_fiber_spatial()),
        "-o",
        path_str(&out),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(
        run.stderr.contains("the sensor `three-fiber-120`"),
        "{}",
        run.stderr
    );
    // Planar families still run on spatial sensors, in the channel plane.
    let (_, truth) = simulate(
        &three_fiber_spatial(),
        "constant",
        "planar-on-spatial",
        &["--steps", "3"],
    );
    let truth: Value =
        serde_json::from_str(&std::fs::read_to_string(truth).expect("read")).expect("JSON");
    assert!(truth["frames"][0].get("label").is_none());
    let tip = truth["frames"][2]["tip_mm"].as_array().expect("tip");
    let (x, z) = (tip[0].as_f64().expect("x"), tip[2].as_f64().expect("z"));
    assert!((z - x * 30f64.to_radians().tan()).abs() < 1e-10);
}

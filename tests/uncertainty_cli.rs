//! `bragg reconstruct --uncertainty [--noise-pm X]`, tested on the binary: the JSON
//! fields `tip_std_mm` and `point_std_mm`, the CSV column `std_mm`, the 1 pm default, the
//! σ scaling, rejected frames, and the usage errors. Expected numbers come from the
//! library's `Engine::uncertainty` on the same frames (to the last bit or two: serde_json's
//! default float parser is not correctly rounded).

use std::path::{Path, PathBuf};
use std::process::Command;

use bragg::engine::{Engine, Spread};
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_bragg");

fn repo(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

fn sensor() -> PathBuf {
    repo("sensors/reference-cdm.yaml")
}

fn load_sensor() -> bragg::model::Sensor {
    let yaml = std::fs::read(sensor()).expect("read the sensor");
    match bragg::model::load(&yaml) {
        Ok(v) => v.sensor,
        Err(d) => panic!("shipped sensor does not validate: {d:?}"),
    }
}

/// The frames of these tests: straight, ±60° and a slight 3° bend of constant curvature,
/// by the strain law (eqs. 3–7) with the sensor's gains, in plan column order.
fn fixture_rows() -> Vec<Vec<f64>> {
    let s = load_sensor();
    let d = s.manipulator().channel_offset_mm;
    let k_eps = s.optics().strain_coefficient;
    [0.0_f64, 60.0, -60.0, 3.0]
        .iter()
        .map(|tip_deg| {
            let kappa_cm = tip_deg.to_radians() / s.manipulator().flexible_length_mm;
            let k = kappa_cm / (1.0 - d * kappa_cm);
            let mut w = Vec::new();
            for node in s.nodes() {
                let gain = if k >= 0.0 {
                    node.friction().positive
                } else {
                    node.friction().negative
                };
                // Raw in-plane reading κ' = |k|/C at φ' = 0 or π.
                let signed = k / gain;
                for core in node.cores() {
                    let ratio = k_eps * signed * core.lever_arm().x;
                    w.push(core.reference_wavelength_nm() * (1.0 + ratio));
                }
            }
            w
        })
        .collect()
}

const HEADER: &str = "f1.aa1,f2.aa1,f1.aa2,f2.aa2,f1.aa3,f2.aa3";

fn csv_row(w: &[f64]) -> String {
    w.iter().map(f64::to_string).collect::<Vec<_>>().join(",")
}

/// A scratch CSV of these rows.
fn write_frames(name: &str, rows: &[Vec<f64>]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("uncertainty_cli");
    std::fs::create_dir_all(&dir).expect("scratch directory");
    let path = dir.join(name);
    let mut text = format!("{HEADER}\n");
    for r in rows {
        text.push_str(&csv_row(r));
        text.push('\n');
    }
    std::fs::write(&path, text).expect("write frames");
    path
}

fn frames() -> PathBuf {
    write_frames(
        &format!("frames-{:?}.csv", std::thread::current().id()),
        &fixture_rows(),
    )
}

fn engine(samples: usize) -> Engine {
    let mut s = load_sensor();
    s = s.with_samples(bragg_model::Samples::new(samples).expect("a valid sample count"));
    Engine::new(bragg::compile::compile(&s))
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
        code: output.status.code().expect("exit code"),
        stdout: String::from_utf8(output.stdout).expect("UTF-8 stdout"),
        stderr,
    }
}

fn reconstruct(extra: &[&str], input: &Path) -> Run {
    let (s, f) = (sensor(), input.to_path_buf());
    let mut args = vec![
        "reconstruct",
        s.to_str().expect("UTF-8 path"),
        f.to_str().expect("UTF-8 path"),
    ];
    args.extend_from_slice(extra);
    bragg(&args)
}

fn json_lines(run: &Run) -> Vec<Value> {
    run.stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect()
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// Equal to within a couple of units in the last place.
#[track_caller]
fn same(got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() <= 4.0 * f64::EPSILON * w.abs(), "{g} vs {w}");
    }
}

fn library(samples: usize, sigma_pm: f64) -> Vec<Spread> {
    let mut e = engine(samples);
    fixture_rows()
        .iter()
        .map(|w| e.uncertainty(w, sigma_pm).expect("fixture frame"))
        .collect()
}

#[test]
fn json_frames_carry_the_library_spread_at_one_picometre_by_default() {
    let run = reconstruct(&["--uncertainty", "--samples", "36"], &frames());
    assert_eq!(run.code, 0, "{}", run.stderr);
    let lines = json_lines(&run);
    let expected = library(36, 1.0);
    assert_eq!(lines.len(), expected.len());
    for (line, want) in lines.iter().zip(&expected) {
        let tip = line["tip_std_mm"].as_f64().expect("tip_std_mm");
        let points = numbers(&line["point_std_mm"]);
        same(&[tip], &[want.tip_std_mm]);
        same(&points, &want.point_std_mm);
        assert_eq!(points.len(), 36);
        assert_eq!(points[0], 0.0, "the base does not move");
        same(&[points[35]], &[tip]);
        // About 2.7 µm at the straight pose for 1 pm (the engine's Monte-Carlo-checked value).
        assert!(tip > 1e-3 && tip < 1e-2, "{tip}");
    }
    // The 1 pm default is --noise-pm 1.
    let explicit = reconstruct(
        &["--uncertainty", "--noise-pm", "1", "--samples", "36"],
        &frames(),
    );
    assert_eq!(explicit.stdout, run.stdout);
}

#[test]
fn noise_pm_scales_the_spread() {
    let one = json_lines(&reconstruct(
        &["--uncertainty", "--samples", "11"],
        &frames(),
    ));
    let run = reconstruct(
        &["--uncertainty", "--noise-pm", "2.5", "--samples", "11"],
        &frames(),
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    let expected = library(11, 2.5);
    for ((line, base), want) in json_lines(&run).iter().zip(&one).zip(&expected) {
        let tip = line["tip_std_mm"].as_f64().expect("tip_std_mm");
        same(&[tip], &[want.tip_std_mm]);
        same(&numbers(&line["point_std_mm"]), &want.point_std_mm);
        // Linear in σ at the straight pose and at the bends (far from the gain switch, or
        // exactly on it); near it the noise-averaged gain bends the line slightly.
        let base_tip = base["tip_std_mm"].as_f64().expect("tip_std_mm");
        let ratio = tip / base_tip;
        assert!((ratio - 2.5).abs() < 1e-9 * 2.5, "ratio {ratio}");
    }
}

#[test]
fn without_the_flag_nothing_is_added() {
    let run = reconstruct(&["--samples", "11"], &frames());
    assert_eq!(run.code, 0, "{}", run.stderr);
    for line in json_lines(&run) {
        assert!(line.get("tip_std_mm").is_none() && line.get("point_std_mm").is_none());
    }
    let csv = reconstruct(&["--samples", "11", "--format", "csv"], &frames());
    assert_eq!(
        csv.stdout.lines().next(),
        Some("frame,s_mm,x_mm,y_mm"),
        "{}",
        csv.stderr
    );
}

#[test]
fn csv_gets_a_std_column_per_point() {
    let run = reconstruct(
        &["--uncertainty", "--samples", "6", "--format", "csv"],
        &frames(),
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    let mut lines = run.stdout.lines();
    assert_eq!(lines.next(), Some("frame,s_mm,x_mm,y_mm,std_mm"));
    let expected = library(6, 1.0);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6 * expected.len());
    for (r, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 5, "{row:?}");
        let std: f64 = row[4].parse().expect("a number");
        same(&[std], &[expected[r / 6].point_std_mm[r % 6]]);
    }
}

#[test]
fn rejected_frames_stay_error_records() {
    let rows = fixture_rows();
    let mut lost = rows[2].clone();
    lost[3] = 0.0;
    let path = write_frames("lost-peak.csv", &[rows[1].clone(), lost, rows[2].clone()]);
    let run = reconstruct(&["--uncertainty", "--samples", "11"], &path);
    assert_eq!(run.code, 3, "{}", run.stderr);
    let lines = json_lines(&run);
    assert_eq!(lines.len(), 3);
    assert!(lines[0]["tip_std_mm"].is_f64());
    assert!(
        lines[1]["error"]
            .as_str()
            .expect("an error record")
            .contains("f2.aa2")
    );
    assert!(lines[1].get("tip_std_mm").is_none());
    assert!(lines[2]["tip_std_mm"].is_f64());
}

#[test]
fn bad_noise_levels_are_usage_errors() {
    for extra in [
        &["--noise-pm", "1"][..],
        &["--uncertainty", "--noise-pm", "-1"],
        &["--uncertainty", "--noise-pm=-1"],
        &["--uncertainty", "--noise-pm", "nan"],
        &["--uncertainty", "--noise-pm", "inf"],
        &["--uncertainty", "--noise-pm", "x"],
    ] {
        let run = reconstruct(extra, &frames());
        assert_eq!(run.code, 2, "{extra:?}: {}", run.stderr);
        assert!(run.stdout.is_empty());
    }
    let run = reconstruct(&["--uncertainty", "--noise-pm", "0"], &frames());
    assert_eq!(run.code, 0, "{}", run.stderr);
    for line in json_lines(&run) {
        assert_eq!(line["tip_std_mm"].as_f64(), Some(0.0));
    }
}

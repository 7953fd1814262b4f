//! `bragg demo` and `bragg bench` through the binary.

use std::process::Command;

fn bragg(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_bragg"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run bragg");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn demo_prints_the_four_experiments_and_recovers_table_iii() {
    let (code, out, err) = bragg(&["demo", "--noise-pm", "0", "--trials", "1", "--no-svg"]);
    assert_eq!(code, 0, "{err}");
    for heading in [
        "Calibration protocol",
        "Free bending and straightening, σ = 0 pm",
        "Obstacles and contacts",
        "Table IV",
        "Table V",
    ] {
        assert!(out.contains(heading), "missing {heading}");
    }
    // Noise-free jig frames from the calibrated sensor: eq. (22) must give back the
    // paper's Table III gains (the truth of this simulation) to the printed digits.
    for row in [
        "| aa1 | 1.0240 | 1.024 | 0.9170 | 0.917 |",
        "| aa2 | 0.9450 | 0.945 | 0.8360 | 0.836 |",
        "| aa3 | 0.9850 | 0.985 | 0.6550 | 0.655 |",
    ] {
        assert!(out.contains(row), "gains row {row} not in\n{out}");
    }
    // In-plane grooves cannot fix all four lever-arm parameters of a node (rank 2).
    assert!(out.contains("2 of 4"), "{out}");
}

#[test]
fn demo_writes_an_svg() {
    let dir = std::env::temp_dir().join(format!("bragg-demo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let svg = dir.join("demo.svg");
    let (code, _, err) = bragg(&[
        "demo",
        "--noise-pm",
        "1",
        "--trials",
        "1",
        "--svg",
        svg.to_str().expect("utf-8 path"),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&svg).expect("svg written");
    assert!(text.starts_with("<svg"));
    assert!(text.contains("polyline") || text.contains("path"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_reports_its_json_contract() {
    let (code, out, err) = bragg(&[
        "bench",
        "sensors/reference-cdm.yaml",
        "--frames",
        "200",
        "--runs",
        "3",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("json");
    assert_eq!(v["frames"], 200);
    assert_eq!(v["samples"], 351);
    let us = v["us_per_frame"].as_f64().expect("us_per_frame");
    let fps = v["frames_per_s"].as_f64().expect("frames_per_s");
    assert!(us > 0.0 && (fps * us / 1e6 - 1.0).abs() < 1e-9, "{v}");
    let simd = v["simd"].as_str().expect("simd");
    assert!(["avx512", "avx2", "baseline"].contains(&simd), "{v}");
    let (code, _, _) = bragg(&["bench", "no-such-file.yaml"]);
    assert_eq!(code, 1);
}

#[test]
fn bragg_simd_picks_a_build_and_rejects_unknown_names() {
    let run = |value: &str| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_bragg"))
            .args([
                "bench",
                "sensors/reference-cdm.yaml",
                "--frames",
                "20",
                "--runs",
                "1",
            ])
            .args(["--format", "json"])
            .env("BRAGG_SIMD", value)
            .output()
            .expect("run bragg");
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        (
            out.status.code(),
            text,
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    // The baseline runs everywhere and is what a request for it gets.
    let (code, out, err) = run("baseline");
    assert_eq!(code, Some(0), "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("json");
    assert_eq!(v["simd"], "baseline");
    let (code, _, err) = run("sse9");
    assert_eq!(code, Some(2));
    assert!(
        err.contains("BRAGG_SIMD") && err.contains("avx512, avx2 or baseline"),
        "{err}"
    );
}

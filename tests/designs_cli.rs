//! The shipped spatial designs end to end through the binary: `bragg simulate` makes
//! frames of a shape family, `bragg evaluate` reconstructs them and reports the errors
//! against the simulated truth. A constant curvature in any direction is a circle that
//! every interpolation reproduces exactly, so its errors are round-off; the other
//! families' errors are the designs' interpolation limits, reported and bounded loosely.

use std::path::PathBuf;
use std::process::Command;

fn bragg(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_bragg"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("designs_cli");
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir.join(name)
}

/// Simulate `shape` on `sensor` (with ΔT), evaluate, and return the per-frame tip errors.
fn tip_errors(sensor: &str, shape: &str, temperature: &str) -> Vec<f64> {
    tip_errors_with(sensor, shape, temperature, &[])
}

fn tip_errors_with(sensor: &str, shape: &str, temperature: &str, extra: &[&str]) -> Vec<f64> {
    let stem = format!(
        "{}-{shape}-{}",
        sensor.replace(['/', '.'], "_"),
        extra.len()
    );
    let frames = scratch(&format!("{stem}.csv"));
    let truth = scratch(&format!("{stem}.json"));
    let sensor = format!("{}/{sensor}", env!("CARGO_MANIFEST_DIR"));
    let mut args = vec![
        "simulate",
        &sensor,
        "--shape",
        shape,
        "--steps",
        "4",
        "--temperature-k",
        temperature,
        "-o",
        frames.to_str().expect("path"),
        "--truth",
        truth.to_str().expect("path"),
    ];
    args.extend_from_slice(extra);
    let (code, _, err) = bragg(&args);
    assert_eq!(code, 0, "simulate: {err}");
    let (code, out, err) = bragg(&[
        "evaluate",
        &sensor,
        frames.to_str().expect("path"),
        "--truth",
        truth.to_str().expect("path"),
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "evaluate: {err}");
    let report: serde_json::Value = serde_json::from_str(&out).expect("JSON report");
    let frames = report["frames"].as_array().expect("frames");
    assert_eq!(frames.len(), 4);
    frames
        .iter()
        .map(|f| f["tip_error_mm"].as_f64().expect("tip error"))
        .collect()
}

#[test]
fn constant_bends_in_every_direction_come_back_exactly() {
    for sensor in [
        "sensors/needle-three-fiber.yaml",
        "sensors/mcf-4core-catheter.yaml",
    ] {
        for temperature in ["0", "12"] {
            for e in tip_errors(sensor, "bend-direction", temperature) {
                assert!(e < 1e-8, "{sensor} at {temperature} K: tip error {e} mm");
            }
        }
    }
}

#[test]
fn spatial_families_reconstruct_within_their_interpolation_limits() {
    // Noise-free, 5 K, not-a-knot through the nodes. The ten-node catheter follows every
    // spatial family to well under a millimetre over 200 mm (measured: helix ≤ 0.13 mm,
    // 3-D S-curve ≤ 0.008 mm, turning bend ≤ 0.023 mm at the tip).
    for shape in ["helix", "s-curve-3d", "bend-twisting"] {
        let errors = tip_errors("sensors/mcf-4core-catheter.yaml", shape, "5");
        assert!(
            errors.iter().all(|e| *e < 1.0),
            "catheter {shape}: {errors:?}"
        );
    }
    // The four-node needle cannot: one node per 40 mm or so does not sample a bend that
    // turns, so its tip misses by mm (measured: 3-D S-curve 1.8 mm, turning bend 23 mm,
    // and on the family's tighter helices 33 and 137 mm over 165 mm). Reported, and held
    // only to being finite and to the exact constant frame each family starts from.
    for shape in ["helix", "s-curve-3d", "bend-twisting"] {
        let errors = tip_errors("sensors/needle-three-fiber.yaml", shape, "5");
        assert!(
            errors.iter().all(|e| e.is_finite()),
            "needle {shape}: {errors:?}"
        );
    }
    let helix = tip_errors("sensors/needle-three-fiber.yaml", "helix", "5");
    assert!(
        helix[0] < 1e-8,
        "the helix family's first frame is a plain circle: {helix:?}"
    );
}

/// The spun seven-core fiber: the forward model follows each outer core along its helix
/// through the grating (Gauss–Legendre over the 5 mm window); the model's node matrix uses
/// the closed-form mean, the lever arm shrunk by sinc(120°/2). Constant bends in every
/// direction then come back exactly. Read at the grating centre instead, the simulated
/// cores see the full 35 µm arm and the bend reads 1/0.827 times too tight: the averaging
/// is what makes helical cores usable.
#[test]
fn helical_cores_are_averaged_over_each_grating() {
    let sensor = "sensors/mcf-7core-helical.yaml";
    for e in tip_errors_with(sensor, "bend-direction", "8", &["--grating-average"]) {
        assert!(e < 1e-8, "averaged gratings: tip error {e} mm");
    }
    let point = tip_errors_with(sensor, "bend-direction", "8", &[]);
    assert!(
        point.iter().skip(1).all(|e| *e > 1.0),
        "point strains: {point:?}"
    );
}

/// `simulate --twist-rate-rad-per-mm`: the spun seven-core fiber twisting at 0.004 rad/mm
/// while it bends (constant bends in four directions, 8 K) comes back as the circle it is
/// through `reconstruct`'s twist estimate; the same frames read by the sensor with the
/// twist assumed zero miss by tens of millimetres (the section has turned by
/// 0.004·400 mm = 1.6 rad at the tip). A planar family cannot carry a twist.
#[test]
fn a_twisting_helical_fiber_is_read_with_its_twist() {
    let sensor = "sensors/mcf-7core-helical.yaml";
    let twist = ["--grating-average", "--twist-rate-rad-per-mm", "0.004"];
    for e in tip_errors_with(sensor, "bend-direction", "8", &twist) {
        assert!(e < 1e-8, "twist estimated: tip error {e} mm");
    }
    // The same simulation, evaluated by a copy that assumes no twist.
    let text = std::fs::read_to_string(format!("{}/{sensor}", env!("CARGO_MANIFEST_DIR")))
        .expect("sensor");
    let zero = scratch("mcf7-twist-zero.yaml");
    std::fs::write(
        &zero,
        text.replace("samples: 801 }", "samples: 801, twist: zero }"),
    )
    .expect("write");
    let stem = format!(
        "{}-bend-direction-{}",
        sensor.replace(['/', '.'], "_"),
        twist.len()
    );
    let (frames, truth) = (
        scratch(&format!("{stem}.csv")),
        scratch(&format!("{stem}.json")),
    );
    let (code, out, err) = bragg(&[
        "evaluate",
        zero.to_str().expect("path"),
        frames.to_str().expect("path"),
        "--truth",
        truth.to_str().expect("path"),
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "evaluate: {err}");
    let report: serde_json::Value = serde_json::from_str(&out).expect("JSON report");
    let misses: Vec<f64> = report["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .map(|f| f["tip_error_mm"].as_f64().expect("tip error"))
        .collect();
    assert!(misses.iter().all(|e| *e > 10.0), "twist: zero: {misses:?}");
    // The truth records the twist; a planar family refuses it.
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&truth).expect("truth")).expect("JSON");
    assert_eq!(t["twist_rate_rad_per_mm"].as_f64(), Some(0.004));
    let (code, _, err) = bragg(&[
        "simulate",
        &format!("{}/{sensor}", env!("CARGO_MANIFEST_DIR")),
        "--shape",
        "constant",
        "--steps",
        "2",
        "--twist-rate-rad-per-mm",
        "0.004",
        "-o",
        scratch("planar-twist.csv").to_str().expect("path"),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("needs a spatial shape family"), "{err}");
}

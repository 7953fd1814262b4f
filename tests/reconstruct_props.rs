//! Property: whatever rows `bragg reconstruct` is fed, it never crashes. The exit status
//! is 0, 1 or 3 (0 or 3 when the header is good), stdout is valid JSON Lines with one
//! line per row, and the status says whether any row was rejected.

use std::io::Write;
use std::process::{Command, Stdio};

use proptest::prelude::*;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_bragg");
const HEADER: &str = "frame,time_s,f1.aa1,f2.aa1,f1.aa2,f2.aa2,f1.aa3,f2.aa3";
const REFERENCE: [f64; 6] = [1535.0, 1540.0, 1545.0, 1550.0, 1555.0, 1560.0];

struct Outcome {
    code: i32,
    stdout: String,
    stderr: String,
}

fn run(input: &[u8]) -> Outcome {
    let sensor =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sensors/reference-cdm.yaml");
    let mut child = Command::new(BIN)
        .arg("reconstruct")
        .arg(sensor)
        .args(["-", "--samples", "3"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn bragg");
    let mut stdin = child.stdin.take().expect("stdin is piped");
    let data = input.to_vec();
    let writer = std::thread::spawn(move || {
        // bragg may stop reading early (a bad header); that is not a failure here.
        let _ = stdin.write_all(&data);
    });
    let output = child.wait_with_output().expect("wait for bragg");
    writer.join().expect("the writer does not panic");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    Outcome {
        // `None`: killed by a signal (an abort) — never acceptable.
        code: output.status.code().unwrap_or(-1),
        stdout: String::from_utf8(output.stdout).expect("stdout is UTF-8"),
        stderr,
    }
}

/// One field: mostly plausible wavelengths, with everything a broken interrogator or a
/// hand-edited file might put there.
fn field() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (0usize..6, -40.0f64..40.0).prop_map(|(c, d)| format!("{}", REFERENCE[c] + d)),
        1 => any::<f64>().prop_map(|v| v.to_string()),
        1 => any::<i64>().prop_map(|v| v.to_string()),
        1 => prop::sample::select(vec![
            "", "0", "NaN", "nan", "inf", "-inf", "+inf", "1e400", "-0", " 1545 ", "\"1545\"",
            "\"", "\"\"", "1,5", "0x10", "1545.0.0", "١٥٤٥", "\u{feff}1545", "\t",
        ])
        .prop_map(str::to_owned),
        1 => "\\PC{0,12}",
    ]
}

/// A row: usually the right field count (8), sometimes not.
fn row() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::collection::vec(field(), 8..=8),
        1 => prop::collection::vec(field(), 0..12),
    ]
    .prop_map(|fields| fields.join(","))
}

/// Every stdout line parses as JSON, and is a frame or an error record.
fn check_json_lines(stdout: &str) -> Result<Vec<Value>, TestCaseError> {
    let mut records = Vec::new();
    for line in stdout.lines() {
        let value: Value = serde_json::from_str(line)
            .map_err(|e| TestCaseError::fail(format!("not JSON ({e}): {line}")))?;
        prop_assert!(
            value.get("error").is_some() || value.get("centerline_mm").is_some(),
            "neither a frame nor an error record: {line}"
        );
        records.push(value);
    }
    Ok(records)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_rows_after_a_good_header(rows in prop::collection::vec(row(), 0..8)) {
        let mut input = format!("{HEADER}\n");
        for r in &rows {
            input.push_str(r);
            input.push('\n');
        }
        let out = run(input.as_bytes());
        prop_assert!(!out.stderr.contains("panicked"), "panic: {}", out.stderr);
        prop_assert!(out.code == 0 || out.code == 3, "status {}: {}", out.code, out.stderr);
        let records = check_json_lines(&out.stdout)?;
        let rejected = records.iter().filter(|r| r.get("error").is_some()).count();
        // 3 exactly when something was rejected.
        prop_assert_eq!(out.code == 3, rejected > 0, "status {} with {} rejected", out.code, rejected);
        // Every rejected row has a line on stderr, plus the summary (`--samples 3` also
        // draws the coarse-grid warning, which is not about a row).
        if rejected > 0 {
            let about_rows = out.stderr.lines().filter(|l| !l.starts_with("warning:")).count();
            prop_assert_eq!(about_rows, rejected + 1, "stderr: {}", out.stderr);
        }
        // Quoted fields may join lines, but never more records than lines.
        prop_assert!(records.len() <= input.lines().count().saturating_sub(1));
    }

    #[test]
    fn arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let out = run(&bytes);
        prop_assert!(!out.stderr.contains("panicked"), "panic: {}", out.stderr);
        prop_assert!(
            out.code == 0 || out.code == 1 || out.code == 3,
            "status {}: {}",
            out.code,
            out.stderr
        );
        check_json_lines(&out.stdout)?;
    }

    #[test]
    fn arbitrary_text_after_a_good_header(text in "\\PC{0,300}") {
        let input = format!("{HEADER}\n{text}");
        let out = run(input.as_bytes());
        prop_assert!(!out.stderr.contains("panicked"), "panic: {}", out.stderr);
        prop_assert!(out.code == 0 || out.code == 3, "status {}: {}", out.code, out.stderr);
        check_json_lines(&out.stdout)?;
    }
}

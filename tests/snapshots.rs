//! insta snapshots of `bragg check`: the text and JSON reports of every shipped sensor
//! (`sensors/*.yaml`, listed at run time so sensors added later are covered), and the
//! rendered diagnostics of a few invalid fixtures.
//!
//! New or changed snapshots: `INSTA_UPDATE=always cargo test -p bragg --test snapshots`,
//! then read every changed `.snap` file before committing it. With `CI=true` a missing
//! snapshot fails.
//!
//! Platform stability: JSON floats are rounded to 10 significant digits and values below
//! 1e-12 in magnitude (round-off where the exact value is 0) become 0; in the text report,
//! a printed negative zero (`-0.000…`) is written as ` 0.000…` (same width).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Run `bragg check [--format json] <file>` from the package root.
fn check(file: &str, json: bool) -> (i32, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_bragg"));
    cmd.arg("check");
    if json {
        cmd.args(["--format", "json"]);
    }
    let out = cmd
        .arg(file)
        .current_dir(root())
        .output()
        .expect("run bragg");
    assert!(
        out.stderr.is_empty(),
        "{file}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let code = out.status.code().expect("exit code");
    (code, String::from_utf8(out.stdout).expect("UTF-8 output"))
}

fn shipped_sensors() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("sensors"))
        .expect("sensors/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no sensors/*.yaml");
    files
}

/// Round every float to 10 significant digits; flush |x| < 1e-12 to 0.
fn round_floats(v: &mut Value) {
    match v {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or_default();
            let r = if x.abs() < 1e-12 {
                0.0
            } else {
                format!("{x:.9e}").parse::<f64>().unwrap_or(x)
            };
            if let Some(rounded) = serde_json::Number::from_f64(r) {
                *n = rounded;
            }
        }
        Value::Array(items) => items.iter_mut().for_each(round_floats),
        Value::Object(map) => map.values_mut().for_each(round_floats),
        _ => {}
    }
}

/// `-0.000…` (a printed negative zero) → ` 0.000…`, keeping the column width.
fn normalise_negative_zeros(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("-0.") {
        let digits = rest[at + 3..]
            .chars()
            .take_while(char::is_ascii_digit)
            .count();
        let all_zero = digits > 0 && rest[at + 3..at + 3 + digits].bytes().all(|b| b == b'0');
        let starts_number = rest[..at]
            .chars()
            .last()
            .is_none_or(|c| !c.is_ascii_digit());
        out.push_str(&rest[..at]);
        // A space, not nothing: the text report right-aligns its columns.
        out.push(if all_zero && starts_number { ' ' } else { '-' });
        out.push_str("0.");
        rest = &rest[at + 3..];
    }
    out.push_str(rest);
    out
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .expect("file name")
        .to_string_lossy()
        .into_owned()
}

#[test]
fn shipped_sensors_text_reports() {
    for path in shipped_sensors() {
        let file = format!("sensors/{}.yaml", stem(&path));
        let (code, stdout) = check(&file, false);
        insta::with_settings!({ description => format!("bragg check {file} (exit {code})"), omit_expression => true }, {
            insta::assert_snapshot!(format!("check_text__{}", stem(&path)), normalise_negative_zeros(&stdout));
        });
    }
}

#[test]
fn shipped_sensors_json_reports() {
    for path in shipped_sensors() {
        let file = format!("sensors/{}.yaml", stem(&path));
        let (code, stdout) = check(&file, true);
        let mut report: Value = serde_json::from_str(&stdout).expect("one JSON object");
        round_floats(&mut report);
        insta::with_settings!({ description => format!("bragg check --format json {file} (exit {code})"), omit_expression => true }, {
            insta::assert_json_snapshot!(format!("check_json__{}", stem(&path)), report);
        });
    }
}

#[test]
fn rendered_diagnostics_of_invalid_fixtures() {
    for name in [
        "syntax-error",
        "type-error",
        "unknown-field-nested",
        "several-errors",
        "d1-lumen-circle-diameter",
    ] {
        let file = format!("tests/fixtures/invalid/{name}.yaml");
        let (code, stdout) = check(&file, false);
        assert_eq!(code, 1, "{file}");
        insta::with_settings!({ description => format!("bragg check {file} (exit {code})"), omit_expression => true }, {
            insta::assert_snapshot!(format!("invalid_text__{name}"), stdout);
        });
    }
}

#[test]
fn float_rounding_and_zero_normalisation() {
    let mut v = serde_json::json!({ "a": 0.095525444554421_63, "b": [1.0, -3e-17, 7], "c": "x" });
    round_floats(&mut v);
    assert_eq!(
        v,
        serde_json::json!({ "a": 0.09552544455, "b": [1.0, 0.0, 7], "c": "x" })
    );
    assert_eq!(
        normalise_negative_zeros("x -0.000000 y -0.000100 z 1-0.0 [-0.0]"),
        "x  0.000000 y -0.000100 z 1-0.0 [ 0.0]"
    );
}

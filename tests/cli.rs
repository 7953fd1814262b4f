//! The `bragg` binary: exit status 0 for valid inputs, 1 for invalid or unreadable ones,
//! 2 for usage errors; never a panic (Rust's panic status is 101), on any input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_bragg");

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn bragg(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .output()
        .expect("run the bragg binary")
}

fn code(out: &Output) -> i32 {
    out.status
        .code()
        .expect("bragg exited normally (not by a signal)")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8(bytes.to_vec()).expect("bragg writes UTF-8")
}

fn yaml_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    files.sort();
    files
}

/// A scratch directory for files the tests write (cargo's per-target temporary dir).
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli-tests")
        .join(name);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

fn rel(path: &Path) -> String {
    path.strip_prefix(root())
        .unwrap_or(path)
        .display()
        .to_string()
}

#[test]
fn fixture_exit_codes_match_their_folder_in_both_formats() {
    let mut checked = 0;
    for (folder, expected) in [("valid", 0), ("warnings", 0), ("invalid", 1)] {
        for file in yaml_files(&root().join("tests/fixtures").join(folder)) {
            let file = rel(&file);
            let out = bragg(&["check", &file]);
            assert_eq!(code(&out), expected, "{file}: {}", text(&out.stdout));
            assert!(
                out.stderr.is_empty(),
                "{file}: stderr {}",
                text(&out.stderr)
            );
            let first = text(&out.stdout)
                .lines()
                .next()
                .unwrap_or_default()
                .to_owned();
            let verdict = if expected == 0 {
                "is valid"
            } else {
                ": invalid, "
            };
            assert!(
                first.starts_with(&file) && first.contains(verdict),
                "{first}"
            );

            let out = bragg(&["check", "--format", "json", &file]);
            assert_eq!(code(&out), expected, "{file} (json)");
            let stdout = text(&out.stdout);
            assert_eq!(stdout.lines().count(), 1, "{file}: one JSON line per file");
            let report: serde_json::Value = serde_json::from_str(&stdout).expect("valid JSON");
            assert_eq!(report["file"], file.as_str());
            assert_eq!(report["valid"], expected == 0, "{file}");
            let errors = report["errors"].as_array().expect("errors array");
            assert_eq!(errors.is_empty(), expected == 0, "{file}");
            // The report carries exactly what the library found.
            let bytes = std::fs::read(root().join(&file)).expect("read fixture");
            let (n_errors, n_warnings) = match bragg_model::load(&bytes) {
                Ok(v) => (0, v.warnings.len()),
                Err(d) => {
                    let e = d.iter().filter(|d| d.is_error()).count();
                    (e, d.len() - e)
                }
            };
            assert_eq!(errors.len(), n_errors, "{file}");
            assert_eq!(
                report["warnings"].as_array().map(Vec::len),
                Some(n_warnings)
            );
            checked += 1;
        }
    }
    assert!(checked > 60, "only {checked} fixtures");
}

#[test]
fn usage_errors_exit_with_2() {
    for args in [
        &[][..],
        &["check"],
        &["check", "--bogus", "sensors/reference-cdm.yaml"],
        &["check", "--format", "yaml", "sensors/reference-cdm.yaml"],
        &["check", "--format"],
        &["frobnicate"],
        &["--bogus"],
        &["schema", "--output"],
        &["schema", "extra-argument"],
    ] {
        let out = bragg(args);
        assert_eq!(code(&out), 2, "bragg {args:?}: {}", text(&out.stderr));
        assert!(
            out.stdout.is_empty(),
            "bragg {args:?}: usage errors go to stderr"
        );
        assert!(!text(&out.stderr).contains("panicked"), "bragg {args:?}");
        let stderr = text(&out.stderr);
        assert!(
            stderr.contains("error:") || stderr.contains("Usage:"),
            "bragg {args:?}: {stderr}"
        );
    }
}

#[test]
fn help_and_version_exit_with_0() {
    for args in [
        &["--help"][..],
        &["-h"],
        &["--version"],
        &["check", "--help"],
        &["help"],
    ] {
        let out = bragg(args);
        assert_eq!(code(&out), 0, "bragg {args:?}");
        assert!(!out.stdout.is_empty(), "bragg {args:?}");
    }
    let version = text(&bragg(&["--version"]).stdout);
    assert_eq!(
        version.trim(),
        format!("bragg {}", env!("CARGO_PKG_VERSION"))
    );
}

#[test]
fn unreadable_files_are_invalid_not_usage_errors() {
    let dir = scratch("unreadable");
    for path in [
        root().join("tests/fixtures/does-not-exist.yaml"),
        dir.clone(), // a directory
    ] {
        let p = path.display().to_string();
        let out = bragg(&["check", &p]);
        assert_eq!(code(&out), 1, "{p}");
        assert!(text(&out.stdout).contains("cannot read the file"), "{p}");
        let out = bragg(&["check", "--format", "json", &p]);
        let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        assert_eq!(report["valid"], false);
        let message = report["errors"][0]["message"].as_str().unwrap_or_default();
        assert!(message.starts_with("cannot read the file"), "{message}");
    }
}

#[test]
fn several_files_report_each_and_fail_if_any_fails() {
    let valid = "tests/fixtures/valid/two-core-rod.yaml";
    let invalid = "tests/fixtures/invalid/several-errors.yaml";
    let out = bragg(&["check", valid, invalid, valid]);
    assert_eq!(code(&out), 1);
    let stdout = text(&out.stdout);
    assert_eq!(stdout.matches("`two-core-rod` is valid").count(), 2);
    assert!(
        stdout.contains(&format!("{invalid}: invalid, 9 errors")),
        "{stdout}"
    );

    let out = bragg(&["check", "--format", "json", valid, invalid]);
    assert_eq!(code(&out), 1);
    let lines: Vec<serde_json::Value> = text(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    assert_eq!(lines.len(), 2);
    assert_eq!(lines[0]["valid"], true);
    assert_eq!(lines[1]["valid"], false);
    assert_eq!(lines[1]["errors"].as_array().map(Vec::len), Some(9));

    let out = bragg(&["check", valid, valid]);
    assert_eq!(code(&out), 0);
}

#[test]
fn text_output_has_no_colour_when_not_a_terminal() {
    for file in [
        "sensors/reference-cdm.yaml",
        "tests/fixtures/invalid/syntax-error.yaml",
        "tests/fixtures/warnings/ill-conditioned.yaml",
    ] {
        // Without NO_COLOR too: stdout is a pipe here.
        let out = Command::new(BIN)
            .args(["check", file])
            .current_dir(root())
            .env_remove("NO_COLOR")
            .output()
            .expect("run bragg");
        assert!(
            !out.stdout.contains(&0x1b),
            "{file}: ANSI escape in piped output"
        );
    }
}

#[test]
fn hostile_files_exit_1_without_panicking() {
    let dir = scratch("hostile");
    let mut cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty", Vec::new()),
        ("whitespace", b" \n\t\n".to_vec()),
        ("invalid-utf8", b"name: \xff\xfe\n".to_vec()),
        ("nul", b"\0\0\0".to_vec()),
        ("binary", (0..=255u8).cycle().take(4096).collect()),
        ("deep", "[".repeat(10_000).into_bytes()),
        ("scalar", b"just a string".to_vec()),
        ("list", b"- a\n- b\n".to_vec()),
        (
            "huge-number",
            b"name: x\nsensor_length_mm: 1e999\n".to_vec(),
        ),
    ];
    let mut laughs = String::from("a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n");
    for (prev, name) in ["a", "b", "c", "d", "e", "f", "g", "h"]
        .iter()
        .zip(["b", "c", "d", "e", "f", "g", "h", "i"])
    {
        laughs.push_str(&format!(
            "{name}: &{name} [{}]\n",
            vec![format!("*{prev}"); 9].join(", ")
        ));
    }
    cases.push(("billion-laughs", laughs.into_bytes()));
    for (name, bytes) in &cases {
        let path = dir.join(format!("{name}.yaml"));
        std::fs::write(&path, bytes).expect("write case");
        let p = path.display().to_string();
        for format in ["text", "json"] {
            let out = bragg(&["check", "--format", format, &p]);
            assert_eq!(code(&out), 1, "{name} ({format}): {}", text(&out.stderr));
            assert!(out.stderr.is_empty(), "{name}: {}", text(&out.stderr));
            let stdout = text(&out.stdout);
            if format == "json" {
                let report: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
                assert_eq!(report["valid"], false);
                assert!(
                    !report["errors"][0]["message"]
                        .as_str()
                        .unwrap_or("")
                        .is_empty()
                );
            } else {
                assert!(stdout.contains(": invalid, 1 error"), "{name}: {stdout}");
            }
        }
    }
}

#[test]
fn schema_is_written_to_a_directory_or_stdout() {
    let out = bragg(&["schema"]);
    assert_eq!(code(&out), 0);
    assert_eq!(text(&out.stdout), bragg_desc::schema_json());

    let dir = scratch("schema-out").join("nested/dir");
    let _ = std::fs::remove_dir_all(&dir);
    let out = bragg(&["schema", "-o", &dir.display().to_string()]);
    assert_eq!(code(&out), 0, "{}", text(&out.stderr));
    let written = std::fs::read_to_string(dir.join("sensor.schema.json")).expect("written");
    assert_eq!(written, bragg_desc::schema_json());
    assert!(text(&out.stderr).contains("sensor.schema.json"));

    // A path that cannot be a directory: an error, not a usage error.
    let file = scratch("schema-out").join("a-file");
    std::fs::write(&file, "x").expect("write");
    let out = bragg(&["schema", "--output", &file.display().to_string()]);
    assert_eq!(code(&out), 1);
    assert!(
        text(&out.stderr).starts_with("error: cannot write"),
        "{}",
        text(&out.stderr)
    );
}

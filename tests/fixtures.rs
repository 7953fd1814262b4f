//! Every fixture under `tests/fixtures/` loads (bytes → `bragg_model::load`) to exactly
//! the diagnostics its header states: nothing missing, nothing extra.
//!
//! A fixture's header is its leading `#` comment lines. Among them:
//!
//! ```text
//! # error: nodes[1].arc_position_mm: does not come after
//! # error at 6:19: sensor_length_mm: invalid type: string "40 mm", expected f64
//! #   hint: numbers are plain decimals
//! # warning: nodes[0].lever_arms: condition number 1.0100e3
//! ```
//!
//! `error`/`warning` is the severity; `at L:C` (optional) the 1-based line and column the
//! diagnostic must carry (without it, the diagnostic must carry none); then the field path,
//! exactly (`-` for the document as a whole), a `: `, and a substring of the message. An
//! indented `hint:` line requires the preceding expectation's hint to contain that text.
//! Other header lines are free text.
//!
//! Folders: `invalid/` must fail with at least one stated error, `warnings/` must pass
//! with at least one stated warning, `valid/` must pass with no diagnostics at all.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use bragg_model::{Diagnostic, Location, Severity};

#[derive(Debug)]
struct Expected {
    severity: Severity,
    location: Option<(usize, usize)>,
    path: String,
    message: String,
    hint: Option<String>,
    header_line: usize,
}

impl Expected {
    fn matches(&self, d: &Diagnostic) -> bool {
        d.severity == self.severity
            && d.path == self.path
            && d.message.contains(&self.message)
            && d.location.map(|l| (l.line, l.column)) == self.location
            && self
                .hint
                .as_ref()
                .is_none_or(|h| d.hint.as_deref().is_some_and(|dh| dh.contains(h.as_str())))
    }
}

/// The expectations stated in a fixture's leading comment lines.
fn expectations(text: &str) -> Result<Vec<Expected>, String> {
    let mut out: Vec<Expected> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let Some(comment) = line.strip_prefix('#') else {
            break;
        };
        let body = comment.strip_prefix(' ').unwrap_or(comment);
        if let Some(hint) = body.strip_prefix("  hint: ") {
            let last = out
                .last_mut()
                .ok_or_else(|| format!("header line {}: a hint before any error", i + 1))?;
            if last.hint.replace(hint.to_owned()).is_some() {
                return Err(format!("header line {}: a second hint", i + 1));
            }
            continue;
        }
        let (severity, rest) = if let Some(rest) = body.strip_prefix("error") {
            (Severity::Error, rest)
        } else if let Some(rest) = body.strip_prefix("warning") {
            (Severity::Warning, rest)
        } else {
            continue;
        };
        let bad = || format!("header line {}: cannot read `{body}`", i + 1);
        let (location, rest) = if let Some(rest) = rest.strip_prefix(" at ") {
            let (at, rest) = rest.split_once(": ").ok_or_else(bad)?;
            let (l, c) = at.split_once(':').ok_or_else(bad)?;
            let l = l.parse().map_err(|_| bad())?;
            let c = c.parse().map_err(|_| bad())?;
            (Some((l, c)), rest)
        } else if let Some(rest) = rest.strip_prefix(": ") {
            (None, rest)
        } else {
            return Err(bad());
        };
        let (path, message) = rest.split_once(": ").ok_or_else(bad)?;
        if message.trim().is_empty() {
            return Err(bad());
        }
        out.push(Expected {
            severity,
            location,
            path: if path == "-" {
                String::new()
            } else {
                path.to_owned()
            },
            message: message.to_owned(),
            hint: None,
            header_line: i + 1,
        });
    }
    Ok(out)
}

fn fixture_files(folder: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(folder);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|entry| entry.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    files.sort();
    files
}

fn show(diagnostics: &[Diagnostic]) -> String {
    let mut s = String::new();
    for d in diagnostics {
        let _ = writeln!(s, "      {d}");
    }
    s
}

/// Check one fixture; `Err` describes every mismatch.
fn check(path: &Path, folder: &str) -> Result<(), String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read: {e}"))?;
    let text = std::str::from_utf8(&bytes).map_err(|e| format!("fixture is not UTF-8: {e}"))?;
    let expected = expectations(text)?;
    let errors = expected
        .iter()
        .filter(|e| e.severity == Severity::Error)
        .count();
    let warnings = expected.len() - errors;
    match folder {
        "invalid" if errors == 0 => return Err("states no `# error:`".into()),
        "warnings" if errors > 0 || warnings == 0 => {
            return Err("must state warnings and no errors".into());
        }
        "valid" if !expected.is_empty() => return Err("must state no diagnostics".into()),
        _ => {}
    }
    let diagnostics = match bragg_model::load(&bytes) {
        Ok(validated) if folder == "invalid" => {
            return Err(format!(
                "loaded as valid, with warnings:\n{}",
                show(&validated.warnings)
            ));
        }
        Ok(validated) => validated.warnings,
        Err(diagnostics) if folder != "invalid" => {
            return Err(format!("failed to load:\n{}", show(&diagnostics)));
        }
        Err(diagnostics) => diagnostics.into_vec(),
    };
    let mut problems = String::new();
    // A located diagnostic's byte index must be on its stated line (the CLI's snippet
    // is cut at the index).
    for d in &diagnostics {
        if let Some(loc) = d.location {
            let from_index = Location::from_index(&bytes, loc.index);
            if from_index.line != loc.line {
                let _ = writeln!(
                    problems,
                    "    byte index {} is on line {}, the diagnostic says line {}: {d}",
                    loc.index, from_index.line, loc.line
                );
            }
        }
    }
    let mut used = vec![false; diagnostics.len()];
    for e in &expected {
        match (0..diagnostics.len()).find(|&i| !used[i] && e.matches(&diagnostics[i])) {
            Some(i) => used[i] = true,
            None => {
                let _ = writeln!(
                    problems,
                    "    missing (header line {}): {e:?}",
                    e.header_line
                );
            }
        }
    }
    for (d, used) in diagnostics.iter().zip(&used) {
        if !used {
            let _ = writeln!(problems, "    not stated in the header: {d}");
        }
    }
    // Errors come before warnings (validate's contract).
    if let Some(first_warning) = diagnostics.iter().position(|d| !d.is_error())
        && diagnostics[first_warning..]
            .iter()
            .any(Diagnostic::is_error)
    {
        let _ = writeln!(problems, "    an error is listed after a warning");
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{problems}    all diagnostics:\n{}",
            show(&diagnostics)
        ))
    }
}

fn check_folder(folder: &str, at_least: usize) {
    let files = fixture_files(folder);
    assert!(
        files.len() >= at_least,
        "expected at least {at_least} fixtures in tests/fixtures/{folder}, found {}",
        files.len()
    );
    let mut failures = String::new();
    for file in &files {
        if let Err(why) = check(file, folder) {
            let _ = writeln!(failures, "{}:\n{why}", file.display());
        }
    }
    assert!(failures.is_empty(), "fixture mismatches:\n{failures}");
}

#[test]
fn invalid_fixtures_produce_exactly_their_stated_errors() {
    check_folder("invalid", 50);
}

#[test]
fn warning_fixtures_validate_with_exactly_their_stated_warnings() {
    check_folder("warnings", 3);
}

#[test]
fn valid_fixtures_validate_without_diagnostics() {
    check_folder("valid", 7);
}

#[test]
fn header_reader_reads_every_form() {
    let text = "# free text\n# error at 3:20: nodes[1].id: duplicate\n#   hint: unique\n\
                # warning: -: whole document\nname: x\n# error: not: a header line\n";
    let e = expectations(text).expect("well-formed header");
    assert_eq!(e.len(), 2);
    assert_eq!(e[0].severity, Severity::Error);
    assert_eq!(e[0].location, Some((3, 20)));
    assert_eq!(e[0].path, "nodes[1].id");
    assert_eq!(e[0].message, "duplicate");
    assert_eq!(e[0].hint.as_deref(), Some("unique"));
    assert_eq!(e[1].severity, Severity::Warning);
    assert_eq!(e[1].path, "");
    assert_eq!(e[1].location, None);
    // A malformed expectation is an error, not silently free text.
    assert!(expectations("# error 3:20 x\n").is_err());
    assert!(expectations("# error: path-only\n").is_err());
    assert!(expectations("#   hint: orphan\n").is_err());
}

#[test]
fn an_expectation_does_not_match_a_different_diagnostic() {
    let e = &expectations("# error at 2:3: a.b: wrong\n#   hint: fix\n").expect("header")[0];
    let d = Diagnostic::error("a.b", "something wrong here", Some("fix it")).at(Location {
        line: 2,
        column: 3,
        index: 9,
    });
    assert!(e.matches(&d));
    assert!(!e.matches(&Diagnostic {
        path: "a".into(),
        ..d.clone()
    }));
    assert!(!e.matches(&Diagnostic {
        location: None,
        ..d.clone()
    }));
    assert!(!e.matches(&Diagnostic {
        hint: None,
        ..d.clone()
    }));
    assert!(!e.matches(&Diagnostic {
        severity: Severity::Warning,
        ..d.clone()
    }));
    assert!(!e.matches(&Diagnostic {
        message: "other".into(),
        ..d
    }));
}

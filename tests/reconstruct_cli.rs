//! The contract of `bragg reconstruct`, tested on the binary: header checks, bad rows as
//! error records with their frame ids and line numbers, exit statuses, `frame`/`time_s`
//! pass-through, `--reference`, `--format csv`, `--samples`, `-o`, stdin, live streaming,
//! constant memory, hostile input; and snapshots of `bragg compile` for every shipped
//! sensor and of `bragg reconstruct` on `tests/fixtures/frames/reference-cdm.csv`.
//!
//! Expected numbers come from the contract and closed forms (a straight sensor has x = 0
//! and y = s; a reference equal to the frame makes it straight), never from the program's
//! own output; the snapshots guard behaviour, not numbers.

use std::ffi::OsString;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use approx::assert_abs_diff_eq;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_bragg");
/// The grating columns of `sensors/reference-cdm.yaml`, in the description's order.
const HEADER: &str = "f1.aa1,f2.aa1,f1.aa2,f2.aa2,f1.aa3,f2.aa3";
/// Its reference wavelengths, nm, in `HEADER` order.
const REFERENCE: [f64; 6] = [1535.0, 1540.0, 1545.0, 1550.0, 1555.0, 1560.0];
/// Its flexible length L, mm, and default output sample count (every 0.1 mm).
const LENGTH_MM: f64 = 35.0;
const DEFAULT_SAMPLES: usize = 351;
/// How long a live-streaming read may take before the test gives up.
const LIVE_TIMEOUT: Duration = Duration::from_secs(20);

// ---------------------------------------------------------------------------------------
// Helpers

fn repo(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

fn sensor() -> PathBuf {
    repo("sensors/reference-cdm.yaml")
}

/// A fresh path in this test binary's scratch directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("reconstruct_cli");
    std::fs::create_dir_all(&dir).expect("create the scratch directory");
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

fn write_file(name: &str, contents: &[u8]) -> PathBuf {
    let path = scratch(name);
    std::fs::write(&path, contents).expect("write a scratch file");
    path
}

/// The outcome of one run of the binary.
struct Run {
    code: i32,
    stdout: Vec<u8>,
    stderr: String,
}

impl Run {
    fn text(&self) -> &str {
        std::str::from_utf8(&self.stdout).expect("stdout is UTF-8")
    }

    fn lines(&self) -> Vec<&str> {
        self.text().lines().collect()
    }

    /// Every stdout line parsed as JSON (failing the test if one is not).
    fn json(&self) -> Vec<Value> {
        self.lines()
            .iter()
            .map(|line| {
                serde_json::from_str(line)
                    .unwrap_or_else(|e| panic!("stdout line is not JSON ({e}): {line}"))
            })
            .collect()
    }

    fn stderr_lines(&self) -> Vec<&str> {
        self.stderr.lines().collect()
    }
}

/// Run `bragg ARGS` with `stdin` as its standard input.
fn bragg<S: Into<OsString>>(args: impl IntoIterator<Item = S>, stdin: &[u8]) -> Run {
    let mut child = Command::new(BIN)
        .args(args.into_iter().map(Into::into))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn bragg");
    let mut pipe = child.stdin.take().expect("stdin is piped");
    let input = stdin.to_vec();
    // A separate writer, so a large input cannot deadlock against a full stdout pipe. The
    // process may exit before reading everything (a bad header): ignore the broken pipe.
    let writer = std::thread::spawn(move || {
        let _ = pipe.write_all(&input);
    });
    let output = child.wait_with_output().expect("wait for bragg");
    writer.join().expect("the stdin writer does not panic");
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(
        !stderr.contains("panicked"),
        "bragg panicked; stderr:\n{stderr}"
    );
    Run {
        code: output
            .status
            .code()
            .unwrap_or_else(|| panic!("bragg was killed by a signal; stderr:\n{stderr}")),
        stdout: output.stdout,
        stderr,
    }
}

/// `bragg reconstruct <reference sensor> ARGS` with `stdin`.
fn reconstruct(args: &[&str], stdin: &[u8]) -> Run {
    let mut all: Vec<OsString> = vec!["reconstruct".into(), sensor().into()];
    all.extend(args.iter().map(OsString::from));
    bragg(all, stdin)
}

/// One CSV row of numbers (Rust's shortest round-trip formatting).
fn row(values: &[f64]) -> String {
    values
        .iter()
        .map(f64::to_string)
        .collect::<Vec<_>>()
        .join(",")
}

/// A CSV file: the header, then the rows, each ended by `\n`.
fn csv_text(header: &str, rows: &[String]) -> Vec<u8> {
    let mut text = format!("{header}\n");
    for r in rows {
        text.push_str(r);
        text.push('\n');
    }
    text.into_bytes()
}

/// An in-plane bend: fiber 1 (columns 0, 2, 4) stretched by `pm` picometres, fiber 2
/// compressed by as much. Fiber 1 sits on the +x side, so this bends toward +x.
fn bend(pm: f64) -> [f64; 6] {
    let mut values = REFERENCE;
    for (c, v) in values.iter_mut().enumerate() {
        let sign = if c % 2 == 0 { 1.0 } else { -1.0 };
        *v += sign * pm * 1e-3;
    }
    values
}

/// The output grid s_i = i·L/(N−1), mm.
fn grid(samples: usize) -> Vec<f64> {
    (0..samples)
        .map(|i| i as f64 * LENGTH_MM / (samples - 1) as f64)
        .collect()
}

fn number(value: &Value) -> f64 {
    value
        .as_f64()
        .unwrap_or_else(|| panic!("not a number: {value}"))
}

/// The centreline of a frame record as (x, y) pairs.
fn centerline(frame: &Value) -> Vec<(f64, f64)> {
    frame["centerline_mm"]
        .as_array()
        .unwrap_or_else(|| panic!("no centerline_mm in {frame}"))
        .iter()
        .map(|p| (number(&p[0]), number(&p[1])))
        .collect()
}

/// Assert a frame record is the straight sensor: x = 0 and y = s on the output grid.
fn assert_straight(frame: &Value, samples: usize) {
    let points = centerline(frame);
    assert_eq!(points.len(), samples, "centreline length");
    for ((x, y), s) in points.iter().zip(grid(samples)) {
        assert_abs_diff_eq!(*x, 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(*y, s, epsilon = 1e-9);
    }
    assert_abs_diff_eq!(number(&frame["tip_mm"][0]), 0.0, epsilon = 1e-12);
    assert_abs_diff_eq!(number(&frame["tip_mm"][1]), LENGTH_MM, epsilon = 1e-9);
    assert_abs_diff_eq!(number(&frame["tip_angle_deg"]), 0.0, epsilon = 1e-9);
}

fn is_error_record(value: &Value) -> bool {
    value.get("error").is_some()
}

/// Assert an error record is exactly `{"frame", "row", "error"}` with these values, and
/// that its message contains every one of `mentions`.
fn assert_error_record(record: &Value, frame: &Value, row: u64, mentions: &[&str]) {
    let object = record
        .as_object()
        .unwrap_or_else(|| panic!("not an object: {record}"));
    let mut keys: Vec<&str> = object.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(keys, ["error", "frame", "row"], "keys of {record}");
    assert_eq!(&record["frame"], frame, "frame id of {record}");
    assert_eq!(record["row"].as_u64(), Some(row), "row of {record}");
    let message = record["error"].as_str().expect("error is a string");
    for m in mentions {
        assert!(message.contains(m), "`{message}` should mention `{m}`");
    }
}

// ---------------------------------------------------------------------------------------
// Header

#[test]
fn unknown_column_is_named_and_exits_1() {
    let input = csv_text(&format!("{HEADER},temp_c"), &[row(&REFERENCE) + ",21"]);
    let run = reconstruct(&[], &input);
    assert_eq!(run.code, 1, "stderr: {}", run.stderr);
    assert!(run.stdout.is_empty(), "no output for an unusable header");
    assert!(run.stderr.contains("`temp_c`"), "stderr: {}", run.stderr);
    assert!(
        run.stderr.contains("unknown column"),
        "stderr: {}",
        run.stderr
    );
}

#[test]
fn missing_column_is_named_and_exits_1() {
    let header = "frame,f1.aa1,f2.aa1,f1.aa2,f1.aa3,f2.aa3";
    let input = csv_text(header, &["0,1535,1540,1545,1555,1560".to_owned()]);
    let run = reconstruct(&[], &input);
    assert_eq!(run.code, 1, "stderr: {}", run.stderr);
    assert!(run.stdout.is_empty());
    assert!(run.stderr.contains("f2.aa2"), "stderr: {}", run.stderr);
    assert!(run.stderr.contains("missing"), "stderr: {}", run.stderr);
    // Only the missing one is named as missing.
    let missing_part = &run.stderr[run.stderr.find("missing").expect("named")..];
    assert!(!missing_part.contains("f1.aa1"), "stderr: {}", run.stderr);
}

#[test]
fn duplicate_columns_are_named_and_exit_1() {
    for header in [
        format!("{HEADER},f1.aa2"),
        format!("frame,{HEADER},frame"),
        format!("time_s,time_s,{HEADER}"),
    ] {
        let duplicated = if header.ends_with("f1.aa2") {
            "f1.aa2"
        } else if header.starts_with("frame") {
            "frame"
        } else {
            "time_s"
        };
        let run = reconstruct(&[], &csv_text(&header, &[]));
        assert_eq!(run.code, 1, "{header}: stderr: {}", run.stderr);
        assert!(run.stdout.is_empty());
        assert!(
            run.stderr.contains(&format!("`{duplicated}`")) && run.stderr.contains("twice"),
            "{header}: stderr: {}",
            run.stderr
        );
    }
}

#[test]
fn header_from_a_reference_file_is_checked_too() {
    let reference = write_file(
        "reference-bad-header.csv",
        &csv_text(
            "f1.aa1,f2.aa1,f1.aa2,f2.aa2,f1.aa3,oops",
            &[row(&REFERENCE)],
        ),
    );
    let reference = reference.to_str().expect("UTF-8 path");
    let run = reconstruct(
        &["--reference", reference],
        &csv_text(HEADER, &[row(&REFERENCE)]),
    );
    assert_eq!(run.code, 1, "stderr: {}", run.stderr);
    assert!(run.stdout.is_empty());
    assert!(run.stderr.contains("`oops`"), "stderr: {}", run.stderr);
}

// ---------------------------------------------------------------------------------------
// Bad rows

/// One row of the mixed file: its bytes, and what it should come out as.
struct Case {
    bytes: Vec<u8>,
    /// `None` for a good frame; else words the error message must contain.
    error: Option<&'static [&'static str]>,
}

fn good(values: &[f64]) -> Case {
    Case {
        bytes: row(values).into_bytes(),
        error: None,
    }
}

fn bad(bytes: &[u8], mentions: &'static [&'static str]) -> Case {
    Case {
        bytes: bytes.to_vec(),
        error: Some(mentions),
    }
}

/// Good frames, then every kind of bad row, then good frames (without the `frame`
/// column; `mixed_file` adds it).
fn mixed_cases() -> Vec<Case> {
    vec![
        good(&REFERENCE),
        good(&bend(300.0)),
        // A missing value: the row stops one field short.
        bad(b"1535,1540,1545,1550,1555", &["expected", "fields"]),
        bad(b"1535,,1545,1550,1555,1560", &["`f2.aa1`", "empty"]),
        bad(b"1535,1540,abc,1550,1555,1560", &["`f1.aa2`", "`abc`"]),
        bad(b"1535,1540,1545,NaN,1555,1560", &["`f2.aa2`", "finite"]),
        bad(b"1535,1540,1545,1550,inf,1560", &["`f1.aa3`", "finite"]),
        bad(b"1535,1540,1545,1550,1555,-inf", &["`f2.aa3`", "finite"]),
        // Overflows to infinity when parsed.
        bad(b"1e400,1540,1545,1550,1555,1560", &["`f1.aa1`", "finite"]),
        // A lost peak, reported as 0 nm.
        bad(b"1535,1540,1545,1550,1555,0", &["`f2.aa3`", "plausible"]),
        // Far outside any grating's window.
        bad(b"1535,2000,1545,1550,1555,1560", &["`f2.aa1`", "plausible"]),
        bad(
            b"1535,1540,1545,1550,1555,1560,1565",
            &["expected", "fields"],
        ),
        bad(b"1535,15\xff40,1545,1550,1555,1560", &["`f2.aa1`", "UTF-8"]),
        good(&bend(-300.0)),
        good(&REFERENCE),
    ]
}

/// The mixed file; with `frame_ids`, a `frame` column of ids 100, 101, …
fn mixed_file(cases: &[Case], frame_ids: bool) -> Vec<u8> {
    let mut text = Vec::new();
    if frame_ids {
        text.extend_from_slice(b"frame,");
    }
    text.extend_from_slice(HEADER.as_bytes());
    text.push(b'\n');
    for (i, case) in cases.iter().enumerate() {
        if frame_ids {
            text.extend_from_slice(format!("{},", 100 + i).as_bytes());
        }
        text.extend_from_slice(&case.bytes);
        text.push(b'\n');
    }
    text
}

/// A frame record's text after its leading `{"frame":ID,`.
fn after_frame_id(line: &str) -> &str {
    assert!(
        line.starts_with("{\"frame\":"),
        "a record starts with its id: {line}"
    );
    let comma = line.find(',').expect("more than the id");
    &line[comma..]
}

fn check_mixed(frame_ids: bool) {
    let cases = mixed_cases();
    let input = mixed_file(&cases, frame_ids);
    let run = reconstruct(&[], &input);
    assert_eq!(run.code, 3, "some frames rejected; stderr: {}", run.stderr);

    // The same good rows alone, with the same header and frame ids.
    let good_only: Vec<&Case> = cases.iter().filter(|c| c.error.is_none()).collect();
    let mut alone = Vec::new();
    if frame_ids {
        alone.extend_from_slice(b"frame,");
    }
    alone.extend_from_slice(HEADER.as_bytes());
    alone.push(b'\n');
    for (i, case) in cases.iter().enumerate() {
        if case.error.is_none() {
            if frame_ids {
                alone.extend_from_slice(format!("{},", 100 + i).as_bytes());
            }
            alone.extend_from_slice(&case.bytes);
            alone.push(b'\n');
        }
    }
    let alone_run = reconstruct(&[], &alone);
    assert_eq!(alone_run.code, 0, "stderr: {}", alone_run.stderr);
    let alone_lines = alone_run.lines();
    assert_eq!(alone_lines.len(), good_only.len());

    let lines = run.lines();
    assert_eq!(lines.len(), cases.len(), "one output line per input row");
    let records = run.json();
    let mut next_good = 0;
    let mut bad_rows = Vec::new();
    for (i, (case, (line, record))) in cases.iter().zip(lines.iter().zip(&records)).enumerate() {
        // Header = line 1, so data row i is line i + 2.
        let input_line = i as u64 + 2;
        // The id: the `frame` column, or the 0-based data-row index.
        let id = if frame_ids {
            Value::from(100 + i as u64)
        } else {
            Value::from(i as u64)
        };
        match case.error {
            None => {
                assert!(!is_error_record(record), "row {input_line}: {record}");
                assert_eq!(record["frame"], id);
                // Byte-identical to the same frame run alone — but for the id when the
                // ids are row indices (the row's index differs in the shorter file).
                let (ours, theirs) = if frame_ids {
                    (*line, alone_lines[next_good])
                } else {
                    (after_frame_id(line), after_frame_id(alone_lines[next_good]))
                };
                assert!(
                    ours == theirs,
                    "row {input_line}: a good frame differs from the same frame run alone"
                );
                next_good += 1;
            }
            Some(mentions) => {
                assert_error_record(record, &id, input_line, mentions);
                bad_rows.push((input_line, id));
            }
        }
    }
    assert_eq!(next_good, good_only.len());

    // stderr: one line per bad row, naming its line and frame, then one summary line.
    let stderr = run.stderr_lines();
    assert_eq!(stderr.len(), bad_rows.len() + 1, "stderr:\n{}", run.stderr);
    for (text, (input_line, id)) in stderr.iter().zip(&bad_rows) {
        let prefix = format!("line {input_line} (frame {id}):");
        assert!(
            text.starts_with(&prefix),
            "`{text}` should start `{prefix}`"
        );
    }
    let summary = stderr.last().expect("a summary line");
    assert!(
        summary.contains(&format!(
            "{} of {} frames rejected",
            bad_rows.len(),
            cases.len()
        )),
        "summary: {summary}"
    );
}

#[test]
fn bad_rows_become_error_records_with_frame_ids_from_the_frame_column() {
    check_mixed(true);
}

#[test]
fn bad_rows_become_error_records_with_row_indices_without_a_frame_column() {
    check_mixed(false);
}

#[test]
fn row_numbers_count_crlf_lines_and_blank_lines() {
    // Lines: 1 header, 2 blank, 3 good, 4 bad, 5 blank, 6 blank, 7 bad, 8 good.
    let good_row = row(&REFERENCE);
    let input = format!(
        "{HEADER}\r\n\r\n{good_row}\r\n1535,x,1545,1550,1555,1560\r\n\r\n\r\n0,1540,1545,1550,1555,1560\r\n{good_row}\r\n"
    );
    let run = reconstruct(&[], input.as_bytes());
    assert_eq!(run.code, 3, "stderr: {}", run.stderr);
    let records = run.json();
    assert_eq!(records.len(), 4, "blank lines are not frames");
    // Blank lines are not data rows: the ids count the frames.
    assert_eq!(records[0]["frame"], 0);
    assert_error_record(&records[1], &Value::from(1), 4, &["`f2.aa1`", "`x`"]);
    assert_error_record(&records[2], &Value::from(2), 7, &["`f1.aa1`", "plausible"]);
    assert_eq!(records[3]["frame"], 3);
    assert!(
        run.stderr.starts_with("line 4 (frame 1):"),
        "{}",
        run.stderr
    );
    assert!(run.stderr.contains("\nline 7 (frame 2):"), "{}", run.stderr);
    // CRLF does not change the shape: the straight frames are straight.
    assert_straight(&records[0], DEFAULT_SAMPLES);
    assert_straight(&records[3], DEFAULT_SAMPLES);
}

#[test]
fn a_row_that_is_not_utf8_keeps_its_frame_id() {
    let input = b"frame,f1.aa1,f2.aa1,f1.aa2,f2.aa2,f1.aa3,f2.aa3\n\
        7,1535,1540,1545,1550,1555,1560\n\
        8,1535,1540,1545,1550,1555,15\xe960\n\
        9,1535,1540,1545,1550,1555,1560\n";
    let run = reconstruct(&[], input);
    assert_eq!(run.code, 3, "stderr: {}", run.stderr);
    let records = run.json();
    assert_eq!(records.len(), 3);
    assert_eq!(records[0]["frame"], 7);
    assert_error_record(&records[1], &Value::from(8), 3, &["`f2.aa3`", "UTF-8"]);
    assert_eq!(records[2]["frame"], 9);
}

#[test]
fn all_good_frames_exit_0_with_one_record_each() {
    let rows: Vec<String> = [REFERENCE, bend(200.0), bend(-200.0), bend(50.0)]
        .iter()
        .map(|v| row(v))
        .collect();
    let run = reconstruct(&[], &csv_text(HEADER, &rows));
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert!(run.stderr.is_empty(), "stderr: {}", run.stderr);
    let records = run.json();
    assert_eq!(records.len(), rows.len());
    for (i, record) in records.iter().enumerate() {
        assert!(!is_error_record(record));
        assert_eq!(record["frame"], i);
        for key in [
            "nodes",
            "tip_mm",
            "tip_angle_deg",
            "centerline_mm",
            "diagnostics",
        ] {
            assert!(record.get(key).is_some(), "frame {i} lacks `{key}`");
        }
        let nodes = record["nodes"].as_array().expect("nodes is an array");
        let ids: Vec<&str> = nodes
            .iter()
            .map(|n| n["id"].as_str().expect("node id"))
            .collect();
        assert_eq!(ids, ["aa1", "aa2", "aa3"]);
        for node in nodes {
            for key in [
                "curvature_per_mm",
                "direction_deg",
                "signed_curvature_per_mm",
                "cdm_arc_mm",
                "cdm_curvature_per_mm",
            ] {
                assert!(node[key].is_f64(), "node {} lacks `{key}`", node["id"]);
            }
        }
        assert_eq!(record["tip_mm"].as_array().map(Vec::len), Some(2));
    }
}

// ---------------------------------------------------------------------------------------
// Shapes the contract fixes by itself

#[test]
fn reference_wavelengths_give_a_straight_centreline() {
    let run = reconstruct(&[], &csv_text(HEADER, &[row(&REFERENCE)]));
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    let records = run.json();
    assert_eq!(records.len(), 1);
    assert_straight(&records[0], DEFAULT_SAMPLES);
    for node in records[0]["nodes"].as_array().expect("nodes") {
        assert_abs_diff_eq!(number(&node["curvature_per_mm"]), 0.0, epsilon = 1e-15);
        assert_abs_diff_eq!(
            number(&node["signed_curvature_per_mm"]),
            0.0,
            epsilon = 1e-15
        );
    }
    // Straight: the nodes sit at s' = L − s_j (s_j = 5, 15, 25 mm from the tip).
    let arcs: Vec<f64> = records[0]["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .map(|n| number(&n["cdm_arc_mm"]))
        .collect();
    for (arc, expected) in arcs.iter().zip([30.0, 20.0, 10.0]) {
        assert_abs_diff_eq!(*arc, expected, epsilon = 1e-12);
    }
}

#[test]
fn fiber_1_stretched_bends_toward_plus_x_and_the_reverse_toward_minus_x() {
    let rows = [row(&bend(300.0)), row(&bend(-300.0))];
    let run = reconstruct(&[], &csv_text(HEADER, &rows));
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    let records = run.json();
    let tip_x: Vec<f64> = records.iter().map(|r| number(&r["tip_mm"][0])).collect();
    let angle: Vec<f64> = records
        .iter()
        .map(|r| number(&r["tip_angle_deg"]))
        .collect();
    assert!(tip_x[0] > 0.1, "positive bend: tip x = {}", tip_x[0]);
    assert!(tip_x[1] < -0.1, "negative bend: tip x = {}", tip_x[1]);
    assert!(angle[0] > 0.0 && angle[1] < 0.0, "tip angles {angle:?}");
    // The centreline keeps its length: the tip stays within L of the base.
    for r in &records {
        let (x, y) = (number(&r["tip_mm"][0]), number(&r["tip_mm"][1]));
        assert!(x.hypot(y) <= LENGTH_MM + 1e-9);
    }
}

// ---------------------------------------------------------------------------------------
// Pass-through and descriptions

#[test]
fn frame_and_time_columns_are_passed_through() {
    let header = format!("time_s,{HEADER},frame");
    let rows = [
        format!("12.5,{},a-1", row(&REFERENCE)),
        format!("0.25,{},42", row(&REFERENCE)),
        format!("-3,{},-7", row(&REFERENCE)),
        // An empty id is no id (not the row index, which could be another frame's id).
        format!("1e3,{},", row(&REFERENCE)),
    ];
    let run = reconstruct(&[], &csv_text(&header, &rows));
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    let records = run.json();
    assert_eq!(records.len(), 4);
    // The first id is text, so every id of the stream is text, as written.
    assert_eq!(records[0]["frame"], "a-1");
    assert_eq!(records[1]["frame"], "42");
    assert_eq!(records[2]["frame"], "-7");
    assert_eq!(records[3]["frame"], Value::Null);
    let times: Vec<f64> = records.iter().map(|r| number(&r["time_s"])).collect();
    for (t, expected) in times.iter().zip([12.5, 0.25, -3.0, 1000.0]) {
        assert_abs_diff_eq!(*t, expected);
    }
    // A text id survives into an error record too.
    let bad_row = format!("1,{},b-2", "1535,1540,1545,1550,1555,zero");
    let run = reconstruct(&[], &csv_text(&header, &[bad_row]));
    assert_eq!(run.code, 3);
    assert_error_record(&run.json()[0], &Value::from("b-2"), 2, &["`f2.aa3`"]);
    assert!(
        run.stderr.starts_with("line 2 (frame b-2):"),
        "{}",
        run.stderr
    );
}

#[test]
fn without_a_time_column_records_have_no_time() {
    let run = reconstruct(&[], &csv_text(HEADER, &[row(&REFERENCE)]));
    assert_eq!(run.code, 0);
    assert!(run.json()[0].get("time_s").is_none());
}

#[test]
fn a_bad_description_exits_1_with_its_rendered_diagnostic() {
    let text = std::fs::read_to_string(sensor()).expect("read the reference sensor");
    let broken = text.replacen("flexible_length_mm: 35.0", "flexible_length_mm: -35.0", 1);
    assert_ne!(
        broken, text,
        "the reference sensor has a flexible length to break"
    );
    let path = write_file("bad-description.yaml", broken.as_bytes());
    let frames = write_file("frames-for-bad.csv", &csv_text(HEADER, &[row(&REFERENCE)]));
    let run = bragg(
        [
            OsString::from("reconstruct"),
            path.clone().into(),
            frames.into(),
        ],
        b"",
    );
    assert_eq!(run.code, 1, "stderr: {}", run.stderr);
    assert!(run.stdout.is_empty());
    assert!(
        run.stderr.contains("manipulator.flexible_length_mm"),
        "the diagnostic names the field: {}",
        run.stderr
    );
    assert!(run.stderr.contains("-35"), "and the value: {}", run.stderr);
    assert!(
        run.stderr.contains(&path.display().to_string()),
        "and the file: {}",
        run.stderr
    );

    // A description that does not exist, and one that is not YAML.
    let run = bragg(
        [
            OsString::from("reconstruct"),
            scratch("no-such-sensor.yaml").into(),
            "-".into(),
        ],
        b"",
    );
    assert_eq!(run.code, 1, "stderr: {}", run.stderr);
    assert!(run.stderr.contains("no-such-sensor.yaml"), "{}", run.stderr);
    let path = write_file("not-yaml.yaml", b"\x00\xff{[: :");
    let run = bragg([OsString::from("reconstruct"), path.into()], b"");
    assert_eq!(run.code, 1, "stderr: {}", run.stderr);
}

#[test]
fn an_unreadable_frames_file_exits_1_naming_it() {
    let run = reconstruct(
        &[scratch("no-such-frames.csv").to_str().expect("UTF-8")],
        b"",
    );
    assert_eq!(run.code, 1, "stderr: {}", run.stderr);
    assert!(run.stderr.contains("no-such-frames.csv"), "{}", run.stderr);
    assert!(run.stdout.is_empty());
}

#[test]
fn usage_errors_exit_2() {
    let input = csv_text(HEADER, &[row(&REFERENCE)]);
    for args in [
        &["--samples", "1"][..],
        &["--samples", "0"],
        &["--samples", "many"],
        &["--format", "xml"],
        &["--no-such-flag"],
        &["a.csv", "b.csv"],
    ] {
        let run = reconstruct(args, &input);
        assert_eq!(run.code, 2, "{args:?}: stderr: {}", run.stderr);
        assert!(run.stdout.is_empty(), "{args:?}");
    }
    let run = bragg(["reconstruct"], b"");
    assert_eq!(run.code, 2, "no sensor: stderr: {}", run.stderr);
}

// ---------------------------------------------------------------------------------------
// --reference

#[test]
fn a_reference_whose_mean_is_the_frame_makes_it_straight() {
    // A 250 pm bend, in binary-exact numbers; three reference rows whose mean is exactly
    // that frame (+0.5, −0.25, −0.25 nm on every column), none of them equal to it.
    let frame = bend(250.0);
    let plus = frame.map(|v| v + 0.5);
    let minus = frame.map(|v| v - 0.25);
    let reference = write_file(
        "reference-mean.csv",
        &csv_text(
            &format!("frame,time_s,{HEADER}"),
            &[
                format!("0,0.0,{}", row(&plus)),
                format!("1,0.1,{}", row(&minus)),
                format!("2,0.2,{}", row(&minus)),
            ],
        ),
    );
    let reference = reference.to_str().expect("UTF-8 path");
    let input = csv_text(HEADER, &[row(&frame)]);

    let bent = reconstruct(&[], &input);
    assert_eq!(bent.code, 0, "stderr: {}", bent.stderr);
    let tip_x = number(&bent.json()[0]["tip_mm"][0]);
    assert!(
        tip_x > 0.1,
        "against the description it bends: tip x = {tip_x}"
    );

    let run = reconstruct(&["--reference", reference], &input);
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert_straight(&run.json()[0], DEFAULT_SAMPLES);

    // A single reference row is its own mean.
    let single = write_file(
        "reference-single.csv",
        &csv_text(HEADER, &[row(&bend(-120.0))]),
    );
    let run = reconstruct(
        &["--reference", single.to_str().expect("UTF-8")],
        &csv_text(HEADER, &[row(&bend(-120.0))]),
    );
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert_straight(&run.json()[0], DEFAULT_SAMPLES);
}

#[test]
fn a_reference_whose_mean_is_the_description_changes_nothing() {
    let plus = REFERENCE.map(|v| v + 0.5);
    let minus = REFERENCE.map(|v| v - 0.5);
    let reference = write_file(
        "reference-description.csv",
        &csv_text(HEADER, &[row(&plus), row(&minus)]),
    );
    let input = csv_text(HEADER, &[row(&bend(300.0)), row(&bend(-150.0))]);
    let plain = reconstruct(&[], &input);
    let with = reconstruct(&["--reference", reference.to_str().expect("UTF-8")], &input);
    assert_eq!(plain.code, 0);
    assert_eq!(with.code, 0, "stderr: {}", with.stderr);
    assert_eq!(with.text(), plain.text());
}

#[test]
fn an_unusable_reference_exits_1() {
    let input = csv_text(HEADER, &[row(&REFERENCE)]);
    let cases: [(&str, Vec<u8>, &str); 4] = [
        ("reference-empty.csv", csv_text(HEADER, &[]), "no data rows"),
        (
            "reference-nan.csv",
            csv_text(
                HEADER,
                &[row(&REFERENCE), "1535,NaN,1545,1550,1555,1560".into()],
            ),
            "line 3",
        ),
        (
            "reference-short.csv",
            csv_text(HEADER, &["1535,1540".into()]),
            "fields",
        ),
        (
            "reference-zero.csv",
            csv_text(HEADER, &["0,1540,1545,1550,1555,1560".into()]),
            "`f1.aa1`",
        ),
    ];
    for (name, contents, mention) in cases {
        let path = write_file(name, &contents);
        let run = reconstruct(&["--reference", path.to_str().expect("UTF-8")], &input);
        assert_eq!(run.code, 1, "{name}: stderr: {}", run.stderr);
        assert!(run.stdout.is_empty(), "{name}");
        assert!(run.stderr.contains(name), "{name}: {}", run.stderr);
        assert!(run.stderr.contains(mention), "{name}: {}", run.stderr);
    }
    let run = reconstruct(
        &[
            "--reference",
            scratch("no-such-reference.csv").to_str().expect("UTF-8"),
        ],
        &input,
    );
    assert_eq!(run.code, 1);
    assert!(run.stderr.contains("no-such-reference.csv"));
}

// ---------------------------------------------------------------------------------------
// Output formats and destinations

/// Parse a long-table CSV output into (frame, s, x, y) rows, checking the header.
fn long_table(run: &Run) -> Vec<(String, f64, f64, f64)> {
    let lines = run.lines();
    assert_eq!(lines.first(), Some(&"frame,s_mm,x_mm,y_mm"), "CSV header");
    lines[1..]
        .iter()
        .map(|line| {
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), 4, "CSV row `{line}`");
            let parse = |t: &str| {
                t.parse::<f64>()
                    .unwrap_or_else(|_| panic!("`{t}` in `{line}` is not a number"))
            };
            (
                fields[0].to_owned(),
                parse(fields[1]),
                parse(fields[2]),
                parse(fields[3]),
            )
        })
        .collect()
}

#[test]
fn csv_output_is_a_long_table_of_frames_times_samples() {
    let header = format!("frame,{HEADER}");
    let rows = [
        format!("7,{}", row(&REFERENCE)),
        format!("8,{}", row(&bend(300.0))),
        "9,1535,1540,1545,1550,1555,0".to_owned(),
        format!("10,{}", row(&bend(-300.0))),
    ];
    let run = reconstruct(&["--format", "csv"], &csv_text(&header, &rows));
    assert_eq!(run.code, 3, "a rejected frame; stderr: {}", run.stderr);
    // The bad frame is on stderr only: the table has no place for it.
    assert!(
        run.stderr.starts_with("line 4 (frame 9):"),
        "{}",
        run.stderr
    );
    let table = long_table(&run);
    assert_eq!(table.len(), 3 * DEFAULT_SAMPLES, "good frames × samples");
    let s_grid = grid(DEFAULT_SAMPLES);
    for (f, id) in ["7", "8", "10"].iter().enumerate() {
        let rows = &table[f * DEFAULT_SAMPLES..(f + 1) * DEFAULT_SAMPLES];
        for ((frame, s, _, _), expected) in rows.iter().zip(&s_grid) {
            assert_eq!(frame, id);
            assert_abs_diff_eq!(*s, *expected, epsilon = 1e-9);
        }
        assert_abs_diff_eq!(rows[0].1, 0.0);
        assert_abs_diff_eq!(rows[DEFAULT_SAMPLES - 1].1, LENGTH_MM);
    }
    // The straight frame: x = 0, y = s.
    for (_, s, x, y) in &table[..DEFAULT_SAMPLES] {
        assert_abs_diff_eq!(*x, 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(*y, *s, epsilon = 1e-9);
    }
    // The same shapes as the JSON Lines output.
    let json = reconstruct(&[], &csv_text(&header, &rows));
    let json = json.json();
    for (f, record) in [&json[0], &json[1], &json[3]].iter().enumerate() {
        let rows = &table[f * DEFAULT_SAMPLES..(f + 1) * DEFAULT_SAMPLES];
        for ((_, _, x, y), (jx, jy)) in rows.iter().zip(centerline(record)) {
            assert_abs_diff_eq!(*x, jx, epsilon = 1e-12);
            assert_abs_diff_eq!(*y, jy, epsilon = 1e-12);
        }
    }

    // All good: exit 0.
    let run = reconstruct(&["--format", "csv"], &csv_text(&header, &rows[..2]));
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert_eq!(long_table(&run).len(), 2 * DEFAULT_SAMPLES);
}

#[test]
fn csv_ids_with_commas_are_quoted() {
    let header = format!("frame,{HEADER}");
    let run = reconstruct(
        &["--format", "csv", "--samples", "2"],
        &csv_text(&header, &[format!("\"a,b\",{}", row(&REFERENCE))]),
    );
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert_eq!(
        run.lines(),
        ["frame,s_mm,x_mm,y_mm", "\"a,b\",0,0,0", "\"a,b\",35,0,35"]
    );
}

#[test]
fn samples_overrides_the_description() {
    let input = csv_text(HEADER, &[row(&REFERENCE), row(&bend(300.0))]);
    let run = reconstruct(&["--samples", "5"], &input);
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    let records = run.json();
    assert_straight(&records[0], 5);
    assert_eq!(centerline(&records[1]).len(), 5);

    // s = i·L/4 exactly: 0, 8.75, 17.5, 26.25, 35.
    let run = reconstruct(&["--samples", "5", "--format", "csv"], &input);
    assert_eq!(run.code, 0);
    let s: Vec<&str> = run.lines()[1..]
        .iter()
        .map(|l| l.split(',').nth(1).expect("s_mm"))
        .collect();
    assert_eq!(
        s,
        [
            "0", "8.75", "17.5", "26.25", "35", "0", "8.75", "17.5", "26.25", "35"
        ]
    );

    // Two samples: the ends.
    let run = reconstruct(&["--samples", "2"], &input);
    assert_eq!(run.code, 0);
    assert_straight(&run.json()[0], 2);
}

#[test]
fn output_file_receives_what_stdout_would() {
    let input = csv_text(
        HEADER,
        &[
            row(&REFERENCE),
            "1535,bad,1545,1550,1555,1560".into(),
            row(&bend(200.0)),
        ],
    );
    let plain = reconstruct(&[], &input);
    assert_eq!(plain.code, 3);
    for format in ["jsonl", "csv"] {
        let path = scratch(&format!("output.{format}"));
        let path_text = path.to_str().expect("UTF-8");
        let to_file = reconstruct(&["--format", format, "-o", path_text], &input);
        let to_stdout = reconstruct(&["--format", format], &input);
        assert_eq!(to_file.code, 3, "stderr: {}", to_file.stderr);
        assert!(to_file.stdout.is_empty(), "nothing on stdout with -o");
        assert_eq!(to_file.stderr, to_stdout.stderr);
        let written = std::fs::read(&path).expect("the output file exists");
        assert_eq!(written, to_stdout.stdout, "{format}");
    }
    let long = scratch("output-long.jsonl");
    let run = reconstruct(&["--output", long.to_str().expect("UTF-8")], &input);
    assert_eq!(run.code, 3);
    assert_eq!(
        std::fs::read(&long).expect("written"),
        plain.stdout,
        "--output is -o"
    );
    // An unwritable output is unusable: exit 1, naming it.
    let nowhere = scratch("no-such-dir").join("out.jsonl");
    let run = reconstruct(&["-o", nowhere.to_str().expect("UTF-8")], &input);
    assert_eq!(run.code, 1, "stderr: {}", run.stderr);
    assert!(run.stderr.contains("out.jsonl"), "{}", run.stderr);
}

#[test]
fn stdin_is_read_with_a_dash_or_without_a_file() {
    let input = csv_text(
        &format!("frame,time_s,{HEADER}"),
        &[
            format!("1,0.5,{}", row(&bend(100.0))),
            "2,0.6,1535,1540,1545,1550,1555".into(),
            format!("3,0.7,{}", row(&REFERENCE)),
        ],
    );
    let path = write_file("frames-stdin.csv", &input);
    let from_file = reconstruct(&[path.to_str().expect("UTF-8")], b"");
    let dash = reconstruct(&["-"], &input);
    let absent = reconstruct(&[], &input);
    assert_eq!(from_file.code, 3);
    assert_eq!(from_file.json().len(), 3);
    for run in [&dash, &absent] {
        assert_eq!(run.code, 3, "stderr: {}", run.stderr);
        assert_eq!(run.text(), from_file.text());
        assert_eq!(
            run.stderr.replace("<stdin>", ""),
            from_file.stderr.replace(path.to_str().expect("UTF-8"), "")
        );
    }
    // The summary names the source.
    assert!(absent.stderr.contains("<stdin>"), "{}", absent.stderr);
    assert!(
        from_file.stderr.contains("frames-stdin.csv"),
        "{}",
        from_file.stderr
    );
}

// ---------------------------------------------------------------------------------------
// Streaming

/// A running `bragg reconstruct … -` with its stdout read line by line on a thread.
struct Live {
    child: Child,
    stdin: Option<std::process::ChildStdin>,
    lines: mpsc::Receiver<String>,
}

impl Live {
    fn start(args: &[&str]) -> Live {
        let mut child = Command::new(BIN)
            .arg("reconstruct")
            .arg(sensor())
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn bragg");
        let stdin = child.stdin.take();
        let stdout = child.stdout.take().expect("stdout is piped");
        let (send, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if send.send(line).is_err() {
                    break;
                }
            }
        });
        Live {
            child,
            stdin,
            lines,
        }
    }

    fn send(&mut self, text: &str) {
        let stdin = self.stdin.as_mut().expect("stdin is open");
        stdin.write_all(text.as_bytes()).expect("write to bragg");
        stdin.flush().expect("flush to bragg");
    }

    /// The next output line, failing (and killing the process) if none comes in time.
    fn next_line(&mut self, what: &str) -> String {
        match self.lines.recv_timeout(LIVE_TIMEOUT) {
            Ok(line) => line,
            Err(e) => {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!("no output line for {what} while stdin is still open ({e})");
            }
        }
    }

    /// Close stdin and wait for the exit status (with a timeout).
    fn finish(mut self) -> (i32, Vec<String>) {
        drop(self.stdin.take());
        let deadline = std::time::Instant::now() + LIVE_TIMEOUT;
        loop {
            if let Some(status) = self.child.try_wait().expect("poll bragg") {
                let rest = self.lines.iter().collect();
                return (status.code().expect("exited normally"), rest);
            }
            if std::time::Instant::now() > deadline {
                let _ = self.child.kill();
                let _ = self.child.wait();
                panic!("bragg did not exit after stdin closed");
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for Live {
    fn drop(&mut self) {
        // A failed test must not leave the process behind.
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

#[test]
fn frames_stream_live_from_stdin() {
    let mut live = Live::start(&["-"]);
    live.send(&format!("frame,{HEADER}\n"));
    live.send(&format!("1,{}\n", row(&REFERENCE)));
    let first: Value = serde_json::from_str(&live.next_line("the first frame")).expect("JSON");
    assert_eq!(first["frame"], 1);
    assert_straight(&first, DEFAULT_SAMPLES);

    // A bad row is reported live too.
    live.send("2,1535,1540,1545,1550,1555,0\n");
    let second: Value = serde_json::from_str(&live.next_line("the bad row")).expect("JSON");
    assert_error_record(&second, &Value::from(2), 3, &["`f2.aa3`"]);

    live.send(&format!("3,{}\n", row(&bend(300.0))));
    let third: Value = serde_json::from_str(&live.next_line("the third frame")).expect("JSON");
    assert_eq!(third["frame"], 3);
    assert!(number(&third["tip_mm"][0]) > 0.1);

    let (code, rest) = live.finish();
    assert_eq!(code, 3, "a row was rejected");
    assert!(rest.is_empty(), "nothing after the last frame: {rest:?}");
}

#[test]
fn frames_stream_live_without_a_file_argument_and_in_csv() {
    let mut live = Live::start(&["--format", "csv", "--samples", "3"]);
    live.send(&format!("{HEADER}\n{}\n", row(&REFERENCE)));
    let lines: Vec<String> = (0..4)
        .map(|i| live.next_line(&format!("line {i}")))
        .collect();
    assert_eq!(
        lines,
        [
            "frame,s_mm,x_mm,y_mm",
            "0,0,0,0",
            "0,17.5,0,17.5",
            "0,35,0,35"
        ]
    );
    live.send(&format!("{}\n", row(&REFERENCE)));
    let lines: Vec<String> = (0..3)
        .map(|i| live.next_line(&format!("line {i}")))
        .collect();
    assert_eq!(lines, ["1,0,0,0", "1,17.5,0,17.5", "1,35,0,35"]);
    let (code, rest) = live.finish();
    assert_eq!(code, 0);
    assert!(rest.is_empty(), "{rest:?}");
}

/// The peak resident set of a live process, kB (Linux).
#[cfg(target_os = "linux")]
fn peak_rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("proc status");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .expect("VmHWM in /proc/PID/status")
}

#[cfg(target_os = "linux")]
#[test]
fn memory_stays_constant_however_long_the_stream() {
    const FIRST: usize = 2_000;
    const MORE: usize = 30_000;
    let mut live = Live::start(&["-", "--samples", "2"]);
    let pid = live.child.id();
    let good = format!("{}\n", row(&bend(150.0)));
    let mut block = String::new();
    let send_rows = |live: &mut Live, block: &mut String, n: usize| {
        for i in 0..n {
            block.push_str(&good);
            if block.len() > 32 * 1024 || i + 1 == n {
                live.send(block);
                block.clear();
            }
        }
    };
    live.send(&format!("{HEADER}\n"));
    // Write on this thread and read on the reader thread: the channel drains stdout.
    send_rows(&mut live, &mut block, FIRST);
    for i in 0..FIRST {
        live.next_line(&format!("frame {i}"));
    }
    let early = peak_rss_kb(pid);
    send_rows(&mut live, &mut block, MORE);
    for i in 0..MORE {
        live.next_line(&format!("frame {}", FIRST + i));
    }
    let late = peak_rss_kb(pid);
    let (code, rest) = live.finish();
    assert_eq!(code, 0);
    assert!(rest.is_empty());
    // 30 000 more frames of ~1.5 kB output each would be ~45 MB if anything accumulated.
    assert!(
        late <= early + 2_048,
        "peak RSS grew from {early} kB to {late} kB over {MORE} more frames"
    );
}

// ---------------------------------------------------------------------------------------
// Hostile input

#[test]
fn empty_input_is_unusable() {
    for input in [&b""[..], b"\n", b"\n\n\n"] {
        let run = reconstruct(&[], input);
        assert_eq!(run.code, 1, "{input:?}: stderr: {}", run.stderr);
        assert!(run.stdout.is_empty());
        assert!(run.stderr.contains("empty"), "{}", run.stderr);
        // The message says what was expected.
        assert!(run.stderr.contains("f1.aa1"), "{}", run.stderr);
    }
}

#[test]
fn a_header_alone_is_a_valid_stream_of_zero_frames() {
    for input in [
        format!("{HEADER}\n"),
        HEADER.to_owned(),
        format!("frame,time_s,{HEADER}\r\n"),
        format!("{HEADER}\n\n\n"),
    ] {
        let run = reconstruct(&[], input.as_bytes());
        assert_eq!(run.code, 0, "{input:?}: stderr: {}", run.stderr);
        assert!(run.stdout.is_empty(), "{input:?}");
        assert!(run.stderr.is_empty(), "{input:?}: {}", run.stderr);
        let run = reconstruct(&["--format", "csv"], input.as_bytes());
        assert_eq!(run.code, 0);
        assert_eq!(run.text(), "frame,s_mm,x_mm,y_mm\n", "{input:?}");
    }
}

#[test]
fn binary_garbage_never_panics() {
    // A fixed pseudo-random byte stream (xorshift), and a few hand-made ones.
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let random: Vec<u8> = (0..4096)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 24) as u8
        })
        .collect();
    let all_bytes: Vec<u8> = (0..=255).cycle().take(2048).collect();
    let mut valid_then_garbage = csv_text(HEADER, &[row(&REFERENCE)]);
    valid_then_garbage.extend_from_slice(&random);
    for (name, input) in [
        ("random", random.clone()),
        ("all bytes", all_bytes),
        ("nul bytes", vec![0; 1000]),
        ("invalid UTF-8 header", b"f1.aa1,\xff\xfe\n1,2\n".to_vec()),
        (
            "an unclosed quote",
            b"\"f1.aa1,f2.aa1\n1535,1540\n".to_vec(),
        ),
    ] {
        let run = reconstruct(&[], &input);
        assert_eq!(
            run.code, 1,
            "{name}: the header is unusable; {}",
            run.stderr
        );
        assert!(run.stdout.is_empty(), "{name}");
        assert!(!run.stderr.is_empty(), "{name}: says why");
    }
    // Garbage after a good header: the good frame, then error records, exit 3.
    let run = reconstruct(&[], &valid_then_garbage);
    assert_eq!(run.code, 3, "stderr: {}", run.stderr);
    let records = run.json();
    assert!(records.len() >= 2);
    assert_straight(&records[0], DEFAULT_SAMPLES);
    assert!(records[1..].iter().all(is_error_record));
}

// ---------------------------------------------------------------------------------------
// Spatial manipulators: the CSV table gains z_mm, points have three coordinates

#[test]
fn a_spatial_manipulator_adds_z() {
    let text = std::fs::read_to_string(repo("sensors/three-fiber-120.yaml")).expect("read");
    let spatial = text.replacen(
        "  kind: planar\n",
        "  kind: spatial\n  channel_direction_deg: 0.0\n",
        1,
    );
    assert_ne!(spatial, text, "three-fiber-120 has a planar manipulator");
    let path = write_file("three-fiber-spatial.yaml", spatial.as_bytes());
    // Its reference wavelengths, from the description.
    let header = "f1.aa1,f2.aa1,f3.aa1,f1.aa2,f2.aa2,f3.aa2,f1.aa3,f2.aa3,f3.aa3";
    let straight = "1530,1533,1536,1540,1543,1546,1550,1553,1556";
    let input = csv_text(header, &[straight.to_owned()]);
    let run = bragg(
        [
            OsString::from("reconstruct"),
            path.clone().into(),
            "--format".into(),
            "csv".into(),
            "--samples".into(),
            "3".into(),
        ],
        &input,
    );
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    assert_eq!(
        run.lines(),
        [
            "frame,s_mm,x_mm,y_mm,z_mm",
            "0,0,0,0,0",
            "0,17.5,0,17.5,0",
            "0,35,0,35,0"
        ]
    );
    let run = bragg(
        [
            OsString::from("reconstruct"),
            path.into(),
            "--samples".into(),
            "3".into(),
        ],
        &input,
    );
    assert_eq!(run.code, 0, "stderr: {}", run.stderr);
    let record = &run.json()[0];
    assert_eq!(record["tip_mm"].as_array().map(Vec::len), Some(3));
    for node in record["nodes"].as_array().expect("nodes") {
        assert_eq!(
            node["curvature_vector_per_mm"].as_array().map(Vec::len),
            Some(2)
        );
        assert!(node.get("signed_curvature_per_mm").is_none());
    }
}

// ---------------------------------------------------------------------------------------
// Snapshots

/// Round every float to 9 significant digits (and round-off below 1e-12 to 0), so the
/// snapshots do not depend on the last bits of a platform's libm.
fn round_floats(value: &mut Value) {
    match value {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().expect("an f64");
            let rounded = if x.abs() < 1e-12 {
                0.0
            } else {
                format!("{x:.8e}").parse::<f64>().expect("a float")
            };
            *value = Value::from(rounded);
        }
        Value::Array(items) => items.iter_mut().for_each(round_floats),
        Value::Object(map) => map.values_mut().for_each(round_floats),
        _ => {}
    }
}

#[test]
fn compile_output_of_every_shipped_sensor() {
    let mut sensors: Vec<PathBuf> = std::fs::read_dir(repo("sensors"))
        .expect("read sensors/")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
        .collect();
    sensors.sort();
    assert!(
        sensors.contains(&sensor()),
        "the reference sensor is shipped"
    );
    for path in sensors {
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("a UTF-8 name")
            .to_owned();
        let run = bragg([OsString::from("compile"), path.into()], b"");
        assert_eq!(run.code, 0, "{stem}: stderr: {}", run.stderr);
        assert!(
            run.text().starts_with(&format!("plan for `{stem}`")),
            "{stem}"
        );
        insta::assert_snapshot!(format!("compile-{stem}"), run.text());
    }
}

#[test]
fn reconstruct_output_of_the_fixture_frames() {
    // The description's own 351-point grid (every 0.1 mm), so the snapshot sees the
    // shapes, not the quadrature error of a coarse grid; only every 50th point (every
    // 5 mm) is kept in the snapshot so it stays readable.
    let frames = repo("tests/fixtures/frames/reference-cdm.csv");
    let run = bragg(
        [
            OsString::from("reconstruct"),
            sensor().into(),
            frames.into(),
        ],
        b"",
    );
    // Frames 105 (lost peak) and 106 (n/a) are rejected; see the fixture's README.
    assert_eq!(run.code, 3, "stderr: {}", run.stderr);
    let mut records = run.json();
    assert_eq!(records.len(), 8);
    let ids: Vec<u64> = records
        .iter()
        .map(|r| r["frame"].as_u64().expect("integer ids"))
        .collect();
    assert_eq!(ids, [100, 101, 102, 103, 104, 105, 106, 107]);
    let errors: Vec<bool> = records.iter().map(is_error_record).collect();
    assert_eq!(
        errors,
        [false, false, false, false, false, true, true, false]
    );
    assert_straight(&records[0], DEFAULT_SAMPLES);
    for record in records.iter_mut().filter(|r| !is_error_record(r)) {
        let points = record["centerline_mm"]
            .as_array_mut()
            .expect("a centreline");
        assert_eq!(points.len(), DEFAULT_SAMPLES);
        let every_5_mm: Vec<Value> = points.iter().step_by(50).cloned().collect();
        assert_eq!(every_5_mm.len(), 8, "s = 0, 5, …, 35 mm");
        *points = every_5_mm;
    }
    records.iter_mut().for_each(round_floats);
    insta::assert_json_snapshot!("reconstruct-reference-cdm-fixture", records);
}

/// `-o FILE` is created only once the input proves usable: a bad header leaves no file
/// behind, while a valid stream of zero frames leaves an empty one.
#[test]
fn output_file_appears_only_for_usable_input() {
    let bad = write_file("bad-header.csv", b"bogus,header\n1,2\n");
    let out = scratch("bad-header.jsonl");
    let run = reconstruct(
        &[
            bad.to_str().expect("utf-8"),
            "-o",
            out.to_str().expect("utf-8"),
        ],
        b"",
    );
    assert_eq!(run.code, 1);
    assert!(!out.exists(), "an unusable input must not leave {out:?}");

    let empty = write_file("header-only.csv", format!("{HEADER}\n").as_bytes());
    let out = scratch("header-only.jsonl");
    let run = reconstruct(
        &[
            empty.to_str().expect("utf-8"),
            "-o",
            out.to_str().expect("utf-8"),
        ],
        b"",
    );
    assert_eq!(run.code, 0);
    assert_eq!(std::fs::read(&out).expect("created").len(), 0);
}

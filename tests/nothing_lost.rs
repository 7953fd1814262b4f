//! Issue 10, "Nothing lost": each way the binary used to lose a user's data, run through
//! the built binary. Outputs that are inputs are refused with the input intact; a bad
//! line costs exactly that line; a failed write of the product exits 4 and a closed
//! stdout 141 without a word; an unwritable stderr never stops the stream; ids and times
//! pass through as written; messages quote bounded excerpts.

use std::fs::{self, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_bragg");
/// The reference sensor's grating columns and reference wavelengths, nm.
const HEADER: &str = "f1.aa1,f2.aa1,f1.aa2,f2.aa2,f1.aa3,f2.aa3";
const ROW: &str = "1535,1540,1545,1550,1555,1560";
const EXIT_SOME_REJECTED: i32 = 3;
const EXIT_WRITE_FAILED: i32 = 4;
const EXIT_CLOSED_PIPE: i32 = 141;

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn sensor() -> PathBuf {
    repo("sensors/reference-cdm.yaml")
}

fn s(path: &Path) -> &str {
    path.to_str().expect("UTF-8 path")
}

/// A fresh scratch path.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("nothing_lost");
    fs::create_dir_all(&dir).expect("scratch dir");
    let path = dir.join(name);
    let _ = fs::remove_file(&path);
    path
}

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

fn finish(out: Output) -> Run {
    Run {
        code: out.status.code().expect("exited normally, not by a signal"),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

fn bragg(args: &[&str]) -> Run {
    finish(
        Command::new(BIN)
            .args(args)
            .env("NO_COLOR", "1")
            .output()
            .expect("run bragg"),
    )
}

/// Run with `input` on stdin and the given stdout/stderr.
fn bragg_with(args: &[&str], input: &[u8], stdout: Stdio, stderr: Stdio) -> Run {
    let mut child = Command::new(BIN)
        .args(args)
        .env("NO_COLOR", "1")
        .stdin(Stdio::piped())
        .stdout(stdout)
        .stderr(stderr)
        .spawn()
        .expect("spawn bragg");
    let mut stdin = child.stdin.take().expect("stdin");
    // The process may stop reading early (a refused run): a failed write is fine.
    let _ = stdin.write_all(input);
    drop(stdin);
    finish(child.wait_with_output().expect("wait"))
}

fn frames_file(name: &str, rows: usize) -> PathBuf {
    let path = scratch(name);
    let mut text = format!("frame,{HEADER}\n");
    for i in 0..rows {
        text.push_str(&format!("{i},{ROW}\n"));
    }
    fs::write(&path, text).expect("write frames");
    path
}

fn json_lines(text: &str) -> Vec<Value> {
    text.lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

fn is_error(record: &Value) -> bool {
    record.get("error").is_some()
}

/// No file of this name, and no temporary file for it, in its directory.
fn nothing_named(path: &Path) {
    assert!(!path.exists(), "{} exists", path.display());
    let name = path
        .file_name()
        .expect("name")
        .to_string_lossy()
        .into_owned();
    let leftovers: Vec<String> = fs::read_dir(path.parent().expect("dir"))
        .expect("list")
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(&name))
        .collect();
    assert!(leftovers.is_empty(), "left over: {leftovers:?}");
}

// ---------------------------------------------------------------------------------------
// Outputs never clobber inputs

#[test]
fn reconstruct_onto_its_own_input_is_refused_and_the_input_is_intact() {
    let input = frames_file("own-input.csv", 2000);
    let before = fs::read(&input).expect("read");
    let run = bragg(&["reconstruct", s(&sensor()), s(&input), "-o", s(&input)]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(run.stderr.contains("the frames"), "{}", run.stderr);
    assert!(run.stdout.is_empty());
    assert_eq!(
        fs::read(&input).expect("read"),
        before,
        "the input is intact"
    );

    // Through a hard link, a symbolic link and a path spelled differently.
    let hard = scratch("own-input-hard.csv");
    fs::hard_link(&input, &hard).expect("hard link");
    let soft = scratch("own-input-soft.csv");
    #[cfg(unix)]
    std::os::unix::fs::symlink(&input, &soft).expect("symlink");
    #[cfg(not(unix))]
    fs::hard_link(&input, &soft).expect("link");
    let dotted = input.parent().expect("dir").join(".").join("own-input.csv");
    for out in [&hard, &soft, &dotted] {
        let run = bragg(&["reconstruct", s(&sensor()), s(&input), "-o", s(out)]);
        assert_eq!(run.code, 1, "-o {}: {}", out.display(), run.stderr);
        assert_eq!(fs::read(&input).expect("read"), before);
    }
}

#[test]
fn outputs_onto_the_sensor_or_the_reference_are_refused() {
    let sensor_copy = scratch("sensor-copy.yaml");
    fs::copy(sensor(), &sensor_copy).expect("copy");
    let yaml = fs::read(&sensor_copy).expect("read");
    let input = frames_file("for-sensor.csv", 3);
    let run = bragg(&[
        "reconstruct",
        s(&sensor_copy),
        s(&input),
        "-o",
        s(&sensor_copy),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(run.stderr.contains("the sensor"), "{}", run.stderr);
    assert_eq!(fs::read(&sensor_copy).expect("read"), yaml);

    let reference = scratch("reference.csv");
    fs::write(&reference, format!("{HEADER}\n{ROW}\n")).expect("write");
    let run = bragg(&[
        "reconstruct",
        s(&sensor()),
        s(&input),
        "--reference",
        s(&reference),
        "-o",
        s(&reference),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(run.stderr.contains("the reference"), "{}", run.stderr);
    assert_eq!(
        fs::read_to_string(&reference).expect("read"),
        format!("{HEADER}\n{ROW}\n")
    );

    let run = bragg(&[
        "simulate",
        s(&sensor_copy),
        "--shape",
        "constant",
        "--steps",
        "2",
        "-o",
        s(&sensor_copy),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert_eq!(fs::read(&sensor_copy).expect("read"), yaml);
}

#[test]
fn stdout_appended_onto_the_input_is_refused() {
    let input = frames_file("appended.csv", 3);
    let before = fs::read(&input).expect("read");
    let append = OpenOptions::new().append(true).open(&input).expect("open");
    let run = bragg_with(
        &["reconstruct", s(&sensor()), s(&input)],
        b"",
        Stdio::from(append),
        Stdio::piped(),
    );
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(run.stderr.contains("standard output"), "{}", run.stderr);
    assert_eq!(fs::read(&input).expect("read"), before);
}

#[test]
fn simulate_frames_and_truth_onto_one_file_are_refused() {
    let out = scratch("frames-and-truth");
    let run = bragg(&[
        "simulate",
        s(&sensor()),
        "--shape",
        "constant",
        "--steps",
        "2",
        "-o",
        s(&out),
        "--truth",
        s(&out),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(run.stderr.contains("same file"), "{}", run.stderr);
    nothing_named(&out);
}

#[test]
fn an_unusable_input_leaves_no_output_file_and_no_temporary() {
    let out = scratch("never-written.jsonl");
    let run = bragg_with(
        &["reconstruct", s(&sensor()), "-", "-o", s(&out)],
        b"no,such,columns\n",
        Stdio::piped(),
        Stdio::piped(),
    );
    assert_eq!(run.code, 1, "{}", run.stderr);
    nothing_named(&out);
}

// ---------------------------------------------------------------------------------------
// The frame reader is line-bounded

#[test]
fn a_stray_quote_costs_exactly_its_line() {
    let path = scratch("stray-quote.csv");
    let mut text = format!("frame,{HEADER}\n");
    for i in 0..2000 {
        if i == 1234 {
            text.push_str(&format!("{i},\"{ROW}\n"));
        } else {
            text.push_str(&format!("{i},{ROW}\n"));
        }
    }
    fs::write(&path, text).expect("write");
    let run = bragg(&["reconstruct", s(&sensor()), s(&path), "--samples", "40"]);
    assert_eq!(run.code, EXIT_SOME_REJECTED, "{}", run.stderr);
    let records = json_lines(&run.stdout);
    assert_eq!(records.len(), 2000);
    let errors: Vec<&Value> = records.iter().filter(|r| is_error(r)).collect();
    assert_eq!(errors.len(), 1);
    // Header = line 1: frame 1234 is on line 1236; its fields could not be read, so it
    // has no id (not its row position).
    assert_eq!(errors[0]["row"], 1236);
    assert_eq!(errors[0]["frame"], Value::Null);
    assert!(errors[0]["error"].as_str().expect("text").contains("quote"));
    let good_ids: Vec<u64> = records
        .iter()
        .filter(|r| !is_error(r))
        .map(|r| r["frame"].as_u64().expect("integer id"))
        .collect();
    let expected: Vec<u64> = (0..2000).filter(|&i| i != 1234).collect();
    assert_eq!(good_ids, expected);
    assert!(
        run.stderr.contains("1 of 2000 frames rejected"),
        "{}",
        run.stderr
    );
}

#[test]
fn an_over_long_line_is_one_error_record() {
    // 1 MiB is the limit; this line is 1.5 MiB.
    let long = "7".repeat(3 << 19);
    let input = format!("frame,{HEADER}\n1,{ROW}\n2,{long}\n3,{ROW}\n");
    let run = bragg_with(
        &["reconstruct", s(&sensor()), "--samples", "40"],
        input.as_bytes(),
        Stdio::piped(),
        Stdio::piped(),
    );
    assert_eq!(run.code, EXIT_SOME_REJECTED, "{}", run.stderr);
    let records = json_lines(&run.stdout);
    assert_eq!(records.len(), 3);
    assert_eq!(records[0]["frame"], 1);
    assert_eq!(records[1]["row"], 3);
    let message = records[1]["error"].as_str().expect("text");
    assert!(
        message.contains("over the limit of 1048576 bytes"),
        "{message}"
    );
    assert_eq!(records[2]["frame"], 3);
    assert!(run.stderr.len() < 1000, "stderr does not echo the line");
}

#[test]
fn a_truncated_last_line_is_an_error_record_not_a_frame() {
    let input = format!("frame,{HEADER}\n1,{ROW}\n2,1535,1540,1545,1550,1555,156");
    let run = bragg_with(
        &["reconstruct", s(&sensor()), "--samples", "40"],
        input.as_bytes(),
        Stdio::piped(),
        Stdio::piped(),
    );
    assert_eq!(run.code, EXIT_SOME_REJECTED, "{}", run.stderr);
    let records = json_lines(&run.stdout);
    assert_eq!(records.len(), 2);
    assert!(!is_error(&records[0]));
    assert_eq!(records[1]["frame"], 2, "its own id");
    assert_eq!(records[1]["row"], 3);
    assert!(
        records[1]["error"]
            .as_str()
            .expect("text")
            .contains("cut short"),
        "{}",
        records[1]
    );
}

// ---------------------------------------------------------------------------------------
// Failed writes

#[cfg(target_os = "linux")]
fn dev_full() -> Stdio {
    Stdio::from(
        OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .expect("/dev/full"),
    )
}

#[cfg(target_os = "linux")]
#[test]
fn an_unwritable_stderr_never_stops_the_stream() {
    let mut input = format!("frame,{HEADER}\n");
    for i in 0..21 {
        if i == 2 || i == 11 {
            input.push_str(&format!("{i},1535,1540,x,1550,1555,1560\n"));
        } else {
            input.push_str(&format!("{i},{ROW}\n"));
        }
    }
    let run = bragg_with(
        &["reconstruct", s(&sensor()), "--samples", "40"],
        input.as_bytes(),
        Stdio::piped(),
        dev_full(),
    );
    assert_eq!(run.code, EXIT_SOME_REJECTED, "no panic (101)");
    let records = json_lines(&run.stdout);
    assert_eq!(records.len(), 21, "every frame and error record came out");
    assert_eq!(records.iter().filter(|r| is_error(r)).count(), 2);
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_exits_4_for_every_command() {
    let sensor = sensor();
    let frames = scratch("full-frames.csv");
    let truth = scratch("full-truth.json");
    let sim = bragg(&[
        "simulate",
        s(&sensor),
        "--shape",
        "constant",
        "--steps",
        "3",
        "-o",
        s(&frames),
        "--truth",
        s(&truth),
    ]);
    assert_eq!(sim.code, 0, "{}", sim.stderr);
    let commands: [&[&str]; 6] = [
        &["check", s(&sensor)],
        &["check", "--format", "json", s(&sensor)],
        &["compile", s(&sensor)],
        &["schema"],
        &["reconstruct", s(&sensor), s(&frames)],
        &["evaluate", s(&sensor), s(&frames), "--truth", s(&truth)],
    ];
    for args in commands {
        let run = bragg_with(args, b"", dev_full(), Stdio::piped());
        assert_eq!(run.code, EXIT_WRITE_FAILED, "{args:?}: {}", run.stderr);
        assert!(
            run.stderr.contains("cannot write"),
            "{args:?}: {}",
            run.stderr
        );
    }
    // Files: `-o /dev/full` for reconstruct and simulate.
    for args in [
        vec!["reconstruct", s(&sensor), s(&frames), "-o", "/dev/full"],
        vec![
            "simulate",
            s(&sensor),
            "--shape",
            "constant",
            "--steps",
            "3",
            "-o",
            "/dev/full",
        ],
    ] {
        let run = bragg(&args);
        assert_eq!(run.code, EXIT_WRITE_FAILED, "{args:?}: {}", run.stderr);
    }
}

/// A small gains jig for the reference sensor: in-plane grooves of ±30° and ±60° whose
/// gratings read f1 up and f2 down for a positive groove (f1 lies at +ℓx), 3 nm at 60°.
fn gains_jig(name: &str) -> PathBuf {
    let path = scratch(name);
    let reference: Vec<f64> = ROW.split(',').map(|v| v.parse().expect("number")).collect();
    let mut text = format!("groove_deg,arc_length_mm,{HEADER}\n");
    for g in [-60.0f64, -30.0, 30.0, 60.0] {
        let shift = 3.0 * g / 60.0;
        let row: Vec<String> = reference
            .iter()
            .enumerate()
            .map(|(c, l)| format!("{}", if c % 2 == 0 { l + shift } else { l - shift }))
            .collect();
        text.push_str(&format!("{g},35,{}\n", row.join(",")));
    }
    fs::write(&path, text).expect("write the jig");
    path
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_output_exits_4_for_demo_compare_bench_and_calibrate() {
    let sensor = sensor();
    let jig = gains_jig("full-jig.csv");
    let out = scratch("full-calibrated.yaml");
    let ok = bragg(&["calibrate", "gains", s(&sensor), s(&jig), "-o", s(&out)]);
    assert_eq!(ok.code, 0, "the jig calibrates: {}", ok.stderr);
    let compare = [
        "compare",
        s(&sensor),
        "--cases",
        "constant",
        "--steps",
        "2",
        "--trials",
        "2",
    ];
    let with = |extra: &[&'static str]| -> Vec<&str> {
        let mut v = compare.to_vec();
        v.extend_from_slice(extra);
        v
    };
    let demo = ["demo", "--noise-pm", "0", "--trials", "1"];
    let stdout_full: Vec<Vec<&str>> = vec![
        [&demo[..], &["--no-svg"]].concat(),
        with(&[]),
        with(&["--format", "json"]),
        with(&["--format", "csv"]),
        vec!["bench", s(&sensor), "--frames", "10", "--runs", "1"],
        vec![
            "bench",
            s(&sensor),
            "--frames",
            "10",
            "--runs",
            "1",
            "--format",
            "json",
        ],
        vec!["calibrate", "gains", s(&sensor), s(&jig), "-o", s(&out)],
    ];
    for args in &stdout_full {
        let run = bragg_with(args, b"", dev_full(), Stdio::piped());
        assert_eq!(run.code, EXIT_WRITE_FAILED, "{args:?}: {}", run.stderr);
        assert!(
            run.stderr.contains("cannot write"),
            "{args:?}: {}",
            run.stderr
        );
    }
    // Files: the plot, the demo's SVG, the calibrated description.
    let files: Vec<Vec<&str>> = vec![
        with(&["--plot", "/dev/full"]),
        [&demo[..], &["--svg", "/dev/full"]].concat(),
        vec!["calibrate", "gains", s(&sensor), s(&jig), "-o", "/dev/full"],
    ];
    for args in &files {
        let run = bragg(args);
        assert_eq!(run.code, EXIT_WRITE_FAILED, "{args:?}: {}", run.stderr);
        assert!(
            run.stderr.contains("cannot write /dev/full"),
            "{args:?}: {}",
            run.stderr
        );
    }
}

#[test]
fn plots_and_calibrations_never_clobber_an_input() {
    let sensor = scratch("plot-sensor.yaml");
    fs::copy(repo("sensors/reference-cdm.yaml"), &sensor).expect("copy");
    let before = fs::read(&sensor).expect("read");
    let run = bragg(&[
        "compare",
        s(&sensor),
        "--cases",
        "constant",
        "--steps",
        "2",
        "--trials",
        "2",
        "--plot",
        s(&sensor),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    let jig = gains_jig("clobber-jig.csv");
    let run = bragg(&["calibrate", "gains", s(&sensor), s(&jig), "-o", s(&sensor)]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert_eq!(fs::read(&sensor).expect("read"), before);
}

/// A stdout whose reader has gone: every write fails with a broken pipe.
fn closed_pipe() -> Stdio {
    let (reader, writer) = std::io::pipe().expect("pipe");
    drop(reader);
    Stdio::from(writer)
}

#[test]
fn a_closed_stdout_ends_quietly_with_141() {
    let frames = frames_file("closed-frames.csv", 5);
    let sensor = sensor();
    let commands: [&[&str]; 5] = [
        &["check", s(&sensor)],
        &["compile", s(&sensor)],
        &["schema"],
        &["reconstruct", s(&sensor), s(&frames)],
        &["reconstruct", s(&sensor), s(&frames), "--format", "csv"],
    ];
    for args in commands {
        let run = bragg_with(args, b"", closed_pipe(), Stdio::piped());
        assert_eq!(run.code, EXIT_CLOSED_PIPE, "{args:?}: {}", run.stderr);
        assert!(run.stderr.is_empty(), "{args:?}: quietly: {}", run.stderr);
    }
}

#[test]
fn reading_one_line_and_closing_the_pipe_ends_the_live_stream_quietly() {
    let mut child = Command::new(BIN)
        .args(["reconstruct", s(&sensor()), "-", "--samples", "40"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut stdin = child.stdin.take().expect("stdin");
    let mut stdout = child.stdout.take().expect("stdout");
    stdin
        .write_all(format!("frame,{HEADER}\n0,{ROW}\n").as_bytes())
        .expect("send");
    stdin.flush().expect("flush");
    // Read the first record (like `head -1`), then close the pipe.
    let mut first = Vec::new();
    let mut byte = [0u8; 1];
    while first.last() != Some(&b'\n') {
        assert_eq!(stdout.read(&mut byte).expect("read"), 1, "a first line");
        first.push(byte[0]);
    }
    drop(stdout);
    let more = format!("1,{ROW}\n").repeat(50);
    let _ = stdin.write_all(more.as_bytes());
    drop(stdin);
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut stderr)
        .expect("stderr");
    let status = child.wait().expect("wait");
    assert!(String::from_utf8_lossy(&first).starts_with("{\"frame\":0"));
    assert_eq!(status.code(), Some(EXIT_CLOSED_PIPE), "{stderr}");
    assert!(
        !stderr.contains("Broken pipe") && !stderr.contains("panicked"),
        "{stderr}"
    );
}

// ---------------------------------------------------------------------------------------
// Faithful pass-through

#[test]
fn frame_ids_and_times_pass_through_exactly() {
    let input = format!(
        "frame,time_s,{HEADER}\n\
         7,12.5,{ROW}\n\
         8,1e3,{ROW}\n\
         9,0.1000000000000000055511151231257827,{ROW}\n\
         10,soon,{ROW}\n\
         ,0.5,{ROW}\n\
         12,,{ROW}\n"
    );
    let run = bragg_with(
        &["reconstruct", s(&sensor()), "--samples", "40"],
        input.as_bytes(),
        Stdio::piped(),
        Stdio::piped(),
    );
    assert_eq!(run.code, EXIT_SOME_REJECTED, "{}", run.stderr);
    let lines: Vec<&str> = run.stdout.lines().collect();
    assert_eq!(lines.len(), 6);
    // The text of each time, as written.
    assert!(
        lines[0].starts_with(r#"{"frame":7,"time_s":12.5,"#),
        "{}",
        lines[0]
    );
    assert!(
        lines[1].starts_with(r#"{"frame":8,"time_s":1e3,"#),
        "{}",
        lines[1]
    );
    assert!(
        lines[2].starts_with(r#"{"frame":9,"time_s":0.1000000000000000055511151231257827,"#),
        "{}",
        lines[2]
    );
    // A time that is not a number makes the row an error record with its line and id.
    let bad: Value = serde_json::from_str(lines[3]).expect("JSON");
    assert_eq!(bad["frame"], 10);
    assert_eq!(bad["row"], 5);
    assert!(bad["error"].as_str().expect("text").contains("time_s"));
    // No id is no id, not the row position (which is frame 4 here and could be another
    // frame's id); an empty time is no time.
    let no_id: Value = serde_json::from_str(lines[4]).expect("JSON");
    assert_eq!(no_id["frame"], Value::Null);
    assert!(!is_error(&no_id));
    let no_time: Value = serde_json::from_str(lines[5]).expect("JSON");
    assert_eq!(no_time["frame"], 12);
    assert!(no_time.get("time_s").is_none());
}

#[test]
fn ids_keep_one_type_per_stream() {
    let input = format!("frame,{HEADER}\nrun-1,{ROW}\n42,{ROW}\n007,{ROW}\n");
    let run = bragg_with(
        &["reconstruct", s(&sensor()), "--samples", "40"],
        input.as_bytes(),
        Stdio::piped(),
        Stdio::piped(),
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    let ids: Vec<Value> = json_lines(&run.stdout)
        .into_iter()
        .map(|r| r["frame"].clone())
        .collect();
    assert_eq!(
        ids,
        [Value::from("run-1"), Value::from("42"), Value::from("007")]
    );
    // An integer stream: a text id is an error record without an id.
    let input = format!("frame,{HEADER}\n1,{ROW}\nrun-2,{ROW}\n3,{ROW}\n");
    let run = bragg_with(
        &["reconstruct", s(&sensor()), "--samples", "40"],
        input.as_bytes(),
        Stdio::piped(),
        Stdio::piped(),
    );
    assert_eq!(run.code, EXIT_SOME_REJECTED, "{}", run.stderr);
    let records = json_lines(&run.stdout);
    assert_eq!(records[0]["frame"], 1);
    assert_eq!(records[1]["frame"], Value::Null);
    assert_eq!(records[1]["row"], 3);
    assert_eq!(records[2]["frame"], 3);
}

#[test]
fn messages_quote_bounded_excerpts() {
    let huge = "x".repeat(500_000);
    let input = format!(
        "frame,{HEADER}\n1,1535,{huge},1545,1550,1555,1560\n2,1535,1540,1545,1550,1555,1e308\n"
    );
    let run = bragg_with(
        &["reconstruct", s(&sensor()), "--samples", "40"],
        input.as_bytes(),
        Stdio::piped(),
        Stdio::piped(),
    );
    assert_eq!(run.code, EXIT_SOME_REJECTED, "{}", run.stderr);
    assert!(
        run.stdout.len() < 1000,
        "stdout: {} bytes",
        run.stdout.len()
    );
    assert!(
        run.stderr.len() < 1000,
        "stderr: {} bytes",
        run.stderr.len()
    );
    let records = json_lines(&run.stdout);
    let first = records[0]["error"].as_str().expect("text");
    assert!(first.contains("… (500000 bytes)"), "{first}");
    let second = records[1]["error"].as_str().expect("text");
    assert!(second.contains("1e308"), "{second}");
}

// ---------------------------------------------------------------------------------------
// evaluate and --samples

fn simulate(sensor: &Path, steps: &str, frames: &Path, truth: &Path) {
    let run = bragg(&[
        "simulate",
        s(sensor),
        "--shape",
        "constant",
        "--steps",
        steps,
        "-o",
        s(frames),
        "--truth",
        s(truth),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
}

#[test]
fn evaluate_refuses_another_sensors_truth_or_frame_count() {
    let frames = scratch("eval-frames.csv");
    let truth = scratch("eval-truth.json");
    simulate(&sensor(), "4", &frames, &truth);
    let ok = bragg(&["evaluate", s(&sensor()), s(&frames), "--truth", s(&truth)]);
    assert_eq!(ok.code, 0, "{}", ok.stderr);

    let other_frames = scratch("eval-other-frames.csv");
    let other_truth = scratch("eval-other-truth.json");
    simulate(
        &repo("sensors/two-fiber-five-node.yaml"),
        "4",
        &other_frames,
        &other_truth,
    );
    let run = bragg(&[
        "evaluate",
        s(&sensor()),
        s(&frames),
        "--truth",
        s(&other_truth),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(run.stderr.contains("gratings"), "{}", run.stderr);
    assert!(run.stdout.is_empty());

    let short_frames = scratch("eval-short-frames.csv");
    let short_truth = scratch("eval-short-truth.json");
    simulate(&sensor(), "3", &short_frames, &short_truth);
    let run = bragg(&[
        "evaluate",
        s(&sensor()),
        s(&short_frames),
        "--truth",
        s(&truth),
    ]);
    assert_eq!(run.code, 1, "{}", run.stderr);
    assert!(
        run.stderr.contains("3 frames") && run.stderr.contains("has 4"),
        "{}",
        run.stderr
    );

    // A truth file of an older `bragg simulate` (no `columns`) is still read.
    let mut old: Value = serde_json::from_slice(&fs::read(&truth).expect("read")).expect("JSON");
    old.as_object_mut().expect("object").remove("columns");
    let old_truth = scratch("eval-old-truth.json");
    fs::write(&old_truth, old.to_string()).expect("write");
    let run = bragg(&[
        "evaluate",
        s(&sensor()),
        s(&frames),
        "--truth",
        s(&old_truth),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
}

#[test]
fn a_coarse_sample_count_warns() {
    let run = bragg(&["compile", s(&sensor()), "--samples", "2"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(
        run.stderr.starts_with("warning: --samples 2") && run.stderr.contains("at least 40"),
        "{}",
        run.stderr
    );
    let run = bragg(&["compile", s(&sensor()), "--samples", "40"]);
    assert!(run.stderr.is_empty(), "{}", run.stderr);
}

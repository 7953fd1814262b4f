//! `bragg serve` and `bragg reconstruct` against it over loopback, through the binary:
//! the first stdout line, the interrogator fields of each frame, faults as error records,
//! and a recorded run replayed bit for bit.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_bragg");

fn sensor() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("sensors/reference-cdm.yaml")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bragg-acq-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    dir
}

/// Frames within every default window: shifts of at most ±0.8 nm.
fn frames_file(dir: &Path, n: usize) -> PathBuf {
    let path = dir.join("frames.csv");
    let mut text = String::from("frame,f1.aa1,f2.aa1,f1.aa2,f2.aa2,f1.aa3,f2.aa3\n");
    let reference = [1535.0, 1540.0, 1545.0, 1550.0, 1555.0, 1560.0];
    for i in 0..n {
        let phase = i as f64 / n as f64 * std::f64::consts::TAU;
        let row: Vec<String> = reference
            .iter()
            .enumerate()
            .map(|(c, l0)| {
                let sign = if c % 2 == 0 { 1.0 } else { -1.0 };
                format!(
                    "{}",
                    l0 + sign * 0.8 * phase.sin() * (1.0 + c as f64 / 6.0) / 2.0
                )
            })
            .collect();
        text.push_str(&format!("{i},{}\n", row.join(",")));
    }
    std::fs::write(&path, text).expect("writes");
    path
}

/// A running `bragg serve`, killed when dropped.
struct Server {
    child: Child,
    line: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn serve(args: &[&str]) -> Server {
    let mut child = Command::new(BIN)
        .arg("serve")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("bragg serve starts");
    let mut line = String::new();
    BufReader::new(child.stdout.take().expect("piped"))
        .read_line(&mut line)
        .expect("a first line");
    Server { child, line }
}

fn reconstruct(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(BIN)
        .arg("reconstruct")
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_recorded_sm130_run_replays_bit_for_bit() {
    let dir = scratch("sm130");
    let frames = frames_file(&dir, 40);
    let s = sensor();
    let server = serve(&[
        "sm130",
        s.to_str().expect("utf-8"),
        frames.to_str().expect("utf-8"),
    ]);
    let addr = server
        .line
        .trim()
        .strip_prefix("listening on ")
        .expect("the first line names the address");
    assert!(addr.starts_with("127.0.0.1:"), "{addr}");
    let raw = dir.join("raw.csv");
    let live = dir.join("live.jsonl");
    let (code, _, err) = reconstruct(&[
        s.to_str().expect("utf-8"),
        &format!("sm130://{addr}"),
        "--frames",
        "25",
        "--record",
        raw.to_str().expect("utf-8"),
        "-o",
        live.to_str().expect("utf-8"),
    ]);
    assert_eq!(code, 0, "{err}");
    let live_text = std::fs::read_to_string(&live).expect("written");
    assert_eq!(live_text.lines().count(), 25);
    let first: serde_json::Value =
        serde_json::from_str(live_text.lines().next().expect("a line")).expect("JSON");
    assert_eq!(first["frame"], 0);
    assert_eq!(first["interrogator"]["serial"], "130001");
    assert_eq!(first["interrogator"]["counter"], 0);
    assert!(
        first["interrogator"]["timestamp_s"]
            .as_f64()
            .expect("a number")
            > 1e9
    );
    assert!(first["time_s"].as_f64().expect("a number") >= 0.0);
    // The replay of the record reproduces the live output byte for byte.
    let (code, replay, err) =
        reconstruct(&[s.to_str().expect("utf-8"), raw.to_str().expect("utf-8")]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(replay, live_text);
}

#[test]
fn a_hyperion_stream_with_faults_gives_error_records_and_goes_on() {
    let dir = scratch("hyperion");
    let frames = frames_file(&dir, 40);
    let s = sensor();
    let server = serve(&[
        "hyperion",
        s.to_str().expect("utf-8"),
        frames.to_str().expect("utf-8"),
        "--drop-every",
        "5",
        "--ghost-every",
        "7",
    ]);
    let line = server.line.trim();
    let (cmd, peaks) = line
        .strip_prefix("listening on ")
        .and_then(|l| l.split_once(" (commands), "))
        .expect("listening on A (commands), B (peaks)");
    let peaks = peaks.strip_suffix(" (peaks)").expect("(peaks)");
    let stream_port = peaks.rsplit(':').next().expect("a port");
    let (code, out, err) = reconstruct(&[
        s.to_str().expect("utf-8"),
        &format!("hyperion://{cmd}?stream_port={stream_port}"),
        "--frames",
        "20",
    ]);
    assert_eq!(code, 3, "{err}");
    let records: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON"))
        .collect();
    assert_eq!(records.len(), 20);
    let errors: Vec<u64> = records
        .iter()
        .filter(|r| r.get("error").is_some())
        .map(|r| r["frame"].as_u64().expect("an id"))
        .collect();
    // Frames 5, 10, 15, 20 (1-based) lose a peak: ids 4, 9, 14, 19.
    assert_eq!(errors, vec![4, 9, 14, 19]);
    assert!(
        records[4]["error"]
            .as_str()
            .expect("text")
            .starts_with("channel 1, grating `f1.aa1`: no peak"),
        "{}",
        records[4]
    );
    assert!(err.contains("ghost peak(s) outside every window"), "{err}");
}

#[test]
fn an_interrogator_source_needs_an_acquisition_section() {
    let dir = scratch("noacq");
    let text = std::fs::read_to_string(sensor()).expect("reads");
    let base = text.split("\nacquisition:").next().expect("split");
    let path = dir.join("sensor.yaml");
    std::fs::write(&path, base).expect("writes");
    let (code, _, err) = reconstruct(&[
        path.to_str().expect("utf-8"),
        "sm130://127.0.0.1:1",
        "--frames",
        "1",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("no `acquisition` section"), "{err}");
}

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

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(BIN).args(args).output().expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Still frames: every grating at λ₀ ± 1 pm, the sign alternating (mean λ₀; over 2k
/// frames the sample standard deviation is 1 pm · √(2k/(2k − 1))).
fn still_file(dir: &Path, n: usize) -> PathBuf {
    let path = dir.join("still.csv");
    let mut text = String::from("frame,f1.aa1,f2.aa1,f1.aa2,f2.aa2,f1.aa3,f2.aa3\n");
    let reference = [1535.0, 1540.0, 1545.0, 1550.0, 1555.0, 1560.0];
    for i in 0..n {
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        let row: Vec<String> = reference
            .iter()
            .map(|l0| format!("{}", l0 + sign * 0.001))
            .collect();
        text.push_str(&format!("{i},{}\n", row.join(",")));
    }
    std::fs::write(&path, text).expect("writes");
    path
}

fn address(server: &Server) -> String {
    server
        .line
        .trim()
        .strip_prefix("listening on ")
        .expect("the first line names the address")
        .to_owned()
}

#[test]
fn a_reference_captured_from_an_interrogator_is_the_mean_and_feeds_reference() {
    let dir = scratch("reference");
    let still = still_file(&dir, 20);
    let s = sensor();
    let s = s.to_str().expect("utf-8");
    let server = serve(&["sm130", s, still.to_str().expect("utf-8"), "--loop"]);
    let url = format!("sm130://{}", address(&server));
    let straight = dir.join("straight.csv");
    let report = dir.join("report.json");
    let (code, _, err) = run(&[
        "reference",
        s,
        &url,
        "-o",
        straight.to_str().expect("utf-8"),
        "--report",
        report.to_str().expect("utf-8"),
    ]);
    assert_eq!(code, 0, "{err}");
    // 200 frames (the default) of the ±1 pm alternation: mean λ₀, σ = √(200/199) pm.
    let text = std::fs::read_to_string(&straight).expect("written");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("f1.aa1,f2.aa1,f1.aa2,f2.aa2,f1.aa3,f2.aa3")
    );
    let means: Vec<f64> = lines
        .next()
        .expect("a row")
        .split(',')
        .map(|v| v.parse().expect("a number"))
        .collect();
    for (m, l0) in means
        .iter()
        .zip([1535.0, 1540.0, 1545.0, 1550.0, 1555.0, 1560.0])
    {
        assert!((m - l0).abs() < 1e-9, "{m} vs {l0}");
    }
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("written")).expect("JSON");
    assert_eq!(r["accepted"], true);
    assert_eq!(r["frames"], 200);
    let want = (200.0f64 / 199.0).sqrt();
    for g in r["gratings"].as_array().expect("gratings") {
        let s = g["std_pm"].as_f64().expect("a number");
        assert!((s - want).abs() < 1e-6, "{g}");
    }
    assert!(err.contains("σ 1.003 pm"), "{err}");
    // `--reference URL` captures the same 200 frames: the same reconstruction as the file.
    let frames = frames_file(&dir, 10);
    let frames = frames.to_str().expect("utf-8");
    let (code, from_file, err) =
        reconstruct(&[s, frames, "--reference", straight.to_str().expect("utf-8")]);
    assert_eq!(code, 0, "{err}");
    let (code, from_url, err) = reconstruct(&[s, frames, "--reference", &url]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(from_url, from_file);
    assert!(err.contains("the mean of 200 frames"), "{err}");
}

#[test]
fn a_reference_of_a_moving_sensor_or_with_rejected_frames_is_refused() {
    let dir = scratch("refused");
    let moving = frames_file(&dir, 40);
    let s = sensor();
    let s = s.to_str().expect("utf-8");
    let straight = dir.join("straight.csv");
    let out = straight.to_str().expect("utf-8");
    let server = serve(&["hyperion", s, moving.to_str().expect("utf-8")]);
    let line = server.line.trim().to_owned();
    let (cmd, peaks) = line
        .strip_prefix("listening on ")
        .and_then(|l| l.split_once(" (commands), "))
        .expect("listening on A (commands), B (peaks)");
    let port = peaks
        .strip_suffix(" (peaks)")
        .and_then(|p| p.rsplit(':').next())
        .expect("a port");
    let url = format!("hyperion://{cmd}?stream_port={port}");
    let (code, _, err) = run(&["reference", s, &url, "--frames", "30", "-o", out]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("the sensor moved during the capture"), "{err}");
    assert!(!straight.exists());
    // A file works the same way: still frames with a dropped peak are refused.
    let still = still_file(&dir, 20);
    let dropped = dir.join("dropped.csv");
    let text = std::fs::read_to_string(&still).expect("reads");
    std::fs::write(&dropped, text.replacen(",1545.001,", ",,", 1)).expect("writes");
    let (code, _, err) = run(&["reference", s, dropped.to_str().expect("utf-8"), "-o", out]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("1 frame rejected"), "{err}");
    assert!(!straight.exists());
    // And the whole still file is accepted: every row, on stdout.
    let (code, csv, err) = run(&["reference", s, still.to_str().expect("utf-8")]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("20 frames"), "{err}");
    assert_eq!(csv.lines().count(), 2);
}

/// A child's stderr lines on a channel.
fn stderr_lines(child: &mut Child) -> std::sync::mpsc::Receiver<String> {
    let stderr = child.stderr.take().expect("piped");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

fn wait_for(rx: &std::sync::mpsc::Receiver<String>, what: &str) -> Vec<String> {
    let mut seen = Vec::new();
    loop {
        let line = rx
            .recv_timeout(std::time::Duration::from_secs(20))
            .unwrap_or_else(|_| panic!("no `{what}` on stderr; so far {seen:#?}"));
        let found = line.contains(what);
        seen.push(line);
        if found {
            return seen;
        }
    }
}

fn interrupt(child: &Child) {
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
}

/// Wait for a child at most 20 s.
fn wait_exit(child: &mut Child) -> i32 {
    for _ in 0..400 {
        if let Some(status) = child.try_wait().expect("waits") {
            return status.code().unwrap_or(-1);
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let _ = child.kill();
    panic!("the child did not end within 20 s of Ctrl-C");
}

#[test]
fn ctrl_c_ends_a_live_session_with_its_outputs_complete() {
    let dir = scratch("ctrlc");
    let frames = frames_file(&dir, 40);
    let s = sensor();
    let s = s.to_str().expect("utf-8");
    let server = serve(&[
        "sm130",
        s,
        frames.to_str().expect("utf-8"),
        "--rate-hz",
        "200",
        "--loop",
    ]);
    let raw = dir.join("raw.csv");
    let live = dir.join("live.jsonl");
    let mut child = Command::new(BIN)
        .args([
            "reconstruct",
            s,
            &format!("sm130://{}", address(&server)),
            "--record",
            raw.to_str().expect("utf-8"),
            "-o",
            live.to_str().expect("utf-8"),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starts");
    let err = stderr_lines(&mut child);
    wait_for(&err, "connected to interrogator");
    std::thread::sleep(std::time::Duration::from_millis(400));
    interrupt(&child);
    let code = wait_exit(&mut child);
    let seen = wait_for(&err, "interrupted (Ctrl-C)");
    assert_eq!(code, 0, "{seen:#?}");
    // Complete files under their final names: every line a whole JSON frame, and the
    // record replays to the same bytes.
    let text = std::fs::read_to_string(&live).expect("the output is in place");
    assert!(text.lines().count() >= 10, "{text}");
    for l in text.lines() {
        let v: serde_json::Value = serde_json::from_str(l).expect("a whole JSON line");
        assert!(v["interrogator"]["counter"].is_u64(), "{l}");
    }
    let (code, replay, e) = reconstruct(&[s, raw.to_str().expect("utf-8")]);
    assert_eq!(code, 0, "{e}");
    assert_eq!(replay, text);
}

#[test]
fn evaluate_reads_an_interrogator_serving_the_simulated_frames() {
    let dir = scratch("evaluate");
    let s = sensor();
    let s = s.to_str().expect("utf-8");
    let frames = dir.join("sim.csv");
    let truth = dir.join("truth.json");
    let (code, _, err) = run(&[
        "simulate",
        s,
        "--shape",
        "s-curve",
        "--steps",
        "8",
        "-o",
        frames.to_str().expect("utf-8"),
        "--truth",
        truth.to_str().expect("utf-8"),
    ]);
    assert_eq!(code, 0, "{err}");
    let truth = truth.to_str().expect("utf-8");
    let (code, from_file, err) = run(&[
        "evaluate",
        s,
        frames.to_str().expect("utf-8"),
        "--truth",
        truth,
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    // The Hyperion carries f64 wavelengths: the same numbers as the file.
    let server = serve(&["hyperion", s, frames.to_str().expect("utf-8")]);
    let line = server.line.trim().to_owned();
    let (cmd, peaks) = line
        .strip_prefix("listening on ")
        .and_then(|l| l.split_once(" (commands), "))
        .expect("listening on A (commands), B (peaks)");
    let port = peaks
        .strip_suffix(" (peaks)")
        .and_then(|p| p.rsplit(':').next())
        .expect("a port");
    let url = format!("hyperion://{cmd}?stream_port={port}");
    let (code, live, err) = run(&["evaluate", s, &url, "--truth", truth, "--format", "json"]);
    // The larger bends of the S-curve move peaks across the reference sensor's 10 nm
    // spaced windows (see the README): those frames are error records live; every other
    // frame is evaluated to the same numbers as from the file.
    assert_eq!(code, 3, "{err}");
    let live: serde_json::Value = serde_json::from_str(&live).expect("JSON");
    let file: serde_json::Value = serde_json::from_str(&from_file).expect("JSON");
    let (live, file) = (
        live["frames"].as_array().expect("frames"),
        file["frames"].as_array().expect("frames"),
    );
    assert_eq!(live.len(), 8);
    let mut good = 0;
    for (l, f) in live.iter().zip(file) {
        assert_eq!(l["frame"], f["frame"]);
        match l.get("error") {
            Some(e) => assert!(e.as_str().expect("text").contains("in its window"), "{l}"),
            None => {
                good += 1;
                assert_eq!(l, f);
            }
        }
    }
    assert!(good >= 2, "{live:?}");
}

#[test]
fn view_and_igtl_take_an_interrogator() {
    let dir = scratch("view");
    let frames = frames_file(&dir, 40);
    let s = sensor();
    let s = s.to_str().expect("utf-8");
    let server = serve(&[
        "sm130",
        s,
        frames.to_str().expect("utf-8"),
        "--rate-hz",
        "100",
        "--loop",
    ]);
    let url = format!("sm130://{}", address(&server));
    // The viewer: its state shows frames arriving.
    let mut view = Command::new(BIN)
        .args(["view", s, &url, "--port", "0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("starts");
    let mut first = String::new();
    BufReader::new(view.stdout.take().expect("piped"))
        .read_line(&mut first)
        .expect("a first line");
    let http = first
        .trim()
        .strip_prefix("listening on http://")
        .and_then(|a| a.strip_suffix('/'))
        .expect("listening on http://HOST:PORT/")
        .to_owned();
    let mut frames_seen = 0;
    for _ in 0..100 {
        std::thread::sleep(std::time::Duration::from_millis(100));
        let state = http_get(&http, "/state");
        let v: serde_json::Value = serde_json::from_str(&state).expect("JSON state");
        frames_seen = v["frames"].as_u64().unwrap_or(0);
        if frames_seen >= 5 {
            break;
        }
    }
    assert!(frames_seen >= 5, "the viewer got {frames_seen} frames");
    interrupt(&view);
    assert_eq!(wait_exit(&mut view), 0);
    // OpenIGTLink from an interrogator: a client of --igtl-listen gets shapes.
    let mut child = Command::new(BIN)
        .args([
            "reconstruct",
            s,
            &url,
            "--frames",
            "300",
            "--igtl-listen",
            "127.0.0.1:0",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starts");
    let err = stderr_lines(&mut child);
    let seen = wait_for(&err, "OpenIGTLink: listening on ");
    let addr = seen
        .last()
        .and_then(|l| l.split("OpenIGTLink: listening on ").nth(1))
        .expect("an address")
        .trim()
        .to_owned();
    let mut peer = std::net::TcpStream::connect(&addr).expect("connects");
    peer.set_read_timeout(Some(std::time::Duration::from_secs(10)))
        .expect("a timeout");
    let mut types = std::collections::BTreeSet::new();
    let mut header = [0u8; 58];
    use std::io::Read as _;
    while types.len() < 2 {
        peer.read_exact(&mut header).expect("a message header");
        let kind = String::from_utf8_lossy(&header[2..14])
            .trim_end_matches('\0')
            .to_owned();
        let body = u64::from_be_bytes(header[42..50].try_into().expect("8 bytes"));
        let mut skip = vec![0u8; body as usize];
        peer.read_exact(&mut skip).expect("a body");
        types.insert(kind);
    }
    assert_eq!(
        types.into_iter().collect::<Vec<_>>(),
        vec!["POLYDATA".to_owned(), "TRANSFORM".to_owned()]
    );
    drop(peer);
    assert_eq!(wait_exit(&mut child), 0);
}

fn http_get(addr: &str, path: &str) -> String {
    use std::io::{Read as _, Write as _};
    let mut s = std::net::TcpStream::connect(addr).expect("connects");
    s.set_read_timeout(Some(std::time::Duration::from_secs(5)))
        .expect("a timeout");
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .expect("sends");
    let mut text = String::new();
    let _ = s.read_to_string(&mut text);
    text.split_once("\r\n\r\n")
        .map(|(_, body)| body.to_owned())
        .unwrap_or_default()
}

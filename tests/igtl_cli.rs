//! `bragg reconstruct --igtl-listen` and `--igtl` against an independent OpenIGTLink
//! implementation: pyigtl 0.3.4 (PyPI), driven by `tests/igtl/pyigtl_peer.py`.
//!
//! The script receives the `TRANSFORM` through pyigtl's own receiver (as a client of
//! `--igtl-listen` and as the server of `--igtl`), checks every header with pyigtl's
//! parser and every CRC with pyigtl's CRC-64, compares each `POLYDATA` body byte for byte
//! with pyigtl's packing of the same points and line cell (pyigtl cannot unpack
//! `POLYDATA`), and all of it with the JSON output to float32 precision.
//!
//! The Python is `$BRAGG_PYTHON` or `python3`. Without pyigtl and numpy the tests say so
//! and pass, except under `CI=true`, where `.ci/run` installs them and a missing peer
//! fails.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStderr, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_bragg");
const TIMEOUT: Duration = Duration::from_secs(60);

fn repo(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("igtl_cli");
    std::fs::create_dir_all(&dir).expect("create the scratch directory");
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

fn python() -> String {
    std::env::var("BRAGG_PYTHON").unwrap_or_else(|_| "python3".to_owned())
}

/// Is pyigtl there? Under CI it must be.
fn peer_available() -> bool {
    let ok = Command::new(python())
        .args(["-c", "import pyigtl, numpy"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            std::env::var("CI").is_err(),
            "CI: `{} -c 'import pyigtl, numpy'` failed; .ci/run installs pyigtl==0.3.4",
            python()
        );
        eprintln!(
            "SKIPPED: pyigtl 0.3.4 and numpy are not importable by `{}` (set BRAGG_PYTHON, or `pip install pyigtl==0.3.4 numpy`)",
            python()
        );
    }
    ok
}

/// Lines of a child's stream, on a channel.
fn lines(stream: impl std::io::Read + Send + 'static) -> mpsc::Receiver<String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

/// Wait for a line satisfying `pick`, returning what it picks; collects what went by.
fn wait_line<T>(
    rx: &mpsc::Receiver<String>,
    seen: &mut Vec<String>,
    pick: impl Fn(&str) -> Option<T>,
) -> T {
    loop {
        let line = rx
            .recv_timeout(TIMEOUT)
            .unwrap_or_else(|_| panic!("timed out; lines so far: {seen:#?}"));
        let found = pick(&line);
        seen.push(line);
        if let Some(t) = found {
            return t;
        }
    }
}

fn spawn_bragg(args: &[&str]) -> (Child, mpsc::Receiver<String>) {
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run bragg");
    let stderr: ChildStderr = child.stderr.take().expect("stderr");
    (child, lines(stderr))
}

fn spawn_peer(args: &[&str]) -> (Child, mpsc::Receiver<String>) {
    let mut child = Command::new(python())
        .arg(repo("tests/igtl/pyigtl_peer.py"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("run the pyigtl peer");
    let stdout = child.stdout.take().expect("stdout");
    (child, lines(stdout))
}

fn planar_frames() -> Vec<u8> {
    std::fs::read(repo("tests/fixtures/frames/reference-cdm.csv")).expect("the fixture")
}

/// Frames of a spatial sensor, from `bragg simulate`.
fn spatial_frames() -> Vec<u8> {
    let path = scratch("helix.csv");
    let out = Command::new(BIN)
        .args(["simulate", "--shape", "helix", "--steps", "12", "-o"])
        .arg(&path)
        .arg(repo("sensors/mcf-4core-catheter.yaml"))
        .output()
        .expect("run bragg simulate");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::read(&path).expect("the simulated frames")
}

/// `--igtl-listen` on port 0: the peer connects (pyigtl client + raw socket), then the
/// frames go in on stdin; the peer checks everything once Bragg closes.
fn listen_case(sensor: &str, frames: &[u8], extra: &[&str], name: &str) {
    let out = scratch(name);
    let out_s = out.to_str().expect("utf-8 path");
    let sensor = repo(sensor);
    let mut args = vec![
        "reconstruct",
        sensor.to_str().expect("utf-8 path"),
        "-",
        "--igtl-listen",
        "127.0.0.1:0",
        "-o",
        out_s,
    ];
    args.extend_from_slice(extra);
    let (mut bragg, err) = spawn_bragg(&args);
    let mut seen = Vec::new();
    let addr = wait_line(&err, &mut seen, |l| {
        l.strip_prefix("OpenIGTLink: listening on ")
            .map(str::to_owned)
    });
    let mut peer_args = vec!["listen", addr.as_str(), out_s];
    if extra.contains(&"--igtl-no-curvature") {
        peer_args.push("--no-curvature");
    }
    let (mut peer, peer_out) = spawn_peer(&peer_args);
    // Both of the peer's connections are being served before any frame goes in.
    for _ in 0..2 {
        wait_line(&err, &mut seen, |l| l.ends_with(" connected").then_some(()));
    }
    {
        let mut stdin = bragg.stdin.take().expect("stdin");
        stdin.write_all(frames).expect("write the frames");
    }
    let status = bragg.wait().expect("bragg ends");
    // 0 or 3 (the planar fixture has two bad rows on purpose).
    assert!(matches!(status.code(), Some(0 | 3)), "{status:?} {seen:#?}");
    let mut report = Vec::new();
    let ok = wait_line(&peer_out, &mut report, |l| {
        l.starts_with("ok ").then(|| l.to_owned())
    });
    assert!(peer.wait().expect("the peer ends").success(), "{report:#?}");
    eprintln!("{ok}");
    let summary = wait_line(&err, &mut seen, |l| {
        l.contains("shapes reconstructed").then(|| l.to_owned())
    });
    assert!(summary.contains("over 2 connection(s)"), "{summary}");
}

#[test]
fn pyigtl_checks_the_planar_stream_of_a_listener() {
    if peer_available() {
        listen_case(
            "sensors/reference-cdm.yaml",
            &planar_frames(),
            &[],
            "planar.jsonl",
        );
    }
}

#[test]
fn pyigtl_checks_the_spatial_stream_byte_for_byte_without_attributes() {
    if peer_available() {
        listen_case(
            "sensors/mcf-4core-catheter.yaml",
            &spatial_frames(),
            &[
                "--igtl-no-curvature",
                "--igtl-rate-hz",
                "1000",
                "--samples",
                "40",
            ],
            "spatial.jsonl",
        );
    }
}

#[test]
fn pyigtl_server_receives_the_tip_from_the_client() {
    if !peer_available() {
        return;
    }
    let out = scratch("client.jsonl");
    let out_s = out.to_str().expect("utf-8 path");
    let (mut peer, peer_out) = spawn_peer(&["serve", out_s]);
    let mut report = Vec::new();
    let port = wait_line(&peer_out, &mut report, |l| {
        l.strip_prefix("port ").map(str::to_owned)
    });
    let target = format!("127.0.0.1:{port}");
    let sensor = repo("sensors/reference-cdm.yaml");
    let (mut bragg, err) = spawn_bragg(&[
        "reconstruct",
        sensor.to_str().expect("utf-8 path"),
        "-",
        "--igtl",
        &target,
        "-o",
        out_s,
    ]);
    let mut seen = Vec::new();
    wait_line(&err, &mut seen, |l| l.ends_with(" connected").then_some(()));
    {
        let mut stdin = bragg.stdin.take().expect("stdin");
        stdin.write_all(&planar_frames()).expect("write the frames");
    }
    let status = bragg.wait().expect("bragg ends");
    assert_eq!(status.code(), Some(3), "{seen:#?}");
    {
        let mut stdin = peer.stdin.take().expect("the peer's stdin");
        writeln!(stdin, "done").expect("tell the peer");
    }
    wait_line(&peer_out, &mut report, |l| {
        l.starts_with("ok ").then_some(())
    });
    assert!(peer.wait().expect("the peer ends").success(), "{report:#?}");
}

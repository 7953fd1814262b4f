//! `bragg view` end to end in headless Chromium: the page loads from the binary, sees the
//! shape update as the replayed frames arrive, and the tip it drew is the JSON output's
//! tip, at the pixel the page's documented projection puts it.
//!
//! Chromium (the Debian `chromium` package, installed by `.ci/run`) runs with a virtual
//! time budget and `--dump-dom`; the page is opened as `/?longpoll`, so each state is one
//! response and virtual time stands still while the page waits for the next frame.
//! Without Chromium the test says so and passes, except under `CI=true`.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_bragg");
/// The canvas size and the projection of the page (`crates/bragg-view/src/page.html`).
const CANVAS_PX: f64 = 640.0;

fn repo(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("view_cli");
    std::fs::create_dir_all(&dir).expect("create the scratch directory");
    dir.join(name)
}

fn chromium() -> Option<&'static str> {
    let found = ["chromium", "chromium-browser"].into_iter().find(|c| {
        Command::new(c)
            .arg("--version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    });
    if found.is_none() {
        assert!(
            std::env::var("CI").is_err(),
            "CI: chromium is missing; .ci/run installs the Debian package"
        );
        eprintln!("SKIPPED: chromium is not installed (apt-get install chromium)");
    }
    found
}

/// A recording of a planar sensor: the first frame at t = 0, the rest from t = 8 s every
/// 0.3 s (the page has loaded by then and sees each one arrive).
fn recording() -> PathBuf {
    let raw = scratch("sweep-raw.csv");
    let out = Command::new(BIN)
        .args(["simulate", "--shape", "linear", "--steps", "6", "-o"])
        .arg(&raw)
        .arg(repo("sensors/reference-cdm.yaml"))
        .output()
        .expect("run bragg simulate");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&raw).expect("the frames");
    let mut lines = text.lines();
    let header = lines.next().expect("a header");
    let (first, rest) = header.split_once(',').expect("frame column first");
    assert_eq!(first, "frame");
    let mut csv = format!("frame,time_s,{rest}\n");
    for (i, line) in lines.enumerate() {
        let (id, values) = line.split_once(',').expect("a frame id");
        let t = if i == 0 { 0.0 } else { 8.0 + 0.3 * i as f64 };
        csv.push_str(&format!("{id},{t},{values}\n"));
    }
    let path = scratch("sweep.csv");
    std::fs::write(&path, csv).expect("write the recording");
    path
}

fn attribute<'a>(dom: &'a str, name: &str) -> &'a str {
    let key = format!("{name}=\"");
    let start = dom
        .find(&key)
        .unwrap_or_else(|| panic!("no {name} in {dom}"))
        + key.len();
    let end = dom[start..].find('"').expect("a closing quote") + start;
    &dom[start..end]
}

#[test]
fn the_page_draws_the_live_tip_of_the_json_output() {
    let Some(browser) = chromium() else {
        return;
    };
    let frames = recording();
    let sensor = repo("sensors/reference-cdm.yaml");
    // The expected tip: `bragg reconstruct` on the same file, its last frame.
    let out = Command::new(BIN)
        .arg("reconstruct")
        .arg(&sensor)
        .arg(&frames)
        .output()
        .expect("run bragg reconstruct");
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let records: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON"))
        .collect();
    let last = records.last().expect("frames");
    let tip: Vec<f64> = last["tip_mm"]
        .as_array()
        .expect("tip")
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect();

    let mut view = Command::new(BIN)
        .arg("view")
        .arg(&sensor)
        .arg(&frames)
        .args(["--port", "0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("run bragg view");
    let mut first = String::new();
    BufReader::new(view.stdout.take().expect("stdout"))
        .read_line(&mut first)
        .expect("the first line");
    let url = first
        .trim()
        .strip_prefix("listening on ")
        .unwrap_or_else(|| panic!("first line: {first}"))
        .to_owned();
    assert!(
        url.starts_with("http://127.0.0.1:") && url.ends_with('/'),
        "{url}"
    );

    let profile = scratch("chromium-profile");
    let mut chrome = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--virtual-time-budget=60000",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("{url}?longpoll"))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("run chromium");
    let start = Instant::now();
    while chrome.try_wait().expect("wait").is_none() {
        if start.elapsed() > Duration::from_secs(120) {
            let _ = chrome.kill();
            let _ = view.kill();
            panic!("chromium did not finish");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let mut dom = String::new();
    std::io::Read::read_to_string(&mut chrome.stdout.take().expect("stdout"), &mut dom)
        .expect("the DOM");
    let _ = view.kill();
    let _ = view.wait();

    let drawn = &dom[dom.find("id=\"drawn\"").expect("the drawn element")..];
    // The shape updated as frames arrived: several distinct frames drawn, in order, the
    // last one last.
    let mut seen: Vec<i64> = attribute(drawn, "data-seen")
        .split(',')
        .map(|f| f.parse().expect("a frame id"))
        .collect();
    // The source's end is one more update of the last frame.
    seen.dedup();
    assert!(seen.len() >= 3, "frames drawn: {seen:?}");
    assert!(seen.windows(2).all(|w| w[0] < w[1]), "{seen:?}");
    assert_eq!(
        Some(seen[seen.len() - 1]),
        last["frame"].as_i64(),
        "{seen:?}"
    );
    assert_eq!(attribute(drawn, "data-ended"), "true");
    // The tip drawn is the JSON output's tip.
    let drawn_tip: Vec<f64> =
        serde_json::from_str(&attribute(drawn, "data-tip-mm").replace("&quot;", "\""))
            .expect("a tip");
    assert_eq!(drawn_tip.len(), 3);
    assert!(
        (drawn_tip[0] - tip[0]).abs() < 1e-12,
        "{drawn_tip:?} {tip:?}"
    );
    assert!(
        (drawn_tip[1] - tip[1]).abs() < 1e-12,
        "{drawn_tip:?} {tip:?}"
    );
    // At the pixel of the page's planar projection: x right, y up, 0.42 of the canvas
    // per sensor length (35 mm), the base at 92 % of the height.
    let px: Vec<f64> = serde_json::from_str(attribute(drawn, "data-tip-px")).expect("px");
    let scale = 0.42 * CANVAS_PX / 35.0;
    assert!(
        (px[0] - (CANVAS_PX / 2.0 + scale * tip[0])).abs() < 0.01,
        "{px:?}"
    );
    assert!(
        (px[1] - (CANVAS_PX * 0.92 - scale * tip[1])).abs() < 0.01,
        "{px:?}"
    );
}

/// `bragg report` on a simulated recording with its truth: one page, three plots, the
/// error table; an output that is the input is refused.
#[test]
fn report_writes_one_self_contained_page() {
    let sensor = repo("sensors/reference-cdm.yaml");
    let frames = scratch("report-frames.csv");
    let truth = scratch("report-truth.json");
    let recording = scratch("report.jsonl");
    let out = Command::new(BIN)
        .args(["simulate", "--shape", "linear", "--steps", "5", "-o"])
        .arg(&frames)
        .arg("--truth")
        .arg(&truth)
        .arg(&sensor)
        .output()
        .expect("simulate");
    assert!(out.status.success());
    let out = Command::new(BIN)
        .arg("reconstruct")
        .arg(&sensor)
        .arg(&frames)
        .arg("-o")
        .arg(&recording)
        .output()
        .expect("reconstruct");
    assert!(out.status.success());
    let html = scratch("report.html");
    let out = Command::new(BIN)
        .arg("report")
        .arg(&recording)
        .arg("--truth")
        .arg(&truth)
        .arg("-o")
        .arg(&html)
        .output()
        .expect("report");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let page = std::fs::read_to_string(&html).expect("the page");
    assert_eq!(page.matches("<svg").count(), 3);
    assert!(page.contains("<td>5</td>"), "five frames matched");
    assert!(!page.contains("http") && !page.contains("<script"));
    let out = Command::new(BIN)
        .arg("report")
        .arg(&recording)
        .arg("-o")
        .arg(&recording)
        .output()
        .expect("report");
    assert_eq!(out.status.code(), Some(1));
}

/// `bragg view SENSOR -` serves its page before the first input line arrives: the
/// address is on stdout while stdin is still silent.
#[test]
fn the_page_is_served_before_stdin_says_anything() {
    let sensor = repo("sensors/reference-cdm.yaml");
    let mut view = Command::new(BIN)
        .args(["view", sensor.to_str().expect("UTF-8 path"), "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("run bragg view");
    let stdout = view.stdout.take().expect("stdout");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut first = String::new();
        let _ = BufReader::new(stdout).read_line(&mut first);
        let _ = tx.send(first);
    });
    let first = rx.recv_timeout(Duration::from_secs(20));
    let _ = view.kill();
    let _ = view.wait();
    let first = first.expect("the address arrives with stdin silent");
    assert!(
        first.starts_with("listening on http://127.0.0.1:"),
        "{first}"
    );
}

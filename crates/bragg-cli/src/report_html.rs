//! `bragg report RECON.jsonl [--truth TRUTH.json] -o report.html`: one self-contained
//! page of a recording ([`bragg_view::report`]), written through bragg-io's safe
//! outputs (never over an input, complete or absent).

use std::io::{BufRead, BufReader};
use std::path::PathBuf;

use bragg_io::{AtomicFile, Inputs};
use bragg_view::report::{ReportFrame, ReportInput, TruthFrame, render_html};
use serde_json::Value;

use crate::Failure;
use crate::reconstruct::Fatal;

/// Most frames a report reads (its memory bound).
pub const MAX_REPORT_FRAMES: usize = 20_000;

/// What `bragg report` was asked to do.
pub struct Request {
    /// The JSON Lines of `bragg reconstruct`.
    pub recording: PathBuf,
    /// `bragg simulate --truth` JSON.
    pub truth: Option<PathBuf>,
    /// The HTML file to write.
    pub output: PathBuf,
}

fn point(v: &Value) -> Option<[f64; 3]> {
    let a = v.as_array()?;
    let c = |i: usize| a.get(i).and_then(Value::as_f64);
    match a.len() {
        2 => Some([c(0)?, c(1)?, 0.0]),
        3 => Some([c(0)?, c(1)?, c(2)?]),
        _ => None,
    }
}

fn points(v: &Value) -> Option<Vec<[f64; 3]>> {
    v.as_array()?.iter().map(point).collect()
}

fn id(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => String::new(),
        other => other.to_string(),
    }
}

/// Run; returns the exit status.
pub fn run(request: &Request) -> Result<u8, Failure> {
    let mut inputs = Inputs::new();
    inputs.add("the recording", &request.recording);
    if let Some(t) = &request.truth {
        inputs.add("the truth", t);
    }
    inputs.check_output("the report", &request.output)?;
    let name = request.recording.display().to_string();
    let file = std::fs::File::open(&request.recording)
        .map_err(|e| Fatal(format!("cannot read {name}: {e}")))?;
    let mut input = ReportInput {
        title: request
            .recording
            .file_name()
            .map_or_else(|| name.clone(), |n| n.to_string_lossy().into_owned()),
        ..ReportInput::default()
    };
    for (i, line) in BufReader::new(file).lines().enumerate() {
        let line = line.map_err(|e| Fatal(format!("cannot read {name}: {e}")))?;
        if line.trim().is_empty() {
            continue;
        }
        let bad = |what: &str| Fatal(format!("{name}:{}: {what}", i + 1));
        let v: Value = serde_json::from_str(&line).map_err(|e| {
            bad(&format!(
                "not JSON ({e}); expected `bragg reconstruct` output"
            ))
        })?;
        if v.get("error").is_some() {
            input.rejected += 1;
            continue;
        }
        if input.frames.len() == MAX_REPORT_FRAMES {
            return Err(bad(&format!(
                "more than {MAX_REPORT_FRAMES} frames; hint: report a thinned recording (e.g. every 10th line)"
            ))
            .into());
        }
        let nodes = v["nodes"]
            .as_array()
            .ok_or_else(|| bad("no `nodes` array"))?;
        if input.nodes.is_empty() {
            input.nodes = nodes.iter().map(|n| id(&n["id"])).collect();
        }
        input.frames.push(ReportFrame {
            frame: id(&v["frame"]),
            time_s: v["time_s"].as_f64(),
            tip_mm: point(&v["tip_mm"]).ok_or_else(|| bad("`tip_mm`: expected 2 or 3 numbers"))?,
            centerline_mm: points(&v["centerline_mm"])
                .ok_or_else(|| bad("`centerline_mm`: expected points of 2 or 3 numbers"))?,
            curvature_per_mm: nodes
                .iter()
                .map(|n| n["curvature_per_mm"].as_f64())
                .collect::<Option<_>>()
                .ok_or_else(|| bad("`nodes[].curvature_per_mm`: expected numbers"))?,
        });
    }
    if let Some(path) = &request.truth {
        let tname = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| Fatal(format!("cannot read {tname}: {e}")))?;
        let v: Value =
            serde_json::from_slice(&bytes).map_err(|e| Fatal(format!("{tname}: not JSON: {e}")))?;
        let frames = v["frames"].as_array().ok_or_else(|| {
            Fatal(format!(
                "{tname}: no `frames` array; expected `bragg simulate --truth` output"
            ))
        })?;
        let truth = frames
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let bad = |what: &str| Fatal(format!("{tname}: frames[{i}].{what}"));
                Ok(TruthFrame {
                    frame: id(&f["frame"]),
                    tip_mm: point(&f["tip_mm"])
                        .ok_or_else(|| bad("tip_mm: expected 2 or 3 numbers"))?,
                    centerline_mm: points(&f["centerline_mm"])
                        .ok_or_else(|| bad("centerline_mm: expected points"))?,
                })
            })
            .collect::<Result<Vec<_>, Fatal>>()?;
        input.truth = Some(truth);
    }
    let html = render_html(&input);
    let what = request.output.display().to_string();
    let mut out = AtomicFile::create(&request.output)
        .map_err(|e| Fatal(format!("cannot write {what}: {e}")))?;
    std::io::Write::write_all(&mut out, html.as_bytes()).map_err(Failure::write(&what))?;
    out.commit().map_err(Failure::write(&what))?;
    Ok(crate::EXIT_OK)
}

//! `bragg evaluate`: reconstruct frames and compare them with the truth `bragg simulate`
//! wrote, as in the paper's Tables IV–V. The protocol (the truth checked against the
//! sensor, rows matched to it by frame id, scored, counted) is
//! [`bragg_eval::evaluation`]'s; this reads the files and the source and renders it.
//!
//! Shape error: for every ground-truth centreline point, its distance to the reconstructed
//! centreline (the nearest point of the polyline); per frame its mean, population standard
//! deviation and maximum. Tip error: the distance between the tips. Overall: the mean,
//! population standard deviation and maximum of all point errors of all frames, and the
//! mean and population standard deviation of the tip errors. Frames the engine rejects
//! are listed with their reason and left out of the overall figures (exit status 3).
//!
//! JSON (`--format json`):
//!
//! ```json
//! {
//!   "frames": [
//!     { "frame": 0, "tip_angle_deg": -90.0, "shape_mean_mm": 0.001, "shape_std_mm": 0.0008,
//!       "shape_max_mm": 0.0058, "tip_error_mm": 0.0058 },
//!     { "frame": 7, "error": "…why the engine rejected it…" }
//!   ],
//!   "overall": { "shape_mean_mm": …, "shape_std_mm": …, "shape_max_mm": …,
//!                "tip_mean_mm": …, "tip_std_mm": … }
//! }
//! ```
//!
//! The overall figures are `null` when no frame could be evaluated.

use std::fmt::Write as _;
use std::path::PathBuf;

use bragg_eval::evaluation::{Evaluation, FrameResult};
use bragg_eval::truth_file::Truth;
use bragg_sim::FrameMetrics;
use serde::Serialize;

use bragg_acq::{Item, Limits, Source, SourceSpec};
use bragg_io::FrameId;

use crate::reconstruct::{EXIT_SOME_REJECTED, Fatal};
use crate::{Failure, diag};

/// Report format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReportFormat {
    /// Markdown tables.
    Markdown,
    /// One JSON object.
    Json,
}

/// What `bragg evaluate` was asked to do.
#[derive(Debug, Clone)]
pub struct Request {
    /// The sensor description used to reconstruct.
    pub sensor: PathBuf,
    /// Frames CSV.
    pub frames: PathBuf,
    /// Truth JSON from `bragg simulate --truth`.
    pub truth: PathBuf,
    /// Reference wavelengths CSV (mean of its rows).
    pub reference: Option<PathBuf>,
    /// Report format.
    pub format: ReportFormat,
}

/// Read and parse the truth file ([`bragg_eval::truth_file`]).
fn read_truth(path: &std::path::Path) -> Result<Truth, Fatal> {
    let where_ = path.display();
    let bytes = std::fs::read(path).map_err(|e| Fatal(format!("cannot read {where_}: {e}")))?;
    bragg_eval::truth_file::parse_truth(&bytes).map_err(|e| Fatal(format!("{where_}: {e}")))
}

#[derive(Serialize)]
#[serde(untagged)]
enum FrameOut {
    Good {
        frame: FrameId,
        tip_angle_deg: f64,
        shape_mean_mm: f64,
        shape_std_mm: f64,
        shape_max_mm: f64,
        tip_error_mm: f64,
    },
    Rejected {
        frame: FrameId,
        error: String,
    },
}

#[derive(Serialize)]
struct OverallOut {
    shape_mean_mm: Option<f64>,
    shape_std_mm: Option<f64>,
    shape_max_mm: Option<f64>,
    tip_mean_mm: Option<f64>,
    tip_std_mm: Option<f64>,
}

#[derive(Serialize)]
struct Report {
    frames: Vec<FrameOut>,
    overall: OverallOut,
}

/// Run the command; returns the exit status.
pub fn run(request: &Request) -> Result<u8, Failure> {
    let spec = crate::reference::source_spec(&request.frames)?;
    let mut inputs = bragg_io::Inputs::new();
    inputs
        .add("the sensor", &request.sensor)
        .add("the truth", &request.truth);
    match &spec {
        SourceSpec::File(path) => {
            inputs.add("the frames", path);
        }
        SourceSpec::Stdin => {
            inputs.add_stdin();
        }
        _ => {}
    }
    if let Some(path) = &request.reference {
        inputs.add("the reference", path);
    }
    inputs.check_stdout()?;
    let sensor = crate::load_sensor(&request.sensor, None)?;
    let plan = bragg_compile::compile(&sensor);
    let truth = read_truth(&request.truth)?;
    let truth_where = request.truth.display();
    // A truth file names its sensor's gratings: another sensor's truth is refused.
    let mut evaluation =
        Evaluation::new(plan, truth).map_err(|e| Fatal(format!("{truth_where}: {e}")))?;
    if let Some(path) = &request.reference {
        let reference = crate::reference::wavelengths(path, &sensor, evaluation.plan().columns())?;
        evaluation.set_reference(&reference).map_err(|e| {
            Fatal(format!(
                "{}: {}",
                path.display(),
                crate::reconstruct::describe_frame_error(&e, evaluation.plan())
            ))
        })?;
    }
    let plan = evaluation.plan().clone();
    let limits = Limits {
        frames: evaluation.frames_to_read(spec.is_live()),
        ..Limits::default()
    };
    let mut source =
        Source::open(&spec, plan.columns(), sensor.acquisition(), limits).map_err(Fatal)?;
    if spec.is_live() {
        source.stop_on(crate::live::interrupt_flag());
    }
    let where_ = source.name().to_owned();
    while let Some(item) = source.next_item() {
        let (line, id, values) = match item {
            Item::Event(e) => {
                diag!("{where_}: {e}");
                continue;
            }
            Item::Frame(f) => (f.line, f.id, Ok(f.wavelengths_nm)),
            Item::Rejected(r) => (r.line, r.id, Err(r.message)),
        };
        let result = evaluation
            .frame(line, id, values.as_deref().map_err(String::clone))
            .map_err(|e| {
                Fatal(format!(
                    "{where_}: line {}: frame {} is not in the truth file {truth_where}",
                    e.line,
                    bragg_io::excerpt(e.id.to_string().as_bytes())
                ))
            })?;
        if let FrameResult::Rejected {
            frame,
            line,
            reason: message,
        } = result
        {
            match frame {
                FrameId::None => diag!("{where_}: line {line}: {message}"),
                id => diag!(
                    "{where_}: line {line} (frame {}): {message}",
                    bragg_io::excerpt(id.to_string().as_bytes())
                ),
            }
        }
    }
    // Every truth frame must have its row: fewer rows are frames of another run.
    let evaluated = evaluation.finish().map_err(|e| {
        Fatal(format!(
            "{where_} has {} frames but the truth file {truth_where} has {}: they are not from the same run",
            e.rows, e.truth
        ))
    })?;
    let good: Vec<FrameMetrics> = evaluated.evaluated().copied().collect();
    let rejected = evaluated.rejected();
    let overall = evaluated.overall;
    let report = Report {
        frames: evaluated
            .frames
            .into_iter()
            .map(|f| match f {
                FrameResult::Evaluated {
                    frame,
                    tip_angle_deg,
                    metrics: m,
                    ..
                } => FrameOut::Good {
                    frame,
                    tip_angle_deg,
                    shape_mean_mm: m.shape_mean_mm,
                    shape_std_mm: m.shape_std_mm,
                    shape_max_mm: m.shape_max_mm,
                    tip_error_mm: m.tip_mm,
                },
                FrameResult::Rejected { frame, reason, .. } => FrameOut::Rejected {
                    frame,
                    error: reason,
                },
            })
            .collect(),
        overall: OverallOut {
            shape_mean_mm: overall.map(|o| o.shape_mean_mm),
            shape_std_mm: overall.map(|o| o.shape_std_mm),
            shape_max_mm: overall.map(|o| o.shape_max_mm),
            tip_mean_mm: overall.map(|o| o.tip_mean_mm),
            tip_std_mm: overall.map(|o| o.tip_std_mm),
        },
    };
    let text = match request.format {
        ReportFormat::Json => {
            let mut text = serde_json::to_string_pretty(&report)
                .map_err(|e| Fatal(format!("cannot format the report: {e}")))?;
            text.push('\n');
            text
        }
        ReportFormat::Markdown => markdown(&report, plan.name(), &request.frames, &good),
    };
    crate::print_product(text.as_bytes())?;
    if rejected > 0 {
        diag!(
            "{where_}: {rejected} of {} frames rejected",
            report.frames.len()
        );
        Ok(EXIT_SOME_REJECTED)
    } else {
        Ok(crate::EXIT_OK)
    }
}

/// A length in mm for a table: four decimals, or three significant digits below 10⁻³.
fn mm(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-3 {
        format!("{v:.2e}")
    } else {
        format!("{v:.4}")
    }
}

fn markdown(
    report: &Report,
    sensor: &str,
    frames: &std::path::Path,
    good: &[FrameMetrics],
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Shape and tip errors: `{sensor}` on {}\n",
        frames.display()
    );
    let _ = writeln!(
        s,
        "Shape error: distance of each true centreline point to the reconstructed centreline; \
         tip error: distance between the tips. All in mm; standard deviations are population \
         (÷ n).\n"
    );
    let _ = writeln!(s, "## Per frame\n");
    let _ = writeln!(
        s,
        "| frame | tip angle (°) | shape mean | shape std | shape max | tip error |"
    );
    let _ = writeln!(s, "| ---: | ---: | ---: | ---: | ---: | ---: |");
    for f in &report.frames {
        match f {
            FrameOut::Good {
                frame,
                tip_angle_deg,
                shape_mean_mm,
                shape_std_mm,
                shape_max_mm,
                tip_error_mm,
            } => {
                let _ = writeln!(
                    s,
                    "| {frame} | {tip_angle_deg:.1} | {} | {} | {} | {} |",
                    mm(*shape_mean_mm),
                    mm(*shape_std_mm),
                    mm(*shape_max_mm),
                    mm(*tip_error_mm)
                );
            }
            FrameOut::Rejected { frame, error } => {
                let error = error.replace('|', "\\|");
                let _ = writeln!(s, "| {frame} | rejected: {error} | | | | |");
            }
        }
    }
    let points: usize = good.iter().map(|f| f.points).sum();
    let _ = writeln!(
        s,
        "\n## Overall ({} of {} frames, {points} points)\n",
        good.len(),
        report.frames.len()
    );
    let _ = writeln!(s, "| shape mean ± std | shape max | tip mean ± std |");
    let _ = writeln!(s, "| ---: | ---: | ---: |");
    let o = &report.overall;
    match (
        o.shape_mean_mm,
        o.shape_std_mm,
        o.shape_max_mm,
        o.tip_mean_mm,
        o.tip_std_mm,
    ) {
        (Some(a), Some(b), Some(c), Some(d), Some(e)) => {
            let _ = writeln!(
                s,
                "| {} ± {} | {} | {} ± {} |",
                mm(a),
                mm(b),
                mm(c),
                mm(d),
                mm(e)
            );
        }
        _ => {
            let _ = writeln!(s, "| – | – | – |");
        }
    }
    s
}

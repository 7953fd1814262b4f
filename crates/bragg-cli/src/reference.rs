//! `bragg reference SENSOR SOURCE`: capture a straight reference from any source, and
//! `--reference` of the other commands taking an interrogator URL. The capture and its
//! verdict are [`bragg_acq::reference`]'s; this renders them.
//!
//! The product is a reference wavelengths CSV (the grating columns, one row: the means),
//! what `--reference` reads. Stderr gets the spread per grating; `--report` the same as
//! JSON:
//!
//! ```json
//! { "source": "sm130://127.0.0.1:1852", "accepted": true, "refusal": null,
//!   "frames": 200, "rejected": 0, "lost_frames": 0, "ghost_peaks": 0,
//!   "noise_pm": 1.0, "max_std_pm": 5.0,
//!   "gratings": [ { "column": "f1.aa1", "mean_nm": 1535.0001, "std_pm": 0.98 }, … ] }
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use bragg_acq::reference::{self, Refused, Settings, Spread};
use bragg_acq::{Limits, Source, SourceSpec};
use bragg_model::Sensor;
use serde::Serialize;

use crate::reconstruct::Fatal;
use crate::{Failure, diag};

/// What `bragg reference` was asked to do.
#[derive(Debug, Clone)]
pub struct Request {
    /// The sensor description.
    pub sensor: PathBuf,
    /// A frames file, `-`, or an interrogator URL.
    pub source: PathBuf,
    /// Frames to average (default: 200 live, every row of a file).
    pub frames: Option<u64>,
    /// Stop after this long, s.
    pub duration_s: Option<f64>,
    /// No frame for this long is a timeout, s.
    pub timeout_s: Option<f64>,
    /// The interrogator's noise σ, pm.
    pub noise_pm: f64,
    /// The reference CSV; stdout if absent.
    pub output: Option<PathBuf>,
    /// The JSON report.
    pub report: Option<PathBuf>,
}

/// What a SOURCE argument names: an interrogator, stdin or a file.
///
/// # Errors
/// An interrogator URL that does not parse.
pub fn source_spec(path: &Path) -> Result<SourceSpec, Fatal> {
    if let Some(spec) = crate::live::live_spec(Some(path))? {
        return Ok(spec);
    }
    Ok(if path.as_os_str() == "-" {
        SourceSpec::Stdin
    } else {
        SourceSpec::File(path.to_owned())
    })
}

/// Capture from `spec` for `columns` (in that order).
fn capture(
    sensor: &Sensor,
    columns: &[String],
    spec: &SourceSpec,
    settings: &Settings,
    limits: Limits,
) -> Result<(String, Result<reference::Reference, Box<Refused>>), Fatal> {
    let mut source = Source::open(spec, columns, sensor.acquisition(), limits).map_err(Fatal)?;
    if spec.is_live() {
        // Ctrl-C ends the capture (then refused as too short, nothing written).
        source.stop_on(crate::live::interrupt_flag());
    }
    let name = source.name().to_owned();
    let outcome = reference::capture(&mut source, columns, settings, |e| diag!("{name}: {e}"));
    Ok((name, outcome))
}

/// The spread per grating on stderr.
fn render(name: &str, spread: &Spread, noise_pm: f64) {
    let mut text = format!(
        "{name}: {} frame{}",
        spread.frames,
        if spread.frames == 1 { "" } else { "s" }
    );
    if spread.rejected > 0 {
        let _ = write!(text, ", {} rejected", spread.rejected);
    }
    if spread.lost_frames > 0 {
        let _ = write!(text, ", {} lost on the way", spread.lost_frames);
    }
    if spread.ghost_peaks > 0 {
        let _ = write!(text, ", {} ghost peaks", spread.ghost_peaks);
    }
    let _ = write!(
        text,
        "; mean and spread (standard deviation) per grating, at most {} pm admitted ({} × the noise σ {noise_pm} pm):",
        spread.max_std_pm,
        reference::SPREAD_FACTOR
    );
    let width = spread.columns.iter().map(String::len).max().unwrap_or(0);
    for ((c, m), s) in spread
        .columns
        .iter()
        .zip(&spread.mean_nm)
        .zip(&spread.std_pm)
    {
        let _ = write!(text, "\n  {c:<width$}  {m:.6} nm  σ {s:.3} pm");
    }
    diag!("{text}");
}

#[derive(Serialize)]
struct GratingOut<'a> {
    column: &'a str,
    mean_nm: f64,
    std_pm: f64,
}

#[derive(Serialize)]
struct ReportOut<'a> {
    source: &'a str,
    accepted: bool,
    refusal: Option<String>,
    frames: u64,
    rejected: u64,
    lost_frames: u64,
    ghost_peaks: u64,
    noise_pm: f64,
    max_std_pm: f64,
    gratings: Vec<GratingOut<'a>>,
}

/// The reference CSV: the columns, then one row of means (shortest round-trip decimals,
/// so reading it back gives the same numbers).
fn reference_csv(spread: &Spread) -> String {
    let mut text = spread.columns.join(",");
    text.push('\n');
    let row: Vec<String> = spread.mean_nm.iter().map(f64::to_string).collect();
    text.push_str(&row.join(","));
    text.push('\n');
    text
}

/// `bragg reference`.
///
/// # Errors
/// An unusable sensor or source, a refused capture, an output that is an input, a failed
/// write.
pub fn run(request: &Request) -> Result<u8, Failure> {
    let spec = source_spec(&request.source)?;
    let mut inputs = bragg_io::Inputs::new();
    inputs.add("the sensor", &request.sensor);
    match &spec {
        SourceSpec::File(path) => {
            inputs.add("the frames", path);
        }
        SourceSpec::Stdin => {
            inputs.add_stdin();
        }
        _ => {}
    }
    let mut outputs: Vec<(&str, &Path)> = Vec::new();
    match &request.output {
        Some(path) => {
            inputs.check_output("the output", path)?;
            outputs.push(("the output", path));
        }
        None => inputs.check_stdout()?,
    }
    if let Some(path) = &request.report {
        inputs.check_output("the report", path)?;
        outputs.push(("the report", path));
    }
    bragg_io::distinct_outputs(&outputs)?;
    let sensor = crate::load_sensor(&request.sensor, None)?;
    let columns = bragg_compile::compile(&sensor).columns().to_vec();
    let frames = reference::frames_to_capture(&spec, request.frames);
    let settings = Settings {
        frames,
        noise_pm: request.noise_pm,
    };
    let limits = Limits {
        frames,
        duration: crate::live::seconds("--duration-s", request.duration_s)?,
        timeout: crate::live::seconds("--timeout-s", request.timeout_s)?,
    };
    let (name, outcome) = capture(&sensor, &columns, &spec, &settings, limits)?;
    let (spread, refusal) = match &outcome {
        Ok(r) => (r.spread(), None),
        Err(refused) => (&refused.spread, Some(refused.reason.to_string())),
    };
    render(&name, spread, request.noise_pm);
    if let Some(path) = &request.report {
        let out = ReportOut {
            source: &name,
            accepted: refusal.is_none(),
            refusal: refusal.clone(),
            frames: spread.frames,
            rejected: spread.rejected,
            lost_frames: spread.lost_frames,
            ghost_peaks: spread.ghost_peaks,
            noise_pm: request.noise_pm,
            max_std_pm: spread.max_std_pm,
            gratings: spread
                .columns
                .iter()
                .zip(&spread.mean_nm)
                .zip(&spread.std_pm)
                .map(|((c, &mean_nm), &std_pm)| GratingOut {
                    column: c,
                    mean_nm,
                    std_pm,
                })
                .collect(),
        };
        let mut text = serde_json::to_string_pretty(&out).map_err(|e| Fatal(e.to_string()))?;
        text.push('\n');
        crate::write_output(path, text.as_bytes())?;
    }
    if let Some(message) = refusal {
        return Err(Fatal(format!("{name}: no reference written: {message}")).into());
    }
    let text = reference_csv(spread);
    match &request.output {
        Some(path) => {
            crate::write_output(path, text.as_bytes())?;
            diag!("wrote {}", path.display());
        }
        None => crate::print_product(text.as_bytes())?,
    }
    Ok(crate::EXIT_OK)
}

/// `--reference ARG` of `reconstruct`, `evaluate` and `calibrate`, by
/// [`reference::obtain`]'s rule (the mean of a file's rows, or a capture from an
/// interrogator), rendered: a capture's summary, or its refusal, on stderr.
///
/// # Errors
/// An unreadable file, an unusable source, a refused capture.
pub fn wavelengths(arg: &Path, sensor: &Sensor, columns: &[String]) -> Result<Vec<f64>, Fatal> {
    let spec = source_spec(arg)?;
    let name = spec.to_string();
    let stop = spec.is_live().then(crate::live::interrupt_flag);
    match reference::obtain(&spec, sensor.acquisition(), columns, stop, |e| {
        diag!("{name}: {e}")
    }) {
        Ok(reference::Obtained::Mean(mean)) => Ok(mean),
        Ok(reference::Obtained::Captured(r)) => {
            diag!(
                "--reference {name}: the mean of {} frames (largest spread {:.3} pm)",
                r.spread().frames,
                r.spread().largest().map_or(0.0, |(_, s)| s)
            );
            Ok(r.mean_nm().to_vec())
        }
        Err(reference::Unusable::Source(message)) => Err(Fatal(message)),
        Err(reference::Unusable::Refused(refused)) => {
            render(&name, &refused.spread, reference::DEFAULT_NOISE_PM);
            Err(Fatal(format!(
                "--reference {name}: no reference: {}",
                refused.reason
            )))
        }
    }
}

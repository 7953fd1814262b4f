//! `bragg reconstruct`: stream frames of wavelengths through a compiled sensor.
//!
//! Input is CSV with a header row: one column per grating named `<fiber id>.<node id>`
//! (nm), and optionally `frame` (the frame's id) and `time_s`, passed through. Output is
//! JSON Lines (one object per frame) or a long CSV table. Memory is constant whatever
//! the input length; each frame is written as soon as it is reconstructed (and flushed
//! when reading stdin, so `interrogator | bragg reconstruct sensor.yaml -` works live).
//! A bad row becomes an error record on the output and a line on stderr; the stream goes
//! on.
//!
//! With `--uncertainty` each frame also gets its linearised spread under independent
//! wavelength noise σ ([`Engine::uncertainty`]): JSON `tip_std_mm` (√trace of the tip
//! covariance) and `point_std_mm` (the same per centreline point), CSV a last column
//! `std_mm` (per point), all in mm.

use std::fs::File;
use std::io::{self, BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use bragg_compile::{Geometry, Plan};
use bragg_engine::{Engine, Frame, FrameError, Spread};
use bragg_io::{AtomicFile, FrameReader, RowError, Stamp, TimeS, excerpt, number};
use serde::Serialize;

use crate::{Failure, diag};

pub use bragg_io::FrameId;

/// Exit status: some frames were rejected (the good ones were written).
pub const EXIT_SOME_REJECTED: u8 = 3;

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    /// One JSON object per frame.
    Jsonl,
    /// A long table `frame,s_mm,x_mm,y_mm[,z_mm]`.
    Csv,
}

/// What `bragg reconstruct` was asked to do.
pub struct Request {
    /// The sensor description.
    pub sensor: PathBuf,
    /// Frames file; `None` or `-` for stdin.
    pub frames: Option<PathBuf>,
    /// Reference wavelengths file (mean of its rows).
    pub reference: Option<PathBuf>,
    /// Output format.
    pub format: OutputFormat,
    /// Override of the output sample count.
    pub samples: Option<usize>,
    /// Output file; stdout if absent.
    pub output: Option<PathBuf>,
    /// Add the linearised spread for this wavelength noise σ, pm.
    pub uncertainty_pm: Option<f64>,
    /// Live OpenIGTLink output (`--igtl`, `--igtl-listen`).
    pub igtl: Option<bragg_igtl::Config>,
    /// Interrogator sources: limits and the raw record.
    pub live: crate::live::LiveOptions,
}

/// A failure that stops the command before or outside frame processing.
#[derive(Debug)]
pub struct Fatal(pub String);

/// Run the command; returns the exit status.
pub fn run(request: &Request) -> Result<u8, Failure> {
    if let Some(spec) = crate::live::live_spec(request.frames.as_deref())? {
        return crate::live::reconstruct(request, &spec);
    }
    if request.live.record.is_some() {
        return Err(Fatal(
            "--record needs an interrogator source (sm130:// or hyperion://)".to_owned(),
        )
        .into());
    }
    let from_stdin = request.frames.as_ref().is_none_or(|p| p.as_os_str() == "-");
    let frames_path = request
        .frames
        .as_ref()
        .map_or(Path::new("-"), PathBuf::as_path);
    // An output that is one of the inputs is refused before anything is read or written.
    let mut inputs = bragg_io::Inputs::new();
    inputs.add("the sensor", &request.sensor);
    if let Some(path) = &request.reference {
        inputs.add("the reference", path);
    }
    if from_stdin {
        inputs.add_stdin();
    } else {
        inputs.add("the frames", frames_path);
    }
    match &request.output {
        Some(path) => inputs.check_output("the output", path)?,
        None => inputs.check_stdout()?,
    }
    let sensor = crate::load_sensor(&request.sensor, request.samples)?;
    let mut engine = Engine::new(bragg_compile::compile(&sensor));
    set_reference(&mut engine, request.reference.as_deref(), &sensor)?;
    let reader: Box<dyn Read> = if from_stdin {
        Box::new(io::stdin().lock())
    } else {
        Box::new(
            File::open(frames_path)
                .map_err(|e| Fatal(format!("cannot read {}: {e}", frames_path.display())))?,
        )
    };
    let source = if from_stdin {
        "<stdin>".to_owned()
    } else {
        frames_path.display().to_string()
    };
    let reader = BufReader::new(reader);
    // Started once the inputs are known to be usable, so a listener is never opened for
    // a run that cannot happen.
    let mut live = match &request.igtl {
        Some(config) => Some(crate::igtl::start(config.clone()).map_err(Fatal)?),
        None => None,
    };
    let output = Output {
        format: request.format,
        flush_each: from_stdin,
        uncertainty_pm: request.uncertainty_pm,
    };
    let status = match &request.output {
        None => stream(
            &mut engine,
            reader,
            &mut BufWriter::new(io::stdout().lock()),
            &output,
            &source,
            "standard output",
            live.as_mut(),
        ),
        Some(path) => {
            // Written under a temporary name, renamed into place when complete: an
            // unusable input or an interrupted run leaves the final name untouched.
            let mut file = AtomicFile::create(path)
                .map_err(|e| Fatal(format!("cannot write {}: {e}", path.display())))?;
            let what = path.display().to_string();
            let status = stream(
                &mut engine,
                reader,
                &mut file,
                &output,
                &source,
                &what,
                live.as_mut(),
            )?;
            file.commit().map_err(Failure::write(&what))?;
            Ok(status)
        }
    };
    if let (Some(live), Some(config)) = (live, &request.igtl) {
        crate::igtl::summary(&live.finish(), config.rate.hz());
    }
    status
}

/// `--reference`: a reference file's mean or a capture from an interrogator
/// ([`crate::reference::wavelengths`]) replaces the description's λ₀.
pub(crate) fn set_reference(
    engine: &mut Engine,
    reference: Option<&Path>,
    sensor: &bragg_model::Sensor,
) -> Result<(), Fatal> {
    let Some(path) = reference else {
        return Ok(());
    };
    let reference = crate::reference::wavelengths(path, sensor, engine.plan().columns())?;
    engine.set_reference(&reference).map_err(|e| {
        let message = match e {
            // Name the column, as frame errors do (the engine only knows its index).
            FrameError::BadReference { column, value_nm } => format!(
                "column `{}`: the mean reference wavelength {} nm is not a finite positive number",
                engine
                    .plan()
                    .columns()
                    .get(column)
                    .map_or("?", String::as_str),
                number(value_nm)
            ),
            other => other.to_string(),
        };
        Fatal(format!("{}: {message}", path.display()))
    })?;
    Ok(())
}

/// How frames are written.
#[derive(Debug, Clone, Copy)]
pub struct Output {
    /// The format.
    pub format: OutputFormat,
    /// Flush after every frame (a live stream).
    pub flush_each: bool,
    /// Add each frame's spread for this noise σ, pm.
    pub uncertainty_pm: Option<f64>,
}

/// Stream frames from `reader` (named `source` in messages) to `writer` (named `what`),
/// offering each good frame's shape to `live` (which never waits on the network).
/// Returns the exit status.
///
/// # Errors
/// An unusable header (nothing written), or a failed write of the output.
pub fn stream(
    engine: &mut Engine,
    reader: impl BufRead,
    writer: &mut impl Write,
    output: &Output,
    source: &str,
    what: &str,
    mut live: Option<&mut bragg_igtl::Publisher>,
) -> Result<u8, Failure> {
    let Output {
        format,
        flush_each,
        uncertainty_pm,
    } = *output;
    // One copy of the plan for formatting, so frames can borrow the engine.
    let plan = engine.plan().clone();
    let plan = &plan;
    let mut frames =
        FrameReader::new(reader, plan.columns()).map_err(|e| Fatal(format!("{source}: {e}")))?;
    let mut wavelengths = vec![0.0; plan.columns().len()];
    let mut buffer = Vec::with_capacity(64 * 1024);
    let mut rejected = 0usize;
    let mut count = 0usize;
    let write_err = Failure::write(what);
    if format == OutputFormat::Csv {
        let header: &[u8] = match plan.geometry() {
            Geometry::Planar => b"frame,s_mm,x_mm,y_mm",
            Geometry::Spatial { .. } => b"frame,s_mm,x_mm,y_mm,z_mm",
        };
        let std_column: &[u8] = if uncertainty_pm.is_some() {
            b",std_mm\n"
        } else {
            b"\n"
        };
        writer.write_all(header).map_err(&write_err)?;
        writer.write_all(std_column).map_err(&write_err)?;
    }
    while let Some(row) = frames.next_row(&mut wavelengths) {
        count += 1;
        let outcome = row.outcome.and_then(|()| {
            match uncertainty_pm {
                None => engine.reconstruct(&wavelengths).map(|_| None),
                // Reconstructs the frame too (engine.frame() below).
                Some(sigma) => engine.uncertainty(&wavelengths, sigma).map(Some),
            }
            .map_err(|e| frame_error(&e, plan))
        });
        buffer.clear();
        match outcome {
            Ok(spread) => {
                let frame = engine.frame();
                if let Some(live) = live.as_deref_mut() {
                    live.publish(&frame.centerline, frame.tip, frame.tip_rotation);
                }
                let spread = spread.as_ref();
                match format {
                    OutputFormat::Jsonl => {
                        write_json(
                            &mut buffer,
                            plan,
                            frame,
                            &row.id,
                            row.time.as_ref(),
                            row.stamp.as_ref(),
                            spread,
                        );
                    }
                    OutputFormat::Csv => write_csv(&mut buffer, plan, frame, &row.id, spread),
                }
                writer.write_all(&buffer).map_err(&write_err)?;
            }
            Err(message) => {
                rejected += 1;
                report(writer, &mut buffer, format, &row.id, row.line, &message)
                    .map_err(&write_err)?;
            }
        }
        if flush_each {
            writer.flush().map_err(&write_err)?;
        }
    }
    writer.flush().map_err(&write_err)?;
    if rejected > 0 {
        diag!("{source}: {rejected} of {count} frames rejected");
        Ok(EXIT_SOME_REJECTED)
    } else {
        Ok(crate::EXIT_OK)
    }
}

/// A rejected frame's reason in words, naming its column or node (the library's words,
/// shared by `reconstruct`, `evaluate`, `view` and the Python package).
pub(crate) use bragg_eval::describe_frame_error;

pub(crate) fn frame_error(e: &FrameError, plan: &Plan) -> RowError {
    RowError(describe_frame_error(e, plan))
}

#[derive(Serialize)]
struct ErrorRecord<'a> {
    frame: &'a FrameId,
    row: u64,
    error: &'a str,
}

pub(crate) fn report(
    writer: &mut impl Write,
    buffer: &mut Vec<u8>,
    format: OutputFormat,
    id: &FrameId,
    line: u64,
    message: &RowError,
) -> io::Result<()> {
    // One line per bad row on stderr, even when a value holds control characters; a
    // failed write of it is ignored (the stream goes on).
    let text = match id {
        FrameId::None => format!("line {line}: {}", message.0),
        id => format!(
            "line {line} (frame {}): {}",
            excerpt(id.to_string().as_bytes()),
            message.0
        ),
    };
    let mut escaped = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() {
            escaped.extend(c.escape_default());
        } else {
            escaped.push(c);
        }
    }
    diag!("{escaped}");
    if format == OutputFormat::Jsonl {
        buffer.clear();
        let record = ErrorRecord {
            frame: id,
            row: line,
            error: &message.0,
        };
        serde_json::to_writer(&mut *buffer, &record).map_err(io::Error::other)?;
        buffer.push(b'\n');
        writer.write_all(buffer)?;
    }
    Ok(())
}

#[derive(Serialize)]
struct NodeOut<'a> {
    id: &'a str,
    curvature_per_mm: f64,
    direction_deg: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    signed_curvature_per_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    curvature_vector_per_mm: Option<[f64; 2]>,
    cdm_arc_mm: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    cdm_curvature_per_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    cdm_curvature_vector_per_mm: Option<[f64; 2]>,
    raw_curvature_per_mm: f64,
    raw_direction_deg: f64,
    out_of_plane_per_mm: f64,
    temperature_term: f64,
    /// False when a sliding mount pulled the node onto the straight shaft.
    in_segment: bool,
}

#[derive(Serialize)]
struct Diagnostics<'a> {
    max_strain: f64,
    max_strain_column: &'a str,
    strain_limit: f64,
    strain_exceeded: bool,
    /// The largest sensor curvature on the whole profile, extrapolated parts included.
    profile_max_curvature_per_mm: f64,
    /// Does the profile somewhere exceed the strain limit (part of `strain_exceeded`)?
    profile_strain_exceeded: bool,
    /// Manipulator arc between its base and the most proximal node, mm.
    extrapolated_proximal_mm: f64,
    /// Manipulator arc between the most distal node and its tip, mm.
    extrapolated_distal_mm: f64,
    max_out_of_plane_per_mm: f64,
    /// ΔT per node in K (null without a temperature column or with K_T = 0).
    temperature_k: Vec<Option<f64>>,
}

/// An interrogator's own fields of a frame, in the output.
#[derive(Serialize)]
struct StampOut<'a> {
    timestamp_s: &'a TimeS,
    serial: &'a str,
    counter: u64,
}

#[derive(Serialize)]
struct FrameOut<'a> {
    frame: &'a FrameId,
    #[serde(skip_serializing_if = "Option::is_none")]
    time_s: Option<&'a TimeS>,
    /// The interrogator's timestamp, serial number and acquisition counter.
    #[serde(skip_serializing_if = "Option::is_none")]
    interrogator: Option<StampOut<'a>>,
    nodes: Vec<NodeOut<'a>>,
    tip_mm: Point,
    tip_angle_deg: f64,
    /// Spatial: the tip frame (rows; columns are the images of x, y = the tip tangent,
    /// and z), rotation-minimising along the centreline.
    #[serde(skip_serializing_if = "Option::is_none")]
    tip_rotation: Option<[[f64; 3]; 3]>,
    centerline_mm: Vec<Point>,
    /// `--uncertainty`: √trace of the tip covariance, mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    tip_std_mm: Option<f64>,
    /// `--uncertainty`: √trace of each centreline point's covariance, mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    point_std_mm: Option<&'a [f64]>,
    diagnostics: Diagnostics<'a>,
    /// `interpolation: mechanics`: the fit's outcome and the fitted loads.
    #[serde(skip_serializing_if = "Option::is_none")]
    mechanics: Option<MechanicsOut<'a>>,
}

/// The mechanics fit of a frame.
#[derive(Serialize)]
struct MechanicsOut<'a> {
    /// `fitted`, or why the profile fell back to not-a-knot.
    status: String,
    iterations: usize,
    /// Σ ((κ_model − κ_j)/σ_j)² over the nodes on the segment.
    chi_squared: f64,
    /// Null where the fit fell back.
    cable_moment_nmm: Option<f64>,
    cable_tension_n: Option<f64>,
    loads: Vec<LoadOut<'a>>,
}

/// One fitted load: a lateral force at an arc (N), or a uniform load over a span (N/mm).
#[derive(Serialize)]
struct LoadOut<'a> {
    kind: &'a str,
    from_mm: f64,
    to_mm: f64,
    value: Option<f64>,
}

fn mechanics_out<'a>(plan: &'a Plan, frame: &'a Frame) -> Option<MechanicsOut<'a>> {
    let m = plan.mechanics()?;
    let fit = &frame.mechanics;
    let finite = |v: f64| v.is_finite().then_some(v);
    Some(MechanicsOut {
        status: fit.status.to_string(),
        iterations: fit.iterations,
        chi_squared: fit.chi_squared,
        cable_moment_nmm: finite(fit.cable_moment_nmm),
        cable_tension_n: finite(fit.cable_tension_n),
        loads: m
            .loads
            .iter()
            .zip(&fit.loads)
            .map(|(basis, &value)| {
                let (kind, from_mm, to_mm) = bragg_engine::mechanics::describe_load(basis);
                LoadOut {
                    kind,
                    from_mm,
                    to_mm,
                    value: finite(value),
                }
            })
            .collect(),
    })
}

/// A 2- or 3-vector, serialised as a JSON array.
#[derive(Clone, Copy)]
struct Point([f64; 3], bool);

impl Serialize for Point {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.1 {
            self.0.serialize(s)
        } else {
            [self.0[0], self.0[1]].serialize(s)
        }
    }
}

/// Degrees from radians; a negative zero prints as 0.
fn degrees(rad: f64) -> f64 {
    rad.to_degrees() + 0.0
}

pub(crate) fn write_json(
    buffer: &mut Vec<u8>,
    plan: &Plan,
    frame: &Frame,
    id: &FrameId,
    time: Option<&TimeS>,
    stamp: Option<&Stamp>,
    spread: Option<&Spread>,
) {
    let spatial = matches!(plan.geometry(), Geometry::Spatial { .. });
    let nodes = plan
        .nodes()
        .iter()
        .zip(&frame.nodes)
        .map(|(p, n)| NodeOut {
            id: p.id(),
            curvature_per_mm: n.curvature_per_mm + 0.0,
            direction_deg: degrees(n.direction_rad),
            signed_curvature_per_mm: (!spatial).then_some(n.curvature_vector[0] + 0.0),
            curvature_vector_per_mm: spatial.then_some(n.curvature_vector),
            cdm_arc_mm: n.cdm_arc_mm,
            cdm_curvature_per_mm: (!spatial).then_some(n.cdm_curvature_vector[0]),
            cdm_curvature_vector_per_mm: spatial.then_some(n.cdm_curvature_vector),
            raw_curvature_per_mm: n.raw_curvature_per_mm,
            raw_direction_deg: degrees(n.raw_direction_rad),
            out_of_plane_per_mm: n.curvature_vector[1] + 0.0,
            temperature_term: n.temperature_term + 0.0,
            in_segment: n.in_segment,
        })
        .collect();
    let kt = plan.temperature_coefficient_per_k();
    let out = FrameOut {
        frame: id,
        time_s: time,
        interrogator: stamp.map(|s| StampOut {
            timestamp_s: &s.timestamp_s,
            serial: &s.serial,
            counter: s.counter,
        }),
        nodes,
        tip_mm: Point(frame.tip, spatial),
        tip_angle_deg: frame.tip_angle_rad.to_degrees(),
        tip_rotation: spatial.then_some(frame.tip_rotation),
        centerline_mm: frame
            .centerline
            .iter()
            .map(|&p| Point(p, spatial))
            .collect(),
        tip_std_mm: spread.map(|s| s.tip_std_mm),
        point_std_mm: spread.map(|s| s.point_std_mm.as_slice()),
        diagnostics: Diagnostics {
            max_strain: frame.diagnostics.max_strain,
            max_strain_column: plan
                .columns()
                .get(frame.diagnostics.max_strain_column)
                .map_or("", String::as_str),
            strain_limit: frame.diagnostics.strain_limit,
            strain_exceeded: frame.diagnostics.strain_exceeded(),
            profile_max_curvature_per_mm: frame.diagnostics.profile_max_curvature_per_mm,
            profile_strain_exceeded: frame.diagnostics.profile_strain_exceeded(),
            extrapolated_proximal_mm: frame.diagnostics.extrapolated_proximal_mm,
            extrapolated_distal_mm: frame.diagnostics.extrapolated_distal_mm,
            max_out_of_plane_per_mm: frame.diagnostics.max_out_of_plane_per_mm,
            temperature_k: frame
                .nodes
                .iter()
                .map(|n| (plan.temperature() && kt != 0.0).then(|| n.temperature_term / kt))
                .collect(),
        },
        mechanics: mechanics_out(plan, frame),
    };
    // Serialising plain numbers and strings into a Vec cannot fail.
    let _ = serde_json::to_writer(&mut *buffer, &out);
    buffer.push(b'\n');
}

/// One CSV row per output sample, through `csv::Writer` (it quotes the frame id when
/// the id needs it; numbers never do).
pub(crate) fn write_csv(
    buffer: &mut Vec<u8>,
    plan: &Plan,
    frame: &Frame,
    id: &FrameId,
    spread: Option<&Spread>,
) {
    let h = plan.step_mm();
    let spatial = matches!(plan.geometry(), Geometry::Spatial { .. });
    let id = id.to_string();
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(&mut *buffer);
    let mut fields: Vec<String> = Vec::with_capacity(6);
    for (i, p) in frame.centerline.iter().enumerate() {
        let s = if i + 1 == frame.centerline.len() {
            plan.length_mm()
        } else {
            i as f64 * h
        };
        fields.clear();
        fields.push(s.to_string());
        fields.push(p[0].to_string());
        fields.push(p[1].to_string());
        if spatial {
            fields.push(p[2].to_string());
        }
        if let Some(std) = spread.and_then(|sp| sp.point_std_mm.get(i)) {
            fields.push(std.to_string());
        }
        // Writing into a Vec cannot fail.
        let _ = w.write_field(&id);
        let _ = w.write_record(&fields);
    }
    let _ = w.flush();
}

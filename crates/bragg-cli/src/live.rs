//! Interrogator sources for `bragg reconstruct`, the raw record, and `bragg serve`: the
//! CLI side only (arguments, files, rendering); sources, assignment, codecs and servers
//! are `bragg-acq` and `bragg-wire`.

use std::io::{self, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use bragg_acq::server::{self, Peaks, ServeOptions};
use bragg_acq::{Item, Limits, Source, SourceSpec};
use bragg_engine::Engine;
use bragg_io::{AtomicFile, FrameReader};

use crate::reconstruct::{self, Fatal, OutputFormat, Request};
use crate::{Failure, diag};

/// Options that only an interrogator source takes.
#[derive(Debug, Clone, Default)]
pub struct LiveOptions {
    /// Stop after this many frames.
    pub frames: Option<u64>,
    /// Stop after this long, s.
    pub duration_s: Option<f64>,
    /// No frame for this long is a timeout, s.
    pub timeout_s: Option<f64>,
    /// Write the raw frames here.
    pub record: Option<PathBuf>,
}

/// The interrogator a SOURCE argument names, if it names one.
///
/// # Errors
/// A URL that does not parse.
pub fn live_spec(source: Option<&Path>) -> Result<Option<SourceSpec>, Fatal> {
    let Some(text) = source.and_then(Path::to_str) else {
        return Ok(None);
    };
    if !text.contains("://") {
        return Ok(None);
    }
    let spec = SourceSpec::parse(text).map_err(Fatal)?;
    Ok(spec.is_live().then_some(spec))
}

pub(crate) fn seconds(what: &str, s: Option<f64>) -> Result<Option<Duration>, Fatal> {
    s.map(|s| {
        Duration::try_from_secs_f64(s)
            .ok()
            .filter(|d| !d.is_zero())
            .ok_or_else(|| Fatal(format!("{what} {s}: not a positive number of seconds")))
    })
    .transpose()
}

/// `bragg reconstruct SENSOR URL`.
///
/// # Errors
/// An unusable sensor or source, an output that is an input, a failed write.
pub fn reconstruct(request: &Request, spec: &SourceSpec) -> Result<u8, Failure> {
    let mut inputs = bragg_io::Inputs::new();
    inputs.add("the sensor", &request.sensor);
    if let Some(path) = &request.reference {
        inputs.add("the reference", path);
    }
    let mut outputs: Vec<(&str, &Path)> = Vec::new();
    match &request.output {
        Some(path) => {
            inputs.check_output("the output", path)?;
            outputs.push(("the output", path));
        }
        None => inputs.check_stdout()?,
    }
    if let Some(path) = &request.live.record {
        inputs.check_output("the record", path)?;
        outputs.push(("the record", path));
    }
    bragg_io::distinct_outputs(&outputs)?;
    let sensor = crate::load_sensor(&request.sensor, request.samples)?;
    let plan = bragg_compile::compile(&sensor);
    let map = sensor.acquisition();
    let limits = Limits {
        frames: request.live.frames,
        duration: seconds("--duration-s", request.live.duration_s)?,
        timeout: seconds("--timeout-s", request.live.timeout_s)?,
    };
    let mut engine = Engine::new(plan);
    reconstruct::set_reference(&mut engine, request.reference.as_deref(), &sensor)?;
    let mut source = Source::open(spec, engine.plan().columns(), map, limits).map_err(Fatal)?;
    source.stop_on(interrupt_flag());
    // Started once the inputs are known to be usable, as for a file.
    let mut igtl = match &request.igtl {
        Some(config) => Some(crate::igtl::start(config.clone()).map_err(Fatal)?),
        None => None,
    };
    let mut record = match &request.live.record {
        Some(path) => Some((
            AtomicFile::create(path)
                .map_err(|e| Fatal(format!("cannot write {}: {e}", path.display())))?,
            path.display().to_string(),
        )),
        None => None,
    };
    if let Some((file, what)) = &mut record {
        let header = bragg_io::record_header(engine.plan().columns());
        file.write_all(header.as_bytes())
            .map_err(Failure::write(&*what))?;
    }
    let status = match &request.output {
        None => run_live(
            &mut engine,
            &mut source,
            &mut BufWriter::new(io::stdout().lock()),
            "standard output",
            request,
            record.as_mut(),
            igtl.as_mut(),
        )?,
        Some(path) => {
            let mut file = AtomicFile::create(path)
                .map_err(|e| Fatal(format!("cannot write {}: {e}", path.display())))?;
            let what = path.display().to_string();
            let status = run_live(
                &mut engine,
                &mut source,
                &mut file,
                &what,
                request,
                record.as_mut(),
                igtl.as_mut(),
            )?;
            file.commit().map_err(Failure::write(&what))?;
            status
        }
    };
    if let Some((file, what)) = record {
        file.commit().map_err(Failure::write(&what))?;
    }
    if let (Some(live), Some(config)) = (igtl, &request.igtl) {
        crate::igtl::summary(&live.finish(), config.rate.hz());
    }
    Ok(status)
}

/// Set by the first Ctrl-C (SIGINT) once a live session has installed the handler: the
/// session ends as `--frames` would end it, its outputs complete. A second Ctrl-C exits
/// at once with status 130 (what a shell reports for SIGINT), outputs incomplete. If the
/// handler cannot be installed, Ctrl-C keeps its default (the process ends; files under
/// construction are left under their temporary names, never half-written final ones).
pub fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let seen = Arc::clone(&flag);
        if let Err(e) = ctrlc::set_handler(move || {
            if seen.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        }) {
            diag!("warning: cannot handle Ctrl-C ({e}); it will end the session abruptly");
        }
        flag
    })
    .clone()
}

fn run_live(
    engine: &mut Engine,
    source: &mut Source,
    writer: &mut impl Write,
    what: &str,
    request: &Request,
    mut record: Option<&mut (AtomicFile, String)>,
    mut igtl: Option<&mut bragg_igtl::Publisher>,
) -> Result<u8, Failure> {
    let plan = engine.plan().clone();
    let write_err = Failure::write(what);
    let mut buffer = Vec::with_capacity(64 * 1024);
    let mut line = String::with_capacity(256);
    let (mut count, mut rejected, mut ghosts, mut ghost_frames) = (0u64, 0u64, 0u64, 0u64);
    let name = source.name().to_owned();
    if request.format == OutputFormat::Csv {
        writer
            .write_all(match plan.geometry() {
                bragg_compile::Geometry::Planar => b"frame,s_mm,x_mm,y_mm".as_slice(),
                bragg_compile::Geometry::Spatial { .. } => b"frame,s_mm,x_mm,y_mm,z_mm",
            })
            .and_then(|()| {
                writer.write_all(if request.uncertainty_pm.is_some() {
                    b",std_mm\n".as_slice()
                } else {
                    b"\n"
                })
            })
            .map_err(&write_err)?;
    }
    while let Some(item) = source.next_item() {
        let (id, time, stamp, values, rejection) = match item {
            Item::Event(e) => {
                diag!("{name}: {e}");
                continue;
            }
            Item::Frame(f) => {
                count += 1;
                if f.ghost_peaks > 0 {
                    ghosts += f.ghost_peaks as u64;
                    ghost_frames += 1;
                }
                (f.id, f.time, f.stamp, Some(f.wavelengths_nm), None)
            }
            Item::Rejected(r) => {
                count += 1;
                (r.id, r.time, r.stamp, None, Some((r.line, r.message)))
            }
        };
        if let Some((file, rwhat)) = record.as_deref_mut() {
            line.clear();
            bragg_io::record_row(
                &mut line,
                &id,
                time.as_ref(),
                stamp.as_ref(),
                values.as_deref(),
                plan.columns().len(),
            );
            file.write_all(line.as_bytes())
                .map_err(Failure::write(&*rwhat))?;
        }
        buffer.clear();
        let outcome = match (values, rejection) {
            (Some(v), _) => match request.uncertainty_pm {
                None => engine.reconstruct(&v).map(|_| None),
                // Reconstructs the frame too (engine.frame() below).
                Some(sigma) => engine.uncertainty(&v, sigma).map(Some),
            }
            .map_err(|e| (0, reconstruct::frame_error(&e, &plan))),
            (None, Some((line, message))) => Err((line, bragg_io::RowError(message))),
            (None, None) => continue,
        };
        match outcome {
            Ok(spread) => {
                let spread = spread.as_ref();
                if let Some(live) = igtl.as_deref_mut() {
                    let frame = engine.frame();
                    live.publish(&frame.centerline, frame.tip, frame.tip_rotation);
                }
                match request.format {
                    OutputFormat::Jsonl => reconstruct::write_json(
                        &mut buffer,
                        &plan,
                        engine.frame(),
                        &id,
                        time.as_ref(),
                        stamp.as_ref(),
                        spread,
                    ),
                    OutputFormat::Csv => {
                        reconstruct::write_csv(&mut buffer, &plan, engine.frame(), &id, spread)
                    }
                }
                writer.write_all(&buffer).map_err(&write_err)?;
            }
            Err((_, message)) => {
                rejected += 1;
                // The frame's line in the record (after its header), so that a replay's
                // error records carry the same row.
                let line_no = count + 1;
                reconstruct::report(writer, &mut buffer, request.format, &id, line_no, &message)
                    .map_err(&write_err)?;
            }
        }
        writer.flush().map_err(&write_err)?;
    }
    writer.flush().map_err(&write_err)?;
    if source.stopped() {
        diag!("{name}: interrupted (Ctrl-C) after {count} frames; the outputs are complete");
    }
    if ghosts > 0 {
        diag!(
            "{name}: {ghosts} ghost peak(s) outside every window in {ghost_frames} of {count} frames"
        );
    }
    if rejected > 0 {
        diag!("{name}: {rejected} of {count} frames rejected");
        Ok(reconstruct::EXIT_SOME_REJECTED)
    } else {
        Ok(crate::EXIT_OK)
    }
}

/// What `bragg serve` was asked to do.
#[derive(Debug, Clone)]
pub struct ServeRequest {
    /// Act as a Hyperion (else an sm130).
    pub hyperion: bool,
    /// The sensor description.
    pub sensor: PathBuf,
    /// The frames to serve.
    pub frames: PathBuf,
    /// Address, rate, looping, faults.
    pub options: ServeOptions,
}

/// `bragg serve`: never returns while serving.
///
/// # Errors
/// An unusable sensor or frames file, an address that cannot be bound.
pub fn serve(request: &ServeRequest) -> Result<u8, Failure> {
    let sensor = crate::load_sensor(&request.sensor, None)?;
    let plan = bragg_compile::compile(&sensor);
    let map = sensor.acquisition().ok_or_else(|| {
        Fatal(format!(
            "{}: the sensor has no `acquisition` section: it says which channel each fiber is on",
            request.sensor.display()
        ))
    })?;
    if let Some(r) = request.options.rate_hz
        && !(r > 0.0 && r.is_finite())
    {
        return Err(Fatal(format!("--rate-hz {r}: not a positive rate")).into());
    }
    if request.options.faults.granularity == 0 {
        return Err(Fatal("--granularity 0: at least 1 count per nm".to_owned()).into());
    }
    let file = std::fs::File::open(&request.frames)
        .map_err(|e| Fatal(format!("cannot read {}: {e}", request.frames.display())))?;
    let mut reader = FrameReader::new(BufReader::new(file), plan.columns())
        .map_err(|e| Fatal(format!("{}: {e}", request.frames.display())))?;
    let mut rows = Vec::new();
    let mut values = vec![0.0; plan.columns().len()];
    while let Some(row) = reader.next_row(&mut values) {
        match row.outcome {
            Ok(()) => rows.push(values.clone()),
            Err(e) => diag!(
                "{}: line {}: {e}; not served",
                request.frames.display(),
                row.line
            ),
        }
    }
    let peaks = Peaks::new(map, plan.columns(), &rows)
        .map_err(|e| Fatal(format!("{}: {e}", request.frames.display())))?;
    let running = if request.hyperion {
        server::serve_hyperion(peaks, &request.options)
    } else {
        server::serve_sm130(peaks, &request.options)
    }
    .map_err(|e| Fatal(format!("cannot listen on {}: {e}", request.options.bind)))?;
    let addrs = running.addrs();
    let line = if request.hyperion {
        format!(
            "listening on {} (commands), {} (peaks)\n",
            addrs[0], addrs[1]
        )
    } else {
        format!("listening on {}\n", addrs[0])
    };
    let mut out = io::stdout().lock();
    out.write_all(line.as_bytes())
        .and_then(|()| out.flush())
        .map_err(Failure::write("standard output"))?;
    drop(out);
    running.wait();
    Ok(crate::EXIT_OK)
}

//! # bragg-cli — the `bragg` command
//!
//! The last stage of the data flow and a thin one: it reads files, maps clap arguments
//! onto library calls, and renders results (text, JSON, rendered diagnostics). All the
//! physics lives in the library crates; nothing here computes a number the model does not.

pub mod args;
pub mod bench;
pub mod calibrate;
pub mod check;
pub mod compare;
pub mod demo;
mod demo_calibration;
pub mod evaluate;
mod figure;
pub mod igtl;
pub mod live;
pub mod reconstruct;
pub mod reference;
mod render;
pub mod report_html;
pub mod simulate;
pub mod view;

use std::io::{self, IsTerminal, Write};
use std::process::ExitCode;

use clap::Parser;

pub use args::{Cli, Command, Format};

/// Exit status: every input was valid.
pub const EXIT_OK: u8 = 0;
/// Exit status: an input was invalid or unreadable.
pub const EXIT_INVALID: u8 = 1;
/// Exit status: the command line was wrong (clap's own code for usage errors).
pub const EXIT_USAGE: u8 = 2;
/// Exit status: the product could not be completely written (disk full, I/O error).
pub const EXIT_WRITE_FAILED: u8 = 4;
/// Exit status: standard output was closed by its reader (`bragg … | head`): the run
/// ends quietly. 128 + SIGPIPE, what a shell reports for a tool stopped by a closed pipe,
/// so `set -o pipefail` scripts treat `bragg` like `cat` or `grep`.
pub const EXIT_CLOSED_PIPE: u8 = 141;

/// Write a diagnostic line on stderr. A failure to write it (stderr full or closed) is
/// ignored: it never stops the stream and never panics, unlike `eprintln!`.
#[macro_export]
macro_rules! diag {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// Why a command stopped: unusable input, or its product could not be written.
#[derive(Debug)]
pub enum Failure {
    /// Unusable input (exit 1), with its message.
    Fatal(reconstruct::Fatal),
    /// A write of the product failed: exit [`EXIT_CLOSED_PIPE`] quietly when the reader
    /// closed stdout, else [`EXIT_WRITE_FAILED`] with the message.
    Write {
        /// What was being written (`standard output`, a path).
        what: String,
        /// The error.
        error: io::Error,
    },
}

impl Failure {
    /// A failed write of `what`.
    pub fn write(what: impl std::fmt::Display) -> impl Fn(io::Error) -> Failure {
        let what = what.to_string();
        move |error| Failure::Write {
            what: what.clone(),
            error,
        }
    }
}

impl From<reconstruct::Fatal> for Failure {
    fn from(f: reconstruct::Fatal) -> Failure {
        Failure::Fatal(f)
    }
}

impl From<io::Error> for Failure {
    fn from(error: io::Error) -> Failure {
        Failure::Write {
            what: "the output".to_owned(),
            error,
        }
    }
}

impl From<bragg_io::Clash> for Failure {
    fn from(c: bragg_io::Clash) -> Failure {
        Failure::Fatal(reconstruct::Fatal(c.0))
    }
}

/// Write the product `text` on stdout and flush it.
///
/// # Errors
/// A failed or closed stdout.
pub fn print_product(text: &[u8]) -> Result<(), Failure> {
    let mut stdout = io::stdout().lock();
    stdout
        .write_all(text)
        .and_then(|()| stdout.flush())
        .map_err(Failure::write("standard output"))
}

/// Write a product file completely or not at all ([`bragg_io::AtomicFile`]): a file that
/// cannot be created is unusable output (exit 1), a write that fails once it is open is
/// exit 4.
///
/// # Errors
/// As said.
pub fn write_output(path: &std::path::Path, bytes: &[u8]) -> Result<(), Failure> {
    let mut file = bragg_io::AtomicFile::create(path)
        .map_err(|e| reconstruct::Fatal(format!("cannot write {}: {e}", path.display())))?;
    file.write_all(bytes)
        .and_then(|()| file.commit())
        .map_err(Failure::write(path.display()))
}

/// Load and validate a sensor description (with an optional sample-count override); an
/// invalid one comes back as its rendered diagnostics.
pub fn load_sensor(
    path: &std::path::Path,
    samples: Option<usize>,
) -> Result<bragg_model::Sensor, reconstruct::Fatal> {
    let checked = check::check_file(path);
    let color = std::io::stderr().is_terminal();
    match checked.result {
        Ok(validated) => {
            let mut sensor = validated.sensor;
            if let Some(n) = samples {
                let count = bragg_model::Samples::new(n)
                    .map_err(|e| reconstruct::Fatal(format!("--samples {n}: {e}")))?;
                sensor = sensor.with_samples(count);
                if let Some(warning) = bragg_eval::coarse_grid_warning(&sensor, n) {
                    diag!("warning: --samples {n}: {warning}");
                }
            }
            Ok(sensor)
        }
        Err(_) => Err(reconstruct::Fatal(checked.text(color))),
    }
}

/// Load, validate and compile a sensor description ([`load_sensor`], then compile).
pub fn load_plan(
    path: &std::path::Path,
    samples: Option<usize>,
) -> Result<bragg_compile::Plan, reconstruct::Fatal> {
    load_sensor(path, samples).map(|sensor| bragg_compile::compile(&sensor))
}

/// Parse the process arguments and run.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Err(message) = bragg_engine::Simd::from_env() {
        diag!("error: {message}");
        return ExitCode::from(EXIT_USAGE);
    }
    ExitCode::from(run(cli))
}

/// Run a parsed command; returns the exit status.
pub fn run(cli: Cli) -> u8 {
    match cli.command {
        Command::Check { files, format } => {
            let color = std::io::stdout().is_terminal();
            let run = || -> Result<u8, Failure> {
                let mut inputs = bragg_io::Inputs::new();
                for path in &files {
                    inputs.add("the description", path);
                }
                inputs.check_stdout()?;
                let mut stdout = std::io::stdout().lock();
                let mut status = EXIT_OK;
                let to_stdout = Failure::write("standard output");
                for path in &files {
                    let checked = check::check_file(path);
                    if !checked.is_valid() {
                        status = EXIT_INVALID;
                    }
                    match format {
                        Format::Text => stdout.write_all(checked.text(color).as_bytes()),
                        Format::Json => {
                            let line = serde_json::to_string(&checked.report())
                                .unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"));
                            writeln!(stdout, "{line}")
                        }
                    }
                    .and_then(|()| stdout.flush())
                    .map_err(&to_stdout)?;
                }
                Ok(status)
            };
            report(run())
        }
        Command::Compile { sensor, samples } => report((|| -> Result<u8, Failure> {
            bragg_io::Inputs::new()
                .add("the sensor", &sensor)
                .check_stdout()?;
            let plan = load_plan(&sensor, samples)?;
            print_product(plan.describe().as_bytes())?;
            Ok(EXIT_OK)
        })()),
        Command::Reconstruct {
            sensor,
            frames,
            reference,
            format,
            samples,
            output,
            uncertainty,
            noise_pm,
            igtl,
            frame_count,
            duration_s,
            timeout_s,
            record,
        } => {
            let request = reconstruct::Request {
                live: live::LiveOptions {
                    frames: frame_count,
                    duration_s,
                    timeout_s,
                    record,
                },
                sensor,
                frames,
                reference,
                format: match format {
                    args::OutputFormat::Jsonl => reconstruct::OutputFormat::Jsonl,
                    args::OutputFormat::Csv => reconstruct::OutputFormat::Csv,
                },
                samples,
                output,
                uncertainty_pm: uncertainty.then(|| noise_pm.unwrap_or(1.0)),
                igtl: igtl.config(),
            };
            report(reconstruct::run(&request))
        }
        Command::Simulate {
            sensor,
            shape,
            steps,
            noise_pm,
            temperature_k,
            grating_average,
            twist_rate_rad_per_mm,
            jig,
            grooves,
            directions,
            trials,
            alone,
            arc_length_mm,
            truth_sensor,
            seed,
            output,
            truth,
            reference_out,
        } => {
            let what = match (jig, shape) {
                (true, _) => simulate::What::Jig(bragg_eval::jig::JigSpec {
                    grooves_deg: grooves.0,
                    directions_deg: directions,
                    arc_length_mm,
                    trials,
                    noise_pm,
                    seed,
                    setup: if alone {
                        bragg_calibrate::Setup::SensorAlone
                    } else {
                        bragg_calibrate::Setup::InManipulator
                    },
                }),
                // clap requires one of the two
                (false, shape) => simulate::What::Shapes(shape.unwrap_or_default()),
            };
            let request = simulate::Request {
                sensor,
                what,
                steps,
                noise_pm,
                temperature_k,
                grating_average,
                twist_rate_rad_per_mm,
                truth_sensor,
                seed,
                output,
                truth,
                reference_out,
            };
            report(simulate::run(&request))
        }
        Command::Evaluate {
            sensor,
            frames,
            truth,
            reference,
            format,
        } => {
            let request = evaluate::Request {
                sensor,
                frames,
                truth,
                reference,
                format: match format {
                    args::ReportFormat::Md => evaluate::ReportFormat::Markdown,
                    args::ReportFormat::Json => evaluate::ReportFormat::Json,
                },
            };
            report(evaluate::run(&request))
        }
        Command::Calibrate(what) => {
            let (kind, a) = match what {
                args::CalibrateCommand::Geometry(a) => (bragg_calibrate::Kind::Geometry, a),
                args::CalibrateCommand::Matrix(a) => (bragg_calibrate::Kind::Matrix, a),
                args::CalibrateCommand::Gains(a) => (bragg_calibrate::Kind::Gains, a),
                args::CalibrateCommand::Twist(a) => (bragg_calibrate::Kind::Twist, a),
            };
            report(calibrate::run(&calibrate::Request {
                kind,
                sensor: a.sensor,
                jig: a.jig,
                reference: a.reference,
                validate: a.validate,
                output: a.output,
                allow: bragg_calibrate::Allow {
                    sign_flip: a.allow_sign_flip,
                },
            }))
        }
        Command::Compare {
            sensors,
            cases,
            steps,
            noise_pm,
            temperature_k,
            trials,
            seed,
            format,
            plot,
        } => {
            let request = compare::Request {
                sensors,
                cases,
                steps,
                noise_pm,
                temperature_k,
                trials,
                seed,
                format: match format {
                    args::CompareFormat::Md => compare::ReportFormat::Markdown,
                    args::CompareFormat::Json => compare::ReportFormat::Json,
                    args::CompareFormat::Csv => compare::ReportFormat::Csv,
                },
                plot,
            };
            report(compare::run(&request))
        }
        Command::Demo {
            noise_pm,
            trials,
            seed,
            svg,
            no_svg,
        } => {
            let request = demo::Request {
                noise_pm,
                trials,
                seed,
                svg: (!no_svg).then_some(svg),
            };
            report((|| -> Result<u8, Failure> {
                let (text, drawn) = demo::report(&request)?;
                if let Some(path) = &request.svg {
                    demo::plot(path, &drawn)?;
                }
                print_product(text.as_bytes())?;
                if let Some(path) = &request.svg {
                    diag!("wrote {}", path.display());
                }
                Ok(EXIT_OK)
            })())
        }
        Command::Reference {
            sensor,
            source,
            frame_count,
            duration_s,
            timeout_s,
            noise_pm,
            output,
            report: report_path,
        } => report(reference::run(&reference::Request {
            sensor,
            source,
            frames: frame_count,
            duration_s,
            timeout_s,
            noise_pm,
            output,
            report: report_path,
        })),
        Command::Report {
            recording,
            truth,
            output,
        } => report(report_html::run(&report_html::Request {
            recording,
            truth,
            output,
        })),
        Command::View {
            sensor,
            source,
            port,
        } => report(view::run(&view::Request {
            sensor,
            source,
            port,
        })),
        Command::Bench {
            sensor,
            frames,
            samples,
            runs,
            format,
        } => {
            let result =
                load_sensor(&sensor, samples).and_then(|model| bench::run(&model, frames, runs));
            report(result.map_err(Failure::from).and_then(|report| {
                    let text = match format {
                        args::BenchFormat::Json => serde_json::to_string(&report)
                            .unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}")),
                        args::BenchFormat::Text => format!(
                            "{}: {} frames × {} runs, {} samples: {:.3} µs per frame, {:.0} frames/s (median run, {} build)",
                            report.sensor,
                            report.frames,
                            report.runs,
                            report.samples,
                            report.us_per_frame,
                            report.frames_per_s,
                            report.simd
                        ),
                    };
                    print_product(format!("{text}\n").as_bytes())?;
                    Ok(EXIT_OK)
            }))
        }
        Command::Serve {
            protocol,
            sensor,
            frames,
            bind,
            rate_hz,
            looping,
            drop_every,
            ghost_every,
            disconnect_after,
            stall_after,
            granularity,
        } => report(live::serve(&live::ServeRequest {
            hyperion: protocol == args::ServeProtocol::Hyperion,
            sensor,
            frames,
            options: bragg_acq::server::ServeOptions {
                bind,
                rate_hz,
                looping,
                faults: bragg_acq::server::Faults {
                    drop_every,
                    ghost_every,
                    disconnect_after,
                    stall_after,
                    granularity: granularity.unwrap_or(bragg_wire::sm130::DEFAULT_GRANULARITY),
                },
            },
        })),
        Command::Schema { output } => {
            let schema = bragg_desc::schema_json();
            report((|| -> Result<u8, Failure> {
                match output {
                    None => print_product(schema.as_bytes())?,
                    Some(dir) => {
                        let path = dir.join(bragg_desc::SCHEMA_FILE_NAME);
                        // A directory or file that cannot be made is unusable (exit 1);
                        // a write that fails once the file is open is exit 4.
                        let mut file = std::fs::create_dir_all(&dir)
                            .and_then(|()| bragg_io::AtomicFile::create(&path))
                            .map_err(|e| {
                                reconstruct::Fatal(format!("cannot write {}: {e}", path.display()))
                            })?;
                        file.write_all(schema.as_bytes())
                            .and_then(|()| file.commit())
                            .map_err(Failure::write(path.display()))?;
                        diag!("wrote {}", path.display());
                    }
                }
                Ok(EXIT_OK)
            })())
        }
    }
}

/// The exit status of a command, its failure reported on stderr: unusable input as its
/// rendered diagnostics or `error: …` (exit 1); a failed write of the product as `error:
/// cannot write …` (exit 4); a stdout closed by its reader quietly (exit 141). Every
/// command's result goes through here, whatever error type it returns.
pub fn report<E: Into<Failure>>(result: Result<u8, E>) -> u8 {
    match result.map_err(Into::into) {
        Ok(status) => status,
        Err(Failure::Fatal(reconstruct::Fatal(message))) => {
            let message = message.trim_end();
            if message.contains('\n') {
                diag!("{message}");
            } else {
                diag!("error: {message}");
            }
            EXIT_INVALID
        }
        Err(Failure::Write { error, .. }) if error.kind() == io::ErrorKind::BrokenPipe => {
            EXIT_CLOSED_PIPE
        }
        Err(Failure::Write { what, error }) => {
            diag!("error: cannot write {what}: {error}");
            EXIT_WRITE_FAILED
        }
    }
}

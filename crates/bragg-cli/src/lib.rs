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
mod input;
pub mod reconstruct;
mod render;
pub mod simulate;

use std::io::{IsTerminal, Write};
use std::process::ExitCode;

use clap::Parser;

pub use args::{Cli, Command, Format};

/// Exit status: every input was valid.
pub const EXIT_OK: u8 = 0;
/// Exit status: an input was invalid or unreadable.
pub const EXIT_INVALID: u8 = 1;
/// Exit status: the command line was wrong (clap's own code for usage errors).
pub const EXIT_USAGE: u8 = 2;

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
                if n < 2 {
                    return Err(reconstruct::Fatal(format!(
                        "--samples {n}: at least 2 output samples are needed (both ends)"
                    )));
                }
                sensor.reconstruction.samples = n;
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
        eprintln!("error: {message}");
        return ExitCode::from(EXIT_USAGE);
    }
    ExitCode::from(run(cli))
}

/// Run a parsed command; returns the exit status.
pub fn run(cli: Cli) -> u8 {
    match cli.command {
        Command::Check { files, format } => {
            let color = std::io::stdout().is_terminal();
            let mut stdout = std::io::stdout().lock();
            let mut status = EXIT_OK;
            for path in &files {
                let checked = check::check_file(path);
                if !checked.is_valid() {
                    status = EXIT_INVALID;
                }
                let written = match format {
                    Format::Text => stdout.write_all(checked.text(color).as_bytes()),
                    Format::Json => {
                        let line = serde_json::to_string(&checked.report())
                            .unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"));
                        writeln!(stdout, "{line}")
                    }
                };
                if written.is_err() {
                    // Stdout closed (e.g. piped into `head`): stop quietly.
                    return status;
                }
            }
            status
        }
        Command::Compile { sensor, samples } => {
            report_fatal(load_plan(&sensor, samples).map(|plan| {
                let _ = std::io::stdout().write_all(plan.describe().as_bytes());
                EXIT_OK
            }))
        }
        Command::Reconstruct {
            sensor,
            frames,
            reference,
            format,
            samples,
            output,
            uncertainty,
            noise_pm,
        } => {
            let request = reconstruct::Request {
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
            };
            report_fatal(reconstruct::run(&request))
        }
        Command::Simulate {
            sensor,
            shape,
            steps,
            noise_pm,
            temperature_k,
            grating_average,
            truth_sensor,
            seed,
            output,
            truth,
            reference_out,
        } => {
            let request = simulate::Request {
                sensor,
                shape,
                steps,
                noise_pm,
                temperature_k,
                grating_average,
                truth_sensor,
                seed,
                output,
                truth,
                reference_out,
            };
            report_fatal(simulate::run(&request))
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
            report_fatal(evaluate::run(&request))
        }
        Command::Calibrate(what) => {
            let (kind, a) = match what {
                args::CalibrateCommand::Geometry(a) => (bragg_calibrate::Kind::Geometry, a),
                args::CalibrateCommand::Matrix(a) => (bragg_calibrate::Kind::Matrix, a),
                args::CalibrateCommand::Gains(a) => (bragg_calibrate::Kind::Gains, a),
                args::CalibrateCommand::Twist(a) => (bragg_calibrate::Kind::Twist, a),
            };
            report_fatal(calibrate::run(&calibrate::Request {
                kind,
                sensor: a.sensor,
                jig: a.jig,
                reference: a.reference,
                validate: a.validate,
                output: a.output,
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
            report_fatal(compare::run(&request))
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
            let result = demo::report(&request).and_then(|(text, drawn)| {
                if let Some(path) = &request.svg {
                    demo::plot(path, &drawn)?;
                }
                Ok(text)
            });
            report_fatal(result.map(|text| {
                let _ = std::io::stdout().write_all(text.as_bytes());
                if let Some(path) = &request.svg {
                    eprintln!("wrote {}", path.display());
                }
                EXIT_OK
            }))
        }
        Command::Bench {
            sensor,
            frames,
            samples,
            runs,
            format,
        } => {
            let result =
                load_sensor(&sensor, samples).and_then(|model| bench::run(&model, frames, runs));
            report_fatal(result.map(|report| {
                    let text = match format {
                        Format::Json => serde_json::to_string(&report)
                            .unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}")),
                        Format::Text => format!(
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
                    println!("{text}");
                    EXIT_OK
            }))
        }
        Command::Schema { output } => {
            let schema = bragg_desc::schema_json();
            match output {
                None => {
                    let _ = std::io::stdout().write_all(schema.as_bytes());
                    EXIT_OK
                }
                Some(dir) => {
                    let path = dir.join(bragg_desc::SCHEMA_FILE_NAME);
                    let result =
                        std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(&path, schema));
                    match result {
                        Ok(()) => {
                            eprintln!("wrote {}", path.display());
                            EXIT_OK
                        }
                        Err(err) => {
                            eprintln!("error: cannot write {}: {err}", path.display());
                            EXIT_INVALID
                        }
                    }
                }
            }
        }
    }
}

/// The status of a command that may fail outright: a fatal error is printed on stderr
/// (rendered diagnostics as they are, anything else as `error: …`) and exits 1.
fn report_fatal(result: Result<u8, reconstruct::Fatal>) -> u8 {
    match result {
        Ok(status) => status,
        Err(reconstruct::Fatal(message)) => {
            let message = message.trim_end();
            if message.contains('\n') {
                eprintln!("{message}");
            } else {
                eprintln!("error: {message}");
            }
            EXIT_INVALID
        }
    }
}

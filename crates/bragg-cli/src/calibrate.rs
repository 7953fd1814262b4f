//! `bragg calibrate geometry | matrix | gains | twist`: fit a sensor's calibrated values
//! from jig data (paper §IV-C) and write the calibrated description.
//!
//! The jig CSV is [`bragg_eval::jig_file`]'s (one row per trial: `groove_deg`,
//! `arc_length_mm`, optionally `direction_deg` and `trial`, and the grating columns). The
//! reference wavelengths are the mean of the `--reference` rows (a frame file: the same
//! grating columns, optionally `frame` and `time_s`; [`bragg_io::mean_rows`]) or of
//! [`bragg_acq::reference::DEFAULT_FRAMES`] frames captured from an interrogator URL (as
//! `bragg reference` captures them), else the description's.
//!
//! The written file is the input description with the fitted values in place and a
//! provenance note appended; it is validated before it is written, written to a temporary
//! name and renamed into place, and never onto one of the inputs. A calibration that
//! determined nothing, or gains from a sign-flipped jig without `--allow-sign-flip`, is
//! refused ([`Calibration::determination`]): the report is printed, nothing is written,
//! exit 1. The report goes to stdout. The numbers all come from `bragg-calibrate`; this
//! module reads, maps, writes and formats.

use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::path::{Path, PathBuf};

use bragg_calibrate::{
    Allow, Calibration, ErrorStats, Evaluation, Fitted, GeometryFit, Jig, Kind, MatrixFit,
};
use bragg_desc as desc;
use bragg_eval::jig_file::JigFile;
use bragg_model::Sensor;

use crate::Failure;
use crate::reconstruct::Fatal;

/// The first line of every written description, as in the shipped sensors.
pub const SCHEMA_LINE: &str = "# yaml-language-server: $schema=../schemas/sensor.schema.json";

/// What `bragg calibrate` was asked to do.
#[derive(Debug, Clone)]
pub struct Request {
    /// What to fit.
    pub kind: Kind,
    /// The description to start from.
    pub sensor: PathBuf,
    /// The jig CSV to fit.
    pub jig: PathBuf,
    /// Reference wavelengths CSV (mean of its rows).
    pub reference: Option<PathBuf>,
    /// A jig CSV to validate the calibrated sensor on.
    pub validate: Option<PathBuf>,
    /// Where to write the calibrated description.
    pub output: PathBuf,
    /// What the caller accepts that is refused by default.
    pub allow: Allow,
}

/// Run the command: 0 on success; a [`Fatal`] (exit 1) for unusable input, a calibration
/// that cannot be done or one that determined nothing ([`Calibration::determination`]:
/// the report is printed, the file is not written); exit 4 when the file or the report
/// cannot be written.
pub fn run(request: &Request) -> Result<u8, Failure> {
    let mut inputs = bragg_io::Inputs::new();
    inputs
        .add("the sensor", &request.sensor)
        .add("the jig", &request.jig);
    if let Some(path) = &request.reference {
        inputs.add("the reference", path);
    }
    if let Some(path) = &request.validate {
        inputs.add("the validation jig", path);
    }
    inputs.check_output("the calibrated description", &request.output)?;
    inputs.check_stdout()?;
    let color = std::io::stderr().is_terminal();
    let checked = crate::check::check_file(&request.sensor);
    let sensor = match &checked.result {
        Ok(v) => v.sensor.clone(),
        Err(_) => return Err(Fatal(checked.text(color)).into()),
    };
    let mut description = checked
        .text
        .as_deref()
        .map(|t| desc::parse(t.as_bytes()))
        .and_then(Result::ok)
        .ok_or_else(|| Fatal(format!("{}: cannot parse", request.sensor.display())))?;
    let columns: Vec<String> = Jig::columns(&sensor).into_iter().map(|c| c.name).collect();
    let reference = match &request.reference {
        Some(path) => crate::reference::wavelengths(path, &sensor, &columns)?,
        None => Jig::reference_wavelengths(&sensor),
    };
    let fit = read_jig(&request.jig, &sensor, &reference)?;
    let validation = request
        .validate
        .as_ref()
        .map(|p| read_jig(p, &sensor, &reference))
        .transpose()?;
    let calibration = bragg_calibrate::calibrate(
        request.kind,
        &sensor,
        &fit.jig,
        validation.as_ref().map(|v| &v.jig),
    )
    .map_err(|e| {
        let mut m = format!("error: {}: {e}", request.jig.display());
        if let Some(h) = e.hint() {
            let _ = write!(m, "\n  hint: {h}");
        }
        Fatal(m)
    })?;
    let mut report = render_report(request, &calibration, &fit.jig, fit.rows);
    if let Err(refused) = calibration.determination(request.allow) {
        // The report says what the grooves fixed; the refusal why nothing is written.
        crate::print_product(report.as_bytes())?;
        let mut m = format!(
            "error: {}: the calibration is refused; {} not written:",
            request.jig.display(),
            request.output.display()
        );
        for r in &refused.0 {
            let _ = write!(m, "\n  {r}\n  hint: {}", r.hint());
        }
        return Err(Fatal(m).into());
    }
    bragg_eval::writeback::write_back(&mut description, &sensor, &calibration)
        .map_err(|e| Fatal(e.to_string()))?;
    description
        .provenance
        .push(provenance(request, &fit.jig, fit.rows));
    let yaml = serde_yaml_ng::to_string(&description)
        .map_err(|e| Fatal(format!("cannot write the description as YAML: {e}")))?;
    let text = format!(
        "{SCHEMA_LINE}\n#\n# Written by `bragg calibrate {}` from {}; see the last provenance note.\n{yaml}",
        request.kind.name(),
        file_name(&request.sensor)
    );
    check_written(&text, &request.output, &calibration.sensor, color)?;
    let where_ = request.output.display();
    let mut file = bragg_io::AtomicFile::create(&request.output)
        .map_err(|e| Fatal(format!("cannot write {where_}: {e}")))?;
    file.write_all(text.as_bytes())
        .and_then(|()| file.commit())
        .map_err(Failure::write(&where_))?;
    let _ = writeln!(report, "wrote {where_}");
    crate::print_product(report.as_bytes())?;
    Ok(crate::EXIT_OK)
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Read a jig CSV ([`bragg_eval::jig_file`]); errors name the file and line.
fn read_jig(path: &Path, sensor: &Sensor, reference: &[f64]) -> Result<JigFile, Fatal> {
    let where_ = path.display();
    let file =
        std::fs::File::open(path).map_err(|e| Fatal(format!("cannot read {where_}: {e}")))?;
    bragg_eval::jig_file::read_jig(std::io::BufReader::new(file), sensor, reference)
        .map_err(|e| Fatal(format!("{where_}: {e}")))
}

fn provenance(request: &Request, jig: &Jig, rows: usize) -> String {
    let mut note = format!(
        "Calibrated {} with `bragg calibrate {}` from {} ({} grooves, {rows} rows)",
        bragg_eval::writeback::what(request.kind),
        request.kind.name(),
        file_name(&request.jig),
        jig.observations().len()
    );
    match &request.reference {
        Some(r) => {
            let _ = write!(note, ", reference wavelengths from {}", file_name(r));
        }
        None => note.push_str(", against the description's reference wavelengths"),
    }
    if let Some(v) = &request.validate {
        let _ = write!(note, "; validated on {}", file_name(v));
    }
    note
}

/// Validate the text about to be written, and check that it gives the model the
/// calibration computed (node matrices, gains, twists).
fn check_written(text: &str, output: &Path, expected: &Sensor, color: bool) -> Result<(), Fatal> {
    match bragg_model::load(text.as_bytes()) {
        Err(diagnostics) => {
            let file = output.display().to_string();
            let mut m = format!(
                "error: the calibrated description does not validate; {} not written:\n",
                output.display()
            );
            for d in diagnostics.iter().filter(|d| d.is_error()) {
                m.push_str(&crate::render::render(&file, Some(text), d, color));
            }
            Err(Fatal(m))
        }
        Ok(v) => match bragg_eval::writeback::first_differing_node(&v.sensor, expected) {
            Some(id) => Err(Fatal(format!(
                "internal error: node `{id}` of the written description differs from the calibration; {} not written",
                output.display()
            ))),
            None => Ok(()),
        },
    }
}

fn stats_line(out: &mut String, label: &str, s: &ErrorStats) {
    let _ = writeln!(
        out,
        "  {label:<11}|κ err| {:.3e} ± {:.3e} 1/mm (max {:.3e}, bias {:+.3e}), |φ err| {:.3e} ± {:.3e}° (max {:.3e}°), {} grooves",
        s.curvature_mean_per_mm,
        s.curvature_std_per_mm,
        s.curvature_max_per_mm,
        s.curvature_bias_per_mm,
        s.direction_mean_deg(),
        s.direction_std_deg(),
        s.direction_max_rad.to_degrees(),
        s.grooves
    );
}

fn evaluation_lines(out: &mut String, fit: &Evaluation, validation: Option<&Evaluation>) {
    stats_line(out, "fit:", &fit.stats);
    if let Some(v) = validation {
        stats_line(out, "validation:", &v.stats);
    }
}

fn geometry_lines(out: &mut String, sensor: &Sensor, g: &GeometryFit) {
    for (k, (a, s)) in g.arms.iter().zip(&g.start).enumerate() {
        let se = g
            .standard_errors
            .as_ref()
            .and_then(|e| e.get(k))
            .map_or_else(
                || " (standard errors: not identifiable)".to_owned(),
                |e| {
                    format!(
                        " ± {:.2e} mm, ± {:.2e}°",
                        e.radius_mm,
                        e.angle_rad.to_degrees()
                    )
                },
            );
        let _ = writeln!(
            out,
            "  {}: r {:.6} → {:.6} mm, α {:.4}° → {:.4}°{se}",
            sensor.fibers()[a.fiber].id(),
            s.radius_mm,
            a.radius_mm,
            s.angle_deg(),
            a.angle_deg()
        );
    }
    let id = &g.identifiability;
    let values = |v: &[f64]| {
        v.iter()
            .map(|s| format!("{s:.3e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        out,
        "  residual RMS {:.3e} 1/mm; solver: {} after {} evaluations{}",
        g.residual_rms_per_mm,
        g.termination,
        g.evaluations,
        if g.converged { "" } else { " (not converged)" }
    );
    let _ = writeln!(
        out,
        "  Jacobian w.r.t. lever arms: singular values {}; rank {} of {}, condition {:.3e}",
        values(&id.singular_values),
        id.rank,
        id.parameters,
        id.condition_number
    );
    let _ = writeln!(
        out,
        "  at ideal data (noise-free strain law): singular values {}; rank {} of {} — {}",
        values(&id.structural_singular_values),
        id.structural_rank,
        id.parameters,
        if id.is_identifiable() {
            "identifiable"
        } else {
            "NOT identifiable"
        }
    );
    for c in &id.fixed {
        let se = c
            .standard_error_mm
            .map_or_else(String::new, |e| format!(" ± {e:.2e}"));
        let _ = writeln!(
            out,
            "    fixed: {} = {:.6} mm{se}",
            id.describe(c),
            c.value_mm
        );
    }
    for c in &id.free {
        let _ = writeln!(
            out,
            "    free:  {} = {:.6} mm (kept from the start)",
            id.describe(c),
            c.value_mm
        );
    }
}

fn matrix_lines(out: &mut String, sensor: &Sensor, j: usize, m: &MatrixFit) {
    let node = &sensor.nodes()[j];
    for (k, core) in node.cores().iter().enumerate() {
        let se = m.standard_errors.as_ref().map_or_else(String::new, |e| {
            format!(" ± ({:.2e}, {:.2e})", e[(k, 0)], e[(k, 1)])
        });
        let _ = writeln!(
            out,
            "  {}: row [{:+.6}, {:+.6}] → [{:+.6}, {:+.6}]{se}; ℓ = ({:+.6}, {:+.6}) mm; residual RMS {:.3} pm",
            sensor.fibers()[core.fiber()].id(),
            m.previous[(k, 0)],
            m.previous[(k, 1)],
            m.matrix[(k, 0)],
            m.matrix[(k, 1)],
            m.lever_arms[k].x,
            m.lever_arms[k].y,
            m.residual_rms[k] * core.reference_wavelength_nm() * 1e3
        );
    }
    let _ = writeln!(
        out,
        "  design [κ sin φ, κ cos φ] over {} grooves: singular values {:.3e}, {:.3e} 1/mm, condition {:.3}",
        m.grooves,
        m.design_singular_values.first().copied().unwrap_or(0.0),
        m.design_singular_values.get(1).copied().unwrap_or(0.0),
        m.design_condition_number
    );
}

/// The text report.
fn render_report(request: &Request, cal: &Calibration, jig: &Jig, rows: usize) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "bragg calibrate {}: {} — {} from {} ({} grooves, {rows} rows){}",
        cal.kind.name(),
        cal.sensor.name(),
        bragg_eval::writeback::what(cal.kind),
        request.jig.display(),
        jig.observations().len(),
        request
            .validate
            .as_ref()
            .map_or_else(String::new, |v| format!("; validation {}", v.display()))
    );
    for node in &cal.nodes {
        let _ = writeln!(out, "node {}", node.id);
        match &node.fitted {
            Fitted::Geometry(g) => geometry_lines(&mut out, &cal.sensor, g),
            Fitted::Matrix(m) => matrix_lines(&mut out, &cal.sensor, node.node, m),
            Fitted::Gains(g) => {
                for (name, fit, was, now) in [
                    ("C_p", g.positive, g.previous.positive, g.gains.positive),
                    ("C_n", g.negative, g.previous.negative, g.gains.negative),
                ] {
                    match fit {
                        Some(f) => {
                            let se = f
                                .standard_error
                                .map_or_else(String::new, |e| format!(" ± {e:.2e}"));
                            let _ = writeln!(
                                out,
                                "  {name} {was:.6} → {now:.6}{se} ({} grooves, residual RMS {:.3e} 1/mm)",
                                f.grooves, f.residual_rms_per_mm
                            );
                        }
                        None => {
                            let _ = writeln!(out, "  {name} {now:.6} (kept: no grooves)");
                        }
                    }
                }
            }
            Fitted::Twist(t) => {
                let _ = writeln!(
                    out,
                    "  φ_t {:.6}° → {:.6}° ({} grooves, circular std {:.4}°); dφ'/dφ = {:.5}",
                    t.previous_rad.to_degrees(),
                    t.offset_rad.to_degrees(),
                    t.grooves,
                    t.circular_std_rad.to_degrees(),
                    t.sensitivity
                );
            }
        }
        evaluation_lines(&mut out, &node.fit, node.validation.as_ref());
    }
    let _ = writeln!(out, "all nodes");
    stats_line(&mut out, "fit:", &cal.fit);
    if let Some(v) = &cal.validation {
        stats_line(&mut out, "validation:", v);
    }
    for n in &cal.notes {
        let _ = writeln!(out, "note: {n}");
    }
    out
}

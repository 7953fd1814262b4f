//! `bragg check`: validate descriptions and report what the model derives.

use std::fmt::Write as _;
use std::path::Path;

use bragg_eval::check::layout_noise;
use bragg_model::{Diagnostics, Sensor, Validated};

pub use bragg_eval::check::{
    CheckReport, DiagnosticReport, LayoutNoise, NeutralAxis, NodeNoise, NodeReport, StiffnessTensor,
};

use crate::render::render;

/// The outcome of checking one file.
pub struct Checked {
    /// The file name as given.
    pub file: String,
    /// The file's text, when it was UTF-8 (for rendering snippets).
    pub text: Option<String>,
    /// The validated model, or every problem found.
    pub result: Result<Validated, Diagnostics>,
}

/// Read and validate one file. An unreadable file, or one larger than
/// [`bragg_desc::MAX_FILE_BYTES`] (refused before it is read), is reported as an error
/// diagnostic.
pub fn check_file(path: &Path) -> Checked {
    let file = path.display().to_string();
    match bragg_desc::read_file(path) {
        Err(diagnostics) => Checked {
            file,
            text: None,
            result: Err(diagnostics),
        },
        Ok(bytes) => {
            let result = bragg_model::load(&bytes);
            let text = String::from_utf8(bytes).ok();
            Checked { file, text, result }
        }
    }
}

impl Checked {
    /// Valid (warnings allowed)?
    pub fn is_valid(&self) -> bool {
        self.result.is_ok()
    }

    /// The JSON report.
    pub fn report(&self) -> CheckReport {
        CheckReport::new(&self.file, &self.result)
    }

    /// The human-readable report. Diagnostics are rendered with their source lines.
    pub fn text(&self, color: bool) -> String {
        let mut out = String::new();
        match &self.result {
            Err(diagnostics) => {
                let errors = diagnostics.iter().filter(|d| d.is_error()).count();
                let _ = writeln!(
                    out,
                    "{}: invalid, {errors} error{}",
                    self.file,
                    plural(errors)
                );
                for d in diagnostics {
                    out.push_str(&render(&self.file, self.text.as_deref(), d, color));
                }
            }
            Ok(v) => {
                let s = &v.sensor;
                let p = &s.section().properties;
                let _ = writeln!(out, "{}: `{}` is valid", self.file, s.name());
                let _ = writeln!(
                    out,
                    "  neutral axis      x = {:.6} mm, z = {:.6} mm",
                    p.centroid.x, p.centroid.y
                );
                let _ = writeln!(
                    out,
                    "  bending stiffness {:.6} N·mm² in-plane (tensor: about x {:.6}, about z {:.6}, product {:.6})",
                    p.bending.in_direction(0.0),
                    p.bending.about_x,
                    p.bending.about_z,
                    p.bending.product
                );
                for n in s.nodes() {
                    let sys = &n.system();
                    let _ = writeln!(
                        out,
                        "  node {} at s = {} mm: rank {}, condition number {}, strain limit reached at κ = {} 1/mm",
                        n.id(),
                        n.arc_position_mm(),
                        sys.rank,
                        fmt_num(sys.condition_number, 4),
                        fmt_num(n.max_curvature_per_mm(), 6)
                    );
                    let temperature = n
                        .noise()
                        .temperature_k_per_pm
                        .map(|t| format!(", ΔT {} K", fmt_sci(t)))
                        .unwrap_or_default()
                        + &n.noise()
                            .twist_rad_per_mm_per_pm
                            .map(|t| format!(", twist rate {} rad/mm", fmt_sci(t)))
                            .unwrap_or_default();
                    let _ = writeln!(
                        out,
                        "    noise gain per pm: curvature {} 1/mm{temperature}; scaled condition number {}",
                        fmt_sci(n.noise().curvature_per_mm_per_pm),
                        fmt_num(sys.scaled_condition_number, 4),
                    );
                    write_matrix(
                        &mut out,
                        "A",
                        &sys.matrix,
                        &row_labels(s, n),
                        &column_labels(s, n),
                    );
                    write_matrix(
                        &mut out,
                        // With `reference_core` the solve map is not the pseudo-inverse.
                        if s.optics().temperature == bragg_model::TemperatureModel::ReferenceCore {
                            "M"
                        } else {
                            "A⁺"
                        },
                        &sys.pseudo_inverse,
                        &column_labels(s, n),
                        &row_labels(s, n),
                    );
                }
                if let Some(g) = layout_noise(s) {
                    let _ = writeln!(
                        out,
                        "  noise gain per pm (σ on every grating, straight): tip {} mm, tip direction {}°, worst point {} mm",
                        fmt_sci(g.tip_mm_per_pm),
                        fmt_sci(g.tip_angle_deg_per_pm),
                        fmt_sci(g.max_point_mm_per_pm)
                    );
                }
                for c in bragg_eval::check::acquisition_report(s).unwrap_or_default() {
                    let windows: Vec<String> = c
                        .windows
                        .iter()
                        .map(|w| {
                            format!(
                                "{} {}–{} nm{}",
                                w.column,
                                fmt_num(w.low_nm, 3),
                                fmt_num(w.high_nm, 3),
                                if w.explicit { " (given)" } else { "" }
                            )
                        })
                        .collect();
                    let _ = writeln!(
                        out,
                        "  interrogator channel {}: {}",
                        c.channel,
                        windows.join(", ")
                    );
                }
                for d in &v.warnings {
                    out.push_str(&render(&self.file, self.text.as_deref(), d, color));
                }
            }
        }
        out
    }
}

fn fmt_sci(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4e}")
    } else {
        "∞".to_owned()
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

fn fmt_num(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        "∞".to_owned()
    }
}

fn row_labels(s: &Sensor, n: &bragg_model::Node) -> Vec<String> {
    n.cores()
        .iter()
        .map(|c| format!("{}.{}", s.fibers()[c.fiber()].id(), n.id()))
        .collect()
}

/// The unknowns of node `n`: κ·sin φ, κ·cos φ, then K_T·ΔT and τ where modelled.
fn column_labels(s: &Sensor, n: &bragg_model::Node) -> Vec<String> {
    let mut labels = vec!["κ·sin φ".to_owned(), "κ·cos φ".to_owned()];
    if s.optics().temperature.has_column() {
        labels.push("K_T·ΔT".to_owned());
    }
    if n.estimates_twist() {
        labels.push("τ".to_owned());
    }
    labels
}

/// A matrix with its rows and columns labelled: a header line of column names, then
/// `name row │ values`.
fn write_matrix(
    out: &mut String,
    name: &str,
    m: &bragg_model::math::DMat,
    labels: &[String],
    columns: &[String],
) {
    let width = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    let _ = write!(out, "    {:<3} {:<width$} │", "", "");
    for c in columns.iter().take(m.ncols()) {
        let pad = 13usize.saturating_sub(c.chars().count());
        let _ = write!(out, " {}{c}", " ".repeat(pad));
    }
    out.push('\n');
    for i in 0..m.nrows() {
        let head = if i == 0 { name } else { "" };
        let _ = write!(out, "    {head:<3} {:<width$} │", labels[i]);
        for j in 0..m.ncols() {
            let _ = write!(out, " {:>13.9}", m[(i, j)]);
        }
        out.push('\n');
    }
}

//! The adapter between the library's description diagnostics and Python: one place to
//! change when the library's error type changes (a located `Diagnostics` collection is
//! planned in bragg-desc/bragg-model; today `load` returns `Vec<Diagnostic>`).

use std::fmt::Write as _;

use bragg::model::{Diagnostic, Severity, Validated};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyList;

pyo3::create_exception!(
    _bragg,
    DescriptionError,
    PyValueError,
    "An invalid sensor description. `diagnostics` holds every problem found (errors, then \
     warnings) as `Diagnostic` objects; `report` is the dict `bragg check --format json` \
     prints for the file; str(error) is the rendered message."
);

/// Load a description from its bytes: the validated model, or every diagnostic.
pub fn load(bytes: &[u8]) -> Result<Validated, Vec<Diagnostic>> {
    bragg::model::load(bytes).map_err(Vec::from)
}

/// One problem in a description.
#[pyclass(frozen, module = "bragg._bragg", name = "Diagnostic")]
#[derive(Clone)]
pub struct PyDiagnostic {
    /// `"error"` or `"warning"`.
    #[pyo3(get)]
    severity: &'static str,
    /// Field path in the description (`nodes[1].arc_position_mm`), `""` for the document.
    #[pyo3(get)]
    path: String,
    /// 1-based line, when the parser knows it.
    #[pyo3(get)]
    line: Option<usize>,
    /// 1-based column, when the parser knows it.
    #[pyo3(get)]
    column: Option<usize>,
    /// What is wrong.
    #[pyo3(get)]
    message: String,
    /// What to do about it.
    #[pyo3(get)]
    hint: Option<String>,
}

impl From<&Diagnostic> for PyDiagnostic {
    fn from(d: &Diagnostic) -> Self {
        PyDiagnostic {
            severity: match d.severity {
                Severity::Error => "error",
                Severity::Warning => "warning",
            },
            path: d.path.clone(),
            line: d.location.map(|l| l.line),
            column: d.location.map(|l| l.column),
            message: d.message.clone(),
            hint: d.hint.clone(),
        }
    }
}

#[pymethods]
impl PyDiagnostic {
    fn __repr__(&self) -> String {
        format!(
            "Diagnostic(severity={:?}, path={:?}, line={}, column={}, message={:?}, hint={})",
            self.severity,
            self.path,
            self.line.map_or("None".to_owned(), |l| l.to_string()),
            self.column.map_or("None".to_owned(), |c| c.to_string()),
            self.message,
            self.hint
                .as_ref()
                .map_or("None".to_owned(), |h| format!("{h:?}"))
        )
    }

    fn __str__(&self) -> String {
        let mut out = self.severity.to_owned();
        if let (Some(line), Some(column)) = (self.line, self.column) {
            let _ = write!(out, " at {line}:{column}");
        }
        if !self.path.is_empty() {
            let _ = write!(out, ": {}", self.path);
        }
        let _ = write!(out, ": {}", self.message);
        if let Some(hint) = &self.hint {
            let _ = write!(out, " (hint: {hint})");
        }
        out
    }
}

/// The diagnostics rendered for people: `file:line:column: severity: path: message`, the
/// source line with a caret under the column when the text is known, then the hint.
pub fn render(file: &str, text: Option<&str>, diagnostics: &[Diagnostic]) -> String {
    let errors = diagnostics.iter().filter(|d| d.is_error()).count();
    let mut out = format!(
        "{file}: invalid, {errors} error{}",
        if errors == 1 { "" } else { "s" }
    );
    for d in diagnostics {
        out.push('\n');
        let severity = if d.is_error() { "error" } else { "warning" };
        match d.location {
            Some(l) => {
                let _ = write!(out, "{file}:{}:{}: {severity}: ", l.line, l.column);
            }
            None => {
                let _ = write!(out, "{file}: {severity}: ");
            }
        }
        if !d.path.is_empty() {
            let _ = write!(out, "{}: ", d.path);
        }
        out.push_str(&d.message);
        if let (Some(l), Some(text)) = (d.location, text)
            && let Some(source) = text.lines().nth(l.line.saturating_sub(1))
        {
            let number = l.line.to_string();
            let _ = write!(
                out,
                "\n  {number} | {source}\n  {:width$} | {:>col$}",
                "",
                "^",
                width = number.len(),
                col = l.column.max(1)
            );
        }
        if let Some(hint) = &d.hint {
            let _ = write!(out, "\n  hint: {hint}");
        }
    }
    out
}

/// The `DescriptionError` for an invalid description `file` (its text when known).
pub fn description_error(
    py: Python<'_>,
    file: &str,
    text: Option<&str>,
    diagnostics: &[Diagnostic],
) -> PyErr {
    let err = DescriptionError::new_err(render(file, text, diagnostics));
    let value = err.value(py);
    let attach = || -> PyResult<()> {
        let list = PyList::new(py, diagnostics.iter().map(PyDiagnostic::from))?;
        value.setattr("diagnostics", list)?;
        let report = bragg::eval::check::CheckReport::new(file, &Err(diagnostics.to_vec()));
        value.setattr("report", crate::json_to_python(py, &report)?)?;
        Ok(())
    };
    match attach() {
        Ok(()) => err,
        Err(other) => other,
    }
}

/// The diagnostics as Python objects.
pub fn to_python(diagnostics: &[Diagnostic]) -> Vec<PyDiagnostic> {
    diagnostics.iter().map(PyDiagnostic::from).collect()
}

//! Located problems in a description: [`Diagnostic`], one problem, and [`Diagnostics`],
//! the error type of loading a file: every problem found, with the text they refer to.

use std::fmt;
use std::sync::Arc;

/// How bad a problem is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// The description is usable but something deserves attention.
    Warning,
    /// The description cannot be used.
    Error,
}

/// A position in the source text: 1-based line and column, 0-based byte index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Location {
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// 0-based byte offset into the file.
    pub index: usize,
}

impl Location {
    /// The location of byte `index` in `bytes`.
    pub fn from_index(bytes: &[u8], index: usize) -> Location {
        let index = index.min(bytes.len());
        let before = &bytes[..index];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let line_start = before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |p| p + 1);
        Location {
            line,
            column: index - line_start + 1,
            index,
        }
    }
}

/// One problem found in a description.
///
/// `path` is the field path in the description (`nodes[1].arc_position_mm`), empty for
/// the whole document; `location` is where in the text the problem is: every problem
/// found in a file has one (a field the file leaves out is placed at the mapping that
/// lacks it); only problems about no text (an empty or unreadable file) have none.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// Field path in the description, e.g. `nodes[1].lever_arms.cores[0].radius_mm`.
    pub path: String,
    /// What is wrong, with the offending value.
    pub message: String,
    /// What to do about it.
    pub hint: Option<String>,
    /// Where in the file, when known.
    pub location: Option<Location>,
}

impl Diagnostic {
    /// An error at `path`.
    pub fn error(path: impl Into<String>, message: impl Into<String>, hint: Option<&str>) -> Self {
        Diagnostic {
            severity: Severity::Error,
            path: path.into(),
            message: message.into(),
            hint: hint.map(str::to_owned),
            location: None,
        }
    }

    /// A warning at `path`.
    pub fn warning(
        path: impl Into<String>,
        message: impl Into<String>,
        hint: Option<&str>,
    ) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(path, message, hint)
        }
    }

    /// The same diagnostic with a hint given as an owned string.
    pub fn with_hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }

    /// The same diagnostic located at `location`.
    pub fn at(mut self, location: Location) -> Self {
        self.location = Some(location);
        self
    }

    /// Is this an error (not a warning)?
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// The field path (`nodes[1].arc_position_mm`), empty for the whole document.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// What is wrong.
    pub fn message(&self) -> &str {
        &self.message
    }

    /// What to do about it, when there is advice.
    pub fn hint(&self) -> Option<&str> {
        self.hint.as_deref()
    }

    /// 1-based line in the file, when the problem has a place.
    pub fn line(&self) -> Option<usize> {
        self.location.map(|l| l.line)
    }

    /// 1-based column (in characters) in the file, when the problem has a place.
    pub fn column(&self) -> Option<usize> {
        self.location.map(|l| l.column)
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let label = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(f, "{label}")?;
        if let Some(loc) = self.location {
            write!(f, " at line {} column {}", loc.line, loc.column)?;
        }
        if self.path.is_empty() {
            write!(f, ": {}", self.message)?;
        } else {
            write!(f, ": {}: {}", self.path, self.message)?;
        }
        if let Some(hint) = &self.hint {
            write!(f, " (hint: {hint})")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostic {}

/// Every problem found in one file (errors first, then warnings), with the file's text:
/// the error type of [`crate::parse`] and of `bragg_model::load`.
///
/// It dereferences to the slice of diagnostics; [`Diagnostics::source_line`] gives the
/// line a diagnostic points at and [`Diagnostics::render`] a plain-text report with
/// `file:line:column`, the source line and a caret. With the `miette` feature it is a
/// `miette::Diagnostic` whose related diagnostics carry the source and a label each.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    items: Vec<Diagnostic>,
    text: Option<Arc<str>>,
}

impl Diagnostics {
    /// The problems `items` about the text `text` (`None` when there is no text: an
    /// unreadable or non-UTF-8 file).
    pub fn new(items: Vec<Diagnostic>, text: Option<Arc<str>>) -> Self {
        Diagnostics { items, text }
    }

    /// One problem.
    pub fn single(item: Diagnostic, text: Option<Arc<str>>) -> Self {
        Diagnostics::new(vec![item], text)
    }

    /// The diagnostics.
    pub fn as_slice(&self) -> &[Diagnostic] {
        &self.items
    }

    /// The diagnostics, owned.
    pub fn into_vec(self) -> Vec<Diagnostic> {
        self.items
    }

    /// The errors (not the warnings).
    pub fn errors(&self) -> impl Iterator<Item = &Diagnostic> {
        self.items.iter().filter(|d| d.is_error())
    }

    /// The text of the file, when it was text.
    pub fn source_text(&self) -> Option<&str> {
        self.text.as_deref()
    }

    /// The source line `d` points at, without its line break.
    pub fn source_line(&self, d: &Diagnostic) -> Option<&str> {
        let line = d.location?.line;
        self.text
            .as_deref()?
            .split('\n')
            .nth(line - 1)
            .map(|l| l.trim_end_matches('\r'))
    }

    /// A plain-text report for people: per diagnostic `file:line:column: severity: path:
    /// message`, then the source line with a caret under the column, then the hint.
    pub fn render(&self, file: &str) -> String {
        use fmt::Write as _;
        let mut out = String::new();
        for d in &self.items {
            let label = if d.is_error() { "error" } else { "warning" };
            let _ = match d.location {
                Some(l) => write!(out, "{file}:{}:{}: {label}: ", l.line, l.column),
                None => write!(out, "{file}: {label}: "),
            };
            if !d.path.is_empty() {
                let _ = write!(out, "{}: ", d.path);
            }
            let _ = writeln!(out, "{}", d.message);
            if let (Some(l), Some(line)) = (d.location, self.source_line(d)) {
                let number = l.line.to_string();
                let pad = " ".repeat(number.len());
                let caret: String = line
                    .chars()
                    .take(l.column.saturating_sub(1))
                    .map(|c| if c == '\t' { '\t' } else { ' ' })
                    .collect();
                let _ = writeln!(out, "{pad} |\n{number} | {line}\n{pad} | {caret}^");
            }
            if let Some(hint) = &d.hint {
                let _ = writeln!(out, "  = hint: {hint}");
            }
        }
        out
    }
}

impl std::ops::Deref for Diagnostics {
    type Target = [Diagnostic];

    fn deref(&self) -> &[Diagnostic] {
        &self.items
    }
}

impl<'a> IntoIterator for &'a Diagnostics {
    type Item = &'a Diagnostic;
    type IntoIter = std::slice::Iter<'a, Diagnostic>;

    fn into_iter(self) -> Self::IntoIter {
        self.items.iter()
    }
}

impl IntoIterator for Diagnostics {
    type Item = Diagnostic;
    type IntoIter = std::vec::IntoIter<Diagnostic>;

    fn into_iter(self) -> Self::IntoIter {
        self.items.into_iter()
    }
}

impl From<Diagnostics> for Vec<Diagnostic> {
    fn from(d: Diagnostics) -> Self {
        d.items
    }
}

impl fmt::Display for Diagnostics {
    /// One line per diagnostic, as [`Diagnostic`]'s `Display`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.items.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

/// `miette::Diagnostic`: the file's text as source, one label per located diagnostic
/// (`path: message`), the hints as help; the severity is the worst one.
#[cfg(feature = "miette")]
impl miette::Diagnostic for Diagnostics {
    fn severity(&self) -> Option<miette::Severity> {
        Some(if self.items.iter().any(Diagnostic::is_error) {
            miette::Severity::Error
        } else {
            miette::Severity::Warning
        })
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        let hints: Vec<&str> = self
            .items
            .iter()
            .filter_map(|d| d.hint.as_deref())
            .collect();
        (!hints.is_empty()).then(|| Box::new(hints.join("\n")) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.text.as_ref().map(|t| t as &dyn miette::SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        let text = self.text.as_deref()?;
        Some(Box::new(self.items.iter().filter_map(move |d| {
            let loc = d.location?;
            let index = loc.index.min(text.len());
            let len = text[index..].chars().next().map_or(0, char::len_utf8);
            let label = if d.path.is_empty() {
                d.message.clone()
            } else {
                format!("{}: {}", d.path, d.message)
            };
            Some(miette::LabeledSpan::new_with_span(
                Some(label),
                miette::SourceSpan::from((index, len)),
            ))
        })))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn location_from_index_counts_lines_and_columns() {
        let text = b"ab\ncde\nf";
        assert_eq!(
            Location::from_index(text, 4),
            Location {
                line: 2,
                column: 2,
                index: 4
            }
        );
        assert_eq!(Location::from_index(text, 0).line, 1);
        assert_eq!(Location::from_index(text, 99).index, text.len());
    }
}

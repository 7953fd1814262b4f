//! Located problems in a description: the one error type every stage up to compilation
//! reports with.

use std::fmt;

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
/// the whole document; `location` is set when the parser knows where in the text the
/// problem is (syntax and type errors).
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

/// Turn a YAML error into a diagnostic: split serde_yaml's `path: message at line L
/// column C` into its parts and add a hint for the common mistakes.
pub(crate) fn from_yaml_error(err: &serde_yaml_ng::Error) -> Diagnostic {
    let location = err.location().map(|loc| Location {
        line: loc.line(),
        column: loc.column(),
        index: loc.index(),
    });
    let mut text = err.to_string();
    if let Some(loc) = location {
        let suffix = format!(" at line {} column {}", loc.line, loc.column);
        if let Some(stripped) = text.strip_suffix(&suffix) {
            text = stripped.to_owned();
        }
    }
    let (path, message) = split_path(&text);
    let hint = hint_for(message);
    let mut diagnostic = Diagnostic::error(path, message, hint);
    diagnostic.location = location;
    diagnostic
}

/// serde_yaml prefixes a message with the field path (`nodes[0].id: …`) when it has one.
fn split_path(text: &str) -> (&str, &str) {
    if let Some((head, tail)) = text.split_once(": ") {
        let path_like = !head.is_empty()
            && head
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '[' | ']'));
        if path_like && head.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) {
            return (head, tail);
        }
    }
    ("", text)
}

fn hint_for(message: &str) -> Option<&'static str> {
    if message.starts_with("unknown field") {
        Some(
            "check the spelling; units are part of key names (`diameter_mm`, `youngs_modulus_gpa`, `angle_deg`)",
        )
    } else if message.starts_with("missing field") {
        Some("this field has no default: physical quantities are never assumed")
    } else if message.starts_with("unknown variant") {
        Some("alternatives are tagged by `kind`; use one of the listed names")
    } else if message.starts_with("invalid type") {
        Some("numbers are plain decimals without units (the unit is in the key name)")
    } else if message.contains("recursion limit") || message.contains("repetition limit") {
        Some("the document nests or repeats aliases far deeper than any sensor needs")
    } else if message.starts_with("duplicate") {
        Some("each key may appear once in a mapping")
    } else {
        None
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

    #[test]
    fn split_path_only_takes_path_like_prefixes() {
        assert_eq!(
            split_path("nodes[0].id: invalid type"),
            ("nodes[0].id", "invalid type")
        );
        assert_eq!(
            split_path("did not find expected key: x"),
            ("", "did not find expected key: x")
        );
    }
}

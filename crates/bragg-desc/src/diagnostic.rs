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
        // The position is reported separately. libyaml's scanner messages carry it in the
        // middle (`… at line 9 column 1, while scanning …`), not only at the end.
        let at = format!(" at line {} column {}", loc.line, loc.column);
        text = text.replacen(&at, "", 1);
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
    let expects_number = [
        "expected f64",
        "expected u32",
        "expected u64",
        "expected i64",
    ]
    .iter()
    .any(|e| message.ends_with(e));
    if message.starts_with("invalid type") && message.ends_with("expected struct SensorDescription")
    {
        Some(
            "a sensor description is a mapping of `key: value` lines: `name`, `sensor_length_mm`, `optics`, `cross_section`, `fibers`, `nodes`, `manipulator`",
        )
    } else if expects_number && out_of_range_number(message) {
        Some("this number is too large for a 64-bit float (about ±1.8e308)")
    } else if message.starts_with("invalid type: floating point")
        && message.ends_with("expected u32")
    {
        Some("a whole number is expected here")
    } else if message.starts_with("invalid type") && expects_number {
        Some("numbers are plain decimals without units (the unit is in the key name)")
    } else if message.ends_with("expected a string")
        && ["integer", "floating point", "boolean", "unit value"]
            .iter()
            .any(|found| message.starts_with(&format!("invalid type: {found}")))
    {
        Some("quote text that YAML would read as a number, a boolean or null: `\"123\"`")
    } else if message.starts_with("invalid type")
        && (message.contains("expected a mapping") || message.contains("expected struct"))
    {
        Some("expected `key: value` pairs here (a block of indented lines or `{ key: value }`)")
    } else if message.contains("tab character") {
        Some("indent with spaces: YAML does not allow tabs for indentation")
    } else if message.contains("more than one document") {
        Some("a file holds one sensor description: remove the `---` separator and what follows")
    } else if message.contains("takes no other fields") {
        Some("remove it, or choose the `kind` that has this field")
    } else if message.starts_with("unknown field") {
        Some(
            "check the spelling; units are part of key names (`diameter_mm`, `youngs_modulus_gpa`, `angle_deg`)",
        )
    } else if message.starts_with("missing field") {
        Some("this field has no default: physical quantities are never assumed")
    } else if message.starts_with("unknown variant") {
        Some("alternatives are tagged by `kind`; use one of the listed names")
    } else if message.contains("recursion limit") || message.contains("repetition limit") {
        Some("the document nests or repeats aliases far deeper than any sensor needs")
    } else if message.starts_with("duplicate") {
        Some("each key may appear once in a mapping")
    } else {
        None
    }
}

/// Is this `invalid type: string "…"` error about a number beyond the f64 range (which
/// YAML then reads as a string)?
fn out_of_range_number(message: &str) -> bool {
    message
        .strip_prefix("invalid type: string \"")
        .and_then(|rest| rest.split_once('"'))
        .and_then(|(s, _)| s.parse::<f64>().ok())
        .is_some_and(f64::is_infinite)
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
    fn hints_match_what_was_found_and_expected() {
        let hint = |m| hint_for(m).unwrap_or_default();
        assert!(hint("invalid type: string \"40 mm\", expected f64").contains("without units"));
        assert!(hint("invalid type: string \"1e400\", expected f64").contains("too large"));
        assert!(hint("invalid type: string \"1e40\", expected f64").contains("without units"));
        assert!(hint("invalid type: floating point `3.5`, expected u32").contains("whole"));
        assert!(
            hint("invalid type: sequence, expected struct SensorDescription").contains("mapping")
        );
        assert!(hint("invalid type: boolean `true`, expected a string").contains("quote"));
        // Not the number or quoting hints for a list where text belongs.
        assert_eq!(hint_for("invalid type: sequence, expected a string"), None);
        assert!(hint("found a tab character that violates indentation").contains("spaces"));
    }

    #[test]
    fn the_location_is_removed_from_inside_the_message() {
        let err = serde_yaml_ng::from_str::<serde_yaml_ng::Value>("x:\n  a: 1\n\tb: 2\n")
            .expect_err("a tab");
        // libyaml puts the position mid-message: `… at line 3 column 1, while scanning …`.
        assert!(err.to_string().contains(" at line 3 column 1,"), "{err}");
        let d = from_yaml_error(&err);
        assert_eq!(d.location.map(|l| (l.line, l.column)), Some((3, 1)));
        assert!(!d.message.contains(" at line 3 column 1"), "{}", d.message);
        assert!(d.message.contains("while scanning"), "{}", d.message);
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

//! # bragg-desc — the sensor description language
//!
//! Plain serde types for a fiber Bragg grating shape sensor and its manipulator, as users
//! write them in YAML, the JSON schema generated from them, and a loader that turns any
//! input — valid or not, text or binary — into either a description or one located
//! [`Diagnostic`]. It is the first stage of the data flow: description → validated model
//! (`bragg-model`) → compiled plan → per-frame engine → CLI.
//!
//! This crate is **not** for checking physics or resolving names: a description that
//! parses may still reference an undefined fiber or carry a negative diameter. Those are
//! the model's job, and it reports them with the same [`Diagnostic`] type.

mod acquisition;
mod diagnostic;
mod located;
mod types;

pub use acquisition::{Acquisition, ChannelAssignment, PeakWindow};
pub use diagnostic::{Diagnostic, Location, Severity};
pub use types::*;

/// The `$schema` reference shipped sensors put on their first line, relative to `sensors/`.
pub const SCHEMA_FILE_NAME: &str = "sensor.schema.json";

/// Parse a sensor description from the bytes of a YAML file.
///
/// Never panics: empty input, binary data, invalid UTF-8, alias bombs, deep nesting and
/// duplicate keys all come back as a [`Diagnostic`] with a line and column where the
/// parser knows one.
pub fn parse(bytes: &[u8]) -> Result<SensorDescription, Diagnostic> {
    let text = match std::str::from_utf8(bytes) {
        Ok(text) => text,
        Err(err) => {
            let location = Location::from_index(bytes, err.valid_up_to());
            return Err(Diagnostic::error(
                "",
                "the file is not UTF-8 text",
                Some("a sensor description is a YAML text file; is this the right file?"),
            )
            .at(location));
        }
    };
    let only_comments = text.lines().all(|line| {
        let line = line.trim();
        line.is_empty() || line.starts_with('#')
    });
    if only_comments {
        let what = if text.trim().is_empty() {
            "the file is empty"
        } else {
            "the file has only comments"
        };
        return Err(Diagnostic::error(
            "",
            what,
            Some(
                "expected a sensor description: a mapping with `name`, `sensor_length_mm`, `optics`, `cross_section`, `fibers`, `nodes` and `manipulator`",
            ),
        ));
    }
    serde_yaml_ng::from_str(text).map_err(|err| diagnostic::from_yaml_error(&err))
}

/// The JSON schema of [`SensorDescription`] (draft 2020-12), pretty-printed with a
/// trailing newline: exactly what `bragg schema` writes to `schemas/`.
pub fn schema_json() -> String {
    let schema = schemars::schema_for!(SensorDescription);
    let mut text = serde_json::to_string_pretty(&schema)
        .unwrap_or_else(|err| unreachable!("a JSON schema always serialises: {err}"));
    text.push('\n');
    text
}

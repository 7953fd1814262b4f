//! # bragg-desc — the sensor description language
//!
//! Plain serde types for a fiber Bragg grating shape sensor and its manipulator, as users
//! write them in YAML, the JSON schema generated from them, and a loader that turns any
//! input — valid or not, text or binary — into either a description or
//! [`Diagnostics`], every problem with its line and column. It is the first stage of the data flow: description → validated model
//! (`bragg-model`) → compiled plan → per-frame engine → CLI.
//!
//! This crate is **not** for checking physics or resolving names: a description that
//! parses may still reference an undefined fiber or carry a negative diameter. Those are
//! the model's job, and it reports them with the same [`Diagnostic`] type, placed through the [`SourceMap`]
//! kept from parsing.

mod acquisition;
mod de;
mod diagnostic;
mod located;
mod tree;
mod types;

use std::io::Read as _;
use std::path::Path;
use std::sync::Arc;

use serde::Deserialize as _;

pub use acquisition::{Acquisition, ChannelAssignment, PeakWindow};
pub use diagnostic::{Diagnostic, Diagnostics, Location, Severity};
pub use tree::{MAX_EXPANDED_NODES, MAX_FILE_BYTES, MAX_NESTING_DEPTH};
pub use types::*;

/// The `$schema` reference shipped sensors put on their first line, relative to `sensors/`.
pub const SCHEMA_FILE_NAME: &str = "sensor.schema.json";

/// A parsed description with the map from its field paths to their places in the text.
#[derive(Debug)]
pub struct Parsed {
    /// The description.
    pub description: SensorDescription,
    /// Where each field is.
    pub source: SourceMap,
}

/// The located tree of a parsed file: field path → line and column, and the text.
#[derive(Debug)]
pub struct SourceMap {
    tree: tree::Tree,
    text: Arc<str>,
}

impl SourceMap {
    /// Where the field at `path` (`nodes[1].lever_arms.cores[0].radius_mm`) is written:
    /// its value's first character; for a field the file leaves out, the mapping that
    /// lacks it (the deepest part of the path that is there).
    pub fn locate(&self, path: &str) -> Location {
        let (id, _) = self.tree.lookup(path);
        tree::Locator::new(&self.text).location(self.tree.nodes[id].start)
    }

    /// Give every diagnostic without a place the place of its field path.
    pub fn locate_all(&self, diagnostics: &mut [Diagnostic]) {
        let locator = tree::Locator::new(&self.text);
        for d in diagnostics.iter_mut().filter(|d| d.location.is_none()) {
            let (id, _) = self.tree.lookup(&d.path);
            d.location = Some(locator.location(self.tree.nodes[id].start));
        }
    }

    /// The file's text.
    pub fn text(&self) -> &Arc<str> {
        &self.text
    }
}

/// Read a description file, refusing one larger than [`MAX_FILE_BYTES`] before reading it
/// (and, for a pipe or device whose size is unknown, after reading one byte more).
pub fn read_file(path: &Path) -> Result<Vec<u8>, Diagnostics> {
    let cannot = |err: std::io::Error| {
        Diagnostics::single(
            Diagnostic::error(
                "",
                format!("cannot read the file: {err}"),
                Some("check the path"),
            ),
            None,
        )
    };
    let file = std::fs::File::open(path).map_err(cannot)?;
    if let Ok(meta) = file.metadata()
        && meta.is_file()
        && meta.len() > MAX_FILE_BYTES
    {
        return Err(Diagnostics::single(too_large(meta.len()), None));
    }
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(Diagnostics::single(too_large(bytes.len() as u64), None));
    }
    Ok(bytes)
}

fn too_large(len: u64) -> Diagnostic {
    let more = if len > MAX_FILE_BYTES {
        "more than "
    } else {
        ""
    };
    Diagnostic::error(
        "",
        format!(
            "the file is {more}{len} bytes; a description may have at most {MAX_FILE_BYTES} bytes (16 MiB)"
        ),
        Some(
            "a sensor description is a YAML text file of a few kilobytes; is this the right file?",
        ),
    )
}

/// Parse a sensor description from the bytes of a YAML file.
///
/// Never panics: empty input, binary data, invalid UTF-8, alias bombs, deep nesting and
/// duplicate keys all come back as [`Diagnostics`], each with its line and column.
pub fn parse(bytes: &[u8]) -> Result<SensorDescription, Diagnostics> {
    parse_located(bytes).map(|p| p.description)
}

/// Parse a description and keep the map of its field paths to their places (for placing
/// later diagnostics, such as the validator's).
///
/// Reported at once: every duplicate key (at the duplicate, naming the first), every
/// unknown field, and the first other type error; or, for a file that is not YAML, the
/// duplicate keys before the first syntax error and that error (the parser stops there).
pub fn parse_located(bytes: &[u8]) -> Result<Parsed, Diagnostics> {
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(Diagnostics::single(too_large(bytes.len() as u64), None));
    }
    let text = match std::str::from_utf8(bytes) {
        Ok(text) => text,
        Err(err) => {
            let location = Location::from_index(bytes, err.valid_up_to());
            return Err(Diagnostics::single(
                Diagnostic::error(
                    "",
                    "the file is not UTF-8 text",
                    Some("a sensor description is a YAML text file; is this the right file?"),
                )
                .at(location),
                None,
            ));
        }
    };
    let shared: Arc<str> = Arc::from(text);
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
        return Err(Diagnostics::single(
            Diagnostic::error(
                "",
                what,
                Some(
                    "expected a sensor description: a mapping with `name`, `sensor_length_mm`, `optics`, `cross_section`, `fibers`, `nodes` and `manipulator`",
                ),
            ),
            Some(shared),
        ));
    }
    let locator = tree::Locator::new(text);
    let (mut tree, problems) = match tree::build(text) {
        Ok(built) => built,
        Err(problems) => {
            let items = problems
                .into_iter()
                .map(|p| p.into_diagnostic(&locator))
                .collect();
            return Err(Diagnostics::new(items, Some(shared)));
        }
    };
    let mut items: Vec<Diagnostic> = problems
        .into_iter()
        .map(|p| p.into_diagnostic(&locator))
        .collect();
    // Unknown fields are reported and dropped, and the rest read again, so that all of
    // them come out at once; any other error stops (serde cannot go on past it).
    const MAX_ROUNDS: usize = 64;
    let mut description = None;
    for _ in 0..MAX_ROUNDS {
        let de = de::De {
            tree: &tree,
            node: tree.root,
            path: String::new(),
        };
        match SensorDescription::deserialize(de) {
            Ok(d) => {
                description = Some(d);
                break;
            }
            Err(err) => {
                let (node, path) = err.place.clone().unwrap_or((tree.root, String::new()));
                let mut d = Diagnostic::error(path, err.message.clone(), err.hint)
                    .at(locator.location(tree.nodes[node].start));
                d.hint = err.hint.map(str::to_owned);
                items.push(d);
                let unknown_key = matches!(err.found, de::Found::Key(_)) && tree.remove_key(node);
                if !unknown_key {
                    break;
                }
            }
        }
    }
    match description {
        Some(description) if items.is_empty() => Ok(Parsed {
            description,
            source: SourceMap { tree, text: shared },
        }),
        _ => Err(Diagnostics::new(items, Some(shared))),
    }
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

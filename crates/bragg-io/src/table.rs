//! A small table read whole, every row required good: a calibration jig and the like.
//!
//! The same line-bounded reading and header check as the frame CSV ([`LineReader`],
//! [`Fields`], [`Columns::from_fields_with`]), for files where one bad row makes the
//! whole file unusable: the first bad row is the error, with its line number. Values of
//! the wanted columns must be finite numbers; the named extra columns come back as text
//! (empty: `None`) for the caller to interpret. At most [`MAX_TABLE_ROWS`] data rows.

use std::io::BufRead;

use crate::frames::{Columns, and_list};
use crate::lines::{Line, LineReader, MAX_LINE_BYTES};
use crate::split::Fields;
use crate::text::excerpt;

/// The most data rows a table may have: a jig of a million trials is far beyond any
/// calibration, and the table is held in memory.
pub const MAX_TABLE_ROWS: usize = 1_000_000;

/// Why a table cannot be used: the line (when one is at fault) and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TableError {
    /// 1-based line number of the bad line, if the error is at one.
    pub line: Option<u64>,
    /// What is wrong (input quoted in bounded excerpts).
    pub message: String,
}

impl std::fmt::Display for TableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(line) => write!(f, "line {line}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for TableError {}

/// One data row.
#[derive(Debug, Clone, PartialEq)]
pub struct TableRow {
    /// 1-based line number.
    pub line: u64,
    /// The wanted columns' values, in wanted order.
    pub values: Vec<f64>,
    /// The extra columns' text, in the order of the `extras` asked for; `None` when the
    /// header has no such column or the field is empty.
    pub extras: Vec<Option<String>>,
}

/// A table: its header's layout and its rows.
#[derive(Debug, Clone)]
pub struct Table {
    /// The header's layout.
    pub columns: Columns,
    /// The data rows, in file order (blank lines skipped).
    pub rows: Vec<TableRow>,
}

/// Read a whole table with the `wanted` numeric columns and the optional `extras`.
///
/// # Errors
/// An empty input, a bad header (duplicate, unknown or missing column), the first bad
/// line (unclosed quote, too long, cut short, wrong field count, a value that is not a
/// finite number), no data rows, more than [`MAX_TABLE_ROWS`], or a read error.
pub fn read_table(
    reader: impl BufRead,
    wanted: &[String],
    extras: &[&str],
) -> Result<Table, TableError> {
    let fail = |line: Option<u64>, message: String| Err(TableError { line, message });
    let mut lines = LineReader::with_limit(reader, MAX_LINE_BYTES);
    let mut fields = Fields::new();
    let mut columns: Option<Columns> = None;
    let mut rows = Vec::new();
    let expected = || {
        let names: Vec<&str> = wanted.iter().map(String::as_str).collect();
        let mut text = and_list(&names);
        if !extras.is_empty() {
            text.push_str(" and optionally ");
            text.push_str(&and_list(extras));
        }
        text
    };
    loop {
        let (n, line) = match lines.next_line() {
            Ok(Some(l)) => l,
            Ok(None) => break,
            Err(e) => return fail(None, format!("read error: {e}")),
        };
        let (bytes, truncated) = match line {
            Line::Complete([]) => continue,
            Line::Truncated([]) => break,
            Line::Complete(b) => (b, false),
            Line::Truncated(b) => (b, true),
            Line::TooLong { bytes } => {
                return fail(
                    Some(n),
                    format!(
                        "the line is {bytes} bytes long, over the limit of {MAX_LINE_BYTES} bytes"
                    ),
                );
            }
        };
        let Some(layout) = &columns else {
            // The header; without its newline it is still a header.
            let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
            if let Err(e) = fields.split(bytes) {
                return fail(Some(n), format!("cannot read the header row: {e}"));
            }
            let layout =
                Columns::from_fields_with(&fields, wanted, extras).map_err(|e| TableError {
                    line: Some(n),
                    message: e.0,
                })?;
            columns = Some(layout);
            continue;
        };
        if truncated {
            return fail(
                Some(n),
                "the last line has no line end: it was cut short (a writer stopped mid-row?)"
                    .to_owned(),
            );
        }
        if rows.len() == MAX_TABLE_ROWS {
            return fail(Some(n), format!("more than {MAX_TABLE_ROWS} data rows"));
        }
        if let Err(e) = fields.split(bytes) {
            return fail(Some(n), e.to_string());
        }
        let names = layout.names();
        if fields.len() != names.len() {
            return fail(
                Some(n),
                format!("expected {} fields, found {}", names.len(), fields.len()),
            );
        }
        let text_of = |f: usize| -> Result<&str, TableError> {
            std::str::from_utf8(fields.get(f).unwrap_or_default()).map_err(|_| TableError {
                line: Some(n),
                message: format!("column `{}`: the value is not valid UTF-8 text", names[f]),
            })
        };
        let mut values = Vec::with_capacity(wanted.len());
        for &f in layout.fields_of_columns() {
            let text = text_of(f)?;
            let name = &names[f];
            if text.is_empty() {
                return fail(Some(n), format!("column `{name}`: empty value"));
            }
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => values.push(v),
                _ => {
                    return fail(
                        Some(n),
                        format!(
                            "column `{name}`: `{}` is not a finite number",
                            excerpt(text.as_bytes())
                        ),
                    );
                }
            }
        }
        let mut extra = Vec::with_capacity(extras.len());
        for name in extras {
            extra.push(match layout.extra(name) {
                None => None,
                Some(f) => Some(text_of(f)?)
                    .filter(|t| !t.is_empty())
                    .map(str::to_owned),
            });
        }
        rows.push(TableRow {
            line: n,
            values,
            extras: extra,
        });
    }
    let Some(columns) = columns else {
        return fail(
            None,
            format!(
                "the file is empty; expected a header row with {}",
                expected()
            ),
        );
    };
    if rows.is_empty() {
        return fail(None, "no data rows".to_owned());
    }
    Ok(Table { columns, rows })
}

//! The frame CSV: a header naming the grating columns (and optionally `frame` and
//! `time_s`), then one row of wavelengths per line.
//!
//! Every line is read and split on its own ([`LineReader`], [`Fields`]): a bad line —
//! an unclosed quote, a line over [`MAX_LINE_BYTES`](crate::MAX_LINE_BYTES), a value
//! that is not a number, a last line cut short — is one [`Row`] with an error, its true
//! line number and its own frame id (or none), and the next line is read as if nothing
//! had happened. Blank lines are skipped (they are not data rows).
//!
//! Frame ids: with a `frame` column, the id is that field. The first non-empty id fixes
//! the type for the stream: if it is an integer exactly as `i64` prints it (`42`, `-7`)
//! every id must be one ([`FrameId::Integer`]; a row whose id is not is an error record
//! without an id), otherwise every id is text ([`FrameId::Text`], `"42"` included). An
//! empty field is [`FrameId::None`]. Without a `frame` column a row's id is its 0-based
//! data-row index ([`FrameId::Index`]), for good and bad rows alike.
//!
//! `time_s`: a finite number, written back verbatim when it is already a JSON number
//! (`12.5`, `1e3`), else as the shortest form of its value (`+1` → `1`, `.5` → `0.5`); a
//! value that is not a finite number makes the row an error record; an empty field means
//! no time.

use std::collections::HashMap;
use std::io::BufRead;

use serde::Serialize;
use serde_json::value::RawValue;

use crate::lines::{Line, LineReader, MAX_LINE_BYTES};
use crate::split::Fields;
use crate::text::{canonical_integer, excerpt, is_json_number};

/// A frame's id, as it came in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FrameId {
    /// The 0-based data-row index, in a file without a `frame` column.
    Index(usize),
    /// An integer id, in a stream whose ids are integers.
    Integer(i64),
    /// A text id, in a stream whose ids are text.
    Text(String),
    /// No id: an empty `frame` field, or a line whose fields could not be read.
    None,
}

impl Serialize for FrameId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            FrameId::Index(i) => s.serialize_u64(*i as u64),
            FrameId::Integer(i) => s.serialize_i64(*i),
            FrameId::Text(t) => s.serialize_str(t),
            FrameId::None => s.serialize_none(),
        }
    }
}

impl std::fmt::Display for FrameId {
    /// The id as the frame file spells it (empty for [`FrameId::None`]).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FrameId::Index(i) => write!(f, "{i}"),
            FrameId::Integer(i) => write!(f, "{i}"),
            FrameId::Text(t) => f.write_str(t),
            FrameId::None => Ok(()),
        }
    }
}

/// A `time_s` value: JSON-number text that reads back as the input's value.
#[derive(Debug, Clone)]
pub struct TimeS(Box<RawValue>);

impl TimeS {
    /// The text written out.
    pub fn as_str(&self) -> &str {
        self.0.get()
    }

    /// The value, s.
    pub fn value(&self) -> f64 {
        self.as_str().parse().unwrap_or(f64::NAN)
    }

    /// A time from its value (written in the shortest text that reads back exactly);
    /// `None` when not finite.
    pub fn from_seconds(value: f64) -> Option<TimeS> {
        if !value.is_finite() {
            return None;
        }
        serde_json::to_string(&value)
            .ok()
            .and_then(|json| RawValue::from_string(json).ok())
            .map(TimeS)
    }

    fn parse(text: &str) -> Option<TimeS> {
        let value: f64 = text.parse().ok().filter(|v: &f64| v.is_finite())?;
        let json = if is_json_number(text) {
            text.to_owned()
        } else {
            serde_json::to_string(&value).ok()?
        };
        RawValue::from_string(json).ok().map(TimeS)
    }
}

impl Serialize for TimeS {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

/// The columns of an interrogator's own fields, written by `bragg reconstruct --record`
/// and passed through on replay: its timestamp (s), its serial number (text) and its
/// acquisition counter (a non-negative integer). They come all three together.
pub const STAMP_COLUMNS: [&str; 3] = [
    "interrogator_timestamp_s",
    "interrogator_serial",
    "interrogator_counter",
];

/// An interrogator's own fields of one frame.
#[derive(Debug, Clone)]
pub struct Stamp {
    /// The interrogator's timestamp, s.
    pub timestamp_s: TimeS,
    /// Its serial number, as it reports it.
    pub serial: String,
    /// Its acquisition counter (unwrapped: it never goes back).
    pub counter: u64,
}

/// Why a row was rejected (its error record's message; input is quoted in bounded
/// excerpts).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RowError(pub String);

impl std::fmt::Display for RowError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Why the header is unusable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HeaderError(pub String);

impl std::fmt::Display for HeaderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for HeaderError {}

/// The layout of a frame file: which field feeds which wanted column.
#[derive(Debug, Clone)]
pub struct Columns {
    field_of_column: Vec<usize>,
    names: Vec<String>,
    frame: Option<usize>,
    time: Option<usize>,
    stamp: Option<[usize; 3]>,
    extras: Vec<(String, usize)>,
}

impl Columns {
    /// Check a header: every wanted column present once, only `frame`, `time_s` and the
    /// [`STAMP_COLUMNS`] besides.
    ///
    /// # Errors
    /// A duplicate, unknown or missing column, or a name that is not UTF-8.
    pub fn from_fields(fields: &Fields, wanted: &[String]) -> Result<Columns, HeaderError> {
        let mut extras = vec!["frame", "time_s"];
        extras.extend(STAMP_COLUMNS);
        Columns::from_fields_with(fields, wanted, &extras)
    }

    /// Check a header: every wanted column present once, only the `extras` besides (each
    /// at most once, any of them may be absent). `frame` and `time_s` are the frame id
    /// and time when they are among the extras.
    ///
    /// # Errors
    /// A duplicate, unknown or missing column, or a name that is not UTF-8.
    pub fn from_fields_with(
        fields: &Fields,
        wanted: &[String],
        extras: &[&str],
    ) -> Result<Columns, HeaderError> {
        let err = |m: String| Err(HeaderError(m));
        let index: HashMap<&str, usize> = wanted
            .iter()
            .enumerate()
            .map(|(i, c)| (c.as_str(), i))
            .collect();
        let mut field_of_column = vec![usize::MAX; wanted.len()];
        let mut extra_fields = Vec::new();
        let mut names = Vec::with_capacity(fields.len());
        let mut seen: HashMap<String, usize> = HashMap::new();
        for (f, bytes) in fields.iter().enumerate() {
            let Ok(name) = std::str::from_utf8(bytes) else {
                return err(format!(
                    "cannot read the header row: field {} (`{}`) is not valid UTF-8 text",
                    f + 1,
                    excerpt(bytes)
                ));
            };
            if let Some(&first) = seen.get(name) {
                return err(format!(
                    "column `{}` appears twice in the header (fields {} and {})",
                    excerpt(bytes),
                    first + 1,
                    f + 1
                ));
            }
            seen.insert(name.to_owned(), f);
            if extras.contains(&name) {
                extra_fields.push((name.to_owned(), f));
            } else {
                match index.get(name) {
                    Some(&c) => field_of_column[c] = f,
                    None => {
                        let optional = and_list(extras);
                        return err(format!(
                            "unknown column `{}` (field {}); expected the grating columns {}{}",
                            excerpt(bytes),
                            f + 1,
                            wanted.join(", "),
                            if optional.is_empty() {
                                String::new()
                            } else {
                                format!(" and optionally {optional}")
                            }
                        ));
                    }
                }
            }
            names.push(name.to_owned());
        }
        let missing: Vec<&str> = wanted
            .iter()
            .zip(&field_of_column)
            .filter(|&(_, &f)| f == usize::MAX)
            .map(|(c, _)| c.as_str())
            .collect();
        if !missing.is_empty() {
            return err(format!(
                "missing grating column{} {}; a frame needs one wavelength per grating",
                if missing.len() == 1 { "" } else { "s" },
                missing.join(", ")
            ));
        }
        let find = |name: &str| {
            extra_fields
                .iter()
                .find(|(n, _)| n == name)
                .map(|&(_, f)| f)
        };
        let stamp = match STAMP_COLUMNS.map(&find) {
            [Some(a), Some(b), Some(c)] => Some([a, b, c]),
            [None, None, None] => None,
            _ => {
                return err(format!(
                    "the interrogator columns {} come all three together or not at all",
                    STAMP_COLUMNS.join(", ")
                ));
            }
        };
        Ok(Columns {
            field_of_column,
            names,
            frame: find("frame"),
            time: find("time_s"),
            stamp,
            extras: extra_fields,
        })
    }

    /// The field of an extra column, when the header has it.
    pub fn extra(&self, name: &str) -> Option<usize> {
        self.extras.iter().find(|(n, _)| n == name).map(|&(_, f)| f)
    }

    /// The field of each wanted column, in wanted order.
    pub fn fields_of_columns(&self) -> &[usize] {
        &self.field_of_column
    }

    /// The header's names, by field.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Has the file a `frame` column?
    pub fn has_frame(&self) -> bool {
        self.frame.is_some()
    }

    /// Has the file a `time_s` column?
    pub fn has_time(&self) -> bool {
        self.time.is_some()
    }
}

/// `a`, `` `a` and `b` ``, `` `a`, `b` and `c` ``.
pub(crate) fn and_list(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    match quoted.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
    }
}

/// One data row (or one bad line).
#[derive(Debug, Clone)]
pub struct Row {
    /// 1-based line number in the input.
    pub line: u64,
    /// 0-based data-row index (blank lines are not data rows).
    pub index: usize,
    /// The row's own id ([`FrameId::None`] when it has none or it could not be read).
    pub id: FrameId,
    /// `time_s`, when the file has one and the field is not empty.
    pub time: Option<TimeS>,
    /// The interrogator's fields ([`STAMP_COLUMNS`]), when the file has them and they
    /// are not empty.
    pub stamp: Option<Stamp>,
    /// `Ok` when the wavelengths were written to the caller's slice.
    pub outcome: Result<(), RowError>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum IdKind {
    Integer,
    Text,
}

/// Rows of a frame CSV, one per line, as the lines arrive.
#[derive(Debug)]
pub struct FrameReader<R> {
    lines: LineReader<R>,
    fields: Fields,
    columns: Columns,
    limit: usize,
    index: usize,
    id_kind: Option<IdKind>,
    failed: bool,
}

impl<R: BufRead> FrameReader<R> {
    /// Read the header (the first non-blank line) for these wanted columns, lines of at
    /// most [`MAX_LINE_BYTES`].
    ///
    /// # Errors
    /// An empty input, an unreadable or unsplittable header, a wrong set of columns.
    pub fn new(reader: R, wanted: &[String]) -> Result<FrameReader<R>, HeaderError> {
        FrameReader::with_limit(reader, wanted, MAX_LINE_BYTES)
    }

    /// [`FrameReader::new`] with another line limit.
    ///
    /// # Errors
    /// As [`FrameReader::new`].
    pub fn with_limit(
        reader: R,
        wanted: &[String],
        limit: usize,
    ) -> Result<FrameReader<R>, HeaderError> {
        let mut lines = LineReader::with_limit(reader, limit);
        let mut fields = Fields::new();
        let empty = || {
            HeaderError(format!(
                "the input is empty; expected a header row with the grating columns {}",
                wanted.join(", ")
            ))
        };
        loop {
            let (n, line) = lines
                .next_line()
                .map_err(|e| HeaderError(format!("cannot read the header row: {e}")))?
                .ok_or_else(empty)?;
            let bytes = match line {
                Line::Complete([]) => continue,
                Line::Truncated([]) => return Err(empty()),
                // A header alone without its newline is still a header.
                Line::Complete(b) | Line::Truncated(b) => b,
                Line::TooLong { bytes } => {
                    return Err(HeaderError(format!(
                        "line {n}: the header row is {bytes} bytes long, over the limit of {limit} bytes"
                    )));
                }
            };
            let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
            fields
                .split(bytes)
                .map_err(|e| HeaderError(format!("cannot read the header row: {e}")))?;
            let columns = Columns::from_fields(&fields, wanted)?;
            return Ok(FrameReader {
                lines,
                fields,
                columns,
                limit,
                index: 0,
                id_kind: None,
                failed: false,
            });
        }
    }

    /// The header's layout.
    pub fn columns(&self) -> &Columns {
        &self.columns
    }

    /// The next row; on success its wavelengths are in `out` (wanted-column order,
    /// `out.len()` = the number of wanted columns). `None` at the end of the input or
    /// after a read error (which is returned once, as a row).
    pub fn next_row(&mut self, out: &mut [f64]) -> Option<Row> {
        if self.failed {
            return None;
        }
        loop {
            let (line, split) = match self.lines.next_line() {
                Ok(None) => return None,
                Err(e) => {
                    self.failed = true;
                    let line = self.lines.line_number() + 1;
                    return Some(self.bad_row(line, RowError(format!("read error: {e}"))));
                }
                Ok(Some((n, Line::TooLong { bytes }))) => {
                    let message = RowError(format!(
                        "the line is {bytes} bytes long, over the limit of {} bytes; skipped",
                        self.limit
                    ));
                    return Some(self.bad_row(n, message));
                }
                Ok(Some((_, Line::Complete([])))) => continue,
                // `Ok(truncated)` when the line was split.
                Ok(Some((n, Line::Complete(b)))) => (n, self.fields.split(b).map(|()| false)),
                Ok(Some((n, Line::Truncated(b)))) => (n, self.fields.split(b).map(|()| true)),
            };
            return Some(match split {
                Ok(truncated) => self.parse_row(line, truncated, out),
                Err(e) => self.bad_row(line, RowError(e.to_string())),
            });
        }
    }

    fn no_id(&self, index: usize) -> FrameId {
        if self.columns.frame.is_some() {
            FrameId::None
        } else {
            FrameId::Index(index)
        }
    }

    fn bad_row(&mut self, line: u64, message: RowError) -> Row {
        let index = self.index;
        self.index += 1;
        Row {
            line,
            index,
            id: self.no_id(index),
            time: None,
            stamp: None,
            outcome: Err(message),
        }
    }

    fn parse_row(&mut self, line: u64, truncated: bool, out: &mut [f64]) -> Row {
        let index = self.index;
        self.index += 1;
        let mut row = Row {
            line,
            index,
            id: self.no_id(index),
            time: None,
            stamp: None,
            outcome: Ok(()),
        };
        let fail = |mut row: Row, message: String| {
            row.outcome = Err(RowError(message));
            row
        };
        // The id first, so that every error record below carries it.
        if let Some(f) = self.columns.frame {
            match self.fields.get(f).map(std::str::from_utf8) {
                None | Some(Ok("")) => {}
                Some(Err(_)) => {
                    return fail(
                        row,
                        "column `frame`: the value is not valid UTF-8 text".to_owned(),
                    );
                }
                Some(Ok(text)) => {
                    let integer = canonical_integer(text);
                    let kind = *self.id_kind.get_or_insert(if integer.is_some() {
                        IdKind::Integer
                    } else {
                        IdKind::Text
                    });
                    match (kind, integer) {
                        (IdKind::Integer, Some(n)) => row.id = FrameId::Integer(n),
                        (IdKind::Text, _) => row.id = FrameId::Text(text.to_owned()),
                        (IdKind::Integer, None) => {
                            let quoted = excerpt(text.as_bytes());
                            return fail(
                                row,
                                format!(
                                    "column `frame`: `{quoted}` is not an integer, but this stream's ids are (its first id was one)"
                                ),
                            );
                        }
                    }
                }
            }
        }
        if truncated {
            return fail(
                row,
                "the last line has no line end: it was cut short (a writer stopped mid-row?) and is not reconstructed".to_owned(),
            );
        }
        let names = &self.columns.names;
        if self.fields.len() != names.len() {
            let message = format!(
                "expected {} fields, found {}",
                names.len(),
                self.fields.len()
            );
            return fail(row, message);
        }
        let text_of = |f: usize| -> Result<&str, String> {
            let bytes = self.fields.get(f).unwrap_or_default();
            std::str::from_utf8(bytes)
                .map_err(|_| format!("column `{}`: the value is not valid UTF-8 text", names[f]))
        };
        if let Some(f) = self.columns.time {
            match text_of(f) {
                Err(m) => return fail(row, m),
                Ok("") => {}
                Ok(text) => match TimeS::parse(text) {
                    Some(t) => row.time = Some(t),
                    None => {
                        let message = format!(
                            "column `time_s`: `{}` is not a finite number",
                            excerpt(text.as_bytes())
                        );
                        return fail(row, message);
                    }
                },
            }
        }
        if let Some([t, s, c]) = self.columns.stamp {
            let texts = (text_of(t), text_of(s), text_of(c));
            match texts {
                (Err(m), _, _) | (_, Err(m), _) | (_, _, Err(m)) => return fail(row, m),
                (Ok(""), Ok(""), Ok("")) => {}
                (Ok(t), Ok(s), Ok(c)) => {
                    let timestamp = TimeS::parse(t);
                    let counter = canonical_integer(c).and_then(|n| u64::try_from(n).ok());
                    match (timestamp, counter) {
                        (Some(timestamp_s), Some(counter)) => {
                            row.stamp = Some(Stamp {
                                timestamp_s,
                                serial: s.to_owned(),
                                counter,
                            });
                        }
                        _ => {
                            let message = format!(
                                "columns {}: `{}`, `{}` are not a finite time and a non-negative integer",
                                STAMP_COLUMNS.join(", "),
                                excerpt(t.as_bytes()),
                                excerpt(c.as_bytes())
                            );
                            return fail(row, message);
                        }
                    }
                }
            }
        }
        for (c, &f) in self.columns.field_of_column.iter().enumerate() {
            let name = &names[f];
            let text = match text_of(f) {
                Ok(t) => t,
                Err(m) => return fail(row, m),
            };
            if text.is_empty() {
                return fail(row, format!("column `{name}`: empty value"));
            }
            let Ok(value) = text.parse::<f64>() else {
                let message = format!(
                    "column `{name}`: `{}` is not a number",
                    excerpt(text.as_bytes())
                );
                return fail(row, message);
            };
            if !value.is_finite() {
                let message = format!(
                    "column `{name}`: `{}` is not a finite number",
                    excerpt(text.as_bytes())
                );
                return fail(row, message);
            }
            if let Some(slot) = out.get_mut(c) {
                *slot = value;
            }
        }
        row
    }
}

/// The mean of the rows of a reference file, in wanted-column order. Any bad row makes
/// it unusable (the message names its line).
///
/// # Errors
/// The header's error, the first bad row as `line N: …`, or a file without data rows.
pub fn mean_rows(reader: impl BufRead, wanted: &[String]) -> Result<Vec<f64>, String> {
    let mut frames = FrameReader::new(reader, wanted).map_err(|e| e.0)?;
    let mut sum = vec![0.0; wanted.len()];
    let mut row = vec![0.0; wanted.len()];
    let mut count = 0usize;
    while let Some(r) = frames.next_row(&mut row) {
        if let Err(e) = r.outcome {
            return Err(format!("line {}: {e}", r.line));
        }
        for (s, v) in sum.iter_mut().zip(&row) {
            *s += v;
        }
        count += 1;
    }
    if count == 0 {
        return Err("no data rows; the reference is the mean of its rows".to_owned());
    }
    Ok(sum.into_iter().map(|s| s / count as f64).collect())
}

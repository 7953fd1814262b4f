//! Frame CSV input: header mapping, row parsing and reference files.

use std::collections::HashMap;
use std::io::{self, BufRead, Read};
use std::path::Path;

use bragg_compile::Plan;

use crate::reconstruct::{Fatal, FrameId};

/// A reader that hands out at most one input line per `read` and counts the lines.
///
/// The CSV reader only refills its buffer when it is empty, so right after it returns a
/// record, [`LineCounter::line`] is the line that record ended on — whatever the line
/// terminator (LF or CRLF) and however many blank lines (which the CSV reader skips)
/// came before it. The header is line 1.
#[derive(Debug)]
pub struct LineCounter<R> {
    inner: R,
    line: u64,
    at_line_start: bool,
}

impl<R: BufRead> LineCounter<R> {
    /// Count the lines of `inner`.
    pub fn new(inner: R) -> LineCounter<R> {
        LineCounter {
            inner,
            line: 0,
            at_line_start: true,
        }
    }

    /// The (1-based) line of the last byte handed out; 0 before the first.
    pub fn line(&self) -> u64 {
        self.line
    }
}

impl<R: BufRead> Read for LineCounter<R> {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        let buf = self.inner.fill_buf()?;
        if buf.is_empty() || out.is_empty() {
            return Ok(0);
        }
        let end = buf
            .iter()
            .position(|&b| b == b'\n')
            .map_or(buf.len(), |i| i + 1);
        let n = end.min(out.len());
        out[..n].copy_from_slice(&buf[..n]);
        if self.at_line_start {
            self.line += 1;
        }
        self.at_line_start = buf[n - 1] == b'\n';
        self.inner.consume(n);
        Ok(n)
    }
}

/// The line a record started on, given the line it ended on (quoted fields may hold
/// line breaks).
pub fn start_line(end_line: u64, record: &csv::ByteRecord) -> u64 {
    let breaks = record
        .iter()
        .map(|f| f.iter().filter(|&&b| b == b'\n').count() as u64)
        .sum::<u64>();
    end_line.saturating_sub(breaks).max(1)
}

/// Why one row was rejected (the message of its error record).
#[derive(Debug, Clone, PartialEq)]
pub struct RowError(pub String);

/// The layout of a frame file: which CSV field feeds which plan column.
#[derive(Debug)]
pub struct Columns {
    /// For each plan column, the CSV field index.
    field_of_column: Vec<usize>,
    /// Header names by field index.
    names: Vec<String>,
    frame: Option<usize>,
    time: Option<usize>,
}

impl Columns {
    /// Read and check the header: every grating column present once, only `frame` and
    /// `time_s` besides.
    pub fn from_header<R: Read>(csv: &mut csv::Reader<R>, plan: &Plan) -> Result<Columns, String> {
        let header = csv
            .headers()
            .map_err(|e| format!("cannot read the header row: {}", csv_error(&e).0))?
            .clone();
        if header.is_empty() || (header.len() == 1 && header[0].is_empty()) {
            return Err(format!(
                "the input is empty; expected a header row with the grating columns {}",
                plan.columns.join(", ")
            ));
        }
        let wanted: HashMap<&str, usize> = plan
            .columns
            .iter()
            .enumerate()
            .map(|(i, c)| (c.as_str(), i))
            .collect();
        let mut field_of_column = vec![usize::MAX; plan.columns.len()];
        let (mut frame, mut time) = (None, None);
        let mut seen: HashMap<&str, usize> = HashMap::new();
        for (f, name) in header.iter().enumerate() {
            if let Some(&first) = seen.get(name) {
                return Err(format!(
                    "column `{name}` appears twice in the header (fields {} and {})",
                    first + 1,
                    f + 1
                ));
            }
            seen.insert(name, f);
            match name {
                "frame" => frame = Some(f),
                "time_s" => time = Some(f),
                _ => match wanted.get(name) {
                    Some(&c) => field_of_column[c] = f,
                    None => {
                        return Err(format!(
                            "unknown column `{name}` (field {}); expected the grating columns {} and optionally `frame` and `time_s`",
                            f + 1,
                            plan.columns.join(", ")
                        ));
                    }
                },
            }
        }
        let missing: Vec<&str> = plan
            .columns
            .iter()
            .zip(&field_of_column)
            .filter(|&(_, &f)| f == usize::MAX)
            .map(|(c, _)| c.as_str())
            .collect();
        if !missing.is_empty() {
            return Err(format!(
                "missing grating column{} {}; a frame needs one wavelength per grating",
                if missing.len() == 1 { "" } else { "s" },
                missing.join(", ")
            ));
        }
        Ok(Columns {
            field_of_column,
            names: header.iter().map(str::to_owned).collect(),
            frame,
            time,
        })
    }

    /// The frame id of a record.
    pub fn frame_id(&self, record: &csv::StringRecord, index: usize) -> FrameId {
        match self.frame.and_then(|f| record.get(f)) {
            None | Some("") => FrameId::Index(index),
            Some(text) => text
                .parse::<i64>()
                .map_or_else(|_| FrameId::Text(text.to_owned()), FrameId::Integer),
        }
    }

    /// The frame id of a record that is not valid UTF-8 text (the `frame` field may still
    /// be).
    pub fn frame_id_bytes(&self, record: &csv::ByteRecord, index: usize) -> FrameId {
        match self.frame.and_then(|f| record.get(f)) {
            Some(bytes) => match std::str::from_utf8(bytes) {
                Ok("") | Err(_) => FrameId::Index(index),
                Ok(text) => text
                    .parse::<i64>()
                    .map_or_else(|_| FrameId::Text(text.to_owned()), FrameId::Integer),
            },
            None => FrameId::Index(index),
        }
    }

    /// The message for a row that is not valid UTF-8 text, naming the column.
    pub fn utf8_error(&self, e: &csv::FromUtf8Error) -> RowError {
        let field = e.utf8_error().field();
        RowError(match self.names.get(field) {
            Some(name) => format!("column `{name}`: the value is not valid UTF-8 text"),
            None => format!("field {}: the value is not valid UTF-8 text", field + 1),
        })
    }

    /// The `time_s` value of a record, if present and numeric.
    pub fn time(&self, record: &csv::StringRecord) -> Option<f64> {
        self.time
            .and_then(|f| record.get(f))
            .and_then(|t| t.parse::<f64>().ok())
            .filter(|t| t.is_finite())
    }

    /// Parse the wavelengths of a record into `out` (plan column order).
    pub fn parse(&self, record: &csv::StringRecord, out: &mut [f64]) -> Result<(), RowError> {
        if record.len() != self.names.len() {
            return Err(RowError(format!(
                "expected {} fields, found {}",
                self.names.len(),
                record.len()
            )));
        }
        for (c, &f) in self.field_of_column.iter().enumerate() {
            let text = record.get(f).unwrap_or("");
            let name = &self.names[f];
            if text.is_empty() {
                return Err(RowError(format!("column `{name}`: empty value")));
            }
            let value: f64 = text
                .parse()
                .map_err(|_| RowError(format!("column `{name}`: `{text}` is not a number")))?;
            if !value.is_finite() {
                return Err(RowError(format!(
                    "column `{name}`: `{text}` is not a finite number"
                )));
            }
            out[c] = value;
        }
        Ok(())
    }
}

/// A readable message for a CSV error.
pub fn csv_error(e: &csv::Error) -> RowError {
    RowError(match e.kind() {
        csv::ErrorKind::Utf8 { .. } => "the row is not valid UTF-8 text".to_owned(),
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("expected {expected_len} fields, found {len}"),
        csv::ErrorKind::Io(io) => format!("read error: {io}"),
        _ => e.to_string(),
    })
}

/// The mean of the rows of a reference file, in plan column order. Any bad row makes the
/// reference unusable (a fatal error naming the line).
pub fn mean_reference(path: &Path, plan: &Plan) -> Result<Vec<f64>, Fatal> {
    let where_ = path.display();
    let file =
        std::fs::File::open(path).map_err(|e| Fatal(format!("cannot read {where_}: {e}")))?;
    let mut csv = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(LineCounter::new(std::io::BufReader::new(file)));
    let columns =
        Columns::from_header(&mut csv, plan).map_err(|e| Fatal(format!("{where_}: {e}")))?;
    let mut sum = vec![0.0; plan.columns.len()];
    let mut row = vec![0.0; plan.columns.len()];
    let mut record = csv::StringRecord::new();
    let mut count = 0usize;
    loop {
        match csv.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                let line = csv.get_ref().line();
                return Err(Fatal(format!("{where_}: line {line}: {}", csv_error(&e).0)));
            }
        }
        let line = start_line(csv.get_ref().line(), record.as_byte_record());
        columns
            .parse(&record, &mut row)
            .map_err(|e| Fatal(format!("{where_}: line {line}: {}", e.0)))?;
        for (s, v) in sum.iter_mut().zip(&row) {
            *s += v;
        }
        count += 1;
    }
    if count == 0 {
        return Err(Fatal(format!(
            "{where_}: no data rows; the reference is the mean of its rows"
        )));
    }
    Ok(sum.into_iter().map(|s| s / count as f64).collect())
}

//! Frame CSV input: header mapping, row parsing and reference files.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use bragg_compile::Plan;

use crate::reconstruct::{Fatal, FrameId};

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
        .from_reader(std::io::BufReader::new(file));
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
            Err(e) => return Err(Fatal(format!("{where_}: {}", csv_error(&e).0))),
        }
        let line = record.position().map_or(0, csv::Position::line);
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

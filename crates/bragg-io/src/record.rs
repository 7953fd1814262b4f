//! The raw record of a live session (`--record`): an ordinary frames CSV with the
//! interrogator's time fields, so that reading it back reproduces the session.

use std::fmt::Write as _;

use crate::frames::{FrameId, STAMP_COLUMNS, Stamp, TimeS};

/// The record's header: `frame,time_s`, the [`STAMP_COLUMNS`], then `columns`, with its
/// newline.
pub fn record_header(columns: &[String]) -> String {
    let mut header = String::from("frame,time_s");
    for c in STAMP_COLUMNS
        .iter()
        .copied()
        .chain(columns.iter().map(String::as_str))
    {
        header.push(',');
        header.push_str(c);
    }
    header.push('\n');
    header
}

/// Append one record row (with its newline) to `line`: the frame id, its time, the stamp
/// (empty fields without one) and the wavelengths in shortest round-trip decimals (empty
/// fields for a frame that carried none).
pub fn record_row(
    line: &mut String,
    id: &FrameId,
    time: Option<&TimeS>,
    stamp: Option<&Stamp>,
    values: Option<&[f64]>,
    columns: usize,
) {
    let _ = write!(line, "{id},{}", time.map_or("", TimeS::as_str));
    match stamp {
        Some(s) => {
            let _ = write!(
                line,
                ",{},{},{}",
                s.timestamp_s.as_str(),
                csv_text(&s.serial),
                s.counter
            );
        }
        None => line.push_str(",,,"),
    }
    for c in 0..columns {
        match values {
            Some(v) => {
                let _ = write!(line, ",{}", v[c]);
            }
            None => line.push(','),
        }
    }
    line.push('\n');
}

/// A CSV field: quoted (quotes doubled) when it holds a separator, quote or line end.
fn csv_text(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

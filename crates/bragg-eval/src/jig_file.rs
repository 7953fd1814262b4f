//! The jig CSV of `bragg calibrate`: bytes to a [`Jig`].
//!
//! One row per trial: `groove_deg` (the groove's whole bend angle, signed: + bends toward
//! positive deflection), `arc_length_mm` (35 in the paper), optionally `direction_deg`
//! (the bending direction in the sensor frame, default 0) and `trial` (ignored), and one
//! column per grating `<fiber id>.<node id>` in nm, in any order ([`Jig::columns`]).
//! Trials at one groove (same angle, arc length and direction) are averaged. Read with
//! [`bragg_io::read_table`]: line-bounded, the first bad line is the error.

use std::io::BufRead;

use bragg_calibrate::{Groove, Jig};
use bragg_model::Sensor;

/// The jig's columns besides the gratings.
pub const JIG_EXTRAS: [&str; 4] = ["groove_deg", "arc_length_mm", "direction_deg", "trial"];

/// A jig read from its file.
#[derive(Debug, Clone)]
pub struct JigFile {
    /// The observations, trials averaged.
    pub jig: Jig,
    /// Data rows read (trials).
    pub rows: usize,
}

/// Why a jig file is unusable: the line at fault (if any) and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JigFileError {
    /// 1-based line number, if the error is at one line.
    pub line: Option<u64>,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for JigFileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(line) => write!(f, "line {line}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for JigFileError {}

fn at(line: u64, message: String) -> JigFileError {
    JigFileError {
        line: Some(line),
        message,
    }
}

/// A finite number from an extra column's text.
fn number(line: u64, name: &str, text: Option<&str>) -> Result<Option<f64>, JigFileError> {
    let Some(text) = text else {
        return Ok(None);
    };
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        _ => Err(at(
            line,
            format!(
                "column `{name}`: `{}` is not a finite number",
                bragg_io::excerpt(text.as_bytes())
            ),
        )),
    }
}

/// Read a jig CSV for `sensor` against the reference wavelengths `reference_nm` (in
/// [`Jig::columns`] order).
///
/// # Errors
/// The table's errors ([`bragg_io::read_table`]), a missing `groove_deg` or
/// `arc_length_mm` column or value, an arc length that is not positive, and the jig's
/// own ([`Jig::from_wavelengths`]).
pub fn read_jig(
    reader: impl BufRead,
    sensor: &Sensor,
    reference_nm: &[f64],
) -> Result<JigFile, JigFileError> {
    let columns: Vec<String> = Jig::columns(sensor).into_iter().map(|c| c.name).collect();
    let table = bragg_io::read_table(reader, &columns, &JIG_EXTRAS).map_err(|e| JigFileError {
        line: e.line,
        message: e.message,
    })?;
    let missing: Vec<&str> = JIG_EXTRAS[..2]
        .iter()
        .copied()
        .filter(|name| table.columns.extra(name).is_none())
        .collect();
    if !missing.is_empty() {
        return Err(JigFileError {
            line: None,
            message: format!(
                "missing column{} {}",
                if missing.len() == 1 { "" } else { "s" },
                missing
                    .iter()
                    .map(|m| format!("`{m}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        });
    }
    let mut rows = Vec::with_capacity(table.rows.len());
    for row in &table.rows {
        let line = row.line;
        let value = |k: usize| number(line, JIG_EXTRAS[k], row.extras[k].as_deref());
        let required = |k: usize| {
            value(k)?.ok_or_else(|| at(line, format!("column `{}`: empty value", JIG_EXTRAS[k])))
        };
        let groove_deg = required(0)?;
        let arc = required(1)?;
        if !(arc > 0.0) {
            return Err(at(
                line,
                format!(
                    "column `arc_length_mm`: {} is not greater than zero",
                    bragg_io::number(arc)
                ),
            ));
        }
        let direction = value(2)?.unwrap_or(0.0);
        rows.push((
            Groove::new(groove_deg, arc).with_direction(direction),
            row.values.clone(),
        ));
    }
    let n = rows.len();
    let jig = Jig::from_wavelengths(sensor, rows, reference_nm).map_err(|e| JigFileError {
        line: None,
        message: e.to_string(),
    })?;
    Ok(JigFile { jig, rows: n })
}

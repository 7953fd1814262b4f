//! The truth JSON of `bragg simulate --truth`: bytes to a [`Truth`] for `bragg evaluate`.
//!
//! `{"sensor": "…", "columns": ["f1.aa1", …], "frames": [{"frame": 0, "centerline_mm":
//! [[x, y(, z)], …], "tip_mm": [x, y(, z)], "tip_angle_deg": …}, …]}`; `sensor` and
//! `columns` are absent from older files. Frame ids are matched as the frames CSV spells
//! them (a string as it is, anything else as JSON). Every coordinate is a finite number
//! (JSON has no other), a centreline has at least one point, an id appears once.

use std::collections::HashMap;

use serde::Deserialize;

#[derive(Deserialize)]
struct TruthIn {
    #[serde(default)]
    sensor: Option<String>,
    #[serde(default)]
    columns: Option<Vec<String>>,
    frames: Vec<TruthFrameIn>,
}

#[derive(Deserialize)]
struct TruthFrameIn {
    frame: serde_json::Value,
    centerline_mm: Vec<Vec<f64>>,
    tip_mm: Vec<f64>,
    tip_angle_deg: f64,
}

/// The truth of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthFrame {
    /// The true centreline, mm ([x, y, 0] for a planar truth).
    pub centerline: Vec<[f64; 3]>,
    /// The true tip, mm.
    pub tip: [f64; 3],
    /// The true tip angle, degrees.
    pub tip_angle_deg: f64,
}

/// A truth file: its sensor, its grating columns, its frames by id.
#[derive(Debug, Clone)]
pub struct Truth {
    sensor: Option<String>,
    columns: Option<Vec<String>>,
    count: usize,
    frames: HashMap<String, TruthFrame>,
}

impl Truth {
    /// The truth sensor's name, when the file gives it.
    pub fn sensor(&self) -> Option<&str> {
        self.sensor.as_deref()
    }

    /// The grating columns of the frames it came with, when the file gives them.
    pub fn columns(&self) -> Option<&[String]> {
        self.columns.as_deref()
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.count
    }

    /// No frames?
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The frame with this id (as the frames CSV spells it).
    pub fn frame(&self, id: &str) -> Option<&TruthFrame> {
        self.frames.get(id)
    }
}

/// Why a truth file is unusable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TruthError(pub String);

impl std::fmt::Display for TruthError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for TruthError {}

/// A point: [x, y] or [x, y, z].
fn point(values: &[f64], what: &str) -> Result<[f64; 3], TruthError> {
    match *values {
        [x, y] => Ok([x, y, 0.0]),
        [x, y, z] => Ok([x, y, z]),
        _ => Err(TruthError(format!(
            "{what}: a point needs 2 or 3 coordinates, found {}",
            values.len()
        ))),
    }
}

/// A frame id as the frames CSV would spell it.
fn truth_id(value: &serde_json::Value) -> String {
    match value {
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Parse a truth file.
///
/// # Errors
/// Not JSON of this shape (serde_json's message, with its line and column), a point
/// without 2 or 3 coordinates, an empty centreline, an id twice.
pub fn parse_truth(bytes: &[u8]) -> Result<Truth, TruthError> {
    let parsed: TruthIn = serde_json::from_slice(bytes)
        .map_err(|e| TruthError(format!("not a truth file of `bragg simulate`: {e}")))?;
    let mut frames = HashMap::new();
    let count = parsed.frames.len();
    for (i, f) in parsed.frames.into_iter().enumerate() {
        let id = truth_id(&f.frame);
        let centerline = f
            .centerline_mm
            .iter()
            .map(|p| point(p, &format!("frames[{i}].centerline_mm")))
            .collect::<Result<Vec<_>, _>>()?;
        if centerline.is_empty() {
            return Err(TruthError(format!("frames[{i}].centerline_mm is empty")));
        }
        let tip = point(&f.tip_mm, &format!("frames[{i}].tip_mm"))?;
        let frame = TruthFrame {
            centerline,
            tip,
            tip_angle_deg: f.tip_angle_deg,
        };
        if frames.insert(id.clone(), frame).is_some() {
            return Err(TruthError(format!(
                "frame {} appears twice",
                bragg_io::excerpt(id.as_bytes())
            )));
        }
    }
    Ok(Truth {
        sensor: parsed.sensor,
        columns: parsed.columns,
        count,
        frames,
    })
}

#[cfg(test)]
mod tests {
    use super::parse_truth;
    use proptest::prelude::*;

    proptest! {
        /// A coordinate comes back with the bits it was written with (serde_json writes
        /// the shortest round-tripping decimal; its `float_roundtrip` parser reads it
        /// exactly), so `evaluate` scores the truth `simulate` wrote, not a neighbour.
        #[test]
        fn coordinates_are_read_back_bit_for_bit(
            bits in proptest::collection::vec(any::<u64>(), 3..40),
        ) {
            let values: Vec<f64> = bits
                .iter()
                .map(|b| f64::from_bits(*b))
                .filter(|v| v.is_finite())
                .collect();
            prop_assume!(values.len() >= 3);
            let points: Vec<[f64; 3]> = values.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            let text = serde_json::json!({
                "frames": [{"frame": 0, "centerline_mm": points, "tip_mm": points[0],
                            "tip_angle_deg": values[0]}]
            })
            .to_string();
            let truth = parse_truth(text.as_bytes()).expect("a valid truth");
            let frame = truth.frame("0").expect("frame 0");
            for (got, want) in frame.centerline.iter().zip(&points) {
                for c in 0..3 {
                    prop_assert_eq!(got[c].to_bits(), want[c].to_bits(), "{} vs {}", got[c], want[c]);
                }
            }
            prop_assert_eq!(frame.tip_angle_deg.to_bits(), values[0].to_bits());
        }
    }
}

//! Peaks to gratings: each channel's peaks sorted into the windows of the `acquisition`
//! section, pure and allocation-free per frame.
//!
//! A window with exactly one peak gives its column that wavelength. A window with none,
//! or with more than one, is a [`Fault`] naming its channel and grating (the frame is
//! then an error record; the stream goes on). A peak in no window is a ghost: counted in
//! the frame's diagnostics, harmless while every grating has its peak.

use std::fmt;

use bragg_model::acquisition::PeakMap;

/// Where one column's peak is looked for.
#[derive(Debug, Clone, PartialEq)]
struct Slot {
    /// 0-based channel index (channel 1 is 0).
    channel: usize,
    column: usize,
    low_nm: f64,
    high_nm: f64,
}

/// A grating whose peak could not be read.
#[derive(Debug, Clone, PartialEq)]
pub enum Fault {
    /// No peak in the grating's window.
    Missing {
        /// Channel, 1-based.
        channel: u32,
        /// The grating's column.
        column: String,
        /// Its window, nm.
        window: [f64; 2],
        /// Peaks the channel reported outside every window (a peak that left its window?).
        strays: usize,
    },
    /// Several peaks in one window.
    Multiple {
        /// Channel, 1-based.
        channel: u32,
        /// The grating's column.
        column: String,
        /// How many.
        count: usize,
        /// Its window, nm.
        window: [f64; 2],
    },
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fault::Missing {
                channel,
                column,
                window,
                strays,
            } => {
                write!(
                    f,
                    "channel {channel}, grating `{column}`: no peak in its window [{}, {}) nm",
                    window[0], window[1]
                )?;
                if *strays > 0 {
                    write!(
                        f,
                        " ({strays} peak{} on the channel outside every window: did it leave its window?)",
                        if *strays == 1 { "" } else { "s" }
                    )?;
                }
                Ok(())
            }
            Fault::Multiple {
                channel,
                column,
                count,
                window,
            } => write!(
                f,
                "channel {channel}, grating `{column}`: {count} peaks in its window [{}, {}) nm",
                window[0], window[1]
            ),
        }
    }
}

/// The outcome of one frame's assignment.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Assignment {
    /// Gratings whose peak could not be read (empty: the frame is good).
    pub faults: Vec<Fault>,
    /// Peaks outside every window, over all channels.
    pub ghost_peaks: usize,
}

/// Sorts peaks into the plan's columns.
#[derive(Debug, Clone)]
pub struct Assigner {
    slots: Vec<Slot>,
    columns: Vec<String>,
    channels: usize,
    counts: Vec<usize>,
}

impl Assigner {
    /// An assigner for the plan's `columns` (their order is the output order).
    ///
    /// # Errors
    /// A column without a window in the map (the message names them).
    pub fn new(map: &PeakMap, columns: &[String]) -> Result<Assigner, String> {
        let mut slots = Vec::with_capacity(columns.len());
        let mut missing = Vec::new();
        for (c, name) in columns.iter().enumerate() {
            match map.window_of(name) {
                Some((channel, w)) => slots.push(Slot {
                    channel: channel as usize - 1,
                    column: c,
                    low_nm: w.low_nm,
                    high_nm: w.high_nm,
                }),
                None => missing.push(name.as_str()),
            }
        }
        if !missing.is_empty() {
            return Err(format!(
                "the acquisition section gives no window for {}",
                missing.join(", ")
            ));
        }
        // Per channel, by ascending window.
        slots.sort_by(|a, b| {
            a.channel
                .cmp(&b.channel)
                .then(a.low_nm.total_cmp(&b.low_nm))
        });
        Ok(Assigner {
            counts: vec![0; slots.len()],
            slots,
            columns: columns.to_vec(),
            channels: map.max_channel() as usize,
        })
    }

    /// The number of channels the map uses (the highest channel number).
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// Assign one frame: `peaks(i)` is channel i's peaks (0-based index), nm, in any
    /// order. On success (no faults) `out[c]` is column c's wavelength.
    pub fn assign<'p>(
        &mut self,
        peaks: impl Fn(usize) -> &'p [f64],
        out: &mut [f64],
    ) -> Assignment {
        let mut result = Assignment::default();
        self.counts.iter_mut().for_each(|n| *n = 0);
        let mut start = 0;
        while start < self.slots.len() {
            let channel = self.slots[start].channel;
            let end = start
                + self.slots[start..]
                    .iter()
                    .take_while(|s| s.channel == channel)
                    .count();
            let mut strays = 0;
            for &p in peaks(channel) {
                // Windows are few (a handful per channel): a linear scan.
                match self.slots[start..end]
                    .iter()
                    .position(|s| s.low_nm <= p && p < s.high_nm)
                {
                    Some(k) => {
                        let slot = &self.slots[start + k];
                        self.counts[start + k] += 1;
                        if let Some(o) = out.get_mut(slot.column) {
                            *o = p;
                        }
                    }
                    None => strays += 1,
                }
            }
            result.ghost_peaks += strays;
            for k in start..end {
                let s = &self.slots[k];
                let window = [s.low_nm, s.high_nm];
                let column = self.columns[s.column].clone();
                match self.counts[k] {
                    1 => {}
                    0 => result.faults.push(Fault::Missing {
                        channel: channel as u32 + 1,
                        column,
                        window,
                        strays,
                    }),
                    count => result.faults.push(Fault::Multiple {
                        channel: channel as u32 + 1,
                        column,
                        count,
                        window,
                    }),
                }
            }
            start = end;
        }
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> PeakMap {
        let text = include_str!("../../../sensors/reference-cdm.yaml");
        let d = bragg_desc::parse(text.as_bytes()).expect("parses");
        bragg_model::acquisition::peak_map(&d)
            .expect("valid")
            .expect("present")
    }

    fn columns() -> Vec<String> {
        // The plan's order: by node, fibers within.
        ["f1.aa1", "f2.aa1", "f1.aa2", "f2.aa2", "f1.aa3", "f2.aa3"]
            .map(str::to_owned)
            .to_vec()
    }

    #[test]
    fn peaks_land_in_their_columns_in_plan_order() {
        let mut a = Assigner::new(&map(), &columns()).expect("all mapped");
        let ch = [vec![1555.2, 1535.1, 1545.3], vec![1540.4, 1550.5, 1560.6]];
        let mut out = [0.0; 6];
        let r = a.assign(|i| ch.get(i).map_or(&[], Vec::as_slice), &mut out);
        assert_eq!(r, Assignment::default());
        assert_eq!(out, [1535.1, 1540.4, 1545.3, 1550.5, 1555.2, 1560.6]);
    }

    #[test]
    fn missing_double_and_ghost_peaks() {
        let mut a = Assigner::new(&map(), &columns()).expect("all mapped");
        // Channel 1: aa2 missing, a ghost at 1500; channel 2: two peaks in aa1's window.
        let ch = [
            vec![1500.0, 1535.0, 1555.0],
            vec![1539.0, 1541.0, 1550.0, 1560.0],
        ];
        let mut out = [0.0; 6];
        let r = a.assign(|i| ch.get(i).map_or(&[], Vec::as_slice), &mut out);
        assert_eq!(r.ghost_peaks, 1);
        assert_eq!(r.faults.len(), 2);
        assert_eq!(
            r.faults[0].to_string(),
            "channel 1, grating `f1.aa2`: no peak in its window [1540, 1550) nm (1 peak on the channel outside every window: did it leave its window?)"
        );
        assert_eq!(
            r.faults[1].to_string(),
            "channel 2, grating `f2.aa1`: 2 peaks in its window [1521.982, 1545) nm"
        );
    }

    #[test]
    fn an_absent_channel_is_every_grating_missing() {
        let mut a = Assigner::new(&map(), &columns()).expect("all mapped");
        let ch = [vec![1535.0, 1545.0, 1555.0]];
        let mut out = [0.0; 6];
        let r = a.assign(|i| ch.get(i).map_or(&[], Vec::as_slice), &mut out);
        assert_eq!(r.faults.len(), 3);
        assert!(
            r.faults
                .iter()
                .all(|f| matches!(f, Fault::Missing { channel: 2, .. }))
        );
    }

    #[test]
    fn a_column_without_window_is_refused() {
        let mut cols = columns();
        cols.push("f3.aa1".into());
        assert!(Assigner::new(&map(), &cols).is_err());
    }
}

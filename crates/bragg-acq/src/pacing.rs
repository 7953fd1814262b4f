//! When a replayed recording's rows are due: `bragg view` replays a frames file at the
//! rate it was recorded at, not as fast as it reads.
//!
//! A row with a `time_s` is due at that time since the first row that had one (the first
//! timed row is due at once, whatever its time); a row without one (or with a time that
//! is not a finite number) is due at its 0-based row number over a default rate, as if
//! the file had been recorded at that rate. Every row counts (good and rejected alike;
//! events are not rows). A due time before the start (a time earlier than the first)
//! is the start; one beyond [`MAX_DUE_S`] is that. Times are taken as they come: a row
//! whose time goes back is due at its own (earlier) time, that is at once if the replay
//! is already past it — the replay never waits for a row it is late for, and never
//! reorders rows.
//!
//! The [`Pacer`] only says when; the caller waits (`std::thread::sleep` until the due
//! time since it started, when that is still ahead).

use std::time::Duration;

/// Rows per second of a replayed file without `time_s`.
pub const DEFAULT_RATE_HZ: f64 = 100.0;

/// The latest due time, s (about 116 days): later ones are clamped to it, so that any
/// finite time gives a [`Duration`].
pub const MAX_DUE_S: f64 = 1e7;

/// The due times of a replay's rows, in the order they are read.
#[derive(Debug, Clone, PartialEq)]
pub struct Pacer {
    default_rate_hz: f64,
    first_time_s: Option<f64>,
    rows: u64,
}

impl Default for Pacer {
    /// A pacer at [`DEFAULT_RATE_HZ`].
    fn default() -> Pacer {
        Pacer::new(DEFAULT_RATE_HZ)
    }
}

impl Pacer {
    /// A pacer for a replay whose rows without a time come at `default_rate_hz` rows per
    /// second.
    ///
    /// # Panics
    /// When `default_rate_hz` is not a positive finite number.
    pub fn new(default_rate_hz: f64) -> Pacer {
        assert!(
            default_rate_hz.is_finite() && default_rate_hz > 0.0,
            "a replay rate is a positive finite number of rows per second, not {default_rate_hz}"
        );
        Pacer {
            default_rate_hz,
            first_time_s: None,
            rows: 0,
        }
    }

    /// The next row, with its `time_s` when it has one: when it is due, since the start
    /// of the replay (see the [module](self) for the rule).
    pub fn due(&mut self, time_s: Option<f64>) -> Duration {
        let due = match time_s.filter(|t| t.is_finite()) {
            Some(t) => t - *self.first_time_s.get_or_insert(t),
            None => self.rows as f64 / self.default_rate_hz,
        };
        self.rows += 1;
        Duration::from_secs_f64(due.clamp(0.0, MAX_DUE_S))
    }

    /// Rows paced so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }
}

#[cfg(test)]
mod tests {
    use super::{DEFAULT_RATE_HZ, MAX_DUE_S, Pacer};
    use std::time::Duration;

    fn dues(pacer: &mut Pacer, times: &[Option<f64>]) -> Vec<Duration> {
        times.iter().map(|t| pacer.due(*t)).collect()
    }

    fn ms(values: &[u64]) -> Vec<Duration> {
        values.iter().map(|v| Duration::from_millis(*v)).collect()
    }

    #[test]
    fn timed_rows_are_due_at_their_time_since_the_first() {
        // 12.5 s is the origin: 0, 0.25, 1.5 s later.
        let mut pacer = Pacer::default();
        let got = dues(&mut pacer, &[Some(12.5), Some(12.75), Some(14.0)]);
        assert_eq!(got, ms(&[0, 250, 1500]));
        assert_eq!(pacer.rows(), 3);
    }

    #[test]
    fn rows_without_time_come_at_the_default_rate_by_row_number() {
        // 100 rows/s: row n at n × 10 ms.
        assert_eq!(DEFAULT_RATE_HZ, 100.0);
        let mut pacer = Pacer::default();
        assert_eq!(dues(&mut pacer, &[None, None, None]), ms(&[0, 10, 20]));
        // 4 rows/s: row n at n × 250 ms.
        let mut pacer = Pacer::new(4.0);
        assert_eq!(
            dues(&mut pacer, &[None, None, None, None, None]),
            ms(&[0, 250, 500, 750, 1000])
        );
    }

    #[test]
    fn the_first_timed_row_is_the_origin_wherever_it_is() {
        // Rows 0 and 1 untimed (0, 10 ms), then 5.0 s is the origin (due at once), 5.5 s
        // is 0.5 s after it; an untimed row 4 is still due at 4 × 10 ms.
        let mut pacer = Pacer::default();
        let got = dues(&mut pacer, &[None, None, Some(5.0), Some(5.5), None]);
        assert_eq!(got, ms(&[0, 10, 0, 500, 40]));
    }

    #[test]
    fn times_that_go_back_are_taken_as_they_come() {
        // Origin 2 s: 3 s → 1 s; 2.5 s (back, still after the origin) → 0.5 s; 1 s
        // (before the origin) → 0, the start; 4 s → 2 s.
        let mut pacer = Pacer::default();
        let got = dues(
            &mut pacer,
            &[Some(2.0), Some(3.0), Some(2.5), Some(1.0), Some(4.0)],
        );
        assert_eq!(got, ms(&[0, 1000, 500, 0, 2000]));
    }

    #[test]
    fn a_time_that_is_not_finite_is_no_time() {
        // Row 1 (NaN) and row 2 (∞) are due by their row numbers; the origin is row 3's.
        let mut pacer = Pacer::default();
        let got = dues(
            &mut pacer,
            &[
                None,
                Some(f64::NAN),
                Some(f64::INFINITY),
                Some(-3.0),
                Some(-2.0),
            ],
        );
        assert_eq!(got, ms(&[0, 10, 20, 0, 1000]));
    }

    #[test]
    fn far_times_are_clamped() {
        let mut pacer = Pacer::default();
        let got = dues(&mut pacer, &[Some(-1e308), Some(1e308)]);
        assert_eq!(got[0], Duration::ZERO);
        assert_eq!(got[1], Duration::from_secs_f64(MAX_DUE_S));
    }

    #[test]
    #[should_panic(expected = "positive finite")]
    fn a_rate_must_be_positive() {
        let _ = Pacer::new(0.0);
    }
}

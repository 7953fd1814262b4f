//! The resource limits of a sensor model, and the types that carry them.
//!
//! A model's memory and build time are linear in its node count and its output sample
//! count (`bragg-compile` and `bragg-engine` hold O(nodes + columns + samples)); these
//! limits keep both far below what a machine holds, and are checked before anything of
//! that size is allocated. They are far above any real sensor: the reference has 3 nodes
//! and 351 samples.

use std::fmt;

/// The fewest output samples: both ends of the centreline.
pub const MIN_SAMPLES: usize = 2;

/// The most output samples along the flexible length: 100 000 (a 1 µm step over 100 mm;
/// the engine holds about 0.5 kB per sample, a frame's uncertainty 24 B per sample and
/// gradient lane).
pub const MAX_SAMPLES: usize = 100_000;

/// The most nodes (active areas) a description may have: 10 000 (the reference has 3; a
/// dense array of 1 mm gratings on a 1 m fiber has 1000).
pub const MAX_NODES: usize = 10_000;

/// The most frame columns (gratings at nodes plus reference gratings): 100 000.
pub const MAX_COLUMNS: usize = 100_000;

/// A number of output samples along the flexible length, ends included:
/// [`MIN_SAMPLES`] ≤ n ≤ [`MAX_SAMPLES`] by construction, so the output step
/// L/(n − 1) is finite and the engine's buffers are bounded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Samples(usize);

impl Samples {
    /// `n` samples, if [`MIN_SAMPLES`] ≤ n ≤ [`MAX_SAMPLES`].
    pub fn new(n: usize) -> Result<Samples, SamplesError> {
        if n < MIN_SAMPLES {
            Err(SamplesError::TooFew(n))
        } else if n > MAX_SAMPLES {
            Err(SamplesError::TooMany(n))
        } else {
            Ok(Samples(n))
        }
    }

    /// The count.
    pub fn get(self) -> usize {
        self.0
    }

    /// The number of steps between them, n − 1 ≥ 1.
    pub fn steps(self) -> usize {
        self.0 - 1
    }
}

impl fmt::Display for Samples {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

/// A sample count outside [`MIN_SAMPLES`]..=[`MAX_SAMPLES`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SamplesError {
    /// Fewer than two.
    TooFew(usize),
    /// More than [`MAX_SAMPLES`].
    TooMany(usize),
}

impl SamplesError {
    /// What to do about it.
    pub fn hint(&self) -> &'static str {
        match self {
            SamplesError::TooFew(_) => "the reference uses 351: every 0.1 mm over 35 mm",
            SamplesError::TooMany(_) => {
                "the reference uses 351 (every 0.1 mm over 35 mm); a step far below the gratings' length adds nothing"
            }
        }
    }
}

impl fmt::Display for SamplesError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SamplesError::TooFew(n) => {
                write!(
                    f,
                    "at least {MIN_SAMPLES} samples are needed (both ends), got {n}"
                )
            }
            SamplesError::TooMany(n) => {
                write!(f, "at most {MAX_SAMPLES} samples are allowed, got {n}")
            }
        }
    }
}

impl std::error::Error for SamplesError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_hold_their_range() {
        assert_eq!(Samples::new(0), Err(SamplesError::TooFew(0)));
        assert_eq!(Samples::new(1), Err(SamplesError::TooFew(1)));
        assert_eq!(Samples::new(2).map(Samples::steps), Ok(1));
        assert_eq!(Samples::new(MAX_SAMPLES).map(Samples::get), Ok(100_000));
        assert_eq!(
            Samples::new(MAX_SAMPLES + 1),
            Err(SamplesError::TooMany(100_001))
        );
        assert_eq!(
            Samples::new(usize::MAX).map_err(|e| e.to_string()),
            Err(format!(
                "at most 100000 samples are allowed, got {}",
                usize::MAX
            ))
        );
    }
}

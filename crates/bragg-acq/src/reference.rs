//! A straight reference captured from any [`Source`]: the per-column mean of N frames of
//! the sensor held straight and still, and their spread, which says whether it was.
//!
//! The mean is what `--reference` reads (the description's reference wavelengths λ₀
//! replaced by the sensor's own). The spread (the sample standard deviation per column)
//! is compared with the interrogator's wavelength noise σ: a column whose spread exceeds
//! [`SPREAD_FACTOR`] × σ means the sensor moved (or the temperature drifted) during the
//! capture, and the capture is refused. For still gratings under Gaussian noise the
//! sample standard deviation s of n frames has (n − 1)s²/σ² ~ χ²(n − 1); s > 5σ has a
//! probability of 6·10⁻⁷ at n = 2 and below 10⁻¹⁰⁰ at n = 200, so a refusal is never
//! the noise. What it does catch: a bend of a few µε (K_ε·λ₀·ε ≈ 6 pm at 5 µε), a
//! temperature change of 0.5 K (≈ 5 pm at 10 pm/K), a grating that jumps between peaks.
//!
//! A capture is also refused when any frame was rejected (a missing or doubled peak, an
//! interrogator fault: the mean of the rest would hide a sensor that is not straight or a
//! window that does not fit), or when fewer frames than asked arrived.

use std::fmt;
use std::io::BufRead;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use bragg_model::acquisition::PeakMap;

use crate::{Event, Item, Limits, Source, SourceSpec};

/// Frames a live capture takes unless told otherwise.
pub const DEFAULT_FRAMES: u64 = 200;

/// How many frames a reference capture from `spec` takes: `requested` when given (`bragg
/// reference --frames N`), else [`DEFAULT_FRAMES`] from an interrogator (a live source
/// never ends by itself), else `None`: every row of a frames file or of standard input.
///
/// The rule of `bragg reference` and of `--reference SOURCE` ([`obtain`], which asks
/// for no count).
pub fn frames_to_capture(spec: &SourceSpec, requested: Option<u64>) -> Option<u64> {
    match requested {
        Some(n) => Some(n),
        None if spec.is_live() => Some(DEFAULT_FRAMES),
        None => None,
    }
}

/// The interrogator's wavelength noise σ assumed unless told otherwise, pm (the
/// repeatability an sm130 or a Hyperion quotes, and `bragg simulate`'s default).
pub const DEFAULT_NOISE_PM: f64 = 1.0;

/// A column whose spread exceeds this many noise σ refuses the capture.
pub const SPREAD_FACTOR: f64 = 5.0;

/// The fewest frames a spread can be computed from.
pub const MIN_FRAMES: u64 = 2;

/// How to capture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Frames wanted: fewer is a refusal. `None`: all the source gives (a file).
    pub frames: Option<u64>,
    /// The interrogator's wavelength noise σ, pm (finite, ≥ 0).
    pub noise_pm: f64,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            frames: Some(DEFAULT_FRAMES),
            noise_pm: DEFAULT_NOISE_PM,
        }
    }
}

impl Settings {
    /// The largest admissible spread per column, pm.
    pub fn max_std_pm(&self) -> f64 {
        SPREAD_FACTOR * self.noise_pm
    }
}

/// What a capture saw: per column the mean and spread of its usable frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Spread {
    /// The columns, in the order asked for.
    pub columns: Vec<String>,
    /// Usable frames.
    pub frames: u64,
    /// Mean wavelength per column, nm (NaN without frames).
    pub mean_nm: Vec<f64>,
    /// Sample standard deviation per column, pm (NaN with fewer than two frames).
    pub std_pm: Vec<f64>,
    /// The largest spread admitted, pm.
    pub max_std_pm: f64,
    /// Rejected frames.
    pub rejected: u64,
    /// The first rejected frame: its line (item number live) and why.
    pub first_rejection: Option<(u64, String)>,
    /// Frames the interrogator's counter says were lost on the way.
    pub lost_frames: u64,
    /// Peaks outside every window.
    pub ghost_peaks: u64,
}

impl Spread {
    /// The column with the largest spread and that spread, pm.
    pub fn largest(&self) -> Option<(&str, f64)> {
        self.columns
            .iter()
            .zip(&self.std_pm)
            .filter(|(_, s)| !s.is_nan())
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(c, s)| (c.as_str(), *s))
    }
}

/// Why a capture cannot be a reference.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    /// Columns whose spread exceeds the admitted one: the sensor moved.
    Moving {
        /// (column, spread in pm), largest first.
        columns: Vec<(String, f64)>,
        /// The admitted spread, pm.
        max_std_pm: f64,
    },
    /// Some frames were rejected.
    Rejected {
        /// How many.
        count: u64,
        /// The first one's line (item number) and reason.
        first: (u64, String),
    },
    /// The source ended before enough usable frames.
    TooFew {
        /// Usable frames.
        got: u64,
        /// Frames needed.
        wanted: u64,
    },
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Refusal::Moving {
                columns,
                max_std_pm,
            } => {
                let list = columns
                    .iter()
                    .map(|(c, s)| format!("`{c}` {s:.3} pm"))
                    .collect::<Vec<_>>()
                    .join(", ");
                write!(
                    f,
                    "the sensor moved during the capture: the spread of {list} exceeds {max_std_pm} pm ({SPREAD_FACTOR} × the noise σ); hold it straight and still (and at a steady temperature) and capture again, or give the interrogator's real noise with --noise-pm"
                )
            }
            Refusal::Rejected {
                count,
                first: (line, message),
            } => write!(
                f,
                "{count} frame{} rejected (the first, frame {line}: {message}); a reference needs every frame readable",
                if *count == 1 { "" } else { "s" }
            ),
            Refusal::TooFew { got, wanted } => write!(
                f,
                "only {got} usable frame{} of the {wanted} needed",
                if *got == 1 { "" } else { "s" }
            ),
        }
    }
}

/// A refused capture: why, with what it saw.
#[derive(Debug, Clone, PartialEq)]
pub struct Refused {
    /// Why.
    pub reason: Refusal,
    /// What it saw.
    pub spread: Spread,
}

/// An accepted straight reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    spread: Spread,
}

impl Reference {
    /// The mean wavelength per column, nm: the reference wavelengths.
    pub fn mean_nm(&self) -> &[f64] {
        &self.spread.mean_nm
    }

    /// The capture's statistics.
    pub fn spread(&self) -> &Spread {
        &self.spread
    }
}

/// Welford's running mean and variance of one column.
#[derive(Debug, Clone, Copy, Default)]
struct Running {
    mean: f64,
    m2: f64,
}

/// Capture a reference of `columns` (the order of the source's frames) from `source`.
/// Events (connections, timeouts, lost frames) go to `on_event` as they happen.
///
/// # Errors
/// [`Refused`]: rejected frames, too few frames, or a spread above
/// [`Settings::max_std_pm`].
pub fn capture(
    source: &mut Source,
    columns: &[String],
    settings: &Settings,
    mut on_event: impl FnMut(&Event),
) -> Result<Reference, Box<Refused>> {
    let mut running = vec![Running::default(); columns.len()];
    let mut sum = vec![0.0; columns.len()];
    let mut frames = 0u64;
    let mut rejected = 0u64;
    let mut first_rejection = None;
    let (mut lost_frames, mut ghost_peaks) = (0u64, 0u64);
    while let Some(item) = source.next_item() {
        match item {
            Item::Frame(f) => {
                frames += 1;
                ghost_peaks += f.ghost_peaks as u64;
                let n = frames as f64;
                for ((r, s), &x) in running.iter_mut().zip(&mut sum).zip(&f.wavelengths_nm) {
                    *s += x;
                    let d = x - r.mean;
                    r.mean += d / n;
                    r.m2 += d * (x - r.mean);
                }
            }
            Item::Rejected(r) => {
                rejected += 1;
                first_rejection.get_or_insert((r.line, r.message));
            }
            Item::Event(e) => {
                if let Event::Lost { frames, .. } = e {
                    lost_frames += frames;
                }
                on_event(&e);
            }
        }
    }
    let n = frames as f64;
    let spread = Spread {
        columns: columns.to_vec(),
        frames,
        // The plain mean, as a reference file's rows are averaged (bragg_io::mean_rows).
        mean_nm: sum
            .iter()
            .map(|s| if frames > 0 { s / n } else { f64::NAN })
            .collect(),
        std_pm: running
            .iter()
            .map(|r| {
                if frames >= MIN_FRAMES {
                    (r.m2 / (n - 1.0)).max(0.0).sqrt() * 1e3
                } else {
                    f64::NAN
                }
            })
            .collect(),
        max_std_pm: settings.max_std_pm(),
        rejected,
        first_rejection,
        lost_frames,
        ghost_peaks,
    };
    let refuse = |reason| {
        Box::new(Refused {
            reason,
            spread: spread.clone(),
        })
    };
    if let Some(first) = &spread.first_rejection {
        return Err(refuse(Refusal::Rejected {
            count: rejected,
            first: first.clone(),
        }));
    }
    let wanted = settings.frames.unwrap_or(0).max(MIN_FRAMES);
    if frames < wanted {
        return Err(refuse(Refusal::TooFew {
            got: frames,
            wanted,
        }));
    }
    let max = settings.max_std_pm();
    let mut moving: Vec<(String, f64)> = columns
        .iter()
        .zip(&spread.std_pm)
        .filter(|(_, s)| !(**s <= max))
        .map(|(c, s)| (c.clone(), *s))
        .collect();
    if !moving.is_empty() {
        moving.sort_by(|a, b| b.1.total_cmp(&a.1));
        return Err(refuse(Refusal::Moving {
            columns: moving,
            max_std_pm: max,
        }));
    }
    Ok(Reference { spread })
}

/// The reference wavelengths `--reference SOURCE` gives, and how they were obtained.
#[derive(Debug, Clone, PartialEq)]
pub enum Obtained {
    /// The mean of a frames file's (or standard input's) rows.
    Mean(Vec<f64>),
    /// A capture of [`DEFAULT_FRAMES`] frames from an interrogator, accepted.
    Captured(Reference),
}

impl Obtained {
    /// The reference wavelengths per column, nm.
    pub fn wavelengths_nm(&self) -> &[f64] {
        match self {
            Obtained::Mean(m) => m,
            Obtained::Captured(r) => r.mean_nm(),
        }
    }
}

/// Why `--reference SOURCE` gives no reference.
#[derive(Debug, Clone, PartialEq)]
pub enum Unusable {
    /// The file cannot be read, has a bad row or none, or the source cannot be opened.
    Source(String),
    /// The interrogator's capture was refused (with what it saw).
    Refused(Box<Refused>),
}

impl fmt::Display for Unusable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Unusable::Source(m) => f.write_str(m),
            Unusable::Refused(r) => write!(f, "no reference: {}", r.reason),
        }
    }
}

impl std::error::Error for Unusable {}

/// The rule of `--reference SOURCE`: a frames file (or `-`) gives the mean of its rows,
/// any bad row refusing it (a reference must be exact, not the mean of what parsed); an
/// interrogator gives a capture of [`frames_to_capture`]`(spec, None)` frames
/// ([`DEFAULT_FRAMES`]) at the default noise [`DEFAULT_NOISE_PM`], refused as `bragg reference` refuses. Columns in the order of
/// `columns`; `map` is the sensor's acquisition section (needed for an interrogator),
/// `stop` ends a capture early (then refused as too short), and events of the capture
/// go to `on_event`.
///
/// # Errors
/// [`Unusable`].
pub fn obtain(
    spec: &SourceSpec,
    map: Option<&PeakMap>,
    columns: &[String],
    stop: Option<Arc<AtomicBool>>,
    on_event: impl FnMut(&Event),
) -> Result<Obtained, Unusable> {
    let name = spec.to_string();
    let rows = |reader: Box<dyn BufRead>| {
        bragg_io::mean_rows(reader, columns)
            .map(Obtained::Mean)
            .map_err(|e| Unusable::Source(format!("{name}: {e}")))
    };
    match spec {
        SourceSpec::File(path) => {
            let file = std::fs::File::open(path)
                .map_err(|e| Unusable::Source(format!("cannot read {name}: {e}")))?;
            rows(Box::new(std::io::BufReader::new(file)))
        }
        SourceSpec::Stdin => rows(Box::new(std::io::stdin().lock())),
        live => {
            let settings = Settings {
                frames: frames_to_capture(live, None),
                noise_pm: DEFAULT_NOISE_PM,
            };
            let limits = Limits {
                frames: settings.frames,
                ..Limits::default()
            };
            let mut source = Source::open(live, columns, map, limits).map_err(Unusable::Source)?;
            if let Some(flag) = stop {
                source.stop_on(flag);
            }
            capture(&mut source, columns, &settings, on_event)
                .map(Obtained::Captured)
                .map_err(Unusable::Refused)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{DEFAULT_FRAMES, frames_to_capture};
    use crate::SourceSpec;

    fn spec(text: &str) -> SourceSpec {
        SourceSpec::parse(text).expect("a source")
    }

    #[test]
    fn an_interrogator_takes_the_default_count_unless_told() {
        for url in [
            "sm130://127.0.0.1",
            "sm130://127.0.0.1:1852?mode=streaming",
            "hyperion://127.0.0.1",
        ] {
            assert_eq!(frames_to_capture(&spec(url), None), Some(DEFAULT_FRAMES));
            assert_eq!(DEFAULT_FRAMES, 200);
            assert_eq!(frames_to_capture(&spec(url), Some(7)), Some(7));
            assert_eq!(frames_to_capture(&spec(url), Some(0)), Some(0));
        }
    }

    #[test]
    fn a_file_or_stdin_gives_every_row_unless_told() {
        for text in ["frames.csv", "-"] {
            assert_eq!(frames_to_capture(&spec(text), None), None);
            assert_eq!(frames_to_capture(&spec(text), Some(3)), Some(3));
        }
        assert_eq!(
            frames_to_capture(&SourceSpec::File("sm130.csv".into()), None),
            None
        );
    }
}

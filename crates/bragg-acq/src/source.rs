//! [`Source`]: frames from a file, stdin or an interrogator, one [`Item`] at a time.

use std::collections::VecDeque;
use std::fmt;
use std::fs::File;
use std::io::{self, BufRead, BufReader};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use bragg_io::{FrameId, FrameReader, Stamp, TimeS};
use bragg_model::acquisition::PeakMap;

use crate::assign::Assigner;
use crate::client::{Acquired, ClientError, HyperionClient, Interrogator, Sm130Client};
use crate::spec::SourceSpec;

/// One usable frame.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Its id: the file's own, or the 0-based index of the frame in a live run.
    pub id: FrameId,
    /// 1-based line of a file; the 1-based item number of a live run.
    pub line: u64,
    /// `time_s`: the file's, or the host's time since the source opened.
    pub time: Option<TimeS>,
    /// The interrogator's timestamp, serial number and counter.
    pub stamp: Option<Stamp>,
    /// Wavelengths, nm, in the plan's column order.
    pub wavelengths_nm: Vec<f64>,
    /// Peaks outside every window (live only).
    pub ghost_peaks: usize,
}

/// A frame that cannot be used: its error record.
#[derive(Debug, Clone)]
pub struct Rejected {
    /// Its id, as for [`Frame::id`].
    pub id: FrameId,
    /// As [`Frame::line`].
    pub line: u64,
    /// As [`Frame::time`].
    pub time: Option<TimeS>,
    /// As [`Frame::stamp`], when the interrogator's fields were read.
    pub stamp: Option<Stamp>,
    /// Why, naming the channel and grating where it can.
    pub message: String,
}

/// Something that happened to a live source: a diagnostic, not a frame.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Event {
    /// Connected (or reconnected), with the instrument's serial number.
    Connected {
        /// Serial number.
        serial: String,
        /// Time without a connection before this one, when it is a reconnection.
        after_gap: Option<Duration>,
    },
    /// A connection attempt failed; the next one follows after `retry_in`.
    ConnectFailed {
        /// Why.
        error: String,
        /// Backoff before the next attempt.
        retry_in: Duration,
    },
    /// The connection dropped.
    Disconnected {
        /// Why.
        error: String,
    },
    /// No frame within the timeout; the connection is reopened.
    Timeout {
        /// The timeout.
        waited: Duration,
    },
    /// The interrogator's counter skipped: frames it acquired that never arrived.
    Lost {
        /// How many.
        frames: u64,
        /// The counter before the gap.
        after_counter: u64,
    },
    /// The counter went back (the instrument restarted): no loss can be counted.
    CounterReset {
        /// The counter before.
        from: u64,
        /// The counter now.
        to: u64,
    },
}

impl fmt::Display for Event {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Event::Connected {
                serial,
                after_gap: None,
            } => write!(f, "connected to interrogator serial number `{serial}`"),
            Event::Connected {
                serial,
                after_gap: Some(gap),
            } => write!(
                f,
                "reconnected to interrogator serial number `{serial}` after {:.3} s without a connection",
                gap.as_secs_f64()
            ),
            Event::ConnectFailed { error, retry_in } => write!(
                f,
                "cannot connect: {error}; retrying in {:.3} s",
                retry_in.as_secs_f64()
            ),
            Event::Disconnected { error } => write!(f, "connection lost: {error}"),
            Event::Timeout { waited } => write!(
                f,
                "no frame for {:.3} s; reconnecting",
                waited.as_secs_f64()
            ),
            Event::Lost {
                frames,
                after_counter,
            } => write!(
                f,
                "{frames} frame{} lost (the interrogator's counter skipped after {after_counter})",
                if *frames == 1 { "" } else { "s" }
            ),
            Event::CounterReset { from, to } => write!(
                f,
                "the interrogator's counter went back from {from} to {to} (restarted?)"
            ),
        }
    }
}

/// One thing a source yields.
#[derive(Debug, Clone)]
pub enum Item {
    /// A usable frame.
    Frame(Frame),
    /// An error record.
    Rejected(Rejected),
    /// A diagnostic of a live source.
    Event(Event),
}

/// When a live run ends (a file ends at its end).
#[derive(Debug, Clone, Copy, Default)]
pub struct Limits {
    /// After this many frames (usable or rejected).
    pub frames: Option<u64>,
    /// After this long.
    pub duration: Option<Duration>,
    /// No frame for this long is a timeout (default 2 s).
    pub timeout: Option<Duration>,
}

/// The backoff between connection attempts: 100 ms, doubling, at most 2 s.
const BACKOFF_START: Duration = Duration::from_millis(100);
const BACKOFF_MAX: Duration = Duration::from_secs(2);
const DEFAULT_TIMEOUT: Duration = Duration::from_secs(2);
/// A poll that finds the frame already seen waits 1/8 of the instrument's frame period
/// (as measured between new frames), between 20 µs and 1 ms: a handful of polls per frame
/// rather than a spinning core, and at most an eighth of a period of added latency.
const REPOLL_FRACTION: u32 = 8;
const REPOLL_MIN: Duration = Duration::from_micros(20);
const REPOLL_MAX: Duration = Duration::from_millis(1);
/// How often a backoff sleep looks at the stop flag.
const STOP_POLL: Duration = Duration::from_millis(20);

struct Live {
    client: Box<dyn Interrogator>,
    assigner: Assigner,
    /// The last raw counter and its unwrapped value.
    counter: Option<(u64, u64)>,
    disconnected_at: Option<Instant>,
    ever_connected: bool,
    backoff: Duration,
    timeout: Duration,
    /// When the last new frame arrived, and the smoothed time between new frames.
    last_new: Option<Instant>,
    period: Duration,
}

enum Inner {
    File(Box<FrameReader<Box<dyn BufRead + Send>>>),
    Live(Box<Live>),
}

/// Frames from a file, standard input or an interrogator.
///
/// ```no_run
/// # fn demo(map: &bragg_model::acquisition::PeakMap, columns: &[String]) -> Result<(), String> {
/// use bragg_acq::{Item, Limits, Source, SourceSpec};
/// let spec = SourceSpec::parse("sm130://127.0.0.1:1852")?;
/// let limits = Limits { frames: Some(100), ..Limits::default() };
/// let mut source = Source::open(&spec, columns, Some(map), limits)?;
/// while let Some(item) = source.next_item() {
///     match item {
///         Item::Frame(f) => println!("{:?}", f.wavelengths_nm),
///         Item::Rejected(r) => eprintln!("frame {}: {}", r.id, r.message),
///         Item::Event(e) => eprintln!("{e}"),
///     }
/// }
/// # Ok(()) }
/// ```
///
/// `next_item` blocks until the next item (a live source: at most the timeout, then an
/// [`Event::Timeout`]). It returns `None` at the end of a file or when a [`Limits`] is
/// reached. A live source reconnects on its own, with backoff, reporting each step.
pub struct Source {
    inner: Inner,
    columns: usize,
    limits: Limits,
    started: Instant,
    items: u64,
    frames_seen: u64,
    pending: VecDeque<Item>,
    name: String,
    stop: Option<Arc<AtomicBool>>,
}

impl Source {
    /// Open a source for the plan's `columns`. An interrogator needs the sensor's
    /// `acquisition` map.
    ///
    /// # Errors
    /// An unreadable file or header, an interrogator without a map, a map without a
    /// window for some column, more channels than the instrument has.
    pub fn open(
        spec: &SourceSpec,
        columns: &[String],
        map: Option<&PeakMap>,
        limits: Limits,
    ) -> Result<Source, String> {
        let name = spec.to_string();
        let timeout = limits.timeout.unwrap_or(DEFAULT_TIMEOUT);
        let inner = match spec {
            SourceSpec::File(path) => {
                let file =
                    File::open(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                let reader: Box<dyn BufRead + Send> = Box::new(BufReader::new(file));
                Inner::File(Box::new(
                    FrameReader::new(reader, columns).map_err(|e| format!("{name}: {e}"))?,
                ))
            }
            SourceSpec::Stdin => {
                let reader: Box<dyn BufRead + Send> = Box::new(BufReader::new(io::stdin()));
                Inner::File(Box::new(
                    FrameReader::new(reader, columns).map_err(|e| format!("{name}: {e}"))?,
                ))
            }
            live => {
                let map = map.ok_or_else(|| {
                    format!("{name}: the sensor has no `acquisition` section, so its peaks cannot be assigned to gratings; add one (channels and windows)")
                })?;
                let assigner = Assigner::new(map, columns).map_err(|e| format!("{name}: {e}"))?;
                let client: Box<dyn Interrogator> = match live {
                    SourceSpec::Sm130 { host, port, mode } => {
                        if assigner.channels() > bragg_wire::sm130::CHANNELS {
                            return Err(format!(
                                "{name}: the acquisition section uses channel {}, but an sm130 has 4",
                                assigner.channels()
                            ));
                        }
                        Box::new(Sm130Client::new(host, *port, *mode, timeout))
                    }
                    SourceSpec::Hyperion {
                        host,
                        port,
                        stream_port,
                    } => Box::new(HyperionClient::new(host, *port, *stream_port, timeout)),
                    SourceSpec::File(_) | SourceSpec::Stdin => unreachable!("handled above"),
                };
                Inner::Live(Box::new(Live {
                    client,
                    assigner,
                    counter: None,
                    disconnected_at: None,
                    ever_connected: false,
                    backoff: BACKOFF_START,
                    timeout,
                    last_new: None,
                    period: Duration::ZERO,
                }))
            }
        };
        Ok(Source {
            inner,
            columns: columns.len(),
            limits,
            started: Instant::now(),
            items: 0,
            frames_seen: 0,
            pending: VecDeque::new(),
            name,
            stop: None,
        })
    }

    /// End the run, as a [`Limits`] would, once `flag` is set (by a Ctrl-C handler, say):
    /// `next_item` then returns `None` — at once between frames, within
    /// [`crate::client::STOP_SLICE`] (50 ms) while it waits for one, within a backoff step
    /// (20 ms) while reconnecting. Items already
    /// received are still handed out first.
    pub fn stop_on(&mut self, flag: Arc<AtomicBool>) {
        if let Inner::Live(live) = &mut self.inner {
            live.client.stop_on(Arc::clone(&flag));
        }
        self.stop = Some(flag);
    }

    /// Was the run ended by the [`Source::stop_on`] flag?
    pub fn stopped(&self) -> bool {
        self.stop
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// The source as named in messages (`frames.csv`, `<stdin>`, the URL).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Is this an interrogator?
    pub fn is_live(&self) -> bool {
        matches!(self.inner, Inner::Live(_))
    }

    /// Does the file have a `time_s` column (always true live)?
    pub fn has_time(&self) -> bool {
        match &self.inner {
            Inner::File(r) => r.columns().has_time(),
            Inner::Live(_) => true,
        }
    }

    fn remaining(&self) -> Option<Duration> {
        self.limits
            .duration
            .map(|d| d.saturating_sub(self.started.elapsed()))
    }

    fn done(&self) -> bool {
        self.stopped()
            || self.limits.frames.is_some_and(|n| self.frames_seen >= n)
            || self.remaining().is_some_and(|r| r.is_zero())
    }

    /// The next item; `None` at the end.
    pub fn next_item(&mut self) -> Option<Item> {
        if let Some(item) = self.pending.pop_front() {
            return Some(item);
        }
        if self.done() {
            return None;
        }
        let item = match &mut self.inner {
            Inner::File(reader) => {
                let mut values = vec![0.0; self.columns];
                let row = reader.next_row(&mut values)?;
                match row.outcome {
                    Ok(()) => Item::Frame(Frame {
                        id: row.id,
                        line: row.line,
                        time: row.time,
                        stamp: row.stamp,
                        wavelengths_nm: values,
                        ghost_peaks: 0,
                    }),
                    Err(e) => Item::Rejected(Rejected {
                        id: row.id,
                        line: row.line,
                        time: row.time,
                        stamp: row.stamp,
                        message: e.0,
                    }),
                }
            }
            Inner::Live(_) => return self.next_live(),
        };
        self.items += 1;
        self.frames_seen += 1;
        Some(item)
    }

    fn next_live(&mut self) -> Option<Item> {
        loop {
            if let Some(item) = self.pending.pop_front() {
                return Some(item);
            }
            if self.done() {
                return None;
            }
            let remaining = self.remaining();
            let Inner::Live(live) = &mut self.inner else {
                return None;
            };
            if !live.client.is_connected() {
                match live.client.connect() {
                    Ok(()) => {
                        let gap = live.disconnected_at.take().map(|t| t.elapsed());
                        let event = Event::Connected {
                            serial: live.client.serial().to_owned(),
                            after_gap: if live.ever_connected { gap } else { None },
                        };
                        live.ever_connected = true;
                        live.backoff = BACKOFF_START;
                        return Some(Item::Event(event));
                    }
                    Err(ClientError::Stopped) => {
                        live.client.disconnect();
                        return None;
                    }
                    Err(e) => {
                        live.client.disconnect();
                        live.disconnected_at.get_or_insert_with(Instant::now);
                        let wait = remaining.map_or(live.backoff, |r| r.min(live.backoff));
                        let event = Event::ConnectFailed {
                            error: e.to_string(),
                            retry_in: live.backoff,
                        };
                        live.backoff = (live.backoff * 2).min(BACKOFF_MAX);
                        // In steps, so that a stop flag is heard.
                        let until = Instant::now() + wait;
                        while let Some(left) = until.checked_duration_since(Instant::now()) {
                            if left.is_zero()
                                || self
                                    .stop
                                    .as_ref()
                                    .is_some_and(|f| f.load(Ordering::Relaxed))
                            {
                                break;
                            }
                            std::thread::sleep(left.min(STOP_POLL));
                        }
                        return Some(Item::Event(event));
                    }
                }
            }
            match live.client.next_frame() {
                Ok(acquired) => {
                    let item = self.accept(acquired);
                    let Inner::Live(live) = &mut self.inner else {
                        return item;
                    };
                    let now = Instant::now();
                    match item {
                        Some(item) => {
                            if let Some(t) = live.last_new {
                                let d = now - t;
                                live.period = if live.period.is_zero() {
                                    d
                                } else {
                                    (live.period * 7 + d) / 8
                                };
                            }
                            live.last_new = Some(now);
                            return Some(item);
                        }
                        // A poll faster than the instrument acquires: wait a fraction of
                        // its frame period before the next, rather than spin.
                        None => std::thread::sleep(
                            (live.period / REPOLL_FRACTION).clamp(REPOLL_MIN, REPOLL_MAX),
                        ),
                    }
                }
                Err(ClientError::Malformed(e)) => {
                    return Some(self.reject(None, format!("malformed frame: {e}")));
                }
                Err(ClientError::Stopped) => return None,
                Err(e) => {
                    let event = match e {
                        ClientError::Timeout(_) => Event::Timeout {
                            waited: live.timeout,
                        },
                        other => Event::Disconnected {
                            error: other.to_string(),
                        },
                    };
                    live.client.disconnect();
                    live.disconnected_at = Some(Instant::now());
                    live.last_new = None;
                    return Some(Item::Event(event));
                }
            }
        }
    }

    fn next_id(&mut self) -> (FrameId, u64, Option<TimeS>) {
        let index = self.items;
        self.items += 1;
        self.frames_seen += 1;
        (
            FrameId::Integer(index as i64),
            index + 1,
            TimeS::from_seconds(self.started.elapsed().as_secs_f64()),
        )
    }

    fn reject(&mut self, stamp: Option<Stamp>, message: String) -> Item {
        let (id, line, time) = self.next_id();
        Item::Rejected(Rejected {
            id,
            line,
            time,
            stamp,
            message,
        })
    }

    /// A frame from the client: counter bookkeeping, then assignment. `None` for a
    /// repeat of the last frame (a poll faster than the instrument acquires).
    fn accept(&mut self, acquired: Acquired) -> Option<Item> {
        let Inner::Live(live) = &mut self.inner else {
            return None;
        };
        let serial = live.client.serial().to_owned();
        if let Some(fault) = acquired.instrument_fault {
            return Some(self.reject(None, format!("the interrogator reports {fault}")));
        }
        let modulus_mask = if acquired.counter_bits >= 64 {
            u64::MAX
        } else {
            (1u64 << acquired.counter_bits) - 1
        };
        let raw = acquired.counter & modulus_mask;
        let unwrapped = match live.counter {
            None => raw,
            Some((last_raw, last)) => {
                let delta = raw.wrapping_sub(last_raw) & modulus_mask;
                let half = modulus_mask / 2;
                if delta == 0 {
                    return None;
                } else if delta > half {
                    self.pending.push_back(Item::Event(Event::CounterReset {
                        from: last,
                        to: raw,
                    }));
                    raw
                } else {
                    if delta > 1 {
                        self.pending.push_back(Item::Event(Event::Lost {
                            frames: delta - 1,
                            after_counter: last,
                        }));
                    }
                    last + delta
                }
            }
        };
        live.counter = Some((raw, unwrapped));
        let stamp = TimeS::from_seconds(acquired.timestamp_s).map(|timestamp_s| Stamp {
            timestamp_s,
            serial,
            counter: unwrapped,
        });
        let mut values = vec![0.0; self.columns];
        let result = live.assigner.assign(
            |c| acquired.channels.get(c).map_or(&[], Vec::as_slice),
            &mut values,
        );
        let item = if result.faults.is_empty() {
            let (id, line, time) = self.next_id();
            Item::Frame(Frame {
                id,
                line,
                time,
                stamp,
                wavelengths_nm: values,
                ghost_peaks: result.ghost_peaks,
            })
        } else {
            let message = result
                .faults
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("; ");
            self.reject(stamp, message)
        };
        // Events about the gap before this frame come first.
        self.pending.push_back(item);
        self.pending.pop_front()
    }
}

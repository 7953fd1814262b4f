//! Live acquisition from Python: `bragg_acq::Source` (a frames file, or an sm130 or
//! Hyperion interrogator by URL) as an iterator of items, and `bragg_acq`'s simulator
//! servers, for tests and demos without an instrument.
//!
//! Nothing here decides anything: the source's items (frames, error records, events)
//! are handed over as they come, errors as values; the socket waits happen with the GIL
//! released.

use std::net::{IpAddr, SocketAddr};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

use bragg::model::acquisition::PeakMap;
use bragg_acq::server::{self, Faults, Peaks, Running, ServeOptions};
use bragg_acq::{Event, Item, Limits, Source, SourceSpec};
use bragg_io::FrameId;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

/// Seconds from Python as a positive `Duration`.
fn seconds(what: &str, s: Option<f64>) -> PyResult<Option<Duration>> {
    s.map(|s| {
        Duration::try_from_secs_f64(s)
            .ok()
            .filter(|d| !d.is_zero())
            .ok_or_else(|| {
                PyValueError::new_err(format!("{what}: {s} is not a positive number of seconds"))
            })
    })
    .transpose()
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// One thing a source yields: a frame, a rejected frame's error record, or an event of a
/// live source (connected, timeout, lost frames, …). Errors are values: nothing raises.
#[pyclass(frozen, module = "bragg._bragg", name = "Item")]
pub struct PyItem {
    /// `"frame"`, `"rejected"` or `"event"`.
    #[pyo3(get)]
    kind: &'static str,
    /// A usable frame? (`kind == "frame"`)
    #[pyo3(get)]
    ok: bool,
    /// The frame's wavelengths in the sensor's column order, nm, shape (m,); None unless
    /// a frame.
    #[pyo3(get)]
    wavelengths_nm: Option<Py<PyAny>>,
    /// A rejected frame's reason; None otherwise.
    #[pyo3(get)]
    error: Option<String>,
    /// An event in words; None unless an event.
    #[pyo3(get)]
    event: Option<String>,
    /// The event's kind: `connected`, `connect_failed`, `disconnected`, `timeout`,
    /// `lost`, `counter_reset` (None unless an event).
    #[pyo3(get)]
    event_kind: Option<&'static str>,
    /// Frames the interrogator acquired that never arrived (a `lost` event), else None.
    #[pyo3(get)]
    lost_frames: Option<u64>,
    /// The frame's id: the file's (int or str), or the 0-based index in a live run.
    #[pyo3(get)]
    id: Option<Py<PyAny>>,
    /// 1-based line of a file, 1-based item number of a live run (frames and records).
    #[pyo3(get)]
    line: Option<u64>,
    /// `time_s`: the file's, or the host's seconds since the source opened.
    #[pyo3(get)]
    time_s: Option<f64>,
    /// The interrogator's timestamp, s.
    #[pyo3(get)]
    timestamp_s: Option<f64>,
    /// The interrogator's serial number.
    #[pyo3(get)]
    serial: Option<String>,
    /// The interrogator's acquisition counter (unwrapped).
    #[pyo3(get)]
    counter: Option<u64>,
    /// Peaks outside every window in this frame (live only).
    #[pyo3(get)]
    ghost_peaks: usize,
}

#[pymethods]
impl PyItem {
    fn __repr__(&self) -> String {
        match self.kind {
            "frame" => format!(
                "Item(frame, line={}, counter={})",
                self.line.unwrap_or(0),
                self.counter
                    .map_or_else(|| "None".to_owned(), |c| c.to_string())
            ),
            "rejected" => format!(
                "Item(rejected, line={}, error={:?})",
                self.line.unwrap_or(0),
                self.error.as_deref().unwrap_or("")
            ),
            _ => format!("Item(event, {:?})", self.event.as_deref().unwrap_or("")),
        }
    }
}

fn id_to_python(py: Python<'_>, id: &FrameId) -> PyResult<Option<Py<PyAny>>> {
    Ok(match id {
        FrameId::Index(i) => Some(i.into_pyobject(py)?.into_any().unbind()),
        FrameId::Integer(i) => Some(i.into_pyobject(py)?.into_any().unbind()),
        FrameId::Text(t) => Some(t.into_pyobject(py)?.into_any().unbind()),
        FrameId::None => None,
    })
}

fn event_kind(e: &Event) -> (&'static str, Option<u64>) {
    match e {
        Event::Connected { .. } => ("connected", None),
        Event::ConnectFailed { .. } => ("connect_failed", None),
        Event::Disconnected { .. } => ("disconnected", None),
        Event::Timeout { .. } => ("timeout", None),
        Event::Lost { frames, .. } => ("lost", Some(*frames)),
        Event::CounterReset { .. } => ("counter_reset", None),
        _ => ("other", None),
    }
}

fn to_python(py: Python<'_>, item: Item) -> PyResult<PyItem> {
    let empty = PyItem {
        kind: "event",
        ok: false,
        wavelengths_nm: None,
        error: None,
        event: None,
        event_kind: None,
        lost_frames: None,
        id: None,
        line: None,
        time_s: None,
        timestamp_s: None,
        serial: None,
        counter: None,
        ghost_peaks: 0,
    };
    Ok(match item {
        Item::Frame(f) => PyItem {
            kind: "frame",
            ok: true,
            id: id_to_python(py, &f.id)?,
            line: Some(f.line),
            time_s: f.time.as_ref().map(|t| t.value()),
            timestamp_s: f.stamp.as_ref().map(|s| s.timestamp_s.value()),
            counter: f.stamp.as_ref().map(|s| s.counter),
            serial: f.stamp.map(|s| s.serial),
            ghost_peaks: f.ghost_peaks,
            wavelengths_nm: Some(f.wavelengths_nm.into_pyarray(py).into_any().unbind()),
            ..empty
        },
        Item::Rejected(r) => PyItem {
            kind: "rejected",
            id: id_to_python(py, &r.id)?,
            line: Some(r.line),
            time_s: r.time.as_ref().map(|t| t.value()),
            timestamp_s: r.stamp.as_ref().map(|s| s.timestamp_s.value()),
            counter: r.stamp.as_ref().map(|s| s.counter),
            serial: r.stamp.map(|s| s.serial),
            error: Some(r.message),
            ..empty
        },
        Item::Event(e) => {
            let (kind, lost) = event_kind(&e);
            PyItem {
                event: Some(e.to_string()),
                event_kind: Some(kind),
                lost_frames: lost,
                ..empty
            }
        }
    })
}

/// Frames from a frames file or an interrogator, one `Item` at a time (iterate it).
#[pyclass(frozen, module = "bragg._bragg", name = "Interrogator")]
pub struct Interrogator {
    name: String,
    live: bool,
    columns: Vec<String>,
    /// None once closed.
    source: Mutex<Option<Source>>,
    /// Set by `close()`: a read waiting in another thread gives up within 50 ms.
    stop: Arc<AtomicBool>,
}

impl Interrogator {
    /// Open `url` for a sensor's `columns` (and its `acquisition` map, for an
    /// interrogator).
    pub fn open(
        url: &str,
        columns: &[String],
        map: Option<&PeakMap>,
        timeout_s: f64,
        frames: Option<u64>,
        duration_s: Option<f64>,
    ) -> PyResult<Interrogator> {
        let spec = SourceSpec::parse(url).map_err(PyValueError::new_err)?;
        if spec == SourceSpec::Stdin {
            return Err(PyValueError::new_err(
                "`-` (standard input) is not a source from Python; give a file or a URL",
            ));
        }
        let limits = Limits {
            frames,
            duration: seconds("duration_s", duration_s)?,
            timeout: seconds("timeout_s", Some(timeout_s))?,
        };
        let mut source = Source::open(&spec, columns, map, limits).map_err(|e| {
            // A file that cannot be read is an OSError; a header that is not the
            // sensor's, or an unusable acquisition map, a ValueError.
            if !spec.is_live() && e.starts_with("cannot read") {
                PyOSError::new_err(e)
            } else {
                PyValueError::new_err(e)
            }
        })?;
        let stop = Arc::new(AtomicBool::new(false));
        source.stop_on(Arc::clone(&stop));
        Ok(Interrogator {
            name: source.name().to_owned(),
            live: source.is_live(),
            columns: columns.to_vec(),
            source: Mutex::new(Some(source)),
            stop,
        })
    }
}

#[pymethods]
impl Interrogator {
    /// Open `url` (a frames file, `sm130://HOST[:PORT][?mode=buffered|streaming]`,
    /// `hyperion://HOST[:PORT][?stream_port=N]`) for `sensor`'s columns.
    #[new]
    #[pyo3(signature = (url, sensor, timeout_s = 2.0, frames = None, duration_s = None))]
    fn py_new(
        url: &str,
        sensor: PyRef<'_, crate::PySensor>,
        timeout_s: f64,
        frames: Option<u64>,
        duration_s: Option<f64>,
    ) -> PyResult<Interrogator> {
        Interrogator::open(
            url,
            sensor.plan.columns(),
            sensor.map.as_ref(),
            timeout_s,
            frames,
            duration_s,
        )
    }

    /// The source as named in messages (the file, or the URL with its defaults).
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// An interrogator (not a file)?
    #[getter]
    fn live(&self) -> bool {
        self.live
    }

    /// The sensor's columns: the order of each frame's `wavelengths_nm`.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.columns.clone()
    }

    /// Closed (by `close()`, or at the end of the stream)?
    #[getter]
    fn closed(&self, py: Python<'_>) -> bool {
        py.detach(|| lock(&self.source).is_none())
    }

    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// The next item, waiting (with the GIL released) at most about the timeout for a
    /// live source; StopIteration at the end of a file, at the `frames`/`duration_s`
    /// limit, or once closed.
    fn __next__(&self, py: Python<'_>) -> PyResult<Option<PyItem>> {
        let item = py.detach(|| {
            let mut source = lock(&self.source);
            let item = source.as_mut().and_then(Source::next_item);
            if item.is_none() {
                *source = None; // the end: the connection goes now
            }
            item
        });
        item.map(|i| to_python(py, i)).transpose()
    }

    /// Close the source (the connection or the file); iteration stops. Idempotent. A
    /// `next()` waiting for a frame in another thread returns (StopIteration) within about
    /// 50 ms rather than at the timeout.
    fn close(&self, py: Python<'_>) {
        self.stop.store(true, Ordering::Relaxed);
        let source = py.detach(|| lock(&self.source).take());
        drop(source);
    }

    fn __enter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __exit__(
        &self,
        py: Python<'_>,
        _exc_type: Option<&Bound<'_, PyAny>>,
        _exc: Option<&Bound<'_, PyAny>>,
        _tb: Option<&Bound<'_, PyAny>>,
    ) -> bool {
        self.close(py);
        false
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Interrogator({:?}, {})",
            self.name,
            if self.closed(py) { "closed" } else { "open" }
        )
    }
}

/// A simulator server (sm130 or Hyperion) serving rows of wavelengths as peaks, as `bragg
/// serve` does; stopped by `stop()` or when collected.
#[pyclass(frozen, module = "bragg._bragg", name = "Simulator")]
pub struct Simulator {
    url: String,
    addresses: Vec<SocketAddr>,
    running: Mutex<Option<Running>>,
}

/// The settings of [`serve`] besides the rows.
pub struct ServeSettings<'a> {
    /// `"sm130"` or `"hyperion"`.
    pub protocol: &'a str,
    /// Address to bind.
    pub host: &'a str,
    /// Port (0: a free one).
    pub port: u16,
    /// Rows per second, or one per poll.
    pub rate_hz: Option<f64>,
    /// Start again after the last row?
    pub looping: bool,
    /// Faults to inject.
    pub faults: Faults,
}

impl Simulator {
    /// Serve `rows` (each in `columns` order) on `map`'s channels.
    pub fn start(
        py: Python<'_>,
        map: &PeakMap,
        columns: &[String],
        rows: &[Vec<f64>],
        settings: &ServeSettings<'_>,
    ) -> PyResult<Simulator> {
        let ip: IpAddr = settings.host.parse().map_err(|_| {
            PyValueError::new_err(format!(
                "host: `{}` is not an IP address (e.g. 127.0.0.1 or ::1)",
                settings.host
            ))
        })?;
        if let Some(r) = settings.rate_hz
            && !(r > 0.0 && r.is_finite())
        {
            return Err(PyValueError::new_err(format!(
                "rate_hz: {r} is not a positive rate"
            )));
        }
        if settings.faults.granularity == 0 {
            return Err(PyValueError::new_err(
                "granularity: at least 1 count per nm",
            ));
        }
        let hyperion = match settings.protocol {
            "sm130" => false,
            "hyperion" => true,
            other => {
                return Err(PyValueError::new_err(format!(
                    "protocol: `{other}`; the simulators are \"sm130\" and \"hyperion\""
                )));
            }
        };
        let peaks = Peaks::new(map, columns, rows).map_err(PyValueError::new_err)?;
        let options = ServeOptions {
            bind: SocketAddr::new(ip, settings.port),
            rate_hz: settings.rate_hz,
            looping: settings.looping,
            faults: settings.faults,
        };
        let running = py
            .detach(|| {
                if hyperion {
                    server::serve_hyperion(peaks, &options)
                } else {
                    server::serve_sm130(peaks, &options)
                }
            })
            .map_err(|e| PyOSError::new_err(format!("cannot listen on {}: {e}", options.bind)))?;
        let addresses = running.addrs().to_vec();
        let host = |a: &SocketAddr| match a.ip() {
            IpAddr::V6(v6) => format!("[{v6}]"),
            IpAddr::V4(v4) => v4.to_string(),
        };
        let url = match addresses.as_slice() {
            [c, s] if hyperion => format!(
                "hyperion://{}:{}?stream_port={}",
                host(c),
                c.port(),
                s.port()
            ),
            [c, ..] => format!("sm130://{}:{}", host(c), c.port()),
            [] => return Err(PyOSError::new_err("the server bound no address")),
        };
        Ok(Simulator {
            url,
            addresses,
            running: Mutex::new(Some(running)),
        })
    }
}

#[pymethods]
impl Simulator {
    /// The URL a source connects to (`sm130://127.0.0.1:PORT`, `hyperion://…`).
    #[getter]
    fn url(&self) -> &str {
        &self.url
    }

    /// The bound (host, port) pairs: the sm130's port, or the Hyperion's command and
    /// peak-stream ports.
    #[getter]
    fn addresses(&self) -> Vec<(String, u16)> {
        self.addresses
            .iter()
            .map(|a| (a.ip().to_string(), a.port()))
            .collect()
    }

    /// Stop serving (waits for the server's threads, at most ~50 ms each). Idempotent.
    fn stop(&self, py: Python<'_>) {
        py.detach(|| {
            let running = lock(&self.running).take();
            if let Some(r) = running {
                r.stop();
            }
        });
    }

    /// Still serving?
    #[getter]
    fn running(&self, py: Python<'_>) -> bool {
        py.detach(|| lock(&self.running).is_some())
    }

    fn __enter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __exit__(
        &self,
        py: Python<'_>,
        _exc_type: Option<&Bound<'_, PyAny>>,
        _exc: Option<&Bound<'_, PyAny>>,
        _tb: Option<&Bound<'_, PyAny>>,
    ) -> bool {
        self.stop(py);
        false
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Simulator({:?}, {})",
            self.url,
            if self.running(py) {
                "running"
            } else {
                "stopped"
            }
        )
    }
}

//! Simulator servers: the wavelengths of a frames file served as an sm130 or a Hyperion
//! serves its peaks, for tests, demos and benches (`bragg serve`).
//!
//! Fibers go on the channels of the sensor's `acquisition` section, each channel's peaks
//! in ascending wavelength. Without a rate every poll (and every streamed frame, as fast
//! as the client reads) is the next row, and every connection starts at the first row;
//! with a rate, rows are released at that rate from the server's start (acquisitions, the
//! counter is the row's release index): `#GET_UNBUFFERED_DATA` (and Hyperion's
//! `#GetPeaks`) gets the latest, sm130 `#GET_DATA` the oldest of the last
//! [`SM130_BUFFER_DEPTH`] not yet served on the connection (the latest again when none is
//! left), and a stream sends every acquisition once, in order, from the latest when it
//! began. Faults can be injected: a dropped or a ghost peak every K frames, a disconnect
//! or a stall after N frames, an sm130 granularity other than 1e6.
//!
//! One thread per listener and per connection, blocking `std::net` sockets; every loop
//! checks the stop flag at least every 50 ms.

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use bragg_model::acquisition::PeakMap;
use bragg_wire::hyperion::{PeakFrame, Request, Response};
use bragg_wire::sm130::{self, Command, DataFrame, StatusHeader};
use bragg_wire::{Decoded, WireError};

/// Faults to inject.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Faults {
    /// Drop one peak (the first grating's of the lowest channel) in every K-th frame.
    pub drop_every: Option<u64>,
    /// Add a peak outside every window in every K-th frame.
    pub ghost_every: Option<u64>,
    /// Close each connection after N frames.
    pub disconnect_after: Option<u64>,
    /// Stop answering (keeping the connection open) after N frames.
    pub stall_after: Option<u64>,
    /// sm130 counts per nm.
    pub granularity: u32,
}

impl Default for Faults {
    fn default() -> Self {
        Faults {
            drop_every: None,
            ghost_every: None,
            disconnect_after: None,
            stall_after: None,
            granularity: sm130::DEFAULT_GRANULARITY,
        }
    }
}

impl Faults {
    /// Before the n-th frame (0-based) of a connection: should the connection end? After
    /// `disconnect_after` frames at once; after `stall_after` frames once the server
    /// stops, answering nothing until then (the connection kept open).
    fn end_before(&self, n: u64, stop: &AtomicBool) -> bool {
        if self.disconnect_after.is_some_and(|k| n >= k) {
            return true;
        }
        if self.stall_after.is_some_and(|k| n >= k) {
            while !stop.load(Ordering::Relaxed) {
                std::thread::sleep(TICK);
            }
            return true;
        }
        false
    }
}

/// How to serve.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// Address to bind (port 0: a free port). The Hyperion peak stream binds the next
    /// port (or a free one when the command port is 0).
    pub bind: SocketAddr,
    /// Release rows at this rate, Hz; `None`: one row per poll or streamed frame.
    pub rate_hz: Option<f64>,
    /// Start again at the first row after the last (otherwise a connection is closed
    /// after the last row).
    pub looping: bool,
    /// Faults to inject.
    pub faults: Faults,
}

/// The rows to serve, already laid out on channels.
#[derive(Debug, Clone)]
pub struct Peaks {
    /// Per row, per channel (index 0 is channel 1), ascending wavelengths, nm.
    rows: Vec<Vec<Vec<f64>>>,
    /// A wavelength outside every window, for ghost peaks.
    ghost_nm: f64,
    channels: usize,
}

impl Peaks {
    /// Lay out `rows` (each in `columns` order) on the map's channels.
    ///
    /// # Errors
    /// A column the map has no window for, or no rows.
    pub fn new(map: &PeakMap, columns: &[String], rows: &[Vec<f64>]) -> Result<Peaks, String> {
        if rows.is_empty() {
            return Err("no frames to serve".to_owned());
        }
        let mut place = Vec::with_capacity(columns.len());
        for c in columns {
            let (channel, _) = map
                .window_of(c)
                .ok_or_else(|| format!("the acquisition section gives no channel for `{c}`"))?;
            place.push(channel as usize - 1);
        }
        let channels = map.max_channel() as usize;
        let lowest = map
            .channels()
            .iter()
            .flat_map(|c| c.windows.iter().map(|w| w.low_nm))
            .fold(f64::INFINITY, f64::min);
        let laid = rows
            .iter()
            .map(|row| {
                let mut ch = vec![Vec::new(); channels];
                for (v, &c) in row.iter().zip(&place) {
                    ch[c].push(*v);
                }
                for c in &mut ch {
                    c.sort_by(f64::total_cmp);
                }
                ch
            })
            .collect();
        Ok(Peaks {
            rows: laid,
            ghost_nm: lowest - 1.0,
            channels,
        })
    }

    /// Rows available.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// No rows?
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
}

/// The acquisitions an sm130 keeps for `#GET_DATA` (4 s at 1 kHz): a client that falls
/// further behind loses the oldest, and sees the gap in the counter.
pub const SM130_BUFFER_DEPTH: u64 = 4096;

/// When rows are released, and which row an acquisition serves.
struct Clock {
    start: Instant,
    rate_hz: Option<f64>,
    looping: bool,
    rows: usize,
}

impl Clock {
    /// The row and acquisition counter of acquisition `k`, `None` past the last row.
    fn at(&self, k: u64) -> Option<(usize, u64)> {
        let rows = self.rows as u64;
        if k < rows {
            Some((k as usize, k))
        } else if self.looping && rows > 0 {
            Some(((k % rows) as usize, k))
        } else {
            None
        }
    }

    /// With a rate, the latest acquisition released (`None` without a rate).
    fn latest(&self) -> Option<u64> {
        self.rate_hz
            .map(|r| (self.start.elapsed().as_secs_f64() * r) as u64)
    }

    /// Which row the n-th frame (0-based) of a connection serves, `None` when done:
    /// without a rate the n-th row, with one the latest (`#GET_UNBUFFERED_DATA`).
    fn row(&self, n: u64) -> Option<(usize, u64)> {
        self.at(self.latest().unwrap_or(n))
    }

    /// With a rate: wait until acquisition `k` is released.
    fn wait_for(&self, k: u64, stop: &AtomicBool) {
        if let Some(r) = self.rate_hz {
            let due = Duration::from_secs_f64(k as f64 / r);
            loop {
                let now = self.start.elapsed();
                if now >= due || stop.load(Ordering::Relaxed) {
                    return;
                }
                std::thread::sleep((due - now).min(Duration::from_millis(50)));
            }
        }
    }
}

/// What a data frame of an sm130 connection serves.
enum Serve {
    /// `#GET_UNBUFFERED_DATA`: the latest acquisition.
    Latest,
    /// `#GET_DATA`: the oldest buffered one.
    Oldest,
    /// The next streamed frame.
    Streamed,
}

/// A connection's place in the acquisitions: what it was last served, for the modes that
/// hand out every acquisition once (a stream, a buffer) rather than the latest.
#[derive(Default)]
struct Cursor {
    next: Option<u64>,
}

impl Cursor {
    /// A stream's next frame: with a rate, every acquisition once in order from the
    /// latest when it began, each when it is released; without, the n-th row.
    fn streamed(&mut self, clock: &Clock, n: u64, stop: &AtomicBool) -> Option<(usize, u64)> {
        let Some(latest) = clock.latest() else {
            return clock.at(n);
        };
        let k = *self.next.get_or_insert(latest);
        clock.wait_for(k, stop);
        self.next = Some(k + 1);
        clock.at(k)
    }

    /// `#GET_DATA`: with a rate, the oldest acquisition not yet served (of the last
    /// [`SM130_BUFFER_DEPTH`]), or the latest again when every one was; without, the
    /// n-th row.
    fn buffered(&mut self, clock: &Clock, n: u64) -> Option<(usize, u64)> {
        let Some(latest) = clock.latest() else {
            return clock.at(n);
        };
        let next = self.next.get_or_insert(latest);
        if latest >= *next + SM130_BUFFER_DEPTH {
            *next = latest + 1 - SM130_BUFFER_DEPTH;
        }
        let k = if *next <= latest {
            *next += 1;
            *next - 1
        } else {
            latest
        };
        clock.at(k)
    }
}

/// The channels of one frame with the faults applied.
fn faulted(peaks: &Peaks, row: usize, n: u64, faults: &Faults) -> Vec<Vec<f64>> {
    let mut ch = peaks.rows[row].clone();
    let every = |k: Option<u64>| k.is_some_and(|k| k > 0 && (n + 1).is_multiple_of(k));
    if every(faults.drop_every)
        && let Some(c) = ch.iter_mut().find(|c| !c.is_empty())
    {
        c.remove(0);
    }
    if every(faults.ghost_every)
        && let Some(c) = ch.first_mut()
    {
        c.insert(0, peaks.ghost_nm);
    }
    ch
}

fn now() -> Duration {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or_default()
}

/// A running server; stopped when dropped.
pub struct Running {
    addrs: Vec<SocketAddr>,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
}

impl Running {
    /// The bound addresses: the sm130's one, or the Hyperion's command and stream ports.
    pub fn addrs(&self) -> &[SocketAddr] {
        &self.addrs
    }

    /// Stop and wait for the listeners.
    pub fn stop(mut self) {
        self.shutdown();
    }

    /// Block until stopped from elsewhere (never, for `bragg serve`: Ctrl-C ends it).
    pub fn wait(mut self) {
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        self.shutdown();
    }
}

const TICK: Duration = Duration::from_millis(50);

fn listen<F>(listener: TcpListener, stop: Arc<AtomicBool>, handle: F) -> JoinHandle<()>
where
    F: Fn(TcpStream, Arc<AtomicBool>) + Send + Sync + 'static,
{
    let handle = Arc::new(handle);
    std::thread::spawn(move || {
        if listener.set_nonblocking(true).is_err() {
            return;
        }
        let mut connections: Vec<JoinHandle<()>> = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            match listener.accept() {
                Ok((s, _)) => {
                    if s.set_nonblocking(false).is_err() || s.set_nodelay(true).is_err() {
                        continue;
                    }
                    let _ = s.set_read_timeout(Some(TICK));
                    let (h, stop) = (Arc::clone(&handle), Arc::clone(&stop));
                    connections.push(std::thread::spawn(move || h(s, stop)));
                    connections.retain(|c| !c.is_finished());
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    std::thread::sleep(Duration::from_millis(2))
                }
                Err(_) => std::thread::sleep(TICK),
            }
        }
        for c in connections {
            let _ = c.join();
        }
    })
}

/// Read from a socket with a short timeout, checking `stop`; `Ok(0)` at EOF.
fn read_some(s: &mut TcpStream, buf: &mut [u8], stop: &AtomicBool) -> io::Result<usize> {
    loop {
        if stop.load(Ordering::Relaxed) {
            return Ok(0);
        }
        match s.read(buf) {
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) => {}
            other => return other,
        }
    }
}

/// Serve `peaks` as an sm130.
///
/// # Errors
/// The address cannot be bound.
pub fn serve_sm130(peaks: Peaks, options: &ServeOptions) -> io::Result<Running> {
    if peaks.channels > sm130::CHANNELS {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "the sensor uses {} channels; an sm130 has 4",
                peaks.channels
            ),
        ));
    }
    let listener = TcpListener::bind(options.bind)?;
    let addr = listener.local_addr()?;
    let stop = Arc::new(AtomicBool::new(false));
    let peaks = Arc::new(peaks);
    let options = options.clone();
    let start = Instant::now();
    let thread = listen(listener, Arc::clone(&stop), move |s, stop| {
        let clock = Clock {
            start,
            rate_hz: options.rate_hz,
            looping: options.looping,
            rows: peaks.len(),
        };
        let _ = sm130_connection(s, &peaks, &options.faults, &clock, &stop);
    });
    Ok(Running {
        addrs: vec![addr],
        stop,
        threads: vec![thread],
    })
}

fn sm130_frame(peaks: &Peaks, row: usize, n: u64, counter: u64, faults: &Faults) -> Vec<u8> {
    let ch = faulted(peaks, row, n, faults);
    let g = faults.granularity;
    let raw: [Vec<i32>; 4] = std::array::from_fn(|c| {
        ch.get(c)
            .map(|p| {
                p.iter()
                    .filter_map(|&nm| sm130::raw_from_nm(nm, g))
                    .collect()
            })
            .unwrap_or_default()
    });
    let t = now();
    let header = StatusHeader {
        counter: counter as u16,
        serial_number: SM130_SERIAL,
        timestamp_s: t.as_secs() as u32,
        timestamp_us: t.subsec_micros(),
        granularity: g,
        wavelength_start: sm130::raw_from_nm(1510.0, g).unwrap_or(0) as u32,
        wavelength_end: sm130::raw_from_nm(1590.0, g).unwrap_or(0) as u32,
        ..StatusHeader::default()
    };
    let mut out = Vec::with_capacity(128);
    if let Ok(frame) = DataFrame::new(header, raw) {
        frame.encode_reply(false, &mut out);
    }
    out
}

/// The simulator's sm130 serial number.
pub const SM130_SERIAL: u32 = 130_001;
/// The simulator's identification string.
pub const SM130_IDN: &str = "Micron Optics,sm130-700,bragg simulator,1.0";

fn text_reply(text: &str, out: &mut Vec<u8>) {
    let _ = sm130::encode_reply(text.as_bytes(), out);
}

fn sm130_connection(
    mut s: TcpStream,
    peaks: &Peaks,
    faults: &Faults,
    clock: &Clock,
    stop: &AtomicBool,
) -> io::Result<()> {
    // Commands are read on their own thread so that a streaming connection still hears
    // `#SET_STREAMING_DATA 0`.
    let (tx, rx) = mpsc::channel::<Result<Command, WireError>>();
    let mut reader = s.try_clone()?;
    let reader_stop = Arc::new(AtomicBool::new(false));
    let rs = Arc::clone(&reader_stop);
    let reader_thread = std::thread::spawn(move || {
        let mut buf = Vec::new();
        let mut chunk = [0u8; 512];
        loop {
            match read_some(&mut reader, &mut chunk, &rs) {
                Ok(0) | Err(_) => return,
                Ok(n) => buf.extend_from_slice(&chunk[..n]),
            }
            loop {
                match sm130::split_line(&buf) {
                    Ok(Decoded::Complete(range, used)) => {
                        let c = Command::parse(&buf[range]);
                        buf.drain(..used);
                        if tx.send(c).is_err() {
                            return;
                        }
                    }
                    Ok(Decoded::Incomplete(_)) => break,
                    Err(e) => {
                        let _ = tx.send(Err(e));
                        return;
                    }
                }
            }
        }
    });
    let result = (|| -> io::Result<()> {
        let mut n: u64 = 0;
        let mut streaming = false;
        let (mut stream, mut buffer) = (Cursor::default(), Cursor::default());
        let mut out = Vec::with_capacity(256);
        loop {
            if stop.load(Ordering::Relaxed) {
                return Ok(());
            }
            let command = if streaming {
                match rx.try_recv() {
                    Ok(c) => Some(c),
                    Err(mpsc::TryRecvError::Empty) => None,
                    Err(mpsc::TryRecvError::Disconnected) => return Ok(()),
                }
            } else {
                match rx.recv_timeout(TICK) {
                    Ok(c) => Some(c),
                    Err(mpsc::RecvTimeoutError::Timeout) => continue,
                    Err(mpsc::RecvTimeoutError::Disconnected) => return Ok(()),
                }
            };
            out.clear();
            let data = match command {
                None => Some(Serve::Streamed),
                Some(Ok(Command::GetData)) => Some(Serve::Oldest),
                Some(Ok(Command::GetUnbufferedData)) => Some(Serve::Latest),
                Some(Ok(Command::SetStreaming(on))) => {
                    if on && !streaming {
                        stream = Cursor::default();
                    }
                    streaming = on;
                    text_reply(
                        &format!("Streaming data {}", if on { "on" } else { "off" }),
                        &mut out,
                    );
                    None
                }
                Some(Ok(Command::Idn)) => {
                    text_reply(SM130_IDN, &mut out);
                    None
                }
                Some(Ok(Command::GetSn)) => {
                    text_reply(&SM130_SERIAL.to_string(), &mut out);
                    None
                }
                Some(Ok(Command::Other { name, .. })) => {
                    if name.starts_with("SET_") || name.starts_with("FLUSH") {
                        text_reply("Command accepted", &mut out);
                    } else {
                        text_reply(&format!("ERROR: unknown command #{name}"), &mut out);
                    }
                    None
                }
                Some(Err(e)) => {
                    text_reply(&format!("ERROR: {e}"), &mut out);
                    None
                }
            };
            if let Some(kind) = data {
                if faults.end_before(n, stop) {
                    return Ok(());
                }
                let served = match kind {
                    Serve::Oldest => buffer.buffered(clock, n),
                    Serve::Latest => clock.row(n),
                    Serve::Streamed => stream.streamed(clock, n, stop),
                };
                let Some((row, counter)) = served else {
                    return Ok(());
                };
                let frame = sm130_frame(peaks, row, n, counter, faults);
                if streaming {
                    // The same frame with the sync token: re-encode its body.
                    let body = &frame[sm130::LENGTH_DIGITS..];
                    let mut synced = body.to_vec();
                    synced.extend_from_slice(sm130::SYNC);
                    let _ = sm130::encode_reply(&synced, &mut out);
                } else {
                    out.extend_from_slice(&frame);
                }
                n += 1;
            }
            s.write_all(&out)?;
        }
    })();
    reader_stop.store(true, Ordering::Relaxed);
    let _ = s.shutdown(std::net::Shutdown::Both);
    let _ = reader_thread.join();
    result
}

/// The simulator's Hyperion serial number.
pub const HYPERION_SERIAL: &str = "HIA-SIM-0001";

/// Serve `peaks` as a Hyperion: commands on `options.bind`, the peak stream on the next
/// port (a free one when binding port 0).
///
/// # Errors
/// An address cannot be bound.
pub fn serve_hyperion(peaks: Peaks, options: &ServeOptions) -> io::Result<Running> {
    let commands = TcpListener::bind(options.bind)?;
    let addr = commands.local_addr()?;
    let mut stream_addr = options.bind;
    stream_addr.set_port(if options.bind.port() == 0 {
        0
    } else {
        options.bind.port().checked_add(1).ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                "no port after 65535 for the peak stream",
            )
        })?
    });
    let stream = TcpListener::bind(stream_addr)?;
    let stream_addr = stream.local_addr()?;
    let stop = Arc::new(AtomicBool::new(false));
    let peaks = Arc::new(peaks);
    let start = Instant::now();
    let options = options.clone();
    let (p1, o1) = (Arc::clone(&peaks), options.clone());
    let t1 = listen(commands, Arc::clone(&stop), move |s, stop| {
        let clock = Clock {
            start,
            rate_hz: o1.rate_hz,
            looping: o1.looping,
            rows: p1.len(),
        };
        let _ = hyperion_commands(s, &p1, &o1.faults, &clock, &stop);
    });
    let t2 = listen(stream, Arc::clone(&stop), move |s, stop| {
        let clock = Clock {
            start,
            rate_hz: options.rate_hz,
            looping: options.looping,
            rows: peaks.len(),
        };
        let _ = hyperion_stream(s, &peaks, &options.faults, &clock, &stop);
    });
    Ok(Running {
        addrs: vec![addr, stream_addr],
        stop,
        threads: vec![t1, t2],
    })
}

fn hyperion_peaks(peaks: &Peaks, row: usize, n: u64, counter: u64, faults: &Faults) -> Vec<u8> {
    let ch = faulted(peaks, row, n, faults);
    let t = now();
    let mut content = Vec::with_capacity(256);
    if let Ok(f) = PeakFrame::new(1, counter, t.as_secs() as u32, t.subsec_nanos(), ch) {
        f.encode(&mut content);
    }
    content
}

fn hyperion_commands(
    mut s: TcpStream,
    peaks: &Peaks,
    faults: &Faults,
    clock: &Clock,
    stop: &AtomicBool,
) -> io::Result<()> {
    let mut buf = Vec::new();
    let mut chunk = [0u8; 512];
    let mut n: u64 = 0;
    let mut out = Vec::new();
    loop {
        let request = loop {
            match Request::split(&buf) {
                Ok(Decoded::Complete(r, used)) => {
                    buf.drain(..used);
                    break Ok(r);
                }
                Ok(Decoded::Incomplete(_)) => {}
                Err(e) => break Err(e),
            }
            match read_some(&mut s, &mut chunk, stop)? {
                0 => return Ok(()),
                k => buf.extend_from_slice(&chunk[..k]),
            }
        };
        let response = match request {
            Err(e) => {
                // The framing is lost: answer once and close.
                let r = Response {
                    status: 1,
                    kind: 0,
                    message: e.to_string(),
                    content: Vec::new(),
                };
                out.clear();
                let _ = r.encode(&mut out);
                s.write_all(&out)?;
                return Ok(());
            }
            Ok(r) => match r.command.to_ascii_lowercase().as_str() {
                "#getserialnumber" => Response::ok(HYPERION_SERIAL.as_bytes().to_vec()),
                "#isready" => Response::ok(vec![1]),
                "#getdutchannelcount" => {
                    Response::ok((peaks.channels.max(4) as u32).to_le_bytes().to_vec())
                }
                "#getmaximumpeakcountperdutchannel" => Response::ok(
                    (bragg_wire::MAX_PEAKS_PER_CHANNEL as u32)
                        .to_le_bytes()
                        .to_vec(),
                ),
                "#getfirmwareversion" | "#getfpgaversion" => {
                    Response::ok(b"bragg-simulator-1.0".to_vec())
                }
                "#getinstrumentname" => Response::ok(b"bragg simulator".to_vec()),
                "#getpeaks" => match clock.row(n) {
                    Some((row, counter)) => {
                        let c = hyperion_peaks(peaks, row, n, counter, faults);
                        n += 1;
                        Response::ok(c)
                    }
                    None => Response {
                        status: 1,
                        kind: 0,
                        message: "no more frames".to_owned(),
                        content: Vec::new(),
                    },
                },
                _ => Response {
                    status: 1,
                    kind: 0,
                    message: format!("unknown command {}", r.command),
                    content: Vec::new(),
                },
            },
        };
        out.clear();
        let _ = response.encode(&mut out);
        s.write_all(&out)?;
    }
}

fn hyperion_stream(
    mut s: TcpStream,
    peaks: &Peaks,
    faults: &Faults,
    clock: &Clock,
    stop: &AtomicBool,
) -> io::Result<()> {
    let mut out = Vec::with_capacity(512);
    let mut n: u64 = 0;
    let mut cursor = Cursor::default();
    loop {
        if stop.load(Ordering::Relaxed) {
            return Ok(());
        }
        if faults.end_before(n, stop) {
            return Ok(());
        }
        // With a rate, each released row once, from the latest at connection time.
        let Some((row, counter)) = cursor.streamed(clock, n, stop) else {
            return Ok(());
        };
        let content = hyperion_peaks(peaks, row, n, counter, faults);
        out.clear();
        let _ = Response::ok(content).encode(&mut out);
        s.write_all(&out)?;
        n += 1;
    }
}

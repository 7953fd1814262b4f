//! The transports: a [`Publisher`] takes shapes from the reconstruction loop without
//! ever waiting on the network, and sender threads write the latest one to OpenIGTLink
//! peers at a bounded rate.
//!
//! - **Latest value, not a queue.** [`Publisher::publish`] overwrites one shared slot
//!   (a short lock, no I/O under it) and wakes the senders. Each connection has its own
//!   thread that sends the newest shape at most `rate_hz` times a second; shapes it never
//!   saw are *skipped display frames*, counted in [`Stats`]. A slow or stalled peer
//!   delays only its own thread (a write that makes no progress for
//!   [`WRITE_TIMEOUT`] drops that connection); data frames are never lost or delayed.
//! - **Peers come and go.** As a client ([`Target::Connect`], e.g. to 3D Slicer's
//!   OpenIGTLinkIF server on port 18944) the sender connects, and after a refused
//!   connection or a lost one tries again every [`RETRY`] until the stream ends; a Slicer
//!   restart is an [`Event`], not an error. As a server ([`Target::Listen`]) it accepts
//!   up to [`MAX_CLIENTS`] clients at a time, each served from the moment it connects.
//! - **Incoming bytes are read and dropped** (a peer's own messages, e.g. Slicer's
//!   `STATUS`), so a peer that talks never fills its socket and stalls.
//! - [`Publisher::finish`] sends each connected peer the last shape (rate limit aside),
//!   closes the connections and returns the [`Stats`].

use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant, SystemTime};

use thiserror::Error;

use crate::codec::Timestamp;
use crate::shape::{Devices, Shape, encode_shape};

/// A write that makes no progress for this long drops the connection.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(1);
/// Time between connection attempts of a client.
pub const RETRY: Duration = Duration::from_millis(500);
/// Most clients served at once by a listener.
pub const MAX_CLIENTS: usize = 16;
/// The default display rate, Hz (a monitor's order of magnitude).
pub const DEFAULT_RATE_HZ: f64 = 30.0;
/// The highest display rate accepted, Hz.
pub const MAX_RATE_HZ: f64 = 1000.0;
/// How many send latencies [`Stats`] keeps (the first ones).
pub const MAX_LATENCY_SAMPLES: usize = 1 << 16;

/// Where the shapes go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// Connect to a server at `HOST:PORT` (resolved at each attempt).
    Connect(String),
    /// Listen at this address and serve every client.
    Listen(SocketAddr),
}

/// A checked display rate, Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rate(f64);

/// A rate outside (0, [`MAX_RATE_HZ`]].
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[error("a display rate of {0} Hz; expected a number in (0, 1000]")]
pub struct RateError(pub f64);

impl Rate {
    /// Check a rate.
    ///
    /// # Errors
    /// Not in (0, 1000] (NaN included).
    pub fn new(hz: f64) -> Result<Rate, RateError> {
        if hz > 0.0 && hz <= MAX_RATE_HZ {
            Ok(Rate(hz))
        } else {
            Err(RateError(hz))
        }
    }

    /// The rate, Hz.
    pub fn hz(self) -> f64 {
        self.0
    }

    fn period(self) -> Duration {
        Duration::from_secs_f64(1.0 / self.0)
    }
}

impl Default for Rate {
    fn default() -> Rate {
        Rate(DEFAULT_RATE_HZ)
    }
}

/// What a [`Publisher`] is asked to do.
#[derive(Debug, Clone)]
pub struct Config {
    /// Where to.
    pub target: Target,
    /// Device names and the curvature attribute.
    pub devices: Devices,
    /// Most shapes sent per second to each peer.
    pub rate: Rate,
}

/// Something a user may want to know about the connections (printed by the CLI).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Event {
    /// Listening at this address.
    Listening(SocketAddr),
    /// A peer connected (or was connected to).
    Connected(SocketAddr),
    /// A peer is gone; the reason in words.
    Disconnected(SocketAddr, String),
    /// A client's server is not there (yet); it keeps trying. Said once per outage.
    Waiting(String, String),
    /// A listener refused a client over [`MAX_CLIENTS`].
    Refused(SocketAddr),
}

impl std::fmt::Display for Event {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Event::Listening(a) => write!(f, "OpenIGTLink: listening on {a}"),
            Event::Connected(a) => write!(f, "OpenIGTLink: {a} connected"),
            Event::Disconnected(a, why) => {
                write!(
                    f,
                    "OpenIGTLink: {a} disconnected ({why}); the stream goes on"
                )
            }
            Event::Waiting(t, why) => write!(
                f,
                "OpenIGTLink: no server at {t} ({why}); retrying every {} ms",
                RETRY.as_millis()
            ),
            Event::Refused(a) => {
                write!(f, "OpenIGTLink: refused {a}: already {MAX_CLIENTS} clients")
            }
        }
    }
}

/// Where events go.
pub type EventSink = Arc<dyn Fn(&Event) + Send + Sync>;

/// What the senders did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stats {
    /// Shapes published.
    pub published: u64,
    /// Shapes sent (a `POLYDATA` and a `TRANSFORM` each), over all connections.
    pub sent: u64,
    /// Shapes a connected peer never got because a newer one replaced them first (the
    /// rate limit, or a slow peer), over all connections.
    pub skipped: u64,
    /// Connections made or accepted.
    pub connections: u64,
    /// Time from [`Publisher::publish`] to the shape's messages written to the socket,
    /// µs, for the first [`MAX_LATENCY_SAMPLES`] sends.
    pub latencies_us: Vec<u32>,
}

impl Stats {
    /// A latency quantile in µs (nearest rank), if any send happened.
    pub fn latency_quantile_us(&self, q: f64) -> Option<u32> {
        let mut v = self.latencies_us.clone();
        if v.is_empty() {
            return None;
        }
        v.sort_unstable();
        let rank = ((q.clamp(0.0, 1.0) * v.len() as f64).ceil() as usize).clamp(1, v.len());
        Some(v[rank - 1])
    }
}

/// The slot the reconstruction writes and the senders read.
struct Slot {
    /// Incremented by each publish; 0 = nothing yet.
    generation: u64,
    shape: Shape,
    published_at: Option<Instant>,
    timestamp: Timestamp,
    closed: bool,
    /// Senders waiting on [`Shared::wake`] (they count themselves under the lock), so
    /// a publish that no one waits for makes no wake-up call: between its sends a
    /// rate-limited sender sleeps instead.
    waiting: usize,
}

struct Shared {
    slot: Mutex<Slot>,
    wake: Condvar,
    closed: AtomicBool,
    sent: AtomicU64,
    skipped: AtomicU64,
    connections: AtomicU64,
    clients: AtomicUsize,
    latencies: Mutex<Vec<u32>>,
    events: EventSink,
    devices: Devices,
    rate: Rate,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Slot> {
        // A sender that panicked cannot leave the slot half-written in a way that
        // matters (it only copies out); carry on with the data.
        self.slot.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn closed(&self) -> bool {
        self.closed.load(Ordering::Acquire)
    }

    /// Sleep up to `d`, returning early when the stream closes.
    fn pause(&self, d: Duration) {
        let end = Instant::now() + d;
        while !self.closed() {
            let now = Instant::now();
            if now >= end {
                break;
            }
            thread::sleep((end - now).min(Duration::from_millis(20)));
        }
    }
}

/// Why a publisher could not start.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum StartError {
    /// The listening socket could not be bound.
    #[error("cannot listen on {addr}: {source}")]
    Listen {
        /// The address.
        addr: SocketAddr,
        /// The cause.
        source: io::Error,
    },
    /// A thread could not be started.
    #[error("cannot start the OpenIGTLink sender: {0}")]
    Thread(io::Error),
}

/// The reconstruction's side: publish shapes, finish at the end.
pub struct Publisher {
    shared: Arc<Shared>,
    main: Option<JoinHandle<()>>,
    connections: Arc<Mutex<Vec<JoinHandle<()>>>>,
    local_addr: Option<SocketAddr>,
    published: u64,
}

impl Publisher {
    /// Start the sender (binding the listener first, so its address is known).
    ///
    /// # Errors
    /// The listener cannot be bound, or a thread not started.
    pub fn start(config: Config, events: EventSink) -> Result<Publisher, StartError> {
        let shared = Arc::new(Shared {
            slot: Mutex::new(Slot {
                generation: 0,
                shape: Shape::default(),
                published_at: None,
                timestamp: Timestamp::default(),
                closed: false,
                waiting: 0,
            }),
            wake: Condvar::new(),
            closed: AtomicBool::new(false),
            sent: AtomicU64::new(0),
            skipped: AtomicU64::new(0),
            connections: AtomicU64::new(0),
            clients: AtomicUsize::new(0),
            latencies: Mutex::new(Vec::new()),
            events,
            devices: config.devices,
            rate: config.rate,
        });
        let connections = Arc::new(Mutex::new(Vec::new()));
        let (main, local_addr) = match config.target {
            Target::Connect(target) => {
                let s = Arc::clone(&shared);
                let handle = thread::Builder::new()
                    .name("igtl-client".into())
                    .spawn(move || run_client(&s, &target))
                    .map_err(StartError::Thread)?;
                (handle, None)
            }
            Target::Listen(addr) => {
                let listener = TcpListener::bind(addr)
                    .and_then(|l| l.set_nonblocking(true).map(|()| l))
                    .map_err(|source| StartError::Listen { addr, source })?;
                let local = listener
                    .local_addr()
                    .map_err(|source| StartError::Listen { addr, source })?;
                (shared.events)(&Event::Listening(local));
                let s = Arc::clone(&shared);
                let c = Arc::clone(&connections);
                let handle = thread::Builder::new()
                    .name("igtl-listen".into())
                    .spawn(move || run_listener(&s, &listener, &c))
                    .map_err(StartError::Thread)?;
                (handle, Some(local))
            }
        };
        Ok(Publisher {
            shared,
            main: Some(main),
            connections,
            local_addr,
            published: 0,
        })
    }

    /// The listening address ([`Target::Listen`] only; port 0 resolved).
    pub fn local_addr(&self) -> Option<SocketAddr> {
        self.local_addr
    }

    /// Offer a shape. Never waits on the network: copies into the slot (reusing its
    /// buffer) and wakes the senders.
    /// `rotation` is the tip frame, row-major (see [`Shape::tip_rotation`]).
    pub fn publish(
        &mut self,
        centerline_mm: &[[f64; 3]],
        tip_mm: [f64; 3],
        rotation: [[f64; 3]; 3],
    ) {
        let now = Instant::now();
        let timestamp = Timestamp::from_system_time(SystemTime::now());
        let waiting = {
            let mut slot = self.shared.lock();
            slot.shape.set(centerline_mm, tip_mm, rotation);
            slot.generation += 1;
            slot.published_at = Some(now);
            slot.timestamp = timestamp;
            slot.waiting
        };
        self.published += 1;
        if waiting > 0 {
            self.shared.wake.notify_all();
        }
    }

    /// Send the last shape to each connected peer, close everything, and report.
    pub fn finish(mut self) -> Stats {
        self.close();
        self.stats()
    }

    fn close(&mut self) {
        self.shared.closed.store(true, Ordering::Release);
        self.shared.lock().closed = true;
        self.shared.wake.notify_all();
        if let Some(main) = self.main.take() {
            let _ = main.join();
        }
        let handles: Vec<_> =
            std::mem::take(&mut *self.connections.lock().unwrap_or_else(|e| e.into_inner()));
        for h in handles {
            let _ = h.join();
        }
    }

    fn stats(&self) -> Stats {
        let s = &self.shared;
        Stats {
            published: self.published,
            sent: s.sent.load(Ordering::Relaxed),
            skipped: s.skipped.load(Ordering::Relaxed),
            connections: s.connections.load(Ordering::Relaxed),
            latencies_us: s
                .latencies
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .clone(),
        }
    }
}

impl Drop for Publisher {
    fn drop(&mut self) {
        if self.main.is_some() {
            self.close();
        }
    }
}

fn resolve(target: &str) -> io::Result<SocketAddr> {
    target
        .to_socket_addrs()?
        .next()
        .ok_or_else(|| io::Error::new(io::ErrorKind::NotFound, "no address"))
}

fn run_client(shared: &Arc<Shared>, target: &str) {
    let mut waiting_said = false;
    while !shared.closed() {
        let attempt =
            resolve(target).and_then(|a| TcpStream::connect_timeout(&a, RETRY.max(WRITE_TIMEOUT)));
        match attempt {
            Ok(stream) => {
                waiting_said = false;
                serve(shared, stream);
            }
            Err(e) => {
                if !waiting_said {
                    (shared.events)(&Event::Waiting(target.to_owned(), e.to_string()));
                    waiting_said = true;
                }
            }
        }
        shared.pause(RETRY);
    }
}

fn run_listener(
    shared: &Arc<Shared>,
    listener: &TcpListener,
    connections: &Arc<Mutex<Vec<JoinHandle<()>>>>,
) {
    while !shared.closed() {
        match listener.accept() {
            Ok((stream, peer)) => {
                if shared.clients.load(Ordering::Acquire) >= MAX_CLIENTS {
                    (shared.events)(&Event::Refused(peer));
                    continue;
                }
                let s = Arc::clone(shared);
                let spawned = thread::Builder::new()
                    .name("igtl-peer".into())
                    .spawn(move || serve(&s, stream));
                if let Ok(h) = spawned {
                    let mut list = connections.lock().unwrap_or_else(|e| e.into_inner());
                    list.retain(|h| !h.is_finished());
                    list.push(h);
                }
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                thread::sleep(Duration::from_millis(10));
            }
            Err(_) => thread::sleep(Duration::from_millis(50)),
        }
    }
}

/// Serve one connection until it fails or the stream closes.
fn serve(shared: &Arc<Shared>, stream: TcpStream) {
    let Ok(peer) = stream.peer_addr() else {
        return;
    };
    shared.clients.fetch_add(1, Ordering::AcqRel);
    shared.connections.fetch_add(1, Ordering::Relaxed);
    let outcome = send_loop(shared, &stream, peer);
    let _ = stream.shutdown(Shutdown::Both);
    shared.clients.fetch_sub(1, Ordering::AcqRel);
    if let Err(e) = outcome {
        (shared.events)(&Event::Disconnected(peer, e.to_string()));
    }
}

fn send_loop(shared: &Arc<Shared>, stream: &TcpStream, peer: SocketAddr) -> io::Result<()> {
    // The listener's socket is non-blocking; a served one blocks, with a bound.
    stream.set_nonblocking(false)?;
    stream.set_write_timeout(Some(WRITE_TIMEOUT))?;
    stream.set_nodelay(true)?;
    // Drain what the peer sends; ends when the socket is shut down.
    if let Ok(mut reader) = stream.try_clone() {
        let _ = thread::Builder::new()
            .name("igtl-drain".into())
            .spawn(move || {
                let mut sink = [0u8; 4096];
                while matches!(reader.read(&mut sink), Ok(n) if n > 0) {}
            });
    }
    let mut writer = stream;
    let period = shared.rate.period();
    let mut shape = Shape::default();
    let mut buffer = Vec::with_capacity(4096);
    // What was in the slot when this peer connected counts as unseen, not skipped.
    let mut last = shared.lock().generation.saturating_sub(1);
    // Said once this peer is served: every shape published from now on reaches it or is
    // counted as skipped.
    (shared.events)(&Event::Connected(peer));
    let mut next_send = Instant::now();
    loop {
        let (generation, published_at, timestamp) = {
            let mut slot = shared.lock();
            while slot.generation == last && !slot.closed {
                slot.waiting += 1;
                slot = shared
                    .wake
                    .wait_timeout(slot, Duration::from_millis(200))
                    .map(|(g, _)| g)
                    .unwrap_or_else(|e| e.into_inner().0);
                slot.waiting -= 1;
            }
            if slot.generation == last {
                return Ok(()); // closed, everything sent
            }
            if !slot.closed {
                let now = Instant::now();
                if now < next_send {
                    drop(slot);
                    thread::sleep(next_send - now);
                    continue; // take whatever is newest after the pause
                }
            }
            shape.copy_from(&slot.shape);
            (slot.generation, slot.published_at, slot.timestamp)
        };
        buffer.clear();
        encode_shape(&mut buffer, &shape, &shared.devices, timestamp);
        writer.write_all(&buffer)?;
        let sent_at = Instant::now();
        if let Some(at) = published_at {
            let us = u32::try_from(sent_at.duration_since(at).as_micros()).unwrap_or(u32::MAX);
            let mut l = shared.latencies.lock().unwrap_or_else(|e| e.into_inner());
            if l.len() < MAX_LATENCY_SAMPLES {
                l.push(us);
            }
        }
        shared.sent.fetch_add(1, Ordering::Relaxed);
        shared
            .skipped
            .fetch_add(generation - last - 1, Ordering::Relaxed);
        last = generation;
        next_send = sent_at + period;
    }
}

//! # bragg-view — the shape, live, in a browser
//!
//! A live output stage beside the engine: a [`ViewState`] in (the latest shape, the
//! node curvatures against the limit, the frame counts), HTTP out. [`Viewer`] serves,
//! on a loopback address:
//!
//! - `GET /` — the page ([`PAGE`], embedded in the binary: no network assets). It draws
//!   the centreline (2-D for planar sensors; 3-D for spatial ones, rotatable by dragging),
//!   the tip trace, each node's curvature against the strain limit, the rejected frames
//!   and the frame rate, and writes what it drew into `#drawn`'s data attributes (for the
//!   end-to-end test and for anyone scripting the page).
//! - `GET /events` — Server-Sent Events: the latest state as one JSON object per event,
//!   at most [`MAX_EVENT_HZ`] per second per client; a newer state replaces an unsent one,
//!   so a slow browser loses display frames, never data frames. `/events?once` long-polls
//!   (one new state per response); the page uses it when opened as `/?longpoll`.
//! - `GET /state` — the latest state as JSON (polling, scripts).
//!
//! The HTTP is hand-written over `std::net` (see ARCHITECTURE.md): three GET routes,
//! `Connection: close`, request heads bounded to [`MAX_REQUEST_BYTES`] and read with a
//! timeout, at most [`MAX_CLIENTS`] connections at once.
//!
//! [`report`] renders a recording as one self-contained HTML page (`bragg report`).
//!
//! Not for: reconstruction (the engine's), reading frames or pacing a replay (the
//! CLI's), or serving anything beyond loopback by default.

pub mod report;

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use serde::Serialize;

/// The page, embedded.
pub const PAGE: &str = include_str!("page.html");
/// Most events per second per client.
pub const MAX_EVENT_HZ: f64 = 30.0;
/// Longest request head read, bytes.
pub const MAX_REQUEST_BYTES: usize = 8192;
/// Most connections served at once.
pub const MAX_CLIENTS: usize = 32;
/// How long a long-polling (`/events?once`) request waits for a new state.
pub const LONG_POLL: Duration = Duration::from_secs(2);
/// The reconnection delay the events ask the browser for, ms.
pub const RETRY_MS: u32 = 100;
/// How long a request head may take to arrive.
pub const REQUEST_TIMEOUT: Duration = Duration::from_secs(5);

/// What the page shows: the latest good frame and the stream's counts.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ViewState {
    /// Incremented by [`Viewer::update`]; 0 before the first.
    pub seq: u64,
    /// The latest good frame's id, as text (empty without one).
    pub frame: String,
    /// Its `time_s`, if the input had one.
    pub time_s: Option<f64>,
    /// Spatial sensor (3-D view) or planar (2-D).
    pub spatial: bool,
    /// Flexible length, mm (the page's scale).
    pub length_mm: f64,
    /// Centreline points, mm, in the manipulator frame.
    pub centerline_mm: Vec<[f64; 3]>,
    /// Tip, mm.
    pub tip_mm: [f64; 3],
    /// Node ids, in the plan's order.
    pub nodes: Vec<String>,
    /// Curvature magnitude per node, 1/mm.
    pub curvature_per_mm: Vec<f64>,
    /// The curvature at which the fiber reaches its strain limit, 1/mm (`null` when
    /// unbounded).
    pub curvature_limit_per_mm: Option<f64>,
    /// Good frames so far.
    pub frames: u64,
    /// Rejected frames so far.
    pub rejected: u64,
    /// The last rejection's reason.
    pub last_error: Option<String>,
    /// The source has ended (the page keeps the last shape).
    pub ended: bool,
}

struct Shared {
    state: Mutex<ViewState>,
    wake: Condvar,
    closed: AtomicBool,
    clients: AtomicUsize,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, ViewState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// Why the viewer could not start.
#[derive(Debug, thiserror::Error)]
#[error("cannot listen on {addr}: {source}")]
pub struct StartError {
    /// The address.
    pub addr: SocketAddr,
    /// The cause.
    pub source: io::Error,
}

/// The HTTP server.
pub struct Viewer {
    shared: Arc<Shared>,
    addr: SocketAddr,
    accept: Option<JoinHandle<()>>,
}

impl Viewer {
    /// Bind and start serving.
    ///
    /// # Errors
    /// The address cannot be bound.
    pub fn start(addr: SocketAddr) -> Result<Viewer, StartError> {
        let listener = TcpListener::bind(addr)
            .and_then(|l| l.set_nonblocking(true).map(|()| l))
            .map_err(|source| StartError { addr, source })?;
        let local = listener
            .local_addr()
            .map_err(|source| StartError { addr, source })?;
        let shared = Arc::new(Shared {
            state: Mutex::new(ViewState::default()),
            wake: Condvar::new(),
            closed: AtomicBool::new(false),
            clients: AtomicUsize::new(0),
        });
        let s = Arc::clone(&shared);
        let accept = thread::Builder::new()
            .name("view-accept".into())
            .spawn(move || accept_loop(&s, &listener))
            .map_err(|source| StartError { addr, source })?;
        Ok(Viewer {
            shared,
            addr: local,
            accept: Some(accept),
        })
    }

    /// The address served (port 0 resolved).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// Replace the state with `fill`'s changes (it gets the current one, buffers
    /// reusable) and wake the clients; never waits on the network.
    pub fn update(&self, fill: impl FnOnce(&mut ViewState)) {
        {
            let mut state = self.shared.lock();
            fill(&mut state);
            state.seq += 1;
        }
        self.shared.wake.notify_all();
    }

    /// A copy of the current state.
    pub fn state(&self) -> ViewState {
        self.shared.lock().clone()
    }
}

impl Drop for Viewer {
    fn drop(&mut self) {
        self.shared.closed.store(true, Ordering::Release);
        self.shared.wake.notify_all();
        if let Some(h) = self.accept.take() {
            let _ = h.join();
        }
    }
}

fn accept_loop(shared: &Arc<Shared>, listener: &TcpListener) {
    while !shared.closed.load(Ordering::Acquire) {
        match listener.accept() {
            Ok((stream, _)) => {
                if shared.clients.load(Ordering::Acquire) >= MAX_CLIENTS {
                    let _ = respond(&stream, "503 Service Unavailable", "text/plain", b"busy\n");
                    continue;
                }
                shared.clients.fetch_add(1, Ordering::AcqRel);
                let s = Arc::clone(shared);
                let spawned = thread::Builder::new()
                    .name("view-client".into())
                    .spawn(move || {
                        let _ = handle(&s, stream);
                        s.clients.fetch_sub(1, Ordering::AcqRel);
                    });
                if spawned.is_err() {
                    shared.clients.fetch_sub(1, Ordering::AcqRel);
                }
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                thread::sleep(Duration::from_millis(10));
            }
            Err(_) => thread::sleep(Duration::from_millis(50)),
        }
    }
}

/// A request: method, path (with query), and the `Last-Event-ID` header if any.
struct Request {
    method: String,
    path: String,
    last_event_id: Option<u64>,
}

/// The request, from a head of at most [`MAX_REQUEST_BYTES`].
fn read_request(stream: &mut TcpStream) -> io::Result<Option<Request>> {
    stream.set_read_timeout(Some(REQUEST_TIMEOUT))?;
    let mut head = Vec::with_capacity(1024);
    let mut buf = [0u8; 1024];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") {
        if head.len() >= MAX_REQUEST_BYTES {
            return Ok(None);
        }
        let n = stream.read(&mut buf)?;
        if n == 0 {
            return Ok(None);
        }
        head.extend_from_slice(&buf[..n]);
    }
    let text = String::from_utf8_lossy(&head);
    let mut lines = text.split("\r\n");
    let mut parts = lines.next().unwrap_or_default().split(' ');
    let (Some(method), Some(path)) = (parts.next(), parts.next()) else {
        return Ok(None);
    };
    let last_event_id = lines
        .filter_map(|l| l.split_once(':'))
        .find(|(k, _)| k.trim().eq_ignore_ascii_case("last-event-id"))
        .and_then(|(_, v)| v.trim().parse().ok());
    Ok(Some(Request {
        method: method.to_owned(),
        path: path.to_owned(),
        last_event_id,
    }))
}

fn respond(mut stream: &TcpStream, status: &str, kind: &str, body: &[u8]) -> io::Result<()> {
    write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    stream.write_all(body)?;
    stream.flush()
}

fn handle(shared: &Arc<Shared>, mut stream: TcpStream) -> io::Result<()> {
    stream.set_nonblocking(false)?;
    let Some(request) = read_request(&mut stream)? else {
        return respond(&stream, "400 Bad Request", "text/plain", b"bad request\n");
    };
    if request.method != "GET" {
        return respond(
            &stream,
            "405 Method Not Allowed",
            "text/plain",
            b"GET only\n",
        );
    }
    let (path, query) = request
        .path
        .split_once('?')
        .unwrap_or((request.path.as_str(), ""));
    match path {
        "/" | "/index.html" => respond(
            &stream,
            "200 OK",
            "text/html; charset=utf-8",
            PAGE.as_bytes(),
        ),
        "/state" => {
            let json = serde_json::to_vec(&*shared.lock()).map_err(io::Error::other)?;
            respond(&stream, "200 OK", "application/json", &json)
        }
        "/events" => events(
            shared,
            stream,
            request.last_event_id,
            query.split('&').any(|q| q == "once"),
        ),
        _ => respond(&stream, "404 Not Found", "text/plain", b"not found\n"),
    }
}

/// Stream the state as Server-Sent Events until the client goes or the viewer stops.
///
/// Each event carries `id: seq`, so a reconnecting browser (which sends it back as
/// `Last-Event-ID`) gets only newer states. With `once` (long polling, for proxies that
/// buffer streams and for headless browsers on virtual time) the response ends after one
/// new state, or after [`LONG_POLL`] without one, and the browser reconnects after
/// `retry` ms.
fn events(
    shared: &Arc<Shared>,
    mut stream: TcpStream,
    last_event_id: Option<u64>,
    once: bool,
) -> io::Result<()> {
    stream.set_write_timeout(Some(Duration::from_secs(2)))?;
    stream.write_all(
        b"HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
    )?;
    let period = Duration::from_secs_f64(1.0 / MAX_EVENT_HZ);
    let mut last = last_event_id.unwrap_or(u64::MAX);
    let started = Instant::now();
    let mut buffer = Vec::with_capacity(16 * 1024);
    let mut last_write = Instant::now();
    while !shared.closed.load(Ordering::Acquire) {
        buffer.clear();
        {
            let mut state = shared.lock();
            while state.seq == last && !shared.closed.load(Ordering::Acquire) {
                let wait = if once {
                    LONG_POLL.saturating_sub(started.elapsed())
                } else {
                    Duration::from_secs(10)
                };
                let (s, timeout) = shared
                    .wake
                    .wait_timeout(state, wait)
                    .unwrap_or_else(|e| e.into_inner());
                state = s;
                if timeout.timed_out() {
                    break;
                }
            }
            if state.seq != last {
                last = state.seq;
                write!(buffer, "retry: {RETRY_MS}\nid: {last}\ndata: ")?;
                serde_json::to_writer(&mut buffer, &*state).map_err(io::Error::other)?;
                buffer.extend_from_slice(b"\n\n");
            }
        }
        if buffer.is_empty() {
            if once {
                return Ok(());
            }
            // A comment keeps proxies and the browser from timing the stream out.
            stream.write_all(b": keep-alive\n\n")?;
        } else {
            stream.write_all(&buffer)?;
        }
        stream.flush()?;
        if once {
            return Ok(());
        }
        let since = last_write.elapsed();
        if since < period {
            thread::sleep(period - since);
        }
        last_write = Instant::now();
    }
    Ok(())
}

//! Blocking interrogator clients over `std::net`: the sockets around `bragg-wire`.
//!
//! Each client connects, identifies the instrument (its serial number), and then hands
//! out one [`Acquired`] frame per call: polled (`#GET_UNBUFFERED_DATA`, or `#GET_DATA` for
//! the sm130's buffer) or streamed. Every
//! read has a timeout. A client never retries on its own: [`crate::Source`] owns the
//! reconnection policy.

use std::io::{self, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::ops::Range;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use bragg_wire::hyperion::{self, PeakFrame, Request, Response};
use bragg_wire::sm130::{self, Command, DataFrame};
use bragg_wire::{Decoded, WireError};

use crate::spec::Sm130Mode;

/// One acquisition as the instrument reported it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Acquired {
    /// Peaks per channel (index 0 is channel 1), nm, as reported.
    pub channels: Vec<Vec<f64>>,
    /// The instrument's acquisition counter, raw (sm130: 16 bits, wrapping).
    pub counter: u64,
    /// Counter width in bits (16 for the sm130, 64 for the Hyperion).
    pub counter_bits: u32,
    /// The instrument's timestamp, s.
    pub timestamp_s: f64,
    /// A status bit or error code the instrument set for this frame.
    pub instrument_fault: Option<String>,
}

/// Why a client call failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ClientError {
    /// No reply within the timeout.
    #[error("no reply within {0:?}")]
    Timeout(Duration),
    /// The connection failed or closed.
    #[error("{0}")]
    Io(#[from] io::Error),
    /// A reply that cannot be read, with the framing intact: the stream can go on.
    #[error("malformed reply: {0}")]
    Malformed(WireError),
    /// A reply whose framing is lost (the connection must be reopened).
    #[error("unreadable reply: {0}")]
    Desynchronised(WireError),
    /// The stop flag was set while waiting for a reply.
    #[error("stopped while waiting for a reply")]
    Stopped,
    /// The instrument answered a command with an error.
    #[error("the instrument refused `{command}`: {message}")]
    Refused {
        /// The command.
        command: String,
        /// Its message.
        message: String,
    },
}

fn io_error(e: io::Error, timeout: Duration) -> ClientError {
    match e.kind() {
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut => ClientError::Timeout(timeout),
        _ => ClientError::Io(e),
    }
}

/// An interrogator connection.
pub trait Interrogator: Send {
    /// Open (or reopen) the connection and identify the instrument.
    ///
    /// # Errors
    /// The connection or the identification failed.
    fn connect(&mut self) -> Result<(), ClientError>;
    /// Drop the connection.
    fn disconnect(&mut self);
    /// Is a connection open?
    fn is_connected(&self) -> bool;
    /// The instrument's serial number (empty before the first connection).
    fn serial(&self) -> &str;
    /// The next acquisition.
    ///
    /// # Errors
    /// As [`ClientError`]; after any but `Malformed`, reconnect.
    fn next_frame(&mut self) -> Result<Acquired, ClientError>;
    /// Give up waiting (with [`ClientError::Stopped`], within [`STOP_SLICE`]) once `flag`
    /// is set, rather than at the end of the read timeout.
    fn stop_on(&mut self, flag: Arc<AtomicBool>);
}

/// How long a read waits before it looks at the stop flag again.
pub const STOP_SLICE: Duration = Duration::from_millis(50);

fn open(host: &str, port: u16, timeout: Duration) -> Result<TcpStream, ClientError> {
    let addrs: Vec<_> = (host, port)
        .to_socket_addrs()
        .map_err(ClientError::Io)?
        .collect();
    let mut last = io::Error::new(io::ErrorKind::NotFound, format!("`{host}` has no address"));
    for a in addrs {
        match TcpStream::connect_timeout(&a, timeout) {
            Ok(s) => {
                s.set_read_timeout(Some(timeout.min(STOP_SLICE)))?;
                s.set_write_timeout(Some(timeout))?;
                s.set_nodelay(true)?;
                return Ok(s);
            }
            Err(e) => last = e,
        }
    }
    Err(io_error(last, timeout))
}

/// Fill `buf` from the socket (whose read timeout is at most [`STOP_SLICE`]) by
/// `deadline`, giving up early once `stop` is set.
fn read_full(
    stream: &mut TcpStream,
    buf: &mut [u8],
    deadline: Instant,
    timeout: Duration,
    stop: Option<&AtomicBool>,
) -> Result<(), ClientError> {
    let mut at = 0;
    while at < buf.len() {
        match stream.read(&mut buf[at..]) {
            Ok(0) => return Err(ClientError::Io(io::ErrorKind::UnexpectedEof.into())),
            Ok(n) => at += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                if stop.is_some_and(|f| f.load(Ordering::Relaxed)) {
                    return Err(ClientError::Stopped);
                }
                if Instant::now() >= deadline {
                    return Err(ClientError::Timeout(timeout));
                }
            }
            Err(e) => return Err(ClientError::Io(e)),
        }
    }
    Ok(())
}

/// Read one item with a splitter, reading exactly what it asks for, within `timeout`.
fn read_item<T>(
    stream: &mut TcpStream,
    buffer: &mut Vec<u8>,
    timeout: Duration,
    stop: Option<&AtomicBool>,
    split: impl Fn(&[u8]) -> Result<Decoded<T>, WireError>,
) -> Result<T, ClientError> {
    buffer.clear();
    let deadline = Instant::now() + timeout;
    loop {
        match split(buffer).map_err(ClientError::Desynchronised)? {
            Decoded::Complete(item, _) => return Ok(item),
            Decoded::Incomplete(n) => {
                let at = buffer.len();
                buffer.resize(at + n, 0);
                read_full(stream, &mut buffer[at..], deadline, timeout, stop)?;
            }
        }
    }
}

/// An x30 core (sm130) client.
#[derive(Debug)]
pub struct Sm130Client {
    host: String,
    port: u16,
    mode: Sm130Mode,
    timeout: Duration,
    stream: Option<TcpStream>,
    buffer: Vec<u8>,
    serial: String,
    stop: Option<Arc<AtomicBool>>,
}

impl Sm130Client {
    /// A client for `host:port`, polling (the latest or the buffer) or streaming, with a
    /// read timeout.
    pub fn new(host: &str, port: u16, mode: Sm130Mode, timeout: Duration) -> Sm130Client {
        Sm130Client {
            host: host.to_owned(),
            port,
            mode,
            timeout,
            stream: None,
            buffer: Vec::with_capacity(4096),
            serial: String::new(),
            stop: None,
        }
    }

    fn command_text(&mut self, command: &Command) -> Result<String, ClientError> {
        let range = self.exchange(Some(command))?;
        Ok(String::from_utf8_lossy(&self.buffer[range])
            .trim()
            .to_owned())
    }

    /// Send `command` (if any) and read one reply: its body's range in `self.buffer`.
    fn exchange(&mut self, command: Option<&Command>) -> Result<Range<usize>, ClientError> {
        let stream = self
            .stream
            .as_mut()
            .ok_or_else(|| ClientError::Io(io::ErrorKind::NotConnected.into()))?;
        if let Some(command) = command {
            let mut line = Vec::with_capacity(24);
            command.encode(&mut line);
            stream
                .write_all(&line)
                .map_err(|e| io_error(e, self.timeout))?;
        }
        read_item(
            stream,
            &mut self.buffer,
            self.timeout,
            self.stop.as_deref(),
            sm130::split_reply,
        )
    }
}

impl Interrogator for Sm130Client {
    fn connect(&mut self) -> Result<(), ClientError> {
        self.stream = Some(open(&self.host, self.port, self.timeout)?);
        self.serial = self.command_text(&Command::GetSn)?;
        if self.mode == Sm130Mode::Streaming {
            self.command_text(&Command::SetStreaming(true))?;
        }
        Ok(())
    }

    fn disconnect(&mut self) {
        self.stream = None;
    }

    fn is_connected(&self) -> bool {
        self.stream.is_some()
    }

    fn serial(&self) -> &str {
        &self.serial
    }

    fn stop_on(&mut self, flag: Arc<AtomicBool>) {
        self.stop = Some(flag);
    }

    fn next_frame(&mut self) -> Result<Acquired, ClientError> {
        let poll = match self.mode {
            Sm130Mode::Unbuffered => Some(Command::GetUnbufferedData),
            Sm130Mode::Buffered => Some(Command::GetData),
            Sm130Mode::Streaming => None,
        };
        let range = self.exchange(poll.as_ref())?;
        let frame = DataFrame::decode_body(&self.buffer[range], poll.is_none())
            .map_err(ClientError::Malformed)?;
        let h = *frame.header();
        let instrument_fault = match (h.status, h.error_code) {
            (0, 0) => None,
            (s, 0) => Some(format!("status bits 0x{s:02x} set")),
            (0, e) => Some(format!("error code {e}")),
            (s, e) => Some(format!("status bits 0x{s:02x} set, error code {e}")),
        };
        Ok(Acquired {
            channels: (0..sm130::CHANNELS)
                .map(|c| frame.peaks_nm(c).collect())
                .collect(),
            counter: u64::from(h.counter),
            counter_bits: 16,
            timestamp_s: f64::from(h.timestamp_s) + f64::from(h.timestamp_us) * 1e-6,
            instrument_fault,
        })
    }
}

/// A Hyperion (x55) client: identification on the command port, peaks from the stream.
#[derive(Debug)]
pub struct HyperionClient {
    host: String,
    port: u16,
    stream_port: u16,
    timeout: Duration,
    stream: Option<TcpStream>,
    buffer: Vec<u8>,
    serial: String,
    stop: Option<Arc<AtomicBool>>,
}

impl HyperionClient {
    /// A client for the command port `port` and the peak stream on `stream_port`.
    pub fn new(host: &str, port: u16, stream_port: u16, timeout: Duration) -> HyperionClient {
        HyperionClient {
            host: host.to_owned(),
            port,
            stream_port,
            timeout,
            stream: None,
            buffer: Vec::with_capacity(4096),
            serial: String::new(),
            stop: None,
        }
    }

    /// Send one command on a command connection and read its response.
    ///
    /// # Errors
    /// As [`ClientError`]; a non-zero status is [`ClientError::Refused`].
    pub fn execute(
        stream: &mut TcpStream,
        buffer: &mut Vec<u8>,
        timeout: Duration,
        command: &str,
        argument: &str,
    ) -> Result<Response, ClientError> {
        let mut out = Vec::new();
        Request::new(command, argument)
            .encode(&mut out)
            .map_err(ClientError::Malformed)?;
        stream.write_all(&out).map_err(|e| io_error(e, timeout))?;
        let r = read_item(stream, buffer, timeout, None, Response::split)?;
        if r.status != hyperion::SUCCESS {
            return Err(ClientError::Refused {
                command: command.to_owned(),
                message: r.message,
            });
        }
        Ok(r)
    }
}

impl Interrogator for HyperionClient {
    fn connect(&mut self) -> Result<(), ClientError> {
        let mut commands = open(&self.host, self.port, self.timeout)?;
        let r = Self::execute(
            &mut commands,
            &mut self.buffer,
            self.timeout,
            "#GetSerialNumber",
            "",
        )?;
        self.serial = String::from_utf8_lossy(&r.content).trim().to_owned();
        self.stream = Some(open(&self.host, self.stream_port, self.timeout)?);
        Ok(())
    }

    fn disconnect(&mut self) {
        self.stream = None;
    }

    fn is_connected(&self) -> bool {
        self.stream.is_some()
    }

    fn serial(&self) -> &str {
        &self.serial
    }

    fn stop_on(&mut self, flag: Arc<AtomicBool>) {
        self.stop = Some(flag);
    }

    fn next_frame(&mut self) -> Result<Acquired, ClientError> {
        let stream = self
            .stream
            .as_mut()
            .ok_or_else(|| ClientError::Io(io::ErrorKind::NotConnected.into()))?;
        let r = read_item(
            stream,
            &mut self.buffer,
            self.timeout,
            self.stop.as_deref(),
            Response::split,
        )?;
        let instrument_fault =
            (r.status != hyperion::SUCCESS).then(|| format!("status {}: {}", r.status, r.message));
        if let Some(fault) = instrument_fault {
            return Ok(Acquired {
                instrument_fault: Some(fault),
                counter_bits: 64,
                ..Acquired::default()
            });
        }
        let p = PeakFrame::decode(&r.content).map_err(ClientError::Malformed)?;
        Ok(Acquired {
            channels: (0..p.channel_count())
                .map(|c| p.peaks_nm(c).to_vec())
                .collect(),
            counter: p.serial_number,
            counter_bits: 64,
            timestamp_s: f64::from(p.timestamp_s) + f64::from(p.timestamp_ns) * 1e-9,
            instrument_fault: None,
        })
    }
}

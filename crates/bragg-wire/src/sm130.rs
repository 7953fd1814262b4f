//! Micron Optics / Luna x30 core instruments (sm130 and kin), TCP port 1852.
//!
//! - A command is ASCII `#COMMAND[ args]\n` ([`Command`]).
//! - Every reply is 10 ASCII digits giving its length N, then N bytes ([`encode_reply`],
//!   [`split_reply`]).
//! - `#GET_DATA` / `#GET_UNBUFFERED_DATA` answer a [`DataFrame`]: an 88-byte little-endian
//!   status header ([`StatusHeader`], offsets below) followed by the peaks of channels 1
//!   to 4 in turn as `i32`, each divided by the header's granularity to give nm.
//! - After `#SET_STREAMING_DATA 1` the instrument sends such replies unasked, each body
//!   ending with the 8-byte sync token [`SYNC`].
//!
//! Header offsets (bytes): status bits 3; peak counts of channels 1–4, `u16` each, 16–23;
//! acquisition counter `u16` 24; serial number `u32` 28; timestamp µs `u32` 32 and s `u32`
//! 36; error code in the top 8 bits of the `u32` at 44 (byte 47); header length `u16` 50;
//! granularity `u32` 72; wavelength range start and end `u32` 80 and 84 (granularity
//! units). Other bytes are written as zero and ignored when read.

use std::ops::Range;

use crate::{
    Decoded, MAX_BODY_BYTES, MAX_COMMAND_BYTES, MAX_PEAKS_PER_CHANNEL, WireError, escaped, u16_at,
    u32_at,
};

/// The instrument's command port.
pub const DEFAULT_PORT: u16 = 1852;
/// Bytes of the status header.
pub const HEADER_BYTES: usize = 88;
/// Channels in a frame.
pub const CHANNELS: usize = 4;
/// Digits of the reply length prefix.
pub const LENGTH_DIGITS: usize = 10;
/// The token that ends every streamed frame.
pub const SYNC: &[u8; 8] = b"XXXXXXXX";
/// The usual granularity: peaks in fm (1e6 counts per nm).
pub const DEFAULT_GRANULARITY: u32 = 1_000_000;

/// A command, as a client sends it and a server reads it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Command {
    /// `#GET_DATA`: the oldest buffered frame.
    GetData,
    /// `#GET_UNBUFFERED_DATA`: the latest frame.
    GetUnbufferedData,
    /// `#SET_STREAMING_DATA 0|1`.
    SetStreaming(bool),
    /// `#IDN?`: the identification string.
    Idn,
    /// `#GET_SN`: the serial number.
    GetSn,
    /// Any other command, its name upper-cased, its arguments as sent.
    Other {
        /// Name without `#`, upper case.
        name: String,
        /// Everything after the first space.
        args: String,
    },
}

impl Command {
    /// Append the command line (`#NAME[ args]\n`).
    pub fn encode(&self, out: &mut Vec<u8>) {
        let text = match self {
            Command::GetData => "#GET_DATA".to_owned(),
            Command::GetUnbufferedData => "#GET_UNBUFFERED_DATA".to_owned(),
            Command::SetStreaming(on) => format!("#SET_STREAMING_DATA {}", u8::from(*on)),
            Command::Idn => "#IDN?".to_owned(),
            Command::GetSn => "#GET_SN".to_owned(),
            Command::Other { name, args } if args.is_empty() => format!("#{name}"),
            Command::Other { name, args } => format!("#{name} {args}"),
        };
        out.extend_from_slice(text.as_bytes());
        out.push(b'\n');
    }

    /// Read one command line (without its `\n`; a trailing `\r` and spaces are ignored).
    ///
    /// # Errors
    /// Not ASCII, or not starting with `#`, or an unreadable `SET_STREAMING_DATA` flag.
    pub fn parse(line: &[u8]) -> Result<Command, WireError> {
        let invalid = |detail: String| WireError::Invalid {
            what: "command",
            detail,
        };
        let text = std::str::from_utf8(line)
            .ok()
            .filter(|t| t.is_ascii())
            .ok_or_else(|| invalid(format!("`{}` is not ASCII", escaped(line))))?
            .trim();
        let Some(body) = text.strip_prefix('#') else {
            return Err(invalid(format!(
                "`{}` does not start with `#`",
                escaped(line)
            )));
        };
        let (name, args) = body.split_once(' ').unwrap_or((body, ""));
        let name = name.to_ascii_uppercase();
        let args = args.trim();
        Ok(match name.as_str() {
            "GET_DATA" => Command::GetData,
            "GET_UNBUFFERED_DATA" => Command::GetUnbufferedData,
            "IDN?" => Command::Idn,
            "GET_SN" => Command::GetSn,
            "SET_STREAMING_DATA" => match args {
                "0" => Command::SetStreaming(false),
                "1" => Command::SetStreaming(true),
                other => {
                    return Err(invalid(format!(
                        "SET_STREAMING_DATA takes 0 or 1, not `{}`",
                        escaped(other.as_bytes())
                    )));
                }
            },
            _ => Command::Other {
                name,
                args: args.to_owned(),
            },
        })
    }

    /// Find one command line at the start of `buffer`.
    ///
    /// # Errors
    /// A line longer than [`MAX_COMMAND_BYTES`] without its newline, or one
    /// [`Command::parse`] refuses. A server that wants to skip a bad line and go on uses
    /// [`split_line`] and [`Command::parse`] apart.
    pub fn split(buffer: &[u8]) -> Result<Decoded<Command>, WireError> {
        match split_line(buffer)? {
            Decoded::Complete(range, used) => {
                Command::parse(&buffer[range]).map(|c| Decoded::Complete(c, used))
            }
            Decoded::Incomplete(n) => Ok(Decoded::Incomplete(n)),
        }
    }
}

/// The byte range of the first line of `buffer` (without `\n`) and the bytes it used.
///
/// # Errors
/// No newline within [`MAX_COMMAND_BYTES`].
pub fn split_line(buffer: &[u8]) -> Result<Decoded<Range<usize>>, WireError> {
    let window = &buffer[..buffer.len().min(MAX_COMMAND_BYTES + 1)];
    match window.iter().position(|&b| b == b'\n') {
        Some(i) => Ok(Decoded::Complete(0..i, i + 1)),
        None if window.len() > MAX_COMMAND_BYTES => Err(WireError::TooLong {
            what: "a command line",
            length: window.len() as u64,
            limit: MAX_COMMAND_BYTES as u64,
        }),
        None => Ok(Decoded::Incomplete(1)),
    }
}

/// Append a reply: its length as 10 ASCII digits, then `body`.
///
/// # Errors
/// A body over [`MAX_BODY_BYTES`].
pub fn encode_reply(body: &[u8], out: &mut Vec<u8>) -> Result<(), WireError> {
    if body.len() > MAX_BODY_BYTES {
        return Err(WireError::TooLong {
            what: "a reply",
            length: body.len() as u64,
            limit: MAX_BODY_BYTES as u64,
        });
    }
    out.extend_from_slice(format!("{:010}", body.len()).as_bytes());
    out.extend_from_slice(body);
    Ok(())
}

/// Read the 10-digit length prefix.
///
/// # Errors
/// Not 10 ASCII digits, or a length over [`MAX_BODY_BYTES`].
pub fn parse_length(prefix: &[u8; LENGTH_DIGITS]) -> Result<usize, WireError> {
    // Leading spaces are tolerated (some firmware pads with them).
    let digits = prefix.iter().skip_while(|&&b| b == b' ');
    let mut n: u64 = 0;
    let mut any = false;
    for &b in digits {
        if !b.is_ascii_digit() {
            return Err(WireError::BadLengthPrefix {
                prefix: escaped(prefix),
            });
        }
        any = true;
        n = n * 10 + u64::from(b - b'0');
    }
    if !any {
        return Err(WireError::BadLengthPrefix {
            prefix: escaped(prefix),
        });
    }
    if n > MAX_BODY_BYTES as u64 {
        return Err(WireError::TooLong {
            what: "a reply",
            length: n,
            limit: MAX_BODY_BYTES as u64,
        });
    }
    Ok(n as usize)
}

/// Find one reply at the start of `buffer`: the body's byte range and the bytes used.
///
/// # Errors
/// As [`parse_length`].
pub fn split_reply(buffer: &[u8]) -> Result<Decoded<Range<usize>>, WireError> {
    let Some(prefix) = buffer.first_chunk::<LENGTH_DIGITS>() else {
        return Ok(Decoded::Incomplete(LENGTH_DIGITS - buffer.len()));
    };
    let n = parse_length(prefix)?;
    let end = LENGTH_DIGITS + n;
    if buffer.len() < end {
        Ok(Decoded::Incomplete(end - buffer.len()))
    } else {
        Ok(Decoded::Complete(LENGTH_DIGITS..end, end))
    }
}

/// The status header's fields, except the peak counts (those are the frame's channels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StatusHeader {
    /// Status bits (byte 3); non-zero bits flag instrument faults.
    pub status: u8,
    /// Acquisition counter (byte 24), incremented per acquisition, wrapping at 2^16.
    pub counter: u16,
    /// Instrument serial number (byte 28).
    pub serial_number: u32,
    /// Timestamp, microsecond part (byte 32).
    pub timestamp_us: u32,
    /// Timestamp, seconds (byte 36).
    pub timestamp_s: u32,
    /// Error code (the top 8 bits of the `u32` at byte 44); 0 is no error.
    pub error_code: u8,
    /// Counts per nm (byte 72); never 0 in a decoded frame.
    pub granularity: u32,
    /// Start of the wavelength range, granularity units (byte 80).
    pub wavelength_start: u32,
    /// End of the wavelength range, granularity units (byte 84).
    pub wavelength_end: u32,
}

/// One acquisition: the header and the peaks of channels 1–4.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DataFrame {
    header: StatusHeader,
    channels: [Vec<i32>; CHANNELS],
}

impl DataFrame {
    /// A frame from its header and the raw peaks (granularity units) of each channel.
    ///
    /// # Errors
    /// A granularity of 0, or a channel with more than [`MAX_PEAKS_PER_CHANNEL`] peaks.
    pub fn new(header: StatusHeader, channels: [Vec<i32>; CHANNELS]) -> Result<Self, WireError> {
        if header.granularity == 0 {
            return Err(WireError::Invalid {
                what: "granularity",
                detail: "0 counts per nm".to_owned(),
            });
        }
        for c in &channels {
            if c.len() > MAX_PEAKS_PER_CHANNEL {
                return Err(WireError::TooLong {
                    what: "a channel's peak list",
                    length: c.len() as u64,
                    limit: MAX_PEAKS_PER_CHANNEL as u64,
                });
            }
        }
        Ok(DataFrame { header, channels })
    }

    /// The header.
    pub fn header(&self) -> &StatusHeader {
        &self.header
    }

    /// Raw peaks of channel `index` (0-based: channel 1 is 0); empty past the last.
    pub fn raw_peaks(&self, index: usize) -> &[i32] {
        self.channels.get(index).map_or(&[], Vec::as_slice)
    }

    /// Peaks of channel `index` (0-based) in nm: raw / granularity.
    pub fn peaks_nm(&self, index: usize) -> impl Iterator<Item = f64> + '_ {
        let g = f64::from(self.header.granularity);
        self.raw_peaks(index).iter().map(move |&p| f64::from(p) / g)
    }

    /// Append the frame as a reply body (header, peaks and, when `streaming`, [`SYNC`]).
    pub fn encode_body(&self, streaming: bool, out: &mut Vec<u8>) {
        let h = &self.header;
        let start = out.len();
        out.resize(start + HEADER_BYTES, 0);
        let b = &mut out[start..];
        b[3] = h.status;
        for (i, c) in self.channels.iter().enumerate() {
            // Bounded by MAX_PEAKS_PER_CHANNEL in `new`.
            let n = c.len() as u16;
            b[16 + 2 * i..18 + 2 * i].copy_from_slice(&n.to_le_bytes());
        }
        b[24..26].copy_from_slice(&h.counter.to_le_bytes());
        b[28..32].copy_from_slice(&h.serial_number.to_le_bytes());
        b[32..36].copy_from_slice(&h.timestamp_us.to_le_bytes());
        b[36..40].copy_from_slice(&h.timestamp_s.to_le_bytes());
        b[44..48].copy_from_slice(&(u32::from(h.error_code) << 24).to_le_bytes());
        b[50..52].copy_from_slice(&(HEADER_BYTES as u16).to_le_bytes());
        b[72..76].copy_from_slice(&h.granularity.to_le_bytes());
        b[80..84].copy_from_slice(&h.wavelength_start.to_le_bytes());
        b[84..88].copy_from_slice(&h.wavelength_end.to_le_bytes());
        for c in &self.channels {
            for p in c {
                out.extend_from_slice(&p.to_le_bytes());
            }
        }
        if streaming {
            out.extend_from_slice(SYNC);
        }
    }

    /// Append the frame as a whole reply (length prefix and body).
    pub fn encode_reply(&self, streaming: bool, out: &mut Vec<u8>) {
        let at = out.len();
        out.extend_from_slice(&[b'0'; LENGTH_DIGITS]);
        self.encode_body(streaming, out);
        let n = out.len() - at - LENGTH_DIGITS;
        out[at..at + LENGTH_DIGITS].copy_from_slice(format!("{n:010}").as_bytes());
    }

    /// Read a reply body. With `streaming`, it must end with [`SYNC`].
    ///
    /// # Errors
    /// A body shorter than the header, a header length other than 88 (0 is tolerated:
    /// older firmware leaves it unset), a granularity of 0, peak counts over the bound or
    /// not matching the body's length, a missing sync token.
    pub fn decode_body(body: &[u8], streaming: bool) -> Result<DataFrame, WireError> {
        let body = if streaming {
            body.strip_suffix(SYNC).ok_or(WireError::NoSync)?
        } else {
            body
        };
        if body.len() < HEADER_BYTES {
            return Err(WireError::Short {
                what: "an sm130 status header",
                needed: HEADER_BYTES as u64,
                got: body.len() as u64,
            });
        }
        let header_length = u16_at(body, 50);
        if header_length != HEADER_BYTES as u16 && header_length != 0 {
            return Err(WireError::Invalid {
                what: "header length",
                detail: format!("{header_length} bytes; this client reads the 88-byte header"),
            });
        }
        let counts: [usize; CHANNELS] =
            std::array::from_fn(|i| usize::from(u16_at(body, 16 + 2 * i)));
        for &n in &counts {
            if n > MAX_PEAKS_PER_CHANNEL {
                return Err(WireError::TooLong {
                    what: "a channel's peak count",
                    length: n as u64,
                    limit: MAX_PEAKS_PER_CHANNEL as u64,
                });
            }
        }
        let total: usize = counts.iter().sum();
        let peaks = &body[HEADER_BYTES..];
        let needed = total * 4;
        if peaks.len() < needed {
            return Err(WireError::Short {
                what: "sm130 peaks",
                needed: needed as u64,
                got: peaks.len() as u64,
            });
        }
        if peaks.len() > needed {
            return Err(WireError::Trailing {
                what: "sm130 peaks",
                extra: (peaks.len() - needed) as u64,
            });
        }
        let header = StatusHeader {
            status: body[3],
            counter: u16_at(body, 24),
            serial_number: u32_at(body, 28),
            timestamp_us: u32_at(body, 32),
            timestamp_s: u32_at(body, 36),
            error_code: (u32_at(body, 44) >> 24) as u8,
            granularity: u32_at(body, 72),
            wavelength_start: u32_at(body, 80),
            wavelength_end: u32_at(body, 84),
        };
        let mut words = peaks
            .chunks_exact(4)
            .map(|w| i32::from_le_bytes([w[0], w[1], w[2], w[3]]));
        let channels = counts.map(|n| words.by_ref().take(n).collect::<Vec<i32>>());
        DataFrame::new(header, channels)
    }
}

/// The nearest raw value of a wavelength at a granularity; `None` when it does not fit
/// an `i32` (or is not finite).
pub fn raw_from_nm(nm: f64, granularity: u32) -> Option<i32> {
    let raw = (nm * f64::from(granularity)).round();
    (raw.is_finite() && raw >= f64::from(i32::MIN) && raw <= f64::from(i32::MAX))
        .then_some(raw as i32)
}

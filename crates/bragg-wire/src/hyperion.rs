//! Luna Hyperion x55 instruments (si155 and kin): commands on TCP 51971, the peak stream
//! on 51972. All integers little-endian.
//!
//! - A request ([`Request`]) is an 8-byte header — `u8` request options, `u8` 0, `u16`
//!   command length, `u32` argument length — then the ASCII command and argument.
//! - A response ([`Response`]), and every frame on the stream port, is an 8-byte header —
//!   `u8` status (0 = success), `u8` response type, `u16` message length, `u32` content
//!   length — then the message text, then the binary content.
//! - Peak content ([`PeakFrame`]): a 24-byte header — `u16` length of this header plus
//!   the peak counts, `u16` version, `u32` reserved, `u64` serial number (the
//!   acquisition's sequence number, +1 per frame), `u32` timestamp s, `u32` timestamp ns —
//!   then one `i16` peak count per channel, then every peak as `f64` nm, channel 1 first.
//!   `#GetPeaks` answers one such content on the command port; the stream port sends one
//!   per acquisition.

use crate::{Decoded, MAX_BODY_BYTES, MAX_CHANNELS, MAX_COMMAND_BYTES, MAX_PEAKS_PER_CHANNEL};
use crate::{WireError, u16_at, u32_at};

/// The command port.
pub const COMMAND_PORT: u16 = 51971;
/// The peak stream port (the command port + 1).
pub const PEAK_STREAM_PORT: u16 = 51972;
/// Bytes of a request or response header.
pub const HEADER_BYTES: usize = 8;
/// Bytes of the peak content's own header.
pub const PEAK_HEADER_BYTES: usize = 24;
/// Status of a successful response.
pub const SUCCESS: u8 = 0;

/// A command to the instrument.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Request {
    /// Request option flags (0 for the commands used here).
    pub options: u8,
    /// The command, with its `#` (`#GetPeaks`).
    pub command: String,
    /// The argument string (several arguments space-separated), possibly empty.
    pub argument: String,
}

impl Request {
    /// A request without options.
    pub fn new(command: &str, argument: &str) -> Request {
        Request {
            options: 0,
            command: command.to_owned(),
            argument: argument.to_owned(),
        }
    }

    /// Append the request's bytes.
    ///
    /// # Errors
    /// A command and argument over [`MAX_COMMAND_BYTES`] together.
    pub fn encode(&self, out: &mut Vec<u8>) -> Result<(), WireError> {
        let (c, a) = (self.command.as_bytes(), self.argument.as_bytes());
        if c.len() + a.len() > MAX_COMMAND_BYTES {
            return Err(WireError::TooLong {
                what: "a Hyperion command and argument",
                length: (c.len() + a.len()) as u64,
                limit: MAX_COMMAND_BYTES as u64,
            });
        }
        out.push(self.options);
        out.push(0);
        out.extend_from_slice(&(c.len() as u16).to_le_bytes());
        out.extend_from_slice(&(a.len() as u32).to_le_bytes());
        out.extend_from_slice(c);
        out.extend_from_slice(a);
        Ok(())
    }

    /// Find one request at the start of `buffer`.
    ///
    /// # Errors
    /// Lengths over [`MAX_COMMAND_BYTES`]; text that is not ASCII.
    pub fn split(buffer: &[u8]) -> Result<Decoded<Request>, WireError> {
        let Some(h) = buffer.first_chunk::<HEADER_BYTES>() else {
            return Ok(Decoded::Incomplete(HEADER_BYTES - buffer.len()));
        };
        let c = usize::from(u16_at(h, 2));
        let a = u32_at(h, 4) as usize;
        if c as u64 + a as u64 > MAX_COMMAND_BYTES as u64 {
            return Err(WireError::TooLong {
                what: "a Hyperion command and argument",
                length: c as u64 + a as u64,
                limit: MAX_COMMAND_BYTES as u64,
            });
        }
        let end = HEADER_BYTES + c + a;
        if buffer.len() < end {
            return Ok(Decoded::Incomplete(end - buffer.len()));
        }
        let text = |bytes: &[u8], what: &'static str| {
            std::str::from_utf8(bytes)
                .ok()
                .filter(|t| t.is_ascii())
                .map(str::to_owned)
                .ok_or_else(|| WireError::Invalid {
                    what,
                    detail: format!("`{}` is not ASCII", crate::escaped(bytes)),
                })
        };
        let command = text(&buffer[HEADER_BYTES..HEADER_BYTES + c], "command")?;
        let argument = text(&buffer[HEADER_BYTES + c..end], "argument")?;
        Ok(Decoded::Complete(
            Request {
                options: h[0],
                command,
                argument,
            },
            end,
        ))
    }
}

/// A response, or one frame of a stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Response {
    /// 0 on success; anything else is an error whose words are in `message`.
    pub status: u8,
    /// Response type.
    pub kind: u8,
    /// Human-readable message (may be empty).
    pub message: String,
    /// Binary content.
    pub content: Vec<u8>,
}

impl Response {
    /// A successful response with this content and no message.
    pub fn ok(content: Vec<u8>) -> Response {
        Response {
            status: SUCCESS,
            kind: 0,
            message: String::new(),
            content,
        }
    }

    /// Append the response's bytes.
    ///
    /// # Errors
    /// A message over 65 535 bytes or content over [`MAX_BODY_BYTES`].
    pub fn encode(&self, out: &mut Vec<u8>) -> Result<(), WireError> {
        let m = self.message.as_bytes();
        if m.len() > usize::from(u16::MAX) {
            return Err(WireError::TooLong {
                what: "a Hyperion message",
                length: m.len() as u64,
                limit: u64::from(u16::MAX),
            });
        }
        if self.content.len() > MAX_BODY_BYTES {
            return Err(WireError::TooLong {
                what: "Hyperion content",
                length: self.content.len() as u64,
                limit: MAX_BODY_BYTES as u64,
            });
        }
        out.push(self.status);
        out.push(self.kind);
        out.extend_from_slice(&(m.len() as u16).to_le_bytes());
        out.extend_from_slice(&(self.content.len() as u32).to_le_bytes());
        out.extend_from_slice(m);
        out.extend_from_slice(&self.content);
        Ok(())
    }

    /// Find one response at the start of `buffer`. The message is read leniently (bytes
    /// that are not UTF-8 become U+FFFD): it is for people.
    ///
    /// # Errors
    /// Content longer than [`MAX_BODY_BYTES`].
    pub fn split(buffer: &[u8]) -> Result<Decoded<Response>, WireError> {
        let Some(h) = buffer.first_chunk::<HEADER_BYTES>() else {
            return Ok(Decoded::Incomplete(HEADER_BYTES - buffer.len()));
        };
        let m = usize::from(u16_at(h, 2));
        let c = u32_at(h, 4);
        if c as u64 > MAX_BODY_BYTES as u64 {
            return Err(WireError::TooLong {
                what: "Hyperion content",
                length: u64::from(c),
                limit: MAX_BODY_BYTES as u64,
            });
        }
        let end = HEADER_BYTES + m + c as usize;
        if buffer.len() < end {
            return Ok(Decoded::Incomplete(end - buffer.len()));
        }
        Ok(Decoded::Complete(
            Response {
                status: h[0],
                kind: h[1],
                message: String::from_utf8_lossy(&buffer[HEADER_BYTES..HEADER_BYTES + m])
                    .into_owned(),
                content: buffer[HEADER_BYTES + m..end].to_vec(),
            },
            end,
        ))
    }
}

/// One acquisition's peaks.
#[derive(Debug, Clone, PartialEq)]
pub struct PeakFrame {
    /// Content format version.
    pub version: u16,
    /// Acquisition sequence number (+1 per acquisition).
    pub serial_number: u64,
    /// Timestamp, seconds.
    pub timestamp_s: u32,
    /// Timestamp, nanoseconds part.
    pub timestamp_ns: u32,
    channels: Vec<Vec<f64>>,
}

impl PeakFrame {
    /// A frame from its header fields and each channel's peaks in nm.
    ///
    /// # Errors
    /// More than [`MAX_CHANNELS`] channels or a channel over [`MAX_PEAKS_PER_CHANNEL`].
    pub fn new(
        version: u16,
        serial_number: u64,
        timestamp_s: u32,
        timestamp_ns: u32,
        channels: Vec<Vec<f64>>,
    ) -> Result<PeakFrame, WireError> {
        if channels.len() > MAX_CHANNELS {
            return Err(WireError::TooLong {
                what: "a channel list",
                length: channels.len() as u64,
                limit: MAX_CHANNELS as u64,
            });
        }
        if let Some(c) = channels.iter().find(|c| c.len() > MAX_PEAKS_PER_CHANNEL) {
            return Err(WireError::TooLong {
                what: "a channel's peak list",
                length: c.len() as u64,
                limit: MAX_PEAKS_PER_CHANNEL as u64,
            });
        }
        Ok(PeakFrame {
            version,
            serial_number,
            timestamp_s,
            timestamp_ns,
            channels,
        })
    }

    /// The number of channels.
    pub fn channel_count(&self) -> usize {
        self.channels.len()
    }

    /// Peaks of channel `index` (0-based: channel 1 is 0), nm; empty past the last.
    pub fn peaks_nm(&self, index: usize) -> &[f64] {
        self.channels.get(index).map_or(&[], Vec::as_slice)
    }

    /// Append the peak content.
    pub fn encode(&self, out: &mut Vec<u8>) {
        let length = (PEAK_HEADER_BYTES + 2 * self.channels.len()) as u16;
        out.extend_from_slice(&length.to_le_bytes());
        out.extend_from_slice(&self.version.to_le_bytes());
        out.extend_from_slice(&0u32.to_le_bytes());
        out.extend_from_slice(&self.serial_number.to_le_bytes());
        out.extend_from_slice(&self.timestamp_s.to_le_bytes());
        out.extend_from_slice(&self.timestamp_ns.to_le_bytes());
        for c in &self.channels {
            // Bounded by MAX_PEAKS_PER_CHANNEL (< i16::MAX) in `new`.
            out.extend_from_slice(&(c.len() as i16).to_le_bytes());
        }
        for c in &self.channels {
            for p in c {
                out.extend_from_slice(&p.to_le_bytes());
            }
        }
    }

    /// Read peak content.
    ///
    /// # Errors
    /// Content shorter than its header, a header length that is not 24 plus an even
    /// count of bytes, too many channels, negative or excessive counts, peaks not
    /// matching the content's length.
    pub fn decode(content: &[u8]) -> Result<PeakFrame, WireError> {
        if content.len() < PEAK_HEADER_BYTES {
            return Err(WireError::Short {
                what: "a Hyperion peak header",
                needed: PEAK_HEADER_BYTES as u64,
                got: content.len() as u64,
            });
        }
        let length = usize::from(u16_at(content, 0));
        if length < PEAK_HEADER_BYTES || !(length - PEAK_HEADER_BYTES).is_multiple_of(2) {
            return Err(WireError::Invalid {
                what: "peak header length",
                detail: format!("{length} bytes is not 24 plus 2 per channel"),
            });
        }
        let channels = (length - PEAK_HEADER_BYTES) / 2;
        if channels > MAX_CHANNELS {
            return Err(WireError::TooLong {
                what: "a channel list",
                length: channels as u64,
                limit: MAX_CHANNELS as u64,
            });
        }
        if content.len() < length {
            return Err(WireError::Short {
                what: "Hyperion peak counts",
                needed: length as u64,
                got: content.len() as u64,
            });
        }
        let mut counts = [0usize; MAX_CHANNELS];
        for (i, slot) in counts.iter_mut().take(channels).enumerate() {
            let n = i16::from_le_bytes([
                content[PEAK_HEADER_BYTES + 2 * i],
                content[PEAK_HEADER_BYTES + 2 * i + 1],
            ]);
            if n < 0 || n as usize > MAX_PEAKS_PER_CHANNEL {
                return Err(WireError::Invalid {
                    what: "peak count",
                    detail: format!(
                        "channel {}: {n} peaks (0 to {MAX_PEAKS_PER_CHANNEL} allowed)",
                        i + 1
                    ),
                });
            }
            *slot = n as usize;
        }
        let total: usize = counts.iter().sum();
        let peaks = &content[length..];
        let needed = total * 8;
        if peaks.len() < needed {
            return Err(WireError::Short {
                what: "Hyperion peaks",
                needed: needed as u64,
                got: peaks.len() as u64,
            });
        }
        if peaks.len() > needed {
            return Err(WireError::Trailing {
                what: "Hyperion peaks",
                extra: (peaks.len() - needed) as u64,
            });
        }
        let mut values = peaks
            .chunks_exact(8)
            .map(|w| f64::from_le_bytes([w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7]]));
        let channels = counts[..channels]
            .iter()
            .map(|&n| values.by_ref().take(n).collect())
            .collect();
        Ok(PeakFrame {
            version: u16_at(content, 2),
            serial_number: u64::from_le_bytes([
                content[8],
                content[9],
                content[10],
                content[11],
                content[12],
                content[13],
                content[14],
                content[15],
            ]),
            timestamp_s: u32_at(content, 16),
            timestamp_ns: u32_at(content, 20),
            channels,
        })
    }
}

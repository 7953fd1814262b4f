//! # bragg-wire — interrogator wire codecs, sans I/O
//!
//! Bytes in, typed frames out, and back: the two instrument families most FBG labs use,
//! as their vendors' published client code describes them (see ARCHITECTURE.md, "Live
//! acquisition", for the sources followed and where this differs from them).
//!
//! - [`sm130`]: Micron Optics / Luna x30 core instruments (sm130, si130…): ASCII
//!   `#COMMAND args\n` requests, replies as 10 ASCII digits of length then that many
//!   bytes; peak data as an 88-byte little-endian status header and `i32` peaks scaled by
//!   the header's granularity; streaming frames end with an 8-byte sync token.
//! - [`hyperion`]: Luna Hyperion x55 instruments (si155…): 8-byte request and response
//!   headers around ASCII commands and binary content; peak content as a 24-byte header,
//!   `i16` peak counts per channel and `f64` wavelengths.
//!
//! Every decoder takes a byte slice and answers "complete, here is the frame and how many
//! bytes it used", "incomplete, need more" or an error; sizes read from the wire are
//! checked against the bounds below *before* anything is allocated, and no input makes a
//! decoder panic (property-tested on arbitrary bytes). The encoders are what the
//! simulator servers (and the tests) use, so every frame a server sends round-trips
//! through the client's decoder.
//!
//! Not for: sockets, timeouts, reconnection, clocks (`bragg-acq`), or mapping peaks to
//! gratings (`bragg-acq::assign`).

pub mod hyperion;
pub mod sm130;

/// The most channels a frame may carry (Hyperion instruments have up to 16 DUT
/// channels; the sm130 header has room for 4).
pub const MAX_CHANNELS: usize = 16;

/// The most peaks one channel may report. Instruments cap this far lower (an si155
/// reports its own maximum, typically 32–64 per channel); a count above it is a corrupt
/// header, not a frame.
pub const MAX_PEAKS_PER_CHANNEL: usize = 512;

/// The longest reply, response or message body accepted, bytes (1 MiB). A peak frame of
/// 16 channels × 512 peaks × 8 bytes is 64 KiB.
pub const MAX_BODY_BYTES: usize = 1 << 20;

/// The longest command line (sm130) or command plus argument (Hyperion) a server
/// accepts, bytes.
pub const MAX_COMMAND_BYTES: usize = 4096;

/// Why bytes are not a frame.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum WireError {
    /// The sm130 length prefix is not 10 ASCII digits.
    #[error("the reply length prefix `{prefix}` is not 10 ASCII digits")]
    BadLengthPrefix {
        /// The prefix as received (non-printable bytes escaped).
        prefix: String,
    },
    /// A length read from the wire exceeds the bound for it.
    #[error("{what} of {length} bytes exceeds the limit of {limit} bytes")]
    TooLong {
        /// What the length is of.
        what: &'static str,
        /// The length received.
        length: u64,
        /// The bound.
        limit: u64,
    },
    /// The body is shorter than its own header says.
    #[error("{what}: {needed} bytes needed, {got} present")]
    Short {
        /// What was being read.
        what: &'static str,
        /// Bytes the header calls for.
        needed: u64,
        /// Bytes present.
        got: u64,
    },
    /// More bytes than the header accounts for.
    #[error("{what}: {extra} bytes beyond what its header accounts for")]
    Trailing {
        /// What was being read.
        what: &'static str,
        /// Unaccounted bytes.
        extra: u64,
    },
    /// A field holds a value the format does not allow.
    #[error("{what}: {detail}")]
    Invalid {
        /// The field.
        what: &'static str,
        /// What is wrong with it.
        detail: String,
    },
    /// A streaming frame does not end with the sync token.
    #[error("the streaming frame does not end with the sync token `XXXXXXXX`")]
    NoSync,
}

/// How far a decoder got with the bytes it was given.
#[derive(Debug, Clone, PartialEq)]
pub enum Decoded<T> {
    /// A whole item, and the number of bytes it used from the start of the input.
    Complete(T, usize),
    /// Not enough bytes yet; at least this many more are needed.
    Incomplete(usize),
}

/// A bounded, escaped excerpt of bytes for messages.
pub(crate) fn escaped(bytes: &[u8]) -> String {
    let mut out = String::new();
    for &b in bytes.iter().take(32) {
        out.extend(std::ascii::escape_default(b).map(char::from));
    }
    if bytes.len() > 32 {
        out.push('…');
    }
    out
}

pub(crate) fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

pub(crate) fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

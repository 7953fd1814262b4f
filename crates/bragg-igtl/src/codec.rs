//! OpenIGTLink messages as bytes: the 58-byte header (header version 1), `TRANSFORM` and
//! `POLYDATA` bodies, and a bounded decoder for tests and fuzzing.
//!
//! All numbers are big-endian (the protocol's "Byte Order" section). The header is
//!
//! | field       | type     |
//! |-------------|----------|
//! | version     | u16 (1)  |
//! | type        | `char[12]`, NUL-padded |
//! | device name | `char[20]`, NUL-padded |
//! | timestamp   | u64: seconds since 1970 (high 32 bits), fraction of a second in 2⁻³² (low 32 bits) |
//! | body size   | u64      |
//! | CRC         | u64, CRC-64 ECMA-182 of the body |
//!
//! Header version 1 is what protocol versions 1 and 2 use and what version-3 peers
//! (3D Slicer's OpenIGTLinkIF, PLUS) still read: Bragg writes only version 1 and decodes
//! only version 1 (see ARCHITECTURE.md, "OpenIGTLink").

use std::time::{SystemTime, UNIX_EPOCH};

use crc::{CRC_64_ECMA_182, Crc};
use thiserror::Error;

/// Size of the message header, bytes.
pub const HEADER_SIZE: usize = 58;
/// The header version Bragg writes and reads.
pub const HEADER_VERSION: u16 = 1;
/// The largest body [`decode`] accepts (checked before anything is allocated).
pub const MAX_BODY_BYTES: u64 = 64 * 1024 * 1024;
/// The most points a [`PolyData`] holds.
pub const MAX_POINTS: usize = 1 << 20;
/// The most point attributes a [`PolyData`] holds.
pub const MAX_ATTRIBUTES: usize = 16;
/// The longest attribute name (the POLYDATA specification's limit), bytes.
pub const MAX_ATTRIBUTE_NAME: usize = 255;
/// Size of a `TRANSFORM` body: 12 float32.
pub const TRANSFORM_BODY_SIZE: usize = 48;

/// The message type of a `TRANSFORM`.
pub const TYPE_TRANSFORM: &str = "TRANSFORM";
/// The message type of a `POLYDATA`.
pub const TYPE_POLYDATA: &str = "POLYDATA";

/// Attribute type byte of point-data scalars.
const ATTRIBUTE_POINT_SCALARS: u8 = 0x00;

/// OpenIGTLink's CRC-64: ECMA-182 polynomial 0x42F0E1EBA9EA3693, initial value 0, not
/// reflected, no final xor (the `crc` crate's `CRC_64_ECMA_182`).
static CRC64: Crc<u64> = Crc::<u64>::new(&CRC_64_ECMA_182);

/// The CRC-64 of a message body, as the header carries it.
pub fn crc64(body: &[u8]) -> u64 {
    CRC64.checksum(body)
}

/// A device name: 1 to 20 bytes of printable ASCII (the header's `char[20]`).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct DeviceName(pub(crate) String);

/// Why a device or attribute name is refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum NameError {
    /// Empty.
    #[error("the name is empty")]
    Empty,
    /// Longer than the field holds.
    #[error("`{name}` is {len} bytes long; at most {max} fit")]
    TooLong {
        /// The name.
        name: String,
        /// Its length in bytes.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// A character outside printable ASCII.
    #[error("`{name}` holds a character outside printable ASCII (space to `~`)")]
    NotPrintableAscii {
        /// The name, escaped.
        name: String,
    },
}

fn check_name(name: &str, max: usize) -> Result<(), NameError> {
    if name.is_empty() {
        return Err(NameError::Empty);
    }
    if !name.bytes().all(|b| (0x20..=0x7e).contains(&b)) {
        return Err(NameError::NotPrintableAscii {
            name: name.escape_default().to_string(),
        });
    }
    if name.len() > max {
        return Err(NameError::TooLong {
            name: name.to_owned(),
            len: name.len(),
            max,
        });
    }
    Ok(())
}

impl DeviceName {
    /// The longest device name, bytes.
    pub const MAX_LEN: usize = 20;

    /// Check a device name.
    ///
    /// # Errors
    /// Empty, longer than 20 bytes, or not printable ASCII.
    pub fn new(name: &str) -> Result<DeviceName, NameError> {
        check_name(name, Self::MAX_LEN)?;
        Ok(DeviceName(name.to_owned()))
    }

    /// The name.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl std::fmt::Display for DeviceName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The header's 64-bit timestamp: seconds since 1970-01-01 UTC and a binary fraction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Timestamp {
    /// Whole seconds since the Unix epoch (wraps in 2106, as the protocol's field does).
    pub seconds: u32,
    /// Fraction of a second in units of 2⁻³² s.
    pub fraction: u32,
}

impl Timestamp {
    /// The timestamp of a moment (0 before 1970).
    pub fn from_system_time(time: SystemTime) -> Timestamp {
        let since = time.duration_since(UNIX_EPOCH).unwrap_or_default();
        // Truncating to the field's 32 bits is the protocol's own wrap-around.
        let seconds = since.as_secs() as u32;
        let fraction = ((u64::from(since.subsec_nanos()) << 32) / 1_000_000_000) as u32;
        Timestamp { seconds, fraction }
    }

    /// Now.
    pub fn now() -> Timestamp {
        Timestamp::from_system_time(SystemTime::now())
    }

    /// The field's value.
    pub fn to_u64(self) -> u64 {
        (u64::from(self.seconds) << 32) | u64::from(self.fraction)
    }

    /// From the field's value.
    pub fn from_u64(value: u64) -> Timestamp {
        Timestamp {
            seconds: (value >> 32) as u32,
            fraction: value as u32,
        }
    }

    /// Seconds since the epoch as a float.
    pub fn as_secs_f64(self) -> f64 {
        f64::from(self.seconds) + f64::from(self.fraction) / 4_294_967_296.0
    }
}

/// A decoded message header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    /// Header version.
    pub version: u16,
    type_name: [u8; 12],
    device_name: [u8; 20],
    /// Timestamp.
    pub timestamp: Timestamp,
    /// Body size, bytes.
    pub body_size: u64,
    /// The CRC-64 the sender computed over the body.
    pub crc: u64,
}

fn trim_nul(field: &[u8]) -> &[u8] {
    let end = field.iter().position(|&b| b == 0).unwrap_or(field.len());
    &field[..end]
}

impl Header {
    /// Parse the fixed 58 bytes (no check of the values).
    pub fn parse(bytes: &[u8; HEADER_SIZE]) -> Header {
        let mut type_name = [0; 12];
        type_name.copy_from_slice(&bytes[2..14]);
        let mut device_name = [0; 20];
        device_name.copy_from_slice(&bytes[14..34]);
        let u64_at = |i: usize| {
            let mut b = [0; 8];
            b.copy_from_slice(&bytes[i..i + 8]);
            u64::from_be_bytes(b)
        };
        Header {
            version: u16::from_be_bytes([bytes[0], bytes[1]]),
            type_name,
            device_name,
            timestamp: Timestamp::from_u64(u64_at(34)),
            body_size: u64_at(42),
            crc: u64_at(50),
        }
    }

    /// The message type, up to its first NUL.
    pub fn type_name(&self) -> &[u8] {
        trim_nul(&self.type_name)
    }

    /// The device name, up to its first NUL.
    pub fn device_name(&self) -> &[u8] {
        trim_nul(&self.device_name)
    }
}

/// Append one whole message to `out`: the header, then the body `write_body` appends;
/// the body size and CRC are filled in afterwards. `out` is not cleared.
fn encode_message(
    out: &mut Vec<u8>,
    type_name: &str,
    device: &DeviceName,
    timestamp: Timestamp,
    write_body: impl FnOnce(&mut Vec<u8>),
) {
    let start = out.len();
    out.extend_from_slice(&HEADER_VERSION.to_be_bytes());
    let mut field = [0u8; 12];
    field[..type_name.len()].copy_from_slice(type_name.as_bytes());
    out.extend_from_slice(&field);
    let mut field = [0u8; 20];
    field[..device.0.len()].copy_from_slice(device.0.as_bytes());
    out.extend_from_slice(&field);
    out.extend_from_slice(&timestamp.to_u64().to_be_bytes());
    out.extend_from_slice(&[0; 16]); // body size and CRC, filled in below
    let body_start = out.len();
    write_body(out);
    let body_size = (out.len() - body_start) as u64;
    let crc = crc64(&out[body_start..]);
    out[start + 42..start + 50].copy_from_slice(&body_size.to_be_bytes());
    out[start + 50..start + 58].copy_from_slice(&crc.to_be_bytes());
}

fn put_f32(out: &mut Vec<u8>, value: f32) {
    out.extend_from_slice(&value.to_be_bytes());
}

fn put_u32(out: &mut Vec<u8>, value: u32) {
    out.extend_from_slice(&value.to_be_bytes());
}

/// A rigid (or any affine) transform as `TRANSFORM` carries it: the upper 3×4 of a
/// homogeneous matrix, in float32.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Transform {
    /// The rotation's columns: `rotation[j][i]` is element (i+1, j+1) of the matrix.
    pub rotation: [[f32; 3]; 3],
    /// Translation, mm.
    pub translation: [f32; 3],
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform {
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        translation: [0.0; 3],
    };

    /// The body: R11 R21 R31 R12 R22 R32 R13 R23 R33 TX TY TZ (column by column, the
    /// specification's order).
    pub fn encode_body(&self, out: &mut Vec<u8>) {
        for column in &self.rotation {
            for &v in column {
                put_f32(out, v);
            }
        }
        for &v in &self.translation {
            put_f32(out, v);
        }
    }

    /// Append a whole `TRANSFORM` message.
    pub fn encode(&self, out: &mut Vec<u8>, device: &DeviceName, timestamp: Timestamp) {
        encode_message(out, TYPE_TRANSFORM, device, timestamp, |body| {
            self.encode_body(body);
        });
    }

    /// Decode a body.
    ///
    /// # Errors
    /// Not exactly 48 bytes.
    pub fn decode_body(body: &[u8]) -> Result<Transform, DecodeError> {
        if body.len() != TRANSFORM_BODY_SIZE {
            return Err(DecodeError::TransformSize { len: body.len() });
        }
        let mut values = [0f32; 12];
        for (v, chunk) in values.iter_mut().zip(body.chunks_exact(4)) {
            *v = f32::from_be_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]);
        }
        let mut t = Transform::default();
        for j in 0..3 {
            t.rotation[j].copy_from_slice(&values[3 * j..3 * j + 3]);
        }
        t.translation.copy_from_slice(&values[9..12]);
        Ok(t)
    }
}

/// A named scalar per point (a POLYDATA point-data attribute with one component).
#[derive(Debug, Clone, PartialEq)]
pub struct PointScalars {
    name: String,
    values: Vec<f32>,
}

impl PointScalars {
    /// A named set of values, one per point.
    ///
    /// # Errors
    /// A name that is empty, longer than 255 bytes or not printable ASCII.
    pub fn new(name: &str, values: Vec<f32>) -> Result<PointScalars, NameError> {
        check_name(name, MAX_ATTRIBUTE_NAME)?;
        Ok(PointScalars {
            name: name.to_owned(),
            values,
        })
    }

    /// The name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The values.
    pub fn values(&self) -> &[f32] {
        &self.values
    }
}

/// Why a [`PolyData`] cannot be built.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum PolyDataError {
    /// More points than [`MAX_POINTS`].
    #[error("{count} points; at most {MAX_POINTS}")]
    TooManyPoints {
        /// How many.
        count: usize,
    },
    /// A line cell's index names no point.
    #[error("line {line} refers to point {index}, but there are {points} points")]
    BadIndex {
        /// The line.
        line: usize,
        /// The index.
        index: u32,
        /// Number of points.
        points: usize,
    },
    /// A line cell without points.
    #[error("line {line} has no points")]
    EmptyLine {
        /// The line.
        line: usize,
    },
    /// The cells hold more indices than the point count allows (a bound on the size).
    #[error("the lines hold {words} indices; at most {max}")]
    TooManyIndices {
        /// How many.
        words: usize,
        /// The limit.
        max: usize,
    },
    /// More attributes than [`MAX_ATTRIBUTES`].
    #[error("{count} attributes; at most {MAX_ATTRIBUTES}")]
    TooManyAttributes {
        /// How many.
        count: usize,
    },
    /// An attribute without one value per point.
    #[error("attribute `{name}` has {values} values for {points} points")]
    AttributeLength {
        /// Its name.
        name: String,
        /// Its value count.
        values: usize,
        /// Number of points.
        points: usize,
    },
}

/// Points, line cells and point scalars: the part of VTK's poly data Bragg sends (no
/// vertices, polygons or triangle strips).
#[derive(Debug, Clone, PartialEq)]
pub struct PolyData {
    points: Vec<[f32; 3]>,
    lines: Vec<Vec<u32>>,
    attributes: Vec<PointScalars>,
}

impl PolyData {
    /// Check and assemble.
    ///
    /// # Errors
    /// See [`PolyDataError`].
    pub fn new(
        points: Vec<[f32; 3]>,
        lines: Vec<Vec<u32>>,
        attributes: Vec<PointScalars>,
    ) -> Result<PolyData, PolyDataError> {
        let n = points.len();
        if n > MAX_POINTS {
            return Err(PolyDataError::TooManyPoints { count: n });
        }
        let max_words = 4 * MAX_POINTS;
        let words: usize = lines.iter().map(|l| l.len() + 1).sum();
        if words > max_words {
            return Err(PolyDataError::TooManyIndices {
                words,
                max: max_words,
            });
        }
        for (line, cell) in lines.iter().enumerate() {
            if cell.is_empty() {
                return Err(PolyDataError::EmptyLine { line });
            }
            if let Some(&index) = cell.iter().find(|&&i| i as usize >= n) {
                return Err(PolyDataError::BadIndex {
                    line,
                    index,
                    points: n,
                });
            }
        }
        if attributes.len() > MAX_ATTRIBUTES {
            return Err(PolyDataError::TooManyAttributes {
                count: attributes.len(),
            });
        }
        if let Some(a) = attributes.iter().find(|a| a.values.len() != n) {
            return Err(PolyDataError::AttributeLength {
                name: a.name.clone(),
                values: a.values.len(),
                points: n,
            });
        }
        Ok(PolyData {
            points,
            lines,
            attributes,
        })
    }

    /// A polyline: the points and one line cell through all of them in order.
    ///
    /// # Errors
    /// See [`PolyDataError`].
    pub fn polyline(
        points: Vec<[f32; 3]>,
        attributes: Vec<PointScalars>,
    ) -> Result<PolyData, PolyDataError> {
        let n = u32::try_from(points.len().min(MAX_POINTS + 1)).unwrap_or(u32::MAX);
        let lines = if n == 0 {
            vec![]
        } else {
            vec![(0..n).collect()]
        };
        PolyData::new(points, lines, attributes)
    }

    /// The points.
    pub fn points(&self) -> &[[f32; 3]] {
        &self.points
    }

    /// The line cells (point indices).
    pub fn lines(&self) -> &[Vec<u32>] {
        &self.lines
    }

    /// The point attributes.
    pub fn attributes(&self) -> &[PointScalars] {
        &self.attributes
    }

    /// The body, per the POLYDATA specification: ten u32 counts (points, vertices and
    /// their size in bytes, lines and size, polygons and size, triangle strips and size,
    /// attributes); the points as float32 x y z; each line as its index count and the
    /// indices (u32); the attribute headers (type byte, component-count byte, u32 value
    /// count), the NUL-terminated names padded to an even length, and the values.
    ///
    /// The attribute header's 16-bit type is written as the OpenIGTLink library packs it
    /// (`igtl_polydata_pack`: the type byte first, then the component count), which is
    /// what 3D Slicer reads.
    pub fn encode_body(&self, out: &mut Vec<u8>) {
        // Sizes fit u32: the constructor bounds points, indices and attributes.
        let line_words: usize = self.lines.iter().map(|l| l.len() + 1).sum();
        put_u32(out, self.points.len() as u32);
        put_u32(out, 0); // vertices
        put_u32(out, 0);
        put_u32(out, self.lines.len() as u32);
        put_u32(out, 4 * line_words as u32);
        put_u32(out, 0); // polygons
        put_u32(out, 0);
        put_u32(out, 0); // triangle strips
        put_u32(out, 0);
        put_u32(out, self.attributes.len() as u32);
        for p in &self.points {
            for &v in p {
                put_f32(out, v);
            }
        }
        for line in &self.lines {
            put_u32(out, line.len() as u32);
            for &i in line {
                put_u32(out, i);
            }
        }
        for a in &self.attributes {
            out.push(ATTRIBUTE_POINT_SCALARS);
            out.push(1);
            put_u32(out, a.values.len() as u32);
        }
        let mut names = 0usize;
        for a in &self.attributes {
            out.extend_from_slice(a.name.as_bytes());
            out.push(0);
            names += a.name.len() + 1;
        }
        if names % 2 == 1 {
            out.push(0);
        }
        for a in &self.attributes {
            for &v in &a.values {
                put_f32(out, v);
            }
        }
    }

    /// Append a whole `POLYDATA` message.
    pub fn encode(&self, out: &mut Vec<u8>, device: &DeviceName, timestamp: Timestamp) {
        encode_message(out, TYPE_POLYDATA, device, timestamp, |body| {
            self.encode_body(body);
        });
    }

    /// Decode a body Bragg could have written (lines and point scalars only).
    ///
    /// # Errors
    /// Truncated or inconsistent sections, unsupported cells or attributes, trailing
    /// bytes.
    pub fn decode_body(body: &[u8]) -> Result<PolyData, DecodeError> {
        let mut r = Reader { bytes: body, at: 0 };
        let mut counts = [0u32; 10];
        for c in &mut counts {
            *c = r.u32()?;
        }
        let [
            npoints,
            nvert,
            _,
            nlines,
            size_lines,
            npoly,
            _,
            nstrips,
            _,
            nattr,
        ] = counts;
        if nvert != 0
            || npoly != 0
            || nstrips != 0
            || counts[2] != 0
            || counts[6] != 0
            || counts[8] != 0
        {
            return Err(DecodeError::Unsupported("vertex, polygon or strip cells"));
        }
        let npoints = npoints as usize;
        if npoints > MAX_POINTS || nattr as usize > MAX_ATTRIBUTES {
            return Err(DecodeError::PolyData(
                "more points or attributes than allowed",
            ));
        }
        // Every size is checked against the bytes left before anything is allocated.
        r.need(npoints * 12)?;
        let mut points = Vec::with_capacity(npoints);
        for _ in 0..npoints {
            points.push([r.f32()?, r.f32()?, r.f32()?]);
        }
        if size_lines % 4 != 0 {
            return Err(DecodeError::PolyData(
                "line section size not a multiple of 4",
            ));
        }
        let line_end = r.at + r.need(size_lines as usize)?;
        let mut lines = Vec::with_capacity((nlines as usize).min(size_lines as usize / 4));
        for _ in 0..nlines {
            if r.at >= line_end {
                return Err(DecodeError::PolyData("fewer lines than NLINES"));
            }
            let len = r.u32()? as usize;
            if r.at + len * 4 > line_end {
                return Err(DecodeError::PolyData("a line runs past its section"));
            }
            let mut cell = Vec::with_capacity(len);
            for _ in 0..len {
                cell.push(r.u32()?);
            }
            lines.push(cell);
        }
        if r.at != line_end {
            return Err(DecodeError::PolyData(
                "line section size does not match its lines",
            ));
        }
        let nattr = nattr as usize;
        let mut headers = Vec::with_capacity(nattr);
        for _ in 0..nattr {
            let kind = r.u8()?;
            let components = r.u8()?;
            let n = r.u32()?;
            if kind != ATTRIBUTE_POINT_SCALARS || components != 1 {
                return Err(DecodeError::Unsupported(
                    "attributes other than one-component point scalars",
                ));
            }
            headers.push(n as usize);
        }
        let mut names = Vec::with_capacity(nattr);
        let mut name_bytes = 0usize;
        for _ in 0..nattr {
            let rest = &body[r.at..];
            let len = rest
                .iter()
                .position(|&b| b == 0)
                .ok_or(DecodeError::PolyData("an attribute name without its NUL"))?;
            let name = std::str::from_utf8(&rest[..len])
                .map_err(|_| DecodeError::PolyData("an attribute name that is not ASCII"))?
                .to_owned();
            r.at += len + 1;
            name_bytes += len + 1;
            names.push(name);
        }
        if name_bytes % 2 == 1 {
            r.u8()?;
        }
        let mut attributes = Vec::with_capacity(nattr);
        for (name, n) in names.into_iter().zip(headers) {
            r.need(n.saturating_mul(4))?;
            let mut values = Vec::with_capacity(n);
            for _ in 0..n {
                values.push(r.f32()?);
            }
            let a = PointScalars::new(&name, values)
                .map_err(|_| DecodeError::PolyData("an invalid attribute name"))?;
            attributes.push(a);
        }
        if r.at != body.len() {
            return Err(DecodeError::TrailingBytes {
                extra: body.len() - r.at,
            });
        }
        PolyData::new(points, lines, attributes).map_err(DecodeError::Invalid)
    }
}

/// A bounds-checked big-endian reader.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    /// Check that `n` more bytes are there; returns `n`.
    fn need(&self, n: usize) -> Result<usize, DecodeError> {
        let have = self.bytes.len() - self.at;
        if n > have {
            Err(DecodeError::Truncated { needed: n, have })
        } else {
            Ok(n)
        }
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        self.need(N)?;
        let mut b = [0; N];
        b.copy_from_slice(&self.bytes[self.at..self.at + N]);
        self.at += N;
        Ok(b)
    }

    fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.take::<1>()?[0])
    }

    fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_be_bytes(self.take()?))
    }

    fn f32(&mut self) -> Result<f32, DecodeError> {
        Ok(f32::from_be_bytes(self.take()?))
    }
}

/// Why bytes are not a message Bragg can read.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum DecodeError {
    /// Fewer bytes than the next field needs.
    #[error("truncated: {needed} more bytes needed, {have} left")]
    Truncated {
        /// Bytes needed.
        needed: usize,
        /// Bytes left.
        have: usize,
    },
    /// A header version other than 1.
    #[error("header version {0}; only version 1 is read")]
    Version(u16),
    /// A body larger than [`MAX_BODY_BYTES`].
    #[error("body of {0} bytes; at most {MAX_BODY_BYTES}")]
    BodyTooLarge(u64),
    /// The body's CRC differs from the header's.
    #[error("CRC mismatch: header {header:#018x}, body {body:#018x}")]
    Crc {
        /// The header's CRC.
        header: u64,
        /// The body's.
        body: u64,
    },
    /// A `TRANSFORM` body that is not 48 bytes.
    #[error("TRANSFORM body of {len} bytes; 48 expected")]
    TransformSize {
        /// Its length.
        len: usize,
    },
    /// An inconsistent POLYDATA body.
    #[error("POLYDATA: {0}")]
    PolyData(&'static str),
    /// Valid but beyond what Bragg reads.
    #[error("unsupported: {0}")]
    Unsupported(&'static str),
    /// Bytes after the last section.
    #[error("{extra} bytes after the last section")]
    TrailingBytes {
        /// How many.
        extra: usize,
    },
    /// Decoded sections that do not form a valid [`PolyData`].
    #[error("POLYDATA: {0}")]
    Invalid(PolyDataError),
}

/// A decoded message body.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Body {
    /// `TRANSFORM`.
    Transform(Transform),
    /// `POLYDATA`.
    PolyData(PolyData),
    /// Any other type, body left as bytes.
    Other(Vec<u8>),
}

/// A decoded message.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    /// The header.
    pub header: Header,
    /// The body.
    pub body: Body,
}

/// Decode the first message of `bytes`; returns it and the number of bytes it took.
///
/// Bounded: the body size is checked against [`MAX_BODY_BYTES`] and the bytes present
/// before anything is allocated, the CRC before the body is read.
///
/// # Errors
/// See [`DecodeError`].
pub fn decode(bytes: &[u8]) -> Result<(Message, usize), DecodeError> {
    let head: &[u8; HEADER_SIZE] = bytes
        .get(..HEADER_SIZE)
        .and_then(|h| h.try_into().ok())
        .ok_or(DecodeError::Truncated {
            needed: HEADER_SIZE,
            have: bytes.len(),
        })?;
    let header = Header::parse(head);
    if header.version != HEADER_VERSION {
        return Err(DecodeError::Version(header.version));
    }
    if header.body_size > MAX_BODY_BYTES {
        return Err(DecodeError::BodyTooLarge(header.body_size));
    }
    let size = header.body_size as usize;
    let rest = &bytes[HEADER_SIZE..];
    let body = rest.get(..size).ok_or(DecodeError::Truncated {
        needed: size,
        have: rest.len(),
    })?;
    let crc = crc64(body);
    if crc != header.crc {
        return Err(DecodeError::Crc {
            header: header.crc,
            body: crc,
        });
    }
    let decoded = match header.type_name() {
        b"TRANSFORM" => Body::Transform(Transform::decode_body(body)?),
        b"POLYDATA" => Body::PolyData(PolyData::decode_body(body)?),
        _ => Body::Other(body.to_vec()),
    };
    Ok((
        Message {
            header,
            body: decoded,
        },
        HEADER_SIZE + size,
    ))
}

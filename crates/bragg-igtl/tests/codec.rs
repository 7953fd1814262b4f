//! The codec against the specification: check values, hand-assembled bytes, round trips
//! and arbitrary input.

use bragg_igtl::codec::{
    self, Body, DecodeError, DeviceName, HEADER_SIZE, PointScalars, PolyData, Timestamp, Transform,
    crc64, decode,
};
use proptest::prelude::*;

/// CRC-64/ECMA-182's published check value (the CRC of the ASCII bytes "123456789"),
/// from the CRC catalogue — independent of the `crc` crate's own tests.
#[test]
fn crc_is_ecma_182() {
    assert_eq!(crc64(b"123456789"), 0x6C40_DF5F_0B49_7347);
    assert_eq!(crc64(b""), 0);
}

fn be32(v: u32) -> [u8; 4] {
    v.to_be_bytes()
}

fn bef(v: f32) -> [u8; 4] {
    v.to_be_bytes()
}

#[test]
fn header_is_58_big_endian_bytes() {
    let device = DeviceName::new("Tip").expect("valid by construction");
    let ts = Timestamp {
        seconds: 0x0102_0304,
        fraction: 0x8000_0000,
    };
    let mut out = Vec::new();
    Transform::IDENTITY.encode(&mut out, &device, ts);
    assert_eq!(out.len(), HEADER_SIZE + 48);
    // Version 1.
    assert_eq!(&out[0..2], &[0, 1]);
    // "TRANSFORM" NUL-padded to 12.
    assert_eq!(&out[2..14], b"TRANSFORM\0\0\0");
    // "Tip" NUL-padded to 20.
    let mut name = [0u8; 20];
    name[..3].copy_from_slice(b"Tip");
    assert_eq!(&out[14..34], &name);
    // Seconds then fraction.
    assert_eq!(&out[34..42], &[1, 2, 3, 4, 0x80, 0, 0, 0]);
    assert_eq!(&out[42..50], &48u64.to_be_bytes());
    assert_eq!(&out[50..58], &crc64(&out[58..]).to_be_bytes());
    // Half a second is 2^31 in 2^-32 units.
    assert_eq!(ts.as_secs_f64(), f64::from(0x0102_0304u32) + 0.5);
}

#[test]
fn transform_body_is_column_major_then_translation() {
    // The spec's order: R11 R21 R31 R12 R22 R32 R13 R23 R33 TX TY TZ.
    let t = Transform {
        rotation: [[11.0, 21.0, 31.0], [12.0, 22.0, 32.0], [13.0, 23.0, 33.0]],
        translation: [1.5, -2.5, 3.25],
    };
    let mut body = Vec::new();
    t.encode_body(&mut body);
    let expected: Vec<u8> = [
        11.0f32, 21.0, 31.0, 12.0, 22.0, 32.0, 13.0, 23.0, 33.0, 1.5, -2.5, 3.25,
    ]
    .iter()
    .flat_map(|v| bef(*v))
    .collect();
    assert_eq!(body, expected);
    assert_eq!(Transform::decode_body(&body), Ok(t));
}

/// A POLYDATA body assembled by hand from the specification's tables.
#[test]
fn polydata_body_matches_the_specification() {
    let points = vec![[0.0f32, 1.0, 2.0], [3.0, 4.0, 5.0], [6.0, 7.0, 8.0]];
    let k = PointScalars::new("k", vec![0.25, 0.5, 0.75]).expect("valid by construction");
    let p = PolyData::polyline(points, vec![k]).expect("valid by construction");
    let mut body = Vec::new();
    p.encode_body(&mut body);
    let mut e = Vec::new();
    // NPOINTS, NVERTICES, SIZE_VERTICES, NLINES, SIZE_LINES (4 words), NPOLYGONS,
    // SIZE_POLYGONS, NTRIANGLE_STRIPS, SIZE_TRIANGLE_STRIPS, NATTRIBUTES.
    for v in [3u32, 0, 0, 1, 16, 0, 0, 0, 0, 1] {
        e.extend(be32(v));
    }
    for v in [0.0f32, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0] {
        e.extend(bef(v));
    }
    for v in [3u32, 0, 1, 2] {
        e.extend(be32(v));
    }
    // Attribute header: type 0x00 (point scalars), 1 component, 3 values.
    e.extend([0x00, 0x01]);
    e.extend(be32(3));
    // "k\0" is even already: no padding.
    e.extend(b"k\0");
    for v in [0.25f32, 0.5, 0.75] {
        e.extend(bef(v));
    }
    assert_eq!(body, e);
    // An odd name length gets one padding byte.
    let k = PointScalars::new("kk", vec![1.0]).expect("valid by construction");
    let p = PolyData::polyline(vec![[0.0; 3]], vec![k]).expect("valid by construction");
    let mut body = Vec::new();
    p.encode_body(&mut body);
    let names_at = 40 + 12 + 8 + 6;
    assert_eq!(&body[names_at..names_at + 4], b"kk\0\0");
    assert_eq!(body.len(), names_at + 4 + 4);
}

#[test]
fn names_are_checked() {
    assert!(DeviceName::new("").is_err());
    assert!(DeviceName::new("a-name-of-21-bytes-xx").is_err());
    assert!(DeviceName::new("twenty-bytes-exactly").is_ok());
    assert!(DeviceName::new("tab\there").is_err());
    assert!(DeviceName::new("é").is_err());
    assert!(PointScalars::new(&"x".repeat(256), vec![]).is_err());
}

#[test]
fn polydata_is_checked() {
    assert!(PolyData::new(vec![[0.0; 3]], vec![vec![0, 1]], vec![]).is_err());
    assert!(PolyData::new(vec![[0.0; 3]], vec![vec![]], vec![]).is_err());
    let short = PointScalars::new("k", vec![]).expect("valid by construction");
    assert!(PolyData::polyline(vec![[0.0; 3]], vec![short]).is_err());
}

#[test]
fn decoder_rejects_what_it_must() {
    let device = DeviceName::new("Tip").expect("valid by construction");
    let mut out = Vec::new();
    Transform::IDENTITY.encode(&mut out, &device, Timestamp::default());
    // A flipped body bit fails the CRC.
    let mut bad = out.clone();
    bad[60] ^= 1;
    assert!(matches!(decode(&bad), Err(DecodeError::Crc { .. })));
    // Header version 2 is not read.
    let mut v2 = out.clone();
    v2[1] = 2;
    assert_eq!(decode(&v2), Err(DecodeError::Version(2)));
    // A cut message is truncated, not a panic.
    assert!(matches!(
        decode(&out[..out.len() - 1]),
        Err(DecodeError::Truncated { .. })
    ));
    // A huge body size is refused before allocating.
    let mut huge = out.clone();
    huge[42..50].copy_from_slice(&u64::MAX.to_be_bytes());
    assert!(matches!(decode(&huge), Err(DecodeError::BodyTooLarge(_))));
    let (m, used) = decode(&out).expect("valid by construction");
    assert_eq!(used, out.len());
    assert_eq!(m.header.device_name(), b"Tip");
    assert_eq!(m.body, Body::Transform(Transform::IDENTITY));
}

fn finite() -> impl Strategy<Value = f32> {
    -1.0e6f32..1.0e6
}

fn polydata() -> impl Strategy<Value = PolyData> {
    (0usize..40).prop_flat_map(|n| {
        let points = prop::collection::vec([finite(), finite(), finite()], n);
        let names = prop::collection::vec("[a-z_]{1,9}", 0..3);
        (points, names, prop::collection::vec(finite(), n * 3)).prop_map(
            move |(points, names, values)| {
                let attributes = names
                    .iter()
                    .enumerate()
                    .map(|(i, name)| {
                        PointScalars::new(name, values[i * n..(i + 1) * n].to_vec())
                            .expect("valid by construction")
                    })
                    .collect();
                PolyData::polyline(points, attributes).expect("valid by construction")
            },
        )
    })
}

proptest! {
    #[test]
    fn polydata_round_trips(p in polydata(), seconds in any::<u32>(), fraction in any::<u32>(),
                            name in "[A-Za-z0-9_]{1,20}") {
        let device = DeviceName::new(&name).expect("valid by construction");
        let ts = Timestamp { seconds, fraction };
        let mut out = Vec::new();
        p.encode(&mut out, &device, ts);
        let (m, used) = decode(&out).expect("valid by construction");
        prop_assert_eq!(used, out.len());
        prop_assert_eq!(m.header.timestamp, ts);
        prop_assert_eq!(m.header.device_name(), name.as_bytes());
        prop_assert_eq!(m.header.type_name(), b"POLYDATA");
        prop_assert_eq!(m.body, Body::PolyData(p));
    }

    #[test]
    fn transform_round_trips(r in [[finite(), finite(), finite()], [finite(), finite(), finite()],
                                   [finite(), finite(), finite()]],
                             t in [finite(), finite(), finite()]) {
        let x = Transform { rotation: r, translation: t };
        let mut out = Vec::new();
        x.encode(&mut out, &DeviceName::new("T").expect("valid by construction"), Timestamp::default());
        let (m, _) = decode(&out).expect("valid by construction");
        prop_assert_eq!(m.body, Body::Transform(x));
    }

    /// Arbitrary bytes never panic and never allocate beyond their bound.
    #[test]
    fn arbitrary_bytes_decode_or_fail(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = decode(&bytes);
        let _ = PolyData::decode_body(&bytes);
        let _ = Transform::decode_body(&bytes);
    }

    /// Arbitrary POLYDATA bodies behind a valid header (so the CRC passes and the body
    /// decoder is what gets exercised).
    #[test]
    fn arbitrary_polydata_bodies(counts in prop::collection::vec(0u32..8, 10),
                                 tail in prop::collection::vec(any::<u8>(), 0..300)) {
        let mut body: Vec<u8> = counts.iter().flat_map(|c| c.to_be_bytes()).collect();
        body.extend(tail);
        let mut msg = vec![0u8, 1];
        msg.extend(b"POLYDATA\0\0\0\0");
        msg.extend([0u8; 20]);
        msg.extend([0u8; 8]);
        msg.extend((body.len() as u64).to_be_bytes());
        msg.extend(codec::crc64(&body).to_be_bytes());
        msg.extend(&body);
        let _ = decode(&msg);
    }
}

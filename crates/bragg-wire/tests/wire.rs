//! The codecs against hand-built bytes (offsets written out from the published layouts,
//! not from the encoder), round trips, truncation at every byte, and arbitrary input.

use bragg_wire::hyperion::{PeakFrame, Request, Response};
use bragg_wire::sm130::{self, Command, DataFrame, StatusHeader};
use bragg_wire::{Decoded, WireError};
use proptest::prelude::*;

/// An sm130 reply body built byte by byte from the issue's offsets.
fn hand_built_sm130() -> Vec<u8> {
    let mut b = vec![0u8; 88];
    b[3] = 0x00; // status bits
    b[16] = 2; // channel 1: 2 peaks
    b[18] = 1; // channel 2: 1 peak
    b[24] = 0x34; // counter 0x1234
    b[25] = 0x12;
    b[28..32].copy_from_slice(&[0x78, 0x56, 0x34, 0x12]); // serial 0x12345678
    b[32..36].copy_from_slice(&[0x3f, 0x42, 0x0f, 0x00]); // 0x0f423f = 999_999 µs
    b[36..40].copy_from_slice(&[0x01, 0x00, 0x00, 0x00]); // 1 s
    b[47] = 0x00; // error code
    b[50] = 88;
    b[72..76].copy_from_slice(&[0x10, 0x27, 0x00, 0x00]); // granularity 10_000
    // 1535.0 nm = 15_350_000 = 0x00ea38f0; 1545.5 nm = 15_455_000 = 0x00ebd318
    b.extend_from_slice(&[0xf0, 0x38, 0xea, 0x00]);
    b.extend_from_slice(&[0x18, 0xd3, 0xeb, 0x00]);
    // 1540.25 nm = 15_402_500 = 0x00eb0604
    b.extend_from_slice(&[0x04, 0x06, 0xeb, 0x00]);
    b
}

#[test]
fn sm130_body_matches_the_published_offsets() {
    let body = hand_built_sm130();
    let f = DataFrame::decode_body(&body, false).expect("a valid body");
    let h = f.header();
    assert_eq!(h.counter, 0x1234);
    assert_eq!(h.serial_number, 0x1234_5678);
    assert_eq!((h.timestamp_s, h.timestamp_us), (1, 999_999));
    assert_eq!(h.granularity, 10_000);
    assert_eq!(f.peaks_nm(0).collect::<Vec<_>>(), vec![1535.0, 1545.5]);
    assert_eq!(f.peaks_nm(1).collect::<Vec<_>>(), vec![1540.25]);
    assert_eq!(f.peaks_nm(2).count(), 0);
    // And the encoder writes the same bytes.
    let mut again = Vec::new();
    f.encode_body(false, &mut again);
    assert_eq!(again, body);
}

#[test]
fn sm130_error_code_is_the_top_byte_of_the_word_at_44() {
    let mut body = hand_built_sm130();
    body[47] = 0x2a;
    body[44] = 0xff; // low bits are not the error code
    let f = DataFrame::decode_body(&body, false).expect("valid");
    assert_eq!(f.header().error_code, 0x2a);
}

#[test]
fn sm130_reply_prefix_is_ten_digits() {
    let mut out = Vec::new();
    sm130::encode_reply(b"SM130 v1", &mut out).expect("small");
    assert_eq!(out, b"0000000008SM130 v1");
    assert_eq!(
        sm130::split_reply(&out).expect("ok"),
        Decoded::Complete(10..18, 18)
    );
    assert_eq!(
        sm130::split_reply(&out[..12]).expect("ok"),
        Decoded::Incomplete(6)
    );
    assert!(matches!(
        sm130::split_reply(b"00000x0008SM130 v1"),
        Err(WireError::BadLengthPrefix { .. })
    ));
    // A length over the bound is refused before anything is allocated.
    assert!(matches!(
        sm130::split_reply(b"9999999999"),
        Err(WireError::TooLong { .. })
    ));
}

#[test]
fn sm130_streaming_needs_the_sync_token() {
    let body = hand_built_sm130();
    assert_eq!(DataFrame::decode_body(&body, true), Err(WireError::NoSync));
    let mut synced = body.clone();
    synced.extend_from_slice(b"XXXXXXXX");
    assert!(DataFrame::decode_body(&synced, true).is_ok());
    // Without streaming, the token is trailing garbage (not a multiple of 4 peaks).
    assert!(DataFrame::decode_body(&synced, false).is_err());
}

#[test]
fn sm130_counts_that_do_not_match_the_body_are_errors() {
    let mut body = hand_built_sm130();
    body[20] = 1; // channel 3 claims a peak that is not there
    assert!(matches!(
        DataFrame::decode_body(&body, false),
        Err(WireError::Short { .. })
    ));
    let mut body = hand_built_sm130();
    body[72..76].copy_from_slice(&[0; 4]);
    assert!(matches!(
        DataFrame::decode_body(&body, false),
        Err(WireError::Invalid { .. })
    ));
}

#[test]
fn sm130_commands_parse_as_sent() {
    assert_eq!(
        Command::parse(b"#GET_UNBUFFERED_DATA\r").expect("ok"),
        Command::GetUnbufferedData
    );
    assert_eq!(Command::parse(b"#idn?").expect("ok"), Command::Idn);
    assert_eq!(
        Command::parse(b"#SET_STREAMING_DATA 1").expect("ok"),
        Command::SetStreaming(true)
    );
    assert!(Command::parse(b"GET_DATA").is_err());
    assert!(Command::parse(b"#SET_STREAMING_DATA yes").is_err());
    let mut line = Vec::new();
    Command::GetSn.encode(&mut line);
    assert_eq!(line, b"#GET_SN\n");
}

/// Hyperion peak content built byte by byte: 2 channels, counts 1 and 2.
fn hand_built_peaks() -> Vec<u8> {
    let mut b = Vec::new();
    b.extend_from_slice(&28u16.to_le_bytes()); // 24 + 2 × 2 channels
    b.extend_from_slice(&1u16.to_le_bytes()); // version
    b.extend_from_slice(&[0; 4]); // reserved
    b.extend_from_slice(&77u64.to_le_bytes()); // serial number
    b.extend_from_slice(&1_700_000_000u32.to_le_bytes());
    b.extend_from_slice(&500_000_000u32.to_le_bytes());
    b.extend_from_slice(&1i16.to_le_bytes());
    b.extend_from_slice(&2i16.to_le_bytes());
    for nm in [1535.125f64, 1540.5, 1550.0] {
        b.extend_from_slice(&nm.to_le_bytes());
    }
    b
}

#[test]
fn hyperion_peaks_match_the_published_layout() {
    let content = hand_built_peaks();
    let f = PeakFrame::decode(&content).expect("valid");
    assert_eq!(f.serial_number, 77);
    assert_eq!(
        (f.timestamp_s, f.timestamp_ns),
        (1_700_000_000, 500_000_000)
    );
    assert_eq!(f.channel_count(), 2);
    assert_eq!(f.peaks_nm(0), &[1535.125]);
    assert_eq!(f.peaks_nm(1), &[1540.5, 1550.0]);
    let mut again = Vec::new();
    f.encode(&mut again);
    assert_eq!(again, content);
}

#[test]
fn hyperion_headers_are_eight_bytes() {
    let mut out = Vec::new();
    Request::new("#GetPeaks", "")
        .encode(&mut out)
        .expect("small");
    assert_eq!(&out[..8], &[0, 0, 9, 0, 0, 0, 0, 0]);
    assert_eq!(&out[8..], b"#GetPeaks");
    let mut out = Vec::new();
    Response {
        status: 1,
        kind: 0,
        message: "no".into(),
        content: vec![7],
    }
    .encode(&mut out)
    .expect("small");
    assert_eq!(out, [1, 0, 2, 0, 1, 0, 0, 0, b'n', b'o', 7]);
}

#[test]
fn hyperion_negative_or_mismatched_counts_are_errors() {
    let mut c = hand_built_peaks();
    c[24..26].copy_from_slice(&(-1i16).to_le_bytes());
    assert!(PeakFrame::decode(&c).is_err());
    let mut c = hand_built_peaks();
    c.push(0);
    assert!(matches!(
        PeakFrame::decode(&c),
        Err(WireError::Trailing { .. })
    ));
    let mut c = hand_built_peaks();
    c[0] = 25; // odd header length
    assert!(PeakFrame::decode(&c).is_err());
}

fn header() -> impl Strategy<Value = StatusHeader> {
    (
        any::<u8>(),
        any::<u16>(),
        any::<u32>(),
        0u32..1_000_000,
        any::<u32>(),
        any::<u8>(),
        1u32..=u32::MAX,
        any::<u32>(),
        any::<u32>(),
    )
        .prop_map(
            |(status, counter, serial_number, us, s, error_code, g, a, b)| StatusHeader {
                status,
                counter,
                serial_number,
                timestamp_us: us,
                timestamp_s: s,
                error_code,
                granularity: g,
                wavelength_start: a,
                wavelength_end: b,
            },
        )
}

fn channels4() -> impl Strategy<Value = [Vec<i32>; 4]> {
    proptest::array::uniform4(proptest::collection::vec(any::<i32>(), 0..12))
}

proptest! {
    #[test]
    fn sm130_frames_round_trip(h in header(), ch in channels4(), streaming in any::<bool>()) {
        let f = DataFrame::new(h, ch).expect("bounded");
        let mut wire = Vec::new();
        f.encode_reply(streaming, &mut wire);
        let Decoded::Complete(body, used) = sm130::split_reply(&wire).expect("ok") else {
            panic!("incomplete");
        };
        prop_assert_eq!(used, wire.len());
        prop_assert_eq!(DataFrame::decode_body(&wire[body], streaming).expect("ok"), f);
        // Every strict prefix is incomplete, never an error or a wrong frame.
        for cut in 0..wire.len() {
            prop_assert!(matches!(sm130::split_reply(&wire[..cut]), Ok(Decoded::Incomplete(_))));
        }
    }

    #[test]
    fn hyperion_peaks_round_trip(
        serial in any::<u64>(), s in any::<u32>(), ns in any::<u32>(), version in any::<u16>(),
        ch in proptest::collection::vec(proptest::collection::vec(any::<f64>(), 0..8), 0..17),
    ) {
        let f = PeakFrame::new(version, serial, s, ns, ch).expect("bounded");
        let mut content = Vec::new();
        f.encode(&mut content);
        let back = PeakFrame::decode(&content).expect("ok");
        // Bit patterns, so NaN payloads count too.
        prop_assert_eq!(back.channel_count(), f.channel_count());
        for c in 0..f.channel_count() {
            let a: Vec<u64> = f.peaks_nm(c).iter().map(|x| x.to_bits()).collect();
            let b: Vec<u64> = back.peaks_nm(c).iter().map(|x| x.to_bits()).collect();
            prop_assert_eq!(a, b);
        }
        prop_assert_eq!((back.serial_number, back.timestamp_s, back.timestamp_ns), (serial, s, ns));
        let r = Response::ok(content);
        let mut wire = Vec::new();
        r.encode(&mut wire).expect("small");
        prop_assert_eq!(Response::split(&wire).expect("ok"), Decoded::Complete(r, wire.len()));
        for cut in 0..wire.len() {
            prop_assert!(matches!(Response::split(&wire[..cut]), Ok(Decoded::Incomplete(_))));
        }
    }

    #[test]
    fn hyperion_requests_round_trip(cmd in "#[A-Za-z]{1,30}", arg in "[ -~]{0,40}", options in any::<u8>()) {
        let r = Request { options, command: cmd, argument: arg };
        let mut wire = Vec::new();
        r.encode(&mut wire).expect("small");
        prop_assert_eq!(Request::split(&wire).expect("ok"), Decoded::Complete(r, wire.len()));
    }

    #[test]
    fn sm130_commands_round_trip(name in "[A-Z_]{1,20}", args in "[!-~]{0,10}") {
        let c = Command::parse(format!("#{name} {args}").as_bytes());
        if let Ok(c) = c {
            let mut line = Vec::new();
            c.encode(&mut line);
            prop_assert_eq!(Command::split(&line).expect("ok"), Decoded::Complete(c, line.len()));
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400), streaming in any::<bool>()) {
        let _ = sm130::split_reply(&bytes);
        let _ = DataFrame::decode_body(&bytes, streaming);
        let _ = Command::split(&bytes);
        let _ = Request::split(&bytes);
        let _ = Response::split(&bytes);
        let _ = PeakFrame::decode(&bytes);
    }

    #[test]
    fn arbitrary_bodies_after_a_valid_header_never_panic(
        counts in proptest::array::uniform4(0u16..600), tail in proptest::collection::vec(any::<u8>(), 0..300)
    ) {
        let mut body = vec![0u8; 88];
        for (i, n) in counts.iter().enumerate() {
            body[16 + 2 * i..18 + 2 * i].copy_from_slice(&n.to_le_bytes());
        }
        body[72] = 1;
        body.extend_from_slice(&tail);
        if let Ok(f) = DataFrame::decode_body(&body, false) {
            let total: usize = (0..4).map(|c| f.raw_peaks(c).len()).sum();
            prop_assert_eq!(total * 4, tail.len());
        }
    }
}

//! Clients against the simulator servers over loopback, every fault included. Each test
//! is bounded: a few dozen frames, a duration limit as a guard.

mod common;

use std::time::Duration;

use bragg_acq::client::HyperionClient;
use bragg_acq::server::{self, Faults, Peaks};
use bragg_acq::{Event, Item, Limits, Source, SourceSpec};
use common::{REF_NM, columns, limits, map, options};

/// Row i: each grating shifted by a distinct, non-representable amount.
fn rows(n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| {
            REF_NM
                .iter()
                .enumerate()
                .map(|(c, l0)| l0 + 0.0123457 * (i as f64) * (c as f64 + 1.0) / 7.0)
                .collect()
        })
        .collect()
}

fn run(spec: &str, frames: u64, lim: Option<Limits>) -> Vec<Item> {
    let spec = SourceSpec::parse(spec).expect("a URL");
    let mut s = Source::open(
        &spec,
        &columns(),
        Some(&map()),
        lim.unwrap_or(limits(frames)),
    )
    .expect("opens");
    std::iter::from_fn(|| s.next_item()).collect()
}

fn frames(items: &[Item]) -> Vec<&bragg_acq::Frame> {
    items
        .iter()
        .filter_map(|i| match i {
            Item::Frame(f) => Some(f),
            _ => None,
        })
        .collect()
}

/// The wavelength an sm130 at granularity g reports for `nm`: the nearest count, over g.
fn quantised(nm: f64, g: f64) -> f64 {
    (nm * g).round() / g
}

#[test]
fn sm130_polling_delivers_every_row_in_order() {
    let data = rows(20);
    let srv = server::serve_sm130(
        Peaks::new(&map(), &columns(), &data).expect("laid out"),
        &options(Faults::default()),
    )
    .expect("binds");
    let items = run(&format!("sm130://{}", srv.addrs()[0]), 20, None);
    assert!(
        matches!(&items[0], Item::Event(Event::Connected { serial, .. }) if serial == "130001")
    );
    let got = frames(&items);
    assert_eq!(got.len(), 20);
    for (i, f) in got.iter().enumerate() {
        let want: Vec<f64> = data[i].iter().map(|&v| quantised(v, 1e6)).collect();
        assert_eq!(f.wavelengths_nm, want, "frame {i}");
        let stamp = f.stamp.as_ref().expect("stamped");
        assert_eq!(stamp.counter, i as u64);
        assert_eq!(stamp.serial, "130001");
        assert_eq!(f.ghost_peaks, 0);
    }
}

#[test]
fn sm130_streaming_and_another_granularity() {
    let data = rows(12);
    let faults = Faults {
        granularity: 10_000,
        ..Faults::default()
    };
    let srv = server::serve_sm130(
        Peaks::new(&map(), &columns(), &data).expect("laid out"),
        &options(faults),
    )
    .expect("binds");
    let items = run(&format!("sm130://{}?streaming=1", srv.addrs()[0]), 12, None);
    let got = frames(&items);
    assert_eq!(got.len(), 12);
    for (i, f) in got.iter().enumerate() {
        let want: Vec<f64> = data[i].iter().map(|&v| quantised(v, 1e4)).collect();
        assert_eq!(f.wavelengths_nm, want, "frame {i}");
    }
}

#[test]
fn dropped_and_ghost_peaks_become_records_and_counts() {
    let data = rows(12);
    let faults = Faults {
        drop_every: Some(4),
        ghost_every: Some(3),
        ..Faults::default()
    };
    let srv = server::serve_sm130(
        Peaks::new(&map(), &columns(), &data).expect("laid out"),
        &options(faults),
    )
    .expect("binds");
    let items = run(&format!("sm130://{}", srv.addrs()[0]), 12, None);
    let mut rejected = Vec::new();
    let mut ghosts = Vec::new();
    for item in &items {
        match item {
            Item::Rejected(r) => rejected.push((r.line, r.message.clone())),
            Item::Frame(f) if f.ghost_peaks > 0 => ghosts.push((f.line, f.ghost_peaks)),
            _ => {}
        }
    }
    // Frames 4, 8, 12 (1-based) lose channel 1's first peak, f1.aa1's.
    assert_eq!(
        rejected.iter().map(|r| r.0).collect::<Vec<_>>(),
        vec![4, 8, 12]
    );
    assert!(
        rejected[0]
            .1
            .starts_with("channel 1, grating `f1.aa1`: no peak in its window [1517.04"),
        "{}",
        rejected[0].1
    );
    // Frames 3, 6, 9 carry a ghost (12 is rejected for its drop, ghost and all).
    assert_eq!(ghosts, vec![(3, 1), (6, 1), (9, 1)]);
}

#[test]
fn a_disconnect_is_retried_and_the_gap_reported() {
    let data = rows(30);
    let faults = Faults {
        disconnect_after: Some(5),
        ..Faults::default()
    };
    let srv = server::serve_sm130(
        Peaks::new(&map(), &columns(), &data).expect("laid out"),
        &options(faults),
    )
    .expect("binds");
    let items = run(&format!("sm130://{}", srv.addrs()[0]), 12, None);
    assert_eq!(frames(&items).len(), 12);
    let events: Vec<&Event> = items
        .iter()
        .filter_map(|i| match i {
            Item::Event(e) => Some(e),
            _ => None,
        })
        .collect();
    assert!(
        events
            .iter()
            .any(|e| matches!(e, Event::Disconnected { .. })),
        "{events:?}"
    );
    assert!(
        events.iter().any(|e| matches!(
            e,
            Event::Connected {
                after_gap: Some(_),
                ..
            }
        )),
        "{events:?}"
    );
    // The simulator starts each connection at its first row: the counter goes back.
    assert!(
        events
            .iter()
            .any(|e| matches!(e, Event::CounterReset { from: 4, to: 0 })),
        "{events:?}"
    );
}

#[test]
fn a_stall_is_a_reported_timeout_never_a_hang() {
    let data = rows(10);
    let faults = Faults {
        stall_after: Some(3),
        ..Faults::default()
    };
    let srv = server::serve_sm130(
        Peaks::new(&map(), &columns(), &data).expect("laid out"),
        &options(faults),
    )
    .expect("binds");
    let lim = Limits {
        frames: Some(6),
        duration: Some(Duration::from_secs(10)),
        timeout: Some(Duration::from_millis(200)),
    };
    let items = run(&format!("sm130://{}", srv.addrs()[0]), 6, Some(lim));
    assert_eq!(frames(&items).len(), 6);
    assert!(
        items
            .iter()
            .any(|i| matches!(i, Item::Event(Event::Timeout { .. })))
    );
}

#[test]
fn skipped_counters_are_lost_frames() {
    // Rows released at 2 kHz, polled every ~5 ms: the counter skips between polls.
    let data = rows(50);
    let mut o = options(Faults::default());
    o.rate_hz = Some(2000.0);
    o.looping = true;
    let srv = server::serve_sm130(Peaks::new(&map(), &columns(), &data).expect("laid out"), &o)
        .expect("binds");
    let spec = SourceSpec::parse(&format!("sm130://{}", srv.addrs()[0])).expect("a URL");
    let mut s = Source::open(&spec, &columns(), Some(&map()), limits(5)).expect("opens");
    let mut lost = 0;
    let mut counters = Vec::new();
    while let Some(item) = s.next_item() {
        match item {
            Item::Event(Event::Lost { frames, .. }) => lost += frames,
            Item::Frame(f) => {
                counters.push(f.stamp.expect("stamped").counter);
                std::thread::sleep(Duration::from_millis(5));
            }
            _ => {}
        }
    }
    assert_eq!(counters.len(), 5);
    // Every skipped counter value is reported, no more, no less.
    assert_eq!(lost, counters[4] - counters[0] - 4, "{counters:?}");
    assert!(lost > 0);
}

#[test]
fn hyperion_stream_delivers_exact_wavelengths() {
    let data = rows(20);
    let srv = server::serve_hyperion(
        Peaks::new(&map(), &columns(), &data).expect("laid out"),
        &options(Faults::default()),
    )
    .expect("binds");
    let [cmd, stream] = [srv.addrs()[0], srv.addrs()[1]];
    let items = run(
        &format!("hyperion://{cmd}?stream_port={}", stream.port()),
        20,
        None,
    );
    assert!(
        matches!(&items[0], Item::Event(Event::Connected { serial, .. }) if serial == server::HYPERION_SERIAL)
    );
    let got = frames(&items);
    assert_eq!(got.len(), 20);
    for (i, f) in got.iter().enumerate() {
        assert_eq!(f.wavelengths_nm, data[i], "frame {i}");
        assert_eq!(f.stamp.as_ref().expect("stamped").counter, i as u64);
    }
}

#[test]
fn hyperion_answers_identification_and_get_peaks() {
    let data = rows(3);
    let srv = server::serve_hyperion(
        Peaks::new(&map(), &columns(), &data).expect("laid out"),
        &options(Faults::default()),
    )
    .expect("binds");
    let mut s = std::net::TcpStream::connect(srv.addrs()[0]).expect("connects");
    s.set_read_timeout(Some(Duration::from_secs(5)))
        .expect("timeout");
    let mut buf = Vec::new();
    let t = Duration::from_secs(5);
    let mut ask = |c: &str| HyperionClient::execute(&mut s, &mut buf, t, c, "");
    assert_eq!(ask("#isready").expect("ok").content, vec![1]);
    assert_eq!(
        ask("#GetDutChannelCount").expect("ok").content,
        4u32.to_le_bytes()
    );
    assert_eq!(
        ask("#GetSerialNumber").expect("ok").content,
        server::HYPERION_SERIAL.as_bytes()
    );
    let p = bragg_wire::hyperion::PeakFrame::decode(&ask("#GetPeaks").expect("ok").content)
        .expect("peak content");
    // Channel 1 carries f1's gratings in ascending wavelength, channel 2 f2's.
    assert_eq!(p.peaks_nm(0), &[data[0][0], data[0][2], data[0][4]]);
    assert_eq!(p.peaks_nm(1), &[data[0][1], data[0][3], data[0][5]]);
    assert!(ask("#NoSuchCommand").is_err());
}

#[test]
fn sm130_answers_identification() {
    use std::io::{Read, Write};
    let srv = server::serve_sm130(
        Peaks::new(&map(), &columns(), &rows(2)).expect("laid out"),
        &options(Faults::default()),
    )
    .expect("binds");
    let mut s = std::net::TcpStream::connect(srv.addrs()[0]).expect("connects");
    s.set_read_timeout(Some(Duration::from_secs(5)))
        .expect("timeout");
    s.write_all(b"#IDN?\n").expect("writes");
    let mut prefix = [0u8; 10];
    s.read_exact(&mut prefix).expect("reads");
    let n = bragg_wire::sm130::parse_length(&prefix).expect("a length");
    let mut body = vec![0; n];
    s.read_exact(&mut body).expect("reads");
    assert_eq!(body, server::SM130_IDN.as_bytes());
}

#[test]
fn a_server_that_is_not_there_is_retried_with_backoff() {
    // Bind and drop: a port with (very likely) nobody listening.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port();
    let lim = Limits {
        frames: Some(1),
        duration: Some(Duration::from_millis(700)),
        timeout: Some(Duration::from_millis(200)),
    };
    let items = run(&format!("sm130://127.0.0.1:{port}"), 1, Some(lim));
    let retries: Vec<Duration> = items
        .iter()
        .filter_map(|i| match i {
            Item::Event(Event::ConnectFailed { retry_in, .. }) => Some(*retry_in),
            _ => None,
        })
        .collect();
    assert!(retries.len() >= 2, "{retries:?}");
    assert_eq!(retries[0], Duration::from_millis(100));
    assert_eq!(retries[1], Duration::from_millis(200));
    assert!(frames(&items).is_empty());
}

/// Rows released at `rate` from a looping server; the first `n` frames of `url_query`,
/// the client pausing `pause` after every `every`-th frame. Returns the counters and the
/// frames reported lost.
fn paced(query: &str, rate: f64, n: u64, every: usize, pause: Duration) -> (Vec<u64>, u64) {
    let data = rows(50);
    let mut o = options(Faults::default());
    o.rate_hz = Some(rate);
    o.looping = true;
    let srv = server::serve_sm130(Peaks::new(&map(), &columns(), &data).expect("laid out"), &o)
        .expect("binds");
    let spec = SourceSpec::parse(&format!("sm130://{}{query}", srv.addrs()[0])).expect("a URL");
    let mut s = Source::open(&spec, &columns(), Some(&map()), limits(n)).expect("opens");
    let (mut lost, mut counters) = (0, Vec::new());
    while let Some(item) = s.next_item() {
        match item {
            Item::Event(Event::Lost { frames, .. }) => lost += frames,
            Item::Frame(f) => {
                let c = f.stamp.expect("stamped").counter;
                // The row an acquisition serves is its counter modulo the rows.
                let want: Vec<f64> = data[(c % 50) as usize]
                    .iter()
                    .map(|&v| quantised(v, 1e6))
                    .collect();
                assert_eq!(f.wavelengths_nm, want, "counter {c}");
                counters.push(c);
                if counters.len().is_multiple_of(every) {
                    std::thread::sleep(pause);
                }
            }
            Item::Rejected(r) => panic!("rejected: {}", r.message),
            _ => {}
        }
    }
    (counters, lost)
}

#[test]
fn buffered_polling_catches_up_after_a_pause_and_loses_nothing() {
    // 2 kHz, the client stops for 20 ms (40 acquisitions) after every 10th frame: the
    // unbuffered poll loses the acquisitions of each pause, `#GET_DATA` hands every one
    // out, in order, from the instrument's buffer.
    let (counters, lost) = paced("?mode=buffered", 2000.0, 60, 10, Duration::from_millis(20));
    assert_eq!(counters.len(), 60);
    assert_eq!(lost, 0, "{counters:?}");
    for w in counters.windows(2) {
        assert_eq!(w[1], w[0] + 1, "{counters:?}");
    }
    let (counters, lost) = paced("", 2000.0, 30, 10, Duration::from_millis(20));
    assert_eq!(counters.len(), 30);
    assert_eq!(lost, counters[29] - counters[0] - 29);
    assert!(
        lost >= 2 * 30,
        "two pauses of ~40 acquisitions lost: {lost}"
    );
}

#[test]
fn a_rate_limited_stream_sends_every_acquisition_once_in_order() {
    // Streaming at 2 kHz with the same pauses: the socket buffers what the client has not
    // read, and no acquisition is sent twice or skipped.
    let (counters, lost) = paced("?mode=streaming", 2000.0, 60, 10, Duration::from_millis(20));
    assert_eq!(counters.len(), 60);
    assert_eq!(lost, 0);
    for w in counters.windows(2) {
        assert_eq!(w[1], w[0] + 1, "{counters:?}");
    }
}

#[test]
fn a_buffer_overrun_is_reported_as_lost_frames() {
    // 20 kHz with a 300 ms pause: 6000 acquisitions, more than the buffer's depth, so
    // the oldest are lost and the counter gap says how many.
    let depth = server::SM130_BUFFER_DEPTH;
    let (counters, lost) = paced("?mode=buffered", 20_000.0, 4, 2, Duration::from_millis(300));
    assert_eq!(counters.len(), 4);
    assert_eq!(lost, counters[3] - counters[0] - 3);
    // After the pause the client resumes `depth` acquisitions behind the latest, so it
    // skipped at least the 6000 acquired during the pause less the buffer (an upper bound
    // would depend on how long the sleep really took).
    assert!(counters[2] >= counters[1] + 6000 - depth, "{counters:?}");
}

#[test]
fn a_stop_flag_ends_a_stalled_read_without_waiting_for_the_timeout() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    for url in [
        "sm130://{}",
        "sm130://{}?mode=buffered",
        "hyperion://{}?stream_port={}",
    ] {
        let faults = Faults {
            stall_after: Some(2),
            ..Faults::default()
        };
        let peaks = Peaks::new(&map(), &columns(), &rows(10)).expect("laid out");
        let srv = if url.starts_with("sm130") {
            server::serve_sm130(peaks, &options(faults))
        } else {
            server::serve_hyperion(peaks, &options(faults))
        }
        .expect("binds");
        let a = srv.addrs();
        let url = url.replacen("{}", &a[0].to_string(), 1).replacen(
            "{}",
            &a.get(1).map_or(0, |s| s.port()).to_string(),
            1,
        );
        let spec = SourceSpec::parse(&url).expect("a URL");
        // A read timeout of 20 s: only the flag can end the wait in time.
        let lim = Limits {
            frames: None,
            duration: Some(Duration::from_secs(30)),
            timeout: Some(Duration::from_secs(20)),
        };
        let mut s = Source::open(&spec, &columns(), Some(&map()), lim).expect("opens");
        let flag = Arc::new(AtomicBool::new(false));
        s.stop_on(Arc::clone(&flag));
        let mut got = 0;
        while got < 2 {
            if let Some(Item::Frame(_)) = s.next_item() {
                got += 1;
            }
        }
        let setter = {
            let flag = Arc::clone(&flag);
            std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(200));
                flag.store(true, Ordering::Relaxed);
            })
        };
        let t = std::time::Instant::now();
        // The server now answers nothing: the read waits until the flag is set.
        assert!(s.next_item().is_none(), "{url}");
        let waited = t.elapsed();
        assert!(s.stopped());
        assert!(
            waited >= Duration::from_millis(150) && waited < Duration::from_secs(5),
            "{url}: {waited:?}"
        );
        setter.join().expect("joins");
    }
}

//! The transports over loopback: the listener with clients, the client with a server,
//! reconnection, and a stalled peer that must not hold the publisher back.

use std::io::Read;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bragg_igtl::codec::{Body, HEADER_SIZE, Header, decode};
use bragg_igtl::stream::{Config, Event, EventSink, Publisher, Rate, Target};
use bragg_igtl::{Devices, Transform};

/// The tip frame of a straight shape.
const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn events() -> (EventSink, Arc<Mutex<Vec<Event>>>) {
    let log = Arc::new(Mutex::new(Vec::new()));
    let l = Arc::clone(&log);
    let sink: EventSink = Arc::new(move |e: &Event| l.lock().expect("log").push(e.clone()));
    (sink, log)
}

fn wait_for(log: &Arc<Mutex<Vec<Event>>>, what: impl Fn(&Event) -> bool) {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(10) {
        if log.lock().expect("log").iter().any(&what) {
            return;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("event not seen: {:?}", log.lock().expect("log"));
}

/// Read whole messages until the peer closes; returns the transforms' translations.
fn read_all(mut s: TcpStream) -> Vec<(Vec<u8>, Body)> {
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    let mut bytes = Vec::new();
    let _ = s.read_to_end(&mut bytes);
    let mut out = Vec::new();
    let mut at = 0;
    while at < bytes.len() {
        let (m, used) = decode(&bytes[at..]).expect("a valid message");
        out.push((m.header.device_name().to_vec(), m.body));
        at += used;
    }
    out
}

fn shape(i: usize) -> (Vec<[f64; 3]>, [f64; 3]) {
    let x = i as f64;
    (vec![[0.0, 0.0, 0.0], [x, 1.0, 0.0]], [x, 1.0, 0.0])
}

fn tips(messages: &[(Vec<u8>, Body)]) -> Vec<f32> {
    messages
        .iter()
        .filter_map(|(_, b)| match b {
            Body::Transform(Transform { translation, .. }) => Some(translation[0]),
            _ => None,
        })
        .collect()
}

fn config(target: Target, hz: f64) -> Config {
    Config {
        target,
        devices: Devices::default(),
        rate: Rate::new(hz).expect("a valid rate"),
    }
}

#[test]
fn listener_serves_each_client_and_the_last_shape() {
    let (sink, log) = events();
    let loopback: SocketAddr = "127.0.0.1:0".parse().expect("addr");
    let mut p = Publisher::start(config(Target::Listen(loopback), 1000.0), sink).expect("start");
    let addr = p.local_addr().expect("listening");
    assert!(matches!(log.lock().expect("log")[0], Event::Listening(a) if a == addr));
    let a = TcpStream::connect(addr).expect("connect a");
    let b = TcpStream::connect(addr).expect("connect b");
    let ra = std::thread::spawn(move || read_all(a));
    let rb = std::thread::spawn(move || read_all(b));
    let start = Instant::now();
    while log
        .lock()
        .expect("log")
        .iter()
        .filter(|e| matches!(e, Event::Connected(_)))
        .count()
        < 2
    {
        assert!(start.elapsed() < Duration::from_secs(10));
        std::thread::sleep(Duration::from_millis(5));
    }
    for i in 0..200 {
        let (c, tip) = shape(i);
        p.publish(&c, tip, IDENTITY);
    }
    let stats = p.finish();
    for r in [ra, rb] {
        let messages = r.join().expect("reader");
        // Each shape is a POLYDATA then a TRANSFORM, with the default device names.
        assert!(!messages.is_empty());
        for pair in messages.chunks(2) {
            assert_eq!(pair[0].0, b"BraggShape");
            assert!(matches!(pair[0].1, Body::PolyData(_)));
            assert_eq!(pair[1].0, b"BraggTip");
        }
        let t = tips(&messages);
        // In order, and the last shape always arrives.
        assert!(t.windows(2).all(|w| w[0] < w[1]), "{t:?}");
        assert_eq!(t.last().copied(), Some(199.0));
    }
    assert_eq!(stats.published, 200);
    assert_eq!(stats.connections, 2);
    // Every published shape was either sent or skipped, per client.
    assert_eq!(stats.sent + stats.skipped, 2 * 200);
    assert_eq!(stats.latencies_us.len() as u64, stats.sent);
}

#[test]
fn client_reconnects_when_the_server_comes_back() {
    // Reserve a port, then close it: the first attempts are refused.
    let port = TcpListener::bind("127.0.0.1:0")
        .expect("bind")
        .local_addr()
        .expect("addr")
        .port();
    let target = format!("127.0.0.1:{port}");
    let (sink, log) = events();
    let mut p =
        Publisher::start(config(Target::Connect(target.clone()), 1000.0), sink).expect("start");
    wait_for(&log, |e| matches!(e, Event::Waiting(..)));
    let (c, tip) = shape(1);
    p.publish(&c, tip, IDENTITY);
    // The server appears, takes one shape, and goes away (a Slicer restart).
    let server = TcpListener::bind(&target).expect("bind the server");
    let (first, _) = server.accept().expect("accept");
    let mut header = [0u8; HEADER_SIZE];
    let mut f = first;
    f.read_exact(&mut header).expect("a header");
    assert_eq!(Header::parse(&header).type_name(), b"POLYDATA");
    drop(f);
    // Publishing goes on while it is gone; the client comes back on its own.
    for i in 2..50 {
        let (c, tip) = shape(i);
        p.publish(&c, tip, IDENTITY);
        std::thread::sleep(Duration::from_millis(2));
    }
    let (second, _) = server.accept().expect("accept again");
    let reader = std::thread::spawn(move || read_all(second));
    wait_for(&log, |e| matches!(e, Event::Disconnected(..)));
    let (c, tip) = shape(77);
    p.publish(&c, tip, IDENTITY);
    let stats = p.finish();
    let t = tips(&reader.join().expect("reader"));
    assert_eq!(t.last().copied(), Some(77.0), "{t:?}");
    assert!(stats.connections >= 2);
}

/// A client that never reads: publishing stays fast, and the other client is served.
#[test]
fn a_stalled_peer_does_not_block_publishing() {
    let (sink, log) = events();
    let loopback: SocketAddr = "127.0.0.1:0".parse().expect("addr");
    let mut p = Publisher::start(config(Target::Listen(loopback), 1000.0), sink).expect("start");
    let addr = p.local_addr().expect("listening");
    let stalled = TcpStream::connect(addr).expect("connect");
    let good = TcpStream::connect(addr).expect("connect");
    let reader = std::thread::spawn(move || read_all(good));
    let start = Instant::now();
    while log
        .lock()
        .expect("log")
        .iter()
        .filter(|e| matches!(e, Event::Connected(_)))
        .count()
        < 2
    {
        assert!(start.elapsed() < Duration::from_secs(10));
        std::thread::sleep(Duration::from_millis(5));
    }
    // Big shapes (1.6 MB each) overfill the stalled socket's kernel buffers.
    let big: Vec<[f64; 3]> = (0..100_000).map(|i| [0.0, f64::from(i), 0.0]).collect();
    for i in 0..100 {
        p.publish(&big, [f64::from(i), 0.0, 0.0], IDENTITY);
        std::thread::sleep(Duration::from_millis(5));
    }
    let stats = p.finish();
    drop(stalled);
    let t = tips(&reader.join().expect("reader"));
    assert_eq!(t.last().copied(), Some(99.0));
    assert!(stats.skipped > 0);
    // The stalled peer was dropped after its write timeout.
    assert!(
        log.lock()
            .expect("log")
            .iter()
            .any(|e| matches!(e, Event::Disconnected(..)))
    );
}

#[test]
fn rates_are_checked() {
    assert!(Rate::new(0.0).is_err());
    assert!(Rate::new(f64::NAN).is_err());
    assert!(Rate::new(1001.0).is_err());
    assert_eq!(Rate::default().hz(), 30.0);
}

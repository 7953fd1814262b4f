//! The viewer's HTTP over loopback: the page, the state, the event stream, bad requests.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use bragg_view::{PAGE, Viewer};

fn viewer() -> Viewer {
    let addr: SocketAddr = "127.0.0.1:0".parse().expect("addr");
    Viewer::start(addr).expect("start")
}

fn get(addr: SocketAddr, request: &str) -> String {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    s.write_all(request.as_bytes()).expect("send");
    let mut out = String::new();
    s.read_to_string(&mut out).expect("read");
    out
}

#[test]
fn serves_the_embedded_page_and_the_state() {
    let v = viewer();
    let page = get(v.local_addr(), "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
    assert!(page.starts_with("HTTP/1.1 200 OK\r\n"), "{page}");
    assert!(page.contains("text/html"));
    assert!(page.ends_with(PAGE));
    // No network assets: nothing is fetched from elsewhere.
    assert!(!PAGE.contains("http://") && !PAGE.contains("https://"));
    v.update(|s| {
        s.frame = "7".into();
        s.tip_mm = [1.0, 2.0, 3.0];
    });
    let state = get(v.local_addr(), "GET /state HTTP/1.1\r\n\r\n");
    let body = state.split("\r\n\r\n").nth(1).expect("a body");
    let json: serde_json::Value = serde_json::from_str(body).expect("JSON");
    assert_eq!(json["frame"], "7");
    assert_eq!(json["seq"], 1);
    assert_eq!(json["tip_mm"], serde_json::json!([1.0, 2.0, 3.0]));
}

#[test]
fn streams_each_new_state_as_an_event() {
    let v = viewer();
    let mut s = TcpStream::connect(v.local_addr()).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    s.write_all(b"GET /events HTTP/1.1\r\n\r\n").expect("send");
    let mut r = BufReader::new(s);
    let mut line = String::new();
    r.read_line(&mut line).expect("status");
    assert_eq!(line, "HTTP/1.1 200 OK\r\n");
    let mut frames = Vec::new();
    let mut i = 0;
    while frames.len() < 3 {
        i += 1;
        v.update(|s| s.frame = i.to_string());
        line.clear();
        r.read_line(&mut line).expect("a line");
        if let Some(data) = line.strip_prefix("data: ") {
            let json: serde_json::Value = serde_json::from_str(data).expect("JSON");
            frames.push(json["seq"].as_u64().expect("seq"));
        }
    }
    // Increasing: each event is a newer state than the one before.
    assert!(frames.windows(2).all(|w| w[0] < w[1]), "{frames:?}");
}

#[test]
fn refuses_what_it_does_not_serve() {
    let v = viewer();
    assert!(get(v.local_addr(), "GET /nope HTTP/1.1\r\n\r\n").starts_with("HTTP/1.1 404"));
    assert!(get(v.local_addr(), "POST / HTTP/1.1\r\n\r\n").starts_with("HTTP/1.1 405"));
    // A head longer than the bound is refused, not buffered.
    let long = format!("GET / HTTP/1.1\r\nX: {}\r\n\r\n", "a".repeat(20_000));
    let mut s = TcpStream::connect(v.local_addr()).expect("connect");
    let _ = s.write_all(long.as_bytes());
    let mut out = String::new();
    let _ = s.read_to_string(&mut out);
    assert!(out.starts_with("HTTP/1.1 400"), "{out}");
}

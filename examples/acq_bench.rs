//! Live acquisition over loopback: the simulator serving the reference sensor, the
//! client reading it, each frame reconstructed and written as a JSON-sized line.
//!
//! `cargo run --release --example acq_bench -- [SECONDS]` (default 60 per source): an
//! sm130 acquiring at 1 kHz polled through its buffer (`#GET_DATA`), the same polled for
//! the latest acquisition (`#GET_UNBUFFERED_DATA`), then the Hyperion stream at 5 kHz. Reports frames received, frames lost (the
//! interrogator counter's gaps), latency from the frame's arrival (`next_item`
//! returning, i.e. after its last byte) to its output line written, p50 / p99 / max, and
//! the process CPU time over wall time.

use std::io::Write;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

use bragg_acq::server::{self, Faults, Peaks, ServeOptions};
use bragg_acq::{Event, Item, Limits, Source, SourceSpec};

fn cpu_seconds() -> f64 {
    // utime + stime of this process, in clock ticks (Linux /proc; 0 elsewhere).
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map_or(Vec::new(), |(_, rest)| rest.split_whitespace().collect());
    let tick = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (tick(11) + tick(12)) / 100.0
}

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(60.0);
    let text = include_str!("../sensors/reference-cdm.yaml");
    let desc = bragg_desc::parse(text.as_bytes()).expect("the reference sensor parses");
    let sensor = bragg_model::validate(&desc).expect("valid").sensor;
    let map = sensor.acquisition().expect("an acquisition section");
    let plan = bragg_compile::compile(&sensor);
    let reference = [1535.0, 1540.0, 1545.0, 1550.0, 1555.0, 1560.0];
    // Plan order: by node, fibers within (f1.aa1, f2.aa1, ...).
    let rows: Vec<Vec<f64>> = (0..1000)
        .map(|i| {
            let p = (i as f64 / 1000.0 * std::f64::consts::TAU).sin();
            plan.columns()
                .iter()
                .map(|c| {
                    let k = ["f1.aa1", "f2.aa1", "f1.aa2", "f2.aa2", "f1.aa3", "f2.aa3"]
                        .iter()
                        .position(|x| x == c)
                        .expect("a reference column");
                    reference[k] + if k % 2 == 0 { 0.8 * p } else { -0.8 * p }
                })
                .collect()
        })
        .collect();
    for (name, query, rate) in [
        ("sm130 buffered", "?mode=buffered", 1000.0),
        ("sm130 unbuffered", "", 1000.0),
        ("hyperion", "", 5000.0),
    ] {
        let sm130 = name.starts_with("sm130");
        let peaks = Peaks::new(map, plan.columns(), &rows).expect("laid out");
        let options = ServeOptions {
            bind: SocketAddr::from(([127, 0, 0, 1], 0)),
            rate_hz: Some(rate),
            looping: true,
            faults: Faults::default(),
        };
        let running = if sm130 {
            server::serve_sm130(peaks, &options)
        } else {
            server::serve_hyperion(peaks, &options)
        }
        .expect("binds");
        let a = running.addrs();
        let url = if sm130 {
            format!("sm130://{}{query}", a[0])
        } else {
            format!("hyperion://{}?stream_port={}", a[0], a[1].port())
        };
        let spec = SourceSpec::parse(&url).expect("a URL");
        let limits = Limits {
            frames: None,
            duration: Some(Duration::from_secs_f64(seconds)),
            timeout: Some(Duration::from_secs(2)),
        };
        let mut source = Source::open(&spec, plan.columns(), Some(map), limits).expect("opens");
        let mut engine = bragg_engine::Engine::new(plan.clone());
        let mut sink = std::io::sink();
        let mut line = Vec::with_capacity(16 * 1024);
        let (mut frames, mut lost, mut rejected) = (0u64, 0u64, 0u64);
        let mut latency_us = Vec::with_capacity((seconds * rate) as usize + 16);
        let (cpu0, wall0) = (cpu_seconds(), Instant::now());
        // sm130 polling: the Source polls as soon as a frame is handled; a poll that finds
        // the frame already seen (unbuffered: no new acquisition; buffered: the buffer
        // empty) waits 1/8 of the measured frame period before the next (a fixed 1 ms
        // poll against a 1 kHz instrument would skip a frame whenever the poll drifts past
        // a release, unbuffered).
        while let Some(item) = source.next_item() {
            let arrived = Instant::now();
            match item {
                Item::Frame(f) => {
                    frames += 1;
                    if let Ok(frame) = engine.reconstruct(&f.wavelengths_nm) {
                        line.clear();
                        let _ = writeln!(
                            line,
                            "{} {:?} {:?}",
                            f.id,
                            frame.tip,
                            f.stamp.map(|s| s.counter)
                        );
                        let _ = sink.write_all(&line);
                        let _ = sink.flush();
                    }
                    latency_us.push(arrived.elapsed().as_secs_f64() * 1e6);
                }
                Item::Rejected(_) => rejected += 1,
                Item::Event(Event::Lost { frames: n, .. }) => lost += n,
                Item::Event(_) => {}
            }
        }
        let wall = wall0.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - cpu0;
        latency_us.sort_by(f64::total_cmp);
        let q = |p: f64| {
            latency_us
                .get(((latency_us.len() as f64 - 1.0) * p) as usize)
                .copied()
                .unwrap_or(f64::NAN)
        };
        println!(
            "{name} @ {rate} Hz for {seconds} s: {frames} frames ({:.0}/s), {lost} lost, {rejected} rejected; latency p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; CPU {:.0} % of one core (client, server and engine in one process)",
            frames as f64 / wall,
            q(0.5),
            q(0.99),
            latency_us.last().copied().unwrap_or(f64::NAN),
            100.0 * cpu / wall
        );
        running.stop();
    }
}

//! `bragg view SENSOR SOURCE`: reconstruct a frame source and show the shape live in a
//! browser ([`bragg_view::Viewer`] on 127.0.0.1).
//!
//! The first stdout line is `listening on http://HOST:PORT/`. A frames file is replayed
//! at its recorded rate (its `time_s` column; 100 frames/s without one); `-` reads stdin
//! as it comes; an interrogator (`sm130://…`, `hyperion://…`, as for `reconstruct`, through
//! [`bragg_acq::Source`] and the sensor's `acquisition` section) as it acquires. When the
//! source ends the page keeps the last shape until the command is interrupted (Ctrl-C:
//! exit 0).

use std::io::{self, Write};
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use bragg_acq::pacing::Pacer;
use bragg_acq::{Item, Limits, Source, SourceSpec};
use bragg_engine::Engine;
use bragg_view::Viewer;

use crate::reconstruct::{Fatal, describe_frame_error};
use crate::{Failure, diag};

/// What `bragg view` was asked to do.
pub struct Request {
    /// The sensor description.
    pub sensor: PathBuf,
    /// Frames file, `-` for stdin, or an interrogator URL.
    pub source: PathBuf,
    /// Port on 127.0.0.1 (0: any free one).
    pub port: u16,
}

/// Run until interrupted (or until the source fails to open). Ctrl-C ends the command
/// with status 0 (the page stops updating).
pub fn run(request: &Request) -> Result<u8, Failure> {
    let sensor = crate::load_sensor(&request.sensor, None)?;
    let mut engine = Engine::new(bragg_compile::compile(&sensor));
    let spec = crate::reference::source_spec(&request.source)?;
    let plan = engine.plan().clone();
    let open = || {
        Source::open(
            &spec,
            plan.columns(),
            sensor.acquisition(),
            Limits::default(),
        )
        .map_err(Fatal)
    };
    let serve = || -> Result<Viewer, Failure> {
        let viewer = Viewer::start(SocketAddr::new(
            IpAddr::V4(Ipv4Addr::LOCALHOST),
            request.port,
        ))
        .map_err(|e| Fatal(e.to_string()))?;
        let mut out = io::stdout().lock();
        let _ = writeln!(out, "listening on http://{}/", viewer.local_addr());
        let _ = out.flush();
        Ok(viewer)
    };
    // A file is opened first (a missing one is an error before anything is served); stdin
    // and an interrogator only after the page is up, since opening them waits for their
    // header or their connection.
    let replay = matches!(spec, SourceSpec::File(_));
    let (viewer, mut source) = if replay {
        let source = open()?;
        (serve()?, source)
    } else {
        let viewer = serve()?;
        (viewer, open()?)
    };
    let name = source.name().to_owned();
    let interrupted = crate::live::interrupt_flag();
    source.stop_on(Arc::clone(&interrupted));
    let spatial = matches!(plan.geometry(), bragg_compile::Geometry::Spatial { .. });
    let limit = plan
        .curvature_limit_per_mm()
        .is_finite()
        .then_some(plan.curvature_limit_per_mm());
    let nodes: Vec<String> = plan.nodes().iter().map(|n| n.id().to_owned()).collect();
    viewer.update(|s| {
        s.spatial = spatial;
        s.length_mm = plan.length_mm();
        s.nodes.clone_from(&nodes);
        s.curvature_limit_per_mm = limit;
    });
    let start = Instant::now();
    let mut pacer = Pacer::default();
    let (mut good, mut rejected) = (0u64, 0u64);
    while let Some(item) = source.next_item() {
        let (id, line, time, outcome) = match item {
            Item::Event(e) => {
                diag!("{name}: {e}");
                continue;
            }
            Item::Frame(f) => {
                let outcome = engine
                    .reconstruct(&f.wavelengths_nm)
                    .map(|_| ())
                    .map_err(|e| describe_frame_error(&e, &plan));
                (f.id, f.line, f.time, outcome)
            }
            Item::Rejected(r) => (r.id, r.line, r.time, Err(r.message)),
        };
        if replay {
            // Replay at the recorded rate: the pacer says when this row is due.
            let due = pacer.due(time.as_ref().map(|t| t.value()));
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        match outcome {
            Ok(()) => {
                good += 1;
                let frame = engine.frame();
                viewer.update(|s| {
                    s.frame = id.to_string();
                    s.time_s = time.as_ref().map(|t| t.value());
                    s.centerline_mm.clone_from(&frame.centerline);
                    s.tip_mm = frame.tip;
                    s.curvature_per_mm.clear();
                    s.curvature_per_mm
                        .extend(frame.nodes.iter().map(|n| n.curvature_per_mm));
                    s.frames = good;
                });
            }
            Err(message) => {
                rejected += 1;
                diag!("{name}: line {line}: {message}");
                viewer.update(|s| {
                    s.rejected = rejected;
                    s.last_error = Some(format!("line {line}: {message}"));
                });
            }
        }
    }
    viewer.update(|s| s.ended = true);
    if !interrupted.load(Ordering::Relaxed) {
        diag!(
            "{name}: ended after {good} good and {rejected} rejected frames; serving the last shape until interrupted"
        );
        while !interrupted.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(100));
        }
    }
    diag!("{name}: interrupted (Ctrl-C) after {good} good and {rejected} rejected frames");
    Ok(crate::EXIT_OK)
}

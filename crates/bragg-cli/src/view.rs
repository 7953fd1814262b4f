//! `bragg view SENSOR SOURCE`: reconstruct a frame source and show the shape live in a
//! browser ([`bragg_view::Viewer`] on 127.0.0.1).
//!
//! The first stdout line is `listening on http://HOST:PORT/`. A frames file is replayed
//! at its recorded rate (its `time_s` column; 100 frames/s without one); `-` reads stdin
//! as it comes. When the source ends the page keeps the last shape until the command is
//! interrupted. Another source (an interrogator) plugs in where the frame reader is: any
//! producer of wavelength rows feeds the same loop.

use std::fs::File;
use std::io::{self, BufReader, Read, Write};
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use bragg_engine::Engine;
use bragg_io::FrameReader;
use bragg_view::Viewer;

use crate::reconstruct::{Fatal, describe_frame_error};
use crate::{Failure, diag};

/// Frames per second of a replayed file without `time_s`.
pub const DEFAULT_REPLAY_HZ: f64 = 100.0;

/// What `bragg view` was asked to do.
pub struct Request {
    /// The sensor description.
    pub sensor: PathBuf,
    /// Frames file, or `-` for stdin.
    pub source: PathBuf,
    /// Port on 127.0.0.1 (0: any free one).
    pub port: u16,
}

/// Run until interrupted (or until the source fails to open).
pub fn run(request: &Request) -> Result<u8, Failure> {
    let plan = crate::load_plan(&request.sensor, None)?;
    let mut engine = Engine::new(plan);
    let from_stdin = request.source.as_os_str() == "-";
    let reader: Box<dyn Read> = if from_stdin {
        Box::new(io::stdin().lock())
    } else {
        Box::new(
            File::open(&request.source)
                .map_err(|e| Fatal(format!("cannot read {}: {e}", request.source.display())))?,
        )
    };
    let name = if from_stdin {
        "<stdin>".to_owned()
    } else {
        request.source.display().to_string()
    };
    let plan = engine.plan().clone();
    let mut frames = FrameReader::new(BufReader::new(reader), plan.columns())
        .map_err(|e| Fatal(format!("{name}: {e}")))?;
    let viewer = Viewer::start(SocketAddr::new(
        IpAddr::V4(Ipv4Addr::LOCALHOST),
        request.port,
    ))
    .map_err(|e| Fatal(e.to_string()))?;
    {
        let mut out = io::stdout().lock();
        let _ = writeln!(out, "listening on http://{}/", viewer.local_addr());
        let _ = out.flush();
    }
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
    let mut wavelengths = vec![0.0; plan.columns().len()];
    let start = Instant::now();
    let mut first_time: Option<f64> = None;
    let (mut good, mut rejected) = (0u64, 0u64);
    while let Some(row) = frames.next_row(&mut wavelengths) {
        if !from_stdin {
            // Replay at the recorded rate: this row is due at its time since the first.
            let due = match row
                .time
                .as_ref()
                .map(|t| t.value())
                .filter(|t| t.is_finite())
            {
                Some(t) => t - *first_time.get_or_insert(t),
                None => (good + rejected) as f64 / DEFAULT_REPLAY_HZ,
            };
            let due = Duration::from_secs_f64(due.clamp(0.0, 1e7));
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        let outcome = row.outcome.map_err(|e| e.0).and_then(|()| {
            engine
                .reconstruct(&wavelengths)
                .map(|_| ())
                .map_err(|e| describe_frame_error(&e, &plan))
        });
        match outcome {
            Ok(()) => {
                good += 1;
                let frame = engine.frame();
                viewer.update(|s| {
                    s.frame = row.id.to_string();
                    s.time_s = row.time.as_ref().map(|t| t.value());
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
                diag!("{name}: line {}: {message}", row.line);
                viewer.update(|s| {
                    s.rejected = rejected;
                    s.last_error = Some(format!("line {}: {message}", row.line));
                });
            }
        }
    }
    viewer.update(|s| s.ended = true);
    diag!(
        "{name}: ended after {good} good and {rejected} rejected frames; serving the last shape until interrupted"
    );
    loop {
        std::thread::sleep(Duration::from_secs(3600));
    }
}

//! `bragg bench`: time the compiled pipeline in memory, without file I/O.
//!
//! Frames are the forward model's for bends swept from −90° to +90° of tip angle with a
//! small uniform temperature change ([`bragg_eval::frames::sweep`], made before the clock
//! starts), so consecutive frames differ as an interrogator's do. The engine runs every frame once per run; the figure is the
//! median over runs. JSON contract (`--format json`):
//! `{"frames", "samples", "frames_per_s", "us_per_frame"}`, with `"simd"` naming the build
//! of the planar walk that ran (the fastest the processor has unless `BRAGG_SIMD` asks
//! for a slower one).

use std::time::Instant;

use bragg_engine::Engine;
use bragg_model::Sensor;
use serde::Serialize;

use crate::reconstruct::Fatal;

/// The figures of one `bragg bench`.
#[derive(Debug, Serialize)]
pub struct BenchReport {
    /// Sensor name.
    pub sensor: String,
    /// Frames per run.
    pub frames: usize,
    /// Output samples per frame.
    pub samples: usize,
    /// Runs timed (the median is reported).
    pub runs: usize,
    /// Frames per second, median run.
    pub frames_per_s: f64,
    /// Microseconds per frame, median run.
    pub us_per_frame: f64,
    /// The build of the planar walk that ran (`avx512`, `avx2` or `baseline`; see
    /// `BRAGG_SIMD`).
    pub simd: &'static str,
}

/// Time `runs` passes over `count` frames.
pub fn run(sensor: &Sensor, count: usize, runs: usize) -> Result<BenchReport, Fatal> {
    let mut engine = Engine::new(bragg_compile::compile(sensor));
    let frames = bragg_eval::frames::sweep(sensor, count.max(1))
        .map_err(|e| Fatal(format!("cannot synthesise the frames: {e}")))?;
    // Warm up caches and branch predictors, and check every frame is accepted.
    for w in &frames {
        engine
            .reconstruct(w)
            .map_err(|e| Fatal(format!("synthetic frame rejected: {e}")))?;
    }
    let mut per_frame: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let start = Instant::now();
            let mut sum = 0.0;
            for w in &frames {
                if let Ok(frame) = engine.reconstruct(w) {
                    sum += frame.tip[0];
                }
            }
            std::hint::black_box(sum);
            start.elapsed().as_secs_f64() / frames.len() as f64
        })
        .collect();
    per_frame.sort_by(f64::total_cmp);
    let median = per_frame[per_frame.len() / 2];
    Ok(BenchReport {
        sensor: sensor.name().to_owned(),
        frames: frames.len(),
        samples: sensor.reconstruction().samples.get(),
        runs: per_frame.len(),
        frames_per_s: 1.0 / median,
        us_per_frame: median * 1e6,
        simd: bragg_engine::Simd::in_use().name(),
    })
}

//! What an engine carries from one frame to the next: the mechanics fit's warm start and
//! nothing else. After `Engine::forget_warm_start` a frame's result is a fresh engine's,
//! bit for bit — which is what lets a batch be cut into runs that any engine may take
//! (the Python package's threads) without its results depending on who took which.

mod common;

use bragg_engine::{Engine, Frame};
use bragg_model::Sensor;

/// A sweep of bends that change along the sensor, one frame per step.
fn sweep(s: &Sensor, steps: u32) -> Vec<Vec<f64>> {
    (0..steps)
        .map(|i| {
            let k = 0.04 * f64::from(i) / f64::from(steps) - 0.02;
            let raw: Vec<(f64, f64)> = (0..s.nodes().len())
                .map(|j| {
                    let kj = k * (1.0 + 0.3 * j as f64);
                    (kj.abs(), if kj < 0.0 { std::f64::consts::PI } else { 0.0 })
                })
                .collect();
            common::wavelengths(s, &raw, 0.5)
        })
        .collect()
}

/// Every number of a frame, as bits.
fn bits(f: &Frame) -> Vec<u64> {
    let mut v: Vec<u64> = f.centerline.iter().flatten().map(|x| x.to_bits()).collect();
    v.extend(f.tip.iter().chain(&f.tip_tangent).map(|x| x.to_bits()));
    v.extend(f.tip_rotation.iter().flatten().map(|x| x.to_bits()));
    v.push(f.tip_angle_rad.to_bits());
    v.push(f.mechanics.cable_moment_nmm.to_bits());
    v.extend(f.mechanics.loads.iter().map(|x| x.to_bits()));
    v
}

/// Each frame by an engine that ran the frames before it (after `forget` when asked),
/// against a fresh engine per frame: how many frames differ in any bit.
fn differing(yaml: &str, forget: bool) -> usize {
    let s = common::sensor(yaml);
    let plan = bragg_compile::compile(&s);
    let frames = sweep(&s, 12);
    let mut long = Engine::new(plan.clone());
    frames
        .iter()
        .filter(|w| {
            if forget {
                long.forget_warm_start();
            }
            let a = bits(long.reconstruct(w).expect("frame"));
            let mut fresh = Engine::new(plan.clone());
            let b = bits(fresh.reconstruct(w).expect("frame"));
            a != b
        })
        .count()
}

#[test]
fn interpolating_engines_carry_nothing_between_frames() {
    for yaml in [common::REFERENCE, common::THREE_FIBER, common::FIVE_NODE] {
        assert_eq!(differing(yaml, false), 0);
    }
}

#[test]
fn the_mechanics_fit_starts_from_the_last_frame_until_told_to_forget() {
    // Warm-started, the fit stops at its tolerance somewhere else than a cold start does:
    // the bits differ (so the test below is not vacuous) ...
    assert!(differing(common::MECHANICS, false) > 0);
    // ... and after forget_warm_start every frame is a fresh engine's.
    assert_eq!(differing(common::MECHANICS, true), 0);
}

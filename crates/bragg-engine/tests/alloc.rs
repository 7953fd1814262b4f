//! A frame allocates nothing after the engine is built: a counting global allocator.
#![allow(unsafe_code)] // a GlobalAlloc impl is unsafe by definition; it only counts

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Per thread, so the test harness's own threads cannot disturb the count.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    static BYTES: Cell<usize> = const { Cell::new(0) };
}

fn count(bytes: usize) {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
    let _ = BYTES.try_with(|c| c.set(c.get() + bytes));
}

fn bytes() -> usize {
    BYTES.with(Cell::get)
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

// SAFETY: forwards to the system allocator; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(layout.size());
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(new_size);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The description with its manipulator turned spatial (the channel at 20°).
fn spatial_copy(yaml: &str) -> String {
    let mut out = String::with_capacity(yaml.len() + 32);
    let mut turned = false;
    for line in yaml.lines() {
        if !turned && line.trim_start().starts_with("kind: planar") && line.starts_with("  k") {
            out.push_str("  kind: spatial\n  channel_direction_deg: 20.0\n");
            turned = true;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(turned, "no `  kind: planar` line");
    out
}

#[test]
fn frames_allocate_nothing_after_construction() {
    // Every planar layout, and the spatial ones: three-fiber-120 turned spatial (the
    // two-core layouts cannot be: with a temperature term their nodes are unobservable in
    // space) and the shipped spatial sensors.
    let cases = [
        common::REFERENCE.to_owned(),
        common::THREE_FIBER.to_owned(),
        common::FIVE_NODE.to_owned(),
        spatial_copy(common::THREE_FIBER),
        common::NEEDLE.to_owned(),
        common::MCF_4CORE.to_owned(),
        common::MCF_7CORE.to_owned(),
    ];
    for yaml in &cases {
        let s = common::sensor(yaml);
        let spatial = matches!(
            s.manipulator().kind,
            bragg_model::ManipulatorKind::Spatial { .. }
        );
        let mut engine = bragg_engine::Engine::new(bragg_compile::compile(&s));
        let frames: Vec<Vec<f64>> = (0..50)
            .map(|i| {
                let k = 0.001 * f64::from(i) - 0.025;
                common::wavelengths(
                    &s,
                    &vec![(k.abs(), if k < 0.0 { 3.0 } else { 0.2 }); s.nodes().len()],
                    2.0,
                )
            })
            .collect();
        let bad = vec![0.0; frames[0].len()];
        let _ = engine.reconstruct(&frames[0]);
        let before = allocations();
        for w in &frames {
            assert!(engine.reconstruct(w).is_ok());
            assert!(engine.reconstruct(&bad).is_err());
        }
        let after = allocations();
        assert_eq!(
            after - before,
            0,
            "{} (spatial: {spatial}) allocated",
            s.name()
        );
    }
}

/// An engine carries the scratch of its own walk only: a planar engine no spatial series
/// (tens of kilobytes), a spatial one no planar columns.
#[test]
fn an_engine_carries_the_scratch_of_its_geometry_only() {
    let built = |yaml: &str| {
        let plan = bragg_compile::compile(&common::sensor(yaml));
        let before = bytes();
        let engine = bragg_engine::Engine::new(plan);
        let used = bytes() - before;
        drop(engine);
        used
    };
    let planar = built(common::THREE_FIBER);
    let spatial = built(&spatial_copy(common::THREE_FIBER));
    // The spatial series alone: (48 + 1)·9 + (48 + 2)·3 vectors of eight f64.
    let series = ((48 + 1) * 9 + (48 + 2) * 3) * 8 * 8;
    assert!(spatial > series, "spatial engine {spatial} B");
    assert!(
        planar + series / 2 < spatial,
        "planar {planar} B, spatial {spatial} B"
    );
    assert!(planar < 64 * 1024, "planar engine {planar} B");
}

/// The mechanics reconstruction's fit (rod integrations, Gauss–Newton solves, the Hermite
/// profile) runs in the scratch space `Engine::new` sized.
#[test]
fn mechanics_frames_allocate_nothing_after_construction() {
    let s = common::sensor(common::MECHANICS);
    let mut engine = bragg_engine::Engine::new(bragg_compile::compile(&s));
    assert!(engine.plan().mechanics().is_some());
    let frames: Vec<Vec<f64>> = (0..30)
        .map(|i| {
            let k = 0.0015 * f64::from(i) - 0.02;
            // A bend that changes along the sensor, so the loads are not all zero.
            let raw: Vec<(f64, f64)> = (0..s.nodes().len())
                .map(|j| {
                    let kj = k * (1.0 + 0.3 * j as f64);
                    (kj.abs(), if kj < 0.0 { std::f64::consts::PI } else { 0.0 })
                })
                .collect();
            common::wavelengths(&s, &raw, 0.0)
        })
        .collect();
    let bad = vec![0.0; frames[0].len()];
    let _ = engine.reconstruct(&frames[0]);
    let before = allocations();
    let mut fitted = 0;
    for w in &frames {
        let frame = engine.reconstruct(w).expect("frame");
        fitted += usize::from(frame.mechanics.status == bragg_engine::MechanicsStatus::Fitted);
        assert!(engine.reconstruct(&bad).is_err());
    }
    assert_eq!(allocations() - before, 0, "mechanics frames allocated");
    assert!(fitted > 20, "only {fitted} of 30 frames fitted");
}

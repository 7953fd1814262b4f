//! A frame allocates nothing after the engine is built: a counting global allocator.
#![allow(unsafe_code)] // a GlobalAlloc impl is unsafe by definition; it only counts

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Per thread, so the test harness's own threads cannot disturb the count.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

// SAFETY: forwards to the system allocator; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn frames_allocate_nothing_after_construction() {
    for yaml in [common::REFERENCE, common::THREE_FIBER, common::FIVE_NODE] {
        for spatial in [false, true] {
            let yaml = if spatial {
                yaml.replace(
                    "  kind: planar\n",
                    "  kind: spatial\n  channel_direction_deg: 20.0\n",
                )
            } else {
                yaml.to_owned()
            };
            let s = common::sensor(&yaml);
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

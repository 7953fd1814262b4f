//! Fitting and evaluating allocate nothing after construction: a counting global allocator.
#![allow(unsafe_code)] // a GlobalAlloc impl is unsafe by definition; it only counts

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use bragg_numeric::{Extrapolation, PiecewiseCubic, SplineKind, cis, cmul, renormalize};

struct Counting;

thread_local! {
    /// Allocations made by this thread (so the test harness's other threads do not count).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the thread-local may already be gone while a thread shuts down.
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
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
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

const KINDS: [SplineKind; 3] = [
    SplineKind::NotAKnot,
    SplineKind::Natural,
    SplineKind::Linear,
];
const EXTRAPOLATIONS: [Extrapolation; 2] = [Extrapolation::Extend, Extrapolation::Constant];

#[test]
fn fits_and_evaluations_allocate_nothing() {
    const CAPACITY: usize = 24;
    let mut spline = PiecewiseCubic::with_capacity(CAPACITY);
    let x: [f64; CAPACITY] = std::array::from_fn(|k| (k as f64).powf(1.2) * 3.0);
    let y: [f64; CAPACITY] = std::array::from_fn(|k| (0.4 * k as f64).sin());
    let grid: [f64; 200] = std::array::from_fn(|k| -2.0 + k as f64 * 0.25);
    let mut out = [0.0; 200];
    let bad = [f64::NAN; CAPACITY];

    let before = allocations();
    let mut checksum = 0.0;
    let mut failures = 0;
    for round in 0..2000 {
        let n = 1 + round % CAPACITY;
        let kind = KINDS[round % 3];
        let extrapolation = EXTRAPOLATIONS[(round / 3) % 2];
        spline
            .fit(kind, extrapolation, &x[..n], &y[..n])
            .expect("valid input");
        let mut hint = 0;
        for &q in &grid[..40] {
            checksum += spline.eval(q) + spline.derivative(q) + spline.second_derivative(q);
            checksum += spline.antiderivative(q) + spline.integral(q, x[0] + 1.0);
            checksum +=
                spline.eval_hinted(q, &mut hint) + spline.antiderivative_hinted(q, &mut hint);
        }
        spline.eval_many(&grid, &mut out);
        checksum += out[17];
        spline.antiderivative_many(&grid, &mut out);
        checksum += out[101];
        // Failing fits, and formatting nothing: errors are plain values.
        failures += usize::from(spline.fit(kind, extrapolation, &x[..n], &bad[..n]).is_err());
        failures += usize::from(spline.fit(kind, extrapolation, &x, &y[..n]).is_err());
        let mut z = (1.0, 0.0);
        for k in 0..50 {
            z = cmul(z, cis(1e-3 * f64::from(k)));
        }
        checksum += renormalize(z).0;
    }
    let after = allocations();

    assert!(checksum.is_finite());
    // Every NaN fit fails; the mismatched one fails unless n = CAPACITY.
    let full = (0..2000).filter(|r| r % CAPACITY == CAPACITY - 1).count();
    assert_eq!(failures, 2 * 2000 - full);
    assert_eq!(after - before, 0, "allocations during fits and evaluations");
}

//! A counting global allocator (per thread, so parallel tests do not disturb
//! each other) and the checks that hot paths do not allocate.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use ffp::{Workspace, statics};

use crate::util;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // During thread teardown the counter may be gone; then nothing is counted.
        ALLOCATIONS.try_with(|c| c.set(c.get() + 1)).unwrap_or(());
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // During thread teardown the counter may be gone; then nothing is counted.
        ALLOCATIONS.try_with(|c| c.set(c.get() + 1)).unwrap_or(());
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by this thread so far.
pub fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

#[test]
fn model_evaluation_does_not_allocate() {
    let case = util::case("b17_roll_p02_LF");
    let mut ws = Workspace::new(&case.model);
    statics::evaluate(&case.model, &mut ws, &case.config);
    let before = allocations();
    for _ in 0..1000 {
        statics::evaluate(&case.model, &mut ws, &case.config);
    }
    assert_eq!(allocations() - before, 0);
    // The counter does count: a Vec allocates.
    let v: Vec<u8> = Vec::with_capacity(8);
    assert_eq!(allocations() - before, 1);
    drop(v);
}

//! The QP allocates nothing per solve (a counting global allocator).
//!
//! The counter is per thread: the test harness's main thread allocates while
//! the test runs (a process-wide counter made this test fail now and then).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use ffp_control::qp::{Qp, QpStatus};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // During thread teardown the counter may be gone; then nothing is counted.
    ALLOCATIONS.try_with(|c| c.set(c.get() + 1)).unwrap_or(());
}

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

// SAFETY: forwards to the system allocator; only counts.
#[allow(unsafe_code)]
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
fn solves_do_not_allocate() {
    let n = 6;
    let mut a = Vec::new();
    let mut b = Vec::new();
    for i in 0..n {
        for s in [1.0, -1.0] {
            let mut r = vec![0.0; n];
            r[i] = s;
            a.extend_from_slice(&r);
            b.push(0.5);
        }
    }
    a.extend_from_slice(&[1.0; 6]);
    b.push(-1.0);
    let c = [1.0, -2.0, 0.5, 3.0, -1.0, 0.0];
    let mut qp = Qp::new();
    let before = allocations();
    for k in 0..10_000 {
        let s = if k % 2 == 0 {
            qp.solve(n, &c, &a, &b)
        } else {
            qp.solve_warm(n, &c, &a, &b)
        };
        assert_eq!(s, QpStatus::Optimal);
    }
    assert_eq!(allocations() - before, 0);
    // The counter counts.
    let v: Vec<u8> = Vec::with_capacity(4);
    assert!(allocations() > before);
    drop(v);
}

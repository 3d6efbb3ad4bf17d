//! Failing C calls allocate nothing either (issue #16): a key in an empty
//! cell fails every cycle of a 400 Hz loop, and its message is written into
//! a buffer made once per thread. Lengths from C are bounded before a slice
//! is built.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{CStr, CString};

use ffp::table::{AxisSpec, CellData, Header, encode};
use ffp_lookup::CellStatus;
use ffp_lookup_c::*;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.try_with(|c| c.set(c.get() + 1)).unwrap_or(());
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

fn last_error() -> String {
    // SAFETY: ffp_last_error returns a NUL-terminated string.
    unsafe { CStr::from_ptr(ffp_last_error()) }
        .to_string_lossy()
        .into_owned()
}

/// A one-axis table whose two cells are both empty.
fn empty_table() -> (tempfile::TempDir, CString) {
    let header = Header {
        robot: "test".into(),
        urdf_sha256: [0; 32],
        spec: String::new(),
        axes: vec![AxisSpec {
            name: "foot_x".into(),
            lo: 0.0,
            hi: 1.0,
            count: 2,
        }],
    };
    let cells = vec![CellData::without_polytope(CellStatus::Empty); 2];
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.ffpt");
    std::fs::write(&path, encode(&header, &cells).unwrap()).unwrap();
    let c = CString::new(path.to_str().unwrap()).unwrap();
    (dir, c)
}

#[test]
fn failing_calls_do_not_allocate() {
    let (_dir, path) = empty_table();
    let mut t = std::ptr::null_mut();
    // SAFETY: valid path and out pointer.
    assert_eq!(
        unsafe { ffp_table_open(path.as_ptr(), &mut t) },
        FfpStatus::Ok
    );
    let mut b = std::ptr::null_mut();
    // SAFETY: NULL settings are the defaults; valid out pointer.
    assert_eq!(
        unsafe { ffp_bound_new(std::ptr::null(), &mut b) },
        FfpStatus::Ok
    );
    // Warm up this thread's message buffer (made on first use).
    let key = [0.3];
    let f = [0.0, 0.0, -10.0];
    let (mut margin, mut clamped) = (0.0, 0);
    // SAFETY: every pointer is valid for the lengths given.
    let first =
        unsafe { ffp_table_margin(t, key.as_ptr(), 1, f.as_ptr(), 0, &mut margin, &mut clamped) };
    assert_eq!(first, FfpStatus::EmptyCell);
    let input = FfpBoundInput {
        position: [0.0; 3],
        velocity: [0.0; 3],
        gripper: 0,
        key: key.as_ptr(),
        key_len: 1,
        interpolate: 0,
        foot_error: [0.0; 3],
        com: [0.0; 2],
        com_map: [[0.0; 3]; 2],
        feet: [[0.0; 2]; 8],
        n_feet: 0,
    };
    let mut output = FfpBoundOutput::default();
    let before = allocations();
    for i in 0..10_000 {
        // SAFETY: as above; the lengths below are refused before use.
        let s = unsafe {
            match i % 4 {
                0 => ffp_table_margin(
                    t,
                    key.as_ptr(),
                    1,
                    f.as_ptr(),
                    i % 2,
                    &mut margin,
                    &mut clamped,
                ),
                // A length past any table: refused before a slice is built.
                1 => ffp_table_margin(
                    t,
                    key.as_ptr(),
                    usize::MAX,
                    f.as_ptr(),
                    0,
                    &mut margin,
                    &mut clamped,
                ),
                2 => ffp_bound_update(b, t, &input, &mut output),
                _ => ffp_bound_update_polytope(
                    b,
                    f.as_ptr(),
                    f.as_ptr(),
                    usize::MAX,
                    &input,
                    &mut output,
                ),
            }
        };
        assert_ne!(s, FfpStatus::Ok);
    }
    assert_eq!(allocations() - before, 0, "failing calls allocated");
    // SAFETY: as above.
    let s =
        unsafe { ffp_table_margin(t, key.as_ptr(), 9, f.as_ptr(), 0, &mut margin, &mut clamped) };
    assert_eq!(s, FfpStatus::KeyLength);
    assert!(last_error().contains("key_len 9"), "{}", last_error());
    // SAFETY: as above.
    let s = unsafe { ffp_bound_update(b, t, &input, &mut output) };
    assert_eq!(s, FfpStatus::EmptyCell);
    assert!(last_error().contains("empty"), "{}", last_error());
    // SAFETY: objects from the calls above, not used afterwards.
    unsafe {
        ffp_bound_free(b);
        ffp_table_free(t);
    }
}

#[test]
fn long_messages_are_cut_not_overflowed() {
    let long = CString::new(format!("/nonexistent/{}", "x".repeat(2000))).unwrap();
    let mut t = std::ptr::null_mut();
    // SAFETY: valid path and out pointer.
    let s = unsafe { ffp_table_open(long.as_ptr(), &mut t) };
    assert_eq!(s, FfpStatus::Io);
    let msg = last_error();
    assert!(msg.starts_with("/nonexistent/xxx"), "{msg}");
    assert!(msg.len() <= 511, "{}", msg.len());
}

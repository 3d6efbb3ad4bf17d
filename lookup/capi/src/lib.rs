//! C API of `ffp-lookup` for C and C++ controllers: open a table, query
//! margins and largest forces, create a haptic bound, update it each
//! cycle, free everything. The header `include/ffp_lookup.h` is generated
//! from this file by cbindgen (a test keeps it up to date).
//!
//! Conventions: every function returns an [`FfpStatus`] (0 is success);
//! on failure [`ffp_last_error`] gives a message for the calling thread.
//! Objects are opaque and owned by the caller between `*_open`/`*_new` and
//! `*_free`. Outputs are written through caller-owned pointers; the query
//! and update calls allocate nothing and never unwind into C (a Rust panic,
//! which the code is built to never raise, becomes [`FfpStatus::Panic`]).
//! One object may be used by one thread at a time; tables are read-only
//! after opening and may be shared by threads that only query them.

use std::cell::RefCell;
use std::ffi::{CStr, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

use ffp_lookup::bound::{self, MAX_FEET};
use ffp_lookup::format::MAX_AXES;
use ffp_lookup::{CellStatus, QueryError, Table};

/// Result of every call.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FfpStatus {
    /// Success.
    Ok = 0,
    /// A required pointer was NULL.
    NullPointer = 1,
    /// The table file could not be read.
    Io = 2,
    /// The bytes are not a valid table (the message says why).
    InvalidTable = 3,
    /// A NaN or infinite input, or a path that is not UTF-8.
    BadInput = 4,
    /// The cell has no polytope: it is empty.
    EmptyCell = 5,
    /// The cell has no polytope: the configuration is unreachable.
    UnreachableCell = 6,
    /// The key has the wrong number of values.
    KeyLength = 7,
    /// More force rows than the bound holds.
    TooManyRows = 8,
    /// A Rust panic was caught (a bug; please report it).
    Panic = 9,
    /// The cell has no polytope: the solver refused it (`ffp dump` shows why).
    FailedCell = 10,
    /// The grid box around the key has no error bound (`interpolate` 2 of
    /// `ffp_table_margin`): treat the force as infeasible, or ask with 1.
    NoBound = 11,
}

/// Longest message [`ffp_last_error`] keeps (bytes, without the NUL);
/// longer ones are cut at a character boundary.
const ERROR_CAPACITY: usize = 511;

/// The last error's message, NUL-terminated, in a buffer made once per
/// thread: a failing call (a key in an empty cell, every cycle at 400 Hz)
/// writes into it and allocates nothing.
struct ErrorBuffer {
    bytes: [u8; ERROR_CAPACITY + 1],
    len: usize,
}

impl ErrorBuffer {
    fn clear(&mut self) {
        self.len = 0;
        self.bytes[0] = 0;
    }
}

impl std::fmt::Write for ErrorBuffer {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        for ch in s.chars() {
            if ch.len_utf8() > ERROR_CAPACITY - self.len {
                break;
            }
            let mut buf = [0u8; 4];
            let enc = ch.encode_utf8(&mut buf).as_bytes();
            // A NUL inside the message would cut it short in C.
            let enc: &[u8] = if ch == '\0' { b" " } else { enc };
            self.bytes[self.len..self.len + enc.len()].copy_from_slice(enc);
            self.len += enc.len();
        }
        self.bytes[self.len] = 0;
        Ok(())
    }
}

thread_local! {
    static LAST_ERROR: RefCell<ErrorBuffer> = const {
        RefCell::new(ErrorBuffer { bytes: [0; ERROR_CAPACITY + 1], len: 0 })
    };
}

fn fail(status: FfpStatus, msg: &str) -> FfpStatus {
    fail_fmt(status, format_args!("{msg}"))
}

/// [`fail`] with a formatted message, written straight into the buffer.
fn fail_fmt(status: FfpStatus, msg: std::fmt::Arguments<'_>) -> FfpStatus {
    LAST_ERROR.with(|e| {
        if let Ok(mut e) = e.try_borrow_mut() {
            e.clear();
            let _ = std::fmt::Write::write_fmt(&mut *e, msg);
        }
    });
    status
}

fn guard(f: impl FnOnce() -> FfpStatus) -> FfpStatus {
    catch_unwind(AssertUnwindSafe(f))
        .unwrap_or_else(|_| fail(FfpStatus::Panic, "internal error (panic) in ffp_lookup"))
}

fn from_query(e: QueryError) -> FfpStatus {
    match e {
        QueryError::NanKey => fail(FfpStatus::BadInput, "the key has a NaN"),
        QueryError::BadForce => fail(FfpStatus::BadInput, "the force or direction is not finite"),
        QueryError::KeyLength => fail(
            FfpStatus::KeyLength,
            "the key has the wrong number of values",
        ),
        QueryError::NoPolytope(s) => no_polytope(s),
        QueryError::Corrupt => fail(FfpStatus::InvalidTable, "inconsistent table"),
        QueryError::NoBound => fail(
            FfpStatus::NoBound,
            "the grid box around the key has no error bound (a calibration solve inside it found no polytope, or the table was made without calibration)",
        ),
    }
}

fn no_polytope(s: CellStatus) -> FfpStatus {
    match s {
        CellStatus::Empty => fail(FfpStatus::EmptyCell, "the cell is empty: no feasible force"),
        CellStatus::Failed => fail(
            FfpStatus::FailedCell,
            "the solver refused this cell when the table was made (ffp dump says why)",
        ),
        _ => fail(
            FfpStatus::UnreachableCell,
            "the cell is unreachable: no configuration",
        ),
    }
}

fn from_bound(s: bound::Status) -> FfpStatus {
    match s {
        bound::Status::Ok => FfpStatus::Ok,
        bound::Status::BadInput => fail(FfpStatus::BadInput, "a NaN or infinite input"),
        bound::Status::NoPolytope(c) => no_polytope(c),
        bound::Status::TooManyRows => fail(
            FfpStatus::TooManyRows,
            "more force rows than the bound holds",
        ),
        bound::Status::KeyLength => fail(
            FfpStatus::KeyLength,
            "the key has the wrong number of values",
        ),
    }
}

/// Make `msg` this thread's last error message, as a failing call does
/// (no allocation): for the C API that links this one (`ffp-capi`, the
/// real-time solver), so that one buffer and [`ffp_last_error`] serve both.
pub fn record_error(msg: std::fmt::Arguments<'_>) {
    fail_fmt(FfpStatus::Ok, msg);
}

/// The message of the last failed call on this thread ("" if none); valid
/// until the next call on this thread.
#[unsafe(no_mangle)]
pub extern "C" fn ffp_last_error() -> *const c_char {
    LAST_ERROR.with(|e| match e.try_borrow() {
        // Points into this thread's buffer, which lives as long as the thread.
        Ok(b) => b.bytes.as_ptr().cast(),
        Err(_) => c"".as_ptr(),
    })
}

/// An open table (opaque).
pub struct FfpTable {
    /// The file's bytes, leaked for the table's lifetime; freed by
    /// `ffp_table_free` after `table` is gone.
    bytes: *mut [u8],
    table: Table<'static>,
}

/// Open and check a table file. On success `*out` owns the table (free it
/// with `ffp_table_free`).
///
/// # Safety
/// `path` must be a NUL-terminated string and `out` a valid pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_table_open(path: *const c_char, out: *mut *mut FfpTable) -> FfpStatus {
    guard(|| {
        if path.is_null() || out.is_null() {
            return fail(FfpStatus::NullPointer, "ffp_table_open: NULL argument");
        }
        // SAFETY: the caller passes a NUL-terminated string.
        let Ok(p) = unsafe { CStr::from_ptr(path) }.to_str() else {
            return fail(FfpStatus::BadInput, "ffp_table_open: path is not UTF-8");
        };
        let bytes = match std::fs::read(p) {
            Ok(b) => b.into_boxed_slice(),
            Err(e) => return fail_fmt(FfpStatus::Io, format_args!("{p}: cannot read: {e}")),
        };
        let raw: *mut [u8] = Box::into_raw(bytes);
        // SAFETY: `raw` stays allocated until ffp_table_free drops the
        // table first and then reclaims it.
        let slice: &'static [u8] = unsafe { &*raw };
        match Table::from_bytes(slice) {
            Ok(table) => {
                let t = Box::new(FfpTable { bytes: raw, table });
                // SAFETY: `out` is valid (checked non-NULL).
                unsafe { *out = Box::into_raw(t) };
                FfpStatus::Ok
            }
            Err(e) => {
                // SAFETY: nothing borrows `raw` any more.
                drop(unsafe { Box::from_raw(raw) });
                fail_fmt(
                    FfpStatus::InvalidTable,
                    format_args!("{p}: not a valid ffp table: {e}"),
                )
            }
        }
    })
}

/// Free a table (NULL is ignored).
///
/// # Safety
/// `t` must come from `ffp_table_open` and not be used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_table_free(t: *mut FfpTable) {
    if t.is_null() {
        return;
    }
    // SAFETY: `t` came from Box::into_raw in ffp_table_open.
    let t = unsafe { Box::from_raw(t) };
    let bytes = t.bytes;
    drop(t);
    // SAFETY: the table that borrowed the bytes is gone.
    drop(unsafe { Box::from_raw(bytes) });
}

/// Number of grid axes of a table.
///
/// # Safety
/// `t` from `ffp_table_open`, `out` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_table_n_axes(t: *const FfpTable, out: *mut usize) -> FfpStatus {
    guard(|| {
        // SAFETY: pointers checked for NULL; validity is the caller's contract.
        let (Some(t), Some(out)) = (unsafe { t.as_ref() }, unsafe { out.as_mut() }) else {
            return fail(FfpStatus::NullPointer, "ffp_table_n_axes: NULL argument");
        };
        *out = t.table.axes().len();
        FfpStatus::Ok
    })
}

/// Axis `k` of a table: first and last grid point and point count.
///
/// # Safety
/// `t` from `ffp_table_open`; `lo`, `hi`, `count` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_table_axis(
    t: *const FfpTable,
    k: usize,
    lo: *mut f64,
    hi: *mut f64,
    count: *mut u32,
) -> FfpStatus {
    guard(|| {
        // SAFETY: pointers checked for NULL; validity is the caller's contract.
        let (Some(t), Some(lo), Some(hi), Some(count)) = (
            unsafe { t.as_ref() },
            unsafe { lo.as_mut() },
            unsafe { hi.as_mut() },
            unsafe { count.as_mut() },
        ) else {
            return fail(FfpStatus::NullPointer, "ffp_table_axis: NULL argument");
        };
        let Some(a) = t.table.axes().get(k) else {
            return fail_fmt(
                FfpStatus::BadInput,
                format_args!("ffp_table_axis: no axis {k}"),
            );
        };
        *lo = a.lo;
        *hi = a.hi;
        *count = a.count;
        FfpStatus::Ok
    })
}

/// Read `n` doubles from a C array; `None` for NULL. Callers bound `n`
/// first (a key has at most `MAX_AXES` values, a polytope at most
/// `MAX_ROWS` rows), so that no length from C builds an absurd slice.
///
/// # Safety
/// `p` must point to `n` doubles (or be NULL).
unsafe fn slice<'a>(p: *const f64, n: usize) -> Option<&'a [f64]> {
    // SAFETY: the caller's contract.
    (!p.is_null()).then(|| unsafe { std::slice::from_raw_parts(p, n) })
}

/// A key length past any table's axes is refused before a slice is built.
fn key_len_ok(key_len: usize) -> Result<(), FfpStatus> {
    if key_len > MAX_AXES {
        return Err(fail_fmt(
            FfpStatus::KeyLength,
            format_args!("key_len {key_len}: a table has at most {MAX_AXES} axes"),
        ));
    }
    Ok(())
}

/// Signed margin (N) of force `f` at `key`: positive inside the FFP.
/// `interpolate` 0: the nearest cell; 2: the bounded blend between grid
/// points (`Table::margin_bounded`: the corners' margins by barycentric
/// weight minus the box's calibrated error bound, a lower bound when not
/// negative and an estimate of how far outside when negative;
/// `FFP_STATUS_NO_BOUND` where the box has none); any other value: the
/// smallest margin over the grid simplex's corner cells. `*clamped` (may be NULL) is set to 1
/// when the key was outside the grid.
///
/// # Safety
/// `t` from `ffp_table_open`; `key` points to `key_len` doubles, `f` to 3;
/// `margin` valid; `clamped` valid or NULL.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_table_margin(
    t: *const FfpTable,
    key: *const f64,
    key_len: usize,
    f: *const f64,
    interpolate: c_int,
    margin: *mut f64,
    clamped: *mut c_int,
) -> FfpStatus {
    guard(|| {
        if let Err(e) = key_len_ok(key_len) {
            return e;
        }
        // SAFETY: pointers checked for NULL; sizes are the caller's contract.
        let (Some(t), Some(key), Some(f), Some(margin)) = (
            unsafe { t.as_ref() },
            unsafe { slice(key, key_len) },
            unsafe { slice(f, 3) },
            unsafe { margin.as_mut() },
        ) else {
            return fail(FfpStatus::NullPointer, "ffp_table_margin: NULL argument");
        };
        let f = [f[0], f[1], f[2]];
        let a = match interpolate {
            0 => t.table.margin(key, &f),
            2 => t.table.margin_bounded(key, &f),
            _ => t.table.margin_simplex(key, &f),
        };
        match a {
            Ok(a) => {
                *margin = a.value;
                // SAFETY: valid or NULL.
                if let Some(c) = unsafe { clamped.as_mut() } {
                    *c = c_int::from(a.clamped);
                }
                FfpStatus::Ok
            }
            Err(e) => from_query(e),
        }
    })
}

/// Largest force (N) along the unit direction `u` at the cell nearest
/// `key`; `*found` is 0 (and `*force` 0) when the ray misses the polytope.
///
/// # Safety
/// As `ffp_table_margin`; `u` points to 3 doubles; `force`, `found` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_table_max_force(
    t: *const FfpTable,
    key: *const f64,
    key_len: usize,
    u: *const f64,
    force: *mut f64,
    found: *mut c_int,
) -> FfpStatus {
    guard(|| {
        if let Err(e) = key_len_ok(key_len) {
            return e;
        }
        // SAFETY: pointers checked for NULL; sizes are the caller's contract.
        let (Some(t), Some(key), Some(u), Some(force), Some(found)) = (
            unsafe { t.as_ref() },
            unsafe { slice(key, key_len) },
            unsafe { slice(u, 3) },
            unsafe { force.as_mut() },
            unsafe { found.as_mut() },
        ) else {
            return fail(FfpStatus::NullPointer, "ffp_table_max_force: NULL argument");
        };
        let (i, _) = match t.table.nearest(key) {
            Ok(x) => x,
            Err(e) => return from_query(e),
        };
        let Some(cell) = t.table.cell(i) else {
            return fail(FfpStatus::InvalidTable, "inconsistent table");
        };
        match cell.max_force_along(&[u[0], u[1], u[2]]) {
            Ok(v) => {
                *force = v.unwrap_or(0.0);
                *found = c_int::from(v.is_some());
                FfpStatus::Ok
            }
            Err(e) => from_query(e),
        }
    })
}

/// Gains, limits and maps of the bound (units and defaults: see
/// `ffp_settings_default` and the Rust `ffp_lookup::bound::Settings`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct FfpSettings {
    /// Foot impedance stiffness K, diagonal (N/m).
    pub stiffness: [f64; 3],
    /// Workspace scaling alpha (m of foot per m of joystick).
    pub scaling: f64,
    /// Device-to-world rotation R, rows.
    pub device_to_world: [[f64; 3]; 3],
    /// Safety shrink s of the FFP.
    pub shrink: f64,
    /// Joystick travel before a facet where its wall starts (m).
    pub wall_margin: f64,
    /// Wall stiffness at the facet (N/m).
    pub wall_stiffness: f64,
    /// Wall damping on velocity into the wall (N s/m).
    pub wall_damping: f64,
    /// Device force limit (N).
    pub force_limit: f64,
    /// Contact-force dead band (N).
    pub dead_band: f64,
    /// Device newtons per newton of contact force.
    pub feedback_gain: f64,
    /// Centring spring while the gripper is open (N/m).
    pub centering_stiffness: f64,
    /// Centring damping (N s/m).
    pub centering_damping: f64,
    /// CoM margin inside the support polygon (m).
    pub com_margin: f64,
}

impl From<&FfpSettings> for bound::Settings {
    fn from(s: &FfpSettings) -> bound::Settings {
        bound::Settings {
            stiffness: s.stiffness,
            scaling: s.scaling,
            device_to_world: s.device_to_world,
            shrink: s.shrink,
            wall_margin: s.wall_margin,
            wall_stiffness: s.wall_stiffness,
            wall_damping: s.wall_damping,
            force_limit: s.force_limit,
            dead_band: s.dead_band,
            feedback_gain: s.feedback_gain,
            centering_stiffness: s.centering_stiffness,
            centering_damping: s.centering_damping,
            com_margin: s.com_margin,
        }
    }
}

/// Fill `*out` with the default settings.
///
/// # Safety
/// `out` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_settings_default(out: *mut FfpSettings) -> FfpStatus {
    // SAFETY: checked for NULL.
    let Some(out) = (unsafe { out.as_mut() }) else {
        return fail(
            FfpStatus::NullPointer,
            "ffp_settings_default: NULL argument",
        );
    };
    let d = bound::Settings::default();
    *out = FfpSettings {
        stiffness: d.stiffness,
        scaling: d.scaling,
        device_to_world: d.device_to_world,
        shrink: d.shrink,
        wall_margin: d.wall_margin,
        wall_stiffness: d.wall_stiffness,
        wall_damping: d.wall_damping,
        force_limit: d.force_limit,
        dead_band: d.dead_band,
        feedback_gain: d.feedback_gain,
        centering_stiffness: d.centering_stiffness,
        centering_damping: d.centering_damping,
        com_margin: d.com_margin,
    };
    FfpStatus::Ok
}

/// A haptic bound (opaque).
pub struct FfpBound {
    bound: bound::Bound,
    /// Scratch for `ffp_bound_update_polytope`.
    poly: bound::ForcePolytope,
}

/// Create a bound with `settings` (NULL: the defaults); free it with
/// `ffp_bound_free`.
///
/// # Safety
/// `settings` valid or NULL; `out` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_bound_new(
    settings: *const FfpSettings,
    out: *mut *mut FfpBound,
) -> FfpStatus {
    guard(|| {
        if out.is_null() {
            return fail(FfpStatus::NullPointer, "ffp_bound_new: NULL out");
        }
        // SAFETY: valid or NULL.
        let s = unsafe { settings.as_ref() }
            .map(bound::Settings::from)
            .unwrap_or_default();
        let b = Box::new(FfpBound {
            bound: bound::Bound::new(s),
            poly: bound::ForcePolytope::default(),
        });
        // SAFETY: checked non-NULL.
        unsafe { *out = Box::into_raw(b) };
        FfpStatus::Ok
    })
}

/// Free a bound (NULL is ignored).
///
/// # Safety
/// `b` from `ffp_bound_new`, not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_bound_free(b: *mut FfpBound) {
    if !b.is_null() {
        // SAFETY: from Box::into_raw in ffp_bound_new.
        drop(unsafe { Box::from_raw(b) });
    }
}

/// Run one cycle with a polytope the caller computed (an online solve)
/// instead of a table: `n` facets `normals[3k..3k+3] . f <= offsets[k]` (N,
/// world). `input.key` is ignored (may be NULL).
///
/// # Safety
/// `b` from `ffp_bound_new`; `normals` points to `3 n` doubles, `offsets`
/// to `n`; `input` and `output` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_bound_update_polytope(
    b: *mut FfpBound,
    normals: *const f64,
    offsets: *const f64,
    n: usize,
    input: *const FfpBoundInput,
    output: *mut FfpBoundOutput,
) -> FfpStatus {
    guard(|| {
        if n > bound::MAX_ROWS {
            return fail_fmt(
                FfpStatus::TooManyRows,
                format_args!("n = {n}: the bound holds at most {} rows", bound::MAX_ROWS),
            );
        }
        // SAFETY: pointers checked for NULL; sizes are the caller's contract.
        let (Some(bd), Some(normals), Some(offsets), Some(i), Some(o)) = (
            unsafe { b.as_mut() },
            unsafe { slice(normals, 3 * n) },
            unsafe { slice(offsets, n) },
            unsafe { input.as_ref() },
            unsafe { output.as_mut() },
        ) else {
            return fail(
                FfpStatus::NullPointer,
                "ffp_bound_update_polytope: NULL argument",
            );
        };
        *o = FfpBoundOutput::default();
        // The scratch polytope lives in the bound (no allocation per call).
        let poly = &mut bd.poly;
        poly.clear();
        for (nk, &bk) in normals.chunks_exact(3).zip(offsets) {
            if let Err(s) = poly.push([nk[0], nk[1], nk[2]], bk) {
                return from_bound(s);
            }
        }
        let inp = rust_input(i, bound::Source::Polytope(poly));
        let mut out = bound::Output::default();
        let s = bd.bound.update(&inp, &mut out);
        *o = to_c(&out);
        from_bound(s)
    })
}

/// The Rust input of a C input, with the bound's source chosen by the call.
fn rust_input<'a>(i: &FfpBoundInput, source: bound::Source<'a>) -> bound::Input<'a> {
    bound::Input {
        position: i.position,
        velocity: i.velocity,
        gripper: i.gripper != 0,
        source,
        foot_error: i.foot_error,
        com: i.com,
        com_map: i.com_map,
        feet: i.feet,
        n_feet: i.n_feet,
    }
}

fn to_c(out: &bound::Output) -> FfpBoundOutput {
    FfpBoundOutput {
        device_force: out.device_force,
        foot_offset: out.foot_offset,
        active_facets: out.active_facets,
        active_count: out.active_count,
        active_com_edges: out.active_com_edges,
        near: c_int::from(out.near),
        outside: c_int::from(out.outside),
        extrapolated: c_int::from(out.extrapolated),
        origin_outside: c_int::from(out.origin_outside),
        force_margin: out.force_margin,
    }
}

/// One cycle's inputs (see the Rust `ffp_lookup::bound::Input`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct FfpBoundInput {
    /// Joystick position from its centre (m, device frame).
    pub position: [f64; 3],
    /// Joystick velocity (m/s, device frame).
    pub velocity: [f64; 3],
    /// Non-zero while the gripper is pressed (contact-force feedback on).
    pub gripper: c_int,
    /// The measured key, `key_len` values in the table's axis order.
    pub key: *const f64,
    /// Number of key values.
    pub key_len: usize,
    /// Non-zero: conservative simplex interpolation; zero: nearest cell.
    pub interpolate: c_int,
    /// Measured foot position error (m, world); contact force K e.
    pub foot_error: [f64; 3],
    /// CoM ground point at zero foot offset (m, world x, y).
    pub com: [f64; 2],
    /// CoM ground-point displacement (m, world x, y) per foot offset (m,
    /// world), from the whole-body controller; zero: the joystick does not
    /// move the CoM.
    pub com_map: [[f64; 3]; 2],
    /// Stance feet ground points (m, world x, y); the first `n_feet` count.
    pub feet: [[f64; 2]; 8],
    /// Number of stance feet (fewer than 3: no CoM bound).
    pub n_feet: usize,
}

/// One cycle's outputs.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FfpBoundOutput {
    /// Force to render (N, device frame).
    pub device_force: [f64; 3],
    /// Foot offset to command (m, world).
    pub foot_offset: [f64; 3],
    /// Active force rows (bit k for row k < 64).
    pub active_facets: u64,
    /// Number of active force rows.
    pub active_count: usize,
    /// Active support-polygon edges (bit per edge).
    pub active_com_edges: u64,
    /// 1 within a wall margin of a bound.
    pub near: c_int,
    /// 1 outside the force or CoM bound.
    pub outside: c_int,
    /// 1 when the key was clamped to the grid.
    pub extrapolated: c_int,
    /// 1 when f = 0 itself is outside the shrunk FFP.
    pub origin_outside: c_int,
    /// Force margin (N) of the commanded force to the shrunk FFP.
    pub force_margin: f64,
}

const _: () = assert!(
    MAX_FEET == 8,
    "FfpBoundInput.feet is sized for MAX_FEET = 8"
);

/// Run one cycle of the bound against the table `t`: inputs in `*input`,
/// outputs written to `*output` (zero force and offset on failure).
/// Allocation-free.
///
/// # Safety
/// `b` from `ffp_bound_new`, `t` from `ffp_table_open`, `input` valid with
/// `key` pointing to `key_len` doubles, `output` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_bound_update(
    b: *mut FfpBound,
    t: *const FfpTable,
    input: *const FfpBoundInput,
    output: *mut FfpBoundOutput,
) -> FfpStatus {
    guard(|| {
        // SAFETY: pointers checked for NULL; validity is the caller's contract.
        let (Some(b), Some(t), Some(i), Some(o)) = (
            unsafe { b.as_mut() },
            unsafe { t.as_ref() },
            unsafe { input.as_ref() },
            unsafe { output.as_mut() },
        ) else {
            return fail(FfpStatus::NullPointer, "ffp_bound_update: NULL argument");
        };
        if let Err(e) = key_len_ok(i.key_len) {
            return e;
        }
        // SAFETY: the caller's contract on key/key_len.
        let Some(key) = (unsafe { slice(i.key, i.key_len) }) else {
            return fail(FfpStatus::NullPointer, "ffp_bound_update: NULL key");
        };
        let inp = rust_input(
            i,
            bound::Source::Table {
                table: &t.table,
                key,
                interpolate: i.interpolate != 0,
            },
        );
        let mut out = bound::Output::default();
        let s = b.bound.update(&inp, &mut out);
        *o = to_c(&out);
        from_bound(s)
    })
}

//! C API of the real-time FFP solver, for C and C++ controllers that feed
//! the haptic bound from an online solve instead of a table: open a case
//! (robot model and a configuration to start from), set the joint angles
//! and base pose each cycle, solve into caller-owned arrays, pass those to
//! `ffp_bound_update_polytope`. The header `include/ffp_solver.h` is
//! generated from this file by cbindgen (a test keeps it up to date).
//!
//! The library also carries the look-up and bound API of `ffp-lookup-capi`
//! (`ffp_table_*`, `ffp_bound_*`, header `lookup/capi/include/ffp_lookup.h`):
//! a controller links this one archive for both.
//!
//! Conventions, as in the look-up API: every function returns an
//! [`FfpSolverStatus`] (0 is success); on failure
//! [`ffp_solver_last_error`] gives a message for the calling thread.
//! Solvers are opaque and owned by the caller between [`ffp_solver_open`]
//! and [`ffp_solver_free`]. The setters and [`ffp_solver_solve`] allocate
//! nothing (after the solver's construction; the rare solves that redo a
//! projection by vertex enumeration or merge facets are the exception the
//! Rust solver names) and never unwind into C. One solver per thread.

use std::ffi::{CStr, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

use ffp::Case;
use ffp::solver::realtime::{Capacity, EmptyReason, Output, Solver, Status};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

/// The look-up and bound API, linked into this library.
pub use ffp_lookup_c;

/// Result of every call.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FfpSolverStatus {
    /// Success: a full-dimensional FFP.
    Ok = 0,
    /// A required pointer was NULL.
    NullPointer = 1,
    /// The case file could not be read.
    Io = 2,
    /// The case file is not a valid case (the message names the field).
    InvalidCase = 3,
    /// A NaN or infinite value, or a wrong count.
    BadInput = 4,
    /// No feasible force (the robot cannot stand on its stance feet, or a
    /// free leg cannot hold itself).
    Empty = 5,
    /// A flat FFP (two stance feet, a pinched torque box): no facets are
    /// written.
    Degenerate = 6,
    /// The FFP has more facets than the caller's arrays hold
    /// (`info.n_facets` says how many), or more than the solver's capacity.
    Overflow = 7,
    /// The solver refused the configuration (its checks failed).
    Failed = 8,
    /// A Rust panic was caught (a bug; please report it).
    Panic = 9,
}

/// What a solve found besides the facets.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FfpSolveInfo {
    /// Facets of the FFP (written to the arrays when they fit).
    pub n_facets: usize,
    /// Vertices of the FFP.
    pub n_vertices: usize,
    /// 1 when the solve was a warm start from the previous one.
    pub warm: c_int,
    /// 1 when the projection failed its checks and was redone by vertex
    /// enumeration (allocates, takes milliseconds).
    pub fallback: c_int,
    /// Total mass of the robot (kg).
    pub mass: f64,
}

/// `status`, with `msg` as this thread's last error (the look-up API's
/// buffer: a failing call allocates nothing).
fn fail(status: FfpSolverStatus, msg: std::fmt::Arguments<'_>) -> FfpSolverStatus {
    ffp_lookup_c::record_error(msg);
    status
}

fn guard(f: impl FnOnce() -> FfpSolverStatus) -> FfpSolverStatus {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|_| {
        fail(
            FfpSolverStatus::Panic,
            format_args!("internal error (panic) in ffp_solver"),
        )
    })
}

/// The message of the last failed call on this thread ("" if none), the
/// same as `ffp_last_error`'s (one buffer serves both APIs); valid until
/// the next call on this thread.
#[unsafe(no_mangle)]
pub extern "C" fn ffp_solver_last_error() -> *const c_char {
    ffp_lookup_c::ffp_last_error()
}

/// A real-time solver with its robot and the configuration it solves
/// (opaque).
pub struct FfpSolver {
    solver: Solver,
    case: Case,
    out: Output,
}

/// Open a case file (JSON, `docs/case-format.md`): the robot model and the
/// configuration the solver starts from (stance and manipulating legs,
/// friction, torque limits, joint angles, base pose). On success `*out`
/// owns the solver (free it with [`ffp_solver_free`]).
///
/// # Safety
/// `case_path` must be a NUL-terminated string and `out` a valid pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_solver_open(
    case_path: *const c_char,
    out: *mut *mut FfpSolver,
) -> FfpSolverStatus {
    guard(|| {
        if case_path.is_null() || out.is_null() {
            return fail(
                FfpSolverStatus::NullPointer,
                format_args!("ffp_solver_open: NULL argument"),
            );
        }
        // SAFETY: the caller passes a NUL-terminated string.
        let Ok(p) = unsafe { CStr::from_ptr(case_path) }.to_str() else {
            return fail(
                FfpSolverStatus::BadInput,
                format_args!("ffp_solver_open: path is not UTF-8"),
            );
        };
        let path = std::path::Path::new(p);
        if let Err(e) = std::fs::metadata(path) {
            return fail(FfpSolverStatus::Io, format_args!("{p}: cannot read: {e}"));
        }
        let case = match Case::load(path) {
            Ok(c) => c,
            Err(e) => {
                return fail(FfpSolverStatus::InvalidCase, format_args!("{e:#}"));
            }
        };
        let solver = Solver::new(&case.model, Capacity::default());
        let out_buf = Output::new(solver.capacity());
        let s = Box::new(FfpSolver {
            solver,
            case,
            out: out_buf,
        });
        // SAFETY: `out` is valid (checked non-NULL).
        unsafe { *out = Box::into_raw(s) };
        FfpSolverStatus::Ok
    })
}

/// Free a solver (NULL is ignored).
///
/// # Safety
/// `s` must come from [`ffp_solver_open`] and not be used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_solver_free(s: *mut FfpSolver) {
    if !s.is_null() {
        // SAFETY: from Box::into_raw in ffp_solver_open.
        drop(unsafe { Box::from_raw(s) });
    }
}

/// The number of joint angles [`ffp_solver_set_joints`] takes.
///
/// # Safety
/// `s` from [`ffp_solver_open`], `out` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_solver_n_joints(
    s: *const FfpSolver,
    out: *mut usize,
) -> FfpSolverStatus {
    guard(|| {
        // SAFETY: checked for NULL; the caller's contract otherwise.
        let (Some(s), Some(out)) = (unsafe { s.as_ref() }, unsafe { out.as_mut() }) else {
            return fail(
                FfpSolverStatus::NullPointer,
                format_args!("ffp_solver_n_joints: NULL argument"),
            );
        };
        *out = s.case.model.nq();
        FfpSolverStatus::Ok
    })
}

/// The current joint angles (rad, the model's joint order) into `q`, which
/// holds `n` of them (`n` must be [`ffp_solver_n_joints`]).
///
/// # Safety
/// `s` from [`ffp_solver_open`]; `q` points to `n` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_solver_joints(
    s: *const FfpSolver,
    q: *mut f64,
    n: usize,
) -> FfpSolverStatus {
    guard(|| {
        // SAFETY: checked for NULL.
        let (Some(s), false) = (unsafe { s.as_ref() }, q.is_null()) else {
            return fail(
                FfpSolverStatus::NullPointer,
                format_args!("ffp_solver_joints: NULL argument"),
            );
        };
        let have = &s.case.config.q;
        if n != have.len() {
            return fail(
                FfpSolverStatus::BadInput,
                format_args!(
                    "ffp_solver_joints: room for {n} angles, the model has {}",
                    have.len()
                ),
            );
        }
        // SAFETY: non-NULL, `n` doubles by contract.
        unsafe { std::slice::from_raw_parts_mut(q, n) }.copy_from_slice(have);
        FfpSolverStatus::Ok
    })
}

/// Set the joint angles (rad, the model's joint order, `n` of them).
///
/// # Safety
/// `s` from [`ffp_solver_open`]; `q` points to `n` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_solver_set_joints(
    s: *mut FfpSolver,
    q: *const f64,
    n: usize,
) -> FfpSolverStatus {
    guard(|| {
        // SAFETY: checked for NULL; `q` holds `n` doubles by contract.
        let (Some(s), false) = (unsafe { s.as_mut() }, q.is_null()) else {
            return fail(
                FfpSolverStatus::NullPointer,
                format_args!("ffp_solver_set_joints: NULL argument"),
            );
        };
        let want = s.case.config.q.len();
        if n != want {
            return fail(
                FfpSolverStatus::BadInput,
                format_args!("ffp_solver_set_joints: {n} angles, the model has {want} joints"),
            );
        }
        // SAFETY: non-NULL, `n` doubles by contract.
        let q = unsafe { std::slice::from_raw_parts(q, n) };
        if let Some(k) = q.iter().position(|x| !x.is_finite()) {
            return fail(
                FfpSolverStatus::BadInput,
                format_args!("ffp_solver_set_joints: angle {k} is {}", q[k]),
            );
        }
        s.case.config.q.copy_from_slice(q);
        FfpSolverStatus::Ok
    })
}

/// Set the base pose: `position` (m, world) and the orientation as a unit
/// quaternion `(w, x, y, z)` (normalised here; it must not be zero).
///
/// # Safety
/// `s` from [`ffp_solver_open`]; `position` points to 3 doubles,
/// `quaternion_wxyz` to 4.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_solver_set_base(
    s: *mut FfpSolver,
    position: *const f64,
    quaternion_wxyz: *const f64,
) -> FfpSolverStatus {
    guard(|| {
        // SAFETY: checked for NULL; the arrays' lengths are the contract.
        let (Some(s), false, false) = (
            unsafe { s.as_mut() },
            position.is_null(),
            quaternion_wxyz.is_null(),
        ) else {
            return fail(
                FfpSolverStatus::NullPointer,
                format_args!("ffp_solver_set_base: NULL argument"),
            );
        };
        // SAFETY: non-NULL, 3 and 4 doubles by contract.
        let (p, r) = unsafe {
            (
                std::slice::from_raw_parts(position, 3),
                std::slice::from_raw_parts(quaternion_wxyz, 4),
            )
        };
        if p.iter().chain(r).any(|x| !x.is_finite()) {
            return fail(
                FfpSolverStatus::BadInput,
                format_args!(
                    "ffp_solver_set_base: position {p:?} or quaternion {r:?} is not finite"
                ),
            );
        }
        let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm < 1e-9 {
            return fail(
                FfpSolverStatus::BadInput,
                format_args!("ffp_solver_set_base: quaternion {r:?} has no direction"),
            );
        }
        let rotation = UnitQuaternion::from_quaternion(Quaternion::new(r[0], r[1], r[2], r[3]));
        s.case.config.world_from_base =
            Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), rotation);
        FfpSolverStatus::Ok
    })
}

/// Start each solve from the previous one's structure (`on` non-zero) or
/// solve every configuration cold (0, the default). Warm starts give the
/// cold polytope within 1e-9 and pay for small steps between solves
/// (`ffp::solver::Solver::set_warm_start`).
///
/// # Safety
/// `s` from [`ffp_solver_open`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_solver_set_warm_start(
    s: *mut FfpSolver,
    on: c_int,
) -> FfpSolverStatus {
    guard(|| {
        // SAFETY: checked for NULL.
        let Some(s) = (unsafe { s.as_mut() }) else {
            return fail(
                FfpSolverStatus::NullPointer,
                format_args!("ffp_solver_set_warm_start: NULL argument"),
            );
        };
        s.solver.set_warm_start(on != 0);
        FfpSolverStatus::Ok
    })
}

/// Solve the FFP of the current configuration: its facets
/// `normals[3k..3k+3] . f <= offsets[k]` (unit outward normals, N; `f`
/// the force the foot applies, world frame) for `k < info.n_facets`,
/// written when they fit in `capacity` rows; `info` says how many there
/// are and how the solve went. The arrays go to
/// `ffp_bound_update_polytope` as they are.
///
/// # Safety
/// `s` from [`ffp_solver_open`]; `normals` points to `3 capacity` doubles,
/// `offsets` to `capacity`, `info` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ffp_solver_solve(
    s: *mut FfpSolver,
    normals: *mut f64,
    offsets: *mut f64,
    capacity: usize,
    info: *mut FfpSolveInfo,
) -> FfpSolverStatus {
    guard(|| {
        // SAFETY: checked for NULL; the arrays' lengths are the contract.
        let (Some(s), false, false, Some(info)) = (
            unsafe { s.as_mut() },
            normals.is_null(),
            offsets.is_null(),
            unsafe { info.as_mut() },
        ) else {
            return fail(
                FfpSolverStatus::NullPointer,
                format_args!("ffp_solver_solve: NULL argument"),
            );
        };
        *info = FfpSolveInfo::default();
        let status = s.solver.solve(&s.case.config, &mut s.out);
        let p = &s.out.polytope;
        info.n_facets = p.n_facets();
        info.n_vertices = p.n_vertices();
        info.warm = c_int::from(s.out.warm);
        info.fallback = c_int::from(s.out.fallback);
        info.mass = s.out.mass;
        match status {
            Status::Ok => {}
            Status::Empty => {
                // Named without allocating: the leg that cannot hold
                // itself, or the certificate's rows.
                return match (s.out.empty_reason, s.solver.empty_certificate_words()) {
                    (Some(EmptyReason::FreeLegCannotHold(l)), _) => fail(
                        FfpSolverStatus::Empty,
                        format_args!(
                            "the FFP is empty: leg {} neither stands nor manipulates and cannot hold its own weight within its torque limits",
                            s.case.model.legs().get(l).map_or("?", |l| l.name.as_str())
                        ),
                    ),
                    (_, Some(words)) => fail(
                        FfpSolverStatus::Empty,
                        format_args!("the FFP is empty: {words}"),
                    ),
                    _ => fail(
                        FfpSolverStatus::Empty,
                        format_args!("the FFP is empty: {}", ffp::solver::NO_BALANCE),
                    ),
                };
            }
            Status::Degenerate => {
                return fail(
                    FfpSolverStatus::Degenerate,
                    format_args!(
                        "the FFP is flat (dimension {}): no facets written",
                        p.aff_dim
                    ),
                );
            }
            Status::Overflow | Status::Failed => {
                let code = if status == Status::Overflow {
                    FfpSolverStatus::Overflow
                } else {
                    FfpSolverStatus::Failed
                };
                return match s.solver.error() {
                    Some(e) => fail(code, format_args!("{e}")),
                    None => fail(code, format_args!("the solver refused the configuration")),
                };
            }
        }
        let n = p.n_facets();
        if n > capacity {
            return fail(
                FfpSolverStatus::Overflow,
                format_args!("{n} facets, the arrays hold {capacity}"),
            );
        }
        // SAFETY: non-NULL; `3 capacity` and `capacity` doubles by contract.
        let (nv, ov) = unsafe {
            (
                std::slice::from_raw_parts_mut(normals, 3 * n),
                std::slice::from_raw_parts_mut(offsets, n),
            )
        };
        for ((dst, o), (a, b)) in nv.chunks_exact_mut(3).zip(ov.iter_mut()).zip(p.h.rows()) {
            dst.copy_from_slice(&a[..3]);
            *o = b;
        }
        FfpSolverStatus::Ok
    })
}

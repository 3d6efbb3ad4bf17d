//! The solver's C API from C: `tests/c/online.c`, compiled with the system
//! C compiler against the static library and the committed headers, runs
//! the online bound (solve, then `ffp_bound_update_polytope`) for 400
//! cycles of a slow joint sway, warm and cold; every line must equal what
//! the Rust API gives, bit for bit. Beside it, the error paths and a
//! counting allocator through the same functions.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};
use std::process::Command;

use ffp::Case;
use ffp::solver::realtime::{Capacity, Output, Solver, Status};
use ffp_c::*;
use ffp_lookup::bound::{self, Bound, ForcePolytope, Input, MAX_FEET, Settings, Source};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    ALLOCATIONS.try_with(|c| c.set(c.get() + 1)).unwrap_or(());
}

// SAFETY: forwards to the system allocator; only counts.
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

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn case_path(name: &str) -> PathBuf {
    root().join("tests/cases").join(format!("{name}.json"))
}

/// The C status code of a Rust solve.
fn code(s: Status) -> i32 {
    match s {
        Status::Ok => 0,
        Status::Empty => 5,
        Status::Degenerate => 6,
        Status::Overflow => 7,
        Status::Failed => 8,
    }
}

/// The look-up C API's code of a bound status.
fn bound_code(s: bound::Status) -> i32 {
    match s {
        bound::Status::Ok => 0,
        bound::Status::BadInput => 4,
        bound::Status::NoPolytope(ffp_lookup::CellStatus::Empty) => 5,
        bound::Status::NoPolytope(_) => 6,
        bound::Status::KeyLength => 7,
        bound::Status::TooManyRows => 8,
    }
}

/// What `online.c` prints, through the Rust API.
fn expected(case: &Case, cycles: usize, warm: bool) -> Vec<String> {
    let mut solver = Solver::new(&case.model, Capacity::default());
    solver.set_warm_start(warm);
    let mut out = Output::new(solver.capacity());
    let mut b = Bound::new(Settings::default());
    let mut poly = ForcePolytope::default();
    let mut c = case.config.clone();
    let q0 = case.config.q.clone();
    let bits = |x: f64| format!("{:016x}", x.to_bits());
    (0..cycles)
        .map(|i| {
            for (k, q) in c.q.iter_mut().enumerate() {
                *q = q0[k] + 0.002 * (0.05 * i as f64 + k as f64).sin();
            }
            let st = solver.solve(&c, &mut out);
            let p = &out.polytope;
            let mut o = bound::Output::default();
            let mut bs = -1;
            if st == Status::Ok {
                poly.clear();
                for (n, off) in p.h.rows() {
                    poly.push([n[0], n[1], n[2]], off).unwrap();
                }
                let inp = Input {
                    position: [0.0, 0.0, -0.01 - 0.0001 * i as f64],
                    velocity: [0.0; 3],
                    gripper: true,
                    source: Source::Polytope(&poly),
                    foot_error: [0.0, 0.0, -0.002 * (i % 50) as f64],
                    com: [0.0; 2],
                    com_map: [[0.0; 3]; 2],
                    feet: [[0.0; 2]; MAX_FEET],
                    n_feet: 0,
                };
                bs = bound_code(b.update(&inp, &mut o));
            }
            let first = p.h.rows().next().map_or(0.0, |(_, off)| off);
            format!(
                "{} {} {} {} {bs} {} {} {} {}",
                code(st),
                p.n_facets(),
                p.n_vertices(),
                i32::from(out.warm),
                bits(if p.n_facets() > 0 { first } else { 0.0 }),
                bits(o.device_force[2]),
                bits(o.foot_offset[2]),
                bits(o.force_margin)
            )
        })
        .collect()
}

/// The static library cargo built with this test (in `deps/` beside the
/// test executable; `cargo build` also copies it one folder up).
fn static_lib() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    [deps, deps.parent().unwrap()]
        .iter()
        .map(|d| d.join("libffp_c.a"))
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("libffp_c.a not built near {}", deps.display()))
}

#[test]
fn c_program_gives_the_rust_answers_warm_and_cold() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let exe = dir.path().join("online");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let o = Command::new(&cc)
        .args(["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(crate_dir.join("include"))
        .arg("-I")
        .arg(crate_dir.join("../lookup/capi/include"))
        .arg(crate_dir.join("tests/c/online.c"))
        .arg(static_lib())
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&exe)
        .output()
        .expect("run the C compiler");
    assert!(
        o.status.success(),
        "{cc}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let path = case_path("b17_roll_p02_LF");
    let case = Case::load(&path).unwrap();
    let cycles = 400;
    for warm in [0, 1] {
        let o = Command::new(&exe)
            .arg(&path)
            .arg(cycles.to_string())
            .arg(warm.to_string())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "online: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let got = String::from_utf8(o.stdout).unwrap();
        let got: Vec<&str> = got.lines().collect();
        let want = expected(&case, cycles, warm == 1);
        assert_eq!(got.len(), cycles);
        let mut hot = 0;
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(g, w, "cycle {i} (warm {warm}) differs");
            assert!(g.starts_with("0 "), "cycle {i}: {g}");
            hot += usize::from(g.split(' ').nth(3) == Some("1"));
        }
        // Cold: no warm solve; warm: most cycles (the sway is slow).
        if warm == 0 {
            assert_eq!(hot, 0);
        } else {
            assert!(hot > cycles * 8 / 10, "{hot} of {cycles} cycles warm");
        }
    }
}

fn open(path: &Path) -> Result<*mut FfpSolver, (FfpSolverStatus, String)> {
    let p = CString::new(path.to_str().unwrap()).unwrap();
    let mut s = std::ptr::null_mut();
    // SAFETY: a NUL-terminated path and a valid out pointer.
    match unsafe { ffp_solver_open(p.as_ptr(), &mut s) } {
        FfpSolverStatus::Ok => Ok(s),
        st => Err((st, last_error())),
    }
}

fn last_error() -> String {
    // SAFETY: the function returns this thread's NUL-terminated buffer.
    unsafe { CStr::from_ptr(ffp_solver_last_error()) }
        .to_string_lossy()
        .into_owned()
}

#[test]
fn errors_are_codes_with_messages() {
    let dir = tempfile::tempdir().unwrap();
    let (st, msg) = open(&dir.path().join("missing.json")).unwrap_err();
    assert_eq!(st, FfpSolverStatus::Io);
    assert!(msg.contains("missing.json"), "{msg}");
    std::fs::write(dir.path().join("bad.json"), "{\"robot\": 3}").unwrap();
    let (st, msg) = open(&dir.path().join("bad.json")).unwrap_err();
    assert_eq!(st, FfpSolverStatus::InvalidCase);
    assert!(msg.contains("bad.json"), "{msg}");
    // SAFETY: NULL arguments are checked.
    let st = unsafe { ffp_solver_open(std::ptr::null(), std::ptr::null_mut()) };
    assert_eq!(st, FfpSolverStatus::NullPointer);

    let s = open(&case_path("b17_roll_p02_LF")).unwrap();
    let mut nq = 0;
    // SAFETY: `s` is an open solver; the arrays below are the sizes passed.
    unsafe {
        assert_eq!(ffp_solver_n_joints(s, &mut nq), FfpSolverStatus::Ok);
        assert_eq!(nq, 12);
        let mut q = vec![0.0; nq];
        assert_eq!(
            ffp_solver_joints(s, q.as_mut_ptr(), nq),
            FfpSolverStatus::Ok
        );
        assert_eq!(
            ffp_solver_set_joints(s, q.as_ptr(), nq - 1),
            FfpSolverStatus::BadInput
        );
        assert!(last_error().contains("11 angles"), "{}", last_error());
        let mut nan = q.clone();
        nan[3] = f64::NAN;
        assert_eq!(
            ffp_solver_set_joints(s, nan.as_ptr(), nq),
            FfpSolverStatus::BadInput
        );
        assert!(last_error().contains("angle 3"), "{}", last_error());
        let p = [0.0, 0.0, 0.5];
        assert_eq!(
            ffp_solver_set_base(s, p.as_ptr(), [0.0; 4].as_ptr()),
            FfpSolverStatus::BadInput
        );
        // Too small arrays: the count, and nothing written past them.
        let (mut n, mut o) = ([7.0; 6], [7.0; 2]);
        let mut info = FfpSolveInfo::default();
        let st = ffp_solver_solve(s, n.as_mut_ptr(), o.as_mut_ptr(), 2, &mut info);
        assert_eq!(st, FfpSolverStatus::Overflow);
        assert_eq!(info.n_facets, 38);
        assert!(n.iter().chain(&o).all(|&x| x == 7.0));
        // The base pose of the case again: the same 38 facets.
        let (mut n, mut o) = ([0.0; 3 * 64], [0.0; 64]);
        let case = Case::load(&case_path("b17_roll_p02_LF")).unwrap();
        let t = case.config.world_from_base.translation.vector;
        let qr = case.config.world_from_base.rotation;
        let wxyz = [qr.w, qr.i, qr.j, qr.k];
        assert_eq!(
            ffp_solver_set_base(s, [t.x, t.y, t.z].as_ptr(), wxyz.as_ptr()),
            FfpSolverStatus::Ok
        );
        let st = ffp_solver_solve(s, n.as_mut_ptr(), o.as_mut_ptr(), 64, &mut info);
        assert_eq!(st, FfpSolverStatus::Ok);
        assert_eq!(info.n_facets, 38);
        // The pose is the case's: the same first facet as the Rust solve.
        let mut rs = Solver::new(&case.model, Capacity::default());
        let mut ro = Output::new(rs.capacity());
        assert_eq!(rs.solve(&case.config, &mut ro), Status::Ok);
        let (n0, o0) = ro.polytope.h.rows().next().unwrap();
        assert_eq!((&n[..3], o[0]), (n0, o0));
        // A pose given as an unnormalised quaternion is normalised.
        let twice = wxyz.map(|x| 2.0 * x);
        assert_eq!(
            ffp_solver_set_base(s, [t.x, t.y, t.z].as_ptr(), twice.as_ptr()),
            FfpSolverStatus::Ok
        );
        let st = ffp_solver_solve(s, n.as_mut_ptr(), o.as_mut_ptr(), 64, &mut info);
        assert_eq!(st, FfpSolverStatus::Ok);
        assert!((o[0] - o0).abs() < 1e-9 * o0.abs());
        ffp_solver_free(s);
    }
    let weak = open(&case_path("b26_empty_tiny_torque")).unwrap();
    let (mut n, mut o) = ([0.0; 3 * 64], [0.0; 64]);
    let mut info = FfpSolveInfo::default();
    // SAFETY: an open solver and arrays of the sizes passed.
    unsafe {
        let st = ffp_solver_solve(weak, n.as_mut_ptr(), o.as_mut_ptr(), 64, &mut info);
        assert_eq!(st, FfpSolverStatus::Empty);
        // The message names what cannot hold together, without allocating.
        let before = ALLOCATIONS.with(|c| c.get());
        let st = ffp_solver_solve(weak, n.as_mut_ptr(), o.as_mut_ptr(), 64, &mut info);
        assert_eq!(ALLOCATIONS.with(|c| c.get()) - before, 0);
        assert_eq!(st, FfpSolverStatus::Empty);
        let msg = last_error();
        for want in [
            "the FFP is empty: no stance forces balance",
            "heaviest first: ",
            "torque limit",
        ] {
            assert!(msg.contains(want), "{want:?} missing: {msg}");
        }
        ffp_solver_free(weak);
    }
}

/// 10^3 sway cycles through `ffp_solver_set_joints` and `ffp_solver_solve`,
/// warm: no heap allocation after the first solve.
#[test]
fn the_cycle_allocates_nothing() {
    let s = open(&case_path("b01_nominal_LF")).unwrap();
    let (mut n, mut o) = ([0.0; 3 * 256], [0.0; 256]);
    let mut info = FfpSolveInfo::default();
    let mut nq = 0;
    // SAFETY: an open solver and arrays of the sizes passed.
    unsafe {
        ffp_solver_n_joints(s, &mut nq);
        let mut q0 = vec![0.0; nq];
        ffp_solver_joints(s, q0.as_mut_ptr(), nq);
        let mut q = q0.clone();
        ffp_solver_set_warm_start(s, 1);
        ffp_solver_solve(s, n.as_mut_ptr(), o.as_mut_ptr(), 256, &mut info);
        let before = ALLOCATIONS.with(|c| c.get());
        let mut warm = 0;
        for i in 0..1000 {
            for (k, x) in q.iter_mut().enumerate() {
                *x = q0[k] + 0.002 * (0.05 * i as f64 + k as f64).sin();
            }
            ffp_solver_set_joints(s, q.as_ptr(), nq);
            let st = ffp_solver_solve(s, n.as_mut_ptr(), o.as_mut_ptr(), 256, &mut info);
            assert_eq!(st, FfpSolverStatus::Ok);
            assert_eq!(info.fallback, 0);
            warm += info.warm;
        }
        assert_eq!(ALLOCATIONS.with(|c| c.get()) - before, 0);
        // 713 measured: the symmetric stance splits degree-4 vertices.
        assert!(warm > 600, "{warm} of 1000 warm");
        ffp_solver_free(s);
    }
}

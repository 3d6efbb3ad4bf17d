//! A counting global allocator (per thread, so parallel tests do not disturb
//! each other) and the checks that hot paths do not allocate.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use ffp::{Workspace, statics};

use crate::util;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    static LIVE_BYTES: Cell<i64> = const { Cell::new(0) };
}

fn count(bytes: i64) {
    // During thread teardown the counters may be gone; then nothing is counted.
    ALLOCATIONS.try_with(|c| c.set(c.get() + 1)).unwrap_or(());
    LIVE_BYTES
        .try_with(|c| c.set(c.get() + bytes))
        .unwrap_or(());
}

// SAFETY: forwards to the system allocator; only counts.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(layout.size() as i64);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE_BYTES
            .try_with(|c| c.set(c.get() - layout.size() as i64))
            .unwrap_or(());
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(new_size as i64 - layout.size() as i64);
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

/// Bytes this thread has allocated and not freed.
pub fn live_bytes() -> i64 {
    LIVE_BYTES.with(|c| c.get())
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

/// Issue #18: the dynamics (M, h, g) and the Jacobians into preallocated
/// matrices allocate nothing.
#[test]
fn dynamics_evaluation_does_not_allocate() {
    use ffp::dynamics::{self, Dynamics};
    let case = util::case("dynamics/b01_nominal_LF_dyn");
    let (model, cfg) = (&case.model, &case.config);
    let mut ws = Workspace::new(model);
    statics::evaluate(model, &mut ws, cfg);
    let mut dy = Dynamics::new(model);
    let mut j3 = nalgebra::DMatrix::zeros(3, dy.nv);
    let mut j6 = nalgebra::DMatrix::zeros(6, dy.nv);
    let p = ws.contacts[0];
    let body = model.frame(model.legs()[0].foot_frame).body;
    let before = allocations();
    for _ in 0..1000 {
        statics::evaluate(model, &mut ws, cfg);
        dynamics::evaluate(model, &ws, &mut dy, &cfg.v, &cfg.gravity);
        dynamics::point_jacobian(model, &dy, body, &p, &mut j3);
        let _ = dynamics::point_bias_acceleration(&dy, body, &p);
        dynamics::frame_jacobian(model, &ws, &dy, model.legs()[0].foot_frame, &mut j6);
        dynamics::com_jacobian(&ws, &dy, &mut j3);
    }
    assert_eq!(allocations() - before, 0);
}

/// Controller updates allocate nothing: feasible (b17, moving, full
/// estimate, CoM map) and infeasible (b26, through the relaxed QP), after a
/// first update (the pyramids' sines are cached per thread on first use).
#[test]
fn controller_update_does_not_allocate() {
    use ffp_control::{Controller, Estimate, Output, Settings, State, Status};
    for (stem, want) in [
        ("b17_roll_p02_LF", Status::Ok),
        ("b26_empty_tiny_torque", Status::Infeasible),
    ] {
        let case = util::case(stem);
        let settings = Settings {
            estimate: Estimate::Full,
            ..Settings::default()
        };
        let mut c = Controller::new(&case.model, &case.config, settings).unwrap();
        let mut out = Output::new(&c);
        let mut v = vec![0.0; 6 + case.model.nq()];
        let state = State {
            world_from_base: case.config.world_from_base,
            q: &case.config.q,
            v: &v,
        };
        let mut cmd = c.hold_command(&state).unwrap();
        cmd.foot_position.z += 0.01;
        assert_eq!(c.update(&state, &cmd, &mut out), want);
        let before = allocations();
        for i in 0..200 {
            v[6] = 0.001 * f64::from(i);
            let state = State {
                world_from_base: case.config.world_from_base,
                q: &case.config.q,
                v: &v,
            };
            let status = c.update(&state, &cmd, &mut out);
            assert_eq!(status, want, "{stem}");
        }
        assert_eq!(allocations() - before, 0, "{stem}");
        assert!(out.com_map.is_some() || want != Status::Ok);
    }
}

#[test]
fn no_allocation_growth_across_repeated_solves() {
    // 10^5 solves with one workspace: whatever a solve allocates it frees.
    use ffp::solver::{self, Method};
    use ffp::tolerance::Tolerances;
    let case = util::case("b05_nominal_LF_m4");
    let tol = Tolerances::default();
    let mut ws = Workspace::new(&case.model);
    let s = solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol).unwrap();
    drop(s);
    let before = live_bytes();
    let mut facets = 0;
    for _ in 0..100_000 {
        let s = solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol).unwrap();
        facets += s.polytope.n_facets();
    }
    assert_eq!(facets, 8 * 100_000);
    assert_eq!(live_bytes() - before, 0, "live bytes grew across solves");
}

#[test]
fn bound_update_does_not_allocate() {
    // A real table (the 8 reference cases on one axis), simplex
    // interpolation, CoM bound and feedback on: 10^4 updates, no allocation.
    use ffp::solver::Method;
    use ffp::table::{CellData, encode};
    use ffp_lookup::bound::{Bound, Input, MAX_FEET, Output, Source, Status};
    let mut cells = Vec::new();
    for stem in [
        "b01_nominal_LF",
        "b09_shift_LF_raise_fwd",
        "b17_roll_p02_LF",
    ] {
        let (s, _) = util::solve(&util::case(stem), Method::Lifted);
        cells.push(CellData::from_solution(&s));
    }
    let header = util::one_axis_header("foot_x", 1.0, 3);
    let bytes = encode(&header, &cells).unwrap();
    let t = ffp_lookup::Table::from_bytes(&bytes).unwrap();
    let mut b = Bound::default();
    let mut out = Output::default();
    let mut feet = [[0.0; 2]; MAX_FEET];
    feet[0] = [0.3, -0.25];
    feet[1] = [-0.3, 0.25];
    feet[2] = [-0.3, -0.25];
    let keys: Vec<[f64; 1]> = (0..64).map(|i| [i as f64 / 63.0]).collect();
    let before = allocations();
    let mut ok = 0;
    for i in 0..10_000 {
        let x = 0.0005 * (i % 100) as f64;
        let inp = Input {
            position: [x, -x, 0.5 * x],
            velocity: [0.01, 0.0, 0.0],
            gripper: i % 2 == 0,
            source: Source::Table {
                table: &t,
                key: &keys[i % 64],
                interpolate: true,
            },
            foot_error: [0.01, 0.02, -0.03],
            com: [0.0, 0.0],
            com_map: [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0]],
            feet,
            n_feet: 3,
        };
        if b.update(&inp, &mut out) == Status::Ok {
            ok += 1;
        }
    }
    assert_eq!(allocations() - before, 0);
    assert_eq!(ok, 10_000);
    // The bounded blend's query (boxes with bounds written by hand: the
    // allocation count, not the calibration, is under test).
    let bounds = vec![(6u8, 20u8); 3];
    let bytes = ffp::table::encode_with_bounds(&header, &cells, &bounds, &[]).unwrap();
    let t = ffp_lookup::Table::from_bytes(&bytes).unwrap();
    let before = allocations();
    let mut sum = 0.0;
    for i in 0..10_000 {
        let f = [0.01 * (i % 97) as f64, -5.0, -40.0];
        sum += t.margin_bounded(&keys[i % 64], &f).unwrap().value;
    }
    assert_eq!(allocations() - before, 0);
    assert!(sum.is_finite());
}

/// Issue #21 (in progress): heap allocations per default solve once the
/// thread's buffers are warm. The goal is 0 (a solver object writing into
/// caller-owned buffers); this pins the count reached so far so that it
/// can only go down: 99 on b17 before the flat vertex-facet incidence, 49
/// with it, 6 with the projection's buffers kept (the returned polytope's
/// five vectors and the problem's stance list).
#[test]
fn default_solve_allocations_only_go_down() {
    let case = util::case("b17_roll_p02_LF");
    let tol = ffp::tolerance::Tolerances::default();
    let mut ws = Workspace::new(&case.model);
    let solve = |ws: &mut Workspace| {
        ffp::solver::solve(
            &case.model,
            ws,
            &case.config,
            ffp::solver::Method::Lifted,
            &tol,
        )
        .expect("b17 solves")
    };
    let first = solve(&mut ws);
    let before = allocations();
    let again = solve(&mut ws);
    let per_solve = allocations() - before;
    assert_eq!(again.polytope, first.polytope);
    assert!(
        per_solve <= 49,
        "{per_solve} allocations per solve (was 49)"
    );
    eprintln!("{per_solve} allocations per solve");
}

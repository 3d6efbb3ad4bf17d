//! Issue #21: the real-time solver object. It gives the polytope the
//! free-function solve gives (same code path) and, after construction,
//! allocates nothing.

use ffp::solver::realtime::{Capacity, EmptyReason, Output, Solver, Status};
use ffp::solver::{self, Method, SolveStatus};
use ffp::tolerance::Tolerances;
use ffp::{Case, Workspace};

use crate::alloc::allocations;
use crate::ffp_random::random_config;
use crate::util::{self, Rng};

/// The same status and facet and vertex counts.
fn same_counts(a: &ffp::polytope::Polytope, b: &ffp::polytope::Polytope) -> Result<(), String> {
    if a.status() != b.status() || a.n_facets() != b.n_facets() || a.n_vertices() != b.n_vertices()
    {
        return Err(format!(
            "{:?} {} facets {} vertices vs {:?} {} {}",
            a.status(),
            a.n_facets(),
            a.n_vertices(),
            b.status(),
            b.n_facets(),
            b.n_vertices()
        ));
    }
    Ok(())
}

/// Facet planes and vertices equal within `eps` (relative to max(1, |x|)),
/// in the same order.
fn same_polytope(
    a: &ffp::polytope::Polytope,
    b: &ffp::polytope::Polytope,
    eps: f64,
) -> Result<(), String> {
    same_counts(a, b)?;
    let close = |x: f64, y: f64| (x - y).abs() <= eps * x.abs().max(1.0);
    for ((na, oa), (nb, ob)) in a.h.rows().zip(b.h.rows()) {
        if !na.iter().zip(nb).all(|(x, y)| close(*x, *y)) || !close(oa, ob) {
            return Err(format!("facet {na:?} {oa} vs {nb:?} {ob}"));
        }
    }
    for (x, y) in a.v.points().zip(b.v.points()) {
        if !x.iter().zip(y).all(|(p, q)| close(*p, *q)) {
            return Err(format!("vertex {x:?} vs {y:?}"));
        }
    }
    Ok(())
}

fn status_of(s: SolveStatus) -> Status {
    match s {
        SolveStatus::Ok => Status::Ok,
        SolveStatus::Empty => Status::Empty,
        SolveStatus::Degenerate => Status::Degenerate,
    }
}

#[test]
fn the_solver_gives_the_free_solve_s_polytope_on_every_reference_case() {
    let tol = Tolerances::default();
    for path in util::case_paths() {
        let case = Case::load(&path).unwrap();
        let mut ws = Workspace::new(&case.model);
        let want = solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol).unwrap();
        let mut s = Solver::new(&case.model, Capacity::default());
        s.set_warm_start(false);
        let mut out = Output::new(s.capacity());
        let status = s.solve(&case.config, &mut out);
        assert_eq!(status, status_of(want.status), "{}", path.display());
        same_polytope(&out.polytope, &want.polytope, 1e-9)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(out.fallback, want.fallback.is_some());
        assert!((out.mass - want.mass).abs() < 1e-12);
        if status == Status::Empty {
            assert!(out.empty_reason.is_some());
        }
        // Solving again into the same output gives the same polytope.
        let again = out.polytope.clone();
        s.solve(&case.config, &mut out);
        same_polytope(&out.polytope, &again, 0.0).unwrap();
    }
}

/// 10^5 random configurations of ANYmal B and C (any leg manipulating,
/// tilted bases, mu and pyramid faces varied): not one heap allocation in
/// `Solver::solve` after construction, merges of near-coplanar facets
/// included (the sequence has one, of a 117-vertex FFP), but in the rare
/// solves whose projection failed its checks and was redone by vertex
/// enumeration (counted apart), and every 100th answer checked against
/// the free solve (1000 configurations, 1e-9).
#[test]
fn no_allocation_in_1e5_random_solves_and_the_same_polytopes() {
    let tol = Tolerances::default();
    let bases = [util::case("b01_nominal_LF"), util::case("c01_nominal_LF")];
    let mut solvers: Vec<(Solver, Output)> = bases
        .iter()
        .map(|b| {
            let mut s = Solver::new(&b.model, Capacity::default());
            // Cold solves, compared in order with the free solve (the
            // warm start has its own tests below).
            s.set_warm_start(false);
            let out = Output::new(s.capacity());
            (s, out)
        })
        .collect();
    let mut cases = bases.clone();
    let mut ws: Vec<Workspace> = bases.iter().map(|b| Workspace::new(&b.model)).collect();
    let mut rng = Rng::new(21);
    let (mut allocated, mut counts, mut compared) = (0u64, [0usize; 5], 0);
    let (mut fallbacks, mut merges) = (0usize, 0usize);
    for n in 0..100_000usize {
        let r = n % 2;
        random_config(&mut cases[r], &mut rng);
        let (s, out) = &mut solvers[r];
        let before = allocations();
        let status = s.solve(&cases[r].config, out);
        allocated += allocations() - before;
        counts[status as usize] += 1;
        fallbacks += usize::from(out.fallback);
        merges += usize::from(out.merged);
        if out.fallback {
            // The projection's checks failed and the vertex enumeration
            // redid it (checked, allocating; a controller turns it off):
            // counted apart. Merges of near-coplanar facets count.
            allocated -= allocations() - before;
        }
        if n % 100 == 0 {
            let want = solver::solve(
                &cases[r].model,
                &mut ws[r],
                &cases[r].config,
                Method::Lifted,
                &tol,
            )
            .unwrap_or_else(|e| panic!("config {n}: {e}"));
            assert_eq!(status, status_of(want.status), "config {n}");
            same_polytope(&out.polytope, &want.polytope, 1e-9)
                .unwrap_or_else(|e| panic!("config {n}: {e}"));
            compared += 1;
        }
    }
    eprintln!(
        "statuses (ok, empty, degenerate, overflow, failed): {counts:?}, {fallbacks} fallbacks, {merges} merges"
    );
    assert_eq!(
        allocated, 0,
        "allocations in 10^5 solves; statuses {counts:?}"
    );
    assert_eq!(compared, 1000);
    assert_eq!(counts[Status::Failed as usize], 0, "{counts:?}");
    assert_eq!(counts[Status::Overflow as usize], 0, "{counts:?}");
    assert!(counts[Status::Ok as usize] > 50_000, "{counts:?}");
    assert!(merges >= 1, "the sequence exercises a merge");
    // Rare: a planar grouping the checks reject (issue #21's note).
    assert!(
        fallbacks + merges <= 100,
        "{fallbacks} fallbacks, {merges} merges"
    );
}

#[test]
fn overflow_and_misfit_are_statuses_not_panics() {
    let case = util::case("b17_roll_p02_LF");
    // Room for fewer facets than the FFP has.
    let cap = Capacity {
        vertices: 8,
        facets: 8,
        lp_rows: 64,
    };
    let mut s = Solver::new(&case.model, cap);
    let mut out = Output::new(s.capacity());
    assert_eq!(s.solve(&case.config, &mut out), Status::Overflow);
    assert!(
        s.error().unwrap().to_string().contains("capacity"),
        "{:?}",
        s.error()
    );
    // Too many LP rows for the capacity.
    let mut big = case.config.clone();
    big.pyramid_faces = 64;
    let mut s = Solver::new(&case.model, Capacity::default());
    let mut out = Output::new(s.capacity());
    assert_eq!(s.solve(&big, &mut out), Status::Overflow);
    // A configuration for another model.
    let mut short = case.config.clone();
    short.q.pop();
    assert_eq!(s.solve(&short, &mut out), Status::Failed);
    assert!(
        s.error().unwrap().to_string().contains("config.q"),
        "{:?}",
        s.error()
    );
    // And the solver still works afterwards.
    assert_eq!(s.solve(&case.config, &mut out), Status::Ok);
    assert!(s.error().is_none());
    // An empty FFP says why.
    let weak = util::case("b26_empty_tiny_torque");
    let mut s = Solver::new(&weak.model, Capacity::default());
    let st = s.solve(&weak.config, &mut out);
    assert_eq!(st, Status::Empty);
    assert!(matches!(
        out.empty_reason,
        Some(EmptyReason::NoBalance | EmptyReason::FreeLegCannotHold(_))
    ));
}

/// A configuration whose FFP has a thin facet (B #504620 of 10^6 random,
/// exported with `ffp bench --random --only --case`; refused until the
/// checks measured such a facet's face): its check's working memory is the
/// solver's too, so a cold solve of it allocates nothing either.
#[test]
fn a_thin_facet_solve_does_not_allocate() {
    let case = Case::load(&util::root().join("tests/configs/thin_facet.json")).unwrap();
    let mut s = Solver::new(&case.model, Capacity::default());
    s.set_exact_fallback(false);
    s.set_warm_start(false);
    let mut out = Output::new(s.capacity());
    assert_eq!(s.solve(&case.config, &mut out), Status::Ok);
    assert!(
        !out.merged,
        "the merge's path allocates; this input must not merge"
    );
    let before = allocations();
    assert_eq!(s.solve(&case.config, &mut out), Status::Ok);
    assert_eq!(allocations() - before, 0);
}

/// An empty FFP's certificate comes out of the real-time solver without an
/// allocation, and names what the free solve names.
#[test]
fn an_empty_solve_keeps_its_certificate_without_allocating() {
    let case = Case::load(&util::root().join("tests/configs/empty_no_balance.json")).unwrap();
    let mut s = Solver::new(&case.model, Capacity::default());
    let mut out = Output::new(s.capacity());
    assert_eq!(s.solve(&case.config, &mut out), Status::Empty);
    let before = allocations();
    assert_eq!(s.solve(&case.config, &mut out), Status::Empty);
    let (keys, violation) = s.empty_certificate_keys();
    assert!(!keys.is_empty() && violation > 0.0);
    assert_eq!(allocations() - before, 0);
    let cert = s.empty_certificate().unwrap();
    let mut ws = ffp::Workspace::new(&case.model);
    let free = ffp::solver::solve(
        &case.model,
        &mut ws,
        &case.config,
        ffp::solver::Method::Lifted,
        &Tolerances::default(),
    )
    .unwrap();
    assert_eq!(free.certificate.as_ref(), Some(&cert));
    // A solvable configuration next leaves no certificate behind.
    let ok = util::case("b01_nominal_LF");
    let mut s = Solver::new(&ok.model, Capacity::default());
    assert_eq!(s.solve(&case.config, &mut out), Status::Empty);
    assert_eq!(s.solve(&ok.config, &mut out), Status::Ok);
    assert!(s.empty_certificate().is_none());
}

/// Tolerances the checks cannot vouch for are refused by name at every
/// entry (the real-time solver, the free solve, the engine's conversions),
/// never used: with `feasibility = 0` the vertex enumeration called the
/// ANYmal FFP empty.
#[test]
fn tolerances_out_of_range_are_refused_by_name() {
    let case = util::case("b01_nominal_LF");
    let zero = Tolerances {
        feasibility: 0.0,
        ..Tolerances::default()
    };
    let mut s = Solver::with_tolerances(&case.model, Capacity::default(), zero);
    let mut out = Output::new(s.capacity());
    assert_eq!(s.solve(&case.config, &mut out), Status::Failed);
    let why = s.error().unwrap().to_string();
    assert!(why.contains("invalid tolerances: feasibility = 0"), "{why}");
    let nan = Tolerances {
        rank: f64::NAN,
        ..Tolerances::default()
    };
    let mut ws = Workspace::new(&case.model);
    for m in [Method::Lifted, Method::LiftedDd, Method::PerLeg] {
        let e = solver::solve(&case.model, &mut ws, &case.config, m, &nan).unwrap_err();
        assert!(e.to_string().contains("rank = NaN"), "{m:?}: {e}");
    }
    let mut h = ffp::polytope::HRep::new(1);
    h.push(&[1.0], 1.0);
    h.push(&[-1.0], 1.0);
    let e = ffp::polytope::convert::h_to_v(&h, &zero).unwrap_err();
    assert!(
        matches!(e, ffp::polytope::PolytopeError::InvalidTolerance(_)),
        "{e}"
    );
    // The defaults solve.
    let mut s = Solver::new(&case.model, Capacity::default());
    assert_eq!(s.solve(&case.config, &mut out), Status::Ok);
    // The loosest sign threshold allowed (the feasibility slack) gives the
    // defaults' polytopes by the LP routes and by the per-leg route: the
    // LPs' slack stays a hundredth of the checks' (`Tolerances::lp_slack`;
    // the LPs used `zero` itself, and 1e-2 made b01 12 facets of its 24).
    let e = solver::solve(
        &case.model,
        &mut ws,
        &case.config,
        Method::Lifted,
        &Tolerances {
            zero: 1e-2,
            ..Tolerances::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("exceeds feasibility"), "{e}");
    for name in ["b01_nominal_LF", "b17_roll_p02_LF", "c01_nominal_LF"] {
        let case = util::case(name);
        let sloppy = Tolerances {
            zero: 1e-7,
            ..Tolerances::default()
        };
        let mut ws = Workspace::new(&case.model);
        let want = solver::solve(
            &case.model,
            &mut ws,
            &case.config,
            Method::Lifted,
            &Tolerances::default(),
        )
        .unwrap();
        for m in [Method::Lifted, Method::PerLeg] {
            let got = solver::solve(&case.model, &mut ws, &case.config, m, &sloppy).unwrap();
            assert_eq!(
                got.polytope.n_facets(),
                want.polytope.n_facets(),
                "{name} {m:?}"
            );
            solver::agree(&got, &want).unwrap_or_else(|why| panic!("{name} {m:?}: {why}"));
        }
    }
}

/// The last configuration known to fail the projection's checks (C #287713
/// of 10^6 of `ffp bench --random`, exported with `--case`; refused with
/// the fallback off until a thin facet's face was measured, BENCHMARKS.md,
/// session 25): the projection solves it alone now, with or without the
/// exact fallback, and the same polytope as vertex enumeration. (The
/// fallback itself is tested on an injected failure, `solver::tests`.)
#[test]
fn the_last_failing_projection_solves_without_the_fallback() {
    let case = Case::load(&util::root().join("tests/configs/random_fallback.json")).unwrap();
    let mut s = Solver::new(&case.model, Capacity::default());
    let mut out = Output::new(s.capacity());
    assert_eq!(s.solve(&case.config, &mut out), Status::Ok);
    assert!(!out.fallback && s.fallback_reason().is_none());
    let n = out.polytope.n_facets();
    assert!(n > 0);
    s.set_exact_fallback(false);
    assert_eq!(s.solve(&case.config, &mut out), Status::Ok);
    assert_eq!(out.polytope.n_facets(), n);
    let mut ws = Workspace::new(&case.model);
    let tol = Tolerances::default();
    let dd = solver::solve(&case.model, &mut ws, &case.config, Method::LiftedDd, &tol).unwrap();
    let lifted = solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol).unwrap();
    solver::agree(&lifted, &dd).unwrap();
}

/// Facet planes and vertices equal within `eps` (relative to max(1, |x|))
/// as sets: each of `a`'s has one of `b`'s that close, and the counts agree.
fn same_polytope_unordered(
    a: &ffp::polytope::Polytope,
    b: &ffp::polytope::Polytope,
    eps: f64,
) -> Result<(), String> {
    same_counts(a, b)?;
    let close = |x: f64, y: f64| (x - y).abs() <= eps * x.abs().max(1.0);
    let mut used = vec![false; b.n_facets()];
    for (na, oa) in a.h.rows() {
        let m = b.h.rows().enumerate().position(|(j, (nb, ob))| {
            !used[j] && na.iter().zip(nb).all(|(x, y)| close(*x, *y)) && close(oa, ob)
        });
        match m {
            Some(j) => used[j] = true,
            None => return Err(format!("facet {na:?} {oa} has no match")),
        }
    }
    let mut used = vec![false; b.n_vertices()];
    for x in a.v.points() {
        let m =
            b.v.points()
                .enumerate()
                .position(|(j, y)| !used[j] && x.iter().zip(y).all(|(p, q)| close(*p, *q)));
        match m {
            Some(j) => used[j] = true,
            None => return Err(format!("vertex {x:?} has no match")),
        }
    }
    Ok(())
}

/// One step of a walk: the base moves 1 mm and turns 0.01 rad (random
/// directions and axis), every joint by up to 0.01 rad within its limits.
fn walk_step(case: &mut Case, rng: &mut Rng) {
    use nalgebra::{Translation3, Unit, UnitQuaternion, Vector3};
    let unit = |rng: &mut Rng| {
        let v = Vector3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        );
        Unit::new_normalize(v + Vector3::new(1e-9, 0.0, 0.0))
    };
    let c = &mut case.config;
    let t = unit(rng).into_inner() * 1e-3;
    let r = UnitQuaternion::from_axis_angle(&unit(rng), 0.01);
    let pose = c.world_from_base;
    c.world_from_base.translation = Translation3::from(pose.translation.vector + t);
    c.world_from_base.rotation = r * pose.rotation;
    for (k, q) in c.q.iter_mut().enumerate() {
        let [lo, hi] = case.model.joints()[k].position_limits;
        *q = (*q + rng.range(-0.01, 0.01)).clamp(lo, hi);
    }
}

/// Whether the report's merge finds nothing to merge in `p`.
fn nothing_merges(p: &ffp::polytope::Polytope) -> bool {
    ffp::polytope::clean::merged(
        p,
        &ffp::tolerance::Tolerances::default(),
        &mut Default::default(),
    )
    .is_none()
}

/// Issue #21, part 2: along walks of small steps (1 mm, 0.01 rad) from the
/// reference cases of both robots, the warm-started solver gives the cold
/// solve's polytope (facets and vertices within 1e-9 as sets), takes the
/// warm path on most steps, and allocates nothing.
#[test]
fn warm_starts_give_the_cold_polytope_along_small_step_walks() {
    let mut rng = Rng::new(2112);
    let (mut steps, mut warm, mut allocated) = (0usize, 0usize, 0u64);
    let mut misses = std::collections::BTreeMap::new();
    let (mut same_shape, mut last_shape) = (0usize, (0, 0));
    for name in [
        "b01_nominal_LF",
        "b17_roll_p02_LF",
        "c01_nominal_LF",
        "b05_nominal_LF_m4",
        "b09_shift_LF_raise_fwd",
        "b29_near_singular_LF",
    ] {
        let mut case = util::case(name);
        let mut hot = Solver::new(&case.model, Capacity::default());
        hot.set_warm_start(true);
        let mut cold = Solver::new(&case.model, Capacity::default());
        let (mut a, mut b) = (Output::new(hot.capacity()), Output::new(cold.capacity()));
        for n in 0..300 {
            let before = allocations();
            let sa = hot.solve(&case.config, &mut a);
            if !a.merged && !a.fallback {
                allocated += allocations() - before;
            }
            let sb = cold.solve(&case.config, &mut b);
            assert_eq!(sa, sb, "{name} step {n}");
            same_polytope_unordered(&a.polytope, &b.polytope, 1e-9)
                .unwrap_or_else(|e| panic!("{name} step {n} (warm {}): {e}", a.warm));
            // A warm solve may skip the merge's search when its facet pass
            // showed nothing merges: nothing does.
            assert!(!a.warm || nothing_merges(&a.polytope), "{name} step {n}");
            assert!(!b.warm);
            steps += 1;
            let shape = (b.polytope.n_facets(), b.polytope.n_vertices());
            same_shape += usize::from(shape == last_shape);
            last_shape = shape;
            warm += usize::from(a.warm);
            if let Some(m) = hot.warm_miss() {
                *misses.entry(format!("{m:?}")).or_insert(0usize) += 1;
            }
            walk_step(&mut case, &mut rng);
        }
    }
    eprintln!(
        "{warm} of {steps} steps warm; cold because: {misses:?}; {same_shape} with the last step's facet and vertex counts"
    );
    assert_eq!(allocated, 0);
    // About half the steps change the FFP's facet or vertex count (a
    // warm start cannot keep those); most of the others are warm.
    assert!(
        warm * 10 >= same_shape * 7,
        "{warm} of {steps} steps warm, {same_shape} kept the counts"
    );
    assert!(warm * 10 >= steps * 3, "{warm} of {steps} steps warm");
}

/// A warm start never outlives a change of legs or a refusal: after a
/// solve with another manipulating leg, or an empty FFP, the next solve is
/// cold, and repeating a configuration is warm with the same polytope.
#[test]
fn warm_starts_follow_the_legs_and_the_status() {
    let case = util::case("b01_nominal_LF");
    let mut s = Solver::new(&case.model, Capacity::default());
    let mut out = Output::new(s.capacity());
    // Off by default.
    assert_eq!(s.solve(&case.config, &mut out), Status::Ok);
    assert_eq!(s.solve(&case.config, &mut out), Status::Ok);
    assert!(!out.warm);
    s.set_warm_start(true);
    assert_eq!(s.solve(&case.config, &mut out), Status::Ok);
    assert!(!out.warm);
    let first = out.polytope.clone();
    assert_eq!(s.solve(&case.config, &mut out), Status::Ok);
    assert!(out.warm);
    same_polytope(&out.polytope, &first, 1e-9).unwrap();
    // Another manipulating leg: cold.
    let mut other = case.config.clone();
    other.manip_leg = 3;
    other.stance_legs = vec![0, 1, 2];
    assert_eq!(s.solve(&other, &mut out), Status::Ok);
    assert!(!out.warm);
    // An FFP made empty (tiny torque limits), then the first again: cold.
    let mut weak = case.config.clone();
    weak.torque_limits
        .iter_mut()
        .for_each(|l| *l = [-0.01, 0.01]);
    assert_eq!(s.solve(&weak, &mut out), Status::Empty);
    assert_eq!(s.solve(&case.config, &mut out), Status::Ok);
    assert!(!out.warm);
    same_polytope(&out.polytope, &first, 0.0).unwrap();
}

/// The warm start on inputs it was not tuned on: 1000 random configurations
/// (any leg manipulating, tilted bases, mu and pyramid faces varied) of
/// ANYmal B, ANYmal C and the synthetic Unitree-style quadruped, each
/// followed by 10 walk steps; every warm answer is the cold one (1e-9, as
/// sets), and every warm refusal fell back to it.
#[test]
fn warm_starts_agree_with_cold_from_random_configurations() {
    let mut rng = Rng::new(1313);
    let bases = [
        util::case("b01_nominal_LF"),
        util::case("c01_nominal_LF"),
        Case::load(&util::root().join("tests/robots/quad_nominal_RL.json")).unwrap(),
    ];
    let (mut steps, mut warm) = (0usize, 0usize);
    for n in 0..1000 {
        let mut case = bases[n % 3].clone();
        random_config(&mut case, &mut rng);
        let mut hot = Solver::new(&case.model, Capacity::default());
        hot.set_warm_start(true);
        let mut cold = Solver::new(&case.model, Capacity::default());
        let (mut a, mut b) = (Output::new(hot.capacity()), Output::new(cold.capacity()));
        for k in 0..11 {
            let sa = hot.solve(&case.config, &mut a);
            let sb = cold.solve(&case.config, &mut b);
            assert_eq!(sa, sb, "config {n} step {k}");
            if sa == Status::Ok {
                same_polytope_unordered(&a.polytope, &b.polytope, 1e-9)
                    .unwrap_or_else(|e| panic!("config {n} step {k} (warm {}): {e}", a.warm));
                assert!(
                    !a.warm || nothing_merges(&a.polytope),
                    "config {n} step {k}"
                );
            }
            steps += 1;
            warm += usize::from(a.warm);
            walk_step(&mut case, &mut rng);
        }
    }
    eprintln!("{warm} of {steps} steps warm");
    // Warm starts happen (the first solve of each walk is cold; 3960 of
    // 11000 measured).
    assert!(warm * 5 > steps, "{warm} of {steps}");
}

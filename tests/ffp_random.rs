//! The methods agree with each other on random configurations (issue #4):
//! joint angles around the nominal stance within the URDF limits, base roll
//! and pitch within 0.4 rad, mu in [0.3, 1], m in {4, 6, 8}, any leg
//! manipulating, both robots. Agreement: same status, facet and vertex
//! counts, support values within 1e-6 relative on 64 directions.

use ffp::solver::problem::ForceRows;
use ffp::solver::{self, Method, SolveStatus};
use ffp::tolerance::Tolerances;
use ffp::{Case, Workspace};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use crate::util::{self, Rng};

/// A random configuration derived from a reference case.
pub fn random_config(case: &mut Case, rng: &mut Rng) {
    let model = &case.model;
    let c = &mut case.config;
    for (k, q) in c.q.iter_mut().enumerate() {
        let [lo, hi] = model.joints()[k].position_limits;
        *q = (*q + rng.range(-0.6, 0.6)).clamp(lo, hi);
    }
    let t = c.world_from_base.translation.vector;
    c.world_from_base = Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_euler_angles(
            rng.range(-0.4, 0.4),
            rng.range(-0.4, 0.4),
            rng.range(-3.1, 3.1),
        ),
    );
    let nl = model.legs().len();
    c.manip_leg = (rng.range(0.0, nl as f64) as usize).min(nl - 1);
    c.stance_legs = (0..nl).filter(|&l| l != c.manip_leg).collect();
    let mu = rng.range(0.3, 1.0);
    c.mu = vec![mu; nl];
    c.pyramid_faces = [4, 6, 8][(rng.range(0.0, 3.0) as usize).min(2)];
}

#[test]
fn lifted_and_per_leg_agree_on_1000_random_configurations() {
    let mut rng = Rng::new(2026);
    let tol = Tolerances::default();
    let bases = [util::case("b01_nominal_LF"), util::case("c01_nominal_LF")];
    let mut statuses = [0usize; 3];
    let mut failures = Vec::new();
    let mut fallbacks = Vec::new();
    for n in 0..1000 {
        let mut case = bases[n % 2].clone();
        random_config(&mut case, &mut rng);
        let mut ws = Workspace::new(&case.model);
        let a = match solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol) {
            Ok(a) => a,
            Err(e) => {
                failures.push(format!("config {n} ({}): lifted failed: {e}", case.name));
                continue;
            }
        };
        let b = match solver::solve(&case.model, &mut ws, &case.config, Method::PerLeg, &tol) {
            Ok(b) => b,
            Err(e) => {
                failures.push(format!("config {n} ({}): per-leg failed: {e}", case.name));
                continue;
            }
        };
        if let Some(why) = &a.fallback {
            fallbacks.push(format!("config {n} ({}): {why}", case.name));
        }
        statuses[match a.status {
            SolveStatus::Ok => 0,
            SolveStatus::Empty => 1,
            SolveStatus::Degenerate => 2,
        }] += 1;
        if let Err(why) = solver::agree(&a, &b) {
            failures.push(format!("config {n} ({}): {why}", case.name));
        }
        // Every configuration through the third method too (issue #16).
        match solver::solve(&case.model, &mut ws, &case.config, Method::LiftedDd, &tol) {
            Ok(c) => {
                if let Err(why) = solver::agree(&a, &c) {
                    failures.push(format!(
                        "config {n} ({}) lifted vs lifted-dd: {why}",
                        case.name
                    ));
                }
            }
            Err(e) => failures.push(format!("config {n} ({}): lifted-dd failed: {e}", case.name)),
        }
    }
    assert!(
        failures.is_empty(),
        "{} disagreements (statuses ok/empty/flat {statuses:?}):\n{}",
        failures.len(),
        failures.join("\n")
    );
    // The sample must exercise more than one kind of outcome.
    assert!(statuses[0] > 100, "{statuses:?}");
    // The projection succeeds by itself: its checks sent none of these to
    // vertex enumeration (7 went there before its start test was mended).
    assert!(
        fallbacks.is_empty(),
        "{} fallbacks:\n{}",
        fallbacks.len(),
        fallbacks.join("\n")
    );
}

/// Configuration `n` of the lift tests: a random configuration of one of
/// `bases`, mu from 0 to 10 and 3-8 pyramid faces; its mu and problem.
fn varied_problem(bases: &[Case; 2], rng: &mut Rng, n: usize) -> (f64, solver::Problem) {
    let mut case = bases[n % 2].clone();
    random_config(&mut case, rng);
    let mu = [0.0, 0.01, 0.5, 10.0][n % 4];
    case.config.mu = vec![mu; case.model.legs().len()];
    case.config.pyramid_faces = [3, 4, 6, 8][(n / 4) % 4];
    let mut ws = Workspace::new(&case.model);
    ffp::statics::evaluate(&case.model, &mut ws, &case.config);
    (mu, solver::Problem::new(&case.model, &ws, &case.config))
}

/// The projection's lift drops rows the others imply (unilateral rows,
/// torque rows whose halfspace holds the pyramid): on random
/// configurations, with mu from 0 (nothing dropped but torque rows) to 10
/// and 3-8 pyramid faces, the pruned and the full lift have the same
/// vertices (12-D double description), and rows are dropped.
#[test]
fn pruned_lift_has_the_full_lifts_vertices() {
    let mut rng = Rng::new(77);
    let tol = Tolerances::default();
    let bases = [util::case("b01_nominal_LF"), util::case("c01_nominal_LF")];
    let mut dropped = 0;
    for n in 0..120 {
        let (mu, problem) = varied_problem(&bases, &mut rng, n);
        let (full, pruned) = (problem.lifted_hrep(), problem.lifted_hrep_pruned());
        assert!(pruned.len() <= full.len());
        dropped += full.len() - pruned.len();
        // Every kept row is a row of the full lift.
        for (a, b) in pruned.rows() {
            assert!(
                full.rows().any(|(c, d)| c == a && d == b),
                "config {n}: foreign row"
            );
        }
        let vf = ffp::polytope::convert::h_to_v(&full, &tol).unwrap();
        let vp = ffp::polytope::convert::h_to_v(&pruned, &tol).unwrap();
        assert_eq!(vf.aff_dim, vp.aff_dim, "config {n} (mu {mu})");
        assert_eq!(vf.n_vertices(), vp.n_vertices(), "config {n} (mu {mu})");
        let scale = vf.scale();
        for x in vp.v.points() {
            let near =
                vf.v.points()
                    .map(|y| {
                        x.iter()
                            .zip(y)
                            .map(|(a, b)| (a - b).abs())
                            .fold(0.0, f64::max)
                    })
                    .fold(f64::INFINITY, f64::min);
            assert!(
                near <= 1e-7 * scale,
                "config {n}: vertex {x:?} {near:e} from the full lift's"
            );
        }
    }
    // Three unilateral rows per configuration with mu > 0, and more.
    assert!(dropped > 3 * 90, "{dropped} rows dropped");
}

#[test]
fn force_coordinates_give_the_lifts_vertices() {
    // The closed-form elimination (z = (f, t), t the internal forces) must
    // describe the same polytope as the general one: an affine bijection
    // maps the vertices of one onto the other, so their forces f agree.
    let mut rng = Rng::new(78);
    let tol = Tolerances::default();
    let bases = [util::case("b01_nominal_LF"), util::case("c01_nominal_LF")];
    let mut used = 0;
    for n in 0..120 {
        let (mu, problem) = varied_problem(&bases, &mut rng, n);
        let (mut normals, mut offsets) = (Vec::new(), Vec::new());
        let mut fmap = [0.0; 18];
        let nonempty = match problem.force_coordinate_rows(
            &mut normals,
            &mut offsets,
            &mut fmap,
            tol.feasibility,
        ) {
            ForceRows::NotServed => continue,
            ForceRows::Empty { .. } => false,
            ForceRows::Written => true,
        };
        used += 1;
        let lift = ffp::polytope::convert::h_to_v(&problem.lifted_hrep_pruned(), &tol).unwrap();
        if !nonempty {
            assert!(lift.is_empty(), "config {n}: a constant row said empty");
            continue;
        }
        let mut h = ffp::polytope::HRep::new(6);
        for (a, b) in normals.chunks_exact(6).zip(&offsets) {
            h.push(a, *b);
        }
        let z = ffp::polytope::convert::h_to_v(&h, &tol).unwrap();
        assert_eq!(z.aff_dim, lift.aff_dim, "config {n} (mu {mu})");
        assert_eq!(z.n_vertices(), lift.n_vertices(), "config {n} (mu {mu})");
        let scale = lift.scale();
        for x in z.v.points() {
            let f: Vec<f64> = fmap
                .chunks_exact(6)
                .map(|r| r.iter().zip(x).map(|(a, b)| a * b).sum())
                .collect();
            let near = lift
                .v
                .points()
                .map(|y| (0..3).map(|i| (f[i] - y[i]).abs()).fold(0.0, f64::max))
                .fold(f64::INFINITY, f64::min);
            assert!(
                near <= 1e-7 * scale,
                "config {n}: f = {f:?} of a vertex {near:e} from the lift's"
            );
        }
    }
    assert!(used >= 100, "{used} configurations with three stance feet");
}

/// How many of `rows` are not friction faces (torque limits and the rest).
fn non_friction(rows: &[ffp::solver::certificate::Conflict]) -> usize {
    use ffp::solver::certificate::Constraint;
    rows.iter()
        .filter(|c| !matches!(c.constraint, Constraint::FrictionFace { .. }))
        .count()
}

#[test]
fn empty_ffps_name_constraints_that_cannot_hold_together() {
    // Each empty FFP of the default method carries the phase-1 certificate,
    // named by leg and constraint; those rows alone, with the balance
    // equalities, must make an empty set in exact arithmetic (a wrongly
    // named row leaves a set that is not empty, or unbounded).
    let mut rng = Rng::new(1224);
    let tol = Tolerances::default();
    let bases = [util::case("b01_nominal_LF"), util::case("c01_nominal_LF")];
    let (mut empties, mut torque_rows, mut two_legs) = (0, 0, 0);
    for n in 0..800 {
        let mut case = bases[n % 2].clone();
        random_config(&mut case, &mut rng);
        // Every fourth on two stance legs: the general elimination's path.
        if n % 4 == 3 {
            case.config.stance_legs.remove(n / 4 % 3);
        }
        let mut ws = Workspace::new(&case.model);
        let s = solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol).unwrap();
        if s.status != SolveStatus::Empty {
            assert!(s.certificate.is_none(), "config {n}");
            continue;
        }
        empties += 1;
        two_legs += usize::from(case.config.stance_legs.len() == 2);
        let cert = s.certificate.as_ref().expect("an empty FFP's certificate");
        assert!(
            cert.violation > 0.0 && !cert.rows.is_empty(),
            "config {n}: {cert:?}"
        );
        let total: f64 = cert.rows.iter().map(|c| c.weight).sum();
        assert!(
            (total - 1.0).abs() < 1e-9,
            "config {n}: weights sum to {total}"
        );
        torque_rows += non_friction(&cert.rows);
        let reason = s.reason.as_deref().unwrap();
        for c in &cert.rows {
            let leg = &case.model.legs()[c.leg].name;
            assert!(reason.contains(leg.as_str()), "config {n}: {reason}");
        }
        let problem = solver::Problem::new(&case.model, &ws, &case.config);
        let mut sub = cert.subsystem(&problem).expect("rows of the problem");
        // A few rows need not span the lift (the free directions make the
        // enumeration's cone a non-pointed one): boxed at 10^6 N, far
        // beyond any force of the robot.
        let d = sub.dim();
        for j in 0..d {
            for sign in [1.0, -1.0] {
                let mut a = vec![0.0; d];
                a[j] = sign;
                sub.push(&a, 1e6);
            }
        }
        // An independent LP (Clarabel's interior point) on every one, exact
        // enumeration on the first few (0.5 s each in a debug build).
        let lp = ffp::solver::verify::lp_support(&sub, &vec![0.0; d]);
        assert_eq!(
            lp,
            Some(ffp::solver::verify::LpAnswer::Infeasible),
            "config {n}: Clarabel on the certificate's rows: {reason}"
        );
        if empties <= 8 {
            let exact = ffp::polytope::enumerate::h_to_v_exact(&sub, &tol)
                .unwrap_or_else(|e| panic!("config {n}: the certificate's rows: {e}; {reason}"));
            assert!(
                exact.is_empty(),
                "config {n}: the certificate's rows are feasible: {reason}"
            );
        }
    }
    assert!(
        empties >= 30 && two_legs >= 5,
        "{empties} empty FFPs, {two_legs} on two legs"
    );
    eprintln!(
        "{empties} empty FFPs ({two_legs} on two stance legs), {torque_rows} non-friction rows in their certificates"
    );
}

/// b01, b17 and c01, then `n` random configurations of them (seed
/// `seed`), a quarter on two stance legs.
fn reference_and_random_cases(seed: u64, n: usize) -> Vec<ffp::Case> {
    let mut rng = Rng::new(seed);
    let mut cases = vec![
        util::case("b01_nominal_LF"),
        util::case("b17_roll_p02_LF"),
        util::case("c01_nominal_LF"),
    ];
    for n in 0..n {
        let mut case = cases[n % 3].clone();
        random_config(&mut case, &mut rng);
        if n % 4 == 3 {
            case.config.stance_legs.remove(n / 4 % 3);
        }
        cases.push(case);
    }
    cases
}

#[test]
fn each_facet_names_the_limits_that_cap_it() {
    // For every facet of the reference cases and of random configurations
    // (a quarter on two stance legs): the support LP along its normal gives
    // its offset, and its binding rows alone (with the balance equalities)
    // cap the force there too, by Clarabel: those are the limits.
    let tol = Tolerances::default();
    let cases = reference_and_random_cases(77, 40);
    let (mut facets, mut torque) = (0, 0);
    for (n, case) in cases.iter().enumerate() {
        let mut ws = Workspace::new(&case.model);
        let s = solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol).unwrap();
        if s.status != SolveStatus::Ok {
            continue;
        }
        let problem = solver::Problem::new(&case.model, &ws, &case.config);
        for (a, b) in s.polytope.h.rows() {
            let a = [a[0], a[1], a[2]];
            let l = ffp::solver::limits::limits_along(&problem, &a, &tol)
                .unwrap_or_else(|e| panic!("case {n}: {e}"));
            assert!(
                (l.support - b).abs() <= 1e-6 * b.abs().max(1.0),
                "case {n}: {} vs {b}",
                l.support
            );
            assert!(!l.rows.is_empty(), "case {n}");
            let total: f64 = l.rows.iter().map(|c| c.weight).sum();
            assert!((total - 1.0).abs() < 1e-9, "case {n}");
            let sub = ffp::solver::certificate::subsystem(&l.rows, &problem).unwrap();
            let mut c = vec![0.0; sub.dim()];
            c[..3].copy_from_slice(&a);
            match ffp::solver::verify::lp_support(&sub, &c) {
                Some(ffp::solver::verify::LpAnswer::Optimal(v)) => assert!(
                    (v - b).abs() <= 1e-5 * b.abs().max(1.0),
                    "case {n}: the binding rows alone give {v}, the facet {b}: {}",
                    l.describe(&case.model)
                ),
                other => panic!("case {n}: Clarabel on the binding rows: {other:?}"),
            }
            facets += 1;
            torque += non_friction(&l.rows);
        }
    }
    assert!(
        facets > 500 && torque > 0,
        "{facets} facets, {torque} torque rows"
    );
    eprintln!("{facets} facets, {torque} non-friction binding rows");
}

#[test]
fn each_facets_effects_are_what_the_balancing_forces_do() {
    // The physical reading of a facet's limits, checked on the whole lift
    // by Clarabel with the manipulating force fixed at the facet's centre
    // (a point of its relative interior): a foot said to unload carries
    // nothing under any balancing forces there (complementary slackness
    // pins every optimum to the rows of positive weight); a foot said to
    // slip carries load under some of them (else it would unload).
    let tol = Tolerances::default();
    let cases = reference_and_random_cases(78, 24);
    let (mut slips, mut unloads, mut torques) = (0, 0, 0);
    let (mut most_unloaded, mut least_slipping) = (f64::NEG_INFINITY, f64::INFINITY);
    for (n, case) in cases.iter().enumerate() {
        let mut ws = Workspace::new(&case.model);
        let s = solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol).unwrap();
        if s.status != SolveStatus::Ok || s.polytope.aff_dim < 3 {
            continue;
        }
        let problem = solver::Problem::new(&case.model, &ws, &case.config);
        for (k, (a, _)) in s.polytope.h.rows().enumerate() {
            let a = [a[0], a[1], a[2]];
            let l = ffp::solver::limits::limits_along(&problem, &a, &tol)
                .unwrap_or_else(|e| panic!("case {n}: {e}"));
            assert!(!l.effects.is_empty(), "case {n} facet {k}");
            let on = s.polytope.facet_vertices(k);
            let mut fc = [0.0; 3];
            for &v in &on {
                for (c, x) in fc.iter_mut().zip(s.polytope.v.point(v)) {
                    *c += x / on.len() as f64;
                }
            }
            let mut lift = problem.lifted_hrep();
            let d = lift.dim();
            for (i, &x) in fc.iter().enumerate() {
                let mut e = vec![0.0; d];
                e[i] = 1.0;
                lift.push_eq(&e, x);
            }
            let normal_force = |leg: usize| {
                let slot = problem.stance.iter().position(|st| st.leg == leg).unwrap();
                let mut c = vec![0.0; d];
                for (i, nc) in problem.stance[slot].normal.iter().enumerate() {
                    c[3 + 3 * slot + i] = *nc;
                }
                match ffp::solver::verify::lp_support(&lift, &c) {
                    Some(ffp::solver::verify::LpAnswer::Optimal(v)) => v,
                    other => panic!("case {n} facet {k}: Clarabel: {other:?}"),
                }
            };
            for e in &l.effects {
                match *e {
                    ffp::solver::limits::Effect::Unloads { leg } => {
                        let most = normal_force(leg);
                        assert!(
                            most <= 1e-3,
                            "case {n} facet {k}: {} said to unload, carries up to {most} N: {}",
                            case.model.legs()[leg].name,
                            l.describe(&case.model)
                        );
                        unloads += 1;
                        most_unloaded = most_unloaded.max(most);
                    }
                    ffp::solver::limits::Effect::Slips { leg } => {
                        let most = normal_force(leg);
                        assert!(
                            most > 1e-3,
                            "case {n} facet {k}: {} said to slip, carries at most {most} N: {}",
                            case.model.legs()[leg].name,
                            l.describe(&case.model)
                        );
                        slips += 1;
                        least_slipping = least_slipping.min(most);
                    }
                    _ => torques += 1,
                }
            }
        }
    }
    assert!(
        slips > 50 && unloads > 10 && torques > 50,
        "{slips} slips, {unloads} unloads, {torques} torque limits"
    );
    eprintln!(
        "{slips} slips, {unloads} unloads, {torques} torque limits; an unloading foot carries at most {most_unloaded:.2e} N, a slipping one at least {least_slipping:.3} N"
    );
}

#[test]
fn an_extra_half_space_that_caps_a_facet_is_named_as_such() {
    // A fragile surface: the foot may press down with at most 20 N. The
    // facet with normal -z is then that bound alone, and its reading says
    // so (not a foot or a joint).
    let tol = Tolerances::default();
    let mut case = util::case("b01_nominal_LF");
    case.config
        .extra_force_halfspaces
        .push(ffp::config::Halfspace {
            normal: nalgebra::Vector3::new(0.0, 0.0, -1.0),
            offset: 20.0,
        });
    let mut ws = Workspace::new(&case.model);
    let s = solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol).unwrap();
    let problem = solver::Problem::new(&case.model, &ws, &case.config);
    let k = (0..s.polytope.n_facets())
        .find(|&k| s.polytope.h.normal(k)[2] < -1.0 + 1e-9)
        .expect("a -z facet");
    assert!((s.polytope.h.offset(k) - 20.0).abs() < 1e-6);
    let l = ffp::solver::limits::limits_along(&problem, &[0.0, 0.0, -1.0], &tol).unwrap();
    assert!((l.support - 20.0).abs() < 1e-6, "{}", l.support);
    assert_eq!(
        l.effects,
        [ffp::solver::limits::Effect::Halfspace { index: 0 }],
        "{}",
        l.describe(&case.model)
    );
    assert_eq!(
        l.effect_words(&case.model),
        "the force would leave extra force half-space 0"
    );
}

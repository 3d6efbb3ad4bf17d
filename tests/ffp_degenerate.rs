//! Degenerate and adversarial configurations (issue #4): every method gives
//! the same answer, with the status the physics implies.

use ffp::solver::{self, Method, Solution, SolveStatus, report};
use ffp::tolerance::Tolerances;
use ffp::{Case, Workspace};
use nalgebra::Vector3;

use crate::util;

/// Solve with every method, check that they agree, return the default's answer.
fn solve_all(case: &Case) -> Solution {
    let tol = Tolerances::default();
    let mut ws = Workspace::new(&case.model);
    let a = solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol).unwrap();
    for m in [Method::PerLeg, Method::LiftedDd] {
        let b = solver::solve(&case.model, &mut ws, &case.config, m, &tol).unwrap();
        solver::agree(&a, &b).unwrap_or_else(|why| panic!("{m:?} disagrees: {why}"));
    }
    a
}

#[test]
fn com_outside_the_support_triangle() {
    // Tilting gravity moves the CoM's projection along gravity out of the
    // stance triangle: standing still needs a force from the manipulating
    // foot, so f = 0 is not feasible, but pushing down on the ground is.
    let mut case = util::case("b01_nominal_LF");
    case.config.gravity = Vector3::new(3.0, 3.0, -9.81);
    let s = solve_all(&case);
    assert_eq!(s.status, SolveStatus::Ok);
    assert!(!report::zero_inside(&s.polytope, s.slack()));
    assert!(report::min_offset(&s.polytope).unwrap().0 < 0.0);
}

#[test]
fn two_stance_legs_give_a_polygon() {
    for (manip, stance) in [(0, vec![1, 3]), (1, vec![0, 2]), (0, vec![1, 2])] {
        let mut case = util::case("b01_nominal_LF");
        case.config.manip_leg = manip;
        case.config.stance_legs = stance;
        let s = solve_all(&case);
        assert_ne!(
            s.status,
            SolveStatus::Ok,
            "two stance feet cannot give a 3-D polytope"
        );
        if s.status == SolveStatus::Degenerate {
            assert_eq!(s.polytope.aff_dim, 2);
            assert_eq!(s.polytope.h.n_eq(), 1);
        }
    }
}

#[test]
fn zero_torque_limit_joint() {
    // A stance knee that can give no torque at all, and a manipulating knee
    // pinched to its gravity torque: both methods handle the flat leg
    // polytopes.
    let mut case = util::case("b01_nominal_LF");
    let knee = case.model.joint_index("RH_KFE").unwrap();
    case.config.torque_limits[knee] = [0.0, 0.0];
    let s = solve_all(&case);
    // The leg still carries forces whose line passes through the knee axis
    // (its force polytope is a polygon), so the FFP keeps its volume, but
    // it can only shrink.
    assert_eq!(s.status, SolveStatus::Ok);
    let nominal = solve_all(&util::case("b01_nominal_LF"));
    for u in report::fibonacci_directions() {
        assert!(s.polytope.support(&u) <= nominal.polytope.support(&u) + 1e-6);
    }
    let mut case = util::case("b01_nominal_LF");
    let knee = case.model.joint_index("LF_KFE").unwrap();
    let mut ws = Workspace::new(&case.model);
    ffp::statics::evaluate(&case.model, &mut ws, &case.config);
    let g = ws.gravity_torques[knee];
    case.config.torque_limits[knee] = [g, g];
    let s = solve_all(&case);
    assert_eq!(s.status, SolveStatus::Degenerate);
    assert_eq!(s.polytope.aff_dim, 2);
}

#[test]
fn tiny_and_huge_friction() {
    let mut case = util::case("b01_nominal_LF");
    case.config.mu.iter_mut().for_each(|m| *m = 0.01);
    let tiny = solve_all(&case);
    case.config.mu.iter_mut().for_each(|m| *m = 10.0);
    let huge = solve_all(&case);
    case.config.mu.iter_mut().for_each(|m| *m = 0.6);
    let nominal = solve_all(&case);
    // More friction never shrinks the polytope.
    for u in report::fibonacci_directions() {
        if !tiny.polytope.is_empty() {
            assert!(tiny.polytope.support(&u) <= nominal.polytope.support(&u) + 1e-6);
        }
        assert!(nominal.polytope.support(&u) <= huge.polytope.support(&u) + 1e-6);
    }
    assert_eq!(huge.status, SolveStatus::Ok);
}

#[test]
fn free_leg_that_cannot_hold_itself_is_empty() {
    let mut case = util::case("b01_nominal_LF");
    // RH neither stands nor manipulates, and its hip cannot hold its weight.
    case.config.stance_legs = vec![1, 2];
    let hfe = case.model.joint_index("RH_HFE").unwrap();
    case.config.torque_limits[hfe] = [-1e-3, 1e-3];
    let s = solve_all(&case);
    assert_eq!(s.status, SolveStatus::Empty);
    assert!(s.reason.unwrap().contains("RH"));
}

/// Issue #16: the cross-check methods refuse pyramids past 16 faces (they
/// took 13 s and over 100 s at 32 on ANYmal B) with a message that names
/// the bound and the method to use; the default method takes them.
#[test]
fn cross_check_methods_refuse_large_pyramids() {
    let mut case = util::case("b01_nominal_LF");
    case.config.pyramid_faces = 32;
    let mut ws = Workspace::new(&case.model);
    let tol = ffp::tolerance::Tolerances::default();
    for m in [Method::LiftedDd, Method::PerLeg] {
        match solver::solve(&case.model, &mut ws, &case.config, m, &tol) {
            Err(ffp::polytope::PolytopeError::TooLarge(why)) => {
                assert!(why.contains("at most 16"), "{why}")
            }
            other => panic!("{m:?}: {:?}", other.map(|s| s.status)),
        }
    }
    let s = solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol).unwrap();
    assert_eq!(s.status, SolveStatus::Ok);
    assert!(s.fallback.is_none());
}

#[test]
fn knees_too_weak_to_stand_are_named() {
    // 2 Nm at every knee: ANYmal B cannot stand on three legs, whatever
    // the manipulating foot does; the certificate names stance knees.
    let mut case = util::case("b01_nominal_LF");
    for leg in ["LF", "RF", "LH", "RH"] {
        let kfe = case.model.joint_index(&format!("{leg}_KFE")).unwrap();
        case.config.torque_limits[kfe] = [-2.0, 2.0];
    }
    let s = solve_all(&case);
    assert_eq!(s.status, SolveStatus::Empty);
    let cert = s.certificate.as_ref().expect("a certificate");
    let knees = cert
        .rows
        .iter()
        .filter(|c| {
            use ffp::solver::certificate::Constraint::*;
            c.stance
                && matches!(
                    c.constraint,
                    TorqueUpper { joint: 2 } | TorqueLower { joint: 2 }
                )
        })
        .count();
    assert!(knees >= 1, "{cert:?}");
    let why = s.reason.as_deref().unwrap();
    assert!(
        why.contains("_KFE") && why.contains("torque limit"),
        "{why}"
    );
}

#[test]
fn a_violated_row_that_no_force_moves_is_its_own_certificate() {
    // The manipulating leg's first joint made blind to the foot force (a
    // zero Jacobian column) with its gravity torque above the limit: the
    // row 0 <= hi - g is violated whatever the forces, before any LP.
    let case = util::case("b01_nominal_LF");
    let mut ws = Workspace::new(&case.model);
    ffp::statics::evaluate(&case.model, &mut ws, &case.config);
    let mut problem = solver::Problem::new(&case.model, &ws, &case.config);
    problem.manip.jac.set_column(0, &Vector3::zeros());
    problem.manip.hi[0] = problem.manip.g[0] - 5.0;
    let tol = Tolerances::default();
    let s = solver::solve_problem(&problem, Method::Lifted, &tol, &case.model).unwrap();
    assert_eq!(s.status, SolveStatus::Empty);
    let cert = s.certificate.as_ref().expect("a certificate");
    assert_eq!(cert.rows.len(), 1, "{cert:?}");
    let row = cert.rows[0];
    assert!(!row.stance && row.leg == problem.manip.leg && row.weight == 1.0);
    assert_eq!(
        row.constraint,
        ffp::solver::certificate::Constraint::TorqueUpper { joint: 0 }
    );
    assert!((cert.violation - 5.0).abs() < 1e-9, "{}", cert.violation);
    assert!(s.reason.unwrap().contains("LF_HAA upper torque limit"));
}

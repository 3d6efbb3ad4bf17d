//! The FFP's boundary in MuJoCo (issue #19, item 3), on 8 Fibonacci
//! directions of the nominal case b01: every push at 0.9 of the FFP's extent
//! holds, every push at 1.1 fails, and each failure is the kind the limit
//! ffp names as binding predicts (friction: a foot slips; a stance foot
//! unloading: it lifts or the robot tips). The 32-direction run is in the
//! issue's note and BENCHMARKS.md (`ffp-sim boundary ... --directions 32`).

use std::path::Path;

use ffp::Case;
use ffp_sim::boundary::{self, Boundary, Outcome, Protocol};
use ffp_sim::{Physics, World};
use nalgebra::Vector3;

/// Push along 8 directions at 0.9 and 1.1 of the FFP's extent: (held at
/// 0.9, failed at 1.1, failures of the predicted kind, of those at a foot
/// the binding limits name, saturations).
fn boundary_runs(file: &str) -> (usize, usize, usize, usize, usize) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let case = Case::load(&root.join(file)).unwrap();
    let b = Boundary::new(&case).unwrap();
    let n = 8;
    let (mut held, mut failed, mut agree, mut at, mut saturated) = (0, 0, 0, 0, 0);
    for u in ffp::solver::report::fibonacci_sphere(n) {
        let ray = b.ray(&u).unwrap();
        let binding = b.binding(&u);
        assert!(
            !binding.is_empty() && !binding.starts_with("unknown"),
            "{u:?}: {binding}"
        );
        for (scale, inside) in [(0.9, true), (1.1, false)] {
            let mut world = World::new(&case, &Physics::default()).unwrap();
            let f = Vector3::from(u) * (scale * ray);
            let res = boundary::push(&mut world, &f, &Protocol::default()).unwrap();
            if inside {
                held += usize::from(res.outcome == Outcome::Held);
            } else if res.outcome != Outcome::Held {
                failed += 1;
                agree += usize::from(boundary::agrees(res.outcome, &binding));
                at += usize::from(boundary::agrees_at(
                    res.outcome,
                    res.foot.as_deref(),
                    &binding,
                ));
                saturated += usize::from(res.outcome == Outcome::Saturated);
            }
            assert!(res.max_slip_mm.is_finite());
        }
    }
    (held, failed, agree, at, saturated)
}

#[test]
fn pushes_inside_the_ffp_hold_and_pushes_outside_fail_as_ffp_predicts() {
    let (held, failed, agree, at, _) = boundary_runs("tests/cases/b01_nominal_LF.json");
    assert_eq!(held, 8, "pushes at 0.9 held: {held}/8");
    assert_eq!(failed, 8, "pushes at 1.1 failed: {failed}/8");
    assert_eq!(agree, 8, "failures of the predicted kind: {agree}/8");
    // And where: the foot that slipped or lifted is mostly one ffp names.
    // Not always: past the facet no forces balance within the named
    // limits, but which foot gives first depends on the controller's
    // distribution (here RH slips on 2 of the 8, where the LP names RF and
    // LH; 30 of 32 with 32 directions, BENCHMARKS.md).
    assert!(at >= 6, "failures at a foot ffp names: {at}/8");
}

/// Where the manipulating leg's torque limits bind (15 Nm per joint,
/// `data/cases/anymal_b_weak_LF.json`), pushes past them fail by
/// saturation: the motor at its limit and the foot giving way.
#[test]
fn past_a_torque_limit_the_foot_gives_way() {
    let (held, failed, agree, _, saturated) = boundary_runs("data/cases/anymal_b_weak_LF.json");
    assert_eq!(held, 8, "pushes at 0.9 held: {held}/8");
    assert_eq!(failed, 8, "pushes at 1.1 failed: {failed}/8");
    assert!(agree >= 7, "failures of the predicted kind: {agree}/8");
    assert!(saturated >= 3, "saturations: {saturated}/8");
}

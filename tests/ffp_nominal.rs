//! Nominal-like stances (issue #16): the CoM's line along gravity passes
//! within 1e-3 m of an edge of the support triangle, where a stance foot is
//! about to unload and the polytopes touch their degenerate limits. Every
//! method gives the lift's polytope or an error, never another polytope.
//!
//! The CoM is put near the edge by tilting gravity (the physics of a
//! tilted ground under the same robot), which needs no inverse kinematics
//! and reaches every edge of every stance triangle.

use ffp::solver::{self, Method, SolveStatus};
use ffp::tolerance::Tolerances;
use ffp::{Case, Workspace};
use nalgebra::Vector3;

use crate::util::{self, Rng};

/// A stance near `case`'s, with gravity tilted so that the CoM's line along
/// it passes within `offset` (m, signed, horizontal) of a support edge;
/// `None`: the case's own joint angles and vertical gravity (the nominal
/// stances, symmetric, where the paper's route once lost its polytope).
fn near_edge(case: &mut Case, rng: &mut Rng, offset: Option<f64>) {
    let model = case.model.clone();
    let c = &mut case.config;
    if offset.is_some() {
        for (k, q) in c.q.iter_mut().enumerate() {
            let [lo, hi] = model.joints()[k].position_limits;
            *q = (*q + rng.range(-0.05, 0.05)).clamp(lo, hi);
        }
    }
    let nl = model.legs().len();
    c.manip_leg = (rng.range(0.0, nl as f64) as usize).min(nl - 1);
    c.stance_legs = (0..nl).filter(|&l| l != c.manip_leg).collect();
    let mu = rng.range(0.2, 1.5);
    c.mu = vec![mu; nl];
    c.pyramid_faces = [3, 4, 6, 8][(rng.range(0.0, 4.0) as usize).min(3)];
    c.gravity = Vector3::new(0.0, 0.0, -9.81);
    let Some(offset) = offset else {
        return;
    };
    let mut ws = Workspace::new(&model);
    ffp::statics::evaluate(&model, &mut ws, c);
    let problem = solver::Problem::new(&model, &ws, c);
    let feet: Vec<Vector3<f64>> = problem.stance.iter().map(|s| s.p).collect();
    let e = (rng.range(0.0, 3.0) as usize).min(2);
    let (a, b) = (feet[e], feet[(e + 1) % 3]);
    let along = b - a;
    let side = Vector3::new(-along.y, along.x, 0.0).normalize();
    let target = a + along * rng.range(0.2, 0.8) + side * offset;
    c.gravity = (target - problem.com).normalize() * 9.81;
}

#[test]
fn every_method_is_right_or_refuses_on_1000_nominal_like_stances() {
    let mut rng = Rng::new(16);
    let tol = Tolerances::default();
    let bases = [
        util::case("b01_nominal_LF"),
        util::case("c01_nominal_LF"),
        Case::load(&util::root().join("tests/robots/quad_nominal_RL.json")).expect("quad case"),
    ];
    let mut wrong = Vec::new();
    let mut refused = [0usize; 3];
    let mut statuses = [0usize; 3];
    for n in 0..1000 {
        let mut case = bases[n % 3].clone();
        let offset = [
            None,
            Some(0.0),
            Some(1e-3),
            Some(-1e-6),
            Some(rng.range(-1e-3, 1e-3)),
        ][n % 5];
        near_edge(&mut case, &mut rng, offset);
        let mut ws = Workspace::new(&case.model);
        let mut run = |m: Method| solver::solve(&case.model, &mut ws, &case.config, m, &tol);
        let (a, b, c) = (
            run(Method::Lifted),
            run(Method::LiftedDd),
            run(Method::PerLeg),
        );
        if let Ok(Some(why)) = a.as_ref().map(|s| &s.fallback) {
            wrong.push(format!(
                "config {n} ({}): the projection fell back: {why}",
                case.name
            ));
        }
        let reference = match (&a, &b) {
            (Ok(a), Ok(b)) => {
                if let Err(why) = solver::agree(a, b) {
                    wrong.push(format!(
                        "config {n} ({}): lifted vs lifted-dd: {why}",
                        case.name
                    ));
                    continue;
                }
                a
            }
            (Ok(a), Err(_)) => a,
            (Err(_), Ok(b)) => b,
            (Err(e), Err(_)) => {
                wrong.push(format!(
                    "config {n} ({}): both lifted routes refuse: {e}",
                    case.name
                ));
                continue;
            }
        };
        statuses[reference.status as usize] += 1;
        for (k, r) in [&a, &b, &c].into_iter().enumerate() {
            match r {
                Ok(s) => {
                    if let Err(why) = solver::agree(reference, s) {
                        wrong.push(format!("config {n} ({}): method {k}: {why}", case.name));
                    }
                }
                Err(_) => refused[k] += 1,
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "{} wrong:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
    // The fast routes must not refuse what they can do: refusals are for
    // inputs past their numerics, and these are not.
    assert_eq!(refused, [0, 0, 0], "refusals (lifted, lifted-dd, per-leg)");
    assert!(statuses[SolveStatus::Ok as usize] > 300, "{statuses:?}");
}

//! The methods agree with each other on random configurations (issue #4):
//! joint angles around the nominal stance within the URDF limits, base roll
//! and pitch within 0.4 rad, mu in [0.3, 1], m in {4, 6, 8}, any leg
//! manipulating, both robots. Agreement: same status, facet and vertex
//! counts, support values within 1e-6 relative on 64 directions.

use ffp::solver::{self, FfpStatus, Method};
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
        statuses[match a.status {
            FfpStatus::Ok => 0,
            FfpStatus::Empty => 1,
            FfpStatus::Degenerate => 2,
        }] += 1;
        if let Err(why) = solver::agree(&a, &b) {
            failures.push(format!("config {n} ({}): {why}", case.name));
        }
        if n % 10 == 0 {
            let c =
                solver::solve(&case.model, &mut ws, &case.config, Method::LiftedDd, &tol).unwrap();
            if let Err(why) = solver::agree(&a, &c) {
                failures.push(format!(
                    "config {n} ({}) lifted vs lifted-dd: {why}",
                    case.name
                ));
            }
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
}

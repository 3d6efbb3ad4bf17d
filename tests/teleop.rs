//! The scaffold-experiment replay (issue #7): without the bound the
//! contact force leaves the FFP; with it the force stays within s * FFP
//! while the device pushes back.

use ffp::teleop::{self, Scenario};
use ffp::tolerance::Tolerances;
use ffp_lookup::bound::Settings;

use crate::util;

#[test]
fn the_bound_keeps_the_contact_force_inside_the_shrunk_ffp() {
    let case = ffp::Case::load(&util::root().join("data/cases/anymal_b_nominal_LF.json")).unwrap();
    let settings = Settings {
        scaling: 8.0,
        ..Settings::default()
    };
    for push in [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.3, 0.0, -1.0]] {
        let sc = Scenario {
            push,
            duration: 12.0,
            ..Scenario::default()
        };
        let r = teleop::replay(
            &case.model,
            &case.config,
            &sc,
            &settings,
            &Tolerances::default(),
        )
        .unwrap();
        assert!(r.limit_along_push > 10.0);
        let (t, k) = r
            .free
            .exit
            .unwrap_or_else(|| panic!("{push:?}: free run stayed inside"));
        assert!(t > sc.start && k < r.ffp.polytope.n_facets());
        assert!(r.free.worst_ratio > 1.0);
        assert!(r.cause.is_some());
        assert!(
            r.bounded.exit.is_none(),
            "{push:?}: the bounded run left the FFP"
        );
        assert!(
            r.bounded.worst_ratio <= settings.shrink + 1e-9,
            "{push:?}: worst ratio {} over the shrink",
            r.bounded.worst_ratio
        );
        // The bound lets the operator push: the force gets to half the limit.
        let n = (push.iter().map(|x| x * x).sum::<f64>()).sqrt();
        let along = |f: &[f64; 3]| (f[0] * push[0] + f[1] * push[1] + f[2] * push[2]) / n;
        let best = r
            .bounded
            .samples
            .iter()
            .map(|s| along(&s.force))
            .fold(0.0, f64::max);
        assert!(
            best > 0.5 * settings.shrink * r.limit_along_push,
            "{push:?}: only {best} N"
        );
        // The device renders something while the operator pushes.
        assert!(
            r.bounded
                .samples
                .iter()
                .any(|s| s.device_force.iter().any(|x| x.abs() > 1.0))
        );
        let csv = teleop::csv(&r);
        assert_eq!(csv.lines().count(), 1 + 2 * r.free.samples.len());
        assert_eq!(r.free.samples.len(), (sc.duration * sc.control_hz) as usize);
    }
}

#[test]
fn the_cause_names_what_the_force_does_to_the_robot() {
    // Where the free run leaves the FFP, the cause is the support LP's
    // binding limits read physically: pushing the bundled ANYmal B forward
    // slides the stance feet, pushing b17's foot up and aside unloads RH
    // (MuJoCo lifts it, README), and on the weak case the manipulating
    // hip's torque gives out first.
    let tol = Tolerances::default();
    let run = |file: &str, push: [f64; 3]| {
        let case = ffp::Case::load(&util::root().join(file)).unwrap();
        let sc = Scenario {
            push,
            duration: 12.0,
            ..Scenario::default()
        };
        let settings = Settings {
            scaling: 8.0,
            ..Settings::default()
        };
        teleop::replay(&case.model, &case.config, &sc, &settings, &tol)
            .unwrap()
            .cause
            .unwrap_or_else(|| panic!("{file}: no cause"))
    };
    assert_eq!(
        run("data/cases/anymal_b_nominal_LF.json", [1.0, 0.0, 0.0]),
        "the LH, RH and RF feet would slip"
    );
    assert_eq!(
        run("tests/cases/b17_roll_p02_LF.json", [0.0, -1.0, 1.0]),
        "the RH foot would unload (lift: the robot tips)"
    );
    assert_eq!(
        run("data/cases/anymal_b_weak_LF.json", [1.0, 0.0, 0.0]),
        "LF_HFE would reach its lower torque limit"
    );
    // Not a direction: no cause rather than a guess.
    let case = ffp::Case::load(&util::root().join("data/cases/anymal_b_nominal_LF.json")).unwrap();
    assert_eq!(
        teleop::cause(&case.model, &case.config, &[0.0, 0.0, 0.0], &tol),
        None
    );
    assert_eq!(
        teleop::cause(&case.model, &case.config, &[1.0, 0.0], &tol),
        None
    );
}

#[test]
fn cli_writes_csv_and_picture() {
    let dir = tempfile::tempdir().unwrap();
    let case = util::root().join("data/cases/anymal_b_nominal_LF.json");
    let case = case.to_str().unwrap();
    let o = util::ffp(
        dir.path(),
        &[
            "teleop", case, "--csv", "run.csv", "--plot", "run.svg", "--json",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["free"]["exit"]["t_s"].as_f64().unwrap() > 0.0);
    assert!(v["bounded"]["exit"].is_null());
    assert!(v["bounded"]["worst_ratio"].as_f64().unwrap() <= 0.8 + 1e-9);
    let svg = std::fs::read_to_string(dir.path().join("run.svg")).unwrap();
    assert!(svg.contains("leaves the FFP") && svg.contains("with the haptic bound"));
    assert!(
        std::fs::read_to_string(dir.path().join("run.csv"))
            .unwrap()
            .starts_with("run,t_s")
    );
    let o = util::ffp(dir.path(), &["teleop", case, "--shrink", "1.5"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--shrink"));
}

/// Issue #21: `--online` feeds the bound from a real-time solve every
/// device cycle; the configuration does not move, so both runs' samples
/// are exactly those of the polytope solved once, and every cycle solved.
#[test]
fn the_online_bound_gives_the_same_run_as_the_solved_once_polytope() {
    let case = ffp::Case::load(&util::root().join("data/cases/anymal_b_nominal_LF.json")).unwrap();
    let settings = Settings::default();
    let sc = Scenario {
        duration: 4.0,
        ..Scenario::default()
    };
    let tol = Tolerances::default();
    let once = teleop::replay(&case.model, &case.config, &sc, &settings, &tol).unwrap();
    let online = Scenario { online: true, ..sc };
    let live = teleop::replay(&case.model, &case.config, &online, &settings, &tol).unwrap();
    for (a, b) in [(&once.free, &live.free), (&once.bounded, &live.bounded)] {
        assert_eq!(a.samples.len(), b.samples.len());
        for (x, y) in a.samples.iter().zip(&b.samples) {
            assert_eq!(
                (x.command, x.force, x.device_force),
                (y.command, y.force, y.device_force)
            );
        }
        assert!(a.online_us.is_empty());
        // One solve per device cycle (100 Hz for 4 s).
        assert_eq!(b.online_us.len(), 400);
        assert!(b.online_us.iter().all(|&t| t > 0.0 && t.is_finite()));
    }
    assert_eq!(teleop::csv(&once), teleop::csv(&live));
}

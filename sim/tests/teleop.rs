//! The scaffold experiment with physics (issue #19, item 4): the foot
//! pushes on a MuJoCo wall under the whole-body controller at 400 Hz, the
//! scripted operator on a 100 Hz device. Without the haptic bound the
//! contact force MuJoCo measures leaves the FFP and a stance foot fails
//! shortly after (slips when pushing forward, lifts when pushing up and
//! sideways), the foot and the failure ffp's binding limits name; with the
//! bound (shrink 0.8) nothing fails and the measured force stays within
//! 0.85 of the FFP. The controller's estimate `K e`
//! follows MuJoCo's contact force while the foot is held.

use std::path::Path;

use ffp::Case;
use ffp_sim::teleop::{self, Run, Setup};

fn case(file: &str) -> Case {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    Case::load(&root.join(file)).unwrap()
}

fn runs(file: &str, push: [f64; 3]) -> (Run, Run) {
    let c = case(file);
    let mut setup = Setup::default();
    setup.scenario.push = push;
    let free = teleop::run(&c, &setup, false).unwrap();
    let bounded = teleop::run(&c, &setup, true).unwrap();
    (free, bounded)
}

fn check(file: &str, push: [f64; 3], failure: &str) {
    let (free, bounded) = runs(file, push);
    let crossed = free.crossed_at.expect("the free run leaves the FFP");
    let failed = free.failed_at.expect("the free run fails");
    assert_eq!(free.failure, Some(failure), "{file}: {:?}", free.failure);
    assert!(
        failed >= crossed && failed <= crossed + 1.5,
        "{file}: failed at {failed} s, crossed at {crossed} s"
    );
    assert!(free.max_force_ratio > 1.0);
    // ffp's reading of the facet crossed names the foot MuJoCo saw fail,
    // and how: the support LP's binding limits (a foot that slips, a foot
    // that unloads and lifts).
    let (_, _, why) = free.crossed.as_ref().expect("the facet crossed");
    let foot = free.foot.as_deref().expect("the foot that failed");
    let verb = if failure == "slipped" {
        "slip"
    } else {
        "unload"
    };
    assert!(
        why.contains(foot) && why.contains(verb),
        "{file}: {foot} {failure}, ffp says {why}"
    );
    assert_eq!(
        bounded.failure, None,
        "{file}: {:?} at {:?}",
        bounded.failure, bounded.failed_at
    );
    assert_eq!(bounded.crossed_at, None, "{file}");
    assert!(
        bounded.max_force_ratio <= 0.85,
        "{file}: {}",
        bounded.max_force_ratio
    );
    assert!(
        bounded.max_force_ratio >= 0.75,
        "the bound was reached: {}",
        bounded.max_force_ratio
    );
    assert!(
        bounded.max_slip_mm < 1.0,
        "{file}: {} mm",
        bounded.max_slip_mm
    );
    // The estimate is the contact force once the foot is pressed and still
    // (the last second of the bounded run): within 2 N per axis.
    let end = bounded.simulated - 1.0;
    for s in bounded.samples.iter().filter(|s| s.t > end) {
        for k in 0..3 {
            let (e, f) = (s.estimate[k], s.force[k]);
            assert!(
                (e - f).abs() <= 2.0 || (e == 0.0 && f.abs() < 5.0 + 2.0),
                "{file} t {}: {e} vs {f}",
                s.t
            );
        }
    }
}

#[test]
fn pushing_forward_slips_a_stance_foot_past_the_ffp_and_the_bound_prevents_it() {
    check(
        "data/cases/anymal_b_nominal_LF.json",
        [1.0, 0.0, 0.0],
        "slipped",
    );
}

#[test]
fn pushing_up_and_aside_lifts_a_stance_foot_past_the_ffp_and_the_bound_prevents_it() {
    check(
        "tests/cases/b17_roll_p02_LF.json",
        [0.0, -1.0, 1.0],
        "lifted",
    );
}

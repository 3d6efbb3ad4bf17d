//! The whole-body controller on MuJoCo's measured state, at the paper's
//! 400 Hz and at 200 Hz, with the torques held between updates: a robot
//! pushed on its base (20 N for 0.1 s) returns to its hold, foot and base
//! within a millimetre, on ANYmal B and C. (With each task row damped on
//! its own `Lambda_ii`, the loop diverged below 1 kHz: the light modes of
//! the coupled foot inertia were damped far past the sampling rate.) The
//! nominal b01 stance is not among them: its CoM sits almost on the RF-LH
//! diagonal (the FFP allows 0.8 N upwards), and a 20 N push tips it.

use std::path::Path;

use ffp::Case;
use ffp_control::{Controller, Output, Settings, State, Status};
use ffp_sim::{Physics, World};
use nalgebra::Vector3;

/// Largest foot and base position error (m) over the last 0.5 s of 3 s.
fn stand(file: &str, hz: f64) -> (f64, f64) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let case = Case::load(&root.join(file)).unwrap();
    let mut world = World::new(&case, &Physics::default()).unwrap();
    let dt = world.data.model().ffi().opt.timestep;
    let per = ((1.0 / hz) / dt).round() as usize;
    let settings = Settings {
        period: per as f64 * dt,
        ..Settings::default()
    };
    let mut ctl = Controller::new(&case.model, &case.config, settings).unwrap();
    let mut out = Output::new(&ctl);
    let (p0, q0, v0) = world.state();
    let hold = State {
        world_from_base: p0,
        q: &q0,
        v: &v0,
    };
    let cmd = ctl.hold_command(&hold).unwrap();
    let (mut foot, mut base) = (0.0f64, 0.0f64);
    let steps = (3.0 / dt).round() as usize;
    for step in 0..steps {
        let t = step as f64 * dt;
        let (p, q, v) = world.state();
        if step % per == 0 {
            let st = State {
                world_from_base: p,
                q: &q,
                v: &v,
            };
            let status = ctl.update(&st, &cmd, &mut out);
            // The push may make eq. 16 infeasible for a moment (b01's RH
            // foot carries almost nothing); before and after it, ok.
            let quiet = !(0.5..1.5).contains(&t);
            assert!(
                status == Status::Ok || (!quiet && status == Status::Infeasible),
                "{file} at {hz} Hz, t = {t}: {status:?}"
            );
            world.set_torques(&out.tau);
            if t > 2.5 {
                let e = &out.foot_error;
                foot = foot.max(Vector3::new(e[0], e[1], e[2]).norm());
                let b = &out.base_error;
                base = base.max(Vector3::new(b[0], b[1], b[2]).norm());
            }
        }
        let push = if (0.5..0.6).contains(&t) {
            Vector3::new(15.0, -10.0, 10.0)
        } else {
            Vector3::zeros()
        };
        world.apply_point_force(0, &p.translation.vector, &push);
        world.step();
    }
    (foot, base)
}

#[test]
fn the_controller_holds_a_pushed_robot_at_400_and_200_hz() {
    for file in [
        "tests/cases/b09_shift_LF_raise_fwd.json",
        "tests/cases/b17_roll_p02_LF.json",
        "tests/cases/c01_nominal_LF.json",
    ] {
        for hz in [400.0, 200.0] {
            let (foot, base) = stand(file, hz);
            assert!(foot < 1e-3, "{file} at {hz} Hz: foot error {foot} m");
            assert!(base < 1e-3, "{file} at {hz} Hz: base error {base} m");
        }
    }
}

//! The whole-body controller (issue #18) against physics it does not share:
//! forward dynamics from the KKT system of the constrained equations of
//! motion (`rigid`), the FFP's verdict on `f = 0` for the hold, the
//! operational-space inertia from `M^{-1}` directly, and a dynamics-only
//! simulation for the force estimate and the CoM response.

use ffp::dynamics;
use ffp::{Case, friction};
use ffp_control::{Command, Controller, Estimate, Output, Settings, Singularity, State, Status};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3, Vector6};

use crate::rigid::{self, Robot};
use crate::util::{self, Rng};

fn state(robot: &Robot) -> State<'_> {
    State {
        world_from_base: robot.pose,
        q: &robot.q,
        v: &robot.v,
    }
}

fn controller(case: &Case, settings: Settings) -> Controller {
    Controller::new(&case.model, &case.config, settings).expect("controller")
}

/// The reference cases and a Unitree-style robot (no FFP expectation).
fn cases() -> Vec<Case> {
    let mut v: Vec<Case> = util::case_paths()
        .iter()
        .map(|p| Case::load(p).unwrap())
        .collect();
    v.push(Case::load(&util::root().join("tests/robots/quad_nominal_RL.json")).unwrap());
    v
}

/// `g - S^T tau - sum J_i^T lambda_i + J_0^T f` at rest (the foot
/// pushing `f`), all nv rows.
fn equilibrium_residual(
    case: &Case,
    robot: &Robot,
    out: &Output,
    foot_force: &Vector3<f64>,
) -> f64 {
    let f = rigid::forward(case, &case.config, robot, &out.tau, &Vector3::zeros(), None);
    let (model, cfg) = (&case.model, &case.config);
    let nv = model.nq() + 6;
    let mut r = f.dy.gravity.clone();
    for i in 0..model.nq() {
        r[6 + i] -= out.tau[i];
    }
    // The forces on the feet: the ground's on the stance feet, -f on the
    // manipulating one.
    let mut j = DMatrix::zeros(3, nv);
    let on_feet = cfg
        .stance_legs
        .iter()
        .map(|&leg| (leg, out.contact_forces[leg]))
        .chain(std::iter::once((cfg.manip_leg, -foot_force)));
    for (leg, force) in on_feet {
        let body = model.frame(model.legs()[leg].foot_frame).body;
        let p = ffp::kinematics::contact_point(
            model,
            &f.ws,
            leg,
            &cfg.contact_normals[leg],
            cfg.foot_radius,
        );
        dynamics::point_jacobian(model, &f.dy, body, &p, &mut j);
        r -= j.transpose() * force;
    }
    r.amax()
}

/// Holding each case at rest: "ok" exactly where the FFP holds f = 0
/// (`expected.ffp.zero_inside`), the full-body equilibrium on all nv rows
/// within 1e-6 Nm, no acceleration, torques within their limits and forces
/// within the pyramids (1e-9) when ok; the stance forces are the ones
/// forward dynamics finds for the torques.
#[test]
fn the_hold_of_every_reference_case_is_an_equilibrium() {
    let mut infeasible = 0;
    for case in cases() {
        let (model, cfg) = (&case.model, &case.config);
        let mut c = controller(&case, Settings::default());
        let robot = Robot::at_rest(&case);
        let st = state(&robot);
        let cmd = c.hold_command(&st).unwrap();
        let mut out = Output::new(&c);
        let status = c.update(&st, &cmd, &mut out);
        assert!(
            matches!(status, Status::Ok | Status::Infeasible),
            "{}: {status:?}",
            case.name
        );
        if let Some(e) = &case.expected {
            let inside = e["ffp"]["zero_inside"].as_bool().unwrap();
            assert_eq!(status == Status::Ok, inside, "{}: {status:?}", case.name);
        }
        assert!(out.tau.iter().all(|t| t.is_finite()), "{}", case.name);
        if status == Status::Infeasible {
            infeasible += 1;
            assert!(
                out.violation > 1e-6 || out.unbalanced > 0.0,
                "{}: infeasible without a violation",
                case.name
            );
        }
        if out.unbalanced > 0.0 {
            continue;
        }
        let res = equilibrium_residual(&case, &robot, &out, &Vector3::zeros());
        assert!(res <= 1e-6, "{}: equilibrium residual {res:e}", case.name);
        assert!(
            out.qdd.iter().all(|a| a.abs() <= 1e-9),
            "{}: qdd {:?}",
            case.name,
            out.qdd
        );
        let f = rigid::forward(&case, cfg, &robot, &out.tau, &Vector3::zeros(), None);
        for (i, &leg) in cfg.stance_legs.iter().enumerate() {
            let d = (f.lambda[i] - out.contact_forces[leg]).norm();
            assert!(d <= 1e-6, "{}: lambda {leg} off by {d:e}", case.name);
        }
        if status == Status::Ok {
            for (j, t) in out.tau.iter().enumerate() {
                let [lo, hi] = cfg.torque_limits[j];
                assert!(*t >= lo - 1e-9 && *t <= hi + 1e-9, "{}: tau {j}", case.name);
            }
            for &leg in &cfg.stance_legs {
                let l = out.contact_forces[leg];
                for a in friction::pyramid_rows(
                    &cfg.contact_normals[leg],
                    cfg.mu[leg],
                    cfg.pyramid_faces,
                ) {
                    assert!(
                        a.normalize().dot(&l) <= 1e-9 * l.norm().max(1.0),
                        "{}: leg {leg} outside its pyramid",
                        case.name
                    );
                }
            }
        }
        let _ = model;
    }
    // b26 (torque limits too small) and b28 (two feet, CoM off their line).
    assert!(infeasible >= 2);
}

/// Rows 0-2: the foot origin's acceleration; 3-4: the angular acceleration
/// about the foot frame's x and y axes (the task's rows), from forward
/// dynamics.
fn foot_task_acceleration(case: &Case, f: &rigid::Forward) -> [f64; 5] {
    let model = &case.model;
    let frame = model.frame(model.legs()[case.config.manip_leg].foot_frame);
    let pose = f.ws.world_from_body[frame.body] * frame.body_from_frame;
    let p = pose.translation.vector;
    let mut j = DMatrix::zeros(6, model.nq() + 6);
    dynamics::body_jacobian(model, &f.dy, frame.body, &p, &mut j);
    let a = &j * &f.qdd + dynamics::body_bias_acceleration(&f.dy, frame.body, &p);
    let r = pose.rotation.to_rotation_matrix();
    let alpha = Vector3::new(a[3], a[4], a[5]);
    [
        a[0],
        a[1],
        a[2],
        r.matrix().column(0).dot(&alpha),
        r.matrix().column(1).dot(&alpha),
    ]
}

/// The foot task's Jacobian (5 x nv) at the forward dynamics' state.
fn foot_task_jacobian(case: &Case, f: &rigid::Forward) -> DMatrix<f64> {
    let model = &case.model;
    let frame = model.frame(model.legs()[case.config.manip_leg].foot_frame);
    let pose = f.ws.world_from_body[frame.body] * frame.body_from_frame;
    let mut j = DMatrix::zeros(6, model.nq() + 6);
    dynamics::body_jacobian(model, &f.dy, frame.body, &pose.translation.vector, &mut j);
    let r = pose.rotation.to_rotation_matrix();
    let mut js = DMatrix::zeros(5, model.nq() + 6);
    js.rows_mut(0, 3).copy_from(&j.rows(0, 3));
    for (row, axis) in [(3, 0), (4, 1)] {
        let e = r.matrix().column(axis);
        for c in 0..j.ncols() {
            js[(row, c)] = e[0] * j[(3, c)] + e[1] * j[(4, c)] + e[2] * j[(5, c)];
        }
    }
    js
}

/// `J_s (M^{-1} - M^{-1} J_c^T (J_c M^{-1} J_c^T)^{-1} J_c M^{-1}) J_s^T`:
/// the inverse of the foot's constrained operational-space inertia, from
/// `M^{-1}` (the controller uses `P (P M P + I - P)^{-1}`, the same
/// operator reached another way).
fn inverse_task_inertia(case: &Case, robot: &Robot, f: &rigid::Forward) -> DMatrix<f64> {
    let (model, cfg) = (&case.model, &case.config);
    let nv = model.nq() + 6;
    let minv = f.dy.mass_matrix.clone().try_inverse().unwrap();
    let points = rigid::contact_points(case, robot);
    let mut jc = DMatrix::zeros(3 * cfg.stance_legs.len(), nv);
    let mut j = DMatrix::zeros(3, nv);
    for (i, &leg) in cfg.stance_legs.iter().enumerate() {
        let body = model.frame(model.legs()[leg].foot_frame).body;
        dynamics::point_jacobian(model, &f.dy, body, &points[i], &mut j);
        jc.rows_mut(3 * i, 3).copy_from(&j);
    }
    let g = (&jc * &minv * jc.transpose()).try_inverse().unwrap();
    let mob = &minv - &minv * jc.transpose() * g * &jc * &minv;
    let js = foot_task_jacobian(case, f);
    &js * mob * js.transpose()
}

fn perturbed(case: &Case, rng: &mut Rng) -> Robot {
    let mut r = Robot::at_rest(case);
    for q in r.q.iter_mut() {
        *q += rng.range(-0.15, 0.15);
    }
    r.pose.rotation = UnitQuaternion::from_euler_angles(
        rng.range(-0.1, 0.1),
        rng.range(-0.1, 0.1),
        rng.range(-0.5, 0.5),
    ) * r.pose.rotation;
    for v in r.v.iter_mut() {
        *v = rng.range(-0.5, 0.5);
    }
    r
}

fn random_vector(rng: &mut Rng, s: f64) -> Vector3<f64> {
    Vector3::new(rng.range(-s, s), rng.range(-s, s), rng.range(-s, s))
}

fn random_command(c: &mut Controller, robot: &Robot, rng: &mut Rng) -> Command {
    let mut cmd = c.hold_command(&state(robot)).unwrap();
    cmd.foot_position += random_vector(rng, 0.03);
    cmd.foot_velocity = random_vector(rng, 0.2);
    cmd.foot_acceleration = random_vector(rng, 1.0);
    cmd.foot_orientation =
        UnitQuaternion::from_scaled_axis(random_vector(rng, 0.1)) * cmd.foot_orientation;
    cmd.foot_angular_velocity = random_vector(rng, 0.3);
    cmd.foot_angular_acceleration = random_vector(rng, 1.0);
    randomise_base(&mut cmd, rng);
    cmd
}

fn randomise_base(cmd: &mut Command, rng: &mut Rng) {
    cmd.base_pose.translation.vector += random_vector(rng, 0.02);
    cmd.base_pose.rotation =
        UnitQuaternion::from_scaled_axis(random_vector(rng, 0.05)) * cmd.base_pose.rotation;
    let (a, b) = (random_vector(rng, 0.1), random_vector(rng, 0.2));
    cmd.base_velocity = Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z);
    let (a, b) = (random_vector(rng, 0.5), random_vector(rng, 0.5));
    cmd.base_acceleration = Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z);
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1.0)
}

/// Random states (joint angles, base attitude, velocities) and commands on
/// every robot: the accelerations and stance forces the controller predicts
/// (eqs. 14-15) are those of forward dynamics for its torques (1e-8); the
/// foot obeys its impedance with the constrained operational-space inertia
/// computed from `M^{-1}`, also under an external force `F` on the foot
/// (`Lambda_s e_dd + D e_d + K e = F`, eq. 11, 1e-8); and the foot's
/// acceleration does not change when only the base's command does
/// (null-space property, 1e-9) while the base's does.
#[test]
fn forward_dynamics_confirm_the_predictions_and_the_hierarchy() {
    let mut rng = Rng::new(1818);
    let mut checked = 0;
    for case in cases() {
        if case.config.stance_legs.len() < 3 {
            continue;
        }
        let settings = Settings::default();
        let mut c = controller(&case, settings);
        let mut out = Output::new(&c);
        for trial in 0..25 {
            let robot = perturbed(&case, &mut rng);
            let cmd = random_command(&mut c, &robot, &mut rng);
            let status = c.update(&state(&robot), &cmd, &mut out);
            if matches!(status, Status::Singular(_)) {
                continue;
            }
            assert_ne!(status, Status::BadInput, "{} {trial}", case.name);
            let what = format!("{} {trial}", case.name);
            let fext = random_vector(&mut rng, 20.0);
            let f0 = rigid::forward(
                &case,
                &case.config,
                &robot,
                &out.tau,
                &Vector3::zeros(),
                None,
            );
            for (i, a) in f0.qdd.iter().enumerate() {
                assert!(
                    close(out.qdd[i], *a, 1e-8),
                    "{what}: qdd {i} {} vs {a}",
                    out.qdd[i]
                );
            }
            for (i, &leg) in case.config.stance_legs.iter().enumerate() {
                for r in 0..3 {
                    let (p, w) = (out.contact_forces[leg][r], f0.lambda[i][r]);
                    assert!(close(p, w, 1e-8), "{what}: lambda {leg} {p} vs {w}");
                }
            }
            // Eq. 11 under an external force.
            let f1 = rigid::forward_at(&case, &case.config, &robot, &out.tau, &fext, true, None);
            let a = foot_task_acceleration(&case, &f1);
            let js = foot_task_jacobian(&case, &f1);
            let jv = &js * DVector::from_column_slice(&robot.v);
            let frame = case
                .model
                .frame(case.model.legs()[case.config.manip_leg].foot_frame);
            let r = (f1.ws.world_from_body[frame.body] * frame.body_from_frame)
                .rotation
                .to_rotation_matrix();
            let (xf, yf) = (r.matrix().column(0), r.matrix().column(1));
            let vel_d = [
                cmd.foot_velocity.x,
                cmd.foot_velocity.y,
                cmd.foot_velocity.z,
                xf.dot(&cmd.foot_angular_velocity),
                yf.dot(&cmd.foot_angular_velocity),
            ];
            let acc_d = [
                cmd.foot_acceleration.x,
                cmd.foot_acceleration.y,
                cmd.foot_acceleration.z,
                xf.dot(&cmd.foot_angular_acceleration),
                yf.dot(&cmd.foot_angular_acceleration),
            ];
            let (k, d) = ([500.0, 500.0, 500.0, 20.0, 20.0], out.foot_damping);
            let mut rhs = DVector::zeros(5);
            for row in 0..5 {
                let fx = if row < 3 { fext[row] } else { 0.0 };
                let damped: f64 = (0..5).map(|c| d[row][c] * (jv[c] - vel_d[c])).sum();
                rhs[row] = fx - damped - k[row] * out.foot_error[row];
            }
            let want = inverse_task_inertia(&case, &robot, &f1) * rhs;
            for row in 0..5 {
                let got = a[row] - acc_d[row];
                assert!(
                    close(got, want[row], 1e-8),
                    "{what}: e_dd {row}: {got} vs {}",
                    want[row]
                );
            }
            // Null-space property.
            let foot_a = foot_task_acceleration(&case, &f0);
            let base_a = f0.qdd.rows(0, 6).into_owned();
            let mut cmd2 = cmd;
            randomise_base(&mut cmd2, &mut rng);
            let mut out2 = Output::new(&c);
            let status2 = c.update(&state(&robot), &cmd2, &mut out2);
            assert!(matches!(status2, Status::Ok | Status::Infeasible), "{what}");
            let f2 = rigid::forward(
                &case,
                &case.config,
                &robot,
                &out2.tau,
                &Vector3::zeros(),
                None,
            );
            let foot_b = foot_task_acceleration(&case, &f2);
            for row in 0..5 {
                assert!(
                    close(foot_a[row], foot_b[row], 1e-9),
                    "{what}: foot row {row} moved with the base task: {} vs {}",
                    foot_a[row],
                    foot_b[row]
                );
            }
            let moved = (f2.qdd.rows(0, 6) - base_a).amax();
            assert!(
                moved > 1e-3,
                "{what}: the base task had no effect ({moved:e})"
            );
            checked += 1;
        }
    }
    assert!(checked >= 80, "only {checked} states checked");
}

/// Simulate `seconds` of the controller on `case` from rest with `command`
/// changed by `edit` and a force `push` (world, of the environment on the
/// foot) from `push_from` on; calls `each(t, output)` every step.
fn simulate(
    case: &Case,
    settings: Settings,
    seconds: f64,
    edit: impl Fn(&mut Command),
    push: Vector3<f64>,
    push_from: f64,
    mut each: impl FnMut(f64, &Output, &Robot),
) -> Robot {
    let dt = settings.period;
    let mut c = controller(case, settings);
    let mut robot = Robot::at_rest(case);
    let mut cmd = c.hold_command(&state(&robot)).unwrap();
    edit(&mut cmd);
    let anchor = rigid::contact_points(case, &robot);
    let mut out = Output::new(&c);
    let steps = (seconds / dt).round() as usize;
    for i in 0..steps {
        let t = i as f64 * dt;
        let status = c.update(&state(&robot), &cmd, &mut out);
        assert!(
            matches!(status, Status::Ok | Status::Infeasible),
            "{} at {t}: {status:?}",
            case.name
        );
        each(t, &out, &robot);
        let f = if t >= push_from {
            push
        } else {
            Vector3::zeros()
        };
        let fw = rigid::forward(
            case,
            &case.config,
            &robot,
            &out.tau,
            &f,
            Some((&anchor, 400.0)),
        );
        rigid::step(&mut robot, &fw.qdd, dt);
    }
    robot
}

/// A force on the free foot in a dynamics-only simulation: the estimate
/// (eq. 13, reported as the force the foot applies, `-F`) recovers it
/// within the 5 N dead band: `K e` once the foot settles, the full
/// `Lambda e_dd + D e_d + K e` already while it moves; before the push
/// both read 0.
#[test]
fn the_estimated_force_recovers_a_push_on_the_foot() {
    let case = util::case("b17_roll_p02_LF");
    let push = Vector3::new(8.0, -6.0, 20.0);
    let settings = Settings {
        estimate: Estimate::Full,
        period: 1e-3,
        ..Settings::default()
    };
    let k = settings.foot_stiffness;
    let (mut worst_moving, mut worst_settled, mut worst_stiff_early) = (0.0f64, 0.0f64, 0.0f64);
    let mut last = (Vector3::zeros(), Vector3::zeros());
    simulate(
        &case,
        settings,
        2.5,
        |_| {},
        push,
        0.2,
        |t, out, _| {
            let full = out.estimated_force;
            let stiff = Vector3::new(
                -k[0] * out.foot_error[0],
                -k[1] * out.foot_error[1],
                -k[2] * out.foot_error[2],
            );
            if t < 0.2 {
                assert!(full.norm() == 0.0, "{t}: estimate {full:?} before the push");
            } else if t > 0.25 {
                let err = (full + push).amax();
                worst_moving = worst_moving.max(err);
                if t < 0.3 {
                    worst_stiff_early = worst_stiff_early.max((stiff + push).amax());
                }
                if t > 2.0 {
                    worst_settled = worst_settled.max((stiff + push).amax());
                }
            }
            last = (full, stiff);
        },
    );
    assert!(
        worst_moving <= 5.0,
        "full estimate off by {worst_moving} N while moving"
    );
    assert!(
        worst_settled <= 0.5,
        "K e off by {worst_settled} N once settled"
    );
    // The point of the full form: K e alone lags while the foot moves.
    assert!(
        worst_stiff_early > worst_moving,
        "{worst_stiff_early} vs {worst_moving}"
    );
    let _ = last;
}

/// The CoM map the controller reports predicts where the CoM settles when
/// the foot is commanded 5 mm along each axis (simulated for 3 s), within
/// 10% of the displacement and 0.05 mm. (The map is a linearisation: at
/// 2 cm it is off by 17% on b17, whose map changes fast with the pose.)
#[test]
fn the_com_map_predicts_the_settled_com() {
    let case = util::case("b17_roll_p02_LF");
    let settings = Settings {
        period: 1e-3,
        ..Settings::default()
    };
    let c0 = rigid::com(&case, &Robot::at_rest(&case));
    let mut map = None;
    simulate(
        &case,
        settings,
        0.001,
        |_| {},
        Vector3::zeros(),
        0.0,
        |_, out, _| {
            map = out.com_map;
        },
    );
    let map = map.expect("a CoM map at the hold");
    for axis in 0..3 {
        let mut offset = Vector3::zeros();
        offset[axis] = 0.005;
        let robot = simulate(
            &case,
            settings,
            3.0,
            |c| c.foot_position += offset,
            Vector3::zeros(),
            0.0,
            |_, _, _| {},
        );
        let moved = rigid::com(&case, &robot) - c0;
        for r in 0..2 {
            let want = map[r][axis] * 0.005;
            assert!(
                (moved[r] - want).abs() <= 0.1 * want.abs() + 5e-5,
                "axis {axis}, CoM {r}: moved {} vs predicted {want}",
                moved[r]
            );
        }
    }
}

/// A stance leg stretched to its singularity (the knee angle where its
/// Jacobian's determinant changes sign) is refused with a zero output; so are NaN, out-of-range or wrongly sized inputs.
#[test]
fn singular_and_bad_inputs_are_refused() {
    let case = util::case("b01_nominal_LF");
    let mut c = controller(&case, Settings::default());
    let mut robot = Robot::at_rest(&case);
    let cmd = c.hold_command(&state(&robot)).unwrap();
    let mut out = Output::new(&c);
    // Stretch the first stance leg to its singularity: the knee angle where
    // the leg Jacobian's determinant changes sign, by bisection.
    let (model, cfg) = (&case.model, &case.config);
    let leg = cfg.stance_legs[0];
    let kfe = model.legs()[leg].joints[2];
    let det = |q: &[f64]| {
        let mut ws = ffp::Workspace::new(model);
        ffp::kinematics::forward_kinematics(model, &mut ws, &cfg.world_from_base, q);
        let p = ffp::kinematics::contact_point(
            model,
            &ws,
            leg,
            &cfg.contact_normals[leg],
            cfg.foot_radius,
        );
        ffp::kinematics::point_jacobian(model, &ws, leg, &p).determinant()
    };
    let mut q = robot.q.clone();
    let at = |q: &mut Vec<f64>, x: f64| {
        q[kfe] = x;
        det(q)
    };
    let start = robot.q[kfe];
    let step = (1..=600)
        .map(|i| f64::from(i) * 0.01)
        .flat_map(|d| [d, -d])
        .find(|&d| at(&mut q, start) * at(&mut q, start + d) < 0.0)
        .expect("the knee has a singular angle within 6 rad");
    let (mut lo, mut hi) = (start, start + step);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        q[kfe] = mid;
        let d = det(&q);
        q[kfe] = lo;
        if d * det(&q) <= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    robot.q[kfe] = lo;
    // J_c keeps full rank (its base columns), but the base can no longer
    // move every way with that foot fixed: the base task is singular.
    let status = c.update(&state(&robot), &cmd, &mut out);
    assert_eq!(status, Status::Singular(Singularity::BaseTask));
    assert!(out.tau.iter().all(|&t| t == 0.0));

    let mut robot = Robot::at_rest(&case);
    assert_eq!(c.update(&state(&robot), &cmd, &mut out), Status::Ok);
    robot.v[7] = f64::NAN;
    assert_eq!(c.update(&state(&robot), &cmd, &mut out), Status::BadInput);
    assert!(out.tau.iter().all(|&t| t == 0.0));
    robot.v[7] = 1e9;
    assert_eq!(c.update(&state(&robot), &cmd, &mut out), Status::BadInput);
    let robot = Robot::at_rest(&case);
    let short = State {
        q: &robot.q[1..],
        ..state(&robot)
    };
    assert_eq!(c.update(&short, &cmd, &mut out), Status::BadInput);
    let mut bad = cmd;
    bad.foot_position.x = f64::INFINITY;
    assert_eq!(c.update(&state(&robot), &bad, &mut out), Status::BadInput);
    let mut wrong = Output::new(&c);
    wrong.tau.pop();
    assert_eq!(c.update(&state(&robot), &cmd, &mut wrong), Status::BadInput);
    let settings = Settings {
        period: 0.0,
        ..Settings::default()
    };
    assert!(Controller::new(&case.model, &case.config, settings).is_err());
}

/// Where eq. 16 has no solution (b26: torque limits too small) the
/// output is finite and flagged, and exceeds the torque limits no more
/// than the motion torque alone would.
#[test]
fn an_infeasible_hold_gives_the_least_violating_torques() {
    let case = util::case("b26_empty_tiny_torque");
    let mut c = controller(&case, Settings::default());
    let robot = Robot::at_rest(&case);
    let cmd = c.hold_command(&state(&robot)).unwrap();
    let mut out = Output::new(&c);
    assert_eq!(c.update(&state(&robot), &cmd, &mut out), Status::Infeasible);
    assert!(out.tau.iter().chain(&out.qdd).all(|x| x.is_finite()));
    assert!(out.violation > 0.0 && out.violation.is_finite());
    let excess = |tau: &[f64]| {
        let mut worst = 0.0f64;
        for (j, t) in tau.iter().enumerate() {
            let [lo, hi] = case.config.torque_limits[j];
            worst = worst.max(t - hi).max(lo - t);
        }
        worst
    };
    let (got, alone) = (excess(&out.tau), excess(&out.motion_torque));
    assert!(got > 0.0 && got <= alone + 1e-9, "{got} vs {alone}");
}

/// Signed distance of `c` outside the triangle `feet` shrunk by `margin`
/// (negative inside), and the outward normal of the nearest edge.
fn outside_shrunk(feet: &[[f64; 2]], c: &[f64; 2], margin: f64) -> (f64, [f64; 2]) {
    let centre = [
        feet.iter().map(|f| f[0]).sum::<f64>() / feet.len() as f64,
        feet.iter().map(|f| f[1]).sum::<f64>() / feet.len() as f64,
    ];
    let mut worst = (f64::NEG_INFINITY, [0.0; 2]);
    for i in 0..feet.len() {
        let (a, b) = (feet[i], feet[(i + 1) % feet.len()]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dy * dy).sqrt();
        let mut w = [dy / len, -dx / len];
        if w[0] * (centre[0] - a[0]) + w[1] * (centre[1] - a[1]) > 0.0 {
            w = [-w[0], -w[1]];
        }
        let d = w[0] * (c[0] - a[0]) + w[1] * (c[1] - a[1]) + margin;
        if d > worst.0 {
            worst = (d, w);
        }
    }
    worst
}

/// The CoM bound driven by the controller's CoM map (issue #18, item 4),
/// closed loop: an operator's hand (a spring to a point 4 cm away, well
/// under the device's force limit) pulls the joystick the way that moves
/// the CoM fastest towards the nearest support edge; the bound turns the
/// joystick into the foot command, the controller into torques, the
/// simulation into motion. With the CoM walls the simulated CoM stops at
/// the support triangle shrunk by the margin (within 2 mm); without them
/// the same hand takes it more than 5 mm past.
#[test]
fn the_com_bound_keeps_the_simulated_com_inside_the_shrunk_polygon() {
    use ffp_lookup::bound::{Bound, ForcePolytope, Input, MAX_FEET, Output as BoundOutput, Source};
    let case = util::case("b17_roll_p02_LF");
    let settings = Settings {
        period: 1e-3,
        ..Settings::default()
    };
    let dt = settings.period;
    let robot0 = Robot::at_rest(&case);
    let points = rigid::contact_points(&case, &robot0);
    let feet: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
    let com_of = |robot: &Robot| {
        let c = rigid::com(&case, robot);
        [c.x, c.y]
    };
    let c_init = com_of(&robot0);
    let (d0, w) = outside_shrunk(&feet, &c_init, 0.0);
    assert!(d0 < -0.03, "the CoM is {d0} m from the nearest edge");
    // The shrunk edge 1.5 cm from the CoM.
    let margin = -d0 - 0.015;
    let mut big = ForcePolytope::default();
    for k in 0..3 {
        for s in [1.0, -1.0] {
            let mut n = [0.0; 3];
            n[k] = s;
            big.push(n, 1e4).unwrap();
        }
    }
    let run = |with_walls: bool| -> f64 {
        let mut c = controller(&case, settings);
        let mut out = Output::new(&c);
        let mut robot = robot0.clone();
        let hold = c.hold_command(&state(&robot)).unwrap();
        c.update(&state(&robot), &hold, &mut out);
        let m0 = out.com_map.unwrap();
        // The foot direction that moves the CoM fastest towards the edge.
        let mut d = Vector3::new(
            m0[0][0] * w[0] + m0[1][0] * w[1],
            m0[0][1] * w[0] + m0[1][1] * w[1],
            m0[0][2] * w[0] + m0[1][2] * w[1],
        );
        d.normalize_mut();
        let mut bound = Bound::new(ffp_lookup::bound::Settings {
            com_margin: margin,
            ..Default::default()
        });
        let mut bo = BoundOutput::default();
        let (mut p, mut v) = ([0.0f64; 3], [0.0f64; 3]);
        let target = d * 0.04;
        let mut cmd = hold;
        let mut fe = [0.0; 3];
        let mut worst = f64::NEG_INFINITY;
        let mut feet_in = [[0.0; 2]; MAX_FEET];
        for (i, f) in feet.iter().enumerate() {
            feet_in[i] = *f;
        }
        for step in 0..4000 {
            let cm = com_of(&robot);
            let map = out.com_map.unwrap_or(m0);
            // The bound's model c = c0 + M e, linearised where the robot is.
            let e = cmd.foot_position - hold.foot_position;
            let c0 = [
                cm[0] - (map[0][0] * e.x + map[0][1] * e.y + map[0][2] * e.z),
                cm[1] - (map[1][0] * e.x + map[1][1] * e.y + map[1][2] * e.z),
            ];
            let inp = Input {
                position: p,
                velocity: v,
                gripper: true,
                source: Source::Polytope(&big),
                foot_error: fe,
                com: c0,
                com_map: map,
                feet: feet_in,
                n_feet: if with_walls { feet.len() } else { 0 },
            };
            bound.update(&inp, &mut bo);
            // The hand: a spring and damper to the target; the device: 0.5 kg.
            for k in 0..3 {
                let hand = 100.0 * (target[k] - p[k]) - 10.0 * v[k];
                v[k] += dt * (hand + bo.device_force[k]) / 0.5;
                p[k] += dt * v[k];
            }
            cmd.foot_position = hold.foot_position + Vector3::from(bo.foot_offset);
            let status = c.update(&state(&robot), &cmd, &mut out);
            assert!(
                matches!(status, Status::Ok | Status::Infeasible),
                "{step}: {status:?}"
            );
            fe = [-out.foot_error[0], -out.foot_error[1], -out.foot_error[2]];
            let fw = rigid::forward(
                &case,
                &case.config,
                &robot,
                &out.tau,
                &Vector3::zeros(),
                Some((&points, 400.0)),
            );
            rigid::step(&mut robot, &fw.qdd, dt);
            worst = worst.max(outside_shrunk(&feet, &cm, margin).0);
        }
        worst
    };
    let bounded = run(true);
    let free = run(false);
    assert!(
        bounded <= 0.002,
        "with the CoM bound the CoM went {bounded} m past the shrunk edge"
    );
    assert!(
        free > 0.005,
        "without it the CoM stayed within {free} m of the shrunk edge"
    );
}

/// The CoM map against the steady-state problem it solves, set up here as
/// one KKT system over all coordinates (nalgebra's LU): `min 1/2 |J_b
/// dq|^2_Kb` s.t. `J_c dq = 0`, `J_s dq = (dx, 0)`, the map the horizontal
/// rows of `J_com dq`; random states of every robot, 1e-8.
#[test]
fn the_com_map_solves_the_steady_state_problem() {
    let mut rng = Rng::new(4);
    let mut checked = 0;
    for case in cases() {
        let (model, cfg) = (&case.model, &case.config);
        if cfg.stance_legs.len() < 3 {
            continue;
        }
        let nv = model.nq() + 6;
        let mut c = controller(&case, Settings::default());
        let mut out = Output::new(&c);
        for _ in 0..10 {
            let robot = perturbed(&case, &mut rng);
            let cmd = c.hold_command(&state(&robot)).unwrap();
            c.update(&state(&robot), &cmd, &mut out);
            let Some(map) = out.com_map else { continue };
            let f = rigid::forward(
                &case,
                cfg,
                &robot,
                &vec![0.0; model.nq()],
                &Vector3::zeros(),
                None,
            );
            let mut jb = DMatrix::zeros(6, nv);
            dynamics::base_jacobian(model, &f.ws, &f.dy, &mut jb);
            let k =
                DMatrix::from_diagonal(&DVector::from_column_slice(&Settings::default().base_k()));
            let h = jb.transpose() * k * &jb;
            let js = foot_task_jacobian(&case, &f);
            let points = rigid::contact_points(&case, &robot);
            let nc = 3 * cfg.stance_legs.len();
            let mut jc = DMatrix::zeros(nc, nv);
            let mut j = DMatrix::zeros(3, nv);
            for (i, &leg) in cfg.stance_legs.iter().enumerate() {
                let body = model.frame(model.legs()[leg].foot_frame).body;
                dynamics::point_jacobian(model, &f.dy, body, &points[i], &mut j);
                jc.rows_mut(3 * i, 3).copy_from(&j);
            }
            let n = nv + nc + 5;
            let mut kkt = DMatrix::zeros(n, n);
            kkt.view_mut((0, 0), (nv, nv)).copy_from(&h);
            kkt.view_mut((nv, 0), (nc, nv)).copy_from(&jc);
            kkt.view_mut((0, nv), (nv, nc)).copy_from(&jc.transpose());
            kkt.view_mut((nv + nc, 0), (5, nv)).copy_from(&js);
            kkt.view_mut((0, nv + nc), (nv, 5))
                .copy_from(&js.transpose());
            // Legs that neither stand nor manipulate hold still.
            let lu = kkt.lu();
            let mut jcom = DMatrix::zeros(3, nv);
            dynamics::com_jacobian(&f.ws, &f.dy, &mut jcom);
            for axis in 0..3 {
                let mut rhs = DVector::zeros(n);
                rhs[nv + nc + axis] = 1.0;
                let x = lu.solve(&rhs).expect("KKT regular");
                let dc = &jcom * x.rows(0, nv);
                for r in 0..2 {
                    assert!(
                        close(map[r][axis], dc[r], 1e-8),
                        "{}: map[{r}][{axis}] {} vs {}",
                        case.name,
                        map[r][axis],
                        dc[r]
                    );
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 30, "{checked}");
}

/// A contact the foot makes through its impedance (`Command::foot_contact`,
/// in the teleoperation its last estimate) is planned in the stance forces
/// and nowhere else: the motion torque is the same with and without it
/// (1e-9), the torques move the robot the same under the push (forward
/// dynamics, 1e-8: `tau_c` only moves internal forces), and the predicted
/// accelerations and stance forces are forward dynamics' with the push
/// (1e-8).
#[test]
fn a_known_contact_is_planned_in_the_stance_forces_only() {
    let mut rng = Rng::new(2020);
    let mut checked = 0;
    for case in cases() {
        if case.config.stance_legs.len() < 3 {
            continue;
        }
        let mut c = controller(&case, Settings::default());
        let (mut free, mut loaded) = (Output::new(&c), Output::new(&c));
        for trial in 0..12 {
            let robot = perturbed(&case, &mut rng);
            let mut cmd = random_command(&mut c, &robot, &mut rng);
            let s0 = c.update(&state(&robot), &cmd, &mut free);
            let push = random_vector(&mut rng, 30.0);
            cmd.foot_contact = push;
            let s1 = c.update(&state(&robot), &cmd, &mut loaded);
            if matches!(s0, Status::Singular(_)) {
                assert_eq!(s0, s1);
                continue;
            }
            let what = format!("{} {trial}", case.name);
            for (a, b) in free.motion_torque.iter().zip(&loaded.motion_torque) {
                assert!(close(*a, *b, 1e-9), "{what}: tau_m {a} vs {b}");
            }
            let on_foot = -push;
            let f0 = rigid::forward(&case, &case.config, &robot, &free.tau, &on_foot, None);
            let f1 = rigid::forward(&case, &case.config, &robot, &loaded.tau, &on_foot, None);
            for i in 0..f1.qdd.len() {
                assert!(close(f0.qdd[i], f1.qdd[i], 1e-8), "{what}: qdd {i}");
                assert!(
                    close(loaded.qdd[i], f1.qdd[i], 1e-8),
                    "{what}: predicted qdd {i}"
                );
            }
            for (i, &leg) in case.config.stance_legs.iter().enumerate() {
                for r in 0..3 {
                    let (p, w) = (loaded.contact_forces[leg][r], f1.lambda[i][r]);
                    assert!(close(p, w, 1e-8), "{what}: lambda {leg} {p} vs {w}");
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 20, "{checked}");
}

/// The controller and the FFP describe one set: holding a case at rest
/// while the foot pushes `f` (`Command::foot_force`) is feasible for `f`
/// at 0.95 of the FFP's boundary along each of 64 Fibonacci directions and
/// infeasible at 1.05, on ANYmal B and C; the full-body equilibrium with
/// the foot's load, `g - S^T tau - sum J_i^T lambda_i + J_0^T f = 0`, holds
/// to 1e-6 whenever it is feasible.
#[test]
fn the_controller_can_hold_exactly_the_forces_of_the_ffp() {
    use ffp::solver::{Method, report};
    let mut checked = 0;
    for stem in [
        "b17_roll_p02_LF",
        "b09_shift_LF_raise_fwd",
        "c01_nominal_LF",
    ] {
        let case = util::case(stem);
        let cfg = &case.config;
        let (sol, _) = util::solve(&case, Method::Lifted);
        let mut c = controller(&case, Settings::default());
        let robot = Robot::at_rest(&case);
        let hold = c.hold_command(&state(&robot)).unwrap();
        let mut out = Output::new(&c);
        for u in report::fibonacci_directions() {
            let Some(r) = report::ray_max(&sol.polytope, &u, sol.slack()) else {
                continue;
            };
            if r < 1.0 {
                continue;
            }
            for (scale, want) in [(0.95, Status::Ok), (1.05, Status::Infeasible)] {
                let mut cmd = hold;
                cmd.foot_force = Vector3::from(u) * (scale * r);
                let status = c.update(&state(&robot), &cmd, &mut out);
                assert_eq!(status, want, "{stem}: {u:?} at {scale} of {r} N");
                if status == Status::Ok {
                    let f = rigid::forward(&case, cfg, &robot, &out.tau, &-cmd.foot_force, None);
                    assert!(f.qdd.amax() <= 1e-8, "{stem}: {u:?} qdd {}", f.qdd.amax());
                    let res = equilibrium_residual(&case, &robot, &out, &cmd.foot_force);
                    assert!(res <= 1e-6, "{stem}: {u:?} residual {res}");
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 300, "{checked}");
}

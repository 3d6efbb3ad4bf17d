//! The scaffold experiment with contact physics (issue #19, item 4; the
//! paper's Sec. IV-E, Fig. 7-10): a rigid wall in front of the manipulating
//! foot, the scripted operator of `ffp teleop` on a 100 Hz device, the
//! whole-body controller of `ffp-control` at 400 Hz on MuJoCo's measured
//! state, tracking the foot offset the device commands, and the haptic
//! bound of `ffp-lookup` fed by an FFP solved online (every device cycle,
//! at the measured configuration).
//!
//! The foot presses on the wall through its impedance: the contact force
//! is what MuJoCo's contact makes of it (the "sensor" of the paper's
//! Fig. 4), the controller's estimate is eq. 13's `K e`, which is also what
//! the device renders (gripper pressed) and what the controller plans its
//! stance forces with (`Command::foot_contact`). Without the bound nothing
//! stops the operator: the contact force leaves the FFP and a stance foot
//! slips (or the robot tips). With it the device's walls keep the command
//! within `s * FFP`.
//!
//! The manipulating foot's sphere is placed so that its point facing the
//! wall is ffp's contact point (the FOOT frame origin), as the stance
//! spheres are placed on their ground: the force acts where the FFP puts it.
//! The CoM bound stays off, as in `ffp teleop`: the experiment is about
//! the force bound.

use std::time::Instant;

use ffp::kinematics::{self, Workspace};
use ffp::solver::{self, Method, Solution, report};
use ffp::teleop::{self as replay, Operator, Scenario};
use ffp::tolerance::Tolerances;
use ffp::{Case, Config};
use ffp_control::{Controller, Output, Settings, State, Status};
use ffp_lookup::bound::{self, Bound, ForcePolytope, Input, MAX_FEET, Source};
use nalgebra::Vector3;

use crate::mjcf::{Physics, Wall};
use crate::stance::{Failure, StanceWatch};
use crate::world::{World, WorldError};

/// The run's settings beyond the operator's scenario and the bound's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setup {
    /// The operator (push direction = wall normal, hand speed, rates,
    /// duration; `wall_distance` 0: touching).
    pub scenario: Scenario,
    /// The haptic bound (its `stiffness` is the controller's foot `K`).
    pub bound: bound::Settings,
    /// Physics step (s). Default 0.5 ms: 5 steps per 400 Hz cycle.
    pub timestep: f64,
    /// Fraction of each stance foot's (and the wall's) friction
    /// coefficient the controller and the bound plan with. Default 0.98:
    /// closer to 1 than the boundary test's 0.95, because here the QP is
    /// re-planned with the measured push every cycle and should turn
    /// infeasible where the FFP ends, not 5% before it (its relaxed
    /// answer then slips a foot early); at 1.0 a lightly loaded foot
    /// planned on its pyramid's edge slips at the first disturbance.
    pub friction_margin: f64,
    /// Friction between the foot and the wall (sticking, as a scaffold's
    /// bar under a rubber foot).
    pub wall_mu: f64,
    /// Whether the bound adds the wall's friction pyramid (inscribed,
    /// `config.pyramid_faces` faces, at `friction_margin` of `wall_mu`) to
    /// the FFP's rows (the paper's "constraints on the contact force in
    /// manipulation ... can be added at this stage"): without it, the
    /// bound can guide the force along the FFP's surface to where the foot
    /// slides on the wall. The run is judged against the FFP alone.
    pub wall_cone: bool,
    /// Whether the controller plans its stance forces with its last force
    /// estimate (`Command::foot_contact`).
    pub plan_contact: bool,
    /// Tangential slip that counts as slipping (m).
    pub slip: f64,
    /// Rise off the ground that counts as lifting (m).
    pub lift: f64,
    /// Base rotation that counts as tipping (rad).
    pub tip_angle: f64,
    /// How long the run goes on after a failure (s); the paper's robot
    /// stopped on detecting the slip.
    pub after_failure: f64,
}

impl Default for Setup {
    fn default() -> Self {
        Setup {
            scenario: Scenario {
                duration: 12.0,
                ..Scenario::default()
            },
            bound: bound::Settings {
                scaling: 8.0,
                ..bound::Settings::default()
            },
            timestep: 5e-4,
            friction_margin: 0.98,
            wall_mu: 1.0,
            wall_cone: true,
            plan_contact: true,
            slip: 0.005,
            lift: 0.002,
            tip_angle: 0.35,
            after_failure: 1.0,
        }
    }
}

/// One sample, at the control rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Joystick position (m, device).
    pub joystick: [f64; 3],
    /// Foot offset commanded (m, world).
    pub command: [f64; 3],
    /// Force the foot applies to the wall, from MuJoCo's contact (N, world).
    pub force: [f64; 3],
    /// The controller's estimate of it (eq. 13, `K e`, 5 N dead band).
    pub estimate: [f64; 3],
    /// `max_k a_k . f / b_k` of `force` in the current FFP.
    pub ratio: f64,
    /// Largest stance-foot slip so far (mm).
    pub slip_mm: f64,
    /// Device force rendered (N, device).
    pub device_force: [f64; 3],
    /// The controller's status this cycle.
    pub status: Status,
}

/// One run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Whether the bound was on.
    pub bounded: bool,
    /// The samples.
    pub samples: Vec<Sample>,
    /// First time the simulated contact force left the FFP (s).
    pub crossed_at: Option<f64>,
    /// The facet it crossed (normal, offset) and what ffp says limits it.
    pub crossed: Option<([f64; 3], f64, String)>,
    /// First time a stance foot slipped (or lifted, or the robot tipped).
    pub failed_at: Option<f64>,
    /// What failed: "slipped", "lifted", "tipped".
    pub failure: Option<&'static str>,
    /// The stance foot that slipped or lifted.
    pub foot: Option<String>,
    /// Largest `a_k . f / b_k` of the simulated force over the run.
    pub max_force_ratio: f64,
    /// Largest stance-foot slip (mm).
    pub max_slip_mm: f64,
    /// First control cycle whose QP was infeasible (s).
    pub infeasible_at: Option<f64>,
    /// Online FFP solves, and how many failed or were empty (the last good
    /// FFP stays in use).
    pub solves: usize,
    /// See `solves`.
    pub solve_failures: usize,
    /// The FFP's extent along the push at the start (N).
    pub limit_along_push: f64,
    /// Simulated time (s) and the wall time it took (s).
    pub simulated: f64,
    /// See `simulated`.
    pub wall_time: f64,
}

/// The wall's inscribed friction pyramid as rows `a . f <= 0` on the force
/// the foot applies along `push`: `t_k . f <= mu cos(pi / N) (u . f)`.
fn wall_pyramid(push: &Vector3<f64>, mu: f64, faces: usize) -> Vec<[f64; 3]> {
    let faces = faces.max(3);
    let m = mu * (std::f64::consts::PI / faces as f64).cos();
    let e1 = push
        .cross(&Vector3::z())
        .try_normalize(1e-9)
        .unwrap_or_else(|| push.cross(&Vector3::x()).normalize());
    let e2 = push.cross(&e1);
    (0..faces)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / faces as f64;
            let n = (e1 * a.cos() + e2 * a.sin() - push * m).normalize();
            [n.x, n.y, n.z]
        })
        .collect()
}

/// The case's configuration with the manipulating foot facing the wall
/// (its contact normal the wall's), and the wall.
fn facing_wall(case: &Case, setup: &Setup) -> Result<(Case, Wall, Vector3<f64>), String> {
    let p = Vector3::from(setup.scenario.push);
    let n = p.norm();
    if !(n.is_finite() && n > 0.0) {
        return Err("the push direction must be a non-zero vector".into());
    }
    let push = p / n;
    let mut case = case.clone();
    let manip = case.config.manip_leg;
    case.config.contact_normals[manip] = -push;
    let mut ws = Workspace::new(&case.model);
    let cfg = &case.config;
    kinematics::forward_kinematics(&case.model, &mut ws, &cfg.world_from_base, &cfg.q);
    let contact = kinematics::contact_point(&case.model, &ws, manip, &-push, cfg.foot_radius);
    let wall = Wall {
        point: contact + push * setup.scenario.wall_distance,
        normal: -push,
        mu: setup.wall_mu,
    };
    Ok((case, wall, push))
}

/// The FFP at a configuration; `None` when the solve fails or it is empty.
fn solve(case: &Case, ws: &mut Workspace, cfg: &Config, tol: &Tolerances) -> Option<Solution> {
    solver::solve(&case.model, ws, cfg, Method::Lifted, tol)
        .ok()
        .filter(|s| !s.polytope.is_empty())
}

/// Run the experiment once, with the bound on or off.
pub fn run(case: &Case, setup: &Setup, bounded: bool) -> Result<Run, String> {
    let clock = Instant::now();
    let (case, wall, push) = facing_wall(case, setup)?;
    let (model, cfg) = (&case.model, &case.config);
    let sc = &setup.scenario;
    let physics = Physics {
        timestep: setup.timestep,
        ..Physics::default()
    };
    let err = |e: WorldError| e.to_string();
    let mut world = World::with_wall(&case, &physics, &wall).map_err(err)?;
    let manip_geom = world.foot_geom_id(cfg.manip_leg).map_err(err)?;
    let dt = setup.timestep;
    let per_control = ((1.0 / sc.control_hz) / dt).round().max(1.0) as usize;
    let per_device = ((1.0 / sc.device_hz) / dt).round().max(1.0) as usize;
    let settings = Settings {
        foot_stiffness: setup.bound.stiffness,
        period: per_control as f64 * dt,
        ..Settings::default()
    };
    let mut planned = cfg.clone();
    for mu in planned.mu.iter_mut() {
        *mu *= setup.friction_margin;
    }
    let mut ctl = Controller::new(model, &planned, settings).map_err(|e| e.to_string())?;
    let mut out = Output::new(&ctl);
    let (pose0, q0, v0) = world.state();
    let st0 = State {
        world_from_base: pose0,
        q: &q0,
        v: &v0,
    };
    let mut cmd = ctl
        .hold_command(&st0)
        .ok_or("the case is not a valid controller state")?;
    let foot0 = cmd.foot_position;

    let tol = Tolerances::default();
    let mut ws = Workspace::new(model);
    let first = solve(&case, &mut ws, cfg, &tol).ok_or("the FFP of the case is empty or failed")?;
    let limit_along_push =
        report::ray_max(&first.polytope, &[push.x, push.y, push.z], first.slack()).unwrap_or(0.0);
    let cone = if setup.wall_cone {
        wall_pyramid(
            &push,
            setup.wall_mu * setup.friction_margin,
            cfg.pyramid_faces,
        )
    } else {
        Vec::new()
    };
    let bounded_by = |p: &ffp::polytope::Polytope| -> Result<ForcePolytope, String> {
        let mut b = replay::force_polytope(p)?;
        for a in &cone {
            b.push(*a, 0.0)
                .map_err(|e| format!("the FFP and the wall do not fit the bound: {e:?}"))?;
        }
        Ok(b)
    };
    let mut poly = bounded_by(&first.polytope)?;
    let mut ffp = first.polytope;
    let empty = ForcePolytope::default();
    let mut bound = Bound::new(setup.bound);
    let mut bout = bound::Output::default();
    let mut hand = Operator::new(sc, &setup.bound);
    let mut device_force = [0.0; 3];
    let mut offset = [0.0; 3];

    kinematics::forward_kinematics(model, &mut ws, &pose0, &q0);
    let mut watch = StanceWatch::new(&world, &ws).map_err(err)?;
    let steps = (sc.duration / dt).round() as usize;
    let mut run = Run {
        bounded,
        samples: Vec::with_capacity(steps / per_control + 1),
        crossed_at: None,
        crossed: None,
        failed_at: None,
        failure: None,
        foot: None,
        max_force_ratio: f64::NEG_INFINITY,
        max_slip_mm: 0.0,
        infeasible_at: None,
        solves: 1,
        solve_failures: 0,
        limit_along_push,
        simulated: 0.0,
        wall_time: 0.0,
    };
    let mut solve_cfg = cfg.clone();
    let mut status = Status::Ok;
    for step in 0..steps {
        let t = step as f64 * dt;
        if run.failed_at.is_some_and(|f| t > f + setup.after_failure) {
            break;
        }
        let (pose, q, v) = world.state();
        let state = State {
            world_from_base: pose,
            q: &q,
            v: &v,
        };
        if step % per_device == 0 {
            // The FFP at the measured configuration, then the device cycle.
            if step > 0 {
                solve_cfg.world_from_base = pose;
                solve_cfg.q.copy_from_slice(&q);
                run.solves += 1;
                match solve(&case, &mut ws, &solve_cfg, &tol)
                    .map(|s| bounded_by(&s.polytope).map(|b| (s.polytope, b)))
                {
                    Some(Ok((p, b))) => (ffp, poly) = (p, b),
                    _ => run.solve_failures += 1,
                }
            }
            hand.advance(t, per_device as f64 * dt, &device_force);
            let e = out.foot_error;
            let inp = Input {
                position: hand.position,
                velocity: hand.velocity,
                gripper: true,
                source: Source::Polytope(if bounded { &poly } else { &empty }),
                // The bound's e_s is x_d - x: the force is K e_s.
                foot_error: [-e[0], -e[1], -e[2]],
                com: [0.0; 2],
                com_map: [[0.0; 3]; 2],
                feet: [[0.0; 2]; MAX_FEET],
                n_feet: 0,
            };
            let ok = bound.update(&inp, &mut bout) == bound::Status::Ok;
            offset = if ok { bout.foot_offset } else { [0.0; 3] };
            device_force = if ok { bout.device_force } else { [0.0; 3] };
        }
        if step % per_control == 0 {
            cmd.foot_position = foot0 + Vector3::from(offset);
            if setup.plan_contact {
                cmd.foot_contact = out.estimated_force;
            }
            status = ctl.update(&state, &cmd, &mut out);
            match status {
                Status::Ok | Status::Infeasible | Status::IterationLimit => {}
                other => return Err(format!("the controller stopped at t = {t:.3} s: {other:?}")),
            }
            if status != Status::Ok && run.infeasible_at.is_none() {
                run.infeasible_at = Some(t);
            }
            world.set_torques(&out.tau);
        }
        world.step();

        // After the step: the contact force and the stance feet.
        let (pose, q, _) = world.state();
        kinematics::forward_kinematics(model, &mut ws, &pose, &q);
        let failure = watch.check(&world, &ws, setup.slip, setup.lift);
        let turned = (pose.rotation * pose0.rotation.inverse()).angle() > setup.tip_angle;
        if run.failed_at.is_none() {
            if let Some((f, leg)) = failure {
                run.failed_at = Some(t + dt);
                run.failure = Some(match f {
                    Failure::Slipped => "slipped",
                    Failure::Lifted => "lifted",
                });
                run.foot = Some(model.legs()[leg].name.clone());
            } else if turned {
                run.failed_at = Some(t + dt);
                run.failure = Some("tipped");
            }
        }
        if (step + 1) % per_control == 0 {
            // What the foot's sphere exerts on the wall.
            let f = world.contact_force_of(manip_geom);
            let f = [f.x, f.y, f.z];
            let (margin, facet, ratio) = replay::margin_of(&ffp, &f);
            run.max_force_ratio = run.max_force_ratio.max(ratio);
            if margin < 0.0 && run.crossed_at.is_none() {
                run.crossed_at = Some(t + dt);
                let a = ffp.h.normal(facet);
                let a3 = [a[0], a[1], a[2]];
                let why = replay::cause(model, &solve_cfg, a, &tol).unwrap_or_default();
                run.crossed = Some((a3, ffp.h.offset(facet), why));
            }
            run.samples.push(Sample {
                t: t + dt,
                joystick: hand.position,
                command: offset,
                force: f,
                estimate: out.estimated_force.into(),
                ratio,
                slip_mm: watch.max_slip * 1e3,
                device_force,
                status,
            });
        }
        run.simulated = t + dt;
    }
    run.max_slip_mm = watch.max_slip * 1e3;
    run.wall_time = clock.elapsed().as_secs_f64();
    Ok(run)
}

/// Every control sample of `runs` as CSV, one row each.
pub fn csv(runs: &[Run]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "bound,t_s,joy_x_m,joy_y_m,joy_z_m,cmd_x_m,cmd_y_m,cmd_z_m,force_x_n,force_y_n,force_z_n,est_x_n,est_y_n,est_z_n,ffp_ratio,slip_mm,device_x_n,device_y_n,device_z_n,controller\n",
    );
    for r in runs {
        let name = if r.bounded { "on" } else { "off" };
        for x in &r.samples {
            let _ = write!(s, "{name},{:.4}", x.t);
            for v in [x.joystick, x.command] {
                for c in v {
                    let _ = write!(s, ",{c:.6}");
                }
            }
            for v in [x.force, x.estimate] {
                for c in v {
                    let _ = write!(s, ",{c:.4}");
                }
            }
            let _ = write!(s, ",{:.5},{:.4}", x.ratio, x.slip_mm);
            for c in x.device_force {
                let _ = write!(s, ",{c:.4}");
            }
            let _ = writeln!(s, ",{:?}", x.status);
        }
    }
    s
}

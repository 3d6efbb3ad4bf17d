//! The FFP's boundary against contact physics (issue #19, item 3): push the
//! manipulating foot on the world with `f = s r(u) u`, `r(u)` the FFP's
//! extent along `u`, and see whether MuJoCo's robot holds it.
//!
//! One run: the robot stands in the case's configuration; 0.5 s to settle,
//! a 0.5 s ramp of `f`, 2 s of hold. MuJoCo applies the world's reaction
//! `-f` at the foot's contact point (a point fixed on the foot body); the
//! whole-body controller of `ffp-control` knows `f` (`Command::foot_force`:
//! the QP of eq. 16 with `lambda_0 = -f`, re-solved every cycle as the force
//! ramps) at the starting configuration; its torques are the feedforward
//! of a joint PD that holds the starting posture (`Protocol::kp`, `kd`),
//! as a robot holding still would run it. The first
//! failure ends the run: a stance foot moving more than 5 mm along the
//! ground (`slipped`), a stance foot more than 2 mm off it (`lifted`; a
//! lightly loaded foot losing contact for an instant is not yet lifted),
//! the base turned by more than 0.35 rad or 10 cm lower (`tipped`), a motor
//! at its limit while the foot gives way by more than 2 cm (`saturated`).

use ffp::kinematics::{self, Workspace};
use ffp::solver::{self, Method, report};
use ffp::tolerance::Tolerances;
use ffp::{Case, Config};
use ffp_control::{Controller, Output, Settings, State, Status};
use nalgebra::{Point3, Vector3};

use crate::stance::{Failure, StanceWatch};
use crate::world::{World, WorldError};

/// The most friction-pyramid faces the controller plans with.
pub const PLANNED_FACES_MAX: usize = 16;

/// What happened in one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Nothing failed.
    Held,
    /// A stance foot slid more than the slip threshold.
    Slipped,
    /// A stance foot lost contact.
    Lifted,
    /// The base turned or dropped.
    Tipped,
    /// A motor saturated and the foot gave way.
    Saturated,
}

impl Outcome {
    /// The JSON name.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Held => "held",
            Outcome::Slipped => "slipped",
            Outcome::Lifted => "lifted",
            Outcome::Tipped => "tipped",
            Outcome::Saturated => "saturated",
        }
    }
}

/// The schedule and thresholds of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Protocol {
    /// Settling time before the ramp (s).
    pub settle: f64,
    /// Ramp time (s).
    pub ramp: f64,
    /// Hold time (s).
    pub hold: f64,
    /// Control rate (Hz; the paper's 400).
    pub control_hz: f64,
    /// Tangential slip that counts as slipping (m).
    pub slip: f64,
    /// Height a stance foot may rise off the ground (m).
    pub lift: f64,
    /// Base rotation that counts as tipping (rad).
    pub tip_angle: f64,
    /// Base drop that counts as tipping (m).
    pub tip_drop: f64,
    /// Foot displacement that counts as giving way (m).
    pub give: f64,
    /// Joint PD stiffness around the starting posture (Nm/rad).
    pub kp: f64,
    /// Joint PD damping (Nm s/rad).
    pub kd: f64,
    /// The fraction of each foot's friction coefficient the controller
    /// plans with. The inscribed pyramid's edges touch MuJoCo's circular
    /// cone, and a least-torque distribution sits on them: a foot planned
    /// exactly at its limit slips at the first disturbance, though the
    /// force itself is feasible with room to spare.
    pub friction_margin: f64,
}

impl Default for Protocol {
    fn default() -> Self {
        Protocol {
            settle: 0.5,
            ramp: 0.5,
            hold: 2.0,
            control_hz: 400.0,
            slip: 0.005,
            lift: 0.002,
            tip_angle: 0.35,
            tip_drop: 0.10,
            give: 0.02,
            kp: 600.0,
            kd: 5.0,
            friction_margin: 0.95,
        }
    }
}

/// One run's result.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// The outcome.
    pub outcome: Outcome,
    /// The stance foot that slipped or lifted (leg name).
    pub foot: Option<String>,
    /// Largest tangential slip of any stance foot (mm).
    pub max_slip_mm: f64,
    /// When the failure happened (s from the start).
    pub at: Option<f64>,
}

/// Push `f` (N, world, the force the foot applies) in `world` by `protocol`.
pub fn push(
    world: &mut World,
    f: &Vector3<f64>,
    protocol: &Protocol,
) -> Result<RunResult, WorldError> {
    let case = world.case.clone();
    let (model, cfg) = (&case.model, &case.config);
    let timestep = world.data.model().ffi().opt.timestep;
    let per_control = ((1.0 / protocol.control_hz) / timestep).round().max(1.0) as usize;
    let settings = Settings {
        period: per_control as f64 * timestep,
        ..Settings::default()
    };
    let mut planned = cfg.clone();
    for mu in planned.mu.iter_mut() {
        *mu *= protocol.friction_margin;
    }
    // The controller's QP holds at most 96 rows: 16 faces per foot (within
    // 2% of the circular cone) where the FFP is asked for more.
    planned.pyramid_faces = planned.pyramid_faces.min(PLANNED_FACES_MAX);
    let mut ctl = Controller::new(model, &planned, settings)
        .map_err(|e| WorldError::Compile(e.to_string()))?;
    let mut out = Output::new(&ctl);
    let (pose0, q0, v0) = world.state();
    let st = State {
        world_from_base: pose0,
        q: &q0,
        v: &v0,
    };
    let mut cmd = ctl
        .hold_command(&st)
        .ok_or_else(|| WorldError::Compile("the case is not a valid controller state".into()))?;
    // The manipulating foot's contact point, fixed on its body.
    let mut ws = Workspace::new(model);
    kinematics::forward_kinematics(model, &mut ws, &pose0, &q0);
    let manip = cfg.manip_leg;
    let manip_body = model.frame(model.legs()[manip].foot_frame).body;
    let p0 = kinematics::contact_point(
        model,
        &ws,
        manip,
        &cfg.contact_normals[manip],
        cfg.foot_radius,
    );
    let local = ws.world_from_body[manip_body].inverse_transform_point(&Point3::from(p0));
    let mut watch = StanceWatch::new(world, &ws)?;
    let total = protocol.settle + protocol.ramp + protocol.hold;
    let steps = (total / timestep).round() as usize;
    let mut tau = vec![0.0; model.nq()];
    let limits = cfg.torque_limits.clone();
    for step in 0..steps {
        let t = step as f64 * timestep;
        let ramp = ((t - protocol.settle) / protocol.ramp).clamp(0.0, 1.0);
        let load = f * ramp;
        let (pose, q, v) = world.state();
        kinematics::forward_kinematics(model, &mut ws, &pose, &q);
        if step % per_control == 0 {
            cmd.foot_force = load;
            // The hold of the starting configuration with this load: the
            // feedforward; the PD keeps the posture.
            let status = ctl.update(&st, &cmd, &mut out);
            if !matches!(status, Status::Ok | Status::Infeasible) {
                return Ok(RunResult {
                    outcome: Outcome::Tipped,
                    foot: None,
                    max_slip_mm: watch.max_slip * 1e3,
                    at: Some(t),
                });
            }
            for k in 0..tau.len() {
                tau[k] = out.tau[k] + protocol.kp * (q0[k] - q[k]) - protocol.kd * v[6 + k];
            }
            world.set_torques(&tau);
        }
        // The world's reaction on the foot's contact point.
        let p = (ws.world_from_body[manip_body] * local).coords;
        world.apply_point_force(manip_body, &p, &-load);
        world.step();
        // Checks after the step.
        let (pose, q, _) = world.state();
        kinematics::forward_kinematics(model, &mut ws, &pose, &q);
        if let Some((failure, leg)) = watch.check(world, &ws, protocol.slip, protocol.lift) {
            let outcome = match failure {
                Failure::Slipped => Outcome::Slipped,
                Failure::Lifted => Outcome::Lifted,
            };
            let name = model.legs()[leg].name.clone();
            return Ok(fail(outcome, Some(name), watch.max_slip, t));
        }
        let turn = (pose.rotation * pose0.rotation.inverse()).angle();
        let drop = pose0.translation.vector.z - pose.translation.vector.z;
        if turn > protocol.tip_angle || drop > protocol.tip_drop {
            return Ok(fail(Outcome::Tipped, None, watch.max_slip, t));
        }
        let give = ((ws.world_from_body[manip_body] * local).coords - p0).norm();
        let saturated = tau
            .iter()
            .zip(&limits)
            .any(|(t, [lo, hi])| *t <= *lo || *t >= *hi);
        if saturated && give > protocol.give {
            return Ok(fail(Outcome::Saturated, None, watch.max_slip, t));
        }
    }
    Ok(RunResult {
        outcome: Outcome::Held,
        foot: None,
        max_slip_mm: watch.max_slip * 1e3,
        at: None,
    })
}

fn fail(outcome: Outcome, foot: Option<String>, slip: f64, t: f64) -> RunResult {
    RunResult {
        outcome,
        foot,
        max_slip_mm: slip * 1e3,
        at: Some(t),
    }
}

/// The FFP's extent along `u` and what binds there, for one case.
pub struct Boundary {
    /// The solution.
    pub solution: solver::Solution,
    tol: Tolerances,
}

impl Boundary {
    /// Solve the case's FFP.
    pub fn new(case: &Case) -> Result<Boundary, String> {
        let tol = Tolerances::default();
        let mut ws = Workspace::new(&case.model);
        let solution = solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol)
            .map_err(|e| e.to_string())?;
        Ok(Boundary { solution, tol })
    }

    /// `r(u) = max { t : t u in FFP }`.
    pub fn ray(&self, u: &[f64; 3]) -> Option<f64> {
        report::ray_max(&self.solution.polytope, u, self.solution.slack())
    }

    /// Which limit bounds the ray along `u` in `case` (whose pyramids may
    /// differ from this FFP's: the relaxed solves are far cheaper with the
    /// case's own): relax each stance foot's
    /// friction, then each leg's torque limits, and see which relaxation
    /// lengthens the ray; none: a stance foot's normal force reaching zero
    /// (the robot would lift a foot and tip).
    pub fn binding(&self, case: &Case, u: &[f64; 3]) -> String {
        let (model, cfg) = (&case.model, &case.config);
        let mut ws = Workspace::new(model);
        let ray = |c: &Config, ws: &mut Workspace| {
            solver::solve(model, ws, c, Method::Lifted, &self.tol)
                .ok()
                .and_then(|s| report::ray_max(&s.polytope, u, s.slack()))
        };
        let Some(r0) = ray(cfg, &mut ws) else {
            return "empty".into();
        };
        let longer = |r: Option<f64>| r.is_none_or(|r| r > r0 * (1.0 + 1e-3) + 1e-6);
        let mut found = Vec::new();
        for &l in &cfg.stance_legs {
            let mut c = cfg.clone();
            c.mu[l] = 1e3;
            if longer(ray(&c, &mut ws)) {
                found.push(format!("friction {}", model.legs()[l].name));
            }
        }
        for leg in model.legs() {
            let mut c = cfg.clone();
            for &j in &leg.joints {
                c.torque_limits[j][0] *= 100.0;
                c.torque_limits[j][1] *= 100.0;
            }
            if longer(ray(&c, &mut ws)) {
                found.push(format!("torque {}", leg.name));
            }
        }
        if found.is_empty() {
            "unilateral (a stance foot unloads)".into()
        } else {
            found.join(", ")
        }
    }
}

/// Whether a failure is the kind the binding limit predicts: friction ->
/// slipped, torque -> saturated, a stance foot unloading -> lifted or
/// tipped.
pub fn agrees(outcome: Outcome, binding: &str) -> bool {
    match outcome {
        Outcome::Held => false,
        Outcome::Slipped => binding.contains("friction"),
        Outcome::Saturated => binding.contains("torque"),
        Outcome::Lifted | Outcome::Tipped => binding.starts_with("unilateral"),
    }
}

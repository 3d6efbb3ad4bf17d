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

use ffp::Case;
use ffp::kinematics::{self, Workspace};
use ffp::solver::{self, Method, report};
use ffp::tolerance::Tolerances;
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
    case: Case,
    tol: Tolerances,
}

impl Boundary {
    /// Solve the case's FFP.
    pub fn new(case: &Case) -> Result<Boundary, String> {
        let tol = Tolerances::default();
        let mut ws = Workspace::new(&case.model);
        let solution = solver::solve(&case.model, &mut ws, &case.config, Method::Lifted, &tol)
            .map_err(|e| e.to_string())?;
        Ok(Boundary {
            solution,
            case: case.clone(),
            tol,
        })
    }

    /// `r(u) = max { t : t u in FFP }`.
    pub fn ray(&self, u: &[f64; 3]) -> Option<f64> {
        report::ray_max(&self.solution.polytope, u, self.solution.slack())
    }

    /// Which limits bound the ray along `u`: the support LP's binding
    /// limits ([`ffp::solver::limits::limits_along`]) along the normal of
    /// the facet the ray leaves through, read physically
    /// ([`ffp::solver::limits::Effect`]): "friction RF" (the foot slips),
    /// "unilateral RH" (it unloads: the robot lifts it and tips), "torque
    /// LF_HFE lower". "empty" or "unknown: why" when there is no answer.
    pub fn binding(&self, u: &[f64; 3]) -> String {
        use ffp::solver::limits::{Effect, limits_of};
        let (model, cfg) = (&self.case.model, &self.case.config);
        let p = &self.solution.polytope;
        if p.is_empty() {
            return "empty".into();
        }
        // The facet the ray leaves through: the least b / (a . u) over
        // facets facing u.
        let exit =
            p.h.rows()
                .filter(|(a, _)| a[0] * u[0] + a[1] * u[1] + a[2] * u[2] > 1e-12)
                .map(|(a, b)| {
                    (
                        [a[0], a[1], a[2]],
                        b / (a[0] * u[0] + a[1] * u[1] + a[2] * u[2]),
                    )
                })
                .min_by(|x, y| x.1.total_cmp(&y.1));
        let Some((a, _)) = exit else {
            return "unknown: the ray along u leaves through no facet".into();
        };
        let limits = match limits_of(model, cfg, &a, &self.tol) {
            Ok(l) => l,
            Err(e) => return format!("unknown: {e}"),
        };
        let leg = |l: usize| model.leg_name(l).unwrap_or("?");
        limits
            .effects
            .iter()
            .map(|e| match *e {
                Effect::Slips { leg: l } => format!("friction {}", leg(l)),
                Effect::Unloads { leg: l } => format!("unilateral {}", leg(l)),
                Effect::Torque {
                    leg: l,
                    joint,
                    upper,
                } => format!(
                    "torque {} {}",
                    model.leg_joint_name(l, joint).unwrap_or("?"),
                    if upper { "upper" } else { "lower" }
                ),
                Effect::Halfspace { index } => format!("half-space {index}"),
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Whether a failure is the kind the binding limits predict: friction ->
/// slipped, torque -> saturated, a stance foot unloading ("unilateral") ->
/// lifted or tipped.
pub fn agrees(outcome: Outcome, binding: &str) -> bool {
    match outcome {
        Outcome::Held => false,
        Outcome::Slipped => binding.contains("friction"),
        Outcome::Saturated => binding.contains("torque"),
        Outcome::Lifted | Outcome::Tipped => binding.contains("unilateral"),
    }
}

/// [`agrees`], and the foot that failed is one the binding limits name:
/// a foot that slipped is under "friction", one that lifted under
/// "unilateral" (a tipped or saturated run has no foot to match).
pub fn agrees_at(outcome: Outcome, foot: Option<&str>, binding: &str) -> bool {
    let named = |kind: &str| {
        foot.is_some_and(|f| {
            binding
                .split(", ")
                .any(|part| part.strip_prefix(kind).is_some_and(|rest| rest.trim() == f))
        })
    };
    agrees(outcome, binding)
        && match outcome {
            Outcome::Slipped => named("friction "),
            Outcome::Lifted => named("unilateral "),
            _ => true,
        }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failure_agrees_at_a_foot_only_when_the_limits_name_that_foot() {
        let b = "friction RF, unilateral RH, torque LF_HFE lower";
        assert!(agrees_at(Outcome::Slipped, Some("RF"), b));
        assert!(!agrees_at(Outcome::Slipped, Some("RH"), b));
        assert!(agrees_at(Outcome::Lifted, Some("RH"), b));
        assert!(!agrees_at(Outcome::Lifted, Some("RF"), b));
        assert!(!agrees_at(Outcome::Lifted, None, b));
        assert!(agrees_at(Outcome::Tipped, None, b));
        assert!(agrees_at(Outcome::Saturated, None, b));
        assert!(!agrees_at(Outcome::Held, None, b));
        // A leg name is matched whole, not as a prefix.
        assert!(!agrees_at(Outcome::Slipped, Some("R"), "friction RF"));
        assert!(!agrees(Outcome::Saturated, "friction RF"));
    }
}

//! The paper's hierarchical whole-body controller (Sec. II, eqs. 7-16),
//! one update per control cycle. With the stance feet held
//! (`J_c qdd + Jdot_c v = 0`), each update
//! 1. splits the dynamics into motion and constraint space
//!    (`projection`: `P`, `Pdot v`, `M_c`),
//! 2. runs the foot and base impedances in the motion space, the base in
//!    the foot's null space (`impedance`, eqs. 9-10),
//! 3. finds the motion torque, the accelerations, the contact forces and
//!    the least constraint torque within torque limits and friction
//!    pyramids (`constraint`, eqs. 14-16),
//! 4. estimates the force on the foot (`estimate`, eq. 13) and the
//!    CoM's response to the foot command (`com_map`).
//!
//! Everything is preallocated by [`Controller::new`]; [`Controller::update`]
//! allocates nothing and does not panic on any input (a wrong length or a
//! non-finite number is [`Status::BadInput`]).

use ffp::dynamics::{self, Dynamics};
use ffp::kinematics::{self, Workspace};
use ffp::robot::Model;
use ffp::{Config, friction};
use nalgebra::{Vector3, Vector6};

use crate::buffers::{self, Buffers};
use crate::constraint::{self, Limits, Solvers};
use crate::interface::{Command, FOOT_ROWS, Output, Singularity, State, Status, command_ok};
use crate::qp::{self, Qp};
use crate::settings::Settings;
use crate::{com_map, estimate, impedance, projection};

/// What cannot be controlled at all (found once, by [`Controller::new`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SetupError {
    /// The configuration has no stance legs.
    NoStance,
    /// The QP would need more rows or variables than [`crate::qp`] holds.
    TooLarge {
        /// Rows needed.
        rows: usize,
        /// Variables needed.
        vars: usize,
    },
    /// The model and the configuration disagree in size.
    Mismatch,
    /// [`Settings::valid`] is false.
    BadSettings,
}

impl std::fmt::Display for SetupError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SetupError::NoStance => write!(f, "the configuration has no stance legs"),
            SetupError::TooLarge { rows, vars } => write!(
                f,
                "the constraint QP would need {rows} rows and {vars} variables \
                 (at most {} and {})",
                qp::MAX_ROWS,
                qp::MAX_VARS
            ),
            SetupError::Mismatch => write!(f, "the configuration does not fit the model"),
            SetupError::BadSettings => write!(f, "a controller setting is out of range"),
        }
    }
}

impl std::error::Error for SetupError {}

/// The controller for one robot, one manipulating leg and one stance set,
/// with every buffer an update needs.
#[derive(Debug, Clone)]
pub struct Controller {
    /// The gains (may be changed between updates; checked by each).
    pub settings: Settings,
    model: Model,
    manip: usize,
    stance: Vec<usize>,
    normals: Vec<Vector3<f64>>,
    radius: f64,
    torque_limits: Vec<[f64; 2]>,
    gravity: Vector3<f64>,
    /// Unit pyramid rows `a . lambda <= 0`, `faces + 1` per stance leg.
    pyramid: Vec<Vector3<f64>>,
    faces: usize,
    ws: Workspace,
    dy: Dynamics,
    b: Buffers,
    qp: Qp,
    relaxed: Qp,
    /// `e_d` of the last update, for the estimate's `e_dd`.
    last_rate: Option<[f64; FOOT_ROWS]>,
}

impl Controller {
    /// The controller for `model` in the roles, friction, contact normals,
    /// foot radius, torque limits and gravity of `config` (its pose and
    /// joint angles are not used: each update brings the measured state).
    pub fn new(model: &Model, config: &Config, settings: Settings) -> Result<Self, SetupError> {
        if !settings.valid() {
            return Err(SetupError::BadSettings);
        }
        let n = model.nq();
        let nl = model.legs().len();
        if config.torque_limits.len() != n
            || config.contact_normals.len() != nl
            || config.mu.len() != nl
            || config.manip_leg >= nl
            || config.stance_legs.iter().any(|&l| l >= nl)
        {
            return Err(SetupError::Mismatch);
        }
        let k = config.stance_legs.len();
        if k == 0 {
            return Err(SetupError::NoStance);
        }
        let r = buffers::max_internal(k);
        let rows = buffers::qp_rows(n, k, config.pyramid_faces) + 2;
        if rows > qp::MAX_ROWS || r + 2 > qp::MAX_VARS {
            return Err(SetupError::TooLarge { rows, vars: r + 2 });
        }
        let mut pyramid = Vec::with_capacity(k * (config.pyramid_faces + 1));
        for &leg in &config.stance_legs {
            let normal = config.contact_normals[leg];
            for a in friction::pyramid_rows(&normal, config.mu[leg], config.pyramid_faces) {
                pyramid.push(a.normalize());
            }
        }
        let b = Buffers::new(n, k, config.pyramid_faces);
        Ok(Controller {
            settings,
            model: model.clone(),
            manip: config.manip_leg,
            stance: config.stance_legs.clone(),
            normals: config.contact_normals.clone(),
            radius: config.foot_radius,
            torque_limits: config.torque_limits.clone(),
            gravity: config.gravity,
            pyramid,
            faces: config.pyramid_faces,
            ws: Workspace::new(model),
            dy: Dynamics::new(model),
            b,
            qp: Qp::new(),
            relaxed: Qp::new(),
            last_rate: None,
        })
    }

    /// The model.    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The stance legs (model leg indices).
    pub fn stance(&self) -> &[usize] {
        &self.stance
    }

    /// The manipulating leg.
    pub fn manipulating_leg(&self) -> usize {
        self.manip
    }

    /// The command that holds the robot where `state` has it: the foot and
    /// the base at their measured poses, at rest. `None` on a bad state.
    pub fn hold_command(&mut self, state: &State<'_>) -> Option<Command> {
        if !self.state_ok(state) {
            return None;
        }
        kinematics::forward_kinematics(&self.model, &mut self.ws, &state.world_from_base, state.q);
        let frame = self.model.legs()[self.manip].foot_frame;
        let f = self.model.frame(frame);
        let pose = self.ws.world_from_body[f.body] * f.body_from_frame;
        Some(Command {
            foot_position: pose.translation.vector,
            foot_velocity: Vector3::zeros(),
            foot_acceleration: Vector3::zeros(),
            foot_orientation: pose.rotation,
            foot_angular_velocity: Vector3::zeros(),
            foot_angular_acceleration: Vector3::zeros(),
            base_pose: state.world_from_base,
            base_velocity: Vector6::zeros(),
            base_acceleration: Vector6::zeros(),
            foot_force: Vector3::zeros(),
            foot_contact: Vector3::zeros(),
        })
    }

    /// Forget the last update's foot error rate (the next estimate's
    /// `e_dd` is 0), e.g. after a pause.
    pub fn reset(&mut self) {
        self.last_rate = None;
        self.qp = Qp::new();
    }

    fn state_ok(&self, s: &State<'_>) -> bool {
        let n = self.model.nq();
        let finite = |x: &[f64], bound: f64| x.iter().all(|v| v.is_finite() && v.abs() <= bound);
        let t = s.world_from_base.translation.vector;
        let r = s.world_from_base.rotation;
        s.q.len() == n
            && s.v.len() == n + 6
            && finite(s.q, ffp::config::limits::MAX_JOINT)
            && finite(s.v, ffp::config::limits::MAX_VELOCITY)
            && finite(t.as_slice(), ffp::config::limits::MAX_POSITION)
            && finite(r.coords.as_slice(), 2.0)
            && (r.coords.norm() - 1.0).abs() <= 1e-9
    }

    /// One control cycle: the torques for `command` in `state`, into `out`
    /// (made by [`Output::new`] for this controller).
    pub fn update(&mut self, state: &State<'_>, command: &Command, out: &mut Output) -> Status {
        let n = self.model.nq();
        if out.tau.len() != n
            || out.qdd.len() != n + 6
            || out.contact_forces.len() != self.model.legs().len()
        {
            return Status::BadInput;
        }
        out.clear();
        if !self.settings.valid() || !self.state_ok(state) || !command_ok(command) {
            return Status::BadInput;
        }
        let status = self
            .run(state, command, out)
            .unwrap_or_else(Status::Singular);
        if matches!(status, Status::Singular(_) | Status::BadInput) {
            out.clear();
            self.last_rate = None;
        }
        status
    }

    fn run(
        &mut self,
        state: &State<'_>,
        command: &Command,
        out: &mut Output,
    ) -> Result<Status, Singularity> {
        let model = &self.model;
        let n = model.nq();
        let tol = self.settings.rank_tolerance;
        kinematics::forward_kinematics(model, &mut self.ws, &state.world_from_base, state.q);
        kinematics::mass_distribution(model, &mut self.ws);
        dynamics::evaluate(model, &self.ws, &mut self.dy, state.v, &self.gravity);
        let (ws, dy, b, s) = (&self.ws, &self.dy, &mut self.b, &self.settings);

        let stance = (&self.stance[..], &self.normals[..], self.radius);
        projection::contacts(model, ws, dy, stance, b);
        projection::loaded_nonlinear(
            model,
            ws,
            dy,
            (self.manip, &self.normals[self.manip], self.radius),
            (&command.foot_force, &command.foot_contact),
            b,
        );
        projection::project(&dy.mass_matrix, b, tol)?;
        let (foot, base_bias) = impedance::tasks(model, ws, dy, self.manip, b);
        impedance::inertias(b, tol)?;
        // u_c = M_c^{-1} Pdot v, in both tasks' bias.
        b.v1.copy_from(&b.pdv);
        projection::mc_solve(b, &dy.mass_matrix);
        b.uc.copy_from(&b.v1);
        let f_s = impedance::foot_force(s, state.v, command, &foot, b);
        let (f_b, base_error) = impedance::base_force(s, state, command, &base_bias, b);
        impedance::motion_force(b, &f_s.force, &f_b);

        let r = constraint::internal_forces(b, n, tol)?;
        out.unbalanced = constraint::motion_torque(b, r, tol)?;
        constraint::accelerations_and_forces(dy, b, r, out);
        let limits = Limits {
            torque: &self.torque_limits,
            pyramid: &self.pyramid,
            per_leg: self.faces + 1,
            stance: &self.stance,
            violation_weight: s.violation_weight,
        };
        let solvers = Solvers {
            exact: &mut self.qp,
            relaxed: &mut self.relaxed,
        };
        let mut status = constraint::solve(b, r, &limits, solvers, out);
        if out.unbalanced > 0.0 && status == Status::Ok {
            status = Status::Infeasible;
        }

        out.foot_error = f_s.error;
        out.foot_damping = f_s.damping;
        out.base_error = base_error;
        estimate::estimate(s, &f_s, self.last_rate, &b.as_, out);
        self.last_rate = Some(f_s.rate);
        if s.com_map {
            out.com_map =
                com_map::com_response(model, ws, dy, (&self.stance, self.manip), b, &s.base_k());
        }
        Ok(status)
    }
}

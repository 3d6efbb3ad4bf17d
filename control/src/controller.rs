//! The paper's hierarchical whole-body controller (Sec. II, eqs. 7-16),
//! one update per control cycle.
//!
//! Per cycle, with the stance feet held (`J_c qdd + Jdot_c v = 0`):
//! - the constraint projector `P = I - J_c^+ J_c` (eqs. 7-8) and its time
//!   derivative term `Pdot v = -J_c^+ Jdot_c v` (the same quantity: with
//!   `J_c v = 0`, `d/dt(J_c^+ J_c) v = J_c^+ Jdot_c v`);
//! - `M_c = P M + I - P` (eq. 14). It is never inverted as such:
//!   `M_c^{-1} P = P Q^{-1}` with the symmetric positive definite
//!   `Q = P M P + I - P` (Q commutes with P), so one Cholesky factor
//!   serves every solve;
//! - the foot impedance (5 rows: position, and the tilt of the shank axis;
//!   yaw about it free) and the base impedance (6 rows), each
//!   `F = Lambda (xdd_d - Jdot v - J M_c^{-1} Pdot v) - D e_d - K e` with the
//!   constrained operational-space inertia `Lambda = (J M_c^{-1} P J^T)^{-1}`
//!   (eq. 10), the base's force through the dynamically consistent null-space
//!   projector of the foot, `N_s^T = I - J_s^T Lambda_s J_s M_c^{-1} P`;
//! - the motion torque (eq. 9) `tau_m = (P B)^+ P (h + J_s^T F_s + N_s^T J_b^T F_b)`.
//!   Gravity and Coriolis effects `P h` are compensated here in joint space:
//!   this is the paper's `J_s^T h_c,s + N_s^T J_b^T h_c,b` where the two tasks
//!   span the motion space, and exact also where they overlap, so that a
//!   robot at rest stays at rest (the hold's equilibrium) and the foot obeys
//!   eq. 11 exactly (`Lambda_s e_dd + D e_d + K e = F_x`, the basis of eq. 13);
//! - the contact forces of eq. 15 and the QP of eq. 16 in the constraint
//!   torque `tau_c`. `tau_c` is restricted to the null space of `P B`
//!   (the stance legs' internal forces: `tau_c = J_cj^T mu` with
//!   `J_cb^T mu = 0`), the torques that leave the motion untouched, as
//!   eq. 15 assumes; in an orthonormal basis `Z` of that space
//!   `|tau_c| = |z|`, which is the shape [`crate::qp`] solves.
//!
//! Everything is preallocated by [`Controller::new`]; [`Controller::update`]
//! allocates nothing and does not panic on any input (a wrong length or a
//! non-finite number is [`Status::BadInput`]).

use ffp::dynamics::{self, Dynamics};
use ffp::kinematics::{self, Workspace};
use ffp::robot::Model;
use ffp::{Config, friction};
use nalgebra::{DMatrix, DVector, Isometry3, UnitQuaternion, Vector3, Vector6};

use crate::dense;
use crate::qp::{self, Qp, QpStatus};
use crate::settings::{Damping, Estimate, Settings};

/// Rows of the foot task: position (3) and tilt (2).
pub const FOOT_ROWS: usize = 5;
/// Rows of the base task: position (3) and orientation (3).
pub const BASE_ROWS: usize = 6;

/// The measured state.
#[derive(Debug, Clone, Copy)]
pub struct State<'a> {
    /// Base pose (base frame to world).
    pub world_from_base: Isometry3<f64>,
    /// Joint positions, model order (rad or m).
    pub q: &'a [f64],
    /// Generalised velocity (`6 + nq`): the base twist in the base frame
    /// (linear, then angular), then the joint rates (`docs/ffp-model.md`).
    pub v: &'a [f64],
}

/// The desired motion of the manipulating foot and of the base (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Foot frame origin (m).
    pub foot_position: Vector3<f64>,
    /// Its velocity (m/s).
    pub foot_velocity: Vector3<f64>,
    /// Its acceleration (m/s^2).
    pub foot_acceleration: Vector3<f64>,
    /// Foot frame orientation (world from foot); only the direction of its
    /// z axis (the shank) is controlled.
    pub foot_orientation: UnitQuaternion<f64>,
    /// Foot angular velocity (rad/s); its part about the shank is ignored.
    pub foot_angular_velocity: Vector3<f64>,
    /// Foot angular acceleration (rad/s^2); likewise.
    pub foot_angular_acceleration: Vector3<f64>,
    /// Base pose (base frame to world).
    pub base_pose: Isometry3<f64>,
    /// Base velocity: its origin's linear velocity, then its angular velocity.
    pub base_velocity: Vector6<f64>,
    /// Base acceleration, in the same order.
    pub base_acceleration: Vector6<f64>,
}

/// Which matrix lost rank.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Singularity {
    /// The stance contacts' Jacobian `J_c` or its internal forces lose
    /// rank (two stance points coincide; a stance leg singular along them).
    Contacts,
    /// The foot task's inertia (the manipulating leg is singular).
    FootTask,
    /// The base task's inertia: the base cannot move every way with the
    /// stance feet fixed (a stance leg stretched to its singularity).
    BaseTask,
}

/// How an update ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Torques within limits and contact forces within the friction pyramids.
    Ok,
    /// Eq. 16 has no solution: the output holds the least-violating torques
    /// (the largest violation in [`Output::violation`]); or the joints
    /// cannot make the motion force ([`Output::unbalanced`]).
    Infeasible,
    /// The QP did not finish within its iteration bound; the output holds
    /// its last point.
    IterationLimit,
    /// A matrix lost rank; the output is zero.
    Singular(Singularity),
    /// A wrong length or a non-finite or out-of-range number in the state,
    /// the command or the settings; the output is zero.
    BadInput,
}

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

/// One update's results (allocated by [`Output::new`], rewritten by every
/// update).
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// Joint torques `tau = tau_m + tau_c` (Nm or N, model order).
    pub tau: Vec<f64>,
    /// The motion torque `tau_m` of eq. 9.
    pub motion_torque: Vec<f64>,
    /// The constraint torque `tau_c` of eq. 16.
    pub constraint_torque: Vec<f64>,
    /// Force of the ground on each leg's foot (N, world, model leg order;
    /// zero for legs that do not stand), eq. 15.
    pub contact_forces: Vec<Vector3<f64>>,
    /// The generalised acceleration the model predicts (eq. 14).
    pub qdd: Vec<f64>,
    /// Foot task error `e_s = x - x_d` (m; rad for the tilt rows).
    pub foot_error: [f64; FOOT_ROWS],
    /// The foot's damping `D_s` this update (N s/m; N m s/rad).
    pub foot_damping: [f64; FOOT_ROWS],
    /// Base task error `e_b` (m, rad).
    pub base_error: [f64; BASE_ROWS],
    /// Eq. 13 on the foot: `Lambda_s e_dd + D e_d + K e` (or `K e`), the
    /// wrench the environment exerts on the foot (N, then N m for the tilt).
    pub external_wrench: [f64; FOOT_ROWS],
    /// The estimated force the foot applies to the environment (N, world;
    /// the FFP's `f`, minus the force part of `external_wrench`), each
    /// component zeroed below the dead band.
    pub estimated_force: Vector3<f64>,
    /// The largest violation of a torque limit (Nm) or a friction pyramid
    /// face (N, unit normal) by the output; 0 when feasible.
    pub violation: f64,
    /// The norm of the motion force (N, N m) the joints cannot make: 0
    /// unless the stance feet leave the base a direction free (two feet)
    /// and the task or gravity pushes along it. Then the status is
    /// [`Status::Infeasible`] and the torques make the rest.
    pub unbalanced: f64,
    /// QP iterations this update.
    pub qp_iterations: usize,
    /// The CoM's steady response to the foot position command under this
    /// controller: CoM ground-point displacement (m, world x, y) per foot
    /// offset (m, world), when [`Settings::com_map`] is on and the
    /// configuration allows it.
    pub com_map: Option<[[f64; 3]; 2]>,
}

impl Output {
    /// An output sized for `controller`.
    pub fn new(controller: &Controller) -> Self {
        let n = controller.model.nq();
        Output {
            tau: vec![0.0; n],
            motion_torque: vec![0.0; n],
            constraint_torque: vec![0.0; n],
            contact_forces: vec![Vector3::zeros(); controller.model.legs().len()],
            qdd: vec![0.0; n + 6],
            foot_error: [0.0; FOOT_ROWS],
            foot_damping: [0.0; FOOT_ROWS],
            base_error: [0.0; BASE_ROWS],
            external_wrench: [0.0; FOOT_ROWS],
            estimated_force: Vector3::zeros(),
            violation: 0.0,
            unbalanced: 0.0,
            qp_iterations: 0,
            com_map: None,
        }
    }

    fn clear(&mut self) {
        for x in self
            .tau
            .iter_mut()
            .chain(self.motion_torque.iter_mut())
            .chain(self.constraint_torque.iter_mut())
            .chain(self.qdd.iter_mut())
        {
            *x = 0.0;
        }
        for f in &mut self.contact_forces {
            *f = Vector3::zeros();
        }
        self.foot_error = [0.0; FOOT_ROWS];
        self.foot_damping = [0.0; FOOT_ROWS];
        self.base_error = [0.0; BASE_ROWS];
        self.external_wrench = [0.0; FOOT_ROWS];
        self.estimated_force = Vector3::zeros();
        self.violation = 0.0;
        self.unbalanced = 0.0;
        self.qp_iterations = 0;
        self.com_map = None;
    }
}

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

/// The matrices of one update (sizes: `nv = 6 + n`, `nc = 3 k`, `r = nc - 6`).
#[derive(Debug, Clone)]
struct Buffers {
    /// `J_c` (nc x nv) and its transpose.
    jc: DMatrix<f64>,
    jct: DMatrix<f64>,
    /// `Jdot_c v` (nc).
    jdv: DVector<f64>,
    /// Cholesky factor of `J_c J_c^T`.
    gram: DMatrix<f64>,
    /// `(J_c J_c^T)^{-1} J_c` (nc x nv).
    pinv_t: DMatrix<f64>,
    /// `P` (nv x nv).
    p: DMatrix<f64>,
    /// `Pdot v` (nv).
    pdv: DVector<f64>,
    /// Cholesky factor of `Q = P M P + I - P`.
    q: DMatrix<f64>,
    nvnv: DMatrix<f64>,
    /// A 3 x nv and a 6 x nv Jacobian.
    j3: DMatrix<f64>,
    j6: DMatrix<f64>,
    /// Foot task: `J_s` (5 x nv), `(P J_s^T)` and `M_c^{-1} P J_s^T` (nv x 5),
    /// the Cholesky factor of `Lambda_s^{-1}`.
    js: DMatrix<f64>,
    jst: DMatrix<f64>,
    pjst: DMatrix<f64>,
    ys: DMatrix<f64>,
    as_: DMatrix<f64>,
    /// Base task, likewise (6 rows).
    jb: DMatrix<f64>,
    jbt: DMatrix<f64>,
    pjbt: DMatrix<f64>,
    yb: DMatrix<f64>,
    ab: DMatrix<f64>,
    /// nv-vectors.
    v1: DVector<f64>,
    v2: DVector<f64>,
    v3: DVector<f64>,
    uc: DVector<f64>,
    /// Orthonormal basis of R^nc whose last r columns span the null space of `J_cb^T`.
    basis: DMatrix<f64>,
    /// `Z` (n x r), orthonormal basis of the null space of `P B`.
    z: DMatrix<f64>,
    /// Cholesky factor of `P_jj + Z Z^T` (n x n).
    pjj: DMatrix<f64>,
    /// `tau_m` (n).
    tau_m: DVector<f64>,
    /// `eta` (nc) and `L = (J_c^T)^+ B Z` (nc x r).
    eta: DVector<f64>,
    l: DMatrix<f64>,
    /// QP rows (row-major) and offsets; the relaxed problem's.
    rows: Vec<f64>,
    rhs: Vec<f64>,
    rrows: Vec<f64>,
    rrhs: Vec<f64>,
    zero: Vec<f64>,
    /// CoM response: the KKT matrix, its pivots, right-hand side and solution.
    kkt: DMatrix<f64>,
    perm: Vec<usize>,
    krhs: Vec<f64>,
    ksol: Vec<f64>,
    jcom: DMatrix<f64>,
}

/// Rows of the QP for `n` joints, `k` stance legs and `faces` faces.
fn qp_rows(n: usize, k: usize, faces: usize) -> usize {
    2 * n + k * (faces + 1)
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
        let (nv, nc) = (n + 6, 3 * k);
        // The internal forces: nc - rank(J_cb), at least nc - 6, at most nc - 3.
        let r = nc.saturating_sub(3);
        let rows = qp_rows(n, k, config.pyramid_faces) + 2;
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
        let m = |r: usize, c: usize| DMatrix::zeros(r, c);
        let kn = nv + nc + FOOT_ROWS;
        let b = Buffers {
            jc: m(nc, nv),
            jct: m(nv, nc),
            jdv: DVector::zeros(nc),
            gram: m(nc, nc),
            pinv_t: m(nc, nv),
            p: m(nv, nv),
            pdv: DVector::zeros(nv),
            q: m(nv, nv),
            nvnv: m(nv, nv),
            j3: m(3, nv),
            j6: m(6, nv),
            js: m(FOOT_ROWS, nv),
            jst: m(nv, FOOT_ROWS),
            pjst: m(nv, FOOT_ROWS),
            ys: m(nv, FOOT_ROWS),
            as_: m(FOOT_ROWS, FOOT_ROWS),
            jb: m(BASE_ROWS, nv),
            jbt: m(nv, BASE_ROWS),
            pjbt: m(nv, BASE_ROWS),
            yb: m(nv, BASE_ROWS),
            ab: m(BASE_ROWS, BASE_ROWS),
            v1: DVector::zeros(nv),
            v2: DVector::zeros(nv),
            v3: DVector::zeros(nv),
            uc: DVector::zeros(nv),
            basis: m(nc, nc),
            z: m(n, r),
            pjj: m(n, n),
            tau_m: DVector::zeros(n),
            eta: DVector::zeros(nc),
            l: m(nc, r),
            rows: vec![0.0; (rows - 2) * r],
            rhs: vec![0.0; rows - 2],
            rrows: vec![0.0; rows * (r + 2)],
            rrhs: vec![0.0; rows],
            zero: vec![0.0; r + 2],
            kkt: m(kn, kn),
            perm: vec![0; kn],
            krhs: vec![0.0; kn],
            ksol: vec![0.0; kn],
            jcom: m(3, nv),
        };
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

    /// The model.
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
        let status = self.run(state, command, out);
        if matches!(status, Status::Singular(_) | Status::BadInput) {
            out.clear();
            self.last_rate = None;
        }
        status
    }

    fn run(&mut self, state: &State<'_>, command: &Command, out: &mut Output) -> Status {
        let model = &self.model;
        let (n, nv) = (model.nq(), model.nq() + 6);
        let nc = 3 * self.stance.len();
        let tol = self.settings.rank_tolerance;
        kinematics::forward_kinematics(model, &mut self.ws, &state.world_from_base, state.q);
        kinematics::mass_distribution(model, &mut self.ws);
        dynamics::evaluate(model, &self.ws, &mut self.dy, state.v, &self.gravity);
        let (ws, dy, b) = (&self.ws, &self.dy, &mut self.b);

        // Stance contacts: J_c, Jdot_c v.
        for (i, &leg) in self.stance.iter().enumerate() {
            let body = model.frame(model.legs()[leg].foot_frame).body;
            let p = kinematics::contact_point(model, ws, leg, &self.normals[leg], self.radius);
            dynamics::point_jacobian(model, dy, body, &p, &mut b.j3);
            let a = dynamics::point_bias_acceleration(dy, body, &p);
            for r in 0..3 {
                for c in 0..nv {
                    b.jc[(3 * i + r, c)] = b.j3[(r, c)];
                    b.jct[(c, 3 * i + r)] = b.j3[(r, c)];
                }
                b.jdv[3 * i + r] = a[r];
            }
        }
        // P = I - J_c^T (J_c J_c^T)^{-1} J_c and Pdot v = -J_c^+ Jdot_c v.
        dense::tr_mul_to(&b.jct, &b.jct, &mut b.gram);
        if !dense::cholesky(&mut b.gram, tol) {
            return Status::Singular(Singularity::Contacts);
        }
        b.pinv_t.copy_from(&b.jc);
        dense::cholesky_solve_columns(&b.gram, &mut b.pinv_t);
        dense::mul_to(&b.jct, &b.pinv_t, &mut b.p);
        for i in 0..nv {
            for j in 0..i {
                let s = -0.5 * (b.p[(i, j)] + b.p[(j, i)]);
                b.p[(i, j)] = s;
                b.p[(j, i)] = s;
            }
            b.p[(i, i)] = 1.0 - b.p[(i, i)];
        }
        b.eta.copy_from(&b.jdv);
        dense::cholesky_solve(&b.gram, b.eta.as_mut_slice());
        b.jct.mul_to(&b.eta, &mut b.pdv);
        b.pdv.neg_mut();
        // Q = P M P + I - P.
        dense::mul_to(&dy.mass_matrix, &b.p, &mut b.nvnv);
        dense::mul_to(&b.p, &b.nvnv, &mut b.q);
        for i in 0..nv {
            for j in 0..i {
                let s = 0.5 * (b.q[(i, j)] + b.q[(j, i)]) - b.p[(i, j)];
                b.q[(i, j)] = s;
                b.q[(j, i)] = s;
            }
            b.q[(i, i)] += 1.0 - b.p[(i, i)];
        }
        if !dense::cholesky(&mut b.q, tol) {
            return Status::Singular(Singularity::Contacts);
        }

        // The two tasks' Jacobians and Jdot v.
        let leg = &model.legs()[self.manip];
        let frame = model.frame(leg.foot_frame);
        let foot_pose = ws.world_from_body[frame.body] * frame.body_from_frame;
        let pf = foot_pose.translation.vector;
        let rf = foot_pose.rotation.to_rotation_matrix();
        let (xf, yf, zf) = (
            rf.matrix().column(0).into_owned(),
            rf.matrix().column(1).into_owned(),
            rf.matrix().column(2).into_owned(),
        );
        dynamics::body_jacobian(model, dy, frame.body, &pf, &mut b.j6);
        let a6 = dynamics::body_bias_acceleration(dy, frame.body, &pf);
        for c in 0..nv {
            let w = Vector3::new(b.j6[(3, c)], b.j6[(4, c)], b.j6[(5, c)]);
            for r in 0..3 {
                b.js[(r, c)] = b.j6[(r, c)];
            }
            b.js[(3, c)] = xf.dot(&w);
            b.js[(4, c)] = yf.dot(&w);
        }
        let alpha = Vector3::new(a6[3], a6[4], a6[5]);
        let foot_bias = [a6[0], a6[1], a6[2], xf.dot(&alpha), yf.dot(&alpha)];
        let pb = ws.world_from_body[0].translation.vector;
        dynamics::base_jacobian(model, ws, dy, &mut b.jb);
        let base_bias = dynamics::body_bias_acceleration(dy, 0, &pb);
        transpose_into(&b.js, &mut b.jst);
        transpose_into(&b.jb, &mut b.jbt);

        // Operational-space inertias: Lambda^{-1} = (P J^T)^T Q^{-1} (P J^T).
        dense::mul_to(&b.p, &b.jst, &mut b.pjst);
        b.ys.copy_from(&b.pjst);
        dense::cholesky_solve_columns(&b.q, &mut b.ys);
        dense::tr_mul_to(&b.pjst, &b.ys, &mut b.as_);
        symmetrise(&mut b.as_);
        if !dense::cholesky(&mut b.as_, tol) {
            return Status::Singular(Singularity::FootTask);
        }
        dense::mul_to(&b.p, &b.jbt, &mut b.pjbt);
        b.yb.copy_from(&b.pjbt);
        dense::cholesky_solve_columns(&b.q, &mut b.yb);
        dense::tr_mul_to(&b.pjbt, &b.yb, &mut b.ab);
        symmetrise(&mut b.ab);
        if !dense::cholesky(&mut b.ab, tol) {
            return Status::Singular(Singularity::BaseTask);
        }

        // u_c = M_c^{-1} Pdot v.
        b.v1.copy_from(&b.pdv);
        mc_solve(b, &dy.mass_matrix);
        b.uc.copy_from(&b.v1);

        // Foot impedance.
        let s = &self.settings;
        let v = state.v;
        let row_dot = |m: &DMatrix<f64>, r: usize, x: &[f64]| -> f64 {
            (0..nv).map(|c| m[(r, c)] * x[c]).sum()
        };
        let tilt = tilt_error(&zf, &(command.foot_orientation * Vector3::z()), &xf);
        let ep = pf - command.foot_position;
        let e_s = [ep.x, ep.y, ep.z, xf.dot(&tilt), yf.dot(&tilt)];
        let (wd, ad) = (
            command.foot_angular_velocity,
            command.foot_angular_acceleration,
        );
        let vel_d = [
            command.foot_velocity.x,
            command.foot_velocity.y,
            command.foot_velocity.z,
            xf.dot(&wd),
            yf.dot(&wd),
        ];
        let acc_d = [
            command.foot_acceleration.x,
            command.foot_acceleration.y,
            command.foot_acceleration.z,
            xf.dot(&ad),
            yf.dot(&ad),
        ];
        let ks = s.foot_k();
        let ds = damping(s.foot_damping_mode, s.foot_d(), &ks, &b.as_);
        let mut ed_s = [0.0; FOOT_ROWS];
        let mut f_s = [0.0; FOOT_ROWS];
        for r in 0..FOOT_ROWS {
            ed_s[r] = row_dot(&b.js, r, v) - vel_d[r];
            f_s[r] = acc_d[r] - foot_bias[r] - row_dot(&b.js, r, b.uc.as_slice());
        }
        dense::cholesky_solve(&b.as_, &mut f_s);
        for r in 0..FOOT_ROWS {
            f_s[r] -= ds[r] * ed_s[r] + ks[r] * e_s[r];
        }
        // Base impedance.
        let rb = state.world_from_base.rotation;
        let rot = (rb * command.base_pose.rotation.inverse()).scaled_axis();
        let eb = pb - command.base_pose.translation.vector;
        let e_b = [eb.x, eb.y, eb.z, rot.x, rot.y, rot.z];
        let kb = s.base_k();
        let db = damping(s.base_damping_mode, s.base_d(), &kb, &b.ab);
        let mut f_b = [0.0; BASE_ROWS];
        let mut spring = [0.0; BASE_ROWS];
        for r in 0..BASE_ROWS {
            let ed = row_dot(&b.jb, r, v) - command.base_velocity[r];
            f_b[r] =
                command.base_acceleration[r] - base_bias[r] - row_dot(&b.jb, r, b.uc.as_slice());
            out.base_error[r] = e_b[r];
            spring[r] = db[r] * ed + kb[r] * e_b[r];
        }
        dense::cholesky_solve(&b.ab, &mut f_b);
        for r in 0..BASE_ROWS {
            f_b[r] -= spring[r];
        }
        // g_b = J_b^T F_b; gamma = Lambda_s (M_c^{-1} P J_s^T)^T g_b;
        // w = P (h + J_s^T (F_s - gamma) + g_b).
        let fb = nalgebra::Vector6::from_column_slice(&f_b);
        b.jbt.mul_to(&fb, &mut b.v2);
        let mut gamma = [0.0; FOOT_ROWS];
        for r in 0..FOOT_ROWS {
            gamma[r] = b.ys.column(r).dot(&b.v2);
        }
        dense::cholesky_solve(&b.as_, &mut gamma);
        for i in 0..nv {
            let mut x = dy.nonlinear[i] + b.v2[i];
            for r in 0..FOOT_ROWS {
                x += b.jst[(i, r)] * (f_s[r] - gamma[r]);
            }
            b.v3[i] = x;
        }
        b.p.mul_to(&b.v3, &mut b.v2);
        // v2 = w, the motion force.

        // Z: the null space of P B (the stance legs' internal forces
        // J_cj^T mu with J_cb^T mu = 0). First an orthonormal basis of the
        // range of J_cb (rank 6 when the feet hold the base; 5 on two feet),
        // then its complement.
        let mut rank = 0;
        b.basis.fill(0.0);
        for j in 0..6 {
            for i in 0..nc {
                b.basis[(i, rank)] = b.jc[(i, j)];
            }
            let before = b.basis.column(rank).norm();
            if rank < nc && dense::orthonormalise_column(&mut b.basis, rank) > tol.sqrt() * before {
                rank += 1;
            } else if rank < nc {
                b.basis.column_mut(rank).fill(0.0);
            }
        }
        let mut j = rank;
        for i in 0..nc {
            if j == nc {
                break;
            }
            b.basis.column_mut(j).fill(0.0);
            b.basis[(i, j)] = 1.0;
            if dense::orthonormalise_column(&mut b.basis, j) > 0.2 {
                j += 1;
            }
        }
        if j < nc {
            return Status::Singular(Singularity::Contacts);
        }
        let r_dim = nc - rank;
        for k in 0..r_dim {
            for a in 0..n {
                let mut x = 0.0;
                for i in 0..nc {
                    x += b.jc[(i, 6 + a)] * b.basis[(i, rank + k)];
                }
                b.z[(a, k)] = x;
            }
            let before = b.z.column(k).norm();
            if dense::orthonormalise_column(&mut b.z, k) <= tol.sqrt() * before {
                return Status::Singular(Singularity::Contacts);
            }
        }
        // tau_m = (P B)^+ w: (P_jj + Z Z^T) tau = w_j, the least-squares
        // solution of P B tau = w of least norm.
        for i in 0..n {
            for a in 0..n {
                let mut x = b.p[(6 + i, 6 + a)];
                for k in 0..r_dim {
                    x += b.z[(i, k)] * b.z[(a, k)];
                }
                b.pjj[(i, a)] = x;
            }
            b.tau_m[i] = b.v2[6 + i];
        }
        if !dense::cholesky(&mut b.pjj, tol) {
            return Status::Singular(Singularity::Contacts);
        }
        dense::cholesky_solve(&b.pjj, b.tau_m.as_mut_slice());
        // P B tau_m = w unless the feet leave the base a direction the
        // joints cannot push (two feet, and gravity acting about their
        // line): then the robot cannot do what is asked, whatever the QP.
        let mut residual = 0.0f64;
        let wn = b.v2.norm();
        for i in 0..nv {
            let mut x = 0.0;
            for a in 0..n {
                x += b.p[(i, 6 + a)] * b.tau_m[a];
            }
            residual += (x - b.v2[i]).powi(2);
            b.v1[i] = x;
        }
        let residual = residual.sqrt();
        out.unbalanced = if residual <= 1e-7 * wn.max(1.0) {
            0.0
        } else {
            residual
        };
        // qdd = M_c^{-1} (P B tau_m - P h + Pdot v)  (eq. 14).
        b.p.mul_to(&dy.nonlinear, &mut b.v3);
        for i in 0..nv {
            b.v1[i] += b.pdv[i] - b.v3[i];
        }
        mc_solve(b, &dy.mass_matrix);
        for i in 0..nv {
            out.qdd[i] = b.v1[i];
        }
        // eta = (J_c^T)^+ (M qdd + h - B tau_m)  (eqs. 15-16).
        dy.mass_matrix.mul_to(&b.v1, &mut b.v3);
        for i in 0..nv {
            b.v3[i] += dy.nonlinear[i] - if i >= 6 { b.tau_m[i - 6] } else { 0.0 };
        }
        b.jc.mul_to(&b.v3, &mut b.eta);
        dense::cholesky_solve(&b.gram, b.eta.as_mut_slice());
        // L = (J_c J_c^T)^{-1} J_cj Z.
        for k in 0..r_dim {
            for i in 0..nc {
                let mut x = 0.0;
                for a in 0..n {
                    x += b.jc[(i, 6 + a)] * b.z[(a, k)];
                }
                b.l[(i, k)] = x;
            }
        }
        for col in b.l.as_mut_slice().chunks_exact_mut(nc).take(r_dim) {
            dense::cholesky_solve(&b.gram, col);
        }

        // The QP of eq. 16 in z (tau_c = Z z).
        let mut row = 0;
        for a in 0..n {
            let [lo, hi] = self.torque_limits[a];
            for (sign, off) in [(1.0, hi - b.tau_m[a]), (-1.0, b.tau_m[a] - lo)] {
                for k in 0..r_dim {
                    b.rows[row * r_dim + k] = sign * b.z[(a, k)];
                }
                b.rhs[row] = off;
                row += 1;
            }
        }
        let per = self.faces + 1;
        for (i, face) in self.pyramid.iter().enumerate() {
            let leg = i / per;
            let eta = Vector3::new(b.eta[3 * leg], b.eta[3 * leg + 1], b.eta[3 * leg + 2]);
            for k in 0..r_dim {
                let mut x = 0.0;
                for c in 0..3 {
                    x += face[c] * b.l[(3 * leg + c, k)];
                }
                b.rows[row * r_dim + k] = -x;
            }
            b.rhs[row] = -face.dot(&eta);
            row += 1;
        }
        let status = self.qp.solve_warm(
            r_dim,
            &b.zero[..r_dim],
            &b.rows[..row * r_dim],
            &b.rhs[..row],
        );
        out.qp_iterations = self.qp.iterations;
        let mut result = Status::Ok;
        let z: &[f64] = if status == QpStatus::Optimal {
            self.qp.x()
        } else {
            // Least violation: one slack for the torque rows, one for the
            // friction rows, each weighted (s' = weight s).
            let (nr, nvar) = (row, r_dim + 2);
            let inv = 1.0 / self.settings.violation_weight;
            for i in 0..nr {
                for k in 0..r_dim {
                    b.rrows[i * nvar + k] = b.rows[i * r_dim + k];
                }
                b.rrows[i * nvar + r_dim] = if i < 2 * n { -inv } else { 0.0 };
                b.rrows[i * nvar + r_dim + 1] = if i < 2 * n { 0.0 } else { -inv };
                b.rrhs[i] = b.rhs[i];
            }
            for (t, slack) in [r_dim, r_dim + 1].into_iter().enumerate() {
                let i = nr + t;
                for k in 0..nvar {
                    b.rrows[i * nvar + k] = if k == slack { -1.0 } else { 0.0 };
                }
                b.rrhs[i] = 0.0;
            }
            let rs = self.relaxed.solve(
                nvar,
                &b.zero[..nvar],
                &b.rrows[..(nr + 2) * nvar],
                &b.rrhs[..nr + 2],
            );
            out.qp_iterations += self.relaxed.iterations;
            result = match rs {
                QpStatus::Optimal => Status::Infeasible,
                QpStatus::BadInput => return Status::BadInput,
                _ => Status::IterationLimit,
            };
            &self.relaxed.x()[..r_dim]
        };

        // tau = tau_m + Z z, lambda = eta - L z.
        let mut violation = 0.0f64;
        for a in 0..n {
            let mut tc = 0.0;
            for k in 0..r_dim {
                tc += b.z[(a, k)] * z[k];
            }
            let t = b.tau_m[a] + tc;
            out.motion_torque[a] = b.tau_m[a];
            out.constraint_torque[a] = tc;
            out.tau[a] = t;
            let [lo, hi] = self.torque_limits[a];
            violation = violation.max(t - hi).max(lo - t);
        }
        for (i, &leg) in self.stance.iter().enumerate() {
            let mut f = Vector3::zeros();
            for c in 0..3 {
                let mut x = b.eta[3 * i + c];
                for k in 0..r_dim {
                    x -= b.l[(3 * i + c, k)] * z[k];
                }
                f[c] = x;
            }
            out.contact_forces[leg] = f;
            for face in &self.pyramid[i * per..(i + 1) * per] {
                violation = violation.max(face.dot(&f));
            }
        }
        out.violation = violation;
        if out.unbalanced > 0.0 {
            result = Status::Infeasible;
        } else if result == Status::Infeasible && violation <= 1e-9 {
            // The slack solve found a feasible point the exact one missed
            // (rounding at a vertex): feasible after all.
            result = Status::Ok;
        }

        // Eq. 13: the wrench of the environment on the foot.
        out.foot_error = e_s;
        out.foot_damping = ds;
        let mut wrench = [0.0; FOOT_ROWS];
        if s.estimate == Estimate::Full {
            if let Some(last) = self.last_rate {
                for r in 0..FOOT_ROWS {
                    wrench[r] = (ed_s[r] - last[r]) / s.period;
                }
                // Lambda_s e_dd: solve with the factor of Lambda_s^{-1}.
                dense::cholesky_solve(&b.as_, &mut wrench);
            }
            for r in 0..FOOT_ROWS {
                wrench[r] += ds[r] * ed_s[r];
            }
        }
        for r in 0..FOOT_ROWS {
            wrench[r] += ks[r] * e_s[r];
        }
        self.last_rate = Some(ed_s);
        out.external_wrench = wrench;
        for c in 0..3 {
            let f = -wrench[c];
            out.estimated_force[c] = if f.abs() < s.dead_band { 0.0 } else { f };
        }

        if s.com_map {
            out.com_map = com_response(model, ws, dy, b, &kb, tol);
        }
        result
    }
}

/// Whether every number of the command is finite and its rotations unit.
fn command_ok(c: &Command) -> bool {
    let vecs = [
        c.foot_position,
        c.foot_velocity,
        c.foot_acceleration,
        c.foot_angular_velocity,
        c.foot_angular_acceleration,
        c.base_pose.translation.vector,
    ];
    let unit = |q: &UnitQuaternion<f64>| {
        q.coords.iter().all(|x| x.is_finite()) && (q.coords.norm() - 1.0).abs() <= 1e-9
    };
    vecs.iter().all(|v| v.iter().all(|x| x.is_finite()))
        && c.base_velocity.iter().all(|x| x.is_finite())
        && c.base_acceleration.iter().all(|x| x.is_finite())
        && unit(&c.foot_orientation)
        && unit(&c.base_pose.rotation)
}

/// The rotation vector that turns the desired shank axis `zd` onto the
/// measured `z` (world): its components across the shank are the tilt error.
fn tilt_error(z: &Vector3<f64>, zd: &Vector3<f64>, x: &Vector3<f64>) -> Vector3<f64> {
    let axis = zd.cross(z);
    let (s, c) = (axis.norm(), zd.dot(z));
    let angle = s.atan2(c);
    if s > 1e-12 {
        axis * (angle / s)
    } else if c >= 0.0 {
        Vector3::zeros()
    } else {
        // Upside down: any axis across the shank turns it back.
        x * std::f64::consts::PI
    }
}

/// A task's damping: fixed, or `2 zeta sqrt(K_ii Lambda_ii)` with
/// `Lambda`'s diagonal from the Cholesky factor of `Lambda^{-1}` in `inv`.
fn damping<const N: usize>(
    mode: Damping,
    fixed: [f64; N],
    k: &[f64; N],
    inv: &DMatrix<f64>,
) -> [f64; N] {
    match mode {
        Damping::Fixed => fixed,
        Damping::Ratio(zeta) => {
            let mut d = [0.0; N];
            for i in 0..N {
                let mut e = [0.0; N];
                e[i] = 1.0;
                dense::cholesky_solve(inv, &mut e);
                d[i] = 2.0 * zeta * (k[i] * e[i].max(0.0)).sqrt();
            }
            d
        }
    }
}

fn transpose_into(a: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            out[(j, i)] = a[(i, j)];
        }
    }
}

fn symmetrise(a: &mut DMatrix<f64>) {
    for i in 0..a.nrows() {
        for j in 0..i {
            let s = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = s;
            a[(j, i)] = s;
        }
    }
}

/// `v1 <- M_c^{-1} v1`, with `Q`'s factor in `b.q`: the constrained part
/// `(I - P) x = (I - P) y` directly, the rest from
/// `Q (P x) = P (y - M (I - P) y)`.
fn mc_solve(b: &mut Buffers, mass: &DMatrix<f64>) {
    // v2 = P y; v3 = (I - P) y.
    b.p.mul_to(&b.v1, &mut b.v2);
    b.v3.copy_from(&b.v1);
    b.v3 -= &b.v2;
    // v1 = y - M (I - P) y, then P of it, then Q^{-1}.
    mass.mul_to(&b.v3, &mut b.v2);
    b.v1 -= &b.v2;
    b.p.mul_to(&b.v1, &mut b.v2);
    dense::cholesky_solve(&b.q, b.v2.as_mut_slice());
    b.v1.copy_from(&b.v2);
    b.v1 += &b.v3;
}

/// The CoM's steady response to a foot position command: at rest the foot
/// reaches its target and the base settles where its stiffness energy is
/// least in the foot's null space (equivalent to `P N_s^T J_b^T K_b e_b = 0`),
/// so `dq` solves `min 1/2 |J_b dq|^2_Kb` s.t. `J_c dq = 0`, `J_s dq = dx`.
fn com_response(
    model: &Model,
    ws: &Workspace,
    dy: &Dynamics,
    b: &mut Buffers,
    kb: &[f64; BASE_ROWS],
    tol: f64,
) -> Option<[[f64; 3]; 2]> {
    let nv = model.nq() + 6;
    let nc = b.jc.nrows();
    b.kkt.fill(0.0);
    for i in 0..nv {
        for j in 0..=i {
            let mut x = 0.0;
            for r in 0..BASE_ROWS {
                x += b.jb[(r, i)] * kb[r] * b.jb[(r, j)];
            }
            b.kkt[(i, j)] = x;
            b.kkt[(j, i)] = x;
        }
        for r in 0..nc {
            b.kkt[(i, nv + r)] = b.jc[(r, i)];
            b.kkt[(nv + r, i)] = b.jc[(r, i)];
        }
        for r in 0..FOOT_ROWS {
            b.kkt[(i, nv + nc + r)] = b.js[(r, i)];
            b.kkt[(nv + nc + r, i)] = b.js[(r, i)];
        }
    }
    if !dense::lu(&mut b.kkt, &mut b.perm, tol) {
        return None;
    }
    dynamics::com_jacobian(ws, dy, &mut b.jcom);
    let mut map = [[0.0; 3]; 2];
    for axis in 0..3 {
        b.krhs.fill(0.0);
        b.krhs[nv + nc + axis] = 1.0;
        dense::lu_solve(&b.kkt, &b.perm, &b.krhs, &mut b.ksol);
        for (r, row) in map.iter_mut().enumerate() {
            let mut x = 0.0;
            for i in 0..nv {
                x += b.jcom[(r, i)] * b.ksol[i];
            }
            row[axis] = x;
        }
    }
    map.iter().flatten().all(|x| x.is_finite()).then_some(map)
}

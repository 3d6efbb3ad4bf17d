//! What goes into an update and what comes out: the measured state, the
//! command, the output and the status.

use nalgebra::{Isometry3, UnitQuaternion, Vector3, Vector6};

use crate::controller::Controller;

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
    /// A force the foot is to apply to the environment (N, world; the
    /// FFP's `f`), which the controller balances as a known load: the
    /// environment's `-f` on the foot's contact point is compensated like
    /// gravity, so the foot holds its impedance and the stance forces and
    /// torques carry `f` (eq. 15-16 with `lambda_0 = -f`). Zero for free
    /// motion.
    pub foot_force: Vector3<f64>,
    /// A force the foot already applies through its impedance (N, world):
    /// pressing on a wall, its estimate from the last update
    /// ([`crate::Output::estimated_force`]). Not compensated (the
    /// impedance makes it, and compensating it would add it twice); it
    /// only enters the stance-force prediction of eq. 15, so that eq. 16
    /// keeps the stance feet in their cones with the push included. Its
    /// torque `tau_c` moves only internal forces, so the motion is the
    /// same whatever this is. Zero when nothing is touched.
    pub foot_contact: Vector3<f64>,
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
    /// The foot's damping matrix `D_s` this update, row by row (N s/m;
    /// N m s/rad; symmetric, full under [`crate::Damping::Ratio`]).
    pub foot_damping: [[f64; FOOT_ROWS]; FOOT_ROWS],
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
    /// offset (m, world), when [`crate::Settings::com_map`] is on and the
    /// configuration allows it.
    pub com_map: Option<[[f64; 3]; 2]>,
}

impl Output {
    /// An output sized for `controller`.
    pub fn new(controller: &Controller) -> Self {
        let n = controller.model().nq();
        Output {
            tau: vec![0.0; n],
            motion_torque: vec![0.0; n],
            constraint_torque: vec![0.0; n],
            contact_forces: vec![Vector3::zeros(); controller.model().legs().len()],
            qdd: vec![0.0; n + 6],
            foot_error: [0.0; FOOT_ROWS],
            foot_damping: [[0.0; FOOT_ROWS]; FOOT_ROWS],
            base_error: [0.0; BASE_ROWS],
            external_wrench: [0.0; FOOT_ROWS],
            estimated_force: Vector3::zeros(),
            violation: 0.0,
            unbalanced: 0.0,
            qp_iterations: 0,
            com_map: None,
        }
    }

    pub(crate) fn clear(&mut self) {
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
        self.foot_damping = [[0.0; FOOT_ROWS]; FOOT_ROWS];
        self.base_error = [0.0; BASE_ROWS];
        self.external_wrench = [0.0; FOOT_ROWS];
        self.estimated_force = Vector3::zeros();
        self.violation = 0.0;
        self.unbalanced = 0.0;
        self.qp_iterations = 0;
        self.com_map = None;
    }
}

/// Whether every number of the command is finite and its rotations unit.
pub(crate) fn command_ok(c: &Command) -> bool {
    let vecs = [
        c.foot_position,
        c.foot_velocity,
        c.foot_acceleration,
        c.foot_angular_velocity,
        c.foot_angular_acceleration,
        c.base_pose.translation.vector,
        c.foot_force,
        c.foot_contact,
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

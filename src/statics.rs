//! Statics: gravity torques and the whole-body evaluation a solve starts from.
//!
//! With `q_dot = q_ddot = 0` the joint rows of the equations of motion reduce
//! to `tau_i = g_i(q) - J_i^T lambda_i` (ffp-model.md), where `g = dV/dq` is
//! the gradient of the potential energy `V = -sum_b m_b g . c_b`.

use nalgebra::Vector3;

use crate::config::Config;
use crate::kinematics::{self, Workspace};
use crate::robot::{JointKind, Model};

/// Gravity torques `g_k = dV/dq_k` of every joint into `ws.gravity_torques`.
///
/// For a revolute joint with world axis `a` at `o`, carrying a subtree of mass
/// `M` and first moment `S`: `g_k = -gravity . (a x (S - M o))`; for a
/// prismatic joint `g_k = -M gravity . a`. Needs
/// [`kinematics::forward_kinematics`] and [`kinematics::mass_distribution`].
pub fn gravity_torques(model: &Model, ws: &mut Workspace, gravity: &Vector3<f64>) {
    for (k, joint) in model.joints().iter().enumerate() {
        let b = Model::joint_body(k);
        let m = ws.subtree_mass[b];
        let a = ws.joint_axis_world[k];
        ws.gravity_torques[k] = match joint.kind {
            JointKind::Revolute | JointKind::Continuous => {
                let lever = ws.subtree_moment[b] - ws.joint_origin_world[k] * m;
                -gravity.dot(&a.cross(&lever))
            }
            JointKind::Prismatic => -m * gravity.dot(&a),
        };
    }
}

/// One full model evaluation for `config`: forward kinematics, mass and CoM,
/// every leg's contact point and Jacobian, and every joint's gravity torque.
/// Allocation-free; results are in `ws`.
pub fn evaluate(model: &Model, ws: &mut Workspace, config: &Config) {
    kinematics::forward_kinematics(model, ws, &config.world_from_base, &config.q);
    kinematics::mass_distribution(model, ws);
    kinematics::contacts_and_jacobians(model, ws, &config.contact_normals, config.foot_radius);
    gravity_torques(model, ws, &config.gravity);
}

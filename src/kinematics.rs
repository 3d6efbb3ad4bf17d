//! Forward kinematics, contact points, contact Jacobians and the centre of mass.
//!
//! Free functions over `(&Model, &mut Workspace)`, in the manner of Pinocchio:
//! the model never changes, the workspace holds every intermediate value and is
//! allocated once ([`Workspace::new`]), so no evaluation allocates.
//!
//! Frames are in the names: `world_from_body[b]` maps body-frame coordinates
//! to world coordinates; every vector stored here is in the world frame.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::robot::{JointKind, Model};

/// Every intermediate value of one model evaluation, sized for one model.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Pose of each body in the world.
    pub world_from_body: Vec<Isometry3<f64>>,
    /// Unit axis of each joint, world frame.
    pub joint_axis_world: Vec<Vector3<f64>>,
    /// Origin of each joint, world frame (m).
    pub joint_origin_world: Vec<Vector3<f64>>,
    /// Mass of the subtree rooted at each body (kg).
    pub subtree_mass: Vec<f64>,
    /// First moment `sum m c` of the subtree rooted at each body, world (kg m).
    pub subtree_moment: Vec<Vector3<f64>>,
    /// Contact point of each leg, world (m).
    pub contacts: Vec<Vector3<f64>>,
    /// World-frame linear Jacobian of each leg's contact point (as a point
    /// fixed on the foot body) w.r.t. that leg's three joints, columns in the
    /// leg's joint order (m/rad).
    pub jacobians: Vec<Matrix3<f64>>,
    /// Static gravity torque of every joint, `g = dV/dq` (Nm or N).
    pub gravity_torques: Vec<f64>,
}

impl Workspace {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Self {
        let nb = model.bodies().len();
        let nq = model.nq();
        let nl = model.legs().len();
        Workspace {
            world_from_body: vec![Isometry3::identity(); nb],
            joint_axis_world: vec![Vector3::zeros(); nq],
            joint_origin_world: vec![Vector3::zeros(); nq],
            subtree_mass: vec![0.0; nb],
            subtree_moment: vec![Vector3::zeros(); nb],
            contacts: vec![Vector3::zeros(); nl],
            jacobians: vec![Matrix3::zeros(); nl],
            gravity_torques: vec![0.0; nq],
        }
    }

    /// Whether this workspace has the sizes `model` needs.
    pub fn fits(&self, model: &Model) -> bool {
        self.world_from_body.len() == model.bodies().len()
            && self.joint_axis_world.len() == model.nq()
            && self.contacts.len() == model.legs().len()
    }

    /// Total mass after [`mass_distribution`] (kg).
    pub fn mass(&self) -> f64 {
        self.subtree_mass[0]
    }

    /// Centre of mass in the world after [`mass_distribution`] (m).
    pub fn com(&self) -> Vector3<f64> {
        self.subtree_moment[0] / self.subtree_mass[0]
    }
}

/// Pose of every body and the world axis and origin of every joint.
///
/// `q` holds one entry per model joint, in model order (rad or m).
pub fn forward_kinematics(
    model: &Model,
    ws: &mut Workspace,
    world_from_base: &Isometry3<f64>,
    q: &[f64],
) {
    debug_assert!(ws.fits(model));
    assert_eq!(q.len(), model.nq(), "q has the wrong length");
    ws.world_from_body[0] = *world_from_base;
    update_joints(model, ws, q, 0, |_| true);
}

/// [`forward_kinematics`] for the bodies below joint `root` only, after only
/// joints there changed (the rest of `ws` must be current): an inverse
/// kinematics step on one leg costs a quarter of a full pass. Gives the same
/// values as the full pass.
pub fn forward_kinematics_below(model: &Model, ws: &mut Workspace, q: &[f64], root: usize) {
    debug_assert!(ws.fits(model));
    assert_eq!(q.len(), model.nq(), "q has the wrong length");
    update_joints(model, ws, q, root, |b| model.is_ancestor_joint(root, b));
}

/// Poses of the bodies moved by joints `first..` that `below(body)` selects.
fn update_joints(
    model: &Model,
    ws: &mut Workspace,
    q: &[f64],
    first: usize,
    below: impl Fn(usize) -> bool,
) {
    for (k, joint) in model.joints().iter().enumerate().skip(first) {
        let b = Model::joint_body(k);
        if !below(b) {
            continue;
        }
        let body = &model.bodies()[b];
        let parent = body.parent.unwrap_or(0);
        let world_from_joint = ws.world_from_body[parent] * body.parent_from_joint;
        let motion = match joint.kind {
            JointKind::Revolute | JointKind::Continuous => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&joint.axis, q[k]),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(joint.axis.into_inner() * q[k]),
                UnitQuaternion::identity(),
            ),
        };
        ws.joint_axis_world[k] = world_from_joint.rotation * joint.axis.into_inner();
        ws.joint_origin_world[k] = world_from_joint.translation.vector;
        ws.world_from_body[b] = world_from_joint * motion;
    }
}

/// Subtree masses and first moments; then [`Workspace::com`] is the CoM.
/// Needs [`forward_kinematics`] first.
pub fn mass_distribution(model: &Model, ws: &mut Workspace) {
    let bodies = model.bodies();
    for (b, body) in bodies.iter().enumerate() {
        ws.subtree_mass[b] = body.mass;
        ws.subtree_moment[b] =
            (ws.world_from_body[b] * nalgebra::Point3::from(body.com)).coords * body.mass;
    }
    // Children come after parents, so a reverse sweep accumulates subtrees.
    for b in (1..bodies.len()).rev() {
        let p = bodies[b].parent.unwrap_or(0);
        let (m, s) = (ws.subtree_mass[b], ws.subtree_moment[b]);
        ws.subtree_mass[p] += m;
        ws.subtree_moment[p] += s;
    }
}

/// World position of frame `frame`'s origin (m). Needs [`forward_kinematics`].
pub fn frame_origin(model: &Model, ws: &Workspace, frame: usize) -> Vector3<f64> {
    let f = model.frame(frame);
    (ws.world_from_body[f.body] * f.body_from_frame)
        .translation
        .vector
}

/// Contact point of leg `leg`: its foot frame origin moved by `radius` along
/// `-normal` (world). Needs [`forward_kinematics`].
pub fn contact_point(
    model: &Model,
    ws: &Workspace,
    leg: usize,
    normal: &Vector3<f64>,
    radius: f64,
) -> Vector3<f64> {
    frame_origin(model, ws, model.legs()[leg].foot_frame) - normal * radius
}

/// World-frame linear Jacobian of `point` (world), taken as a point fixed on
/// the foot body of leg `leg`, w.r.t. the leg's three joints. Needs
/// [`forward_kinematics`].
pub fn point_jacobian(
    model: &Model,
    ws: &Workspace,
    leg: usize,
    point: &Vector3<f64>,
) -> Matrix3<f64> {
    let mut jac = Matrix3::zeros();
    for (c, &k) in model.legs()[leg].joints.iter().enumerate() {
        let a = ws.joint_axis_world[k];
        let col = match model.joints()[k].kind {
            JointKind::Revolute | JointKind::Continuous => {
                a.cross(&(point - ws.joint_origin_world[k]))
            }
            JointKind::Prismatic => a,
        };
        jac.set_column(c, &col);
    }
    jac
}

/// Contact points and contact Jacobians of every leg into the workspace.
/// `normals[i]` is leg `i`'s contact normal (world, unit), `radius` the foot
/// radius (m). Needs [`forward_kinematics`].
pub fn contacts_and_jacobians(
    model: &Model,
    ws: &mut Workspace,
    normals: &[Vector3<f64>],
    radius: f64,
) {
    for (leg, normal) in normals.iter().enumerate().take(model.legs().len()) {
        let p = contact_point(model, ws, leg, normal, radius);
        ws.contacts[leg] = p;
        ws.jacobians[leg] = point_jacobian(model, ws, leg, &p);
    }
}

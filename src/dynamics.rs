//! Floating-base rigid-body dynamics: `M(q) qdd + h(q, v) = S^T tau + sum_i
//! J_i^T lambda_i` (`docs/ffp-model.md`, "Dynamics").
//!
//! Conventions: `v` is the base twist in the base frame (linear velocity of
//! the base origin, then angular velocity), then the joint rates in model
//! order; `nv = 6 + nq`. Internally every motion and force is a spatial
//! vector in world coordinates about the world origin (angular part first),
//! which the world poses of [`crate::kinematics`] give directly: column `j`
//! of the motion subspace is `S_j = (omega_j, v_j)`, the twist of unit
//! velocity `j`.
//!
//! The algorithms: velocities and the accelerations at `qdd = 0` down the
//! tree, Newton-Euler forces up it (`h`, recursive Newton-Euler; `g` is `h`
//! at `v = 0`), composite inertias up it (`M`, composite rigid body), and
//! Jacobians of points and frames from the columns. Free functions over a
//! preallocated [`Dynamics`] workspace: no evaluation allocates.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};

use crate::kinematics::{self, Workspace};
use crate::robot::{JointKind, Model};

/// Every value of one dynamics evaluation, sized for one model.
#[derive(Debug, Clone)]
pub struct Dynamics {
    /// Number of velocity coordinates, `6 + nq`.
    pub nv: usize,
    /// Joint-space inertia `M` (nv x nv, symmetric positive definite).
    pub mass_matrix: DMatrix<f64>,
    /// Nonlinear effects `h = C(q, v) v + g(q)`.
    pub nonlinear: DVector<f64>,
    /// Generalised gravity `g(q) = h(q, 0)`.
    pub gravity: DVector<f64>,
    /// Motion subspace columns (world, about the origin), one per coordinate.
    columns: Vec<Vector6<f64>>,
    /// The body each column moves (0 for the base's six).
    column_body: Vec<usize>,
    /// Spatial velocity of each body.
    velocity: Vec<Vector6<f64>>,
    /// Spatial acceleration of each body at `qdd = 0`, without gravity.
    bias_acceleration: Vec<Vector6<f64>>,
    /// Wrench (moment about the origin, force) each subtree needs.
    wrench: Vec<Vector6<f64>>,
    /// Composite spatial inertia of each subtree (world, about the origin).
    composite: Vec<Matrix6<f64>>,
    /// Each body's centre of mass (world).
    com: Vec<Vector3<f64>>,
    /// Each body's rotational inertia about its centre of mass (world axes).
    inertia: Vec<Matrix3<f64>>,
}

impl Dynamics {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Self {
        let nb = model.bodies().len();
        let nv = 6 + model.nq();
        let column_body = (0..nv).map(|j| if j < 6 { 0 } else { j - 5 }).collect();
        Dynamics {
            nv,
            mass_matrix: DMatrix::zeros(nv, nv),
            nonlinear: DVector::zeros(nv),
            gravity: DVector::zeros(nv),
            columns: vec![Vector6::zeros(); nv],
            column_body,
            velocity: vec![Vector6::zeros(); nb],
            bias_acceleration: vec![Vector6::zeros(); nb],
            wrench: vec![Vector6::zeros(); nb],
            composite: vec![Matrix6::zeros(); nb],
            com: vec![Vector3::zeros(); nb],
            inertia: vec![Matrix3::zeros(); nb],
        }
    }
}

fn ang(x: &Vector6<f64>) -> Vector3<f64> {
    x.fixed_rows::<3>(0).into_owned()
}

fn lin(x: &Vector6<f64>) -> Vector3<f64> {
    x.fixed_rows::<3>(3).into_owned()
}

fn spatial(a: Vector3<f64>, l: Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, l.x, l.y, l.z)
}

/// Motion cross product `x xm y`.
fn cross_motion(x: &Vector6<f64>, y: &Vector6<f64>) -> Vector6<f64> {
    let (w, v) = (ang(x), lin(x));
    spatial(w.cross(&ang(y)), w.cross(&lin(y)) + v.cross(&ang(y)))
}

fn skew(c: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -c.z, c.y, c.z, 0.0, -c.x, -c.y, c.x, 0.0)
}

/// Whether the coordinate `j` moves body `b` (its body is `b` or an
/// ancestor of it).
fn moves(model: &Model, j: usize, b: usize) -> bool {
    j < 6 || model.is_ancestor_joint(j - 6, b)
}

/// Evaluate `M`, `h` and `g` at the configuration of `ws` (after
/// [`kinematics::forward_kinematics`]) and the generalised velocity `v`
/// (`nv` entries), with `gravity` (world, m/s^2).
///
/// # Panics
/// If `v` does not have `nv` entries or `dy` was made for another model.
pub fn evaluate(
    model: &Model,
    ws: &Workspace,
    dy: &mut Dynamics,
    v: &[f64],
    gravity: &Vector3<f64>,
) {
    assert_eq!(v.len(), dy.nv, "v has the wrong length");
    // Every body's CoM and inertia in the world, once for the three passes.
    for (b, body) in model.bodies().iter().enumerate() {
        let pose = &ws.world_from_body[b];
        dy.com[b] = (pose * nalgebra::Point3::from(body.com)).coords;
        let r = pose.rotation.to_rotation_matrix();
        dy.inertia[b] = r.matrix() * body.inertia * r.matrix().transpose();
    }
    motion_columns(model, ws, dy);
    velocities(model, dy, v);
    newton_euler(model, dy, gravity, true);
    for j in 0..dy.nv {
        dy.nonlinear[j] = dy.columns[j].dot(&dy.wrench[dy.column_body[j]]);
    }
    newton_euler(model, dy, gravity, false);
    for j in 0..dy.nv {
        dy.gravity[j] = dy.columns[j].dot(&dy.wrench[dy.column_body[j]]);
    }
    composite_inertia(model, dy);
}

/// The motion subspace columns at the current configuration.
fn motion_columns(model: &Model, ws: &Workspace, dy: &mut Dynamics) {
    let base = &ws.world_from_body[0];
    let p = base.translation.vector;
    for j in 0..3 {
        let e = base.rotation * Vector3::ith(j, 1.0);
        // Linear: the base translates along e. Angular: it turns about its
        // origin p, so the point at the world origin moves by e x (0 - p).
        dy.columns[j] = spatial(Vector3::zeros(), e);
        dy.columns[3 + j] = spatial(e, p.cross(&e));
    }
    for (k, joint) in model.joints().iter().enumerate() {
        let (a, o) = (ws.joint_axis_world[k], ws.joint_origin_world[k]);
        dy.columns[6 + k] = match joint.kind {
            JointKind::Revolute | JointKind::Continuous => spatial(a, o.cross(&a)),
            JointKind::Prismatic => spatial(Vector3::zeros(), a),
        };
    }
}

/// Body velocities and the accelerations at `qdd = 0` (no gravity). The
/// base's columns move with it, so its own bias term `V x V` is zero.
fn velocities(model: &Model, dy: &mut Dynamics, v: &[f64]) {
    let mut v0 = Vector6::zeros();
    for j in 0..6 {
        v0 += dy.columns[j] * v[j];
    }
    dy.velocity[0] = v0;
    dy.bias_acceleration[0] = Vector6::zeros();
    for k in 0..model.nq() {
        let b = Model::joint_body(k);
        let parent = model.bodies()[b].parent.unwrap_or(0);
        let s = dy.columns[6 + k];
        let vb = dy.velocity[parent] + s * v[6 + k];
        dy.velocity[b] = vb;
        dy.bias_acceleration[b] = dy.bias_acceleration[parent] + cross_motion(&vb, &s) * v[6 + k];
    }
}

/// The wrench each subtree needs for the bias accelerations (or, with
/// `moving` false, to hold still against gravity), summed up the tree.
fn newton_euler(model: &Model, dy: &mut Dynamics, gravity: &Vector3<f64>, moving: bool) {
    for (b, body) in model.bodies().iter().enumerate() {
        let (c, ic) = (dy.com[b], dy.inertia[b]);
        let (vb, ab) = if moving {
            (dy.velocity[b], dy.bias_acceleration[b])
        } else {
            (Vector6::zeros(), Vector6::zeros())
        };
        let (w, a_ang) = (ang(&vb), ang(&ab));
        let vc = lin(&vb) + w.cross(&c);
        let ac = lin(&ab) + a_ang.cross(&c) + w.cross(&vc);
        let force = body.mass * (ac - gravity);
        let moment = ic * a_ang + w.cross(&(ic * w)) + c.cross(&force);
        dy.wrench[b] = spatial(moment, force);
    }
    for b in (1..model.bodies().len()).rev() {
        let p = model.bodies()[b].parent.unwrap_or(0);
        let wb = dy.wrench[b];
        dy.wrench[p] += wb;
    }
}

/// Composite inertias up the tree, then `M_ij = S_i . Ic_b S_j` for `j`
/// moving the body `b` of column `i`.
fn composite_inertia(model: &Model, dy: &mut Dynamics) {
    for (b, body) in model.bodies().iter().enumerate() {
        let (c, ic) = (dy.com[b], dy.inertia[b]);
        let cx = skew(&c);
        let m = body.mass;
        let mut i6 = Matrix6::zeros();
        i6.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(ic + m * cx * cx.transpose()));
        i6.fixed_view_mut::<3, 3>(0, 3).copy_from(&(m * cx));
        i6.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(m * cx.transpose()));
        i6.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * m));
        dy.composite[b] = i6;
    }
    for b in (1..model.bodies().len()).rev() {
        let p = model.bodies()[b].parent.unwrap_or(0);
        let cb = dy.composite[b];
        dy.composite[p] += cb;
    }
    for i in 0..dy.nv {
        let b = dy.column_body[i];
        let f = dy.composite[b] * dy.columns[i];
        for j in 0..=i {
            let value = if moves(model, j, b) {
                dy.columns[j].dot(&f)
            } else {
                0.0
            };
            dy.mass_matrix[(i, j)] = value;
            dy.mass_matrix[(j, i)] = value;
        }
    }
}

/// The 3 x nv world-frame Jacobian of `point` (world) as a point fixed on
/// body `body`, into `out`. Needs [`evaluate`] (for the columns).
pub fn point_jacobian(
    model: &Model,
    dy: &Dynamics,
    body: usize,
    point: &Vector3<f64>,
    out: &mut DMatrix<f64>,
) {
    jacobian_columns(model, dy, body, point, out, false);
}

/// The columns of a point's Jacobian: its velocity (and with `angular`
/// the body's angular velocity below it) per unit velocity coordinate.
fn jacobian_columns(
    model: &Model,
    dy: &Dynamics,
    body: usize,
    point: &Vector3<f64>,
    out: &mut DMatrix<f64>,
    angular: bool,
) {
    out.fill(0.0);
    for j in 0..dy.nv {
        if moves(model, j, body) {
            let s = &dy.columns[j];
            let v = lin(s) + ang(s).cross(point);
            out.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
            if angular {
                out.fixed_view_mut::<3, 1>(3, j).copy_from(&ang(s));
            }
        }
    }
}

/// The acceleration of `point` (world), fixed on body `body`, when
/// `qdd = 0`: `Jdot v`. Needs [`evaluate`].
pub fn point_bias_acceleration(dy: &Dynamics, body: usize, point: &Vector3<f64>) -> Vector3<f64> {
    let (vb, ab) = (&dy.velocity[body], &dy.bias_acceleration[body]);
    let w = ang(vb);
    let vp = lin(vb) + w.cross(point);
    lin(ab) + ang(ab).cross(point) + w.cross(&vp)
}

/// The 6 x nv Jacobian of the point `point` (world) fixed on body `body`:
/// rows 0-2 its world velocity, rows 3-5 the body's world angular
/// velocity, into `out`. Needs [`evaluate`].
pub fn body_jacobian(
    model: &Model,
    dy: &Dynamics,
    body: usize,
    point: &Vector3<f64>,
    out: &mut DMatrix<f64>,
) {
    jacobian_columns(model, dy, body, point, out, true);
}

/// `Jdot v` of [`body_jacobian`]: the acceleration of `point` (world, fixed
/// on `body`) and the body's angular acceleration when `qdd = 0`, in the
/// same row order. Needs [`evaluate`].
pub fn body_bias_acceleration(dy: &Dynamics, body: usize, point: &Vector3<f64>) -> Vector6<f64> {
    let a = point_bias_acceleration(dy, body, point);
    // The angular part of a spatial acceleration is the angular
    // acceleration itself, whatever the reference point.
    let w = ang(&dy.bias_acceleration[body]);
    Vector6::new(a.x, a.y, a.z, w.x, w.y, w.z)
}

/// The 6 x nv Jacobian of frame `frame`: rows 0-2 the world velocity of its
/// origin, rows 3-5 its world angular velocity, into `out`. Needs
/// [`evaluate`].
pub fn frame_jacobian(
    model: &Model,
    ws: &Workspace,
    dy: &Dynamics,
    frame: usize,
    out: &mut DMatrix<f64>,
) {
    let f = model.frame(frame);
    let p = kinematics::frame_origin(model, ws, frame);
    body_jacobian(model, dy, f.body, &p, out);
}

/// The 6 x nv Jacobian of the base: rows 0-2 the world velocity of the
/// base origin, rows 3-5 the base's world angular velocity, into `out`.
/// Needs [`evaluate`].
pub fn base_jacobian(model: &Model, ws: &Workspace, dy: &Dynamics, out: &mut DMatrix<f64>) {
    let p = ws.world_from_body[0].translation.vector;
    body_jacobian(model, dy, 0, &p, out);
}

/// The 3 x nv Jacobian of the centre of mass (world), into `out`. Needs
/// [`evaluate`] and [`kinematics::mass_distribution`].
pub fn com_jacobian(ws: &Workspace, dy: &Dynamics, out: &mut DMatrix<f64>) {
    out.fill(0.0);
    let total = ws.mass();
    if total <= 0.0 {
        return;
    }
    for j in 0..dy.nv {
        let s = &dy.columns[j];
        // The moved subtree's mass and first moment: the columns of body
        // b's ancestors move all of b's subtree.
        let b = dy.column_body[j];
        let v = lin(s) * ws.subtree_mass[b] + ang(s).cross(&ws.subtree_moment[b]);
        out.fixed_view_mut::<3, 1>(0, j).copy_from(&(v / total));
    }
}

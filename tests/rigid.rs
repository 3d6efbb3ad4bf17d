//! A dynamics-only simulation for the controller's tests: the stance feet
//! held by bilateral point constraints, forward dynamics from the KKT
//! system of `M qdd + h = S^T tau + J_c^T lambda + J_f^T F`,
//! `J_c qdd = -Jdot_c v` (nalgebra's LU, independent of the controller's
//! projections), semi-implicit Euler on SE(3) x R^n.

use ffp::dynamics::{self, Dynamics};
use ffp::kinematics::{self, Workspace};
use ffp::{Case, Config};
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};

/// The state of the simulated robot.
#[derive(Debug, Clone)]
pub struct Robot {
    pub pose: Isometry3<f64>,
    pub q: Vec<f64>,
    pub v: Vec<f64>,
}

impl Robot {
    /// At rest in the case's configuration.
    pub fn at_rest(case: &Case) -> Self {
        Robot {
            pose: case.config.world_from_base,
            q: case.config.q.clone(),
            v: vec![0.0; 6 + case.model.nq()],
        }
    }
}

/// The centre of mass (world) at `robot`'s configuration.
pub fn com(case: &Case, robot: &Robot) -> Vector3<f64> {
    let model = &case.model;
    let mut ws = Workspace::new(model);
    kinematics::forward_kinematics(model, &mut ws, &robot.pose, &robot.q);
    kinematics::mass_distribution(model, &mut ws);
    ws.com()
}

/// Forward dynamics and its by-products at one state.
pub struct Forward {
    pub qdd: DVector<f64>,
    /// Force of the ground on each stance foot, in stance order.
    pub lambda: Vec<Vector3<f64>>,
    pub ws: Workspace,
    pub dy: Dynamics,
}

/// The stance contact points (world) at `robot`'s configuration.
pub fn contact_points(case: &Case, robot: &Robot) -> Vec<Vector3<f64>> {
    let (model, cfg) = (&case.model, &case.config);
    let mut ws = Workspace::new(model);
    kinematics::forward_kinematics(model, &mut ws, &robot.pose, &robot.q);
    cfg.stance_legs
        .iter()
        .map(|&l| {
            kinematics::contact_point(model, &ws, l, &cfg.contact_normals[l], cfg.foot_radius)
        })
        .collect()
}

/// `qdd` and the stance forces for joint torques `tau` and a force
/// `f_foot` (world) on the manipulating foot's contact point (where the
/// FFP's force acts, `docs/ffp-model.md`). With `anchor`
/// (the stance points to hold), Baumgarte terms pull drifted contacts back
/// (stiffness `k`, critical damping); without, the constraint is exact in
/// acceleration.
pub fn forward(
    case: &Case,
    cfg: &Config,
    robot: &Robot,
    tau: &[f64],
    f_foot: &Vector3<f64>,
    anchor: Option<(&[Vector3<f64>], f64)>,
) -> Forward {
    forward_at(case, cfg, robot, tau, f_foot, false, anchor)
}

/// [`forward`] with the foot's force on its frame origin (`at_origin`),
/// the foot task's point, where eq. 11 holds with the force as it is.
pub fn forward_at(
    case: &Case,
    cfg: &Config,
    robot: &Robot,
    tau: &[f64],
    f_foot: &Vector3<f64>,
    at_origin: bool,
    anchor: Option<(&[Vector3<f64>], f64)>,
) -> Forward {
    let model = &case.model;
    let (n, nv) = (model.nq(), model.nq() + 6);
    let k = cfg.stance_legs.len();
    let mut ws = Workspace::new(model);
    kinematics::forward_kinematics(model, &mut ws, &robot.pose, &robot.q);
    kinematics::mass_distribution(model, &mut ws);
    let mut dy = Dynamics::new(model);
    dynamics::evaluate(model, &ws, &mut dy, &robot.v, &cfg.gravity);
    let v = DVector::from_column_slice(&robot.v);
    let size = nv + 3 * k;
    let mut a = DMatrix::zeros(size, size);
    let mut rhs = DVector::zeros(size);
    a.view_mut((0, 0), (nv, nv)).copy_from(&dy.mass_matrix);
    for i in 0..nv {
        rhs[i] = -dy.nonlinear[i] + if i >= 6 { tau[i - 6] } else { 0.0 };
    }
    let frame = model.legs()[cfg.manip_leg].foot_frame;
    let leg = cfg.manip_leg;
    let pf = if at_origin {
        kinematics::frame_origin(model, &ws, frame)
    } else {
        kinematics::contact_point(model, &ws, leg, &cfg.contact_normals[leg], cfg.foot_radius)
    };
    let mut j = DMatrix::zeros(3, nv);
    dynamics::point_jacobian(model, &dy, model.frame(frame).body, &pf, &mut j);
    let push = j.transpose() * f_foot;
    for i in 0..nv {
        rhs[i] += push[i];
    }
    for (i, &leg) in cfg.stance_legs.iter().enumerate() {
        let body = model.frame(model.legs()[leg].foot_frame).body;
        let p =
            kinematics::contact_point(model, &ws, leg, &cfg.contact_normals[leg], cfg.foot_radius);
        dynamics::point_jacobian(model, &dy, body, &p, &mut j);
        let bias = dynamics::point_bias_acceleration(&dy, body, &p);
        // [M -J^T; J 0] [qdd; lambda] = [S^T tau - h + J_f^T F; -Jdot v - ...]
        a.view_mut((0, nv + 3 * i), (nv, 3))
            .copy_from(&(-j.transpose()));
        a.view_mut((nv + 3 * i, 0), (3, nv)).copy_from(&j);
        let mut target = -bias;
        if let Some((points, stiffness)) = anchor {
            let vel = &j * &v;
            let vel = Vector3::new(vel[0], vel[1], vel[2]);
            target -= 2.0 * stiffness.sqrt() * vel + stiffness * (p - points[i]);
        }
        rhs.rows_mut(nv + 3 * i, 3).copy_from(&target);
    }
    let x = a.lu().solve(&rhs).expect("the KKT system is regular");
    let _ = n;
    Forward {
        qdd: x.rows(0, nv).into_owned(),
        lambda: (0..k)
            .map(|i| Vector3::new(x[nv + 3 * i], x[nv + 3 * i + 1], x[nv + 3 * i + 2]))
            .collect(),
        ws,
        dy,
    }
}

/// One semi-implicit Euler step of `dt` with acceleration `qdd`.
pub fn step(robot: &mut Robot, qdd: &DVector<f64>, dt: f64) {
    for (v, a) in robot.v.iter_mut().zip(qdd.iter()) {
        *v += dt * a;
    }
    let (lin, ang) = (
        Vector3::new(robot.v[0], robot.v[1], robot.v[2]),
        Vector3::new(robot.v[3], robot.v[4], robot.v[5]),
    );
    // The base twist is in the base frame: compose on the right.
    let delta = Isometry3::from_parts(
        Translation3::from(lin * dt),
        UnitQuaternion::from_scaled_axis(ang * dt),
    );
    robot.pose *= delta;
    robot.pose.rotation.renormalize();
    for (q, v) in robot.q.iter_mut().zip(&robot.v[6..]) {
        *q += dt * v;
    }
}

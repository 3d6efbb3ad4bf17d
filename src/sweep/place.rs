//! One cell's configuration: the base from the key, the stance feet at
//! their nominal ground points, the manipulating foot placed by inverse
//! kinematics (Newton on each leg's 3x3 contact Jacobian; see the module
//! doc of [`super`]).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::spec::Spec;
use crate::config::Config;
use crate::kinematics::{self, Workspace};
use crate::robot::Model;

/// Place leg `leg`'s contact point at `target` (world) by Newton from the
/// current angles; false when it fails (see the module doc). `ws` must hold
/// the current poses of `cfg` (only the leg's bodies are updated here).
fn place_leg(
    model: &Model,
    ws: &mut Workspace,
    cfg: &mut Config,
    leg: usize,
    target: &Vector3<f64>,
    knee_sign: f64,
) -> bool {
    let joints = model.legs()[leg].joints;
    for _ in 0..50 {
        kinematics::forward_kinematics_below(model, ws, &cfg.q, joints[0]);
        let p =
            kinematics::contact_point(model, ws, leg, &cfg.contact_normals[leg], cfg.foot_radius);
        let err = target - p;
        if err.norm() < 1e-9 {
            let inside = joints.iter().all(|&j| {
                let [a, b] = model.joints()[j].position_limits;
                cfg.q[j] >= a && cfg.q[j] <= b
            });
            return inside && cfg.q[joints[2]] * knee_sign > 0.0;
        }
        let jac = kinematics::point_jacobian(model, ws, leg, &p);
        let Some(dq) = jac.lu().solve(&err) else {
            return false;
        };
        // Damped step: at most 0.3 rad per joint per iteration.
        let s = (0.3 / dq.amax()).min(1.0);
        for c in 0..3 {
            cfg.q[joints[c]] += s * dq[c];
        }
    }
    false
}

/// One cell's configuration: base from the key, stance feet at their
/// nominal ground points, the manipulating foot at its key point.
pub fn cell_config(
    spec: &Spec,
    ws: &mut Workspace,
    key: &[f64],
    ground: &[Vector3<f64>],
    foot0: &Vector3<f64>,
) -> Option<Config> {
    let model = &spec.model;
    let mut cfg = spec.nominal.clone();
    let mut h = spec.nominal.world_from_base.translation.vector.z;
    let (mut roll, mut pitch) = (0.0, 0.0);
    let mut foot = *foot0;
    let mut by_joints = false;
    for (a, &v) in spec.axes.iter().zip(key) {
        match a.name.as_str() {
            "foot_x" => foot.x = v,
            "foot_y" => foot.y = v,
            "foot_z" => foot.z = v,
            "base_height" => h = v,
            "roll" => roll = v,
            "pitch" => pitch = v,
            name => {
                if let Some(k) = model.joint_index(name) {
                    cfg.q[k] = v;
                    by_joints = true;
                }
            }
        }
    }
    cfg.world_from_base = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, h),
        UnitQuaternion::from_euler_angles(roll, pitch, 0.0),
    );
    // Every pose once; each leg's Newton steps then update its own bodies.
    kinematics::forward_kinematics(model, ws, &cfg.world_from_base, &cfg.q);
    for l in 0..model.legs().len() {
        if l == cfg.manip_leg && by_joints {
            // Placed by its joint angles: only the limits to check.
            let inside = model.legs()[l].joints.iter().all(|&j| {
                let [a, b] = model.joints()[j].position_limits;
                cfg.q[j] >= a && cfg.q[j] <= b
            });
            if !inside {
                return None;
            }
            continue;
        }
        let knee = model.legs()[l].joints[2];
        let sign = spec.nominal.q[knee].signum();
        let target = if l == cfg.manip_leg {
            cfg.world_from_base * nalgebra::Point3::from(foot)
        } else {
            nalgebra::Point3::from(ground[l])
        };
        if !place_leg(model, ws, &mut cfg, l, &target.coords, sign) {
            return None;
        }
    }
    Some(cfg)
}

//! Model quantities of one configuration in the `expected.model` schema of
//! `docs/case-format.md`, so `ffp model --json` and reference values compare
//! field by field.

use nalgebra::{Matrix3, Vector3};
use serde_json::{Map, Value, json};

use crate::config::Config;
use crate::kinematics::Workspace;
use crate::robot::Model;

fn vec3(v: &Vector3<f64>) -> Value {
    json!([v.x, v.y, v.z])
}

fn mat3(m: &Matrix3<f64>) -> Value {
    let rows: Vec<Value> = (0..3)
        .map(|r| json!([m[(r, 0)], m[(r, 1)], m[(r, 2)]]))
        .collect();
    Value::Array(rows)
}

/// The `expected.model` object for `config`, from a workspace on which
/// [`crate::statics::evaluate`] has run: `mass`, `com`, `contacts`,
/// `jacobians` (`{leg: {joints, J}}`), `gravity_torques` and `torque_limits`
/// of every leg joint.
pub fn model_json(model: &Model, ws: &Workspace, config: &Config) -> Value {
    let mut contacts = Map::new();
    let mut jacobians = Map::new();
    let mut gravity = Map::new();
    let mut limits = Map::new();
    for (i, leg) in model.legs().iter().enumerate() {
        contacts.insert(leg.name.clone(), vec3(&ws.contacts[i]));
        let names: Vec<&str> = leg
            .joints
            .iter()
            .map(|&k| model.joints()[k].name.as_str())
            .collect();
        jacobians.insert(
            leg.name.clone(),
            json!({"joints": names, "J": mat3(&ws.jacobians[i])}),
        );
        for &k in &leg.joints {
            let name = model.joints()[k].name.clone();
            gravity.insert(name.clone(), json!(ws.gravity_torques[k]));
            limits.insert(name, json!(config.torque_limits[k]));
        }
    }
    json!({
        "mass": ws.mass(),
        "com": vec3(&ws.com()),
        "contacts": contacts,
        "jacobians": jacobians,
        "gravity_torques": gravity,
        "torque_limits": limits,
    })
}

/// The `expected.dynamics` object of `docs/case-format.md`: coordinates,
/// `M`, `h`, `gravity_forces`, every leg's contact Jacobian and `Jdot v`,
/// the manipulating foot frame's 6 x nv Jacobian. `ws` after
/// [`crate::statics::evaluate`], `dy` after [`crate::dynamics::evaluate`]
/// at `config.v`.
pub fn dynamics_json(
    model: &Model,
    ws: &Workspace,
    dy: &crate::dynamics::Dynamics,
    config: &Config,
) -> Value {
    use crate::dynamics;
    let nv = dy.nv;
    let mut coordinates: Vec<String> = [
        "base_vx", "base_vy", "base_vz", "base_wx", "base_wy", "base_wz",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    coordinates.extend(model.joints().iter().map(|j| j.name.clone()));
    let rows = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
            .collect()
    };
    let mut contacts = Map::new();
    let mut jac = nalgebra::DMatrix::zeros(3, nv);
    for (i, leg) in model.legs().iter().enumerate() {
        let body = model.frame(leg.foot_frame).body;
        let p = crate::kinematics::contact_point(
            model,
            ws,
            i,
            &config.contact_normals[i],
            config.foot_radius,
        );
        dynamics::point_jacobian(model, dy, body, &p, &mut jac);
        let a = dynamics::point_bias_acceleration(dy, body, &p);
        contacts.insert(
            leg.name.clone(),
            json!({"J": rows(&jac), "Jdot_v": vec3(&a)}),
        );
    }
    let mut frame = nalgebra::DMatrix::zeros(6, nv);
    dynamics::frame_jacobian(
        model,
        ws,
        dy,
        model.legs()[config.manip_leg].foot_frame,
        &mut frame,
    );
    json!({
        "coordinates": coordinates,
        "M": rows(&dy.mass_matrix),
        "h": dy.nonlinear.iter().copied().collect::<Vec<f64>>(),
        "gravity_forces": dy.gravity.iter().copied().collect::<Vec<f64>>(),
        "contacts": contacts,
        "manip_foot_frame_jacobian": rows(&frame),
    })
}

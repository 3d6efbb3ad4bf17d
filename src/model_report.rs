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

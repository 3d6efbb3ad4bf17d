//! What is reported about one FFP: status, facets, vertices, the smallest
//! infeasible force, ray maxima and support values, in the `expected.ffp`
//! schema of `docs/case-format.md`.

use nalgebra::Vector3;
use serde_json::{Value, json};

use super::{Solution, SolveStatus};
use crate::polytope::{Polytope, linalg};

/// The 64 fixed Fibonacci-sphere directions of the report:
/// `z_i = 1 - (2i+1)/64`, `phi_i = i pi (3 - sqrt 5)`.
pub fn fibonacci_directions() -> Vec<[f64; 3]> {
    fibonacci_sphere(64)
}

/// `n` unit vectors spread evenly over the sphere (the Fibonacci lattice):
/// `z_i = 1 - (2i+1)/n`, `phi_i = i pi (3 - sqrt 5)`.
pub fn fibonacci_sphere(n: usize) -> Vec<[f64; 3]> {
    (0..n)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
            let phi = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
            let r = (1.0 - z * z).sqrt();
            [r * phi.cos(), r * phi.sin(), z]
        })
        .collect()
}

/// Largest `t >= 0` with `t u` in the polytope; `None` when the ray misses
/// it. `slack` (N) is the feasibility tolerance.
pub fn ray_max(p: &Polytope, u: &[f64; 3], slack: f64) -> Option<f64> {
    if p.is_empty() {
        return None;
    }
    // A flat polytope: the equalities fix t (or exclude the ray).
    let mut fixed: Option<f64> = None;
    for (e, f) in p.h.eq_rows() {
        let eu = linalg::dot(e, u);
        if eu.abs() > 1e-12 {
            let t = f / eu;
            if fixed.is_some_and(|t0| (t - t0).abs() * eu.abs() > slack) {
                return None;
            }
            fixed = Some(t);
        } else if f.abs() > slack {
            return None;
        }
    }
    if let Some(t) = fixed {
        let x = [t * u[0], t * u[1], t * u[2]];
        return (t >= -slack && p.h.violation(&x) <= slack).then_some(t.max(0.0));
    }
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    for (a, b) in p.h.rows() {
        let au = linalg::dot(a, u);
        if au > 1e-15 {
            hi = hi.min(b / au);
        } else if au < -1e-15 {
            lo = lo.max(b / au);
        } else if b < -slack {
            return None;
        }
    }
    (hi.is_finite() && hi + slack >= lo).then_some(hi.max(0.0))
}

/// The six rays every report gives, by name.
pub const AXIS_RAYS: [(&str, [f64; 3]); 6] = [
    ("+x", [1.0, 0.0, 0.0]),
    ("-x", [-1.0, 0.0, 0.0]),
    ("+y", [0.0, 1.0, 0.0]),
    ("-y", [0.0, -1.0, 0.0]),
    ("+z", [0.0, 0.0, 1.0]),
    ("-z", [0.0, 0.0, -1.0]),
];

/// Smallest facet offset and its normal.
pub fn min_offset(p: &Polytope) -> Option<(f64, Vector3<f64>)> {
    p.h.rows()
        .map(|(a, b)| (b, Vector3::new(a[0], a[1], a[2])))
        .min_by(|x, y| x.0.total_cmp(&y.0))
}

/// Whether `f = 0` is feasible (within the feasibility slack).
pub fn zero_inside(p: &Polytope, slack: f64) -> bool {
    !p.is_empty() && p.h.violation(&[0.0; 3]) <= slack
}

fn vec3(v: &[f64]) -> Value {
    json!([v[0] + 0.0, v[1] + 0.0, v[2] + 0.0])
}

/// The `expected.ffp` object of a solution, with a `fallback` field (why
/// the projection was redone by vertex enumeration) when that happened.
pub fn ffp_json(s: &Solution) -> Value {
    let p = &s.polytope;
    let slack = s.slack();
    let status = match s.status {
        SolveStatus::Ok => "ok",
        SolveStatus::Empty => "empty",
        SolveStatus::Degenerate => "degenerate",
    };
    let facets: Vec<Value> =
        p.h.rows()
            .map(|(a, b)| json!({"normal": vec3(a), "offset": b}))
            .collect();
    let equalities: Vec<Value> =
        p.h.eq_rows()
            .map(|(a, b)| json!({"normal": vec3(a), "offset": b}))
            .collect();
    let vertices: Vec<Value> = p.v.points().map(vec3).collect();
    let min_off = min_offset(p).map(|(v, d)| json!({"value": v, "direction": vec3(d.as_slice())}));
    let mut ray = serde_json::Map::new();
    for (k, u) in AXIS_RAYS {
        ray.insert(k.into(), json!(ray_max(p, &u, slack)));
    }
    let dirs = fibonacci_directions();
    let values: Vec<Value> = dirs
        .iter()
        .map(|u| {
            if p.is_empty() {
                Value::Null
            } else {
                json!(p.support(u))
            }
        })
        .collect();
    let mut v = json!({
        "status": status,
        "dim": p.aff_dim,
        "facets": facets,
        "equalities": equalities,
        "vertices": vertices,
        "n_facets": p.n_facets(),
        "n_vertices": p.n_vertices(),
        "zero_inside": zero_inside(p, slack),
        "min_offset": min_off,
        "ray_max": ray,
        "support": {"directions": dirs, "values": values},
    });
    // Present only when the requested method's checks failed and another
    // method produced the answer (the schema's fields stay as they are).
    if let Some(why) = &s.fallback {
        v["fallback"] = json!(why);
    }
    v
}

/// An empty FFP's certificate as JSON: `{"violation": N, "rows": [{"leg",
/// "role" ("stance" or "manipulating"), "kind" ("torque_upper",
/// "torque_lower", "friction_face", "unilateral", "force_halfspace"),
/// "joint" (its URDF name, torque rows), "face" or "index", "weight"}]}`,
/// largest weight first.
pub fn certificate_json(c: &super::certificate::Certificate, model: &crate::robot::Model) -> Value {
    json!({"violation": c.violation, "rows": rows_json(&c.rows, model)})
}

/// What binding limits do to the robot ([`super::limits::Effect`]) as
/// JSON: `[{"effect": "slips" | "unloads", "leg"}, {"effect":
/// "torque_limit", "leg", "joint", "limit": "upper" | "lower"}, {"effect":
/// "force_halfspace", "index"}]`, legs and joints by name.
pub fn effects_json(effects: &[super::limits::Effect], model: &crate::robot::Model) -> Value {
    use super::limits::Effect;
    let leg = |l: usize| model.leg_name(l);
    let effects: Vec<Value> = effects
        .iter()
        .map(|e| match *e {
            Effect::Slips { leg: l } => json!({"effect": "slips", "leg": leg(l)}),
            Effect::Unloads { leg: l } => json!({"effect": "unloads", "leg": leg(l)}),
            Effect::Torque {
                leg: l,
                joint,
                upper,
            } => json!({
                "effect": "torque_limit",
                "leg": leg(l),
                "joint": model.leg_joint_name(l, joint),
                "limit": if upper { "upper" } else { "lower" },
            }),
            Effect::Halfspace { index } => json!({"effect": "force_halfspace", "index": index}),
        })
        .collect();
    json!(effects)
}

/// Named rows as [`certificate_json`]'s `rows`.
pub fn rows_json(rows: &[super::certificate::Conflict], model: &crate::robot::Model) -> Value {
    use super::certificate::Constraint;
    let rows: Vec<Value> = rows
        .iter()
        .map(|r| {
            let joint = |j: usize| model.leg_joint_name(r.leg, j);
            let mut v = json!({
                "leg": model.leg_name(r.leg),
                "role": if r.stance { "stance" } else { "manipulating" },
                "weight": r.weight,
            });
            match r.constraint {
                Constraint::TorqueUpper { joint: j } => {
                    v["kind"] = json!("torque_upper");
                    v["joint"] = json!(joint(j));
                }
                Constraint::TorqueLower { joint: j } => {
                    v["kind"] = json!("torque_lower");
                    v["joint"] = json!(joint(j));
                }
                Constraint::FrictionFace { face } => {
                    v["kind"] = json!("friction_face");
                    v["face"] = json!(face);
                }
                Constraint::Unilateral => v["kind"] = json!("unilateral"),
                Constraint::ForceHalfspace { index } => {
                    v["kind"] = json!("force_halfspace");
                    v["index"] = json!(index);
                }
            }
            v
        })
        .collect();
    json!(rows)
}

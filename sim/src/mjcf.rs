//! MJCF for MuJoCo from the project's robot model and one configuration:
//! the same bodies, joints, inertials and limits, so that MuJoCo's physics
//! and ffp's equations describe one robot.
//!
//! - A free-floating base (`<freejoint>`), hinge (or slide) joints with the
//!   URDF axes and limits, the URDF's inertials as `fullinertia` with
//!   `inertiafromgeom="false"` (MuJoCo's default would take them from the
//!   geoms and make ANYmal B 70.6 kg instead of 30.4 kg).
//! - One torque motor per joint, `ctrlrange` the case's torque box.
//! - Contact only between the stance feet and the world (the manipulating
//!   foot acts through the force applied to it): each foot a sphere of the
//!   URDF's collision radius, placed so that its lowest point (along the
//!   contact normal) is ffp's contact point in the case's pose, so the
//!   moment arms agree. Other collision geoms would only add contacts the
//!   FFP does not model.
//! - Stiff contact (`solref`, `solimp`: sub-millimetre penetration),
//!   elliptic friction cones with a high `impratio` and `noslip` iterations
//!   so that nothing creeps below the friction limit.
//!
//! The numbers are written with 17 significant digits, so the model MuJoCo
//! compiles is ffp's to the last bit of its inputs.

use std::fmt::Write as _;

use ffp::kinematics::{self, Workspace};
use ffp::robot::{JointKind, Model};
use ffp::{Case, Config};
use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};

/// Simulation settings that go into the MJCF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Physics {
    /// Physics time step (s). Default 1 ms.
    pub timestep: f64,
    /// Foot sphere radius (m) where the URDF has no collision sphere.
    pub default_foot_radius: f64,
    /// `impratio`: elliptic-cone friction against normal stiffness. Default 100.
    pub impratio: f64,
    /// `noslip_iterations`. Default 20.
    pub noslip_iterations: u32,
    /// Contact `solref` (time constant s, damping ratio). Default (0.002, 1).
    pub solref: [f64; 2],
    /// Contact `solimp`. Default (0.99, 0.999, 0.0005, 0.5, 2).
    pub solimp: [f64; 5],
}

impl Default for Physics {
    fn default() -> Self {
        Physics {
            timestep: 1e-3,
            default_foot_radius: 0.03,
            impratio: 100.0,
            noslip_iterations: 20,
            solref: [0.002, 1.0],
            solimp: [0.99, 0.999, 0.0005, 0.5, 2.0],
        }
    }
}

/// A rigid wall for the manipulating foot to push on (the scaffold of the
/// paper's Sec. IV-E): a thick box whose face holds `point`, facing
/// `normal`. Only the manipulating foot touches it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// A point of its face (m, world).
    pub point: Vector3<f64>,
    /// Its outward normal (world, unit): towards the foot, against the push.
    pub normal: Vector3<f64>,
    /// Friction coefficient between the foot and the wall.
    pub mu: f64,
}

/// A foot sphere: its leg, the body it sits on, radius and centre (body frame).
#[derive(Debug, Clone, PartialEq)]
pub struct FootGeom {
    /// Leg index (model order).
    pub leg: usize,
    /// Model body the sphere is fixed to.
    pub body: usize,
    /// Radius (m).
    pub radius: f64,
    /// Centre in the body frame (m).
    pub centre: Vector3<f64>,
}

/// Why a model cannot go into MuJoCo.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MjcfError {
    /// MuJoCo needs mass on every moving body.
    #[error("body {0} has no mass: MuJoCo needs mass and inertia on every moving body")]
    Massless(String),
    /// A name MuJoCo cannot take.
    #[error("name {0:?} has characters MJCF cannot hold")]
    BadName(String),
}

fn num(x: f64) -> String {
    // Shortest round-trip representation.
    format!("{x:?}")
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

fn quat(q: &UnitQuaternion<f64>) -> String {
    let c = q.coords;
    format!("{} {} {} {}", num(c.w), num(c.x), num(c.y), num(c.z))
}

fn pose(p: &Isometry3<f64>) -> String {
    format!(
        "pos=\"{}\" quat=\"{}\"",
        vec3(&p.translation.vector),
        quat(&p.rotation)
    )
}

fn check_name(name: &str) -> Result<&str, MjcfError> {
    if name.is_empty()
        || name
            .chars()
            .any(|c| matches!(c, '<' | '>' | '&' | '"' | '\''))
    {
        Err(MjcfError::BadName(name.to_string()))
    } else {
        Ok(name)
    }
}

/// The URDF collision sphere (radius, centre in the link frame) of each
/// leg's foot link, where there is one.
pub fn urdf_foot_spheres(case: &Case) -> Vec<Option<(f64, Vector3<f64>)>> {
    let Ok(robot) = urdf_rs::read_file(&case.urdf_path) else {
        return vec![None; case.model.legs().len()];
    };
    case.model
        .legs()
        .iter()
        .map(|leg| {
            let name = &case.model.frame(leg.foot_frame).name;
            let link = robot.links.iter().find(|l| &l.name == name)?;
            link.collision.iter().find_map(|c| match c.geometry {
                urdf_rs::Geometry::Sphere { radius } => {
                    let o = c.origin.xyz;
                    Some((radius, Vector3::new(o[0], o[1], o[2])))
                }
                _ => None,
            })
        })
        .collect()
}

/// The foot spheres for `config`: each of the URDF's radius (or the
/// default), its lowest point along the leg's contact normal at ffp's
/// contact point in the configuration's pose.
pub fn foot_geoms(
    model: &Model,
    config: &Config,
    radii: &[Option<f64>],
    physics: &Physics,
) -> Vec<FootGeom> {
    let mut ws = Workspace::new(model);
    kinematics::forward_kinematics(model, &mut ws, &config.world_from_base, &config.q);
    (0..model.legs().len())
        .map(|leg| {
            let frame = model.frame(model.legs()[leg].foot_frame);
            let n = config.contact_normals[leg];
            let r = radii
                .get(leg)
                .copied()
                .flatten()
                .unwrap_or(physics.default_foot_radius);
            let contact = kinematics::contact_point(model, &ws, leg, &n, config.foot_radius);
            let centre_world = contact + n * r;
            let centre =
                ws.world_from_body[frame.body].inverse_transform_point(&centre_world.into());
            FootGeom {
                leg,
                body: frame.body,
                radius: r,
                centre: centre.coords,
            }
        })
        .collect()
}

fn full_inertia(i: &Matrix3<f64>) -> String {
    format!(
        "{} {} {} {} {} {}",
        num(i[(0, 0)]),
        num(i[(1, 1)]),
        num(i[(2, 2)]),
        num(i[(0, 1)]),
        num(i[(0, 2)]),
        num(i[(1, 2)])
    )
}

/// The MJCF of `model` in `config` (the base at the configuration's pose,
/// the joints at its angles as `qpos0`), each stance foot on a stone of its
/// own friction and normal (MuJoCo takes the larger of two geoms' friction
/// coefficients, so the feet carry the same); with `wall`, the wall, which
/// only the manipulating foot touches (collision bit 2; the ground and the
/// stance feet have bit 1).
pub fn mjcf(
    model: &Model,
    config: &Config,
    feet: &[FootGeom],
    physics: &Physics,
    wall: Option<&Wall>,
) -> Result<String, MjcfError> {
    let mut s = String::new();
    let g = config.gravity;
    let mu = config
        .stance_legs
        .iter()
        .map(|&l| config.mu[l])
        .fold(0.0f64, f64::max);
    let [tc, dr] = physics.solref;
    let si = physics.solimp;
    let _ = writeln!(s, "<mujoco model=\"{}\">", check_name(model.name())?);
    let _ = writeln!(
        s,
        "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\" boundmass=\"0\" boundinertia=\"0\"/>"
    );
    let _ = writeln!(
        s,
        "  <option timestep=\"{}\" gravity=\"{}\" cone=\"elliptic\" impratio=\"{}\" noslip_iterations=\"{}\" integrator=\"implicitfast\"/>",
        num(physics.timestep),
        vec3(&g),
        num(physics.impratio),
        physics.noslip_iterations
    );
    let _ = writeln!(
        s,
        "  <default><geom contype=\"0\" conaffinity=\"0\" solref=\"{} {}\" solimp=\"{} {} {} {} {}\"/></default>",
        num(tc),
        num(dr),
        num(si[0]),
        num(si[1]),
        num(si[2]),
        num(si[3]),
        num(si[4])
    );
    let _ = writeln!(s, "  <worldbody>");
    // The ground: under each stance foot a stone whose top face holds ffp's
    // contact point, with the foot's normal and friction (the case's feet
    // need not share one plane, nor face straight up).
    let mut ws = Workspace::new(model);
    kinematics::forward_kinematics(model, &mut ws, &config.world_from_base, &config.q);
    for &leg in &config.stance_legs {
        let n = config.contact_normals[leg];
        let p = kinematics::contact_point(model, &ws, leg, &n, config.foot_radius);
        let half = 0.05;
        let centre = p - n * half;
        let rot = UnitQuaternion::rotation_between(&Vector3::z(), &n).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
        let _ = writeln!(
            s,
            "    <geom name=\"ground_{}\" type=\"box\" size=\"0.25 0.25 {}\" pos=\"{}\" quat=\"{}\" contype=\"1\" conaffinity=\"1\" condim=\"3\" friction=\"{} 0.005 0.0001\"/>",
            check_name(&model.legs()[leg].name)?,
            num(half),
            vec3(&centre),
            quat(&rot),
            num(config.mu[leg])
        );
    }
    if let Some(w) = wall {
        let n = w.normal.normalize();
        let half = 0.1;
        let rot = UnitQuaternion::rotation_between(&Vector3::z(), &n).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
        let _ = writeln!(
            s,
            "    <geom name=\"wall\" type=\"box\" size=\"0.3 0.3 {}\" pos=\"{}\" quat=\"{}\" contype=\"2\" conaffinity=\"2\" condim=\"3\" friction=\"{} 0.005 0.0001\"/>",
            num(half),
            vec3(&(w.point - n * half)),
            quat(&rot),
            num(w.mu)
        );
    }
    // Children of each body, in model order.
    let bodies = model.bodies();
    let mut children = vec![Vec::new(); bodies.len()];
    for (b, body) in bodies.iter().enumerate() {
        if let Some(p) = body.parent {
            children[p].push(b);
        }
    }
    let tree = Tree {
        model,
        config,
        feet,
        children: &children,
        mu,
        wall_mu: wall.map(|w| w.mu),
    };
    tree.body(&mut s, 0, 0)?;
    let _ = writeln!(s, "  </worldbody>");
    let _ = writeln!(s, "  <actuator>");
    for (k, j) in model.joints().iter().enumerate() {
        let [lo, hi] = config.torque_limits[k];
        let _ = writeln!(
            s,
            "    <motor name=\"{0}\" joint=\"{0}\" ctrlrange=\"{1} {2}\" ctrllimited=\"true\"/>",
            j.name,
            num(lo),
            num(hi)
        );
    }
    let _ = writeln!(s, "  </actuator>");
    let _ = writeln!(s, "</mujoco>");
    Ok(s)
}

/// What the bodies' MJCF is written from.
struct Tree<'a> {
    model: &'a Model,
    config: &'a Config,
    feet: &'a [FootGeom],
    /// Children of each body, in model order.
    children: &'a [Vec<usize>],
    /// The ground's friction (for feet that do not stand).
    mu: f64,
    /// The wall's friction, when there is one.
    wall_mu: Option<f64>,
}

impl Tree<'_> {
    /// Body `b` and its subtree, indented for `depth`.
    fn body(&self, s: &mut String, b: usize, depth: usize) -> Result<(), MjcfError> {
        let (model, config, mu) = (self.model, self.config, self.mu);
        let body = &model.bodies()[b];
        let ind = "  ".repeat(depth + 2);
        let placement = if b == 0 {
            pose(&config.world_from_base)
        } else {
            pose(&body.parent_from_joint)
        };
        let _ = writeln!(
            s,
            "{ind}<body name=\"{}\" {placement}>",
            check_name(&body.name)?
        );
        if b == 0 {
            let _ = writeln!(s, "{ind}  <freejoint name=\"root\"/>");
        } else {
            let j = &model.joints()[b - 1];
            let kind = match j.kind {
                JointKind::Prismatic => "slide",
                _ => "hinge",
            };
            let range = if j.kind == JointKind::Revolute || j.kind == JointKind::Prismatic {
                let [lo, hi] = j.position_limits;
                format!(" range=\"{} {}\" limited=\"true\"", num(lo), num(hi))
            } else {
                String::new()
            };
            let _ = writeln!(
                s,
                "{ind}  <joint name=\"{}\" type=\"{kind}\" axis=\"{}\" ref=\"0\"{range}/>",
                check_name(&j.name)?,
                vec3(&j.axis)
            );
        }
        if body.mass <= 0.0 {
            return Err(MjcfError::Massless(body.name.clone()));
        }
        let _ = writeln!(
            s,
            "{ind}  <inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{}\"/>",
            vec3(&body.com),
            num(body.mass),
            full_inertia(&body.inertia)
        );
        for f in self.feet.iter().filter(|f| f.body == b) {
            let leg = &model.legs()[f.leg];
            // Only stance feet touch the ground; the manipulating foot
            // acts through the force applied to it, as in the FFP, or
            // touches the wall.
            let stance = config.stance_legs.contains(&f.leg);
            let manip = f.leg == config.manip_leg;
            let (fmu, collide) = match (stance, manip, self.wall_mu) {
                (true, _, _) => (config.mu[f.leg], 1),
                (false, true, Some(w)) => (w, 2),
                _ => (mu, 0),
            };
            let _ = writeln!(
                s,
                "{ind}  <geom name=\"{}_foot\" type=\"sphere\" size=\"{}\" pos=\"{}\" contype=\"{collide}\" conaffinity=\"{collide}\" condim=\"3\" friction=\"{} 0.005 0.0001\" mass=\"0\"/>",
                check_name(&leg.name)?,
                num(f.radius),
                vec3(&f.centre),
                num(fmu)
            );
        }
        for &c in &self.children[b] {
            self.body(s, c, depth + 1)?;
        }
        let _ = writeln!(s, "{ind}</body>");
        Ok(())
    }
}

//! URDF -> [`Model`]: the only user of `urdf-rs` in the crate.
//!
//! The URDF tree is walked breadth-first from its root so that bodies get
//! indices with parents first. Fixed joints are folded into the body above
//! them. `package://` mesh paths are never looked at.

use std::collections::{HashMap, VecDeque};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use super::{Body, Frame, Joint, JointKind, Leg, Model};
use crate::error::{Error, Result};

/// How legs are found in the URDF.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum LegSpec {
    /// ANYmal naming: legs `LF`, `RF`, `LH`, `RH` ending at links `LF_FOOT`, ...
    /// Legs whose foot link is absent are skipped; at least one must exist.
    #[default]
    Anymal,
    /// Explicit `(leg name, foot link)` pairs, in this order. A leg's joints are
    /// the moving joints on the path from the root to its foot link; there
    /// must be exactly three, all revolute or continuous.
    Named(Vec<(String, String)>),
}

/// Why a named leg could not be resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct LegError {
    /// The leg name.
    pub leg: String,
    /// The foot link it names.
    pub foot: String,
    /// What is wrong.
    pub problem: String,
}

const ANYMAL_LEGS: [&str; 4] = ["LF", "RF", "LH", "RH"];

impl Model {
    /// Load a URDF file and build the model with legs found by `legs`.
    pub fn from_urdf_file(path: &Path, legs: &LegSpec) -> Result<Model> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Self::from_urdf_str(&text, path, legs)
    }

    /// Build the model from URDF text; `file` names it in errors.
    pub fn from_urdf_str(text: &str, file: &Path, legs: &LegSpec) -> Result<Model> {
        let (model, leg_error) = Self::from_urdf_str_unchecked_legs(text, file, legs)?;
        match leg_error {
            None => Ok(model),
            Some(e) => Err(Error::urdf(
                file,
                format!("leg `{}` (foot link `{}`): {}", e.leg, e.foot, e.problem),
            )),
        }
    }

    /// Like [`Model::from_urdf_str`] but returns a leg problem separately, so a
    /// caller that got the leg names from elsewhere (a case file) can report it
    /// against its own field.
    pub(crate) fn from_urdf_str_unchecked_legs(
        text: &str,
        file: &Path,
        legs: &LegSpec,
    ) -> Result<(Model, Option<LegError>)> {
        let robot = urdf_rs::read_from_string(text)
            .map_err(|e| Error::urdf(file, format!("malformed URDF: {e}")))?;
        let mut model = build_tree(&robot, file)?;
        match resolve_legs(&model, legs) {
            Ok(l) => {
                model.legs = l;
                Ok((model, None))
            }
            Err(e) => Ok((model, Some(e))),
        }
    }
}

fn check_finite(file: &Path, what: &str, values: &[f64]) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::urdf(
            file,
            format!("{what}: non-finite number in {values:?}"),
        ))
    }
}

fn pose_to_isometry(file: &Path, what: &str, pose: &urdf_rs::Pose) -> Result<Isometry3<f64>> {
    check_finite(file, what, &pose.xyz.0)?;
    check_finite(file, what, &pose.rpy.0)?;
    let [x, y, z] = pose.xyz.0;
    let [r, p, yaw] = pose.rpy.0;
    // URDF rpy is extrinsic x-y-z: R = Rz(yaw) Ry(p) Rx(r), which is nalgebra's
    // `from_euler_angles(roll, pitch, yaw)`.
    Ok(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    ))
}

/// Accumulates mass properties of the links folded into one body.
#[derive(Default)]
struct MassSum {
    mass: f64,
    moment: Vector3<f64>,
    /// Inertia about the body origin, body frame.
    inertia_origin: Matrix3<f64>,
}

impl MassSum {
    fn add(&mut self, m: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) {
        // Parallel axis: I_o = I_c + m (|c|^2 E - c c^T).
        let shift = Matrix3::identity() * com.norm_squared() - com * com.transpose();
        self.mass += m;
        self.moment += com * m;
        self.inertia_origin += inertia_com + shift * m;
    }

    fn finish(&self) -> (f64, Vector3<f64>, Matrix3<f64>) {
        if self.mass <= 0.0 {
            return (0.0, Vector3::zeros(), Matrix3::zeros());
        }
        let c = self.moment / self.mass;
        let shift = Matrix3::identity() * c.norm_squared() - c * c.transpose();
        (self.mass, c, self.inertia_origin - shift * self.mass)
    }
}

fn build_tree(robot: &urdf_rs::Robot, file: &Path) -> Result<Model> {
    let file: PathBuf = file.to_path_buf();
    let link_index: HashMap<&str, usize> = robot
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    if link_index.len() != robot.links.len() {
        return Err(Error::urdf(&file, "two links share a name"));
    }
    if robot.links.is_empty() {
        return Err(Error::urdf(&file, "the URDF has no links"));
    }
    // Children of each link, and which joint brings each link in.
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    for (j, joint) in robot.joints.iter().enumerate() {
        let p = *link_index.get(joint.parent.link.as_str()).ok_or_else(|| {
            Error::urdf(
                &file,
                format!(
                    "joint `{}`: parent link `{}` does not exist",
                    joint.name, joint.parent.link
                ),
            )
        })?;
        let c = *link_index.get(joint.child.link.as_str()).ok_or_else(|| {
            Error::urdf(
                &file,
                format!(
                    "joint `{}`: child link `{}` does not exist",
                    joint.name, joint.child.link
                ),
            )
        })?;
        if let Some(other) = parent_joint[c] {
            return Err(Error::urdf(
                &file,
                format!(
                    "link `{}` is the child of two joints (`{}` and `{}`)",
                    joint.child.link, robot.joints[other].name, joint.name
                ),
            ));
        }
        parent_joint[c] = Some(j);
        children[p].push(j);
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    if roots.len() != 1 {
        let names: Vec<&str> = roots
            .iter()
            .map(|&l| robot.links[l].name.as_str())
            .collect();
        return Err(Error::urdf(
            &file,
            format!("expected exactly one root link, found {names:?}"),
        ));
    }
    let root = roots[0];

    let mut bodies: Vec<Body> = Vec::new();
    let mut joints: Vec<Joint> = Vec::new();
    let mut frames: Vec<Frame> = Vec::new();
    let mut mass_sums: Vec<MassSum> = Vec::new();
    let mut massless_links = Vec::new();
    let mut visited = 0usize;

    bodies.push(Body {
        name: robot.links[root].name.clone(),
        parent: None,
        parent_from_joint: Isometry3::identity(),
        mass: 0.0,
        com: Vector3::zeros(),
        inertia: Matrix3::zeros(),
    });
    mass_sums.push(MassSum::default());

    // Queue of (link, body, body_from_link).
    let mut queue = VecDeque::new();
    queue.push_back((root, 0usize, Isometry3::identity()));
    while let Some((link, body, body_from_link)) = queue.pop_front() {
        visited += 1;
        let l = &robot.links[link];
        frames.push(Frame {
            name: l.name.clone(),
            body,
            body_from_frame: body_from_link,
        });
        let inertial = &l.inertial;
        let m = inertial.mass.value;
        let what = format!("link `{}` <inertial>", l.name);
        check_finite(&file, &what, &[m])?;
        if m < 0.0 {
            return Err(Error::urdf(&file, format!("{what}: negative mass {m}")));
        }
        if m == 0.0 {
            massless_links.push(l.name.clone());
        } else {
            let link_from_inertial = pose_to_isometry(&file, &what, &inertial.origin)?;
            let i = &inertial.inertia;
            check_finite(&file, &what, &[i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz])?;
            let inertia_local = Matrix3::new(
                i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
            );
            let body_from_inertial = body_from_link * link_from_inertial;
            let r = body_from_inertial.rotation.to_rotation_matrix();
            let inertia_body = r.matrix() * inertia_local * r.matrix().transpose();
            mass_sums[body].add(m, body_from_inertial.translation.vector, inertia_body);
        }

        for &j in &children[link] {
            let joint = &robot.joints[j];
            let child = link_index[joint.child.link.as_str()];
            let what = format!("joint `{}`", joint.name);
            let origin = body_from_link * pose_to_isometry(&file, &what, &joint.origin)?;
            let kind = match joint.joint_type {
                urdf_rs::JointType::Fixed => {
                    queue.push_back((child, body, origin));
                    continue;
                }
                urdf_rs::JointType::Revolute => JointKind::Revolute,
                urdf_rs::JointType::Continuous => JointKind::Continuous,
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                ref other => {
                    return Err(Error::urdf(
                        &file,
                        format!(
                            "{what}: joint type {other:?} is not supported (only revolute, continuous, prismatic and fixed)"
                        ),
                    ));
                }
            };
            check_finite(&file, &what, &joint.axis.xyz.0)?;
            let axis = Vector3::from(joint.axis.xyz.0);
            let axis = Unit::try_new(axis, 1e-12).ok_or_else(|| {
                Error::urdf(&file, format!("{what}: zero axis {:?}", joint.axis.xyz.0))
            })?;
            let lim = &joint.limit;
            let position_limits = match kind {
                JointKind::Continuous => [f64::NEG_INFINITY, f64::INFINITY],
                _ => [lim.lower, lim.upper],
            };
            if position_limits[0].is_nan() || position_limits[1].is_nan() {
                return Err(Error::urdf(&file, format!("{what}: NaN position limit")));
            }
            if lim.effort.is_nan() || lim.effort < 0.0 {
                return Err(Error::urdf(
                    &file,
                    format!("{what}: effort limit {} must be >= 0", lim.effort),
                ));
            }
            let new_body = bodies.len();
            bodies.push(Body {
                name: joint.child.link.clone(),
                parent: Some(body),
                parent_from_joint: origin,
                mass: 0.0,
                com: Vector3::zeros(),
                inertia: Matrix3::zeros(),
            });
            mass_sums.push(MassSum::default());
            joints.push(Joint {
                name: joint.name.clone(),
                kind,
                axis,
                position_limits,
                effort: lim.effort,
                velocity: lim.velocity,
            });
            queue.push_back((child, new_body, Isometry3::identity()));
        }
    }
    if visited != robot.links.len() {
        return Err(Error::urdf(&file, "the joints form a loop"));
    }
    let mut total_mass = 0.0;
    for (b, s) in bodies.iter_mut().zip(&mass_sums) {
        let (m, c, i) = s.finish();
        b.mass = m;
        b.com = c;
        b.inertia = i;
        total_mass += m;
    }
    if total_mass.is_nan() || total_mass <= 0.0 {
        return Err(Error::urdf(&file, "the robot has no mass"));
    }
    Ok(Model {
        name: robot.name.clone(),
        bodies,
        joints,
        frames,
        legs: Vec::new(),
        total_mass,
        massless_links,
    })
}

fn resolve_legs(model: &Model, spec: &LegSpec) -> std::result::Result<Vec<Leg>, LegError> {
    let pairs: Vec<(String, String)> = match spec {
        LegSpec::Anymal => {
            let found: Vec<(String, String)> = ANYMAL_LEGS
                .iter()
                .map(|l| (l.to_string(), format!("{l}_FOOT")))
                .filter(|(_, f)| model.frame_index(f).is_some())
                .collect();
            if found.is_empty() {
                return Err(LegError {
                    leg: "LF".into(),
                    foot: "LF_FOOT".into(),
                    problem: "no ANYmal-named foot links (LF_FOOT, RF_FOOT, LH_FOOT, RH_FOOT) in the URDF; name the legs explicitly (`legs` in the case file)".into(),
                });
            }
            found
        }
        LegSpec::Named(p) => p.clone(),
    };
    let mut legs: Vec<Leg> = Vec::with_capacity(pairs.len());
    for (name, foot) in pairs {
        let err = |problem: String| LegError {
            leg: name.clone(),
            foot: foot.clone(),
            problem,
        };
        if legs.iter().any(|l| l.name == name) {
            return Err(err("leg named twice".into()));
        }
        let frame = model
            .frame_index(&foot)
            .ok_or_else(|| err("no such link in the URDF".into()))?;
        // Walk from the foot's body to the root, collecting moving joints.
        let mut chain = Vec::new();
        let mut b = model.frames[frame].body;
        while let Some(p) = model.bodies[b].parent {
            chain.push(b - 1);
            b = p;
        }
        chain.reverse();
        if chain.len() != 3 {
            let names: Vec<&str> = chain
                .iter()
                .map(|&k| model.joints[k].name.as_str())
                .collect();
            return Err(err(format!(
                "a leg needs exactly 3 moving joints between the base and the foot, found {} {names:?}",
                chain.len()
            )));
        }
        for &k in &chain {
            if model.joints[k].kind == JointKind::Prismatic {
                return Err(err(format!(
                    "joint `{}` is prismatic; leg joints must be revolute",
                    model.joints[k].name
                )));
            }
            if let Some(other) = legs.iter().find(|l| l.joints.contains(&k)) {
                return Err(err(format!(
                    "joint `{}` is shared with leg `{}`",
                    model.joints[k].name, other.name
                )));
            }
        }
        legs.push(Leg {
            name,
            foot_frame: frame,
            joints: [chain[0], chain[1], chain[2]],
        });
    }
    if legs.is_empty() {
        return Err(LegError {
            leg: String::new(),
            foot: String::new(),
            problem: "no legs named".into(),
        });
    }
    Ok(legs)
}

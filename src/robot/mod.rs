//! The robot model: a flat, immutable kinematic tree with its inertials and legs.
//!
//! Built once from a URDF ([`Model::from_urdf_file`]) and never changed, so one
//! `&Model` can be shared by every thread of a sweep, each with its own
//! [`crate::kinematics::Workspace`]. The tree is stored flat with parents before
//! children (`body(i).parent < i`), which makes forward kinematics one loop.
//!
//! Fixed joints are folded into the moving body they hang from: their links'
//! masses, centres of mass and inertias are merged into that body, and their
//! frames are kept as named [`Frame`]s (the feet of ANYmal are such frames).

mod urdf;

use nalgebra::{Isometry3, Matrix3, Unit, Vector3};

pub use urdf::LegSpec;

/// How a joint moves its child body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, with position limits.
    Revolute,
    /// Rotation about the axis without position limits.
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

/// One moving joint of the model.
#[derive(Debug, Clone)]
pub struct Joint {
    /// The URDF joint name.
    pub name: String,
    /// How it moves.
    pub kind: JointKind,
    /// Unit axis, expressed in the frame of the body it moves.
    pub axis: Unit<Vector3<f64>>,
    /// Position limits `[lower, upper]` (rad or m); infinite for continuous joints.
    pub position_limits: [f64; 2],
    /// URDF `<limit effort>` (Nm or N): the default torque box is `[-effort, effort]`.
    pub effort: f64,
    /// URDF `<limit velocity>` (rad/s or m/s), informative only.
    pub velocity: f64,
}

/// One rigid body: a link moved by a joint, with the links fixed to it folded in.
#[derive(Debug, Clone)]
pub struct Body {
    /// Name of the URDF link this body starts at.
    pub name: String,
    /// Index of the parent body; `None` for the root (the floating base).
    pub parent: Option<usize>,
    /// Pose of the joint frame in the parent body's frame at zero joint position
    /// (the joint's `<origin>`, composed with any fixed joints in between).
    pub parent_from_joint: Isometry3<f64>,
    /// Mass of the body and the links fixed to it (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m); zero when the mass is zero.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body frame (kg m^2).
    pub inertia: Matrix3<f64>,
}

/// A named frame fixed on a body: every URDF link has one.
#[derive(Debug, Clone)]
pub struct Frame {
    /// The URDF link name.
    pub name: String,
    /// The body it is fixed to.
    pub body: usize,
    /// Its pose in the body frame.
    pub body_from_frame: Isometry3<f64>,
}

/// One leg: the three joints between the base and a foot frame.
#[derive(Debug, Clone)]
pub struct Leg {
    /// Leg name as used in case files (`LF`, `RF`, `LH`, `RH` for ANYmal).
    pub name: String,
    /// Index of the foot frame (see [`Model::frame`]).
    pub foot_frame: usize,
    /// The leg's joints, from the base outwards (for ANYmal HAA, HFE, KFE).
    pub joints: [usize; 3],
}

/// The flat, immutable robot model.
///
/// Body 0 is the root (floating base); joint `k` moves body `k + 1`, so the
/// joint vector `q` has one entry per non-root body, in the same order.
#[derive(Debug, Clone)]
pub struct Model {
    name: String,
    bodies: Vec<Body>,
    joints: Vec<Joint>,
    frames: Vec<Frame>,
    legs: Vec<Leg>,
    total_mass: f64,
    massless_links: Vec<String>,
}

impl Model {
    /// The robot's name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// All bodies, root first, parents before children.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// All moving joints; joint `k` moves body `k + 1`.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Number of moving joints (length of `q`).
    pub fn nq(&self) -> usize {
        self.joints.len()
    }

    /// All frames, one per URDF link.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Frame `i`.
    pub fn frame(&self, i: usize) -> &Frame {
        &self.frames[i]
    }

    /// The legs, in the order they were named.
    pub fn legs(&self) -> &[Leg] {
        &self.legs
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Links that carry no mass: urdf-rs reads a link without `<inertial>` as
    /// mass 0, so this list makes that choice visible (ANYmal's `base` and
    /// `*_FOOT` links are among them, which is right for those files).
    pub fn massless_links(&self) -> &[String] {
        &self.massless_links
    }

    /// Index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Index of the leg named `name`.
    pub fn leg_index(&self, name: &str) -> Option<usize> {
        self.legs.iter().position(|l| l.name == name)
    }

    /// The name of leg `leg`, `None` past the last leg.
    pub fn leg_name(&self, leg: usize) -> Option<&str> {
        self.legs.get(leg).map(|l| l.name.as_str())
    }

    /// The name of joint `j` (0-2, base outwards) of leg `leg`.
    pub fn leg_joint_name(&self, leg: usize, j: usize) -> Option<&str> {
        let k = *self.legs.get(leg)?.joints.get(j)?;
        self.joints.get(k).map(|j| j.name.as_str())
    }

    /// Index of the frame (link) named `name`.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// The body moved by joint `k`.
    pub fn joint_body(k: usize) -> usize {
        k + 1
    }

    /// Whether joint `k` lies on the path from the root to body `b`.
    pub fn is_ancestor_joint(&self, k: usize, mut b: usize) -> bool {
        let jb = Self::joint_body(k);
        loop {
            if b == jb {
                return true;
            }
            match self.bodies[b].parent {
                Some(p) if p >= jb => b = p,
                _ => return false,
            }
        }
    }
}

//! ffp's feasible force polytope and its haptic bound against contact
//! physics: the robot of a case in MuJoCo ([`mjcf`], [`world`]), built from
//! the same URDF and model as the FFP, checked to agree with ffp's mass,
//! centre of mass, gravity forces and contact Jacobians.
//!
//! MuJoCo's shared library comes from its PyPI wheel (`sim/setup.sh`); this
//! crate is outside the workspace's default members, so nothing else needs
//! it.

pub mod boundary;
pub mod mjcf;
pub mod picture;
pub mod stance;
pub mod teleop;
pub mod world;

pub use mjcf::{Physics, Wall};
pub use world::{World, WorldError};

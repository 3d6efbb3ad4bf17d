//! The whole-body controller of the paper (Sec. II) that the ffp tables
//! serve: the hierarchical Cartesian impedance of the manipulating foot and
//! the base in the stance constraints' motion space, and the least
//! constraint torque within torque limits and friction pyramids
//! ([`controller`]), solved by a dense QP ([`qp`]) that allocates nothing
//! and stops after a bounded number of iterations (a 400 Hz loop needs
//! both; the QP crates that fit no allocation and no C toolchain do not
//! exist, see issue #18).

#![forbid(unsafe_code)]

mod buffers;
mod com_map;
mod constraint;
pub mod controller;
mod dense;
mod estimate;
mod impedance;
pub mod interface;
mod projection;
pub mod qp;
pub mod settings;

pub use controller::{Controller, SetupError};
pub use interface::{BASE_ROWS, Command, FOOT_ROWS, Output, Singularity, State, Status};
pub use settings::{Damping, Estimate, Settings};

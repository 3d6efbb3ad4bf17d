#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
//!
//! # Crate map
//! - [`robot`]: the flat robot model from URDF, with legs.
//! - [`config`]: one configuration (a case file), checked against the model.
//! - [`kinematics`]: forward kinematics, contact points, Jacobians, CoM.
//! - [`statics`]: gravity torques and the full model evaluation.
//! - [`model_report`]: the `expected.model` JSON schema of case files.
//! - [`polytope`]: the polytope engine (H/V conversion, sums, projections).
//! - [`tolerance`]: the tolerances of the engine and the reports.
//! - [`error`]: the library's error type.
//! - [`sweep`], [`table`], [`shard`]: the configuration sweep, the table writer and sweep parts.
//! - [`plot`], [`heatmap`]: pictures of one polytope and maps of a table.
//! - [`teleop`]: the scaffold-experiment replay of the haptic bound.

pub mod config;
pub mod dynamics;
pub mod error;
pub mod friction;
pub mod heatmap;
pub mod kinematics;
pub mod model_report;
pub mod plot;
pub mod polytope;
pub mod robot;
pub mod shard;
pub mod solver;
pub mod statics;
pub mod sweep;
pub mod table;
pub mod teleop;
pub mod tolerance;

pub use config::{Case, Config, LegRole};
pub use error::{Error, Result};
pub use kinematics::Workspace;
pub use robot::{LegSpec, Model};

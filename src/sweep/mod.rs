//! The configuration sweep: a spec (TOML, `data/sweeps/*.toml`) names a
//! robot, the leg roles, friction, a nominal pose and grid axes; every grid
//! cell is placed by inverse kinematics and solved, in parallel, and the
//! cells come back in index order whatever the thread count, so a table's
//! bytes depend only on its inputs.
//!
//! Axes are what a controller measures: `foot_x`, `foot_y`, `foot_z` (the
//! manipulating foot's contact point in the base frame, m), `base_height`
//! (m), `roll` and `pitch` (rad), or, for robots where that is the better
//! key, the manipulating leg's joint angles by name (rad; then that leg is
//! placed by its angles, and foot axes are an error). Stance feet stay at
//! their ground points of the nominal pose. `torque_limits = { JOINT =
//! [min, max] }` (Nm) overrides the URDF's effort limits of leg joints.
//! A spec takes every robot description a case file's `input` takes, with
//! the same meaning and the same checks (`docs/case-format.md`): `legs = {
//! FR = "FR_foot", ... }` for robots without ANYmal's leg names, `mu` (one
//! number or one per stance leg), `contact_normals`, `foot_radius`,
//! `gravity`, `extra_force_halfspaces`. `box_samples = N` (default 8, 0 for
//! none) sets the exact solves per grid box that calibrate the table's
//! bounded blend ([`mod@calibrate`]).
//!
//! Inverse kinematics: Newton on each leg's 3x3 contact Jacobian, started
//! from the nominal joint angles, so it stays on the nominal knee branch; a
//! leg that does not converge (50 iterations, 1e-9 m), leaves its joint
//! limits, or whose knee angle changes sign from the nominal one makes the
//! cell `unreachable`.
//!
//! The parts: [`spec`] reads and checks a spec, [`place`] puts a cell's
//! configuration together by inverse kinematics, [`mod@run`] sweeps cells in
//! parallel, [`mod@calibrate`] bounds the blend's error per grid box,
//! [`mod@check`] measures a table against exact solves.

pub mod calibrate;
pub mod check;
pub mod place;
pub mod run;
pub mod spec;

pub use calibrate::{Calibration, calibrate};
pub use check::{CheckReport, MarginError, Rate, check};
pub use place::cell_config;
pub use run::{SweepResult, run, run_cells};
pub use spec::{AXIS_NAMES, Spec};

//! Command-line arguments (clap derive): what the user typed, before checking.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Feasible force polytope of a legged robot's foot.
///
/// ffp computes the set of forces a quadruped can push with one foot while it
/// stands on the others, within every joint's torque limits and without any
/// stance foot slipping. Inputs are case files (JSON, format `ffp-case/1`)
/// that name a URDF, a base pose, joint angles, leg roles and friction.
/// Units everywhere: m, rad, N, Nm, kg; world frame z up.
#[derive(Debug, Parser)]
#[command(name = "ffp", version, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the robot model quantities of a configuration: mass, CoM, contact
    /// points, contact Jacobians, gravity torques and torque limits.
    ///
    /// Everything the feasible force polytope is built from, evaluated for the
    /// configuration in each case file. Contact Jacobians are world-frame,
    /// 3x3, of the contact point as a point on the foot, w.r.t. the leg's
    /// joints (base outwards). Gravity torques are dV/dq (Nm): the torque a
    /// joint needs to hold the robot still is g - J^T lambda.
    ///
    /// Example: ffp model data/cases/anymal_b_nominal_LF.json
    Model(ModelArgs),
}

/// Arguments of `ffp model`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Case files (JSON, see docs/case-format.md).
    #[arg(required = true, value_name = "CASE.json")]
    pub cases: Vec<PathBuf>,
    /// Print one JSON object per case and line, in the `expected.model`
    /// schema of the case format (mass, com, contacts, jacobians,
    /// gravity_torques, torque_limits).
    #[arg(long)]
    pub json: bool,
}

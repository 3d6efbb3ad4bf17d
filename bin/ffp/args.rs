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
    /// Compute the feasible force polytope of each configuration.
    ///
    /// The FFP is the set of forces f (N, world frame) the manipulating foot
    /// can apply to the environment while the stance feet stay inside their
    /// friction pyramids and every joint within its torque limits. Prints its
    /// status (ok, empty, degenerate), irredundant facets a . f <= b (unit
    /// outward normals a; b is the largest feasible force along a), vertices,
    /// the smallest infeasible force, and the largest force along +-x, +-y,
    /// +-z and any --ray.
    ///
    /// Example: ffp solve data/cases/anymal_b_nominal_LF.json
    Solve(SolveArgs),
    /// Time solves: median and p99 per case and method, model evaluation
    /// included, file parsing excluded.
    Bench(BenchArgs),
    /// Sweep a grid of configurations into a look-up table.
    ///
    /// The spec (TOML) names the robot, the leg roles, friction, a nominal
    /// pose and the grid axes (foot_x, foot_y, foot_z of the manipulating
    /// foot in the base frame, base_height, roll, pitch). Every cell is
    /// placed by inverse kinematics and solved in parallel; the table's
    /// bytes do not depend on the thread count (RAYON_NUM_THREADS).
    ///
    /// Example: ffp sweep data/sweeps/anymal_b_lf.toml --out anymal_b_lf.ffpt
    Sweep(SweepArgs),
    /// Measure a table against exact solves: random off-grid keys (placed
    /// by inverse kinematics and solved exactly) and forces near the
    /// boundary; false-feasible and false-infeasible counts for nearest and
    /// interpolated lookup at shrink 1.0 and 0.8, and the worst margin error.
    Check(CheckArgs),
    /// Check a look-up table and print its summary: robot, URDF sha256,
    /// conventions, axes, cells per status, facet counts, bytes per cell.
    /// A table that fails validation makes the command exit non-zero with
    /// the reason.
    Dump(DumpArgs),
}

/// Arguments of `ffp sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The sweep spec (TOML, see data/sweeps/).
    #[arg(value_name = "SPEC.toml")]
    pub spec: PathBuf,
    /// The table to write (through a temporary file and a rename).
    #[arg(long, value_name = "TABLE")]
    pub out: PathBuf,
    /// No summary on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `ffp check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The table.
    #[arg(value_name = "TABLE")]
    pub table: PathBuf,
    /// The spec the table was made from (its text must match the table's).
    #[arg(long, value_name = "SPEC.toml")]
    pub spec: PathBuf,
    /// Random keys.
    #[arg(long, default_value_t = 1000)]
    pub samples: usize,
    /// One JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `ffp dump`.
#[derive(Debug, Args)]
pub struct DumpArgs {
    /// The table file.
    #[arg(value_name = "TABLE")]
    pub table: PathBuf,
    /// One JSON object: cells, bytes, per-status counts, facet statistics, axes.
    #[arg(long)]
    pub json: bool,
}

/// Which FFP method to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// The lift in (f, lambda) with the six equilibrium equalities,
    /// projected onto f by incremental projection (LP support queries on a
    /// warm-started simplex). The default: fast and exact.
    Lifted,
    /// The same lift, projected by enumerating every vertex of the lift
    /// (double description) and hulling their images. Slower; independent.
    LiftedDd,
    /// The paper's route: each stance leg's force polytope, their Minkowski
    /// sum in wrench space, and its preimage. Independent of the lift.
    PerLeg,
    /// Run lifted and per-leg, check that they agree (status, facets,
    /// support values), report the lifted result.
    Both,
}

/// Arguments of `ffp solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// Case files, or folders of case files (every *.json inside).
    #[arg(required = true, value_name = "CASE.json|DIR")]
    pub cases: Vec<PathBuf>,
    /// One JSON object per case and line, in the `expected.ffp` schema of
    /// the case format. Extra --ray results appear in `ray_max` under "x,y,z".
    #[arg(long)]
    pub json: bool,
    /// The method.
    #[arg(long, value_enum, default_value = "lifted")]
    pub method: MethodArg,
    /// Also report the largest force along this direction (N), e.g. --ray 0,-1,0.5.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3)]
    pub ray: Vec<[f64; 3]>,
    /// Check each result against an independent LP (Clarabel): support
    /// values along every facet normal and 32 random directions, and
    /// membership of points just inside and outside every facet. A failed
    /// check makes the command exit non-zero.
    #[arg(long)]
    pub verify: bool,
    /// Draw the polytope as the paper's Fig. 8 does (side and top views,
    /// origin at the foot, N) with the stance feet and support polygon
    /// beside it; .svg or .png. With several cases, the case name is added
    /// before the extension.
    #[arg(long, value_name = "OUT.svg|OUT.png")]
    pub plot: Option<PathBuf>,
}

/// Arguments of `ffp bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Case files, or folders of case files.
    #[arg(required = true, value_name = "CASE.json|DIR")]
    pub cases: Vec<PathBuf>,
    /// One JSON line per case and method: {"case", "method", "median_us", "p99_us", "runs"}.
    #[arg(long)]
    pub json: bool,
    /// Solves per case and method (at most).
    #[arg(long, default_value_t = 1000)]
    pub runs: usize,
    /// Stop a case and method after this many seconds once 10 solves are
    /// done (the per-leg route takes milliseconds per solve); the JSON
    /// `runs` field says how many were made.
    #[arg(long, default_value_t = 2.0)]
    pub max_seconds: f64,
    /// Methods to time (repeatable); default: all.
    #[arg(long, value_enum)]
    pub method: Vec<MethodArg>,
}

/// Parse "x,y,z" into three finite numbers.
pub fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected three numbers x,y,z, got {s:?}"));
    }
    let mut v = [0.0; 3];
    for (o, p) in v.iter_mut().zip(&parts) {
        *o = p
            .parse::<f64>()
            .map_err(|_| format!("not a number: {p:?}"))?;
        if !o.is_finite() {
            return Err(format!("not finite: {p:?}"));
        }
    }
    if v.iter().all(|x| *x == 0.0) {
        return Err("the zero vector has no direction".into());
    }
    Ok(v)
}

/// Arguments of `ffp model`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Case files (JSON, see docs/case-format.md), or folders of them.
    #[arg(required = true, value_name = "CASE.json")]
    pub cases: Vec<PathBuf>,
    /// Print one JSON object per case and line, in the `expected.model`
    /// schema of the case format (mass, com, contacts, jacobians,
    /// gravity_torques, torque_limits).
    #[arg(long)]
    pub json: bool,
}

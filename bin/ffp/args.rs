//! Command-line arguments (clap derive): what the user typed, before checking.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use ffp::sweep::check::DEFAULT_SEED as DEFAULT_CHECK_SEED;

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
    /// The spec (TOML) names the robot, the leg roles, friction, optional
    /// torque limits, a nominal pose and the grid axes (foot_x, foot_y,
    /// foot_z of the manipulating foot in the base frame, base_height, roll,
    /// pitch, or the manipulating leg's joint angles by name). Every cell is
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
    /// Check a look-up table and print its summary, one cell, or a map.
    ///
    /// The summary: robot, URDF sha256, spec, conventions, axes, cells per
    /// status, facet counts, bytes per cell, smallest-infeasible-force
    /// statistics. --cell or --at prints one cell's polytope (text, --json,
    /// --format ine), --plot draws it, --case exports its configuration;
    /// --map draws a heat map over two axes. A table that fails validation
    /// makes the command exit non-zero with the reason.
    ///
    /// Example: ffp dump anymal_b_lf.ffpt --at foot_x=0.45,foot_z=-0.4
    Dump(DumpArgs),
    /// Merge the part files of a sharded sweep (`ffp sweep --shard K/N`)
    /// into the table: checks that they belong to one spec and cover it
    /// exactly once; the table is byte-identical to an unsharded sweep.
    ///
    /// Example: ffp merge parts/ --out anymal_b_lf.ffpt
    Merge(MergeArgs),
    /// Replay the paper's scaffold experiment (Sec. IV-E) on a configuration:
    /// a scripted operator pushes the foot against a stiff wall and keeps
    /// pushing, at 400 Hz control and 100 Hz device, once without the haptic
    /// bound (the contact force leaves the FFP: when, across which facet,
    /// and what the facet's binding limits do: a foot slips or unloads, a
    /// joint reaches its torque limit) and once with it (the force stays
    /// within shrink * FFP and the device renders the wall).
    /// Writes a CSV and a picture of forces against time.
    ///
    /// Example: ffp teleop data/cases/anymal_b_nominal_LF.json --csv run.csv --plot run.png
    Teleop(TeleopArgs),
    /// Convert polytopes between cddlib's H- and V-representations: an
    /// `.ine` file's vertices, or an `.ext` file's facets, with ffp's
    /// polytope engine (exact where rounding could decide otherwise;
    /// bounded polytopes only). Prints one summary line per file (status,
    /// dimension, counts, whether the exact path decided it, time); --out
    /// writes the other representation in cddlib's format.
    ///
    /// Example: ffp convert cube.ine --out cube.ext
    Convert(ConvertArgs),
    /// Print the floating-base rigid-body dynamics of each configuration:
    /// joint-space inertia M, nonlinear effects h = C v + g, generalised
    /// gravity g, every leg's contact Jacobian and Jdot v, the manipulating
    /// foot frame's Jacobian, at the case's `base_velocity` and
    /// `joint_velocities` (docs/ffp-model.md, "Dynamics").
    ///
    /// Example: ffp dynamics tests/cases/dynamics/b01_nominal_LF_dyn.json --json
    Dynamics(DynamicsArgs),
    /// Run the whole-body controller (the paper's Sec. II: hierarchical
    /// foot and base impedance, constraint-space QP) on each case.
    ///
    /// With --hold: zero commands, the robot at rest in the case's
    /// configuration; prints the joint torques and the stance forces, and
    /// whether they respect the torque limits and friction pyramids (where
    /// f = 0 lies outside the FFP they cannot: "infeasible", with the
    /// least-violating torques).
    ///
    /// Example: ffp control data/cases/anymal_b_nominal_LF.json --hold --json
    Control(ControlArgs),
}

/// Arguments of `ffp control`.
#[derive(Debug, Args)]
pub struct ControlArgs {
    /// Case files (JSON, see docs/case-format.md), or folders of them.
    #[arg(required = true, value_name = "CASE.json")]
    pub cases: Vec<PathBuf>,
    /// Hold the case's configuration at rest (the only mode so far).
    #[arg(long, required = true)]
    pub hold: bool,
    /// Print one JSON object per case and line: {"status": "ok" |
    /// "infeasible", "tau": {joint: Nm}, "contact_forces": {leg: [fx, fy,
    /// fz]}} (stance legs, force of the ground on the foot, world frame).
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `ffp dynamics`.
#[derive(Debug, Args)]
pub struct DynamicsArgs {
    /// Case files (JSON, see docs/case-format.md), or folders of them.
    #[arg(required = true, value_name = "CASE.json")]
    pub cases: Vec<PathBuf>,
    /// Print one JSON object per case and line, in the `expected.dynamics`
    /// schema of the case format (coordinates, M, h, gravity_forces,
    /// contacts, manip_foot_frame_jacobian).
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `ffp convert`.
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// cddlib files: `.ine` (H-representation) or `.ext` (V-representation).
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Write the converted representation here (one input file only;
    /// through a temporary file and a rename).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// Arguments of `ffp teleop`.
#[derive(Debug, Args)]
pub struct TeleopArgs {
    /// The configuration (a case file).
    #[arg(value_name = "CASE.json")]
    pub case: PathBuf,
    /// Push direction and wall normal (world), e.g. --push 1,0,0 (forward).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true, default_value = "1,0,0")]
    pub push: [f64; 3],
    /// Foot impedance stiffness K (N/m, all axes; at most 1e6).
    #[arg(long, default_value_t = 500.0)]
    pub stiffness: f64,
    /// Workspace scaling alpha (m of foot per m of joystick; at most 1000).
    #[arg(long, default_value_t = 8.0)]
    pub scaling: f64,
    /// Safety shrink of the FFP (the paper's 0.8).
    #[arg(long, default_value_t = 0.8)]
    pub shrink: f64,
    /// Distance from the foot to the wall along the push (m, 0 to 10); 0: touching.
    #[arg(long, default_value_t = 0.0)]
    pub wall_distance: f64,
    /// Operator hand speed (m/s of joystick; at most 10).
    #[arg(long, default_value_t = 0.02)]
    pub hand_speed: f64,
    /// Length of the run (s; at most 600).
    #[arg(long, default_value_t = 8.0)]
    pub duration: f64,
    /// Both runs' samples as CSV (one row per 400 Hz control step).
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Forces against time with the FFP limit, without and with the bound (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// One JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Feed the bound from a real-time solve every device cycle (the
    /// allocation-free `ffp::solver::Solver`) instead of the polytope
    /// solved once before the run; the CSV and the report are the same,
    /// plus the solves' times.
    #[arg(long)]
    pub online: bool,
}

/// Arguments of `ffp sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The sweep spec (TOML, see data/sweeps/).
    #[arg(value_name = "SPEC.toml")]
    pub spec: PathBuf,
    /// The table to write (through a temporary file and a rename); with
    /// --shard, the part file (.ffpp) to write.
    #[arg(long, value_name = "TABLE")]
    pub out: PathBuf,
    /// Compute only shard K of N (0 <= K < N): a disjoint, contiguous part
    /// of the grid, written as a part file for `ffp merge`.
    #[arg(long, value_name = "K/N", conflicts_with_all = ["shard_from_env", "checkpoint"])]
    pub shard: Option<String>,
    /// As --shard, with K and N read from environment variables (each side
    /// a variable name or a number), e.g.
    /// SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT or JOB_COMPLETION_INDEX/8.
    #[arg(long, value_name = "KVAR/NVAR", conflicts_with = "checkpoint")]
    pub shard_from_env: Option<String>,
    /// Resumable sweep: compute the grid in --parts parts, each saved in
    /// DIR as soon as it is done; parts already in DIR (of this spec) are
    /// read, not recomputed. A killed sweep rerun with the same command
    /// continues where it stopped; the table is the same either way.
    #[arg(long, value_name = "DIR")]
    pub checkpoint: Option<PathBuf>,
    /// Number of parts of a --checkpoint sweep.
    #[arg(long, default_value_t = 64, requires = "checkpoint")]
    pub parts: u32,
    /// Testing aid: stop (exit 3) after computing this many parts of a
    /// --checkpoint sweep, as a killed run would.
    #[arg(long, hide = true, requires = "checkpoint")]
    pub stop_after_parts: Option<u32>,
    /// No progress bar and no summary on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `ffp merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Part files (.ffpp) from `ffp sweep --shard`, or folders of them.
    #[arg(value_name = "PART", required = true)]
    pub parts: Vec<PathBuf>,
    /// The table to write (through a temporary file and a rename).
    #[arg(long, value_name = "TABLE")]
    pub out: PathBuf,
    /// The spec the parts were swept from: with it the merge calibrates
    /// the grid boxes' error bounds (`box_samples` solves per box), as an
    /// unsplit sweep does, and writes the same bytes; without it the table
    /// has no box bounds.
    #[arg(long, value_name = "SPEC.toml")]
    pub spec: Option<PathBuf>,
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
    /// Random keys (1 to 10^7).
    #[arg(long, default_value_t = 1000)]
    pub samples: usize,
    /// Seed of the random keys and forces (the default is the one the
    /// figures in BENCHMARKS.md use; another seed gives a fresh test).
    #[arg(long, default_value_t = DEFAULT_CHECK_SEED)]
    pub seed: u64,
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
    /// JSON instead of text: the summary as one object; a cell (--cell,
    /// --at) in the `expected.ffp` schema of the case format.
    #[arg(long)]
    pub json: bool,
    /// One cell by its grid indices, one per axis (0-based), e.g. --cell 2,1,3,1,1.
    #[arg(long, value_name = "I,J,...", conflicts_with = "map")]
    pub cell: Option<String>,
    /// Axis values, e.g. --at foot_x=0.45,foot_z=-0.4: with no --map, the
    /// cell at the grid point nearest these values (axes not named: their
    /// middle grid point); with --map, where the other axes are held.
    #[arg(long, value_name = "AXIS=VALUE,...")]
    pub at: Option<String>,
    /// How to print a cell: text, or ine (cddlib's H-representation).
    #[arg(long, value_enum, default_value_t = CellFormat::Text)]
    pub format: CellFormat,
    /// Draw the cell's polytope as `ffp solve --plot` does (.svg or .png);
    /// needs --spec for the stance feet.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write the cell's configuration as a case file (`ffp-case/1`), to be
    /// re-solved by `ffp solve` or any other tool; needs --spec.
    #[arg(long, value_name = "FILE.json")]
    pub case: Option<PathBuf>,
    /// The spec the table was made from (its text and URDF must match the
    /// table's). Not needed: --plot and --case rebuild the robot from the
    /// spec the table stores, its URDF found relative to the table (or at
    /// --robot) and checked against the stored sha256.
    #[arg(long, value_name = "SPEC.toml")]
    pub spec: Option<PathBuf>,
    /// The URDF the table was made from, where the stored spec's relative
    /// `robot` path does not reach it from the table's folder.
    #[arg(long, value_name = "URDF")]
    pub robot: Option<PathBuf>,
    /// A heat map over two axes (the others held at --at or their middle
    /// grid point), written to --out.
    #[arg(long, value_name = "AXIS1,AXIS2", requires = "out")]
    pub map: Option<String>,
    /// What the map shows: min-force (smallest infeasible force, N),
    /// max-force (largest force along --dir, N), facets (count) or status.
    #[arg(long, value_enum, default_value_t = MapValue::MinForce)]
    pub value: MapValue,
    /// Direction of max-force, e.g. --dir 0,0,-1 (pushing down).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true, default_value = "0,0,-1")]
    pub dir: [f64; 3],
    /// The map's picture (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// How `ffp dump` prints a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CellFormat {
    /// Facets, equalities, vertices and derived figures, for a person.
    Text,
    /// cddlib's `.ine` H-representation (`b - A x >= 0`).
    Ine,
}

/// What an `ffp dump --map` shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MapValue {
    /// The smallest infeasible force (N): the smallest facet offset.
    MinForce,
    /// The largest force along --dir (N).
    MaxForce,
    /// Number of facets.
    Facets,
    /// The cell status (ok, empty, degenerate, unreachable).
    Status,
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
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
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
    /// Also write the lift the FFP is the projection of, `{(f, lambda)}`
    /// with the torque boxes, friction pyramids and the six equilibrium
    /// equalities (unpruned, as the paper builds it), as a cddlib `.ine`
    /// file (one case only): for other tools' lift-and-project
    /// (`scripts/cdd_side_by_side.py`).
    #[arg(long, value_name = "LIFT.ine")]
    pub write_lift: Option<PathBuf>,
    /// Also name what caps each facet: the support LP's binding
    /// constraints along its normal (friction faces, torque limits by
    /// joint, stance feet that unload), from LP duality. JSON: a `limits`
    /// array, one entry per facet.
    #[arg(long)]
    pub limits: bool,
}

/// Arguments of `ffp bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Case files, or folders of case files.
    #[arg(required = true, value_name = "CASE.json|DIR")]
    pub cases: Vec<PathBuf>,
    /// One JSON line per case and method: {"case", "method", "median_us", "p99_us", "runs", "fallbacks"}
    /// (fallbacks: solves whose projection failed its checks and was redone by vertex enumeration).
    #[arg(long)]
    pub json: bool,
    /// Solves per case and method (at most; 1 to 10^7).
    #[arg(long, default_value_t = 1000)]
    pub runs: usize,
    /// Stop a case and method after this many seconds once 10 solves are
    /// done (the per-leg route takes milliseconds per solve); the JSON
    /// `runs` field says how many were made (at most 3600).
    #[arg(long, default_value_t = 2.0)]
    pub max_seconds: f64,
    /// Methods to time (repeatable); default: all.
    #[arg(long, value_enum)]
    pub method: Vec<MethodArg>,
    /// Instead: time the real-time solver (`ffp::solver::Solver`, the
    /// default method) on this many random configurations around each
    /// case (joint angles +-0.6 rad within their limits, base roll and
    /// pitch +-0.4 rad, any yaw, any leg manipulating, mu 0.3-1, 4, 6 or
    /// 8 pyramid faces; seeded, so repeatable) and print the median, p99,
    /// p99.9 and largest time with the statuses (1 to 10^7).
    #[arg(long, value_name = "N")]
    pub random: Option<usize>,
    /// With --random: refuse a solve whose projection fails its checks
    /// instead of redoing it by vertex enumeration
    /// (`Solver::set_exact_fallback(false)`, the bounded-time choice).
    #[arg(long, requires = "random")]
    pub no_fallback: bool,
    /// With --random: solve each configuration this many times and take
    /// its fastest (1 to 100): a VM's preemptions then stay out of the
    /// tail, which is the solver's own.
    #[arg(long, value_name = "K", default_value_t = 1, requires = "random")]
    pub repeat: usize,
    /// With --random: solve only configuration I of the N (numbered from
    /// 0, as the output's `median #` and `slowest #` name them), so that
    /// callgrind can count that one solve's instructions.
    #[arg(long, value_name = "I", requires = "random")]
    pub only: Option<usize>,
    /// With --only (one case): also write that configuration as a case
    /// file (`ffp-case/1`, every field written out), to re-solve it with
    /// `ffp solve` or keep it as a test input. Written to a temporary file,
    /// then renamed.
    #[arg(long, value_name = "FILE", requires = "only")]
    pub case: Option<std::path::PathBuf>,
    /// Instead: time the real-time solver along a walk of this many small
    /// steps from each case (each step moves the base 1 mm and turns it
    /// 0.01 rad, random direction and axis, and every joint by up to 0.01
    /// rad within its limits; seeded), warm-started (`Solver`'s default)
    /// and cold, and print both with how many steps were warm (1 to 10^7).
    #[arg(long, value_name = "N", conflicts_with = "random")]
    pub walk: Option<usize>,
    /// With --walk: scale the step (0.1: 0.1 mm and 0.001 rad; 0: the same
    /// configuration again and again), 0 to 100.
    #[arg(
        long,
        default_value_t = 1.0,
        requires = "walk",
        allow_negative_numbers = true
    )]
    pub step_scale: f64,
    /// With --walk: also replay every step the warm run took warm, each
    /// after a cold solve of the step before, and print how many (the
    /// replays run in `walk_hit`, so that an instruction count with
    /// callgrind's `--toggle-collect` takes the warm hits alone).
    #[arg(long, requires = "walk")]
    pub hits: bool,
}

pub use ffp::config::parse_vec3;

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

//! `ffp-sim`: ffp against MuJoCo.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use ffp::Case;
use ffp_sim::boundary::{self, Boundary, Outcome, Protocol};
use ffp_sim::picture::{self, Dot};
use ffp_sim::teleop::{self, Setup};
use ffp_sim::{Physics, World};
use nalgebra::Vector3;
use serde_json::json;

#[derive(Debug, Parser)]
#[command(
    name = "ffp-sim",
    version,
    about = "ffp's FFP and haptic bound against MuJoCo's contact physics"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print the MJCF generated for a case (the robot in the case's
    /// configuration, feet on the ground).
    Mjcf {
        /// The case file.
        case: PathBuf,
    },
    /// Push the manipulating foot on the world with f = s r(u) u along
    /// Fibonacci-sphere directions u, r(u) the FFP's extent along u, and
    /// report whether MuJoCo's robot holds it (settle 0.5 s, ramp 0.5 s,
    /// hold 2 s): held, slipped, lifted, tipped or saturated.
    ///
    /// Example: ffp-sim boundary tests/cases/b01_nominal_LF.json --directions 32 --scales 0.9,1.1 --json
    Boundary {
        /// The case file.
        case: PathBuf,
        /// Number of directions.
        #[arg(long, default_value_t = 32)]
        directions: usize,
        /// Scales of r(u), comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "0.9,1.1")]
        scales: Vec<f64>,
        /// One JSON object per run and line.
        #[arg(long)]
        json: bool,
        /// Joint PD stiffness around the starting posture (Nm/rad).
        #[arg(long, default_value_t = Protocol::default().kp)]
        kp: f64,
        /// Joint PD damping (Nm s/rad).
        #[arg(long, default_value_t = Protocol::default().kd)]
        kd: f64,
        /// Fraction of each foot's friction coefficient the controller plans with.
        #[arg(long, default_value_t = Protocol::default().friction_margin)]
        friction_margin: f64,
        /// Friction pyramid faces for the FFP and the controller (default:
        /// the case's). MuJoCo's cone is circular, and holds up to 1 /
        /// cos(pi / N) more than the inscribed N-face pyramid where friction
        /// binds (8.2% for 8 faces, 0.5% for 32).
        #[arg(long)]
        pyramid_faces: Option<usize>,
        /// Write a summary picture (each push a dot at its direction,
        /// coloured by outcome, one panel per scale), .png or .svg.
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
    },
    /// The paper's scaffold experiment with physics (Sec. IV-E): the foot
    /// against a rigid wall, the scripted operator of `ffp teleop` on a
    /// 100 Hz device, the whole-body controller at 400 Hz on MuJoCo's
    /// measured state, the haptic bound from an FFP solved online at the
    /// measured configuration every device cycle. Without the bound the
    /// contact force leaves the FFP and a stance foot slips; with it the
    /// force stays within shrink * FFP.
    ///
    /// Example: ffp-sim teleop data/cases/anymal_b_nominal_LF.json --bound both --plot run.png
    Teleop {
        /// The case file.
        case: PathBuf,
        /// Whether the haptic bound is on: off, on, or both (two runs).
        #[arg(long, value_enum, default_value_t = BoundArg::Both)]
        bound: BoundArg,
        /// Push direction and wall normal (world), e.g. --push 1,0,0.
        #[arg(long, value_name = "X,Y,Z", value_parser = ffp::config::parse_vec3, allow_hyphen_values = true, default_value = "1,0,0")]
        push: [f64; 3],
        /// Safety shrink of the FFP (the paper's 0.8).
        #[arg(long, default_value_t = 0.8)]
        shrink: f64,
        /// Speed of the operator's hand (m/s, device).
        #[arg(long, default_value_t = Setup::default().scenario.hand_speed)]
        hand_speed: f64,
        /// Length of a run (s; a run ends 1 s after a failure).
        #[arg(long, default_value_t = Setup::default().scenario.duration)]
        duration: f64,
        /// Plan the stance forces without the foot's push (the paper's
        /// eq. 15-16, no load on the manipulating foot) instead of with the
        /// controller's last force estimate.
        #[arg(long)]
        unplanned: bool,
        /// Fraction of each stance foot's (and the wall's) friction
        /// coefficient the controller and the bound plan with.
        #[arg(long, default_value_t = Setup::default().friction_margin)]
        friction_margin: f64,
        /// One JSON summary per run and line: {"bound", "ffp_crossed_at_s",
        /// "slip_at_s", "slipping_foot", "max_force_ratio", "max_slip_mm", ...}.
        #[arg(long)]
        json: bool,
        /// Write every control sample of the runs as CSV.
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
        /// Write the picture (the paper's Fig. 9 and 10: simulated and
        /// estimated contact force against time), .png or .svg.
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
    },
}

/// `--bound`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum BoundArg {
    Off,
    On,
    Both,
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Teleop {
            case,
            bound,
            push,
            shrink,
            hand_speed,
            duration,
            unplanned,
            friction_margin,
            json,
            csv,
            plot,
        } => teleop_cmd(
            &case,
            bound,
            &push,
            shrink,
            hand_speed,
            duration,
            (unplanned, friction_margin),
            json,
            csv.as_ref(),
            plot.as_ref(),
        )?,
        Command::Mjcf { case } => {
            let c = Case::load(&case).with_context(|| format!("{}", case.display()))?;
            let world = World::new(&c, &Physics::default())
                .with_context(|| format!("{}", case.display()))?;
            print!("{}", world.xml);
        }
        Command::Boundary {
            case,
            directions,
            scales,
            json,
            kp,
            kd,
            friction_margin,
            pyramid_faces,
            plot,
        } => {
            let protocol = Protocol {
                kp,
                kd,
                friction_margin,
                ..Protocol::default()
            };
            if !(kp >= 0.0 && kd >= 0.0 && kp.is_finite() && kd.is_finite()) {
                bail!("--kp and --kd must be finite and >= 0");
            }
            if !(friction_margin > 0.0 && friction_margin <= 1.0) {
                bail!("--friction-margin must be in (0, 1], not {friction_margin}");
            }
            if directions == 0 {
                bail!("--directions must be at least 1");
            }
            if let Some(s) = scales.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
                bail!("--scales: {s} is not a scale (finite, >= 0)");
            }
            let mut c = Case::load(&case).with_context(|| format!("{}", case.display()))?;
            if let Some(n) = pyramid_faces {
                if !(3..=ffp::config::limits::MAX_PYRAMID_FACES).contains(&n) {
                    bail!(
                        "--pyramid-faces must be 3 to {}, not {n}",
                        ffp::config::limits::MAX_PYRAMID_FACES
                    );
                }
                c.config.pyramid_faces = n;
            }
            let b = Boundary::new(&c).map_err(|e| anyhow::anyhow!("{}: {e}", case.display()))?;
            if b.solution.polytope.is_empty() {
                bail!(
                    "{}: the FFP is empty (the robot cannot stand on its stance feet with these limits): no boundary to push",
                    case.display()
                );
            }
            let stdout = std::io::stdout();
            let mut out = stdout.lock();
            // Per scale: runs, held, failures of the kind ffp's binding
            // limits predict, and of those at a foot they name.
            let mut tally: Vec<(f64, usize, usize, usize, usize)> =
                scales.iter().map(|&s| (s, 0, 0, 0, 0)).collect();
            let mut dots = Vec::new();
            for u in ffp::solver::report::fibonacci_sphere(directions) {
                let Some(r) = b.ray(&u) else { continue };
                let binding = b.binding(&u);
                for (k, &s) in scales.iter().enumerate() {
                    let mut world = World::new(&c, &Physics::default())?;
                    let f = Vector3::from(u) * (s * r);
                    let res = boundary::push(&mut world, &f, &protocol)?;
                    tally[k].1 += 1;
                    dots.push(Dot {
                        u,
                        scale: s,
                        outcome: res.outcome,
                    });
                    if res.outcome == Outcome::Held {
                        tally[k].2 += 1;
                    } else if boundary::agrees(res.outcome, &binding) {
                        tally[k].3 += 1;
                        if boundary::agrees_at(res.outcome, res.foot.as_deref(), &binding) {
                            tally[k].4 += 1;
                        }
                    }
                    if json {
                        writeln!(
                            out,
                            "{}",
                            json!({
                                "direction": u,
                                "scale": s,
                                "ray_n": r,
                                "outcome": res.outcome.name(),
                                "foot": res.foot,
                                "max_slip_mm": res.max_slip_mm,
                                "binding": binding,
                            })
                        )?;
                    } else {
                        writeln!(
                            out,
                            "u = [{:+.3} {:+.3} {:+.3}]  {:.2} x {:8.2} N  {:<10} {:<4} at {:>5} s  slip {:6.3} mm  binds: {}",
                            u[0],
                            u[1],
                            u[2],
                            s,
                            r,
                            res.outcome.name(),
                            res.foot.as_deref().unwrap_or("-"),
                            res.at.map_or("-".to_string(), |t| format!("{t:.3}")),
                            res.max_slip_mm,
                            binding
                        )?;
                    }
                }
            }
            if let Some(path) = plot {
                let title = format!("{}: pushes on the FFP's boundary in MuJoCo", c.name);
                let svg = picture::svg(&title, &scales, &dots);
                ffp::plot::write(&path, &svg)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
            }
            if !json {
                for (s, n, held, agree, at) in tally {
                    writeln!(
                        out,
                        "scale {s:.2}: {held}/{n} held; of the {} failures {agree} of the kind ffp's binding limits predict, {at} of them at a foot they name",
                        n - held
                    )?;
                }
            }
        }
    }
    Ok(())
}

/// `ffp-sim teleop`.
#[allow(clippy::too_many_arguments)]
fn teleop_cmd(
    case: &std::path::Path,
    which: BoundArg,
    push: &[f64; 3],
    shrink: f64,
    hand_speed: f64,
    duration: f64,
    (unplanned, friction_margin): (bool, f64),
    json: bool,
    csv: Option<&PathBuf>,
    plot: Option<&PathBuf>,
) -> Result<()> {
    if !(shrink > 0.0 && shrink <= 1.0) {
        bail!("--shrink must be in (0, 1], not {shrink}");
    }
    if !(hand_speed.is_finite() && hand_speed > 0.0 && hand_speed <= 1.0) {
        bail!("--hand-speed must be in (0, 1] m/s, not {hand_speed}");
    }
    if !(friction_margin > 0.0 && friction_margin <= 1.0) {
        bail!("--friction-margin must be in (0, 1], not {friction_margin}");
    }
    if !(duration.is_finite() && duration > 0.0 && duration <= 600.0) {
        bail!("--duration must be in (0, 600] s, not {duration}");
    }
    let c = Case::load(case).with_context(|| format!("{}", case.display()))?;
    let mut setup = Setup {
        plan_contact: !unplanned,
        friction_margin,
        ..Setup::default()
    };
    setup.scenario.push = *push;
    setup.scenario.hand_speed = hand_speed;
    setup.scenario.duration = duration;
    setup.bound.shrink = shrink;
    let arms: &[bool] = match which {
        BoundArg::Off => &[false],
        BoundArg::On => &[true],
        BoundArg::Both => &[false, true],
    };
    let mut runs = Vec::new();
    for &bounded in arms {
        let r = teleop::run(&c, &setup, bounded)
            .map_err(|e| anyhow::anyhow!("{}: {e}", case.display()))?;
        runs.push(r);
    }
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for r in &runs {
        let name = if r.bounded { "on" } else { "off" };
        if json {
            writeln!(
                out,
                "{}",
                json!({
                    "bound": name,
                    "shrink": shrink,
                    "ffp_crossed_at_s": r.crossed_at,
                    "crossed_facet": r.crossed.as_ref().map(|(a, b, why)| json!({"normal": a, "offset": b, "limit": why})),
                    "slip_at_s": r.failed_at.filter(|_| r.failure == Some("slipped")),
                    "slipping_foot": r.foot.as_ref().filter(|_| r.failure == Some("slipped")),
                    "failure": r.failure,
                    "failed_at_s": r.failed_at,
                    "max_force_ratio": r.max_force_ratio,
                    "max_slip_mm": r.max_slip_mm,
                    "controller_infeasible_at_s": r.infeasible_at,
                    "limit_along_push_n": r.limit_along_push,
                    "ffp_solves": r.solves,
                    "ffp_solve_failures": r.solve_failures,
                    "simulated_s": r.simulated,
                    "wall_time_s": r.wall_time,
                })
            )?;
        } else {
            let opt = |x: Option<f64>| x.map_or("-".to_string(), |t| format!("{t:.3} s"));
            writeln!(
                out,
                "bound {name:<3}  FFP crossed at {}  {} at {}{}  max a.f/b {:.3}  max slip {:.2} mm  QP infeasible from {}  ({:.1} s simulated in {:.1} s)",
                opt(r.crossed_at),
                r.failure.unwrap_or("nothing failed"),
                opt(r.failed_at),
                r.foot.as_ref().map_or(String::new(), |f| format!(" ({f})")),
                r.max_force_ratio,
                r.max_slip_mm,
                opt(r.infeasible_at),
                r.simulated,
                r.wall_time
            )?;
            if let Some((a, b, why)) = &r.crossed {
                writeln!(
                    out,
                    "           crossed ({:.3}, {:.3}, {:.3}) . f <= {b:.2} N: {why}",
                    a[0], a[1], a[2]
                )?;
            }
        }
    }
    if let Some(path) = csv {
        ffp::table::write_atomic(path, teleop::csv(&runs).as_bytes())
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    if let Some(path) = plot {
        let title = format!(
            "{}: pushing against a wall in MuJoCo (400 Hz control, 100 Hz device)",
            c.name
        );
        ffp::plot::write(path, &picture::teleop_svg(&title, &runs, &setup))
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    }
    Ok(())
}

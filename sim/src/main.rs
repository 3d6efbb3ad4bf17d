//! `ffp-sim`: ffp against MuJoCo.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use ffp::Case;
use ffp_sim::boundary::{self, Boundary, Outcome, Protocol};
use ffp_sim::picture::{self, Dot};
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
        /// Write a summary picture (each push a dot at its direction,
        /// coloured by outcome, one panel per scale), .png or .svg.
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
    },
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
            let c = Case::load(&case).with_context(|| format!("{}", case.display()))?;
            let b = Boundary::new(&c).map_err(|e| anyhow::anyhow!("{}: {e}", case.display()))?;
            if b.solution.polytope.is_empty() {
                bail!(
                    "{}: the FFP is empty (the robot cannot stand on its stance feet with these limits): no boundary to push",
                    case.display()
                );
            }
            let stdout = std::io::stdout();
            let mut out = stdout.lock();
            // Per scale: runs, held, failures of the kind ffp's binding limit predicts.
            let mut tally: Vec<(f64, usize, usize, usize)> =
                scales.iter().map(|&s| (s, 0, 0, 0)).collect();
            let mut dots = Vec::new();
            for u in ffp::solver::report::fibonacci_sphere(directions) {
                let Some(r) = b.ray(&u) else { continue };
                let binding = b.binding(&c, &u);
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
                for (s, n, held, agree) in tally {
                    writeln!(
                        out,
                        "scale {s:.2}: {held}/{n} held; of the {} failures {agree} of the kind ffp's binding limit predicts",
                        n - held
                    )?;
                }
            }
        }
    }
    Ok(())
}

//! `ffp-sim`: ffp against MuJoCo.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use ffp::Case;
use ffp_sim::{Physics, World};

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
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Mjcf { case } => {
            let c = Case::load(&case).with_context(|| format!("{}", case.display()))?;
            let world = World::new(&c, &Physics::default())
                .with_context(|| format!("{}", case.display()))?;
            print!("{}", world.xml);
        }
    }
    Ok(())
}

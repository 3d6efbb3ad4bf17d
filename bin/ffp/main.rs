//! `ffp`: the command-line front end of the feasible-force-polytope toolchain.
//!
//! Glue only: parse the arguments, run the subcommand, map errors to exit codes
//! (0 success, 1 bad input or failed check, 2 usage error from clap, 3 a
//! sweep stopped on purpose by its testing aid --stop-after-parts).

mod args;
mod bench_cmd;
mod cases;
mod check_cmd;
mod control_cmd;
mod convert_cmd;
mod dump_cmd;
mod dynamics_cmd;
mod model_cmd;
mod solve_cmd;
mod sweep_cmd;
mod teleop_cmd;

use std::process::ExitCode;

use clap::Parser;

// A sweep allocates each cell's polytope and report (~150 small blocks per
// cell on two threads); mimalloc serves those faster than the system
// allocator.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    let result = match &cli.command {
        args::Command::Model(a) => model_cmd::run(a),
        args::Command::Solve(a) => solve_cmd::run(a),
        args::Command::Bench(a) => bench_cmd::run(a),
        args::Command::Dump(a) => dump_cmd::run(a),
        args::Command::Check(a) => check_cmd::run(a),
        args::Command::Sweep(a) => sweep_cmd::run(a),
        args::Command::Merge(a) => sweep_cmd::merge(a),
        args::Command::Teleop(a) => teleop_cmd::run(a),
        args::Command::Convert(a) => convert_cmd::run(a),
        args::Command::Dynamics(a) => dynamics_cmd::run(a),
        args::Command::Control(a) => control_cmd::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.is::<sweep_cmd::Stopped>() => {
            eprintln!("ffp: {e}");
            ExitCode::from(sweep_cmd::STOPPED)
        }
        // A reader that stopped early (`ffp dump ... | head`) is not an error.
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

//! `ffp bench`: repeated solves per case and method, in one process; model
//! evaluation is included, file parsing is not.

use std::io::Write;
use std::time::Instant;

use anyhow::Result;
use clap::ValueEnum;
use ffp::Workspace;
use ffp::solver;
use ffp::tolerance::Tolerances;

use crate::args::{BenchArgs, MethodArg};
use crate::cases;
use crate::solve_cmd::{method, method_name};

pub fn run(args: &BenchArgs) -> Result<()> {
    if !(1..=10_000_000).contains(&args.runs) {
        anyhow::bail!("--runs: must be in 1..=10000000, got {}", args.runs);
    }
    if !(args.max_seconds.is_finite() && args.max_seconds > 0.0 && args.max_seconds <= 3600.0) {
        anyhow::bail!(
            "--max-seconds: must be in (0, 3600], got {}",
            args.max_seconds
        );
    }
    let cases = cases::load_all(&args.cases)?;
    let methods: Vec<MethodArg> = if args.method.is_empty() {
        // "both" is a check, not a method of its own.
        MethodArg::value_variants()
            .iter()
            .copied()
            .filter(|&m| m != MethodArg::Both)
            .collect()
    } else {
        args.method.clone()
    };
    let tol = Tolerances::default();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    if !args.json {
        writeln!(
            out,
            "{:<28} {:<8} {:>11} {:>11} {:>7} {:>9}",
            "case", "method", "median us", "p99 us", "runs", "fallbacks"
        )?;
    }
    for case in &cases {
        for &m in &methods {
            let mut ws = Workspace::new(&case.model);
            let mut times = Vec::with_capacity(args.runs);
            // One warm-up solve, then the timed ones.
            solver::solve(&case.model, &mut ws, &case.config, method(m), &tol)?;
            let start = Instant::now();
            // Solves whose projection failed its checks and was redone by
            // vertex enumeration: timed as they ran, and counted.
            let mut fallbacks = 0usize;
            for _ in 0..args.runs {
                if times.len() >= 10 && start.elapsed().as_secs_f64() > args.max_seconds {
                    break;
                }
                let t = Instant::now();
                let s = solver::solve(&case.model, &mut ws, &case.config, method(m), &tol)?;
                times.push(t.elapsed().as_secs_f64() * 1e6);
                fallbacks += usize::from(s.fallback.is_some());
                std::hint::black_box(s);
            }
            times.sort_by(f64::total_cmp);
            let q = |f: f64| times[((times.len() - 1) as f64 * f).round() as usize];
            let (median, p99) = (q(0.5), q(0.99));
            if args.json {
                let v = serde_json::json!({
                    "case": case.name,
                    "method": method_name(m),
                    "median_us": median,
                    "p99_us": p99,
                    "runs": times.len(),
                    "fallbacks": fallbacks,
                });
                writeln!(out, "{v}")?;
            } else {
                writeln!(
                    out,
                    "{:<28} {:<8} {median:>11.1} {p99:>11.1} {:>7} {fallbacks:>9}",
                    case.name,
                    method_name(m),
                    times.len()
                )?;
            }
        }
    }
    Ok(())
}

//! `ffp sweep`: every cell of a spec's grid, solved in parallel, into a table.

use std::time::Instant;

use anyhow::{Context, Result};
use ffp::sweep::{self, Spec};
use ffp::table;
use ffp::tolerance::Tolerances;
use ffp_lookup::CellStatus;

use crate::args::SweepArgs;

pub fn run(args: &SweepArgs) -> Result<()> {
    let spec = Spec::load(&args.spec)?;
    let t = Instant::now();
    // A progress bar with rate and ETA on stderr, only for a person watching.
    let bar = if args.quiet || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new(spec.n_cells() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} cells, {per_sec}, ETA {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    };
    let result = sweep::run(&spec, &Tolerances::default(), &|_| bar.inc(1));
    bar.finish_and_clear();
    let secs = t.elapsed().as_secs_f64();
    let bytes = table::encode(&result.header, &result.cells)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.spec.display()))?;
    table::write_atomic(&args.out, &bytes)
        .with_context(|| format!("{}: cannot write", args.out.display()))?;
    if !args.quiet {
        let mut counts = [0usize; 4];
        let mut facets = Vec::new();
        for c in &result.cells {
            counts[c.status as usize] += 1;
            if matches!(c.status, CellStatus::Ok | CellStatus::Degenerate) {
                facets.push(c.facets.len());
            }
        }
        facets.sort_unstable();
        let n = result.cells.len();
        eprintln!(
            "{}: {n} cells in {secs:.2} s ({:.0} cells/s, {} threads): {} ok, {} empty, {} degenerate, {} unreachable; facets median {}; {} bytes ({:.0} per cell)",
            args.out.display(),
            n as f64 / secs.max(1e-9),
            rayon::current_num_threads(),
            counts[0],
            counts[1],
            counts[2],
            counts[3],
            facets.get(facets.len() / 2).copied().unwrap_or(0),
            bytes.len(),
            bytes.len() as f64 / n as f64
        );
    }
    Ok(())
}

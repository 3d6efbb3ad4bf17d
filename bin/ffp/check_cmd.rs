//! `ffp check`: a table's error rates against exact solves.

use anyhow::{Context, Result};
use ffp::sweep::{self, Spec};
use ffp::tolerance::Tolerances;
use ffp_lookup::Table;

use crate::args::CheckArgs;

pub fn run(args: &CheckArgs) -> Result<()> {
    if !(1..=10_000_000).contains(&args.samples) {
        anyhow::bail!("--samples: must be in 1..=10000000, got {}", args.samples);
    }
    let bytes = std::fs::read(&args.table)
        .with_context(|| format!("{}: cannot read", args.table.display()))?;
    let t = Table::from_bytes(&bytes)
        .map_err(|e| anyhow::anyhow!("{}: not a valid ffp table: {e}", args.table.display()))?;
    let spec = Spec::load(&args.spec)?;
    if spec.text != t.spec() || spec.urdf_sha256[..] != *t.urdf_sha256() {
        anyhow::bail!(
            "{}: the table was made from another spec or URDF than {}",
            args.table.display(),
            args.spec.display()
        );
    }
    let r = sweep::check(&spec, &t, args.samples, &Tolerances::default());
    if args.json {
        let rates: Vec<_> = r
            .rates
            .iter()
            .map(|(m, s, ff, fi)| {
                serde_json::json!({"mode": m, "shrink": s, "false_feasible": ff, "false_infeasible": fi,
                    "false_feasible_rate": *ff as f64 / r.forces.max(1) as f64,
                    "false_infeasible_rate": *fi as f64 / r.forces.max(1) as f64})
            })
            .collect();
        let errors: Vec<_> = r
            .margin_errors
            .iter()
            .map(|(m, abs, opt)| serde_json::json!({"mode": m, "worst_abs_n": abs, "worst_optimism_n": opt}))
            .collect();
        println!(
            "{}",
            serde_json::json!({"keys": r.keys, "forces": r.forces, "rates": rates, "margin_errors": errors})
        );
        return Ok(());
    }
    println!(
        "{} keys, {} forces (0.5-1.5x the exact largest force along random directions)",
        r.keys, r.forces
    );
    for (m, s, ff, fi) in &r.rates {
        let n = r.forces.max(1) as f64;
        println!(
            "  {m:<12} shrink {s:.1}: false feasible {ff} ({:.2}%), false infeasible {fi} ({:.2}%)",
            100.0 * *ff as f64 / n,
            100.0 * *fi as f64 / n
        );
    }
    for (m, abs, opt) in &r.margin_errors {
        println!("  {m:<12} worst margin error {abs:.3} N, worst overstatement {opt:+.3} N");
    }
    Ok(())
}

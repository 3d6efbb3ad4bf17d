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
    let r = sweep::check::check_seeded(&spec, &t, args.samples, args.seed, &Tolerances::default());
    if args.json {
        let rates: Vec<_> = r
            .rates
            .iter()
            .map(|x| {
                serde_json::json!({"mode": x.mode, "shrink": x.shrink,
                    "false_feasible": x.false_feasible, "false_infeasible": x.false_infeasible,
                    "false_feasible_rate": x.false_feasible as f64 / r.forces.max(1) as f64,
                    "false_infeasible_rate": x.false_infeasible as f64 / r.forces.max(1) as f64})
            })
            .collect();
        let errors: Vec<_> = r
            .margin_errors
            .iter()
            .map(|e| {
                serde_json::json!({"mode": e.mode, "worst_abs_n": e.worst, "worst_abs_inside_n": e.worst_inside,
                    "worst_optimism_n": e.optimism,
                    "worst_optimism_feasible_n": e.optimism_feasible.is_finite().then_some(e.optimism_feasible),
                    "worst_at": {"key": e.key, "force_n": e.force, "exact_margin_n": e.exact,
                        "table_margin_n": e.table}})
            })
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
    for x in &r.rates {
        let (m, s, ff, fi) = (&x.mode, x.shrink, x.false_feasible, x.false_infeasible);
        let n = r.forces.max(1) as f64;
        println!(
            "  {m:<12} shrink {s:.1}: false feasible {ff} ({:.2}%), false infeasible {fi} ({:.2}%)",
            100.0 * ff as f64 / n,
            100.0 * fi as f64 / n
        );
    }
    for e in &r.margin_errors {
        // Where the answer said feasible (>= 0), a conservative query may
        // not overstate; its negative answers are estimates.
        let feasible = if e.optimism_feasible.is_finite() {
            format!("{:+.3} N", e.optimism_feasible)
        } else {
            "none".to_string()
        };
        println!(
            "  {:<12} worst margin error {:.3} N ({:.3} N inside the FFP), worst overstatement {:+.3} N ({feasible} where the answer is >= 0)",
            e.mode, e.worst, e.worst_inside, e.optimism
        );
    }
    // Where the worst errors were, to look at again (`ffp dump --at`).
    let names: Vec<&str> = spec.axes.iter().map(|a| a.name.as_str()).collect();
    for e in r.margin_errors.iter().filter(|e| !e.key.is_empty()) {
        let key: Vec<String> = names
            .iter()
            .zip(&e.key)
            .map(|(n, v)| format!("{n}={v:.4}"))
            .collect();
        println!(
            "  {:<12} worst at {}, force ({:.2}, {:.2}, {:.2}) N: exact margin {:.3} N, table {:.3} N",
            e.mode,
            key.join(","),
            e.force[0],
            e.force[1],
            e.force[2],
            e.exact,
            e.table
        );
    }
    Ok(())
}

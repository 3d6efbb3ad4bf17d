//! `ffp dump`: check a table and summarise it.

use std::io::Write;

use anyhow::{Context, Result};
use ffp_lookup::{CellStatus, Table};
use serde_json::json;

use crate::args::DumpArgs;

pub fn run(args: &DumpArgs) -> Result<()> {
    let bytes = std::fs::read(&args.table)
        .with_context(|| format!("{}: cannot read", args.table.display()))?;
    let t = Table::from_bytes(&bytes)
        .map_err(|e| anyhow::anyhow!("{}: not a valid ffp table: {e}", args.table.display()))?;
    let mut counts = [0u64; 4];
    let mut facets: Vec<usize> = Vec::new();
    for i in 0..t.n_cells() {
        let c = t.cell(i).context("cell out of range in a checked table")?;
        counts[c.status as usize] += 1;
        if matches!(c.status, CellStatus::Ok | CellStatus::Degenerate) {
            facets.push(c.facets().count());
        }
    }
    facets.sort_unstable();
    let median = facets.get(facets.len() / 2).copied().unwrap_or(0);
    let (min, max) = (
        facets.first().copied().unwrap_or(0),
        facets.last().copied().unwrap_or(0),
    );
    let sha: String = t.urdf_sha256().iter().map(|b| format!("{b:02x}")).collect();
    let per_cell = t.len() as f64 / t.n_cells() as f64;
    let mut out = std::io::stdout().lock();
    if args.json {
        let axes: Vec<_> = t
            .axes()
            .iter()
            .map(|a| json!({"name": a.name, "lo": a.lo, "hi": a.hi, "count": a.count}))
            .collect();
        let v = json!({
            "robot": t.robot(),
            "urdf_sha256": sha,
            "conventions": t.conventions(),
            "axes": axes,
            "cells": t.n_cells(),
            "bytes": t.len(),
            "bytes_per_cell": per_cell,
            "ok": counts[0], "empty": counts[1], "degenerate": counts[2], "unreachable": counts[3],
            "facets": {"min": min, "median": median, "max": max},
        });
        writeln!(out, "{v}")?;
        return Ok(());
    }
    writeln!(
        out,
        "table        {} ({} bytes, {per_cell:.1} bytes per cell)",
        args.table.display(),
        t.len()
    )?;
    writeln!(out, "robot        {} (URDF sha256 {sha})", t.robot())?;
    writeln!(out, "conventions  {}", t.conventions())?;
    writeln!(out, "axes")?;
    for a in t.axes() {
        writeln!(
            out,
            "  {:<12} {} .. {} ({} points)",
            a.name, a.lo, a.hi, a.count
        )?;
    }
    writeln!(
        out,
        "cells        {}: {} ok, {} empty, {} degenerate, {} unreachable",
        t.n_cells(),
        counts[0],
        counts[1],
        counts[2],
        counts[3]
    )?;
    writeln!(out, "facets       min {min}, median {median}, max {max}")?;
    Ok(())
}

//! `ffp sweep` (every cell of a spec's grid, solved in parallel, into a
//! table; or one shard of it into a part file; or resumably, part by part)
//! and `ffp merge` (parts into the table).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicUsize;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use ffp::shard::{self, Part};
use ffp::sweep::{self, Spec};
use ffp::table::{self, CellData, Header};
use ffp::tolerance::Tolerances;
use ffp_lookup::CellStatus;

use crate::args::{MergeArgs, SweepArgs};

/// Exit code of a sweep stopped by --stop-after-parts.
pub const STOPPED: u8 = 3;

/// A sweep stopped on purpose (testing aid), told apart from failures.
#[derive(Debug)]
pub struct Stopped;

impl std::fmt::Display for Stopped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "stopped after the requested number of parts")
    }
}

impl std::error::Error for Stopped {}

fn progress_bar(quiet: bool, len: u64) -> indicatif::ProgressBar {
    // A progress bar with rate and ETA on stderr, only for a person watching.
    if quiet || !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(len);
    b.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} cells, {per_sec}, ETA {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    b
}

/// Parse "K/N" (each side a number, or with `env` an environment
/// variable's name or a number).
fn parse_shard(s: &str, env: bool) -> Result<(u32, u32)> {
    let Some((k, n)) = s.split_once('/') else {
        bail!(
            "--shard{}: expected K/N, got {s:?}",
            if env { "-from-env" } else { "" }
        );
    };
    let value = |side: &str, what: &str| -> Result<u32> {
        let side = side.trim();
        let text = if env && side.parse::<u32>().is_err() {
            std::env::var(side)
                .with_context(|| format!("--shard-from-env: {what} variable {side} is not set"))?
        } else {
            side.to_string()
        };
        text.trim()
            .parse::<u32>()
            .with_context(|| format!("--shard: {what} {text:?} is not a non-negative integer"))
    };
    let (k, n) = (value(k, "shard index")?, value(n, "shard count")?);
    if n == 0 || k >= n {
        bail!("--shard: shard {k}/{n} does not exist (need 0 <= K < N)");
    }
    Ok((k, n))
}

pub fn run(args: &SweepArgs) -> Result<()> {
    let spec = Spec::load(&args.spec)?;
    let tol = Tolerances::default();
    let shard = match (&args.shard, &args.shard_from_env) {
        (Some(s), _) => Some(parse_shard(s, false)?),
        (_, Some(s)) => Some(parse_shard(s, true)?),
        _ => None,
    };
    let t = Instant::now();
    if let Some((k, n)) = shard {
        let range = shard::cell_range(spec.n_cells() as u64, k, n);
        let bar = progress_bar(args.quiet, range.end - range.start);
        let fallbacks = AtomicUsize::new(0);
        let cells = sweep::run_cells(&spec, &tol, range, &|_| bar.inc(1), &fallbacks);
        bar.finish_and_clear();
        let part = Part {
            header: spec.header(),
            index: k,
            count: n,
            cells,
        };
        let bytes = shard::encode(&part).map_err(anyhow::Error::msg)?;
        table::write_atomic(&args.out, &bytes)
            .with_context(|| format!("{}: cannot write", args.out.display()))?;
        if !args.quiet {
            summary(
                &args.out,
                &part.cells,
                Some(t.elapsed().as_secs_f64()),
                None,
                Some(fallbacks.into_inner()),
            );
        }
        return Ok(());
    }
    let (cells, fallbacks) = match &args.checkpoint {
        None => {
            let bar = progress_bar(args.quiet, spec.n_cells() as u64);
            let r = sweep::run(&spec, &tol, &|_| bar.inc(1));
            bar.finish_and_clear();
            (r.cells, Some(r.fallbacks))
        }
        // Parts read from an earlier run do not say how they were solved.
        Some(dir) => (checkpointed(&spec, &tol, dir, args)?, None),
    };
    let solved = t.elapsed().as_secs_f64();
    let (bytes, cal) = calibrated(&spec, &spec.header(), &cells, &tol)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.spec.display()))?;
    table::write_atomic(&args.out, &bytes)
        .with_context(|| format!("{}: cannot write", args.out.display()))?;
    if !args.quiet {
        summary(
            &args.out,
            &cells,
            Some(solved),
            Some(bytes.len()),
            fallbacks,
        );
        calibration_summary(&cal, t.elapsed().as_secs_f64() - solved);
    }
    Ok(())
}

/// The table's bytes with the grid boxes' error bounds: encoded once
/// without, calibrated on that table (the bounds are of the blend the
/// stored, rounded rows give), encoded again with them.
fn calibrated(
    spec: &Spec,
    header: &Header,
    cells: &[CellData],
    tol: &Tolerances,
) -> Result<(Vec<u8>, sweep::Calibration), String> {
    let plain = table::encode(header, cells)?;
    if spec.box_samples == 0 {
        return Ok((plain, sweep::Calibration::default()));
    }
    let t = ffp_lookup::Table::from_bytes(&plain).map_err(|e| e.to_string())?;
    let cal = sweep::calibrate(spec, &t, spec.box_samples, tol);
    let bytes = table::encode_with_bounds(header, cells, &cal.codes, &cal.shape)?;
    Ok((bytes, cal))
}

/// One line on stderr: boxes calibrated, their bounds.
fn calibration_summary(cal: &sweep::Calibration, secs: f64) {
    if cal.boxes == 0 {
        return;
    }
    let quantiles = |mut b: Vec<f64>| {
        b.sort_by(f64::total_cmp);
        let at = |q: f64| {
            b.get(((b.len() as f64 - 1.0) * q).round() as usize)
                .copied()
                .unwrap_or(0.0)
        };
        [at(0.5), at(0.9), at(1.0)]
    };
    let e = quantiles(cal.bounds.iter().map(|b| b.0).collect());
    let r = quantiles(cal.bounds.iter().map(|b| 100.0 * b.1).collect());
    eprintln!(
        "box bounds: {} of {} grid boxes bounded ({} exact solves in {secs:.2} s); absolute median {:.2} N, p90 {:.2} N, max {:.2} N; relative median {:.1}%, p90 {:.1}%, max {:.1}%; error shape weights {}",
        cal.bounded,
        cal.boxes,
        cal.solves,
        e[0],
        e[1],
        e[2],
        r[0],
        r[1],
        r[2],
        cal.shape
            .iter()
            .map(|w| format!("{w:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}

/// A sweep in parts saved under `dir`; parts already there are reused.
fn checkpointed(
    spec: &Spec,
    tol: &Tolerances,
    dir: &Path,
    args: &SweepArgs,
) -> Result<Vec<CellData>> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    let n = args.parts.clamp(1, spec.n_cells().max(1) as u32);
    let header = spec.header();
    let mut parts = Vec::new();
    let (mut reused, mut computed) = (0u32, 0u32);
    let bar = progress_bar(args.quiet, spec.n_cells() as u64);
    for k in 0..n {
        let path = dir.join(Part::file_name(k, n));
        // A part from an earlier run counts only if it is whole and of this
        // very spec; anything else is recomputed (and overwritten).
        if let Ok(p) = shard::read(&path)
            && p.header == header
            && p.index == k
            && p.count == n
        {
            bar.inc(p.cells.len() as u64);
            parts.push((path, p));
            reused += 1;
            continue;
        }
        if args.stop_after_parts.is_some_and(|s| computed >= s) {
            bar.finish_and_clear();
            return Err(Stopped.into());
        }
        let range = shard::cell_range(spec.n_cells() as u64, k, n);
        let cells = sweep::run_cells(spec, tol, range, &|_| bar.inc(1), &AtomicUsize::new(0));
        let p = Part {
            header: header.clone(),
            index: k,
            count: n,
            cells,
        };
        let bytes = shard::encode(&p).map_err(anyhow::Error::msg)?;
        table::write_atomic(&path, &bytes)
            .with_context(|| format!("{}: cannot write", path.display()))?;
        parts.push((path, p));
        computed += 1;
    }
    bar.finish_and_clear();
    if !args.quiet {
        eprintln!(
            "{}: {n} parts, {reused} read from an earlier run, {computed} computed",
            dir.display()
        );
    }
    let (_, cells) = shard::merge(parts).map_err(anyhow::Error::msg)?;
    Ok(cells)
}

pub fn merge(args: &MergeArgs) -> Result<()> {
    let t = Instant::now();
    let files = shard::expand(&args.parts).map_err(anyhow::Error::msg)?;
    let mut parts: Vec<(PathBuf, Part)> = Vec::new();
    for f in files {
        let p = shard::read(&f).map_err(anyhow::Error::msg)?;
        parts.push((f, p));
    }
    let n_parts = parts.len();
    let (header, cells): (Header, Vec<CellData>) =
        shard::merge(parts).map_err(anyhow::Error::msg)?;
    // The box bounds need solves, so the robot: from the spec, which must
    // be the one the parts were swept from.
    let (bytes, cal) = match &args.spec {
        Some(path) => {
            let spec = Spec::load(path)?;
            if spec.header() != header {
                bail!(
                    "{}: the parts were swept from another spec or URDF",
                    path.display()
                );
            }
            calibrated(&spec, &header, &cells, &Tolerances::default())
                .map_err(anyhow::Error::msg)?
        }
        None => (
            table::encode(&header, &cells).map_err(anyhow::Error::msg)?,
            sweep::Calibration::default(),
        ),
    };
    table::write_atomic(&args.out, &bytes)
        .with_context(|| format!("{}: cannot write", args.out.display()))?;
    if !args.quiet {
        eprintln!(
            "merged {n_parts} parts in {:.2} s",
            t.elapsed().as_secs_f64()
        );
        summary(&args.out, &cells, None, Some(bytes.len()), None);
        if args.spec.is_none() {
            eprintln!(
                "no --spec: the grid boxes have no error bounds (margin_bounded answers only on grid points)"
            );
        }
        calibration_summary(&cal, t.elapsed().as_secs_f64());
    }
    Ok(())
}

/// One line on stderr: cells per status, facets, projection fallbacks
/// (when known), time, rate, bytes.
fn summary(
    out: &Path,
    cells: &[CellData],
    secs: Option<f64>,
    bytes: Option<usize>,
    fallbacks: Option<usize>,
) {
    let mut counts = [0usize; 5];
    let mut facets = Vec::new();
    for c in cells {
        counts[c.status as usize] += 1;
        if matches!(c.status, CellStatus::Ok | CellStatus::Degenerate) {
            facets.push(c.facets.len());
        }
    }
    facets.sort_unstable();
    let n = cells.len();
    let fell = fallbacks
        .map(|f| format!("; {f} projection fallbacks"))
        .unwrap_or_default();
    let size = bytes
        .map(|b| format!("; {b} bytes ({:.0} per cell)", b as f64 / n.max(1) as f64))
        .unwrap_or_default();
    let time = secs
        .map(|s| {
            format!(
                " in {s:.2} s ({:.0} cells/s, {} threads)",
                n as f64 / s.max(1e-9),
                rayon::current_num_threads()
            )
        })
        .unwrap_or_default();
    eprintln!(
        "{}: {n} cells{time}: {} ok, {} empty, {} degenerate, {} unreachable, {} failed; facets median {}{fell}{size}",
        out.display(),
        counts[0],
        counts[1],
        counts[2],
        counts[3],
        counts[4],
        facets.get(facets.len() / 2).copied().unwrap_or(0),
    );
}

//! `ffp dump`: check a table and show what is in it: the summary, one cell
//! (text, JSON, cddlib `.ine`, a picture, its configuration as a case
//! file), or a heat map over two axes.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use ffp::heatmap::{self, CellValue, HeatMap};
use ffp::polytope::{HRep, cdd};
use ffp::solver::{self, Solution, SolveStatus, report};
use ffp::sweep::{self, Spec};
use ffp::table;
use ffp::tolerance::Tolerances;
use ffp::{Workspace, statics};
use ffp_lookup::format::MAX_AXES;
use ffp_lookup::grid::{self, GridError};
use ffp_lookup::{Cell, CellStatus, Table};
use serde_json::json;

use crate::args::{CellFormat, DumpArgs, MapValue};
use crate::solve_cmd;

/// The lower-case name of a cell status.
pub fn status_name(s: CellStatus) -> &'static str {
    match s {
        CellStatus::Ok => "ok",
        CellStatus::Empty => "empty",
        CellStatus::Degenerate => "degenerate",
        CellStatus::Unreachable => "unreachable",
        CellStatus::Failed => "failed",
    }
}

/// The unit of an axis: lengths for the foot and base height, radians for
/// the tilts and joint-angle axes.
fn unit(axis: &str) -> &'static str {
    match axis {
        "foot_x" | "foot_y" | "foot_z" | "base_height" => "m",
        _ => "rad",
    }
}

pub fn run(args: &DumpArgs) -> Result<()> {
    let bytes = std::fs::read(&args.table)
        .with_context(|| format!("{}: cannot read", args.table.display()))?;
    let t = Table::from_bytes(&bytes)
        .map_err(|e| anyhow!("{}: not a valid ffp table: {e}", args.table.display()))?;
    let at = args.at.as_deref().map(|s| parse_at(s, &t)).transpose()?;
    if let Some(map) = &args.map {
        return draw_map(args, &t, map, at.as_deref().unwrap_or(&[]));
    }
    let idx = match (&args.cell, &at) {
        (Some(c), _) => Some(parse_cell(c, &t)?),
        (None, Some(at)) => Some(grid_index_at(&t, at)),
        (None, None) => None,
    };
    let Some(idx) = idx else {
        if args.plot.is_some() || args.case.is_some() || args.format != CellFormat::Text {
            bail!("--plot, --case and --format are about one cell: name it with --cell or --at");
        }
        return summary(args, &t);
    };
    show_cell(args, &t, &idx)
}

/// `--at name=value,...`, checked against the axes.
fn parse_at(s: &str, t: &Table<'_>) -> Result<Vec<(usize, f64)>> {
    let mut out: Vec<(usize, f64)> = Vec::new();
    for item in s.split(',').map(str::trim).filter(|x| !x.is_empty()) {
        let Some((name, value)) = item.split_once('=') else {
            bail!("--at: expected AXIS=VALUE, got {item:?}");
        };
        let name = name.trim();
        let names: Vec<&str> = t.axes().iter().map(|a| a.name).collect();
        let Some(k) = names.iter().position(|n| *n == name) else {
            bail!(
                "--at: the table has no axis {name:?} (its axes: {})",
                names.join(", ")
            );
        };
        let v: f64 = value
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| anyhow!("--at: {name}={value:?} is not a finite number"))?;
        let a = &t.axes()[k];
        let slack = 1e-9 * (1.0 + a.hi.abs().max(a.lo.abs()));
        if v < a.lo - slack || v > a.hi + slack {
            bail!(
                "--at: {name}={v} is outside the axis {name} ({} .. {} {})",
                a.lo,
                a.hi,
                unit(name)
            );
        }
        if out.iter().any(|(j, _)| *j == k) {
            bail!("--at: axis {name} given twice");
        }
        out.push((k, v));
    }
    Ok(out)
}

/// `--cell i,j,...`: one 0-based index per axis, each in range.
fn parse_cell(s: &str, t: &Table<'_>) -> Result<Vec<u32>> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != t.axes().len() {
        bail!(
            "--cell: {} indices given, the table has {} axes ({})",
            parts.len(),
            t.axes().len(),
            t.axes()
                .iter()
                .map(|a| a.name)
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let idx = parts
        .iter()
        .zip(t.axes())
        .map(|(p, a)| {
            p.parse()
                .map_err(|_| anyhow!("--cell: {p:?} is not an index (axis {})", a.name))
        })
        .collect::<Result<Vec<u32>>>()?;
    if let Err(GridError::IndexOutOfRange { axis, index }) = grid::check_index(t.axes(), &idx) {
        let a = &t.axes()[axis];
        bail!(
            "--cell: index {index} is outside the axis {} (0 .. {})",
            a.name,
            a.count - 1
        );
    }
    Ok(idx)
}

/// Grid index nearest the given axis values (the runtime's nearest-cell
/// rule, [`grid::nearest_index`]); other axes at their middle.
fn grid_index_at(t: &Table<'_>, at: &[(usize, f64)]) -> Vec<u32> {
    let key: Vec<f64> = t
        .axes()
        .iter()
        .enumerate()
        .map(|(k, a)| match at.iter().find(|(j, _)| *j == k) {
            Some((_, v)) => *v,
            None => a.point((a.count - 1) / 2),
        })
        .collect();
    // `parse_at` checked the values (finite) and the table its axes.
    let (idx, _) = grid::nearest_index(t.axes(), &key).unwrap_or(([0; MAX_AXES], false));
    idx[..t.axes().len()].to_vec()
}

fn flat_index(t: &Table<'_>, idx: &[u32]) -> u64 {
    grid::index_of(t.axes(), idx)
}

fn key_of(t: &Table<'_>, idx: &[u32]) -> Vec<f64> {
    t.axes().iter().zip(idx).map(|(a, &i)| a.point(i)).collect()
}

fn key_text(t: &Table<'_>, idx: &[u32]) -> String {
    t.axes()
        .iter()
        .zip(idx)
        .map(|(a, &i)| format!("{}={}", a.name, fmt_num(a.point(i))))
        .collect::<Vec<_>>()
        .join(",")
}

fn fmt_num(v: f64) -> String {
    let s = format!("{:.6}", v + 0.0);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// The spec the table was made from, for what needs the robot model: from
/// --spec, or from the text the table stores (its URDF relative to the
/// table's folder, or --robot), the URDF checked against the stored sha256.
fn load_spec(args: &DumpArgs, t: &Table<'_>, what: &str) -> Result<Spec> {
    let Some(path) = &args.spec else {
        let spec = Spec::from_text(t.spec().to_string(), &args.table, args.robot.as_deref())
            .map_err(|e| {
                anyhow!("{what}: the robot of the spec stored in the table: {e} (give --robot URDF or --spec SPEC.toml)")
            })?;
        if spec.urdf_sha256[..] != *t.urdf_sha256() {
            bail!(
                "{what}: {} is not the URDF the table was made from (its sha256 differs); give --robot URDF",
                spec.urdf_path.display()
            );
        }
        return Ok(spec);
    };
    let spec = Spec::load(path)?;
    if spec.text != t.spec() || spec.urdf_sha256[..] != *t.urdf_sha256() {
        bail!(
            "{}: the table was made from another spec or URDF than {}",
            args.table.display(),
            path.display()
        );
    }
    Ok(spec)
}

fn show_cell(args: &DumpArgs, t: &Table<'_>, idx: &[u32]) -> Result<()> {
    let tol = Tolerances::default();
    let i = flat_index(t, idx);
    let cell: Cell<'_> = t.cell(i).context("cell out of range in a checked table")?;
    let name = format!(
        "cell {} [{}]",
        i,
        idx.iter().map(u32::to_string).collect::<Vec<_>>().join(",")
    );
    let sol = table::cell_solution(&cell, &tol)
        .map_err(|e| anyhow!("{}: {name}: {e}", args.table.display()))?;
    // What needs the robot: the configuration, rebuilt as the sweep built it.
    if args.plot.is_some() || args.case.is_some() {
        let spec = load_spec(
            args,
            t,
            if args.case.is_some() {
                "--case"
            } else {
                "--plot"
            },
        )?;
        let mut ws = Workspace::new(&spec.model);
        let (ground, foot0) = spec.nominal_points();
        let cfg = sweep::cell_config(&spec, &mut ws, &key_of(t, idx), &ground, &foot0).ok_or_else(
            || {
                anyhow!(
                    "{name} ({}) is unreachable: inverse kinematics finds no configuration",
                    key_text(t, idx)
                )
            },
        )?;
        if let Some(out) = &args.case {
            let urdf = relative_to(&spec.urdf_path, out.parent().unwrap_or(Path::new(".")));
            let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("cell");
            let desc = format!(
                "{} of table {} ({}), exported by ffp dump --case",
                name,
                args.table.display(),
                key_text(t, idx)
            );
            let v = ffp::config::case_json(&spec.model, &cfg, &urdf, stem, &desc);
            let text = serde_json::to_string_pretty(&v)? + "\n";
            table::write_atomic(out, text.as_bytes())
                .with_context(|| format!("{}: cannot write", out.display()))?;
        }
        if let Some(plot) = &args.plot {
            let Some(s) = &sol else {
                bail!(
                    "{name} is {}: no polytope to draw",
                    status_name(cell.status)
                );
            };
            statics::evaluate(&spec.model, &mut ws, &cfg);
            let problem = solver::Problem::new(&spec.model, &ws, &cfg);
            let mut s = s.clone();
            s.mass = problem.mass;
            s.com = problem.com;
            let title = format!("{} {name} ({})", t.robot(), key_text(t, idx));
            ffp::plot::write(plot, &ffp::plot::svg(&title, &s, &problem))
                .map_err(|e| anyhow!("--plot: {e}"))?;
        }
    }
    let mut out = std::io::stdout().lock();
    if args.format == CellFormat::Ine {
        let Some(s) = &sol else {
            bail!(
                "{name} is {}: no polytope to write",
                status_name(cell.status)
            );
        };
        let mut h = HRep::new(3);
        for (a, b) in s.polytope.h.rows() {
            h.push(a, b);
        }
        for (a, b) in s.polytope.h.eq_rows() {
            h.push_eq(a, b);
        }
        write!(out, "{}", cdd::write_ine(&h))?;
        return Ok(());
    }
    if args.json {
        let mut v = match &sol {
            Some(s) => report::ffp_json(s),
            None => {
                let empty = Solution {
                    status: SolveStatus::Empty,
                    polytope: ffp::polytope::Polytope::empty(3),
                    reason: None,
                    certificate: None,
                    mass: f64::NAN,
                    com: nalgebra::Vector3::from_element(f64::NAN),
                    tol,
                    fallback: None,
                };
                report::ffp_json(&empty)
            }
        };
        v["status"] = json!(status_name(cell.status));
        if let Some(why) = t.failure(i) {
            v["reason"] = json!(why);
        }
        v["cell"] = json!(i);
        v["grid_index"] = json!(idx);
        let key: serde_json::Map<String, serde_json::Value> = t
            .axes()
            .iter()
            .zip(idx)
            .map(|(a, &j)| (a.name.to_string(), json!(a.point(j))))
            .collect();
        v["key"] = json!(key);
        writeln!(out, "{}", serde_json::to_string(&v)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "{name} of {} ({})",
        args.table.display(),
        key_text(t, idx)
    )?;
    match &sol {
        Some(s) => solve_cmd::write_solution(
            &mut out,
            s,
            &[],
            "from the table: quantised rows",
            None,
            None,
        )?,
        None => writeln!(
            out,
            "status    {}: {}",
            status_name(cell.status),
            match cell.status {
                CellStatus::Empty =>
                    "no stance forces balance the robot within the torque limits and friction cones",
                CellStatus::Failed => t.failure(i).unwrap_or("the solver refused the cell"),
                _ => "inverse kinematics finds no configuration within the joint limits",
            }
        )?,
    }
    Ok(())
}

/// `path` relative to `dir` when both resolve, else `path` absolute.
pub(crate) fn relative_to(path: &Path, dir: &Path) -> String {
    let abs = |p: &Path| std::fs::canonicalize(p).ok();
    let (Some(p), Some(d)) = (
        abs(path),
        abs(if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        }),
    ) else {
        return path.display().to_string();
    };
    let (pc, dc): (Vec<_>, Vec<_>) = (p.components().collect(), d.components().collect());
    let common = pc.iter().zip(&dc).take_while(|(a, b)| a == b).count();
    let mut rel = std::path::PathBuf::new();
    for _ in common..dc.len() {
        rel.push("..");
    }
    for c in &pc[common..] {
        rel.push(c);
    }
    rel.display().to_string()
}

fn summary(args: &DumpArgs, t: &Table<'_>) -> Result<()> {
    let mut counts = [0u64; 5];
    let mut facets: Vec<usize> = Vec::new();
    let mut min_force: Vec<f64> = Vec::new();
    let mut zero_outside = 0u64;
    for i in 0..t.n_cells() {
        let c = t.cell(i).context("cell out of range in a checked table")?;
        counts[c.status as usize] += 1;
        if matches!(c.status, CellStatus::Ok | CellStatus::Degenerate) {
            facets.push(c.facets().count());
        }
        if c.status == CellStatus::Ok {
            let m = c.facets().map(|r| r.offset).fold(f64::INFINITY, f64::min);
            if m >= 0.0 {
                min_force.push(m);
            } else {
                zero_outside += 1;
            }
        }
    }
    facets.sort_unstable();
    min_force.sort_by(f64::total_cmp);
    let stats = |v: &[usize]| {
        (
            v.first().copied().unwrap_or(0),
            v.get(v.len() / 2).copied().unwrap_or(0),
            v.last().copied().unwrap_or(0),
        )
    };
    let (fmin, fmed, fmax) = stats(&facets);
    let mf = |k: usize| min_force.get(k).copied();
    let (mmin, mmed, mmax) = (mf(0), mf(min_force.len() / 2), min_force.last().copied());
    // The grid boxes' error bounds (a box per cell below every last index).
    let boxes = (0..t.n_cells())
        .filter(|&i| ffp_lookup::grid::is_box_lower(t.axes(), i))
        .count();
    let mut bound_e = Vec::new();
    let mut bound_r = Vec::new();
    for i in 0..t.n_cells() {
        if let Some((e, r)) = t.box_bounds(i) {
            bound_e.push(e);
            bound_r.push(r);
        }
    }
    let quantiles = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v.get(v.len() / 2).copied(), v.last().copied())
    };
    let (e_med, e_max) = quantiles(&mut bound_e);
    let (r_med, r_max) = quantiles(&mut bound_r);
    let sha: String = t.urdf_sha256().iter().map(|b| format!("{b:02x}")).collect();
    let per_cell = t.len() as f64 / t.n_cells() as f64;
    let spec: Option<toml::Table> = t.spec().parse().ok();
    let field = |k: &str| {
        spec.as_ref()
            .and_then(|s| s.get(k))
            .map(|v| v.to_string())
            .unwrap_or_else(|| "?".into())
    };
    let mut out = std::io::stdout().lock();
    if args.json {
        let axes: Vec<_> = t
            .axes()
            .iter()
            .zip(t.shape_weights())
            .map(|(a, w)| json!({"name": a.name, "lo": a.lo, "hi": a.hi, "count": a.count, "shape_weight": w}))
            .collect();
        let v = json!({
            "robot": t.robot(),
            "urdf_sha256": sha,
            "conventions": t.conventions(),
            "spec": t.spec(),
            "axes": axes,
            "cells": t.n_cells(),
            "bytes": t.len(),
            "bytes_per_cell": per_cell,
            "ok": counts[0], "empty": counts[1], "degenerate": counts[2], "unreachable": counts[3], "failed": counts[4],
            "failures": t.failures().map(|(i, why)| json!({"cell": i, "reason": why})).collect::<Vec<_>>(),
            "facets": {"min": fmin, "median": fmed, "max": fmax},
            "min_force_n": {"min": mmin, "median": mmed, "max": mmax, "cells_zero_outside": zero_outside},
            "box_bounds": {"boxes": boxes, "bounded": bound_e.len(), "absolute_n": {"median": e_med, "max": e_max}, "per_newton": {"median": r_med, "max": r_max}},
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
    writeln!(
        out,
        "spec         manipulating {}, standing on {}, mu {}, {} pyramid faces ({} lines; --json prints it)",
        field("manip_leg"),
        field("stance_legs"),
        field("mu"),
        field("pyramid_faces"),
        t.spec().lines().count()
    )?;
    writeln!(out, "conventions  {}", t.conventions())?;
    writeln!(out, "axes")?;
    for (a, w) in t.axes().iter().zip(t.shape_weights()) {
        writeln!(
            out,
            "  {:<12} {} .. {} {} ({} points, error-shape weight {w:.3})",
            a.name,
            a.lo,
            a.hi,
            unit(a.name),
            a.count
        )?;
    }
    writeln!(
        out,
        "cells        {}: {} ok, {} empty, {} degenerate, {} unreachable, {} failed",
        t.n_cells(),
        counts[0],
        counts[1],
        counts[2],
        counts[3],
        counts[4]
    )?;
    for (i, why) in t.failures().take(10) {
        writeln!(out, "  failed cell {i}: {why}")?;
    }
    if counts[4] > 10 {
        writeln!(
            out,
            "  ... and {} more failed cells (--json lists all)",
            counts[4] - 10
        )?;
    }
    writeln!(out, "facets       min {fmin}, median {fmed}, max {fmax}")?;
    match (mmin, mmed, mmax) {
        (Some(a), Some(b), Some(c)) => writeln!(
            out,
            "min force    smallest infeasible force over ok cells: min {a:.3} N, median {b:.3} N, max {c:.3} N; {zero_outside} cells with f = 0 outside"
        )?,
        _ => writeln!(
            out,
            "min force    no ok cell with f = 0 inside ({zero_outside} with f = 0 outside)"
        )?,
    }
    match (e_med, e_max, r_med, r_max) {
        (Some(a), Some(b), Some(c), Some(d)) => writeln!(
            out,
            "box bounds   {} of {boxes} grid boxes bounded (margin_bounded): e median {a:.2} N, max {b:.2} N; r median {:.2}%, max {:.2}% of |f| (the force norm)",
            bound_e.len(),
            100.0 * c,
            100.0 * d
        )?,
        _ => writeln!(
            out,
            "box bounds   none of {boxes} grid boxes (a table made without calibration, or none could be)"
        )?,
    }
    Ok(())
}

fn draw_map(args: &DumpArgs, t: &Table<'_>, map: &str, at: &[(usize, f64)]) -> Result<()> {
    let names: Vec<&str> = t.axes().iter().map(|a| a.name).collect();
    let pick = |n: &str| {
        names.iter().position(|x| *x == n.trim()).ok_or_else(|| {
            anyhow!(
                "--map: the table has no axis {:?} (its axes: {})",
                n.trim(),
                names.join(", ")
            )
        })
    };
    let Some((a1, a2)) = map.split_once(',') else {
        bail!("--map: expected AXIS1,AXIS2, got {map:?}");
    };
    let (kx, ky) = (pick(a1)?, pick(a2)?);
    if kx == ky {
        bail!("--map: the two axes must differ, got {} twice", names[kx]);
    }
    if let Some((k, _)) = at.iter().find(|(k, _)| *k == kx || *k == ky) {
        bail!(
            "--at: {} is a map axis; --at holds the other axes",
            names[*k]
        );
    }
    let out = args.out.as_ref().context("--map needs --out FILE")?;
    let base = grid_index_at(t, at);
    let (ax, ay) = (&t.axes()[kx], &t.axes()[ky]);
    let dir = {
        let d = args.dir;
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        [d[0] / n, d[1] / n, d[2] / n]
    };
    let statuses = [
        CellStatus::Ok,
        CellStatus::Empty,
        CellStatus::Degenerate,
        CellStatus::Unreachable,
        CellStatus::Failed,
    ];
    let mut values = Vec::new();
    for iy in 0..ay.count {
        for ix in 0..ax.count {
            let mut idx = base.clone();
            idx[kx] = ix;
            idx[ky] = iy;
            let c = t
                .cell(flat_index(t, &idx))
                .context("cell out of range in a checked table")?;
            let has = matches!(c.status, CellStatus::Ok | CellStatus::Degenerate);
            let missing = || CellValue::Missing(status_name(c.status).to_string());
            values.push(match args.value {
                MapValue::Status => CellValue::Category(c.status as usize),
                MapValue::Facets if has => CellValue::Number(c.facets().count() as f64),
                MapValue::MinForce if has => {
                    CellValue::Number(c.facets().map(|r| r.offset).fold(f64::INFINITY, f64::min))
                }
                MapValue::MaxForce if has => match c.max_force_along(&dir) {
                    Ok(Some(v)) => CellValue::Number(v),
                    _ => CellValue::Missing("ray misses the polytope".into()),
                },
                _ => missing(),
            });
        }
    }
    let held: Vec<String> = t
        .axes()
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != kx && *k != ky)
        .map(|(k, a)| {
            format!(
                "{} = {} {}",
                a.name,
                fmt_num(a.point(base[k])),
                unit(a.name)
            )
        })
        .collect();
    let (what, label) = match args.value {
        MapValue::MinForce => (
            "smallest infeasible force".to_string(),
            "smallest infeasible force (N)".to_string(),
        ),
        MapValue::MaxForce => (
            format!(
                "largest force along ({}, {}, {})",
                fmt_num(dir[0]),
                fmt_num(dir[1]),
                fmt_num(dir[2])
            ),
            "largest force (N)".to_string(),
        ),
        MapValue::Facets => ("facet count".to_string(), "facets".to_string()),
        MapValue::Status => ("cell status".to_string(), String::new()),
    };
    let categories = if args.value == MapValue::Status {
        let colours = ["#3a9d5d", "#d64541", "#f0a202", "#9e9e9e", "#7b3fa0"];
        statuses
            .iter()
            .zip(colours)
            .map(|(s, c)| (status_name(*s).to_string(), c.to_string()))
            .collect()
    } else {
        Vec::new()
    };
    let m = HeatMap {
        title: format!("{}: {what}", t.robot()),
        subtitle: if held.is_empty() {
            String::new()
        } else {
            format!("held at {}", held.join(", "))
        },
        note: match args.value {
            MapValue::MinForce => {
                "the weakest infeasible push (smallest facet offset); below 0, not even f = 0 is feasible".into()
            }
            MapValue::MaxForce => "how hard the foot can push along that direction".into(),
            _ => String::new(),
        },
        x_label: format!("{} ({})", ax.name, unit(ax.name)),
        y_label: format!("{} ({})", ay.name, unit(ay.name)),
        xs: (0..ax.count).map(|i| ax.point(i)).collect(),
        ys: (0..ay.count).map(|i| ay.point(i)).collect(),
        values,
        value_label: label,
        categories,
    };
    ffp::plot::write(out, &heatmap::svg(&m)).map_err(|e| anyhow!("--out: {e}"))?;
    Ok(())
}

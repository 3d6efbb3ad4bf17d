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
    if let Some(n) = args.random {
        return random(
            &cases,
            n,
            Sample {
                repeat: args.repeat,
                only: args.only,
                case: args.case.clone(),
            },
            args.json,
            !args.no_fallback,
        );
    }
    if let Some(n) = args.walk {
        return walk(&cases, n, args.step_scale, args.hits, args.json);
    }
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

/// [`ffp::solver::realtime::Status`] in discriminant order.
const STATUS_NAMES: [&str; 5] = ["ok", "empty", "degenerate", "overflow", "failed"];

/// How `--random` times its configurations.
struct Sample {
    /// Solves per configuration (the fastest counts).
    repeat: usize,
    /// Only this configuration.
    only: Option<usize>,
    /// Where to write it as a case file.
    case: Option<std::path::PathBuf>,
}

/// `--random N`: the real-time solver on N random configurations per case.
fn random(cases: &[ffp::Case], n: usize, sample: Sample, json: bool, fallback: bool) -> Result<()> {
    let Sample {
        repeat,
        only,
        case: export,
    } = sample;
    use ffp::solver::realtime::{Capacity, Output, Solver, Status};
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    if !(1..=10_000_000).contains(&n) {
        anyhow::bail!("--random: must be in 1..=10000000, got {n}");
    }
    if !(1..=100).contains(&repeat) {
        anyhow::bail!("--repeat: must be in 1..=100, got {repeat}");
    }
    if let Some(i) = only.filter(|&i| i >= n) {
        anyhow::bail!("--only: must be below --random's {n}, got {i}");
    }
    if export.is_some() && cases.len() != 1 {
        anyhow::bail!("--case: needs exactly one case file, got {}", cases.len());
    }
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for case in cases {
        let model = &case.model;
        let mut solver = Solver::new(model, Capacity::default());
        solver.set_exact_fallback(fallback);
        let mut result = Output::new(solver.capacity());
        // Seeded: the same configurations on every run.
        let mut unit = uniform(0x2021);
        let mut c = case.config.clone();
        let nl = model.legs().len();
        let mut times = Vec::with_capacity(n);
        let mut statuses = [0usize; 5];
        let (mut fallbacks, mut merges) = (0usize, 0usize);
        let (mut plain_max, mut slowest) = (0.0f64, 0usize);
        // Refused configurations: counted and listed (to replay one with
        // `--only`), the first one's reason shown.
        let mut first_failure: Option<String> = None;
        let mut refused: Vec<usize> = Vec::new();
        // With --only: the configuration solved (for --case).
        let mut c_only = c.clone();
        for i in 0..n {
            for (k, q) in c.q.iter_mut().enumerate() {
                let [lo, hi] = model.joints()[k].position_limits;
                *q = (case.config.q[k] + 1.2 * unit() - 0.6).clamp(lo, hi);
            }
            let t = case.config.world_from_base.translation.vector;
            let (r, p, y) = (0.8 * unit() - 0.4, 0.8 * unit() - 0.4, 6.2 * unit() - 3.1);
            c.world_from_base = Isometry3::from_parts(
                Translation3::from(t),
                UnitQuaternion::from_euler_angles(r, p, y),
            );
            c.manip_leg = ((unit() * nl as f64) as usize).min(nl - 1);
            c.stance_legs.clear();
            c.stance_legs.extend((0..nl).filter(|&l| l != c.manip_leg));
            let mu = 0.3 + 0.7 * unit();
            c.mu.iter_mut().for_each(|m| *m = mu);
            c.pyramid_faces = [4, 6, 8][((unit() * 3.0) as usize).min(2)];
            if only.is_some_and(|o| o != i) {
                continue;
            }
            if only.is_some() {
                c_only = c.clone();
            }
            let mut fastest = f64::INFINITY;
            let mut status = Status::Failed;
            for _ in 0..repeat {
                let start = Instant::now();
                status = solver.solve(&c, &mut result);
                fastest = fastest.min(start.elapsed().as_secs_f64() * 1e6);
            }
            times.push((fastest, i));
            // The slowest plain solve (no fallback, no merge, no refusal,
            // which may come after a failed exact attempt): the tail
            // without the paths that are known to be slow.
            if !result.fallback && !result.merged && status != Status::Failed && fastest > plain_max
            {
                plain_max = fastest;
                slowest = i;
            }
            statuses[status as usize] += 1;
            fallbacks += usize::from(result.fallback);
            merges += usize::from(result.merged);
            if status == Status::Failed {
                if first_failure.is_none() {
                    first_failure = solver.error().map(|e| e.to_string());
                }
                refused.push(i);
            }
        }
        if let Some(o) = only {
            if let Some(path) = &export {
                let dir = path.parent().unwrap_or(std::path::Path::new("."));
                let urdf = crate::dump_cmd::relative_to(&case.urdf_path, dir);
                let stem = path
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .unwrap_or("random");
                let desc = format!(
                    "Random configuration #{o} of {n} around {} (ffp bench --random {n} --only {o}), exported by ffp bench --case",
                    case.name
                );
                let v = ffp::config::case_json(model, &c_only, &urdf, stem, &desc);
                let text = serde_json::to_string_pretty(&v)? + "\n";
                ffp::table::write_atomic(path, text.as_bytes())
                    .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))?;
            }
            let (time, _) = times.first().copied().unwrap_or((f64::NAN, o));
            let status = statuses.iter().position(|&k| k > 0).unwrap_or(4);
            if json {
                let v = serde_json::json!({
                    "case": case.name, "random": n, "only": o, "us": time,
                    "status": STATUS_NAMES[status], "fallback": fallbacks > 0,
                    "merged": merges > 0, "error": first_failure,
                });
                writeln!(out, "{v}")?;
            } else {
                writeln!(
                    out,
                    "{}: random configuration #{o} of {n}: {} in {time:.1} us{}{}{}",
                    case.name,
                    STATUS_NAMES[status],
                    if fallbacks > 0 {
                        ", by the exact fallback"
                    } else {
                        ""
                    },
                    if merges > 0 { ", facets merged" } else { "" },
                    first_failure
                        .as_deref()
                        .map(|e| format!(": {e}"))
                        .unwrap_or_default(),
                )?;
            }
            continue;
        }
        times.sort_by(|a, b| a.0.total_cmp(&b.0));
        let at = |f: f64| times[((times.len() - 1) as f64 * f).round() as usize];
        let q = |f: f64| at(f).0;
        let (median, p99, p999, max) = (q(0.5), q(0.99), q(0.999), q(1.0));
        let median_index = at(0.5).1;
        if json {
            let v = serde_json::json!({
                "case": case.name, "random": n, "median_us": median, "p99_us": p99,
                "p999_us": p999, "max_us": max, "max_over_median": max / median,
                "ok": statuses[0], "empty": statuses[1], "degenerate": statuses[2],
                "overflow": statuses[3], "failed": statuses[4], "first_failure": first_failure,
                "failed_indices": refused,
                "fallbacks": fallbacks, "merges": merges, "repeat": repeat,
                "plain_max_us": plain_max, "plain_max_over_median": plain_max / median,
                "median_index": median_index, "slowest_plain_index": slowest,
            });
            writeln!(out, "{v}")?;
        } else {
            writeln!(
                out,
                "{}: {n} random configurations{}, real-time solver: median {median:.1} us, p99 {p99:.1}, p99.9 {p999:.1}, max {max:.1} ({:.1}x median; without fallbacks, merges and refusals {plain_max:.1}, {:.1}x: #{slowest}; a median one: #{median_index}); ok {}, empty {}, degenerate {}, overflow {}, failed {}; {fallbacks} fallbacks, {merges} merges",
                case.name,
                if repeat > 1 {
                    format!(" (fastest of {repeat} each)")
                } else {
                    String::new()
                },
                max / median,
                plain_max / median,
                statuses[0],
                statuses[1],
                statuses[2],
                statuses[3],
                statuses[4]
            )?;
            if let Some(why) = &first_failure {
                writeln!(out, "  first refusal: {why}")?;
                const SHOWN: usize = 20;
                let list: Vec<String> = refused
                    .iter()
                    .take(SHOWN)
                    .map(|i| format!("#{i}"))
                    .collect();
                writeln!(
                    out,
                    "  refused (replay one with --only I): {}{}",
                    list.join(", "),
                    if refused.len() > SHOWN { ", ..." } else { "" }
                )?;
            }
        }
    }
    Ok(())
}

/// SplitMix64 in [0, 1), seeded: the same sequence on every run.
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `--walk N`: the real-time solver along a walk of small steps, warm and
/// cold on the same configurations.
fn walk(cases: &[ffp::Case], n: usize, scale: f64, hits_too: bool, json: bool) -> Result<()> {
    use ffp::solver::realtime::{Capacity, Output, Solver};
    use nalgebra::{Translation3, Unit, UnitQuaternion, Vector3};
    if !(1..=10_000_000).contains(&n) {
        anyhow::bail!("--walk: must be in 1..=10000000, got {n}");
    }
    if !(0.0..=100.0).contains(&scale) {
        anyhow::bail!("--step-scale: must be in [0, 100], got {scale}");
    }
    let (mm, rad) = (scale, 0.01 * scale);
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for case in cases {
        let model = &case.model;
        let mut unit = uniform(0x2112);
        let mut direction = move || {
            let v = Vector3::new(2.0 * unit() - 1.0, 2.0 * unit() - 1.0, 2.0 * unit() - 1.0);
            Unit::new_normalize(v + Vector3::new(1e-9, 0.0, 0.0))
        };
        let mut joints = uniform(0x4224);
        let mut configs = Vec::with_capacity(n);
        let mut c = case.config.clone();
        for _ in 0..n {
            configs.push(c.clone());
            let pose = c.world_from_base;
            c.world_from_base.translation =
                Translation3::from(pose.translation.vector + direction().into_inner() * 1e-3 * mm);
            c.world_from_base.rotation =
                UnitQuaternion::from_axis_angle(&direction(), rad) * pose.rotation;
            for (k, q) in c.q.iter_mut().enumerate() {
                let [lo, hi] = model.joints()[k].position_limits;
                *q = (*q + rad * (2.0 * joints() - 1.0)).clamp(lo, hi);
            }
        }
        let mut report = Vec::new();
        let mut warm_steps = Vec::new();
        for warm in [true, false] {
            let mut solver = Solver::new(model, Capacity::default());
            solver.set_warm_start(warm);
            let mut result = Output::new(solver.capacity());
            let mut times = Vec::with_capacity(n);
            let (mut hits, mut ok) = (0usize, 0usize);
            for c in &configs {
                let start = Instant::now();
                let status = if warm {
                    walk_warm(&mut solver, c, &mut result)
                } else {
                    walk_cold(&mut solver, c, &mut result)
                };
                times.push(start.elapsed().as_secs_f64() * 1e6);
                ok += usize::from(status == ffp::solver::realtime::Status::Ok);
                hits += usize::from(result.warm);
                if warm {
                    warm_steps.push(result.warm);
                }
            }
            times.sort_by(f64::total_cmp);
            let q = |f: f64| times[((times.len() - 1) as f64 * f).round() as usize];
            report.push((warm, q(0.5), q(0.99), q(1.0), hits, ok));
        }
        // The warm hits alone: each hit step again, warm after a cold
        // solve of the step before (the structure a cold solve keeps).
        let mut replayed = None;
        if hits_too {
            let mut solver = Solver::new(model, Capacity::default());
            let mut result = Output::new(solver.capacity());
            let (mut tried, mut hit) = (0usize, 0usize);
            for (i, pair) in configs.windows(2).enumerate() {
                if !warm_steps.get(i + 1).copied().unwrap_or(false) {
                    continue;
                }
                // Switching warm start on forgets the structure: the
                // first solve is cold and keeps its own.
                solver.set_warm_start(true);
                walk_cold(&mut solver, &pair[0], &mut result);
                walk_hit(&mut solver, &pair[1], &mut result);
                tried += 1;
                hit += usize::from(result.warm);
            }
            replayed = Some((tried, hit));
        }
        if let Some((tried, hit)) = replayed {
            if json {
                let v = serde_json::json!({
                    "case": case.name, "walk": n, "step_mm": mm, "step_rad": rad,
                    "mode": "hits", "replayed": tried, "warm": hit,
                });
                writeln!(out, "{v}")?;
            } else {
                writeln!(
                    out,
                    "{}: {tried} warm steps replayed after a cold solve of the step before, {hit} warm again",
                    case.name
                )?;
            }
        }
        for (warm, median, p99, max, hits, ok) in report {
            let mode = if warm { "warm" } else { "cold" };
            if json {
                let v = serde_json::json!({
                    "case": case.name, "walk": n, "step_mm": mm, "step_rad": rad,
                    "mode": mode, "median_us": median,
                    "p99_us": p99, "max_us": max, "warm_steps": hits, "ok": ok,
                });
                writeln!(out, "{v}")?;
            } else {
                writeln!(
                    out,
                    "{}: {n} steps of {mm} mm / {rad} rad, {mode}: median {median:.1} us, p99 {p99:.1}, max {max:.1}; {hits} warm, {ok} ok",
                    case.name
                )?;
            }
        }
    }
    Ok(())
}

// Three functions, never inlined, so that an instruction count (callgrind's
// --toggle-collect) can take a walk's warm solves, its cold solves or its
// replayed warm hits alone (the black boxes keep the linker from folding
// them into one).
#[inline(never)]
fn walk_warm(
    solver: &mut ffp::solver::realtime::Solver,
    c: &ffp::Config,
    out: &mut ffp::solver::realtime::Output,
) -> ffp::solver::realtime::Status {
    std::hint::black_box(1u8);
    solver.solve(c, out)
}

#[inline(never)]
fn walk_hit(
    solver: &mut ffp::solver::realtime::Solver,
    c: &ffp::Config,
    out: &mut ffp::solver::realtime::Output,
) -> ffp::solver::realtime::Status {
    std::hint::black_box(3u8);
    solver.solve(c, out)
}

#[inline(never)]
fn walk_cold(
    solver: &mut ffp::solver::realtime::Solver,
    c: &ffp::Config,
    out: &mut ffp::solver::realtime::Output,
) -> ffp::solver::realtime::Status {
    std::hint::black_box(2u8);
    solver.solve(c, out)
}

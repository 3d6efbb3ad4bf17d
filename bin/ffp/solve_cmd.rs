//! `ffp solve`: the FFP of each case, as text or JSON lines.

use std::io::Write;
use std::time::Instant;

use anyhow::Result;
use ffp::solver::{self, Method, Solution, SolveStatus, report};
use ffp::tolerance::Tolerances;
use ffp::{Case, Workspace};

use crate::args::{MethodArg, SolveArgs};
use crate::cases;

/// The library method behind a CLI method name.
pub fn method(m: MethodArg) -> Method {
    match m {
        MethodArg::Lifted | MethodArg::Both => Method::Lifted,
        MethodArg::LiftedDd => Method::LiftedDd,
        MethodArg::PerLeg => Method::PerLeg,
    }
}

/// The CLI name of a method.
pub fn method_name(m: MethodArg) -> &'static str {
    match m {
        MethodArg::Lifted => "lifted",
        MethodArg::LiftedDd => "lifted-dd",
        MethodArg::PerLeg => "per-leg",
        MethodArg::Both => "both",
    }
}

pub fn run(args: &SolveArgs) -> Result<()> {
    let cases = cases::load_all(&args.cases)?;
    if let Some(path) = &args.write_lift {
        let [case] = cases.as_slice() else {
            anyhow::bail!("--write-lift takes one case, got {}", cases.len());
        };
        let mut ws = Workspace::new(&case.model);
        ffp::statics::evaluate(&case.model, &mut ws, &case.config);
        let problem = ffp::solver::Problem::new(&case.model, &ws, &case.config);
        let text = ffp::polytope::cdd::write_ine(&problem.lifted_hrep());
        ffp::table::write_atomic(path, text.as_bytes())
            .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))?;
    }
    let tol = Tolerances::default();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for (i, case) in cases.iter().enumerate() {
        cases::warn(case);
        let mut ws = Workspace::new(&case.model);
        let t = Instant::now();
        let s = solver::solve(
            &case.model,
            &mut ws,
            &case.config,
            method(args.method),
            &tol,
        )
        .map_err(|e| anyhow::anyhow!("{}: solve failed: {e}", case.path.display()))?;
        let elapsed = t.elapsed();
        if args.method == MethodArg::Both {
            let other = solver::solve(&case.model, &mut ws, &case.config, Method::PerLeg, &tol)
                .map_err(|e| {
                    anyhow::anyhow!("{}: per-leg solve failed: {e}", case.path.display())
                })?;
            solver::agree(&s, &other).map_err(|why| {
                anyhow::anyhow!(
                    "{}: lifted and per-leg disagree: {why}",
                    case.path.display()
                )
            })?;
            if !args.json {
                eprintln!("{}: lifted and per-leg agree", case.path.display());
            }
        }
        // One problem for the checks, the picture and the limits below.
        let problem = solver::Problem::new(&case.model, &ws, &case.config);
        if args.verify {
            let v = solver::verify::against_lp(&problem, &s, 32);
            if !v.failures.is_empty() {
                anyhow::bail!(
                    "{}: verification failed:\n  {}",
                    case.path.display(),
                    v.failures.join("\n  ")
                );
            }
            eprintln!(
                "{}: verified: {} support values (worst relative error {:.1e}), {} membership tests",
                case.path.display(),
                v.supports,
                v.worst_support,
                v.memberships
            );
        }
        if let Some(plot) = &args.plot {
            let path = if cases.len() > 1 {
                let stem = plot.file_stem().and_then(|x| x.to_str()).unwrap_or("ffp");
                let ext = plot.extension().and_then(|x| x.to_str()).unwrap_or("svg");
                plot.with_file_name(format!("{stem}_{}.{ext}", case.name))
            } else {
                plot.clone()
            };
            ffp::plot::write(&path, &ffp::plot::svg(&case.name, &s, &problem))
                .map_err(|e| anyhow::anyhow!("--plot: {e}"))?;
        }
        let limits = args.limits.then(|| facet_limits(&problem, &s, &tol));
        let weakest = weakest_cause(&problem, &case.model, &s, &tol, limits.as_deref());
        if args.json {
            let mut v = report::ffp_json(&s);
            if let Some(why) = &weakest {
                v["min_force_cause"] = serde_json::json!(why);
            }
            if let Some(limits) = &limits {
                v["limits"] = limits
                    .iter()
                    .map(|l| match l {
                        Ok(l) => serde_json::json!({
                            "support": l.support,
                            "rows": report::rows_json(&l.rows, &case.model),
                            "effects": report::effects_json(&l.effects, &case.model),
                            "cause": l.effect_words(&case.model),
                        }),
                        Err(e) => serde_json::json!({"error": e}),
                    })
                    .collect();
            }
            if let Some(why) = &s.reason {
                v["reason"] = serde_json::json!(why);
            }
            if let Some(c) = &s.certificate {
                v["certificate"] = report::certificate_json(c, &case.model);
            }
            for u in &args.ray {
                let key = format!("{},{},{}", u[0], u[1], u[2]);
                let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
                let un = [u[0] / n, u[1] / n, u[2] / n];
                v["ray_max"][key] = serde_json::json!(report::ray_max(&s.polytope, &un, s.slack()));
            }
            writeln!(out, "{}", serde_json::to_string(&v)?)?;
        } else {
            if i > 0 {
                writeln!(out)?;
            }
            write_text(
                &mut out,
                case,
                &s,
                args,
                elapsed.as_secs_f64() * 1e3,
                weakest.as_deref(),
            )?;
            if let Some(limits) = &limits {
                writeln!(
                    out,
                    "limits    what caps each facet (the support LP's binding constraints)"
                )?;
                for (k, l) in limits.iter().enumerate() {
                    match l {
                        Ok(l) => writeln!(
                            out,
                            "  {:>3}  {} -> {}",
                            k + 1,
                            l.describe(&case.model),
                            l.effect_words(&case.model)
                        )?,
                        Err(e) => writeln!(out, "  {:>3}  unknown: {e}", k + 1)?,
                    }
                }
            }
        }
    }
    Ok(())
}

/// [`ffp::solver::limits::limits_along`] along unit `a`, checked against
/// the facet offset `b` it should reproduce (1e-6 of `max(1 N, |b|)`:
/// merged facets' normals are averages).
fn checked_limits(
    problem: &solver::Problem,
    a: [f64; 3],
    b: f64,
    tol: &Tolerances,
) -> std::result::Result<ffp::solver::limits::Limits, String> {
    let l = ffp::solver::limits::limits_along(problem, &a, tol).map_err(|e| e.to_string())?;
    if (l.support - b).abs() > 1e-6 * b.abs().max(1.0) {
        return Err(format!(
            "the support LP gives {} N, the facet {b} N",
            l.support
        ));
    }
    Ok(l)
}

/// [`checked_limits`] for every facet of `s`.
fn facet_limits(
    problem: &solver::Problem,
    s: &Solution,
    tol: &Tolerances,
) -> Vec<std::result::Result<ffp::solver::limits::Limits, String>> {
    s.polytope
        .h
        .rows()
        .map(|(a, b)| checked_limits(problem, [a[0], a[1], a[2]], b, tol))
        .collect()
}

/// What the smallest-offset facet's limits do to the robot (see
/// [`ffp::solver::limits::Limits::effect_words`]), or why that is unknown;
/// `None` for an empty FFP. Taken from `limits` (per facet) when given.
fn weakest_cause(
    problem: &solver::Problem,
    model: &ffp::robot::Model,
    s: &Solution,
    tol: &Tolerances,
    limits: Option<&[std::result::Result<ffp::solver::limits::Limits, String>]>,
) -> Option<String> {
    // The facet report::min_offset reports: the first of the least offsets.
    let (k, (a, b)) = s
        .polytope
        .h
        .rows()
        .enumerate()
        .min_by(|x, y| x.1.1.total_cmp(&y.1.1))?;
    let l = match limits.and_then(|ls| ls.get(k)) {
        Some(l) => l.clone(),
        None => checked_limits(problem, [a[0], a[1], a[2]], b, tol),
    };
    Some(match l {
        Ok(l) => l.effect_words(model),
        Err(e) => format!("unknown: {e}"),
    })
}

fn write_text(
    out: &mut impl Write,
    case: &Case,
    s: &Solution,
    args: &SolveArgs,
    ms: f64,
    weakest: Option<&str>,
) -> Result<()> {
    writeln!(out, "case      {} ({})", case.name, case.path.display())?;
    let note = match &s.fallback {
        None => format!("{} method, {ms:.2} ms", method_name(args.method)),
        Some(why) => {
            format!("lifted-dd method after the projection's checks failed ({why}), {ms:.2} ms")
        }
    };
    write_solution(out, s, &args.ray, &note, Some(&case.model), weakest)
}

/// A solution as text: status (with `note`), robot (when known), the flat
/// plane, zero, smallest infeasible force, largest forces along the axes and
/// `rays`, facets and vertices; for an empty one why, with the constraints
/// of its certificate named by `model`'s legs and joints; `weakest`, when
/// given, after the smallest force (what its facet's limits do). Shared by
/// `ffp solve` and `ffp dump --cell`.
pub fn write_solution(
    out: &mut impl Write,
    s: &Solution,
    rays_in: &[[f64; 3]],
    note: &str,
    model: Option<&ffp::robot::Model>,
    weakest: Option<&str>,
) -> Result<()> {
    let p = &s.polytope;
    let status = match s.status {
        SolveStatus::Ok => "ok",
        SolveStatus::Empty => "empty",
        SolveStatus::Degenerate => "degenerate",
    };
    writeln!(
        out,
        "status    {status}: dimension {}, {} facets, {} vertices ({note})",
        p.aff_dim,
        p.n_facets(),
        p.n_vertices(),
    )?;
    if s.mass.is_finite() {
        writeln!(
            out,
            "robot     mass {:.4} kg, CoM ({:.5}, {:.5}, {:.5}) m",
            s.mass, s.com.x, s.com.y, s.com.z
        )?;
    }
    if s.status == SolveStatus::Empty {
        match s.certificate.as_ref().zip(model) {
            Some((c, model)) => {
                writeln!(out, "why       {}", solver::NO_BALANCE)?;
                writeln!(
                    out,
                    "conflict  these cannot hold together ({}):",
                    c.violation_words()
                )?;
                for part in c.describe_by_leg(model) {
                    writeln!(out, "    {part}")?;
                }
            }
            None => writeln!(out, "why       {}", s.reason.as_deref().unwrap_or("empty"))?,
        }
        return Ok(());
    }
    for (a, b) in p.h.eq_rows() {
        writeln!(
            out,
            "plane     the polytope is flat: ({:.5}, {:.5}, {:.5}) . f = {:.4} N",
            a[0] + 0.0,
            a[1] + 0.0,
            a[2] + 0.0,
            b
        )?;
    }
    let slack = s.slack();
    if report::zero_inside(p, slack) {
        writeln!(out, "zero      inside: f = 0 is feasible")?;
    } else {
        writeln!(out, "zero      outside: f = 0 is not feasible")?;
    }
    if let Some((v, d)) = report::min_offset(p) {
        let what = if report::zero_inside(p, slack) {
            "smallest infeasible force"
        } else {
            "smallest facet offset"
        };
        writeln!(
            out,
            "{what}: {v:.4} N along ({:.3}, {:.3}, {:.3})",
            d.x + 0.0,
            d.y + 0.0,
            d.z + 0.0
        )?;
        if let Some(why) = weakest {
            writeln!(out, "because   {why}")?;
        }
    }
    let mut rays: Vec<(String, [f64; 3])> = report::AXIS_RAYS
        .iter()
        .map(|(k, u)| (k.to_string(), *u))
        .collect();
    for u in rays_in {
        let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        rays.push((
            format!("({},{},{})", u[0], u[1], u[2]),
            [u[0] / n, u[1] / n, u[2] / n],
        ));
    }
    write!(out, "max force")?;
    for (k, u) in &rays {
        match report::ray_max(p, u, slack) {
            Some(t) => write!(out, "  {k} {t:.3} N")?,
            None => write!(out, "  {k} none")?,
        }
    }
    writeln!(out)?;
    writeln!(out, "facets    a . f <= b (unit outward normal a, b in N)")?;
    for (k, (a, b)) in p.h.rows().enumerate() {
        writeln!(
            out,
            "  {:>3}  ({:>9.6}, {:>9.6}, {:>9.6})  {:>10.4}",
            k + 1,
            a[0] + 0.0,
            a[1] + 0.0,
            a[2] + 0.0,
            b
        )?;
    }
    writeln!(out, "vertices  f (N)")?;
    for (k, x) in p.v.points().enumerate() {
        writeln!(
            out,
            "  {:>3}  ({:>10.4}, {:>10.4}, {:>10.4})",
            k + 1,
            x[0] + 0.0,
            x[1] + 0.0,
            x[2] + 0.0
        )?;
    }
    Ok(())
}

//! `ffp teleop`: the scaffold-experiment replay, without and with the bound.

use anyhow::{Context, Result, anyhow, bail};
use ffp::teleop::{self, Scenario};
use ffp::tolerance::Tolerances;
use ffp_lookup::bound::Settings;
use serde_json::json;

use crate::args::TeleopArgs;
use crate::cases;

pub fn run(args: &TeleopArgs) -> Result<()> {
    let case = cases::load_all(std::slice::from_ref(&args.case))?
        .into_iter()
        .next()
        .context("no case")?;
    cases::warn(&case);
    // Upper bounds keep the replay's sample count and arithmetic finite
    // (a 1e30 s run would allocate without end); each is far past a real
    // device and documented in the option's help.
    for (name, v, max) in [
        ("--stiffness", args.stiffness, 1e6),
        ("--scaling", args.scaling, 1e3),
        ("--hand-speed", args.hand_speed, 10.0),
        ("--duration", args.duration, 600.0),
    ] {
        if !(v.is_finite() && v > 0.0 && v <= max) {
            bail!("{name}: must be a number in (0, {max}], got {v}");
        }
    }
    if !(args.wall_distance.is_finite() && (0.0..=10.0).contains(&args.wall_distance)) {
        bail!(
            "--wall-distance: must be in [0, 10] m, got {}",
            args.wall_distance
        );
    }
    if !(args.shrink > 0.0 && args.shrink <= 1.0) {
        bail!("--shrink: must be in (0, 1], got {}", args.shrink);
    }
    let sc = Scenario {
        push: args.push,
        wall_distance: args.wall_distance,
        hand_speed: args.hand_speed,
        duration: args.duration,
        online: args.online,
        ..Scenario::default()
    };
    let settings = Settings {
        stiffness: [args.stiffness; 3],
        scaling: args.scaling,
        shrink: args.shrink,
        ..Settings::default()
    };
    let r = teleop::replay(
        &case.model,
        &case.config,
        &sc,
        &settings,
        &Tolerances::default(),
    )
    .map_err(|e| anyhow!("{}: {e}", case.path.display()))?;
    if let Some(path) = &args.csv {
        ffp::table::write_atomic(path, teleop::csv(&r).as_bytes())
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    if let Some(path) = &args.plot {
        let title = format!(
            "{}: pushing against a wall, 400 Hz control, 100 Hz device",
            case.name
        );
        ffp::plot::write(path, &teleop::svg(&r, &args.push, &title))
            .map_err(|e| anyhow!("--plot: {e}"))?;
    }
    let max_dev = r
        .bounded
        .samples
        .iter()
        .map(|s| (s.device_force.iter().map(|x| x * x).sum::<f64>()).sqrt())
        .fold(0.0f64, f64::max);
    // The real-time solves' times (both runs), when --online.
    let mut times: Vec<f64> = r
        .free
        .online_us
        .iter()
        .chain(&r.bounded.online_us)
        .copied()
        .collect();
    times.sort_by(f64::total_cmp);
    let online = (!times.is_empty()).then(|| {
        let q = |f: f64| times[((times.len() - 1) as f64 * f).round() as usize];
        (times.len(), q(0.5), q(0.99), q(1.0))
    });
    let facet =
        |k: usize| -> Vec<f64> { r.ffp.polytope.h.normal(k).iter().map(|x| x + 0.0).collect() };
    if args.json {
        let exit = r.free.exit.map(|(t, k)| {
            json!({"t_s": t, "facet": k, "normal": facet(k), "offset_n": r.ffp.polytope.h.offset(k)})
        });
        let v = json!({
            "case": case.name,
            "limit_along_push_n": r.limit_along_push,
            "shrink": r.shrink,
            "free": {"exit": exit, "cause": r.cause, "worst_ratio": r.free.worst_ratio},
            "bounded": {"exit": r.bounded.exit.map(|(t, k)| json!({"t_s": t, "facet": k})),
                        "worst_ratio": r.bounded.worst_ratio, "max_device_force_n": max_dev},
            "online": online.map(|(n, med, p99, max)| json!({"solves": n, "median_us": med, "p99_us": p99, "max_us": max})),
        });
        println!("{v}");
        return Ok(());
    }
    println!(
        "case      {} ({}), pushing along ({}, {}, {}); the FFP allows {:.2} N that way",
        case.name,
        case.path.display(),
        args.push[0],
        args.push[1],
        args.push[2],
        r.limit_along_push
    );
    match r.free.exit {
        Some((t, k)) => {
            let n = facet(k);
            println!(
                "free      the contact force leaves the FFP at t = {t:.3} s across facet {} ({:.3}, {:.3}, {:.3}) . f <= {:.2} N: {}",
                k + 1,
                n[0],
                n[1],
                n[2],
                r.ffp.polytope.h.offset(k),
                r.cause.as_deref().unwrap_or("cause unknown")
            );
        }
        None => {
            println!("free      the contact force stayed inside the FFP (push harder or longer)")
        }
    }
    println!(
        "bounded   worst a . f / b = {:.4} (shrink {}): {}; the device pushed back up to {:.1} N",
        r.bounded.worst_ratio,
        r.shrink,
        if r.bounded.worst_ratio <= r.shrink + 1e-6 {
            "inside shrink * FFP throughout"
        } else {
            "LEFT shrink * FFP"
        },
        max_dev
    );
    if let Some((n, med, p99, max)) = online {
        println!(
            "online    {n} real-time solves (one per device cycle, both runs): median {med:.1} us, p99 {p99:.1} us, max {max:.1} us"
        );
    }
    Ok(())
}

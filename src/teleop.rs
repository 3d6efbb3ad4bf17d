//! A replay of the paper's scaffold experiment (Sec. IV-E): a scripted
//! operator pushes the foot against a wall and keeps pushing, once without
//! the haptic bound and once with it.
//!
//! The loop: the device runs at 100 Hz (the operator's hand, a spring and
//! damper on the device handle, moves at constant speed towards and
//! through the wall; the device renders the bound's force); the controller
//! runs at 400 Hz and holds the device's last command. The foot controller
//! is the ideal impedance: the foot goes where it is commanded until it
//! meets the wall (rigid, with sticking friction), and the contact force
//! is K times the blocked position error, rendered back to
//! the operator in both runs (gripper pressed). The FFP is solved
//! once for the configuration (the foot barely moves). Without the bound the
//! contact force leaves the FFP, and a re-solve with each stance foot's
//! friction (then the torque limits) relaxed tells which limit it crossed;
//! with the bound it stays within `s * FFP` while the device pushes back.

use std::fmt::Write as _;

use ffp_lookup::bound::{Bound, ForcePolytope, Input, MAX_FEET, Output, Settings, Source, Status};

use crate::config::Config;
use crate::kinematics::Workspace;
use crate::polytope::linalg;
use crate::robot::Model;
use crate::solver::realtime::Status as RtStatus;
use crate::solver::{self, Method, Solution};
use crate::tolerance::Tolerances;

/// The scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// Push direction and wall normal (world, unit).
    pub push: [f64; 3],
    /// Distance from the foot to the wall along the push (m); 0: touching,
    /// as in the paper, so the contact force is the commanded `K e`.
    pub wall_distance: f64,
    /// Speed of the operator's hand along the push (m/s, device).
    pub hand_speed: f64,
    /// When the hand starts moving (s).
    pub start: f64,
    /// Length of the run (s).
    pub duration: f64,
    /// Hand spring and damper on the handle (N/m, N s/m).
    pub hand_stiffness: f64,
    /// See `hand_stiffness`.
    pub hand_damping: f64,
    /// Moving mass of the device handle (kg).
    pub device_mass: f64,
    /// Control rate (Hz; the paper's 400).
    pub control_hz: f64,
    /// Device rate (Hz; the paper's 100).
    pub device_hz: f64,
    /// Feed the bound from a real-time solve of the configuration every
    /// device cycle ([`crate::solver::Solver`]) instead of the polytope
    /// solved once before the run: the outputs are the same, and the run
    /// times every solve.
    pub online: bool,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            push: [1.0, 0.0, 0.0],
            wall_distance: 0.0,
            hand_speed: 0.02,
            start: 0.5,
            duration: 8.0,
            hand_stiffness: 300.0,
            hand_damping: 40.0,
            device_mass: 0.5,
            control_hz: 400.0,
            device_hz: 100.0,
            online: false,
        }
    }
}

/// One sample (at the control rate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Joystick position (m, device).
    pub joystick: [f64; 3],
    /// Commanded foot offset (m, world).
    pub command: [f64; 3],
    /// Contact force the foot applies to the wall (N, world).
    pub force: [f64; 3],
    /// FFP margin of that force (N; negative outside the FFP).
    pub margin: f64,
    /// Device force rendered (N, device).
    pub device_force: [f64; 3],
}

/// A run with or without the bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Whether the haptic bound was on.
    pub bounded: bool,
    /// The samples.
    pub samples: Vec<Sample>,
    /// First time the contact force left the FFP, with the facet it crossed
    /// (index into the FFP's facets).
    pub exit: Option<(f64, usize)>,
    /// Largest ratio `a . f / b` over facets and samples (<= s with the bound).
    pub worst_ratio: f64,
    /// With [`Scenario::online`], each device cycle's solve time (us);
    /// empty otherwise.
    pub online_us: Vec<f64>,
}

/// The replay's result.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The configuration's FFP.
    pub ffp: Solution,
    /// Largest feasible force along the push (N).
    pub limit_along_push: f64,
    /// Without the bound.
    pub free: Run,
    /// With the bound.
    pub bounded: Run,
    /// Why the free run's force is infeasible, e.g. "the RH foot would slip".
    pub cause: Option<String>,
    /// The shrink factor used.
    pub shrink: f64,
}

fn dot3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The margin `min_k (b_k - a_k . f)` of `f` in `p` (N; negative outside),
/// the facet that sets it, and the largest ratio `a_k . f / b_k` over the
/// facets with `b_k > 0`.
pub fn margin_of(p: &crate::polytope::Polytope, f: &[f64; 3]) -> (f64, usize, f64) {
    let mut m = f64::INFINITY;
    let mut k_min = 0;
    let mut ratio = f64::NEG_INFINITY;
    for (k, (a, b)) in p.h.rows().enumerate() {
        let af = linalg::dot(a, f);
        if b - af < m {
            m = b - af;
            k_min = k;
        }
        if b > 1e-9 {
            ratio = ratio.max(af / b);
        }
    }
    (m, k_min, ratio)
}

/// The scripted operator on the device (the paper's Sigma.7, 100 Hz): the
/// hand, a spring and damper on the handle, moves at constant speed along
/// the device axis that moves the foot along the push, from
/// [`Scenario::start`]; the handle's mass feels the device's force.
#[derive(Debug, Clone, PartialEq)]
pub struct Operator {
    sc: Scenario,
    /// The device axis along the push: `R^T push` (unit).
    dir: [f64; 3],
    /// Handle position (m, device frame).
    pub position: [f64; 3],
    /// Handle velocity (m/s, device frame).
    pub velocity: [f64; 3],
}

impl Operator {
    /// The operator of `sc` on a device mounted as `settings` says, the
    /// handle at rest in its centre.
    pub fn new(sc: &Scenario, settings: &Settings) -> Operator {
        let (r, push) = (settings.device_to_world, sc.push);
        let mut dir = [0.0; 3];
        for (k, d) in dir.iter_mut().enumerate() {
            *d = r[0][k] * push[0] + r[1][k] * push[1] + r[2][k] * push[2];
        }
        let n = dot3(&dir, &dir).sqrt();
        if n > 0.0 {
            dir = dir.map(|x| x / n);
        }
        Operator {
            sc: *sc,
            dir,
            position: [0.0; 3],
            velocity: [0.0; 3],
        }
    }

    /// One device cycle from time `t` over `period` (s) with the device
    /// rendering `device_force` (N, device frame): semi-implicit Euler in
    /// ten substeps.
    pub fn advance(&mut self, t: f64, period: f64, device_force: &[f64; 3]) {
        let sc = &self.sc;
        let hand = sc.hand_speed * (t - sc.start).max(0.0);
        let target = self.dir.map(|d| hand * d);
        let sub = 10;
        let h = period / sub as f64;
        let (p, v) = (&mut self.position, &mut self.velocity);
        for _ in 0..sub {
            for k in 0..3 {
                let f_hand = sc.hand_stiffness * (target[k] - p[k]) - sc.hand_damping * v[k];
                v[k] += h * (f_hand + device_force[k]) / sc.device_mass;
                p[k] += h * v[k];
            }
        }
    }
}

/// Run one arm of the experiment.
fn simulate(
    sc: &Scenario,
    settings: &Settings,
    poly: &ForcePolytope,
    ffp: &crate::polytope::Polytope,
    bounded: bool,
    mut online: Option<Online<'_>>,
) -> Run {
    let mut bound = Bound::new(*settings);
    let mut out = Output::default();
    let push = sc.push;
    let mut hand = Operator::new(sc, settings);
    let (dt, per_device) = (
        1.0 / sc.control_hz,
        (sc.control_hz / sc.device_hz).round().max(1.0) as usize,
    );
    let steps = (sc.duration * sc.control_hz).round() as usize;
    let mut command = [0.0f64; 3];
    let mut device_force = [0.0f64; 3];
    let mut foot_error = [0.0f64; 3];
    let mut run = Run {
        bounded,
        samples: Vec::with_capacity(steps),
        exit: None,
        worst_ratio: f64::NEG_INFINITY,
        online_us: Vec::new(),
    };
    // The polytope the bound sees: the one solved before the run, or the
    // last good real-time solve.
    let mut live = poly.clone();
    for i in 0..steps {
        let t = i as f64 * dt;
        if i % per_device == 0 {
            if let Some(o) = online.as_mut() {
                let start = std::time::Instant::now();
                let status = o.solver.solve(o.config, o.out);
                let good = matches!(status, RtStatus::Ok | RtStatus::Degenerate);
                if good && let Ok(p) = force_polytope(&o.out.polytope) {
                    live = p;
                }
                run.online_us.push(start.elapsed().as_secs_f64() * 1e6);
            }
            hand.advance(t, dt * per_device as f64, &device_force);
            let (p, v) = (hand.position, hand.velocity);
            // Both runs render the contact force (gripper pressed); only
            // the bounded one has the FFP's walls and pull-back.
            let empty = ForcePolytope::default();
            let inp = Input {
                position: p,
                velocity: v,
                gripper: true,
                source: Source::Polytope(if bounded { &live } else { &empty }),
                foot_error,
                // No stance feet: the CoM bound stays off (see `replay`).
                com: [0.0; 2],
                com_map: [[0.0; 3]; 2],
                feet: [[0.0; 2]; MAX_FEET],
                n_feet: 0,
            };
            let st = bound.update(&inp, &mut out);
            let ok = st == Status::Ok;
            command = if ok { out.foot_offset } else { [0.0; 3] };
            device_force = if ok { out.device_force } else { [0.0; 3] };
        }
        // The foot: free until it reaches the wall, then held at the wall
        // point in front of where it started (a rigid wall with sticking
        // friction) while the command presses into it; the contact force is
        // K times the blocked error.
        let k = settings.stiffness;
        let along = dot3(&command, &push);
        let foot = if along > sc.wall_distance {
            let w = sc.wall_distance;
            [w * push[0], w * push[1], w * push[2]]
        } else {
            command
        };
        foot_error = [
            command[0] - foot[0],
            command[1] - foot[1],
            command[2] - foot[2],
        ];
        let force = [
            k[0] * foot_error[0],
            k[1] * foot_error[1],
            k[2] * foot_error[2],
        ];
        let (margin, facet, ratio) = margin_of(ffp, &force);
        run.worst_ratio = run.worst_ratio.max(ratio);
        if margin < 0.0 && run.exit.is_none() {
            run.exit = Some((t, facet));
        }
        run.samples.push(Sample {
            t,
            joystick: hand.position,
            command,
            force,
            margin,
            device_force,
        });
    }
    run
}

/// The real-time solver a run feeds the bound from ([`Scenario::online`]).
struct Online<'a> {
    solver: &'a mut crate::solver::Solver,
    out: &'a mut crate::solver::Output,
    config: &'a Config,
}

fn online<'a>(
    rt: &'a mut Option<(crate::solver::Solver, crate::solver::Output)>,
    config: &'a Config,
) -> Option<Online<'a>> {
    rt.as_mut().map(|(solver, out)| Online {
        solver,
        out,
        config,
    })
}

/// What a force crossing facet `a . f <= b` does to the robot ("the RH
/// foot would slip", "LF_KFE would reach its upper torque limit"): the
/// effects of the support LP's binding limits along `a`
/// ([`solver::limits::limits_of`], one LP checked by duality). `None`
/// when `a` is no direction or the LP refuses (an empty FFP, numerical
/// trouble).
pub fn cause(model: &Model, cfg: &Config, a: &[f64], tol: &Tolerances) -> Option<String> {
    let [x, y, z] = *a else { return None };
    let n = (x * x + y * y + z * z).sqrt();
    if !(n > 0.0 && n.is_finite()) {
        return None;
    }
    let limits = solver::limits::limits_of(model, cfg, &[x / n, y / n, z / n], tol).ok()?;
    Some(limits.effect_words(model))
}

/// The haptic bound's fixed-capacity copy of an FFP: its facets, and each
/// equality (a flat FFP) as two opposite rows.
pub fn force_polytope(p: &crate::polytope::Polytope) -> Result<ForcePolytope, String> {
    let mut poly = ForcePolytope::default();
    let full = |e| format!("the FFP does not fit the bound: {e:?}");
    for (a, b) in p.h.rows() {
        poly.push([a[0], a[1], a[2]], b).map_err(full)?;
    }
    for (a, b) in p.h.eq_rows() {
        poly.push([a[0], a[1], a[2]], b).map_err(full)?;
        poly.push([-a[0], -a[1], -a[2]], -b).map_err(full)?;
    }
    Ok(poly)
}

/// Replay the experiment for one configuration.
pub fn replay(
    model: &Model,
    cfg: &Config,
    sc: &Scenario,
    settings: &Settings,
    tol: &Tolerances,
) -> Result<Replay, String> {
    let n = (dot3(&sc.push, &sc.push)).sqrt();
    if !(n > 0.0 && n.is_finite()) {
        return Err("the push direction must be a non-zero vector".into());
    }
    let mut sc = *sc;
    sc.push = [sc.push[0] / n, sc.push[1] / n, sc.push[2] / n];
    let mut ws = Workspace::new(model);
    let ffp = solver::solve(model, &mut ws, cfg, Method::Lifted, tol)
        .map_err(|e| format!("solve failed: {e}"))?;
    if ffp.polytope.is_empty() {
        return Err("the FFP of this configuration is empty: nothing to push with".into());
    }
    let poly = force_polytope(&ffp.polytope)?;
    let limit = crate::solver::report::ray_max(&ffp.polytope, &sc.push, ffp.slack()).unwrap_or(0.0);
    // The experiment is about the force bound: no stance feet are passed,
    // so the CoM bound (whose default model is a rough one) stays off.
    let mut rt = sc.online.then(|| {
        let mut solver =
            crate::solver::Solver::with_tolerances(model, crate::solver::Capacity::default(), *tol);
        // Cold solves, so that a run is the solved-once polytope's to the
        // bit: the scripted wall makes the run jump on a 1e-17 change of
        // the command, and a warm start's polytope is the same only to
        // rounding.
        solver.set_warm_start(false);
        let out = crate::solver::Output::new(solver.capacity());
        (solver, out)
    });
    let free = simulate(
        &sc,
        settings,
        &poly,
        &ffp.polytope,
        false,
        online(&mut rt, cfg),
    );
    let bounded = simulate(
        &sc,
        settings,
        &poly,
        &ffp.polytope,
        true,
        online(&mut rt, cfg),
    );
    let cause = free
        .exit
        .and_then(|(_, k)| cause(model, cfg, ffp.polytope.h.normal(k), tol));
    Ok(Replay {
        ffp,
        limit_along_push: limit,
        free,
        bounded,
        cause,
        shrink: settings.shrink,
    })
}

/// The CSV of both runs: one row per control sample.
pub fn csv(r: &Replay) -> String {
    let mut s = String::from(
        "run,t_s,joy_x_m,joy_y_m,joy_z_m,cmd_x_m,cmd_y_m,cmd_z_m,force_x_n,force_y_n,force_z_n,ffp_margin_n,device_x_n,device_y_n,device_z_n\n",
    );
    for run in [&r.free, &r.bounded] {
        let name = if run.bounded { "bounded" } else { "free" };
        for x in &run.samples {
            let _ = writeln!(
                s,
                "{name},{:.4},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
                x.t,
                x.joystick[0],
                x.joystick[1],
                x.joystick[2],
                x.command[0],
                x.command[1],
                x.command[2],
                x.force[0],
                x.force[1],
                x.force[2],
                x.margin,
                x.device_force[0],
                x.device_force[1],
                x.device_force[2]
            );
        }
    }
    s
}

/// The picture: per run, the contact force along the push against time
/// with the FFP's limit along the push and `s` times it (as the paper's
/// Fig. 9 and 10), and the device force magnitude.
pub fn svg(r: &Replay, push: &[f64; 3], title: &str) -> String {
    let n = dot3(push, push).sqrt().max(1e-12);
    let u = [push[0] / n, push[1] / n, push[2] / n];
    let (w, h) = (520.0, 300.0);
    let (left, top, gap) = (70.0, 64.0, 90.0);
    let width = 2.0 * w + gap + left + 30.0;
    let height = top + h + 70.0;
    let mut o = String::new();
    o.push_str(&crate::plot::svg_start(width, height));
    let _ = writeln!(
        o,
        r##"<text x="{left}" y="24" font-size="16" font-weight="bold">{title}</text>"##
    );
    let _ = writeln!(
        o,
        r##"<text x="{left}" y="44" font-size="12" fill="#444">contact force along the push ({:.2}, {:.2}, {:.2}); red: FFP limit {:.1} N; dashed: {:.0}% of it; grey: device force</text>"##,
        u[0] + 0.0,
        u[1] + 0.0,
        u[2] + 0.0,
        r.limit_along_push,
        100.0 * r.shrink
    );
    let fmax = r
        .free
        .samples
        .iter()
        .chain(&r.bounded.samples)
        .map(|s| dot3(&s.force, &u))
        .fold(r.limit_along_push, f64::max)
        * 1.1;
    let tmax = r.free.samples.last().map(|s| s.t).unwrap_or(1.0).max(1e-9);
    for (i, run) in [&r.free, &r.bounded].iter().enumerate() {
        let x0 = left + i as f64 * (w + gap);
        let px = |t: f64| x0 + t / tmax * w;
        let py = |f: f64| top + h - f / fmax * h;
        let name = if run.bounded {
            "with the haptic bound"
        } else {
            "without the bound"
        };
        let _ = writeln!(
            o,
            r##"<text x="{:.1}" y="{:.1}" font-size="14" font-weight="bold" text-anchor="middle">{name}</text>"##,
            x0 + w / 2.0,
            top - 6.0
        );
        let _ = writeln!(
            o,
            r##"<rect x="{x0:.1}" y="{top}" width="{w}" height="{h}" fill="none" stroke="#333"/>"##
        );
        // Ticks.
        let step_f = crate::plot::tick_step(fmax);
        let mut f = 0.0;
        while f <= fmax + 1e-9 {
            crate::plot::y_gridline(&mut o, x0, w, py(f), &format!("{f:.0}"));
            f += step_f;
        }
        crate::plot::time_axis(&mut o, x0, w, top + h, tmax);
        let _ = writeln!(
            o,
            r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle" transform="rotate(-90 {:.1} {:.1})">force (N)</text>"##,
            x0 - 44.0,
            top + h / 2.0,
            x0 - 44.0,
            top + h / 2.0
        );
        // Limits.
        for (lim, dash) in [
            (r.limit_along_push, ""),
            (
                r.shrink * r.limit_along_push,
                r##" stroke-dasharray="6 4""##,
            ),
        ] {
            let y = py(lim);
            let _ = writeln!(
                o,
                r##"<line x1="{x0:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#c62828" stroke-width="1.5"{dash}/>"##,
                x0 + w
            );
        }
        // Device force magnitude and contact force.
        let path = |vals: &mut dyn Iterator<Item = (f64, f64)>| {
            let mut d = String::new();
            for (k, (t, f)) in vals.enumerate() {
                let _ = write!(
                    d,
                    "{}{:.1},{:.1} ",
                    if k == 0 { "M" } else { "L" },
                    px(t),
                    py(f.clamp(0.0, fmax))
                );
            }
            d
        };
        let dev = path(
            &mut run
                .samples
                .iter()
                .map(|s| (s.t, dot3(&s.device_force, &s.device_force).sqrt())),
        );
        let _ = writeln!(
            o,
            r##"<path d="{dev}" fill="none" stroke="#9e9e9e" stroke-width="1.5"/>"##
        );
        let force = path(&mut run.samples.iter().map(|s| (s.t, dot3(&s.force, &u))));
        let _ = writeln!(
            o,
            r##"<path d="{force}" fill="none" stroke="#1565c0" stroke-width="2"/>"##
        );
        if let Some((t, _)) = run.exit {
            let x = px(t);
            // Labels on the side of the line with room.
            let (tx, anchor) = if x > x0 + w / 2.0 {
                (x - 4.0, "end")
            } else {
                (x + 4.0, "start")
            };
            let _ = writeln!(
                o,
                r##"<line x1="{x:.1}" y1="{top}" x2="{x:.1}" y2="{:.1}" stroke="#c62828" stroke-dasharray="2 3"/><text x="{tx:.1}" y="{:.1}" font-size="12" fill="#c62828" text-anchor="{anchor}">leaves the FFP at {t:.2} s</text>"##,
                top + h,
                top + 16.0
            );
            if let Some(c) = &r.cause {
                let _ = writeln!(
                    o,
                    r##"<text x="{tx:.1}" y="{:.1}" font-size="12" fill="#c62828" text-anchor="{anchor}">{c}</text>"##,
                    top + 32.0
                );
            }
        }
    }
    o.push_str("</svg>\n");
    o
}

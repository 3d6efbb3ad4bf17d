//! The boundary experiment's summary picture: one panel per scale, each
//! push a dot at its direction (azimuth across, elevation up) coloured by
//! what MuJoCo's robot did.

use std::fmt::Write as _;

use crate::boundary::Outcome;

/// One push to draw.
#[derive(Debug, Clone, Copy)]
pub struct Dot {
    /// Direction (unit, world).
    pub u: [f64; 3],
    /// Scale of the FFP's extent along it.
    pub scale: f64,
    /// What happened.
    pub outcome: Outcome,
}

fn colour(o: Outcome) -> &'static str {
    match o {
        Outcome::Held => "#2e7d32",
        Outcome::Slipped => "#ef6c00",
        Outcome::Lifted => "#1565c0",
        Outcome::Tipped => "#c62828",
        Outcome::Saturated => "#6a1b9a",
    }
}

/// The SVG of `dots` for the scales in `scales`, titled `title`.
pub fn svg(title: &str, scales: &[f64], dots: &[Dot]) -> String {
    let (w, h, m, top) = (360.0, 200.0, 50.0, 50.0);
    let width = scales.len() as f64 * (w + m) + m;
    let height = top + h + 80.0;
    let mut s = String::new();
    s.push_str(&ffp::plot::svg_start(width, height));
    let _ = writeln!(s, r##"<text x="{m}" y="22" font-size="14">{title}</text>"##);
    for (k, &scale) in scales.iter().enumerate() {
        let x0 = m + k as f64 * (w + m);
        let held = dots
            .iter()
            .filter(|d| d.scale == scale && d.outcome == Outcome::Held)
            .count();
        let all = dots.iter().filter(|d| d.scale == scale).count();
        let _ = writeln!(
            s,
            r##"<text x="{x0}" y="{}" font-size="12">f = {scale} r(u) u: {held}/{all} held</text>"##,
            top - 8.0
        );
        let _ = writeln!(
            s,
            r##"<rect x="{x0}" y="{top}" width="{w}" height="{h}" fill="none" stroke="#888"/>"##
        );
        for (label, frac) in [("-180", 0.0), ("0", 0.5), ("180 deg azimuth", 1.0)] {
            let anchor = if frac == 1.0 { "end" } else { "middle" };
            let _ = writeln!(
                s,
                r##"<text x="{}" y="{}" font-size="10" text-anchor="{anchor}">{label}</text>"##,
                x0 + frac * w,
                top + h + 14.0
            );
        }
        for (label, frac) in [("up", 0.0), ("down", 1.0)] {
            let _ = writeln!(
                s,
                r##"<text x="{}" y="{}" font-size="10" text-anchor="end">{label}</text>"##,
                x0 - 4.0,
                top + frac * h + 4.0
            );
        }
        for d in dots.iter().filter(|d| d.scale == scale) {
            let az = d.u[1].atan2(d.u[0]);
            let el = d.u[2].clamp(-1.0, 1.0).asin();
            let x = x0 + (az / std::f64::consts::PI + 1.0) * 0.5 * w;
            let y = top + (0.5 - el / std::f64::consts::PI) * h;
            let _ = writeln!(
                s,
                r##"<circle cx="{x:.1}" cy="{y:.1}" r="5" fill="{}"/>"##,
                colour(d.outcome)
            );
        }
    }
    let legend = [
        Outcome::Held,
        Outcome::Slipped,
        Outcome::Lifted,
        Outcome::Tipped,
        Outcome::Saturated,
    ];
    for (i, o) in legend.iter().enumerate() {
        let x = m + i as f64 * 110.0;
        let y = top + h + 44.0;
        let _ = writeln!(
            s,
            r##"<circle cx="{x}" cy="{y}" r="5" fill="{}"/>"##,
            colour(*o)
        );
        let _ = writeln!(
            s,
            r##"<text x="{}" y="{}" font-size="11">{}</text>"##,
            x + 9.0,
            y + 4.0,
            o.name()
        );
    }
    let _ = writeln!(s, "</svg>");
    s
}

/// The teleoperation runs side by side, as the paper's Fig. 9 (no bound)
/// and Fig. 10 (bound on): above, the force the foot applies to the wall,
/// MuJoCo's contact force (the "sensor", solid) and the controller's
/// estimate `K e` (dashed), per world axis; below, `max_k a_k . f / b_k` of
/// the contact force in the FFP of the measured configuration, with 1 (the
/// FFP's boundary) and the shrink. The crossing and the failure are marked.
pub fn teleop_svg(
    title: &str,
    runs: &[crate::teleop::Run],
    setup: &crate::teleop::Setup,
) -> String {
    let (w, h1, h2, left, top, gap, mid) = (520.0, 230.0, 120.0, 70.0, 64.0, 90.0, 40.0);
    let n = runs.len().max(1) as f64;
    let width = n * w + (n - 1.0) * gap + left + 30.0;
    let height = top + h1 + mid + h2 + 80.0;
    let shrink = setup.bound.shrink;
    let mut o = String::new();
    o.push_str(&ffp::plot::svg_start(width, height));
    let _ = writeln!(
        o,
        r##"<text x="{left}" y="24" font-size="16" font-weight="bold">{title}</text>"##
    );
    let _ = writeln!(
        o,
        r##"<text x="{left}" y="44" font-size="12" fill="#444">force the foot applies to the wall: x red, y green, z blue; solid MuJoCo's contact, dashed the controller's estimate K e (eq. 13)</text>"##
    );
    // The scales from the samples up to shortly after a failure: once the
    // robot slides away its foot error (and so the estimate) grows without
    // meaning; later samples are clipped to the frame.
    let until = |r: &crate::teleop::Run| r.failed_at.map_or(f64::INFINITY, |t| t + 0.1);
    let samples = runs
        .iter()
        .flat_map(|r| r.samples.iter().filter(move |s| s.t <= until(r)));
    let (mut fmin, mut fmax) = (0.0f64, 10.0f64);
    for s in samples.clone() {
        for c in s.force.iter().chain(&s.estimate) {
            fmin = fmin.min(*c);
            fmax = fmax.max(*c);
        }
    }
    let span = fmax - fmin;
    let (fmin, fmax) = (fmin - 0.05 * span, fmax + 0.05 * span);
    let rmax = 1.5;
    let tmax = runs.iter().map(|r| r.simulated).fold(1e-9f64, f64::max);
    for (i, run) in runs.iter().enumerate() {
        let x0 = left + i as f64 * (w + gap);
        let px = |t: f64| x0 + t / tmax * w;
        let py = |f: f64| top + h1 - (f.clamp(fmin, fmax) - fmin) / (fmax - fmin) * h1;
        let top2 = top + h1 + mid;
        let pr = |r: f64| top2 + h2 - r.clamp(0.0, rmax) / rmax * h2;
        let name = if run.bounded {
            format!("with the haptic bound (shrink {shrink})")
        } else {
            "without the bound".to_string()
        };
        let _ = writeln!(
            o,
            r##"<text x="{:.1}" y="{:.1}" font-size="14" font-weight="bold" text-anchor="middle">{name}</text>"##,
            x0 + w / 2.0,
            top - 6.0
        );
        for (y, hh) in [(top, h1), (top2, h2)] {
            let _ = writeln!(
                o,
                r##"<rect x="{x0:.1}" y="{y}" width="{w}" height="{hh}" fill="none" stroke="#333"/>"##
            );
        }
        let step_f = ffp::plot::tick_step(fmax - fmin);
        let mut f = (fmin / step_f).ceil() * step_f;
        while f <= fmax {
            ffp::plot::y_gridline(&mut o, x0, w, py(f), &format!("{f:.0}"));
            f += step_f;
        }
        for r in [0.0, 0.5, 1.5] {
            ffp::plot::y_gridline(&mut o, x0, w, pr(r), &format!("{r}"));
        }
        for (r, label) in [(1.0, "FFP 1".to_string()), (shrink, format!("{shrink}"))] {
            let y = pr(r);
            let dash = if r < 1.0 {
                r##" stroke-dasharray="6 4""##
            } else {
                ""
            };
            let _ = writeln!(
                o,
                r##"<line x1="{x0:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#c62828" stroke-width="1.2"{dash}/><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end">{label}</text>"##,
                x0 + w,
                x0 - 5.0,
                y + 4.0
            );
        }
        ffp::plot::time_axis(&mut o, x0, w, top2 + h2, tmax);
        for (y, label) in [(top + h1 / 2.0, "force (N)"), (top2 + h2 / 2.0, "a.f / b")] {
            let _ = writeln!(
                o,
                r##"<text x="{:.1}" y="{y:.1}" font-size="12" text-anchor="middle" transform="rotate(-90 {:.1} {y:.1})">{label}</text>"##,
                x0 - 44.0,
                x0 - 44.0
            );
        }
        let path = |vals: &mut dyn Iterator<Item = (f64, f64)>| {
            let mut d = String::new();
            for (k, (x, y)) in vals.enumerate() {
                let _ = write!(d, "{}{x:.1},{y:.1} ", if k == 0 { "M" } else { "L" });
            }
            d
        };
        for (c, colour) in ["#c62828", "#2e7d32", "#1565c0"].iter().enumerate() {
            let sensor = path(&mut run.samples.iter().map(|s| (px(s.t), py(s.force[c]))));
            let est = path(&mut run.samples.iter().map(|s| (px(s.t), py(s.estimate[c]))));
            let _ = writeln!(
                o,
                r##"<path d="{sensor}" fill="none" stroke="{colour}" stroke-width="1.2" opacity="0.8"/><path d="{est}" fill="none" stroke="{colour}" stroke-width="2" stroke-dasharray="6 3"/>"##
            );
        }
        let ratio = path(&mut run.samples.iter().map(|s| (px(s.t), pr(s.ratio))));
        let _ = writeln!(
            o,
            r##"<path d="{ratio}" fill="none" stroke="#333" stroke-width="1.5"/>"##
        );
        let events = [
            (run.crossed_at, "leaves the FFP".to_string()),
            (
                run.failed_at,
                format!(
                    "{}{}",
                    run.failure.unwrap_or(""),
                    run.foot
                        .as_ref()
                        .map_or(String::new(), |f| format!(" ({f})"))
                ),
            ),
        ];
        for (k, (at, label)) in events.iter().enumerate() {
            let Some(t) = at else { continue };
            let x = px(*t);
            let (tx, anchor) = if x > x0 + w / 2.0 {
                (x - 4.0, "end")
            } else {
                (x + 4.0, "start")
            };
            let _ = writeln!(
                o,
                r##"<line x1="{x:.1}" y1="{top}" x2="{x:.1}" y2="{:.1}" stroke="#6a1b9a" stroke-dasharray="2 3"/><text x="{tx:.1}" y="{:.1}" font-size="12" fill="#6a1b9a" text-anchor="{anchor}">{label} at {t:.2} s</text>"##,
                top2 + h2,
                top + 16.0 + 16.0 * k as f64
            );
        }
    }
    o.push_str("</svg>\n");
    o
}

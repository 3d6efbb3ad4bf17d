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
    let _ = writeln!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="DejaVu Sans, Arial, sans-serif">"##
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="white"/>"##);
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

//! Heat maps of a table over two of its axes (`ffp dump --map`): one
//! coloured rectangle per grid point, the value printed in it when it fits,
//! a colour bar with ticks in the value's unit, axis labels in the axes'
//! units, and a legend for cells that have no value (no polytope). SVG by
//! hand, as [`crate::plot`] does; PNG through [`crate::plot::write`].

use std::fmt::Write as _;

/// What each cell shows.
#[derive(Debug, Clone, PartialEq)]
pub enum CellValue {
    /// A number in the map's unit.
    Number(f64),
    /// A category, by index into [`HeatMap::categories`].
    Category(usize),
    /// No value: the cell has no polytope; the text says why (e.g. "unreachable").
    Missing(String),
}

/// A map to draw.
#[derive(Debug, Clone)]
pub struct HeatMap {
    /// Title line.
    pub title: String,
    /// Second line: what the other axes are held at.
    pub subtitle: String,
    /// Third line: how to read the value (may be empty).
    pub note: String,
    /// Horizontal axis label, with unit.
    pub x_label: String,
    /// Vertical axis label, with unit.
    pub y_label: String,
    /// Grid values along x.
    pub xs: Vec<f64>,
    /// Grid values along y.
    pub ys: Vec<f64>,
    /// Cell values, `values[iy * xs.len() + ix]`.
    pub values: Vec<CellValue>,
    /// The value's name and unit for the colour bar (e.g. "force (N)").
    pub value_label: String,
    /// Category names and colours (`#rrggbb`) for categorical maps.
    pub categories: Vec<(String, String)>,
}

/// Viridis, sampled at nine points (matplotlib's table), for numbers.
const VIRIDIS: [[f64; 3]; 9] = [
    [68.0, 1.0, 84.0],
    [71.0, 44.0, 122.0],
    [59.0, 81.0, 139.0],
    [44.0, 113.0, 142.0],
    [33.0, 144.0, 141.0],
    [39.0, 173.0, 129.0],
    [92.0, 200.0, 99.0],
    [170.0, 220.0, 50.0],
    [253.0, 231.0, 37.0],
];

fn viridis(t: f64) -> (String, bool) {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * 8.0;
    let i = (x.floor() as usize).min(7);
    let f = x - i as f64;
    let c: Vec<u8> = (0..3)
        .map(|k| (VIRIDIS[i][k] * (1.0 - f) + VIRIDIS[i + 1][k] * f).round() as u8)
        .collect();
    // Light colours (the yellow end) get dark text.
    (format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]), t > 0.6)
}

fn fmt_tick(v: f64) -> String {
    let s = format!("{:.3}", v + 0.0);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The SVG of a map.
pub fn svg(m: &HeatMap) -> String {
    let (nx, ny) = (m.xs.len().max(1), m.ys.len().max(1));
    let cell = (520.0 / nx as f64).min(380.0 / ny as f64).clamp(12.0, 90.0);
    let (left, top) = (90.0, if m.note.is_empty() { 70.0 } else { 86.0 });
    let (w, h) = (cell * nx as f64, cell * ny as f64);
    let bar_x = left + w + 40.0;
    let width = bar_x + 190.0;
    let height = top + h + 75.0;
    let mut o = String::new();
    let _ = writeln!(
        o,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="DejaVu Sans, Arial, sans-serif">"##
    );
    let _ = writeln!(
        o,
        r##"<defs><pattern id="hatch" width="6" height="6" patternUnits="userSpaceOnUse" patternTransform="rotate(45)"><rect width="6" height="6" fill="#e6e6e6"/><line x1="0" y1="0" x2="0" y2="6" stroke="#a0a0a0" stroke-width="2"/></pattern></defs>"##
    );
    let _ = writeln!(o, r##"<rect width="100%" height="100%" fill="white"/>"##);
    let _ = writeln!(
        o,
        r##"<text x="{left}" y="24" font-size="16" font-weight="bold">{}</text>"##,
        esc(&m.title)
    );
    let _ = writeln!(
        o,
        r##"<text x="{left}" y="44" font-size="12" fill="#444">{}</text>"##,
        esc(&m.subtitle)
    );
    let _ = writeln!(
        o,
        r##"<text x="{left}" y="62" font-size="12" fill="#444">{}</text>"##,
        esc(&m.note)
    );
    let numbers: Vec<f64> = m
        .values
        .iter()
        .filter_map(|v| match v {
            CellValue::Number(x) if x.is_finite() => Some(*x),
            _ => None,
        })
        .collect();
    let lo = numbers.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = numbers.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if lo.is_finite() {
        if hi - lo < 1e-9 * (1.0 + hi.abs()) {
            (lo - 0.5, hi + 0.5)
        } else {
            (lo, hi)
        }
    } else {
        (0.0, 1.0)
    };
    let mut missing_kinds: Vec<String> = Vec::new();
    for iy in 0..m.ys.len() {
        for ix in 0..m.xs.len() {
            let x = left + ix as f64 * cell;
            // First y value at the bottom.
            let y = top + (ny - 1 - iy) as f64 * cell;
            let (fill, label, dark) = match &m.values[iy * m.xs.len() + ix] {
                CellValue::Number(v) => {
                    let (c, dark) = viridis((v - lo) / (hi - lo));
                    let label = if v.is_finite() {
                        fmt_value(*v)
                    } else {
                        String::new()
                    };
                    (c, label, dark)
                }
                CellValue::Category(k) => {
                    let c = m
                        .categories
                        .get(*k)
                        .map(|c| c.1.clone())
                        .unwrap_or_else(|| "#000000".into());
                    (c, String::new(), true)
                }
                CellValue::Missing(why) => {
                    if !missing_kinds.contains(why) {
                        missing_kinds.push(why.clone());
                    }
                    ("url(#hatch)".into(), String::new(), true)
                }
            };
            let _ = writeln!(
                o,
                r##"<rect x="{x:.2}" y="{y:.2}" width="{cell:.2}" height="{cell:.2}" fill="{fill}" stroke="white" stroke-width="1"/>"##
            );
            if !label.is_empty() && cell >= 34.0 {
                let fs = (cell / 4.2).min(13.0);
                let colour = if dark { "#111" } else { "#fff" };
                let _ = writeln!(
                    o,
                    r##"<text x="{:.2}" y="{:.2}" font-size="{fs:.1}" text-anchor="middle" fill="{colour}">{label}</text>"##,
                    x + cell / 2.0,
                    y + cell / 2.0 + fs / 3.0
                );
            }
        }
    }
    // Axes: a tick and label at every grid point (thinned when crowded).
    let every_x = ((30.0 / cell).ceil() as usize).max(1);
    for (ix, v) in m.xs.iter().enumerate().filter(|(i, _)| i % every_x == 0) {
        let x = left + (ix as f64 + 0.5) * cell;
        let _ = writeln!(
            o,
            r##"<line x1="{x:.2}" y1="{:.2}" x2="{x:.2}" y2="{:.2}" stroke="#333"/><text x="{x:.2}" y="{:.2}" font-size="11" text-anchor="middle">{}</text>"##,
            top + h,
            top + h + 5.0,
            top + h + 18.0,
            fmt_tick(*v)
        );
    }
    let every_y = ((18.0 / cell).ceil() as usize).max(1);
    for (iy, v) in m.ys.iter().enumerate().filter(|(i, _)| i % every_y == 0) {
        let y = top + (ny as f64 - 1.0 - iy as f64 + 0.5) * cell;
        let _ = writeln!(
            o,
            r##"<line x1="{:.2}" y1="{y:.2}" x2="{left}" y2="{y:.2}" stroke="#333"/><text x="{:.2}" y="{:.2}" font-size="11" text-anchor="end">{}</text>"##,
            left - 5.0,
            left - 8.0,
            y + 4.0,
            fmt_tick(*v)
        );
    }
    let _ = writeln!(
        o,
        r##"<rect x="{left}" y="{top}" width="{w:.2}" height="{h:.2}" fill="none" stroke="#333"/>"##
    );
    let _ = writeln!(
        o,
        r##"<text x="{:.2}" y="{:.2}" font-size="13" text-anchor="middle">{}</text>"##,
        left + w / 2.0,
        top + h + 40.0,
        esc(&m.x_label)
    );
    let _ = writeln!(
        o,
        r##"<text x="24" y="{:.2}" font-size="13" text-anchor="middle" transform="rotate(-90 24 {:.2})">{}</text>"##,
        top + h / 2.0,
        top + h / 2.0,
        esc(&m.y_label)
    );
    // Colour bar or category legend.
    let mut legend_y = top;
    if m.categories.is_empty() {
        let bh = h.clamp(120.0, 300.0);
        let steps = 48;
        for s in 0..steps {
            let t0 = s as f64 / steps as f64;
            let (c, _) = viridis(1.0 - t0 - 0.5 / steps as f64);
            let _ = writeln!(
                o,
                r##"<rect x="{bar_x:.2}" y="{:.2}" width="18" height="{:.2}" fill="{c}"/>"##,
                top + t0 * bh,
                bh / steps as f64 + 0.5
            );
        }
        let _ = writeln!(
            o,
            r##"<rect x="{bar_x:.2}" y="{top}" width="18" height="{bh:.2}" fill="none" stroke="#333"/>"##
        );
        let step = crate::plot::tick_step(hi - lo);
        let mut v = (lo / step).ceil() * step;
        while v <= hi + 1e-9 * step {
            let y = top + (hi - v) / (hi - lo) * bh;
            let _ = writeln!(
                o,
                r##"<line x1="{:.2}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}" stroke="#333"/><text x="{:.2}" y="{:.2}" font-size="11">{}</text>"##,
                bar_x + 18.0,
                bar_x + 23.0,
                bar_x + 26.0,
                y + 4.0,
                fmt_tick(v)
            );
            v += step;
        }
        let _ = writeln!(
            o,
            r##"<text x="{:.2}" y="{:.2}" font-size="12" transform="rotate(-90 {:.2} {:.2})" text-anchor="middle">{}</text>"##,
            bar_x + 75.0,
            top + bh / 2.0,
            bar_x + 75.0,
            top + bh / 2.0,
            esc(&m.value_label)
        );
        legend_y = top + bh + 22.0;
    } else {
        for (name, colour) in &m.categories {
            let _ = writeln!(
                o,
                r##"<rect x="{bar_x:.2}" y="{legend_y:.2}" width="16" height="16" fill="{colour}" stroke="#333"/><text x="{:.2}" y="{:.2}" font-size="12">{}</text>"##,
                bar_x + 22.0,
                legend_y + 12.5,
                esc(name)
            );
            legend_y += 22.0;
        }
    }
    for why in &missing_kinds {
        let _ = writeln!(
            o,
            r##"<rect x="{bar_x:.2}" y="{legend_y:.2}" width="16" height="16" fill="url(#hatch)" stroke="#333"/><text x="{:.2}" y="{:.2}" font-size="12">{}</text>"##,
            bar_x + 22.0,
            legend_y + 12.5,
            esc(why)
        );
        legend_y += 22.0;
    }
    o.push_str("</svg>\n");
    o
}

fn fmt_value(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_has_one_rect_per_cell_and_a_legend_for_missing() {
        let m = HeatMap {
            title: "t".into(),
            subtitle: "s".into(),
            note: String::new(),
            x_label: "x (m)".into(),
            y_label: "y (m)".into(),
            xs: vec![0.0, 1.0, 2.0],
            ys: vec![0.0, 1.0],
            values: vec![
                CellValue::Number(1.0),
                CellValue::Number(2.0),
                CellValue::Missing("unreachable".into()),
                CellValue::Number(3.0),
                CellValue::Number(f64::NAN),
                CellValue::Number(5.0),
            ],
            value_label: "force (N)".into(),
            categories: Vec::new(),
        };
        let s = svg(&m);
        assert_eq!(s.matches("stroke=\"white\"").count(), 6);
        assert!(s.contains(">unreachable</text>"));
        assert!(s.contains(">force (N)</text>"));
        assert!(!s.contains("NaN"));
    }
}

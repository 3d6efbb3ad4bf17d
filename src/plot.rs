//! Pictures of an FFP, as the paper's Fig. 8 draws them: a side view (x-z)
//! and a top view (x-y) of the polytope with the origin at the foot and axes
//! in newtons, and beside them the stance feet, the support polygon and the
//! CoM seen from above. SVG is written by hand (a few primitives); PNG is the
//! same SVG rasterised by resvg.

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::Vector3;

use crate::polytope::Polytope;
use crate::solver::{Problem, Solution, SolveStatus};

const PANEL: f64 = 300.0;
const MARGIN: f64 = 58.0;
const TOP: f64 = 52.0;

/// The opening of every picture's SVG: the root element of `width` x
/// `height` and a white background.
pub fn svg_start(width: f64, height: f64) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\" font-family=\"DejaVu Sans, Arial, sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    )
}

/// A light horizontal grid line across a panel from `x0` to `x0 + w` at
/// height `y`, labelled `label` on the left (shared by the teleoperation
/// pictures).
pub fn y_gridline(o: &mut String, x0: f64, w: f64, y: f64, label: &str) {
    use std::fmt::Write as _;
    let _ = writeln!(
        o,
        r##"<line x1="{x0:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#e0e0e0"/><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end">{label}</text>"##,
        x0 + w,
        x0 - 5.0,
        y + 4.0
    );
}

/// A time axis under a panel from `x0` to `x0 + w` whose bottom edge is at
/// `bottom`: ticks for 0..`tmax` s and the label "time (s)" (shared by the
/// teleoperation pictures).
pub fn time_axis(o: &mut String, x0: f64, w: f64, bottom: f64, tmax: f64) {
    use std::fmt::Write as _;
    let step = tick_step(tmax);
    let mut t = 0.0;
    while t <= tmax + 1e-9 {
        let x = x0 + t / tmax * w;
        let _ = writeln!(
            o,
            r##"<line x1="{x:.1}" y1="{bottom:.1}" x2="{x:.1}" y2="{:.1}" stroke="#333"/><text x="{x:.1}" y="{:.1}" font-size="11" text-anchor="middle">{t:.0}</text>"##,
            bottom + 5.0,
            bottom + 18.0
        );
        t += step;
    }
    let _ = writeln!(
        o,
        r##"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">time (s)</text>"##,
        x0 + w / 2.0,
        bottom + 38.0
    );
}

/// Nice tick step for a range (1, 2 or 5 times a power of ten); shared by
/// every picture.
pub fn tick_step(range: f64) -> f64 {
    let raw = (range / 5.0).max(1e-12);
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    p * if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    }
}

/// The points of the 2-D convex hull of `p`, counter-clockwise.
fn hull2(p: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    crate::polytope::hull2::hull2(&p)
        .into_iter()
        .map(|i| p[i])
        .collect()
}

/// One panel: data bounds, a map to pixels, axes with ticks and labels.
struct Panel {
    x0: f64,
    lo: [f64; 2],
    hi: [f64; 2],
}

impl Panel {
    fn new(x0: f64, pts: &[[f64; 2]], pad: f64) -> Panel {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for p in pts {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        // Equal scales on both axes, centred, with a margin.
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9) * (1.0 + pad);
        let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
        Panel {
            x0,
            lo: [c[0] - span / 2.0, c[1] - span / 2.0],
            hi: [c[0] + span / 2.0, c[1] + span / 2.0],
        }
    }

    fn px(&self, p: [f64; 2]) -> (f64, f64) {
        let sx = PANEL / (self.hi[0] - self.lo[0]);
        let sy = PANEL / (self.hi[1] - self.lo[1]);
        (
            self.x0 + (p[0] - self.lo[0]) * sx,
            TOP + PANEL - (p[1] - self.lo[1]) * sy,
        )
    }

    fn frame(&self, s: &mut String, title: &str, xl: &str, yl: &str) {
        let (x0, y0) = (self.x0, TOP);
        let _ = writeln!(
            s,
            r##"<rect x="{x0}" y="{y0}" width="{PANEL}" height="{PANEL}" fill="white" stroke="#444"/>"##
        );
        let _ = writeln!(
            s,
            r##"<text x="{}" y="{}" font-size="15" text-anchor="middle" font-weight="bold">{title}</text>"##,
            x0 + PANEL / 2.0,
            y0 - 14.0
        );
        for axis in 0..2 {
            let step = tick_step(self.hi[axis] - self.lo[axis]);
            let mut t = (self.lo[axis] / step).ceil() * step;
            while t <= self.hi[axis] + 1e-12 {
                let label = if step >= 1.0 {
                    format!("{t:.0}")
                } else {
                    format!("{t:.2}")
                };
                let label = if label == "-0" {
                    "0".to_string()
                } else {
                    label
                };
                if axis == 0 {
                    let (x, _) = self.px([t, self.lo[1]]);
                    let _ = writeln!(
                        s,
                        r##"<line x1="{x}" y1="{}" x2="{x}" y2="{}" stroke="#ddd"/>"##,
                        y0,
                        y0 + PANEL
                    );
                    let _ = writeln!(
                        s,
                        r##"<text x="{x}" y="{}" font-size="11" text-anchor="middle">{label}</text>"##,
                        y0 + PANEL + 15.0
                    );
                } else {
                    let (_, y) = self.px([self.lo[0], t]);
                    let _ = writeln!(
                        s,
                        r##"<line x1="{x0}" y1="{y}" x2="{}" y2="{y}" stroke="#ddd"/>"##,
                        x0 + PANEL
                    );
                    let _ = writeln!(
                        s,
                        r##"<text x="{}" y="{}" font-size="11" text-anchor="end">{label}</text>"##,
                        x0 - 5.0,
                        y + 4.0
                    );
                }
                t += step;
            }
        }
        let _ = writeln!(
            s,
            r##"<text x="{}" y="{}" font-size="13" text-anchor="middle">{xl}</text>"##,
            x0 + PANEL / 2.0,
            y0 + PANEL + 36.0
        );
        let (lx, ly) = (x0 - 44.0, y0 + PANEL / 2.0);
        let _ = writeln!(
            s,
            r##"<text x="{lx}" y="{ly}" font-size="13" text-anchor="middle" transform="rotate(-90 {lx} {ly})">{yl}</text>"##
        );
    }

    fn polygon(&self, s: &mut String, pts: &[[f64; 2]], fill: &str, stroke: &str) {
        let mut d = String::new();
        for p in pts {
            let (x, y) = self.px(*p);
            let _ = write!(d, "{x:.2},{y:.2} ");
        }
        let _ = writeln!(
            s,
            r##"<polygon points="{d}" fill="{fill}" stroke="{stroke}" stroke-width="1.5" fill-opacity="0.45"/>"##
        );
    }

    fn line(&self, s: &mut String, a: [f64; 2], b: [f64; 2], stroke: &str, w: f64) {
        let (x1, y1) = self.px(a);
        let (x2, y2) = self.px(b);
        let _ = writeln!(
            s,
            r##"<line x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}" stroke="{stroke}" stroke-width="{w}"/>"##
        );
    }

    fn dot(&self, s: &mut String, p: [f64; 2], r: f64, fill: &str) {
        let (x, y) = self.px(p);
        let _ = writeln!(
            s,
            r##"<circle cx="{x:.2}" cy="{y:.2}" r="{r}" fill="{fill}" stroke="black"/>"##
        );
    }

    fn cross(&self, s: &mut String, p: [f64; 2]) {
        let (x, y) = self.px(p);
        let _ = writeln!(
            s,
            r##"<path d="M {} {y} L {} {y} M {x} {} L {x} {}" stroke="black" stroke-width="2"/>"##,
            x - 7.0,
            x + 7.0,
            y - 7.0,
            y + 7.0
        );
    }
}

/// Pairs of vertices joined by an edge (they share `aff_dim - 1` facets).
fn edges(p: &Polytope) -> Vec<(usize, usize)> {
    let need = (p.aff_dim.max(1) - 1) as usize;
    let mut out = Vec::new();
    for a in 0..p.n_vertices() {
        for b in a + 1..p.n_vertices() {
            let shared = p.incidence[a]
                .iter()
                .filter(|f| p.incidence[b].contains(f))
                .count();
            if shared >= need.max(1) {
                out.push((a, b));
            }
        }
    }
    out
}

/// The SVG picture of a solution.
pub fn svg(name: &str, s: &Solution, problem: &Problem) -> String {
    let width = 3.0 * PANEL + 4.0 * MARGIN;
    let height = TOP + PANEL + 70.0;
    let mut out = String::new();
    out.push_str(&svg_start(width, height));
    let status = match s.status {
        SolveStatus::Ok => format!(
            "{} facets, {} vertices",
            s.polytope.n_facets(),
            s.polytope.n_vertices()
        ),
        SolveStatus::Degenerate => format!(
            "flat ({}-D), {} vertices",
            s.polytope.aff_dim,
            s.polytope.n_vertices()
        ),
        SolveStatus::Empty => "empty: no feasible force".to_string(),
    };
    let _ = writeln!(
        out,
        r##"<text x="{MARGIN}" y="20" font-size="14">Feasible force polytope of {name}: {status}</text>"##
    );
    let p = &s.polytope;
    let views = [
        ("side view (x-z)", 0usize, 2usize, "f_x (N)", "f_z (N)"),
        ("top view (x-y)", 0, 1, "f_x (N)", "f_y (N)"),
    ];
    for (i, (title, ax, ay, xl, yl)) in views.iter().enumerate() {
        let x0 = MARGIN + i as f64 * (PANEL + MARGIN);
        let pts: Vec<[f64; 2]> =
            p.v.points()
                .map(|v| [v[*ax], v[*ay]])
                .chain(std::iter::once([0.0, 0.0]))
                .collect();
        let panel = Panel::new(x0, &pts, 0.15);
        panel.frame(&mut out, title, xl, yl);
        if !p.is_empty() {
            panel.polygon(
                &mut out,
                &hull2(pts[..pts.len() - 1].to_vec()),
                "#e0433c",
                "#a01010",
            );
            for (a, b) in edges(p) {
                let (va, vb) = (p.v.point(a), p.v.point(b));
                panel.line(
                    &mut out,
                    [va[*ax], va[*ay]],
                    [vb[*ax], vb[*ay]],
                    "#7a1010",
                    0.8,
                );
            }
        }
        panel.cross(&mut out, [0.0, 0.0]);
    }
    // Stance feet, support polygon and CoM (top view, metres).
    let x0 = MARGIN + 2.0 * (PANEL + MARGIN);
    let feet: Vec<[f64; 2]> = problem.stance.iter().map(|l| [l.p.x, l.p.y]).collect();
    let manip = [problem.manip.p.x, problem.manip.p.y];
    let com = ground_point(&problem.com, &problem.gravity);
    let mut all = feet.clone();
    all.push(manip);
    all.push(com);
    let panel = Panel::new(x0, &all, 0.3);
    panel.frame(&mut out, "stance (top view)", "x (m)", "y (m)");
    panel.polygon(&mut out, &hull2(feet.clone()), "#4a7bd0", "#1d3f80");
    for f in &feet {
        panel.dot(&mut out, *f, 6.0, "#1d3f80");
    }
    panel.dot(&mut out, manip, 6.0, "#e0433c");
    panel.cross(&mut out, com);
    for (k, line) in [
        "blue: stance feet and support polygon",
        "red: manipulating foot",
        "+: CoM projected along gravity",
    ]
    .iter()
    .enumerate()
    {
        let _ = writeln!(
            out,
            r##"<text x="{}" y="{}" font-size="11">{line}</text>"##,
            x0 + 8.0,
            TOP + PANEL - 40.0 + 14.0 * k as f64
        );
    }
    out.push_str("</svg>\n");
    out
}

/// Where the line through `c` along gravity meets the plane z = 0 (the CoM's
/// ground projection), or its x-y when gravity is horizontal.
fn ground_point(c: &Vector3<f64>, g: &Vector3<f64>) -> [f64; 2] {
    if g.z.abs() > 1e-9 {
        let t = -c.z / g.z;
        [c.x + t * g.x, c.y + t * g.y]
    } else {
        [c.x, c.y]
    }
}

/// Write `svg` to `path` as SVG or PNG (by extension), through a temporary
/// file renamed into place so an existing picture is never half-written.
pub fn write(path: &Path, svg: &str) -> Result<(), String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let bytes: Vec<u8> = match ext.as_str() {
        "svg" => svg.as_bytes().to_vec(),
        "png" => {
            let mut opt = resvg::usvg::Options::default();
            opt.fontdb_mut().load_system_fonts();
            let tree = resvg::usvg::Tree::from_str(svg, &opt).map_err(|e| format!("SVG: {e}"))?;
            let size = tree.size().to_int_size();
            let scale = 2.0;
            let mut pixmap = resvg::tiny_skia::Pixmap::new(
                (size.width() as f32 * scale) as u32,
                (size.height() as f32 * scale) as u32,
            )
            .ok_or("empty picture")?;
            resvg::render(
                &tree,
                resvg::tiny_skia::Transform::from_scale(scale, scale),
                &mut pixmap.as_mut(),
            );
            pixmap.encode_png().map_err(|e| format!("PNG: {e}"))?
        }
        other => {
            return Err(format!(
                "{}: unknown picture type {other:?} (use .svg or .png)",
                path.display()
            ));
        }
    };
    let tmp = path.with_extension(format!("{ext}.tmp"));
    std::fs::write(&tmp, bytes).map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

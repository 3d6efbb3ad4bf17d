//! The bounded blend's calibration: per grid box, how far the barycentric
//! blend of the corners' stored margins overstates the exact margin
//! inside the box (`ffp_lookup::Table::margin_bounded`), as a bound
//! `psi (e + r |f|_1)`.
//!
//! At `samples` keys inside each box (deterministic from the box's index,
//! fractions uniform in the box) the FFP is solved exactly and, for each
//! candidate `r` of [`RELATIVE_CANDIDATES`], the pulled blend's worst
//! overstatement over all forces in that FFP is found by linear programs:
//! with `t_j` the margin at corner `j`, `u >= |f|` and `(n_l, b_l)` a facet
//! of the exact FFP,
//!
//! `max  sum_j w_j t_j - psi r sum_d u_d + n_l . f - b_l  s.t.  t_j <= b_ji - n_ji . f,  f in FFP`,
//!
//! one per exact facet (the exact margin is the smallest `b_l - n_l . f`,
//! so the largest of these is the largest overstatement). A force outside
//! the exact FFP is then covered too: the pulled blend is concave in the
//! force, so on the way from its maximiser (checked to lie inside, else its
//! largest value counts) to any outside force it falls below its value
//! where the way crosses the FFP's boundary, where the exact margin is 0.
//! Each sample's overstatement divided by the error shape `psi` at its key
//! is the `e` it needs; per box, of the candidates' `(e, r)`, the one that
//! pulls least relative to the corners' facet offsets is kept, times
//! [`SAFETY`], plus [`FLOOR`] for `e`, rounded up to the table's steps.
//!
//! The bound is measured, not proven: between the samples the FFP may bend
//! more than at them. The safety factor, the floor and the check (`ffp
//! check`, whose keys are not the calibration's) are what stand behind it.

use rayon::prelude::*;

use super::place::cell_config;
use super::spec::Spec;
use crate::kinematics::Workspace;
use crate::polytope::Polytope;
use crate::polytope::lp::Simplex;
use crate::solver::realtime::{Output, Solver, Status};
use crate::tolerance::Tolerances;
use ffp_lookup::format::{
    NO_BOUND, bound_of_code, code_of_bound, code_of_relative, relative_of_code,
};
use ffp_lookup::{CellStatus, Table};

/// The measured overstatement is multiplied by this.
pub const SAFETY: f64 = 1.5;

/// The relative bounds (N per newton of the force's 1-norm) a calibration
/// tries per box, each with the absolute bound it then needs.
pub const RELATIVE_CANDIDATES: [f64; 4] = [0.004, 0.008, 0.015, 0.025];

/// Added to every box's absolute bound (N), after the safety factor: the
/// blend's error where the FFP's boundary passes within a fraction of a
/// newton of the origin (a small facet turning through it across the box)
/// is what the samples miss most.
pub const FLOOR: f64 = 0.1;

/// What a calibration found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Calibration {
    /// One pair of codes (absolute, relative) per cell (the box whose
    /// lower corner it is; [`ffp_lookup::format::NO_BOUND`] for cells that
    /// are no box's).
    pub codes: Vec<(u8, u8)>,
    /// Grid boxes.
    pub boxes: usize,
    /// Boxes with a bound.
    pub bounded: usize,
    /// Exact solves made.
    pub solves: usize,
    /// The bounds of the bounded boxes, in box order: absolute (N) and
    /// relative (fraction of the offsets).
    pub bounds: Vec<(f64, f64)>,
}

/// A box's `(absolute, relative)` bound, or why it has none.
type BoxBounds = Result<(f64, f64), Unbounded>;

/// A facet: unit normal and offset (N).
type Facet = ([f64; 3], f64);

/// Why a box has no bound (for the summary).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Unbounded {
    Corner,
    Sample,
    Lp,
}

/// Calibrate every grid box of `table` (made from `spec`) with `samples`
/// exact solves each, in parallel; the codes do not depend on the thread
/// count.
pub fn calibrate(spec: &Spec, table: &Table<'_>, samples: usize, tol: &Tolerances) -> Calibration {
    let axes = table.axes();
    let n = table.n_cells();
    let mut cal = Calibration {
        codes: vec![(NO_BOUND, NO_BOUND); n as usize],
        ..Calibration::default()
    };
    if samples == 0 {
        return cal;
    }
    // Lower corners of boxes: every index below the last on axes of two
    // or more points.
    let lowers: Vec<u64> = (0..n)
        .filter(|&i| ffp_lookup::grid::is_box_lower(axes, i))
        .collect();
    // A table of a single point per axis has no box to calibrate.
    if axes.iter().all(|a| a.count < 2) {
        return cal;
    }
    let model = &spec.model;
    let (ground, foot0) = spec.nominal_points();
    let results: Vec<(u64, BoxBounds)> = lowers
        .par_iter()
        .map_init(
            || {
                let (ws, rt, out) = super::run::cold_worker(model, tol);
                (ws, rt, out, Lp::new(tol))
            },
            |(ws, rt, out, lp), &lower| {
                let r = calibrate_box(
                    spec, table, lower, samples, ws, rt, out, lp, &ground, &foot0,
                );
                (lower, r)
            },
        )
        .collect();
    cal.boxes = results.len();
    cal.solves = results.len() * samples;
    for (lower, r) in results {
        if let Ok((e, r)) = r {
            let code = (
                code_of_bound(SAFETY * e + FLOOR),
                code_of_relative(SAFETY * r),
            );
            if let (Some(e), Some(r)) = (bound_of_code(code.0), relative_of_code(code.1)) {
                if let Some(c) = cal.codes.get_mut(lower as usize) {
                    *c = code;
                }
                cal.bounded += 1;
                cal.bounds.push((e, r));
            }
        }
    }
    cal
}

/// A key-independent generator per box: SplitMix64 on (box, sample).
fn unit(seed: u64) -> f64 {
    let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

#[allow(clippy::too_many_arguments)]
fn calibrate_box(
    spec: &Spec,
    table: &Table<'_>,
    lower: u64,
    samples: usize,
    ws: &mut Workspace,
    rt: &mut Solver,
    out: &mut Output,
    lp: &mut Lp,
    ground: &[nalgebra::Vector3<f64>],
    foot0: &nalgebra::Vector3<f64>,
) -> BoxBounds {
    let axes = table.axes();
    let mut idx = [0u32; ffp_lookup::format::MAX_AXES];
    ffp_lookup::grid::grid_index(axes, lower, &mut idx).map_err(|_| Unbounded::Corner)?;
    // Every corner of the box must hold a full polytope.
    let moving: Vec<usize> = (0..axes.len()).filter(|&k| axes[k].count >= 2).collect();
    for corner in 0u32..(1u32 << moving.len()) {
        let mut c = idx;
        for (b, &k) in moving.iter().enumerate() {
            c[k] += corner >> b & 1;
        }
        let i = ffp_lookup::grid::index_of(axes, &c);
        if table.cell(i).map(|c| c.status) != Some(CellStatus::Ok) {
            return Err(Unbounded::Corner);
        }
    }
    // Per candidate relative bound, the absolute bound it needs.
    let mut need = [0.0f64; RELATIVE_CANDIDATES.len()];
    let mut key = vec![0.0; axes.len()];
    for s in 0..samples {
        let mut fracs = Vec::with_capacity(axes.len());
        for (k, a) in axes.iter().enumerate() {
            key[k] = if a.count >= 2 {
                // Uniform over the box, faces included: kept to the
                // middle ([0.15, 0.85]), the samples missed the errors
                // near the faces.
                let x = unit(lower * 1_000_003 + (s * 16 + k) as u64);
                fracs.push(x);
                let step = (a.hi - a.lo) / f64::from(a.count - 1);
                a.lo + (f64::from(idx[k]) + x) * step
            } else {
                a.lo
            };
        }
        let psi = ffp_lookup::grid::error_shape(&fracs);
        let cfg = cell_config(spec, ws, &key, ground, foot0).ok_or(Unbounded::Sample)?;
        if rt.solve(&cfg, out) != Status::Ok {
            return Err(Unbounded::Sample);
        }
        lp.load(table, &key, &out.polytope)?;
        let pulls = RELATIVE_CANDIDATES.map(|r| r * psi);
        let mut over = [0.0; RELATIVE_CANDIDATES.len()];
        lp.overstatements(&out.polytope, &pulls, &mut over)?;
        for (e, o) in need.iter_mut().zip(over) {
            *e = e.max(o / psi);
        }
    }
    // The pair that refuses least: a force a fraction of the way to a
    // facet at offset b is refused when the pull passes what is left, so
    // the cost is the pull relative to b, about e / b + 1.5 r (|f|_1 of a
    // force on the facet is ~1.5 b), averaged over the corners' facets (b
    // at least 1 N).
    let mut inv = 0.0;
    let mut count = 0usize;
    for corner in 0u32..(1u32 << moving.len()) {
        let mut c = idx;
        for (b, &k) in moving.iter().enumerate() {
            c[k] += corner >> b & 1;
        }
        if let Some(cell) = table.cell(ffp_lookup::grid::index_of(axes, &c)) {
            for r in cell.facets() {
                inv += 1.0 / r.offset.abs().max(1.0);
                count += 1;
            }
        }
    }
    let inv = inv / count.max(1) as f64;
    let best = RELATIVE_CANDIDATES
        .iter()
        .zip(&need)
        .map(|(&r, &e)| (r, e, 1.5 * r + e * inv))
        .min_by(|x, y| x.2.total_cmp(&y.2))
        .ok_or(Unbounded::Lp)?;
    Ok((best.1, best.0))
}

/// The calibration's linear programs and their buffers.
struct Lp {
    simplex: Simplex,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    /// Corner rows: per corner its weight and its facets' (normal, offset).
    corners: Vec<(f64, Vec<Facet>)>,
    /// The exact FFP's facets (unit normals).
    exact: Vec<([f64; 3], f64)>,
}

impl Lp {
    fn new(tol: &Tolerances) -> Lp {
        Lp {
            simplex: Simplex::new(tol),
            a: Vec::new(),
            b: Vec::new(),
            c: Vec::new(),
            corners: Vec::new(),
            exact: Vec::new(),
        }
    }

    /// Load the corners of the grid simplex around `key` and the exact
    /// FFP `p` there.
    fn load(&mut self, table: &Table<'_>, key: &[f64], p: &Polytope) -> Result<(), Unbounded> {
        let sc = table.simplex_cells(key).map_err(|_| Unbounded::Corner)?;
        self.corners.clear();
        for (&i, &w) in sc.cells().iter().zip(sc.weights()) {
            let cell = table.cell(i).ok_or(Unbounded::Corner)?;
            self.corners
                .push((w, cell.facets().map(|r| (r.normal, r.offset)).collect()));
        }
        self.exact.clear();
        for (a, b) in p.h.rows() {
            let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            self.exact.push(([a[0] / n, a[1] / n, a[2] / n], b / n));
        }
        Ok(())
    }

    /// Per pull of `pulls`, into `worst`: the largest `blend(f) - pull
    /// |f|_1 - exact margin(f)` over `f` in the exact FFP `p` (loaded by
    /// [`Lp::load`]), or the largest `blend(f) - pull |f|_1` if its
    /// maximiser lies outside `p`.
    fn overstatements(
        &mut self,
        p: &Polytope,
        pulls: &[f64],
        worst: &mut [f64],
    ) -> Result<(), Unbounded> {
        // Coordinates shifted to a point inside every row, so that the
        // origin is feasible and the simplex starts by a crash: the exact
        // FFP's vertex centroid, each t_j one newton below its corner's
        // margin there. The rows do not depend on the pull (only the
        // objective does), so every candidate is solved on one start, each
        // from the last optimum.
        let nv = p.n_vertices().max(1) as f64;
        let mut centre = [0.0; 3];
        for v in 0..p.n_vertices() {
            for (c, x) in centre.iter_mut().zip(p.v.point(v)) {
                *c += x / nv;
            }
        }
        let dot = |n: &[f64; 3], f: &[f64; 3]| n[0] * f[0] + n[1] * f[1] + n[2] * f[2];
        let t0: Vec<f64> = self
            .corners
            .iter()
            .map(|(_, rows)| {
                rows.iter()
                    .map(|(n, b)| b - dot(n, &centre))
                    .fold(f64::INFINITY, f64::min)
                    - 1.0
            })
            .collect();
        // u_d >= |f_d|, shifted by u0_d = |centre_d| + 1.
        let u0 = centre.map(|c| c.abs() + 1.0);
        let reach = (0..p.n_vertices())
            .map(|v| {
                let x = p.v.point(v);
                ((x[0] - centre[0]).powi(2)
                    + (x[1] - centre[1]).powi(2)
                    + (x[2] - centre[2]).powi(2))
                .sqrt()
            })
            .fold(0.0, f64::max);
        let depth = 2.0 * reach + t0.iter().fold(0.0f64, |m, t| m.max(t.abs())) + 1.0;
        let big = 4.0 * depth;
        let j = self.corners.len();
        let k = 3 + j + 3;
        let blend0: f64 = self.corners.iter().zip(&t0).map(|((w, _), t)| w * t).sum();
        let base = |pull: f64| blend0 - pull * (u0[0] + u0[1] + u0[2]);
        let exact_margin = |f: &[f64; 3], exact: &[([f64; 3], f64)]| {
            exact
                .iter()
                .map(|(n, b)| b - dot(n, f))
                .fold(f64::INFINITY, f64::min)
        };
        worst.iter_mut().for_each(|w| *w = f64::NEG_INFINITY);
        // The pulled blend's maximiser over a box of forces around the
        // centre.
        self.rows(k, false, &centre, &t0, &u0, big, depth);
        self.simplex
            .start(k, &self.a, &self.b, 4.0 * big)
            .map_err(|_| Unbounded::Lp)?;
        for (w, &pull) in worst.iter_mut().zip(pulls) {
            self.objective(k, None, pull);
            let top = self.simplex.maximize(&self.c).map_err(|_| Unbounded::Lp)? + base(pull);
            let z = self.simplex.vertex();
            let g = [z[0] + centre[0], z[1] + centre[1], z[2] + centre[2]];
            if exact_margin(&g, &self.exact) < 0.0 {
                *w = top;
            }
        }
        // Over the exact FFP, one objective per exact facet and pull.
        self.rows(k, true, &centre, &t0, &u0, big, depth);
        self.simplex
            .start(k, &self.a, &self.b, 4.0 * big)
            .map_err(|_| Unbounded::Lp)?;
        for l in 0..self.exact.len() {
            let (n, b) = self.exact[l];
            for (w, &pull) in worst.iter_mut().zip(pulls) {
                self.objective(k, Some(&n), pull);
                let v = self.simplex.maximize(&self.c).map_err(|_| Unbounded::Lp)?;
                *w = w.max(v + base(pull) + dot(&n, &centre) - b);
            }
        }
        if worst.iter().any(|w| !w.is_finite()) {
            return Err(Unbounded::Lp);
        }
        Ok(())
    }

    /// Rows of `(f - centre, t - t0, u - u0)`: every corner's facets with
    /// its `t_j`, `t_j >= -depth`, `|f_d| <= u_d <= u0_d + big`, and either
    /// the exact FFP's facets or the force box `|f_d - centre_d| <= big`.
    #[allow(clippy::too_many_arguments)]
    fn rows(
        &mut self,
        k: usize,
        exact: bool,
        centre: &[f64; 3],
        t0: &[f64],
        u0: &[f64; 3],
        big: f64,
        depth: f64,
    ) {
        self.a.clear();
        self.b.clear();
        let dot = |n: &[f64; 3]| n[0] * centre[0] + n[1] * centre[1] + n[2] * centre[2];
        let push =
            |a: &mut Vec<f64>, b: &mut Vec<f64>, n: [f64; 3], t: Option<(usize, f64)>, off: f64| {
                let at = a.len();
                a.resize(at + k, 0.0);
                a[at..at + 3].copy_from_slice(&n);
                if let Some((jj, s)) = t {
                    a[at + 3 + jj] = s;
                }
                b.push(off);
            };
        for (jj, (_, rows)) in self.corners.iter().enumerate() {
            for &(n, off) in rows {
                let off = off - dot(&n) - t0[jj];
                push(&mut self.a, &mut self.b, n, Some((jj, 1.0)), off);
            }
            push(
                &mut self.a,
                &mut self.b,
                [0.0; 3],
                Some((jj, -1.0)),
                depth + t0[jj],
            );
        }
        let ju = self.corners.len();
        for d in 0..3 {
            for s in [1.0, -1.0] {
                let mut n = [0.0; 3];
                n[d] = s;
                // s f_d - u_d <= 0, shifted.
                push(
                    &mut self.a,
                    &mut self.b,
                    n,
                    Some((ju + d, -1.0)),
                    u0[d] - s * centre[d],
                );
            }
            push(&mut self.a, &mut self.b, [0.0; 3], Some((ju + d, 1.0)), big);
        }
        if exact {
            for &(n, off) in &self.exact {
                push(&mut self.a, &mut self.b, n, None, off - dot(&n));
            }
        } else {
            for d in 0..3 {
                for s in [1.0, -1.0] {
                    let mut n = [0.0; 3];
                    n[d] = s;
                    push(&mut self.a, &mut self.b, n, None, big);
                }
            }
        }
    }

    /// `sum_j w_j t_j - pull sum_d u_d (+ n . f)`.
    fn objective(&mut self, k: usize, n: Option<&[f64; 3]>, pull: f64) {
        self.c.clear();
        self.c.resize(k, 0.0);
        if let Some(n) = n {
            self.c[..3].copy_from_slice(n);
        }
        for (jj, (w, _)) in self.corners.iter().enumerate() {
            self.c[3 + jj] = *w;
        }
        for d in 0..3 {
            self.c[k - 3 + d] = -pull;
        }
    }
}

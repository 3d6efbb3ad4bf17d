//! The bounded blend's calibration: per grid box, how far the barycentric
//! blend of the corners' stored margins, less the curvature correction
//! (`ffp_lookup::curvature`), overstates the exact margin inside the box
//! (`ffp_lookup::Table::margin_bounded`), as a bound `psi (e + r |f|)`
//! (`|f|` the force norm of `ffp_lookup::force_norm`).
//!
//! The error shape `psi` weighs the grid's axes by how much the blend
//! overstates along each: first, at the middle of every box's edges
//! along each axis (the other axes a little inside the box's lower and
//! upper faces), the overstatement is measured as below with each
//! candidate's pull in an even shape; each axis's weight is its mean over
//! the boxes and candidates, shared in proportion, at least [`MIN_SHARE`]
//! of an even share ([`shape_weights`]).
//!
//! Then at `samples` keys inside each box (deterministic from the box's
//! index, fractions uniform in the box), at those edge keys again and at
//! the middle of the faces across the heaviest axes (`face_keys`) the
//! FFP is solved exactly and, for each
//! candidate `r` of [`RELATIVE_CANDIDATES`], the pulled blend's worst
//! overstatement over all forces in that FFP is found by linear programs:
//! with `t_j` the margin at corner `j`, `u >= d . f` for every direction
//! `d` of the force norm and `(n_l, b_l)` a facet of the exact FFP,
//!
//! `max  sum_j w_j t_j - psi r u + n_l . f - b_l  s.t.  t_j <= b_ji - n_ji . f,  f in FFP`,
//!
//! one per exact facet (the exact margin is the smallest `b_l - n_l . f`,
//! so the largest of these is the largest overstatement). A force outside
//! the exact FFP is then covered too: the pulled blend is concave in the
//! force, so on the way from its maximiser (checked to lie inside, else its
//! largest value counts) to any outside force it falls below its value
//! where the way crosses the FFP's boundary, where the exact margin is 0.
//! The curvature correction at the key does not depend on the force: it
//! comes off every LP's value. Each sample's overstatement divided by the
//! error shape `psi` at its key is the `e` it needs; per box, of the
//! candidates' `(e, r)`, the one that pulls least relative to the corners'
//! facet offsets is kept, rounded up to the table's steps. A box with a
//! corner that holds no full polytope (an unreachable foot point) is
//! calibrated on its keys whose grid simplex avoids that corner, when at
//! least half of them do; the query refuses the other keys, whose blend
//! needs the missing corner.
//!
//! The bound is measured, not proven: between the samples the FFP may bend
//! more than at them. The edge and face keys are where uniform samples
//! missed most: a key near a box's face has a small `psi` from the other
//! axes, so an error along one axis there needs the largest `e`. With them
//! the bound needs no safety factor or floor (earlier tables had 1.5 and
//! 0.1 N and still gave 6 false-feasible answers in 7 x 10^5 forces at
//! 10^5 keys, where these give none; BENCHMARKS.md, session 19).
//! The check (`ffp check`, whose keys are not the calibration's) is what
//! stands behind it.

use rayon::prelude::*;

use super::place::cell_config;
use super::spec::Spec;
use crate::kinematics::Workspace;
use crate::polytope::Polytope;
use crate::polytope::lp::Simplex;
use crate::solver::realtime::{Output, Solver, Status};
use crate::tolerance::Tolerances;
use ffp_lookup::force_norm::{DIRECTIONS, force_norm};
use ffp_lookup::format::{
    NO_BOUND, bound_of_code, code_of_bound, code_of_relative, relative_of_code,
};
use ffp_lookup::{CellStatus, SimplexCells, Table};

/// The relative bounds (N per newton of the force norm,
/// [`ffp_lookup::force_norm`]) a calibration tries per box, each with the
/// absolute bound it then needs. Six rather than four (0.4-2.5% in
/// steps of about 0.4%): the bundled grid's boxes pick 1.2% at the median,
/// and a set without the small ones, which refused less there, refused
/// 4.97% on ANYmal C's grid against 3.71% (BENCHMARKS.md, session 21).
pub const RELATIVE_CANDIDATES: [f64; 6] = [0.004, 0.008, 0.012, 0.016, 0.02, 0.025];

/// The weight of a candidate's relative bound against its absolute one
/// when a box's pair is chosen (`calibrate_box`). A force on a facet at
/// offset `b` has a norm about `b`, but the forces the bounded query
/// refuses are mostly small ones near a thin facet, where the relative
/// part costs little: 0.5 refused fewer on the bundled table than 0.8
/// (4.93 / 4.89 / 4.80% at shrink 0.8 on three seeds against 5.00 /
/// 4.94 / 4.86%), 0.3 about as many (BENCHMARKS.md, sessions 20 and 21).
pub const RELATIVE_WEIGHT: f64 = 0.5;

/// The least weight of an axis in the error shape, as a fraction of an
/// even share: an axis along which no edge key found the blend
/// overstating still gets some, so that an error there that the edges
/// missed still counts at a key off them.
pub const MIN_SHARE: f64 = 0.25;

/// How far inside the box's faces the edge keys lie (fraction of a step):
/// on a face itself a key belongs to the neighbouring box. The nearer the
/// face, the larger the need they measure: 0.05 let false-feasible answers
/// through; with the curvature correction 0.02 gives none on the bundled
/// grid and three others at 10^4 keys, and refuses less than 1/64
/// (BENCHMARKS.md, session 20).
pub const EDGE_INSET: f64 = 0.02;

/// The face keys: the middle of the box's two faces across each axis
/// whose error-shape weight is above an even share (the axes along which
/// the FFP bends most; roll and pitch on the bundled grid), one
/// [`EDGE_INSET`] inside. There the other axes' interpolation errs in
/// full while the shape counts only their weights, and the uniform
/// samples rarely come so near a face: without these keys ANYmal C's grid
/// gave 2 and 4 false-feasible answers at 10^5 keys (two seeds), with
/// them none; on every axis they refused 0.1-0.2 points more on the
/// bundled grid (BENCHMARKS.md, session 21).
fn face_keys(weights: &[f64]) -> Vec<Vec<f64>> {
    let n = weights.len();
    let even = 1.0 / n.max(1) as f64;
    let mut keys = Vec::new();
    for (b, &w) in weights.iter().enumerate() {
        if w > even {
            for x in [EDGE_INSET, 1.0 - EDGE_INSET] {
                keys.push((0..n).map(|k| if k == b { x } else { 0.5 }).collect());
            }
        }
    }
    keys
}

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
    /// Per axis, its weight in the error shape
    /// ([`ffp_lookup::grid::error_shape`]; empty when nothing was
    /// calibrated: the axes weigh alike).
    pub shape: Vec<f64>,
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
    let moving = axes.iter().filter(|a| a.count >= 2).count();
    let cx = Context {
        spec,
        table,
        ground: &ground,
        foot0: &foot0,
    };
    let worker = || {
        let (ws, rt, out) = super::run::cold_worker(model, tol);
        Worker {
            ws,
            rt,
            out,
            lp: Lp::new(tol),
        }
    };
    // The edges' overstatements, then the weights they give.
    let edges: Vec<Vec<f64>> = lowers
        .par_iter()
        .map_init(worker, |w, &lower| {
            edge_overstatements(&mut Sampler::new(&cx, lower, w), moving).unwrap_or_default()
        })
        .collect();
    let weights = shape_weights(moving, &edges);
    let mut shape = vec![0.0; axes.len()];
    let mut next = weights.iter();
    for (w, a) in shape.iter_mut().zip(axes) {
        if a.count >= 2 {
            *w = next.next().copied().unwrap_or(0.0);
        }
    }
    cal.shape = shape;
    // The same face keys for every box: they follow the weights.
    let faces = face_keys(&weights);
    let results: Vec<(u64, BoxBounds)> = lowers
        .par_iter()
        .map_init(worker, |w, &lower| {
            let r = calibrate_box(&mut Sampler::new(&cx, lower, w), samples, &weights, &faces);
            (lower, r)
        })
        .collect();
    cal.boxes = results.len();
    cal.solves = results.len() * (samples + 4 * moving + faces.len());
    for (lower, r) in results {
        if let Ok((e, r)) = r {
            let code = (code_of_bound(e), code_of_relative(r));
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

/// What every box's samples share.
struct Context<'s> {
    spec: &'s Spec,
    table: &'s Table<'s>,
    /// The stance feet's ground points and the manipulating foot's nominal
    /// point ([`Spec::nominal_points`]).
    ground: &'s [nalgebra::Vector3<f64>],
    foot0: &'s nalgebra::Vector3<f64>,
}

/// One thread's solver, linear programs and buffers.
struct Worker {
    ws: Workspace,
    rt: Solver,
    out: Output,
    lp: Lp,
}

/// Where a box's samples are solved and measured: the box, its grid
/// index and a worker.
struct Sampler<'s, 'w> {
    cx: &'s Context<'s>,
    w: &'w mut Worker,
    lower: u64,
    /// The box's lower corner's grid index.
    idx: [u32; ffp_lookup::format::MAX_AXES],
    /// The axes of two or more points.
    moving: Vec<usize>,
    key: Vec<f64>,
    /// Whether every corner of the box holds a full polytope.
    full: bool,
}

/// Whether cell `i` of `table` holds a full polytope.
fn full_cell(table: &Table<'_>, i: u64) -> bool {
    table.cell(i).map(|c| c.status) == Some(CellStatus::Ok)
}

impl<'s, 'w> Sampler<'s, 'w> {
    fn new(cx: &'s Context<'s>, lower: u64, w: &'w mut Worker) -> Sampler<'s, 'w> {
        let axes = cx.table.axes();
        let mut idx = [0u32; ffp_lookup::format::MAX_AXES];
        // An index past the end is caught by `corners_full`.
        let _ = ffp_lookup::grid::grid_index(axes, lower, &mut idx);
        let mut at = Sampler {
            cx,
            w,
            lower,
            idx,
            moving: (0..axes.len()).filter(|&k| axes[k].count >= 2).collect(),
            key: vec![0.0; axes.len()],
            full: false,
        };
        at.full = at.corners_full();
        at
    }

    /// The box's corner cells' indices.
    fn corners(&self) -> impl Iterator<Item = u64> + '_ {
        (0u32..(1u32 << self.moving.len())).map(move |corner| {
            let mut c = self.idx;
            for (b, &k) in self.moving.iter().enumerate() {
                c[k] += corner >> b & 1;
            }
            ffp_lookup::grid::index_of(self.cx.table.axes(), &c)
        })
    }

    /// Whether every corner of the box holds a full polytope.
    fn corners_full(&self) -> bool {
        self.lower < self.cx.table.n_cells() && self.corners().all(|i| full_cell(self.cx.table, i))
    }

    /// Solve at the key of fractions `fracs` (one per moving axis) and,
    /// per pull of `pulls` (N per newton of the force norm), the blend's worst
    /// overstatement there into `over` (see [`Lp::overstatements`]), less
    /// the query's curvature correction at the key.
    fn overstatements(
        &mut self,
        fracs: &[f64],
        pulls: &[f64],
        over: &mut [f64],
    ) -> Result<(), Unbounded> {
        let cx = self.cx;
        let axes = cx.table.axes();
        let mut x = fracs.iter();
        for (k, a) in axes.iter().enumerate() {
            self.key[k] = if a.count >= 2 {
                let step = (a.hi - a.lo) / f64::from(a.count - 1);
                a.lo + (f64::from(self.idx[k]) + x.next().copied().unwrap_or(0.0)) * step
            } else {
                a.lo
            };
        }
        // A key whose blend needs a corner without a full polytope (which
        // the query refuses) is not solved; in a box whose corners are all
        // full (the simplex's corners are among them) there is none.
        let sc = cx
            .table
            .simplex_cells(&self.key)
            .map_err(|_| Unbounded::Corner)?;
        if !self.full && !sc.cells().iter().all(|&i| full_cell(cx.table, i)) {
            return Err(Unbounded::Corner);
        }
        let w = &mut *self.w;
        let cfg = cell_config(cx.spec, &mut w.ws, &self.key, cx.ground, cx.foot0)
            .ok_or(Unbounded::Sample)?;
        if w.rt.solve(&cfg, &mut w.out) != Status::Ok {
            return Err(Unbounded::Sample);
        }
        w.lp.load(cx.table, &sc, &w.out.polytope)?;
        w.lp.overstatements(&w.out.polytope, pulls, over)?;
        // What the bounds must cover is what the query's correction leaves.
        let c = cx
            .table
            .curvature_correction(&self.key)
            .map_err(|_| Unbounded::Corner)?;
        over.iter_mut().for_each(|o| *o -= c);
        Ok(())
    }
}

/// The fractions of the box's edge keys along moving axis `b` of `n`:
/// `b` at its middle, the others [`EDGE_INSET`] inside the lower faces,
/// then inside the upper ones.
fn edge_keys(b: usize, n: usize) -> [Vec<f64>; 2] {
    [EDGE_INSET, 1.0 - EDGE_INSET].map(|x| (0..n).map(|k| if k == b { 0.5 } else { x }).collect())
}

/// Per moving axis, the blend's worst overstatement at the box's two
/// edge keys along it, pulled by each of [`RELATIVE_CANDIDATES`] in an
/// evenly weighed error shape, 0 where it understated, averaged over the
/// candidates; `None` for a box with a corner or a key without a full
/// polytope.
fn edge_overstatements(at: &mut Sampler, moving: usize) -> Option<Vec<f64>> {
    if !at.full {
        return None;
    }
    let even = even_shares(moving);
    let mut out = vec![0.0; moving];
    for (b, o) in out.iter_mut().enumerate() {
        let mut worst = [0.0f64; RELATIVE_CANDIDATES.len()];
        for fracs in edge_keys(b, moving) {
            let psi = ffp_lookup::grid::error_shape(&fracs, &even);
            let pulls = RELATIVE_CANDIDATES.map(|r| r * psi);
            let mut over = [0.0; RELATIVE_CANDIDATES.len()];
            at.overstatements(&fracs, &pulls, &mut over).ok()?;
            for (w, x) in worst.iter_mut().zip(over) {
                *w = w.max(x);
            }
        }
        *o = worst.iter().sum::<f64>() / worst.len() as f64;
    }
    Some(out)
}

/// `n` equal error-shape weights (the weights of the `n` moving axes of
/// [`ffp_lookup::grid::even_weights`]).
fn even_shares(n: usize) -> Vec<f64> {
    vec![1.0 / n.max(1) as f64; n]
}

/// The error shape's weights, one per moving axis, from the boxes' edge
/// overstatements (`edge_overstatements`; an empty entry: a box
/// without them): in proportion to each axis's mean over the boxes, at
/// least [`MIN_SHARE`] of an even share, summing to 1. Even when no box
/// measured any.
pub fn shape_weights(moving: usize, edges: &[Vec<f64>]) -> Vec<f64> {
    let even = even_shares(moving);
    let measured: Vec<&Vec<f64>> = edges.iter().filter(|e| e.len() == moving).collect();
    if moving == 0 || measured.is_empty() {
        return even;
    }
    let mean: Vec<f64> = (0..moving)
        .map(|b| measured.iter().map(|e| e[b].max(0.0)).sum::<f64>() / measured.len() as f64)
        .collect();
    let total: f64 = mean.iter().sum();
    if total <= 0.0 || !total.is_finite() {
        return even;
    }
    let least = MIN_SHARE / moving as f64;
    // Raise the small shares to the least and scale the others down to
    // make room, until none falls below it (at most once per axis).
    let mut w: Vec<f64> = mean.iter().map(|m| m / total).collect();
    for _ in 0..moving {
        let low: f64 = w.iter().filter(|&&x| x <= least).map(|_| least).sum();
        let high: f64 = w.iter().filter(|&&x| x > least).sum();
        if high <= 0.0 {
            return even;
        }
        let scale = (1.0 - low) / high;
        let next: Vec<f64> = w
            .iter()
            .map(|&x| if x <= least { least } else { x * scale })
            .collect();
        let done = next.iter().all(|&x| x >= least - 1e-15);
        w = next;
        if done {
            break;
        }
    }
    // Exactly 1 (the reader allows SHAPE_TOLERANCE): the last takes the rest.
    let head: f64 = w[..moving - 1].iter().sum();
    w[moving - 1] = 1.0 - head;
    w
}

/// The bounds of one box from its samples, edge keys and the face keys
/// `faces` (`face_keys` of `weights`).
fn calibrate_box(
    at: &mut Sampler,
    samples: usize,
    weights: &[f64],
    faces: &[Vec<f64>],
) -> BoxBounds {
    // A box with a corner without a full polytope is calibrated on the
    // keys whose simplex avoids that corner (the query refuses the others).
    let full = at.full;
    let n = at.moving.len();
    // Per candidate relative bound, the absolute bound it needs.
    let mut need = [0.0f64; RELATIVE_CANDIDATES.len()];
    let lower = at.lower;
    let mut keys: Vec<Vec<f64>> = (0..samples)
        .map(|s| {
            // Uniform over the box, faces included.
            (0..n)
                .map(|b| unit(lower * 1_000_003 + (s * 16 + at.moving[b]) as u64))
                .collect()
        })
        .collect();
    keys.extend((0..n).flat_map(|b| edge_keys(b, n)));
    keys.extend(faces.iter().cloned());
    let mut used = 0;
    for fracs in &keys {
        let psi = ffp_lookup::grid::error_shape(fracs, weights);
        let pulls = RELATIVE_CANDIDATES.map(|r| r * psi);
        let mut over = [0.0; RELATIVE_CANDIDATES.len()];
        match at.overstatements(fracs, &pulls, &mut over) {
            Ok(()) => used += 1,
            Err(Unbounded::Corner) if !full => continue,
            Err(e) => return Err(e),
        }
        for (e, o) in need.iter_mut().zip(over) {
            *e = e.max(o / psi);
        }
    }
    // Too few keys avoid the missing corners to stand for the box.
    if 2 * used < keys.len() {
        return Err(Unbounded::Corner);
    }
    // The pair that refuses least: a force a fraction of the way to a
    // facet at offset b is refused when the pull passes what is left, so
    // the cost is the pull relative to b, about e / b + RELATIVE_WEIGHT r,
    // averaged over the corners' facets (b at least 1 N).
    let mut inv = 0.0;
    let mut count = 0usize;
    for i in at.corners() {
        if let Some(cell) = at.cx.table.cell(i) {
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
        .map(|(&r, &e)| (r, e, RELATIVE_WEIGHT * r + e * inv))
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

    /// Load the corners of the grid simplex `sc` around a key and the
    /// exact FFP `p` there.
    fn load(
        &mut self,
        table: &Table<'_>,
        sc: &SimplexCells,
        p: &Polytope,
    ) -> Result<(), Unbounded> {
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
    /// |f| - exact margin(f)` over `f` in the exact FFP `p` (loaded by
    /// [`Lp::load`]), or the largest `blend(f) - pull |f|` if its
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
        // u >= |f| (the force norm, one row per direction), shifted by
        // u0 = |centre| + 1.
        let u0 = force_norm(&centre) + 1.0;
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
        let k = 3 + j + 1;
        let blend0: f64 = self.corners.iter().zip(&t0).map(|((w, _), t)| w * t).sum();
        let base = |pull: f64| blend0 - pull * u0;
        let exact_margin = |f: &[f64; 3], exact: &[([f64; 3], f64)]| {
            exact
                .iter()
                .map(|(n, b)| b - dot(n, f))
                .fold(f64::INFINITY, f64::min)
        };
        worst.iter_mut().for_each(|w| *w = f64::NEG_INFINITY);
        // The pulled blend's maximiser over a box of forces around the
        // centre.
        self.rows(k, false, &centre, &t0, u0, big, depth);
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
        self.rows(k, true, &centre, &t0, u0, big, depth);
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
    /// its `t_j`, `t_j >= -depth`, `d . f <= u <= u0 + big` for each
    /// direction `d` of the force norm, and either the exact FFP's facets
    /// or the force box `|f_d - centre_d| <= big`.
    #[allow(clippy::too_many_arguments)]
    fn rows(
        &mut self,
        k: usize,
        exact: bool,
        centre: &[f64; 3],
        t0: &[f64],
        u0: f64,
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
        for d in DIRECTIONS {
            // d . f - u <= 0, shifted.
            push(&mut self.a, &mut self.b, d, Some((ju, -1.0)), u0 - dot(&d));
        }
        push(&mut self.a, &mut self.b, [0.0; 3], Some((ju, 1.0)), big);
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

    /// `sum_j w_j t_j - pull u (+ n . f)`.
    fn objective(&mut self, k: usize, n: Option<&[f64; 3]>, pull: f64) {
        self.c.clear();
        self.c.resize(k, 0.0);
        if let Some(n) = n {
            self.c[..3].copy_from_slice(n);
        }
        for (jj, (w, _)) in self.corners.iter().enumerate() {
            self.c[3 + jj] = *w;
        }
        self.c[k - 1] = -pull;
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, reason = "tests")]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    /// In proportion to the boxes' mean overstatement, understatements
    /// and boxes without edges left out, raised to the least share, and
    /// summing to 1; even when nothing was measured.
    #[test]
    fn shape_weights_follow_the_edges() {
        let edges = vec![
            vec![0.1, 0.3, 0.6],
            vec![0.1, 0.3, 0.6],
            Vec::new(),
            vec![-5.0, 0.3, 0.6],
        ];
        // Means 0.2/3, 0.3, 0.6 of 0.9667; the first below 0.25 / 3.
        let w = shape_weights(3, &edges);
        let least = MIN_SHARE / 3.0;
        let rest = (1.0 - least) / 0.9;
        assert!(close(&w, &[least, 0.3 * rest, 0.6 * rest]), "{w:?}");
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        // All above the least: plain proportion.
        let w = shape_weights(2, &[vec![1.0, 3.0]]);
        assert!(close(&w, &[0.25, 0.75]), "{w:?}");
        // Nothing measured, or nothing overstated: even.
        assert!(close(&shape_weights(2, &[]), &[0.5, 0.5]));
        assert!(close(&shape_weights(2, &[vec![-1.0, 0.0]]), &[0.5, 0.5]));
        assert!(close(&shape_weights(4, &[Vec::new()]), &[0.25; 4]));
    }

    /// The edge keys: the axis at its middle, the others just inside the
    /// lower faces, then the upper ones.
    #[test]
    fn edge_keys_lie_on_the_box_edges() {
        let [lo, hi] = edge_keys(1, 3);
        assert_eq!(lo, vec![EDGE_INSET, 0.5, EDGE_INSET]);
        assert_eq!(hi, vec![1.0 - EDGE_INSET, 0.5, 1.0 - EDGE_INSET]);
    }
}

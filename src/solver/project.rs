//! The fast lifted route: the exact projection of the lift onto `f`, built
//! from support queries (Bretl and Lall's incremental projection).
//!
//! The lift `{(f, lambda) : rows, 6 equalities}` is written in coordinates
//! `z` of the solutions of its equalities (6-D for three stance legs: in
//! closed form, [`Problem::force_coordinate_rows`]; else an orthonormal
//! null space) and handed to a warm-started simplex
//! ([`crate::polytope::lp::Simplex`]). An inner approximation of
//! the FFP, a triangulated hull ([`crate::polytope::hull3::Mesh`]), grows from
//! support points: for each unconfirmed triangle the LP maximises its outward
//! normal; if nothing lies beyond the triangle's plane the plane is a facet
//! plane (confirmed), else the maximiser is added to the hull. When every
//! triangle is confirmed, the hull is the FFP. Every optimum is saved (its
//! basis and inverse, [`crate::polytope::lp::Bank`]): a triangle whose corner's saved
//! basis is already optimal along its normal is confirmed without a solve,
//! and a solve starts at a corner's basis, a few pivots from the answer. So
//! about one LP per vertex, three pivots each on the ANYmal cases.
//!
//! Lower-dimensional FFPs (two stance legs, a pinched torque box) are found
//! the same way: support queries along the normals of the span of the points
//! found so far either widen it or prove an equality; a polygon then grows
//! edge by edge, a segment from its two ends.

use super::problem::{ForceRows, Problem};
use super::warm::{Cold, Miss, Warm};
use crate::polytope::assemble::{self, Prune, Row};
use crate::polytope::hull3::{self, Mesh};
use crate::polytope::lp::{Bank, LpError, Simplex};
use crate::polytope::predicates::Sign;
use crate::polytope::{Polytope, PolytopeError, VRep, clean, hull2, linalg, reduce};
use crate::tolerance::Tolerances;

/// Support queries on the lift, answered in `f` space.
#[derive(Default)]
struct Oracle {
    lp: Simplex,
    /// `f = fmap z + f0` (3 x k, row-major).
    fmap: Vec<f64>,
    f0: [f64; 3],
    c: Vec<f64>,
    /// Every optimum found, to answer later queries without a solve.
    bank: Bank,
    /// Per saved optimum: the direction it maximises.
    dirs: Vec<[f64; 3]>,
    /// LP solves made (for tests and tuning).
    queries: usize,
}

impl Oracle {
    /// The support value and a maximiser along `u`, and the maximiser's
    /// index in the bank.
    fn support(&mut self, u: [f64; 3]) -> Result<(f64, [f64; 3], usize), PolytopeError> {
        self.objective(u);
        self.solve_objective(u)
    }

    /// [`Oracle::support`] with the objective for `u` already in `c` (set by
    /// [`Oracle::known_support`]).
    // Always inlined: its result (a tuple in a `Result`) came back through
    // memory, and the loads stalled on the stores (store forwarding).
    #[inline(always)]
    fn solve_objective(&mut self, u: [f64; 3]) -> Result<(f64, [f64; 3], usize), PolytopeError> {
        self.queries += 1;
        self.lp.maximize(&self.c).map_err(lp_error)?;
        let z = self.lp.vertex();
        let k = z.len();
        let mut f = self.f0;
        for (r, fr) in f.iter_mut().enumerate() {
            *fr += self.fmap[r * k..(r + 1) * k]
                .iter()
                .zip(z)
                .map(|(a, b)| a * b)
                .sum::<f64>();
        }
        let id = self.lp.save(&mut self.bank);
        self.dirs.push(u);
        Ok((linalg::dot3(u, f), f, id))
    }

    /// The support value along `u` if one of the saved optima `known` (with
    /// their points) is optimal for it: the solve a warm start there would
    /// make, without making it. Otherwise the saved optimum with the fewest
    /// negative multipliers, to start the solve from (fewer pivots than
    /// the first corner; figures in BENCHMARKS.md).
    fn known_support(
        &mut self,
        u: [f64; 3],
        known: &[(usize, [f64; 3])],
    ) -> Result<(f64, usize), usize> {
        self.objective(u);
        let (mut best, mut from) = ((usize::MAX, f64::NEG_INFINITY), known[0].0);
        for &(id, x) in known {
            let (count, least) = self.lp.negative_multipliers(&self.bank, id, &self.c);
            if count == 0 {
                return Ok((linalg::dot3(u, x), id));
            }
            if count < best.0 || (count == best.0 && least > best.1) {
                (best, from) = ((count, least), id);
            }
        }
        Err(from)
    }

    fn objective(&mut self, u: [f64; 3]) {
        let k = self.lp.dim();
        // Three stance legs (k = 6) as fixed-size arrays: the same sums at
        // about half the slice version's instructions (its iterator chain
        // and bounds checks; 0.7% of a cold solve, BENCHMARKS.md).
        if let (Some(c), Some(m)) = (self.c.first_chunk_mut::<6>(), self.fmap.first_chunk::<18>())
            && k == 6
        {
            for (j, c) in c.iter_mut().enumerate() {
                *c = u[0] * m[j] + u[1] * m[6 + j] + u[2] * m[12 + j];
            }
            return;
        }
        let (r0, rest) = self.fmap.split_at(k);
        let (r1, r2) = rest.split_at(k);
        for (((c, a), b), d) in self.c[..k].iter_mut().zip(r0).zip(r1).zip(&r2[..k]) {
            *c = u[0] * a + u[1] * b + u[2] * d;
        }
    }
}

fn lp_error(e: LpError) -> PolytopeError {
    match e {
        LpError::Unbounded => PolytopeError::Unbounded,
        e => PolytopeError::Numerical(format!("LP: {e:?}")),
    }
}

/// The buffers of one projection, kept per thread: repeated solves (a
/// sweep, a control loop) reuse their memory instead of allocating it again.
#[derive(Default)]
pub struct Scratch {
    oracle: Oracle,
    mesh: Mesh,
    /// Confirmed planes: unit normal, offset, and the bank index of the
    /// optimum that confirmed it.
    confirmed: Vec<([f64; 3], f64, usize)>,
    stack: Vec<usize>,
    done: Vec<bool>,
    ids: Vec<usize>,
    /// Per face: how many planes were confirmed when it was made.
    born: Vec<usize>,
    /// Per face: the point whose insertion made it (`NONE` for the start).
    apex: Vec<usize>,
    /// Per point: the range of `plane_list` naming the confirmed planes it
    /// was on when it was inserted.
    planes_of: Vec<(usize, usize)>,
    plane_list: Vec<usize>,
    /// The LP's rows and offsets in force coordinates.
    lp_rows: Vec<f64>,
    lp_offsets: Vec<f64>,
    /// The first support points and their bank indices.
    found: Vec<[f64; 3]>,
    found_ids: Vec<usize>,
    /// The facet merge's buffers, and the merged polytope before it is
    /// copied into the output.
    merge: clean::MergeBuffers,
    merge_out: Polytope,
    /// Whether the last projection merged near-coplanar facets.
    merged: bool,
    /// Whether the last projection's LPs found a feasible point of the lift
    /// (a cold projection's first support query returned).
    found_feasible: bool,
    /// The LP rows' keys ([`Problem::force_coordinate_rows_keyed`]).
    keys: Vec<u32>,
    /// Per mesh face: the bank index that confirmed its plane (`NONE`: none).
    face_cert: Vec<usize>,
    /// Whether the last projection was the full-dimensional one (whose
    /// structure a warm start can reuse).
    from_3d: bool,
    /// The last solve's structure, for a warm start.
    warm: Warm,
    /// Whether solves keep their structure and start from the last one's.
    keep_warm: bool,
    /// Whether the last solve was warm.
    warm_used: bool,
    /// Why the last solve was not warm, when it tried.
    warm_miss: Option<Miss>,
    /// The keys and weights of the rows of the last empty verdict's
    /// certificate, and its violation (see [`Scratch::empty_certificate`]).
    conflict: Vec<(u32, f64)>,
    conflict_violation: f64,
}

impl Scratch {
    /// Room for a projection of up to `rows` LP rows (in 6 coordinates)
    /// whose FFP has up to `vertices` vertices and `facets` facets:
    /// generous sizes for the mesh (every support point, dead faces
    /// included) and the bank (one saved optimum per LP solve).
    pub fn reserve(&mut self, rows: usize, vertices: usize, facets: usize) {
        let queries = 2 * (vertices + facets) + 16;
        let points = vertices + queries;
        let faces = 8 * points;
        let o = &mut self.oracle;
        o.lp.reserve(6, rows);
        o.bank.reserve(queries, 6, rows);
        o.dirs.reserve(queries);
        o.fmap.reserve(18);
        o.c.reserve(6);
        self.mesh.reserve(points, faces, facets);
        for v in [&mut self.stack, &mut self.born, &mut self.apex] {
            v.reserve(faces);
        }
        self.done.reserve(faces);
        self.ids.reserve(points);
        self.planes_of.reserve(points);
        self.plane_list.reserve(3 * points);
        self.confirmed.reserve(queries);
        self.lp_rows.reserve(6 * rows);
        self.lp_offsets.reserve(rows);
        self.found.reserve(16);
        self.found_ids.reserve(16);
        self.conflict.reserve(8);
        self.merge
            .reserve(vertices, facets, 3 * (vertices + facets));
        self.merge_out = Polytope::with_capacity(3, vertices, facets, 8);
        self.keys.reserve(rows);
        self.face_cert.reserve(faces);
        self.warm.reserve(vertices, facets);
    }
}

impl Scratch {
    /// Whether the last projection on these buffers merged near-coplanar
    /// facets.
    pub fn merged(&self) -> bool {
        self.merged
    }

    /// Whether the last projection on these buffers found a feasible point
    /// of the lift (by a cold start's support query), even if it failed
    /// later: the FFP is then not empty.
    pub fn found_feasible(&self) -> bool {
        self.found_feasible
    }

    /// Whether solves on these buffers start from the last one's structure
    /// when it still holds (off by default; see [`super::warm`]). The
    /// polytope is the cold solve's, within its tolerances, with facets in
    /// the earlier solve's order.
    pub fn set_warm_start(&mut self, on: bool) {
        self.keep_warm = on;
        self.warm.invalidate();
    }

    /// Whether the last projection on these buffers was a warm start.
    pub fn warm_used(&self) -> bool {
        self.warm_used
    }

    /// Why the last projection tried a warm start and made the cold solve.
    pub fn warm_miss(&self) -> Option<Miss> {
        self.warm_miss
    }

    /// When the last projection found the FFP empty by the simplex's phase
    /// 1 on the force-coordinate rows: its certificate's rows (keys as
    /// [`Problem::force_coordinate_rows_keyed`] gives them, with weights
    /// summing to 1) and the violation it proves (see
    /// [`crate::polytope::lp::Simplex::certified_violation`]). Empty
    /// otherwise.
    pub fn empty_certificate(&self) -> (&[(u32, f64)], f64) {
        (&self.conflict, self.conflict_violation)
    }

    /// Forget the last solve's structure: the next solve is cold.
    pub fn forget_warm(&mut self) {
        self.warm.invalidate();
    }
}

/// Run `f` on this thread's projection buffers (fresh ones for a
/// re-entrant call).
pub fn with_thread_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    SCRATCH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut scratch) => f(&mut scratch),
        Err(_) => f(&mut Scratch::default()),
    })
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// The FFP by incremental projection, merged for reporting.
pub fn solve_projection(problem: &Problem, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    let mut out = Polytope::empty(3);
    with_thread_scratch(|s| solve_projection_in(problem, tol, s, &mut out))?;
    Ok(out)
}

/// [`solve_projection`] on the caller's buffers, into `out` (reusing its
/// memory): once the buffers have grown to the problem's size, a
/// full-dimensional FFP with three stance feet is computed without heap
/// allocation, near-coplanar facets merged or not (flat FFPs, other stance
/// sets and merges of more than the buffers' room still allocate; errors
/// allocate their message). On an error
/// `out` holds no trustworthy polytope.
pub fn solve_projection_in(
    problem: &Problem,
    tol: &Tolerances,
    s: &mut Scratch,
    out: &mut Polytope,
) -> Result<(), PolytopeError> {
    s.merged = false;
    s.found_feasible = false;
    s.conflict.clear();
    s.conflict_violation = 0.0;
    s.warm_used = false;
    s.warm_miss = None;
    s.from_3d = false;
    let result = solve_lift(problem, tol, s, out);
    if result.is_err() || !s.from_3d || s.merged {
        s.warm.invalidate();
    }
    result
}

/// The lift's rows in LP coordinates `z` (force coordinates when the
/// stance feet span a triangle, else the general elimination of the
/// equalities), then the projection.
fn solve_lift(
    problem: &Problem,
    tol: &Tolerances,
    s: &mut Scratch,
    out: &mut Polytope,
) -> Result<(), PolytopeError> {
    let (normals, offsets) = (&mut s.lp_rows, &mut s.lp_offsets);
    let mut fmap = [0.0; 18];
    match problem.force_coordinate_rows_keyed(
        normals,
        offsets,
        &mut fmap,
        tol.feasibility,
        &mut s.keys,
    ) {
        ForceRows::Empty { key, violation } => {
            // A row no force moves, violated: its own certificate.
            s.conflict.push((key, 1.0));
            s.conflict_violation = violation;
            out.reset_empty(3);
            return Ok(());
        }
        ForceRows::Written => {
            // No duplicate-row pass here: rows of different feet differ in
            // their internal-force parts (they could coincide only on a
            // measure-zero set of configurations), one foot's rows only at
            // an exact singularity (two parallel Jacobian columns); the
            // LP's tie rules take a repeated row as a degenerate vertex.
            // The general path's pass shows in a solve's profile
            // (BENCHMARKS.md).
            if s.keep_warm {
                match s.warm.solve(normals, offsets, &s.keys, &fmap, tol, out) {
                    Ok(()) => {
                        s.warm_used = true;
                        s.from_3d = true;
                        // The facet pass may have shown that nothing
                        // merges (then the merge's search is skipped).
                        if !s.warm.merge_free() {
                            merge_into(out, tol, s);
                        }
                        return Ok(());
                    }
                    Err(miss) => s.warm_miss = Some(miss),
                }
            }
            let o = &mut s.oracle;
            o.fmap.clear();
            o.fmap.extend_from_slice(&fmap);
            o.f0 = [0.0; 3];
            // Taken out of the scratch for the solve, which borrows it.
            let (normals, offsets) = (std::mem::take(normals), std::mem::take(offsets));
            let result = solve_rows(6, &normals, &offsets, tol, s, out);
            (s.lp_rows, s.lp_offsets) = (normals, offsets);
            if result.is_ok() && s.keep_warm && s.from_3d && !s.merged {
                let cold = Cold {
                    mesh: &s.mesh,
                    ids: &s.ids,
                    face_cert: &s.face_cert,
                    bank: &s.oracle.bank,
                    lp: &s.oracle.lp,
                    fmap: &s.oracle.fmap,
                    dirs: &s.oracle.dirs,
                    keys: &s.keys,
                };
                s.warm.store(out, &cold);
            }
            return result;
        }
        ForceRows::NotServed => {}
    }
    let h = problem.lifted_hrep_pruned();
    let Some(red) = reduce::reduce(&h, tol)? else {
        out.reset_empty(3);
        return Ok(());
    };
    let k = red.basis.ncols();
    let f0 = [red.x0[0], red.x0[1], red.x0[2]];
    if k == 0 {
        let p = VRep::from_points(3, [f0]);
        out.copy_from(&assemble::assemble(&p, &[], &[Vec::new()], no_prune(), tol));
        return Ok(());
    }
    let o = &mut s.oracle;
    let basis = &red.basis;
    o.fmap.clear();
    o.fmap
        .extend((0..3).flat_map(|r| (0..k).map(move |j| basis[(r, j)])));
    o.f0 = f0;
    let result = solve_rows(k, &red.normals, &red.offsets, tol, s, out);
    // An empty verdict's certificate rows named through the reduction's
    // sources, only when there is one (the keys cost a pass over the
    // pruned rows).
    let cert = s.oracle.lp.certificate();
    if result.is_ok() && out.is_empty() && !cert.is_empty() {
        let lifted = problem.lifted_pruned_keys();
        s.conflict
            .extend(cert.iter().map(|&(i, w)| (lifted[red.source[i]], w)));
        s.conflict_violation = s.oracle.lp.certified_violation();
    }
    result
}

/// The projection of `{z in R^k : normals z <= offsets}` under the map the
/// oracle holds (`fmap`, `f0`).
fn solve_rows(
    k: usize,
    normals: &[f64],
    offsets: &[f64],
    tol: &Tolerances,
    s: &mut Scratch,
    out: &mut Polytope,
) -> Result<(), PolytopeError> {
    let o = &mut s.oracle;
    o.lp.tol = *tol;
    o.c.clear();
    o.c.resize(k, 0.0);
    o.bank.clear();
    o.dirs.clear();
    o.queries = 0;
    let scale = offsets.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    // The first vertex up the first query's objective (see `project`).
    let u = FIRST_QUERIES[0];
    for (j, c) in o.c.iter_mut().enumerate() {
        *c = (0..3).map(|r| u[r] * o.fmap[r * k + j]).sum();
    }
    match o
        .lp
        .start_towards(k, normals, offsets, 1e4 * scale, Some(&o.c))
    {
        Ok(()) => {}
        Err(LpError::Infeasible) => {
            // Named by the force-coordinate rows' keys (the general
            // elimination's rows are named by `solve_lift`).
            if s.keys.len() == offsets.len() {
                let keys = &s.keys;
                s.conflict
                    .extend(o.lp.certificate().iter().map(|&(i, w)| (keys[i], w)));
                s.conflict_violation = o.lp.certified_violation();
            }
            out.reset_empty(3);
            return Ok(());
        }
        Err(e) => return Err(lp_error(e)),
    }
    project(s, scale, tol, out)?;
    merge_into(out, tol, s);
    Ok(())
}

/// Near-coplanar facets merged for reporting, copied into `out` when any
/// merge, so that `out` keeps its memory for the next solve.
fn merge_into(out: &mut Polytope, tol: &Tolerances, s: &mut Scratch) {
    if clean::merged_into(out, tol, &mut s.merge, &mut s.merge_out) {
        out.copy_from(&s.merge_out);
        s.merged = true;
    }
}

fn no_prune() -> Prune {
    Prune {
        points: false,
        rows: false,
        full: false,
    }
}

/// Four directions of a regular tetrahedron: four support points are
/// enough to start a 3-D hull (six axis queries cost more pivots;
/// BENCHMARKS.md).
const FIRST_QUERIES: [[f64; 3]; 4] = {
    const S3: f64 = 0.577_350_269_189_625_8;
    [[S3, S3, S3], [S3, -S3, -S3], [-S3, S3, -S3], [-S3, -S3, S3]]
};

/// Points found so far and the affine hull they span, widened by support
/// queries along its normals until it is the FFP's affine hull.
fn project(
    s: &mut Scratch,
    scale: f64,
    tol: &Tolerances,
    out: &mut Polytope,
) -> Result<(), PolytopeError> {
    // Taken out of the scratch for the projection, which borrows it.
    let (mut pts, mut ids) = (
        std::mem::take(&mut s.found),
        std::mem::take(&mut s.found_ids),
    );
    pts.clear();
    ids.clear();
    let result = project_from(s, &mut pts, &mut ids, scale, tol, out);
    (s.found, s.found_ids) = (pts, ids);
    result
}

/// [`project`] with the first support points' buffers.
fn project_from(
    s: &mut Scratch,
    pts: &mut Vec<[f64; 3]>,
    ids: &mut Vec<usize>,
    scale: f64,
    tol: &Tolerances,
    out: &mut Polytope,
) -> Result<(), PolytopeError> {
    let o = &mut s.oracle;
    for u in FIRST_QUERIES {
        let (_, x, id) = o.support(u)?;
        pts.push(x);
        ids.push(id);
    }
    s.found_feasible = true;
    let o = &mut s.oracle;
    // A query beyond the current span by more than this widens it.
    let fscale = pts
        .iter()
        .flatten()
        .fold(1.0f64, |m, x| m.max(x.abs()))
        .max(scale.min(1e6));
    let conf = tol.lp_slack() * fscale * 10.0;
    // Four points that are far from coplanar (normalised volume 1e-6, a
    // thousand times the rank tolerance) span 3-D: no SVD needed. When the
    // tetrahedron's queries met in few points (two along one vertex, say),
    // the normal of their largest triangle, both ways, usually finds the
    // depth they missed, still without the SVD (which allocates).
    for _ in 0..3 {
        if spread_tetrahedron(pts) {
            return project_3d(s, pts, ids, conf, tol, out);
        }
        let (dirs, count) = missing_directions(pts);
        for &d in &dirs[..count] {
            for u in [d, d.map(|x| -x)] {
                let (_, x, id) = o.support(u)?;
                pts.push(x);
                ids.push(id);
            }
        }
    }
    if spread_tetrahedron(pts) {
        return project_3d(s, pts, ids, conf, tol, out);
    }
    let hull = loop {
        let hull = linalg::affine_hull3(pts, tol).unwrap_or_else(|| {
            let flat: Vec<f64> = pts.iter().flatten().copied().collect();
            linalg::Hull3::from_general(&linalg::affine_hull(&flat, 3, tol))
        });
        if hull.dim == 3 {
            break hull;
        }
        let mut widened = false;
        for &w in &hull.normals[..hull.n_normals] {
            let base = linalg::dot3(w, hull.origin);
            for s in [1.0, -1.0] {
                let u = [s * w[0], s * w[1], s * w[2]];
                let (v, x, id) = o.support(u)?;
                if v > s * base + conf {
                    pts.push(x);
                    ids.push(id);
                    widened = true;
                }
            }
        }
        if !widened {
            break hull;
        }
    };
    match hull.dim {
        3 => project_3d(s, pts, ids, conf, tol, out),
        2 => {
            let (e1, e2) = (hull.basis[0], hull.basis[1]);
            out.copy_from(&project_2d(o, pts.clone(), e1, e2, hull.origin, conf, tol)?);
            Ok(())
        }
        _ => {
            // A segment or a point: its extreme points along the span.
            let mut ends = Vec::new();
            if hull.dim == 1 {
                let e = hull.basis[0];
                ends.push(o.support(e)?.1);
                ends.push(o.support([-e[0], -e[1], -e[2]])?.1);
            } else {
                ends.push(pts[0]);
            }
            let v = VRep::from_points(3, ends.iter().map(|p| &p[..]));
            out.copy_from(&crate::polytope::convert::v_to_h(&v, tol)?);
            Ok(())
        }
    }
}

/// Whether four points are a well-shaped tetrahedron: volume over the cube
/// of the longest edge from the first point above 1e-6. (Over the product
/// of the three edges, a second point within rounding of the first, whose
/// tiny edge points anywhere, passed; the hull then merged the two and had
/// three points left.)
fn well_spread(p: &[[f64; 3]]) -> bool {
    let e = [
        linalg::sub3(p[1], p[0]),
        linalg::sub3(p[2], p[0]),
        linalg::sub3(p[3], p[0]),
    ];
    let vol = linalg::dot3(linalg::cross3(e[0], e[1]), e[2]).abs();
    let longest = e
        .iter()
        .map(|x| linalg::dot3(*x, *x))
        .fold(0.0f64, f64::max)
        .sqrt();
    longest > 0.0 && vol > 1e-6 * longest * longest * longest
}

/// Whether some four of the points are a well-shaped tetrahedron
/// ([`well_spread`]), chosen as the mesh chooses its first one.
fn spread_tetrahedron(p: &[[f64; 3]]) -> bool {
    if p.len() == 4 {
        return well_spread(p);
    }
    hull3::initial_tetrahedron(p).is_some_and(|t| well_spread(&t.map(|i| p[i])))
}

/// Unit directions the points do not yet span, found without an SVD:
/// the three axes when they all coincide, two normals of their line when
/// they are collinear, the normal of their widest triangle otherwise
/// (relative thresholds 1e-9 of their extent).
fn missing_directions(p: &[[f64; 3]]) -> ([[f64; 3]; 3], usize) {
    let axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let a = p[0];
    let norm2 = |v: [f64; 3]| linalg::dot3(v, v);
    let far = |key: &dyn Fn([f64; 3]) -> f64| {
        p.iter()
            .copied()
            .map(|x| (key(x), x))
            .fold((0.0f64, a), |m, c| if c.0 > m.0 { c } else { m })
    };
    let (d2, b) = far(&|x| norm2(linalg::sub3(x, a)));
    let extent = p.iter().flatten().fold(1e-300f64, |m, x| m.max(x.abs()));
    if d2.sqrt() <= 1e-9 * extent {
        return (axes, 3);
    }
    let line = linalg::sub3(b, a);
    let (c2, c) = far(&|x| norm2(linalg::cross3(line, linalg::sub3(x, a))));
    let unit = |v: [f64; 3]| {
        let inv = 1.0 / norm2(v).sqrt();
        v.map(|x| x * inv)
    };
    if c2.sqrt() <= 1e-9 * extent * d2.sqrt() {
        // Two normals of the line: against the axis least along it.
        let l = unit(line);
        let least = (0..3)
            .min_by(|&i, &j| l[i].abs().total_cmp(&l[j].abs()))
            .unwrap_or(0);
        let n1 = unit(linalg::cross3(l, axes[least]));
        let n2 = linalg::cross3(l, n1);
        return ([n1, n2, [0.0; 3]], 2);
    }
    let n = unit(linalg::cross3(line, linalg::sub3(c, a)));
    ([n, [0.0; 3], [0.0; 3]], 1)
}

/// Whether `a` and `b` agree within `eps` in every coordinate.
fn close(a: &[f64; 3], b: &[f64; 3], eps: f64) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() <= eps)
}

/// The mesh of the first support points (`found`, their bank indices
/// `found_ids`; points within `conf` of an earlier one dropped): the exact
/// predicates' grid set, a first tetrahedron, the other points inserted
/// where they are outside.
fn start_mesh(
    mesh: &mut Mesh,
    ids: &mut Vec<usize>,
    found: &[[f64; 3]],
    found_ids: &[usize],
    conf: f64,
) -> Result<(), PolytopeError> {
    mesh.clear();
    // The bank index of each mesh point's optimum.
    ids.clear();
    for (&x, &id) in found.iter().zip(found_ids) {
        if !mesh.p.iter().any(|p| close(p, &x, conf)) {
            mesh.push_point(x);
            ids.push(id);
        }
    }
    // The exact orientation tests see the points on a grid of 2^60 steps
    // over eight times their extent (points of that size are unchanged,
    // small coordinates move by ~1e-17 of it), where nearly coplanar tests
    // (every new vertex lies on facet planes found before) run in integers
    // (see `Mesh::set_grid`); points beyond the grid take the adaptive test.
    let extent = mesh.p.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    if extent > 0.0 && extent.is_finite() {
        let e = (extent * 8.0).log2().ceil() as i32;
        mesh.set_grid(2f64.powi(60 - e));
    }
    let Some(t) = hull3::initial_tetrahedron(mesh.predicate_points()) else {
        return Err(PolytopeError::Numerical(
            "no tetrahedron among support points".into(),
        ));
    };
    mesh.tetrahedron(t);
    // The other starting points, inserted where they are outside.
    for q in 0..mesh.p.len() {
        if t.contains(&q) {
            continue;
        }
        if let Some(f) = (0..mesh.faces.len())
            .find(|&f| mesh.faces[f].alive && mesh.orient(f, q) == Sign::Positive)
        {
            mesh.insert(q, f);
        }
    }
    Ok(())
}

/// The full-dimensional case: grow a triangulated hull until every triangle
/// lies on a confirmed facet plane.
fn project_3d(
    s: &mut Scratch,
    found: &[[f64; 3]],
    found_ids: &[usize],
    conf: f64,
    tol: &Tolerances,
    out: &mut Polytope,
) -> Result<(), PolytopeError> {
    let Scratch {
        oracle: o,
        mesh,
        confirmed,
        stack,
        done,
        ids,
        born,
        apex,
        planes_of,
        plane_list,
        face_cert,
        from_3d,
        ..
    } = s;
    start_mesh(mesh, ids, found, found_ids, conf)?;
    confirmed.clear();
    face_cert.clear();
    face_cert.resize(mesh.faces.len(), hull3::NONE);
    stack.clear();
    stack.extend((0..mesh.faces.len()).filter(|&f| mesh.faces[f].alive));
    done.clear();
    done.resize(mesh.faces.len(), false);
    born.clear();
    born.resize(mesh.faces.len(), 0);
    apex.clear();
    apex.resize(mesh.faces.len(), hull3::NONE);
    planes_of.clear();
    planes_of.resize(mesh.p.len(), (0, 0));
    plane_list.clear();
    let limit = 20_000;
    while let Some(f) = stack.pop() {
        if !mesh.faces[f].alive || done[f] {
            continue;
        }
        let face = &mesh.faces[f];
        // On a confirmed plane already? Planes confirmed before the face
        // was made can hold it only if they hold its apex (the point whose
        // insertion made it), so only those and the later ones are tried.
        let on = |c: usize| {
            let (n, b, _) = confirmed[c];
            face.v
                .iter()
                .all(|&x| (linalg::dot3(n, mesh.p[x]) - b).abs() <= conf)
        };
        let (of_apex, later) = match apex[f] {
            hull3::NONE => (&plane_list[0..0], 0),
            q => (&plane_list[planes_of[q].0..planes_of[q].1], born[f]),
        };
        if let Some(c) = of_apex
            .iter()
            .copied()
            .find(|&c| on(c))
            .or_else(|| (later..confirmed.len()).find(|&c| on(c)))
        {
            face_cert[f] = confirmed[c].2;
            done[f] = true;
            continue;
        }
        // The unit plane, only now (its square root and division were a
        // sixth of this loop's own time).
        let inv = 1.0 / linalg::dot3(face.n, face.n).sqrt();
        let un = face.n.map(|x| x * inv);
        let off = face.off * inv;
        // A corner's optimum that stays optimal along the normal gives the
        // support value without a solve.
        let known = face.v.map(|x| (ids[x], mesh.p[x]));
        let from = match o.known_support(un, &known) {
            Ok((value, id)) if value <= off + conf => {
                confirmed.push((un, value, id));
                face_cert[f] = id;
                done[f] = true;
                continue;
            }
            Ok(_) => known[0].0,
            Err(from) => from,
        };
        // Warm start at the corner of the triangle nearest to optimal: the
        // optimum beyond it is nearer there than at the last query's.
        o.lp.restore(&o.bank, from);
        // known_support left the objective for `un` in place.
        let (value, x, id) = o.solve_objective(un)?;
        if value <= off + conf {
            confirmed.push((un, value, id));
            face_cert[f] = id;
            done[f] = true;
            continue;
        }
        if o.queries > limit {
            return Err(PolytopeError::Numerical(
                "projection did not converge".into(),
            ));
        }
        // The same vertex of the lift reached through another basis comes
        // back a rounding error away: it is the old point, and `f` (whose
        // float plane it seemed to cross) is a sliver.
        // Every point found lies below the face's plane, so none is within
        // `conf` (per coordinate) of a point more than `sqrt(3) conf`
        // above it: the scan is needed only for points just beyond.
        if value <= off + 4.0 * conf && mesh.p.iter().any(|p| close(p, &x, conf)) {
            // The LP's optimum along the normal is this face's certificate.
            face_cert[f] = id;
            done[f] = true;
            continue;
        }
        let q = mesh.p.len();
        mesh.push_point(x);
        ids.push(id);
        // The exact hull decides where the point goes; a float normal of a
        // thin face can be off, so the seed is any face the point is above.
        let seed = if mesh.orient(f, q) == Sign::Positive {
            Some(f)
        } else {
            (0..mesh.faces.len())
                .find(|&g| mesh.faces[g].alive && mesh.orient(g, q) == Sign::Positive)
        };
        let Some(seed) = seed else {
            mesh.pop_point();
            ids.pop();
            face_cert[f] = id;
            done[f] = true;
            continue;
        };
        let from = plane_list.len();
        plane_list.extend((0..confirmed.len()).filter(|&c| {
            let (n, b, _) = confirmed[c];
            (linalg::dot3(n, x) - b).abs() <= conf
        }));
        planes_of.push((from, plane_list.len()));
        let new = mesh.insert(q, seed);
        done.resize(mesh.faces.len(), false);
        face_cert.resize(mesh.faces.len(), hull3::NONE);
        born.resize(mesh.faces.len(), confirmed.len());
        apex.resize(mesh.faces.len(), q);
        stack.extend(new);
    }
    mesh.polytope_into(conf, tol, out)?;
    *from_3d = true;
    Ok(())
}

/// The flat case with a 2-D affine hull: a polygon grown edge by edge in the
/// plane's coordinates.
fn project_2d(
    o: &mut Oracle,
    pts: Vec<[f64; 3]>,
    e1: [f64; 3],
    e2: [f64; 3],
    org: [f64; 3],
    conf: f64,
    tol: &Tolerances,
) -> Result<Polytope, PolytopeError> {
    let to2 = |p: &[f64; 3]| {
        let d = linalg::sub3(*p, org);
        [linalg::dot3(d, e1), linalg::dot3(d, e2)]
    };
    // Outward in-plane unit normal of the ring edge from point i to point j.
    let edge_normal = |i: usize, j: usize, all: &[[f64; 3]]| {
        let (pi, pj) = (to2(&all[i]), to2(&all[j]));
        let (dx, dy) = (pj[0] - pi[0], pj[1] - pi[1]);
        let len = (dx * dx + dy * dy).sqrt();
        let (w1, w2) = (dy / len, -dx / len);
        [
            w1 * e1[0] + w2 * e2[0],
            w1 * e1[1] + w2 * e2[1],
            w1 * e1[2] + w2 * e2[2],
        ]
    };
    let mut all: Vec<[f64; 3]> = pts;
    let mut confirmed: Vec<(usize, usize)> = Vec::new();
    loop {
        let ring = hull2::hull2(&all.iter().map(to2).collect::<Vec<_>>());
        let mut grew = false;
        for w in 0..ring.len() {
            let (i, j) = (ring[w], ring[(w + 1) % ring.len()]);
            if confirmed.contains(&(i, j)) {
                continue;
            }
            let u = edge_normal(i, j, &all);
            let off = linalg::dot3(u, all[i]);
            let (value, x, _) = o.support(u)?;
            if value <= off + conf {
                confirmed.push((i, j));
            } else {
                all.push(x);
                grew = true;
                break;
            }
        }
        if !grew {
            // Facets: the ring's edges; vertices: the ring's points.
            let mut rows = Vec::new();
            let mut inc = vec![Vec::new(); ring.len()];
            for w in 0..ring.len() {
                let (i, j) = (ring[w], ring[(w + 1) % ring.len()]);
                let u = edge_normal(i, j, &all);
                let off = linalg::dot3(u, all[i]).max(linalg::dot3(u, all[j]));
                rows.push(Row {
                    normal: u.to_vec(),
                    offset: off,
                });
                inc[w].push(w);
                inc[(w + 1) % ring.len()].push(w);
            }
            for list in inc.iter_mut() {
                list.sort_unstable();
            }
            let v = VRep::from_points(3, ring.iter().map(|&i| &all[i][..]));
            return Ok(assemble::assemble(&v, &rows, &inc, no_prune(), tol));
        }
        if all.len() > 10_000 {
            return Err(PolytopeError::Numerical(
                "polygon projection did not converge".into(),
            ));
        }
    }
}

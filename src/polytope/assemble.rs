//! Turning raw results (candidate points, candidate rows, their incidence)
//! into a checked [`Polytope`]: pick the vertices and the facets, find the
//! affine hull, and verify the invariants cheaply.

use std::collections::HashMap;

use super::linalg::{self, AffineHull};
use super::predicates;
use super::{HRep, Polytope, VRep};
use crate::tolerance::Tolerances;

/// A candidate constraint `normal . x <= offset` (unit normal).
#[derive(Debug, Clone)]
pub struct Row {
    /// Unit normal.
    pub normal: Vec<f64>,
    /// Offset.
    pub offset: f64,
}

/// Candidate rows as [`assemble`] reads them: a slice of [`Row`]s, or the
/// rows of an [`HRep`] (flat, one allocation for all of them).
pub trait Rows {
    /// Number of rows.
    fn n_rows(&self) -> usize;
    /// Unit normal of row `i`.
    fn row_normal(&self, i: usize) -> &[f64];
    /// Offset of row `i`.
    fn row_offset(&self, i: usize) -> f64;
}

impl<T: AsRef<[Row]> + ?Sized> Rows for T {
    fn n_rows(&self) -> usize {
        self.as_ref().len()
    }
    fn row_normal(&self, i: usize) -> &[f64] {
        &self.as_ref()[i].normal
    }
    fn row_offset(&self, i: usize) -> f64 {
        self.as_ref()[i].offset
    }
}

impl Rows for HRep {
    fn n_rows(&self) -> usize {
        self.len()
    }
    fn row_normal(&self, i: usize) -> &[f64] {
        self.normal(i)
    }
    fn row_offset(&self, i: usize) -> f64 {
        self.offset(i)
    }
}

/// Which candidates to prune.
#[derive(Debug, Clone, Copy)]
pub struct Prune {
    /// Drop points that are not vertices (in a face's relative interior, or duplicates).
    pub points: bool,
    /// Drop rows that are not facets (redundant, implicit equalities, duplicates).
    pub rows: bool,
    /// The caller knows the points span the whole space (skips the SVD
    /// that finds the affine hull).
    pub full: bool,
}

/// Lists of indices in one flat array (compressed rows): the transposes of
/// incidence lists, built without one allocation per list.
struct Csr {
    start: Vec<usize>,
    items: Vec<usize>,
}

impl Csr {
    /// The transpose of `lists` (list `i` names columns `< ncols`; larger
    /// entries are ignored): row `c` holds the `i` whose list names `c`,
    /// in increasing order.
    fn transpose<L: AsRef<[usize]>>(lists: &[L], ncols: usize) -> Csr {
        let mut start = vec![0usize; ncols + 1];
        for l in lists {
            for &c in l.as_ref() {
                if c < ncols {
                    start[c + 1] += 1;
                }
            }
        }
        for c in 0..ncols {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut items = vec![0usize; start[ncols]];
        for (i, l) in lists.iter().enumerate() {
            for &c in l.as_ref() {
                if c < ncols {
                    items[fill[c]] = i;
                    fill[c] += 1;
                }
            }
        }
        Csr { start, items }
    }

    fn row(&self, c: usize) -> &[usize] {
        &self.items[self.start[c]..self.start[c + 1]]
    }

    fn rows(&self) -> impl Iterator<Item = &[usize]> + '_ {
        (0..self.start.len() - 1).map(|c| self.row(c))
    }
}

/// Affine rank (dimension of the affine hull) of the selected points,
/// counted up to `limit` (the search stops there).
pub(crate) fn affine_rank(
    pts: &VRep,
    sel: &[usize],
    scale: f64,
    limit: usize,
    tol: &Tolerances,
) -> usize {
    if sel.len() <= 1 {
        return 0;
    }
    let d = pts.dim();
    let p0 = pts.point(sel[0]);
    if d == 3 {
        return affine_rank_3d(pts, sel, scale, limit, tol.rank.max(1e-12) * 100.0);
    }
    let t = Tolerances {
        rank: tol.rank.max(1e-12) * 100.0,
        ..*tol
    };
    // Differences over the scale, by a multiplication (a division per
    // coordinate was the slowest part of the facet checks); only the rank
    // decision, relative to `t`, depends on the scale.
    let inv = 1.0 / scale;
    if d <= SMALL_RANK_DIM {
        return affine_rank_small(pts, sel, inv, limit.min(d), &t);
    }
    let mut diffs: Vec<f64> = Vec::with_capacity((sel.len() - 1) * d);
    for &i in &sel[1..] {
        diffs.extend(pts.point(i).iter().zip(p0).map(|(a, b)| (a - b) * inv));
    }
    linalg::independent_rows(&diffs, d, 0..sel.len() - 1, limit.min(d), &t).len()
}

/// Largest dimension [`affine_rank_small`] handles (the FFP lifts have 12).
const SMALL_RANK_DIM: usize = 16;

/// [`linalg::independent_rows`] on the differences `(p_i - p_0) inv`, the
/// same operations in the same order, on stack buffers: the
/// facet checks of a 12-D enumeration make ~30 calls, and the five
/// allocations each cost more than the arithmetic.
fn affine_rank_small(pts: &VRep, sel: &[usize], inv: f64, limit: usize, t: &Tolerances) -> usize {
    const N: usize = SMALL_RANK_DIM;
    let d = pts.dim();
    let p0 = pts.point(sel[0]);
    let mut basis = [[0.0f64; N]; N];
    let mut pivots = [0usize; N];
    let mut inv_pivots = [0.0f64; N];
    let mut found = 0;
    let mut r = [0.0f64; N];
    for &i in &sel[1..] {
        if found == limit {
            break;
        }
        let r = &mut r[..d];
        for ((x, a), b) in r.iter_mut().zip(pts.point(i)).zip(p0) {
            *x = (a - b) * inv;
        }
        let row_scale = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for ((b, &p), &ip) in basis[..found]
            .iter()
            .zip(&pivots[..found])
            .zip(&inv_pivots[..found])
        {
            let f = r[p] * ip;
            if f != 0.0 {
                for (x, y) in r.iter_mut().zip(&b[..d]) {
                    *x -= f * y;
                }
            }
        }
        let (p, m) = r.iter().enumerate().fold((0, 0.0f64), |acc, (j, x)| {
            if x.abs() > acc.1 { (j, x.abs()) } else { acc }
        });
        if row_scale > 0.0 && predicates::is_pivot(&r[p], row_scale, t) && m > 0.0 {
            basis[found][..d].copy_from_slice(r);
            pivots[found] = p;
            inv_pivots[found] = 1.0 / r[p];
            found += 1;
        }
    }
    found
}
fn affine_rank_3d(pts: &VRep, sel: &[usize], scale: f64, limit: usize, t: f64) -> usize {
    use super::linalg::{cross3, dot3};
    let flat = pts.flat();
    let at = |i: usize| -> [f64; 3] {
        let p = &flat[3 * i..3 * i + 3];
        [p[0], p[1], p[2]]
    };
    let p0 = at(sel[0]);
    // Differences over the scale (a multiplication: only the rank
    // decision, relative to `t`, depends on it).
    let inv = 1.0 / scale;
    let diff = |i: usize| {
        let p = at(i);
        [
            (p[0] - p0[0]) * inv,
            (p[1] - p0[1]) * inv,
            (p[2] - p0[2]) * inv,
        ]
    };
    // The farthest point from the first.
    let (mut d1, mut l1) = ([0.0; 3], 0.0f64);
    for &i in &sel[1..] {
        let x = diff(i);
        let l = dot3(x, x);
        if l > l1 {
            (d1, l1) = (x, l);
        }
    }
    let l1 = l1.sqrt();
    if l1 <= t || limit < 2 {
        return usize::from(l1 > t);
    }
    // The largest triangle with that edge.
    let (mut n, mut area) = ([0.0; 3], 0.0f64);
    for &i in &sel[1..] {
        let c = cross3(d1, diff(i));
        let a = dot3(c, c);
        if a > area {
            (n, area) = (c, a);
        }
    }
    let area = area.sqrt();
    if area <= t * l1 {
        return 1;
    }
    if limit < 3 {
        return 2;
    }
    let vol = sel[1..]
        .iter()
        .map(|&i| dot3(n, diff(i)).abs())
        .fold(0.0f64, f64::max);
    if vol <= t * area { 2 } else { 3 }
}

/// Rank of the selected rows' normals projected on the hull directions.
fn normal_rank<R: Rows + ?Sized>(
    rows: &R,
    sel: &[usize],
    hull: &AffineHull,
    tol: &Tolerances,
) -> usize {
    let r = hull.dim();
    if r == 0 {
        return 0;
    }
    let proj: Vec<f64> = sel
        .iter()
        .flat_map(|&i| {
            let n = nalgebra::DVector::from_column_slice(rows.row_normal(i));
            (hull.basis.transpose() * n)
                .iter()
                .copied()
                .collect::<Vec<_>>()
        })
        .collect();
    let t = Tolerances {
        rank: tol.rank.max(1e-12) * 100.0,
        ..*tol
    };
    linalg::independent_rows(&proj, r, 0..sel.len(), r, &t).len()
}

/// Build a polytope from candidates. `inc[p]` is the set of rows point `p`
/// lies on. The hull of the kept points must be the polytope; the kept rows
/// must describe it (callers guarantee this, the checks below confirm it).
pub fn assemble<R: Rows + ?Sized, L: AsRef<[usize]>>(
    pts: &VRep,
    rows: &R,
    inc: &[L],
    prune: Prune,
    tol: &Tolerances,
) -> Result<Polytope, String> {
    let d = pts.dim();
    if pts.is_empty() {
        return Ok(Polytope::empty(d));
    }
    let hull = if prune.full {
        linalg::AffineHull {
            origin: pts.point(0).to_vec(),
            basis: nalgebra::DMatrix::identity(d, d),
            normals: nalgebra::DMatrix::zeros(d, 0),
        }
    } else {
        linalg::affine_hull(pts.flat(), d, tol)
    };
    assemble_in(pts, None, rows, inc, prune, hull, tol)
}

/// [`assemble`] when the caller knows the points' affine hull (an
/// enumeration in the null space of its equalities, no implicit equality
/// among its rows): no SVD. `coords`, when given, are the points in the
/// hull's coordinates (`N^T (x - origin)`, same order): the facet rank
/// tests then run there, on r entries instead of d (`N` is orthonormal,
/// so the differences have the same lengths and the decisions are those
/// in `R^d`).
pub fn assemble_in<R: Rows + ?Sized, L: AsRef<[usize]>>(
    pts: &VRep,
    coords: Option<&VRep>,
    rows: &R,
    inc: &[L],
    prune: Prune,
    hull: AffineHull,
    tol: &Tolerances,
) -> Result<Polytope, String> {
    let d = pts.dim();
    if pts.is_empty() {
        return Ok(Polytope::empty(d));
    }
    let scale = pts.flat().iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let r = hull.dim();

    // Vertices.
    let mut keep_pts: Vec<usize> = Vec::new();
    if r == 0 {
        keep_pts.push(0);
    } else if prune.points {
        let mut seen: HashMap<&[usize], usize> = HashMap::new();
        for (p, z) in inc.iter().map(AsRef::as_ref).enumerate() {
            if z.len() < r || normal_rank(rows, z, &hull, tol) < r {
                continue;
            }
            if seen.insert(z, p).is_none() {
                keep_pts.push(p);
            }
        }
    } else {
        keep_pts = (0..pts.len()).collect();
    }
    let nv = keep_pts.len();
    let v = VRep::from_points(d, keep_pts.iter().map(|&p| pts.point(p)));
    let in_hull = coords.map(|c| VRep::from_points(c.dim(), keep_pts.iter().map(|&p| c.point(p))));
    let rank_pts = in_hull.as_ref().unwrap_or(&v);

    // Per row, the kept vertices on it.
    let kept_inc: Vec<&[usize]> = keep_pts.iter().map(|&p| inc[p].as_ref()).collect();
    let on_row = Csr::transpose(&kept_inc, rows.n_rows());
    let mut keep_rows: Vec<usize> = Vec::new();
    if r > 0 {
        let mut seen: HashMap<&[usize], usize> = HashMap::new();
        for (i, verts) in on_row.rows().enumerate() {
            if prune.rows {
                if verts.len() < r || verts.len() == nv {
                    continue; // redundant, or tight everywhere (an implicit equality)
                }
                if affine_rank(rank_pts, verts, scale, r - 1, tol) + 1 < r {
                    continue;
                }
                if seen.insert(verts, i).is_some() {
                    continue;
                }
            }
            keep_rows.push(i);
        }
    }

    // Facets in the affine hull's terms; equalities from the hull.
    let mut h = HRep::with_capacity(d, keep_rows.len(), hull.normals.ncols());
    // Scratch for the projection of a normal onto the hull directions
    // (N^T a, then N N^T a), column slices of the column-major basis.
    let basis = hull.basis.as_slice();
    let mut coef = vec![0.0; r];
    let mut ap = vec![0.0; d];
    // Rows constant on the hull (normal orthogonal to it) hold no facet;
    // they leave `keep_rows` too, so the incidence numbering follows `h`.
    let mut facet_rows = Vec::with_capacity(keep_rows.len());
    for &i in &keep_rows {
        let (a, offset) = (rows.row_normal(i), rows.row_offset(i));
        if r == d {
            h.push(a, offset);
            facet_rows.push(i);
        } else {
            // Project the normal onto the hull directions: for x in the hull,
            // a . x = a_p . x + (a - a_p) . x0.
            for (c, col) in coef.iter_mut().zip(basis.chunks_exact(d)) {
                *c = linalg::dot(col, a);
            }
            ap.fill(0.0);
            for (&c, col) in coef.iter().zip(basis.chunks_exact(d)) {
                for (x, y) in ap.iter_mut().zip(col) {
                    *x += c * y;
                }
            }
            let norm = linalg::dot(&ap, &ap).sqrt();
            if norm < 1e-12 {
                continue;
            }
            let off = offset
                - a.iter()
                    .zip(&ap)
                    .zip(&hull.origin)
                    .map(|((x, y), o)| (x - y) * o)
                    .sum::<f64>();
            let inv = 1.0 / norm;
            ap.iter_mut().for_each(|x| *x *= inv);
            h.push(&ap, off * inv);
            facet_rows.push(i);
        }
    }
    let keep_rows = facet_rows;
    for c in 0..hull.normals.ncols() {
        let n: Vec<f64> = hull.normals.column(c).iter().copied().collect();
        h.push_eq(&n, linalg::dot(&n, &hull.origin));
    }
    let mut incidence: Vec<Vec<usize>> = kept_inc
        .iter()
        .map(|z| Vec::with_capacity(z.len()))
        .collect();
    for (f, &i) in keep_rows.iter().enumerate() {
        for &k in on_row.row(i) {
            incidence[k].push(f);
        }
    }
    let poly = Polytope {
        dim: d,
        aff_dim: r as i32,
        h,
        v,
        incidence,
        exact: false,
    };
    Ok(poly)
}

/// The cheap checks every result passes: every vertex satisfies every facet,
/// equality and every extra constraint of `input`; every facet holds
/// `aff_dim` affinely independent vertices; every vertex lies on at least
/// `aff_dim` facets; in 3-D, every facet polygon meets as many other facets
/// in an edge as it has vertices (a missing facet would leave a hole).
pub fn verify(p: &Polytope, input: Option<&HRep>, tol: &Tolerances) -> Result<(), String> {
    verify_checks(p, input, tol, true)
}

/// [`verify`] for a polytope that [`assemble`] or [`assemble_in`] built
/// with row pruning: those kept only rows whose vertices have the full
/// affine rank, by the same test on the same vertex sets at the same
/// scale, so that check is not made twice (it was ~6% of a 12-D
/// enumeration).
pub fn verify_assembled(
    p: &Polytope,
    input: Option<&HRep>,
    tol: &Tolerances,
) -> Result<(), String> {
    verify_checks(p, input, tol, false)
}

fn verify_checks(
    p: &Polytope,
    input: Option<&HRep>,
    tol: &Tolerances,
    facet_rank: bool,
) -> Result<(), String> {
    if p.is_empty() {
        return Ok(());
    }
    let scale = p.scale();
    let r = p.aff_dim as usize;
    // Vertices against the result's own facets: all pairs when that is
    // cheap, else each vertex against the facets around its neighbours
    // (local convexity; the 3-D hull is exact, this is a safety net).
    let global = p.n_vertices().saturating_mul(p.n_facets()) <= 1 << 20;
    // Incidence as lists (bit sets are wide when there are many facets).
    let facets_of = &p.incidence;
    let verts_of = Csr::transpose(facets_of, p.n_facets());
    let own = if global {
        p.h.violations(&p.v)
    } else {
        Vec::new()
    };
    let of_input = input.map(|h| h.violations(&p.v));
    for (k, x) in p.v.points().enumerate() {
        let viol = if global {
            own[k]
        } else {
            let mut worst = 0.0f64;
            for &g in &facets_of[k] {
                for &w in verts_of.row(g) {
                    for &f in &facets_of[w] {
                        worst = worst.max(linalg::dot(p.h.normal(f), x) - p.h.offset(f));
                    }
                }
            }
            worst
        };
        if predicates::violates(viol, scale, tol) {
            return Err(format!(
                "vertex {k} violates the result's own facets by {viol:e}"
            ));
        }
        if let Some(of_input) = &of_input {
            let viol = of_input[k];
            if predicates::violates(viol, scale, tol) {
                return Err(format!("vertex {k} violates the input by {viol:e}"));
            }
        }
    }
    if r == 0 {
        return Ok(());
    }
    for (k, inc) in p.incidence.iter().enumerate() {
        // Incidence must be true: a vertex on a facet satisfies it with equality.
        let x = p.v.point(k);
        for &f in inc {
            let gap = (linalg::dot(p.h.normal(f), x) - p.h.offset(f)).abs();
            if predicates::violates(gap, scale, tol) {
                return Err(format!(
                    "vertex {k} is listed on facet {f} but {gap:e} away"
                ));
            }
        }
        if inc.len() < r {
            return Err(format!(
                "vertex {k} lies on {} facets, fewer than {r}",
                inc.len()
            ));
        }
    }
    let verts = verts_of;
    for (f, vs) in verts.rows().enumerate() {
        if vs.len() < r || (facet_rank && affine_rank(&p.v, vs, scale, r - 1, tol) + 1 < r) {
            return Err(format!(
                "facet {f} holds too few independent vertices ({})",
                vs.len()
            ));
        }
    }
    if r >= 4 && p.n_vertices() <= 4000 {
        // Every vertex of an r-polytope has at least r neighbours along
        // edges. A vertex lost by a wrong sign decision leaves its
        // neighbours with an edge that goes nowhere, which this sees (in
        // 3-D the edge closure below is the sharper test).
        if p.n_vertices() <= 64 && p.n_facets() <= 64 {
            vertex_degrees_one_word(facets_of, &verts, p.n_facets(), r)?;
        } else {
            vertex_degrees(
                p,
                facets_of,
                &verts,
                r,
                p.n_vertices() <= PAIRWISE_MAX_VERTICES,
            )?;
        }
    }
    if r == 3 && p.n_facets() <= 64 {
        // The same count by one-word facet sets: per facet, the facets on
        // two or more of its vertices (seen once, then twice).
        let masks: Vec<u64> = facets_of
            .iter()
            .map(|fs| fs.iter().fold(0u64, |m, &g| m | (1u64 << g)))
            .collect();
        for (f, vs) in verts.rows().enumerate() {
            let (mut once, mut twice) = (0u64, 0u64);
            for &k in vs {
                twice |= once & masks[k];
                once |= masks[k];
            }
            let edges = (twice & !(1u64 << f)).count_ones() as usize;
            if edges != vs.len() {
                return Err(format!(
                    "facet {f} has {} vertices but meets {edges} facets in an edge",
                    vs.len()
                ));
            }
        }
    } else if r == 3 {
        // Count, per facet, the facets it shares at least two vertices with.
        let mut shared = vec![0u32; p.n_facets()];
        let mut touched = Vec::new();
        for (f, vs) in verts.rows().enumerate() {
            touched.clear();
            for &k in vs {
                for &g in &facets_of[k] {
                    if g != f {
                        if shared[g] == 0 {
                            touched.push(g);
                        }
                        shared[g] += 1;
                    }
                }
            }
            let edges = touched.iter().filter(|&&g| shared[g] >= 2).count();
            for &g in &touched {
                shared[g] = 0;
            }
            if edges != vs.len() {
                return Err(format!(
                    "facet {f} has {} vertices but meets {edges} facets in an edge",
                    vs.len()
                ));
            }
        }
    }
    Ok(())
}

/// Up to this many vertices, [`vertex_degrees`] tests every pair of
/// vertices by facet bit sets instead of gathering neighbours.
const PAIRWISE_MAX_VERTICES: usize = 256;

/// Check that every vertex has at least `r` edge neighbours. Two vertices
/// are joined by an edge (decided combinatorially) when they share at least
/// `r - 1` facets and no third vertex lies on all of those. Candidates come
/// from the facets through each vertex (not from all pairs), and the count
/// stops at `r`. `on` is the transpose of `facets_of` (the vertices on each
/// facet).
fn vertex_degrees(
    p: &Polytope,
    facets_of: &[Vec<usize>],
    on: &Csr,
    r: usize,
    pairwise: bool,
) -> Result<(), String> {
    let nv = p.n_vertices();
    let nf = p.n_facets();
    let vw = nv.div_ceil(64).max(1);
    // Per facet, the vertices on it as bits (for the "no third vertex" test).
    let mut on_bits = vec![0u64; nf * vw];
    for f in 0..nf {
        for &v in on.row(f) {
            on_bits[f * vw + v / 64] |= 1 << (v % 64);
        }
    }
    // Per vertex, its facets as bits, when all pairs of vertices are few
    // enough to test directly.
    let fw = nf.div_ceil(64).max(1);
    let facet_bits = pairwise.then(|| {
        let mut bits = vec![0u64; nv * fw];
        for (v, fs) in facets_of.iter().enumerate() {
            for &f in fs {
                bits[v * fw + f / 64] |= 1 << (f % 64);
            }
        }
        bits
    });
    let mut shared = vec![0u32; nv];
    let mut touched: Vec<usize> = Vec::new();
    let mut acc = vec![0u64; vw];
    // Prefix intersections of a simple vertex's facet sets.
    let mut pre = vec![0u64; (r + 1) * vw];
    for a in 0..nv {
        let fa = &facets_of[a];
        if fa.len() == r {
            // A simple vertex: its r edges are the sets of vertices on all
            // its facets but one, each of which must hold exactly one other
            // vertex.
            // pre[t]: vertices on fa[..t]; acc: on fa[t + 1..] (running).
            pre[..vw].fill(u64::MAX);
            for (t, &f) in fa.iter().enumerate() {
                let (done, rest) = pre.split_at_mut((t + 1) * vw);
                let src = &done[t * vw..];
                let row = &on_bits[f * vw..(f + 1) * vw];
                for ((x, y), z) in rest[..vw].iter_mut().zip(src).zip(row) {
                    *x = y & z;
                }
            }
            acc.fill(u64::MAX);
            let mut degree = 0;
            for t in (0..r).rev() {
                let mut count = 0u32;
                for (x, y) in pre[t * vw..(t + 1) * vw].iter().zip(acc.iter()) {
                    count += (x & y).count_ones();
                }
                // a itself is on all of them.
                if count == 2 {
                    degree += 1;
                }
                let row = &on_bits[fa[t] * vw..(fa[t] + 1) * vw];
                for (x, y) in acc.iter_mut().zip(row) {
                    *x &= y;
                }
            }
            if degree < r {
                return Err(format!("vertex {a} has {degree} edges, fewer than {r}"));
            }
            continue;
        }
        if let Some(bits) = &facet_bits {
            // Few vertices: every other vertex is a candidate, its shared
            // facets one AND away (cheaper than gathering neighbours).
            let fa_bits = &bits[a * fw..(a + 1) * fw];
            let mut degree = 0;
            for b in 0..nv {
                if degree >= r {
                    break;
                }
                if b == a {
                    continue;
                }
                let fb_bits = &bits[b * fw..(b + 1) * fw];
                let common: u32 = fa_bits
                    .iter()
                    .zip(fb_bits)
                    .map(|(x, y)| (x & y).count_ones())
                    .sum();
                if (common as usize) < r - 1 {
                    continue;
                }
                acc.fill(u64::MAX);
                for (wi, (x, y)) in fa_bits.iter().zip(fb_bits).enumerate() {
                    let mut w = x & y;
                    while w != 0 {
                        let f = wi * 64 + w.trailing_zeros() as usize;
                        w &= w - 1;
                        for (o, q) in acc.iter_mut().zip(&on_bits[f * vw..(f + 1) * vw]) {
                            *o &= q;
                        }
                    }
                }
                acc[a / 64] &= !(1 << (a % 64));
                acc[b / 64] &= !(1 << (b % 64));
                if acc.iter().all(|&w| w == 0) {
                    degree += 1;
                }
            }
            if degree < r {
                return Err(format!("vertex {a} has {degree} edges, fewer than {r}"));
            }
            continue;
        }
        touched.clear();
        for &f in &facets_of[a] {
            for &b in on.row(f) {
                if b != a {
                    if shared[b] == 0 {
                        touched.push(b);
                    }
                    shared[b] += 1;
                }
            }
        }
        let mut degree = 0;
        for &b in &touched {
            if degree >= r || (shared[b] as usize) < r - 1 {
                continue;
            }
            acc.iter_mut().for_each(|w| *w = u64::MAX);
            // The facets a and b share (both lists are sorted).
            let (fa, fb) = (&facets_of[a], &facets_of[b]);
            let (mut i, mut j) = (0, 0);
            while i < fa.len() && j < fb.len() {
                match fa[i].cmp(&fb[j]) {
                    std::cmp::Ordering::Less => i += 1,
                    std::cmp::Ordering::Greater => j += 1,
                    std::cmp::Ordering::Equal => {
                        let f = fa[i];
                        for (w, o) in acc.iter_mut().zip(&on_bits[f * vw..(f + 1) * vw]) {
                            *w &= o;
                        }
                        i += 1;
                        j += 1;
                    }
                }
            }
            acc[a / 64] &= !(1 << (a % 64));
            acc[b / 64] &= !(1 << (b % 64));
            if acc.iter().all(|&w| w == 0) {
                degree += 1;
            }
        }
        for &b in &touched {
            shared[b] = 0;
        }
        if degree < r {
            return Err(format!("vertex {a} has {degree} edges, fewer than {r}"));
        }
    }
    Ok(())
}

/// [`vertex_degrees`] (pairwise) for at most 64 vertices and 64 facets:
/// every vertex and facet set is one word in a register (the 12-D FFP lifts
/// have ~50 vertices and ~15 facets; the general path's slices of one word
/// cost more than the bit operations).
fn vertex_degrees_one_word(
    facets_of: &[Vec<usize>],
    on: &Csr,
    nf: usize,
    r: usize,
) -> Result<(), String> {
    const W: usize = 64;
    let nv = facets_of.len();
    debug_assert!(nv <= W && nf <= W);
    let mut on_bits = [0u64; W];
    for (f, word) in on_bits.iter_mut().enumerate().take(nf) {
        for &v in on.row(f) {
            *word |= 1 << v;
        }
    }
    let mut bits = [0u64; W];
    for (word, fs) in bits.iter_mut().zip(facets_of) {
        for &f in fs {
            *word |= 1 << f;
        }
    }
    for a in 0..nv {
        let fa = &facets_of[a];
        let mut degree = 0;
        if fa.len() == r {
            // A simple vertex: its r edges are the vertex sets on all its
            // facets but one, each holding exactly one other vertex.
            let mut pre = [u64::MAX; W + 1];
            for (t, &f) in fa.iter().enumerate() {
                pre[t + 1] = pre[t] & on_bits[f];
            }
            let mut suffix = u64::MAX;
            for t in (0..r).rev() {
                // a itself is on all of them.
                if (pre[t] & suffix).count_ones() == 2 {
                    degree += 1;
                }
                suffix &= on_bits[fa[t]];
            }
        } else {
            let not_a = !(1u64 << a);
            for b in 0..nv {
                if degree >= r {
                    break;
                }
                if b == a {
                    continue;
                }
                let mut common = bits[a] & bits[b];
                if (common.count_ones() as usize) < r - 1 {
                    continue;
                }
                let mut acc = not_a & !(1u64 << b);
                while common != 0 && acc != 0 {
                    acc &= on_bits[common.trailing_zeros() as usize];
                    common &= common - 1;
                }
                if acc == 0 {
                    degree += 1;
                }
            }
        }
        if degree < r {
            return Err(format!("vertex {a} has {degree} edges, fewer than {r}"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::polytope::test_rng as rng;

    #[test]
    fn stack_affine_rank_equals_the_generic_one() {
        let tol = Tolerances::default();
        let mut seed = 7;
        for d in [2usize, 4, 6, 9, 12, 16] {
            for rank in 0..=d {
                // Points x0 + B c with B of `rank` random columns: affine
                // rank `rank` (flat sets, duplicates when rank is 0).
                let basis: Vec<f64> = (0..d * rank).map(|_| rng(&mut seed)).collect();
                let npts = rank + 4;
                let mut flat = Vec::new();
                for _ in 0..npts {
                    let c: Vec<f64> = (0..rank).map(|_| rng(&mut seed)).collect();
                    for i in 0..d {
                        let v: f64 = (0..rank).map(|j| basis[i * rank + j] * c[j]).sum();
                        flat.push(3.0 + 100.0 * v);
                    }
                }
                let pts = VRep::from_points(d, flat.chunks_exact(d));
                let sel: Vec<usize> = (0..npts).collect();
                let t = Tolerances {
                    rank: tol.rank.max(1e-12) * 100.0,
                    ..tol
                };
                let p0 = pts.point(0).to_vec();
                let diffs: Vec<f64> = sel[1..]
                    .iter()
                    .flat_map(|&i| pts.point(i).iter().zip(&p0).map(|(a, b)| (a - b) * 0.01))
                    .collect();
                for limit in [d, rank.max(1)] {
                    let generic =
                        linalg::independent_rows(&diffs, d, 0..npts - 1, limit.min(d), &t).len();
                    let small = affine_rank_small(&pts, &sel, 0.01, limit.min(d), &t);
                    assert_eq!(small, generic, "d {d} rank {rank} limit {limit}");
                    if limit >= rank {
                        assert_eq!(small, rank, "d {d} rank {rank}");
                    }
                }
            }
        }
    }

    /// The cross-polytope `|x|_1 <= 1` in `d` dimensions with its vertices
    /// `±e_j` (numbered `2j`, `2j + 1`) for which `keep` holds.
    fn cross_polytope(d: usize, keep: impl Fn(usize) -> bool) -> Polytope {
        let mut h = HRep::new(d);
        let mut facets = Vec::new();
        for mask in 0..(1usize << d) {
            let a: Vec<f64> = (0..d)
                .map(|j| if mask >> j & 1 == 1 { -1.0 } else { 1.0 } / (d as f64).sqrt())
                .collect();
            h.push(&a, 1.0 / (d as f64).sqrt());
            facets.push(a);
        }
        let mut pts = Vec::new();
        let mut incidence = Vec::new();
        for v in 0..2 * d {
            if !keep(v) {
                continue;
            }
            let mut x = vec![0.0; d];
            x[v / 2] = if v % 2 == 0 { 1.0 } else { -1.0 };
            let on: Vec<usize> = (0..facets.len())
                .filter(|&f| (linalg::dot(&facets[f], &x) - 1.0 / (d as f64).sqrt()).abs() < 1e-12)
                .collect();
            pts.extend_from_slice(&x);
            incidence.push(on);
        }
        full_dimensional(h, &pts, incidence)
    }

    /// A row constant on the points' affine hull (here `z <= 0` on a square
    /// in `z = 0`) is no facet: without pruning it is dropped with its
    /// incidence, and the facets keep their vertices.
    #[test]
    fn rows_constant_on_the_hull_are_dropped_with_their_incidence() {
        let tol = Tolerances::default();
        let pts = VRep::from_points(
            3,
            [
                [1.0, 1.0, 0.0],
                [-1.0, 1.0, 0.0],
                [-1.0, -1.0, 0.0],
                [1.0, -1.0, 0.0],
            ]
            .iter()
            .map(|p| &p[..]),
        );
        let row = |normal: [f64; 3]| Row {
            normal: normal.to_vec(),
            offset: if normal[2] != 0.0 { 0.0 } else { 1.0 },
        };
        // Row 0 is the constant one, listed first so that a wrong
        // numbering would shift every facet.
        let rows = [
            row([0.0, 0.0, 1.0]),
            row([1.0, 0.0, 0.0]),
            row([0.0, 1.0, 0.0]),
            row([-1.0, 0.0, 0.0]),
            row([0.0, -1.0, 0.0]),
        ];
        let inc = vec![vec![0, 1, 2], vec![0, 2, 3], vec![0, 3, 4], vec![0, 1, 4]];
        let prune = Prune {
            points: false,
            rows: false,
            full: false,
        };
        let p = assemble(&pts, &rows[..], &inc, prune, &tol).unwrap();
        assert_eq!(p.aff_dim, 2);
        assert_eq!(p.n_facets(), 4);
        verify(&p, None, &tol).unwrap();
        for (k, x) in p.v.points().enumerate() {
            for &f in &p.incidence[k] {
                let gap = linalg::dot(p.h.normal(f), x) - p.h.offset(f);
                assert!(gap.abs() < 1e-12, "vertex {k} facet {f}: {gap}");
            }
        }
    }

    /// A full-dimensional polytope from its rows, vertices (flat) and
    /// incidence.
    fn full_dimensional(h: HRep, pts: &[f64], incidence: Vec<Vec<usize>>) -> Polytope {
        let d = h.dim();
        Polytope {
            dim: d,
            aff_dim: d as i32,
            h,
            v: VRep::from_points(d, pts.chunks_exact(d)),
            incidence,
            exact: false,
        }
    }

    /// The d-cube `|x_j| <= 1` (simple: each vertex on d facets), with the
    /// vertices `keep` accepts (by their sign mask).
    fn hypercube(d: usize, keep: impl Fn(usize) -> bool) -> Polytope {
        let mut h = HRep::new(d);
        for j in 0..d {
            for s in [1.0, -1.0] {
                let mut a = vec![0.0; d];
                a[j] = s;
                h.push(&a, 1.0);
            }
        }
        let mut pts = Vec::new();
        let mut incidence = Vec::new();
        for mask in (0..1usize << d).filter(|&m| keep(m)) {
            let x: Vec<f64> = (0..d)
                .map(|j| if mask >> j & 1 == 1 { -1.0 } else { 1.0 })
                .collect();
            // Facet 2j is x_j <= 1, 2j + 1 is -x_j <= 1.
            incidence.push((0..d).map(|j| 2 * j + (mask >> j & 1)).collect());
            pts.extend_from_slice(&x);
        }
        full_dimensional(h, &pts, incidence)
    }

    #[test]
    fn vertex_degree_paths_agree() {
        for d in 4..=6 {
            // Degenerate vertices (on 2^(d-1) facets): one gone, every
            // other keeps at least 2d - 3 >= d edges; three left, e_1 has
            // one.
            let whole = cross_polytope(d, |_| true);
            let cut = cross_polytope(d, |v| v != 0);
            let few = cross_polytope(d, |v| v < 3);
            // Simple vertices: a cube corner gone leaves its d neighbours
            // with an edge to nowhere.
            let cube = hypercube(d, |_| true);
            let cube_cut = hypercube(d, |m| m != 5);
            let cases = [
                (&whole, true),
                (&cut, true),
                (&few, false),
                (&cube, true),
                (&cube_cut, false),
            ];
            for (p, ok) in cases {
                let on = Csr::transpose(&p.incidence, p.n_facets());
                for pairwise in [false, true] {
                    assert_eq!(
                        vertex_degrees(p, &p.incidence, &on, d, pairwise).is_ok(),
                        ok,
                        "d {d} pairwise {pairwise} vertices {}",
                        p.n_vertices()
                    );
                }
                assert!(p.n_vertices() <= 64 && p.n_facets() <= 64);
                assert_eq!(
                    vertex_degrees_one_word(&p.incidence, &on, p.n_facets(), d).is_ok(),
                    ok,
                    "d {d} one word, vertices {}",
                    p.n_vertices()
                );
            }
        }
    }
}

//! Turning raw results (candidate points, candidate rows, their incidence)
//! into a [`Polytope`]: pick the vertices and the facets, find the affine
//! hull. Its invariants are checked by [`super::checks`].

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
#[derive(Debug, Clone, Default)]
pub(crate) struct Csr {
    start: Vec<usize>,
    items: Vec<usize>,
}

impl Csr {
    /// The transpose of `lists` (list `i` names columns `< ncols`; larger
    /// entries are ignored): row `c` holds the `i` whose list names `c`,
    /// in increasing order.
    pub(crate) fn transpose<'a, I>(lists: I, ncols: usize) -> Csr
    where
        I: IntoIterator<Item = &'a [usize]>,
        I::IntoIter: Clone,
    {
        let mut csr = Csr::default();
        csr.transpose_into(lists, ncols, &mut Vec::new());
        csr
    }

    /// [`Csr::transpose`] into `self`, with `fill` as the fill pointers:
    /// no allocation once the buffers are large enough.
    pub(crate) fn transpose_into<'a, I>(&mut self, lists: I, ncols: usize, fill: &mut Vec<usize>)
    where
        I: IntoIterator<Item = &'a [usize]>,
        I::IntoIter: Clone,
    {
        let lists = lists.into_iter();
        let start = &mut self.start;
        start.clear();
        start.resize(ncols + 1, 0);
        for l in lists.clone() {
            for &c in l {
                if c < ncols {
                    start[c + 1] += 1;
                }
            }
        }
        for c in 0..ncols {
            start[c + 1] += start[c];
        }
        fill.clear();
        fill.extend_from_slice(start);
        self.items.clear();
        self.items.resize(start[ncols], 0);
        for (i, l) in lists.enumerate() {
            for &c in l {
                if c < ncols {
                    self.items[fill[c]] = i;
                    fill[c] += 1;
                }
            }
        }
    }

    /// Room for `rows` rows of `entries` entries in all.
    pub(crate) fn reserve(&mut self, rows: usize, entries: usize) {
        self.start.reserve(rows + 1);
        self.items.reserve(entries);
    }

    /// The entries of row `c`.
    pub(crate) fn row(&self, c: usize) -> &[usize] {
        &self.items[self.start[c]..self.start[c + 1]]
    }

    /// Every row, in order.
    pub(crate) fn rows(&self) -> impl Iterator<Item = &[usize]> + '_ {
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
) -> Polytope {
    let d = pts.dim();
    if pts.is_empty() {
        return Polytope::empty(d);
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
) -> Polytope {
    let d = pts.dim();
    if pts.is_empty() {
        return Polytope::empty(d);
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
    let on_row = Csr::transpose(kept_inc.iter().copied(), rows.n_rows());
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
    Polytope {
        dim: d,
        aff_dim: r as i32,
        h,
        v,
        incidence: incidence.into(),
        exact: false,
    }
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
        let p = assemble(&pts, &rows[..], &inc, prune, &tol);
        assert_eq!(p.aff_dim, 2);
        assert_eq!(p.n_facets(), 4);
        crate::polytope::checks::verify(&p, None, &tol).unwrap();
        for (k, x) in p.v.points().enumerate() {
            for &f in &p.incidence[k] {
                let gap = linalg::dot(p.h.normal(f), x) - p.h.offset(f);
                assert!(gap.abs() < 1e-12, "vertex {k} facet {f}: {gap}");
            }
        }
    }
}

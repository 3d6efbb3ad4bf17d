//! Small dense linear algebra for the polytope engine: dot products, basis
//! selection and solves over any [`Field`], affine hulls and null spaces in
//! `f64` (SVD from nalgebra).

use nalgebra::DMatrix;

use super::field::Field;
use super::predicates;
use crate::tolerance::Tolerances;

/// `a . b` in `f64`.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    super::field::dot_slices(a, b)
}

/// `a - b` for 3-vectors.
#[inline]
pub fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a x b` for 3-vectors.
#[inline]
pub fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a . b` for 3-vectors (left to right, as the 3-D hull's predicates
/// filter expects).
#[inline]
pub fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a . b` for vectors of a length known at compile time: unrolled, two
/// partial sums (the FFP's 3-, 6-, 9- and 12-D checks).
#[inline]
pub fn dot_fixed<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    let mut s = [0.0f64; 2];
    for j in 0..N {
        s[j & 1] += a[j] * b[j];
    }
    s[0] + s[1]
}

/// `a . b` in any field ([`Field::dot`]).
#[inline]
pub fn dot_f<F: Field>(a: &[F], b: &[F]) -> F {
    F::dot(a, b)
}

/// Greedily pick rows (in the order of `order`) of the `ncols`-column matrix
/// `rows` that are linearly independent, until `limit` are found. Returns
/// their indices. Rank decisions go through [`predicates::is_pivot`].
pub fn independent_rows<F: Field>(
    rows: &[F],
    ncols: usize,
    order: impl IntoIterator<Item = usize>,
    limit: usize,
    tol: &Tolerances,
) -> Vec<usize> {
    let mut b = IndependentRows::default();
    b.find(rows, ncols, order, limit, tol);
    std::mem::take(&mut b.chosen)
}

/// The working memory of [`independent_rows`], kept between calls (no
/// allocation once it has grown to `limit` rows of `ncols`).
#[derive(Debug, Clone)]
pub struct IndependentRows<F> {
    basis: Vec<F>,
    pivots: Vec<usize>,
    inv: Vec<F>,
    chosen: Vec<usize>,
    r: Vec<F>,
}

impl<F> Default for IndependentRows<F> {
    fn default() -> Self {
        IndependentRows {
            basis: Vec::new(),
            pivots: Vec::new(),
            inv: Vec::new(),
            chosen: Vec::new(),
            r: Vec::new(),
        }
    }
}

impl<F: Field> IndependentRows<F> {
    /// Room for `limit` rows of `ncols`.
    pub fn reserve(&mut self, limit: usize, ncols: usize) {
        self.basis.reserve(limit * ncols);
        self.pivots.reserve(limit);
        self.inv.reserve(limit);
        self.chosen.reserve(limit);
        self.r.reserve(ncols);
    }

    /// [`independent_rows`] on these buffers: the chosen rows.
    pub fn find(
        &mut self,
        rows: &[F],
        ncols: usize,
        order: impl IntoIterator<Item = usize>,
        limit: usize,
        tol: &Tolerances,
    ) -> &[usize] {
        let IndependentRows {
            basis,
            pivots,
            inv,
            chosen,
            r,
        } = self;
        basis.clear();
        pivots.clear();
        inv.clear();
        chosen.clear();
        for i in order {
            if chosen.len() == limit {
                break;
            }
            r.clear();
            r.extend_from_slice(&rows[i * ncols..(i + 1) * ncols]);
            let scale = r.iter().map(Field::magnitude).fold(0.0f64, f64::max);
            for ((b, p), ip) in basis.chunks_exact(ncols).zip(pivots.iter()).zip(inv.iter()) {
                let f = r[*p].mul(ip);
                if f.signum_raw() != 0 {
                    for (x, y) in r.iter_mut().zip(b) {
                        *x = x.sub(&f.mul(y));
                    }
                }
            }
            let (p, m) = r.iter().enumerate().map(|(j, x)| (j, x.magnitude())).fold(
                (0, 0.0f64),
                |acc, (j, m)| if m > acc.1 { (j, m) } else { acc },
            );
            if scale > 0.0 && predicates::is_pivot(&r[p], scale, tol) && m > 0.0 {
                inv.push(F::one().div(&r[p]));
                basis.extend_from_slice(r);
                pivots.push(p);
                chosen.push(i);
            }
        }
        chosen
    }
}

/// [`solve`] for `k` right-hand sides at once (`rhs` row-major `n x k`,
/// column `c` one system): one elimination, the same operations per column
/// as [`solve`] on that column alone. Returns the solutions row-major
/// `n x k`.
pub fn solve_many<F: Field>(a: &[F], rhs: &[F], n: usize, k: usize) -> Option<Vec<F>> {
    let mut m: Vec<F> = a.to_vec();
    let mut x: Vec<F> = rhs.to_vec();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| {
            m[i * n + c]
                .magnitude()
                .partial_cmp(&m[j * n + c].magnitude())
                .unwrap_or(std::cmp::Ordering::Equal)
        })?;
        if m[p * n + c].signum_raw() == 0 {
            return None;
        }
        if p != c {
            for j in 0..n {
                m.swap(p * n + j, c * n + j);
            }
            for q in 0..k {
                x.swap(p * k + q, c * k + q);
            }
        }
        let piv = m[c * n + c].clone();
        for i in c + 1..n {
            let f = m[i * n + c].div(&piv);
            if f.signum_raw() == 0 {
                continue;
            }
            for j in c..n {
                let v = m[i * n + j].sub(&f.mul(&m[c * n + j]));
                m[i * n + j] = v;
            }
            for q in 0..k {
                let v = x[i * k + q].sub(&f.mul(&x[c * k + q]));
                x[i * k + q] = v;
            }
        }
    }
    for c in (0..n).rev() {
        for q in 0..k {
            let mut s = x[c * k + q].clone();
            for j in c + 1..n {
                s = s.sub(&m[c * n + j].mul(&x[j * k + q]));
            }
            x[c * k + q] = s.div(&m[c * n + c]);
        }
    }
    Some(x)
}

/// Solve the square system `a x = rhs` (`a` row-major `n x n`) by Gaussian
/// elimination with partial pivoting; `None` when singular.
pub fn solve<F: Field>(a: &[F], rhs: &[F], n: usize) -> Option<Vec<F>> {
    solve_many(a, rhs, n, 1)
}

/// The affine hull of points (flat, `dim` each): a base point, an
/// orthonormal basis of its direction space (`dim x r`, columns), and an
/// orthonormal basis of the complement (`dim x (dim - r)`). Rank decisions
/// are relative to the largest singular value and to `scale`.
#[derive(Debug, Clone)]
pub struct AffineHull {
    /// A point of the hull (the centroid).
    pub origin: Vec<f64>,
    /// Orthonormal directions spanning the hull, one per column.
    pub basis: DMatrix<f64>,
    /// Orthonormal normals of the hull, one per column.
    pub normals: DMatrix<f64>,
}

impl AffineHull {
    /// Dimension of the hull.
    pub fn dim(&self) -> usize {
        self.basis.ncols()
    }
}

/// Affine hull of a non-empty point set, the rank decided on the points
/// scaled by their largest coordinate (singular values below `tol.rank` of
/// the largest are dropped): the thinness that counts for a polytope whose
/// coordinates share one unit (forces in N).
pub fn affine_hull(pts: &[f64], dim: usize, tol: &Tolerances) -> AffineHull {
    affine_hull_raw(pts, dim, tol)
}

/// The affine hull of points in 3-D, as [`affine_hull`] decides it (the
/// centred points scaled by their largest coordinate, singular values
/// below `tol.rank` of the largest dropped), without heap allocation: a
/// Householder QR reduces the points to a 3 x 3 triangle with the same
/// singular values, whose fixed-size SVD lives on the stack. `None` for
/// more than 64 points (then [`affine_hull`]).
pub fn affine_hull3(pts: &[[f64; 3]], tol: &Tolerances) -> Option<Hull3> {
    const MAX: usize = 64;
    let n = pts.len();
    if n == 0 || n > MAX {
        return None;
    }
    let mut origin = [0.0; 3];
    for p in pts {
        for (o, x) in origin.iter_mut().zip(p) {
            *o += x / n as f64;
        }
    }
    let scale = pts
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(1e-300);
    let mut a = [[0.0f64; 3]; MAX];
    for (row, p) in a.iter_mut().zip(pts) {
        for j in 0..3 {
            row[j] = (p[j] - origin[j]) / scale;
        }
    }
    let a = &mut a[..n];
    for j in 0..3.min(n) {
        let norm = a[j..].iter().map(|r| r[j] * r[j]).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if a[j][j] > 0.0 { -norm } else { norm };
        // v = x - alpha e_j on rows j.., H = I - 2 v v^T / (v^T v).
        let v0 = a[j][j] - alpha;
        let vtv = v0 * v0 + a[j + 1..].iter().map(|r| r[j] * r[j]).sum::<f64>();
        if vtv == 0.0 {
            continue;
        }
        for c in j..3 {
            let dot = v0 * a[j][c] + a[j + 1..].iter().map(|r| r[j] * r[c]).sum::<f64>();
            let f = 2.0 * dot / vtv;
            if c == j {
                continue;
            }
            a[j][c] -= f * v0;
            for r in a[j + 1..].iter_mut() {
                r[c] -= f * r[j];
            }
        }
        a[j][j] = alpha;
        for r in a[j + 1..].iter_mut() {
            r[j] = 0.0;
        }
    }
    let mut rmat = nalgebra::Matrix3::<f64>::zeros();
    for i in 0..3.min(n) {
        for j in i..3 {
            rmat[(i, j)] = a[i][j];
        }
    }
    let svd = rmat.svd(false, true);
    let v_t = svd.v_t?;
    let sv = svd.singular_values;
    let max = sv.iter().fold(0.0f64, |m, &x| m.max(x));
    let rel = tol.rank.max(1e-12);
    let mut h = Hull3 {
        origin,
        basis: [[0.0; 3]; 3],
        dim: 0,
        normals: [[0.0; 3]; 3],
        n_normals: 0,
    };
    for (i, &s) in sv.iter().enumerate() {
        let v = [v_t[(i, 0)], v_t[(i, 1)], v_t[(i, 2)]];
        if max > 0.0 && s > rel * max.max(1e-300) && s > 1e-14 {
            h.basis[h.dim] = v;
            h.dim += 1;
        } else {
            h.normals[h.n_normals] = v;
            h.n_normals += 1;
        }
    }
    Some(h)
}

/// The affine hull of [`affine_hull3`]: `dim` basis directions and
/// `3 - dim` normals, orthonormal.
#[derive(Debug, Clone, Copy)]
pub struct Hull3 {
    /// The points' centroid.
    pub origin: [f64; 3],
    /// `basis[..dim]` span the hull.
    pub basis: [[f64; 3]; 3],
    /// Dimension of the hull.
    pub dim: usize,
    /// `normals[..n_normals]` are its normals.
    pub normals: [[f64; 3]; 3],
    /// `3 - dim`.
    pub n_normals: usize,
}

impl Hull3 {
    /// From the general routine's result (3-D points).
    pub fn from_general(h: &AffineHull) -> Hull3 {
        let col = |m: &DMatrix<f64>, c: usize| [m[(0, c)], m[(1, c)], m[(2, c)]];
        let mut out = Hull3 {
            origin: [h.origin[0], h.origin[1], h.origin[2]],
            basis: [[0.0; 3]; 3],
            dim: h.basis.ncols(),
            normals: [[0.0; 3]; 3],
            n_normals: h.normals.ncols(),
        };
        for c in 0..out.dim {
            out.basis[c] = col(&h.basis, c);
        }
        for c in 0..out.n_normals {
            out.normals[c] = col(&h.normals, c);
        }
        out
    }
}

/// [`affine_hull`] for points whose coordinates need not share a scale (a
/// V-representation from anywhere, cddlib's files): when one scale calls
/// the set flat, the decision is made again with each coordinate scaled by
/// its own spread (at least 1e-6 of its magnitude, so that a coordinate
/// constant up to rounding stays constant), and taken where it finds more
/// dimensions. The moment curve in 10-D spans 1 to 1e10, and its small
/// coordinates vanished next to the large ones.
pub fn affine_hull_any_scale(pts: &[f64], dim: usize, tol: &Tolerances) -> AffineHull {
    let raw = affine_hull_raw(pts, dim, tol);
    if raw.dim() == dim {
        return raw;
    }
    match affine_hull_scaled(pts, dim, &raw.origin, tol) {
        Some(h) if h.dim() > raw.dim() => h,
        _ => raw,
    }
}

/// [`affine_hull_any_scale`]'s second test: ranks on per-coordinate
/// scaled points; `None` when every direction is dropped.
fn affine_hull_scaled(
    pts: &[f64],
    dim: usize,
    origin: &[f64],
    tol: &Tolerances,
) -> Option<AffineHull> {
    let n = pts.len() / dim;
    let mut spread = vec![0.0f64; dim];
    let mut size = vec![0.0f64; dim];
    for p in pts.chunks_exact(dim) {
        for (((s, m), x), o) in spread.iter_mut().zip(size.iter_mut()).zip(p).zip(origin) {
            *s = s.max((x - o).abs());
            *m = m.max(x.abs());
        }
    }
    let spread: Vec<f64> = spread
        .iter()
        .zip(&size)
        .map(|(&s, &m)| {
            let s = s.max(1e-6 * m);
            if s > 0.0 && s.is_finite() { s } else { 1.0 }
        })
        .collect();
    let m = DMatrix::from_fn(n.max(1), dim, |i, j| {
        if i < n {
            (pts[i * dim + j] - origin[j]) / spread[j]
        } else {
            0.0
        }
    });
    let (big, small) = split_by_singular_values(&m, dim, tol.rank.max(1e-12));
    if small.ncols() == 0 {
        return Some(AffineHull {
            origin: origin.to_vec(),
            basis: DMatrix::identity(dim, dim),
            normals: DMatrix::zeros(dim, 0),
        });
    }
    if big.ncols() == 0 {
        return None;
    }
    // A null direction nu of the scaled points is the normal nu / spread.
    let mut normals: Vec<Vec<f64>> = Vec::with_capacity(small.ncols());
    for c in 0..small.ncols() {
        let mut v: Vec<f64> = (0..dim).map(|j| small[(j, c)] / spread[j]).collect();
        for _ in 0..2 {
            for q in &normals {
                let d = dot(&v, q);
                v.iter_mut().zip(q).for_each(|(x, y)| *x -= d * y);
            }
        }
        let len = dot(&v, &v).sqrt();
        v.iter_mut().for_each(|x| *x /= len);
        normals.push(v);
    }
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(dim - normals.len());
    for j in 0..dim {
        if basis.len() + normals.len() == dim {
            break;
        }
        let mut v = vec![0.0; dim];
        v[j] = 1.0;
        for _ in 0..2 {
            for q in normals.iter().chain(&basis) {
                let d = dot(&v, q);
                v.iter_mut().zip(q).for_each(|(x, y)| *x -= d * y);
            }
        }
        let len = dot(&v, &v).sqrt();
        if len > 1e-6 {
            v.iter_mut().for_each(|x| *x /= len);
            basis.push(v);
        }
    }
    let cols = |vs: &[Vec<f64>]| DMatrix::from_fn(dim, vs.len(), |r, c| vs[c][r]);
    Some(AffineHull {
        origin: origin.to_vec(),
        basis: cols(&basis),
        normals: cols(&normals),
    })
}

/// The affine hull with the rank decided on the points scaled by their
/// largest coordinate (one scale for all).
fn affine_hull_raw(pts: &[f64], dim: usize, tol: &Tolerances) -> AffineHull {
    let n = pts.len() / dim;
    let mut origin = vec![0.0; dim];
    for p in pts.chunks_exact(dim) {
        for (o, x) in origin.iter_mut().zip(p) {
            *o += x / n as f64;
        }
    }
    let scale = pts.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    // Rows: centred points. Columns of V with large singular values span the hull.
    let m = DMatrix::from_fn(n.max(1), dim, |i, j| {
        if i < n {
            (pts[i * dim + j] - origin[j]) / scale
        } else {
            0.0
        }
    });
    let (basis, normals) = split_by_singular_values(&m, dim, tol.rank.max(1e-12));
    AffineHull {
        origin,
        basis,
        normals,
    }
}

/// Orthonormal basis of the null space of the rows of `e` (`p x dim`) and of
/// their row space: `(row space, null space)`, columns.
pub fn row_and_null_space(
    e: &[f64],
    p: usize,
    dim: usize,
    tol: &Tolerances,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let m = DMatrix::from_fn(
        p.max(1),
        dim,
        |i, j| if i < p { e[i * dim + j] } else { 0.0 },
    );
    split_by_singular_values(&m, dim, tol.rank.max(1e-12))
}

/// Columns of V (right singular vectors) split into those whose singular value
/// is above `rel * max` and the rest.
fn split_by_singular_values(
    m: &DMatrix<f64>,
    dim: usize,
    rel: f64,
) -> (DMatrix<f64>, DMatrix<f64>) {
    // Pad to at least `dim` rows so that SVD returns a full V.
    let m = if m.nrows() < dim {
        let mut p = DMatrix::zeros(dim, dim);
        p.view_mut((0, 0), (m.nrows(), dim)).copy_from(m);
        p
    } else {
        m.clone()
    };
    let svd = m.svd(false, true);
    let v_t = svd.v_t.expect("V requested");
    let sv = &svd.singular_values;
    let max = sv.iter().fold(0.0f64, |a, &b| a.max(b));
    let mut big = Vec::new();
    let mut small = Vec::new();
    for (i, &s) in sv.iter().enumerate() {
        if max > 0.0 && s > rel * max.max(1e-300) && s > 1e-14 {
            big.push(i);
        } else {
            small.push(i);
        }
    }
    let pick = |idx: &[usize]| DMatrix::from_fn(dim, idx.len(), |r, c| v_t[(idx[c], r)]);
    (pick(&big), pick(&small))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stack-only 3-D affine hull makes the general routine's rank
    /// decision and spans the same space, on full, flat, collinear and
    /// coincident point sets (some with rounding-sized thickness).
    #[test]
    fn affine_hull3_agrees_with_the_general_hull() {
        let tol = Tolerances::default();
        let mut seed = 99u64;
        let mut unit = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for trial in 0..400 {
            let n = 1 + trial % 12;
            let dim = trial % 4; // 0: a point, 1: a line, 2: a plane, 3: full
            let dirs: Vec<[f64; 3]> = (0..3).map(|_| [unit(), unit(), unit()]).collect();
            let base = [100.0 * unit(), 100.0 * unit(), 100.0 * unit()];
            let noise = if trial % 8 == 7 { 1e-13 } else { 0.0 };
            let pts: Vec<[f64; 3]> = (0..n)
                .map(|_| {
                    let mut p = base;
                    for d in dirs.iter().take(dim) {
                        let t = 300.0 * unit();
                        for k in 0..3 {
                            p[k] += t * d[k];
                        }
                    }
                    p.map(|x| x + noise * unit())
                })
                .collect();
            let flat: Vec<f64> = pts.iter().flatten().copied().collect();
            let general = affine_hull(&flat, 3, &tol);
            let fast = affine_hull3(&pts, &tol).unwrap();
            assert_eq!(fast.dim, general.dim(), "trial {trial}: {pts:?}");
            // Each fast basis direction lies in the general span.
            for b in &fast.basis[..fast.dim] {
                let mut rest = *b;
                for c in 0..general.dim() {
                    let g = [
                        general.basis[(0, c)],
                        general.basis[(1, c)],
                        general.basis[(2, c)],
                    ];
                    let d = dot3(rest, g);
                    for k in 0..3 {
                        rest[k] -= d * g[k];
                    }
                }
                assert!(dot3(rest, rest).sqrt() < 1e-6, "trial {trial}");
            }
        }
        assert!(affine_hull3(&[[0.0; 3]; 65], &tol).is_none());
    }
}

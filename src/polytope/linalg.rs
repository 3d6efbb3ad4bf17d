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
    // Reduced basis rows (flat, `ncols` each) with their pivot columns.
    let mut basis: Vec<F> = Vec::with_capacity(limit * ncols);
    let mut pivots: Vec<usize> = Vec::with_capacity(limit);
    // Reciprocals of the pivots: one division per basis row, not per
    // elimination (a division costs several products).
    let mut inv: Vec<F> = Vec::with_capacity(limit);
    let mut chosen = Vec::with_capacity(limit);
    let mut r: Vec<F> = Vec::with_capacity(ncols);
    for i in order {
        if chosen.len() == limit {
            break;
        }
        r.clear();
        r.extend_from_slice(&rows[i * ncols..(i + 1) * ncols]);
        let scale = r.iter().map(Field::magnitude).fold(0.0f64, f64::max);
        for ((b, p), ip) in basis.chunks_exact(ncols).zip(&pivots).zip(&inv) {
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
            basis.extend_from_slice(&r);
            pivots.push(p);
            chosen.push(i);
        }
    }
    chosen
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

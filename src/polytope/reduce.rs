//! Elimination of equalities: `{x : A x <= b, E x = e}` as
//! `x = x0 + N z` with `N` an orthonormal basis of `null(E)` and rows
//! `(N^T a_i) . z <= b_i - a_i . x0`, normalised. Shared by the double
//! description and the FFP's incremental projection.

use nalgebra::DMatrix;

use super::linalg;
use super::predicates;
use super::{HRep, PolytopeError};
use crate::tolerance::Tolerances;

/// An H-polytope in the coordinates of its equalities' null space.
#[derive(Debug, Clone)]
pub struct Reduced {
    /// A point satisfying the equalities (least norm).
    pub x0: Vec<f64>,
    /// Orthonormal basis of the null space, `d x k`, columns.
    pub basis: DMatrix<f64>,
    /// Orthonormal basis of the equalities' row space, `d x (d - k)`,
    /// columns: the normals of the affine subspace `x0 + N z`.
    pub space_normals: DMatrix<f64>,
    /// Unit normals in `z`, row-major, `k` per row; rows that are constant
    /// on the null space (and satisfied) are left out.
    pub normals: Vec<f64>,
    /// Offsets of the rows.
    pub offsets: Vec<f64>,
    /// Index of each row in the input.
    pub source: Vec<usize>,
}

impl Reduced {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.offsets.len()
    }

    /// Whether no row is left.
    pub fn is_empty(&self) -> bool {
        self.offsets.is_empty()
    }

    /// Row `i`: unit normal, offset, input index.
    pub fn row(&self, i: usize) -> (&[f64], f64, usize) {
        let k = self.basis.ncols();
        (
            &self.normals[i * k..(i + 1) * k],
            self.offsets[i],
            self.source[i],
        )
    }

    /// The rows in order.
    pub fn rows(&self) -> impl Iterator<Item = (&[f64], f64, usize)> + '_ {
        (0..self.len()).map(|i| self.row(i))
    }
}

/// Reduce `h`; `None` when the equalities are inconsistent or a constant row
/// is violated (the set is empty).
pub fn reduce(h: &HRep, tol: &Tolerances) -> Result<Option<Reduced>, PolytopeError> {
    let d = h.dim();
    let (x0, basis, space_normals) = if h.n_eq() > 0 {
        let e: Vec<f64> = h.eq_rows().flat_map(|(a, _)| a.iter().copied()).collect();
        let f: Vec<f64> = h.eq_rows().map(|(_, b)| b).collect();
        match equality_space(&e, &f, d, tol) {
            Some(x) => x,
            None => return Ok(None),
        }
    } else {
        (vec![0.0; d], DMatrix::identity(d, d), DMatrix::zeros(d, 0))
    };
    let k = basis.ncols();
    let mut red = Reduced {
        normals: Vec::with_capacity(h.len() * k),
        offsets: Vec::with_capacity(h.len()),
        source: Vec::with_capacity(h.len()),
        x0,
        basis,
        space_normals,
    };
    let x0_norm = linalg::dot(&red.x0, &red.x0).sqrt();
    // N row-major (row r of N is contiguous), for N^T a = sum_r a_r N_r.
    let nrows: Vec<f64> = (0..d)
        .flat_map(|r| (0..k).map(move |c| (r, c)))
        .map(|(r, c)| red.basis[(r, c)])
        .collect();
    // Rows are sparse in the lifts (a leg's rows touch its 3 forces only):
    // N^T a over the non-zero entries of a.
    for (i, (a, b)) in h.rows().enumerate() {
        let an = a.iter().map(|x| x * x).sum::<f64>().sqrt();
        let start = red.normals.len();
        red.normals.resize(start + k, 0.0);
        let az = &mut red.normals[start..];
        for (&ar, nr) in a.iter().zip(nrows.chunks_exact(k.max(1))) {
            if ar != 0.0 {
                for (v, n) in az.iter_mut().zip(nr) {
                    *v += n * ar;
                }
            }
        }
        let bz = b - linalg::dot(a, &red.x0);
        let nz = az.iter().map(|x| x * x).sum::<f64>().sqrt();
        if an == 0.0 || nz <= 1e-12 * an {
            red.normals.truncate(start);
            // Constant on the subspace: 0 <= bz.
            let slack = if an > 0.0 { bz / an } else { bz };
            if slack < -tol.feasibility * (1.0 + x0_norm) {
                return Ok(None);
            }
            continue;
        }
        let inv = 1.0 / nz;
        az.iter_mut().for_each(|x| *x *= inv);
        red.offsets.push(bz / nz);
        red.source.push(i);
    }
    dedupe(&mut red);
    Ok(Some(red))
}

/// Drop rows that repeat another up to rounding (unit normals within 1e-12,
/// offsets within 1e-12 of the offsets' scale), keeping the tighter. Such
/// pairs come from sums and preimages that produce one facet twice; left in,
/// they make every ray on them degenerate.
fn dedupe(red: &mut Reduced) {
    let n = red.len();
    if n < 2 {
        return;
    }
    let k = red.basis.ncols();
    let scale = red.offsets.iter().fold(1.0f64, |m, r| m.max(r.abs()));
    let eps = 1e-12;
    // Rows sorted by a generic linear key (weights 0.77^j): repeated rows
    // have keys within eps * sum(w) and other rows rarely do, where the first
    // coordinate alone ties often (rows of one leg share zeros).
    let weights: Vec<f64> = (0..k).map(|j| 0.77f64.powi(j as i32)).collect();
    let key_eps = eps * weights.iter().sum::<f64>();
    let keys: Vec<f64> = (0..n)
        .map(|i| linalg::dot(&red.normals[i * k..(i + 1) * k], &weights))
        .collect();
    let first = |i: usize| keys[i];
    let mut sorted: Vec<(i64, usize)> = (0..n).map(|i| (super::total_key(first(i)), i)).collect();
    sorted.sort_unstable();
    let order: Vec<usize> = sorted.iter().map(|&(_, i)| i).collect();
    let mut drop = vec![false; n];
    for w in 0..order.len() {
        let a = order[w];
        if drop[a] {
            continue;
        }
        for &b in &order[w + 1..] {
            if first(b) - first(a) > key_eps {
                break;
            }
            if drop[b] {
                continue;
            }
            let (na, oa, _) = red.row(a);
            let (nb, ob, _) = red.row(b);
            let same = na.iter().zip(nb).all(|(x, y)| (x - y).abs() <= eps)
                && (oa - ob).abs() <= eps * scale;
            if same {
                // Keep the tighter of the two.
                if ob < oa {
                    drop[a] = true;
                    break;
                }
                drop[b] = true;
            }
        }
    }
    if !drop.contains(&true) {
        return;
    }
    let mut w = 0;
    for i in 0..n {
        if !drop[i] {
            red.normals.copy_within(i * k..(i + 1) * k, w * k);
            red.offsets[w] = red.offsets[i];
            red.source[w] = red.source[i];
            w += 1;
        }
    }
    red.normals.truncate(w * k);
    red.offsets.truncate(w);
    red.source.truncate(w);
}

/// `E x = e` as `x = x0 + N z`: `x0` the least-norm solution, `N` an
/// orthonormal basis of `null(E)`, by modified Gram-Schmidt (twice, for
/// orthogonality to rounding) on the rows of `E` — a few microseconds where
/// an SVD costs tens — and an orthonormal basis of the row space of `E` (the
/// complement of `N`), both as columns. `None` when the equalities are
/// inconsistent.
pub fn equality_space(
    e: &[f64],
    f: &[f64],
    d: usize,
    tol: &Tolerances,
) -> Option<(Vec<f64>, DMatrix<f64>, DMatrix<f64>)> {
    let p = f.len();
    let scale = e.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    // Orthonormal rows q_j spanning the row space (flat, `d` each), and for
    // each input row its coefficients on them (row i of `l`, `p` wide, so
    // that e_i = sum_j l_ij q_j; `nl[i]` of them are set).
    let mut q: Vec<f64> = Vec::with_capacity(p * d);
    let mut l = vec![0.0; p * p];
    let mut nl = vec![0usize; p];
    let mut v = vec![0.0; d];
    for i in 0..p {
        v.copy_from_slice(&e[i * d..(i + 1) * d]);
        let r = q.len() / d;
        let coef = &mut l[i * p..(i + 1) * p];
        for _ in 0..2 {
            for (j, qj) in q.chunks_exact(d).enumerate() {
                let c = linalg::dot(&v, qj);
                coef[j] += c;
                for (a, b) in v.iter_mut().zip(qj) {
                    *a -= c * b;
                }
            }
        }
        let n = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        nl[i] = r;
        if n > tol.rank.max(1e-12) * scale {
            let inv = 1.0 / n;
            v.iter_mut().for_each(|a| *a *= inv);
            coef[r] = n;
            nl[i] = r + 1;
            q.extend_from_slice(&v);
        }
    }
    let r = q.len() / d;
    // Least squares for y in L y = f (L is p x r, lower trapezoidal in the
    // rows that added a direction): normal equations are tiny; solve them.
    let mut ata = vec![0.0; r * r];
    let mut atb = vec![0.0; r];
    for i in 0..p {
        let li = &l[i * p..i * p + nl[i]];
        for a in 0..li.len() {
            atb[a] += li[a] * f[i];
            for b in 0..li.len() {
                ata[a * r + b] += li[a] * li[b];
            }
        }
    }
    let y = if r > 0 {
        linalg::solve(&ata, &atb, r)?
    } else {
        Vec::new()
    };
    let mut x0 = vec![0.0; d];
    for (j, qj) in q.chunks_exact(d).enumerate() {
        for (x, b) in x0.iter_mut().zip(qj) {
            *x += y[j] * b;
        }
    }
    // Consistency: E x0 = f within tolerance.
    let fscale = f.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for i in 0..p {
        let v: f64 = e[i * d..(i + 1) * d]
            .iter()
            .zip(&x0)
            .map(|(a, b)| a * b)
            .sum();
        if predicates::violates((v - f[i]).abs(), fscale, tol) {
            return None;
        }
    }
    // Null space: coordinate vectors orthogonalised against the row space
    // and each other, the d - r largest residuals kept. `q` grows by the
    // null vectors (row space first, then null space).
    let mut cands: Vec<(f64, usize)> = (0..d)
        .map(|j| {
            let res: f64 = 1.0 - q.chunks_exact(d).map(|qi| qi[j] * qi[j]).sum::<f64>();
            (res, j)
        })
        .collect();
    cands.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut found = 0;
    for &(_, j) in &cands {
        if found == d - r {
            break;
        }
        // First pass: e_j minus its parts along the orthonormal rows so far,
        // which are just their j-th entries (no dot products); the second,
        // a modified Gram-Schmidt pass, makes it orthogonal to rounding.
        v.fill(0.0);
        v[j] = 1.0;
        for b in q.chunks_exact(d) {
            let c = b[j];
            for (a, c2) in v.iter_mut().zip(b) {
                *a -= c * c2;
            }
        }
        for b in q.chunks_exact(d) {
            let c = linalg::dot(&v, b);
            for (a, c2) in v.iter_mut().zip(b) {
                *a -= c * c2;
            }
        }
        let n = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        if n > 1e-6 {
            let inv = 1.0 / n;
            v.iter_mut().for_each(|a| *a *= inv);
            q.extend_from_slice(&v);
            found += 1;
        }
    }
    if found != d - r {
        return None;
    }
    let null = &q[r * d..];
    let basis = DMatrix::from_fn(d, d - r, |i, c| null[c * d + i]);
    let rowspace = DMatrix::from_fn(d, r, |i, c| q[c * d + i]);
    Some((x0, basis, rowspace))
}

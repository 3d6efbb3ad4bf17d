//! Small dense linear algebra in place on preallocated nalgebra matrices:
//! products, Cholesky, Gram-Schmidt and small symmetric eigenproblems.
//!
//! Why by hand: nalgebra's decompositions take their matrix by value, and
//! its matrix products
//! hand larger operands to `matrixmultiply`, which allocates packing
//! buffers (found by the controller's counting-allocator test); a 400 Hz
//! loop needs all of them on the controller's own buffers. The matrices
//! here are at most a few dozen rows, so the textbook loops are fast enough.

use nalgebra::DMatrix;

/// `out = a b`.
pub(crate) fn mul_to(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let (n, m) = (a.nrows(), a.ncols());
    debug_assert!(b.nrows() == m && out.nrows() == n && out.ncols() == b.ncols());
    out.fill(0.0);
    // Column-major: each column of `out` gathers columns of `a`, the inner
    // loop down contiguous memory.
    let (a, b) = (a.as_slice(), b.as_slice());
    for (o, bj) in out
        .as_mut_slice()
        .chunks_exact_mut(n)
        .zip(b.chunks_exact(m))
    {
        for (ak, &s) in a.chunks_exact(n).zip(bj) {
            // The Jacobians are half zeros: skipping them pays.
            if s != 0.0 {
                for (x, y) in o.iter_mut().zip(ak) {
                    *x += y * s;
                }
            }
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `out = a^T b`.
pub(crate) fn tr_mul_to(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let (m, n) = (a.nrows(), a.ncols());
    debug_assert!(b.nrows() == m && out.nrows() == n && out.ncols() == b.ncols());
    let (a, b) = (a.as_slice(), b.as_slice());
    for (o, bj) in out
        .as_mut_slice()
        .chunks_exact_mut(n)
        .zip(b.chunks_exact(m))
    {
        for (x, ai) in o.iter_mut().zip(a.chunks_exact(m)) {
            *x = dot(ai, bj);
        }
    }
}

/// Factor the symmetric matrix `a` (only its lower triangle is read) as
/// `L L^T` in place (`L` in the lower triangle). Refuses (false) when a
/// pivot falls below `rel` times the largest diagonal entry: the matrix is
/// singular or indefinite at that scale.
pub(crate) fn cholesky(a: &mut DMatrix<f64>, rel: f64) -> bool {
    let n = a.nrows();
    let mut scale = 0.0f64;
    for i in 0..n {
        scale = scale.max(a[(i, i)].abs());
    }
    if !scale.is_finite() || scale <= 0.0 {
        return false;
    }
    // Column by column (left-looking), each update down contiguous memory.
    let data = a.as_mut_slice();
    for j in 0..n {
        let (done, rest) = data.split_at_mut(j * n);
        let col = &mut rest[..n];
        for k in 0..j {
            let ck = &done[k * n..(k + 1) * n];
            let f = ck[j];
            if f != 0.0 {
                for (x, y) in col[j..].iter_mut().zip(&ck[j..]) {
                    *x -= f * y;
                }
            }
        }
        let d = col[j];
        if d.is_nan() || d <= rel * scale {
            return false;
        }
        let d = d.sqrt();
        for x in &mut col[j..] {
            *x /= d;
        }
    }
    true
}

/// Solve `L L^T x = b` in place (`x` holds `b` on entry), `l` from
/// [`cholesky`].
pub(crate) fn cholesky_solve(l: &DMatrix<f64>, x: &mut [f64]) {
    forward_solve(l, x);
    let n = l.nrows();
    let l = l.as_slice();
    for i in (0..n).rev() {
        let col = &l[i * n..(i + 1) * n];
        x[i] = (x[i] - dot(&col[i + 1..], &x[i + 1..n])) / col[i];
    }
}

/// Solve `L y = b` in place (the first half of [`cholesky_solve`]): with
/// `A = L L^T`, `b^T A^{-1} c = (L^{-1} b) . (L^{-1} c)`, so products
/// through `A^{-1}` need only this half.
pub(crate) fn forward_solve(l: &DMatrix<f64>, x: &mut [f64]) {
    let n = l.nrows();
    let l = l.as_slice();
    for k in 0..n {
        let col = &l[k * n..(k + 1) * n];
        let xk = x[k] / col[k];
        x[k] = xk;
        for (xi, c) in x[k + 1..n].iter_mut().zip(&col[k + 1..]) {
            *xi -= xk * c;
        }
    }
}

/// [`forward_solve`] for every column of `x`.
pub(crate) fn forward_solve_columns(l: &DMatrix<f64>, x: &mut DMatrix<f64>) {
    let n = x.nrows();
    for col in x.as_mut_slice().chunks_exact_mut(n) {
        forward_solve(l, col);
    }
}

/// Orthogonalise column `j` of `q` against its columns `0..j` (two passes
/// of modified Gram-Schmidt, "twice is enough") and normalise it; returns
/// the norm of what was left before normalising (0 leaves the column zero).
pub(crate) fn orthonormalise_column(q: &mut DMatrix<f64>, j: usize) -> f64 {
    let n = q.nrows();
    for _ in 0..2 {
        for i in 0..j {
            let mut d = 0.0;
            for r in 0..n {
                d += q[(r, i)] * q[(r, j)];
            }
            for r in 0..n {
                q[(r, j)] -= d * q[(r, i)];
            }
        }
    }
    let norm = q.column(j).norm();
    if norm > 0.0 && norm.is_finite() {
        q.column_mut(j).unscale_mut(norm);
        norm
    } else {
        q.column_mut(j).fill(0.0);
        0.0
    }
}

/// `out = a^T`.
pub(crate) fn transpose_into(a: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            out[(j, i)] = a[(i, j)];
        }
    }
}

/// Make `a` exactly symmetric (the mean of it and its transpose).
pub(crate) fn symmetrise(a: &mut DMatrix<f64>) {
    for i in 0..a.nrows() {
        for j in 0..i {
            let s = 0.5 * (a[(i, j)] + a[(j, i)]);
            a[(i, j)] = s;
            a[(j, i)] = s;
        }
    }
}

/// The symmetric `N x N` matrix `L L^T` from a factor of [`cholesky`].
pub(crate) fn from_factor<const N: usize>(l: &DMatrix<f64>) -> [[f64; N]; N] {
    let mut a = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..=i {
            let x: f64 = (0..=j).map(|k| l[(i, k)] * l[(j, k)]).sum();
            a[i][j] = x;
            a[j][i] = x;
        }
    }
    a
}

/// Sweeps [`symmetric_eigen`] may take; cyclic Jacobi converges
/// quadratically, in 5-8 sweeps for the controller's 5 x 5 and 6 x 6.
const JACOBI_SWEEPS: usize = 50;

/// Diagonalise the symmetric `a` by cyclic Jacobi rotations, `a = V diag
/// V^T`: on return `a`'s diagonal holds the eigenvalues and `v`'s columns
/// the eigenvectors. False when the off-diagonal part is not below 1e-15 of
/// the matrix's norm within [`JACOBI_SWEEPS`] sweeps (or the input is not
/// finite). By hand, not nalgebra's `SymmetricEigen`, for its bounded
/// iteration count and const-generic size.
pub(crate) fn symmetric_eigen<const N: usize>(
    a: &mut [[f64; N]; N],
    v: &mut [[f64; N]; N],
) -> bool {
    *v = [[0.0; N]; N];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    let norm = a.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
    if !norm.is_finite() {
        return false;
    }
    for _ in 0..JACOBI_SWEEPS {
        let off = (0..N)
            .flat_map(|i| (0..N).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum::<f64>()
            .sqrt();
        if off <= 1e-15 * norm {
            return true;
        }
        for p in 0..N {
            for q in p + 1..N {
                if a[p][q] == 0.0 {
                    continue;
                }
                // The rotation that zeroes a[p][q]: t = tan(phi) with
                // cot(2 phi) = (a_qq - a_pp) / (2 a_pq), the smaller root.
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for row in a.iter_mut() {
                    let (x, y) = (row[p], row[q]);
                    row[p] = c * x - s * y;
                    row[q] = s * x + c * y;
                }
                for k in 0..N {
                    let (x, y) = (a[p][k], a[q][k]);
                    a[p][k] = c * x - s * y;
                    a[q][k] = s * x + c * y;
                }
                for row in v.iter_mut() {
                    let (x, y) = (row[p], row[q]);
                    row[p] = c * x - s * y;
                    row[q] = s * x + c * y;
                }
            }
        }
    }
    false
}

//! Small dense linear algebra in place on preallocated nalgebra matrices:
//! products, Cholesky and Gram-Schmidt.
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

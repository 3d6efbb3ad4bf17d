//! Small dense linear algebra in place on preallocated nalgebra matrices:
//! products, Cholesky, LU with partial pivoting and Gram-Schmidt.
//!
//! Why by hand: nalgebra's decompositions take their matrix by value, its
//! LU allocates a permutation for dynamic sizes, and its matrix products
//! hand larger operands to `matrixmultiply`, which allocates packing
//! buffers (found by the controller's counting-allocator test); a 400 Hz
//! loop needs all of them on the controller's own buffers. The matrices
//! here are at most a few dozen rows, so the textbook loops are fast enough.

use nalgebra::DMatrix;

/// `out = a b`.
pub(crate) fn mul_to(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let (n, m, p) = (a.nrows(), a.ncols(), b.ncols());
    debug_assert!(b.nrows() == m && out.nrows() == n && out.ncols() == p);
    out.fill(0.0);
    // Column-major: accumulate columns of a, so the inner loop runs down
    // contiguous memory.
    for j in 0..p {
        for k in 0..m {
            let s = b[(k, j)];
            if s != 0.0 {
                for i in 0..n {
                    out[(i, j)] += a[(i, k)] * s;
                }
            }
        }
    }
}

/// `out = a^T b`.
pub(crate) fn tr_mul_to(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let (m, n, p) = (a.nrows(), a.ncols(), b.ncols());
    debug_assert!(b.nrows() == m && out.nrows() == n && out.ncols() == p);
    for j in 0..p {
        for i in 0..n {
            let mut s = 0.0;
            for k in 0..m {
                s += a[(k, i)] * b[(k, j)];
            }
            out[(i, j)] = s;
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
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if d.is_nan() || d <= rel * scale {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    true
}

/// Solve `L L^T x = b` in place (`x` holds `b` on entry), `l` from
/// [`cholesky`].
pub(crate) fn cholesky_solve(l: &DMatrix<f64>, x: &mut [f64]) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[(i, k)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
}

/// [`cholesky_solve`] for every column of `x`.
pub(crate) fn cholesky_solve_columns(l: &DMatrix<f64>, x: &mut DMatrix<f64>) {
    let n = x.nrows();
    for col in x.as_mut_slice().chunks_exact_mut(n) {
        cholesky_solve(l, col);
    }
}

/// Factor `a` as `P A = L U` in place with partial pivoting (`perm[i]` the
/// original row at position `i`). Refuses (false) when a pivot falls below
/// `rel` times the largest entry.
pub(crate) fn lu(a: &mut DMatrix<f64>, perm: &mut [usize], rel: f64) -> bool {
    let n = a.nrows();
    let scale = a.amax();
    if !scale.is_finite() || scale <= 0.0 {
        return false;
    }
    for (i, p) in perm.iter_mut().enumerate() {
        *p = i;
    }
    for j in 0..n {
        let mut best = j;
        for i in j + 1..n {
            if a[(i, j)].abs() > a[(best, j)].abs() {
                best = i;
            }
        }
        let pivot = a[(best, j)].abs();
        if pivot.is_nan() || pivot <= rel * scale {
            return false;
        }
        if best != j {
            a.swap_rows(best, j);
            perm.swap(best, j);
        }
        let d = a[(j, j)];
        for i in j + 1..n {
            let f = a[(i, j)] / d;
            a[(i, j)] = f;
            if f != 0.0 {
                for k in j + 1..n {
                    a[(i, k)] -= f * a[(j, k)];
                }
            }
        }
    }
    true
}

/// Solve `A x = b` with the factors of [`lu`]; `b` is read, `x` written.
pub(crate) fn lu_solve(a: &DMatrix<f64>, perm: &[usize], b: &[f64], x: &mut [f64]) {
    let n = a.nrows();
    for i in 0..n {
        let mut s = b[perm[i]];
        for k in 0..i {
            s -= a[(i, k)] * x[k];
        }
        x[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= a[(i, k)] * x[k];
        }
        x[i] = s / a[(i, i)];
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

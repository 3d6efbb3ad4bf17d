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
    /// Rows `(unit normal in z, offset, index of the input row)`; rows that
    /// are constant on the null space (and satisfied) are left out.
    pub rows: Vec<(Vec<f64>, f64, usize)>,
}

/// Reduce `h`; `None` when the equalities are inconsistent or a constant row
/// is violated (the set is empty).
pub fn reduce(h: &HRep, tol: &Tolerances) -> Result<Option<Reduced>, PolytopeError> {
    let d = h.dim();
    let (x0, basis) = if h.n_eq() > 0 {
        let e: Vec<f64> = h.eq_rows().flat_map(|(a, _)| a.iter().copied()).collect();
        let f: Vec<f64> = h.eq_rows().map(|(_, b)| b).collect();
        let p = h.n_eq();
        let em = DMatrix::from_row_slice(p, d, &e);
        let fv = nalgebra::DVector::from_column_slice(&f);
        let pinv = em
            .clone()
            .pseudo_inverse(1e-12)
            .map_err(|e| PolytopeError::Numerical(e.to_string()))?;
        let x0 = &pinv * &fv;
        let resid = (&em * &x0 - &fv).amax();
        let fscale = f.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        if predicates::violates(resid, fscale, tol) {
            return Ok(None);
        }
        let (_, null) = linalg::row_and_null_space(&e, p, d, tol);
        (x0.iter().copied().collect::<Vec<f64>>(), null)
    } else {
        (vec![0.0; d], DMatrix::identity(d, d))
    };
    let mut rows = Vec::with_capacity(h.len());
    for (i, (a, b)) in h.rows().enumerate() {
        let an = a.iter().map(|x| x * x).sum::<f64>().sqrt();
        let av = nalgebra::DVector::from_column_slice(a);
        let az: Vec<f64> = (basis.transpose() * &av).iter().copied().collect();
        let bz = b - linalg::dot(a, &x0);
        let nz = az.iter().map(|x| x * x).sum::<f64>().sqrt();
        if an == 0.0 || nz <= 1e-12 * an {
            // Constant on the subspace: 0 <= bz.
            let slack = if an > 0.0 { bz / an } else { bz };
            if slack < -tol.feasibility * (1.0 + linalg::dot(&x0, &x0).sqrt()) {
                return Ok(None);
            }
            continue;
        }
        rows.push((az.iter().map(|x| x / nz).collect(), bz / nz, i));
    }
    dedupe(&mut rows);
    Ok(Some(Reduced { x0, basis, rows }))
}

/// Drop rows that repeat another up to rounding (unit normals within 1e-12,
/// offsets within 1e-12 of the offsets' scale), keeping the tighter. Such
/// pairs come from sums and preimages that produce one facet twice; left in,
/// they make every ray on them degenerate.
fn dedupe(rows: &mut Vec<(Vec<f64>, f64, usize)>) {
    if rows.len() < 2 {
        return;
    }
    let scale = rows.iter().fold(1.0f64, |m, r| m.max(r.1.abs()));
    let eps = 1e-12;
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by(|&a, &b| rows[a].0[0].total_cmp(&rows[b].0[0]));
    let mut drop = vec![false; rows.len()];
    for w in 0..order.len() {
        let a = order[w];
        if drop[a] {
            continue;
        }
        for &b in &order[w + 1..] {
            if rows[b].0[0] - rows[a].0[0] > eps {
                break;
            }
            if drop[b] {
                continue;
            }
            let same = rows[a]
                .0
                .iter()
                .zip(&rows[b].0)
                .all(|(x, y)| (x - y).abs() <= eps)
                && (rows[a].1 - rows[b].1).abs() <= eps * scale;
            if same {
                // Keep the tighter of the two.
                if rows[b].1 < rows[a].1 {
                    drop[a] = true;
                    break;
                }
                drop[b] = true;
            }
        }
    }
    let mut k = 0;
    rows.retain(|_| {
        k += 1;
        !drop[k - 1]
    });
}

//! Operations on polytopes: intersection, Minkowski sum, affine image and
//! preimage, projection onto coordinates, redundancy removal.

use nalgebra::DMatrix;

use super::convert::{h_to_v, v_to_h};
use super::linalg;
use super::{HRep, Polytope, PolytopeError, VRep};
use crate::tolerance::Tolerances;

/// `P ∩ Q` from H-representations.
pub fn intersect(p: &HRep, q: &HRep, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    h_to_v(&p.intersect(q)?, tol)
}

/// The irredundant form of an H-representation (facets and affine hull).
pub fn remove_redundancy(h: &HRep, tol: &Tolerances) -> Result<HRep, PolytopeError> {
    Ok(h_to_v(h, tol)?.h)
}

/// Minkowski sum `P_1 ⊕ ... ⊕ P_k` of V-polytopes (same dimension).
///
/// Pairwise: the vertices of `S ⊕ Q` are among the sums `s + q`; after each
/// pair the hull drops the sums that are not vertices, so the candidates of
/// the next step are (output so far) x (next input), never the product of
/// all inputs.
pub fn minkowski_sum(parts: &[&VRep], tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    let Some(first) = parts.first() else {
        return Err(PolytopeError::NoPoints);
    };
    let d = first.dim();
    let mut acc = v_to_h(first, tol)?;
    for q in &parts[1..] {
        if q.dim() != d {
            return Err(PolytopeError::DimensionMismatch(d, q.dim()));
        }
        if acc.is_empty() || q.is_empty() {
            return Ok(Polytope::empty(d));
        }
        let qv = v_to_h(q, tol)?;
        let mut cand = VRep::new(d);
        let mut buf = vec![0.0; d];
        for s in acc.v.points() {
            for t in qv.v.points() {
                for k in 0..d {
                    buf[k] = s[k] + t[k];
                }
                cand.push(&buf);
            }
        }
        acc = v_to_h(&cand, tol)?;
    }
    Ok(acc)
}

/// Affine image `{M x + t : x in P}` of a V-polytope (`M` is `d_out x d_in`).
pub fn affine_image(
    p: &VRep,
    m: &DMatrix<f64>,
    t: &[f64],
    tol: &Tolerances,
) -> Result<Polytope, PolytopeError> {
    if m.ncols() != p.dim() {
        return Err(PolytopeError::DimensionMismatch(m.ncols(), p.dim()));
    }
    if t.len() != m.nrows() {
        return Err(PolytopeError::DimensionMismatch(t.len(), m.nrows()));
    }
    let mut out = VRep::new(m.nrows());
    for x in p.points() {
        let y = m * nalgebra::DVector::from_column_slice(x);
        let y: Vec<f64> = y.iter().zip(t).map(|(a, b)| a + b).collect();
        out.push(&y);
    }
    v_to_h(&out, tol)
}

/// Affine preimage `{x : M x + t in P}` of an H-polytope: rows `A M x <= b - A t`.
pub fn affine_preimage(h: &HRep, m: &DMatrix<f64>, t: &[f64]) -> Result<HRep, PolytopeError> {
    if m.nrows() != h.dim() {
        return Err(PolytopeError::DimensionMismatch(m.nrows(), h.dim()));
    }
    if t.len() != m.nrows() {
        return Err(PolytopeError::DimensionMismatch(t.len(), m.nrows()));
    }
    let mut out = HRep::new(m.ncols());
    for (a, b) in h.rows() {
        let am = m.transpose() * nalgebra::DVector::from_column_slice(a);
        let am: Vec<f64> = am.iter().copied().collect();
        out.push(&am, b - linalg::dot(a, t));
    }
    for (a, b) in h.eq_rows() {
        let am = m.transpose() * nalgebra::DVector::from_column_slice(a);
        let am: Vec<f64> = am.iter().copied().collect();
        out.push_eq(&am, b - linalg::dot(a, t));
    }
    Ok(out)
}

/// Projection of an H-polytope onto the coordinates `coords` (in that order):
/// the vertices of the lift, projected, then hulled.
pub fn project(h: &HRep, coords: &[usize], tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    let lift = h_to_v(h, tol)?;
    project_vertices(&lift.v, coords, tol)
}

/// Projection of a V-polytope onto the coordinates `coords`.
pub fn project_vertices(
    v: &VRep,
    coords: &[usize],
    tol: &Tolerances,
) -> Result<Polytope, PolytopeError> {
    if let Some(&c) = coords.iter().find(|&&c| c >= v.dim()) {
        return Err(PolytopeError::DimensionMismatch(c, v.dim()));
    }
    let mut out = VRep::new(coords.len());
    let mut buf = vec![0.0; coords.len()];
    for x in v.points() {
        for (b, &c) in buf.iter_mut().zip(coords) {
            *b = x[c];
        }
        out.push(&buf);
    }
    v_to_h(&out, tol)
}

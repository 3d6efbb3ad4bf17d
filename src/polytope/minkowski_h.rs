//! The H-representation of a Minkowski sum of linear images of small
//! polytopes, `W = M_1 P_1 ⊕ ... ⊕ M_k P_k`, by facet enumeration.
//!
//! A facet of `W` (relative to its affine hull, of dimension `D`) with
//! outward normal `u` is the sum of the faces `F_i(u)` of the summands that
//! maximise `M_i^T u`, and those faces' directions span `D - 1` dimensions.
//! So every facet normal is orthogonal to the directions of some tuple of
//! faces, one per summand, whose dimensions add up to `D - 1`: enumerate the
//! tuples, take the normal they leave, and keep it when each summand's
//! maximising face really contains its face of the tuple. This avoids the
//! vertex sum and the high-dimensional hull (the paper's cdd/Qhull route),
//! whose candidate counts grow with the product of the summands' vertices.

use nalgebra::{DMatrix, DVector};

use super::linalg;
use super::{HRep, Polytope, PolytopeError};
use crate::tolerance::Tolerances;

/// A face of a summand: its vertices and an independent set of directions,
/// both already mapped by `M_i`.
struct Face {
    verts: Vec<usize>,
    dirs: Vec<DVector<f64>>,
}

/// The faces of a polytope of dimension <= 3, grouped by dimension.
fn faces(p: &Polytope, m: &DMatrix<f64>, tol: &Tolerances) -> Vec<Vec<Face>> {
    let r = p.aff_dim.max(0) as usize;
    let nv = p.n_vertices();
    let dirs_of = |verts: &[usize], dim: usize| -> Vec<DVector<f64>> {
        let x0 = p.v.point(verts[0]);
        let diffs: Vec<f64> = verts[1..]
            .iter()
            .flat_map(|&v| {
                p.v.point(v)
                    .iter()
                    .zip(x0)
                    .map(|(a, b)| a - b)
                    .collect::<Vec<_>>()
            })
            .collect();
        let pick = linalg::independent_rows(&diffs, p.dim, 0..verts.len() - 1, dim, tol);
        pick.iter()
            .map(|&i| m * DVector::from_column_slice(&diffs[i * p.dim..(i + 1) * p.dim]))
            .collect()
    };
    let mut by_dim: Vec<Vec<Face>> = (0..=r).map(|_| Vec::new()).collect();
    for v in 0..nv {
        by_dim[0].push(Face {
            verts: vec![v],
            dirs: Vec::new(),
        });
    }
    if r >= 1 {
        let all: Vec<usize> = (0..nv).collect();
        let whole = Face {
            dirs: dirs_of(&all, r),
            verts: all,
        };
        // Facets (dimension r - 1), then for r = 3 the edges.
        let facet_verts: Vec<Vec<usize>> = (0..p.n_facets()).map(|f| p.facet_vertices(f)).collect();
        if r >= 2 {
            for fv in &facet_verts {
                by_dim[r - 1].push(Face {
                    dirs: dirs_of(fv, r - 1),
                    verts: fv.clone(),
                });
            }
        }
        if r == 3 {
            for a in 0..facet_verts.len() {
                for b in a + 1..facet_verts.len() {
                    let common: Vec<usize> = facet_verts[a]
                        .iter()
                        .copied()
                        .filter(|v| facet_verts[b].contains(v))
                        .collect();
                    if common.len() >= 2 {
                        by_dim[1].push(Face {
                            dirs: dirs_of(&common, 1),
                            verts: common,
                        });
                    }
                }
            }
        }
        by_dim[r].push(whole);
    }
    by_dim
}

/// `{w : a . w <= b, e . w = c}` for `W = ⊕ M_i P_i`; all `M_i` have the same
/// number of rows `n` (the ambient dimension of `W`).
pub fn minkowski_images_h(
    parts: &[(&Polytope, &DMatrix<f64>)],
    tol: &Tolerances,
) -> Result<HRep, PolytopeError> {
    let Some((_, m0)) = parts.first() else {
        return Err(PolytopeError::NoPoints);
    };
    let n = m0.nrows();
    if parts.iter().any(|(p, _)| p.is_empty()) {
        // An empty summand: the sum is empty (0 <= -1).
        let mut h = HRep::new(n);
        h.push(&vec![0.0; n], -1.0);
        return Ok(h);
    }
    for (p, m) in parts {
        if m.nrows() != n || m.ncols() != p.dim {
            return Err(PolytopeError::DimensionMismatch(m.ncols(), p.dim));
        }
    }
    let face_sets: Vec<Vec<Vec<Face>>> = parts.iter().map(|(p, m)| faces(p, m, tol)).collect();
    // A point of W and the span of its directions.
    let mut w0 = DVector::zeros(n);
    let mut span: Vec<f64> = Vec::new();
    for ((p, m), fs) in parts.iter().zip(&face_sets) {
        w0 += *m * DVector::from_column_slice(p.v.point(0));
        if let Some(whole) = fs.last() {
            for d in &whole[0].dirs {
                span.extend(d.iter());
            }
        }
    }
    let nd = span.len() / n;
    let (dirs, normals) = linalg::row_and_null_space(&span, nd, n, tol);
    let big_d = dirs.ncols();
    let mut h = HRep::new(n);
    for c in 0..normals.ncols() {
        let e: Vec<f64> = normals.column(c).iter().copied().collect();
        h.push_eq(&e, linalg::dot(&e, w0.as_slice()));
    }
    if big_d == 0 {
        return Ok(h);
    }
    // Support of each summand in direction u (via M_i^T u) and its maximisers.
    let scale = parts
        .iter()
        .flat_map(|(p, _)| p.v.flat().iter())
        .fold(1.0f64, |a, x| a.max(x.abs()));
    let slack = tol.lp_slack() * scale * 100.0;
    let support = |i: usize, u: &DVector<f64>| -> (f64, Vec<f64>) {
        let (p, m) = parts[i];
        let t = m.transpose() * u;
        let vals: Vec<f64> = p.v.points().map(|x| linalg::dot(t.as_slice(), x)).collect();
        let best = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (best, vals)
    };
    let mut found: Vec<(Vec<f64>, f64)> = Vec::new();
    let k = parts.len();
    let dims: Vec<usize> = face_sets.iter().map(|fs| fs.len() - 1).collect();
    // Every composition of D - 1 into per-summand face dimensions.
    let mut comp = vec![0usize; k];
    loop {
        if comp.iter().sum::<usize>() == big_d - 1 {
            enumerate_tuples(
                &face_sets,
                &comp,
                &dirs,
                tol,
                &mut |u: DVector<f64>, tuple: &[usize]| {
                    for s in [1.0, -1.0] {
                        let us = &u * s;
                        let mut total = 0.0;
                        let mut ok = true;
                        for i in 0..k {
                            let (best, vals) = support(i, &us);
                            let face = &face_sets[i][comp[i]][tuple[i]];
                            if face.verts.iter().any(|&v| vals[v] < best - slack) {
                                ok = false;
                                break;
                            }
                            total += best;
                        }
                        if ok {
                            let a: Vec<f64> = us.iter().copied().collect();
                            let dup = found
                                .iter()
                                .any(|(b, _)| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-9));
                            if !dup {
                                found.push((a, total));
                            }
                        }
                    }
                },
            );
        }
        // Next composition (odometer over 0..=dims[i]).
        let mut i = 0;
        loop {
            if i == k {
                for (a, b) in &found {
                    h.push(a, *b);
                }
                return Ok(h);
            }
            comp[i] += 1;
            if comp[i] <= dims[i] {
                break;
            }
            comp[i] = 0;
            i += 1;
        }
    }
}

/// For face dimensions `comp`, every tuple of faces whose directions span
/// `D - 1` dimensions inside the span `dirs`; calls `visit(u, tuple)` with
/// the unit normal `u` they leave (in the span).
fn enumerate_tuples(
    face_sets: &[Vec<Vec<Face>>],
    comp: &[usize],
    dirs: &DMatrix<f64>,
    tol: &Tolerances,
    visit: &mut dyn FnMut(DVector<f64>, &[usize]),
) {
    let k = comp.len();
    let counts: Vec<usize> = (0..k).map(|i| face_sets[i][comp[i]].len()).collect();
    if counts.contains(&0) {
        return;
    }
    let big_d = dirs.ncols();
    let mut tuple = vec![0usize; k];
    // The faces' directions in span coordinates, computed once.
    let local: Vec<Vec<Vec<Vec<f64>>>> = (0..k)
        .map(|i| {
            face_sets[i][comp[i]]
                .iter()
                .map(|f| {
                    f.dirs
                        .iter()
                        .map(|d| (dirs.transpose() * d).iter().copied().collect())
                        .collect()
                })
                .collect()
        })
        .collect();
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(big_d);
    let rank_tol = tol.rank.max(1e-12) * 100.0;
    loop {
        // Modified Gram-Schmidt on the tuple's directions: they must be
        // independent (D - 1 of them); the normal is what they leave.
        basis.clear();
        let mut independent = true;
        'dirs: for i in 0..k {
            for d in &local[i][tuple[i]] {
                let mut v = d.clone();
                let n0 = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                for b in &basis {
                    let c: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
                    for (x, y) in v.iter_mut().zip(b) {
                        *x -= c * y;
                    }
                }
                let n1 = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                if n1 <= rank_tol * n0.max(1e-300) {
                    independent = false;
                    break 'dirs;
                }
                v.iter_mut().for_each(|x| *x /= n1);
                basis.push(v);
            }
        }
        if independent && basis.len() == big_d - 1 {
            // Orthogonalise the coordinate vector least covered by the basis.
            let mut best: Option<Vec<f64>> = None;
            let mut best_norm = 0.0;
            for j in 0..big_d {
                let mut v = vec![0.0; big_d];
                v[j] = 1.0;
                for b in &basis {
                    let c = b[j];
                    for (x, y) in v.iter_mut().zip(b) {
                        *x -= c * y;
                    }
                }
                let nv = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                if nv > best_norm {
                    best_norm = nv;
                    best = Some(v);
                }
            }
            if let Some(mut v) = best {
                // A second pass keeps it orthogonal to rounding.
                for b in &basis {
                    let c: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
                    for (x, y) in v.iter_mut().zip(b) {
                        *x -= c * y;
                    }
                }
                let u = dirs * DVector::from_vec(v);
                let norm = u.norm();
                if norm > 0.0 {
                    visit(u / norm, &tuple);
                }
            }
        }
        let mut i = 0;
        loop {
            if i == k {
                return;
            }
            tuple[i] += 1;
            if tuple[i] < counts[i] {
                break;
            }
            tuple[i] = 0;
            i += 1;
        }
    }
}

//! Reporting-level clean-up: the exact polytope of floating-point data often
//! has fans of nearly coplanar faces (normals ~1e-12 apart) and vertices a
//! rounding error apart. For a report, faces whose unit normals agree within
//! `tol.facet_normal` and offsets within `tol.facet_offset * scale` are one
//! facet, and vertices closer than `tol.facet_offset * scale` are one vertex;
//! a vertex must then lie on facets whose normals span the polytope's
//! dimension. Support values are unchanged by this (no vertex moves by more
//! than the merge distance).

use super::assemble::{self, Prune, Row};
use super::{Polytope, VRep};
use crate::tolerance::Tolerances;

/// `p` with near-coplanar facets and near-coincident vertices merged (`p`
/// itself when nothing merges).
pub fn merge_close(p: Polytope, tol: &Tolerances) -> Polytope {
    if p.is_empty() || p.aff_dim == 0 {
        return p;
    }
    let scale = p.scale();
    let d = p.dim;
    // Facet groups (greedy, in order: the first facet of a group is its representative).
    let nf = p.n_facets();
    let mut group = vec![usize::MAX; nf];
    let mut reps: Vec<usize> = Vec::with_capacity(nf);
    for f in 0..nf {
        let hit = reps.iter().position(|&r| {
            let (a, b) = (p.h.normal(f), p.h.normal(r));
            a.iter()
                .zip(b)
                .all(|(x, y)| (x - y).abs() <= tol.facet_normal)
                && (p.h.offset(f) - p.h.offset(r)).abs() <= tol.facet_offset * scale
        });
        match hit {
            Some(g) => group[f] = g,
            None => {
                group[f] = reps.len();
                reps.push(f);
            }
        }
    }
    // Vertex clusters.
    let nv = p.n_vertices();
    let mut cluster = vec![usize::MAX; nv];
    let mut vreps: Vec<usize> = Vec::with_capacity(nv);
    let close = tol.facet_offset * scale;
    for v in 0..nv {
        let x = p.v.point(v);
        let hit = vreps.iter().position(|&r| {
            p.v.point(r)
                .iter()
                .zip(x)
                .all(|(a, b)| (a - b).abs() <= close)
        });
        match hit {
            Some(c) => cluster[v] = c,
            None => {
                cluster[v] = vreps.len();
                vreps.push(v);
            }
        }
    }
    if reps.len() == nf && vreps.len() == nv {
        // Nothing to merge.
        return p;
    }
    let pts = VRep::from_points(d, vreps.iter().map(|&v| p.v.point(v)));
    let mut inc: Vec<Vec<usize>> = vec![Vec::new(); vreps.len()];
    for v in 0..nv {
        for &f in &p.incidence[v] {
            inc[cluster[v]].push(group[f]);
        }
    }
    for list in inc.iter_mut() {
        list.sort_unstable();
        list.dedup();
    }
    // Each merged facet: the representative's normal, the largest offset
    // over its vertices (so every vertex satisfies it).
    let rows: Vec<Row> = reps
        .iter()
        .enumerate()
        .map(|(g, &r)| {
            let normal = p.h.normal(r).to_vec();
            let off = (0..vreps.len())
                .filter(|&k| inc[k].binary_search(&g).is_ok())
                .map(|k| super::linalg::dot(&normal, pts.point(k)))
                .fold(p.h.offset(r), f64::max);
            Row {
                normal,
                offset: off,
            }
        })
        .collect();
    let mut out = match assemble::assemble(
        &pts,
        &rows,
        &inc,
        Prune {
            points: true,
            rows: true,
            full: false,
        },
        tol,
    ) {
        Ok(q) => q,
        Err(_) => return p,
    };
    out.exact = p.exact;
    // Keep the input's affine hull description (same set).
    out.h = rebuild_with_eqs(&out, &p);
    out
}

fn rebuild_with_eqs(out: &Polytope, p: &Polytope) -> super::HRep {
    let mut h = super::HRep::new(out.dim);
    for (a, b) in out.h.rows() {
        h.push(a, b);
    }
    for (a, b) in p.h.eq_rows() {
        h.push_eq(a, b);
    }
    h
}

//! V -> H: the facets of the convex hull of a point set, in any dimension.
//!
//! The valid inequalities `a . z <= b` of `conv(z_1..z_N)` form the cone
//! `{(a, b) : a . z_i - b <= 0}`, whose extreme rays are exactly the facets;
//! the double description method ([`super::dd`]) enumerates them. A
//! lower-dimensional point set is first brought into its affine hull (whose
//! equalities are reported), so the cone is pointed. In 3-D the dedicated
//! exact hull of [`super::hull3`] is faster; [`v_to_h`] picks it.

use num_rational::BigRational;

use super::assemble::{self, Prune, Row};
use super::dd;
use super::field::Field;
use super::hull3;
use super::linalg;
use super::{Polytope, PolytopeError, VRep};
use crate::tolerance::Tolerances;

/// Facets, vertices, incidence and affine hull of `conv(v)`.
///
/// Duplicate points, points inside and points in the relative interior of a
/// face are dropped from the vertices; coplanar points give one facet per
/// plane. Errors: [`PolytopeError::NonFinite`]. No points give the empty set.
pub fn v_to_h(v: &VRep, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    if v.has_non_finite() {
        return Err(PolytopeError::NonFinite);
    }
    if v.is_empty() {
        return Ok(Polytope::empty(v.dim()));
    }
    let hull = linalg::affine_hull(v.flat(), v.dim(), tol);
    if hull.dim() == 3 && v.dim() == 3 {
        return hull3::hull(v, tol);
    }
    v_to_h_dd(v, tol)
}

/// The double-description hull, in any dimension (also used to cross-check
/// the 3-D hull in tests).
pub fn v_to_h_dd(v: &VRep, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    if v.is_empty() {
        return Ok(Polytope::empty(v.dim()));
    }
    let p = v_to_h_dd_float(v, tol)?;
    match assemble::verify(&p, None, tol).and_then(|()| contains_all(&p, v, tol)) {
        Ok(()) => Ok(p),
        Err(_) if tol.exact_fallback => v_to_h_dd_exact(v, tol),
        Err(why) => Err(PolytopeError::Numerical(why)),
    }
}

/// Every input point satisfies every facet (the hull is not too small).
fn contains_all(p: &Polytope, v: &VRep, tol: &Tolerances) -> Result<(), String> {
    let scale = p.scale();
    for (k, x) in v.points().enumerate() {
        let viol = p.h.violation(x);
        if super::predicates::violates(viol, scale, tol) {
            return Err(format!("input point {k} is outside the hull by {viol:e}"));
        }
    }
    Ok(())
}

/// Points brought into their affine hull's coordinates, scaled to size 1.
struct Local {
    dim: usize,
    coords: Vec<f64>,
    scale: f64,
    hull: linalg::AffineHull,
}

fn localise(v: &VRep, tol: &Tolerances) -> Local {
    let hull = linalg::affine_hull(v.flat(), v.dim(), tol);
    let r = hull.dim();
    let mut coords = Vec::with_capacity(v.len() * r);
    for p in v.points() {
        let c = nalgebra::DVector::from_iterator(
            v.dim(),
            p.iter().zip(&hull.origin).map(|(a, b)| a - b),
        );
        coords.extend((hull.basis.transpose() * c).iter().copied());
    }
    let scale = coords.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let scale = if scale > 0.0 { scale } else { 1.0 };
    for c in coords.iter_mut() {
        *c /= scale;
    }
    Local {
        dim: r,
        coords,
        scale,
        hull,
    }
}

/// A facet `a . z <= b` in local coordinates, back in the ambient space.
fn facet_to_ambient(a: &[f64], b: f64, loc: &Local) -> Row {
    let av = nalgebra::DVector::from_column_slice(a);
    let n = &loc.hull.basis * av;
    let norm = n.norm();
    let normal: Vec<f64> = n.iter().map(|x| x / norm).collect();
    // a . (U^T (x - o)) / s <= b  <=>  n . x <= b s + n . o.
    let offset =
        (b * loc.scale + n.dot(&nalgebra::DVector::from_column_slice(&loc.hull.origin))) / norm;
    Row { normal, offset }
}

fn v_to_h_dd_float(v: &VRep, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    let loc = localise(v, tol);
    let r = loc.dim;
    let np = v.len();
    if r == 0 {
        return assemble::assemble(
            v,
            &[],
            &vec![Vec::new(); np],
            Prune {
                points: true,
                rows: false,
                full: false,
            },
            tol,
        )
        .map_err(PolytopeError::Numerical);
    }
    let n = r + 1;
    let mut hom = Vec::with_capacity(np * n);
    for z in loc.coords.chunks_exact(r) {
        let norm = (1.0 + z.iter().map(|x| x * x).sum::<f64>()).sqrt();
        hom.extend(z.iter().map(|x| x / norm));
        hom.push(-1.0 / norm);
    }
    let order = extreme_first_order(&loc.coords, r);
    let rays = dd::extreme_rays(&hom, n, &order, tol)
        .map_err(|e| PolytopeError::Numerical(format!("{e:?}")))?;
    finish(v, &rays, tol, |y| facet_to_ambient(&y[..r], y[r], &loc))
}

/// The polytope of the facet rays of the cone of valid inequalities: each
/// ray (converted by `row_of` from its `f64` coordinates) is a facet, and
/// its zero set lists the input points on it; the vertices are chosen among
/// the points.
fn finish<F: Field>(
    v: &VRep,
    rays: &dd::Rays<F>,
    tol: &Tolerances,
    row_of: impl Fn(&[f64]) -> Row,
) -> Result<Polytope, PolytopeError> {
    let mut rows = Vec::with_capacity(rays.len());
    let mut inc: Vec<Vec<usize>> = vec![Vec::new(); v.len()];
    for f in 0..rays.len() {
        let y: Vec<f64> = rays.ray(f).iter().map(Field::to_f64).collect();
        rows.push(row_of(&y));
        let zs = rays.zero_set(f);
        for (p, b) in inc.iter_mut().enumerate() {
            if super::bitset::words::get(zs, p) {
                b.push(f);
            }
        }
    }
    let prune = Prune {
        points: true,
        rows: false,
        full: false,
    };
    assemble::assemble(v, &rows, &inc, prune, tol).map_err(PolytopeError::Numerical)
}

/// Process extreme points first (by coordinate extremes), then the rest:
/// the initial simplex is large and interior points cut nothing.
fn extreme_first_order(coords: &[f64], r: usize) -> Vec<usize> {
    let np = coords.len() / r;

    let mut first = Vec::new();
    for j in 0..r {
        let by = |i: &usize| coords[i * r + j];
        let lo = (0..np).min_by(|a, b| by(a).total_cmp(&by(b)));
        let hi = (0..np).max_by(|a, b| by(a).total_cmp(&by(b)));
        for p in [lo, hi].into_iter().flatten() {
            if !first.contains(&p) {
                first.push(p);
            }
        }
    }
    // Then by decreasing distance from the centroid (the origin here).
    let mut rest: Vec<usize> = (0..np).filter(|p| !first.contains(p)).collect();
    rest.sort_by(|&a, &b| {
        let na: f64 = coords[a * r..(a + 1) * r].iter().map(|x| x * x).sum();
        let nb: f64 = coords[b * r..(b + 1) * r].iter().map(|x| x * x).sum();
        nb.total_cmp(&na)
    });
    first.extend(rest);
    first
}

/// The hull in exact rational arithmetic (the fallback of [`v_to_h_dd`]):
/// for a full-dimensional set the original
/// coordinates, exactly; for a flat one, its (rounded) local coordinates.
pub fn v_to_h_dd_exact(v: &VRep, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    let loc = localise(v, tol);
    let full = loc.dim == v.dim();
    let r = loc.dim;
    let np = v.len();
    let n = r + 1;
    let q = |x: f64| <BigRational as Field>::from_f64(x);
    let src: Vec<f64> = if full {
        v.flat().to_vec()
    } else {
        loc.coords.clone()
    };
    let mut hom: Vec<BigRational> = Vec::with_capacity(np * n);
    for z in src.chunks_exact(r) {
        hom.extend(z.iter().map(|&x| q(x)));
        hom.push(q(-1.0));
    }
    let order = extreme_first_order(&src, r);
    let rays = dd::extreme_rays(&hom, n, &order, tol)
        .map_err(|e| PolytopeError::Numerical(format!("exact: {e:?}")))?;
    let mut p = finish(v, &rays, tol, |y| {
        if full {
            let norm = y[..r].iter().map(|x| x * x).sum::<f64>().sqrt();
            Row {
                normal: y[..r].iter().map(|x| x / norm).collect(),
                offset: y[r] / norm,
            }
        } else {
            facet_to_ambient(&y[..r], y[r], &loc)
        }
    })?;
    p.exact = true;
    Ok(p)
}

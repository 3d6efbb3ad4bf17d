//! V -> H: the facets of the convex hull of a point set, in any dimension.
//!
//! The valid inequalities `a . z <= b` of `conv(z_1..z_N)` form the cone
//! `{(a, b) : a . z_i - b <= 0}`, whose extreme rays are exactly the facets;
//! the double description method ([`super::dd`]) enumerates them. A
//! lower-dimensional point set is first brought into its affine hull (whose
//! equalities are reported), so the cone is pointed. The checked
//! conversion, which takes the dedicated exact 3-D hull of
//! [`super::hull3`] where it decides, is [`super::convert::v_to_h`].

use num_rational::BigRational;

use super::assemble::{self, Prune, Row};
use super::dd;
use super::field::Field;
use super::linalg;
use super::{Polytope, PolytopeError, VRep};
use crate::tolerance::Tolerances;

/// Points brought into their affine hull's coordinates, each coordinate
/// scaled by its own spread to [-1, 1] (an affine map, so the hull's
/// combinatorics are those of the input; per coordinate, because one global
/// scale leaves a 1e-5 coordinate next to a 1 one and the double
/// description's sign tests then lose it).
struct Local {
    dim: usize,
    coords: Vec<f64>,
    scales: Vec<f64>,
    hull: linalg::AffineHull,
}

fn localise(v: &VRep, tol: &Tolerances) -> Local {
    let hull = linalg::affine_hull_any_scale(v.flat(), v.dim(), tol);
    let r = hull.dim();
    let mut coords = Vec::with_capacity(v.len() * r);
    for p in v.points() {
        let c = nalgebra::DVector::from_iterator(
            v.dim(),
            p.iter().zip(&hull.origin).map(|(a, b)| a - b),
        );
        coords.extend((hull.basis.transpose() * c).iter().copied());
    }
    let mut scales = vec![0.0f64; r];
    // (No coordinates when r = 0: the loops below do nothing.)
    for z in coords.chunks_exact(r.max(1)) {
        for (s, x) in scales.iter_mut().zip(z) {
            *s = s.max(x.abs());
        }
    }
    // Floored at 1e-12 of the largest, so rounding noise is not blown up.
    let top = scales.iter().fold(0.0f64, |m, s| m.max(*s));
    for s in scales.iter_mut() {
        *s = s.max(1e-12 * top);
        if *s == 0.0 {
            *s = 1.0;
        }
    }
    for z in coords.chunks_exact_mut(r.max(1)) {
        for (x, s) in z.iter_mut().zip(&scales) {
            *x /= s;
        }
    }
    Local {
        dim: r,
        coords,
        scales,
        hull,
    }
}

/// A facet `a . y <= b` in scaled local coordinates, back in the ambient
/// space: `y = S^-1 U^T (x - o)`, so `n = U S^-1 a` and `n . x <= b + n . o`.
fn facet_to_ambient(a: &[f64], b: f64, loc: &Local) -> Row {
    let av =
        nalgebra::DVector::from_iterator(a.len(), a.iter().zip(&loc.scales).map(|(x, s)| x / s));
    let n = &loc.hull.basis * av;
    let norm = n.norm();
    let normal: Vec<f64> = n.iter().map(|x| x / norm).collect();
    let offset = (b + n.dot(&nalgebra::DVector::from_column_slice(&loc.hull.origin))) / norm;
    Row { normal, offset }
}

/// The double-description hull in floating point, without checks or
/// fallback (the checked one is [`super::convert::v_to_h_dd`]).
pub fn v_to_h_dd_float(v: &VRep, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    let loc = localise(v, tol);
    let r = loc.dim;
    let np = v.len();
    if r == 0 {
        return Ok(assemble::assemble(
            v,
            &[],
            &vec![Vec::new(); np],
            Prune {
                points: true,
                rows: false,
                full: false,
            },
            tol,
        ));
    }
    let n = r + 1;
    let mut hom = Vec::with_capacity(np * n);
    for z in loc.coords.chunks_exact(r) {
        let norm = (1.0 + z.iter().map(|x| x * x).sum::<f64>()).sqrt();
        hom.extend(z.iter().map(|x| x / norm));
        hom.push(-1.0 / norm);
    }
    let order = extreme_first_order(&loc.coords, r);
    let rays = dd::extreme_rays(&hom, n, &order, tol).map_err(dd_error)?;
    finish(v, &rays, loc.hull.clone(), tol, |y| {
        facet_to_ambient(&y[..r], y[r], &loc)
    })
}

/// A failed double description of the cone of valid inequalities: too
/// large is refused as such; a cone that is not pointed (the points' hull
/// was localised, so it is) is numerical trouble.
fn dd_error(e: dd::DdError) -> PolytopeError {
    match e {
        dd::DdError::TooLarge { .. } => PolytopeError::TooLarge(e.to_string()),
        dd::DdError::NotPointed { .. } => PolytopeError::Numerical(e.to_string()),
    }
}

/// The polytope of the facet rays of the cone of valid inequalities: each
/// ray (converted by `row_of` from its `f64` coordinates) is a facet, and
/// its zero set lists the input points on it; the vertices are chosen among
/// the points.
fn finish<F: Field>(
    v: &VRep,
    rays: &dd::Rays<F>,
    hull: linalg::AffineHull,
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
    Ok(assemble::assemble_in(
        v, None, &rows, &inc, prune, hull, tol,
    ))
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

/// The hull in exact rational arithmetic (the fallback of [`super::convert::v_to_h_dd`]):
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
    // Rows as primitive integer vectors (a positive scaling each): the
    // method's arithmetic is then on integers (see `Field` for BigRational).
    for row in hom.chunks_exact_mut(n) {
        <BigRational as Field>::normalize_ray(row);
    }
    let order = extreme_first_order(&src, r);
    let rays = dd::extreme_rays(&hom, n, &order, tol).map_err(dd_error)?;
    let mut p = finish(v, &rays, loc.hull.clone(), tol, |y| {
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

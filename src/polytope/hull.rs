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
    let hull = linalg::affine_hull_any_scale(v.flat(), v.dim(), tol);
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
    let checked = |p: &Polytope| {
        assemble::verify(p, None, tol)
            .and_then(|()| contains_all(p, v, tol))
            .map_err(PolytopeError::Numerical)
            .and_then(|()| complete(p, tol))
    };
    let p = v_to_h_dd_float(v, tol)?;
    match checked(&p) {
        Ok(()) => Ok(p),
        // A check too large to run is as large for the exact hull.
        Err(e @ PolytopeError::TooLarge(_)) => Err(e),
        Err(_) if tol.exact_fallback => {
            // The exact hull's facets are exact, but which points are
            // vertices and the facet ranks are still decided in floating
            // point: a result that fails the checks is refused.
            let q = v_to_h_dd_exact(v, tol)?;
            checked(&q).map_err(|e| match e {
                PolytopeError::Numerical(why) => {
                    PolytopeError::Numerical(format!("the exact hull fails its checks too: {why}"))
                }
                e => e,
            })?;
            Ok(q)
        }
        Err(e) => Err(e),
    }
}

/// The completeness check of a hull: [`assemble::verify`] and
/// [`contains_all`] show that the facets are valid and hold every point,
/// not that none is missing (a missing facet leaves a larger polytope, with
/// a vertex that is no input point). So: at least `aff_dim + 1` vertices,
/// and above three dimensions (where [`super::hull3`] is not the hull) the
/// vertices of the facets' H-polytope are the hull's vertices. A check
/// whose enumeration is too large (some hulls of few points in 15-D have
/// facet sets whose double description passes [`dd::MAX_RAYS`]) refuses
/// the hull as [`PolytopeError::TooLarge`]: unchecked is not returned.
fn complete(p: &Polytope, tol: &Tolerances) -> Result<(), PolytopeError> {
    if p.is_empty() {
        return Ok(());
    }
    let r = p.aff_dim.max(0) as usize;
    let fail = |why: String| Err(PolytopeError::Numerical(why));
    if p.n_vertices() < r + 1 {
        return fail(format!(
            "{} vertices for a {r}-dimensional hull",
            p.n_vertices()
        ));
    }
    if r <= 3 {
        return Ok(());
    }
    // The floating-point enumeration alone: its own checks would hull the
    // result again, and that hull would come back here.
    let back = super::enumerate::h_to_v_float(&p.h, tol).map_err(|e| match e {
        PolytopeError::TooLarge(why) => PolytopeError::TooLarge(format!(
            "the completeness check of a hull of {} facets in {r}-D: {why}",
            p.n_facets()
        )),
        e => PolytopeError::Numerical(format!("the facets' own vertices: {e}")),
    })?;
    if back.n_vertices() != p.n_vertices() {
        return fail(format!(
            "the facets have {} vertices, the hull {}: a facet is missing",
            back.n_vertices(),
            p.n_vertices()
        ));
    }
    let eps = 1e-6 * p.scale();
    for x in back.v.points() {
        let near =
            p.v.points()
                .any(|y| x.iter().zip(y).all(|(a, b)| (a - b).abs() <= eps));
        if !near {
            return fail(format!(
                "the facets have a vertex {x:?} that is no hull vertex"
            ));
        }
    }
    Ok(())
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
    assemble::assemble_in(v, None, &rows, &inc, prune, hull, tol).map_err(PolytopeError::Numerical)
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

//! The checked conversions: H -> V ([`h_to_v`]) and V -> H ([`v_to_h`]),
//! each a floating-point computation ([`enumerate`], [`hull`], [`hull3`])
//! checked by the other direction and by the cheap checks of
//! [`checks`], and redone in exact arithmetic when a check fails.
//!
//! They live here, above both directions, because each one's completeness
//! check runs the other: the vertices found by an enumeration are hulled
//! again, the facets of a hull enumerated again.

use super::checks::{self, CheckError};
use super::clean;
use super::enumerate;
use super::hull;
use super::hull3;
use super::linalg;
use super::{HRep, Polytope, PolytopeError, VRep};
use crate::tolerance::Tolerances;

/// The vertices (and irredundant facets, affine hull, incidence) of `h`.
///
/// A floating-point result flatter than the equalities leave it is trusted
/// only when the rows' offsets are of comparable size (largest within
/// [`enumerate::SWAMPED_SPREAD`] of the median): rows whose offsets are swamped by one
/// huge one lose their geometry in the enumeration's scaling, and such a
/// result is decided in exact arithmetic.
///
/// Thin polytopes: the floating-point path calls a polytope flat when its
/// vertices' spread across some direction is below `tol.rank` (1e-9) of
/// their coordinates' magnitude; a flat result that fails the input's rows
/// goes to the exact path, where the dimension and the facets are decided
/// in rationals (a slab 1e-15 of its size thick, as cddlib's `kkd18_4`, is
/// returned full-dimensional, its vertices a rounding error apart). A flat
/// result that satisfies every row is returned flat.
///
/// Errors: [`PolytopeError::Unbounded`] for an unbounded set (checked by
/// LPs first in 7-D and up or from 100 rows), [`PolytopeError::TooLarge`]
/// past [`super::dd::MAX_RAYS`] intermediate rays,
/// [`PolytopeError::NonFinite`] for NaN or infinite input,
/// [`PolytopeError::InvalidTolerance`] for tolerances outside
/// [`Tolerances::check`]'s ranges. An empty set is not an error
/// (`aff_dim == -1`).
pub fn h_to_v(h: &HRep, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    tol.check().map_err(PolytopeError::InvalidTolerance)?;
    if h.has_non_finite() {
        return Err(PolytopeError::NonFinite);
    }
    // The exact polytope of rounded rows through a degenerate vertex (say
    // the facets of a simplicial hull, 40 through each vertex) has a
    // cluster of vertices a rounding error apart where the data meant one:
    // after the exact fallback they are merged as a report merges them
    // (within `tol.facet_offset` of the scale, see [`super::clean`]). A
    // merge that would leave vertices of a lower dimension than the exact
    // one is no clean-up but a different polytope (a thin one the data
    // mean, as cddlib's kkd slabs): then the exact result stands.
    let exact = |h: &HRep| {
        enumerate::h_to_v_exact(h, tol).map(|p| {
            let merged = clean::merge_close(p.clone(), tol);
            let flattened = merged.n_vertices() < p.n_vertices()
                && linalg::affine_hull(merged.v.flat(), p.dim, tol).dim() as i32 != p.aff_dim;
            if flattened { p } else { merged }
        })
    };
    match enumerate::float_enumeration(h, tol, h_to_v) {
        // Assembled with row pruning (the facet rank test is made there).
        Ok((p, doubtful)) => match checks::verify_assembled(&p, Some(h), tol).and_then(|()| {
            if p.is_empty() {
                // Nothing to verify a vertex against: the verdict needs a
                // certificate of its own.
                if enumerate::certified_empty(h, tol) {
                    Ok(())
                } else {
                    Err(checks::CheckError(
                        "the enumeration found no vertex, but no certificate shows the set empty"
                            .into(),
                    ))
                }
            } else if doubtful {
                enumeration_complete(&p, tol)
            } else {
                Ok(())
            }
        }) {
            Ok(()) => Ok(p),
            Err(why) if tol.exact_fallback => exact(h).map_err(|e| {
                if e == PolytopeError::Unbounded {
                    e
                } else {
                    why.into()
                }
            }),
            Err(why) => Err(why.into()),
        },
        Err(PolytopeError::Numerical(why)) if tol.exact_fallback => {
            exact(h).map_err(|_| PolytopeError::Numerical(why))
        }
        Err(e) => Err(e),
    }
}

/// Largest vertex count for which [`enumeration_complete`] runs (the hull of the
/// result is then cheap next to the enumeration).
pub const COMPLETENESS_MAX_VERTICES: usize = 64;

/// The completeness check of an enumeration: [`checks::verify`] shows that
/// what was found is sound, not that nothing is missing or extra. A missed
/// vertex leaves the hull of the found ones with a facet that is no facet of
/// the result (it cuts the missing corner off); a point that is not a vertex
/// is not a vertex of that hull. So the hull of the result's vertices must
/// have the result's vertices and, plane for plane (within the report
/// tolerances), its facets. Run up to [`COMPLETENESS_MAX_VERTICES`] vertices
/// and only when some vertex is degenerate (on more than `aff_dim` facets):
/// an edge from a simple vertex is checked already (the vertex-degree and
/// edge-closure checks find exactly one other vertex on it, which must then
/// be its far end), so a missed vertex whose neighbours are all simple is
/// caught there; degenerate neighbours are where those checks are weak.
/// [`h_to_v`] runs it when some sign decision of the enumeration was a close
/// call (within a factor 1000 of the zero threshold): with every decision
/// clear, rounding cannot have changed the combinatorics.
pub fn enumeration_complete(p: &Polytope, tol: &Tolerances) -> Result<(), CheckError> {
    if p.aff_dim < 1 || p.n_vertices() > COMPLETENESS_MAX_VERTICES {
        return Ok(());
    }
    let r = p.aff_dim as usize;
    if p.incidence.iter().all(|f| f.len() <= r) {
        return Ok(());
    }
    let hull = v_to_h(&p.v, tol).map_err(|e| CheckError(format!("hull of the vertices: {e}")))?;
    if hull.n_vertices() != p.n_vertices() {
        return Err(CheckError(format!(
            "only {} of the {} vertices are vertices of their hull",
            hull.n_vertices(),
            p.n_vertices()
        )));
    }
    if hull.aff_dim != p.aff_dim {
        return Err(CheckError(format!(
            "the vertices span {} dimensions, the result {}",
            hull.aff_dim, p.aff_dim
        )));
    }
    // Planes compared as report facets are: unit normals within
    // facet_normal (x10 for the hull's rounding), offsets within
    // facet_offset of the scale; near-duplicate planes count once.
    let scale = p.scale();
    let (ne, oe) = (tol.facet_normal * 10.0, tol.facet_offset * 10.0 * scale);
    let same = |a: &Polytope, f: usize, b: &Polytope, g: usize| {
        a.h.normal(f)
            .iter()
            .zip(b.h.normal(g))
            .all(|(x, y)| (x - y).abs() <= ne)
            && (a.h.offset(f) - b.h.offset(g)).abs() <= oe
    };
    for g in 0..hull.n_facets() {
        if !(0..p.n_facets()).any(|f| same(&hull, g, p, f)) {
            return Err(CheckError(format!(
                "the hull of the vertices has a facet ({:?} . x <= {:e}) that the result lacks",
                hull.h.normal(g),
                hull.h.offset(g)
            )));
        }
    }
    for f in 0..p.n_facets() {
        if !(0..hull.n_facets()).any(|g| same(p, f, &hull, g)) {
            return Err(CheckError(format!(
                "facet {f} of the result is no facet of the hull of its vertices"
            )));
        }
    }
    Ok(())
}

/// Facets, vertices, incidence and affine hull of `conv(v)`.
///
/// Duplicate points, points inside and points in the relative interior of a
/// face are dropped from the vertices; coplanar points give one facet per
/// plane. Errors: [`PolytopeError::NonFinite`],
/// [`PolytopeError::InvalidTolerance`]. No points give the empty set.
pub fn v_to_h(v: &VRep, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    tol.check().map_err(PolytopeError::InvalidTolerance)?;
    if v.has_non_finite() {
        return Err(PolytopeError::NonFinite);
    }
    if v.is_empty() {
        return Ok(Polytope::empty(v.dim()));
    }
    let span = linalg::affine_hull_any_scale(v.flat(), v.dim(), tol);
    // The 3-D hull where it decides; the double-description hull (with its
    // exact fallback) for flat sets and where grouping the 3-D hull's
    // triangles into planes met trouble.
    if span.dim() == 3
        && v.dim() == 3
        && let Some(p) = hull3::hull(v, tol)?
    {
        return Ok(p);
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
        checks::verify(p, None, tol)
            .and_then(|()| contains_all(p, v, tol))
            .map_err(PolytopeError::from)
            .and_then(|()| hull_complete(p, tol))
    };
    let p = hull::v_to_h_dd_float(v, tol)?;
    match checked(&p) {
        Ok(()) => Ok(p),
        // A check too large to run is as large for the exact hull.
        Err(e @ PolytopeError::TooLarge(_)) => Err(e),
        Err(_) if tol.exact_fallback => {
            // The exact hull's facets are exact, but which points are
            // vertices and the facet ranks are still decided in floating
            // point: a result that fails the checks is refused.
            let q = hull::v_to_h_dd_exact(v, tol)?;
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

/// The completeness check of a hull: [`checks::verify`] and
/// [`contains_all`] show that the facets are valid and hold every point,
/// not that none is missing (a missing facet leaves a larger polytope, with
/// a vertex that is no input point). So: at least `aff_dim + 1` vertices,
/// and above three dimensions (where [`hull3`] is not the hull) the
/// vertices of the facets' H-polytope are the hull's vertices. A check
/// whose enumeration is too large (some hulls of few points in 15-D have
/// facet sets whose double description passes [`super::dd::MAX_RAYS`]) refuses
/// the hull as [`PolytopeError::TooLarge`]: unchecked is not returned.
fn hull_complete(p: &Polytope, tol: &Tolerances) -> Result<(), PolytopeError> {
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
    let back = enumerate::h_to_v_float(&p.h, tol).map_err(|e| match e {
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
fn contains_all(p: &Polytope, v: &VRep, tol: &Tolerances) -> Result<(), CheckError> {
    let scale = p.scale();
    for (k, x) in v.points().enumerate() {
        let viol = p.h.violation(x);
        if super::predicates::violates(viol, scale, tol) {
            return Err(CheckError(format!(
                "input point {k} is outside the hull by {viol:e}"
            )));
        }
    }
    Ok(())
}

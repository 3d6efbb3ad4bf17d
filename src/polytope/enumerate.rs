//! H -> V: the vertices of `{x : A x <= b, E x = e}` by the double
//! description method ([`super::dd`]).
//!
//! Floating-point path: equalities are eliminated (the problem is solved in
//! their null space, so 12-D with 6 equalities is a 6-D problem), rows are
//! normalised, the polytope is scaled to size 1, and the cone
//! `{(x, t) : a.x - b t <= 0, t >= 0}` is enumerated. Its rays with `t > 0`
//! are the vertices. [`h_to_v_exact`] is the same in exact rationals; the
//! checked conversion that picks between them is [`super::convert::h_to_v`].

use num_rational::BigRational;

use super::assemble::{self, Prune};
use super::dd::{self, DdError};
use super::field::Field;
use super::linalg;
use super::predicates::{self, Sign};
use super::reduce;
use super::{HRep, Polytope, PolytopeError, VRep};
use crate::tolerance::Tolerances;

/// Dimension from which [`float_enumeration`] checks boundedness by LPs
/// before the double description.
pub const RECESSION_CHECK_DIM: usize = 7;

/// Row count from which it does so in any dimension.
pub const RECESSION_CHECK_ROWS: usize = 100;

/// Whether the reduced set is non-empty and recedes: some `z` with
/// `|z|_inf = 1` and every row `a . z <= 0` (an LP per coordinate
/// direction over that cone in a unit box, `2k` in all, warm-started), and a
/// first point found by phase 1. The double description of an unbounded
/// set finds its recession rays only at the end, after an intermediate
/// cone that can grow without limit (cddlib's 9-D example with 10^4 rows);
/// these LPs take milliseconds. A direction counts when it reaches 1e-6 of
/// the box (rounding cannot make a bounded set's recession cone that
/// wide); anything less is left to the enumeration, which decides it too.
fn recedes(red: &reduce::Reduced, k: usize, scale: f64, tol: &Tolerances) -> bool {
    let m = red.len();
    let mut a: Vec<f64> = Vec::with_capacity((m + 2 * k) * k);
    a.extend_from_slice(&red.normals[..m * k]);
    let mut b = vec![0.0; m + 2 * k];
    for j in 0..k {
        for sign in [1.0, -1.0] {
            a.extend((0..k).map(|c| if c == j { sign } else { 0.0 }));
        }
        b[m + 2 * j] = 1.0;
        b[m + 2 * j + 1] = 1.0;
    }
    let mut lp = super::lp::Simplex::new(tol);
    if lp.start(k, &a, &b, 2.0).is_err() {
        return false;
    }
    let mut c = vec![0.0; k];
    let mut found = false;
    'dirs: for j in 0..k {
        for sign in [1.0, -1.0] {
            c.fill(0.0);
            c[j] = sign;
            match lp.maximize(&c) {
                Ok(v) if v > 1e-6 => {
                    found = true;
                    break 'dirs;
                }
                Ok(_) => {}
                Err(_) => return false,
            }
        }
    }
    if !found {
        return false;
    }
    // Non-empty: phase 1 on the rows themselves, in a box far beyond the
    // offsets (a feasible set meeting the box's wall still recedes).
    let mut first = super::lp::Simplex::new(tol);
    matches!(
        first.start(k, &red.normals[..m * k], &red.offsets, 1e6 * scale),
        Ok(()) | Err(super::lp::LpError::Unbounded)
    )
}

/// Whether `h` is certified empty: by its reduction (inconsistent
/// equalities or a violated constant row, each decided beyond
/// `feasibility`), by the single point left violating a row, or by the
/// simplex's phase 1, whose empty verdict stands on a checked Farkas
/// certificate (no point within 1e6 times the offsets' scale, the radius of
/// `recedes`'s first point). The floating-point enumeration's "no
/// vertex" is otherwise unchecked: its rays' signs are rounding decisions.
pub fn certified_empty(h: &HRep, tol: &Tolerances) -> bool {
    let Ok(red) = reduce::reduce(h, tol) else {
        return false;
    };
    let Some(red) = red else {
        return true;
    };
    let k = red.basis.ncols();
    if k == 0 {
        let x0 = &red.x0;
        return h.violation(x0) > tol.feasibility * x0.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    }
    if red.is_empty() {
        return false;
    }
    let scale = red.offsets.iter().fold(1.0f64, |m, r| m.max(r.abs()));
    let m = red.len();
    let mut lp = super::lp::Simplex::new(tol);
    matches!(
        lp.start(k, &red.normals[..m * k], &red.offsets, 1e6 * scale),
        Err(super::lp::LpError::Infeasible)
    )
}

/// The floating-point path alone, without checks or fallback (for tests and
/// for callers that verify by other means).
pub fn h_to_v_float(h: &HRep, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    float_enumeration(h, tol, h_to_v_float).map(|(p, _)| p)
}

/// An H -> V conversion, for the lower-dimensional problem of a set whose
/// rows do not span (see [`float_enumeration`]).
pub type Recurse = fn(&HRep, &Tolerances) -> Result<Polytope, PolytopeError>;

/// [`h_to_v_float`], and whether any of its sign decisions was a close call
/// (see [`dd::Rays::close_calls`]): only then can rounding have made it
/// miss or invent a vertex.
///
/// A set whose rows do not span its space is empty or unbounded; which one
/// is decided by `recurse` on the rows restricted to their span (the
/// checked conversion passes itself, the float-only one itself).
pub fn float_enumeration(
    h: &HRep,
    tol: &Tolerances,
    recurse: Recurse,
) -> Result<(Polytope, bool), PolytopeError> {
    let d = h.dim();
    // 1-2. Equalities eliminated (x = x0 + N z), rows in z normalised,
    // constant rows decided.
    let Some(red) = reduce::reduce(h, tol)? else {
        return Ok((Polytope::empty(d), false));
    };
    let (x0, nbasis) = (&red.x0, &red.basis);
    let k = nbasis.ncols();
    if k == 0 {
        // A single point x0.
        if h.violation(x0) > tol.feasibility * x0.iter().fold(1.0f64, |m, x| m.max(x.abs())) {
            return Ok((Polytope::empty(d), false));
        }
        let pts = VRep::from_points(d, [x0]);
        let p = assemble::assemble(
            &pts,
            &[],
            &[Vec::new()],
            Prune {
                points: false,
                rows: false,
                full: false,
            },
            tol,
        );
        return Ok((p, false));
    }
    if red.is_empty() {
        return Err(PolytopeError::Unbounded);
    }
    let scale = red.offsets.iter().fold(0.0f64, |m, r| m.max(r.abs()));
    let scale = if scale > 0.0 { scale } else { 1.0 };
    if (k >= RECESSION_CHECK_DIM || red.len() >= RECESSION_CHECK_ROWS)
        && recedes(&red, k, scale, tol)
    {
        return Err(PolytopeError::Unbounded);
    }

    // 3. Homogeneous rows (a, -b/scale), unit length; last row: -t <= 0.
    let n = k + 1;
    let m = red.len();
    let mut hom: Vec<f64> = Vec::with_capacity((m + 1) * n);
    for (a, b, _) in red.rows() {
        let bs = -b / scale;
        let norm = (1.0 + bs * bs).sqrt();
        hom.extend(a.iter().map(|x| x / norm));
        hom.push(bs / norm);
    }
    hom.extend(std::iter::repeat_n(0.0, k));
    hom.push(-1.0);
    // Rows nearest the reference point x0 first (smallest scaled offset,
    // i.e. the largest homogeneous coordinate; rows x0 violates come
    // first), ties in lexicographic order of the normalised coefficients
    // (cddlib's default, "lexmin"). Near rows cut the initial cone where
    // the polytope is; on the FFP lifts the double description then makes
    // fewer intermediate rays than lexmin alone, which in turn keeps the
    // cones several times smaller than the input order (BENCHMARKS.md).
    let mut order: Vec<usize> = std::iter::once(m).chain(0..m).collect();
    order[1..].sort_by(|&a, &b| {
        hom[b * n + k].total_cmp(&hom[a * n + k]).then_with(|| {
            hom[a * n..(a + 1) * n]
                .iter()
                .zip(&hom[b * n..(b + 1) * n])
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        })
    });
    let rays = match dd::extreme_rays(&hom, n, &order, tol) {
        Ok(r) => r,
        Err(DdError::NotPointed { .. }) => {
            // The rows do not span: the set is empty or contains a line.
            return lineality_case(&red, k, d, tol, recurse).map(|p| (p, true));
        }
        Err(e @ DdError::TooLarge { .. }) => return Err(PolytopeError::TooLarge(e.to_string())),
    };

    // 4. Vertices from rays with t > 0; t = 0 means a recession direction.
    let mut pts = VRep::new(d);
    // The vertices in null-space coordinates too (for the facet ranks).
    let mut zpts = VRep::new(k);
    // Incidence lists in one flat array (`ends[r]` closes ray r's list).
    let mut flat: Vec<usize> = Vec::with_capacity(rays.len() * (k + 2));
    let mut ends: Vec<usize> = Vec::with_capacity(rays.len());
    let mut z = vec![0.0; k];
    let mut x = vec![0.0; d];
    for r in 0..rays.len() {
        let y = rays.ray(r);
        match predicates::sign(&y[k], tol) {
            Sign::Positive => {}
            _ => return Err(PolytopeError::Unbounded),
        }
        for (zj, yj) in z.iter_mut().zip(&y[..k]) {
            *zj = yj / y[k] * scale;
        }
        // x = x0 + N z (N column-major, d x k).
        x.copy_from_slice(x0);
        // Column c of N is a contiguous slice (nalgebra stores columns).
        for (col, &zc) in nbasis.as_slice().chunks_exact(d).zip(&z) {
            for (xi, ni) in x.iter_mut().zip(col) {
                *xi += ni * zc;
            }
        }
        pts.push(&x);
        zpts.push(&z);
        // The input rows the vertex lies on: the zero set's bits below m
        // (bit m is the homogenising row t >= 0).
        let from = flat.len();
        for (wi, &word) in rays.zero_set(r).iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                let j = wi * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if j < m {
                    flat.push(red.source[j]);
                }
            }
        }
        flat[from..].sort_unstable();
        ends.push(flat.len());
    }
    let inc: Vec<&[usize]> = (0..ends.len())
        .map(|r| &flat[if r == 0 { 0 } else { ends[r - 1] }..ends[r]])
        .collect();
    // Without a row tight at every vertex (an implicit equality) the
    // polytope spans the null space: its affine hull is x0 + span(N).
    let mut on_all = vec![u64::MAX; rays.words];
    for r in 0..rays.len() {
        for (a, z) in on_all.iter_mut().zip(rays.zero_set(r)) {
            *a &= z;
        }
    }
    let implicit = (0..m).any(|j| super::bitset::words::get(&on_all, j));
    let p = if implicit || pts.is_empty() {
        finish(h, &pts, &inc, tol)?
    } else {
        let hull = linalg::AffineHull {
            origin: x0.clone(),
            basis: nbasis.clone(),
            normals: red.space_normals.clone(),
        };
        assemble::assemble_in(
            &pts,
            Some(&zpts),
            &input_rows(h),
            &inc,
            finish_prune(),
            hull,
            tol,
        )
    };
    // A result flatter than the equalities leave it, from rows whose
    // largest offset swamps the others (a row with a rounding-noise normal
    // has a normalised offset ~1e16 times the rest; scaled by it, every
    // other row passes through the origin and the enumeration found a
    // single vertex, which the soundness checks accept: they pass for any
    // subset of the vertices), is decided again exactly. A flat result from rows of comparable offsets (a pinched
    // torque box, a friction cone with mu = 0) is what the rows say.
    if p.aff_dim >= 0 && (p.aff_dim as usize) < k && swamped(&red.offsets, scale) {
        return Err(PolytopeError::Numerical(format!(
            "the floating-point enumeration found dimension {} where the equalities leave {k}, \
             with offsets spread over more than {SWAMPED_SPREAD:e}",
            p.aff_dim
        )));
    }
    Ok((p, rays.close_calls > 0))
}

/// Offsets whose largest is more than this times their median magnitude
/// swamp the enumeration's scaling (see [`super::convert::h_to_v`]).
pub const SWAMPED_SPREAD: f64 = 1e8;

/// Whether `scale` (the largest |offset|) is more than [`SWAMPED_SPREAD`]
/// times the median non-zero |offset|.
fn swamped(offsets: &[f64], scale: f64) -> bool {
    let mut mags: Vec<f64> = offsets
        .iter()
        .map(|x| x.abs())
        .filter(|x| *x > 0.0)
        .collect();
    if mags.is_empty() {
        return false;
    }
    let mid = mags.len() / 2;
    let (_, median, _) = mags.select_nth_unstable_by(mid, f64::total_cmp);
    scale > SWAMPED_SPREAD * *median
}

/// The polytope of enumerated vertices and their incidences on the input's
/// rows: the facets are the input rows that hold enough vertices.
fn finish<L: AsRef<[usize]>>(
    h: &HRep,
    pts: &VRep,
    inc: &[L],
    tol: &Tolerances,
) -> Result<Polytope, PolytopeError> {
    Ok(assemble::assemble(
        pts,
        &input_rows(h),
        inc,
        finish_prune(),
        tol,
    ))
}

/// The affine rank of the exact points `verts` (`d` coordinates each in
/// `exact_pts`): the rank of their differences to the first.
fn exact_affine_rank(
    exact_pts: &[BigRational],
    d: usize,
    verts: &[usize],
    tol: &Tolerances,
) -> usize {
    let Some((&first, rest)) = verts.split_first() else {
        return 0;
    };
    let base = &exact_pts[first * d..(first + 1) * d];
    let mut diffs: Vec<BigRational> = Vec::with_capacity(rest.len() * d);
    for &v in rest {
        diffs.extend(
            exact_pts[v * d..(v + 1) * d]
                .iter()
                .zip(base)
                .map(|(x, y)| x.sub(y)),
        );
    }
    linalg::independent_rows(&diffs, d, 0..rest.len(), d, tol).len()
}

/// [`finish`] for exact vertices spanning `R^d`: each distinct row whose
/// vertices span a hyperplane exactly is a facet, and the assembly keeps
/// exactly those (no floating-point rank test, no affine hull).
fn full_exact(
    h: &HRep,
    pts: &VRep,
    exact_pts: &[BigRational],
    inc: &[Vec<usize>],
    tol: &Tolerances,
) -> Result<Polytope, PolytopeError> {
    let d = h.dim();
    let mut on_row: Vec<Vec<usize>> = vec![Vec::new(); h.len()];
    for (v, rows) in inc.iter().enumerate() {
        for &i in rows {
            on_row[i].push(v);
        }
    }
    let unit = input_rows(h);
    let scale = pts.flat().iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let mut facets = HRep::with_capacity(d, h.len(), 0);
    let mut index = vec![usize::MAX; h.len()];
    let mut seen: std::collections::HashSet<&[usize]> = std::collections::HashSet::new();
    for (i, verts) in on_row.iter().enumerate() {
        if verts.len() < d || !seen.insert(verts) {
            continue;
        }
        // A float rank test that finds the hyperplane is right (rounding
        // cannot spread points by the test's threshold); one that does not
        // is decided again exactly.
        if assemble::affine_rank(pts, verts, scale, d - 1, tol) + 1 < d
            && exact_affine_rank(exact_pts, d, verts, tol) + 1 < d
        {
            continue;
        }
        index[i] = facets.len();
        facets.push(unit.normal(i), unit.offset(i));
    }
    let facet_inc: Vec<Vec<usize>> = inc
        .iter()
        .map(|rows| {
            rows.iter()
                .map(|&i| index[i])
                .filter(|&f| f != usize::MAX)
                .collect()
        })
        .collect();
    let prune = Prune {
        points: false,
        rows: false,
        full: true,
    };
    Ok(assemble::assemble(pts, &facets, &facet_inc, prune, tol))
}

/// Enumerated vertices are all vertices; rows are pruned to the facets.
fn finish_prune() -> Prune {
    Prune {
        points: false,
        rows: true,
        full: false,
    }
}

/// The input's inequalities with unit normals (zero rows kept as they are;
/// they are never tight at a vertex of a bounded polytope... unless 0 <= 0),
/// in one flat [`HRep`] (no allocation per row).
fn input_rows(h: &HRep) -> HRep {
    let mut out = HRep::with_capacity(h.dim(), h.len(), 0);
    let mut unit = vec![0.0; h.dim()];
    for (a, b) in h.rows() {
        let n = a.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n > 0.0 {
            for (u, x) in unit.iter_mut().zip(a) {
                *u = x / n;
            }
            out.push(&unit, b / n);
        } else {
            out.push(a, b);
        }
    }
    out
}

/// The rows do not span `R^k`: restrict to their span; a non-empty result
/// there means the set is unbounded along the complement.
fn lineality_case(
    red: &reduce::Reduced,
    k: usize,
    d: usize,
    tol: &Tolerances,
    recurse: Recurse,
) -> Result<Polytope, PolytopeError> {
    let (span, _) = linalg::row_and_null_space(&red.normals, red.len(), k, tol);
    let mut reduced = HRep::new(span.ncols());
    for (a, b, _) in red.rows() {
        let av = nalgebra::DVector::from_column_slice(a);
        let ar: Vec<f64> = (span.transpose() * av).iter().copied().collect();
        reduced.push(&ar, b);
    }
    let p = recurse(&reduced, tol)?;
    if p.is_empty() {
        Ok(Polytope::empty(d))
    } else {
        Err(PolytopeError::Unbounded)
    }
}

/// The exact path: the same cone in rational arithmetic, equalities as pairs
/// of inequalities, no scaling (exact arithmetic needs none).
pub fn h_to_v_exact(h: &HRep, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    let d = h.dim();
    let n = d + 1;
    let q = |x: f64| <BigRational as Field>::from_f64(x);
    let mut hom: Vec<BigRational> = Vec::new();
    let mut origin: Vec<Option<usize>> = Vec::new();
    for (i, (a, b)) in h.rows().enumerate() {
        hom.extend(a.iter().map(|&x| q(x)));
        hom.push(q(-b));
        origin.push(Some(i));
    }
    for (a, b) in h.eq_rows() {
        for s in [1.0, -1.0] {
            hom.extend(a.iter().map(|&x| q(s * x)));
            hom.push(q(-s * b));
            origin.push(None);
        }
    }
    let m = origin.len();
    hom.extend(std::iter::repeat_n(q(0.0), d));
    hom.push(q(-1.0));
    // Rows as primitive integer vectors (a positive scaling each): the
    // method's arithmetic is then on integers (see `Field` for BigRational).
    for row in hom.chunks_exact_mut(n) {
        <BigRational as Field>::normalize_ray(row);
    }
    let order: Vec<usize> = std::iter::once(m).chain(0..m).collect();
    let rays = dd::extreme_rays(&hom, n, &order, tol).map_err(|e| match e {
        DdError::TooLarge { .. } => PolytopeError::TooLarge(e.to_string()),
        DdError::NotPointed { .. } => PolytopeError::Unbounded,
    })?;
    let mut pts = VRep::new(d);
    let mut inc = Vec::new();
    // The vertices exactly, for the dimension.
    let mut exact_pts: Vec<BigRational> = Vec::with_capacity(rays.len() * d);
    for r in 0..rays.len() {
        let y = rays.ray(r);
        if y[d].signum_raw() <= 0 {
            return Err(PolytopeError::Unbounded);
        }
        let xq: Vec<BigRational> = y[..d].iter().map(|v| v.div(&y[d])).collect();
        let x: Vec<f64> = xq.iter().map(Field::to_f64).collect();
        exact_pts.extend(xq);
        pts.push(&x);
        let zs = rays.zero_set(r);
        let mut b: Vec<usize> = origin
            .iter()
            .enumerate()
            .filter_map(|(j, o)| o.filter(|_| super::bitset::words::get(zs, j)))
            .collect();
        b.sort_unstable();
        inc.push(b);
    }
    // The dimension exactly: the rank of the vertices' differences in
    // rationals.
    let n_pts = pts.len();
    let all: Vec<usize> = (0..n_pts).collect();
    let rank = exact_affine_rank(&exact_pts, d, &all, tol);
    let mut p = if n_pts > 0 && rank == d {
        // Full-dimensional: no equalities, and the facets are decided
        // exactly too (a row is a facet when its vertices span a
        // hyperplane), since a polytope thinner than the float rank tests
        // resolve (cddlib's kkd family: a slab 1e-15 of its size thick)
        // would lose its side facets to them.
        full_exact(h, &pts, &exact_pts, &inc, tol)?
    } else {
        // Flat: the equalities come from the floating-point affine hull of
        // the rounded vertices, which must agree with the exact rank, else
        // the result is refused (a polytope that thin in some direction
        // while flat in another is past what the reports resolve).
        let p = finish(h, &pts, &inc, tol)?;
        if n_pts > 0 && p.aff_dim != rank as i32 {
            return Err(PolytopeError::Numerical(format!(
                "the exact vertices span {rank} dimensions, their rounded values {}",
                p.aff_dim
            )));
        }
        p
    };
    p.exact = true;
    Ok(p)
}

//! The cheap invariants every polytope the engine returns passes: vertices
//! inside every facet (and the input), facets holding enough independent
//! vertices, vertex degrees, and in 3-D the closure of facet polygons
//! along their edges. A result that fails them is recomputed exactly or
//! refused by its caller.

use super::Incidence;
use super::assemble::{Csr, affine_rank};
use super::linalg;
use super::predicates;
use super::{HRep, Polytope};
use crate::tolerance::Tolerances;

/// Why a polytope failed an invariant check: which element, and by how
/// much. Its caller recomputes the polytope exactly or refuses it (as
/// [`super::PolytopeError::Numerical`], with this message).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct CheckError(pub String);

impl From<CheckError> for super::PolytopeError {
    fn from(e: CheckError) -> Self {
        super::PolytopeError::Numerical(e.0)
    }
}

/// `Err` with this message.
fn fail<T>(message: String) -> Result<T, CheckError> {
    Err(CheckError(message))
}

/// The cheap checks every result passes: every vertex satisfies every facet,
/// equality and every extra constraint of `input`; every facet holds
/// `aff_dim` affinely independent vertices; every vertex lies on at least
/// `aff_dim` facets; in 3-D, every facet polygon meets as many other facets
/// in an edge as it has vertices (a missing facet would leave a hole).
pub fn verify(p: &Polytope, input: Option<&HRep>, tol: &Tolerances) -> Result<(), CheckError> {
    verify_checks(p, input, tol, true, &mut Buffers::default())
}

/// [`verify`] with its working memory in `b`: no allocation once the
/// buffers have grown to the polytope's size (and `input` is `None`).
pub fn verify_in(
    p: &Polytope,
    input: Option<&HRep>,
    tol: &Tolerances,
    b: &mut Buffers,
) -> Result<(), CheckError> {
    verify_checks(p, input, tol, true, b)
}

/// The working memory of [`verify_in`], kept between calls.
#[derive(Debug, Clone, Default)]
pub struct Buffers {
    verts_of: Csr,
    fill: Vec<usize>,
    own: Vec<f64>,
    xt: Vec<f64>,
    value: Vec<f64>,
    masks: Vec<u64>,
    shared: Vec<u32>,
    touched: Vec<usize>,
    /// The thin-facet test's polygon and its clipped copy.
    poly: Vec<[f64; 2]>,
    next: Vec<[f64; 2]>,
}

impl Buffers {
    /// Room for a 3-D polytope of up to `vertices` vertices and `facets`
    /// facets (each vertex on up to `facets` of them).
    pub fn reserve(&mut self, vertices: usize, facets: usize) {
        self.verts_of
            .reserve(facets, vertices.saturating_mul(facets).min(1 << 16));
        self.fill.reserve(facets + 1);
        self.own.reserve(vertices);
        self.xt.reserve(3 * vertices);
        self.masks.reserve(vertices);
        self.shared.reserve(facets);
        self.touched.reserve(facets);
        self.poly.reserve(facets + 4);
        self.next.reserve(facets + 4);
    }
}

/// [`verify`] for a polytope that [`super::assemble::assemble`] or
/// [`super::assemble::assemble_in`] built
/// with row pruning: those kept only rows whose vertices have the full
/// affine rank, by the same test on the same vertex sets at the same
/// scale, so that check is not made twice (it showed in a 12-D
/// enumeration's profile).
pub fn verify_assembled(
    p: &Polytope,
    input: Option<&HRep>,
    tol: &Tolerances,
) -> Result<(), CheckError> {
    verify_checks(p, input, tol, false, &mut Buffers::default())
}

fn verify_checks(
    p: &Polytope,
    input: Option<&HRep>,
    tol: &Tolerances,
    facet_rank: bool,
    b: &mut Buffers,
) -> Result<(), CheckError> {
    if p.is_empty() {
        return Ok(());
    }
    let scale = p.scale();
    let r = p.aff_dim as usize;
    // Vertices against the result's own facets: all pairs when that is
    // cheap, else each vertex against the facets around its neighbours
    // (local convexity; the 3-D hull is exact, this is a safety net).
    let global = p.n_vertices().saturating_mul(p.n_facets()) <= 1 << 20;
    // Incidence as lists (bit sets are wide when there are many facets).
    let facets_of = &p.incidence;
    b.verts_of
        .transpose_into(facets_of, p.n_facets(), &mut b.fill);
    let verts_of = &b.verts_of;
    let own = &mut b.own;
    own.clear();
    if global {
        p.h.violations_into(&p.v, own, &mut b.xt, &mut b.value);
    }
    let of_input = input.map(|h| h.violations(&p.v));
    for (k, x) in p.v.points().enumerate() {
        let viol = if global {
            own[k]
        } else {
            let mut worst = 0.0f64;
            for &g in &facets_of[k] {
                for &w in verts_of.row(g) {
                    for &f in &facets_of[w] {
                        worst = worst.max(linalg::dot(p.h.normal(f), x) - p.h.offset(f));
                    }
                }
            }
            worst
        };
        if predicates::violates(viol, scale, tol) {
            return fail(format!(
                "vertex {k} violates the result's own facets by {viol:e}"
            ));
        }
        if let Some(of_input) = &of_input {
            let viol = of_input[k];
            if predicates::violates(viol, scale, tol) {
                return fail(format!("vertex {k} violates the input by {viol:e}"));
            }
        }
    }
    if r == 0 {
        return Ok(());
    }
    for (k, inc) in p.incidence.iter().enumerate() {
        // Incidence must be true: a vertex on a facet satisfies it with equality.
        let x = p.v.point(k);
        for &f in inc {
            let gap = (linalg::dot(p.h.normal(f), x) - p.h.offset(f)).abs();
            if predicates::violates(gap, scale, tol) {
                return fail(format!(
                    "vertex {k} is listed on facet {f} but {gap:e} away"
                ));
            }
        }
        if inc.len() < r {
            return fail(format!(
                "vertex {k} lies on {} facets, fewer than {r}",
                inc.len()
            ));
        }
    }
    let verts = verts_of;
    for (f, vs) in verts.rows().enumerate() {
        if (vs.len() < r || (facet_rank && affine_rank(&p.v, vs, scale, r - 1, tol) + 1 < r))
            && !(r == 3
                && p.v.dim() == 3
                && thin_face_is_tight(p, f, vs, tol.feasibility * scale, &mut b.poly, &mut b.next))
        {
            return fail(format!(
                "facet {f} holds too few independent vertices ({})",
                vs.len()
            ));
        }
    }
    if r >= 4 && p.n_vertices() <= 4000 {
        // Every vertex of an r-polytope has at least r neighbours along
        // edges. A vertex lost by a wrong sign decision leaves its
        // neighbours with an edge that goes nowhere, which this sees (in
        // 3-D the edge closure below is the sharper test).
        if p.n_vertices() <= 64 && p.n_facets() <= 64 {
            vertex_degrees_one_word(facets_of, verts, p.n_facets(), r)?;
        } else {
            vertex_degrees(
                p,
                facets_of,
                verts,
                r,
                p.n_vertices() <= PAIRWISE_MAX_VERTICES,
            )?;
        }
    }
    if r == 3 && p.n_facets() <= 64 {
        // The same count by one-word facet sets: per facet, the facets on
        // two or more of its vertices (seen once, then twice).
        let masks = &mut b.masks;
        masks.clear();
        masks.extend(
            facets_of
                .iter()
                .map(|fs| fs.iter().fold(0u64, |m, &g| m | (1u64 << g))),
        );
        for (f, vs) in verts.rows().enumerate() {
            let (mut once, mut twice) = (0u64, 0u64);
            for &k in vs {
                twice |= once & masks[k];
                once |= masks[k];
            }
            let edges = (twice & !(1u64 << f)).count_ones() as usize;
            if edges != vs.len() {
                return fail(format!(
                    "facet {f} has {} vertices but meets {edges} facets in an edge",
                    vs.len()
                ));
            }
        }
    } else if r == 3 {
        // Count, per facet, the facets it shares at least two vertices with.
        let (shared, touched) = (&mut b.shared, &mut b.touched);
        shared.clear();
        shared.resize(p.n_facets(), 0);
        for (f, vs) in verts.rows().enumerate() {
            touched.clear();
            for &k in vs {
                for &g in &facets_of[k] {
                    if g != f {
                        if shared[g] == 0 {
                            touched.push(g);
                        }
                        shared[g] += 1;
                    }
                }
            }
            let edges = touched.iter().filter(|&&g| shared[g] >= 2).count();
            for &g in touched.iter() {
                shared[g] = 0;
            }
            if edges != vs.len() {
                return fail(format!(
                    "facet {f} has {} vertices but meets {edges} facets in an edge",
                    vs.len()
                ));
            }
        }
    }
    Ok(())
}

/// Up to this many vertices, [`vertex_degrees`] tests every pair of
/// vertices by facet bit sets instead of gathering neighbours.
const PAIRWISE_MAX_VERTICES: usize = 256;

/// Check that every vertex has at least `r` edge neighbours. Two vertices
/// are joined by an edge (decided combinatorially) when they share at least
/// `r - 1` facets and no third vertex lies on all of those. Candidates come
/// from the facets through each vertex (not from all pairs), and the count
/// stops at `r`. `on` is the transpose of `facets_of` (the vertices on each
/// facet).
fn vertex_degrees(
    p: &Polytope,
    facets_of: &Incidence,
    on: &Csr,
    r: usize,
    pairwise: bool,
) -> Result<(), CheckError> {
    let nv = p.n_vertices();
    let nf = p.n_facets();
    let vw = nv.div_ceil(64).max(1);
    // Per facet, the vertices on it as bits (for the "no third vertex" test).
    let mut on_bits = vec![0u64; nf * vw];
    for f in 0..nf {
        for &v in on.row(f) {
            on_bits[f * vw + v / 64] |= 1 << (v % 64);
        }
    }
    // Per vertex, its facets as bits, when all pairs of vertices are few
    // enough to test directly.
    let fw = nf.div_ceil(64).max(1);
    let facet_bits = pairwise.then(|| {
        let mut bits = vec![0u64; nv * fw];
        for (v, fs) in facets_of.iter().enumerate() {
            for &f in fs {
                bits[v * fw + f / 64] |= 1 << (f % 64);
            }
        }
        bits
    });
    let mut shared = vec![0u32; nv];
    let mut touched: Vec<usize> = Vec::new();
    let mut acc = vec![0u64; vw];
    // Prefix intersections of a simple vertex's facet sets.
    let mut pre = vec![0u64; (r + 1) * vw];
    for a in 0..nv {
        let fa = &facets_of[a];
        if fa.len() == r {
            // A simple vertex: its r edges are the sets of vertices on all
            // its facets but one, each of which must hold exactly one other
            // vertex.
            // pre[t]: vertices on fa[..t]; acc: on fa[t + 1..] (running).
            pre[..vw].fill(u64::MAX);
            for (t, &f) in fa.iter().enumerate() {
                let (done, rest) = pre.split_at_mut((t + 1) * vw);
                let src = &done[t * vw..];
                let row = &on_bits[f * vw..(f + 1) * vw];
                for ((x, y), z) in rest[..vw].iter_mut().zip(src).zip(row) {
                    *x = y & z;
                }
            }
            acc.fill(u64::MAX);
            let mut degree = 0;
            for t in (0..r).rev() {
                let mut count = 0u32;
                for (x, y) in pre[t * vw..(t + 1) * vw].iter().zip(acc.iter()) {
                    count += (x & y).count_ones();
                }
                // a itself is on all of them.
                if count == 2 {
                    degree += 1;
                }
                let row = &on_bits[fa[t] * vw..(fa[t] + 1) * vw];
                for (x, y) in acc.iter_mut().zip(row) {
                    *x &= y;
                }
            }
            if degree < r {
                return fail(format!("vertex {a} has {degree} edges, fewer than {r}"));
            }
            continue;
        }
        if let Some(bits) = &facet_bits {
            // Few vertices: every other vertex is a candidate, its shared
            // facets one AND away (cheaper than gathering neighbours).
            let fa_bits = &bits[a * fw..(a + 1) * fw];
            let mut degree = 0;
            for b in 0..nv {
                if degree >= r {
                    break;
                }
                if b == a {
                    continue;
                }
                let fb_bits = &bits[b * fw..(b + 1) * fw];
                let common: u32 = fa_bits
                    .iter()
                    .zip(fb_bits)
                    .map(|(x, y)| (x & y).count_ones())
                    .sum();
                if (common as usize) < r - 1 {
                    continue;
                }
                acc.fill(u64::MAX);
                for (wi, (x, y)) in fa_bits.iter().zip(fb_bits).enumerate() {
                    let mut w = x & y;
                    while w != 0 {
                        let f = wi * 64 + w.trailing_zeros() as usize;
                        w &= w - 1;
                        for (o, q) in acc.iter_mut().zip(&on_bits[f * vw..(f + 1) * vw]) {
                            *o &= q;
                        }
                    }
                }
                acc[a / 64] &= !(1 << (a % 64));
                acc[b / 64] &= !(1 << (b % 64));
                if acc.iter().all(|&w| w == 0) {
                    degree += 1;
                }
            }
            if degree < r {
                return fail(format!("vertex {a} has {degree} edges, fewer than {r}"));
            }
            continue;
        }
        touched.clear();
        for &f in &facets_of[a] {
            for &b in on.row(f) {
                if b != a {
                    if shared[b] == 0 {
                        touched.push(b);
                    }
                    shared[b] += 1;
                }
            }
        }
        let mut degree = 0;
        for &b in &touched {
            if degree >= r || (shared[b] as usize) < r - 1 {
                continue;
            }
            acc.iter_mut().for_each(|w| *w = u64::MAX);
            // The facets a and b share (both lists are sorted).
            let (fa, fb) = (&facets_of[a], &facets_of[b]);
            let (mut i, mut j) = (0, 0);
            while i < fa.len() && j < fb.len() {
                match fa[i].cmp(&fb[j]) {
                    std::cmp::Ordering::Less => i += 1,
                    std::cmp::Ordering::Greater => j += 1,
                    std::cmp::Ordering::Equal => {
                        let f = fa[i];
                        for (w, o) in acc.iter_mut().zip(&on_bits[f * vw..(f + 1) * vw]) {
                            *w &= o;
                        }
                        i += 1;
                        j += 1;
                    }
                }
            }
            acc[a / 64] &= !(1 << (a % 64));
            acc[b / 64] &= !(1 << (b % 64));
            if acc.iter().all(|&w| w == 0) {
                degree += 1;
            }
        }
        for &b in &touched {
            shared[b] = 0;
        }
        if degree < r {
            return fail(format!("vertex {a} has {degree} edges, fewer than {r}"));
        }
    }
    Ok(())
}

/// [`vertex_degrees`] (pairwise) for at most 64 vertices and 64 facets:
/// every vertex and facet set is one word in a register (the 12-D FFP lifts
/// have ~50 vertices and ~15 facets; the general path's slices of one word
/// cost more than the bit operations).
fn vertex_degrees_one_word(
    facets_of: &Incidence,
    on: &Csr,
    nf: usize,
    r: usize,
) -> Result<(), CheckError> {
    const W: usize = 64;
    let nv = facets_of.len();
    debug_assert!(nv <= W && nf <= W);
    let mut on_bits = [0u64; W];
    for (f, word) in on_bits.iter_mut().enumerate().take(nf) {
        for &v in on.row(f) {
            *word |= 1 << v;
        }
    }
    let mut bits = [0u64; W];
    for (word, fs) in bits.iter_mut().zip(facets_of) {
        for &f in fs {
            *word |= 1 << f;
        }
    }
    for a in 0..nv {
        let fa = &facets_of[a];
        let mut degree = 0;
        if fa.len() == r {
            // A simple vertex: its r edges are the vertex sets on all its
            // facets but one, each holding exactly one other vertex.
            let mut pre = [u64::MAX; W + 1];
            for (t, &f) in fa.iter().enumerate() {
                pre[t + 1] = pre[t] & on_bits[f];
            }
            let mut suffix = u64::MAX;
            for t in (0..r).rev() {
                // a itself is on all of them.
                if (pre[t] & suffix).count_ones() == 2 {
                    degree += 1;
                }
                suffix &= on_bits[fa[t]];
            }
        } else {
            let not_a = !(1u64 << a);
            for b in 0..nv {
                if degree >= r {
                    break;
                }
                if b == a {
                    continue;
                }
                let mut common = bits[a] & bits[b];
                if (common.count_ones() as usize) < r - 1 {
                    continue;
                }
                let mut acc = not_a & !(1u64 << b);
                while common != 0 && acc != 0 {
                    acc &= on_bits[common.trailing_zeros() as usize];
                    common &= common - 1;
                }
                if acc == 0 {
                    degree += 1;
                }
            }
        }
        if degree < r {
            return fail(format!("vertex {a} has {degree} edges, fewer than {r}"));
        }
    }
    Ok(())
}

/// Whether a 3-D facet whose vertices are (nearly) collinear is still
/// tight: the part of its plane inside every other facet (the face of the
/// H-polytope the result states) lies within `reach` of the hull of the
/// facet's vertices. The rank test alone refuses such a face, because
/// vertex-to-plane distances cannot pin a plane through a near line: it
/// could turn about that line and leave an H-polytope larger than the
/// vertices' hull. This computes that face directly (the plane clipped by
/// every other facet, in the plane's coordinates) and measures it. Genuine
/// slivers are rare (three vertices within 1e-5 N of a line: 6 in 2 x 10^6
/// random ANYmal configurations, BENCHMARKS.md, session 25), so the
/// quadratic cost does not matter. `poly` and `next` are working memory
/// (room for the facets and four more: no allocation then).
fn thin_face_is_tight(
    p: &Polytope,
    f: usize,
    vs: &[usize],
    reach: f64,
    poly: &mut Vec<[f64; 2]>,
    next: &mut Vec<[f64; 2]>,
) -> bool {
    use linalg::{cross3, dot3};
    let Some(&first) = vs.first() else {
        return false;
    };
    let at = |i: usize| -> [f64; 3] {
        let x = p.v.point(i);
        [x[0], x[1], x[2]]
    };
    let unit = |x: [f64; 3]| {
        let l = dot3(x, x).sqrt();
        x.map(|c| c / l)
    };
    let nf = p.h.normal(f);
    let nf = [nf[0], nf[1], nf[2]];
    let len = dot3(nf, nf).sqrt();
    if !(len > 0.0 && len.is_finite()) {
        return false;
    }
    let n = nf.map(|c| c / len);
    let b = p.h.offset(f) / len;
    // The plane's frame: an origin on it (the first vertex, projected) and
    // two unit directions in it.
    let x0 = at(first);
    let gap = dot3(n, x0) - b;
    let o = [x0[0] - gap * n[0], x0[1] - gap * n[1], x0[2] - gap * n[2]];
    let helper = if n[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let u = unit(cross3(n, helper));
    let w = cross3(n, u);
    // A square that holds every point within the result's scale of the
    // origin (the vertices lie in the cube of half-side `scale`).
    let half = 4.0 * p.scale();
    poly.clear();
    poly.extend([[-half, -half], [half, -half], [half, half], [-half, half]]);
    for g in (0..p.n_facets()).filter(|&g| g != f) {
        let ng = p.h.normal(g);
        let ng = [ng[0], ng[1], ng[2]];
        let (a1, a2) = (dot3(ng, u), dot3(ng, w));
        let c = p.h.offset(g) - dot3(ng, o);
        next.clear();
        for (k, &q) in poly.iter().enumerate() {
            let r = poly[(k + 1) % poly.len()];
            let (vq, vr) = (a1 * q[0] + a2 * q[1] - c, a1 * r[0] + a2 * r[1] - c);
            if vq <= 0.0 {
                next.push(q);
            }
            if (vq <= 0.0) != (vr <= 0.0) {
                let t = vq / (vq - vr);
                next.push([q[0] + t * (r[0] - q[0]), q[1] + t * (r[1] - q[1])]);
            }
        }
        std::mem::swap(poly, next);
        if poly.is_empty() {
            // The plane misses the H-polytope: the facet would be
            // redundant, not tight.
            return false;
        }
    }
    // Each corner of that face near the vertices' hull: within `reach` of
    // a segment between two of them (the hull of a near line lies within
    // its width of those segments, so this is the stricter test).
    poly.iter().all(|q| {
        let x = [
            o[0] + q[0] * u[0] + q[1] * w[0],
            o[1] + q[0] * u[1] + q[1] * w[1],
            o[2] + q[0] * u[2] + q[1] * w[2],
        ];
        vs.iter().enumerate().any(|(k, &i)| {
            vs[k..]
                .iter()
                .any(|&j| segment_distance(x, at(i), at(j)) <= reach)
        })
    })
}

/// The distance from `x` to the segment from `a` to `b`.
fn segment_distance(x: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    use linalg::{dot3, sub3};
    let (ab, ax) = (sub3(b, a), sub3(x, a));
    let l2 = dot3(ab, ab);
    let t = if l2 > 0.0 {
        (dot3(ax, ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [ax[0] - t * ab[0], ax[1] - t * ab[1], ax[2] - t * ab[2]];
    dot3(d, d).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::polytope::VRep;

    /// The cross-polytope `|x|_1 <= 1` in `d` dimensions with its vertices
    /// `±e_j` (numbered `2j`, `2j + 1`) for which `keep` holds.
    fn cross_polytope(d: usize, keep: impl Fn(usize) -> bool) -> Polytope {
        let mut h = HRep::new(d);
        let mut facets = Vec::new();
        for mask in 0..(1usize << d) {
            let a: Vec<f64> = (0..d)
                .map(|j| if mask >> j & 1 == 1 { -1.0 } else { 1.0 } / (d as f64).sqrt())
                .collect();
            h.push(&a, 1.0 / (d as f64).sqrt());
            facets.push(a);
        }
        let mut pts = Vec::new();
        let mut incidence = Vec::new();
        for v in 0..2 * d {
            if !keep(v) {
                continue;
            }
            let mut x = vec![0.0; d];
            x[v / 2] = if v % 2 == 0 { 1.0 } else { -1.0 };
            let on: Vec<usize> = (0..facets.len())
                .filter(|&f| (linalg::dot(&facets[f], &x) - 1.0 / (d as f64).sqrt()).abs() < 1e-12)
                .collect();
            pts.extend_from_slice(&x);
            incidence.push(on);
        }
        full_dimensional(h, &pts, incidence)
    }

    /// A full-dimensional polytope from its rows, vertices (flat) and
    /// incidence.
    fn full_dimensional(h: HRep, pts: &[f64], incidence: Vec<Vec<usize>>) -> Polytope {
        let d = h.dim();
        Polytope {
            dim: d,
            aff_dim: d as i32,
            h,
            v: VRep::from_points(d, pts.chunks_exact(d)),
            incidence: incidence.into(),
            exact: false,
        }
    }

    /// The d-cube `|x_j| <= 1` (simple: each vertex on d facets), with the
    /// vertices `keep` accepts (by their sign mask).
    fn hypercube(d: usize, keep: impl Fn(usize) -> bool) -> Polytope {
        let mut h = HRep::new(d);
        for j in 0..d {
            for s in [1.0, -1.0] {
                let mut a = vec![0.0; d];
                a[j] = s;
                h.push(&a, 1.0);
            }
        }
        let mut pts = Vec::new();
        let mut incidence = Vec::new();
        for mask in (0..1usize << d).filter(|&m| keep(m)) {
            let x: Vec<f64> = (0..d)
                .map(|j| if mask >> j & 1 == 1 { -1.0 } else { 1.0 })
                .collect();
            // Facet 2j is x_j <= 1, 2j + 1 is -x_j <= 1.
            incidence.push((0..d).map(|j| 2 * j + (mask >> j & 1)).collect());
            pts.extend_from_slice(&x);
        }
        full_dimensional(h, &pts, incidence)
    }

    #[test]
    fn vertex_degree_paths_agree() {
        for d in 4..=6 {
            // Degenerate vertices (on 2^(d-1) facets): one gone, every
            // other keeps at least 2d - 3 >= d edges; three left, e_1 has
            // one.
            let whole = cross_polytope(d, |_| true);
            let cut = cross_polytope(d, |v| v != 0);
            let few = cross_polytope(d, |v| v < 3);
            // Simple vertices: a cube corner gone leaves its d neighbours
            // with an edge to nowhere.
            let cube = hypercube(d, |_| true);
            let cube_cut = hypercube(d, |m| m != 5);
            let cases = [
                (&whole, true),
                (&cut, true),
                (&few, false),
                (&cube, true),
                (&cube_cut, false),
            ];
            for (p, ok) in cases {
                let on = Csr::transpose(&p.incidence, p.n_facets());
                for pairwise in [false, true] {
                    assert_eq!(
                        vertex_degrees(p, &p.incidence, &on, d, pairwise).is_ok(),
                        ok,
                        "d {d} pairwise {pairwise} vertices {}",
                        p.n_vertices()
                    );
                }
                assert!(p.n_vertices() <= 64 && p.n_facets() <= 64);
                assert_eq!(
                    vertex_degrees_one_word(&p.incidence, &on, p.n_facets(), d).is_ok(),
                    ok,
                    "d {d} one word, vertices {}",
                    p.n_vertices()
                );
            }
        }
    }

    /// A genuine sliver facet: `z >= 0` holds only `a`, `b` and `m`, which
    /// lies 6e-8 off the line `ab`: below the rank test's 1e-7 (so that test
    /// alone refuses it), above the 3-D hull's grouping threshold (2.5e-8,
    /// so the sliver is not folded into its neighbour), the gap where the
    /// refused random configurations' slivers lay. Its face of the
    /// H-polytope is the sliver itself, and the result passes.
    #[test]
    fn a_thin_facet_passes_when_its_face_is_tight() {
        let h = 6e-8;
        let pts = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, -h, 0.0],
            [0.0, 0.5, 1.0],
            [1.0, 0.5, 1.0],
            [0.5, -0.5, 1.0],
        ];
        let v = VRep::from_points(3, pts.iter().map(|p| &p[..]));
        let tol = Tolerances::default();
        let p = super::super::hull3::hull(&v, &tol)
            .expect("hull")
            .expect("3-D hull");
        let bottom = (0..p.n_facets())
            .find(|&f| p.h.normal(f)[2] < -0.999)
            .expect("a bottom facet");
        let on: Vec<usize> = (0..p.n_vertices())
            .filter(|&k| p.incidence[k].contains(&bottom))
            .collect();
        assert!(
            on.len() < 3 || affine_rank(&p.v, &on, p.scale(), 2, &tol) < 2,
            "the rank test must see a thin facet: {on:?}"
        );
        verify_checks(&p, None, &tol, true, &mut Buffers::default())
            .expect("a tight sliver passes");
    }

    /// A facet whose face is large but whose listed vertices are two (a
    /// vertex missing from the result): the thin-face test must not let it
    /// through. The wedge `0 <= x, y <= 1, z >= 0, y + z <= 1` stated with
    /// `z <= 1 + 0.5 y` instead of its slanted facet: the top facet holds
    /// the two vertices at `y = 0`, `z = 1`, and the face reaches `y = 1`.
    #[test]
    fn a_thin_vertex_set_on_a_wide_face_is_refused() {
        let mut h = HRep::new(3);
        for (n, off) in [
            ([-1.0, 0.0, 0.0], 0.0),
            ([1.0, 0.0, 0.0], 1.0),
            ([0.0, -1.0, 0.0], 0.0),
            ([0.0, 1.0, 0.0], 1.0),
            ([0.0, 0.0, -1.0], 0.0),
        ] {
            h.push(&n, off);
        }
        let l = (1.0f64 + 0.25).sqrt();
        h.push(&[0.0, -0.5 / l, 1.0 / l], 1.0 / l);
        let pts = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 1.0],
        ];
        let incidence: Vec<Vec<usize>> = pts
            .iter()
            .map(|x| {
                (0..h.len())
                    .filter(|&f| (linalg::dot(h.normal(f), x) - h.offset(f)).abs() < 1e-12)
                    .collect()
            })
            .collect();
        let flat: Vec<f64> = pts.iter().flatten().copied().collect();
        let p = full_dimensional(h, &flat, incidence);
        let err = verify_checks(
            &p,
            None,
            &Tolerances::default(),
            true,
            &mut Buffers::default(),
        )
        .expect_err("a face with a missing vertex is refused");
        assert!(err.0.contains("too few independent vertices"), "{err}");
    }
}

//! The exact 3-D convex hull: incremental (Quickhull order, conflict lists)
//! on Shewchuk's adaptive orientation predicate, so the triangulated hull is
//! exactly right for the `f64` input; then exactly coplanar triangles are
//! merged into one facet per plane.
//!
//! A point is added when it is strictly above some face. A face is visible
//! from it when the point is strictly above the face's plane, or on the plane
//! but outside the triangle; with that rule the visible region is a disk, the
//! new triangles are never degenerate, and coplanar points extend the planar
//! facet instead of piercing it.

use super::assemble::{self, Prune, Row};
use super::predicates::{self, Sign};
use super::{Polytope, PolytopeError, VRep};
use crate::tolerance::Tolerances;

#[derive(Debug, Clone)]
struct Face {
    /// Counter-clockwise seen from outside.
    v: [usize; 3],
    /// `nb[i]` is the face across edge `(v[i], v[i+1])`.
    nb: [usize; 3],
    alive: bool,
    /// First conflict point (points strictly above), linked through `Hull::next`.
    head: usize,
    /// Float plane `n . x = off`, for choosing the farthest point only.
    n: [f64; 3],
    off: f64,
}

const NONE: usize = usize::MAX;

struct Hull<'a> {
    p: &'a [[f64; 3]],
    faces: Vec<Face>,
    /// Conflict lists: next point in the same face's list.
    next: Vec<usize>,
}

impl Hull<'_> {
    fn orient(&self, f: usize, q: usize) -> Sign {
        let [a, b, c] = self.faces[f].v;
        predicates::orient3(&self.p[a], &self.p[b], &self.p[c], &self.p[q])
    }

    /// Whether `q`, known to lie on face `f`'s plane, is outside its triangle.
    fn outside_in_plane(&self, f: usize, q: usize) -> bool {
        let [a, b, c] = self.faces[f].v;
        let (pa, pb, pc) = (self.p[a], self.p[b], self.p[c]);
        let n = cross(sub(pb, pa), sub(pc, pa));
        // Drop the axis of the largest normal component: an exact projection
        // that keeps the triangle non-degenerate.
        let ax = (0..3)
            .max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
            .unwrap_or(2);
        let pr = |v: [f64; 3]| match ax {
            0 => [v[1], v[2]],
            1 => [v[2], v[0]],
            _ => [v[0], v[1]],
        };
        let s = predicates::orient2(pr(pa), pr(pb), pr(pc));
        let pq = pr(self.p[q]);
        [(pa, pb), (pb, pc), (pc, pa)].iter().any(|&(u, w)| {
            let o = predicates::orient2(pr(u), pr(w), pq);
            o != Sign::Zero && o != s
        })
    }

    fn visible(&self, f: usize, q: usize) -> bool {
        match self.orient(f, q) {
            Sign::Positive => true,
            Sign::Zero => self.outside_in_plane(f, q),
            Sign::Negative => false,
        }
    }

    /// Height of `q` above face `f`'s float plane (for picking the farthest point).
    fn height(&self, f: usize, q: usize) -> f64 {
        dot(self.faces[f].n, self.p[q]) - self.faces[f].off
    }

    fn new_face(&mut self, v: [usize; 3], nb: [usize; 3]) -> usize {
        let [a, b, c] = v;
        let n = cross(sub(self.p[b], self.p[a]), sub(self.p[c], self.p[a]));
        let off = dot(n, self.p[a]);
        self.faces.push(Face {
            v,
            nb,
            alive: true,
            head: NONE,
            n,
            off,
        });
        self.faces.len() - 1
    }

    fn push_conflict(&mut self, f: usize, q: usize) {
        self.next[q] = self.faces[f].head;
        self.faces[f].head = q;
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Four points in general position, or `None` when the set is flat.
fn initial_tetrahedron(p: &[[f64; 3]]) -> Option<[usize; 4]> {
    let n = p.len();
    let i0 = (0..n).min_by(|&a, &b| p[a][0].total_cmp(&p[b][0]))?;
    let i1 = (0..n).max_by(|&a, &b| {
        let da = sub(p[a], p[i0]);
        let db = sub(p[b], p[i0]);
        dot(da, da).total_cmp(&dot(db, db))
    })?;
    let line = sub(p[i1], p[i0]);
    let i2 = (0..n).max_by(|&a, &b| {
        let ca = cross(line, sub(p[a], p[i0]));
        let cb = cross(line, sub(p[b], p[i0]));
        dot(ca, ca).total_cmp(&dot(cb, cb))
    })?;
    let nrm = cross(line, sub(p[i2], p[i0]));
    let i3 = (0..n).max_by(|&a, &b| {
        dot(nrm, sub(p[a], p[i0]))
            .abs()
            .total_cmp(&dot(nrm, sub(p[b], p[i0])).abs())
    })?;
    if predicates::orient3(&p[i0], &p[i1], &p[i2], &p[i3]) == Sign::Zero {
        // The float choice may have missed an exact non-coplanar point.
        let i3 =
            (0..n).find(|&q| predicates::orient3(&p[i0], &p[i1], &p[i2], &p[q]) != Sign::Zero)?;
        return Some([i0, i1, i2, i3]);
    }
    Some([i0, i1, i2, i3])
}

/// The hull of a 3-D point set with one facet per plane. Falls back to the
/// double-description hull when the set is (exactly) flat.
pub fn hull(v: &VRep, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    assert_eq!(v.dim(), 3);
    let pts: Vec<[f64; 3]> = v.points().map(|q| [q[0], q[1], q[2]]).collect();
    let Some(t) = initial_tetrahedron(&pts) else {
        return super::hull::v_to_h_dd(v, tol);
    };
    let mut h = Hull {
        p: &pts,
        faces: Vec::with_capacity(pts.len() * 8 + 8),
        next: vec![NONE; pts.len()],
    };
    // Orient the tetrahedron: faces CCW from outside.
    let [a, b, c, d] =
        if predicates::orient3(&pts[t[0]], &pts[t[1]], &pts[t[2]], &pts[t[3]]) == Sign::Positive {
            [t[0], t[2], t[1], t[3]]
        } else {
            t
        };
    // With d below (a, b, c): faces abc, adb, bdc, cda. Edges: abc e0=ab,
    // e1=bc, e2=ca; adb e0=ad e1=db e2=ba; bdc e0=bd e1=dc e2=cb; cda e0=cd
    // e1=da e2=ac.
    let tet = [[a, b, c], [a, d, b], [b, d, c], [c, d, a]];
    let nbs = [[1, 2, 3], [3, 2, 0], [1, 3, 0], [2, 1, 0]];
    for (fv, nb) in tet.iter().zip(nbs) {
        h.new_face(*fv, nb);
    }
    for q in 0..pts.len() {
        if t.contains(&q) {
            continue;
        }
        if let Some(f) = (0..4).find(|&f| h.orient(f, q) == Sign::Positive) {
            h.push_conflict(f, q);
        }
    }

    let mut stack: Vec<usize> = (0..4).collect();
    let mut visible: Vec<usize> = Vec::new();
    let mut is_visible: Vec<bool> = vec![false; 4];
    let mut horizon: Vec<(usize, usize, usize)> = Vec::new();
    let mut start_of: Vec<usize> = vec![usize::MAX; pts.len()];
    let mut end_of: Vec<usize> = vec![usize::MAX; pts.len()];
    while let Some(f0) = stack.pop() {
        if !h.faces[f0].alive || h.faces[f0].head == NONE {
            continue;
        }
        let mut q = h.faces[f0].head;
        let mut best = h.height(f0, q);
        let mut x = h.next[q];
        while x != NONE {
            let hx = h.height(f0, x);
            if hx > best {
                best = hx;
                q = x;
            }
            x = h.next[x];
        }
        // Visible region by search from f0.
        visible.clear();
        is_visible.resize(h.faces.len(), false);
        visible.push(f0);
        is_visible[f0] = true;
        let mut k = 0;
        horizon.clear();
        while k < visible.len() {
            let f = visible[k];
            k += 1;
            for e in 0..3 {
                let g = h.faces[f].nb[e];
                if is_visible[g] {
                    continue;
                }
                if h.visible(g, q) {
                    is_visible[g] = true;
                    visible.push(g);
                }
            }
        }
        for &f in &visible {
            for e in 0..3 {
                let g = h.faces[f].nb[e];
                if !is_visible[g] {
                    horizon.push((h.faces[f].v[e], h.faces[f].v[(e + 1) % 3], g));
                }
            }
        }
        // New faces (a, b, q) on every horizon edge.
        let first_new = h.faces.len();
        for &(ea, eb, g) in &horizon {
            let nf = h.new_face([ea, eb, q], [g, NONE, NONE]);
            let gj = (0..3)
                .find(|&j| h.faces[g].v[j] == eb && h.faces[g].v[(j + 1) % 3] == ea)
                .expect("horizon edge in neighbour");
            h.faces[g].nb[gj] = nf;
            start_of[ea] = nf;
            end_of[eb] = nf;
        }
        for nf in first_new..h.faces.len() {
            let [ea, eb, _] = h.faces[nf].v;
            h.faces[nf].nb[1] = start_of[eb];
            h.faces[nf].nb[2] = end_of[ea];
        }
        is_visible.resize(h.faces.len(), false);
        // Reassign the conflict points of the removed faces.
        for vi in 0..visible.len() {
            let f = visible[vi];
            h.faces[f].alive = false;
            let mut x = std::mem::replace(&mut h.faces[f].head, NONE);
            while x != NONE {
                let after = h.next[x];
                if x != q
                    && let Some(nf) =
                        (first_new..h.faces.len()).find(|&nf| h.orient(nf, x) == Sign::Positive)
                {
                    h.push_conflict(nf, x);
                }
                x = after;
            }
        }
        for &f in &visible {
            is_visible[f] = false;
        }
        for nf in first_new..h.faces.len() {
            if h.faces[nf].head != NONE {
                stack.push(nf);
            }
        }
    }
    finish(&h, v, tol)
}

/// Merge exactly coplanar neighbours into facets and build the polytope.
fn finish(h: &Hull<'_>, v: &VRep, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    let nf = h.faces.len();
    // Region growing from the largest triangles: a neighbour joins a group
    // when its far vertex is exactly on the neighbour's plane, or within
    // `tol.zero` (relative to the coordinates' scale) of the seed's plane.
    // The exact hull of rounded data has fans of triangles whose normals
    // differ by ~1e-16; they are one plane.
    let scale =
        h.p.iter()
            .flat_map(|q| q.iter())
            .fold(f64::MIN_POSITIVE, |m, x| m.max(x.abs()));
    let thresh = tol.zero * scale;
    let mut seeds: Vec<usize> = (0..nf).filter(|&f| h.faces[f].alive).collect();
    let area = |f: usize| dot(h.faces[f].n, h.faces[f].n);
    seeds.sort_by(|&a, &b| area(b).total_cmp(&area(a)));
    let mut group = vec![NONE; nf];
    let mut ngroups = 0;
    let mut stack = Vec::new();
    for &seed in &seeds {
        if group[seed] != NONE {
            continue;
        }
        let n = h.faces[seed].n;
        let len = dot(n, n).sqrt();
        let un = [n[0] / len, n[1] / len, n[2] / len];
        let off = dot(un, h.p[h.faces[seed].v[0]]);
        group[seed] = ngroups;
        stack.push(seed);
        while let Some(f) = stack.pop() {
            for e in 0..3 {
                let g = h.faces[f].nb[e];
                if group[g] != NONE {
                    continue;
                }
                let other = h.faces[g]
                    .v
                    .iter()
                    .copied()
                    .find(|x| !h.faces[f].v.contains(x))
                    .expect("distinct faces");
                if h.orient(f, other) == Sign::Zero || (dot(un, h.p[other]) - off).abs() <= thresh {
                    group[g] = ngroups;
                    stack.push(g);
                }
            }
        }
        ngroups += 1;
    }
    // Groups -> rows; normal by area-weighted sum (Newell), offset the max.
    let mut normals: Vec<[f64; 3]> = vec![[0.0; 3]; ngroups];
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); ngroups];
    for f in 0..nf {
        if !h.faces[f].alive {
            continue;
        }
        let gi = group[f];
        let [a, b, c] = h.faces[f].v;
        let n = cross(sub(h.p[b], h.p[a]), sub(h.p[c], h.p[a]));
        for k in 0..3 {
            normals[gi][k] += n[k];
        }
        members[gi].push(f);
    }
    let mut rows = Vec::with_capacity(normals.len());
    let mut inc: Vec<Vec<usize>> = vec![Vec::new(); v.len()];
    for (gi, n) in normals.iter().enumerate() {
        let len = dot(*n, *n).sqrt();
        let un = [n[0] / len, n[1] / len, n[2] / len];
        let mut off = f64::NEG_INFINITY;
        for &f in &members[gi] {
            for &x in &h.faces[f].v {
                off = off.max(dot(un, h.p[x]));
                if inc[x].last() != Some(&gi) {
                    inc[x].push(gi);
                }
            }
        }
        rows.push(Row {
            normal: un.to_vec(),
            offset: off,
        });
    }
    // A point on three or more distinct facet planes of a convex polytope is
    // a vertex (two facets only meet in an edge), and every vertex is on
    // three: no rank test needed. The triangulation is exact, so the result
    // needs no further check.
    let keep: Vec<usize> = (0..v.len()).filter(|&x| inc[x].len() >= 3).collect();
    let pts = VRep::from_points(3, keep.iter().map(|&x| v.point(x)));
    let inc: Vec<Vec<usize>> = keep.iter().map(|&x| std::mem::take(&mut inc[x])).collect();
    let prune = Prune {
        points: false,
        rows: false,
    };
    assemble::assemble(&pts, &rows, &inc, prune, tol).map_err(PolytopeError::Numerical)
}

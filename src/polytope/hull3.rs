//! The exact 3-D convex hull: incremental (Quickhull order, conflict lists)
//! on Shewchuk's adaptive orientation predicate, so the triangulated hull is
//! exactly right for the `f64` input; then coplanar triangles are merged into
//! one facet per plane.
//!
//! A point is added when it is strictly above some face. A face is visible
//! from it when the point is strictly above the face's plane, or on the plane
//! but outside the triangle; with that rule the visible region is a disk, the
//! new triangles are never degenerate, and coplanar points extend the planar
//! facet instead of piercing it.
//!
//! The incremental [`Mesh`] is shared with the FFP's incremental projection
//! (`solver::project`), which inserts points as an LP finds them. It puts
//! its orientation tests on a fine grid ([`Mesh::set_grid`]): the points
//! the tests see are rounded to it, and a test is a float filter, then an
//! integer determinant, both exact, instead of the adaptive predicate's
//! expensive stages on nearly coplanar points.

use super::checks;
use super::linalg::{cross3, dot3, sub3};
use super::predicates::{self, Sign};
use super::{Polytope, PolytopeError, VRep};
use crate::tolerance::Tolerances;

/// "No face" / "no point".
pub const NONE: usize = usize::MAX;

/// A triangle of the mesh.
#[derive(Debug, Clone)]
pub struct Face {
    /// Counter-clockwise seen from outside.
    pub v: [usize; 3],
    /// `nb[i]` is the face across edge `(v[i], v[i+1])`.
    pub nb: [usize; 3],
    /// Whether the face is part of the current hull.
    pub alive: bool,
    /// First conflict point (batch hull only), linked through `Mesh::next`.
    pub head: usize,
    /// Float plane `n . x = off` (n not normalised; |n| = twice the area).
    pub n: [f64; 3],
    /// Offset of the float plane.
    pub off: f64,
}

/// A triangulated convex hull that grows one point at a time.
#[derive(Debug, Clone, Default)]
pub struct Mesh {
    /// The points (hull vertices and others). Add them with
    /// [`Mesh::push_point`] once a grid is set.
    pub p: Vec<[f64; 3]>,
    /// All faces ever made; dead ones have `alive == false`.
    pub faces: Vec<Face>,
    /// The faces the last [`Mesh::insert`] removed.
    pub removed: Vec<usize>,
    next: Vec<usize>,
    is_visible: Vec<bool>,
    horizon: Vec<(usize, usize, usize)>,
    start_of: Vec<usize>,
    end_of: Vec<usize>,
    /// Inverse step of the grid of the predicate points (a power of two;
    /// 0: no grid, the predicates see `p` itself).
    grid: f64,
    /// The points as the orientation tests see them when there is a grid:
    /// `p` rounded to it, so that nearly coplanar tests, which send the
    /// adaptive predicate to its slow stages, run in integers
    /// ([`predicates::orient3_grid`]). Every test sees the same point set,
    /// so the mesh is exactly consistent; planes, heights and the output
    /// use `p` (rounding a sliver's corners would tilt its float normal).
    g: Vec<[f64; 3]>,
    /// The grid indices of `g` (`None` beyond the grid), made once per
    /// point: an orientation test that the float filter leaves open reads
    /// them instead of converting twelve coordinates.
    gi: Vec<Option<[i64; 3]>>,
    /// What [`Mesh::polytope_into`] works in.
    buffers: Buffers,
}

impl Mesh {
    /// A mesh over `points`, with no faces yet (see [`Mesh::tetrahedron`]).
    pub fn with_points(points: Vec<[f64; 3]>) -> Self {
        Mesh {
            p: points,
            ..Mesh::default()
        }
    }

    /// Room for `points` points and `faces` faces made in all (dead ones
    /// count), and an output of `facets` facets: no allocation in
    /// [`Mesh::insert`] and [`Mesh::polytope_into`] within those sizes.
    pub fn reserve(&mut self, points: usize, faces: usize, facets: usize) {
        self.p.reserve(points);
        self.g.reserve(points);
        self.gi.reserve(points);
        self.start_of.reserve(points);
        self.end_of.reserve(points);
        self.horizon.reserve(points);
        self.faces.reserve(faces);
        self.is_visible.reserve(faces);
        self.removed.reserve(faces);
        self.next.reserve(faces);
        let b = &mut self.buffers;
        b.by_area.reserve(faces);
        b.group.reserve(faces);
        b.stack.reserve(faces);
        b.members.reserve(faces);
        for v in [&mut b.start, &mut b.fill] {
            v.reserve(facets + 1);
        }
        b.normals.reserve(facets);
        b.best_area.reserve(facets);
        b.best_face.reserve(facets);
        b.on_groups.reserve(points);
        for v in [&mut b.last, &mut b.index, &mut b.filled] {
            v.reserve(points);
        }
        b.checks.reserve(points, facets);
    }

    /// Forget all points and faces, keeping the memory (for reuse).
    pub fn clear(&mut self) {
        self.p.clear();
        self.faces.clear();
        self.removed.clear();
        self.next.clear();
        self.is_visible.clear();
        self.horizon.clear();
        self.start_of.clear();
        self.end_of.clear();
        self.grid = 0.0;
        self.g.clear();
        self.gi.clear();
    }

    /// Round the predicate points to the grid of step `1 / inv_step` (a
    /// power of two; 0 turns the grid off). Call before any face exists.
    pub fn set_grid(&mut self, inv_step: f64) {
        self.grid = inv_step;
        self.g.clear();
        self.gi.clear();
        if inv_step > 0.0 {
            for &x in &self.p {
                let s = snap(x, inv_step);
                self.g.push(s);
                self.gi.push(predicates::grid_indices(&s, inv_step));
            }
        }
    }

    /// Add a point (its index is the old `p.len()`).
    pub fn push_point(&mut self, x: [f64; 3]) {
        self.p.push(x);
        if self.grid > 0.0 {
            let s = snap(x, self.grid);
            self.g.push(s);
            self.gi.push(predicates::grid_indices(&s, self.grid));
        }
    }

    /// Remove the last point (one no face uses).
    pub fn pop_point(&mut self) {
        self.p.pop();
        if self.grid > 0.0 {
            self.g.pop();
            self.gi.pop();
        }
    }

    /// The points as the predicates see them.
    pub fn predicate_points(&self) -> &[[f64; 3]] {
        if self.grid > 0.0 { &self.g } else { &self.p }
    }

    /// Exact orientation of point `q` relative to face `f`.
    // The float filter inline (it decides nearly every test, ~340 per cold
    // solve, and the call cost a fifth of each), the other stages out of
    // line.
    #[inline(always)]
    pub fn orient(&self, f: usize, q: usize) -> Sign {
        if self.grid > 0.0 {
            let [a, b, c] = self.faces[f].v;
            let g = &self.g;
            if let Some(s) = predicates::orient3_filter(&g[a], &g[b], &g[c], &g[q]) {
                return s;
            }
        }
        self.orient_exact(f, q)
    }

    /// [`Mesh::orient`] past the float filter.
    #[cold]
    #[inline(never)]
    fn orient_exact(&self, f: usize, q: usize) -> Sign {
        let [a, b, c] = self.faces[f].v;
        let p = self.predicate_points();
        if self.grid > 0.0 {
            // `orient3_on_grid`'s later stages (its float filter has just
            // failed in `orient`): the cached indices, then (off the grid)
            // the adaptive predicate.
            let g = &self.gi;
            match (g[a], g[b], g[c], g[q]) {
                (Some(ia), Some(ib), Some(ic), Some(iq)) => {
                    predicates::orient3_indices(ia, ib, ic, iq)
                }
                _ => predicates::orient3(&p[a], &p[b], &p[c], &p[q]),
            }
        } else {
            predicates::orient3(&p[a], &p[b], &p[c], &p[q])
        }
    }

    /// [`predicates::orient2`], on the grid when there is one.
    fn orient2(&self, a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> Sign {
        if self.grid > 0.0 {
            predicates::orient2_on_grid(a, b, p, self.grid)
        } else {
            predicates::orient2(a, b, p)
        }
    }

    /// Whether `q`, known to lie on face `f`'s plane, is outside its triangle.
    fn outside_in_plane(&self, f: usize, q: usize) -> bool {
        let [a, b, c] = self.faces[f].v;
        let p = self.predicate_points();
        let (pa, pb, pc) = (p[a], p[b], p[c]);
        let n = cross3(sub3(pb, pa), sub3(pc, pa));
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
        let s = self.orient2(pr(pa), pr(pb), pr(pc));
        let pq = pr(p[q]);
        [(pa, pb), (pb, pc), (pc, pa)].iter().any(|&(u, w)| {
            let o = self.orient2(pr(u), pr(w), pq);
            o != Sign::Zero && o != s
        })
    }

    /// Whether face `f` is visible from point `q`.
    #[inline]
    pub fn visible(&self, f: usize, q: usize) -> bool {
        match self.orient(f, q) {
            Sign::Positive => true,
            Sign::Zero => self.outside_in_plane(f, q),
            Sign::Negative => false,
        }
    }

    /// Height of `q` above face `f`'s float plane (times twice the area).
    pub fn height(&self, f: usize, q: usize) -> f64 {
        dot3(self.faces[f].n, self.p[q]) - self.faces[f].off
    }

    // Inlined: called by value from `insert`, the corner and neighbour
    // arrays stay in registers (passed through memory, their 8-byte stores
    // and the 16-byte loads that copy them stalled store forwarding).
    #[inline(always)]
    fn new_face(&mut self, v: [usize; 3], nb: [usize; 3]) -> usize {
        let [a, b, c] = v;
        let n = cross3(sub3(self.p[b], self.p[a]), sub3(self.p[c], self.p[a]));
        let off = dot3(n, self.p[a]);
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

    /// Start from the tetrahedron of points `t` (not coplanar).
    pub fn tetrahedron(&mut self, t: [usize; 4]) {
        let p = self.predicate_points();
        let [a, b, c, d] =
            if predicates::orient3(&p[t[0]], &p[t[1]], &p[t[2]], &p[t[3]]) == Sign::Positive {
                [t[0], t[2], t[1], t[3]]
            } else {
                t
            };
        // With d below (a, b, c): faces abc, adb, bdc, cda.
        let tet = [[a, b, c], [a, d, b], [b, d, c], [c, d, a]];
        let nbs = [[1, 2, 3], [3, 2, 0], [1, 3, 0], [2, 1, 0]];
        self.faces.clear();
        for (fv, nb) in tet.iter().zip(nbs) {
            self.new_face(*fv, nb);
        }
    }

    /// Add point `q` (an index into `p`), seen from face `seed`: the faces
    /// visible from `q` go (listed in `removed`), new faces join `q` to the
    /// horizon. Returns the range of the new faces.
    pub fn insert(&mut self, q: usize, seed: usize) -> std::ops::Range<usize> {
        let np = self.p.len();
        if self.start_of.len() < np {
            self.start_of.resize(np, NONE);
            self.end_of.resize(np, NONE);
        }
        self.is_visible.resize(self.faces.len(), false);
        let mut visible = std::mem::take(&mut self.removed);
        visible.clear();
        visible.push(seed);
        self.is_visible[seed] = true;
        let mut k = 0;
        while k < visible.len() {
            let f = visible[k];
            k += 1;
            for e in 0..3 {
                let g = self.faces[f].nb[e];
                if !self.is_visible[g] && self.visible(g, q) {
                    self.is_visible[g] = true;
                    visible.push(g);
                }
            }
        }
        self.horizon.clear();
        for &f in &visible {
            for e in 0..3 {
                let g = self.faces[f].nb[e];
                if !self.is_visible[g] {
                    self.horizon
                        .push((self.faces[f].v[e], self.faces[f].v[(e + 1) % 3], g));
                }
            }
        }
        let first_new = self.faces.len();
        for h in 0..self.horizon.len() {
            let (ea, eb, g) = self.horizon[h];
            let nf = self.new_face([ea, eb, q], [g, NONE, NONE]);
            let gj = (0..3)
                .find(|&j| self.faces[g].v[j] == eb && self.faces[g].v[(j + 1) % 3] == ea)
                .expect("horizon edge in neighbour");
            self.faces[g].nb[gj] = nf;
            self.start_of[ea] = nf;
            self.end_of[eb] = nf;
        }
        for nf in first_new..self.faces.len() {
            let [ea, eb, _] = self.faces[nf].v;
            self.faces[nf].nb[1] = self.start_of[eb];
            self.faces[nf].nb[2] = self.end_of[ea];
        }
        for &f in &visible {
            self.faces[f].alive = false;
            self.is_visible[f] = false;
        }
        self.is_visible.resize(self.faces.len(), false);
        self.removed = visible;
        first_new..self.faces.len()
    }

    /// Group the live faces into planar facets: region growing from the
    /// largest triangles; a neighbour joins when its far vertex is within
    /// `thresh` of the seed's unit plane.
    /// Writes the group of every face (`NONE` for dead faces) into
    /// `b.group` and returns the count.
    fn planar_groups(&self, thresh: f64, b: &mut Buffers) -> usize {
        let nf = self.faces.len();
        // Largest first, the lower face index among equals: one integer key
        // per face, the area's bits complemented (non-negative floats order
        // as their bits), then the index.
        b.by_area.clear();
        b.by_area
            .extend((0..nf).filter(|&f| self.faces[f].alive).map(|f| {
                let area = dot3(self.faces[f].n, self.faces[f].n);
                (u128::from(!super::total_key(area) as u64) << 64) | f as u128
            }));
        b.by_area.sort_unstable();
        let group = &mut b.group;
        group.clear();
        group.resize(nf, NONE);
        let mut ngroups = 0;
        let stack = &mut b.stack;
        stack.clear();
        for &key in &b.by_area {
            let seed = key as u64 as usize;
            if group[seed] != NONE {
                continue;
            }
            let n = self.faces[seed].n;
            let len = dot3(n, n).sqrt();
            let un = [n[0] / len, n[1] / len, n[2] / len];
            let off = dot3(un, self.p[self.faces[seed].v[0]]);
            group[seed] = ngroups;
            stack.push(seed);
            while let Some(f) = stack.pop() {
                for e in 0..3 {
                    let g = self.faces[f].nb[e];
                    if group[g] != NONE {
                        continue;
                    }
                    let other = self.faces[g]
                        .v
                        .iter()
                        .copied()
                        .find(|x| !self.faces[f].v.contains(x))
                        .expect("distinct faces");
                    // Distance to the seed's plane only: exact coplanarity
                    // with the neighbour would chain through slivers (a
                    // sliver on the crease of two planes is exactly coplanar
                    // with faces of the other plane).
                    if (dot3(un, self.p[other]) - off).abs() <= thresh {
                        group[g] = ngroups;
                        stack.push(g);
                    }
                }
            }
            ngroups += 1;
        }
        ngroups
    }

    /// The polytope of the mesh: one facet per planar group (the largest
    /// triangle's normal, offset the largest over its vertices), vertices the points on
    /// three or more groups (on a convex polytope two facets meet only in an
    /// edge, so three distinct planes through a point make it a vertex).
    pub fn polytope(&mut self, thresh: f64, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
        let mut out = Polytope::empty(3);
        self.polytope_into(thresh, tol, &mut out)?;
        Ok(out)
    }

    /// [`Mesh::polytope`] into `out`, reusing its memory and the mesh's
    /// buffers: no allocation once they have grown to the problem's size.
    /// On an error `out` holds the unchecked polytope.
    pub fn polytope_into(
        &mut self,
        thresh: f64,
        tol: &Tolerances,
        out: &mut Polytope,
    ) -> Result<(), PolytopeError> {
        // Taken out for the build, which reads the mesh beside them.
        let mut b = std::mem::take(&mut self.buffers);
        // A group's vertices lie within `2 thresh` of its plane (within
        // `thresh` of its seed triangle's), and the checks below allow
        // `feasibility` times the vertices' scale (which the points' is:
        // every point lies in the vertices' hull). The projection's `thresh`
        // follows the LP's offsets, which can be a hundred times the FFP's
        // extent: uncapped, it grouped triangles whose far vertices the
        // checks then found off the plane, and the solve was refused (7 of
        // 10^5 random ANYmal C configurations, 6 of ANYmal B; 0 of each
        // with the cap: BENCHMARKS.md, session 24). Triangles the cap keeps
        // apart stay facets of their own (the report's merge may join them).
        let pscale = self.p.iter().flatten().fold(1.0f64, |m, x| m.max(x.abs()));
        let thresh = thresh.min(0.25 * tol.feasibility * pscale);
        self.build_polytope(thresh, &mut b, out);
        // The triangulation is exact but the grouping into planes uses a
        // tolerance: check the result where that is cheap (all pairs up to
        // 10^6 vertex-facet tests).
        let checked = if out.n_vertices() * out.n_facets() <= 1 << 20 {
            checks::verify_in(out, None, tol, &mut b.checks)
        } else {
            Ok(())
        };
        self.buffers = b;
        Ok(checked?)
    }

    /// After [`Mesh::polytope_into`]: the face whose plane output facet
    /// `g` took (its group's largest).
    pub fn facet_face(&self, g: usize) -> usize {
        self.buffers.best_face.get(g).copied().unwrap_or(NONE)
    }

    /// After [`Mesh::polytope_into`]: the faces grouped into output facet
    /// `g`, in face order.
    pub fn facet_faces(&self, g: usize) -> &[usize] {
        let b = &self.buffers;
        match (b.start.get(g), b.start.get(g + 1)) {
            (Some(&s), Some(&e)) => &b.members[s..e],
            _ => &[],
        }
    }

    /// After [`Mesh::polytope_into`]: the output vertex point `x` became
    /// ([`NONE`] when it is no vertex).
    pub fn vertex_of_point(&self, x: usize) -> usize {
        self.buffers.index.get(x).copied().unwrap_or(NONE)
    }

    fn build_polytope(&self, thresh: f64, b: &mut Buffers, out: &mut Polytope) {
        let ngroups = self.planar_groups(thresh, b);
        let group = &b.group;
        // Each group's normal is its largest triangle's (the most accurate
        // one; an area-weighted sum would let slivers tilt it).
        b.normals.clear();
        b.normals.resize(ngroups, [0.0; 3]);
        b.best_area.clear();
        b.best_area.resize(ngroups, -1.0);
        b.best_face.clear();
        b.best_face.resize(ngroups, NONE);
        for (f, face) in self.faces.iter().enumerate() {
            if !face.alive {
                continue;
            }
            let gi = group[f];
            let area = dot3(face.n, face.n);
            if area > b.best_area[gi] {
                b.best_area[gi] = area;
                b.best_face[gi] = f;
                b.normals[gi] = face.n;
            }
        }
        // The live faces by group, in face order (a counting sort: the
        // groups are 0..ngroups).
        let start = &mut b.start;
        start.clear();
        start.resize(ngroups + 1, 0);
        for (f, face) in self.faces.iter().enumerate() {
            if face.alive {
                start[group[f] + 1] += 1;
            }
        }
        for g in 0..ngroups {
            start[g + 1] += start[g];
        }
        b.members.clear();
        b.members.resize(start[ngroups], 0);
        b.fill.clear();
        b.fill.extend_from_slice(start);
        for (f, face) in self.faces.iter().enumerate() {
            if face.alive {
                b.members[b.fill[group[f]]] = f;
                b.fill[group[f]] += 1;
            }
        }
        let (start, members) = (&b.start, &b.members);
        // One row per group (offset the largest over its points); per point,
        // the number of groups it is on.
        let np = self.p.len();
        out.dim = 3;
        out.aff_dim = 3;
        out.exact = false;
        out.h.reset(3);
        out.h.reserve(ngroups, 0);
        b.on_groups.clear();
        b.on_groups.resize(np, 0);
        b.last.clear();
        b.last.resize(np, NONE);
        for (gi, n) in b.normals.iter().enumerate() {
            let len = dot3(*n, *n).sqrt();
            let un = [n[0] / len, n[1] / len, n[2] / len];
            let mut off = f64::NEG_INFINITY;
            for &f in &members[start[gi]..start[gi + 1]] {
                for &x in &self.faces[f].v {
                    off = off.max(dot3(un, self.p[x]));
                    if b.last[x] != gi {
                        b.last[x] = gi;
                        b.on_groups[x] += 1;
                    }
                }
            }
            out.h.push(&un, off);
        }
        // Vertices on three distinct planes of a convex polytope span 3-D, so
        // the polytope is built as it stands (every group is a facet, its
        // vertices the kept points on it); the checks confirm it.
        b.index.clear();
        b.index.resize(np, NONE);
        out.v.reset(3);
        out.v
            .reserve(b.on_groups.iter().filter(|&&c| c >= 3).count());
        let mut kept = 0;
        for x in 0..np {
            if b.on_groups[x] >= 3 {
                b.index[x] = kept;
                kept += 1;
                out.v.push(&self.p[x]);
            }
        }
        // Each kept point's groups in increasing order, its list sized by
        // its group count (the same first-visit rule fills it).
        let on_groups = &b.on_groups;
        out.incidence.clear();
        out.incidence.reserve(
            kept,
            on_groups
                .iter()
                .filter(|&&c| c >= 3)
                .map(|&c| c as usize)
                .sum(),
        );
        out.incidence.reset_with_counts(
            (0..np)
                .filter(|&x| on_groups[x] >= 3)
                .map(|x| on_groups[x] as usize),
        );
        b.filled.clear();
        b.filled.resize(kept, 0);
        b.last.fill(NONE);
        for gi in 0..ngroups {
            for &f in &members[start[gi]..start[gi + 1]] {
                for &x in &self.faces[f].v {
                    let k = b.index[x];
                    if k != NONE && b.last[x] != gi {
                        b.last[x] = gi;
                        out.incidence.set(k, b.filled[k], gi);
                        b.filled[k] += 1;
                    }
                }
            }
        }
    }
}

/// The buffers of [`Mesh::polytope_into`], kept between calls.
#[derive(Debug, Clone, Default)]
struct Buffers {
    by_area: Vec<u128>,
    group: Vec<usize>,
    stack: Vec<usize>,
    normals: Vec<[f64; 3]>,
    best_area: Vec<f64>,
    best_face: Vec<usize>,
    start: Vec<usize>,
    members: Vec<usize>,
    fill: Vec<usize>,
    on_groups: Vec<u32>,
    last: Vec<usize>,
    index: Vec<usize>,
    filled: Vec<usize>,
    checks: checks::Buffers,
}

/// `x` rounded to the grid of step `1 / inv_step` (a power of two, so the
/// scaling is exact).
fn snap(x: [f64; 3], inv_step: f64) -> [f64; 3] {
    x.map(|v| (v * inv_step).round() / inv_step)
}

/// Four points in general position, or `None` when the set is flat.
pub fn initial_tetrahedron(p: &[[f64; 3]]) -> Option<[usize; 4]> {
    let n = p.len();
    let i0 = (0..n).min_by(|&a, &b| p[a][0].total_cmp(&p[b][0]))?;
    let i1 = (0..n).max_by(|&a, &b| {
        let da = sub3(p[a], p[i0]);
        let db = sub3(p[b], p[i0]);
        dot3(da, da).total_cmp(&dot3(db, db))
    })?;
    let line = sub3(p[i1], p[i0]);
    let i2 = (0..n).max_by(|&a, &b| {
        let ca = cross3(line, sub3(p[a], p[i0]));
        let cb = cross3(line, sub3(p[b], p[i0]));
        dot3(ca, ca).total_cmp(&dot3(cb, cb))
    })?;
    let nrm = cross3(line, sub3(p[i2], p[i0]));
    let i3 = (0..n).max_by(|&a, &b| {
        dot3(nrm, sub3(p[a], p[i0]))
            .abs()
            .total_cmp(&dot3(nrm, sub3(p[b], p[i0])).abs())
    })?;
    if predicates::orient3(&p[i0], &p[i1], &p[i2], &p[i3]) == Sign::Zero {
        // The float choice may have missed an exact non-coplanar point.
        let i3 =
            (0..n).find(|&q| predicates::orient3(&p[i0], &p[i1], &p[i2], &p[q]) != Sign::Zero)?;
        return Some([i0, i1, i2, i3]);
    }
    Some([i0, i1, i2, i3])
}

/// The hull of a 3-D point set with one facet per plane; `None` when this
/// hull cannot give it: the set is (exactly) flat, or grouping the
/// triangles into planes met numerical trouble (the caller,
/// [`super::convert::v_to_h`], then takes the double-description hull).
pub fn hull(v: &VRep, tol: &Tolerances) -> Result<Option<Polytope>, PolytopeError> {
    assert_eq!(v.dim(), 3);
    let pts: Vec<[f64; 3]> = v.points().map(|q| [q[0], q[1], q[2]]).collect();
    let Some(t) = initial_tetrahedron(&pts) else {
        return Ok(None);
    };
    let n = pts.len();
    let mut h = Mesh {
        p: pts,
        faces: Vec::with_capacity(n * 8 + 8),
        next: vec![NONE; n],
        ..Mesh::default()
    };
    h.tetrahedron(t);
    for q in 0..n {
        if t.contains(&q) {
            continue;
        }
        if let Some(f) = (0..4).find(|&f| h.orient(f, q) == Sign::Positive) {
            h.next[q] = h.faces[f].head;
            h.faces[f].head = q;
        }
    }
    let mut stack: Vec<usize> = (0..4).collect();
    while let Some(f0) = stack.pop() {
        if !h.faces[f0].alive || h.faces[f0].head == NONE {
            continue;
        }
        // The farthest conflict point of f0.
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
        let new = h.insert(q, f0);
        // Reassign the conflict points of the removed faces.
        for vi in 0..h.removed.len() {
            let f = h.removed[vi];
            let mut x = std::mem::replace(&mut h.faces[f].head, NONE);
            while x != NONE {
                let after = h.next[x];
                if x != q
                    && let Some(nf) = new.clone().find(|&nf| h.orient(nf, x) == Sign::Positive)
                {
                    h.next[x] = h.faces[nf].head;
                    h.faces[nf].head = x;
                }
                x = after;
            }
        }
        for nf in new {
            if h.faces[nf].head != NONE {
                stack.push(nf);
            }
        }
    }
    // Triangles of the exact hull of rounded data form fans whose normals
    // differ by ~1e-16: group within tol.zero of the coordinates' scale.
    let scale =
        h.p.iter()
            .flat_map(|q| q.iter())
            .fold(f64::MIN_POSITIVE, |m, x| m.max(x.abs()));
    match h.polytope(tol.zero * scale, tol) {
        Ok(p) => Ok(Some(p)),
        Err(PolytopeError::Numerical(_)) => Ok(None),
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mesh of `pts` by insertion in order (each point outside the
    /// hull so far goes in), as the projection builds it.
    fn mesh_of(pts: &[[f64; 3]]) -> Mesh {
        let mut mesh = Mesh::default();
        for &x in pts {
            mesh.push_point(x);
        }
        let t = initial_tetrahedron(mesh.predicate_points()).unwrap();
        mesh.tetrahedron(t);
        for q in 0..pts.len() {
            if t.contains(&q) {
                continue;
            }
            if let Some(f) = (0..mesh.faces.len())
                .find(|&f| mesh.faces[f].alive && mesh.orient(f, q) == Sign::Positive)
            {
                mesh.insert(q, f);
            }
        }
        mesh
    }

    /// A cube of side 100 with its top face raised into a flat pyramid,
    /// 3e-5 high: three times what the result checks allow a vertex off
    /// its facet (1e-7 of the scale 100). Grouped at a coarse threshold
    /// (1e-3, a projection's when the LP's offsets are large) the top
    /// triangles would make one facet that the checks refuse; the cap keeps
    /// them four facets, exact, and the polytope passes its checks.
    #[test]
    fn grouping_stays_within_what_the_checks_allow() {
        let tol = Tolerances::default();
        let mut pts: Vec<[f64; 3]> = (0..8)
            .map(|i| [0, 1, 2].map(|k| if i >> k & 1 == 1 { 100.0 } else { 0.0 }))
            .collect();
        pts.push([50.0, 50.0, 100.0 + 3e-5]);
        let mut mesh = mesh_of(&pts);
        let p = mesh.polytope(1e-3, &tol).expect("the checks pass");
        assert_eq!((p.n_vertices(), p.n_facets()), (9, 9), "{p:?}");
        // Every listed incidence within the checks' tolerance.
        for (v, inc) in p.incidence.iter().enumerate() {
            for &f in inc {
                let gap = p.h.offset(f) - super::super::linalg::dot(p.h.normal(f), p.v.point(v));
                assert!(gap.abs() <= tol.feasibility * p.scale(), "{v} {f} {gap:e}");
            }
        }
        // At a threshold below the bump the same polytope.
        let q = mesh.polytope(1e-9, &tol).unwrap();
        assert_eq!((q.n_vertices(), q.n_facets()), (9, 9));
    }
}

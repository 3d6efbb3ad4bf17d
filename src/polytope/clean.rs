//! Reporting-level clean-up: the exact polytope of floating-point data often
//! has fans of nearly coplanar faces (normals ~1e-12 apart) and vertices a
//! rounding error apart. For a report, faces whose unit normals agree within
//! `tol.facet_normal` and offsets within `tol.facet_offset * scale` are one
//! facet, and vertices closer than `tol.facet_offset * scale` are one vertex;
//! a vertex must then lie on facets whose normals span the polytope's
//! dimension. Support values are unchanged by this (no vertex moves by more
//! than the merge distance).

use super::assemble::{self, Prune, Row};
use super::{Polytope, VRep, linalg};
use crate::tolerance::Tolerances;

/// `p` with near-coplanar facets and near-coincident vertices merged (`p`
/// itself when nothing merges).
pub fn merge_close(p: Polytope, tol: &Tolerances) -> Polytope {
    merged(&p, tol, &mut MergeBuffers::default()).unwrap_or(p)
}

/// The merged polytope, `None` when nothing merges (then `p` is the
/// answer). [`merged_into`] into a new polytope.
pub fn merged(p: &Polytope, tol: &Tolerances, b: &mut MergeBuffers) -> Option<Polytope> {
    let mut out = Polytope::empty(p.dim);
    merged_into(p, tol, b, &mut out).then_some(out)
}

/// The merge's working memory, kept between calls: no heap allocation once
/// it has grown to the polytopes it sees (or [`MergeBuffers::reserve`]
/// made room), whether anything merges or not, for a full-dimensional 3-D
/// polytope (the FFP of a real-time solve); other polytopes take the
/// general assembly, which allocates.
#[derive(Debug, Clone, Default)]
pub struct MergeBuffers {
    /// The facets' and the vertices' sort orders of the last call, the
    /// start of this call's sorts: a polytope that moved a little since (a
    /// warm solve) sorts in linear time. The answer does not depend on them.
    sorted: [Vec<u128>; 2],
    facets: Groups,
    vertices: Groups,
    /// The merged vertices (the clusters' representatives).
    pts: VRep,
    /// `0..` the merged vertices' count (their affine rank's selection).
    all: Vec<usize>,
    /// Merged vertex `k` is on the merged facets `lists[start[k]..start[k + 1]]`
    /// (increasing).
    start: Vec<usize>,
    lists: Vec<usize>,
    /// Per merged facet: the representative's normal, and the largest
    /// offset over its vertices.
    normals: Vec<f64>,
    offsets: Vec<f64>,
    /// The merged vertices kept as vertices.
    keep: Vec<usize>,
    /// Per merged facet, the kept vertices on it: `on[on_start[g]..on_start[g + 1]]`.
    on_start: Vec<usize>,
    on: Vec<usize>,
    fill: Vec<usize>,
    /// The merged facets kept as facets.
    keep_rows: Vec<usize>,
    independent: linalg::IndependentRows<f64>,
}

impl MergeBuffers {
    /// Room for polytopes of up to `vertices` vertices, `facets` facets and
    /// `entries` vertex-facet incidences.
    pub fn reserve(&mut self, vertices: usize, facets: usize, entries: usize) {
        self.sorted[0].reserve(facets);
        self.sorted[1].reserve(vertices);
        self.facets.reserve(facets);
        self.vertices.reserve(vertices);
        // (A point set's room counts points of its dimension.)
        self.pts.reset(3);
        self.pts.reserve(vertices);
        self.all.reserve(vertices);
        self.start.reserve(vertices + 1);
        self.lists.reserve(entries);
        self.normals.reserve(3 * facets);
        self.offsets.reserve(facets);
        self.keep.reserve(vertices);
        self.on_start.reserve(facets + 1);
        self.on.reserve(entries);
        self.fill.reserve(facets.max(vertices) + 1);
        self.keep_rows.reserve(facets);
        self.independent.reserve(3, 3);
    }
}

/// [`merged`] into `out` (whose memory it reuses); `false`, with `out`
/// untouched, when nothing merges.
pub fn merged_into(
    p: &Polytope,
    tol: &Tolerances,
    b: &mut MergeBuffers,
    out: &mut Polytope,
) -> bool {
    if p.is_empty() || p.aff_dim == 0 {
        return false;
    }
    let scale = p.scale();
    let d = p.dim;
    // Facet groups (greedy, in order: the first facet of a group is its
    // representative). Candidates come from a window of the facets sorted
    // by their normals' first component, so the pass is O(n log n) (most
    // windows hold the facet alone) with the same groups as the greedy
    // scan over all earlier representatives.
    let nf = p.n_facets();
    let same_facet = |f: usize, r: usize| {
        let (a, b) = (p.h.normal(f), p.h.normal(r));
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol.facet_normal)
            && (p.h.offset(f) - p.h.offset(r)).abs() <= tol.facet_offset * scale
    };
    // Vertex clusters, the same way (by first coordinate).
    let nv = p.n_vertices();
    let close = tol.facet_offset * scale;
    let same_vertex = |v: usize, r: usize| {
        p.v.point(r)
            .iter()
            .zip(p.v.point(v))
            .all(|(a, b)| (a - b).abs() <= close)
    };
    // Most results have nothing to merge: one sorted scan per kind says
    // so, without building the groups.
    let facet_key = |f: usize| p.h.normal(f)[0];
    let vertex_key = |v: usize| p.v.point(v)[0];
    let [by_facet, by_vertex] = &mut b.sorted;
    if !any_pair(nf, facet_key, tol.facet_normal, same_facet, by_facet)
        && !any_pair(nv, vertex_key, close, same_vertex, by_vertex)
    {
        return false;
    }
    let nreps = b.facets.build(nf, facet_key, tol.facet_normal, same_facet);
    let nvreps = b.vertices.build(nv, vertex_key, close, same_vertex);
    if nreps == nf && nvreps == nv {
        // Nothing to merge.
        return false;
    }
    let (group, cluster) = (&b.facets.group, &b.vertices.group);
    b.pts.reset(d);
    for &v in &b.vertices.reps {
        b.pts.push(p.v.point(v));
    }
    // Each merged vertex's merged facets: its members' facets' groups,
    // sorted, without repeats (one flat list, in the members' order before
    // the sort).
    let members =
        || (0..nv).flat_map(|v| p.incidence[v].iter().map(move |&f| (cluster[v], group[f])));
    buckets(nvreps, members, &mut b.start, &mut b.lists, &mut b.fill);
    let mut kept = 0;
    for k in 0..nvreps {
        let (from, to) = (b.start[k], b.start[k + 1]);
        b.lists[from..to].sort_unstable();
        b.start[k] = kept;
        for i in from..to {
            if i == from || b.lists[i] != b.lists[i - 1] {
                b.lists[kept] = b.lists[i];
                kept += 1;
            }
        }
    }
    b.start[nvreps] = kept;
    b.lists.truncate(kept);
    // Each merged facet: the representative's normal, the largest offset
    // over its vertices (so every vertex satisfies it).
    b.normals.clear();
    b.offsets.clear();
    for &r in &b.facets.reps {
        b.normals.extend_from_slice(p.h.normal(r));
        b.offsets.push(p.h.offset(r));
    }
    for k in 0..nvreps {
        let x = b.pts.point(k);
        for &g in &b.lists[b.start[k]..b.start[k + 1]] {
            let v = linalg::dot(&b.normals[g * d..(g + 1) * d], x);
            b.offsets[g] = b.offsets[g].max(v);
        }
    }
    // Full-dimensional in 3-D (the merged vertices' affine rank by the
    // result checks' test): no affine hull to find, and the facet normals'
    // ranks need no projection onto it.
    let full_3d = d == 3 && p.aff_dim == 3 && p.h.n_eq() == 0 && {
        b.all.clear();
        b.all.extend(0..nvreps);
        assemble::affine_rank(&b.pts, &b.all, largest(&b.pts), 3, tol) == 3
    };
    if full_3d {
        assemble_full_3d(b, tol, out);
    } else {
        assemble_general(b, p, tol, out);
    }
    out.exact = p.exact;
    true
}

/// The merged polytope's vertices and facets when its affine hull is all
/// of 3-D, on the buffers: the general assembly's rules
/// ([`assemble::assemble`] with points and rows pruned) without its heap
/// memory. A merged vertex stays when its facets' normals span 3-D and no
/// earlier kept vertex is on the same facets; a merged facet stays when
/// its kept vertices span a plane, are not all of them, and no earlier kept
/// facet has the same. (The general assembly tests the normals' rank in
/// the SVD basis of the points' affine hull: a rotation, the same rank but
/// for rounding at the tolerance.)
fn assemble_full_3d(b: &mut MergeBuffers, tol: &Tolerances, out: &mut Polytope) {
    let nvreps = b.start.len() - 1;
    let nreps = b.offsets.len();
    let t = Tolerances {
        rank: tol.rank.max(1e-12) * 100.0,
        ..*tol
    };
    let scale = largest(&b.pts);
    let list = |b: &MergeBuffers, k: usize| b.start[k]..b.start[k + 1];
    b.keep.clear();
    for k in 0..nvreps {
        let z = list(b, k);
        if z.len() < 3 {
            continue;
        }
        let normals = b.lists[z.clone()].iter().copied();
        if b.independent.find(&b.normals, 3, normals, 3, &t).len() < 3 {
            continue;
        }
        let same = |&j: &usize| b.lists[list(b, j)] == b.lists[z.clone()];
        if !b.keep.iter().any(same) {
            b.keep.push(k);
        }
    }
    let nv = b.keep.len();
    out.dim = 3;
    out.aff_dim = 3;
    out.v.reset(3);
    for &k in &b.keep {
        out.v.push(b.pts.point(k));
    }
    // Per merged facet, the kept vertices on it (in kept order).
    let (keep, lists, start) = (&b.keep, &b.lists, &b.start);
    let kept_on = || {
        keep.iter()
            .enumerate()
            .flat_map(|(i, &k)| lists[start[k]..start[k + 1]].iter().map(move |&g| (g, i)))
    };
    buckets(nreps, kept_on, &mut b.on_start, &mut b.on, &mut b.fill);
    let on = |b: &MergeBuffers, g: usize| b.on_start[g]..b.on_start[g + 1];
    b.keep_rows.clear();
    for g in 0..nreps {
        let verts = on(b, g);
        if verts.len() < 3 || verts.len() == nv {
            continue; // redundant, or tight everywhere (an implicit equality)
        }
        if assemble::affine_rank(&out.v, &b.on[verts.clone()], scale, 2, tol) + 1 < 3 {
            continue;
        }
        let same = |&h: &usize| b.on[on(b, h)] == b.on[verts.clone()];
        if !b.keep_rows.iter().any(same) {
            b.keep_rows.push(g);
        }
    }
    out.h.reset(3);
    for &g in &b.keep_rows {
        out.h.push(&b.normals[3 * g..3 * g + 3], b.offsets[g]);
    }
    // Each kept vertex's kept facets, increasing.
    b.fill.clear();
    b.fill.resize(nv, 0);
    for &g in &b.keep_rows {
        for &i in &b.on[on(b, g)] {
            b.fill[i] += 1;
        }
    }
    out.incidence.reset_with_counts(b.fill.iter().copied());
    b.fill.iter_mut().for_each(|c| *c = 0);
    for (f, &g) in b.keep_rows.iter().enumerate() {
        for &i in &b.on[b.on_start[g]..b.on_start[g + 1]] {
            out.incidence.set(i, b.fill[i], f);
            b.fill[i] += 1;
        }
    }
}

/// A counting sort of the `(bucket, item)` pairs into `n` buckets:
/// bucket `k`'s items are `items[start[k]..start[k + 1]]`, in the pairs'
/// order (`pairs` is read twice: to count, then to place).
fn buckets<I: Iterator<Item = (usize, usize)>>(
    n: usize,
    pairs: impl Fn() -> I,
    start: &mut Vec<usize>,
    items: &mut Vec<usize>,
    fill: &mut Vec<usize>,
) {
    start.clear();
    start.resize(n + 1, 0);
    for (k, _) in pairs() {
        start[k + 1] += 1;
    }
    for k in 0..n {
        start[k + 1] += start[k];
    }
    items.clear();
    items.resize(start[n], 0);
    fill.clear();
    fill.extend_from_slice(&start[..n]);
    for (k, x) in pairs() {
        items[fill[k]] = x;
        fill[k] += 1;
    }
}

/// The points' largest absolute coordinate, at least 1 (the general
/// assembly's scale).
fn largest(v: &VRep) -> f64 {
    v.flat().iter().fold(1.0f64, |m, x| m.max(x.abs()))
}

/// The merged polytope by the general assembly (any dimension, affine
/// hull by SVD; allocates).
fn assemble_general(b: &MergeBuffers, p: &Polytope, tol: &Tolerances, out: &mut Polytope) {
    let d = p.dim;
    let nvreps = b.start.len() - 1;
    let inc: Vec<&[usize]> = (0..nvreps)
        .map(|k| &b.lists[b.start[k]..b.start[k + 1]])
        .collect();
    let rows: Vec<Row> = b
        .offsets
        .iter()
        .enumerate()
        .map(|(g, &offset)| Row {
            normal: b.normals[g * d..(g + 1) * d].to_vec(),
            offset,
        })
        .collect();
    let assembled = assemble::assemble(
        &b.pts,
        &rows,
        &inc,
        Prune {
            points: true,
            rows: true,
            full: false,
        },
        tol,
    );
    out.copy_from(&assembled);
    // Keep the input's affine hull description (same set).
    out.h = rebuild_with_eqs(&assembled, p);
}

/// Whether `same` accepts any two of the items `0..n` (`key` as in
/// [`greedy_groups`]): the candidates are the pairs within `window` of each
/// other in key order.
fn any_pair(
    n: usize,
    key: impl Fn(usize) -> f64,
    window: f64,
    same: impl Fn(usize, usize) -> bool,
    sorted: &mut Vec<u128>,
) -> bool {
    // One integer per item: the key's order (the sign bit flipped maps
    // `total_key`'s i64 order to u64), then the index. Items are listed in
    // the last call's order when it had as many (the sort then finds one
    // sorted run if nothing moved past another), else in index order.
    let packed = |i: usize| {
        let k = super::total_key(key(i)) as u64 ^ (1 << 63);
        (u128::from(k) << 64) | i as u128
    };
    if sorted.len() == n {
        for x in sorted.iter_mut() {
            *x = packed(*x as u64 as usize);
        }
        sort_nearly_sorted(sorted);
    } else {
        sorted.clear();
        sorted.extend((0..n).map(packed));
        sorted.sort_unstable();
    }
    let sorted = &*sorted;
    let item = |a: usize| sorted[a] as u64 as usize;
    (0..n).any(|a| {
        let (i, ki) = (item(a), key(item(a)));
        (a + 1..n)
            .map(item)
            .take_while(|&j| key(j) - ki <= window)
            .any(|j| same(i.max(j), i.min(j)))
    })
}

/// Sort `v`, which is expected to be nearly sorted: insertion sort while
/// it moves items past at most `4 len` others in all (a warm solve's
/// polytope swaps a few neighbours: the general sort starts over after a
/// single swap), else the general sort.
fn sort_nearly_sorted(v: &mut [u128]) {
    let mut budget = 4 * v.len();
    for i in 1..v.len() {
        let x = v[i];
        let mut j = i;
        while j > 0 && v[j - 1] > x {
            if budget == 0 {
                // Put the item back into the hole first.
                v[j] = x;
                v.sort_unstable();
                return;
            }
            budget -= 1;
            v[j] = v[j - 1];
            j -= 1;
        }
        v[j] = x;
    }
}

/// Greedy grouping of items `0..n` in order: an item joins the first
/// earlier representative `same` accepts, else it starts a group. `key`
/// must differ by at most `window` between items `same` accepts.
#[derive(Debug, Clone, Default)]
struct Groups {
    keys: Vec<f64>,
    sorted: Vec<(i64, usize)>,
    pos: Vec<usize>,
    /// Representatives' group numbers, by item (`usize::MAX`: none).
    rep_group: Vec<usize>,
    /// Each item's group, numbered in order of their representatives.
    group: Vec<usize>,
    /// Each group's representative (its first item).
    reps: Vec<usize>,
}

impl Groups {
    fn reserve(&mut self, n: usize) {
        self.keys.reserve(n);
        self.sorted.reserve(n);
        for v in [
            &mut self.pos,
            &mut self.rep_group,
            &mut self.group,
            &mut self.reps,
        ] {
            v.reserve(n);
        }
    }

    /// Group items `0..n`; returns the number of groups.
    fn build(
        &mut self,
        n: usize,
        key: impl Fn(usize) -> f64,
        window: f64,
        same: impl Fn(usize, usize) -> bool,
    ) -> usize {
        let Groups {
            keys,
            sorted,
            pos,
            rep_group,
            group,
            reps,
        } = self;
        keys.clear();
        keys.extend((0..n).map(&key));
        sorted.clear();
        sorted.extend((0..n).map(|i| (super::total_key(keys[i]), i)));
        sorted.sort_unstable();
        group.clear();
        group.resize(n, usize::MAX);
        // The earliest matching representative is the one of lowest item
        // index.
        rep_group.clear();
        rep_group.resize(n, usize::MAX);
        pos.clear();
        pos.resize(n, 0);
        for (at, &(_, i)) in sorted.iter().enumerate() {
            pos[i] = at;
        }
        reps.clear();
        for i in 0..n {
            let at = pos[i];
            let ki = keys[i];
            let mut best = usize::MAX;
            for &(_, j) in sorted[..at].iter().rev() {
                if ki - keys[j] > window {
                    break;
                }
                if j < i && j < best && rep_group[j] != usize::MAX && same(i, j) {
                    best = j;
                }
            }
            for &(_, j) in &sorted[at + 1..] {
                if keys[j] - ki > window {
                    break;
                }
                if j < i && j < best && rep_group[j] != usize::MAX && same(i, j) {
                    best = j;
                }
            }
            if best == usize::MAX {
                rep_group[i] = reps.len();
                group[i] = reps.len();
                reps.push(i);
            } else {
                group[i] = rep_group[best];
            }
        }
        reps.len()
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A random polytope (the hull of 40 points) with a near-copy of one
    /// facet and of one vertex in every pair of its vertices' lists: what
    /// the merge must undo.
    fn with_near_copies(seed: u64) -> (Polytope, Polytope) {
        let tol = Tolerances::default();
        let mut s = seed;
        let pts: Vec<[f64; 3]> = (0..40)
            .map(|_| [(); 3].map(|()| 100.0 * super::super::test_rng(&mut s)))
            .collect();
        let p = super::super::convert::v_to_h(&VRep::from_points(3, pts.iter()), &tol).unwrap();
        let (nf, nv) = (p.n_facets(), p.n_vertices());
        let f0 = (seed as usize) % nf;
        let v0 = (seed as usize / 7) % nv;
        let mut q = Polytope::empty(3);
        q.aff_dim = 3;
        q.h.reset(3);
        for (a, b) in p.h.rows() {
            q.h.push(a, b);
        }
        let n = p.h.normal(f0);
        let e = 3e-9;
        let m = [n[0] + e, n[1] - e, n[2] + 0.5 * e];
        let len = linalg::dot(&m, &m).sqrt();
        q.h.push(&m.map(|x| x / len), p.h.offset(f0) + 1e-8);
        q.v.reset(3);
        for v in 0..nv {
            q.v.push(p.v.point(v));
        }
        let x = p.v.point(v0);
        q.v.push(&[x[0] + 2e-8, x[1], x[2] - 1e-8]);
        for v in 0..nv {
            let mut list = p.incidence[v].to_vec();
            if list.contains(&f0) {
                list.push(nf);
            }
            q.incidence.push(list);
        }
        let mut list = q.incidence[v0].to_vec();
        list.sort_unstable();
        q.incidence.push(list);
        (p, q)
    }

    /// The real-time merge (`assemble_full_3d`, on buffers) against the
    /// general assembly on the same merged candidates: the same polytope,
    /// and the one the near-copies were added to.
    #[test]
    fn buffered_merge_matches_the_general_assembly() {
        let tol = Tolerances::default();
        let mut b = MergeBuffers::default();
        let mut merges = 0;
        for seed in 1..=40u64 {
            let (p, q) = with_near_copies(seed);
            let mut fast = Polytope::default();
            assert!(
                merged_into(&q, &tol, &mut b, &mut fast),
                "seed {seed}: merges"
            );
            merges += 1;
            let mut general = Polytope::default();
            assemble_general(&b, &q, &tol, &mut general);
            general.exact = q.exact;
            // The buffered assembly by name (so that the comparison cannot
            // be the general path's with itself).
            let mut buffered = Polytope::default();
            assemble_full_3d(&mut b, &tol, &mut buffered);
            buffered.exact = q.exact;
            assert_eq!(buffered, general, "seed {seed}");
            assert_eq!(fast, general, "seed {seed}");
            assert_eq!(
                (fast.n_facets(), fast.n_vertices()),
                (p.n_facets(), p.n_vertices())
            );
            for u in [[1.0, 0.0, 0.0], [0.3, -0.2, 1.0], [-1.0, 0.5, 0.2]] {
                assert!(
                    (fast.support(&u) - p.support(&u)).abs() < 1e-6,
                    "seed {seed}"
                );
            }
            // Nothing left to merge, and nothing merges in the original.
            assert!(!merged_into(&fast, &tol, &mut b, &mut general));
            assert!(!merged_into(&p, &tol, &mut b, &mut general));
        }
        assert_eq!(merges, 40);
    }

    #[test]
    fn nearly_sorted_sort_sorts_anything() {
        // Sorted, a few swaps, reversed (past the budget), with repeats.
        let mut seed = 7u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            u128::from(seed >> 40)
        };
        let sorted: Vec<u128> = (0..200).map(|_| next()).collect::<Vec<_>>();
        let mut want = sorted.clone();
        want.sort_unstable();
        let mut swapped = want.clone();
        swapped.swap(3, 4);
        swapped.swap(100, 107);
        let mut reversed = want.clone();
        reversed.reverse();
        let repeats: Vec<u128> = (0..200).map(|i| (i % 7) as u128).collect();
        let mut repeats_want = repeats.clone();
        repeats_want.sort_unstable();
        for (mut v, w) in [
            (want.clone(), &want),
            (swapped, &want),
            (reversed, &want),
            (sorted, &want),
            (repeats, &repeats_want),
            (Vec::new(), &Vec::new()),
        ] {
            sort_nearly_sorted(&mut v);
            assert_eq!(&v, w);
        }
    }
}

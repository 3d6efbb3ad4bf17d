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
    merged(&p, tol, &mut Default::default()).unwrap_or(p)
}

/// The merged polytope, `None` when nothing merges (then `p` is the
/// answer; no allocation once `sorted` is large enough). `sorted` holds
/// the facets' and the vertices' sort orders of the last call, the start
/// of this call's sorts: a polytope that moved a little since (a warm
/// solve) sorts in linear time. The answer does not depend on them.
pub fn merged(p: &Polytope, tol: &Tolerances, sorted: &mut [Vec<u128>; 2]) -> Option<Polytope> {
    if p.is_empty() || p.aff_dim == 0 {
        return None;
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
    let [by_facet, by_vertex] = sorted;
    if !any_pair(nf, facet_key, tol.facet_normal, same_facet, by_facet)
        && !any_pair(nv, vertex_key, close, same_vertex, by_vertex)
    {
        return None;
    }
    let (group, nreps) = greedy_groups(nf, facet_key, tol.facet_normal, same_facet);
    let (cluster, nvreps) = greedy_groups(nv, vertex_key, close, same_vertex);
    if nreps == nf && nvreps == nv {
        // Nothing to merge.
        return None;
    }
    let reps = representatives(&group, nreps);
    let vreps = representatives(&cluster, nvreps);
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
    let mut out = assemble::assemble(
        &pts,
        &rows,
        &inc,
        Prune {
            points: true,
            rows: true,
            full: false,
        },
        tol,
    );
    out.exact = p.exact;
    // Keep the input's affine hull description (same set).
    out.h = rebuild_with_eqs(&out, p);
    Some(out)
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
/// must differ by at most `window` between items `same` accepts. Returns
/// each item's group (numbered in order of their representatives) and the
/// number of groups.
fn greedy_groups(
    n: usize,
    key: impl Fn(usize) -> f64,
    window: f64,
    same: impl Fn(usize, usize) -> bool,
) -> (Vec<usize>, usize) {
    let keys: Vec<f64> = (0..n).map(&key).collect();
    let mut sorted: Vec<(i64, usize)> = (0..n).map(|i| (super::total_key(keys[i]), i)).collect();
    sorted.sort_unstable();
    let order: Vec<usize> = sorted.iter().map(|&(_, i)| i).collect();
    let mut group = vec![usize::MAX; n];
    // Representatives' group numbers, by item; the earliest matching
    // representative is the one of lowest item index.
    let mut rep_group = vec![usize::MAX; n];
    let mut ngroups = 0;
    let mut pos = vec![0usize; n];
    for (at, &i) in order.iter().enumerate() {
        pos[i] = at;
    }
    for i in 0..n {
        let at = pos[i];
        let ki = keys[i];
        let mut best = usize::MAX;
        for &j in order[..at].iter().rev() {
            if ki - keys[j] > window {
                break;
            }
            if j < i && j < best && rep_group[j] != usize::MAX && same(i, j) {
                best = j;
            }
        }
        for &j in &order[at + 1..] {
            if keys[j] - ki > window {
                break;
            }
            if j < i && j < best && rep_group[j] != usize::MAX && same(i, j) {
                best = j;
            }
        }
        if best == usize::MAX {
            rep_group[i] = ngroups;
            group[i] = ngroups;
            ngroups += 1;
        } else {
            group[i] = rep_group[best];
        }
    }
    (group, ngroups)
}

/// The representative (first item) of each group.
fn representatives(group: &[usize], n: usize) -> Vec<usize> {
    let mut reps = vec![usize::MAX; n];
    for (i, &g) in group.iter().enumerate() {
        if reps[g] == usize::MAX {
            reps[g] = i;
        }
    }
    reps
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
    use super::sort_nearly_sorted;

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

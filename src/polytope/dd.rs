//! The double description method on a polyhedral cone `{y : r_i . y <= 0}`.
//!
//! As in cddlib: find an initial simplicial cone from `n` independent rows,
//! then add the remaining rows one at a time. A new row splits the current
//! extreme rays into positive, zero and negative; every adjacent
//! (positive, negative) pair gives a new ray on the row's hyperplane, and the
//! positive rays go. Adjacency is decided combinatorially on zero sets
//! (bitsets of the rows a ray lies on): two rays are adjacent iff their common
//! zero set has at least `n - 2` rows and no third ray's zero set contains it.
//! Generic over the number type; signs come from [`predicates`].

use super::bitset::words;
use super::field::Field;
use super::linalg;
use super::predicates::{self, Sign};
use crate::tolerance::Tolerances;

/// The extreme rays of a pointed cone and the rows each lies on.
#[derive(Debug, Clone)]
pub struct Rays<F> {
    /// Homogeneous dimension.
    pub n: usize,
    /// Words per zero set.
    pub words: usize,
    /// Ray coordinates, `n` per ray.
    pub coords: Vec<F>,
    /// Zero sets, `words` per ray: bit `i` set when the ray lies on row `i`.
    pub zero_sets: Vec<u64>,
    /// Sign decisions (floating point only) whose value was within a factor
    /// 1000 of the zero threshold either way: where rounding could have
    /// decided them otherwise. Zero means every decision was clear.
    pub close_calls: usize,
}

impl<F: Field> Rays<F> {
    /// Number of rays.
    pub fn len(&self) -> usize {
        self.coords.len() / self.n.max(1)
    }

    /// Whether there are no rays (the cone is `{0}`).
    pub fn is_empty(&self) -> bool {
        self.coords.is_empty()
    }

    /// Ray `r`.
    pub fn ray(&self, r: usize) -> &[F] {
        &self.coords[r * self.n..(r + 1) * self.n]
    }

    /// Zero set of ray `r`.
    pub fn zero_set(&self, r: usize) -> &[u64] {
        &self.zero_sets[r * self.words..(r + 1) * self.words]
    }
}

/// Why the cone could not be described by extreme rays.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DdError {
    /// The rows have rank `rank < n`: the cone contains a line.
    NotPointed {
        /// Rank of the rows.
        rank: usize,
    },
    /// The intermediate cone passed [`MAX_RAYS`] extreme rays: the
    /// computation is refused before it exhausts time or memory.
    TooLarge {
        /// Rays when it stopped.
        rays: usize,
        /// Rows added by then, of all.
        rows_done: usize,
        /// Rows in all.
        rows: usize,
    },
}

impl std::fmt::Display for DdError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DdError::NotPointed { rank } => write!(f, "the cone is not pointed (rank {rank})"),
            DdError::TooLarge {
                rays,
                rows_done,
                rows,
            } => write!(
                f,
                "the double description passed {MAX_RAYS} intermediate rays \
                 ({rays} after {rows_done} of {rows} rows)"
            ),
        }
    }
}

/// Largest intermediate cone the method carries on with. Every
/// intermediate cone is the cone of a subset of the rows, so its rays are
/// the vertices (or facets) of a polytope the input implies; cddlib's hard
/// examples (a 24-D hull of 3461 points; the H -> V check of a 15-D cut
/// polytope's 368 facets) pass it within seconds, where the pair tests of
/// the rows after would take minutes or more. The
/// FFP lifts stay below 200 rays.
pub const MAX_RAYS: usize = 50_000;

/// Extreme rays of `{y in R^n : rows_i . y <= 0}` (rows row-major, `n` each).
/// Rows are taken in the order `order` (initial cone from its first
/// independent rows); rows not in `order` are ignored.
pub fn extreme_rays<F: Field>(
    rows: &[F],
    n: usize,
    order: &[usize],
    tol: &Tolerances,
) -> Result<Rays<F>, DdError> {
    let nrows = rows.len() / n;
    let words = nrows.div_ceil(64).max(1);
    let initial = linalg::independent_rows(rows, n, order.iter().copied(), n, tol);
    if initial.len() < n {
        return Err(DdError::NotPointed {
            rank: initial.len(),
        });
    }
    // Initial rays: columns of -H0^{-1}; ray j lies on every initial row but j.
    let h0: Vec<F> = initial
        .iter()
        .flat_map(|&i| rows[i * n..(i + 1) * n].iter().cloned())
        .collect();
    let mut rays = Rays {
        n,
        words,
        coords: Vec::with_capacity(n * n * 4),
        zero_sets: Vec::with_capacity(n * words * 4),
        close_calls: 0,
    };
    // All n columns from one elimination of H0 against -I.
    let mut minus_identity = vec![F::zero(); n * n];
    for j in 0..n {
        minus_identity[j * n + j] = F::one().neg();
    }
    let Some(columns) = linalg::solve_many(&h0, &minus_identity, n, n) else {
        return Err(DdError::NotPointed { rank: n - 1 });
    };
    let mut r: Vec<F> = Vec::with_capacity(n);
    for j in 0..n {
        r.clear();
        r.extend((0..n).map(|i| columns[i * n + j].clone()));
        F::normalize_ray(&mut r);
        rays.coords.extend_from_slice(&r);
        let mut z = vec![0u64; words];
        for (k, &i) in initial.iter().enumerate() {
            if k != j {
                words::set(&mut z, i);
            }
        }
        rays.zero_sets.extend(z);
    }

    let mut is_initial = vec![false; nrows];
    for &i in &initial {
        is_initial[i] = true;
    }
    // Buffers sized for a few dozen rays per dimension (the FFP lifts stay
    // below that), so the first rows do not grow them step by step.
    let cap = 8 * n * n;
    let mut scratch = Scratch {
        values: Vec::with_capacity(cap),
        signs: Vec::with_capacity(cap),
        plus: Vec::with_capacity(cap),
        minus: Vec::with_capacity(cap),
        common: vec![0u64; words],
        by_row: Vec::with_capacity(words * 64 * cap.div_ceil(64)),
        acc: Vec::new(),
        minus_z: Vec::with_capacity(cap * words),
        candidates: Vec::with_capacity(cap),
        pre: Vec::new(),
        rows: Vec::with_capacity(nrows),
    };
    let mut next = Rays {
        n,
        words,
        coords: Vec::with_capacity(cap * n),
        zero_sets: Vec::with_capacity(cap * words),
        close_calls: 0,
    };
    rays.coords.reserve(cap * n);
    rays.zero_sets.reserve(cap * words);
    let mut done = n;
    for &i in order {
        if is_initial[i] {
            continue;
        }
        done += 1;
        add_row(
            &mut rays,
            &mut next,
            &rows[i * n..(i + 1) * n],
            i,
            tol,
            &mut scratch,
        );
        if rays.is_empty() {
            break;
        }
        if rays.len() > MAX_RAYS {
            return Err(DdError::TooLarge {
                rays: rays.len(),
                rows_done: done,
                rows: order.len(),
            });
        }
    }
    Ok(rays)
}

/// Buffers reused across rows.
struct Scratch<F> {
    values: Vec<F>,
    signs: Vec<Sign>,
    plus: Vec<usize>,
    minus: Vec<usize>,
    common: Vec<u64>,
    by_row: Vec<u64>,
    acc: Vec<u64>,
    minus_z: Vec<u64>,
    candidates: Vec<usize>,
    pre: Vec<u64>,
    rows: Vec<usize>,
}

/// Intersect the cone with `row . y <= 0` (row index `i`).
fn add_row<F: Field>(
    rays: &mut Rays<F>,
    next: &mut Rays<F>,
    row: &[F],
    i: usize,
    tol: &Tolerances,
    scratch: &mut Scratch<F>,
) {
    let Scratch {
        values,
        signs,
        plus,
        minus,
        common,
        by_row,
        acc,
        minus_z,
        candidates,
        pre,
        rows,
    } = scratch;
    let n = rays.n;
    let w = rays.words;
    let nr = rays.len();
    classify(rays, row, tol, values, signs, plus, minus);
    if plus.is_empty() {
        for r in 0..nr {
            if signs[r] == Sign::Zero {
                words::set(&mut rays.zero_sets[r * w..(r + 1) * w], i);
            }
        }
        return;
    }
    // `next` collects the new rays only; the survivors stay in `rays` and
    // are compacted in place at the end (copying them every row was a
    // good part of the method's memory traffic).
    next.coords.clear();
    next.zero_sets.clear();
    let need = (n as u32).saturating_sub(2);
    // Inverted index: for each row, the set of rays lying on it. The rays
    // whose zero sets contain Z(p) & Z(q) are the AND of the rows of Z, which
    // is much cheaper than scanning every ray's zero set.
    let rw = nr.div_ceil(64);
    inverted_index(rays, by_row);
    // The (positive, negative) pair loop is the innermost loop of the whole
    // method: gather the negative rays' zero sets contiguously, and filter
    // pairs by the cardinality bound first (one popcount per word).
    // Gathered when the first non-simple positive ray needs them.
    minus_z.clear();
    for &p in plus.iter() {
        let zp = &rays.zero_sets[p * w..(p + 1) * w];
        candidates.clear();
        let zcount: u32 = zp.iter().map(|x| x.count_ones()).sum();
        if zcount == need + 1 {
            // A simple ray (on exactly n - 1 rows): a neighbour shares all
            // but one of them, and the rays on those n - 2 rows are the
            // AND of their inverted-index rows. Adjacent exactly when that
            // set is {p, q}; prefix and suffix ANDs give all n - 1 sets.
            simple_neighbours(zp, by_row, rw, nr, p, acc, pre, rows, candidates);
            candidates.retain(|q| signs[*q] == Sign::Negative);
            candidates.sort_unstable();
            for &q in candidates.iter() {
                let zq = &rays.zero_sets[q * w..(q + 1) * w];
                push_combination(rays, next, values, p, q, zp, zq, i, common);
            }
            continue;
        }
        if minus_z.is_empty() {
            for &q in minus.iter() {
                minus_z.extend_from_slice(&rays.zero_sets[q * w..(q + 1) * w]);
            }
        }
        if w == 1 {
            let a = zp[0];
            for (k, &b) in minus_z.iter().enumerate() {
                if (a & b).count_ones() >= need {
                    candidates.push(k);
                }
            }
        } else {
            for (k, zq) in minus_z.chunks_exact(w).enumerate() {
                if words::and_count(zp, zq) >= need {
                    candidates.push(k);
                }
            }
        }
        for &k in candidates.iter() {
            let q = minus[k];
            let zq = &rays.zero_sets[q * w..(q + 1) * w];
            acc.clear();
            acc.resize(rw, u64::MAX);
            if !nr.is_multiple_of(64) {
                // Only the nr real rays count.
                acc[rw - 1] = (1u64 << (nr % 64)) - 1;
            }
            for (wi, (a, b)) in zp.iter().zip(zq).enumerate() {
                let mut bits = a & b;
                while bits != 0 {
                    let j = wi * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    for (x, y) in acc.iter_mut().zip(&by_row[j * rw..(j + 1) * rw]) {
                        *x &= y;
                    }
                }
            }
            acc[p / 64] &= !(1 << (p % 64));
            acc[q / 64] &= !(1 << (q % 64));
            if acc.iter().any(|&x| x != 0) {
                continue;
            }
            push_combination(rays, next, values, p, q, zp, zq, i, common);
        }
    }
    keep_survivors(rays, next, signs, i);
}

/// Each ray's value `row . ray` and its sign, the positive and the
/// negative rays by index, and the close calls counted (see
/// [`Rays::close_calls`]).
fn classify<F: Field>(
    rays: &mut Rays<F>,
    row: &[F],
    tol: &Tolerances,
    values: &mut Vec<F>,
    signs: &mut Vec<Sign>,
    plus: &mut Vec<usize>,
    minus: &mut Vec<usize>,
) {
    values.clear();
    signs.clear();
    plus.clear();
    minus.clear();
    let (lo, hi) = (tol.zero * 1e-3, tol.zero * 1e3);
    for r in 0..rays.len() {
        let v = linalg::dot_f(row, rays.ray(r));
        let s = predicates::sign(&v, tol);
        if !F::EXACT {
            let a = v.to_f64().abs();
            if a > lo && a < hi {
                rays.close_calls += 1;
            }
        }
        match s {
            Sign::Positive => plus.push(r),
            Sign::Negative => minus.push(r),
            Sign::Zero => {}
        }
        values.push(v);
        signs.push(s);
    }
}

/// The cone after row `i`: its negative and zero rays (zero ones now also
/// lie on row `i`), in order, compacted in place, then the new rays of
/// `next`.
fn keep_survivors<F: Field>(rays: &mut Rays<F>, next: &Rays<F>, signs: &[Sign], i: usize) {
    let (n, w) = (rays.n, rays.words);
    let mut kept = 0;
    for (r, &sign) in signs.iter().enumerate() {
        if sign == Sign::Positive {
            continue;
        }
        if kept != r {
            // kept < r: the target lies before the source.
            let (head, tail) = rays.coords.split_at_mut(r * n);
            head[kept * n..(kept + 1) * n].clone_from_slice(&tail[..n]);
            rays.zero_sets.copy_within(r * w..(r + 1) * w, kept * w);
        }
        if sign == Sign::Zero {
            words::set(&mut rays.zero_sets[kept * w..(kept + 1) * w], i);
        }
        kept += 1;
    }
    rays.coords.truncate(kept * n);
    rays.zero_sets.truncate(kept * w);
    rays.coords.extend_from_slice(&next.coords);
    rays.zero_sets.extend_from_slice(&next.zero_sets);
}

/// The inverted index of the rays' zero sets into `by_row`: for each row
/// (of `64 * words`), a bit set of `ceil(rays / 64)` words of the rays
/// lying on it.
fn inverted_index<F: Field>(rays: &Rays<F>, by_row: &mut Vec<u64>) {
    let (nr, w) = (rays.len(), rays.words);
    let rw = nr.div_ceil(64);
    by_row.clear();
    by_row.resize(w * 64 * rw, 0);
    for r in 0..nr {
        let z = &rays.zero_sets[r * w..(r + 1) * w];
        for (wi, &word) in z.iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                let j = wi * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                by_row[j * rw + r / 64] |= 1 << (r % 64);
            }
        }
    }
}

/// Prefix-AND buffer length of the one-word path of [`simple_neighbours`].
const SMALL_PREFIX: usize = 33;

/// The rays adjacent to the simple ray `p` (zero set `zp`, on `n - 1` rows):
/// for each row of `zp`, the rays on all its other rows; where that set is
/// `{p, q}`, `q` goes to `out` (any sign; the caller filters). `nr` rays,
/// `rw` words per inverted-index row.
#[allow(clippy::too_many_arguments)]
fn simple_neighbours(
    zp: &[u64],
    by_row: &[u64],
    rw: usize,
    nr: usize,
    p: usize,
    acc: &mut Vec<u64>,
    pre: &mut Vec<u64>,
    rows: &mut Vec<usize>,
    out: &mut Vec<usize>,
) {
    rows.clear();
    for (wi, &word) in zp.iter().enumerate() {
        let mut bits = word;
        while bits != 0 {
            rows.push(wi * 64 + bits.trailing_zeros() as usize);
            bits &= bits - 1;
        }
    }
    let nz = rows.len();
    if rw == 1 && nz < SMALL_PREFIX {
        simple_neighbours_one_word(rows, by_row, nr, p, out);
    } else {
        simple_neighbours_words(rows, by_row, rw, nr, p, acc, pre, out);
    }
}

/// [`simple_neighbours`] for ray sets of `rw` words, the rows of `p` given.
#[allow(clippy::too_many_arguments)]
fn simple_neighbours_words(
    rows: &[usize],
    by_row: &[u64],
    rw: usize,
    nr: usize,
    p: usize,
    acc: &mut Vec<u64>,
    pre: &mut Vec<u64>,
    out: &mut Vec<usize>,
) {
    let nz = rows.len();
    // pre[t] = AND of by_row over rows[..t]; acc runs the suffix. Both
    // start from the nr real rays (bits past nr are not rays). Every other
    // word of pre is written before it is read.
    if pre.len() < (nz + 1) * rw {
        pre.resize((nz + 1) * rw, 0);
    }
    pre[..rw].fill(u64::MAX);
    if !nr.is_multiple_of(64) {
        pre[rw - 1] = (1u64 << (nr % 64)) - 1;
    }
    for (t, &j) in rows.iter().enumerate() {
        let (done, rest) = pre.split_at_mut((t + 1) * rw);
        let row = &by_row[j * rw..(j + 1) * rw];
        for ((x, y), z) in rest[..rw].iter_mut().zip(&done[t * rw..]).zip(row) {
            *x = y & z;
        }
    }
    acc.clear();
    acc.extend_from_slice(&pre[..rw]);
    let (pw, pbit) = (p / 64, 1u64 << (p % 64));
    for t in (0..nz).rev() {
        // Rays on every row but rows[t]: pre[t] & suffix, less p.
        let mut count = 0u32;
        let mut other = usize::MAX;
        for (q, (x, y)) in pre[t * rw..(t + 1) * rw].iter().zip(acc.iter()).enumerate() {
            let mut v = x & y;
            if q == pw {
                v &= !pbit;
            }
            if v != 0 {
                count += v.count_ones();
                other = q * 64 + v.trailing_zeros() as usize;
            }
        }
        if count == 1 {
            out.push(other);
        }
        let row = &by_row[rows[t] * rw..(rows[t] + 1) * rw];
        for (x, y) in acc.iter_mut().zip(row) {
            *x &= y;
        }
    }
}

/// [`simple_neighbours`] when every ray set is one word (at most 64 rays,
/// as in the FFP lifts) and `rows` (the rows of `p`) are fewer than
/// [`SMALL_PREFIX`]: the prefix ANDs live on the stack.
fn simple_neighbours_one_word(
    rows: &[usize],
    by_row: &[u64],
    nr: usize,
    p: usize,
    out: &mut Vec<usize>,
) {
    let all = if nr >= 64 { u64::MAX } else { (1u64 << nr) - 1 };
    let mut pre = [0u64; SMALL_PREFIX];
    pre[0] = all;
    for (t, &j) in rows.iter().enumerate() {
        pre[t + 1] = pre[t] & by_row[j];
    }
    let mut suffix = all;
    let not_p = !(1u64 << p);
    for t in (0..rows.len()).rev() {
        let v = pre[t] & suffix & not_p;
        if v.count_ones() == 1 {
            out.push(v.trailing_zeros() as usize);
        }
        suffix &= by_row[rows[t]];
    }
}

/// Append to `next` the ray on row `i` between `p` (positive value) and `q`
/// (negative): `v_p ray_q - v_q ray_p` (both coefficients positive, so
/// `row . new = v_p v_q - v_q v_p = 0`), with zero set `Z(p) & Z(q) + i`.
#[allow(clippy::too_many_arguments)]
fn push_combination<F: Field>(
    rays: &Rays<F>,
    next: &mut Rays<F>,
    values: &[F],
    p: usize,
    q: usize,
    zp: &[u64],
    zq: &[u64],
    i: usize,
    common: &mut [u64],
) {
    let n = rays.n;
    let (vp, vq) = (&values[p], &values[q]);
    let start = next.coords.len();
    let (yp, yq) = (rays.ray(p), rays.ray(q));
    next.coords
        .extend(yq.iter().zip(yp).map(|(a, b)| vp.mul(a).sub(&vq.mul(b))));
    F::normalize_ray(&mut next.coords[start..start + n]);
    for (c, (a, b)) in common.iter_mut().zip(zp.iter().zip(zq)) {
        *c = a & b;
    }
    words::set(common, i);
    next.zero_sets.extend_from_slice(common);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_word_neighbours_equal_the_general_path() {
        // Random inverted indexes over up to 64 rays and random row sets.
        let mut seed = 5u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            seed >> 11
        };
        let mut found = 0;
        for trial in 0..2000 {
            let nr = 1 + (next() % 64) as usize;
            let nrows = 12;
            // Dense or sparse memberships, so that some sets are {p, q}.
            let density = 1 + trial % 4;
            let by_row: Vec<u64> = (0..nrows)
                .map(|_| {
                    let mut w = u64::MAX;
                    for _ in 0..density {
                        w &= next();
                    }
                    if nr < 64 { w & ((1u64 << nr) - 1) } else { w }
                })
                .collect();
            let p = (next() % nr as u64) as usize;
            let rows: Vec<usize> = (0..nrows).filter(|_| next() % 2 == 0).collect();
            let (mut a, mut b) = (Vec::new(), Vec::new());
            simple_neighbours_one_word(&rows, &by_row, nr, p, &mut a);
            let (mut acc, mut pre) = (Vec::new(), Vec::new());
            simple_neighbours_words(&rows, &by_row, 1, nr, p, &mut acc, &mut pre, &mut b);
            assert_eq!(a, b, "trial {trial}");
            found += a.len();
        }
        assert!(
            found > 200,
            "only {found} neighbours found: the inputs test little"
        );
    }
}

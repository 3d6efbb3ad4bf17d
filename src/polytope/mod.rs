//! A polytope engine for bounded convex polytopes in small dimensions
//! (3 and 6 are the hot cases; anything up to a dozen or so works).
//!
//! It knows nothing about robots. Representations:
//! - [`HRep`]: `{x : A x <= b, E x = e}`;
//! - [`VRep`]: a finite point set whose convex hull is the polytope;
//! - [`Polytope`]: both at once, irredundant, with the vertex-facet incidence,
//!   the affine hull and the dimension; what every operation returns.
//!
//! Operations, one module each: H -> V by the double description method
//! ([`enumerate`]), V -> H ([`hull`], with a dedicated exact 3-D hull in
//! [`hull3`]), intersection, Minkowski sum, affine image and preimage,
//! projection ([`ops`]), facet merging ([`clean`]), and cddlib's text formats
//! ([`cdd`]). Every sign decision goes through [`predicates`], with the
//! tolerances of [`crate::tolerance::Tolerances`] passed explicitly; results
//! are checked, and a result that fails its checks is recomputed in exact
//! rational arithmetic ([`field`]).
//!
//! Why hand-written: no permissively licensed Rust crate converts between H-
//! and V-representations above 3-D (cddlib bindings are AGPL, qhull needs C,
//! chull panics above 3-D, parry's hull is 3-D only and flattens thin hulls).

pub mod assemble;
pub mod bitset;
pub mod cdd;
pub mod checks;
pub mod clean;
pub mod convert;
pub mod dd;
pub mod enumerate;
pub mod field;
pub mod hull;
pub mod hull2;
pub mod hull3;
pub mod incidence;
pub mod linalg;
pub mod lp;
pub mod minkowski_h;
pub mod ops;
pub mod predicates;
pub mod reduce;

pub use bitset::BitSet;
pub use incidence::Incidence;

/// Why an operation could not produce a polytope.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PolytopeError {
    /// The H-set is not bounded (it contains a ray). The engine handles
    /// bounded polytopes only; add bounds.
    #[error("the set is unbounded")]
    Unbounded,
    /// Inputs of different dimensions were combined.
    #[error("dimension mismatch: {0} vs {1}")]
    DimensionMismatch(usize, usize),
    /// An input number is NaN or infinite.
    #[error("non-finite number in the input")]
    NonFinite,
    /// A V-representation with no points.
    #[error("no points")]
    NoPoints,
    /// The result failed its checks: in floating point with the exact
    /// recomputation disabled, or past what the checks resolve (then the
    /// message says which). A bug report with the input is welcome.
    #[error("numerical trouble: {0}")]
    Numerical(String),
    /// The input is past what this method computes in reasonable time
    /// (the message says the bound and what to use instead).
    #[error("too large: {0}")]
    TooLarge(String),
    /// The tolerances passed are outside the range the checks can vouch
    /// for ([`crate::tolerance::Tolerances::check`]; the message names which).
    #[error("invalid tolerances: {0}")]
    InvalidTolerance(String),
}

/// H-representation `{x : a_i . x <= b_i, e_j . x = f_j}` in dimension `dim`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HRep {
    dim: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    eq_a: Vec<f64>,
    eq_b: Vec<f64>,
}

impl HRep {
    /// An empty constraint list (the whole space) in dimension `dim`.
    pub fn new(dim: usize) -> Self {
        HRep {
            dim,
            ..Default::default()
        }
    }

    /// An empty H-polytope in `dim` dimensions with room for `rows`
    /// inequalities and `eqs` equalities.
    pub fn with_capacity(dim: usize, rows: usize, eqs: usize) -> Self {
        HRep {
            dim,
            a: Vec::with_capacity(rows * dim),
            b: Vec::with_capacity(rows),
            eq_a: Vec::with_capacity(eqs * dim),
            eq_b: Vec::with_capacity(eqs),
        }
    }

    /// Remove every row, set the dimension to `dim` (the memory stays).
    pub fn reset(&mut self, dim: usize) {
        self.dim = dim;
        self.a.clear();
        self.b.clear();
        self.eq_a.clear();
        self.eq_b.clear();
    }

    /// Make `self` a copy of `other`, reusing its memory.
    pub fn copy_from(&mut self, other: &HRep) {
        self.dim = other.dim;
        self.a.clone_from(&other.a);
        self.b.clone_from(&other.b);
        self.eq_a.clone_from(&other.eq_a);
        self.eq_b.clone_from(&other.eq_b);
    }

    /// Room for `rows` more inequalities and `eqs` more equalities.
    pub fn reserve(&mut self, rows: usize, eqs: usize) {
        self.a.reserve(rows * self.dim);
        self.b.reserve(rows);
        self.eq_a.reserve(eqs * self.dim);
        self.eq_b.reserve(eqs);
    }

    /// From inequality rows `(a_i, b_i)`.
    pub fn from_rows<'a>(dim: usize, rows: impl IntoIterator<Item = (&'a [f64], f64)>) -> Self {
        let mut h = HRep::new(dim);
        for (a, b) in rows {
            h.push(a, b);
        }
        h
    }

    /// Ambient dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Add `a . x <= b`.
    pub fn push(&mut self, a: &[f64], b: f64) {
        assert_eq!(a.len(), self.dim, "row length");
        self.a.extend_from_slice(a);
        self.b.push(b);
    }

    /// Add `a . x = b`.
    pub fn push_eq(&mut self, a: &[f64], b: f64) {
        assert_eq!(a.len(), self.dim, "row length");
        self.eq_a.extend_from_slice(a);
        self.eq_b.push(b);
    }

    /// Number of inequalities.
    pub fn len(&self) -> usize {
        self.b.len()
    }

    /// Whether there are no inequalities.
    pub fn is_empty(&self) -> bool {
        self.b.is_empty()
    }

    /// Number of equalities.
    pub fn n_eq(&self) -> usize {
        self.eq_b.len()
    }

    /// Normal of inequality `i`.
    pub fn normal(&self, i: usize) -> &[f64] {
        &self.a[i * self.dim..(i + 1) * self.dim]
    }

    /// Offset of inequality `i`.
    pub fn offset(&self, i: usize) -> f64 {
        self.b[i]
    }

    /// Normal of equality `j`.
    pub fn eq_normal(&self, j: usize) -> &[f64] {
        &self.eq_a[j * self.dim..(j + 1) * self.dim]
    }

    /// Offset of equality `j`.
    pub fn eq_offset(&self, j: usize) -> f64 {
        self.eq_b[j]
    }

    /// Iterator over inequalities `(normal, offset)`.
    pub fn rows(&self) -> impl Iterator<Item = (&[f64], f64)> + '_ {
        (0..self.len()).map(move |i| (self.normal(i), self.offset(i)))
    }

    /// Iterator over equalities `(normal, offset)`.
    pub fn eq_rows(&self) -> impl Iterator<Item = (&[f64], f64)> + '_ {
        (0..self.n_eq()).map(move |j| (self.eq_normal(j), self.eq_offset(j)))
    }

    /// Whether any number is NaN or infinite.
    pub fn has_non_finite(&self) -> bool {
        self.a
            .iter()
            .chain(&self.b)
            .chain(&self.eq_a)
            .chain(&self.eq_b)
            .any(|v| !v.is_finite())
    }

    /// Largest violation `max(a_i . x - b_i, |e_j . x - f_j|, 0)` at `x`.
    pub fn violation(&self, x: &[f64]) -> f64 {
        // The dimensions of the FFP (3), the lifts' null spaces and the
        // wrench space (6), the two- and three-leg lifts (9, 12): fixed-size
        // dot products (this runs for every vertex of every result check).
        match self.dim {
            3 => self.worst_fixed::<3>(x),
            6 => self.worst_fixed::<6>(x),
            9 => self.worst_fixed::<9>(x),
            12 => self.worst_fixed::<12>(x),
            _ => None,
        }
        .unwrap_or_else(|| {
            let mut worst = if self.dim > 0 {
                self.a
                    .chunks_exact(self.dim)
                    .zip(&self.b)
                    .fold(0.0f64, |w, (a, b)| w.max(linalg::dot(a, x) - b))
            } else {
                self.b.iter().fold(0.0f64, |w, b| w.max(-b))
            };
            for (e, f) in self.eq_rows() {
                worst = worst.max((linalg::dot(e, x) - f).abs());
            }
            worst
        })
    }

    /// [`HRep::violation`] at every point of `pts`, in order (the same
    /// values up to the order of summation). Rows in up to 3-D, and sparse
    /// rows (at most a third of the entries non-zero, as in the lifts,
    /// whose rows touch one leg's forces), take all points at once: the points are transposed and a
    /// row costs one multiply-add per non-zero entry and point (a third of
    /// the work of the 12-D lifts' input check; half for the FFP's 3-D
    /// facets). Dense rows in more dimensions keep the per-point dot
    /// products, whose sums stay in registers.
    pub fn violations(&self, pts: &VRep) -> Vec<f64> {
        let mut worst = Vec::new();
        self.violations_into(pts, &mut worst, &mut Vec::new(), &mut Vec::new());
        worst
    }

    /// [`HRep::violations`] into `worst`, with the transposed points and
    /// row values in `xt` and `value`: no allocation once they are large
    /// enough.
    pub fn violations_into(
        &self,
        pts: &VRep,
        worst: &mut Vec<f64>,
        xt: &mut Vec<f64>,
        value: &mut Vec<f64>,
    ) {
        let (d, nv) = (self.dim, pts.len());
        assert_eq!(pts.dim(), d, "point dimension");
        let sparse = || {
            let nnz = self
                .a
                .iter()
                .chain(&self.eq_a)
                .filter(|&&x| x != 0.0)
                .count();
            3 * nnz <= self.a.len() + self.eq_a.len()
        };
        worst.clear();
        if d == 0 || (d > 3 && !sparse()) {
            worst.extend(pts.points().map(|x| self.violation(x)));
            return;
        }
        worst.resize(nv, 0.0);
        if nv == 0 {
            return;
        }
        // xt[j * nv + k] = coordinate j of point k.
        xt.clear();
        xt.resize(d * nv, 0.0);
        for (k, x) in pts.points().enumerate() {
            for (j, &v) in x.iter().enumerate() {
                xt[j * nv + k] = v;
            }
        }
        if d == 3 {
            // The FFP's facets: one fused pass per row.
            let (x0, rest) = xt.split_at(nv);
            let (x1, x2) = rest.split_at(nv);
            // Zipped columns: no bounds checks, so the loop vectorises.
            worst_3(&self.a, &self.b, [x0, x1, x2], worst);
            for (e, &f) in self.eq_a.chunks_exact(3).zip(&self.eq_b) {
                let (e0, e1, e2) = (e[0], e[1], e[2]);
                for (((w, p), q), r) in worst.iter_mut().zip(x0).zip(x1).zip(x2) {
                    *w = w.max((e0 * p + e1 * q + e2 * r - f).abs());
                }
            }
            return;
        }
        value.clear();
        value.resize(nv, 0.0);
        let xt = &*xt;
        let row_values = |a: &[f64], value: &mut [f64]| {
            let mut first = true;
            for (&aj, col) in a.iter().zip(xt.chunks_exact(nv)) {
                if aj == 0.0 {
                    continue;
                }
                if first {
                    for (v, x) in value.iter_mut().zip(col) {
                        *v = aj * x;
                    }
                    first = false;
                } else {
                    for (v, x) in value.iter_mut().zip(col) {
                        *v += aj * x;
                    }
                }
            }
            if first {
                value.fill(0.0);
            }
        };
        for (a, &b) in self.a.chunks_exact(d).zip(&self.b) {
            row_values(a, value);
            for (w, v) in worst.iter_mut().zip(value.iter()) {
                *w = w.max(v - b);
            }
        }
        for (e, &f) in self.eq_a.chunks_exact(d).zip(&self.eq_b) {
            row_values(e, value);
            for (w, v) in worst.iter_mut().zip(value.iter()) {
                *w = w.max((v - f).abs());
            }
        }
    }

    /// [`HRep::violation`] for `x` of length `N` (`None` otherwise).
    fn worst_fixed<const N: usize>(&self, x: &[f64]) -> Option<f64> {
        let x: &[f64; N] = x.try_into().ok()?;
        let (rows, _) = self.a.as_chunks::<N>();
        let (eqs, _) = self.eq_a.as_chunks::<N>();
        let worst = rows
            .iter()
            .zip(&self.b)
            .fold(0.0f64, |w, (a, b)| w.max(linalg::dot_fixed(a, x) - b));
        Some(eqs.iter().zip(&self.eq_b).fold(worst, |w, (e, f)| {
            w.max((linalg::dot_fixed(e, x) - f).abs())
        }))
    }

    /// The rows of `self` followed by those of `other` (the intersection).
    pub fn intersect(&self, other: &HRep) -> Result<HRep, PolytopeError> {
        if self.dim != other.dim {
            return Err(PolytopeError::DimensionMismatch(self.dim, other.dim));
        }
        let mut h = self.clone();
        h.a.extend_from_slice(&other.a);
        h.b.extend_from_slice(&other.b);
        h.eq_a.extend_from_slice(&other.eq_a);
        h.eq_b.extend_from_slice(&other.eq_b);
        Ok(h)
    }
}

/// V-representation: points in dimension `dim` (the polytope is their hull).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VRep {
    dim: usize,
    pts: Vec<f64>,
}

impl VRep {
    /// No points, dimension `dim`.
    pub fn new(dim: usize) -> Self {
        VRep {
            dim,
            pts: Vec::new(),
        }
    }

    /// Remove every point, set the dimension to `dim` (the memory stays).
    pub fn reset(&mut self, dim: usize) {
        self.dim = dim;
        self.pts.clear();
    }

    /// Make `self` a copy of `other`, reusing its memory.
    pub fn copy_from(&mut self, other: &VRep) {
        self.dim = other.dim;
        self.pts.clone_from(&other.pts);
    }

    /// Room for `n` more points.
    pub fn reserve(&mut self, n: usize) {
        self.pts.reserve(n * self.dim);
    }

    /// From a list of points.
    pub fn from_points<P: AsRef<[f64]>>(dim: usize, pts: impl IntoIterator<Item = P>) -> Self {
        let pts = pts.into_iter();
        let mut v = VRep::new(dim);
        v.pts.reserve(pts.size_hint().0 * dim);
        for p in pts {
            v.push(p.as_ref());
        }
        v
    }

    /// Ambient dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Add a point.
    pub fn push(&mut self, p: &[f64]) {
        assert_eq!(p.len(), self.dim, "point length");
        self.pts.extend_from_slice(p);
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.pts.len().checked_div(self.dim).unwrap_or(0)
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.pts.is_empty()
    }

    /// Point `i`.
    pub fn point(&self, i: usize) -> &[f64] {
        &self.pts[i * self.dim..(i + 1) * self.dim]
    }

    /// Iterator over the points.
    pub fn points(&self) -> impl Iterator<Item = &[f64]> + '_ {
        self.pts.chunks_exact(self.dim.max(1))
    }

    /// All coordinates, point after point.
    pub fn flat(&self) -> &[f64] {
        &self.pts
    }

    /// Support function `max_i u . v_i` (`-inf` without points).
    pub fn support(&self, u: &[f64]) -> f64 {
        self.points()
            .map(|p| linalg::dot(u, p))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Whether any coordinate is NaN or infinite.
    pub fn has_non_finite(&self) -> bool {
        self.pts.iter().any(|v| !v.is_finite())
    }
}

/// A bounded convex polytope in both representations.
///
/// Invariants (checked by the operations that build one): every vertex
/// satisfies every facet and equality within tolerance; every facet holds at
/// least `aff_dim` affinely independent vertices; `incidence[v]` is the set of
/// facets vertex `v` lies on; facet normals are unit; equalities are an
/// orthonormal description of the affine hull (`dim - aff_dim` of them).
#[derive(Debug, Clone, PartialEq)]
pub struct Polytope {
    /// Ambient dimension.
    pub dim: usize,
    /// Dimension of the polytope: `dim` when full, less when flat, -1 when empty.
    pub aff_dim: i32,
    /// Irredundant facets (unit normals) and the affine hull's equalities.
    /// For a flat polytope the facets are relative to the affine hull.
    pub h: HRep,
    /// The vertices.
    pub v: VRep,
    /// Per vertex, the facets it lies on (sorted indices).
    pub incidence: Incidence,
    /// Whether the result was computed (or recomputed) in exact arithmetic.
    pub exact: bool,
}

/// What kind of set a polytope is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// No points.
    Empty,
    /// Full-dimensional.
    Full,
    /// Lower-dimensional, of this dimension (0 is a point).
    Flat(usize),
}

/// The empty set in no dimension (a buffer to fill).
impl Default for Polytope {
    fn default() -> Self {
        Polytope::empty(0)
    }
}

impl Polytope {
    /// The empty set in dimension `dim`.
    pub fn empty(dim: usize) -> Self {
        Polytope {
            dim,
            aff_dim: -1,
            h: HRep::new(dim),
            v: VRep::new(dim),
            incidence: Incidence::new(),
            exact: false,
        }
    }

    /// The empty set in dimension `dim` with room for `vertices` vertices
    /// (each on up to `per_vertex` facets) and `facets` facets.
    pub fn with_capacity(dim: usize, vertices: usize, facets: usize, per_vertex: usize) -> Self {
        let mut p = Polytope::empty(dim);
        p.h.reserve(facets, dim);
        p.v.reserve(vertices);
        p.incidence.reserve(vertices, vertices * per_vertex);
        p
    }

    /// Make `self` a copy of `other`, reusing its memory (no allocation
    /// when it has room).
    pub fn copy_from(&mut self, other: &Polytope) {
        self.dim = other.dim;
        self.aff_dim = other.aff_dim;
        self.h.copy_from(&other.h);
        self.v.copy_from(&other.v);
        self.incidence.copy_from(&other.incidence);
        self.exact = other.exact;
    }

    /// Make `self` the empty set in dimension `dim`, keeping its memory.
    pub fn reset_empty(&mut self, dim: usize) {
        self.dim = dim;
        self.aff_dim = -1;
        self.h.reset(dim);
        self.v.reset(dim);
        self.incidence.clear();
        self.exact = false;
    }

    /// Empty, full or flat.
    pub fn status(&self) -> Status {
        if self.aff_dim < 0 {
            Status::Empty
        } else if self.aff_dim as usize == self.dim {
            Status::Full
        } else {
            Status::Flat(self.aff_dim as usize)
        }
    }

    /// Whether the polytope has no points.
    pub fn is_empty(&self) -> bool {
        self.aff_dim < 0
    }

    /// Support function `max_{x in P} u . x` (`-inf` when empty).
    pub fn support(&self, u: &[f64]) -> f64 {
        self.v.support(u)
    }

    /// Number of facets.
    pub fn n_facets(&self) -> usize {
        self.h.len()
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.v.len()
    }

    /// Indices of the vertices on facet `f`.
    pub fn facet_vertices(&self, f: usize) -> Vec<usize> {
        (0..self.n_vertices())
            .filter(|&v| self.incidence[v].binary_search(&f).is_ok())
            .collect()
    }

    /// A scale of the polytope: the largest absolute vertex coordinate, at
    /// least 1 (so tolerances stay meaningful for tiny polytopes near 0).
    pub fn scale(&self) -> f64 {
        self.v.flat().iter().fold(1.0f64, |m, x| m.max(x.abs()))
    }
}

/// `x` as an integer with the order of [`f64::total_cmp`]: sorting
/// `(total_key(x), index)` pairs compares integers (about half the cost of
/// a comparison closure on the small sorts of the result assembly).
pub(crate) fn total_key(x: f64) -> i64 {
    let bits = x.to_bits() as i64;
    bits ^ (((bits >> 63) as u64) >> 1) as i64
}

/// `worst[k] = max(worst[k], max_i a_i . x_k - b_i)` over the 3-D rows
/// `a` (row-major) for the points by coordinate column: the result checks'
/// pass over every facet and vertex. Also compiled for AVX2 and chosen at
/// run time (as `lp::maximize_6`; the same bits on either path).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn worst_3(a: &[f64], b: &[f64], [x0, x1, x2]: [&[f64]; 3], worst: &mut [f64]) {
    for (a, &b) in a.chunks_exact(3).zip(b) {
        let (a0, a1, a2) = (a[0], a[1], a[2]);
        for (((w, p), q), r) in worst.iter_mut().zip(x0).zip(x1).zip(x2) {
            // A compare, not `f64::max` (whose NaN rule costs a
            // compare and a blend per lane): `w` is never NaN.
            let v = a0 * p + a1 * q + a2 * r - b;
            *w = if v > *w { v } else { *w };
        }
    }
}

/// SplitMix64 in [-0.5, 0.5), for repeatable random points in unit tests.
#[cfg(test)]
pub(crate) fn test_rng(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *seed;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `worst_3` (AVX2 where the CPU has it) against the same loop compiled
    /// here for the baseline: the same bits.
    #[test]
    fn worst_3_dispatched_matches_plain_bit_for_bit() {
        let mut x = 0.41f64;
        let mut next = || {
            x = (x * 3.7 + 0.1).fract();
            200.0 * (x - 0.5)
        };
        let a: Vec<f64> = (0..3 * 29).map(|_| next() / 100.0).collect();
        let b: Vec<f64> = (0..29).map(|_| next()).collect();
        let cols: Vec<Vec<f64>> = (0..3).map(|_| (0..23).map(|_| next()).collect()).collect();
        let mut fast = vec![f64::NEG_INFINITY; 23];
        worst_3(&a, &b, [&cols[0], &cols[1], &cols[2]], &mut fast);
        for (p, w) in fast.iter().enumerate() {
            let plain = a
                .chunks_exact(3)
                .zip(&b)
                .fold(f64::NEG_INFINITY, |m, (r, &bi)| {
                    let v = r[0] * cols[0][p] + r[1] * cols[1][p] + r[2] * cols[2][p] - bi;
                    if v > m { v } else { m }
                });
            assert_eq!(w.to_bits(), plain.to_bits(), "point {p}");
        }
    }

    /// `violations` (both its sparse and its dense path) against one
    /// `violation` per point: random rows with a given share of zeros,
    /// equalities, points inside and outside, in 3, 7 and 12 dimensions.
    #[test]
    fn violations_equal_the_per_point_values() {
        let mut seed = 7u64;
        for d in [3usize, 7, 12] {
            for zero_share in [0.0, 0.5, 0.8, 1.0] {
                let mut h = HRep::new(d);
                let mut row = vec![0.0; d];
                for i in 0..20 {
                    for x in row.iter_mut() {
                        let keep = test_rng(&mut seed) + 0.5 >= zero_share;
                        *x = if keep { test_rng(&mut seed) } else { 0.0 };
                    }
                    if i % 7 == 3 {
                        h.push_eq(&row, test_rng(&mut seed) * 0.1);
                    } else {
                        h.push(&row, 0.5 + test_rng(&mut seed));
                    }
                }
                let mut pts = VRep::new(d);
                for _ in 0..37 {
                    let x: Vec<f64> = (0..d).map(|_| 3.0 * test_rng(&mut seed)).collect();
                    pts.push(&x);
                }
                let all = h.violations(&pts);
                assert_eq!(all.len(), pts.len());
                for (k, x) in pts.points().enumerate() {
                    let one = h.violation(x);
                    assert!(
                        (all[k] - one).abs() <= 1e-12 * (1.0 + one.abs()),
                        "d {d} zeros {zero_share} point {k}: {} vs {one}",
                        all[k]
                    );
                }
                assert!(h.violations(&VRep::new(d)).is_empty());
            }
        }
    }

    #[test]
    fn total_key_orders_as_total_cmp() {
        let mut seed = 3u64;
        let mut xs: Vec<f64> = (0..500).map(|_| test_rng(&mut seed) * 1e3).collect();
        xs.extend([
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            f64::MAX,
            f64::MIN,
            5e-324,
            -5e-324,
        ]);
        for &a in &xs {
            for &b in &xs[..40] {
                assert_eq!(total_key(a).cmp(&total_key(b)), a.total_cmp(&b), "{a} {b}");
            }
        }
    }
}

//! A small dense simplex for `max c . z  s.t.  A z <= b` over a bounded
//! polytope, in inequality (active-set) form, made to be called many times
//! on the same polytope with different objectives.
//!
//! The state is a vertex `z`, its basis (the `k` tight, independent rows) and
//! the basis inverse. An objective is optimal at the vertex when its
//! multipliers `y = A_B^{-T} c` are all non-negative; otherwise the row with
//! the most negative multiplier leaves (Bland's rule after a streak of
//! degenerate pivots, so the method cannot cycle), the ratio test picks the
//! entering row, and the inverse is updated by Sherman-Morrison and
//! refactored every [`REFACTOR_EVERY`] pivots. Successive objectives start
//! from the previous optimum, so an incremental projection pays a few pivots
//! per direction. A first vertex comes from k ratio tests when the origin is
//! feasible (a crash), else from a phase-1 problem started at a corner of a
//! large box. Optima can be saved and restored ([`Bank`]), and the pivot
//! loop is compiled for the k of the FFP lifts (3, 4, 6, 7).
//!
//! Why hand-written: the LP has 6 variables and ~50 rows and is solved ~30-50
//! times per configuration from a warm start; general LP crates (interior
//! point or sparse simplex) cost more per solve than the whole projection.

use crate::tolerance::Tolerances;

/// Pivots between refactorisations of the basis inverse.
pub const REFACTOR_EVERY: usize = 48;

// Internal thresholds of the pivot loop, relative to the data they compare
// (machine epsilon is 2.2e-16). They are constants, not settings: they
// guard the arithmetic, not the answer, which the callers check.

/// Multipliers below this times the objective's size count as zero
/// (~4500 eps: the updated multipliers' rounding over a few dozen pivots).
pub(crate) const MULTIPLIER_ZERO: f64 = 1e-12;
/// Rows whose `a . d` is below this times `|d|` do not block a move (~45000
/// eps: the direction's rounding after a Sherman-Morrison update).
const RATIO_ZERO: f64 = 1e-11;
/// Ratios within this relative amount are ties (~5 eps), broken by the
/// larger `|a . d|` or by Bland's rule.
const TIE: f64 = 1e-15;
/// A step shorter than this (the polytope's size is ~1) is degenerate.
const DEGENERATE_STEP: f64 = 1e-13;
/// Pivots and Sherman-Morrison denominators below this are singular.
const SINGULAR: f64 = 1e-14;
/// The crash start moves up the objective when its part off the chosen
/// normals exceeds this relative amount, else along a coordinate axis.
const CRASH_OFF_NORMALS: f64 = 1e-6;
/// Rows whose `a . d` (unit `d`) is below this do not block a crash move.
const CRASH_RATIO_ZERO: f64 = 1e-9;

/// Why an LP could not be solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LpError {
    /// `{A z <= b}` is empty.
    Infeasible,
    /// The objective is unbounded, or the polytope reaches the phase-1 box.
    Unbounded,
    /// Pivot limit reached or a singular basis: numerical trouble.
    Stalled,
}

/// Saved vertices of one [`Simplex`] (basis, inverse, point), to test
/// optimality or warm-start from later.
#[derive(Debug, Clone, Default)]
pub struct Bank {
    basis: Vec<usize>,
    binv: Vec<f64>,
    z: Vec<f64>,
    slack: Vec<f64>,
    since: Vec<usize>,
}

impl Bank {
    /// Room for `n` saved vertices of a simplex in `k` variables on `m` rows.
    pub fn reserve(&mut self, n: usize, k: usize, m: usize) {
        self.basis.reserve(n * k);
        self.binv.reserve(n * k * k);
        self.z.reserve(n * k);
        self.slack.reserve(n * m);
        self.since.reserve(n);
    }

    /// The basis (tight rows) of saved vertex `id` of a simplex in `k`
    /// variables.
    pub fn basis(&self, id: usize, k: usize) -> &[usize] {
        &self.basis[id * k..(id + 1) * k]
    }

    /// Forget every saved vertex (keeping the memory).
    pub fn clear(&mut self) {
        self.basis.clear();
        self.binv.clear();
        self.z.clear();
        self.slack.clear();
        self.since.clear();
    }
}

/// Phase 1's lists, kept between starts.
#[derive(Debug, Clone, Default)]
struct Phase1 {
    basis: Vec<usize>,
    c: Vec<f64>,
    cand: Vec<usize>,
    rows: Vec<f64>,
    independent: crate::polytope::linalg::IndependentRows<f64>,
}

impl Phase1 {
    /// `c` the objective of phase 1 in `n` variables: `-s`, the last.
    fn minimise_s(&mut self, n: usize) {
        self.c.clear();
        self.c.resize(n, 0.0);
        self.c[n - 1] = -1.0;
    }
}

/// The simplex state on one polytope.
#[derive(Debug, Clone, Default)]
pub struct Simplex {
    k: usize,
    m: usize,
    a: Vec<f64>,
    /// The same rows column-major (`at[j * m + i] = a_ij`): the ratio test
    /// and slack updates run down columns, which vectorises.
    at: Vec<f64>,
    b: Vec<f64>,
    z: Vec<f64>,
    basis: Vec<usize>,
    in_basis: Vec<bool>,
    binv: Vec<f64>,
    slack: Vec<f64>,
    /// `a_i . d` of the last ratio test.
    ad: Vec<f64>,
    y: Vec<f64>,
    d: Vec<f64>,
    r: Vec<f64>,
    work: Vec<f64>,
    since_refactor: usize,
    /// Pivots made so far (for tuning and tests).
    pub pivots: usize,
    /// Phase 1's working memory.
    phase1: Phase1,
    /// The start's radius (see [`Simplex::start`]): an empty verdict is
    /// proved for the points within it.
    radius: f64,
    /// The least violation of the last empty verdict's certificate (see
    /// [`Simplex::certified_violation`]).
    violation: f64,
    /// That certificate's rows and weights (see [`Simplex::certificate`]).
    cert: Vec<(usize, f64)>,
    /// The caller's tolerances: `zero` for phase 1's infeasibility and a
    /// start's feasibility (relative to the offsets), `rank` for a start's
    /// independent rows.
    pub tol: Tolerances,
}

impl Simplex {
    /// An empty simplex with these tolerances (see [`Simplex::tol`]).
    pub fn new(tol: &Tolerances) -> Simplex {
        Simplex {
            tol: *tol,
            ..Simplex::default()
        }
    }

    /// Room for problems of up to `k` variables and `m` rows: no
    /// allocation in [`Simplex::start_towards`] and the solves after it.
    pub fn reserve(&mut self, k: usize, m: usize) {
        // Phase 1 is the larger problem: k + 1 variables, m + 2 k + 1 rows.
        let (n1, m1) = (k + 1, m + 2 * k + 1);
        for v in [&mut self.a, &mut self.at] {
            v.reserve(n1 * m1);
        }
        for v in [&mut self.b, &mut self.slack, &mut self.ad] {
            v.reserve(m1);
        }
        self.in_basis.reserve(m1);
        for v in [&mut self.z, &mut self.y, &mut self.d, &mut self.r] {
            v.reserve(n1);
        }
        self.basis.reserve(n1);
        self.cert.reserve(n1);
        self.binv.reserve(n1 * n1);
        self.work.reserve(2 * n1 * n1);
        let p1 = &mut self.phase1;
        p1.basis.reserve(n1);
        p1.c.reserve(n1);
        p1.cand.reserve(n1);
        p1.rows.reserve(n1 * k);
        p1.independent.reserve(k, k);
    }

    /// After a start that returned [`LpError::Infeasible`]: the amount
    /// by which every point within the start's radius violates at least
    /// one row (a Farkas certificate checked in floating point, rounding
    /// bounded). Zero otherwise.
    pub fn certified_violation(&self) -> f64 {
        self.violation
    }

    /// After a start that returned [`LpError::Infeasible`]: the rows of
    /// its certificate (indices into the start's rows) with their weights,
    /// which sum to 1. No point within the start's radius satisfies these
    /// rows together. Empty otherwise.
    pub fn certificate(&self) -> &[(usize, f64)] {
        &self.cert
    }

    /// Dimension of `z`.
    pub fn dim(&self) -> usize {
        self.k
    }

    /// The current vertex.
    pub fn vertex(&self) -> &[f64] {
        &self.z
    }

    /// The current basis (tight rows).
    pub fn basis(&self) -> &[usize] {
        &self.basis
    }

    /// The multipliers of objective `c` at the current vertex, one per
    /// basis row (`A_B^T y = c`; all `>= 0` at an optimum of `c`): into
    /// `y`, in [`Simplex::basis`]'s order.
    pub fn multipliers(&self, c: &[f64], y: &mut Vec<f64>) {
        let k = self.k;
        y.clear();
        y.resize(k, 0.0);
        for (row, &cr) in self.binv[..k * k].chunks_exact(k).zip(c) {
            for (yq, bq) in y.iter_mut().zip(row) {
                *yq += bq * cr;
            }
        }
    }

    /// Save the current vertex and basis in `bank`; returns its index there.
    pub fn save(&self, bank: &mut Bank) -> usize {
        bank.basis.extend_from_slice(&self.basis);
        bank.binv.extend_from_slice(&self.binv);
        bank.z.extend_from_slice(&self.z);
        bank.slack.extend_from_slice(&self.slack);
        bank.since.push(self.since_refactor);
        bank.since.len() - 1
    }

    /// Whether saved vertex `id` is optimal for `c`: its multipliers
    /// `A_B^{-T} c` are non-negative within the tolerance [`Simplex::maximize`]
    /// uses, so a solve started there would stop at once. Returns `c . z`.
    pub fn optimal_at(&self, bank: &Bank, id: usize, c: &[f64]) -> Option<f64> {
        (self.negative_multipliers(bank, id, c).0 == 0).then(|| {
            let k = self.k;
            let z = &bank.z[id * k..(id + 1) * k];
            c.iter().zip(z).map(|(x, y)| x * y).sum()
        })
    }

    /// How far saved vertex `id` is from optimal for `c`: the number of
    /// multipliers below the tolerance of [`Simplex::maximize`] (0: optimal)
    /// and the least multiplier. Of several saved vertices, the one with
    /// the fewest negative multipliers tends to need the fewest pivots.
    pub fn negative_multipliers(&self, bank: &Bank, id: usize, c: &[f64]) -> (usize, f64) {
        match self.k {
            6 => negative_multipliers_6(self, bank, id, c),
            _ => self.negative_multipliers_k::<0>(bank, id, c),
        }
    }

    #[inline(always)]
    fn negative_multipliers_k<const K: usize>(
        &self,
        bank: &Bank,
        id: usize,
        c: &[f64],
    ) -> (usize, f64) {
        let k = if K > 0 { K } else { self.k };
        let c = &c[..k];
        let cscale = c.iter().fold(0.0f64, |x, v| x.max(v.abs())).max(1e-300);
        let eps_y = MULTIPLIER_ZERO * cscale;
        let binv = &bank.binv[id * k * k..(id + 1) * k * k];
        // y = A_B^{-T} c, row by row of the inverse (the inner loop runs
        // along a row and vectorises; column order would stride).
        let mut y = [0.0f64; 8];
        if k > y.len() {
            return (usize::MAX, f64::NEG_INFINITY);
        }
        let y = &mut y[..k];
        for (row, &cr) in binv.chunks_exact(k).zip(c) {
            for (yq, bq) in y.iter_mut().zip(row) {
                *yq += bq * cr;
            }
        }
        let count = y.iter().filter(|&&v| v < -eps_y).count();
        let least = y.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        (count, least)
    }

    /// Make saved vertex `id` the current one (a warm start near a known
    /// answer).
    pub fn restore(&mut self, bank: &Bank, id: usize) {
        let (k, m) = (self.k, self.m);
        for &i in &self.basis {
            self.in_basis[i] = false;
        }
        self.basis
            .copy_from_slice(&bank.basis[id * k..(id + 1) * k]);
        for &i in &self.basis {
            self.in_basis[i] = true;
        }
        self.binv
            .copy_from_slice(&bank.binv[id * k * k..(id + 1) * k * k]);
        self.z.copy_from_slice(&bank.z[id * k..(id + 1) * k]);
        self.slack
            .copy_from_slice(&bank.slack[id * m..(id + 1) * m]);
        self.since_refactor = bank.since[id];
    }

    /// Set up `{z in R^k : a_i . z <= b_i}` (rows row-major) and find a first
    /// vertex. `radius` must exceed the polytope's extent from the origin
    /// (when the origin is outside and phase 1 from inside stalls, the
    /// general phase 1 starts at a corner of the box `|z_j| <= radius`).
    pub fn start(&mut self, k: usize, a: &[f64], b: &[f64], radius: f64) -> Result<(), LpError> {
        self.start_towards(k, a, b, radius, None)
    }

    /// [`Simplex::start`], with the first vertex found by moving up the
    /// objective `c` (projected on the rows met so far) when the origin is
    /// feasible: the vertex is then a few pivots from `c`'s optimum.
    pub fn start_towards(
        &mut self,
        k: usize,
        a: &[f64],
        b: &[f64],
        radius: f64,
        c: Option<&[f64]>,
    ) -> Result<(), LpError> {
        self.radius = radius;
        self.violation = 0.0;
        self.cert.clear();
        // The origin is feasible in most FFP lifts (it is the least-norm
        // force distribution); a vertex is then k ratio tests away, where
        // phase 1 costs ~15 pivots of a larger problem.
        if b.iter().all(|&x| x >= 0.0) {
            match self.crash(k, a, b, c) {
                Err(LpError::Stalled) => {}
                r => return r,
            }
        } else {
            let mut p1 = std::mem::take(&mut self.phase1);
            let result = self.phase1_from_inside(k, a, b, &mut p1);
            self.phase1 = p1;
            match result {
                Err(LpError::Stalled | LpError::Unbounded) => {}
                r => return r,
            }
        }
        self.phase1_box(k, a, b, radius)
    }

    /// The general phase 1, from a corner of the box `|z_j| <= radius`.
    fn phase1_box(&mut self, k: usize, a: &[f64], b: &[f64], radius: f64) -> Result<(), LpError> {
        let m = b.len();
        // Phase 1 in (z, s): a_i . z - s <= b_i, |z_j| <= R, -s <= 0; max -s.
        let n = k + 1;
        let rows1 = m + 2 * k + 1;
        self.reset(n, rows1);
        for i in 0..m {
            self.a[i * n..i * n + k].copy_from_slice(&a[i * k..(i + 1) * k]);
            self.a[i * n + k] = -1.0;
            self.b[i] = b[i];
        }
        for j in 0..k {
            let (lo, hi) = (m + 2 * j, m + 2 * j + 1);
            self.a[lo * n + j] = -1.0;
            self.b[lo] = radius;
            self.a[hi * n + j] = 1.0;
            self.b[hi] = radius;
        }
        let s_row = m + 2 * k;
        self.a[s_row * n + k] = -1.0;
        self.b[s_row] = 0.0;
        // Start at the corner z = -R: the k lower box rows and the most
        // violated row (or s >= 0 when the corner is feasible).
        let worst = (0..m)
            .map(|i| {
                (
                    i,
                    -radius * a[i * k..(i + 1) * k].iter().sum::<f64>() - b[i],
                )
            })
            .max_by(|x, y| x.1.total_cmp(&y.1));
        let first = match worst {
            Some((i, v)) if v > 0.0 => i,
            _ => s_row,
        };
        // Taken out of `self` while it works (restored below and on every
        // early return): no allocation once they have grown.
        let mut p1 = std::mem::take(&mut self.phase1);
        let result = self.phase1_vertex(k, a, b, first, s_row, &mut p1);
        self.phase1 = p1;
        result
    }

    /// Phase 1 when the origin is outside: in `(z, s)` the rows
    /// `a_i . z - s <= b_i` and `s >= 0` hold strictly at `z = 0`,
    /// `s = s0` (twice the worst violation), so the crash's moves down `s`
    /// from there (coordinates `(z, s - s0)`, whose origin is that point)
    /// reach a vertex near `min s`; the simplex ends it, and the optimum's
    /// original rows are a vertex of the polytope. The box corner of the
    /// general phase 1 is its `k` box rows and many pivots away from there
    /// (a third of the bundled sweep's cells start this way; BENCHMARKS.md,
    /// session 24). `Stalled` or `Unbounded`: the caller takes the general
    /// phase 1.
    fn phase1_from_inside(
        &mut self,
        k: usize,
        a: &[f64],
        b: &[f64],
        p1: &mut Phase1,
    ) -> Result<(), LpError> {
        let (m, n) = (b.len(), k + 1);
        let s0 = 2.0 * b.iter().fold(0.0f64, |w, &x| w.max(-x));
        if !(s0 > 0.0 && s0.is_finite()) {
            return Err(LpError::Stalled);
        }
        self.reset(n, m + 1);
        for i in 0..m {
            self.a[i * n..i * n + k].copy_from_slice(&a[i * k..(i + 1) * k]);
            self.a[i * n + k] = -1.0;
            self.b[i] = b[i] + s0;
        }
        self.a[m * n + k] = -1.0;
        self.b[m] = s0;
        self.transpose_rows();
        p1.minimise_s(n);
        self.crash_moves(Some(&p1.c))?;
        self.least_violation(b, s0, p1)?;
        self.vertex_from_rows(k, a, b, p1)
    }

    /// Phase 1's simplex from the current vertex, `s` (`shift` plus the
    /// variable's value, whose negative `p1.c` maximises) down to its
    /// least: `Infeasible` when that is above zero, else the optimum's
    /// original basis rows (index below `b.len()`) into `p1.cand`.
    fn least_violation(&mut self, b: &[f64], shift: f64, p1: &mut Phase1) -> Result<(), LpError> {
        let s = shift - self.maximize(&p1.c)?;
        let scale = b.iter().fold(1.0f64, |x, v| x.max(v.abs()));
        let slack = self.tol.lp_slack() * scale;
        if s > slack {
            // The verdict stands only on a Farkas certificate from the
            // optimum's multipliers, checked on the original rows: else it
            // is numerical trouble, not an empty polytope. Weights at
            // rounding level (below 1e-12 of the largest) are dropped, so
            // that the certificate names the rows it stands on.
            let n = self.k;
            let (a, basis, y) = (&self.a, &self.basis, &self.y);
            let wmax = y.iter().fold(0.0f64, |x, &w| x.max(w));
            let kept = basis
                .iter()
                .zip(y)
                .filter(move |&(&i, &w)| i < b.len() && w > 1e-12 * wmax);
            let rows = kept
                .clone()
                .map(|(&i, &w)| (&a[i * n..i * n + n - 1], b[i], w));
            let v = certified_violation(rows.clone(), self.radius, &mut self.r[..n - 1]);
            if v > 0.5 * slack {
                self.violation = v;
                let total: f64 = rows.map(|(_, _, w)| w).sum();
                self.cert.clear();
                self.cert.extend(kept.map(|(&i, &w)| (i, w / total)));
                return Err(LpError::Infeasible);
            }
            return Err(LpError::Stalled);
        }
        let m = b.len();
        p1.cand.clear();
        p1.cand
            .extend(self.basis.iter().copied().filter(|&i| i < m));
        Ok(())
    }

    /// The rest of phase 1 from the corner basis: maximise `-s`, then a
    /// vertex of the original rows from the optimum's basis.
    fn phase1_vertex(
        &mut self,
        k: usize,
        a: &[f64],
        b: &[f64],
        first: usize,
        s_row: usize,
        p1: &mut Phase1,
    ) -> Result<(), LpError> {
        let (m, n) = (b.len(), k + 1);
        p1.basis.clear();
        p1.basis.extend((0..k).map(|j| m + 2 * j));
        p1.basis.push(first);
        self.set_basis(&p1.basis)?;
        p1.minimise_s(n);
        self.least_violation(b, 0.0, p1)?;
        // A vertex of the original polytope: k independent original rows of
        // the phase-1 basis (box rows there mean the box is too small).
        if self.basis.iter().any(|&i| i >= m && i < s_row) {
            return Err(LpError::Unbounded);
        }
        self.vertex_from_rows(k, a, b, p1)
    }

    /// The vertex of the original rows on `k` independent rows among the
    /// phase-1 optimum's original basis rows `p1.cand`.
    fn vertex_from_rows(
        &mut self,
        k: usize,
        a: &[f64],
        b: &[f64],
        p1: &mut Phase1,
    ) -> Result<(), LpError> {
        let m = b.len();
        p1.rows.clear();
        p1.rows.extend(
            p1.cand
                .iter()
                .flat_map(|&i| a[i * k..(i + 1) * k].iter().copied()),
        );
        let pick = p1
            .independent
            .find(&p1.rows, k, 0..p1.cand.len(), k, &self.tol);
        if pick.len() < k {
            return Err(LpError::Stalled);
        }
        p1.basis.clear();
        p1.basis.extend(pick.iter().map(|&p| p1.cand[p]));
        self.reset(k, m);
        self.a.copy_from_slice(a);
        self.b.copy_from_slice(b);
        self.set_basis(&p1.basis)
    }

    /// A vertex from the feasible origin: k moves, each along a direction
    /// on which the rows already tight stay tight, to the first row that
    /// blocks it. Every blocking row is independent of the earlier ones (it
    /// has `a . d != 0` where they have 0), so they form a basis.
    fn crash(&mut self, k: usize, a: &[f64], b: &[f64], c: Option<&[f64]>) -> Result<(), LpError> {
        let m = b.len();
        self.reset(k, m);
        self.a.copy_from_slice(a);
        self.b.copy_from_slice(b);
        self.transpose_rows();
        self.crash_moves(c)
    }

    fn crash_moves(&mut self, c: Option<&[f64]>) -> Result<(), LpError> {
        match self.k {
            6 => crash_moves_6(self, c),
            7 => crash_moves_7(self, c),
            3 => self.crash_moves_k::<3>(c),
            _ => self.crash_moves_k::<0>(c),
        }
    }

    /// The moves of [`Simplex::crash`] with `k == K` known at compile time
    /// (`K = 0`: any `k`), on buffers of the simplex (no allocation), from
    /// the state `reset` left (origin, no row in the basis).
    #[inline(always)]
    fn crash_moves_k<const K: usize>(&mut self, c: Option<&[f64]>) -> Result<(), LpError> {
        let k = if K > 0 { K } else { self.k };
        let m = self.m;
        self.slack.copy_from_slice(&self.b);
        self.basis.clear();
        // Orthonormal normals of the chosen rows, k each.
        self.work.clear();
        self.work.resize(k * k, 0.0);
        let cn = c.map_or(0.0, |c| c[..k].iter().map(|x| x * x).sum::<f64>().sqrt());
        for step in 0..k {
            let Simplex {
                work,
                d,
                r,
                ad,
                at,
                slack,
                in_basis,
                z,
                a,
                basis,
                ..
            } = self;
            let (q, d, r) = (&work[..step * k], &mut d[..k], &mut r[..k]);
            // Up the objective where it has a part off the chosen normals
            // (only +d then), else along the coordinate axis with the
            // largest part off them.
            let mut up = false;
            if let Some(c) = c {
                d.copy_from_slice(&c[..k]);
                orthogonalise(d, q);
                let dn = d.iter().map(|x| x * x).sum::<f64>().sqrt();
                up = cn > 0.0 && dn > CRASH_OFF_NORMALS * cn;
            }
            if !up {
                let mut best = (0usize, -1.0f64);
                for col in 0..k {
                    let res = 1.0
                        - (0..step)
                            .map(|p| q[p * k + col] * q[p * k + col])
                            .sum::<f64>();
                    if res > best.1 {
                        best = (col, res);
                    }
                }
                d.fill(0.0);
                d[best.0] = 1.0;
                orthogonalise(d, q);
            }
            // `a_i . d` down the columns of the transposed rows.
            column_products(&mut ad[..m], &at[..k * m], d);
            // Along d or -d, whichever meets a row first.
            let mut hit: Option<(usize, f64, f64)> = None;
            let signs: &[f64] = if up { &[1.0] } else { &[1.0, -1.0] };
            let (slack, in_basis) = (&mut slack[..m], &mut in_basis[..m]);
            for &sign in signs {
                let mut bt = f64::INFINITY;
                for i in 0..m {
                    let adi = sign * ad[i];
                    if adi <= CRASH_RATIO_ZERO || in_basis[i] {
                        continue;
                    }
                    // A product rules out most rows without the division
                    // (its factor covers both roundings; see `maximize`).
                    let s = slack[i].max(0.0);
                    if s > bt * adi * (1.0 + TIE) {
                        continue;
                    }
                    let t = s / adi;
                    if t < bt {
                        bt = t;
                        hit = Some((i, t, sign));
                    }
                }
                if hit.is_some() {
                    break;
                }
            }
            let Some((i, t, sign)) = hit else {
                return Err(LpError::Unbounded);
            };
            for (zr, dr) in z[..k].iter_mut().zip(d.iter()) {
                *zr += sign * t * dr;
            }
            for (sr, adr) in slack.iter_mut().zip(ad.iter()) {
                *sr -= sign * t * adr;
            }
            in_basis[i] = true;
            basis.push(i);
            // The new row's normal, orthonormalised against the others.
            r.copy_from_slice(&a[i * k..(i + 1) * k]);
            orthogonalise(r, q);
            let n = r.iter().map(|x| x * x).sum::<f64>().sqrt();
            if n < self.tol.rank {
                return Err(LpError::Stalled);
            }
            for (w, x) in work[step * k..(step + 1) * k].iter_mut().zip(r.iter()) {
                *w = x / n;
            }
        }
        self.refactor()?;
        // The basis's vertex must be feasible (it is, up to rounding, the
        // point the moves reached).
        let scale = self.b.iter().fold(1.0f64, |x, v| x.max(v.abs()));
        if self.slack.iter().any(|&s| s < -self.tol.lp_slack() * scale) {
            return Err(LpError::Stalled);
        }
        Ok(())
    }

    fn reset(&mut self, k: usize, m: usize) {
        self.k = k;
        self.m = m;
        self.a.clear();
        self.a.resize(m * k, 0.0);
        self.b.clear();
        self.b.resize(m, 0.0);
        self.z.clear();
        self.z.resize(k, 0.0);
        self.in_basis.clear();
        self.in_basis.resize(m, false);
        self.binv.clear();
        self.binv.resize(k * k, 0.0);
        self.slack.clear();
        self.slack.resize(m, 0.0);
        self.ad.clear();
        self.ad.resize(m, 0.0);
        for v in [&mut self.y, &mut self.d, &mut self.r] {
            v.clear();
            v.resize(k, 0.0);
        }
    }

    /// Make `basis` the current basis: invert it and move to its vertex.
    fn set_basis(&mut self, basis: &[usize]) -> Result<(), LpError> {
        self.transpose_rows();
        self.basis.clear();
        self.basis.extend_from_slice(basis);
        self.in_basis.iter_mut().for_each(|v| *v = false);
        for &i in basis {
            self.in_basis[i] = true;
        }
        self.refactor()
    }

    /// The column-major copy of the rows, `at`.
    fn transpose_rows(&mut self) {
        let (k, m) = (self.k, self.m);
        self.at.clear();
        self.at.resize(k * m, 0.0);
        if k == 6 {
            // The lift's k: one pass over the rows into six column slices.
            let (c0, rest) = self.at.split_at_mut(m);
            let (c1, rest) = rest.split_at_mut(m);
            let (c2, rest) = rest.split_at_mut(m);
            let (c3, rest) = rest.split_at_mut(m);
            let (c4, c5) = rest.split_at_mut(m);
            for (i, r) in self.a[..6 * m].chunks_exact(6).enumerate() {
                (c0[i], c1[i], c2[i]) = (r[0], r[1], r[2]);
                (c3[i], c4[i], c5[i]) = (r[3], r[4], r[5]);
            }
            return;
        }
        for i in 0..m {
            for j in 0..k {
                self.at[j * m + i] = self.a[i * k + j];
            }
        }
    }

    /// Recompute the basis inverse (Gauss-Jordan, partial pivoting), the
    /// vertex and the slacks from scratch.
    fn refactor(&mut self) -> Result<(), LpError> {
        match self.k {
            6 => self.refactor_k::<6>(),
            7 => self.refactor_k::<7>(),
            3 => self.refactor_k::<3>(),
            _ => self.refactor_k::<0>(),
        }
    }

    /// [`Simplex::refactor`] with `k == K` known at compile time (`K = 0`:
    /// any `k`): the loops over `[A_B | I]` unroll.
    fn refactor_k<const K: usize>(&mut self) -> Result<(), LpError> {
        let k = if K > 0 { K } else { self.k };
        let w = 2 * k;
        self.work.clear();
        self.work.resize(w * k, 0.0);
        let work = &mut self.work[..w * k];
        for (j, &i) in self.basis.iter().enumerate() {
            work[j * w..j * w + k].copy_from_slice(&self.a[i * k..(i + 1) * k]);
            work[j * w + k + j] = 1.0;
        }
        for c in 0..k {
            let mut p = c;
            for x in c + 1..k {
                // The last of equal magnitudes.
                if work[x * w + c].abs() >= work[p * w + c].abs() {
                    p = x;
                }
            }
            let piv = work[p * w + c];
            if piv.abs() < SINGULAR {
                return Err(LpError::Stalled);
            }
            if p != c {
                for q in 0..w {
                    work.swap(p * w + q, c * w + q);
                }
            }
            let (above, rest) = work.split_at_mut(c * w);
            let (row_c, below) = rest.split_at_mut(w);
            for x in row_c.iter_mut() {
                *x /= piv;
            }
            for row in above.chunks_exact_mut(w).chain(below.chunks_exact_mut(w)) {
                let f = row[c];
                if f != 0.0 {
                    for (x, y) in row.iter_mut().zip(row_c.iter()) {
                        *x -= f * y;
                    }
                }
            }
        }
        // work = [I | A_B^{-1}].
        for r in 0..k {
            self.binv[r * k..(r + 1) * k].copy_from_slice(&work[r * w + k..(r + 1) * w]);
        }
        // z = A_B^{-1} b_B.
        for r in 0..k {
            let mut s = 0.0;
            for (j, &i) in self.basis.iter().enumerate() {
                s += self.binv[r * k + j] * self.b[i];
            }
            self.z[r] = s;
        }
        let z = &self.z[..k];
        for (row, (sl, &bi)) in self
            .a
            .chunks_exact(k)
            .zip(self.slack.iter_mut().zip(&self.b))
        {
            let az: f64 = row.iter().zip(z).map(|(x, y)| x * y).sum();
            *sl = bi - az;
        }
        self.since_refactor = 0;
        Ok(())
    }

    /// Maximise `c . z` from the current vertex; returns the optimum. The
    /// optimal vertex is then [`Simplex::vertex`].
    pub fn maximize(&mut self, c: &[f64]) -> Result<f64, LpError> {
        // The FFP lifts of three stance legs have k = 6 (two legs: 3), their
        // phase-1 problems one more; a constant k lets the compiler unroll
        // the k-loops of every pivot.
        match self.k {
            6 => maximize_6(self, c),
            12 => maximize_12(self, c),
            7 => maximize_7(self, c),
            3 => maximize_3(self, c),
            4 => maximize_4(self, c),
            _ => maximize_any(self, c),
        }
    }

    /// [`Simplex::maximize`] with `k == K` known at compile time (`K = 0`:
    /// any `k`).
    #[inline(always)]
    fn maximize_k<const K: usize>(&mut self, c: &[f64]) -> Result<f64, LpError> {
        let k = if K > 0 { K } else { self.k };
        let m = self.m;
        let c = &c[..k];
        let cscale = c.iter().fold(0.0f64, |x, v| x.max(v.abs())).max(1e-300);
        let eps_y = MULTIPLIER_ZERO * cscale;
        let mut degenerate_streak = 0usize;
        // Whether `y` holds the multipliers of the current basis (a pivot
        // updates them in k operations; a refactorisation makes them anew).
        let mut y_current = false;
        for _ in 0..(50 * (m + k) + 100) {
            // Multipliers y = A_B^{-T} c.
            let y = &mut self.y[..k];
            if !y_current {
                y.fill(0.0);
                for (row, &cr) in self.binv[..k * k].chunks_exact(k).zip(c) {
                    for (yq, bq) in y.iter_mut().zip(row) {
                        *yq += bq * cr;
                    }
                }
            }
            // The leaving row: steepest edge, the most negative multiplier
            // per unit length of its edge direction (column j of the
            // inverse; fewer pivots than the plain most negative
            // multiplier on the FFP lifts, see BENCHMARKS.md), the first
            // of equals; or the
            // lowest row index under Bland's rule.
            let bland = degenerate_streak > 8;
            let mut leave = usize::MAX;
            if y.iter().any(|&yj| yj < -eps_y) {
                let mut len2 = [0.0f64; 8];
                let len2 = &mut len2[..k.min(8)];
                if !bland && k <= 8 {
                    for row in self.binv[..k * k].chunks_exact(k) {
                        for (l, b) in len2.iter_mut().zip(row) {
                            *l += b * b;
                        }
                    }
                }
                if bland {
                    let mut best = usize::MAX;
                    for (j, &yj) in y.iter().enumerate() {
                        if yj < -eps_y && self.basis[j] < best {
                            best = self.basis[j];
                            leave = j;
                        }
                    }
                } else if k <= 8 {
                    // The largest y_j^2 / len2_j among negative y_j, compared
                    // by cross products: no square root or division per
                    // candidate (their latency sat on every pivot's path).
                    let (mut by2, mut bl2) = (0.0f64, 1.0f64);
                    for (j, &yj) in y.iter().enumerate() {
                        if yj < -eps_y && yj * yj * bl2 > by2 * len2[j] {
                            (by2, bl2) = (yj * yj, len2[j]);
                            leave = j;
                        }
                    }
                } else {
                    let mut best = f64::INFINITY;
                    for (j, &yj) in y.iter().enumerate() {
                        if yj < -eps_y && yj < best {
                            best = yj;
                            leave = j;
                        }
                    }
                }
            }
            if leave == usize::MAX {
                return Ok(c.iter().zip(&self.z).map(|(x, y)| x * y).sum());
            }
            let j = leave;
            // Direction d = -A_B^{-1} e_j.
            let d = &mut self.d[..k];
            for (dr, row) in d.iter_mut().zip(self.binv[..k * k].chunks_exact(k)) {
                *dr = -row[j];
            }
            let dnorm = d.iter().fold(0.0f64, |x, v| x.max(v.abs()));
            let eps_p = RATIO_ZERO * dnorm;
            // a_i . d for every row at once, from the column-major copy.
            let ad = &mut self.ad[..m];
            let at = &self.at[..k * m];
            column_products(ad, at, d);
            // Ratio test; among ties (1e-15 relative) the larger |a . d|
            // (stability), or the lowest index under Bland's rule.
            let mut rt = RatioTest::new(eps_p, bland);
            let slack = &self.slack[..m];
            let in_basis = &self.in_basis[..m];
            rt.rows(ad, slack, in_basis);
            let RatioTest { ie, bt, bad, .. } = rt;
            if ie == usize::MAX {
                return Err(LpError::Unbounded);
            }
            degenerate_streak = if bt <= DEGENERATE_STEP {
                degenerate_streak + 1
            } else {
                0
            };
            let yj = self.y[j];
            match self.pivot::<K>(j, ie, bt, bad)? {
                // With Binv' = Binv - u r^T / den and u . c = y_j:
                // y' = y - r y_j / den.
                Some(inv_den) => {
                    let f = yj * inv_den;
                    for (yq, rq) in self.y[..k].iter_mut().zip(&self.r[..k]) {
                        *yq += f * rq;
                    }
                    y_current = true;
                }
                None => y_current = false,
            }
        }
        Err(LpError::Stalled)
    }

    /// Replace basis row `j` by row `ie`, moving `t` along `d`. Returns
    /// `-1 / den` of the Sherman-Morrison update (`r` then holds its
    /// vector), or `None` after a refactorisation.
    // Inlined so that it is compiled with its caller's instruction set
    // (`maximize_6`).
    #[inline(always)]
    fn pivot<const K: usize>(
        &mut self,
        j: usize,
        ie: usize,
        t: f64,
        ad: f64,
    ) -> Result<Option<f64>, LpError> {
        let k = if K > 0 { K } else { self.k };
        self.pivots += 1;
        let leaving = self.basis[j];
        self.basis[j] = ie;
        self.in_basis[leaving] = false;
        self.in_basis[ie] = true;
        self.since_refactor += 1;
        if self.since_refactor >= REFACTOR_EVERY {
            return self.refactor().map(|()| None);
        }
        let d = &self.d[..k];
        for (zr, dr) in self.z.iter_mut().zip(d) {
            *zr += t * dr;
        }
        let m = self.m;
        let (slack, step) = (&mut self.slack[..m], &self.ad[..m]);
        for i in 0..m {
            slack[i] -= t * step[i];
        }
        self.slack[ie] = 0.0;
        // Sherman-Morrison for replacing row j by w = a_ie:
        // Binv' = Binv - u v^T / den, u = Binv e_j = -d, v^T = w^T Binv - e_j^T,
        // den = w . u = -ad.
        let den = -ad;
        if den.abs() < SINGULAR {
            return self.refactor().map(|()| None);
        }
        let w = &self.a[ie * k..(ie + 1) * k];
        let r = &mut self.r[..k];
        r.fill(0.0);
        for (&wp, row) in w.iter().zip(self.binv[..k * k].chunks_exact(k)) {
            for (rq, bq) in r.iter_mut().zip(row) {
                *rq += wp * bq;
            }
        }
        r[j] -= 1.0;
        // One division for the k rows (a division costs several products).
        let inv_den = -1.0 / den;
        for (row, &dp) in self.binv[..k * k].chunks_exact_mut(k).zip(d) {
            let up = dp * inv_den;
            if up != 0.0 {
                for (bq, rq) in row.iter_mut().zip(r.iter()) {
                    *bq -= up * rq;
                }
            }
        }
        Ok(Some(inv_den))
    }
}

/// Farkas' lemma for `{z : a_q . z <= b_q}`, checked in floating point:
/// weights `w_q` (negative ones count as zero) scaled to sum 1 give
/// `r = sum w_q a_q` and `g = sum w_q b_q`, and every `z` with
/// `|z_j| <= radius` then has `sum w_q (a_q . z - b_q) >= -g - radius |r|_1`,
/// so it violates some row by at least that. Returns that bound less the
/// rounding of the sums (`n` terms: at most `n` eps of their absolute
/// values, doubled), or `-inf` when no weight is positive or one is not
/// finite. `r` is scratch
/// with one entry per column.
fn certified_violation<'a>(
    rows: impl Iterator<Item = (&'a [f64], f64, f64)> + Clone,
    radius: f64,
    r: &mut [f64],
) -> f64 {
    let (mut total, mut terms) = (0.0f64, 0usize);
    for (_, _, w) in rows.clone() {
        if !w.is_finite() {
            return f64::NEG_INFINITY;
        }
        if w > 0.0 {
            total += w;
            terms += 1;
        }
    }
    if !(total > 0.0 && total.is_finite()) {
        return f64::NEG_INFINITY;
    }
    r.fill(0.0);
    let (mut g, mut size_a, mut size_b) = (0.0f64, 0.0f64, 0.0f64);
    for (a, b, w) in rows {
        if w > 0.0 {
            let w = w / total;
            for (rj, aj) in r.iter_mut().zip(a) {
                *rj += w * aj;
            }
            size_a += w * a.iter().map(|x| x.abs()).sum::<f64>();
            g += w * b;
            size_b += w * b.abs();
        }
    }
    let rounding = 2.0 * (terms + 2) as f64 * f64::EPSILON * (radius * size_a + size_b);
    let r1: f64 = r.iter().map(|x| x.abs()).sum();
    let v = -g - radius * r1 - rounding;
    if v.is_finite() { v } else { f64::NEG_INFINITY }
}

/// The ratio test's state over the rows: the blocking row so far (`ie`,
/// `usize::MAX` for none), its step `bt` and its `a . d` (`bad`).
struct RatioTest {
    ie: usize,
    bt: f64,
    bad: f64,
    /// `bt + tie`, kept up to date where `bt` changes (rarely), so the
    /// common row costs one compare after its division.
    reach: f64,
    /// `reach` with the prefilter's factor, made where `reach` changes.
    reach_pre: f64,
    eps_p: f64,
    bland: bool,
}

impl RatioTest {
    #[inline(always)]
    fn new(eps_p: f64, bland: bool) -> RatioTest {
        RatioTest {
            ie: usize::MAX,
            bt: f64::INFINITY,
            bad: 0.0,
            reach: f64::INFINITY,
            reach_pre: f64::INFINITY,
            eps_p,
            bland,
        }
    }

    /// Whether any of four rows passes the first two tests of
    /// [`RatioTest::visit`] (the basis test left out: a superset). Written
    /// as the negated compares, so a NaN passes as it does there.
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // the NaN rule above
    #[inline(always)]
    fn any_may_block(&self, ad: &[f64; 4], slack: &[f64; 4]) -> bool {
        let mut pass = false;
        for (&adi, &sl) in ad.iter().zip(slack) {
            let s = if sl > 0.0 { sl } else { 0.0 };
            pass |= !(adi <= self.eps_p) & !(s > self.reach_pre * adi);
        }
        pass
    }

    /// Every row, in index order: the same choice as [`RatioTest::visit`]
    /// on each, bit for bit. Four rows at a time, first through the two
    /// cheap tests alone (no division, no branch per row): a group none of
    /// whose rows passes them is skipped whole. Each row of such a group
    /// would be skipped by `visit` too, with the same `reach_pre` (nothing
    /// in the group changes it). 1.5% fewer instructions per cold solve
    /// and per sweep (BENCHMARKS.md, session 24).
    #[inline(always)]
    fn rows(&mut self, ad: &[f64], slack: &[f64], in_basis: &[bool]) {
        let (ad4, ad_tail) = ad.as_chunks::<4>();
        let (sl4, _) = slack.as_chunks::<4>();
        for (g, (a4, s4)) in ad4.iter().zip(sl4).enumerate() {
            if self.any_may_block(a4, s4) {
                for l in 0..4 {
                    let i = 4 * g + l;
                    self.visit(i, a4[l], slack[i], in_basis[i]);
                }
            }
        }
        let done = 4 * ad4.len();
        for (l, &adi) in ad_tail.iter().enumerate() {
            let i = done + l;
            self.visit(i, adi, slack[i], in_basis[i]);
        }
    }

    /// Row `i` with `a_i . d = adi` and slack `slack`.
    #[inline(always)]
    fn visit(&mut self, i: usize, adi: f64, slack: f64, in_basis: bool) {
        if adi <= self.eps_p || in_basis {
            return;
        }
        // Most rows are far beyond the best ratio so far: a product rules
        // them out without the division (whose throughput, not its
        // instruction count, dominates this loop). The factor covers the
        // product's and the quotient's rounding, so no row the quotient
        // would keep is skipped. (A compare rather than `f64::max`: the
        // same for every slack, NaN included, without the NaN rule's extra
        // instructions.)
        let s = if slack > 0.0 { slack } else { 0.0 };
        if s > self.reach_pre * adi {
            return;
        }
        let t = s / adi;
        if t > self.reach {
            return;
        }
        let tie = TIE * (1.0 + self.bt);
        if self.ie == usize::MAX || t < self.bt - tie || (!self.bland && adi > self.bad) {
            (self.ie, self.bt, self.bad) = (i, t, adi);
            self.reach = self.bt + TIE * (1.0 + self.bt);
            self.reach_pre = self.reach * (1.0 + TIE);
        }
    }
}

/// `Simplex::maximize_k` for each `k` it is compiled for (`maximize_6`
/// the solver's, three stance legs; 7 phase 1's, 3 two legs', `any` the
/// calibration's), each also compiled for AVX2 and chosen at run time (the
/// `multiversion` crate: one feature check, then a cached function
/// pointer). The row loops (`a_i . d` over all rows, the slack update, the
/// inverse's update) run four lanes wide instead of SSE2's two: a fifth
/// fewer instructions in the LP, 8% fewer per cold solve (BENCHMARKS.md,
/// session 23). Only AVX2, not FMA: the same operations in the same order
/// (Rust never contracts `a * b + c` into a fused multiply-add, nor
/// reorders a sum), so the same bits on either path (a unit test compares
/// them).
macro_rules! maximize_for {
    ($($name:ident: $k:literal),*) => {$(
        #[multiversion::multiversion(targets("x86_64+avx2"))]
        fn $name(s: &mut Simplex, c: &[f64]) -> Result<f64, LpError> {
            s.maximize_k::<$k>(c)
        }
    )*};
}
maximize_for!(
    maximize_6: 6,
    maximize_3: 3,
    maximize_4: 4,
    maximize_7: 7,
    maximize_12: 12,
    maximize_any: 0
);

/// [`Simplex::negative_multipliers`] for `k = 6`, compiled as the `maximize_*` (AVX2 too).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn negative_multipliers_6(s: &Simplex, bank: &Bank, id: usize, c: &[f64]) -> (usize, f64) {
    s.negative_multipliers_k::<6>(bank, id, c)
}

/// The crash start's moves for `k = 6`, compiled as the `maximize_*` (AVX2 too).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn crash_moves_6(s: &mut Simplex, c: Option<&[f64]>) -> Result<(), LpError> {
    s.crash_moves_k::<6>(c)
}

/// The same for `k = 7`, phase 1 from inside ([`Simplex::phase1_from_inside`]).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn crash_moves_7(s: &mut Simplex, c: Option<&[f64]>) -> Result<(), LpError> {
    s.crash_moves_k::<7>(c)
}

/// `ad[i] = a_i . d` for the columns `at` (column-major, `ad.len()` rows
/// each, `d.len()` columns). Six columns, the solver's case, run as slices
/// of the rows' length, so the row loop vectorises (indexing
/// `at[j * m + i]` kept a bounds check per term and ran scalar, a tenth of
/// a cold solve). Both paths sum in the same order, so the same bits.
#[inline(always)]
fn column_products(ad: &mut [f64], at: &[f64], d: &[f64]) {
    let m = ad.len();
    if let (Some(c), &[d0, d1, d2, d3, d4, d5]) = (at.get(..6 * m), d) {
        let (c0, rest) = c.split_at(m);
        let (c1, rest) = rest.split_at(m);
        let (c2, rest) = rest.split_at(m);
        let (c3, rest) = rest.split_at(m);
        let (c4, c5) = rest.split_at(m);
        // Every slice `m` long, so the indexing needs no checks (a six-way
        // zip kept its iterator bookkeeping).
        for i in 0..m {
            let mut sum = 0.0;
            sum += d0 * c0[i];
            sum += d1 * c1[i];
            sum += d2 * c2[i];
            sum += d3 * c3[i];
            sum += d4 * c4[i];
            sum += d5 * c5[i];
            ad[i] = sum;
        }
        return;
    }
    column_products_any(ad, at, d);
}

/// `column_products` for any number of columns. Inlined too, so that the
/// dispatched `maximize_*` compile it for their instruction set (for
/// `k = 6` the call is known dead at compile time): the calibration's LPs
/// (`k` 8-10, hundreds of rows) spent half their instructions here when it
/// ran out of line, column by column.
#[inline(always)]
fn column_products_any(ad: &mut [f64], at: &[f64], d: &[f64]) {
    let m = ad.len();
    // Sixteen rows at a time over every column, their sums in registers
    // (a pass over `ad` per column loaded and stored each sum k times);
    // each row's sum still runs over j in order from 0.0.
    const B: usize = 16;
    let (blocks, _) = ad.as_chunks_mut::<B>();
    for (bi, block) in blocks.iter_mut().enumerate() {
        let mut acc = [0.0f64; B];
        for (col, &dj) in at.chunks_exact(m.max(1)).zip(d) {
            if let Some(rows) = col.get(bi * B..).and_then(|c| c.first_chunk::<B>()) {
                for (s, &a) in acc.iter_mut().zip(rows) {
                    *s += dj * a;
                }
            }
        }
        *block = acc;
    }
    let done = blocks.len() * B;
    let tail = &mut ad[done..];
    tail.fill(0.0);
    for (col, &dj) in at.chunks_exact(m.max(1)).zip(d) {
        for (v, &a) in tail.iter_mut().zip(&col[done..]) {
            *v += dj * a;
        }
    }
}

/// Remove from `v` its parts along the orthonormal rows of `basis` (each
/// `v.len()` long), twice (Gram-Schmidt is orthogonal to rounding then).
fn orthogonalise(v: &mut [f64], basis: &[f64]) {
    if v.is_empty() {
        return;
    }
    for _ in 0..2 {
        for row in basis.chunks_exact(v.len()) {
            let c: f64 = v.iter().zip(row).map(|(x, y)| x * y).sum();
            for (x, y) in v.iter_mut().zip(row) {
                *x -= c * y;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grouped_ratio_test_chooses_as_the_row_loop() {
        // Random rows with ties, zero and negative slacks, rows in the
        // basis, tiny and negative `a . d`, and NaNs: the grouped pass and
        // the row-by-row one must pick the same row with the same step.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for case in 0..4000 {
            let m = 1 + (next() % 61) as usize;
            let pick = |r: u64| -> f64 {
                match r % 9 {
                    0 => 0.0,
                    1 => -1.0,
                    2 => 1e-12,
                    3 => 0.5,
                    4 if case % 7 == 0 => f64::NAN,
                    _ => (r % 1000) as f64 / 250.0 - 1.0,
                }
            };
            let ad: Vec<f64> = (0..m).map(|_| pick(next())).collect();
            let slack: Vec<f64> = (0..m).map(|_| pick(next()).abs() * 2.0 - 0.1).collect();
            let in_basis: Vec<bool> = (0..m).map(|_| next() % 5 == 0).collect();
            for bland in [false, true] {
                let mut grouped = RatioTest::new(1e-11, bland);
                grouped.rows(&ad, &slack, &in_basis);
                let mut plain = RatioTest::new(1e-11, bland);
                for i in 0..m {
                    plain.visit(i, ad[i], slack[i], in_basis[i]);
                }
                assert_eq!(grouped.ie, plain.ie, "case {case}");
                assert_eq!(grouped.bt.to_bits(), plain.bt.to_bits(), "case {case}");
                assert_eq!(grouped.bad.to_bits(), plain.bad.to_bits(), "case {case}");
            }
        }
    }

    #[test]
    fn column_products_paths_agree_bit_for_bit() {
        // The six columns' unrolled loop and the general one must give the
        // same bits (the tables' bytes depend on it), and both the plain sums.
        let m = 37;
        let at: Vec<f64> = (0..6 * m)
            .map(|i| ((i * 7919) % 1009) as f64 / 97.0 - 5.0)
            .collect();
        let d = [0.3, -1.7, 2.9e-3, 11.0, -0.25, 1.0 / 3.0];
        let (mut fast, mut any) = (vec![0.0; m], vec![0.0; m]);
        column_products(&mut fast, &at, &d);
        column_products_any(&mut any, &at, &d);
        for i in 0..m {
            let plain = (0..6).fold(0.0, |s, j| s + d[j] * at[j * m + i]);
            assert_eq!(fast[i].to_bits(), any[i].to_bits(), "row {i}");
            assert_eq!(fast[i].to_bits(), plain.to_bits(), "row {i}");
        }
        // Other column counts go the general way.
        let mut three = vec![0.0; m];
        column_products(&mut three, &at[..3 * m], &d[..3]);
        for (i, v) in three.iter().enumerate() {
            let plain = (0..3).fold(0.0, |s, j| s + d[j] * at[j * m + i]);
            assert_eq!(v.to_bits(), plain.to_bits(), "row {i}");
        }
    }

    fn cube(k: usize) -> (Vec<f64>, Vec<f64>) {
        let mut a = vec![0.0; 2 * k * k];
        let mut b = vec![0.0; 2 * k];
        for j in 0..k {
            a[(2 * j) * k + j] = 1.0;
            a[(2 * j + 1) * k + j] = -1.0;
            b[2 * j] = 1.0 + j as f64;
            b[2 * j + 1] = 2.0;
        }
        (a, b)
    }

    #[test]
    fn box_support_values() {
        let (a, b) = cube(4);
        let mut s = Simplex::default();
        s.start(4, &a, &b, 1e3).unwrap();
        let v = s.maximize(&[1.0, 1.0, -1.0, 0.5]).unwrap();
        assert!((v - (1.0 + 2.0 + 2.0 + 0.5 * 4.0)).abs() < 1e-12, "{v}");
        let v = s.maximize(&[-1.0, 0.0, 0.0, 0.0]).unwrap();
        assert!((v - 2.0).abs() < 1e-12);
    }

    #[test]
    fn infeasible_and_degenerate() {
        // x <= -1 and -x <= -1: empty.
        let mut s = Simplex::default();
        assert_eq!(
            s.start(1, &[1.0, -1.0], &[-1.0, -1.0], 1e3),
            Err(LpError::Infeasible)
        );
        // Half the two rows' sum is 0 <= -1: every point violates one by 1.
        let v = s.certified_violation();
        assert!((v - 1.0).abs() < 1e-9, "{v}");
        // A pyramid apex where many rows meet (degenerate vertex).
        let m = 12;
        let mut a = Vec::new();
        let mut b = Vec::new();
        for i in 0..m {
            let th = 2.0 * std::f64::consts::PI * i as f64 / m as f64;
            a.extend([th.cos(), th.sin(), 1.0]);
            b.push(1.0);
        }
        a.extend([0.0, 0.0, -1.0]);
        b.push(0.0);
        let mut s = Simplex::default();
        s.start(3, &a, &b, 1e3).unwrap();
        assert!((s.maximize(&[0.0, 0.0, 1.0]).unwrap() - 1.0).abs() < 1e-12);
        let v = s.maximize(&[1.0, 0.0, 0.0]).unwrap();
        assert!((v - 1.0).abs() < 1e-12, "{v}");
    }

    #[test]
    fn saved_vertices_answer_and_restart() {
        let (a, b) = cube(3);
        let mut s = Simplex::default();
        s.start(3, &a, &b, 1e3).unwrap();
        let mut bank = Bank::default();
        let c1 = [1.0, 1.0, 1.0];
        let v1 = s.maximize(&c1).unwrap();
        let id = s.save(&mut bank);
        s.maximize(&[-1.0, -1.0, -1.0]).unwrap();
        // Still optimal for c1 and for a nearby objective, not for -c1.
        assert_eq!(s.optimal_at(&bank, id, &c1), Some(v1));
        assert!(s.optimal_at(&bank, id, &[1.0, 0.5, 2.0]).is_some());
        assert_eq!(s.optimal_at(&bank, id, &[-1.0, 1.0, 1.0]), None);
        // Restarting there solves c1 without a pivot.
        s.restore(&bank, id);
        let before = s.pivots;
        assert_eq!(s.maximize(&c1).unwrap(), v1);
        assert_eq!(s.pivots, before);
        assert_eq!(s.vertex(), &[1.0, 2.0, 3.0]);
    }

    #[test]
    fn crash_and_phase_one_reach_the_same_optima() {
        // A random-ish polytope around the origin (crash start) and the same
        // polytope moved so the origin is outside it (phase 1).
        let k = 4;
        let mut a = Vec::new();
        let mut b = Vec::new();
        let mut x = 0.3f64;
        for _ in 0..30 {
            let mut row = [0.0; 4];
            for v in row.iter_mut() {
                x = (x * 3.7 + 0.1).fract();
                *v = x - 0.5;
            }
            a.extend(row);
            b.push(1.0);
        }
        let (ca, cb) = cube(k);
        a.extend(&ca);
        b.extend(cb.iter().map(|v| v + 3.0));
        let shift = [5.0, -7.0, 2.0, 9.0];
        let b2: Vec<f64> = (0..b.len())
            .map(|i| b[i] + (0..k).map(|j| a[i * k + j] * shift[j]).sum::<f64>())
            .collect();
        assert!(b2.iter().any(|&v| v < 0.0), "origin outside the moved copy");
        let (mut s1, mut s2) = (Simplex::default(), Simplex::default());
        s1.start(k, &a, &b, 1e3).unwrap();
        s2.start(k, &a, &b2, 1e3).unwrap();
        for c in [
            [1.0, 0.0, 0.0, 0.0],
            [0.3, -1.0, 0.5, 2.0],
            [-1.0, -1.0, 1.0, 0.0],
        ] {
            let v1 = s1.maximize(&c).unwrap();
            let v2 = s2.maximize(&c).unwrap();
            let moved: f64 = c.iter().zip(&shift).map(|(x, y)| x * y).sum();
            assert!((v1 + moved - v2).abs() < 1e-9, "{v1} {v2}");
        }
    }

    #[test]
    fn phase_one_from_inside_and_from_the_box_agree() {
        // Random polytopes around a point far from the origin (so the origin
        // is outside): phase 1 from inside (`start`'s route there) and the
        // box corner's must both give a feasible vertex and the same optima;
        // and both call an emptied copy (one row moved past its opposite)
        // empty.
        let k = 6;
        let mut x = 0.71f64;
        let mut next = move || {
            x = (x * 3.7 + 0.13).fract();
            x - 0.5
        };
        for case in 0..40 {
            let (mut a, mut b) = cube(k);
            for _ in 0..(10 + case) {
                let row: Vec<f64> = (0..k).map(|_| next()).collect();
                a.extend(&row);
                b.push(0.5 + next().abs());
            }
            let shift: Vec<f64> = (0..k).map(|_| 20.0 * next()).collect();
            let bs: Vec<f64> = (0..b.len())
                .map(|i| b[i] + (0..k).map(|j| a[i * k + j] * shift[j]).sum::<f64>())
                .collect();
            assert!(bs.iter().any(|&v| v < 0.0), "case {case}: origin outside");
            // Called directly: `start` would hide a fall back to the box.
            let (mut inside, mut corner) = (Simplex::default(), Simplex::default());
            let mut p1 = Phase1::default();
            inside.phase1_from_inside(k, &a, &bs, &mut p1).unwrap();
            corner.phase1_box(k, &a, &bs, 1e3).unwrap();
            for s in [&inside, &corner] {
                assert!(s.slack.iter().all(|&v| v >= -1e-9), "case {case}");
            }
            for _ in 0..3 {
                let c: Vec<f64> = (0..k).map(|_| next()).collect();
                let (v1, v2) = (inside.maximize(&c).unwrap(), corner.maximize(&c).unwrap());
                assert!(
                    (v1 - v2).abs() <= 1e-9 * (1.0 + v1.abs()),
                    "case {case}: {v1} {v2}"
                );
            }
            // Row 0 is z_0 <= 1 (moved); row 1, -z_0 <= 1, now demands more.
            let mut empty = bs.clone();
            empty[1] = -empty[0] - 1e-3;
            let (mut inside, mut corner) = (Simplex::default(), Simplex::default());
            inside.radius = 1e3;
            assert_eq!(
                inside.phase1_from_inside(k, &a, &empty, &mut p1),
                Err(LpError::Infeasible)
            );
            corner.radius = 1e3;
            assert_eq!(
                corner.phase1_box(k, &a, &empty, 1e3),
                Err(LpError::Infeasible)
            );
            // Rows 0 and 1 sum to 0 <= -1e-3: each point violates one by
            // half that, and they are the certificate.
            for s in [&inside, &corner] {
                let v = s.certified_violation();
                assert!((v - 5e-4).abs() < 1e-9, "case {case}: {v}");
                let mut rows = s.certificate().to_vec();
                rows.sort_by_key(|r| r.0);
                assert_eq!(rows.len(), 2, "case {case}: {rows:?}");
                for (r, i) in rows.iter().zip([0, 1]) {
                    assert_eq!(r.0, i, "case {case}: {rows:?}");
                    assert!((r.1 - 0.5).abs() < 1e-9, "case {case}: {rows:?}");
                }
            }
        }
    }

    #[test]
    fn farkas_certificates_are_checked_not_trusted() {
        // z <= -1 and -z <= -1 in one column (z0), a free second column.
        let (r1, r2) = ([1.0, 0.0], [-1.0, 0.0]);
        let mut r = [0.0; 2];
        let rows = |w1: f64, w2: f64| [(&r1[..], -1.0, w1), (&r2[..], -1.0, w2)].into_iter();
        // Equal weights (any scale): the sum is 0 <= -1; violation 1, less
        // the rounding bound (~1e3 eps here).
        let v = certified_violation(rows(3.0, 3.0), 1e3, &mut r);
        assert!((v - 1.0).abs() < 1e-11, "{v}");
        // Weights 3/4 and 1/4 leave r = (1/2, 0), g = -1: the bound
        // 1 - radius / 2 holds for small radii only.
        assert!(certified_violation(rows(3.0, 1.0), 1.0, &mut r) > 0.0);
        assert!(certified_violation(rows(3.0, 1.0), 10.0, &mut r) < 0.0);
        // No positive weight, or a non-finite one: no certificate.
        assert_eq!(
            certified_violation(rows(0.0, -1.0), 1.0, &mut r),
            f64::NEG_INFINITY
        );
        assert_eq!(
            certified_violation(rows(f64::NAN, 1.0), 1.0, &mut r),
            f64::NEG_INFINITY
        );
        assert_eq!(
            certified_violation(rows(f64::INFINITY, 1.0), 1.0, &mut r),
            f64::NEG_INFINITY
        );
        // A feasible pair (z <= 1, -z <= 1) has no certificate whatever the
        // weights.
        let feasible = [(&r1[..], 1.0, 1.0), (&r2[..], 1.0, 1.0)];
        assert!(certified_violation(feasible.into_iter(), 1.0, &mut r) < 0.0);
    }

    #[test]
    fn dispatched_and_portable_paths_agree_bit_for_bit() {
        // `maximize_6` and its kin run AVX2 code where the CPU has it; the
        // same bodies called here are compiled for the baseline (SSE2). A
        // random-ish polytope (crash start, a few pivots per objective) in
        // 6-D (the solver's) and 9-D (the general path, the calibration's):
        // every optimum, vertex, basis and pivot count must match bit for
        // bit, as must the multipliers at every saved vertex.
        for (k, rows) in [(6, 40), (9, 150)] {
            let (mut a, mut b) = cube(k);
            let mut x = 0.17f64;
            let mut next = || {
                x = (x * 3.7 + 0.1).fract();
                x - 0.5
            };
            for _ in 0..rows {
                a.extend((0..k).map(|_| next()));
                b.push(1.0 + next());
            }
            let objectives: Vec<Vec<f64>> =
                (0..60).map(|_| (0..k).map(|_| next()).collect()).collect();
            let (mut fast, mut plain) = (Simplex::default(), Simplex::default());
            fast.start(k, &a, &b, 1e3).unwrap();
            plain.reset(k, b.len());
            plain.a.copy_from_slice(&a);
            plain.b.copy_from_slice(&b);
            plain.transpose_rows();
            if k == 6 {
                plain.crash_moves_k::<6>(None).unwrap();
            } else {
                plain.crash_moves_k::<0>(None).unwrap();
            }
            assert_eq!(fast.basis(), plain.basis());
            let (mut fast_bank, mut plain_bank) = (Bank::default(), Bank::default());
            for c in &objectives {
                let vf = fast.maximize(c).unwrap();
                let vp = if k == 6 {
                    plain.maximize_k::<6>(c)
                } else {
                    plain.maximize_k::<0>(c)
                }
                .unwrap();
                assert_eq!(vf.to_bits(), vp.to_bits(), "k {k}");
                assert_eq!(fast.basis(), plain.basis());
                assert_eq!(fast.pivots, plain.pivots);
                for (zf, zp) in fast.vertex().iter().zip(plain.vertex()) {
                    assert_eq!(zf.to_bits(), zp.to_bits());
                }
                fast.save(&mut fast_bank);
                plain.save(&mut plain_bank);
            }
            assert!(
                fast.pivots > objectives.len(),
                "k {k}: the LPs pivot: {}",
                fast.pivots
            );
            if k == 6 {
                for (id, c) in objectives.iter().enumerate() {
                    let (nf, lf) = fast.negative_multipliers(&fast_bank, id, c);
                    let (np, lp) = plain.negative_multipliers_k::<6>(&plain_bank, id, c);
                    assert_eq!((nf, lf.to_bits()), (np, lp.to_bits()));
                }
            }
        }
    }
}

//! Warm start from the previous solve: when the configuration moved a
//! little, the FFP usually keeps its combinatorial structure (which lift
//! vertex each FFP vertex is, which vertices lie on which facet), and the
//! new polytope follows from the old bases without a projection.
//!
//! After a cold solve the structure is kept: per FFP vertex the LP basis it
//! was found at (its six tight rows, named by key so that pruning, which
//! shifts row indices, does not confuse them), per facet the triangle whose
//! plane the cold solve took and the basis that confirmed the plane, and the
//! vertex-facet incidence. A warm solve refactors each basis on the new rows
//! and accepts the result only with the certificate the cold solve has:
//!
//! - every vertex basis is primal feasible (within the LP's tolerance), so
//!   each vertex is a point of the new FFP;
//! - every facet's plane is a supporting plane of the FFP: its certifying
//!   basis is primal feasible and dual feasible for the plane's normal (all
//!   multipliers non-negative, the LP's optimality test), and its support
//!   value is within the grouping tolerance of the plane;
//! - every facet's vertices lie on its plane within the grouping tolerance,
//!   and every other vertex lies clearly below it (4 times that), so the
//!   cold solve would group the same triangles into the same facets (the
//!   report's merge of near-coplanar facets then runs as after a cold
//!   solve, unless the same pass showed it has nothing to merge:
//!   `Warm::merge_free`).
//!
//! The vertices then lie in the FFP and the facets contain it, so the
//! polytope is between the two; the vertex-facet incidence is the one the
//! previous solve's checks passed (each facet closed by its edges, each
//! vertex on three facets), now confirmed by the distances, so no vertex
//! or facet is missing and the polytope is the FFP. When any test fails the
//! caller makes the cold solve. Facets come out in the previous solve's
//! order (a cold solve may order them otherwise).
//!
//! Why not a crate: the bases are the LP's own, 6 x 6, refactored dozens of
//! times a cycle; a small LU on the stack is what it takes.

use crate::polytope::assemble::Csr;
use crate::polytope::hull3::{Mesh, NONE};
use crate::polytope::lp::{Bank, MULTIPLIER_ZERO, Simplex};
use crate::polytope::{Incidence, Polytope, linalg};
use crate::tolerance::Tolerances;

/// Number of LP variables the warm start serves (three stance feet).
const K: usize = 6;

/// Non-incident vertices must lie this many grouping tolerances below a
/// facet: closer, the cold solve might group the triangles otherwise (it
/// groups within one, on the same plane up to rounding). Wider refuses
/// most steps of a symmetric stance, whose split degree-4 vertices leave
/// edges of 1e-5 N (16: 28 of 200 sway steps of ANYmal B's nominal stance
/// warm, 4: 144).
const MARGIN: f64 = 4.0;

/// An LU factorisation with partial pivoting of a 6 x 6 basis: `P B = L U`,
/// row `r` of `P B` being row `perm[r]` of `B`, both factors in one
/// fixed-size matrix (`U` on and above the diagonal, `L` below it, its unit
/// diagonal implied).
#[derive(Debug, Clone, Copy)]
struct Lu {
    m: [[f64; K]; K],
    perm: [usize; K],
    /// Whether `perm` is a permutation from a factorisation (the next one
    /// of the same basis tries its order first: [`Lu::refactor`]).
    ordered: bool,
}

/// Pivots below this (rows are unit vectors) make the basis singular.
const SINGULAR: f64 = 1e-12;

impl Lu {
    const ZERO: Lu = Lu {
        m: [[0.0; K]; K],
        perm: [0; K],
        ordered: false,
    };

    /// [`Lu::factor`] of a basis that moved a little since this `Lu`
    /// factored it: its rows are taken in the last factorisation's pivot
    /// order, and each step only checks that its pivot is still the
    /// largest in its column (partial pivoting's choice, so the same
    /// arithmetic as a fresh factorisation) instead of searching for it and
    /// swapping rows. When a check fails, the fresh factorisation.
    fn refactor(&mut self, rows: &[f64], idx: &[usize; K]) -> bool {
        if self.ordered {
            let (all, _) = rows.as_chunks::<K>();
            let mut loaded = true;
            for r in 0..K {
                match idx.get(self.perm[r]).and_then(|&i| all.get(i)) {
                    Some(row) => self.m[r] = *row,
                    None => loaded = false,
                }
            }
            if loaded
                && self.keep::<0>()
                && self.keep::<1>()
                && self.keep::<2>()
                && self.keep::<3>()
                && self.keep::<4>()
                && self.keep::<5>()
            {
                return true;
            }
        }
        self.factor(rows, idx)
    }

    /// Column `C`'s elimination step with the pivot where it is: `false`
    /// when another row's entry is larger (or the pivot singular).
    #[inline(always)]
    fn keep<const C: usize>(&mut self) -> bool {
        let m = &mut self.m;
        let piv = m[C][C].abs();
        let mut other = 0.0f64;
        for row in m.iter().skip(C + 1) {
            let v = row[C].abs();
            other = if v > other { v } else { other };
        }
        if !(piv >= other && piv >= SINGULAR) {
            return false;
        }
        self.below::<C>();
        true
    }

    /// Factor the rows `idx` of `rows` (row-major, `K` each) into `self`;
    /// `false` when they are singular.
    fn factor(&mut self, rows: &[f64], idx: &[usize; K]) -> bool {
        let (all, _) = rows.as_chunks::<K>();
        self.ordered = false;
        for (r, &i) in idx.iter().enumerate() {
            let Some(row) = all.get(i) else {
                return false;
            };
            self.m[r] = *row;
            self.perm[r] = r;
        }
        // One elimination step per column, each with its bounds known at
        // compile time, so that every loop unrolls (the generic loop spent
        // most of its instructions on bookkeeping).
        self.ordered = self.eliminate::<0>()
            && self.eliminate::<1>()
            && self.eliminate::<2>()
            && self.eliminate::<3>()
            && self.eliminate::<4>()
            && self.eliminate::<5>();
        self.ordered
    }

    /// Column `C`'s elimination step: pivot (partial pivoting), then the
    /// rows below it; `false` for a singular pivot.
    #[inline(always)]
    fn eliminate<const C: usize>(&mut self) -> bool {
        let m = &mut self.m;
        let mut p = C;
        let mut best = m[C][C].abs();
        for r in C + 1..K {
            let v = m[r][C].abs();
            if v > best {
                best = v;
                p = r;
            }
        }
        if best < SINGULAR {
            return false;
        }
        if p != C {
            m.swap(p, C);
            self.perm.swap(p, C);
        }
        self.below::<C>();
        true
    }

    /// Column `C`'s elimination below its pivot row (both steps' shared
    /// arithmetic, so a kept order gives a fresh factorisation's bits).
    #[inline(always)]
    fn below<const C: usize>(&mut self) {
        let m = &mut self.m;
        let pivot = m[C];
        let inv = 1.0 / pivot[C];
        for row in m.iter_mut().skip(C + 1) {
            let f = row[C] * inv;
            for j in C + 1..K {
                row[j] -= f * pivot[j];
            }
            row[C] = f;
        }
    }

    /// `z` with `B z = b` (`b` in the order of the factored rows).
    fn solve(&self, b: &[f64; K]) -> [f64; K] {
        let m = &self.m;
        let mut w: [f64; K] = std::array::from_fn(|r| b[self.perm[r]]);
        for r in 1..K {
            for j in 0..r {
                w[r] -= m[r][j] * w[j];
            }
        }
        for r in (0..K).rev() {
            for j in r + 1..K {
                w[r] -= m[r][j] * w[j];
            }
            w[r] /= m[r][r];
        }
        w
    }

    /// `y` with `B^T y = c`: the multipliers of the factored rows.
    // Inlined into the facet loop (one call per facet), whose values then
    // stay in registers across it.
    #[inline(always)]
    fn solve_transposed(&self, c: &[f64; K]) -> [f64; K] {
        let m = &self.m;
        // U^T s = c (U^T lower triangular), column by column of U.
        let mut s = *c;
        for r in 0..K {
            s[r] /= m[r][r];
            for j in r + 1..K {
                s[j] -= m[r][j] * s[r];
            }
        }
        // L^T t = s (unit upper triangular).
        for r in (1..K).rev() {
            for j in 0..r {
                s[j] -= m[r][j] * s[r];
            }
        }
        let mut y = [0.0; K];
        for (r, &p) in self.perm.iter().enumerate() {
            y[p] = s[r];
        }
        y
    }
}

/// Why a warm start did not confirm the kept structure (the cold solve
/// then runs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Miss {
    /// No structure kept (first solve, other legs, an earlier refusal).
    NoStructure,
    /// A basis names a row the new problem does not have (pruned).
    RowGone,
    /// A basis is singular on the new rows.
    Singular,
    /// A vertex basis is infeasible on the new rows: the FFP lost that
    /// vertex.
    Infeasible,
    /// A facet's plane triangle has shrunk to a sliver.
    Sliver,
    /// A facet's vertices are no longer on one plane: it broke.
    OffPlane,
    /// A facet's certificate is no longer optimal along its normal.
    NotOptimal,
    /// Another vertex came within the grouping margin of a facet.
    NearPlane,
}

/// Rows per key group in the key table: a leg's 6 torque rows and up to
/// 64 pyramid faces, or the manipulating leg's 6 rows and up to 16 extra.
const GROUP: usize = 80;
/// Key groups: the manipulating leg and three stance slots.
const GROUPS: usize = 4;
/// "No such row" in the key table.
const NO_ROW: u16 = u16::MAX;

/// The key table's entry for a row key, if the key fits it.
fn slot_of(key: u32) -> Option<usize> {
    let (group, local) = ((key >> 16) as usize, (key & 0xffff) as usize);
    (group < GROUPS && local < GROUP).then_some(group * GROUP + local)
}

/// A basis as its rows' key-table slots, sorted (slots, unlike row
/// indices, do not shift when pruning drops other rows; looked up without
/// decoding the keys each solve).
type Basis = [u16; K];

/// The rows a basis names this solve.
fn basis_rows(table: &[u16], basis: &Basis) -> Result<[usize; K], Miss> {
    let mut idx = [0usize; K];
    for (i, &slot) in idx.iter_mut().zip(basis) {
        let row = *table.get(usize::from(slot)).ok_or(Miss::RowGone)?;
        if row == NO_ROW {
            return Err(Miss::RowGone);
        }
        *i = usize::from(row);
    }
    Ok(idx)
}

/// The basis of the rows `idx` (named by `keys`).
fn basis_of(idx: &[usize; K], keys: &[u32]) -> Result<Basis, Miss> {
    let mut b = [0u16; K];
    for (s, &i) in b.iter_mut().zip(idx) {
        let slot = keys
            .get(i)
            .copied()
            .and_then(slot_of)
            .ok_or(Miss::RowGone)?;
        *s = u16::try_from(slot).map_err(|_| Miss::RowGone)?;
    }
    b.sort_unstable();
    Ok(b)
}

/// Whether no two of `lists` hold the same items, told by an
/// order-independent fingerprint of each (sorted into `prints`): equal
/// fingerprints, even of different lists, say "maybe not", never the
/// reverse.
fn distinct_lists<'a>(lists: impl Iterator<Item = &'a [usize]>, prints: &mut Vec<u64>) -> bool {
    prints.clear();
    prints.extend(lists.map(|l| {
        // The splitmix64 finaliser per item (a linear mix would map lists
        // of equal sums to one fingerprint), summed.
        l.iter().fold(0u64, |h, &x| {
            let mut m = (x as u64).wrapping_add(0x9e37_79b9_7f4a_7c15);
            m = (m ^ (m >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            m = (m ^ (m >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            h.wrapping_add(m ^ (m >> 31))
        })
    }));
    prints.sort_unstable();
    prints.windows(2).all(|w| w[0] != w[1])
}

/// Most pivots a repair makes before giving up (the cold solve then runs):
/// a small step needs one or two.
const PIVOTS: usize = 24;

/// The LP's rows `a z <= b` (unit rows, `K` each) as the repairs read them.
struct Rows<'a> {
    a: &'a [f64],
    b: &'a [f64],
    /// Slack below `-feasible` is a violation (the LP's start test).
    feasible: f64,
}

impl Rows<'_> {
    fn row(&self, i: usize) -> &[f64] {
        &self.a[i * K..(i + 1) * K]
    }

    fn dot(&self, i: usize, z: &[f64; K]) -> f64 {
        self.row(i).iter().zip(z).map(|(a, x)| a * x).sum()
    }

    /// The basis `idx`'s factorisation (into `lu`) and vertex.
    fn point(&self, idx: &[usize; K], lu: &mut Lu) -> Option<[f64; K]> {
        lu.factor(self.a, idx)
            .then(|| lu.solve(&idx.map(|i| self.b[i])))
    }

    /// The most violated row at `z`, if any.
    fn violated(&self, z: &[f64; K]) -> Option<usize> {
        // Fixed-size rows: the six-term products unroll (this scan, once
        // per basis, was the largest part of a warm solve).
        let (rows, _) = self.a.as_chunks::<K>();
        let slack = |(r, &bi): (&[f64; K], &f64)| {
            bi - (r[0] * z[0] + r[1] * z[1] + r[2] * z[2] + r[3] * z[3] + r[4] * z[4] + r[5] * z[5])
        };
        let least = rows
            .iter()
            .zip(self.b)
            .map(slack)
            .fold(f64::INFINITY, f64::min);
        if least >= -self.feasible {
            return None;
        }
        rows.iter().zip(self.b).map(slack).position(|v| v == least)
    }

    /// Dual simplex from `idx`, dual feasible for `c`, to a primal feasible
    /// basis (then optimal for `c`); `idx` becomes it.
    fn dual_repair(
        &self,
        idx: &mut [usize; K],
        c: &[f64; K],
        lu: &mut Lu,
    ) -> Result<[f64; K], Miss> {
        let cscale = c.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
        for _ in 0..PIVOTS {
            let z = self.point(idx, lu).ok_or(Miss::Singular)?;
            let Some(r) = self.violated(&z) else {
                return Ok(z);
            };
            let y = lu.solve_transposed(c);
            if y.iter().any(|&v| v < -MULTIPLIER_ZERO * cscale) {
                return Err(Miss::Infeasible);
            }
            // Row r enters with multiplier t; row j leaves where y - t w
            // first reaches zero (w: r's row in the basis rows).
            let mut w = [0.0; K];
            w.copy_from_slice(self.row(r));
            let w = lu.solve_transposed(&w);
            let mut leave = None;
            let mut best = f64::INFINITY;
            for j in 0..K {
                if w[j] > 1e-9 {
                    let t = y[j].max(0.0) / w[j];
                    if t < best {
                        best = t;
                        leave = Some(j);
                    }
                }
            }
            let j = leave.ok_or(Miss::Infeasible)?;
            idx[j] = r;
        }
        Err(Miss::Infeasible)
    }

    /// Primal simplex from `idx`, primal feasible, to a basis optimal for
    /// `c`; `idx` becomes it.
    fn primal_optimum(
        &self,
        idx: &mut [usize; K],
        c: &[f64; K],
        lu: &mut Lu,
    ) -> Result<[f64; K], Miss> {
        let cscale = c.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
        for _ in 0..PIVOTS {
            let z = self.point(idx, lu).ok_or(Miss::Singular)?;
            let y = lu.solve_transposed(c);
            let (j, yj) = y
                .iter()
                .copied()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |m, (j, v)| if v < m.1 { (j, v) } else { m },
                );
            if yj >= -MULTIPLIER_ZERO * cscale {
                return Ok(z);
            }
            // Row j leaves: move along d (B d = -e_j), up the objective.
            let mut e = [0.0; K];
            e[j] = -1.0;
            let d = lu.solve(&e);
            let mut enter = None;
            let mut best = f64::INFINITY;
            for i in 0..self.b.len() {
                if idx.contains(&i) {
                    continue;
                }
                let ad = self.dot(i, &d);
                if ad > 1e-11 {
                    let t = (self.b[i] - self.dot(i, &z)).max(0.0) / ad;
                    if t < best {
                        best = t;
                        enter = Some(i);
                    }
                }
            }
            idx[j] = enter.ok_or(Miss::NotOptimal)?;
        }
        Err(Miss::NotOptimal)
    }
}

/// What a cold solve leaves for [`Warm::store`].
#[derive(Clone, Copy)]
pub(crate) struct Cold<'a> {
    /// The hull, after its polytope was built.
    pub mesh: &'a Mesh,
    /// Per mesh point: the bank index of its optimum.
    pub ids: &'a [usize],
    /// Per mesh face: the bank index that confirmed its plane ([`NONE`]:
    /// none).
    pub face_cert: &'a [usize],
    /// The saved optima, and the LP they belong to.
    pub bank: &'a Bank,
    pub lp: &'a Simplex,
    /// `f = fmap z` (3 x 6, row-major).
    pub fmap: &'a [f64],
    /// Per bank index: the direction it maximises.
    pub dirs: &'a [[f64; 3]],
    /// The LP rows' keys.
    pub keys: &'a [u32],
}

/// The structure of the last cold solve, and the warm solve's work space.
#[derive(Debug, Clone, Default)]
pub(crate) struct Warm {
    /// Whether the structure below describes the last solve's FFP.
    valid: bool,
    /// Per basis its rows' key-table slots ([`slot_of`] of their keys,
    /// sorted): the vertices' (in output order), then the facet
    /// certificates that are no vertex's.
    bases: Vec<Basis>,
    /// Number of vertices.
    nv: usize,
    /// Per vertex: the direction whose LP found it (its basis is optimal
    /// there), for the dual repair.
    dirs: Vec<[f64; 3]>,
    /// Per vertex: its bank index in the cold solve (while storing).
    vid: Vec<usize>,
    /// Per facet: the output vertices of the triangle whose plane it takes,
    /// in the mesh's order (so the normal is the cold solve's).
    tri: Vec<[usize; 3]>,
    /// Per facet: the basis confirming its plane.
    cert: Vec<usize>,
    /// The vertices of each facet (the incidence's transpose) and the
    /// transpose's fill pointers.
    fverts: Csr,
    fill: Vec<usize>,
    incidence: Incidence,
    /// Whether no two facets have the same vertices and no two vertices
    /// the same facets (by fingerprint; see [`Warm::merge_free`]).
    distinct: bool,
    /// Whether the last warm solve showed that nothing in its polytope
    /// merges ([`Warm::merge_free`]).
    merge_free: bool,
    /// Work: the lists' fingerprints, sorted.
    prints: Vec<u64>,
    /// Work: the row of each key this solve (by [`slot_of`]).
    slot: Vec<u16>,
    /// Work: per basis its factorisation and point `z`, the points by
    /// coordinate column and each one's least slack.
    lu: Vec<Lu>,
    zt: [Vec<f64>; K],
    least: Vec<f64>,
    z: Vec<[f64; K]>,
    pts: Vec<[f64; 3]>,
    /// The points' coordinates by column.
    px: Vec<f64>,
    py: Vec<f64>,
    pz: Vec<f64>,
}

impl Warm {
    /// Room for `vertices` vertices and `facets` facets (each basis and
    /// list once, the incidence at three facets per vertex and more).
    pub(crate) fn reserve(&mut self, vertices: usize, facets: usize) {
        let bases = vertices + facets;
        self.bases.reserve(bases);
        self.dirs.reserve(vertices);
        self.vid.reserve(vertices);
        self.lu.reserve(bases);
        self.slot.reserve(GROUPS * GROUP);
        self.least.reserve(bases);
        for col in &mut self.zt {
            col.reserve(bases);
        }
        self.z.reserve(bases);
        self.pts.reserve(vertices);
        for col in [&mut self.px, &mut self.py, &mut self.pz] {
            col.reserve(vertices);
        }
        self.tri.reserve(facets);
        self.cert.reserve(facets);
        self.fverts.reserve(facets, 8 * vertices);
        self.fill.reserve(facets + 1);
        self.incidence.reserve(vertices, 8 * vertices);
        self.prints.reserve(vertices.max(facets));
    }

    /// Whether the last warm solve's polytope has nothing the report's
    /// merge of near-coplanar facets and near-coincident vertices
    /// ([`crate::polytope::clean::merged`]) would merge, so that the
    /// merge's own search can be skipped. Shown by the facet pass: when no
    /// vertex off a facet lies within `reach` (below) of its plane,
    ///
    /// - no facet `r` merges with a facet `f`: the vertices of `r` lie
    ///   within `conf` of its plane, whose normal is within `facet_normal`
    ///   of `f`'s per component and offset within `facet_offset * s` (`s`
    ///   the polytope's scale, at least each coordinate's magnitude), so
    ///   within `conf + (3 facet_normal + facet_offset) s` of `f`'s plane;
    ///   they would all be `f`'s own, and `f`'s all `r`'s, and the two
    ///   facets the same vertices, which the store excluded;
    /// - no vertex `v` merges with a vertex `u` (each coordinate within
    ///   `facet_offset * s`): some facet holds `u` and not `v` (their facet
    ///   lists differ), and `v` is within `conf + 3 facet_offset s` of its
    ///   plane.
    ///
    /// `reach` is twice the larger bound (rounding). `false` after a solve
    /// that was not warm.
    pub(crate) fn merge_free(&self) -> bool {
        self.merge_free
    }

    /// Forget the structure (the next solve is cold).
    pub(crate) fn invalidate(&mut self) {
        self.valid = false;
        self.merge_free = false;
    }

    /// Keep the structure of the cold solve that just wrote `out`. Without
    /// a certificate for some facet (or a facet whose plane triangle has a
    /// corner that is no vertex) nothing is kept and the next solve is cold.
    #[inline(never)]
    pub(crate) fn store(&mut self, out: &Polytope, cold: &Cold<'_>) {
        let Cold {
            mesh,
            ids,
            face_cert,
            bank,
            lp,
            fmap,
            dirs,
            keys,
        } = *cold;
        if fmap.len() != 3 * K || lp.dim() != K {
            self.valid = false;
            return;
        }
        self.valid = false;
        let (nv, nf) = (out.n_vertices(), out.n_facets());
        let key_basis = |id: usize| -> Option<Basis> {
            let idx: [usize; K] = bank.basis(id, K).try_into().ok()?;
            basis_of(&idx, keys).ok()
        };
        self.bases.clear();
        // The new bases have no pivot order yet (marked, not cleared: the
        // factorisations' room stays, and is not filled again).
        for lu in &mut self.lu {
            lu.ordered = false;
        }
        self.dirs.clear();
        self.vid.clear();
        for x in 0..mesh.p.len() {
            let j = mesh.vertex_of_point(x);
            if j == NONE {
                continue;
            }
            let Some(b) = ids.get(x).and_then(|&id| key_basis(id)) else {
                return;
            };
            let Some(&dir) = ids.get(x).and_then(|&id| dirs.get(id)) else {
                return;
            };
            if j != self.bases.len() {
                return;
            }
            self.bases.push(b);
            self.dirs.push(dir);
            self.vid.push(ids[x]);
        }
        if self.bases.len() != nv {
            return;
        }
        self.nv = nv;
        // Facet -> vertices, in vertex order.
        self.fverts
            .transpose_into(&out.incidence, nf, &mut self.fill);
        self.tri.clear();
        self.tri.resize(nf, [0; 3]);
        self.cert.clear();
        for g in 0..nf {
            let face = mesh.facet_face(g);
            let Some(corners) = mesh.faces.get(face).map(|f| f.v) else {
                return;
            };
            let t = corners.map(|x| mesh.vertex_of_point(x));
            if t.contains(&NONE) {
                return;
            }
            self.tri[g] = t;
            // The largest face's certificate, else any member's.
            let id = std::iter::once(face)
                .chain(mesh.facet_faces(g).iter().copied())
                .map(|f| face_cert.get(f).copied().unwrap_or(NONE))
                .find(|&id| id != NONE);
            let Some(b) = id.and_then(key_basis) else {
                return;
            };
            let own = self.fverts.row(g);
            // A vertex's basis optimal along the facet's normal certifies
            // it without a basis of its own (one factorisation fewer per
            // warm solve); else the one that confirmed it.
            let n = out.h.normal(g);
            let u = [n[0], n[1], n[2]];
            let c: [f64; K] = std::array::from_fn(|j| (0..3).map(|r| u[r] * fmap[r * K + j]).sum());
            let optimal = own
                .iter()
                .copied()
                .find(|&v| lp.negative_multipliers(bank, self.vid[v], &c).0 == 0);
            let at = match optimal.or_else(|| own.iter().copied().find(|&v| self.bases[v] == b)) {
                Some(v) => v,
                None => {
                    self.bases.push(b);
                    self.bases.len() - 1
                }
            };
            self.cert.push(at);
        }
        self.incidence.copy_from(&out.incidence);
        self.distinct = distinct_lists(self.fverts.rows(), &mut self.prints)
            && distinct_lists(self.incidence.iter(), &mut self.prints);
        self.valid = true;
    }

    /// The FFP of the rows `normals z <= offsets` (unit rows, named by
    /// `keys`, increasing) under `f = fmap z`, from the kept structure,
    /// into `out`; why not (with `out` unspecified) when the structure
    /// cannot be confirmed and the cold solve must run.
    #[inline(never)]
    pub(crate) fn solve(
        &mut self,
        normals: &[f64],
        offsets: &[f64],
        keys: &[u32],
        fmap: &[f64; 18],
        tol: &Tolerances,
        out: &mut Polytope,
    ) -> Result<(), Miss> {
        self.merge_free = false;
        if !self.valid || normals.len() != K * offsets.len() || keys.len() != offsets.len() {
            return Err(Miss::NoStructure);
        }
        let scale = offsets.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        let rows = Rows {
            a: normals,
            b: offsets,
            feasible: tol.lp_slack() * scale,
        };
        let in_z = |u: &[f64; 3]| -> [f64; K] {
            std::array::from_fn(|j| (0..3).map(|r| u[r] * fmap[r * K + j]).sum())
        };
        // Key -> row, by table (a binary search per basis row was a
        // tenth of a warm solve).
        self.slot.clear();
        self.slot.resize(GROUPS * GROUP, NO_ROW);
        for (i, &key) in keys.iter().enumerate() {
            match slot_of(key) {
                Some(at) => self.slot[at] = i as u16,
                None => return Err(Miss::RowGone),
            }
        }
        let nb = self.bases.len();
        self.lu.resize(nb, Lu::ZERO);
        self.z.resize(nb, [0.0; K]);
        for ((b, lu), z) in self
            .bases
            .iter()
            .zip(self.lu.iter_mut())
            .zip(self.z.iter_mut())
        {
            let idx = basis_rows(&self.slot, b)?;
            // In the last solve's pivot order when it still holds (the
            // repairs' `Rows::point` factors afresh: their basis has just
            // changed a row, and trying the old order there cost 1% more).
            if !lu.refactor(rows.a, &idx) {
                return Err(Miss::Singular);
            }
            *z = lu.solve(&idx.map(|i| rows.b[i]));
        }
        // Primal feasibility of every basis at once: per row, its slack at
        // all the points, which runs along the points' coordinate columns
        // and vectorises (a scan per basis was the largest part of a warm
        // solve).
        for (j, col) in self.zt.iter_mut().enumerate() {
            col.clear();
            col.extend(self.z.iter().map(|z| z[j]));
        }
        self.least.clear();
        self.least.resize(nb, f64::INFINITY);
        let [z0, z1, z2, z3, z4, z5] = &self.zt;
        least_slacks(
            normals,
            offsets,
            [
                &z0[..nb],
                &z1[..nb],
                &z2[..nb],
                &z3[..nb],
                &z4[..nb],
                &z5[..nb],
            ],
            &mut self.least[..nb],
        );
        for (n, (b, lu)) in self.bases.iter_mut().zip(self.lu.iter_mut()).enumerate() {
            if self.least[n] >= -rows.feasible {
                continue;
            }
            let mut idx = basis_rows(&self.slot, b)?;
            self.z[n] = if n < self.nv {
                // A degenerate vertex of the lift (more tight rows than
                // variables: a foot at zero force) splits when the rows
                // move, and its old basis may now be infeasible; dual
                // simplex pivots along the direction that found the
                // vertex lead to the basis now optimal there.
                let c = in_z(&self.dirs[n]);
                let z = rows.dual_repair(&mut idx, &c, lu)?;
                *b = basis_of(&idx, keys)?;
                z
            } else {
                return Err(Miss::Infeasible);
            };
        }
        let to_f = |z: &[f64; K]| -> [f64; 3] {
            std::array::from_fn(|r| (0..K).map(|j| fmap[r * K + j] * z[j]).sum())
        };
        self.pts.clear();
        self.pts.extend(self.z[..self.nv].iter().map(to_f));
        for (c, col) in [&mut self.px, &mut self.py, &mut self.pz]
            .into_iter()
            .enumerate()
        {
            col.clear();
            col.extend(self.pts.iter().map(|p| p[c]));
        }
        // The cold solve's grouping tolerance, from the points' extent.
        let pscale = self
            .pts
            .iter()
            .flatten()
            .fold(1.0f64, |m, x| m.max(x.abs()));
        let fscale = pscale.max(scale.min(1e6));
        let conf = tol.lp_slack() * fscale * 10.0;
        let margin = MARGIN * conf;
        // How near a plane a vertex may come for the merge (see
        // `merge_free`); the count below runs with the wider of the two
        // floors, and again with the margin only when that finds more.
        let reach = 2.0
            * (conf
                + (3.0 * tol.facet_normal + tol.facet_offset).max(3.0 * tol.facet_offset) * pscale);
        let wide = reach.max(margin);
        let mut merge_free = self.distinct;
        out.dim = 3;
        out.aff_dim = 3;
        out.exact = false;
        out.h.reset(3);
        let nf = self.tri.len();
        for g in 0..nf {
            let [a, b, c] = self.tri[g].map(|v| self.pts[v]);
            let n = linalg::cross3(linalg::sub3(b, a), linalg::sub3(c, a));
            let len = linalg::dot3(n, n).sqrt();
            // A facet that has shrunk to a sliver is the cold solve's call.
            if len.partial_cmp(&(1e-9 * fscale * fscale)) != Some(std::cmp::Ordering::Greater) {
                return Err(Miss::Sliver);
            }
            let un = n.map(|x| x / len);
            let own = self.fverts.row(g);
            // The plane's offset and its lowest own vertex in one pass
            // (rounding is monotone: `off - low` is the largest of the
            // vertices' `off - d`).
            let (mut off, mut low) = (f64::NEG_INFINITY, f64::INFINITY);
            for &v in own {
                let d = linalg::dot3(un, self.pts[v]);
                off = off.max(d);
                low = low.min(d);
            }
            if off - low > conf {
                return Err(Miss::OffPlane);
            }
            // The plane supports the FFP: its certificate is optimal along
            // the normal (in z: c = fmap^T un) and reaches the plane.
            let cz = in_z(&un);
            let cert = self.cert[g];
            let y = self.lu[cert].solve_transposed(&cz);
            let cscale = cz.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
            let zc = if y.iter().all(|&v| v >= -MULTIPLIER_ZERO * cscale) {
                self.z[cert]
            } else {
                // Primal simplex pivots from the old certificate to the
                // basis optimal along the new normal; kept as this facet's
                // own certificate (a vertex's basis stays the vertex's).
                let b = &self.bases[cert];
                let mut idx = basis_rows(&self.slot, b)?;
                let mut lu = Lu::ZERO;
                let z = rows.primal_optimum(&mut idx, &cz, &mut lu)?;
                let own_slot = if cert >= self.nv {
                    cert
                } else {
                    self.bases.push([0; K]);
                    self.lu.push(lu);
                    self.z.push(z);
                    self.cert[g] = self.bases.len() - 1;
                    self.bases.len() - 1
                };
                self.bases[own_slot] = basis_of(&idx, keys)?;
                self.lu[own_slot] = lu;
                self.z[own_slot] = z;
                z
            };
            let value: f64 = cz.iter().zip(&zc).map(|(a, b)| a * b).sum();
            if value > off + conf {
                return Err(Miss::NotOptimal);
            }
            // Every other vertex clearly below: the facet's own are the
            // only ones within the margin (a count over coordinate
            // columns, which vectorises).
            let near = |floor: f64| {
                self.px
                    .iter()
                    .zip(&self.py)
                    .zip(&self.pz)
                    .filter(|&((x, y), z)| un[0] * x + un[1] * y + un[2] * z >= floor)
                    .count()
            };
            if near(off - wide) != own.len() {
                if near(off - margin) != own.len() {
                    return Err(Miss::NearPlane);
                }
                merge_free = false;
            }
            out.h.push(&un, off);
        }
        self.merge_free = merge_free;
        out.v.reset(3);
        for p in &self.pts {
            out.v.push(p);
        }
        out.incidence.copy_from(&self.incidence);
        Ok(())
    }
}

/// `least[n] = min(least[n], min_i b_i - a_i . z_n)` over the unit rows
/// `normals z <= offsets` for the points by coordinate column: the warm
/// solve's primal feasibility of every basis at once. Also compiled for
/// AVX2 and chosen at run time (as `lp::maximize_6`; the same bits).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn least_slacks(normals: &[f64], offsets: &[f64], zt: [&[f64]; K], least: &mut [f64]) {
    let [z0, z1, z2, z3, z4, z5] = zt;
    let (arows, _) = normals.as_chunks::<K>();
    // Two rows per pass over the points: each point's coordinates are
    // loaded once for both (the pass is a sixth of a warm solve).
    let (pairs, last) = arows.as_chunks::<2>();
    let (bpairs, blast) = offsets.as_chunks::<2>();
    for ([r, q], [br, bq]) in pairs.iter().zip(bpairs) {
        let cols = z0.iter().zip(z1).zip(z2).zip(z3).zip(z4).zip(z5);
        for (l, (((((x0, x1), x2), x3), x4), x5)) in least.iter_mut().zip(cols) {
            let sr = br - (r[0] * x0 + r[1] * x1 + r[2] * x2 + r[3] * x3 + r[4] * x4 + r[5] * x5);
            let sq = bq - (q[0] * x0 + q[1] * x1 + q[2] * x2 + q[3] * x3 + q[4] * x4 + q[5] * x5);
            let m = if sq < sr { sq } else { sr };
            *l = if m < *l { m } else { *l };
        }
    }
    for (r, &bi) in last.iter().zip(blast) {
        let cols = z0.iter().zip(z1).zip(z2).zip(z3).zip(z4).zip(z5);
        for (l, (((((x0, x1), x2), x3), x4), x5)) in least.iter_mut().zip(cols) {
            let slack =
                bi - (r[0] * x0 + r[1] * x1 + r[2] * x2 + r[3] * x3 + r[4] * x4 + r[5] * x5);
            *l = if slack < *l { slack } else { *l };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `least_slacks` (AVX2 where the CPU has it) against a plain loop
    /// compiled for the baseline, on an odd row count (the pairs and the
    /// last row): the same bits.
    #[test]
    fn least_slacks_dispatched_matches_plain_bit_for_bit() {
        let mut x = 0.29f64;
        let mut next = || {
            x = (x * 3.7 + 0.1).fract();
            x - 0.5
        };
        let (m, nb) = (45, 37);
        let normals: Vec<f64> = (0..K * m).map(|_| next()).collect();
        let offsets: Vec<f64> = (0..m).map(|_| 1.0 + next()).collect();
        let zt: Vec<Vec<f64>> = (0..K)
            .map(|_| (0..nb).map(|_| 3.0 * next()).collect())
            .collect();
        let mut fast = vec![f64::INFINITY; nb];
        let cols: [&[f64]; K] = std::array::from_fn(|j| &zt[j][..]);
        least_slacks(&normals, &offsets, cols, &mut fast);
        for (n, l) in fast.iter().enumerate() {
            let mut plain = f64::INFINITY;
            for (r, bi) in normals.chunks_exact(K).zip(&offsets) {
                let dot = r[0] * zt[0][n]
                    + r[1] * zt[1][n]
                    + r[2] * zt[2][n]
                    + r[3] * zt[3][n]
                    + r[4] * zt[4][n]
                    + r[5] * zt[5][n];
                let slack = bi - dot;
                plain = if slack < plain { slack } else { plain };
            }
            assert_eq!(l.to_bits(), plain.to_bits(), "point {n}");
        }
    }

    #[test]
    fn distinct_lists_tells_equal_sets_from_equal_sums() {
        let mut prints = Vec::new();
        // Same sums and lengths, different sets: distinct.
        let lists: [&[usize]; 3] = [&[0, 3], &[1, 2], &[4, 5, 6]];
        assert!(distinct_lists(lists.into_iter(), &mut prints));
        let lists: [&[usize]; 3] = [&[0, 9, 11], &[2, 4, 10], &[4, 6, 12]];
        assert!(distinct_lists(lists.into_iter(), &mut prints));
        // The same set twice, in another order: not.
        let lists: [&[usize]; 3] = [&[2, 4, 10], &[1, 7, 8], &[10, 2, 4]];
        assert!(!distinct_lists(lists.into_iter(), &mut prints));
        // Every pair of small sets of a 40-facet polytope's indices.
        let pairs: Vec<[usize; 2]> = (0..40)
            .flat_map(|a| (a + 1..40).map(move |b| [a, b]))
            .collect();
        assert!(distinct_lists(pairs.iter().map(|p| &p[..]), &mut prints));
    }

    #[test]
    fn refactor_in_the_last_order_matches_a_fresh_factorisation() {
        let mut rows = [0.0f64; 36];
        for r in 0..6 {
            for c in 0..6 {
                rows[r * 6 + c] =
                    ((r * 5 + c * 7) % 13) as f64 - 6.0 + if r == c { 2.0 } else { 0.0 };
            }
        }
        let idx = [0, 1, 2, 3, 4, 5];
        let b = [1.0, -2.0, 0.5, 3.0, -1.0, 2.5];
        let mut hinted = Lu::ZERO;
        // Without an order: the fresh factorisation.
        assert!(hinted.refactor(&rows, &idx));
        assert!(hinted.ordered);
        // A small move keeps the pivot order: the same bits as fresh.
        let moved: Vec<f64> = rows
            .iter()
            .enumerate()
            .map(|(i, x)| x + 1e-6 * (i % 5) as f64)
            .collect();
        let perm = hinted.perm;
        assert!(hinted.refactor(&moved, &idx));
        assert_eq!(hinted.perm, perm);
        let mut fresh = Lu::ZERO;
        assert!(fresh.factor(&moved, &idx));
        assert_eq!(hinted.solve(&b), fresh.solve(&b));
        // A move that changes the order (the first pivot row scaled down)
        // falls back to the fresh factorisation, which solves.
        let mut swapped = moved.clone();
        let first = perm[0];
        for c in 0..6 {
            swapped[first * 6 + c] *= 1e-3;
        }
        assert!(hinted.refactor(&swapped, &idx));
        assert_ne!(hinted.perm[0], first);
        let z = hinted.solve(&b);
        for r in 0..6 {
            let bz: f64 = (0..6).map(|c| swapped[r * 6 + c] * z[c]).sum();
            assert!((bz - b[r]).abs() < 1e-9, "row {r}: {bz} vs {}", b[r]);
        }
        // A singular basis is refused either way.
        assert!(!hinted.refactor(&swapped, &[0, 1, 2, 3, 4, 4]));
        assert!(!hinted.ordered);
    }

    #[test]
    fn lu_solves_both_ways() {
        // A fixed well-conditioned 6 x 6 with pivoting needed (zero (0,0)).
        let mut rows = [0.0f64; 36];
        for r in 0..6 {
            for c in 0..6 {
                rows[r * 6 + c] =
                    ((r * 7 + c * 3) % 11) as f64 - 5.0 + if r == c { 9.0 } else { 0.0 };
            }
        }
        rows[0] = 0.0;
        let idx = [0, 1, 2, 3, 4, 5];
        let mut lu = Lu::ZERO;
        assert!(lu.factor(&rows, &idx), "regular");
        let b = [1.0, -2.0, 0.5, 3.0, -1.0, 2.5];
        let z = lu.solve(&b);
        for r in 0..6 {
            let bz: f64 = (0..6).map(|c| rows[r * 6 + c] * z[c]).sum();
            assert!((bz - b[r]).abs() < 1e-12, "row {r}: {bz} vs {}", b[r]);
        }
        let y = lu.solve_transposed(&b);
        for c in 0..6 {
            let ty: f64 = (0..6).map(|r| rows[r * 6 + c] * y[r]).sum();
            assert!((ty - b[c]).abs() < 1e-12, "column {c}: {ty} vs {}", b[c]);
        }
        // A repeated row is singular.
        assert!(!lu.factor(&rows, &[0, 1, 2, 3, 4, 4]));
    }
}

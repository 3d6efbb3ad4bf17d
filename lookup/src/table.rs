//! A table over borrowed bytes: [`Table::from_bytes`] checks everything once
//! (preamble, every length, the checksum, every cell and row), so queries
//! can trust the layout; queries then never allocate and never panic.

use crate::format::{
    CELL_LEN, CONVENTIONS, CellStatus, LoadError, MAX_AXES, MAX_REASON, NORMAL_SCALE,
    NORMAL_TOLERANCE, PREAMBLE_LEN, Preamble, ROW_LEN, bound_of_code, check_shape_weights, le_u32,
    relative_of_code,
};
use crate::grid::{self, GridError};
pub use crate::grid::{Axis, SimplexCells};

/// A cell table entry, decoded.
#[derive(Debug, Clone, Copy)]
struct Entry {
    status: u8,
    n_eq: u8,
    abs_code: u8,
    rel_code: u8,
    first: u64,
    rows: u64,
}

/// A checked table.
#[derive(Debug, Clone, Copy)]
pub struct Table<'a> {
    bytes: &'a [u8],
    robot: &'a str,
    urdf_sha256: &'a [u8],
    conventions: &'a str,
    spec: &'a str,
    axes: [Axis<'a>; MAX_AXES],
    /// Per axis, its weight in the bounds' error shape.
    shape: [f64; MAX_AXES],
    n_axes: usize,
    n_cells: u64,
    n_rows: u64,
    cells_at: usize,
    rows_at: usize,
    failures_at: usize,
    n_failures: u32,
}

/// A cursor that reads little-endian fields and fails instead of panicking.
struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], LoadError> {
        let end = self
            .at
            .checked_add(n)
            .ok_or(LoadError::BadField("length"))?;
        let s = self.b.get(self.at..end).ok_or(LoadError::Truncated {
            needed: end,
            present: self.b.len(),
        })?;
        self.at = end;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32, LoadError> {
        let s: [u8; 4] = self
            .take(4)?
            .try_into()
            .map_err(|_| LoadError::BadField("u32"))?;
        Ok(u32::from_le_bytes(s))
    }
    fn u64(&mut self) -> Result<u64, LoadError> {
        let s: [u8; 8] = self
            .take(8)?
            .try_into()
            .map_err(|_| LoadError::BadField("u64"))?;
        Ok(u64::from_le_bytes(s))
    }
    fn f64(&mut self) -> Result<f64, LoadError> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn text(&mut self, what: &'static str) -> Result<&'a str, LoadError> {
        let n = self.u32()? as usize;
        let s = self.take(n)?;
        core::str::from_utf8(s).map_err(|_| LoadError::BadText(what))
    }
}

/// A stored row: unit normal and offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Unit normal (world frame).
    pub normal: [f64; 3],
    /// Offset (N).
    pub offset: f64,
}

/// The one decoder of the packed row layout: the normal's three stored
/// integers (not yet divided by [`NORMAL_SCALE`]) and the offset.
fn row_raw(r: &[u8; ROW_LEN]) -> ([f64; 3], f64) {
    (
        [
            f64::from(i16::from_le_bytes([r[0], r[1]])),
            f64::from(i16::from_le_bytes([r[2], r[3]])),
            f64::from(i16::from_le_bytes([r[4], r[5]])),
        ],
        row_offset(r),
    )
}

/// The offset alone of a packed row (part of [`row_raw`]'s layout).
fn row_offset(r: &[u8; ROW_LEN]) -> f64 {
    f64::from(f32::from_le_bytes([r[6], r[7], r[8], r[9]]))
}

fn read_row(s: &[u8]) -> Row {
    // A checked table's rows are whole; a short slice reads as zeros.
    let mut r = [0u8; ROW_LEN];
    if let Some(x) = s.get(..ROW_LEN) {
        r.copy_from_slice(x);
    }
    let (n, offset) = row_raw(&r);
    Row {
        normal: [
            n[0] / NORMAL_SCALE,
            n[1] / NORMAL_SCALE,
            n[2] / NORMAL_SCALE,
        ],
        offset,
    }
}

impl<'a> Table<'a> {
    /// Check and open a table.
    pub fn from_bytes(bytes: &'a [u8]) -> Result<Table<'a>, LoadError> {
        Preamble::parse(bytes)?;
        // Checksum first: a damaged file is reported as damaged, whatever
        // field the damage fell in.
        let body_len = bytes.len().checked_sub(4).ok_or(LoadError::Truncated {
            needed: PREAMBLE_LEN + 4,
            present: bytes.len(),
        })?;
        let (body, tail) = bytes.split_at(body_len);
        let stored = le_u32(tail, 0).ok_or(LoadError::BadField("checksum"))?;
        let computed = crc32fast::hash(body);
        if stored != computed {
            return Err(LoadError::BadChecksum { stored, computed });
        }
        let mut r = Reader {
            b: body,
            at: PREAMBLE_LEN,
        };
        let robot = r.text("robot name")?;
        let urdf_sha256 = r.take(32)?;
        let conventions = r.text("conventions")?;
        if conventions != CONVENTIONS {
            return Err(LoadError::BadField("conventions (not ffp-model/1)"));
        }
        let spec = r.text("sweep spec")?;
        let n_axes = r.u32()? as usize;
        if n_axes == 0 || n_axes > MAX_AXES {
            return Err(LoadError::BadField("axis count"));
        }
        let mut axes = [Axis {
            name: "",
            lo: 0.0,
            hi: 0.0,
            count: 1,
        }; MAX_AXES];
        let mut shape = [0.0; MAX_AXES];
        let mut product: u64 = 1;
        for (axis, weight) in axes.iter_mut().zip(&mut shape).take(n_axes) {
            let name = r.text("axis name")?;
            let lo = r.f64()?;
            let hi = r.f64()?;
            let count = r.u32()?;
            *weight = r.f64()?;
            if !lo.is_finite()
                || !hi.is_finite()
                || hi < lo
                || count == 0
                || (count > 1 && hi <= lo)
            {
                return Err(LoadError::BadField("axis range"));
            }
            product = product
                .checked_mul(u64::from(count))
                .ok_or(LoadError::BadField("cell count"))?;
            *axis = Axis {
                name,
                lo,
                hi,
                count,
            };
        }
        check_shape_weights(
            shape
                .iter()
                .zip(&axes)
                .take(n_axes)
                .map(|(&w, a)| (w, a.count)),
        )
        .map_err(LoadError::BadField)?;
        let n_cells = r.u64()?;
        let n_rows = r.u64()?;
        if n_cells != product {
            return Err(LoadError::BadField(
                "cell count (not the product of the axis counts)",
            ));
        }
        let cells_at = r.at;
        let expected = (cells_at as u64)
            .checked_add(
                n_cells
                    .checked_mul(CELL_LEN as u64)
                    .ok_or(LoadError::BadField("cell count"))?,
            )
            .and_then(|x| x.checked_add(n_rows.checked_mul(ROW_LEN as u64)?))
            .ok_or(LoadError::BadField("row count"))?;
        // Cells and rows, then at least the failure count and the checksum.
        if expected + 8 > bytes.len() as u64 {
            return Err(LoadError::BadLength {
                expected: expected + 8,
                present: bytes.len(),
            });
        }
        // Fits: the total length was checked against the file's.
        let rows_at = cells_at.saturating_add((n_cells as usize).saturating_mul(CELL_LEN));
        let failures_at = expected as usize;
        r.at = failures_at;
        let n_failures = r.u32()?;
        let mut last: Option<u64> = None;
        for _ in 0..n_failures {
            let i = r.u64()?;
            let reason = r.text("failure reason")?;
            if i >= n_cells || last.is_some_and(|l| i <= l) || reason.len() > MAX_REASON {
                return Err(LoadError::BadField(
                    "failures (index order, range or length)",
                ));
            }
            last = Some(i);
        }
        if r.at != body_len {
            return Err(LoadError::BadLength {
                expected: r.at as u64 + 4,
                present: bytes.len(),
            });
        }
        let t = Table {
            bytes,
            robot,
            urdf_sha256,
            conventions,
            spec,
            axes,
            shape,
            n_axes,
            n_cells,
            n_rows,
            cells_at,
            rows_at,
            failures_at,
            n_failures,
        };
        // Cells own consecutive row ranges in index order, as the writer
        // lays them out: a range that starts anywhere else overlaps another
        // cell's or leaves rows no cell owns.
        let mut next_row: u64 = 0;
        for i in 0..n_cells {
            let e = t.cell_entry(i).ok_or(LoadError::BadCell(i))?;
            let status = CellStatus::from_code(e.status).ok_or(LoadError::BadCell(i))?;
            let (n, n_eq) = (e.rows, u64::from(e.n_eq));
            let end = e.first + n;
            let bad = e.first != next_row
                || end > n_rows
                || n_eq > n
                || n > u64::from(u16::MAX)
                || match status {
                    CellStatus::Ok => n == 0 || n_eq != 0,
                    CellStatus::Degenerate => n_eq == 0,
                    CellStatus::Empty | CellStatus::Unreachable | CellStatus::Failed => n != 0,
                };
            if bad {
                return Err(LoadError::BadCell(i));
            }
            next_row = end;
        }
        if next_row != n_rows {
            return Err(LoadError::BadField("row count (rows no cell owns)"));
        }
        // Every failed cell has its reason, every reason a failed cell: the
        // (distinct) listed cells all failed, and as many failed as listed.
        let failed = (0..n_cells)
            .filter(|&i| t.cell_entry(i).map(|e| e.status) == Some(CellStatus::Failed as u8))
            .count() as u64;
        for (i, _) in t.failures() {
            if t.cell_entry(i).map(|e| e.status) != Some(CellStatus::Failed as u8) {
                return Err(LoadError::BadField(
                    "failures (a reason for a cell that did not fail)",
                ));
            }
        }
        if failed != u64::from(n_failures) {
            return Err(LoadError::BadField(
                "failures (a failed cell without its reason)",
            ));
        }
        for j in 0..n_rows {
            let row = t.row(j).ok_or(LoadError::BadRow(j))?;
            // Squared length (no_std has no sqrt): |len^2 - 1| ~ 2 |len - 1|.
            let len2 = dot(&row.normal, &row.normal);
            if (len2 - 1.0).abs() > 2.0 * NORMAL_TOLERANCE || !row.offset.is_finite() {
                return Err(LoadError::BadRow(j));
            }
        }
        Ok(t)
    }

    /// Cell `i`'s entry; its row count is where the next cell's rows
    /// start (or the table's row count) minus its first row.
    fn cell_entry(&self, i: u64) -> Option<Entry> {
        let raw = |i: u64| -> Option<[u8; CELL_LEN]> {
            let at = self
                .cells_at
                .checked_add(usize::try_from(i).ok()?.checked_mul(CELL_LEN)?)?;
            self.bytes
                .get(at..at.checked_add(CELL_LEN)?)?
                .try_into()
                .ok()
        };
        let first_of = |s: &[u8; CELL_LEN]| u64::from(u32::from_le_bytes([s[3], s[4], s[5], s[6]]));
        let s = raw(i)?;
        let first = first_of(&s);
        let end = if i + 1 < self.n_cells {
            first_of(&raw(i + 1)?)
        } else {
            self.n_rows
        };
        Some(Entry {
            status: s[0] & 0x0f,
            n_eq: s[0] >> 4,
            abs_code: s[1],
            rel_code: s[2],
            first,
            rows: end.checked_sub(first)?,
        })
    }

    fn row(&self, j: u64) -> Option<Row> {
        let at = self
            .rows_at
            .checked_add(usize::try_from(j).ok()?.checked_mul(ROW_LEN)?)?;
        Some(read_row(self.bytes.get(at..at.checked_add(ROW_LEN)?)?))
    }

    /// Why the solver refused cell `i` (a [`CellStatus::Failed`] cell);
    /// `None` for other cells. A scan of the failures section, not meant
    /// for a control loop.
    pub fn failure(&self, i: u64) -> Option<&'a str> {
        self.failures().find(|&(j, _)| j == i).map(|(_, why)| why)
    }

    /// Every failed cell's index and reason, in index order.
    pub fn failures(&self) -> impl Iterator<Item = (u64, &'a str)> + '_ {
        let mut r = Reader {
            b: self.bytes,
            at: self.failures_at.saturating_add(4),
        };
        (0..self.n_failures)
            .map_while(move |_| Some((r.u64().ok()?, r.text("failure reason").ok()?)))
    }

    /// The robot's name.
    pub fn robot(&self) -> &'a str {
        self.robot
    }

    /// SHA-256 of the URDF the table was computed from.
    pub fn urdf_sha256(&self) -> &'a [u8] {
        self.urdf_sha256
    }

    /// The conventions string.
    pub fn conventions(&self) -> &'a str {
        self.conventions
    }

    /// The sweep spec's text.
    pub fn spec(&self) -> &'a str {
        self.spec
    }

    /// The grid axes.
    pub fn axes(&self) -> &[Axis<'a>] {
        self.axes.get(..self.n_axes).unwrap_or(&[])
    }

    /// Per axis (in axis order), its weight in the bounds' error shape
    /// ([`crate::grid::error_shape`], [`Table::margin_bounded`]).
    pub fn shape_weights(&self) -> &[f64] {
        self.shape.get(..self.n_axes).unwrap_or(&[])
    }

    /// Number of cells.
    pub fn n_cells(&self) -> u64 {
        self.n_cells
    }

    /// Number of stored rows.
    pub fn n_rows(&self) -> u64 {
        self.n_rows
    }

    /// Size in bytes.
    pub fn len(&self) -> usize {
        self.bytes.len()
    }

    /// Whether the table has no bytes (never true for a checked table).
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }

    /// Cell `i` (`None` past the end).
    pub fn cell(&self, i: u64) -> Option<Cell<'a>> {
        let e = self.cell_entry(i)?;
        let status = CellStatus::from_code(e.status)?;
        let first = usize::try_from(e.first).ok()?;
        let n = usize::try_from(e.rows).ok()?;
        let at = self.rows_at.checked_add(first.checked_mul(ROW_LEN)?)?;
        let rows = self
            .bytes
            .get(at..at.checked_add(n.checked_mul(ROW_LEN)?)?)?;
        Some(Cell {
            status,
            n_eq: usize::from(e.n_eq),
            rows,
        })
    }

    /// Row-major cell index of grid point `idx`.
    fn index_of(&self, idx: &[u32; MAX_AXES]) -> u64 {
        grid::index_of(self.axes(), idx)
    }

    fn corner_margin(&self, idx: &[u32; MAX_AXES], f: &[f64; 3]) -> Result<f64, QueryError> {
        self.cell(self.index_of(idx))
            .ok_or(QueryError::Corrupt)?
            .margin(f)
    }

    /// The cell nearest to `key` (one value per axis, in axis order).
    /// A key outside the grid is clamped to it, and `clamped` says so.
    pub fn nearest(&self, key: &[f64]) -> Result<(u64, bool), QueryError> {
        Ok(grid::nearest(self.axes(), key)?)
    }

    /// Conservative margin between grid points: the smallest margin of `f`
    /// over the (up to `2^axes`) grid cells at the corners of the grid box
    /// around `key`, that is the margin in the intersection of their
    /// polytopes. A corner without a polytope makes the answer that corner's
    /// status (no force is called feasible next to an infeasible cell).
    /// Cost grows as `2^axes`; [`Table::margin_simplex`] visits `axes + 1`.
    pub fn margin_interpolated(&self, key: &[f64], f: &[f64; 3]) -> Result<Answer, QueryError> {
        check_force(f)?;
        let p = grid::locate(self.axes(), key)?;
        let mut best = f64::INFINITY;
        for corner in 0u32..(1u32 << self.n_axes) {
            let mut idx = p.lower;
            let mut skip = false;
            for (k, (i, t)) in idx.iter_mut().zip(&p.frac).enumerate() {
                if corner >> k & 1 == 1 {
                    if *t == 0.0 {
                        skip = true;
                        break;
                    }
                    *i += 1;
                }
            }
            if !skip {
                best = best.min(self.corner_margin(&idx, f)?);
            }
        }
        Ok(Answer {
            value: best,
            cell: self.index_of(&p.lower),
            clamped: p.clamped,
        })
    }

    /// Margin between grid points over the `axes + 1` corners of the grid
    /// simplex around `key` (Kuhn's triangulation of the grid box: from the
    /// lower corner, step up one axis at a time in order of decreasing
    /// fraction). The smallest margin over those cells; cheaper than
    /// [`Table::margin_interpolated`] and less conservative, since it
    /// visits a subset of the box's corners. A corner without a polytope
    /// makes the answer that corner's status.
    pub fn margin_simplex(&self, key: &[f64], f: &[f64; 3]) -> Result<Answer, QueryError> {
        check_force(f)?;
        let sc = self.simplex_cells(key)?;
        let mut best = f64::INFINITY;
        for &i in sc.cells() {
            best = best.min(self.cell(i).ok_or(QueryError::Corrupt)?.margin(f)?);
        }
        Ok(Answer {
            value: best,
            cell: sc.lower,
            clamped: sc.clamped,
        })
    }

    /// An estimate of the margin between grid points, not a bound: the
    /// corners' margins of the grid simplex around `key` (as
    /// [`Table::margin_simplex`] visits them) weighted by the key's
    /// barycentric coordinates, `sum_i w_i m_i(f)`. Linear in the key, so
    /// its error is second order in the grid step where the smallest
    /// corner margin's is first order: on the bundled ANYmal table it is
    /// several times closer to the exact margin than either conservative
    /// query (`ffp check`; BENCHMARKS.md), but it can overstate the margin
    /// by a few newtons where the FFP bends across a cell. For displays,
    /// logs and tuning; the haptic bound uses the conservative queries.
    pub fn margin_blend(&self, key: &[f64], f: &[f64; 3]) -> Result<Answer, QueryError> {
        check_force(f)?;
        let sc = self.simplex_cells(key)?;
        Ok(Answer {
            value: self.blend(&sc, f)?,
            cell: sc.lower,
            clamped: sc.clamped,
        })
    }

    /// `sum_j w_j m_j(f)` over the simplex's corner cells.
    fn blend(&self, sc: &SimplexCells, f: &[f64; 3]) -> Result<f64, QueryError> {
        let mut sum = 0.0;
        for (&i, &w) in sc.cells().iter().zip(sc.weights()) {
            sum += w * self.cell(i).ok_or(QueryError::Corrupt)?.margin(f)?;
        }
        Ok(sum)
    }

    /// A conservative margin between grid points that gives away less
    /// than [`Table::margin_simplex`]: the barycentric blend of
    /// [`Table::margin_blend`] minus the curvature correction `c(x)`
    /// ([`Table::curvature_correction`]) and the grid box's error bound,
    ///
    /// `sum_j w_j m_j(f) - c(x) - psi(x) (e + r |f|)`.
    ///
    /// `c` estimates, from the stored cells around the box, by how much
    /// the blend overstates the zero force's margin where the FFP bends
    /// across the box (most where it is thin; where it bends the other
    /// way, `c` gives back part of what the blend understates); the bounds
    /// cover the rest. `e` (N) and `r` (N per newton of the force norm
    /// `|f|`, [`crate::force_norm`]: the blend's error grows with the
    /// force, as the corners' facets turn) are the box's bounds. The
    /// sweep's calibration measured by how much the corrected blend
    /// overstated the exact margin at exact solves inside the box, at the
    /// middle of its edges and of some of its faces, and stored the pair
    /// that covered it.
    /// `psi` ([`crate::grid::error_shape`] of the key's fractions in the
    /// box, weighted by the table's [`Table::shape_weights`]) is the shape
    /// of a piecewise-linear interpolant's error: 0 on grid points (where
    /// the stored polytope answers exactly), 1 at the box's centre. A
    /// corner without a polytope answers with its status, like
    /// [`Table::margin_simplex`] (in a box with such a corner, keys whose
    /// simplex avoids it answer); a box without bounds (no calibration key
    /// of it had a full simplex, a calibration solve inside it found no
    /// full polytope, an error past the largest code, or a table made
    /// without calibration) is [`QueryError::NoBound`], except on a grid
    /// point.
    ///
    /// What the value promises: a non-negative answer is a lower bound of
    /// the exact margin as far as the calibration measured (`ffp check`
    /// prints the worst overstatement among such answers: +0.17 / +0.00 /
    /// +0.00 N on the bundled table's three seeds of 10^4 keys); a negative
    /// one says the force is outside the FFP or within the bound's band
    /// inside it, and its value estimates how far. There the relative
    /// bound has done its work (the sign), and the force can be far
    /// larger than any in the FFP, where it would only add to the blend's
    /// own understatement: a negative answer is the corrected blend less
    /// `psi(x) e` alone, but at most half the fully pulled value (so the
    /// sign stays that value's and the answer continuous through 0). At
    /// 10^4 keys this made the worst margin error 8.60 N instead of
    /// 10.98 N on the bundled table (BENCHMARKS.md, session 22); the
    /// calibration bounded only forces inside the FFP, so negative answers
    /// were estimates before too (overstating by up to 7 N).
    pub fn margin_bounded(&self, key: &[f64], f: &[f64; 3]) -> Result<Answer, QueryError> {
        check_force(f)?;
        // One location for both the simplex and the box.
        let p = grid::locate(self.axes(), key)?;
        let sc = grid::simplex_at(self.axes(), &p);
        let mut sum = self.blend(&sc, f)?;
        // And one box for both its bounds and the correction.
        let corner = grid::box_corner(self.axes(), &p);
        let (bx, psi) = self.box_of_corner(&corner);
        if psi > 0.0 {
            let (e, r) = self.box_bounds(bx).ok_or(QueryError::NoBound)?;
            let norm = crate::force_norm::force_norm(f);
            // The corrected blend less the absolute bound, then less the
            // relative one: `pulled` decides the sign.
            let base = sum - self.correction_at(&corner) - psi * e;
            let pulled = base - psi * r * norm;
            sum = outside_estimate(base, pulled);
        }
        Ok(Answer {
            value: sum,
            cell: sc.lower,
            clamped: sc.clamped,
        })
    }

    /// The grid box around `key` (the cell at its lower corner; a key on
    /// an upper face of the grid belongs to the box below it) and the
    /// error shape `psi` ([`crate::grid::error_shape`]) of
    /// [`Table::margin_bounded`].
    pub fn box_of(&self, key: &[f64]) -> Result<(u64, f64), QueryError> {
        let p = grid::locate(self.axes(), key)?;
        Ok(self.box_of_corner(&grid::box_corner(self.axes(), &p)))
    }

    /// [`Table::box_of`] of a box corner ([`grid::box_corner`]).
    fn box_of_corner(&self, corner: &grid::BoxCorner) -> (u64, f64) {
        let (idx, x) = corner;
        // The fractions and weights of the axes of two or more points.
        let mut fracs = [0.0; MAX_AXES];
        let mut weights = [0.0; MAX_AXES];
        let mut n = 0;
        for ((t, a), w) in x.iter().zip(self.axes()).zip(&self.shape) {
            if a.count < 2 {
                continue;
            }
            if let (Some(f), Some(v)) = (fracs.get_mut(n), weights.get_mut(n)) {
                (*f, *v) = (*t, *w);
                n += 1;
            }
        }
        let psi = grid::error_shape(
            fracs.get(..n).unwrap_or(&[]),
            weights.get(..n).unwrap_or(&[]),
        );
        (self.index_of(idx), psi)
    }

    /// The bounds of the box whose lower corner is cell `i`: the absolute
    /// one (N) and the one per newton of the force's 1-norm
    /// ([`Table::margin_bounded`]);
    /// `None` for a box without bounds, a cell that is no box's lower
    /// corner, or past the end.
    pub fn box_bounds(&self, i: u64) -> Option<(f64, f64)> {
        let e = self.cell_entry(i)?;
        Some((bound_of_code(e.abs_code)?, relative_of_code(e.rel_code)?))
    }

    /// The cells at the corners of the grid simplex around `key` (see
    /// [`Table::margin_simplex`]), lower corner first; one cell on a grid
    /// point.
    pub fn simplex_cells(&self, key: &[f64]) -> Result<SimplexCells, QueryError> {
        Ok(grid::simplex(self.axes(), key)?)
    }

    /// Signed margin of force `f` (N) at the cell nearest `key`.
    pub fn margin(&self, key: &[f64], f: &[f64; 3]) -> Result<Answer, QueryError> {
        let (i, clamped) = self.nearest(key)?;
        let cell = self.cell(i).ok_or(QueryError::Corrupt)?;
        Ok(Answer {
            value: cell.margin(f)?,
            cell: i,
            clamped,
        })
    }
}

impl From<GridError> for QueryError {
    fn from(e: GridError) -> QueryError {
        match e {
            GridError::NanKey { .. } => QueryError::NanKey,
            GridError::Length { .. } => QueryError::KeyLength,
            // A checked table's grid has valid counts and at most
            // MAX_AXES axes; keys give no indices.
            GridError::IndexOutOfRange { .. }
            | GridError::CellOutOfRange { .. }
            | GridError::TooLarge => QueryError::Corrupt,
        }
    }
}

/// The answer of a keyed query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Answer {
    /// The value (N).
    pub value: f64,
    /// The cell that answered.
    pub cell: u64,
    /// Whether the key was outside the grid (and clamped to it).
    pub clamped: bool,
}

/// Why a query has no answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QueryError {
    /// The key has a NaN.
    NanKey,
    /// The force (or direction) has a NaN or infinite component.
    BadForce,
    /// The key has the wrong number of values.
    KeyLength,
    /// The cell holds no polytope (empty or unreachable).
    NoPolytope(CellStatus),
    /// The grid box around the key has no error bound
    /// ([`Table::margin_bounded`]): treat the force as infeasible, or use
    /// [`Table::margin_simplex`].
    NoBound,
    /// Internal: a checked table cannot give this.
    Corrupt,
}

/// One cell's polytope, read in place.
#[derive(Debug, Clone, Copy)]
pub struct Cell<'a> {
    /// What the cell holds.
    pub status: CellStatus,
    n_eq: usize,
    rows: &'a [u8],
}

/// `min_k (b_k - a_k . f)` over packed rows, straight from the bytes.
///
/// Why by hand: this is the interpolated query's inner loop (up to 2^axes
/// cells of ~25 rows each); decoding into [`Row`]s first costs ~3x more.
/// The force is scaled once instead of each normal.
fn facet_margin(rows: &[u8], f: &[f64; 3]) -> f64 {
    let s = [
        f[0] / NORMAL_SCALE,
        f[1] / NORMAL_SCALE,
        f[2] / NORMAL_SCALE,
    ];
    let slack = |r: &[u8]| -> f64 {
        let Ok(r) = <&[u8; ROW_LEN]>::try_from(r) else {
            return f64::INFINITY;
        };
        let (n, b) = row_raw(r);
        b - (n[0] * s[0] + n[1] * s[1] + n[2] * s[2])
    };
    // Four running minima break the loop-carried dependency; the force is
    // checked finite by the callers, so a plain `<` is a correct minimum.
    let mut m = [f64::INFINITY; 4];
    let mut quads = rows.chunks_exact(4 * ROW_LEN);
    for q in &mut quads {
        for (k, mk) in m.iter_mut().enumerate() {
            let v = slack(q.get(k * ROW_LEN..(k + 1) * ROW_LEN).unwrap_or(&[]));
            if v < *mk {
                *mk = v;
            }
        }
    }
    for r in quads.remainder().chunks_exact(ROW_LEN) {
        let v = slack(r);
        if v < m[0] {
            m[0] = v;
        }
    }
    let a = if m[1] < m[0] { m[1] } else { m[0] };
    let b = if m[3] < m[2] { m[3] } else { m[2] };
    if b < a { b } else { a }
}

/// The bounded query's answer ([`Table::margin_bounded`]) from the
/// corrected blend less the absolute bound (`base`) and less both bounds
/// (`pulled`): `pulled` when it is not negative, else `base` but at most
/// `pulled / 2`. `base >= pulled`, so a negative answer lies in
/// `[pulled, pulled / 2]`: negative exactly when `pulled` is.
fn outside_estimate(base: f64, pulled: f64) -> f64 {
    if pulled >= 0.0 {
        pulled
    } else {
        base.min(0.5 * pulled)
    }
}

fn check_force(f: &[f64; 3]) -> Result<(), QueryError> {
    if f.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(QueryError::BadForce)
    }
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Cell<'_> {
    /// The facets (`normal . f <= offset`).
    pub fn facets(&self) -> impl Iterator<Item = Row> + '_ {
        self.rows
            .chunks_exact(ROW_LEN)
            .skip(self.n_eq)
            .map(read_row)
    }

    /// The equalities of a flat cell (`normal . f = offset`).
    pub fn equalities(&self) -> impl Iterator<Item = Row> + '_ {
        self.rows
            .chunks_exact(ROW_LEN)
            .take(self.n_eq)
            .map(read_row)
    }

    fn need_polytope(&self) -> Result<(), QueryError> {
        match self.status {
            CellStatus::Ok | CellStatus::Degenerate => Ok(()),
            s => Err(QueryError::NoPolytope(s)),
        }
    }

    /// The zero force's margin of a full polytope, its smallest facet
    /// offset (N), read from the offsets alone (the curvature correction
    /// reads it at up to 21 cells per query); `None` for a cell that holds
    /// no full polytope.
    pub fn zero_margin(&self) -> Option<f64> {
        if self.status != CellStatus::Ok {
            return None;
        }
        let mut m = f64::INFINITY;
        for r in self.rows.chunks_exact(ROW_LEN).skip(self.n_eq) {
            if let Ok(r) = <&[u8; ROW_LEN]>::try_from(r) {
                let b = row_offset(r);
                if b < m {
                    m = b;
                }
            }
        }
        Some(m)
    }

    /// Signed margin (N): `min_k (b_k - a_k . f)`, positive inside; for a
    /// flat cell also `-|e . f - c|` for each equality.
    pub fn margin(&self, f: &[f64; 3]) -> Result<f64, QueryError> {
        self.need_polytope()?;
        check_force(f)?;
        let mut m = facet_margin(self.rows.get(self.n_eq * ROW_LEN..).unwrap_or(&[]), f);
        for e in self.equalities() {
            m = m.min(-(dot(&e.normal, f) - e.offset).abs());
        }
        Ok(m)
    }

    /// Whether `f` is inside the polytope shrunk by `shrink` about the
    /// origin (`a . f <= shrink * b`; the paper uses 0.8).
    pub fn contains(&self, f: &[f64; 3], shrink: f64) -> Result<bool, QueryError> {
        self.need_polytope()?;
        check_force(f)?;
        if !shrink.is_finite() {
            return Err(QueryError::BadForce);
        }
        let inside = self
            .facets()
            .all(|r| dot(&r.normal, f) <= shrink * r.offset);
        let on = self.equalities().all(|e| {
            (dot(&e.normal, f) - shrink * e.offset).abs() <= 1e-6 * (1.0 + e.offset.abs())
        });
        Ok(inside && on)
    }

    /// Largest `t >= 0` with `t u` inside: for a unit `u`, the largest
    /// force (N) along `u`. `None` when the ray misses the polytope (or `u`
    /// is zero or not finite).
    pub fn max_force_along(&self, u: &[f64; 3]) -> Result<Option<f64>, QueryError> {
        self.need_polytope()?;
        let n2 = dot(u, u);
        if !n2.is_finite() || n2 == 0.0 {
            return Ok(None);
        }
        let un = *u;
        let mut hi = f64::INFINITY;
        let mut lo = 0.0f64;
        for r in self.facets() {
            let au = dot(&r.normal, &un);
            if au > 1e-12 {
                hi = hi.min(r.offset / au);
            } else if au < -1e-12 {
                lo = lo.max(r.offset / au);
            } else if r.offset < 0.0 {
                return Ok(None);
            }
        }
        if self.n_eq > 0 {
            // A flat cell: the ray meets its plane in at most one point.
            return Ok(None);
        }
        Ok((hi.is_finite() && hi >= lo).then_some(hi))
    }

    /// The facet nearest to `f` (smallest margin): its index, normal and margin.
    pub fn nearest_face(&self, f: &[f64; 3]) -> Result<Option<(usize, [f64; 3], f64)>, QueryError> {
        self.need_polytope()?;
        check_force(f)?;
        let mut best: Option<(usize, [f64; 3], f64)> = None;
        for (k, r) in self.facets().enumerate() {
            let m = r.offset - dot(&r.normal, f);
            if best.is_none_or(|b| m < b.2) {
                best = Some((k, r.normal, m));
            }
        }
        Ok(best)
    }
}

/// Read a table file into memory (then [`Table::from_bytes`]).
///
/// Why not memory-mapped: mapping needs `unsafe` (this crate forbids it), a
/// file truncated while mapped kills the process with SIGBUS, and a
/// controller reads its table once at start-up, where a copy of a few
/// megabytes costs milliseconds.
#[cfg(feature = "std")]
pub fn read_file(path: &std::path::Path) -> std::io::Result<std::vec::Vec<u8>> {
    std::fs::read(path)
}

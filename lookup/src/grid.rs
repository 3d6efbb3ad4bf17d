//! The grid of a table: its axes, cell index <-> grid index <-> key, where
//! a key falls between grid points, and the grid simplex around a key.
//! The table writer (through the sweep), the reader ([`crate::table`]) and
//! the CLI's dump all use these, on `&[Axis]`, so no two of them can
//! disagree on which cell a key names. No allocation, no panic.
//!
//! Cells are numbered row-major: the first axis varies slowest.

use crate::format::MAX_AXES;

/// One grid axis: `count` points from `lo` to `hi` (inclusive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis<'a> {
    /// What it measures (e.g. `foot_x`), as the sweep spec names it.
    pub name: &'a str,
    /// First grid point.
    pub lo: f64,
    /// Last grid point.
    pub hi: f64,
    /// Number of grid points (>= 1).
    pub count: u32,
}

impl Axis<'_> {
    /// Grid point `i`.
    pub fn point(&self, i: u32) -> f64 {
        if self.count <= 1 {
            self.lo
        } else {
            self.lo + (self.hi - self.lo) * f64::from(i) / f64::from(self.count - 1)
        }
    }
}

/// Why a grid computation has no answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GridError {
    /// A key or grid index with another number of values than axes.
    Length {
        /// Values given.
        given: usize,
        /// Axes of the grid.
        axes: usize,
    },
    /// A key value is NaN.
    NanKey {
        /// Its axis.
        axis: usize,
    },
    /// A grid index past its axis's last point.
    IndexOutOfRange {
        /// Its axis.
        axis: usize,
        /// The index given.
        index: u32,
    },
    /// A cell index past the grid's last cell.
    CellOutOfRange {
        /// The cell given.
        cell: u64,
    },
    /// More axes than [`MAX_AXES`], or the cell count overflows.
    TooLarge,
}

impl core::fmt::Display for GridError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            GridError::Length { given, axes } => {
                write!(f, "{given} values given, the grid has {axes} axes")
            }
            GridError::NanKey { axis } => write!(f, "the key's value on axis {axis} is NaN"),
            GridError::IndexOutOfRange { axis, index } => {
                write!(f, "index {index} is outside axis {axis}")
            }
            GridError::CellOutOfRange { cell } => write!(f, "cell {cell} is outside the grid"),
            GridError::TooLarge => write!(f, "more than {MAX_AXES} axes, or too many cells"),
        }
    }
}

/// Number of cells (the product of the counts); `None` on overflow.
pub fn n_cells(axes: &[Axis<'_>]) -> Option<u64> {
    axes.iter()
        .try_fold(1u64, |acc, a| acc.checked_mul(u64::from(a.count)))
}

/// Row-major cell index of grid index `idx` (one entry per axis, each in
/// range; see [`check_index`]). Entries past the axes are ignored.
pub fn index_of(axes: &[Axis<'_>], idx: &[u32]) -> u64 {
    axes.iter().zip(idx).fold(0u64, |acc, (axis, &i)| {
        acc * u64::from(axis.count) + u64::from(i)
    })
}

/// Check that `idx` has one entry per axis, each in range.
pub fn check_index(axes: &[Axis<'_>], idx: &[u32]) -> Result<(), GridError> {
    if idx.len() != axes.len() {
        return Err(GridError::Length {
            given: idx.len(),
            axes: axes.len(),
        });
    }
    for (axis, (a, &index)) in axes.iter().zip(idx).enumerate() {
        if index >= a.count {
            return Err(GridError::IndexOutOfRange { axis, index });
        }
    }
    Ok(())
}

/// The grid index of cell `cell` into `idx` (its first `axes.len()`
/// entries).
pub fn grid_index(axes: &[Axis<'_>], cell: u64, idx: &mut [u32]) -> Result<(), GridError> {
    if idx.len() < axes.len() {
        return Err(GridError::Length {
            given: idx.len(),
            axes: axes.len(),
        });
    }
    if n_cells(axes).is_none_or(|n| cell >= n) {
        return Err(GridError::CellOutOfRange { cell });
    }
    let mut rest = cell;
    for (a, i) in axes.iter().zip(idx.iter_mut()).rev() {
        let count = u64::from(a.count.max(1));
        // Below `count`, so it fits a u32.
        *i = (rest % count) as u32;
        rest /= count;
    }
    Ok(())
}

/// The key (grid point) of cell `cell` into `key` (its first
/// `axes.len()` entries).
pub fn key_of_cell(axes: &[Axis<'_>], cell: u64, key: &mut [f64]) -> Result<(), GridError> {
    let mut idx = [0u32; MAX_AXES];
    if axes.len() > MAX_AXES {
        return Err(GridError::TooLarge);
    }
    if key.len() < axes.len() {
        return Err(GridError::Length {
            given: key.len(),
            axes: axes.len(),
        });
    }
    let idx = idx.get_mut(..axes.len()).ok_or(GridError::TooLarge)?;
    grid_index(axes, cell, idx)?;
    for ((a, &i), k) in axes.iter().zip(idx.iter()).zip(key.iter_mut()) {
        *k = a.point(i);
    }
    Ok(())
}

/// Where a key falls in the grid: per axis the grid point below it and
/// the fraction towards the next one (0 on a grid point), and whether the
/// key had to be clamped into the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    /// Grid index of the point below the key, per axis.
    pub lower: [u32; MAX_AXES],
    /// Fraction of the way to the next point, in [0, 1), per axis.
    pub frac: [f64; MAX_AXES],
    /// Whether the key was outside the grid (and clamped to it).
    pub clamped: bool,
}

/// Where `key` (one value per axis) falls in the grid. A key on a grid
/// point up to 1e-9 of a step is on it.
pub fn locate(axes: &[Axis<'_>], key: &[f64]) -> Result<Position, GridError> {
    if key.len() != axes.len() {
        return Err(GridError::Length {
            given: key.len(),
            axes: axes.len(),
        });
    }
    if axes.len() > MAX_AXES {
        return Err(GridError::TooLarge);
    }
    let mut p = Position {
        lower: [0; MAX_AXES],
        frac: [0.0; MAX_AXES],
        clamped: false,
    };
    for (k, (axis, &x)) in axes.iter().zip(key).enumerate() {
        if x.is_nan() {
            return Err(GridError::NanKey { axis: k });
        }
        if axis.count <= 1 {
            p.clamped |= x != axis.lo;
            continue;
        }
        let step = (axis.hi - axis.lo) / f64::from(axis.count - 1);
        let last = f64::from(axis.count - 1);
        let u = (x - axis.lo) / step;
        if !(0.0..=last).contains(&u) {
            p.clamped = true;
        }
        let mut u = u.clamp(0.0, last);
        // A key on a grid point up to rounding is on it.
        let near = f64::from((u + 0.5) as u32);
        if (u - near).abs() < 1e-9 {
            u = near;
        }
        // Saturating float-to-int conversion: no panic on any input.
        let lo = (u as u32).min(axis.count - 1);
        if let (Some(l), Some(t)) = (p.lower.get_mut(k), p.frac.get_mut(k)) {
            *l = lo;
            *t = u - f64::from(lo);
        }
    }
    Ok(p)
}

/// The grid index nearest `key` (clamped into the grid), and whether the
/// key was clamped.
pub fn nearest_index(axes: &[Axis<'_>], key: &[f64]) -> Result<([u32; MAX_AXES], bool), GridError> {
    let p = locate(axes, key)?;
    let mut idx = p.lower;
    for (i, t) in idx.iter_mut().zip(&p.frac) {
        *i += u32::from(*t >= 0.5);
    }
    Ok((idx, p.clamped))
}

/// The cell nearest `key`, and whether the key was clamped.
pub fn nearest(axes: &[Axis<'_>], key: &[f64]) -> Result<(u64, bool), GridError> {
    let (idx, clamped) = nearest_index(axes, key)?;
    Ok((index_of(axes, &idx), clamped))
}

/// The cells of a grid simplex ([`simplex`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimplexCells {
    index: [u64; MAX_AXES + 1],
    weight: [f64; MAX_AXES + 1],
    len: usize,
    /// The lower corner's cell.
    pub lower: u64,
    /// Whether the key was outside the grid (and clamped to it).
    pub clamped: bool,
}

impl SimplexCells {
    /// The corner cells, lower corner first.
    pub fn cells(&self) -> &[u64] {
        self.index.get(..self.len).unwrap_or(&[])
    }

    /// The key's barycentric weights in the simplex, one per corner of
    /// [`SimplexCells::cells`]: non-negative, summing to 1, and the key is
    /// their weighted sum of the corners' grid points.
    pub fn weights(&self) -> &[f64] {
        self.weight.get(..self.len).unwrap_or(&[])
    }
}

/// The cells at the corners of the grid simplex around `key` (Kuhn's
/// triangulation of the grid box: from the lower corner, step up one axis
/// at a time in order of decreasing fraction), lower corner first; one
/// cell on a grid point.
pub fn simplex(axes: &[Axis<'_>], key: &[f64]) -> Result<SimplexCells, GridError> {
    Ok(simplex_at(axes, &locate(axes, key)?))
}

/// [`simplex`] of a key already located ([`locate`]).
pub fn simplex_at(axes: &[Axis<'_>], p: &Position) -> SimplexCells {
    // Axes by decreasing fraction (insertion sort: at most MAX_AXES).
    let mut order = [0usize; MAX_AXES];
    for (k, o) in order.iter_mut().enumerate() {
        *o = k;
    }
    let n = axes.len().min(MAX_AXES);
    let frac = |k: usize| p.frac.get(k).copied().unwrap_or(0.0);
    for i in 1..n {
        let mut j = i;
        while let (Some(&a), Some(&b)) = (order.get(j.wrapping_sub(1)), order.get(j)) {
            if frac(a) >= frac(b) {
                break;
            }
            order.swap(j - 1, j);
            j -= 1;
        }
    }
    let mut idx = p.lower;
    let lower = index_of(axes, &idx);
    let mut out = SimplexCells {
        index: [lower; MAX_AXES + 1],
        weight: [0.0; MAX_AXES + 1],
        len: 1,
        lower,
        clamped: p.clamped,
    };
    // Corner j (after j steps up) weighs t_(j) - t_(j+1), fractions in
    // decreasing order, t_(0) = 1 and t_(n+1) = 0.
    let mut above = 1.0;
    for &k in order.iter().take(n) {
        let t = frac(k);
        if t == 0.0 {
            break;
        }
        if let Some(w) = out.weight.get_mut(out.len - 1) {
            *w = above - t;
        }
        above = t;
        if let Some(i) = idx.get_mut(k) {
            *i += 1;
        }
        if let Some(slot) = out.index.get_mut(out.len) {
            *slot = index_of(axes, &idx);
            out.len += 1;
        }
    }
    if let Some(w) = out.weight.get_mut(out.len - 1) {
        *w = above;
    }
    out
}

/// Whether cell `cell` is the lower corner of a grid box (below the last
/// index on every axis of two or more points): the cells that hold a box's
/// bounds (`Table::margin_bounded`).
pub fn is_box_lower(axes: &[Axis<'_>], cell: u64) -> bool {
    let mut idx = [0u32; MAX_AXES];
    grid_index(axes, cell, &mut idx).is_ok()
        && axes
            .iter()
            .zip(&idx)
            .all(|(a, &k)| a.count < 2 || k + 1 < a.count)
}

/// A grid box's lower corner (grid index) and a key's fraction along each
/// axis inside it ([`box_corner`]).
pub type BoxCorner = ([u32; MAX_AXES], [f64; MAX_AXES]);

/// The grid box of a located key (`Table::margin_bounded`): the grid
/// index of its lower corner and the key's fraction along each axis. A
/// key on an axis's last point belongs to the box below it, at fraction 1;
/// an axis of a single point has index and fraction 0.
pub fn box_corner(axes: &[Axis<'_>], p: &Position) -> BoxCorner {
    let mut idx = p.lower;
    let mut fracs = [0.0; MAX_AXES];
    for ((i, x), (a, t)) in idx.iter_mut().zip(&mut fracs).zip(axes.iter().zip(&p.frac)) {
        if a.count < 2 {
            continue;
        }
        *x = *t;
        if *i + 1 >= a.count {
            *i = a.count - 2;
            *x = 1.0;
        }
    }
    (idx, fracs)
}

/// The shape of the bounded blend's error over a grid box
/// (`Table::margin_bounded`), from the key's fractions `fracs` on the box's
/// axes of two or more points and those axes' weights (the table's, summing
/// to 1): `sum_k w_k 4 x_k (1 - x_k)`, 0 on grid points and 1 at the box's
/// centre. A piecewise-linear interpolant's error of a function whose
/// curvature along axis `k` is in proportion to `w_k`; the calibration's
/// solves, divided by it, carry what is not in proportion.
pub fn error_shape(fracs: &[f64], weights: &[f64]) -> f64 {
    fracs
        .iter()
        .zip(weights)
        .map(|(&x, &w)| w * 4.0 * x * (1.0 - x))
        .sum()
}

/// Equal error-shape weights ([`error_shape`]): `1 / n` on each of the `n`
/// axes of two or more points, 0 on the others.
pub fn even_weights(axes: &[Axis<'_>]) -> [f64; MAX_AXES] {
    let n = axes.iter().filter(|a| a.count >= 2).count();
    let mut w = [0.0; MAX_AXES];
    for (x, a) in w.iter_mut().zip(axes) {
        if a.count >= 2 {
            *x = 1.0 / n as f64;
        }
    }
    w
}

#[cfg(test)]
#[allow(clippy::unwrap_used, reason = "tests")]
mod tests {
    use super::*;

    fn axes() -> [Axis<'static>; 3] {
        [
            Axis {
                name: "a",
                lo: 0.0,
                hi: 1.0,
                count: 3,
            },
            Axis {
                name: "b",
                lo: -1.0,
                hi: 1.0,
                count: 5,
            },
            Axis {
                name: "c",
                lo: 2.0,
                hi: 2.0,
                count: 1,
            },
        ]
    }

    /// Boxes: below the last index of the axes of 3 and 5 points (2 x 4),
    /// any index of the single-point axis; the shape is 0 on grid points.
    #[test]
    fn box_lower_corners_and_error_shape() {
        let a = axes();
        let lowers: Vec<u64> = (0..15).filter(|&i| is_box_lower(&a, i)).collect();
        let mut want = Vec::new();
        for i in 0..2u32 {
            for j in 0..4u32 {
                want.push(index_of(&a, &[i, j, 0]));
            }
        }
        assert_eq!(lowers, want);
        assert!(!is_box_lower(&a, 15));
        let even = even_weights(&a);
        assert_eq!(even, [0.5, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(error_shape(&[], &[]), 0.0);
        assert_eq!(error_shape(&[0.0, 1.0], &even), 0.0);
        assert_eq!(error_shape(&[0.5, 0.5], &even), 1.0);
        assert_eq!(error_shape(&[0.5, 0.0], &even), 0.5);
        // Weighted: the axis of weight 0.8 at its middle, the other on a
        // grid line, then the other way round.
        assert!((error_shape(&[0.5, 0.0], &[0.8, 0.2]) - 0.8).abs() < 1e-15);
        assert!((error_shape(&[0.0, 0.5], &[0.8, 0.2]) - 0.2).abs() < 1e-15);
    }

    /// Cell index, grid index and key round-trip over every cell.
    #[test]
    fn index_key_round_trip() {
        let ax = axes();
        assert_eq!(n_cells(&ax), Some(15));
        let mut idx = [0u32; 3];
        let mut key = [0.0; 3];
        for cell in 0..15 {
            grid_index(&ax, cell, &mut idx).unwrap();
            check_index(&ax, &idx).unwrap();
            assert_eq!(index_of(&ax, &idx), cell);
            key_of_cell(&ax, cell, &mut key).unwrap();
            assert_eq!(nearest(&ax, &key).unwrap(), (cell, false));
        }
        assert_eq!(
            grid_index(&ax, 15, &mut idx),
            Err(GridError::CellOutOfRange { cell: 15 })
        );
        assert_eq!(
            check_index(&ax, &[0, 5, 0]),
            Err(GridError::IndexOutOfRange { axis: 1, index: 5 })
        );
        assert_eq!(
            locate(&ax, &[0.0, f64::NAN, 2.0]),
            Err(GridError::NanKey { axis: 1 })
        );
        assert_eq!(
            locate(&ax, &[0.0]),
            Err(GridError::Length { given: 1, axes: 3 })
        );
    }

    /// The simplex around a key: lower corner first, one step per axis
    /// with a non-zero fraction, larger fractions first.
    #[test]
    fn simplex_steps_up_by_decreasing_fraction() {
        let ax = axes();
        // a = 0.1 (frac 0.2), b = 0.2 (frac 0.6): b steps first.
        let s = simplex(&ax, &[0.1, 0.2, 2.0]).unwrap();
        let lower = index_of(&ax, &[0, 2, 0]);
        assert_eq!(
            s.cells(),
            &[lower, index_of(&ax, &[0, 3, 0]), index_of(&ax, &[1, 3, 0])]
        );
        assert!(!s.clamped);
        // On a grid point: one cell. Outside: clamped.
        assert_eq!(simplex(&ax, &[0.5, 0.0, 2.0]).unwrap().cells().len(), 1);
        assert!(simplex(&ax, &[2.0, 0.0, 2.0]).unwrap().clamped);
    }

    /// The barycentric weights are non-negative, sum to 1 and give back
    /// the key as the weighted sum of the corners' grid points, on random
    /// keys (a fixed LCG, no dependency).
    #[test]
    fn simplex_weights_reproduce_the_key() {
        let ax = axes();
        let mut seed = 12345u64;
        let mut unit = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..1000 {
            let key = [unit(), -1.0 + 2.0 * unit(), 2.0];
            let s = simplex(&ax, &key).unwrap();
            let w = s.weights();
            assert_eq!(w.len(), s.cells().len());
            assert!(w.iter().all(|&x| x >= 0.0), "{w:?}");
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            let mut back = [0.0; 3];
            let mut idx = [0u32; 3];
            let mut point = [0.0; 3];
            for (&c, &wc) in s.cells().iter().zip(w) {
                grid_index(&ax, c, &mut idx).unwrap();
                key_of_cell(&ax, c, &mut point).unwrap();
                for (b, p) in back.iter_mut().zip(point) {
                    *b += wc * p;
                }
            }
            for (b, k) in back.iter().zip(key) {
                assert!((b - k).abs() < 1e-12, "{back:?} vs {key:?}");
            }
        }
        // On a grid point: one corner of weight 1.
        assert_eq!(simplex(&ax, &[0.5, 0.0, 2.0]).unwrap().weights(), &[1.0]);
    }
}

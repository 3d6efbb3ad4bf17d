//! The bounded blend's curvature correction: what the barycentric blend
//! overstates at the zero force, estimated from the grid itself.
//!
//! Over a grid simplex of Kuhn's triangulation the blend interpolates
//! linearly. For a quadratic `g` of the box's fractions `x`, with second
//! derivatives `A_kl` (per grid step), the linear interpolant's excess over
//! `g` at `x` is exactly
//!
//! `sum_k A_kk x_k (1 - x_k) / 2 + sum_{k<l} A_kl (min(x_k, x_l) - x_k x_l)`:
//!
//! under the barycentric weights the corners' 0/1 coordinates have those
//! covariances (a Kuhn simplex's corners are nested, so two axes are both 1
//! with weight `min(x_k, x_l)`). [`kuhn_excess`] is that form.
//!
//! The margin of the zero force, `m0`, is a cell's smallest facet offset
//! (how far the FFP reaches towards its nearest facet). Where the FFP is
//! thin (the tipping facet of a three-legged stance passes a newton or two
//! from the origin), `m0` bends along the base's tilt, and the blend's
//! overstatement there set most of the boxes' absolute bounds: a bound
//! covers a box's worst key, where the bend is whole, and then pulls
//! every key of the box by it. The correction estimates the bend at the
//! key instead: `A_kk` from the second difference of `m0` along axis `k`
//! around the box (axes of three points or more), `A_kl` from the mixed
//! difference over the box's face in axes `k` and `l`.
//! [`crate::Table::margin_bounded`] subtracts it where it is positive and
//! [`CONCAVE_SHARE`] of it where it is negative (where `m0` bends the
//! other way and the blend understates). It is a number that does not
//! depend on the force (so the pulled blend stays concave in it), and the
//! calibration measures the bounds after it. Where a cell
//! the estimate needs holds no full polytope, its term is left out; reader
//! and calibration compute it alike, so the bounds cover what it misses.

use crate::Axis;
use crate::format::MAX_AXES;
use crate::grid::{self, BoxCorner};
use crate::table::{QueryError, Table};

/// The excess of a Kuhn simplex's linear interpolant over a quadratic at
/// fractions `x` (one per axis; see the module's formula): `diag[k]` is
/// `A_kk`, `cross(k, l)` is `A_kl` for `k < l`.
pub fn kuhn_excess(x: &[f64], diag: &[f64], cross: impl Fn(usize, usize) -> f64) -> f64 {
    let mut e = 0.0;
    for (k, (&xk, &a)) in x.iter().zip(diag).enumerate() {
        e += 0.5 * a * xk * (1.0 - xk);
        for (l, &xl) in x.iter().enumerate().skip(k + 1) {
            let m = if xk < xl { xk } else { xl };
            let w = m - xk * xl;
            // On a face of the box (a fraction 0 or 1) the pair weighs
            // nothing: its difference, a cell read, is not needed.
            if w != 0.0 {
                e += cross(k, l) * w;
            }
        }
    }
    e
}

/// The share of a negative excess (the blend understating the zero
/// force's margin) that the correction gives back. The whole of it
/// refused fewer forces on the bundled grid but let a false-feasible
/// answer through on a fresh seed; half gave none on the bundled grid and
/// three others at 10^4 keys and none on the bundled grid at 10^5
/// (BENCHMARKS.md, session 21).
pub const CONCAVE_SHARE: f64 = 0.5;

impl Table<'_> {
    /// The curvature correction at `key` (N): the blend's estimated
    /// overstatement of the zero force's margin (see [`crate::curvature`])
    /// where positive, [`CONCAVE_SHARE`] of it where negative, which
    /// [`Table::margin_bounded`] subtracts before the box's bounds. 0 on
    /// grid points.
    pub fn curvature_correction(&self, key: &[f64]) -> Result<f64, QueryError> {
        let p = grid::locate(self.axes(), key)?;
        Ok(self.correction_at(&grid::box_corner(self.axes(), &p)))
    }

    /// [`Table::curvature_correction`] at a box corner
    /// ([`grid::box_corner`]).
    pub(crate) fn correction_at(&self, corner: &BoxCorner) -> f64 {
        let axes = self.axes();
        let (idx, x) = *corner;
        let Some(m00) = self.m0(&idx) else {
            return 0.0;
        };
        let n = axes.len();
        // m0 one step up each axis (None: no such cell, or no polytope).
        let mut up = [None; MAX_AXES];
        let mut diag = [0.0; MAX_AXES];
        for (k, a) in axes.iter().enumerate() {
            if a.count < 2 {
                continue;
            }
            let u = self.m0(&step(&idx, k, 1, 0));
            if let Some(s) = up.get_mut(k) {
                *s = u;
            }
            if a.count < 3 {
                continue;
            }
            // The second difference around the box's lower point, or
            // around its upper one on the grid's first box.
            let here = idx.get(k).copied().unwrap_or(0);
            let d = if here >= 1 {
                (self.m0(&step(&idx, k, 0, 1)), Some(m00), u)
            } else {
                (Some(m00), u, self.m0(&step(&idx, k, 2, 0)))
            };
            if let ((Some(a0), Some(a1), Some(a2)), Some(v)) = (d, diag.get_mut(k)) {
                *v = a0 - 2.0 * a1 + a2;
            }
        }
        let cross = |k: usize, l: usize| -> f64 {
            let (Some(Some(a)), Some(Some(b))) = (up.get(k), up.get(l)) else {
                return 0.0;
            };
            match self.m0(&step(&step(&idx, k, 1, 0), l, 1, 0)) {
                Some(c) => c - a - b + m00,
                None => 0.0,
            }
        };
        let e = kuhn_excess(
            x.get(..n).unwrap_or(&[]),
            diag.get(..n).unwrap_or(&[]),
            cross,
        );
        if e > 0.0 { e } else { CONCAVE_SHARE * e }
    }

    /// The zero force's margin at grid point `idx`: the smallest facet
    /// offset of a full polytope, else `None`.
    fn m0(&self, idx: &[u32; MAX_AXES]) -> Option<f64> {
        let axes: &[Axis<'_>] = self.axes();
        if idx.iter().zip(axes).any(|(&i, a)| i >= a.count.max(1)) {
            return None;
        }
        self.cell(grid::index_of(axes, idx))?.zero_margin()
    }
}

/// `idx` moved `up` steps up and `down` steps down axis `k` (saturating at
/// 0; the caller checks the upper end).
fn step(idx: &[u32; MAX_AXES], k: usize, up: u32, down: u32) -> [u32; MAX_AXES] {
    let mut j = *idx;
    if let Some(i) = j.get_mut(k) {
        *i = i.saturating_add(up).saturating_sub(down);
    }
    j
}

#[cfg(test)]
#[allow(clippy::indexing_slicing, reason = "tests")]
mod tests {
    use super::*;

    /// The form is the interpolation error of a quadratic over a Kuhn
    /// simplex: check it against the weights and corners directly.
    #[test]
    fn kuhn_excess_is_the_interpolation_error_of_a_quadratic() {
        // g(x) = 0.5 x^T A x with A = [[2, -1, 0.5], [-1, 3, 0], [0.5, 0, 1]].
        let a = [[2.0, -1.0, 0.5], [-1.0, 3.0, 0.0], [0.5, 0.0, 1.0]];
        let g = |p: &[f64; 3]| {
            let mut s = 0.0;
            for k in 0..3 {
                for l in 0..3 {
                    s += 0.5 * a[k][l] * p[k] * p[l];
                }
            }
            s
        };
        for x in [[0.3f64, 0.7, 0.1], [0.5, 0.5, 0.5], [0.9, 0.2, 0.6]] {
            // Kuhn's simplex: from 0, step up the axes in order of
            // decreasing fraction; weights are the fraction gaps.
            let mut order = [0usize, 1, 2];
            order.sort_by(|&i, &j| x[j].total_cmp(&x[i]));
            let mut corner = [0.0; 3];
            let mut blend = (1.0 - x[order[0]]) * g(&corner);
            for (s, &k) in order.iter().enumerate() {
                corner[k] = 1.0;
                let next = order.get(s + 1).map_or(0.0, |&j| x[j]);
                blend += (x[k] - next) * g(&corner);
            }
            let want = blend - g(&x);
            let got = kuhn_excess(&x, &[2.0, 3.0, 1.0], |k, l| a[k][l]);
            assert!((got - want).abs() < 1e-12, "{x:?}: {got} {want}");
        }
        // Nothing on grid points.
        assert_eq!(kuhn_excess(&[0.0, 1.0], &[5.0, 5.0], |_, _| -3.0), 0.0);
    }
}

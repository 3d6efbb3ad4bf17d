//! Every sign decision of the polytope engine.
//!
//! Algorithms never compare a computed number with zero themselves; they ask
//! here, passing the [`Tolerances`]. For an exact field the answer is the
//! exact sign and the tolerance is ignored, which is what makes the exact
//! recomputation a change of number type.

use super::field::Field;
use crate::tolerance::Tolerances;

/// The sign of a computed quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sign {
    /// Clearly below zero.
    Negative,
    /// Zero within tolerance (exactly zero for exact fields).
    Zero,
    /// Clearly above zero.
    Positive,
}

/// Sign of `x`, where `x` is an inner product of unit-scale vectors: within
/// `tol.zero` of 0 counts as 0.
#[inline]
pub fn sign<F: Field>(x: &F, tol: &Tolerances) -> Sign {
    sign_with(x, tol.zero)
}

/// Sign of `x` with an explicit threshold (for quantities of another scale).
#[inline]
pub fn sign_with<F: Field>(x: &F, threshold: f64) -> Sign {
    if F::EXACT {
        match x.signum_raw() {
            1 => Sign::Positive,
            -1 => Sign::Negative,
            _ => Sign::Zero,
        }
    } else {
        let v = x.to_f64();
        if v > threshold {
            Sign::Positive
        } else if v < -threshold {
            Sign::Negative
        } else {
            Sign::Zero
        }
    }
}

/// Whether a pivot candidate of magnitude `m` is usable, relative to the
/// largest magnitude `max` seen in its column (rank decisions).
#[inline]
pub fn is_pivot<F: Field>(x: &F, max: f64, tol: &Tolerances) -> bool {
    if F::EXACT {
        x.signum_raw() != 0
    } else {
        x.magnitude() > tol.rank * max.max(f64::MIN_POSITIVE)
    }
}

/// Whether a point violates `a . x <= b` by more than the feasibility slack
/// at scale `scale` (result checks).
#[inline]
pub fn violates(slack: f64, scale: f64, tol: &Tolerances) -> bool {
    slack > tol.feasibility * scale
}

/// Orientation of `p` relative to the plane through `a, b, c` (3-D, exact):
/// `Positive` when `p` is on the side of the normal `(b - a) x (c - a)`.
/// Uses Shewchuk's adaptive predicates (crate `robust`), exact for any
/// `f64` input.
#[inline]
pub fn orient3(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], p: &[f64; 3]) -> Sign {
    let co = |v: &[f64; 3]| robust::Coord3D {
        x: v[0],
        y: v[1],
        z: v[2],
    };
    // robust::orient3d is positive when p lies *below* the plane (the side
    // away from the normal of the counter-clockwise triangle a, b, c).
    let o = robust::orient3d(co(a), co(b), co(c), co(p));
    if o < 0.0 {
        Sign::Positive
    } else if o > 0.0 {
        Sign::Negative
    } else {
        Sign::Zero
    }
}

/// Largest grid index the grid predicates take (`2^60`): differences then
/// stay below `2^61` (`i64`), 2x2 minors below `2^123` (`i128`), and a 3x3
/// determinant below `2^187`, summed exactly as two `i128` halves. On a
/// grid this fine, rounding to it leaves points of the grid's full range
/// unchanged (their ulp is coarser) and moves small coordinates by at most
/// `2^-61` of the range.
pub const GRID_MAX: f64 = (1u64 << 60) as f64;

/// `x` as an index on the grid of step `1 / inv_step` (a power of two), if
/// it lies on it within [`GRID_MAX`] steps of 0.
#[inline]
fn grid_index(x: f64, inv_step: f64) -> Option<i64> {
    // A product with a power of two is exact (barring over/underflow).
    let k = x * inv_step;
    (k.abs() <= GRID_MAX && k == k.trunc()).then_some(k as i64)
}

/// The sign of `sum_i a_i m_i` for `|a_i| < 2^61`, `|m_i| < 2^123`, exactly:
/// each product as `(a m_hi) 2^64 + a m_lo`, the halves summed apart.
#[inline]
fn sign_of_dot3(a: [i64; 3], m: [i128; 3]) -> i32 {
    let (mut hi, mut lo) = (0i128, 0i128);
    for (&ai, &mi) in a.iter().zip(&m) {
        let (mh, ml) = ((mi >> 64) as i64, mi as u64);
        hi += i128::from(ai) * i128::from(mh);
        lo += i128::from(ai) * i128::from(ml);
    }
    // value = hi 2^64 + lo; carry lo's high part into hi.
    let carry = lo >> 64;
    let rest = lo - (carry << 64);
    let hi = hi + carry;
    if hi != 0 {
        hi.signum() as i32
    } else {
        rest.signum() as i32
    }
}

/// [`orient3`] for points on a grid of step `1 / inv_step` (a power of
/// two): the same exact sign, from an integer determinant, in a few dozen
/// instructions where the adaptive predicate needs ~2000 on nearly
/// coplanar points (the incremental projection's new vertices lie on
/// existing facet planes). `None` when a coordinate is off the grid or out
/// of range; the caller then asks [`orient3`].
#[inline]
pub fn orient3_grid(
    a: &[f64; 3],
    b: &[f64; 3],
    c: &[f64; 3],
    p: &[f64; 3],
    inv_step: f64,
) -> Option<Sign> {
    let g = |v: &[f64; 3]| grid_indices(v, inv_step);
    Some(orient3_indices(g(a)?, g(b)?, g(c)?, g(p)?))
}

/// The points of a grid as their indices (see [`orient3_grid`]), `None`
/// for a point off the grid or beyond [`GRID_MAX`] steps.
#[inline]
pub fn grid_indices(v: &[f64; 3], inv_step: f64) -> Option<[i64; 3]> {
    Some([
        grid_index(v[0], inv_step)?,
        grid_index(v[1], inv_step)?,
        grid_index(v[2], inv_step)?,
    ])
}

/// [`orient3_grid`] on the points' grid indices ([`grid_indices`]).
#[inline]
pub fn orient3_indices(a: [i64; 3], b: [i64; 3], c: [i64; 3], p: [i64; 3]) -> Sign {
    let d = |u: [i64; 3]| [u[0] - p[0], u[1] - p[1], u[2] - p[2]];
    let (a, b, c) = (d(a), d(b), d(c));
    let w = |x: i64, y: i64| i128::from(x) * i128::from(y);
    // Shewchuk's orient3d: det[a - p; b - p; c - p], positive when p lies
    // below the plane of the counter-clockwise triangle a, b, c.
    let m = [
        w(b[1], c[2]) - w(b[2], c[1]),
        w(b[2], c[0]) - w(b[0], c[2]),
        w(b[0], c[1]) - w(b[1], c[0]),
    ];
    match sign_of_dot3(a, m) {
        -1 => Sign::Positive,
        1 => Sign::Negative,
        _ => Sign::Zero,
    }
}

/// Shewchuk's first-stage error bound for orient3d, `(7 + 56 eps) eps` with
/// `eps = 2^-53`.
const O3D_ERRBOUND_A: f64 = (7.0 + 56.0 * f64::EPSILON / 2.0) * f64::EPSILON / 2.0;

/// The sign of [`orient3`] when the floating-point determinant decides it
/// (Shewchuk's stage A filter: `|det|` above its proven error bound), else
/// `None`.
#[inline]
pub fn orient3_filter(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3], p: &[f64; 3]) -> Option<Sign> {
    let (adx, ady, adz) = (a[0] - p[0], a[1] - p[1], a[2] - p[2]);
    let (bdx, bdy, bdz) = (b[0] - p[0], b[1] - p[1], b[2] - p[2]);
    let (cdx, cdy, cdz) = (c[0] - p[0], c[1] - p[1], c[2] - p[2]);
    let (bdxcdy, cdxbdy) = (bdx * cdy, cdx * bdy);
    let (cdxady, adxcdy) = (cdx * ady, adx * cdy);
    let (adxbdy, bdxady) = (adx * bdy, bdx * ady);
    let det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
    let permanent = (bdxcdy.abs() + cdxbdy.abs()) * adz.abs()
        + (cdxady.abs() + adxcdy.abs()) * bdz.abs()
        + (adxbdy.abs() + bdxady.abs()) * cdz.abs();
    // orient3's sign convention is the opposite of the determinant's.
    decided(-det, O3D_ERRBOUND_A * permanent)
}

/// [`orient3`] for points on a grid of step `1 / inv_step`: the float
/// filter, then the integer determinant, then (off the grid) the adaptive
/// predicate. Every path gives the exact sign.
#[inline]
pub fn orient3_on_grid(
    a: &[f64; 3],
    b: &[f64; 3],
    c: &[f64; 3],
    p: &[f64; 3],
    inv_step: f64,
) -> Sign {
    orient3_filter(a, b, c, p)
        .or_else(|| orient3_grid(a, b, c, p, inv_step))
        .unwrap_or_else(|| orient3(a, b, c, p))
}

/// Shewchuk's first-stage error bound for orient2d, `(3 + 16 eps) eps`.
const CCW_ERRBOUND_A: f64 = (3.0 + 16.0 * f64::EPSILON / 2.0) * f64::EPSILON / 2.0;

/// The sign of [`orient2`] when the floating-point determinant decides it
/// (stage A filter), else `None`.
#[inline]
pub fn orient2_filter(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> Option<Sign> {
    let detleft = (a[0] - p[0]) * (b[1] - p[1]);
    let detright = (a[1] - p[1]) * (b[0] - p[0]);
    let det = detleft - detright;
    decided(det, CCW_ERRBOUND_A * (detleft.abs() + detright.abs()))
}

/// The sign of a floating-point determinant whose error is below `bound`,
/// or `None` when the bound does not decide it (NaN included).
#[inline]
fn decided(det: f64, bound: f64) -> Option<Sign> {
    if det > bound {
        Some(Sign::Positive)
    } else if -det > bound {
        Some(Sign::Negative)
    } else {
        None
    }
}

/// [`orient2`] for points on a grid: the float filter, then the integer
/// determinant, then (off the grid) the adaptive predicate.
#[inline]
pub fn orient2_on_grid(a: [f64; 2], b: [f64; 2], p: [f64; 2], inv_step: f64) -> Sign {
    orient2_filter(a, b, p)
        .or_else(|| orient2_grid(a, b, p, inv_step))
        .unwrap_or_else(|| orient2(a, b, p))
}

/// [`orient2`] for points on a grid (see [`orient3_grid`]).
#[inline]
pub fn orient2_grid(a: [f64; 2], b: [f64; 2], p: [f64; 2], inv_step: f64) -> Option<Sign> {
    let g = |v: [f64; 2]| -> Option<[i64; 2]> {
        Some([grid_index(v[0], inv_step)?, grid_index(v[1], inv_step)?])
    };
    let (a, b, p) = (g(a)?, g(b)?, g(p)?);
    let w = |x: i64, y: i64| i128::from(x) * i128::from(y);
    let det = w(a[0] - p[0], b[1] - p[1]) - w(a[1] - p[1], b[0] - p[0]);
    Some(match det.signum() {
        1 => Sign::Positive,
        -1 => Sign::Negative,
        _ => Sign::Zero,
    })
}

/// Orientation of `p` relative to the directed line `a -> b` in 2-D (exact):
/// `Positive` when `p` is to the left.
#[inline]
pub fn orient2(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> Sign {
    let co = |v: [f64; 2]| robust::Coord { x: v[0], y: v[1] };
    let o = robust::orient2d(co(a), co(b), co(p));
    if o > 0.0 {
        Sign::Positive
    } else if o < 0.0 {
        Sign::Negative
    } else {
        Sign::Zero
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::polytope::test_rng as rng;

    /// A point on the grid of step 2^-50 (within 2 of the origin, so that
    /// `2b - a` is exact).
    fn on_grid(x: f64) -> f64 {
        (x * 2f64.powi(50)).round() / 2f64.powi(50)
    }

    #[test]
    fn grid_and_filter_orientation_agree_with_the_adaptive_predicate() {
        let inv = 2f64.powi(50);
        let mut seed = 11;
        let mut zeros = 0;
        let mut filtered = 0;
        for trial in 0..20_000 {
            let mut pt = || [0; 3].map(|_| on_grid(4.0 * rng(&mut seed)));
            let (a, b, c) = (pt(), pt(), pt());
            // Half the trials: p on the plane of a, b, c up to rounding to
            // the grid (nearly coplanar: the adaptive predicate's slow
            // case), a quarter exactly on a grid line through a and b
            // (coplanar), the rest anywhere.
            let p = match trial % 4 {
                0 | 1 => {
                    let (s, t) = (rng(&mut seed), rng(&mut seed));
                    [0, 1, 2].map(|i| on_grid(a[i] + s * (b[i] - a[i]) + t * (c[i] - a[i])))
                }
                2 => [0, 1, 2].map(|i| 2.0 * b[i] - a[i]),
                _ => pt(),
            };
            let exact = orient3(&a, &b, &c, &p);
            let grid = orient3_grid(&a, &b, &c, &p, inv).expect("on the grid");
            assert_eq!(grid, exact, "{a:?} {b:?} {c:?} {p:?}");
            assert_eq!(orient3_on_grid(&a, &b, &c, &p, inv), exact);
            if let Some(s) = orient3_filter(&a, &b, &c, &p) {
                assert_eq!(s, exact);
                filtered += 1;
            }
            zeros += usize::from(exact == Sign::Zero);
            // The same in 2-D on the first two coordinates.
            let (a2, b2, p2) = ([a[0], a[1]], [b[0], b[1]], [p[0], p[1]]);
            let exact2 = orient2(a2, b2, p2);
            assert_eq!(orient2_grid(a2, b2, p2, inv), Some(exact2));
            assert_eq!(orient2_on_grid(a2, b2, p2, inv), exact2);
            if let Some(s) = orient2_filter(a2, b2, p2) {
                assert_eq!(s, exact2);
            }
        }
        // The coplanar quarter is exactly coplanar; the filter decides at
        // least the clear quarter and leaves the coplanar ones to the
        // integers.
        assert!(zeros >= 5000, "{zeros} exact zeros");
        assert!(
            (5000..15_000).contains(&filtered),
            "{filtered} decided by the filter"
        );
    }

    #[test]
    fn wide_determinants_near_the_grid_limit_are_exact() {
        // Coordinates near 2^60 steps: the determinant needs ~186 bits.
        let inv = 1.0;
        let big = 2f64.powi(59);
        let mut seed = 3;
        for _ in 0..5000 {
            let mut pt = || [0; 3].map(|_| (big * 2.0 * rng(&mut seed)).round());
            let (a, b, c, mut p) = (pt(), pt(), pt(), pt());
            if rng(&mut seed) > 0.0 {
                // Nudge p to the plane through a, b, c along z (nearly coplanar).
                let n = [
                    (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]),
                    (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]),
                    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]),
                ];
                if n[2].abs() > 1e-3 * (n[0].abs() + n[1].abs()) {
                    let z = a[2] - (n[0] * (p[0] - a[0]) + n[1] * (p[1] - a[1])) / n[2];
                    if z.abs() < big {
                        p[2] = z.round();
                    }
                }
            }
            assert_eq!(
                orient3_grid(&a, &b, &c, &p, inv),
                Some(orient3(&a, &b, &c, &p)),
                "{a:?} {b:?} {c:?} {p:?}"
            );
        }
    }

    #[test]
    fn off_grid_or_out_of_range_points_are_refused() {
        let inv = 2f64.powi(50);
        let (a, b, c) = ([0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert_eq!(orient3_grid(&a, &b, &c, &[0.1, 0.2, 1e-17], inv), None);
        assert_eq!(
            orient3_grid(&a, &b, &c, &[2f64.powi(11), 0.0, 1.0], inv),
            None
        );
        // ... and the combined test still answers exactly.
        assert_eq!(
            orient3_on_grid(&a, &b, &c, &[0.1, 0.2, 1e-300], inv),
            Sign::Positive
        );
        assert_eq!(
            orient3_on_grid(&a, &b, &c, &[0.1, 0.2, -1e-300], inv),
            Sign::Negative
        );
    }
}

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

//! Number types the polytope algorithms run on: `f64` (fast, with a
//! tolerance) and exact rationals (`BigRational`, slow, never wrong).
//!
//! The algorithms are generic over [`Field`], so the exact cross-check is a
//! change of type, not a second implementation. Sign decisions are not made
//! here but in [`super::predicates`].

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, ToPrimitive, Zero};

/// An ordered field the engine can compute in.
pub trait Field: Clone + std::fmt::Debug + PartialEq {
    /// Whether arithmetic is exact (then tolerances are ignored).
    const EXACT: bool;
    /// 0.
    fn zero() -> Self;
    /// 1.
    fn one() -> Self;
    /// The value of a finite `f64`, exactly for exact fields.
    fn from_f64(x: f64) -> Self;
    /// The nearest `f64`.
    fn to_f64(&self) -> f64;
    /// `self + o`.
    fn add(&self, o: &Self) -> Self;
    /// `self - o`.
    fn sub(&self, o: &Self) -> Self;
    /// `self * o`.
    fn mul(&self, o: &Self) -> Self;
    /// `self / o` (`o` non-zero).
    fn div(&self, o: &Self) -> Self;
    /// `-self`.
    fn neg(&self) -> Self;
    /// `|self|` as an `f64` (for pivot choice and scaling).
    fn magnitude(&self) -> f64;
    /// Exact sign for exact fields; for `f64`, the sign of the value.
    fn signum_raw(&self) -> i8;
    /// Rescale a ray (a vector known only up to a positive factor) to keep
    /// its numbers tame: unit length for `f64`, primitive integers for
    /// rationals.
    fn normalize_ray(v: &mut [Self]);
    /// `a . b`. The default sums in order; `f64` keeps partial sums (one
    /// running sum makes every product wait for the previous add).
    fn dot(a: &[Self], b: &[Self]) -> Self {
        let mut s = Self::zero();
        for (x, y) in a.iter().zip(b) {
            s = s.add(&x.mul(y));
        }
        s
    }
}

impl Field for f64 {
    const EXACT: bool = false;
    #[inline]
    fn zero() -> Self {
        0.0
    }
    #[inline]
    fn one() -> Self {
        1.0
    }
    #[inline]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline]
    fn to_f64(&self) -> f64 {
        *self
    }
    #[inline]
    fn add(&self, o: &Self) -> Self {
        self + o
    }
    #[inline]
    fn sub(&self, o: &Self) -> Self {
        self - o
    }
    #[inline]
    fn mul(&self, o: &Self) -> Self {
        self * o
    }
    #[inline]
    fn div(&self, o: &Self) -> Self {
        self / o
    }
    #[inline]
    fn neg(&self) -> Self {
        -self
    }
    #[inline]
    fn magnitude(&self) -> f64 {
        self.abs()
    }
    #[inline]
    fn signum_raw(&self) -> i8 {
        if *self > 0.0 {
            1
        } else if *self < 0.0 {
            -1
        } else {
            0
        }
    }
    #[inline]
    fn normalize_ray(v: &mut [Self]) {
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n > 0.0 {
            // One division, then products (a division per entry costs
            // several times a product).
            let inv = 1.0 / n;
            for x in v.iter_mut() {
                *x *= inv;
            }
        }
    }
    #[inline]
    fn dot(a: &[f64], b: &[f64]) -> f64 {
        if a.len() >= 8 {
            return dot_slices(a, b);
        }
        let mut s = [0.0f64; 2];
        for (j, (x, y)) in a.iter().zip(b).enumerate() {
            s[j & 1] += x * y;
        }
        s[0] + s[1]
    }
}

impl Field for BigRational {
    const EXACT: bool = true;
    fn zero() -> Self {
        Zero::zero()
    }
    fn one() -> Self {
        One::one()
    }
    fn from_f64(x: f64) -> Self {
        // Every finite f64 is a dyadic rational; from_float is exact.
        BigRational::from_float(x).unwrap_or_else(Zero::zero)
    }
    fn to_f64(&self) -> f64 {
        ToPrimitive::to_f64(self).unwrap_or(f64::NAN)
    }
    // The exact paths keep rays and rows as primitive integer vectors (see
    // `normalize_ray`), so most operands are integers: those skip the gcds
    // that a rational operation reduces by (most of an exact enumeration's
    // time went into them).
    fn add(&self, o: &Self) -> Self {
        if self.is_integer() && o.is_integer() {
            return BigRational::from_integer(self.numer() + o.numer());
        }
        self + o
    }
    fn sub(&self, o: &Self) -> Self {
        if self.is_integer() && o.is_integer() {
            return BigRational::from_integer(self.numer() - o.numer());
        }
        self - o
    }
    fn mul(&self, o: &Self) -> Self {
        if self.is_integer() && o.is_integer() {
            return BigRational::from_integer(self.numer() * o.numer());
        }
        self * o
    }
    fn div(&self, o: &Self) -> Self {
        self / o
    }
    fn neg(&self) -> Self {
        -self
    }
    fn magnitude(&self) -> f64 {
        Field::to_f64(&self.abs())
    }
    fn signum_raw(&self) -> i8 {
        if self.is_positive() {
            1
        } else if self.is_negative() {
            -1
        } else {
            0
        }
    }
    fn normalize_ray(v: &mut [Self]) {
        // Multiply by the lcm of the denominators, divide by the gcd of the
        // numerators: the primitive integer vector on the same ray.
        use num_integer::Integer;
        let mut lcm = BigInt::one();
        for x in v.iter() {
            lcm = lcm.lcm(x.denom());
        }
        let ints: Vec<BigInt> = v.iter().map(|x| x.numer() * (&lcm / x.denom())).collect();
        let mut g = BigInt::zero();
        for x in &ints {
            g = g.gcd(x);
        }
        if g.is_zero() {
            return;
        }
        for (x, i) in v.iter_mut().zip(ints) {
            *x = BigRational::from_integer(i / &g);
        }
    }
}

/// `a . b` in `f64`: the kernel of [`super::linalg::dot`] and of `f64`'s
/// [`Field::dot`], here so that the field depends on no other module.
#[inline]
pub fn dot_slices(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 8 {
        return a.iter().zip(b).map(|(x, y)| x * y).sum();
    }
    // Four partial sums: one running sum is a chain of dependent adds
    // (the latency of each), which made the 12-D Gram-Schmidt loops slow.
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for j in 0..4 {
            s[j] += x[j] * y[j];
        }
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

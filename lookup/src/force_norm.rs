//! The force norm of the bounded query's relative pull
//! ([`crate::Table::margin_bounded`]): the largest component of the force
//! along 26 directions, the axes, the face diagonals and the space
//! diagonals of a cube ([`DIRECTIONS`]).
//!
//! The blend's error that grows with the force comes from the corners'
//! facets turning, `|dn . f| <= |dn| |f|_2`, which does not prefer any
//! axis. The 1-norm earlier tables used is up to `sqrt 3` times the
//! Euclidean length along a diagonal, so a bound calibrated on the worst
//! direction pulled diagonal forces too far. This norm stays within 12%
//! of the Euclidean length in every direction (0.887 of it at the worst,
//! the cosine of the largest angle to the nearest direction) and, being
//! a maximum of linear functions, keeps the pulled blend concave in the
//! force and the calibration's programs linear (one row per direction).

/// `1 / sqrt 3`.
const INV_SQRT3: f64 = 0.577_350_269_189_625_8;

/// `1 / sqrt 2`.
const INV_SQRT2: f64 = core::f64::consts::FRAC_1_SQRT_2;

/// The norm's 26 unit directions: `(+-1, 0, 0)` and the permutations,
/// `(+-1, +-1, 0) / sqrt 2` and the permutations, `(+-1, +-1, +-1) /
/// sqrt 3`. [`force_norm`] is the largest `d . f` over them.
#[allow(
    clippy::indexing_slicing,
    reason = "evaluated at compile time: an index out of range fails the build, not a query"
)]
pub const DIRECTIONS: [[f64; 3]; 26] = {
    let mut d = [[0.0; 3]; 26];
    let mut n = 0;
    // Every nonzero (a, b, c) in {-1, 0, 1}^3, scaled to unit length.
    let mut i = 0;
    while i < 27 {
        let v = [
            (i % 3) as f64 - 1.0,
            ((i / 3) % 3) as f64 - 1.0,
            (i / 9) as f64 - 1.0,
        ];
        let nonzero = (v[0] != 0.0) as usize + (v[1] != 0.0) as usize + (v[2] != 0.0) as usize;
        let s = match nonzero {
            1 => 1.0,
            2 => INV_SQRT2,
            _ => INV_SQRT3,
        };
        if nonzero > 0 {
            d[n] = [v[0] * s, v[1] * s, v[2] * s];
            n += 1;
        }
        i += 1;
    }
    d
};

/// The force norm (N): `max_d d . f` over [`DIRECTIONS`], computed from
/// the sorted magnitudes `a >= b >= c` as `max(a, (a + b) / sqrt 2,
/// (a + b + c) / sqrt 3)`. Between 0.886 and 1 times `|f|_2`.
pub fn force_norm(f: &[f64; 3]) -> f64 {
    let [mut a, mut b, mut c] = [abs(f[0]), abs(f[1]), abs(f[2])];
    // Three compare-and-swaps sort them, largest first.
    if a < b {
        (a, b) = (b, a);
    }
    if b < c {
        (b, c) = (c, b);
    }
    if a < b {
        (a, b) = (b, a);
    }
    let two = (a + b) * INV_SQRT2;
    let three = (a + b + c) * INV_SQRT3;
    let m = if a > two { a } else { two };
    if m > three { m } else { three }
}

/// `|x|` (core has no `f64::abs` without std).
fn abs(x: f64) -> f64 {
    if x < 0.0 { -x } else { x }
}

#[cfg(test)]
#[allow(clippy::indexing_slicing, reason = "tests")]
mod tests {
    use super::*;

    /// The sorted form is the largest projection on the directions, every
    /// direction is a unit vector, and the norm stays within its stated
    /// band of the Euclidean length.
    #[test]
    fn force_norm_is_the_largest_projection_on_the_directions() {
        for d in DIRECTIONS {
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            assert!((len - 1.0).abs() < 1e-15, "{d:?}");
        }
        let mut s = 7u64;
        let mut unit = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut lowest = f64::INFINITY;
        for _ in 0..20000 {
            let f = [
                200.0 * unit() - 100.0,
                200.0 * unit() - 100.0,
                200.0 * unit() - 100.0,
            ];
            let max = DIRECTIONS
                .iter()
                .map(|d| d[0] * f[0] + d[1] * f[1] + d[2] * f[2])
                .fold(f64::NEG_INFINITY, f64::max);
            let n = force_norm(&f);
            assert!((n - max).abs() < 1e-12 * (1.0 + max), "{f:?}: {n} {max}");
            let e = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            assert!(n <= e * (1.0 + 1e-15), "{f:?}");
            lowest = lowest.min(n / e);
        }
        assert!((0.8866..0.9).contains(&lowest), "{lowest}");
        assert_eq!(force_norm(&[0.0, 0.0, 0.0]), 0.0);
        assert_eq!(force_norm(&[0.0, -3.0, 0.0]), 3.0);
        assert!((force_norm(&[1.0, -1.0, 1.0]) - 3f64.sqrt()).abs() < 1e-15);
    }
}

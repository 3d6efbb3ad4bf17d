//! The independent LP of the library (`solver::verify`, Clarabel) as the
//! tests' cross-check: the support function of an H-polytope.

use ffp::polytope::HRep;
use ffp::solver::verify::{LpAnswer, lp_support};

/// `Some(max u . x)` over `h`, `None` when the LP is infeasible.
pub fn support(h: &HRep, u: &[f64]) -> Option<f64> {
    match lp_support(h, u).expect("the LP solver answers") {
        LpAnswer::Optimal(v) => Some(v),
        LpAnswer::Infeasible => None,
    }
}

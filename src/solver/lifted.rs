//! The lifted route: the polytope in `(f, lambda_i)` with the six
//! equilibrium equalities, projected onto `f`.
//!
//! [`solve_dd`] enumerates the lift's vertices by the double description
//! method (the equalities make the 12-D lift a 6-D problem for three stance
//! legs), projects them and takes their hull. It is exact (with the engine's
//! checks and exact fallback) but enumerates every vertex of the lift.

use super::problem::Problem;
use crate::polytope::{Polytope, PolytopeError, clean, convert, ops};
use crate::tolerance::Tolerances;

/// The FFP by vertex enumeration of the lift, merged for reporting.
pub fn solve_dd(problem: &Problem, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    let lift = convert::h_to_v(&problem.lifted_hrep(), tol)?;
    if lift.is_empty() {
        return Ok(Polytope::empty(3));
    }
    let p = ops::project_vertices(&lift.v, &[0, 1, 2], tol)?;
    Ok(clean::merge_close(p, tol))
}

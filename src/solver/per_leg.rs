//! The per-leg route of the paper (eqs. 17-19): each stance leg's feasible
//! contact force polytope `FCP_i` (torque box through `J_i^T`, gravity
//! torques included, intersected with the friction pyramid), their Minkowski
//! sum in wrench space `W = ⊕ G_i FCP_i` with `G_i lambda = (lambda, p_i x lambda)`,
//! and the FFP as the preimage `{f in FCP_0 : G_0 f - w_g in W}` with
//! `w_g = (m g, c x m g)`. The 6-D sum of two legs is flat (rank 5): its
//! affine hull becomes an equality on `f`.
//!
//! The sum's facets come from [`crate::polytope::minkowski_h`] (face tuples,
//! no 6-D hull), so the route is independent of the lifted ones: it shares
//! only the problem data and the 3-D H -> V at the end.

use nalgebra::{DMatrix, Vector3};

use super::problem::Problem;
use crate::polytope::minkowski_h::minkowski_images_h;
use crate::polytope::{HRep, Polytope, PolytopeError, clean, convert};
use crate::tolerance::Tolerances;

/// `G = [I; [p]x]` (6 x 3): the wrench of a force applied at `p`.
fn wrench_map(p: &Vector3<f64>) -> DMatrix<f64> {
    DMatrix::from_row_slice(
        6,
        3,
        &[
            1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, -p.z, p.y, p.z, 0.0, -p.x, -p.y, p.x,
            0.0,
        ],
    )
}

/// The FFP by the per-leg route, merged for reporting.
pub fn solve_per_leg(problem: &Problem, tol: &Tolerances) -> Result<Polytope, PolytopeError> {
    let mut fcps = Vec::with_capacity(problem.stance.len());
    let mut maps = Vec::with_capacity(problem.stance.len());
    for s in &problem.stance {
        let mut h = HRep::new(3);
        for (a, b) in s.fcp_rows(problem.pyramid_faces) {
            h.push(a.as_slice(), b);
        }
        let p = convert::h_to_v(&h, tol)?;
        if p.is_empty() {
            return Ok(Polytope::empty(3));
        }
        fcps.push(p);
        maps.push(wrench_map(&s.p));
    }
    let parts: Vec<(&Polytope, &DMatrix<f64>)> = fcps.iter().zip(&maps).collect();
    let w = minkowski_images_h(&parts, tol)?;
    let weight = problem.weight();
    let wg = [weight, problem.com.cross(&weight)];
    let p0 = problem.manip.p;
    let mut h = HRep::new(3);
    for (a, b) in problem.manip_rows() {
        h.push(a.as_slice(), b);
    }
    // u . (G_0 f - w_g) <= b  <=>  (u_f + u_m x p_0) . f <= b + u . w_g.
    let pull = |u: &[f64]| {
        let (uf, um) = (
            Vector3::new(u[0], u[1], u[2]),
            Vector3::new(u[3], u[4], u[5]),
        );
        (uf + um.cross(&p0), uf.dot(&wg[0]) + um.dot(&wg[1]))
    };
    // A facet of W whose normal u is orthogonal to the image of G_0 (when
    // the CoM lies on a support edge, a moment about that edge) pulls back
    // to a = 0 up to rounding: a condition on gravity alone, not on f. Left
    // in with a rounding-noise normal, its offset b / |a| would be ~1e16
    // times the others' and swamp the enumeration's scale (it then found
    // a single point). Decided here, where |u| = 1 gives the scale of a.
    let zero_row = tol.rank * (1.0 + p0.norm());
    let slack = |b: f64, shift: f64| tol.feasibility * (1.0 + b.abs() + shift.abs());
    for (u, b) in w.rows() {
        let (a, shift) = pull(u);
        if a.norm() <= zero_row {
            if b + shift < -slack(b, shift) {
                return Ok(Polytope::empty(3));
            }
            continue;
        }
        h.push(a.as_slice(), b + shift);
    }
    for (e, c) in w.eq_rows() {
        let (a, shift) = pull(e);
        if a.norm() <= zero_row {
            if (c + shift).abs() > slack(c, shift) {
                return Ok(Polytope::empty(3));
            }
            continue;
        }
        h.push_eq(a.as_slice(), c + shift);
    }
    let p = clean::merge_close(convert::h_to_v(&h, tol)?, tol);
    certify(problem, &p)?;
    Ok(p)
}

/// The route's own check, by an LP over the lift that shares no code with
/// it (Clarabel, see [`super::verify`]): the 3-D H -> V is checked by the
/// engine, but a facet the Minkowski-sum enumeration missed would leave a
/// polytope too large with every one of those checks passed. So every
/// vertex (pulled 1e-6 of the way to the centre) must be a feasible force,
/// and every facet's offset the LP's support value along its normal
/// (1e-6 relative of max(1 N, value)). An LP that gives up certifies
/// nothing and refuses nothing.
pub fn certify(problem: &Problem, p: &Polytope) -> Result<(), PolytopeError> {
    use super::verify::{LpAnswer, lp_support};
    let lift = problem.lifted_hrep();
    let d = lift.dim();
    if p.is_empty() {
        return match lp_support(&lift, &vec![0.0; d]) {
            Some(LpAnswer::Optimal(_)) => Err(PolytopeError::Numerical(
                "per-leg: empty, but the LP over the lift finds a feasible force".into(),
            )),
            _ => Ok(()),
        };
    }
    for (a, b) in p.h.rows() {
        let mut c = vec![0.0; d];
        c[..3].copy_from_slice(a);
        if let Some(LpAnswer::Optimal(v)) = lp_support(&lift, &c)
            && (v - b).abs() > 1e-6 * v.abs().max(1.0)
        {
            return Err(PolytopeError::Numerical(format!(
                "per-leg: facet {a:?} . f <= {b}, the LP over the lift says {v}"
            )));
        }
    }
    let n = p.n_vertices() as f64;
    let mut centre = [0.0; 3];
    for x in p.v.points() {
        for k in 0..3 {
            centre[k] += x[k] / n;
        }
    }
    for x in p.v.points() {
        let mut h = lift.clone();
        for k in 0..3 {
            let mut e = vec![0.0; d];
            e[k] = 1.0;
            h.push_eq(&e, x[k] + 1e-6 * (centre[k] - x[k]));
        }
        if let Some(LpAnswer::Infeasible) = lp_support(&h, &vec![0.0; d]) {
            return Err(PolytopeError::Numerical(format!(
                "per-leg: the vertex {x:?} is no feasible force by the LP over the lift"
            )));
        }
    }
    Ok(())
}

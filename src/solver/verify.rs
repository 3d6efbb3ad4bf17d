//! `--verify`: an FFP checked against an independent LP (Clarabel, an
//! interior-point solver that shares no code with the engine): support
//! values along every facet normal and along random directions, and
//! membership of points just inside and just outside every facet.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::{Problem, Solution, SolveStatus};
use crate::polytope::HRep;

/// What an LP says about `max u . x` over an H-polytope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LpAnswer {
    /// The optimum.
    Optimal(f64),
    /// The polytope is empty.
    Infeasible,
}

/// `max u . x` over `{A x <= b, E x = e}` by Clarabel. `None` if the solver
/// gives up (neither optimal nor infeasible).
pub fn lp_support(h: &HRep, u: &[f64]) -> Option<LpAnswer> {
    let d = h.dim();
    let mut rows: Vec<Vec<f64>> = h.eq_rows().map(|(a, _)| a.to_vec()).collect();
    rows.extend(h.rows().map(|(a, _)| a.to_vec()));
    let mut b: Vec<f64> = h.eq_rows().map(|(_, f)| f).collect();
    b.extend(h.rows().map(|(_, f)| f));
    let a = CscMatrix::from(rows.iter().map(|r| r.iter()));
    let p = CscMatrix::<f64>::zeros((d, d));
    let q: Vec<f64> = u.iter().map(|x| -x).collect();
    let mut cones = Vec::new();
    if h.n_eq() > 0 {
        cones.push(SupportedConeT::ZeroConeT(h.n_eq()));
    }
    cones.push(SupportedConeT::NonnegativeConeT(h.len()));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-11)
        .build()
        .ok()?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Some(LpAnswer::Optimal(-solver.solution.obj_val))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Some(LpAnswer::Infeasible)
        }
        _ => None,
    }
}

/// The outcome of a verification.
#[derive(Debug, Clone, Default)]
pub struct Verification {
    /// Support values compared.
    pub supports: usize,
    /// Largest relative support error (of max(1 N, value)).
    pub worst_support: f64,
    /// Membership tests made (points inside and outside facets).
    pub memberships: usize,
    /// What failed, if anything.
    pub failures: Vec<String>,
}

/// Check `s` against LPs over the lifted polytope of `problem`, with
/// `random` extra directions (seeded, repeatable).
pub fn against_lp(problem: &Problem, s: &Solution, random: usize) -> Verification {
    let lift = problem.lifted_hrep();
    let d = lift.dim();
    let mut out = Verification::default();
    let lifted = |u: &[f64; 3]| {
        let mut c = vec![0.0; d];
        c[..3].copy_from_slice(u);
        c
    };
    if s.status == SolveStatus::Empty {
        match lp_support(&lift, &lifted(&[0.0, 0.0, 1.0])) {
            Some(LpAnswer::Infeasible) => {}
            other => out
                .failures
                .push(format!("empty, but the LP says {other:?}")),
        }
        out.supports = 1;
        return out;
    }
    let p = &s.polytope;
    let mut dirs: Vec<[f64; 3]> = p.h.rows().map(|(a, _)| [a[0], a[1], a[2]]).collect();
    let mut seed = 0x5eed_u64;
    for _ in 0..random {
        let mut v = [0.0; 3];
        for x in v.iter_mut() {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            *x = ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0;
        }
        dirs.push(v);
    }
    for u in &dirs {
        let mine = p.support(u);
        match lp_support(&lift, &lifted(u)) {
            Some(LpAnswer::Optimal(v)) => {
                let err = (mine - v).abs() / v.abs().max(1.0);
                out.worst_support = out.worst_support.max(err);
                if err > 1e-6 {
                    out.failures
                        .push(format!("support along {u:?}: {mine} vs LP {v}"));
                }
            }
            other => out
                .failures
                .push(format!("support along {u:?}: LP says {other:?}")),
        }
        out.supports += 1;
    }
    // Membership just inside and outside each facet (at its vertices' centroid).
    let delta = 1e-4 * p.scale();
    for f in 0..p.n_facets() {
        let vs = p.facet_vertices(f);
        if vs.is_empty() {
            continue;
        }
        let mut c = [0.0; 3];
        for &v in &vs {
            for (k, ck) in c.iter_mut().enumerate() {
                *ck += p.v.point(v)[k] / vs.len() as f64;
            }
        }
        // Pull the centroid a little toward the polytope's centre so that
        // "inside" is inside every other facet too.
        let mut centre = [0.0; 3];
        for x in p.v.points() {
            for k in 0..3 {
                centre[k] += x[k] / p.n_vertices() as f64;
            }
        }
        let a = p.h.normal(f);
        for (sign, want) in [(-1.0, true), (1.0, false)] {
            let mut x = c;
            for k in 0..3 {
                x[k] += sign * delta * a[k] + 1e-3 * (centre[k] - c[k]) * f64::from(want);
            }
            let mut h = lift.clone();
            for k in 0..3 {
                let mut e = vec![0.0; d];
                e[k] = 1.0;
                h.push_eq(&e, x[k]);
            }
            let feasible = matches!(lp_support(&h, &vec![0.0; d]), Some(LpAnswer::Optimal(_)));
            if feasible != want {
                out.failures.push(format!(
                    "facet {f}: the point {x:?} {} the facet is {} by the LP",
                    if want { "inside" } else { "outside" },
                    if feasible { "feasible" } else { "infeasible" }
                ));
            }
            out.memberships += 1;
        }
    }
    out
}

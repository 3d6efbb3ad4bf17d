//! An independent LP (Clarabel, interior point) for cross-checks: the
//! support function of an H-polytope, `max u . x s.t. A x <= b, E x = e`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use ffp::polytope::HRep;

/// `Some(max u . x)` over `h`, `None` when the LP is infeasible.
pub fn support(h: &HRep, u: &[f64]) -> Option<f64> {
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
        .unwrap();
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).unwrap();
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Some(-solver.solution.obj_val),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => None,
        s => panic!("LP status {s:?}"),
    }
}

//! The dense QP against Clarabel (an interior-point solver, the oracle) on
//! random instances of the eq. 16 shape: 1000 feasible ones (optimum and
//! point within 1e-6) and infeasible ones (refused as such).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use ffp_control::qp::{Qp, QpStatus};

/// SplitMix64 in [lo, hi).
struct Rng(u64);
impl Rng {
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// Clarabel's answer: Some(x) when solved, None when infeasible.
fn oracle(n: usize, c: &[f64], a: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    let rows: Vec<&[f64]> = a.chunks_exact(n).collect();
    let am = CscMatrix::from(rows.iter().map(|r| r.iter()));
    let p = CscMatrix::<f64>::identity(n);
    let cones = [SupportedConeT::NonnegativeConeT(b.len())];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
        .unwrap();
    let mut s = DefaultSolver::new(&p, c, &am, b, &cones, settings).unwrap();
    s.solve();
    match s.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Some(s.solution.x.clone()),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => None,
        other => panic!("clarabel: {other:?}"),
    }
}

fn objective(x: &[f64], c: &[f64]) -> f64 {
    x.iter().zip(c).map(|(x, c)| 0.5 * x * x + c * x).sum()
}

/// Random instances: torque-box rows (`lo <= x <= hi`) and random
/// inequality rows through a known feasible point (so feasible), with a
/// random cost; the optimum's objective and point agree with Clarabel's.
#[test]
fn feasible_instances_match_clarabel() {
    let mut rng = Rng(16);
    let mut qp = Qp::new();
    let mut active_total = 0;
    for trial in 0..1000 {
        let n = 3 + (rng.range(0.0, 10.0) as usize);
        let extra = rng.range(0.0, 40.0) as usize;
        let x0: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let mut a = Vec::new();
        let mut b = Vec::new();
        for i in 0..n {
            for s in [1.0, -1.0] {
                let mut r = vec![0.0; n];
                r[i] = s;
                a.extend_from_slice(&r);
                b.push(s * x0[i] + rng.range(0.0, 2.0));
            }
        }
        for _ in 0..extra {
            let r: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let ax: f64 = r.iter().zip(&x0).map(|(p, q)| p * q).sum();
            a.extend_from_slice(&r);
            // Some rows tight at x0 (degenerate), most with slack.
            b.push(
                ax + if rng.range(0.0, 1.0) < 0.2 {
                    0.0
                } else {
                    rng.range(0.0, 1.0)
                },
            );
        }
        let c: Vec<f64> = (0..n).map(|_| rng.range(-5.0, 5.0)).collect();
        let status = qp.solve(n, &c, &a, &b);
        assert_eq!(status, QpStatus::Optimal, "trial {trial}");
        let want = oracle(n, &c, &a, &b).expect("feasible by construction");
        let (fo, fw) = (objective(qp.x(), &c), objective(&want, &c));
        assert!(
            (fo - fw).abs() <= 1e-6 * fw.abs().max(1.0),
            "trial {trial}: {fo} vs {fw}"
        );
        for (x, y) in qp.x().iter().zip(&want) {
            assert!(
                (x - y).abs() <= 1e-5,
                "trial {trial}: {:?} vs {want:?}",
                qp.x()
            );
        }
        // Feasible to the solver's tolerance.
        for (row, bi) in a.chunks_exact(n).zip(&b) {
            let ax: f64 = row.iter().zip(qp.x()).map(|(p, q)| p * q).sum();
            assert!(ax <= bi + 1e-9 * (1.0 + bi.abs()), "trial {trial}");
        }
        active_total += qp.active().len();
    }
    assert!(
        active_total > 1000,
        "the instances exercise the active set: {active_total}"
    );
}

/// Rows that cannot all hold (x_0 >= 1 and x_0 <= -1 among others): refused
/// as infeasible, as Clarabel says, with a finite point.
#[test]
fn infeasible_instances_are_refused() {
    let mut rng = Rng(61);
    let mut qp = Qp::new();
    for trial in 0..200 {
        let n = 2 + (rng.range(0.0, 8.0) as usize);
        let mut a = Vec::new();
        let mut b = Vec::new();
        let mut push = |r: Vec<f64>, bi: f64| {
            a.extend(r);
            b.push(bi);
        };
        let mut r = vec![0.0; n];
        r[0] = -1.0;
        push(r.clone(), -1.0);
        r[0] = 1.0;
        push(r, -1.0);
        for _ in 0..rng.range(0.0, 20.0) as usize {
            let r: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            push(r, rng.range(0.0, 2.0));
        }
        let c: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        assert_eq!(
            qp.solve(n, &c, &a, &b),
            QpStatus::Infeasible,
            "trial {trial}"
        );
        assert!(qp.x().iter().all(|v| v.is_finite()));
        assert!(oracle(n, &c, &a, &b).is_none(), "trial {trial}");
    }
    // Beyond the capacity, or NaN: bad input.
    assert_eq!(
        qp.solve(2, &[0.0, 0.0], &[f64::NAN, 0.0], &[1.0]),
        QpStatus::BadInput
    );
    assert_eq!(qp.solve(100, &[0.0; 100], &[], &[]), QpStatus::BadInput);
}

/// A sequence of slowly moving problems (a controller's cycles): the warm
/// start from the last active set gives the cold solve's optimum (1e-9)
/// in fewer iterations in all.
#[test]
fn warm_start_gives_the_cold_optimum_in_fewer_steps() {
    let mut rng = Rng(400);
    let n = 12;
    let x0: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
    let mut a = Vec::new();
    let mut b = Vec::new();
    for _ in 0..50 {
        let r: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let ax: f64 = r.iter().zip(&x0).map(|(p, q)| p * q).sum();
        a.extend_from_slice(&r);
        b.push(ax + rng.range(0.0, 0.5));
    }
    let mut c: Vec<f64> = (0..n).map(|_| rng.range(-5.0, 5.0)).collect();
    let (mut cold, mut warm) = (Qp::new(), Qp::new());
    let (mut cold_steps, mut warm_steps) = (0, 0);
    for cycle in 0..400 {
        for x in c.iter_mut() {
            *x += rng.range(-0.02, 0.02);
        }
        assert_eq!(cold.solve(n, &c, &a, &b), QpStatus::Optimal);
        assert_eq!(warm.solve_warm(n, &c, &a, &b), QpStatus::Optimal);
        for (x, y) in cold.x().iter().zip(warm.x()) {
            assert!((x - y).abs() <= 1e-9, "cycle {cycle}");
        }
        cold_steps += cold.iterations;
        warm_steps += warm.iterations;
    }
    assert!(
        warm_steps <= cold_steps,
        "warm {warm_steps}, cold {cold_steps}"
    );
}

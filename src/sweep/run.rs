//! The parallel sweep: every cell placed and solved on rayon's pool,
//! the results in index order whatever the thread count.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::place::cell_config;
use super::spec::Spec;
use crate::kinematics::Workspace;
use crate::solver::realtime::{Capacity, Output, Solver, Status};
use crate::solver::{self, Method, SolveStatus};
use crate::table::{CellData, Header};
use crate::tolerance::Tolerances;
use ffp_lookup::CellStatus;

/// The outcome of a sweep.
#[derive(Debug, Clone)]
pub struct SweepResult {
    /// The table header.
    pub header: Header,
    /// Every cell, in index order.
    pub cells: Vec<CellData>,
    /// Cells whose projection failed its checks and was redone by vertex
    /// enumeration (right either way; counted so a broken fast path shows).
    pub fallbacks: usize,
}

/// Sweep every cell (in parallel on rayon's pool; the order of the result
/// does not depend on it). `progress` is called with the number of cells
/// done, from worker threads.
pub fn run(spec: &Spec, tol: &Tolerances, progress: &(dyn Fn(usize) + Sync)) -> SweepResult {
    let fallbacks = AtomicUsize::new(0);
    let cells = run_cells(spec, tol, 0..spec.n_cells() as u64, progress, &fallbacks);
    SweepResult {
        header: spec.header(),
        cells,
        fallbacks: fallbacks.into_inner(),
    }
}

/// A sweep worker's state: the real-time solver (the CLI's and the
/// controller's code path, its buffers reused cell to cell), its output
/// and a kinematics workspace. Cold solves: a warm start's polytope is the
/// cold one's within tolerance but not to the bit, and which cells a
/// worker saw before depends on the thread count; the table's bytes must
/// not.
pub(crate) fn cold_worker(
    model: &crate::robot::Model,
    tol: &Tolerances,
) -> (Workspace, Solver, Output) {
    let mut rt = Solver::with_tolerances(model, Capacity::default(), *tol);
    rt.set_warm_start(false);
    let out = Output::new(rt.capacity());
    (Workspace::new(model), rt, out)
}

/// Sweep the cells `range` (index order, first axis slowest), in parallel;
/// `fallbacks` counts the solves whose projection fell back (see
/// [`SweepResult::fallbacks`]).
pub fn run_cells(
    spec: &Spec,
    tol: &Tolerances,
    range: std::ops::Range<u64>,
    progress: &(dyn Fn(usize) + Sync),
    fallbacks: &AtomicUsize,
) -> Vec<CellData> {
    let model = &spec.model;
    let (ground, foot0) = spec.nominal_points();
    let done = AtomicUsize::new(0);
    range
        .into_par_iter()
        .map_init(
            || cold_worker(model, tol),
            |(ws, rt, out), i| {
                let key = spec.key(i as usize);
                let cell = match cell_config(spec, ws, &key, &ground, &foot0) {
                    None => CellData::without_polytope(CellStatus::Unreachable),
                    Some(cfg) => {
                        let status = rt.solve(&cfg, out);
                        if out.fallback {
                            fallbacks.fetch_add(1, Ordering::Relaxed);
                        }
                        match status {
                            Status::Ok => CellData::from_polytope(SolveStatus::Ok, &out.polytope),
                            Status::Degenerate => {
                                CellData::from_polytope(SolveStatus::Degenerate, &out.polytope)
                            }
                            Status::Empty => CellData::without_polytope(CellStatus::Empty),
                            // Larger than the default capacity (pyramids of
                            // many faces): the same solve on growing buffers.
                            Status::Overflow => {
                                match solver::solve(model, ws, &cfg, Method::Lifted, tol) {
                                    Ok(s) => {
                                        if s.fallback.is_some() {
                                            fallbacks.fetch_add(1, Ordering::Relaxed);
                                        }
                                        CellData::from_solution(&s)
                                    }
                                    Err(e) => CellData::failed(&e.to_string()),
                                }
                            }
                            // A solve whose result fails its checks is not a
                            // polytope: the cell says so, with the reason.
                            Status::Failed => CellData::failed(
                                &rt.error().map(|e| e.to_string()).unwrap_or_default(),
                            ),
                        }
                    }
                };
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(n);
                cell
            },
        )
        .collect()
}

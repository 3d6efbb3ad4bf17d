//! The parallel sweep: every cell placed and solved on rayon's pool,
//! the results in index order whatever the thread count.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::place::cell_config;
use super::spec::Spec;
use crate::kinematics::Workspace;
use crate::solver::{self, Method};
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
            || Workspace::new(model),
            |ws, i| {
                let key = spec.key(i as usize);
                let cell = match cell_config(spec, ws, &key, &ground, &foot0) {
                    None => CellData::without_polytope(CellStatus::Unreachable),
                    Some(cfg) => match solver::solve(model, ws, &cfg, Method::Lifted, tol) {
                        Ok(s) => {
                            if s.fallback.is_some() {
                                fallbacks.fetch_add(1, Ordering::Relaxed);
                            }
                            CellData::from_solution(&s)
                        }
                        // A solve whose result fails its checks is not a
                        // polytope: the cell says so, with the reason.
                        Err(e) => CellData::failed(&e.to_string()),
                    },
                };
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(n);
                cell
            },
        )
        .collect()
}

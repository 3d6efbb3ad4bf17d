//! A table against exact solves: error rates of its queries at random
//! off-grid keys (`ffp check`).

use super::place::cell_config;
use super::spec::Spec;
use crate::kinematics::Workspace;
use crate::solver::{self, Method};
use crate::tolerance::Tolerances;

/// Error rates of a table against exact solves at random off-grid keys.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CheckReport {
    /// Keys sampled (reachable ones).
    pub keys: usize,
    /// Forces tested (per mode and shrink).
    pub forces: usize,
    /// Per mode ("nearest", "simplex", "interpolated", "blend", "bounded")
    /// and shrink (1.0, 0.8).
    pub rates: Vec<Rate>,
    /// Per mode.
    pub margin_errors: Vec<MarginError>,
}

/// One query mode's wrong answers at one shrink.
#[derive(Debug, Clone, PartialEq)]
pub struct Rate {
    /// The query: "nearest", "simplex", "interpolated", "blend" (the
    /// barycentric estimate, not a bound) or "bounded" (the blend minus
    /// its calibrated error bound).
    pub mode: String,
    /// The shrink `s` of "inside s * FFP".
    pub shrink: f64,
    /// Forces the table called inside that are outside the exact FFP.
    pub false_feasible: usize,
    /// Forces the table called outside that are inside the exact s * FFP.
    pub false_infeasible: usize,
}

/// One query mode's margin errors.
#[derive(Debug, Clone, PartialEq)]
pub struct MarginError {
    /// The query: "nearest", "simplex", "interpolated", "blend" or
    /// "bounded" (see [`Rate::mode`]).
    pub mode: String,
    /// Worst |table margin - exact margin| (N).
    pub worst: f64,
    /// Worst |table margin - exact margin| among the forces inside the
    /// exact FFP (N; 0 when there were none): where a margin is headroom.
    pub worst_inside: f64,
    /// Worst optimism: the largest `table margin - exact margin` (N; <= 0
    /// means the mode never overstated the margin).
    pub optimism: f64,
    /// Worst optimism among the answers that are not negative, the ones
    /// that call a force feasible (N; `-inf` when there were none): what a
    /// conservative query promises is that this stays <= 0. The bounded
    /// query's negative answers estimate how far outside a force is and
    /// may overstate that; this separates the two.
    pub optimism_feasible: f64,
    /// Where the worst |error| was: the key (axis order; empty when the
    /// mode never answered), the force (N), the exact margin and the
    /// table's (N), so that the case can be looked at again.
    pub key: Vec<f64>,
    /// The force of the worst |error| (N).
    pub force: [f64; 3],
    /// The exact margin there (N).
    pub exact: f64,
    /// The table's margin there (N).
    pub table: f64,
}

/// Compare `table` (made from `spec`) with exact solves: `samples` random
/// keys inside the grid, at each 8 forces along random directions between
/// 0.5 and 1.5 times the exact largest force there.
pub fn check(
    spec: &Spec,
    table: &ffp_lookup::Table<'_>,
    samples: usize,
    tol: &Tolerances,
) -> CheckReport {
    check_seeded(spec, table, samples, DEFAULT_SEED, tol)
}

/// The seed of [`check`]'s keys and forces.
pub const DEFAULT_SEED: u64 = 0x0ff5_eed5;

/// [`check`] with another seed of the random keys and forces.
pub fn check_seeded(
    spec: &Spec,
    table: &ffp_lookup::Table<'_>,
    samples: usize,
    seed: u64,
    tol: &Tolerances,
) -> CheckReport {
    let model = &spec.model;
    let mut ws = Workspace::new(model);
    let (ground, foot0) = spec.nominal_points();
    let mut seed = seed;
    let mut unit = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let shrinks = [1.0, 0.8];
    let modes = ["nearest", "simplex", "interpolated", "blend", "bounded"];
    let mut counts = [[0usize; 2]; 10]; // (mode, shrink) x (false feasible, false infeasible)
    let mut report = CheckReport {
        margin_errors: modes
            .iter()
            .map(|mode| MarginError {
                mode: mode.to_string(),
                worst: 0.0,
                worst_inside: 0.0,
                optimism: f64::NEG_INFINITY,
                optimism_feasible: f64::NEG_INFINITY,
                key: Vec::new(),
                force: [0.0; 3],
                exact: 0.0,
                table: 0.0,
            })
            .collect(),
        ..CheckReport::default()
    };
    let mut attempts = 0;
    while report.keys < samples && attempts < samples * 20 {
        attempts += 1;
        let key: Vec<f64> = spec
            .axes
            .iter()
            .map(|a| a.lo + (a.hi - a.lo) * unit())
            .collect();
        let Some(cfg) = cell_config(spec, &mut ws, &key, &ground, &foot0) else {
            continue;
        };
        let Ok(s) = solver::solve(model, &mut ws, &cfg, Method::Lifted, tol) else {
            continue;
        };
        if s.status != solver::SolveStatus::Ok {
            continue;
        }
        report.keys += 1;
        for _ in 0..8 {
            let mut u = [unit() * 2.0 - 1.0, unit() * 2.0 - 1.0, unit() * 2.0 - 1.0];
            let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt().max(1e-12);
            u.iter_mut().for_each(|x| *x /= n);
            let Some(tmax) = solver::report::ray_max(&s.polytope, &u, s.slack()) else {
                continue;
            };
            let alpha = 0.5 + unit();
            let f = [
                alpha * tmax * u[0],
                alpha * tmax * u[1],
                alpha * tmax * u[2],
            ];
            let exact_margin = s
                .polytope
                .h
                .rows()
                .map(|(a, b)| b - crate::polytope::linalg::dot(a, &f))
                .fold(f64::INFINITY, f64::min);
            report.forces += 1;
            let answers = [
                table.margin(&key, &f),
                table.margin_simplex(&key, &f),
                table.margin_interpolated(&key, &f),
                table.margin_blend(&key, &f),
                table.margin_bounded(&key, &f),
            ];
            for (e, a) in report.margin_errors.iter_mut().zip(answers) {
                if let Ok(m) = a {
                    let d = m.value - exact_margin;
                    if d.abs() > e.worst || e.key.is_empty() {
                        e.worst = d.abs();
                        e.key.clone_from(&key);
                        (e.force, e.exact, e.table) = (f, exact_margin, m.value);
                    }
                    e.optimism = e.optimism.max(d);
                    if exact_margin >= 0.0 {
                        e.worst_inside = e.worst_inside.max(d.abs());
                    }
                    if m.value >= 0.0 {
                        e.optimism_feasible = e.optimism_feasible.max(d);
                    }
                }
            }
            let (cell_index, _) = table.nearest(&key).unwrap_or((0, true));
            for mi in 0..modes.len() {
                for (si, &sh) in shrinks.iter().enumerate() {
                    // The table's "inside shrink * FFP" against the exact set.
                    let table_in = if mi == 0 {
                        table
                            .cell(cell_index)
                            .and_then(|c| c.contains(&f, sh).ok())
                            .unwrap_or(false)
                    } else {
                        // Inside every visited corner's shrunk polytope.
                        let scaled = [f[0] / sh, f[1] / sh, f[2] / sh];
                        let a = match mi {
                            1 => table.margin_simplex(&key, &scaled),
                            2 => table.margin_interpolated(&key, &scaled),
                            3 => table.margin_blend(&key, &scaled),
                            // A box without a bound refuses (an error).
                            _ => table.margin_bounded(&key, &scaled),
                        };
                        a.map(|a| a.value >= 0.0).unwrap_or(false)
                    };
                    if table_in && alpha > 1.0 {
                        counts[mi * 2 + si][0] += 1;
                    }
                    if !table_in && alpha <= sh {
                        counts[mi * 2 + si][1] += 1;
                    }
                }
            }
        }
    }
    for (mi, mode) in modes.iter().enumerate() {
        for (si, &sh) in shrinks.iter().enumerate() {
            let [ff, fi] = counts[mi * 2 + si];
            report.rates.push(Rate {
                mode: mode.to_string(),
                shrink: sh,
                false_feasible: ff,
                false_infeasible: fi,
            });
        }
    }
    report
}

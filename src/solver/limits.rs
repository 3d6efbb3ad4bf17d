//! What caps the force along a direction: the binding constraints of the
//! support LP, named by leg, joint and friction face.
//!
//! A facet `a . f <= b` of the FFP is the optimum of `max a . f` over the
//! lift. LP duality names its cause exactly: the optimum's multipliers are
//! non-negative weights on a few rows whose weighted sum reads
//! `a . f <= b`. Those are the limits a force along `a` meets (a foot that
//! slips, a joint at its torque limit, several faces of one foot's pyramid
//! holding its force down to zero: it unloads). Relaxing limits one at a time
//! (as `teleop::cause` does) guesses at this with several solves; the
//! multipliers give it from one.

use serde::Serialize;

use super::certificate::{self, Conflict};
use super::problem::{ForceRows, Problem};
use crate::polytope::lp::{LpError, Simplex};
use crate::polytope::{PolytopeError, reduce};
use crate::robot::Model;
use crate::tolerance::Tolerances;

/// The limits along one direction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Limits {
    /// `max a . f` over the FFP (N).
    pub support: f64,
    /// The binding rows, weights (the multipliers scaled to sum 1) largest
    /// first. One friction face of a foot is a slip in that face's
    /// direction; several faces of one foot together bound its force
    /// between them, down to its normal force (the foot unloads and the
    /// robot tips) when they surround the normal.
    pub rows: Vec<Conflict>,
}

impl Limits {
    /// The limits in words by leg ("stance leg RH: friction pyramid faces
    /// 0, 1; manipulating leg LF: LF_KFE upper torque limit").
    pub fn describe(&self, model: &Model) -> String {
        certificate::describe_by_leg(&self.rows, model).join("; ")
    }
}

/// The lift's rows in LP coordinates `z`, with keys and the map
/// `f = fmap z + f0`.
struct Rows {
    k: usize,
    normals: Vec<f64>,
    offsets: Vec<f64>,
    keys: Vec<u32>,
    fmap: Vec<f64>,
    f0: [f64; 3],
}

fn rows(problem: &Problem, tol: &Tolerances) -> Result<Option<Rows>, PolytopeError> {
    let (mut normals, mut offsets, mut keys, mut fmap) =
        (Vec::new(), Vec::new(), Vec::new(), [0.0; 18]);
    match problem.force_coordinate_rows_keyed(
        &mut normals,
        &mut offsets,
        &mut fmap,
        tol.feasibility,
        &mut keys,
    ) {
        ForceRows::Written => {
            return Ok(Some(Rows {
                k: 6,
                normals,
                offsets,
                keys,
                fmap: fmap.to_vec(),
                f0: [0.0; 3],
            }));
        }
        ForceRows::Empty { .. } => return Ok(None),
        ForceRows::NotServed => {}
    }
    let h = problem.lifted_hrep_pruned();
    let Some(red) = reduce::reduce(&h, tol)? else {
        return Ok(None);
    };
    let k = red.basis.ncols();
    let lifted = problem.lifted_pruned_keys();
    Ok(Some(Rows {
        k,
        keys: red.source.iter().map(|&i| lifted[i]).collect(),
        fmap: (0..3)
            .flat_map(|r| (0..k).map(move |j| (r, j)))
            .map(|(r, j)| red.basis[(r, j)])
            .collect(),
        f0: [red.x0[0], red.x0[1], red.x0[2]],
        normals: red.normals,
        offsets: red.offsets,
    }))
}

/// The limits that cap the force along unit `a`: the support LP's binding
/// rows. Checked: the multipliers must be non-negative and their weighted
/// offsets must give the optimum (duality) within `feasibility` of the
/// scale; else an error. Errors too for an empty FFP, a flat one without
/// room along `a`, or an LP that fails.
pub fn limits_along(
    problem: &Problem,
    a: &[f64; 3],
    tol: &Tolerances,
) -> Result<Limits, PolytopeError> {
    let numerical = |why: String| PolytopeError::Numerical(format!("limits along {a:?}: {why}"));
    let Some(r) = rows(problem, tol)? else {
        return Err(numerical("the FFP is empty".into()));
    };
    let (k, m) = (r.k, r.offsets.len());
    if k == 0 || m == 0 {
        return Err(numerical("the lift has no free direction".into()));
    }
    let scale = r.offsets.iter().fold(1.0f64, |x, v| x.max(v.abs()));
    let mut lp = Simplex::new(tol);
    lp.start(k, &r.normals, &r.offsets, 1e4 * scale)
        .map_err(|e| match e {
            LpError::Infeasible => numerical("the FFP is empty".into()),
            e => numerical(format!("the LP's start: {e:?}")),
        })?;
    let c: Vec<f64> = (0..k)
        .map(|j| (0..3).map(|row| a[row] * r.fmap[row * k + j]).sum())
        .collect();
    let value = lp
        .maximize(&c)
        .map_err(|e| numerical(format!("the support LP: {e:?}")))?;
    let support = value + a[0] * r.f0[0] + a[1] * r.f0[1] + a[2] * r.f0[2];
    let mut y = Vec::new();
    lp.multipliers(&c, &mut y);
    let ymax = y.iter().fold(0.0f64, |x, &v| x.max(v.abs()));
    if y.iter().any(|&v| v < -1e-9 * ymax) {
        return Err(numerical(format!(
            "negative multipliers at the optimum: {y:?}"
        )));
    }
    // Duality: sum y_i b_i = c . z* at the optimum.
    let basis = lp.basis().to_vec();
    let dual: f64 = basis.iter().zip(&y).map(|(&i, &w)| w * r.offsets[i]).sum();
    let size: f64 = basis
        .iter()
        .zip(&y)
        .map(|(&i, &w)| (w * r.offsets[i]).abs())
        .sum::<f64>()
        .max(value.abs())
        .max(1.0);
    if (dual - value).abs() > tol.feasibility * size {
        return Err(numerical(format!(
            "the multipliers give {dual}, the optimum is {value}"
        )));
    }
    let total: f64 = y.iter().filter(|&&w| w > 1e-12 * ymax).sum();
    let rows = certificate::named_rows(
        problem,
        basis
            .iter()
            .zip(&y)
            .filter(|&(_, &w)| w > 1e-12 * ymax)
            .map(|(&i, &w)| (r.keys[i], w / total)),
    )
    .ok_or_else(|| numerical("a binding row names no constraint of the problem".into()))?;
    Ok(Limits { support, rows })
}

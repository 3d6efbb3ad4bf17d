//! The contact-force estimate of eq. 13 on the manipulating foot:
//! `F_x = Lambda_s e_dd + D e_d + K e` (or `K e` alone, as in the paper's
//! experiments), reported as the force the foot applies, `-F_x`, with the
//! dead band.

use nalgebra::DMatrix;

use crate::dense;
use crate::impedance::FootForce;
use crate::interface::{FOOT_ROWS, Output};
use crate::settings::{Estimate, Settings};

/// Write the estimate into `out`; `last_rate` is the foot's `e_d` of the
/// last update (`None`: `e_dd` = 0), `lambda_inv` the factor of
/// `Lambda_s^{-1}`.
pub(crate) fn estimate(
    s: &Settings,
    foot: &FootForce,
    last_rate: Option<[f64; FOOT_ROWS]>,
    lambda_inv: &DMatrix<f64>,
    out: &mut Output,
) {
    let mut wrench = [0.0; FOOT_ROWS];
    if s.estimate == Estimate::Full {
        if let Some(last) = last_rate {
            for r in 0..FOOT_ROWS {
                wrench[r] = (foot.rate[r] - last[r]) / s.period;
            }
            // Lambda_s e_dd: a solve with the factor of Lambda_s^{-1}.
            dense::cholesky_solve(lambda_inv, &mut wrench);
        }
        let damped = crate::impedance::apply(&foot.damping, &foot.rate);
        for r in 0..FOOT_ROWS {
            wrench[r] += damped[r];
        }
    }
    for r in 0..FOOT_ROWS {
        wrench[r] += foot.stiffness[r] * foot.error[r];
    }
    out.external_wrench = wrench;
    for c in 0..3 {
        let f = -wrench[c];
        out.estimated_force[c] = if f.abs() < s.dead_band { 0.0 } else { f };
    }
}

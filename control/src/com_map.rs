//! The CoM's steady response to the foot command under the controller
//! (the paper's Sec. III-A): the map the haptic bound's CoM walls need.
//!
//! At rest the foot reaches its target and the base settles where its
//! impedance's energy is least in the foot task's null space (the
//! equilibrium `P N_s^T J_b^T K_b e_b = 0`): `dq` minimises
//! `1/2 |J_b dq|^2_Kb` subject to `J_c dq = 0` and `J_s dq = (dx, 0)`.
//! Eliminated, that is a problem in the base's six coordinates: each stance
//! leg's joints follow the base (`dq_i = -C_ij^{-1} C_ib dv_b`), the
//! manipulating leg's follow the foot's position rows, and the foot's two
//! tilt rows leave two linear constraints `A dv_b = c` on the base; the
//! least `|J_bb dv_b|^2_Kb` under them is a 2 x 2 solve. Legs that neither
//! stand nor manipulate hold still.

use ffp::dynamics::{self, Dynamics};
use ffp::kinematics::Workspace;
use ffp::robot::Model;
use nalgebra::{Matrix2, Matrix3, Matrix6, SMatrix, Vector2, Vector3, Vector6};

use crate::buffers::Buffers;
use crate::interface::BASE_ROWS;

/// The 2 x 3 map (CoM ground-point displacement per foot offset, world),
/// from the Jacobians in `b` (`J_c` rows in `stance` order, `J_s`, `J_b`);
/// `None` where the manipulating leg, a stance leg or the tilt constraints
/// are singular, or a base stiffness is 0.
pub(crate) fn com_response(
    model: &Model,
    ws: &Workspace,
    dy: &Dynamics,
    (stance, manip): (&[usize], usize),
    b: &mut Buffers,
    kb: &[f64; BASE_ROWS],
) -> Option<[[f64; 3]; 2]> {
    if kb.iter().any(|&k| k.is_nan() || k <= 0.0) {
        return None;
    }
    let col = |j: usize| 6 + j;
    let mj = model.legs()[manip].joints;
    // The foot task's base (S_b) and manipulating-leg (S_m) blocks.
    let sb = SMatrix::<f64, 5, 6>::from_fn(|r, c| b.js[(r, c)]);
    let sm = SMatrix::<f64, 5, 3>::from_fn(|r, c| b.js[(r, col(mj[c]))]);
    let smp_inv = sm.fixed_rows::<3>(0).into_owned().try_inverse()?;
    let sbp = sb.fixed_rows::<3>(0).into_owned();
    let (sbt, smt) = (
        sb.fixed_rows::<2>(3).into_owned(),
        sm.fixed_rows::<2>(3).into_owned(),
    );
    // Tilt held: A dv_b = C dx with A = S_bt - S_mt S_mp^-1 S_bp, C = -S_mt S_mp^-1.
    let a = sbt - smt * smp_inv * sbp;
    let cmap = -(smt * smp_inv);
    // Base cost in its own coordinates: |J_bb dv|^2_K = dv^T H dv.
    let jbb = Matrix6::from_fn(|r, c| b.jb[(r, c)]);
    let k = Matrix6::from_diagonal(&Vector6::from_column_slice(kb));
    let h = jbb.transpose() * k * jbb;
    let h_inv = h.try_inverse()?;
    let s = a * h_inv * a.transpose();
    let s_inv: Matrix2<f64> = s.try_inverse()?;
    // Each stance leg's joints per unit base motion.
    dynamics::com_jacobian(ws, dy, &mut b.jcom);
    let jcom_b = SMatrix::<f64, 2, 6>::from_fn(|r, c| b.jcom[(r, c)]);
    let mut per_base = jcom_b;
    for (i, &leg) in stance.iter().enumerate() {
        let lj = model.legs()[leg].joints;
        let cb = SMatrix::<f64, 3, 6>::from_fn(|r, c| b.jc[(3 * i + r, c)]);
        let cj = Matrix3::from_fn(|r, c| b.jc[(3 * i + r, col(lj[c]))]);
        let follow = -(cj.try_inverse()? * cb);
        let jl = SMatrix::<f64, 2, 3>::from_fn(|r, c| b.jcom[(r, col(lj[c]))]);
        per_base += jl * follow;
    }
    let jm = SMatrix::<f64, 2, 3>::from_fn(|r, c| b.jcom[(r, col(mj[c]))]);
    let mut map = [[0.0; 3]; 2];
    for axis in 0..3 {
        let dx = Vector3::ith(axis, 1.0);
        let c: Vector2<f64> = cmap * dx;
        let dv = h_inv * a.transpose() * (s_inv * c);
        let dqm = smp_inv * (dx - sbp * dv);
        let dc = per_base * dv + jm * dqm;
        map[0][axis] = dc[0];
        map[1][axis] = dc[1];
    }
    map.iter().flatten().all(|x| x.is_finite()).then_some(map)
}

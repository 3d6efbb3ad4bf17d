//! The two Cartesian impedances of eq. 10 in the motion space: the foot's
//! five rows (position, and the tilt of the shank axis; yaw about it free,
//! the paper's Sec. IV) and the base's six, each
//! `F = Lambda (xdd_d - Jdot v - J M_c^{-1} Pdot v) - D e_d - K e` with the
//! constrained operational-space inertia `Lambda = (J M_c^{-1} P J^T)^{-1}`;
//! the base's force acts through the foot's dynamically consistent
//! null-space projector `N_s^T = I - J_s^T Lambda_s J_s M_c^{-1} P`.
//!
//! The motion force `w = P (h + J_s^T F_s + N_s^T J_b^T F_b)` compensates
//! gravity and Coriolis effects `P h` in joint space: this is the paper's
//! `J_s^T h_c,s + N_s^T J_b^T h_c,b` where the two tasks span the motion
//! space, and exact also where they overlap, so that a robot at rest stays
//! at rest and the foot obeys eq. 11 exactly (`Lambda_s e_dd + D e_d + K e
//! = F_x`, the basis of eq. 13).

use ffp::dynamics::{self, Dynamics};
use ffp::kinematics::Workspace;
use ffp::robot::Model;
use nalgebra::{DMatrix, Vector3, Vector6};

use crate::buffers::Buffers;
use crate::dense;
use crate::interface::{BASE_ROWS, Command, FOOT_ROWS, Singularity, State};
use crate::settings::{Damping, Settings};

/// The manipulating foot's frame this update.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Foot {
    /// Frame origin (world).
    pub position: Vector3<f64>,
    /// Frame axes x, y, z (world); z is the shank.
    pub axes: [Vector3<f64>; 3],
    /// `Jdot_s v`, the task's five rows.
    pub bias: [f64; FOOT_ROWS],
}

/// The foot task's state and force this update.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FootForce {
    /// `e_s = x - x_d`.
    pub error: [f64; FOOT_ROWS],
    /// `e_d = J_s v - xd_d`.
    pub rate: [f64; FOOT_ROWS],
    /// `K_s` (diagonal) and `D_s`.
    pub stiffness: [f64; FOOT_ROWS],
    pub damping: [[f64; FOOT_ROWS]; FOOT_ROWS],
    /// `F_s`.
    pub force: [f64; FOOT_ROWS],
}

/// The tasks' Jacobians (`J_s`, `J_b` and their transposes in `b`) and
/// `Jdot v`: the foot, and the base's six rows.
pub(crate) fn tasks(
    model: &Model,
    ws: &Workspace,
    dy: &Dynamics,
    manip: usize,
    b: &mut Buffers,
) -> (Foot, Vector6<f64>) {
    let nv = dy.nv;
    let frame = model.frame(model.legs()[manip].foot_frame);
    let pose = ws.world_from_body[frame.body] * frame.body_from_frame;
    let position = pose.translation.vector;
    let r = pose.rotation.to_rotation_matrix();
    let axes = [0, 1, 2].map(|i| r.matrix().column(i).into_owned());
    let [xf, yf, _] = axes;
    dynamics::body_jacobian(model, dy, frame.body, &position, &mut b.j6);
    let a6 = dynamics::body_bias_acceleration(dy, frame.body, &position);
    for c in 0..nv {
        let w = Vector3::new(b.j6[(3, c)], b.j6[(4, c)], b.j6[(5, c)]);
        for r in 0..3 {
            b.js[(r, c)] = b.j6[(r, c)];
        }
        b.js[(3, c)] = xf.dot(&w);
        b.js[(4, c)] = yf.dot(&w);
    }
    let alpha = Vector3::new(a6[3], a6[4], a6[5]);
    let bias = [a6[0], a6[1], a6[2], xf.dot(&alpha), yf.dot(&alpha)];
    let pb = ws.world_from_body[0].translation.vector;
    dynamics::base_jacobian(model, ws, dy, &mut b.jb);
    let base_bias = dynamics::body_bias_acceleration(dy, 0, &pb);
    dense::transpose_into(&b.js, &mut b.jst);
    dense::transpose_into(&b.jb, &mut b.jbt);
    (
        Foot {
            position,
            axes,
            bias,
        },
        base_bias,
    )
}

/// The factors of `Lambda_s^{-1}` and `Lambda_b^{-1}`, `(P J^T)^T Q^{-1}
/// (P J^T) = V^T V` with `V = L_Q^{-1} P J^T` (`Q = L_Q L_Q^T`), after
/// [`tasks`].
pub(crate) fn inertias(b: &mut Buffers, tol: f64) -> Result<(), Singularity> {
    dense::mul_to(&b.p, &b.jst, &mut b.pjst);
    b.ys.copy_from(&b.pjst);
    dense::forward_solve_columns(&b.q, &mut b.ys);
    dense::tr_mul_to(&b.ys, &b.ys, &mut b.as_);
    dense::symmetrise(&mut b.as_);
    if !dense::cholesky(&mut b.as_, tol) {
        return Err(Singularity::FootTask);
    }
    dense::mul_to(&b.p, &b.jbt, &mut b.pjbt);
    b.yb.copy_from(&b.pjbt);
    dense::forward_solve_columns(&b.q, &mut b.yb);
    dense::tr_mul_to(&b.yb, &b.yb, &mut b.ab);
    dense::symmetrise(&mut b.ab);
    if !dense::cholesky(&mut b.ab, tol) {
        return Err(Singularity::BaseTask);
    }
    Ok(())
}

fn row_dot(m: &DMatrix<f64>, r: usize, x: &[f64]) -> f64 {
    (0..m.ncols()).map(|c| m[(r, c)] * x[c]).sum()
}

/// `F_s`, with `b.uc = M_c^{-1} Pdot v`.
pub(crate) fn foot_force(
    s: &Settings,
    v: &[f64],
    command: &Command,
    foot: &Foot,
    b: &Buffers,
) -> FootForce {
    let [xf, yf, zf] = foot.axes;
    let tilt = tilt_error(&zf, &(command.foot_orientation * Vector3::z()), &xf);
    let ep = foot.position - command.foot_position;
    let error = [ep.x, ep.y, ep.z, xf.dot(&tilt), yf.dot(&tilt)];
    let (wd, ad) = (
        command.foot_angular_velocity,
        command.foot_angular_acceleration,
    );
    let (vd, acc) = (command.foot_velocity, command.foot_acceleration);
    let vel_d = [vd.x, vd.y, vd.z, xf.dot(&wd), yf.dot(&wd)];
    let acc_d = [acc.x, acc.y, acc.z, xf.dot(&ad), yf.dot(&ad)];
    let stiffness = s.foot_k();
    let damping = damping(s.foot_damping_mode, s.foot_d(), &stiffness, &b.as_);
    let mut rate = [0.0; FOOT_ROWS];
    let mut force = [0.0; FOOT_ROWS];
    for r in 0..FOOT_ROWS {
        rate[r] = row_dot(&b.js, r, v) - vel_d[r];
        force[r] = acc_d[r] - foot.bias[r] - row_dot(&b.js, r, b.uc.as_slice());
    }
    dense::cholesky_solve(&b.as_, &mut force);
    let damped = apply(&damping, &rate);
    for r in 0..FOOT_ROWS {
        force[r] -= damped[r] + stiffness[r] * error[r];
    }
    FootForce {
        error,
        rate,
        stiffness,
        damping,
        force,
    }
}

/// `F_b` and the base's error, with `b.uc = M_c^{-1} Pdot v`.
pub(crate) fn base_force(
    s: &Settings,
    state: &State<'_>,
    command: &Command,
    bias: &Vector6<f64>,
    b: &Buffers,
) -> ([f64; BASE_ROWS], [f64; BASE_ROWS]) {
    let rot = (state.world_from_base.rotation * command.base_pose.rotation.inverse()).scaled_axis();
    let eb = state.world_from_base.translation.vector - command.base_pose.translation.vector;
    let error = [eb.x, eb.y, eb.z, rot.x, rot.y, rot.z];
    let k = s.base_k();
    let d = damping(s.base_damping_mode, s.base_d(), &k, &b.ab);
    let mut force = [0.0; BASE_ROWS];
    let mut rate = [0.0; BASE_ROWS];
    for r in 0..BASE_ROWS {
        rate[r] = row_dot(&b.jb, r, state.v) - command.base_velocity[r];
        force[r] = command.base_acceleration[r] - bias[r] - row_dot(&b.jb, r, b.uc.as_slice());
    }
    dense::cholesky_solve(&b.ab, &mut force);
    let damped = apply(&d, &rate);
    for r in 0..BASE_ROWS {
        force[r] -= damped[r] + k[r] * error[r];
    }
    (force, error)
}

/// The motion force `w = P (h + J_s^T (F_s - gamma) + J_b^T F_b)` (with
/// `b.h`, the foot's known load included) into
/// `b.v2`, where `gamma = Lambda_s J_s M_c^{-1} P J_b^T F_b` is what
/// `N_s^T` removes from the base's force.
pub(crate) fn motion_force(b: &mut Buffers, f_s: &[f64; FOOT_ROWS], f_b: &[f64; BASE_ROWS]) {
    let nv = b.h.len();
    b.jbt.mul_to(&Vector6::from_column_slice(f_b), &mut b.v2);
    // J_s M_c^{-1} P g_b = (P J_s^T)^T Q^{-1} g_b = V_s^T (L_Q^{-1} g_b).
    b.v1.copy_from(&b.v2);
    dense::forward_solve(&b.q, b.v1.as_mut_slice());
    let mut gamma = [0.0; FOOT_ROWS];
    for r in 0..FOOT_ROWS {
        gamma[r] = b.ys.column(r).dot(&b.v1);
    }
    dense::cholesky_solve(&b.as_, &mut gamma);
    for i in 0..nv {
        let mut x = b.h[i] + b.v2[i];
        for r in 0..FOOT_ROWS {
            x += b.jst[(i, r)] * (f_s[r] - gamma[r]);
        }
        b.v3[i] = x;
    }
    b.p.mul_to(&b.v3, &mut b.v2);
}

/// The rotation vector that turns the desired shank axis `zd` onto the
/// measured `z` (world): its components across the shank are the tilt error.
fn tilt_error(z: &Vector3<f64>, zd: &Vector3<f64>, x: &Vector3<f64>) -> Vector3<f64> {
    let axis = zd.cross(z);
    let (s, c) = (axis.norm(), zd.dot(z));
    let angle = s.atan2(c);
    if s > 1e-12 {
        axis * (angle / s)
    } else if c >= 0.0 {
        Vector3::zeros()
    } else {
        // Upside down: any axis across the shank turns it back.
        x * std::f64::consts::PI
    }
}

/// A task's damping matrix: the fixed diagonal, or `D = 2 zeta S (S A
/// S)^{-1/2} S` with `S = K^{1/2}` and `A = Lambda^{-1}` (from its Cholesky
/// factor in `inv`). Then `Lambda^{-1} D` is similar to `2 zeta (S A
/// S)^{1/2}`: every mode of `Lambda e_dd + D e_d + K e = 0` is damped at
/// ratio `zeta` on its own frequency, however `Lambda` couples the rows.
/// A per-row `2 zeta sqrt(K_ii Lambda_ii)` is that only for a diagonal
/// `Lambda`; on ANYmal's foot (its tilt rows coupled to the base) it puts a
/// damping rate far above the loop's rate on the light modes, and the
/// sampled loop diverged below 1 kHz in MuJoCo. Stiffness-free modes get
/// no damping (as per row); if the eigen-solve fails (non-finite input)
/// the per-row form is the fallback.
pub(crate) fn damping<const N: usize>(
    mode: Damping,
    fixed: [f64; N],
    k: &[f64; N],
    inv: &DMatrix<f64>,
) -> [[f64; N]; N] {
    let mut d = [[0.0; N]; N];
    let zeta = match mode {
        Damping::Fixed => {
            for i in 0..N {
                d[i][i] = fixed[i];
            }
            return d;
        }
        Damping::Ratio(zeta) => zeta,
    };
    let s = k.map(|x| x.max(0.0).sqrt());
    let mut b = dense::from_factor::<N>(inv);
    for i in 0..N {
        for j in 0..N {
            b[i][j] *= s[i] * s[j];
        }
    }
    let mut u = [[0.0; N]; N];
    if dense::symmetric_eigen(&mut b, &mut u) {
        let top = (0..N).map(|i| b[i][i]).fold(0.0f64, f64::max);
        let mut w = [0.0; N];
        for m in 0..N {
            let mu = b[m][m];
            w[m] = if mu > 1e-12 * top {
                1.0 / mu.sqrt()
            } else {
                0.0
            };
        }
        for i in 0..N {
            for j in 0..N {
                let x: f64 = (0..N).map(|m| u[i][m] * u[j][m] * w[m]).sum();
                d[i][j] = 2.0 * zeta * s[i] * s[j] * x;
            }
        }
    } else {
        for i in 0..N {
            let mut e = [0.0; N];
            e[i] = 1.0;
            dense::cholesky_solve(inv, &mut e);
            d[i][i] = 2.0 * zeta * (k[i] * e[i].max(0.0)).sqrt();
        }
    }
    d
}

/// `D x`.
pub(crate) fn apply<const N: usize>(d: &[[f64; N]; N], x: &[f64; N]) -> [f64; N] {
    d.map(|row| row.iter().zip(x).map(|(a, b)| a * b).sum())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SMatrix;

    type M5 = SMatrix<f64, 5, 5>;

    /// A reproducible SPD matrix with condition number ~1e3 and coupled rows.
    fn spd(seed: u64) -> M5 {
        let mut x = seed;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let g = M5::from_fn(|_, _| next());
        let q = g.qr().q();
        let d = M5::from_diagonal(&nalgebra::Vector5::new(1e-3, 0.02, 0.3, 1.0, 1.2));
        q * d * q.transpose()
    }

    fn factor(a: &M5) -> DMatrix<f64> {
        let mut l = DMatrix::from_column_slice(5, 5, a.as_slice());
        assert!(dense::cholesky(&mut l, 1e-14));
        l
    }

    fn to_m5(d: &[[f64; 5]; 5]) -> M5 {
        M5::from_fn(|i, j| d[i][j])
    }

    #[test]
    fn ratio_damping_damps_every_mode_at_the_ratio() {
        let k = [500.0, 500.0, 300.0, 20.0, 5.0];
        let zeta = 0.7;
        for seed in 1..20 {
            let a = spd(seed);
            let d = to_m5(&damping(Damping::Ratio(zeta), [0.0; 5], &k, &factor(&a)));
            assert!((d - d.transpose()).norm() <= 1e-12 * d.norm(), "symmetric");
            let kk = M5::from_diagonal(&nalgebra::Vector5::from(k));
            // A D and A K share their modes (they commute), and A D's
            // eigenvalues are 2 zeta sqrt of A K's: (A D)^2 = 4 zeta^2 A K.
            let (ad, ak) = (a * d, a * kk);
            let scale = ad.norm() * ak.norm();
            assert!((ad * ak - ak * ad).norm() <= 1e-9 * scale, "commute");
            let sq = ad * ad - ak * (4.0 * zeta * zeta);
            assert!(sq.norm() <= 1e-9 * ak.norm() * 4.0 * zeta * zeta, "{sq}");
            // Positive definite (K > 0).
            let e = d.symmetric_eigen().eigenvalues;
            assert!(e.min() > 0.0);
        }
    }

    #[test]
    fn ratio_damping_on_a_diagonal_inertia_is_per_row() {
        let k = [500.0, 0.0, 300.0, 20.0, 5.0];
        let lam = [13.0, 0.8, 2.0, 0.05, 0.3];
        let a = M5::from_diagonal(&nalgebra::Vector5::from(lam.map(|x| 1.0 / x)));
        let d = damping(Damping::Ratio(1.0), [0.0; 5], &k, &factor(&a));
        for i in 0..5 {
            for j in 0..5 {
                let want = if i == j {
                    2.0 * (k[i] * lam[i]).sqrt()
                } else {
                    0.0
                };
                assert!((d[i][j] - want).abs() <= 1e-9 * (1.0 + want), "{i} {j}");
            }
        }
    }

    #[test]
    fn jacobi_diagonalises_repeated_and_zero_spectra() {
        let a = spd(7);
        for m in [a, M5::identity() * 3.0, M5::zeros(), a * a.transpose()] {
            let mut b = [[0.0; 5]; 5];
            for i in 0..5 {
                for j in 0..5 {
                    b[i][j] = m[(i, j)];
                }
            }
            let mut v = [[0.0; 5]; 5];
            assert!(dense::symmetric_eigen(&mut b, &mut v));
            let (v, b) = (to_m5(&v), to_m5(&b));
            let diag = M5::from_diagonal(&b.diagonal());
            assert!((v * diag * v.transpose() - m).norm() <= 1e-12 * (1.0 + m.norm()));
            assert!((v.transpose() * v - M5::identity()).norm() <= 1e-12);
        }
        let mut bad = [[f64::NAN; 5]; 5];
        let mut v = [[0.0; 5]; 5];
        assert!(!dense::symmetric_eigen(&mut bad, &mut v));
    }
}

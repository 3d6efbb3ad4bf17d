//! The constraint space: the motion torque `tau_m = (P B)^+ w` (eq. 9),
//! the accelerations of eq. 14, the contact forces of eq. 15 and the QP of
//! eq. 16 in the constraint torque `tau_c`.
//!
//! `tau_c` is restricted to the null space of `P B`, the torques that leave
//! the motion untouched as eq. 15 assumes: the stance legs' internal forces
//! `tau_c = J_cj^T mu` with `J_cb^T mu = 0` (`J_cj`, `J_cb` the joint and
//! base columns of `J_c`). In an orthonormal basis `Z` of that space
//! `|tau_c| = |z|`, the shape [`crate::qp`] solves; then
//! `lambda = eta - L z` with `L = (J_c^T)^+ B Z`.

use ffp::dynamics::Dynamics;
use nalgebra::Vector3;

use crate::buffers::Buffers;
use crate::dense;
use crate::interface::{Output, Singularity, Status};
use crate::qp::{Qp, QpStatus};

/// `Z` into `b.z`, returning its size `r` (`nc` less the rank of `J_cb`:
/// `nc - 6` when the feet hold the base, one more on two feet).
pub(crate) fn internal_forces(b: &mut Buffers, n: usize, tol: f64) -> Result<usize, Singularity> {
    let nc = b.jc.nrows();
    // An orthonormal basis of the range of J_cb, then its complement.
    let mut rank = 0;
    b.basis.fill(0.0);
    for j in 0..6 {
        if rank == nc {
            break;
        }
        for i in 0..nc {
            b.basis[(i, rank)] = b.jc[(i, j)];
        }
        let before = b.basis.column(rank).norm();
        if dense::orthonormalise_column(&mut b.basis, rank) > tol.sqrt() * before {
            rank += 1;
        } else {
            b.basis.column_mut(rank).fill(0.0);
        }
    }
    let mut j = rank;
    for i in 0..nc {
        if j == nc {
            break;
        }
        b.basis.column_mut(j).fill(0.0);
        b.basis[(i, j)] = 1.0;
        // Of the unit vectors left, some keeps at least 1/sqrt(nc) of its
        // length: 0.2 never stalls and keeps the basis well conditioned.
        if dense::orthonormalise_column(&mut b.basis, j) > 0.2 {
            j += 1;
        }
    }
    let r = nc - rank;
    if j < nc || r > b.z.ncols() {
        return Err(Singularity::Contacts);
    }
    for k in 0..r {
        for a in 0..n {
            let mut x = 0.0;
            for i in 0..nc {
                x += b.jc[(i, 6 + a)] * b.basis[(i, rank + k)];
            }
            b.z[(a, k)] = x;
        }
        let before = b.z.column(k).norm();
        if dense::orthonormalise_column(&mut b.z, k) <= tol.sqrt() * before {
            return Err(Singularity::Contacts);
        }
    }
    Ok(r)
}

/// `tau_m = (P B)^+ w` (w in `b.v2`) into `b.tau_m`, `P B tau_m` into
/// `b.v1`; returns the norm of the part of `w` the joints cannot make
/// (0 within rounding).
pub(crate) fn motion_torque(b: &mut Buffers, r: usize, tol: f64) -> Result<f64, Singularity> {
    let (n, nv) = (b.tau_m.len(), b.p.nrows());
    // (P_jj + Z Z^T) tau = w_j: the least-squares solution of P B tau = w
    // of least norm (Z spans the null space of P_jj = B^T P B).
    for i in 0..n {
        for a in 0..n {
            let mut x = b.p[(6 + i, 6 + a)];
            for k in 0..r {
                x += b.z[(i, k)] * b.z[(a, k)];
            }
            b.pjj[(i, a)] = x;
        }
        b.tau_m[i] = b.v2[6 + i];
    }
    if !dense::cholesky(&mut b.pjj, tol) {
        return Err(Singularity::Contacts);
    }
    dense::cholesky_solve(&b.pjj, b.tau_m.as_mut_slice());
    // P B tau_m = w unless the feet leave the base a direction the joints
    // cannot push (two feet, gravity acting about their line).
    let mut residual = 0.0f64;
    let wn = b.v2.norm();
    for i in 0..nv {
        let mut x = 0.0;
        for a in 0..n {
            x += b.p[(i, 6 + a)] * b.tau_m[a];
        }
        residual += (x - b.v2[i]).powi(2);
        b.v1[i] = x;
    }
    let residual = residual.sqrt();
    Ok(if residual <= 1e-7 * wn.max(1.0) {
        0.0
    } else {
        residual
    })
}

/// `qdd = M_c^{-1} (P B tau_m - P h + Pdot v)` (eq. 14) into `out.qdd`,
/// then `eta = (J_c^T)^+ (M qdd + h - B tau_m)` and `L` (eq. 15), with
/// `h` the loaded `b.h` plus the foot's uncompensated contact `b.hc`,
/// after [`motion_torque`].
pub(crate) fn accelerations_and_forces(dy: &Dynamics, b: &mut Buffers, r: usize, out: &mut Output) {
    let (n, nv, nc) = (b.tau_m.len(), dy.nv, b.jc.nrows());
    b.h += &b.hc;
    b.p.mul_to(&b.h, &mut b.v3);
    for i in 0..nv {
        b.v1[i] += b.pdv[i] - b.v3[i];
    }
    crate::projection::mc_solve(b, &dy.mass_matrix);
    for i in 0..nv {
        out.qdd[i] = b.v1[i];
    }
    dy.mass_matrix.mul_to(&b.v1, &mut b.v3);
    for i in 0..nv {
        b.v3[i] += b.h[i] - if i >= 6 { b.tau_m[i - 6] } else { 0.0 };
    }
    b.jc.mul_to(&b.v3, &mut b.eta);
    dense::cholesky_solve(&b.gram, b.eta.as_mut_slice());
    for k in 0..r {
        for i in 0..nc {
            let mut x = 0.0;
            for a in 0..n {
                x += b.jc[(i, 6 + a)] * b.z[(a, k)];
            }
            b.l[(i, k)] = x;
        }
    }
    for col in b.l.as_mut_slice().chunks_exact_mut(nc).take(r) {
        dense::cholesky_solve(&b.gram, col);
    }
}

/// The limits of eq. 16: torque boxes, and per stance leg its unit
/// pyramid rows `a . lambda <= 0`.
pub(crate) struct Limits<'a> {
    pub torque: &'a [[f64; 2]],
    pub pyramid: &'a [Vector3<f64>],
    pub per_leg: usize,
    pub stance: &'a [usize],
    pub violation_weight: f64,
}

/// The two solvers: eq. 16 (warm-started) and its relaxation.
pub(crate) struct Solvers<'a> {
    pub exact: &'a mut Qp,
    pub relaxed: &'a mut Qp,
}

/// Solve eq. 16 in `z`; when it has no solution, the least-violating `z`
/// (one slack on the torque rows, one on the friction rows, weighted);
/// write `tau`, `tau_m`, `tau_c`, the contact forces and the violation.
pub(crate) fn solve(
    b: &mut Buffers,
    r: usize,
    lim: &Limits<'_>,
    qp: Solvers<'_>,
    out: &mut Output,
) -> Status {
    let n = b.tau_m.len();
    let mut row = 0;
    for a in 0..n {
        let [lo, hi] = lim.torque[a];
        for (sign, off) in [(1.0, hi - b.tau_m[a]), (-1.0, b.tau_m[a] - lo)] {
            for k in 0..r {
                b.rows[row * r + k] = sign * b.z[(a, k)];
            }
            b.rhs[row] = off;
            row += 1;
        }
    }
    for (i, face) in lim.pyramid.iter().enumerate() {
        let leg = i / lim.per_leg;
        let eta = Vector3::new(b.eta[3 * leg], b.eta[3 * leg + 1], b.eta[3 * leg + 2]);
        for k in 0..r {
            let mut x = 0.0;
            for c in 0..3 {
                x += face[c] * b.l[(3 * leg + c, k)];
            }
            b.rows[row * r + k] = -x;
        }
        b.rhs[row] = -face.dot(&eta);
        row += 1;
    }
    let status = qp
        .exact
        .solve_warm(r, &b.zero[..r], &b.rows[..row * r], &b.rhs[..row]);
    out.qp_iterations = qp.exact.iterations;
    let mut result = Status::Ok;
    let z: &[f64] = if status == QpStatus::Optimal {
        qp.exact.x()
    } else {
        let (nr, nvar) = (row, r + 2);
        let inv = 1.0 / lim.violation_weight;
        for i in 0..nr {
            for k in 0..r {
                b.rrows[i * nvar + k] = b.rows[i * r + k];
            }
            b.rrows[i * nvar + r] = if i < 2 * n { -inv } else { 0.0 };
            b.rrows[i * nvar + r + 1] = if i < 2 * n { 0.0 } else { -inv };
            b.rrhs[i] = b.rhs[i];
        }
        for (t, slack) in [r, r + 1].into_iter().enumerate() {
            let i = nr + t;
            for k in 0..nvar {
                b.rrows[i * nvar + k] = if k == slack { -1.0 } else { 0.0 };
            }
            b.rrhs[i] = 0.0;
        }
        let rs = qp.relaxed.solve(
            nvar,
            &b.zero[..nvar],
            &b.rrows[..(nr + 2) * nvar],
            &b.rrhs[..nr + 2],
        );
        out.qp_iterations += qp.relaxed.iterations;
        result = match rs {
            QpStatus::Optimal => Status::Infeasible,
            QpStatus::BadInput => return Status::BadInput,
            _ => Status::IterationLimit,
        };
        &qp.relaxed.x()[..r]
    };
    // tau = tau_m + Z z, lambda = eta - L z.
    let mut violation = 0.0f64;
    for a in 0..n {
        let mut tc = 0.0;
        for k in 0..r {
            tc += b.z[(a, k)] * z[k];
        }
        let t = b.tau_m[a] + tc;
        out.motion_torque[a] = b.tau_m[a];
        out.constraint_torque[a] = tc;
        out.tau[a] = t;
        let [lo, hi] = lim.torque[a];
        violation = violation.max(t - hi).max(lo - t);
    }
    for (i, &leg) in lim.stance.iter().enumerate() {
        let mut f = Vector3::zeros();
        for c in 0..3 {
            let mut x = b.eta[3 * i + c];
            for k in 0..r {
                x -= b.l[(3 * i + c, k)] * z[k];
            }
            f[c] = x;
        }
        out.contact_forces[leg] = f;
        for face in &lim.pyramid[i * lim.per_leg..(i + 1) * lim.per_leg] {
            violation = violation.max(face.dot(&f));
        }
    }
    out.violation = violation;
    if result == Status::Infeasible && violation <= 1e-9 {
        // The slack solve found a feasible point the exact one missed
        // (rounding at a vertex): feasible after all.
        result = Status::Ok;
    }
    result
}

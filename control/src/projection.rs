//! The split of the dynamics into motion and constraint space (eqs. 7-8,
//! 14): the stance Jacobian, the projector `P = I - J_c^+ J_c`, its time
//! derivative term and the factor that solves with `M_c = P M + I - P`.
//!
//! `Pdot v = -J_c^+ Jdot_c v`: with `J_c v = 0`, differentiating
//! `P v = v` gives `(I - P) qdd = Pdot v`, and the contact constraint
//! `J_c qdd = -Jdot_c v` gives `(I - P) qdd = -J_c^+ Jdot_c v`.
//!
//! `M_c` is never inverted as such: `Q = P M P + I - P` is symmetric
//! positive definite and commutes with `P`, and `M_c^{-1} P = P Q^{-1}`, so
//! one Cholesky factor of `Q` serves every solve ([`mc_solve`]).

use ffp::dynamics::{self, Dynamics};
use ffp::kinematics::{self, Workspace};
use ffp::robot::Model;
use nalgebra::{DMatrix, Vector3};

use crate::buffers::Buffers;
use crate::dense;
use crate::interface::Singularity;

/// The stance contacts' `J_c` (and its transpose) and `Jdot_c v`.
pub(crate) fn contacts(
    model: &Model,
    ws: &Workspace,
    dy: &Dynamics,
    (stance, normals, radius): (&[usize], &[Vector3<f64>], f64),
    b: &mut Buffers,
) {
    let nv = dy.nv;
    for (i, &leg) in stance.iter().enumerate() {
        let body = model.frame(model.legs()[leg].foot_frame).body;
        let p = kinematics::contact_point(model, ws, leg, &normals[leg], radius);
        dynamics::point_jacobian(model, dy, body, &p, &mut b.j3);
        let a = dynamics::point_bias_acceleration(dy, body, &p);
        for r in 0..3 {
            for c in 0..nv {
                b.jc[(3 * i + r, c)] = b.j3[(r, c)];
                b.jct[(c, 3 * i + r)] = b.j3[(r, c)];
            }
            b.jdv[3 * i + r] = a[r];
        }
    }
}

/// `b.h = h + J_0^T f`: the nonlinear effects with the manipulating foot's
/// known load `f` (the force it applies; the environment's `-f` acts on
/// its contact point, so `M qdd + h = ... - J_0^T f`); and `b.hc = J_0^T
/// f_c` for the force `f_c` it applies through its impedance.
pub(crate) fn loaded_nonlinear(
    model: &Model,
    ws: &Workspace,
    dy: &Dynamics,
    (leg, normal, radius): (usize, &Vector3<f64>, f64),
    (f, fc): (&Vector3<f64>, &Vector3<f64>),
    b: &mut Buffers,
) {
    b.h.copy_from(&dy.nonlinear);
    b.hc.fill(0.0);
    if *f == Vector3::zeros() && *fc == Vector3::zeros() {
        return;
    }
    let body = model.frame(model.legs()[leg].foot_frame).body;
    let p = kinematics::contact_point(model, ws, leg, normal, radius);
    dynamics::point_jacobian(model, dy, body, &p, &mut b.j3);
    for c in 0..dy.nv {
        let col = Vector3::new(b.j3[(0, c)], b.j3[(1, c)], b.j3[(2, c)]);
        b.h[c] += col.dot(f);
        b.hc[c] = col.dot(fc);
    }
}

/// `P`, `Pdot v` and the factor of `Q`, after [`contacts`].
pub(crate) fn project(mass: &DMatrix<f64>, b: &mut Buffers, tol: f64) -> Result<(), Singularity> {
    let nv = b.p.nrows();
    dense::tr_mul_to(&b.jct, &b.jct, &mut b.gram);
    if !dense::cholesky(&mut b.gram, tol) {
        return Err(Singularity::Contacts);
    }
    // J_c^T (L L^T)^{-1} J_c = W^T W with W = L^{-1} J_c.
    b.pinv_t.copy_from(&b.jc);
    dense::forward_solve_columns(&b.gram, &mut b.pinv_t);
    dense::tr_mul_to(&b.pinv_t, &b.pinv_t, &mut b.p);
    for i in 0..nv {
        for j in 0..i {
            let s = -0.5 * (b.p[(i, j)] + b.p[(j, i)]);
            b.p[(i, j)] = s;
            b.p[(j, i)] = s;
        }
        b.p[(i, i)] = 1.0 - b.p[(i, i)];
    }
    b.eta.copy_from(&b.jdv);
    dense::cholesky_solve(&b.gram, b.eta.as_mut_slice());
    b.jct.mul_to(&b.eta, &mut b.pdv);
    b.pdv.neg_mut();
    dense::mul_to(mass, &b.p, &mut b.nvnv);
    dense::mul_to(&b.p, &b.nvnv, &mut b.q);
    for i in 0..nv {
        for j in 0..i {
            let s = 0.5 * (b.q[(i, j)] + b.q[(j, i)]) - b.p[(i, j)];
            b.q[(i, j)] = s;
            b.q[(j, i)] = s;
        }
        b.q[(i, i)] += 1.0 - b.p[(i, i)];
    }
    if !dense::cholesky(&mut b.q, tol) {
        return Err(Singularity::Contacts);
    }
    Ok(())
}

/// `v1 <- M_c^{-1} v1`, with `Q`'s factor in `b.q`: the constrained part
/// `(I - P) x = (I - P) y` directly, the rest from
/// `Q (P x) = P (y - M (I - P) y)`. Uses `v2`, `v3`.
pub(crate) fn mc_solve(b: &mut Buffers, mass: &DMatrix<f64>) {
    // v2 = P y; v3 = (I - P) y.
    b.p.mul_to(&b.v1, &mut b.v2);
    b.v3.copy_from(&b.v1);
    b.v3 -= &b.v2;
    // v1 = y - M (I - P) y, then P of it, then Q^{-1}.
    mass.mul_to(&b.v3, &mut b.v2);
    b.v1 -= &b.v2;
    b.p.mul_to(&b.v1, &mut b.v2);
    dense::cholesky_solve(&b.q, b.v2.as_mut_slice());
    b.v1.copy_from(&b.v2);
    b.v1 += &b.v3;
}

//! The matrices of one update, allocated once for a robot, a stance set and
//! a pyramid size.

use nalgebra::{DMatrix, DVector};

use crate::interface::{BASE_ROWS, FOOT_ROWS};

/// The matrices of one update (sizes: `nv = 6 + n`, `nc = 3 k`, and `r` the
/// internal forces, at most `nc - 3`).
#[derive(Debug, Clone)]
pub(crate) struct Buffers {
    /// `J_c` (nc x nv) and its transpose.
    pub(crate) jc: DMatrix<f64>,
    pub(crate) jct: DMatrix<f64>,
    /// `Jdot_c v` (nc).
    pub(crate) jdv: DVector<f64>,
    /// Cholesky factor of `J_c J_c^T`.
    pub(crate) gram: DMatrix<f64>,
    /// `L^{-1} J_c` (nc x nv), `L` the factor of `J_c J_c^T`.
    pub(crate) pinv_t: DMatrix<f64>,
    /// `P` (nv x nv).
    pub(crate) p: DMatrix<f64>,
    /// `Pdot v` (nv).
    pub(crate) pdv: DVector<f64>,
    /// Cholesky factor of `Q = P M P + I - P`.
    pub(crate) q: DMatrix<f64>,
    pub(crate) nvnv: DMatrix<f64>,
    /// A 3 x nv and a 6 x nv Jacobian.
    pub(crate) j3: DMatrix<f64>,
    pub(crate) j6: DMatrix<f64>,
    /// Foot task: `J_s` (5 x nv), `J_s^T`, `P J_s^T` and
    /// `V_s = L_Q^{-1} P J_s^T` (nv x 5), the Cholesky factor of
    /// `Lambda_s^{-1} = V_s^T V_s`.
    pub(crate) js: DMatrix<f64>,
    pub(crate) jst: DMatrix<f64>,
    pub(crate) pjst: DMatrix<f64>,
    pub(crate) ys: DMatrix<f64>,
    pub(crate) as_: DMatrix<f64>,
    /// Base task, likewise (6 rows).
    pub(crate) jb: DMatrix<f64>,
    pub(crate) jbt: DMatrix<f64>,
    pub(crate) pjbt: DMatrix<f64>,
    pub(crate) yb: DMatrix<f64>,
    pub(crate) ab: DMatrix<f64>,
    /// `h + J_0^T f`: the nonlinear effects with the foot's known load.
    pub(crate) h: DVector<f64>,
    /// `J_0^T f_c`: the foot's uncompensated contact force, for eq. 15.
    pub(crate) hc: DVector<f64>,
    /// nv-vectors.
    pub(crate) v1: DVector<f64>,
    pub(crate) v2: DVector<f64>,
    pub(crate) v3: DVector<f64>,
    pub(crate) uc: DVector<f64>,
    /// Orthonormal basis of R^nc whose last r columns span the null space of `J_cb^T`.
    pub(crate) basis: DMatrix<f64>,
    /// `Z` (n x r), orthonormal basis of the null space of `P B`.
    pub(crate) z: DMatrix<f64>,
    /// Cholesky factor of `P_jj + Z Z^T` (n x n).
    pub(crate) pjj: DMatrix<f64>,
    /// `tau_m` (n).
    pub(crate) tau_m: DVector<f64>,
    /// `eta` (nc) and `L = (J_c^T)^+ B Z` (nc x r).
    pub(crate) eta: DVector<f64>,
    pub(crate) l: DMatrix<f64>,
    /// QP rows (row-major) and offsets; the relaxed problem's.
    pub(crate) rows: Vec<f64>,
    pub(crate) rhs: Vec<f64>,
    pub(crate) rrows: Vec<f64>,
    pub(crate) rrhs: Vec<f64>,
    pub(crate) zero: Vec<f64>,
    /// The CoM Jacobian (3 x nv).
    pub(crate) jcom: DMatrix<f64>,
}

/// Rows of the QP (without the relaxed problem's two) for `n` joints, `k`
/// stance legs and `faces` pyramid faces.
pub(crate) fn qp_rows(n: usize, k: usize, faces: usize) -> usize {
    2 * n + k * (faces + 1)
}

/// Most internal forces (QP variables) for `k` stance legs: `3 k - 3`
/// (point contacts always fix at least the base's translation).
pub(crate) fn max_internal(k: usize) -> usize {
    (3 * k).saturating_sub(3)
}

impl Buffers {
    /// Buffers for `n` joints, `k` stance legs and `faces` pyramid faces.
    pub(crate) fn new(n: usize, k: usize, faces: usize) -> Self {
        let (nv, nc) = (n + 6, 3 * k);
        let r = max_internal(k);
        let rows = qp_rows(n, k, faces);
        let m = |r: usize, c: usize| DMatrix::zeros(r, c);
        Buffers {
            jc: m(nc, nv),
            jct: m(nv, nc),
            jdv: DVector::zeros(nc),
            gram: m(nc, nc),
            pinv_t: m(nc, nv),
            p: m(nv, nv),
            pdv: DVector::zeros(nv),
            q: m(nv, nv),
            nvnv: m(nv, nv),
            j3: m(3, nv),
            j6: m(6, nv),
            js: m(FOOT_ROWS, nv),
            jst: m(nv, FOOT_ROWS),
            pjst: m(nv, FOOT_ROWS),
            ys: m(nv, FOOT_ROWS),
            as_: m(FOOT_ROWS, FOOT_ROWS),
            jb: m(BASE_ROWS, nv),
            jbt: m(nv, BASE_ROWS),
            pjbt: m(nv, BASE_ROWS),
            yb: m(nv, BASE_ROWS),
            ab: m(BASE_ROWS, BASE_ROWS),
            h: DVector::zeros(nv),
            hc: DVector::zeros(nv),
            v1: DVector::zeros(nv),
            v2: DVector::zeros(nv),
            v3: DVector::zeros(nv),
            uc: DVector::zeros(nv),
            basis: m(nc, nc),
            z: m(n, r),
            pjj: m(n, n),
            tau_m: DVector::zeros(n),
            eta: DVector::zeros(nc),
            l: m(nc, r),
            rows: vec![0.0; rows * r],
            rhs: vec![0.0; rows],
            rrows: vec![0.0; (rows + 2) * (r + 2)],
            rrhs: vec![0.0; rows + 2],
            zero: vec![0.0; r + 2],
            jcom: m(3, nv),
        }
    }
}

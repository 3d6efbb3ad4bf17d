//! The CoM's steady response to the foot command under the controller
//! (the paper's Sec. III-A): the map the haptic bound's CoM walls need.

use ffp::dynamics::{self, Dynamics};
use ffp::kinematics::Workspace;
use ffp::robot::Model;

use crate::buffers::Buffers;
use crate::dense;
use crate::interface::{BASE_ROWS, FOOT_ROWS};

/// The CoM's steady response to a foot position command: at rest the foot
/// reaches its target and the base settles where its stiffness energy is
/// least in the foot's null space (equivalent to `P N_s^T J_b^T K_b e_b = 0`),
/// so `dq` solves `min 1/2 |J_b dq|^2_Kb` s.t. `J_c dq = 0`, `J_s dq = dx`.
pub(crate) fn com_response(
    model: &Model,
    ws: &Workspace,
    dy: &Dynamics,
    b: &mut Buffers,
    kb: &[f64; BASE_ROWS],
    tol: f64,
) -> Option<[[f64; 3]; 2]> {
    let nv = model.nq() + 6;
    let nc = b.jc.nrows();
    b.kkt.fill(0.0);
    for i in 0..nv {
        for j in 0..=i {
            let mut x = 0.0;
            for r in 0..BASE_ROWS {
                x += b.jb[(r, i)] * kb[r] * b.jb[(r, j)];
            }
            b.kkt[(i, j)] = x;
            b.kkt[(j, i)] = x;
        }
        for r in 0..nc {
            b.kkt[(i, nv + r)] = b.jc[(r, i)];
            b.kkt[(nv + r, i)] = b.jc[(r, i)];
        }
        for r in 0..FOOT_ROWS {
            b.kkt[(i, nv + nc + r)] = b.js[(r, i)];
            b.kkt[(nv + nc + r, i)] = b.js[(r, i)];
        }
    }
    if !dense::lu(&mut b.kkt, &mut b.perm, tol) {
        return None;
    }
    dynamics::com_jacobian(ws, dy, &mut b.jcom);
    let mut map = [[0.0; 3]; 2];
    for axis in 0..3 {
        b.krhs.fill(0.0);
        b.krhs[nv + nc + axis] = 1.0;
        dense::lu_solve(&b.kkt, &b.perm, &b.krhs, &mut b.ksol);
        for (r, row) in map.iter_mut().enumerate() {
            let mut x = 0.0;
            for i in 0..nv {
                x += b.jcom[(r, i)] * b.ksol[i];
            }
            row[axis] = x;
        }
    }
    map.iter().flatten().all(|x| x.is_finite()).then_some(map)
}

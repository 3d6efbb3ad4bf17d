//! `min 1/2 |x|^2 + c . x  subject to  A x <= b`: the shape of the paper's
//! eq. 16 (the least constraint torque within torque limits and friction
//! pyramids), solved by the dual active-set method of Goldfarb and Idnani
//! (1983) for an identity Hessian.
//!
//! Why this method: it starts from the unconstrained minimum `x = -c` and
//! adds the most violated constraint one at a time, keeping the primal
//! feasible for the active set and the duals non-negative, so every step is
//! a few rank-one updates of an orthogonal factor (no line search, no
//! tolerance on a merit function); with an identity Hessian the factor
//! starts as the identity. Every array has a fixed capacity ([`MAX_VARS`],
//! [`MAX_ROWS`]): no allocation after [`Qp::new`], and the loop stops after
//! [`MAX_ITERATIONS`] steps with [`QpStatus::IterationLimit`].
//!
//! An infeasible problem returns [`QpStatus::Infeasible`] and the point of
//! the last step (feasible for the constraints active there), never NaN.

/// Most variables.
pub const MAX_VARS: usize = 24;
/// Most constraint rows.
pub const MAX_ROWS: usize = 96;
/// Most active-set steps (additions and drops) per solve: each addition
/// makes progress in the dual objective, and a drop follows at most as many
/// additions as there are variables.
pub const MAX_ITERATIONS: usize = 4 * MAX_ROWS;

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStatus {
    /// Optimal: every row holds within the tolerance.
    Optimal,
    /// No point satisfies the rows (a row that cannot be added).
    Infeasible,
    /// [`MAX_ITERATIONS`] steps without finishing.
    IterationLimit,
    /// Sizes beyond the capacity, or a non-finite number in the problem.
    BadInput,
}

/// Feasibility tolerance relative to the row's scale (`|a| |x| + |b|`),
/// and the threshold below which a direction is zero (~450 eps).
const TOL: f64 = 1e-13;

/// The solver's state, sized once.
#[derive(Debug, Clone)]
pub struct Qp {
    n: usize,
    /// The solution of the last solve.
    x: [f64; MAX_VARS],
    /// Orthogonal factor: columns `0..q` span the active normals.
    j: [[f64; MAX_VARS]; MAX_VARS],
    /// Upper-triangular factor of the active normals in `j` (column-major
    /// by active position).
    r: [[f64; MAX_VARS]; MAX_VARS],
    /// Multipliers of the active rows, by active position.
    u: [f64; MAX_VARS + 1],
    /// Active rows, by active position.
    active: [usize; MAX_VARS],
    q: usize,
    /// The rows a warm start tries first.
    hint: [usize; MAX_VARS],
    hints: usize,
    /// Iterations of the last solve.
    pub iterations: usize,
}

impl Default for Qp {
    fn default() -> Self {
        Qp::new()
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Qp {
    /// A solver with its buffers.
    pub fn new() -> Self {
        Qp {
            n: 0,
            x: [0.0; MAX_VARS],
            j: [[0.0; MAX_VARS]; MAX_VARS],
            r: [[0.0; MAX_VARS]; MAX_VARS],
            u: [0.0; MAX_VARS + 1],
            active: [0; MAX_VARS],
            q: 0,
            hint: [0; MAX_VARS],
            hints: 0,
            iterations: 0,
        }
    }

    /// The solution of the last solve (`n` entries).
    pub fn x(&self) -> &[f64] {
        &self.x[..self.n]
    }

    /// The rows active at the solution.
    pub fn active(&self) -> &[usize] {
        &self.active[..self.q]
    }

    /// The multiplier of row `i` at the solution (0 when inactive).
    pub fn multiplier(&self, i: usize) -> f64 {
        self.active()
            .iter()
            .position(|&a| a == i)
            .map_or(0.0, |k| self.u[k])
    }

    /// Solve with `n` variables, cost vector `c` (`n`), rows `a` (`m x n`,
    /// row-major) and offsets `b` (`m`), from the unconstrained minimum.
    pub fn solve(&mut self, n: usize, c: &[f64], a: &[f64], b: &[f64]) -> QpStatus {
        self.hints = 0;
        self.run(n, c, a, b)
    }

    /// [`Qp::solve`] warm-started from the last solve's active set (a
    /// controller's next cycle, where the problem moved a little): its
    /// rows are added first, while violated, before the most violated
    /// others. The method's steps stay valid for any order of additions,
    /// so the optimum is the cold solve's; only the path is shorter.
    pub fn solve_warm(&mut self, n: usize, c: &[f64], a: &[f64], b: &[f64]) -> QpStatus {
        self.hints = self.q;
        self.hint = self.active;
        self.run(n, c, a, b)
    }

    fn run(&mut self, n: usize, c: &[f64], a: &[f64], b: &[f64]) -> QpStatus {
        let m = b.len();
        self.n = n.min(MAX_VARS);
        self.q = 0;
        self.iterations = 0;
        if n > MAX_VARS
            || m > MAX_ROWS
            || c.len() != n
            || a.len() != m * n
            || !c.iter().chain(a).chain(b).all(|v| v.is_finite())
        {
            self.x = [0.0; MAX_VARS];
            return QpStatus::BadInput;
        }
        for i in 0..n {
            self.x[i] = -c[i];
            for k in 0..n {
                self.j[i][k] = if i == k { 1.0 } else { 0.0 };
            }
        }
        let row = |i: usize| &a[i * n..(i + 1) * n];
        let slack = |x: &[f64], i: usize| b[i] - dot(row(i), x);
        // Row norms once per solve; |x| once per violation scan.
        let mut norms = [0.0f64; MAX_ROWS];
        for (i, nrm) in norms.iter_mut().enumerate().take(m) {
            *nrm = row(i).iter().map(|v| v * v).sum::<f64>().sqrt();
        }
        let scale = |xnorm: f64, i: usize| norms[i] * xnorm.max(1.0) + b[i].abs() + 1.0;
        let mut d = [0.0f64; MAX_VARS];
        let mut z = [0.0f64; MAX_VARS];
        let mut rr = [0.0f64; MAX_VARS];
        loop {
            // The most violated row (relative to its scale).
            let x = &self.x[..n];
            let xnorm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
            let mut p = usize::MAX;
            let mut worst = 0.0;
            // Warm start: the previous active rows first, while violated.
            for &i in &self.hint[..self.hints] {
                if i < m && !self.active[..self.q].contains(&i) {
                    let s = slack(x, i) / scale(xnorm, i);
                    if s < -TOL && s < worst {
                        worst = s;
                        p = i;
                    }
                }
            }
            let from_hints = p != usize::MAX;
            for i in (0..m).filter(|_| !from_hints) {
                if self.active[..self.q].contains(&i) {
                    continue;
                }
                let s = slack(x, i) / scale(xnorm, i);
                if s < -TOL && s < worst {
                    worst = s;
                    p = i;
                }
            }
            if p == usize::MAX {
                return QpStatus::Optimal;
            }
            // Rows as n . x >= b' with n = -a_p: the multiplier of the new
            // row grows from 0.
            let mut up = 0.0;
            loop {
                self.iterations += 1;
                if self.iterations > MAX_ITERATIONS {
                    return QpStatus::IterationLimit;
                }
                let np: [f64; MAX_VARS] = {
                    let mut v = [0.0; MAX_VARS];
                    for (k, x) in v.iter_mut().zip(row(p)) {
                        *k = -x;
                    }
                    v
                };
                // d = J^T n_p.
                for k in 0..n {
                    d[k] = (0..n).map(|i| self.j[i][k] * np[i]).sum();
                }
                // Primal direction z = J2 d2, dual direction r = R^-1 d1.
                for i in 0..n {
                    z[i] = (self.q..n).map(|k| self.j[i][k] * d[k]).sum();
                }
                for k in (0..self.q).rev() {
                    let mut s = d[k];
                    for l in k + 1..self.q {
                        s -= self.r[k][l] * rr[l];
                    }
                    rr[k] = s / self.r[k][k];
                }
                // Partial step: the first active multiplier to reach zero.
                let mut t1 = f64::INFINITY;
                let mut drop = usize::MAX;
                for k in 0..self.q {
                    if rr[k] > 0.0 {
                        let t = self.u[k] / rr[k];
                        if t < t1 {
                            t1 = t;
                            drop = k;
                        }
                    }
                }
                // Full step: the new row becomes tight.
                let zn = dot(&z[..n], &np[..n]);
                let znorm = z[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
                let nnorm = np[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
                let t2 = if znorm > TOL * nnorm.max(1.0) && zn > 0.0 {
                    -slack(&self.x[..n], p) / zn
                } else {
                    f64::INFINITY
                };
                let t = t1.min(t2);
                if !t.is_finite() {
                    return QpStatus::Infeasible;
                }
                if t2.is_finite() {
                    for i in 0..n {
                        self.x[i] += t * z[i];
                    }
                }
                for k in 0..self.q {
                    self.u[k] -= t * rr[k];
                }
                up += t;
                if t2 <= t1 {
                    // Add p: rotate d so that only its first q + 1 entries
                    // remain, the new column of R.
                    if !self.add(n, &mut d) {
                        // Dependent on the active rows with z = 0: cannot
                        // happen with t2 finite.
                        return QpStatus::Infeasible;
                    }
                    self.u[self.q - 1] = up;
                    self.active[self.q - 1] = p;
                    break;
                }
                self.remove(n, drop);
            }
        }
    }

    /// Append the column `d` (= J^T n) to the active factor: Givens
    /// rotations zero `d[q+1..]` (rotating J's columns alike). False when
    /// the new normal is dependent on the active ones.
    fn add(&mut self, n: usize, d: &mut [f64; MAX_VARS]) -> bool {
        let q = self.q;
        for k in (q + 1..n).rev() {
            let (a, b) = (d[k - 1], d[k]);
            if b == 0.0 {
                continue;
            }
            let h = a.hypot(b);
            let (c, s) = (a / h, b / h);
            d[k - 1] = h;
            d[k] = 0.0;
            for i in 0..n {
                let (x, y) = (self.j[i][k - 1], self.j[i][k]);
                self.j[i][k - 1] = c * x + s * y;
                self.j[i][k] = -s * x + c * y;
            }
        }
        if d[q].abs() <= TOL * d[..=q].iter().map(|v| v.abs()).fold(1.0, f64::max) {
            return false;
        }
        for k in 0..=q {
            self.r[k][q] = d[k];
        }
        self.q += 1;
        true
    }

    /// Remove the active row at position `k`: its column leaves R, and
    /// Givens rotations restore the triangle (rotating J's columns alike).
    fn remove(&mut self, n: usize, k: usize) {
        let q = self.q;
        for l in k..q - 1 {
            self.active[l] = self.active[l + 1];
            self.u[l] = self.u[l + 1];
            for i in 0..q {
                self.r[i][l] = self.r[i][l + 1];
            }
        }
        for l in k..q - 1 {
            let (a, b) = (self.r[l][l], self.r[l + 1][l]);
            if b == 0.0 {
                continue;
            }
            let h = a.hypot(b);
            let (c, s) = (a / h, b / h);
            for col in l..q - 1 {
                let (x, y) = (self.r[l][col], self.r[l + 1][col]);
                self.r[l][col] = c * x + s * y;
                self.r[l + 1][col] = -s * x + c * y;
            }
            for i in 0..n {
                let (x, y) = (self.j[i][l], self.j[i][l + 1]);
                self.j[i][l] = c * x + s * y;
                self.j[i][l + 1] = -s * x + c * y;
            }
        }
        self.q -= 1;
    }
}

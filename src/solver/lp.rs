//! A small dense simplex for `max c . z  s.t.  A z <= b` over a bounded
//! polytope, in inequality (active-set) form, made to be called many times
//! on the same polytope with different objectives.
//!
//! The state is a vertex `z`, its basis (the `k` tight, independent rows) and
//! the basis inverse. An objective is optimal at the vertex when its
//! multipliers `y = A_B^{-T} c` are all non-negative; otherwise the row with
//! the most negative multiplier leaves (Bland's rule after a streak of
//! degenerate pivots, so the method cannot cycle), the ratio test picks the
//! entering row, and the inverse is updated by Sherman-Morrison and
//! refactored every [`REFACTOR_EVERY`] pivots. Successive objectives start
//! from the previous optimum, so an incremental projection pays a few pivots
//! per direction. A first vertex comes from a phase-1 problem started at a
//! corner of a large box.
//!
//! Why hand-written: the LP has 6 variables and ~50 rows and is solved ~100
//! times per configuration from a warm start; general LP crates (interior
//! point or sparse simplex) cost more per solve than the whole projection.

/// Pivots between refactorisations of the basis inverse.
pub const REFACTOR_EVERY: usize = 24;

/// Why an LP could not be solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LpError {
    /// `{A z <= b}` is empty.
    Infeasible,
    /// The objective is unbounded, or the polytope reaches the phase-1 box.
    Unbounded,
    /// Pivot limit reached or a singular basis: numerical trouble.
    Stalled,
}

/// The simplex state on one polytope.
#[derive(Debug, Clone, Default)]
pub struct Simplex {
    k: usize,
    m: usize,
    a: Vec<f64>,
    /// The same rows column-major (`at[j * m + i] = a_ij`): the ratio test
    /// and slack updates run down columns, which vectorises.
    at: Vec<f64>,
    b: Vec<f64>,
    z: Vec<f64>,
    basis: Vec<usize>,
    in_basis: Vec<bool>,
    binv: Vec<f64>,
    slack: Vec<f64>,
    /// `a_i . d` of the last ratio test.
    ad: Vec<f64>,
    y: Vec<f64>,
    d: Vec<f64>,
    r: Vec<f64>,
    work: Vec<f64>,
    since_refactor: usize,
    /// Pivots made so far (for tuning and tests).
    pub pivots: usize,
}

impl Simplex {
    /// Dimension of `z`.
    pub fn dim(&self) -> usize {
        self.k
    }

    /// The current vertex.
    pub fn vertex(&self) -> &[f64] {
        &self.z
    }

    /// The current basis (tight rows).
    pub fn basis(&self) -> &[usize] {
        &self.basis
    }

    /// Set up `{z in R^k : a_i . z <= b_i}` (rows row-major) and find a first
    /// vertex. `radius` must exceed the polytope's extent from the origin
    /// (phase 1 starts at a corner of the box `|z_j| <= radius`).
    pub fn start(&mut self, k: usize, a: &[f64], b: &[f64], radius: f64) -> Result<(), LpError> {
        let m = b.len();
        // Phase 1 in (z, s): a_i . z - s <= b_i, |z_j| <= R, -s <= 0; max -s.
        let n = k + 1;
        let rows1 = m + 2 * k + 1;
        self.reset(n, rows1);
        for i in 0..m {
            self.a[i * n..i * n + k].copy_from_slice(&a[i * k..(i + 1) * k]);
            self.a[i * n + k] = -1.0;
            self.b[i] = b[i];
        }
        for j in 0..k {
            let (lo, hi) = (m + 2 * j, m + 2 * j + 1);
            self.a[lo * n + j] = -1.0;
            self.b[lo] = radius;
            self.a[hi * n + j] = 1.0;
            self.b[hi] = radius;
        }
        let s_row = m + 2 * k;
        self.a[s_row * n + k] = -1.0;
        self.b[s_row] = 0.0;
        // Start at the corner z = -R: the k lower box rows and the most
        // violated row (or s >= 0 when the corner is feasible).
        let worst = (0..m)
            .map(|i| {
                (
                    i,
                    -radius * a[i * k..(i + 1) * k].iter().sum::<f64>() - b[i],
                )
            })
            .max_by(|x, y| x.1.total_cmp(&y.1));
        let first = match worst {
            Some((i, v)) if v > 0.0 => i,
            _ => s_row,
        };
        let mut basis: Vec<usize> = (0..k).map(|j| m + 2 * j).collect();
        basis.push(first);
        self.set_basis(&basis)?;
        let mut c = vec![0.0; n];
        c[k] = -1.0;
        let s = -self.maximize(&c)?;
        let scale = b.iter().fold(1.0f64, |x, v| x.max(v.abs()));
        if s > 1e-9 * scale {
            return Err(LpError::Infeasible);
        }
        // A vertex of the original polytope: k independent original rows of
        // the phase-1 basis (box rows there mean the box is too small).
        let cand: Vec<usize> = self.basis.iter().copied().filter(|&i| i < m).collect();
        if self.basis.iter().any(|&i| i >= m && i < s_row) {
            return Err(LpError::Unbounded);
        }
        let rows: Vec<f64> = cand
            .iter()
            .flat_map(|&i| a[i * k..(i + 1) * k].iter().copied())
            .collect();
        let tol = crate::tolerance::Tolerances::default();
        let pick = crate::polytope::linalg::independent_rows(&rows, k, 0..cand.len(), k, &tol);
        if pick.len() < k {
            return Err(LpError::Stalled);
        }
        let basis: Vec<usize> = pick.iter().map(|&p| cand[p]).collect();
        self.reset(k, m);
        self.a.copy_from_slice(a);
        self.b.copy_from_slice(b);
        self.set_basis(&basis)
    }

    fn reset(&mut self, k: usize, m: usize) {
        self.k = k;
        self.m = m;
        self.a.clear();
        self.a.resize(m * k, 0.0);
        self.b.clear();
        self.b.resize(m, 0.0);
        self.z.clear();
        self.z.resize(k, 0.0);
        self.in_basis.clear();
        self.in_basis.resize(m, false);
        self.binv.clear();
        self.binv.resize(k * k, 0.0);
        self.slack.clear();
        self.slack.resize(m, 0.0);
        self.ad.clear();
        self.ad.resize(m, 0.0);
        for v in [&mut self.y, &mut self.d, &mut self.r] {
            v.clear();
            v.resize(k, 0.0);
        }
    }

    /// Make `basis` the current basis: invert it and move to its vertex.
    fn set_basis(&mut self, basis: &[usize]) -> Result<(), LpError> {
        let (k, m) = (self.k, self.m);
        self.at.clear();
        self.at.resize(k * m, 0.0);
        for i in 0..m {
            for j in 0..k {
                self.at[j * m + i] = self.a[i * k + j];
            }
        }
        self.basis.clear();
        self.basis.extend_from_slice(basis);
        self.in_basis.iter_mut().for_each(|v| *v = false);
        for &i in basis {
            self.in_basis[i] = true;
        }
        self.refactor()
    }

    /// Recompute the basis inverse (Gauss-Jordan, partial pivoting), the
    /// vertex and the slacks from scratch.
    fn refactor(&mut self) -> Result<(), LpError> {
        let k = self.k;
        self.work.clear();
        self.work.resize(2 * k * k, 0.0);
        let w = 2 * k;
        for (j, &i) in self.basis.iter().enumerate() {
            self.work[j * w..j * w + k].copy_from_slice(&self.a[i * k..(i + 1) * k]);
            self.work[j * w + k + j] = 1.0;
        }
        for c in 0..k {
            let p = (c..k)
                .max_by(|&x, &y| {
                    self.work[x * w + c]
                        .abs()
                        .total_cmp(&self.work[y * w + c].abs())
                })
                .unwrap_or(c);
            let piv = self.work[p * w + c];
            if piv.abs() < 1e-14 {
                return Err(LpError::Stalled);
            }
            if p != c {
                for q in 0..w {
                    self.work.swap(p * w + q, c * w + q);
                }
            }
            for q in 0..w {
                self.work[c * w + q] /= piv;
            }
            for r in 0..k {
                if r != c {
                    let f = self.work[r * w + c];
                    if f != 0.0 {
                        for q in 0..w {
                            self.work[r * w + q] -= f * self.work[c * w + q];
                        }
                    }
                }
            }
        }
        // work = [I | A_B^{-1}].
        for r in 0..k {
            self.binv[r * k..(r + 1) * k].copy_from_slice(&self.work[r * w + k..(r + 1) * w]);
        }
        // z = A_B^{-1} b_B.
        for r in 0..k {
            let mut s = 0.0;
            for (j, &i) in self.basis.iter().enumerate() {
                s += self.binv[r * k + j] * self.b[i];
            }
            self.z[r] = s;
        }
        for i in 0..self.m {
            let az: f64 = self.a[i * k..(i + 1) * k]
                .iter()
                .zip(&self.z)
                .map(|(x, y)| x * y)
                .sum();
            self.slack[i] = self.b[i] - az;
        }
        self.since_refactor = 0;
        Ok(())
    }

    /// Maximise `c . z` from the current vertex; returns the optimum. The
    /// optimal vertex is then [`Simplex::vertex`].
    pub fn maximize(&mut self, c: &[f64]) -> Result<f64, LpError> {
        let k = self.k;
        let cscale = c.iter().fold(0.0f64, |x, v| x.max(v.abs())).max(1e-300);
        let mut degenerate_streak = 0usize;
        for _ in 0..(50 * (self.m + k) + 100) {
            // Multipliers y = A_B^{-T} c.
            self.y.iter_mut().for_each(|v| *v = 0.0);
            for (r, &cr) in c.iter().enumerate() {
                for (y, b) in self.y.iter_mut().zip(&self.binv[r * k..(r + 1) * k]) {
                    *y += b * cr;
                }
            }
            let bland = degenerate_streak > 8;
            let eps_y = 1e-12 * cscale;
            let leave = if bland {
                (0..k)
                    .filter(|&j| self.y[j] < -eps_y)
                    .min_by_key(|&j| self.basis[j])
            } else {
                (0..k)
                    .filter(|&j| self.y[j] < -eps_y)
                    .min_by(|&x, &y| self.y[x].total_cmp(&self.y[y]))
            };
            let Some(j) = leave else {
                return Ok(c.iter().zip(&self.z).map(|(x, y)| x * y).sum());
            };
            // Direction d = -A_B^{-1} e_j.
            for r in 0..k {
                self.d[r] = -self.binv[r * k + j];
            }
            let dnorm = self.d.iter().fold(0.0f64, |x, v| x.max(v.abs()));
            let eps_p = 1e-11 * dnorm;
            // a_i . d for every row at once, column by column.
            let m = self.m;
            self.ad.iter_mut().for_each(|v| *v = 0.0);
            for (j, &dj) in self.d.iter().enumerate() {
                if dj != 0.0 {
                    for (v, a) in self.ad.iter_mut().zip(&self.at[j * m..(j + 1) * m]) {
                        *v += dj * a;
                    }
                }
            }
            let mut enter: Option<(usize, f64, f64)> = None;
            for i in 0..m {
                let ad = self.ad[i];
                if self.in_basis[i] || ad <= eps_p {
                    continue;
                }
                let t = self.slack[i].max(0.0) / ad;
                let better = match enter {
                    None => true,
                    Some((bi, bt, bad)) => {
                        if bland {
                            t < bt - 1e-15 * (1.0 + bt) || (t <= bt + 1e-15 * (1.0 + bt) && i < bi)
                        } else {
                            // Among ties, prefer the larger |a . d| (stability).
                            t < bt - 1e-15 * (1.0 + bt)
                                || (t <= bt + 1e-15 * (1.0 + bt) && ad > bad)
                        }
                    }
                };
                if better {
                    enter = Some((i, t, ad));
                }
            }
            let Some((ie, t, ad)) = enter else {
                return Err(LpError::Unbounded);
            };
            degenerate_streak = if t <= 1e-13 { degenerate_streak + 1 } else { 0 };
            self.pivot(j, ie, t, ad)?;
        }
        Err(LpError::Stalled)
    }

    /// Replace basis row `j` by row `ie`, moving `t` along `d`.
    fn pivot(&mut self, j: usize, ie: usize, t: f64, ad: f64) -> Result<(), LpError> {
        let k = self.k;
        self.pivots += 1;
        let leaving = self.basis[j];
        self.basis[j] = ie;
        self.in_basis[leaving] = false;
        self.in_basis[ie] = true;
        self.since_refactor += 1;
        if self.since_refactor >= REFACTOR_EVERY {
            return self.refactor();
        }
        for r in 0..k {
            self.z[r] += t * self.d[r];
        }
        for (s, ad) in self.slack.iter_mut().zip(&self.ad) {
            *s -= t * ad;
        }
        self.slack[ie] = 0.0;
        // Sherman-Morrison for replacing row j by w = a_ie:
        // Binv' = Binv - u v^T / den, u = Binv e_j = -d, v^T = w^T Binv - e_j^T,
        // den = w . u = -ad.
        let den = -ad;
        if den.abs() < 1e-14 {
            return self.refactor();
        }
        for q in 0..k {
            let mut s = 0.0;
            for p in 0..k {
                s += self.a[ie * k + p] * self.binv[p * k + q];
            }
            self.r[q] = s - if q == j { 1.0 } else { 0.0 };
        }
        for p in 0..k {
            let up = -self.d[p] / den;
            if up != 0.0 {
                for q in 0..k {
                    self.binv[p * k + q] -= up * self.r[q];
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube(k: usize) -> (Vec<f64>, Vec<f64>) {
        let mut a = vec![0.0; 2 * k * k];
        let mut b = vec![0.0; 2 * k];
        for j in 0..k {
            a[(2 * j) * k + j] = 1.0;
            a[(2 * j + 1) * k + j] = -1.0;
            b[2 * j] = 1.0 + j as f64;
            b[2 * j + 1] = 2.0;
        }
        (a, b)
    }

    #[test]
    fn box_support_values() {
        let (a, b) = cube(4);
        let mut s = Simplex::default();
        s.start(4, &a, &b, 1e3).unwrap();
        let v = s.maximize(&[1.0, 1.0, -1.0, 0.5]).unwrap();
        assert!((v - (1.0 + 2.0 + 2.0 + 0.5 * 4.0)).abs() < 1e-12, "{v}");
        let v = s.maximize(&[-1.0, 0.0, 0.0, 0.0]).unwrap();
        assert!((v - 2.0).abs() < 1e-12);
    }

    #[test]
    fn infeasible_and_degenerate() {
        // x <= -1 and -x <= -1: empty.
        let mut s = Simplex::default();
        assert_eq!(
            s.start(1, &[1.0, -1.0], &[-1.0, -1.0], 1e3),
            Err(LpError::Infeasible)
        );
        // A pyramid apex where many rows meet (degenerate vertex).
        let m = 12;
        let mut a = Vec::new();
        let mut b = Vec::new();
        for i in 0..m {
            let th = 2.0 * std::f64::consts::PI * i as f64 / m as f64;
            a.extend([th.cos(), th.sin(), 1.0]);
            b.push(1.0);
        }
        a.extend([0.0, 0.0, -1.0]);
        b.push(0.0);
        let mut s = Simplex::default();
        s.start(3, &a, &b, 1e3).unwrap();
        assert!((s.maximize(&[0.0, 0.0, 1.0]).unwrap() - 1.0).abs() < 1e-12);
        let v = s.maximize(&[1.0, 0.0, 0.0]).unwrap();
        assert!((v - 1.0).abs() < 1e-12, "{v}");
    }
}

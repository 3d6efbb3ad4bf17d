//! The static problem of one configuration, in the terms of
//! `docs/ffp-model.md`: every leg's contact point, Jacobian, gravity torque
//! and torque box, the stance legs' friction, the robot's mass and CoM, as
//! halfspaces on forces. Both solution methods start from here.

use std::ops::AddAssign;

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::config::{Config, Halfspace, LegRole};
use crate::friction;
use crate::kinematics::Workspace;
use crate::polytope::HRep;
use crate::robot::Model;

/// One leg's statics: `tau = g - J^T lambda` within `[lo, hi]`.
#[derive(Debug, Clone, Default)]
pub struct LegStatics {
    /// Model leg index.
    pub leg: usize,
    /// Contact point, world (m).
    pub p: Vector3<f64>,
    /// Contact Jacobian, world, 3x3 (m/rad).
    pub jac: Matrix3<f64>,
    /// Gravity torques of the leg's joints (Nm).
    pub g: Vector3<f64>,
    /// Lower torque limits (Nm).
    pub lo: Vector3<f64>,
    /// Upper torque limits (Nm).
    pub hi: Vector3<f64>,
    /// Contact normal, world, unit.
    pub normal: Vector3<f64>,
    /// Friction coefficient (stance legs).
    pub mu: f64,
}

impl LegStatics {
    /// Torque-box rows `a . lambda <= b` on the force the ground exerts on
    /// this foot: `-J^T lambda <= hi - g` and `J^T lambda <= g - lo`.
    pub fn torque_rows(&self) -> [(Vector3<f64>, f64); 6] {
        let c = |j: usize| self.jac.column(j).into_owned();
        [
            (-c(0), self.hi[0] - self.g[0]),
            (-c(1), self.hi[1] - self.g[1]),
            (-c(2), self.hi[2] - self.g[2]),
            (c(0), self.g[0] - self.lo[0]),
            (c(1), self.g[1] - self.lo[1]),
            (c(2), self.g[2] - self.lo[2]),
        ]
    }

    /// Rows of the leg's feasible contact force polytope `FCP_i`: torque box
    /// and, for a stance leg, its `m`-face friction pyramid and unilaterality.
    pub fn fcp_rows(&self, pyramid_faces: usize) -> Vec<(Vector3<f64>, f64)> {
        let mut rows: Vec<(Vector3<f64>, f64)> = Vec::with_capacity(6 + pyramid_faces);
        rows.extend_from_slice(&self.torque_rows());
        rows.extend(friction::pyramid_rows(&self.normal, self.mu, pyramid_faces).map(|a| (a, 0.0)));
        rows
    }

    /// [`LegStatics::fcp_rows`] without rows the others imply: the
    /// unilateral row when the pyramid has a positive friction coefficient
    /// and at least three faces (the faces' rows sum to a positive multiple
    /// of it), and every torque-box row whose halfspace holds the whole
    /// pyramid (`b >= 0` and `a . r < 0` on every edge ray `r`; a knee
    /// limit that only pulling could reach, say). The set is the same; the
    /// projection's LP works on fewer rows (3-6 of 51 on ANYmal).
    pub fn fcp_rows_pruned(&self, pyramid_faces: usize) -> Vec<(Vector3<f64>, f64)> {
        let mut rows = Vec::with_capacity(6 + pyramid_faces);
        self.for_each_fcp_row_pruned(pyramid_faces, |a, b| rows.push((a, b)));
        rows
    }

    /// The rows of [`LegStatics::fcp_rows_pruned`], in its order, handed to
    /// `emit` one at a time: no allocation (the solve's path).
    pub fn for_each_fcp_row_pruned(
        &self,
        pyramid_faces: usize,
        mut emit: impl FnMut(Vector3<f64>, f64),
    ) {
        self.for_each_fcp_row_pruned_indexed(pyramid_faces, |_, a, b| emit(a, b));
    }

    /// [`LegStatics::for_each_fcp_row_pruned`] with each row's index in
    /// [`LegStatics::fcp_rows`] (torque rows 0-5, pyramid face `k` at
    /// `6 + k`): a name for the row that pruning does not shift, by which a
    /// warm start finds its saved bases' rows again.
    pub fn for_each_fcp_row_pruned_indexed(
        &self,
        pyramid_faces: usize,
        mut emit: impl FnMut(usize, Vector3<f64>, f64),
    ) {
        let m = pyramid_faces;
        if m < 3 || self.mu <= 0.0 {
            for (i, (a, b)) in self.fcp_rows(m).into_iter().enumerate() {
                emit(i, a, b);
            }
            return;
        }
        let pyramid = friction::Pyramid::new(&self.normal, self.mu, m);
        // Edge ray k: adjacent faces k and k + 1 meet in a ray on the
        // normal's side; made when a row needs it (only the rows that hold
        // the cone test all m).
        let edge = |k: usize| {
            let r = pyramid.face(k).cross(&pyramid.face((k + 1) % m));
            if r.dot(&self.normal) < 0.0 { -r } else { r }
        };
        let holds_cone = |a: &Vector3<f64>, b: f64| {
            b >= 0.0
                && (0..m).all(|k| {
                    let r = edge(k);
                    a.dot(&r) < -1e-12 * a.norm() * r.norm()
                })
        };
        for (i, (a, b)) in self.torque_rows().into_iter().enumerate() {
            if !holds_cone(&a, b) {
                emit(i, a, b);
            }
        }
        for k in 0..m {
            emit(6 + k, pyramid.face(k), 0.0);
        }
    }
}

/// Everything a solve needs, extracted from an evaluated model.
#[derive(Debug, Clone, Default)]
pub struct Problem {
    /// Total mass (kg).
    pub mass: f64,
    /// Centre of mass, world (m).
    pub com: Vector3<f64>,
    /// Gravity, world (m/s^2).
    pub gravity: Vector3<f64>,
    /// The manipulating leg.
    pub manip: LegStatics,
    /// The stance legs, in the configuration's order.
    pub stance: Vec<LegStatics>,
    /// Legs that neither stand nor manipulate and cannot hold themselves
    /// (gravity torque outside the torque box): names the first, if any.
    pub unsupported_free_leg: Option<usize>,
    /// Extra bounds on the manipulating foot's force.
    pub extra: Vec<Halfspace>,
    /// Faces of the friction pyramid.
    pub pyramid_faces: usize,
}

fn cross_matrix(p: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -p.z, p.y, p.z, 0.0, -p.x, -p.y, p.x, 0.0)
}

/// What [`Problem::force_coordinate_rows`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceRows {
    /// The rows and the map are written.
    Written,
    /// A row constant in the coordinates is violated: the set is empty.
    /// The first such row's key (as [`Problem::force_coordinate_rows_keyed`]
    /// names rows) and by how much it is violated: its offset over its
    /// normal's length in the force (N), or the offset itself (the row's
    /// unit, N m for a torque row) when that normal is zero.
    Empty {
        /// The violated row's key.
        key: u32,
        /// Its violation.
        violation: f64,
    },
    /// Not three stance legs spanning a triangle: the general elimination
    /// serves this problem.
    NotServed,
}

impl Problem {
    /// Build from a workspace on which [`crate::statics::evaluate`] ran for `config`.
    pub fn new(model: &Model, ws: &Workspace, config: &Config) -> Problem {
        let mut p = Problem::default();
        p.update(model, ws, config);
        p
    }

    /// [`Problem::new`] into `self`, reusing its lists: no allocation once
    /// they hold as many stance legs and extra bounds as `config`.
    pub fn update(&mut self, model: &Model, ws: &Workspace, config: &Config) {
        let leg = |l: usize| {
            let joints = model.legs()[l].joints;
            let lim = |k: usize, s: usize| config.torque_limits[joints[k]][s];
            LegStatics {
                leg: l,
                p: ws.contacts[l],
                jac: ws.jacobians[l],
                g: Vector3::new(
                    ws.gravity_torques[joints[0]],
                    ws.gravity_torques[joints[1]],
                    ws.gravity_torques[joints[2]],
                ),
                lo: Vector3::new(lim(0, 0), lim(1, 0), lim(2, 0)),
                hi: Vector3::new(lim(0, 1), lim(1, 1), lim(2, 1)),
                normal: config.contact_normals[l],
                mu: config.mu[l],
            }
        };
        self.unsupported_free_leg = (0..model.legs().len()).find(|&l| {
            config.role(l) == LegRole::Free && {
                let s = leg(l);
                (0..3).any(|k| s.g[k] < s.lo[k] || s.g[k] > s.hi[k])
            }
        });
        self.mass = ws.mass();
        self.com = ws.com();
        self.gravity = config.gravity;
        self.manip = leg(config.manip_leg);
        self.stance.clear();
        self.stance
            .extend(config.stance_legs.iter().map(|&l| leg(l)));
        self.extra.clone_from(&config.extra_force_halfspaces);
        self.pyramid_faces = config.pyramid_faces;
    }

    /// Rows `a . f <= b` on the manipulating foot's force `f = -lambda_0`:
    /// its torque box (`tau_0 = g_0 + J_0^T f`) and the extra halfspaces.
    pub fn manip_rows(&self) -> Vec<(Vector3<f64>, f64)> {
        let mut rows = Vec::with_capacity(6 + self.extra.len());
        self.for_each_manip_row(|a, b| rows.push((a, b)));
        rows
    }

    /// The rows of [`Problem::manip_rows`], in its order, handed to `emit`
    /// one at a time: no allocation.
    pub fn for_each_manip_row(&self, mut emit: impl FnMut(Vector3<f64>, f64)) {
        for (a, b) in self.manip.torque_rows() {
            emit(-a, b);
        }
        for h in &self.extra {
            emit(h.normal, h.offset);
        }
    }

    /// The weight `m g` (N).
    pub fn weight(&self) -> Vector3<f64> {
        self.gravity * self.mass
    }

    /// The lifted polytope in `x = (f, lambda_s1, lambda_s2, ...)`: all rows,
    /// and the six equilibrium equalities
    /// `sum lambda_i - f = -m g`, `sum p_i x lambda_i - p_0 x f = -c x m g`.
    pub fn lifted_hrep(&self) -> HRep {
        self.lift(false)
    }

    /// [`Problem::lifted_hrep`] without the stance rows that the others
    /// imply ([`LegStatics::fcp_rows_pruned`]): the same polytope, fewer
    /// rows for the projection's LP.
    pub fn lifted_hrep_pruned(&self) -> HRep {
        self.lift(true)
    }

    /// The pruned lift ([`Problem::lifted_hrep_pruned`]) with its six
    /// equalities solved in closed form, for three stance legs whose feet
    /// span a triangle. In the coordinates `y = (f, t)`, `t` the internal
    /// forces along the triangle's edges (pairs of opposite forces on two
    /// feet, which change neither the net force nor the moment), every
    /// stance force is `lambda_i = L_i f + N_i t + lambda0_i`; the rows are
    /// written in `z = R y`, `R` the Cholesky factor of the metric `y` has
    /// in `(f, lambda)`, so that `z` is orthonormal there as the general
    /// elimination's coordinates are (the LP's steepest-edge pricing
    /// measures edges in them: in `y` it makes more pivots, see
    /// BENCHMARKS.md).
    ///
    /// Writes the rows `n . z <= b` (unit `n`, 6 each) and `fmap`
    /// (`f = fmap z`, 3 x 6 row-major) and returns [`ForceRows::Written`];
    /// [`ForceRows::Empty`] when a row constant in `z` is violated
    /// (`feasibility` relative slack); [`ForceRows::NotServed`] for other
    /// stance sets, which the general elimination serves.
    ///
    /// Why: the general elimination (an orthonormal null space of the
    /// equalities, each 12-D row projected on it) was a sizeable part of a
    /// solve (BENCHMARKS.md);
    /// here each row is a few 3 x 3 and one 6 x 6 triangular product.
    pub fn force_coordinate_rows(
        &self,
        normals: &mut Vec<f64>,
        offsets: &mut Vec<f64>,
        fmap: &mut [f64; 18],
        feasibility: f64,
    ) -> ForceRows {
        self.force_coordinate_rows_keyed(normals, offsets, fmap, feasibility, &mut Vec::new())
    }

    /// [`Problem::force_coordinate_rows`], with a key per written row in
    /// `keys`, increasing: the manipulating leg's rows by their index in
    /// [`Problem::manip_rows`], stance slot `s`'s as `(s + 1) << 16` plus
    /// the row's index in [`LegStatics::fcp_rows`]. The same physical row
    /// has the same key from one configuration to the next, whichever rows
    /// pruning dropped.
    pub fn force_coordinate_rows_keyed(
        &self,
        normals: &mut Vec<f64>,
        offsets: &mut Vec<f64>,
        fmap: &mut [f64; 18],
        feasibility: f64,
        keys: &mut Vec<u32>,
    ) -> ForceRows {
        normals.clear();
        offsets.clear();
        keys.clear();
        let [s1, s2, s3] = self.stance.as_slice() else {
            return ForceRows::NotServed;
        };
        let (p1, p2, p3) = (s1.p, s2.p, s3.p);
        let (e12, e23, e31) = (p2 - p1, p3 - p2, p1 - p3);
        let longest = e12.norm().max(e23.norm()).max(e31.norm());
        // Nearly collinear feet leave the moment about their line to
        // rounding: the general path decides those.
        let area = e12.cross(&e23).norm();
        if area.partial_cmp(&(1e-6 * longest * longest)) != Some(std::cmp::Ordering::Greater) {
            return ForceRows::NotServed;
        }
        let (u12, u23, u31) = (e12.normalize(), e23.normalize(), e31.normalize());
        // Moments about the feet's centroid: then the forces' part of the
        // solution is a third of the net force each.
        let c = (p1 + p2 + p3) / 3.0;
        let q = [p1 - c, p2 - c, p3 - c];
        let b = q.iter().fold(Matrix3::zeros(), |m, qi| {
            m + Matrix3::identity() * qi.norm_squared() - qi * qi.transpose()
        });
        let Some(binv) = b.try_inverse() else {
            return ForceRows::NotServed;
        };
        let w = self.weight();
        let q0x = cross_matrix(&(self.manip.p - c));
        let yw = binv * (self.com - c).cross(&w);
        let third = Matrix3::identity() / 3.0;
        // Per stance foot: lambda_i = L_i f + N_i t + lambda0_i, with
        // lambda_i = f / 3 - w / 3 - q_i x B^-1 (q0 x f - (com - c) x w) for
        // t = 0, and the internal forces' directions as the columns of N_i
        // (t1 on edge 12, t2 on 23, t3 on 31).
        let internal = [
            Matrix3::from_columns(&[u12, Vector3::zeros(), -u31]),
            Matrix3::from_columns(&[-u12, u23, Vector3::zeros()]),
            Matrix3::from_columns(&[Vector3::zeros(), -u23, u31]),
        ];
        let maps: [(Matrix3<f64>, Vector3<f64>); 3] = std::array::from_fn(|i| {
            let qx = cross_matrix(&q[i]);
            (third - qx * binv * q0x, -w / 3.0 + qx * yw)
        });
        // The metric of y in (f, lambda): M^T M for M = [I 0; L_i N_i].
        let mut g = Matrix6::<f64>::identity();
        for ((l, _), n) in maps.iter().zip(&internal) {
            let ft = l.transpose() * n;
            g.fixed_view_mut::<3, 3>(0, 0).add_assign(l.transpose() * l);
            g.fixed_view_mut::<3, 3>(0, 3).add_assign(ft);
            g.fixed_view_mut::<3, 3>(3, 0).add_assign(ft.transpose());
            g.fixed_view_mut::<3, 3>(3, 3).add_assign(n.transpose() * n);
        }
        // g = C C^T; z = C^T y, so a row n . y is (C^-1 n) . z and
        // f = y[0..3] = (C^-T z)[0..3].
        let Some(cinv) = g.cholesky().and_then(|c| c.l().try_inverse()) else {
            return ForceRows::NotServed;
        };
        for r in 0..3 {
            for j in 0..6 {
                fmap[r * 6 + j] = cinv[(j, r)];
            }
        }
        let mut violated: Option<(u32, f64)> = None;
        let mut push = |key: u32, n: Vector6<f64>, off: f64, an: f64, scale: f64| {
            let n = cinv * n;
            let nz = n.norm();
            if nz.partial_cmp(&(1e-12 * an)) != Some(std::cmp::Ordering::Greater) {
                // Constant on the coordinates: 0 <= off.
                let slack = if an > 0.0 { off / an } else { off };
                let holds = slack >= -feasibility * (1.0 + scale);
                if !holds && violated.is_none() {
                    violated = Some((key, -slack));
                }
                return holds;
            }
            let inv = 1.0 / nz;
            normals.extend(n.iter().map(|x| x * inv));
            offsets.push(off * inv);
            keys.push(key);
            true
        };
        let mut feasible = true;
        let mut key = 0;
        self.for_each_manip_row(|a, bound| {
            let n = Vector6::new(a[0], a[1], a[2], 0.0, 0.0, 0.0);
            feasible &= push(key, n, bound, a.norm(), 0.0);
            key += 1;
        });
        for (slot, ((s, (l, lambda0)), nmat)) in
            self.stance.iter().zip(&maps).zip(&internal).enumerate()
        {
            let base = (slot as u32 + 1) << 16;
            s.for_each_fcp_row_pruned_indexed(self.pyramid_faces, |i, a, bound| {
                let (nf, nt) = (l.transpose() * a, nmat.transpose() * a);
                let n = Vector6::new(nf[0], nf[1], nf[2], nt[0], nt[1], nt[2]);
                let off = bound - a.dot(lambda0);
                feasible &= push(base + i as u32, n, off, a.norm(), lambda0.norm());
            });
        }
        match violated {
            Some((key, violation)) if !feasible => ForceRows::Empty { key, violation },
            _ => ForceRows::Written,
        }
    }

    /// The keys of [`Problem::lifted_hrep_pruned`]'s inequality rows, in
    /// its order (the scheme of [`Problem::force_coordinate_rows_keyed`]).
    pub fn lifted_pruned_keys(&self) -> Vec<u32> {
        let mut keys: Vec<u32> = (0..(6 + self.extra.len()) as u32).collect();
        for (slot, s) in self.stance.iter().enumerate() {
            let base = (slot as u32 + 1) << 16;
            s.for_each_fcp_row_pruned_indexed(self.pyramid_faces, |i, _, _| {
                keys.push(base + i as u32)
            });
        }
        keys
    }

    fn lift(&self, pruned: bool) -> HRep {
        let k = self.stance.len();
        let d = 3 + 3 * k;
        let rows = 6 + self.extra.len() + k * (6 + self.pyramid_faces);
        let mut h = HRep::with_capacity(d, rows, 6);
        let mut row = vec![0.0; d];
        for (a, b) in self.manip_rows() {
            row.fill(0.0);
            row[..3].copy_from_slice(a.as_slice());
            h.push(&row, b);
        }
        for (i, s) in self.stance.iter().enumerate() {
            let fcp = if pruned {
                s.fcp_rows_pruned(self.pyramid_faces)
            } else {
                s.fcp_rows(self.pyramid_faces)
            };
            for (a, b) in fcp {
                row.fill(0.0);
                row[3 + 3 * i..6 + 3 * i].copy_from_slice(a.as_slice());
                h.push(&row, b);
            }
        }
        let w = self.weight();
        let moment = -self.com.cross(&w);
        let p0x = cross_matrix(&self.manip.p);
        for r in 0..3 {
            row.fill(0.0);
            row[r] = -1.0;
            for i in 0..k {
                row[3 + 3 * i + r] = 1.0;
            }
            h.push_eq(&row, -w[r]);
        }
        for r in 0..3 {
            row.fill(0.0);
            for c in 0..3 {
                row[c] = -p0x[(r, c)];
            }
            for (i, s) in self.stance.iter().enumerate() {
                let px = cross_matrix(&s.p);
                for c in 0..3 {
                    row[3 + 3 * i + c] = px[(r, c)];
                }
            }
            h.push_eq(&row, moment[r]);
        }
        h
    }
}

//! One case in MuJoCo: the compiled model and its data, with the maps
//! between ffp's coordinates and MuJoCo's.
//!
//! ffp's generalised velocity is the base twist in the base frame, then the
//! joints in model order (`docs/ffp-model.md`); MuJoCo's free joint takes
//! the base origin's linear velocity in the world frame and the angular
//! velocity in the base frame, and its joints come in MJCF tree order. So
//! `v_mj = T v_ffp` with `T` a rotation on the first three entries and a
//! permutation on the joints, Jacobians map as `J_ffp = J_mj T` and
//! generalised forces as `f_ffp = T^T f_mj`.

use std::sync::Arc;

use ffp::Case;
use mujoco_rs::prelude::*;
use nalgebra::{DMatrix, Isometry3, Matrix3, Vector3};

use crate::mjcf::{self, FootGeom, MjcfError, Physics, Wall};

/// Why a case cannot be simulated.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The model cannot be written as MJCF.
    #[error(transparent)]
    Mjcf(#[from] MjcfError),
    /// MuJoCo refused the generated model.
    #[error("MuJoCo refused the generated model: {0}")]
    Compile(String),
    /// A name of the model is missing from the compiled one.
    #[error("the compiled model has no {0} named {1}")]
    Missing(&'static str, String),
}

/// A case in MuJoCo.
pub struct World {
    /// The case.
    pub case: Case,
    /// The MJCF it was built from.
    pub xml: String,
    /// The foot spheres.
    pub feet: Vec<FootGeom>,
    /// MuJoCo's data (with its model).
    pub data: MjData<Arc<MjModel>>,
    /// MuJoCo body id of each model body.
    pub body_id: Vec<usize>,
    /// `qpos` and `qvel` address of each model joint.
    pub joint_qpos: Vec<usize>,
    /// See `joint_qpos`.
    pub joint_dof: Vec<usize>,
    /// Actuator id of each model joint.
    pub actuator: Vec<usize>,
}

impl World {
    /// Build the case's MJCF, compile it and put the robot in the case's
    /// configuration (at rest).
    pub fn new(case: &Case, physics: &Physics) -> Result<World, WorldError> {
        World::build(case, physics, None)
    }

    /// [`World::new`] with a wall for the manipulating foot.
    pub fn with_wall(case: &Case, physics: &Physics, wall: &Wall) -> Result<World, WorldError> {
        World::build(case, physics, Some(wall))
    }

    fn build(case: &Case, physics: &Physics, wall: Option<&Wall>) -> Result<World, WorldError> {
        let radii: Vec<Option<f64>> = mjcf::urdf_foot_spheres(case)
            .into_iter()
            .map(|s| s.map(|(r, _)| r))
            .collect();
        let feet = mjcf::foot_geoms(&case.model, &case.config, &radii, physics);
        let xml = mjcf::mjcf(&case.model, &case.config, &feet, physics, wall)?;
        let model =
            MjModel::from_xml_string(&xml).map_err(|e| WorldError::Compile(e.to_string()))?;
        let model = Arc::new(model);
        let find = |kind: MjtObjBase, what: &'static str, name: &str| {
            model
                .name_to_id(kind, name)
                .ok_or_else(|| WorldError::Missing(what, name.to_string()))
        };
        let body_id = case
            .model
            .bodies()
            .iter()
            .map(|b| find(MjtObjBase::mjOBJ_BODY, "body", &b.name))
            .collect::<Result<Vec<_>, _>>()?;
        let mut joint_qpos = Vec::new();
        let mut joint_dof = Vec::new();
        let mut actuator = Vec::new();
        for j in case.model.joints() {
            let id = find(MjtObjBase::mjOBJ_JOINT, "joint", &j.name)?;
            joint_qpos.push(model.jnt_qposadr()[id] as usize);
            joint_dof.push(model.jnt_dofadr()[id] as usize);
            actuator.push(find(MjtObjBase::mjOBJ_ACTUATOR, "actuator", &j.name)?);
        }
        let data = MjData::new(model);
        let mut world = World {
            case: case.clone(),
            xml,
            feet,
            data,
            body_id,
            joint_qpos,
            joint_dof,
            actuator,
        };
        world.set_state(
            &case.config.world_from_base,
            &case.config.q,
            &vec![0.0; 6 + case.model.nq()],
        );
        Ok(world)
    }

    /// Number of velocity coordinates.
    pub fn nv(&self) -> usize {
        6 + self.case.model.nq()
    }

    /// Put the robot at `pose`, joint angles `q` and ffp velocity `v`, and
    /// run MuJoCo's forward pass.
    pub fn set_state(&mut self, pose: &Isometry3<f64>, q: &[f64], v: &[f64]) {
        let t = pose.translation.vector;
        let r = pose.rotation;
        let lin = r * Vector3::new(v[0], v[1], v[2]);
        {
            let qpos = self.data.qpos_mut();
            qpos[..3].copy_from_slice(t.as_slice());
            qpos[3..7].copy_from_slice(&[r.w, r.i, r.j, r.k]);
            for (k, &a) in self.joint_qpos.iter().enumerate() {
                qpos[a] = q[k];
            }
        }
        let qvel = self.data.qvel_mut();
        qvel[..3].copy_from_slice(lin.as_slice());
        qvel[3..6].copy_from_slice(&v[3..6]);
        for (k, &a) in self.joint_dof.iter().enumerate() {
            qvel[a] = v[6 + k];
        }
        self.data.forward();
    }

    /// The base pose, joint angles and ffp velocity MuJoCo holds now.
    pub fn state(&self) -> (Isometry3<f64>, Vec<f64>, Vec<f64>) {
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        let rot = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            qpos[3], qpos[4], qpos[5], qpos[6],
        ));
        let pose = Isometry3::from_parts(Vector3::new(qpos[0], qpos[1], qpos[2]).into(), rot);
        let q = self.joint_qpos.iter().map(|&a| qpos[a]).collect();
        let lin = rot.inverse() * Vector3::new(qvel[0], qvel[1], qvel[2]);
        let mut v = vec![lin.x, lin.y, lin.z, qvel[3], qvel[4], qvel[5]];
        v.extend(self.joint_dof.iter().map(|&a| qvel[a]));
        (pose, q, v)
    }

    /// The base rotation now (world from base).
    fn base_rotation(&self) -> Matrix3<f64> {
        self.state().0.rotation.to_rotation_matrix().into_inner()
    }

    /// A MuJoCo Jacobian (rows x nv, row-major) in ffp's coordinates.
    pub fn to_ffp_jacobian(&self, rows: usize, mj: &[f64]) -> DMatrix<f64> {
        let nv_mj = self.data.model().ffi().nv as usize;
        let r = self.base_rotation();
        let mut out = DMatrix::zeros(rows, self.nv());
        for i in 0..rows {
            let row = &mj[i * nv_mj..(i + 1) * nv_mj];
            let lin = Vector3::new(row[0], row[1], row[2]).transpose() * r;
            for c in 0..3 {
                out[(i, c)] = lin[c];
                out[(i, 3 + c)] = row[3 + c];
            }
            for (k, &a) in self.joint_dof.iter().enumerate() {
                out[(i, 6 + k)] = row[a];
            }
        }
        out
    }

    /// A MuJoCo generalised force in ffp's coordinates.
    pub fn to_ffp_force(&self, mj: &[f64]) -> Vec<f64> {
        let r = self.base_rotation();
        let lin = r.transpose() * Vector3::new(mj[0], mj[1], mj[2]);
        let mut f = vec![lin.x, lin.y, lin.z, mj[3], mj[4], mj[5]];
        f.extend(self.joint_dof.iter().map(|&a| mj[a]));
        f
    }

    /// Total mass (kg) and CoM (world) as MuJoCo has them.
    pub fn mass_and_com(&self) -> (f64, Vector3<f64>) {
        let m = self.data.model();
        let root = self.body_id[0];
        let mass: f64 = m.body_mass().iter().sum();
        let c = self.data.subtree_com()[root];
        (mass, Vector3::new(c[0], c[1], c[2]))
    }

    /// MuJoCo's 3 x nv Jacobian of `point` (world) fixed on model body
    /// `body`, in ffp's coordinates.
    pub fn point_jacobian(&self, body: usize, point: &Vector3<f64>) -> DMatrix<f64> {
        let (jp, _) = self.data.jac(
            true,
            false,
            &[point.x, point.y, point.z],
            self.body_id[body],
        );
        self.to_ffp_jacobian(3, &jp)
    }

    /// MuJoCo's full mass matrix (nv x nv, row-major, MuJoCo's order).
    fn mass_matrix_mj(&self) -> Vec<f64> {
        let nv = self.data.model().ffi().nv as usize;
        let mut m = vec![0.0; nv * nv];
        // The length is right, the only error full_m reports.
        let _ = self.data.full_m(&mut m);
        m
    }

    /// The mass matrix in ffp's coordinates, `T^T M_mj T`.
    pub fn mass_matrix(&self) -> DMatrix<f64> {
        let nv_mj = self.data.model().ffi().nv as usize;
        // A = M_mj T maps the columns; then (A^T T)^T, A^T row-major being
        // A's column-major storage.
        let a = self.to_ffp_jacobian(nv_mj, &self.mass_matrix_mj());
        self.to_ffp_jacobian(self.nv(), a.as_slice()).transpose()
    }

    /// The nonlinear effects `h = C v + g` in ffp's coordinates. With
    /// `v_mj = T(q) v`, `h = T^T (h_mj + M_mj Tdot v)`, and `Tdot v` is
    /// `R (omega x v_lin)` on the base's linear rows (the base frame turns
    /// under a constant body twist).
    pub fn nonlinear(&self) -> Vec<f64> {
        let (pose, _, v) = self.state();
        let nv_mj = self.data.model().ffi().nv as usize;
        let w = Vector3::new(v[3], v[4], v[5]);
        let tdot = pose.rotation * w.cross(&Vector3::new(v[0], v[1], v[2]));
        let m = self.mass_matrix_mj();
        let mut h: Vec<f64> = self.data.qfrc_bias().to_vec();
        for (i, hi) in h.iter_mut().enumerate() {
            let row = &m[i * nv_mj..(i + 1) * nv_mj];
            *hi += row[0] * tdot.x + row[1] * tdot.y + row[2] * tdot.z;
        }
        self.to_ffp_force(&h)
    }

    /// Joint torques (model order) as the motors' controls; MuJoCo clamps
    /// them to `ctrlrange`.
    pub fn set_torques(&mut self, tau: &[f64]) {
        let ctrl = self.data.ctrl_mut();
        for (k, &a) in self.actuator.iter().enumerate() {
            ctrl[a] = tau[k];
        }
    }

    /// Apply the force `force` (N, world) at `point` (world) of model body
    /// `body` for the next step, as a generalised force (`J^T F`), in place
    /// of any earlier one.
    pub fn apply_point_force(&mut self, body: usize, point: &Vector3<f64>, force: &Vector3<f64>) {
        let nv = self.data.model().ffi().nv as usize;
        let (jp, _) = self.data.jac(
            true,
            false,
            &[point.x, point.y, point.z],
            self.body_id[body],
        );
        let qf = self.data.qfrc_applied_mut();
        for i in 0..nv {
            qf[i] = jp[i] * force.x + jp[nv + i] * force.y + jp[2 * nv + i] * force.z;
        }
    }

    /// One physics step.
    pub fn step(&mut self) {
        self.data.step();
    }

    /// MuJoCo's geom id of leg `leg`'s foot sphere.
    pub fn foot_geom_id(&self, leg: usize) -> Result<usize, WorldError> {
        let name = format!("{}_foot", self.case.model.legs()[leg].name);
        self.data
            .model()
            .name_to_id(MjtObjBase::mjOBJ_GEOM, &name)
            .ok_or(WorldError::Missing("geom", name))
    }

    /// The force geom `geom` exerts on whatever it touches now (N, world),
    /// summed over its contacts: MuJoCo's contact force acts on a
    /// contact's second geom along its frame, pushing it away from the
    /// first.
    pub fn contact_force_of(&self, geom: usize) -> Vector3<f64> {
        let g = geom as i32;
        let mut total = Vector3::zeros();
        for (i, c) in self.data.contact().iter().enumerate() {
            let sign = if c.geom1 == g {
                1.0
            } else if c.geom2 == g {
                -1.0
            } else {
                continue;
            };
            let Ok(f) = self.data.try_contact_force(i) else {
                continue;
            };
            let fr = &c.frame;
            let world = Vector3::new(fr[0], fr[1], fr[2]) * f[0]
                + Vector3::new(fr[3], fr[4], fr[5]) * f[1]
                + Vector3::new(fr[6], fr[7], fr[8]) * f[2];
            total += world * sign;
        }
        total
    }

    /// Whether geom `geom` touches anything now (the stance feet can only
    /// touch their stones).
    pub fn touches_ground(&self, geom: usize) -> bool {
        let g = geom as i32;
        self.data
            .contact()
            .iter()
            .any(|c| c.geom1 == g || c.geom2 == g)
    }
}

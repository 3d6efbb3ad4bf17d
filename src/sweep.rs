//! The configuration sweep: a spec (TOML, `data/sweeps/*.toml`) names a
//! robot, the leg roles, friction, a nominal pose and grid axes; every grid
//! cell is placed by inverse kinematics and solved, in parallel, and the
//! cells come back in index order whatever the thread count, so a table's
//! bytes depend only on its inputs.
//!
//! Axes are what a controller measures: `foot_x`, `foot_y`, `foot_z` (the
//! manipulating foot's contact point in the base frame, m), `base_height`
//! (m), `roll` and `pitch` (rad), or, for robots where that is the better
//! key, the manipulating leg's joint angles by name (rad; then that leg is
//! placed by its angles, and foot axes are an error). Stance feet stay at
//! their ground points of the nominal pose. `torque_limits = { JOINT =
//! [min, max] }` (Nm) overrides the URDF's effort limits of leg joints.
//! A spec takes every robot description a case file's `input` takes, with
//! the same meaning and the same checks (`docs/case-format.md`): `legs = {
//! FR = "FR_foot", ... }` for robots without ANYmal's leg names, `mu` (one
//! number or one per stance leg), `contact_normals`, `foot_radius`,
//! `gravity`, `extra_force_halfspaces`.
//!
//! Inverse kinematics: Newton on each leg's 3x3 contact Jacobian, started
//! from the nominal joint angles, so it stays on the nominal knee branch; a
//! leg that does not converge (50 iterations, 1e-9 m), leaves its joint
//! limits, or whose knee angle changes sign from the nominal one makes the
//! cell `unreachable`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use serde::Deserialize;

use crate::config::{self, Config};
use crate::error::{Error, Result};
use crate::kinematics::{self, Workspace};
use crate::robot::Model;
use crate::solver::{self, Method};
use crate::table::{AxisSpec, CellData, Header};
use crate::tolerance::Tolerances;
use ffp_lookup::CellStatus;

/// The axes a spec may use.
pub const AXIS_NAMES: [&str; 6] = ["foot_x", "foot_y", "foot_z", "base_height", "roll", "pitch"];

/// A spec as written: the robot description of a case file's `input`
/// (legs, friction, pyramid, contact normals, foot radius, torque limits,
/// gravity, extra force bounds; checked by the same code), a nominal pose
/// and the axes.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    robot: String,
    #[serde(default)]
    legs: Option<config::Ordered<String>>,
    manip_leg: String,
    stance_legs: Vec<String>,
    mu: config::RawMu,
    pyramid_faces: i64,
    #[serde(default)]
    contact_normals: Option<config::Ordered<[f64; 3]>>,
    #[serde(default)]
    foot_radius: Option<f64>,
    #[serde(default)]
    torque_limits: Option<config::Ordered<[f64; 2]>>,
    #[serde(default)]
    gravity: Option<[f64; 3]>,
    #[serde(default)]
    extra_force_halfspaces: Option<Vec<config::RawHalfspace>>,
    nominal: RawNominal,
    axis: Vec<RawAxis>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNominal {
    base_height: f64,
    joint_angles: config::Ordered<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    name: String,
    lo: f64,
    hi: f64,
    count: u32,
}

/// A checked sweep spec.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The spec file.
    pub path: PathBuf,
    /// Its text (stored in the table).
    pub text: String,
    /// The URDF.
    pub urdf_path: PathBuf,
    /// SHA-256 of the URDF bytes.
    pub urdf_sha256: [u8; 32],
    /// The robot.
    pub model: Model,
    /// The nominal configuration (base at `base_height`, level).
    pub nominal: Config,
    /// The grid axes.
    pub axes: Vec<AxisSpec>,
    /// What the checks found worth telling but not wrong (mass-less links,
    /// nominal joint angles beyond their URDF limits).
    pub warnings: Vec<String>,
}

fn bad(path: &Path, field: &str, value: impl ToString, problem: &str) -> Error {
    Error::case(path, field, value.to_string(), problem)
}

/// A case-input error in a spec's words: `input.mu` is `mu`, the joint
/// angles and base height are under `nominal`.
fn spec_field(e: Error) -> Error {
    match e {
        Error::Case {
            file,
            field,
            value,
            problem,
        } => {
            let field = if let Some(rest) = field.strip_prefix("input.joint_angles") {
                format!("nominal.joint_angles{rest}")
            } else if field == "input.base_position" {
                "nominal.base_height".to_string()
            } else {
                field.strip_prefix("input.").unwrap_or(&field).to_string()
            };
            Error::Case {
                file,
                field,
                value,
                problem,
            }
        }
        other => other,
    }
}

impl Spec {
    /// Read and check a spec.
    pub fn load(path: &Path) -> Result<Spec> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Self::from_text(text, path, None)
    }

    /// A spec from its text (as a table stores it). `origin` names it in
    /// errors and its folder anchors the `robot` path, unless `urdf` gives
    /// the URDF's path outright.
    pub fn from_text(text: String, origin: &Path, urdf: Option<&Path>) -> Result<Spec> {
        let path = origin;
        let raw: RawSpec = toml::from_str(&text).map_err(|e| {
            Error::case(path, "(spec)", "", e.to_string().trim().replace('\n', " "))
        })?;
        let folder = path.parent().unwrap_or_else(|| Path::new("."));
        let urdf_path = urdf.map_or_else(|| folder.join(&raw.robot), Path::to_path_buf);
        let urdf = std::fs::read(&urdf_path).map_err(|e| {
            bad(
                path,
                "robot",
                format!("{:?}", raw.robot),
                &format!("cannot read {}: {e}", urdf_path.display()),
            )
        })?;
        use sha2::Digest;
        let urdf_sha256: [u8; 32] = sha2::Sha256::digest(&urdf).into();
        let urdf_text = String::from_utf8_lossy(&urdf);
        let (model, mut warnings) =
            config::load_model(path, &urdf_path, &urdf_text, raw.legs.as_ref(), "")?;
        // The nominal pose as a case's input: level base at base_height
        // (checked there, as `input.base_position`, named back below).
        let h = raw.nominal.base_height;
        let input = config::RawInput {
            urdf: raw.robot.clone(),
            base_position: [0.0, 0.0, h],
            base_quat_xyzw: [0.0, 0.0, 0.0, 1.0],
            joint_angles: raw.nominal.joint_angles,
            legs: raw.legs,
            manip_leg: raw.manip_leg,
            stance_legs: raw.stance_legs,
            mu: raw.mu,
            pyramid_faces: raw.pyramid_faces,
            contact_normals: raw.contact_normals,
            foot_radius: raw.foot_radius,
            torque_limits: raw.torque_limits,
            gravity: raw.gravity,
            extra_force_halfspaces: raw.extra_force_halfspaces,
        };
        let nominal =
            config::check_input(&input, &model, path, &mut warnings).map_err(spec_field)?;
        if raw.axis.is_empty() || raw.axis.len() > ffp_lookup::format::MAX_AXES {
            return Err(bad(path, "axis", raw.axis.len(), "between 1 and 8 axes"));
        }
        let mut axes = Vec::new();
        let manip_joints = model.legs()[nominal.manip_leg].joints;
        for (i, a) in raw.axis.iter().enumerate() {
            let field = format!("axis[{i}]");
            let joint = model.joint_index(&a.name);
            match joint {
                Some(k) if manip_joints.contains(&k) => {}
                Some(_) => {
                    return Err(bad(
                        path,
                        &format!("{field}.name"),
                        format!("{:?}", a.name),
                        "only the manipulating leg's joints can be axes (stance legs are placed on their ground points)",
                    ));
                }
                None if AXIS_NAMES.contains(&a.name.as_str()) => {}
                None => {
                    return Err(bad(
                        path,
                        &format!("{field}.name"),
                        format!("{:?}", a.name),
                        &format!(
                            "unknown axis (one of {AXIS_NAMES:?} or a joint of the manipulating leg)"
                        ),
                    ));
                }
            }
            if axes.iter().any(|x: &AxisSpec| x.name == a.name) {
                return Err(bad(
                    path,
                    &format!("{field}.name"),
                    format!("{:?}", a.name),
                    "axis given twice",
                ));
            }
            if !(a.lo.is_finite() && a.hi.is_finite())
                || a.hi < a.lo
                || a.count == 0
                || (a.count > 1 && a.hi <= a.lo)
            {
                return Err(bad(
                    path,
                    &field,
                    format!("lo {} hi {} count {}", a.lo, a.hi, a.count),
                    "need lo < hi and count >= 1 (lo = hi with count 1)",
                ));
            }
            axes.push(AxisSpec {
                name: a.name.clone(),
                lo: a.lo,
                hi: a.hi,
                count: a.count,
            });
        }
        let has_joint = axes.iter().any(|a| model.joint_index(&a.name).is_some());
        let has_foot = axes.iter().any(|a| a.name.starts_with("foot_"));
        if has_joint && has_foot {
            return Err(bad(
                path,
                "axis",
                "",
                "foot_* axes and joint-angle axes both place the manipulating leg: use one kind",
            ));
        }
        Ok(Spec {
            path: path.to_path_buf(),
            text,
            urdf_path,
            urdf_sha256,
            model,
            nominal,
            axes,
            warnings,
        })
    }

    /// The nominal pose's ground point of every foot (world) and the
    /// manipulating foot's point in the base frame: where stance feet stay
    /// and what the foot axes replace.
    pub fn nominal_points(&self) -> (Vec<Vector3<f64>>, Vector3<f64>) {
        let model = &self.model;
        let mut ws = Workspace::new(model);
        kinematics::forward_kinematics(
            model,
            &mut ws,
            &self.nominal.world_from_base,
            &self.nominal.q,
        );
        let n = &self.nominal;
        let ground: Vec<Vector3<f64>> = (0..model.legs().len())
            .map(|l| kinematics::contact_point(model, &ws, l, &n.contact_normals[l], n.foot_radius))
            .collect();
        let foot0 = self.nominal.world_from_base.inverse()
            * nalgebra::Point3::from(ground[self.nominal.manip_leg]);
        (ground, foot0.coords)
    }

    /// The header of this spec's table.
    pub fn header(&self) -> Header {
        Header {
            robot: self.model.name().to_string(),
            urdf_sha256: self.urdf_sha256,
            spec: self.text.clone(),
            axes: self.axes.clone(),
        }
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.axes.iter().map(|a| a.count as usize).product()
    }

    /// The key (axis values) of cell `i`, first axis slowest.
    ///
    /// # Panics
    /// If `i >= self.n_cells()` (as indexing would).
    pub fn key(&self, i: usize) -> Vec<f64> {
        let axes: Vec<ffp_lookup::Axis<'_>> = self.axes.iter().map(AxisSpec::as_axis).collect();
        let mut key = vec![0.0; axes.len()];
        // The spec's checks bound the axes and the cell count (a table
        // holds at most MAX_AXES axes), and `i` is one of its cells.
        ffp_lookup::grid::key_of_cell(&axes, i as u64, &mut key)
            .expect("a checked spec's cell index is in its grid");
        key
    }
}

/// Place leg `leg`'s contact point at `target` (world) by Newton from the
/// current angles; false when it fails (see the module doc). `ws` must hold
/// the current poses of `cfg` (only the leg's bodies are updated here).
fn place_leg(
    model: &Model,
    ws: &mut Workspace,
    cfg: &mut Config,
    leg: usize,
    target: &Vector3<f64>,
    knee_sign: f64,
) -> bool {
    let joints = model.legs()[leg].joints;
    for _ in 0..50 {
        kinematics::forward_kinematics_below(model, ws, &cfg.q, joints[0]);
        let p =
            kinematics::contact_point(model, ws, leg, &cfg.contact_normals[leg], cfg.foot_radius);
        let err = target - p;
        if err.norm() < 1e-9 {
            let inside = joints.iter().all(|&j| {
                let [a, b] = model.joints()[j].position_limits;
                cfg.q[j] >= a && cfg.q[j] <= b
            });
            return inside && cfg.q[joints[2]] * knee_sign > 0.0;
        }
        let jac = kinematics::point_jacobian(model, ws, leg, &p);
        let Some(dq) = jac.lu().solve(&err) else {
            return false;
        };
        // Damped step: at most 0.3 rad per joint per iteration.
        let s = (0.3 / dq.amax()).min(1.0);
        for c in 0..3 {
            cfg.q[joints[c]] += s * dq[c];
        }
    }
    false
}

/// One cell's configuration: base from the key, stance feet at their
/// nominal ground points, the manipulating foot at its key point.
pub fn cell_config(
    spec: &Spec,
    ws: &mut Workspace,
    key: &[f64],
    ground: &[Vector3<f64>],
    foot0: &Vector3<f64>,
) -> Option<Config> {
    let model = &spec.model;
    let mut cfg = spec.nominal.clone();
    let mut h = spec.nominal.world_from_base.translation.vector.z;
    let (mut roll, mut pitch) = (0.0, 0.0);
    let mut foot = *foot0;
    let mut by_joints = false;
    for (a, &v) in spec.axes.iter().zip(key) {
        match a.name.as_str() {
            "foot_x" => foot.x = v,
            "foot_y" => foot.y = v,
            "foot_z" => foot.z = v,
            "base_height" => h = v,
            "roll" => roll = v,
            "pitch" => pitch = v,
            name => {
                if let Some(k) = model.joint_index(name) {
                    cfg.q[k] = v;
                    by_joints = true;
                }
            }
        }
    }
    cfg.world_from_base = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, h),
        UnitQuaternion::from_euler_angles(roll, pitch, 0.0),
    );
    // Every pose once; each leg's Newton steps then update its own bodies.
    kinematics::forward_kinematics(model, ws, &cfg.world_from_base, &cfg.q);
    for l in 0..model.legs().len() {
        if l == cfg.manip_leg && by_joints {
            // Placed by its joint angles: only the limits to check.
            let inside = model.legs()[l].joints.iter().all(|&j| {
                let [a, b] = model.joints()[j].position_limits;
                cfg.q[j] >= a && cfg.q[j] <= b
            });
            if !inside {
                return None;
            }
            continue;
        }
        let knee = model.legs()[l].joints[2];
        let sign = spec.nominal.q[knee].signum();
        let target = if l == cfg.manip_leg {
            cfg.world_from_base * nalgebra::Point3::from(foot)
        } else {
            nalgebra::Point3::from(ground[l])
        };
        if !place_leg(model, ws, &mut cfg, l, &target.coords, sign) {
            return None;
        }
    }
    Some(cfg)
}

/// The outcome of a sweep.
#[derive(Debug, Clone)]
pub struct SweepResult {
    /// The table header.
    pub header: Header,
    /// Every cell, in index order.
    pub cells: Vec<CellData>,
    /// Cells whose projection failed its checks and was redone by vertex
    /// enumeration (right either way; counted so a broken fast path shows).
    pub fallbacks: usize,
}

/// Sweep every cell (in parallel on rayon's pool; the order of the result
/// does not depend on it). `progress` is called with the number of cells
/// done, from worker threads.
pub fn run(spec: &Spec, tol: &Tolerances, progress: &(dyn Fn(usize) + Sync)) -> SweepResult {
    let fallbacks = AtomicUsize::new(0);
    let cells = run_cells(spec, tol, 0..spec.n_cells() as u64, progress, &fallbacks);
    SweepResult {
        header: spec.header(),
        cells,
        fallbacks: fallbacks.into_inner(),
    }
}

/// Sweep the cells `range` (index order, first axis slowest), in parallel;
/// `fallbacks` counts the solves whose projection fell back (see
/// [`SweepResult::fallbacks`]).
pub fn run_cells(
    spec: &Spec,
    tol: &Tolerances,
    range: std::ops::Range<u64>,
    progress: &(dyn Fn(usize) + Sync),
    fallbacks: &AtomicUsize,
) -> Vec<CellData> {
    let model = &spec.model;
    let (ground, foot0) = spec.nominal_points();
    let done = AtomicUsize::new(0);
    range
        .into_par_iter()
        .map_init(
            || Workspace::new(model),
            |ws, i| {
                let key = spec.key(i as usize);
                let cell = match cell_config(spec, ws, &key, &ground, &foot0) {
                    None => CellData::without_polytope(CellStatus::Unreachable),
                    Some(cfg) => match solver::solve(model, ws, &cfg, Method::Lifted, tol) {
                        Ok(s) => {
                            if s.fallback.is_some() {
                                fallbacks.fetch_add(1, Ordering::Relaxed);
                            }
                            CellData::from_solution(&s)
                        }
                        // A solve whose result fails its checks is not a
                        // polytope: the cell says so, with the reason.
                        Err(e) => CellData::failed(&e.to_string()),
                    },
                };
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(n);
                cell
            },
        )
        .collect()
}

/// Error rates of a table against exact solves at random off-grid keys.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CheckReport {
    /// Keys sampled (reachable ones).
    pub keys: usize,
    /// Forces tested (per mode and shrink).
    pub forces: usize,
    /// Per mode ("nearest", "simplex", "interpolated") and shrink (1.0, 0.8):
    /// false-feasible count (table inside, exact outside), false-infeasible
    /// count (table outside, exact inside shrink * FFP).
    pub rates: Vec<(String, f64, usize, usize)>,
    /// Per mode: worst |table margin - exact margin| (N) and worst
    /// optimism, the largest `table margin - exact margin` (N; <= 0 means
    /// the mode never overstated the margin).
    pub margin_errors: Vec<(String, f64, f64)>,
}

/// Compare `table` (made from `spec`) with exact solves: `samples` random
/// keys inside the grid, at each 8 forces along random directions between
/// 0.5 and 1.5 times the exact largest force there.
pub fn check(
    spec: &Spec,
    table: &ffp_lookup::Table<'_>,
    samples: usize,
    tol: &Tolerances,
) -> CheckReport {
    let model = &spec.model;
    let mut ws = Workspace::new(model);
    let (ground, foot0) = spec.nominal_points();
    let mut seed = 0x0ff5_eed5_u64;
    let mut unit = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let shrinks = [1.0, 0.8];
    let modes = ["nearest", "simplex", "interpolated"];
    let mut counts = [[0usize; 2]; 6]; // (mode, shrink) x (false feasible, false infeasible)
    let mut errors = [[0.0f64, f64::NEG_INFINITY]; 3];
    let mut report = CheckReport::default();
    let mut attempts = 0;
    while report.keys < samples && attempts < samples * 20 {
        attempts += 1;
        let key: Vec<f64> = spec
            .axes
            .iter()
            .map(|a| a.lo + (a.hi - a.lo) * unit())
            .collect();
        let Some(cfg) = cell_config(spec, &mut ws, &key, &ground, &foot0) else {
            continue;
        };
        let Ok(s) = solver::solve(model, &mut ws, &cfg, Method::Lifted, tol) else {
            continue;
        };
        if s.status != solver::FfpStatus::Ok {
            continue;
        }
        report.keys += 1;
        for _ in 0..8 {
            let mut u = [unit() * 2.0 - 1.0, unit() * 2.0 - 1.0, unit() * 2.0 - 1.0];
            let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt().max(1e-12);
            u.iter_mut().for_each(|x| *x /= n);
            let Some(tmax) = solver::report::ray_max(&s.polytope, &u, s.slack()) else {
                continue;
            };
            let alpha = 0.5 + unit();
            let f = [
                alpha * tmax * u[0],
                alpha * tmax * u[1],
                alpha * tmax * u[2],
            ];
            let exact_margin = s
                .polytope
                .h
                .rows()
                .map(|(a, b)| b - crate::polytope::linalg::dot(a, &f))
                .fold(f64::INFINITY, f64::min);
            report.forces += 1;
            let answers = [
                table.margin(&key, &f),
                table.margin_simplex(&key, &f),
                table.margin_interpolated(&key, &f),
            ];
            for (e, a) in errors.iter_mut().zip(answers) {
                if let Ok(m) = a {
                    let d = m.value - exact_margin;
                    e[0] = e[0].max(d.abs());
                    e[1] = e[1].max(d);
                }
            }
            let (cell_index, _) = table.nearest(&key).unwrap_or((0, true));
            for mi in 0..modes.len() {
                for (si, &sh) in shrinks.iter().enumerate() {
                    // The table's "inside shrink * FFP" against the exact set.
                    let table_in = if mi == 0 {
                        table
                            .cell(cell_index)
                            .and_then(|c| c.contains(&f, sh).ok())
                            .unwrap_or(false)
                    } else {
                        // Inside every visited corner's shrunk polytope.
                        let scaled = [f[0] / sh, f[1] / sh, f[2] / sh];
                        let a = if mi == 1 {
                            table.margin_simplex(&key, &scaled)
                        } else {
                            table.margin_interpolated(&key, &scaled)
                        };
                        a.map(|a| a.value >= 0.0).unwrap_or(false)
                    };
                    if table_in && alpha > 1.0 {
                        counts[mi * 2 + si][0] += 1;
                    }
                    if !table_in && alpha <= sh {
                        counts[mi * 2 + si][1] += 1;
                    }
                }
            }
        }
    }
    for (mode, e) in modes.iter().zip(errors) {
        report.margin_errors.push((mode.to_string(), e[0], e[1]));
    }
    for (mi, mode) in modes.iter().enumerate() {
        for (si, &sh) in shrinks.iter().enumerate() {
            let [ff, fi] = counts[mi * 2 + si];
            report.rates.push((mode.to_string(), sh, ff, fi));
        }
    }
    report
}

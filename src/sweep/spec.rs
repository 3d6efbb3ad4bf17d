//! A sweep spec: read, checked by the case file's own checks, and its
//! grid (see the module doc of [`super`]).

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde::Deserialize;

use crate::config::{self, Config};
use crate::error::{Error, Result};
use crate::kinematics::{self, Workspace};
use crate::robot::Model;
use crate::table::{AxisSpec, Header};

/// Calibration solves per grid box when a spec does not say.
pub const DEFAULT_BOX_SAMPLES: usize = 8;

/// Most calibration solves per grid box a spec may ask for.
pub const MAX_BOX_SAMPLES: i64 = 1000;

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
    #[serde(default)]
    box_samples: Option<i64>,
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
    /// Exact solves per grid box that calibrate the bounded blend's error
    /// (`box_samples`, default [`DEFAULT_BOX_SAMPLES`]; 0: none, and the
    /// table's `margin_bounded` answers only on grid points).
    pub box_samples: usize,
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
            base_velocity: None,
            joint_velocities: None,
        };
        let nominal =
            config::check_input(&input, &model, path, &mut warnings).map_err(spec_field)?;
        let axes = check_axes(path, &raw.axis, &model, nominal.manip_leg)?;
        let box_samples = match raw.box_samples {
            None => DEFAULT_BOX_SAMPLES,
            Some(n @ 0..=MAX_BOX_SAMPLES) => n as usize,
            Some(n) => {
                return Err(bad(
                    path,
                    "box_samples",
                    n,
                    &format!("must be in 0..={MAX_BOX_SAMPLES}"),
                ));
            }
        };
        Ok(Spec {
            box_samples,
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

/// The spec's grid axes, checked: 1 to 8, each a known axis or a joint of
/// the manipulating leg, given once, `lo < hi` (or one point), foot and
/// joint axes not mixed, at most [`MAX_CELLS`] cells.
fn check_axes(
    path: &Path,
    raw_axes: &[RawAxis],
    model: &Model,
    manip_leg: usize,
) -> Result<Vec<AxisSpec>> {
    if raw_axes.is_empty() || raw_axes.len() > ffp_lookup::format::MAX_AXES {
        return Err(bad(path, "axis", raw_axes.len(), "between 1 and 8 axes"));
    }
    let mut axes = Vec::new();
    let manip_joints = model.legs()[manip_leg].joints;
    for (i, a) in raw_axes.iter().enumerate() {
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
    let grid: Vec<ffp_lookup::Axis<'_>> = axes.iter().map(AxisSpec::as_axis).collect();
    match ffp_lookup::grid::n_cells(&grid) {
        Some(n) if n <= MAX_CELLS => Ok(axes),
        n => Err(bad(
            path,
            "axis",
            n.map_or_else(|| "more than 2^64".to_string(), |n| n.to_string()),
            &format!("a grid of at most {MAX_CELLS} cells"),
        )),
    }
}

/// Most cells a sweep's grid may have (a table of 10^9 cells is ~200 GB).
pub const MAX_CELLS: u64 = 1_000_000_000;

//! One configuration: the case file of `docs/case-format.md`, parsed and
//! checked against the robot model.
//!
//! Parsing is two-stage. `serde` reads the JSON into raw structs that mirror
//! the file (unknown `input` fields are errors, so a misspelt field is never
//! silently ignored), and [`Case::from_json`] checks every value against the
//! model and builds a [`Config`] indexed the model's way. Every error names
//! the file, the field (as a path such as `input.mu.RF`) and the value.

use std::fmt;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use serde::de::{MapAccess, Visitor};

use crate::error::{Error, Result};
use crate::robot::{LegSpec, Model};

/// The case-file format tag this crate reads and writes.
pub const CASE_FORMAT: &str = "ffp-case/1";

/// Default gravity (m/s^2), world frame.
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// Upper bounds on a case's numbers, so that no input reaches a hang, an
/// allocation failure or an overflow to infinity inside the solver. Each is
/// far past any legged robot and is documented in `docs/case-format.md`.
pub mod limits {
    /// Most faces of a friction pyramid (each stance leg adds this many
    /// rows to the lift; 256 approximates the circular cone to 8e-5).
    pub const MAX_PYRAMID_FACES: usize = 256;
    /// Largest friction coefficient.
    pub const MAX_MU: f64 = 1e6;
    /// Largest |torque limit| (Nm).
    pub const MAX_TORQUE: f64 = 1e6;
    /// Largest |gravity| (m/s^2); the smallest is any non-zero value.
    pub const MAX_GRAVITY: f64 = 1e4;
    /// Largest |base position coordinate| (m).
    pub const MAX_POSITION: f64 = 1e6;
    /// Largest |joint angle| (rad, or m for a prismatic joint).
    pub const MAX_JOINT: f64 = 1e3;
    /// Largest foot radius (m).
    pub const MAX_FOOT_RADIUS: f64 = 10.0;
    /// Largest |coefficient| or |offset| of an extra force halfspace.
    pub const MAX_HALFSPACE: f64 = 1e9;
    /// Largest |base velocity| or |joint velocity| (m/s, rad/s).
    pub const MAX_VELOCITY: f64 = 1e3;
}

/// A quaternion whose norm is within this of 1 is normalised; further off it
/// is an error (it is more likely a typo than rounding).
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

/// An extra bound `normal . f <= offset` on the manipulating foot's force (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Halfspace {
    /// Outward normal (as written; not necessarily unit).
    pub normal: Vector3<f64>,
    /// Offset (N times |normal|).
    pub offset: f64,
}

/// What a leg does in a configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegRole {
    /// Leg 0: its foot pushes on the environment; the FFP is about its force.
    Manipulating,
    /// In contact with the ground, inside its friction pyramid.
    Stance,
    /// Neither: carries no contact force and must hold itself up.
    Free,
}

/// One checked configuration, indexed as the model is.
#[derive(Debug, Clone)]
pub struct Config {
    /// Base pose: base frame -> world.
    pub world_from_base: Isometry3<f64>,
    /// Joint positions in model order (rad or m).
    pub q: Vec<f64>,
    /// Index of the manipulating leg ("leg 0").
    pub manip_leg: usize,
    /// Indices of the stance legs, as listed in the file.
    pub stance_legs: Vec<usize>,
    /// Friction coefficient per leg (model leg order); 0 for legs that do not stand.
    pub mu: Vec<f64>,
    /// Faces `m` of the inscribed friction pyramid (>= 3).
    pub pyramid_faces: usize,
    /// Unit contact normal per leg, world frame.
    pub contact_normals: Vec<Vector3<f64>>,
    /// Foot radius (m): contact point = foot origin - radius * normal.
    pub foot_radius: f64,
    /// Torque box `[min, max]` per model joint (Nm).
    pub torque_limits: Vec<[f64; 2]>,
    /// Gravity, world frame (m/s^2), non-zero.
    pub gravity: Vector3<f64>,
    /// Extra bounds on the manipulating foot's force.
    pub extra_force_halfspaces: Vec<Halfspace>,
    /// Generalised velocity `v` (nv = 6 + nq): the base twist in the base
    /// frame (linear velocity of its origin, then angular velocity), then
    /// the joint rates in model order (`input.base_velocity`,
    /// `input.joint_velocities`; zero when not given). Dynamics only.
    pub v: Vec<f64>,
}

impl Config {
    /// The role of leg `leg`.
    pub fn role(&self, leg: usize) -> LegRole {
        if leg == self.manip_leg {
            LegRole::Manipulating
        } else if self.stance_legs.contains(&leg) {
            LegRole::Stance
        } else {
            LegRole::Free
        }
    }
}

/// A loaded case file: model, configuration and (optionally) expected results.
#[derive(Debug, Clone)]
pub struct Case {
    /// The case file.
    pub path: PathBuf,
    /// `name` from the file (or the file stem).
    pub name: String,
    /// `description` from the file.
    pub description: String,
    /// The URDF, resolved relative to the case file's folder.
    pub urdf_path: PathBuf,
    /// The robot model built from the URDF with the case's legs.
    pub model: Model,
    /// The checked configuration.
    pub config: Config,
    /// `expected`, untouched, when present.
    pub expected: Option<serde_json::Value>,
    /// Things worth telling the user that are not errors (mass-less links,
    /// joint angles beyond their URDF limits).
    pub warnings: Vec<String>,
}

// ---------------------------------------------------------------------------
// Raw file structure.

/// A JSON object read in file order; duplicate keys are an error.
#[derive(Debug, Clone, Default)]
pub(crate) struct Ordered<V>(pub(crate) Vec<(String, V)>);

impl<'de, V: Deserialize<'de>> Deserialize<'de> for Ordered<V> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V2<V>(PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for V2<V> {
            type Value = Ordered<V>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object")
            }
            fn visit_map<A: MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<Self::Value, A::Error> {
                let mut out: Vec<(String, V)> = Vec::new();
                while let Some(k) = map.next_key::<String>()? {
                    if out.iter().any(|(e, _)| *e == k) {
                        return Err(serde::de::Error::custom(format!("duplicate key `{k}`")));
                    }
                    let v = map.next_value()?;
                    out.push((k, v));
                }
                Ok(Ordered(out))
            }
        }
        d.deserialize_map(V2(PhantomData))
    }
}

#[derive(Deserialize)]
struct RawCase {
    format: String,
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: Option<String>,
    input: RawInput,
    #[serde(default)]
    expected: Option<serde_json::Value>,
}

#[derive(Deserialize)]
#[serde(untagged)]
pub(crate) enum RawMu {
    One(f64),
    PerLeg(Ordered<f64>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawHalfspace {
    normal: [f64; 3],
    offset: f64,
}

/// A case's `input`, as written. Sweep specs build one from their own
/// fields (the robot description is the same), so both are checked by
/// [`check_input`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawInput {
    pub(crate) urdf: String,
    pub(crate) base_position: [f64; 3],
    pub(crate) base_quat_xyzw: [f64; 4],
    pub(crate) joint_angles: Ordered<f64>,
    #[serde(default)]
    pub(crate) legs: Option<Ordered<String>>,
    pub(crate) manip_leg: String,
    pub(crate) stance_legs: Vec<String>,
    pub(crate) mu: RawMu,
    pub(crate) pyramid_faces: i64,
    #[serde(default)]
    pub(crate) contact_normals: Option<Ordered<[f64; 3]>>,
    #[serde(default)]
    pub(crate) foot_radius: Option<f64>,
    #[serde(default)]
    pub(crate) torque_limits: Option<Ordered<[f64; 2]>>,
    #[serde(default)]
    pub(crate) gravity: Option<[f64; 3]>,
    #[serde(default)]
    pub(crate) extra_force_halfspaces: Option<Vec<RawHalfspace>>,
    #[serde(default)]
    pub(crate) base_velocity: Option<[f64; 6]>,
    #[serde(default)]
    pub(crate) joint_velocities: Option<Ordered<f64>>,
}

// ---------------------------------------------------------------------------

fn fmt_values(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("[{}]", parts.join(", "))
}

impl Case {
    /// Read and check a case file.
    ///
    /// ```
    /// use ffp::{Case, Workspace, statics};
    /// let case = Case::load("data/cases/anymal_b_nominal_LF.json".as_ref())?;
    /// let mut ws = Workspace::new(&case.model);
    /// statics::evaluate(&case.model, &mut ws, &case.config);
    /// assert!((ws.mass() - 30.421396462).abs() < 1e-9);
    /// # Ok::<(), ffp::Error>(())
    /// ```
    pub fn load(path: &Path) -> Result<Case> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Self::from_json(&text, path)
    }

    /// Parse and check case-file text; `path` names it in errors and anchors
    /// the relative `urdf` path.
    pub fn from_json(text: &str, path: &Path) -> Result<Case> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let raw: RawCase = serde_path_to_error::deserialize(de).map_err(|e| {
            let field = e.path().to_string();
            let field = if field == "." {
                "(top level)".into()
            } else {
                field
            };
            Error::case(path, field, "", e.into_inner().to_string())
        })?;
        if raw.format != CASE_FORMAT {
            return Err(Error::case(
                path,
                "format",
                format!("{:?}", raw.format),
                format!("unsupported format, expected {CASE_FORMAT:?}"),
            ));
        }
        let input = raw.input;
        let folder = path.parent().unwrap_or_else(|| Path::new("."));
        let urdf_path = folder.join(&input.urdf);

        let (model, mut warnings) = load_model(
            path,
            &urdf_path,
            &text_of(path, &input.urdf, &urdf_path)?,
            input.legs.as_ref(),
            "input.",
        )?;
        let config = check_input(&input, &model, path, &mut warnings)?;
        let name = raw.name.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        });
        Ok(Case {
            path: path.to_path_buf(),
            name,
            description: raw.description.unwrap_or_default(),
            urdf_path,
            model,
            config,
            expected: raw.expected,
            warnings,
        })
    }
}

impl Case {
    /// A configuration of an already loaded `model` from a case file's
    /// `input` object, checked exactly as [`Case::from_json`] checks a
    /// file's (errors name `path` and the field as `input.<field>`), with
    /// the checks' warnings. The `urdf` field must be present (any string;
    /// it is not read) and `legs` is not used: the model is given.
    pub fn config_for_model(
        model: &Model,
        input: &serde_json::Value,
        path: &Path,
    ) -> Result<(Config, Vec<String>)> {
        let raw: RawInput = serde_path_to_error::deserialize(input.clone()).map_err(|e| {
            let field = e.path().to_string();
            let field = if field == "." {
                "input".into()
            } else {
                format!("input.{field}")
            };
            Error::case(path, field, "", e.into_inner().to_string())
        })?;
        let mut warnings = Vec::new();
        let config = check_input(&raw, model, path, &mut warnings)?;
        Ok((config, warnings))
    }
}

/// The URDF's text; an error names `urdf` (the field) of `path`.
fn text_of(path: &Path, urdf: &str, urdf_path: &Path) -> Result<String> {
    std::fs::read_to_string(urdf_path).map_err(|e| {
        Error::case(
            path,
            "input.urdf",
            format!("{urdf:?}"),
            format!("cannot read {}: {e}", urdf_path.display()),
        )
    })
}

/// The model of `text` with the legs a file names (ANYmal's without a
/// `legs` map), and the warnings it deserves; errors name `path` and the
/// field `{prefix}legs...`. Shared by case files and sweep specs.
pub(crate) fn load_model(
    path: &Path,
    urdf_path: &Path,
    text: &str,
    legs: Option<&Ordered<String>>,
    prefix: &str,
) -> Result<(Model, Vec<String>)> {
    let spec = match legs {
        None => LegSpec::Anymal,
        Some(map) => LegSpec::Named(map.0.clone()),
    };
    let (model, leg_error) = Model::from_urdf_str_unchecked_legs(text, urdf_path, &spec)?;
    if let Some(e) = leg_error {
        let field = if legs.is_some() {
            format!("{prefix}legs.{}", e.leg)
        } else {
            format!("{prefix}legs")
        };
        return Err(Error::case(path, field, format!("{:?}", e.foot), e.problem));
    }
    let mut warnings = Vec::new();
    if !model.massless_links().is_empty() {
        warnings.push(format!(
            "{} links carry no mass (no <inertial> in the URDF, read as mass 0): {}",
            model.massless_links().len(),
            model.massless_links().join(", ")
        ));
    }
    Ok((model, warnings))
}

fn check_finite(path: &Path, field: &str, v: &[f64]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::case(path, field, fmt_values(v), "non-finite number"))
    }
}

/// Every value finite and within `[-max, max]`.
fn check_bounded(path: &Path, field: &str, v: &[f64], max: f64) -> Result<()> {
    check_finite(path, field, v)?;
    if v.iter().any(|x| x.abs() > max) {
        return Err(Error::case(
            path,
            field,
            fmt_values(v),
            format!("out of range: |value| must be at most {max:e}"),
        ));
    }
    Ok(())
}

fn leg_of(model: &Model, path: &Path, field: &str, name: &str) -> Result<usize> {
    model.leg_index(name).ok_or_else(|| {
        let known: Vec<&str> = model.legs().iter().map(|l| l.name.as_str()).collect();
        Error::case(
            path,
            field,
            format!("{name:?}"),
            format!("unknown leg (the legs are {known:?})"),
        )
    })
}

fn unit_vector(path: &Path, field: &str, v: [f64; 3]) -> Result<Vector3<f64>> {
    check_finite(path, field, &v)?;
    let n = Vector3::from(v);
    let norm = n.norm();
    if norm < 1e-9 {
        return Err(Error::case(path, field, fmt_values(&v), "zero vector"));
    }
    Ok(n / norm)
}

/// A case's (or a sweep spec's) `input`, checked against the robot: each
/// field by its own check below, each error naming file, field and value.
pub(crate) fn check_input(
    input: &RawInput,
    model: &Model,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<Config> {
    let world_from_base = check_base_pose(input, path)?;
    let q = check_joint_angles(input, model, path, warnings)?;
    let (manip_leg, stance_legs) = check_roles(input, model, path)?;
    let mu = check_mu(input, model, path, &stance_legs)?;
    let pyramid_faces = check_pyramid(input, path)?;
    let (contact_normals, foot_radius) = check_contacts(input, model, path)?;
    let torque_limits = check_torque_limits(input, model, path)?;
    let gravity = check_gravity(input, path)?;
    let extra_force_halfspaces = check_extra_halfspaces(input, path)?;
    let v = check_velocities(input, model, path)?;
    Ok(Config {
        world_from_base,
        q,
        manip_leg,
        stance_legs,
        mu,
        pyramid_faces,
        contact_normals,
        foot_radius,
        torque_limits,
        gravity,
        extra_force_halfspaces,
        v,
    })
}

/// The model index of joint `name`, given in `field` with `value`, or an
/// error naming them.
fn joint_of(model: &Model, path: &Path, field: &str, name: &str, value: f64) -> Result<usize> {
    model.joint_index(name).ok_or_else(|| {
        Error::case(
            path,
            field,
            format!("{value}"),
            "unknown joint (not a moving joint of the URDF)",
        )
    })
}

/// `input.base_velocity` and `input.joint_velocities` (known joints,
/// within [`limits::MAX_VELOCITY`]; zero where not given) as the
/// generalised velocity.
fn check_velocities(input: &RawInput, model: &Model, path: &Path) -> Result<Vec<f64>> {
    let mut v = vec![0.0; 6 + model.nq()];
    if let Some(b) = &input.base_velocity {
        check_bounded(path, "input.base_velocity", b, limits::MAX_VELOCITY)?;
        v[..6].copy_from_slice(b);
    }
    for (name, value) in input.joint_velocities.iter().flat_map(|m| &m.0) {
        let field = format!("input.joint_velocities.{name}");
        let k = joint_of(model, path, &field, name, *value)?;
        check_bounded(path, &field, &[*value], limits::MAX_VELOCITY)?;
        v[6 + k] = *value;
    }
    Ok(v)
}

/// `input.base_position` and `input.base_quat_xyzw` (a unit quaternion
/// within [`QUATERNION_NORM_TOLERANCE`], normalised).
fn check_base_pose(input: &RawInput, path: &Path) -> Result<Isometry3<f64>> {
    // Base pose.
    check_bounded(
        path,
        "input.base_position",
        &input.base_position,
        limits::MAX_POSITION,
    )?;
    check_finite(path, "input.base_quat_xyzw", &input.base_quat_xyzw)?;
    let [qx, qy, qz, qw] = input.base_quat_xyzw;
    let quat = Quaternion::new(qw, qx, qy, qz);
    let norm = quat.norm();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(Error::case(
            path,
            "input.base_quat_xyzw",
            fmt_values(&input.base_quat_xyzw),
            format!(
                "not a unit quaternion (norm {norm}; within {QUATERNION_NORM_TOLERANCE} of 1 it would be normalised)"
            ),
        ));
    }
    let world_from_base = Isometry3::from_parts(
        Translation3::from(Vector3::from(input.base_position)),
        UnitQuaternion::from_quaternion(quat),
    );
    Ok(world_from_base)
}

/// `input.joint_angles`: every moving joint, no unknown names, within
/// the bound; angles past the URDF limits are warnings.
fn check_joint_angles(
    input: &RawInput,
    model: &Model,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<Vec<f64>> {
    // Joint angles: every moving joint, no unknown names.
    let mut q = vec![f64::NAN; model.nq()];
    for (name, value) in &input.joint_angles.0 {
        let value = *value;
        let field = format!("input.joint_angles.{name}");
        let k = joint_of(model, path, &field, name, value)?;
        check_bounded(path, &field, &[value], limits::MAX_JOINT)?;
        let [lo, hi] = model.joints()[k].position_limits;
        if value < lo || value > hi {
            warnings.push(format!(
                "joint {name} = {value} rad is outside its URDF limits [{lo}, {hi}]"
            ));
        }
        q[k] = value;
    }
    if let Some(k) = q.iter().position(|v| v.is_nan()) {
        return Err(Error::case(
            path,
            format!("input.joint_angles.{}", model.joints()[k].name),
            "",
            "missing joint: every moving joint of the robot needs an angle",
        ));
    }
    Ok(q)
}

/// `input.manip_leg` and `input.stance_legs`: known legs, at least one
/// standing, none twice, the manipulating leg not among them.
fn check_roles(input: &RawInput, model: &Model, path: &Path) -> Result<(usize, Vec<usize>)> {
    // Leg roles.
    let manip_leg = leg_of(model, path, "input.manip_leg", &input.manip_leg)?;
    if input.stance_legs.is_empty() {
        return Err(Error::case(
            path,
            "input.stance_legs",
            "[]",
            "the stance set is empty: at least one leg must stand",
        ));
    }
    let mut stance_legs = Vec::new();
    for (i, name) in input.stance_legs.iter().enumerate() {
        let field = format!("input.stance_legs[{i}]");
        let leg = leg_of(model, path, &field, name)?;
        if leg == manip_leg {
            return Err(Error::case(
                path,
                field,
                format!("{name:?}"),
                "this leg is also `manip_leg`: a leg cannot both stand and manipulate",
            ));
        }
        if stance_legs.contains(&leg) {
            return Err(Error::case(
                path,
                field,
                format!("{name:?}"),
                "listed twice",
            ));
        }
        stance_legs.push(leg);
    }
    Ok((manip_leg, stance_legs))
}

/// `input.mu`: one coefficient for every stance leg, or one per leg.
fn check_mu(
    input: &RawInput,
    model: &Model,
    path: &Path,
    stance_legs: &[usize],
) -> Result<Vec<f64>> {
    let nl = model.legs().len();
    let mut mu = vec![0.0; nl];
    let one_mu = |field: &str, v: f64| -> Result<f64> {
        check_bounded(path, field, &[v], limits::MAX_MU)?;
        if v <= 0.0 {
            return Err(Error::case(path, field, format!("{v}"), "mu must be > 0"));
        }
        Ok(v)
    };
    match &input.mu {
        RawMu::One(v) => {
            let v = one_mu("input.mu", *v)?;
            for &l in stance_legs {
                mu[l] = v;
            }
        }
        RawMu::PerLeg(map) => {
            let mut given = vec![false; nl];
            for (name, v) in &map.0 {
                let field = format!("input.mu.{name}");
                let l = leg_of(model, path, &field, name)?;
                let v = one_mu(&field, *v)?;
                if stance_legs.contains(&l) {
                    mu[l] = v;
                }
                given[l] = true;
            }
            if let Some(&l) = stance_legs.iter().find(|&&l| !given[l]) {
                return Err(Error::case(
                    path,
                    format!("input.mu.{}", model.legs()[l].name),
                    "",
                    "missing: every stance leg needs a friction coefficient",
                ));
            }
        }
    }
    Ok(mu)
}

/// `input.pyramid_faces`: 3 to [`limits::MAX_PYRAMID_FACES`].
fn check_pyramid(input: &RawInput, path: &Path) -> Result<usize> {
    if input.pyramid_faces < 3 {
        return Err(Error::case(
            path,
            "input.pyramid_faces",
            format!("{}", input.pyramid_faces),
            "the friction pyramid needs at least 3 faces",
        ));
    }
    if input.pyramid_faces > limits::MAX_PYRAMID_FACES as i64 {
        return Err(Error::case(
            path,
            "input.pyramid_faces",
            format!("{}", input.pyramid_faces),
            format!("at most {} faces", limits::MAX_PYRAMID_FACES),
        ));
    }
    let pyramid_faces = input.pyramid_faces as usize;
    Ok(pyramid_faces)
}

/// `input.contact_normals` (unit, per leg; default `+z`) and
/// `input.foot_radius` (>= 0).
fn check_contacts(
    input: &RawInput,
    model: &Model,
    path: &Path,
) -> Result<(Vec<Vector3<f64>>, f64)> {
    let nl = model.legs().len();
    let mut contact_normals = vec![Vector3::z(); nl];
    if let Some(map) = &input.contact_normals {
        for (name, v) in &map.0 {
            let field = format!("input.contact_normals.{name}");
            let l = leg_of(model, path, &field, name)?;
            contact_normals[l] = unit_vector(path, &field, *v)?;
        }
    }
    let foot_radius = input.foot_radius.unwrap_or(0.0);
    check_bounded(
        path,
        "input.foot_radius",
        &[foot_radius],
        limits::MAX_FOOT_RADIUS,
    )?;
    if foot_radius < 0.0 {
        return Err(Error::case(
            path,
            "input.foot_radius",
            format!("{foot_radius}"),
            "must be >= 0",
        ));
    }
    Ok((contact_normals, foot_radius))
}

/// `input.torque_limits`: the URDF's effort unless overridden for a leg
/// joint, `min < max`, within the bound.
fn check_torque_limits(input: &RawInput, model: &Model, path: &Path) -> Result<Vec<[f64; 2]>> {
    // Torque limits: URDF effort unless overridden for a leg joint.
    let mut torque_limits: Vec<[f64; 2]> = model
        .joints()
        .iter()
        .map(|j| [-j.effort, j.effort])
        .collect();
    if let Some(map) = &input.torque_limits {
        for (name, lim) in &map.0 {
            let field = format!("input.torque_limits.{name}");
            let value = fmt_values(lim);
            let k = model
                .joint_index(name)
                .filter(|&k| model.legs().iter().any(|l| l.joints.contains(&k)))
                .ok_or_else(|| Error::case(path, &field, &value, "not a leg joint"))?;
            check_bounded(path, &field, lim, limits::MAX_TORQUE)?;
            if lim[0] >= lim[1] {
                return Err(Error::case(path, &field, &value, "min must be < max"));
            }
            torque_limits[k] = *lim;
        }
    }
    for (k, lim) in torque_limits.iter().enumerate() {
        let leg_joint = model.legs().iter().any(|l| l.joints.contains(&k));
        if leg_joint && lim.iter().any(|t| t.abs() > limits::MAX_TORQUE) {
            return Err(Error::case(
                path,
                format!("input.torque_limits.{}", model.joints()[k].name),
                fmt_values(lim),
                format!(
                    "out of range (the URDF's effort when not given): |limit| must be at most {:e} Nm",
                    limits::MAX_TORQUE
                ),
            ));
        }
    }
    Ok(torque_limits)
}

/// `input.gravity`: non-zero, within the bound (default [`DEFAULT_GRAVITY`]).
fn check_gravity(input: &RawInput, path: &Path) -> Result<Vector3<f64>> {
    let gravity = input.gravity.unwrap_or(DEFAULT_GRAVITY);
    check_bounded(path, "input.gravity", &gravity, limits::MAX_GRAVITY)?;
    if Vector3::from(gravity).norm() == 0.0 {
        return Err(Error::case(
            path,
            "input.gravity",
            fmt_values(&gravity),
            "gravity must be non-zero",
        ));
    }
    Ok(Vector3::from(gravity))
}

/// `input.extra_force_halfspaces`: non-zero normals, within the bound.
fn check_extra_halfspaces(input: &RawInput, path: &Path) -> Result<Vec<Halfspace>> {
    let mut extra_force_halfspaces = Vec::new();
    for (i, h) in input.extra_force_halfspaces.iter().flatten().enumerate() {
        let field = format!("input.extra_force_halfspaces[{i}]");
        let max = limits::MAX_HALFSPACE;
        check_bounded(path, &format!("{field}.normal"), &h.normal, max)?;
        check_bounded(path, &format!("{field}.offset"), &[h.offset], max)?;
        if Vector3::from(h.normal).norm() < 1e-12 {
            return Err(Error::case(
                path,
                format!("{field}.normal"),
                fmt_values(&h.normal),
                "zero normal",
            ));
        }
        extra_force_halfspaces.push(Halfspace {
            normal: Vector3::from(h.normal),
            offset: h.offset,
        });
    }
    Ok(extra_force_halfspaces)
}

/// A configuration as a case file (`ffp-case/1`, `docs/case-format.md`):
/// every field written out (base pose, every joint angle, legs and their
/// feet, roles, friction, pyramid, normals, foot radius, torque limits,
/// gravity, extra bounds), so any implementation can re-solve it without
/// ffp's defaults. `urdf` is written as given (relative to the case file's
/// folder, or absolute).
pub fn case_json(
    model: &Model,
    cfg: &Config,
    urdf: &str,
    name: &str,
    description: &str,
) -> serde_json::Value {
    use serde_json::{Map, Value, json};
    let t = cfg.world_from_base.translation.vector;
    let r = cfg.world_from_base.rotation.quaternion();
    let joint_angles: Map<String, Value> = model
        .joints()
        .iter()
        .zip(&cfg.q)
        .map(|(j, q)| (j.name.clone(), json!(q)))
        .collect();
    let legs: Map<String, Value> = model
        .legs()
        .iter()
        .map(|l| (l.name.clone(), json!(model.frame(l.foot_frame).name)))
        .collect();
    let leg_name = |l: usize| model.legs()[l].name.clone();
    let mu: Map<String, Value> = cfg
        .stance_legs
        .iter()
        .map(|&l| (leg_name(l), json!(cfg.mu[l])))
        .collect();
    let normals: Map<String, Value> = cfg
        .contact_normals
        .iter()
        .enumerate()
        .map(|(l, n)| (leg_name(l), json!([n.x, n.y, n.z])))
        .collect();
    let limits: Map<String, Value> = model
        .legs()
        .iter()
        .flat_map(|l| l.joints)
        .map(|j| (model.joints()[j].name.clone(), json!(cfg.torque_limits[j])))
        .collect();
    let extra: Vec<Value> = cfg
        .extra_force_halfspaces
        .iter()
        .map(|h| json!({"normal": [h.normal.x, h.normal.y, h.normal.z], "offset": h.offset}))
        .collect();
    json!({
        "format": CASE_FORMAT,
        "name": name,
        "description": description,
        "input": {
            "urdf": urdf,
            "base_position": [t.x, t.y, t.z],
            "base_quat_xyzw": [r.i, r.j, r.k, r.w],
            "joint_angles": joint_angles,
            "legs": legs,
            "manip_leg": leg_name(cfg.manip_leg),
            "stance_legs": cfg.stance_legs.iter().map(|&l| leg_name(l)).collect::<Vec<_>>(),
            "mu": mu,
            "pyramid_faces": cfg.pyramid_faces,
            "contact_normals": normals,
            "foot_radius": cfg.foot_radius,
            "torque_limits": limits,
            "gravity": [cfg.gravity.x, cfg.gravity.y, cfg.gravity.z],
            "extra_force_halfspaces": extra,
        }
    })
}

/// Parse a direction "x,y,z" (a command-line value) into three finite
/// numbers, not all zero.
pub fn parse_vec3(s: &str) -> std::result::Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected three numbers x,y,z, got {s:?}"));
    }
    let mut v = [0.0; 3];
    for (o, p) in v.iter_mut().zip(&parts) {
        *o = p
            .parse::<f64>()
            .map_err(|_| format!("not a number: {p:?}"))?;
        if !o.is_finite() {
            return Err(format!("not finite: {p:?}"));
        }
    }
    if v.iter().all(|x| *x == 0.0) {
        return Err("the zero vector has no direction".into());
    }
    Ok(v)
}

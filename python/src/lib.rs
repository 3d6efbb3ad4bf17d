//! `ffp` for Python: the feasible force polytope of a legged robot's foot,
//! its model numbers and look-up tables, with numpy arrays in and out.
//!
//! Everything here is a thin layer over the Rust crates: a case file or a
//! configuration given as Python values goes through the same parser and
//! checks as `ffp solve` (a Python-valued configuration becomes a case
//! file's `input` object), and every error is raised as `ffp.FfpError` with
//! the message the command line prints (file, field, value).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ffp::kinematics::Workspace;
use ffp::robot::{LegSpec, Model as RustModel};
use ffp::solver::{self, Method, SolveStatus, report};
use ffp::tolerance::Tolerances;
use ffp::{Case, Config, model_report, statics};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use serde_json::Value;

mod bound;
mod convert;
mod table;

use convert::{from_json, to_json, vec3_arg};

pyo3::create_exception!(
    ffp,
    FfpError,
    PyValueError,
    "An input ffp refuses or a result it cannot trust; the message names the file, field and value."
);

fn err(e: impl std::fmt::Display) -> PyErr {
    FfpError::new_err(e.to_string())
}

fn method_of(name: &str) -> PyResult<Method> {
    match name {
        "lifted" => Ok(Method::Lifted),
        "lifted-dd" => Ok(Method::LiftedDd),
        "per-leg" => Ok(Method::PerLeg),
        other => Err(err(format!(
            "method: {other:?} is not one of \"lifted\", \"lifted-dd\", \"per-leg\""
        ))),
    }
}

/// Solve `cfg` of `model`; errors name `origin`.
fn solve_config(
    model: &RustModel,
    cfg: &Config,
    method: Method,
    origin: &str,
) -> Result<solver::Solution, String> {
    let mut ws = Workspace::new(model);
    solver::solve(model, &mut ws, cfg, method, &Tolerances::default())
        .map_err(|e| format!("{origin}: solve failed: {e}"))
}

/// The feasible force polytope of one configuration: the forces `f` (N,
/// world) the manipulating foot can apply to the environment, `A f <= b`.
#[pyclass(module = "ffp", frozen)]
pub struct Solution {
    inner: solver::Solution,
    /// The robot, to name an empty FFP's certificate by legs and joints.
    model: Arc<ffp::robot::Model>,
}

#[pymethods]
impl Solution {
    /// "ok" (full-dimensional), "empty" or "degenerate" (flat).
    #[getter]
    fn status(&self) -> &'static str {
        match self.inner.status {
            SolveStatus::Ok => "ok",
            SolveStatus::Empty => "empty",
            SolveStatus::Degenerate => "degenerate",
        }
    }

    /// Facet normals (unit, world), one row per facet: an (n, 3) array.
    #[getter]
    #[allow(non_snake_case)]
    fn A<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self
            .inner
            .polytope
            .h
            .rows()
            .map(|(a, _)| a.to_vec())
            .collect();
        rows_array(py, &rows)
    }

    /// Facet offsets (N): an (n,) array.
    #[getter]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let b: Vec<f64> = self.inner.polytope.h.rows().map(|(_, b)| b).collect();
        PyArray1::from_vec(py, b)
    }

    /// Equalities of a flat polytope's affine hull, `(normals, offsets)`.
    #[getter]
    fn equalities<'py>(&self, py: Python<'py>) -> PyResult<Rows<'py>> {
        let h = &self.inner.polytope.h;
        let rows: Vec<Vec<f64>> = h.eq_rows().map(|(a, _)| a.to_vec()).collect();
        let b: Vec<f64> = h.eq_rows().map(|(_, b)| b).collect();
        Ok((rows_array(py, &rows)?, PyArray1::from_vec(py, b)))
    }

    /// The vertices (N): an (m, 3) array.
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self.inner.polytope.v.points().map(|p| p.to_vec()).collect();
        rows_array(py, &rows)
    }

    /// Dimension of the polytope: 3, less when flat, -1 when empty.
    #[getter]
    fn dim(&self) -> i32 {
        self.inner.polytope.aff_dim
    }

    /// Total mass (kg) and CoM (m, world) of the robot.
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass
    }

    /// See `mass`.
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.com.as_slice())
    }

    /// The smallest infeasible force: `(value in N, unit direction)`, the
    /// nearest facet to the origin; `None` when empty.
    #[getter]
    fn min_force<'py>(&self, py: Python<'py>) -> Option<(f64, Bound<'py, PyArray1<f64>>)> {
        report::min_offset(&self.inner.polytope)
            .map(|(v, d)| (v, PyArray1::from_slice(py, d.as_slice())))
    }

    /// Whether `f = 0` is feasible (within the solve's slack).
    #[getter]
    fn zero_inside(&self) -> bool {
        report::zero_inside(&self.inner.polytope, self.inner.slack())
    }

    /// `max { t >= 0 : t u in FFP }` for a direction `u` (normalised
    /// here); `None` when the ray misses (f = 0 infeasible) or the FFP is
    /// empty.
    fn ray_max(&self, u: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
        let u = vec3_arg(u, "u")?;
        let n = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        if n.is_nan() || n <= 0.0 {
            return Err(err("u: the zero vector has no direction"));
        }
        let u = u.map(|x| x / n);
        Ok(report::ray_max(
            &self.inner.polytope,
            &u,
            self.inner.slack(),
        ))
    }

    /// Signed margin of a force `f` (N): `min_k (b_k - a_k . f)`, negative
    /// outside; `-inf` when empty. A flat FFP's equalities count as two
    /// opposite rows each.
    fn margin(&self, f: &Bound<'_, PyAny>) -> PyResult<f64> {
        let f = vec3_arg(f, "f")?;
        Ok(margin_of(&self.inner.polytope, &f))
    }

    /// Whether `f` (N) is feasible: `margin(f) >= -tol` (N).
    #[pyo3(signature = (f, tol = 1e-9))]
    fn contains(&self, f: &Bound<'_, PyAny>, tol: f64) -> PyResult<bool> {
        let f = vec3_arg(f, "f")?;
        Ok(margin_of(&self.inner.polytope, &f) >= -tol)
    }

    /// Why it is empty (None when it is not).
    #[getter]
    fn reason(&self) -> Option<String> {
        self.inner.reason.clone()
    }

    /// An empty FFP's certificate: the constraints that cannot hold
    /// together, `{"violation": N, "rows": [{"leg", "role", "kind",
    /// "joint" or "face" or "index", "weight"}]}` (None when not empty,
    /// or for the cross-check methods).
    #[getter]
    fn certificate<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner
            .certificate
            .as_ref()
            .map(|c| from_json(py, &report::certificate_json(c, &self.model)))
            .transpose()
    }

    /// The `expected.ffp` object of `docs/case-format.md` as Python values
    /// (with `reason` and `certificate` when empty, as `ffp solve --json`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut v = report::ffp_json(&self.inner);
        if let Some(why) = &self.inner.reason {
            v["reason"] = serde_json::json!(why);
        }
        if let Some(c) = &self.inner.certificate {
            v["certificate"] = report::certificate_json(c, &self.model);
        }
        from_json(py, &v)
    }

    fn __repr__(&self) -> String {
        let p = &self.inner.polytope;
        format!(
            "<ffp.Solution {}: {} facets, {} vertices>",
            self.status(),
            p.n_facets(),
            p.n_vertices()
        )
    }
}

/// Normals and offsets.
type Rows<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

fn margin_of(p: &ffp::polytope::Polytope, f: &[f64; 3]) -> f64 {
    if p.is_empty() {
        return f64::NEG_INFINITY;
    }
    let dot = |a: &[f64]| a[0] * f[0] + a[1] * f[1] + a[2] * f[2];
    let mut m = f64::INFINITY;
    for (a, b) in p.h.rows() {
        m = m.min(b - dot(a));
    }
    for (a, b) in p.h.eq_rows() {
        m = m.min(-(b - dot(a)).abs());
    }
    m
}

pub(crate) fn rows_array<'py>(
    py: Python<'py>,
    rows: &[Vec<f64>],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if rows.is_empty() {
        return PyArray1::<f64>::from_vec(py, Vec::new())
            .reshape([0, 3])
            .map_err(err);
    }
    PyArray2::from_vec2(py, rows).map_err(err)
}

/// A robot's model numbers at one configuration (`ffp model`).
#[pyclass(module = "ffp", frozen)]
pub struct Model {
    json: Value,
    mass: f64,
}

#[pymethods]
impl Model {
    /// Total mass (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.mass
    }

    /// The `expected.model` object of `docs/case-format.md` (mass, com,
    /// contacts, jacobians, gravity_torques, torque_limits).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_json(py, &self.json)
    }
}

fn model_of(model: &RustModel, cfg: &Config) -> Model {
    let mut ws = Workspace::new(model);
    statics::evaluate(model, &mut ws, cfg);
    Model {
        json: model_report::model_json(model, &ws, cfg),
        mass: ws.mass(),
    }
}

/// One configuration of a robot, checked: from a case file
/// (`Configuration.load`) or from Python values (`Robot.configure`).
#[pyclass(module = "ffp", frozen)]
#[derive(Clone)]
pub struct Configuration {
    model: Arc<RustModel>,
    config: Config,
    origin: String,
    warnings: Vec<String>,
}

#[pymethods]
impl Configuration {
    /// The configuration of a case file (`docs/case-format.md`).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Configuration> {
        let case = Case::load(&path).map_err(err)?;
        Ok(Configuration {
            model: Arc::new(case.model),
            config: case.config,
            origin: path.display().to_string(),
            warnings: case.warnings,
        })
    }

    /// Solve its FFP: "lifted" (default), "lifted-dd" or "per-leg".
    #[pyo3(signature = (method = "lifted"))]
    fn solve(&self, py: Python<'_>, method: &str) -> PyResult<Solution> {
        let m = method_of(method)?;
        let inner = py
            .detach(|| solve_config(&self.model, &self.config, m, &self.origin))
            .map_err(err)?;
        Ok(Solution {
            inner,
            model: self.model.clone(),
        })
    }

    /// What caps the force along direction `a`: the support LP's binding
    /// constraints (`ffp solve --limits`), `{"support": N, "rows": [{"leg",
    /// "role", "kind", "joint" or "face" or "index", "weight"}], "effects":
    /// [{"effect": "slips" | "unloads" | "torque_limit" | "force_halfspace",
    /// ...}], "cause": "the RH foot would slip"}`.
    fn limits<'py>(&self, py: Python<'py>, a: &Bound<'_, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let a = vec3_arg(a, "a")?;
        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if !(n > 0.0 && n.is_finite()) {
            return Err(err("a: must be a non-zero finite direction"));
        }
        let a = [a[0] / n, a[1] / n, a[2] / n];
        let l = solver::limits::limits_of(&self.model, &self.config, &a, &Tolerances::default())
            .map_err(|e| err(format!("{}: {e}", self.origin)))?;
        from_json(
            py,
            &serde_json::json!({
                "support": l.support,
                "rows": report::rows_json(&l.rows, &self.model),
                "effects": report::effects_json(&l.effects, &self.model),
                "cause": l.effect_words(&self.model),
            }),
        )
    }

    /// Its model numbers (mass, CoM, contacts, Jacobians, gravity torques).
    fn model(&self) -> Model {
        model_of(&self.model, &self.config)
    }

    /// Its floating-base rigid-body dynamics at the configuration's
    /// velocities (`ffp dynamics`): the `expected.dynamics` object of
    /// `docs/case-format.md` (coordinates, `M`, `h`, `gravity_forces`,
    /// every leg's contact Jacobian and `Jdot v`, the manipulating foot
    /// frame's Jacobian).
    fn dynamics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (model, config) = (&*self.model, &self.config);
        let mut ws = Workspace::new(model);
        statics::evaluate(model, &mut ws, config);
        let mut dy = ffp::dynamics::Dynamics::new(model);
        ffp::dynamics::evaluate(model, &ws, &mut dy, &config.v, &config.gravity);
        from_json(py, &model_report::dynamics_json(model, &ws, &dy, config))
    }

    /// Warnings the checks raised (massless links, ...).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// Joint angles by model joint (rad).
    #[getter]
    fn joint_angles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (j, q) in self.model.joints().iter().zip(&self.config.q) {
            d.set_item(&j.name, q)?;
        }
        Ok(d)
    }
}

/// A robot from its URDF, to configure from Python values.
#[pyclass(module = "ffp", frozen)]
pub struct Robot {
    model: Arc<RustModel>,
    urdf: PathBuf,
}

#[pymethods]
impl Robot {
    /// Load a URDF. `legs`: `{leg name: foot link}` (or pairs) in order; default
    /// ANYmal's `LF RF LH RH` ending at `*_FOOT`.
    #[staticmethod]
    #[pyo3(signature = (path, legs = None))]
    fn from_urdf(path: PathBuf, legs: Option<&Bound<'_, PyAny>>) -> PyResult<Robot> {
        let spec = match legs {
            None => LegSpec::Anymal,
            Some(l) => {
                let pairs: Vec<(String, String)> = match l.cast::<PyDict>() {
                    Ok(d) => d
                        .iter()
                        .map(|(k, v)| Ok((k.extract()?, v.extract()?)))
                        .collect::<PyResult<_>>(),
                    Err(_) => l.extract(),
                }
                .map_err(|_| err("legs: expected {leg: foot link} or [(leg, foot link), ...]"))?;
                LegSpec::Named(pairs)
            }
        };
        let model = RustModel::from_urdf_file(&path, &spec).map_err(err)?;
        Ok(Robot {
            model: Arc::new(model),
            urdf: path,
        })
    }

    /// Leg names, model order.
    #[getter]
    fn legs(&self) -> Vec<String> {
        self.model.legs().iter().map(|l| l.name.clone()).collect()
    }

    /// Joint names, model order.
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.model.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// Total mass (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// A configuration from the fields of a case file's `input`
    /// (`docs/case-format.md`) as keyword arguments: `base_position`,
    /// `base_quat_xyzw`, `joint_angles` (dict), `manip_leg`,
    /// `stance_legs`, `mu` (number or dict), `pyramid_faces`, and the
    /// optional ones. Checked exactly as a case file is; errors name the
    /// field as `input.<field>`.
    #[pyo3(signature = (**fields))]
    fn configure(&self, fields: Option<&Bound<'_, PyDict>>) -> PyResult<Configuration> {
        let mut input = match fields {
            Some(d) => to_json(d.as_any(), "input")?,
            None => Value::Object(Default::default()),
        };
        configure(&self.model, &self.urdf, &mut input)
    }

    /// Solve one configuration given as keyword arguments (see
    /// `configure`), with `method`.
    #[pyo3(signature = (method = "lifted", **fields))]
    fn solve(
        &self,
        py: Python<'_>,
        method: &str,
        fields: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Solution> {
        self.configure(fields)?.solve(py, method)
    }

    fn __repr__(&self) -> String {
        format!(
            "<ffp.Robot {}: {} legs, {:.3} kg>",
            self.model.name(),
            self.model.legs().len(),
            self.model.total_mass()
        )
    }
}

fn configure(model: &Arc<RustModel>, urdf: &Path, input: &mut Value) -> PyResult<Configuration> {
    let Value::Object(map) = input else {
        return Err(err("input: expected keyword arguments"));
    };
    // The case parser wants the URDF's path; the model is the robot's.
    map.entry("urdf")
        .or_insert_with(|| Value::String(urdf.display().to_string()));
    let origin = Path::new("<python configuration>");
    let (config, warnings) = Case::config_for_model(model, input, origin).map_err(err)?;
    Ok(Configuration {
        model: model.clone(),
        config,
        origin: origin.display().to_string(),
        warnings,
    })
}

/// Solve the FFP of a case file (`ffp solve`).
#[pyfunction]
#[pyo3(signature = (path, method = "lifted"))]
fn solve_case(py: Python<'_>, path: PathBuf, method: &str) -> PyResult<Solution> {
    Configuration::load(path)?.solve(py, method)
}

/// The model numbers of a case file (`ffp model`).
#[pyfunction]
fn model_case(path: PathBuf) -> PyResult<Model> {
    Ok(Configuration::load(path)?.model())
}

/// The dynamics of a case file (`ffp dynamics`): see
/// `Configuration.dynamics`.
#[pyfunction]
fn dynamics_case<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    Configuration::load(path)?.dynamics(py)
}

/// Solve many configurations in parallel (rayon; `threads` workers, default
/// one per core), without the GIL. Returns one `Solution` per
/// configuration, in order; the first failure raises.
#[pyfunction]
#[pyo3(signature = (configs, method = "lifted", threads = None))]
fn solve_many(
    py: Python<'_>,
    configs: &Bound<'_, PyList>,
    method: &str,
    threads: Option<usize>,
) -> PyResult<Vec<Solution>> {
    let m = method_of(method)?;
    let items: Vec<Configuration> = configs
        .iter()
        .map(|c| {
            c.cast::<Configuration>()
                .map(|b| b.get().clone())
                .map_err(|_| err("configs: expected a list of ffp.Configuration"))
        })
        .collect::<PyResult<_>>()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(err)?;
    let results: Result<Vec<solver::Solution>, String> = py.detach(|| {
        pool.install(|| {
            items
                .par_iter()
                .map(|c| solve_config(&c.model, &c.config, m, &c.origin))
                .collect()
        })
    });
    Ok(results
        .map_err(err)?
        .into_iter()
        .zip(&items)
        .map(|(inner, c)| Solution {
            inner,
            model: c.model.clone(),
        })
        .collect())
}

/// Sweep a spec (`ffp sweep SPEC -o OUT`) into a table file, in parallel
/// without the GIL; `progress(done, total)` is called about a hundred
/// times from the workers (its exceptions are ignored). Returns the number
/// of cells. The file is written to a temporary name and renamed.
#[pyfunction]
#[pyo3(signature = (spec, out, progress = None))]
fn sweep(
    py: Python<'_>,
    spec: PathBuf,
    out: PathBuf,
    progress: Option<Py<PyAny>>,
) -> PyResult<u64> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let s = ffp::sweep::Spec::load(&spec).map_err(err)?;
    let total = s.n_cells();
    let step = (total / 100).max(1);
    let done = AtomicUsize::new(0);
    let report = |_: usize| {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(cb) = progress
            .as_ref()
            .filter(|_| n.is_multiple_of(step) || n == total)
        {
            Python::attach(|py| {
                let _ = cb.call1(py, (n, total));
            });
        }
    };
    let bytes = py.detach(|| {
        let r = ffp::sweep::run(&s, &Tolerances::default(), &report);
        ffp::table::encode(&s.header(), &r.cells)
    });
    let bytes = bytes.map_err(|e| err(format!("{}: {e}", spec.display())))?;
    ffp::table::write_atomic(&out, &bytes)
        .map_err(|e| err(format!("{}: cannot write: {e}", out.display())))?;
    Ok(total as u64)
}

/// ffp: the feasible force polytope of a legged robot's foot.
#[pymodule]
#[pyo3(name = "ffp")]
fn ffp_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("FfpError", m.py().get_type::<FfpError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Solution>()?;
    m.add_class::<Model>()?;
    m.add_class::<Configuration>()?;
    m.add_class::<Robot>()?;
    m.add_class::<table::Table>()?;
    m.add_class::<bound::HapticBound>()?;
    m.add_function(wrap_pyfunction!(solve_case, m)?)?;
    m.add_function(wrap_pyfunction!(model_case, m)?)?;
    m.add_function(wrap_pyfunction!(solve_many, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(dynamics_case, m)?)?;
    Ok(())
}

//! `ffp.Bound`: the haptic bound of `ffp-lookup` (the paper's Sec. III),
//! one device cycle per `update`.

use ffp_lookup::bound::{self, ForcePolytope, Input, MAX_FEET, Output, Settings, Source, Status};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::vec3_arg;
use crate::err;
use crate::table::Table;

/// The haptic bound: joystick position in, device force and foot offset out.
#[pyclass(module = "ffp", name = "Bound")]
pub struct HapticBound {
    inner: bound::Bound,
    out: Output,
}

fn f64_of(d: &Bound<'_, PyDict>, key: &str, into: &mut f64) -> PyResult<()> {
    if let Some(v) = d.get_item(key)? {
        *into = v
            .extract()
            .map_err(|_| err(format!("{key}: expected a number")))?;
    }
    Ok(())
}

#[pymethods]
impl HapticBound {
    /// A bound with the settings given as keywords (default: the paper's):
    /// `stiffness` (N/m, a number or three), `scaling`, `shrink`,
    /// `wall_margin`, `wall_stiffness`, `wall_damping`, `force_limit`,
    /// `dead_band`, `feedback_gain`, `centering_stiffness`,
    /// `centering_damping`, `com_margin`, `device_to_world` (3 x 3 rows).
    #[new]
    #[pyo3(signature = (**settings))]
    fn new(settings: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut s = Settings::default();
        if let Some(d) = settings {
            for (k, _) in d.iter() {
                let k: String = k.extract()?;
                const KNOWN: [&str; 13] = [
                    "stiffness",
                    "scaling",
                    "shrink",
                    "wall_margin",
                    "wall_stiffness",
                    "wall_damping",
                    "force_limit",
                    "dead_band",
                    "feedback_gain",
                    "centering_stiffness",
                    "centering_damping",
                    "com_margin",
                    "device_to_world",
                ];
                if !KNOWN.contains(&k.as_str()) {
                    return Err(err(format!("{k}: not a setting of the bound")));
                }
            }
            if let Some(v) = d.get_item("stiffness")? {
                s.stiffness = match v.extract::<f64>() {
                    Ok(k) => [k; 3],
                    Err(_) => vec3_arg(&v, "stiffness")?,
                };
            }
            for (key, field) in [
                ("scaling", &mut s.scaling),
                ("shrink", &mut s.shrink),
                ("wall_margin", &mut s.wall_margin),
                ("wall_stiffness", &mut s.wall_stiffness),
                ("wall_damping", &mut s.wall_damping),
                ("force_limit", &mut s.force_limit),
                ("dead_band", &mut s.dead_band),
                ("feedback_gain", &mut s.feedback_gain),
                ("centering_stiffness", &mut s.centering_stiffness),
                ("centering_damping", &mut s.centering_damping),
                ("com_margin", &mut s.com_margin),
            ] {
                f64_of(d, key, field)?;
            }
            if let Some(v) = d.get_item("device_to_world")? {
                let rows: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
                if rows.len() != 3 {
                    return Err(err("device_to_world: expected three rows"));
                }
                for (i, r) in rows.iter().enumerate() {
                    s.device_to_world[i] = vec3_arg(r, "device_to_world")?;
                }
            }
        }
        Ok(HapticBound {
            inner: bound::Bound::new(s),
            out: Output::default(),
        })
    }

    /// One device cycle. The force bound from `A` and `b` (an FFP's
    /// facets, e.g. a `Solution`'s) or from `table` at `key`
    /// (`interpolate`: the conservative simplex query). `foot_error` is
    /// the measured `x_d - x` (m, world): the contact force is `K e`. The
    /// CoM bound is on with three or more `feet` (ground points x, y),
    /// `com` (x, y) and `com_map` (2 x 3). Returns the outputs as a dict,
    /// with "status".
    #[pyo3(signature = (position, velocity, gripper = false, A = None, b = None, table = None, key = None, interpolate = false, foot_error = None, com = None, com_map = None, feet = None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        position: &Bound<'_, PyAny>,
        velocity: &Bound<'_, PyAny>,
        gripper: bool,
        A: Option<&Bound<'_, PyAny>>,
        b: Option<Vec<f64>>,
        table: Option<PyRef<'_, Table>>,
        key: Option<Vec<f64>>,
        interpolate: bool,
        foot_error: Option<&Bound<'_, PyAny>>,
        com: Option<[f64; 2]>,
        com_map: Option<[[f64; 3]; 2]>,
        feet: Option<Vec<[f64; 2]>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut poly = ForcePolytope::default();
        let key = key.unwrap_or_default();
        let source = match (A, b, table.as_ref()) {
            (Some(a), Some(b), None) => {
                let rows: Vec<Bound<'_, PyAny>> = a.try_iter()?.collect::<PyResult<_>>()?;
                if rows.len() != b.len() {
                    return Err(err(format!("A has {} rows, b {}", rows.len(), b.len())));
                }
                for (r, bk) in rows.iter().zip(&b) {
                    poly.push(vec3_arg(r, "A")?, *bk)
                        .map_err(|s| err(format!("A, b: {s:?}")))?;
                }
                Source::Polytope(&poly)
            }
            (None, None, Some(t)) => Source::Table {
                table: t.table(),
                key: &key,
                interpolate,
            },
            _ => return Err(err("give the force bound as A and b, or as table and key")),
        };
        let feet = feet.unwrap_or_default();
        if feet.len() > MAX_FEET {
            return Err(err(format!("feet: at most {MAX_FEET}")));
        }
        let mut fa = [[0.0; 2]; MAX_FEET];
        fa[..feet.len()].copy_from_slice(&feet);
        let input = Input {
            position: vec3_arg(position, "position")?,
            velocity: vec3_arg(velocity, "velocity")?,
            gripper,
            source,
            foot_error: foot_error
                .map(|e| vec3_arg(e, "foot_error"))
                .transpose()?
                .unwrap_or([0.0; 3]),
            com: com.unwrap_or([0.0; 2]),
            com_map: com_map.unwrap_or([[0.0; 3]; 2]),
            feet: fa,
            n_feet: feet.len(),
        };
        let status = self.inner.update(&input, &mut self.out);
        let o = &self.out;
        let d = PyDict::new(py);
        d.set_item(
            "status",
            match status {
                Status::Ok => "ok".to_string(),
                other => format!("{other:?}"),
            },
        )?;
        d.set_item("device_force", o.device_force.to_vec())?;
        d.set_item("foot_offset", o.foot_offset.to_vec())?;
        d.set_item("active_facets", o.active_count)?;
        d.set_item("near", o.near)?;
        d.set_item("outside", o.outside)?;
        d.set_item("extrapolated", o.extrapolated)?;
        d.set_item("origin_outside", o.origin_outside)?;
        d.set_item("force_margin", o.force_margin)?;
        Ok(d)
    }
}

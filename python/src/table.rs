//! `ffp.Table`: a look-up table file (`ffp sweep`) and its queries, the
//! runtime crate's (`ffp-lookup`) answers.

use std::path::PathBuf;

use ffp_lookup::table::{Answer, QueryError, Table as RustTable};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::vec3_arg;
use crate::err;

self_cell::self_cell!(
    /// The file's bytes and the checked table that borrows them.
    struct Loaded {
        owner: Vec<u8>,
        #[covariant]
        dependent: RustTable,
    }
);

/// A look-up table of FFPs over a grid of configurations (`ffp sweep`).
#[pyclass(module = "ffp", frozen)]
pub struct Table {
    loaded: Loaded,
    path: PathBuf,
}

fn query(path: &std::path::Path, e: QueryError) -> PyErr {
    err(format!("{}: {e:?}", path.display()))
}

fn key_of(key: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    key.try_iter()
        .and_then(|it| it.map(|x| x?.extract::<f64>()).collect())
        .map_err(|_| err("key: expected one number per axis"))
}

fn answer<'py>(py: Python<'py>, a: Answer) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("value", a.value)?;
    d.set_item("cell", a.cell)?;
    d.set_item("clamped", a.clamped)?;
    Ok(d)
}

impl Table {
    /// `query` at `key` for `f`, as a dict.
    fn ask<'py>(
        &self,
        py: Python<'py>,
        key: &Bound<'_, PyAny>,
        f: &Bound<'_, PyAny>,
        query_fn: impl Fn(&RustTable<'_>, &[f64], &[f64; 3]) -> Result<Answer, QueryError>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (k, f) = (key_of(key)?, vec3_arg(f, "f")?);
        let a = query_fn(self.table(), &k, &f).map_err(|e| query(&self.path, e))?;
        answer(py, a)
    }

    /// The checked table.
    pub(crate) fn table(&self) -> &RustTable<'_> {
        self.loaded.borrow_dependent()
    }
}

#[pymethods]
impl Table {
    /// Load and check a table file.
    #[new]
    fn new(path: PathBuf) -> PyResult<Table> {
        let bytes = std::fs::read(&path)
            .map_err(|e| err(format!("{}: cannot read: {e}", path.display())))?;
        let loaded = Loaded::try_new(bytes, |b| RustTable::from_bytes(b))
            .map_err(|e| err(format!("{}: {e}", path.display())))?;
        Ok(Table { loaded, path })
    }

    /// The grid's axes: `[(name, lo, hi, count), ...]`.
    #[getter]
    fn axes(&self) -> Vec<(String, f64, f64, u32)> {
        self.loaded
            .borrow_dependent()
            .axes()
            .iter()
            .map(|a| (a.name.to_string(), a.lo, a.hi, a.count))
            .collect()
    }

    /// Number of cells.
    #[getter]
    fn n_cells(&self) -> u64 {
        self.loaded.borrow_dependent().n_cells()
    }

    /// The robot the table was swept for.
    #[getter]
    fn robot(&self) -> String {
        self.loaded.borrow_dependent().robot().to_string()
    }

    /// Margin (N) of force `f` at the cell nearest `key`:
    /// `{"value", "cell", "clamped"}`.
    fn margin<'py>(
        &self,
        py: Python<'py>,
        key: &Bound<'_, PyAny>,
        f: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        self.ask(py, key, f, |t, k, f| t.margin(k, f))
    }

    /// The conservative margin between grid points (the simplex's corner
    /// cells), as `margin`.
    fn margin_simplex<'py>(
        &self,
        py: Python<'py>,
        key: &Bound<'_, PyAny>,
        f: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        self.ask(py, key, f, |t, k, f| t.margin_simplex(k, f))
    }

    /// The bounded blend between grid points: the corner margins by
    /// barycentric weight minus the grid box's calibrated error bound
    /// (conservative, and closer than `margin_simplex`), as `margin`. A
    /// non-negative value is a lower bound of the margin (as far as the
    /// calibration measured); a negative one estimates how far outside the
    /// force is.
    fn margin_bounded<'py>(
        &self,
        py: Python<'py>,
        key: &Bound<'_, PyAny>,
        f: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        self.ask(py, key, f, |t, k, f| t.margin_bounded(k, f))
    }

    /// An estimate of the margin between grid points, not a bound (the
    /// simplex's corner margins weighted by the key's barycentric
    /// coordinates), as `margin`.
    fn margin_blend<'py>(
        &self,
        py: Python<'py>,
        key: &Bound<'_, PyAny>,
        f: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        self.ask(py, key, f, |t, k, f| t.margin_blend(k, f))
    }

    /// Whether `f` lies in `shrink` times the FFP of the cell nearest `key`.
    #[pyo3(signature = (key, f, shrink = 1.0))]
    fn contains(
        &self,
        key: &Bound<'_, PyAny>,
        f: &Bound<'_, PyAny>,
        shrink: f64,
    ) -> PyResult<bool> {
        let t = self.loaded.borrow_dependent();
        let (k, f) = (key_of(key)?, vec3_arg(f, "f")?);
        let (i, _) = t.nearest(&k).map_err(|e| query(&self.path, e))?;
        let cell = t.cell(i).ok_or_else(|| err("corrupt table"))?;
        cell.contains(&f, shrink).map_err(|e| query(&self.path, e))
    }

    /// Largest force (N) along `u` at the cell nearest `key`; `None` when
    /// the ray misses.
    fn max_force_along(
        &self,
        key: &Bound<'_, PyAny>,
        u: &Bound<'_, PyAny>,
    ) -> PyResult<Option<f64>> {
        let t = self.loaded.borrow_dependent();
        let (k, u) = (key_of(key)?, vec3_arg(u, "u")?);
        let (i, _) = t.nearest(&k).map_err(|e| query(&self.path, e))?;
        let cell = t.cell(i).ok_or_else(|| err("corrupt table"))?;
        cell.max_force_along(&u).map_err(|e| query(&self.path, e))
    }

    /// Cell `index`: `{"status": name, "A": (n, 3) array, "b": list}` (the
    /// facets; empty for a cell without a polytope).
    fn cell<'py>(&self, py: Python<'py>, index: u64) -> PyResult<Bound<'py, PyDict>> {
        let t = self.loaded.borrow_dependent();
        let cell = t.cell(index).ok_or_else(|| {
            err(format!(
                "index: {index} is not a cell (the table has {})",
                t.n_cells()
            ))
        })?;
        let rows: Vec<Vec<f64>> = cell.facets().map(|r| r.normal.to_vec()).collect();
        let b: Vec<f64> = cell.facets().map(|r| r.offset).collect();
        let d = PyDict::new(py);
        d.set_item("status", format!("{:?}", cell.status))?;
        let a = crate::rows_array(py, &rows)?;
        d.set_item("A", a)?;
        d.set_item("b", b)?;
        Ok(d)
    }
}

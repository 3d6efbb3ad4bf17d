//! Python values to and from JSON values: configurations go through the
//! case file's parser, results come back as the case file's schemas.

use numpy::PyUntypedArrayMethods;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

use crate::err;

/// A Python value (dicts with string keys, lists, tuples, numbers,
/// strings, booleans, None, numpy arrays and scalars) as JSON; `at` names
/// it in errors.
pub fn to_json(obj: &Bound<'_, PyAny>, at: &str) -> PyResult<Value> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        let i: i64 = obj
            .extract()
            .map_err(|_| err(format!("{at}: integer {obj} out of range")))?;
        return Ok(Value::Number(i.into()));
    }
    if obj.is_instance_of::<PyFloat>() {
        let x: f64 = obj.extract()?;
        return Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| err(format!("{at}: {x} is not a finite number")));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut m = Map::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| err(format!("{at}: key {k} is not a string")))?;
            let inner = format!("{at}.{key}");
            m.insert(key, to_json(&v, &inner)?);
        }
        return Ok(Value::Object(m));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut v = Vec::new();
        for (i, x) in obj.try_iter()?.enumerate() {
            v.push(to_json(&x?, &format!("{at}[{i}]"))?);
        }
        return Ok(Value::Array(v));
    }
    // numpy arrays and scalars: their Python equivalent.
    if obj
        .cast::<numpy::PyUntypedArray>()
        .is_ok_and(|a| a.ndim() <= 3)
        || obj.hasattr("item").unwrap_or(false)
    {
        let plain = if obj.hasattr("tolist")? {
            obj.call_method0("tolist")?
        } else {
            obj.call_method0("item")?
        };
        return to_json(&plain, at);
    }
    Err(err(format!(
        "{at}: cannot use a {} here",
        obj.get_type().name()?
    )))
}

/// A JSON value as Python values (dicts, lists, floats, ints, strings).
pub fn from_json<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(from_json(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, from_json(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Three finite numbers from a sequence or array; errors name `name`.
pub fn vec3_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; 3]> {
    let v: Vec<f64> = obj
        .try_iter()
        .and_then(|it| it.map(|x| x?.extract::<f64>()).collect())
        .map_err(|_| err(format!("{name}: expected three numbers")))?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([*x, *y, *z]),
        [_, _, _] => Err(err(format!("{name}: {v:?} has a non-finite number"))),
        _ => Err(err(format!(
            "{name}: expected three numbers, got {}",
            v.len()
        ))),
    }
}

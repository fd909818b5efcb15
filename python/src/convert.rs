//! Conversions between Python values and somalab's parameter values, and numpy helpers.

use std::collections::BTreeMap;

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};
use somalab_core::{Inspect, Inspection, Value};

use crate::errors::bad;

/// A Python number, flag or string as a parameter value (a `bool` is a flag, not the number 1).
pub fn value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() || v.is_instance_of::<PyFloat>() {
        return Ok(Value::Num(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::Text(v.extract()?));
    }
    // numpy scalars and other numbers.
    if let Ok(x) = v.extract::<f64>() {
        return Ok(Value::Num(x));
    }
    Err(bad(format!(
        "bad value for `{key}`: {}; expected a number, a bool or a string",
        v.repr().map(|r| r.to_string()).unwrap_or_default()
    )))
}

/// A dict of parameters (`None` is empty).
pub fn table(d: Option<&Bound<'_, PyDict>>) -> PyResult<BTreeMap<String, Value>> {
    let mut out = BTreeMap::new();
    if let Some(d) = d {
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            let val = value(&key, &v)?;
            out.insert(key, val);
        }
    }
    Ok(out)
}

/// A parameter value as a Python object.
pub fn to_object<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Num(x) => PyFloat::new(py, *x).into_any(),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Text(s) => PyString::new(py, s).into_any(),
    })
}

/// A 1-D float64 array as a slice, with its expected length checked.
pub fn vector<'a>(
    what: &str,
    a: &'a PyReadonlyArray1<'_, f64>,
    expected: usize,
) -> PyResult<&'a [f64]> {
    let s = a.as_slice().map_err(|_| {
        bad(format!(
            "{what}: the array must be contiguous (np.ascontiguousarray fixes it)"
        ))
    })?;
    if s.len() != expected {
        return Err(bad(format!(
            "{what}: expected {expected} values, found {} (shape {:?})",
            s.len(),
            a.shape()
        )));
    }
    Ok(s)
}

/// Rows of a 2-D array as one row-major vector, with its column count checked.
pub fn rows(what: &str, a: &Bound<'_, PyAny>, cols: usize) -> PyResult<(usize, Vec<f64>)> {
    let arr: numpy::PyReadonlyArray2<'_, f64> = a.extract().map_err(|_| {
        bad(format!(
            "{what}: expected a 2-D float64 array of shape (T, {cols})"
        ))
    })?;
    let shape = arr.shape().to_vec();
    if shape[1] != cols {
        return Err(bad(format!(
            "{what}: expected {cols} columns, found shape {shape:?}"
        )));
    }
    Ok((shape[0], arr.as_array().iter().copied().collect()))
}

/// A row-major `rows × cols` vector as a 2-D array.
pub fn matrix<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    data: Vec<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = Array2::from_shape_vec((rows, cols), data)
        .map_err(|e| bad(format!("internal shape error: {e}")))?;
    Ok(PyArray2::from_owned_array(py, a))
}

/// An inspectable as a float, a 1-D or a 2-D array.
pub fn inspection<'py>(py: Python<'py>, i: Inspection<'_>) -> PyResult<Bound<'py, PyAny>> {
    Ok(match i {
        Inspection::Scalar(x) => PyFloat::new(py, x).into_any(),
        Inspection::Vector(v) => PyArray1::from_slice(py, v).into_any(),
        Inspection::Matrix { rows, cols, data } => {
            matrix(py, rows, cols, data.to_vec())?.into_any()
        }
    })
}

/// Inspectable `name` of `what` (e.g. "the dep brain"), or an error listing the ones it has.
pub fn inspect_named<'py, T: Inspect + ?Sized>(
    py: Python<'py>,
    target: &T,
    name: &str,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    match target.inspect(name) {
        Some(i) => inspection(py, i),
        None => Err(bad(format!(
            "unknown inspectable `{name}` of {what}; it has: {}",
            target.inspectables().join(", ")
        ))),
    }
}

/// The first non-finite value of a slice, as `(index, value)`.
pub fn first_non_finite(v: &[f64]) -> Option<(usize, f64)> {
    v.iter()
        .enumerate()
        .find(|(_, x)| !x.is_finite())
        .map(|(i, x)| (i, *x))
}

/// Writes a file atomically: into a temporary sibling, then renamed over the target.
pub fn write_atomic(path: &str, text: &str) -> PyResult<()> {
    let p = std::path::Path::new(path);
    let name = p
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .ok_or_else(|| bad(format!("{path}: not a file path")))?;
    let tmp = p.with_file_name(format!(".{name}.partial-{}", std::process::id()));
    std::fs::write(&tmp, text)
        .and_then(|_| std::fs::rename(&tmp, p))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            pyo3::exceptions::PyOSError::new_err(format!("{path}: cannot write it ({e})"))
        })
}

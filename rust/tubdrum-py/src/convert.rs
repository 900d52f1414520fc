//! Conversions between Python objects and TOML value trees / numpy arrays.

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use num_complex::Complex64;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use toml::{Table, Value};
use tubdrum_core::{CVec6, Mat6, Vec6};

/// Deepest nesting accepted from Python (the schema needs 4).
const MAX_DEPTH: usize = 16;
/// Longest list (or numpy array, counted in elements) accepted from Python: the schema's longest
/// list is `[operation] profile` (at most 64 pairs); far longer ones are refused before they are
/// converted, so a 50 MB array costs no memory.
pub const MAX_LIST_LEN: usize = 4096;
/// Longest string accepted from Python (names), characters.
pub const MAX_STRING_LEN: usize = 65536;

fn too_long(path: &str, n: usize) -> tubdrum::Error {
    tubdrum::Error::scenario(path, format!("a list of {n} entries is far longer than any scenario field (at most {MAX_LIST_LEN})"))
}

/// Converts a Python object (dict / list / tuple / str / int / float / bool, numpy scalars and
/// arrays through `tolist()`) to a TOML value. `path` names the position for error messages.
pub fn to_value(obj: &Bound<'_, PyAny>, path: &str, depth: usize) -> Result<Value, tubdrum::Error> {
    let err = |msg: String| tubdrum::Error::scenario(path, msg);
    if depth > MAX_DEPTH {
        return Err(err(format!("nested more than {MAX_DEPTH} levels deep")));
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(obj.extract::<bool>().unwrap_or(false)));
    }
    if obj.is_instance_of::<PyInt>() {
        return match obj.extract::<i64>() {
            Ok(i) => Ok(Value::Integer(i)),
            Err(_) => obj
                .extract::<f64>()
                .map(Value::Float)
                .map_err(|_| err("integer too large to be a number".into())),
        };
    }
    if obj.is_instance_of::<PyFloat>() {
        return obj.extract::<f64>().map(Value::Float).map_err(|e| err(e.to_string()));
    }
    if obj.is_instance_of::<PyString>() {
        let n = obj.len().map_err(|e| err(e.to_string()))?;
        if n > MAX_STRING_LEN {
            return Err(err(format!("a string of {n} characters is far longer than any scenario field (at most {MAX_STRING_LEN})")));
        }
        return obj.extract::<String>().map(Value::String).map_err(|e| err(e.to_string()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        if d.len() > MAX_LIST_LEN {
            return Err(too_long(path, d.len()));
        }
        let mut t = Table::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| err("dict keys must be strings".into()))?;
            let child = tubdrum::scenario::reader::join(path, &key);
            t.insert(key, to_value(&v, &child, depth + 1)?);
        }
        return Ok(Value::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let n = obj.len().map_err(|e| err(e.to_string()))?;
        if n > MAX_LIST_LEN {
            return Err(too_long(path, n));
        }
        let mut items = Vec::with_capacity(n);
        for (i, v) in obj.try_iter().map_err(|e| err(e.to_string()))?.enumerate() {
            let v = v.map_err(|e| err(e.to_string()))?;
            items.push(to_value(&v, &format!("{path}[{i}]"), depth + 1)?);
        }
        return Ok(Value::Array(items));
    }
    // numpy scalars and arrays (their size checked before `tolist` copies them)
    if let Ok(size) = obj.getattr("size").and_then(|s| s.extract::<usize>()) {
        if size > MAX_LIST_LEN {
            return Err(too_long(path, size));
        }
    }
    if let Ok(tl) = obj.getattr("tolist") {
        if let Ok(plain) = tl.call0() {
            if !plain.is(obj) {
                return to_value(&plain, path, depth + 1);
            }
        }
    }
    let tname = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    Err(err(format!("unsupported type {tname}; use numbers, strings, lists and dicts")))
}

/// Converts a TOML value tree to plain Python objects.
pub fn from_value<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(f) => f.into_pyobject(py)?.into_any(),
        Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(from_value(py, x)?)?;
            }
            l.into_any()
        }
        Value::Table(t) => table_to_dict(py, t)?.into_any(),
    })
}

/// Converts a TOML table to a Python dict.
pub fn table_to_dict<'py>(py: Python<'py>, t: &Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, x) in t {
        d.set_item(k, from_value(py, x)?)?;
    }
    Ok(d)
}

/// A 6×6 nalgebra matrix as a (6, 6) float64 array.
pub fn mat6<'py>(py: Python<'py>, m: &Mat6<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((6, 6), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// A real 6-vector as a (6,) float64 array.
pub fn vec6<'py>(py: Python<'py>, v: &Vec6<f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from_iter(v.iter().copied()).into_pyarray(py)
}

/// A complex 6-vector as a (6,) complex128 array.
pub fn cvec6<'py>(py: Python<'py>, v: &CVec6<f64>) -> Bound<'py, PyArray1<Complex64>> {
    Array1::from_iter(v.iter().copied()).into_pyarray(py)
}

/// `rows[i][j]`, or None out of range. The result arrays are shaped from the same lengths as the
/// host's vectors, so None never happens; it keeps a mismatch from panicking across the boundary.
pub fn cell<T: Copy, R: AsRef<[T]>>(rows: &[R], i: usize, j: usize) -> Option<T> {
    rows.get(i).and_then(|r| r.as_ref().get(j)).copied()
}

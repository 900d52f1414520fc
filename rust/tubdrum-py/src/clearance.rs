//! Bindings: the end stops' clearance margins. Conversion only; the work is `tubdrum::clearance`.

use crate::machine::PyMachine;
use crate::run;
use num_complex::Complex64;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray3, PyReadonlyArray4, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tubdrum::clearance::{self, Clearance};

fn clearance_dict(py: Python<'_>, c: Clearance) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    let (k, n) = (c.speeds.len(), c.n_stops);
    let shape = |v: Vec<f64>| Array2::from_shape_vec((k, n), v).map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()));
    d.set_item("speeds", Array1::from_vec(c.speeds).into_pyarray(py))?;
    d.set_item("margin", shape(c.margin)?.into_pyarray(py))?;
    d.set_item("excursion", shape(c.excursion)?.into_pyarray(py))?;
    d.set_item("static_approach", c.static_approach)?;
    d.set_item("clearance", c.clearance)?;
    d.set_item("first_contact_speed", c.first_contact_speed)?;
    Ok(d)
}

/// Margins (k, n_stops) from the stop points' orbits: `orbits` (k, n_stops, 3) complex 0-peak
/// amplitudes (m) at `speeds` (rad/s).
#[pyfunction]
fn clearance_margins<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    speeds: PyReadonlyArray1<'py, f64>,
    orbits: PyReadonlyArray3<'py, Complex64>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = machine.inner.clone();
    let w: Vec<f64> = speeds.as_array().iter().copied().collect();
    let o: Vec<Complex64> = orbits.as_array().iter().copied().collect();
    let c = run(py, move || clearance::margins(&m, &w, &o))?;
    clearance_dict(py, c)
}

/// Margins (k, n_stops) from the stop points' periodic orbits: `orbits` (k, n_stops, H + 1, 3)
/// complex, slot 0 the mean displacement from the static position (real part) and slots 1…H the
/// harmonics' 0-peak amplitudes (m), at `speeds` (rad/s).
#[pyfunction]
fn clearance_periodic<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    speeds: PyReadonlyArray1<'py, f64>,
    orbits: PyReadonlyArray4<'py, Complex64>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = machine.inner.clone();
    let w: Vec<f64> = speeds.as_array().iter().copied().collect();
    let shape = orbits.shape().to_vec();
    let harmonics = shape.get(2).copied().unwrap_or(0).saturating_sub(1);
    if shape.get(3) != Some(&3) || harmonics == 0 {
        return Err(crate::to_py_err(
            py,
            tubdrum::Error::argument("orbits", format!("expected shape (k, n_stops, H + 1, 3) with H ≥ 1, got {shape:?}")),
        ));
    }
    let o: Vec<Complex64> = orbits.as_array().iter().copied().collect();
    let c = run(py, move || clearance::margins_periodic(&m, &w, &o, harmonics))?;
    clearance_dict(py, c)
}

/// Margins of the linear steady state at `speeds` (rad/s).
#[pyfunction]
fn clearance_linear<'py>(py: Python<'py>, machine: &PyMachine, speeds: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyDict>> {
    let m = machine.inner.clone();
    let w: Vec<f64> = speeds.as_array().iter().copied().collect();
    let c = run(py, move || clearance::linear(&m, &w))?;
    clearance_dict(py, c)
}

/// Registers this module's functions on `tubdrum._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(clearance_margins, m)?)?;
    m.add_function(wrap_pyfunction!(clearance_periodic, m)?)?;
    m.add_function(wrap_pyfunction!(clearance_linear, m)?)?;
    Ok(())
}

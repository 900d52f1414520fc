//! Bindings: modal analysis (gyroscopic modes, Campbell diagram, critical speeds, connectivity).
//!
//! Each function converts its arguments, makes one call into `tubdrum::modal` with the GIL
//! released (through [`crate::run`]) and returns a dict of numpy arrays; the Python results
//! classes in `tubdrum/modal.py` wrap them.

use crate::convert::cell;
use crate::machine::PyMachine;
use crate::{run, run_with_progress};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use tubdrum::modal::{self, CampbellOptions, Mode, Solver};
use tubdrum_core::NDOF;

/// The fill value of a complex array entry that has no mode (never produced: see `convert::cell`).
const NAN_C: num_complex::Complex64 = num_complex::Complex64::new(f64::NAN, f64::NAN);

fn argument_error(py: Python<'_>, name: &str, message: String) -> PyErr {
    crate::to_py_err(py, tubdrum::Error::argument(name, message))
}

fn speeds_from(py: Python<'_>, speeds: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let arr: PyReadonlyArray1<'_, f64> = speeds.extract().map_err(|_| {
        argument_error(py, "speeds", "expected a 1-D float64 array of speeds in rad/s".to_string())
    })?;
    Ok(arr.as_array().iter().copied().collect())
}

/// Writes the per-mode arrays of `modes` into `d`: eigenvalues (n,), shapes (6, n), whirl_index
/// (n,), energy (6, n).
fn put_modes(py: Python<'_>, d: &Bound<'_, PyDict>, modes: &[Mode]) -> PyResult<()> {
    let n = modes.len();
    d.set_item("eigenvalues", Array1::from_iter(modes.iter().map(|m| m.eigenvalue)).into_pyarray(py))?;
    d.set_item("shapes", Array2::from_shape_fn((NDOF, n), |(j, k)| modes.get(k).and_then(|m| m.shape.get(j)).copied().unwrap_or(NAN_C)).into_pyarray(py))?;
    d.set_item("whirl_index", Array1::from_iter(modes.iter().map(|m| m.whirl_index)).into_pyarray(py))?;
    d.set_item("energy", Array2::from_shape_fn((NDOF, n), |(j, k)| modes.get(k).and_then(|m| m.energy.get(j)).copied().unwrap_or(f64::NAN)).into_pyarray(py))?;
    Ok(())
}

/// Damped gyroscopic modes at `speed` (rad/s): dict with speed, eigenvalues (n,) complex,
/// shapes (6, n) complex, whirl_index (n,), energy (6, n), real_eigenvalues (r,), zero_eigenvalues.
#[pyfunction]
#[pyo3(signature = (machine, speed, solver="schur"))]
fn modes<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>, speed: f64, solver: &str) -> PyResult<Bound<'py, PyDict>> {
    let m = machine.inner.clone();
    let solver = solver.to_string();
    let gm = run(py, move || {
        let solver = Solver::parse(&solver)?;
        modal::ModalSystem::new(&m)?.modes(speed, solver)
    })?;
    let d = PyDict::new(py);
    d.set_item("speed", gm.speed)?;
    put_modes(py, &d, &gm.modes)?;
    d.set_item("real_eigenvalues", Array1::from_vec(gm.real_eigenvalues.clone()).into_pyarray(py))?;
    d.set_item("zero_eigenvalues", gm.zero_eigenvalues)?;
    Ok(d)
}

/// Campbell diagram over `speeds` (1-D float64, rad/s, ascending) in one call: dict with speeds
/// (k,), eigenvalues (k, n) complex (NaN where a branch is absent), whirl_index (k, n),
/// energy (k, n, 6), tracking_mac (k, n), harmonics, and the critical speeds as `critical`:
/// dict of speed, harmonic, branch, and the mode arrays of `modes`.
#[pyfunction]
#[pyo3(signature = (machine, speeds, harmonics=vec![1.0], solver="schur", progress=None))]
fn campbell<'py>(
    py: Python<'py>,
    machine: PyRef<'py, PyMachine>,
    speeds: &Bound<'py, PyAny>,
    harmonics: Vec<f64>,
    solver: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let speeds = speeds_from(py, speeds)?;
    let m = machine.inner.clone();
    let solver = solver.to_string();
    let long = speeds.len() >= 4096; // ~40 ms and more answer Ctrl-C
    let cb = run_with_progress(py, long, progress.as_ref(), move |cancel| {
        let solver = Solver::parse(&solver)?;
        modal::campbell(&m, &speeds, &CampbellOptions { harmonics, solver, cancel })
    })?;
    let k = cb.speeds.len();
    let n = cb.n_branches;
    let d = PyDict::new(py);
    d.set_item("eigenvalues", Array2::from_shape_fn((k, n), |(s, b)| cell(&cb.eigenvalues, s, b).unwrap_or(NAN_C)).into_pyarray(py))?;
    d.set_item("whirl_index", Array2::from_shape_fn((k, n), |(s, b)| cell(&cb.whirl_index, s, b).unwrap_or(f64::NAN)).into_pyarray(py))?;
    d.set_item("energy", Array3::from_shape_fn((k, n, NDOF), |(s, b, j)| cell(&cb.energy, s, b).and_then(|e| e.get(j).copied()).unwrap_or(f64::NAN)).into_pyarray(py))?;
    d.set_item("tracking_mac", Array2::from_shape_fn((k, n), |(s, b)| cell(&cb.tracking_mac, s, b).unwrap_or(f64::NAN)).into_pyarray(py))?;
    d.set_item("harmonics", cb.harmonics.clone())?;
    let crit = PyDict::new(py);
    let cs = &cb.critical_speeds;
    crit.set_item("speed", Array1::from_iter(cs.iter().map(|c| c.speed)).into_pyarray(py))?;
    crit.set_item("harmonic", Array1::from_iter(cs.iter().map(|c| c.harmonic)).into_pyarray(py))?;
    crit.set_item("branch", Array1::from_iter(cs.iter().map(|c| c.branch as i64)).into_pyarray(py))?;
    let cmodes: Vec<Mode> = cs.iter().map(|c| c.mode).collect();
    put_modes(py, &crit, &cmodes)?;
    d.set_item("critical", crit)?;
    d.set_item("speeds", Array1::from_vec(cb.speeds).into_pyarray(py))?;
    Ok(d)
}

/// Undamped critical speeds (rad/s, ascending) for excitation order `harmonic`, from the
/// Hermitian problem A·φ = Ω²·(M − i·(J_p/k)·(E₅₃ − E₃₅))·φ, ω = Ω/k.
#[pyfunction]
#[pyo3(signature = (machine, harmonic=1.0))]
fn undamped_critical_speeds<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>, harmonic: f64) -> PyResult<Bound<'py, PyAny>> {
    let m = machine.inner.clone();
    let v = run(py, move || modal::undamped_critical_speeds(&m, harmonic))?;
    Ok(Array1::from_vec(v).into_pyarray(py).into_any())
}

/// Connectivity measures: dict with frequencies_hz (6,), rigid_body (6,), spread, energy (6, 6)
/// [coordinate, mode], purity (6,), normalized_stiffness (6, 6), coupling (6, 6), threshold, and
/// significant: list of (i, j, c_ij, [causes]).
#[pyfunction]
#[pyo3(signature = (machine, threshold=modal::COUPLING_THRESHOLD))]
fn connectivity<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>, threshold: f64) -> PyResult<Bound<'py, PyDict>> {
    let m = machine.inner.clone();
    let c = run(py, move || modal::connectivity(&m, threshold))?;
    let d = PyDict::new(py);
    d.set_item("frequencies_hz", Array1::from_iter(c.frequencies_hz.iter().copied()).into_pyarray(py))?;
    d.set_item("rigid_body", Array1::from_iter(c.rigid_body.iter().copied()).into_pyarray(py))?;
    d.set_item("spread", c.spread)?;
    d.set_item("energy", Array2::from_shape_fn((NDOF, NDOF), |(j, k)| cell(&c.energy, k, j).unwrap_or(f64::NAN)).into_pyarray(py))?;
    d.set_item("purity", Array1::from_iter(c.purity.iter().copied()).into_pyarray(py))?;
    d.set_item("normalized_stiffness", crate::convert::mat6(py, &c.normalized_stiffness))?;
    d.set_item("coupling", crate::convert::mat6(py, &c.coupling))?;
    d.set_item("threshold", c.threshold)?;
    let sig = PyList::empty(py);
    for s in &c.significant {
        sig.append((s.i, s.j, s.value, s.causes.clone()))?;
    }
    d.set_item("significant", sig)?;
    Ok(d)
}

/// Registers this module's functions on `tubdrum._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(modes, m)?)?;
    m.add_function(wrap_pyfunction!(campbell, m)?)?;
    m.add_function(wrap_pyfunction!(undamped_critical_speeds, m)?)?;
    m.add_function(wrap_pyfunction!(connectivity, m)?)?;
    Ok(())
}

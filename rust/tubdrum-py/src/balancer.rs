//! Bindings: self-balancing devices (`[[balancer]]`). Conversion only; the work is
//! `tubdrum::balancer`.

use crate::machine::PyMachine;
use crate::run_cancellable;
use crate::transient::{profile, six};
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use tubdrum::core::balancer::BalancerKind;
use tubdrum::transient::{self, Method, Options};

/// The devices: one dict per device (kind, particles (indices), rings: list of (radius, axial,
/// particle mass, first, count)).
#[pyfunction]
fn balancer_devices<'py>(py: Python<'py>, machine: &PyMachine) -> PyResult<Bound<'py, PyList>> {
    let b = machine.inner.balancers().map_err(|e| crate::to_py_err(py, e))?;
    let out = PyList::empty(py);
    for i in 0..b.len() {
        let d = PyDict::new(py);
        d.set_item("kind", if b.kind(i) == Some(BalancerKind::Liquid) { "liquid" } else { "ball" })?;
        let rings: Vec<(f64, f64, f64, usize, usize)> =
            b.rings().iter().filter(|r| r.device == i).map(|r| (r.radius, r.axial, r.mass, r.start, r.n)).collect();
        let particles: Vec<usize> = rings.iter().flat_map(|r| r.3..r.3 + r.4).collect();
        d.set_item("rings", rings)?;
        d.set_item("particles", particles)?;
        out.append(d)?;
    }
    Ok(out)
}

/// Time integration with the devices: the dict of `transient_simulate` plus `balancer_angles`
/// and `balancer_rates` (k, n) and `static_pose` (6,).
#[pyfunction]
#[pyo3(signature = (machine, kind, points, t_end, t_eval=None, method="auto".to_string(), rtol=1e-8, atol=None,
                    step=None, q0=None, qdot0=None, accelerations=false, model="nonlinear".to_string(), angles0=None))]
#[allow(clippy::too_many_arguments)]
fn balancer_simulate<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    kind: String,
    points: Vec<(f64, f64)>,
    t_end: f64,
    t_eval: Option<PyReadonlyArray1<'py, f64>>,
    method: String,
    rtol: f64,
    atol: Option<f64>,
    step: Option<f64>,
    q0: Option<Vec<f64>>,
    qdot0: Option<Vec<f64>>,
    accelerations: bool,
    model: String,
    angles0: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = machine.inner.clone();
    let te: Option<Vec<f64>> = t_eval.map(|a| a.as_array().iter().copied().collect());
    let w_max = points.iter().fold(0.0f64, |a, p| a.max(p.1));
    let cycles = t_end * w_max.max(2.0 * std::f64::consts::PI * 10.0) / (2.0 * std::f64::consts::PI);
    let long = cycles > 2000.0;
    let r = run_cancellable(py, long, move |cancel| {
        let p = profile(&kind, &points)?;
        let opts = Options {
            model: transient::Model::parse(&model)?,
            method: Method::parse(&method, 0.9)?,
            t_eval: te,
            rtol,
            atol,
            step,
            q0: six("q0", q0)?,
            qdot0: six("qdot0", qdot0)?,
            accelerations,
        };
        tubdrum::balancer::simulate(&m, &p, t_end, &opts, angles0.as_deref(), cancel)
    })?;
    let n = r.n_particles;
    let k = r.transient.t.len();
    let d = crate::transient::transient_dict(py, r.transient)?;
    let shape = |v: Vec<f64>| numpy::ndarray::Array2::from_shape_vec((k, n), v).map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()));
    d.set_item("balancer_angles", shape(r.angles)?.into_pyarray(py))?;
    d.set_item("balancer_rates", shape(r.rates)?.into_pyarray(py))?;
    d.set_item("static_pose", Array1::from_vec(r.static_pose.to_vec()).into_pyarray(py))?;
    Ok(d)
}

/// The balanced periodic orbit at `speed` (rad/s) and its Floquet multipliers.
#[pyfunction]
fn balancer_steady_state<'py>(py: Python<'py>, machine: &PyMachine, speed: f64) -> PyResult<Bound<'py, PyDict>> {
    let m = machine.inner.clone();
    let s = crate::run(py, move || tubdrum::balancer::balanced_state(&m, speed))?;
    let d = PyDict::new(py);
    d.set_item("speed", s.speed)?;
    d.set_item("state", Array1::from_vec(s.state).into_pyarray(py))?;
    d.set_item("angles", Array1::from_vec(s.angles).into_pyarray(py))?;
    let mult: Vec<num_complex::Complex64> = s.multipliers.iter().map(|&(re, im)| num_complex::Complex64::new(re, im)).collect();
    d.set_item("multipliers", Array1::from_vec(mult).into_pyarray(py))?;
    d.set_item("spectral_radius", s.spectral_radius)?;
    d.set_item("iterations", s.iterations)?;
    d.set_item("residual", s.residual)?;
    Ok(d)
}

/// The lowest speed in [lo, hi] above which the balanced state is stable (None: nowhere).
#[pyfunction]
#[pyo3(signature = (machine, lo, hi, n_scan=16))]
fn balancer_stability_boundary(py: Python<'_>, machine: &PyMachine, lo: f64, hi: f64, n_scan: usize) -> PyResult<Option<f64>> {
    let m = machine.inner.clone();
    crate::run(py, move || tubdrum::balancer::stability_boundary(&m, lo, hi, n_scan))
}

/// Registers this module's functions on `tubdrum._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(balancer_steady_state, m)?)?;
    m.add_function(wrap_pyfunction!(balancer_stability_boundary, m)?)?;
    m.add_function(wrap_pyfunction!(balancer_devices, m)?)?;
    m.add_function(wrap_pyfunction!(balancer_simulate, m)?)?;
    Ok(())
}

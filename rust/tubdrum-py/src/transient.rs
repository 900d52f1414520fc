//! Bindings: time integration (speed profiles, integrators, run-ups). Conversion only; the work
//! is `tubdrum::transient`.

use crate::machine::PyMachine;
use crate::{run, run_cancellable};
use num_complex::Complex64;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tubdrum::core::profile::{Interpolation, Profile};
use tubdrum::transient::{self, Method, Options};

fn interpolation(kind: &str) -> tubdrum::Result<Interpolation> {
    match kind {
        "linear" => Ok(Interpolation::Linear),
        "smooth" => Ok(Interpolation::Smooth),
        _ => Err(tubdrum::Error::argument("profile", format!("unknown interpolation {kind:?}; use \"linear\" or \"smooth\""))),
    }
}

pub(crate) fn profile(kind: &str, points: &[(f64, f64)]) -> tubdrum::Result<Profile<f64>> {
    transient::profile_from_points(points, interpolation(kind)?)
}

pub(crate) fn six(name: &str, v: Option<Vec<f64>>) -> tubdrum::Result<[f64; 6]> {
    match v {
        None => Ok([0.0; 6]),
        Some(v) => <[f64; 6]>::try_from(v.as_slice())
            .map_err(|_| tubdrum::Error::argument(name, format!("must hold 6 numbers (x, y, z, alpha, beta, gamma), got {}", v.len()))),
    }
}

pub(crate) fn rows(py: Python<'_>, v: Vec<f64>, cols: usize) -> PyResult<Bound<'_, PyAny>> {
    let k = v.len() / cols;
    let a = Array2::from_shape_vec((k, cols), v).map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py).into_any())
}

/// θ(t), ω(t), ω̇(t) of a profile (`kind` "linear" | "smooth", knots (t s, ω rad/s)) at times `t`.
#[pyfunction]
fn transient_profile_eval<'py>(
    py: Python<'py>,
    kind: String,
    points: Vec<(f64, f64)>,
    t: PyReadonlyArray1<'py, f64>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let ts: Vec<f64> = t.as_array().iter().copied().collect();
    let (a, b, c) = run(py, move || {
        let p = profile(&kind, &points)?;
        let mut out = (Vec::with_capacity(ts.len()), Vec::with_capacity(ts.len()), Vec::with_capacity(ts.len()));
        for &x in &ts {
            let s = p.state(x);
            out.0.push(s.theta);
            out.1.push(s.omega);
            out.2.push(s.omegadot);
        }
        Ok(out)
    })?;
    Ok((
        Array1::from_vec(a).into_pyarray(py).into_any(),
        Array1::from_vec(b).into_pyarray(py).into_any(),
        Array1::from_vec(c).into_pyarray(py).into_any(),
    ))
}

/// Validates a profile (raises ArgumentError naming the bad point).
#[pyfunction]
fn transient_profile_check(py: Python<'_>, kind: String, points: Vec<(f64, f64)>) -> PyResult<()> {
    run(py, move || profile(&kind, &points).map(|_| ()))
}

/// Steady-state amplitudes X(ω) (k, 6) complex, through the core's harmonic solve.
#[pyfunction]
fn transient_steady_state<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    speeds: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let m = machine.inner.clone();
    let w: Vec<f64> = speeds.as_array().iter().copied().collect();
    let xs = run(py, move || transient::steady_state(&m, &w))?;
    let k = xs.len();
    let a = Array2::<Complex64>::from_shape_fn((k, 6), |(i, j)| xs.get(i).and_then(|x| x.get(j)).copied().unwrap_or(Complex64::new(f64::NAN, f64::NAN)));
    Ok(a.into_pyarray(py).into_any())
}

/// Time integration; returns a dict of arrays (t, q, qdot, [qddot], theta, speed, accel,
/// support_forces (k, n, 3)) and the method used, step and work counters.
#[pyfunction]
#[pyo3(signature = (machine, kind, points, t_end, t_eval=None, method="auto".to_string(), rtol=1e-8, atol=None,
                    step=None, rho_inf=0.9, q0=None, qdot0=None, accelerations=false, model="linear".to_string()))]
#[allow(clippy::too_many_arguments)]
fn transient_simulate<'py>(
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
    rho_inf: f64,
    q0: Option<Vec<f64>>,
    qdot0: Option<Vec<f64>>,
    accelerations: bool,
    model: String,
) -> PyResult<Bound<'py, PyDict>> {
    let m = machine.inner.clone();
    // the output times read in place (a non-contiguous array is copied once)
    let te_owned: Option<Vec<f64>> = match &t_eval {
        Some(a) if a.as_slice().is_err() => Some(a.as_array().iter().copied().collect()),
        _ => None,
    };
    let te: Option<&[f64]> = match (&te_owned, &t_eval) {
        (Some(v), _) => Some(v.as_slice()),
        (None, Some(a)) => a.as_slice().ok(),
        (None, None) => None,
    };
    // Worth a worker thread (Ctrl-C polling) only when the run is long: more than 5000 cycles of
    // the drum (or of 10 Hz, for slow profiles), 10⁶ fixed steps or 10⁶ output samples. The
    // reference run-up (400 revolutions, ~3 ms) stays on the calling thread.
    let w_max = points.iter().fold(0.0f64, |a, p| a.max(p.1));
    let cycles = t_end * w_max.max(2.0 * std::f64::consts::PI * 10.0) / (2.0 * std::f64::consts::PI);
    let fixed_steps = step.map_or(0.0, |h| t_end / h);
    let samples = te.map_or(0, |v| v.len());
    let long = cycles > 5000.0 || fixed_steps > 1e6 || samples > 1_000_000;
    let r = run_cancellable(py, long, move |cancel| {
        let p = profile(&kind, &points)?;
        let opts = Options {
            model: transient::Model::parse_for(&model, &m)?,
            method: Method::parse(&method, rho_inf)?,
            t_eval: None,
            rtol,
            atol,
            step,
            q0: six("q0", q0)?,
            qdot0: six("qdot0", qdot0)?,
            accelerations,
        };
        transient::simulate_history_with(&m, &p, t_end, &opts, te, cancel)
    })?;
    transient_dict(py, r)
}

/// A time history as the dict `tubdrum.transient` reads: t, q, qdot, [qddot], the model and
/// method used, step and work counters; when the run computed them (the nonlinear model) also
/// theta, speed, accel, pose, support_forces (k, n, 3) and the friction-damper and stop arrays,
/// which a linear run leaves to [`transient_linear_outputs`] and `transient_profile_eval`. Every array is handed to NumPy
/// without a copy (it owns the Rust buffer).
pub(crate) fn transient_dict(py: Python<'_>, r: transient::Transient) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    let k = r.t.len();
    d.set_item("method", r.method.name())?;
    d.set_item("model", r.model_name())?;
    d.set_item("t", Array1::from_vec(r.t).into_pyarray(py))?;
    d.set_item("q", rows(py, r.q, 6)?)?;
    d.set_item("qdot", rows(py, r.qdot, 6)?)?;
    if let Some(a) = r.qddot {
        d.set_item("qddot", rows(py, a, 6)?)?;
    }
    d.set_item("n_dampers", r.contact.n_dampers)?;
    d.set_item("n_stops", r.contact.n_stops)?;
    if r.outputs {
        d.set_item("theta", Array1::from_vec(r.theta).into_pyarray(py))?;
        d.set_item("speed", Array1::from_vec(r.speed).into_pyarray(py))?;
        d.set_item("accel", Array1::from_vec(r.accel).into_pyarray(py))?;
        put_outputs(py, &d, Some(r.pose), Some(r.support_forces), Some(r.contact), k, r.n_supports)?;
    }
    d.set_item("step", r.step)?;
    d.set_item("n_steps", r.stats.n_steps)?;
    d.set_item("n_rejected", r.stats.n_rejected)?;
    d.set_item("n_rhs", r.stats.n_rhs)?;
    Ok(d)
}

/// pose (k, 6), support_forces (k, n, 3), damper_forces (k, n_dampers), stop_forces (k, n_stops)
/// and the per-stop impacts, peak forces and smallest gaps, into `d` (the parts given).
fn put_outputs(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    pose: Option<Vec<f64>>,
    support_forces: Option<Vec<f64>>,
    contact: Option<transient::ContactOutputs>,
    k: usize,
    n_supports: usize,
) -> PyResult<()> {
    if let Some(p) = pose {
        d.set_item("pose", rows(py, p, 6)?)?;
    }
    if let Some(f) = support_forces {
        let sf = Array3::from_shape_vec((k, n_supports, 3), f).map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        d.set_item("support_forces", sf.into_pyarray(py))?;
    }
    if let Some(c) = contact {
        d.set_item("damper_forces", rows(py, c.damper_forces, c.n_dampers.max(1))?)?;
        d.set_item("stop_forces", rows(py, c.stop_forces, c.n_stops.max(1))?)?;
        d.set_item("stop_impacts", c.stop_impacts)?;
        d.set_item("stop_peak_forces", c.stop_peak_forces)?;
        d.set_item("stop_min_gaps", c.stop_min_gaps)?;
    }
    Ok(())
}

/// The outputs a linear run derives from its history, each for all samples in one call: q and
/// qdot (k, 6; m, rad and m/s, rad/s) of `transient_simulate` give `parts` of
/// - "pose": the pose q_s + q (k, 6);
/// - "support_forces": Kᵢ·T(rᵢ)·q, Hᵢ·T(rᵢ)·q̇ (k, n, 3; N);
/// - "contact": each damper's dashpot force along its axis (k, n_dampers; N), the stops'
///   contact forces (zero), impacts, peak forces and smallest gaps (m);
///
/// (default all three), the same values, bit for bit, as a run that computed them eagerly.
#[pyfunction]
#[pyo3(signature = (machine, q, qdot, parts=None))]
fn transient_linear_outputs<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    q: PyReadonlyArray2<'py, f64>,
    qdot: PyReadonlyArray2<'py, f64>,
    parts: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (qa, va) = (q.as_array(), qdot.as_array());
    if qa.ncols() != 6 || va.shape() != qa.shape() {
        let e = tubdrum::Error::argument("q", format!("q and qdot must both be (k, 6), got {:?} and {:?}", qa.shape(), va.shape()));
        return Err(crate::to_py_err(py, e));
    }
    const PARTS: [&str; 3] = ["pose", "support_forces", "contact"];
    if let Some(bad) = parts.iter().flatten().find(|p| !PARTS.contains(&p.as_str())) {
        let e = tubdrum::Error::argument("parts", format!("unknown part {bad:?}; use \"pose\", \"support_forces\" or \"contact\""));
        return Err(crate::to_py_err(py, e));
    }
    let want = |p: &str| parts.as_ref().is_none_or(|v| v.iter().any(|x| x == p));
    let (w_pose, w_forces, w_contact) = (want("pose"), want("support_forces"), want("contact"));
    let k = qa.nrows();
    // C-contiguous arrays (the run's own) are read in place; others are copied once
    fn flat<'a>(a: &numpy::ndarray::ArrayView2<'a, f64>) -> std::borrow::Cow<'a, [f64]> {
        match a.to_slice() {
            Some(s) => std::borrow::Cow::Borrowed(s),
            None => std::borrow::Cow::Owned(a.iter().copied().collect()),
        }
    }
    let (qs, vs) = (flat(&qa), flat(&va));
    let m = &machine.inner;
    let n_supports = m.model.springs().len() + m.model.dampers().len();
    let (pose, forces, contact) = run(py, || {
        Ok((
            w_pose.then(|| transient::linear_pose(m, &qs)),
            w_forces.then(|| transient::support_forces(m, &qs, &vs)),
            w_contact.then(|| transient::linear_contact(m, &qs, &vs)),
        ))
    })?;
    let d = PyDict::new(py);
    put_outputs(py, &d, pose, forces, contact, k, n_supports)?;
    Ok(d)
}

/// Registers this module's functions on `tubdrum._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(transient_linear_outputs, m)?)?;
    m.add_function(wrap_pyfunction!(transient_profile_eval, m)?)?;
    m.add_function(wrap_pyfunction!(transient_profile_check, m)?)?;
    m.add_function(wrap_pyfunction!(transient_steady_state, m)?)?;
    m.add_function(wrap_pyfunction!(transient_simulate, m)?)?;
    Ok(())
}

//! Bindings: the cabinet's 12-coordinate linear model (matrices, static loads, modes, Campbell,
//! unbalance response with foot and support forces, walking margins). Each function converts its
//! arguments, calls `tubdrum::cabinet` once with the GIL released and returns a dict of arrays;
//! `tubdrum/cabinet.py` wraps them into the same result types as the 6-coordinate analyses.

use crate::machine::PyMachine;
use crate::run;
use num_complex::Complex64;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tubdrum::cabinet::modal::{self as cmodal, Mode12};
use tubdrum::cabinet::{walking, CVec12, Mat12, NQ};

const NAN_C: Complex64 = Complex64::new(f64::NAN, f64::NAN);

fn mat12<'py>(py: Python<'py>, m: &Mat12) -> Bound<'py, PyAny> {
    Array2::from_shape_fn((NQ, NQ), |(i, j)| m.get((i, j)).copied().unwrap_or(f64::NAN)).into_pyarray(py).into_any()
}

fn speeds_from(py: Python<'_>, speeds: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let arr: PyReadonlyArray1<'_, f64> = speeds.extract().map_err(|_| {
        crate::to_py_err(py, tubdrum::Error::argument("speeds", "expected a 1-D float64 array of speeds in rad/s"))
    })?;
    Ok(arr.as_array().iter().copied().collect())
}

fn system(py: Python<'_>, m: &PyMachine) -> PyResult<tubdrum::cabinet::CabinetSystem> {
    m.inner.cabinet_system().cloned().map_err(|e| crate::to_py_err(py, e))
}

fn finite(py: Python<'_>, values: &[(&str, f64)]) -> PyResult<()> {
    for (name, v) in values {
        if !v.is_finite() {
            return Err(crate::to_py_err(py, tubdrum::Error::argument(*name, format!("must be a finite number (got {v:?})"))));
        }
    }
    Ok(())
}

fn c3(rows: &[Vec<[Complex64; 3]>], k: usize, i: usize, c: usize) -> Complex64 {
    rows.get(k).and_then(|r| r.get(i)).and_then(|v| v.get(c)).copied().unwrap_or(NAN_C)
}

/// M, G(ω), D, A + ω̇·K_ω̇ and A_geometric (12, 12) at `speed` (rad/s) and `accel` (rad/s²).
#[pyfunction]
#[pyo3(signature = (machine, speed=0.0, accel=0.0))]
fn cabinet_matrices<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>, speed: f64, accel: f64) -> PyResult<Bound<'py, PyDict>> {
    finite(py, &[("speed", speed), ("accel", accel)])?;
    let s = system(py, &machine)?;
    let d = PyDict::new(py);
    d.set_item("M", mat12(py, &s.mass))?;
    d.set_item("G", mat12(py, &s.gyroscopic(speed)))?;
    d.set_item("D", mat12(py, &s.damping))?;
    d.set_item("A", mat12(py, &(s.stiffness + s.k_omegadot * accel)))?;
    d.set_item("A_geometric", mat12(py, &s.geometric))?;
    Ok(d)
}

/// F(ω) (12,) complex: the tub's forcing on its rows.
#[pyfunction]
fn cabinet_forcing<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>, speed: f64) -> PyResult<Bound<'py, PyAny>> {
    finite(py, &[("speed", speed)])?;
    let s = system(py, &machine)?;
    Ok(Array1::from_iter(s.forcing(speed).iter().copied()).into_pyarray(py).into_any())
}

/// Q(t) (12,) at drum angle θ, speed ω, acceleration ω̇.
#[pyfunction]
fn cabinet_forcing_at<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>, theta: f64, speed: f64, accel: f64) -> PyResult<Bound<'py, PyAny>> {
    finite(py, &[("theta", theta), ("speed", speed), ("accel", accel)])?;
    let s = system(py, &machine)?;
    Ok(Array1::from_iter(s.forcing_at(theta, speed, accel).iter().copied()).into_pyarray(py).into_any())
}

/// The static pose q (12,), the floor's static reaction on each foot (n_feet, 3) N, the weight N,
/// the element and foot map data for checks: link_maps (n_links, 3, 12), link_tensors (n_links, 3,
/// 3), cabinet_points (n_links, 3), foot_maps (n_feet, 3, 12).
#[pyfunction]
fn cabinet_static<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>) -> PyResult<Bound<'py, PyDict>> {
    let s = system(py, &machine)?;
    let d = PyDict::new(py);
    d.set_item("q", Array1::from_iter(s.static_q.iter().copied()).into_pyarray(py))?;
    let nf = s.feet.len();
    let ff = &s.static_foot_forces;
    d.set_item("foot_forces", Array2::from_shape_fn((nf, 3), |(j, c)| ff.get(j).and_then(|v| v.get(c)).copied().unwrap_or(f64::NAN)).into_pyarray(py))?;
    d.set_item("weight", s.weight)?;
    let nl = s.links.len();
    let l = &s.links;
    d.set_item("link_maps", Array3::from_shape_fn((nl, 3, NQ), |(k, i, j)| l.get(k).and_then(|x| x.map.get((i, j))).copied().unwrap_or(f64::NAN)).into_pyarray(py))?;
    d.set_item("link_tensors", Array3::from_shape_fn((nl, 3, 3), |(k, i, j)| l.get(k).and_then(|x| x.tensor.get((i, j))).copied().unwrap_or(f64::NAN)).into_pyarray(py))?;
    d.set_item("cabinet_points", Array2::from_shape_fn((nl, 3), |(k, i)| l.get(k).and_then(|x| x.cabinet_point.get(i)).copied().unwrap_or(f64::NAN)).into_pyarray(py))?;
    let f = &s.feet;
    d.set_item("foot_maps", Array3::from_shape_fn((nf, 3, NQ), |(k, i, j)| f.get(k).and_then(|x| x.map.get((i, j))).copied().unwrap_or(f64::NAN)).into_pyarray(py))?;
    d.set_item("foot_names", f.iter().map(|x| x.name.clone()).collect::<Vec<_>>())?;
    d.set_item("center", s.center.to_vec())?;
    Ok(d)
}

/// The (3, 12) map of a tub point (absolute displacement).
#[pyfunction]
fn cabinet_point_map<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>, point: [f64; 3]) -> PyResult<Bound<'py, PyAny>> {
    if point.iter().any(|v| !v.is_finite()) {
        return Err(crate::to_py_err(py, tubdrum::Error::argument("point", "must be 3 finite numbers, m")));
    }
    let s = system(py, &machine)?;
    let m = s.tub_point_map(point);
    Ok(Array2::from_shape_fn((3, NQ), |(i, j)| m.get((i, j)).copied().unwrap_or(f64::NAN)).into_pyarray(py).into_any())
}

/// Undamped modes at rest: eigenvalues (12,), frequencies_hz (12,), shapes (12, 12), rigid_body (12,).
#[pyfunction]
fn cabinet_undamped_modes<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>) -> PyResult<Bound<'py, PyDict>> {
    let s = system(py, &machine)?;
    let um = run(py, move || cmodal::undamped_modes(&s))?;
    let d = PyDict::new(py);
    d.set_item("eigenvalues", Array1::from_iter(um.eigenvalues.iter().copied()).into_pyarray(py))?;
    d.set_item("frequencies_hz", Array1::from_iter(um.frequencies_hz.iter().copied()).into_pyarray(py))?;
    d.set_item("shapes", mat12(py, &um.shapes))?;
    d.set_item("rigid_body", Array1::from_iter(um.rigid_body.iter().copied()).into_pyarray(py))?;
    Ok(d)
}

fn put_modes(py: Python<'_>, d: &Bound<'_, PyDict>, modes: &[Mode12]) -> PyResult<()> {
    let n = modes.len();
    d.set_item("eigenvalues", Array1::from_iter(modes.iter().map(|m| m.eigenvalue)).into_pyarray(py))?;
    d.set_item("shapes", Array2::from_shape_fn((NQ, n), |(j, k)| modes.get(k).and_then(|m| m.shape.get(j)).copied().unwrap_or(NAN_C)).into_pyarray(py))?;
    d.set_item("whirl_index", Array1::from_iter(modes.iter().map(|m| m.whirl_index)).into_pyarray(py))?;
    d.set_item("energy", Array2::from_shape_fn((NQ, n), |(j, k)| modes.get(k).and_then(|m| m.energy.get(j)).copied().unwrap_or(f64::NAN)).into_pyarray(py))?;
    Ok(())
}

/// Damped gyroscopic modes at `speed`: the dict of `modes` with 12-long shapes.
#[pyfunction]
fn cabinet_modes<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>, speed: f64) -> PyResult<Bound<'py, PyDict>> {
    let s = system(py, &machine)?;
    let gm = run(py, move || cmodal::modes(&s, speed))?;
    let d = PyDict::new(py);
    d.set_item("speed", gm.speed)?;
    put_modes(py, &d, &gm.modes)?;
    d.set_item("real_eigenvalues", Array1::from_vec(gm.real_eigenvalues.clone()).into_pyarray(py))?;
    d.set_item("zero_eigenvalues", gm.zero_eigenvalues)?;
    Ok(d)
}

/// Campbell diagram: the dict of `campbell` with 12 branches and 12 energy shares.
#[pyfunction]
#[pyo3(signature = (machine, speeds, harmonics=vec![1.0]))]
fn cabinet_campbell<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>, speeds: &Bound<'py, PyAny>, harmonics: Vec<f64>) -> PyResult<Bound<'py, PyDict>> {
    let speeds = speeds_from(py, speeds)?;
    let s = system(py, &machine)?;
    let cb = run(py, move || cmodal::campbell(&s, &speeds, &harmonics))?;
    let k = cb.speeds.len();
    let br = &cb.branches;
    let cellm = |i: usize, b: usize| br.get(i).and_then(|r| r.get(b)).copied().flatten();
    let d = PyDict::new(py);
    d.set_item("eigenvalues", Array2::from_shape_fn((k, NQ), |(i, b)| cellm(i, b).map_or(NAN_C, |m| m.eigenvalue)).into_pyarray(py))?;
    d.set_item("whirl_index", Array2::from_shape_fn((k, NQ), |(i, b)| cellm(i, b).map_or(f64::NAN, |m| m.whirl_index)).into_pyarray(py))?;
    d.set_item(
        "energy",
        Array3::from_shape_fn((k, NQ, NQ), |(i, b, j)| cellm(i, b).and_then(|m| m.energy.get(j).copied()).unwrap_or(f64::NAN)).into_pyarray(py),
    )?;
    let tm = &cb.tracking_mac;
    d.set_item("tracking_mac", Array2::from_shape_fn((k, NQ), |(i, b)| tm.get(i).and_then(|r| r.get(b)).copied().unwrap_or(f64::NAN)).into_pyarray(py))?;
    d.set_item("harmonics", cb.harmonics.clone())?;
    let crit = PyDict::new(py);
    let cs = &cb.critical;
    crit.set_item("speed", Array1::from_iter(cs.iter().map(|c| c.speed)).into_pyarray(py))?;
    crit.set_item("harmonic", Array1::from_iter(cs.iter().map(|c| c.harmonic)).into_pyarray(py))?;
    crit.set_item("branch", Array1::from_iter(cs.iter().map(|c| c.branch as i64)).into_pyarray(py))?;
    let cmodes: Vec<Mode12> = cs.iter().map(|c| c.mode).collect();
    put_modes(py, &crit, &cmodes)?;
    d.set_item("critical", crit)?;
    d.set_item("speeds", Array1::from_vec(cb.speeds).into_pyarray(py))?;
    Ok(d)
}

/// Unbalance response: q (k, 12) complex; with `forces`, foot_forces (k, n_feet, 3) (the floor's
/// reaction on each foot) and support_forces (k, n_springs + n_dampers, 3) (each element's force on
/// the cabinet), complex N.
#[pyfunction]
#[pyo3(signature = (machine, speeds, forces=true))]
fn cabinet_response<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>, speeds: &Bound<'py, PyAny>, forces: bool) -> PyResult<Bound<'py, PyDict>> {
    let speeds = speeds_from(py, speeds)?;
    let s = system(py, &machine)?;
    let w = speeds.clone();
    type Out = (Vec<CVec12>, Vec<Vec<[Complex64; 3]>>, Vec<Vec<[Complex64; 3]>>);
    let (xs, ff, sf): Out = run(py, move || {
        let xs = s.response(&w)?;
        let (mut ff, mut sf) = (Vec::new(), Vec::new());
        if forces {
            for (&om, x) in w.iter().zip(&xs) {
                ff.push(s.foot_forces(om, x));
                sf.push(s.link_forces(om, x));
            }
        }
        Ok((xs, ff, sf))
    })?;
    let k = xs.len();
    let d = PyDict::new(py);
    d.set_item("q", Array2::from_shape_fn((k, NQ), |(i, j)| xs.get(i).and_then(|x| x.get(j)).copied().unwrap_or(NAN_C)).into_pyarray(py))?;
    if forces {
        let nf = ff.first().map_or(0, Vec::len);
        let nl = sf.first().map_or(0, Vec::len);
        d.set_item("foot_forces", Array3::from_shape_fn((k, nf, 3), |(i, j, c)| c3(&ff, i, j, c)).into_pyarray(py))?;
        d.set_item("support_forces", Array3::from_shape_fn((k, nl, 3), |(i, j, c)| c3(&sf, i, j, c)).into_pyarray(py))?;
    }
    Ok(d)
}

/// The forces of a response: foot_forces (k, n_feet, 3) and support_forces (k, n_links, 3) from
/// `q` (k, 12) complex at `speeds` (k,).
#[pyfunction]
fn cabinet_forces<'py>(
    py: Python<'py>,
    machine: PyRef<'py, PyMachine>,
    speeds: &Bound<'py, PyAny>,
    q: numpy::PyReadonlyArray2<'py, Complex64>,
) -> PyResult<Bound<'py, PyDict>> {
    let speeds = speeds_from(py, speeds)?;
    let qa = q.as_array();
    if qa.dim() != (speeds.len(), NQ) {
        return Err(crate::to_py_err(py, tubdrum::Error::argument("q", format!("expected ({}, 12) complex amplitudes", speeds.len()))));
    }
    let xs: Vec<CVec12> = qa.rows().into_iter().map(|r| CVec12::from_iterator(r.iter().copied())).collect();
    let s = system(py, &machine)?;
    type Out = (Vec<Vec<[Complex64; 3]>>, Vec<Vec<[Complex64; 3]>>);
    let (ff, sf): Out = run(py, move || Ok(s.forces(&speeds, &xs)))?;
    let k = ff.len();
    let nf = machine.inner.scenario.feet.len();
    let nl = machine.inner.scenario.springs.len() + machine.inner.scenario.dampers.len();
    let d = PyDict::new(py);
    d.set_item("foot_forces", Array3::from_shape_fn((k, nf, 3), |(i, j, c)| c3(&ff, i, j, c)).into_pyarray(py))?;
    d.set_item("support_forces", Array3::from_shape_fn((k, nl, 3), |(i, j, c)| c3(&sf, i, j, c)).into_pyarray(py))?;
    Ok(d)
}

/// Walking margins over ascending `speeds`: margin (k, n_feet) N, min_normal (k, n_feet) N,
/// yaw_margin (k,) N·m, slip_speeds / lift_off_speeds (n_feet,) rad/s (NaN: never),
/// yaw_slip_speed, walk_speed (None: never), static_normal (n_feet,) N.
#[pyfunction]
fn cabinet_walking<'py>(py: Python<'py>, machine: PyRef<'py, PyMachine>, speeds: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let speeds = speeds_from(py, speeds)?;
    let s = system(py, &machine)?;
    let w = run(py, move || walking::walking(&s, &speeds))?;
    let k = w.speeds.len();
    let n = w.static_normal.len();
    let get = |v: &Vec<Vec<f64>>, i: usize, j: usize| v.get(i).and_then(|r| r.get(j)).copied().unwrap_or(f64::NAN);
    let d = PyDict::new(py);
    d.set_item("margin", Array2::from_shape_fn((k, n), |(i, j)| get(&w.margin, i, j)).into_pyarray(py))?;
    d.set_item("min_normal", Array2::from_shape_fn((k, n), |(i, j)| get(&w.min_normal, i, j)).into_pyarray(py))?;
    d.set_item("yaw_margin", Array1::from_vec(w.yaw_margin.clone()).into_pyarray(py))?;
    let opt = |v: &[Option<f64>]| Array1::from_iter(v.iter().map(|x| x.unwrap_or(f64::NAN)));
    d.set_item("slip_speeds", opt(&w.slip_speeds).into_pyarray(py))?;
    d.set_item("lift_off_speeds", opt(&w.lift_off_speeds).into_pyarray(py))?;
    d.set_item("yaw_slip_speed", w.yaw_slip_speed)?;
    d.set_item("walk_speed", w.walk_speed)?;
    d.set_item("static_normal", Array1::from_vec(w.static_normal.clone()).into_pyarray(py))?;
    d.set_item("min_margin", Array1::from_vec(w.min_margin.clone()).into_pyarray(py))?;
    d.set_item("min_yaw_margin", w.min_yaw_margin)?;
    d.set_item("speeds", Array1::from_vec(w.speeds).into_pyarray(py))?;
    Ok(d)
}

fn twelve(name: &str, v: Option<Vec<f64>>) -> tubdrum::Result<Option<[f64; NQ]>> {
    match v {
        None => Ok(None),
        Some(v) => <[f64; NQ]>::try_from(v.as_slice())
            .map(Some)
            .map_err(|_| tubdrum::Error::argument(name, format!("must hold 12 numbers (the tub's six, then the cabinet's), got {}", v.len()))),
    }
}

/// The machine on its feet in time (`tubdrum::cabinet::feet`): from rest (or q0, qdot0) along the
/// profile (`kind`, `points` as for `transient_simulate`) with a fixed `step` (s), every `every`-th
/// step kept; `contacts=False` keeps the linear feet.
#[pyfunction]
#[pyo3(signature = (machine, kind, points, t_end, step, every=1, q0=None, qdot0=None, contacts=true))]
#[allow(clippy::too_many_arguments)]
fn cabinet_simulate<'py>(
    py: Python<'py>,
    machine: PyRef<'py, PyMachine>,
    kind: &str,
    points: Vec<(f64, f64)>,
    t_end: f64,
    step: f64,
    every: u64,
    q0: Option<Vec<f64>>,
    qdot0: Option<Vec<f64>>,
    contacts: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let sys = system(py, &machine)?;
    let prof = crate::transient::profile(kind, &points).map_err(|e| crate::to_py_err(py, e))?;
    let q0 = twelve("q0", q0).map_err(|e| crate::to_py_err(py, e))?;
    let v0 = twelve("qdot0", qdot0).map_err(|e| crate::to_py_err(py, e))?;
    let r = crate::run_cancellable(py, true, move |cancel| {
        tubdrum::cabinet::feet::simulate(&sys, &prof, t_end, step, every, q0, v0, contacts, cancel)
    })?;
    let k = r.t.len();
    let nf = r.first_slip.len();
    let d = PyDict::new(py);
    d.set_item("t", Array1::from_vec(r.t.clone()).into_pyarray(py))?;
    let rows = |src: &Vec<[f64; NQ]>| Array2::from_shape_fn((k, NQ), |(i, j)| src.get(i).and_then(|x| x.get(j)).copied().unwrap_or(f64::NAN));
    d.set_item("q", rows(&r.q).into_pyarray(py))?;
    d.set_item("qdot", rows(&r.qdot).into_pyarray(py))?;
    d.set_item(
        "foot_forces",
        Array3::from_shape_fn((k, nf, 3), |(i, j, c)| r.foot_forces.get(i).and_then(|x| x.get(j)).and_then(|x| x.get(c)).copied().unwrap_or(f64::NAN))
            .into_pyarray(py),
    )?;
    d.set_item(
        "slide",
        Array3::from_shape_fn((k, nf, 2), |(i, j, c)| r.slide.get(i).and_then(|x| x.get(j)).and_then(|x| x.get(c)).copied().unwrap_or(f64::NAN))
            .into_pyarray(py),
    )?;
    d.set_item("first_slip", r.first_slip.clone())?;
    d.set_item("first_lift", r.first_lift.clone())?;
    d.set_item("steps", r.steps)?;
    d.set_item("step", r.step)?;
    d.set_item("model", if r.contacts { tubdrum::cabinet::feet::MODEL_NAME } else { tubdrum::cabinet::feet::LINEAR_MODEL_NAME })?;
    Ok(d)
}

/// Registers this module's functions on `tubdrum._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(cabinet_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(cabinet_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(cabinet_forcing, m)?)?;
    m.add_function(wrap_pyfunction!(cabinet_forcing_at, m)?)?;
    m.add_function(wrap_pyfunction!(cabinet_static, m)?)?;
    m.add_function(wrap_pyfunction!(cabinet_point_map, m)?)?;
    m.add_function(wrap_pyfunction!(cabinet_undamped_modes, m)?)?;
    m.add_function(wrap_pyfunction!(cabinet_modes, m)?)?;
    m.add_function(wrap_pyfunction!(cabinet_campbell, m)?)?;
    m.add_function(wrap_pyfunction!(cabinet_response, m)?)?;
    m.add_function(wrap_pyfunction!(cabinet_walking, m)?)?;
    m.add_function(wrap_pyfunction!(cabinet_forces, m)?)?;
    Ok(())
}

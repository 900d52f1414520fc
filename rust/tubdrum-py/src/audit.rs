//! Bindings: design audit (suspension geometry, corrected machines, their costs) and the batched
//! layout evaluation behind `tubdrum.optimize`. Every function only converts; the work runs in
//! `tubdrum::audit` with the GIL released.

use crate::convert::mat6;
use crate::machine::PyMachine;
use crate::{run, run_cancellable};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::Arc;
use tubdrum::audit::{self, ElasticGeometry, Metrics, PrincipalFrame};
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::{Mat3, Vec3};

fn mat3<'py>(py: Python<'py>, m: &Mat3<f64>) -> Bound<'py, PyAny> {
    Array2::from_shape_fn((3, 3), |(i, j)| m[(i, j)]).into_pyarray(py).into_any()
}

fn v3(v: &Vec3<f64>) -> Vec<f64> {
    vec![v.x, v.y, v.z]
}

fn frame<'py>(py: Python<'py>, f: &PrincipalFrame) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("values", f.values.to_vec())?;
    d.set_item("axes", mat3(py, &f.axes))?;
    d.set_item("angles_deg", f.angles_deg.to_vec())?;
    Ok(d)
}

fn elastic<'py>(py: Python<'py>, g: &ElasticGeometry) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let nan = f64::NAN;
    let pts = Array2::from_shape_fn((3, 3), |(j, k)| g.axes.get(j).copied().flatten().and_then(|l| l.point.get(k).copied()).unwrap_or(nan));
    let dirs = Array2::from_shape_fn((3, 3), |(j, k)| g.axes.get(j).copied().flatten().and_then(|l| l.direction.get(k).copied()).unwrap_or(nan));
    d.set_item("axis_points", pts.into_pyarray(py))?;
    d.set_item("axis_directions", dirs.into_pyarray(py))?;
    d.set_item("axis_magnitudes", g.axes.iter().map(|a| a.map_or(nan, |l| l.magnitude)).collect::<Vec<_>>())?;
    d.set_item("axis_pitches", g.axes.iter().map(|a| a.map_or(nan, |l| l.pitch)).collect::<Vec<_>>())?;
    d.set_item("pairwise_distances", g.pairwise_distances.to_vec())?;
    d.set_item("center", g.center.map(|c| v3(&c)))?;
    d.set_item("center_distances", g.center_distances.to_vec())?;
    d.set_item("is_main_center", g.is_main_center)?;
    d.set_item("principal", frame(py, &g.principal)?)?;
    Ok(d)
}

fn geometry_dict<'py>(py: Python<'py>, m: &tubdrum::Machine, g: &audit::Geometry) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("system_center_of_mass", v3(&g.system_center_of_mass))?;
    d.set_item("drum_center", v3(&g.drum_center))?;
    d.set_item("tub_principal", frame(py, &g.tub_principal)?)?;
    d.set_item("system_principal", frame(py, &g.system_principal)?)?;
    d.set_item("stiffness", elastic(py, &g.stiffness)?)?;
    d.set_item("damping", g.damping.as_ref().map(|x| elastic(py, x)).transpose()?)?;
    d.set_item("axis_offset", g.axis_offset)?;
    d.set_item("spin_axis_angle_deg", g.spin_axis_angle_deg)?;
    d.set_item("drum_offset", g.drum_offset)?;
    d.set_item("tub_inertia", mat3(py, &m.model.tub_inertia))?;
    let elems = PyList::empty(py);
    let names = m.support_names();
    for (i, (kind, e)) in m.model.supports().enumerate() {
        let ed = PyDict::new(py);
        ed.set_item("name", names.get(i).cloned().unwrap_or_default())?;
        ed.set_item("kind", if matches!(kind, tubdrum_core::element::ElementKind::Spring) { "spring" } else { "damper" })?;
        ed.set_item("attach", v3(&e.attach))?;
        ed.set_item("tensor", mat3(py, &e.tensor))?;
        elems.append(ed)?;
    }
    d.set_item("elements", elems)?;
    Ok(d)
}

fn metrics_dict<'py>(py: Python<'py>, m: &Metrics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("peak_amplitude", m.peak_amplitude.clone())?;
    d.set_item("peak_amplitude_speed", m.peak_amplitude_speed.clone())?;
    d.set_item("top_speed_amplitude", m.top_speed_amplitude.clone())?;
    d.set_item("peak_force", m.peak_force)?;
    d.set_item("peak_force_speed", m.peak_force_speed)?;
    d.set_item("top_speed_force", m.top_speed_force)?;
    Ok(d)
}

fn points_from(points: &PyReadonlyArray2<'_, f64>) -> Result<Vec<Vec3<f64>>, tubdrum::Error> {
    let a = points.as_array();
    if a.ncols() != 3 {
        return Err(tubdrum::Error::argument("points", format!("expected shape (n, 3), got (n, {})", a.ncols())));
    }
    Ok(a.rows().into_iter().map(|r| Vec3::from_iterator(r.iter().copied())).collect())
}

/// Geometry, corrected machines (one per rule) and their metrics in one call:
/// dict(geometry, base, corrections=[dict(rule, how, machine, M, A, D, metrics)]).
#[pyfunction]
#[pyo3(signature = (machine, points, speeds, meet_tol=1e-6, refine=true, limits=Vec::new()))]
fn audit_run<'py>(
    py: Python<'py>,
    machine: &Bound<'py, PyMachine>,
    points: PyReadonlyArray2<'py, f64>,
    speeds: PyReadonlyArray1<'py, f64>,
    meet_tol: f64,
    refine: bool,
    limits: Vec<(String, f64)>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = machine.get().inner.clone();
    let pts = points_from(&points).map_err(|e| crate::to_py_err(py, e))?;
    let sp = speeds.as_array().to_vec();
    let lim = audit::rules::Limits::with(&limits).map_err(|e| crate::to_py_err(py, e))?;
    let mm = m.clone();
    let (geo, corr, base, cm) = run(py, move || audit::audit_with_metrics(&mm, &pts, &sp, meet_tol, refine))?;
    let d = PyDict::new(py);
    d.set_item("geometry", geometry_dict(py, &m, &geo)?)?;
    let rules = PyList::empty(py);
    for r in audit::rules::rules(&m, &geo, &lim) {
        let rd = PyDict::new(py);
        rd.set_item("id", r.id)?;
        rd.set_item("name", r.name)?;
        rd.set_item("unit", r.unit)?;
        rd.set_item("limit_name", r.limit_name)?;
        rd.set_item("value", r.value)?;
        rd.set_item("limit", r.limit)?;
        rd.set_item("applies", r.applies)?;
        rd.set_item("passed", r.passed)?;
        let terms: Vec<(String, f64, &str, String)> = r.terms.into_iter().map(|t| (t.symbol, t.value, t.unit, t.couples)).collect();
        rd.set_item("terms", terms)?;
        rules.append(rd)?;
    }
    d.set_item("rules", rules)?;
    let cf: Vec<(String, f64, &str, String)> =
        audit::rules::centrifugal_moments(&m).into_iter().map(|t| (t.symbol, t.value, t.unit, t.couples)).collect();
    d.set_item("centrifugal", cf)?;
    d.set_item("base", metrics_dict(py, &base)?)?;
    let list = PyList::empty(py);
    for (c, me) in corr.into_iter().zip(cm.iter()) {
        let cd = PyDict::new(py);
        cd.set_item("rule", c.rule)?;
        cd.set_item("how", c.how.clone())?;
        cd.set_item("M", mat6(py, &c.system.mass))?;
        cd.set_item("A", mat6(py, &c.system.stiffness))?;
        cd.set_item("D", mat6(py, &c.system.damping))?;
        cd.set_item("metrics", metrics_dict(py, me)?)?;
        match c.machine {
            Some(x) => cd.set_item("machine", Py::new(py, PyMachine { inner: Arc::new(x) })?)?,
            None => cd.set_item("machine", py.None())?,
        }
        list.append(cd)?;
    }
    d.set_item("corrections", list)?;
    Ok(d)
}

/// Geometry only: dict as in `audit_run(...)["geometry"]`.
#[pyfunction]
#[pyo3(signature = (machine, meet_tol=1e-6))]
fn audit_geometry<'py>(py: Python<'py>, machine: &Bound<'py, PyMachine>, meet_tol: f64) -> PyResult<Bound<'py, PyDict>> {
    let m = machine.get().inner.clone();
    let mm = m.clone();
    let g = run(py, move || audit::geometry(&mm, meet_tol))?;
    geometry_dict(py, &m, &g)
}

/// Population evaluation: candidate s sets paths[p] = values[s, p]. Returns arrays
/// peak_amplitude (S, n_points), top_speed_amplitude (S, n_points), peak_amplitude_speed (S,),
/// peak_force (S,), top_speed_force (S,), max_natural_hz (S,), ok (S,) and errors (list of str|None).
#[pyfunction]
#[pyo3(signature = (machine, paths, values, points, speeds, refine=false, with_modes=false))]
#[allow(clippy::too_many_arguments)]
fn evaluate_layouts<'py>(
    py: Python<'py>,
    machine: &Bound<'py, PyMachine>,
    paths: Vec<String>,
    values: PyReadonlyArray2<'py, f64>,
    points: PyReadonlyArray2<'py, f64>,
    speeds: PyReadonlyArray1<'py, f64>,
    refine: bool,
    with_modes: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let m = machine.get().inner.clone();
    let pts = points_from(&points).map_err(|e| crate::to_py_err(py, e))?;
    let vals: Vec<Vec<f64>> = values.as_array().rows().into_iter().map(|r| r.to_vec()).collect();
    let sp = speeds.as_array().to_vec();
    let np = pts.len();
    let long = vals.len() * sp.len() >= 10_000;
    let res = run_cancellable(py, long, move |cancel| {
        audit::evaluate_layouts_with(&m, &paths, &vals, &pts, &sp, refine, with_modes, cancel)
    })?;
    let s = res.len();
    let nan = f64::NAN;
    let get = |i: usize| res.get(i).and_then(|r| r.as_ref().ok());
    let d = PyDict::new(py);
    d.set_item(
        "peak_amplitude",
        Array2::from_shape_fn((s, np), |(i, k)| get(i).and_then(|x| x.metrics.peak_amplitude.get(k).copied()).unwrap_or(nan)).into_pyarray(py),
    )?;
    d.set_item(
        "top_speed_amplitude",
        Array2::from_shape_fn((s, np), |(i, k)| get(i).and_then(|x| x.metrics.top_speed_amplitude.get(k).copied()).unwrap_or(nan)).into_pyarray(py),
    )?;
    let col = |f: &dyn Fn(&audit::LayoutMetrics) -> f64| Array1::from_iter((0..s).map(|i| get(i).map_or(nan, f)));
    d.set_item("peak_amplitude_speed", col(&|x| x.metrics.peak_amplitude_speed.first().copied().unwrap_or(nan)).into_pyarray(py))?;
    d.set_item("peak_force", col(&|x| x.metrics.peak_force).into_pyarray(py))?;
    d.set_item("peak_force_speed", col(&|x| x.metrics.peak_force_speed).into_pyarray(py))?;
    d.set_item("top_speed_force", col(&|x| x.metrics.top_speed_force).into_pyarray(py))?;
    d.set_item("max_natural_hz", col(&|x| x.max_natural_hz).into_pyarray(py))?;
    d.set_item("ok", Array1::from_iter(res.iter().map(|r| r.is_ok())).into_pyarray(py))?;
    let errs: Vec<Option<String>> = res.iter().map(|r| r.as_ref().err().map(|e| e.to_string())).collect();
    d.set_item("errors", errs)?;
    Ok(d)
}

/// Amplitude of `point` (m) and resultant cabinet force (N) at each speed: (amplitude (k,), force (k,)).
#[pyfunction]
fn response_curves<'py>(
    py: Python<'py>,
    machine: &Bound<'py, PyMachine>,
    point: [f64; 3],
    speeds: PyReadonlyArray1<'py, f64>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let m = machine.get().inner.clone();
    let sp = speeds.as_array().to_vec();
    let p = Vec3::new(point[0], point[1], point[2]);
    let (a, f) = run(py, move || audit::response_curves(&HarmonicSystem::new(&m.model), &p, &sp))?;
    Ok((Array1::from(a).into_pyarray(py).into_any(), Array1::from(f).into_pyarray(py).into_any()))
}

/// (amount, mass, radius, axial, phase_deg) of one unbalance, as `unbalance_response` takes them.
type UnbalanceTuple = (Option<f64>, Option<f64>, Option<f64>, Option<f64>, f64);

/// Refined peaks over `speeds` (rad/s, >= 0, strictly increasing) for the machine or, when given,
/// for `unbalances` (amount, mass, radius, axial, phase_deg) instead of its own. `measures`: list of
/// (kind, index, point): "direction" (index 0/1/2 = x/y/z of tub point `point`, m), "orbit" (the
/// orbit semi-major axis at `point`), "support" (|F| of support `index`, springs first),
/// "cabinet_force" (orbit semi-major axis of the resultant force), "coordinate" (|X_index| of q),
/// "support_component" (|F| of support index // 3 along x/y/z = index % 3), "total_force" and
/// "total_moment" (component `index`). Returns (speeds (n,), values (n,)).
#[pyfunction]
#[pyo3(signature = (machine, speeds, measures, unbalances=None))]
fn refined_peaks<'py>(
    py: Python<'py>,
    machine: &Bound<'py, PyMachine>,
    speeds: PyReadonlyArray1<'py, f64>,
    measures: Vec<(String, usize, [f64; 3])>,
    unbalances: Option<Vec<UnbalanceTuple>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let m = machine.get().inner.clone();
    let sp = speeds.as_array().to_vec();
    let mut ms = Vec::with_capacity(measures.len());
    for (kind, index, p) in &measures {
        let r = Vec3::new(p[0], p[1], p[2]);
        ms.push(match kind.as_str() {
            "direction" => audit::PeakMeasure::Direction(r, *index),
            "orbit" => audit::PeakMeasure::Orbit(r),
            "support" => audit::PeakMeasure::Support(*index),
            "cabinet_force" => audit::PeakMeasure::CabinetForce,
            "coordinate" => audit::PeakMeasure::Coordinate(*index),
            "support_component" => audit::PeakMeasure::SupportComponent(*index / 3, *index % 3),
            "total_force" => audit::PeakMeasure::TotalForce(*index),
            "total_moment" => audit::PeakMeasure::TotalMoment(*index),
            other => {
                return Err(crate::to_py_err(
                    py,
                    tubdrum::Error::argument(
                        "measures",
                        format!(
                            "unknown kind {other:?}; allowed: direction, orbit, support, cabinet_force, coordinate, support_component, total_force, total_moment"
                        ),
                    ),
                ))
            }
        });
    }
    let specs: Option<Vec<tubdrum_core::model::UnbalanceSpec>> = unbalances.map(|u| {
        u.into_iter()
            .map(|(amount, mass, radius, axial, phase_deg)| tubdrum_core::model::UnbalanceSpec { amount, mass, radius, axial, phase_deg })
            .collect()
    });
    let out = run(py, move || {
        let model = match specs {
            Some(u) => tubdrum::harmonic::model_with_unbalances(&m, &u)?,
            None => m.model,
        };
        audit::refined_peaks(&model, &ms, &sp)
    })?;
    let w: Vec<f64> = out.iter().map(|p| p.0).collect();
    let v: Vec<f64> = out.iter().map(|p| p.1).collect();
    Ok((Array1::from(w).into_pyarray(py).into_any(), Array1::from(v).into_pyarray(py).into_any()))
}

/// Registers this module's functions on `tubdrum._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(audit_run, m)?)?;
    m.add_function(wrap_pyfunction!(audit_geometry, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_layouts, m)?)?;
    m.add_function(wrap_pyfunction!(response_curves, m)?)?;
    m.add_function(wrap_pyfunction!(refined_peaks, m)?)?;
    Ok(())
}

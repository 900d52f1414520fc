//! Bindings: the harmonic-balance steady state of machines with friction dampers (one call per
//! path, GIL released) and the machine copy whose linear analyses take the friction dampers stuck
//! or slipping.

use crate::machine::PyMachine;
use crate::run_cancellable;
use num_complex::Complex64;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::IntoPyArray;
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Arc;

fn shape_err(what: &str) -> tubdrum::Error {
    tubdrum::Error::Numerical(format!("internal error: could not shape the {what} array"))
}

/// The machine with its friction dampers taken `state` ("stuck" or "slipping") by every linear
/// analysis (matrices, modes, Campbell, audit, linear response).
#[pyfunction]
fn with_friction_state(py: Python<'_>, machine: &PyMachine, state: String) -> PyResult<PyMachine> {
    let m = machine.inner.clone();
    let out = crate::run(py, move || tubdrum::harmonic_balance::with_friction_state(&m, &state))?;
    Ok(PyMachine { inner: Arc::new(out) })
}

/// The arrays every harmonic-balance path returns (one per path point), built with the GIL
/// released and turned into the result dict with it.
struct PathArrays {
    speeds: Array1<f64>,
    q: Array2<Complex64>,
    stable: Vec<bool>,
    growth: Array1<f64>,
    fold: Vec<bool>,
    elongations: Array2<f64>,
    friction_dampers: Vec<usize>,
    supports: (Array3<Complex64>, Array2<Complex64>, Array2<Complex64>),
    /// Continuation steps, rejected steps, Newton iterations.
    cost: (usize, usize, usize),
}

impl PathArrays {
    /// From the path's speeds, X per point, the first-harmonic path points they stand at, each
    /// friction damper's elongation amplitude (point-major), the support forces and the cost.
    fn new(
        speeds: Vec<f64>,
        q: &[tubdrum_core::CVec6<f64>],
        points: &[&tubdrum::harmonic_balance::PathPoint],
        elongations: Vec<f64>,
        friction: &[tubdrum::harmonic_balance::FrictionElement],
        s: tubdrum::harmonic::SupportAmplitudes,
        cost: (usize, usize, usize),
    ) -> tubdrum::Result<Self> {
        let k = q.len();
        let flat: Vec<Complex64> = q.iter().flat_map(|z| z.iter().copied()).collect();
        Ok(PathArrays {
            speeds: Array1::from(speeds),
            q: Array2::from_shape_vec((k, 6), flat).map_err(|_| shape_err("q"))?,
            stable: points.iter().map(|p| p.stable).collect(),
            growth: Array1::from(points.iter().map(|p| p.growth).collect::<Vec<_>>()),
            fold: points.iter().map(|p| p.fold).collect(),
            elongations: Array2::from_shape_vec((k, friction.len()), elongations).map_err(|_| shape_err("elongations"))?,
            friction_dampers: friction.iter().map(|f| f.damper).collect(),
            supports: (
                Array3::from_shape_vec((k, s.n, 3), s.forces).map_err(|_| shape_err("support_forces"))?,
                Array2::from_shape_vec((k, 3), s.total_force).map_err(|_| shape_err("total_force"))?,
                Array2::from_shape_vec((k, 3), s.total_moment).map_err(|_| shape_err("total_moment"))?,
            ),
            cost,
        })
    }

    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        let (forces, tf, tm) = self.supports;
        let (steps, rejected, newton) = self.cost;
        d.set_item("path_speeds", self.speeds.into_pyarray(py))?;
        d.set_item("q", self.q.into_pyarray(py))?;
        d.set_item("stable", Array1::from(self.stable).into_pyarray(py))?;
        d.set_item("growth", self.growth.into_pyarray(py))?;
        d.set_item("fold", Array1::from(self.fold).into_pyarray(py))?;
        d.set_item("elongations", self.elongations.into_pyarray(py))?;
        d.set_item("friction_dampers", self.friction_dampers)?;
        d.set_item("support_forces", forces.into_pyarray(py))?;
        d.set_item("total_force", tf.into_pyarray(py))?;
        d.set_item("total_moment", tm.into_pyarray(py))?;
        d.set_item("steps", steps)?;
        d.set_item("rejected", rejected)?;
        d.set_item("newton_iterations", newton)?;
        d.set_item("model", tubdrum::harmonic_balance::MODEL_NAME)?;
        Ok(d)
    }
}

/// Harmonic balance continued over `speeds` (rad/s, increasing; `stops`: the end stops' contact
/// forces in the balance): dict with path_speeds (k,),
/// q (k, 6) complex, stable (k,) bool, growth (k,) 1/s, fold (k,) bool, elongations (k, n_f) m,
/// friction_dampers (n_f,) damper indices, support_forces (k, n, 3), total_force (k, 3),
/// total_moment (k, 3) complex, steps, rejected, newton_iterations.
#[pyfunction]
#[pyo3(signature = (machine, speeds, stops=false))]
fn harmonic_balance<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    speeds: PyReadonlyArray1<'py, f64>,
    stops: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let w: Vec<f64> = speeds.as_array().to_vec();
    let m = machine.inner.clone();
    let long = w.len() >= 1 << 12;
    let out = run_cancellable(py, long, move |cancel| {
        let r = tubdrum::harmonic_balance::machine_response(&m, &w, stops, cancel)?;
        let points: Vec<&tubdrum::harmonic_balance::PathPoint> = r.path.points.iter().collect();
        PathArrays::new(
            r.path_speeds(),
            &r.q(),
            &points,
            r.elongations(),
            &r.friction,
            r.supports(),
            (r.path.steps, r.path.rejected, r.path.newton_iterations),
        )
    })?;
    out.into_dict(py)
}

/// Multi-harmonic balance of the large-motion model along the first-harmonic path over `speeds`
/// (rad/s, increasing): `harmonics` harmonics, `samples` per period (None: 32·H, at least 64),
/// `stops` the end stops' contact in the balance. Dict with the keys of `harmonic_balance` (q the
/// first harmonic of q − q_s, support forces from the exact element forces; stable, growth, fold,
/// steps from the first-harmonic path) plus harmonics (k, H + 1, 6) complex (h = 0 the mean offset
/// from q_s), residuals (k,) relative, iterations (k,), jacobians (total), samples, skipped_speeds
/// (rad/s: path points where no guess converged, left out of every array).
#[pyfunction]
#[pyo3(signature = (machine, speeds, harmonics, stops=false, samples=None))]
fn multi_harmonic_balance<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    speeds: PyReadonlyArray1<'py, f64>,
    harmonics: usize,
    stops: bool,
    samples: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let w: Vec<f64> = speeds.as_array().to_vec();
    let m = machine.inner.clone();
    type Extra = (Array3<Complex64>, Array1<f64>, Array1<u64>, usize, usize, Array1<f64>);
    let (path, extra): (PathArrays, Extra) = run_cancellable(py, true, move |cancel| {
        let r = tubdrum::harmonic_balance::machine_response_multi(&m, &w, stops, harmonics, samples, cancel)?;
        let k = r.solutions.len();
        let h = r.balance.harmonics();
        let hs: Vec<Complex64> = r.harmonics().iter().flat_map(|z| z.iter().copied()).collect();
        let hs = Array3::from_shape_vec((k, h + 1, 6), hs).map_err(|_| shape_err("harmonics"))?;
        let all = &r.first.path.points;
        let points: Vec<&tubdrum::harmonic_balance::PathPoint> = all.iter().zip(&r.solved).filter(|(_, s)| **s).map(|(p, _)| p).collect();
        let skipped: Vec<f64> = all.iter().zip(&r.solved).filter(|(_, s)| !**s).map(|(p, _)| p.speed).collect();
        let sols = &r.solutions;
        let newton = sols.iter().map(|s| s.iterations).sum::<usize>();
        let path = PathArrays::new(
            r.path_speeds(),
            &r.q(),
            &points,
            r.elongations(),
            &r.first.friction,
            r.supports(),
            (r.first.path.steps, r.first.path.rejected, newton),
        )?;
        Ok((
            path,
            (
                hs,
                Array1::from(sols.iter().map(|s| s.residual).collect::<Vec<_>>()),
                Array1::from(sols.iter().map(|s| s.iterations as u64).collect::<Vec<_>>()),
                sols.iter().map(|s| s.jacobians).sum::<usize>(),
                r.balance.samples(),
                Array1::from(skipped),
            ),
        ))
    })?;
    let (hs, res, its, jacs, n, skipped) = extra;
    let d = path.into_dict(py)?;
    d.set_item("harmonics", hs.into_pyarray(py))?;
    d.set_item("residuals", res.into_pyarray(py))?;
    d.set_item("iterations", its.into_pyarray(py))?;
    d.set_item("jacobians", jacs)?;
    d.set_item("samples", n)?;
    d.set_item("skipped_speeds", skipped.into_pyarray(py))?;
    Ok(d)
}

/// Harmonics h = 0..H (k, H + 1, 3) complex, m, of tub point `point` [x, y, z] (m) from a
/// multi-harmonic balance's `harmonics` (k, H + 1, 6) of q − q_s, by the exact point kinematics
/// over `samples` per period.
#[pyfunction]
fn multi_harmonic_point<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    harmonics: numpy::PyReadonlyArray3<'py, Complex64>,
    point: [f64; 3],
    samples: usize,
) -> PyResult<Bound<'py, numpy::PyArray3<Complex64>>> {
    let a = harmonics.as_array();
    let (k, h1, six) = a.dim();
    if six != 6 || h1 < 2 {
        return Err(crate::to_py_err(py, tubdrum::Error::argument(
            "harmonics",
            format!("must have shape (k, H + 1, 6) with H >= 1 (got ({k}, {h1}, {six}))"),
        )));
    }
    let h = h1 - 1;
    let mut xs = Vec::with_capacity(k);
    for i in 0..k {
        let mut x = vec![0.0; 6 * (2 * h + 1)];
        let at = |j: usize, c: usize| a.get([i, j, c]).copied().unwrap_or_default();
        for c in 0..6 {
            if let Some(v) = x.get_mut(c) {
                *v = at(0, c).re;
            }
            for j in 1..=h {
                if let Some(v) = x.get_mut(6 * (2 * j - 1) + c) {
                    *v = at(j, c).re;
                }
                if let Some(v) = x.get_mut(6 * (2 * j) + c) {
                    *v = -at(j, c).im;
                }
            }
        }
        xs.push(x);
    }
    let m = machine.inner.clone();
    let out = crate::run(py, move || {
        let b = tubdrum::harmonic_balance::multi::MultiHarmonic::new(&m.model, h, samples, false)?;
        let v = nalgebra::Vector3::new(point[0], point[1], point[2]);
        let flat: Vec<Complex64> = xs.iter().flat_map(|x| b.point_harmonics(x, &v)).flat_map(|z| z.iter().copied().collect::<Vec<_>>()).collect();
        Array3::from_shape_vec((k, h + 1, 3), flat).map_err(|_| shape_err("point harmonics"))
    })?;
    Ok(out.into_pyarray(py))
}

/// Harmonic-balance paths of many machines (variants) over the same `speeds`, in parallel, one
/// call with the GIL released: dict with peak (n, dim) 0-peak maximum over each path, peak_speed
/// (n, dim) rad/s, end (n, dim) at the last speed, end_force (n,) N (0-peak total support force
/// at the last speed), folds (n,), unstable (n,). `point` [x, y, z] (m) or None for q.
#[pyfunction]
#[pyo3(signature = (machines, speeds, point=None, progress=None))]
fn harmonic_balance_batch<'py>(
    py: Python<'py>,
    machines: Vec<PyRef<'py, PyMachine>>,
    speeds: PyReadonlyArray1<'py, f64>,
    point: Option<[f64; 3]>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let w: Vec<f64> = speeds.as_array().to_vec();
    let ms: Vec<tubdrum::Machine> = machines.iter().map(|m| (*m.inner).clone()).collect();
    let out = match point {
        Some(p) => tubdrum::harmonic_balance::BatchOutput::Point(p),
        None => tubdrum::harmonic_balance::BatchOutput::Q,
    };
    let n = ms.len();
    let dim = if point.is_some() { 3 } else { 6 };
    let long = n.saturating_mul(w.len()) >= 20_000;
    let res = crate::run_with_progress(py, long, progress.as_ref(), move |cancel| {
        tubdrum::harmonic_balance::batch(&ms, &w, out, cancel)
    })?;
    let flat = |f: &dyn Fn(&tubdrum::harmonic_balance::BatchSummary) -> Vec<f64>| -> PyResult<Array2<f64>> {
        let v: Vec<f64> = res.iter().flat_map(f).collect();
        Array2::from_shape_vec((n, dim), v).map_err(|_| crate::to_py_err(py, shape_err("batch")))
    };
    let d = PyDict::new(py);
    d.set_item("peak", flat(&|s| s.peak.clone())?.into_pyarray(py))?;
    d.set_item("peak_speed", flat(&|s| s.peak_speed.clone())?.into_pyarray(py))?;
    d.set_item("end", flat(&|s| s.end.clone())?.into_pyarray(py))?;
    d.set_item("end_force", Array1::from(res.iter().map(|s| s.end_force).collect::<Vec<_>>()).into_pyarray(py))?;
    d.set_item("folds", res.iter().map(|s| s.folds).collect::<Vec<_>>())?;
    d.set_item("unstable", res.iter().map(|s| s.unstable).collect::<Vec<_>>())?;
    Ok(d)
}

type ArrayPair<'py> = (Bound<'py, numpy::PyArray1<f64>>, Bound<'py, numpy::PyArray1<f64>>);

/// The describing function of a Jenkins element (slider `force` F_f N in series with a mount of
/// `mount_stiffness` k_m N/m, None: rigid) at elongation `amplitudes` X (m, ≥ 0): (k_eq, k_q) N/m,
/// the first harmonic f̂ = (k_eq + i·k_q)·X̂.
#[pyfunction]
#[pyo3(signature = (force, mount_stiffness, amplitudes))]
fn describing_function<'py>(
    py: Python<'py>,
    force: f64,
    mount_stiffness: Option<f64>,
    amplitudes: PyReadonlyArray1<'py, f64>,
) -> PyResult<ArrayPair<'py>> {
    let err = |m: &str| crate::to_py_err(py, tubdrum::Error::argument(m, "must be finite and >= 0 (> 0 for the mount)"));
    if !(force.is_finite() && force >= 0.0) {
        return Err(err("force"));
    }
    if let Some(k) = mount_stiffness {
        if !(k.is_finite() && k > 0.0) {
            return Err(err("mount_stiffness"));
        }
    }
    let j = tubdrum_core::describing::Jenkins { force, mount_stiffness };
    let x = amplitudes.as_array();
    if x.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
        return Err(err("amplitudes"));
    }
    let d: Vec<_> = x.iter().map(|&a| j.at(a)).collect();
    let ke = Array1::from(d.iter().map(|v| v.stiffness).collect::<Vec<_>>());
    let kq = Array1::from(d.iter().map(|v| v.quadrature).collect::<Vec<_>>());
    Ok((ke.into_pyarray(py), kq.into_pyarray(py)))
}

/// Registers this module's functions on `tubdrum._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(with_friction_state, m)?)?;
    m.add_function(wrap_pyfunction!(harmonic_balance, m)?)?;
    m.add_function(wrap_pyfunction!(harmonic_balance_batch, m)?)?;
    m.add_function(wrap_pyfunction!(multi_harmonic_balance, m)?)?;
    m.add_function(wrap_pyfunction!(multi_harmonic_point, m)?)?;
    m.add_function(wrap_pyfunction!(describing_function, m)?)?;
    Ok(())
}

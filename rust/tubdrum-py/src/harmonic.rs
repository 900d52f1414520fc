//! Bindings: steady-state unbalance response (one call per sweep of speeds) and batched variant
//! sweeps (grid, explicit rows, Monte Carlo samples). Every call converts, then runs in Rust with
//! the GIL released.

use crate::convert::to_value;
use crate::machine::PyMachine;
use crate::{run_cancellable, run_with_progress};
use num_complex::Complex64;
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tubdrum::sweep::{Output, Reduce, Variants};
use tubdrum_core::model::UnbalanceSpec;

type UnbalanceTuple = (Option<f64>, Option<f64>, Option<f64>, Option<f64>, f64);

fn shape_err(what: &str) -> tubdrum::Error {
    tubdrum::Error::Numerical(format!("internal error: could not shape the {what} array"))
}

/// Steady-state response at `speeds` (rad/s): dict with q (k, 6) complex 0-peak amplitudes (m, rad)
/// and, with `supports` (default), support_forces (k, n, 3), total_force (k, 3), total_moment (k, 3)
/// (N, N·m). `unbalances`: optional list of (amount, mass, radius, axial, phase_deg) replacing the
/// machine's.
#[pyfunction]
#[pyo3(signature = (machine, speeds, unbalances=None, supports=true))]
fn unbalance_response<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    speeds: PyReadonlyArray1<'py, f64>,
    unbalances: Option<Vec<UnbalanceTuple>>,
    supports: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let m = machine.inner.clone();
    let specs: Option<Vec<UnbalanceSpec>> = unbalances.map(|u| {
        u.into_iter()
            .map(|(amount, mass, radius, axial, phase_deg)| UnbalanceSpec { amount, mass, radius, axial, phase_deg })
            .collect()
    });
    let long = speeds.len() >= 1 << 16;
    if !supports {
        // q only: solved straight into the array returned (no intermediate copy), GIL released;
        // the array is not zeroed first (every entry is written), which saved a pass over it
        let k = speeds.len();
        let q = empty_q(py, k)?;
        {
            let mut qw = q.readwrite();
            let out = qw.as_slice_mut().map_err(|_| crate::to_py_err(py, shape_err("q")))?;
            let w = speeds.as_slice().map_err(|_| crate::to_py_err(py, shape_err("speeds")))?;
            run_cancellable(py, long, move |cancel| tubdrum::harmonic::unbalance_response_into(&m, w, specs.as_deref(), out, cancel))?;
        }
        let d = PyDict::new(py);
        d.set_item("q", q)?;
        return Ok(d);
    }
    let w: Vec<f64> = speeds.as_array().to_vec();
    let (q, s) = run_cancellable(py, long, move |cancel| {
        let r = tubdrum::harmonic::unbalance_response_with(&m, &w, specs.as_deref(), cancel)?;
        let s = if supports { Some(support_arrays(&r)?) } else { None };
        Ok((q_array(&r.q)?, s))
    })?;
    let d = PyDict::new(py);
    d.set_item("q", q.into_pyarray(py))?;
    if let Some(s) = s {
        put_supports(py, &d, s)?;
    }
    Ok(d)
}

/// A (k, 6) complex128 NumPy array as `numpy.empty` gives it: for an output the call writes in
/// full, so its memory is written once instead of zeroed and then written.
fn empty_q(py: Python<'_>, k: usize) -> PyResult<Bound<'_, PyArray2<Complex64>>> {
    let a = py.import("numpy")?.getattr("empty")?.call1(((k, 6), "complex128"))?;
    Ok(a.cast_into::<PyArray2<Complex64>>()?)
}

type SupportArrays = (Array3<Complex64>, Array2<Complex64>, Array2<Complex64>, usize);

fn q_array(q: &[tubdrum_core::CVec6<f64>]) -> tubdrum::Result<Array2<Complex64>> {
    let mut flat = Vec::with_capacity(q.len() * 6);
    for x in q {
        flat.extend_from_slice(x.as_slice());
    }
    Array2::from_shape_vec((q.len(), 6), flat).map_err(|_| shape_err("q"))
}

fn support_arrays(r: &tubdrum::harmonic::UnbalanceResponse) -> tubdrum::Result<SupportArrays> {
    let k = r.q.len();
    let s = r.supports();
    let n = s.n;
    let forces = Array3::from_shape_vec((k, n, 3), s.forces).map_err(|_| shape_err("support_forces"))?;
    let tf = Array2::from_shape_vec((k, 3), s.total_force).map_err(|_| shape_err("total_force"))?;
    let tm = Array2::from_shape_vec((k, 3), s.total_moment).map_err(|_| shape_err("total_moment"))?;
    Ok((forces, tf, tm, n))
}

fn put_supports(py: Python<'_>, d: &Bound<'_, PyDict>, (forces, tf, tm, n): SupportArrays) -> PyResult<()> {
    d.set_item("support_forces", forces.into_pyarray(py))?;
    d.set_item("total_force", tf.into_pyarray(py))?;
    d.set_item("total_moment", tm.into_pyarray(py))?;
    d.set_item("n_supports", n)?;
    Ok(())
}

/// Support forces of a steady-state response q (k, 6) at `speeds` (rad/s): dict with
/// support_forces (k, n, 3), total_force (k, 3), total_moment (k, 3) (N, N·m). They depend on the
/// elements only, so a response for replaced unbalances uses the same machine.
#[pyfunction]
fn support_amplitudes<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    speeds: PyReadonlyArray1<'py, f64>,
    q: PyReadonlyArray2<'py, Complex64>,
) -> PyResult<Bound<'py, PyDict>> {
    let w: Vec<f64> = speeds.as_array().to_vec();
    let qa = q.as_array();
    let err = |e| crate::to_py_err(py, e);
    if qa.ncols() != 6 || qa.nrows() != w.len() {
        return Err(err(tubdrum::Error::argument("q", format!("expected shape ({}, 6), got {:?}", w.len(), qa.shape()))));
    }
    let qv: Vec<tubdrum_core::CVec6<f64>> = qa.rows().into_iter().map(|r| tubdrum_core::CVec6::from_iterator(r.iter().copied())).collect();
    let model = machine.inner.model;
    let long = w.len() >= 1 << 16;
    let s = run_cancellable(py, long, move |_| support_arrays(&tubdrum::harmonic::UnbalanceResponse { speeds: w, q: qv, model }))?;
    let d = PyDict::new(py);
    put_supports(py, &d, s)?;
    Ok(d)
}

/// Evaluates many variants × speeds in Rust and reduces on the fly.
///
/// `paths`: change paths; exactly one of `grid` (one list of values per path), `rows` (one list
/// of values per variant) or `samples` (float (n, len(paths))). `output`: "q" or a probe name, or
/// `point` [x, y, z] (m). `reduce`: "max", "at" (amplitude at speed `at`, rad/s) or "full".
/// Returns dict(values (n, dim), at_speed (n, dim)) or dict(full (n, k, dim) complex).
#[pyfunction]
#[pyo3(signature = (machine, paths, speeds, output="q", point=None, reduce="max", at=0.0, grid=None, rows=None,
                    samples=None, chunk=0, threads=None, max_bytes=1.0e9, progress=None))]
#[allow(clippy::too_many_arguments)]
fn sweep<'py>(
    py: Python<'py>,
    machine: &PyMachine,
    paths: Vec<String>,
    speeds: PyReadonlyArray1<'py, f64>,
    output: &str,
    point: Option<[f64; 3]>,
    reduce: &str,
    at: f64,
    grid: Option<Vec<Vec<Bound<'py, PyAny>>>>,
    rows: Option<Vec<Vec<Bound<'py, PyAny>>>>,
    samples: Option<PyReadonlyArray2<'py, f64>>,
    chunk: usize,
    threads: Option<usize>,
    max_bytes: f64,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let err = |e: tubdrum::Error| crate::to_py_err(py, e);
    let conv = |lists: Vec<Vec<Bound<'py, PyAny>>>, by_path: bool| -> Result<Vec<Vec<toml::Value>>, tubdrum::Error> {
        lists
            .iter()
            .enumerate()
            .map(|(i, l)| {
                l.iter()
                    .enumerate()
                    .map(|(j, v)| {
                        let p = if by_path { paths.get(i) } else { paths.get(j) };
                        to_value(v, p.map(String::as_str).unwrap_or(""), 0)
                    })
                    .collect()
            })
            .collect()
    };
    let variants = match (grid, rows, samples) {
        (Some(g), None, None) => Variants::Grid(conv(g, true).map_err(err)?),
        (None, Some(r), None) => Variants::Rows(conv(r, false).map_err(err)?),
        (None, None, Some(s)) => {
            let a = s.as_array();
            if a.ncols() != paths.len() {
                return Err(err(tubdrum::Error::argument("samples", "need one column per path")));
            }
            Variants::Samples(a.iter().copied().collect())
        }
        _ => return Err(err(tubdrum::Error::argument("changes", "give exactly one of grid, rows or samples"))),
    };
    let out = match (output, point) {
        (_, Some(p)) => Output::Point(p),
        ("q", None) => Output::Q,
        (name, None) => {
            let probes = &machine.inner.scenario.probes;
            match probes.iter().position(|p| p.name == name) {
                Some(i) => Output::Probe(i),
                None => {
                    let names: Vec<&str> = probes.iter().map(|p| p.name.as_str()).collect();
                    return Err(err(tubdrum::Error::argument(
                        "output",
                        format!("no probe named {name:?}; the machine's probes are {names:?}, or use \"q\" or [x, y, z]"),
                    )));
                }
            }
        }
    };
    let red = match reduce {
        "max" => Reduce::Max,
        "at" => Reduce::At(at),
        "full" => Reduce::Full,
        other => {
            return Err(err(tubdrum::Error::argument(
                "reduce",
                format!("unknown reduction {other:?}; allowed: \"max\", a speed (rad/s), or None"),
            )))
        }
    };
    let w: Vec<f64> = speeds.as_array().to_vec();
    let m = machine.inner.clone();
    // variants × speeds: above 10⁵ (some 10 ms) the call runs on a worker and answers Ctrl-C
    let n_variants = match &variants {
        Variants::Grid(g) => g.iter().fold(1usize, |a, v| a.saturating_mul(v.len())),
        Variants::Rows(r) => r.len(),
        Variants::Samples(s) => s.len() / paths.len().max(1),
    };
    let long = n_variants.saturating_mul(w.len().max(1)) >= 100_000;
    let res = run_with_progress(py, long, progress.as_ref(), move |cancel| {
        let r = tubdrum::sweep::sweep(&m, &paths, &variants, &w, &out, &tubdrum::sweep::SweepOptions { reduce: red, chunk, threads, max_bytes, cancel })?;
        let k = if matches!(red, Reduce::Full) { w.len() } else { 0 };
        Ok((r, k))
    })?;
    let (r, k) = res;
    let d = PyDict::new(py);
    if matches!(red, Reduce::Full) {
        let full: Array3<Complex64> =
            Array3::from_shape_vec((r.n, k, r.dim), r.full).map_err(|_| err(shape_err("full")))?;
        d.set_item("full", full.into_pyarray(py))?;
    } else {
        let v = Array2::from_shape_vec((r.n, r.dim), r.values).map_err(|_| err(shape_err("values")))?;
        let a = Array2::from_shape_vec((r.n, r.dim), r.at_speed).map_err(|_| err(shape_err("at_speed")))?;
        d.set_item("values", v.into_pyarray(py))?;
        d.set_item("at_speed", a.into_pyarray(py))?;
    }
    Ok(d)
}

/// Registers this module's functions on `tubdrum._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(unbalance_response, m)?)?;
    m.add_function(wrap_pyfunction!(support_amplitudes, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    Ok(())
}

//! `tubdrum._core`: the only crate that knows Python.
//!
//! Every function here only converts: arguments in (numpy arrays as `PyReadonlyArray`, dicts as
//! TOML value trees), one call into the `tubdrum` host crate with the GIL released, results out
//! through `into_pyarray`. Errors become the exceptions of `tubdrum.errors` with the same message;
//! a panic (a bug) is caught at the boundary and becomes `TubdrumError`, never a crash.

use pyo3::prelude::*;

/// The extension's own heap: mimalloc, as polars does in its wheel. Every array the core fills
/// (a run-up's t, q, q̇: 2.1 MB for 20001 samples) is a fresh allocation handed to NumPy and freed
/// when the array goes; with glibc's malloc that memory went back to the system between calls
/// (a heap trim or munmap) and each call paid ~500 first-touch page faults, 0.2–1.2 ms of a 2 ms
/// run-up depending on the heap's state. mimalloc keeps freed pages for reuse, so repeated calls
/// write into memory already mapped.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

pub mod audit;
pub mod balancer;
pub mod cabinet;
pub mod clearance;
pub mod convert;
pub mod firmware;
pub mod harmonic;
pub mod harmonic_balance;
pub mod machine;
pub mod modal;
pub mod transient;

pub use machine::PyMachine;

/// Maps a host error onto the Python exception tree defined once in `tubdrum/errors.py`.
pub fn to_py_err(py: Python<'_>, e: tubdrum::Error) -> PyErr {
    let class = match &e {
        tubdrum::Error::Scenario { .. } => "ScenarioError",
        tubdrum::Error::Argument { .. } => "ArgumentError",
        tubdrum::Error::Numerical(_) => "NumericalError",
        tubdrum::Error::Resource(_) => "ResourceError",
        tubdrum::Error::Interrupted => return pyo3::exceptions::PyKeyboardInterrupt::new_err(e.to_string()),
    };
    raise(py, class, e.to_string())
}

/// Builds an exception of class `tubdrum.errors.<class>` with `message`.
pub fn raise(py: Python<'_>, class: &str, message: String) -> PyErr {
    match py.import("tubdrum.errors").and_then(|m| m.getattr(class)) {
        Ok(cls) => match cls.call1((message.clone(),)) {
            Ok(inst) => PyErr::from_value(inst),
            Err(e) => e,
        },
        Err(_) => pyo3::exceptions::PyValueError::new_err(message),
    }
}

type Caught<T> = std::thread::Result<tubdrum::Result<T>>;

/// The outcome of a call run under `catch_unwind`: a host error becomes its Python exception and
/// a panic becomes `TubdrumError` ("internal error ...") instead of crossing the boundary.
fn outcome<T>(py: Python<'_>, out: Caught<T>) -> PyResult<T> {
    match out {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_py_err(py, e)),
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(raise(py, "TubdrumError", format!("internal error (please report it): {what}")))
        }
    }
}

/// Runs `f` with the GIL released, turning a host error into its Python exception and a panic into
/// `TubdrumError` ("internal error ...") instead of letting it cross the boundary.
pub fn run<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> tubdrum::Result<T> + Send,
{
    let out = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
    outcome(py, out)
}

/// How often the caller's thread looks for Ctrl-C while a long call runs.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(20);

/// [`run`] for calls that may take long (`long`: the caller's estimate from the problem size):
/// `f` runs on a worker thread while the calling thread, every [`SIGNAL_POLL`], takes the GIL
/// briefly and runs Python's signal handlers (`PyErr_CheckSignals`). On Ctrl-C the handler's
/// `KeyboardInterrupt` is kept, the [`tubdrum::Cancel`] flag is set, the worker stops at its next
/// check (between chunks of work) and the call raises that `KeyboardInterrupt`. Nothing is shared
/// with the worker but the flag, so an interrupted call leaves every object as it was.
///
/// Short calls (`long` false) skip the worker thread (its start costs some 20 µs).
pub fn run_cancellable<T, F>(py: Python<'_>, long: bool, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(tubdrum::Cancel<'_>) -> tubdrum::Result<T> + Send,
{
    run_with_progress(py, long, None, f)
}

/// [`run_cancellable`] that also reports progress: the analysis counts its finished units of
/// work (variants, speeds) and, at every poll, `progress(done)` is called with the GIL held (a
/// Python callable; an exception it raises stops the call like Ctrl-C and is re-raised).
pub fn run_with_progress<T, F>(py: Python<'_>, long: bool, progress: Option<&Py<PyAny>>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(tubdrum::Cancel<'_>) -> tubdrum::Result<T> + Send,
{
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    if !long {
        return run(py, move || f(tubdrum::Cancel::NEVER));
    }
    let (flag, done, units) = (AtomicBool::new(false), AtomicBool::new(false), AtomicU64::new(0));
    let (flag, done, units) = (&flag, &done, &units);
    let report = |py: Python<'_>| -> PyResult<()> {
        py.check_signals()?;
        if let Some(cb) = progress {
            cb.call1(py, (units.load(Ordering::Relaxed),))?;
        }
        Ok(())
    };
    let (out, signal): (Caught<T>, Option<PyErr>) = py.detach(move || {
        let caller = std::thread::current();
        std::thread::scope(|s| {
            let worker = s.spawn(move || {
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(tubdrum::Cancel::with_progress(flag, units))));
                // `done` before the wake-up: the caller must not see the wake-up, find the thread
                // still finishing, and sleep a whole poll period (found by the benchmarks)
                done.store(true, Ordering::Release);
                caller.unpark();
                r
            });
            let mut signal = None;
            while !done.load(Ordering::Acquire) {
                std::thread::park_timeout(SIGNAL_POLL);
                if signal.is_none() && !done.load(Ordering::Acquire) {
                    if let Err(e) = Python::attach(report) {
                        signal = Some(e);
                        flag.store(true, Ordering::Relaxed);
                    }
                }
            }
            let out = worker.join().unwrap_or_else(Err);
            (out, signal)
        })
    });
    match signal {
        Some(e) => Err(e),
        None => {
            // the last report: the bar ends at the total
            if let (Some(cb), Ok(Ok(_))) = (progress, &out) {
                cb.call1(py, (units.load(Ordering::Relaxed),))?;
            }
            outcome(py, out)
        }
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("REFERENCE_TOML", tubdrum::REFERENCE_TOML)?;
    // Shared constants: Python reads these, never a copy.
    m.add("WHIRL_TOLERANCE", tubdrum::modal::WHIRL_TOLERANCE)?;
    m.add("STABILITY_TOLERANCE", tubdrum::modal::STABILITY_TOLERANCE)?;
    m.add("MAX_SPEED", tubdrum_core::error::MAX_SPEED)?;
    m.add("MAX_LENGTH", tubdrum_core::error::MAX_LENGTH)?;
    let limits = pyo3::types::PyDict::new(m.py());
    let defaults = tubdrum::audit::rules::Limits::default();
    for (k, v) in tubdrum::audit::rules::LIMIT_NAMES.iter().zip([
        defaults.axis_offset_m,
        defaults.principal_axis_deg,
        defaults.drum_offset_m,
        defaults.stiffness_center_m,
        defaults.stiffness_axes_deg,
        defaults.damping_center_m,
        defaults.damping_axes_deg,
    ]) {
        limits.set_item(*k, v)?;
    }
    m.add("AUDIT_DEFAULT_LIMITS", limits)?;
    machine::register(m)?;
    modal::register(m)?;
    harmonic::register(m)?;
    harmonic_balance::register(m)?;
    transient::register(m)?;
    clearance::register(m)?;
    audit::register(m)?;
    balancer::register(m)?;
    cabinet::register(m)?;
    firmware::register(m)?;
    Ok(())
}

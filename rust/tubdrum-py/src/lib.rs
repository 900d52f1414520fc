//! `tubdrum._core`: the only crate that knows Python.
//!
//! Every function here only converts: arguments in (numpy arrays as `PyReadonlyArray`, dicts as
//! TOML value trees), one call into the `tubdrum` host crate with the GIL released, results out
//! through `into_pyarray`. Errors become the exceptions of `tubdrum.errors` with the same message;
//! a panic (a bug) is caught at the boundary and becomes `TubdrumError`, never a crash.

use pyo3::prelude::*;

pub mod audit;
pub mod convert;
pub mod harmonic;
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

/// Runs `f` with the GIL released, turning a host error into its Python exception and a panic into
/// `TubdrumError` ("internal error ...") instead of letting it cross the boundary.
pub fn run<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> tubdrum::Result<T> + Send,
{
    let out = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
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

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("REFERENCE_TOML", tubdrum::REFERENCE_TOML)?;
    machine::register(m)?;
    modal::register(m)?;
    harmonic::register(m)?;
    transient::register(m)?;
    audit::register(m)?;
    Ok(())
}

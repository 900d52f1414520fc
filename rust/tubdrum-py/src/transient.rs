//! Bindings: Time integration: speed profiles, integrators, run-ups.

use pyo3::prelude::*;

/// Registers this module's functions on `tubdrum._core`.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}

//! Bindings: Design audit: suspension geometry, the paper's layout rules, layout optimisation.

use pyo3::prelude::*;

/// Registers this module's functions on `tubdrum._core`.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}

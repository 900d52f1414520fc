//! Bindings: Unbalance response: steady state at coordinates, points and supports; batched sweeps.

use pyo3::prelude::*;

/// Registers this module's functions on `tubdrum._core`.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}

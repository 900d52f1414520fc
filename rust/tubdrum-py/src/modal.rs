//! Bindings: Modal analysis: gyroscopic modes, Campbell diagram, critical speeds, connectivity.

use pyo3::prelude::*;

/// Registers this module's functions on `tubdrum._core`.
pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}

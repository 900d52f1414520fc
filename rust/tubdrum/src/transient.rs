//! Time integration: speed profiles, integrators, run-ups.

//! # tubdrum
//!
//! Host crate: scenario files (TOML), the [`Machine`] that ties a scenario to the validated
//! `tubdrum-core` model, and the analyses built on it. Layers: model (`tubdrum-core`) →
//! assembly (`tubdrum-core::assembly`) → analyses (one module each) → results.

pub mod audit;
pub mod balancer;
pub mod cabinet;
pub mod cancel;
pub mod error;
pub mod harmonic;
pub mod machine;
pub mod modal;
pub mod scenario;
pub mod sweep;
pub mod transient;

pub use cancel::Cancel;
pub use error::{Error, Result};
pub use machine::{Machine, Matrices};
pub use scenario::Scenario;
pub use tubdrum_core as core;

/// rpm → rad/s: ω = 2π·n/60.
pub fn rpm(n: f64) -> f64 {
    n * std::f64::consts::PI / 30.0
}

/// The reference machine's scenario text (`machines/reference.toml`, paper Table 1 + assumed geometry).
pub const REFERENCE_TOML: &str = include_str!("../../../python/tubdrum/machines/reference.toml");

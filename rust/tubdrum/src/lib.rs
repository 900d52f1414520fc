//! # tubdrum
//!
//! Host crate: scenario files (TOML), the [`Machine`] that ties a scenario to the validated
//! `tubdrum-core` model, and the analyses built on it. Layers: model (`tubdrum-core`) →
//! assembly (`tubdrum-core::assembly`) → analyses (one module each) → results.
//!
//! The heavy analyses use faer (complex eigenvectors, batched solves) and rayon (speeds and
//! variants in parallel); the Python package `tubdrum` is a thin layer over this crate.
//!
//! ## Load a scenario, find its modes and critical speeds
//!
//! ```
//! use tubdrum::modal::{campbell, CampbellOptions, ModalSystem, Solver};
//! use tubdrum::{rpm, Machine, REFERENCE_TOML};
//!
//! # fn main() -> tubdrum::Result<()> {
//! // the reference machine shipped with the package (`python/tubdrum/machines/reference.toml`)
//! let m = Machine::from_toml_str(REFERENCE_TOML)?;
//!
//! // damped gyroscopic modes at 300 rpm, ascending frequency
//! let gm = ModalSystem::new(&m)?.modes(rpm(300.0), Solver::Schur)?;
//! assert_eq!(gm.modes.len(), 6);
//! for mode in &gm.modes {
//!     println!("{:6.3} Hz  zeta {:.3}  whirl {:+.2}", mode.frequency_hz(), mode.damping_ratio(), mode.whirl_index);
//! }
//!
//! // 1x critical speeds: where a Campbell branch crosses f = omega / 2 pi
//! let speeds: Vec<f64> = (0..=600).map(|i| rpm(i as f64)).collect();
//! let c = campbell(&m, &speeds, &CampbellOptions::default())?;
//! assert!(!c.critical_speeds.is_empty());
//! # Ok(())
//! # }
//! ```
//!
//! ## Unbalance response
//!
//! ```
//! use tubdrum::harmonic::unbalance_response;
//! use tubdrum::{rpm, Machine, REFERENCE_TOML};
//!
//! # fn main() -> tubdrum::Result<()> {
//! let m = Machine::from_toml_str(REFERENCE_TOML)?;
//! let speeds: Vec<f64> = (1..=1200).map(|n| rpm(n as f64)).collect();
//! let r = unbalance_response(&m, &speeds, None)?; // the file's own unbalance
//! // the front edge top's complex amplitudes (x, y, z), m, one row per speed
//! let front = r.at([0.0, 0.175, 0.30]);
//! let (peak, at) = front
//!     .iter()
//!     .zip(&speeds)
//!     .map(|(u, w)| (u.iter().map(|c| c.norm()).fold(0.0, f64::max), *w))
//!     .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
//! println!("largest amplitude {:.1} mm at {:.0} rpm", peak * 1e3, at * 30.0 / std::f64::consts::PI);
//! // far above the resonances the tub turns about the common centre of mass: the amplitude of a
//! // point there is about U / (m1 + m2) = 0.185 / 60.7 = 3 mm
//! let top = front.last().map(|u| u.iter().map(|c| c.norm()).fold(0.0, f64::max)).unwrap_or(0.0);
//! assert!(peak > top && top > 1e-3 && top < 6e-3, "{top}");
//! # Ok(())
//! # }
//! ```
//!
//! ## Errors name the field
//!
//! ```
//! let text = tubdrum::REFERENCE_TOML.replace("stiffness = 6000.0", "stiffness = -6000.0");
//! let e = tubdrum::Machine::from_toml_str(&text).err().map(|e| e.to_string()).unwrap_or_default();
//! assert!(e.starts_with("spring[0].stiffness"), "{e}");
//! ```

pub mod audit;
pub mod balancer;
pub mod cabinet;
pub mod cancel;
pub mod clearance;
pub mod error;
pub mod harmonic;
pub mod harmonic_balance;
pub mod machine;
pub mod modal;
pub mod parallel;
pub mod scenario;
pub mod search;
pub mod simd;
pub mod speeds;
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
pub const REFERENCE_TOML: &str = include_str!("../machines/reference.toml");

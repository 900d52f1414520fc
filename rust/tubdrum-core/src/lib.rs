//! # tubdrum-core
//!
//! The six-degree-of-freedom tub–drum model of a horizontal-axis drum machine (washing machine,
//! washer-extractor, centrifuge): a rigid tub of mass m₁ on springs and dampers, with an
//! unbalanced drum spinning about the tub's Y axis. This crate is `no_std`, allocates nothing,
//! and never panics on user data: every fallible call returns a [`Result`].
//!
//! Equations of motion (MODEL.md):
//!
//! M q̈ + (G(ω) + D) q̇ + (A + ω̇·K_ω̇) q = Q(t),  q = [x, y, z, α, β, γ]
//!
//! Layers, in the order they build on each other:
//! - [`model`]: validated bodies and elements ([`model::Machine`], built by [`model::MachineBuilder`]);
//! - [`element`]: element direction and projection → 3×3 stiffness/damping tensors;
//! - [`assembly`]: M, G, D, A, K_ω̇, forcing Q(t) and F(ω), point transfer T(r), support forces;
//! - [`modal`]: the undamped generalized symmetric eigenproblem A φ = λ M φ;
//! - [`harmonic`]: the steady-state solve (A − ω²M + iω(G + D)) X = F;
//! - [`large_motion`]: the exact model with gravity, preload and finite rotations, its static
//!   equilibrium and the linearisation about it (which every linear analysis then uses);
//! - [`stepper`] and [`nonlinear_stepper`]: fixed-step generalized-α of the linear model and of
//!   the exact one (modified Newton on finite-difference Jacobians, no heap: a firmware twin);
//! - [`friction`]: Jenkins friction dampers (return mapping of the slider) and end stops, the
//!   forces the exact model adds to the tub;
//! - [`balancer`]: ball and liquid self-balancing devices as extra degrees of freedom of the exact
//!   model (particles on rings on the drum, the coupled (6 + n) equations).
//!
//! All numerics are generic over [`Real`] (f32 or f64).
#![cfg_attr(not(feature = "std"), no_std)]

pub mod assembly;
pub mod balancer;
pub mod describing;
pub mod eigen12;
pub mod element;
pub mod error;
pub mod firmware;
pub mod friction;
pub mod harmonic;
pub mod large_motion;
pub mod modal;
pub mod nonlinear_stepper;
pub mod model;
pub mod profile;
pub mod stepper;

pub use error::{ErrorKind, Item, ModelError};
pub use model::{Machine, MachineBuilder};

/// Number of generalized coordinates q = [x, y, z, α, β, γ].
pub const NDOF: usize = 6;

/// Names of the six coordinates, in order.
pub const COORDINATE_NAMES: [&str; NDOF] = ["x", "y", "z", "alpha", "beta", "gamma"];

/// The floating-point types the core computes in: `f32` (firmware FPUs) or `f64`.
pub trait Real: nalgebra::RealField + Copy {}
impl Real for f32 {}
impl Real for f64 {}

/// Converts an `f64` constant to `T`.
#[inline(always)]
pub(crate) fn c<T: Real>(x: f64) -> T {
    nalgebra::convert::<f64, T>(x)
}

/// 3-vector in tub axes.
pub type Vec3<T> = nalgebra::Vector3<T>;
/// 3×3 matrix in tub axes.
pub type Mat3<T> = nalgebra::Matrix3<T>;
/// 6-vector of generalized coordinates.
pub type Vec6<T> = nalgebra::Vector6<T>;
/// 6×6 system matrix.
pub type Mat6<T> = nalgebra::Matrix6<T>;
/// Complex scalar.
pub type Complex<T> = num_complex::Complex<T>;
/// Complex 6-vector (steady-state amplitudes, forcing amplitudes).
pub type CVec6<T> = nalgebra::Vector6<Complex<T>>;
/// Complex 3-vector (point amplitudes, support-force amplitudes).
pub type CVec3<T> = nalgebra::Vector3<Complex<T>>;

//! # tubdrum-core
//!
//! The six-degree-of-freedom tub–drum model of a horizontal-axis drum machine (washing machine,
//! washer-extractor, centrifuge): a rigid tub of mass m₁ on springs and dampers, with an
//! unbalanced drum spinning about the tub's Y axis. This crate is `no_std`, allocates nothing,
//! and never panics on user data: every fallible call returns a [`Result`].
//!
//! Equations of motion (the theory manual, `docs/theory.md`, "Equations of motion"):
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
//!   model (particles on rings on the drum, the coupled (6 + n) equations);
//! - [`firmware`]: what a washing machine's controller runs: synchronous demodulation of a tub
//!   sensor against the drum angle, the two-plane unbalance estimate, the safe top speed, a twin.
//!
//! All numerics are generic over [`Real`] (f32 or f64): the same code runs on a host in f64 and
//! on a microcontroller's single-precision FPU in f32.
//!
//! ## Using it without `std`
//!
//! ```toml
//! [dependencies]
//! tubdrum-core = { version = "0.1", default-features = false }
//! ```
//!
//! Without the default `std` feature the crate is `#![no_std]` (nalgebra and num-complex through
//! `libm`); nothing in it allocates, so it needs no allocator either. `rust/firmware-example` in
//! the repository is a `#![no_std]`, `panic = "abort"` static library that links it and exposes a
//! C ABI; `make nostd` builds it (and for any installed `thumb*` / `riscv32*` target).
//!
//! ## Building a machine, in f32
//!
//! A machine is built from plain specs (the scenario file's tables), validated as it is built;
//! a bad value is an error naming the item and field, never a panic:
//!
//! ```
//! use tubdrum_core::element::ElementSpec;
//! use tubdrum_core::harmonic::HarmonicSystem;
//! use tubdrum_core::model::{DrumSpec, TubSpec, UnbalanceSpec};
//! use tubdrum_core::firmware::{orbit_peak, point_amplitude};
//! use tubdrum_core::{MachineBuilder, Vec3};
//!
//! # fn main() -> tubdrum_core::error::Result<()> {
//! let tub = TubSpec { mass: 48.2, inertia: [[1.58, 0.0, 0.0], [0.0, 2.17, 0.0], [0.0, 0.0, 1.58]] };
//! let drum = DrumSpec { mass: 12.5, transverse_inertia: 0.25, polar_inertia: 0.40, axis: [0.0, 0.0],
//!                       center: 0.0, radius: Some(0.185) };
//! let mut b = MachineBuilder::<f32>::new(&tub, &drum)?;
//! // four vertical springs (k in N/m along the given tensor) and dampers (N·s/m) at the corners
//! for (x, z) in [(-0.2, -0.2), (0.2, -0.2), (-0.2, 0.2), (0.2, 0.2)] {
//!     let corner = |c: [f64; 3]| ElementSpec { attach: [x, 0.0, z], components: Some(c), ..ElementSpec::default() };
//!     b.add_spring(&corner([2000.0, 2000.0, 8000.0]))?;
//!     b.add_damper(&corner([40.0, 40.0, 120.0]))?;
//! }
//! b.add_unbalance(&UnbalanceSpec { amount: Some(0.1), phase_deg: 0.0, ..UnbalanceSpec::default() })?;
//! let machine = b.build()?;
//!
//! // steady state at 1000 rpm and the orbit of the front edge top
//! let omega = 1000.0_f32 * core::f32::consts::PI / 30.0;
//! let x = HarmonicSystem::new(&machine).response(omega)?;
//! let peak = orbit_peak(&point_amplitude(&Vec3::new(0.0, 0.175, 0.30), &x));
//! // far above resonance the tub turns about its centre of mass: |x| ≈ U / (m₁ + m₂) = 1.6 mm
//! assert!(peak > 1.0e-3 && peak < 3.0e-3, "{peak}");
//!
//! // a bad value is an error that names the field
//! let bad = TubSpec { mass: -1.0, ..tub };
//! let err = MachineBuilder::<f32>::new(&bad, &drum).err().map(|e| e.to_string());
//! assert_eq!(err.as_deref(), Some("tub.mass: must be > 0 (got -1.0)"));
//! # Ok(())
//! # }
//! ```
//!
//! ## The firmware loop
//!
//! Demodulate a tub accelerometer against the drum angle, estimate the unbalance in two
//! correction planes, and ask for the highest safe top speed; everything on the stack, in f32:
//!
//! ```
//! use tubdrum_core::firmware::demod::{DemodConfig, Demodulator};
//! use tubdrum_core::firmware::estimate::{estimate_unbalance, EstimateConfig, Measurement};
//! use tubdrum_core::firmware::limit::{safe_top_speed, LimitSpec};
//! use tubdrum_core::firmware::reference::{reference_builder, reference_machine, DRUM_LENGTH, FRONT_EDGE_TOP};
//! use tubdrum_core::firmware::{Quantity, Sensor};
//! use tubdrum_core::harmonic::HarmonicSystem;
//! use tubdrum_core::Complex;
//!
//! # fn main() -> tubdrum_core::error::Result<()> {
//! // the "real" machine with 0.2 kg·m at 50 mm in front of the drum centre, 30°: what the sensors see
//! let truth = reference_machine::<f32>(0.2, 0.05, 30.0)?;
//! // what the controller knows: the machine without the unbalance
//! let model = reference_builder::<f32>()?.build()?;
//!
//! let unused = Sensor::new([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], Quantity::Acceleration)?;
//! let mut meas = [Measurement { sensor: unused, speed: 1.0, amplitude: Complex::new(0.0, 0.0), sigma: 0.0 }; 8];
//! let mut n = 0;
//! for rpm in [300.0_f32, 400.0] {
//!     let w = rpm * core::f32::consts::PI / 30.0;
//!     let x = HarmonicSystem::new(&truth).response(w)?;
//!     for (y, dir) in [(0.175, [1.0, 0.0, 0.0]), (0.175, [0.0, 0.0, 1.0]), (-0.175, [1.0, 0.0, 0.0]), (-0.175, [0.0, 0.0, 1.0])] {
//!         let sensor = Sensor::new([0.0, y, 0.30], dir, Quantity::Acceleration)?;
//!         let y1 = sensor.reading(w, &x); // the steady 1× amplitude this accelerometer reads
//!         // 128 samples per revolution over 4 revolutions, demodulated on the drum angle
//!         let dt = 2.0 * core::f32::consts::PI / w / 128.0;
//!         let mut d = Demodulator::new(DemodConfig { revolutions: 4, harmonics: 1, sample_interval: dt })?;
//!         for i in 0..=(4 * 128 + 1) {
//!             let theta = (i as f32 * w * dt) % (2.0 * core::f32::consts::PI);
//!             let s = (y1 * Complex::new(theta.cos(), theta.sin())).re;
//!             if let Some(h) = d.push(s, theta)? {
//!                 if let Some(slot) = meas.get_mut(n) {
//!                     *slot = Measurement { sensor, speed: h.speed, amplitude: h.amplitudes[0], sigma: 0.0 };
//!                     n += 1;
//!                 }
//!             }
//!         }
//!     }
//! }
//! let est = estimate_unbalance(&model, &meas[..n], &EstimateConfig::drum_ends(&model, DRUM_LENGTH as f32))?;
//! assert_eq!(est.measurements, 8);
//! assert!((est.amount - 0.2).abs() < 2e-3 && (est.axial - 0.05).abs() < 2e-3);
//! assert!((est.phase.to_degrees() - 30.0).abs() < 0.5);
//!
//! // the top speed allowed for a 20 mm clearance at the front edge top, up to 1200 rpm
//! let p = FRONT_EDGE_TOP.map(|v| v as f32);
//! let spec = LimitSpec::new(p, 0.02, f32::INFINITY, 1200.0 * core::f32::consts::PI / 30.0, 0.0);
//! let limit = safe_top_speed(&model, &est.forcing_shape(&model), &spec)?;
//! assert!(limit.top_speed > 0.0);
//! # Ok(())
//! # }
//! ```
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

//! The core in controller firmware: synchronous measurement, unbalance estimation,
//! safe spin-speed limit and a real-time model, all `no_std`, heap-free and panic-free, generic
//! over [`Real`] (f32 for a Cortex-M4F's single-precision FPU, f64 on the host).
//!
//! The loop a controller runs:
//!
//! 1. [`demod::Demodulator`]: feed (sample, drum angle θ) pairs from a tub sensor; per block of
//!    whole revolutions it returns the complex k× amplitudes Yₖ of s(θ) = Re(Σ Yₖ·e^{ikθ}), with
//!    the block's mean speed and a noise estimate.
//! 2. [`estimate::estimate_unbalance`]: least squares of the 1× amplitudes at one or more sensors
//!    and speeds on the model's influence coefficients (unit unbalance in each of two planes, via
//!    [`HarmonicSystem::response_to`](crate::harmonic::HarmonicSystem::response_to)) → static and
//!    couple unbalance (amount, phase, axial plane) with uncertainty and validity flags.
//! 3. [`limit::safe_top_speed`]: the highest top speed whose steady-state excursion at a chosen
//!    point stays within a clearance and whose transmitted force stays within a limit, including
//!    the resonance passage of the ramp, with "redistribute" advice.
//! 4. [`twin::Twin`]: the fixed-step generalized-α model driven by the measured speed (a digital
//!    twin), and [`twin::ramp_peak`] to check a planned ramp on the time model.
//!
//! Measured on the reference machine (tests in `rust/tubdrum-core/tests/firmware_*.rs`, costs
//! from `benches/benches/firmware.rs` on the x86-64 development host):
//! - estimation from a time simulation with ±2 % speed ripple, 5 % noise and a 4096-count
//!   encoder, 4 accelerometers at 300 and 400 rpm, 27 cases: worst errors 0.23 % in amount,
//!   0.10° in phase, 0.3 mm in plane; one estimate from 16 measurements ≈ 0.1 ms;
//! - safe top speed over 400 speeds ≈ 0.6–0.7 ms; demodulation ≈ 70 ns per sample (f32);
//! - twin step 0.2–0.7 µs ([`twin`]).
//!
//! Phase convention (docs/theory.md): the drum angle θ(t) = ∫ω dt, an unbalance with phase φ points
//! along ρ = (cos(θ+φ), 0, −sin(θ+φ)), and a 1× quantity is written q(t) = Re(X·e^{iθ}). The
//! demodulator returns Y₁ in this same convention, so a measured Y₁ is directly comparable with
//! the model's (iω)ᵏ·nᵀ·T(r)·X.

pub mod demod;
pub mod estimate;
pub mod limit;
pub mod reference;
pub mod twin;

use crate::error::{ErrorKind, Item, ModelError, Result};
use crate::{c, Complex, CVec3, CVec6, Mat3, Real, Vec3};

/// What a sensor measures along its direction n at its tub point r.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Displacement nᵀ·T(r)·q, m (e.g. a displacement probe against the cabinet).
    Displacement,
    /// Velocity nᵀ·T(r)·q̇, m/s.
    Velocity,
    /// Acceleration nᵀ·T(r)·q̈, m/s² (an ideal accelerometer). On a machine with gravity it is the
    /// specific force in tub axes, which also holds the tilt term g·(∂Rᵀ/∂ψ)·e_z·ψ
    /// ([`StaticPose`], [`Sensor::reading_at`]).
    Acceleration,
}

impl Quantity {
    /// The power k of (iω) relating the steady-state amplitude to displacement: Y = (iω)ᵏ·nᵀT(r)X.
    pub fn order(self) -> i32 {
        match self {
            Quantity::Displacement => 0,
            Quantity::Velocity => 1,
            Quantity::Acceleration => 2,
        }
    }

    /// (iω)ᵏ for this quantity at speed ω (rad/s).
    pub fn factor<T: Real>(self, omega: T) -> Complex<T> {
        match self {
            Quantity::Displacement => Complex::new(T::one(), T::zero()),
            Quantity::Velocity => Complex::new(T::zero(), omega),
            Quantity::Acceleration => Complex::new(-omega * omega, T::zero()),
        }
    }
}

/// A tub sensor: point r (m, tub axes), unit direction n, and the quantity it measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensor<T: Real> {
    /// r, m.
    pub point: Vec3<T>,
    /// n, unit vector in tub axes (normalised by [`Sensor::new`]).
    pub direction: Vec3<T>,
    /// Displacement, velocity or acceleration.
    pub quantity: Quantity,
}

impl<T: Real> Sensor<T> {
    /// A sensor at `point` (m) along `direction` (any non-zero length; it is normalised).
    ///
    /// Errors: `sensor.point` / `sensor.direction` NonFinite, `sensor.direction` ZeroLength.
    pub fn new(point: [T; 3], direction: [T; 3], quantity: Quantity) -> Result<Self> {
        let p = Vec3::new(point[0], point[1], point[2]);
        let d = Vec3::new(direction[0], direction[1], direction[2]);
        check_finite_vec("sensor.point", &p)?;
        check_finite_vec("sensor.direction", &d)?;
        // scaled by the largest component first, so that tiny (|d|² subnormal) and huge (|d|²
        // overflowing) directions still normalise to unit length
        let scale = d.amax();
        if !(scale > T::zero()) || !scale.is_finite() {
            return Err(arg("sensor.direction", ErrorKind::ZeroLength, to_f64(scale)));
        }
        let d = d / scale;
        Ok(Sensor { point: p, direction: d / d.norm(), quantity })
    }

    /// The sensor's steady-state amplitude Y = (iω)ᵏ·nᵀ·T(r)·X (signal units) for a response X.
    pub fn reading(&self, omega: T, x: &CVec6<T>) -> Complex<T> {
        let u = point_amplitude(&self.point, x);
        let mut s = Complex::new(T::zero(), T::zero());
        for (uk, dk) in u.iter().zip(self.direction.iter()) {
            s += *uk * *dk;
        }
        s * self.quantity.factor(omega)
    }

    /// [`Sensor::reading`] with gravity: for an accelerometer on a machine with a [`StaticPose`]
    /// the specific force Y = nᵀ·(−ω²·R_sᵀ·J_s(r) + [0 | G_acc])·X (derivation at
    /// [`StaticPose`]); every other case (no pose: g = 0, or not an accelerometer) is exactly
    /// [`Sensor::reading`].
    pub fn reading_at(&self, pose: Option<&StaticPose<T>>, omega: T, x: &CVec6<T>) -> Complex<T> {
        let p = match (pose, self.quantity) {
            (Some(p), Quantity::Acceleration) => p,
            _ => return self.reading(omega, x),
        };
        let part = |f: fn(&Complex<T>) -> T| {
            let v: crate::Vec6<T> = x.map(|z| f(&z));
            let t = Vec3::new(v.x, v.y, v.z);
            let psi = Vec3::new(v.w, v.a, v.b);
            let mut u = t;
            for (d, &pk) in p.d_rot.iter().zip(psi.iter()) {
                u += d * self.point * pk;
            }
            let acc = p.rot_t * u * (-omega * omega) + p.tilt * psi;
            self.direction.dot(&acc)
        };
        Complex::new(part(|z| z.re), part(|z| z.im))
    }
}

/// What a tub-fixed accelerometer sees of gravity, linearised about the static pose q_s.
///
/// An accelerometer at tub point r measures the specific force in tub axes,
/// f = Rᵀ·(p̈ − g_w), g_w = (0, 0, −g), p = r_O + R·r (the theory manual's pose). About q_s
/// (q = q_s + δq, R_s = R(ψ_s)) to first order:
///
/// - Rᵀ·p̈ = R_sᵀ·J_s(r)·δq̈, J_s(r) = ∂p/∂q at q_s = [I | ∂R/∂ψᵢ·r] (p̈ is already first order);
/// - g·Rᵀ·e_z = g·R_sᵀ·e_z (constant: no 1× content) + G_acc·δψ, G_acc = g·[(∂R/∂ψᵢ)ᵀ_s·e_z].
///
/// At ψ_s = 0, with R = Rx(α)·Ry(β)·Rz(γ), ∂R/∂ψᵢ = \[eᵢ\]× and (∂R/∂ψᵢ)ᵀ·e_z = −eᵢ × e_z, so
/// G_acc·δψ = −g·δψ × e_z = g·(−δβ, δα, 0) and f ≈ T(r)·δq̈ + (−g·β, g·α, g): pitching by β > 0
/// turns the tub's +X axis down (Ry(β)·e_x = (cos β, 0, −sin β)), and the reaction to gravity,
/// +g along world Z, then has the component −g·sin β on it. The steady-state 1× reading at
/// speed ω is therefore
///
/// Y = nᵀ·(−ω²·R_sᵀ·J_s(r) + [0 | G_acc])·X.
///
/// Against the translational part the tilt term is g/ω² against the lever arm |r|: at 90 rpm
/// g/ω² = 0.11 m, the same order as a tub's 0.2–0.3 m; at 1000 rpm 9 mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticPose<T: Real> {
    /// R_sᵀ (world → tub axes at q_s).
    pub rot_t: Mat3<T>,
    /// ∂R/∂ψᵢ at q_s, i = α, β, γ.
    pub d_rot: [Mat3<T>; 3],
    /// G_acc, columns g·(∂R/∂ψᵢ)ᵀ·e_z at q_s: m/s² per rad.
    pub tilt: Mat3<T>,
}

impl<T: Real> StaticPose<T> {
    /// The static pose of a machine with gravity (its linearisation's q_s); `None` without
    /// gravity, where every sensor reads as [`Sensor::reading`].
    pub fn of(machine: &crate::Machine<T>) -> Option<Self> {
        if !(machine.gravity > T::zero()) {
            return None;
        }
        let eq = machine.equilibrium.as_ref()?;
        let rot = crate::large_motion::rotation(&eq.pose.fixed_rows::<3>(3).into_owned());
        let ez = Vec3::new(T::zero(), T::zero(), machine.gravity);
        let mut tilt = Mat3::zeros();
        for (i, d) in rot.d.iter().enumerate() {
            tilt.column_mut(i).copy_from(&(d.transpose() * ez));
        }
        Some(StaticPose { rot_t: rot.r.transpose(), d_rot: rot.d, tilt })
    }
}

/// Complex amplitude of a tub point, u = T(r)·X = X_t + X_ψ × r (m).
pub fn point_amplitude<T: Real>(r: &Vec3<T>, x: &CVec6<T>) -> CVec3<T> {
    let (a, b, g) = (x[3], x[4], x[5]);
    // ψ × r = (β·r_z − γ·r_y, γ·r_x − α·r_z, α·r_y − β·r_x)
    CVec3::new(
        x[0] + b * r.z - g * r.y,
        x[1] + g * r.x - a * r.z,
        x[2] + a * r.y - b * r.x,
    )
}

/// Largest excursion of a harmonic 3-vector motion u(t) = Re(u·e^{iθ}) over a revolution: the
/// semi-major axis of its ellipse, max_θ |Re(u·e^{iθ})| = √((Σ|uₖ|² + |Σuₖ²|)/2) (same units as u).
pub fn orbit_peak<T: Real>(u: &CVec3<T>) -> T {
    let mut n2 = T::zero();
    let mut sq = Complex::new(T::zero(), T::zero());
    for k in 0..3 {
        n2 += u[k].norm_sqr();
        sq += u[k] * u[k];
    }
    let v = (n2 + cabs(sq)) * c::<T>(0.5);
    if v > T::zero() {
        v.sqrt()
    } else {
        T::zero()
    }
}

/// Unit-unbalance forcing shape of plane y: F/ω² for U = 1 kg·m, φ = 0 at p = (x_D, y, z_D)
/// (docs/theory.md: F = U·ω²·e^{iφ}·[1, 0, i; p × (1, 0, i)]), in kg·m and kg·m².
pub fn plane_forcing_shape<T: Real>(machine: &crate::Machine<T>, axial: T) -> CVec6<T> {
    let unit = crate::model::Unbalance { amount: T::one(), axial, phase: T::zero(), mass: None };
    machine.with_single_unbalance(unit).forcing_shape()
}

pub(crate) fn arg(field: &'static str, kind: ErrorKind, value: f64) -> ModelError {
    ModelError::new(Item::Argument, field, kind, value)
}

pub(crate) fn to_f64<T: Real>(v: T) -> f64 {
    v.to_subset().unwrap_or(f64::NAN)
}

/// `Ok(v)` when v is finite, else `NonFinite` naming `field`.
pub(crate) fn finite_arg<T: Real>(field: &'static str, v: T) -> Result<T> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(arg(field, ErrorKind::NonFinite, to_f64(v)))
    }
}

/// `Ok(v)` when v is finite and > 0.
pub(crate) fn positive_arg<T: Real>(field: &'static str, v: T) -> Result<T> {
    finite_arg(field, v)?;
    if v > T::zero() {
        Ok(v)
    } else {
        Err(arg(field, ErrorKind::NonPositive, to_f64(v)))
    }
}

/// `Ok(v)` when v is finite and ≥ 0.
pub(crate) fn non_negative_arg<T: Real>(field: &'static str, v: T) -> Result<T> {
    finite_arg(field, v)?;
    if v >= T::zero() {
        Ok(v)
    } else {
        Err(arg(field, ErrorKind::Negative, to_f64(v)))
    }
}

pub(crate) fn check_finite_vec<T: Real>(field: &'static str, v: &Vec3<T>) -> Result<()> {
    for &x in v.iter() {
        finite_arg(field, x)?;
    }
    Ok(())
}

/// |z| for a complex of a [`Real`] (num-complex's `norm` needs `Float`).
pub fn cabs<T: Real>(z: Complex<T>) -> T {
    z.re.hypot(z.im)
}

/// arg z in (−π, π], rad.
pub fn carg<T: Real>(z: Complex<T>) -> T {
    z.im.atan2(z.re)
}

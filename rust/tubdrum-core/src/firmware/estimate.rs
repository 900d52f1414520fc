//! Unbalance estimation from measured 1× amplitudes by least squares on the model's influence
//! coefficients (docs/theory.md, "Steady state").
//!
//! The unbalance is represented in two correction planes y_a, y_b on the spin axis by complex
//! amounts U_p = |U_p|·e^{iφ_p} (kg·m). The steady-state forcing is linear in them,
//! F(ω) = ω²·Σ_p U_p·f_p with f_p = [1, 0, i; p_p × (1, 0, i)], p_p = (x_D, y_p, z_D), so a
//! sensor's 1× amplitude at speed ω is
//!
//! Y(ω) = Σ_p H_p(ω)·U_p,  H_p(ω) = (iω)ᵏ·nᵀ·T(r)·Z(ω)⁻¹·ω²·f_p
//!
//! (Z(ω) = A − ω²M + iω(G(ω) + D); k = 0, 1, 2 for displacement, velocity, acceleration). The
//! influence coefficients H_p come from [`HarmonicSystem::response_to`].
//!
//! **Gravity.** On a machine with gravity (linearised about its static pose q_s) two terms join
//! the influence coefficients: the unit unbalance's weight at its rotating position, a 1× moment
//! w_p independent of ω (docs/theory.md, [`crate::Machine::forcing_gravity`]), so
//! H_p = rₛ(ω)·Z(ω)⁻¹·(ω²·f_p + w_p); and an accelerometer's sensor row
//! rₛ = nᵀ·(−ω²·R_sᵀ·J_s(r) + [0 | G_acc]), which holds the tilt term g·ψ a tub-fixed
//! accelerometer reads ([`super::StaticPose`]; [`EstimateConfig::tilt_correction`] leaves that
//! term out, for comparison). Without gravity both are absent and the estimate is computed
//! exactly as before. The
//! Given m measurements
//! Yⱼ (from [`super::demod`]) with error rms σⱼ, the weighted least-squares problem
//! min Σ |(Yⱼ − Σ_p Hⱼₚ·U_p)/σⱼ|² is solved by a streaming complex Givens QR (2×2 triangle R,
//! no storage per measurement, no squaring of the condition number).
//!
//! Reported quantities, with S = U_a + U_b (kg·m) and C = U_a·y_a + U_b·y_b (kg·m²):
//! - static unbalance: amount |S|, phase arg S (rad), axial plane y* = Re(C/S) (m) — for a single
//!   unbalance U·e^{iφ} in plane y these are exactly U, φ and y;
//! - couple: K = C − y*·S = i·Im(C/S)·S (kg·m²), the part no single plane explains;
//! - uncertainty: Cov(U) = s²·(RᴴR)⁻¹ with s² = 1 when σⱼ are given, else the residual
//!   Σ|rⱼ|²/(m − 2); amount and phase errors are the radial and tangential parts of the error of
//!   S (each half of E|δS|²), the plane error is Re(g·δU) with g = [y_a − y*, y_b − y*]/S.
//!
//! Validity ([`Flags`]):
//! - `ill_conditioned`: cond(R) > `max_condition` — the data cannot separate the two planes
//!   (one sensor position, one direction, one speed, planes too close). The returned estimate is
//!   then the static-only fit at the mid-plane (U_a = U_b = S/2), which is what the data can tell.
//! - `near_resonance`: some measurement's stiffness sensitivity |d ln Hⱼₚ / d ln κ| (all support
//!   stiffnesses scaled by κ) exceeds `max_sensitivity`: a relative stiffness error ε of the model
//!   moves the influence coefficients by about sensitivity·ε. For one degree of freedom it is
//!   1/|1 − r² + 2iζr| (r = ω/ω_n): 1 well below resonance, → 0 well above, 1/(2ζ) at resonance.
//!   Default 2 (a 5 % stiffness error moves the influence coefficients by at most 10 %), which for
//!   light damping flags 0.71 < r < 1.22.
//! - `low_signal`: the 1σ error of S exceeds |S|/`min_snr` (default 10: amount known to 10 %).
//! - `poor_fit`: the residual is large (relative residual > `max_residual`) and not explained by
//!   the measurement noise (fit ratio > [`MAX_FIT_RATIO`]).

use super::{arg, finite_arg, non_negative_arg, positive_arg, cabs, carg, plane_forcing_shape, to_f64, Sensor, StaticPose};
use crate::error::{ErrorKind, Result};
use crate::harmonic::HarmonicSystem;
use crate::{c, Complex, CVec6, Machine, Real};

/// Fit ratio above which a residual is more than noise (3: a 3σ excess).
pub const MAX_FIT_RATIO: f64 = 3.0;

/// One measured 1× amplitude: which sensor, at what speed, what it read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement<T: Real> {
    /// The sensor.
    pub sensor: Sensor<T>,
    /// Drum speed ω > 0 of the block, rad/s ([`super::demod::Harmonics::speed`]).
    pub speed: T,
    /// Y₁ (signal units): s = Re(Y₁·e^{iθ}).
    pub amplitude: Complex<T>,
    /// rms of the complex error of Y₁ (signal units; [`super::demod::Harmonics::sigma`]); 0 when
    /// unknown (then every σⱼ must be 0 and the residual gives the scale).
    pub sigma: T,
}

/// Settings of [`estimate_unbalance`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimateConfig<T> {
    /// The two correction planes y_a ≠ y_b on the spin axis, m (e.g. the drum's back and front).
    pub planes: [T; 2],
    /// Largest acceptable cond(R) (default 20: a 0.5 % measurement error stays below 10 % in U_p).
    pub max_condition: T,
    /// Largest acceptable stiffness sensitivity (default 2, see the module docs).
    pub max_sensitivity: T,
    /// Smallest acceptable |S|/σ_S (default 10).
    pub min_snr: T,
    /// Largest acceptable relative residual when it is also statistically significant
    /// (default 0.25, see [`Flags::poor_fit`]).
    pub max_residual: T,
    /// With gravity: model the tilt term g·ψ of accelerometers ([`super::StaticPose`]; default
    /// `true`). `false` treats them as reading nᵀ·T(r)·q̈ alone (the unbalance's weight moment stays
    /// in the forcing). No effect without gravity.
    pub tilt_correction: bool,
}

impl<T: Real> EstimateConfig<T> {
    /// Defaults for planes `planes` (m).
    pub fn new(planes: [T; 2]) -> Self {
        EstimateConfig {
            planes,
            max_condition: c(20.0),
            max_sensitivity: c(2.0),
            min_snr: c(10.0),
            max_residual: c(0.25),
            tilt_correction: true,
        }
    }

    /// Defaults with the planes at the drum's ends, y_D ± L/2 (L: drum length, m).
    pub fn drum_ends(machine: &Machine<T>, length: T) -> Self {
        let h = length * c::<T>(0.5);
        Self::new([machine.drum_center.y - h, machine.drum_center.y + h])
    }
}

/// Validity of an estimate (all `false` means valid).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Flags {
    /// The two planes cannot be separated; the estimate is the static-only fit.
    pub ill_conditioned: bool,
    /// A measurement is too close to a resonance for the model's influence coefficients.
    pub near_resonance: bool,
    /// The unbalance is not clearly above the noise.
    pub low_signal: bool,
    /// The model does not explain the data: relative residual > `max_residual` and, when the σⱼ
    /// are given, a fit ratio > [`MAX_FIT_RATIO`] (the residual is not just noise). Typical causes:
    /// a sensor that barely sees the unbalance, a wrong sensor direction or sign, a speed that was
    /// not steady, or a model that is not this machine.
    pub poor_fit: bool,
    /// The uncertainty could not be estimated (exactly two unweighted measurements).
    pub uncertainty_unknown: bool,
}

impl Flags {
    /// No flag set.
    pub fn is_valid(&self) -> bool {
        !(self.ill_conditioned || self.near_resonance || self.low_signal || self.poor_fit)
    }
}

/// An unbalance estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnbalanceEstimate<T: Real> {
    /// The correction planes y_a, y_b, m.
    pub planes: [T; 2],
    /// U_a, U_b, kg·m (amount·e^{iφ}).
    pub plane_amounts: [Complex<T>; 2],
    /// |S|, kg·m.
    pub amount: T,
    /// arg S, rad in (−π, π].
    pub phase: T,
    /// y* = Re(C/S), m (the mid-plane when ill-conditioned or S = 0).
    pub axial: T,
    /// K = C − y*·S, kg·m².
    pub couple: Complex<T>,
    /// 1σ of the amount, kg·m.
    pub amount_sigma: T,
    /// 1σ of the phase, rad.
    pub phase_sigma: T,
    /// 1σ of the plane, m.
    pub axial_sigma: T,
    /// rms of the residual |Yⱼ − Σ Hⱼₚ·U_p| over rms |Yⱼ| (weighted by 1/σⱼ when given).
    pub relative_residual: T,
    /// √(Σ|rⱼ/σⱼ|²/(m − 2)): ≈ 1 when the σⱼ are right and the model fits (0 when unweighted
    /// or m ≤ 2).
    pub fit_ratio: T,
    /// cond(R) of the weighted influence matrix.
    pub condition: T,
    /// Largest stiffness sensitivity |d ln H/d ln κ| over the measurements.
    pub sensitivity: T,
    /// Number of measurements used.
    pub measurements: usize,
    /// Validity flags.
    pub flags: Flags,
}

impl<T: Real> UnbalanceEstimate<T> {
    /// F/ω² of the estimated unbalance on `machine`: Σ_p U_p·f_p (kg·m, kg·m²), for
    /// [`super::limit`] and [`super::twin`].
    pub fn forcing_shape(&self, machine: &Machine<T>) -> CVec6<T> {
        let fa = plane_forcing_shape(machine, self.planes[0]);
        let fb = plane_forcing_shape(machine, self.planes[1]);
        fa * self.plane_amounts[0] + fb * self.plane_amounts[1]
    }
}

/// Influence coefficients (H_a, H_b) of one sensor at speed ω (signal units per kg·m), without
/// gravity: H_p = (iω)ᵏ·nᵀ·T(r)·Z(ω)⁻¹·ω²·f_p.
pub fn influence<T: Real>(
    sys: &HarmonicSystem<T>,
    shapes: &[CVec6<T>; 2],
    sensor: &Sensor<T>,
    omega: T,
) -> Result<[Complex<T>; 2]> {
    influence_with(sys, shapes, &Gravity::none(), sensor, omega)
}

/// What gravity adds to the influence coefficients (module docs): each plane's unit weight
/// moment w_p (N·m per kg·m) and the static pose for accelerometers' tilt term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gravity<T: Real> {
    /// w_a, w_b: [`crate::Machine::forcing_gravity`] of a unit unbalance in each plane.
    pub weights: Option<[CVec6<T>; 2]>,
    /// The static pose (accelerometers' tilt term).
    pub pose: Option<StaticPose<T>>,
}

impl<T: Real> Gravity<T> {
    /// No gravity: [`influence`]'s coefficients.
    pub fn none() -> Self {
        Gravity { weights: None, pose: None }
    }

    /// The weight moments of unit unbalances in `planes` and, when `tilt`, the static pose, for a
    /// machine with gravity ([`Gravity::none`] without).
    pub fn of(machine: &Machine<T>, planes: [T; 2], tilt: bool) -> Self {
        if !(machine.gravity > T::zero()) || machine.equilibrium.is_none() {
            return Self::none();
        }
        let w = |y: T| {
            let unit = crate::model::Unbalance { amount: T::one(), axial: y, phase: T::zero(), mass: None };
            machine.with_single_unbalance(unit).forcing_gravity()
        };
        let [ya, yb] = planes;
        Gravity { weights: Some([w(ya), w(yb)]), pose: if tilt { StaticPose::of(machine) } else { None } }
    }
}

/// Influence coefficients with gravity: H_p = rₛ(ω)·Z(ω)⁻¹·(ω²·f_p + w_p), rₛ the sensor row of
/// [`Sensor::reading_at`] (module docs). With [`Gravity::none`] this is [`influence`].
pub fn influence_with<T: Real>(
    sys: &HarmonicSystem<T>,
    shapes: &[CVec6<T>; 2],
    gravity: &Gravity<T>,
    sensor: &Sensor<T>,
    omega: T,
) -> Result<[Complex<T>; 2]> {
    let w2 = Complex::new(omega * omega, T::zero());
    let mut h = [Complex::new(T::zero(), T::zero()); 2];
    for (p, (hp, shape)) in h.iter_mut().zip(shapes.iter()).enumerate() {
        let mut f = shape * w2;
        if let Some(wp) = gravity.weights.as_ref().and_then(|w| w.get(p)) {
            f += wp;
        }
        let x = sys.response_to(omega, &f)?;
        *hp = sensor.reading_at(gravity.pose.as_ref(), omega, &x);
    }
    Ok(h)
}

/// Stiffness sensitivity max_p |d ln H_p / d ln κ| with A → κ·A, by central differences with
/// relative step δ = 4·ε^{1/3} (ε of `T`).
fn sensitivity<T: Real>(
    sys: &HarmonicSystem<T>,
    shapes: &[CVec6<T>; 2],
    gravity: &Gravity<T>,
    sensor: &Sensor<T>,
    omega: T,
    h: &[Complex<T>; 2],
) -> Result<T> {
    let delta = T::default_epsilon().powf(c(1.0 / 3.0)) * c::<T>(4.0);
    let mut lo_sys = *sys;
    lo_sys.stiffness *= T::one() - delta;
    let mut hi_sys = *sys;
    hi_sys.stiffness *= T::one() + delta;
    let lo = influence_with(&lo_sys, shapes, gravity, sensor, omega)?;
    let hi = influence_with(&hi_sys, shapes, gravity, sensor, omega)?;
    let mut worst = T::zero();
    for ((&hp, &hip), &lop) in h.iter().zip(hi.iter()).zip(lo.iter()) {
        let a = cabs(hp);
        if !(a > T::zero()) {
            continue;
        }
        let s = cabs(hip - lop) / (a * delta * c::<T>(2.0));
        if s > worst {
            worst = s;
        }
    }
    Ok(worst)
}

/// Streaming complex Givens QR of rows [h₁, h₂ | y]: R upper triangular with real r₁₁, r₂₂ ≥ 0.
#[derive(Clone, Copy, Debug)]
struct Qr2<T: Real> {
    r11: T,
    r12: Complex<T>,
    r22: T,
    z1: Complex<T>,
    z2: Complex<T>,
    /// Σ|residual|² (weighted).
    ss: T,
    /// Σ|y|² (weighted).
    yy: T,
}

/// Rotates (r, a, zr) [r real ≥ 0] against (h, b, y): returns the new r and updates the rest.
#[inline]
fn givens<T: Real>(r: &mut T, h: Complex<T>, pairs: &mut [(&mut Complex<T>, &mut Complex<T>)]) {
    let rho = r.hypot(cabs(h));
    if !(rho > T::zero()) {
        return;
    }
    let cc = *r / rho;
    let s = h / rho;
    for (top, bot) in pairs.iter_mut() {
        let (t, b) = (**top, **bot);
        **top = t * cc + s.conj() * b;
        **bot = b * cc - s * t;
    }
    *r = rho;
}

impl<T: Real> Qr2<T> {
    fn new() -> Self {
        let z = Complex::new(T::zero(), T::zero());
        Qr2 { r11: T::zero(), r12: z, r22: T::zero(), z1: z, z2: z, ss: T::zero(), yy: T::zero() }
    }

    fn add(&mut self, h1: Complex<T>, h2: Complex<T>, y: Complex<T>) {
        let (mut b, mut yy) = (h2, y);
        self.yy += y.norm_sqr();
        let (mut r12, mut z1) = (self.r12, self.z1);
        givens(&mut self.r11, h1, &mut [(&mut r12, &mut b), (&mut z1, &mut yy)]);
        self.r12 = r12;
        self.z1 = z1;
        let mut z2 = self.z2;
        givens(&mut self.r22, b, &mut [(&mut z2, &mut yy)]);
        self.z2 = z2;
        self.ss += yy.norm_sqr();
    }

    /// (σ_max, σ_min) of R: σ_max·σ_min = r₁₁·r₂₂, σ_max² + σ_min² = ‖R‖_F².
    fn singular_values(&self) -> (T, T) {
        let f = self.r11 * self.r11 + self.r12.norm_sqr() + self.r22 * self.r22;
        let d = self.r11 * self.r22;
        let disc = f * f - c::<T>(4.0) * d * d;
        let disc = if disc > T::zero() { disc.sqrt() } else { T::zero() };
        let smax2 = (f + disc) * c::<T>(0.5);
        let smax = if smax2 > T::zero() { smax2.sqrt() } else { T::zero() };
        let smin = if smax > T::zero() { d / smax } else { T::zero() };
        (smax, smin)
    }
}

/// Estimates the static and couple unbalance from measured 1× amplitudes (module docs).
///
/// Errors: `measurements` Missing (empty); `measurements.speed` NonFinite/NonPositive;
/// `measurements.amplitude` NonFinite, or OutOfRange when the amplitudes are so large that the
/// estimate overflows; `measurements.sigma` NonFinite/Negative, or OutOfRange
/// when some but not all σⱼ are 0; `planes` NonFinite, LengthTooLarge beyond ±MAX_LENGTH m, or
/// OutOfRange when y_a = y_b;
/// `max_condition`, `max_sensitivity`, `min_snr`, `max_residual` NonFinite/NonPositive; and the steady-state
/// solver's `Singular` at a measurement speed that hits an undamped resonance exactly.
pub fn estimate_unbalance<T: Real>(
    machine: &Machine<T>,
    measurements: &[Measurement<T>],
    cfg: &EstimateConfig<T>,
) -> Result<UnbalanceEstimate<T>> {
    // --- arguments
    if measurements.is_empty() {
        return Err(arg("measurements", ErrorKind::Missing, 0.0));
    }
    let [ya, yb] = cfg.planes;
    finite_arg("planes", ya)?;
    finite_arg("planes", yb)?;
    for y in [ya, yb] {
        if !(to_f64(y).abs() <= crate::error::MAX_LENGTH) {
            return Err(arg("planes", ErrorKind::LengthTooLarge, to_f64(y)));
        }
    }
    if ya == yb {
        return Err(arg("planes", ErrorKind::OutOfRange, to_f64(ya)));
    }
    positive_arg("max_condition", cfg.max_condition)?;
    positive_arg("max_sensitivity", cfg.max_sensitivity)?;
    positive_arg("min_snr", cfg.min_snr)?;
    positive_arg("max_residual", cfg.max_residual)?;
    let mut n_zero = 0usize;
    for m in measurements {
        positive_arg("measurements.speed", m.speed)?;
        finite_arg("measurements.amplitude", m.amplitude.re)?;
        finite_arg("measurements.amplitude", m.amplitude.im)?;
        non_negative_arg("measurements.sigma", m.sigma)?;
        super::check_finite_vec("measurements.sensor", &m.sensor.point)?;
        super::check_finite_vec("measurements.sensor", &m.sensor.direction)?;
        if m.sigma == T::zero() {
            n_zero += 1;
        }
    }
    let weighted = n_zero == 0;
    if !weighted && n_zero != measurements.len() {
        return Err(arg("measurements.sigma", ErrorKind::OutOfRange, 0.0));
    }

    // --- influence coefficients and the streaming QR
    let sys = HarmonicSystem::new(machine);
    let shapes = [plane_forcing_shape(machine, ya), plane_forcing_shape(machine, yb)];
    let gravity = Gravity::of(machine, cfg.planes, cfg.tilt_correction);
    let mut qr = Qr2::<T>::new();
    let mut worst_sens = T::zero();
    for m in measurements {
        let h = influence_with(&sys, &shapes, &gravity, &m.sensor, m.speed)?;
        let w = if weighted { T::one() / m.sigma } else { T::one() };
        qr.add(h[0] * w, h[1] * w, m.amplitude * w);
        let s = sensitivity(&sys, &shapes, &gravity, &m.sensor, m.speed, &h)?;
        if s > worst_sens {
            worst_sens = s;
        }
    }
    let n = measurements.len();
    let (smax, smin) = qr.singular_values();
    let condition = if smin > T::zero() { smax / smin } else { T::max_value().unwrap_or(smax) };
    let mut flags = Flags { near_resonance: worst_sens > cfg.max_sensitivity, ..Flags::default() };
    let zero = Complex::new(T::zero(), T::zero());
    let half = c::<T>(0.5);
    let mid = (ya + yb) * half;

    // Residual scale s² (per complex measurement).
    let dof = n.saturating_sub(2);
    let s2 = if weighted {
        T::one()
    } else if dof > 0 {
        qr.ss / c::<T>(dof as f64)
    } else {
        flags.uncertainty_unknown = true;
        T::zero()
    };

    let mut ss = qr.ss;
    let (ua, ub, cov) = if condition.is_finite() && condition <= cfg.max_condition && smin > T::zero() {
        // R·u = z, back substitution; Cov = s²·R⁻¹·R⁻ᴴ.
        let u2 = qr.z2 / qr.r22;
        let u1 = (qr.z1 - qr.r12 * u2) / qr.r11;
        // R⁻¹ = [[1/r11, −r12/(r11·r22)], [0, 1/r22]]
        let i11 = Complex::new(T::one() / qr.r11, T::zero());
        let i12 = -qr.r12 / (qr.r11 * qr.r22);
        let i22 = Complex::new(T::one() / qr.r22, T::zero());
        // C = R⁻¹·R⁻ᴴ (Hermitian 2×2): c11, c12, c22
        let c11 = i11.norm_sqr() + i12.norm_sqr();
        let c12 = i12 * i22.conj();
        let c22 = i22.norm_sqr();
        (u1, u2, [Complex::new(c11 * s2, T::zero()), c12 * s2, Complex::new(c22 * s2, T::zero())])
    } else {
        flags.ill_conditioned = true;
        // Static-only fit at the mid-plane: column h = H·v, v = (½, ½); ‖Hv‖² = ‖Rv‖², hᴴy = vᴴRᴴz.
        let rv1 = (Complex::new(qr.r11, T::zero()) + qr.r12) * half;
        let rv2 = Complex::new(qr.r22 * half, T::zero());
        let nn = rv1.norm_sqr() + rv2.norm_sqr();
        if nn > T::zero() {
            let hy = rv1.conj() * qr.z1 + rv2.conj() * qr.z2;
            let s = hy / nn;
            // residual of the one-column fit: ‖y‖² − |hᴴy|²/‖h‖² = ss + ‖z‖² − |hᴴy|²/‖h‖²
            let r = qr.ss + qr.z1.norm_sqr() + qr.z2.norm_sqr() - hy.norm_sqr() / nn;
            ss = if r > T::zero() { r } else { T::zero() };
            // Var(S) = s²/‖h‖²; U_a = U_b = S/2 → each ¼, fully correlated.
            let v = s2 / nn * c::<T>(0.25);
            let vv = Complex::new(v, T::zero());
            (s * half, s * half, [vv, vv, vv])
        } else {
            (zero, zero, [zero; 3])
        }
    };

    // --- static / couple quantities and their uncertainty
    let s = ua + ub;
    let cm = ua * ya + ub * yb;
    let amount = cabs(s);
    let phase = carg(s);
    let (axial, couple) = if amount > T::zero() && !flags.ill_conditioned {
        let ratio = cm / s;
        (ratio.re, Complex::new(T::zero(), ratio.im) * s)
    } else {
        (mid, zero)
    };
    // E|δS|² = c11 + c22 + 2·Re(c12)
    let var_s = cov[0].re + cov[2].re + c::<T>(2.0) * cov[1].re;
    let var_s = if var_s > T::zero() { var_s } else { T::zero() };
    let amount_sigma = (var_s * half).sqrt();
    let phase_sigma = if amount > T::zero() { amount_sigma / amount } else { T::pi() };
    let axial_sigma = if amount > T::zero() && !flags.ill_conditioned {
        // δy = Re(g·δU), g = [y_a − y*, y_b − y*]/S; E|g·δU|² = g·Cov·gᴴ
        let g1 = Complex::new(ya - axial, T::zero()) / s;
        let g2 = Complex::new(yb - axial, T::zero()) / s;
        let v = g1.norm_sqr() * cov[0].re + g2.norm_sqr() * cov[2].re + c::<T>(2.0) * (g1 * cov[1] * g2.conj()).re;
        if v > T::zero() {
            (v * half).sqrt()
        } else {
            T::zero()
        }
    } else {
        (yb - ya).abs() * half
    };
    if !flags.uncertainty_unknown && amount_sigma * cfg.min_snr > amount {
        flags.low_signal = true;
    }
    let relative_residual = if qr.yy > T::zero() { (ss / qr.yy).sqrt() } else { T::zero() };
    let fit_ratio = if weighted && dof > 0 { (ss / c::<T>(dof as f64)).sqrt() } else { T::zero() };
    flags.poor_fit = relative_residual > cfg.max_residual && (!weighted || fit_ratio > c::<T>(MAX_FIT_RATIO));
    // Amplitudes near the top of the floating-point range (|Y|² overflows) leave no finite
    // estimate; that is an error of the measurements, never a NaN result.
    let finite = [amount, phase, axial, amount_sigma, axial_sigma, ua.re, ua.im, ub.re, ub.im]
        .iter()
        .all(|v| v.is_finite());
    if !finite {
        return Err(arg("measurements.amplitude", ErrorKind::OutOfRange, to_f64(amount)));
    }
    Ok(UnbalanceEstimate {
        planes: cfg.planes,
        plane_amounts: [ua, ub],
        amount,
        phase,
        axial,
        couple,
        amount_sigma,
        phase_sigma,
        axial_sigma,
        relative_residual,
        fit_ratio,
        condition,
        sensitivity: worst_sens,
        measurements: n,
        flags,
    })
}

//! Fixed-step structural-dynamics time stepping (no heap, caller's buffers).
//!
//! Integrates the theory manual's equations of motion under a speed [`Profile`]:
//!
//! M q̈ + C(t) q̇ + K(t) q = Q(t),  C(t) = G(ω(t)) + D,  K(t) = A + ω̇(t)·K_ω̇,
//! Q(t) = [`Machine::forcing`](θ(t), ω(t), ω̇(t))  (N, N·m; q in m and rad)
//!
//! with the generalized-α method of Chung & Hulbert (1993), forces averaged between the step ends
//! (so it stays second order with time-varying C, K, Q):
//!
//! - d₁ = d₀ + h·v₀ + h²·((½ − β)·a₀ + β·a₁),  v₁ = v₀ + h·((1 − γ)·a₀ + γ·a₁)
//! - (1 − α_m)·M·a₁ + α_m·M·a₀ + (1 − α_f)·r(t₁; d₁, v₁) + α_f·r(t₀; d₀, v₀) = 0,
//!   r(t; d, v) = C(t)·v + K(t)·d − Q(t)
//!
//! so each step solves one 6×6 system S·a₁ = b with S = (1 − α_m)·M + (1 − α_f)·(γ·h·C₁ + β·h²·K₁).
//! S depends on t only through ω and ω̇; its LU factorization is kept and reused while they do not
//! change (a constant-speed run factors once).
//!
//! - [`Scheme::newmark_average`]: α_m = α_f = 0, β = ¼, γ = ½ (trapezoidal rule): second order,
//!   unconditionally stable, no numerical damping; for a linear undamped unforced system it
//!   conserves E = ½·q̇ᵀMq̇ + ½·qᵀAq to round-off (G is skew and does no work).
//! - [`Scheme::generalized_alpha`]\(ρ∞): α_m = (2ρ∞ − 1)/(ρ∞ + 1), α_f = ρ∞/(ρ∞ + 1),
//!   γ = ½ − α_m + α_f, β = ¼·(1 − α_m + α_f)²: second order, unconditionally stable, spectral
//!   radius ρ∞ at h·ω → ∞ (damps the unresolved high modes; ρ∞ = 1 has none).
//!
//! The global error of both is O(h²) (measured in `rust/tubdrum/tests/transient.rs`) while the
//! profile is smooth over each step. Where ω̇ jumps (the knots of a linear table) a straddling step
//! is first order locally: land a step on the knot ([`Stepper::set_step`]) and call
//! [`Stepper::restart`] there, as the host's `simulate` does. Inside a step, the end t₁ is
//! evaluated with [`Profile::state_left`], the start t₀ with [`Profile::state`].

use crate::error::{ErrorKind, Item, ModelError, Result};
use crate::model::Machine;
use crate::profile::{Profile, SpeedState};
use crate::assembly::{ALPHA, GAMMA};
use crate::{c, Mat6, Real, Vec6};
use nalgebra::{LU, U6};

/// Parameters of the generalized-α family (Newmark average acceleration is α_m = α_f = 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scheme<T> {
    /// α_m: weight of a₀ in the inertia term.
    pub alpha_m: T,
    /// α_f: weight of the step start in the force terms.
    pub alpha_f: T,
    /// Newmark β.
    pub beta: T,
    /// Newmark γ.
    pub gamma: T,
}

impl<T: Real> Scheme<T> {
    /// Newmark average acceleration (trapezoidal rule): β = ¼, γ = ½.
    pub fn newmark_average() -> Self {
        Scheme { alpha_m: T::zero(), alpha_f: T::zero(), beta: c(0.25), gamma: c(0.5) }
    }

    /// Generalized-α with high-frequency spectral radius ρ∞ ∈ [0, 1] (Chung & Hulbert 1993).
    pub fn generalized_alpha(rho_inf: f64) -> Result<Self> {
        if !rho_inf.is_finite() {
            return Err(ModelError::new(Item::Argument, "rho_inf", ErrorKind::NonFinite, rho_inf));
        }
        if !(0.0..=1.0).contains(&rho_inf) {
            return Err(ModelError::new(Item::Argument, "rho_inf", ErrorKind::OutOfRange, rho_inf));
        }
        let am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
        let af = rho_inf / (rho_inf + 1.0);
        let g = 0.5 - am + af;
        let b = 0.25 * (1.0 - am + af) * (1.0 - am + af);
        Ok(Scheme { alpha_m: c(am), alpha_f: c(af), beta: c(b), gamma: c(g) })
    }
}

/// The state at one instant: time (s), q (m, rad), q̇ (m/s, rad/s) and the scheme's acceleration
/// variable a (m/s², rad/s²; the true q̈ for Newmark, an O(h²)-close algorithmic value for α ≠ 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<T: Real> {
    /// t, s.
    pub t: T,
    /// q.
    pub q: Vec6<T>,
    /// q̇.
    pub qdot: Vec6<T>,
    /// a (≈ q̈).
    pub qddot: Vec6<T>,
}

/// One generalized-α step of M q̈ + C(ω) q̇ + K(ω̇) q = Q for one linear machine, given the speed
/// state and the forcing at the step's ends: the kernel behind [`Stepper`] (a planned profile) and
/// the firmware's [`Twin`](crate::firmware::twin::Twin) (a measured speed, its own forcing).
/// Holds the machine's M, A, D (and, about a static equilibrium, G/ω and K_ω̇ as full matrices),
/// the scheme and the step h, and the LU of S, reused while ω and ω̇ do not change. Allocates nothing.
#[derive(Clone, Debug)]
pub struct GenAlphaKernel<T: Real> {
    scheme: Scheme<T>,
    h: T,
    mass: Mat6<T>,
    stiffness: Mat6<T>,
    damping: Mat6<T>,
    polar: T,
    /// About a static equilibrium: G(ω)/ω and K_ω̇ (`None`: the paper model's two entries).
    general: Option<(Mat6<T>, Mat6<T>)>,
    /// S₀ = (1 − α_m)·M + (1 − α_f)·(γh·D + βh²·A), the speed-independent part of S, for the current h.
    base: Mat6<T>,
    cache: Option<(T, T, LU<T, U6, U6>)>,
}

fn singular(field: &'static str) -> ModelError {
    ModelError::new(Item::System, field, ErrorKind::Singular, f64::NAN)
}

fn check_step<T: Real>(h: T) -> Result<()> {
    if !h.is_finite() {
        return Err(ModelError::new(Item::Argument, "step", ErrorKind::NonFinite, f64::NAN));
    }
    if !(h > T::zero()) {
        return Err(ModelError::new(Item::Argument, "step", ErrorKind::NonPositive, f64::NAN));
    }
    Ok(())
}

impl<T: Real> GenAlphaKernel<T> {
    /// The kernel of `machine`'s linear matrices with step h (s, finite and > 0).
    pub fn new(machine: &Machine<T>, scheme: Scheme<T>, h: T) -> Result<Self> {
        check_step(h)?;
        let mut k = GenAlphaKernel {
            scheme,
            h,
            mass: machine.mass_matrix(),
            stiffness: machine.stiffness_matrix(),
            damping: machine.damping_matrix(),
            polar: machine.drum_polar_inertia,
            general: machine.equilibrium.as_ref().map(|eq| (eq.gyroscopic_per_speed, eq.k_omegadot)),
            base: Mat6::zeros(),
            cache: None,
        };
        k.base = k.base_matrix();
        Ok(k)
    }

    fn base_matrix(&self) -> Mat6<T> {
        let Scheme { alpha_m: am, alpha_f: af, beta, gamma } = self.scheme;
        let h = self.h;
        self.mass * (T::one() - am) + (self.damping * (gamma * h) + self.stiffness * (beta * h * h)) * (T::one() - af)
    }

    /// The step, s.
    pub fn step_size(&self) -> T {
        self.h
    }

    /// Changes the step h (s, finite and > 0); the factorization is rebuilt at the next step.
    pub fn set_step(&mut self, h: T) -> Result<()> {
        if !(h.is_finite() && h > T::zero()) {
            return Err(ModelError::new(Item::Argument, "step", ErrorKind::NonPositive, f64::NAN));
        }
        self.h = h;
        self.base = self.base_matrix();
        self.cache = None;
        Ok(())
    }

    /// C·v + K·q = (G(ω) + D)·v + (A + ω̇·K_ω̇)·q, with G and K_ω̇ applied by their entries
    /// (G\[α,γ\] = −J_p·ω, G\[γ,α\] = J_p·ω, K_ω̇\[α,γ\] = −J_p) or, about a static equilibrium, as
    /// full matrices.
    // constant indices ALPHA, GAMMA < 6 on 6-vectors; user data never chooses an index
    #[allow(clippy::indexing_slicing)]
    pub fn apply_ck(&self, omega: T, omegadot: T, v: &Vec6<T>, q: &Vec6<T>) -> Vec6<T> {
        if let Some((g1, kod)) = &self.general {
            return self.damping * v + self.stiffness * q + g1 * (v * omega) + kod * (q * omegadot);
        }
        let mut r = self.damping * v + self.stiffness * q;
        let jw = self.polar * omega;
        r[ALPHA] -= jw * v[GAMMA] + self.polar * omegadot * q[GAMMA];
        r[GAMMA] += jw * v[ALPHA];
        r
    }

    /// r(q, q̇) = C·q̇ + K·q − Q at the speed state `s` with the forcing `force` there.
    pub fn residual(&self, s: &SpeedState<T>, force: &Vec6<T>, q: &Vec6<T>, qdot: &Vec6<T>) -> Vec6<T> {
        self.apply_ck(s.omega, s.omegadot, qdot, q) - force
    }

    /// The state at t₀ with q, q̇ given and q̈ from the equations of motion: M·q̈ = −r(q, q̇).
    pub fn initial_state(&self, t0: T, s: &SpeedState<T>, force: &Vec6<T>, q: Vec6<T>, qdot: Vec6<T>) -> Result<State<T>> {
        let r = self.residual(s, force, &q, &qdot);
        let a = LU::new(self.mass).solve(&(-r)).ok_or(singular("mass_matrix"))?;
        Ok(State { t: t0, q, qdot, qddot: a })
    }

    /// Advances `s` to time `t1` = s.t + h, where the drum is at `end` and the forcing is
    /// `force_end`. `start` gives the speed state and forcing at s.t; it is called only when
    /// α_f ≠ 0 (the scheme weighs the step start's forces).
    ///
    /// Errors: `effective_matrix` Singular; `state` NonFinite (diverged).
    pub fn step_with<F>(&mut self, s: &mut State<T>, t1: T, end: &SpeedState<T>, force_end: &Vec6<T>, start: F) -> Result<()>
    where
        F: FnOnce() -> (SpeedState<T>, Vec6<T>),
    {
        let Scheme { alpha_m: am, alpha_f: af, beta, gamma } = self.scheme;
        let h = self.h;
        let one = T::one();
        // predictors: d₁ = d̃ + βh²·a₁, v₁ = ṽ + γh·a₁
        let dt = s.q + s.qdot * h + s.qddot * (h * h * (c::<T>(0.5) - beta));
        let vt = s.qdot + s.qddot * (h * (one - gamma));
        let mut b = -(self.mass * s.qddot) * am - (self.apply_ck(end.omega, end.omegadot, &vt, &dt) - force_end) * (one - af);
        if af != T::zero() {
            let (s0, f0) = start();
            b -= self.residual(&s0, &f0, &s.q, &s.qdot) * af;
        }
        let reuse = matches!(&self.cache, Some((w, wd, _)) if *w == end.omega && *wd == end.omegadot);
        if !reuse {
            // S = S₀ + (1 − α_f)·(γh·G(ω) + βh²·ω̇·K_ω̇): two entries, or full matrices
            let jp = self.polar * (one - af);
            // constant indices ALPHA, GAMMA < 6 on a 6×6 matrix; user data never chooses an index
            #[allow(clippy::indexing_slicing)]
            let sm = if let Some((g1, kod)) = &self.general {
                self.base + (g1 * (gamma * h * end.omega) + kod * (beta * h * h * end.omegadot)) * (one - af)
            } else {
                let mut sm = self.base;
                sm[(ALPHA, GAMMA)] -= jp * (gamma * h * end.omega + beta * h * h * end.omegadot);
                sm[(GAMMA, ALPHA)] += jp * gamma * h * end.omega;
                sm
            };
            self.cache = Some((end.omega, end.omegadot, LU::new(sm)));
        }
        let a1 = match &self.cache {
            Some((_, _, lu)) => lu.solve(&b).ok_or(singular("effective_matrix"))?,
            None => return Err(singular("effective_matrix")),
        };
        s.q = dt + a1 * (beta * h * h);
        s.qdot = vt + a1 * (gamma * h);
        s.qddot = a1;
        s.t = t1;
        for v in s.q.iter().chain(s.qdot.iter()) {
            if !v.is_finite() {
                return Err(ModelError::new(Item::System, "state", ErrorKind::NonFinite, f64::NAN));
            }
        }
        Ok(())
    }

    /// T + V = ½·q̇ᵀ·M·q̇ + ½·qᵀ·A·q, J.
    pub fn energy(&self, s: &State<T>) -> T {
        let half = c::<T>(0.5);
        (s.qdot.dot(&(self.mass * s.qdot)) + s.q.dot(&(self.stiffness * s.q))) * half
    }
}

/// A fixed-step integrator of one machine under one profile. Holds references, allocates nothing.
#[derive(Clone, Debug)]
pub struct Stepper<'a, T: Real> {
    machine: &'a Machine<T>,
    profile: &'a Profile<T>,
    kernel: GenAlphaKernel<T>,
    /// (t₀, k, t_k): the step count since t₀ and the last time produced, so that t_k = t₀ + k·h is
    /// computed without accumulating s.t + h (which drifts by ~k·ε·t in f32 over long runs).
    clock: (T, u64, T),
}

impl<'a, T: Real> Stepper<'a, T> {
    /// A stepper with step h (s, finite and > 0).
    pub fn new(machine: &'a Machine<T>, profile: &'a Profile<T>, scheme: Scheme<T>, h: T) -> Result<Self> {
        Ok(Stepper { machine, profile, kernel: GenAlphaKernel::new(machine, scheme, h)?, clock: (T::zero(), 0, c::<T>(f64::NAN)) })
    }

    /// The step, s.
    pub fn step_size(&self) -> T {
        self.kernel.h
    }

    /// The speed state at t (right limit) and the forcing there.
    fn at(&self, t: T) -> (SpeedState<T>, Vec6<T>) {
        let s = self.profile.state(t);
        (s, self.machine.forcing(s.theta, s.omega, s.omegadot))
    }

    /// The state at t₀ with q, q̇ given and q̈ from the equations of motion: M·q̈ = −r(t₀; q, q̇).
    pub fn initial_state(&self, t0: T, q: Vec6<T>, qdot: Vec6<T>) -> Result<State<T>> {
        let (s, f) = self.at(t0);
        self.kernel.initial_state(t0, &s, &f, q, qdot)
    }

    /// Advances `s` by one step h.
    pub fn step(&mut self, s: &mut State<T>) -> Result<()> {
        let h = self.kernel.h;
        // a step that ends a rounding error off a knot ends on it
        let tol = T::default_epsilon() * c::<T>(64.0) * (s.t.abs() + h);
        // t₁ = t₀ + (k+1)·h while the caller keeps stepping the state this stepper produced
        let (t0, k) = if s.t == self.clock.2 { (self.clock.0, self.clock.1 + 1) } else { (s.t, 1) };
        let t1 = self.profile.snap_to_knot(t0 + h * c::<T>(k as f64), tol);
        self.clock = if t1 == t0 + h * c::<T>(k as f64) { (t0, k, t1) } else { (t1, 0, t1) };
        // the step's own segment at t₁ (left limit), so a step ending on a knot keeps its ω̇
        let sp = self.profile.state_left(t1);
        let q1 = self.machine.forcing(sp.theta, sp.omega, sp.omegadot);
        let t_start = s.t;
        let (machine, profile) = (self.machine, self.profile);
        self.kernel.step_with(s, t1, &sp, &q1, || {
            let s0 = profile.state(t_start);
            (s0, machine.forcing(s0.theta, s0.omega, s0.omegadot))
        })
    }

    /// Changes the step h (s, finite and > 0); the factorization is rebuilt at the next step.
    pub fn set_step(&mut self, h: T) -> Result<()> {
        self.kernel.set_step(h)?;
        self.clock = (T::zero(), 0, c::<T>(f64::NAN));
        Ok(())
    }

    /// Restarts the acceleration at a knot of the profile where ω̇ jumps: a = M⁻¹·(−r(t⁺; q, q̇)),
    /// the right limit. Stepping onto the knot and calling this keeps second order across it
    /// (a step that straddles a kink is only first order locally).
    pub fn restart(&self, s: &mut State<T>) -> Result<()> {
        *s = self.initial_state(s.t, s.q, s.qdot)?;
        Ok(())
    }

    /// Advances `s` by `out.len()` steps, storing the state after each step in `out` (the caller's buffer).
    pub fn run(&mut self, s: &mut State<T>, out: &mut [State<T>]) -> Result<()> {
        for slot in out.iter_mut() {
            self.step(s)?;
            *slot = *s;
        }
        Ok(())
    }

    /// T + V = ½·q̇ᵀ·M·q̇ + ½·qᵀ·A·q, J.
    pub fn energy(&self, s: &State<T>) -> T {
        self.kernel.energy(s)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn generalized_alpha_parameters() {
        let s = Scheme::<f64>::generalized_alpha(1.0).unwrap();
        assert!((s.alpha_m - 0.5).abs() < 1e-15 && (s.alpha_f - 0.5).abs() < 1e-15);
        assert!((s.gamma - 0.5).abs() < 1e-15 && (s.beta - 0.25).abs() < 1e-15);
        assert!(Scheme::<f64>::generalized_alpha(1.5).is_err());
        assert!(Scheme::<f64>::generalized_alpha(f64::NAN).is_err());
    }
}

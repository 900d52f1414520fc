//! Fixed-step generalized-α for the exact large-motion model (no heap, no allocation): what a
//! firmware's nonlinear twin steps.
//!
//! The model is the second-order ODE q̈ = f(t, q, q̇) of [`acceleration`](crate::large_motion::acceleration) (q the pose from the
//! drawn configuration, m and rad; f in m/s² and rad/s²) under a speed [`Profile`]. The scheme is
//! the generalized-α method in the form Arnold & Brüls (2007, "Convergence of the generalized-α
//! scheme for constrained mechanical systems", Multibody Syst. Dyn. 18, eqs. (7)–(8) without
//! constraints) give for nonlinear systems: the true acceleration q̈ₙ = f(tₙ, qₙ, q̇ₙ) is
//! evaluated at the step ends and an algorithmic acceleration aₙ carries the α-weighting,
//!
//! - q₁ = q₀ + h·q̇₀ + h²·((½ − β)·a₀ + β·a₁)
//! - q̇₁ = q̇₀ + h·((1 − γ)·a₀ + γ·a₁)
//! - (1 − α_m)·a₁ + α_m·a₀ = (1 − α_f)·f(t₁, q₁, q̇₁) + α_f·f(t₀, q₀, q̇₀)
//!
//! with the [`Scheme`] parameters of the linear [`Stepper`](crate::stepper::Stepper) (Chung &
//! Hulbert 1993; Newmark average acceleration is α_m = α_f = 0). For f = M⁻¹·(Q − C·q̇ − K·q)
//! this is exactly the linear stepper's equation multiplied by M⁻¹, so both produce the same
//! states for a linear model. It is second order in q and q̇ for γ = ½ − α_m + α_f (which
//! [`Scheme::generalized_alpha`] and [`Scheme::newmark_average`] satisfy), starting from
//! a₀ = f(t₀, q₀, q̇₀): then aₙ = q̈(tₙ + (α_m − α_f)·h) + O(h²) (Arnold & Brüls, Theorem 2).
//! With α_m = α_f (ρ∞ = 1) and that start the residual equation gives aₙ = q̈ₙ at every step: the
//! scheme is then Newmark's average acceleration. Measured (`tests/nonlinear_stepper.rs`): error
//! ratio 4.00 per halved step against RK4 on the hanging machine; for a tiny unbalance the same
//! states as the linear stepper about q_s up to O(amplitude²); the Jacobi integral bounded (3e-4
//! of the dynamic energy at 64 steps per period, no drift) with ρ∞ = 1.
//!
//! **Newton.** The unknown is a₁. The residual
//! R(a₁) = (1 − α_m)·a₁ + α_m·a₀ − (1 − α_f)·f(t₁, q₁(a₁), q̇₁(a₁)) − α_f·f₀ has the iteration matrix
//!
//! J = (1 − α_m)·I − (1 − α_f)·(β·h²·∂f/∂q + γ·h·∂f/∂q̇),
//!
//! whose columns β·h²·∂f/∂q_j + γ·h·∂f/∂q̇_j = ∂f/∂a₁,j are formed by central differences of f
//! along the step's own direction (q by β·h²·δ_j, q̇ by γ·h·δ_j together: 12 evaluations), δ_j
//! chosen so that the pose moves by ε^{1/3}·(|q_j| + L_j), L_j the machine's size (the farthest
//! element attachment, at least 0.1 m) for x, y, z and 1 rad for α, β, γ. J is formed at the
//! predictor a₁ = a₀ once per step, LU-factored, and reused by every iteration of that step
//! (modified Newton); only when an iteration shrinks the correction by less than 4 (a step
//! far longer than the motion's periods, where the predictor's J is far from the end's) is J
//! re-formed at the current iterate, at most [`MAX_REFRESHES`] times a step. The iteration stops when the correction is small,
//! |Δa|∞ ≤ tol·(|a₁|∞ + |f₁|∞ + a_s), with tol = max(1e-10, 100·ε) (1e-10 in f64, 1.2e-5 in f32)
//! and a_s = g + Σ|f₀ᵢ|/m the acceleration scale of the static loads that cancel inside f (plus,
//! with friction dampers, Σ(F_f + k_m·0.1 mm)/m: a stiff mount's force on the rounding of
//! positions is a noise floor of f); after
//! [`MAX_ITERATIONS`] iterations, or a growing correction, it is [`ErrorKind::NoConvergence`].
//! After the last correction the stored q̈₁ is the one the residual equation gives,
//! ((1 − α_m)·a₁ + α_m·a₀ − α_f·f₀)/(1 − α_f), which is f(t₁, q₁, q̇₁) to the tolerance (the
//! Newton-linearised value at the final a₁, without one more evaluation).
//!
//! **Friction sliders and stops** ([`crate::friction`]). A friction damper's slider is an internal
//! state carried in [`NonlinearState::sliders`]. Every evaluation of f at the step's end
//! return-maps each slider from its value at the step's start to the end's elongation, so the
//! residual is the backward-Euler return mapping inside generalized-α; once the step converges
//! the sliders are committed at the end state. End stops enter f as forces of the state. Newton
//! works on a smooth problem: the branches (stick or slip ±, a stop pushing or not) are frozen at
//! the predictor's return mapping and checked at the converged end state, and the step is solved
//! again on the end state's branches until they agree (an active-set iteration, see
//! [`NonlinearStepper::step`]); the finite-difference iteration matrix is then the branch's
//! consistent tangent (k_m sticking, 0 slipping).
//!
//! **Profile knots.** As for the linear stepper: the step's end is evaluated with
//! [`Profile::state_left`], a step that ends within rounding of a knot ends on it, the time is
//! t₀ + k·h from a step count (no drift in f32), and a caller lands a step on each knot where ω̇
//! jumps ([`NonlinearStepper::set_step`]) and calls [`NonlinearStepper::restart`] there (a
//! straddling step is first order locally).

use crate::error::{ErrorKind, Item, ModelError, Result};
use crate::friction::{ContactForces, Contacts, Modes, Sliders};
use crate::large_motion::{acceleration_with, Drive};
use crate::model::MAX_DAMPERS;
use crate::model::Machine;
use crate::profile::{Profile, SpeedState};
use crate::stepper::Scheme;
use crate::{c, Mat6, Real, Vec6};
use nalgebra::{LU, U6};

/// Most Newton iterations per step.
pub const MAX_ITERATIONS: u32 = 25;
/// Most re-formations of the iteration matrix within one step (module docs).
pub const MAX_REFRESHES: u32 = 3;
/// Most solves of one step on successive contact branches ([`NonlinearStepper::step`]).
pub const MAX_BRANCH_PASSES: u32 = 8;

/// The state at one instant of a nonlinear run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NonlinearState<T: Real> {
    /// t, s.
    pub t: T,
    /// The pose q from the drawn configuration, m and rad.
    pub q: Vec6<T>,
    /// q̇, m/s and rad/s.
    pub qdot: Vec6<T>,
    /// The algorithmic acceleration a (m/s², rad/s²): q̈ for Newmark, q̈(t + (α_m − α_f)·h) + O(h²) otherwise.
    pub a: Vec6<T>,
    /// q̈ = f(t, q, q̇) of the exact model (to the Newton tolerance), m/s² and rad/s².
    pub qddot: Vec6<T>,
    /// Each damper's friction slider s, m (0 for viscous dampers; relaxed at the static equilibrium).
    pub sliders: Sliders<T>,
}

/// A fixed-step generalized-α integrator of the exact model of one machine under one profile.
/// Holds references, allocates nothing.
#[derive(Clone, Debug)]
pub struct NonlinearStepper<'a, T: Real> {
    machine: &'a Machine<T>,
    profile: &'a Profile<T>,
    contacts: Contacts<T>,
    scheme: Scheme<T>,
    h: T,
    tol: T,
    /// L_j: the length scale of each coordinate's finite-difference step (m for x, y, z; rad).
    scale: Vec6<T>,
    /// a_s: the acceleration scale of the static loads, m/s².
    accel_scale: T,
    /// Evaluations of f so far.
    evaluations: u64,
    /// Newton iterations of the last step.
    iterations: u32,
    /// Re-formations of J inside steps so far.
    refreshes: u64,
    /// (t₀, k, t_k) as in the linear stepper: t_k = t₀ + k·h without accumulating rounding.
    clock: (T, u64, T),
}

fn drive<T: Real>(s: &SpeedState<T>) -> Drive<T> {
    Drive { theta: s.theta, omega: s.omega, omegadot: s.omegadot }
}

fn no_convergence() -> ModelError {
    ModelError::new(Item::System, "nonlinear step", ErrorKind::NoConvergence, f64::NAN)
}

impl<'a, T: Real> NonlinearStepper<'a, T> {
    /// A stepper with step h (s, finite and > 0). The machine must satisfy
    /// [`require_large_motion`](crate::large_motion::require_large_motion) for the run to mean
    /// the large-motion model (the host checks it).
    pub fn new(machine: &'a Machine<T>, profile: &'a Profile<T>, scheme: Scheme<T>, h: T) -> Result<Self> {
        if !h.is_finite() {
            return Err(ModelError::new(Item::Argument, "step", ErrorKind::NonFinite, f64::NAN));
        }
        if !(h > T::zero()) {
            return Err(ModelError::new(Item::Argument, "step", ErrorKind::NonPositive, f64::NAN));
        }
        let mut size: T = c(0.1);
        let mut preload = T::zero();
        for e in machine.springs() {
            size = size.max(e.attach.norm());
            preload += e.preload.abs();
        }
        for e in machine.dampers() {
            size = size.max(e.attach.norm());
        }
        let one = T::one();
        let scale = Vec6::new(size, size, size, one, one, one);
        // the friction mounts: their stiffness times the rounding of positions is a noise floor of
        // f, so each counts with its force at 0.1 mm (and its slider with F_f); stops do not count
        // (a stop out of reach then changes no bit of a run)
        let mut contact_force = T::zero();
        let tenth_mm: T = c(1.0e-4);
        for e in machine.dampers() {
            if let Some(fr) = e.friction {
                let law = crate::friction::Jenkins::new(&fr);
                contact_force += fr.force + law.stiffness * tenth_mm;
            }
        }
        let accel_scale = machine.gravity + (preload + contact_force) / machine.total_mass();
        let tol = c::<T>(1e-10).max(T::default_epsilon() * c(100.0));
        let q_s = machine.equilibrium.map(|e| e.pose).unwrap_or_else(Vec6::zeros);
        Ok(NonlinearStepper {
            machine,
            profile,
            contacts: Contacts::new(machine, &q_s),
            scheme,
            h,
            tol,
            scale,
            accel_scale,
            evaluations: 0,
            iterations: 0,
            refreshes: 0,
            clock: (T::zero(), 0, c::<T>(f64::NAN)),
        })
    }

    /// The step, s.
    pub fn step_size(&self) -> T {
        self.h
    }

    /// The Newton tolerance (relative, module docs).
    pub fn tolerance(&self) -> T {
        self.tol
    }

    /// Sets the Newton tolerance (relative; finite and > 0).
    pub fn set_tolerance(&mut self, tol: T) -> Result<()> {
        if !(tol.is_finite() && tol > T::zero()) {
            return Err(ModelError::new(Item::Argument, "tolerance", ErrorKind::NonPositive, f64::NAN));
        }
        self.tol = tol;
        Ok(())
    }

    /// Evaluations of f = [`acceleration`](crate::large_motion::acceleration) so far (Jacobians included).
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Re-formations of the iteration matrix inside steps so far (0 while steps resolve the motion).
    pub fn refreshes(&self) -> u64 {
        self.refreshes
    }

    /// Newton iterations of the last step.
    pub fn last_iterations(&self) -> u32 {
        self.iterations
    }

    /// The friction dampers' laws and reference lengths, and the stops.
    pub fn contacts(&self) -> &Contacts<T> {
        &self.contacts
    }

    /// The sliders', stops' and dampers' forces at a state, sliders return-mapped from `sliders`.
    pub fn contact_forces(&self, q: &Vec6<T>, v: &Vec6<T>, sliders: &Sliders<T>) -> ContactForces<T> {
        self.contacts.evaluate(self.machine, q, v, sliders)
    }

    fn f(&mut self, s: &SpeedState<T>, q: &Vec6<T>, v: &Vec6<T>, sliders: &Sliders<T>, modes: Option<&Modes>) -> Result<Vec6<T>> {
        self.evaluations += 1;
        let extra = if self.contacts.any() {
            self.contacts.evaluate_on(self.machine, q, v, sliders, modes).wrench
        } else {
            (crate::Vec3::zeros(), crate::Vec3::zeros())
        };
        let a = acceleration_with(self.machine, q, v, &drive(s), &extra)?;
        if a.iter().all(|x| x.is_finite()) {
            Ok(a)
        } else {
            Err(ModelError::new(Item::System, "acceleration", ErrorKind::NonFinite, f64::NAN))
        }
    }

    /// The state at t₀ with pose q and rate q̇ given, every slider relaxed at the static
    /// equilibrium (s = 0, then return-mapped to q), and a = q̈ = f(t₀⁺, q, q̇).
    pub fn initial_state(&mut self, t0: T, q: Vec6<T>, qdot: Vec6<T>) -> Result<NonlinearState<T>> {
        self.initial_state_with(t0, q, qdot, &[T::zero(); MAX_DAMPERS])
    }

    /// [`initial_state`](Self::initial_state) with the sliders given (m), return-mapped to q.
    pub fn initial_state_with(&mut self, t0: T, q: Vec6<T>, qdot: Vec6<T>, sliders: &Sliders<T>) -> Result<NonlinearState<T>> {
        let s = self.profile.state(t0);
        let sliders = self.contacts.evaluate(self.machine, &q, &qdot, sliders).sliders;
        let a = self.f(&s, &q, &qdot, &sliders, None)?;
        Ok(NonlinearState { t: t0, q, qdot, a, qddot: a, sliders })
    }

    /// Restarts at a knot of the profile where ω̇ jumps: a = q̈ = f(t⁺, q, q̇), the right limit.
    pub fn restart(&mut self, s: &mut NonlinearState<T>) -> Result<()> {
        let sliders = s.sliders;
        *s = self.initial_state_with(s.t, s.q, s.qdot, &sliders)?;
        Ok(())
    }

    /// Changes the step h (s, finite and > 0).
    pub fn set_step(&mut self, h: T) -> Result<()> {
        if !(h.is_finite() && h > T::zero()) {
            return Err(ModelError::new(Item::Argument, "step", ErrorKind::NonPositive, f64::NAN));
        }
        self.h = h;
        self.clock = (T::zero(), 0, c::<T>(f64::NAN));
        Ok(())
    }

    /// J = (1 − α_m)·I − (1 − α_f)·∂f/∂a₁ at the end state (q₁, q̇₁) of acceleration a₁, by
    /// central differences along each a₁,j (module docs).
    fn iteration_matrix(
        &mut self,
        sp: &SpeedState<T>,
        q1: &Vec6<T>,
        v1: &Vec6<T>,
        sl: &Sliders<T>,
        modes: Option<&Modes>,
    ) -> Result<Mat6<T>> {
        let Scheme { alpha_m: am, alpha_f: af, beta, gamma } = self.scheme;
        let h = self.h;
        let one = T::one();
        let cbrt_eps = T::default_epsilon().powf(c(1.0 / 3.0));
        let bh2 = beta * h * h;
        let gh = gamma * h;
        let mut jac = Mat6::identity() * (one - am);
        for j in 0..6 {
            let (qj, vj, lj) = match (q1.get(j), v1.get(j), self.scale.get(j)) {
                (Some(&a), Some(&v), Some(&b)) => (a, v, b),
                _ => continue,
            };
            // the pose moves by δq = ε^{1/3}(|q_j| + L_j) = βh²·δa; with β = 0 (explicit in q) the
            // rate alone, by ε^{1/3}(|q̇_j| + L_j/h) = γh·δa
            let da = if bh2 > T::zero() {
                cbrt_eps * (qj.abs() + lj) / bh2
            } else if gh > T::zero() {
                cbrt_eps * (vj.abs() + lj / h) / gh
            } else {
                continue;
            };
            let e = Vec6::ith(j, one);
            let fp = self.f(sp, &(q1 + e * (bh2 * da)), &(v1 + e * (gh * da)), sl, modes)?;
            let fm = self.f(sp, &(q1 - e * (bh2 * da)), &(v1 - e * (gh * da)), sl, modes)?;
            let col = (fp - fm) / (da * c::<T>(2.0));
            jac.column_mut(j).axpy(-(one - af), &col, one);
        }
        Ok(jac)
    }

    /// Advances `s` by one step h.
    ///
    /// With friction sliders or stops the branches (stick/slip, pushing/released) are frozen at
    /// the predictor's return mapping, the smooth problem is solved by Newton, and the branches
    /// are checked against the return mapping at the end state; on a mismatch the step is solved
    /// again on the end state's branches, at most [`MAX_BRANCH_PASSES`] times (then the last
    /// branches stand: the mapped force is continuous across a switch, so they differ from the
    /// consistent ones only where the switch falls within the Newton tolerance).
    pub fn step(&mut self, s: &mut NonlinearState<T>) -> Result<()> {
        let Scheme { alpha_m: _, alpha_f: _, beta, gamma } = self.scheme;
        let h = self.h;
        let one = T::one();
        // the clock: as the linear stepper (a step ending a rounding error off a knot ends on it)
        let tol_t = T::default_epsilon() * c::<T>(64.0) * (s.t.abs() + h);
        let (t0, k) = if s.t == self.clock.2 { (self.clock.0, self.clock.1 + 1) } else { (s.t, 1) };
        let t1 = self.profile.snap_to_knot(t0 + h * c::<T>(k as f64), tol_t);
        let clock = if t1 == t0 + h * c::<T>(k as f64) { (t0, k, t1) } else { (t1, 0, t1) };
        let sp = self.profile.state_left(t1);
        // predictors: q₁ = q̃ + βh²·a₁, q̇₁ = ṽ + γh·a₁
        let qt = s.q + s.qdot * h + s.a * (h * h * (c::<T>(0.5) - beta));
        let vt = s.qdot + s.a * (h * (one - gamma));
        let sl = s.sliders;
        let mut a1 = s.a;
        if self.contacts.any() {
            let (q1, v1) = (qt + a1 * (beta * h * h), vt + a1 * (gamma * h));
            let mut modes = self.contacts.evaluate(self.machine, &q1, &v1, &sl).modes;
            for _ in 0..MAX_BRANCH_PASSES {
                a1 = self.solve(s, &sp, &qt, &vt, s.a, &sl, Some(&modes))?;
                let (q1, v1) = (qt + a1 * (beta * h * h), vt + a1 * (gamma * h));
                let now = self.contacts.evaluate(self.machine, &q1, &v1, &sl).modes;
                if now == modes {
                    break;
                }
                modes = now;
            }
        } else {
            a1 = self.solve(s, &sp, &qt, &vt, a1, &sl, None)?;
        }
        let Scheme { alpha_m: am, alpha_f: af, .. } = self.scheme;
        s.q = qt + a1 * (beta * h * h);
        s.qdot = vt + a1 * (gamma * h);
        s.qddot = (a1 * (one - am) + s.a * am - s.qddot * af) / (one - af);
        s.a = a1;
        s.t = t1;
        if self.contacts.any() {
            s.sliders = self.contacts.evaluate(self.machine, &s.q, &s.qdot, &sl).sliders;
        }
        self.clock = clock;
        for v in s.q.iter().chain(s.qdot.iter()) {
            if !v.is_finite() {
                return Err(ModelError::new(Item::System, "state", ErrorKind::NonFinite, f64::NAN));
            }
        }
        Ok(())
    }

    /// Modified Newton on the residual for a₁ (module docs), from `a1` on, with the contact
    /// branches `modes` frozen (or return-mapped when `None`).
    #[allow(clippy::too_many_arguments)]
    fn solve(
        &mut self,
        s: &NonlinearState<T>,
        sp: &SpeedState<T>,
        qt: &Vec6<T>,
        vt: &Vec6<T>,
        a1: Vec6<T>,
        sl: &Sliders<T>,
        modes: Option<&Modes>,
    ) -> Result<Vec6<T>> {
        let Scheme { alpha_m: am, alpha_f: af, beta, gamma } = self.scheme;
        let h = self.h;
        let one = T::one();
        let known = s.a * am - s.qddot * af;
        let mut a1 = a1;
        let jac = self.iteration_matrix(sp, &(qt + a1 * (beta * h * h)), &(vt + a1 * (gamma * h)), sl, modes)?;
        let mut lu: LU<T, U6, U6> = LU::new(jac);
        let mut last = T::max_value().unwrap_or(one);
        let mut refreshes = 0u32;
        self.iterations = 0;
        for _ in 0..MAX_ITERATIONS {
            self.iterations += 1;
            let q1 = qt + a1 * (beta * h * h);
            let v1 = vt + a1 * (gamma * h);
            let f1 = self.f(sp, &q1, &v1, sl, modes)?;
            let r = a1 * (one - am) + known - f1 * (one - af);
            let da = lu.solve(&(-r)).ok_or(ModelError::new(Item::System, "iteration_matrix", ErrorKind::Singular, f64::NAN))?;
            a1 += da;
            let size = da.amax();
            if !size.is_finite() {
                return Err(no_convergence());
            }
            if size <= self.tol * (a1.amax() + f1.amax() + self.accel_scale) {
                return Ok(a1);
            }
            // modified Newton contracts linearly, by the mismatch of J; a slow (or growing)
            // correction re-forms J at the current iterate, a few times at most
            if size > last * c::<T>(0.25) {
                if refreshes < MAX_REFRESHES {
                    refreshes += 1;
                    self.refreshes += 1;
                    let jac = self.iteration_matrix(sp, &(qt + a1 * (beta * h * h)), &(vt + a1 * (gamma * h)), sl, modes)?;
                    lu = LU::new(jac);
                } else if size >= last {
                    return Err(no_convergence());
                }
            }
            last = size;
        }
        Err(no_convergence())
    }

    /// Advances `s` by `out.len()` steps, storing the state after each step in `out` (the caller's buffer).
    pub fn run(&mut self, s: &mut NonlinearState<T>, out: &mut [NonlinearState<T>]) -> Result<()> {
        for slot in out.iter_mut() {
            self.step(s)?;
            *slot = *s;
        }
        Ok(())
    }
}

//! The fixed-step model as a digital twin in a control loop (docs/theory.md, "Equations of motion").
//!
//! M q̈ + (G(ω) + D) q̇ + (A + ω̇·K_ω̇) q = Q(t),
//! Q = Re(F₁·e^{iθ}·(ω² − i·ω̇)) + [0, 0, 0, 0, −J_p·ω̇, 0]
//!
//! where F₁ = Σₖ Uₖ·e^{iφₖ}·[1, 0, i; pₖ × (1, 0, i)] is the forcing shape
//! ([`Machine::forcing_shape`], or an estimate's
//! [`forcing_shape`](super::estimate::UnbalanceEstimate::forcing_shape)). This is the theory manual's
//! Q = Σ [fₖ; pₖ × fₖ] written with complex amplitudes: Re(e^{iθₖ}·(1, 0, i)) = (cos θₖ, 0, −sin θₖ)
//! and Re(−i·e^{iθₖ}·(1, 0, i)) = (sin θₖ, 0, cos θₖ).
//!
//! The time scheme is the core stepper's generalized-α ([`crate::stepper`], same [`Scheme`] and
//! [`State`]), but the speed is not a planned [`Profile`]: each step is given the drum's measured
//! (θ, ω, ω̇) at its end, as a controller's speed loop provides it. Fed with a profile's states it
//! reproduces [`crate::stepper::Stepper`] (`rust/tubdrum-core/tests/firmware_twin.rs`).
//! The effective matrix S = (1 − α_m)·M + (1 − α_f)·(γh·C + βh²·K) is refactored only when ω or
//! ω̇ change; a constant-speed dwell factors once.
//!
//! Cost per step, measured with `cargo bench -p tubdrum-benches --bench firmware` on the shared
//! x86-64 development host (criterion medians; a Cortex-M4F at 168 MHz will be of order 50–100×
//! slower per flop): constant speed (LU reused) 0.32 µs in f32, 0.23 µs in f64; a ramp (the 6×6
//! LU refactored every step) 0.65 µs in f32, 0.61 µs in f64. The work is a few 6×6
//! matrix–vector products (≈ 250 flops), plus ≈ 150 flops for the LU when ω or ω̇ changed.
//!
//! In `f32`, pass θ wrapped to [0, 2π) and compute t from a step counter: accumulating t or θ
//! in f32 loses ≈ ε·t per step, which becomes a phase error ω·δt over a long run.

use super::{arg, finite_arg, positive_arg, to_f64};
use crate::error::{ErrorKind, Result};
use crate::profile::{Profile, SpeedState};
use crate::stepper::{GenAlphaKernel, Scheme, State};
use crate::{c, CVec6, Machine, Real, Vec3, Vec6};
use nalgebra::Matrix3x6;

/// Most steps [`ramp_peak`] takes (a guard against a run that would not end in firmware).
pub const MAX_STEPS: u64 = 100_000_000;

/// A digital twin of one machine and one unbalance (forcing shape). Allocates nothing.
#[derive(Clone, Debug)]
pub struct Twin<T: Real> {
    /// The core stepper's generalized-α step (the same code as [`crate::stepper::Stepper`]).
    kernel: GenAlphaKernel<T>,
    polar_inertia: T,
    shape: CVec6<T>,
    /// The speed state at the start of the current step.
    last: SpeedState<T>,
    /// About a static equilibrium (gravity, preload): the drive reaction per unit ω̇,
    /// W·[0, 0, 0, 0, −J_p, 0] (`None`: the paper model's −J_p on β).
    drive: Option<Vec6<T>>,
}

fn check_speed<T: Real>(s: &SpeedState<T>) -> Result<()> {
    finite_arg("speed.theta", s.theta)?;
    finite_arg("speed.omega", s.omega)?;
    finite_arg("speed.omegadot", s.omegadot)?;
    Ok(())
}

/// The twin's forcing (see [`Twin::forcing`]) from its parts, so a step can evaluate the start's
/// forcing lazily while the kernel is borrowed.
// constant index 4 (β) on a 6-vector; user data never chooses an index
#[allow(clippy::indexing_slicing)]
fn forcing_of<T: Real>(shape: &CVec6<T>, drive: Option<&Vec6<T>>, polar_inertia: T, s: &SpeedState<T>) -> Vec6<T> {
    let (sn, cs) = (s.theta.sin(), s.theta.cos());
    let w2 = s.omega * s.omega;
    // e^{iθ}·(ω² − iω̇) = (cosθ·ω² + sinθ·ω̇) + i(sinθ·ω² − cosθ·ω̇)
    let (pr, pi) = (cs * w2 + sn * s.omegadot, sn * w2 - cs * s.omegadot);
    let mut q = Vec6::zeros();
    for (qk, fk) in q.iter_mut().zip(shape.iter()) {
        *qk = fk.re * pr - fk.im * pi;
    }
    if let Some(drive) = drive {
        return q + drive * s.omegadot;
    }
    q[4] -= polar_inertia * s.omegadot;
    q
}

impl<T: Real> Twin<T> {
    /// A twin with step h (s, > 0) and forcing shape F₁ (kg·m, kg·m²).
    ///
    /// Errors: `step` NonFinite / NonPositive, `forcing_shape` NonFinite.
    pub fn new(machine: &Machine<T>, shape: &CVec6<T>, scheme: Scheme<T>, h: T) -> Result<Self> {
        positive_arg("step", h)?;
        for v in shape.iter() {
            finite_arg("forcing_shape", v.re)?;
            finite_arg("forcing_shape", v.im)?;
        }
        let z = T::zero();
        Ok(Twin {
            kernel: GenAlphaKernel::new(machine, scheme, h)?,
            polar_inertia: machine.drum_polar_inertia,
            shape: *shape,
            last: SpeedState { theta: z, omega: z, omegadot: z },
            drive: machine.equilibrium.as_ref().map(|eq| {
                let mut drive = Vec6::zeros();
                if let Some(v) = drive.get_mut(4) {
                    *v = -machine.drum_polar_inertia;
                }
                eq.wrench_map * drive
            }),
        })
    }

    /// The step, s.
    pub fn step_size(&self) -> T {
        self.kernel.step_size()
    }

    /// Replaces the forcing shape (e.g. after a new unbalance estimate).
    pub fn set_forcing_shape(&mut self, shape: &CVec6<T>) -> Result<()> {
        for v in shape.iter() {
            finite_arg("forcing_shape", v.re)?;
            finite_arg("forcing_shape", v.im)?;
        }
        self.shape = *shape;
        Ok(())
    }

    /// Q(θ, ω, ω̇) = Re(F₁·e^{iθ}·(ω² − iω̇)) + [0, 0, 0, 0, −J_p·ω̇, 0] (N, N·m); about a static
    /// equilibrium the drive reaction is W·[0, 0, 0, 0, −J_p, 0]·ω̇. The unbalances' weight moment
    /// U·g is not part of the twin's forcing: the shape F₁ comes from an estimate of U·e^{iφ} alone.
    pub fn forcing(&self, s: &SpeedState<T>) -> Vec6<T> {
        forcing_of(&self.shape, self.drive.as_ref(), self.polar_inertia, s)
    }

    /// Starts at time t₀ (s) with q, q̇ and the speed state there; q̈ from the equations of motion.
    ///
    /// Errors: `speed.*`, `q`, `qdot` NonFinite; `mass_matrix` Singular.
    pub fn start(&mut self, t0: T, q: Vec6<T>, qdot: Vec6<T>, speed: SpeedState<T>) -> Result<State<T>> {
        finite_arg("t0", t0)?;
        check_speed(&speed)?;
        for v in q.iter() {
            finite_arg("q", *v)?;
        }
        for v in qdot.iter() {
            finite_arg("qdot", *v)?;
        }
        self.last = speed;
        let f = self.forcing(&speed);
        self.kernel.initial_state(t0, &speed, &f, q, qdot)
    }

    /// Advances `s` by one step h to t + h, where the drum is at `speed` (θ, ω, ω̇ measured or
    /// planned for the step's end).
    ///
    /// Errors: `speed.*` NonFinite; `effective_matrix` Singular; `state` NonFinite (diverged).
    pub fn step(&mut self, s: &mut State<T>, speed: SpeedState<T>) -> Result<()> {
        check_speed(&speed)?;
        let f1 = self.forcing(&speed);
        let (last, shape, drive, polar) = (self.last, self.shape, self.drive, self.polar_inertia);
        let t1 = s.t + self.kernel.step_size();
        self.kernel.step_with(s, t1, &speed, &f1, || (last, forcing_of(&shape, drive.as_ref(), polar, &last)))?;
        self.last = speed;
        Ok(())
    }
}

/// The largest values of a ramp run ([`ramp_peak`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RampPeak<T> {
    /// Largest |T(r)·q| at the point, m, and when, s.
    pub excursion: (T, T),
    /// Largest |Σᵢ Kᵢ·T(rᵢ)·q + Hᵢ·T(rᵢ)·q̇| (resultant support force), N, and when, s.
    pub force: (T, T),
    /// Steps taken.
    pub steps: u64,
}

/// Runs the twin from rest at t = 0 along a planned `profile` to `t_end` (s) with step h and
/// returns the largest excursion of `point` and the largest resultant support force.
///
/// Errors: those of [`Twin::new`]; `t_end` NonFinite / NonPositive; `t_end` OutOfRange when more
/// than [`MAX_STEPS`] steps would be needed or when the profile's θ, ω or ω̇ is not finite at the
/// last step's time (a run so long that the drum angle overflows); `point` NonFinite; those of
/// [`Twin::step`].
pub fn ramp_peak<T: Real>(
    machine: &Machine<T>,
    shape: &CVec6<T>,
    profile: &Profile<T>,
    scheme: Scheme<T>,
    h: T,
    t_end: T,
    point: &Vec3<T>,
) -> Result<RampPeak<T>> {
    let mut twin = Twin::new(machine, shape, scheme, h)?;
    positive_arg("t_end", t_end)?;
    super::check_finite_vec("point", point)?;
    let steps_f = (t_end / h).ceil();
    if !(steps_f <= c::<T>(MAX_STEPS as f64)) {
        return Err(arg("t_end", ErrorKind::OutOfRange, to_f64(t_end)));
    }
    let steps: u64 = to_f64(steps_f) as u64;
    // The profile is evaluated up to the last step's time h·steps ≥ t_end; a run so long that the
    // drum angle θ(t) overflows is a t_end out of range, not a bad speed state.
    let last = profile.state(h * steps_f);
    if !(last.theta.is_finite() && last.omega.is_finite() && last.omegadot.is_finite()) {
        return Err(arg("t_end", ErrorKind::OutOfRange, to_f64(t_end)));
    }
    let t_point = machine.point_map(point);
    // resultant support force = Σ Kᵢ·T(rᵢ)·q + Σ Hᵢ·T(rᵢ)·q̇
    let mut fk = Matrix3x6::<T>::zeros();
    let mut fh = Matrix3x6::<T>::zeros();
    for e in machine.springs() {
        fk += e.tensor * e.transfer;
    }
    for e in machine.dampers() {
        fh += e.tensor * e.transfer;
    }
    let z = T::zero();
    let mut s = twin.start(z, Vec6::zeros(), Vec6::zeros(), profile.state(z))?;
    let mut best = RampPeak { excursion: (z, z), force: (z, z), steps: 0 };
    for k in 1..=steps {
        let t = h * c::<T>(k as f64);
        twin.step(&mut s, profile.state(t))?;
        let e = (t_point * s.q).norm();
        if e > best.excursion.0 {
            best.excursion = (e, t);
        }
        let f = (fk * s.q + fh * s.qdot).norm();
        if f > best.force.0 {
            best.force = (f, t);
        }
    }
    best.steps = steps;
    Ok(best)
}

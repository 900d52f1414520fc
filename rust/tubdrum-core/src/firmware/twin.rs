//! The fixed-step model as a digital twin in a control loop (MODEL.md, "Equations of motion").
//!
//! M q̈ + (G(ω) + D) q̇ + (A + ω̇·K_ω̇) q = Q(t),
//! Q = Re(F₁·e^{iθ}·(ω² − i·ω̇)) + [0, 0, 0, 0, −J_p·ω̇, 0]
//!
//! where F₁ = Σₖ Uₖ·e^{iφₖ}·[1, 0, i; pₖ × (1, 0, i)] is the forcing shape
//! ([`Machine::forcing_shape`], or an estimate's
//! [`forcing_shape`](super::estimate::UnbalanceEstimate::forcing_shape)). This is MODEL.md's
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
use crate::error::{ErrorKind, Item, ModelError, Result};
use crate::profile::{Profile, SpeedState};
use crate::stepper::{Scheme, State};
use crate::{c, CVec6, Mat6, Machine, Real, Vec3, Vec6};
use nalgebra::{Matrix3x6, LU, U6};

/// Most steps [`ramp_peak`] takes (a guard against a run that would not end in firmware).
pub const MAX_STEPS: u64 = 100_000_000;

/// A digital twin of one machine and one unbalance (forcing shape). Allocates nothing.
#[derive(Clone, Debug)]
pub struct Twin<T: Real> {
    mass: Mat6<T>,
    stiffness: Mat6<T>,
    damping: Mat6<T>,
    polar_inertia: T,
    shape: CVec6<T>,
    scheme: Scheme<T>,
    h: T,
    /// The speed state at the start of the current step.
    last: SpeedState<T>,
    cache: Option<(T, T, LU<T, U6, U6>)>,
    /// About a static equilibrium (gravity, preload): G(ω)/ω, K_ω̇ and the drive reaction per unit
    /// ω̇ as full matrices / vector (the linearisation's; `None`: the paper model's two entries).
    general: Option<(Mat6<T>, Mat6<T>, Vec6<T>)>,
}

fn singular(field: &'static str) -> ModelError {
    ModelError::new(Item::System, field, ErrorKind::Singular, f64::NAN)
}

fn check_speed<T: Real>(s: &SpeedState<T>) -> Result<()> {
    finite_arg("speed.theta", s.theta)?;
    finite_arg("speed.omega", s.omega)?;
    finite_arg("speed.omegadot", s.omegadot)?;
    Ok(())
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
            mass: machine.mass_matrix(),
            stiffness: machine.stiffness_matrix(),
            damping: machine.damping_matrix(),
            polar_inertia: machine.drum_polar_inertia,
            shape: *shape,
            scheme,
            h,
            last: SpeedState { theta: z, omega: z, omegadot: z },
            cache: None,
            general: machine.equilibrium.as_ref().map(|eq| {
                let mut drive = Vec6::zeros();
                if let Some(v) = drive.get_mut(4) {
                    *v = -machine.drum_polar_inertia;
                }
                (eq.gyroscopic_per_speed, eq.k_omegadot, eq.wrench_map * drive)
            }),
        })
    }

    /// The step, s.
    pub fn step_size(&self) -> T {
        self.h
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
    // constant index 4 (β) on a 6-vector; user data never chooses an index
    #[allow(clippy::indexing_slicing)]
    pub fn forcing(&self, s: &SpeedState<T>) -> Vec6<T> {
        let (sn, cs) = (s.theta.sin(), s.theta.cos());
        let w2 = s.omega * s.omega;
        // e^{iθ}·(ω² − iω̇) = (cosθ·ω² + sinθ·ω̇) + i(sinθ·ω² − cosθ·ω̇)
        let (pr, pi) = (cs * w2 + sn * s.omegadot, sn * w2 - cs * s.omegadot);
        let mut q = Vec6::zeros();
        for (qk, fk) in q.iter_mut().zip(self.shape.iter()) {
            *qk = fk.re * pr - fk.im * pi;
        }
        if let Some((_, _, drive)) = &self.general {
            return q + drive * s.omegadot;
        }
        q[4] -= self.polar_inertia * s.omegadot;
        q
    }

    /// C = G(ω) + D and K = A + ω̇·K_ω̇.
    // constant indices 3, 5 (α, γ) on 6×6 matrices; user data never chooses an index
    #[allow(clippy::indexing_slicing)]
    fn c_k(&self, s: &SpeedState<T>) -> (Mat6<T>, Mat6<T>) {
        if let Some((g1, kod, _)) = &self.general {
            return (self.damping + g1 * s.omega, self.stiffness + kod * s.omegadot);
        }
        let mut cm = self.damping;
        let jw = self.polar_inertia * s.omega;
        cm[(3, 5)] -= jw;
        cm[(5, 3)] += jw;
        let mut km = self.stiffness;
        km[(3, 5)] -= self.polar_inertia * s.omegadot;
        (cm, km)
    }

    fn residual(&self, s: &SpeedState<T>, q: &Vec6<T>, qdot: &Vec6<T>) -> Vec6<T> {
        let (cm, km) = self.c_k(s);
        cm * qdot + km * q - self.forcing(s)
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
        let r = self.residual(&speed, &q, &qdot);
        let a = LU::new(self.mass).solve(&(-r)).ok_or(singular("mass_matrix"))?;
        Ok(State { t: t0, q, qdot, qddot: a })
    }

    /// Advances `s` by one step h to t + h, where the drum is at `speed` (θ, ω, ω̇ measured or
    /// planned for the step's end).
    ///
    /// Errors: `speed.*` NonFinite; `effective_matrix` Singular; `state` NonFinite (diverged).
    pub fn step(&mut self, s: &mut State<T>, speed: SpeedState<T>) -> Result<()> {
        check_speed(&speed)?;
        let Scheme { alpha_m: am, alpha_f: af, beta, gamma } = self.scheme;
        let h = self.h;
        let one = T::one();
        let (c1, k1) = self.c_k(&speed);
        let q1 = self.forcing(&speed);
        let dt = s.q + s.qdot * h + s.qddot * (h * h * (c::<T>(0.5) - beta));
        let vt = s.qdot + s.qddot * (h * (one - gamma));
        let mut b = -(self.mass * s.qddot) * am - (c1 * vt + k1 * dt - q1) * (one - af);
        if af != T::zero() {
            b -= self.residual(&self.last, &s.q, &s.qdot) * af;
        }
        let reuse = matches!(&self.cache, Some((w, wd, _)) if *w == speed.omega && *wd == speed.omegadot);
        if !reuse {
            let sm = self.mass * (one - am) + (c1 * (gamma * h) + k1 * (beta * h * h)) * (one - af);
            self.cache = Some((speed.omega, speed.omegadot, LU::new(sm)));
        }
        let a1 = match &self.cache {
            Some((_, _, lu)) => lu.solve(&b).ok_or(singular("effective_matrix"))?,
            None => return Err(singular("effective_matrix")),
        };
        s.q = dt + a1 * (beta * h * h);
        s.qdot = vt + a1 * (gamma * h);
        s.qddot = a1;
        s.t += h;
        self.last = speed;
        for v in s.q.iter().chain(s.qdot.iter()) {
            if !v.is_finite() {
                return Err(ModelError::new(Item::System, "state", ErrorKind::NonFinite, f64::NAN));
            }
        }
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
/// than [`MAX_STEPS`] steps would be needed; `point` NonFinite; those of [`Twin::step`].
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

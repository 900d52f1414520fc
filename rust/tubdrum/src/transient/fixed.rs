//! The fixed-step path: the linear [`Stepper`] or the exact model's [`NonlinearStepper`] driven
//! step by step, landing on the profile's knots, with outputs by cubic Hermite interpolation.

use super::*;
use crate::cancel::Cancel;
use crate::error::{Error, Result};

use nalgebra::SVector;
use tubdrum_core::profile::Profile;
use tubdrum_core::nonlinear_stepper::{NonlinearState, NonlinearStepper};
use tubdrum_core::stepper::{State, Stepper};
use tubdrum_core::friction::Sliders;
use tubdrum_core::model::{MAX_DAMPERS, MAX_STOPS};
use tubdrum_core::Vec6;

/// A fixed-step integrator and its state, as [`fixed_step`] drives it: the linear
/// [`Stepper`] or the exact model's [`NonlinearStepper`].
pub(super) trait FixedRun {
    fn set_step(&mut self, h: f64) -> std::result::Result<(), tubdrum_core::ModelError>;
    fn step(&mut self) -> std::result::Result<(), tubdrum_core::ModelError>;
    fn restart(&mut self) -> std::result::Result<(), tubdrum_core::ModelError>;
    /// (t, q, q̇, the acceleration the Hermite of q̇ uses).
    fn now(&self) -> (f64, Vec6<f64>, Vec6<f64>, Vec6<f64>);
    fn set_time(&mut self, t: f64);
    /// Right-hand-side evaluations so far, when the integrator counts them.
    fn evaluations(&self) -> Option<u64>;
    /// The friction sliders now, m (zero without friction dampers).
    fn sliders(&self) -> Sliders<f64> {
        [0.0; MAX_DAMPERS]
    }
}

pub(super) struct LinearRun<'a> {
    pub(super) stepper: Stepper<'a, f64>,
    pub(super) s: State<f64>,
}

impl FixedRun for LinearRun<'_> {
    fn set_step(&mut self, h: f64) -> std::result::Result<(), tubdrum_core::ModelError> {
        self.stepper.set_step(h)
    }
    fn step(&mut self) -> std::result::Result<(), tubdrum_core::ModelError> {
        self.stepper.step(&mut self.s)
    }
    fn restart(&mut self) -> std::result::Result<(), tubdrum_core::ModelError> {
        self.stepper.restart(&mut self.s)
    }
    fn now(&self) -> (f64, Vec6<f64>, Vec6<f64>, Vec6<f64>) {
        (self.s.t, self.s.q, self.s.qdot, self.s.qddot)
    }
    fn set_time(&mut self, t: f64) {
        self.s.t = t;
    }
    fn evaluations(&self) -> Option<u64> {
        None
    }
}

/// Counts contacts begun and the peak force per stop (module docs of [`ContactOutputs`]).
pub(super) struct ImpactCounter {
    n: usize,
    touching: [bool; MAX_STOPS],
    pub(super) impacts: [u64; MAX_STOPS],
    pub(super) peak: [f64; MAX_STOPS],
    /// Counted on the output samples (not at the integrator's steps).
    pub(super) sampled: bool,
}

impl ImpactCounter {
    pub(super) fn new(n: usize) -> Self {
        ImpactCounter { n, touching: [false; MAX_STOPS], impacts: [0; MAX_STOPS], peak: [0.0; MAX_STOPS], sampled: false }
    }
    pub(super) fn record(&mut self, forces: &[f64; MAX_STOPS]) {
        for i in 0..self.n.min(MAX_STOPS) {
            let on = forces[i] > 0.0;
            if on && !self.touching[i] {
                self.impacts[i] += 1;
            }
            self.touching[i] = on;
            self.peak[i] = self.peak[i].max(forces[i]);
        }
    }
}

/// The exact model's run: q is the pose, and q̇'s Hermite uses the model's q̈ = f(t, q, q̇).
pub(super) struct NonlinearRun<'a, 'b> {
    pub(super) stepper: NonlinearStepper<'a, f64>,
    pub(super) s: NonlinearState<f64>,
    pub(super) impacts: &'b mut ImpactCounter,
}

impl FixedRun for NonlinearRun<'_, '_> {
    fn set_step(&mut self, h: f64) -> std::result::Result<(), tubdrum_core::ModelError> {
        self.stepper.set_step(h)
    }
    fn step(&mut self) -> std::result::Result<(), tubdrum_core::ModelError> {
        self.stepper.step(&mut self.s)?;
        if self.impacts.n > 0 {
            let cf = self.stepper.contact_forces(&self.s.q, &self.s.qdot, &self.s.sliders);
            self.impacts.record(&cf.stop_forces);
        }
        Ok(())
    }
    fn sliders(&self) -> Sliders<f64> {
        self.s.sliders
    }
    fn restart(&mut self) -> std::result::Result<(), tubdrum_core::ModelError> {
        self.stepper.restart(&mut self.s)
    }
    fn now(&self) -> (f64, Vec6<f64>, Vec6<f64>, Vec6<f64>) {
        (self.s.t, self.s.q, self.s.qdot, self.s.qddot)
    }
    fn set_time(&mut self, t: f64) {
        self.s.t = t;
    }
    fn evaluations(&self) -> Option<u64> {
        Some(self.stepper.evaluations())
    }
}

/// What [`fixed_step`] calls at each output sample: (index, t, [q; q̇], the sliders at the start
/// of the step the sample lies in).
type FixedEmit<'e> = dyn FnMut(usize, f64, &SVector<f64, 12>, &Sliders<f64>) + 'e;

/// Runs a fixed-step integrator with steps of at most `h_max`, landing a step on every profile
/// knot inside (0, t_end) and restarting the acceleration where ω̇ jumps (second order across
/// knots), and interpolates the outputs at `t_eval`: q by the cubic Hermite through (q, q̇) at the
/// step ends, q̇ by the one through (q̇, a).
pub(super) fn fixed_step(
    run: &mut dyn FixedRun,
    profile: &Profile<f64>,
    h_max: f64,
    t_end: f64,
    t_eval: &[f64],
    emit: &mut FixedEmit<'_>,
    cancel: Cancel<'_>,
) -> Result<Stats> {
    let num = |e: tubdrum_core::ModelError| Error::Numerical(format!("fixed-step integration: {e}"));
    let mut next = 0usize;
    let pack = |q: &Vec6<f64>, v: &Vec6<f64>| {
        let mut z = SVector::<f64, 12>::zeros();
        z.fixed_rows_mut::<6>(0).copy_from(q);
        z.fixed_rows_mut::<6>(6).copy_from(v);
        z
    };
    {
        let (_, q, v, _) = run.now();
        while next < t_eval.len() && t_eval[next] <= 0.0 {
            emit(next, t_eval[next], &pack(&q, &v), &run.sliders());
            next += 1;
        }
    }
    let mut ends: Vec<f64> = profile.times().iter().copied().filter(|&b| b > 0.0 && b < t_end).collect();
    ends.push(t_end);
    let mut n_total = 0u64;
    let mut ta = 0.0;
    for (si, &tb) in ends.iter().enumerate() {
        let n = ((tb - ta) / h_max * (1.0 - 1e-12)).ceil().max(1.0) as u64;
        let h = (tb - ta) / n as f64;
        run.set_step(h).map_err(num)?;
        for i in 0..n {
            if i % CANCEL_EVERY == 0 {
                cancel.check()?;
            }
            let (t0, q0, v0, a0) = run.now();
            let s0 = run.sliders();
            run.step().map_err(num)?;
            if i + 1 == n {
                run.set_time(tb);
            }
            let (t1s, q1, v1, a1) = run.now();
            let last_overall = si + 1 == ends.len() && i + 1 == n;
            let t1 = if last_overall { f64::INFINITY } else { t1s };
            let hh = t1s - t0;
            while next < t_eval.len() && t_eval[next] <= t1 {
                let tau = ((t_eval[next] - t0) / hh).clamp(0.0, 1.0);
                let (h00, h10, h01, h11) = hermite(tau);
                let q = q0 * h00 + v0 * (hh * h10) + q1 * h01 + v1 * (hh * h11);
                let v = v0 * h00 + a0 * (hh * h10) + v1 * h01 + a1 * (hh * h11);
                emit(next, t_eval[next], &pack(&q, &v), &s0);
                next += 1;
            }
        }
        n_total += n;
        if profile.is_kink(tb) {
            run.restart().map_err(num)?;
        }
        ta = tb;
    }
    Ok(Stats { n_steps: n_total, n_rejected: 0, n_rhs: run.evaluations().unwrap_or(n_total) })
}

/// Cubic Hermite basis at τ ∈ [0, 1].
pub(super) fn hermite(tau: f64) -> (f64, f64, f64, f64) {
    let t2 = tau * tau;
    let t3 = t2 * tau;
    (2.0 * t3 - 3.0 * t2 + 1.0, t3 - 2.0 * t2 + tau, -2.0 * t3 + 3.0 * t2, t3 - t2)
}


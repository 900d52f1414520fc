//! The cabinet's feet as contacts in time: unilateral normal contact and Coulomb friction on the
//! floor, on the 12-coordinate structure.
//!
//! The tub, its elements and the cabinet body are the 12-coordinate linear model of this module's
//! parent (small motion about the static pose); only the feet are nonlinear, since they decide
//! whether the machine walks. With u = T(f − c)·q_cab the foot point's displacement and s the
//! foot's slide on the floor (its internal state, zero at rest), the floor's reaction on the foot
//! (world axes, N, its static part included) is
//!
//! - normal: N = N_s − k_z·u_z − h_z·u̇_z while that is positive; the foot lifts (N = 0, no
//!   tangential force) otherwise;
//! - tangential: the trial T* = T_s − k_t·(u_t − s) − h_t·u̇_t (per floor axis); it sticks while
//!   |T*| ≤ μ·N, else it slips with T = μ·N·T*/|T*| and s follows so that the elastic relation
//!   holds with T (a return mapping, as for the friction dampers).
//!
//! (N_s, T_s) are the static loads. While no foot slips or lifts, R − R_s = −K·u − H·u̇: exactly the
//! linear model's feet. The equations M·q̈ + (D₀ + G(ω))·q̇ + (A₀ + ω̇·K_ω̇)·q = Q(t) + Σ Tᵀ·(R − R_s),
//! with A₀, D₀ the linear model's A and D without the feet, are integrated by the classical
//! fourth-order Runge–Kutta method with a fixed step; within a step the slides are frozen and the
//! force law caps the tangential force at μ·N, and after the step each slide is return-mapped at
//! the step's end. The cap makes the force continuous in the state, so the scheme converges to the
//! contact law's solution as the step shrinks (first order across a stick/slip switch).

use super::{CabinetSystem, Mat12, Vec12, NQ};
use crate::cancel::Cancel;
use crate::error::{Error, Result};
use tubdrum_core::profile::Profile;

/// Names the model that produced a run with the feet as contacts.
pub const MODEL_NAME: &str = "12 coordinates (tub + cabinet, linear), feet as unilateral contacts with Coulomb friction";
/// Names the model of a run with the feet linear (the 12-coordinate linear model in time).
pub const LINEAR_MODEL_NAME: &str = "12 coordinates (tub + cabinet), linear";
/// Most steps a run may take.
pub const MAX_STEPS: u64 = 200_000_000;

/// A run of the machine on its feet.
#[derive(Clone, Debug, Default)]
pub struct FeetRun {
    /// Output times, s.
    pub t: Vec<f64>,
    /// q (12) at each output time (m, rad; about the static pose).
    pub q: Vec<[f64; NQ]>,
    /// q̇ (12) at each output time.
    pub qdot: Vec<[f64; NQ]>,
    /// The floor's reaction on each foot at each output time (static part included), world, N:
    /// `[time][foot][axis]`.
    pub foot_forces: Vec<Vec<[f64; 3]>>,
    /// Each foot's slide on the floor at each output time, world x and y, m.
    pub slide: Vec<Vec<[f64; 2]>>,
    /// Per foot: the first time it slipped (s), if it did.
    pub first_slip: Vec<Option<f64>>,
    /// Per foot: the first time it lifted (s), if it did.
    pub first_lift: Vec<Option<f64>>,
    /// Steps of length `step` taken.
    pub steps: u64,
    /// The step, s.
    pub step: f64,
    /// Whether the feet were contacts (`true`) or the linear model's springs.
    pub contacts: bool,
}

struct Feet<'a> {
    sys: &'a CabinetSystem,
    contacts: bool,
    /// M⁻¹.
    minv: Mat12,
    /// A and D without the feet.
    a0: Mat12,
    d0: Mat12,
}

/// The floor's reaction on foot `j` and whether it sticks (`Some(true)`), slips (`Some(false)`) or is
/// lifted (`None`), at displacement u, velocity v and slide s.
fn reaction(sys: &CabinetSystem, j: usize, u: &[f64; 3], v: &[f64; 3], s: &[f64; 2]) -> ([f64; 3], Option<bool>) {
    let (Some(f), Some(rs)) = (sys.feet.get(j), sys.static_foot_forces.get(j)) else {
        return ([0.0; 3], None);
    };
    let (k, h, mu) = (f.stiffness, f.damping, f.friction_coefficient);
    let n = rs[2] - k[2] * u[2] - h[2] * v[2];
    if n <= 0.0 {
        return ([0.0; 3], None);
    }
    let tx = rs[0] - k[0] * (u[0] - s[0]) - h[0] * v[0];
    let ty = rs[1] - k[1] * (u[1] - s[1]) - h[1] * v[1];
    let mag = tx.hypot(ty);
    let cap = mu * n;
    if mag <= cap {
        ([tx, ty, n], Some(true))
    } else {
        ([tx * cap / mag, ty * cap / mag, n], Some(false))
    }
}

impl Feet<'_> {
    fn foot_motion(&self, j: usize, q: &Vec12, v: &Vec12) -> ([f64; 3], [f64; 3]) {
        match self.sys.feet.get(j) {
            Some(f) => {
                let u = f.map * q;
                let w = f.map * v;
                ([u[0], u[1], u[2]], [w[0], w[1], w[2]])
            }
            None => ([0.0; 3], [0.0; 3]),
        }
    }

    /// q̈ at time t (the slides frozen).
    fn accel(&self, profile: &Profile<f64>, t: f64, q: &Vec12, v: &Vec12, slides: &[[f64; 2]]) -> Vec12 {
        let sp = profile.state(t);
        let sys = self.sys;
        let mut rhs = sys.forcing_at(sp.theta, sp.omega, sp.omegadot)
            - (self.d0 + sys.gyroscopic_per_speed * sp.omega) * v
            - (self.a0 + sys.k_omegadot * sp.omegadot) * q;
        for (j, f) in sys.feet.iter().enumerate() {
            let (u, w) = self.foot_motion(j, q, v);
            let rs = sys.static_foot_forces.get(j).copied().unwrap_or([0.0; 3]);
            let dr = if self.contacts {
                let s = slides.get(j).copied().unwrap_or([0.0; 2]);
                let (r, _) = reaction(sys, j, &u, &w, &s);
                [r[0] - rs[0], r[1] - rs[1], r[2] - rs[2]]
            } else {
                let (k, h) = (f.stiffness, f.damping);
                [-k[0] * u[0] - h[0] * w[0], -k[1] * u[1] - h[1] * w[1], -k[2] * u[2] - h[2] * w[2]]
            };
            rhs += f.map.transpose() * nalgebra::Vector3::new(dr[0], dr[1], dr[2]);
        }
        self.minv * rhs
    }
}

/// Integrates the machine on its feet from rest at its static pose (or from `q0`, `qdot0`, 12 each,
/// about it) along `profile` to `t_end` with the fixed step `step` (s), keeping every `every`-th
/// step. `contacts = false` keeps the linear feet (the 12-coordinate linear model in time).
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    sys: &CabinetSystem,
    profile: &Profile<f64>,
    t_end: f64,
    step: f64,
    every: u64,
    q0: Option<[f64; NQ]>,
    qdot0: Option<[f64; NQ]>,
    contacts: bool,
    cancel: Cancel<'_>,
) -> Result<FeetRun> {
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(Error::argument("t_end", format!("must be a finite time > 0, s (got {t_end:?})")));
    }
    if !(step.is_finite() && step > 0.0 && step <= t_end) {
        return Err(Error::argument("step", format!("must be finite, > 0 and at most t_end, s (got {step:?})")));
    }
    let n_steps = (t_end / step).ceil();
    if n_steps > MAX_STEPS as f64 {
        return Err(Error::Resource(format!("step: {n_steps:.3e} steps exceed the limit of {MAX_STEPS}; use a larger step")));
    }
    let n_steps = n_steps as u64;
    let every = every.max(1);
    let minv = sys.mass.try_inverse().ok_or_else(|| Error::Numerical("the 12-coordinate mass matrix is singular".into()))?;
    let (mut a0, mut d0) = (sys.stiffness, sys.damping);
    for f in &sys.feet {
        let tk = f.map.transpose() * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::from(f.stiffness)) * f.map;
        let th = f.map.transpose() * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::from(f.damping)) * f.map;
        a0 -= tk;
        d0 -= th;
    }
    let model = Feet { sys, contacts, minv, a0, d0 };
    let nf = sys.feet.len();
    let mut q = Vec12::from(q0.unwrap_or([0.0; NQ]));
    let mut v = Vec12::from(qdot0.unwrap_or([0.0; NQ]));
    if q.iter().chain(v.iter()).any(|x| !x.is_finite()) {
        return Err(Error::argument("q0", "the initial state must be 12 finite numbers each (q0, qdot0)"));
    }
    let mut slides = vec![[0.0f64; 2]; nf];
    let mut run = FeetRun {
        first_slip: vec![None; nf],
        first_lift: vec![None; nf],
        step,
        contacts,
        ..Default::default()
    };
    let record = |run: &mut FeetRun, t: f64, q: &Vec12, v: &Vec12, slides: &[[f64; 2]]| {
        run.t.push(t);
        run.q.push(core::array::from_fn(|i| q[i]));
        run.qdot.push(core::array::from_fn(|i| v[i]));
        let mut forces = Vec::with_capacity(nf);
        for j in 0..nf {
            let (u, w) = model.foot_motion(j, q, v);
            let r = if contacts {
                reaction(sys, j, &u, &w, slides.get(j).unwrap_or(&[0.0; 2])).0
            } else {
                let (f, rs) = (&sys.feet[j], sys.static_foot_forces.get(j).copied().unwrap_or([0.0; 3]));
                core::array::from_fn(|i| rs[i] - f.stiffness[i] * u[i] - f.damping[i] * w[i])
            };
            forces.push(r);
        }
        run.foot_forces.push(forces);
        run.slide.push(slides.to_vec());
    };
    record(&mut run, 0.0, &q, &v, &slides);
    let h = step;
    for n in 0..n_steps {
        if n % 4096 == 0 {
            cancel.check()?;
        }
        let t = h * n as f64;
        let a1 = model.accel(profile, t, &q, &v, &slides);
        let (q2, v2) = (q + v * (0.5 * h), v + a1 * (0.5 * h));
        let a2 = model.accel(profile, t + 0.5 * h, &q2, &v2, &slides);
        let (q3, v3) = (q + v2 * (0.5 * h), v + a2 * (0.5 * h));
        let a3 = model.accel(profile, t + 0.5 * h, &q3, &v3, &slides);
        let (q4, v4) = (q + v3 * h, v + a3 * h);
        let a4 = model.accel(profile, t + h, &q4, &v4, &slides);
        q += (v + (v2 + v3) * 2.0 + v4) * (h / 6.0);
        v += (a1 + (a2 + a3) * 2.0 + a4) * (h / 6.0);
        if q.iter().chain(v.iter()).any(|x| !x.is_finite()) {
            return Err(Error::Numerical(format!("the run diverged at t = {:.6} s; use a smaller step", t + h)));
        }
        let t1 = h * (n + 1) as f64;
        if contacts {
            // return mapping of each slide at the step's end
            for (j, s) in slides.iter_mut().enumerate() {
                let (u, w) = model.foot_motion(j, &q, &v);
                let (r, state) = reaction(sys, j, &u, &w, s);
                let (Some(f), Some(rs)) = (sys.feet.get(j), sys.static_foot_forces.get(j)) else { continue };
                match state {
                    Some(true) => {}
                    Some(false) => {
                        for i in 0..2 {
                            s[i] = u[i] - (rs[i] - f.damping[i] * w[i] - r[i]) / f.stiffness[i];
                        }
                        if let Some(slot) = run.first_slip.get_mut(j) {
                            slot.get_or_insert(t1);
                        }
                    }
                    None => {
                        for i in 0..2 {
                            s[i] = u[i] - rs[i] / f.stiffness[i];
                        }
                        if let Some(slot) = run.first_lift.get_mut(j) {
                            slot.get_or_insert(t1);
                        }
                    }
                }
            }
        }
        if (n + 1) % every == 0 || n + 1 == n_steps {
            record(&mut run, t1, &q, &v, &slides);
        }
    }
    run.steps = n_steps;
    Ok(run)
}

//! The exact model with friction sliders (and stops) as a switching system for the adaptive
//! [`super::dopri`] integrator: on each branch the right-hand side is smooth, and the switches are
//! located as events on the dense output ([`super::dopri::Events`]), so no step straddles one and
//! nothing chatters.
//!
//! Branches ([`tubdrum_core::friction::Modes`]): a slider sticks (its position s constant, force
//! k_m·(Δℓ − s)) or slips (force ±F_f, s following Δℓ); a stop pushes (k_c·δ + c_c·δ̇) or not. Each
//! branch holds while its margin is ≥ 0:
//!
//! - sticking: F_f − |k_m·(Δℓ − s)| (it slips when the force reaches F_f, in the force's direction);
//! - slipping at ±F_f: ±Δℓ̇ (it sticks when the elongation rate reverses, with s set so that the
//!   force is ±F_f·(1 − 10⁻⁹): the branch starts strictly inside its margin);
//! - a stop released: −δ (contact when the penetration δ reaches 0);
//! - a stop pushing: k_c·δ + c_c·δ̇ (released when the force would pull).
//!
//! After each accepted step the margins at its end are checked; a margin that went negative is
//! located by the Illinois method on the dense output (to 1e-13 of the step), the earliest one is
//! switched, and the integration restarts there. A branch that is wrong from its very start (a
//! tie: the margin 0 at the switch and negative at the next step's end) is switched back at the
//! step's start; after 8 such switches without progress the step stands.

use super::dopri::Events;
use super::rhs::SecondOrder;
use nalgebra::SVector;
use std::cell::{Cell, RefCell};
use tubdrum_core::friction::{Contacts, Modes, Sliders};
use tubdrum_core::large_motion::{acceleration_with, Drive};
use tubdrum_core::model::{MAX_DAMPERS, MAX_STOPS};
use tubdrum_core::profile::{Profile, SpeedState};
use tubdrum_core::Vec6;

type Z = SVector<f64, 12>;

/// How far inside its margin a slider starts sticking: the force is ±F_f·(1 − this).
const STICK_INSET: f64 = 1e-9;
/// Switches at a step's very start in a row before the step stands.
const MAX_TIES: u32 = 8;

/// The switching system (module docs).
#[derive(Debug)]
pub struct Hybrid<'a> {
    model: &'a tubdrum_core::Machine<f64>,
    profile: &'a Profile<f64>,
    contacts: Contacts<f64>,
    state: RefCell<(Modes, Sliders<f64>)>,
    pending: Cell<Option<usize>>,
    ties: Cell<u32>,
    switches: Cell<u64>,
}

impl<'a> Hybrid<'a> {
    /// The system from state z₀ = [q₀; q̇₀] (the pose), the sliders relaxed at the static
    /// equilibrium (`contacts` built there) and return-mapped to z₀.
    pub fn new(model: &'a tubdrum_core::Machine<f64>, profile: &'a Profile<f64>, contacts: Contacts<f64>, z0: &Z) -> Self {
        let (q, v) = split(z0);
        let cf = contacts.evaluate(model, &q, &v, &[0.0; MAX_DAMPERS]);
        Hybrid {
            model,
            profile,
            contacts,
            state: RefCell::new((cf.modes, cf.sliders)),
            pending: Cell::new(None),
            ties: Cell::new(0),
            switches: Cell::new(0),
        }
    }

    /// The sliders now, m.
    pub fn sliders(&self) -> Sliders<f64> {
        self.state.borrow().1
    }

    /// Branch switches so far.
    pub fn switches(&self) -> u64 {
        self.switches.get()
    }

    fn eval(&self, s: &SpeedState<f64>, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64> {
        let drive = Drive { theta: s.theta, omega: s.omega, omegadot: s.omegadot };
        let (modes, sliders) = *self.state.borrow();
        let w = self.contacts.evaluate_on(self.model, q, v, &sliders, Some(&modes)).wrench;
        acceleration_with(self.model, q, v, &drive, &w).unwrap_or_else(|_| Vec6::from_element(f64::NAN))
    }

    /// Every branch's margin at z (module docs); +∞ where nothing can switch.
    fn margins(&self, z: &Z) -> [f64; MAX_DAMPERS + MAX_STOPS] {
        let (q, v) = split(z);
        let (modes, sliders) = *self.state.borrow();
        let (dk, sk) = self.contacts.kinematics(self.model, &q, &v);
        let mut g = [f64::INFINITY; MAX_DAMPERS + MAX_STOPS];
        for (i, law) in self.contacts.laws().iter().enumerate() {
            if let (Some(law), Some(&(dl, dl_dot)), Some(&mode), Some(&s)) =
                (law, dk.get(i), modes.sliders.get(i), sliders.get(i))
            {
                if law.friction > 0.0 {
                    g[i] = if mode == 0 { law.friction - (law.stiffness * (dl - s)).abs() } else { f64::from(mode) * dl_dot };
                }
            }
        }
        for (j, st) in self.model.stops().iter().enumerate() {
            if let (Some(&(d, d_dot)), Some(&on)) = (sk.get(j), modes.stops.get(j)) {
                g[MAX_DAMPERS + j] = if on { st.stiffness * d + st.damping * d_dot } else { -d };
            }
        }
        g
    }
}

fn split(z: &Z) -> (Vec6<f64>, Vec6<f64>) {
    (z.fixed_rows::<6>(0).into_owned(), z.fixed_rows::<6>(6).into_owned())
}

impl SecondOrder for Hybrid<'_> {
    #[inline]
    fn accel(&self, t: f64, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64> {
        self.eval(&self.profile.state(t), q, v)
    }
    #[inline]
    fn accel_left(&self, t: f64, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64> {
        self.eval(&self.profile.state_left(t), q, v)
    }
}

impl Events for Hybrid<'_> {
    fn locate(&self, t0: f64, t1: f64, dense: &dyn Fn(f64) -> Z) -> Option<f64> {
        if !(t1 > t0) {
            return None;
        }
        let g1 = self.margins(&dense(t1));
        if g1.iter().all(|&g| g >= 0.0) {
            self.ties.set(0);
            return None;
        }
        let g0 = self.margins(&dense(t0));
        let mut best: Option<(f64, usize)> = None;
        for (i, (&a, &b)) in g0.iter().zip(&g1).enumerate() {
            if !(b < 0.0) {
                continue;
            }
            let root = if a > 0.0 {
                // Illinois on g_i(z(τ)) over [t0, t1]
                let gi = |t: f64| self.margins(&dense(t))[i];
                let (mut lo, mut hi, mut glo, mut ghi) = (t0, t1, a, b);
                let mut side = 0i8;
                for _ in 0..60 {
                    let tm = (lo * ghi - hi * glo) / (ghi - glo);
                    let tm = if tm.is_finite() && tm > lo && tm < hi { tm } else { 0.5 * (lo + hi) };
                    let gm = gi(tm);
                    if gm >= 0.0 {
                        lo = tm;
                        glo = gm;
                        if side == 1 {
                            ghi *= 0.5;
                        }
                        side = 1;
                    } else {
                        hi = tm;
                        ghi = gm;
                        if side == -1 {
                            glo *= 0.5;
                        }
                        side = -1;
                    }
                    if hi - lo <= 1e-13 * (t1 - t0) {
                        break;
                    }
                }
                // the first point on the far side: the old branch ends there
                hi
            } else {
                t0
            };
            if best.is_none_or(|(t, _)| root < t) {
                best = Some((root, i));
            }
        }
        let (root, i) = best?;
        if root <= t0 {
            let ties = self.ties.get() + 1;
            self.ties.set(ties);
            if ties > MAX_TIES {
                self.ties.set(0);
                return None;
            }
        } else {
            self.ties.set(0);
        }
        self.pending.set(Some(i));
        Some(root)
    }

    fn switch(&self, _t: f64, z: &Z) {
        let Some(i) = self.pending.take() else { return };
        let (q, v) = split(z);
        let (dk, _) = self.contacts.kinematics(self.model, &q, &v);
        let mut st = self.state.borrow_mut();
        let (modes, sliders) = &mut *st;
        if i < MAX_DAMPERS {
            if let (Some(Some(law)), Some(&(dl, _)), Some(mode), Some(s)) =
                (self.contacts.laws().get(i), dk.get(i), modes.sliders.get_mut(i), sliders.get_mut(i))
            {
                if *mode == 0 {
                    *mode = if law.stiffness * (dl - *s) >= 0.0 { 1 } else { -1 };
                } else {
                    let f = f64::from(*mode) * law.friction * (1.0 - STICK_INSET);
                    *s = dl - f / law.stiffness;
                    *mode = 0;
                }
            }
        } else if let Some(on) = modes.stops.get_mut(i - MAX_DAMPERS) {
            *on = !*on;
        }
        self.switches.set(self.switches.get() + 1);
    }
}

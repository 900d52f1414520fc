//! Friction dampers (Jenkins elements) and end stops in the large-motion model: the element laws
//! and the forces they put on the tub, with the friction sliders' state kept outside the pose.
//!
//! **Jenkins element** (docs/theory.md, "Friction dampers"). Along the damper's axis a Coulomb slider of
//! friction force F_f sits in series with the mount's stiffness k_m. With Δℓ = ℓ(q) − ℓ(q_s) the
//! damper's elongation from its length at the static equilibrium (where every slider is relaxed)
//! and s the slider's position (in the same units), the chain's tension is
//!
//! f = k_m·(Δℓ − s),  |f| ≤ F_f;  ṡ = 0 while |f| < F_f (stick), ṡ = Δℓ̇ while f = ±F_f (slip).
//!
//! In time this is a return mapping, as in plasticity ([`Jenkins::map`]): from the slider s_n of
//! the step's start and the trial tension f* = k_m·(Δℓ_{n+1} − s_n), the element sticks
//! (f = f*, s_{n+1} = s_n, tangent ∂f/∂Δℓ = k_m) if |f*| ≤ F_f, else slips (f = F_f·sign f*,
//! s_{n+1} = Δℓ_{n+1} − f/k_m, tangent 0). It is the backward-Euler integral of the flow rule,
//! exact for a step that does not reverse inside, so it converges to the exact hysteresis as the
//! step shrinks; no regularisation decides the answer. The damper's dashpot h acts in parallel
//! (the large-motion model's h·ℓ̇·ê, unchanged); the chain's force on the tub is f·ê, ê the unit
//! axis from the tub point towards the world end.
//!
//! **Rigid mount.** Without `mount_stiffness` the slider is rigidly mounted (k_m → ∞). Time
//! integration takes it as a stiff mount whose pre-sliding elongation F_f/k_m is
//! [`RIGID_MOUNT_PRESLIDE`] (0.1 µm): k_m = F_f / 0.1 µm. Sliding then starts within 0.1 µm of
//! motion, far below a tub's millimetre amplitudes, and the implicit step (generalized-α) stays
//! stable with it. The stiff mount's bounce at each reversal costs amplitude ∝ √(F_f/k_m) (a
//! one-DOF oscillator above resonance: 6.8 % off Den Hartog's rigid-mount solution at
//! k_m = 1e6 N/m, 1.3 % at 3e7, 0.4 % at 3e8, with both tubdrum and an independent event-located
//! integrator); at 0.1 µm a one-DOF run matches Den Hartog to 0.5 % (tests/test_friction_time.py).
//!
//! **End stops** (docs/theory.md, "End stops and clearance"). With u = p(a) − a the stop point's
//! displacement from the drawn configuration, the gap closes by d = |(u_x, u_z)| (radial, the
//! outward direction n = (u_x, 0, u_z)/d) or d = u·n (a unit vector n towards the wall); with the
//! penetration δ = d − c and δ̇ = n·ṗ the wall pushes with F = max(0, k_c·δ + c_c·δ̇) while δ > 0,
//! on the tub along −n. The smallest gap c − d is what a run reports as its clearance.

use crate::element::{Form, Friction};
use crate::large_motion::{omega_map, rotation_matrix};
use crate::model::{Element, Machine, Stop, MAX_DAMPERS, MAX_STOPS};
use crate::{c, Real, Vec3, Vec6};

/// The pre-sliding elongation F_f/k_m of a rigidly mounted slider in time integration, m.
pub const RIGID_MOUNT_PRESLIDE: f64 = 1.0e-7;

/// The Jenkins law of one friction damper: mount stiffness k_m (N/m) and friction force F_f (N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jenkins<T> {
    /// k_m, N/m (for a rigid mount F_f / [`RIGID_MOUNT_PRESLIDE`]).
    pub stiffness: T,
    /// F_f, N.
    pub friction: T,
}

/// The return mapping's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JenkinsResponse<T> {
    /// The chain's tension f, N (positive when the damper is stretched).
    pub force: T,
    /// The slider's position after the step, m.
    pub slider: T,
    /// ∂f/∂Δℓ, the consistent tangent: k_m sticking, 0 slipping (N/m).
    pub tangent: T,
    /// `true` when the slider slips.
    pub slipping: bool,
}

impl<T: Real> Jenkins<T> {
    /// The law of a validated slider (a rigid mount becomes k_m = F_f / [`RIGID_MOUNT_PRESLIDE`]).
    pub fn new(fr: &Friction<T>) -> Self {
        let stiffness = fr.mount_stiffness.unwrap_or_else(|| fr.force / c::<T>(RIGID_MOUNT_PRESLIDE));
        Jenkins { stiffness, friction: fr.force }
    }

    /// The return mapping (module docs): elongation Δℓ (m) at the step's end, slider s (m) at its
    /// start.
    #[inline]
    pub fn map(&self, elongation: T, slider: T) -> JenkinsResponse<T> {
        let trial = self.stiffness * (elongation - slider);
        if trial.abs() <= self.friction {
            JenkinsResponse { force: trial, slider, tangent: self.stiffness, slipping: false }
        } else {
            // |trial| > F_f ≥ 0 implies k_m > 0
            let force = if trial > T::zero() { self.friction } else { -self.friction };
            JenkinsResponse { force, slider: elongation - force / self.stiffness, tangent: T::zero(), slipping: true }
        }
    }

    /// The law on a given branch: `mode` 0 sticks (f = k_m·(Δℓ − s), whatever |f|), ±1 slips
    /// (f = ±F_f). The implicit step solves with the branches frozen and then checks them
    /// against [`map`](Self::map) (an active-set iteration: each frozen problem is smooth).
    #[inline]
    pub fn on_branch(&self, elongation: T, slider: T, mode: i8) -> JenkinsResponse<T> {
        if self.friction == T::zero() {
            // no friction: the slider follows the elongation on either branch, no force
            return JenkinsResponse { force: T::zero(), slider: elongation, tangent: T::zero(), slipping: true };
        }
        match mode {
            0 => JenkinsResponse {
                force: self.stiffness * (elongation - slider),
                slider,
                tangent: self.stiffness,
                slipping: false,
            },
            _ => {
                let force = if mode > 0 { self.friction } else { -self.friction };
                let slider = if self.stiffness > T::zero() { elongation - force / self.stiffness } else { slider };
                JenkinsResponse { force, slider, tangent: T::zero(), slipping: true }
            }
        }
    }
}

/// The branch of every slider (0 stick, ±1 slipping with f = ±F_f) and whether each stop pushes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Modes {
    /// Each damper's branch (0 for viscous dampers).
    pub sliders: [i8; MAX_DAMPERS],
    /// Each stop: `true` while it pushes.
    pub stops: [bool; MAX_STOPS],
}

/// Every friction damper's slider position, m, in damper order (0 for viscous dampers).
pub type Sliders<T> = [T; MAX_DAMPERS];

/// The forces of friction sliders and end stops at one state (what [`Contacts::evaluate`] returns).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForces<T> {
    /// The body wrench about O in tub axes [F_b; M_b] (N, N·m) of every chain and stop.
    pub wrench: (Vec3<T>, Vec3<T>),
    /// Each damper's slider after the return mapping, m.
    pub sliders: Sliders<T>,
    /// Each damper's axial force, N, positive in tension: the chain's f plus the dashpot's h·ℓ̇
    /// (the whole damper; NaN for a `components` damper, which has no axis).
    pub damper_forces: [T; MAX_DAMPERS],
    /// Each stop's contact force F ≥ 0, N.
    pub stop_forces: [T; MAX_STOPS],
    /// Each stop's gap c − d, m (negative: penetration).
    pub gaps: [T; MAX_STOPS],
    /// The branches the forces were taken on.
    pub modes: Modes,
}

/// The friction dampers' laws and reference lengths of one machine, and its stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contacts<T: Real> {
    laws: [Option<Jenkins<T>>; MAX_DAMPERS],
    /// p_s, each damper's tub point at the static equilibrium (m, world axes), and its length
    /// ℓ_s there: Δℓ = ℓ(q) − ℓ_s, formed as (p_s − p)·(d + d_s)/(ℓ + ℓ_s) with d = b − p, d_s =
    /// b − p_s (no cancellation of two long lengths: a stiff mount multiplies that rounding).
    reference: [(Vec3<T>, T); MAX_DAMPERS],
    any: bool,
}

/// ℓ = |b − p| and the unit axis ê = (b − p)/ℓ of an axial element whose tub point is at p
/// (ℓ = 0, ê = n̂ if the length is unknown or the points meet).
#[inline]
fn axis<T: Real>(e: &Element<T>, p: &Vec3<T>) -> (T, Vec3<T>) {
    match e.world_end() {
        Some(b) => {
            let d = b - p;
            let l = d.norm();
            if l > T::zero() {
                (l, d / l)
            } else {
                (l, e.direction)
            }
        }
        None => (T::zero(), e.direction),
    }
}

/// The displacement d of a stop point towards its wall and the unit outward direction n (world
/// axes), from u = p(a) − a (module docs).
#[inline]
pub fn stop_approach<T: Real>(s: &Stop<T>, u: &Vec3<T>) -> (T, Vec3<T>) {
    match s.normal {
        Some(n) => (n.dot(u), n),
        None => {
            let d = (u.x * u.x + u.z * u.z).sqrt();
            if d > T::zero() {
                (d, Vec3::new(u.x / d, T::zero(), u.z / d))
            } else {
                (d, Vec3::new(T::one(), T::zero(), T::zero()))
            }
        }
    }
}

impl<T: Real> Contacts<T> {
    /// The laws and the dampers' lengths at the static equilibrium q_s (the pose the sliders are
    /// relaxed at).
    pub fn new(m: &Machine<T>, q_s: &Vec6<T>) -> Self {
        let mut laws = [None; MAX_DAMPERS];
        let mut reference = [(Vec3::zeros(), T::zero()); MAX_DAMPERS];
        let r = q_s.fixed_rows::<3>(0).into_owned();
        let rot = rotation_matrix(&q_s.fixed_rows::<3>(3).into_owned());
        for ((e, law), l0) in m.dampers().iter().zip(laws.iter_mut()).zip(reference.iter_mut()) {
            if let (Some(fr), Form::Axial) = (e.friction, e.form) {
                *law = Some(Jenkins::new(&fr));
                let p_s = r + rot * e.attach;
                *l0 = (p_s, axis(e, &p_s).0);
            }
        }
        let any = laws.iter().any(Option::is_some) || m.has_stops();
        Contacts { laws, reference, any }
    }

    /// `true` when the machine has a friction damper or a stop (else every force is zero).
    pub fn any(&self) -> bool {
        self.any
    }

    /// Each damper's Jenkins law (`None` for a viscous damper).
    pub fn laws(&self) -> &[Option<Jenkins<T>>; MAX_DAMPERS] {
        &self.laws
    }

    /// Each friction damper's elongation Δℓ and its rate Δℓ̇ (m, m/s; zeros for viscous dampers)
    /// and each stop's penetration δ and its rate δ̇ (m, m/s), at pose q and rate q̇: what an
    /// event-locating integrator watches.
    #[allow(clippy::type_complexity)]
    pub fn kinematics(&self, m: &Machine<T>, q: &Vec6<T>, qdot: &Vec6<T>) -> ([(T, T); MAX_DAMPERS], [(T, T); MAX_STOPS]) {
        let mut dampers = [(T::zero(), T::zero()); MAX_DAMPERS];
        let mut stops = [(T::zero(), T::zero()); MAX_STOPS];
        let r = q.fixed_rows::<3>(0).into_owned();
        let ang = q.fixed_rows::<3>(3).into_owned();
        let rdot = qdot.fixed_rows::<3>(0).into_owned();
        let rot = rotation_matrix(&ang);
        let w = omega_map(&ang) * qdot.fixed_rows::<3>(3).into_owned();
        for (i, (e, out)) in m.dampers().iter().zip(dampers.iter_mut()).enumerate() {
            if let (Some(Some(_)), Some(&(p_s, l_s)), Some(b)) = (self.laws.get(i), self.reference.get(i), e.world_end()) {
                let p = r + rot * e.attach;
                let pdot = rdot + rot * w.cross(&e.attach);
                let (l, ehat) = axis(e, &p);
                let den = l + l_s;
                let dl = if den > T::zero() { (p_s - p).dot(&((b - p) + (b - p_s))) / den } else { T::zero() };
                *out = (dl, -ehat.dot(&pdot));
            }
        }
        for (s, out) in m.stops().iter().zip(stops.iter_mut()) {
            let p = r + rot * s.attach;
            let pdot = rdot + rot * w.cross(&s.attach);
            let (d, n) = stop_approach(s, &(p - s.attach));
            *out = (d - s.clearance, n.dot(&pdot));
        }
        (dampers, stops)
    }

    /// The sliders, stops and damper forces at pose q (m, rad) and rate q̇, with each slider
    /// return-mapped from `sliders` (its state at the step's start).
    pub fn evaluate(&self, m: &Machine<T>, q: &Vec6<T>, qdot: &Vec6<T>, sliders: &Sliders<T>) -> ContactForces<T> {
        self.evaluate_on(m, q, qdot, sliders, None)
    }

    /// [`evaluate`](Self::evaluate) with every slider and stop held on a given branch
    /// ([`Jenkins::on_branch`]; a pushing stop's force k_c·δ + c_c·δ̇ is then not clamped, a
    /// released one is 0): the smooth problem the implicit step solves before it checks the
    /// branches against the return mapping.
    pub fn evaluate_on(
        &self,
        m: &Machine<T>,
        q: &Vec6<T>,
        qdot: &Vec6<T>,
        sliders: &Sliders<T>,
        frozen: Option<&Modes>,
    ) -> ContactForces<T> {
        let mut out = ContactForces {
            modes: Modes { sliders: [0; MAX_DAMPERS], stops: [false; MAX_STOPS] },
            wrench: (Vec3::zeros(), Vec3::zeros()),
            sliders: *sliders,
            damper_forces: [T::zero(); MAX_DAMPERS],
            stop_forces: [T::zero(); MAX_STOPS],
            gaps: [T::zero(); MAX_STOPS],
        };
        let r = q.fixed_rows::<3>(0).into_owned();
        let ang = q.fixed_rows::<3>(3).into_owned();
        let rdot = qdot.fixed_rows::<3>(0).into_owned();
        let rot = rotation_matrix(&ang);
        let rt = rot.transpose();
        let w = omega_map(&ang) * qdot.fixed_rows::<3>(3).into_owned();
        let nan = c::<T>(f64::NAN);
        for (i, e) in m.dampers().iter().enumerate() {
            let p = r + rot * e.attach;
            let pdot = rdot + rot * w.cross(&e.attach);
            let (l, ehat) = axis(e, &p);
            let dashpot = if e.form == Form::Axial { -(ehat.dot(&pdot)) * e.axial } else { nan };
            let mut tension = dashpot;
            if let (Some(law), Some(&(p_s, l_s)), Some(&s0), Some(b)) =
                (self.laws.get(i).copied().flatten(), self.reference.get(i), sliders.get(i), e.world_end())
            {
                let den = l + l_s;
                let dl = if den > T::zero() { (p_s - p).dot(&((b - p) + (b - p_s))) / den } else { T::zero() };
                let resp = match frozen.and_then(|f| f.sliders.get(i)) {
                    Some(&mode) => law.on_branch(dl, s0, mode),
                    None => law.map(dl, s0),
                };
                if let Some(s) = out.sliders.get_mut(i) {
                    *s = resp.slider;
                }
                if let Some(md) = out.modes.sliders.get_mut(i) {
                    *md = match (resp.slipping, resp.force > T::zero()) {
                        (false, _) => 0,
                        (true, true) => 1,
                        (true, false) => -1,
                    };
                }
                let fb = rt * (ehat * resp.force);
                out.wrench.0 += fb;
                out.wrench.1 += e.attach.cross(&fb);
                tension += resp.force;
            }
            if let Some(o) = out.damper_forces.get_mut(i) {
                *o = tension;
            }
        }
        for (i, s) in m.stops().iter().enumerate() {
            let p = r + rot * s.attach;
            let pdot = rdot + rot * w.cross(&s.attach);
            let (d, n) = stop_approach(s, &(p - s.attach));
            let delta = d - s.clearance;
            let push = s.stiffness * delta + s.damping * n.dot(&pdot);
            let (force, on) = match frozen.and_then(|f| f.stops.get(i)) {
                Some(&true) => (push, true),
                Some(&false) => (T::zero(), false),
                None if delta > T::zero() && push > T::zero() => (push, true),
                None => (T::zero(), false),
            };
            if let Some(o) = out.modes.stops.get_mut(i) {
                *o = on;
            }
            if force != T::zero() {
                let fb = rt * (n * (-force));
                out.wrench.0 += fb;
                out.wrench.1 += s.attach.cross(&fb);
            }
            if let (Some(f), Some(g)) = (out.stop_forces.get_mut(i), out.gaps.get_mut(i)) {
                *f = force;
                *g = -delta;
            }
        }
        out
    }
}

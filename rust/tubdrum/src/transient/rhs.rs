//! The first-order form of the equations of motion for the explicit integrators, with M factored
//! once (M is constant):
//!
//! q̈ = M⁻¹·(Q(θ, ω, ω̇) − (G(ω) + D)·q̇ − (A + ω̇·K_ω̇)·q)   (docs/theory.md, "Equations of motion")
//!
//! Everything M⁻¹ multiplies is precomputed, and Q is split by its dependence on θ:
//! with P(θ) = `forcing(θ, 1, 0)` = cos θ·P₀ + sin θ·P₁ (P₀ = P(0), P₁ = P(π/2)), the unbalance
//! force fₖ = Uₖ·(ω²·cos θₖ + ω̇·sin θₖ, 0, −ω²·sin θₖ + ω̇·cos θₖ) gives
//!
//! Q = ω²·(cos θ·P₀ + sin θ·P₁) + ω̇·(sin θ·P₀ − cos θ·P₁) + ω̇·Q_d,  Q_d = −J_p·e_β (drive reaction),
//!
//! so one evaluation costs one sin/cos pair and four 6×6 products (checked against
//! `Machine::forcing` in the tests).

use crate::error::{Error, Result};
use tubdrum_core::large_motion::{acceleration, Drive};
use tubdrum_core::assembly::{ALPHA, GAMMA};
use tubdrum_core::profile::{Profile, SpeedState};
use tubdrum_core::{Mat6, Vec6};

/// Precomputed M⁻¹-products of one machine under one profile.
#[derive(Clone, Debug)]
pub struct Rhs<'a> {
    /// The speed profile.
    pub profile: &'a Profile<f64>,
    minv: Mat6<f64>,
    minv_a: Mat6<f64>,
    minv_d: Mat6<f64>,
    m_alpha: Vec6<f64>,
    m_gamma: Vec6<f64>,
    m0: Vec6<f64>,
    m1: Vec6<f64>,
    md: Vec6<f64>,
    mw0: Vec6<f64>,
    mw1: Vec6<f64>,
    gravity: bool,
    general: Option<(Mat6<f64>, Mat6<f64>)>,
    jp: f64,
}

impl<'a> Rhs<'a> {
    /// Factors M and forms the products.
    pub fn new(model: &tubdrum_core::Machine<f64>, profile: &'a Profile<f64>) -> Result<Self> {
        let chol = nalgebra::Cholesky::new(model.mass_matrix())
            .ok_or_else(|| Error::Numerical("mass_matrix: not positive definite".into()))?;
        let minv = chol.inverse();
        // the unbalances' weight moments (gravity) do not scale with ω²: kept apart as cos θ·W₀ + sin θ·W₁
        let w0 = model.forcing_gravity_at(0.0);
        let w1 = model.forcing_gravity_at(core::f64::consts::FRAC_PI_2);
        let p0 = model.forcing(0.0, 1.0, 0.0) - w0;
        let p1 = model.forcing(core::f64::consts::FRAC_PI_2, 1.0, 0.0) - w1;
        // forcing(0, 0, 1) = (sin 0·P₀ − cos 0·P₁) + Q_d + W₀
        let qd = model.forcing(0.0, 0.0, 1.0) + p1 - w0;
        Ok(Rhs {
            profile,
            minv,
            minv_a: minv * model.stiffness_matrix(),
            minv_d: minv * model.damping_matrix(),
            m_alpha: minv.column(ALPHA).into_owned(),
            m_gamma: minv.column(GAMMA).into_owned(),
            m0: minv * p0,
            m1: minv * p1,
            md: minv * qd,
            mw0: minv * w0,
            mw1: minv * w1,
            gravity: model.equilibrium.is_some(),
            general: model.equilibrium.map(|eq| (minv * eq.gyroscopic_per_speed, minv * eq.k_omegadot)),
            jp: model.drum_polar_inertia,
        })
    }

    /// M⁻¹.
    pub fn minv(&self) -> &Mat6<f64> {
        &self.minv
    }

    /// M⁻¹·Q(θ, ω, ω̇).
    #[inline(always)]
    pub fn minv_forcing(&self, s: &SpeedState<f64>) -> Vec6<f64> {
        let (sn, cs) = s.theta.sin_cos();
        let (w2, wd) = (s.omega * s.omega, s.omegadot);
        let f = self.m0 * (cs * w2 + sn * wd) + self.m1 * (sn * w2 - cs * wd) + self.md * wd;
        if self.gravity {
            f + self.mw0 * cs + self.mw1 * sn
        } else {
            f
        }
    }

    /// q̈ at speed state `s`, displacement q and velocity v.
    #[inline(always)]
    pub fn accel_at(&self, s: &SpeedState<f64>, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64> {
        if let Some((minv_g1, minv_k)) = &self.general {
            // about a static equilibrium G and K_ω̇ are full matrices (Eᵀ·G_b·E, J_p·∂(Eᵀe_y)/∂q)
            return self.minv_forcing(s) - self.minv_d * v - self.minv_a * q - minv_g1 * (v * s.omega) - minv_k * (q * s.omegadot);
        }
        let jw = self.jp * s.omega;
        // M⁻¹G(ω)v = J_p·ω·(−v_γ·M⁻¹e_α + v_α·M⁻¹e_γ);  M⁻¹·ω̇K_ω̇·q = −ω̇·J_p·q_γ·M⁻¹e_α
        self.minv_forcing(s) - self.minv_d * v - self.minv_a * q
            + self.m_alpha * (jw * v[GAMMA] + s.omegadot * self.jp * q[GAMMA])
            - self.m_gamma * (jw * v[ALPHA])
    }

    /// q̈ at time t (right limit of ω̇ at a knot).
    #[inline(always)]
    pub fn accel(&self, t: f64, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64> {
        self.accel_at(&self.profile.state(t), q, v)
    }

    /// q̈ at time t with the left limit of ω̇ at a knot (stages that end a segment).
    #[inline(always)]
    pub fn accel_left(&self, t: f64, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64> {
        self.accel_at(&self.profile.state_left(t), q, v)
    }
}

/// A second-order system q̈ = f(t, q, q̇) for the explicit integrators.
pub trait SecondOrder {
    /// q̈ at t (right limit of ω̇ at a profile knot); NaN entries signal a failed evaluation.
    fn accel(&self, t: f64, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64>;
    /// q̈ at t with the left limit of ω̇ at a knot.
    fn accel_left(&self, t: f64, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64>;
}

impl SecondOrder for Rhs<'_> {
    #[inline(always)]
    fn accel(&self, t: f64, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64> {
        Rhs::accel(self, t, q, v)
    }
    #[inline(always)]
    fn accel_left(&self, t: f64, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64> {
        Rhs::accel_left(self, t, q, v)
    }
}

/// The exact (large-motion) equations of motion under a speed profile: q is the pose from the
/// drawn configuration ([`tubdrum_core::large_motion::acceleration`]).
#[derive(Clone, Copy, Debug)]
pub struct NonlinearRhs<'a> {
    /// The machine.
    pub model: &'a tubdrum_core::Machine<f64>,
    /// The speed profile.
    pub profile: &'a Profile<f64>,
    /// The end stops' contact forces (a function of the state), when the machine has stops. A
    /// machine with friction sliders does not run here: their state is not part of q.
    pub contacts: Option<tubdrum_core::friction::Contacts<f64>>,
}

impl NonlinearRhs<'_> {
    fn eval(&self, s: &SpeedState<f64>, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64> {
        let drive = Drive { theta: s.theta, omega: s.omega, omegadot: s.omegadot };
        let r = match &self.contacts {
            Some(c) => {
                let w = c.evaluate(self.model, q, v, &[0.0; tubdrum_core::model::MAX_DAMPERS]).wrench;
                tubdrum_core::large_motion::acceleration_with(self.model, q, v, &drive, &w)
            }
            None => acceleration(self.model, q, v, &drive),
        };
        r.unwrap_or_else(|_| Vec6::from_element(f64::NAN))
    }
}

impl SecondOrder for NonlinearRhs<'_> {
    #[inline(always)]
    fn accel(&self, t: f64, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64> {
        self.eval(&self.profile.state(t), q, v)
    }
    #[inline(always)]
    fn accel_left(&self, t: f64, q: &Vec6<f64>, v: &Vec6<f64>) -> Vec6<f64> {
        self.eval(&self.profile.state_left(t), q, v)
    }
}

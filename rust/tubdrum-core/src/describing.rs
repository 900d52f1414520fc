//! Describing function of a Jenkins friction element (the first harmonic of its Masing loop).
//!
//! A Jenkins element is a Coulomb slider of friction force F_f (N) in series with a mount of
//! stiffness k_m (N/m). Under an imposed elongation Δℓ(t) = X·cos τ (X ≥ 0, m) its force, once the
//! loop has formed, is the Masing loop: stuck (force k_m·(Δℓ − s)) until |force| = F_f, then
//! slipping at ±F_f. The first harmonic of that force is
//!
//! f₁(τ) = k_eq(X)·X·cos τ − k_q(X)·X·sin τ,  i.e.  f̂ = (k_eq + i·k_q)·X̂ for Δℓ = Re(X̂·e^{iτ}),
//!
//! with x_s = F_f/k_m (the elongation at which the slider breaks loose) and, for X > x_s,
//! cos β = 1 − 2·x_s/X (β ∈ (0, π), the phase at which slip starts after a reversal):
//!
//! - k_eq = (k_m/π)·(β − ½·sin 2β)  (in phase: the mount's share of stiffness, N/m);
//! - k_q = 4·F_f·(X − x_s)/(π·X²)  (in quadrature: the loop's area 4·F_f·(X − x_s) over π·X², N/m;
//!   the equivalent viscous damping at frequency ω is k_q/ω).
//!
//! For X ≤ x_s the element sticks: k_eq = k_m, k_q = 0. A rigid mount (k_m → ∞, x_s = 0) is pure
//! Coulomb friction: k_eq = 0 and k_q = 4·F_f/(π·X), the equivalent damping 4·F_f/(π·ω·X).
//!
//! The derivatives with respect to X, used by the harmonic balance's Newton Jacobian, are in
//! closed form too: dk_eq/dX = −4·k_m·(x_s/X)·sin β/(π·X), dk_q/dX = (4·F_f/π)·(2·x_s/X³ − 1/X²).

use crate::Real;

/// The slider-and-mount chain of a friction damper: F_f (N) and k_m (N/m, `None` = rigid mount).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jenkins<T> {
    /// F_f ≥ 0, N.
    pub force: T,
    /// k_m > 0, N/m; `None`: rigid mount (pure Coulomb slider).
    pub mount_stiffness: Option<T>,
}

/// The first-harmonic equivalent of a Jenkins element at one amplitude, with its derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Describing<T> {
    /// k_eq, N/m: in-phase part of f̂/X̂.
    pub stiffness: T,
    /// k_q, N/m: quadrature part of f̂/X̂ (dissipation; ≥ 0).
    pub quadrature: T,
    /// dk_eq/dX, N/m².
    pub d_stiffness: T,
    /// dk_q/dX, N/m².
    pub d_quadrature: T,
    /// `true` while the element sticks over the whole cycle (X ≤ x_s).
    pub stuck: bool,
}

impl<T: Real> Jenkins<T> {
    /// x_s = F_f/k_m, m: the elongation amplitude up to which the element sticks (0 for a rigid mount).
    pub fn stick_limit(&self) -> T {
        match self.mount_stiffness {
            Some(k) => self.force / k,
            None => T::zero(),
        }
    }

    /// The describing function at elongation amplitude `x` ≥ 0 (m); see the module docs.
    ///
    /// For a rigid mount at X = 0 the quadrature term is unbounded (the force's first harmonic is
    /// 4·F_f/π whatever the amplitude); it is returned as +∞ and the caller must not evaluate there.
    pub fn at(&self, x: T) -> Describing<T> {
        let zero = T::zero();
        let pi = T::pi();
        let four = crate::c::<T>(4.0);
        let x = x.abs();
        match self.mount_stiffness {
            Some(km) => {
                let xs = self.force / km;
                if x <= xs {
                    return Describing { stiffness: km, quadrature: zero, d_stiffness: zero, d_quadrature: zero, stuck: true };
                }
                let r = xs / x;
                let two = crate::c::<T>(2.0);
                let cb = T::one() - two * r;
                let cb = if cb < -T::one() { -T::one() } else if cb > T::one() { T::one() } else { cb };
                let beta = cb.acos();
                let sb = beta.sin();
                let k_eq = km / pi * (beta - sb * cb);
                let k_q = four * self.force * (x - xs) / (pi * x * x);
                let dk_eq = -four * km * r * sb / (pi * x);
                let dk_q = four * self.force / pi * (two * xs / (x * x * x) - T::one() / (x * x));
                Describing { stiffness: k_eq, quadrature: k_q, d_stiffness: dk_eq, d_quadrature: dk_q, stuck: false }
            }
            None => {
                if self.force == zero {
                    return Describing { stiffness: zero, quadrature: zero, d_stiffness: zero, d_quadrature: zero, stuck: false };
                }
                let k_q = four * self.force / (pi * x);
                let dk_q = -four * self.force / (pi * x * x);
                Describing { stiffness: zero, quadrature: k_q, d_stiffness: zero, d_quadrature: dk_q, stuck: false }
            }
        }
    }

    /// Energy dissipated per cycle at amplitude `x` (J): 4·F_f·(X − x_s) when slipping, else 0.
    /// Equals π·k_q·X² (the describing function dissipates what the loop does).
    pub fn dissipation_per_cycle(&self, x: T) -> T {
        let xs = self.stick_limit();
        let x = x.abs();
        if x <= xs {
            T::zero()
        } else {
            crate::c::<T>(4.0) * self.force * (x - xs)
        }
    }
}

/// How a linear analysis takes the friction dampers (their sliders).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FrictionState {
    /// The slider absent (it slides freely), the dashpot kept: the default linear model.
    #[default]
    Slipping,
    /// The slider stuck: the mount's stiffness k_m·ê·êᵀ acts along the damper's axis.
    Stuck,
}

impl FrictionState {
    /// The name results carry: "slipping" or "stuck".
    pub const fn name(self) -> &'static str {
        match self {
            FrictionState::Slipping => "slipping",
            FrictionState::Stuck => "stuck",
        }
    }
}

impl<T: Real> crate::Machine<T> {
    /// ê of damper `e` at the model's pose (the static equilibrium when there is one): the unit
    /// vector from the tub point to the damper's world end (the drawn direction without a pose).
    pub fn damper_axis(&self, e: &crate::model::Element<T>) -> crate::Vec3<T> {
        if let (Some(eq), Some(b)) = (&self.equilibrium, e.world_end()) {
            let d = b - crate::large_motion::point_position(&eq.pose, &e.attach);
            let n = d.norm();
            if n > T::zero() {
                return d / n;
            }
        }
        e.direction
    }

    /// J = êᵀ·∂p(r)/∂q of damper `e`: its elongation per unit q (m/m, m/rad).
    pub fn damper_row(&self, e: &crate::model::Element<T>) -> nalgebra::RowVector6<T> {
        self.damper_axis(e).transpose() * e.transfer
    }

    /// Σ k_m·Jᵀ·J over the friction dampers with a mount (N/m, N, N·m): what a stuck slider adds
    /// to A. A rigidly mounted slider has no finite stuck stiffness and adds nothing here; the
    /// analyses refuse the stuck state for it ([`Self::rigid_friction_damper`]).
    pub fn stuck_friction_stiffness(&self) -> crate::Mat6<T> {
        let mut a = crate::Mat6::zeros();
        for e in self.dampers() {
            if let Some(k) = e.friction.and_then(|f| f.mount_stiffness) {
                let j = self.damper_row(e);
                a += j.transpose() * j * k;
            }
        }
        a
    }

    /// The first friction damper with a rigid mount (no `mount_stiffness`), by index.
    pub fn rigid_friction_damper(&self) -> Option<usize> {
        self.dampers().iter().position(|e| e.friction.is_some_and(|f| f.mount_stiffness.is_none()))
    }

    /// The same machine with its friction dampers taken `state` in the linear analyses.
    pub fn with_friction_state(&self, state: FrictionState) -> Self {
        let mut m = *self;
        m.friction_state = state;
        m
    }
}

#[cfg(test)]
// tests index fixed arrays and compare floats directly
#[allow(clippy::indexing_slicing, clippy::float_cmp)]
mod tests {
    use super::*;

    /// The Masing loop's force at phase τ of Δℓ = X·cos τ, written from the loop's branches (not
    /// from the formulas above): descending branch from (X, F_f) for τ ∈ [0, π], ascending for
    /// τ ∈ [π, 2π]; each branch is stuck (slope k_m) until the force reaches ∓F_f.
    fn loop_force(j: &Jenkins<f64>, x: f64, tau: f64) -> f64 {
        let d = x * tau.cos();
        match j.mount_stiffness {
            Some(km) => {
                let f_top = (km * x).min(j.force);
                let t = tau.rem_euclid(2.0 * core::f64::consts::PI);
                if t <= core::f64::consts::PI {
                    (f_top - km * (x - d)).max(-j.force)
                } else {
                    (-f_top + km * (d + x)).min(j.force)
                }
            }
            None => {
                let v = -tau.sin();
                if v > 0.0 {
                    j.force
                } else {
                    -j.force
                }
            }
        }
    }

    /// First Fourier coefficients (a₁, b₁) of the loop force by the midpoint rule on n points:
    /// f ≈ a₁·cos τ + b₁·sin τ; then k_eq = a₁/X and k_q = −b₁/X.
    fn fourier(j: &Jenkins<f64>, x: f64, n: usize) -> (f64, f64) {
        let (mut a, mut b) = (0.0, 0.0);
        let h = 2.0 * core::f64::consts::PI / n as f64;
        for i in 0..n {
            let t = (i as f64 + 0.5) * h;
            let f = loop_force(j, x, t);
            a += f * t.cos() * h;
            b += f * t.sin() * h;
        }
        (a / core::f64::consts::PI, b / core::f64::consts::PI)
    }

    #[test]
    fn equals_the_loops_first_harmonic() {
        let j = Jenkins { force: 30.0, mount_stiffness: Some(4.0e4) };
        let xs = j.stick_limit();
        for &ratio in &[0.5, 1.0, 1.001, 1.3, 2.0, 5.0, 40.0] {
            let x = ratio * xs;
            let d = j.at(x);
            let (a1, b1) = fourier(&j, x, 200_000);
            let scale = 4.0e4;
            assert!((d.stiffness - a1 / x).abs() < 1e-6 * scale, "k_eq at X/x_s = {ratio}: {} vs {}", d.stiffness, a1 / x);
            assert!((d.quadrature + b1 / x).abs() < 1e-6 * scale, "k_q at X/x_s = {ratio}: {} vs {}", d.quadrature, -b1 / x);
        }
        let r = Jenkins { force: 30.0, mount_stiffness: None };
        for &x in &[1e-4, 1e-3, 1e-2] {
            let d = r.at(x);
            let (a1, b1) = fourier(&r, x, 200_000);
            assert!((d.stiffness - a1 / x).abs() < 1e-6 * d.quadrature);
            assert!((d.quadrature + b1 / x).abs() < 1e-6 * d.quadrature);
        }
    }

    /// The loop the time integration's return mapping ([`crate::friction::Jenkins::map`]) traces
    /// under Δℓ = X·cos τ, from a relaxed slider: its second cycle's first Fourier coefficients.
    #[test]
    fn equals_the_first_harmonic_of_the_return_mappings_loop() {
        let fr = crate::element::Friction { force: 30.0, mount_stiffness: Some(4.0e4) };
        let law = crate::friction::Jenkins::new(&fr);
        let j = Jenkins { force: 30.0, mount_stiffness: Some(4.0e4) };
        let xs = j.stick_limit();
        let n = 100_000usize;
        for &ratio in &[0.7, 1.5, 3.0, 20.0] {
            let x = ratio * xs;
            let h = 2.0 * core::f64::consts::PI / n as f64;
            let mut slider = 0.0;
            let (mut a, mut b) = (0.0, 0.0);
            for i in 0..2 * n {
                let t = (i as f64 + 1.0) * h;
                let r = law.map(x * t.cos(), slider);
                slider = r.slider;
                if i >= n {
                    a += r.force * t.cos() * h;
                    b += r.force * t.sin() * h;
                }
            }
            let (a1, b1) = (a / core::f64::consts::PI, b / core::f64::consts::PI);
            let d = j.at(x);
            // the return mapping is exact for steps that do not reverse inside: only the
            // rectangle rule's O(h) error is left
            assert!((d.stiffness - a1 / x).abs() < 1e-4 * 4.0e4, "k_eq at X/x_s = {ratio}: {} vs {}", d.stiffness, a1 / x);
            assert!((d.quadrature + b1 / x).abs() < 1e-4 * 4.0e4, "k_q at X/x_s = {ratio}: {} vs {}", d.quadrature, -b1 / x);
        }
    }

    #[test]
    fn dissipation_is_the_loop_area_and_derivatives_match_differences() {
        let j = Jenkins { force: 12.0, mount_stiffness: Some(2.0e4) };
        for &x in &[1e-3, 3e-3, 1e-2] {
            let d = j.at(x);
            let w = j.dissipation_per_cycle(x);
            assert!((w - core::f64::consts::PI * d.quadrature * x * x).abs() < 1e-12 * w.max(1.0));
            let h = 1e-7 * x;
            let (p, m) = (j.at(x + h), j.at(x - h));
            assert!((d.d_stiffness - (p.stiffness - m.stiffness) / (2.0 * h)).abs() < 1e-5 * (1.0 + d.d_stiffness.abs()));
            assert!((d.d_quadrature - (p.quadrature - m.quadrature) / (2.0 * h)).abs() < 1e-5 * (1.0 + d.d_quadrature.abs()));
        }
        // continuity at the stick limit
        let xs = j.stick_limit();
        let (a, b) = (j.at(xs), j.at(xs * (1.0 + 1e-12)));
        assert!((a.stiffness - b.stiffness).abs() < 1e-3 && b.quadrature < 1e-6);
    }
}

//! The static equilibrium: the stable minimum of the potential, by continuation in the load and a
//! globalised Newton step at each load.

use super::*;
use crate::error::{ErrorKind, Item, ModelError, Result};
use crate::model::Machine;
use crate::{c, Mat6, Real, Vec6};

/// The stable static minimum q_s of the potential (m, rad from the drawn configuration).
///
/// Continuation in the load λ ∈ [0, 1] (gravity and preloads scaled together) from q = 0, the
/// equilibrium at λ = 0; at each λ a Newton step on ∂V/∂q = 0 with the Hessian (shifted towards
/// the identity scale until it has a Cholesky factor, so the step descends) and a backtracking
/// Armijo search on V. The final Hessian must be positive definite: a saddle or a maximum is
/// refused ([`ErrorKind::NoStableEquilibrium`]).
pub fn static_equilibrium<T: Real>(m: &Machine<T>) -> Result<Vec6<T>> {
    let eps = T::default_epsilon();
    let tol_step: T = eps * c(64.0);
    let mut q = Vec6::zeros();
    let mut lam = T::zero();
    let mut dlam = c::<T>(0.25);
    let mut q_trial;
    while lam < T::one() {
        let target = (lam + dlam).min(T::one());
        q_trial = q;
        match newton_at_load(m, &mut q_trial, target, tol_step) {
            Ok(()) => {
                q = q_trial;
                lam = target;
                dlam = (dlam * c(2.0)).min(T::one());
            }
            Err(e) => {
                dlam *= c(0.5);
                if dlam < c(1e-6) {
                    return Err(e);
                }
            }
        }
    }
    let s = static_terms(m, &q, T::one());
    let h = s.hessian_elastic + s.hessian_geometric;
    if nalgebra::Cholesky::new(h).is_none() {
        return Err(ModelError::new(Item::System, "static equilibrium", ErrorKind::NoStableEquilibrium, f64::NAN));
    }
    Ok(q)
}

/// The force scale of the static problem at load λ: the weight plus every preload plus the
/// stiffest element's force over a metre (N), and the length scale: the farthest attachment (m).
pub(super) fn static_scales<T: Real>(m: &Machine<T>, load: T) -> (T, T) {
    let mut f = m.gravity * m.total_mass() * load;
    let mut l = T::one();
    for e in m.springs() {
        f += e.preload.abs() * load;
        l = l.max(e.attach.amax());
    }
    if f == T::zero() {
        f = T::one();
    }
    (f, l)
}

pub(super) fn newton_at_load<T: Real>(m: &Machine<T>, q: &mut Vec6<T>, load: T, tol_step: T) -> Result<()> {
    let no_conv = ModelError::new(Item::System, "static equilibrium", ErrorKind::NoConvergence, f64::NAN);
    let (f_scale, l_scale) = static_scales(m, load);
    // converged when every generalized force is at the rounding level of the load's Σ terms
    // (64 ε of it), or, within 4e4 ε of it, when Newton stops reducing it (rounding noise decides);
    // in f64 both are ~1e-14..1e-11 of the load, in f32 the tight test keeps iterating past 5e-3
    let scale = f_scale * l_scale * T::default_epsilon();
    let (tol_tight, tol_loose) = (scale * c(64.0), scale * c(4.0e4));
    let mut previous = T::max_value().unwrap_or(f_scale * l_scale);
    // a trust region: no Newton step moves the tub by more than 0.2 m or 0.2 rad
    let max_step: T = c(0.2);
    for _ in 0..80 {
        let s = static_terms(m, q, load);
        let g = s.gradient.amax();
        if g <= tol_tight || (g <= tol_loose && g > previous * c(0.5)) {
            return Ok(());
        }
        previous = g;
        let h = s.hessian_elastic + s.hessian_geometric;
        let diag_max = (0..6).filter_map(|i| h.get((i, i))).fold(T::zero(), |a, &v| a.max(v.abs()));
        let scale = if diag_max > T::zero() { diag_max } else { T::one() };
        // a Cholesky factor with pivots above 1e-10 of the scale; else shift towards the identity
        let mut shift = T::zero();
        let step = loop {
            let hs = h + Mat6::identity() * shift;
            if let Some(ch) = nalgebra::Cholesky::new(hs) {
                let l = ch.l();
                let min_pivot = (0..6).filter_map(|i| l.get((i, i))).fold(T::max_value().unwrap_or(scale), |a, &v| a.min(v));
                if min_pivot * min_pivot > scale * c(1e-10) {
                    break ch.solve(&(-s.gradient));
                }
            }
            shift = if shift == T::zero() { scale * c(1e-10) } else { shift * c(10.0) };
            if shift > scale * c(1e6) || !shift.is_finite() {
                return Err(ModelError::new(Item::System, "static equilibrium", ErrorKind::NoStableEquilibrium, f64::NAN));
            }
        };
        if !step.iter().all(|v| v.is_finite()) {
            return Err(no_conv);
        }
        let size = step.amax();
        let step = if size > max_step { step * (max_step / size) } else { step };
        if size <= tol_step * (T::one() + q.amax()) {
            *q += step;
            return Ok(());
        }
        // backtracking line search on V (Armijo, c₁ = 1e-4)
        let slope = s.gradient.dot(&step);
        let mut t = T::one();
        let mut accepted = false;
        for _ in 0..40 {
            let trial = *q + step * t;
            let v = static_terms(m, &trial, load).potential;
            let allowed = s.potential + slope * t * c(1e-4) + s.potential.abs() * T::default_epsilon() * c(16.0);
            if v.is_finite() && v <= allowed {
                *q = trial;
                accepted = true;
                break;
            }
            t *= c(0.5);
        }
        if !accepted {
            return Err(no_conv);
        }
        if q.iter().skip(4).take(1).any(|b| b.abs() > c(1.5)) {
            return Err(ModelError::new(Item::System, "static equilibrium", ErrorKind::NoStableEquilibrium, f64::NAN));
        }
    }
    Err(no_conv)
}


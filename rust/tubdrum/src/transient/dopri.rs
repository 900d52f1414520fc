//! Dormand–Prince 5(4) (Dormand & Prince 1980; Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4–5)
//! on the first-order system z = [q; q̇], ż = [q̇; q̈(t, q, q̇)] (any [`SecondOrder`] system: the
//! linear [`super::rhs::Rhs`] or the exact [`super::rhs::NonlinearRhs`]).
//!
//! - Order: the propagated solution is 5th order (local extrapolation), the embedded 4th-order
//!   solution only estimates the error; global error O(h⁵) at fixed step (measured in the tests).
//! - Error control: err = √(mean((eᵢ/scᵢ)²)), scᵢ = atolᵢ + rtol·max(|z₀ᵢ|, |z₁ᵢ|); a step is
//!   accepted when err ≤ 1; the next step follows Hairer's PI controller (β = 0.04, safety 0.9,
//!   step ratio in [0.2, 10]).
//! - Dense output: Hairer's 4th-order continuous extension (`contd5`), so values at `t_eval` cost
//!   no extra right-hand sides.
//! - The profile's knots (where ω̇ may jump) are step boundaries: the integrator restarts there, so
//!   the order is not lost to a kink in the forcing.

use super::rhs::SecondOrder;
use super::Stats;
use crate::error::{Error, Result};
use nalgebra::SVector;
use tubdrum_core::Vec6;

type Z = SVector<f64, 12>;

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// How the steps are chosen.
#[derive(Clone, Copy, Debug)]
pub enum Control {
    /// Adaptive with rtol and per-component atol (atol for q, atol for q̇).
    Adaptive {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance of q (m, rad).
        atol_q: f64,
        /// Absolute tolerance of q̇ (m/s, rad/s).
        atol_v: f64,
        /// First trial step, s.
        h0: f64,
    },
    /// Every step h (s), no error control (for order measurements).
    Fixed(f64),
}

/// ż at t; `left`: the left limit of ω̇ at a knot (every stage but the first of a step lies in
/// (t₀, t₁], inside the step's own segment).
#[inline(always)]
fn f<R: SecondOrder>(rhs: &R, t: f64, z: &Z, left: bool) -> Z {
    let q: Vec6<f64> = z.fixed_rows::<6>(0).into_owned();
    let v: Vec6<f64> = z.fixed_rows::<6>(6).into_owned();
    let a = if left { rhs.accel_left(t, &q, &v) } else { rhs.accel(t, &q, &v) };
    let mut out = Z::zeros();
    out.fixed_rows_mut::<6>(0).copy_from(&v);
    out.fixed_rows_mut::<6>(6).copy_from(&a);
    out
}

/// A system whose right-hand side switches between smooth branches (friction sliders sticking or
/// slipping, stops pushing or not): after each accepted step the integrator asks for the first
/// switch inside it, on the step's dense output, and restarts there on the new branch.
pub trait Events {
    /// The earliest switch time in [t₀, t₁] of an accepted step, given the dense output z(τ);
    /// `None`: the branches hold over the step.
    fn locate(&self, t0: f64, t1: f64, dense: &dyn Fn(f64) -> Z) -> Option<f64>;
    /// Switches the branch that ends at (t, z).
    fn switch(&self, t: f64, z: &Z);
}

/// Integrates from (0, z0) to `t_end` and calls `emit(t, z)` at every `t_eval` (sorted, in [0, t_end]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn integrate<R: SecondOrder, E: FnMut(usize, f64, &Z)>(
    rhs: &R,
    z0: Z,
    t_end: f64,
    breaks: &[f64],
    t_eval: &[f64],
    control: Control,
    max_steps: u64,
    emit: &mut E,
    cancel: crate::Cancel<'_>,
) -> Result<Stats> {
    integrate_with_events(rhs, None, z0, t_end, breaks, t_eval, control, max_steps, emit, cancel)
}

/// [`integrate`] of a switching system ([`Events`]): each accepted step is cut at its first switch,
/// the outputs up to it come from the dense output, and the integration restarts there (the
/// first-same-as-last stage recomputed on the new branch), so no step straddles a switch.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn integrate_with_events<R: SecondOrder, E: FnMut(usize, f64, &Z)>(
    rhs: &R,
    events: Option<&dyn Events>,
    z0: Z,
    t_end: f64,
    breaks: &[f64],
    t_eval: &[f64],
    control: Control,
    max_steps: u64,
    emit: &mut E,
    cancel: crate::Cancel<'_>,
) -> Result<Stats> {
    let mut stats = Stats::default();
    let mut next = 0usize;
    while next < t_eval.len() && t_eval[next] <= 0.0 {
        emit(next, t_eval[next], &z0);
        next += 1;
    }
    // Segment ends: knots inside (0, t_end), then t_end.
    let mut ends: Vec<f64> = breaks.iter().copied().filter(|&b| b > 0.0 && b < t_end).collect();
    ends.push(t_end);
    let mut t = 0.0;
    let mut z = z0;
    let mut h = match control {
        Control::Adaptive { h0, .. } => h0,
        Control::Fixed(h) => h,
    };
    let mut facold: f64 = 1e-4;
    for &tb in &ends {
        let mut k1 = f(rhs, t, &z, false);
        stats.n_rhs += 1;
        let mut last = false;
        while !last {
            if (stats.n_steps + stats.n_rejected) % super::CANCEL_EVERY == 0 {
                cancel.check()?;
            }
            if stats.n_steps + stats.n_rejected >= max_steps {
                return Err(Error::Resource(format!(
                    "the integration needed more than {max_steps} steps before t = {t:.6} s; \
                     loosen rtol or shorten t_end"
                )));
            }
            let mut hs = h;
            if t + hs >= tb - 1e-14 * tb.abs().max(1.0) {
                hs = tb - t;
                last = true;
            }
            let k2 = f(rhs, t + C2 * hs, &(z + k1 * (hs * A21)), true);
            let k3 = f(rhs, t + C3 * hs, &(z + (k1 * A31 + k2 * A32) * hs), true);
            let k4 = f(rhs, t + C4 * hs, &(z + (k1 * A41 + k2 * A42 + k3 * A43) * hs), true);
            let k5 = f(rhs, t + C5 * hs, &(z + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * hs), true);
            let k6 = f(rhs, if last { tb } else { t + hs }, &(z + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * hs), true);
            let z1 = z + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * hs;
            let t1 = if last { tb } else { t + hs };
            let k7 = f(rhs, t1, &z1, true);
            stats.n_rhs += 6;
            let accept = match control {
                Control::Fixed(_) => true,
                Control::Adaptive { rtol, atol_q, atol_v, .. } => {
                    let e = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * hs;
                    let mut s2 = 0.0;
                    for i in 0..12 {
                        let atol = if i < 6 { atol_q } else { atol_v };
                        let sc = atol + rtol * z[i].abs().max(z1[i].abs());
                        let r = e[i] / sc;
                        s2 += r * r;
                    }
                    let err = (s2 / 12.0).sqrt();
                    if !err.is_finite() {
                        return Err(Error::Numerical(format!(
                            "the solution became non-finite near t = {t:.6} s (an unstable system?)"
                        )));
                    }
                    // Hairer's PI step-size controller (dopri5: expo1 = 0.2 − 0.75·β, β = 0.04).
                    let fac11 = err.powf(0.17);
                    if err <= 1.0 {
                        let fac = (fac11 / facold.powf(0.04) / 0.9).clamp(0.1, 5.0);
                        facold = err.max(1e-4);
                        h = hs / fac;
                        true
                    } else {
                        h = hs / (fac11 / 0.9).min(5.0);
                        last = false;
                        false
                    }
                }
            };
            if !accept {
                stats.n_rejected += 1;
                continue;
            }
            stats.n_steps += 1;
            if let Some(ev) = events {
                let ydiff = z1 - z;
                let bspl = k1 * hs - ydiff;
                let r4 = ydiff - k7 * hs - bspl;
                let r5 = (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * hs;
                let (t0, z0s) = (t, z);
                let dense = |te: f64| {
                    let th = ((te - t0) / hs).clamp(0.0, 1.0);
                    if te >= t1 {
                        z1
                    } else {
                        super::dense::evaluate(&z0s, &[&ydiff, &bspl, &r4, &r5], th)
                    }
                };
                if let Some(ts) = ev.locate(t0, t1, &dense) {
                    let ts = ts.clamp(t0, t1);
                    while next < t_eval.len() && t_eval[next] <= ts {
                        emit(next, t_eval[next], &dense(t_eval[next]));
                        next += 1;
                    }
                    let zs = dense(ts);
                    ev.switch(ts, &zs);
                    t = ts;
                    z = zs;
                    k1 = f(rhs, t, &z, false);
                    stats.n_rhs += 1;
                    last = false;
                    if let Control::Fixed(hf) = control {
                        h = hf;
                    }
                    continue;
                }
            }
            if next < t_eval.len() && t_eval[next] <= t1 {
                // dense output coefficients (Hairer's contd5)
                let ydiff = z1 - z;
                let bspl = k1 * hs - ydiff;
                let r4 = ydiff - k7 * hs - bspl;
                let r5 = (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * hs;
                while next < t_eval.len() && t_eval[next] <= t1 {
                    let te = t_eval[next];
                    let th = ((te - t) / hs).clamp(0.0, 1.0);
                    // z + (ydiff + (bspl + (r4 + r5·θ₁)·θ)·θ₁)·θ
                    let ze = if te == t1 { z1 } else { super::dense::evaluate(&z, &[&ydiff, &bspl, &r4, &r5], th) };
                    emit(next, te, &ze);
                    next += 1;
                }
            }
            t = t1;
            z = z1;
            k1 = k7;
            if let Control::Fixed(hf) = control {
                h = hf;
            }
        }
    }
    while next < t_eval.len() {
        emit(next, t_eval[next], &z);
        next += 1;
    }
    Ok(stats)
}

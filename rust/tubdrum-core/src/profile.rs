//! Speed profiles ω(t) with the drum angle θ(t) = ∫₀ᵗ ω dt in closed form (no heap).
//!
//! docs/theory.md, "Frame and coordinates": the drum spins at ω(t) ≥ 0 (rad/s) about +Y with angle
//! θ(t) = ∫₀ᵗ ω dt, θ(0) = 0; the run-up terms need ω̇ = dω/dt (rad/s²).
//!
//! A profile is a table of knots (tᵢ, ωᵢ), tᵢ strictly increasing, held constant before the
//! first knot and after the last. Between knots, with h = tᵢ₊₁ − tᵢ, τ = (t − tᵢ)/h, Δ = ωᵢ₊₁ − ωᵢ:
//!
//! - [`Interpolation::Linear`] (ramps, piecewise-linear tables; ω is C⁰, ω̇ jumps at knots):
//!   ω = ωᵢ + Δ·τ,  ω̇ = Δ/h,  θ = θᵢ + h·(ωᵢ·τ + Δ·τ²/2)
//! - [`Interpolation::Smooth`] (cubic smoothstep s(τ) = 3τ² − 2τ³; ω is C¹, ω̇ = 0 at every knot):
//!   ω = ωᵢ + Δ·s(τ),  ω̇ = Δ·(6τ − 6τ²)/h,  θ = θᵢ + h·(ωᵢ·τ + Δ·(τ³ − τ⁴/2))
//!
//! Both give θᵢ₊₁ − θᵢ = h·(ωᵢ + ωᵢ₊₁)/2. The knot angles θᵢ are accumulated in `f64` at
//! construction, so θ(t) is exact to rounding and costs O(log n) per evaluation (a binary search
//! for the segment). In `f32` (firmware), θ loses absolute precision as it grows (about 1e-7·θ);
//! only sin θ and cos θ enter the forcing, so long runs in `f32` should restart the profile.
//!
//! Capacity is fixed: at most [`MAX_KNOTS`] knots.

use crate::error::{ErrorKind, Item, ModelError, Result};
use crate::{c, Real};

/// Most knots a [`Profile`] holds.
pub const MAX_KNOTS: usize = 64;

/// How ω varies between two knots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// Straight line: ω continuous, ω̇ piecewise constant.
    Linear,
    /// Cubic smoothstep: ω and ω̇ continuous (C¹), ω̇ = 0 at every knot.
    Smooth,
}

/// Drum angle, speed and acceleration at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedState<T> {
    /// θ = ∫₀ᵗ ω dt, rad.
    pub theta: T,
    /// ω, rad/s.
    pub omega: T,
    /// ω̇, rad/s².
    pub omegadot: T,
}

/// A validated speed profile (fixed capacity, `Copy`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Profile<T: Real> {
    times: [T; MAX_KNOTS],
    speeds: [T; MAX_KNOTS],
    angles: [T; MAX_KNOTS],
    n: usize,
    interpolation: Interpolation,
}

fn arg_err(field: &'static str, kind: ErrorKind, v: f64) -> ModelError {
    ModelError::new(Item::Argument, field, kind, v)
}

impl<T: Real> Profile<T> {
    /// Constant speed ω (rad/s, ≥ 0): θ = ω·t.
    pub fn constant(speed: f64) -> Result<Self> {
        Self::table(&[(0.0, speed)], Interpolation::Linear)
    }

    /// Linear ramp from `speed_start` at t = 0 to `speed_end` at t = `duration` (s, rad/s), then held.
    pub fn ramp(duration: f64, speed_start: f64, speed_end: f64) -> Result<Self> {
        Self::check_duration(duration)?;
        Self::table(&[(0.0, speed_start), (duration, speed_end)], Interpolation::Linear)
    }

    /// C¹ (smoothstep) ramp from `speed_start` at t = 0 to `speed_end` at t = `duration`, then held.
    pub fn smooth_ramp(duration: f64, speed_start: f64, speed_end: f64) -> Result<Self> {
        Self::check_duration(duration)?;
        Self::table(&[(0.0, speed_start), (duration, speed_end)], Interpolation::Smooth)
    }

    fn check_duration(duration: f64) -> Result<()> {
        if !duration.is_finite() {
            return Err(arg_err("duration", ErrorKind::NonFinite, duration));
        }
        if !(duration > 0.0) {
            return Err(arg_err("duration", ErrorKind::NonPositive, duration));
        }
        Ok(())
    }

    /// A table of knots (t in s, ω in rad/s): times finite and strictly increasing, speeds finite
    /// and ≥ 0, 1 ≤ n ≤ [`MAX_KNOTS`]. Errors name `profile.time` or `profile.speed`.
    pub fn table(points: &[(f64, f64)], interpolation: Interpolation) -> Result<Self> {
        if points.is_empty() {
            return Err(arg_err("profile", ErrorKind::Missing, f64::NAN));
        }
        if points.len() > MAX_KNOTS {
            return Err(arg_err("profile", ErrorKind::TooMany(MAX_KNOTS), points.len() as f64));
        }
        let mut prev = f64::NEG_INFINITY;
        for &(t, w) in points {
            if !t.is_finite() {
                return Err(arg_err("profile.time", ErrorKind::NonFinite, t));
            }
            if !w.is_finite() {
                return Err(arg_err("profile.speed", ErrorKind::NonFinite, w));
            }
            if w < 0.0 {
                return Err(arg_err("profile.speed", ErrorKind::Negative, w));
            }
            if !(t > prev) {
                // times must increase strictly
                return Err(arg_err("profile.time", ErrorKind::OutOfRange, t));
            }
            prev = t;
        }
        // Knot angles relative to knot 0, in f64: θᵢ₊₁ = θᵢ + h·(ωᵢ + ωᵢ₊₁)/2.
        let mut ang = [0.0f64; MAX_KNOTS];
        let mut acc = 0.0f64;
        for (a, pair) in ang.iter_mut().skip(1).zip(points.windows(2)) {
            if let &[(t0, w0), (t1, w1)] = pair {
                acc += (t1 - t0) * 0.5 * (w0 + w1);
                *a = acc;
            }
        }
        // Shift so that θ(0) = 0.
        let theta0 = eval_f64(points, &ang, interpolation, 0.0);
        let mut p = Profile {
            times: [T::zero(); MAX_KNOTS],
            speeds: [T::zero(); MAX_KNOTS],
            angles: [T::zero(); MAX_KNOTS],
            n: points.len(),
            interpolation,
        };
        let slots = p.times.iter_mut().zip(p.speeds.iter_mut()).zip(p.angles.iter_mut());
        for (((ts, ws), th), (&(t, w), &a)) in slots.zip(points.iter().zip(ang.iter())) {
            *ts = c(t);
            *ws = c(w);
            *th = c(a - theta0);
        }
        Ok(p)
    }

    /// The interpolation between knots.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// Knot times tᵢ, s.
    pub fn times(&self) -> &[T] {
        self.times.get(..self.n).unwrap_or(&[])
    }

    /// Knot speeds ωᵢ, rad/s.
    pub fn speeds(&self) -> &[T] {
        self.speeds.get(..self.n).unwrap_or(&[])
    }

    /// Knot angles θᵢ, rad.
    fn angles(&self) -> &[T] {
        self.angles.get(..self.n).unwrap_or(&[])
    }

    /// Knot i as (tᵢ, ωᵢ, θᵢ); `None` beyond the last knot.
    fn knot(&self, i: usize) -> Option<(T, T, T)> {
        Some((*self.times().get(i)?, *self.speeds().get(i)?, *self.angles().get(i)?))
    }

    /// True when ω is the same at every knot (then ω̇ ≡ 0 and θ = ω·t).
    pub fn is_constant(&self) -> bool {
        let s = self.speeds();
        match s.first() {
            Some(&w0) => s.iter().all(|&w| w == w0),
            None => true,
        }
    }

    /// Highest speed of the profile, rad/s.
    pub fn max_speed(&self) -> T {
        self.speeds().iter().fold(T::zero(), |a, &b| if b > a { b } else { a })
    }

    /// Highest |ω̇| of the profile, rad/s² (the smoothstep peaks at 1.5·|Δ|/h mid-segment).
    pub fn max_accel(&self) -> T {
        let f = match self.interpolation {
            Interpolation::Linear => T::one(),
            Interpolation::Smooth => c(1.5),
        };
        let mut m = T::zero();
        for (ws, ts) in self.speeds().windows(2).zip(self.times().windows(2)) {
            if let (&[w0, w1], &[t0, t1]) = (ws, ts) {
                let a = (w1 - w0).abs() / (t1 - t0) * f;
                if a > m {
                    m = a;
                }
            }
        }
        m
    }

    /// Index i of the segment [tᵢ, tᵢ₊₁) containing t; `None` before the first knot, n−1 after the last.
    fn segment(&self, t: T) -> Option<usize> {
        let ts = self.times();
        match ts.first() {
            Some(&t0) if !(t < t0) => {}
            _ => return None,
        }
        // largest i with tᵢ ≤ t
        let (mut lo, mut hi) = (0usize, ts.len());
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            match ts.get(mid) {
                Some(&tm) if tm <= t => lo = mid,
                _ => hi = mid,
            }
        }
        Some(lo)
    }

    /// θ(t) (rad), ω(t) (rad/s) and ω̇(t) (rad/s²), in closed form (module docs).
    ///
    /// At a knot where ω̇ jumps (linear tables), ω̇ is the value of the segment that starts there
    /// (the right limit); [`Profile::state_left`] gives the left limit.
    pub fn state(&self, t: T) -> SpeedState<T> {
        self.state_in(self.segment(t), t)
    }

    /// The left limit of [`Profile::state`]: at a knot tⱼ (j ≥ 1), ω̇ of the segment that ends
    /// there. An integrator stepping over [t₀, t₁] uses `state` at t₀ and `state_left` inside and
    /// at t₁, so a step that ends on a knot sees the forcing of its own segment.
    pub fn state_left(&self, t: T) -> SpeedState<T> {
        let seg = match self.segment(t) {
            Some(i) if i >= 1 && self.times().get(i) == Some(&t) => Some(i - 1),
            s => s,
        };
        self.state_in(seg, t)
    }

    /// True when t is a knot time at which ω̇ is discontinuous (a linear table's interior or end knot
    /// between segments of different slope).
    pub fn is_kink(&self, t: T) -> bool {
        match self.segment(t) {
            Some(i) if i >= 1 && self.times().get(i) == Some(&t) => {
                self.interpolation == Interpolation::Linear && self.state_in(Some(i - 1), t).omegadot != self.state(t).omegadot
            }
            _ => false,
        }
    }

    /// t moved onto the nearest knot when it lies within `tol` of one (else t unchanged): a
    /// fixed-step integrator whose accumulated time lands a rounding error off a knot uses it.
    pub fn snap_to_knot(&self, t: T, tol: T) -> T {
        let ts = self.times();
        let i = self.segment(t).unwrap_or(0);
        for j in [i, i + 1] {
            if let Some(&k) = ts.get(j) {
                if (k - t).abs() <= tol {
                    return k;
                }
            }
        }
        t
    }

    fn state_in(&self, seg: Option<usize>, t: T) -> SpeedState<T> {
        // ω held at knot (tᵢ, ωᵢ, θᵢ): before the first knot and after the last
        let hold = |(ti, wi, ai): (T, T, T)| SpeedState { theta: ai + wi * (t - ti), omega: wi, omegadot: T::zero() };
        let first = (self.times[0], self.speeds[0], self.angles[0]);
        // `segment` only gives i < n (were it not, the first knot would be held: no panic)
        let (k0, k1) = match seg {
            None => (first, None),
            Some(i) => (self.knot(i).unwrap_or(first), self.knot(i + 1)),
        };
        match k1 {
            None => hold(k0),
            Some((t1, w1, _)) => {
                let (t0, w0, a0) = k0;
                let h = t1 - t0;
                let d = w1 - w0;
                let tau = (t - t0) / h;
                match self.interpolation {
                    Interpolation::Linear => SpeedState {
                        theta: a0 + h * tau * (w0 + d * tau * c::<T>(0.5)),
                        omega: w0 + d * tau,
                        omegadot: d / h,
                    },
                    Interpolation::Smooth => {
                        let t2 = tau * tau;
                        let s = t2 * (c::<T>(3.0) - c::<T>(2.0) * tau);
                        let ds = c::<T>(6.0) * tau * (T::one() - tau);
                        let is = t2 * tau * (T::one() - tau * c::<T>(0.5));
                        SpeedState { theta: a0 + h * (w0 * tau + d * is), omega: w0 + d * s, omegadot: d * ds / h }
                    }
                }
            }
        }
    }

    /// θ(t), rad.
    pub fn theta(&self, t: T) -> T {
        self.state(t).theta
    }

    /// ω(t), rad/s.
    pub fn speed(&self, t: T) -> T {
        self.state(t).omega
    }

    /// ω̇(t), rad/s².
    pub fn accel(&self, t: T) -> T {
        self.state(t).omegadot
    }
}

/// θ(t) relative to knot 0, in f64, for the θ(0) = 0 shift at construction.
fn eval_f64(points: &[(f64, f64)], ang: &[f64; MAX_KNOTS], interp: Interpolation, t: f64) -> f64 {
    let Some(&(t0, w0)) = points.first() else { return 0.0 };
    if t < t0 {
        return w0 * (t - t0);
    }
    let mut i = 0;
    while matches!(points.get(i + 1), Some(&(tn, _)) if tn <= t) {
        i += 1;
    }
    // i < points.len() ≤ MAX_KNOTS by the loop above and `table`'s length check
    let (Some(&(ti, wi)), Some(&ai)) = (points.get(i), ang.get(i)) else { return 0.0 };
    let Some(&(t1, w1)) = points.get(i + 1) else { return ai + wi * (t - ti) };
    let h = t1 - ti;
    let d = w1 - wi;
    let tau = (t - ti) / h;
    match interp {
        Interpolation::Linear => ai + h * tau * (wi + 0.5 * d * tau),
        Interpolation::Smooth => ai + h * (wi * tau + d * tau * tau * tau * (1.0 - 0.5 * tau)),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// θ from the closed form against a fine composite Simpson quadrature of ω.
    fn check_theta(p: &Profile<f64>, t_end: f64) {
        let n = 20000;
        let h = t_end / n as f64;
        let mut acc = 0.0;
        for k in 0..n {
            let (a, b) = (k as f64 * h, (k + 1) as f64 * h);
            acc += h / 6.0 * (p.speed(a) + 4.0 * p.speed(0.5 * (a + b)) + p.speed(b));
        }
        let th = p.theta(t_end);
        assert!((th - acc).abs() <= 1e-9 * th.abs().max(1.0), "{th} vs {acc}");
    }

    #[test]
    fn theta_is_the_integral_of_speed() {
        let tab = [(0.0, 9.4), (4.0, 9.4), (7.0, 30.0), (12.0, 125.0), (20.0, 125.0), (25.0, 0.0)];
        for interp in [Interpolation::Linear, Interpolation::Smooth] {
            let p = Profile::<f64>::table(&tab, interp).unwrap();
            for t_end in [0.3, 5.5, 11.0, 24.0, 30.0] {
                check_theta(&p, t_end);
            }
        }
        let p = Profile::<f64>::table(&[(2.0, 3.0), (5.0, 10.0)], Interpolation::Linear).unwrap();
        assert!(p.theta(0.0).abs() < 1e-15);
        check_theta(&p, 7.0);
    }

    #[test]
    fn accel_is_the_derivative_of_speed() {
        let tab = [(0.0, 0.0), (3.0, 20.0), (10.0, 125.0)];
        for interp in [Interpolation::Linear, Interpolation::Smooth] {
            let p = Profile::<f64>::table(&tab, interp).unwrap();
            for &t in &[0.5, 2.0, 4.0, 9.0] {
                let e = 1e-6;
                let fd = (p.speed(t + e) - p.speed(t - e)) / (2.0 * e);
                assert!((fd - p.accel(t)).abs() < 1e-6 * (1.0 + fd.abs()));
            }
        }
        // Smooth: ω̇ continuous at the knots (zero there).
        let p = Profile::<f64>::table(&tab, Interpolation::Smooth).unwrap();
        assert!(p.accel(3.0 - 1e-9).abs() < 1e-6 && p.accel(3.0).abs() < 1e-12);
    }

    #[test]
    fn left_and_right_limits_at_a_kink() {
        let p = Profile::<f64>::table(&[(0.0, 0.0), (2.0, 10.0), (4.0, 10.0)], Interpolation::Linear).unwrap();
        assert_eq!(p.state(2.0).omegadot, 0.0);
        assert_eq!(p.state_left(2.0).omegadot, 5.0);
        assert!((p.state_left(2.0).theta - p.state(2.0).theta).abs() < 1e-14);
        assert!(p.is_kink(2.0) && !p.is_kink(1.0) && !p.is_kink(0.0));
        assert_eq!(p.state_left(4.0).omegadot, 0.0);
        assert!(!p.is_kink(4.0));
    }

    #[test]
    fn bad_tables_are_errors() {
        assert!(Profile::<f64>::table(&[], Interpolation::Linear).is_err());
        assert!(Profile::<f64>::table(&[(0.0, -1.0)], Interpolation::Linear).is_err());
        assert!(Profile::<f64>::table(&[(0.0, 1.0), (0.0, 2.0)], Interpolation::Linear).is_err());
        assert!(Profile::<f64>::table(&[(0.0, f64::NAN)], Interpolation::Linear).is_err());
        assert!(Profile::<f64>::ramp(0.0, 0.0, 1.0).is_err());
        let many = [(0.0, 0.0); MAX_KNOTS + 1];
        assert!(Profile::<f32>::table(&many, Interpolation::Linear).is_err());
    }
}

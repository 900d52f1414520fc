//! Synchronous (order-tracking) demodulation of a sensor signal against the drum angle.
//!
//! A sensor signal s sampled with the drum angle θ is written, per the theory manual's phase convention,
//!
//! s(θ) = s₀ + Re(Σₖ Yₖ·e^{ikθ}) + noise,  k = 1 … K
//!
//! and each block of n whole revolutions (Θ = 2π·n of drum angle) gives
//!
//! Yₖ = (1/(π·n))·∫ s·e^{−ikθ} dθ,  s₀ = (1/Θ)·∫ s dθ
//!
//! The integral is over the drum **angle**, not over time (a lock-in / Goertzel on θ): the
//! trapezoidal rule on the (possibly non-uniform) angle steps θⱼ₊₁ − θⱼ, with the block boundary
//! at exactly 2π·n found by linear interpolation between the two samples that straddle it. A
//! speed that drifts or ripples inside the block therefore changes only the angle weights, not
//! the orthogonality of the harmonics: the block always spans whole revolutions. For a steady
//! motion q(t) = Re(X·e^{iθ}) and a displacement sensor along n at r, Y₁ = nᵀ·T(r)·X.
//!
//! Noise estimate (Parseval over the block): σ² = (1/Θ)·∫ s² dθ − s₀² − Σₖ |Yₖ|²/2 (everything
//! not in s₀ and the K demodulated orders, so unmodelled orders count as noise), and the rms of
//! the complex error of each Yₖ for white noise is σ_Y = 2·σ/√N over N samples.
//!
//! Inputs: samples in signal units (m, m/s or m/s²), angles in rad, any representation (e.g. an
//! encoder angle wrapped to [0, 2π)): only the step θⱼ − θⱼ₋₁, wrapped to (−π, π], is used, and
//! e^{−ikθ} is taken from the sample's own angle, so nothing drifts over a long run. In `f32`,
//! pass a wrapped angle (an unwrapped f32 angle loses about 1e-7·θ rad of resolution).
//! The drum turns one way (θ increases); a step below 0 or a step ≥ π (fewer than two samples
//! per revolution: aliasing) is an error and restarts the block.

use super::{arg, finite_arg, positive_arg, to_f64};
use crate::error::{ErrorKind, Result};
use crate::{c, Complex, Real};

/// Most orders K a [`Demodulator`] tracks.
pub const MAX_HARMONICS: usize = 4;

/// Configuration of a [`Demodulator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DemodConfig<T> {
    /// Revolutions per block, n ≥ 1.
    pub revolutions: u32,
    /// Orders demodulated, 1 ≤ K ≤ [`MAX_HARMONICS`] (1: only the 1× amplitude).
    pub harmonics: usize,
    /// Time between samples, s (> 0): gives the block's duration and mean speed.
    pub sample_interval: T,
}

/// The result of one block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Harmonics<T: Real> {
    /// Yₖ for k = 1 … K (index k − 1), signal units, 0-to-peak: s = Re(Yₖ·e^{ikθ}).
    pub amplitudes: [Complex<T>; MAX_HARMONICS],
    /// K.
    pub n_harmonics: usize,
    /// s₀, the block mean over angle (signal units).
    pub mean: T,
    /// Mean speed Θ/duration over the block, rad/s.
    pub speed: T,
    /// Duration of the block, s.
    pub duration: T,
    /// Samples in the block, N (fractional: the boundary falls between samples).
    pub samples: T,
    /// σ, rms of what is left after s₀ and the K orders (signal units).
    pub noise: T,
    /// σ_Y = 2σ/√N, rms of the complex error of each Yₖ for white noise (signal units).
    pub sigma: T,
    /// (max − min)/mean of the angle step over the block: the speed's relative variation.
    pub speed_variation: T,
}

impl<T: Real> Harmonics<T> {
    /// Yₖ for order k (1-based); `None` when k is 0 or beyond K.
    pub fn order(&self, k: usize) -> Option<Complex<T>> {
        if k == 0 || k > self.n_harmonics {
            return None;
        }
        self.amplitudes.get(k - 1).copied()
    }
}

/// Streaming demodulator: O(K) work per sample, no buffers.
#[derive(Clone, Copy, Debug)]
pub struct Demodulator<T: Real> {
    cfg: DemodConfig<T>,
    /// Previous sample and its angle (raw, as given).
    prev: Option<(T, T)>,
    /// Angle covered in this block so far, rad.
    covered: T,
    /// ∫ s·e^{−ikθ} dθ for k = 0 … K.
    sums: [Complex<T>; MAX_HARMONICS + 1],
    /// ∫ s² dθ.
    sum_sq: T,
    /// Sample intervals in this block (fractional).
    intervals: T,
    dmin: T,
    dmax: T,
}

/// e^{−ikθ} for k = 0 … K from one sine/cosine and complex powers.
fn phasors<T: Real>(theta: T, k_max: usize) -> [Complex<T>; MAX_HARMONICS + 1] {
    let e1 = Complex::new(theta.cos(), -theta.sin());
    let mut out = [Complex::new(T::one(), T::zero()); MAX_HARMONICS + 1];
    let mut prev = Complex::new(T::one(), T::zero());
    for o in out.iter_mut().take(k_max.min(MAX_HARMONICS) + 1).skip(1) {
        *o = prev * e1;
        prev = *o;
    }
    out
}

impl<T: Real> Demodulator<T> {
    /// A demodulator. Errors: `revolutions` NonPositive (0), `harmonics` OutOfRange,
    /// `sample_interval` NonFinite / NonPositive.
    pub fn new(cfg: DemodConfig<T>) -> Result<Self> {
        if cfg.revolutions == 0 {
            return Err(arg("revolutions", ErrorKind::NonPositive, 0.0));
        }
        if cfg.harmonics == 0 || cfg.harmonics > MAX_HARMONICS {
            return Err(arg("harmonics", ErrorKind::OutOfRange, cfg.harmonics as f64));
        }
        positive_arg("sample_interval", cfg.sample_interval)?;
        let z = T::zero();
        Ok(Demodulator {
            cfg,
            prev: None,
            covered: z,
            sums: [Complex::new(z, z); MAX_HARMONICS + 1],
            sum_sq: z,
            intervals: z,
            dmin: T::max_value().unwrap_or(T::one()),
            dmax: z,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DemodConfig<T> {
        &self.cfg
    }

    /// Drops the current block and the previous sample (e.g. after a speed step).
    pub fn reset(&mut self) {
        self.prev = None;
        self.clear_block();
    }

    fn clear_block(&mut self) {
        let z = T::zero();
        self.covered = z;
        self.sums = [Complex::new(z, z); MAX_HARMONICS + 1];
        self.sum_sq = z;
        self.intervals = z;
        self.dmin = T::max_value().unwrap_or(T::one());
        self.dmax = z;
    }

    /// Adds the trapezoid of the interval from (s_a, θ_a) to (s_b, θ_b) of angle step d and
    /// `frac` sample intervals.
    fn add_interval(&mut self, sa: T, ta: T, sb: T, tb: T, d: T, frac: T) {
        let k = self.cfg.harmonics;
        let pa = phasors(ta, k);
        let pb = phasors(tb, k);
        let half = d * c::<T>(0.5);
        for ((s, &a), &b) in self.sums.iter_mut().zip(pa.iter()).zip(pb.iter()).take(k + 1) {
            *s += (a * sa + b * sb) * half;
        }
        self.sum_sq += (sa * sa + sb * sb) * half;
        self.intervals += frac;
        self.covered += d;
    }

    fn finish(&self) -> Harmonics<T> {
        let k = self.cfg.harmonics;
        let theta = self.covered;
        let z = T::zero();
        let n_rev: T = c(self.cfg.revolutions as f64);
        let norm = T::one() / (T::pi() * n_rev);
        let mut amplitudes = [Complex::new(z, z); MAX_HARMONICS];
        let mut power = z;
        let [s0, orders @ ..] = &self.sums;
        for (a, &s) in amplitudes.iter_mut().zip(orders.iter()).take(k) {
            *a = s * norm;
            power += a.norm_sqr() * c::<T>(0.5);
        }
        let mean = s0.re / theta;
        let var = self.sum_sq / theta - mean * mean - power;
        let var = if var > z { var } else { z };
        let noise = var.sqrt();
        let samples = self.intervals;
        let duration = samples * self.cfg.sample_interval;
        let sigma = if samples > z { c::<T>(2.0) * noise / samples.sqrt() } else { z };
        let mean_step = if samples > z { theta / samples } else { z };
        let speed_variation = if mean_step > z { (self.dmax - self.dmin) / mean_step } else { z };
        Harmonics {
            amplitudes,
            n_harmonics: k,
            mean,
            speed: theta / duration,
            duration,
            samples,
            noise,
            sigma,
            speed_variation,
        }
    }

    /// Feeds one sample s (signal units) taken at drum angle θ (rad). Returns the block's
    /// [`Harmonics`] when this sample completes n revolutions, else `None`.
    ///
    /// Errors (the block restarts at this sample): `sample` / `theta` NonFinite; `theta`
    /// OutOfRange when the wrapped step is < 0 (drum turning back) or ≥ π (aliasing).
    pub fn push(&mut self, sample: T, theta: T) -> Result<Option<Harmonics<T>>> {
        if let Err(e) = finite_arg("sample", sample).and_then(|_| finite_arg("theta", theta)) {
            self.reset();
            return Err(e);
        }
        let Some((sp, tp)) = self.prev else {
            self.prev = Some((sample, theta));
            return Ok(None);
        };
        let two_pi = T::two_pi();
        let mut d = theta - tp;
        // wrap to (−π, π]
        d -= two_pi * ((d + T::pi()) / two_pi).floor();
        if d == -T::pi() {
            d = T::pi();
        }
        if d < T::zero() || d >= T::pi() {
            self.reset();
            self.prev = Some((sample, theta));
            return Err(arg("theta", ErrorKind::OutOfRange, to_f64(d)));
        }
        self.prev = Some((sample, theta));
        if d < self.dmin {
            self.dmin = d;
        }
        if d > self.dmax {
            self.dmax = d;
        }
        let target = two_pi * c::<T>(self.cfg.revolutions as f64);
        let remaining = target - self.covered;
        if d < remaining {
            self.add_interval(sp, tp, sample, theta, d, T::one());
            return Ok(None);
        }
        // The block boundary falls in this interval at fraction λ: split it there.
        let lam = if d > T::zero() { remaining / d } else { T::one() };
        let sb = sp + (sample - sp) * lam;
        let tb = tp + remaining;
        self.add_interval(sp, tp, sb, tb, remaining, lam);
        let out = self.finish();
        self.clear_block();
        let rest = d - remaining;
        if rest > T::zero() {
            self.add_interval(sb, tb, sample, theta, rest, T::one() - lam);
            self.dmin = d;
            self.dmax = d;
        }
        Ok(Some(out))
    }
}

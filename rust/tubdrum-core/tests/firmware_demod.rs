//! Synchronous demodulation on the drum angle: exact on whole revolutions whatever the
//! speed does inside the block, the model's phase convention, an honest noise estimate.
#![allow(clippy::unwrap_used)]

#[path = "firmware_sim.rs"]
mod sim;

use sim::*;
use std::f64::consts::PI;
use tubdrum_core::firmware::demod::{DemodConfig, Demodulator, MAX_HARMONICS};
use tubdrum_core::firmware::{Quantity, Sensor};
use tubdrum_core::Complex;

/// A signal s = s₀ + Re(Y₁e^{iθ}) + Re(Y₂e^{2iθ}) with θ from a speed that drifts by 30 % within
/// a block and samples uniform in time: the angle integral returns Y₁, Y₂, s₀; a plain time DFT
/// over the same samples would not (the block is not a whole number of periods in time).
#[test]
fn exact_under_speed_drift() {
    let (y1, y2, s0) = (Complex::new(0.3, -1.2), Complex::new(-0.05, 0.2), 0.7);
    let dt = 1e-3;
    let cfg = DemodConfig { revolutions: 3, harmonics: 2, sample_interval: dt };
    let mut d = Demodulator::new(cfg).unwrap();
    // ω(t) = 20·(1 + 0.3·t), θ = 20·(t + 0.15·t²)
    let theta = |t: f64| 20.0 * (t + 0.15 * t * t);
    let mut got = Vec::new();
    for k in 0..4000 {
        let t = k as f64 * dt;
        let th = theta(t);
        let e = Complex::from_polar(1.0, th);
        let s = s0 + (y1 * e).re + (y2 * e * e).re;
        if let Some(h) = d.push(s, th.rem_euclid(2.0 * PI)).unwrap() {
            got.push(h);
        }
    }
    assert!(got.len() >= 3);
    for h in &got {
        // trapezoidal rule on the angle steps: error O(Δθ²·ω̇/ω) — here Δθ ≈ 0.02–0.04 rad
        assert!((h.amplitudes[0] - y1).norm() < 1e-4 * y1.norm(), "{:?}", h.amplitudes[0]);
        assert!((h.amplitudes[1] - y2).norm() < 1e-4 * y1.norm());
        assert!((h.mean - s0).abs() < 1e-4 * y1.norm());
        assert!(h.noise < 1e-3 * y1.norm());
        assert!(h.speed_variation > 0.0);
    }
    // block mean speed = 3 revolutions over the block's duration
    let h = got[0];
    assert!((h.speed * h.duration - 6.0 * PI).abs() < 1e-9);
}

/// White noise of rms σ: the noise estimate is σ and the reported σ_Y = 2σ/√N matches the
/// scatter of Y₁ over many blocks.
#[test]
fn noise_estimate_matches_the_scatter() {
    let sigma = 0.1;
    let y1 = Complex::new(1.0, 0.5);
    let cfg = DemodConfig { revolutions: 2, harmonics: 1, sample_interval: 1e-3 };
    let mut d = Demodulator::new(cfg).unwrap();
    let mut rng = Rng(99);
    let (mut sum_err2, mut sum_sig2, mut sum_noise, mut n) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..400_000 {
        let th = 31.0 * k as f64 * 1e-3;
        let s = (y1 * Complex::from_polar(1.0, th)).re + sigma * rng.normal();
        if let Some(h) = d.push(s, th).unwrap() {
            sum_err2 += (h.amplitudes[0] - y1).norm_sqr();
            sum_sig2 += h.sigma * h.sigma;
            sum_noise += h.noise;
            n += 1.0;
        }
    }
    let (rms_err, rms_sig) = ((sum_err2 / n).sqrt(), (sum_sig2 / n).sqrt());
    // n ≈ 1000 blocks: the rms of the scatter is known to about 1/√(2n) ≈ 2 %
    assert!((rms_err / rms_sig - 1.0).abs() < 0.1, "scatter {rms_err} vs σ_Y {rms_sig}");
    assert!((sum_noise / n / sigma - 1.0).abs() < 0.05);
}

/// The phase convention is the model's: a displacement probe along n at r on a steady-running
/// tub (time model) reads Y₁ = nᵀ·T(r)·X.
#[test]
fn phase_convention_matches_the_steady_state() {
    let m = machine_with(&[(0.185, 0.05, 70.0)]);
    let w = 350.0 * PI / 30.0;
    let sensors = [
        Sensor::new([0.0, 0.175, 0.30], [1.0, 0.0, 0.0], Quantity::Displacement).unwrap(),
        Sensor::new([0.1, -0.175, 0.30], [0.0, 0.0, 1.0], Quantity::Velocity).unwrap(),
        Sensor::new([0.0, 0.175, 0.30], [0.0, 0.6, 0.8], Quantity::Acceleration).unwrap(),
    ];
    let d = Dwell { ripple: 0.0, noise: 0.0, encoder_counts: 0, ..Dwell::at(w) };
    let meas = measure(&m, &sensors, &d, &mut Rng(1));
    let x = tubdrum_core::harmonic::HarmonicSystem::new(&m).response(w).unwrap();
    for me in &meas {
        let model = me.sensor.reading(w, &x);
        // Newmark with 128 steps per period: relative error ≈ (2π/128)²/12 ≈ 2e-4
        assert!((me.amplitude - model).norm() < 1e-3 * model.norm(), "{:?} vs {model}", me.amplitude);
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let ok = DemodConfig { revolutions: 1, harmonics: 1, sample_interval: 1e-3 };
    assert_eq!(Demodulator::new(DemodConfig { revolutions: 0, ..ok }).unwrap_err().field, "revolutions");
    assert_eq!(Demodulator::new(DemodConfig { harmonics: 0, ..ok }).unwrap_err().field, "harmonics");
    assert_eq!(Demodulator::new(DemodConfig { harmonics: MAX_HARMONICS + 1, ..ok }).unwrap_err().field, "harmonics");
    assert_eq!(Demodulator::new(DemodConfig { sample_interval: f64::NAN, ..ok }).unwrap_err().field, "sample_interval");
    assert_eq!(Demodulator::new(DemodConfig { sample_interval: 0.0, ..ok }).unwrap_err().field, "sample_interval");
    let mut d = Demodulator::new(ok).unwrap();
    assert_eq!(d.push(f64::NAN, 0.0).unwrap_err().field, "sample");
    assert_eq!(d.push(0.0, f64::INFINITY).unwrap_err().field, "theta");
    d.push(0.0, 1.0).unwrap();
    assert_eq!(d.push(0.0, 0.9).unwrap_err().field, "theta"); // turning back
    d.push(0.0, 1.0).unwrap();
    assert_eq!(d.push(0.0, 1.0 + 3.5).unwrap_err().field, "theta"); // > π per sample (wraps backwards)
}

//! Firmware example: a `#![no_std]` static library with no allocator and `panic = "abort"` that
//! links `tubdrum-core` and exposes a C ABI a controller's main loop could call.
//!
//! - [`tubdrum_fw_reference_response`]: steady-state excursion of the front edge of the tub.
//! - [`tubdrum_fw_estimate_and_limit`]: the issue-9 loop on synthetic samples — two dwells
//!   (300 and 400 rpm) with speed ripple and noise, four accelerometer channels demodulated on
//!   the drum angle, the two-plane unbalance estimate, and the safe top speed for a clearance
//!   and a transmitted-force limit. Everything in `f32` (a Cortex-M4F's FPU), on the stack.
//! - [`tubdrum_fw_twin_run`]: the digital twin over `n` steps of a run-up; returns the largest
//!   excursion (for timing the per-step cost on a target).
#![no_std]

use core::panic::PanicInfo;
use tubdrum_core::firmware::demod::{DemodConfig, Demodulator};
use tubdrum_core::firmware::estimate::{estimate_unbalance, EstimateConfig, Measurement};
use tubdrum_core::firmware::limit::{safe_top_speed, Advice, LimitSpec};
use tubdrum_core::firmware::reference::{reference_builder, reference_machine, DRUM_LENGTH, FRONT_EDGE_TOP};
use tubdrum_core::firmware::twin::Twin;
use tubdrum_core::firmware::{orbit_peak, point_amplitude, Quantity, Sensor};
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::model::UnbalanceSpec;
use tubdrum_core::profile::SpeedState;
use tubdrum_core::stepper::Scheme;
use tubdrum_core::{Complex, Vec3, Vec6};

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

/// Steady-state 0-peak excursion (m) of the front edge top (0, 0.175, 0.30) m at drum speed
/// `omega` (rad/s) for an unbalance `unbalance` (kg·m) at the drum centre. Negative on error.
#[no_mangle]
pub extern "C" fn tubdrum_fw_reference_response(omega: f32, unbalance: f32) -> f32 {
    let machine = match reference_machine::<f32>(unbalance as f64, 0.0, 0.0) {
        Ok(m) => m,
        Err(_) => return -1.0,
    };
    match HarmonicSystem::new(&machine).response(omega) {
        Ok(x) => orbit_peak(&point_amplitude(&Vec3::new(0.0, 0.175, 0.30), &x)),
        Err(_) => -2.0,
    }
}

/// The result of [`tubdrum_fw_estimate_and_limit`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct TubdrumFwResult {
    /// 0 on success; negative: which step failed (-1 model, -2 demodulation, -3 estimate, -4 limit).
    pub error: i32,
    /// Estimated static unbalance |S|, kg·m.
    pub amount: f32,
    /// Its phase, rad.
    pub phase: f32,
    /// Its axial plane, m.
    pub axial: f32,
    /// 1σ of the amount, kg·m.
    pub amount_sigma: f32,
    /// Flags: bit 0 ill-conditioned, 1 near resonance, 2 low signal, 3 poor fit.
    pub flags: u32,
    /// Allowed top speed, rad/s.
    pub top_speed: f32,
    /// 0 proceed, 1 reduced speed, 2 redistribute.
    pub advice: i32,
}

/// xorshift32: the synthetic sensor noise (uniform, rms 1/√3 of the amplitude given).
struct Noise(u32);
impl Noise {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 as f32 / u32::MAX as f32) * 2.0 - 1.0
    }
}

/// Measurement capacity: 2 dwells × 4 channels × 6 blocks.
const MAX_MEAS: usize = 48;

/// Runs measure → estimate → limit on synthetic samples of a true unbalance `amount` (kg·m) in
/// plane `axial` (m) at `phase_deg`, with noise `noise` (m/s², uniform amplitude) and ±2 % speed
/// ripple; then the safe top speed (≤ `top_speed` rad/s) for `clearance` (m) at the front edge
/// top and `force_limit` (N), with the useful speed `useful_speed` (rad/s).
#[no_mangle]
pub extern "C" fn tubdrum_fw_estimate_and_limit(
    amount: f32,
    axial: f32,
    phase_deg: f32,
    noise: f32,
    clearance: f32,
    force_limit: f32,
    top_speed: f32,
    useful_speed: f32,
) -> TubdrumFwResult {
    let mut out = TubdrumFwResult::default();
    // the controller's model: the reference machine without unbalance
    let Ok(model) = reference_builder::<f32>().and_then(|b| b.build()) else {
        out.error = -1;
        return out;
    };
    // the "true" machine that produces the synthetic samples
    let truth = match reference_builder::<f32>().and_then(|mut b| {
        b.add_unbalance(&UnbalanceSpec {
            amount: Some(amount as f64),
            axial: Some(axial as f64),
            phase_deg: phase_deg as f64,
            ..UnbalanceSpec::default()
        })?;
        b.build()
    }) {
        Ok(m) => m,
        Err(_) => {
            out.error = -1;
            return out;
        }
    };
    let mut sensors = [Sensor { point: Vec3::zeros(), direction: Vec3::zeros(), quantity: Quantity::Acceleration }; 4];
    let mut k = 0;
    for y in [0.175f32, -0.175] {
        for d in [[1.0f32, 0.0, 0.0], [0.0, 0.0, 1.0]] {
            match Sensor::new([0.0, y, 0.30], d, Quantity::Acceleration) {
                Ok(s) => sensors[k] = s,
                Err(_) => {
                    out.error = -1;
                    return out;
                }
            }
            k += 1;
        }
    }
    let zero = Measurement { sensor: sensors[0], speed: 1.0, amplitude: Complex::new(0.0, 0.0), sigma: 0.0 };
    let mut meas = [zero; MAX_MEAS];
    let mut n_meas = 0;
    let sys = HarmonicSystem::new(&truth);
    let mut rng = Noise(0x1234_5678);
    let two_pi = core::f32::consts::PI * 2.0;
    for rpm in [300.0f32, 400.0] {
        let w0 = rpm * core::f32::consts::PI / 30.0;
        let Ok(x) = sys.response(w0) else {
            out.error = -2;
            return out;
        };
        let y: [Complex<f32>; 4] = core::array::from_fn(|j| sensors[j].reading(w0, &x));
        let dt = two_pi / w0 / 128.0;
        let cfg = DemodConfig { revolutions: 4, harmonics: 1, sample_interval: dt };
        let Ok(d0) = Demodulator::new(cfg) else {
            out.error = -2;
            return out;
        };
        let mut demods = [d0; 4];
        let mut theta = 0.0f32;
        for step in 0..(24 * 128) {
            let t = step as f32 * dt;
            let w = w0 * (1.0 + 0.02 * libm_sin(two_pi * t * w0 / (two_pi * 3.7)));
            theta = (theta + w * dt) % two_pi;
            let e = Complex::new(libm_cos(theta), libm_sin(theta));
            for j in 0..4 {
                let s = (y[j] * e).re + noise * rng.next();
                match demods[j].push(s, theta) {
                    Ok(Some(h)) if n_meas < MAX_MEAS => {
                        meas[n_meas] =
                            Measurement { sensor: sensors[j], speed: h.speed, amplitude: h.amplitudes[0], sigma: h.sigma };
                        n_meas += 1;
                    }
                    Ok(_) => {}
                    Err(_) => {
                        out.error = -2;
                        return out;
                    }
                }
            }
        }
    }
    let cfg = EstimateConfig::drum_ends(&model, DRUM_LENGTH as f32);
    let Ok(est) = estimate_unbalance(&model, &meas[..n_meas], &cfg) else {
        out.error = -3;
        return out;
    };
    out.amount = est.amount;
    out.phase = est.phase;
    out.axial = est.axial;
    out.amount_sigma = est.amount_sigma;
    let f = est.flags;
    out.flags = f.ill_conditioned as u32
        | (f.near_resonance as u32) << 1
        | (f.low_signal as u32) << 2
        | (f.poor_fit as u32) << 3;
    let p = FRONT_EDGE_TOP;
    let spec = LimitSpec::new([p[0] as f32, p[1] as f32, p[2] as f32], clearance, force_limit, top_speed, useful_speed);
    let Ok(lim) = safe_top_speed(&model, &est.forcing_shape(&model), &spec) else {
        out.error = -4;
        return out;
    };
    out.top_speed = lim.top_speed;
    out.advice = match lim.advice {
        Advice::Proceed => 0,
        Advice::ReducedSpeed => 1,
        Advice::Redistribute => 2,
    };
    out
}

/// Runs the digital twin of the reference machine (f32, Newmark, h = 1 ms) for `n` steps of a
/// run-up at `accel` rad/s² from rest and returns the largest excursion of the front edge top, m
/// (negative on error).
#[no_mangle]
pub extern "C" fn tubdrum_fw_twin_run(n: u32, accel: f32) -> f32 {
    let Ok(m) = reference_machine::<f32>(0.185, 0.0, 0.0) else { return -1.0 };
    let h = 1e-3f32;
    let Ok(mut twin) = Twin::new(&m, &m.forcing_shape(), Scheme::newmark_average(), h) else { return -1.0 };
    let sp = |t: f32| SpeedState { theta: (0.5 * accel * t * t) % (2.0 * core::f32::consts::PI), omega: accel * t, omegadot: accel };
    let Ok(mut s) = twin.start(0.0, Vec6::zeros(), Vec6::zeros(), sp(0.0)) else { return -1.0 };
    let tp = tubdrum_core::assembly::point_transfer(&Vec3::new(0.0f32, 0.175, 0.30));
    let mut best = 0.0f32;
    for k in 1..=n {
        if twin.step(&mut s, sp(k as f32 * h)).is_err() {
            return -2.0;
        }
        let e = norm3(&(tp * s.q));
        if e > best {
            best = e;
        }
    }
    best
}

/// sin through the core's `Real` (libm under no_std).
fn libm_sin<T: tubdrum_core::Real>(x: T) -> T {
    x.sin()
}
/// cos through the core's `Real`.
fn libm_cos<T: tubdrum_core::Real>(x: T) -> T {
    x.cos()
}

/// Euclidean norm of a 3-vector through the core's `Real`.
fn norm3<T: tubdrum_core::Real>(v: &Vec3<T>) -> T {
    v.norm()
}

//! Shared helpers of the firmware tests (included by the others with `#[path]`): synthetic sensor
//! data from a time simulation of the reference machine by the core's fixed-step stepper, with
//! speed ripple, sensor noise and a quantised encoder angle.
#![allow(dead_code)]
#![allow(clippy::unwrap_used)]

use tubdrum_core::firmware::demod::{DemodConfig, Demodulator};
use tubdrum_core::firmware::estimate::Measurement;
use tubdrum_core::firmware::reference::reference_builder;
use tubdrum_core::firmware::{point_amplitude, Quantity, Sensor};
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::model::UnbalanceSpec;
use tubdrum_core::profile::{Interpolation, Profile, MAX_KNOTS};
use tubdrum_core::stepper::{Scheme, Stepper};
use tubdrum_core::{Complex, Machine, Vec6};

/// xorshift64* with Box–Muller normals: seeded, reproducible, no dependency.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The reference machine with a set of unbalances (amount kg·m, plane m, phase degrees).
pub fn machine_with(unbalances: &[(f64, f64, f64)]) -> Machine<f64> {
    let mut b = reference_builder::<f64>().unwrap();
    for &(a, y, p) in unbalances {
        b.add_unbalance(&UnbalanceSpec { amount: Some(a), axial: Some(y), phase_deg: p, ..Default::default() }).unwrap();
    }
    b.build().unwrap()
}

/// Accelerometers at the top of the tub's front and rear (±0.175 m), along X and Z.
pub fn accelerometers() -> Vec<Sensor<f64>> {
    let mut v = Vec::new();
    for y in [0.175, -0.175] {
        for d in [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]] {
            v.push(Sensor::new([0.0, y, 0.30], d, Quantity::Acceleration).unwrap());
        }
    }
    v
}

/// How a dwell is simulated and measured.
#[derive(Clone, Copy, Debug)]
pub struct Dwell {
    /// Nominal speed, rad/s.
    pub speed: f64,
    /// Revolutions simulated.
    pub revolutions: f64,
    /// Relative speed ripple amplitude (ω = ω₀·(1 + r·sin(2πt/T_r))).
    pub ripple: f64,
    /// Ripple period in revolutions of the nominal speed.
    pub ripple_revs: f64,
    /// Noise rms as a fraction of the largest channel amplitude.
    pub noise: f64,
    /// Steps (= samples) per revolution.
    pub steps_per_rev: f64,
    /// Revolutions per demodulation block.
    pub block_revs: u32,
    /// Blocks discarded at the start (transient of the ripple).
    pub skip_blocks: usize,
    /// Encoder counts per revolution (0: exact angle).
    pub encoder_counts: u32,
}

impl Dwell {
    /// The default dwell at `speed` (rad/s): 24 revolutions, ±2 % ripple, 5 % noise, 128
    /// samples per revolution, 4-revolution blocks, 4096-count encoder.
    pub fn at(speed: f64) -> Self {
        Dwell {
            speed,
            revolutions: 24.0,
            ripple: 0.02,
            ripple_revs: 3.7,
            noise: 0.05,
            steps_per_rev: 128.0,
            block_revs: 4,
            skip_blocks: 1,
            encoder_counts: 4096,
        }
    }
}

/// A speed profile with ripple: knots spread over the dwell (at most MAX_KNOTS).
pub fn ripple_profile(d: &Dwell) -> Profile<f64> {
    let period = 2.0 * std::f64::consts::PI / d.speed;
    let t_end = d.revolutions * period;
    let tr = d.ripple_revs * period;
    let n = MAX_KNOTS;
    let pts: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let t = t_end * i as f64 / (n - 1) as f64;
            (t, d.speed * (1.0 + d.ripple * (2.0 * std::f64::consts::PI * t / tr).sin()))
        })
        .collect();
    Profile::table(&pts, Interpolation::Smooth).unwrap()
}

/// Simulates a dwell from the steady state at the nominal speed and returns one measurement per
/// block and sensor (after the skipped blocks).
pub fn measure(machine: &Machine<f64>, sensors: &[Sensor<f64>], d: &Dwell, rng: &mut Rng) -> Vec<Measurement<f64>> {
    let profile = ripple_profile(d);
    let period = 2.0 * std::f64::consts::PI / d.speed;
    let h = period / d.steps_per_rev;
    let mut stepper = Stepper::new(machine, &profile, Scheme::newmark_average(), h).unwrap();
    // steady state at the nominal speed: q = Re(X), q̇ = Re(iωX) at θ = 0
    let x = HarmonicSystem::new(machine).response(profile.speed(0.0)).unwrap();
    let w0 = profile.speed(0.0);
    let q0 = Vec6::from_fn(|k, _| x[k].re);
    let v0 = Vec6::from_fn(|k, _| (x[k] * Complex::new(0.0, w0)).re);
    let mut s = stepper.initial_state(0.0, q0, v0).unwrap();
    // noise scale: the largest steady-state channel amplitude
    let scale = sensors.iter().map(|sn| sn.reading(d.speed, &x).norm()).fold(0.0, f64::max);
    let sigma = d.noise * scale;
    let cfg = DemodConfig { revolutions: d.block_revs, harmonics: 2, sample_interval: h };
    let mut demods: Vec<Demodulator<f64>> = sensors.iter().map(|_| Demodulator::new(cfg).unwrap()).collect();
    let mut blocks = vec![0usize; sensors.len()];
    let mut out = Vec::new();
    let n_steps = (d.revolutions * d.steps_per_rev) as usize;
    for _ in 0..n_steps {
        stepper.step(&mut s).unwrap();
        let mut theta = profile.theta(s.t).rem_euclid(2.0 * std::f64::consts::PI);
        if d.encoder_counts > 0 {
            let q = 2.0 * std::f64::consts::PI / d.encoder_counts as f64;
            theta = (theta / q).floor() * q;
        }
        for (j, sn) in sensors.iter().enumerate() {
            let v = match sn.quantity {
                Quantity::Displacement => s.q,
                Quantity::Velocity => s.qdot,
                Quantity::Acceleration => s.qddot,
            };
            let vc = tubdrum_core::CVec6::from_fn(|k, _| Complex::new(v[k], 0.0));
            let u = point_amplitude(&sn.point, &vc);
            let val = u[0].re * sn.direction[0] + u[1].re * sn.direction[1] + u[2].re * sn.direction[2];
            let val = val + sigma * rng.normal();
            if let Some(hm) = demods[j].push(val, theta).unwrap() {
                blocks[j] += 1;
                if blocks[j] > d.skip_blocks {
                    out.push(Measurement { sensor: *sn, speed: hm.speed, amplitude: hm.amplitudes[0], sigma: hm.sigma });
                }
            }
        }
    }
    out
}

/// Angle difference wrapped to (−π, π], rad.
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * std::f64::consts::PI);
    if d > std::f64::consts::PI {
        d - 2.0 * std::f64::consts::PI
    } else {
        d
    }
}

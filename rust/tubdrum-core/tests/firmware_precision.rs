//! f32 against f64 on the reference machine: the model, the steady state,
//! the stepper, the estimate and the limit computed in f32 (a Cortex-M4F's FPU) agree with f64
//! within documented tolerances.
//!
//! Tolerances are multiples of f32's ε = 1.19e-7, derived from how the error is amplified
//! (measured values in brackets, printed by the tests):
//! - assembly: a handful of roundings per entry → 16·ε of the matrix's largest entry;
//! - steady state: the solve amplifies the rounding of its inputs by about the dynamic
//!   stiffness's condition number near the lightest-damped mode, 1/(2ζ) ≈ 18 for ζ = 0.028,
//!   times a few roundings: 100·ε ≈ 1.2e-5 of the peak response [1.2e-6];
//! - fixed-step model: Newmark is stable and each step adds ≈ ε·|q| of rounding to q, so the
//!   error grows about like n·ε·|q|: 2.4e-3 after n = 2·10⁴ steps, allowed 1e-2 [2.9e-3];
//! - estimate from the same demodulated amplitudes: the well-conditioned (cond ≈ 1.5) least
//!   squares keeps the steady-state error: 1e-4 allowed in amount, phase (rad), plane (m) [1e-7];
//! - limit: the allowed top speed within one scan step, the same advice [identical].
#![allow(clippy::unwrap_used)]

#[path = "firmware_sim.rs"]
mod sim;

use sim::*;
use tubdrum_core::firmware::estimate::{estimate_unbalance, EstimateConfig, Measurement};
use tubdrum_core::firmware::limit::{safe_top_speed, LimitSpec};
use tubdrum_core::firmware::reference::{reference_machine, DRUM_LENGTH, FRONT_EDGE_TOP, TOP_SPEED};
use tubdrum_core::firmware::{point_amplitude, orbit_peak, Sensor};
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::profile::Profile;
use tubdrum_core::firmware::twin::Twin;
use tubdrum_core::profile::SpeedState;
use tubdrum_core::stepper::{Scheme, Stepper};
use tubdrum_core::{Complex, Mat6, Vec3, Vec6};

const EPS32: f64 = f32::EPSILON as f64;

fn to64(m: &Mat6<f32>) -> Mat6<f64> {
    m.map(|v| v as f64)
}

fn rel_max(a: &Mat6<f64>, b: &Mat6<f64>) -> f64 {
    (a - b).amax() / b.amax()
}

#[test]
fn assembly_agrees() {
    let m32 = reference_machine::<f32>(0.185, 0.0, 0.0).unwrap();
    let m64 = reference_machine::<f64>(0.185, 0.0, 0.0).unwrap();
    for (a, b) in [
        (to64(&m32.mass_matrix()), m64.mass_matrix()),
        (to64(&m32.stiffness_matrix()), m64.stiffness_matrix()),
        (to64(&m32.damping_matrix()), m64.damping_matrix()),
    ] {
        assert!(rel_max(&a, &b) < 16.0 * EPS32, "{}", rel_max(&a, &b));
    }
}

#[test]
fn steady_state_agrees_over_the_speed_range() {
    let s32 = HarmonicSystem::new(&reference_machine::<f32>(0.185, 0.05, 40.0).unwrap());
    let s64 = HarmonicSystem::new(&reference_machine::<f64>(0.185, 0.05, 40.0).unwrap());
    let r = Vec3::from(FRONT_EDGE_TOP);
    let mut worst = 0.0f64;
    let mut peak = 0.0f64;
    let n = 600;
    let mut diffs = Vec::new();
    for i in 1..=n {
        let w = TOP_SPEED * i as f64 / n as f64;
        let x64 = s64.response(w).unwrap();
        let x32 = s32.response(w as f32).unwrap();
        let u64_ = point_amplitude(&r, &x64);
        let u32_ = point_amplitude(&r.map(|v| v as f32), &x32);
        let d = (0..3).map(|k| (Complex::new(u32_[k].re as f64, u32_[k].im as f64) - u64_[k]).norm()).fold(0.0, f64::max);
        diffs.push(d);
        peak = peak.max(orbit_peak(&u64_));
    }
    for d in diffs {
        worst = worst.max(d / peak);
    }
    println!("steady state f32 vs f64: {worst:.2e} of the peak");
    assert!(worst < 100.0 * EPS32, "{worst}");
}

/// The fixed-step model in f32 against f64 on a 10 s run-up (2·10⁴ steps). In f32 the time and
/// the drum angle must not be accumulated (t += h loses ≈ ε·t per step, which becomes a phase
/// error ω·δt): the twin is given θ mod 2π and ω, ω̇ as a controller's speed loop has them, here
/// from the f64 profile. The core `Stepper` accumulates t in `T` and drifts in f32 over long runs
/// (about 2 % of |q| here), so it is compared over its first 10³ steps only.
#[test]
fn fixed_step_model_agrees_on_a_run_up() {
    let m32 = reference_machine::<f32>(0.185, 0.0, 0.0).unwrap();
    let m64 = reference_machine::<f64>(0.185, 0.0, 0.0).unwrap();
    let p32 = Profile::<f32>::ramp(10.0, 0.0, 0.5 * TOP_SPEED).unwrap();
    let p64 = Profile::<f64>::ramp(10.0, 0.0, 0.5 * TOP_SPEED).unwrap();
    let h = 1e-3;
    let mut b = Stepper::new(&m64, &p64, Scheme::newmark_average(), h).unwrap();
    let mut sb = b.initial_state(0.0, Vec6::zeros(), Vec6::zeros()).unwrap();
    let mut twin = Twin::new(&m32, &m32.forcing_shape(), Scheme::newmark_average(), h as f32).unwrap();
    let st32 = |t: f64| {
        let s = p64.state(t);
        SpeedState { theta: s.theta.rem_euclid(2.0 * std::f64::consts::PI) as f32, omega: s.omega as f32, omegadot: s.omegadot as f32 }
    };
    let mut sa = twin.start(0.0, Vec6::zeros(), Vec6::zeros(), st32(0.0)).unwrap();
    let mut c = Stepper::new(&m32, &p32, Scheme::newmark_average(), h as f32).unwrap();
    let mut sc = c.initial_state(0.0, Vec6::zeros(), Vec6::zeros()).unwrap();
    let (mut worst, mut worst_c, mut scale) = (0.0f64, 0.0f64, 0.0f64);
    for k in 1..=20_000 {
        b.step(&mut sb).unwrap();
        twin.step(&mut sa, st32(k as f64 * h)).unwrap();
        worst = worst.max((sa.q.map(|v| v as f64) - sb.q).amax());
        scale = scale.max(sb.q.amax());
        if k <= 1000 {
            c.step(&mut sc).unwrap();
            worst_c = worst_c.max((sc.q.map(|v| v as f64) - sb.q).amax());
        }
    }
    println!("twin f32 vs stepper f64 over 2e4 steps: {:.2e} of max |q|; core stepper f32, 1e3 steps: {:.2e}", worst / scale, worst_c / scale);
    assert!(worst < 1e-2 * scale, "{worst} vs {scale}");
    assert!(worst_c < 1e-2 * scale, "{worst_c} vs {scale}");
}

#[test]
fn estimate_and_limit_agree() {
    let m64 = machine_with(&[(0.185, 0.05, 40.0)]);
    let m32 = reference_machine::<f32>(0.0, 0.0, 0.0).unwrap();
    let mut rng = Rng(3);
    let mut meas = Vec::new();
    for n in [300.0, 400.0] {
        meas.extend(measure(&m64, &accelerometers(), &Dwell::at(n * std::f64::consts::PI / 30.0), &mut rng));
    }
    let meas32: Vec<Measurement<f32>> = meas
        .iter()
        .map(|x| Measurement {
            sensor: Sensor::new(
                [x.sensor.point.x as f32, x.sensor.point.y as f32, x.sensor.point.z as f32],
                [x.sensor.direction.x as f32, x.sensor.direction.y as f32, x.sensor.direction.z as f32],
                x.sensor.quantity,
            )
            .unwrap(),
            speed: x.speed as f32,
            amplitude: Complex::new(x.amplitude.re as f32, x.amplitude.im as f32),
            sigma: x.sigma as f32,
        })
        .collect();
    let model64 = machine_with(&[]);
    let e64 = estimate_unbalance(&model64, &meas, &EstimateConfig::drum_ends(&model64, DRUM_LENGTH)).unwrap();
    let e32 = estimate_unbalance(&m32, &meas32, &EstimateConfig::drum_ends(&m32, DRUM_LENGTH as f32)).unwrap();
    let da = (e32.amount as f64 / e64.amount - 1.0).abs();
    let dp = angle_diff(e32.phase as f64, e64.phase).abs();
    let dy = (e32.axial as f64 - e64.axial).abs();
    println!("estimate f32 vs f64: amount {da:.1e}, phase {dp:.1e} rad, plane {dy:.1e} m");
    assert!(da < 1e-4 && dp < 1e-4 && dy < 1e-4);
    assert_eq!(e32.flags, e64.flags);

    let s64 = LimitSpec { force_limit: 150.0, ..LimitSpec::new(FRONT_EDGE_TOP, 0.02, 150.0, TOP_SPEED, 0.0) };
    let f = |v: f64| v as f32;
    let s32 = LimitSpec {
        force_limit: 150.0f32,
        ..LimitSpec::new([0.0f32, 0.175, 0.30], 0.02, 150.0, f(TOP_SPEED), 0.0)
    };
    let l64 = safe_top_speed(&model64, &e64.forcing_shape(&model64), &s64).unwrap();
    let l32 = safe_top_speed(&m32, &e32.forcing_shape(&m32), &s32).unwrap();
    let step = TOP_SPEED / s64.n_speeds as f64;
    println!("limit f32 {} vs f64 {} rad/s", l32.top_speed, l64.top_speed);
    assert!((l32.top_speed as f64 - l64.top_speed).abs() <= step * 1.0001);
    assert_eq!(l32.advice, l64.advice);
}

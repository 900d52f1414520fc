//! Accelerometers on a tilting tub read g·sin(tilt) too. At distribution speed (90 rpm) that
//! term is of the order of the translational acceleration, and the unbalance estimator accounts
//! for it ([`StaticPose`], `EstimateConfig::tilt_correction`).
//!
//! The data: the hanging reference machine (gravity, sagged springs) in its linear steady state
//! X at 90 rpm, q(t) = q_s + Re(X·e^{iθ}), read by four tub-fixed accelerometers with the exact
//! kinematics f = R(ψ)ᵀ·(p̈ + g·e_z) (finite rotations, p̈ from R's first and second derivatives),
//! sampled at 256 per revolution and demodulated by the firmware's own demodulator.
//!
//! Measured (four unbalances, 0.10–0.40 kg·m in planes −70…+60 mm): the tilt term is 0.09–0.27 of
//! the translational part of the largest reading; without it the estimate misses the amount by
//! 19–20 % and the phase by 2.0–2.9°; with it the errors are at most 4.2e-4 in amount and 2.5e-3°
//! in phase (what the second-order kinematics left out of the model leaves).
#![allow(clippy::unwrap_used)]

use tubdrum_core::firmware::demod::{DemodConfig, Demodulator};
use tubdrum_core::firmware::estimate::{estimate_unbalance, EstimateConfig, Measurement, UnbalanceEstimate};
use tubdrum_core::firmware::reference::{reference_builder_hanging, reference_machine, DRUM_LENGTH};
use tubdrum_core::firmware::{Quantity, Sensor, StaticPose};
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::large_motion::{rotation, rotation_matrix};
use tubdrum_core::model::UnbalanceSpec;
use tubdrum_core::{CVec6, Complex, Machine, Vec3, Vec6};

const SPEED_RPM: f64 = 90.0;
const PER_REV: usize = 256;

fn hanging_with(amount: f64, plane: f64, phase_deg: f64) -> Machine<f64> {
    let mut b = reference_builder_hanging::<f64>().unwrap();
    b.add_unbalance(&UnbalanceSpec { amount: Some(amount), axial: Some(plane), phase_deg, ..Default::default() }).unwrap();
    b.build().unwrap()
}

/// Accelerometers at the top of the tub's front and rear (±0.175 m), along X and Z.
fn accelerometers() -> Vec<Sensor<f64>> {
    let mut v = Vec::new();
    for y in [0.175, -0.175] {
        for d in [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]] {
            v.push(Sensor::new([0.0, y, 0.30], d, Quantity::Acceleration).unwrap());
        }
    }
    v
}

/// The exact specific force nᵀ·R(ψ)ᵀ·(p̈ + g·e_z) of a tub-fixed accelerometer under the motion
/// q = q_s + Re(X·e^{iθ}), θ = ωt.
fn specific_force(m: &Machine<f64>, sn: &Sensor<f64>, x: &CVec6<f64>, omega: f64, theta: f64) -> f64 {
    let qs = m.equilibrium.unwrap().pose;
    let e = Complex::new(theta.cos(), theta.sin());
    let iw = Complex::new(0.0, omega);
    let q = qs + Vec6::from_fn(|k, _| (x[k] * e).re);
    let v = Vec6::from_fn(|k, _| (x[k] * e * iw).re);
    let a = Vec6::from_fn(|k, _| (x[k] * e * iw * iw).re);
    let ang = Vec3::new(q[3], q[4], q[5]);
    let rot = rotation(&ang);
    let mut pdd = Vec3::new(a[0], a[1], a[2]);
    for i in 0..3 {
        pdd += rot.d[i] * sn.point * a[3 + i];
        for j in 0..3 {
            pdd += rot.dd[i][j] * sn.point * (v[3 + i] * v[3 + j]);
        }
    }
    let f = rotation_matrix(&ang).transpose() * (pdd + Vec3::new(0.0, 0.0, m.gravity));
    sn.direction.dot(&f)
}

/// One demodulated 1× measurement per sensor from 4 noise-free revolutions at constant speed.
fn measure(m: &Machine<f64>, sensors: &[Sensor<f64>], omega: f64) -> Vec<Measurement<f64>> {
    let x = HarmonicSystem::new(m).response(omega).unwrap();
    let h = 2.0 * std::f64::consts::PI / omega / PER_REV as f64;
    let cfg = DemodConfig { revolutions: 4, harmonics: 2, sample_interval: h };
    sensors
        .iter()
        .map(|sn| {
            let mut d = Demodulator::new(cfg).unwrap();
            let mut out = None;
            for k in 0..=4 * PER_REV + 1 {
                let theta = omega * h * k as f64;
                let th = theta.rem_euclid(2.0 * std::f64::consts::PI);
                if let Some(hm) = d.push(specific_force(m, sn, &x, omega, theta), th).unwrap() {
                    out.get_or_insert(hm);
                }
            }
            let hm = out.expect("one block");
            Measurement { sensor: *sn, speed: omega, amplitude: hm.amplitudes[0], sigma: 0.0 }
        })
        .collect()
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * std::f64::consts::PI);
    if d > std::f64::consts::PI {
        d - 2.0 * std::f64::consts::PI
    } else {
        d
    }
}

fn errors(e: &UnbalanceEstimate<f64>, amount: f64, phase_deg: f64) -> (f64, f64) {
    ((e.amount / amount - 1.0).abs(), angle_diff(e.phase, phase_deg.to_radians()).abs().to_degrees())
}

#[test]
fn tilt_term_matches_finite_differences_and_its_signs() {
    // G_acc = g·∂(Rᵀe_z)/∂ψ at q_s against central differences of the exact Rᵀ·(0, 0, g); and
    // at ψ = 0 the derivation's (−g·β, g·α, 0).
    let m = hanging_with(0.185, 0.0, 0.0);
    let pose = StaticPose::of(&m).unwrap();
    let ang = m.equilibrium.unwrap().pose.fixed_rows::<3>(3).into_owned();
    let g = m.gravity;
    let d = 1e-6;
    for i in 0..3 {
        let mut e = Vec3::zeros();
        e[i] = d;
        let fd = (rotation_matrix(&(ang + e)).transpose() - rotation_matrix(&(ang - e)).transpose()) * Vec3::new(0.0, 0.0, g) / (2.0 * d);
        assert!((fd - pose.tilt.column(i)).norm() < 1e-8 * g, "column {i}: {fd:?} vs {:?}", pose.tilt.column(i));
    }
    let rot0 = rotation(&Vec3::zeros());
    let tilt0: Vec<Vec3<f64>> = rot0.d.iter().map(|dr| dr.transpose() * Vec3::new(0.0, 0.0, g)).collect();
    assert!((tilt0[0] - Vec3::new(0.0, g, 0.0)).norm() < 1e-12, "α column {:?}", tilt0[0]);
    assert!((tilt0[1] - Vec3::new(-g, 0.0, 0.0)).norm() < 1e-12, "β column {:?}", tilt0[1]);
    assert!(tilt0[2].norm() < 1e-12);
    println!("static pose angles {:?} rad", ang.as_slice());
}

#[test]
fn without_gravity_the_estimate_is_bit_identical() {
    // g = 0: no StaticPose, and the estimate with and without the correction is the same, bit for
    // bit (the old path is kept).
    let m = reference_machine::<f64>(0.185, 0.03, 40.0).unwrap();
    assert!(StaticPose::of(&m).is_none());
    let sensors = accelerometers();
    let sys = HarmonicSystem::new(&m);
    let w = SPEED_RPM * std::f64::consts::PI / 30.0 * 4.0;
    let x = sys.response(w).unwrap();
    for sn in &sensors {
        assert_eq!(sn.reading(w, &x), sn.reading_at(None, w, &x));
    }
    let meas: Vec<Measurement<f64>> =
        sensors.iter().map(|sn| Measurement { sensor: *sn, speed: w, amplitude: sn.reading(w, &x), sigma: 0.0 }).collect();
    let cfg = EstimateConfig::drum_ends(&m, DRUM_LENGTH);
    let a = estimate_unbalance(&m, &meas, &cfg).unwrap();
    let b = estimate_unbalance(&m, &meas, &EstimateConfig { tilt_correction: false, ..cfg }).unwrap();
    assert_eq!(a, b);
    assert!((a.amount / 0.185 - 1.0).abs() < 1e-9);
}

#[test]
fn estimator_recovers_the_unbalance_at_distribution_speed_only_with_the_tilt_term() {
    // Tolerance of the corrected estimate: the model is the first-order expansion of the exact
    // reading about q_s, so what it leaves out is second order in the motion; those terms put
    // their power at 0× and 2× (which the demodulator separates), and come back to 1× only at
    // third order: a relative error O(δ²), δ the motion's size (|ψ| and |u|/|r|, a few 1e-3 here).
    // 10·δ² bounds it, with 1e-9 for rounding. The uncorrected estimate must miss by far more.
    let omega = SPEED_RPM * std::f64::consts::PI / 30.0;
    let sensors = accelerometers();
    let mut worst = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for &(amount, plane, phase_deg) in &[(0.185, 0.0, 0.0), (0.185, 0.06, 40.0), (0.10, -0.07, 210.0), (0.40, 0.03, 300.0)] {
        let m = hanging_with(amount, plane, phase_deg);
        let x = HarmonicSystem::new(&m).response(omega).unwrap();
        let delta = (3..6).map(|k| x[k].norm()).fold(0.0f64, f64::max).max((0..3).map(|k| x[k].norm()).fold(0.0, f64::max) / 0.3);
        let tol = 10.0 * delta * delta + 1e-9;
        let meas = measure(&m, &sensors, omega);
        // the translational and tilt parts of the reading are of one order at 90 rpm
        let pose = StaticPose::of(&m).unwrap();
        let no_tilt = StaticPose { tilt: tubdrum_core::Mat3::zeros(), ..pose };
        let (mut tilt, mut trans) = (0.0f64, 0.0f64);
        for sn in &sensors {
            let t = sn.reading_at(Some(&no_tilt), omega, &x);
            tilt = tilt.max((sn.reading_at(Some(&pose), omega, &x) - t).norm());
            trans = trans.max(t.norm());
        }
        let cfg = EstimateConfig::drum_ends(&m, DRUM_LENGTH);
        let with = estimate_unbalance(&m, &meas, &cfg).unwrap();
        let without = estimate_unbalance(&m, &meas, &EstimateConfig { tilt_correction: false, ..cfg }).unwrap();
        let (ea, ep) = errors(&with, amount, phase_deg);
        let (ua, up) = errors(&without, amount, phase_deg);
        println!(
            "U {amount} at y {plane} phase {phase_deg}°: motion δ = {delta:.2e}, tilt/translational part of the readings {:.2}; \
             corrected: amount {:.2e}, phase {ep:.2e}° (tol {tol:.1e}, {:.1e}°), flags {:?}; \
             uncorrected: amount {:.1} %, phase {up:.1}°",
            tilt / trans,
            ea,
            tol.to_degrees(),
            with.flags,
            100.0 * ua
        );
        assert!(tilt > 0.05 * trans, "the tilt term should be a sizeable part of the readings at 90 rpm: {tilt} against {trans}");
        assert!(ea < tol, "corrected amount error {ea} > {tol}");
        assert!(ep.to_radians() < tol, "corrected phase error {ep}° > {}°", tol.to_degrees());
        assert!(ua > 10.0 * tol || up.to_radians() > 10.0 * tol, "uncorrected estimate within 10 tolerances: {ua}, {up}°");
        worst = (worst.0.max(ea), worst.1.max(ep), worst.2.max(ua), worst.3.max(up));
    }
    println!(
        "worst: corrected {:.1e} in amount, {:.1e}° in phase; uncorrected {:.1} % in amount, {:.1}° in phase",
        worst.0,
        worst.1,
        100.0 * worst.2,
        worst.3
    );
}

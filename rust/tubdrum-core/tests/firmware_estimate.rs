//! Unbalance estimation: known unbalances are recovered from synthetic sensor data
//! produced by a time simulation of the reference machine (core stepper, Newmark, with speed
//! ripple, sensor noise and a 4096-count encoder angle), and cases the data cannot resolve are
//! flagged instead of answered.
//!
//! Tolerances are the acceptance figures: amount within 2 %, phase within 2°, plane
//! within 10 mm.
#![allow(clippy::unwrap_used)]

#[path = "firmware_sim.rs"]
mod sim;

use sim::*;
use tubdrum_core::firmware::estimate::{estimate_unbalance, EstimateConfig, Measurement};
use tubdrum_core::firmware::reference::DRUM_LENGTH;
use tubdrum_core::firmware::{Quantity, Sensor};
use tubdrum_core::Machine;

const AMOUNT_TOL: f64 = 0.02;
const PHASE_TOL_DEG: f64 = 2.0;
const PLANE_TOL_M: f64 = 0.010;

fn rpm(n: f64) -> f64 {
    n * std::f64::consts::PI / 30.0
}

/// Measurements at dwells of the given speeds (rpm), one seed per case.
fn dwells(m: &Machine<f64>, sensors: &[Sensor<f64>], speeds_rpm: &[f64], noise: f64, seed: u64) -> Vec<Measurement<f64>> {
    let mut rng = Rng(seed);
    let mut out = Vec::new();
    for &n in speeds_rpm {
        let mut d = Dwell::at(rpm(n));
        d.noise = noise;
        out.extend(measure(m, sensors, &d, &mut rng));
    }
    out
}

/// Supercritical dwells (300 and 400 rpm, above the highest mode at 2.3 Hz ≈ 140 rpm), four
/// accelerometers at the front and rear of the tub top, noise 5 % of the largest channel, ripple
/// ±2 %: a grid of amounts, planes (within the drum, ±95 mm) and phases.
#[test]
fn recovers_known_single_unbalances_over_a_grid() {
    let sensors = accelerometers();
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    let mut seed = 1;
    for &amount in &[0.05, 0.185, 0.40] {
        for &plane in &[-0.08, 0.0, 0.07] {
            for &phase_deg in &[0.0, 135.0, 260.0] {
                seed += 1;
                let m = machine_with(&[(amount, plane, phase_deg)]);
                let meas = dwells(&m, &sensors, &[300.0, 400.0], 0.05, seed);
                let e = estimate_unbalance(&m, &meas, &EstimateConfig::drum_ends(&m, DRUM_LENGTH)).unwrap();
                let ea = (e.amount / amount - 1.0).abs();
                let ep = angle_diff(e.phase, phase_deg.to_radians()).abs().to_degrees();
                let ey = (e.axial - plane).abs();
                assert!(e.flags.is_valid(), "{amount} {plane} {phase_deg}: flags {:?}", e.flags);
                assert!(ea < AMOUNT_TOL, "amount {amount}: got {} ({:.2} %)", e.amount, 100.0 * ea);
                assert!(ep < PHASE_TOL_DEG, "phase {phase_deg}: got {:.2}°", e.phase.to_degrees());
                assert!(ey < PLANE_TOL_M, "plane {plane}: got {}", e.axial);
                // a single plane leaves no couple beyond the noise: |K|/|S| is the plane error scale
                assert!(e.couple.norm() / e.amount < PLANE_TOL_M);
                // the reported 1σ is consistent with the error actually made (5σ, two-sided)
                assert!(ea * amount < 5.0 * e.amount_sigma + 1e-3 * amount, "amount error vs σ {}", e.amount_sigma);
                worst = (worst.0.max(ea), worst.1.max(ep), worst.2.max(ey));
            }
        }
    }
    println!(
        "worst over 27 cases: amount {:.3} %, phase {:.3}°, plane {:.2} mm",
        100.0 * worst.0,
        worst.1,
        1e3 * worst.2
    );
}

/// Static + couple: two unbalances at the drum's ends with different amounts and phases (a pure
/// couple among them) are recovered plane by plane.
#[test]
fn recovers_two_plane_and_couple_unbalances() {
    let sensors = accelerometers();
    let h = DRUM_LENGTH / 2.0;
    let cases = [
        [(0.10, -h, 0.0), (0.10, h, 180.0)], // pure couple: S = 0
        [(0.20, -h, 40.0), (0.08, h, 200.0)],
        [(0.05, -h, 300.0), (0.25, h, 90.0)],
    ];
    for (i, case) in cases.iter().enumerate() {
        let m = machine_with(case);
        let meas = dwells(&m, &sensors, &[300.0, 400.0], 0.05, 100 + i as u64);
        let e = estimate_unbalance(&m, &meas, &EstimateConfig::drum_ends(&m, DRUM_LENGTH)).unwrap();
        assert!(!e.flags.ill_conditioned && !e.flags.near_resonance);
        let big = case[0].0.max(case[1].0);
        for p in 0..2 {
            let (a, _, ph) = case[p];
            let truth = tubdrum_core::Complex::from_polar(a, ph.to_radians());
            let err = (e.plane_amounts[p] - truth).norm();
            assert!(err < AMOUNT_TOL * big, "case {i} plane {p}: {} vs {truth}", e.plane_amounts[p]);
            let dphi = angle_diff(e.plane_amounts[p].arg(), ph.to_radians()).abs().to_degrees();
            assert!(dphi < PHASE_TOL_DEG, "case {i} plane {p}: phase error {dphi}°");
        }
        // static resultant and moment, independently from the truth
        let s: tubdrum_core::Complex<f64> =
            case.iter().map(|&(a, _, p)| tubdrum_core::Complex::from_polar(a, p.to_radians())).sum();
        assert!((tubdrum_core::Complex::from_polar(e.amount, e.phase) - s).norm() < AMOUNT_TOL * big);
    }
}

/// One accelerometer (front, X) cannot separate the planes from supercritical speeds alone
/// (flagged); adding a dwell between the modes (100 rpm) separates them — and that dwell is flagged
/// as near a resonance, because the split then rests on the model's modal data. Here the model is
/// exact, so the answer is right: the flag is a warning about model error, not noise.
#[test]
fn a_single_accelerometer_needs_a_dwell_among_the_modes() {
    let sensors = accelerometers();
    let m = machine_with(&[(0.185, 0.05, 30.0)]);
    let cfg = EstimateConfig::drum_ends(&m, DRUM_LENGTH);
    let high = estimate_unbalance(&m, &dwells(&m, &sensors[0..1], &[300.0, 400.0, 600.0], 0.02, 7), &cfg).unwrap();
    assert!(high.flags.ill_conditioned);
    let e = estimate_unbalance(&m, &dwells(&m, &sensors[0..1], &[100.0, 200.0, 300.0, 400.0], 0.02, 8), &cfg).unwrap();
    assert!(!e.flags.ill_conditioned && e.flags.near_resonance, "{e:?}");
    assert!((e.amount / 0.185 - 1.0).abs() < AMOUNT_TOL, "{e:?}");
    assert!(angle_diff(e.phase, 30f64.to_radians()).abs().to_degrees() < PHASE_TOL_DEG, "{e:?}");
    assert!((e.axial - 0.05).abs() < PLANE_TOL_M, "{e:?}");
}

/// Data that cannot separate the two planes is flagged, and the answer is then the static-only fit
/// at the mid-plane (no invented plane or couple).
#[test]
fn ill_conditioned_cases_are_flagged() {
    let sensors = accelerometers();
    let m = machine_with(&[(0.185, 0.05, 30.0)]);
    let cfg = EstimateConfig::drum_ends(&m, DRUM_LENGTH);
    let mid = 0.5 * (cfg.planes[0] + cfg.planes[1]);
    // (a) one sensor, supercritical speeds only: translation and tilt respond alike
    // (b) two directions at one axial position: the orbit is nearly circular, x and z redundant
    // (c) a sensor along Y, which the unbalance barely moves
    // (d) a single measurement: one complex equation for two complex unknowns
    let y_sensor = Sensor::new([0.0, 0.175, 0.30], [0.0, 1.0, 0.0], Quantity::Acceleration).unwrap();
    let cases: Vec<(&str, Vec<Measurement<f64>>)> = vec![
        ("front x only", dwells(&m, &sensors[0..1], &[300.0, 400.0], 0.05, 11)),
        ("front x and z", dwells(&m, &sensors[0..2], &[300.0, 400.0], 0.05, 12)),
        ("axial sensor", dwells(&m, &[y_sensor], &[300.0, 400.0], 0.05, 13)),
        ("one measurement", dwells(&m, &sensors[0..1], &[300.0], 0.05, 14)[..1].to_vec()),
    ];
    for (name, meas) in cases {
        let e = estimate_unbalance(&m, &meas, &cfg).unwrap();
        assert!(e.flags.ill_conditioned, "{name}: cond {} not flagged", e.condition);
        assert!(!e.flags.is_valid(), "{name}");
        assert!(e.condition > cfg.max_condition);
        assert_eq!(e.axial, mid, "{name}: a plane must not be invented");
        assert_eq!(e.couple.norm(), 0.0, "{name}");
        assert!(e.amount.is_finite() && e.amount_sigma.is_finite());
    }
    // planes too close to tell apart, with otherwise good data
    let meas = dwells(&m, &sensors, &[300.0, 400.0], 0.05, 15);
    let close = EstimateConfig::new([0.0, 1e-4]);
    assert!(estimate_unbalance(&m, &meas, &close).unwrap().flags.ill_conditioned);
}

/// Dwells next to a mode are flagged (the model's influence coefficients are unreliable there),
/// dwells well above the modes are not; low signal is flagged.
#[test]
fn near_resonance_and_low_signal_are_flagged() {
    let sensors = accelerometers();
    let m = machine_with(&[(0.185, 0.0, 0.0)]);
    let cfg = EstimateConfig::drum_ends(&m, DRUM_LENGTH);
    // the tub's modes lie between 0.9 and 2.3 Hz: 70 rpm (1.17 Hz) is next to two of them
    let near = estimate_unbalance(&m, &dwells(&m, &sensors, &[70.0], 0.05, 21), &cfg).unwrap();
    assert!(near.flags.near_resonance && near.sensitivity > cfg.max_sensitivity);
    let far = estimate_unbalance(&m, &dwells(&m, &sensors, &[400.0], 0.05, 22), &cfg).unwrap();
    assert!(!far.flags.near_resonance && far.flags.is_valid());
    // noise 20× the largest channel amplitude per sample
    let noisy = estimate_unbalance(&m, &dwells(&m, &sensors, &[300.0], 20.0, 23), &cfg).unwrap();
    assert!(noisy.flags.low_signal && !noisy.flags.is_valid());
    assert!(noisy.amount_sigma * cfg.min_snr > noisy.amount);
}

/// Without σ (all zero) the residual sets the scale and the answer is the same least squares.
#[test]
fn unweighted_measurements_give_the_same_estimate() {
    let sensors = accelerometers();
    let m = machine_with(&[(0.185, 0.03, 75.0)]);
    let cfg = EstimateConfig::drum_ends(&m, DRUM_LENGTH);
    let meas = dwells(&m, &sensors, &[300.0, 400.0], 0.05, 31);
    let un: Vec<_> = meas.iter().map(|x| Measurement { sigma: 0.0, ..*x }).collect();
    let a = estimate_unbalance(&m, &meas, &cfg).unwrap();
    let b = estimate_unbalance(&m, &un, &cfg).unwrap();
    assert!((a.amount / b.amount - 1.0).abs() < AMOUNT_TOL);
    assert!(b.amount_sigma > 0.0 && b.flags.is_valid());
    // two unweighted measurements: no redundancy, uncertainty unknown (and said so)
    let two = estimate_unbalance(&m, &un[..2], &cfg).unwrap();
    assert!(two.flags.uncertainty_unknown);
}

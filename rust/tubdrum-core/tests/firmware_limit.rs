//! Safe spin-speed limit: the recommended top speed and ramp, run on the core's
//! fixed-step time model of the true machine, keep the excursion within the clearance and the
//! transmitted force within the limit; the passage margin is checked against run-ups.
#![allow(clippy::unwrap_used)]

#[path = "firmware_sim.rs"]
mod sim;

use sim::*;
use tubdrum_core::assembly::point_transfer;
use tubdrum_core::firmware::estimate::{estimate_unbalance, EstimateConfig};
use tubdrum_core::firmware::limit::{safe_top_speed, steady_excursion_and_force, Advice, Constraint, LimitSpec, PASSAGE_MARGIN};
use tubdrum_core::firmware::reference::{DRUM_LENGTH, FRONT_EDGE_TOP, RAMP_TIME, TOP_SPEED};
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::profile::{Interpolation, Profile};
use tubdrum_core::stepper::{Scheme, Stepper};
use tubdrum_core::{Machine, Vec3, Vec6};

/// Time step of the checks, s: 50 steps per period at the 1200 rpm top speed.
const H: f64 = 1e-3;

/// Largest excursion |T(r)·q| (m) and resultant support force (N) of a run from rest.
fn simulate_peaks(m: &Machine<f64>, profile: &Profile<f64>, t_end: f64) -> (f64, f64) {
    let mut st = Stepper::new(m, profile, Scheme::newmark_average(), H).unwrap();
    let mut s = st.initial_state(0.0, Vec6::zeros(), Vec6::zeros()).unwrap();
    let tp = point_transfer(&Vec3::from(FRONT_EDGE_TOP));
    let (mut e, mut f) = (0.0f64, 0.0f64);
    for _ in 0..(t_end / H).ceil() as usize {
        st.step(&mut s).unwrap();
        e = e.max((tp * s.q).norm());
        let mut force = Vec3::zeros();
        for el in m.springs() {
            force += Machine::element_force(el, &s.q);
        }
        for el in m.dampers() {
            force += Machine::element_force(el, &s.qdot);
        }
        f = f.max(force.norm());
    }
    (e, f)
}

/// The planned ramp: the reference run-up's rate (1200 rpm in 20 s), to `top`, then held.
fn planned_ramp(top: f64) -> (Profile<f64>, f64) {
    let rate = TOP_SPEED / RAMP_TIME;
    let t_ramp = top / rate;
    (Profile::table(&[(0.0, 0.0), (t_ramp, top)], Interpolation::Linear).unwrap(), t_ramp)
}

fn unlimited(clearance: f64) -> LimitSpec<f64> {
    LimitSpec::new(FRONT_EDGE_TOP, clearance, f64::INFINITY, TOP_SPEED, 0.0)
}

/// The time model's peak over a run-up stays within PASSAGE_MARGIN of the steady-state peak for
/// run-ups of 10–40 s to 1200 rpm, with the unbalance at the middle or either end of the drum.
#[test]
fn passage_margin_covers_the_run_ups() {
    for &y in &[0.0, 0.09, -0.09] {
        let m = machine_with(&[(0.185, y, 0.0)]);
        let lim = safe_top_speed(&m, &m.forcing_shape(), &unlimited(1.0)).unwrap();
        assert_eq!(lim.advice, Advice::Proceed);
        for &dur in &[10.0, 20.0, 40.0] {
            let p = Profile::ramp(dur, 0.0, TOP_SPEED).unwrap();
            let (e, f) = simulate_peaks(&m, &p, dur + 1.0);
            assert!(e <= PASSAGE_MARGIN * lim.passage_peak.0, "y {y}, {dur} s: {e} vs {:?}", lim.passage_peak);
            assert!(f <= PASSAGE_MARGIN * lim.passage_force.0, "y {y}, {dur} s: {f} N vs {:?}", lim.passage_force);
        }
    }
}

/// Three situations, each run on the time model along the recommended ramp and dwell.
#[test]
fn recommended_ramp_respects_the_limits_on_a_time_simulation() {
    let m = machine_with(&[(0.30, 0.05, 60.0)]);
    let shape = m.forcing_shape();
    let free = safe_top_speed(&m, &shape, &unlimited(1.0)).unwrap();
    let (peak, force_top) = (free.passage_peak.0, free.force_at_top);

    // (a) clearance just above the margin-inflated passage peak: spin to the top
    let spec = unlimited(1.02 * PASSAGE_MARGIN * peak);
    let a = safe_top_speed(&m, &shape, &spec).unwrap();
    assert_eq!((a.advice, a.limited_by), (Advice::Proceed, Constraint::None));
    let (p, t_ramp) = planned_ramp(a.top_speed);
    let (e, _) = simulate_peaks(&m, &p, t_ramp + 2.0);
    assert!(e <= spec.clearance, "{e} > {}", spec.clearance);

    // (b) a force limit below the force at 1200 rpm: a reduced top speed
    let spec = LimitSpec { force_limit: 0.9 * force_top, useful_speed: 0.3 * TOP_SPEED, ..unlimited(2.0 * peak) };
    let b = safe_top_speed(&m, &shape, &spec).unwrap();
    assert_eq!((b.advice, b.limited_by), (Advice::ReducedSpeed, Constraint::ForceAtTop));
    assert!(b.top_speed < TOP_SPEED && b.top_speed > spec.useful_speed);
    // tight: one grid step higher would break the limit (independent steady-state evaluation)
    let sys = HarmonicSystem::new(&m);
    let step = TOP_SPEED / spec.n_speeds as f64;
    let pt = Vec3::from(FRONT_EDGE_TOP);
    let (_, f_next) = steady_excursion_and_force(&m, &sys, &shape, &pt, b.top_speed + step).unwrap();
    assert!(f_next > spec.force_limit && b.force_at_top <= spec.force_limit);
    let (p, t_ramp) = planned_ramp(b.top_speed);
    let (e, f) = simulate_peaks(&m, &p, t_ramp + 3.0);
    assert!(e <= spec.clearance && f <= spec.force_limit, "{e} m, {f} N vs {} N", spec.force_limit);

    // (c) clearance below the resonance peak: only a top speed below the modes, so redistribute
    let spec = LimitSpec { useful_speed: 0.3 * TOP_SPEED, ..unlimited(0.9 * peak) };
    let c = safe_top_speed(&m, &shape, &spec).unwrap();
    assert_eq!((c.advice, c.limited_by), (Advice::Redistribute, Constraint::ExcursionInPassage));
    assert!(c.top_speed < free.passage_peak.1 && c.violation_speed > c.top_speed);
    if c.top_speed > 0.0 {
        let (p, t_ramp) = planned_ramp(c.top_speed);
        let (e, _) = simulate_peaks(&m, &p, t_ramp + 5.0);
        assert!(e <= spec.clearance, "{e} > {}", spec.clearance);
    }
}

/// The whole firmware loop: measure → estimate → limit, then the true machine on the time model.
#[test]
fn limit_from_an_estimate_holds_on_the_true_machine() {
    let truth = machine_with(&[(0.25, -0.06, 200.0)]);
    let mut rng = Rng(77);
    let mut meas = Vec::new();
    for n in [300.0, 400.0] {
        meas.extend(measure(&truth, &accelerometers(), &Dwell::at(n * std::f64::consts::PI / 30.0), &mut rng));
    }
    let model = machine_with(&[]);
    let est = estimate_unbalance(&model, &meas, &EstimateConfig::drum_ends(&model, DRUM_LENGTH)).unwrap();
    assert!(est.flags.is_valid());
    let shape = est.forcing_shape(&model);
    let true_free = safe_top_speed(&truth, &truth.forcing_shape(), &unlimited(1.0)).unwrap();
    // a clearance and force limit that bind between the resonance and the top
    let spec = LimitSpec {
        force_limit: 0.95 * true_free.force_at_top,
        useful_speed: 0.3 * TOP_SPEED,
        ..unlimited(1.05 * PASSAGE_MARGIN * true_free.passage_peak.0)
    };
    let lim = safe_top_speed(&model, &shape, &spec).unwrap();
    assert_eq!(lim.advice, Advice::ReducedSpeed);
    let (p, t_ramp) = planned_ramp(lim.top_speed);
    let (e, f) = simulate_peaks(&truth, &p, t_ramp + 3.0);
    assert!(e <= spec.clearance && f <= spec.force_limit, "{e} m, {f} N");
}

/// More unbalance never allows a higher top speed.
#[test]
fn top_speed_does_not_increase_with_unbalance() {
    let mut last = f64::INFINITY;
    let ref_peak = {
        let m = machine_with(&[(0.185, 0.0, 0.0)]);
        safe_top_speed(&m, &m.forcing_shape(), &unlimited(1.0)).unwrap().passage_peak.0
    };
    for amount in [0.02, 0.1, 0.185, 0.3, 0.6] {
        let m = machine_with(&[(amount, 0.03, 10.0)]);
        let spec = LimitSpec { force_limit: 150.0, ..unlimited(ref_peak) };
        let lim = safe_top_speed(&m, &m.forcing_shape(), &spec).unwrap();
        assert!(lim.top_speed <= last, "{amount}: {} > {last}", lim.top_speed);
        last = lim.top_speed;
    }
}

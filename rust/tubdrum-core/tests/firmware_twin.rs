//! The digital twin: with a profile's speed states it reproduces the core stepper, its
//! forcing is the model's Q(t), and at constant speed it settles on the steady state.
#![allow(clippy::unwrap_used)]

#[path = "firmware_sim.rs"]
mod sim;

use sim::*;
use tubdrum_core::firmware::reference::{FRONT_EDGE_TOP, TOP_SPEED};
use tubdrum_core::firmware::twin::{ramp_peak, Twin};
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::profile::{Interpolation, Profile};
use tubdrum_core::stepper::{Scheme, Stepper};
use tubdrum_core::{assembly::point_transfer, Complex, Vec3, Vec6};

#[test]
fn twin_forcing_is_the_models_forcing() {
    let m = machine_with(&[(0.2, -0.09, 30.0), (0.07, 0.08, 250.0)]);
    let twin = Twin::new(&m, &m.forcing_shape(), Scheme::newmark_average(), 1e-3).unwrap();
    let mut rng = Rng(5);
    for _ in 0..200 {
        let th = 100.0 * rng.uniform();
        let w = 130.0 * rng.uniform();
        let wd = 40.0 * (rng.uniform() - 0.5);
        let a = twin.forcing(&tubdrum_core::profile::SpeedState { theta: th, omega: w, omegadot: wd });
        let b = m.forcing(th, w, wd);
        assert!((a - b).norm() <= 1e-12 * b.norm().max(1.0), "{a} vs {b}");
    }
}

#[test]
fn twin_fed_with_a_profile_reproduces_the_core_stepper() {
    let m = machine_with(&[(0.185, 0.04, 0.0)]);
    let p = Profile::table(&[(0.0, 0.0), (3.0, 40.0), (4.0, 40.0), (6.0, 80.0)], Interpolation::Smooth).unwrap();
    for scheme in [Scheme::newmark_average(), Scheme::generalized_alpha(0.8).unwrap()] {
        let h = 1e-3;
        let mut st = Stepper::new(&m, &p, scheme, h).unwrap();
        let mut a = st.initial_state(0.0, Vec6::zeros(), Vec6::zeros()).unwrap();
        let mut twin = Twin::new(&m, &m.forcing_shape(), scheme, h).unwrap();
        let mut b = twin.start(0.0, Vec6::zeros(), Vec6::zeros(), p.state(0.0)).unwrap();
        let mut scale = 0.0f64;
        let mut diff = 0.0f64;
        for k in 1..=6000 {
            st.step(&mut a).unwrap();
            twin.step(&mut b, p.state(h * k as f64)).unwrap();
            scale = scale.max(a.q.norm());
            diff = diff.max((a.q - b.q).norm());
        }
        assert!(diff <= 1e-9 * scale, "{diff} vs {scale}");
    }
}

#[test]
fn twin_settles_on_the_steady_state_at_constant_speed() {
    let m = machine_with(&[(0.185, 0.0, 0.0)]);
    let w = 300.0 * std::f64::consts::PI / 30.0;
    let h = 2.0 * std::f64::consts::PI / w / 200.0;
    let mut twin = Twin::new(&m, &m.forcing_shape(), Scheme::generalized_alpha(0.9).unwrap(), h).unwrap();
    let speed = |t: f64| tubdrum_core::profile::SpeedState { theta: w * t, omega: w, omegadot: 0.0 };
    let mut s = twin.start(0.0, Vec6::zeros(), Vec6::zeros(), speed(0.0)).unwrap();
    // the slowest free decay, ζ·ω_n ≈ 0.028·2π·1.98 ≈ 0.35 1/s, leaves e^-7 ≈ 0.1 % after 20 s
    let n = (20.0 / h) as usize;
    for k in 1..=n {
        twin.step(&mut s, speed(h * k as f64)).unwrap();
    }
    let x = HarmonicSystem::new(&m).response(w).unwrap();
    let e = Complex::from_polar(1.0, w * s.t);
    let ss = Vec6::from_fn(|k, _| (x[k] * e).re);
    let xs = Vec6::from_fn(|k, _| x[k].norm());
    assert!((s.q - ss).norm() <= 1e-2 * xs.norm(), "{} vs {}", (s.q - ss).norm(), xs.norm());
}

#[test]
fn ramp_peak_is_the_maximum_of_the_stepper_run() {
    let m = machine_with(&[(0.185, 0.0, 0.0)]);
    let p = Profile::ramp(8.0, 0.0, 0.5 * TOP_SPEED).unwrap();
    let h = 1e-3;
    let pt = Vec3::from(FRONT_EDGE_TOP);
    let r = ramp_peak(&m, &m.forcing_shape(), &p, Scheme::newmark_average(), h, 9.0, &pt).unwrap();
    let mut st = Stepper::new(&m, &p, Scheme::newmark_average(), h).unwrap();
    let mut s = st.initial_state(0.0, Vec6::zeros(), Vec6::zeros()).unwrap();
    let tp = point_transfer(&pt);
    let mut best = 0.0f64;
    for _ in 0..r.steps {
        st.step(&mut s).unwrap();
        best = best.max((tp * s.q).norm());
    }
    assert!((r.excursion.0 - best).abs() <= 1e-9 * best);
}

#[test]
fn hanging_twin_uses_the_linearisation_about_the_static_equilibrium() {
    // With gravity the twin's C = G + D and K = A + ω̇·K_ω̇ are the linearisation's full matrices:
    // it reproduces the core stepper (which uses them too) when its forcing is the model's without
    // the unbalance weight moment U·g (not part of the twin's forcing; here the machine has U = 0
    // beyond a forcing shape given explicitly, so both see the same forcing).
    use tubdrum_core::firmware::reference::reference_builder_hanging;
    use tubdrum_core::model::UnbalanceSpec;
    let mut b = reference_builder_hanging::<f64>().unwrap();
    b.add_unbalance(&UnbalanceSpec { amount: Some(0.0), ..UnbalanceSpec::default() }).unwrap();
    let m = b.build().unwrap();
    let eq = m.equilibrium.expect("gravity gives an equilibrium");
    // the linearised G has entries beyond the paper model's α–γ pair when the tub is pitched
    assert!(eq.pose[3].abs() > 1e-4);
    let p = Profile::table(&[(0.0, 0.0), (2.0, 60.0)], Interpolation::Smooth).unwrap();
    let h = 1e-3;
    let scheme = Scheme::newmark_average();
    let mut st = Stepper::new(&m, &p, scheme, h).unwrap();
    let q0 = Vec6::new(0.002, -0.001, 0.003, 0.01, -0.005, 0.008);
    let mut a = st.initial_state(0.0, q0, Vec6::zeros()).unwrap();
    let mut twin = Twin::new(&m, &m.forcing_shape(), scheme, h).unwrap();
    let mut bs = twin.start(0.0, q0, Vec6::zeros(), p.state(0.0)).unwrap();
    let (mut scale, mut diff) = (0.0f64, 0.0f64);
    for k in 1..=2000 {
        st.step(&mut a).unwrap();
        twin.step(&mut bs, p.state(h * k as f64)).unwrap();
        scale = scale.max(a.q.norm());
        diff = diff.max((a.q - bs.q).norm());
    }
    assert!(diff <= 1e-9 * scale, "{diff} vs {scale}");
}

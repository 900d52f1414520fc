//! Time integration: measured orders, energy, exact vs adaptive, argument errors.
use tubdrum::core::profile::{Interpolation, Profile};
use tubdrum::core::stepper::{Scheme, Stepper};
use tubdrum::core::Vec6;
use tubdrum::transient::{self, Method, Options};
use tubdrum::Machine;

fn reference() -> Machine {
    Machine::reference().unwrap()
}

/// The reference machine with D = 0 and Q = 0 (no dampers' damping, no unbalance).
fn conservative() -> Machine {
    let text = tubdrum::REFERENCE_TOML
        .replace("damping = 175.0", "damping = 0.0")
        .replace("components = [36.397, 150.0, 100.0]", "components = [0.0, 0.0, 0.0]")
        .replace("amount = 0.185", "amount = 0.0");
    let m = Machine::from_toml_str(&text).unwrap();
    assert_eq!(m.model.damping_matrix(), tubdrum::core::Mat6::zeros());
    m
}

fn q_at_end(m: &Machine, p: &Profile<f64>, t_end: f64, opts: Options) -> Vec6<f64> {
    let opts = Options { t_eval: Some(vec![t_end]), ..opts };
    let r = transient::simulate(m, p, t_end, &opts).unwrap();
    Vec6::from_row_slice(&r.q[0..6])
}

/// Slopes log2(e(h)/e(h/2)) of the error at t_end against a much finer reference.
fn slopes(m: &Machine, p: &Profile<f64>, t_end: f64, method: Method, steps: &[f64], reference: &Vec6<f64>) -> Vec<f64> {
    let errs: Vec<f64> = steps
        .iter()
        .map(|&h| {
            let q = q_at_end(m, p, t_end, Options { method, step: Some(h), ..Options::default() });
            (q - reference).amax()
        })
        .collect();
    println!("{} errors {:?}", method.name(), errs.iter().map(|e| format!("{e:.3e}")).collect::<Vec<_>>());
    errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// A smooth problem: the reference machine on a C¹ ramp 0 → 30 rad/s over 2 s (one segment, so
/// the forcing is analytic in t on [0, 2]).
fn smooth_problem() -> (Machine, Profile<f64>, f64) {
    (reference(), Profile::smooth_ramp(2.0, 0.0, 30.0).unwrap(), 2.0)
}

#[test]
fn measured_orders_dopri5_newmark_generalized_alpha() {
    let (m, p, t_end) = smooth_problem();
    // reference: fixed-step DP5 with a step 8x below the finest DP5 step (error ~ 8^-5 smaller)
    let reference = q_at_end(&m, &p, t_end, Options { method: Method::Dopri5, step: Some(0.0025 / 8.0), ..Options::default() });
    let dp = slopes(&m, &p, t_end, Method::Dopri5, &[0.02, 0.01, 0.005, 0.0025], &reference);
    println!("dopri5 slopes {dp:.3?}");
    assert!(dp.iter().skip(1).all(|s| (*s - 5.0).abs() < 0.4), "{dp:?}");
    let steps = [4e-3, 2e-3, 1e-3, 5e-4];
    let nm = slopes(&m, &p, t_end, Method::Newmark, &steps, &reference);
    println!("newmark slopes {nm:.3?}");
    assert!(nm.iter().all(|s| (*s - 2.0).abs() < 0.15), "{nm:?}");
    for rho in [0.0, 0.5, 0.9] {
        let ga = slopes(&m, &p, t_end, Method::GeneralizedAlpha(rho), &steps, &reference);
        println!("generalized-alpha rho_inf={rho} slopes {ga:.3?}");
        assert!(ga.iter().all(|s| (*s - 2.0).abs() < 0.15), "{ga:?}");
    }
}

/// A linear table whose ω̇ jumps at 0.7 s and 1.3 s: the integrators land on the knots (and the
/// fixed-step ones restart the acceleration there), so the orders survive the kinks.
#[test]
fn measured_orders_hold_across_profile_kinks() {
    let m = reference();
    let p = Profile::table(&[(0.0, 0.0), (0.7, 20.0), (1.3, 24.0), (2.5, 40.0)], Interpolation::Linear).unwrap();
    let t_end = 2.0;
    let reference = q_at_end(&m, &p, t_end, Options { method: Method::Dopri5, step: Some(0.0025 / 8.0), ..Options::default() });
    let dp = slopes(&m, &p, t_end, Method::Dopri5, &[0.02, 0.01, 0.005, 0.0025], &reference);
    println!("kinked profile: dopri5 slopes {dp:.3?}");
    assert!(dp.iter().skip(1).all(|s| (*s - 5.0).abs() < 0.5), "{dp:?}");
    for method in [Method::Newmark, Method::GeneralizedAlpha(0.8)] {
        let sl = slopes(&m, &p, t_end, method, &[4e-3, 2e-3, 1e-3, 5e-4], &reference);
        println!("kinked profile: {} slopes {sl:.3?}", method.name());
        assert!(sl.iter().all(|s| (*s - 2.0).abs() < 0.2), "{sl:?}");
    }
}

#[test]
fn first_order_rhs_forcing_split_matches_machine_forcing() {
    let m = Machine::from_toml_str(
        &tubdrum::REFERENCE_TOML.replace("phase_deg = 0.0", "phase_deg = 0.0\n\n[[unbalance]]\namount = 0.05\naxial = 0.08\nphase_deg = 137.0"),
    )
    .unwrap();
    assert_eq!(m.model.unbalances().len(), 2);
    let p = Profile::constant(1.0).unwrap();
    let rhs = transient::rhs::Rhs::new(&m.model, &p).unwrap();
    for &(th, w, wd) in &[(0.3, 12.0, 0.0), (2.9, 50.0, 7.0), (-4.0, 0.0, -3.0), (100.0, 125.0, 6.0)] {
        let s = tubdrum::core::profile::SpeedState { theta: th, omega: w, omegadot: wd };
        let direct = rhs.minv() * m.model.forcing(th, w, wd);
        let split = rhs.minv_forcing(&s);
        assert!((direct - split).amax() <= 1e-13 * direct.amax().max(1e-300), "{direct} {split}");
    }
}

#[test]
fn newmark_conserves_energy_to_round_off_undamped_unforced_at_speed() {
    let m = conservative();
    let p = Profile::constant(60.0).unwrap(); // G ≠ 0, ω̇ = 0
    let mut st = Stepper::new(&m.model, &p, Scheme::newmark_average(), 2e-3).unwrap();
    let q0 = Vec6::new(1e-3, -2e-3, 3e-3, 0.01, -0.004, 0.006);
    let mut s = st.initial_state(0.0, q0, Vec6::zeros()).unwrap();
    let e0 = st.energy(&s);
    let mut worst: f64 = 0.0;
    for _ in 0..20_000 {
        st.step(&mut s).unwrap();
        worst = worst.max((st.energy(&s) - e0).abs() / e0);
    }
    println!("newmark relative energy drift over 20000 steps: {worst:.2e}");
    assert!(worst < 1e-11, "{worst}");
    // generalized-α with ρ∞ < 1 dissipates, never creates energy
    let mut st = Stepper::new(&m.model, &p, Scheme::generalized_alpha(0.5).unwrap(), 2e-3).unwrap();
    let mut s = st.initial_state(0.0, q0, Vec6::zeros()).unwrap();
    for _ in 0..2000 {
        st.step(&mut s).unwrap();
    }
    assert!(st.energy(&s) <= e0 * (1.0 + 1e-12));
}

#[test]
fn exact_matches_tight_dopri5_at_constant_speed() {
    let m = reference();
    let p = Profile::constant(tubdrum::rpm(400.0)).unwrap();
    let t_eval: Vec<f64> = (0..=400).map(|i| i as f64 * 0.01).collect();
    let base = Options { t_eval: Some(t_eval), q0: [1e-3, 0.0, -2e-3, 0.0, 0.003, 0.0], ..Options::default() };
    let ex = transient::simulate(&m, &p, 4.0, &Options { method: Method::Auto, ..base.clone() }).unwrap();
    assert_eq!(ex.method, Method::Exact);
    let dp = transient::simulate(&m, &p, 4.0, &Options { method: Method::Dopri5, rtol: 1e-13, ..base }).unwrap();
    let scale = ex.q.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let err = ex.q.iter().zip(&dp.q).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    println!("exact vs dopri5(rtol 1e-13): {:.2e} relative; dopri5 steps {}", err / scale, dp.stats.n_steps);
    assert!(err <= 1e-9 * scale);
}

#[test]
fn bad_arguments_are_errors_not_panics() {
    let m = reference();
    let p = Profile::ramp(2.0, 0.0, 50.0).unwrap();
    let run = |t_end: f64, o: Options| transient::simulate(&m, &p, t_end, &o);
    let arg = |r: tubdrum::Result<transient::Transient>, name: &str| match r {
        Err(tubdrum::Error::Argument { name: n, .. }) => assert_eq!(n, name),
        Err(e) => panic!("expected an argument error on {name}, got {e}"),
        Ok(_) => panic!("expected an error on {name}"),
    };
    arg(run(0.0, Options::default()), "t_end");
    arg(run(f64::NAN, Options::default()), "t_end");
    arg(run(1.0, Options { t_eval: Some(vec![0.5, 0.2]), ..Options::default() }), "t_eval");
    arg(run(1.0, Options { t_eval: Some(vec![0.5, 2.0]), ..Options::default() }), "t_eval");
    arg(run(1.0, Options { rtol: 0.0, ..Options::default() }), "rtol");
    arg(run(1.0, Options { rtol: f64::NAN, ..Options::default() }), "rtol");
    arg(run(1.0, Options { method: Method::Exact, ..Options::default() }), "method");
    arg(run(1.0, Options { method: Method::GeneralizedAlpha(2.0), ..Options::default() }), "rho_inf");
    arg(run(1.0, Options { step: Some(-1.0), method: Method::Newmark, ..Options::default() }), "step");
    assert!(Method::parse("rk4", 1.0).is_err());
    assert!(matches!(run(1e9, Options::default()), Err(tubdrum::Error::Resource(_))));
    assert!(matches!(
        run(1e3, Options { method: Method::Newmark, step: Some(1e-12), ..Options::default() }),
        Err(tubdrum::Error::Resource(_))
    ));
    assert!(transient::profile_from_points(&[(0.0, 1.0), (0.0, 2.0)], Interpolation::Linear).is_err());
    assert!(transient::profile_from_points(&[(0.0, -1.0)], Interpolation::Linear).is_err());
}

#[test]
fn scenario_profile_is_the_reference_run_up() {
    let m = reference();
    let p = transient::profile_from_scenario(&m).unwrap();
    assert!((p.speed(20.0) - tubdrum::rpm(1200.0)).abs() < 1e-12);
    assert!((p.theta(20.0) - 0.5 * 20.0 * tubdrum::rpm(1200.0)).abs() < 1e-9);
}

#[test]
fn outputs_on_demand_are_the_eager_outputs_bit_for_bit() {
    // the reference machine, the hanging one (a static pose: pose = q_s + q) and the friction one
    // (dampers on axes, taken slipping by the linear model), each through a run-up
    let machines = [
        reference(),
        Machine::from_toml_str(include_str!("../../../python/tubdrum/machines/hanging.toml")).unwrap(),
        Machine::from_toml_str(include_str!("../../../python/tubdrum/machines/friction.toml")).unwrap(),
    ];
    let p = Profile::table(&[(0.0, 0.0), (2.0, 80.0)], Interpolation::Linear).unwrap();
    let t_eval: Vec<f64> = (0..=400).map(|i| 2.0 * i as f64 / 400.0).collect();
    for m in &machines {
        let opts = Options { model: transient::Model::Linear, t_eval: Some(t_eval.clone()), ..Options::default() };
        let eager = transient::simulate(m, &p, 2.0, &opts).unwrap();
        let hist = transient::simulate_history_with(m, &p, 2.0, &opts, Some(&t_eval), tubdrum::Cancel::NEVER).unwrap();
        assert!(eager.outputs && !hist.outputs);
        assert!(hist.support_forces.is_empty() && hist.pose.is_empty() && hist.theta.is_empty());
        assert_eq!(eager.t, hist.t);
        assert_eq!(eager.q, hist.q);
        assert_eq!(eager.qdot, hist.qdot);
        assert_eq!(eager.model_name(), hist.model_name());
        let o = transient::linear_outputs(m, &hist.q, &hist.qdot);
        // bit patterns: a damper given by components has NaN for its axial force
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        assert_eq!(bits(&o.pose), bits(&eager.pose));
        assert_eq!(bits(&o.support_forces), bits(&eager.support_forces));
        let (a, b) = (&o.contact, &eager.contact);
        assert_eq!(bits(&a.damper_forces), bits(&b.damper_forces));
        assert_eq!(bits(&a.stop_forces), bits(&b.stop_forces));
        assert_eq!(bits(&a.stop_min_gaps), bits(&b.stop_min_gaps));
        assert_eq!((a.n_dampers, a.n_stops, &a.stop_impacts, a.friction_state), (b.n_dampers, b.n_stops, &b.stop_impacts, b.friction_state));
        assert!(a.n_dampers > 0);
    }
}

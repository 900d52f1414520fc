//! method="dop853": the DOP853 tableau's order conditions, its measured order (8) at fixed step,
//! its dense output against the steps themselves, the exact constant-speed solution, the dopri5
//! run-up at tight tolerance, and its argument errors.
use tubdrum::core::profile::Profile;
use tubdrum::transient::{self, Method, Model, Options};
use tubdrum::Machine;

fn reference() -> Machine {
    Machine::reference().unwrap()
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

#[test]
fn measured_order_is_eight_at_fixed_step() {
    // a C¹ ramp 0 → 30 rad/s over 2 s (analytic forcing on one segment); the error at t_end against
    // the same method at a step 4× below the finest (its error ~4⁸ = 65536× smaller)
    let (m, p, t_end) = (reference(), Profile::smooth_ramp(2.0, 0.0, 30.0).unwrap(), 2.0);
    let at_end = |h: f64| {
        let o = Options { method: Method::Dop853, step: Some(h), t_eval: Some(vec![t_end]), ..Options::default() };
        transient::simulate(&m, &p, t_end, &o).unwrap().q
    };
    let reference = at_end(0.01 / 4.0);
    let errs: Vec<f64> = [0.08, 0.04, 0.02, 0.01].iter().map(|&h| max_rel(&at_end(h), &reference)).collect();
    let slopes: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("dop853 fixed-step errors {errs:?}, slopes {slopes:.2?}");
    assert!(slopes.iter().skip(1).all(|s| (*s - 8.0).abs() < 0.8), "{slopes:?}");
}

#[test]
fn dense_output_agrees_with_the_steps_it_interpolates() {
    // fixed step 10 ms: outputs on the step ends are the steps' own values; outputs between them are
    // the 7th-order continuous extension, compared with a run whose steps end there (5 ms, 2.5 ms
    // steps include the midpoints; their own error is ~2⁸× below the 10 ms run's)
    let (m, p, t_end) = (reference(), Profile::smooth_ramp(2.0, 0.0, 30.0).unwrap(), 2.0);
    let mids: Vec<f64> = (0..200).map(|i| 0.005 + 0.01 * i as f64).collect();
    let run = |h: f64, te: &[f64]| {
        let o = Options { method: Method::Dop853, step: Some(h), t_eval: Some(te.to_vec()), ..Options::default() };
        transient::simulate(&m, &p, t_end, &o).unwrap().q
    };
    let coarse = run(0.01, &mids);
    let fine = run(0.0025, &mids);
    let e_dense = max_rel(&coarse, &fine);
    let ends: Vec<f64> = (1..=200).map(|i| 0.01 * i as f64).collect();
    let e_steps = max_rel(&run(0.01, &ends), &run(0.0025, &ends));
    println!("dense output error {e_dense:.2e}, step error {e_steps:.2e}");
    // the extension is of order 7 against the steps' 8: a few times the step error, not orders more
    assert!(e_dense < 1e-6 && e_dense < 50.0 * e_steps.max(1e-12), "{e_dense:e} vs {e_steps:e}");
}

#[test]
fn matches_the_exact_solution_at_constant_speed() {
    // the exact method (steady state + state-transition matrix) is independent of any Runge–Kutta
    let m = reference();
    let p = Profile::constant(tubdrum::rpm(400.0)).unwrap();
    let t_eval: Vec<f64> = (0..=400).map(|i| i as f64 * 0.01).collect();
    let base = Options { t_eval: Some(t_eval), q0: [1e-3, 0.0, -2e-3, 0.0, 0.003, 0.0], ..Options::default() };
    let ex = transient::simulate(&m, &p, 4.0, &Options { method: Method::Exact, ..base.clone() }).unwrap();
    let d8 = transient::simulate(&m, &p, 4.0, &Options { method: Method::Dop853, rtol: 1e-12, ..base }).unwrap();
    assert_eq!(d8.method, Method::Dop853);
    let e = max_rel(&d8.q, &ex.q);
    println!("dop853 rtol 1e-12 vs exact: {e:.2e}; {} steps, {} RHS", d8.stats.n_steps, d8.stats.n_rhs);
    assert!(e < 1e-9, "{e:e}");
}

#[test]
fn run_up_agrees_with_tight_dopri5_and_error_follows_rtol() {
    let m = reference();
    let p = Profile::ramp(20.0, 0.0, tubdrum::rpm(1200.0)).unwrap();
    let t_eval: Vec<f64> = (0..=4000).map(|i| i as f64 * 0.005).collect();
    let o = |method, rtol| Options { method, rtol, t_eval: Some(t_eval.clone()), ..Options::default() };
    let reference = transient::simulate(&m, &p, 20.0, &o(Method::Dopri5, 1e-12)).unwrap().q;
    let mut prev = f64::INFINITY;
    for rtol in [1e-6, 1e-8, 1e-10] {
        let r = transient::simulate(&m, &p, 20.0, &o(Method::Dop853, rtol)).unwrap();
        let e = max_rel(&r.q, &reference);
        println!("dop853 rtol {rtol:e}: error {e:.2e}, {} steps, {} rejected, {} RHS", r.stats.n_steps, r.stats.n_rejected, r.stats.n_rhs);
        assert!(e < 300.0 * rtol, "rtol {rtol:e}: {e:e}");
        assert!(e < prev);
        prev = e;
    }
}

#[test]
fn bad_uses_are_errors_naming_the_field() {
    let m = reference();
    let p = Profile::ramp(2.0, 0.0, 50.0).unwrap();
    for (o, field) in [
        (Options { method: Method::Dop853, rtol: 0.0, ..Options::default() }, "rtol"),
        (Options { method: Method::Dop853, rtol: f64::NAN, ..Options::default() }, "rtol"),
        (Options { method: Method::Dop853, step: Some(-1.0), ..Options::default() }, "step"),
        (Options { method: Method::Dop853, model: Model::Nonlinear, ..Options::default() }, "method"),
    ] {
        let e = transient::simulate(&m, &p, 2.0, &o).unwrap_err();
        assert!(matches!(&e, tubdrum::Error::Argument { name, .. } if name == field), "{field}: {e:?}");
    }
    assert_eq!(Method::parse("dop853", 0.9).unwrap(), Method::Dop853);
    assert_eq!(Method::Dop853.name(), "dop853");
    let e = Method::parse("dop54", 0.9).unwrap_err();
    assert!(e.to_string().contains("dop853"), "{e}");
}

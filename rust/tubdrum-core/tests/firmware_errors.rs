//! Every error path of the firmware module reachable by bad input returns an error that names the
//! argument, and nothing panics on random input (proptest, including NaN and infinities).
#![allow(clippy::unwrap_used)]

use proptest::prelude::*;
use tubdrum_core::firmware::demod::{DemodConfig, Demodulator};
use tubdrum_core::firmware::estimate::{estimate_unbalance, EstimateConfig, Measurement};
use tubdrum_core::firmware::limit::{safe_top_speed, LimitSpec};
use tubdrum_core::firmware::reference::{reference_machine, FRONT_EDGE_TOP};
use tubdrum_core::firmware::twin::{ramp_peak, Twin};
use tubdrum_core::firmware::{Quantity, Sensor};
use tubdrum_core::profile::{Profile, SpeedState};
use tubdrum_core::stepper::Scheme;
use tubdrum_core::{Complex, Machine, Vec3, Vec6};

/// Any f64, with NaN, ±inf, 0, huge and tiny values over-represented.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -1e3..1e3f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(1e300),
        1 => Just(-1e-300),
        1 => any::<f64>(),
    ]
}

/// Cases per property: 200, or `TUBDRUM_FUZZ_CASES` for a longer local search.
fn cases() -> u32 {
    std::env::var("TUBDRUM_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(200)
}

fn machine() -> Machine<f64> {
    reference_machine::<f64>(0.185, 0.02, 10.0).unwrap()
}

fn sensor() -> Sensor<f64> {
    Sensor::new([0.0, 0.175, 0.3], [1.0, 0.0, 0.0], Quantity::Acceleration).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn sensor_new(p in prop::array::uniform3(wild()), d in prop::array::uniform3(wild())) {
        match Sensor::new(p, d, Quantity::Displacement) {
            Ok(s) => {
                prop_assert!(p.iter().chain(d.iter()).all(|v| v.is_finite()));
                prop_assert!((s.direction.norm() - 1.0).abs() < 1e-12);
            }
            Err(e) => prop_assert!(e.field == "sensor.point" || e.field == "sensor.direction"),
        }
    }

    #[test]
    fn demodulator_never_panics(dt in wild(), revs in 0u32..4, k in 0usize..7,
                                samples in prop::collection::vec((wild(), wild()), 0..200)) {
        let cfg = DemodConfig { revolutions: revs, harmonics: k, sample_interval: dt };
        match Demodulator::new(cfg) {
            Err(e) => prop_assert!(["revolutions", "harmonics", "sample_interval"].contains(&e.field)),
            Ok(mut d) => {
                for (s, th) in samples {
                    match d.push(s, th) {
                        Ok(Some(h)) => prop_assert!(h.samples > 0.0),
                        Ok(None) => {}
                        Err(e) => prop_assert!(e.field == "sample" || e.field == "theta"),
                    }
                }
            }
        }
    }

    #[test]
    fn estimate_never_panics(rows in prop::collection::vec((wild(), wild(), wild(), wild()), 0..6),
                             ya in wild(), yb in wild(), cond in wild()) {
        let m = machine();
        let meas: Vec<Measurement<f64>> = rows
            .iter()
            .map(|&(w, re, im, s)| Measurement { sensor: sensor(), speed: w, amplitude: Complex::new(re, im), sigma: s })
            .collect();
        let cfg = EstimateConfig { max_condition: cond, ..EstimateConfig::new([ya, yb]) };
        let bad_speed = meas.iter().any(|x| !(x.speed.is_finite() && x.speed > 0.0));
        match estimate_unbalance(&m, &meas, &cfg) {
            Ok(e) => {
                prop_assert!(!meas.is_empty() && !bad_speed);
                prop_assert!(!e.amount.is_nan());
            }
            Err(e) => prop_assert!(e.field.starts_with("measurements") || ["planes", "max_condition", "speeds"].contains(&e.field),
                                   "{}", e.field),
        }
    }

    #[test]
    fn limit_never_panics(clear in wild(), force in wild(), top in 0.0..200.0f64, useful in wild(),
                          n in 0usize..40, margin in wild(), shape_scale in wild()) {
        let m = machine();
        let shape = m.forcing_shape() * Complex::new(shape_scale, 0.0);
        let spec = LimitSpec { n_speeds: n, passage_margin: margin, ..LimitSpec::new(FRONT_EDGE_TOP, clear, force, top, useful) };
        match safe_top_speed(&m, &shape, &spec) {
            Ok(l) => {
                prop_assert!(l.top_speed >= 0.0 && l.top_speed <= top);
                prop_assert!(clear > 0.0 && force > 0.0 && n >= 2 && margin >= 1.0);
            }
            Err(e) => prop_assert!(["clearance", "force_limit", "top_speed", "useful_speed", "n_speeds",
                                    "passage_margin", "forcing_shape", "speeds"].contains(&e.field), "{}", e.field),
        }
    }

    #[test]
    fn twin_never_panics(h in wild(), th in wild(), w in wild(), wd in wild(), q0 in wild()) {
        let m = machine();
        match Twin::new(&m, &m.forcing_shape(), Scheme::newmark_average(), h) {
            Err(e) => prop_assert_eq!(e.field, "step"),
            Ok(mut t) => {
                let sp = SpeedState { theta: th, omega: w, omegadot: wd };
                match t.start(0.0, Vec6::from_element(q0), Vec6::zeros(), sp) {
                    Err(e) => prop_assert!(e.field.starts_with("speed") || e.field == "q"),
                    Ok(mut s) => {
                        for _ in 0..5 {
                            if let Err(e) = t.step(&mut s, sp) {
                                prop_assert!(e.field == "state" || e.field == "effective_matrix");
                                break;
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn ramp_peak_rejects_bad_arguments(t_end in wild(), h in wild()) {
        // only arguments that are errors, or runs of at most 10⁴ steps (test time)
        prop_assume!(!(t_end.is_finite() && h.is_finite() && t_end > 0.0 && h > 0.0) || t_end / h > 1e8 || t_end / h < 1e4);
        let m = machine();
        let p = Profile::ramp(1.0, 0.0, 50.0).unwrap();
        match ramp_peak(&m, &m.forcing_shape(), &p, Scheme::newmark_average(), h, t_end, &Vec3::from(FRONT_EDGE_TOP)) {
            Ok(r) => prop_assert!(r.steps as f64 <= 1e4 + 1.0),
            Err(e) => prop_assert!(["step", "t_end", "state", "effective_matrix"].contains(&e.field), "{}", e.field),
        }
    }
}

/// The error of each bad argument names it (deterministic spot checks of the table above).
#[test]
fn errors_name_the_argument() {
    let m = machine();
    let ok = Measurement { sensor: sensor(), speed: 40.0, amplitude: Complex::new(1.0, 0.0), sigma: 0.1 };
    let cfg = EstimateConfig::new([-0.1, 0.1]);
    let field = |r: tubdrum_core::error::Result<_>| r.map(|_: tubdrum_core::firmware::estimate::UnbalanceEstimate<f64>| ()).unwrap_err().field;
    assert_eq!(field(estimate_unbalance(&m, &[], &cfg)), "measurements");
    assert_eq!(field(estimate_unbalance(&m, &[Measurement { speed: -1.0, ..ok }], &cfg)), "measurements.speed");
    assert_eq!(field(estimate_unbalance(&m, &[Measurement { sigma: f64::NAN, ..ok }], &cfg)), "measurements.sigma");
    assert_eq!(field(estimate_unbalance(&m, &[ok, Measurement { sigma: 0.0, ..ok }], &cfg)), "measurements.sigma");
    assert_eq!(field(estimate_unbalance(&m, &[ok], &EstimateConfig::new([0.1, 0.1]))), "planes");
    assert_eq!(field(estimate_unbalance(&m, &[ok], &EstimateConfig { min_snr: 0.0, ..cfg })), "min_snr");
    let spec = LimitSpec::new(FRONT_EDGE_TOP, 0.02, 200.0, 100.0, 0.0);
    let shape = m.forcing_shape();
    for (s, f) in [
        (LimitSpec { clearance: -1.0, ..spec }, "clearance"),
        (LimitSpec { force_limit: f64::NAN, ..spec }, "force_limit"),
        (LimitSpec { top_speed: 0.0, ..spec }, "top_speed"),
        (LimitSpec { useful_speed: -1.0, ..spec }, "useful_speed"),
        (LimitSpec { n_speeds: 1, ..spec }, "n_speeds"),
        (LimitSpec { passage_margin: 0.9, ..spec }, "passage_margin"),
    ] {
        assert_eq!(safe_top_speed(&m, &shape, &s).unwrap_err().field, f);
    }
    assert!(safe_top_speed(&m, &shape, &LimitSpec { force_limit: f64::INFINITY, ..spec }).is_ok());
    let p = Profile::ramp(1.0, 0.0, 50.0).unwrap();
    let pt = Vec3::from(FRONT_EDGE_TOP);
    let r = ramp_peak(&m, &shape, &p, Scheme::newmark_average(), 1e-9, 1e3, &pt);
    assert_eq!(r.unwrap_err().field, "t_end");
    // one step longer than the run, so long that θ = ½·α·t² overflows: t_end out of range too
    let r = ramp_peak(&m, &shape, &p, Scheme::newmark_average(), 4.4996411694177377e306, 1e300, &pt);
    assert_eq!(r.unwrap_err().field, "t_end");
}

//! Cancellation: every cancellable analysis stops with `Error::Interrupted`
//! once its flag is set, and gives exactly the uncancelled result when it is not.

use nalgebra::Vector3;
use std::sync::atomic::AtomicBool;
use toml::Value;
use tubdrum::modal::{campbell, CampbellOptions};
use tubdrum::sweep::{sweep, sweep_with, Output, Reduce, Variants, DEFAULT_MAX_BYTES};
use tubdrum::transient::{simulate, simulate_with, Method, Options};
use tubdrum::{audit, harmonic, Cancel, Error, Machine};
use tubdrum_core::profile::Profile;

fn interrupted<T: std::fmt::Debug>(r: tubdrum::Result<T>) {
    match r {
        Err(Error::Interrupted) => {}
        other => panic!("expected Error::Interrupted, got {other:?}"),
    }
}

#[test]
fn a_set_flag_stops_every_long_analysis() {
    let m = Machine::reference().unwrap();
    let set = AtomicBool::new(true);
    let stop = Cancel::on(&set);
    let speeds: Vec<f64> = (1..=200).map(|k| k as f64 * 0.6).collect();
    let paths = vec!["drum.center".to_string()];
    let grid = Variants::Grid(vec![vec![Value::Float(0.0), Value::Float(0.05)]]);
    interrupted(sweep_with(&m, &paths, &grid, &speeds, &Output::Q, Reduce::Max, 0, None, DEFAULT_MAX_BYTES, stop));
    interrupted(campbell(&m, &speeds, &CampbellOptions { cancel: stop, ..Default::default() }));
    interrupted(harmonic::unbalance_response_with(&m, &speeds, None, stop));
    let probe = [Vector3::new(0.0, 0.175, 0.30)];
    interrupted(audit::evaluate_layouts_with(&m, &paths, &[vec![0.0], vec![0.02]], &probe, &speeds, false, false, stop));
    let ramp = Profile::<f64>::ramp(2.0, 0.0, 60.0).unwrap();
    for method in [Method::Dopri5, Method::Newmark] {
        interrupted(simulate_with(&m, &ramp, 2.0, &Options { method, ..Options::default() }, stop));
    }
    let constant = Profile::<f64>::constant(60.0).unwrap();
    interrupted(simulate_with(&m, &constant, 2.0, &Options { method: Method::Exact, ..Options::default() }, stop));
}

#[test]
fn an_unset_flag_changes_nothing() {
    let m = Machine::reference().unwrap();
    let clear = AtomicBool::new(false);
    let go = Cancel::on(&clear);
    let speeds: Vec<f64> = (1..=200).map(|k| k as f64 * 0.6).collect();
    let paths = vec!["drum.center".to_string()];
    let grid = Variants::Grid(vec![vec![Value::Float(0.0), Value::Float(0.05)]]);
    let a = sweep(&m, &paths, &grid, &speeds, &Output::Q, Reduce::Max, 0, None, DEFAULT_MAX_BYTES).unwrap();
    let b = sweep_with(&m, &paths, &grid, &speeds, &Output::Q, Reduce::Max, 0, None, DEFAULT_MAX_BYTES, go).unwrap();
    assert_eq!(a.values, b.values);
    let a = campbell(&m, &speeds, &CampbellOptions::default()).unwrap();
    let b = campbell(&m, &speeds, &CampbellOptions { cancel: go, ..Default::default() }).unwrap();
    assert_eq!(format!("{:?}", a.eigenvalues), format!("{:?}", b.eigenvalues));
    let ramp = Profile::<f64>::ramp(2.0, 0.0, 60.0).unwrap();
    let a = simulate(&m, &ramp, 2.0, &Options::default()).unwrap();
    let b = simulate_with(&m, &ramp, 2.0, &Options::default(), go).unwrap();
    assert_eq!(a.q, b.q);
}

//! Sweeps in Rust: which paths compile to spec patches, and grid order / reductions against the
//! single-machine response.
use tubdrum::harmonic::unbalance_response;
use tubdrum::sweep::{expand_all, is_fast_path, sweep, Output, Reduce, SweepOptions, Variants};
use tubdrum::Machine;
use toml::Value;

#[test]
fn numeric_fields_take_the_fast_path_and_the_rest_the_slow_one() {
    let m = Machine::reference().unwrap();
    let sc = &m.scenario;
    for p in [
        "tub.mass", "drum.mass", "drum.center", "drum.axis", "drum.axis[0]", "drum.radius", "drum.inertia.polar",
        "unbalance[0].amount", "unbalance[*].phase_deg", "spring[0].stiffness", "spring[*].rotation_deg",
        "spring[1].attach[1]", "spring[2].components", "spring[2].components[0]", "damper[*].damping",
        "damper[0].lateral_damping", "probe[0].point", "probe[0].point[2]",
    ] {
        assert!(is_fast_path(sc, p), "{p} should be a spec patch");
    }
    for p in [
        "name", "tub.inertia", "drum.length", "spring[0].projection", "spring[0].name", "spring[9].stiffness",
        "spring[0].anchor[1]", "spring[0].stifness", "operation.speed_rpm", "spring[0].attach[3]",
    ] {
        assert!(!is_fast_path(sc, p), "{p} should take the slow path");
    }
    // [*] expands to the entries that set the field: the bellows (components) has no rotation_deg
    assert_eq!(expand_all(sc, "spring[*].rotation_deg"), vec!["spring[0].rotation_deg", "spring[1].rotation_deg"]);
    assert_eq!(expand_all(sc, "probe[*].point"), vec!["probe[0].point"]);
    assert_eq!(expand_all(sc, "spring[*].anchor"), vec!["spring[*].anchor"]);
}

#[test]
fn grid_order_and_full_reduction_match_single_responses() {
    let m = Machine::reference().unwrap();
    let speeds: Vec<f64> = (1..120).map(|i| i as f64).collect();
    let paths = vec!["drum.center".to_string(), "unbalance[0].phase_deg".to_string()];
    let grid = Variants::Grid(vec![
        vec![Value::Float(0.0), Value::Float(0.05), Value::Float(0.09)],
        vec![Value::Integer(0), Value::Float(90.0)],
    ]);
    let full = sweep(&m, &paths, &grid, &speeds, &Output::Q, &SweepOptions { reduce: Reduce::Full, chunk: 2, threads: Some(2), ..Default::default() }).unwrap();
    let max = sweep(&m, &paths, &grid, &speeds, &Output::Q, &SweepOptions { chunk: 1, threads: Some(1), ..Default::default() }).unwrap();
    assert_eq!((full.n, full.dim), (6, 6));
    let mut i = 0;
    for yd in [0.0, 0.05, 0.09] {
        for ph in [0.0, 90.0] {
            let v = m
                .with_changes(&[(paths[0].clone(), Value::Float(yd)), (paths[1].clone(), Value::Float(ph))])
                .unwrap();
            let r = unbalance_response(&v, &speeds, None).unwrap();
            for (k, x) in r.q.iter().enumerate() {
                for d in 0..6 {
                    assert_eq!(full.full[(i * speeds.len() + k) * 6 + d], x[d], "variant {i} speed {k} dof {d}");
                }
            }
            for d in 0..6 {
                let (kbest, best) = r
                    .q
                    .iter()
                    .enumerate()
                    .map(|(k, x)| (k, x[d].norm()))
                    .fold((0, -1.0), |a, b| if b.1 > a.1 { b } else { a });
                assert!((max.values[i * 6 + d] - best).abs() <= 1e-15 * best.max(1e-300));
                assert_eq!(max.at_speed[i * 6 + d], speeds[kbest]);
            }
            i += 1;
        }
    }
}

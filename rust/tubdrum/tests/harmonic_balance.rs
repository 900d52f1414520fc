//! Harmonic balance: the slow-flow stability the paths report against the first-harmonic Hill
//! method (the 24 eigenvalues of the quadratic problem, those with |Im λ| < ω), point by point, on
//! a path with a fold (a Jenkins oscillator with a ±x dead band) and on the friction machine.
#![allow(clippy::expect_used)]

use tubdrum::harmonic_balance::{chains, continue_path, friction_elements, stop_elements, HarmonicBalance};
use tubdrum::Cancel;

const DEAD_BAND: &str = r#"
name = "two one-DOF Jenkins oscillators"

[[damper]]
anchor = [-1000.0, 0.0, 0.0]
attach = [0.0, 0.0, 0.0]
damping = 5.0
friction = 10.0
mount_stiffness = 30000.0

[[damper]]
anchor = [0.0, 0.0, -1000.0]
attach = [0.0, 0.0, 0.0]
damping = 5.0
friction = 40.0
mount_stiffness = 30000.0

[drum]
mass = 10.0

[drum.inertia]
polar = 0.2
transverse = 0.1

[[probe]]
name = "O"
point = [0.0, 0.0, 0.0]

[[spring]]
attach = [1.0, 0, 0]
components = [4000.0, 4000.0, 4000.0]

[[spring]]
attach = [-1.0, 0, 0]
components = [4000.0, 4000.0, 4000.0]

[[spring]]
attach = [0, 1.0, 0]
components = [4000.0, 4000.0, 4000.0]

[[spring]]
attach = [0, -1.0, 0]
components = [4000.0, 4000.0, 4000.0]

[[spring]]
attach = [0, 0, 1.0]
components = [4000.0, 4000.0, 4000.0]

[[spring]]
attach = [0, 0, -1.0]
components = [4000.0, 4000.0, 4000.0]

[[stop]]
attach = [0.0, 0.0, 0.0]
clearance = 0.005
direction = [1.0, 0.0, 0.0]
name = "stop +1x"
stiffness = 10000.0

[[stop]]
attach = [0.0, 0.0, 0.0]
clearance = 0.005
direction = [-1.0, 0.0, 0.0]
name = "stop -1x"
stiffness = 10000.0

[tub]
inertia = [2.0, 2.0, 2.0]
mass = 50.0

[[unbalance]]
amount = 0.03

"#;

fn real(q: &tubdrum::core::CVec6<f64>) -> nalgebra::SVector<f64, 12> {
    let mut v = nalgebra::SVector::<f64, 12>::zeros();
    for (i, z) in q.iter().enumerate() {
        v[i] = z.re;
        v[i + 6] = z.im;
    }
    v
}

fn check(toml: &str, speeds: &[f64], with_stops: bool, expect_unstable: bool) {
    let m = tubdrum::Machine::from_toml_str(toml).expect("scenario");
    let model = m.model;
    let fr = friction_elements(&model, &chains(&model));
    let mut hb = HarmonicBalance::new(&model, fr);
    if with_stops {
        hb = hb.with_stops(stop_elements(&model));
    }
    let path = continue_path(&hb, speeds, Cancel::NEVER).expect("path");
    let mut unstable = 0;
    for p in path.points.iter().filter(|p| !p.fold) {
        let x = real(&p.q);
        let (hill, g_hill) = hb.stability(&x, p.speed);
        let (slow, g_slow) = hb.slow_flow_stability(&x, p.speed);
        assert_eq!(hill, slow, "at {} rad/s: Hill {g_hill}, slow flow {g_slow}", p.speed);
        assert_eq!(p.stable, slow);
        unstable += usize::from(!slow);
    }
    assert_eq!(unstable > 0, expect_unstable, "{unstable} unstable points");
}

#[test]
fn slow_flow_and_hill_agree_through_a_fold() {
    let speeds: Vec<f64> = (0..300).map(|k| 15.03 + k as f64 * (30.0 - 15.03) / 299.0).collect();
    check(DEAD_BAND, &speeds, true, true);
}

#[test]
fn slow_flow_and_hill_agree_on_the_friction_machine() {
    let toml = include_str!("../../../python/tubdrum/machines/friction.toml");
    let speeds: Vec<f64> = (0..400).map(|k| tubdrum::rpm(30.0 + k as f64 * (1200.0 - 30.0) / 399.0)).collect();
    check(toml, &speeds, false, false);
}

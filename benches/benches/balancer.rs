//! Criterion benchmarks of the self-balancing devices on the reference machine (a two-ball
//! balancer, 2 × 0.5 kg on R_b = 0.2 m):
//! - one evaluation of the coupled (6 + 2) equations of motion against the large-motion model's
//!   6-DOF one at the same state (the cost per right-hand side);
//! - a 60 s spin (0 → 1200 rpm in 10 s, then 50 s at 1200 rpm), Dormand–Prince at rtol 1e-8,
//!   with and without the balancer (two output samples).
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tubdrum::core::large_motion::{self, Drive};
use tubdrum::core::profile::{Interpolation, Profile};
use tubdrum::core::Vec6;
use tubdrum::transient::{Model, Options};

const BALLS: &str = "\n[[balancer]]\nkind = \"ball\"\nmass = 1.0\nradius = 0.2\ndrag = 0.01\ncount = 2\nball_diameter = 0.03\n";

fn bench(c: &mut Criterion) {
    let bare = tubdrum::Machine::reference().expect("reference machine");
    let m = tubdrum::Machine::from_toml_str(&format!("{}{BALLS}", tubdrum::REFERENCE_TOML)).expect("with balancer");
    let dev = m.balancers().expect("devices");
    let q = Vec6::new(1e-3, -2e-4, 5e-4, 1e-3, -2e-3, 5e-4);
    let v = Vec6::new(0.05, 0.01, -0.03, 0.02, 0.01, -0.04);
    let drive = Drive { theta: 1.3, omega: 120.0, omegadot: 5.0 };
    c.bench_function("balancer/rhs_large_motion_6dof", |b| {
        b.iter(|| large_motion::acceleration(&bare.model, black_box(&q), &v, &drive).expect("rhs"))
    });
    c.bench_function("balancer/rhs_two_balls_6plus2", |b| {
        let mut pdd = [0.0; tubdrum::core::balancer::MAX_PARTICLES];
        b.iter(|| {
            tubdrum::core::balancer::acceleration(&m.model, &dev, black_box(&q), &v, &[2.6, 3.7], &[0.1, -0.2], &drive, &mut pdd)
                .expect("rhs")
        })
    });
    let w = tubdrum::rpm(1200.0);
    let spin = Profile::table(&[(0.0, 0.0), (10.0, w), (60.0, w)], Interpolation::Linear).expect("profile");
    let o = Options { model: Model::Nonlinear, t_eval: Some(vec![0.0, 60.0]), ..Options::default() };
    c.bench_function("balancer/spin_60s_two_balls", |b| {
        b.iter(|| tubdrum::balancer::simulate(&m, black_box(&spin), 60.0, &o, None, tubdrum::Cancel::NEVER).expect("spin"))
    });
    c.bench_function("balancer/spin_60s_without", |b| b.iter(|| tubdrum::transient::simulate(&bare, black_box(&spin), 60.0, &o).expect("spin")));
}

criterion_group!(benches, bench);
criterion_main!(benches);

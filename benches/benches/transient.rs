//! Criterion benchmarks of time integration on the reference machine:
//! - the core fixed-step stepper's cost per step (Newmark and generalized-α, f64 and f32), during a
//!   ramp (ω changes every step, so the 6×6 effective matrix is refactored) and at constant speed
//!   (the factorization is reused);
//! - the reference run-up (0 → 1200 rpm in 20 s) with Dormand–Prince at rtol 1e-8 (≈ 4e-7
//!   relative error at the peak, see `benches/py_transient.py`);
//! - the exact constant-speed solution, 10 s at 1200 rpm, 12 801 output samples.
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tubdrum::core::profile::Profile;
use tubdrum::core::stepper::{Scheme, Stepper};
use tubdrum::core::Vec6;
use tubdrum::transient::{self, Method, Options};

const STEPS: usize = 1000;

fn stepper_bench<T: tubdrum::core::Real>(c: &mut Criterion, name: &str, model: &tubdrum::core::Machine<T>, profile: &Profile<T>, scheme: Scheme<T>) {
    let h: T = nalgebra::convert(1e-3);
    c.bench_function(&format!("transient/stepper_{name}_x{STEPS}"), |b| {
        b.iter(|| {
            let mut st = Stepper::new(model, profile, scheme, h).expect("stepper");
            let mut s = st.initial_state(T::zero(), Vec6::zeros(), Vec6::zeros()).expect("init");
            for _ in 0..STEPS {
                st.step(black_box(&mut s)).expect("step");
            }
            s
        })
    });
}

fn bench(c: &mut Criterion) {
    let m = tubdrum::Machine::reference().expect("reference machine");
    let w = tubdrum::rpm(1200.0);
    let ramp64 = Profile::<f64>::ramp(20.0, 0.0, w).expect("ramp");
    let const64 = Profile::<f64>::constant(w).expect("constant");
    let model32 = m.scenario.build_model::<f32>().expect("f32 model");
    let ramp32 = Profile::<f32>::ramp(20.0, 0.0, w).expect("ramp");
    stepper_bench(c, "newmark_f64_ramp", &m.model, &ramp64, Scheme::newmark_average());
    stepper_bench(c, "newmark_f64_constant", &m.model, &const64, Scheme::newmark_average());
    stepper_bench(c, "genalpha_f64_ramp", &m.model, &ramp64, Scheme::generalized_alpha(0.9).expect("scheme"));
    stepper_bench(c, "newmark_f32_ramp", &model32, &ramp32, Scheme::newmark_average());

    let run_up = transient::profile_from_scenario(&m).expect("profile");
    let t_eval: Vec<f64> = (0..=2000).map(|i| i as f64 * 0.01).collect();
    c.bench_function("transient/run_up_dopri5_rtol1e-8", |b| {
        let o = Options { t_eval: Some(t_eval.clone()), ..Options::default() };
        b.iter(|| transient::simulate(&m, black_box(&run_up), 20.0, &o).expect("run-up"))
    });
    c.bench_function("transient/exact_1200rpm_10s", |b| {
        let o = Options { method: Method::Exact, ..Options::default() };
        b.iter(|| transient::simulate(&m, black_box(&const64), 10.0, &o).expect("exact"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

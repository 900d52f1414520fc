//! Criterion benchmarks of the firmware path, f32 and f64 on the reference machine:
//! cost per demodulated sample, per unbalance estimate (16 measurements: 4 accelerometers × 2
//! speeds × 2 blocks), per safe-top-speed scan (400 speeds) and per twin step (constant speed:
//! the LU is reused; ramp: refactored every step).
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tubdrum_core::firmware::demod::{DemodConfig, Demodulator};
use tubdrum_core::firmware::estimate::{estimate_unbalance, EstimateConfig, Measurement};
use tubdrum_core::firmware::limit::{safe_top_speed, LimitSpec};
use tubdrum_core::firmware::reference::{reference_builder, reference_machine, DRUM_LENGTH, FRONT_EDGE_TOP, TOP_SPEED};
use tubdrum_core::firmware::twin::Twin;
use tubdrum_core::firmware::{Quantity, Sensor};
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::profile::SpeedState;
use tubdrum_core::stepper::Scheme;
use tubdrum_core::{Complex, Real, Vec6};

fn c<T: Real>(x: f64) -> T {
    nalgebra::convert(x)
}

fn measurements<T: Real>() -> Vec<Measurement<T>> {
    let truth = reference_machine::<T>(0.185, 0.05, 40.0).expect("machine");
    let sys = HarmonicSystem::new(&truth);
    let mut out = Vec::new();
    for rpm in [300.0, 400.0] {
        let w: T = c(rpm * std::f64::consts::PI / 30.0);
        let x = sys.response(w).expect("solve");
        for y in [0.175, -0.175] {
            for d in [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]] {
                let s = Sensor::new([c(0.0), c(y), c(0.30)], [c(d[0]), c(d[1]), c(d[2])], Quantity::Acceleration).expect("sensor");
                for _ in 0..2 {
                    out.push(Measurement { sensor: s, speed: w, amplitude: s.reading(w, &x), sigma: c(0.01) });
                }
            }
        }
    }
    out
}

fn bench_precision<T: Real>(cr: &mut Criterion, name: &str) {
    let model = reference_builder::<T>().expect("builder").build().expect("reference machine");
    let meas = measurements::<T>();
    let cfg = EstimateConfig::drum_ends(&model, c(DRUM_LENGTH));
    cr.bench_function(&format!("firmware/{name}/estimate_16_measurements"), |b| {
        b.iter(|| estimate_unbalance(black_box(&model), black_box(&meas), &cfg))
    });
    let est = estimate_unbalance(&model, &meas, &cfg).expect("estimate");
    let shape = est.forcing_shape(&model);
    let p = FRONT_EDGE_TOP;
    let spec = LimitSpec::new([c(p[0]), c(p[1]), c(p[2])], c(0.03), c(150.0), c(TOP_SPEED), c(40.0));
    cr.bench_function(&format!("firmware/{name}/safe_top_speed_400"), |b| {
        b.iter(|| safe_top_speed(black_box(&model), black_box(&shape), &spec))
    });
    let cfg = DemodConfig { revolutions: 4, harmonics: 1, sample_interval: c(1e-3) };
    cr.bench_function(&format!("firmware/{name}/demod_1000_samples"), |b| {
        b.iter(|| {
            let mut d = Demodulator::new(cfg).expect("demod");
            let mut th = T::zero();
            let mut out = None;
            for k in 0..1000 {
                th += c::<T>(0.05);
                if th > T::two_pi() {
                    th -= T::two_pi();
                }
                out = d.push(c::<T>((k % 7) as f64), th).ok().flatten().or(out);
            }
            out
        })
    });
    let m = reference_machine::<T>(0.185, 0.0, 0.0).expect("machine");
    let h: T = c(1e-3);
    for (label, accel) in [("twin_step_constant_speed", 0.0), ("twin_step_ramp", 6.28)] {
        cr.bench_function(&format!("firmware/{name}/{label}_x1000"), |b| {
            let mut twin = Twin::new(&m, &m.forcing_shape(), Scheme::newmark_average(), h).expect("twin");
            let w0: T = c(60.0);
            let a: T = c(accel);
            let sp = |t: T| SpeedState { theta: (w0 * t) % T::two_pi(), omega: w0 + a * t, omegadot: a };
            let mut s = twin.start(T::zero(), Vec6::zeros(), Vec6::zeros(), sp(T::zero())).expect("start");
            let mut t = T::zero();
            b.iter(|| {
                for _ in 0..1000 {
                    t += h;
                    if t > c(10.0) {
                        t = T::zero();
                    }
                    let _ = twin.step(&mut s, sp(t));
                }
                black_box(s.q[0])
            })
        });
    }
    let _ = Complex::<T>::new(T::zero(), T::zero());
}

fn bench(cr: &mut Criterion) {
    bench_precision::<f32>(cr, "f32");
    bench_precision::<f64>(cr, "f64");
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Criterion benchmarks of the steady-state unbalance response on the reference machine.
//!
//! - `harmonic/kernel_10k_speeds_1core`: the batched core kernel, 10 000 speeds, one thread
//!   (divide by 10 000 for ns per speed), compiled for the baseline target (SSE2, 4 lanes);
//! - `harmonic/kernel_10k_speeds_1core_best_simd`: the same through the host's runtime dispatch
//!   (AVX2 + FMA where present, 8 lanes), which every host call uses;
//! - `harmonic/pivoted_10k_speeds_1core`: the partially pivoted scalar solve, same speeds (the
//!   first version, for the ratio);
//! - `harmonic/unbalance_response_10k`: the host call (rayon across speed chunks);
//! - `harmonic/sweep_1000x1000_max`: 1000 variants (drum.center × spring rotation) × 1000 speeds,
//!   max-reduced at the front-edge probe, all threads. The 10⁵ × 10³ figure is measured by
//!   `benches/py_harmonic.py` (one run, too long for criterion's repetitions).
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tubdrum::sweep::{sweep, Output, SweepOptions, Variants};
use tubdrum_core::harmonic::{HarmonicSystem, SteadyStateKernel};
use tubdrum_core::{Complex, CVec6};

fn speeds(n: usize) -> Vec<f64> {
    let top = tubdrum::rpm(1200.0);
    (0..n).map(|i| top * (i as f64 + 1.0) / n as f64).collect()
}

fn bench(c: &mut Criterion) {
    let m = tubdrum::Machine::reference().expect("reference machine");
    let w = speeds(10_000);
    let kernel = SteadyStateKernel::new(&m.model);
    let mut out = vec![CVec6::from_element(Complex::new(0.0, 0.0)); w.len()];
    let mut g = c.benchmark_group("harmonic");
    g.sample_size(20);
    g.bench_function("kernel_10k_speeds_1core", |b| {
        b.iter(|| kernel.solve_into(black_box(&w), black_box(&mut out)))
    });
    struct Solve<'a>(&'a SteadyStateKernel<f64>, &'a [f64], &'a mut [CVec6<f64>]);
    impl tubdrum::harmonic::LanesOp for Solve<'_> {
        type Output = Result<(), tubdrum_core::ModelError>;
        fn run<const L: usize>(self) -> Self::Output {
            self.0.solve_into_lanes::<L>(self.1, self.2)
        }
    }
    g.bench_function("kernel_10k_speeds_1core_best_simd", |b| {
        b.iter(|| tubdrum::harmonic::with_best_simd(Solve(&kernel, black_box(&w), black_box(&mut out))))
    });
    let sys = HarmonicSystem::new(&m.model);
    g.bench_function("pivoted_10k_speeds_1core", |b| {
        b.iter(|| {
            for (o, &s) in out.iter_mut().zip(w.iter()) {
                if let Ok(x) = sys.response(black_box(s)) {
                    *o = x;
                }
            }
        })
    });
    g.bench_function("unbalance_response_10k", |b| {
        b.iter(|| tubdrum::harmonic::unbalance_response(black_box(&m), &w, None))
    });
    let yd: Vec<toml::Value> = (0..40).map(|i| toml::Value::Float(0.09 * i as f64 / 39.0)).collect();
    let rot: Vec<toml::Value> = (0..25).map(|i| toml::Value::Float(3.0 * i as f64 / 24.0)).collect();
    let paths = vec!["drum.center".to_string(), "spring[0].rotation_deg".to_string()];
    let grid = Variants::Grid(vec![yd, rot]);
    let w1k = speeds(1000);
    g.sample_size(10);
    g.bench_function("sweep_1000x1000_max", |b| {
        b.iter(|| sweep(&m, &paths, &grid, &w1k, &Output::Probe(0), &SweepOptions::default()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

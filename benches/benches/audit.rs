//! Criterion benchmarks of the design audit: the suspension geometry alone, the full audit
//! (geometry + seven corrected machines × 400 speeds), and one optimiser generation (a population
//! of 64 candidate layouts × 200 speeds, rebuilt from the scenario and solved in parallel).
//! Per-candidate cost = population time / 64; compare with the single-machine `metrics` bench.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::Vector3;
use tubdrum::audit;

fn bench(c: &mut Criterion) {
    let m = tubdrum::Machine::reference().expect("reference machine");
    let probe = [Vector3::new(0.0, 0.175, 0.30)];
    let top = tubdrum::rpm(1200.0);
    let grid = |n: usize| (1..=n).map(|k| top * k as f64 / n as f64).collect::<Vec<f64>>();
    let s400 = grid(400);
    let s200 = grid(200);
    c.bench_function("audit/geometry", |b| b.iter(|| audit::geometry(&m, 1e-6)));
    c.bench_function("audit/full_400_speeds", |b| b.iter(|| audit::audit_with_metrics(&m, &probe, &s400, 1e-6, true)));
    let sys = tubdrum_core::harmonic::HarmonicSystem::new(&m.model);
    c.bench_function("audit/metrics_one_machine_200_speeds", |b| b.iter(|| audit::metrics(&sys, &probe, &s200, true)));
    let paths = vec!["spring[0].attach[2]".to_string(), "spring[1].attach[2]".to_string(), "damper[*].angle_deg".to_string()];
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let pop: Vec<Vec<f64>> = (0..64).map(|_| vec![0.15 + 0.1 * rnd(), 0.15 + 0.1 * rnd(), 55.0 + 30.0 * rnd()]).collect();
    let mut g = c.benchmark_group("audit/population");
    g.bench_with_input(BenchmarkId::new("candidates_x_200_speeds", 64), &pop, |b, pop| {
        b.iter(|| audit::evaluate_layouts(&m, &paths, pop, &probe, &s200, &audit::LayoutOptions { refine_peaks: true, ..Default::default() }))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

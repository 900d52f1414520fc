//! Criterion benchmarks of the modal analysis on the reference machine:
//! - the core's no-heap 12×12 eigenvalues, one speed: after (`eigen12`: Hessenberg + Francis
//!   double-shift QR, no Q, `QuadraticPencil::eigenvalues`) and before (nalgebra `Schur::try_new`,
//!   `QuadraticPencil::eigenvalues_schur`), plus nalgebra's `complex_eigenvalues` (no Q);
//! - the host's modes at one speed: fixed-capacity `mode_array` (the Campbell path), `modes` with
//!   each solver (Schur + null vectors, faer eigendecomposition);
//! - the Campbell diagram over 1000 speeds (tracking and critical speeds included); run with
//!   `RAYON_NUM_THREADS=1` for the single-thread figure;
//! - the Campbell path's 1000 eigen-solves alone: continued (`mode_arrays`) against the cold QR.
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tubdrum::modal::{campbell, CampbellOptions, ModalSystem, Solver};
use tubdrum_core::modal::QuadraticPencil;

fn bench(c: &mut Criterion) {
    let m = tubdrum::Machine::reference().expect("reference machine");
    let pencil = QuadraticPencil::of_machine(&m.model).expect("pencil");
    let sys = ModalSystem::new(&m).expect("modal system");
    let w = tubdrum::rpm(800.0);
    c.bench_function("modal/core_eigenvalues_eigen12_12x12", |b| b.iter(|| pencil.eigenvalues(black_box(w))));
    c.bench_function("modal/core_eigenvalues_nalgebra_schur_12x12", |b| {
        b.iter(|| pencil.eigenvalues_schur(black_box(w)))
    });
    c.bench_function("modal/core_eigenvalues_nalgebra_no_q_12x12", |b| {
        b.iter(|| pencil.state_matrix(black_box(w)).complex_eigenvalues())
    });
    c.bench_function("modal/mode_array", |b| b.iter(|| sys.mode_array(black_box(w))));
    c.bench_function("modal/modes_schur", |b| b.iter(|| sys.modes(black_box(w), Solver::Schur)));
    c.bench_function("modal/modes_faer", |b| b.iter(|| sys.modes(black_box(w), Solver::Faer)));
    let speeds: Vec<f64> = (0..1000).map(|i| tubdrum::rpm(1200.0) * i as f64 / 999.0).collect();
    // The Campbell path's eigen-solves alone: continued (chunks of WARM_CHUNK, Newton on the 6×6
    // pencil, all threads) against the cold QR at every speed (one thread).
    c.bench_function("modal/mode_arrays_1000_continued", |b| b.iter(|| sys.mode_arrays(black_box(&speeds))));
    c.bench_function("modal/mode_array_1000_cold", |b| {
        b.iter(|| speeds.iter().map(|w| sys.mode_array(black_box(*w)).map(|a| a.n_modes)).collect::<Vec<_>>())
    });
    let mut g = c.benchmark_group("modal/campbell_1000");
    g.sample_size(20);
    for (name, solver) in [("schur", Solver::Schur), ("faer", Solver::Faer)] {
        let opts = CampbellOptions { harmonics: vec![1.0], solver, ..Default::default() };
        g.bench_function(name, |b| b.iter(|| campbell(&m, black_box(&speeds), &opts)));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

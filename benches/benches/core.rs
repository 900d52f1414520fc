//! Criterion benchmarks of the core: assembly and the undamped eigen-solve on the reference machine.
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let m = tubdrum::Machine::reference().expect("reference machine");
    let model = m.model;
    c.bench_function("core/assemble_M_A_D", |b| {
        b.iter(|| {
            let mm = black_box(&model);
            (mm.mass_matrix(), mm.stiffness_matrix(), mm.damping_matrix())
        })
    });
    c.bench_function("core/undamped_modes", |b| {
        let (ms, a) = (model.mass_matrix(), model.stiffness_matrix());
        b.iter(|| tubdrum_core::modal::undamped_modes(black_box(&ms), black_box(&a)))
    });
    c.bench_function("core/scenario_parse_reference", |b| {
        b.iter(|| tubdrum::Machine::from_toml_str(black_box(tubdrum::REFERENCE_TOML)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

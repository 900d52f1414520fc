//! Criterion benchmarks: transient (placeholder until the analysis lands).
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let m = tubdrum::Machine::reference().expect("reference machine");
    c.bench_function("transient/placeholder_matrices", |b| b.iter(|| m.matrices(10.0, 0.0)));
}

criterion_group!(benches, bench);
criterion_main!(benches);

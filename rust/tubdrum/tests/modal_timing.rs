//! Not a benchmark (criterion: `benches/benches/modal.rs`): best-of-batches timings of the modal
//! pipeline's parts, printed with `cargo test --release -p tubdrum --test modal_timing -- --nocapture --ignored`.
use std::time::Instant;
use tubdrum::modal::{CampbellOptions, ModalSystem, Solver};

fn best<F: FnMut() -> f64>(batches: usize, mut f: F) -> f64 {
    let mut b = f64::INFINITY;
    let mut acc = 0.0;
    for _ in 0..batches {
        let t = Instant::now();
        acc += f();
        b = b.min(t.elapsed().as_secs_f64());
    }
    std::hint::black_box(acc);
    b
}

#[test]
#[ignore]
fn timing_breakdown() {
    let m = tubdrum::Machine::reference().expect("reference");
    let sys = ModalSystem::new(&m).expect("system");
    let speeds: Vec<f64> = (0..1000).map(|i| tubdrum::rpm(1200.0) * i as f64 / 999.0).collect();
    let n = speeds.len() as f64;
    let t_eig = best(20, || speeds.iter().map(|w| sys.pencil.eigenvalues(*w).expect("eig")[0].re).sum());
    let t_schur = best(20, || speeds.iter().map(|w| sys.pencil.eigenvalues_schur(*w).expect("eig")[0].re).sum());
    let t_modes = best(20, || speeds.iter().map(|w| sys.modes(*w, Solver::Schur).expect("modes").modes[0].eigenvalue.re).sum());
    let opts = CampbellOptions::default();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    let t_cb1 = pool.install(|| best(10, || sys.campbell(&speeds, &opts).expect("cb").speeds[0]));
    let t_cb = best(10, || sys.campbell(&speeds, &opts).expect("cb").speeds[0]);
    println!(
        "per speed: eigenvalues {:.2} µs (nalgebra Schur {:.2}), modes {:.2} µs; campbell 1000: {:.2} ms (1 thread), {:.2} ms (all)",
        t_eig / n * 1e6,
        t_schur / n * 1e6,
        t_modes / n * 1e6,
        t_cb1 * 1e3,
        t_cb * 1e3
    );
}


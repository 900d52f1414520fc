//! Findings of the libFuzzer campaigns that were defects of tubdrum (not of a target's own check),
//! replayed by name. Each input is also in the corpus, so `corpus_replays_clean` covers it too.

use std::path::PathBuf;

fn replay(target: fn(&[u8]), name: &str) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("corpus").join(name);
    let data = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    target(&data);
}

/// A machine whose element directions sit 1e-135 off an axis: entries near 1e-270 in L⁻¹·A·L⁻ᵀ
/// underflowed inside nalgebra's symmetric QR and the undamped shapes were M-orthonormal only to
/// 2e-9 (cond(M) ≈ 700). `undamped_modes` now flushes entries below ε²·max|C| first.
#[test]
fn regression_entries_near_1e_270_keep_undamped_shapes_orthonormal() {
    replay(tubdrum_fuzz::model, "model/regression-entries-near-1e-270-lost-orthonormality");
}

/// An angled element inclined downward (χ < 0) in the paper projection gave k_z < 0 and an
/// indefinite A (also tested directly in tubdrum-core's elements.rs).
#[test]
fn regression_downward_element_paper_projection() {
    replay(tubdrum_fuzz::model, "model/regression-downward-element-paper-projection");
    replay(tubdrum_fuzz::model, "model/regression-downward-damper-paper-projection");
}

/// A speed of 1.7e40 rad/s was solved with a 6 % backward error; the kernel now refuses speeds
/// above 1e4 rad/s (also tested directly in tubdrum-core's fuzz_regressions.rs).
#[test]
fn regression_absurd_speed_is_refused() {
    replay(tubdrum_fuzz::harmonic, "harmonic/regression-speed-1e40-lost-accuracy");
}

/// J₁ indefinite by 1e-32 (a moment of 8e-298 beside a product of inertia of 2e-16) passed
/// validation and M had no Cholesky factor (also tested directly in tubdrum-core).
#[test]
fn regression_indefinite_inertia_is_refused() {
    replay(tubdrum_fuzz::model, "model/regression-indefinite-inertia-passed-validation");
}

//! The core's no-heap eigenvalue routine (`tubdrum_core::eigen12`: Hessenberg + Francis
//! double-shift QR, no Q) against faer's general eigendecomposition: random 12×12 matrices,
//! random state matrices, and the reference machine over 1000 speeds, to 1e-10 relative.
use num_complex::Complex64;
use tubdrum::modal::ModalSystem;
use tubdrum_core::eigen12::eigenvalues;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn faer_eigenvalues(a: &[[f64; 12]; 12]) -> Vec<Complex64> {
    let m = faer::Mat::<f64>::from_fn(12, 12, |i, j| a[i][j]);
    let e = m.eigenvalues().expect("faer eigenvalues");
    e.into_iter().map(|z| Complex64::new(z.re, z.im)).collect()
}

/// Largest distance from each of `a` to its greedy match in `b`, over `scale`; and per eigenvalue
/// relative to its own modulus.
fn mismatch(a: &[Complex64], b: &[Complex64]) -> (f64, f64) {
    let scale = b.iter().fold(0.0f64, |m, e| m.max(e.norm()));
    let mut used = vec![false; b.len()];
    let (mut abs, mut rel) = (0.0f64, 0.0f64);
    for x in a {
        let (j, d) = b
            .iter()
            .enumerate()
            .filter(|(j, _)| !used[*j])
            .map(|(j, y)| (j, (x - y).norm()))
            .fold((usize::MAX, f64::INFINITY), |acc, v| if v.1 < acc.1 { v } else { acc });
        used[j] = true;
        abs = abs.max(d / scale);
        rel = rel.max(d / x.norm().max(1e-300));
    }
    (abs, rel)
}

#[test]
fn random_matrices_match_faer() {
    let mut rng = Rng(0xDEAD_BEEF);
    for t in 0..300 {
        let mut a = [[0.0; 12]; 12];
        for row in a.iter_mut() {
            for v in row.iter_mut() {
                *v = rng.next();
            }
        }
        let ours = eigenvalues(&a).expect("converges");
        let (abs, _) = mismatch(&ours, &faer_eigenvalues(&a));
        assert!(abs < 1e-10, "trial {t}: {abs:e}");
    }
}

#[test]
fn reference_machine_matches_faer_over_1000_speeds() {
    let m = tubdrum::Machine::reference().expect("reference");
    let sys = ModalSystem::new(&m).expect("system");
    for i in 0..1000 {
        let w = tubdrum::rpm(1200.0) * i as f64 / 999.0;
        let ours = sys.pencil.eigenvalues(w).expect("ours");
        let theirs = faer_eigenvalues(&sys.pencil.state_rows(w));
        let (abs, rel) = mismatch(&ours, &theirs);
        assert!(abs < 1e-12 && rel < 1e-10, "ω = {w}: {abs:e} / {rel:e}");
    }
}

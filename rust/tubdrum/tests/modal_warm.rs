//! The Campbell diagram's continued eigen-solves (`ModalSystem::mode_arrays`: fixed chunks, the
//! first speed of each by the 12×12 QR, the others by Newton steps on the 6×6 pencil from
//! extrapolated eigenvalues) against the cold path (`ModalSystem::mode_array` at every speed):
//! the reference machine over 1000 speeds, random machines, the isotropic rotor whose branches
//! cross, grids that straddle a crossing ever more closely, and heavily damped machines whose
//! pairs coalesce on the real axis. Eigenvalues agree to 1e-12 relative, shapes to MAC 1 − 1e-10,
//! the classification (oscillatory, real, zero) exactly; results are independent of the
//! thread count; bad guesses are refused rather than accepted.
use num_complex::Complex64;
use tubdrum::modal::{ModalSystem, ModeArray, WARM_CHUNK};
use tubdrum::core::Mat6;
use tubdrum::Machine;

const ROTOR: &str = r#"
name = "isotropic rotor"
[tub]
mass = 40.0
inertia = [1.8, 2.4, 1.8]
[drum]
mass = 10.0
inertia = { transverse = 0.2, polar = 0.8 }
[[spring]]
attach = [0.0, 0.3, 0.0]
components = [27777.777777777777, 79942.5, 27777.777777777777]
[[spring]]
attach = [0.0, -0.3, 0.0]
components = [27777.777777777777, 79942.5, 27777.777777777777]
[[spring]]
attach = [0.3, 0.0, 0.0]
components = [0.0, 0.0, 114345.0]
[[spring]]
attach = [-0.3, 0.0, 0.0]
components = [0.0, 0.0, 114345.0]
"#;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn spd(&mut self, diag: f64) -> Mat6<f64> {
        let b = Mat6::from_fn(|_, _| self.next());
        b * b.transpose() + Mat6::identity() * diag
    }
}

/// Random M (SPD), D (PSD, scaled by `damping`), G(1) = J_p·(E₅₃ − E₃₅), A (SPD).
fn random_system(rng: &mut Rng, damping: f64) -> ModalSystem {
    let m = rng.spd(1.0) * 10.0;
    let a = rng.spd(0.5) * 1e4;
    let d = rng.spd(0.0) * damping;
    let mut g = Mat6::zeros();
    let jp = 0.5 + rng.next().abs();
    g[(4, 2)] = jp;
    g[(2, 4)] = -jp;
    // a second, random skew part so that every coordinate is gyroscopically coupled
    let s = Mat6::from_fn(|_, _| rng.next()) * 0.3;
    let g = g + (s - s.transpose());
    ModalSystem::from_matrices(&m, &d, &g, &a).expect("system")
}

/// Largest relative eigenvalue difference, largest 1 − MAC of the shapes, largest energy
/// difference between the continued and the cold modes over a grid, and the number of speeds
/// whose modes are not bit-identical to the cold ones (continued, not solved by the QR); the
/// classification must match.
fn compare(sys: &ModalSystem, speeds: &[f64]) -> (f64, f64, f64, usize) {
    let warm = sys.mode_arrays(speeds).expect("warm");
    assert_eq!(warm.len(), speeds.len());
    let (mut el, mut em, mut ee, mut continued) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for (s, &w) in speeds.iter().enumerate() {
        let cold = sys.mode_array(w).expect("cold");
        let hot: &ModeArray = &warm[s];
        continued += usize::from(format!("{hot:?}") != format!("{cold:?}"));
        assert_eq!(hot.speed, w);
        assert_eq!(
            (hot.n_modes, hot.n_real, hot.zero_eigenvalues),
            (cold.n_modes, cold.n_real, cold.zero_eigenvalues),
            "ω = {w}"
        );
        for (a, b) in hot.real_eigenvalues[..hot.n_real].iter().zip(&cold.real_eigenvalues[..cold.n_real]) {
            assert_eq!(a, b, "ω = {w}: real eigenvalues come from the same QR");
        }
        for (a, b) in hot.modes().iter().zip(cold.modes()) {
            el = el.max((a.eigenvalue - b.eigenvalue).norm() / b.eigenvalue.norm());
            em = em.max(1.0 - tubdrum::modal::mac(&a.shape, &b.shape, &sys.mass));
            for (x, y) in a.energy.iter().zip(b.energy.iter()) {
                ee = ee.max((x - y).abs());
            }
        }
    }
    (el, em, ee, continued)
}

fn check(sys: &ModalSystem, speeds: &[f64], what: &str) -> usize {
    let (el, em, ee, continued) = compare(sys, speeds);
    println!("{what}: {continued}/{} continued; eigenvalues {el:e}, 1 − MAC {em:e}, energy {ee:e}", speeds.len());
    assert!(el <= 1e-12 && em <= 1e-10 && ee <= 1e-10, "{what}: eigenvalues {el:e}, 1 − MAC {em:e}, energy {ee:e}");
    continued
}

#[test]
fn reference_machine_1000_speeds_agree_with_cold_qr() {
    let m = Machine::reference().expect("reference");
    let sys = ModalSystem::new(&m).expect("system");
    let speeds: Vec<f64> = (0..1000).map(|i| tubdrum::rpm(1200.0) * i as f64 / 999.0).collect();
    let continued = check(&sys, &speeds, "reference, 1000 speeds");
    // all but the chunks' first speeds are continued (none falls back to the QR)
    assert!(continued + 1000usize.div_ceil(WARM_CHUNK) >= 995, "{continued}");
    // coarse and uneven grids too (poorer guesses: more Newton steps or the QR)
    let coarse: Vec<f64> = (0..40).map(|i| tubdrum::rpm(1200.0) * (i as f64 / 39.0).powi(2)).collect();
    check(&sys, &coarse, "reference, uneven coarse grid");
}

#[test]
fn random_machines_agree_with_cold_qr() {
    let mut rng = Rng(0x5EED_1234_ABCD);
    for t in 0..40 {
        // light to heavy damping: from nearly undamped to overdamped pairs
        let damping = [0.0, 1.0, 30.0, 300.0][t % 4] * rng.next().abs();
        let sys = random_system(&mut rng, damping);
        let top = 20.0 + 400.0 * rng.next().abs();
        let n = 50 + (t * 37) % 300;
        let speeds: Vec<f64> = (0..n).map(|i| top * i as f64 / (n - 1) as f64).collect();
        check(&sys, &speeds, &format!("random machine {t} (damping {damping:.3})"));
    }
}

#[test]
fn coalescing_pairs_agree_with_cold_qr() {
    // Damping swept up to and past critical at fixed speed is a speed grid in disguise: instead,
    // grids on machines whose damping puts some pair just either side of the real axis.
    let mut rng = Rng(0xC0A1_E5CE);
    let mut saw_real = false;
    for t in 0..30 {
        let damping = 100.0 + 400.0 * rng.next().abs();
        let sys = random_system(&mut rng, damping);
        let speeds: Vec<f64> = (0..400).map(|i| 300.0 * i as f64 / 399.0).collect();
        let warm = sys.mode_arrays(&speeds).expect("warm");
        saw_real |= warm.iter().any(|a| a.n_real > 0);
        check(&sys, &speeds, &format!("heavily damped machine {t}"));
    }
    assert!(saw_real, "no overdamped pair in the sample: the test does not test coalescence");
}

#[test]
fn crossing_branches_agree_with_cold_qr() {
    let m: Machine = Machine::from_toml_str(ROTOR).expect("rotor");
    let sys = ModalSystem::new(&m).expect("system");
    let speeds: Vec<f64> = (1..=600).map(|i| i as f64 * 0.7).collect();
    check(&sys, &speeds, "rotor, 600 speeds");
    // Grids straddling one exact crossing ever more closely: the backward tilt whirl
    // ω_b = (−J_p·Ω + √(J_p²·Ω² + 4·J_t·k_t))/(2·J_t) (J_t = 2, J_p = 0.8, k_t = 5000) meets the
    // x translation √(2·k_A/m) (decoupled: a double, non-defective eigenvalue). Inside the
    // separation margin the QR takes over; just outside it the continued shapes must still agree.
    let (jt, jp, kt) = (2.0f64, 0.8f64, 5000.0f64);
    let backward = |w: f64| (-jp * w + (jp * jp * w * w + 4.0 * jt * kt).sqrt()) / (2.0 * jt);
    let fx = (2.0f64 * 27777.777777777777 / 50.0).sqrt();
    let (mut lo, mut hi) = (1.0f64, 400.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if backward(mid) > fx {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let at = 0.5 * (lo + hi);
    let cold = sys.mode_array(at).expect("cold");
    let lam = cold.modes().iter().map(|m| m.eigenvalue).collect::<Vec<_>>();
    let gap = (1..lam.len()).map(|i| (lam[i] - lam[i - 1]).norm() / lam[i].norm()).fold(f64::INFINITY, f64::min);
    assert!(gap < 1e-9, "ω = {at} is a crossing: closest pair {gap:e}");
    let mut total = 0;
    for k in 0..10 {
        let half = 10.0 * 0.25f64.powi(k);
        let grid: Vec<f64> = (0..3 * WARM_CHUNK).map(|i| at - half + 2.0 * half * i as f64 / (3 * WARM_CHUNK - 1) as f64).collect();
        total += check(&sys, &grid, &format!("rotor across the crossing at {at}, width {:e}", 2.0 * half));
    }
    let mut grid: Vec<f64> = (0..WARM_CHUNK).map(|i| at - 1e-3 * (WARM_CHUNK - i) as f64).collect();
    grid.push(at);
    grid.extend((1..WARM_CHUNK).map(|i| at + 1e-3 * i as f64));
    total += check(&sys, &grid, "rotor with a grid point on the crossing");
    assert!(total > 0, "the continuation was never used near the crossing");
}

#[test]
fn independent_of_thread_count_and_bad_guesses_refused() {
    let m = Machine::reference().expect("reference");
    let sys = ModalSystem::new(&m).expect("system");
    let speeds: Vec<f64> = (0..500).map(|i| tubdrum::rpm(1200.0) * i as f64 / 499.0).collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        pool.install(|| sys.mode_arrays(&speeds).expect("warm"))
    };
    // Debug text: bit-exact for the numbers (shortest round trip), and NaN (unused slots) == NaN.
    let one = format!("{:?}", run(1));
    for threads in [2, 3, 7] {
        assert!(one == format!("{:?}", run(threads)), "{threads} threads differ from 1");
    }
    // The cold eigenvalues as guesses are accepted and give the same modes.
    let w = tubdrum::rpm(800.0);
    let cold = sys.mode_array(w).expect("cold");
    let guess: [Complex64; 6] = core::array::from_fn(|i| cold.modes[i].eigenvalue);
    let (hot, _) = sys.mode_array_warm(w, &guess).expect("accepted");
    for (a, b) in hot.modes().iter().zip(cold.modes()) {
        assert!((a.eigenvalue - b.eigenvalue).norm() <= 1e-13 * b.eigenvalue.norm());
    }
    // Guesses that all lead to one eigenvalue are refused (the other five would be missed).
    let same = [guess[2]; 6];
    assert!(sys.mode_array_warm(w, &same).is_none());
    // So are guesses converging to the conjugates (Im λ < 0) or not at all.
    let conj: [Complex64; 6] = core::array::from_fn(|i| guess[i].conj());
    assert!(sys.mode_array_warm(w, &conj).is_none());
    let nan = [Complex64::new(f64::NAN, 0.0); 6];
    assert!(sys.mode_array_warm(w, &nan).is_none());
}

//! The hand-written Hessenberg + Francis double-shift QR eigenvalue routine (`eigen12`) against
//! nalgebra's Schur form and closed forms: random matrices, the reference machine's state
//! matrix over a speed range, defective and repeated eigenvalues, zero and non-finite input.
use nalgebra::SMatrix;
use tubdrum_core::eigen12::{eigenvalues, eigenvalues_of, hessenberg, hessenberg_eigenvalues, hessenberg_eigenvalues_counted};
use tubdrum_core::modal::{quadratic_eigenvalues, QuadraticPencil, NSTATE};
use tubdrum_core::element::ElementSpec;
use tubdrum_core::model::{DrumSpec, TubSpec};
use tubdrum_core::{Complex, ErrorKind, Mat6, MachineBuilder};

type C64 = Complex<f64>;

/// xorshift64*: deterministic uniform numbers in [−1, 1).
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

/// Greedy matching of two eigenvalue sets; returns the largest |a − b| / scale.
fn max_mismatch(a: &[C64], b: &[C64], scale: f64) -> f64 {
    assert_eq!(a.len(), b.len());
    let mut used = vec![false; b.len()];
    let mut worst = 0.0f64;
    for x in a {
        let mut best = (usize::MAX, f64::INFINITY);
        for (j, y) in b.iter().enumerate() {
            if !used[j] && (x - y).norm() < best.1 {
                best = (j, (x - y).norm());
            }
        }
        used[best.0] = true;
        worst = worst.max(best.1 / scale);
    }
    worst
}

fn schur_eigenvalues<const N: usize>(a: &SMatrix<f64, N, N>) -> Vec<C64> {
    let d = nalgebra::DMatrix::<f64>::from_fn(N, N, |i, j| a[(i, j)]);
    let s = nalgebra::Schur::try_new(d, f64::EPSILON, 100_000).expect("nalgebra Schur converges");
    s.complex_eigenvalues().iter().copied().collect()
}

fn to_rows<const N: usize>(a: &SMatrix<f64, N, N>) -> [[f64; N]; N] {
    let mut r = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            r[i][j] = a[(i, j)];
        }
    }
    r
}

fn check_conjugate_pairs(ev: &[C64]) {
    for e in ev.iter().filter(|e| e.im != 0.0) {
        assert!(ev.iter().any(|f| f.re == e.re && f.im == -e.im), "{e} has no exact conjugate in {ev:?}");
    }
}

fn random_case<const N: usize>(rng: &mut Rng, trials: usize) {
    for t in 0..trials {
        let a = SMatrix::<f64, N, N>::from_fn(|_, _| rng.next());
        let ours = eigenvalues_of(&a).expect("converges");
        let theirs = schur_eigenvalues(&a);
        let err = max_mismatch(&ours, &theirs, a.norm());
        // Random matrices have well-conditioned eigenvalues; two backward-stable methods agree.
        assert!(err < 1e-10, "N = {N}, trial {t}: mismatch {err:e}\n{ours:?}\n{theirs:?}");
        check_conjugate_pairs(&ours);
        // Sum of eigenvalues = trace, exactly up to rounding.
        let tr: C64 = ours.iter().sum();
        assert!((tr.re - a.trace()).abs() < 1e-12 * N as f64 * a.norm(), "trace");
        assert!(tr.im.abs() < 1e-12 * a.norm());
    }
}

#[test]
fn random_matrices_match_nalgebra_schur() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    random_case::<1>(&mut rng, 5);
    random_case::<2>(&mut rng, 50);
    random_case::<3>(&mut rng, 50);
    random_case::<5>(&mut rng, 50);
    random_case::<8>(&mut rng, 50);
    random_case::<12>(&mut rng, 500);
    random_case::<20>(&mut rng, 50);
}

#[test]
fn random_graded_state_matrices_match_nalgebra_schur() {
    // State matrices [[0, s·I], [−K/s, −C]] of random SPD K and random (nonsymmetric) C.
    let mut rng = Rng(7);
    for t in 0..300 {
        let b = Mat6::<f64>::from_fn(|_, _| rng.next());
        let k = b * b.transpose() + Mat6::identity() * 0.01 * (t % 7) as f64;
        let cc = Mat6::<f64>::from_fn(|_, _| 0.3 * rng.next());
        let mass = Mat6::<f64>::identity();
        let ours = quadratic_eigenvalues(&mass, &cc, &k).expect("converges");
        let mut s = SMatrix::<f64, 12, 12>::zeros();
        for i in 0..6 {
            s[(i, 6 + i)] = 1.0;
            for j in 0..6 {
                s[(6 + i, j)] = -k[(i, j)];
                s[(6 + i, 6 + j)] = -cc[(i, j)];
            }
        }
        let theirs = schur_eigenvalues(&s);
        let scale = theirs.iter().fold(0.0f64, |a, e| a.max(e.norm()));
        let err = max_mismatch(&ours, &theirs, scale);
        assert!(err < 1e-10, "trial {t}: {err:e}");
    }
}

fn reference_pencil() -> QuadraticPencil<f64> {
    let m = reference_machine();
    QuadraticPencil::of_machine(&m).expect("pencil")
}

fn reference_machine() -> tubdrum_core::Machine<f64> {
    // python/tubdrum/machines/reference.toml, entry by entry.
    let tub = TubSpec { mass: 48.2, inertia: [[1.58, 0.0, 0.0], [0.0, 2.17, 0.0], [0.0, 0.0, 1.58]] };
    let drum = DrumSpec { mass: 12.5, transverse_inertia: 0.25, polar_inertia: 0.40, axis: [0.0, 0.0], center: 0.0, radius: Some(0.185) };
    let mut b = MachineBuilder::<f64>::new(&tub, &drum).expect("tub and drum");
    let inclined = |attach: [f64; 3], k: f64, lateral: Option<f64>, angle: f64, splay: f64| ElementSpec {
        attach,
        axial: Some(k),
        lateral,
        angle_deg: Some(angle),
        splay: Some(splay),
        rotation_deg: Some(0.0),
        ..Default::default()
    };
    b.add_spring(&inclined([-0.20, -0.025882, 0.22], 6000.0, Some(1200.0), 75.0, -1.0)).expect("spring");
    b.add_spring(&inclined([0.20, -0.025882, 0.22], 6000.0, Some(1200.0), 75.0, 1.0)).expect("spring");
    b.add_spring(&ElementSpec { attach: [0.0, 0.20, 0.05], components: Some([401.924, 3000.0, 1500.0]), ..Default::default() })
        .expect("bellows");
    b.add_damper(&inclined([-0.15, -0.060810, -0.25], 175.0, None, 70.0, 1.0)).expect("damper");
    b.add_damper(&inclined([0.15, -0.060810, -0.25], 175.0, None, 70.0, -1.0)).expect("damper");
    b.add_damper(&ElementSpec { attach: [0.0, 0.20, 0.05], components: Some([36.397, 150.0, 100.0]), ..Default::default() })
        .expect("bellows damper");
    b.build().unwrap()
}

#[test]
fn pencil_eigenvalues_match_nalgebra_schur_over_speeds() {
    let p = reference_pencil();
    for i in 0..=200 {
        let w = 130.0 * i as f64 / 200.0;
        let ours = p.eigenvalues(w).expect("ours");
        let theirs = schur_eigenvalues(&p.state_matrix(w));
        let old = p.eigenvalues_schur(w).expect("nalgebra path");
        assert!(max_mismatch(&ours, &old, 1.0) < 1e-10 * theirs.iter().fold(0.0f64, |a, e| a.max(e.norm())));
        let scale = theirs.iter().fold(0.0f64, |a, e| a.max(e.norm()));
        let err = max_mismatch(&ours, &theirs, scale);
        assert!(err < 1e-12, "ω = {w}: {err:e}");
        // Relative to each eigenvalue (the machine has no near-zero ones): 1e-10.
        for e in &ours {
            let near = theirs.iter().map(|f| (e - f).norm()).fold(f64::INFINITY, f64::min);
            assert!(near <= 1e-10 * e.norm(), "ω = {w}: {e} off by {near:e}");
        }
        check_conjugate_pairs(&ours);
    }
}

#[test]
fn repeated_and_defective_eigenvalues() {
    // Identity: one eigenvalue of multiplicity 12 (already triangular).
    let mut a = [[0.0; 12]; 12];
    for (i, row) in a.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for e in eigenvalues(&a).expect("identity") {
        assert!((e - C64::new(1.0, 0.0)).norm() < 1e-14);
    }
    // A 12×12 Jordan block J₁₂(2): defective, the computed eigenvalues scatter on a circle of
    // radius ~ε^(1/12) but their mean (the trace) is exact and none is far.
    let mut j = [[0.0; 12]; 12];
    for i in 0..12 {
        j[i][i] = 2.0;
        if i + 1 < 12 {
            j[i][i + 1] = 1.0;
        }
    }
    let ev = eigenvalues(&j).expect("jordan");
    for e in ev {
        assert!((e - C64::new(2.0, 0.0)).norm() < 1e-12, "{e}"); // upper triangular: exact
    }
    // The same block under an orthogonal similarity (no longer triangular).
    let mut rng = Rng(11);
    let q = nalgebra::SMatrix::<f64, 12, 12>::from_fn(|_, _| rng.next()).qr().q();
    let jm = SMatrix::<f64, 12, 12>::from_fn(|r, c| j[r][c]);
    let a = q * jm * q.transpose();
    let ev = eigenvalues_of(&a).expect("rotated jordan");
    let mean: C64 = ev.iter().sum::<C64>() / 12.0;
    assert!((mean - C64::new(2.0, 0.0)).norm() < 1e-13);
    for e in &ev {
        assert!((e - C64::new(2.0, 0.0)).norm() < 0.1, "{e}");
    }
    check_conjugate_pairs(&ev);
    // Repeated complex pairs: blkdiag of six copies of the rotation [[0, 1], [−1, 0]], rotated.
    let mut r6 = SMatrix::<f64, 12, 12>::zeros();
    for k in 0..6 {
        r6[(2 * k, 2 * k + 1)] = 3.0;
        r6[(2 * k + 1, 2 * k)] = -3.0;
    }
    let ev = eigenvalues_of(&(q * r6 * q.transpose())).expect("repeated pairs");
    for e in &ev {
        assert!((e.re).abs() < 1e-12 && (e.im.abs() - 3.0).abs() < 1e-12, "{e}");
    }
    assert_eq!(ev.iter().filter(|e| e.im > 0.0).count(), 6);
    // An undamped isotropic gyroscopic pencil has double eigenvalues at ω = 0.
    let k = Mat6::<f64>::identity() * 100.0;
    let z = Mat6::<f64>::zeros();
    let ev = quadratic_eigenvalues(&Mat6::identity(), &z, &k).expect("double");
    for e in ev {
        assert!(e.re.abs() < 1e-12 && (e.im.abs() - 10.0).abs() < 1e-12, "{e}");
    }
}

#[test]
fn zero_and_nilpotent_matrices() {
    let z = [[0.0f64; 12]; 12];
    for e in eigenvalues(&z).expect("zero") {
        assert_eq!(e, C64::new(0.0, 0.0));
    }
    // A free body: the quadratic problem with A = 0 and C = 0 has twelve zero eigenvalues.
    let zero = Mat6::<f64>::zeros();
    for e in quadratic_eigenvalues(&Mat6::identity(), &zero, &zero).expect("free") {
        assert!(e.norm() < 1e-12);
    }
    // Strictly upper triangular (nilpotent).
    let mut n = [[0.0f64; 12]; 12];
    for i in 0..12 {
        for j in (i + 1)..12 {
            n[i][j] = 1.0 + (i * j) as f64;
        }
    }
    for e in eigenvalues(&n).expect("nilpotent") {
        assert_eq!(e, C64::new(0.0, 0.0));
    }
    // Hessenberg with zero subdiagonal entries: splits immediately.
    let mut h = [[1.0f64; 12]; 12];
    hessenberg(&mut h);
    let ev = hessenberg_eigenvalues(&mut h).expect("rank one");
    assert_eq!(ev.iter().filter(|e| e.norm() > 1e-12).count(), 1);
    assert!(ev.iter().any(|e| (e.re - 12.0).abs() < 1e-12));
}

#[test]
fn non_finite_input_is_an_error_not_a_panic() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut a = [[0.5f64; 12]; 12];
        a[3][7] = bad;
        let e = eigenvalues(&a).expect_err("non-finite");
        assert_eq!(e.kind, ErrorKind::NonFinite);
        // Straight into the QR iteration (bypassing the input check): still an error, bounded.
        let mut h = [[0.5f64; 12]; 12];
        hessenberg(&mut h);
        h[5][4] = bad;
        assert_eq!(hessenberg_eigenvalues(&mut h).expect_err("non-finite").kind, ErrorKind::NonFinite);
    }
    let p = reference_pencil();
    assert!(p.eigenvalues(f64::NAN).is_err());
    assert!(p.eigenvalues(f64::INFINITY).is_err());
    // Overflowing entries: finite input whose products overflow must not panic.
    let a = [[1e300f64; 12]; 12];
    let _ = eigenvalues(&a);
    let mut a = [[0.0f64; 12]; 12];
    for i in 0..12 {
        for j in 0..12 {
            a[i][j] = if (i + j) % 3 == 0 { f64::MAX } else { f64::MIN_POSITIVE };
        }
    }
    let _ = eigenvalues(&a);
}

#[test]
fn f32_works() {
    let mut rng = Rng(3);
    let a = SMatrix::<f64, 12, 12>::from_fn(|_, _| rng.next());
    let a32 = to_rows(&a).map(|r| r.map(|v| v as f32));
    let e32 = eigenvalues(&a32).expect("f32");
    let e64 = eigenvalues(&to_rows(&a)).expect("f64");
    let e32: Vec<C64> = e32.iter().map(|e| C64::new(e.re as f64, e.im as f64)).collect();
    assert!(max_mismatch(&e32, &e64, a.norm()) < 1e-4);
}

#[test]
fn hard_cases_converge() {
    // Companion-like shift matrix (a cyclic permutation): eigenvalues the 12th roots of unity,
    // the classic case where unshifted/standard shifts stall and exceptional shifts are needed.
    let mut p = [[0.0f64; 12]; 12];
    for i in 0..12 {
        p[(i + 1) % 12][i] = 1.0;
    }
    let ev = eigenvalues(&p).expect("cyclic");
    for e in ev {
        assert!((e.norm() - 1.0).abs() < 1e-12, "{e}");
    }
    // Wilkinson-like matrices and a graded matrix.
    let mut g = [[0.0f64; 12]; 12];
    for i in 0..12 {
        for j in 0..12 {
            g[i][j] = 10f64.powi(-(i as i32 + j as i32) / 2) * (1.0 + ((i * 7 + j * 3) % 5) as f64);
        }
    }
    let ours = eigenvalues(&g).expect("graded");
    let theirs = schur_eigenvalues(&SMatrix::<f64, 12, 12>::from_fn(|r, c| g[r][c]));
    assert!(max_mismatch(&ours, &theirs, 10.0) < 1e-12);
    let _ = NSTATE;
}

#[test]
fn state_rows_are_the_state_matrix() {
    let p = reference_pencil();
    let s = p.state_matrix(77.0);
    let r = p.state_rows(77.0);
    for i in 0..NSTATE {
        for j in 0..NSTATE {
            assert!((s[(i, j)] - r[i][j]).abs() <= 1e-15 * s[(i, j)].abs().max(1.0));
        }
    }
}

/// Not a benchmark (see `benches/`): prints best-of-batches timings of this routine and of
/// nalgebra's Schur in an optimised build (`cargo test --release ... timing -- --nocapture`).
#[test]
fn timing_sanity() {
    let p = reference_pencil();
    let n = 200;
    let mut acc = 0.0;
    let (mut ours, mut theirs, mut hess) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    for _ in 0..50 {
        let t = std::time::Instant::now();
        for i in 0..n {
            acc += p.eigenvalues(i as f64 * 0.6).expect("ours")[0].re;
        }
        ours = ours.min(t.elapsed().as_secs_f64() / n as f64);
        let t = std::time::Instant::now();
        for i in 0..n {
            let mut r = p.state_rows(i as f64 * 0.6);
            hessenberg(&mut r);
            acc += r[3][2];
        }
        hess = hess.min(t.elapsed().as_secs_f64() / n as f64);
        let t = std::time::Instant::now();
        for i in 0..n {
            acc += p.eigenvalues_schur(i as f64 * 0.6).expect("schur")[0].re;
        }
        theirs = theirs.min(t.elapsed().as_secs_f64() / n as f64);
    }
    println!("eigen12 {:.2} µs (hessenberg {:.2}), nalgebra Schur {:.2} µs per 12×12 ({acc:e})", ours * 1e6, hess * 1e6, theirs * 1e6);
}

/// The undamped isotropic rotor's state matrix (decoupled blocks, zero diagonal kept exactly
/// zero by QR with imaginary shifts): the relative deflation tests alone would iterate into
/// underflow (and NaN) here; every speed must converge and match nalgebra's Schur.
#[test]
fn undamped_gyroscopic_rotor_converges_at_every_speed() {
    let s = 99.40661058321379;
    let d = [11.177436838378009, 32.167880800273224, 57.18846138861401, 25.14923288635051, 64.70300327376938, 25.14923288635051];
    for i in 0..=600 {
        let w = 0.7 * i as f64;
        let mut a = [[0.0f64; 12]; 12];
        for k in 0..6 {
            a[k][6 + k] = s;
            a[6 + k][k] = -d[k];
        }
        a[9][11] = 0.4 * w;
        a[11][9] = -0.4 * w;
        let ours = eigenvalues(&a).unwrap_or_else(|e| panic!("ω = {w}: {e:?}"));
        let theirs = schur_eigenvalues(&SMatrix::<f64, 12, 12>::from_fn(|r, c| a[r][c]));
        let scale = theirs.iter().fold(0.0f64, |m, e| m.max(e.norm()));
        assert!(max_mismatch(&ours, &theirs, scale) < 1e-13, "ω = {w}");
        for e in &ours {
            assert!(e.re.abs() <= 1e-12 * scale, "ω = {w}: undamped but Re λ = {}", e.re);
        }
    }
}
#[test]
fn reference_machine_sweep_counts_are_small() {
    let p = reference_pencil();
    for i in 0..=100 {
        let w = 1.3 * i as f64;
        let mut h = p.state_rows(w);
        hessenberg(&mut h);
        let (_, sweeps) = hessenberg_eigenvalues_counted(&mut h).expect("converges");
        // Typically 2–4 sweeps per complex pair; far from the bound 30·max(10, N) per deflation.
        assert!(sweeps <= 40, "ω = {w}: {sweeps} sweeps");
        if i % 25 == 0 {
            println!("ω = {w}: {sweeps} sweeps");
        }
    }
}

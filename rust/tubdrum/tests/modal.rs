//! Modal analysis against the theory manual's closed forms and against second methods.
//!
//! - isotropic spinning rotor: ω_f,b = (±J_p·Ω + √(J_p²·Ω² + 4·J_t·k_t))/(2·J_t), whirl labels;
//! - state-space eigenvalues vs the quadratic residual ‖(λ²M + λ(G+D) + A)φ‖ ≤ 1e-10‖A‖‖φ‖;
//! - the nalgebra Schur path vs faer's eigendecomposition;
//! - Campbell tracking through deliberate crossings (every branch keeps its closed form);
//! - critical speeds vs the Hermitian undamped problem and vs a fine-grid count of crossings.
use std::f64::consts::TAU;
use tubdrum::modal::{
    campbell, qep_residual, undamped_critical_speeds, CampbellOptions, ModalSystem, Solver, Whirl,
};
use tubdrum::Machine;

/// The isotropic rotor of docs/theory.md case 2 (J_t = 2, J_p = 0.8, k_t = 5000) on supports that keep
/// every translation and β decoupled from the tilts, with closed-form frequencies chosen so that
/// they cross the whirl branches: f_x = √(2k_A/m)/2π, f_y = √(2k_Ay/m)/2π, f_z = √(2(k_A+k_Bz)/m)/2π,
/// f_β = √(2·k_Bz·c²/(J_yy + J_p))/2π.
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

const JT: f64 = 2.0;
const JP: f64 = 0.8;
const KT: f64 = 2.0 * 27777.777777777777 * 0.09;

fn whirl_closed_form(omega: f64) -> (f64, f64) {
    let r = (JP * JP * omega * omega + 4.0 * JT * KT).sqrt();
    ((JP * omega + r) / (2.0 * JT) / TAU, (-JP * omega + r) / (2.0 * JT) / TAU)
}

/// Closed-form frequency (Hz) of the coordinate that dominates a rotor branch.
fn rotor_closed_form(coord: usize, whirl: Whirl, omega: f64) -> f64 {
    let m: f64 = 50.0;
    let (ff, fb) = whirl_closed_form(omega);
    match coord {
        0 => (2.0 * 27777.777777777777 / m).sqrt() / TAU,
        1 => (2.0 * 79942.5 / m).sqrt() / TAU,
        2 => (2.0 * (27777.777777777777 + 114345.0) / m).sqrt() / TAU,
        4 => (2.0 * 114345.0 * 0.09 / (2.4f64 + 0.8)).sqrt() / TAU,
        _ => match whirl {
            Whirl::Forward => ff,
            Whirl::Backward => fb,
            Whirl::None => f64::NAN,
        },
    }
}

#[test]
fn isotropic_rotor_whirl_frequencies_and_labels() {
    let m = Machine::from_toml_str(ROTOR).unwrap();
    let sys = ModalSystem::new(&m).unwrap();
    // the theory manual's quoted example: 14.05490 Hz forward, 4.50560 Hz backward at Ω = 150.
    let (ff, fb) = whirl_closed_form(150.0);
    assert!((ff - 14.05490).abs() < 5e-6 && (fb - 4.50560).abs() < 5e-6, "{ff} {fb}");
    for solver in [Solver::Schur, Solver::Faer] {
        for omega in [5.0, 50.0, 150.0, 400.0, 1000.0] {
            let gm = sys.modes(omega, solver).unwrap();
            let tilt: Vec<_> = gm.modes.iter().filter(|md| md.energy[3] + md.energy[5] > 0.999).collect();
            assert_eq!(tilt.len(), 2, "{solver:?} at {omega}");
            let (ff, fb) = whirl_closed_form(omega);
            for md in tilt {
                let expect = match md.whirl() {
                    Whirl::Forward => ff,
                    Whirl::Backward => fb,
                    Whirl::None => panic!("a circular tilt orbit must whirl"),
                };
                assert!((md.frequency_hz() - expect).abs() <= 1e-9 * expect, "{solver:?} {omega}: {} vs {expect}", md.frequency_hz());
                assert!((md.whirl_index.abs() - 1.0).abs() < 1e-9, "circular orbit: {}", md.whirl_index);
            }
        }
    }
}

fn norm6(v: &tubdrum::core::CVec6<f64>) -> f64 {
    v.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt()
}

#[test]
fn state_space_modes_satisfy_the_quadratic_problem() {
    for m in [Machine::reference().unwrap(), Machine::from_toml_str(ROTOR).unwrap()] {
        let sys = ModalSystem::new(&m).unwrap();
        let a_norm = sys.stiffness.norm();
        for solver in [Solver::Schur, Solver::Faer] {
            for omega in [0.0, 10.0, 60.0, 125.0, 400.0] {
                let gm = sys.modes(omega, solver).unwrap();
                assert_eq!(gm.modes.len(), 6);
                let c = sys.damping_at(omega);
                for md in &gm.modes {
                    let r = qep_residual(&sys.mass, &c, &sys.stiffness, md.eigenvalue, &md.shape);
                    assert!(
                        norm6(&r) <= 1e-10 * a_norm * norm6(&md.shape),
                        "{solver:?} at {omega}: residual {} vs {}",
                        norm6(&r),
                        a_norm * norm6(&md.shape)
                    );
                }
            }
        }
    }
}

#[test]
fn schur_and_faer_agree() {
    let m = Machine::reference().unwrap();
    let sys = ModalSystem::new(&m).unwrap();
    for omega in [0.0, 30.0, 90.0, 125.66] {
        let a = sys.modes(omega, Solver::Schur).unwrap();
        let b = sys.modes(omega, Solver::Faer).unwrap();
        assert_eq!(a.modes.len(), b.modes.len());
        for (x, y) in a.modes.iter().zip(&b.modes) {
            assert!((x.eigenvalue - y.eigenvalue).norm() <= 1e-10 * x.eigenvalue.norm());
            let mac = tubdrum::modal::mac(&x.shape, &y.shape, &sys.mass);
            assert!(mac > 1.0 - 1e-9, "MAC {mac}");
            assert_eq!(x.whirl(), y.whirl());
        }
    }
}

#[test]
fn campbell_tracks_branches_through_crossings() {
    let m = Machine::from_toml_str(ROTOR).unwrap();
    // 0.7 rad/s steps: no grid point sits exactly on a crossing.
    let speeds: Vec<f64> = (1..=600).map(|i| 0.7 * i as f64).collect();
    let cb = campbell(&m, &speeds, &CampbellOptions::default()).unwrap();
    assert_eq!(cb.n_branches, 6);
    let mut crossings = 0;
    for b in 0..6 {
        let coord = (0..6).max_by(|&i, &j| cb.energy[0][b][i].total_cmp(&cb.energy[0][b][j])).unwrap();
        let whirl = Whirl::from_index(cb.whirl_index[0][b]);
        for s in 0..speeds.len() {
            let f = cb.eigenvalues[s][b].im / TAU;
            let expect = rotor_closed_form(coord, whirl, speeds[s]);
            assert!((f - expect).abs() <= 1e-9 * expect, "branch {b} ({coord}) at {}: {f} vs {expect}", speeds[s]);
            assert_eq!(Whirl::from_index(cb.whirl_index[s][b]), whirl);
        }
        // Count where this branch changes its rank among the sorted frequencies: a crossing.
        let rank = |s: usize| (0..6).filter(|&o| cb.eigenvalues[s][o].im < cb.eigenvalues[s][b].im).count();
        crossings += (1..speeds.len()).filter(|&s| rank(s) != rank(s - 1)).count();
    }
    assert!(crossings >= 4, "the test machine must have crossings, found {crossings}");
}

#[test]
fn critical_speeds_match_the_hermitian_problem_without_damping() {
    // The reference machine with its dampers removed: D = 0, so the damped roots are the
    // undamped critical speeds of A·φ = Ω²·(M − i·J_p/k·(E₅₃ − E₃₅))·φ.
    let m = Machine::reference().unwrap();
    let mut text = tubdrum::REFERENCE_TOML.to_string();
    text = text.replace("[[damper]]", "[[unused]]");
    let cut = text.find("[[unused]]").unwrap();
    let probe = text.find("[[probe]]").unwrap();
    text.replace_range(cut..probe, "");
    let m0 = Machine::from_toml_str(&text).unwrap();
    assert_eq!(m0.model.dampers().len(), 0);
    let _ = m;
    let speeds: Vec<f64> = (0..=400).map(|i| 0.5 * i as f64).collect();
    for h in [1.0, 2.0] {
        let cb = campbell(&m0, &speeds, &CampbellOptions { harmonics: vec![h], solver: Solver::Schur, ..Default::default() }).unwrap();
        let found: Vec<f64> = cb.critical_speeds.iter().map(|c| c.speed).collect();
        let exact: Vec<f64> = undamped_critical_speeds(&m0, h).unwrap().into_iter().filter(|w| *w < 200.0).collect();
        assert_eq!(found.len(), exact.len(), "{found:?} vs {exact:?}");
        for (a, b) in found.iter().zip(&exact) {
            assert!((a - b).abs() <= 1e-9 * b, "{a} vs {b}");
        }
    }
}

#[test]
fn critical_speeds_match_a_fine_grid_count_of_crossings() {
    // Independent of tracking: N(ω) = #{modes with f_d < ω/2π} (faer solver, sorted) changes
    // exactly at the critical speeds.
    let m = Machine::reference().unwrap();
    let sys = ModalSystem::new(&m).unwrap();
    let coarse: Vec<f64> = (0..=40).map(|i| 3.2 * i as f64).collect();
    let cb = campbell(&m, &coarse, &CampbellOptions::default()).unwrap();
    assert!(!cb.critical_speeds.is_empty());
    for c in &cb.critical_speeds {
        let f = c.mode.frequency_hz();
        assert!((f - c.speed / TAU).abs() <= 1e-9 * f, "f_d = {f} at {}", c.speed);
    }
    let fine: Vec<f64> = (0..=12800).map(|i| 0.01 * i as f64).collect();
    let count = |w: f64| sys.modes(w, Solver::Faer).unwrap().modes.iter().filter(|md| md.eigenvalue.im < w).count() as i64;
    let n: Vec<i64> = fine.iter().map(|w| count(*w)).collect();
    let mut grid_roots = Vec::new();
    for i in 1..fine.len() {
        if n[i] != n[i - 1] {
            assert_eq!((n[i] - n[i - 1]).abs(), 1);
            grid_roots.push((fine[i - 1], fine[i]));
        }
    }
    assert_eq!(grid_roots.len(), cb.critical_speeds.len(), "{grid_roots:?}");
    for ((lo, hi), c) in grid_roots.iter().zip(&cb.critical_speeds) {
        assert!(*lo <= c.speed && c.speed <= *hi, "{} not in [{lo}, {hi}]", c.speed);
    }
}

#[test]
fn bad_speeds_are_argument_errors() {
    let m = Machine::reference().unwrap();
    let opts = CampbellOptions::default();
    for bad in [vec![], vec![f64::NAN], vec![-1.0, 2.0], vec![3.0, 2.0], vec![1.0, 1.0]] {
        match campbell(&m, &bad, &opts) {
            Err(tubdrum::Error::Argument { name, .. }) => assert!(name.starts_with("speeds"), "{name}"),
            other => panic!("{bad:?}: {other:?}"),
        }
    }
    let sys = ModalSystem::new(&m).unwrap();
    assert!(matches!(sys.modes(f64::INFINITY, Solver::Schur), Err(tubdrum::Error::Argument { .. })));
    assert!(matches!(sys.modes(-3.0, Solver::Faer), Err(tubdrum::Error::Argument { .. })));
}

#[test]
fn rigid_body_modes_are_reported_apart() {
    // Only vertical springs: x, y and γ are free. The undamped problem flags three rigid-body
    // modes (f = 0, never NaN); the state-space problem has six zero eigenvalues (two per free
    // coordinate) and three oscillatory modes.
    let text = r#"
[tub]
mass = 30.0
inertia = [1.0, 1.2, 1.1]
[drum]
mass = 5.0
inertia = { transverse = 0.1, polar = 0.3 }
[[spring]]
attach = [0.2, 0.2, 0.0]
components = [0.0, 0.0, 5000.0]
[[spring]]
attach = [-0.2, 0.2, 0.0]
components = [0.0, 0.0, 5000.0]
[[spring]]
attach = [0.0, -0.2, 0.0]
components = [0.0, 0.0, 8000.0]
"#;
    let m = Machine::from_toml_str(text).unwrap();
    let um = m.undamped_modes().unwrap();
    assert_eq!(um.rigid_body.iter().filter(|r| **r).count(), 3);
    assert!(um.frequencies_hz.iter().all(|f| f.is_finite()));
    let sys = ModalSystem::new(&m).unwrap();
    let gm = sys.modes(0.0, Solver::Schur).unwrap();
    assert_eq!(gm.zero_eigenvalues, 6);
    assert_eq!(gm.modes.len(), 3);
}

#[test]
fn unstable_modes_are_reported_not_hidden() {
    // Negative damping D = −0.2·M (no scenario can give it: a direct matrix test) makes every mode
    // grow: at rest λ = 0.1 ± i·√(ω_n² − 0.01); at speed the skew G leaves the trace alone, so
    // Σ Re λ over the six = −½·tr(M⁻¹·D) = 0.6. All six must come out flagged, none dropped. The
    // undamped rotor, whose Re λ is pure rounding, must not be flagged.
    let m = Machine::reference().unwrap();
    let mass = m.model.mass_matrix();
    let sys = ModalSystem::from_matrices(&mass, &(mass * -0.2), &m.model.gyroscopic(1.0), &m.model.stiffness_matrix()).unwrap();
    let gm = sys.modes(30.0, Solver::Schur).unwrap();
    assert_eq!(gm.modes.len(), 6);
    assert!(gm.modes.iter().all(|md| md.unstable() && md.damping_ratio() < 0.0));
    assert!(gm.unstable());
    let sum: f64 = gm.modes.iter().map(|md| md.eigenvalue.re).sum();
    assert!((sum - 0.6).abs() < 1e-9, "{sum}");
    for md in &sys.modes(0.0, Solver::Schur).unwrap().modes {
        assert!((md.eigenvalue.re - 0.1).abs() < 1e-9, "{}", md.eigenvalue);
    }
    let rotor = ModalSystem::new(&Machine::from_toml_str(ROTOR).unwrap()).unwrap();
    for omega in [0.0, 100.0, 1000.0] {
        assert!(!rotor.modes(omega, Solver::Schur).unwrap().unstable());
    }
}

//! Audit geometry in Rust: lines meeting at a chosen point, principal frames with repeated
//! eigenvalues, the orbit peak, and the population evaluation agreeing with single evaluations.

use nalgebra::{Matrix3, Vector3};
use num_complex::Complex64;
use tubdrum::audit::{self, principal_frame};
use tubdrum::Machine;

/// Pairs of single-direction springs placed symmetrically about `c`: each pair's resultant runs
/// through c, so all three stiffness axes meet there.
fn meeting_machine(c: [f64; 3]) -> Machine {
    let mut text = String::from(
        "[tub]\nmass = 40.0\ninertia = [1.2, 1.6, 1.1]\n[drum]\nmass = 8.0\ninertia = { transverse = 0.2, polar = 0.3 }\n\
         [[unbalance]]\namount = 0.1\n",
    );
    for (axis, off, k) in [(0usize, 1usize, 3000.0), (1, 2, 1500.0), (2, 0, 7000.0)] {
        for s in [-1.0, 1.0] {
            let mut p = c;
            p[off] += s * 0.2;
            let mut comp = [0.0; 3];
            comp[axis] = k;
            text += &format!(
                "[[spring]]\nattach = [{}, {}, {}]\ncomponents = [{}, {}, {}]\n",
                p[0], p[1], p[2], comp[0], comp[1], comp[2]
            );
        }
    }
    Machine::from_toml_str(&text).expect("valid test machine")
}

#[test]
fn three_axes_meet_at_the_chosen_point() {
    let c = [0.013, -0.021, 0.034];
    let g = audit::geometry(&meeting_machine(c), 1e-9).expect("geometry");
    let center = g.stiffness.center.expect("a centre");
    for k in 0..3 {
        assert!((center[k] - c[k]).abs() < 1e-9, "centre {center:?} vs {c:?}");
        assert!(g.stiffness.pairwise_distances[k] < 1e-9);
    }
    assert!(g.stiffness.is_main_center);
    assert!(g.damping.is_none());
}

#[test]
fn reference_axes_are_the_lines_of_the_reactions() {
    // independent check: the moment of the reaction about O equals p_j × F_j (+ pitch·F_j)
    let m = Machine::reference().expect("reference");
    let a = m.model.stiffness_matrix();
    let g = audit::geometry(&m, 1e-6).expect("geometry");
    for j in 0..3 {
        let l = g.stiffness.axes[j].expect("axis");
        let f = Vector3::new(a[(0, j)], a[(1, j)], a[(2, j)]);
        let mo = Vector3::new(a[(3, j)], a[(4, j)], a[(5, j)]);
        let rebuilt = l.point.cross(&f) + f * l.pitch;
        assert!((rebuilt - mo).norm() <= 1e-9 * mo.norm().max(f.norm()), "axis {j}");
        assert!(l.point.dot(&l.direction).abs() < 1e-12, "point is the foot of the perpendicular from O");
    }
}

#[test]
fn repeated_eigenvalues_report_no_spurious_angle() {
    // diag(2, 2, 5) is principal in any basis of its XY plane: compared with a frame turned about
    // Z by 30 deg, every angle is zero; turned about X, the angle is the true 30 deg.
    let s = Matrix3::from_diagonal(&Vector3::new(2.0, 2.0, 5.0));
    let t = 30f64.to_radians();
    let rz = Matrix3::new(t.cos(), -t.sin(), 0.0, t.sin(), t.cos(), 0.0, 0.0, 0.0, 1.0);
    let f = principal_frame(&s, &rz).expect("frame");
    assert!(f.angles_deg.iter().all(|a| *a < 1e-9), "{:?}", f.angles_deg);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, t.cos(), -t.sin(), 0.0, t.sin(), t.cos());
    let f = principal_frame(&s, &rx).expect("frame");
    let worst = f.angles_deg.iter().fold(0.0f64, |a, &b| a.max(b));
    assert!((worst - 30.0).abs() < 1e-9, "{:?}", f.angles_deg);
}

#[test]
fn orbit_peak_is_the_semi_major_axis() {
    let i = Complex64::new(0.0, 1.0);
    let one = Complex64::new(1.0, 0.0);
    let zero = Complex64::new(0.0, 0.0);
    // a circle of radius 2 and a line of amplitude √(3²+4²) = 5
    assert!((audit::orbit_peak(&[one * 2.0, zero, i * 2.0]) - 2.0).abs() < 1e-14);
    assert!((audit::orbit_peak(&[one * 3.0, one * 4.0, zero]) - 5.0).abs() < 1e-14);
    // an ellipse with semi-axes 3 and 1 turned by a phase: the peak is still 3
    let e = Complex64::from_polar(1.0, 0.7);
    assert!((audit::orbit_peak(&[e * 3.0, e * i, zero]) - 3.0).abs() < 1e-13);
}

#[test]
fn population_agrees_with_single_evaluations() {
    let m = Machine::reference().expect("reference");
    let speeds: Vec<f64> = (1..=60).map(|k| k as f64 * 2.0).collect();
    let probe = [Vector3::new(0.0, 0.175, 0.30)];
    let paths = vec!["spring[*].attach[2]".to_string()];
    let values: Vec<Vec<f64>> = vec![vec![0.18], vec![0.22], vec![0.26]];
    let pop = audit::evaluate_layouts(&m, &paths, &values, &probe, &speeds, &audit::LayoutOptions { refine_peaks: true, ..Default::default() }).expect("population");
    for (v, r) in values.iter().zip(&pop) {
        let single = m.with_changes(&[(paths[0].clone(), toml::Value::Float(v[0]))]).expect("variant");
        let sys = tubdrum_core::harmonic::HarmonicSystem::new(&single.model);
        let one = audit::metrics(&sys, &probe, &speeds, true).expect("metrics");
        assert_eq!(r.as_ref().expect("valid").metrics, one);
    }
    let bad = audit::evaluate_layouts(&m, &["spring[0].stiffness".to_string()], &[vec![-1.0]], &probe, &speeds, &audit::LayoutOptions::default())
        .expect("population");
    assert!(bad[0].as_ref().is_err_and(|e| e.to_string().contains("spring[0].stiffness")));
}

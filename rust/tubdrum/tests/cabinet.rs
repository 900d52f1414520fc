//! The cabinet's 12-coordinate model: the batched steady-state kernel against the pivoted solve
//! (and the residual of the equations), the plan-view polygon helpers, the minimum over a
//! revolution, and the cabinet's dynamic equilibrium.
use num_complex::Complex64;
use tubdrum::cabinet::walking::min_over_phase;
use tubdrum::cabinet::{CVec12, CabinetSystem, NQ};
use tubdrum::scenario::cabinet::{convex_hull, inside_distance, polygon_area};
use tubdrum::Machine;

fn cabinet_machine() -> Machine {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../python/tubdrum/machines/cabinet.toml"))
        .unwrap_or_default();
    Machine::from_toml_str(&text).unwrap_or_else(|e| panic!("cabinet.toml: {e}"))
}

/// max_i |Z·X − F|_i / (|Z|·|X| + |F|)_i: the componentwise backward error of a solution.
fn backward_error(sys: &CabinetSystem, w: f64, x: &CVec12) -> f64 {
    let f = sys.forcing(w);
    let mut worst: f64 = 0.0;
    for i in 0..NQ {
        let (mut r, mut s) = (f[i], f[i].norm());
        for j in 0..NQ {
            let z = Complex64::new(sys.stiffness[(i, j)] - w * w * sys.mass[(i, j)], w * (w * sys.gyroscopic_per_speed[(i, j)] + sys.damping[(i, j)]));
            r -= z * x[j];
            s += z.norm() * x[j].norm();
        }
        worst = worst.max(r.norm() / s.max(f64::MIN_POSITIVE));
    }
    worst
}

#[test]
fn batched_kernel_matches_the_pivoted_solve_and_solves_the_equations() {
    let m = cabinet_machine();
    let sys = m.cabinet_system().unwrap_or_else(|e| panic!("{e}"));
    // a grid through every resonance, with the undamped critical speeds' neighbourhood dense
    let speeds: Vec<f64> = (0..4001).map(|i| 0.05 + 135.0 * i as f64 / 4000.0).collect();
    let xs = sys.response(&speeds).unwrap_or_else(|e| panic!("{e}"));
    let mut worst_diff: f64 = 0.0;
    let mut worst_res: f64 = 0.0;
    for (&w, x) in speeds.iter().zip(&xs) {
        let r = sys.solve(w, &sys.forcing(w)).unwrap_or_else(|e| panic!("{e}"));
        let num: f64 = x.iter().zip(r.iter()).map(|(a, b)| (a - b).norm_sqr()).sum::<f64>().sqrt();
        let den: f64 = r.iter().map(|b| b.norm_sqr()).sum::<f64>().sqrt();
        worst_diff = worst_diff.max(num / den);
        worst_res = worst_res.max(backward_error(sys, w, x));
    }
    assert!(worst_diff < 1e-10, "batched vs pivoted: {worst_diff:e}");
    assert!(worst_res < 1e-13, "backward error {worst_res:e}");
}

#[test]
fn the_cabinet_moves_by_what_the_floor_and_the_elements_give_it() {
    let m = cabinet_machine();
    let sys = m.cabinet_system().unwrap_or_else(|e| panic!("{e}"));
    for w in [3.0, 14.4, 60.0, 92.0, 125.0] {
        let x = sys.solve(w, &sys.forcing(w)).unwrap_or_else(|e| panic!("{e}"));
        let feet = sys.foot_forces(w, &x);
        let links = sys.link_forces(w, &x);
        for c in 0..3 {
            let total: Complex64 = feet.iter().map(|f| f[c]).chain(links.iter().map(|f| f[c])).sum();
            // −ω²·m_c·x_c (the cabinet's mass matrix block is m_c·I about its centre)
            let inertia = -x[6 + c] * (w * w * sys.mass[(6 + c, 6 + c)]);
            assert!((total - inertia).norm() < 1e-9 * (inertia.norm() + 1.0), "w = {w}, axis {c}");
        }
    }
}

#[test]
fn polygon_helpers() {
    let sq = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [0.0, 0.0], [0.5, 0.2]];
    let h = convex_hull(&sq);
    assert_eq!(h.len(), 4);
    assert!((polygon_area(&h) - 4.0).abs() < 1e-12);
    assert!((inside_distance(&h, [0.0, 0.0]) - 1.0).abs() < 1e-12);
    assert!((inside_distance(&h, [0.5, 0.0]) - 0.5).abs() < 1e-12);
    assert!((inside_distance(&h, [3.0, 0.0]) + 2.0).abs() < 1e-12);
    let line = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]];
    let hl = convex_hull(&line);
    assert!(hl.len() < 3 || polygon_area(&hl).abs() < 1e-12);
}

#[test]
fn minimum_over_a_revolution_matches_a_dense_grid() {
    // μ·N(θ) − |F_t(θ)| of a foot with a static part and a dynamic ellipse: two local minima
    let f = |t: f64| {
        let n = 200.0 + 150.0 * (t + 0.3).cos();
        let fx = 20.0 + 80.0 * (t - 1.1).cos();
        let fy = -5.0 + 60.0 * (t + 2.0).cos();
        0.6 * n - (fx * fx + fy * fy).sqrt()
    };
    let m = min_over_phase(f);
    let dense = (0..2_000_001).map(|i| f(std::f64::consts::TAU * i as f64 / 2e6)).fold(f64::INFINITY, f64::min);
    assert!(m <= dense + 1e-9 && dense - m < 1e-6, "{m} vs {dense}");
}

//! The multi-harmonic balance of the large-motion model: its finite-difference Jacobian against
//! the residual's own change along random directions (second-order agreement), and the series'
//! round trip through sampled poses.
#![allow(clippy::expect_used)]
use nalgebra::DVector;
use tubdrum::harmonic_balance::multi::MultiHarmonic;

fn friction_machine() -> tubdrum::Machine {
    let toml = include_str!("../../../python/tubdrum/machines/friction.toml");
    tubdrum::Machine::from_toml_str(toml).expect("scenario")
}

#[test]
fn jacobian_predicts_the_residual_to_second_order() {
    let m = friction_machine();
    let b = MultiHarmonic::new(&m.model, 3, 96, false).expect("balance");
    for rpm in [31.27, 300.0] {
        let w = tubdrum::rpm(rpm);
        let hb = tubdrum::harmonic_balance::machine_response(&m, &[w], false, tubdrum::Cancel::NEVER).expect("hb");
        let s = b.solve_at(w, &b.seed(&hb.path.points[0].q), &mut None).expect("solve");
        assert!(s.residual < 1e-8, "{}", s.residual);
        let n = b.unknowns();
        let mut r = DVector::zeros(n);
        b.residual(&s.x, w, r.as_mut_slice());
        let j = b.jacobian(&s.x, w, &r);
        let scale = s.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for k in 0..4 {
            let v = DVector::from_fn(n, |i, _| (((i * 7 + k * 13) % 11) as f64 - 5.0) / 5.0);
            let mut errs = Vec::new();
            for eps in [1e-4, 1e-3] {
                let xp: Vec<f64> = s.x.iter().zip(v.iter()).map(|(a, c)| a + eps * scale * c).collect();
                let mut rp = DVector::zeros(n);
                b.residual(&xp, w, rp.as_mut_slice());
                let lin = &r + &j * (&v * (eps * scale));
                let change = (&rp - &r).norm();
                errs.push((&rp - &lin).norm() / change);
            }
            // the linearisation's error is a small fraction of the change and shrinks with the step
            assert!(errs[0] < 1e-2 && errs[0] < errs[1], "{rpm} rpm, direction {k}: {errs:?}");
        }
    }
}

#[test]
fn series_round_trips_through_sampled_poses() {
    let m = friction_machine();
    let b = MultiHarmonic::new(&m.model, 4, 64, false).expect("balance");
    let x: Vec<f64> = (0..b.unknowns()).map(|i| 1e-3 * (((i * 5) % 9) as f64 - 4.0)).collect();
    let sol = tubdrum::harmonic_balance::multi::Solution { speed: 10.0, x: x.clone(), iterations: 0, jacobians: 0, residual: 0.0 };
    // the poses at the balance's angles, from harmonic_of through the public accessors
    let q_s = b.equilibrium();
    let poses: Vec<tubdrum_core::Vec6<f64>> = (0..b.samples())
        .map(|j| {
            let th = 2.0 * std::f64::consts::PI * j as f64 / b.samples() as f64;
            let mut q = q_s + sol.harmonic(0).map(|z| z.re);
            for h in 1..=b.harmonics() {
                let z = sol.harmonic(h);
                let e = tubdrum_core::Complex::new((h as f64 * th).cos(), (h as f64 * th).sin());
                q += z.map(|c| (c * e).re);
            }
            q
        })
        .collect();
    let back = b.series_of(&poses);
    for (a, c) in back.iter().zip(&x) {
        assert!((a - c).abs() < 1e-15, "{a} vs {c}");
    }
}

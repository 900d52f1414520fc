//! The fixed-step generalized-α of the exact model (`nonlinear_stepper`): second order against a
//! tiny-step RK4 of the same `acceleration`, the small-motion limit is the linear stepper, and
//! the Jacobi integral with ρ∞ = 1 and ρ∞ < 1.

use tubdrum_core::element::ElementSpec;
use tubdrum_core::firmware::reference::reference_builder_hanging;
use tubdrum_core::large_motion::{acceleration, kinetic_energy, point_position, potential, Drive};
use tubdrum_core::model::{DrumSpec, TubSpec, UnbalanceSpec};
use tubdrum_core::modal::undamped_modes;
use tubdrum_core::nonlinear_stepper::NonlinearStepper;
use tubdrum_core::profile::Profile;
use tubdrum_core::stepper::{Scheme, Stepper};
use tubdrum_core::{Machine, MachineBuilder, Vec3, Vec6};

const FRONT_EDGE_TOP: [f64; 3] = [0.0, 0.175, 0.30];

fn hanging(unbalance: f64) -> Machine<f64> {
    let mut b = reference_builder_hanging::<f64>().unwrap();
    if unbalance > 0.0 {
        b.add_unbalance(&UnbalanceSpec { amount: Some(unbalance), ..Default::default() }).unwrap();
    }
    b.build().unwrap()
}

/// The hanging machine's springs alone (no dampers, no unbalance): a conservative system.
fn hanging_undamped() -> Machine<f64> {
    let tub = TubSpec { mass: 48.2, inertia: [[1.58, 0.0, 0.0], [0.0, 2.17, 0.0], [0.0, 0.0, 1.58]] };
    let drum = DrumSpec { mass: 12.5, transverse_inertia: 0.25, polar_inertia: 0.40, axis: [0.0; 2], center: 0.0, radius: None };
    let mut b = MachineBuilder::<f64>::new(&tub, &drum).unwrap();
    let spring = |x: f64, splay: f64| ElementSpec {
        attach: [x, -0.025882, 0.22],
        axial: Some(6000.0),
        angle_deg: Some(75.0),
        splay: Some(splay),
        rotation_deg: Some(0.0),
        length: Some(0.22),
        ..Default::default()
    };
    b.add_spring(&spring(-0.20, -1.0)).unwrap();
    b.add_spring(&spring(0.20, 1.0)).unwrap();
    b.add_spring(&ElementSpec { attach: [0.0, 0.20, 0.05], components: Some([401.924, 3000.0, 1500.0]), ..Default::default() })
        .unwrap();
    b.set_gravity(9.81).unwrap();
    b.build().unwrap()
}

fn q_s(m: &Machine<f64>) -> Vec6<f64> {
    m.equilibrium.map(|e| e.pose).unwrap()
}

/// The highest undamped natural frequency about q_s, rad/s.
fn omega_max(m: &Machine<f64>) -> f64 {
    let eq = m.equilibrium.unwrap();
    let modes = undamped_modes(&eq.mass, &eq.stiffness).unwrap();
    modes.eigenvalues.iter().fold(0.0f64, |a, &l| a.max(l.max(0.0).sqrt()))
}

/// Classical RK4 of q̈ = f(t, q, q̇) with `acceleration`, n steps of h; the state at every
/// `every`-th step.
fn rk4(m: &Machine<f64>, p: &Profile<f64>, q0: Vec6<f64>, h: f64, n: usize, every: usize) -> Vec<Vec6<f64>> {
    let f = |t: f64, q: &Vec6<f64>, v: &Vec6<f64>| {
        let s = p.state(t);
        acceleration(m, q, v, &Drive { theta: s.theta, omega: s.omega, omegadot: s.omegadot }).unwrap()
    };
    let (mut q, mut v) = (q0, Vec6::zeros());
    let mut out = vec![q];
    for i in 0..n {
        let t = i as f64 * h;
        let (k1q, k1v) = (v, f(t, &q, &v));
        let (k2q, k2v) = (v + k1v * (h / 2.0), f(t + h / 2.0, &(q + k1q * (h / 2.0)), &(v + k1v * (h / 2.0))));
        let (k3q, k3v) = (v + k2v * (h / 2.0), f(t + h / 2.0, &(q + k2q * (h / 2.0)), &(v + k2v * (h / 2.0))));
        let (k4q, k4v) = (v + k3v * h, f(t + h, &(q + k3q * h), &(v + k3v * h)));
        q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
        v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        if (i + 1) % every == 0 {
            out.push(q);
        }
    }
    out
}

/// The nonlinear generalized-α run from rest at q₀ with step h, the pose every `every` steps.
fn genalpha(m: &Machine<f64>, p: &Profile<f64>, scheme: Scheme<f64>, q0: Vec6<f64>, h: f64, n: usize, every: usize) -> Vec<Vec6<f64>> {
    let mut st = NonlinearStepper::new(m, p, scheme, h).unwrap();
    let mut s = st.initial_state(0.0, q0, Vec6::zeros()).unwrap();
    let mut out = vec![s.q];
    for i in 0..n {
        st.step(&mut s).unwrap();
        if (i + 1) % every == 0 {
            out.push(s.q);
        }
    }
    assert!((s.t - n as f64 * h).abs() < 1e-12);
    out
}

/// Largest distance between the front edge's positions of two runs, m.
fn edge_error(a: &[Vec6<f64>], b: &[Vec6<f64>]) -> f64 {
    let r = Vec3::from(FRONT_EDGE_TOP);
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (point_position(x, &r) - point_position(y, &r)).norm()).fold(0.0, f64::max)
}

#[test]
fn second_order_against_rk4_on_the_hanging_machine() {
    // a 0.5 s spin-up 0 → 80 rad/s of the hanging machine (gravity, sagged springs, the reference
    // unbalance) from rest at q_s. Order 2: the error falls by 4 per halved step while the leading
    // term dominates, i.e. while ω·h ≪ 1 (ω ≤ 80 rad/s, h ≤ 2e-3 s: ω·h ≤ 0.16, the next term is
    // O((ωh)²) ≈ 3 % of it, so the ratio lies in 4 ± 0.5). RK4 at h/16 of the finest step is
    // (1/16)⁴·(its own constant) off: ~1e-5 of the finest step's error, negligible.
    let m = hanging(0.185);
    let p = Profile::<f64>::ramp(0.5, 0.0, 80.0).unwrap();
    let t_end: f64 = 0.5;
    let hs: [f64; 3] = [2e-3, 1e-3, 5e-4];
    let coarse = (t_end / hs[0]).round() as usize;
    let fine = 16 * (t_end / hs[2]).round() as usize;
    let reference = rk4(&m, &p, q_s(&m), t_end / fine as f64, fine, fine / coarse);
    let amp = edge_error(&reference, &vec![q_s(&m); reference.len()]);
    for (name, scheme) in [("newmark", Scheme::newmark_average()), ("rho 0.8", Scheme::generalized_alpha(0.8).unwrap())] {
        let errs: Vec<f64> = hs
            .iter()
            .map(|&h| {
                let n = (t_end / h).round() as usize;
                edge_error(&genalpha(&m, &p, scheme, q_s(&m), h, n, n / coarse), &reference)
            })
            .collect();
        let ratios = [errs[0] / errs[1], errs[1] / errs[2]];
        println!("{name}: front-edge amplitude {amp:.3e} m, errors {errs:?} m, ratios {ratios:.3?}");
        for r in ratios {
            assert!((3.5..4.5).contains(&r), "{name}: error ratio {r} per halved step is not second order");
        }
        assert!(errs[2] < 1e-3 * amp, "{name}: finest error {} against amplitude {amp}", errs[2]);
    }
}

#[test]
fn small_motion_is_the_linear_stepper_about_q_s() {
    // With an unbalance ε·U the nonlinear response about q_s is ε·q₁ + ε²·q₂ + …, and the linear
    // stepper (the same scheme on the Jacobian of the same equations at q_s, docs/theory.md) produces
    // the discrete ε·q₁ exactly: the difference d(ε) is O(ε²). The quadratic term is the
    // amplitude A times A/L, L the geometry's length scale (the 0.22 m springs; rotations enter
    // as angles, A/L ~ the tilt), so d ≤ c·A²/L with c of order one; shown by d(ε)/d(ε/2) ≈ 4
    // (3–5 leaves room for the ε³ term, A/L ≈ 1e-4 here) and d < 10·A²/L.
    let scheme = Scheme::generalized_alpha(0.8).unwrap();
    let p = Profile::<f64>::constant(600.0 * core::f64::consts::PI / 30.0).unwrap();
    let h = 1e-3;
    let n = 500;
    let r = Vec3::from(FRONT_EDGE_TOP);
    let run = |u: f64| -> (f64, f64) {
        let m = hanging(u);
        let qs = q_s(&m);
        let mut nl = NonlinearStepper::new(&m, &p, scheme, h).unwrap();
        nl.set_tolerance(1e-14).unwrap();
        let mut lin = Stepper::new(&m, &p, scheme, h).unwrap();
        let mut a = nl.initial_state(0.0, qs, Vec6::zeros()).unwrap();
        let mut b = lin.initial_state(0.0, Vec6::zeros(), Vec6::zeros()).unwrap();
        let (mut d, mut amp) = (0.0f64, 0.0f64);
        let pmap = tubdrum_core::large_motion::point_map(&m, &r);
        for _ in 0..n {
            nl.step(&mut a).unwrap();
            lin.step(&mut b).unwrap();
            let u_nl = point_position(&a.q, &r) - point_position(&qs, &r);
            let u_lin = pmap * b.q;
            d = d.max((u_nl - u_lin).norm());
            amp = amp.max(u_lin.norm());
        }
        (d, amp)
    };
    let eps = 0.185e-2;
    let (d1, a1) = run(eps);
    let (d2, a2) = run(eps / 2.0);
    let l = 0.22;
    println!("small motion: amplitude {a1:.3e} m, difference {d1:.3e} m ({:.2e} of A²/L); at ε/2 {a2:.3e} m, {d2:.3e} m; ratio {:.3}", d1 / (a1 * a1 / l), d1 / d2);
    assert!((3.0..5.0).contains(&(d1 / d2)), "difference ratio {} is not quadratic in the amplitude", d1 / d2);
    assert!(d1 < 10.0 * a1 * a1 / l, "difference {d1} exceeds 10·A²/L = {}", 10.0 * a1 * a1 / l);
}

/// The Jacobi integral T₂ + V (J) at constant speed without unbalance: T₂ is the kinetic energy
/// with the drum's spin removed (ω = 0), V the exact potential.
fn jacobi(m: &Machine<f64>, q: &Vec6<f64>, v: &Vec6<f64>) -> f64 {
    kinetic_energy(m, q, v, &Drive { theta: 0.0, omega: 0.0, omegadot: 0.0 }) + potential(m, q)
}

/// max |E(t) − E(0)| / (E(0) − V(q_s)) over a run of `t_end` with step h, and E(end) − E(0) over the same.
fn energy_drift(m: &Machine<f64>, scheme: Scheme<f64>, h: f64, t_end: f64) -> (f64, f64) {
    let p = Profile::<f64>::constant(600.0 * core::f64::consts::PI / 30.0).unwrap();
    let qs = q_s(m);
    // a large initial disturbance: 10 mm sideways, 5 mm down, 0.03 rad of pitch and yaw
    let q0 = qs + Vec6::new(0.01, 0.0, -0.005, 0.0, 0.03, 0.03);
    let mut st = NonlinearStepper::new(m, &p, scheme, h).unwrap();
    let mut s = st.initial_state(0.0, q0, Vec6::zeros()).unwrap();
    let e0 = jacobi(m, &s.q, &s.qdot);
    let e_dyn = e0 - potential(m, &qs);
    let n = (t_end / h).round() as usize;
    let mut dev = 0.0f64;
    for _ in 0..n {
        st.step(&mut s).unwrap();
        dev = dev.max((jacobi(m, &s.q, &s.qdot) - e0).abs());
    }
    (dev / e_dyn, (jacobi(m, &s.q, &s.qdot) - e0) / e_dyn)
}

#[test]
fn jacobi_integral_bounded_with_rho_one_and_dissipated_only_at_high_frequency() {
    // At constant ω without dampers and unbalance the Jacobi integral T₂ + V is a constant of the
    // exact motion (G does no work). ρ∞ = 1 (α_m = α_f = ½) has no algorithmic damping, and with
    // α_m = α_f and a₀ = f₀ the residual equation gives a₁ = f₁ at every step: it is Newmark's
    // average acceleration (the two runs agree to rounding). For a linear system that rule
    // conserves the energy exactly; for this nonlinear one it is not an energy-conserving scheme
    // and the energy wanders by O((ωh)²). Measured over 20 s (a 10 mm, 0.03 rad disturbance):
    // at most 3.0e-4 of the dynamic energy at 64 steps per shortest period (and no drift over
    // 80 s), 1.1e-1 at 2 steps per period. ρ∞ = 0.5 damps a resolved mode at a ratio O((Ωh)³) (second-order schemes,
    // Chung & Hulbert): the loss over a fixed time falls by ≈ 8 when h halves (6–10 accepted for
    // a multi-mode nonlinear motion), while with 2 steps per period nearly all of it is gone.
    let m = hanging_undamped();
    let w = omega_max(&m);
    let period = 2.0 * core::f64::consts::PI / w;
    let t_end = 20.0;
    let mut runs = Vec::new();
    for (name, scheme) in [("newmark", Scheme::newmark_average()), ("rho 1", Scheme::generalized_alpha(1.0).unwrap())] {
        for (steps, bound) in [(64.0, 1e-3), (2.0, 0.2)] {
            let (dev, end) = energy_drift(&m, scheme, period / steps, t_end);
            println!("{name}, {steps} steps per period: max |ΔE|/E = {dev:.3e}, at the end {end:.3e}");
            assert!(dev < bound, "{name}: energy deviation {dev} with {steps} steps per period");
            runs.push(dev);
        }
    }
    assert!((runs[0] - runs[2]).abs() < 1e-6 * runs[0] && (runs[1] - runs[3]).abs() < 1e-6 * runs[1], "rho 1 is not Newmark: {runs:?}");
    let rho = Scheme::generalized_alpha(0.5).unwrap();
    let (_, l32) = energy_drift(&m, rho, period / 32.0, t_end);
    let (_, l64) = energy_drift(&m, rho, period / 64.0, t_end);
    let (_, coarse) = energy_drift(&m, rho, period / 2.0, t_end);
    println!("rho 0.5: energy change over {t_end} s {l32:.3e} at 32 steps per period, {l64:.3e} at 64 (ratio {:.2}), {coarse:.3e} at 2", l32 / l64);
    assert!(l64 < 0.0 && l32 < 0.0, "rho 0.5 must dissipate: {l32}, {l64}");
    assert!((6.0..10.0).contains(&(l32 / l64)), "rho 0.5: loss ratio {} per halved step is not cubic", l32 / l64);
    assert!(coarse < -0.9, "rho 0.5 at 2 steps per period keeps {coarse}");
}

#[test]
fn f32_stepper_follows_the_f64_one() {
    // The firmware precision: the same run (hanging machine, reference unbalance, 600 rpm from
    // rest at q_s, h = 1 ms, 0.5 s) in f32 and f64. f32 carries ε = 1.2e-7 relative to the pose
    // (0.05 m of sag: 6e-9 m) and the Newton tolerance 100ε of the accelerations (with the weight's
    // g in its scale: 1e-4 m/s², i.e. βh²·1e-4 = 3e-11 m a step); over 500 steps of a lightly
    // damped motion those stay far below 1e-3 of the vibration, which is asserted.
    let p64 = Profile::<f64>::constant(600.0 * core::f64::consts::PI / 30.0).unwrap();
    let p32 = Profile::<f32>::constant(600.0 * core::f64::consts::PI / 30.0).unwrap();
    let m64 = hanging(0.185);
    let mut b = reference_builder_hanging::<f32>().unwrap();
    b.add_unbalance(&UnbalanceSpec { amount: Some(0.185), ..Default::default() }).unwrap();
    let m32 = b.build().unwrap();
    let scheme = Scheme::generalized_alpha(0.8).unwrap();
    let qs64 = q_s(&m64);
    let qs32 = m32.equilibrium.map(|e| e.pose).unwrap();
    // start both at the f64 q_s: the f32 build's own q_s is left with 0.36 N of generalized force
    // (the static solve's f32 tolerance, 6.8e-5 m off; 0.7 m/s² of acceleration there), which
    // would start a free vibration of that size
    let g32 = tubdrum_core::large_motion::potential_gradient(&m32, &qs32);
    println!("f32 q_s: generalized force left {:.3e}, |q_s32 − q_s64| = {:.3e}", g32.amax(), (qs32.map(|v| v as f64) - qs64).amax());
    let start32 = qs64.map(|v| v as f32);
    let mut a = NonlinearStepper::new(&m64, &p64, scheme, 1e-3).unwrap();
    let mut s64 = a.initial_state(0.0, qs64, Vec6::zeros()).unwrap();
    let mut bst = NonlinearStepper::new(&m32, &p32, Scheme::<f32>::generalized_alpha(0.8).unwrap(), 1e-3f32).unwrap();
    let mut s32 = bst.initial_state(0.0, start32, Vec6::zeros()).unwrap();
    let r = Vec3::from(FRONT_EDGE_TOP);
    let (mut d, mut amp) = (0.0f64, 0.0f64);
    for _ in 0..500 {
        a.step(&mut s64).unwrap();
        bst.step(&mut s32).unwrap();
        let q32 = s32.q.map(|v| v as f64);
        let u64_ = point_position(&s64.q, &r) - point_position(&qs64, &r);
        d = d.max((point_position(&q32, &r) - point_position(&s64.q, &r)).norm());
        amp = amp.max(u64_.norm());
    }
    println!("f32 against f64: {d:.3e} m of a {amp:.3e} m vibration; f32 evaluations {}", bst.evaluations());
    assert!(d < 1e-3 * amp, "f32 run differs by {d} m of {amp} m");
}

//! The Jenkins element's return mapping (tubdrum_core::friction): the hysteresis loop it traces
//! under an imposed harmonic elongation, its stick/slip branches and tangent, and the rigid mount.

use tubdrum_core::element::Friction;
use tubdrum_core::friction::{Jenkins, RIGID_MOUNT_PRESLIDE};

/// ∮ f dΔℓ over one period of Δℓ = X·sin(2πt/T) after a settling period, by the trapezoid rule
/// on n steps per period (exact where f is linear or constant in Δℓ between two samples).
fn loop_energy(law: &Jenkins<f64>, x: f64, n: usize) -> f64 {
    let mut s = 0.0;
    let mut dl_prev = 0.0;
    let mut f_prev = 0.0;
    let mut w = 0.0;
    for i in 1..=2 * n {
        let dl = x * (2.0 * std::f64::consts::PI * i as f64 / n as f64).sin();
        let r = law.map(dl, s);
        s = r.slider;
        if i > n {
            w += 0.5 * (r.force + f_prev) * (dl - dl_prev);
        }
        dl_prev = dl;
        f_prev = r.force;
    }
    w
}

#[test]
fn hysteresis_loop_dissipates_four_ff_times_x_minus_ff_over_km() {
    // Masing loop of a Jenkins element: a parallelogram of height 2 F_f and width 2 (X − F_f/k_m),
    // area 4 F_f (X − F_f/k_m)
    let law: Jenkins<f64> = Jenkins::new(&Friction { force: 40.0, mount_stiffness: Some(2.0e4) });
    for x in [0.0025, 0.004, 0.01, 0.05] {
        let expected = 4.0 * 40.0 * (x - 40.0 / 2.0e4);
        let w = loop_energy(&law, x, 200_000);
        assert!((w - expected).abs() <= 2e-5 * expected, "X = {x}: {w} against {expected}");
    }
    // below the slip amplitude the element only sticks: no loss (to rounding)
    let w = loop_energy(&law, 0.0015, 20_000);
    assert!(w.abs() < 1e-12, "{w}");
}

#[test]
fn stick_and_slip_branches_and_their_tangent() {
    let law: Jenkins<f64> = Jenkins::new(&Friction { force: 10.0, mount_stiffness: Some(1000.0) });
    let stick = law.map(0.004_f64, 0.0);
    assert_eq!((stick.force, stick.slider, stick.tangent, stick.slipping), (4.0, 0.0, 1000.0, false));
    let slip = law.map(0.03, 0.0);
    assert_eq!((slip.force, slip.tangent, slip.slipping), (10.0, 0.0, true));
    assert!((slip.slider - 0.02).abs() < 1e-15, "the slider keeps the force at F_f: {}", slip.slider);
    let back = law.map(-0.03, 0.02);
    assert_eq!(back.force, -10.0);
    assert!((back.slider - (-0.02)).abs() < 1e-15);
    // the tangent is the derivative of the mapped force: finite differences on each branch
    for (dl, s) in [(0.004, 0.0), (0.03, 0.0), (-0.03, 0.02)] {
        let e = 1e-7;
        let fd = (law.map(dl + e, s).force - law.map(dl - e, s).force) / (2.0 * e);
        assert!((fd - law.map(dl, s).tangent).abs() < 1e-6, "{dl}: {fd}");
    }
}

#[test]
fn rigid_mount_slides_after_the_stated_preslide() {
    let law: Jenkins<f64> = Jenkins::new(&Friction { force: 30.0, mount_stiffness: None });
    assert_eq!(law.stiffness, 30.0 / RIGID_MOUNT_PRESLIDE);
    assert!(!law.map(0.9 * RIGID_MOUNT_PRESLIDE, 0.0).slipping);
    assert!(law.map(1.1 * RIGID_MOUNT_PRESLIDE, 0.0).slipping);
    // zero friction: no force at all, never a division by zero
    let none: Jenkins<f64> = Jenkins::new(&Friction { force: 0.0, mount_stiffness: None });
    let r = none.map(0.01, 0.0);
    assert_eq!((r.force, r.slipping), (0.0, false));
}

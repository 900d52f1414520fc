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

mod stepper {
    use tubdrum_core::element::{ElementSpec, FrictionSpec};
    use tubdrum_core::model::{DrumSpec, TubSpec, UnbalanceSpec};
    use tubdrum_core::nonlinear_stepper::NonlinearStepper;
    use tubdrum_core::profile::Profile;
    use tubdrum_core::stepper::Scheme;
    use tubdrum_core::{Machine, MachineBuilder, Real, Vec6};

    /// The one-DOF friction oscillators of tests/test_friction_time.py: six `components` springs at
    /// (±1, 0, 0), (0, ±1, 0), (0, 0, ±1) (4000 N/m each axis), friction dampers along x and z at
    /// O (F_f 30 N, k_m 5e4 N/m, world ends 10 m away), 60 kg, unbalance U at O.
    fn oscillators<T: Real>(unbalance: f64) -> Machine<T> {
        let tub = TubSpec { mass: 50.0, inertia: [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]] };
        let drum = DrumSpec { mass: 10.0, transverse_inertia: 0.1, polar_inertia: 0.2, axis: [0.0; 2], center: 0.0, radius: None };
        let mut b = MachineBuilder::<T>::new(&tub, &drum).unwrap();
        b.add_unbalance(&UnbalanceSpec { amount: Some(unbalance), ..Default::default() }).unwrap();
        for p in [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]] {
            b.add_spring(&ElementSpec { attach: p, components: Some([4000.0; 3]), ..Default::default() }).unwrap();
        }
        for anchor in [[-10.0, 0.0, 0.0], [0.0, 0.0, -10.0]] {
            let spec = ElementSpec { attach: [0.0; 3], anchor: Some(anchor), ..Default::default() };
            b.add_friction_damper(&spec, &FrictionSpec { friction: 30.0, mount_stiffness: Some(5.0e4) }).unwrap();
        }
        b.build().unwrap()
    }

    /// The x amplitude over the last 10 of 40 forcing periods at 0.6 of the natural frequency.
    fn amplitude<T: Real>() -> f64 {
        let w = 0.6 * (24000.0f64 / 60.0).sqrt();
        let m = oscillators::<T>(100.0 / (w * w));
        let p = Profile::<T>::constant(w).unwrap();
        let period = 2.0 * std::f64::consts::PI / w;
        let n = 400;
        let h: T = nalgebra::convert(period / n as f64);
        let mut st = NonlinearStepper::new(&m, &p, Scheme::generalized_alpha(nalgebra::convert(0.9)).unwrap(), h).unwrap();
        let mut s = st.initial_state(T::zero(), Vec6::zeros(), Vec6::zeros()).unwrap();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..40 * n {
            st.step(&mut s).unwrap();
            if i >= 30 * n {
                let x: f64 = nalgebra::try_convert(s.q[0]).unwrap();
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        0.5 * (hi - lo)
    }

    #[test]
    fn the_f32_stepper_with_friction_sliders_follows_the_f64_one() {
        let a64 = amplitude::<f64>();
        let a32 = amplitude::<f32>();
        // the one-DOF steady amplitude of tests/test_friction_time.py's independent event-located
        // integrator, 5.45696 mm (60 periods); measured here 5.45660 mm in f64 and 5.45660 mm in f32
        // (4e-7 apart: f32 rounding and its looser Newton tolerance)
        assert!((a64 / 5.45696e-3 - 1.0).abs() < 2e-4, "{a64}");
        assert!((a32 / a64 - 1.0).abs() < 1e-5, "f32 {a32} against f64 {a64}");
    }
}

//! Regression (found in the f32 firmware runs): the f32 stepper accumulated t ← t + h, drifting ~k·ε·t over long
//! runs; time is now t₀ + k·h from a step count.

use tubdrum_core::element::ElementSpec;
use tubdrum_core::model::{DrumSpec, TubSpec, UnbalanceSpec};
use tubdrum_core::profile::Profile;
use tubdrum_core::stepper::{Scheme, Stepper};
use tubdrum_core::{MachineBuilder, Vec6};

#[test]
fn f32_stepper_time_does_not_drift() {
    let tub = TubSpec { mass: 48.2, inertia: [[1.58, 0.0, 0.0], [0.0, 2.17, 0.0], [0.0, 0.0, 1.58]] };
    let drum = DrumSpec { mass: 12.5, transverse_inertia: 0.25, polar_inertia: 0.4, axis: [0.0; 2], center: 0.0, radius: None };
    let mut b = MachineBuilder::<f32>::new(&tub, &drum).unwrap();
    b.add_unbalance(&UnbalanceSpec { amount: Some(0.185), ..Default::default() }).unwrap();
    b.add_spring(&ElementSpec { attach: [0.0, 0.0, 0.2], components: Some([3000.0, 3000.0, 9000.0]), ..Default::default() }).unwrap();
    b.add_damper(&ElementSpec { attach: [0.0, 0.0, -0.2], components: Some([80.0, 80.0, 200.0]), ..Default::default() }).unwrap();
    let m = b.build().unwrap();
    let profile = Profile::<f32>::constant(60.0).unwrap();
    let h = 1.0e-3f32;
    let mut st = Stepper::new(&m, &profile, Scheme::newmark_average(), h).unwrap();
    let mut s = st.initial_state(0.0, Vec6::zeros(), Vec6::zeros()).unwrap();
    let n = 20_000u32;
    for _ in 0..n {
        st.step(&mut s).unwrap();
    }
    // t₀ + k·h in f32 is exact to one rounding of the product; t ← t + h would be off by ~1e-3 s
    let expect = h * n as f32;
    assert!((s.t - expect).abs() <= 2.0 * f32::EPSILON * expect, "t = {} expected {}", s.t, expect);
}

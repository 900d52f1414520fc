//! Findings of the fuzz targets (rust/tubdrum-fuzz) that were defects of the core, as named
//! regression tests (the paper-projection one is in elements.rs).

use tubdrum_core::element::ElementSpec;
use tubdrum_core::harmonic::SteadyStateKernel;
use tubdrum_core::model::{DrumSpec, TubSpec, UnbalanceSpec};
use tubdrum_core::{ErrorKind, MachineBuilder};

/// `harmonic` target: at ω ≈ 1.7e40 rad/s the batched elimination returned a finite X with a
/// backward error of 6 % (ω⁴-sized products). The kernel now refuses speeds above MAX_SPEED =
/// 1e4 rad/s, the validated range, naming the field and the value; at the limit it still solves.
#[test]
fn regression_absurd_speed_is_refused_not_solved_inaccurately() {
    let tub = TubSpec { mass: 60.0, inertia: [[3.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]] };
    let drum = DrumSpec { mass: 12.5, transverse_inertia: 0.25, polar_inertia: 0.4, axis: [0.0, 0.0], center: 0.05, radius: None };
    let mut b = MachineBuilder::<f64>::new(&tub, &drum).unwrap();
    b.add_unbalance(&UnbalanceSpec { amount: Some(0.185), ..Default::default() }).unwrap();
    b.add_spring(&ElementSpec { attach: [0.2, 0.1, 0.3], components: Some([6000.0, 3000.0, 6000.0]), ..Default::default() }).unwrap();
    b.add_spring(&ElementSpec { attach: [-0.2, -0.1, 0.3], components: Some([6000.0, 3000.0, 6000.0]), ..Default::default() }).unwrap();
    b.add_damper(&ElementSpec { attach: [0.0, 0.0, -0.3], components: Some([100.0, 100.0, 100.0]), ..Default::default() }).unwrap();
    let m = b.build().unwrap();
    let k = SteadyStateKernel::new(&m);
    let e = k.response(1.6926e40).unwrap_err();
    assert_eq!((e.field, e.kind), ("speeds", ErrorKind::SpeedTooLarge));
    assert!(e.to_string().contains("at most 1e4 rad/s"), "{e}");
    let x = k.response(tubdrum_core::error::MAX_SPEED).unwrap();
    assert!(x.iter().all(|c| c.re.is_finite() && c.im.is_finite()));
}


/// `model` target: J₁ = [[5, 0, 0], [0, 5, ε], [0, ε, 8e-298]] (ε = 2.2e-16) is indefinite
/// (det of the lower block < 0), but the symmetric QR deflated ε and validation saw the moments
/// (5, 5, 8e-298) as positive; M then had no Cholesky factor. Validation now asks every principal
/// moment to exceed 1e-9 of the largest and J₁ to have a Cholesky factor.
#[test]
fn regression_nearly_singular_inertia_is_refused() {
    use tubdrum_core::model::validate_inertia;
    use tubdrum_core::Item;
    let eps = f64::EPSILON;
    let j = [[5.0, 0.0, 0.0], [0.0, 5.0, eps], [0.0, eps, 8.38e-298]];
    let e = validate_inertia(Item::Tub, "inertia", &j).unwrap_err();
    assert_eq!(e.kind, ErrorKind::NotPositiveDefinite);
    assert!(e.to_string().contains("positive definite"), "{e}");
    // a flat but real body (a disk: J = m r²/4, m r²/4, m r²/2) is still accepted
    validate_inertia(Item::Tub, "inertia", &[[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]]).unwrap();
}

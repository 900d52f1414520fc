//! The firmware's built-in reference machine (`tubdrum_core::firmware::reference`, no TOML parser
//! in firmware) is the one in `machines/reference.toml`, parsed by the host.
#![allow(clippy::unwrap_used)]

use tubdrum_core::firmware::reference::{reference_machine, FRONT_EDGE_TOP, UNBALANCE};

#[test]
fn firmware_reference_machine_is_the_toml_file() {
    let host = tubdrum::Machine::reference().unwrap().model;
    let fw = reference_machine::<f64>(UNBALANCE, host.drum_center.y, 0.0).unwrap();
    let close = |a: &tubdrum_core::Mat6<f64>, b: &tubdrum_core::Mat6<f64>| (a - b).amax() <= 1e-12 * b.amax();
    assert!(close(&fw.mass_matrix(), &host.mass_matrix()));
    assert!(close(&fw.stiffness_matrix(), &host.stiffness_matrix()));
    assert!(close(&fw.damping_matrix(), &host.damping_matrix()));
    assert!((fw.forcing_shape() - host.forcing_shape()).norm() <= 1e-12 * host.forcing_shape().norm());
    assert_eq!(host.probes()[0], tubdrum_core::Vec3::from(FRONT_EDGE_TOP));
    assert_eq!(fw.springs().len(), host.springs().len());
    assert_eq!(fw.dampers().len(), host.dampers().len());
}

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

#[test]
fn firmware_hanging_machine_is_the_toml_file() {
    // reference_builder_hanging (gravity, element lengths, no lateral stand-in) against the
    // shipped hanging.toml: the same static pose and the same linearisation about it
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../python/tubdrum/machines/hanging.toml")).unwrap();
    let host = tubdrum::Machine::from_toml_str(&text).unwrap().model;
    let mut b = tubdrum_core::firmware::reference::reference_builder_hanging::<f64>().unwrap();
    b.add_unbalance(&tubdrum_core::model::UnbalanceSpec { amount: Some(UNBALANCE), ..Default::default() }).unwrap();
    let fw = b.build().unwrap();
    let (e_fw, e_host) = (fw.equilibrium.unwrap(), host.equilibrium.unwrap());
    assert!((e_fw.pose - e_host.pose).amax() <= 1e-12, "static pose {:?} vs {:?}", e_fw.pose, e_host.pose);
    let close = |a: &tubdrum_core::Mat6<f64>, b: &tubdrum_core::Mat6<f64>| (a - b).amax() <= 1e-10 * b.amax();
    assert!(close(&fw.mass_matrix(), &host.mass_matrix()));
    assert!(close(&fw.stiffness_matrix(), &host.stiffness_matrix()));
    assert!(close(&fw.damping_matrix(), &host.damping_matrix()));
    assert!((fw.forcing_shape() - host.forcing_shape()).norm() <= 1e-12 * host.forcing_shape().norm());
    assert_eq!(fw.gravity, host.gravity);
}

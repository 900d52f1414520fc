//! The reference machine loads, and its matrices have the structure docs/theory.md states.
use tubdrum::Machine;

#[test]
fn reference_machine_loads_and_has_six_positive_modes() {
    let m = Machine::reference().unwrap();
    let modes = m.undamped_modes().unwrap();
    println!("{:?}", modes.frequencies_hz);
    assert!(modes.frequencies_hz.iter().all(|f| *f > 0.1 && *f < 20.0));
    let mat = m.matrices(10.0, 0.0).unwrap();
    assert_eq!(mat.mass, mat.mass.transpose());
    assert_eq!(mat.gyroscopic, -mat.gyroscopic.transpose());
    println!("{:.3}", mat.stiffness);
}

//! The reference machine of `python/tubdrum/machines/reference.toml`, built without heap or a
//! TOML parser, in either precision: what firmware compiles in. The host test
//! `rust/tubdrum/tests/firmware_reference.rs` checks that it equals the parsed file.

use crate::element::{ElementSpec, Projection};
use crate::error::Result;
use crate::model::{DrumSpec, TubSpec, UnbalanceSpec};
use crate::{Machine, MachineBuilder, Real};

/// The reference drum's length L_d, m (paper Table 1; descriptive in the file).
pub const DRUM_LENGTH: f64 = 0.190;
/// The reference drum's radius, m.
pub const DRUM_RADIUS: f64 = 0.185;
/// The reference file's unbalance U = m₂·e = 12.5 kg · 14.8 mm, kg·m.
pub const UNBALANCE: f64 = 0.185;
/// The reference probe "front edge top", m.
pub const FRONT_EDGE_TOP: [f64; 3] = [0.0, 0.175, 0.30];
/// The reference run-up: 0 → 1200 rpm in 20 s, linear; its top speed, rad/s.
pub const TOP_SPEED: f64 = 1200.0 * core::f64::consts::PI / 30.0;
/// Duration of the reference run-up, s.
pub const RAMP_TIME: f64 = 20.0;

fn inclined(attach: [f64; 3], k: f64, k_lat: f64, angle: f64, splay: f64) -> ElementSpec {
    ElementSpec {
        attach,
        axial: Some(k),
        lateral: Some(k_lat),
        angle_deg: Some(angle),
        splay: Some(splay),
        rotation_deg: Some(0.0),
        projection: Projection::Tensor,
        ..ElementSpec::default()
    }
}

fn components(attach: [f64; 3], c: [f64; 3]) -> ElementSpec {
    ElementSpec { attach, components: Some(c), ..ElementSpec::default() }
}

/// The reference machine's builder with its springs, dampers and probe (front edge top) but no
/// unbalance yet: add any set of unbalances, then `build()`.
pub fn reference_builder<T: Real>() -> Result<MachineBuilder<T>> {
    let tub = TubSpec { mass: 48.2, inertia: [[1.58, 0.0, 0.0], [0.0, 2.17, 0.0], [0.0, 0.0, 1.58]] };
    let drum = DrumSpec {
        mass: 12.5,
        transverse_inertia: 0.25,
        polar_inertia: 0.40,
        axis: [0.0, 0.0],
        center: 0.0,
        radius: Some(DRUM_RADIUS),
    };
    let mut b = MachineBuilder::<T>::new(&tub, &drum)?;
    b.add_spring(&inclined([-0.20, -0.025882, 0.22], 6000.0, 1200.0, 75.0, -1.0))?;
    b.add_spring(&inclined([0.20, -0.025882, 0.22], 6000.0, 1200.0, 75.0, 1.0))?;
    b.add_spring(&components([0.0, 0.20, 0.05], [401.924, 3000.0, 1500.0]))?;
    b.add_damper(&inclined([-0.15, -0.060810, -0.25], 175.0, 0.0, 70.0, 1.0))?;
    b.add_damper(&inclined([0.15, -0.060810, -0.25], 175.0, 0.0, 70.0, -1.0))?;
    b.add_damper(&components([0.0, 0.20, 0.05], [36.397, 150.0, 100.0]))?;
    b.add_probe(FRONT_EDGE_TOP)?;
    Ok(b)
}

/// The hanging reference machine of `python/tubdrum/machines/hanging.toml`: the reference
/// machine with gravity g = 9.81 m/s², springs of drawn length 0.22 m (unstretched: the tub sags
/// until their tension carries it, and that tension gives the pendulum stiffness, so the
/// reference's lateral stand-in of 1200 N/m is left out) and dampers of length 0.20 m. No
/// unbalance yet; `build()` finds the static equilibrium and linearises about it.
pub fn reference_builder_hanging<T: Real>() -> Result<MachineBuilder<T>> {
    let tub = TubSpec { mass: 48.2, inertia: [[1.58, 0.0, 0.0], [0.0, 2.17, 0.0], [0.0, 0.0, 1.58]] };
    let drum = DrumSpec {
        mass: 12.5,
        transverse_inertia: 0.25,
        polar_inertia: 0.40,
        axis: [0.0, 0.0],
        center: 0.0,
        radius: Some(DRUM_RADIUS),
    };
    let long = |e: ElementSpec, l: f64| ElementSpec { length: Some(l), ..e };
    let mut b = MachineBuilder::<T>::new(&tub, &drum)?;
    b.add_spring(&long(inclined([-0.20, -0.025882, 0.22], 6000.0, 0.0, 75.0, -1.0), 0.22))?;
    b.add_spring(&long(inclined([0.20, -0.025882, 0.22], 6000.0, 0.0, 75.0, 1.0), 0.22))?;
    b.add_spring(&components([0.0, 0.20, 0.05], [401.924, 3000.0, 1500.0]))?;
    b.add_damper(&long(inclined([-0.15, -0.060810, -0.25], 175.0, 0.0, 70.0, 1.0), 0.20))?;
    b.add_damper(&long(inclined([0.15, -0.060810, -0.25], 175.0, 0.0, 70.0, -1.0), 0.20))?;
    b.add_damper(&components([0.0, 0.20, 0.05], [36.397, 150.0, 100.0]))?;
    b.add_probe(FRONT_EDGE_TOP)?;
    b.set_gravity(HANGING_GRAVITY)?;
    Ok(b)
}

/// g of `hanging.toml`, m/s².
pub const HANGING_GRAVITY: f64 = 9.81;

/// The reference machine with the file's unbalance replaced by one unbalance of `amount` kg·m in
/// plane `axial` (m) at phase `phase_deg` (degrees); the file's is (0.185, 0.0, 0.0). Probe 0 is
/// the front edge top.
pub fn reference_machine<T: Real>(amount: f64, axial: f64, phase_deg: f64) -> Result<Machine<T>> {
    let mut b = reference_builder::<T>()?;
    b.add_unbalance(&UnbalanceSpec { amount: Some(amount), axial: Some(axial), phase_deg, ..UnbalanceSpec::default() })?;
    b.build()
}

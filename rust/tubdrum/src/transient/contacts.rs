//! Friction dampers and end stops in a time history: the step's stiffest contact frequency and the
//! linear model's damper forces and stop gaps.

use super::*;

use crate::machine::Machine;

use tubdrum_core::Vec6;

/// The highest undamped natural circular frequency with every finite-mount friction slider stuck
/// (k_m·n̂n̂ᵀ at its attachment) and every stop closed (k_c along its normal; radial: in the XZ
/// plane), rad/s: the fixed step's default resolves it (a rigid mount's stated stiffness is left
/// out; the step damps it, ρ∞ < 1).
pub fn contact_speed(machine: &Machine) -> f64 {
    use tubdrum_core::Mat3;
    let m = &machine.model;
    let mut a = m.stiffness_matrix();
    // a machine taken stuck has the mounts in A already
    let slipping = m.friction_state == tubdrum_core::describing::FrictionState::Slipping;
    for e in m.dampers().iter().filter(|_| slipping) {
        if let Some(k) = e.friction.and_then(|f| f.mount_stiffness) {
            let t = e.transfer;
            a += t.transpose() * (e.direction * e.direction.transpose() * k) * t;
        }
    }
    for s in m.stops() {
        let t = tubdrum_core::large_motion::point_map(m, &s.attach);
        let p = match s.normal {
            Some(n) => n * n.transpose(),
            None => Mat3::from_diagonal(&tubdrum_core::Vec3::new(1.0, 0.0, 1.0)),
        };
        a += t.transpose() * (p * s.stiffness) * t;
    }
    match tubdrum_core::modal::undamped_modes(&m.mass_matrix(), &a) {
        Ok(modes) => modes.eigenvalues.iter().fold(0.0f64, |x, &l| x.max(l.max(0.0).sqrt())),
        Err(_) => 0.0,
    }
}

/// The linear run's friction and stop outputs: dashpot forces along the drawn axes (with the
/// sliders stuck also the mount's k_m·Δℓ, Δℓ = −n̂·T(a)·q), no contact force, and the smallest gap
/// of each stop from its linearised motion about the static equilibrium.
pub(super) fn linear_contact_outputs(machine: &Machine, q: &[f64], qdot: &[f64]) -> ContactOutputs {
    use tubdrum_core::element::Form;
    let m = &machine.model;
    let k = q.len() / 6;
    let n_d = m.dampers().len();
    let n_st = m.stops().len();
    let q_s = m.equilibrium.map(|e| e.pose).unwrap_or_else(Vec6::zeros);
    let maps: Vec<_> = m
        .stops()
        .iter()
        .map(|s| {
            let u0 = tubdrum_core::large_motion::point_position(&q_s, &s.attach) - s.attach;
            (u0, tubdrum_core::large_motion::point_map(m, &s.attach))
        })
        .collect();
    let mut out = ContactOutputs {
        damper_forces: Vec::with_capacity(k * n_d),
        n_dampers: n_d,
        stop_forces: vec![0.0; k * n_st],
        n_stops: n_st,
        stop_impacts: vec![0; n_st],
        stop_peak_forces: vec![0.0; n_st],
        stop_min_gaps: vec![f64::INFINITY; n_st],
        friction_state: m.has_friction().then_some(match m.friction_state {
            tubdrum_core::describing::FrictionState::Stuck => "stuck",
            tubdrum_core::describing::FrictionState::Slipping => "slipping",
        }),
    };
    let stuck = m.friction_state == tubdrum_core::describing::FrictionState::Stuck;
    for i in 0..k {
        let qi = Vec6::from_row_slice(&q[6 * i..6 * i + 6]);
        let vi = Vec6::from_row_slice(&qdot[6 * i..6 * i + 6]);
        for e in m.dampers() {
            let mount = match e.friction.and_then(|f| f.mount_stiffness) {
                Some(k_m) if stuck => -k_m * e.direction.dot(&(e.transfer * qi)),
                _ => 0.0,
            };
            out.damper_forces.push(match e.form {
                Form::Components => f64::NAN,
                _ => -e.direction.dot(&tubdrum_core::Machine::element_force(e, &vi)) + mount,
            });
        }
        for ((s, (u0, map)), g) in m.stops().iter().zip(&maps).zip(out.stop_min_gaps.iter_mut()) {
            let (d, _) = tubdrum_core::friction::stop_approach(s, &(u0 + map * qi));
            *g = g.min(s.clearance - d);
        }
    }
    out
}

//! The exact (large-motion) model's run from rest at the static equilibrium: dopri5 (with friction
//! sliders and stops as a switching system) or the fixed-step generalized-α.

use super::*;
use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::machine::Machine;
use nalgebra::SVector;
use tubdrum_core::profile::Profile;
use tubdrum_core::nonlinear_stepper::NonlinearStepper;
use tubdrum_core::stepper::Scheme;
use tubdrum_core::friction::{Contacts, Sliders};
use tubdrum_core::model::MAX_DAMPERS;
use tubdrum_core::Vec6;

/// Largest response scale the nonlinear run's default atol uses, m.
pub const NONLINEAR_SCALE_CAP: f64 = 0.05;

/// The exact model's run ([`Model::Nonlinear`]) from rest at the static equilibrium (plus q₀, q̇₀).
pub(super) fn simulate_nonlinear(
    machine: &Machine,
    profile: &Profile<f64>,
    t_end: f64,
    opts: &Options,
    t_eval: Vec<f64>,
    wc: f64,
    cancel: Cancel<'_>,
) -> Result<Transient> {
    let model = &machine.model;
    tubdrum_core::large_motion::require_large_motion(model)?;
    let friction = model.has_friction();
    let method = match opts.method {
        Method::Auto | Method::Dopri5 => Method::Dopri5,
        Method::Newmark => Method::Newmark,
        Method::GeneralizedAlpha(r) if r.is_finite() && (0.0..=1.0).contains(&r) => Method::GeneralizedAlpha(r),
        Method::GeneralizedAlpha(r) => return Err(Error::argument("rho_inf", format!("must be in [0, 1] (got {r})"))),
        Method::Dop853 => {
            return Err(Error::argument(
                "method",
                "\"dop853\" integrates the linear model; the nonlinear model runs with \"dopri5\" (or \"auto\"), \"newmark\" or \"generalized-alpha\"",
            ))
        }
        Method::Exact => {
            return Err(Error::argument(
                "method",
                "the nonlinear model runs with \"dopri5\" (or \"auto\"), \"newmark\" or \"generalized-alpha\"; \"exact\" is for the linear model",
            ))
        }
    };
    let q_s = model.equilibrium.map(|e| e.pose).unwrap_or_else(Vec6::zeros);
    let k = t_eval.len();
    let mut out_p = vec![0.0; 6 * k];
    let mut out_v = vec![0.0; 6 * k];
    let mut z0 = SVector::<f64, 12>::zeros();
    z0.fixed_rows_mut::<6>(0).copy_from(&(q_s + Vec6::from_row_slice(&opts.q0)));
    z0.fixed_rows_mut::<6>(6).copy_from(&Vec6::from_row_slice(&opts.qdot0));
    let contacts = Contacts::new(model, &q_s);
    let rhs = rhs::NonlinearRhs { model, profile, contacts: model.has_stops().then_some(contacts) };
    let period = 2.0 * std::f64::consts::PI / wc;
    let mut step_used = None;
    let n_d = model.dampers().len();
    let n_st = model.stops().len();
    // each sample's sliders (at the start of the step it lies in: the return mapping from there)
    let mut out_s = vec![0.0; n_d * k];
    let mut emit_fixed = |i: usize, _t: f64, z: &SVector<f64, 12>, sl: &Sliders<f64>| {
        out_p[6 * i..6 * i + 6].copy_from_slice(z.fixed_rows::<6>(0).as_slice());
        out_v[6 * i..6 * i + 6].copy_from_slice(z.fixed_rows::<6>(6).as_slice());
        out_s[n_d * i..n_d * i + n_d].copy_from_slice(&sl[..n_d]);
    };
    let mut impacts = ImpactCounter::new(n_st);
    let stats = match method {
        Method::Newmark | Method::GeneralizedAlpha(_) => {
            let scheme = match method {
                Method::GeneralizedAlpha(r) => Scheme::generalized_alpha(r)?,
                _ => Scheme::newmark_average(),
            };
            // the stuck mounts and closed stops stiffen the machine: resolve their periods too
            let wf = if model.has_friction() || model.has_stops() { contact_speed(machine).max(wc) } else { wc };
            let per_period = if model.has_friction() { FRICTION_STEPS_PER_PERIOD } else { STEPS_PER_PERIOD };
            let h0 = opts.step.unwrap_or(2.0 * std::f64::consts::PI / wf / per_period);
            check_steps(t_end, h0)?;
            step_used = Some(h0.min(t_end));
            let mut stepper = NonlinearStepper::new(model, profile, scheme, h0)?;
            let s = stepper.initial_state(0.0, z0.fixed_rows::<6>(0).into_owned(), z0.fixed_rows::<6>(6).into_owned())?;
            let mut run = NonlinearRun { stepper, s, impacts: &mut impacts };
            fixed_step(&mut run, profile, h0, t_end, &t_eval, &mut emit_fixed, cancel)?
        }
        _ => {
            let control = match opts.step {
                Some(h) => {
                    check_steps(t_end, h)?;
                    step_used = Some(h);
                    dopri::Control::Fixed(h)
                }
                None => {
                    // the linear steady state sets the scale, capped where the linear response of a
                    // lightly damped machine is unbounded (0.05 m: the nonlinear motion is not)
                    let scale = response_scale(machine, profile, wc, opts).min(NONLINEAR_SCALE_CAP);
                    let atol_q = opts.atol.unwrap_or(opts.rtol * scale);
                    dopri::Control::Adaptive { rtol: opts.rtol, atol_q, atol_v: atol_q * wc, h0: period * 1e-3 }
                }
            };
            impacts.sampled = true;
            if friction {
                // the sliders' branches as events on the dense output (transient::hybrid)
                let sys = hybrid::Hybrid::new(model, profile, contacts, &z0);
                let mut emit = |i: usize, t: f64, z: &SVector<f64, 12>| emit_fixed(i, t, z, &sys.sliders());
                dopri::integrate_with_events(&sys, Some(&sys), z0, t_end, profile.times(), &t_eval, control, MAX_STEPS, &mut emit, cancel)?
            } else {
                let mut emit = |i: usize, t: f64, z: &SVector<f64, 12>| emit_fixed(i, t, z, &[0.0; MAX_DAMPERS]);
                dopri::integrate(&rhs, z0, t_end, profile.times(), &t_eval, control, MAX_STEPS, &mut emit, cancel)?
            }
        }
    };
    let (theta, speed, accel) = drum_states(profile, &t_eval);
    let out_q: Vec<f64> = out_p.chunks_exact(6).flat_map(|p| (0..6).map(move |j| p[j] - q_s[j])).collect();
    let qddot = if opts.accelerations {
        let mut a = vec![0.0; 6 * k];
        for i in 0..k {
            let p = Vec6::from_row_slice(&out_p[6 * i..6 * i + 6]);
            let v = Vec6::from_row_slice(&out_v[6 * i..6 * i + 6]);
            a[6 * i..6 * i + 6].copy_from_slice(rhs::SecondOrder::accel(&rhs, t_eval[i], &p, &v).as_slice());
        }
        Some(a)
    } else {
        None
    };
    // support forces: what each element transmits to the cabinet, minus its static share
    let n_sup = model.springs().len() + model.dampers().len();
    let mut support = Vec::with_capacity(k * 3 * n_sup);
    let mut springs = vec![(0.0, tubdrum_core::Vec3::zeros()); model.springs().len()];
    let mut static_springs = springs.clone();
    let mut dampers = vec![tubdrum_core::Vec3::zeros(); model.dampers().len()];
    tubdrum_core::large_motion::spring_forces(model, &q_s, &mut static_springs);
    for i in 0..k {
        let p = Vec6::from_row_slice(&out_p[6 * i..6 * i + 6]);
        let v = Vec6::from_row_slice(&out_v[6 * i..6 * i + 6]);
        tubdrum_core::large_motion::spring_forces(model, &p, &mut springs);
        tubdrum_core::large_motion::damper_forces(model, &p, &v, &mut dampers);
        for ((_, f), (_, f0)) in springs.iter().zip(&static_springs) {
            support.extend_from_slice((f0 - f).as_slice());
        }
        for f in &dampers {
            support.extend_from_slice((-f).as_slice());
        }
    }
    if !out_p.iter().all(|v| v.is_finite()) {
        return Err(Error::Numerical("the nonlinear run became non-finite (gimbal lock or an unstable machine)".into()));
    }
    // friction dampers' and stops' outputs at the samples
    let mut contact = ContactOutputs {
        damper_forces: Vec::with_capacity(k * n_d),
        n_dampers: n_d,
        stop_forces: Vec::with_capacity(k * n_st),
        n_stops: n_st,
        stop_min_gaps: vec![f64::INFINITY; n_st],
        ..Default::default()
    };
    let mut sl = [0.0; MAX_DAMPERS];
    for i in 0..k {
        let p = Vec6::from_row_slice(&out_p[6 * i..6 * i + 6]);
        let v = Vec6::from_row_slice(&out_v[6 * i..6 * i + 6]);
        sl[..n_d].copy_from_slice(&out_s[n_d * i..n_d * i + n_d]);
        let cf = contacts.evaluate(model, &p, &v, &sl);
        contact.damper_forces.extend_from_slice(&cf.damper_forces[..n_d]);
        contact.stop_forces.extend_from_slice(&cf.stop_forces[..n_st]);
        for (g, &gi) in contact.stop_min_gaps.iter_mut().zip(&cf.gaps[..n_st]) {
            *g = g.min(gi);
        }
        if impacts.sampled {
            impacts.record(&cf.stop_forces);
        }
    }
    contact.stop_impacts = impacts.impacts[..n_st].to_vec();
    contact.stop_peak_forces = impacts.peak[..n_st].to_vec();
    Ok(Transient {
        contact,
        model: Model::Nonlinear,
        method,
        pose: out_p,
        t: t_eval,
        q: out_q,
        qdot: out_v,
        qddot,
        theta,
        speed,
        accel,
        support_forces: support,
        n_supports: n_sup,
        step: step_used,
        stats,
        outputs: true,
    })
}


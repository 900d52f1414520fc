//! Self-balancing devices on the host: the `[[balancer]]` scenario tables, the exact model's
//! time integration with the particles' extra degrees of freedom, and the balanced steady state.
//!
//! The equations are the core's ([`tubdrum_core::balancer`]): the state is
//! z = [q (6), q̇ (6), ψ (n), ψ̇ (n)] (m, rad; m/s, rad/s; ψ the particles' angles on the drum,
//! rad), integrated by Dormand–Prince 5(4) with the error control of
//! [`crate::transient::dopri`] (err = √(mean((eᵢ/scᵢ)²)), scᵢ = atolᵢ + rtol·max|zᵢ|, Hairer's PI
//! controller), restarted at the profile's knots, with its dense output at the requested times.
//! atol: q as in the nonlinear run (rtol × the linear response scale, at most 0.05 m), q̇ that
//! times ω_c, ψ rtol·1 rad, ψ̇ rtol·ω_c.
//!
//! The run starts from rest at the static pose *with* the devices: the particles at
//! [`Balancers::rest_angles`] (with gravity gathered at the bottom of each ring, without spread
//! evenly), the tub where the static wrench ([`tubdrum_core::balancer::static_wrench`]) vanishes
//! (Newton from the core's q_s).

use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::machine::Machine;
use crate::scenario::reader::{type_name, Tbl};
use crate::transient::{Method, Model, Options, Stats, Transient, CANCEL_EVERY, MAX_STEPS, NONLINEAR_SCALE_CAP, SAMPLES_PER_PERIOD};
use toml::{Table, Value};
use tubdrum_core::balancer::{acceleration, static_wrench, BalancerKind, BalancerSpec, Balancers, MAX_CHAMBERS, MAX_PARTICLES};
use tubdrum_core::large_motion::Drive;
use tubdrum_core::profile::{Profile, SpeedState};
use tubdrum_core::{Vec3, Vec6};

/// Keys of a `[[balancer]]` table.
pub const BALANCER_KEYS: &[&str] = &[
    "name", "kind", "mass", "radius", "axial", "drag", "count", "ball_diameter", "chambers", "chamber_axial", "segments", "fill",
    "coupling",
];

fn count(r: &Tbl<'_>, key: &str) -> Result<Option<usize>> {
    match r.number_opt(key)? {
        None => Ok(None),
        Some(x) if x.is_finite() && x >= 0.0 && x.fract() == 0.0 && x <= 1e6 => Ok(Some(x as usize)),
        Some(x) => Err(Error::scenario(r.at(key), format!("must be a whole number >= 0 (got {x:?})"))),
    }
}

/// Parses `[[balancer]]` entry `index` (validated by the core when the machine is built).
pub fn parse(t: &Table, index: usize) -> Result<BalancerSpec> {
    let r = Tbl::open(t, format!("balancer[{index}]"), BALANCER_KEYS)?;
    r.string_opt("name")?;
    let kind = match r.string_opt("kind")? {
        Some("ball") => BalancerKind::Ball,
        Some("liquid") => BalancerKind::Liquid,
        Some(other) => return Err(Error::scenario(r.at("kind"), format!("unknown kind {other:?}; allowed: \"ball\" or \"liquid\""))),
        None => return Err(Error::scenario(r.at("kind"), "missing; required: \"ball\" or \"liquid\"")),
    };
    let chamber_axial = match r.get("chamber_axial") {
        None => None,
        Some(Value::Array(a)) if !a.is_empty() && a.len() <= MAX_CHAMBERS => {
            let mut ys = [f64::NAN; MAX_CHAMBERS];
            for (i, v) in a.iter().enumerate() {
                ys[i] = crate::scenario::reader::number(v, &format!("{}[{i}]", r.at("chamber_axial")))?;
            }
            Some((ys, a.len()))
        }
        Some(v) => {
            return Err(Error::scenario(
                r.at("chamber_axial"),
                format!("expected a list of 1 to {MAX_CHAMBERS} axial positions (m), one per chamber, got {}", type_name(v)),
            ))
        }
    };
    let chambers = count(&r, "chambers")?;
    if let (Some((_, n)), Some(c)) = (chamber_axial, chambers) {
        if n != c {
            return Err(Error::scenario(r.at("chamber_axial"), format!("must hold one position per chamber ({c}), got {n}")));
        }
    }
    let chambers = match (chambers, chamber_axial) {
        (None, Some((_, n))) if kind == BalancerKind::Liquid => Some(n),
        (c, _) => c,
    };
    Ok(BalancerSpec {
        kind,
        mass: r.number("mass", "the device's mass (all balls or all the liquid), kg > 0")?,
        radius: r.number("radius", "the race's (ring's) radius R_b, m > 0")?,
        axial: r.number_opt("axial")?,
        drag: r.number("drag", "the drag relative to the drum, N m s/rad >= 0 (balls: per ball; liquid: of all of it)")?,
        count: count(&r, "count")?,
        ball_diameter: r.number_opt("ball_diameter")?,
        chambers,
        chamber_axial: chamber_axial.map(|(ys, _)| ys),
        segments: count(&r, "segments")?,
        fill: r.number_opt("fill")?,
        coupling: r.number_opt("coupling")?,
    })
}

/// The validated devices of `specs` (errors name `balancer[i].field`).
pub fn build(specs: &[BalancerSpec], drum_center_y: f64) -> Result<Balancers<f64>> {
    let mut b = Balancers::new();
    for s in specs {
        b.add(s, drum_center_y)?;
    }
    Ok(b)
}

/// A time history with the devices: the tub's [`Transient`] (model "nonlinear") and the
/// particles' angles.
#[derive(Clone, Debug)]
pub struct BalancedTransient {
    /// The tub's history (pose, q = pose − q_s, supports, …).
    pub transient: Transient,
    /// ψ (k, n): every particle's angle on the drum, rad, measured like an unbalance's phase.
    pub angles: Vec<f64>,
    /// ψ̇ (k, n), rad/s.
    pub rates: Vec<f64>,
    /// n, the number of particles (balls and liquid segments).
    pub n_particles: usize,
    /// The static pose with the devices, m and rad.
    pub static_pose: [f64; 6],
}

/// The right-hand side ż = f(t, z) of the coupled system.
struct System<'a> {
    machine: &'a tubdrum_core::Machine<f64>,
    devices: &'a Balancers<f64>,
    profile: &'a Profile<f64>,
    n: usize,
}

impl System<'_> {
    fn eval(&self, s: &SpeedState<f64>, z: &[f64], out: &mut [f64]) {
        let n = self.n;
        let q = Vec6::from_column_slice(&z[0..6]);
        let v = Vec6::from_column_slice(&z[6..12]);
        let drive = Drive { theta: s.theta, omega: s.omega, omegadot: s.omegadot };
        let mut pdd = [0.0; MAX_PARTICLES];
        let a = acceleration(self.machine, self.devices, &q, &v, &z[12..12 + n], &z[12 + n..12 + 2 * n], &drive, &mut pdd);
        out[0..6].copy_from_slice(&z[6..12]);
        out[12..12 + n].copy_from_slice(&z[12 + n..12 + 2 * n]);
        match a {
            Ok(a) => {
                out[6..12].copy_from_slice(a.as_slice());
                out[12 + n..12 + 2 * n].copy_from_slice(&pdd[..n]);
            }
            Err(_) => out[6..].iter_mut().for_each(|x| *x = f64::NAN),
        }
    }
}

/// The static pose with the devices held at `psi` (drum at θ = 0): Newton on the static wrench
/// from `q0`, finite-difference Jacobian (steps 1e-7 m / rad), to |Δq| < 1e-13.
pub fn static_pose(machine: &tubdrum_core::Machine<f64>, devices: &Balancers<f64>, psi: &[f64], q0: Vec6<f64>) -> Result<Vec6<f64>> {
    if !(machine.gravity > 0.0) || devices.is_empty() {
        return Ok(q0);
    }
    let mut q = q0;
    for _ in 0..30 {
        let f = static_wrench(machine, devices, &q, psi, 0.0);
        let mut jac = nalgebra::Matrix6::<f64>::zeros();
        for j in 0..6 {
            let mut qp = q;
            qp[j] += 1e-7;
            let fp = static_wrench(machine, devices, &qp, psi, 0.0);
            jac.set_column(j, &((fp - f) / 1e-7));
        }
        let dq = jac.lu().solve(&(-f)).ok_or_else(|| Error::Numerical("static pose with the balancers: singular stiffness".into()))?;
        q += dq;
        if dq.amax() < 1e-13 {
            return Ok(q);
        }
    }
    Err(Error::Numerical("static pose with the balancers: Newton did not converge in 30 iterations".into()))
}

/// Simulates the machine with its devices from rest at the static pose (plus `opts.q0`,
/// `opts.qdot0`) to `t_end` under `profile`, in the exact model (`opts.model` must not be
/// linear; the method must be dopri5 or auto). `psi0`: the particles' initial angles (rad on the
/// drum; default [`Balancers::rest_angles`]).
pub fn simulate(
    machine: &Machine,
    profile: &Profile<f64>,
    t_end: f64,
    opts: &Options,
    psi0: Option<&[f64]>,
    cancel: Cancel<'_>,
) -> Result<BalancedTransient> {
    let model = &machine.model;
    let devices = machine.balancers()?;
    if opts.model == Model::Linear && !devices.is_empty() {
        return Err(Error::argument("model", "a machine with [[balancer]] devices runs in the nonlinear model (\"nonlinear\" or \"auto\")"));
    }
    if !matches!(opts.method, Method::Auto | Method::Dopri5) {
        return Err(Error::argument("method", format!("balancers run with \"dopri5\" (or \"auto\"), not {:?}", opts.method.name())));
    }
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(Error::argument("t_end", format!("must be a finite number > 0 s (got {t_end:?})")));
    }
    if !(opts.rtol.is_finite() && opts.rtol >= 1e-14 && opts.rtol < 1.0) {
        return Err(Error::argument("rtol", format!("must be in [1e-14, 1) (got {:?})", opts.rtol)));
    }
    tubdrum_core::large_motion::require_large_motion(model)?;
    if model.has_friction() || model.has_stops() {
        return Err(Error::argument(
            "model",
            "a machine with [[balancer]] devices runs without friction dampers and [[stop]] entries (the balanced run does not model them yet)",
        ));
    }
    let n = devices.n_particles();
    let mut psi = [0.0; MAX_PARTICLES];
    match psi0 {
        Some(p) => {
            if p.len() != n || p.iter().any(|x| !x.is_finite()) {
                return Err(Error::argument("balancer_angles0", format!("must be {n} finite angles, rad (got {} values)", p.len())));
            }
            psi[..n].copy_from_slice(p);
        }
        None => devices.rest_angles(model.gravity > 0.0, &mut psi),
    }
    let core_qs = model.equilibrium.map(|e| e.pose).unwrap_or_else(Vec6::zeros);
    let q_s = static_pose(model, &devices, &psi[..n], core_qs)?;
    let wc = crate::transient::characteristic_speed(machine, profile)?;
    let t_eval: Vec<f64> = match &opts.t_eval {
        Some(te) => {
            for (i, &t) in te.iter().enumerate() {
                if !(t.is_finite() && (0.0..=t_end).contains(&t)) || (i > 0 && t < te[i - 1]) {
                    return Err(Error::argument("t_eval", format!("t_eval[{i}] = {t} must be sorted, finite and in [0, t_end]")));
                }
            }
            te.clone()
        }
        None => {
            let dt = 2.0 * std::f64::consts::PI / wc / SAMPLES_PER_PERIOD;
            let k = ((t_end / dt).ceil() + 1.0).min(5.0e7) as usize;
            (0..k).map(|i| (t_end * i as f64 / (k - 1) as f64).min(t_end)).collect()
        }
    };
    let dim = 12 + 2 * n;
    let mut z0 = vec![0.0; dim];
    for j in 0..6 {
        z0[j] = q_s[j] + opts.q0[j];
        z0[6 + j] = opts.qdot0[j];
    }
    z0[12..12 + n].copy_from_slice(&psi[..n]);
    let sys = System { machine: model, devices: &devices, profile, n };
    let scale = response_scale(machine, profile).min(NONLINEAR_SCALE_CAP);
    let atol_q = opts.atol.unwrap_or(opts.rtol * scale);
    let mut atol = vec![atol_q; dim];
    for (i, a) in atol.iter_mut().enumerate() {
        *a = match i {
            0..=5 => atol_q,
            6..=11 => atol_q * wc,
            i if i < 12 + n => opts.rtol,
            _ => opts.rtol * wc,
        };
    }
    let k = t_eval.len();
    let mut out = vec![0.0; k * dim];
    let period = 2.0 * std::f64::consts::PI / wc;
    let stats = integrate(&sys, &z0, t_end, &t_eval, opts.rtol, &atol, opts.step, period * 1e-3, &mut out, cancel)?;
    if !out.iter().all(|v| v.is_finite()) {
        return Err(Error::Numerical("the run with balancers became non-finite (gimbal lock or an unstable machine)".into()));
    }
    // --- outputs
    let mut pose = Vec::with_capacity(6 * k);
    let mut q = Vec::with_capacity(6 * k);
    let mut qdot = Vec::with_capacity(6 * k);
    let mut angles = Vec::with_capacity(n * k);
    let mut rates = Vec::with_capacity(n * k);
    let (mut theta, mut speed, mut accel) = (Vec::with_capacity(k), Vec::with_capacity(k), Vec::with_capacity(k));
    for (i, z) in out.chunks_exact(dim).enumerate() {
        pose.extend_from_slice(&z[0..6]);
        q.extend((0..6).map(|j| z[j] - q_s[j]));
        qdot.extend_from_slice(&z[6..12]);
        angles.extend_from_slice(&z[12..12 + n]);
        rates.extend_from_slice(&z[12 + n..12 + 2 * n]);
        let s = profile.state(t_eval[i]);
        theta.push(s.theta);
        speed.push(s.omega);
        accel.push(s.omegadot);
    }
    let qddot = if opts.accelerations {
        let mut a = vec![0.0; 6 * k];
        let mut d = vec![0.0; dim];
        for (i, z) in out.chunks_exact(dim).enumerate() {
            sys.eval(&profile.state(t_eval[i]), z, &mut d);
            a[6 * i..6 * i + 6].copy_from_slice(&d[6..12]);
        }
        Some(a)
    } else {
        None
    };
    let n_sup = model.springs().len() + model.dampers().len();
    let mut support = Vec::with_capacity(k * 3 * n_sup);
    let mut springs = vec![(0.0, Vec3::zeros()); model.springs().len()];
    let mut static_springs = springs.clone();
    let mut dampers = vec![Vec3::zeros(); model.dampers().len()];
    tubdrum_core::large_motion::spring_forces(model, &q_s, &mut static_springs);
    for z in out.chunks_exact(dim) {
        let p = Vec6::from_column_slice(&z[0..6]);
        let v = Vec6::from_column_slice(&z[6..12]);
        tubdrum_core::large_motion::spring_forces(model, &p, &mut springs);
        tubdrum_core::large_motion::damper_forces(model, &p, &v, &mut dampers);
        for ((_, f), (_, f0)) in springs.iter().zip(&static_springs) {
            support.extend_from_slice((f0 - f).as_slice());
        }
        for f in &dampers {
            support.extend_from_slice((-f).as_slice());
        }
    }
    Ok(BalancedTransient {
        transient: Transient {
            model: Model::Nonlinear,
            method: Method::Dopri5,
            pose,
            t: t_eval,
            q,
            qdot,
            qddot,
            theta,
            speed,
            accel,
            support_forces: support,
            n_supports: n_sup,
            step: opts.step,
            stats,
            contact: Default::default(),
            outputs: true,
        },
        angles,
        rates,
        n_particles: n,
        static_pose: [q_s[0], q_s[1], q_s[2], q_s[3], q_s[4], q_s[5]],
    })
}

/// The largest linear steady-state amplitude over 65 speeds from 0 to ω_max (m, rad): the scale
/// of the default atol (1e-3 when it cannot be formed).
fn response_scale(machine: &Machine, profile: &Profile<f64>) -> f64 {
    let wmax = profile.max_speed();
    let sys = tubdrum_core::harmonic::HarmonicSystem::new(&machine.model);
    let mut s: f64 = 0.0;
    for i in 0..=64 {
        if let Ok(x) = sys.response(wmax * i as f64 / 64.0) {
            s = s.max(x.iter().fold(0.0f64, |a, c| a.max(c.norm())));
        }
    }
    if s > 0.0 && s.is_finite() {
        s
    } else {
        1e-3
    }
}

// Dormand–Prince 5(4) tableau (the same as crate::transient::dopri).
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
const E: [f64; 7] = [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

/// Dormand–Prince 5(4) on ż = f(t, z) of any dimension, adaptive (or fixed `step`), restarted at
/// the profile's knots; writes z at every `t_eval` into `out` (row-major, k × dim).
#[allow(clippy::too_many_arguments)]
fn integrate(
    sys: &System<'_>,
    z0: &[f64],
    t_end: f64,
    t_eval: &[f64],
    rtol: f64,
    atol: &[f64],
    fixed: Option<f64>,
    h0: f64,
    out: &mut [f64],
    cancel: Cancel<'_>,
) -> Result<Stats> {
    let dim = z0.len();
    let mut stats = Stats::default();
    let mut next = 0usize;
    while next < t_eval.len() && t_eval[next] <= 0.0 {
        out[next * dim..(next + 1) * dim].copy_from_slice(z0);
        next += 1;
    }
    let mut ends: Vec<f64> = sys.profile.times().iter().copied().filter(|&b| b > 0.0 && b < t_end).collect();
    ends.push(t_end);
    let mut t = 0.0;
    let mut z = z0.to_vec();
    let mut k: Vec<Vec<f64>> = vec![vec![0.0; dim]; 7];
    let mut tmp = vec![0.0; dim];
    let mut z1 = vec![0.0; dim];
    let mut h = fixed.unwrap_or(h0);
    let mut facold: f64 = 1e-4;
    for &tb in &ends {
        sys.eval(&sys.profile.state(t), &z, &mut k[0]);
        stats.n_rhs += 1;
        let mut last = false;
        while !last {
            if (stats.n_steps + stats.n_rejected) % CANCEL_EVERY == 0 {
                cancel.check()?;
            }
            if stats.n_steps + stats.n_rejected >= MAX_STEPS {
                return Err(Error::Resource(format!("the run with balancers needed more than {MAX_STEPS} steps before t = {t:.6} s")));
            }
            let mut hs = h;
            if t + hs >= tb - 1e-14 * tb.abs().max(1.0) {
                hs = tb - t;
                last = true;
            }
            for s in 1..7 {
                for i in 0..dim {
                    let mut acc = 0.0;
                    for (j, kj) in k.iter().enumerate().take(s) {
                        acc += A[s][j] * kj[i];
                    }
                    tmp[i] = z[i] + hs * acc;
                }
                let ts = if s >= 5 && last { tb } else { t + C[s] * hs };
                sys.eval(&sys.profile.state_left(ts), &tmp, &mut k[s]);
                if s == 6 {
                    z1.copy_from_slice(&tmp);
                }
            }
            // stage 7 is f at z1 (FSAL): computed above with the A[6] weights
            stats.n_rhs += 6;
            let t1 = if last { tb } else { t + hs };
            let accept = match fixed {
                Some(_) => true,
                None => {
                    let mut s2 = 0.0;
                    for i in 0..dim {
                        let mut e = 0.0;
                        for (j, kj) in k.iter().enumerate() {
                            e += E[j] * kj[i];
                        }
                        let sc = atol[i] + rtol * z[i].abs().max(z1[i].abs());
                        let r = e * hs / sc;
                        s2 += r * r;
                    }
                    let err = (s2 / dim as f64).sqrt();
                    if !err.is_finite() {
                        return Err(Error::Numerical(format!("the run with balancers became non-finite near t = {t:.6} s")));
                    }
                    let fac11 = err.powf(0.17);
                    if err <= 1.0 {
                        let fac = (fac11 / facold.powf(0.04) / 0.9).clamp(0.1, 5.0);
                        facold = err.max(1e-4);
                        h = hs / fac;
                        true
                    } else {
                        h = hs / (fac11 / 0.9).min(5.0);
                        last = false;
                        false
                    }
                }
            };
            if !accept {
                stats.n_rejected += 1;
                continue;
            }
            stats.n_steps += 1;
            while next < t_eval.len() && t_eval[next] <= t1 {
                let te = t_eval[next];
                let th = ((te - t) / hs).clamp(0.0, 1.0);
                let th1 = 1.0 - th;
                let row = &mut out[next * dim..(next + 1) * dim];
                for i in 0..dim {
                    if te == t1 {
                        row[i] = z1[i];
                        continue;
                    }
                    let ydiff = z1[i] - z[i];
                    let bspl = k[0][i] * hs - ydiff;
                    let r4 = ydiff - k[6][i] * hs - bspl;
                    let mut r5 = 0.0;
                    for (j, kj) in k.iter().enumerate() {
                        r5 += D[j] * kj[i];
                    }
                    row[i] = z[i] + (ydiff + (bspl + (r4 + r5 * hs * th1) * th) * th1) * th;
                }
                next += 1;
            }
            t = t1;
            z.copy_from_slice(&z1);
            k.swap(0, 6);
            if let Some(hf) = fixed {
                h = hf;
            }
        }
    }
    while next < t_eval.len() {
        out[next * dim..(next + 1) * dim].copy_from_slice(&z);
        next += 1;
    }
    Ok(stats)
}

/// The balanced steady state at a constant speed and its stability ([`balanced_state`]).
#[derive(Clone, Debug)]
pub struct BalancedState {
    /// ω, rad/s.
    pub speed: f64,
    /// z = [q (pose), q̇, ψ, ψ̇] on the periodic orbit at θ = 0 (multiples of 2π), SI.
    pub state: Vec<f64>,
    /// ψ of every particle on the orbit at θ = 0, rad on the drum.
    pub angles: Vec<f64>,
    /// The Floquet multipliers of the orbit (eigenvalues of the one-revolution monodromy matrix),
    /// as (re, im), largest modulus first.
    pub multipliers: Vec<(f64, f64)>,
    /// The largest |multiplier|: the orbit is stable when below 1.
    pub spectral_radius: f64,
    /// Shooting iterations used.
    pub iterations: usize,
    /// |z(T) − z(0)| at the end (max norm, SI).
    pub residual: f64,
}

/// The closed-form balanced angles of a single two-ball device: its resultant cancels the static
/// resultant W = Σ Uₖ·e^{iφₖ} of the unbalances, ψ = arg(−W) ± arccos(|W|/(2·m_b·R_b)) (rad).
/// Errors when the machine has another device set or the balls are too light (|W| > 2·m_b·R_b).
pub fn balanced_angles(machine: &Machine) -> Result<Vec<f64>> {
    let b = machine.balancers()?;
    let rings = b.rings();
    if !(b.len() == 1 && rings.len() == 1 && rings[0].n == 2) {
        return Err(Error::argument(
            "machine",
            "the direct balanced state is implemented for one ball balancer with two balls (other devices: run to steady state with simulate)",
        ));
    }
    let (mut wr, mut wi) = (0.0, 0.0);
    for u in machine.model.unbalances() {
        wr += u.amount * u.phase.cos();
        wi += u.amount * u.phase.sin();
    }
    let w = wr.hypot(wi);
    let cap = 2.0 * rings[0].mass * rings[0].radius;
    if w > cap {
        return Err(Error::argument("machine", format!("the balls' capacity 2·m_b·R_b = {cap:.4} kg m is below the unbalance {w:.4} kg m: no balanced state")));
    }
    let base = (-wi).atan2(-wr);
    let a = (w / cap).acos();
    Ok(vec![base - a, base + a])
}

/// The balanced periodic orbit at constant speed ω (rad/s) by shooting: Newton on
/// z(T) − z(0) = 0 over one revolution T = 2π/ω, with the monodromy matrix Φ = ∂z(T)/∂z(0) by
/// central differences (steps 1e-7 of each state's scale) and the one-revolution runs at rtol
/// 1e-11; the start is the closed-form [`balanced_angles`] with the tub at the static pose (an exact
/// equilibrium without gravity when the race is in the unbalance's plane). Φ's eigenvalues are the
/// Floquet multipliers: the balanced state is stable when all lie inside the unit circle.
pub fn balanced_state(machine: &Machine, speed: f64) -> Result<BalancedState> {
    if !(speed.is_finite() && speed > 0.0 && speed <= tubdrum_core::error::MAX_SPEED) {
        return Err(Error::argument("speed", format!("must be a finite speed in (0, 1e4] rad/s (got {speed:?})")));
    }
    tubdrum_core::large_motion::require_large_motion(&machine.model)?;
    let devices = machine.balancers()?;
    let psi = balanced_angles(machine)?;
    let n = devices.n_particles();
    let model = &machine.model;
    let core_qs = model.equilibrium.map(|e| e.pose).unwrap_or_else(Vec6::zeros);
    let q_s = static_pose(model, &devices, &psi, core_qs)?;
    let dim = 12 + 2 * n;
    let mut z = vec![0.0; dim];
    z[..6].copy_from_slice(q_s.as_slice());
    z[12..12 + n].copy_from_slice(&psi);
    let profile = Profile::table(&[(0.0, speed)], tubdrum_core::profile::Interpolation::Linear)?;
    let sys = System { machine: model, devices: &devices, profile: &profile, n };
    let period = 2.0 * std::f64::consts::PI / speed;
    let scale: Vec<f64> = (0..dim)
        .map(|i| match i {
            0..=5 => 1e-3,
            6..=11 => 1e-3 * speed,
            i if i < 12 + n => 1.0,
            _ => speed,
        })
        .collect();
    let atol: Vec<f64> = scale.iter().map(|s| s * 1e-13).collect();
    let flow = |z0: &[f64]| -> Result<Vec<f64>> {
        let mut out = vec![0.0; dim];
        integrate(&sys, z0, period, &[period], 1e-11, &atol, None, period * 1e-3, &mut out, Cancel::NEVER)?;
        Ok(out)
    };
    let monodromy = |z0: &[f64]| -> Result<nalgebra::DMatrix<f64>> {
        let mut phi = nalgebra::DMatrix::<f64>::zeros(dim, dim);
        for j in 0..dim {
            let h = 1e-7 * scale[j];
            let (mut zp, mut zm) = (z0.to_vec(), z0.to_vec());
            zp[j] += h;
            zm[j] -= h;
            let (fp, fm) = (flow(&zp)?, flow(&zm)?);
            for i in 0..dim {
                phi[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        Ok(phi)
    };
    let mut iterations = 0;
    let mut residual;
    loop {
        let zt = flow(&z)?;
        let r: Vec<f64> = zt.iter().zip(&z).map(|(a, b)| a - b).collect();
        residual = r.iter().zip(&scale).fold(0.0f64, |a, (x, s)| a.max((x / s).abs()));
        if residual < 1e-9 || iterations >= 12 {
            break;
        }
        let phi = monodromy(&z)?;
        let jac = phi - nalgebra::DMatrix::<f64>::identity(dim, dim);
        let dz = jac.lu().solve(&nalgebra::DVector::from_vec(r.iter().map(|x| -x).collect())).ok_or_else(|| {
            Error::Numerical("balanced state: the monodromy matrix has a multiplier at 1 (a neutral direction)".into())
        })?;
        for i in 0..dim {
            z[i] += dz[i];
        }
        iterations += 1;
    }
    if residual >= 1e-6 {
        return Err(Error::Numerical(format!("balanced state at {speed} rad/s: shooting did not converge (residual {residual:e})")));
    }
    let phi = monodromy(&z)?;
    let mut mult: Vec<(f64, f64)> = phi.complex_eigenvalues().iter().map(|c| (c.re, c.im)).collect();
    mult.sort_by(|a, b| b.0.hypot(b.1).total_cmp(&a.0.hypot(a.1)));
    let spectral_radius = mult.first().map_or(0.0, |m| m.0.hypot(m.1));
    let residual = z.iter().zip(flow(&z)?).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    Ok(BalancedState { speed, angles: z[12..12 + n].to_vec(), state: z, multipliers: mult, spectral_radius, iterations, residual })
}

/// The lowest speed in [lo, hi] (rad/s) above which the balanced state is stable (spectral radius
/// < 1), by a scan of `n_scan` speeds and bisection to 1e-4 relative; `None` when it is stable
/// nowhere on the scan.
pub fn stability_boundary(machine: &Machine, lo: f64, hi: f64, n_scan: usize) -> Result<Option<f64>> {
    if !(lo > 0.0 && hi > lo && n_scan >= 2) {
        return Err(Error::argument("speeds", format!("need 0 < lo < hi and at least 2 scan speeds (got {lo}, {hi}, {n_scan})")));
    }
    // a speed where no balanced orbit is found (shooting fails: with gravity at low speed the balls
    // cannot hold it) counts as unstable; argument errors still propagate
    let stable = |w: f64| -> Result<bool> {
        match balanced_state(machine, w) {
            Ok(s) => Ok(s.spectral_radius < 1.0),
            Err(Error::Numerical(_)) => Ok(false),
            Err(e) => Err(e),
        }
    };
    let speeds: Vec<f64> = (0..n_scan).map(|i| lo * (hi / lo).powf(i as f64 / (n_scan - 1) as f64)).collect();
    let flags: Vec<bool> = speeds.iter().map(|&w| stable(w)).collect::<Result<_>>()?;
    // the last unstable → stable transition from which every higher scan speed is stable
    let Some(first_stable) = (0..n_scan).rev().take_while(|&i| flags[i]).last() else { return Ok(None) };
    if first_stable == 0 {
        return Ok(Some(lo));
    }
    let (mut a, mut b) = (speeds[first_stable - 1], speeds[first_stable]);
    while (b - a) > 1e-4 * b {
        let mid = 0.5 * (a + b);
        if stable(mid)? {
            b = mid;
        } else {
            a = mid;
        }
    }
    Ok(Some(b))
}

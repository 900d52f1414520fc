//! Safe spin-speed limit for a given (estimated) unbalance (docs/theory.md, "Steady state", "Outputs at
//! a point r", "Support force").
//!
//! For an unbalance with forcing shape F₁ = F/ω² (kg·m, kg·m²; e.g.
//! [`UnbalanceEstimate::forcing_shape`](super::estimate::UnbalanceEstimate::forcing_shape)) the
//! steady state at ω is X(ω) = Z(ω)⁻¹·ω²·F₁, and along a scan of speeds ωᵢ = i·ω_top/n,
//! i = 1 … n:
//!
//! - excursion e(ω) = max_θ |Re(T(r)·X·e^{iθ})| = √((‖u‖² + |uᵀu|)/2), u = T(r)·X (m): the
//!   semi-major axis of the point's orbit ([`super::orbit_peak`]);
//! - transmitted force f(ω) = the semi-major axis of the resultant Σᵢ (Kᵢ + iω·Hᵢ)·T(rᵢ)·X of all
//!   springs and dampers (N): what the cabinet and floor feel.
//!
//! A top speed ω_top is allowed when
//! - at the top (the dwell, a steady state): e(ω_top) ≤ clearance and f(ω_top) ≤ force limit;
//! - through the resonance passage of the ramp 0 → ω_top: e(ω) ≤ clearance and f(ω) ≤ force
//!   limit for every ω < ω_top, and at each local maximum (a resonance peak, refined between grid
//!   points by golden-section search so a narrow peak is not stepped over)
//!   margin·e ≤ clearance and margin·f ≤ force limit.
//!
//! Passage margin: the response on a ramp through a resonance stays below the steady-state peak
//! (the lag of a finite run-up lowers and delays the peak), except for the free vibration the
//! passage leaves behind, the ω̇ terms of the forcing and the drive reaction −J_p·ω̇ on β
//! (docs/theory.md, "Equations of motion"). On the reference machine the time model's peak over the steady-state
//! peak is 0.70–1.07 for run-ups to 1200 rpm lasting 10–80 s (ω̇ ≤ 12.6 rad/s²), so the default
//! margin 1.1 covers those (`rust/tubdrum-core/tests/firmware_limit.rs` checks it). Faster ramps
//! are not covered: a 5 s run-up gives 1.17 and a 2 s one 2.5 (the drive reaction J_p·ω̇ rolls
//! the tub); for those, or for a tighter answer, run [`super::twin::ramp_peak`] on the planned
//! ramp.
//!
//! The allowed top speed is the highest grid speed below the first violation. Advice:
//! [`Advice::Proceed`] when it is the requested top speed, [`Advice::ReducedSpeed`] when it is
//! lower but still at least `useful_speed`, [`Advice::Redistribute`] below that (stop, tumble the
//! load to redistribute it, and measure again).

use super::{arg, finite_arg, non_negative_arg, orbit_peak, point_amplitude, positive_arg, to_f64};
use crate::error::{ErrorKind, Result};
use crate::harmonic::HarmonicSystem;
use crate::{c, Complex, CVec3, CVec6, Machine, Real, Vec3};

/// Default passage margin (module docs).
pub const PASSAGE_MARGIN: f64 = 1.1;

/// Golden-section iterations refining a peak between two grid intervals (0.618³⁰ ≈ 5e-7 of the
/// bracket: the peak value to far below f32 resolution).
const GOLDEN_ITERATIONS: usize = 30;

/// What the limit is asked to respect.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitSpec<T: Real> {
    /// The tub point r whose excursion is limited, m (e.g. the front edge top).
    pub point: Vec3<T>,
    /// Largest allowed excursion of r from rest, m (0-to-peak, > 0).
    pub clearance: T,
    /// Largest allowed resultant support force, N (> 0; `inf` for none).
    pub force_limit: T,
    /// The requested top speed, rad/s (> 0).
    pub top_speed: T,
    /// Lowest top speed worth spinning to, rad/s (≥ 0); below it the advice is to redistribute.
    pub useful_speed: T,
    /// Grid speeds in the scan, n ≥ 2.
    pub n_speeds: usize,
    /// Passage margin ≥ 1 (default [`PASSAGE_MARGIN`]).
    pub passage_margin: T,
}

impl<T: Real> LimitSpec<T> {
    /// A spec with the default margin and 400 grid speeds.
    pub fn new(point: [T; 3], clearance: T, force_limit: T, top_speed: T, useful_speed: T) -> Self {
        LimitSpec {
            point: Vec3::new(point[0], point[1], point[2]),
            clearance,
            force_limit,
            top_speed,
            useful_speed,
            n_speeds: 400,
            passage_margin: c(PASSAGE_MARGIN),
        }
    }
}

/// What to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Advice {
    /// Spin to the requested top speed.
    Proceed,
    /// Spin, but only to the allowed top speed.
    ReducedSpeed,
    /// No useful top speed is allowed: redistribute the load and measure again.
    Redistribute,
}

/// Which constraint set the limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Constraint {
    /// Nothing: the requested top speed is allowed.
    None,
    /// The excursion at the top speed (dwell).
    ExcursionAtTop,
    /// The excursion in the resonance passage.
    ExcursionInPassage,
    /// The transmitted force at the top speed.
    ForceAtTop,
    /// The transmitted force in the passage.
    ForceInPassage,
}

/// The result of [`safe_top_speed`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedLimit<T> {
    /// Allowed top speed, rad/s (0 when even the lowest grid speed is not allowed).
    pub top_speed: T,
    /// What to do.
    pub advice: Advice,
    /// What limited the speed.
    pub limited_by: Constraint,
    /// Speed of the first violation, rad/s (NaN when none).
    pub violation_speed: T,
    /// Largest steady-state excursion at speeds up to the allowed top, m, and where, rad/s.
    pub passage_peak: (T, T),
    /// Largest steady-state resultant support force up to the allowed top, N, and where, rad/s.
    pub passage_force: (T, T),
    /// Excursion at the allowed top speed, m.
    pub excursion_at_top: T,
    /// Resultant support force at the allowed top speed, N.
    pub force_at_top: T,
}

/// Steady-state excursion (m) of `point` and resultant support force (N) at speed ω (rad/s)
/// for the forcing shape F₁ (module docs).
pub fn steady_excursion_and_force<T: Real>(
    machine: &Machine<T>,
    sys: &HarmonicSystem<T>,
    shape: &CVec6<T>,
    point: &Vec3<T>,
    omega: T,
) -> Result<(T, T)> {
    if omega == T::zero() {
        return Ok((T::zero(), T::zero()));
    }
    let x = sys.response_to(omega, &(*shape * Complex::new(omega * omega, T::zero())))?;
    let e = orbit_peak(&point_amplitude(point, &x));
    let mut f = CVec3::from_element(Complex::new(T::zero(), T::zero()));
    for el in machine.springs() {
        f += Machine::element_force_amplitude(el, false, omega, &x);
    }
    for el in machine.dampers() {
        f += Machine::element_force_amplitude(el, true, omega, &x);
    }
    Ok((e, orbit_peak(&f)))
}

/// The highest safe top speed for the forcing shape `shape` on `machine` (module docs).
///
/// Errors: `clearance`, `force_limit` (NaN or ≤ 0; `inf` allowed), `top_speed` NonFinite /
/// NonPositive; `useful_speed` NonFinite / Negative; `n_speeds` OutOfRange (< 2);
/// `passage_margin` NonFinite or OutOfRange (< 1); `point`, `forcing_shape` NonFinite; the
/// steady-state solver's `Singular` when a grid speed hits an undamped resonance exactly.
pub fn safe_top_speed<T: Real>(machine: &Machine<T>, shape: &CVec6<T>, spec: &LimitSpec<T>) -> Result<SpeedLimit<T>> {
    positive_arg("clearance", spec.clearance)?;
    match spec.force_limit.partial_cmp(&T::zero()) {
        None => return Err(arg("force_limit", ErrorKind::NonFinite, f64::NAN)),
        Some(core::cmp::Ordering::Greater) => {}
        Some(_) => return Err(arg("force_limit", ErrorKind::NonPositive, to_f64(spec.force_limit))),
    }
    positive_arg("top_speed", spec.top_speed)?;
    non_negative_arg("useful_speed", spec.useful_speed)?;
    if spec.n_speeds < 2 {
        return Err(arg("n_speeds", ErrorKind::OutOfRange, spec.n_speeds as f64));
    }
    finite_arg("passage_margin", spec.passage_margin)?;
    if !(spec.passage_margin >= T::one()) {
        return Err(arg("passage_margin", ErrorKind::OutOfRange, to_f64(spec.passage_margin)));
    }
    super::check_finite_vec("point", &spec.point)?;
    for v in shape.iter() {
        finite_arg("forcing_shape", v.re)?;
        finite_arg("forcing_shape", v.im)?;
    }

    let sys = HarmonicSystem::new(machine);
    let eval = |w: T| steady_excursion_and_force(machine, &sys, shape, &spec.point, w);
    let n = spec.n_speeds;
    let dw = spec.top_speed / c::<T>(n as f64);
    let margin = spec.passage_margin;
    let z = T::zero();
    let mut peak = (z, z);
    let mut fpeak = (z, z);
    let mut allowed = z;
    let mut at_top = (z, z);
    let mut limited_by = Constraint::None;
    let mut violation: T = c(f64::NAN);
    // the last two grid points (speed, excursion, force); ω = 0 is at rest
    let mut p2 = (z, z, z);
    let mut p1 = (z, z, z);
    'scan: for i in 1..=n {
        let w = if i == n { spec.top_speed } else { dw * c::<T>(i as f64) };
        let (e, f) = eval(w)?;
        // Local maxima at the previous grid point, refined in [ω₂, ω]: the resonance peaks of
        // the passage, which get the margin. (value, speed, limit, which constraint)
        let mut peaks = [(z, z, z, Constraint::None); 2];
        if i >= 2 && p1.1 >= p2.1 && p1.1 >= e {
            let (v, at) = golden_max(|s| eval(s).map(|v| v.0), p2.0, w, (p1.0, p1.1))?;
            peaks[0] = (v, at, spec.clearance, Constraint::ExcursionInPassage);
        }
        if i >= 2 && p1.2 >= p2.2 && p1.2 >= f {
            let (v, at) = golden_max(|s| eval(s).map(|v| v.1), p2.0, w, (p1.0, p1.2))?;
            peaks[1] = (v, at, spec.force_limit, Constraint::ForceInPassage);
        }
        for &(v, at, lim, what) in peaks.iter() {
            if what != Constraint::None && v * margin > lim {
                limited_by = what;
                violation = at;
                // a peak below ω₁ is in the passage to ω₁ as well: then ω₂ is the last safe top
                if at < p1.0 {
                    allowed = p2.0;
                    at_top = (p2.1, p2.2);
                }
                break 'scan;
            }
        }
        // the dwell at ω, without margin
        if e > spec.clearance || f > spec.force_limit {
            limited_by = if e > spec.clearance { Constraint::ExcursionAtTop } else { Constraint::ForceAtTop };
            violation = w;
            break;
        }
        for &(v, at, _, what) in peaks.iter() {
            match what {
                Constraint::ExcursionInPassage if v > peak.0 => peak = (v, at),
                Constraint::ForceInPassage if v > fpeak.0 => fpeak = (v, at),
                _ => {}
            }
        }
        if e > peak.0 {
            peak = (e, w);
        }
        if f > fpeak.0 {
            fpeak = (f, w);
        }
        allowed = w;
        at_top = (e, f);
        p2 = p1;
        p1 = (w, e, f);
    }
    let advice = if limited_by == Constraint::None {
        Advice::Proceed
    } else if allowed >= spec.useful_speed && allowed > z {
        Advice::ReducedSpeed
    } else {
        Advice::Redistribute
    };
    Ok(SpeedLimit {
        top_speed: allowed,
        advice,
        limited_by,
        violation_speed: violation,
        passage_peak: peak,
        passage_force: fpeak,
        excursion_at_top: at_top.0,
        force_at_top: at_top.1,
    })
}

/// Golden-section search for the maximum of g on [a, b] given an interior point (m, g(m)).
/// Returns (max value, where).
fn golden_max<T: Real, G: Fn(T) -> Result<T>>(g: G, a: T, b: T, inner: (T, T)) -> Result<(T, T)> {
    let r: T = c(0.618_033_988_749_894_9);
    let (mut lo, mut hi) = (a, b);
    let mut best = (inner.1, inner.0);
    let mut x1 = hi - (hi - lo) * r;
    let mut x2 = lo + (hi - lo) * r;
    let mut g1 = g(x1)?;
    let mut g2 = g(x2)?;
    for _ in 0..GOLDEN_ITERATIONS {
        if g1 > best.0 {
            best = (g1, x1);
        }
        if g2 > best.0 {
            best = (g2, x2);
        }
        if g1 >= g2 {
            hi = x2;
            x2 = x1;
            g2 = g1;
            x1 = hi - (hi - lo) * r;
            g1 = g(x1)?;
        } else {
            lo = x1;
            x1 = x2;
            g1 = g2;
            x2 = lo + (hi - lo) * r;
            g2 = g(x2)?;
        }
    }
    Ok(best)
}

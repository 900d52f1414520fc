//! Time integration: speed profiles, integrators, run-ups.
//!
//! Solves the theory manual's equations of motion from a given initial state (default: rest) under a speed
//! profile ω(t) ([`tubdrum_core::profile::Profile`], θ(t) = ∫₀ᵗ ω dt in closed form):
//!
//! M q̈ + (G(ω(t)) + D) q̇ + (A + ω̇(t)·K_ω̇) q = Q(t),  Q(t) = `forcing(θ(t), ω(t), ω̇(t))`
//!
//! Methods ([`Method`]):
//! - `Exact` (constant speed only): steady state + homogeneous transient through exp(A_s·t),
//!   no truncation error, O(1) per output sample ([`exact`]);
//! - `Dopri5`: adaptive Dormand–Prince 5(4) with rtol/atol and dense output ([`dopri`]), order 5;
//! - `Newmark` / `GeneralizedAlpha`: the core's fixed-step stepper
//!   ([`tubdrum_core::stepper`]; for [`Model::Nonlinear`] [`tubdrum_core::nonlinear_stepper`]),
//!   order 2, outputs by cubic Hermite interpolation between steps;
//! - `Auto`: `Exact` when the profile is constant, else `Dopri5`.
//!
//! Friction sliders are internal states. `Dopri5` integrates a machine with friction dampers as a
//! switching system ([`hybrid`]): each slider sticks (s constant) or slips (s following Δℓ), the
//! switches are located as events on the dense output and the step restarts there, so nothing
//! chatters; the fixed-step methods return-map the sliders at every step
//! ([`tubdrum_core::nonlinear_stepper`]). The two agree (tests/test_friction_time.py). End stops
//! run with every method (with friction dampers as events too).
//!
//! Friction dampers and end stops ([`ContactOutputs`]): each damper's axial force, each stop's
//! contact force, impacts, peak force and smallest gap. The linear model takes friction sliders
//! slipping (only the dashpot; results say "linear (friction slipping)") and stops as walls that
//! are not there (zero contact force; the smallest gap says whether the linear motion would hit).
//!
//! Outputs: q, q̇ (m, rad; m/s, rad/s), optionally q̈, the drum angle, speed and acceleration, and
//! the support forces Fᵢ = Kᵢ·T(rᵢ)·q (springs) and Hᵢ·T(rᵢ)·q̇ (dampers), N.

pub mod dense;
pub mod dop853;
pub mod dopri;
pub mod exact;
pub mod hybrid;
pub mod rhs;

mod contacts;
mod fixed;
mod nonlinear;

pub use contacts::contact_speed;
pub use nonlinear::NONLINEAR_SCALE_CAP;
use contacts::*;
use fixed::*;
use nonlinear::*;

use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::machine::Machine;
use nalgebra::SVector;
use tubdrum_core::profile::{Interpolation, Profile, MAX_KNOTS};

use tubdrum_core::stepper::{Scheme, Stepper};
use tubdrum_core::friction::Sliders;

use tubdrum_core::{CVec6, Vec6};

/// One explicit Runge–Kutta integration of the linear model (dopri5, or dop853 with
/// `eighth_order`), run through [`crate::simd::with_best_isa`] so that the integrator, the
/// right-hand side and the dense output are compiled for the CPU's best instruction set (the same
/// values bit for bit).
struct ExplicitRun<'a, E: FnMut(usize, f64, &SVector<f64, 12>)> {
    rhs: &'a rhs::Rhs<'a>,
    eighth_order: bool,
    z0: SVector<f64, 12>,
    t_end: f64,
    breaks: &'a [f64],
    t_eval: &'a [f64],
    control: dopri::Control,
    emit: &'a mut E,
    cancel: Cancel<'a>,
}

impl<E: FnMut(usize, f64, &SVector<f64, 12>)> crate::simd::IsaOp for ExplicitRun<'_, E> {
    type Output = Result<Stats>;
    #[inline(always)]
    fn run(self) -> Result<Stats> {
        let ExplicitRun { rhs, eighth_order, z0, t_end, breaks, t_eval, control, emit, cancel } = self;
        if eighth_order {
            dop853::integrate(rhs, z0, t_end, breaks, t_eval, control, MAX_STEPS, emit, cancel)
        } else {
            dopri::integrate(rhs, z0, t_end, breaks, t_eval, control, MAX_STEPS, emit, cancel)
        }
    }
}

/// Largest output the host builds, bytes (a bigger request is refused up front).
pub const MAX_OUTPUT_BYTES: f64 = 2.0 * 1024.0 * 1024.0 * 1024.0;
/// Default output samples per period of the fastest motion (max(ω_max, ω_n,max)).
pub const SAMPLES_PER_PERIOD: f64 = 64.0;
/// Steps (or output samples) between two checks of the [`Cancel`] flag: about a millisecond.
pub const CANCEL_EVERY: u64 = 4096;

/// Default steps per period of the fastest motion for the fixed-step methods.
pub const STEPS_PER_PERIOD: f64 = 64.0;
/// Default steps per period of the fastest motion for the nonlinear model with friction dampers:
/// the return mapping is first order across a stick/slip switch, so the default step is 4 times
/// finer (a one-DOF friction oscillator's amplitude to about 0.5 %, tests/test_friction_time.py).
pub const FRICTION_STEPS_PER_PERIOD: f64 = 256.0;
/// Most steps a run may take (a bigger request is refused).
pub const MAX_STEPS: u64 = 2_000_000_000;

/// An integration method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// `Exact` for a constant profile, otherwise `Dopri5`.
    Auto,
    /// Steady state + state-transition matrix (constant speed only).
    Exact,
    /// Adaptive Dormand–Prince 5(4).
    Dopri5,
    /// Adaptive Dormand–Prince 8(5,3) ([`dop853`]), for tight tolerances (linear model).
    Dop853,
    /// Newmark average acceleration (fixed step).
    Newmark,
    /// Generalized-α with spectral radius ρ∞ (fixed step).
    GeneralizedAlpha(f64),
}

impl Method {
    /// Parses `"auto" | "exact" | "dopri5" | "newmark" | "generalized-alpha"` (ρ∞ given apart).
    pub fn parse(name: &str, rho_inf: f64) -> Result<Self> {
        match name.to_ascii_lowercase().replace('_', "-").as_str() {
            "auto" => Ok(Method::Auto),
            "exact" => Ok(Method::Exact),
            "dopri5" | "dp5" | "rk45" => Ok(Method::Dopri5),
            "dop853" => Ok(Method::Dop853),
            "newmark" => Ok(Method::Newmark),
            "generalized-alpha" | "genalpha" | "gen-alpha" => Ok(Method::GeneralizedAlpha(rho_inf)),
            _ => Err(Error::argument(
                "method",
                format!("unknown method {name:?}; use \"auto\", \"exact\", \"dopri5\", \"dop853\", \"newmark\" or \"generalized-alpha\""),
            )),
        }
    }

    /// The name results report.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Exact => "exact",
            Method::Dopri5 => "dopri5",
            Method::Dop853 => "dop853",
            Method::Newmark => "newmark",
            Method::GeneralizedAlpha(_) => "generalized-alpha",
        }
    }
}

/// Which equations a run integrates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// the theory manual's linear equations (about the static equilibrium when there is gravity or preload).
    Linear,
    /// The exact large-motion equations ([`tubdrum_core::large_motion`]): finite rotations,
    /// element geometry, gravity, the unbalance as point masses, the drive reaction.
    Nonlinear,
}

impl Model {
    /// [`Model::parse`] for `machine`: `auto` is the nonlinear model when the machine has a
    /// friction damper or an end stop (their laws exist in the exact model only).
    pub fn parse_for(name: &str, machine: &Machine) -> Result<Self> {
        let m = Self::parse(name)?;
        if name.eq_ignore_ascii_case("auto") && (machine.model.has_friction() || machine.model.has_stops()) {
            return Ok(Model::Nonlinear);
        }
        Ok(m)
    }

    /// Parses `"linear" | "nonlinear" | "auto"`; `auto` is the linear model until the machine has
    /// an element only the nonlinear model can represent.
    pub fn parse(name: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "linear" | "auto" => Ok(Model::Linear),
            "nonlinear" | "large-motion" => Ok(Model::Nonlinear),
            _ => Err(Error::argument("model", format!("unknown model {name:?}; use \"linear\", \"nonlinear\" or \"auto\""))),
        }
    }

    /// The name results report.
    pub fn name(&self) -> &'static str {
        match self {
            Model::Linear => "linear",
            Model::Nonlinear => "nonlinear",
        }
    }
}

/// Options of [`simulate`].
#[derive(Clone, Debug)]
pub struct Options {
    /// The equations.
    pub model: Model,
    /// The method.
    pub method: Method,
    /// Output times, s: sorted, in [0, t_end]; `None`: uniform, [`SAMPLES_PER_PERIOD`] per period.
    pub t_eval: Option<Vec<f64>>,
    /// Relative tolerance of `Dopri5`.
    pub rtol: f64,
    /// Absolute tolerance of `Dopri5` for q (m, rad); q̇ uses atol·ω_c. `None`: rtol × the
    /// response scale (largest steady-state amplitude over the profile's speeds, or of q₀).
    pub atol: Option<f64>,
    /// Fixed step, s (`Newmark`, `GeneralizedAlpha`; with `Dopri5` it switches error control off).
    pub step: Option<f64>,
    /// Initial q, m and rad.
    pub q0: [f64; 6],
    /// Initial q̇, m/s and rad/s.
    pub qdot0: [f64; 6],
    /// Also return q̈.
    pub accelerations: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            model: Model::Linear,
            method: Method::Auto,
            t_eval: None,
            rtol: 1e-8,
            atol: None,
            step: None,
            q0: [0.0; 6],
            qdot0: [0.0; 6],
            accelerations: false,
        }
    }
}

/// Work counters of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub n_steps: u64,
    /// Rejected steps.
    pub n_rejected: u64,
    /// Right-hand-side evaluations (Dopri5) or 12×12 exponentials (Exact).
    pub n_rhs: u64,
}

/// Friction dampers' and end stops' outputs of a run (docs/theory.md, "Friction dampers", "End stops and
/// clearance"). Row-major arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactOutputs {
    /// Each damper's axial force (k, n_dampers), N, positive in tension: the friction chain's plus
    /// the dashpot's (viscous dampers: the dashpot's; NaN for a `components` damper, which has no
    /// axis). Linear model: the dashpot's h·ℓ̇ along the drawn axis.
    pub damper_forces: Vec<f64>,
    /// Number of dampers.
    pub n_dampers: usize,
    /// Each stop's contact force (k, n_stops), N ≥ 0 (zero in the linear model).
    pub stop_forces: Vec<f64>,
    /// Number of stops.
    pub n_stops: usize,
    /// Contacts begun per stop (at the fixed-step method's steps; on the output samples with `Dopri5`).
    pub stop_impacts: Vec<u64>,
    /// The largest contact force per stop, N (sampled as the impacts are).
    pub stop_peak_forces: Vec<f64>,
    /// The smallest gap per stop over the output samples, m: clearance − the stop point's
    /// displacement towards the wall (negative: it went into the wall).
    pub stop_min_gaps: Vec<f64>,
    /// How a linear run took the friction sliders: "slipping" or "stuck" (`None`: no friction
    /// damper, or the nonlinear model, which follows each slider).
    pub friction_state: Option<&'static str>,
}

/// A time history. Arrays are row-major: `q[6·k + j]` is coordinate j at sample k.
#[derive(Clone, Debug)]
pub struct Transient {
    /// The equations integrated.
    pub model: Model,
    /// The method used (never `Auto`).
    pub method: Method,
    /// The pose from the drawn configuration (k, 6), m and rad: q_s + q. Equal to `q` when the
    /// machine has no static load.
    pub pose: Vec<f64>,
    /// t, s (k,).
    pub t: Vec<f64>,
    /// q (k, 6): m, rad.
    pub q: Vec<f64>,
    /// q̇ (k, 6): m/s, rad/s.
    pub qdot: Vec<f64>,
    /// q̈ (k, 6), when asked for: m/s², rad/s².
    pub qddot: Option<Vec<f64>>,
    /// θ (k,), rad.
    pub theta: Vec<f64>,
    /// ω (k,), rad/s.
    pub speed: Vec<f64>,
    /// ω̇ (k,), rad/s².
    pub accel: Vec<f64>,
    /// Support forces (k, n_supports, 3), springs first then dampers, file order: N.
    pub support_forces: Vec<f64>,
    /// Number of supports.
    pub n_supports: usize,
    /// Fixed step used (fixed-step methods), s.
    pub step: Option<f64>,
    /// Work counters.
    pub stats: Stats,
    /// Friction dampers' and stops' outputs.
    pub contact: ContactOutputs,
    /// Whether `pose`, `theta`, `speed`, `accel`, `support_forces` and the per-sample `contact`
    /// arrays are filled: always after [`simulate_with`]; after [`simulate_history_with`] only for
    /// the nonlinear model (a linear run keeps the history of q and q̇; [`linear_outputs`] and
    /// the profile give the rest on demand).
    pub outputs: bool,
}

impl Transient {
    /// The model's name as results report it: "nonlinear", "linear", or "linear (friction
    /// slipping)" / "linear (friction stuck)" for a linear run of a machine with friction dampers.
    pub fn model_name(&self) -> &'static str {
        match (self.model, self.contact.friction_state) {
            (Model::Linear, Some("stuck")) => "linear (friction stuck)",
            (Model::Linear, Some(_)) => "linear (friction slipping)",
            (m, _) => m.name(),
        }
    }
}

fn finite(name: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::argument(name, format!("must be a finite number (got {v:?})")))
    }
}

/// A validated profile from (t s, ω rad/s) knots, with errors naming `profile[i]`.
pub fn profile_from_points(points: &[(f64, f64)], interpolation: Interpolation) -> Result<Profile<f64>> {
    if points.is_empty() {
        return Err(Error::argument("profile", "needs at least one (t, speed) point"));
    }
    if points.len() > MAX_KNOTS {
        return Err(Error::argument("profile", format!("at most {MAX_KNOTS} points are supported (got {})", points.len())));
    }
    for (i, &(t, w)) in points.iter().enumerate() {
        if !(t.is_finite() && w.is_finite()) {
            return Err(Error::argument(format!("profile[{i}]"), format!("t and speed must be finite (got ({t}, {w}))")));
        }
        if w < 0.0 {
            return Err(Error::argument(
                format!("profile[{i}]"),
                format!("speed must be >= 0 (got {w:?} rad/s); the drum turns one way, about +Y"),
            ));
        }
        if i > 0 && !(t > points[i - 1].0) {
            return Err(Error::argument(
                format!("profile[{i}]"),
                format!("times must increase strictly (got {t:?} after {:?})", points[i - 1].0),
            ));
        }
    }
    Ok(Profile::table(points, interpolation)?)
}

/// The scenario's `[operation] profile` (rpm) as a linear profile in rad/s.
pub fn profile_from_scenario(machine: &Machine) -> Result<Profile<f64>> {
    let p = &machine.scenario.operation.profile;
    if p.is_empty() {
        return Err(Error::argument("profile", "the scenario has no [operation] profile"));
    }
    let pts: Vec<(f64, f64)> = p.iter().map(|&(t, n)| (t, crate::rpm(n))).collect();
    profile_from_points(&pts, Interpolation::Linear)
}

/// Steady-state amplitudes X(ω) (complex, m and rad) at each speed: the core's harmonic solve.
pub fn steady_state(machine: &Machine, speeds: &[f64]) -> Result<Vec<CVec6<f64>>> {
    let sys = tubdrum_core::harmonic::HarmonicSystem::new(&machine.model);
    speeds
        .iter()
        .map(|&w| {
            finite("speeds", w)?;
            sys.response(w).map_err(|e| Error::Numerical(format!("steady state at {w} rad/s: {e}")))
        })
        .collect()
}

/// The fastest circular frequency of the problem, rad/s: max(ω_max, highest undamped natural ω).
pub fn characteristic_speed(machine: &Machine, profile: &Profile<f64>) -> Result<f64> {
    let modes = machine.undamped_modes()?;
    let wn = modes.eigenvalues.iter().fold(0.0f64, |a, &l| a.max(l.max(0.0).sqrt()));
    Ok(profile.max_speed().max(wn).max(1e-3))
}

/// Response scale for the default atol: the largest steady-state amplitude over 65 speeds from 0
/// to ω_max and at the undamped natural frequencies inside that range, and |q₀|, |q̇₀|/ω_c.
fn response_scale(machine: &Machine, profile: &Profile<f64>, wc: f64, opts: &Options) -> f64 {
    let wmax = profile.max_speed();
    let sys = tubdrum_core::harmonic::HarmonicSystem::new(&machine.model);
    let mut speeds: Vec<f64> = (0..=64).map(|i| wmax * i as f64 / 64.0).collect();
    if let Ok(m) = machine.undamped_modes() {
        speeds.extend(m.eigenvalues.iter().map(|l| l.max(0.0).sqrt()).filter(|&w| w <= wmax));
    }
    let mut s: f64 = 0.0;
    for w in speeds {
        if let Ok(x) = sys.response(w) {
            s = s.max(x.iter().fold(0.0f64, |a, c| a.max(c.norm())));
        }
    }
    for j in 0..6 {
        s = s.max(opts.q0[j].abs()).max(opts.qdot0[j].abs() / wc);
    }
    if s > 0.0 && s.is_finite() {
        s
    } else {
        1e-3
    }
}

/// Simulates from (q₀, q̇₀) at t = 0 to `t_end` (s) under `profile`.
pub fn simulate(machine: &Machine, profile: &Profile<f64>, t_end: f64, opts: &Options) -> Result<Transient> {
    simulate_with(machine, profile, t_end, opts, Cancel::NEVER)
}

/// [`simulate`] that stops with [`Error::Interrupted`] when `cancel` is set (checked every
/// [`CANCEL_EVERY`] steps or output samples).
pub fn simulate_with(machine: &Machine, profile: &Profile<f64>, t_end: f64, opts: &Options, cancel: Cancel<'_>) -> Result<Transient> {
    simulate_impl(machine, profile, t_end, opts, opts.t_eval.as_deref(), cancel, true)
}

/// [`simulate_with`] that keeps, for the linear model, only the history (t, q, q̇, [q̈]): `pose`,
/// θ, ω, ω̇, `support_forces` and the per-sample friction-damper and stop arrays stay empty
/// (`outputs` false) until [`linear_outputs`] (and the profile, for θ, ω, ω̇) computes them from
/// q and q̇, bit for bit what [`simulate_with`] returns. With one output sample per millisecond
/// those outputs took about half of a run-up's time (their arithmetic, and the page faults of
/// the fresh memory they fill). The nonlinear model fills them during the run (they depend on
/// the friction sliders' states, which are not part of q).
///
/// `t_eval` is read in place of `opts.t_eval` (the binding passes NumPy's buffer, so the output
/// times are copied once, into the result's `t`).
pub fn simulate_history_with(
    machine: &Machine,
    profile: &Profile<f64>,
    t_end: f64,
    opts: &Options,
    t_eval: Option<&[f64]>,
    cancel: Cancel<'_>,
) -> Result<Transient> {
    simulate_impl(machine, profile, t_end, opts, t_eval, cancel, false)
}

fn simulate_impl(
    machine: &Machine,
    profile: &Profile<f64>,
    t_end: f64,
    opts: &Options,
    t_eval: Option<&[f64]>,
    cancel: Cancel<'_>,
    outputs: bool,
) -> Result<Transient> {
    // --- arguments
    finite("t_end", t_end)?;
    if !(t_end > 0.0) {
        return Err(Error::argument("t_end", format!("must be > 0 s (got {t_end:?})")));
    }
    if !(opts.rtol.is_finite() && opts.rtol >= 1e-14 && opts.rtol < 1.0) {
        return Err(Error::argument("rtol", format!("must be in [1e-14, 1) (got {:?})", opts.rtol)));
    }
    if let Some(a) = opts.atol {
        if !(a.is_finite() && a > 0.0) {
            return Err(Error::argument("atol", format!("must be a finite number > 0 (got {a:?})")));
        }
    }
    if let Some(h) = opts.step {
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::argument("step", format!("must be a finite number > 0 s (got {h:?})")));
        }
    }
    for (name, v) in [("q0", &opts.q0), ("qdot0", &opts.qdot0)] {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(Error::argument(name, format!("must be 6 finite numbers (got {v:?})")));
        }
    }
    let wc = characteristic_speed(machine, profile)?;
    let n_sup = machine.model.springs().len() + machine.model.dampers().len();
    let bytes_per_point = 8.0 * (1.0 + 12.0 + 3.0 + 3.0 * n_sup as f64 + if opts.accelerations { 6.0 } else { 0.0 });
    let t_eval: Vec<f64> = match t_eval {
        Some(te) => {
            if te.is_empty() {
                return Err(Error::argument("t_eval", "must hold at least one time"));
            }
            if te.len() as f64 * bytes_per_point > MAX_OUTPUT_BYTES {
                return Err(Error::Resource(format!(
                    "t_eval: {} output points would need {:.1} GB (limit {:.0} GB); ask for fewer points",
                    te.len(),
                    te.len() as f64 * bytes_per_point / 1e9,
                    MAX_OUTPUT_BYTES / 1e9
                )));
            }
            for (i, &t) in te.iter().enumerate() {
                if !t.is_finite() || t < 0.0 || t > t_end {
                    return Err(Error::argument(
                        "t_eval",
                        format!("t_eval[{i}] = {t} is outside [0, t_end = {t_end}] (or not finite)"),
                    ));
                }
                if i > 0 && t < te[i - 1] {
                    return Err(Error::argument("t_eval", format!("must be sorted ascending (t_eval[{i}] = {t} < {})", te[i - 1])));
                }
            }
            te.to_vec()
        }
        None => {
            let dt = 2.0 * std::f64::consts::PI / wc / SAMPLES_PER_PERIOD;
            let n = (t_end / dt).ceil() + 1.0;
            if n * bytes_per_point > MAX_OUTPUT_BYTES {
                return Err(Error::Resource(format!(
                    "the default output ({n:.3e} samples, {SAMPLES_PER_PERIOD} per period of {:.3} Hz over {t_end} s) \
                     would need {:.1} GB; pass a coarser t_eval",
                    wc / (2.0 * std::f64::consts::PI),
                    n * bytes_per_point / 1e9
                )));
            }
            let n = n as usize;
            (0..n).map(|i| (t_end * i as f64 / (n - 1) as f64).min(t_end)).collect()
        }
    };
    if opts.model == Model::Nonlinear {
        return simulate_nonlinear(machine, profile, t_end, opts, t_eval, wc, cancel);
    }
    let method = match opts.method {
        Method::Auto if profile.is_constant() => Method::Exact,
        Method::Auto => Method::Dopri5,
        Method::Exact if !profile.is_constant() => {
            return Err(Error::argument(
                "method",
                "\"exact\" needs a constant-speed profile; use \"dopri5\", \"newmark\" or \"generalized-alpha\"",
            ))
        }
        m => m,
    };
    if let Method::GeneralizedAlpha(r) = method {
        if !(r.is_finite() && (0.0..=1.0).contains(&r)) {
            return Err(Error::argument("rho_inf", format!("must be in [0, 1] (got {r:?})")));
        }
    }

    // --- integrate
    let k = t_eval.len();
    let mut out_q = vec![0.0; 6 * k];
    let mut out_v = vec![0.0; 6 * k];
    let q0 = Vec6::from_row_slice(&opts.q0);
    let v0 = Vec6::from_row_slice(&opts.qdot0);
    let mut z0 = SVector::<f64, 12>::zeros();
    z0.fixed_rows_mut::<6>(0).copy_from(&q0);
    z0.fixed_rows_mut::<6>(6).copy_from(&v0);
    let mut stats = Stats::default();
    let mut step_used = None;
    {
        let mut emit = |i: usize, _t: f64, z: &SVector<f64, 12>| {
            out_q[6 * i..6 * i + 6].copy_from_slice(z.fixed_rows::<6>(0).as_slice());
            out_v[6 * i..6 * i + 6].copy_from_slice(z.fixed_rows::<6>(6).as_slice());
        };
        match method {
            Method::Exact => {
                let cs = exact::ConstantSpeed::new(&machine.model, profile.speeds()[0])?;
                stats.n_rhs = cs.run(&q0, &v0, &t_eval, &mut emit, cancel)?;
                stats.n_steps = k as u64;
            }
            Method::Dopri5 | Method::Dop853 => {
                let rhs = rhs::Rhs::new(&machine.model, profile)?;
                let period = 2.0 * std::f64::consts::PI / wc;
                let control = match opts.step {
                    Some(h) => {
                        check_steps(t_end, h)?;
                        step_used = Some(h);
                        dopri::Control::Fixed(h)
                    }
                    None => {
                        let atol_q = opts.atol.unwrap_or(opts.rtol * response_scale(machine, profile, wc, opts));
                        dopri::Control::Adaptive { rtol: opts.rtol, atol_q, atol_v: atol_q * wc, h0: period * 1e-3 }
                    }
                };
                let eighth_order = matches!(method, Method::Dop853);
                let run = ExplicitRun { rhs: &rhs, eighth_order, z0, t_end, breaks: profile.times(), t_eval: &t_eval, control, emit: &mut emit, cancel };
                stats = crate::simd::with_best_isa(run)?;
            }
            Method::Newmark | Method::GeneralizedAlpha(_) => {
                let scheme = match method {
                    Method::GeneralizedAlpha(r) => Scheme::generalized_alpha(r)?,
                    _ => Scheme::newmark_average(),
                };
                let h0 = opts.step.unwrap_or(2.0 * std::f64::consts::PI / wc / STEPS_PER_PERIOD);
                check_steps(t_end, h0)?;
                step_used = Some(h0.min(t_end));
                let stepper = Stepper::new(&machine.model, profile, scheme, h0)?;
                let s = stepper.initial_state(0.0, q0, v0)?;
                let mut emit_fixed = |i: usize, t: f64, z: &SVector<f64, 12>, _: &Sliders<f64>| emit(i, t, z);
                stats = fixed_step(&mut LinearRun { stepper, s }, profile, h0, t_end, &t_eval, &mut emit_fixed, cancel)?;
            }
            Method::Auto => return Err(Error::Numerical("internal: method not resolved".into())),
        }
    }

    // --- derived outputs
    let (theta, speed, accel) = if outputs { drum_states(profile, &t_eval) } else { Default::default() };
    let qddot = if opts.accelerations {
        let rhs = rhs::Rhs::new(&machine.model, profile)?;
        let mut a = vec![0.0; 6 * k];
        for i in 0..k {
            let q = Vec6::from_row_slice(&out_q[6 * i..6 * i + 6]);
            let v = Vec6::from_row_slice(&out_v[6 * i..6 * i + 6]);
            a[6 * i..6 * i + 6].copy_from_slice(rhs.accel(t_eval[i], &q, &v).as_slice());
        }
        Some(a)
    } else {
        None
    };
    let LinearOutputs { pose, support_forces, contact } =
        if outputs { linear_outputs(machine, &out_q, &out_v) } else { LinearOutputs::empty(machine) };
    Ok(Transient {
        model: Model::Linear,
        method,
        pose,
        t: t_eval,
        q: out_q,
        qdot: out_v,
        qddot,
        theta,
        speed,
        accel,
        support_forces,
        n_supports: n_sup,
        step: step_used,
        stats,
        contact,
        outputs,
    })
}

/// What a linear run derives from its history of q and q̇ at every output sample.
#[derive(Clone, Debug)]
pub struct LinearOutputs {
    /// The pose from the drawn configuration (k, 6), m and rad: q_s + q (q itself without a static load).
    pub pose: Vec<f64>,
    /// Support forces (k, n_supports, 3), N: [`support_forces`].
    pub support_forces: Vec<f64>,
    /// The friction dampers' forces and the stops' gaps (the linear model has no contact force).
    pub contact: ContactOutputs,
}

impl LinearOutputs {
    /// No samples: the counts and the friction state of `machine`, every array empty.
    fn empty(machine: &Machine) -> Self {
        let contact = linear_contact_outputs(machine, &[], &[]);
        let contact = ContactOutputs { stop_impacts: Vec::new(), stop_peak_forces: Vec::new(), stop_min_gaps: Vec::new(), ..contact };
        LinearOutputs { pose: Vec::new(), support_forces: Vec::new(), contact }
    }
}

/// The outputs a linear run derives from q (k, 6; m, rad) and q̇ (k, 6; m/s, rad/s), row-major:
/// the pose q_s + q, the support forces Kᵢ·T(rᵢ)·q and Hᵢ·T(rᵢ)·q̇ (N), each damper's dashpot
/// force along its axis and each stop's smallest gap (m). One pass over the samples; the same
/// values as the eager outputs of [`simulate_with`], bit for bit.
pub fn linear_outputs(machine: &Machine, q: &[f64], qdot: &[f64]) -> LinearOutputs {
    LinearOutputs { pose: linear_pose(machine, q), support_forces: support_forces(machine, q, qdot), contact: linear_contact(machine, q, qdot) }
}

/// The pose from the drawn configuration of a linear run's q (k, 6), row-major: q_s + q (m, rad),
/// q itself without a static load.
pub fn linear_pose(machine: &Machine, q: &[f64]) -> Vec<f64> {
    match &machine.model.equilibrium {
        Some(eq) => q.chunks_exact(6).flat_map(|q| (0..6).map(move |j| q[j] + eq.pose[j])).collect(),
        None => q.to_vec(),
    }
}

/// A linear run's friction-damper and stop outputs from q and q̇ (k, 6), row-major: each
/// damper's dashpot force along its drawn axis (N; with the sliders stuck also the mount's),
/// zero contact forces, and each stop's smallest gap (m) from the linearised motion.
pub fn linear_contact(machine: &Machine, q: &[f64], qdot: &[f64]) -> ContactOutputs {
    linear_contact_outputs(machine, q, qdot)
}

/// θ, ω, ω̇ of the profile at the output times (rad, rad/s, rad/s²).
fn drum_states(profile: &Profile<f64>, t_eval: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut theta = Vec::with_capacity(t_eval.len());
    let mut speed = Vec::with_capacity(t_eval.len());
    let mut accel = Vec::with_capacity(t_eval.len());
    for &t in t_eval {
        let s = profile.state(t);
        theta.push(s.theta);
        speed.push(s.omega);
        accel.push(s.omegadot);
    }
    (theta, speed, accel)
}

fn check_steps(t_end: f64, h: f64) -> Result<u64> {
    let n = (t_end / h).ceil().max(1.0);
    if n > MAX_STEPS as f64 {
        return Err(Error::Resource(format!(
            "step: {n:.3e} steps of {h:?} s over {t_end:?} s exceed the limit of {MAX_STEPS}; use a larger step"
        )));
    }
    Ok(n as u64)
}

/// Support forces (k, n_supports, 3): springs Kᵢ·T(rᵢ)·q, then dampers Hᵢ·T(rᵢ)·q̇ (docs/theory.md), N.
pub fn support_forces(machine: &Machine, q: &[f64], qdot: &[f64]) -> Vec<f64> {
    let m = &machine.model;
    let k = q.len() / 6;
    let mut out = Vec::with_capacity(k * 3 * (m.springs().len() + m.dampers().len()));
    for i in 0..k {
        let qi = Vec6::from_row_slice(&q[6 * i..6 * i + 6]);
        let vi = Vec6::from_row_slice(&qdot[6 * i..6 * i + 6]);
        for e in m.springs() {
            out.extend_from_slice(tubdrum_core::Machine::element_force(e, &qi).as_slice());
        }
        for e in m.dampers() {
            out.extend_from_slice(tubdrum_core::Machine::element_force(e, &vi).as_slice());
        }
    }
    out
}


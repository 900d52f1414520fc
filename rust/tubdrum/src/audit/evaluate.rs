//! Batched steady-state evaluation for the audit and the optimiser, and the corrected machines.
//!
//! Per speed ω the core solves (A − ω²·M + iω·(G(ω) + D))·X = F(ω) (docs/theory.md, "Steady state").
//! From X (m, rad, 0-to-peak):
//! - displacement amplitude of tub point r: u = T(r)·X (m);
//! - resultant force on the cabinet (all springs and dampers): F_c = Σᵢ (Kᵢ + iω·Hᵢ)·T(rᵢ)·X
//!   = (A + iω·D)[0:3, :]·X (N);
//! - the peak of a complex 3-vector amplitude v over one revolution, max_t |Re(v·e^{iωt})|, is the
//!   semi-major axis of its orbit ellipse: √((Σ|v_c|² + |Σ v_c²|)/2) (m or N). This is what
//!   "amplitude" and "force" mean below: 0-to-peak, in the worst direction.
//!
//! "Peak over the operating range" is the maximum over the given speed grid, refined by a golden
//! section search between the grid neighbours of every local maximum of the grid (so a lightly
//! damped resonance between two grid speeds is not missed because another peak is higher). Candidates are evaluated in
//! parallel (rayon); nothing here holds the GIL or knows Python.

use super::{elastic_geometry, geometry, rotation_onto, Geometry};
use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::speeds::SpeedGrid;
use crate::machine::Machine;
use num_complex::Complex64;
use rayon::prelude::*;
use toml::Value;
use tubdrum_core::assembly::element_sum;
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::model::Element;
use tubdrum_core::{CVec6, Mat3, Vec3};

/// Peak over one revolution of |Re(v·e^{iωt})| for a complex 3-vector amplitude:
/// the orbit's semi-major axis √((Σ|v_c|² + |Σ v_c²|)/2).
pub fn orbit_peak(v: &[Complex64; 3]) -> f64 {
    let s2: f64 = v.iter().map(|c| c.norm_sqr()).sum();
    let sq: Complex64 = v.iter().map(|c| c * c).sum();
    (0.5 * (s2 + sq.norm())).max(0.0).sqrt()
}

/// Displacement amplitude of tub point r: u = T(r)·X = X_t + ψ × r, m.
fn point_amplitude(x: &CVec6<f64>, r: &Vec3<f64>) -> [Complex64; 3] {
    let (a, b, g) = (x[3], x[4], x[5]);
    [x[0] + (b * r.z - g * r.y), x[1] + (g * r.x - a * r.z), x[2] + (a * r.y - b * r.x)]
}

/// Resultant force amplitude on the cabinet: (A + iω·D)[0:3, :]·X, N.
fn cabinet_force(sys: &HarmonicSystem<f64>, omega: f64, x: &CVec6<f64>) -> [Complex64; 3] {
    let mut f = [Complex64::new(0.0, 0.0); 3];
    for (r, fr) in f.iter_mut().enumerate() {
        for k in 0..6 {
            *fr += x[k] * Complex64::new(sys.stiffness[(r, k)], omega * sys.damping[(r, k)]);
        }
    }
    f
}

fn solve(sys: &HarmonicSystem<f64>, omega: f64) -> Result<CVec6<f64>> {
    sys.response(omega).map_err(|e| {
        Error::Numerical(format!("steady-state solve failed at {omega:?} rad/s ({:?} rpm): {e}", omega * 30.0 / std::f64::consts::PI))
    })
}

/// Peak values of one machine over a speed grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// Peak displacement amplitude of each point over the range (orbit semi-major axis), m.
    pub peak_amplitude: Vec<f64>,
    /// Speed where each point's peak occurs, rad/s.
    pub peak_amplitude_speed: Vec<f64>,
    /// Displacement amplitude of each point at the top speed (the grid's last), m.
    pub top_speed_amplitude: Vec<f64>,
    /// Peak resultant force on the cabinet over the range, N.
    pub peak_force: f64,
    /// Speed of the peak force, rad/s.
    pub peak_force_speed: f64,
    /// Resultant cabinet force at the top speed, N.
    pub top_speed_force: f64,
}

/// Most local maxima of a sampled curve that are refined (largest first).
pub const MAX_REFINED_PEAKS: usize = 8;

/// Refines every local maximum of the sampled curve `values` (at most [`MAX_REFINED_PEAKS`],
/// largest first) by golden section between its grid neighbours: a lightly damped resonance
/// that falls between two grid speeds still lifts one of them above its neighbours, and is found
/// there even when another peak is higher on the grid. Returns the highest (speed, value); the
/// value is +inf where the search meets a singular system (an undamped resonance).
fn refine_local_maxima(speeds: &[f64], values: &[f64], f: &dyn Fn(f64) -> Result<f64>) -> Result<(f64, f64)> {
    let n = values.len();
    let mut cand: Vec<usize> = (0..n)
        .filter(|&i| (i == 0 || values[i] >= values[i - 1]) && (i + 1 == n || values[i] >= values[i + 1]))
        .collect();
    cand.sort_by(|&a, &b| values[b].partial_cmp(&values[a]).unwrap_or(core::cmp::Ordering::Equal));
    cand.truncate(MAX_REFINED_PEAKS);
    let mut best = (speeds[0], f64::NEG_INFINITY);
    for i in cand {
        let a = speeds[i.saturating_sub(1)];
        let b = speeds[(i + 1).min(n - 1)];
        let (mut w, mut v) = (speeds[i], values[i]);
        if b > a {
            // a search that lands on an undamped resonance finds a singular system: the peak there
            // is unbounded, reported as +inf (callers show it as such and warn), not as a failure
            let g = |x: f64| match f(x) {
                Err(Error::Numerical(_)) => Ok(f64::INFINITY),
                r => r,
            };
            let (x, fx) = crate::search::golden_max(a, b, 40, g, |a, b| b - a <= 1e-7 * b)?;
            if fx > v {
                w = x;
                v = fx;
            }
        }
        if v > best.1 {
            best = (w, v);
        }
    }
    Ok(best)
}

/// `speeds` with the system's undamped natural circular frequencies inside their range inserted
/// (sorted): a lightly damped resonance narrower than the grid spacing then has a grid point on
/// its flank, so the refinement around local maxima finds it instead of stepping over it.
fn grid_with_natural_speeds(sys: &HarmonicSystem<f64>, speeds: &[f64]) -> Vec<f64> {
    let mut out = speeds.to_vec();
    let (lo, hi) = (speeds.first().copied().unwrap_or(0.0), speeds.last().copied().unwrap_or(0.0));
    if let Ok(um) = tubdrum_core::modal::undamped_modes(&sys.mass, &sys.stiffness) {
        out.extend(um.eigenvalues.iter().filter(|&&l| l > 0.0).map(|&l| l.sqrt()).filter(|&w| w > lo && w < hi));
    }
    out.sort_by(|a, b| a.partial_cmp(b).unwrap_or(core::cmp::Ordering::Equal));
    out.dedup();
    out
}

/// Peak amplitudes at `points` (m, tub axes) and the peak cabinet force of the system `sys` over
/// `speeds` (rad/s, strictly increasing); `refine_peaks` adds the undamped natural frequencies to
/// the grid and polishes the first point's peak and the force peak between grid points around
/// every local maximum.
pub fn metrics(sys: &HarmonicSystem<f64>, points: &[Vec3<f64>], speeds: &[f64], refine_peaks: bool) -> Result<Metrics> {
    SpeedGrid::positive("speeds", speeds)?;
    let with_resonances;
    let speeds = if refine_peaks {
        with_resonances = grid_with_natural_speeds(sys, speeds);
        &with_resonances[..]
    } else {
        speeds
    };
    let np = points.len();
    let mut peak = vec![0.0f64; np];
    let mut at = vec![speeds[0]; np];
    let mut top = vec![0.0f64; np];
    let (mut fpeak, mut fat, mut ftop) = (0.0f64, speeds[0], 0.0);
    let mut curve0 = Vec::with_capacity(if refine_peaks { speeds.len() } else { 0 });
    let mut fcurve = Vec::with_capacity(if refine_peaks { speeds.len() } else { 0 });
    for (i, &w) in speeds.iter().enumerate() {
        let x = solve(sys, w)?;
        for (k, r) in points.iter().enumerate() {
            let a = orbit_peak(&point_amplitude(&x, r));
            if a > peak[k] {
                peak[k] = a;
                at[k] = w;
            }
            if k == 0 && refine_peaks {
                curve0.push(a);
            }
            if i + 1 == speeds.len() {
                top[k] = a;
            }
        }
        let f = orbit_peak(&cabinet_force(sys, w, &x));
        if f > fpeak {
            fpeak = f;
            fat = w;
        }
        if refine_peaks {
            fcurve.push(f);
        }
        if i + 1 == speeds.len() {
            ftop = f;
        }
    }
    if refine_peaks && speeds.len() > 1 {
        if let Some(r0) = points.first() {
            let amp = |w: f64| solve(sys, w).map(|x| orbit_peak(&point_amplitude(&x, r0)));
            let (w, v) = refine_local_maxima(speeds, &curve0, &amp)?;
            if v >= peak[0] {
                at[0] = w;
                peak[0] = v;
            }
        }
        let force = |w: f64| solve(sys, w).map(|x| orbit_peak(&cabinet_force(sys, w, &x)));
        let (w, v) = refine_local_maxima(speeds, &fcurve, &force)?;
        if v >= fpeak {
            fat = w;
            fpeak = v;
        }
    }
    Ok(Metrics {
        peak_amplitude: peak,
        peak_amplitude_speed: at,
        top_speed_amplitude: top,
        peak_force: fpeak,
        peak_force_speed: fat,
        top_speed_force: ftop,
    })
}

/// Amplitude of `point` (m) and resultant cabinet force (N) at every speed (rad/s): the curves
/// behind [`metrics`], for plots.
pub fn response_curves(sys: &HarmonicSystem<f64>, point: &Vec3<f64>, speeds: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
    SpeedGrid::positive("speeds", speeds)?;
    let mut amp = Vec::with_capacity(speeds.len());
    let mut force = Vec::with_capacity(speeds.len());
    for &w in speeds {
        let x = solve(sys, w)?;
        amp.push(orbit_peak(&point_amplitude(&x, point)));
        force.push(orbit_peak(&cabinet_force(sys, w, &x)));
    }
    Ok((amp, force))
}

/// What a reported peak measures, from the steady-state X(ω) (all 0-to-peak).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PeakMeasure {
    /// |(T(r)·X)_j| of tub point r in one direction j (0 x, 1 y, 2 z), m: the largest
    /// single-direction amplitude.
    Direction(Vec3<f64>, usize),
    /// The orbit's semi-major axis of tub point r, m (the audit's amplitude).
    Orbit(Vec3<f64>),
    /// |Fᵢ| = √(Σ_c |F_c|²) of support i (springs first, then dampers), N.
    Support(usize),
    /// The orbit's semi-major axis of the resultant cabinet force, N (the audit's force).
    CabinetForce,
    /// |X_j| of one coordinate j of q = [x, y, z, α, β, γ] (m or rad).
    Coordinate(usize),
    /// |F_{i,c}|: component c (0 x, 1 y, 2 z) of the force of support i, N.
    SupportComponent(usize, usize),
    /// |(ΣFᵢ)_c|: component c of the total force on the cabinet, N.
    TotalForce(usize),
    /// |(Σ rᵢ × Fᵢ)_c|: component c of the total moment about O, N·m.
    TotalMoment(usize),
}

/// Complex force amplitude of one support at ω: Kᵢ·T(rᵢ)·X (spring) or iω·Hᵢ·T(rᵢ)·X (damper), N.
fn support_force(kind: tubdrum_core::element::ElementKind, e: &Element<f64>, omega: f64, x: &CVec6<f64>) -> [Complex64; 3] {
    let u = point_amplitude(x, &e.attach);
    let factor = if matches!(kind, tubdrum_core::element::ElementKind::Damper) {
        Complex64::new(0.0, omega)
    } else {
        Complex64::new(1.0, 0.0)
    };
    let t = e.tensor;
    let mut f = [Complex64::new(0.0, 0.0); 3];
    for (a, fa) in f.iter_mut().enumerate() {
        *fa = (u[0] * t[(a, 0)] + u[1] * t[(a, 1)] + u[2] * t[(a, 2)]) * factor;
    }
    f
}

/// Σ Fᵢ and Σ rᵢ × Fᵢ over every support at ω.
fn totals(model: &tubdrum_core::Machine<f64>, omega: f64, x: &CVec6<f64>) -> ([Complex64; 3], [Complex64; 3]) {
    let zero = Complex64::new(0.0, 0.0);
    let (mut f, mut m) = ([zero; 3], [zero; 3]);
    for (kind, e) in model.supports() {
        let fi = support_force(kind, e, omega, x);
        let r = e.attach;
        for a in 0..3 {
            f[a] += fi[a];
        }
        m[0] += fi[2] * r.y - fi[1] * r.z;
        m[1] += fi[0] * r.z - fi[2] * r.x;
        m[2] += fi[1] * r.x - fi[0] * r.y;
    }
    (f, m)
}

fn component(v: &[Complex64; 3], c: usize) -> Result<f64> {
    v.get(c).map(|z| z.norm()).ok_or_else(|| Error::argument("component", format!("must be 0, 1 or 2 (got {c})")))
}

/// The value of one measure at speed ω for the response X.
fn measure_value(model: &tubdrum_core::Machine<f64>, sys: &HarmonicSystem<f64>, m: &PeakMeasure, omega: f64, x: &CVec6<f64>) -> Result<f64> {
    Ok(match m {
        PeakMeasure::Direction(r, j) => {
            point_amplitude(x, r).get(*j).map(|c| c.norm()).ok_or_else(|| Error::argument("direction", format!("must be 0, 1 or 2 (got {j})")))?
        }
        PeakMeasure::Orbit(r) => orbit_peak(&point_amplitude(x, r)),
        PeakMeasure::CabinetForce => orbit_peak(&cabinet_force(sys, omega, x)),
        PeakMeasure::Support(i) | PeakMeasure::SupportComponent(i, _) => {
            let (kind, e) = model
                .supports()
                .nth(*i)
                .ok_or_else(|| Error::argument("support", format!("no support with index {i}")))?;
            let f = support_force(kind, e, omega, x);
            match m {
                PeakMeasure::SupportComponent(_, c) => component(&f, *c)?,
                _ => f.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt(),
            }
        }
        PeakMeasure::Coordinate(j) => {
            x.get(*j).map(|z| z.norm()).ok_or_else(|| Error::argument("coordinate", format!("must be 0..5 (got {j})")))?
        }
        PeakMeasure::TotalForce(c) => component(&totals(model, omega, x).0, *c)?,
        PeakMeasure::TotalMoment(c) => component(&totals(model, omega, x).1, *c)?,
    })
}

/// The peak of each measure over `speeds` (rad/s, ≥ 0, strictly increasing): the grid maximum,
/// then every local maximum of the grid refined by the audit's golden-section search between its
/// grid neighbours ([`MAX_REFINED_PEAKS`] largest), so a lightly damped resonance between two grid
/// speeds is not under-reported by a coarse grid. Returns (speed, value) per measure.
pub fn refined_peaks(model: &tubdrum_core::Machine<f64>, measures: &[PeakMeasure], speeds: &[f64]) -> Result<Vec<(f64, f64)>> {
    if speeds.is_empty() {
        return Err(Error::argument("speeds", "must hold at least one speed (rad/s)"));
    }
    for (i, &w) in speeds.iter().enumerate() {
        if !(w.is_finite() && w >= 0.0) {
            return Err(Error::argument("speeds", format!("speeds[{i}] must be finite and >= 0 rad/s (got {w:?})")));
        }
        if i > 0 && w <= speeds[i - 1] {
            return Err(Error::argument("speeds", format!("must increase strictly (speeds[{i}] = {w:?} after {:?})", speeds[i - 1])));
        }
    }
    let sys = HarmonicSystem::new(model);
    let mut curves = vec![Vec::with_capacity(speeds.len()); measures.len()];
    for &w in speeds {
        let x = solve(&sys, w)?;
        for (c, m) in curves.iter_mut().zip(measures) {
            c.push(measure_value(model, &sys, m, w, &x)?);
        }
    }
    curves
        .par_iter()
        .zip(measures.par_iter())
        .map(|(c, m)| {
            let f = |w: f64| solve(&sys, w).and_then(|x| measure_value(model, &sys, m, w, &x));
            refine_local_maxima(speeds, c, &f)
        })
        .collect()
}

/// A machine that satisfies one rule, all else unchanged.
#[derive(Clone, Debug)]
pub struct Correction {
    /// Rule id: "1", "2", "3", "4a", "4b", "5a", "5b".
    pub rule: &'static str,
    /// How the corrected machine was built, in words.
    pub how: String,
    /// The corrected scenario, where the change can be written as one (None for 4b/5b, which
    /// turn element tensors that a scenario may not be able to express).
    pub machine: Option<Machine>,
    /// M, A, D, J_p and F/ω² of the corrected machine.
    pub system: HarmonicSystem<f64>,
}

fn arr(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|&x| Value::Float(x)).collect())
}

fn from_changes(base: &Machine, rule: &'static str, how: String, changes: Vec<(String, Value)>) -> Result<Correction> {
    let m = base.with_changes(&changes)?;
    let system = HarmonicSystem::new(&m.model);
    Ok(Correction { rule, how, machine: Some(m), system })
}

/// Shift every element of a list by −c (attachment and anchor alike), so its axes move by −c.
fn shift_changes(list: &str, elems: &[crate::scenario::NamedElement], c: &Vec3<f64>) -> Vec<(String, Value)> {
    let mut out = Vec::new();
    for (i, e) in elems.iter().enumerate() {
        let a = e.spec.attach;
        out.push((format!("{list}[{i}].attach"), arr(&[a[0] - c.x, a[1] - c.y, a[2] - c.z])));
        if let Some(an) = e.spec.anchor {
            out.push((format!("{list}[{i}].anchor"), arr(&[an[0] - c.x, an[1] - c.y, an[2] - c.z])));
        }
    }
    out
}

fn rotated(elements: &[Element<f64>], r: &Mat3<f64>) -> Vec<Element<f64>> {
    elements.iter().map(|e| Element { tensor: r * e.tensor * r.transpose(), ..*e }).collect()
}

/// A length in mm to 0.1 mm, without a negative zero ("-0.0 mm" reads as a sign error).
fn mm(v: f64) -> String {
    let x = v * 1e3;
    let x = if x.abs() < 0.05 { 0.0 } else { x };
    format!("{x:.1} mm")
}

/// The corrected machines, one per rule (each satisfying that rule alone; a rule that already
/// holds still gets one, which then changes nothing measurable):
/// - 1: `drum.axis = [0, 0]` (the unbalances ride on the axis, so they move with it);
/// - 2: J₁ with its products J_xy = J_yz = 0 (the only ones that tie the spin axis Y to X and Z);
///   J_xz and the moments kept. This keeps J₁ positive definite and within the triangle inequalities.
/// - 3: `drum.center = 0`, and every explicit unbalance plane shifted by −y_D with it;
/// - 4a: every spring's attachment (and anchor) shifted by −c, c the centre of stiffness: the
///   element tensors are unchanged, so the three stiffness axes translate by −c and the centre
///   lands on O;
/// - 4b: every spring tensor turned about its attachment to R·Kᵢ·Rᵀ, R the rotation that takes
///   the principal stiffness axes onto the tub's principal inertia axes (model level only);
/// - 5a, 5b: the same with the dampers and D (skipped without dampers).
pub fn corrections(base: &Machine, geo: &Geometry) -> Result<Vec<Correction>> {
    let s = &base.scenario;
    let m = &base.model;
    let mut out = Vec::new();
    let d = geo.drum_center;
    out.push(from_changes(
        base,
        "1",
        format!("drum axis moved from (x_D, z_D) = ({}, {}) to (0, 0)", mm(d.x), mm(d.z)),
        vec![("drum.axis".into(), arr(&[0.0, 0.0]))],
    )?);
    let j = m.tub_inertia;
    let jn = [[j[(0, 0)], 0.0, j[(0, 2)]], [0.0, j[(1, 1)], 0.0], [j[(2, 0)], 0.0, j[(2, 2)]]];
    out.push(from_changes(
        base,
        "2",
        format!(
            "tub inertia products J_xy = {:.4} and J_yz = {:.4} kg m^2 set to 0 (moments and J_xz kept), so Y is a principal axis",
            j[(0, 1)],
            j[(1, 2)]
        ),
        vec![("tub.inertia".into(), Value::Array(jn.iter().map(|r| arr(r)).collect()))],
    )?);
    let mut ch = vec![("drum.center".to_string(), Value::Float(0.0))];
    for (i, u) in s.unbalances.iter().enumerate() {
        if let Some(y) = u.axial {
            ch.push((format!("unbalance[{i}].axial"), Value::Float(y - d.y)));
        }
    }
    out.push(from_changes(
        base,
        "3",
        format!("drum centre moved from y_D = {} to 0 (explicit unbalance planes moved with it)", mm(d.y)),
        ch,
    )?);
    if let Some(c) = geo.stiffness.center {
        out.push(from_changes(
            base,
            "4a",
            format!(
                "every spring's attachment (and anchor) shifted by ({}, {}, {}), which carries the centre of stiffness onto O",
                mm(-c.x),
                mm(-c.y),
                mm(-c.z)
            ),
            shift_changes("spring", &s.springs, &c),
        )?);
    }
    let inertia_axes = geo.tub_principal.axes;
    let r = rotation_onto(&geo.stiffness.principal, &inertia_axes);
    let springs = rotated(m.springs(), &r);
    let mut sys = HarmonicSystem::new(m);
    sys.stiffness = element_sum(&springs);
    let ang = geo.stiffness.principal.angles_deg.iter().fold(0.0f64, |a, &b| a.max(b));
    out.push(Correction {
        rule: "4b",
        how: format!(
            "every spring tensor turned about its attachment by {ang:.2} deg (R K Rᵀ), taking the principal stiffness axes onto the tub's principal inertia axes (model only: not written back to the scenario)"
        ),
        machine: None,
        system: sys,
    });
    if let Some(dg) = &geo.damping {
        if let Some(c) = dg.center {
            out.push(from_changes(
                base,
                "5a",
                format!(
                    "every damper's attachment (and anchor) shifted by ({}, {}, {}), which carries the centre of damping onto O",
                    mm(-c.x),
                    mm(-c.y),
                    mm(-c.z)
                ),
                shift_changes("damper", &s.dampers, &c),
            )?);
        }
        let r = rotation_onto(&dg.principal, &inertia_axes);
        let dampers = rotated(m.dampers(), &r);
        let mut sys = HarmonicSystem::new(m);
        sys.damping = element_sum(&dampers);
        let ang = dg.principal.angles_deg.iter().fold(0.0f64, |a, &b| a.max(b));
        out.push(Correction {
            rule: "5b",
            how: format!(
                "every damper tensor turned about its attachment by {ang:.2} deg (R H Rᵀ), taking the principal damping axes onto the tub's principal inertia axes (model only: not written back to the scenario)"
            ),
            machine: None,
            system: sys,
        });
    }
    Ok(out)
}

/// Re-derives the geometry of a corrected system's elements (used by tests: the corrected 4b/5b
/// matrices have no scenario).
pub fn matrix_geometry(mat: &tubdrum_core::Mat6<f64>, inertia_axes: &Mat3<f64>, meet_tol: f64) -> Result<super::ElasticGeometry> {
    elastic_geometry(mat, inertia_axes, meet_tol)
}

/// One candidate layout's figures.
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutMetrics {
    /// Peaks over the speed grid (points: the objective probe first, then the clearance points).
    pub metrics: Metrics,
    /// Highest undamped natural frequency at rest (A·φ = λ·M·φ), Hz; NaN when not asked for.
    pub max_natural_hz: f64,
}

/// What [`evaluate_layouts`] computes per candidate, and its cancellation.
#[derive(Clone, Copy, Debug)]
pub struct LayoutOptions<'a> {
    /// Add the undamped natural frequencies to the grid and polish the peaks between grid points.
    pub refine_peaks: bool,
    /// Also compute each candidate's highest undamped natural frequency (`max_natural_hz`).
    pub with_modes: bool,
    /// Checked before every candidate ([`Error::Interrupted`]).
    pub cancel: Cancel<'a>,
}

impl Default for LayoutOptions<'_> {
    fn default() -> Self {
        LayoutOptions { refine_peaks: false, with_modes: false, cancel: Cancel::NEVER }
    }
}

/// Evaluates a population of candidate layouts: candidate s sets `paths[p]` to `values[s][p]`
/// (scenario change paths, e.g. `spring[*].attach[1]`), is validated like a file, and is solved
/// over `speeds` at `points`. Runs in parallel over the candidates; each entry is that
/// candidate's figures or the error that made it invalid.
pub fn evaluate_layouts(
    base: &Machine,
    paths: &[String],
    values: &[Vec<f64>],
    points: &[Vec3<f64>],
    speeds: &[f64],
    options: &LayoutOptions<'_>,
) -> Result<Vec<Result<LayoutMetrics>>> {
    let LayoutOptions { refine_peaks, with_modes, cancel } = *options;
    SpeedGrid::positive("speeds", speeds)?;
    for (s, v) in values.iter().enumerate() {
        if v.len() != paths.len() {
            return Err(Error::argument(
                "values",
                format!("candidate {s} has {} values for {} paths", v.len(), paths.len()),
            ));
        }
    }
    let out: Vec<Result<LayoutMetrics>> = values
        .par_iter()
        .map(|v| {
            cancel.check()?;
            let changes: Vec<(String, Value)> = paths.iter().cloned().zip(v.iter().map(|&x| Value::Float(x))).collect();
            let m = base.with_changes(&changes)?;
            let sys = HarmonicSystem::new(&m.model);
            let metrics = metrics(&sys, points, speeds, refine_peaks)?;
            let max_natural_hz = if with_modes {
                let um = m.undamped_modes()?;
                um.frequencies_hz.iter().fold(0.0f64, |a, &b| a.max(b))
            } else {
                f64::NAN
            };
            Ok(LayoutMetrics { metrics, max_natural_hz })
        })
        .collect();
    cancel.check()?;
    Ok(out)
}

/// Geometry and corrections together (the audit's Rust entry point).
pub fn audit_machine(base: &Machine, meet_tol: f64) -> Result<(Geometry, Vec<Correction>)> {
    let g = geometry(base, meet_tol)?;
    let c = corrections(base, &g)?;
    Ok((g, c))
}

/// The audit in one call: geometry, the corrected machines, and the [`metrics`] of the machine
/// itself and of every corrected machine (in parallel) at `points` over `speeds`.
pub fn audit_with_metrics(
    base: &Machine,
    points: &[Vec3<f64>],
    speeds: &[f64],
    meet_tol: f64,
    refine_peaks: bool,
) -> Result<(Geometry, Vec<Correction>, Metrics, Vec<Metrics>)> {
    let (g, c) = audit_machine(base, meet_tol)?;
    let own = metrics(&HarmonicSystem::new(&base.model), points, speeds, refine_peaks)?;
    let cm = c.par_iter().map(|x| metrics(&x.system, points, speeds, refine_peaks)).collect::<Result<Vec<_>>>()?;
    Ok((g, c, own, cm))
}

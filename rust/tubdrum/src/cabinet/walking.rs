//! Walking: does a foot slide or lift, or does the cabinet turn on the floor, over a revolution?
//!
//! Over one revolution the floor's reaction on foot j is F_j(θ) = F_j,s + Re(F̂_j·e^{iθ}) (static
//! part plus the steady state at speed ω; θ = ωt). With N = F_z the normal load and F_t = (F_x, F_y)
//! the tangential force:
//!
//! - **foot margin** m_j = min_θ [μ_j·N_j(θ) − |F_t,j(θ)|] (N): the foot slides where it is < 0;
//! - **lift-off**: min_θ N_j(θ) = N_j,s − |N̂_j| ≤ 0 (closed form);
//! - **yaw margin** (N·m) = min_θ [Σ μ_j·max(N_j(θ), 0)·r_j − |M_z(θ)|], r_j the plan-view distance
//!   of foot j from the feet's centre (the mean of their points) and M_z = Σ (d_j × F_j)_z the
//!   floor's yaw moment about the vertical through that centre: the friction torque the floor can
//!   give before the cabinet turns, minus the torque it must give.
//!
//! The minimum over θ: the yaw margin is closed form while every foot keeps contact (both capacity
//! and moment are a constant plus a sinusoid: min over the sign s of (C_s − s·M_s) − |Ĉ − s·M̂|);
//! the foot margins (a sinusoid minus the norm of a moving 2-vector), and the yaw margin of a foot
//! that lifts, take a grid of [`PHASES`] phases and golden-section refinement of the two lowest
//! grid points to 1e-10 rad.
//!
//! The crossing speeds (`slip_speeds`, `lift_off_speeds`, `yaw_slip_speed`, `walk_speed`) are
//! refined between grid speeds: each margin's first grid crossing by bisection, and every local
//! minimum of the grid before it by golden section (a lightly damped resonance narrower than the
//! grid spacing can dip below zero between two grid speeds that both pass).

use super::CabinetSystem;
use crate::error::{Error, Result};
use num_complex::Complex64;
use std::f64::consts::TAU;

/// Phase grid of the minimum over a revolution.
pub const PHASES: usize = 64;

/// Walking margins over a set of speeds.
#[derive(Clone, Debug)]
pub struct Walking {
    /// ω, rad/s, ascending.
    pub speeds: Vec<f64>,
    /// m_j per speed: (k, n_feet), N.
    pub margin: Vec<Vec<f64>>,
    /// min_θ N_j per speed: (k, n_feet), N.
    pub min_normal: Vec<Vec<f64>>,
    /// The yaw margin per speed (k,), N·m.
    pub yaw_margin: Vec<f64>,
    /// The lowest speed at which each foot's margin crosses zero (interpolated), rad/s.
    pub slip_speeds: Vec<Option<f64>>,
    /// The lowest speed at which each foot lifts (min N crosses zero), rad/s.
    pub lift_off_speeds: Vec<Option<f64>>,
    /// The lowest speed at which the yaw margin crosses zero, rad/s.
    pub yaw_slip_speed: Option<f64>,
    /// The lowest of all: the machine walks from there, rad/s.
    pub walk_speed: Option<f64>,
    /// The feet's static normal loads, N.
    pub static_normal: Vec<f64>,
    /// Each foot's smallest margin over the speed range, refined between grid speeds (every local
    /// minimum of the grid polished by golden section), N.
    pub min_margin: Vec<f64>,
    /// The smallest yaw margin over the speed range, refined likewise, N·m.
    pub min_yaw_margin: f64,
}

/// min over θ ∈ [0, 2π) of a smooth periodic f: a grid of `PHASES` points, then golden section
/// around the two lowest.
pub fn min_over_phase<F: Fn(f64) -> f64>(f: F) -> f64 {
    let h = TAU / PHASES as f64;
    let vals: Vec<f64> = (0..PHASES).map(|i| f(i as f64 * h)).collect();
    let mut order: Vec<usize> = (0..PHASES).collect();
    order.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
    let mut best = vals[order[0]];
    for &i in order.iter().take(2) {
        // the bracket shrinks by the golden ratio each step: 200 steps are far more than 1e-10 needs
        let found = crate::search::golden_min(i as f64 * h - h, i as f64 * h + h, 200, |x| Ok(f(x)), |a, b, _, _| !(b - a > 1e-10));
        let Ok([(_, f1), (_, f2)]) = found else { continue };
        best = best.min(f1).min(f2);
    }
    best
}

fn re(z: Complex64, theta: f64) -> f64 {
    (z * Complex64::from_polar(1.0, theta)).re
}

/// The feet's plan-view arms from their centre and their radii.
fn arms(sys: &CabinetSystem) -> (Vec<[f64; 2]>, Vec<f64>) {
    let n = sys.feet.len().max(1) as f64;
    let mut centre = [0.0; 2];
    for f in &sys.feet {
        centre[0] += f.point[0] / n;
        centre[1] += f.point[1] / n;
    }
    let arm: Vec<[f64; 2]> = sys.feet.iter().map(|f| [f.point[0] - centre[0], f.point[1] - centre[1]]).collect();
    let radius = arm.iter().map(|d| (d[0] * d[0] + d[1] * d[1]).sqrt()).collect();
    (arm, radius)
}

/// Every foot's margin, min N, and the yaw margin at speed ω from the steady state X.
fn margins_at(sys: &CabinetSystem, arm: &[[f64; 2]], radius: &[f64], w: f64, x: &super::CVec12) -> (Vec<f64>, Vec<f64>, f64) {
    let n = sys.feet.len();
    let stat = &sys.static_foot_forces;
    let dynf = sys.foot_forces(w, x);
    let mut row = Vec::with_capacity(n);
    let mut nrow = Vec::with_capacity(n);
    for j in 0..n {
        let (s, d, mu) = (stat[j], dynf[j], sys.feet[j].friction_coefficient);
        let m = min_over_phase(|t| {
            let nn = s[2] + re(d[2], t);
            let fx = s[0] + re(d[0], t);
            let fy = s[1] + re(d[1], t);
            mu * nn - (fx * fx + fy * fy).sqrt()
        });
        row.push(m);
        nrow.push(s[2] - d[2].norm());
    }
    // yaw: capacity C(θ) = Σ μ r N(θ), moment M(θ) = Σ (d × F)_z
    let (mut cs, mut cd, mut ms, mut md) = (0.0, Complex64::new(0.0, 0.0), 0.0, Complex64::new(0.0, 0.0));
    for j in 0..n {
        let (s, d, mu) = (stat[j], dynf[j], sys.feet[j].friction_coefficient);
        cs += mu * radius[j] * s[2];
        cd += d[2] * (mu * radius[j]);
        ms += arm[j][0] * s[1] - arm[j][1] * s[0];
        md += d[1] * arm[j][0] - d[0] * arm[j][1];
    }
    let y = if nrow.iter().all(|&v| v > 0.0) {
        ((cs - ms) - (cd - md).norm()).min((cs + ms) - (cd + md).norm())
    } else {
        min_over_phase(|t| {
            let mut c = 0.0;
            let mut mz = 0.0;
            for j in 0..n {
                let (s, d, mu) = (stat[j], dynf[j], sys.feet[j].friction_coefficient);
                c += mu * radius[j] * (s[2] + re(d[2], t)).max(0.0);
                mz += arm[j][0] * (s[1] + re(d[1], t)) - arm[j][1] * (s[0] + re(d[0], t));
            }
            c - mz.abs()
        })
    };
    (row, nrow, y)
}

/// The lowest speed at which g crosses zero: the first grid crossing, and before it every local
/// minimum of the grid polished by golden section between its neighbours (a resonance narrower
/// than the grid spacing can dip below zero between grid speeds); each crossing is then refined by
/// bisection to 1e-10 relative. `g0` at ω ≤ the first speed: that speed when g ≤ 0 there.
fn first_crossing<F: Fn(f64) -> Result<f64>>(speeds: &[f64], g: &[f64], f: F) -> Result<Option<f64>> {
    let Some(&first) = g.first() else { return Ok(None) };
    if !(first > 0.0) {
        return Ok(speeds.first().copied());
    }
    let bisect = |mut a: f64, mut b: f64| -> Result<f64> {
        // f(a) > 0 ≥ f(b)
        for _ in 0..200 {
            if b - a <= 1e-10 * b.abs().max(1e-300) {
                break;
            }
            let m = 0.5 * (a + b);
            if f(m)? > 0.0 {
                a = m;
            } else {
                b = m;
            }
        }
        Ok(0.5 * (a + b))
    };
    for i in 1..g.len() {
        if !(g[i] > 0.0) {
            return bisect(speeds[i - 1], speeds[i]).map(Some);
        }
        if i + 1 < g.len() && g[i] <= g[i - 1] && g[i] <= g[i + 1] {
            let [(x1, f1), (x2, f2)] =
                crate::search::golden_min(speeds[i - 1], speeds[i + 1], 60, &f, |a, b, f1, f2| {
                    f1 <= 0.0 || f2 <= 0.0 || b - a <= 1e-10 * b
                })?;
            let below = if f1 <= 0.0 { Some(x1) } else if f2 <= 0.0 { Some(x2) } else { None };
            if let Some(x) = below {
                return bisect(speeds[i - 1], x).map(Some);
            }
        }
    }
    Ok(None)
}

/// The smallest value of g over the speed range: the grid's, and every interior local minimum of
/// the grid polished by golden section between its neighbours.
fn refined_min<F: Fn(f64) -> Result<f64>>(speeds: &[f64], g: &[f64], f: F) -> Result<f64> {
    let mut best = g.iter().copied().fold(f64::INFINITY, f64::min);
    for i in 1..g.len().saturating_sub(1) {
        if g[i] <= g[i - 1] && g[i] <= g[i + 1] {
            let [(_, f1), (_, f2)] = crate::search::golden_min(speeds[i - 1], speeds[i + 1], 60, &f, |a, b, _, _| b - a <= 1e-10 * b)?;
            best = best.min(f1).min(f2);
        }
    }
    Ok(best)
}

/// The walking margins of `sys` at ascending `speeds` (rad/s). Needs gravity: the normal loads
/// come from the weight.
pub fn walking(sys: &CabinetSystem, speeds: &[f64]) -> Result<Walking> {
    if !(sys.weight > 0.0) {
        return Err(Error::argument(
            "machine",
            "walking needs gravity ([environment] gravity > 0): without it the feet carry no normal load and any force slides them",
        ));
    }
    crate::harmonic::check_speeds("speeds", speeds)?;
    if speeds.windows(2).any(|w| !(w[1] > w[0])) {
        return Err(Error::argument("speeds", "must be strictly ascending (the walking speed is the first crossing)"));
    }
    let xs = sys.response(speeds)?;
    let n = sys.feet.len();
    let (arm, radius) = arms(sys);
    let stat = &sys.static_foot_forces;
    let mut margin = Vec::with_capacity(speeds.len());
    let mut min_normal = Vec::with_capacity(speeds.len());
    let mut yaw = Vec::with_capacity(speeds.len());
    for (&w, x) in speeds.iter().zip(&xs) {
        let (row, nrow, y) = margins_at(sys, &arm, &radius, w, x);
        margin.push(row);
        min_normal.push(nrow);
        yaw.push(y);
    }
    // which = 0..n: foot margins, n..2n: min N, 2n: yaw
    let at = |w: f64, which: usize| -> Result<f64> {
        let x = sys.solve(w, &sys.forcing(w))?;
        let (row, nrow, y) = margins_at(sys, &arm, &radius, w, &x);
        Ok(if which < n { row[which] } else if which < 2 * n { nrow[which - n] } else { y })
    };
    let column = |v: &Vec<Vec<f64>>, j: usize| -> Vec<f64> { v.iter().map(|r| r[j]).collect() };
    let mut slip_speeds = Vec::with_capacity(n);
    let mut lift_off_speeds = Vec::with_capacity(n);
    for j in 0..n {
        slip_speeds.push(first_crossing(speeds, &column(&margin, j), |w| at(w, j))?);
        lift_off_speeds.push(first_crossing(speeds, &column(&min_normal, j), |w| at(w, n + j))?);
    }
    let yaw_slip_speed = first_crossing(speeds, &yaw, |w| at(w, 2 * n))?;
    let mut min_margin = Vec::with_capacity(n);
    for j in 0..n {
        min_margin.push(refined_min(speeds, &column(&margin, j), |w| at(w, j))?);
    }
    let min_yaw_margin = refined_min(speeds, &yaw, |w| at(w, 2 * n))?;
    let walk_speed = slip_speeds
        .iter()
        .chain(&lift_off_speeds)
        .chain(std::iter::once(&yaw_slip_speed))
        .flatten()
        .copied()
        .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.min(v))));
    Ok(Walking {
        speeds: speeds.to_vec(),
        margin,
        min_normal,
        yaw_margin: yaw,
        slip_speeds,
        lift_off_speeds,
        yaw_slip_speed,
        walk_speed,
        static_normal: stat.iter().map(|f| f[2]).collect(),
        min_margin,
        min_yaw_margin,
    })
}

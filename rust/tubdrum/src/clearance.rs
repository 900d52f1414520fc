//! Clearance margins of the end stops (docs/theory.md, "End stops and clearance").
//!
//! For a stop at tub point a with clearance c, a steady response whose 1× orbit there is
//! u(θ) = s + Re(û·e^{iθ}) (s the static displacement p(q_s, a) − a of the point, û the complex
//! 0-peak amplitude, m) has the margin
//!
//! - radial: m = c − max_θ |(u_x(θ), u_z(θ))|, the largest distance of the orbit's ellipse in the
//!   world XZ plane from the drawn position;
//! - along a unit normal n towards the wall: m = c − n·s − |n·û|.
//!
//! Reported apart: the static approach (|s_xz| or n·s) and the excursion (the rest), so that
//! margin = clearance − static − excursion. The radial maximum is found on a 64-point phase grid
//! and refined by golden section around the best point (|u(θ)|² is a trigonometric polynomial of
//! degree 2: at most two maxima, both well separated on the grid). The first contact speed is
//! where the margin first crosses zero along the speeds, by linear interpolation (the first speed
//! itself when the margin starts ≤ 0). Stops change nothing in a linear response; they set its
//! margins, and any response that gives an orbit at the stop point (the linear one, the
//! harmonic-balance path) can be measured. A multi-harmonic balance gives the whole periodic
//! orbit u(θ) = u₀ + Σ_h Re(u_h·e^{ihθ}) ([`margins_periodic`]): the largest approach of s + u(θ)
//! over the revolution, on a grid of 64·H phases refined the same way.

use crate::error::{Error, Result};
use crate::machine::Machine;
use num_complex::Complex64;
use tubdrum_core::{Vec3, Vec6};

/// Points of the phase grid of the radial maximum.
pub const PHASE_GRID: usize = 64;

/// The margins of every stop along a list of speeds.
#[derive(Clone, Debug, PartialEq)]
pub struct Clearance {
    /// The speeds (rad/s), in the order given (a harmonic-balance path may turn back).
    pub speeds: Vec<f64>,
    /// Margin (k, n_stops), m, row-major: clearance − static approach − excursion.
    pub margin: Vec<f64>,
    /// The orbit's excursion towards the wall beyond the static position (k, n_stops), m.
    pub excursion: Vec<f64>,
    /// Each stop's static approach towards the wall, m (|s_xz| radial, n·s along a direction).
    pub static_approach: Vec<f64>,
    /// Each stop's clearance, m.
    pub clearance: Vec<f64>,
    /// Where each stop's margin first reaches zero along the speeds, rad/s (`None`: never).
    pub first_contact_speed: Vec<Option<f64>>,
    /// Number of stops.
    pub n_stops: usize,
}

/// max_θ |s + a·cos θ − b·sin θ| for 2-vectors s, a = Re û, b = Im û (m).
pub fn largest_radius(s: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let r2 = |th: f64| {
        let (sn, cs) = th.sin_cos();
        let x = s[0] + a[0] * cs - b[0] * sn;
        let z = s[1] + a[1] * cs - b[1] * sn;
        x * x + z * z
    };
    // one maximum per grid step: the two of a degree-2 trigonometric polynomial are at least a
    // grid step apart
    largest_over_revolution(1, r2).sqrt()
}

/// The static displacement p(q_s, a) − a of each stop point (m, world axes; zero without a
/// static load).
pub fn static_offsets(machine: &Machine) -> Vec<Vec3<f64>> {
    let m = &machine.model;
    let q_s = m.equilibrium.map(|e| e.pose).unwrap_or_else(Vec6::zeros);
    m.stops().iter().map(|s| tubdrum_core::large_motion::point_position(&q_s, &s.attach) - s.attach).collect()
}

/// The margins from each stop point's orbit: `orbits` (k, n_stops, 3) row-major, the complex
/// 0-peak amplitude of the point at each speed (m).
pub fn margins(machine: &Machine, speeds: &[f64], orbits: &[Complex64]) -> Result<Clearance> {
    let offsets = static_offsets(machine);
    let stops = machine.model.stops();
    check_orbits(machine, speeds, orbits, 1)?;
    let n = stops.len();
    let approach: Vec<f64> = orbits
        .chunks_exact(3 * n.max(1))
        .take(speeds.len())
        .flat_map(|row| {
            stops.iter().zip(&offsets).enumerate().map(move |(j, (st, s))| {
                let u = &row[3 * j..3 * j + 3];
                match st.normal {
                    Some(nv) => {
                        let un = u[0] * nv.x + u[1] * nv.y + u[2] * nv.z;
                        nv.dot(s) + un.norm()
                    }
                    None => largest_radius([s.x, s.z], [u[0].re, u[2].re], [u[0].im, u[2].im]),
                }
            })
        })
        .collect();
    from_approaches(machine, speeds, &offsets, approach)
}

/// The margins from each stop point's periodic orbit given by its harmonics: `orbits`
/// (k, n_stops, H + 1, 3) row-major, at each speed the mean u₀ (real part; slot 0) and the
/// complex 0-peak amplitudes u_h (h = 1…H) of the point's displacement from its static position,
/// u(θ) = u₀ + Σ_h Re(u_h·e^{ihθ}) (m; the layout of a multi-harmonic response's
/// `point_harmonics`). The approach is n·(s + u(θ)) or |(s + u(θ))_xz| at its largest over the
/// revolution: a grid of [`PHASE_GRID`]·H phases refined by golden section around the best one.
pub fn margins_periodic(machine: &Machine, speeds: &[f64], orbits: &[Complex64], harmonics: usize) -> Result<Clearance> {
    if !(1..=crate::harmonic_balance::multi::MAX_HARMONICS).contains(&harmonics) {
        return Err(Error::argument(
            "harmonics",
            format!("must be 1 to {} (got {harmonics})", crate::harmonic_balance::multi::MAX_HARMONICS),
        ));
    }
    let offsets = static_offsets(machine);
    let stops = machine.model.stops();
    check_orbits(machine, speeds, orbits, harmonics + 1)?;
    let n = stops.len();
    let per_stop = 3 * (harmonics + 1);
    let approach: Vec<f64> = orbits
        .chunks_exact(per_stop * n.max(1))
        .take(speeds.len())
        .flat_map(|row| {
            stops.iter().zip(&offsets).enumerate().map(move |(j, (st, s))| {
                let u = &row[per_stop * j..per_stop * (j + 1)];
                // the displacement from the drawn position at phase θ, m
                let at = |th: f64| -> Vec3<f64> {
                    let mut d = *s + Vec3::new(u[0].re, u[1].re, u[2].re);
                    for h in 1..=harmonics {
                        let (sn, cs) = (h as f64 * th).sin_cos();
                        for r in 0..3 {
                            let c = u[3 * h + r];
                            d[r] += c.re * cs - c.im * sn;
                        }
                    }
                    d
                };
                match st.normal {
                    Some(nv) => largest_over_revolution(harmonics, |th| nv.dot(&at(th))),
                    None => largest_over_revolution(harmonics, |th| {
                        let d = at(th);
                        d.x.hypot(d.z)
                    }),
                }
            })
        })
        .collect();
    from_approaches(machine, speeds, &offsets, approach)
}

/// max_θ f(θ) over one revolution for f a trigonometric polynomial of degree ≤ 2·`harmonics`
/// (or its square root): the best of [`PHASE_GRID`]·harmonics phases, refined by golden section
/// within one grid step either side.
fn largest_over_revolution(harmonics: usize, f: impl Fn(f64) -> f64) -> f64 {
    let n = PHASE_GRID * harmonics.max(1);
    let step = 2.0 * std::f64::consts::PI / n as f64;
    let (mut best, mut th0) = (f64::NEG_INFINITY, 0.0);
    for i in 0..n {
        let th = step * i as f64;
        let v = f(th);
        if v > best {
            best = v;
            th0 = th;
        }
    }
    let (_, top) = crate::search::golden_max(th0 - step, th0 + step, 80, |x| Ok(f(x)), |_, _| false).unwrap_or((th0, best));
    best.max(top)
}

/// `orbits` holds `slots` complex 3-vectors per speed and stop, all finite; speeds finite.
fn check_orbits(machine: &Machine, speeds: &[f64], orbits: &[Complex64], slots: usize) -> Result<()> {
    let n = machine.model.stops().len();
    let k = speeds.len();
    if orbits.len() != 3 * slots * n * k {
        let what = if slots == 1 { String::new() } else { format!(" x {slots} harmonics (0..H)") };
        return Err(Error::argument(
            "orbits",
            format!("expected {k} speeds x {n} stops{what} x 3 complex amplitudes, got {} values", orbits.len()),
        ));
    }
    for (i, &w) in speeds.iter().enumerate() {
        if !w.is_finite() {
            return Err(Error::argument("speeds", format!("speeds[{i}] = {w} is not finite")));
        }
    }
    if let Some(i) = orbits.iter().position(|c| !(c.re.is_finite() && c.im.is_finite())) {
        return Err(Error::Numerical(format!(
            "the response's orbit at stop {} is not finite at speed {} rad/s",
            (i / (3 * slots)) % n.max(1),
            speeds.get(i / (3 * slots * n.max(1))).copied().unwrap_or(f64::NAN)
        )));
    }
    Ok(())
}

/// The margins, excursions and first contact speeds from each (speed, stop)'s largest approach
/// towards the wall (m, speed-major).
fn from_approaches(machine: &Machine, speeds: &[f64], offsets: &[Vec3<f64>], approach: Vec<f64>) -> Result<Clearance> {
    let m = &machine.model;
    let n = m.stops().len();
    let k = speeds.len();
    let mut static_approach = Vec::with_capacity(n);
    for (st, s) in m.stops().iter().zip(offsets) {
        static_approach.push(match st.normal {
            Some(nv) => nv.dot(s),
            None => s.x.hypot(s.z),
        });
    }
    let mut margin = Vec::with_capacity(k * n);
    let mut excursion = Vec::with_capacity(k * n);
    for (i, a) in approach.iter().enumerate() {
        let j = i % n.max(1);
        margin.push(m.stops()[j].clearance - a);
        excursion.push(a - static_approach[j]);
    }
    let mut first = vec![None; n];
    for (j, f) in first.iter_mut().enumerate() {
        for i in 0..k {
            let mi = margin[i * n + j];
            if mi <= 0.0 {
                *f = Some(if i == 0 {
                    speeds[0]
                } else {
                    let mp = margin[(i - 1) * n + j];
                    let (w0, w1) = (speeds[i - 1], speeds[i]);
                    w0 + (w1 - w0) * mp / (mp - mi)
                });
                break;
            }
        }
    }
    Ok(Clearance {
        speeds: speeds.to_vec(),
        margin,
        excursion,
        static_approach,
        clearance: m.stops().iter().map(|s| s.clearance).collect(),
        first_contact_speed: first,
        n_stops: n,
    })
}

/// The margins of the linear steady state (A − ω²M + iω(G + D))·X = F at each speed, the orbit
/// of stop point a being û = T(a)·X (∂p/∂q at the static equilibrium).
pub fn linear(machine: &Machine, speeds: &[f64]) -> Result<Clearance> {
    let m = &machine.model;
    let xs = crate::transient::steady_state(machine, speeds)?;
    let maps: Vec<_> = m.stops().iter().map(|s| tubdrum_core::large_motion::point_map(m, &s.attach)).collect();
    let mut orbits = Vec::with_capacity(3 * maps.len() * xs.len());
    for x in &xs {
        for t in &maps {
            for r in 0..3 {
                let mut acc = Complex64::new(0.0, 0.0);
                for c in 0..6 {
                    acc += x[c] * t[(r, c)];
                }
                orbits.push(acc);
            }
        }
    }
    margins(machine, speeds, &orbits)
}

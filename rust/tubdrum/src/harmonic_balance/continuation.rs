//! Pseudo-arc-length continuation of the harmonic balance in speed: the path through folds, the
//! requested speeds it crosses, the folds located, and each point's stability.

use super::*;
use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::harmonic::check_speeds;

use tubdrum_core::{Complex, CVec6};

/// One point of a harmonic-balance path.
#[derive(Clone, Copy, Debug)]
pub struct PathPoint {
    /// ω, rad/s.
    pub speed: f64,
    /// X (m, rad; complex 0-to-peak).
    pub q: CVec6<f64>,
    /// Hill stability (first harmonic).
    pub stable: bool,
    /// The largest real part of the Hill eigenvalues, 1/s.
    pub growth: f64,
    /// `true` for a turning point (fold) of the path, `false` for a requested speed.
    pub fold: bool,
}

/// A continued harmonic-balance path and what it cost.
#[derive(Clone, Debug)]
pub struct Path {
    /// The points in path order.
    pub points: Vec<PathPoint>,
    /// Continuation steps taken (accepted).
    pub steps: usize,
    /// Steps rejected (step length halved).
    pub rejected: usize,
    /// Newton iterations in total (correctors and fixed-speed solves).
    pub newton_iterations: usize,
}

impl Path {
    /// The speeds of the turning points, rad/s.
    pub fn folds(&self) -> Vec<f64> {
        self.points.iter().filter(|p| p.fold).map(|p| p.speed).collect()
    }
}

pub(super) struct Tracer<'a> {
    hb: &'a HarmonicBalance,
    sx: f64,
    sw: f64,
    newton: usize,
}

impl Tracer<'_> {
    /// Bordered matrix [[R_X·s_x, R_ω·s_ω], [border]] in scaled variables.
    fn bordered(&self, y: &V13, border: &V13) -> (M13, V12) {
        let x = y.fixed_rows::<12>(0).into_owned();
        let (jx, jw) = self.hb.jacobian(&x, y[12]);
        let mut m = M13::zeros();
        m.fixed_view_mut::<12, 12>(0, 0).copy_from(&(jx * self.sx));
        m.fixed_view_mut::<12, 1>(0, 12).copy_from(&(jw * self.sw));
        m.fixed_view_mut::<1, 13>(12, 0).copy_from(&border.transpose());
        (m, self.hb.residual(&x, y[12]))
    }

    /// The unit tangent (scaled) at y, oriented along `prev`.
    fn tangent(&self, y: &V13, prev: &V13) -> Option<V13> {
        let (m, _) = self.bordered(y, prev);
        let mut rhs = V13::zeros();
        rhs[12] = 1.0;
        let t = m.lu().solve(&rhs)?;
        let n = t.norm();
        if !(n.is_finite() && n > 0.0) {
            return None;
        }
        Some(t / n)
    }

    fn unscale(&self, u: &V13) -> V13 {
        let mut y = *u * self.sx;
        y[12] = u[12] * self.sw;
        y
    }

    /// Corrector from the predicted (unscaled) point on the hyperplane ⟂ `t` through it.
    fn correct(&mut self, pred: &V13, t: &V13) -> Option<(V13, usize)> {
        let mut y = *pred;
        for it in 1..=40 {
            let (m, r) = self.bordered(&y, t);
            let mut d = V13::zeros();
            let dyu = {
                let mut diff = (y - pred) / self.sx;
                diff[12] = (y[12] - pred[12]) / self.sw;
                diff
            };
            for i in 0..12 {
                d[i] = -r[i];
            }
            d[12] = -t.dot(&dyu);
            let du = m.lu().solve(&d)?;
            let step = self.unscale(&du);
            y += step;
            self.newton += 1;
            if !y.iter().all(|v| v.is_finite()) {
                return None;
            }
            // the path between requested speeds only carries the predictor: each requested speed
            // is re-solved to full accuracy by Newton at that speed
            if du.norm() < 1e-8 {
                return Some((y, it));
            }
        }
        None
    }
}

pub(super) fn y_of(x: &V12, w: f64) -> V13 {
    let mut y = V13::zeros();
    y.fixed_rows_mut::<12>(0).copy_from(x);
    y[12] = w;
    y
}

pub(super) fn x_of(y: &V13) -> V12 {
    y.fixed_rows::<12>(0).into_owned()
}

/// Follows the harmonic-balance path over `speeds` (rad/s, strictly increasing, ≥ 0), from the
/// first speed to the last, through folds. See the module docs.
pub fn continue_path(hb: &HarmonicBalance, speeds: &[f64], cancel: Cancel<'_>) -> Result<Path> {
    check_speeds("speeds", speeds)?;
    for (i, p) in speeds.windows(2).enumerate() {
        if let [a, b] = p {
            if !(b > a) {
                return Err(Error::argument(
                    "speeds",
                    format!(
                        "the harmonic-balance path runs from the first speed to the last: give the speeds in strictly \
                         increasing order (entry {} is {b} after {a} rad/s)",
                        i + 1
                    ),
                ));
            }
        }
    }
    let mut points = Vec::with_capacity(speeds.len() + 8);
    let zero = CVec6::from_element(Complex::new(0.0, 0.0));
    let mut i0 = 0;
    if speeds.first() == Some(&0.0) {
        points.push(PathPoint { speed: 0.0, q: zero, stable: true, growth: f64::NAN, fold: false });
        i0 = 1;
    }
    let Some(&w0) = speeds.get(i0) else {
        return Ok(Path { points, steps: 0, rejected: 0, newton_iterations: 0 });
    };
    let w_end = speeds.last().copied().unwrap_or(w0);
    let mut tr = Tracer { hb, sx: 1.0, sw: (w_end - w0).max(w0).max(1e-6), newton: 0 };
    let x0 = initial_solution(hb, w0).ok_or_else(|| no_solution(w0))?;
    tr.newton += x0.1;
    let x0 = x0.0;
    tr.sx = x0.norm().max(1e-9);
    points.push(PathPoint { speed: w0, q: to_complex(&x0), stable: true, growth: f64::NAN, fold: false });
    if speeds.len() == i0 + 1 {
        assess_stability(hb, &mut points, i0);
        return Ok(Path { points, steps: 0, rejected: 0, newton_iterations: tr.newton });
    }
    let min_gap = speeds.windows(2).skip(i0).filter_map(|p| if let [a, b] = p { Some(b - a) } else { None }).fold(f64::INFINITY, f64::min);
    let ds_max = (6.0 * min_gap / tr.sw).clamp(1e-4, 0.05);
    let ds_min = 1e-9;
    let mut ds = ds_max;
    let mut y = y_of(&x0, w0);
    let mut forward = V13::zeros();
    forward[12] = 1.0;
    let mut t = tr.tangent(&y, &forward).ok_or_else(|| stalled(w0))?;
    if t[12] < 0.0 {
        t = -t;
    }
    let (mut steps, mut rejected) = (0usize, 0usize);
    let max_steps = 200 * speeds.len() + 20_000;
    loop {
        if steps % 64 == 0 {
            cancel.check()?;
        }
        if steps > max_steps {
            return Err(Error::Numerical(format!(
                "harmonic balance: the continuation took more than {max_steps} steps without reaching {w_end} rad/s \
                 (it was at {} rad/s)",
                y[12]
            )));
        }
        let pred = y + tr.unscale(&(t * ds));
        let mut res = tr.correct(&pred, &t);
        if res.is_none() && ds < 1e-5 {
            // at a corner of the path (a stiff stop closing, a slider starting to slip) the
            // corrector's plane can miss the new branch: a step in speed alone, solved by Newton at
            // that speed, gets round it when the branch beyond is a function of speed
            let dw = t[12].signum() * (1e-5 * tr.sw).max(ds * tr.sw);
            if let Some((x1, its)) = hb.solve_at_robust(y[12] + dw, &x_of(&y), tr.sx * 1e-6) {
                tr.newton += its;
                res = Some((y_of(&x1, y[12] + dw), its));
            }
        }
        let Some((y1, its)) = res else {
            ds *= 0.5;
            rejected += 1;
            if ds < ds_min {
                return Err(stalled(y[12]));
            }
            continue;
        };
        let Some(mut t1) = tr.tangent(&y1, &t) else {
            ds *= 0.5;
            rejected += 1;
            if ds < ds_min {
                return Err(stalled(y[12]));
            }
            continue;
        };
        if t1.dot(&t) < 0.0 {
            t1 = -t1;
        }
        if t1.dot(&t) < 0.97 && ds > 1e3 * ds_min {
            ds *= 0.5;
            rejected += 1;
            continue;
        }
        steps += 1;
        if t[12] * t1[12] < 0.0 {
            // a turning point between y and y1: locate it by a secant search on the step length
            let (yf, tf) = locate_fold(&mut tr, &y, &t, ds, t1[12]).unwrap_or((y1, t1));
            crossings(&mut tr, &y, &yf, speeds, &mut points)?;
            let xf = x_of(&yf);
            points.push(PathPoint { speed: yf[12], q: to_complex(&xf), stable: true, growth: f64::NAN, fold: true });
            crossings(&mut tr, &yf, &y1, speeds, &mut points)?;
            let _ = tf;
        } else {
            crossings(&mut tr, &y, &y1, speeds, &mut points)?;
        }
        y = y1;
        t = t1;
        tr.sx = tr.sx.max(x_of(&y).norm());
        if y[12] >= w_end {
            break;
        }
        if y[12] < w0 - 1e-9 * tr.sw {
            return Err(Error::Numerical(format!(
                "harmonic balance: the path turned back below the first speed {w0} rad/s; start the speeds lower"
            )));
        }
        ds = if its <= 3 { (ds * 1.5).min(ds_max) } else if its >= 7 { ds * 0.5 } else { ds };
    }
    assess_stability(hb, &mut points, i0);
    Ok(Path { points, steps, rejected, newton_iterations: tr.newton })
}

/// The Hill stability of every path point from `first` on (the points are independent: in
/// parallel; a point at speed 0 keeps its placeholder).
pub(super) fn assess_stability(hb: &HarmonicBalance, points: &mut [PathPoint], first: usize) {
    use rayon::prelude::*;
    if let Some(tail) = points.get_mut(first..) {
        tail.par_iter_mut().with_min_len(64).for_each(|p| {
            let (st, g) = hb.slow_flow_stability(&to_real(&p.q), p.speed);
            p.stable = st;
            p.growth = g;
        });
    }
}

/// The solution at the first speed: Newton from the stuck linear solution (every friction damper
/// at its mount stiffness), else from the slipping one (sliders absent).
pub(super) fn initial_solution(hb: &HarmonicBalance, w: f64) -> Option<(V12, usize)> {
    let f = hb.forcing(w);
    let (zr, zi) = hb.z_parts(w);
    let scale: f64 = 1e-12;
    let mut tries = Vec::new();
    let mut stuck_r = zr;
    let mut any = false;
    for fe in &hb.friction {
        if let Some(k) = fe.chain.mount_stiffness {
            stuck_r += fe.row.transpose() * fe.row * k;
            any = true;
        }
    }
    if any {
        tries.push(stuck_r);
    }
    tries.push(zr);
    for re in tries {
        let Ok(x) = tubdrum_core::harmonic::solve_complex6(&re, &zi, &f) else { continue };
        let g = to_real(&x);
        if let Some(s) = hb.solve_at_robust(w, &g, scale.max(g.norm() * 1e-6)) {
            return Some(s);
        }
    }
    None
}

/// Solves every requested speed strictly beyond ya's speed up to yb's (in the direction of
/// travel) by Newton at that speed from the linear interpolation between ya and yb.
pub(super) fn crossings(tr: &mut Tracer<'_>, ya: &V13, yb: &V13, speeds: &[f64], out: &mut Vec<PathPoint>) -> Result<()> {
    let (wa, wb) = (ya[12], yb[12]);
    if wa == wb {
        return Ok(());
    }
    let lo = wa.min(wb);
    let hi = wa.max(wb);
    let start = speeds.partition_point(|&w| w < lo);
    let end = speeds.partition_point(|&w| w <= hi);
    let sel: Vec<f64> = speeds
        .get(start..end)
        .unwrap_or(&[])
        .iter()
        .copied()
        .filter(|&w| if wb > wa { w > wa && w <= wb } else { w < wa && w >= wb })
        .collect();
    let ordered: Vec<f64> = if wb > wa { sel } else { sel.into_iter().rev().collect() };
    for w in ordered {
        let s = (w - wa) / (wb - wa);
        let guess = x_of(&(ya + (yb - ya) * s));
        let (x, its) = tr.hb.solve_at_robust(w, &guess, tr.sx * 1e-6).ok_or_else(|| no_solution(w))?;
        tr.newton += its;
        out.push(PathPoint { speed: w, q: to_complex(&x), stable: true, growth: f64::NAN, fold: false });
    }
    Ok(())
}

/// The fold between y (tangent t) and the step of length ds whose end tangent has ω component
/// `t_end`: secant iterations on the step length until the tangent's ω component vanishes.
pub(super) fn locate_fold(tr: &mut Tracer<'_>, y: &V13, t: &V13, ds: f64, t_end: f64) -> Option<(V13, V13)> {
    let (mut s0, mut f0) = (0.0, t[12]);
    let (mut s1, mut f1) = (ds, t_end);
    let mut best = None;
    for _ in 0..40 {
        let s = if f1 != f0 { s1 - f1 * (s1 - s0) / (f1 - f0) } else { 0.5 * (s0 + s1) };
        let s = if s > s0.min(s1) && s < s0.max(s1) { s } else { 0.5 * (s0 + s1) };
        let pred = *y + tr.unscale(&(*t * s));
        let (ys, _) = tr.correct(&pred, t)?;
        let mut ts = tr.tangent(&ys, t)?;
        if ts.dot(t) < 0.0 {
            ts = -ts;
        }
        let fs = ts[12];
        best = Some((ys, ts));
        if fs.abs() < 1e-10 || (s1 - s0).abs() < 1e-14 {
            break;
        }
        // keep the bracket (Illinois-style: replace the end with the same sign)
        if fs * f0 > 0.0 {
            s0 = s;
            f0 = fs;
            f1 *= 0.5;
        } else {
            s1 = s;
            f1 = fs;
            f0 *= 0.5;
        }
    }
    best
}

pub(super) fn no_solution(w: f64) -> Error {
    Error::Numerical(format!(
        "harmonic balance: Newton found no first-harmonic steady state at {w} rad/s ({:.3} rpm); a friction damper \
         with a rigid mount may be locked there (give it a `mount_stiffness`), or the speed grid is too coarse",
        w * 30.0 / std::f64::consts::PI
    ))
}

pub(super) fn stalled(w: f64) -> Error {
    Error::Numerical(format!(
        "harmonic balance: the continuation stalled at {w} rad/s ({:.3} rpm): the step length fell below its floor; \
         where a resonance is damped only by slipping friction the amplitude is unbounded when the forcing exceeds \
         the chain's largest first-harmonic force 4·F_f/π (give the dampers more friction or a dashpot)",
        w * 30.0 / std::f64::consts::PI
    ))
}


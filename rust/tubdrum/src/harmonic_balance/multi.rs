//! Multi-harmonic balance of the large-motion model by alternating frequency–time (AFT): the
//! steady state with friction dampers without the two approximations of the first-harmonic
//! balance (docs/theory.md, "Steady state with friction"), the linearised structure and the single
//! harmonic.
//!
//! At a constant speed ω the steady pose is periodic in the drum angle θ = ω·t. It is sought as
//!
//! q(θ) = q_s + c₀ + Σ_{h=1..H} (a_h·cos hθ + b_h·sin hθ),
//!
//! 6·(2H + 1) real unknowns x = [c₀, a₁, b₁, …, a_H, b_H] (m, rad), about the static equilibrium
//! q_s. The residual is formed in time at N equally spaced angles θ_j = 2π·j/N:
//!
//! - from the series, q_j, q̇_j = ω·∂q/∂θ and q̈_j = ω²·∂²q/∂θ² (exact derivatives);
//! - every friction slider is return-mapped ([`tubdrum_core::friction::Contacts::evaluate`]) along
//!   the sampled state for two periods from relaxed at q_s; the second period's forces are the
//!   periodic loop's (a Jenkins element is on its Masing loop after one full cycle; an element that
//!   never slips keeps the relaxed slider, as a run from rest at q_s does);
//! - the exact model's acceleration f_j = f(q_j, q̇_j; θ_j, ω) with the sliders' and stops' wrench
//!   ([`tubdrum_core::large_motion::acceleration_with`]) gives r_j = q̈_j − f_j, m/s² and rad/s²;
//! - the balance is its Galerkin projection on the series' basis:
//!   R₀ = (1/N)·Σ r_j, R_{a,h} = (2/N)·Σ r_j·cos hθ_j, R_{b,h} = (2/N)·Σ r_j·sin hθ_j.
//!
//! So the balance contains everything a long constant-speed time run of the exact model contains
//! (finite rotations, element geometry, gravity, the rotating point masses, the friction loops'
//! higher harmonics, the stops' contact when asked), and converges to the run's periodic orbit as H
//! and N grow. Newton solves it with a forward-difference Jacobian (the residual is continuous but
//! only piecewise smooth in x: the return mapping switches between sticking and slipping), updated
//! by Broyden's rank-one formula between speeds and refreshed when a step reduces ‖R‖ by less than
//! half, with a backtracking line search on ‖R‖. The first harmonic X₁ = a₁ − i·b₁ and every
//! output follow the linear response's convention q = Re(X·e^{iθ}).

use crate::cancel::Cancel;
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};
use tubdrum_core::friction::{ContactForces, Contacts, Sliders};
use tubdrum_core::large_motion::{acceleration_with, point_position, Drive};
use tubdrum_core::model::MAX_DAMPERS;
use tubdrum_core::{Complex, CVec3, CVec6, Vec3, Vec6};

/// The most harmonics a balance takes.
pub const MAX_HARMONICS: usize = 15;
/// Samples per period for H harmonics: 32·H, at least 64 (the friction loops' kinks put energy in
/// every harmonic; this keeps their aliasing into the balanced ones below 1e-4 of the first on the
/// shipped friction machine, see the tests).
pub fn default_samples(harmonics: usize) -> usize {
    (32 * harmonics).max(64)
}
/// Newton iterations at one speed before it gives up.
const MAX_ITERATIONS: usize = 60;
/// Convergence: ‖R‖ ≤ this × ‖R‖ at q = q_s (the unbalance's forcing at that speed).
const RESIDUAL_TOLERANCE: f64 = 1e-10;
/// A state is converged when ‖R‖ ≤ this × ‖R‖ at q = q_s (Newton stalled short of the tolerance
/// at a kink of the residual).
pub const CONVERGED: f64 = 1e-8;
/// A stalled Newton's best state is still returned, flagged (its `residual` above [`CONVERGED`]),
/// when ‖R‖ ≤ this × ‖R‖ at q = q_s; else the solve fails.
const STALL_LIMIT: f64 = 1e-4;

/// One converged periodic state.
#[derive(Clone, Debug)]
pub struct Solution {
    /// ω, rad/s.
    pub speed: f64,
    /// x = [c₀, a₁, b₁, …, a_H, b_H] (module docs), m and rad.
    pub x: Vec<f64>,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Jacobians formed by finite differences.
    pub jacobians: usize,
    /// ‖R‖ relative to ‖R‖ at q = q_s.
    pub residual: f64,
}

impl Solution {
    /// The complex amplitude of harmonic h of q (h = 0: the mean offset c₀ from q_s, real).
    pub fn harmonic(&self, h: usize) -> CVec6<f64> {
        harmonic_of(&self.x, h)
    }
}

fn harmonic_of(x: &[f64], h: usize) -> CVec6<f64> {
    let mut z = CVec6::from_element(Complex::new(0.0, 0.0));
    for (i, zi) in z.iter_mut().enumerate() {
        *zi = if h == 0 {
            Complex::new(x.get(i).copied().unwrap_or(0.0), 0.0)
        } else {
            let a = x.get(6 * (2 * h - 1) + i).copied().unwrap_or(0.0);
            let b = x.get(6 * (2 * h) + i).copied().unwrap_or(0.0);
            Complex::new(a, -b)
        };
    }
    z
}

/// The sampled state of one period.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// θ_j, rad.
    pub theta: f64,
    /// The pose q_j (m, rad, from the drawn configuration).
    pub q: Vec6<f64>,
    /// q̇_j.
    pub qdot: Vec6<f64>,
    /// q̈_j.
    pub qddot: Vec6<f64>,
}

/// The multi-harmonic balance of one machine (module docs).
#[derive(Clone, Debug)]
pub struct MultiHarmonic {
    model: tubdrum_core::Machine<f64>,
    contacts: Contacts<f64>,
    q_s: Vec6<f64>,
    harmonics: usize,
    samples: usize,
    /// cos hθ_j and sin hθ_j, sample-major (j·H + h − 1).
    cos: Vec<f64>,
    sin: Vec<f64>,
}

impl MultiHarmonic {
    /// The balance of `model` (its large-motion data: element lengths, unbalance masses) with
    /// `harmonics` harmonics and `samples` samples per period; `stops`: the end stops' contact is
    /// part of it (else, as in the linear analyses, they only set clearance margins). Errors name
    /// `harmonics` or `samples` when out of range, and the model's missing large-motion data.
    pub fn new(model: &tubdrum_core::Machine<f64>, harmonics: usize, samples: usize, stops: bool) -> Result<Self> {
        if !(1..=MAX_HARMONICS).contains(&harmonics) {
            return Err(Error::argument(
                "harmonics",
                format!("must be an integer from 1 to {MAX_HARMONICS} (got {harmonics}); 1 is the first-harmonic balance"),
            ));
        }
        if samples < 4 * harmonics + 2 || samples > 1 << 14 {
            return Err(Error::argument(
                "samples",
                format!("must be from 4·harmonics + 2 = {} to 16384 per period (got {samples})", 4 * harmonics + 2),
            ));
        }
        tubdrum_core::large_motion::require_large_motion(model)?;
        let model = if stops { *model } else { model.without_stops() };
        let q_s = model.equilibrium.map(|e| e.pose).unwrap_or_else(Vec6::zeros);
        let contacts = Contacts::new(&model, &q_s);
        let mut cos = Vec::with_capacity(samples * harmonics);
        let mut sin = Vec::with_capacity(samples * harmonics);
        for j in 0..samples {
            let th = 2.0 * std::f64::consts::PI * j as f64 / samples as f64;
            for h in 1..=harmonics {
                let (s, c) = (h as f64 * th).sin_cos();
                cos.push(c);
                sin.push(s);
            }
        }
        Ok(MultiHarmonic { model, contacts, q_s, harmonics, samples, cos, sin })
    }

    /// H.
    pub fn harmonics(&self) -> usize {
        self.harmonics
    }

    /// N, samples per period.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The number of real unknowns, 6·(2H + 1).
    pub fn unknowns(&self) -> usize {
        6 * (2 * self.harmonics + 1)
    }

    /// q_s, the static equilibrium the series is taken about.
    pub fn equilibrium(&self) -> Vec6<f64> {
        self.q_s
    }

    /// x with the first harmonic X₁ and nothing else (the first-harmonic balance's point as a seed).
    pub fn seed(&self, x1: &CVec6<f64>) -> Vec<f64> {
        let mut x = vec![0.0; self.unknowns()];
        for (i, z) in x1.iter().enumerate() {
            if let Some(a) = x.get_mut(6 + i) {
                *a = z.re;
            }
            if let Some(b) = x.get_mut(12 + i) {
                *b = -z.im;
            }
        }
        x
    }

    /// The state at sample j of the series x at speed ω.
    #[inline]
    fn sample(&self, x: &[f64], j: usize, w: f64) -> Sample {
        let mut q = self.q_s;
        let mut dq = Vec6::zeros();
        let mut ddq = Vec6::zeros();
        for i in 0..6 {
            q[i] += x.get(i).copied().unwrap_or(0.0);
        }
        let base = j * self.harmonics;
        for h in 1..=self.harmonics {
            let (c, s) = (self.cos.get(base + h - 1).copied().unwrap_or(1.0), self.sin.get(base + h - 1).copied().unwrap_or(0.0));
            let hf = h as f64;
            let (ia, ib) = (6 * (2 * h - 1), 6 * (2 * h));
            for i in 0..6 {
                let a = x.get(ia + i).copied().unwrap_or(0.0);
                let b = x.get(ib + i).copied().unwrap_or(0.0);
                q[i] += a * c + b * s;
                dq[i] += hf * (b * c - a * s);
                ddq[i] -= hf * hf * (a * c + b * s);
            }
        }
        let theta = 2.0 * std::f64::consts::PI * j as f64 / self.samples as f64;
        Sample { theta, q, qdot: dq * w, qddot: ddq * (w * w) }
    }

    /// Walks one periodic period of x at speed ω: the sliders return-mapped over a first period,
    /// then `visit(j, sample, forces)` at every sample of the second.
    pub fn walk(&self, x: &[f64], w: f64, mut visit: impl FnMut(usize, &Sample, &ContactForces<f64>)) {
        let mut sliders: Sliders<f64> = [0.0; MAX_DAMPERS];
        let friction = self.contacts.laws().iter().any(Option::is_some);
        if friction {
            for j in 0..self.samples {
                let s = self.sample(x, j, w);
                sliders = self.contacts.evaluate(&self.model, &s.q, &s.qdot, &sliders).sliders;
            }
        }
        for j in 0..self.samples {
            let s = self.sample(x, j, w);
            let cf = self.contacts.evaluate(&self.model, &s.q, &s.qdot, &sliders);
            sliders = cf.sliders;
            visit(j, &s, &cf);
        }
    }

    /// R(x, ω) into `out` (module docs), m/s² and rad/s²; NaN where the model cannot be evaluated
    /// (gimbal lock).
    pub fn residual(&self, x: &[f64], w: f64, out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        let mut failed = false;
        self.walk(x, w, |j, s, cf| {
            let drive = Drive { theta: s.theta, omega: w, omegadot: 0.0 };
            let f = match acceleration_with(&self.model, &s.q, &s.qdot, &drive, &cf.wrench) {
                Ok(f) => f,
                Err(_) => {
                    failed = true;
                    return;
                }
            };
            self.accumulate(j, &(s.qddot - f), out);
        });
        if failed {
            out.iter_mut().for_each(|v| *v = f64::NAN);
        }
    }

    fn residual_vec(&self, x: &[f64], w: f64) -> DVector<f64> {
        let mut r = DVector::zeros(self.unknowns());
        self.residual(x, w, r.as_mut_slice());
        r
    }

    /// ∂R/∂x by forward differences at (x, ω) with R(x) = r, its columns in parallel (each a
    /// whole residual: the sliders' history couples every sample to the perturbed coefficient).
    pub fn jacobian(&self, x: &[f64], w: f64, r: &DVector<f64>) -> DMatrix<f64> {
        use rayon::prelude::*;
        let n = self.unknowns();
        let scale = x.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-9);
        let cols: Vec<DVector<f64>> = (0..n)
            .into_par_iter()
            .map_init(
                || (x.to_vec(), DVector::zeros(n)),
                |(xp, rp), k| {
                    let xk = x.get(k).copied().unwrap_or(0.0);
                    let h = 1e-7 * xk.abs().max(1e-2 * scale);
                    if let Some(v) = xp.get_mut(k) {
                        *v = xk + h;
                    }
                    self.residual(xp, w, rp.as_mut_slice());
                    if let Some(v) = xp.get_mut(k) {
                        *v = xk;
                    }
                    (&*rp - r) / h
                },
            )
            .collect();
        DMatrix::from_columns(&cols)
    }

    /// The periodic state at speed ω by Newton from `guess` (module docs), reusing and updating
    /// `jac` (`None`: formed here). Errors when Newton does not converge.
    pub fn solve_at(&self, w: f64, guess: &[f64], jac: &mut Option<DMatrix<f64>>) -> Result<Solution> {
        let n = self.unknowns();
        let zero = vec![0.0; n];
        let r_ref = self.residual_vec(&zero, w).norm();
        if !r_ref.is_finite() {
            return Err(not_converged(w, "the model cannot be evaluated at the static equilibrium"));
        }
        if r_ref == 0.0 {
            return Ok(Solution { speed: w, x: zero, iterations: 0, jacobians: 0, residual: 0.0 });
        }
        let tol = RESIDUAL_TOLERANCE * r_ref;
        let mut x = DVector::from_column_slice(guess);
        if x.len() != n {
            x = DVector::zeros(n);
        }
        let mut r = self.residual_vec(x.as_slice(), w);
        let mut rn = r.norm();
        if !rn.is_finite() {
            x = DVector::zeros(n);
            r = self.residual_vec(x.as_slice(), w);
            rn = r.norm();
        }
        let mut jacobians = 0;
        let mut fresh = false;
        if jac.as_ref().map(|j| j.nrows()) != Some(n) {
            *jac = Some(self.jacobian(x.as_slice(), w, &r));
            jacobians += 1;
            fresh = true;
        }
        for it in 0..MAX_ITERATIONS {
            if rn <= tol {
                return Ok(Solution { speed: w, x: x.as_slice().to_vec(), iterations: it, jacobians, residual: rn / r_ref });
            }
            let Some(j) = jac.as_ref() else { break };
            let step = j.clone().lu().solve(&(-&r));
            let accepted = step.and_then(|dx| {
                let mut lam = 1.0;
                for _ in 0..10 {
                    let xt = &x + &dx * lam;
                    let rt = self.residual_vec(xt.as_slice(), w);
                    let rtn = rt.norm();
                    if rtn.is_finite() && rtn < (1.0 - 1e-4 * lam) * rn {
                        return Some((xt, rt, rtn));
                    }
                    lam *= 0.5;
                }
                None
            });
            match accepted {
                Some((xt, rt, rtn)) => {
                    let s = &xt - &x;
                    let ss = s.dot(&s);
                    let slow = rtn > 0.5 * rn;
                    if slow {
                        *jac = Some(self.jacobian(xt.as_slice(), w, &rt));
                        jacobians += 1;
                        fresh = true;
                    } else if ss > 0.0 {
                        if let Some(j) = jac.as_mut() {
                            let y = &rt - &r;
                            let u = (y - &*j * &s) / ss;
                            *j += u * s.transpose();
                        }
                        fresh = false;
                    }
                    x = xt;
                    r = rt;
                    rn = rtn;
                }
                None if !fresh => {
                    *jac = Some(self.jacobian(x.as_slice(), w, &r));
                    jacobians += 1;
                    fresh = true;
                }
                None => {
                    // Newton's direction does not reduce ‖R‖ even with a fresh Jacobian (a kink of the
                    // piecewise-smooth residual, a sample switching between sticking and slipping):
                    // Levenberg–Marquardt steps, which turn towards steepest descent as μ grows
                    if let Some((xt, rt, rtn)) = self.levenberg_step(jac.as_ref(), &x, &r, rn, w) {
                        x = xt;
                        r = rt;
                        rn = rtn;
                        *jac = Some(self.jacobian(x.as_slice(), w, &r));
                        jacobians += 1;
                        continue;
                    }
                    if rn <= STALL_LIMIT * r_ref {
                        // stalled short of the tolerance at a kink: the best state, its residual
                        // reported (the caller tries other guesses and results flag it)
                        return Ok(Solution { speed: w, x: x.as_slice().to_vec(), iterations: it, jacobians, residual: rn / r_ref });
                    }
                    return Err(not_converged(
                        w,
                        &format!("Newton stalled at a relative residual {:.1e} after {it} iterations", rn / r_ref),
                    ));
                }
            }
        }
        if rn <= STALL_LIMIT * r_ref {
            return Ok(Solution { speed: w, x: x.as_slice().to_vec(), iterations: MAX_ITERATIONS, jacobians, residual: rn / r_ref });
        }
        Err(not_converged(w, &format!("no convergence in {MAX_ITERATIONS} iterations (relative residual {:.1e})", rn / r_ref)))
    }

    /// A Levenberg–Marquardt step (JᵀJ + μ·max diag(JᵀJ)·I)·Δx = −Jᵀ·R for μ = 1e-8 … 1 in turn:
    /// the first that reduces ‖R‖.
    fn levenberg_step(
        &self,
        jac: Option<&DMatrix<f64>>,
        x: &DVector<f64>,
        r: &DVector<f64>,
        rn: f64,
        w: f64,
    ) -> Option<(DVector<f64>, DVector<f64>, f64)> {
        let j = jac?;
        let jt = j.transpose();
        let a = &jt * j;
        let g = &jt * r;
        let d = a.diagonal().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for mu in [1e-8, 1e-6, 1e-4, 1e-2, 1.0] {
            let m = a.clone() + DMatrix::identity(a.nrows(), a.ncols()) * (mu * d);
            let Some(ch) = m.cholesky() else { continue };
            let xt = x + ch.solve(&(-&g));
            let rt = self.residual_vec(xt.as_slice(), w);
            let rtn = rt.norm();
            if rtn.is_finite() && rtn < rn * (1.0 - 1e-6) {
                return Some((xt, rt, rtn));
            }
        }
        None
    }

    /// The periodic states along a first-harmonic path: at each (ω, X₁) in order, Newton from the
    /// previous point's state, halving the speed step (up to 3 times) where that fails. Where the
    /// exact model folds past the last state's branch, Newton has nothing near to converge to: then
    /// `relax(ω, previous)` is asked for a guess (the series of a time run at ω started from the
    /// previous state, which settles on the branch a slow run-up reaches), and last X₁ alone; the
    /// lowest residual is kept. `None` where every guess failed (the next point starts from the
    /// last state found): results leave such speeds out and name them.
    pub fn follow(
        &self,
        path: &[(f64, CVec6<f64>)],
        relax: &dyn Fn(f64, &Solution) -> Option<Vec<f64>>,
        cancel: Cancel<'_>,
    ) -> Result<Vec<Option<Solution>>> {
        let mut out: Vec<Option<Solution>> = Vec::with_capacity(path.len());
        let mut last: Option<Solution> = None;
        let mut jac = None;
        for (w, x1) in path {
            cancel.check()?;
            let mut best = match &last {
                Some(prev) => self.step_to(prev, *w, &mut jac, 3),
                None => self.solve_at(*w, &self.seed(x1), &mut jac),
            };
            let converged = |r: &Result<Solution>| r.as_ref().is_ok_and(|s| s.residual <= CONVERGED);
            if !converged(&best) {
                // other guesses: a settling run of the exact model from the last state, then X₁ alone
                let mut candidates = Vec::new();
                if let Some(g) = last.as_ref().and_then(|prev| relax(*w, prev)) {
                    jac = None;
                    candidates.push(self.solve_at(*w, &g, &mut jac));
                }
                if !candidates.iter().any(converged) {
                    jac = None;
                    candidates.push(self.solve_at(*w, &self.seed(x1), &mut jac));
                }
                for c in candidates {
                    let better = match (&c, &best) {
                        (Ok(a), Ok(b)) => a.residual < b.residual,
                        (Ok(_), Err(_)) => true,
                        _ => false,
                    };
                    if better {
                        best = c;
                    }
                }
            }
            let sol = best.ok();
            if sol.is_none() {
                jac = None;
            }
            if let Some(s) = &sol {
                last = Some(s.clone());
            }
            out.push(sol);
            cancel.advance(1);
        }
        Ok(out)
    }

    /// The state of solution `s` at θ = 0: (q − q_s, q̇) (m, rad; m/s, rad/s).
    pub fn initial_state(&self, s: &Solution) -> (Vec6<f64>, Vec6<f64>) {
        let z = self.sample(&s.x, 0, s.speed);
        (z.q - self.q_s, z.qdot)
    }

    /// The series x of a sampled period: `poses[j]` the pose at θ_j = 2π·j/N (N = [`Self::samples`]).
    pub fn series_of(&self, poses: &[Vec6<f64>]) -> Vec<f64> {
        let mut x = vec![0.0; self.unknowns()];
        for (j, p) in poses.iter().enumerate().take(self.samples) {
            self.accumulate(j, &(p - self.q_s), &mut x);
        }
        x
    }

    /// Adds sample j of a periodic 6-vector signal y to its series coefficients `out` (the layout
    /// of x): y/N to the mean, 2·y·cos hθ_j/N and 2·y·sin hθ_j/N to harmonic h.
    fn accumulate(&self, j: usize, y: &Vec6<f64>, out: &mut [f64]) {
        let n = self.samples as f64;
        let base = j * self.harmonics;
        for i in 0..6 {
            if let Some(o) = out.get_mut(i) {
                *o += y[i] / n;
            }
        }
        for h in 1..=self.harmonics {
            let c = self.cos.get(base + h - 1).copied().unwrap_or(0.0) * 2.0 / n;
            let sn = self.sin.get(base + h - 1).copied().unwrap_or(0.0) * 2.0 / n;
            let (ia, ib) = (6 * (2 * h - 1), 6 * (2 * h));
            for i in 0..6 {
                if let Some(o) = out.get_mut(ia + i) {
                    *o += y[i] * c;
                }
                if let Some(o) = out.get_mut(ib + i) {
                    *o += y[i] * sn;
                }
            }
        }
    }

    /// The state at speed w by Newton from `from`, or through the midpoint speed when that fails
    /// (`depth` more halvings).
    fn step_to(&self, from: &Solution, w: f64, jac: &mut Option<DMatrix<f64>>, depth: u32) -> Result<Solution> {
        match self.solve_at(w, &from.x, jac) {
            Ok(s) if s.residual <= CONVERGED || depth == 0 => Ok(s),
            Err(e) if depth == 0 => Err(e),
            _ => {
                *jac = None;
                let mid = self.step_to(from, 0.5 * (from.speed + w), jac, depth - 1)?;
                let mut s = self.step_to(&mid, w, jac, depth - 1)?;
                s.iterations += mid.iterations;
                s.jacobians += mid.jacobians;
                Ok(s)
            }
        }
    }

    /// The harmonics h = 0..H of tub point a's displacement p(a)(θ) − p_s(a) (m, world axes;
    /// h = 0 the mean offset, real), from the exact point kinematics p(a) = r + R·a over the samples.
    pub fn point_harmonics(&self, x: &[f64], a: &Vec3<f64>) -> Vec<CVec3<f64>> {
        let p_s = point_position(&self.q_s, a);
        let mut acc = vec![CVec3::from_element(Complex::new(0.0, 0.0)); self.harmonics + 1];
        for j in 0..self.samples {
            let s = self.sample(x, j, 1.0);
            let u = point_position(&s.q, a) - p_s;
            self.project(j, &[u.x, u.y, u.z], &mut acc);
        }
        acc
    }

    /// Accumulates sample j of a real signal y into its harmonics (h = 0 mean, h ≥ 1 as A − i·B).
    fn project<const D: usize>(&self, j: usize, y: &[f64; D], acc: &mut [nalgebra::SVector<Complex<f64>, D>]) {
        let n = self.samples as f64;
        let base = j * self.harmonics;
        for (h, z) in acc.iter_mut().enumerate() {
            let (c, s) = if h == 0 {
                (0.5, 0.0)
            } else {
                (
                    self.cos.get(base + h - 1).copied().unwrap_or(0.0),
                    self.sin.get(base + h - 1).copied().unwrap_or(0.0),
                )
            };
            for (zi, yi) in z.iter_mut().zip(y.iter()) {
                *zi += Complex::new(c, -s) * (2.0 * yi / n);
            }
        }
    }

    /// The first harmonic of every support's force on the cabinet (the negative of its force on
    /// the tub; springs, then dampers, each friction damper with its chain; N, world axes), and
    /// the totals Σ F and Σ rᵢ × Fᵢ about O (rᵢ the drawn attachment point), at speed ω.
    pub fn support_first_harmonics(&self, x: &[f64], w: f64) -> (Vec<CVec3<f64>>, CVec3<f64>, CVec3<f64>) {
        let ns = self.model.springs().len();
        let nd = self.model.dampers().len();
        let zero = CVec3::from_element(Complex::new(0.0, 0.0));
        let mut acc = vec![[zero, zero]; ns + nd];
        let mut springs = vec![(0.0, Vec3::zeros()); ns];
        let mut dashpots = vec![Vec3::zeros(); nd];
        self.walk(x, w, |j, s, cf| {
            tubdrum_core::large_motion::spring_forces(&self.model, &s.q, &mut springs);
            tubdrum_core::large_motion::damper_forces(&self.model, &s.q, &s.qdot, &mut dashpots);
            let r = s.q.fixed_rows::<3>(0).into_owned();
            let rot = tubdrum_core::large_motion::rotation_matrix(&s.q.fixed_rows::<3>(3).into_owned());
            for (i, slot) in acc.iter_mut().enumerate() {
                let f = if i < ns {
                    springs.get(i).map(|v| v.1).unwrap_or_else(Vec3::zeros)
                } else {
                    let k = i - ns;
                    let dash = dashpots.get(k).copied().unwrap_or_else(Vec3::zeros);
                    match (self.contacts.laws().get(k).copied().flatten(), self.model.dampers().get(k)) {
                        (Some(_), Some(e)) => {
                            // the whole damper's tension (chain + dashpot) along its axis
                            let p = r + rot * e.attach;
                            let axis = e.world_end().map(|b| b - p).filter(|d| d.norm() > 0.0).map(|d| d.normalize());
                            let t = cf.damper_forces.get(k).copied().unwrap_or(0.0);
                            axis.map(|ehat| ehat * t).unwrap_or(dash)
                        }
                        _ => dash,
                    }
                };
                let mut h = [slot[0], slot[1]];
                self.project(j, &[-f.x, -f.y, -f.z], &mut h);
                *slot = h;
            }
        });
        let forces: Vec<CVec3<f64>> = acc.iter().map(|h| h[1]).collect();
        let mut total = zero;
        let mut moment = zero;
        let attach = self.model.springs().iter().chain(self.model.dampers().iter()).map(|e| e.attach);
        for (f, r) in forces.iter().zip(attach) {
            total += f;
            let rc = r.map(|v| Complex::new(v, 0.0));
            moment += rc.cross(f);
        }
        (forces, total, moment)
    }

    /// The first-harmonic amplitude |Δℓ₁| of every friction damper's elongation (m), in damper order
    /// of the friction dampers.
    pub fn elongation_amplitudes(&self, x: &[f64], w: f64) -> Vec<f64> {
        let idx: Vec<usize> = self.contacts.laws().iter().enumerate().filter(|(_, l)| l.is_some()).map(|(i, _)| i).collect();
        let mut acc = vec![nalgebra::SVector::<Complex<f64>, 1>::zeros(); 2 * idx.len()];
        for j in 0..self.samples {
            let s = self.sample(x, j, w);
            let (dk, _) = self.contacts.kinematics(&self.model, &s.q, &s.qdot);
            for (n, &i) in idx.iter().enumerate() {
                let dl = dk.get(i).map(|v| v.0).unwrap_or(0.0);
                if let Some(h) = acc.get_mut(2 * n..2 * n + 2) {
                    self.project(j, &[dl], h);
                }
            }
        }
        idx.iter().enumerate().map(|(n, _)| acc.get(2 * n + 1).map(|z| z[0].norm()).unwrap_or(0.0)).collect()
    }
}

fn not_converged(w: f64, why: &str) -> Error {
    Error::Numerical(format!(
        "the multi-harmonic balance did not converge at {:.2} rpm: {why}; try fewer harmonics or more samples, \
         or harmonics=1 (the first-harmonic balance)",
        w * 60.0 / (2.0 * std::f64::consts::PI)
    ))
}

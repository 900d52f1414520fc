//! Steady state with friction dampers: first-harmonic balance, continued in speed by
//! pseudo-arc-length (docs/theory.md, "Steady state with friction").
//!
//! The machine is linearised about q_s with every friction damper's slider removed (its dashpot
//! kept): Z(ω) = A − ω²·M + iω·(G(ω) + D). Each friction damper j adds its Jenkins chain (slider
//! F_f in series with the mount k_m) along its axis as the describing function
//! K_j(|a_j|) = k_eq + i·k_q of its elongation amplitude a_j = J_j·X ([`tubdrum_core::describing`]),
//! J_j = êᵀ·∂p(r_j)/∂q the damper's linear axial row (ê the unit vector from the tub point to the
//! damper's world end). The first harmonic X (q = Re(X·e^{iωt}), 0-to-peak) solves
//!
//! R(X, ω) = Z(ω)·X + Σ_j J_jᵀ·K_j(|J_j·X|)·J_j·X − F(ω) = 0,  F(ω) = ω²·F₁ + F_g
//!
//! (F₁ the unbalances' forcing shape, F_g the unbalances' weight moment with gravity): 6 complex,
//! i.e. 12 real equations in 12 real unknowns (Re X, Im X), not complex-analytic because of |a|.
//! Newton uses the analytic Jacobian: dR = Z·dX + Σ Jᵀ·[K·J·dX + a·K'(|a|)·Re(ā·J·dX)/|a|], and
//! ∂R/∂ω = (−2ω·M + i·(D + 2ω·G₁))·X − 2ω·F₁ (G(ω) = ω·G₁).
//!
//! **Continuation.** The path (X, ω) is followed by pseudo-arc-length in scaled variables
//! (X/s_x, ω/s_ω): predictor along the unit tangent t (the null vector of [R_X R_ω], oriented like
//! the previous one), corrector on R = 0 and tᵀ·(y − y_pred) = 0 (the bordered 13×13 system,
//! regular at a fold), step length adapted to the corrector's iterations and the turn of the
//! tangent. Every requested speed the path crosses (in either direction) is solved exactly by
//! Newton at that speed from the interpolated path; a turning point (the tangent's ω component
//! changes sign) is located by a secant search and reported as a fold. So on a path without folds
//! the points are exactly the requested speeds; through a fold the path visits the speeds between
//! the two folds three times (up, back, up).
//!
//! **Stability** (per point): the slow flow of the first harmonic. A perturbation of the slowly
//! varying amplitude, q = Re((X + δX(t))·e^{iωt}), obeys M·δẌ + (2iω·M + G(ω) + D)·δẊ + R_X·δX = 0
//! in real form (the friction forces' dependence on δẊ neglected, as the describing function is
//! rate independent): Hill's method truncated to the first harmonic ([`HarmonicBalance::stability`],
//! 24 eigenvalues, of which those with |Im λ| < ω are kept: a mode s = −σ + iΩ appears as s − iω
//! and its conjugate, |Im λ| = |Ω − ω|, while the copies from s̄ at |Im λ| = Ω + ω are the
//! truncation's artefacts, and a hysteretic describing function i·k_q even gives them negative
//! damping). The paths report the slow flow ([`HarmonicBalance::slow_flow_stability`]): the same
//! problem with M·δẌ left out (first-order averaging), the 12 eigenvalues of −B⁻¹·R_X with B the
//! real form of 2iω·M + G + D, a quarter of the cost, and on the linear part always stable
//! (Re λ = −c·(k + mω²)/|B|² for one DOF). The two agree point by point on the tests' paths, folds
//! included (`tests/harmonic_balance.rs`). A point is stable when every eigenvalue has
//! Re λ < 1e-9·ω; at a fold det R_X = 0 and a real eigenvalue crosses zero, so the branch between
//! two folds is unstable.

use crate::harmonic::mapped_amplitude;
use nalgebra::{RowVector6, SMatrix, SVector};
use tubdrum_core::describing::Jenkins;
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::{Complex, CVec3, CVec6, Mat6, Vec3};

mod continuation;
pub mod multi;
mod response;

pub use continuation::*;
pub use response::*;

type V12 = SVector<f64, 12>;
type M12 = SMatrix<f64, 12, 12>;
type V13 = SVector<f64, 13>;
type M13 = SMatrix<f64, 13, 13>;

/// Names the model that produced a harmonic-balance result.
pub const MODEL_NAME: &str = "harmonic-balance";

/// One friction damper as the harmonic balance sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionElement {
    /// Index of the damper among the machine's dampers (file order).
    pub damper: usize,
    /// The slider-and-mount chain.
    pub chain: Jenkins<f64>,
    /// J = êᵀ·∂p(r)/∂q: the damper's elongation per unit q (m/m, m/rad).
    pub row: RowVector6<f64>,
    /// ê: unit vector along the damper's axis (tub point → world end), world axes.
    pub direction: Vec3<f64>,
}

/// An end stop as the harmonic balance sees it (docs/theory.md, "End stops and clearance"): a
/// tub point whose displacement is u = u_s + ∂p/∂q·q (u_s its static displacement from the drawn
/// configuration), closing a gap c radially in the world XZ plane (`normal` None) or along a unit
/// normal towards the wall; contact force max(0, k_c·δ + c_c·δ̇) while the penetration δ > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopElement {
    /// ∂p(a)/∂q at q_s (or T(a)).
    pub map: nalgebra::Matrix3x6<f64>,
    /// u_s, m.
    pub offset: Vec3<f64>,
    /// `None`: radial; else the unit normal towards the wall.
    pub normal: Option<Vec3<f64>>,
    /// c, m.
    pub clearance: f64,
    /// k_c, N/m.
    pub stiffness: f64,
    /// c_c, N·s/m.
    pub damping: f64,
}

impl StopElement {
    /// `false` when the orbit of complex amplitude `u` cannot reach the gap even grown by `margin`:
    /// |u_s| + Σ|u_i| bounds the displacement along any axis.
    pub fn may_touch(&self, u: &CVec3<f64>, margin: f64) -> bool {
        let reach = match self.normal {
            Some(n) => self.offset.dot(&n).abs() + (0..3).map(|i| u[i].norm() * n[i].abs()).sum::<f64>(),
            None => {
                let ax = self.offset.x.abs() + u[0].norm();
                let az = self.offset.z.abs() + u[2].norm();
                (ax * ax + az * az).sqrt()
            }
        };
        reach * margin > self.clearance
    }
}

/// The machine's end stops for the harmonic balance.
pub fn stop_elements(model: &tubdrum_core::Machine<f64>) -> Vec<StopElement> {
    model
        .stops()
        .iter()
        .map(|st| {
            let offset = match &model.equilibrium {
                Some(eq) => tubdrum_core::large_motion::point_position(&eq.pose, &st.attach) - st.attach,
                None => Vec3::zeros(),
            };
            StopElement {
                map: model.point_map(&st.attach),
                offset,
                normal: st.normal,
                clearance: st.clearance,
                stiffness: st.stiffness,
                damping: st.damping,
            }
        })
        .collect()
}

/// Gap samples per revolution that locate a stop's contact arcs on the 1× orbit.
pub const STOP_SAMPLES: usize = 64;

/// Each damper's Jenkins chain (`None`: an ordinary damper), in file order.
pub fn chains(model: &tubdrum_core::Machine<f64>) -> Vec<Option<Jenkins<f64>>> {
    model
        .dampers()
        .iter()
        .map(|e| e.friction.map(|f| Jenkins { force: f.force, mount_stiffness: f.mount_stiffness }))
        .collect()
}

/// The friction dampers of a linearised model, from each damper's chain (`None`: an ordinary
/// damper). `chains` is indexed like the model's dampers (see [`chains`]).
pub fn friction_elements(model: &tubdrum_core::Machine<f64>, chains: &[Option<Jenkins<f64>>]) -> Vec<FrictionElement> {
    let pose = model.equilibrium.as_ref().map(|e| e.pose);
    let mut out = Vec::new();
    for (i, (e, ch)) in model.dampers().iter().zip(chains.iter()).enumerate() {
        let Some(chain) = ch else { continue };
        let dir = match (pose, e.world_end()) {
            (Some(q), Some(b)) => {
                let p = tubdrum_core::large_motion::point_position(&q, &e.attach);
                let d = b - p;
                let n = d.norm();
                if n > 0.0 {
                    d / n
                } else {
                    e.direction
                }
            }
            _ => e.direction,
        };
        let row = dir.transpose() * e.transfer;
        out.push(FrictionElement { damper: i, chain: *chain, row, direction: dir });
    }
    out
}

#[inline]
fn to_real(x: &CVec6<f64>) -> V12 {
    let mut v = V12::zeros();
    for (i, z) in x.iter().enumerate() {
        v[i] = z.re;
        v[i + 6] = z.im;
    }
    v
}

#[inline]
fn to_complex(v: &V12) -> CVec6<f64> {
    CVec6::from_fn(|i, _| Complex::new(v[i], v[i + 6]))
}

/// Real form [[P, −Q], [Q, P]] of P + i·Q.
fn real_form(p: &Mat6<f64>, q: &Mat6<f64>) -> M12 {
    let mut m = M12::zeros();
    m.fixed_view_mut::<6, 6>(0, 0).copy_from(p);
    m.fixed_view_mut::<6, 6>(0, 6).copy_from(&(-q));
    m.fixed_view_mut::<6, 6>(6, 0).copy_from(q);
    m.fixed_view_mut::<6, 6>(6, 6).copy_from(p);
    m
}

/// The first-harmonic balance of one machine: linear part and friction dampers.
#[derive(Clone, Debug)]
pub struct HarmonicBalance {
    mass: Mat6<f64>,
    stiffness: Mat6<f64>,
    damping: Mat6<f64>,
    /// G(ω)/ω.
    gyro: Mat6<f64>,
    forcing_shape: CVec6<f64>,
    forcing_static: CVec6<f64>,
    /// The friction dampers.
    pub friction: Vec<FrictionElement>,
    /// The end stops (their contact force's first harmonic by sampling the orbit).
    pub stops: Vec<StopElement>,
}

/// Newton's convergence: the step's norm below this fraction of the solution's.
const NEWTON_TOL: f64 = 1e-11;
/// A Newton step this small (relative) that no longer lowers |R| is at R's rounding: converged.
const NEWTON_STAGNATION: f64 = 1e-8;
/// Most Newton iterations at one speed.
const NEWTON_MAX: usize = 60;

impl HarmonicBalance {
    /// The balance for a linear model (friction sliders removed, dashpots kept) and its friction
    /// dampers.
    pub fn new(model: &tubdrum_core::Machine<f64>, friction: Vec<FrictionElement>) -> Self {
        let sys = HarmonicSystem::new(model);
        let (gyro, fs) = match &sys.general {
            Some((g1, f)) => (*g1, *f),
            None => {
                let mut g = Mat6::zeros();
                g[(tubdrum_core::assembly::ALPHA, tubdrum_core::assembly::GAMMA)] = -sys.polar_inertia;
                g[(tubdrum_core::assembly::GAMMA, tubdrum_core::assembly::ALPHA)] = sys.polar_inertia;
                (g, CVec6::from_element(Complex::new(0.0, 0.0)))
            }
        };
        HarmonicBalance {
            mass: sys.mass,
            stiffness: sys.stiffness,
            damping: sys.damping,
            gyro,
            forcing_shape: sys.forcing_shape,
            forcing_static: fs,
            friction,
            stops: Vec::new(),
        }
    }

    /// The same balance with end stops: each stop's contact force enters by the first harmonic of
    /// its time history over a revolution of the 1× orbit (integrated over the contact arcs). A radial stop
    /// on a circular orbit pushes with a constant force and the first harmonic is exact
    /// (k_c·(1 − c/|u|) on u); on an elliptical orbit, and for a one-sided stop along a normal
    /// (whose mean force the first harmonic leaves out), it is the harmonic balance's approximation.
    pub fn with_stops(mut self, stops: Vec<StopElement>) -> Self {
        self.stops = stops;
        self
    }

    /// Σ over the stops of ∂p/∂qᵀ·F̂ (real form): the first harmonic of the contact forces, as the
    /// restoring generalized force. F̂ = (1/π)·∫ f(τ)·n(τ)·e^{−iτ} dτ over the contact arcs of the
    /// 1× orbit: the gap g(τ) is sampled at [`STOP_SAMPLES`] angles, each sign change refined by
    /// bisection to the contact's entry or exit, and every arc integrated by 5-point Gauss–Legendre
    /// on pieces no longer than the sampling step: smooth in X, so Newton converges.
    fn stop_term(&self, x: &V12, w: f64) -> V12 {
        let mut out = V12::zeros();
        if self.stops.is_empty() {
            return out;
        }
        let xc = to_complex(x);
        let zero = Complex::new(0.0, 0.0);
        let n = STOP_SAMPLES;
        let two_pi = 2.0 * std::f64::consts::PI;
        for st in &self.stops {
            let u = mapped_amplitude(&xc, &st.map);
            if !st.may_touch(&u, 1.0) {
                continue;
            }
            // position, velocity, gap and the unit normal at angle τ
            let state = |tau: f64| -> (f64, Vec3<f64>, Vec3<f64>) {
                let e = Complex::new(tau.cos(), tau.sin());
                let p = st.offset + Vec3::new((u[0] * e).re, (u[1] * e).re, (u[2] * e).re);
                let ie = Complex::new(0.0, w) * e;
                let v = Vec3::new((u[0] * ie).re, (u[1] * ie).re, (u[2] * ie).re);
                match st.normal {
                    Some(nv) => (p.dot(&nv) - st.clearance, nv, v),
                    None => {
                        let r = Vec3::new(p.x, 0.0, p.z);
                        let d = r.norm();
                        let nrm = if d > 0.0 { r / d } else { Vec3::zeros() };
                        (d - st.clearance, nrm, v)
                    }
                }
            };
            let gap = |tau: f64| state(tau).0;
            let h = two_pi / n as f64;
            let g: Vec<f64> = (0..=n).map(|k| gap(k as f64 * h)).collect();
            // contact arcs [a, b] where g > 0
            let mut arcs: Vec<(f64, f64)> = Vec::new();
            let mut open: Option<f64> = if g[0] > 0.0 { Some(0.0) } else { None };
            for k in 0..n {
                let (ga, gb) = (g[k], g[k + 1]);
                if (ga > 0.0) != (gb > 0.0) {
                    let (mut lo, mut hi) = (k as f64 * h, (k + 1) as f64 * h);
                    let lo_in = ga > 0.0;
                    for _ in 0..44 {
                        let mid = 0.5 * (lo + hi);
                        if (gap(mid) > 0.0) == lo_in {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    let t = 0.5 * (lo + hi);
                    if lo_in {
                        arcs.push((open.take().unwrap_or(0.0), t));
                    } else {
                        open = Some(t);
                    }
                }
            }
            if let Some(a) = open {
                arcs.push((a, two_pi));
            }
            if arcs.is_empty() {
                continue;
            }
            const GL_X: [f64; 5] = [-0.906_179_845_938_664, -0.538_469_310_105_683, 0.0, 0.538_469_310_105_683, 0.906_179_845_938_664];
            const GL_W: [f64; 5] = [0.236_926_885_056_189, 0.478_628_670_499_366, 0.568_888_888_888_889, 0.478_628_670_499_366, 0.236_926_885_056_189];
            let mut fh = CVec3::new(zero, zero, zero);
            for (a, b) in arcs {
                let pieces = ((b - a) / h).ceil().max(1.0) as usize;
                let len = (b - a) / pieces as f64;
                for j in 0..pieces {
                    let c0 = a + (j as f64 + 0.5) * len;
                    for (xi, wi) in GL_X.iter().zip(GL_W.iter()) {
                        let tau = c0 + 0.5 * len * xi;
                        let (pen, nrm, v) = state(tau);
                        if pen <= 0.0 {
                            continue;
                        }
                        let f = st.stiffness * pen + st.damping * nrm.dot(&v);
                        if f <= 0.0 {
                            continue;
                        }
                        let c = Complex::new(tau.cos(), -tau.sin()) * (f * wi * 0.5 * len / std::f64::consts::PI);
                        fh += CVec3::new(c * nrm.x, c * nrm.y, c * nrm.z);
                    }
                }
            }
            for j in 0..6 {
                let gj = fh[0] * st.map[(0, j)] + fh[1] * st.map[(1, j)] + fh[2] * st.map[(2, j)];
                out[j] += gj.re;
                out[j + 6] += gj.im;
            }
        }
        out
    }

    /// Central differences of [`Self::stop_term`] in X (12 columns) and ω.
    fn stop_jacobian(&self, x: &V12, w: f64) -> (M12, V12) {
        let mut jx = M12::zeros();
        let xc = to_complex(x);
        if !self.stops.iter().any(|st| st.may_touch(&mapped_amplitude(&xc, &st.map), 1.01)) {
            return (jx, V12::zeros());
        }
        let scale = x.amax().max(self.stops.iter().map(|s| s.clearance).fold(0.0, f64::max) * 1e-3).max(1e-12);
        let h = 1e-6 * scale;
        for j in 0..12 {
            let mut p = *x;
            let mut m = *x;
            p[j] += h;
            m[j] -= h;
            let col = (self.stop_term(&p, w) - self.stop_term(&m, w)) / (2.0 * h);
            jx.set_column(j, &col);
        }
        let hw = 1e-6 * w.max(1.0);
        let jw = (self.stop_term(x, w + hw) - self.stop_term(x, w - hw)) / (2.0 * hw);
        (jx, jw)
    }

    /// F(ω) = ω²·F₁ + F_g (N, N·m).
    pub fn forcing(&self, w: f64) -> CVec6<f64> {
        self.forcing_shape * Complex::new(w * w, 0.0) + self.forcing_static
    }

    fn z_parts(&self, w: f64) -> (Mat6<f64>, Mat6<f64>) {
        (self.stiffness - self.mass * (w * w), self.damping * w + self.gyro * (w * w))
    }

    /// The elongation amplitude a_j = J_j·X of every friction damper (m).
    pub fn elongations(&self, x: &CVec6<f64>) -> Vec<Complex<f64>> {
        self.friction.iter().map(|f| f.row.iter().zip(x.iter()).map(|(j, z)| *z * *j).sum()).collect()
    }

    /// The chain's complex force amplitude K(|a|)·a along ê (N) of friction damper `f`.
    pub fn chain_force(f: &FrictionElement, a: Complex<f64>) -> Complex<f64> {
        let d = f.chain.at(floor_amp(f, a.norm()));
        Complex::new(d.stiffness, d.quadrature) * a
    }

    /// R(X, ω) in real form.
    pub fn residual(&self, x: &V12, w: f64) -> V12 {
        let (zr, zi) = self.z_parts(w);
        let xr = x.fixed_rows::<6>(0).into_owned();
        let xi = x.fixed_rows::<6>(6).into_owned();
        let f = self.forcing(w);
        let mut rr = zr * xr - zi * xi;
        let mut ri = zi * xr + zr * xi;
        for (k, fe) in self.friction.iter().enumerate() {
            let _ = k;
            let a = Complex::new(fe.row.dot(&xr.transpose()), fe.row.dot(&xi.transpose()));
            let g = Self::chain_force(fe, a);
            rr += fe.row.transpose() * g.re;
            ri += fe.row.transpose() * g.im;
        }
        let mut out = V12::zeros();
        for i in 0..6 {
            out[i] = rr[i] - f[i].re;
            out[i + 6] = ri[i] - f[i].im;
        }
        out + self.stop_term(x, w)
    }

    /// (R_X (12×12), ∂R/∂ω (12)) at (X, ω).
    pub fn jacobian(&self, x: &V12, w: f64) -> (M12, V12) {
        let (zr, zi) = self.z_parts(w);
        let mut jx = real_form(&zr, &zi);
        let xr = x.fixed_rows::<6>(0).into_owned();
        let xi = x.fixed_rows::<6>(6).into_owned();
        for fe in &self.friction {
            let jt = fe.row.transpose();
            let jj = jt * fe.row;
            let a = Complex::new(fe.row.dot(&xr.transpose()), fe.row.dot(&xi.transpose()));
            let amp = floor_amp(fe, a.norm());
            let d = fe.chain.at(amp);
            let (kr, ki) = (d.stiffness, d.quadrature);
            let mut blk = real_form(&(jj * kr), &(jj * ki));
            if !d.stuck {
                // a·K'·Re(ā·J·dX)/|a|
                let p = a.re * d.d_stiffness - a.im * d.d_quadrature;
                let s = a.re * d.d_quadrature + a.im * d.d_stiffness;
                let (cr, ci) = (a.re / amp, a.im / amp);
                let top = jj * p;
                let bot = jj * s;
                let mut extra = M12::zeros();
                extra.fixed_view_mut::<6, 6>(0, 0).copy_from(&(top * cr));
                extra.fixed_view_mut::<6, 6>(0, 6).copy_from(&(top * ci));
                extra.fixed_view_mut::<6, 6>(6, 0).copy_from(&(bot * cr));
                extra.fixed_view_mut::<6, 6>(6, 6).copy_from(&(bot * ci));
                blk += extra;
            }
            jx += blk;
        }
        // ∂R/∂ω = (−2ω·M + i·(D + 2ω·G₁))·X − 2ω·F₁
        let dr = -(self.mass * (2.0 * w));
        let di = self.damping + self.gyro * (2.0 * w);
        let mut jw = V12::zeros();
        let a = dr * xr - di * xi;
        let b = di * xr + dr * xi;
        for i in 0..6 {
            jw[i] = a[i] - 2.0 * w * self.forcing_shape[i].re;
            jw[i + 6] = b[i] - 2.0 * w * self.forcing_shape[i].im;
        }
        if !self.stops.is_empty() {
            let (sx, sw) = self.stop_jacobian(x, w);
            jx += sx;
            jw += sw;
        }
        (jx, jw)
    }

    /// Solves R(X, ω) = 0 at fixed ω by Newton (with backtracking on |R|) from `guess`.
    /// Returns X and the number of iterations.
    pub fn solve_at(&self, w: f64, guess: &V12, scale: f64) -> Option<(V12, usize)> {
        let mut x = *guess;
        let mut r = self.residual(&x, w);
        let mut rn = r.norm();
        for it in 1..=NEWTON_MAX {
            let (jx, _) = self.jacobian(&x, w);
            let dx = jx.lu().solve(&(-r))?;
            let size = x.norm() + scale;
            if !dx.iter().all(|v| v.is_finite()) {
                return None;
            }
            if dx.norm() <= NEWTON_TOL * size {
                return Some((x + dx, it));
            }
            let mut t = 1.0;
            loop {
                let xn = x + dx * t;
                let rn_new = self.residual(&xn, w);
                let n = rn_new.norm();
                if n.is_finite() && n < rn {
                    x = xn;
                    r = rn_new;
                    rn = n;
                    break;
                }
                if t < 1e-3 {
                    // no decrease along the Newton direction: converged to the rounding of R
                    // when the step is small, else a failure
                    return if dx.norm() <= NEWTON_STAGNATION * size { Some((x, it)) } else { None };
                }
                t *= 0.5;
            }
            if rn == 0.0 {
                return Some((x, it));
            }
        }
        None
    }

    /// [`Self::solve_at`], and when it fails on a machine with stops, a homotopy in the stops'
    /// stiffness (k_c·λ, λ = 0, 1/64, 1/16, 1/4, 1/2, 1, each solve starting from the last): a
    /// stiff stop closing turns the residual sharply, and Newton from afar can miss it.
    pub fn solve_at_robust(&self, w: f64, guess: &V12, scale: f64) -> Option<(V12, usize)> {
        if let Some(r) = self.solve_at(w, guess, scale) {
            return Some(r);
        }
        if self.stops.is_empty() {
            return None;
        }
        let mut x = *guess;
        let mut total = 0;
        for lam in [0.0, 1.0 / 64.0, 1.0 / 16.0, 0.25, 0.5, 1.0] {
            let mut hb = self.clone();
            for st in &mut hb.stops {
                st.stiffness *= lam;
                st.damping *= lam;
            }
            let (xn, its) = hb.solve_at(w, &x, scale)?;
            x = xn;
            total += its;
        }
        Some((x, total))
    }

    /// The first-harmonic Hill stability of a point: (stable, the largest real part of the 24
    /// eigenvalues, 1/s).
    pub fn stability(&self, x: &V12, w: f64) -> (bool, f64) {
        let (jx, _) = self.jacobian(x, w);
        let c = real_form(&(self.gyro * w + self.damping), &(self.mass * (2.0 * w)));
        let minv = match self.mass.try_inverse() {
            Some(m) => m,
            None => return (false, f64::NAN),
        };
        let mi = real_form(&minv, &Mat6::zeros());
        let mut a = SMatrix::<f64, 24, 24>::zeros();
        a.fixed_view_mut::<12, 12>(0, 12).copy_from(&M12::identity());
        a.fixed_view_mut::<12, 12>(12, 0).copy_from(&(-(mi * jx)));
        a.fixed_view_mut::<12, 12>(12, 12).copy_from(&(-(mi * c)));
        let ev = a.complex_eigenvalues();
        // the physical half: |Im λ| < ω (the copies of a mode of frequency Ω lie at |Im λ| = Ω + ω)
        let top = ev.iter().filter(|z| z.im.abs() < w).map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        (top < 1e-9 * w.max(1.0), top)
    }
    /// The slow-flow (first-order averaging) stability of a point: the 12 eigenvalues of
    /// −B⁻¹·R_X, B the real form of 2iω·M + G(ω) + D (Hill's problem with M·δẌ left out):
    /// (stable, the largest real part, 1/s).
    pub fn slow_flow_stability(&self, x: &V12, w: f64) -> (bool, f64) {
        let (jx, _) = self.jacobian(x, w);
        let b = real_form(&(self.gyro * w + self.damping), &(self.mass * (2.0 * w)));
        let Some(a) = b.lu().solve(&(-jx)) else { return (false, f64::NAN) };
        let top = a.complex_eigenvalues().iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        (top < 1e-9 * w.max(1.0), top)
    }
}

/// The amplitude floor for a rigid mount (whose describing function is singular at 0): 1e-12 m.
#[inline]
fn floor_amp(f: &FrictionElement, a: f64) -> f64 {
    if f.chain.mount_stiffness.is_none() {
        a.max(1e-12)
    } else {
        a
    }
}


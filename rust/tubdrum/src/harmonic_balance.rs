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
//! **Stability** (per point): Hill's method truncated to the first harmonic. A perturbation of the
//! slowly varying amplitude, q = Re((X + δX(t))·e^{iωt}), obeys
//! M·δẌ + (2iω·M + G(ω) + D)·δẊ + R_X·δX = 0 in real form (the friction forces' dependence on δẊ
//! neglected, as the describing function is rate independent). A mode of the machine with
//! eigenvalue s = −σ + iΩ (Ω > 0) appears four times among the 24 eigenvalues of the real form:
//! s − iω and its conjugate, with |Im λ| = |Ω − ω| < ω, which Hill's method keeps, and the copies
//! from s̄, with |Im λ| = Ω + ω > ω, which the truncation gets wrong (a hysteretic describing
//! function i·k_q even gives them negative damping; Lazarus & Thomas 2010 discuss this selection).
//! The point is stable when every eigenvalue with |Im λ| < ω has Re λ < 1e-9·ω. At a fold det R_X = 0 and a real eigenvalue crosses zero, so the branch between
//! two folds is unstable.

use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::harmonic::{check_speeds, mapped_amplitude, PointMap, UnbalanceResponse};
use nalgebra::{RowVector6, SMatrix, SVector};
use tubdrum_core::describing::Jenkins;
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::{Complex, CVec3, CVec6, Mat6, Vec3};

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

struct Tracer<'a> {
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
            if du.norm() < 1e-10 {
                return Some((y, it));
            }
        }
        None
    }
}

fn y_of(x: &V12, w: f64) -> V13 {
    let mut y = V13::zeros();
    y.fixed_rows_mut::<12>(0).copy_from(x);
    y[12] = w;
    y
}

fn x_of(y: &V13) -> V12 {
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
    let (st, g) = hb.stability(&x0, w0);
    points.push(PathPoint { speed: w0, q: to_complex(&x0), stable: st, growth: g, fold: false });
    if speeds.len() == i0 + 1 {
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
            let (st, g) = hb.stability(&xf, yf[12]);
            points.push(PathPoint { speed: yf[12], q: to_complex(&xf), stable: st, growth: g, fold: true });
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
    Ok(Path { points, steps, rejected, newton_iterations: tr.newton })
}

/// The solution at the first speed: Newton from the stuck linear solution (every friction damper
/// at its mount stiffness), else from the slipping one (sliders absent).
fn initial_solution(hb: &HarmonicBalance, w: f64) -> Option<(V12, usize)> {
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
fn crossings(tr: &mut Tracer<'_>, ya: &V13, yb: &V13, speeds: &[f64], out: &mut Vec<PathPoint>) -> Result<()> {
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
        let (st, g) = tr.hb.stability(&x, w);
        out.push(PathPoint { speed: w, q: to_complex(&x), stable: st, growth: g, fold: false });
    }
    Ok(())
}

/// The fold between y (tangent t) and the step of length ds whose end tangent has ω component
/// `t_end`: secant iterations on the step length until the tangent's ω component vanishes.
fn locate_fold(tr: &mut Tracer<'_>, y: &V13, t: &V13, ds: f64, t_end: f64) -> Option<(V13, V13)> {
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

fn no_solution(w: f64) -> Error {
    Error::Numerical(format!(
        "harmonic balance: Newton found no first-harmonic steady state at {w} rad/s ({:.3} rpm); a friction damper \
         with a rigid mount may be locked there (give it a `mount_stiffness`), or the speed grid is too coarse",
        w * 30.0 / std::f64::consts::PI
    ))
}

fn stalled(w: f64) -> Error {
    Error::Numerical(format!(
        "harmonic balance: the continuation stalled at {w} rad/s ({:.3} rpm): the step length fell below its floor; \
         where a resonance is damped only by slipping friction the amplitude is unbounded when the forcing exceeds \
         the chain's largest first-harmonic force 4·F_f/π (give the dampers more friction or a dashpot)",
        w * 30.0 / std::f64::consts::PI
    ))
}

/// A harmonic-balance response: the path and everything given at its points.
#[derive(Clone, Debug)]
pub struct HbResponse {
    /// The continued path.
    pub path: Path,
    /// The linear model (sliders removed) the balance was built on.
    pub model: tubdrum_core::Machine<f64>,
    /// The friction dampers.
    pub friction: Vec<FrictionElement>,
}

impl HbResponse {
    /// ω of every path point, rad/s (may turn back at folds).
    pub fn path_speeds(&self) -> Vec<f64> {
        self.path.points.iter().map(|p| p.speed).collect()
    }

    /// X of every path point.
    pub fn q(&self) -> Vec<CVec6<f64>> {
        self.path.points.iter().map(|p| p.q).collect()
    }

    /// Complex amplitude of tub point r (m) at every path point.
    pub fn at(&self, r: [f64; 3]) -> Vec<CVec3<f64>> {
        let map = PointMap::new(&self.model, Vec3::new(r[0], r[1], r[2]));
        self.path.points.iter().map(|p| map.amplitude(&p.q)).collect()
    }

    /// Each friction damper's elongation amplitude |a_j| (m) per path point, point-major.
    pub fn elongations(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.path.points.len() * self.friction.len());
        for p in &self.path.points {
            for f in &self.friction {
                let a: Complex<f64> = f.row.iter().zip(p.q.iter()).map(|(j, z)| *z * *j).sum();
                out.push(a.norm());
            }
        }
        out
    }

    /// Support forces at the path points: the linear elements' as in the linear response
    /// (dashpots iω·H·T·X) plus, on each friction damper, its chain's first harmonic K(|a|)·a·ê.
    pub fn supports(&self) -> crate::harmonic::SupportAmplitudes {
        let lin = UnbalanceResponse { speeds: self.path_speeds(), q: self.q(), model: self.model };
        let mut s = lin.supports();
        let n = s.n;
        let n_springs = self.model.springs().len();
        for (k, p) in self.path.points.iter().enumerate() {
            for f in &self.friction {
                let a: Complex<f64> = f.row.iter().zip(p.q.iter()).map(|(j, z)| *z * *j).sum();
                let g = HarmonicBalance::chain_force(f, a);
                let i = n_springs + f.damper;
                let r = self.model.dampers().get(f.damper).map(|e| e.attach).unwrap_or_else(Vec3::zeros);
                let fv = [g * f.direction.x, g * f.direction.y, g * f.direction.z];
                for (c, v) in fv.iter().enumerate() {
                    if let Some(dst) = s.forces.get_mut((k * n + i) * 3 + c) {
                        *dst += *v;
                    }
                    if let Some(dst) = s.total_force.get_mut(k * 3 + c) {
                        *dst += *v;
                    }
                }
                let m = [fv[2] * r.y - fv[1] * r.z, fv[0] * r.z - fv[2] * r.x, fv[1] * r.x - fv[0] * r.y];
                for (c, v) in m.iter().enumerate() {
                    if let Some(dst) = s.total_moment.get_mut(k * 3 + c) {
                        *dst += *v;
                    }
                }
            }
        }
        s
    }
}

/// The harmonic-balance response of a model (its friction dampers' chains from the model, or
/// `chains` instead) over `speeds`; with `stops`, the end stops' contact forces are part of the
/// balance (else, as in the linear analyses, they only set the clearance margins).
pub fn response(
    model: &tubdrum_core::Machine<f64>,
    chains_override: Option<&[Option<Jenkins<f64>>]>,
    speeds: &[f64],
    stops: bool,
    cancel: Cancel<'_>,
) -> Result<HbResponse> {
    let own = chains(model);
    let friction = friction_elements(model, chains_override.unwrap_or(&own));
    let mut hb = HarmonicBalance::new(model, friction.clone());
    if stops {
        hb = hb.with_stops(stop_elements(model));
    }
    let path = continue_path(&hb, speeds, cancel)?;
    Ok(HbResponse { path, model: *model, friction })
}

/// The machine with its friction dampers taken `state` ("stuck" or "slipping") by the linear
/// analyses. Errors: an unknown state; "stuck" with a rigidly mounted slider (no finite stuck
/// stiffness), naming `damper[i].mount_stiffness`.
pub fn with_friction_state(machine: &crate::Machine, state: &str) -> Result<crate::Machine> {
    use tubdrum_core::describing::FrictionState;
    let st = match state {
        "stuck" => FrictionState::Stuck,
        "slipping" => FrictionState::Slipping,
        other => {
            return Err(Error::argument(
                "friction",
                format!("unknown friction state {other:?}; allowed: \"stuck\" (k_m in place of the slider) or \"slipping\" (slider absent, dashpot kept)"),
            ))
        }
    };
    if st == FrictionState::Stuck {
        if let Some(i) = machine.model.rigid_friction_damper() {
            return Err(Error::scenario(
                format!("damper[{i}].mount_stiffness"),
                "is not given, so the slider is rigidly mounted and a stuck analysis has no finite stiffness for it; \
                 give the mount's stiffness (N/m, e.g. 2e4 to 1e5 for a rubber bushing) or use friction=\"slipping\"",
            ));
        }
    }
    let mut m = machine.clone();
    m.model = m.model.with_friction_state(st);
    if m.cabinet.is_some() {
        // the cabinet's 12-coordinate system holds the tub's matrices: rebuilt from the new ones
        m.cabinet = Some(crate::cabinet::CabinetSystem::new(&m.scenario, &m.model)?);
    }
    Ok(m)
}

/// The harmonic-balance response of a host machine over `speeds` (see [`response`]). Errors when
/// the machine has no friction damper (its linear response is exact then).
pub fn machine_response(machine: &crate::Machine, speeds: &[f64], stops: bool, cancel: Cancel<'_>) -> Result<HbResponse> {
    if !machine.model.has_friction() {
        return Err(Error::argument(
            "model",
            "\"harmonic-balance\" needs a friction damper (a damper with `friction`); this machine is linear, use model=\"linear\"",
        ));
    }
    let model = machine.model.with_friction_state(tubdrum_core::describing::FrictionState::Slipping);
    response(&model, None, speeds, stops, cancel)
}

/// What a batch of harmonic-balance paths reports per path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BatchOutput {
    /// The six coordinates q (m, rad).
    Q,
    /// A tub point (m).
    Point([f64; 3]),
}

/// One path of a batch, reduced.
#[derive(Clone, Debug, Default)]
pub struct BatchSummary {
    /// Largest 0-peak amplitude over the path per direction (m or rad).
    pub peak: Vec<f64>,
    /// The speed of each largest amplitude (rad/s).
    pub peak_speed: Vec<f64>,
    /// 0-peak amplitude per direction at the path's last point (the last speed).
    pub end: Vec<f64>,
    /// The total force the supports transmit to the cabinet at the last point, 0-peak: the
    /// semi-major axis of its ellipse over a revolution (N).
    pub end_force: f64,
    /// Turning points on the path.
    pub folds: usize,
    /// Path points the Hill test finds unstable.
    pub unstable: usize,
}

/// The 0-peak magnitude of a rotating complex 3-vector F (Re(F·e^{iωt}) over a revolution): the
/// largest singular value of [Re F, Im F].
pub fn ellipse_semi_major(f: &[Complex<f64>]) -> f64 {
    let (mut aa, mut bb, mut ab) = (0.0, 0.0, 0.0);
    for z in f {
        aa += z.re * z.re;
        bb += z.im * z.im;
        ab += z.re * z.im;
    }
    let tr = aa + bb;
    let disc = ((aa - bb) * (aa - bb) + 4.0 * ab * ab).sqrt();
    (0.5 * (tr + disc)).max(0.0).sqrt()
}

/// Harmonic-balance paths of many machines over the same speeds, in parallel (rayon), reduced
/// per path ([`BatchSummary`]). The first failing machine (in order) decides the error, which
/// names it as `variant i`.
pub fn batch(machines: &[crate::Machine], speeds: &[f64], output: BatchOutput, cancel: Cancel<'_>) -> Result<Vec<BatchSummary>> {
    use rayon::prelude::*;
    let res: Vec<Result<BatchSummary>> = machines
        .par_iter()
        .enumerate()
        .map(|(i, m)| {
            cancel.check()?;
            let r = machine_response(m, speeds, false, cancel).map_err(|e| match e {
                Error::Numerical(s) => Error::Numerical(format!("variant {i}: {s}")),
                Error::Argument { name, message } => Error::Argument { name, message: format!("variant {i}: {message}") },
                other => other,
            })?;
            let curves: Vec<Vec<Complex<f64>>> = match output {
                BatchOutput::Q => r.path.points.iter().map(|p| p.q.iter().copied().collect()).collect(),
                BatchOutput::Point(pt) => r.at(pt).iter().map(|u| u.iter().copied().collect()).collect(),
            };
            let dim = match output {
                BatchOutput::Q => 6,
                BatchOutput::Point(_) => 3,
            };
            let mut s = BatchSummary { peak: vec![0.0; dim], peak_speed: vec![0.0; dim], ..Default::default() };
            for (c, p) in curves.iter().zip(&r.path.points) {
                for (d, z) in c.iter().enumerate() {
                    let a = z.norm();
                    if a > s.peak[d] {
                        s.peak[d] = a;
                        s.peak_speed[d] = p.speed;
                    }
                }
            }
            s.end = curves.last().map(|c| c.iter().map(|z| z.norm()).collect()).unwrap_or_default();
            let sup = r.supports();
            let k = r.path.points.len();
            if k > 0 {
                s.end_force = ellipse_semi_major(sup.total_force.get((k - 1) * 3..k * 3).unwrap_or(&[]));
            }
            s.folds = r.path.points.iter().filter(|p| p.fold).count();
            s.unstable = r.path.points.iter().filter(|p| !p.stable).count();
            cancel.advance(1);
            Ok(s)
        })
        .collect();
    res.into_iter().collect()
}

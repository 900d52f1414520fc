//! The cabinet as a second rigid body on feet: the 12-coordinate linear model.
//!
//! q = [q_tub (6: x, y, z, α, β, γ of the tub, absolute, world axes, as without a cabinet);
//! q_cab (6: the cabinet's translation of its centre c and its small rotation)]. A cabinet point b
//! moves by T(b − c)·q_cab, T(r) = (I | −r×).
//!
//! - **Elements** join the tub point a to the cabinet point b (the element's world end: the anchor,
//!   or attach + ℓ₀·n̂; for a `components` element b = a, a zero-length mount). Each acts on the
//!   relative displacement u = J_a·q_tub − T(b − c)·q_cab (lever arms at both ends) with its tensor
//!   K (or H): A += Lᵀ·K·L, L = [J_a | −T(b − c)] (3×12). J_a and K are the tub's linearisation
//!   (T(a) and the drawn tensor in the paper's model; ∂p/∂q and the tangent tensor at the static
//!   equilibrium with gravity or preload).
//! - **Feet** join the cabinet point f to the ground: A_cc += T(f − c)ᵀ·diag(k)·T(f − c), the same
//!   for D with diag(h). The floor's reaction on foot j is F_j = −(K_j + iω·H_j)·T(f_j − c)·X_cab.
//! - **Mass**: the tub's M on the tub's rows, the cabinet's diag(m_c·I, J_c) about its centre.
//!   G(ω), K_ω̇ and the forcing act on the tub's rows only.
//! - **Gravity** (first order): the tub is linearised about its static equilibrium relative to the
//!   cabinet in its drawn pose (the tub's own exact model); the cabinet then sags on its feet under
//!   the whole weight, q_cab,s = K_feet⁻¹·w (w the cabinet's weight at c plus the elements' static
//!   forces, i.e. the tub's and drum's weight, at their tub points), and its rotation block gains the
//!   load terms −Σ F·∂²p/∂ψ² of the forces it carries (elements at b, feet at f), the counterpart of
//!   the tub's. The sag (millimetres) is not fed back into the tub's equilibrium: that is a
//!   second-order change.
//! - **Static foot loads**: F_j,s = −K_j·T(f_j − c)·q_cab,s, statically indeterminate and shared by
//!   the foot stiffnesses; they sum to the machine's weight.

pub mod feet;
pub mod modal;
pub mod walking;

use crate::error::{Error, Result};
use crate::scenario::Scenario;
use nalgebra::{Matrix3x6, SMatrix, SVector};
use num_complex::Complex64;
use rayon::prelude::*;
use tubdrum_core::assembly::point_transfer;
use tubdrum_core::element::Form;
use tubdrum_core::{Mat3, Mat6, Vec3, Vec6};

/// Number of linear coordinates with a cabinet.
pub const NQ: usize = 12;
/// 12×12 real matrix.
pub type Mat12 = SMatrix<f64, NQ, NQ>;
/// 12-vector.
pub type Vec12 = SVector<f64, NQ>;
/// Complex 12-vector.
pub type CVec12 = SVector<Complex64, NQ>;
/// 3×12 map from q to a point's displacement.
pub type Map3 = SMatrix<f64, 3, NQ>;

/// Coordinate names in result order.
pub const COORDINATE_NAMES: [&str; NQ] =
    ["x", "y", "z", "alpha", "beta", "gamma", "cabinet_x", "cabinet_y", "cabinet_z", "cabinet_alpha", "cabinet_beta", "cabinet_gamma"];

/// A suspension element between tub and cabinet.
#[derive(Clone, Debug)]
pub struct Link {
    /// The element's name.
    pub name: String,
    /// `true` for a damper (its force is iω·H·L·X).
    pub is_damper: bool,
    /// K (N/m) or H (N·s/m), world axes.
    pub tensor: Mat3<f64>,
    /// A stuck friction damper's mount stiffness k_m·ê·êᵀ (N/m; zero otherwise).
    pub stuck: Mat3<f64>,
    /// L = [J_a | −T(b − c)]: q → the relative displacement of the element's ends (m).
    pub map: Map3,
    /// The cabinet point b, world, m.
    pub cabinet_point: [f64; 3],
}

/// A foot of the cabinet on the floor.
#[derive(Clone, Debug)]
pub struct Foot {
    /// The foot's name.
    pub name: String,
    /// The contact point, world, m.
    pub point: [f64; 3],
    /// diag(k) N/m, world axes.
    pub stiffness: [f64; 3],
    /// diag(h) N·s/m.
    pub damping: [f64; 3],
    /// μ.
    pub friction_coefficient: f64,
    /// T(f − c) in the cabinet's columns: q → the foot point's displacement.
    pub map: Map3,
}

/// The 12-coordinate linear system of a machine with a cabinet.
#[derive(Clone, Debug)]
pub struct CabinetSystem {
    /// M (kg, kg·m, kg·m²).
    pub mass: Mat12,
    /// D.
    pub damping: Mat12,
    /// A (the tub's tangent stiffness, couplings, feet, the cabinet's load terms).
    pub stiffness: Mat12,
    /// The part of A proportional to forces: the tub's geometric block, the tension terms of the
    /// couplings and the cabinet's load terms (zero without gravity and preload).
    pub geometric: Mat12,
    /// G(ω)/ω (on the tub's rows).
    pub gyroscopic_per_speed: Mat12,
    /// K_ω̇ (on the tub's rows).
    pub k_omegadot: Mat12,
    /// The elements, springs then dampers, file order.
    pub links: Vec<Link>,
    /// The feet, file order.
    pub feet: Vec<Foot>,
    /// The cabinet's centre c, world, m.
    pub center: [f64; 3],
    /// The tub's core model (forcing, point maps).
    pub tub: tubdrum_core::Machine<f64>,
    /// The static pose: the tub's six (absolute) and the cabinet's six, m and rad.
    pub static_q: [f64; NQ],
    /// The floor's static reaction on each foot, world axes, N.
    pub static_foot_forces: Vec<[f64; 3]>,
    /// The machine's weight (tub + drum + cabinet)·g, N.
    pub weight: f64,
}

fn embed6(dst: &mut Mat12, r0: usize, c0: usize, m: &Mat6<f64>) {
    let mut v = dst.fixed_view_mut::<6, 6>(r0, c0);
    v += m;
}

fn world_end(e: &tubdrum_core::model::Element<f64>) -> Option<Vec3<f64>> {
    match e.form {
        Form::Components => Some(e.attach),
        _ => e.world_end(),
    }
}

/// The rigid motion of a body point at offset r from the reference: T(r) (3×6).
fn transfer(r: &Vec3<f64>) -> Matrix3x6<f64> {
    point_transfer(r)
}

/// −Σ F·∂²p/∂ψ² of a force F (N) at offset r (m) from a body's reference, at zero rotation (the
/// 3×3 rotation block, N·m): the load term of a turned body carrying F.
fn load_term(f: &Vec3<f64>, r: &Vec3<f64>) -> Mat3<f64> {
    let rot = tubdrum_core::large_motion::rotation(&Vec3::zeros());
    let mut h = Mat3::zeros();
    for i in 0..3 {
        for j in 0..3 {
            h[(i, j)] = -f.dot(&(rot.dd[i][j] * r));
        }
    }
    (h + h.transpose()) * 0.5
}

impl CabinetSystem {
    /// Builds the 12-coordinate system of a scenario with a `[cabinet]` from its validated tub model.
    pub fn new(scenario: &Scenario, model: &tubdrum_core::Machine<f64>) -> Result<Self> {
        let cab = scenario
            .cabinet
            .as_ref()
            .ok_or_else(|| Error::argument("machine", "has no [cabinet]: the 12-coordinate model needs one"))?;
        let c = Vec3::from(cab.center);
        let mut mass = Mat12::zeros();
        embed6(&mut mass, 0, 0, &model.mass_matrix());
        let j_c = Mat3::from_fn(|i, j| cab.inertia[i][j]);
        let mut mc = Mat6::zeros();
        mc.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Mat3::identity() * cab.mass));
        mc.fixed_view_mut::<3, 3>(3, 3).copy_from(&j_c);
        embed6(&mut mass, 6, 6, &mc);

        let mut stiffness = Mat12::zeros();
        embed6(&mut stiffness, 0, 0, &model.stiffness_matrix());
        let mut geometric = Mat12::zeros();
        embed6(&mut geometric, 0, 0, &model.geometric_stiffness());
        let mut damping = Mat12::zeros();
        embed6(&mut damping, 0, 0, &model.damping_matrix());
        let mut gyro = Mat12::zeros();
        embed6(&mut gyro, 0, 0, &model.gyroscopic(1.0));
        let mut kwd = Mat12::zeros();
        embed6(&mut kwd, 0, 0, &model.k_omegadot());

        let q_s = model.equilibrium.map(|e| e.pose).unwrap_or_else(Vec6::zeros);
        let mut spring_forces = vec![(0.0, Vec3::zeros()); model.springs().len()];
        tubdrum_core::large_motion::spring_forces(model, &q_s, &mut spring_forces);

        let mut links = Vec::new();
        let mut cab_geo = Mat3::zeros();
        let mut w_force = Vec3::new(0.0, 0.0, -scenario.gravity * cab.mass);
        let mut w_moment = Vec3::zeros();
        let names = scenario.springs.iter().map(|e| (e, false)).chain(scenario.dampers.iter().map(|e| (e, true)));
        let elements = model.springs().iter().chain(model.dampers().iter());
        for (i, ((named, is_damper), e)) in names.zip(elements).enumerate() {
            let kind = if is_damper { "damper" } else { "spring" };
            let idx = if is_damper { i - scenario.springs.len() } else { i };
            let b = world_end(e).ok_or_else(|| {
                Error::scenario(
                    format!("{kind}[{idx}].length"),
                    "missing; required with a [cabinet]: the element's cabinet end is attach + length * n (or give an anchor), and its lever arm on the cabinet needs it",
                )
            })?;
            let t_b = transfer(&(b - c));
            let mut map = Map3::zeros();
            map.fixed_view_mut::<3, 6>(0, 0).copy_from(&e.transfer);
            map.fixed_view_mut::<3, 6>(0, 6).copy_from(&(-t_b));
            let k = e.tensor;
            // A (or D) += Lᵀ·K·L, minus the tub block the tub's model already holds
            let full = map.transpose() * k * map;
            let target = if is_damper { &mut damping } else { &mut stiffness };
            let mut tail = full;
            tail.fixed_view_mut::<6, 6>(0, 0).fill(0.0);
            *target += tail;
            if !is_damper {
                if let Some((tension, force)) = spring_forces.get(i) {
                    // the tension's (f/ℓ)(I − êêᵀ) part of K, for A_geometric
                    if e.form == Form::Axial {
                        let p = tubdrum_core::large_motion::point_position(&q_s, &e.attach);
                        let d = b - p;
                        let l = d.norm();
                        if l > 0.0 && *tension != 0.0 {
                            let eh = d / l;
                            let kg = (Mat3::identity() - eh * eh.transpose()) * (*tension / l);
                            let mut g = map.transpose() * kg * map;
                            g.fixed_view_mut::<6, 6>(0, 0).fill(0.0);
                            geometric += g;
                        }
                    }
                    // the cabinet carries −F at b; its weight share acts at the tub point p(a)
                    let on_cab = -*force;
                    cab_geo += load_term(&on_cab, &(b - c));
                    let p = tubdrum_core::large_motion::point_position(&q_s, &e.attach);
                    w_force += on_cab;
                    w_moment += (p - c).cross(&on_cab);
                }
            }
            // a friction damper taken stuck: its mount's k_m along the damper's axis joins A
            let mut stuck = Mat3::zeros();
            if is_damper && model.friction_state == tubdrum_core::describing::FrictionState::Stuck {
                if let Some(km) = e.friction.and_then(|f| f.mount_stiffness) {
                    let ax = model.damper_axis(e);
                    stuck = ax * ax.transpose() * km;
                    let mut g = map.transpose() * stuck * map;
                    g.fixed_view_mut::<6, 6>(0, 0).fill(0.0);
                    stiffness += g;
                }
            }
            links.push(Link { name: named.name.clone(), is_damper, tensor: k, stuck, map, cabinet_point: [b.x, b.y, b.z] });
        }

        // feet
        let mut k_feet = Mat6::zeros();
        let mut feet = Vec::new();
        for f in &scenario.feet {
            let r = Vec3::from(f.point) - c;
            let t = transfer(&r);
            let kd = Mat3::from_diagonal(&Vec3::from(f.stiffness));
            let hd = Mat3::from_diagonal(&Vec3::from(f.damping));
            k_feet += t.transpose() * kd * t;
            let mut map = Map3::zeros();
            map.fixed_view_mut::<3, 6>(0, 6).copy_from(&t);
            let mut dd = map.transpose() * hd * map;
            dd.fixed_view_mut::<6, 6>(0, 0).fill(0.0);
            damping += dd;
            feet.push(Foot {
                name: f.name.clone(),
                point: f.point,
                stiffness: f.stiffness,
                damping: f.damping,
                friction_coefficient: f.friction_coefficient,
                map,
            });
        }
        embed6(&mut stiffness, 6, 6, &k_feet);

        // the cabinet's static sag on its feet under the whole weight
        let w = Vec6::new(w_force.x, w_force.y, w_force.z, w_moment.x, w_moment.y, w_moment.z);
        let chol = nalgebra::Cholesky::new(k_feet).ok_or_else(|| {
            Error::scenario("foot[*].stiffness", "the feet do not hold the cabinet in every direction (their stiffness matrix is singular)")
        })?;
        let q_c = chol.solve(&w);
        let mut static_foot_forces = Vec::with_capacity(feet.len());
        for (j, f) in feet.iter().enumerate() {
            let u = transfer(&(Vec3::from(f.point) - c)) * q_c;
            let force = -Vec3::from(f.stiffness).component_mul(&u);
            if scenario.gravity > 0.0 && !(force.z > 0.0) {
                return Err(Error::scenario(
                    format!("foot[{j}].point"),
                    format!(
                        "the static load on {:?} is {:.4} N (it would lift off at rest): the machine's weight is not shared by all feet with these positions and stiffnesses; move the feet or cabinet.center, or make the feet's vertical stiffnesses more alike",
                        f.name, force.z
                    ),
                ));
            }
            // the feet's load terms on the cabinet (the force each foot puts on it at f)
            cab_geo += load_term(&force, &(Vec3::from(f.point) - c));
            static_foot_forces.push([force.x, force.y, force.z]);
        }
        let mut geo6 = Mat6::zeros();
        geo6.fixed_view_mut::<3, 3>(3, 3).copy_from(&cab_geo);
        embed6(&mut stiffness, 6, 6, &geo6);
        embed6(&mut geometric, 6, 6, &geo6);
        let sym = |m: Mat12| (m + m.transpose()) * 0.5;

        // the static pose: the tub's equilibrium carried by the cabinet's sag
        let o = Vec3::new(q_s[0], q_s[1], q_s[2]);
        let carried = transfer(&(o - c)) * q_c;
        let mut static_q = [0.0; NQ];
        for i in 0..3 {
            static_q[i] = q_s[i] + carried[i];
            static_q[3 + i] = q_s[3 + i] + q_c[3 + i];
            static_q[6 + i] = q_c[i];
            static_q[9 + i] = q_c[3 + i];
        }
        let weight = scenario.gravity * (model.total_mass() + cab.mass);
        let sys = CabinetSystem {
            mass: sym(mass),
            damping: sym(damping),
            stiffness: sym(stiffness),
            geometric: sym(geometric),
            gyroscopic_per_speed: gyro,
            k_omegadot: kwd,
            links,
            feet,
            center: cab.center,
            tub: *model,
            static_q,
            static_foot_forces,
            weight,
        };
        if !sys.mass.iter().chain(sys.stiffness.iter()).chain(sys.damping.iter()).all(|v| v.is_finite()) {
            return Err(Error::scenario("", "the machine's matrices overflow: a length or constant is too large"));
        }
        Ok(sys)
    }

    /// Builds the system of a machine (error when it has no cabinet).
    pub fn of(machine: &crate::Machine) -> Result<Self> {
        Self::new(&machine.scenario, &machine.model)
    }

    /// G(ω), N·m·s.
    pub fn gyroscopic(&self, speed: f64) -> Mat12 {
        self.gyroscopic_per_speed * speed
    }

    /// F(ω): the tub's steady-state forcing on its rows, zero on the cabinet's. N, N·m.
    pub fn forcing(&self, speed: f64) -> CVec12 {
        let f = self.tub.forcing_amplitude(speed);
        CVec12::from_fn(|i, _| if i < 6 { f[i] } else { Complex64::new(0.0, 0.0) })
    }

    /// Q(t) at drum angle θ, speed ω and acceleration ω̇ (the tub's rows), N, N·m.
    pub fn forcing_at(&self, theta: f64, speed: f64, accel: f64) -> Vec12 {
        let f = self.tub.forcing(theta, speed, accel);
        Vec12::from_fn(|i, _| if i < 6 { f[i] } else { 0.0 })
    }

    /// The 3×12 map of a tub point a (m): its absolute displacement J_a·q_tub.
    pub fn tub_point_map(&self, a: [f64; 3]) -> Map3 {
        let j = self.tub.point_map(&Vec3::from(a));
        let mut m = Map3::zeros();
        m.fixed_view_mut::<3, 6>(0, 0).copy_from(&j);
        m
    }

    /// The 3×12 map of a cabinet point b (world, m): T(b − c)·q_cab.
    pub fn cabinet_point_map(&self, b: [f64; 3]) -> Map3 {
        let mut m = Map3::zeros();
        m.fixed_view_mut::<3, 6>(0, 6).copy_from(&transfer(&(Vec3::from(b) - Vec3::from(self.center))));
        m
    }

    /// The steady state X at speed ω: (A − ω²M + iω(G(ω) + D))·X = F(ω) (Gaussian elimination with
    /// partial pivoting on the fixed-size 12×12 system; no allocation).
    pub fn solve(&self, speed: f64, f: &CVec12) -> Result<CVec12> {
        let w = speed;
        let mut a = [[Complex64::new(0.0, 0.0); NQ + 1]; NQ];
        for (i, row) in a.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().take(NQ).enumerate() {
                let re = self.stiffness[(i, j)] - w * w * self.mass[(i, j)];
                let im = w * (w * self.gyroscopic_per_speed[(i, j)] + self.damping[(i, j)]);
                *v = Complex64::new(re, im);
            }
            row[NQ] = f[i];
        }
        let scale = self.stiffness.amax().max(w * w * self.mass.amax()).max(f64::MIN_POSITIVE);
        for k in 0..NQ {
            let mut p = k;
            let mut best = a[k][k].norm_sqr();
            for (i, row) in a.iter().enumerate().skip(k + 1) {
                let v = row[k].norm_sqr();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if !(best.sqrt() > 1e-14 * scale) {
                return Err(Error::Numerical(format!(
                    "the 12-coordinate steady-state system is singular at {speed} rad/s (an undamped resonance or a free body)"
                )));
            }
            a.swap(k, p);
            let pivot = a[k][k];
            let inv = pivot.inv();
            let (head, tail) = a.split_at_mut(k + 1);
            let rk = &head[k];
            for row in tail.iter_mut() {
                let m = row[k] * inv;
                if m != Complex64::new(0.0, 0.0) {
                    for j in k..=NQ {
                        row[j] -= m * rk[j];
                    }
                }
            }
        }
        let mut x = CVec12::zeros();
        for i in (0..NQ).rev() {
            let mut s = a[i][NQ];
            for j in i + 1..NQ {
                s -= a[i][j] * x[j];
            }
            x[i] = s / a[i][i];
        }
        Ok(x)
    }

    /// The steady state at every speed (rad/s), in parallel over chunks of speeds, each chunk solved
    /// by the batched kernel [`CabinetSystem::solve_lanes`].
    pub fn response(&self, speeds: &[f64]) -> Result<Vec<CVec12>> {
        crate::harmonic::check_speeds("speeds", speeds)?;
        let scaled = Scaled::new(self);
        let mut out = vec![CVec12::zeros(); speeds.len()];
        let results: Vec<Result<()>> = speeds
            .par_chunks(256)
            .zip(out.par_chunks_mut(256))
            .map(|(w, o)| {
                struct Op<'a>(&'a CabinetSystem, &'a Scaled, &'a [f64], &'a mut [CVec12]);
                impl crate::harmonic::LanesOp for Op<'_> {
                    type Output = Result<()>;
                    #[inline(always)]
                    fn run<const L: usize>(self) -> Result<()> {
                        for (w, o) in self.2.chunks(L).zip(self.3.chunks_mut(L)) {
                            self.0.solve_lanes::<L>(self.1, w, o)?;
                        }
                        Ok(())
                    }
                }
                crate::harmonic::with_best_simd(Op(self, &scaled, w, o))
            })
            .collect();
        for r in results {
            r?;
        }
        Ok(out)
    }

    /// Up to `L` speeds at once in structure-of-arrays form, so that the compiler vectorises across
    /// speeds: the system scaled by s = diag(M)^{-1/2} (mass-normalised units), eliminated without
    /// pivoting; a lane whose pivot falls below 1e-3 of the largest entry of its column is re-solved
    /// by the partially pivoted [`CabinetSystem::solve`], so the accuracy is that of partial pivoting.
    pub fn solve_lanes<const L: usize>(&self, sc: &Scaled, w: &[f64], out: &mut [CVec12]) -> Result<()> {
        let n = w.len().min(L).min(out.len());
        if n == 0 {
            return Ok(());
        }
        let mut ws = [w[n - 1]; L];
        ws[..n].copy_from_slice(&w[..n]);
        let mut re = [[[0.0f64; L]; NQ + 1]; NQ];
        let mut im = [[[0.0f64; L]; NQ + 1]; NQ];
        for i in 0..NQ {
            for j in 0..NQ {
                let (a, m, d, g) = (sc.a[(i, j)], sc.m[(i, j)], sc.d[(i, j)], sc.g[(i, j)]);
                for l in 0..L {
                    let w1 = ws[l];
                    let w2 = w1 * w1;
                    re[i][j][l] = a - w2 * m;
                    im[i][j][l] = w1 * d + w2 * g;
                }
            }
        }
        for l in 0..L {
            let f = self.forcing(ws[l]);
            for i in 0..NQ {
                re[i][NQ][l] = f[i].re * sc.s[i];
                im[i][NQ][l] = f[i].im * sc.s[i];
            }
        }
        let mut bad = [false; L];
        for k in 0..NQ {
            let mut colmax = [0.0f64; L];
            for i in k..NQ {
                for l in 0..L {
                    colmax[l] = colmax[l].max(re[i][k][l] * re[i][k][l] + im[i][k][l] * im[i][k][l]);
                }
            }
            let mut ir = [0.0f64; L];
            let mut ii = [0.0f64; L];
            for l in 0..L {
                let (pr, pi) = (re[k][k][l], im[k][k][l]);
                let p2 = pr * pr + pi * pi;
                if !(p2 > 1e-6 * colmax[l]) || !(p2 > 0.0) {
                    bad[l] = true;
                    ir[l] = 0.0;
                    ii[l] = 0.0;
                } else {
                    ir[l] = pr / p2;
                    ii[l] = -pi / p2;
                }
            }
            let (head, tail_re) = re.split_at_mut(k + 1);
            let (head_im, tail_im) = im.split_at_mut(k + 1);
            let (rk, ik) = (&head[k], &head_im[k]);
            for (ri, ii_row) in tail_re.iter_mut().zip(tail_im.iter_mut()) {
                let mut mr = [0.0f64; L];
                let mut mi = [0.0f64; L];
                for l in 0..L {
                    mr[l] = ri[k][l] * ir[l] - ii_row[k][l] * ii[l];
                    mi[l] = ri[k][l] * ii[l] + ii_row[k][l] * ir[l];
                }
                for j in k + 1..=NQ {
                    for l in 0..L {
                        let (br, bi) = (rk[j][l], ik[j][l]);
                        ri[j][l] -= mr[l] * br - mi[l] * bi;
                        ii_row[j][l] -= mr[l] * bi + mi[l] * br;
                    }
                }
            }
        }
        let mut xr = [[0.0f64; L]; NQ];
        let mut xi = [[0.0f64; L]; NQ];
        for i in (0..NQ).rev() {
            let mut sr = re[i][NQ];
            let mut si = im[i][NQ];
            for j in i + 1..NQ {
                for l in 0..L {
                    sr[l] -= re[i][j][l] * xr[j][l] - im[i][j][l] * xi[j][l];
                    si[l] -= re[i][j][l] * xi[j][l] + im[i][j][l] * xr[j][l];
                }
            }
            for l in 0..L {
                let (pr, pi) = (re[i][i][l], im[i][i][l]);
                let p2 = pr * pr + pi * pi;
                if p2 > 0.0 {
                    xr[i][l] = (sr[l] * pr + si[l] * pi) / p2;
                    xi[i][l] = (si[l] * pr - sr[l] * pi) / p2;
                }
            }
        }
        for l in 0..n {
            out[l] = if bad[l] {
                self.solve(ws[l], &self.forcing(ws[l]))?
            } else {
                let x = CVec12::from_fn(|i, _| Complex64::new(xr[i][l] * sc.s[i], xi[i][l] * sc.s[i]));
                if !x.iter().all(|v| v.re.is_finite() && v.im.is_finite()) {
                    self.solve(ws[l], &self.forcing(ws[l]))?
                } else {
                    x
                }
            };
        }
        Ok(())
    }

    /// Each element's force on the cabinet at speed ω from X: K·L·X (springs) or iω·H·L·X (dampers;
    /// plus k_m·ê·êᵀ·L·X for a friction damper taken stuck), N.
    pub fn link_forces(&self, speed: f64, x: &CVec12) -> Vec<[Complex64; 3]> {
        self.links
            .iter()
            .map(|l| {
                let u = cmul(&l.map, x);
                let k = if l.is_damper {
                    Mat3::from_fn(|i, j| Complex64::new(l.stuck[(i, j)], speed * l.tensor[(i, j)]))
                } else {
                    l.tensor.map(|v| Complex64::new(v, 0.0))
                };
                let f = k * u;
                [f[0], f[1], f[2]]
            })
            .collect()
    }

    /// The foot forces and the element forces at every speed, in parallel: (`[speed][foot]`,
    /// `[speed][element]`).
    #[allow(clippy::type_complexity)]
    pub fn forces(&self, speeds: &[f64], xs: &[CVec12]) -> (Vec<Vec<[Complex64; 3]>>, Vec<Vec<[Complex64; 3]>>) {
        speeds.par_iter().zip(xs).map(|(&w, x)| (self.foot_forces(w, x), self.link_forces(w, x))).unzip()
    }

    /// The floor's reaction on each foot from X at speed ω: −(K + iω·H)·T(f − c)·X_cab, N.
    pub fn foot_forces(&self, speed: f64, x: &CVec12) -> Vec<[Complex64; 3]> {
        self.feet
            .iter()
            .map(|f| {
                let u = cmul(&f.map, x);
                let mut out = [Complex64::new(0.0, 0.0); 3];
                for (i, o) in out.iter_mut().enumerate() {
                    *o = -Complex64::new(f.stiffness[i], speed * f.damping[i]) * u[i];
                }
                out
            })
            .collect()
    }
}

/// The matrices in mass-normalised units, s·Z·s with s = diag(M)^{-1/2}, for the batched kernel.
#[derive(Clone, Debug)]
pub struct Scaled {
    /// s = diag(M)^{-1/2}.
    pub s: [f64; NQ],
    /// s·A·s.
    pub a: Mat12,
    /// s·M·s.
    pub m: Mat12,
    /// s·D·s.
    pub d: Mat12,
    /// s·G(1)·s.
    pub g: Mat12,
}

impl Scaled {
    /// From a system.
    pub fn new(sys: &CabinetSystem) -> Self {
        let mut s = [1.0; NQ];
        for (i, v) in s.iter_mut().enumerate() {
            let m = sys.mass[(i, i)];
            if m > 0.0 {
                *v = 1.0 / m.sqrt();
            }
        }
        let f = |x: &Mat12| Mat12::from_fn(|i, j| x[(i, j)] * s[i] * s[j]);
        Scaled { s, a: f(&sys.stiffness), m: f(&sys.mass), d: f(&sys.damping), g: f(&sys.gyroscopic_per_speed) }
    }
}

/// A real 3×12 map times a complex 12-vector.
pub fn cmul(m: &Map3, x: &CVec12) -> nalgebra::Vector3<Complex64> {
    let mut u = nalgebra::Vector3::from_element(Complex64::new(0.0, 0.0));
    for i in 0..3 {
        for j in 0..NQ {
            let v = m[(i, j)];
            if v != 0.0 {
                u[i] += x[j] * v;
            }
        }
    }
    u
}

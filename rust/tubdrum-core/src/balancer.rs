//! Self-balancing devices on the drum: ball balancers and liquid balancers (docs/theory.md,
//! "Self-balancing devices"), as extra degrees of freedom of the exact large-motion model
//! ([`crate::large_motion`]).
//!
//! # Particles on rings
//!
//! Both kinds are *particles on rings*. Ring r (one per ball device, one per liquid chamber) lies
//! on the drum, coaxial with the spin axis, at radius R (m) and axial position y (m, tub axes).
//! Particle p of the ring is a point mass m_p (kg) whose angle ψ_p (rad) relative to the drum is a
//! degree of freedom, measured like an unbalance's phase: with φ_p = θ + ψ_p it sits at
//!
//! c_p = (x_D + R·cos φ_p, y, z_D − R·sin φ_p)  (tub axes, m),
//!
//! with t_p = ∂c_p/∂φ_p / R = (−sin φ_p, 0, −cos φ_p) and n_p = (−cos φ_p, 0, sin φ_p) (towards
//! the axis): ċ_p = R·φ̇_p·t_p, c̈_p = R·φ̈_p·t_p + R·φ̇_p²·n_p, φ̇_p = ω + ψ̇_p, φ̈_p = ω̇ + ψ̈_p.
//! The race (or chamber wall) is a bilateral constraint at radius R: the particle never leaves it.
//!
//! # Equations (derived once, here)
//!
//! The tub, the drum with its unbalance point masses and the particles form one system whose
//! external forces are the elements and gravity; the drive torque, the drag, the race's normal
//! forces and the contacts are internal. Its Newton–Euler equations in tub axes (the
//! [`crate::large_motion::acceleration`] ones) keep their form with every particle added to the
//! first moment s, the inertia J_O, ṡ, J̇_O·Ω, Σμ·c×ċ and Σμ·c×c̈, except that c̈_p holds the
//! unknown ψ̈_p. Each particle adds its tangential equation, R·t_p·(Newton for the particle):
//!
//! m_p·R·t_p·a_p = m_p·R·t_p·g_b − c_p·ψ̇_p + τ_p,
//! a_p = V̇ + Ω×V + Ω̇×c_p + Ω×(Ω×c_p) + 2·Ω×ċ_p + c̈_p
//!
//! (g_b gravity in tub axes, c_p the drag in N·m·s/rad, τ_p the neighbours' torques). The
//! unknowns a = (V̇, Ω̇) and ψ̈ then solve the symmetric positive definite (6 + n) system
//!
//! [[M_b, B], [Bᵀ, D]]·[a; ψ̈] = [h; r],  b_p = m_p·R·[t_p; c_p×t_p],  D = diag(m_p·R²),
//!
//! M_b = [[m·I, −\[s\]×], [\[s\]×, J_O]] (the kinetic-energy metric of tub + drum + particles), h the
//! known right-hand side of the tub's six equations and
//!
//! r_p = m_p·R·t_p·(g_b − Ω×V − Ω×(Ω×c_p) − 2·Ω×ċ_p) − m_p·R²·ω̇ − c_p·ψ̇_p + τ_p.
//!
//! D is diagonal, so the particles are eliminated exactly (Schur complement):
//! (M_b − Σ b_p·b_pᵀ/d_p)·a = h − Σ b_p·r_p/d_p, a 6×6 Cholesky, then ψ̈_p = (r_p − b_pᵀ·a)/d_p.
//! One evaluation costs O(36·n) plus the 6×6 factorisation.
//!
//! # Drag, contact and the race's normal force
//!
//! - **Drag** c_p (N·m·s/rad) acts on the relative rate ψ̇_p (rolling resistance of a ball, wall
//!   friction of the liquid). It acts only while the particle presses on the outer wall of the
//!   race, N_p > 0 with N_p = m_p·(R·φ̇_p² + g_b·ρ̂_p − (Ω×V + Ω×(Ω×c_p) + 2·Ω×ċ_p)·ρ̂_p),
//!   ρ̂_p = −n_p outwards (the tub's own acceleration V̇, Ω̇ is left out of this test: it is
//!   evaluated before the solve). A ball slower than √(g/R) falls off the top of its path, where
//!   it loses its grip; so with gravity, balls below √(g/R) do not circulate. The grip is ramped
//!   from 0 at N = 0 to 1 at N = [`GRIP_RAMP`]·m_p·g (a ball held where its grip vanishes is then
//!   a smooth state, not a chattering switch); without gravity the drag always acts.
//! - **Contact** between neighbours on a ring: with the particles in index order around the ring
//!   (ψ₀ < ψ₁ < … < ψ₀ + 2π, an order the contact keeps), the angular gap of neighbours is
//!   g = ψ_{j+1} − ψ_j − δ (the last pair wraps by 2π); for g < 0 a compliant penalty pushes them
//!   apart with the torque F = k_c·(−g) − c_c·ġ (only while F > 0), +F on j+1 and −F on j, with
//!   k_c = m_p·R²·Ω_c², Ω_c = 2π·[`CONTACT_HZ`], c_c = 2·ζ_c·√(k_c·m_p·R²/2), ζ_c = [`CONTACT_ZETA`].
//!   Its depth under the largest tangential loads of a spin is below 1e-4 rad. Balls: δ = 2·asin(d/(2R))
//!   from the `ball_diameter` d.
//! - **Liquid** (a discretised *viscously coupled masses* model of the fluid-balancer literature:
//!   the liquid of a chamber as N equal masses on its ring, each viscously coupled to the drum
//!   wall and to its neighbours; Bae, Lee, Kim & Kim 2002, "Dynamic analysis of an automatic
//!   washing machine with a hydraulic balancer", J. Sound Vib. 257; Jung, Kim, Chung 2008 for
//!   the equivalent-mass idea): N = `segments` particles per chamber, δ = 2π·fill/N so that the
//!   gathered liquid spans the arc 2π·`fill` (it cannot concentrate at a point), drag
//!   `drag`·m_p/`mass` on each (so that the time constant mass·R²/drag does not depend on N),
//!   and a neighbour coupling c_v (`coupling`) on ψ̇_{j+1} − ψ̇_j (the liquid's internal
//!   viscosity). It has the balls' sign change across the critical speeds and redistributes
//!   continuously; it has no free surface, sloshing waves, radial depth, baffles or surface
//!   tension, and its resultant is at most mass·R·sin(π·fill)/(π·fill).
//!
//! Nothing here allocates; every function is generic over [`Real`].

use crate::assembly::skew;
use crate::error::{length, non_negative, positive, ErrorKind, Item, ModelError, Result};
use crate::large_motion::{angle_rates, element_wrench, omega_map, omega_map_rate, point_masses, rotation_matrix, Drive};
use crate::model::Machine;
use crate::{c, Mat3, Mat6, Real, Vec3, Vec6};

/// Most `[[balancer]]` entries the core holds.
pub const MAX_BALANCERS: usize = 2;
/// Most balls in one ball balancer.
pub const MAX_BALLS: usize = 8;
/// Most chambers of one liquid balancer.
pub const MAX_CHAMBERS: usize = 4;
/// Most particles of one device (balls, or chambers × segments of liquid).
pub const MAX_PARTICLES_PER_DEVICE: usize = 16;
/// Most particles of all devices together: the state holds 2 angles' worth per particle.
pub const MAX_PARTICLES: usize = MAX_BALANCERS * MAX_PARTICLES_PER_DEVICE;
/// Most rings (ball devices plus liquid chambers).
pub const MAX_RINGS: usize = MAX_BALANCERS * MAX_CHAMBERS;
/// Default liquid segments per chamber.
pub const DEFAULT_SEGMENTS: usize = 8;
/// Default liquid fill (the fraction of the ring's circumference the gathered liquid spans).
pub const DEFAULT_FILL: f64 = 0.5;
/// Contact frequency of the neighbour penalty, Hz: k_c = m_p·R²·(2π·CONTACT_HZ)².
pub const CONTACT_HZ: f64 = 200.0;
/// Damping ratio of the neighbour contact.
pub const CONTACT_ZETA: f64 = 0.5;
/// Width of the drag's grip ramp as a fraction of the particle's weight (see the module docs).
pub const GRIP_RAMP: f64 = 0.05;

/// The kind of a self-balancing device.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BalancerKind {
    /// Balls free in a race.
    Ball,
    /// Liquid in one or more ring chambers.
    Liquid,
}

/// `[[balancer]]` as given (SI; validated by [`Balancers::add`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BalancerSpec {
    /// `kind`.
    pub kind: BalancerKind,
    /// `mass`: all balls or all the liquid, kg (> 0).
    pub mass: f64,
    /// `radius` R_b of the race or ring, m (> 0).
    pub radius: f64,
    /// `axial` y_b, m; default the drum's centre y_D.
    pub axial: Option<f64>,
    /// `drag`: balls, per ball; liquid, of all the liquid; N·m·s/rad (≥ 0).
    pub drag: f64,
    /// `count` of balls (1..=[`MAX_BALLS`]).
    pub count: Option<usize>,
    /// `ball_diameter`, m (> 0, count·diameter < 2π·R).
    pub ball_diameter: Option<f64>,
    /// `chambers` of liquid (default 1).
    pub chambers: Option<usize>,
    /// `chamber_axial`: y of each chamber, m (default all at `axial`).
    pub chamber_axial: Option<[f64; MAX_CHAMBERS]>,
    /// `segments` per chamber (default [`DEFAULT_SEGMENTS`]).
    pub segments: Option<usize>,
    /// `fill` ∈ (0, 1): the arc fraction the gathered liquid spans (default [`DEFAULT_FILL`]).
    pub fill: Option<f64>,
    /// `coupling` c_v between neighbouring segments, N·m·s/rad (default: the segment's drag).
    pub coupling: Option<f64>,
}

impl BalancerSpec {
    /// A ball balancer: `count` balls of diameter `ball_diameter` (m), total `mass` (kg), race
    /// radius `radius` (m), drag per ball (N·m·s/rad), in the drum's plane.
    pub fn balls(mass: f64, radius: f64, drag: f64, count: usize, ball_diameter: f64) -> Self {
        BalancerSpec {
            kind: BalancerKind::Ball,
            mass,
            radius,
            axial: None,
            drag,
            count: Some(count),
            ball_diameter: Some(ball_diameter),
            chambers: None,
            chamber_axial: None,
            segments: None,
            fill: None,
            coupling: None,
        }
    }
    /// A one-chamber liquid balancer with the model's defaults.
    pub fn liquid(mass: f64, radius: f64, drag: f64) -> Self {
        BalancerSpec { kind: BalancerKind::Liquid, count: None, ball_diameter: None, ..Self::balls(mass, radius, drag, 0, 0.0) }
    }
}

/// A validated ring: particles `start..start + n` of equal mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ring<T> {
    /// The device it belongs to.
    pub device: usize,
    /// First particle index.
    pub start: usize,
    /// Number of particles.
    pub n: usize,
    /// m_p, kg.
    pub mass: T,
    /// R, m.
    pub radius: T,
    /// y, m.
    pub axial: T,
    /// c_p, N·m·s/rad, per particle.
    pub drag: T,
    /// δ, the smallest angular spacing of neighbours, rad.
    pub gap: T,
    /// k_c, N·m/rad.
    pub contact_stiffness: T,
    /// c_c, N·m·s/rad.
    pub contact_damping: T,
    /// c_v, N·m·s/rad (0 for balls).
    pub coupling: T,
}

/// The validated devices of a machine, in fixed capacity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Balancers<T> {
    rings: [Ring<T>; MAX_RINGS],
    n_rings: usize,
    kinds: [BalancerKind; MAX_BALANCERS],
    n_devices: usize,
    n_particles: usize,
}

impl<T: Real> Default for Balancers<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real> Balancers<T> {
    /// No device.
    pub fn new() -> Self {
        let z = T::zero();
        let ring = Ring {
            device: 0,
            start: 0,
            n: 0,
            mass: z,
            radius: z,
            axial: z,
            drag: z,
            gap: z,
            contact_stiffness: z,
            contact_damping: z,
            coupling: z,
        };
        Balancers { rings: [ring; MAX_RINGS], n_rings: 0, kinds: [BalancerKind::Ball; MAX_BALANCERS], n_devices: 0, n_particles: 0 }
    }

    /// The rings, in device order (a ball device is one ring, a liquid device one per chamber).
    pub fn rings(&self) -> &[Ring<T>] {
        self.rings.get(..self.n_rings).unwrap_or(&[])
    }
    /// Number of devices.
    pub fn len(&self) -> usize {
        self.n_devices
    }
    /// `true` without devices.
    pub fn is_empty(&self) -> bool {
        self.n_devices == 0
    }
    /// Number of particles (balls and liquid segments) of all devices: the extra DOFs.
    pub fn n_particles(&self) -> usize {
        self.n_particles
    }
    /// The kind of device `i`.
    pub fn kind(&self, i: usize) -> Option<BalancerKind> {
        self.kinds.get(..self.n_devices).and_then(|k| k.get(i)).copied()
    }
    /// Total mass of all devices, kg.
    pub fn total_mass(&self) -> T {
        self.rings().iter().fold(T::zero(), |a, r| a + r.mass * c::<T>(r.n as f64))
    }

    /// Validates and adds a device; `drum_center_y` is the default `axial`. Errors name
    /// `balancer[i].field`.
    pub fn add(&mut self, spec: &BalancerSpec, drum_center_y: f64) -> Result<&mut Self> {
        let i = self.n_devices;
        let item = Item::Balancer(i as u16);
        if i >= MAX_BALANCERS {
            return Err(ModelError::new(item, "kind", ErrorKind::TooMany(MAX_BALANCERS), f64::NAN));
        }
        let mass = positive(item, "mass", spec.mass)?;
        let radius = positive(item, "radius", spec.radius)?;
        length(item, "radius", radius)?;
        let axial = length(item, "axial", spec.axial.unwrap_or(drum_center_y))?;
        let drag = non_negative(item, "drag", spec.drag)?;
        let two_pi = core::f64::consts::TAU;
        // (axial, particles, particle mass, drag, gap, coupling) per ring
        let mut rings: [(f64, usize, f64, f64, f64, f64); MAX_CHAMBERS] = [(0.0, 0, 0.0, 0.0, 0.0, 0.0); MAX_CHAMBERS];
        let n_rings;
        match spec.kind {
            BalancerKind::Ball => {
                for (f, present) in [
                    ("chambers", spec.chambers.is_some()),
                    ("chamber_axial", spec.chamber_axial.is_some()),
                    ("segments", spec.segments.is_some()),
                    ("fill", spec.fill.is_some()),
                    ("coupling", spec.coupling.is_some()),
                ] {
                    if present {
                        return Err(ModelError::new(item, f, ErrorKind::NotAllowedHere, f64::NAN));
                    }
                }
                let n = spec.count.ok_or(ModelError::new(item, "count", ErrorKind::Missing, f64::NAN))?;
                if n == 0 || n > MAX_BALLS {
                    return Err(ModelError::new(item, "count", ErrorKind::OutOfRange, n as f64));
                }
                let d = spec.ball_diameter.ok_or(ModelError::new(item, "ball_diameter", ErrorKind::Missing, f64::NAN))?;
                let d = positive(item, "ball_diameter", d)?;
                // the balls must fit: n·δ < 2π with δ = 2·asin(d/2R) (d < 2R)
                if !(d < 2.0 * radius) || !(n as f64 * 2.0 * libm::asin(d / (2.0 * radius)) < two_pi) {
                    return Err(ModelError::new(item, "ball_diameter", ErrorKind::OutOfRange, d));
                }
                let gap = 2.0 * libm::asin(d / (2.0 * radius));
                rings[0] = (axial, n, mass / n as f64, drag, gap, 0.0);
                n_rings = 1;
            }
            BalancerKind::Liquid => {
                for (f, present) in [("count", spec.count.is_some()), ("ball_diameter", spec.ball_diameter.is_some())] {
                    if present {
                        return Err(ModelError::new(item, f, ErrorKind::NotAllowedHere, f64::NAN));
                    }
                }
                let chambers = spec.chambers.unwrap_or(1);
                if chambers == 0 || chambers > MAX_CHAMBERS {
                    return Err(ModelError::new(item, "chambers", ErrorKind::OutOfRange, chambers as f64));
                }
                let segments = spec.segments.unwrap_or(DEFAULT_SEGMENTS);
                if segments < 2 || segments * chambers > MAX_PARTICLES_PER_DEVICE {
                    return Err(ModelError::new(item, "segments", ErrorKind::OutOfRange, segments as f64));
                }
                let fill = spec.fill.unwrap_or(DEFAULT_FILL);
                if !(fill > 0.0 && fill < 1.0) {
                    return Err(ModelError::new(item, "fill", ErrorKind::OutOfRange, fill));
                }
                let m_seg = mass / (chambers * segments) as f64;
                let drag_seg = drag / (chambers * segments) as f64;
                let coupling = non_negative(item, "coupling", spec.coupling.unwrap_or(drag_seg))?;
                for (k, slot) in rings.iter_mut().enumerate().take(chambers) {
                    let y = match spec.chamber_axial {
                        Some(ys) => length(item, "chamber_axial", ys.get(k).copied().unwrap_or(f64::NAN))?,
                        None => axial,
                    };
                    *slot = (y, segments, m_seg, drag_seg, two_pi * fill / segments as f64, coupling);
                }
                n_rings = chambers;
            }
        }
        let total: usize = rings.iter().take(n_rings).map(|r| r.1).sum();
        if self.n_rings + n_rings > MAX_RINGS || self.n_particles + total > MAX_PARTICLES {
            return Err(ModelError::new(item, "kind", ErrorKind::TooMany(MAX_PARTICLES), f64::NAN));
        }
        let wc = two_pi * CONTACT_HZ;
        for &(y, n, mp, cd, gap, cv) in rings.iter().take(n_rings) {
            let inertia = mp * radius * radius;
            let k = inertia * wc * wc;
            let ring = Ring {
                device: i,
                start: self.n_particles,
                n,
                mass: c(mp),
                radius: c(radius),
                axial: c(y),
                drag: c(cd),
                gap: c(gap),
                contact_stiffness: c(k),
                contact_damping: c(2.0 * CONTACT_ZETA * libm::sqrt(k * inertia * 0.5)),
                coupling: c(cv),
            };
            if let Some(s) = self.rings.get_mut(self.n_rings) {
                *s = ring;
            }
            self.n_rings += 1;
            self.n_particles += n;
        }
        if let Some(k) = self.kinds.get_mut(i) {
            *k = spec.kind;
        }
        self.n_devices += 1;
        Ok(self)
    }

    /// Initial angles ψ (rad, on the drum) at θ = 0: with gravity each ring's particles gathered
    /// at the bottom (φ = π/2), touching at the spacing 1.001·δ; without, evenly spread (a
    /// balanced ring) starting at π/2. Writes the first [`Self::n_particles`] entries.
    pub fn rest_angles(&self, gravity: bool, out: &mut [T]) {
        let half_pi = c::<T>(core::f64::consts::FRAC_PI_2);
        for r in self.rings() {
            let n = c::<T>(r.n as f64);
            let spacing = if gravity { r.gap * c(1.001) } else { c::<T>(core::f64::consts::TAU) / n };
            let first = if gravity { half_pi - spacing * (n - T::one()) * c(0.5) } else { half_pi };
            for (j, o) in out.iter_mut().skip(r.start).take(r.n).enumerate() {
                *o = first + spacing * c(j as f64);
            }
        }
    }
}

/// The share of the drag a particle feels at normal force N (N) with weight m_p·g (N): 1 without
/// gravity; with gravity 0 for N ≤ 0 (lifted off the outer wall), 1 for N ≥ [`GRIP_RAMP`]·m_p·g and
/// linear between (so that a particle held where its grip just vanishes is a smooth state, not a
/// chattering switch).
#[inline]
fn grip<T: Real>(normal: T, weight: T) -> T {
    if !(weight > T::zero()) {
        return T::one();
    }
    let ramp = weight * c(GRIP_RAMP);
    (normal / ramp).max(T::zero()).min(T::one())
}

/// A particle's position c_p (m), tangent t_p and inward normal n_p in tub axes at angle φ.
#[inline]
fn frame<T: Real>(m: &Machine<T>, r: &Ring<T>, phi: T) -> (Vec3<T>, Vec3<T>, Vec3<T>) {
    let (sn, cs) = phi.sin_cos();
    let cpt = Vec3::new(m.drum_center.x + r.radius * cs, r.axial, m.drum_center.z - r.radius * sn);
    (cpt, Vec3::new(-sn, T::zero(), -cs), Vec3::new(-cs, T::zero(), sn))
}

/// The neighbour torques τ (N·m) on every particle: the contact penalty and the liquid's
/// coupling; accumulates into `tau` (first n entries).
fn neighbour_torques<T: Real>(b: &Balancers<T>, psi: &[T], psidot: &[T], tau: &mut [T; MAX_PARTICLES]) {
    let two_pi = c::<T>(core::f64::consts::TAU);
    for r in b.rings() {
        if r.n < 2 {
            continue;
        }
        for j in 0..r.n {
            let (a, k) = (r.start + j, r.start + (j + 1) % r.n);
            let wrap = if j + 1 == r.n { two_pi } else { T::zero() };
            let (pa, pk) = (psi.get(a).copied().unwrap_or(T::zero()), psi.get(k).copied().unwrap_or(T::zero()));
            let (va, vk) = (psidot.get(a).copied().unwrap_or(T::zero()), psidot.get(k).copied().unwrap_or(T::zero()));
            let gap = pk + wrap - pa - r.gap;
            let rate = vk - va;
            let mut f = -r.coupling * rate; // on k; −f on a
            if gap < T::zero() {
                let push = -r.contact_stiffness * gap - r.contact_damping * rate;
                if push > T::zero() {
                    f += push;
                }
            }
            if let Some(t) = tau.get_mut(k) {
                *t += f;
            }
            if let Some(t) = tau.get_mut(a) {
                *t -= f;
            }
        }
    }
}

/// The accelerations of tub and particles: q̈ (m/s², rad/s²) returned, ψ̈ (rad/s²) written to
/// the first n entries of `psiddot`. Pose q (from the drawn configuration), rate q̇, particle
/// angles ψ and rates ψ̇ (rad, rad/s, relative to the drum), drum state θ, ω, ω̇. With no device
/// this is [`crate::large_motion::acceleration`]. Errors at gimbal lock or a singular mass matrix.
#[allow(clippy::too_many_arguments)]
pub fn acceleration<T: Real>(
    m: &Machine<T>,
    b: &Balancers<T>,
    q: &Vec6<T>,
    qdot: &Vec6<T>,
    psi: &[T],
    psidot: &[T],
    drive: &Drive<T>,
    psiddot: &mut [T],
) -> Result<Vec6<T>> {
    let r = q.fixed_rows::<3>(0).into_owned();
    let ang = q.fixed_rows::<3>(3).into_owned();
    let rdot = qdot.fixed_rows::<3>(0).into_owned();
    let angdot = qdot.fixed_rows::<3>(3).into_owned();
    let rot = rotation_matrix(&ang);
    let e_map = omega_map(&ang);
    let rt = rot.transpose();
    let v = rt * rdot;
    let w = e_map * angdot;
    let eye = Mat3::<T>::identity();
    let two = c::<T>(2.0);
    let gb = rt * Vec3::new(T::zero(), T::zero(), -m.gravity);

    let mut mu_sum = T::zero();
    let mut s = Vec3::zeros();
    let mut sdot = Vec3::zeros();
    let mut sddot = Vec3::zeros();
    let mut j_o = m.tub_inertia
        + Mat3::from_diagonal(&Vec3::new(m.drum_transverse_inertia, m.drum_polar_inertia, m.drum_transverse_inertia));
    let mut jdot_w = Vec3::zeros();
    let mut h_rel = Vec3::new(T::zero(), m.drum_polar_inertia * drive.omega, T::zero());
    let mut hdot_rel = Vec3::new(T::zero(), m.drum_polar_inertia * drive.omegadot, T::zero());
    let mut add_mass = |mu: T, ck: Vec3<T>, ckd: Vec3<T>, ckdd: Vec3<T>| {
        s += ck * mu;
        sdot += ckd * mu;
        sddot += ckdd * mu;
        j_o += (eye * ck.dot(&ck) - ck * ck.transpose()) * mu;
        jdot_w += ((eye * (ck.dot(&ckd) * two) - ckd * ck.transpose() - ck * ckd.transpose()) * w) * mu;
        h_rel += ck.cross(&ckd) * mu;
        hdot_rel += ck.cross(&ckdd) * mu;
    };
    for (mu, ecc, y, phi) in point_masses(m) {
        let th = drive.theta + phi;
        let (sn, cs) = th.sin_cos();
        let ck = Vec3::new(m.drum_center.x + ecc * cs, y, m.drum_center.z - ecc * sn);
        let dir_t = Vec3::new(-sn, T::zero(), -cs);
        let dir_n = Vec3::new(-cs, T::zero(), sn);
        add_mass(
            mu,
            ck,
            dir_t * (ecc * drive.omega),
            dir_t * (ecc * drive.omegadot) + dir_n * (ecc * drive.omega * drive.omega),
        );
        mu_sum += mu;
    }
    // particles: the known part of c̈ (ψ̈ = 0); their rows b_p, d_p, r_p follow below
    let mut rows: [(Vec6<T>, T, T); MAX_PARTICLES] = [(Vec6::zeros(), T::one(), T::zero()); MAX_PARTICLES];
    let mut tau = [T::zero(); MAX_PARTICLES];
    neighbour_torques(b, psi, psidot, &mut tau);
    let mut m_part = T::zero();
    for ring in b.rings() {
        let (mp, rad) = (ring.mass, ring.radius);
        for p in ring.start..ring.start + ring.n {
            let ps = psi.get(p).copied().unwrap_or(T::zero());
            let pd = psidot.get(p).copied().unwrap_or(T::zero());
            let phid = drive.omega + pd;
            let (ck, t, n) = frame(m, ring, drive.theta + ps);
            let ckd = t * (rad * phid);
            let ckdd = t * (rad * drive.omegadot) + n * (rad * phid * phid);
            add_mass(mp, ck, ckd, ckdd);
            m_part += mp;
            // the frame's share of the particle's acceleration: Ω×V + Ω×(Ω×c) + 2Ω×ċ
            let a_frame = w.cross(&v) + w.cross(&w.cross(&ck)) + w.cross(&ckd) * two;
            let normal = (rad * phid * phid - (gb - a_frame).dot(&n)) * mp; // N_p, ρ̂ = −n
            let drag = ring.drag * pd * grip(normal, mp * m.gravity);
            let r_p = mp * rad * t.dot(&(gb - a_frame)) - mp * rad * rad * drive.omegadot - drag
                + tau.get(p).copied().unwrap_or(T::zero());
            let mut bp = Vec6::zeros();
            bp.fixed_rows_mut::<3>(0).copy_from(&(t * (mp * rad)));
            bp.fixed_rows_mut::<3>(3).copy_from(&(ck.cross(&t) * (mp * rad)));
            if let Some(slot) = rows.get_mut(p) {
                *slot = (bp, mp * rad * rad, r_p);
            }
        }
    }
    let m_rest = (m.drum_mass - mu_sum).max(T::zero());
    add_mass(m_rest, m.drum_center, Vec3::zeros(), Vec3::zeros());
    let mass = m.tub_mass + m.drum_mass + m_part;

    let p_lin = v * mass + w.cross(&s) + sdot;
    let h_ang = s.cross(&v) + j_o * w + h_rel;
    let (mut f_b, mut m_b) = element_wrench(m, &rot, &r, &rdot, &w);
    f_b += gb * mass;
    m_b += s.cross(&gb);
    let rhs_f = f_b - w.cross(&p_lin) - w.cross(&sdot) - sddot;
    let rhs_m = m_b - w.cross(&h_ang) - v.cross(&p_lin) - sdot.cross(&v) - jdot_w - hdot_rel;

    let ss = skew(&s);
    let mut mb = Mat6::zeros();
    mb.fixed_view_mut::<3, 3>(0, 0).copy_from(&(eye * mass));
    mb.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-ss));
    mb.fixed_view_mut::<3, 3>(3, 0).copy_from(&ss);
    mb.fixed_view_mut::<3, 3>(3, 3).copy_from(&((j_o + j_o.transpose()) * c::<T>(0.5)));
    let mut h = Vec6::zeros();
    h.fixed_rows_mut::<3>(0).copy_from(&rhs_f);
    h.fixed_rows_mut::<3>(3).copy_from(&rhs_m);
    let n_p = b.n_particles();
    for (bp, dp, rp) in rows.iter().take(n_p) {
        mb -= bp * bp.transpose() / *dp;
        h -= bp * (*rp / *dp);
    }
    let mb = (mb + mb.transpose()) * c::<T>(0.5);
    let a = nalgebra::Cholesky::new(mb)
        .ok_or(ModelError::new(Item::System, "mass_matrix", ErrorKind::Singular, f64::NAN))?
        .solve(&h);
    for ((bp, dp, rp), out) in rows.iter().take(n_p).zip(psiddot.iter_mut()) {
        *out = (*rp - bp.dot(&a)) / *dp;
    }
    let vdot = a.fixed_rows::<3>(0).into_owned();
    let wdot = a.fixed_rows::<3>(3).into_owned();
    let rddot = rot * (vdot + w.cross(&v));
    let angddot = angle_rates(&ang, &(wdot - omega_map_rate(&ang, &angdot)))?;
    let mut out = Vec6::zeros();
    out.fixed_rows_mut::<3>(0).copy_from(&rddot);
    out.fixed_rows_mut::<3>(3).copy_from(&angddot);
    Ok(out)
}

/// Kinetic energy of the particles (J): ½·Σ m_p·|V + Ω×c_p + ċ_p|² (add
/// [`crate::large_motion::kinetic_energy`] for the rest).
pub fn kinetic_energy<T: Real>(m: &Machine<T>, b: &Balancers<T>, q: &Vec6<T>, qdot: &Vec6<T>, psi: &[T], psidot: &[T], drive: &Drive<T>) -> T {
    let ang = q.fixed_rows::<3>(3).into_owned();
    let v = rotation_matrix(&ang).transpose() * qdot.fixed_rows::<3>(0).into_owned();
    let w = omega_map(&ang) * qdot.fixed_rows::<3>(3).into_owned();
    let mut e = T::zero();
    for ring in b.rings() {
        for p in ring.start..ring.start + ring.n {
            let (ck, t, _) = frame(m, ring, drive.theta + psi.get(p).copied().unwrap_or(T::zero()));
            let vp = v + w.cross(&ck) + t * (ring.radius * (drive.omega + psidot.get(p).copied().unwrap_or(T::zero())));
            e += vp.dot(&vp) * ring.mass * c(0.5);
        }
    }
    e
}

/// Potential energy of the particles (J): their weight g·Σ m_p·z_p and the contact penalty
/// ½·k_c·g² of every closed gap (add [`crate::large_motion::potential_energy`] for the rest).
pub fn potential_energy<T: Real>(m: &Machine<T>, b: &Balancers<T>, q: &Vec6<T>, psi: &[T], theta: T) -> T {
    let ang = q.fixed_rows::<3>(3).into_owned();
    let r = q.fixed_rows::<3>(0).into_owned();
    let rot = rotation_matrix(&ang);
    let two_pi = c::<T>(core::f64::consts::TAU);
    let mut e = T::zero();
    for ring in b.rings() {
        for j in 0..ring.n {
            let p = ring.start + j;
            let (ck, _, _) = frame(m, ring, theta + psi.get(p).copied().unwrap_or(T::zero()));
            e += m.gravity * ring.mass * (r + rot * ck).z;
            if ring.n >= 2 {
                let k = ring.start + (j + 1) % ring.n;
                let wrap = if j + 1 == ring.n { two_pi } else { T::zero() };
                let gap = psi.get(k).copied().unwrap_or(T::zero()) + wrap - psi.get(p).copied().unwrap_or(T::zero()) - ring.gap;
                if gap < T::zero() {
                    e += ring.contact_stiffness * gap * gap * c(0.5);
                }
            }
        }
    }
    e
}

/// The resultant Σ m_p·R·e^{iψ_p} of the particles on the drum (kg·m), as (Re, Im) with the
/// unbalance convention (an unbalance U at phase φ is U·e^{iφ}).
pub fn resultant<T: Real>(b: &Balancers<T>, psi: &[T]) -> (T, T) {
    let mut re = T::zero();
    let mut im = T::zero();
    for ring in b.rings() {
        for p in ring.start..ring.start + ring.n {
            let (sn, cs) = psi.get(p).copied().unwrap_or(T::zero()).sin_cos();
            re += ring.mass * ring.radius * cs;
            im += ring.mass * ring.radius * sn;
        }
    }
    (re, im)
}

/// The static body wrench [F_b; M_b] about O in tub axes (N, N·m) at pose q with everything at
/// rest and the particles held at angles ψ (drum at θ): the elements' forces and the weight of
/// tub, drum, unbalances (on the axis, as in the static equilibrium) and particles. The static
/// pose with the devices is its zero.
pub fn static_wrench<T: Real>(m: &Machine<T>, b: &Balancers<T>, q: &Vec6<T>, psi: &[T], theta: T) -> Vec6<T> {
    let r = q.fixed_rows::<3>(0).into_owned();
    let ang = q.fixed_rows::<3>(3).into_owned();
    let rot = rotation_matrix(&ang);
    let gb = rot.transpose() * Vec3::new(T::zero(), T::zero(), -m.gravity);
    let zero = Vec3::zeros();
    let (mut f_b, mut m_b) = element_wrench(m, &rot, &r, &zero, &zero);
    // tub at O, the whole drum (unbalances on the axis in their planes) at d
    let mut s = m.drum_center * m.drum_mass;
    for (mu, _, y, _) in point_masses(m) {
        s += Vec3::new(T::zero(), y - m.drum_center.y, T::zero()) * mu;
    }
    let mut mass = m.tub_mass + m.drum_mass;
    for ring in b.rings() {
        for p in ring.start..ring.start + ring.n {
            let (ck, _, _) = frame(m, ring, theta + psi.get(p).copied().unwrap_or(T::zero()));
            s += ck * ring.mass;
            mass += ring.mass;
        }
    }
    f_b += gb * mass;
    m_b += s.cross(&gb);
    let mut out = Vec6::zeros();
    out.fixed_rows_mut::<3>(0).copy_from(&f_b);
    out.fixed_rows_mut::<3>(3).copy_from(&m_b);
    out
}

//! Large motion, gravity and nonlinear elements (docs/theory.md, "Gravity and large
//! motion"): the exact model whose small-motion limit is the linear one.
//!
//! - **Pose** q = (x, y, z, α, β, γ): the position r of the tub's centre of mass O from the drawn
//!   configuration (m) and finite Cardan angles with R = Rx(α)·Ry(β)·Rz(γ), tub → world (rad).
//!   A tub point a is at p(a) = r + R·a. Angular velocity in tub axes Ω = E(α, β, γ)·(α̇, β̇, γ̇),
//!   E = [Rz(γ)ᵀRy(β)ᵀe_x | Rz(γ)ᵀe_y | e_z] (singular at β = ±90°).
//! - **Potential** V(q) (N·m): every spring (tension f = f₀ + k·(ℓ − ℓ₀) along ê = (b − p)/ℓ,
//!   V = f₀·(ℓ − ℓ₀) + ½k·(ℓ − ℓ₀)²), every lateral shear spring ½k_lat·|(I − n̂n̂ᵀ)(p − a)|², every
//!   `components` element ½Σkᵢ·(p − a)ᵢ² (world axes), and gravity g·Σ m·z on the tub at O and the
//!   balanced drum at d. Its gradient is −Σ Jᵀ·F and its Hessian Σ Jᵀ·K_p·J − Σ F·∂²p/∂q², with
//!   J = ∂p/∂q = [I | ∂R/∂(α,β,γ)·a] and K_p = −∂F/∂p; for a spring K_p = k·êêᵀ + (f/ℓ)(I − êêᵀ).
//! - **Static equilibrium** q_s: the stable minimum of V, reached by continuation in the load
//!   (gravity and preloads scaled by λ from 0 to 1) with a damped Newton step and an Armijo line
//!   search on V at each λ, so the tub cannot jump to another equilibrium branch.
//! - **Linearisation** about q_s ([`Equilibrium`]): M = Bᵀ·M_b·B with B = diag(Rᵀ, E) and M_b the
//!   drawn mass matrix, A = ∂²V/∂q² (with `geometric` the part proportional to forces: tensions,
//!   weights), D = Σ Jᵀ·H_p·J, G = Eᵀ·G_b·E, K_ω̇ = J_p·∂(Eᵀe_y)/∂q, generalized forces Q = W·w_b
//!   from body wrenches w_b with W = diag(R, Eᵀ), and point maps J(a). With g = 0 and f₀ = 0 these
//!   are exactly the matrices of the linear model.
//! - **Equations of motion** ([`acceleration`]): the Newton–Euler (Kirchhoff) equations of the tub
//!   with the drum and the unbalance point masses moving relative to it on prescribed paths,
//!   written in tub axes about O with quasi-velocities V = Rᵀṙ, Ω:
//!   Ṗ + Ω×P = F_b and Ḣ + Ω×H + V×P = M_b, P = m·V + Ω×s + ṡ, H = s×V + J_O·Ω + Σμ·c×ċ + J_p·ω·e_y
//!   (s the first moment and J_O the inertia about O of everything, both time-varying with the
//!   unbalance positions c(t)). They are equivalent to Lagrange's equations in q (the generalized
//!   equations are Bᵀ times them), and need no inverse of a q-dependent mass matrix beyond the
//!   6×6 body one.
//!
//! Nothing here allocates; every function is generic over [`Real`].

use crate::assembly::{skew, ALPHA, BETA, GAMMA};
use crate::element::Form;
use crate::error::{ErrorKind, Item, ModelError, Result};
use crate::model::{Element, Machine, MAX_DAMPERS, MAX_SPRINGS};
use crate::{c, Mat3, Mat6, Real, Vec3, Vec6};
use nalgebra::Matrix3x6;

mod equilibrium;
mod kinematics;

pub use equilibrium::*;
pub use kinematics::*;

/// The balanced drum's masses in tub axes (docs/theory.md: the drum at rest, every unbalance counted as
/// part of it): the rest of the drum m₂ − Σμₖ at d and each unbalance's μₖ on the axis in its own
/// plane, c⁰ₖ = (x_D, yₖ, z_D). With `amount`-only unbalances this is m₂ at d.
fn balanced_masses<T: Real>(m: &Machine<T>) -> impl Iterator<Item = (T, Vec3<T>)> + '_ {
    let mut mu_sum = T::zero();
    for (mu, _, _, _) in point_masses(m) {
        mu_sum += mu;
    }
    let rest = core::iter::once(((m.drum_mass - mu_sum).max(T::zero()), m.drum_center));
    rest.chain(point_masses(m).map(move |(mu, _, y, _)| (mu, Vec3::new(m.drum_center.x, y, m.drum_center.z))))
}

/// The force of an elastic element on the tub (world axes, N) and its stiffness −∂F/∂p split into
/// the elastic part and the part proportional to the tension (N/m), plus its potential (N·m) and
/// the axial tension (N), at tub-point position `p`, with preload scaled by `load`.
struct SpringState<T: Real> {
    force: Vec3<T>,
    k_elastic: Mat3<T>,
    k_geometric: Mat3<T>,
    potential: T,
    tension: T,
}

fn spring_state<T: Real>(e: &Element<T>, p: &Vec3<T>, load: T) -> SpringState<T> {
    let u = p - e.attach;
    let eye = Mat3::identity();
    match e.form {
        Form::Components => {
            let k = Mat3::from_diagonal(&e.components);
            SpringState {
                force: -(k * u),
                k_elastic: k,
                k_geometric: Mat3::zeros(),
                potential: u.dot(&(k * u)) * c(0.5),
                tension: T::zero(),
            }
        }
        // The paper's projection has no large-motion counterpart; its drawn tensor acts on the
        // point's displacement in world axes (used only where the linear model is asked for).
        Form::Paper => SpringState {
            force: -(e.tensor * u),
            k_elastic: e.tensor,
            k_geometric: Mat3::zeros(),
            potential: u.dot(&(e.tensor * u)) * c(0.5),
            tension: T::zero(),
        },
        Form::Axial => {
            let n = e.direction;
            let proj = eye - n * n.transpose();
            let pu = proj * u;
            let lateral_force = -(pu * e.lateral);
            let lateral_potential = pu.dot(&pu) * e.lateral * c(0.5);
            let f0 = e.preload * load;
            match e.world_end() {
                Some(b) => {
                    let d = b - p;
                    let l = d.norm();
                    let l0 = e.length.unwrap_or(l);
                    let ehat = if l > T::zero() { d / l } else { n };
                    let stretch = l - l0;
                    let f = f0 + e.axial * stretch;
                    let ee = ehat * ehat.transpose();
                    let geo = if l > T::zero() { (eye - ee) * (f / l) } else { Mat3::zeros() };
                    SpringState {
                        force: ehat * f + lateral_force,
                        k_elastic: ee * e.axial + proj * e.lateral,
                        k_geometric: geo,
                        potential: f0 * stretch + e.axial * stretch * stretch * c(0.5) + lateral_potential,
                        tension: f,
                    }
                }
                None => {
                    // length unknown: the infinitely long element (fixed direction n̂)
                    let stretch = -n.dot(&u);
                    let f = f0 + e.axial * stretch;
                    SpringState {
                        force: n * f + lateral_force,
                        k_elastic: n * n.transpose() * e.axial + proj * e.lateral,
                        k_geometric: Mat3::zeros(),
                        potential: f0 * stretch + e.axial * stretch * stretch * c(0.5) + lateral_potential,
                        tension: f,
                    }
                }
            }
        }
    }
}

/// The force of an elastic element on the tub at tub-point position `p` (world axes, N): the
/// force part of [`spring_state`] alone, for the equations of motion.
#[inline]
fn spring_force<T: Real>(e: &Element<T>, p: &Vec3<T>) -> Vec3<T> {
    let u = p - e.attach;
    match e.form {
        Form::Components => -u.component_mul(&e.components),
        Form::Paper => -(e.tensor * u),
        Form::Axial => {
            let n = e.direction;
            let lateral = if e.lateral != T::zero() { -(u - n * n.dot(&u)) * e.lateral } else { Vec3::zeros() };
            match e.world_end() {
                Some(b) => {
                    let d = b - p;
                    let l = d.norm();
                    let l0 = e.length.unwrap_or(l);
                    let ehat = if l > T::zero() { d / l } else { n };
                    ehat * (e.preload + e.axial * (l - l0)) + lateral
                }
                None => n * (e.preload - e.axial * n.dot(&u)) + lateral,
            }
        }
    }
}

/// ê = (b − p)/|b − p|, the element's current unit axis from the tub point at `p` towards its world
/// end b; n̂ when the length is unknown (the infinitely long element) or the points coincide.
#[inline]
fn current_axis<T: Real>(e: &Element<T>, p: &Vec3<T>) -> Vec3<T> {
    match e.world_end() {
        Some(b) => {
            let d = b - p;
            let l = d.norm();
            if l > T::zero() {
                d / l
            } else {
                e.direction
            }
        }
        None => e.direction,
    }
}

/// The force of a damper on the tub at tub-point position `p` moving at ṗ (world axes, N):
/// −H_p·ṗ of [`damper_tensor`], without forming the tensor.
#[inline]
fn damper_force<T: Real>(e: &Element<T>, p: &Vec3<T>, pdot: &Vec3<T>) -> Vec3<T> {
    match e.form {
        Form::Components => -pdot.component_mul(&e.components),
        Form::Paper => -(e.tensor * pdot),
        Form::Axial => {
            let n = e.direction;
            let ehat = current_axis(e, p);
            let lateral = if e.lateral != T::zero() { -(pdot - n * n.dot(pdot)) * e.lateral } else { Vec3::zeros() };
            -(ehat * (ehat.dot(pdot) * e.axial)) + lateral
        }
    }
}

/// The damping tensor H_p (N·s/m) of a damper at tub-point position `p` (world axes): the force on
/// the tub is −H_p·ṗ (axial: h·êêᵀ + h_lat·(I − n̂n̂ᵀ); components: diag(h)).
fn damper_tensor<T: Real>(e: &Element<T>, p: &Vec3<T>) -> Mat3<T> {
    match e.form {
        Form::Components => Mat3::from_diagonal(&e.components),
        Form::Paper => e.tensor,
        Form::Axial => {
            let n = e.direction;
            let ehat = current_axis(e, p);
            ehat * ehat.transpose() * e.axial + (Mat3::identity() - n * n.transpose()) * e.lateral
        }
    }
}

/// The potential with gravity and preloads scaled by `load` (N·m), its gradient ∂V/∂q and its
/// Hessian split into elastic and force-proportional (geometric) parts.
struct StaticTerms<T: Real> {
    potential: T,
    gradient: Vec6<T>,
    hessian_elastic: Mat6<T>,
    hessian_geometric: Mat6<T>,
}

fn static_terms<T: Real>(m: &Machine<T>, q: &Vec6<T>, load: T) -> StaticTerms<T> {
    let (r, ang) = split(q);
    let rot = rotation(&ang);
    let mut out = StaticTerms {
        potential: T::zero(),
        gradient: Vec6::zeros(),
        hessian_elastic: Mat6::zeros(),
        hessian_geometric: Mat6::zeros(),
    };
    for e in m.springs() {
        let p = r + rot.r * e.attach;
        let s = spring_state(e, &p, load);
        let j = point_jacobian(&rot, &e.attach);
        out.potential += s.potential;
        out.gradient -= j.transpose() * s.force;
        out.hessian_elastic += j.transpose() * s.k_elastic * j;
        out.hessian_geometric += j.transpose() * s.k_geometric * j - point_hessian_dot(&rot, &e.attach, &s.force);
    }
    let g = m.gravity * load;
    if g > T::zero() {
        // tub at O: V = m₁·g·z; the balanced drum's masses μ at c: V = μ·g·(r + R·c)_z
        out.potential += g * m.tub_mass * r.z;
        if let Some(v) = out.gradient.get_mut(2) {
            *v += g * m.tub_mass;
        }
        for (mu, cpt) in balanced_masses(m) {
            let pc = r + rot.r * cpt;
            out.potential += g * mu * pc.z;
            let weight = Vec3::new(T::zero(), T::zero(), -g * mu);
            out.gradient -= point_jacobian(&rot, &cpt).transpose() * weight;
            out.hessian_geometric -= point_hessian_dot(&rot, &cpt, &weight);
        }
    }
    let sym = |h: Mat6<T>| (h + h.transpose()) * c::<T>(0.5);
    out.hessian_elastic = sym(out.hessian_elastic);
    out.hessian_geometric = sym(out.hessian_geometric);
    out
}

/// The exact potential V(q) (N·m) with gravity and preloads: elements and weights (docs/theory.md).
pub fn potential<T: Real>(m: &Machine<T>, q: &Vec6<T>) -> T {
    static_terms(m, q, T::one()).potential
}

/// ∂V/∂q at q (N, N·m): the negative of the static generalized force.
pub fn potential_gradient<T: Real>(m: &Machine<T>, q: &Vec6<T>) -> Vec6<T> {
    static_terms(m, q, T::one()).gradient
}

/// ∂²V/∂q² at q (N/m, N, N·m): the tangent stiffness.
pub fn potential_hessian<T: Real>(m: &Machine<T>, q: &Vec6<T>) -> Mat6<T> {
    let s = static_terms(m, q, T::one());
    s.hessian_elastic + s.hessian_geometric
}

/// Checks the fields that gravity and preload need: every angle-form spring's `length`, and the
/// tensor projection on every spring and damper.
pub fn require_static_geometry<T: Real>(m: &Machine<T>) -> Result<()> {
    for (i, e) in m.springs().iter().enumerate() {
        let item = Item::Spring(i as u16);
        if e.form == Form::Paper {
            return Err(ModelError::new(item, "projection", ErrorKind::PaperProjection, f64::NAN));
        }
        if e.form == Form::Axial && e.length.is_none() {
            return Err(ModelError::new(item, "length", ErrorKind::MissingForLargeMotion, f64::NAN));
        }
    }
    for (i, e) in m.dampers().iter().enumerate() {
        if e.form == Form::Paper {
            return Err(ModelError::new(Item::Damper(i as u16), "projection", ErrorKind::PaperProjection, f64::NAN));
        }
    }
    Ok(())
}

/// Checks what the large-motion model needs: [`require_static_geometry`], every angle-form
/// damper's `length`, and each unbalance's `mass` unless there is a single unbalance in the
/// drum's plane (then the whole drum is its mass).
pub fn require_large_motion<T: Real>(m: &Machine<T>) -> Result<()> {
    require_static_geometry(m)?;
    for (i, e) in m.dampers().iter().enumerate() {
        if e.form == Form::Axial && e.length.is_none() {
            return Err(ModelError::new(Item::Damper(i as u16), "length", ErrorKind::MissingForLargeMotion, f64::NAN));
        }
    }
    let single = m.unbalances().len() == 1;
    for (i, u) in m.unbalances().iter().enumerate() {
        let in_plane = (u.axial - m.drum_center.y).abs() <= c::<T>(1e-12) * (T::one() + m.drum_center.y.abs());
        if u.mass.is_none() && !(single && in_plane) && u.amount != T::zero() {
            return Err(ModelError::new(Item::Unbalance(i as u16), "mass", ErrorKind::MissingForLargeMotion, f64::NAN));
        }
    }
    Ok(())
}

/// The linearisation about a static equilibrium (docs/theory.md): the linear model's matrices and maps
/// at q_s, in the same coordinates (increments of x, y, z, α, β, γ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Equilibrium<T: Real> {
    /// q_s, m and rad from the drawn configuration.
    pub pose: Vec6<T>,
    /// M = Bᵀ·M_b·B, B = diag(Rᵀ, E): kg, kg·m, kg·m².
    pub mass: Mat6<T>,
    /// A = ∂²V/∂q² at q_s: N/m, N, N·m.
    pub stiffness: Mat6<T>,
    /// The part of A proportional to forces (tensions and weights).
    pub geometric: Mat6<T>,
    /// D = Σ Jᵀ·H_p·J: N·s/m, N·s, N·m·s.
    pub damping: Mat6<T>,
    /// G(ω)/ω = Eᵀ·G_b(1)·E: kg·m².
    pub gyroscopic_per_speed: Mat6<T>,
    /// K_ω̇ = J_p·∂(Eᵀe_y)/∂q: kg·m².
    pub k_omegadot: Mat6<T>,
    /// W = diag(R, Eᵀ): a wrench [force; moment about O] in tub axes → generalized force.
    pub wrench_map: Mat6<T>,
    /// g_b = Rᵀ·(0, 0, −g): gravity in tub axes at q_s, m/s².
    pub gravity_tub: Vec3<T>,
    /// Each spring's tension at q_s (N; 0 for `components` elements).
    pub tensions: [T; MAX_SPRINGS],
    /// Each spring's (then damper's: 0) vertical force on the tub at q_s, N.
    pub vertical_forces: [T; MAX_SPRINGS + MAX_DAMPERS],
}

/// Linearises `m` about q_s and stores the result in `m` (its elements' tensors and transfer maps
/// become the tangent ones at q_s).
pub fn apply_linearisation<T: Real>(m: &mut Machine<T>, q_s: Vec6<T>) {
    let (r, ang) = split(&q_s);
    let rot = rotation(&ang);
    let e_map = omega_map(&ang);
    let mut w = Mat6::zeros();
    w.fixed_view_mut::<3, 3>(0, 0).copy_from(&rot.r);
    w.fixed_view_mut::<3, 3>(3, 3).copy_from(&e_map.transpose());
    let mass = mass_matrix_at(m, &q_s);
    let st = static_terms(m, &q_s, T::one());
    let mut g1 = Mat6::zeros();
    let h1 = skew(&Vec3::new(T::zero(), m.drum_polar_inertia, T::zero()));
    // Ω × (J_p·ω·e_y) = −[J_p·ω·e_y]×·E·α̇  →  G = −Eᵀ·[J_p·e_y]×·E per unit ω
    g1.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-(e_map.transpose() * h1 * e_map)));
    let jp = m.drum_polar_inertia;
    let (sb, cb) = (ang.y.sin(), ang.y.cos());
    let (sg, cg) = (ang.z.sin(), ang.z.cos());
    let mut kw = Mat6::zeros();
    // Eᵀe_y = (−cos β·sin γ, cos γ, 0)
    if let Some(v) = kw.get_mut((ALPHA, BETA)) {
        *v = jp * sb * sg;
    }
    if let Some(v) = kw.get_mut((ALPHA, GAMMA)) {
        *v = -jp * cb * cg;
    }
    if let Some(v) = kw.get_mut((BETA, GAMMA)) {
        *v = -jp * sg;
    }
    let mut damping = Mat6::zeros();
    let mut tensions = [T::zero(); MAX_SPRINGS];
    let mut vertical = [T::zero(); MAX_SPRINGS + MAX_DAMPERS];
    for (i, e) in m.springs_mut().iter_mut().enumerate() {
        let p = r + rot.r * e.attach;
        let s = spring_state(e, &p, T::one());
        e.tensor = s.k_elastic + s.k_geometric;
        e.transfer = point_jacobian(&rot, &e.attach);
        if let Some(t) = tensions.get_mut(i) {
            *t = s.tension;
        }
        if let Some(v) = vertical.get_mut(i) {
            *v = s.force.z;
        }
    }
    for e in m.dampers_mut().iter_mut() {
        let p = r + rot.r * e.attach;
        e.tensor = damper_tensor(e, &p);
        e.transfer = point_jacobian(&rot, &e.attach);
        damping += e.transfer.transpose() * e.tensor * e.transfer;
    }
    let sym = |h: Mat6<T>| (h + h.transpose()) * c::<T>(0.5);
    m.equilibrium = Some(Equilibrium {
        pose: q_s,
        mass: sym(mass),
        stiffness: st.hessian_elastic + st.hessian_geometric,
        geometric: st.hessian_geometric,
        damping: sym(damping),
        gyroscopic_per_speed: g1,
        k_omegadot: kw,
        wrench_map: w,
        gravity_tub: rot.r.transpose() * Vec3::new(T::zero(), T::zero(), -m.gravity),
        tensions,
        vertical_forces: vertical,
    });
}

/// The mass matrix in q at pose q with the drum balanced (the unbalances counted as part of it):
/// Bᵀ·M_b·B, B = diag(Rᵀ, E), M_b the drawn mass matrix (kg, kg·m, kg·m²). The kinetic energy of
/// the tub and the non-spinning drum is ½·q̇ᵀ·M(q)·q̇.
pub fn mass_matrix_at<T: Real>(m: &Machine<T>, q: &Vec6<T>) -> Mat6<T> {
    let (_, ang) = split(q);
    let mut b = Mat6::zeros();
    b.fixed_view_mut::<3, 3>(0, 0).copy_from(&rotation_matrix(&ang).transpose());
    b.fixed_view_mut::<3, 3>(3, 3).copy_from(&omega_map(&ang));
    b.transpose() * balanced_body_mass(m) * b
}

/// The body mass matrix about O in tub axes with the balanced drum of [`balanced_masses`]:
/// [[m·I, −[s]×], [[s]×, J_O]] with s = Σμ·c and J_O = J₁ + diag(J_a, J_p, J_a) + Σμ·[c]×ᵀ[c]×.
/// It is the drawn mass matrix when no unbalance is given by its `mass`.
fn balanced_body_mass<T: Real>(m: &Machine<T>) -> Mat6<T> {
    if m.unbalances().iter().all(|u| u.mass.is_none()) {
        return m.drawn_mass_matrix();
    }
    let eye = Mat3::identity();
    let mut s = Vec3::zeros();
    let mut j_o = m.tub_inertia
        + Mat3::from_diagonal(&Vec3::new(m.drum_transverse_inertia, m.drum_polar_inertia, m.drum_transverse_inertia));
    for (mu, cpt) in balanced_masses(m) {
        s += cpt * mu;
        j_o += (eye * cpt.dot(&cpt) - cpt * cpt.transpose()) * mu;
    }
    let mut mb = Mat6::zeros();
    mb.fixed_view_mut::<3, 3>(0, 0).copy_from(&(eye * m.total_mass()));
    mb.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&s)));
    mb.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&s));
    mb.fixed_view_mut::<3, 3>(3, 3).copy_from(&((j_o + j_o.transpose()) * c::<T>(0.5)));
    mb
}

/// ∂p(a)/∂q at the machine's static equilibrium, or T(a) without one: the map from the linear q
/// to a tub point's displacement (m/m, m/rad).
pub fn point_map<T: Real>(m: &Machine<T>, a: &Vec3<T>) -> Matrix3x6<T> {
    match &m.equilibrium {
        Some(eq) => point_jacobian(&rotation(&eq.pose.fixed_rows::<3>(3).into_owned()), a),
        None => crate::assembly::point_transfer(a),
    }
}

/// The position of tub point a at pose q: p(a) = r + R·a (m, world axes).
pub fn point_position<T: Real>(q: &Vec6<T>, a: &Vec3<T>) -> Vec3<T> {
    let (r, ang) = split(q);
    r + rotation_matrix(&ang) * a
}

/// The drum state a nonlinear evaluation needs: θ (rad, relative to the tub), ω (rad/s), ω̇ (rad/s²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive<T> {
    /// θ, rad.
    pub theta: T,
    /// ω, rad/s.
    pub omega: T,
    /// ω̇, rad/s².
    pub omegadot: T,
}

/// The unbalance point masses: (μₖ, eₖ = Uₖ/μₖ, yₖ, φₖ), with the single-unbalance rule of
/// docs/theory.md (an `amount`-only entry in the drum's plane makes the whole drum its mass).
pub(crate) fn point_masses<T: Real>(m: &Machine<T>) -> impl Iterator<Item = (T, T, T, T)> + '_ {
    m.unbalances().iter().filter_map(move |u| {
        // an `amount`-only entry is the whole drum's offset (μ = m₂); a `mass` entry keeps its mass
        // on the axis even at U = 0
        let mu = u.mass.unwrap_or(m.drum_mass);
        if mu > T::zero() && (u.amount > T::zero() || u.mass.is_some()) {
            Some((mu, u.amount / mu, u.axial, u.phase))
        } else {
            None
        }
    })
}

/// The forces of every element on the tub at pose q and rate q̇, as a body wrench about O in tub
/// axes [F_b; M_b] (N, N·m). Spring forces include preloads; dashpots h·ℓ̇·ê.
pub(crate) fn element_wrench<T: Real>(m: &Machine<T>, rot: &Mat3<T>, r: &Vec3<T>, v_world: &Vec3<T>, w_body: &Vec3<T>) -> (Vec3<T>, Vec3<T>) {
    let mut f_b = Vec3::zeros();
    let mut m_b = Vec3::zeros();
    let rt = rot.transpose();
    for e in m.springs() {
        let p = r + rot * e.attach;
        let fb = rt * spring_force(e, &p);
        f_b += fb;
        m_b += e.attach.cross(&fb);
    }
    for e in m.dampers() {
        let p = r + rot * e.attach;
        let pdot = v_world + rot * w_body.cross(&e.attach);
        let fb = rt * damper_force(e, &p, &pdot);
        f_b += fb;
        m_b += e.attach.cross(&fb);
    }
    (f_b, m_b)
}

/// q̈ of the exact model (docs/theory.md, "Equations of motion"): pose q (m, rad), rate q̇ (m/s, rad/s), drum
/// state θ, ω, ω̇; m/s² and rad/s². Errors only at gimbal lock or a singular body mass matrix.
///
/// The drum's angle is prescribed; the drive torque keeping it there acts back on the tub, and is
/// part of the equations (J_p·ω̇·e_y and the unbalances' c×c̈ in Ḣ).
pub fn acceleration<T: Real>(m: &Machine<T>, q: &Vec6<T>, qdot: &Vec6<T>, drive: &Drive<T>) -> Result<Vec6<T>> {
    acceleration_with(m, q, qdot, drive, &(Vec3::zeros(), Vec3::zeros()))
}

/// [`acceleration`] with an extra applied body wrench [F_b; M_b] about O in tub axes (N, N·m):
/// the friction sliders' and end stops' forces of [`crate::friction`], whose state lives outside
/// the pose.
pub fn acceleration_with<T: Real>(
    m: &Machine<T>,
    q: &Vec6<T>,
    qdot: &Vec6<T>,
    drive: &Drive<T>,
    extra: &(Vec3<T>, Vec3<T>),
) -> Result<Vec6<T>> {
    let (r, ang) = split(q);
    let (rdot, angdot) = split(qdot);
    let rot = rotation_matrix(&ang);
    let e_map = omega_map(&ang);
    let rt = rot.transpose();
    let v = rt * rdot;
    let w = e_map * angdot;
    let eye = Mat3::identity();

    // mass distribution in tub axes: the balanced rest of the drum at d, the point masses at c(t)
    let mut mu_sum = T::zero();
    let mut s = Vec3::zeros();
    let mut sdot = Vec3::zeros();
    let mut sddot = Vec3::zeros();
    let mut j_o = m.tub_inertia
        + Mat3::from_diagonal(&Vec3::new(m.drum_transverse_inertia, m.drum_polar_inertia, m.drum_transverse_inertia));
    let mut jdot_w = Vec3::zeros();
    let mut h_rel = Vec3::new(T::zero(), m.drum_polar_inertia * drive.omega, T::zero());
    let mut hdot_rel = Vec3::new(T::zero(), m.drum_polar_inertia * drive.omegadot, T::zero());
    for (mu, ecc, y, phi) in point_masses(m) {
        let th = drive.theta + phi;
        let (sn, cs) = (th.sin(), th.cos());
        let ck = Vec3::new(m.drum_center.x + ecc * cs, y, m.drum_center.z - ecc * sn);
        let dir_t = Vec3::new(-sn, T::zero(), -cs); // ∂c/∂θ / e
        let dir_n = Vec3::new(-cs, T::zero(), sn); // ∂²c/∂θ² / e
        let ckd = dir_t * (ecc * drive.omega);
        let ckdd = dir_t * (ecc * drive.omegadot) + dir_n * (ecc * drive.omega * drive.omega);
        mu_sum += mu;
        s += ck * mu;
        sdot += ckd * mu;
        sddot += ckdd * mu;
        j_o += (eye * ck.dot(&ck) - ck * ck.transpose()) * mu;
        jdot_w += ((eye * (ck.dot(&ckd) * c::<T>(2.0)) - ckd * ck.transpose() - ck * ckd.transpose()) * w) * mu;
        h_rel += ck.cross(&ckd) * mu;
        hdot_rel += ck.cross(&ckdd) * mu;
    }
    let m_rest = (m.drum_mass - mu_sum).max(T::zero());
    s += m.drum_center * m_rest;
    j_o += (eye * m.drum_center.dot(&m.drum_center) - m.drum_center * m.drum_center.transpose()) * m_rest;
    let mass = m.tub_mass + m.drum_mass;

    let p_lin = v * mass + w.cross(&s) + sdot;
    let h_ang = s.cross(&v) + j_o * w + h_rel;

    // applied wrench in tub axes
    let (mut f_b, mut m_b) = element_wrench(m, &rot, &r, &rdot, &w);
    f_b += extra.0;
    m_b += extra.1;
    if m.gravity > T::zero() {
        let gb = rt * Vec3::new(T::zero(), T::zero(), -m.gravity);
        f_b += gb * mass;
        m_b += s.cross(&gb);
    }

    let rhs_f = f_b - w.cross(&p_lin) - w.cross(&sdot) - sddot;
    let rhs_m = m_b - w.cross(&h_ang) - v.cross(&p_lin) - sdot.cross(&v) - jdot_w - hdot_rel;
    // [[m·I, −[s]×], [[s]×, J_O]]·[V̇; Ω̇] = [rhs_f; rhs_m] by its Schur complement: V̇ = (rhs_f + s×…)
    // eliminated, J_c·Ω̇ = rhs_m − s × rhs_f / m with J_c = J_O + [s]×[s]×/m the inertia about the
    // centre of mass (symmetric positive definite)
    let ss = skew(&s);
    let j_c = j_o + ss * ss / mass;
    let j_c = (j_c + j_c.transpose()) * c::<T>(0.5);
    let wdot = nalgebra::Cholesky::new(j_c)
        .ok_or(ModelError::new(Item::System, "mass_matrix", ErrorKind::Singular, f64::NAN))?
        .solve(&(rhs_m - s.cross(&rhs_f) / mass));
    let vdot = (rhs_f + ss * wdot) / mass;
    let rddot = rot * (vdot + w.cross(&v));
    let angddot = angle_rates(&ang, &(wdot - omega_map_rate(&ang, &angdot)))?;
    let mut out = Vec6::zeros();
    out.fixed_rows_mut::<3>(0).copy_from(&rddot);
    out.fixed_rows_mut::<3>(3).copy_from(&angddot);
    Ok(out)
}

/// Kinetic energy T (J) of the exact model at pose q, rate q̇ and drum state (with the point
/// masses at their positions and velocities): ½·Σ m·|v|² + ½·ωᵀJω over tub, drum and unbalances.
pub fn kinetic_energy<T: Real>(m: &Machine<T>, q: &Vec6<T>, qdot: &Vec6<T>, drive: &Drive<T>) -> T {
    let (_, ang) = split(q);
    let (rdot, angdot) = split(qdot);
    let rot = rotation_matrix(&ang);
    let v = rot.transpose() * rdot;
    let w = omega_map(&ang) * angdot;
    let half = c::<T>(0.5);
    let mut t = v.dot(&v) * m.tub_mass * half + w.dot(&(m.tub_inertia * w)) * half;
    let wd = w + Vec3::new(T::zero(), drive.omega, T::zero());
    let jd = Mat3::from_diagonal(&Vec3::new(m.drum_transverse_inertia, m.drum_polar_inertia, m.drum_transverse_inertia));
    t += wd.dot(&(jd * wd)) * half;
    let mut mu_sum = T::zero();
    for (mu, ecc, y, phi) in point_masses(m) {
        let th = drive.theta + phi;
        let (sn, cs) = (th.sin(), th.cos());
        let ck = Vec3::new(m.drum_center.x + ecc * cs, y, m.drum_center.z - ecc * sn);
        let ckd = Vec3::new(-sn, T::zero(), -cs) * (ecc * drive.omega);
        let vk = v + w.cross(&ck) + ckd;
        t += vk.dot(&vk) * mu * half;
        mu_sum += mu;
    }
    let vd = v + w.cross(&m.drum_center);
    t + vd.dot(&vd) * (m.drum_mass - mu_sum).max(T::zero()) * half
}

/// Potential energy (J) of the exact model at pose q with the unbalance masses at their positions
/// for drum angle θ: the elements' potential plus g·Σ m·z.
pub fn potential_energy<T: Real>(m: &Machine<T>, q: &Vec6<T>, theta: T) -> T {
    let (r, ang) = split(q);
    let rot = rotation_matrix(&ang);
    let mut v = T::zero();
    for e in m.springs() {
        let p = r + rot * e.attach;
        v += spring_state(e, &p, T::one()).potential;
    }
    if m.gravity > T::zero() {
        let mut mu_sum = T::zero();
        v += m.gravity * m.tub_mass * r.z;
        for (mu, ecc, y, phi) in point_masses(m) {
            let th = theta + phi;
            let ck = Vec3::new(m.drum_center.x + ecc * th.cos(), y, m.drum_center.z - ecc * th.sin());
            v += m.gravity * mu * (r + rot * ck).z;
            mu_sum += mu;
        }
        v += m.gravity * (m.drum_mass - mu_sum).max(T::zero()) * (r + rot * m.drum_center).z;
    }
    v
}

/// The power the dampers dissipate at pose q and rate q̇ (W, ≥ 0).
pub fn damper_power<T: Real>(m: &Machine<T>, q: &Vec6<T>, qdot: &Vec6<T>) -> T {
    let (r, ang) = split(q);
    let (rdot, angdot) = split(qdot);
    let rot = rotation_matrix(&ang);
    let w = omega_map(&ang) * angdot;
    let mut p_sum = T::zero();
    for e in m.dampers() {
        let p = r + rot * e.attach;
        let pdot = rdot + rot * w.cross(&e.attach);
        p_sum += pdot.dot(&(damper_tensor(e, &p) * pdot));
    }
    p_sum
}

/// Each spring's tension (N; 0 for `components`) and force on the tub (world axes, N) at pose q.
pub fn spring_forces<T: Real>(m: &Machine<T>, q: &Vec6<T>, out: &mut [(T, Vec3<T>)]) {
    let (r, ang) = split(q);
    let rot = rotation_matrix(&ang);
    for (e, o) in m.springs().iter().zip(out.iter_mut()) {
        let p = r + rot * e.attach;
        let tension = match (e.form, e.world_end()) {
            (Form::Axial, Some(b)) => e.preload + e.axial * ((b - p).norm() - e.length.unwrap_or(T::zero())),
            (Form::Axial, None) => e.preload - e.axial * e.direction.dot(&(p - e.attach)),
            _ => T::zero(),
        };
        *o = (tension, spring_force(e, &p));
    }
}

/// Each damper's force on the tub (world axes, N) at pose q and rate q̇.
pub fn damper_forces<T: Real>(m: &Machine<T>, q: &Vec6<T>, qdot: &Vec6<T>, out: &mut [Vec3<T>]) {
    let (r, ang) = split(q);
    let (rdot, angdot) = split(qdot);
    let rot = rotation_matrix(&ang);
    let w = omega_map(&ang) * angdot;
    for (e, o) in m.dampers().iter().zip(out.iter_mut()) {
        let p = r + rot * e.attach;
        let pdot = rdot + rot * w.cross(&e.attach);
        *o = damper_force(e, &p, &pdot);
    }
}

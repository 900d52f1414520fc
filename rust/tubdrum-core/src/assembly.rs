//! Assembly of the equations of motion (docs/theory.md, "Equations of motion"):
//!
//! M q̈ + (G(ω) + D) q̇ + (A + ω̇·K_ω̇) q = Q(t)
//!
//! - M = [[(m₁+m₂)·I₃, m₂·Sᵀ], [m₂·S, J₁ + diag(J_a, J_p, J_a) + m₂·SᵀS]], S = \[d\]×  (kg, kg·m, kg·m²)
//! - G(ω) = ω·J_p·(E₅₃ − E₃₅)  (skew-symmetric; G\[α,γ\] = −J_p·ω, G\[γ,α\] = +J_p·ω)
//! - A = Σ T(rᵢ)ᵀ·Kᵢ·T(rᵢ),  D = Σ T(rᵢ)ᵀ·Hᵢ·T(rᵢ),  T(r) = [I₃ | −\[r\]×]
//! - K_ω̇\[α,γ\] = −J_p
//! - Q = Σ [fₖ; pₖ × fₖ] + [0, 0, 0, 0, −J_p·ω̇, 0],
//!   fₖ = Uₖ·(ω²·cos θₖ + ω̇·sin θₖ, 0, −ω²·sin θₖ + ω̇·cos θₖ), θₖ = θ + φₖ, pₖ = (x_D, yₖ, z_D)
//! - steady-state forcing amplitude F(ω) = Σ Uₖ·ω²·e^{iφₖ}·[1, 0, i; pₖ × (1, 0, i)]
//!
//! Nothing here allocates.

use crate::model::{Element, Machine};
use crate::{Complex, CVec3, CVec6, Mat3, Mat6, Real, Vec3, Vec6};
use nalgebra::Matrix3x6;

/// Index of α in q.
pub const ALPHA: usize = 3;
/// Index of β in q.
pub const BETA: usize = 4;
/// Index of γ in q.
pub const GAMMA: usize = 5;

/// The cross-product matrix \[r\]×, so that \[r\]×·v = r × v.
pub fn skew<T: Real>(r: &Vec3<T>) -> Mat3<T> {
    let z = T::zero();
    Mat3::new(z, -r.z, r.y, r.z, z, -r.x, -r.y, r.x, z)
}

/// Point transfer T(r) = [I₃ | −\[r\]×]: the displacement of tub point r is u + ψ × r = T(r)·q (m).
pub fn point_transfer<T: Real>(r: &Vec3<T>) -> Matrix3x6<T> {
    let mut t = Matrix3x6::zeros();
    t.fixed_view_mut::<3, 3>(0, 0).copy_from(&Mat3::identity());
    t.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(r)));
    t
}

/// Σ T(rᵢ)ᵀ·Kᵢ·T(rᵢ) over a set of elements.
pub fn element_sum<T: Real>(elements: &[Element<T>]) -> Mat6<T> {
    let mut out = Mat6::zeros();
    for e in elements {
        let t = e.transfer;
        out += t.transpose() * e.tensor * t;
    }
    // Symmetrise exactly: the products above are symmetric up to rounding.
    (out + out.transpose()) * crate::c::<T>(0.5)
}

impl<T: Real> Machine<T> {
    /// S = [d]×, the cross-product matrix of the drum's centre of mass d = (x_D, y_D, z_D).
    fn drum_skew(&self) -> Mat3<T> {
        skew(&self.drum_center)
    }

    /// Mass matrix M (6×6, symmetric positive definite): kg, kg·m, kg·m²; about the static
    /// equilibrium when the machine has one (Bᵀ·M_b·B there, [`crate::large_motion`]).
    pub fn mass_matrix(&self) -> Mat6<T> {
        match &self.equilibrium {
            Some(eq) => eq.mass,
            None => self.drawn_mass_matrix(),
        }
    }

    /// The mass matrix in the drawn configuration (tub axes): the formula above.
    pub fn drawn_mass_matrix(&self) -> Mat6<T> {
        let m2 = self.drum_mass;
        let s = self.drum_skew();
        let mut m = Mat6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Mat3::identity() * self.total_mass()));
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(s.transpose() * m2));
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(s * m2));
        let drum_rot = Mat3::from_diagonal(&Vec3::new(
            self.drum_transverse_inertia,
            self.drum_polar_inertia,
            self.drum_transverse_inertia,
        ));
        let jj = self.tub_inertia + drum_rot + s.transpose() * s * m2;
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&((jj + jj.transpose()) * crate::c::<T>(0.5)));
        m
    }

    /// Gyroscopic matrix G(ω) = ω·J_p·(E₅₃ − E₃₅) for drum speed ω (rad/s): N·m·s.
    // indices are the constants ALPHA/BETA/GAMMA < 6 on a fixed 6×6 matrix / 6-vector; user data never chooses one
    #[allow(clippy::indexing_slicing)]
    pub fn gyroscopic(&self, omega: T) -> Mat6<T> {
        if let Some(eq) = &self.equilibrium {
            return eq.gyroscopic_per_speed * omega;
        }
        let mut g = Mat6::zeros();
        let jw = self.drum_polar_inertia * omega;
        g[(ALPHA, GAMMA)] = -jw;
        g[(GAMMA, ALPHA)] = jw;
        g
    }

    /// K_ω̇, the run-up stiffness term multiplied by ω̇: K_ω̇\[α,γ\] = −J_p (kg·m²).
    // indices are the constants ALPHA/BETA/GAMMA < 6 on a fixed 6×6 matrix / 6-vector; user data never chooses one
    #[allow(clippy::indexing_slicing)]
    pub fn k_omegadot(&self) -> Mat6<T> {
        if let Some(eq) = &self.equilibrium {
            return eq.k_omegadot;
        }
        let mut k = Mat6::zeros();
        k[(ALPHA, GAMMA)] = -self.drum_polar_inertia;
        k
    }

    /// Stiffness matrix A = Σ T(rᵢ)ᵀ·Kᵢ·T(rᵢ) over the springs: N/m, N, N·m; with gravity or
    /// preload the Hessian of the potential at the static equilibrium.
    pub fn stiffness_matrix(&self) -> Mat6<T> {
        let a = match &self.equilibrium {
            Some(eq) => eq.stiffness,
            None => element_sum(self.springs()),
        };
        match self.friction_state {
            crate::describing::FrictionState::Slipping => a,
            crate::describing::FrictionState::Stuck => a + self.stuck_friction_stiffness(),
        }
    }

    /// The part of A due to gravity and tension (zero without them): N/m, N, N·m.
    pub fn geometric_stiffness(&self) -> Mat6<T> {
        match &self.equilibrium {
            Some(eq) => eq.geometric,
            None => Mat6::zeros(),
        }
    }

    /// Damping matrix D = Σ T(rᵢ)ᵀ·Hᵢ·T(rᵢ) over the dampers: N·s/m, N·s, N·m·s (Σ Jᵀ·H_p·J at
    /// the static equilibrium when there is one).
    pub fn damping_matrix(&self) -> Mat6<T> {
        match &self.equilibrium {
            Some(eq) => eq.damping,
            None => element_sum(self.dampers()),
        }
    }

    /// The map from q to the displacement of tub point r: T(r), or ∂p(r)/∂q at the static
    /// equilibrium (m/m, m/rad).
    pub fn point_map(&self, r: &Vec3<T>) -> Matrix3x6<T> {
        crate::large_motion::point_map(self, r)
    }

    /// Application point pₖ = (x_D, yₖ, z_D) of an unbalance in plane yₖ.
    pub fn unbalance_point(&self, axial: T) -> Vec3<T> {
        Vec3::new(self.drum_center.x, axial, self.drum_center.z)
    }

    /// Generalized force Q(t) (N, N·m) at drum angle θ (rad), speed ω (rad/s), acceleration ω̇ (rad/s²),
    /// including the drive reaction −J_p·ω̇ on β.
    // indices are the constants ALPHA/BETA/GAMMA < 6 on a fixed 6×6 matrix / 6-vector; user data never chooses one
    #[allow(clippy::indexing_slicing)]
    pub fn forcing(&self, theta: T, omega: T, omegadot: T) -> Vec6<T> {
        let mut q = Vec6::zeros();
        let w2 = omega * omega;
        for u in self.unbalances() {
            let th = theta + u.phase;
            let (s, co) = (th.sin(), th.cos());
            let f = Vec3::new(u.amount * (w2 * co + omegadot * s), T::zero(), u.amount * (-w2 * s + omegadot * co));
            let p = self.unbalance_point(u.axial);
            let mom = p.cross(&f);
            q += Vec6::new(f.x, f.y, f.z, mom.x, mom.y, mom.z);
        }
        q[BETA] -= self.drum_polar_inertia * omegadot;
        if let Some(eq) = &self.equilibrium {
            return eq.wrench_map * q + self.forcing_gravity_at(theta);
        }
        q
    }

    /// The unbalances' weight moments at drum angle θ (rad): Σ W·[0; Uₖ·ρₖ × g_b] (N·m), the part
    /// of Q(t) that does not scale with ω² (zero without gravity).
    pub fn forcing_gravity_at(&self, theta: T) -> Vec6<T> {
        let mut q = Vec6::zeros();
        let Some(eq) = &self.equilibrium else { return q };
        for u in self.unbalances() {
            let th = theta + u.phase;
            let rho = Vec3::new(th.cos(), T::zero(), -th.sin()) * u.amount;
            let mom = rho.cross(&eq.gravity_tub);
            q += Vec6::new(T::zero(), T::zero(), T::zero(), mom.x, mom.y, mom.z);
        }
        eq.wrench_map * q
    }

    /// Complex forcing amplitude per unit ω²: F(ω)/ω² = Σ Uₖ·e^{iφₖ}·[1, 0, i; pₖ × (1, 0, i)] (kg·m, kg·m²).
    pub fn forcing_shape(&self) -> CVec6<T> {
        let mut f = CVec6::from_element(Complex::new(T::zero(), T::zero()));
        for u in self.unbalances() {
            let p = self.unbalance_point(u.axial);
            let e = Complex::new(u.phase.cos(), u.phase.sin()) * u.amount;
            let i = Complex::new(T::zero(), T::one());
            // (1, 0, i) and p × (1, 0, i) = (p_y·i, p_z − p_x·i, −p_y)
            let dir = [Complex::new(T::one(), T::zero()), Complex::new(T::zero(), T::zero()), i];
            let px = Complex::new(p.x, T::zero());
            let py = Complex::new(p.y, T::zero());
            let pz = Complex::new(p.z, T::zero());
            let mom = [py * dir[2] - pz * dir[1], pz * dir[0] - px * dir[2], px * dir[1] - py * dir[0]];
            let v = [dir[0], dir[1], dir[2], mom[0], mom[1], mom[2]];
            for (fk, vk) in f.iter_mut().zip(v.iter()) {
                *fk += e * *vk;
            }
        }
        match &self.equilibrium {
            Some(eq) => wrench_map_c(&eq.wrench_map, &f),
            None => f,
        }
    }

    /// The speed-independent part of the forcing amplitude (N·m): with gravity, each unbalance's
    /// weight at its rotating position, a 1× moment Uₖ·e^{iφₖ}·(1, 0, i) × g_b about O (zero
    /// without gravity).
    pub fn forcing_gravity(&self) -> CVec6<T> {
        let zero = Complex::new(T::zero(), T::zero());
        let mut f = CVec6::from_element(zero);
        let Some(eq) = &self.equilibrium else { return f };
        let g = eq.gravity_tub.map(|v| Complex::new(v, T::zero()));
        for u in self.unbalances() {
            let e = Complex::new(u.phase.cos(), u.phase.sin()) * u.amount;
            let dir = CVec3::new(Complex::new(T::one(), T::zero()), zero, Complex::new(T::zero(), T::one()));
            let mom = dir.cross(&g);
            for (fk, mk) in f.iter_mut().skip(3).zip(mom.iter()) {
                *fk += e * *mk;
            }
        }
        wrench_map_c(&eq.wrench_map, &f)
    }

    /// Steady-state forcing amplitude F(ω) = ω²·[`Machine::forcing_shape`] + [`Machine::forcing_gravity`]:
    /// Q(t) = Re(F·e^{iωt}) at constant ω.
    pub fn forcing_amplitude(&self, omega: T) -> CVec6<T> {
        let f = self.forcing_shape() * Complex::new(omega * omega, T::zero());
        if self.equilibrium.is_some() {
            f + self.forcing_gravity()
        } else {
            f
        }
    }

    /// Force element `e` transmits to the cabinet: Kᵢ·T(rᵢ)·q (+ Hᵢ·T(rᵢ)·q̇ for a damper: pass its
    /// velocity form). For a spring pass q; for a damper pass q̇. N.
    pub fn element_force(e: &Element<T>, q: &Vec6<T>) -> Vec3<T> {
        e.tensor * (e.transfer * q)
    }

    /// Steady-state support-force amplitude of a spring, Kᵢ·T(rᵢ)·X, or a damper, iω·Hᵢ·T(rᵢ)·X. N.
    pub fn element_force_amplitude(e: &Element<T>, is_damper: bool, omega: T, x: &CVec6<T>) -> CVec3<T> {
        let t = e.transfer;
        let mut u = CVec3::from_element(Complex::new(T::zero(), T::zero()));
        for (ur, trow) in u.iter_mut().zip(t.row_iter()) {
            for (xk, tk) in x.iter().zip(trow.iter()) {
                *ur += *xk * *tk;
            }
        }
        let factor = if is_damper { Complex::new(T::zero(), omega) } else { Complex::new(T::one(), T::zero()) };
        let mut f = CVec3::from_element(Complex::new(T::zero(), T::zero()));
        for (fr, erow) in f.iter_mut().zip(e.tensor.row_iter()) {
            for (uk, ek) in u.iter().zip(erow.iter()) {
                *fr += *uk * *ek;
            }
            *fr *= factor;
        }
        f
    }
}

/// W·f for a real 6×6 W and a complex 6-vector f.
fn wrench_map_c<T: Real>(w: &Mat6<T>, f: &CVec6<T>) -> CVec6<T> {
    let mut out = CVec6::from_element(Complex::new(T::zero(), T::zero()));
    for (o, row) in out.iter_mut().zip(w.row_iter()) {
        for (fk, wk) in f.iter().zip(row.iter()) {
            *o += *fk * *wk;
        }
    }
    out
}

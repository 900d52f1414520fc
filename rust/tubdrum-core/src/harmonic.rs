//! Steady-state unbalance response at constant drum speed (MODEL.md, "Steady state"):
//!
//! (A − ω²·M + iω·(G(ω) + D))·X = F(ω),  q(t) = Re(X·e^{iωt})  (X in m and rad, 0-to-peak)
//!
//! G(ω) = ω·J_p·(E₅₃ − E₃₅), so iω·G(ω) = i·ω²·J_p·(E₅₃ − E₃₅): the dynamic stiffness is
//! Z(ω) = A + ω²·(−M + i·J_p·(E₅₃ − E₃₅)) + iω·D, a 6×6 complex system per speed, solved here by
//! Gaussian elimination with partial pivoting, in place, without allocation.

use crate::assembly::{ALPHA, GAMMA};
use crate::error::{ErrorKind, Item, ModelError, Result};
use crate::model::Machine;
use crate::{c, Complex, CVec6, Mat6, Real, NDOF};

/// The speed-independent pieces of the steady-state problem, assembled once per machine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HarmonicSystem<T: Real> {
    /// M, kg·m² etc.
    pub mass: Mat6<T>,
    /// A, N/m etc.
    pub stiffness: Mat6<T>,
    /// D, N·s/m etc.
    pub damping: Mat6<T>,
    /// J_p, kg·m².
    pub polar_inertia: T,
    /// F(ω)/ω², kg·m.
    pub forcing_shape: CVec6<T>,
}

impl<T: Real> HarmonicSystem<T> {
    /// Assembles M, A, D, J_p and F/ω² of a machine.
    pub fn new(machine: &Machine<T>) -> Self {
        HarmonicSystem {
            mass: machine.mass_matrix(),
            stiffness: machine.stiffness_matrix(),
            damping: machine.damping_matrix(),
            polar_inertia: machine.drum_polar_inertia,
            forcing_shape: machine.forcing_shape(),
        }
    }

    /// Dynamic stiffness Z(ω) = A − ω²·M + iω·(G(ω) + D) as separate real and imaginary parts.
    pub fn dynamic_stiffness(&self, omega: T) -> (Mat6<T>, Mat6<T>) {
        let w2 = omega * omega;
        let re = self.stiffness - self.mass * w2;
        let mut im = self.damping * omega;
        // iω·G(ω): G[α,γ] = −J_p·ω, G[γ,α] = +J_p·ω
        im[(ALPHA, GAMMA)] -= self.polar_inertia * w2;
        im[(GAMMA, ALPHA)] += self.polar_inertia * w2;
        (re, im)
    }

    /// Steady-state amplitude X(ω) for the machine's own unbalances.
    pub fn response(&self, omega: T) -> Result<CVec6<T>> {
        let f = self.forcing_shape * Complex::new(omega * omega, T::zero());
        self.response_to(omega, &f)
    }

    /// Steady-state amplitude X for an arbitrary complex force amplitude F at speed ω.
    pub fn response_to(&self, omega: T, force: &CVec6<T>) -> Result<CVec6<T>> {
        let (re, im) = self.dynamic_stiffness(omega);
        solve_complex6(&re, &im, force)
    }
}

/// Solves (R + i·I)·x = b for a 6×6 complex system by Gaussian elimination with partial pivoting.
///
/// Returns `Singular` when a pivot is below 1e-13 (f64) relative to the matrix's largest entry.
pub fn solve_complex6<T: Real>(re: &Mat6<T>, im: &Mat6<T>, b: &CVec6<T>) -> Result<CVec6<T>> {
    let mut a = [[Complex::new(T::zero(), T::zero()); NDOF + 1]; NDOF];
    let mut scale = T::zero();
    for (r, row) in a.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().take(NDOF).enumerate() {
            *v = Complex::new(re[(r, k)], im[(r, k)]);
            let n = v.norm_sqr();
            if n > scale {
                scale = n;
            }
        }
        row[NDOF] = b[r];
    }
    let tol = scale.sqrt() * T::default_epsilon() * c::<T>(64.0);
    if !(scale.is_finite()) {
        return Err(ModelError::new(Item::Argument, "speed", ErrorKind::NonFinite, f64::NAN));
    }
    for col in 0..NDOF {
        let mut piv = col;
        let mut best = a[col][col].norm_sqr();
        for (r, row) in a.iter().enumerate().skip(col + 1) {
            let n = row[col].norm_sqr();
            if n > best {
                best = n;
                piv = r;
            }
        }
        if !(best.sqrt() > tol) {
            return Err(ModelError::new(Item::Argument, "speed", ErrorKind::Singular, f64::NAN));
        }
        a.swap(col, piv);
        let inv = Complex::new(T::one(), T::zero()) / a[col][col];
        let pivot_row = a[col];
        for row in a.iter_mut().skip(col + 1) {
            let factor = row[col] * inv;
            if factor.re == T::zero() && factor.im == T::zero() {
                continue;
            }
            for k in col..=NDOF {
                row[k] -= factor * pivot_row[k];
            }
        }
    }
    let mut x = CVec6::from_element(Complex::new(T::zero(), T::zero()));
    for r in (0..NDOF).rev() {
        let mut s = a[r][NDOF];
        for k in r + 1..NDOF {
            s -= a[r][k] * x[k];
        }
        x[r] = s / a[r][r];
    }
    for v in x.iter() {
        if !(v.re.is_finite() && v.im.is_finite()) {
            return Err(ModelError::new(Item::Argument, "speed", ErrorKind::Singular, f64::NAN));
        }
    }
    Ok(x)
}

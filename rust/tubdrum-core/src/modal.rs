//! Undamped modes of the tub at rest: A·φ = λ·M·φ, f = √λ / 2π (MODEL.md, "Modal analysis").
//!
//! Solved as a standard symmetric problem through the Cholesky factor M = L·Lᵀ:
//! C = L⁻¹·A·L⁻ᵀ, C·y = λ·y, φ = L⁻ᵀ·y, so the shapes come out M-normalised (φᵀ·M·φ = 1).
//! Fixed-size nalgebra: no heap. Modes whose λ is ≈ 0 relative to the largest are flagged as rigid
//! body modes and given f = 0 (a tiny negative rounding error never becomes NaN).

use crate::error::{ErrorKind, Item, ModelError, Result};
use crate::{c, Mat6, Real, Vec6, NDOF};

/// Relative threshold below which λ/λ_max counts as a rigid-body mode.
pub const RIGID_BODY_TOLERANCE: f64 = 1e-10;

/// Undamped modes, ascending frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UndampedModes<T: Real> {
    /// λ = ω², (rad/s)², clamped at 0 for rigid-body modes.
    pub eigenvalues: Vec6<T>,
    /// f = √λ / 2π, Hz.
    pub frequencies_hz: Vec6<T>,
    /// M-normalised shapes, one per column.
    pub shapes: Mat6<T>,
    /// True where the mode is a rigid-body mode (λ ≈ 0).
    pub rigid_body: [bool; NDOF],
}

/// Solves A·φ = λ·M·φ for symmetric A ≥ 0 and symmetric positive definite M.
pub fn undamped_modes<T: Real>(mass: &Mat6<T>, stiffness: &Mat6<T>) -> Result<UndampedModes<T>> {
    let chol = nalgebra::Cholesky::new(*mass)
        .ok_or(ModelError::new(Item::System, "mass_matrix", ErrorKind::NotPositiveDefinite, f64::NAN))?;
    let l = chol.l();
    // C = L⁻¹·A·L⁻ᵀ
    let la = l
        .solve_lower_triangular(stiffness)
        .ok_or(ModelError::new(Item::System, "mass_matrix", ErrorKind::Singular, f64::NAN))?;
    let cmat = l
        .solve_lower_triangular(&la.transpose())
        .ok_or(ModelError::new(Item::System, "mass_matrix", ErrorKind::Singular, f64::NAN))?;
    let cmat = (cmat + cmat.transpose()) * c::<T>(0.5);
    let eps = T::default_epsilon();
    let eig = nalgebra::SymmetricEigen::try_new(cmat, eps, 1000)
        .ok_or(ModelError::new(Item::System, "stiffness_matrix", ErrorKind::NoConvergence, f64::NAN))?;
    let lt = l.transpose();
    let mut order = [0usize, 1, 2, 3, 4, 5];
    order.sort_unstable_by(|&i, &j| {
        eig.eigenvalues[i].partial_cmp(&eig.eigenvalues[j]).unwrap_or(core::cmp::Ordering::Equal)
    });
    let lam_max = eig.eigenvalues.iter().fold(T::zero(), |a, &b| if b.abs() > a { b.abs() } else { a });
    let mut out = UndampedModes {
        eigenvalues: Vec6::zeros(),
        frequencies_hz: Vec6::zeros(),
        shapes: Mat6::zeros(),
        rigid_body: [false; NDOF],
    };
    let two_pi = T::two_pi();
    for (k, &i) in order.iter().enumerate() {
        let lam = eig.eigenvalues[i];
        if !lam.is_finite() {
            return Err(ModelError::new(Item::System, "stiffness_matrix", ErrorKind::NonFinite, f64::NAN));
        }
        let rigid = lam <= lam_max * c::<T>(RIGID_BODY_TOLERANCE);
        let lam = if rigid { T::zero() } else { lam };
        out.eigenvalues[k] = lam;
        out.frequencies_hz[k] = lam.sqrt() / two_pi;
        out.rigid_body[k] = rigid;
        let y = eig.eigenvectors.column(i).into_owned();
        let phi = lt
            .solve_upper_triangular(&y)
            .ok_or(ModelError::new(Item::System, "mass_matrix", ErrorKind::Singular, f64::NAN))?;
        // Sign convention: the largest component of each shape is positive.
        let mut imax = 0;
        for r in 1..NDOF {
            if phi[r].abs() > phi[imax].abs() {
                imax = r;
            }
        }
        let phi = if phi[imax] < T::zero() { -phi } else { phi };
        out.shapes.set_column(k, &phi);
    }
    Ok(out)
}

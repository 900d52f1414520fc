//! Critical speeds: Brent's root of f_d,branch(ω) − k·ω/2π on a tracked branch, and the undamped
//! critical speeds from a Hermitian eigenproblem (the cross-check).

use super::*;
use crate::error::{Error, Result};
use crate::machine::Machine;
use nalgebra::{Matrix6, SymmetricEigen};
use num_complex::Complex64;

/// Brent's method on a bracket [a, b] with g(a)·g(b) < 0; stops when the bracket is narrower than
/// [`CRITICAL_SPEED_RTOL`]·|b| or g = 0. Returns the root and the mode found there.
pub(super) fn brent<F>(mut f: F, a0: f64, b0: f64, fa0: f64, fb0: f64) -> Result<(f64, Mode)>
where
    F: FnMut(f64) -> Result<(f64, Mode)>,
{
    let (mut a, mut b, mut fa, mut fb) = (a0, b0, fa0, fb0);
    let mut mode_b: Option<Mode> = None;
    if fa.abs() < fb.abs() {
        std::mem::swap(&mut a, &mut b);
        std::mem::swap(&mut fa, &mut fb);
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if fb != 0.0 && (fc.signum() == fb.signum()) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
            mode_b = None;
        }
        let tol = CRITICAL_SPEED_RTOL * b.abs().max(f64::MIN_POSITIVE) * 0.5;
        let m = 0.5 * (c - b);
        if (m.abs() <= tol || fb == 0.0) && mode_b.is_some() {
            break;
        }
        if m.abs() <= tol || fb == 0.0 {
            // Converged but the mode at b was not evaluated (an end of the grid bracket).
            let (g, md) = f(b)?;
            fb = g;
            mode_b = Some(md);
            break;
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        let (g, md) = f(b)?;
        fb = g;
        mode_b = Some(md);
    }
    let _ = fb;
    mode_b.map(|m| (b, m)).ok_or_else(|| Error::Numerical("critical-speed refinement did not converge".into()))
}

/// Undamped critical speeds for excitation order k, from the Hermitian problem
///
/// A·φ = Ω²·(M − i·(J_p/k)·(E₅₃ − E₃₅))·φ,  ω = Ω/k
///
/// (docs/theory.md, "Campbell diagrams and critical speeds"): every ω > 0 where an undamped branch has f = k·ω/2π. Solved as
/// L⁻¹·H·L⁻ᴴ·z = (1/Ω²)·z with A = L·Lᵀ; needs A positive definite. Ascending, rad/s.
pub fn undamped_critical_speeds(machine: &Machine, harmonic: f64) -> Result<Vec<f64>> {
    if !(harmonic.is_finite() && harmonic > 0.0) {
        return Err(Error::argument("harmonic", format!("must be a finite number > 0 (got {harmonic:?})")));
    }
    let m = &machine.model;
    let a = m.stiffness_matrix();
    let chol = nalgebra::Cholesky::new(a).ok_or_else(|| {
        Error::Numerical("undamped critical speeds need a positive definite A (the machine has rigid-body modes)".into())
    })?;
    let l = chol.l();
    let g1 = m.gyroscopic(1.0) * (1.0 / harmonic);
    let mass = m.mass_matrix();
    let h = Matrix6::<Complex64>::from_fn(|i, j| Complex64::new(mass[(i, j)], -g1[(i, j)]));
    let lc = Matrix6::<Complex64>::from_fn(|i, j| Complex64::new(l[(i, j)], 0.0));
    let x = lc.solve_lower_triangular(&h).ok_or_else(|| Error::Numerical("A is singular".into()))?;
    let y = lc.solve_lower_triangular(&x.adjoint()).ok_or_else(|| Error::Numerical("A is singular".into()))?;
    let y = y.adjoint();
    let y = (y + y.adjoint()) * Complex64::new(0.5, 0.0);
    let eig = SymmetricEigen::try_new(y, 1e-15, 10_000)
        .ok_or_else(|| Error::Numerical("Hermitian eigenproblem did not converge".into()))?;
    let mu_max = eig.eigenvalues.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let mut out: Vec<f64> = eig
        .eigenvalues
        .iter()
        .filter(|&&mu| mu > 1e-12 * mu_max)
        .map(|&mu| 1.0 / mu.sqrt() / harmonic)
        .collect();
    out.sort_by(f64::total_cmp);
    Ok(out)
}


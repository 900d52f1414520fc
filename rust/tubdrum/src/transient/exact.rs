//! The exact solution at constant speed ω (ω̇ = 0, θ = ω·t):
//!
//! z(t) = z_p(t) + Φ(t)·(z(0) − z_p(0)),  z = [q; q̇]
//!
//! - steady state (docs/theory.md): q_p = Re(X·e^{iωt}), q̇_p = Re(iω·X·e^{iωt}), X from the core's
//!   (A − ω²M + iω(G(ω) + D))·X = F(ω);
//! - homogeneous part through the state-transition matrix Φ(t) = exp(A_s·t) of the 12×12
//!   first-order system A_s = [[0, I], [−M⁻¹A, −M⁻¹(G(ω) + D)]].
//!
//! Between consecutive outputs z_h(tₖ₊₁) = Φ(tₖ₊₁ − tₖ)·z_h(tₖ); Φ is recomputed only when the
//! spacing changes (beyond round-off of t), so a uniform `t_eval` costs one 12×12 product per
//! sample, O(1), with no truncation error. exp is Higham's scaling-and-squaring with the [13/13]
//! Padé approximant (Higham 2005, SIAM J. Matrix Anal. Appl. 26(4)).

use crate::error::{Error, Result};
use nalgebra::SMatrix;
use tubdrum_core::harmonic::HarmonicSystem;
use tubdrum_core::{Complex, Vec6};

/// 12×12 real matrix.
pub type Mat12 = SMatrix<f64, 12, 12>;
type Z = nalgebra::SVector<f64, 12>;

/// exp(A) by scaling and squaring with the degree-13 Padé approximant.
pub fn expm(a: &Mat12) -> Result<Mat12> {
    const B: [f64; 14] = [
        64764752532480000.0,
        32382376266240000.0,
        7771770303897600.0,
        1187353796428800.0,
        129060195264000.0,
        10559470521600.0,
        670442572800.0,
        33522128640.0,
        1323241920.0,
        40840800.0,
        960960.0,
        16380.0,
        182.0,
        1.0,
    ];
    const THETA13: f64 = 5.371920351148152;
    let norm1 = (0..12).map(|j| a.column(j).iter().map(|x| x.abs()).sum::<f64>()).fold(0.0, f64::max);
    if !norm1.is_finite() {
        return Err(Error::Numerical("matrix exponential of a non-finite matrix".into()));
    }
    let s = if norm1 > THETA13 { (norm1 / THETA13).log2().ceil() as i32 } else { 0 };
    let a = a * 2f64.powi(-s);
    let id = Mat12::identity();
    let a2 = a * a;
    let a4 = a2 * a2;
    let a6 = a4 * a2;
    let u = a * (a6 * (a6 * B[13] + a4 * B[11] + a2 * B[9]) + a6 * B[7] + a4 * B[5] + a2 * B[3] + id * B[1]);
    let v = a6 * (a6 * B[12] + a4 * B[10] + a2 * B[8]) + a6 * B[6] + a4 * B[4] + a2 * B[2] + id * B[0];
    let mut r = (v - u)
        .lu()
        .solve(&(v + u))
        .ok_or_else(|| Error::Numerical("matrix exponential: singular Padé denominator".into()))?;
    for _ in 0..s {
        r = r * r;
    }
    Ok(r)
}

/// The constant-speed system: A_s, the steady-state amplitude X and ω.
pub struct ConstantSpeed {
    a_s: Mat12,
    x: tubdrum_core::CVec6<f64>,
    omega: f64,
}

impl ConstantSpeed {
    /// Assembles A_s and solves for X at speed ω (rad/s).
    pub fn new(model: &tubdrum_core::Machine<f64>, omega: f64) -> Result<Self> {
        let minv = nalgebra::Cholesky::new(model.mass_matrix())
            .ok_or_else(|| Error::Numerical("mass_matrix: not positive definite".into()))?
            .inverse();
        let mut a_s = Mat12::zeros();
        a_s.fixed_view_mut::<6, 6>(0, 6).copy_from(&tubdrum_core::Mat6::identity());
        a_s.fixed_view_mut::<6, 6>(6, 0).copy_from(&(-(minv * model.stiffness_matrix())));
        a_s.fixed_view_mut::<6, 6>(6, 6)
            .copy_from(&(-(minv * (model.damping_matrix() + model.gyroscopic(omega)))));
        let x = HarmonicSystem::new(model).response(omega).map_err(|e| {
            Error::Numerical(format!(
                "steady state at {omega} rad/s: {e} (an undamped resonance hit exactly? use method=\"dopri5\")"
            ))
        })?;
        Ok(ConstantSpeed { a_s, x, omega })
    }

    /// z_p(t) = [Re(X·e^{iωt}); Re(iω·X·e^{iωt})].
    pub fn particular(&self, t: f64) -> Z {
        let (s, c) = (self.omega * t).sin_cos();
        let e = Complex::new(c, s);
        let mut z = Z::zeros();
        for k in 0..6 {
            let xe = self.x[k] * e;
            z[k] = xe.re;
            z[6 + k] = -self.omega * xe.im;
        }
        z
    }

    /// Calls `emit(index, t, z)` at every `t_eval` (sorted, ≥ 0) from z(0) = [q0; v0].
    pub fn run(
        &self,
        q0: &Vec6<f64>,
        v0: &Vec6<f64>,
        t_eval: &[f64],
        emit: &mut dyn FnMut(usize, f64, &Z),
        cancel: crate::Cancel<'_>,
    ) -> Result<u64> {
        let mut z0 = Z::zeros();
        z0.fixed_rows_mut::<6>(0).copy_from(q0);
        z0.fixed_rows_mut::<6>(6).copy_from(v0);
        let mut zh = z0 - self.particular(0.0);
        let mut t_prev = 0.0;
        let mut cached: Option<(f64, Mat12)> = None;
        let mut n_expm = 0u64;
        for (i, &t) in t_eval.iter().enumerate() {
            if i as u64 % super::CANCEL_EVERY == 0 {
                cancel.check()?;
            }
            let dt = t - t_prev;
            if dt != 0.0 && zh.iter().any(|v| *v != 0.0) {
                let tol = 4.0 * f64::EPSILON * t.abs().max(1.0);
                let phi = match &cached {
                    Some((d, p)) if (d - dt).abs() <= tol => *p,
                    _ => {
                        let p = expm(&(self.a_s * dt))?;
                        n_expm += 1;
                        cached = Some((dt, p));
                        p
                    }
                };
                zh = phi * zh;
            }
            t_prev = t;
            emit(i, t, &(self.particular(t) + zh));
        }
        Ok(n_expm)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_a_rotation_generator_and_additivity() {
        let mut a = Mat12::zeros();
        a[(0, 1)] = -3.0;
        a[(1, 0)] = 3.0;
        a[(2, 2)] = -0.5;
        let e = expm(&(a * 2.0)).unwrap();
        assert!((e[(0, 0)] - 6f64.cos()).abs() < 1e-14);
        assert!((e[(1, 0)] - 6f64.sin()).abs() < 1e-14);
        assert!((e[(2, 2)] - (-1f64).exp()).abs() < 1e-15);
        // exp(A·(s+t)) = exp(A·s)·exp(A·t) for a dense A
        let b = Mat12::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 / 11.0 - 0.5);
        let lhs = expm(&(b * 3.0)).unwrap();
        let rhs = expm(&(b * 1.0)).unwrap() * expm(&(b * 2.0)).unwrap();
        assert!((lhs - rhs).norm() < 1e-12 * lhs.norm());
    }
}

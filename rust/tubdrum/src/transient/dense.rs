//! The continuous extensions (dense output) of the explicit Runge–Kutta pairs, evaluated once per
//! output sample.
//!
//! Hairer's `contd5` (Dormand–Prince 5(4), 4th order) and `contd8` (DOP853, 7th order) give the
//! state inside an accepted step [t, t + h] at θ = (t_out − t)/h ∈ [0, 1], θ₁ = 1 − θ, as
//!
//!   z(θ) = z + (c₀ + (c₁ + (c₂ + (c₃ + …)·θ₁)·θ)·θ₁)·θ,
//!
//! coefficient cⱼ multiplied by θ for even j and by θ₁ for odd j, innermost first. The
//! coefficients are the step's (12-vectors, z = [q; q̇]). One evaluation serves both integrators
//! and the switching search of the friction runs; it updates one accumulator in place instead of
//! building a 12-vector temporary per level (the reference run-up with dopri5 and 20001 samples:
//! 2.65 → 2.55 ms; dop853 unchanged). The operations and their order per component are those of
//! the written-out vector form, so results are the same bit for bit (the stored outputs check it).

use nalgebra::SVector;

type Z = SVector<f64, 12>;

/// z(θ) = z + (c₀ + (c₁ + …)·θ₁)·θ (module docs) for the `N` coefficients `c` of one step.
#[inline(always)]
pub fn evaluate<const N: usize>(z: &Z, c: &[&Z; N], th: f64) -> Z {
    const { assert!(N >= 1) };
    let th1 = 1.0 - th;
    let weight = |j: usize| if j % 2 == 0 { th } else { th1 };
    let mut acc = *c[N - 1] * weight(N - 1);
    for j in (0..N - 1).rev() {
        let w = weight(j);
        acc.zip_apply(c[j], |a, cj| *a = (cj + *a) * w);
    }
    acc += z;
    acc
}

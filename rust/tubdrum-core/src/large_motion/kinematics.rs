//! Finite Cardan rotations and point kinematics: R = Rx(α)·Ry(β)·Rz(γ) with its first and second
//! derivatives, the angular-velocity map E, and the point Jacobian J = ∂p(a)/∂q with its second
//! derivative contracted with a force.

use crate::error::{ErrorKind, Item, ModelError, Result};
use crate::{c, Mat3, Mat6, Real, Vec3, Vec6};
use nalgebra::Matrix3x6;

/// R = Rx(α)·Ry(β)·Rz(γ) with its first and second derivatives by the three angles.
#[derive(Clone, Copy, Debug)]
pub struct Rotation<T: Real> {
    /// R, tub → world.
    pub r: Mat3<T>,
    /// ∂R/∂αᵢ, i = α, β, γ.
    pub d: [Mat3<T>; 3],
    /// ∂²R/∂αᵢ∂αⱼ.
    pub dd: [[Mat3<T>; 3]; 3],
}

/// Rx, Ry or Rz (axis 0, 1, 2) from (sin a, cos a), differentiated `order` = 0, 1, 2 times.
pub(super) fn elementary<T: Real>(axis: usize, (s, co): (T, T), order: usize) -> Mat3<T> {
    let (z, o) = (T::zero(), T::one());
    // derivatives of (cos, sin): order 1 → (−sin, cos), order 2 → (−cos, −sin); the constant 1 → 0
    let (cc, ss, one) = match order {
        0 => (co, s, o),
        1 => (-s, co, z),
        _ => (-co, -s, z),
    };
    match axis {
        0 => Mat3::new(one, z, z, z, cc, -ss, z, ss, cc),
        1 => Mat3::new(cc, z, ss, z, one, z, -ss, z, cc),
        _ => Mat3::new(cc, -ss, z, ss, cc, z, z, z, one),
    }
}

/// R = Rx(α)·Ry(β)·Rz(γ) alone (the equations of motion need no derivatives of R).
pub fn rotation_matrix<T: Real>(angles: &Vec3<T>) -> Mat3<T> {
    let (sa, ca) = angles.x.sin_cos();
    let (sb, cb) = angles.y.sin_cos();
    let (sg, cg) = angles.z.sin_cos();
    Mat3::new(
        cb * cg,
        -cb * sg,
        sb,
        ca * sg + sa * sb * cg,
        ca * cg - sa * sb * sg,
        -sa * cb,
        sa * sg - ca * sb * cg,
        sa * cg + ca * sb * sg,
        ca * cb,
    )
}

/// R and its derivatives at Cardan angles (α, β, γ), rad.
pub fn rotation<T: Real>(angles: &Vec3<T>) -> Rotation<T> {
    let sc = [angles.x.sin_cos(), angles.y.sin_cos(), angles.z.sin_cos()];
    let mut f = [[Mat3::zeros(); 3]; 3];
    for (axis, row) in f.iter_mut().enumerate() {
        for (order, m) in row.iter_mut().enumerate() {
            if let Some(&p) = sc.get(axis) {
                *m = elementary(axis, p, order);
            }
        }
    }
    let product = |o: [usize; 3]| -> Mat3<T> {
        let pick = |axis: usize| f.get(axis).and_then(|r| o.get(axis).and_then(|&k| r.get(k))).copied().unwrap_or_else(Mat3::identity);
        pick(0) * pick(1) * pick(2)
    };
    let mut d = [Mat3::zeros(); 3];
    let mut dd = [[Mat3::zeros(); 3]; 3];
    for (i, di) in d.iter_mut().enumerate() {
        let mut o = [0; 3];
        if let Some(v) = o.get_mut(i) {
            *v = 1;
        }
        *di = product(o);
    }
    for (i, row) in dd.iter_mut().enumerate() {
        for (j, dij) in row.iter_mut().enumerate() {
            let mut o = [0; 3];
            if let Some(v) = o.get_mut(i) {
                *v += 1;
            }
            if let Some(v) = o.get_mut(j) {
                *v += 1;
            }
            *dij = product(o);
        }
    }
    Rotation { r: product([0, 0, 0]), d, dd }
}

/// E(α, β, γ): Ω = E·(α̇, β̇, γ̇) in tub axes (columns Rz(γ)ᵀRy(β)ᵀe_x, Rz(γ)ᵀe_y, e_z).
pub fn omega_map<T: Real>(angles: &Vec3<T>) -> Mat3<T> {
    let (sb, cb) = (angles.y.sin(), angles.y.cos());
    let (sg, cg) = (angles.z.sin(), angles.z.cos());
    let (z, o) = (T::zero(), T::one());
    Mat3::new(cb * cg, sg, z, -cb * sg, cg, z, sb, z, o)
}

/// Ė·(α̇, β̇, γ̇) (rad/s²): the part of Ω̇ that comes from E's own change.
pub(crate) fn omega_map_rate<T: Real>(angles: &Vec3<T>, rates: &Vec3<T>) -> Vec3<T> {
    let (sb, cb) = (angles.y.sin(), angles.y.cos());
    let (sg, cg) = (angles.z.sin(), angles.z.cos());
    let (ad, bd, gd) = (rates.x, rates.y, rates.z);
    let col1 = Vec3::new(-sb * bd * cg - cb * sg * gd, sb * bd * sg - cb * cg * gd, cb * bd);
    let col2 = Vec3::new(cg * gd, -sg * gd, T::zero());
    col1 * ad + col2 * bd
}

/// (α̇, β̇, γ̇) = E⁻¹·Ω; refuses |cos β| below 1e-6 (gimbal lock).
pub(crate) fn angle_rates<T: Real>(angles: &Vec3<T>, w: &Vec3<T>) -> Result<Vec3<T>> {
    let cb = angles.y.cos();
    if !(cb.abs() > c(1e-6)) {
        return Err(ModelError::new(Item::System, "pose", ErrorKind::GimbalLock, f64::NAN));
    }
    let (sb, sg, cg) = (angles.y.sin(), angles.z.sin(), angles.z.cos());
    let ad = (cg * w.x - sg * w.y) / cb;
    let bd = sg * w.x + cg * w.y;
    Ok(Vec3::new(ad, bd, w.z - sb * ad))
}

pub(super) fn split<T: Real>(q: &Vec6<T>) -> (Vec3<T>, Vec3<T>) {
    (q.fixed_rows::<3>(0).into_owned(), q.fixed_rows::<3>(3).into_owned())
}

/// J = ∂p(a)/∂q = [I₃ | ∂R/∂α·a, ∂R/∂β·a, ∂R/∂γ·a] (m/m, m/rad).
pub fn point_jacobian<T: Real>(rot: &Rotation<T>, a: &Vec3<T>) -> Matrix3x6<T> {
    let mut j = Matrix3x6::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&Mat3::identity());
    for (i, di) in rot.d.iter().enumerate() {
        j.fixed_view_mut::<3, 1>(0, 3 + i).copy_from(&(di * a));
    }
    j
}

/// Σ_c F_c·∂²p_c/∂q∂q for a force F (N) at tub point a: only the angle block is non-zero (N·m).
pub(super) fn point_hessian_dot<T: Real>(rot: &Rotation<T>, a: &Vec3<T>, f: &Vec3<T>) -> Mat6<T> {
    let mut h = Mat6::zeros();
    for (i, row) in rot.dd.iter().enumerate() {
        for (j, dij) in row.iter().enumerate() {
            if let Some(v) = h.get_mut((3 + i, 3 + j)) {
                *v = f.dot(&(dij * a));
            }
        }
    }
    h
}


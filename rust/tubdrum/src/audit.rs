//! Design audit (docs/theory.md, "The audit: the paper's five rules"): the geometry of the suspension —
//! centres of mass, principal axes of inertia, the stiffness and damping axes and their centres,
//! principal stiffness and damping axes — the machines that satisfy one rule each, and the
//! batched evaluation (candidate layouts × speeds) that prices a rule and drives the optimiser.
//!
//! Stiffness axes. A unit translation along axis j (q = e_j, j ∈ {x, y, z}) brings the supports'
//! generalized reaction −A·e_j: the force F_j = −A[0:3, j] (N/m) with moment M_j = −A[3:6, j] (N)
//! about O. Its line of action (the j-th stiffness axis) has direction u_j = F_j/|F_j| and its
//! point nearest O is p_j = F_j × M_j / |F_j|² (m). When M_j is not normal to F_j the reaction is
//! a wrench; its pitch (F_j·M_j)/|F_j|² (m) is reported and the line is its central axis.
//!
//! Centre of stiffness: the point c nearest to all three lines in least squares,
//! Σ_j (I − u_j·u_jᵀ)·(c − p_j) = 0, with the distances from c to each line. It is the main centre
//! when all three lines pass within `meet_tol` of c. l_c = |c| (O is the tub's centre of mass).
//! The same construction with D (N·s/m) gives the damping axes and the centre of damping.
//!
//! Principal stiffness axes: the eigenvectors of the translational block A[0:3, 0:3] (N/m); they
//! are matched to the tub's principal inertia axes (eigenvectors of J₁) and their angles reported.
//! Within a repeated eigenvalue every direction of the eigenspace is principal; the axes are then
//! taken as the projections of the axes they are compared with (X, Y, Z for J₁), so a
//! degenerate tensor never reports a spurious angle.

pub mod evaluate;
pub mod rules;

pub use evaluate::{
    audit_machine, audit_with_metrics, corrections, evaluate_layouts, evaluate_layouts_with, metrics, orbit_peak, refined_peaks, response_curves, Correction, LayoutMetrics,
    Metrics, PeakMeasure,
};

use crate::error::{Error, Result};
use crate::machine::Machine;
use nalgebra::SymmetricEigen;
use tubdrum_core::{Mat3, Mat6, Vec3};

/// Relative gap below which two eigenvalues count as equal (one eigenspace).
pub const EIGEN_CLUSTER_TOLERANCE: f64 = 1e-9;

/// A stiffness (or damping) axis: the line of action of the reaction to a unit translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// p_j = F_j × M_j / |F_j|²: the line's point nearest O, m.
    pub point: Vec3<f64>,
    /// u_j = F_j / |F_j|, unit.
    pub direction: Vec3<f64>,
    /// |F_j|: the reaction per unit translation, N/m (N·s/m for damping).
    pub magnitude: f64,
    /// (F_j·M_j)/|F_j|²: pitch of the wrench, m (0 for a pure force, e.g. diagonal element tensors).
    pub pitch: f64,
}

impl Line {
    /// Distance from point `p` to the line, m: |(I − u·uᵀ)·(p − p_j)|.
    pub fn distance_to(&self, p: &Vec3<f64>) -> f64 {
        let v = p - self.point;
        (v - self.direction * v.dot(&self.direction)).norm()
    }

    /// Shortest distance between two lines, m: |(p_b − p_a)·(u_a × u_b)| / |u_a × u_b|, or the
    /// point-to-line distance when they are parallel.
    pub fn distance_to_line(&self, other: &Line) -> f64 {
        let n = self.direction.cross(&other.direction);
        let w = other.point - self.point;
        let nn = n.norm();
        if nn < 1e-12 {
            self.distance_to(&other.point)
        } else {
            w.dot(&n).abs() / nn
        }
    }
}

/// Principal axes of a symmetric 3×3 tensor, matched to a reference frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrincipalFrame {
    /// Eigenvalue belonging to each reference axis (same units as the tensor).
    pub values: [f64; 3],
    /// Principal axes as columns, column k matched to reference axis k and signed to point its way.
    pub axes: Mat3<f64>,
    /// Angle between principal axis k and reference axis k, degrees.
    pub angles_deg: [f64; 3],
}

/// Angle between two directions, ignoring sense (0…90°), degrees: atan2(|a × b|, |a·b|).
pub fn axis_angle_deg(a: &Vec3<f64>, b: &Vec3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b).abs()).to_degrees()
}

/// Principal axes of the symmetric tensor `s`, matched to the columns of the orthonormal
/// `reference` frame so that the largest of the three angles is as small as possible.
/// Within a repeated eigenvalue the axes are the orthonormalised projections of the reference axes.
pub fn principal_frame(s: &Mat3<f64>, reference: &Mat3<f64>) -> Result<PrincipalFrame> {
    let sym = (s + s.transpose()) * 0.5;
    let eig = SymmetricEigen::try_new(sym, 1e-15, 500)
        .ok_or_else(|| Error::Numerical("principal axes: the 3x3 eigenproblem did not converge".into()))?;
    let lam = eig.eigenvalues;
    let v = eig.eigenvectors;
    let scale = lam.iter().fold(0.0f64, |a, &b| a.max(b.abs())).max(f64::MIN_POSITIVE);
    // cluster[i]: the index of the first eigenvalue equal to λ_i
    let mut cluster = [0usize, 1, 2];
    for i in 0..3 {
        for j in 0..i {
            if (lam[i] - lam[j]).abs() <= EIGEN_CLUSTER_TOLERANCE * scale {
                cluster[i] = cluster[j];
                break;
            }
        }
    }
    const PERMS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    let mut best: Option<(f64, Mat3<f64>, [usize; 3])> = None;
    'perms: for perm in PERMS {
        let mut axes = Mat3::zeros();
        for k in 0..3 {
            let e: Vec3<f64> = reference.column(k).into_owned();
            let cid = cluster[perm[k]];
            // projector onto the eigenspace of this cluster
            let mut p = Mat3::zeros();
            for i in 0..3 {
                if cluster[i] == cid {
                    let vi: Vec3<f64> = v.column(i).into_owned();
                    p += vi * vi.transpose();
                }
            }
            let mut a = p * e;
            // orthogonalise against the axes already chosen in the same eigenspace
            for kk in 0..k {
                if cluster[perm[kk]] == cid {
                    let b: Vec3<f64> = axes.column(kk).into_owned();
                    a -= b * b.dot(&a);
                }
            }
            if a.norm() < 1e-8 {
                a = v.column(perm[k]).into_owned();
                for kk in 0..k {
                    if cluster[perm[kk]] == cid {
                        let b: Vec3<f64> = axes.column(kk).into_owned();
                        a -= b * b.dot(&a);
                    }
                }
            }
            let n = a.norm();
            if !(n > 1e-8) {
                // this assignment leaves an eigenspace without a direction: not a valid match
                continue 'perms;
            }
            a /= n;
            if a.dot(&e) < 0.0 {
                a = -a;
            }
            axes.set_column(k, &a);
        }
        let score = (0..3).map(|k| axes.column(k).dot(&reference.column(k)).abs()).fold(f64::INFINITY, f64::min);
        if best.as_ref().is_none_or(|b| score > b.0 + 1e-15) {
            best = Some((score, axes, perm));
        }
    }
    let (_, axes, perm) = best.ok_or_else(|| Error::Numerical("principal axes: no match".into()))?;
    let mut angles = [0.0; 3];
    let mut values = [0.0; 3];
    for k in 0..3 {
        angles[k] = axis_angle_deg(&axes.column(k).into_owned(), &reference.column(k).into_owned());
        values[k] = lam[perm[k]];
    }
    Ok(PrincipalFrame { values, axes, angles_deg: angles })
}

/// The rotation R that turns the principal axes of `frame` onto the `reference` axes:
/// R = E·Vᵀ (proper, det R = +1), so R·K·Rᵀ has the reference axes as principal axes.
pub fn rotation_onto(frame: &PrincipalFrame, reference: &Mat3<f64>) -> Mat3<f64> {
    let mut v = frame.axes;
    if v.determinant() * reference.determinant() < 0.0 {
        // improper match: flip the worst-aligned axis (never happens for small angles)
        let k = (0..3)
            .max_by(|&a, &b| frame.angles_deg[a].partial_cmp(&frame.angles_deg[b]).unwrap_or(core::cmp::Ordering::Equal))
            .unwrap_or(0);
        let col = -v.column(k).into_owned();
        v.set_column(k, &col);
    }
    reference * v.transpose()
}

/// Axes, centre and principal axes of a set of elastic (or damping) elements.
#[derive(Clone, Debug, PartialEq)]
pub struct ElasticGeometry {
    /// The three axes for unit translations along X, Y, Z (None where the set has no stiffness in
    /// that direction).
    pub axes: [Option<Line>; 3],
    /// Distances between the axes (X,Y), (X,Z), (Y,Z), m (NaN where an axis is missing).
    pub pairwise_distances: [f64; 3],
    /// The least-squares centre, m (None when fewer than two non-parallel axes exist).
    pub center: Option<Vec3<f64>>,
    /// Distance from the centre to each axis, m.
    pub center_distances: [f64; 3],
    /// True when all three axes pass within the meeting tolerance of the centre (a main centre).
    pub is_main_center: bool,
    /// Principal axes of the translational block, matched to the tub's principal inertia axes.
    pub principal: PrincipalFrame,
}

/// Lines, centre and principal axes of the elastic set whose 6×6 matrix is `mat` (A or D).
/// `inertia_axes`: the tub's principal inertia axes (columns); `meet_tol`: m.
pub fn elastic_geometry(mat: &Mat6<f64>, inertia_axes: &Mat3<f64>, meet_tol: f64) -> Result<ElasticGeometry> {
    let scale = mat.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let mut axes = [None; 3];
    for (j, slot) in axes.iter_mut().enumerate() {
        let f = Vec3::new(mat[(0, j)], mat[(1, j)], mat[(2, j)]);
        let m = Vec3::new(mat[(3, j)], mat[(4, j)], mat[(5, j)]);
        let fn2 = f.norm_squared();
        if scale > 0.0 && fn2.sqrt() > 1e-12 * scale {
            // the sign of the reaction (−F, −M) does not change the line
            *slot = Some(Line {
                point: f.cross(&m) / fn2,
                direction: f / fn2.sqrt(),
                magnitude: fn2.sqrt(),
                pitch: f.dot(&m) / fn2,
            });
        }
    }
    let pair = [(0, 1), (0, 2), (1, 2)];
    let mut pairwise = [f64::NAN; 3];
    for (k, &(a, b)) in pair.iter().enumerate() {
        if let (Some(la), Some(lb)) = (&axes[a], &axes[b]) {
            pairwise[k] = la.distance_to_line(lb);
        }
    }
    // least squares: (Σ P_j)·c = Σ P_j·p_j
    let mut lhs = Mat3::zeros();
    let mut rhs = Vec3::zeros();
    for l in axes.iter().flatten() {
        let p = Mat3::identity() - l.direction * l.direction.transpose();
        lhs += p;
        rhs += p * l.point;
    }
    let mut center = None;
    if let Some(eig) = SymmetricEigen::try_new(lhs, 1e-15, 500) {
        let lmin = eig.eigenvalues.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        if lmin > 1e-9 {
            center = lhs.try_inverse().map(|inv| inv * rhs);
        }
    }
    let mut center_distances = [f64::NAN; 3];
    let mut is_main = center.is_some();
    if let Some(c) = &center {
        for j in 0..3 {
            match &axes[j] {
                Some(l) => {
                    center_distances[j] = l.distance_to(c);
                    is_main &= center_distances[j] <= meet_tol;
                }
                None => is_main = false,
            }
        }
    }
    let block = mat.fixed_view::<3, 3>(0, 0).into_owned();
    let principal = principal_frame(&block, inertia_axes)?;
    Ok(ElasticGeometry { axes, pairwise_distances: pairwise, center, center_distances, is_main_center: is_main, principal })
}

/// The suspension's geometry and the measured values of the paper's rules.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    /// System centre of mass m₂·d/(m₁+m₂), m.
    pub system_center_of_mass: Vec3<f64>,
    /// d = (x_D, y_D, z_D), the balanced drum's centre of mass, m.
    pub drum_center: Vec3<f64>,
    /// The tub's principal inertia axes (eigenvectors of J₁), matched to X, Y, Z.
    pub tub_principal: PrincipalFrame,
    /// Principal axes of the whole system's inertia about the system centre of mass,
    /// J = J₁ + m₁(|c|²I − c·cᵀ) + diag(J_a, J_p, J_a) + m₂(|d−c|²I − (d−c)(d−c)ᵀ), matched to X, Y, Z.
    pub system_principal: PrincipalFrame,
    /// Stiffness axes, centre and principal axes (from A).
    pub stiffness: ElasticGeometry,
    /// Damping axes, centre and principal axes (from D); None without dampers.
    pub damping: Option<ElasticGeometry>,
    /// Rule 1: √(x_D² + z_D²), m.
    pub axis_offset: f64,
    /// Rule 2: angle between the spin axis Y and the nearest principal inertia axis of the tub, degrees.
    pub spin_axis_angle_deg: f64,
    /// Rule 3: |y_D|, m (the axial part of d; the radial part is rule 1).
    pub drum_offset: f64,
}

/// Angle between `dir` and the nearest eigenspace of the symmetric tensor `s`, degrees.
pub fn angle_to_eigenspace_deg(s: &Mat3<f64>, dir: &Vec3<f64>) -> Result<f64> {
    let eig = SymmetricEigen::try_new((s + s.transpose()) * 0.5, 1e-15, 500)
        .ok_or_else(|| Error::Numerical("inertia eigenproblem did not converge".into()))?;
    let lam = eig.eigenvalues;
    let scale = lam.iter().fold(0.0f64, |a, &b| a.max(b.abs())).max(f64::MIN_POSITIVE);
    let u = dir.normalize();
    let mut best = 90.0f64;
    for i in 0..3 {
        let mut p = Mat3::zeros();
        for j in 0..3 {
            if (lam[i] - lam[j]).abs() <= EIGEN_CLUSTER_TOLERANCE * scale {
                let vj: Vec3<f64> = eig.eigenvectors.column(j).into_owned();
                p += vj * vj.transpose();
            }
        }
        let proj = p * u;
        let ang = (u - proj).norm().atan2(proj.norm()).to_degrees();
        best = best.min(ang);
    }
    Ok(best)
}

/// Computes the [`Geometry`] of a machine; `meet_tol` (m) decides when three axes meet.
pub fn geometry(machine: &Machine, meet_tol: f64) -> Result<Geometry> {
    if !(meet_tol.is_finite() && meet_tol >= 0.0) {
        return Err(Error::argument("meet_tol", format!("must be a finite distance >= 0, m (got {meet_tol:?})")));
    }
    let m = &machine.model;
    let d = m.drum_center;
    let c = d * (m.drum_mass / m.total_mass());
    let j1 = m.tub_inertia;
    let shift = |r: &Vec3<f64>, mass: f64| (Mat3::identity() * r.norm_squared() - r * r.transpose()) * mass;
    let jd = Mat3::from_diagonal(&Vec3::new(m.drum_transverse_inertia, m.drum_polar_inertia, m.drum_transverse_inertia));
    let j_sys = j1 + shift(&c, m.tub_mass) + jd + shift(&(d - c), m.drum_mass);
    let eye = Mat3::identity();
    let tub_principal = principal_frame(&j1, &eye)?;
    let system_principal = principal_frame(&j_sys, &eye)?;
    let inertia_axes = tub_principal.axes;
    let stiffness = elastic_geometry(&m.stiffness_matrix(), &inertia_axes, meet_tol)?;
    let damping = if m.dampers().is_empty() {
        None
    } else {
        Some(elastic_geometry(&m.damping_matrix(), &inertia_axes, meet_tol)?)
    };
    Ok(Geometry {
        system_center_of_mass: c,
        drum_center: d,
        tub_principal,
        system_principal,
        stiffness,
        damping,
        axis_offset: (d.x * d.x + d.z * d.z).sqrt(),
        spin_axis_angle_deg: angle_to_eigenspace_deg(&j1, &Vec3::new(0.0, 1.0, 0.0))?,
        drum_offset: d.y.abs(),
    })
}

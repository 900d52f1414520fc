//! Connectivity: how strongly the stiffness couples the coordinates, and the physical terms behind it.

use super::*;
use crate::error::{Error, Result};
use crate::machine::Machine;
use nalgebra::SymmetricEigen;
use num_complex::Complex64;
use tubdrum_core::{CVec6, Mat6, COORDINATE_NAMES, NDOF};


/// Default significance threshold of a normalised coupling c_ij.
pub const COUPLING_THRESHOLD: f64 = 0.05;

/// One significant coupling between coordinates i < j, with the physical terms behind it.
#[derive(Clone, Debug, PartialEq)]
pub struct Coupling {
    /// First coordinate (0..6).
    pub i: usize,
    /// Second coordinate.
    pub j: usize,
    /// c_ij = |Â_ij|/√(Â_ii·Â_jj).
    pub value: f64,
    /// The terms behind it, in words.
    pub causes: Vec<String>,
}

/// The paper's connectivity measures of a machine (docs/theory.md, "Modal analysis and whirl").
#[derive(Clone, Debug, PartialEq)]
pub struct Connectivity {
    /// Undamped natural frequencies, Hz, ascending.
    pub frequencies_hz: [f64; NDOF],
    /// Rigid-body flags of the undamped modes.
    pub rigid_body: [bool; NDOF],
    /// f_max / f_min over the elastic modes (NaN with fewer than two).
    pub spread: f64,
    /// Kinetic-energy share of coordinate j in undamped mode k: `energy[k][j]`.
    pub energy: [[f64; NDOF]; NDOF],
    /// Purity of each mode: its largest share.
    pub purity: [f64; NDOF],
    /// Â = M^{-1/2}·A·M^{-1/2}, 1/s².
    pub normalized_stiffness: Mat6<f64>,
    /// c_ij = |Â_ij|/√(Â_ii·Â_jj) (1 on the diagonal; 0 where a diagonal is 0).
    pub coupling: Mat6<f64>,
    /// The couplings with c_ij ≥ the threshold, strongest first.
    pub significant: Vec<Coupling>,
    /// The threshold used.
    pub threshold: f64,
}

pub(super) fn stiffness_term(i: usize, j: usize) -> Option<(&'static str, &'static str)> {
    // (name, formula for diagonal element tensors K = diag(C_x, C_y, C_z)), docs/theory.md.
    Some(match (i, j) {
        (0, 1) => ("a12", "translation coupling: principal stiffness axes turned in the XY plane"),
        (0, 2) => ("a13", "translation coupling: principal stiffness axes turned in the XZ plane (inclined springs)"),
        (1, 2) => ("a23", "translation coupling: principal stiffness axes turned in the YZ plane"),
        (0, 4) => ("a15", "static moment of stiffness, = ΣC_x·z"),
        (0, 5) => ("a16", "static moment of stiffness, = −ΣC_x·y"),
        (1, 3) => ("a24", "static moment of stiffness, = −ΣC_y·z"),
        (1, 5) => ("a26", "static moment of stiffness, = ΣC_y·x"),
        (2, 3) => ("a34", "static moment of stiffness, = ΣC_z·y"),
        (2, 4) => ("a35", "static moment of stiffness, = −ΣC_z·x"),
        (3, 4) => ("a45", "centrifugal moment of stiffness, = −ΣC_z·x·y"),
        (3, 5) => ("a46", "centrifugal moment of stiffness, = −ΣC_y·x·z"),
        (4, 5) => ("a56", "centrifugal moment of stiffness, = −ΣC_x·y·z"),
        _ => return None,
    })
}

/// Connectivity of `machine` with significance `threshold` for c_ij (default [`COUPLING_THRESHOLD`]).
pub fn connectivity(machine: &Machine, threshold: f64) -> Result<Connectivity> {
    if !(threshold.is_finite() && (0.0..=1.0).contains(&threshold)) {
        return Err(Error::argument("threshold", format!("must be in [0, 1] (got {threshold:?})")));
    }
    let model = &machine.model;
    let mass = model.mass_matrix();
    let a = model.stiffness_matrix();
    let um = machine.undamped_modes()?;
    let eig = SymmetricEigen::try_new(mass, 1e-15, 10_000)
        .ok_or_else(|| Error::Numerical("mass_matrix: eigen decomposition did not converge".into()))?;
    let inv_sqrt = Mat6::from_diagonal(&eig.eigenvalues.map(|v| 1.0 / v.sqrt()));
    let mh = eig.eigenvectors * inv_sqrt * eig.eigenvectors.transpose();
    let ahat = mh * a * mh;
    let ahat = (ahat + ahat.transpose()) * 0.5;
    let coupling = Mat6::from_fn(|i, j| {
        if i == j {
            1.0
        } else {
            let d = ahat[(i, i)] * ahat[(j, j)];
            if d > 0.0 {
                ahat[(i, j)].abs() / d.sqrt()
            } else {
                0.0
            }
        }
    });
    let mut mass_diag = [0.0; NDOF];
    for (j, d) in mass_diag.iter_mut().enumerate() {
        *d = mass[(j, j)];
    }
    let mut energy = [[0.0; NDOF]; NDOF];
    let mut purity = [0.0; NDOF];
    for k in 0..NDOF {
        let phi = CVec6::from_fn(|j, _| Complex64::new(um.shapes[(j, k)], 0.0));
        energy[k] = energy_shares(&phi, &mass_diag);
        purity[k] = energy[k].iter().fold(0.0f64, |a, &b| a.max(b));
    }
    let elastic: Vec<f64> = (0..NDOF).filter(|&k| !um.rigid_body[k]).map(|k| um.frequencies_hz[k]).collect();
    let spread = if elastic.len() >= 2 {
        elastic.iter().fold(0.0f64, |a, &b| a.max(b)) / elastic.iter().fold(f64::INFINITY, |a, &b| a.min(b))
    } else {
        f64::NAN
    };
    let mut significant = Vec::new();
    for i in 0..NDOF {
        for j in (i + 1)..NDOF {
            let value = coupling[(i, j)];
            if value < threshold || value == 0.0 {
                continue;
            }
            significant.push(Coupling { i, j, value, causes: causes(machine, &mass, &a, i, j) });
        }
    }
    significant.sort_by(|x, y| y.value.total_cmp(&x.value));
    let mut frequencies_hz = [0.0; NDOF];
    for k in 0..NDOF {
        frequencies_hz[k] = um.frequencies_hz[k];
    }
    Ok(Connectivity {
        frequencies_hz,
        rigid_body: um.rigid_body,
        spread,
        energy,
        purity,
        normalized_stiffness: ahat,
        coupling,
        significant,
        threshold,
    })
}

/// The physical terms behind the coupling of coordinates i < j, in words (docs/theory.md).
pub(super) fn causes(machine: &Machine, mass: &Mat6<f64>, a: &Mat6<f64>, i: usize, j: usize) -> Vec<String> {
    let model = &machine.model;
    let name = |k: usize| COORDINATE_NAMES[k];
    let mut out = Vec::new();
    let rel = |m: &Mat6<f64>| {
        let d = m[(i, i)] * m[(j, j)];
        if d > 0.0 {
            m[(i, j)].abs() / d.sqrt()
        } else {
            0.0
        }
    };
    let unit = |k: usize| if k < 3 { "m" } else { "rad" };
    let a_rel = rel(a);
    if a_rel > 1e-9 {
        if let Some((n, what)) = stiffness_term(i, j) {
            out.push(format!(
                "{n} = {:.4} (N per {} of {}): {what}; normalised {:.3}",
                a[(i, j)],
                unit(j),
                name(j),
                a_rel
            ));
        }
    }
    let m_rel = rel(mass);
    if m_rel > 1e-9 {
        let d = model.drum_center;
        let m2 = model.drum_mass;
        if i < 3 && j >= 3 {
            out.push(format!(
                "drum offset d = ({:.4}, {:.4}, {:.4}) m ≠ 0: static moment of the drum's mass M[{},{}] = {:.4} kg·m (m₂ = {m2} kg); normalised {:.3}",
                d.x, d.y, d.z, name(i), name(j), mass[(i, j)], m_rel
            ));
        } else if i >= 3 {
            let ji = model.tub_inertia[(i - 3, j - 3)];
            let mut parts = Vec::new();
            if ji.abs() > 1e-12 * (model.tub_inertia[(i - 3, i - 3)] * model.tub_inertia[(j - 3, j - 3)]).sqrt() {
                parts.push(format!("product of inertia of the tub J[{},{}] = {:.4} kg·m²", name(i), name(j), ji));
            }
            let dd = [d.x, d.y, d.z];
            let offset = -m2 * dd[i - 3] * dd[j - 3];
            if offset.abs() > 0.0 {
                parts.push(format!("drum offset d ≠ 0: −m₂·d_{}·d_{} = {:.4} kg·m²", i - 3, j - 3, offset));
            }
            if parts.is_empty() {
                parts.push(format!("inertia product M[{},{}] = {:.4} kg·m²", name(i), name(j), mass[(i, j)]));
            }
            out.push(format!("{}; normalised {:.3}", parts.join(" and "), m_rel));
        }
    }
    if out.is_empty() {
        out.push(format!(
            "indirect: no direct stiffness or inertia term between {} and {}; they couple through \
             the inertial coupling of other coordinates (M^-1/2 mixes them)",
            name(i),
            name(j)
        ));
    }
    out
}

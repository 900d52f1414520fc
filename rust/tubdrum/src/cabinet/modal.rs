//! Modes of the 12-coordinate system: undamped (A·φ = λ·M·φ, Cholesky of M and the symmetric
//! eigenproblem of L⁻¹·A·L⁻ᵀ), damped gyroscopic ((λ²M + λ(G(ω) + D) + A)·φ = 0 in its 24×24
//! state-space form, faer's eigendecomposition), and the Campbell diagram (branches tracked by the
//! mass-weighted MAC between neighbouring speeds, critical speeds f_d(ω) = k·ω/2π by bisection on
//! the tracked branch).

use super::{CVec12, CabinetSystem, Mat12, NQ};
use crate::error::{Error, Result};
use crate::modal::{REAL_TOLERANCE, ZERO_TOLERANCE};
use num_complex::Complex64;
use rayon::prelude::*;

/// Undamped modes at rest.
#[derive(Clone, Debug)]
pub struct UndampedModes12 {
    /// λ = ω², ascending ((rad/s)²; 0 for rigid-body modes).
    pub eigenvalues: [f64; NQ],
    /// f = √λ/2π, Hz (0 for rigid-body modes).
    pub frequencies_hz: [f64; NQ],
    /// M-normalised shapes, column k is mode k.
    pub shapes: Mat12,
    /// λ ≤ 1e-10·λ_max.
    pub rigid_body: [bool; NQ],
}

/// One oscillatory mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode12 {
    /// λ, Im λ > 0, 1/s.
    pub eigenvalue: Complex64,
    /// φ, φᴴMφ = 1, the largest kinetic-energy component real > 0.
    pub shape: CVec12,
    /// The whirl index of both bodies: 2·Σ √(M_aa·M_bb)·Im(conj(φ_a)·φ_b) over the pairs (x, z) and
    /// (α, γ) of the tub and of the cabinet, over Σ M_jj·|φ_j|²; > 0 forward (see `modal::whirl_index`).
    pub whirl_index: f64,
    /// Kinetic-energy share per coordinate.
    pub energy: [f64; NQ],
}

/// Damped gyroscopic modes at one speed.
#[derive(Clone, Debug)]
pub struct Modes12 {
    /// ω, rad/s.
    pub speed: f64,
    /// Oscillatory modes, ascending |λ|.
    pub modes: Vec<Mode12>,
    /// Real eigenvalues (overdamped, or divergent when > 0), 1/s.
    pub real_eigenvalues: Vec<f64>,
    /// Zero eigenvalues (rigid-body).
    pub zero_eigenvalues: usize,
}

/// Undamped modes of the 12-coordinate system at rest.
pub fn undamped_modes(sys: &CabinetSystem) -> Result<UndampedModes12> {
    let chol = nalgebra::Cholesky::new(sys.mass).ok_or_else(|| Error::Numerical("the 12x12 mass matrix is not positive definite".into()))?;
    let l = chol.l();
    let linv = l.try_inverse().ok_or_else(|| Error::Numerical("the mass matrix's Cholesky factor is singular".into()))?;
    let c = linv * sys.stiffness * linv.transpose();
    let c = (c + c.transpose()) * 0.5;
    let eig = nalgebra::SymmetricEigen::try_new(c, 1e-15, 1000).ok_or_else(|| Error::Numerical("symmetric eigenproblem did not converge".into()))?;
    let mut order: Vec<usize> = (0..NQ).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let lmax = eig.eigenvalues.iter().fold(0.0f64, |a, &v| a.max(v.abs()));
    let mut out = UndampedModes12 { eigenvalues: [0.0; NQ], frequencies_hz: [0.0; NQ], shapes: Mat12::zeros(), rigid_body: [false; NQ] };
    let back = linv.transpose();
    for (k, &i) in order.iter().enumerate() {
        let lam = eig.eigenvalues[i];
        let rigid = lam <= 1e-10 * lmax;
        out.rigid_body[k] = rigid;
        out.eigenvalues[k] = if rigid { 0.0 } else { lam };
        out.frequencies_hz[k] = if rigid { 0.0 } else { lam.sqrt() / std::f64::consts::TAU };
        let mut phi = back * eig.eigenvectors.column(i);
        // sign: the largest component positive
        let (mut big, mut at) = (0.0, 0);
        for j in 0..NQ {
            if phi[j].abs() > big {
                big = phi[j].abs();
                at = j;
            }
        }
        if phi[at] < 0.0 {
            phi = -phi;
        }
        out.shapes.set_column(k, &phi);
    }
    Ok(out)
}

fn mass_diag(m: &Mat12) -> [f64; NQ] {
    let mut d = [0.0; NQ];
    for (j, v) in d.iter_mut().enumerate() {
        *v = m[(j, j)];
    }
    d
}

/// MAC = |aᴴMb|²/((aᴴMa)(bᴴMb)).
pub fn mac12(a: &CVec12, b: &CVec12, m: &Mat12) -> f64 {
    let mc = m.map(|v| Complex64::new(v, 0.0));
    let mb = mc * b;
    let ma = mc * a;
    let ab = a.dotc(&mb).norm_sqr();
    let (aa, bb) = (a.dotc(&ma).re, b.dotc(&mb).re);
    if aa > 0.0 && bb > 0.0 {
        ab / (aa * bb)
    } else {
        0.0
    }
}

fn finish(sys: &CabinetSystem, lam: Complex64, mut phi: CVec12) -> Mode12 {
    let md = mass_diag(&sys.mass);
    let mc = sys.mass.map(|v| Complex64::new(v, 0.0));
    let norm = phi.dotc(&(mc * phi)).re.max(f64::MIN_POSITIVE).sqrt();
    phi /= Complex64::new(norm, 0.0);
    let mut energy = [0.0; NQ];
    let mut s = 0.0;
    for j in 0..NQ {
        energy[j] = md[j] * phi[j].norm_sqr();
        s += energy[j];
    }
    let mut at = 0;
    for j in 0..NQ {
        if s > 0.0 {
            energy[j] /= s;
        }
        if energy[j] > energy[at] {
            at = j;
        }
    }
    let p = phi[at];
    if p.norm() > 0.0 {
        phi *= p.conj() / p.norm();
    }
    // both bodies' circular whirl about Y (x–z and α–γ of the tub, then of the cabinet) over the
    // whole kinetic energy: the 6-coordinate whirl index extended to the two bodies
    let cross = |a: usize, b: usize| (phi[a].conj() * phi[b]).im * (md[a] * md[b]).sqrt();
    let den: f64 = (0..NQ).map(|j| md[j] * phi[j].norm_sqr()).sum();
    let whirl_index = if den > 0.0 { 2.0 * (cross(0, 2) + cross(3, 5) + cross(6, 8) + cross(9, 11)) / den } else { 0.0 };
    Mode12 { eigenvalue: lam, shape: phi, whirl_index, energy }
}

/// Damped gyroscopic modes at speed ω (rad/s).
pub fn modes(sys: &CabinetSystem, speed: f64) -> Result<Modes12> {
    if !(speed.is_finite() && speed >= 0.0) {
        return Err(Error::argument("speed", format!("must be a finite number >= 0 rad/s (got {speed:?})")));
    }
    let minv = sys.mass.try_inverse().ok_or_else(|| Error::Numerical("the 12x12 mass matrix is singular".into()))?;
    let ma = minv * sys.stiffness;
    let mcd = minv * (sys.damping + sys.gyroscopic(speed));
    let n2 = 2 * NQ;
    let s = faer::Mat::<f64>::from_fn(n2, n2, |i, j| match (i < NQ, j < NQ) {
        (true, true) => 0.0,
        (true, false) => f64::from(u8::from(j - NQ == i)),
        (false, true) => -ma[(i - NQ, j)],
        (false, false) => -mcd[(i - NQ, j - NQ)],
    });
    let eig = s.eigen().map_err(|e| Error::Numerical(format!("state-space eigendecomposition failed: {e:?}")))?;
    let vals: Vec<Complex64> = (0..n2).map(|k| eig.S()[k]).collect();
    let scale = vals.iter().fold(0.0f64, |a, v| a.max(v.norm())).max(f64::MIN_POSITIVE);
    let u = eig.U();
    let mut modes = Vec::new();
    let mut real = Vec::new();
    let mut zero = 0;
    for (k, lam) in vals.iter().enumerate() {
        if lam.norm() <= ZERO_TOLERANCE * scale {
            zero += 1;
        } else if lam.im.abs() <= REAL_TOLERANCE * lam.norm() {
            real.push(lam.re);
        } else if lam.im > 0.0 {
            let phi = CVec12::from_fn(|i, _| u[(i, k)]);
            modes.push(finish(sys, *lam, phi));
        }
    }
    modes.sort_by(|a, b| a.eigenvalue.norm().total_cmp(&b.eigenvalue.norm()));
    real.sort_by(|a, b| a.total_cmp(b));
    Ok(Modes12 { speed, modes, real_eigenvalues: real, zero_eigenvalues: zero })
}

/// A critical speed on a tracked branch.
#[derive(Clone, Copy, Debug)]
pub struct Critical12 {
    /// ω, rad/s.
    pub speed: f64,
    /// Excitation order k.
    pub harmonic: f64,
    /// The branch (column).
    pub branch: usize,
    /// The mode at ω.
    pub mode: Mode12,
}

/// The Campbell diagram.
#[derive(Clone, Debug)]
pub struct Campbell12 {
    /// ω, rad/s.
    pub speeds: Vec<f64>,
    /// Branches tracked: `branches[speed][branch]`, `None` where absent.
    pub branches: Vec<Vec<Option<Mode12>>>,
    /// MAC with the branch's shape at the previous speed.
    pub tracking_mac: Vec<Vec<f64>>,
    /// Critical speeds, ascending.
    pub critical: Vec<Critical12>,
    /// The harmonics.
    pub harmonics: Vec<f64>,
}

/// Campbell diagram over strictly ascending `speeds` (rad/s) for excitation orders `harmonics`.
pub fn campbell(sys: &CabinetSystem, speeds: &[f64], harmonics: &[f64]) -> Result<Campbell12> {
    crate::harmonic::check_speeds("speeds", speeds)?;
    if speeds.windows(2).any(|w| !(w[1] > w[0])) {
        return Err(Error::argument("speeds", "must be strictly ascending for a Campbell diagram"));
    }
    if harmonics.iter().any(|h| !(h.is_finite() && *h > 0.0)) {
        return Err(Error::argument("harmonics", format!("must be finite numbers > 0 (got {harmonics:?})")));
    }
    let all: Vec<Modes12> = speeds.par_iter().map(|&w| modes(sys, w)).collect::<Result<Vec<_>>>()?;
    let nb = NQ;
    let mut branches: Vec<Vec<Option<Mode12>>> = Vec::with_capacity(speeds.len());
    let mut tracking: Vec<Vec<f64>> = Vec::with_capacity(speeds.len());
    let mut last: Vec<Option<Mode12>> = vec![None; nb];
    for m in &all {
        let mut row: Vec<Option<Mode12>> = vec![None; nb];
        let mut trow = vec![f64::NAN; nb];
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (b, l) in last.iter().enumerate() {
            if let Some(l) = l {
                for (k, mk) in m.modes.iter().enumerate() {
                    pairs.push((mac12(&l.shape, &mk.shape, &sys.mass), b, k));
                }
            }
        }
        pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut used_b = vec![false; nb];
        let mut used_k = vec![false; m.modes.len()];
        for (v, b, k) in pairs {
            if !used_b[b] && !used_k[k] && v > 0.0 {
                used_b[b] = true;
                used_k[k] = true;
                row[b] = Some(m.modes[k]);
                trow[b] = v;
            }
        }
        for (k, mk) in m.modes.iter().enumerate() {
            if !used_k[k] {
                if let Some(b) = (0..nb).find(|&b| !used_b[b] && last[b].is_none()) {
                    used_b[b] = true;
                    row[b] = Some(*mk);
                    trow[b] = 1.0;
                }
            }
        }
        for b in 0..nb {
            if row[b].is_some() {
                last[b] = row[b];
            }
        }
        branches.push(row);
        tracking.push(trow);
    }
    let mut critical = Vec::new();
    for &h in harmonics {
        for b in 0..nb {
            for i in 1..speeds.len() {
                let (Some(m0), Some(m1)) = (branches[i - 1][b], branches[i][b]) else { continue };
                let g = |w: f64, m: &Mode12| m.eigenvalue.im - h * w;
                let (g0, g1) = (g(speeds[i - 1], &m0), g(speeds[i], &m1));
                if g0 == 0.0 {
                    critical.push(Critical12 { speed: speeds[i - 1], harmonic: h, branch: b, mode: m0 });
                    continue;
                }
                if !(g0 * g1 < 0.0) {
                    continue;
                }
                let (mut a, mut fa, mut ref_shape) = (speeds[i - 1], g0, m0.shape);
                let mut bb = speeds[i];
                let mut at = m1;
                for _ in 0..200 {
                    if bb - a <= 1e-12 * bb.abs().max(1e-300) {
                        break;
                    }
                    let mid = 0.5 * (a + bb);
                    let mm = modes(sys, mid)?;
                    let Some(pick) = mm.modes.iter().max_by(|x, y| mac12(&ref_shape, &x.shape, &sys.mass).total_cmp(&mac12(&ref_shape, &y.shape, &sys.mass))) else {
                        break;
                    };
                    let gm = g(mid, pick);
                    at = *pick;
                    if gm * fa > 0.0 {
                        a = mid;
                        fa = gm;
                        ref_shape = pick.shape;
                    } else {
                        bb = mid;
                    }
                }
                critical.push(Critical12 { speed: 0.5 * (a + bb), harmonic: h, branch: b, mode: at });
            }
        }
    }
    critical.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    Ok(Campbell12 { speeds: speeds.to_vec(), branches, tracking_mac: tracking, critical, harmonics: harmonics.to_vec() })
}

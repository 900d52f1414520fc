//! Modal analysis: gyroscopic modes, Campbell diagram, critical speeds, connectivity
//! (MODEL.md, "Modal analysis").
//!
//! - Damped gyroscopic modes at speed ω: (λ²·M + λ·(G(ω) + D) + A)·φ = 0, solved in its 12×12
//!   state-space form. Reported: the modes with Im λ > 0, ascending |λ|; f_d = Im λ/2π (Hz),
//!   |λ|/2π (Hz), ζ = −Re λ/|λ|, the shape φ (φᴴ·M·φ = 1), the whirl sense, the kinetic-energy
//!   share per coordinate. Real eigenvalues (overdamped pairs, divergence) and zero eigenvalues
//!   (rigid-body motion) are listed apart; Re λ > 0 is reported as unstable, never dropped.
//! - Campbell diagram: the modes over a speed grid, branches tracked by the mass-weighted MAC
//!   between neighbouring speeds; critical speeds are roots of f_d,branch(ω) = k·ω/2π found by
//!   bracketing on the grid and Brent refinement on the tracked branch.
//! - Undamped critical speeds (cross-check): A·φ = Ω²·(M − i·(J_p/k)·(E₅₃ − E₃₅))·φ, ω = Ω/k.
//! - Connectivity: spread f_max/f_min, purity, c_ij = |Â_ij|/√(Â_ii·Â_jj), Â = M^{-1/2}·A·M^{-1/2},
//!   and the physical terms behind each significant c_ij.

use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::machine::Machine;
use nalgebra::{Matrix6, SymmetricEigen};
use num_complex::Complex64;
use rayon::prelude::*;
use tubdrum_core::assembly::{ALPHA, GAMMA};
use tubdrum_core::modal::{QuadraticPencil, NSTATE};
use tubdrum_core::{CVec6, Mat6, COORDINATE_NAMES, NDOF};

/// |whirl index| below which a mode's orbit counts as a straight line ("none"): less than 1 % of
/// its kinetic energy is in circular whirl about Y.
pub const WHIRL_TOLERANCE: f64 = 1e-2;
/// |λ| ≤ tolerance·max|λ| counts as a zero eigenvalue (rigid-body motion). A defective zero
/// eigenvalue is only computed to about √ε·‖S‖, hence the loose value.
pub const ZERO_TOLERANCE: f64 = 1e-6;
/// |Im λ| ≤ tolerance·|λ| counts as a real eigenvalue (an overdamped mode).
pub const REAL_TOLERANCE: f64 = 1e-12;
/// Eigenvalues closer than tolerance·|λ| share one null space (a cluster gets distinct shapes).
pub const CLUSTER_TOLERANCE: f64 = 1e-8;
/// Re λ > tolerance·|λ| counts as unstable. Below it Re λ is rounding noise (an undamped
/// gyroscopic system has Re λ = 0 exactly but computes to ±1e-16·|λ|); ζ is still reported.
pub const STABILITY_TOLERANCE: f64 = 1e-10;
/// Relative tolerance of the critical-speed refinement (bracket width / ω).
pub const CRITICAL_SPEED_RTOL: f64 = 1e-12;

/// Whirl sense of a mode (MODEL.md): forward when the orbit in the plane normal to Y turns the
/// same way as the drum, from +X toward −Z.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Whirl {
    /// Same sense as the drum.
    Forward,
    /// Opposite sense.
    Backward,
    /// A straight-line (planar) orbit, |whirl index| < [`WHIRL_TOLERANCE`].
    None,
}

impl Whirl {
    /// From a whirl index (see [`whirl_index`]).
    pub fn from_index(w: f64) -> Self {
        if w > WHIRL_TOLERANCE {
            Whirl::Forward
        } else if w < -WHIRL_TOLERANCE {
            Whirl::Backward
        } else {
            Whirl::None
        }
    }
    /// "forward", "backward" or "none".
    pub fn as_str(&self) -> &'static str {
        match self {
            Whirl::Forward => "forward",
            Whirl::Backward => "backward",
            Whirl::None => "none",
        }
    }
}

/// Eigen solver of the 12×12 state-space problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Solver {
    /// Eigenvalues of the mass-normalised, balanced state matrix ([`QuadraticPencil`], no heap)
    /// by the core's Hessenberg + Francis double-shift QR (`tubdrum_core::eigen12`, no Q; the
    /// name is historical: nalgebra's Schur form before); shapes as null vectors of the 6×6 pencil.
    #[default]
    Schur,
    /// faer's general eigendecomposition (complex eigenvectors) of the plain state matrix
    /// [[0, I], [−M⁻¹·A, −M⁻¹·(G + D)]]: an independent second method.
    Faer,
}

impl Solver {
    /// Parses "schur" or "faer".
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "schur" => Ok(Solver::Schur),
            "faer" => Ok(Solver::Faer),
            other => Err(Error::argument("solver", format!("must be \"schur\" or \"faer\" (got {other:?})"))),
        }
    }
}

/// One oscillatory mode at one speed: λ with Im λ > 0, shape φ with φᴴ·M·φ = 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// λ = −ζ·|λ| + i·ω_d, 1/s.
    pub eigenvalue: Complex64,
    /// φ (m and rad per unit modal amplitude), φᴴ·M·φ = 1, its largest kinetic-energy component real > 0.
    pub shape: CVec6<f64>,
    /// Signed share of the kinetic energy in circular whirl, in [−1, 1] (see [`whirl_index`]).
    pub whirl_index: f64,
    /// Kinetic-energy share per coordinate, M_jj·|φ_j|² / Σ M_kk·|φ_k|² (sums to 1).
    pub energy: [f64; NDOF],
}

impl Mode {
    /// Damped natural frequency f_d = Im λ / 2π, Hz.
    pub fn frequency_hz(&self) -> f64 {
        self.eigenvalue.im / std::f64::consts::TAU
    }
    /// Undamped-equivalent frequency |λ| / 2π, Hz.
    pub fn undamped_hz(&self) -> f64 {
        self.eigenvalue.norm() / std::f64::consts::TAU
    }
    /// Damping ratio ζ = −Re λ / |λ| (negative: unstable).
    pub fn damping_ratio(&self) -> f64 {
        -self.eigenvalue.re / self.eigenvalue.norm()
    }
    /// Re λ > 0 (beyond rounding, [`STABILITY_TOLERANCE`]·|λ|): the mode grows.
    pub fn unstable(&self) -> bool {
        self.eigenvalue.re > STABILITY_TOLERANCE * self.eigenvalue.norm()
    }
    /// Whirl sense.
    pub fn whirl(&self) -> Whirl {
        Whirl::from_index(self.whirl_index)
    }
    /// Index of the coordinate with the largest kinetic-energy share.
    pub fn dominant(&self) -> usize {
        argmax(&self.energy)
    }
}

fn argmax(v: &[f64]) -> usize {
    let mut k = 0;
    for (i, x) in v.iter().enumerate() {
        if *x > v[k] {
            k = i;
        }
    }
    k
}

/// The modes at one speed.
#[derive(Clone, Debug, PartialEq)]
pub struct GyroscopicModes {
    /// Drum speed ω, rad/s.
    pub speed: f64,
    /// Oscillatory modes (Im λ > 0), ascending |λ|.
    pub modes: Vec<Mode>,
    /// Real eigenvalues (1/s), ascending: overdamped pairs (< 0) and divergence (> 0).
    pub real_eigenvalues: Vec<f64>,
    /// Number of zero eigenvalues (|λ| ≤ [`ZERO_TOLERANCE`]·max|λ|): rigid-body motion; a free
    /// undamped coordinate contributes two.
    pub zero_eigenvalues: usize,
}

impl GyroscopicModes {
    /// True when any eigenvalue has Re λ > 0 beyond rounding (an oscillatory mode or a real divergence).
    pub fn unstable(&self) -> bool {
        let scale = self.modes.iter().map(|m| m.eigenvalue.norm()).chain(self.real_eigenvalues.iter().map(|r| r.abs())).fold(0.0, f64::max);
        self.modes.iter().any(Mode::unstable) || self.real_eigenvalues.iter().any(|r| *r > STABILITY_TOLERANCE * scale)
    }
}

/// The modes at one speed in fixed-capacity arrays (no heap): what the Campbell diagram and the
/// critical-speed refinement compute per speed ([`ModalSystem::mode_array`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeArray {
    /// Drum speed ω, rad/s.
    pub speed: f64,
    /// Oscillatory modes (Im λ > 0), ascending |λ|: the first `n_modes` entries.
    pub modes: [Mode; NDOF],
    /// Number of oscillatory modes.
    pub n_modes: usize,
    /// Real eigenvalues (1/s), ascending: the first `n_real` entries.
    pub real_eigenvalues: [f64; NSTATE],
    /// Number of real eigenvalues.
    pub n_real: usize,
    /// Number of zero eigenvalues (as [`GyroscopicModes::zero_eigenvalues`]).
    pub zero_eigenvalues: usize,
}

impl ModeArray {
    fn empty(speed: f64) -> Self {
        let blank = Mode {
            eigenvalue: nan_c(),
            shape: CVec6::from_element(Complex64::new(0.0, 0.0)),
            whirl_index: f64::NAN,
            energy: [f64::NAN; NDOF],
        };
        ModeArray { speed, modes: [blank; NDOF], n_modes: 0, real_eigenvalues: [f64::NAN; NSTATE], n_real: 0, zero_eigenvalues: 0 }
    }
    /// The oscillatory modes.
    pub fn modes(&self) -> &[Mode] {
        &self.modes[..self.n_modes]
    }
    /// The same as a [`GyroscopicModes`] (allocates).
    pub fn to_modes(&self) -> GyroscopicModes {
        GyroscopicModes {
            speed: self.speed,
            modes: self.modes().to_vec(),
            real_eigenvalues: self.real_eigenvalues[..self.n_real].to_vec(),
            zero_eigenvalues: self.zero_eigenvalues,
        }
    }
}

/// Signed whirl index of a shape: the share of kinetic energy in circular whirl about Y,
///
/// w = 2·[√(M_xx·M_zz)·Im(conj(φ_x)·φ_z) + √(M_αα·M_γγ)·Im(conj(φ_α)·φ_γ)] / Σ M_jj·|φ_j|²
///
/// (MODEL.md: Im(conj(φ_x)·φ_z) > 0 and Im(conj(φ_α)·φ_γ) > 0 are forward). |w| ≤ 1; w = ±1 for a
/// pure circular orbit, 0 for a straight line.
pub fn whirl_index(shape: &CVec6<f64>, mass_diag: &[f64; NDOF]) -> f64 {
    let cross = |a: usize, b: usize| (shape[a].conj() * shape[b]).im * (mass_diag[a] * mass_diag[b]).sqrt();
    let den: f64 = (0..NDOF).map(|j| mass_diag[j] * shape[j].norm_sqr()).sum();
    if den > 0.0 {
        2.0 * (cross(0, 2) + cross(ALPHA, GAMMA)) / den
    } else {
        0.0
    }
}

/// Kinetic-energy share per coordinate, M_jj·|φ_j|² / Σ M_kk·|φ_k|².
pub fn energy_shares(shape: &CVec6<f64>, mass_diag: &[f64; NDOF]) -> [f64; NDOF] {
    let mut e = [0.0; NDOF];
    let mut s = 0.0;
    for j in 0..NDOF {
        e[j] = mass_diag[j] * shape[j].norm_sqr();
        s += e[j];
    }
    if s > 0.0 {
        for x in &mut e {
            *x /= s;
        }
    }
    e
}

/// Mass-weighted modal assurance criterion MAC = |φ₁ᴴ·M·φ₂|² / ((φ₁ᴴ·M·φ₁)·(φ₂ᴴ·M·φ₂)), in [0, 1].
pub fn mac(a: &CVec6<f64>, b: &CVec6<f64>, mass: &Mat6<f64>) -> f64 {
    let mb = mass_times(mass, b);
    let ma = mass_times(mass, a);
    let ab = a.dotc(&mb).norm_sqr();
    let aa = a.dotc(&ma).re;
    let bb = b.dotc(&mb).re;
    if aa > 0.0 && bb > 0.0 {
        ab / (aa * bb)
    } else {
        0.0
    }
}

fn mass_times(mass: &Mat6<f64>, v: &CVec6<f64>) -> CVec6<f64> {
    CVec6::from_fn(|i, _| (0..NDOF).map(|j| v[j] * mass[(i, j)]).sum())
}

/// The quadratic residual (λ²·M + λ·C + A)·φ, for checks: N per unit modal amplitude.
pub fn qep_residual(mass: &Mat6<f64>, c: &Mat6<f64>, a: &Mat6<f64>, lambda: Complex64, shape: &CVec6<f64>) -> CVec6<f64> {
    CVec6::from_fn(|i, _| {
        (0..NDOF)
            .map(|j| (lambda * lambda * mass[(i, j)] + lambda * c[(i, j)] + a[(i, j)]) * shape[j])
            .sum()
    })
}

/// Everything the modal analyses need of a machine, computed once: the pencil of
/// [`QuadraticPencil`] (Schur path) and M⁻¹·A, M⁻¹·D, M⁻¹·G(1) (faer path).
#[derive(Clone, Debug)]
pub struct ModalSystem {
    /// Mass-normalised pencil.
    pub pencil: QuadraticPencil<f64>,
    /// M.
    pub mass: Mat6<f64>,
    /// D.
    pub damping: Mat6<f64>,
    /// A.
    pub stiffness: Mat6<f64>,
    /// G(1) = J_p·(E₅₃ − E₃₅), kg·m².
    pub gyroscopic_per_speed: Mat6<f64>,
    /// diag(M).
    pub mass_diag: [f64; NDOF],
    minv_a: Mat6<f64>,
    minv_d: Mat6<f64>,
    minv_g: Mat6<f64>,
}

fn check_speed(name: &str, speed: f64) -> Result<f64> {
    if !speed.is_finite() {
        return Err(Error::argument(name, format!("must be a finite number of rad/s (got {speed:?})")));
    }
    if speed < 0.0 {
        return Err(Error::argument(name, format!("must be >= 0 rad/s: the drum spins about +Y (got {speed:?})")));
    }
    Ok(speed)
}

impl ModalSystem {
    /// Assembles M, D, G(1), A of `machine` (MODEL.md) and the derived forms.
    pub fn new(machine: &Machine) -> Result<Self> {
        let m = &machine.model;
        Self::from_matrices(&m.mass_matrix(), &m.damping_matrix(), &m.gyroscopic(1.0), &m.stiffness_matrix())
    }

    /// From explicit matrices: M (SPD), D, G(1) and A.
    pub fn from_matrices(mass: &Mat6<f64>, damping: &Mat6<f64>, gyro1: &Mat6<f64>, stiffness: &Mat6<f64>) -> Result<Self> {
        let pencil = QuadraticPencil::new(mass, damping, gyro1, stiffness)?;
        let chol = nalgebra::Cholesky::new(*mass)
            .ok_or_else(|| Error::Numerical("mass_matrix: not positive definite".into()))?;
        let mut mass_diag = [0.0; NDOF];
        for (j, d) in mass_diag.iter_mut().enumerate() {
            *d = mass[(j, j)];
        }
        Ok(ModalSystem {
            pencil,
            mass: *mass,
            damping: *damping,
            stiffness: *stiffness,
            gyroscopic_per_speed: *gyro1,
            mass_diag,
            minv_a: chol.solve(stiffness),
            minv_d: chol.solve(damping),
            minv_g: chol.solve(gyro1),
        })
    }

    /// C(ω) = G(ω) + D, N·s/m….
    pub fn damping_at(&self, speed: f64) -> Mat6<f64> {
        self.damping + self.gyroscopic_per_speed * speed
    }

    fn finish(&self, lambda: Complex64, phi: CVec6<f64>) -> Mode {
        let norm = phi.dotc(&mass_times(&self.mass, &phi)).re.sqrt();
        self.finish_with_norm(lambda, phi, norm)
    }

    /// [`Self::finish`] for a shape whose M-norm √(φᴴ·M·φ) is already known (1 for φ = L⁻ᵀ·y
    /// with yᴴ·y = 1, the Schur path).
    fn finish_with_norm(&self, lambda: Complex64, phi: CVec6<f64>, norm: f64) -> Mode {
        let energy = energy_shares(&phi, &self.mass_diag);
        // Normalise: φᴴ·M·φ = 1 and the largest kinetic-energy component real and positive.
        let k = argmax(&energy);
        let rot = if phi[k].norm() > 0.0 { phi[k].conj() / phi[k].norm() } else { Complex64::new(1.0, 0.0) };
        let scale = if norm > 0.0 { rot / norm } else { rot };
        let shape = phi * scale;
        let mut shape = shape;
        shape[k] = Complex64::new(shape[k].norm(), 0.0);
        Mode { eigenvalue: lambda, shape, whirl_index: whirl_index(&shape, &self.mass_diag), energy }
    }

    /// Splits eigenvalues into oscillatory (Im > 0, sorted by |λ|), real (ascending) and zero; no heap.
    fn classify(&self, ev: &[Complex64]) -> ([Complex64; NDOF], usize, [f64; NSTATE], usize, usize) {
        let lam_max = ev.iter().fold(0.0f64, |a, e| a.max(e.norm()));
        let mut osc = [Complex64::new(0.0, 0.0); NDOF];
        let mut n = 0;
        let mut real = [f64::NAN; NSTATE];
        let mut nr = 0;
        let mut zero = 0;
        for e in ev {
            let r = e.norm();
            if r <= ZERO_TOLERANCE * lam_max || lam_max == 0.0 {
                zero += 1;
            } else if e.im.abs() <= REAL_TOLERANCE * r {
                if nr < NSTATE {
                    real[nr] = e.re;
                    nr += 1;
                }
            } else if e.im > 0.0 && n < NDOF {
                osc[n] = *e;
                n += 1;
            }
        }
        osc[..n].sort_unstable_by(|a, b| a.norm().total_cmp(&b.norm()).then(a.im.total_cmp(&b.im)));
        real[..nr].sort_unstable_by(f64::total_cmp);
        (osc, n, real, nr, zero)
    }

    /// The modes at speed ω (rad/s, ≥ 0) with the chosen solver.
    pub fn modes(&self, speed: f64, solver: Solver) -> Result<GyroscopicModes> {
        let speed = check_speed("speed", speed)?;
        match solver {
            Solver::Schur => self.modes_schur(speed),
            Solver::Faer => self.modes_faer(speed),
        }
    }

    fn modes_schur(&self, speed: f64) -> Result<GyroscopicModes> {
        Ok(self.mode_array(speed)?.to_modes())
    }

    /// The modes at speed ω (rad/s, ≥ 0) by the default (Schur) path, without heap allocation:
    /// λ from [`QuadraticPencil::eigenvalues`] (Hessenberg + Francis double-shift QR,
    /// `tubdrum_core::eigen12`), shapes as null vectors of the 6×6 pencil.
    pub fn mode_array(&self, speed: f64) -> Result<ModeArray> {
        let speed = check_speed("speed", speed)?;
        let ev = self.pencil.eigenvalues(speed)?;
        let (osc, n, real, nr, zero) = self.classify(&ev);
        let mut out = ModeArray::empty(speed);
        out.real_eigenvalues = real;
        out.n_real = nr;
        out.zero_eigenvalues = zero;
        let mut i = 0;
        while i < n {
            // A cluster of nearly equal eigenvalues shares one null space.
            let mut j = i + 1;
            while j < n && (osc[j] - osc[i]).norm() <= CLUSTER_TOLERANCE * osc[j].norm() {
                j += 1;
            }
            let mean = osc[i..j].iter().sum::<Complex64>() / (j - i) as f64;
            let y = self.pencil.null_vectors(speed, mean, j - i);
            for (c, lam) in osc[i..j].iter().enumerate() {
                let phi = self.pencil.shape(&y.column(c).into_owned());
                // yᴴ·y = 1, so φᴴ·M·φ = 1 already.
                out.modes[out.n_modes] = self.finish_with_norm(*lam, phi, 1.0);
                out.n_modes += 1;
            }
            i = j;
        }
        Ok(out)
    }

    /// The modes at speed ω continued from nearby eigenvalues, without the 12×12 QR: each guess
    /// (one per oscillatory mode, any order) is refined by Newton steps on the 6×6 pencil
    /// ([`QuadraticPencil::newton_step`]) until the step is below [`WARM_NEWTON_TOL`]·|λ| (at
    /// most [`WARM_NEWTON_STEPS`]); the shape is the null vector of the last step, as
    /// [`Self::mode_array`] computes it at its λ. Also returns the eigenvalues in the order of
    /// the guesses (the continuation order).
    ///
    /// `None` (use [`Self::mode_array`]) unless every check passes: all six converged, each
    /// clearly oscillatory (Im λ > [`WARM_IM_MARGIN`]·|λ|) and far from zero
    /// (|λ| > [`WARM_ZERO_MARGIN`]·max|λ|), pairwise separated by more than
    /// [`WARM_SEPARATION`]·|λ| (six distinct eigenvalues and their conjugates are then all
    /// twelve: none missed, none found twice; clusters and crossings go to the QR), and
    /// Σλ = tr S = −tr C̃(ω) to 1e-9 relative. No heap.
    pub fn mode_array_warm(&self, speed: f64, guess: &[Complex64; NDOF]) -> Option<(ModeArray, [Complex64; NDOF])> {
        // Guesses already inside the separation margin (a crossing ahead): the QR, at once.
        for i in 0..NDOF {
            for j in 0..i {
                let sep = guess[i].norm_sqr().max(guess[j].norm_sqr()) * (WARM_SEPARATION * WARM_SEPARATION);
                if !above((guess[i] - guess[j]).norm_sqr(), sep) {
                    return None;
                }
            }
        }
        let mut lam = [Complex64::new(0.0, 0.0); NDOF];
        let mut ys = [CVec6::from_element(Complex64::new(0.0, 0.0)); NDOF];
        let mut norms = [0.0f64; NDOF];
        for i in 0..NDOF {
            let mut l = guess[i];
            let mut done = None;
            for _ in 0..WARM_NEWTON_STEPS {
                let (d, y) = self.pencil.newton_step(speed, l)?;
                let next = l - d;
                if d.norm_sqr() <= WARM_NEWTON_TOL * WARM_NEWTON_TOL * next.norm_sqr() {
                    done = Some((next, y));
                    break;
                }
                l = next;
            }
            let (l, y) = done?;
            let r = l.norm();
            if !above(l.im, WARM_IM_MARGIN * r) {
                return None;
            }
            lam[i] = l;
            ys[i] = y;
            norms[i] = r;
        }
        let lam_max = norms.iter().fold(0.0f64, |a, &b| a.max(b));
        let mut sum_re = 0.0;
        let mut sum_abs = 0.0;
        for i in 0..NDOF {
            if !above(norms[i], WARM_ZERO_MARGIN * lam_max) {
                return None;
            }
            for j in 0..i {
                let sep = norms[i].max(norms[j]) * WARM_SEPARATION;
                if !above((lam[i] - lam[j]).norm_sqr(), sep * sep) {
                    return None;
                }
            }
            sum_re += lam[i].re;
            sum_abs += norms[i];
        }
        let mut trace = 0.0;
        for i in 0..NDOF {
            trace += self.pencil.damping[(i, i)] + self.pencil.gyroscopic_per_speed[(i, i)] * speed;
        }
        if !above(1e-9 * sum_abs, (2.0 * sum_re + trace).abs()) {
            return None;
        }
        // Ascending |λ| (then Im λ), as `classify`.
        let mut order = [0usize, 1, 2, 3, 4, 5];
        order.sort_unstable_by(|&a, &b| norms[a].total_cmp(&norms[b]).then(lam[a].im.total_cmp(&lam[b].im)));
        let mut out = ModeArray::empty(speed);
        for (o, &i) in out.modes.iter_mut().zip(order.iter()) {
            let phi = self.pencil.shape(&ys[i]);
            *o = self.finish_with_norm(lam[i], phi, 1.0);
        }
        out.n_modes = NDOF;
        Some((out, lam))
    }

    /// The modes at every speed of an ascending grid (rad/s), in parallel, as [`Self::mode_array`]
    /// would compute them (to rounding): the grid is cut into fixed chunks of [`WARM_CHUNK`]
    /// speeds, each chunk's first speed solved by the full QR and the others continued from the
    /// previous ones ([`Self::mode_array_warm`], guesses extrapolated quadratically from up to
    /// three previous speeds of the chunk), any speed whose continuation fails its checks by the
    /// QR again (which restarts the continuation). The results depend only on the grid, not on
    /// the number of threads.
    pub fn mode_arrays(&self, speeds: &[f64]) -> Result<Vec<ModeArray>> {
        check_speeds("speeds", speeds)?;
        self.mode_arrays_with(speeds, Cancel::NEVER)
    }

    fn mode_arrays_with(&self, speeds: &[f64], cancel: Cancel<'_>) -> Result<Vec<ModeArray>> {
        let mut out = vec![ModeArray::empty(f64::NAN); speeds.len()];
        out.par_chunks_mut(WARM_CHUNK).zip(speeds.par_chunks(WARM_CHUNK)).try_for_each(|(o, w)| {
            self.mode_chunk(w, o, cancel)
        })?;
        Ok(out)
    }

    /// One chunk of [`Self::mode_arrays`].
    fn mode_chunk(&self, speeds: &[f64], out: &mut [ModeArray], cancel: Cancel<'_>) -> Result<()> {
        // The last (up to) three speeds and eigenvalues in continuation order, newest last.
        let mut hist_w = [0.0f64; 3];
        let mut hist_l = [[Complex64::new(0.0, 0.0); NDOF]; 3];
        let mut n_hist = 0usize;
        for (o, &w) in out.iter_mut().zip(speeds.iter()) {
            cancel.check()?;
            cancel.advance(1);
            if n_hist > 0 {
                let guess = extrapolate(&hist_w[3 - n_hist..], &hist_l[3 - n_hist..], w);
                if let Some((ma, cont)) = self.mode_array_warm(w, &guess) {
                    *o = ma;
                    hist_w.rotate_left(1);
                    hist_l.rotate_left(1);
                    hist_w[2] = w;
                    hist_l[2] = cont;
                    n_hist = (n_hist + 1).min(3);
                    continue;
                }
            }
            let ma = self.mode_array(w)?;
            if ma.n_modes == NDOF && ma.n_real == 0 && ma.zero_eigenvalues == 0 {
                hist_w[2] = w;
                for (h, m) in hist_l[2].iter_mut().zip(ma.modes.iter()) {
                    *h = m.eigenvalue;
                }
                n_hist = 1;
            } else {
                n_hist = 0;
            }
            *o = ma;
        }
        Ok(())
    }

    /// Modes at one speed in fixed-capacity form with either solver (the faer path allocates).
    fn mode_array_with(&self, speed: f64, solver: Solver) -> Result<ModeArray> {
        match solver {
            Solver::Schur => self.mode_array(speed),
            Solver::Faer => {
                let gm = self.modes(speed, Solver::Faer)?;
                let mut out = ModeArray::empty(gm.speed);
                for (o, m) in out.modes.iter_mut().zip(gm.modes.iter()) {
                    *o = *m;
                }
                out.n_modes = gm.modes.len().min(NDOF);
                for (o, r) in out.real_eigenvalues.iter_mut().zip(gm.real_eigenvalues.iter()) {
                    *o = *r;
                }
                out.n_real = gm.real_eigenvalues.len().min(NSTATE);
                out.zero_eigenvalues = gm.zero_eigenvalues;
                Ok(out)
            }
        }
    }

    fn modes_faer(&self, speed: f64) -> Result<GyroscopicModes> {
        let minv_c = self.minv_d + self.minv_g * speed;
        let s = faer::Mat::<f64>::from_fn(NSTATE, NSTATE, |i, j| match (i < NDOF, j < NDOF) {
            (true, true) => 0.0,
            (true, false) => f64::from(u8::from(j - NDOF == i)),
            (false, true) => -self.minv_a[(i - NDOF, j)],
            (false, false) => -minv_c[(i - NDOF, j - NDOF)],
        });
        let eig = s.eigen().map_err(|e| Error::Numerical(format!("state-space eigendecomposition failed: {e:?}")))?;
        let vals: Vec<Complex64> = (0..NSTATE).map(|k| eig.S()[k]).collect();
        let (osc, n, real, nr, zero) = self.classify(&vals);
        let real = real[..nr].to_vec();
        let mut modes = Vec::with_capacity(n);
        let mut used = [false; NSTATE];
        for lam in &osc[..n] {
            // The column of this eigenvalue (exact match; conjugates are distinct).
            let mut best = usize::MAX;
            for k in 0..NSTATE {
                if !used[k] && (vals[k] == *lam) {
                    best = k;
                    break;
                }
            }
            if best == usize::MAX {
                return Err(Error::Numerical("state-space eigenvector not found".into()));
            }
            used[best] = true;
            let u = eig.U();
            let phi = CVec6::from_fn(|i, _| u[(i, best)]);
            modes.push(self.finish(*lam, phi));
        }
        Ok(GyroscopicModes { speed, modes, real_eigenvalues: real, zero_eigenvalues: zero })
    }
}

/// Damped gyroscopic modes of `machine` at drum speed ω (rad/s) with the default solver.
pub fn gyroscopic_modes(machine: &Machine, speed: f64) -> Result<GyroscopicModes> {
    ModalSystem::new(machine)?.modes(speed, Solver::Schur)
}

// ------------------------------------------------------------------------------------------------
// Campbell diagram
// ------------------------------------------------------------------------------------------------

/// Options of [`campbell`].
#[derive(Clone, Debug, PartialEq)]
pub struct CampbellOptions {
    /// Excitation orders k of the lines f = k·ω/2π whose crossings are critical speeds (default [1]).
    pub harmonics: Vec<f64>,
    /// Eigen solver.
    pub solver: Solver,
}

impl Default for CampbellOptions {
    fn default() -> Self {
        CampbellOptions { harmonics: vec![1.0], solver: Solver::Schur }
    }
}

/// A critical speed: a root of f_d,branch(ω) = k·ω/2π on a tracked branch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CriticalSpeed {
    /// ω, rad/s.
    pub speed: f64,
    /// Excitation order k.
    pub harmonic: f64,
    /// Branch index (column of [`Campbell::eigenvalues`]).
    pub branch: usize,
    /// The branch's mode at ω (its f_d equals k·ω/2π).
    pub mode: Mode,
}

/// Campbell diagram: the tracked branches over a speed grid and the critical speeds.
#[derive(Clone, Debug, PartialEq)]
pub struct Campbell {
    /// Speeds ω, rad/s, ascending.
    pub speeds: Vec<f64>,
    /// Number of branches (the most oscillatory modes at any speed, ≤ 6).
    pub n_branches: usize,
    /// λ per speed and branch (1/s); NaN where the branch has no oscillatory mode at that speed.
    pub eigenvalues: Vec<[Complex64; NDOF]>,
    /// Whirl index per speed and branch (NaN where absent).
    pub whirl_index: Vec<[f64; NDOF]>,
    /// Kinetic-energy shares per speed and branch: `[speed][branch][coordinate]`.
    pub energy: Vec<[[f64; NDOF]; NDOF]>,
    /// MAC between a branch's shape and its shape at the previous speed (1 at the first speed).
    pub tracking_mac: Vec<[f64; NDOF]>,
    /// Critical speeds, ascending.
    pub critical_speeds: Vec<CriticalSpeed>,
    /// Harmonics used.
    pub harmonics: Vec<f64>,
}

fn nan_c() -> Complex64 {
    Complex64::new(f64::NAN, f64::NAN)
}

/// Speeds per chunk of [`ModalSystem::mode_arrays`] (the Campbell diagram's eigen-solves): the
/// first of each chunk by the full QR, the rest continued by Newton steps.
pub const WARM_CHUNK: usize = 32;
/// Newton steps of [`ModalSystem::mode_array_warm`] are accepted once |δ| ≤ tolerance·|λ|.
pub const WARM_NEWTON_TOL: f64 = 1e-14;
/// Most Newton steps per eigenvalue in [`ModalSystem::mode_array_warm`].
pub const WARM_NEWTON_STEPS: usize = 4;
/// Continued eigenvalues must have Im λ > margin·|λ| (the QR handles nearly real ones).
pub const WARM_IM_MARGIN: f64 = 1e-6;
/// Continued eigenvalues must have |λ| > margin·max|λ| (the QR handles rigid-body modes).
pub const WARM_ZERO_MARGIN: f64 = 1e-3;
/// Continued eigenvalues must be pairwise separated by more than this times |λ|.
pub const WARM_SEPARATION: f64 = 1e-3;

/// a > b, false when either is NaN (a refused check).
fn above(a: f64, b: f64) -> bool {
    a > b
}

/// Lagrange extrapolation of eigenvalue sets known at speeds `w` (1 to 3, ascending) to speed `x`.
fn extrapolate(w: &[f64], l: &[[Complex64; NDOF]], x: f64) -> [Complex64; NDOF] {
    let mut out = [Complex64::new(0.0, 0.0); NDOF];
    for (a, (wa, la)) in w.iter().zip(l.iter()).enumerate() {
        let mut c = 1.0;
        for (b, wb) in w.iter().enumerate() {
            if b != a {
                c *= (x - wb) / (wa - wb);
            }
        }
        for (o, v) in out.iter_mut().zip(la.iter()) {
            *o += v * c;
        }
    }
    out
}

/// Checks a speed grid: 1-D (by construction), non-empty, finite, ≥ 0, strictly ascending.
pub fn check_speeds(name: &str, speeds: &[f64]) -> Result<()> {
    if speeds.is_empty() {
        return Err(Error::argument(name, "must hold at least one speed (rad/s)"));
    }
    for (i, w) in speeds.iter().enumerate() {
        check_speed(&format!("{name}[{i}]"), *w)?;
    }
    for i in 1..speeds.len() {
        if speeds[i] <= speeds[i - 1] {
            return Err(Error::argument(
                name,
                format!(
                    "must be strictly ascending (speeds[{}] = {} is not above speeds[{}] = {})",
                    i,
                    speeds[i],
                    i - 1,
                    speeds[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

/// A reference shape for tracking with its M·φ and φᴴ·M·φ precomputed, so a MAC is one dot product.
#[derive(Clone, Copy, Debug)]
struct Tracked {
    shape: CVec6<f64>,
    m_shape: CVec6<f64>,
    norm2: f64,
}

impl Tracked {
    fn new(shape: &CVec6<f64>, mass: &Mat6<f64>) -> Self {
        let m_shape = mass_times(mass, shape);
        Tracked { shape: *shape, m_shape, norm2: shape.dotc(&m_shape).re }
    }
    /// MAC against another tracked shape (as [`mac`]).
    fn mac(&self, other: &Tracked) -> f64 {
        let ab = self.shape.dotc(&other.m_shape).norm_sqr();
        if self.norm2 > 0.0 && other.norm2 > 0.0 {
            ab / (self.norm2 * other.norm2)
        } else {
            0.0
        }
    }
}

/// Assigns the modes at a new speed to branches by greedy maximum MAC against each branch's last
/// shape. Returns per branch the mode index (or `usize::MAX`) and the MAC. No heap.
fn assign(refs: &[Option<Tracked>; NDOF], modes: &[Tracked]) -> ([usize; NDOF], [f64; NDOF]) {
    let mut table = [[-1.0f64; NDOF]; NDOF];
    for (b, r) in refs.iter().enumerate() {
        if let Some(r) = r {
            for (c, m) in modes.iter().enumerate().take(NDOF) {
                table[b][c] = r.mac(m);
            }
        }
    }
    let n_modes = modes.len().min(NDOF);
    let mut out = [usize::MAX; NDOF];
    let mut macs = [f64::NAN; NDOF];
    let mut mode_used = [false; NDOF];
    loop {
        let mut best = (usize::MAX, usize::MAX, -0.5);
        for b in 0..NDOF {
            if out[b] != usize::MAX || refs[b].is_none() {
                continue;
            }
            for c in 0..n_modes {
                if !mode_used[c] && table[b][c] > best.2 {
                    best = (b, c, table[b][c]);
                }
            }
        }
        if best.0 == usize::MAX {
            break;
        }
        out[best.0] = best.1;
        macs[best.0] = best.2;
        mode_used[best.1] = true;
    }
    // Modes left over start new branches (in |λ| order) in the empty slots.
    for c in 0..n_modes {
        if !mode_used[c] {
            if let Some(b) = (0..NDOF).find(|&b| refs[b].is_none() && out[b] == usize::MAX) {
                out[b] = c;
                macs[b] = 1.0;
                mode_used[c] = true;
            }
        }
    }
    (out, macs)
}

/// Campbell diagram of `machine` over `speeds` (rad/s, ascending): eigen solves in parallel,
/// sequential MAC tracking, then every sign change of f_d,branch − k·ω/2π refined (Brent) on the
/// tracked branch to [`CRITICAL_SPEED_RTOL`].
pub fn campbell(machine: &Machine, speeds: &[f64], options: &CampbellOptions) -> Result<Campbell> {
    check_speeds("speeds", speeds)?;
    for (i, h) in options.harmonics.iter().enumerate() {
        if !(h.is_finite() && *h > 0.0) {
            return Err(Error::argument(format!("harmonics[{i}]"), format!("must be a finite number > 0 (got {h:?})")));
        }
    }
    let sys = ModalSystem::new(machine)?;
    campbell_of(&sys, speeds, options)
}

/// [`campbell`] that stops with [`Error::Interrupted`] when `cancel` is set (checked before every
/// speed's eigen-solve and every critical-speed refinement).
pub fn campbell_with(machine: &Machine, speeds: &[f64], options: &CampbellOptions, cancel: Cancel<'_>) -> Result<Campbell> {
    check_speeds("speeds", speeds)?;
    for (i, h) in options.harmonics.iter().enumerate() {
        if !(h.is_finite() && *h > 0.0) {
            return Err(Error::argument(format!("harmonics[{i}]"), format!("must be a finite number > 0 (got {h:?})")));
        }
    }
    let sys = ModalSystem::new(machine)?;
    campbell_of_with(&sys, speeds, options, cancel)
}

/// [`campbell`] on a prepared [`ModalSystem`].
pub fn campbell_of(sys: &ModalSystem, speeds: &[f64], options: &CampbellOptions) -> Result<Campbell> {
    campbell_of_with(sys, speeds, options, Cancel::NEVER)
}

/// [`campbell_of`] with cancellation (see [`campbell_with`]).
pub fn campbell_of_with(sys: &ModalSystem, speeds: &[f64], options: &CampbellOptions, cancel: Cancel<'_>) -> Result<Campbell> {
    check_speeds("speeds", speeds)?;
    let solver = options.solver;
    // Per speed: the modes (no heap on the default path; chunks continued by Newton steps) and
    // each mode's M·φ for the MAC.
    let arrays: Vec<ModeArray> = match solver {
        Solver::Schur => sys.mode_arrays_with(speeds, cancel)?,
        Solver::Faer => speeds
            .par_iter()
            .with_min_len(16)
            .map(|w| {
                cancel.check()?;
                cancel.advance(1);
                sys.mode_array_with(*w, solver)
            })
            .collect::<Result<Vec<_>>>()?,
    };
    let all: Vec<(ModeArray, [Tracked; NDOF])> = arrays
        .into_par_iter()
        .with_min_len(16)
        .map(|ma| {
            let tr = core::array::from_fn(|c| Tracked::new(&ma.modes[c].shape, &sys.mass));
            (ma, tr)
        })
        .collect();

    let k = speeds.len();
    let mut eigenvalues = vec![[nan_c(); NDOF]; k];
    let mut whirl = vec![[f64::NAN; NDOF]; k];
    let mut energy = vec![[[f64::NAN; NDOF]; NDOF]; k];
    let mut tracking = vec![[f64::NAN; NDOF]; k];
    // Last known shape of each branch, and the shapes at each speed (for refinement).
    let mut refs: [Option<Tracked>; NDOF] = [None; NDOF];
    let mut shapes: Vec<[Option<CVec6<f64>>; NDOF]> = vec![[None; NDOF]; k];
    let mut n_branches = 0;
    for (s, (gm, tr)) in all.iter().enumerate() {
        let (idx, macs) = assign(&refs, &tr[..gm.n_modes]);
        for b in 0..NDOF {
            if idx[b] != usize::MAX {
                let m = &gm.modes[idx[b]];
                eigenvalues[s][b] = m.eigenvalue;
                whirl[s][b] = m.whirl_index;
                energy[s][b] = m.energy;
                tracking[s][b] = if s == 0 { 1.0 } else { macs[b] };
                refs[b] = Some(tr[idx[b]]);
                shapes[s][b] = Some(m.shape);
                n_branches = n_branches.max(b + 1);
            }
        }
    }

    // Brackets of g(ω) = Im λ_b(ω) − k·ω on the grid.
    struct Bracket {
        b: usize,
        h: f64,
        lo: f64,
        hi: f64,
        glo: f64,
        ghi: f64,
        shape: CVec6<f64>,
    }
    let mut brackets = Vec::new();
    let mut exact = Vec::new();
    for &h in &options.harmonics {
        for b in 0..n_branches {
            for s in 0..k {
                let g0 = eigenvalues[s][b].im - h * speeds[s];
                if g0 == 0.0 {
                    if let Some(sh) = shapes[s][b] {
                        exact.push((b, h, s, sh));
                    }
                    continue;
                }
                if s + 1 < k {
                    let g1 = eigenvalues[s + 1][b].im - h * speeds[s + 1];
                    if g0.is_finite() && g1.is_finite() && g0 * g1 < 0.0 {
                        if let Some(sh) = shapes[s][b] {
                            brackets.push(Bracket { b, h, lo: speeds[s], hi: speeds[s + 1], glo: g0, ghi: g1, shape: sh });
                        }
                    }
                }
            }
        }
    }
    let mut critical: Vec<CriticalSpeed> = brackets
        .par_iter()
        .map(|br| {
            cancel.check()?;
            let reference = Tracked::new(&br.shape, &sys.mass);
            let eval = |w: f64| -> Result<(f64, Mode)> {
                let gm = sys.mode_array_with(w, solver)?;
                let mut best = (usize::MAX, -1.0);
                for (c, m) in gm.modes().iter().enumerate() {
                    let v = reference.mac(&Tracked::new(&m.shape, &sys.mass));
                    if v > best.1 {
                        best = (c, v);
                    }
                }
                let m = gm.modes().get(best.0).copied().ok_or_else(|| {
                    Error::Numerical(format!("branch {} lost its mode at {w} rad/s while refining a critical speed", br.b))
                })?;
                Ok((m.eigenvalue.im - br.h * w, m))
            };
            let (w, mode) = brent(eval, br.lo, br.hi, br.glo, br.ghi)?;
            Ok(CriticalSpeed { speed: w, harmonic: br.h, branch: br.b, mode })
        })
        .collect::<Result<Vec<_>>>()?;
    for (b, h, s, _) in exact {
        let gm = &all[s].0;
        if let Some(m) = gm.modes().iter().find(|m| m.eigenvalue == eigenvalues[s][b]) {
            critical.push(CriticalSpeed { speed: speeds[s], harmonic: h, branch: b, mode: *m });
        }
    }
    critical.sort_by(|a, b| a.speed.total_cmp(&b.speed).then(a.harmonic.total_cmp(&b.harmonic)));
    Ok(Campbell {
        speeds: speeds.to_vec(),
        n_branches,
        eigenvalues,
        whirl_index: whirl,
        energy,
        tracking_mac: tracking,
        critical_speeds: critical,
        harmonics: options.harmonics.clone(),
    })
}

/// Brent's method on a bracket [a, b] with g(a)·g(b) < 0; stops when the bracket is narrower than
/// [`CRITICAL_SPEED_RTOL`]·|b| or g = 0. Returns the root and the mode found there.
fn brent<F>(mut f: F, a0: f64, b0: f64, fa0: f64, fb0: f64) -> Result<(f64, Mode)>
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
/// (MODEL.md, "Campbell diagram"): every ω > 0 where an undamped branch has f = k·ω/2π. Solved as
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

// ------------------------------------------------------------------------------------------------
// Connectivity
// ------------------------------------------------------------------------------------------------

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

/// The paper's connectivity measures of a machine (MODEL.md, "Connectivity").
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

fn stiffness_term(i: usize, j: usize) -> Option<(&'static str, &'static str)> {
    // (name, formula for diagonal element tensors K = diag(C_x, C_y, C_z)), MODEL.md.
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

/// The physical terms behind the coupling of coordinates i < j, in words (MODEL.md).
fn causes(machine: &Machine, mass: &Mat6<f64>, a: &Mat6<f64>, i: usize, j: usize) -> Vec<String> {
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

//! Damped gyroscopic modes at one speed: the quadratic eigenproblem, whirl, energy shares, MAC.

use super::*;
use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::speeds::SpeedGrid;
use crate::machine::Machine;
use num_complex::Complex64;
use rayon::prelude::*;
use tubdrum_core::assembly::{ALPHA, GAMMA};
use tubdrum_core::modal::{QuadraticPencil, NSTATE};
use tubdrum_core::{CVec6, Mat6, NDOF};

/// Whirl sense of a mode (docs/theory.md): forward when the orbit in the plane normal to Y turns the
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

pub(super) fn argmax(v: &[f64]) -> usize {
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
/// (docs/theory.md: Im(conj(φ_x)·φ_z) > 0 and Im(conj(φ_α)·φ_γ) > 0 are forward). |w| ≤ 1; w = ±1 for a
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

pub(super) fn mass_times(mass: &Mat6<f64>, v: &CVec6<f64>) -> CVec6<f64> {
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

pub(super) fn check_speed(name: &str, speed: f64) -> Result<f64> {
    crate::speeds::Speed::new(name, speed).map(crate::speeds::Speed::get)
}

impl ModalSystem {
    /// Assembles M, D, G(1), A of `machine` (docs/theory.md) and the derived forms.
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
        SpeedGrid::new("speeds", speeds)?;
        self.mode_arrays_with(speeds, Cancel::NEVER)
    }

    pub(super) fn mode_arrays_with(&self, speeds: &[f64], cancel: Cancel<'_>) -> Result<Vec<ModeArray>> {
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
    pub(super) fn mode_array_with(&self, speed: f64, solver: Solver) -> Result<ModeArray> {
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


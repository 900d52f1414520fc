//! Undamped modes of the tub at rest: A·φ = λ·M·φ, f = √λ / 2π (docs/theory.md, "Modal analysis and whirl").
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
// indices are loop counters < NDOF and entries of the permutation `order` of 0..NDOF, on fixed
// 6-vectors and 6×6 matrices; user data never chooses an index
#[allow(clippy::indexing_slicing)]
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
    // Entries below ε²·max|C| are flushed to zero: a perturbation far below rounding, but without
    // it entries near 1e-270 (an attachment at y = 1e-135 m, found by fuzzing) underflow inside
    // the symmetric QR and the shapes lose M-orthonormality (2e-9 instead of 1e-15).
    let floor = cmat.amax() * eps * eps;
    let cmat = cmat.map(|v| if v.abs() < floor { T::zero() } else { v });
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

// ------------------------------------------------------------------------------------------------
// Damped gyroscopic modes: the quadratic eigenproblem (λ²·M + λ·(G(ω) + D) + A)·φ = 0
// (docs/theory.md, "Modal analysis and whirl"), no heap.
// ------------------------------------------------------------------------------------------------

/// Number of state-space coordinates, 2·NDOF.
pub const NSTATE: usize = 2 * NDOF;

/// 12×12 real state matrix.
pub type Mat12<T> = nalgebra::SMatrix<T, NSTATE, NSTATE>;

/// Complex 6×6 matrix (the quadratic pencil evaluated at a complex λ).
pub type CMat6<T> = nalgebra::Matrix6<crate::Complex<T>>;

/// Most Schur (Francis QR) iterations before [`QuadraticPencil::eigenvalues_schur`] gives up.
pub const SCHUR_MAX_ITERATIONS: usize = 2000;

/// The quadratic pencil of the equations of motion in mass-normalised coordinates.
///
/// With M = L·Lᵀ (Cholesky) and q = L⁻ᵀ·y, (λ²·M + λ·C + A)·φ = 0 becomes
/// (λ²·I + λ·C̃ + K̃)·y = 0 with K̃ = L⁻¹·A·L⁻ᵀ (1/s², symmetric) and
/// C̃(ω) = L⁻¹·(D + G(ω))·L⁻ᵀ = D̃ + ω·G̃₁ (1/s). Its state-space form, balanced by a frequency
/// scale s (rad/s) so both blocks are of order one, is
///
/// S = [[0, s·I], [−K̃/s, −C̃]],  S·[y; λ·y/s] = λ·[y; λ·y/s]
///
/// Everything that does not depend on the speed is computed once here, so a Campbell diagram
/// only forms C̃(ω) per speed. No heap; generic over f32/f64.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadraticPencil<T: Real> {
    /// Lower Cholesky factor L of M (M = L·Lᵀ).
    pub l: Mat6<T>,
    /// K̃ = L⁻¹·A·L⁻ᵀ, 1/s².
    pub stiffness: Mat6<T>,
    /// D̃ = L⁻¹·D·L⁻ᵀ, 1/s.
    pub damping: Mat6<T>,
    /// G̃₁ = L⁻¹·G(1)·L⁻ᵀ, the gyroscopic term per unit speed (dimensionless).
    pub gyroscopic_per_speed: Mat6<T>,
    /// Balancing frequency s = √(max(‖K̃‖_F, ε)), rad/s.
    pub scale: T,
}

fn reduce<T: Real>(l: &Mat6<T>, m: &Mat6<T>) -> Result<Mat6<T>> {
    // L⁻¹·m·L⁻ᵀ = L⁻¹·(L⁻¹·mᵀ)ᵀ; for a symmetric or skew m the transposes are consistent.
    let a = l
        .solve_lower_triangular(m)
        .ok_or(ModelError::new(Item::System, "mass_matrix", ErrorKind::Singular, f64::NAN))?;
    let b = l
        .solve_lower_triangular(&a.transpose())
        .ok_or(ModelError::new(Item::System, "mass_matrix", ErrorKind::Singular, f64::NAN))?;
    Ok(b.transpose())
}

impl<T: Real> QuadraticPencil<T> {
    /// Builds the pencil from M (SPD), D and A (symmetric, N·s/m… and N/m…) and the gyroscopic
    /// matrix per unit speed G(1) = J_p·(E₅₃ − E₃₅) (skew, kg·m²).
    pub fn new(mass: &Mat6<T>, damping: &Mat6<T>, gyroscopic_per_speed: &Mat6<T>, stiffness: &Mat6<T>) -> Result<Self> {
        for v in mass.iter().chain(damping.iter()).chain(gyroscopic_per_speed.iter()).chain(stiffness.iter()) {
            if !v.is_finite() {
                return Err(ModelError::new(Item::System, "matrices", ErrorKind::NonFinite, f64::NAN));
            }
        }
        let chol = nalgebra::Cholesky::new(*mass)
            .ok_or(ModelError::new(Item::System, "mass_matrix", ErrorKind::NotPositiveDefinite, f64::NAN))?;
        let l = chol.l();
        let half = c::<T>(0.5);
        let k = reduce(&l, stiffness)?;
        let k = (k + k.transpose()) * half;
        let d = reduce(&l, damping)?;
        let d = (d + d.transpose()) * half;
        let g = reduce(&l, gyroscopic_per_speed)?;
        let g = (g - g.transpose()) * half;
        let mut s2 = k.norm();
        if !(s2 > T::default_epsilon()) {
            s2 = T::one();
        }
        Ok(QuadraticPencil { l, stiffness: k, damping: d, gyroscopic_per_speed: g, scale: s2.sqrt() })
    }

    /// The pencil of a machine: M, D, G(1) = J_p·(E₅₃ − E₃₅) and A.
    pub fn of_machine(machine: &crate::Machine<T>) -> Result<Self> {
        Self::new(
            &machine.mass_matrix(),
            &machine.damping_matrix(),
            &machine.gyroscopic(T::one()),
            &machine.stiffness_matrix(),
        )
    }

    /// C̃(ω) = D̃ + ω·G̃₁ at drum speed ω (rad/s), 1/s.
    pub fn damping_at(&self, omega: T) -> Mat6<T> {
        self.damping + self.gyroscopic_per_speed * omega
    }

    /// The balanced state matrix S = [[0, s·I], [−K̃/s, −C̃(ω)]] (1/s) at speed ω (rad/s).
    // indices are loop counters i, j < NDOF (NDOF + i < NSTATE) on fixed 6×6 / 12×12 matrices
    #[allow(clippy::indexing_slicing)]
    pub fn state_matrix(&self, omega: T) -> Mat12<T> {
        let s = self.scale;
        let mut out = Mat12::zeros();
        for i in 0..NDOF {
            out[(i, NDOF + i)] = s;
        }
        let ct = self.damping_at(omega);
        for i in 0..NDOF {
            for j in 0..NDOF {
                out[(NDOF + i, j)] = -self.stiffness[(i, j)] / s;
                out[(NDOF + i, NDOF + j)] = -ct[(i, j)];
            }
        }
        out
    }

    /// The balanced state matrix of [`Self::state_matrix`] as row-major rows (the input of
    /// [`crate::eigen12::eigenvalues`]).
    // indices are loop counters i, j < NDOF (NDOF + i < NSTATE) on fixed 6×6 / 12×12 arrays
    #[allow(clippy::indexing_slicing)]
    pub fn state_rows(&self, omega: T) -> [[T; NSTATE]; NSTATE] {
        let s = self.scale;
        let inv_s = T::one() / s;
        let mut out = [[T::zero(); NSTATE]; NSTATE];
        for i in 0..NDOF {
            out[i][NDOF + i] = s;
            let row = &mut out[NDOF + i];
            for j in 0..NDOF {
                row[j] = -self.stiffness[(i, j)] * inv_s;
                row[NDOF + j] = -(self.damping[(i, j)] + self.gyroscopic_per_speed[(i, j)] * omega);
            }
        }
        out
    }

    /// The twelve eigenvalues λ (1/s) of the quadratic problem at speed ω (rad/s): Hessenberg
    /// reduction and Francis double-shift QR of the balanced state matrix, eigenvalues only
    /// ([`crate::eigen12`], no heap, bounded iterations). Complex pairs come out as exact
    /// conjugates; the order is the order of deflation (unsorted).
    pub fn eigenvalues(&self, omega: T) -> Result<[crate::Complex<T>; NSTATE]> {
        if !omega.is_finite() {
            return Err(ModelError::new(Item::Argument, "speed", ErrorKind::NonFinite, f64::NAN));
        }
        crate::eigen12::eigenvalues(&self.state_rows(omega))
    }

    /// The same eigenvalues from nalgebra's real Schur form (`Schur::try_new`, which also builds
    /// Q; at most [`SCHUR_MAX_ITERATIONS`]): the previous method, kept as an independent check
    /// and for benchmarks. Slower than [`Self::eigenvalues`] by about 4×.
    pub fn eigenvalues_schur(&self, omega: T) -> Result<[crate::Complex<T>; NSTATE]> {
        if !omega.is_finite() {
            return Err(ModelError::new(Item::Argument, "speed", ErrorKind::NonFinite, f64::NAN));
        }
        let schur = nalgebra::Schur::try_new(self.state_matrix(omega), T::default_epsilon(), SCHUR_MAX_ITERATIONS)
            .ok_or(ModelError::new(Item::System, "state_matrix", ErrorKind::NoConvergence, f64::NAN))?;
        let ev = schur.complex_eigenvalues();
        let mut out = [crate::Complex::new(T::zero(), T::zero()); NSTATE];
        for (o, e) in out.iter_mut().zip(ev.iter()) {
            if !(e.re.is_finite() && e.im.is_finite()) {
                return Err(ModelError::new(Item::System, "state_matrix", ErrorKind::NonFinite, f64::NAN));
            }
            *o = *e;
        }
        Ok(out)
    }

    /// The reduced pencil Q̃(λ) = λ²·I + λ·C̃(ω) + K̃ (1/s²) at a complex λ.
    // `from_fn` gives i, j < 6 on fixed 6×6 matrices; user data never chooses an index
    #[allow(clippy::indexing_slicing)]
    pub fn reduced_pencil(&self, omega: T, lambda: crate::Complex<T>) -> CMat6<T> {
        let ct = self.damping_at(omega);
        let l2 = lambda * lambda;
        CMat6::from_fn(|i, j| {
            let mut v = lambda * ct[(i, j)] + crate::Complex::new(self.stiffness[(i, j)], T::zero());
            if i == j {
                v += l2;
            }
            v
        })
    }

    /// Up to `dim` (1..=6) independent null vectors of Q̃(λ) in mass-normalised coordinates y,
    /// orthonormal (yᴴ·y = 1, so φ = L⁻ᵀ·y has φᴴ·M·φ = 1).
    ///
    /// Gaussian elimination with complete pivoting; the last `dim` pivots are taken as zero and
    /// their unknowns set free in turn (for a single eigenvalue this is one step of inverse
    /// iteration). A cluster of `dim` nearly equal eigenvalues thus gets `dim` distinct shapes.
    /// Returns the vectors in the first `dim` columns.
    // indices are loop counters < NDOF (k < rank, rank + f < NDOF as `dim` is clamped to 1..=NDOF)
    // and entries of the permutation `col` of 0..NDOF, on fixed 6×6 arrays; no data chooses one
    #[allow(clippy::indexing_slicing)]
    pub fn null_vectors(&self, omega: T, lambda: crate::Complex<T>, dim: usize) -> CMat6<T> {
        let dim = dim.clamp(1, NDOF);
        let zero = crate::Complex::new(T::zero(), T::zero());
        let one = crate::Complex::new(T::one(), T::zero());
        // Q̃(λ) as plain rows (fixed-size arrays: no bounds-check-heavy generic indexing).
        let l2 = lambda * lambda;
        let mut a = [[zero; NDOF]; NDOF];
        for (i, row) in a.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                let cij = self.damping[(i, j)] + self.gyroscopic_per_speed[(i, j)] * omega;
                *v = crate::Complex::new(lambda.re * cij + self.stiffness[(i, j)], lambda.im * cij);
            }
            row[i] += l2;
        }
        let mut col = [0usize, 1, 2, 3, 4, 5];
        let rank = NDOF - dim;
        for k in 0..rank {
            let (mut pi, mut pj, mut best) = (k, k, T::zero());
            for (i, row) in a.iter().enumerate().skip(k) {
                for (j, v) in row.iter().enumerate().skip(k) {
                    let m = v.re * v.re + v.im * v.im;
                    if m > best {
                        best = m;
                        pi = i;
                        pj = j;
                    }
                }
            }
            if !(best > T::zero()) {
                break;
            }
            a.swap(k, pi);
            if pj != k {
                for row in a.iter_mut() {
                    row.swap(k, pj);
                }
                col.swap(k, pj);
            }
            let p = a[k][k];
            // 1/p = conj(p)/|p|²
            let inv_p = crate::Complex::new(p.re / best, -p.im / best);
            let pivot_row = a[k];
            for row in a.iter_mut().skip(k + 1) {
                let f = row[k] * inv_p;
                row[k] = zero;
                for j in (k + 1)..NDOF {
                    row[j] -= f * pivot_row[j];
                }
            }
        }
        let mut out = CMat6::from_element(zero);
        for f in 0..dim {
            // Permuted unknowns x: x[rank + f] = 1, the other free ones 0, back-substitute.
            let mut x = [zero; NDOF];
            x[rank + f] = one;
            for i in (0..rank).rev() {
                let mut s = zero;
                for j in (i + 1)..NDOF {
                    s += a[i][j] * x[j];
                }
                let p = a[i][i];
                let pn = p.re * p.re + p.im * p.im;
                x[i] = if pn > T::zero() { -s * crate::Complex::new(p.re / pn, -p.im / pn) } else { zero };
            }
            let mut v = crate::CVec6::from_element(zero);
            for j in 0..NDOF {
                v[col[j]] = x[j];
            }
            // Gram–Schmidt against the previous vectors of the cluster, then normalise.
            for g in 0..f {
                let u = out.column(g).into_owned();
                let proj = u.dotc(&v);
                v -= u * proj;
            }
            let n = v.norm();
            if n > T::zero() {
                v /= crate::Complex::new(n, T::zero());
            }
            out.set_column(f, &v);
        }
        out
    }

    /// One Newton step on det Q̃(λ) = 0 for a simple eigenvalue near `lambda`, with the null
    /// vector at `lambda`: returns (δ, y), the next iterate being λ − δ, and y the normalised
    /// (yᴴ·y = 1) null vector of Q̃(λ) exactly as [`Self::null_vectors`]`(omega, lambda, 1)`
    /// computes it (same elimination, bit for bit).
    ///
    /// With complete pivoting P·Q̃(λ)·Π = L·U, the right vector x = Π·ξ (U·ξ = u₆₆·e₆, ξ₆ = 1)
    /// and the left vector wᵀ = e₆ᵀ·L⁻¹·P give wᵀ·Q̃(λ)·x = u₆₆, so
    /// δ = u₆₆ / (wᵀ·Q̃′(λ)·x), Q̃′(λ) = 2λ·I + C̃(ω) (Newton on the last pivot; quadratic
    /// convergence to a simple eigenvalue). `None` when the elimination breaks down (a zero
    /// pivot before the last, a zero or non-finite denominator): the caller falls back to the
    /// full QR ([`Self::eigenvalues`]). No heap.
    // indices are loop counters < NDOF and entries of the permutations `col`/`row` of 0..NDOF,
    // on fixed 6×6 arrays; no data chooses one
    #[allow(clippy::indexing_slicing)]
    pub fn newton_step(&self, omega: T, lambda: crate::Complex<T>) -> Option<(crate::Complex<T>, crate::CVec6<T>)> {
        let zero = crate::Complex::new(T::zero(), T::zero());
        let one = crate::Complex::new(T::one(), T::zero());
        let l2 = lambda * lambda;
        let mut cm = [[T::zero(); NDOF]; NDOF];
        let mut a = [[zero; NDOF]; NDOF];
        for (i, row) in a.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                let cij = self.damping[(i, j)] + self.gyroscopic_per_speed[(i, j)] * omega;
                cm[i][j] = cij;
                *v = crate::Complex::new(lambda.re * cij + self.stiffness[(i, j)], lambda.im * cij);
            }
            row[i] += l2;
        }
        let mut col = [0usize, 1, 2, 3, 4, 5];
        let mut perm = [0usize, 1, 2, 3, 4, 5];
        let rank = NDOF - 1;
        for k in 0..rank {
            let (mut pi, mut pj, mut best) = (k, k, T::zero());
            for (i, row) in a.iter().enumerate().skip(k) {
                for (j, v) in row.iter().enumerate().skip(k) {
                    let m = v.re * v.re + v.im * v.im;
                    if m > best {
                        best = m;
                        pi = i;
                        pj = j;
                    }
                }
            }
            if !(best > T::zero()) {
                return None;
            }
            // Whole rows: the multipliers stored below the diagonal move with them (P·Q̃ = L·U).
            a.swap(k, pi);
            perm.swap(k, pi);
            if pj != k {
                for row in a.iter_mut() {
                    row.swap(k, pj);
                }
                col.swap(k, pj);
            }
            let p = a[k][k];
            let inv_p = crate::Complex::new(p.re / best, -p.im / best);
            let pivot_row = a[k];
            for row in a.iter_mut().skip(k + 1) {
                let f = row[k] * inv_p;
                row[k] = f;
                for j in (k + 1)..NDOF {
                    row[j] -= f * pivot_row[j];
                }
            }
        }
        let u66 = a[rank][rank];
        // Right vector (as null_vectors with dim = 1).
        let mut x = [zero; NDOF];
        x[rank] = one;
        for i in (0..rank).rev() {
            let mut s = zero;
            for j in (i + 1)..NDOF {
                s += a[i][j] * x[j];
            }
            let p = a[i][i];
            let pn = p.re * p.re + p.im * p.im;
            x[i] = if pn > T::zero() { -s * crate::Complex::new(p.re / pn, -p.im / pn) } else { zero };
        }
        let mut v = crate::CVec6::from_element(zero);
        for j in 0..NDOF {
            v[col[j]] = x[j];
        }
        // Left vector: Lᵀ·z = e₆ (L unit lower, multipliers below the diagonal), w[perm[i]] = z[i].
        let mut z = [zero; NDOF];
        z[rank] = one;
        for i in (0..rank).rev() {
            let mut s = zero;
            for j in (i + 1)..NDOF {
                s += a[j][i] * z[j];
            }
            z[i] = -s;
        }
        let mut w = [zero; NDOF];
        for i in 0..NDOF {
            w[perm[i]] = z[i];
        }
        // wᵀ·(2λ·I + C̃)·v
        let two_l = lambda + lambda;
        let mut den = zero;
        for i in 0..NDOF {
            let mut s = two_l * v[i];
            for j in 0..NDOF {
                s += v[j] * cm[i][j];
            }
            den += w[i] * s;
        }
        let dn = den.re * den.re + den.im * den.im;
        if !(dn > T::zero()) {
            return None;
        }
        let delta = u66 * crate::Complex::new(den.re / dn, -den.im / dn);
        if !(delta.re.is_finite() && delta.im.is_finite()) {
            return None;
        }
        let n = v.norm();
        if n > T::zero() {
            v /= crate::Complex::new(n, T::zero());
        }
        Some((delta, v))
    }

    /// The physical shape φ = L⁻ᵀ·y of a mass-normalised vector y (φᴴ·M·φ = yᴴ·y).
    // indices are loop counters i, j < NDOF on a fixed 6-vector and 6×6 matrix
    #[allow(clippy::indexing_slicing)]
    pub fn shape(&self, y: &crate::CVec6<T>) -> crate::CVec6<T> {
        // Solve Lᵀ·φ = y by back substitution (L real lower triangular).
        let zero = crate::Complex::new(T::zero(), T::zero());
        let mut phi = crate::CVec6::from_element(zero);
        for i in (0..NDOF).rev() {
            let mut s = y[i];
            for j in (i + 1)..NDOF {
                s -= phi[j] * self.l[(j, i)];
            }
            phi[i] = s / self.l[(i, i)];
        }
        phi
    }
}

/// The twelve eigenvalues (1/s, unsorted) of (λ²·M + λ·C + A)·φ = 0 for any M (SPD), C and A:
/// a firmware-friendly entry point (no heap). For a machine at speed ω use C = G(ω) + D.
pub fn quadratic_eigenvalues<T: Real>(
    mass: &Mat6<T>,
    damping: &Mat6<T>,
    stiffness: &Mat6<T>,
) -> Result<[crate::Complex<T>; NSTATE]> {
    // C need be neither symmetric nor skew: keep it whole in the per-speed slot, at ω = 1.
    let zero = Mat6::zeros();
    let mut p = QuadraticPencil::new(mass, &zero, &zero, stiffness)?;
    let ct = reduce(&p.l, damping)?;
    p.gyroscopic_per_speed = ct;
    p.eigenvalues(T::one())
}

//! Steady-state unbalance response at constant drum speed (docs/theory.md, "Steady state"):
//!
//! (A − ω²·M + iω·(G(ω) + D))·X = F(ω),  q(t) = Re(X·e^{iωt})  (X in m and rad, 0-to-peak)
//!
//! G(ω) = ω·J_p·(E₅₃ − E₃₅), so iω·G(ω) = i·ω²·J_p·(E₅₃ − E₃₅): the dynamic stiffness is
//! Z(ω) = A + ω²·(−M + i·J_p·(E₅₃ − E₃₅)) + iω·D, and F(ω) = ω²·F₁ with F₁ = F/ω² fixed
//! ([`Machine::forcing_shape`]). Only scalar factors and the two gyroscopic entries change with
//! speed, which the batched kernel [`SteadyStateKernel`] exploits:
//!
//! - Z(ω) is complex *symmetric* except for the gyroscopic pair Z\[α,γ\] = s − g, Z\[γ,α\] = s + g
//!   with g = i·ω²·J_p. Ordering the unknowns (x, y, z, β, α, γ), a symmetric LDLᵀ elimination of
//!   the first four leaves a 2×2 block in (α, γ) whose off-diagonal entries get the *same* Schur
//!   correction, so the non-symmetry survives only as ±g there; the 2×2 is solved by Cramer's rule.
//!   That is about 90 complex multiply-adds per speed instead of about 110 for a general LU.
//! - The system is scaled by s = diag(M)^{-1/2} (mass-normalised units) so that pivot checks
//!   compare like with like.
//! - [`LANES`] speeds are solved together in structure-of-arrays form so the compiler vectorises
//!   across speeds. The elimination does not pivot; a lane whose pivot falls below
//!   [`PIVOT_THRESHOLD`] times the largest entry of its column is re-solved by the partially
//!   pivoted [`solve_complex6`], so accuracy is that of partial pivoting.
//!
//! Nothing here allocates.

use crate::assembly::{ALPHA, BETA, GAMMA};
use crate::error::{ErrorKind, Item, ModelError, Result};
use crate::model::Machine;
use crate::{c, Complex, CVec6, Mat6, Real, NDOF};

/// The speed-independent pieces of the steady-state problem, assembled once per machine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HarmonicSystem<T: Real> {
    /// M, kg·m² etc.
    pub mass: Mat6<T>,
    /// A, N/m etc.
    pub stiffness: Mat6<T>,
    /// D, N·s/m etc.
    pub damping: Mat6<T>,
    /// J_p, kg·m².
    pub polar_inertia: T,
    /// F(ω)/ω², kg·m.
    pub forcing_shape: CVec6<T>,
    /// About a static equilibrium (gravity, preload): G(ω)/ω in full (its small-angle entries
    /// beyond the α–γ pair break the kernel's structure) and the speed-independent forcing
    /// (the unbalances' weight moments, N·m). Such systems are solved by [`solve_complex6`].
    pub general: Option<(Mat6<T>, CVec6<T>)>,
}

impl<T: Real> HarmonicSystem<T> {
    /// Assembles M, A, D, J_p and F/ω² of a machine.
    pub fn new(machine: &Machine<T>) -> Self {
        HarmonicSystem {
            mass: machine.mass_matrix(),
            stiffness: machine.stiffness_matrix(),
            damping: machine.damping_matrix(),
            polar_inertia: machine.drum_polar_inertia,
            forcing_shape: machine.forcing_shape(),
            general: machine
                .equilibrium
                .as_ref()
                .map(|eq| (eq.gyroscopic_per_speed, machine.forcing_gravity())),
        }
    }

    /// Dynamic stiffness Z(ω) = A − ω²·M + iω·(G(ω) + D) as separate real and imaginary parts.
    // constant indices ALPHA, GAMMA < 6 on a 6×6 matrix; user data never chooses an index
    #[allow(clippy::indexing_slicing)]
    pub fn dynamic_stiffness(&self, omega: T) -> (Mat6<T>, Mat6<T>) {
        let w2 = omega * omega;
        let re = self.stiffness - self.mass * w2;
        if let Some((g1, _)) = &self.general {
            return (re, self.damping * omega + g1 * w2);
        }
        let mut im = self.damping * omega;
        // iω·G(ω): G[α,γ] = −J_p·ω, G[γ,α] = +J_p·ω
        im[(ALPHA, GAMMA)] -= self.polar_inertia * w2;
        im[(GAMMA, ALPHA)] += self.polar_inertia * w2;
        (re, im)
    }

    /// Steady-state amplitude X(ω) (m, rad; 0-to-peak) for the machine's own unbalances.
    ///
    /// At ω = 0 the forcing vanishes and X = 0 exactly (even when A is singular).
    pub fn response(&self, omega: T) -> Result<CVec6<T>> {
        if omega == T::zero() {
            return Ok(CVec6::from_element(Complex::new(T::zero(), T::zero())));
        }
        let mut f = self.forcing_shape * Complex::new(omega * omega, T::zero());
        if let Some((_, f_static)) = &self.general {
            f += f_static;
        }
        self.response_to(omega, &f)
    }

    /// Steady-state amplitude X for an arbitrary complex force amplitude F at speed ω.
    pub fn response_to(&self, omega: T, force: &CVec6<T>) -> Result<CVec6<T>> {
        let (re, im) = self.dynamic_stiffness(omega);
        solve_complex6(&re, &im, force).map_err(|e| ModelError { value: to_f64(omega), ..e })
    }
}

/// A pivot smaller than `SINGULAR_EPS_FACTOR · ε` times the matrix's largest entry (ε the machine
/// epsilon of `T`: about 1e-12 for f64) means the system is singular for practical purposes: an
/// undamped resonance hit (almost) exactly. The solution would carry no correct digits.
pub const SINGULAR_EPS_FACTOR: f64 = 4096.0;

/// Solves (R + i·I)·x = b for a 6×6 complex system by Gaussian elimination with partial pivoting.
///
/// Returns `Singular` when a pivot is below [`SINGULAR_EPS_FACTOR`]·ε relative to the matrix's
/// largest entry, and `NonFinite` when the matrix holds NaN or infinity.
// dense kernel: indices are loop counters and pivot rows < NDOF (column NDOF is the right-hand
// side) on a fixed [[_; NDOF + 1]; NDOF] array and 6×6 matrices; user data never chooses an index
#[allow(clippy::indexing_slicing)]
pub fn solve_complex6<T: Real>(re: &Mat6<T>, im: &Mat6<T>, b: &CVec6<T>) -> Result<CVec6<T>> {
    let mut a = [[Complex::new(T::zero(), T::zero()); NDOF + 1]; NDOF];
    let mut scale = T::zero();
    for (r, row) in a.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().take(NDOF).enumerate() {
            *v = Complex::new(re[(r, k)], im[(r, k)]);
            let n = v.norm_sqr();
            if n > scale {
                scale = n;
            }
        }
        row[NDOF] = b[r];
    }
    if !(scale.is_finite()) {
        return Err(ModelError::new(Item::Argument, "speeds", ErrorKind::NonFinite, f64::NAN));
    }
    let tol = scale.sqrt() * T::default_epsilon() * c::<T>(SINGULAR_EPS_FACTOR);
    for col in 0..NDOF {
        let mut piv = col;
        let mut best = a[col][col].norm_sqr();
        for (r, row) in a.iter().enumerate().skip(col + 1) {
            let n = row[col].norm_sqr();
            if n > best {
                best = n;
                piv = r;
            }
        }
        if !(best.sqrt() > tol) {
            return Err(ModelError::new(Item::Argument, "speeds", ErrorKind::Singular, f64::NAN));
        }
        a.swap(col, piv);
        let inv = Complex::new(T::one(), T::zero()) / a[col][col];
        let pivot_row = a[col];
        for row in a.iter_mut().skip(col + 1) {
            let factor = row[col] * inv;
            if factor.re == T::zero() && factor.im == T::zero() {
                continue;
            }
            for k in col..=NDOF {
                row[k] -= factor * pivot_row[k];
            }
        }
    }
    let mut x = CVec6::from_element(Complex::new(T::zero(), T::zero()));
    for r in (0..NDOF).rev() {
        let mut s = a[r][NDOF];
        for k in r + 1..NDOF {
            s -= a[r][k] * x[k];
        }
        x[r] = s / a[r][r];
    }
    for v in x.iter() {
        if !(v.re.is_finite() && v.im.is_finite()) {
            return Err(ModelError::new(Item::Argument, "speeds", ErrorKind::Singular, f64::NAN));
        }
    }
    Ok(x)
}

fn to_f64<T: Real>(v: T) -> f64 {
    v.to_subset().unwrap_or(f64::NAN)
}

/// Speeds solved together by [`SteadyStateKernel`] (structure of arrays across speeds): 4 on the
/// baseline x86-64 target (SSE2, two f64 per register; 4 measured as fast as 8 and faster than 2),
/// 8 when the build enables AVX2 (e.g. `-C target-cpu=x86-64-v3`: about 1.5× faster per speed).
/// The lane count does not change any result: every lane runs the same IEEE operations.
#[cfg(not(target_feature = "avx2"))]
pub const LANES: usize = 4;
/// Speeds solved together by [`SteadyStateKernel`] (AVX2 build: 8).
#[cfg(target_feature = "avx2")]
pub const LANES: usize = 8;

/// A lane whose pivot is below this fraction of its column's largest entry is re-solved with
/// partial pivoting (threshold pivoting: bounds the multipliers by 1/`PIVOT_THRESHOLD`).
pub const PIVOT_THRESHOLD: f64 = 0.1;

/// Kernel order of the coordinates: x, y, z, β, α, γ (the gyroscopic pair last).
const ORDER: [usize; NDOF] = [0, 1, 2, BETA, ALPHA, GAMMA];
/// Entries of a 6×6 lower triangle.
const NTRI: usize = 21;
/// Kernel positions of α and γ.
const KA: usize = 4;
const KG: usize = 5;

/// Index of (i, j), i ≥ j, in a packed lower triangle.
#[inline(always)]
const fn tri(i: usize, j: usize) -> usize {
    i * (i + 1) / 2 + j
}

/// The batched steady-state solver of one machine: everything that does not depend on ω,
/// scaled and reordered once.
///
/// With s = diag(M)^{-1/2} (in kernel order) the kernel solves Ẑ(ω)·Y = s∘F(ω), Ẑ = s·Z·s, and
/// returns X = s∘Y in the original order q = [x, y, z, α, β, γ] (m, rad; 0-to-peak amplitudes).
#[derive(Clone, Copy, Debug)]
pub struct SteadyStateKernel<T: Real> {
    a: [T; NTRI],
    m: [T; NTRI],
    d: [T; NTRI],
    /// J_p·s_α·s_γ.
    jp: T,
    f_re: [T; NDOF],
    f_im: [T; NDOF],
    s: [T; NDOF],
    /// Largest |Ẑ| entry is bounded by max|â| + ω²·max|m̂| + ω·max|d̂| + ω²·ĵp: used for the
    /// singularity threshold of the pivots.
    amax: T,
    mmax: T,
    dmax: T,
    tau2: T,
    tiny: T,
    system: HarmonicSystem<T>,
}

impl<T: Real> SteadyStateKernel<T> {
    /// Prepares the kernel for a machine and its own unbalances.
    pub fn new(machine: &Machine<T>) -> Self {
        Self::from_system(HarmonicSystem::new(machine))
    }

    /// Prepares the kernel for an assembled system (M must have a positive diagonal, as every
    /// validated machine's has).
    // indices are loop counters < NDOF, entries of ORDER (< NDOF) and tri(i, j) < NTRI for
    // j ≤ i < NDOF, on fixed-size arrays and 6×6 matrices; user data never chooses an index
    #[allow(clippy::indexing_slicing)]
    pub fn from_system(system: HarmonicSystem<T>) -> Self {
        let z = T::zero();
        let mut s = [T::one(); NDOF];
        for (k, &q) in ORDER.iter().enumerate() {
            let mii = system.mass[(q, q)];
            s[k] = if mii > z { T::one() / mii.sqrt() } else { T::one() };
        }
        let mut a = [z; NTRI];
        let mut m = [z; NTRI];
        let mut d = [z; NTRI];
        let (mut amax, mut mmax, mut dmax) = (z, z, z);
        for i in 0..NDOF {
            for j in 0..=i {
                let (qi, qj) = (ORDER[i], ORDER[j]);
                let sij = s[i] * s[j];
                let t = tri(i, j);
                a[t] = system.stiffness[(qi, qj)] * sij;
                m[t] = system.mass[(qi, qj)] * sij;
                d[t] = system.damping[(qi, qj)] * sij;
                amax = amax.max(a[t].abs());
                mmax = mmax.max(m[t].abs());
                dmax = dmax.max(d[t].abs());
            }
        }
        let mut f_re = [z; NDOF];
        let mut f_im = [z; NDOF];
        for (k, &q) in ORDER.iter().enumerate() {
            f_re[k] = system.forcing_shape[q].re * s[k];
            f_im[k] = system.forcing_shape[q].im * s[k];
        }
        let tau = c::<T>(PIVOT_THRESHOLD);
        SteadyStateKernel {
            a,
            m,
            d,
            jp: system.polar_inertia * s[KA] * s[KG],
            f_re,
            f_im,
            s,
            amax,
            mmax,
            dmax,
            tau2: tau * tau,
            tiny: T::default_epsilon() * c::<T>(SINGULAR_EPS_FACTOR),
            system,
        }
    }

    /// The same machine with another forcing shape F/ω² (kg·m, kg·m²), e.g. a custom unbalance set.
    // i < NDOF from enumerating ORDER, q an entry of ORDER (< NDOF), on fixed 6-sized arrays
    #[allow(clippy::indexing_slicing)]
    pub fn with_forcing_shape(&self, shape: &CVec6<T>) -> Self {
        let mut k = *self;
        k.system.forcing_shape = *shape;
        for (i, &q) in ORDER.iter().enumerate() {
            k.f_re[i] = shape[q].re * k.s[i];
            k.f_im[i] = shape[q].im * k.s[i];
        }
        k
    }

    /// The assembled system the kernel was built from.
    pub fn system(&self) -> &HarmonicSystem<T> {
        &self.system
    }

    /// Solves `L` speeds at once. Writes X (original order) to `out` and returns, per lane,
    /// whether the unpivoted elimination must be replaced by the pivoted solve.
    // hot kernel (LDLᵀ across lanes): indices are loop counters l < L, k, i, j < NDOF, constants
    // KA, KG < NDOF and tri(i, j) < NTRI for j ≤ i < NDOF, all on fixed-size arrays; user data
    // never chooses an index (speeds only fill the lanes of `w`)
    #[allow(clippy::indexing_slicing)]
    #[inline(always)]
    fn solve_lanes<const L: usize>(&self, w: &[T; L], out: &mut [CVec6<T>; L]) -> [bool; L] {
        const { assert!(L > 0) };
        let z = T::zero();
        let mut w2 = [z; L];
        for l in 0..L {
            w2[l] = w[l] * w[l];
        }
        // Ẑ = â − ω²·m̂ + iω·d̂ (symmetric part, packed lower triangle)
        let mut zr = [[z; L]; NTRI];
        let mut zi = [[z; L]; NTRI];
        for t in 0..NTRI {
            for l in 0..L {
                zr[t][l] = self.a[t] - w2[l] * self.m[t];
                zi[t][l] = w[l] * self.d[t];
            }
        }
        let mut br = [[z; L]; NDOF];
        let mut bi = [[z; L]; NDOF];
        for k in 0..NDOF {
            for l in 0..L {
                br[k][l] = self.f_re[k] * w2[l];
                bi[k][l] = self.f_im[k] * w2[l];
            }
        }
        // Scale of |Ẑ| per lane for the singularity test.
        let mut bad = [false; L];
        let mut tol2 = [z; L];
        let mut sc2 = [z; L];
        for l in 0..L {
            let sc = self.amax + w2[l] * (self.mmax + self.jp.abs()) + w[l] * self.dmax;
            let t = sc * self.tiny;
            tol2[l] = t * t;
            sc2[l] = sc * sc;
        }
        let mut inv_r = [[z; L]; 4];
        let mut inv_i = [[z; L]; 4];
        for k in 0..4 {
            let p = tri(k, k);
            let mut colmax = [z; L];
            for i in k + 1..NDOF {
                let t = tri(i, k);
                for l in 0..L {
                    let n = zr[t][l] * zr[t][l] + zi[t][l] * zi[t][l];
                    colmax[l] = if n > colmax[l] { n } else { colmax[l] };
                }
            }
            for l in 0..L {
                let (pr, pi) = (zr[p][l], zi[p][l]);
                let n = pr * pr + pi * pi;
                bad[l] |= !(n >= self.tau2 * colmax[l] && n > tol2[l]);
                let rn = T::one() / n;
                inv_r[k][l] = pr * rn;
                inv_i[k][l] = -pi * rn;
            }
            for i in k + 1..NDOF {
                let tik = tri(i, k);
                // l_ik = Ẑ[i,k] / Ẑ[k,k]
                let mut lr = [z; L];
                let mut li = [z; L];
                for l in 0..L {
                    lr[l] = zr[tik][l] * inv_r[k][l] - zi[tik][l] * inv_i[k][l];
                    li[l] = zr[tik][l] * inv_i[k][l] + zi[tik][l] * inv_r[k][l];
                }
                for j in k + 1..=i {
                    let tij = tri(i, j);
                    let tjk = tri(j, k);
                    for l in 0..L {
                        let (ur, ui) = (zr[tjk][l], zi[tjk][l]);
                        zr[tij][l] -= lr[l] * ur - li[l] * ui;
                        zi[tij][l] -= lr[l] * ui + li[l] * ur;
                    }
                }
                for l in 0..L {
                    let (ur, ui) = (br[k][l], bi[k][l]);
                    br[i][l] -= lr[l] * ur - li[l] * ui;
                    bi[i][l] -= lr[l] * ui + li[l] * ur;
                }
            }
        }
        // Trailing (α, γ) block: [[a, s − g], [s + g, b]], g = i·ω²·ĵp.
        let (ta, tg, ts) = (tri(KA, KA), tri(KG, KG), tri(KG, KA));
        let mut yr = [[z; L]; NDOF];
        let mut yi = [[z; L]; NDOF];
        for l in 0..L {
            let (ar, ai) = (zr[ta][l], zi[ta][l]);
            let (cr, ci) = (zr[tg][l], zi[tg][l]);
            let (sr, si) = (zr[ts][l], zi[ts][l]);
            let g = w2[l] * self.jp;
            // det = a·b − (s − iG)(s + iG) = a·b − s² − G²,  G = ω²·ĵp
            let abr = ar * cr - ai * ci;
            let abi = ar * ci + ai * cr;
            let s2r = sr * sr - si * si + g * g;
            let s2i = (sr + sr) * si;
            let dr = abr - s2r;
            let di = abi - s2i;
            let dn = dr * dr + di * di;
            let big = (abr * abr + abi * abi).max(s2r * s2r + s2i * s2i);
            bad[l] |= !(dn >= self.tau2 * big && dn > tol2[l] * sc2[l]);
            let rn = T::one() / dn;
            let (idr, idi) = (dr * rn, -di * rn);
            let (b4r, b4i) = (br[KA][l], bi[KA][l]);
            let (b5r, b5i) = (br[KG][l], bi[KG][l]);
            // x_α = (b·b4 − (s − iG)·b5)/det,  x_γ = (a·b5 − (s + iG)·b4)/det
            let (smgr, smgi) = (sr, si - g);
            let (spgr, spgi) = (sr, si + g);
            let nar = (cr * b4r - ci * b4i) - (smgr * b5r - smgi * b5i);
            let nai = (cr * b4i + ci * b4r) - (smgr * b5i + smgi * b5r);
            let ngr = (ar * b5r - ai * b5i) - (spgr * b4r - spgi * b4i);
            let ngi = (ar * b5i + ai * b5r) - (spgr * b4i + spgi * b4r);
            yr[KA][l] = nar * idr - nai * idi;
            yi[KA][l] = nar * idi + nai * idr;
            yr[KG][l] = ngr * idr - ngi * idi;
            yi[KG][l] = ngr * idi + ngi * idr;
        }
        // Back substitution through Dᵀ-scaled Lᵀ: y_k = (b_k − Σ_{j>k} Ẑ[j,k]·y_j) / Ẑ[k,k].
        for k in (0..4).rev() {
            let mut sr = br[k];
            let mut si = bi[k];
            for j in k + 1..NDOF {
                let t = tri(j, k);
                for l in 0..L {
                    let (ur, ui) = (zr[t][l], zi[t][l]);
                    sr[l] -= ur * yr[j][l] - ui * yi[j][l];
                    si[l] -= ur * yi[j][l] + ui * yr[j][l];
                }
            }
            for l in 0..L {
                yr[k][l] = sr[l] * inv_r[k][l] - si[l] * inv_i[k][l];
                yi[k][l] = sr[l] * inv_i[k][l] + si[l] * inv_r[k][l];
            }
        }
        for (l, o) in out.iter_mut().enumerate() {
            for (k, &q) in ORDER.iter().enumerate() {
                o[q] = Complex::new(yr[k][l] * self.s[k], yi[k][l] * self.s[k]);
            }
            for v in o.iter() {
                bad[l] |= !(v.re.is_finite() && v.im.is_finite());
            }
        }
        bad
    }

    /// Steady-state amplitudes at every speed, in order: calls `sink(index, ω, &X)` with X in the
    /// original order q = [x, y, z, α, β, γ] (m, rad; 0-to-peak). No allocation.
    ///
    /// Speeds must be finite, ≥ 0 and ≤ [`crate::error::MAX_SPEED`] (`speeds`: NonFinite / Negative / SpeedTooLarge). At ω = 0, X = 0. A speed at
    /// which Z(ω) is singular (an undamped resonance hit exactly) is an error of kind `Singular`
    /// whose value is that speed (rad/s). `sink` may stop the loop by returning an error.
    #[inline(always)]
    pub fn for_each<F>(&self, speeds: &[T], sink: F) -> Result<()>
    where
        F: FnMut(usize, T, &CVec6<T>) -> Result<()>,
    {
        self.for_each_lanes::<LANES, F>(speeds, sink)
    }

    /// [`SteadyStateKernel::for_each`] with `L` speeds per batch (any `L` gives the same results,
    /// bit for bit; a caller compiled for wider SIMD registers may pick a larger `L`).
    #[inline(always)]
    pub fn for_each_lanes<const L: usize, F>(&self, speeds: &[T], mut sink: F) -> Result<()>
    where
        F: FnMut(usize, T, &CVec6<T>) -> Result<()>,
    {
        let zero6 = CVec6::from_element(Complex::new(T::zero(), T::zero()));
        let mut out = [zero6; L];
        let mut w = [T::zero(); L];
        for (chunk_index, chunk) in speeds.chunks(L).enumerate() {
            let last = chunk.len().saturating_sub(1);
            for (l, wl) in w.iter_mut().enumerate() {
                let v = chunk.get(l.min(last)).copied().unwrap_or(T::zero());
                if !v.is_finite() {
                    return Err(ModelError::new(Item::Argument, "speeds", ErrorKind::NonFinite, to_f64(v)));
                }
                if v < T::zero() {
                    return Err(ModelError::new(Item::Argument, "speeds", ErrorKind::Negative, to_f64(v)));
                }
                if to_f64(v) > crate::error::MAX_SPEED {
                    return Err(ModelError::new(Item::Argument, "speeds", ErrorKind::SpeedTooLarge, to_f64(v)));
                }
                *wl = v;
            }
            let bad = if self.system.general.is_some() { [true; L] } else { self.solve_lanes::<L>(&w, &mut out) };
            for (l, ((&omega, &bad_l), out_l)) in chunk.iter().zip(bad.iter()).zip(out.iter()).enumerate() {
                let x = if omega == T::zero() {
                    zero6
                } else if bad_l {
                    self.system.response(omega)?
                } else {
                    *out_l
                };
                sink(chunk_index * L + l, omega, &x)?;
            }
        }
        Ok(())
    }

    /// Steady-state amplitudes X at `speeds` into `out` (same length; extra entries untouched).
    #[inline(always)]
    pub fn solve_into(&self, speeds: &[T], out: &mut [CVec6<T>]) -> Result<()> {
        self.solve_into_lanes::<LANES>(speeds, out)
    }

    /// [`SteadyStateKernel::solve_into`] with `L` speeds per batch (same results for any `L`).
    #[inline(always)]
    pub fn solve_into_lanes<const L: usize>(&self, speeds: &[T], out: &mut [CVec6<T>]) -> Result<()> {
        self.for_each_lanes::<L, _>(speeds, |i, _, x| {
            if let Some(o) = out.get_mut(i) {
                *o = *x;
            }
            Ok(())
        })
    }

    /// [`SteadyStateKernel::solve_into_lanes`] into a flat buffer: X at speed i goes to
    /// `out[6i..6i + 6]` (row-major (k, 6), the layout of a NumPy array), so a caller can write
    /// straight into the array it returns. Same values, bit for bit; entries past 6·len untouched.
    #[inline(always)]
    pub fn solve_into_flat_lanes<const L: usize>(&self, speeds: &[T], out: &mut [Complex<T>]) -> Result<()> {
        let mut rows = out.chunks_exact_mut(NDOF);
        self.for_each_lanes::<L, _>(speeds, |_, _, x| {
            if let Some(o) = rows.next() {
                o.copy_from_slice(x.as_slice());
            }
            Ok(())
        })
    }

    /// How many of `speeds` the unpivoted elimination hands over to the pivoted solve (a
    /// diagnostic for tests and benchmarks; 0 is the fast case).
    pub fn fallback_count(&self, speeds: &[T]) -> usize {
        let zero6 = CVec6::from_element(Complex::new(T::zero(), T::zero()));
        let mut out = [zero6; LANES];
        let mut count = 0;
        for chunk in speeds.chunks(LANES) {
            let mut w = [T::zero(); LANES];
            for (l, v) in w.iter_mut().enumerate() {
                *v = chunk.get(l).copied().unwrap_or(T::one());
            }
            let bad = self.solve_lanes::<LANES>(&w, &mut out);
            count += bad.iter().zip(chunk).filter(|(b, w)| **b && **w != T::zero()).count();
        }
        count
    }

    /// Steady-state amplitude X at one speed (the batched path with one lane used).
    pub fn response(&self, omega: T) -> Result<CVec6<T>> {
        let mut x = CVec6::from_element(Complex::new(T::zero(), T::zero()));
        self.for_each(&[omega], |_, _, v| {
            x = *v;
            Ok(())
        })?;
        Ok(x)
    }
}

//! The Campbell diagram: modes over a speed grid, warm-started eigen-solves, MAC tracking of the
//! branches and the critical speeds where a branch meets an excitation line.

use super::*;
use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::speeds::SpeedGrid;
use crate::machine::Machine;
use num_complex::Complex64;
use rayon::prelude::*;
use tubdrum_core::{CVec6, Mat6, NDOF};


/// Options of [`campbell`] and [`ModalSystem::campbell`].
#[derive(Clone, Debug)]
pub struct CampbellOptions<'a> {
    /// Excitation orders k of the lines f = k·ω/2π whose crossings are critical speeds (default \[1\]).
    pub harmonics: Vec<f64>,
    /// Eigen solver.
    pub solver: Solver,
    /// Cancellation and progress (checked before every speed's eigen-solve and every
    /// critical-speed refinement; progress counts speeds). Default: [`Cancel::NEVER`].
    pub cancel: Cancel<'a>,
}

impl Default for CampbellOptions<'_> {
    fn default() -> Self {
        CampbellOptions { harmonics: vec![1.0], solver: Solver::Schur, cancel: Cancel::NEVER }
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

pub(super) fn nan_c() -> Complex64 {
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
pub(super) fn above(a: f64, b: f64) -> bool {
    a > b
}

/// Lagrange extrapolation of eigenvalue sets known at speeds `w` (1 to 3, ascending) to speed `x`.
pub(super) fn extrapolate(w: &[f64], l: &[[Complex64; NDOF]], x: f64) -> [Complex64; NDOF] {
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

/// A reference shape for tracking with its M·φ and φᴴ·M·φ precomputed, so a MAC is one dot product.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tracked {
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
pub(super) fn assign(refs: &[Option<Tracked>; NDOF], modes: &[Tracked]) -> ([usize; NDOF], [f64; NDOF]) {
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
/// tracked branch to [`CRITICAL_SPEED_RTOL`]. Stops with [`Error::Interrupted`] when
/// `options.cancel` is set. For many diagrams of one machine, prepare the [`ModalSystem`] once and
/// call [`ModalSystem::campbell`].
pub fn campbell(machine: &Machine, speeds: &[f64], options: &CampbellOptions<'_>) -> Result<Campbell> {
    SpeedGrid::new("speeds", speeds)?;
    let sys = ModalSystem::new(machine)?;
    sys.campbell(speeds, options)
}

impl ModalSystem {
    /// The Campbell diagram of this prepared system (see [`campbell`]).
    pub fn campbell(&self, speeds: &[f64], options: &CampbellOptions<'_>) -> Result<Campbell> {
        campbell_of_system(self, speeds, options)
    }
}

fn campbell_of_system(sys: &ModalSystem, speeds: &[f64], options: &CampbellOptions<'_>) -> Result<Campbell> {
    for (i, h) in options.harmonics.iter().enumerate() {
        if !(h.is_finite() && *h > 0.0) {
            return Err(Error::argument(format!("harmonics[{i}]"), format!("must be a finite number > 0 (got {h:?})")));
        }
    }
    let cancel = options.cancel;
    SpeedGrid::new("speeds", speeds)?;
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


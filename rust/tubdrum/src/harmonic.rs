//! Steady-state unbalance response over many speeds (docs/theory.md, "Steady state").
//!
//! (A − ω²·M + iω·(G(ω) + D))·X = F(ω),  q(t) = Re(X·e^{iωt}): X in m and rad, 0-to-peak.
//!
//! - at a tub point r: T(r)·X = u + ψ × r  (m);
//! - support force of spring i: Kᵢ·T(rᵢ)·X, of damper i: iω·Hᵢ·T(rᵢ)·X (N), the force the element
//!   transmits to the cabinet; the totals are ΣFᵢ (N) and the moment Σ rᵢ × Fᵢ about O (N·m).
//!
//! One call solves every speed: the speeds are split into chunks solved in parallel by the caller
//! and the rayon pool ([`crate::parallel::map_chunks`]), each by the batched core kernel
//! [`tubdrum_core::harmonic::SteadyStateKernel`], with no allocation
//! inside the loop over speeds.

use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::machine::Machine;
use rayon::prelude::*;
use tubdrum_core::harmonic::SteadyStateKernel;
use tubdrum_core::model::UnbalanceSpec;
use tubdrum_core::{Complex, CVec3, CVec6, ErrorKind, ModelError, Vec3};

/// Speeds per parallel task.
pub const SPEED_CHUNK: usize = 1024;

/// Checks a speed array (the [`Speeds`](crate::speeds::Speeds) contract: non-empty, each finite,
/// ≥ 0 and ≤ MAX_SPEED rad/s, any order). `name` is the argument's name.
pub fn check_speeds(name: &str, speeds: &[f64]) -> Result<()> {
    crate::speeds::Speeds::new(name, speeds).map(|_| ())
}

/// Turns a core error from the steady-state solve into the host error: a singular system is a
/// numerical failure that names the speed.
pub fn solve_error(e: ModelError) -> Error {
    match e.kind {
        ErrorKind::Singular => Error::Numerical(format!(
            "the steady-state system is singular at speed {} rad/s ({:.6} rpm): an undamped resonance \
             is hit exactly, so the amplitude is unbounded; add damping or avoid that speed",
            e.value,
            e.value * 30.0 / std::f64::consts::PI
        )),
        _ => Error::from_model(e),
    }
}

pub use crate::simd::{with_best_simd, LanesOp};

/// Solves X(ω) at every speed with the kernel, in parallel over chunks of speeds.
///
/// Deterministic: each speed's result depends only on that speed. The first failing speed (in
/// order) decides the error.
pub fn solve_speeds(kernel: &SteadyStateKernel<f64>, speeds: &[f64]) -> Result<Vec<CVec6<f64>>> {
    solve_speeds_with(kernel, speeds, Cancel::NEVER)
}

/// [`solve_speeds`] that stops with [`Error::Interrupted`] when `cancel` is set (checked before
/// every chunk of [`SPEED_CHUNK`] speeds).
pub fn solve_speeds_with(kernel: &SteadyStateKernel<f64>, speeds: &[f64], cancel: Cancel<'_>) -> Result<Vec<CVec6<f64>>> {
    let zero = CVec6::from_element(Complex::new(0.0, 0.0));
    let mut out = vec![zero; speeds.len()];
    let chunks: Vec<_> = speeds.chunks(SPEED_CHUNK).zip(out.chunks_mut(SPEED_CHUNK)).collect();
    let results = crate::parallel::map_chunks(chunks, |(w, o): (&[f64], &mut [CVec6<f64>])| {
        cancel.check()?;
        struct Solve<'a>(&'a SteadyStateKernel<f64>, &'a [f64], &'a mut [CVec6<f64>]);
        impl LanesOp for Solve<'_> {
            type Output = std::result::Result<(), ModelError>;
            #[inline(always)]
            fn run<const L: usize>(self) -> Self::Output {
                self.0.solve_into_lanes::<L>(self.1, self.2)
            }
        }
        with_best_simd(Solve(kernel, w, o)).map_err(solve_error)
    });
    for r in results {
        r?;
    }
    Ok(out)
}

/// [`solve_speeds_with`] into a flat buffer of `6·speeds.len()` complex values (row-major (k, 6),
/// q = [x, y, z, α, β, γ] per speed): the binding passes the NumPy array it returns, so the
/// result is written once, in place. Same values as [`solve_speeds_with`], bit for bit.
pub fn solve_speeds_flat_with(kernel: &SteadyStateKernel<f64>, speeds: &[f64], out: &mut [Complex<f64>], cancel: Cancel<'_>) -> Result<()> {
    if out.len() != 6 * speeds.len() {
        return Err(Error::Numerical(format!(
            "internal error: an output buffer of {} values for {} speeds (need 6 per speed)",
            out.len(),
            speeds.len()
        )));
    }
    let chunk = |(w, o): (&[f64], &mut [Complex<f64>])| -> Result<()> {
        cancel.check()?;
        struct Solve<'a>(&'a SteadyStateKernel<f64>, &'a [f64], &'a mut [Complex<f64>]);
        impl LanesOp for Solve<'_> {
            type Output = std::result::Result<(), ModelError>;
            #[inline(always)]
            fn run<const L: usize>(self) -> Self::Output {
                self.0.solve_into_flat_lanes::<L>(self.1, self.2)
            }
        }
        with_best_simd(Solve(kernel, w, o)).map_err(solve_error)
    };
    let chunks: Vec<_> = speeds.chunks(SPEED_CHUNK).zip(out.chunks_mut(6 * SPEED_CHUNK)).collect();
    for r in crate::parallel::map_chunks(chunks, chunk) {
        r?;
    }
    Ok(())
}

/// The steady-state amplitudes of `machine` (its unbalances, or `unbalances` in their place) at
/// `speeds`, written into `out` (6 complex values per speed, row-major): what
/// [`unbalance_response_with`] computes as `.q`, without building the response.
pub fn unbalance_response_into(
    machine: &Machine,
    speeds: &[f64],
    unbalances: Option<&[UnbalanceSpec]>,
    out: &mut [Complex<f64>],
    cancel: Cancel<'_>,
) -> Result<()> {
    check_speeds("speeds", speeds)?;
    let kernel = match unbalances {
        Some(u) => SteadyStateKernel::new(&model_with_unbalances(machine, u)?),
        None => SteadyStateKernel::new(&machine.model),
    };
    solve_speeds_flat_with(&kernel, speeds, out, cancel)
}

/// The core model of `machine` with its unbalances replaced by `unbalances` (static: one entry in
/// the drum's plane; couple: two entries 180° apart in different planes; dynamic: any set).
/// Errors name `unbalances[i].field`.
pub fn model_with_unbalances(machine: &Machine, unbalances: &[UnbalanceSpec]) -> Result<tubdrum_core::Machine<f64>> {
    let mut sc = machine.scenario.clone();
    sc.unbalances = unbalances.to_vec();
    sc.build_model::<f64>().map_err(|e| match e {
        Error::Scenario { path, message } if path.starts_with("unbalance[") => {
            Error::argument(path.replacen("unbalance[", "unbalances[", 1), message)
        }
        other => other,
    })
}

/// The steady-state response of one machine over a set of speeds.
#[derive(Clone, Debug)]
pub struct UnbalanceResponse {
    /// ω, rad/s.
    pub speeds: Vec<f64>,
    /// X(ω) per speed, q = [x, y, z, α, β, γ] (m, rad; complex 0-to-peak amplitudes).
    pub q: Vec<CVec6<f64>>,
    /// The model solved (with the unbalances used).
    pub model: tubdrum_core::Machine<f64>,
}

/// T(r)·X = u + ψ × r: the complex amplitude of tub point r (m).
#[inline]
pub fn point_amplitude(x: &CVec6<f64>, r: &Vec3<f64>) -> CVec3<f64> {
    let (u, v, w) = (x[0], x[1], x[2]);
    let (a, b, g) = (x[3], x[4], x[5]);
    CVec3::new(u + b * r.z - g * r.y, v + g * r.x - a * r.z, w + a * r.y - b * r.x)
}

/// The linear output map of one tub point: T(r)·X = u + ψ × r in the paper's model, and about a
/// static equilibrium J·X with J = ∂p/∂q there (the exact point position's derivative). Every
/// linear result's point amplitude goes through this one map.
#[derive(Clone, Copy, Debug)]
pub struct PointMap {
    r: Vec3<f64>,
    map: Option<nalgebra::Matrix3x6<f64>>,
}

impl PointMap {
    /// The map of tub point `r` (m) in `model`'s linearisation.
    pub fn new(model: &tubdrum_core::Machine<f64>, r: Vec3<f64>) -> Self {
        PointMap { r, map: model.equilibrium.as_ref().map(|_| model.point_map(&r)) }
    }

    /// The point's complex amplitude (m) from the coordinates' X.
    #[inline]
    pub fn amplitude(&self, x: &CVec6<f64>) -> CVec3<f64> {
        match &self.map {
            Some(j) => mapped_amplitude(x, j),
            None => point_amplitude(x, &self.r),
        }
    }
}

/// The amplitude J·X of a point whose map from q is J (3×6: T(r), or ∂p/∂q at a static equilibrium).
pub fn mapped_amplitude(x: &CVec6<f64>, map: &nalgebra::Matrix3x6<f64>) -> CVec3<f64> {
    let zero = Complex::new(0.0, 0.0);
    let mut u = CVec3::new(zero, zero, zero);
    for (ur, row) in u.iter_mut().zip(map.row_iter()) {
        for (xk, jk) in x.iter().zip(row.iter()) {
            *ur += *xk * *jk;
        }
    }
    u
}

impl UnbalanceResponse {
    /// Complex amplitude of tub point r (m) at every speed.
    pub fn at(&self, r: [f64; 3]) -> Vec<CVec3<f64>> {
        let map = PointMap::new(&self.model, Vec3::new(r[0], r[1], r[2]));
        self.q.iter().map(|x| map.amplitude(x)).collect()
    }

    /// Support-force amplitudes, speed-major: entry `k·n + i` is element i (springs first, then
    /// dampers, file order) at speed k. Spring: Kᵢ·T(rᵢ)·X; damper: iω·Hᵢ·T(rᵢ)·X (N).
    pub fn support_forces(&self) -> Vec<CVec3<f64>> {
        let s = self.supports();
        s.forces.chunks_exact(3).map(|c| CVec3::new(c[0], c[1], c[2])).collect()
    }

    /// Total force ΣFᵢ (N) and moment Σ rᵢ × Fᵢ about O (N·m) transmitted to the cabinet, per speed.
    pub fn transmitted(&self) -> (Vec<CVec3<f64>>, Vec<CVec3<f64>>) {
        let s = self.supports();
        let v = |a: &[Complex<f64>]| a.chunks_exact(3).map(|c| CVec3::new(c[0], c[1], c[2])).collect();
        (v(&s.total_force), v(&s.total_moment))
    }

    /// Every support force and the totals in one pass (parallel over speeds), as flat arrays.
    pub fn supports(&self) -> SupportAmplitudes {
        let linearised = self.model.equilibrium.is_some();
        type Support = (bool, Vec3<f64>, tubdrum_core::Mat3<f64>, nalgebra::Matrix3x6<f64>, tubdrum_core::Mat3<f64>);
        let stuck = self.model.friction_state == tubdrum_core::describing::FrictionState::Stuck;
        let elems: Vec<Support> = self
            .model
            .supports()
            .map(|(kind, e)| {
                // a stuck friction damper's mount also transmits k_m·ê·êᵀ·T·X
                let km = match (stuck, e.friction.and_then(|f| f.mount_stiffness)) {
                    (true, Some(k)) => {
                        let n = self.model.damper_axis(e);
                        n * n.transpose() * k
                    }
                    _ => tubdrum_core::Mat3::zeros(),
                };
                (matches!(kind, tubdrum_core::element::ElementKind::Damper), e.attach, e.tensor, e.transfer, km)
            })
            .collect();
        let n = elems.len();
        let k = self.q.len();
        let zero = Complex::new(0.0, 0.0);
        let mut forces = vec![zero; k * n * 3];
        let mut tf = vec![zero; k * 3];
        let mut tm = vec![zero; k * 3];
        let chunk = SPEED_CHUNK;
        self.q
            .par_chunks(chunk)
            .zip(self.speeds.par_chunks(chunk))
            .zip(forces.par_chunks_mut((chunk * n * 3).max(1)))
            .zip(tf.par_chunks_mut(chunk * 3).zip(tm.par_chunks_mut(chunk * 3)))
            .for_each(|(((q, w), f), (tf, tm))| {
                for (s, (x, &omega)) in q.iter().zip(w).enumerate() {
                    let (mut sf, mut sm) = ([zero; 3], [zero; 3]);
                    for (i, (is_damper, r, t, map, km)) in elems.iter().enumerate() {
                        let u = if linearised { mapped_amplitude(x, map) } else { point_amplitude(x, r) };
                        let factor = if *is_damper { Complex::new(0.0, omega) } else { Complex::new(1.0, 0.0) };
                        let mut fi = [zero; 3];
                        for (a, o) in fi.iter_mut().enumerate() {
                            *o = (u[0] * t[(a, 0)] + u[1] * t[(a, 1)] + u[2] * t[(a, 2)]) * factor
                                + (u[0] * km[(a, 0)] + u[1] * km[(a, 1)] + u[2] * km[(a, 2)]);
                        }
                        if let Some(dst) = f.get_mut((s * n + i) * 3..(s * n + i) * 3 + 3) {
                            dst.copy_from_slice(&fi);
                        }
                        for a in 0..3 {
                            sf[a] += fi[a];
                        }
                        // r × F with real r
                        sm[0] += fi[2] * r.y - fi[1] * r.z;
                        sm[1] += fi[0] * r.z - fi[2] * r.x;
                        sm[2] += fi[1] * r.x - fi[0] * r.y;
                    }
                    if let (Some(a), Some(b)) = (tf.get_mut(s * 3..s * 3 + 3), tm.get_mut(s * 3..s * 3 + 3)) {
                        a.copy_from_slice(&sf);
                        b.copy_from_slice(&sm);
                    }
                }
            });
        SupportAmplitudes { n, forces, total_force: tf, total_moment: tm }
    }
}

/// Support forces of a response as flat arrays (speed-major), N and N·m.
#[derive(Clone, Debug)]
pub struct SupportAmplitudes {
    /// Number of support elements (springs, then dampers).
    pub n: usize,
    /// k × n × 3 complex force amplitudes, N.
    pub forces: Vec<Complex<f64>>,
    /// k × 3: ΣFᵢ, N.
    pub total_force: Vec<Complex<f64>>,
    /// k × 3: Σ rᵢ × Fᵢ about O, N·m.
    pub total_moment: Vec<Complex<f64>>,
}

/// The steady-state unbalance response of `machine` at `speeds` (rad/s, finite, ≥ 0), for its own
/// unbalances or, when given, for `unbalances` instead.
pub fn unbalance_response(
    machine: &Machine,
    speeds: &[f64],
    unbalances: Option<&[UnbalanceSpec]>,
) -> Result<UnbalanceResponse> {
    unbalance_response_with(machine, speeds, unbalances, Cancel::NEVER)
}

/// [`unbalance_response`] with cancellation (see [`solve_speeds_with`]).
pub fn unbalance_response_with(
    machine: &Machine,
    speeds: &[f64],
    unbalances: Option<&[UnbalanceSpec]>,
    cancel: Cancel<'_>,
) -> Result<UnbalanceResponse> {
    check_speeds("speeds", speeds)?;
    let model = match unbalances {
        Some(u) => model_with_unbalances(machine, u)?,
        None => machine.model,
    };
    let kernel = SteadyStateKernel::new(&model);
    let q = solve_speeds_with(&kernel, speeds, cancel)?;
    Ok(UnbalanceResponse { speeds: speeds.to_vec(), q, model })
}

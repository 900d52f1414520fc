//! The harmonic-balance response of a machine along its path (points, support forces, elongations),
//! the friction-state views of a machine, and batches of variants.

use super::*;
use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::harmonic::{PointMap, UnbalanceResponse};

use tubdrum_core::describing::Jenkins;

use tubdrum_core::{Complex, CVec3, CVec6, Vec3};

/// A harmonic-balance response: the path and everything given at its points.
#[derive(Clone, Debug)]
pub struct HbResponse {
    /// The continued path.
    pub path: Path,
    /// The linear model (sliders removed) the balance was built on.
    pub model: tubdrum_core::Machine<f64>,
    /// The friction dampers.
    pub friction: Vec<FrictionElement>,
}

impl HbResponse {
    /// ω of every path point, rad/s (may turn back at folds).
    pub fn path_speeds(&self) -> Vec<f64> {
        self.path.points.iter().map(|p| p.speed).collect()
    }

    /// X of every path point.
    pub fn q(&self) -> Vec<CVec6<f64>> {
        self.path.points.iter().map(|p| p.q).collect()
    }

    /// Complex amplitude of tub point r (m) at every path point.
    pub fn at(&self, r: [f64; 3]) -> Vec<CVec3<f64>> {
        let map = PointMap::new(&self.model, Vec3::new(r[0], r[1], r[2]));
        self.path.points.iter().map(|p| map.amplitude(&p.q)).collect()
    }

    /// Each friction damper's elongation amplitude |a_j| (m) per path point, point-major.
    pub fn elongations(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.path.points.len() * self.friction.len());
        for p in &self.path.points {
            for f in &self.friction {
                let a: Complex<f64> = f.row.iter().zip(p.q.iter()).map(|(j, z)| *z * *j).sum();
                out.push(a.norm());
            }
        }
        out
    }

    /// Support forces at the path points: the linear elements' as in the linear response
    /// (dashpots iω·H·T·X) plus, on each friction damper, its chain's first harmonic K(|a|)·a·ê.
    pub fn supports(&self) -> crate::harmonic::SupportAmplitudes {
        let lin = UnbalanceResponse { speeds: self.path_speeds(), q: self.q(), model: self.model };
        let mut s = lin.supports();
        let n = s.n;
        let n_springs = self.model.springs().len();
        for (k, p) in self.path.points.iter().enumerate() {
            for f in &self.friction {
                let a: Complex<f64> = f.row.iter().zip(p.q.iter()).map(|(j, z)| *z * *j).sum();
                let g = HarmonicBalance::chain_force(f, a);
                let i = n_springs + f.damper;
                let r = self.model.dampers().get(f.damper).map(|e| e.attach).unwrap_or_else(Vec3::zeros);
                let fv = [g * f.direction.x, g * f.direction.y, g * f.direction.z];
                for (c, v) in fv.iter().enumerate() {
                    if let Some(dst) = s.forces.get_mut((k * n + i) * 3 + c) {
                        *dst += *v;
                    }
                    if let Some(dst) = s.total_force.get_mut(k * 3 + c) {
                        *dst += *v;
                    }
                }
                let m = [fv[2] * r.y - fv[1] * r.z, fv[0] * r.z - fv[2] * r.x, fv[1] * r.x - fv[0] * r.y];
                for (c, v) in m.iter().enumerate() {
                    if let Some(dst) = s.total_moment.get_mut(k * 3 + c) {
                        *dst += *v;
                    }
                }
            }
        }
        s
    }
}

/// The harmonic-balance response of a model (its friction dampers' chains from the model, or
/// `chains` instead) over `speeds`; with `stops`, the end stops' contact forces are part of the
/// balance (else, as in the linear analyses, they only set the clearance margins).
pub fn response(
    model: &tubdrum_core::Machine<f64>,
    chains_override: Option<&[Option<Jenkins<f64>>]>,
    speeds: &[f64],
    stops: bool,
    cancel: Cancel<'_>,
) -> Result<HbResponse> {
    let own = chains(model);
    let friction = friction_elements(model, chains_override.unwrap_or(&own));
    let mut hb = HarmonicBalance::new(model, friction.clone());
    if stops {
        hb = hb.with_stops(stop_elements(model));
    }
    let path = continue_path(&hb, speeds, cancel)?;
    Ok(HbResponse { path, model: *model, friction })
}

/// The machine with its friction dampers taken `state` ("stuck" or "slipping") by the linear
/// analyses. Errors: an unknown state; "stuck" with a rigidly mounted slider (no finite stuck
/// stiffness), naming `damper[i].mount_stiffness`.
pub fn with_friction_state(machine: &crate::Machine, state: &str) -> Result<crate::Machine> {
    use tubdrum_core::describing::FrictionState;
    let st = match state {
        "stuck" => FrictionState::Stuck,
        "slipping" => FrictionState::Slipping,
        other => {
            return Err(Error::argument(
                "friction",
                format!("unknown friction state {other:?}; allowed: \"stuck\" (k_m in place of the slider) or \"slipping\" (slider absent, dashpot kept)"),
            ))
        }
    };
    if st == FrictionState::Stuck {
        if let Some(i) = machine.model.rigid_friction_damper() {
            return Err(Error::scenario(
                format!("damper[{i}].mount_stiffness"),
                "is not given, so the slider is rigidly mounted and a stuck analysis has no finite stiffness for it; \
                 give the mount's stiffness (N/m, e.g. 2e4 to 1e5 for a rubber bushing) or use friction=\"slipping\"",
            ));
        }
    }
    let mut m = machine.clone();
    m.model = m.model.with_friction_state(st);
    if m.cabinet.is_some() {
        // the cabinet's 12-coordinate system holds the tub's matrices: rebuilt from the new ones
        m.cabinet = Some(crate::cabinet::CabinetSystem::new(&m.scenario, &m.model)?);
    }
    Ok(m)
}

/// The harmonic-balance response of a host machine over `speeds` (see [`response`]). Errors when
/// the machine has no friction damper (its linear response is exact then).
pub fn machine_response(machine: &crate::Machine, speeds: &[f64], stops: bool, cancel: Cancel<'_>) -> Result<HbResponse> {
    if !machine.model.has_friction() {
        return Err(Error::argument(
            "model",
            "\"harmonic-balance\" needs a friction damper (a damper with `friction`); this machine is linear, use model=\"linear\"",
        ));
    }
    let model = machine.model.with_friction_state(tubdrum_core::describing::FrictionState::Slipping);
    response(&model, None, speeds, stops, cancel)
}

/// What a batch of harmonic-balance paths reports per path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BatchOutput {
    /// The six coordinates q (m, rad).
    Q,
    /// A tub point (m).
    Point([f64; 3]),
}

/// One path of a batch, reduced.
#[derive(Clone, Debug, Default)]
pub struct BatchSummary {
    /// Largest 0-peak amplitude over the path per direction (m or rad).
    pub peak: Vec<f64>,
    /// The speed of each largest amplitude (rad/s).
    pub peak_speed: Vec<f64>,
    /// 0-peak amplitude per direction at the path's last point (the last speed).
    pub end: Vec<f64>,
    /// The total force the supports transmit to the cabinet at the last point, 0-peak: the
    /// semi-major axis of its ellipse over a revolution (N).
    pub end_force: f64,
    /// Turning points on the path.
    pub folds: usize,
    /// Path points the Hill test finds unstable.
    pub unstable: usize,
}

/// The 0-peak magnitude of a rotating complex 3-vector F (Re(F·e^{iωt}) over a revolution): the
/// largest singular value of [Re F, Im F].
pub fn ellipse_semi_major(f: &[Complex<f64>]) -> f64 {
    let (mut aa, mut bb, mut ab) = (0.0, 0.0, 0.0);
    for z in f {
        aa += z.re * z.re;
        bb += z.im * z.im;
        ab += z.re * z.im;
    }
    let tr = aa + bb;
    let disc = ((aa - bb) * (aa - bb) + 4.0 * ab * ab).sqrt();
    (0.5 * (tr + disc)).max(0.0).sqrt()
}

/// Harmonic-balance paths of many machines over the same speeds, in parallel (rayon), reduced
/// per path ([`BatchSummary`]). The first failing machine (in order) decides the error, which
/// names it as `variant i`.
pub fn batch(machines: &[crate::Machine], speeds: &[f64], output: BatchOutput, cancel: Cancel<'_>) -> Result<Vec<BatchSummary>> {
    use rayon::prelude::*;
    let res: Vec<Result<BatchSummary>> = machines
        .par_iter()
        .enumerate()
        .map(|(i, m)| {
            cancel.check()?;
            let r = machine_response(m, speeds, false, cancel).map_err(|e| match e {
                Error::Numerical(s) => Error::Numerical(format!("variant {i}: {s}")),
                Error::Argument { name, message } => Error::Argument { name, message: format!("variant {i}: {message}") },
                other => other,
            })?;
            let curves: Vec<Vec<Complex<f64>>> = match output {
                BatchOutput::Q => r.path.points.iter().map(|p| p.q.iter().copied().collect()).collect(),
                BatchOutput::Point(pt) => r.at(pt).iter().map(|u| u.iter().copied().collect()).collect(),
            };
            let dim = match output {
                BatchOutput::Q => 6,
                BatchOutput::Point(_) => 3,
            };
            let mut s = BatchSummary { peak: vec![0.0; dim], peak_speed: vec![0.0; dim], ..Default::default() };
            for (c, p) in curves.iter().zip(&r.path.points) {
                for (d, z) in c.iter().enumerate() {
                    let a = z.norm();
                    if a > s.peak[d] {
                        s.peak[d] = a;
                        s.peak_speed[d] = p.speed;
                    }
                }
            }
            s.end = curves.last().map(|c| c.iter().map(|z| z.norm()).collect()).unwrap_or_default();
            let sup = r.supports();
            let k = r.path.points.len();
            if k > 0 {
                s.end_force = ellipse_semi_major(sup.total_force.get((k - 1) * 3..k * 3).unwrap_or(&[]));
            }
            s.folds = r.path.points.iter().filter(|p| p.fold).count();
            s.unstable = r.path.points.iter().filter(|p| !p.stable).count();
            cancel.advance(1);
            Ok(s)
        })
        .collect();
    res.into_iter().collect()
}

/// A multi-harmonic balance of the large-motion model at the speeds of a first-harmonic path
/// ([`super::multi`]), with the first-harmonic balance it started from.
#[derive(Clone, Debug)]
pub struct MultiResponse {
    /// The first-harmonic response (its seed and path; the friction dampers).
    pub first: HbResponse,
    /// The balance (its machine, harmonics and samples).
    pub balance: super::multi::MultiHarmonic,
    /// The periodic states, at the path points of `first` where the balance converged.
    pub solutions: Vec<super::multi::Solution>,
    /// Which path points of `first` have a state in `solutions` (in order).
    pub solved: Vec<bool>,
}

impl MultiResponse {
    /// ω of every path point, rad/s.
    pub fn path_speeds(&self) -> Vec<f64> {
        self.solutions.iter().map(|s| s.speed).collect()
    }

    /// X₁ of every path point (the first harmonic of q − q_s).
    pub fn q(&self) -> Vec<CVec6<f64>> {
        self.solutions.iter().map(|s| s.harmonic(1)).collect()
    }

    /// Harmonics h = 0..H of q − q_s at every path point, point-major.
    pub fn harmonics(&self) -> Vec<CVec6<f64>> {
        let h = self.balance.harmonics();
        self.solutions.iter().flat_map(|s| (0..=h).map(move |k| s.harmonic(k))).collect()
    }

    /// Harmonics h = 0..H of tub point r's displacement (exact kinematics) at every path point,
    /// point-major.
    pub fn point_harmonics(&self, r: [f64; 3]) -> Vec<CVec3<f64>> {
        let a = Vec3::new(r[0], r[1], r[2]);
        self.solutions.iter().flat_map(|s| self.balance.point_harmonics(&s.x, &a)).collect()
    }

    /// Each friction damper's first-harmonic elongation amplitude (m) per path point, point-major.
    pub fn elongations(&self) -> Vec<f64> {
        self.solutions.iter().flat_map(|s| self.balance.elongation_amplitudes(&s.x, s.speed)).collect()
    }

    /// The first harmonics of the support forces from the exact element forces.
    pub fn supports(&self) -> crate::harmonic::SupportAmplitudes {
        let k = self.solutions.len();
        let mut forces = Vec::new();
        let mut total_force = Vec::with_capacity(3 * k);
        let mut total_moment = Vec::with_capacity(3 * k);
        let mut n = 0;
        for s in &self.solutions {
            let (f, t, m) = self.balance.support_first_harmonics(&s.x, s.speed);
            n = f.len();
            forces.extend(f.iter().flat_map(|v| v.iter().copied()));
            total_force.extend(t.iter().copied());
            total_moment.extend(m.iter().copied());
        }
        crate::harmonic::SupportAmplitudes { n, forces, total_force, total_moment }
    }
}

/// The multi-harmonic balance of the large-motion model of a host machine with friction dampers
/// over `speeds`, with `harmonics` harmonics and `samples` samples per period (None: the default):
/// the first-harmonic path ([`machine_response`]), then at each of its points the periodic state
/// by Newton from the previous point's ([`super::multi::MultiHarmonic::follow`]: a sweep up in
/// speed, which lands on the branch a slow run-up reaches where the exact model folds). Errors as
/// [`machine_response`], for a machine without large-motion data (element lengths, unbalance
/// masses), and where Newton fails.
pub fn machine_response_multi(
    machine: &crate::Machine,
    speeds: &[f64],
    stops: bool,
    harmonics: usize,
    samples: Option<usize>,
    cancel: Cancel<'_>,
) -> Result<MultiResponse> {
    let n = samples.unwrap_or_else(|| super::multi::default_samples(harmonics));
    let balance = super::multi::MultiHarmonic::new(&machine.model, harmonics, n, stops)?;
    let first = machine_response(machine, speeds, stops, cancel)?;
    let path: Vec<(f64, CVec6<f64>)> = first.path.points.iter().map(|p| (p.speed, p.q)).collect();
    let relax = |w: f64, prev: &super::multi::Solution| relaxed_guess(machine, &balance, w, prev);
    let states = balance.follow(&path, &relax, cancel)?;
    let solved: Vec<bool> = states.iter().map(Option::is_some).collect();
    let solutions: Vec<super::multi::Solution> = states.into_iter().flatten().collect();
    if solutions.is_empty() && !path.is_empty() {
        return Err(Error::Numerical(
            "the multi-harmonic balance converged at none of the speeds; try fewer harmonics, or harmonics=1 (the first-harmonic balance)".into(),
        ));
    }
    Ok(MultiResponse { first, balance, solutions, solved })
}

/// Periods of the settling run of [`relaxed_guess`].
const RELAX_PERIODS: f64 = 40.0;

/// A guess for the balance at speed w where Newton from the previous state `prev` failed: the
/// exact model run in time at constant w for [`RELAX_PERIODS`] revolutions from `prev`'s state at
/// θ = 0 (the sliders relaxed there), its last revolution sampled at the balance's angles and
/// projected on the series.
fn relaxed_guess(machine: &crate::Machine, b: &super::multi::MultiHarmonic, w: f64, prev: &super::multi::Solution) -> Option<Vec<f64>> {
    if !(w > 0.0) {
        return None;
    }
    let period = 2.0 * std::f64::consts::PI / w;
    let t_end = RELAX_PERIODS * period;
    let n = b.samples();
    let t_eval: Vec<f64> = (0..n).map(|j| t_end - period + period * j as f64 / n as f64).collect();
    let (q0, qdot0) = b.initial_state(prev);
    let profile = tubdrum_core::profile::Profile::constant(w).ok()?;
    let opts = crate::transient::Options {
        model: crate::transient::Model::Nonlinear,
        t_eval: Some(t_eval),
        q0: q0.into(),
        qdot0: qdot0.into(),
        ..Default::default()
    };
    let run = crate::transient::simulate(machine, &profile, t_end, &opts).ok()?;
    let poses: Vec<tubdrum_core::Vec6<f64>> = run.pose.chunks_exact(6).map(tubdrum_core::Vec6::from_row_slice).collect();
    (poses.len() == n).then(|| b.series_of(&poses))
}

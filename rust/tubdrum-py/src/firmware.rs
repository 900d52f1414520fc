//! Bindings: the controller algorithms of `tubdrum_core::firmware` (synchronous demodulator,
//! two-plane unbalance estimator, safe top speed) in f32 or f64.
//!
//! Nothing here computes: every number comes from the same generic core functions the `no_std`
//! firmware crate links, instantiated at the precision the caller chose. Inputs arrive as f64
//! arrays; in f32 each value is rounded once to the nearest f32 (exact for values that were f32
//! already), and every f32 result widens to f64 exactly, so the f32 path returns bit for bit
//! what the core computes in f32. Batch calls (a whole recorded signal, all measurements) run
//! with the GIL released.

use crate::machine::PyMachine;
use crate::run;
use num_complex::Complex64;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tubdrum::Error;
use tubdrum_core::firmware::demod::{DemodConfig, Demodulator, Harmonics, MAX_HARMONICS};
use tubdrum_core::firmware::estimate::{estimate_unbalance, EstimateConfig, Measurement, UnbalanceEstimate};
use tubdrum_core::firmware::limit::{safe_top_speed, Advice, Constraint, LimitSpec, SpeedLimit};
use tubdrum_core::firmware::{plane_forcing_shape, Quantity, Sensor};
use tubdrum_core::{Complex, CVec6, Machine, Real, Vec3};

/// f64 → T: the nearest T (one rounding in f32, the identity in f64).
fn down<T: Real>(v: f64) -> T {
    nalgebra::convert::<f64, T>(v)
}

/// T → f64, exact for f32 and f64.
fn up<T: Real>(v: T) -> f64 {
    v.to_subset().unwrap_or(f64::NAN)
}

fn cup<T: Real>(z: Complex<T>) -> Complex64 {
    Complex64::new(up(z.re), up(z.im))
}

fn arg_err(name: impl Into<String>, message: impl Into<String>) -> Error {
    Error::argument(name, message)
}

/// The precision of a firmware object: "f32" (a controller's single-precision FPU) or "f64".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dtype {
    F32,
    F64,
}

fn dtype(s: &str) -> Result<Dtype, Error> {
    match s {
        "f32" | "float32" => Ok(Dtype::F32),
        "f64" | "float64" => Ok(Dtype::F64),
        _ => Err(arg_err("dtype", format!("must be \"f32\" or \"f64\" (got {s:?})"))),
    }
}

impl Dtype {
    fn name(self) -> &'static str {
        match self {
            Dtype::F32 => "f32",
            Dtype::F64 => "f64",
        }
    }
}

// ------------------------------------------------------------------------------------ demodulator

enum DemodState {
    F32(Demodulator<f32>),
    F64(Demodulator<f64>),
}

/// Blocks from one batch, widened to f64.
#[derive(Default)]
struct Blocks {
    amplitudes: Vec<Complex64>,
    mean: Vec<f64>,
    speed: Vec<f64>,
    duration: Vec<f64>,
    samples: Vec<f64>,
    noise: Vec<f64>,
    sigma: Vec<f64>,
    speed_variation: Vec<f64>,
    end: Vec<i64>,
    restarts: Vec<i64>,
}

impl Blocks {
    fn add<T: Real>(&mut self, h: &Harmonics<T>, end: usize) {
        for a in h.amplitudes.iter().take(h.n_harmonics) {
            self.amplitudes.push(cup(*a));
        }
        self.mean.push(up(h.mean));
        self.speed.push(up(h.speed));
        self.duration.push(up(h.duration));
        self.samples.push(up(h.samples));
        self.noise.push(up(h.noise));
        self.sigma.push(up(h.sigma));
        self.speed_variation.push(up(h.speed_variation));
        self.end.push(end as i64);
    }
}

/// The core's error of sample `i`, named by its index and said in the demodulator's terms.
fn sample_error(e: tubdrum_core::ModelError, i: usize) -> Error {
    match e.field {
        "theta" if e.kind == tubdrum_core::ErrorKind::OutOfRange => arg_err(
            format!("theta[{i}]"),
            format!(
                "the drum angle's step from the previous sample is {:.6} rad (wrapped to (-pi, pi]); it must be \
                 in [0, pi): the drum turns one way and each revolution needs at least two samples",
                e.value
            ),
        ),
        "theta" => arg_err(format!("theta[{i}]"), "must be a finite angle, rad"),
        "sample" => arg_err(format!("samples[{i}]"), "must be a finite number (signal units)"),
        _ => Error::from_model(e),
    }
}

fn demod_run<T: Real>(d: &mut Demodulator<T>, s: &[f64], th: &[f64], restart: bool) -> tubdrum::Result<Blocks> {
    let mut out = Blocks::default();
    for (i, (&si, &ti)) in s.iter().zip(th.iter()).enumerate() {
        match d.push(down::<T>(si), down::<T>(ti)) {
            Ok(Some(h)) => out.add(&h, i),
            Ok(None) => {}
            // the core has dropped the block in progress and starts a new one
            Err(_) if restart => out.restarts.push(i as i64),
            Err(e) => return Err(sample_error(e, i)),
        }
    }
    Ok(out)
}

/// The core's streaming synchronous demodulator (`tubdrum_core::firmware::demod`), in f32 or f64.
/// Its state (the block in progress) carries over from one `process` call to the next.
#[pyclass(name = "FirmwareDemodulator", module = "tubdrum._core")]
pub struct PyDemodulator {
    state: DemodState,
    dtype: Dtype,
}

#[pymethods]
impl PyDemodulator {
    /// A demodulator over blocks of `revolutions` whole revolutions, orders 1..=`harmonics`,
    /// samples `sample_interval` s apart, in `dtype` ("f32" or "f64").
    #[new]
    #[pyo3(signature = (sample_interval, revolutions=4, harmonics=1, dtype="f64"))]
    fn new(py: Python<'_>, sample_interval: f64, revolutions: i64, harmonics: i64, dtype: &str) -> PyResult<Self> {
        let err = |e: Error| crate::to_py_err(py, e);
        let dt = self::dtype(dtype).map_err(err)?;
        let revolutions = u32::try_from(revolutions)
            .ok()
            .filter(|&r| r >= 1)
            .ok_or_else(|| err(arg_err("revolutions", format!("must be a whole number >= 1 (got {revolutions})"))))?;
        let harmonics = usize::try_from(harmonics)
            .ok()
            .filter(|&k| (1..=MAX_HARMONICS).contains(&k))
            .ok_or_else(|| err(arg_err("harmonics", format!("must be 1 ... {MAX_HARMONICS} (got {harmonics})"))))?;
        if !(sample_interval.is_finite() && sample_interval > 0.0) {
            return Err(err(arg_err("sample_interval", format!("must be a finite time > 0, s (got {sample_interval:?})"))));
        }
        let state = match dt {
            Dtype::F32 => {
                let si = down::<f32>(sample_interval);
                if !(si > 0.0 && si.is_finite()) {
                    return Err(err(arg_err("sample_interval", format!("is not a positive f32 (got {sample_interval:?})"))));
                }
                DemodState::F32(
                    Demodulator::new(DemodConfig { revolutions, harmonics, sample_interval: si }).map_err(|e| err(e.into()))?,
                )
            }
            Dtype::F64 => DemodState::F64(
                Demodulator::new(DemodConfig { revolutions, harmonics, sample_interval }).map_err(|e| err(e.into()))?,
            ),
        };
        Ok(PyDemodulator { state, dtype: dt })
    }

    /// "f32" or "f64".
    #[getter]
    fn dtype(&self) -> &'static str {
        self.dtype.name()
    }

    /// Orders demodulated, K.
    #[getter]
    fn harmonics(&self) -> usize {
        match &self.state {
            DemodState::F32(d) => d.config().harmonics,
            DemodState::F64(d) => d.config().harmonics,
        }
    }

    /// Drops the block in progress and the previous sample.
    fn reset(&mut self) {
        match &mut self.state {
            DemodState::F32(d) => d.reset(),
            DemodState::F64(d) => d.reset(),
        }
    }

    /// Feeds `samples` (n,) taken at drum angles `theta` (n,), rad, in order. Returns a dict of the
    /// blocks completed: amplitudes (b, K) complex, mean, speed, duration, samples, noise, sigma,
    /// speed_variation (b,), end (b,) the index of the sample that completed each block, and
    /// restarts (the indices of rejected samples; only with `restart=True`, else the first one
    /// raises ArgumentError naming it).
    #[pyo3(signature = (samples, theta, restart=false))]
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        samples: PyReadonlyArray1<'py, f64>,
        theta: PyReadonlyArray1<'py, f64>,
        restart: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (s, th) = (samples.as_array(), theta.as_array());
        if s.len() != th.len() {
            return Err(crate::to_py_err(
                py,
                arg_err("theta", format!("must have one angle per sample ({} samples, {} angles)", s.len(), th.len())),
            ));
        }
        let s: Vec<f64> = s.iter().copied().collect();
        let th: Vec<f64> = th.iter().copied().collect();
        let k = self.harmonics();
        let state = &mut self.state;
        let b = run(py, move || match state {
            DemodState::F32(d) => demod_run(d, &s, &th, restart),
            DemodState::F64(d) => demod_run(d, &s, &th, restart),
        })?;
        let n = b.mean.len();
        let d = PyDict::new(py);
        let amps = Array2::from_shape_vec((n, k), b.amplitudes)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        d.set_item("amplitudes", amps.into_pyarray(py))?;
        for (name, v) in [
            ("mean", b.mean),
            ("speed", b.speed),
            ("duration", b.duration),
            ("samples", b.samples),
            ("noise", b.noise),
            ("sigma", b.sigma),
            ("speed_variation", b.speed_variation),
        ] {
            d.set_item(name, Array1::from_vec(v).into_pyarray(py))?;
        }
        d.set_item("end", Array1::from_vec(b.end).into_pyarray(py))?;
        d.set_item("restarts", Array1::from_vec(b.restarts).into_pyarray(py))?;
        d.set_item("dtype", self.dtype.name())?;
        Ok(d)
    }
}

// -------------------------------------------------------------------------------------- estimator

enum Model {
    F32(Box<Machine<f32>>),
    F64(Box<Machine<f64>>),
}

/// The measurements of one `estimate` call, as given (f64).
struct Inputs {
    points: Vec<[f64; 3]>,
    directions: Vec<[f64; 3]>,
    quantities: Vec<Quantity>,
    speeds: Vec<f64>,
    amplitudes: Vec<Complex64>,
    sigmas: Vec<f64>,
}

/// The estimator's settings, as given (f64).
#[derive(Clone, Copy)]
struct Settings {
    planes: [f64; 2],
    max_condition: f64,
    max_sensitivity: f64,
    min_snr: f64,
    max_residual: f64,
    tilt_correction: bool,
}

fn quantity(s: &str, j: usize) -> Result<Quantity, Error> {
    match s {
        "displacement" => Ok(Quantity::Displacement),
        "velocity" => Ok(Quantity::Velocity),
        "acceleration" => Ok(Quantity::Acceleration),
        _ => Err(arg_err(format!("quantities[{j}]"), format!("must be \"displacement\", \"velocity\" or \"acceleration\" (got {s:?})"))),
    }
}

fn rows3(a: &PyReadonlyArray2<'_, f64>, name: &str, m: usize) -> Result<Vec<[f64; 3]>, Error> {
    let v = a.as_array();
    if v.dim() != (m, 3) {
        return Err(arg_err(name, format!("must be an ({m}, 3) array, m (got shape {:?})", v.shape())));
    }
    Ok(v.rows().into_iter().map(|r| [r.get(0).copied().unwrap_or(f64::NAN), r.get(1).copied().unwrap_or(f64::NAN), r.get(2).copied().unwrap_or(f64::NAN)]).collect())
}

/// Checks the measurements one by one, so an error names the index (the core names only the field).
fn check_inputs(inp: &Inputs) -> Result<(), Error> {
    if inp.speeds.is_empty() {
        return Err(arg_err("measurements", "at least one measurement is required (two planes need two or more for a unique answer)"));
    }
    for (j, ((p, d), (&w, (&y, &s)))) in inp
        .points
        .iter()
        .zip(&inp.directions)
        .zip(inp.speeds.iter().zip(inp.amplitudes.iter().zip(&inp.sigmas)))
        .enumerate()
    {
        if p.iter().any(|v| !v.is_finite()) {
            return Err(arg_err(format!("sensors[{j}].point"), "must be 3 finite numbers, m"));
        }
        if d.iter().any(|v| !v.is_finite()) || d.iter().all(|&v| v == 0.0) {
            return Err(arg_err(format!("sensors[{j}].direction"), "must be 3 finite numbers, not all zero"));
        }
        if !(w.is_finite() && w > 0.0) {
            return Err(arg_err(format!("speeds[{j}]"), format!("must be a finite speed > 0, rad/s (got {w:?})")));
        }
        if !(y.re.is_finite() && y.im.is_finite()) {
            return Err(arg_err(format!("amplitudes[{j}]"), format!("must be a finite complex amplitude (got {y})")));
        }
        if !(s.is_finite() && s >= 0.0) {
            return Err(arg_err(format!("sigmas[{j}]"), format!("must be a finite rms >= 0, signal units (got {s:?})")));
        }
    }
    let zeros = inp.sigmas.iter().filter(|&&s| s == 0.0).count();
    if zeros != 0 && zeros != inp.sigmas.len() {
        return Err(arg_err("sigmas", "give every measurement's rms error (> 0) or none (all 0: the residual then sets the scale)"));
    }
    Ok(())
}

fn check_settings(s: &Settings) -> Result<(), Error> {
    let [a, b] = s.planes;
    if !(a.is_finite() && b.is_finite()) || a == b {
        return Err(arg_err("planes", format!("must be two different finite axial positions y_a, y_b, m (got [{a:?}, {b:?}])")));
    }
    for (name, v) in [
        ("max_condition", s.max_condition),
        ("max_sensitivity", s.max_sensitivity),
        ("min_snr", s.min_snr),
        ("max_residual", s.max_residual),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(arg_err(name, format!("must be a finite number > 0 (got {v:?})")));
        }
    }
    Ok(())
}

fn estimate_t<T: Real>(machine: &Machine<T>, inp: &Inputs, s: &Settings) -> tubdrum::Result<UnbalanceEstimate<T>> {
    let mut meas = Vec::with_capacity(inp.speeds.len());
    for (j, (((p, d), &q), ((&w, &y), &sg))) in inp
        .points
        .iter()
        .zip(&inp.directions)
        .zip(&inp.quantities)
        .zip(inp.speeds.iter().zip(&inp.amplitudes).zip(&inp.sigmas))
        .enumerate()
    {
        let sensor = Sensor::new(p.map(down::<T>), d.map(down::<T>), q)
            .map_err(|e| arg_err(format!("sensors[{j}].{}", e.field.trim_start_matches("sensor.")), e.kind.allowed()))?;
        meas.push(Measurement { sensor, speed: down(w), amplitude: Complex::new(down(y.re), down(y.im)), sigma: down(sg) });
    }
    let mut cfg = EstimateConfig::new([down::<T>(s.planes[0]), down::<T>(s.planes[1])]);
    cfg.max_condition = down(s.max_condition);
    cfg.max_sensitivity = down(s.max_sensitivity);
    cfg.min_snr = down(s.min_snr);
    cfg.max_residual = down(s.max_residual);
    cfg.tilt_correction = s.tilt_correction;
    Ok(estimate_unbalance(machine, &meas, &cfg)?)
}

fn put_estimate<'py, T: Real>(py: Python<'py>, e: &UnbalanceEstimate<T>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("planes", Array1::from_iter(e.planes.iter().map(|&v| up(v))).into_pyarray(py))?;
    d.set_item("plane_amounts", Array1::from_iter(e.plane_amounts.iter().map(|&z| cup(z))).into_pyarray(py))?;
    d.set_item("amount", up(e.amount))?;
    d.set_item("phase", up(e.phase))?;
    d.set_item("axial", up(e.axial))?;
    let k = cup(e.couple);
    d.set_item("couple", pyo3::types::PyComplex::from_doubles(py, k.re, k.im))?;
    d.set_item("amount_sigma", up(e.amount_sigma))?;
    d.set_item("phase_sigma", up(e.phase_sigma))?;
    d.set_item("axial_sigma", up(e.axial_sigma))?;
    d.set_item("relative_residual", up(e.relative_residual))?;
    d.set_item("fit_ratio", up(e.fit_ratio))?;
    d.set_item("condition", up(e.condition))?;
    d.set_item("sensitivity", up(e.sensitivity))?;
    d.set_item("measurements", e.measurements)?;
    let f = PyDict::new(py);
    f.set_item("ill_conditioned", e.flags.ill_conditioned)?;
    f.set_item("near_resonance", e.flags.near_resonance)?;
    f.set_item("low_signal", e.flags.low_signal)?;
    f.set_item("poor_fit", e.flags.poor_fit)?;
    f.set_item("uncertainty_unknown", e.flags.uncertainty_unknown)?;
    d.set_item("flags", f)?;
    d.set_item("valid", e.flags.is_valid())?;
    Ok(d)
}

/// The settings of a speed-limit call, as given (f64).
#[derive(Clone, Copy)]
struct LimitArgs {
    plane_amounts: [Complex64; 2],
    planes: [f64; 2],
    point: [f64; 3],
    clearance: f64,
    force_limit: f64,
    top_speed: f64,
    useful_speed: f64,
    n_speeds: usize,
    passage_margin: f64,
}

fn limit_t<T: Real>(machine: &Machine<T>, a: &LimitArgs) -> tubdrum::Result<SpeedLimit<T>> {
    // Σ_p U_p·f_p in the order of UnbalanceEstimate::forcing_shape (the same rounding)
    let part = |p: usize| -> CVec6<T> {
        let (u, y) = (a.plane_amounts.get(p).copied().unwrap_or_default(), a.planes.get(p).copied().unwrap_or(0.0));
        plane_forcing_shape(machine, down::<T>(y)) * Complex::new(down::<T>(u.re), down::<T>(u.im))
    };
    let shape = part(0) + part(1);
    let spec = LimitSpec {
        point: Vec3::new(down(a.point[0]), down(a.point[1]), down(a.point[2])),
        clearance: down(a.clearance),
        force_limit: down(a.force_limit),
        top_speed: down(a.top_speed),
        useful_speed: down(a.useful_speed),
        n_speeds: a.n_speeds,
        passage_margin: down(a.passage_margin),
    };
    Ok(safe_top_speed(machine, &shape, &spec)?)
}

fn put_limit<'py, T: Real>(py: Python<'py>, l: &SpeedLimit<T>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("top_speed", up(l.top_speed))?;
    d.set_item(
        "advice",
        match l.advice {
            Advice::Proceed => "proceed",
            Advice::ReducedSpeed => "reduced speed",
            Advice::Redistribute => "redistribute",
        },
    )?;
    d.set_item(
        "limited_by",
        match l.limited_by {
            Constraint::None => "none",
            Constraint::ExcursionAtTop => "excursion at top",
            Constraint::ExcursionInPassage => "excursion in passage",
            Constraint::ForceAtTop => "force at top",
            Constraint::ForceInPassage => "force in passage",
        },
    )?;
    d.set_item("violation_speed", up(l.violation_speed))?;
    d.set_item("passage_peak", (up(l.passage_peak.0), up(l.passage_peak.1)))?;
    d.set_item("passage_force", (up(l.passage_force.0), up(l.passage_force.1)))?;
    d.set_item("excursion_at_top", up(l.excursion_at_top))?;
    d.set_item("force_at_top", up(l.force_at_top))?;
    Ok(d)
}

/// The core's unbalance estimator and speed limit on a machine's linear model, in f32 or f64
/// (the model is built once, in that precision, from the machine's scenario).
#[pyclass(name = "FirmwareEstimator", module = "tubdrum._core", frozen)]
pub struct PyEstimator {
    model: Model,
    dtype: Dtype,
}

#[pymethods]
impl PyEstimator {
    /// The core model of `machine` in `dtype` ("f32" or "f64").
    #[new]
    #[pyo3(signature = (machine, dtype="f64"))]
    fn new(py: Python<'_>, machine: PyRef<'_, PyMachine>, dtype: &str) -> PyResult<Self> {
        let dt = self::dtype(dtype).map_err(|e| crate::to_py_err(py, e))?;
        let m = machine.inner.clone();
        let model = run(py, move || match dt {
            Dtype::F32 => Ok(Model::F32(Box::new(m.scenario.build_model::<f32>()?))),
            Dtype::F64 => Ok(Model::F64(Box::new(m.model))),
        })?;
        Ok(PyEstimator { model, dtype: dt })
    }

    /// "f32" or "f64".
    #[getter]
    fn dtype(&self) -> &'static str {
        self.dtype.name()
    }

    /// The two-plane least-squares estimate from m measured 1× amplitudes: sensors given by
    /// `points` (m, 3), m, `directions` (m, 3) and `quantities` (m strings), at `speeds` (m,),
    /// rad/s, reading `amplitudes` (m,) complex with rms errors `sigmas` (m,) (all 0: unknown).
    #[pyo3(signature = (points, directions, quantities, speeds, amplitudes, sigmas, planes, max_condition=20.0,
                        max_sensitivity=2.0, min_snr=10.0, max_residual=0.25, tilt_correction=true))]
    #[allow(clippy::too_many_arguments)]
    fn estimate<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'py, f64>,
        directions: PyReadonlyArray2<'py, f64>,
        quantities: Vec<String>,
        speeds: PyReadonlyArray1<'py, f64>,
        amplitudes: PyReadonlyArray1<'py, Complex64>,
        sigmas: PyReadonlyArray1<'py, f64>,
        planes: [f64; 2],
        max_condition: f64,
        max_sensitivity: f64,
        min_snr: f64,
        max_residual: f64,
        tilt_correction: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let err = |e: Error| crate::to_py_err(py, e);
        let m = speeds.as_array().len();
        for (name, n) in [("amplitudes", amplitudes.as_array().len()), ("sigmas", sigmas.as_array().len()), ("quantities", quantities.len())] {
            if n != m {
                return Err(err(arg_err(name, format!("must have one entry per measurement ({m} speeds, {n} {name})"))));
            }
        }
        let inputs = Inputs {
            points: rows3(&points, "points", m).map_err(err)?,
            directions: rows3(&directions, "directions", m).map_err(err)?,
            quantities: quantities.iter().enumerate().map(|(j, q)| quantity(q, j)).collect::<Result<_, _>>().map_err(err)?,
            speeds: speeds.as_array().iter().copied().collect(),
            amplitudes: amplitudes.as_array().iter().copied().collect(),
            sigmas: sigmas.as_array().iter().copied().collect(),
        };
        let settings = Settings { planes, max_condition, max_sensitivity, min_snr, max_residual, tilt_correction };
        check_inputs(&inputs).and_then(|_| check_settings(&settings)).map_err(err)?;
        let model = &self.model;
        match model {
            Model::F32(mm) => {
                let e = run(py, || estimate_t(mm, &inputs, &settings))?;
                put_estimate(py, &e)
            }
            Model::F64(mm) => {
                let e = run(py, || estimate_t(mm, &inputs, &settings))?;
                put_estimate(py, &e)
            }
        }
    }

    /// The safe top speed for the unbalance U_a, U_b (`plane_amounts`, complex kg·m) in `planes`
    /// (m): excursion of `point` (m) within `clearance` (m), resultant support force within
    /// `force_limit` (N), up to `top_speed` (rad/s), over `n_speeds` grid speeds.
    #[pyo3(signature = (plane_amounts, planes, point, clearance, force_limit, top_speed, useful_speed=0.0,
                        n_speeds=400, passage_margin=1.1))]
    #[allow(clippy::too_many_arguments)]
    fn safe_top_speed<'py>(
        &self,
        py: Python<'py>,
        plane_amounts: PyReadonlyArray1<'py, Complex64>,
        planes: [f64; 2],
        point: [f64; 3],
        clearance: f64,
        force_limit: f64,
        top_speed: f64,
        useful_speed: f64,
        n_speeds: i64,
        passage_margin: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let err = |e: Error| crate::to_py_err(py, e);
        let pa = plane_amounts.as_array();
        let plane_amounts = match (pa.get(0), pa.get(1), pa.len()) {
            (Some(&a), Some(&b), 2) if [a, b].iter().all(|z| z.re.is_finite() && z.im.is_finite()) => [a, b],
            _ => return Err(err(arg_err("plane_amounts", "must be two finite complex amounts U_a, U_b, kg·m"))),
        };
        if planes.iter().any(|v| !v.is_finite()) {
            return Err(err(arg_err("planes", "must be two finite axial positions, m")));
        }
        let n_speeds = usize::try_from(n_speeds)
            .ok()
            .filter(|&n| (2..=1_000_000).contains(&n))
            .ok_or_else(|| err(arg_err("n_speeds", format!("must be a whole number in 2 ... 1e6 (got {n_speeds})"))))?;
        let a = LimitArgs { plane_amounts, planes, point, clearance, force_limit, top_speed, useful_speed, n_speeds, passage_margin };
        match &self.model {
            Model::F32(mm) => {
                let l = run(py, || limit_t(mm, &a))?;
                put_limit(py, &l)
            }
            Model::F64(mm) => {
                let l = run(py, || limit_t(mm, &a))?;
                put_limit(py, &l)
            }
        }
    }
}

/// Registers the classes.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyDemodulator>()?;
    m.add_class::<PyEstimator>()?;
    Ok(())
}

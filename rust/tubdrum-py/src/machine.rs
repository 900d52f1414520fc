//! The `Machine` handle: scenario loading, round-trip, changes, matrices, forcing, undamped modes.

use crate::convert::{cvec6, from_value, mat6, table_to_dict, to_value, vec6};
use crate::run;
use numpy::ndarray::Array1;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::Arc;

/// A validated machine (immutable; safe to share between threads).
#[pyclass(name = "Machine", module = "tubdrum._core", frozen)]
pub struct PyMachine {
    /// The host machine.
    pub inner: Arc<tubdrum::Machine>,
}

impl PyMachine {
    fn wrap(m: tubdrum::Machine) -> Self {
        PyMachine { inner: Arc::new(m) }
    }
}

fn table_from_py(d: &Bound<'_, PyAny>) -> Result<toml::Table, tubdrum::Error> {
    match to_value(d, "", 0)? {
        toml::Value::Table(t) => Ok(t),
        _ => Err(tubdrum::Error::scenario("", "expected a dict (the scenario's top-level table)")),
    }
}

#[pymethods]
impl PyMachine {
    /// Parses scenario TOML text.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: String) -> PyResult<Self> {
        run(py, move || tubdrum::Machine::from_toml_str(&text)).map(Self::wrap)
    }

    /// Builds from a nested dict in the scenario schema.
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Self> {
        let table = table_from_py(d).map_err(|e| crate::to_py_err(py, e))?;
        run(py, move || tubdrum::Machine::new(tubdrum::Scenario::from_table(table)?)).map(Self::wrap)
    }

    /// The scenario as a nested dict (round-trips exactly through `from_dict`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        table_to_dict(py, &self.inner.scenario.source)
    }

    /// The scenario as TOML text (round-trips exactly through `from_toml`).
    fn to_toml(&self, py: Python<'_>) -> PyResult<String> {
        let m = self.inner.clone();
        run(py, move || m.scenario.to_toml_string())
    }

    /// A modified copy: `changes` is a list of (path, value) pairs.
    fn with_changes(&self, py: Python<'_>, changes: Vec<(String, Bound<'_, PyAny>)>) -> PyResult<Self> {
        let mut list = Vec::with_capacity(changes.len());
        for (p, v) in &changes {
            list.push((p.clone(), to_value(v, p, 0).map_err(|e| crate::to_py_err(py, e))?));
        }
        let m = self.inner.clone();
        run(py, move || m.with_changes(&list)).map(Self::wrap)
    }

    /// The concrete paths `path` names (`[*]` expanded to the entries that set the field) and
    /// the scenario's value at each (None where absent); errors name `field`.
    #[pyo3(signature = (path, field="path"))]
    fn resolve_path<'py>(&self, py: Python<'py>, path: &str, field: &str) -> PyResult<Vec<(String, Bound<'py, PyAny>)>> {
        let found = self.inner.scenario.resolve_path(path, field).map_err(|e| crate::to_py_err(py, e))?;
        found
            .into_iter()
            .map(|(p, v)| Ok((p, match v { Some(v) => from_value(py, &v)?, None => py.None().into_bound(py) })))
            .collect()
    }

    /// M, G, D, A (A includes accel·K_ω̇) at `speed` (rad/s) and `accel` (rad/s²).
    #[pyo3(signature = (speed=0.0, accel=0.0))]
    fn matrices<'py>(&self, py: Python<'py>, speed: f64, accel: f64) -> PyResult<Bound<'py, PyDict>> {
        let m = self.inner.clone();
        let mat = run(py, move || m.matrices(speed, accel))?;
        let d = PyDict::new(py);
        d.set_item("M", mat6(py, &mat.mass))?;
        d.set_item("G", mat6(py, &mat.gyroscopic))?;
        d.set_item("D", mat6(py, &mat.damping))?;
        d.set_item("A", mat6(py, &mat.stiffness))?;
        d.set_item("A_geometric", mat6(py, &mat.geometric))?;
        Ok(d)
    }

    /// The static equilibrium: q (6,), tensions (n_springs,), weight_shares (n_springs + n_dampers,),
    /// spring_forces (n_springs, 3).
    fn static_equilibrium<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.inner.clone();
        let st = run(py, move || m.static_equilibrium())?;
        let d = PyDict::new(py);
        d.set_item("q", Array1::from_vec(st.q.to_vec()).into_pyarray(py))?;
        d.set_item("tensions", Array1::from_vec(st.tensions).into_pyarray(py))?;
        d.set_item("weight_shares", Array1::from_vec(st.weight_shares).into_pyarray(py))?;
        let n = st.spring_forces.len();
        let flat: Vec<f64> = st.spring_forces.iter().flatten().copied().collect();
        let sf = numpy::ndarray::Array2::from_shape_vec((n, 3), flat)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        d.set_item("spring_forces", sf.into_pyarray(py))?;
        d.set_item("A_geometric", mat6(py, &st.geometric))?;
        Ok(d)
    }

    /// q̈ (6,) of the exact large-motion model at pose, pose_rate, drum angle theta, speed, accel.
    fn nonlinear_acceleration<'py>(
        &self,
        py: Python<'py>,
        pose: [f64; 6],
        pose_rate: [f64; 6],
        theta: f64,
        speed: f64,
        accel: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let m = self.inner.clone();
        let a = run(py, move || m.nonlinear_acceleration(pose, pose_rate, theta, speed, accel))?;
        Ok(Array1::from_vec(a.to_vec()).into_pyarray(py).into_any())
    }

    /// Displacements p(a) − a (k, 3) of tub point `point` at each pose (k, 6) of the exact model
    /// (finite rotations), m; with `rates` (k, 6) the velocities ṗ = ṙ + R·(Ω × a) instead, m/s.
    #[pyo3(signature = (poses, point, rates=None))]
    fn point_motion<'py>(
        &self,
        py: Python<'py>,
        poses: numpy::PyReadonlyArray2<'py, f64>,
        point: [f64; 3],
        rates: Option<numpy::PyReadonlyArray2<'py, f64>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        use tubdrum_core::large_motion::{omega_map, rotation};
        let p = poses.as_array();
        let bad = || crate::to_py_err(py, tubdrum::Error::argument("pose", "expected (k, 6) poses (and rates) and a finite point [x, y, z]"));
        if p.ncols() != 6 || point.iter().any(|v| !v.is_finite()) {
            return Err(bad());
        }
        let rates = rates.as_ref().map(|r| r.as_array());
        if let Some(r) = &rates {
            if r.dim() != p.dim() {
                return Err(bad());
            }
        }
        let a = tubdrum_core::Vec3::new(point[0], point[1], point[2]);
        let mut out = numpy::ndarray::Array2::<f64>::zeros((p.nrows(), 3));
        for (i, (row, mut o)) in p.rows().into_iter().zip(out.rows_mut()).enumerate() {
            let q = tubdrum_core::Vec6::from_iterator(row.iter().copied());
            let x = match &rates {
                None => tubdrum_core::large_motion::point_position(&q, &a) - a,
                Some(r) => {
                    let v = tubdrum_core::Vec6::from_iterator(r.row(i).iter().copied());
                    let ang = q.fixed_rows::<3>(3).into_owned();
                    let w = omega_map(&ang) * v.fixed_rows::<3>(3).into_owned();
                    v.fixed_rows::<3>(0).into_owned() + rotation(&ang).r * w.cross(&a)
                }
            };
            for (oj, xj) in o.iter_mut().zip(x.iter()) {
                *oj = *xj;
            }
        }
        Ok(out.into_pyarray(py).into_any())
    }

    /// The 3×6 map from the linear q to the displacement of tub point `point`: T(r), or ∂p/∂q at
    /// the static equilibrium.
    fn point_map<'py>(&self, py: Python<'py>, point: [f64; 3]) -> PyResult<Bound<'py, PyAny>> {
        if point.iter().any(|v| !v.is_finite()) {
            return Err(crate::to_py_err(py, tubdrum::Error::argument("point", "must be 3 finite numbers, m")));
        }
        let j = self.inner.model.point_map(&tubdrum_core::Vec3::new(point[0], point[1], point[2]));
        let flat: Vec<f64> = j.row_iter().flat_map(|row| row.iter().copied().collect::<Vec<_>>()).collect();
        let a = numpy::ndarray::Array2::from_shape_vec((3, 6), flat)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py).into_any())
    }

    /// Complex forcing amplitude F(ω) (6,): Q(t) = Re(F·e^{iωt}).
    fn forcing<'py>(&self, py: Python<'py>, speed: f64) -> PyResult<Bound<'py, PyAny>> {
        let m = self.inner.clone();
        let f = run(py, move || m.forcing(speed))?;
        Ok(cvec6(py, &f).into_any())
    }

    /// Generalized force Q(t) (6,) at drum angle θ (rad), speed ω (rad/s), acceleration ω̇ (rad/s²).
    fn forcing_at<'py>(&self, py: Python<'py>, theta: f64, speed: f64, accel: f64) -> PyResult<Bound<'py, PyAny>> {
        let m = self.inner.clone();
        let q = run(py, move || m.forcing_at(theta, speed, accel))?;
        Ok(vec6(py, &q).into_any())
    }

    /// Undamped modes at rest: dict with eigenvalues, frequencies_hz, shapes (6, 6), rigid_body.
    fn undamped_modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.inner.clone();
        let um = run(py, move || m.undamped_modes())?;
        let d = PyDict::new(py);
        d.set_item("eigenvalues", vec6(py, &um.eigenvalues))?;
        d.set_item("frequencies_hz", vec6(py, &um.frequencies_hz))?;
        d.set_item("shapes", mat6(py, &um.shapes))?;
        d.set_item("rigid_body", Array1::from_iter(um.rigid_body.iter().copied()).into_pyarray(py))?;
        Ok(d)
    }

    /// Names and derived data: name, support names, probes, speed range, profile, masses, centre of mass.
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = &self.inner;
        let s = &m.scenario;
        let d = PyDict::new(py);
        d.set_item("name", s.name.clone())?;
        d.set_item("spring_names", s.springs.iter().map(|e| e.name.clone()).collect::<Vec<_>>())?;
        d.set_item("damper_names", s.dampers.iter().map(|e| e.name.clone()).collect::<Vec<_>>())?;
        let probes = PyList::empty(py);
        for p in &s.probes {
            probes.append((p.name.clone(), p.point.to_vec()))?;
        }
        d.set_item("probes", probes)?;
        d.set_item("speed_rpm", s.operation.speed_rpm.to_vec())?;
        d.set_item("profile", s.operation.profile.clone())?;
        d.set_item("tub_mass", m.model.tub_mass)?;
        d.set_item("drum_mass", m.model.drum_mass)?;
        d.set_item("drum_polar_inertia", m.model.drum_polar_inertia)?;
        d.set_item("total_mass", m.model.total_mass())?;
        d.set_item("center_of_mass", m.center_of_mass().to_vec())?;
        d.set_item("drum_center", vec![m.model.drum_center.x, m.model.drum_center.y, m.model.drum_center.z])?;
        d.set_item("paper_projection", s.uses_paper_projection())?;
        d.set_item("gravity", m.model.gravity)?;
        d.set_item("static_load", m.model.has_static_load())?;
        let unb = PyList::empty(py);
        for u in m.model.unbalances() {
            unb.append((u.amount, u.axial, u.phase))?;
        }
        d.set_item("unbalances", unb)?;
        d.set_item("cabinet", s.cabinet.is_some())?;
        d.set_item("foot_names", s.feet.iter().map(|f| f.name.clone()).collect::<Vec<_>>())?;
        // each damper's friction slider: (F_f N, k_m N/m or None), or None for a viscous damper
        let fr: Vec<Option<(f64, Option<f64>)>> =
            m.model.dampers().iter().map(|e| e.friction.map(|f| (f.force, f.mount_stiffness))).collect();
        d.set_item("damper_friction", fr)?;
        let stops = PyList::empty(py);
        for (s, st) in s.stops.iter().zip(m.model.stops()) {
            let dir: Option<Vec<f64>> = st.normal.map(|n| vec![n.x, n.y, n.z]);
            stops.append((s.name.clone(), s.spec.attach.to_vec(), st.clearance, dir, st.stiffness, st.damping))?;
        }
        d.set_item("stops", stops)?;
        Ok(d)
    }
}

/// Registers the class.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyMachine>()?;
    Ok(())
}

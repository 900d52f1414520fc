//! A scenario tied to its validated core model: the object every analysis takes.

use crate::error::{Error, Result};
use crate::scenario::Scenario;
use tubdrum_core::modal::UndampedModes;
use tubdrum_core::{CVec6, Mat6};

/// The system matrices at one speed and acceleration (docs/theory.md): all SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Matrices {
    /// M, kg / kg·m / kg·m².
    pub mass: Mat6<f64>,
    /// G(ω), N·m·s.
    pub gyroscopic: Mat6<f64>,
    /// D, N·s/m etc.
    pub damping: Mat6<f64>,
    /// A + ω̇·K_ω̇, N/m etc.
    pub stiffness: Mat6<f64>,
    /// The part of A due to gravity and tension (zero without them), N/m etc.
    pub geometric: Mat6<f64>,
}

/// The static equilibrium under gravity and preloads (docs/theory.md, "Gravity and large motion").
#[derive(Clone, Debug, PartialEq)]
pub struct StaticEquilibrium {
    /// q_s from the drawn configuration: x, y, z (m), α, β, γ (rad).
    pub q: [f64; 6],
    /// Each spring's tension, N (NaN for a `components` element, which has none).
    pub tensions: Vec<f64>,
    /// Each spring's, then each damper's, vertical force on the tub as a fraction of the weight
    /// (dampers carry none at rest; NaN without gravity).
    pub weight_shares: Vec<f64>,
    /// Each spring's force on the tub at q_s, world axes, N.
    pub spring_forces: Vec<[f64; 3]>,
    /// The linearisation's A_geometric, N/m etc.
    pub geometric: Mat6<f64>,
}

/// A validated machine: the scenario (names, source) and the `f64` core model.
#[derive(Clone, Debug)]
pub struct Machine {
    /// The parsed scenario.
    pub scenario: Scenario,
    /// The validated core model.
    pub model: tubdrum_core::Machine<f64>,
    /// The 12-coordinate system when the scenario has a `[cabinet]` ([`crate::cabinet`]).
    pub cabinet: Option<crate::cabinet::CabinetSystem>,
}

fn check_finite(name: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::argument(name, format!("must be a finite number (got {v:?})")))
    }
}

impl Machine {
    /// Builds from a parsed scenario.
    pub fn new(scenario: Scenario) -> Result<Self> {
        let model = scenario.build_model::<f64>()?;
        let cabinet = match scenario.cabinet {
            Some(_) => Some(crate::cabinet::CabinetSystem::new(&scenario, &model)?),
            None => None,
        };
        Ok(Machine { scenario, model, cabinet })
    }

    /// Parses TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        Self::new(Scenario::from_toml_str(text)?)
    }

    /// The 12-coordinate system (an argument error when the machine has no `[cabinet]`).
    pub fn cabinet_system(&self) -> Result<&crate::cabinet::CabinetSystem> {
        self.cabinet.as_ref().ok_or_else(|| {
            Error::argument("machine", "has no [cabinet]: the cabinet, its feet and the floor need [cabinet] and [[foot]] tables")
        })
    }

    /// The reference machine.
    pub fn reference() -> Result<Self> {
        Self::from_toml_str(crate::REFERENCE_TOML)
    }

    /// A modified copy (see [`Scenario::with_changes`]).
    pub fn with_changes(&self, changes: &[(String, toml::Value)]) -> Result<Self> {
        Self::new(self.scenario.with_changes(changes)?)
    }

    /// M, G(ω), D and A + ω̇·K_ω̇ at speed ω (rad/s) and acceleration ω̇ (rad/s²).
    pub fn matrices(&self, speed: f64, accel: f64) -> Result<Matrices> {
        let speed = check_finite("speed", speed)?;
        let accel = check_finite("accel", accel)?;
        let m = &self.model;
        Ok(Matrices {
            mass: m.mass_matrix(),
            gyroscopic: m.gyroscopic(speed),
            damping: m.damping_matrix(),
            stiffness: m.stiffness_matrix() + m.k_omegadot() * accel,
            geometric: m.geometric_stiffness(),
        })
    }

    /// The static equilibrium: q_s, tensions and weight shares (q_s = 0, tensions = preloads
    /// without gravity and preload: the drawn configuration is then the equilibrium).
    pub fn static_equilibrium(&self) -> Result<StaticEquilibrium> {
        use tubdrum_core::element::Form;
        let m = &self.model;
        let q_s = m.equilibrium.map(|e| e.pose).unwrap_or_else(tubdrum_core::Vec6::zeros);
        let mut forces = vec![(0.0, tubdrum_core::Vec3::zeros()); m.springs().len()];
        tubdrum_core::large_motion::spring_forces(m, &q_s, &mut forces);
        let weight = m.gravity * m.total_mass();
        let tensions = m
            .springs()
            .iter()
            .zip(&forces)
            .map(|(e, (t, _))| if e.form == Form::Components { f64::NAN } else { *t })
            .collect();
        let share = |fz: f64| if weight > 0.0 { fz / weight } else { f64::NAN };
        let mut weight_shares: Vec<f64> = forces.iter().map(|(_, f)| share(f.z)).collect();
        weight_shares.extend(m.dampers().iter().map(|_| share(0.0)));
        Ok(StaticEquilibrium {
            q: [q_s[0], q_s[1], q_s[2], q_s[3], q_s[4], q_s[5]],
            tensions,
            weight_shares,
            spring_forces: forces.iter().map(|(_, f)| [f.x, f.y, f.z]).collect(),
            geometric: m.geometric_stiffness(),
        })
    }

    /// q̈ of the exact large-motion model at pose q (m, rad from the drawn configuration), rate
    /// q̇, drum angle θ (rad), speed ω (rad/s) and acceleration ω̇ (rad/s²).
    pub fn nonlinear_acceleration(&self, q: [f64; 6], qdot: [f64; 6], theta: f64, speed: f64, accel: f64) -> Result<[f64; 6]> {
        for (name, v) in [("pose", &q), ("pose_rate", &qdot)] {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(Error::argument(name, format!("must be 6 finite numbers (got {v:?})")));
            }
        }
        let theta = check_finite("theta", theta)?;
        let speed = check_finite("speed", speed)?;
        let accel = check_finite("accel", accel)?;
        tubdrum_core::large_motion::require_large_motion(&self.model)?;
        let drive = tubdrum_core::large_motion::Drive { theta, omega: speed, omegadot: accel };
        let a = tubdrum_core::large_motion::acceleration(
            &self.model,
            &tubdrum_core::Vec6::from_row_slice(&q),
            &tubdrum_core::Vec6::from_row_slice(&qdot),
            &drive,
        )?;
        Ok([a[0], a[1], a[2], a[3], a[4], a[5]])
    }

    /// Steady-state forcing amplitude F(ω): Q(t) = Re(F·e^{iωt}), N and N·m.
    pub fn forcing(&self, speed: f64) -> Result<CVec6<f64>> {
        let speed = check_finite("speed", speed)?;
        Ok(self.model.forcing_amplitude(speed))
    }

    /// Generalized force Q(t) at drum angle θ (rad), speed ω (rad/s), acceleration ω̇ (rad/s²), N and N·m.
    pub fn forcing_at(&self, theta: f64, speed: f64, accel: f64) -> Result<tubdrum_core::Vec6<f64>> {
        let theta = check_finite("theta", theta)?;
        let speed = check_finite("speed", speed)?;
        let accel = check_finite("accel", accel)?;
        Ok(self.model.forcing(theta, speed, accel))
    }

    /// Undamped modes at rest (A·φ = λ·M·φ).
    pub fn undamped_modes(&self) -> Result<UndampedModes<f64>> {
        Ok(tubdrum_core::modal::undamped_modes(&self.model.mass_matrix(), &self.model.stiffness_matrix())?)
    }

    /// Names of the support elements in result order: springs first, then dampers, file order.
    pub fn support_names(&self) -> Vec<String> {
        self.scenario.springs.iter().chain(&self.scenario.dampers).map(|e| e.name.clone()).collect()
    }

    /// Probe names and points.
    pub fn probes(&self) -> &[crate::scenario::Probe] {
        &self.scenario.probes
    }

    /// The point of a probe by name.
    pub fn probe_point(&self, name: &str) -> Result<[f64; 3]> {
        self.scenario.probes.iter().find(|p| p.name == name).map(|p| p.point).ok_or_else(|| {
            let names: Vec<&str> = self.scenario.probes.iter().map(|p| p.name.as_str()).collect();
            Error::argument("output", format!("no probe named {name:?}; the machine's probes are {names:?} (or \"q\")"))
        })
    }

    /// The validated `[[balancer]]` devices (none: an empty set).
    pub fn balancers(&self) -> Result<tubdrum_core::balancer::Balancers<f64>> {
        crate::balancer::build(&self.scenario.balancers, self.scenario.drum.center)
    }

    /// System centre of mass (m₂·d)/(m₁ + m₂), m.
    pub fn center_of_mass(&self) -> [f64; 3] {
        let m = &self.model;
        let c = m.drum_center * (m.drum_mass / m.total_mass());
        [c.x, c.y, c.z]
    }
}

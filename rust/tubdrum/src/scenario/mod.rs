//! Scenario files: the TOML schema (docs/scenario.md), parsed into validated core specs.
//!
//! A [`Scenario`] keeps its source table verbatim (so `to_toml`/`to_dict` round-trip exactly) next
//! to the parsed specs. Errors name the TOML path (`spring[1].stiffness`), say what is allowed,
//! and suggest the nearest known key for a misspelt one.

pub mod cabinet;
mod path;
pub mod reader;

pub use cabinet::{CabinetSpec, FootSpec};
pub use path::{applies, parse_path, resolve, set_path, PathSeg};

use crate::error::{Error, Result};
use reader::{number, type_name, Tbl};
use toml::{Table, Value};
use tubdrum_core::element::{ElementKind, ElementSpec, FrictionSpec, Projection};
use tubdrum_core::model::{DrumSpec, StopSpec, TubSpec, UnbalanceSpec};

const TOP_KEYS: &[&str] =
    &["name", "tub", "drum", "unbalance", "spring", "damper", "probe", "operation", "environment", "balancer", "stop", "cabinet", "foot"];
const ENVIRONMENT_KEYS: &[&str] = &["gravity"];
const TUB_KEYS: &[&str] = &["mass", "inertia"];
const DRUM_KEYS: &[&str] = &["mass", "inertia", "axis", "center", "length", "radius"];
const DRUM_INERTIA_KEYS: &[&str] = &["transverse", "polar"];
const UNBALANCE_KEYS: &[&str] = &["amount", "mass", "radius", "axial", "phase_deg", "name"];
const SPRING_KEYS: &[&str] = &[
    "name", "attach", "stiffness", "lateral_stiffness", "anchor", "angle_deg", "splay", "rotation_deg", "components",
    "projection", "length", "preload",
];
const DAMPER_KEYS: &[&str] = &[
    "name", "attach", "damping", "lateral_damping", "anchor", "angle_deg", "splay", "rotation_deg", "components",
    "projection", "length", "friction", "mount_stiffness",
];
const STOP_KEYS: &[&str] = &["name", "attach", "clearance", "direction", "stiffness", "damping"];
const PROBE_KEYS: &[&str] = &["name", "point"];
const OPERATION_KEYS: &[&str] = &["speed_rpm", "profile"];
const CABINET_KEYS: &[&str] = &["mass", "inertia", "center"];
const FOOT_KEYS: &[&str] = &["name", "point", "stiffness", "damping", "friction_coefficient"];

/// Default speed range when `[operation] speed_rpm` is absent, rpm.
pub const DEFAULT_SPEED_RPM: [f64; 2] = [0.0, 1200.0];

/// A named spring or damper as given in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedElement {
    /// `name`, or `spring[i]` / `damper[i]` when absent.
    pub name: String,
    /// The element's spec (validated by the core).
    pub spec: ElementSpec,
    /// A damper's friction slider (`friction`, `mount_stiffness`); `None` for a viscous one.
    pub friction: Option<FrictionSpec>,
}

/// A named end stop.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedStop {
    /// `name`, or `stop[i]` when absent.
    pub name: String,
    /// The stop's spec (validated by the core).
    pub spec: StopSpec,
}

/// A named probe point.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// `name`, or `probe[i]` when absent.
    pub name: String,
    /// Point on the tub, m.
    pub point: [f64; 3],
}

/// `[operation]`: the default speed range and an optional spin profile.
#[derive(Clone, Debug, PartialEq)]
pub struct Operation {
    /// [min, max], rpm.
    pub speed_rpm: [f64; 2],
    /// Piecewise-linear profile: (t in s, speed in rpm), t strictly increasing.
    pub profile: Vec<(f64, f64)>,
}

/// A parsed scenario: the source table and its specs.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// The source table, verbatim.
    pub source: Table,
    /// `name`.
    pub name: Option<String>,
    /// `[tub]`.
    pub tub: TubSpec,
    /// `[drum]`.
    pub drum: DrumSpec,
    /// `[drum] length`, m.
    pub drum_length: Option<f64>,
    /// `[[unbalance]]`.
    pub unbalances: Vec<UnbalanceSpec>,
    /// `[[spring]]`.
    pub springs: Vec<NamedElement>,
    /// `[[damper]]`.
    pub dampers: Vec<NamedElement>,
    /// `[[probe]]`.
    pub probes: Vec<Probe>,
    /// `[operation]`.
    pub operation: Operation,
    /// `[environment] gravity`, m/s² along −Z (0: the paper's model, no gravity).
    pub gravity: f64,
    /// `[[balancer]]`: self-balancing devices on the drum ([`crate::balancer`]).
    pub balancers: Vec<tubdrum_core::balancer::BalancerSpec>,
    /// `[cabinet]`: the cabinet as a body on its feet ([`crate::cabinet`]); `None`: the world ends
    /// of the elements are fixed to the ground.
    pub cabinet: Option<CabinetSpec>,
    /// `[[foot]]`: the cabinet's feet on the floor.
    pub feet: Vec<FootSpec>,
    /// `[[stop]]`: end stops between the tub and the cabinet.
    pub stops: Vec<NamedStop>,
}

fn inertia(v: &Value, path: &str) -> Result<[[f64; 3]; 3]> {
    let rows = match v {
        Value::Array(a) => a,
        v => {
            return Err(Error::scenario(
                path,
                format!("expected [Jxx, Jyy, Jzz] or a 3x3 list of lists, got {}", type_name(v)),
            ))
        }
    };
    if rows.iter().all(|r| !matches!(r, Value::Array(_))) {
        let d = reader::numbers::<3>(v, path).map_err(|_| {
            Error::scenario(path, format!("expected [Jxx, Jyy, Jzz] (3 numbers) or a 3x3 list of lists, got {} entries", rows.len()))
        })?;
        return Ok([[d[0], 0.0, 0.0], [0.0, d[1], 0.0], [0.0, 0.0, d[2]]]);
    }
    if rows.len() != 3 {
        return Err(Error::scenario(
            path,
            format!("expected a 3x3 list of lists (or [Jxx, Jyy, Jzz]), got {} rows", rows.len()),
        ));
    }
    let mut out = [[0.0; 3]; 3];
    for (i, r) in rows.iter().enumerate() {
        out[i] = reader::numbers::<3>(r, &format!("{path}[{i}]"))
            .map_err(|e| Error::scenario(format!("{path}[{i}]"), format!("each row of the 3x3 inertia must be 3 numbers ({e})")))?;
    }
    Ok(out)
}

fn element(t: &Table, kind: ElementKind, index: usize) -> Result<NamedElement> {
    let (list, keys) = match kind {
        ElementKind::Spring => ("spring", SPRING_KEYS),
        ElementKind::Damper => ("damper", DAMPER_KEYS),
    };
    let r = Tbl::open(t, format!("{list}[{index}]"), keys)?;
    let projection = match r.string_opt("projection")? {
        None | Some("tensor") => Projection::Tensor,
        Some("paper") => Projection::Paper,
        Some(other) => {
            return Err(Error::scenario(
                r.at("projection"),
                format!("unknown projection {other:?}; allowed: \"tensor\" (default) or \"paper\""),
            ))
        }
    };
    let spec = ElementSpec {
        attach: r.numbers::<3>("attach", "the attachment point [x, y, z] on the tub, m")?,
        axial: r.number_opt(kind.axial_field())?,
        lateral: r.number_opt(kind.lateral_field())?,
        anchor: r.numbers_opt::<3>("anchor")?,
        angle_deg: r.number_opt("angle_deg")?,
        splay: r.number_opt("splay")?,
        rotation_deg: r.number_opt("rotation_deg")?,
        components: r.numbers_opt::<3>("components")?,
        projection,
        length: r.number_opt("length")?,
        preload: if kind == ElementKind::Spring { r.number_opt("preload")? } else { None },
    };
    for (key, v) in [("angle_deg", spec.angle_deg), ("rotation_deg", spec.rotation_deg)] {
        check_angle(&r.at(key), v)?;
    }
    let name = r.string_opt("name")?.map(str::to_string).unwrap_or_else(|| format!("{list}[{index}]"));
    let friction = match (kind, r.number_opt("friction")?, r.number_opt("mount_stiffness")?) {
        (ElementKind::Damper, Some(f), k_m) => Some(FrictionSpec { friction: f, mount_stiffness: k_m }),
        (_, None, Some(k)) => {
            return Err(tubdrum_core::ModelError::new(
                kind.item(index as u16),
                "mount_stiffness",
                tubdrum_core::ErrorKind::OnlyWithFriction,
                k,
            )
            .into())
        }
        _ => None,
    };
    // Validate now so that the error carries this entry's path.
    match &friction {
        Some(fr) => {
            tubdrum_core::element::friction_damper(&spec, fr, index as u16)?;
        }
        None => {
            tubdrum_core::element::element_geometry(&spec, kind, index as u16)?;
        }
    }
    Ok(NamedElement { name, spec, friction })
}

fn stop(t: &Table, index: usize) -> Result<NamedStop> {
    let r = Tbl::open(t, format!("stop[{index}]"), STOP_KEYS)?;
    let name = r.string_opt("name")?.map(str::to_string).unwrap_or_else(|| format!("stop[{index}]"));
    let direction = match r.get("direction") {
        None => {
            return Err(Error::scenario(
                r.at("direction"),
                "missing; required: \"radial\" (the stop point's displacement in the world XZ plane) or [dx, dy, dz], a vector from the stop point towards the wall",
            ))
        }
        Some(Value::String(s)) if s == "radial" => None,
        Some(Value::String(s)) => {
            return Err(Error::scenario(
                r.at("direction"),
                format!("unknown direction {s:?}; allowed: \"radial\" or a vector [dx, dy, dz] towards the wall"),
            ))
        }
        Some(v @ Value::Array(_)) => Some(reader::numbers::<3>(v, &r.at("direction"))?),
        Some(v) => {
            return Err(Error::scenario(
                r.at("direction"),
                format!("expected \"radial\" or a vector [dx, dy, dz] towards the wall, got {}", type_name(v)),
            ))
        }
    };
    let spec = StopSpec {
        attach: r.numbers::<3>("attach", "the stop point [x, y, z] on the tub, m")?,
        clearance: r.number("clearance", "the gap to the cabinet in the drawn configuration, m (> 0)")?,
        direction,
        stiffness: r.number("stiffness", "the contact stiffness k_c > 0, N/m")?,
        damping: r.number_opt("damping")?.unwrap_or(0.0),
    };
    Ok(NamedStop { name, spec })
}

/// Largest angle magnitude a file may give, degrees: beyond one turn an angle is a typing error,
/// and at 1e25° the angle has no significant digits left once reduced to a turn.
const MAX_ANGLE_DEG: f64 = 360.0;

/// A finite angle beyond ±[`MAX_ANGLE_DEG`] is refused (non-finite ones are the core's to refuse).
fn check_angle(path: &str, v: Option<f64>) -> Result<()> {
    match v {
        Some(x) if x.is_finite() && x.abs() > MAX_ANGLE_DEG => {
            Err(Error::scenario(path, format!("must be within ±{MAX_ANGLE_DEG} degrees (got {x:?})")))
        }
        _ => Ok(()),
    }
}

/// Highest speed a file may give, rpm: the core's validated range MAX_SPEED (rad/s) × 30/π.
const MAX_SPEED_RPM: f64 = tubdrum_core::error::MAX_SPEED * 30.0 / core::f64::consts::PI;

fn speed_too_large(path: &str, rpm: f64) -> Error {
    Error::scenario(
        path,
        format!("{rpm:?} rpm is above the validated range (at most {MAX_SPEED_RPM:.0} rpm = {:e} rad/s)", tubdrum_core::error::MAX_SPEED),
    )
}

/// `[drum] inertia = {transverse, polar}`. Both are required when the drum has mass (a massive
/// drum without J_p would silently lose the gyroscopic coupling); an empty drum (mass 0) may omit
/// them, and they are then 0.
fn drum_inertia(dr: &Tbl<'_>, drum_mass: f64) -> Result<(f64, f64)> {
    let it = dr.table_opt("inertia")?;
    let ir = match it {
        Some(t) => Some(Tbl::open(t, "drum.inertia", DRUM_INERTIA_KEYS)?),
        None => None,
    };
    let mut out = [0.0; 2];
    for (o, key) in out.iter_mut().zip(["transverse", "polar"]) {
        let v = match &ir {
            Some(r) => r.number_opt(key)?,
            None => None,
        };
        *o = match v {
            Some(x) => x,
            None if drum_mass > 0.0 => {
                return Err(Error::scenario(
                    format!("drum.inertia.{key}"),
                    format!(
                        "missing; required when drum.mass > 0: the drum's {} moment of inertia about its centre of mass, kg m^2 (>= 0; write 0.0 to neglect it)",
                        if key == "polar" { "polar (spin-axis)" } else { "transverse" }
                    ),
                ))
            }
            None => 0.0,
        };
    }
    Ok((out[0], out[1]))
}

impl Scenario {
    /// Parses TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let table: Table = text.parse::<Table>().map_err(|e| {
            let msg = e.to_string();
            Error::scenario("", format!("not valid TOML: {}", msg.trim()))
        })?;
        Self::from_table(table)
    }

    /// Parses an already-parsed table (the same schema as a file; used for Python dicts).
    pub fn from_table(table: Table) -> Result<Self> {
        let top = Tbl::open(&table, "", TOP_KEYS)?;
        let name = top.string_opt("name")?.map(str::to_string);

        let tub_t = top
            .table_opt("tub")?
            .ok_or_else(|| Error::scenario("tub", "missing table [tub]; required: mass (kg) and inertia (kg m^2)"))?;
        let tr = Tbl::open(tub_t, "tub", TUB_KEYS)?;
        let tub = TubSpec {
            mass: tr.number("mass", "the tub's mass m1 > 0, kg")?,
            inertia: inertia(
                tr.get("inertia").ok_or_else(|| {
                    Error::scenario("tub.inertia", "missing; required: [Jxx, Jyy, Jzz] or a 3x3 list, kg m^2")
                })?,
                "tub.inertia",
            )?,
        };

        let drum_t = top
            .table_opt("drum")?
            .ok_or_else(|| Error::scenario("drum", "missing table [drum]; required: mass (kg), inertia = {transverse, polar}"))?;
        let dr = Tbl::open(drum_t, "drum", DRUM_KEYS)?;
        let drum_mass = dr.number("mass", "the loaded drum's mass m2 >= 0, kg")?;
        let (transverse, polar) = drum_inertia(&dr, drum_mass)?;
        let drum = DrumSpec {
            mass: drum_mass,
            transverse_inertia: transverse,
            polar_inertia: polar,
            axis: dr.numbers_opt::<2>("axis")?.unwrap_or([0.0, 0.0]),
            center: dr.number_opt("center")?.unwrap_or(0.0),
            radius: dr.number_opt("radius")?,
        };
        let drum_length = dr.number_opt("length")?;
        if let Some(l) = drum_length {
            if !(l.is_finite() && l > 0.0) {
                return Err(Error::scenario("drum.length", format!("must be a finite number > 0 (got {l:?})")));
            }
        }

        let mut unbalances = Vec::new();
        for (i, t) in top.tables("unbalance")?.into_iter().enumerate() {
            let r = Tbl::open(t, format!("unbalance[{i}]"), UNBALANCE_KEYS)?;
            r.string_opt("name")?;
            check_angle(&r.at("phase_deg"), r.number_opt("phase_deg")?)?;
            unbalances.push(UnbalanceSpec {
                amount: r.number_opt("amount")?,
                mass: r.number_opt("mass")?,
                radius: r.number_opt("radius")?,
                axial: r.number_opt("axial")?,
                phase_deg: r.number_opt("phase_deg")?.unwrap_or(0.0),
            });
        }
        let springs = top
            .tables("spring")?
            .into_iter()
            .enumerate()
            .map(|(i, t)| element(t, ElementKind::Spring, i))
            .collect::<Result<Vec<_>>>()?;
        let dampers = top
            .tables("damper")?
            .into_iter()
            .enumerate()
            .map(|(i, t)| element(t, ElementKind::Damper, i))
            .collect::<Result<Vec<_>>>()?;
        let stops = top
            .tables("stop")?
            .into_iter()
            .enumerate()
            .map(|(i, t)| stop(t, i))
            .collect::<Result<Vec<_>>>()?;
        let mut probes = Vec::new();
        for (i, t) in top.tables("probe")?.into_iter().enumerate() {
            let r = Tbl::open(t, format!("probe[{i}]"), PROBE_KEYS)?;
            let name = r.string_opt("name")?.map(str::to_string).unwrap_or_else(|| format!("probe[{i}]"));
            if probes.iter().any(|p: &Probe| p.name == name) {
                return Err(Error::scenario(r.at("name"), format!("duplicate probe name {name:?}; names must be unique")));
            }
            probes.push(Probe { name, point: r.numbers::<3>("point", "the point [x, y, z] on the tub, m")? });
        }

        let operation = match top.table_opt("operation")? {
            None => Operation { speed_rpm: DEFAULT_SPEED_RPM, profile: Vec::new() },
            Some(ot) => {
                let r = Tbl::open(ot, "operation", OPERATION_KEYS)?;
                let speed_rpm = r.numbers_opt::<2>("speed_rpm")?.unwrap_or(DEFAULT_SPEED_RPM);
                if !(speed_rpm.iter().all(|s| s.is_finite() && *s >= 0.0) && speed_rpm[0] < speed_rpm[1]) {
                    return Err(Error::scenario(
                        "operation.speed_rpm",
                        format!("must be [min, max] with 0 <= min < max, finite (got {speed_rpm:?})"),
                    ));
                }
                if speed_rpm[1] > MAX_SPEED_RPM {
                    return Err(speed_too_large("operation.speed_rpm[1]", speed_rpm[1]));
                }
                let mut profile = Vec::new();
                if let Some(v) = r.get("profile") {
                    let rows = match v {
                        Value::Array(a) if !a.is_empty() => a,
                        v => {
                            return Err(Error::scenario(
                                "operation.profile",
                                format!("expected a non-empty list of [t_s, rpm] pairs, got {}", type_name(v)),
                            ))
                        }
                    };
                    if rows.len() > tubdrum_core::profile::MAX_KNOTS {
                        return Err(Error::scenario(
                            "operation.profile",
                            format!("at most {} [t_s, rpm] pairs are allowed (got {})", tubdrum_core::profile::MAX_KNOTS, rows.len()),
                        ));
                    }
                    for (i, row) in rows.iter().enumerate() {
                        let p = format!("operation.profile[{i}]");
                        let [t, n] = reader::numbers::<2>(row, &p)?;
                        if !(t.is_finite() && n.is_finite() && t >= 0.0 && n >= 0.0) {
                            return Err(Error::scenario(p, format!("t and rpm must be finite and >= 0 (got [{t:?}, {n:?}])")));
                        }
                        if n > MAX_SPEED_RPM {
                            return Err(speed_too_large(&format!("{p}[1]"), n));
                        }
                        if let Some(&(t0, _)) = profile.last() {
                            if t <= t0 {
                                return Err(Error::scenario(p, format!("times must increase strictly (got {t:?} after {t0:?})")));
                            }
                        }
                        profile.push((t, n));
                    }
                }
                Operation { speed_rpm, profile }
            }
        };

        let gravity = match top.table_opt("environment")? {
            None => 0.0,
            Some(et) => {
                let r = Tbl::open(et, "environment", ENVIRONMENT_KEYS)?;
                r.number_opt("gravity")?.unwrap_or(0.0)
            }
        };

        let balancers = top
            .tables("balancer")?
            .into_iter()
            .enumerate()
            .map(|(i, t)| crate::balancer::parse(t, i))
            .collect::<Result<Vec<_>>>()?;
        crate::balancer::build(&balancers, drum.center)?;

        let cabinet_spec = top.table_opt("cabinet")?.map(cabinet::parse_cabinet).transpose()?;
        let feet = top
            .tables("foot")?
            .into_iter()
            .enumerate()
            .map(|(i, t)| cabinet::parse_foot(t, i))
            .collect::<Result<Vec<_>>>()?;
        let tub_drum = tub.mass + drum.mass;
        let com = [drum.mass * drum.axis[0] / tub_drum, drum.mass * drum.center / tub_drum, drum.mass * drum.axis[1] / tub_drum];
        cabinet::check_layout(cabinet_spec.as_ref(), &feet, tub_drum, com)?;

        let scenario = Scenario {
            source: table,
            name,
            tub,
            drum,
            drum_length,
            unbalances,
            springs,
            dampers,
            probes,
            operation,
            gravity,
            balancers,
            cabinet: cabinet_spec,
            feet,
            stops,
        };
        // Full validation through the core, so that every error surfaces at load time; with
        // lengths and constants bounded the matrices cannot overflow, checked here as a safety net.
        let model = scenario.build_model::<f64>()?;
        let (m, a, d) = (model.mass_matrix(), model.stiffness_matrix(), model.damping_matrix());
        if !m.iter().chain(a.iter()).chain(d.iter()).all(|v| v.is_finite()) {
            return Err(Error::scenario("", "the machine's matrices overflow: a length or constant is too large"));
        }
        if scenario.cabinet.is_some() {
            // the cabinet's rules that need the model: world ends, positive static foot loads
            crate::cabinet::CabinetSystem::new(&scenario, &model)?;
        }
        Ok(scenario)
    }

    /// Builds the validated core model in precision `T`.
    pub fn build_model<T: tubdrum_core::Real>(&self) -> Result<tubdrum_core::Machine<T>> {
        let mut b = tubdrum_core::MachineBuilder::<T>::new(&self.tub, &self.drum)?;
        for u in &self.unbalances {
            b.add_unbalance(u)?;
        }
        for s in &self.springs {
            b.add_spring(&s.spec)?;
        }
        for d in &self.dampers {
            match &d.friction {
                Some(fr) => b.add_friction_damper(&d.spec, fr)?,
                None => b.add_damper(&d.spec)?,
            };
        }
        for s in &self.stops {
            b.add_stop(&s.spec)?;
        }
        for p in &self.probes {
            b.add_probe(p.point)?;
        }
        b.set_gravity(self.gravity)?;
        Ok(b.build()?)
    }

    /// The source as TOML text (parses back to an identical scenario).
    pub fn to_toml_string(&self) -> Result<String> {
        toml::to_string(&self.source).map_err(|e| Error::Numerical(format!("cannot write TOML: {e}")))
    }

    /// The concrete paths `path` names in this scenario and their values (see [`path::resolve`]):
    /// `[*]` expands to the entries that set the field. Errors name `field`.
    pub fn resolve_path(&self, path: &str, field: &str) -> Result<Vec<(String, Option<Value>)>> {
        path::resolve(&self.source, path, field)
    }

    /// A copy with values replaced at the given paths (`drum.center`, `spring[0].rotation_deg`,
    /// `spring[*].stiffness` for every entry alike), validated like a file.
    pub fn with_changes(&self, changes: &[(String, Value)]) -> Result<Self> {
        let mut table = self.source.clone();
        for (p, v) in changes {
            let segs = parse_path(p)?;
            set_path(&mut table, &segs, v, p)?;
        }
        Self::from_table(table)
    }

    /// `true` when any element uses the paper projection (results should say so).
    pub fn uses_paper_projection(&self) -> bool {
        self.springs.iter().chain(&self.dampers).any(|e| e.spec.projection == Projection::Paper)
    }
}

/// A scalar number at `path` of a value tree (for checks and sweeps).
pub fn number_at(v: &Value, path: &str) -> Result<f64> {
    number(v, path)
}

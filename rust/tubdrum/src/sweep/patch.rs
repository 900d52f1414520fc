//! Change paths compiled once into direct patches of the parsed specs (the fast path), with
//! `with_changes` on the source table for everything else (the slow path, and its error messages).

use crate::error::Result;

use crate::scenario::{parse_path, PathSeg, Scenario};

use toml::Value;
use tubdrum_core::element::ElementSpec;

use tubdrum_core::model::{DrumSpec, TubSpec, UnbalanceSpec};

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum List {
    Spring,
    Damper,
}

/// A numeric field of the parsed specs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Field {
    TubMass,
    DrumMass,
    DrumTransverse,
    DrumPolar,
    DrumAxis(Option<usize>),
    DrumCenter,
    DrumRadius,
    UnbAmount(usize),
    UnbMass(usize),
    UnbRadius(usize),
    UnbAxial(usize),
    UnbPhase(usize),
    ElAxial(List, usize),
    ElLateral(List, usize),
    ElAngle(List, usize),
    ElSplay(List, usize),
    ElRotation(List, usize),
    ElAttach(List, usize, Option<usize>),
    ElAnchor(List, usize, Option<usize>),
    ElComponents(List, usize, Option<usize>),
    ProbePoint(usize, Option<usize>),
}

impl Field {
    /// Components the value must have: 1 for a scalar, 2 or 3 for a whole vector.
    pub(super) fn width(&self) -> usize {
        match self {
            Field::DrumAxis(None) => 2,
            Field::ElAttach(_, _, None)
            | Field::ElAnchor(_, _, None)
            | Field::ElComponents(_, _, None)
            | Field::ProbePoint(_, None) => 3,
            _ => 1,
        }
    }
}

/// The parsed specs of a scenario: what the core builder needs.
#[derive(Clone, Debug)]
pub(super) struct Specs {
    pub(super) tub: TubSpec,
    pub(super) drum: DrumSpec,
    pub(super) unbalances: Vec<UnbalanceSpec>,
    pub(super) springs: Vec<ElementSpec>,
    pub(super) dampers: Vec<ElementSpec>,
    pub(super) probes: Vec<[f64; 3]>,
    pub(super) gravity: f64,
}

impl Specs {
    pub(super) fn of(sc: &Scenario) -> Self {
        Specs {
            tub: sc.tub,
            drum: sc.drum,
            unbalances: sc.unbalances.clone(),
            springs: sc.springs.iter().map(|e| e.spec).collect(),
            dampers: sc.dampers.iter().map(|e| e.spec).collect(),
            probes: sc.probes.iter().map(|p| p.point).collect(),
            gravity: sc.gravity,
        }
    }

    pub(super) fn copy_from(&mut self, o: &Specs) {
        self.tub = o.tub;
        self.drum = o.drum;
        self.unbalances.clone_from(&o.unbalances);
        self.springs.clone_from(&o.springs);
        self.dampers.clone_from(&o.dampers);
        self.probes.clone_from(&o.probes);
        self.gravity = o.gravity;
    }

    pub(super) fn build(&self) -> Result<tubdrum_core::Machine<f64>> {
        let mut b = tubdrum_core::MachineBuilder::<f64>::new(&self.tub, &self.drum)?;
        for u in &self.unbalances {
            b.add_unbalance(u)?;
        }
        for s in &self.springs {
            b.add_spring(s)?;
        }
        for d in &self.dampers {
            b.add_damper(d)?;
        }
        for p in &self.probes {
            b.add_probe(*p)?;
        }
        b.set_gravity(self.gravity)?;
        Ok(b.build()?)
    }

    pub(super) fn list(&mut self, l: List) -> &mut Vec<ElementSpec> {
        match l {
            List::Spring => &mut self.springs,
            List::Damper => &mut self.dampers,
        }
    }

    /// Applies `v` (width components) to `f`. Indices were checked at compile time.
    pub(super) fn apply(&mut self, f: Field, v: &[f64]) {
        let s = v.first().copied().unwrap_or(f64::NAN);
        let set = |dst: &mut [f64], j: Option<usize>| match j {
            Some(j) => {
                if let Some(d) = dst.get_mut(j) {
                    *d = s;
                }
            }
            None => {
                for (d, x) in dst.iter_mut().zip(v) {
                    *d = *x;
                }
            }
        };
        match f {
            Field::TubMass => self.tub.mass = s,
            Field::DrumMass => self.drum.mass = s,
            Field::DrumTransverse => self.drum.transverse_inertia = s,
            Field::DrumPolar => self.drum.polar_inertia = s,
            Field::DrumAxis(j) => set(&mut self.drum.axis, j),
            Field::DrumCenter => self.drum.center = s,
            Field::DrumRadius => self.drum.radius = Some(s),
            Field::UnbAmount(i) | Field::UnbMass(i) | Field::UnbRadius(i) | Field::UnbAxial(i) | Field::UnbPhase(i) => {
                if let Some(u) = self.unbalances.get_mut(i) {
                    match f {
                        Field::UnbAmount(_) => u.amount = Some(s),
                        Field::UnbMass(_) => u.mass = Some(s),
                        Field::UnbRadius(_) => u.radius = Some(s),
                        Field::UnbAxial(_) => u.axial = Some(s),
                        _ => u.phase_deg = s,
                    }
                }
            }
            Field::ElAxial(l, i)
            | Field::ElLateral(l, i)
            | Field::ElAngle(l, i)
            | Field::ElSplay(l, i)
            | Field::ElRotation(l, i) => {
                if let Some(e) = self.list(l).get_mut(i) {
                    match f {
                        Field::ElAxial(..) => e.axial = Some(s),
                        Field::ElLateral(..) => e.lateral = Some(s),
                        Field::ElAngle(..) => e.angle_deg = Some(s),
                        Field::ElSplay(..) => e.splay = Some(s),
                        _ => e.rotation_deg = Some(s),
                    }
                }
            }
            Field::ElAttach(l, i, j) => {
                if let Some(e) = self.list(l).get_mut(i) {
                    set(&mut e.attach, j)
                }
            }
            Field::ElAnchor(l, i, j) => {
                if let Some(e) = self.list(l).get_mut(i) {
                    match (&mut e.anchor, j) {
                        (Some(a), _) => set(a, j),
                        (None, None) => {
                            let mut a = [0.0; 3];
                            set(&mut a, None);
                            e.anchor = Some(a);
                        }
                        (None, Some(_)) => {}
                    }
                }
            }
            Field::ElComponents(l, i, j) => {
                if let Some(e) = self.list(l).get_mut(i) {
                    match (&mut e.components, j) {
                        (Some(a), _) => set(a, j),
                        (None, None) => {
                            let mut a = [0.0; 3];
                            set(&mut a, None);
                            e.components = Some(a);
                        }
                        (None, Some(_)) => {}
                    }
                }
            }
            Field::ProbePoint(i, j) => {
                if let Some(p) = self.probes.get_mut(i) {
                    set(p, j)
                }
            }
        }
    }
}

/// Compiles a change path to the spec fields it sets, or `None` when it needs the slow path
/// (which then reports any error in the path itself).
pub(super) fn compile(sc: &Scenario, path: &str) -> Option<Vec<Field>> {
    let segs = parse_path(path).ok()?;
    let key = |i: usize| match segs.get(i) {
        Some(PathSeg::Key(k)) => Some(k.as_str()),
        _ => None,
    };
    // Entries addressed by segs[1] ([i] or [*]) in a list of length n.
    let entries = |n: usize| -> Option<Vec<usize>> {
        match segs.get(1)? {
            PathSeg::Index(i) if *i < n => Some(vec![*i]),
            PathSeg::All => Some((0..n).collect()),
            _ => None,
        }
    };
    // Optional trailing [j] after the field key at position p (vector component).
    let comp = |p: usize, width: usize| -> Option<Option<usize>> {
        match (segs.get(p), segs.len()) {
            (None, _) => Some(None),
            (Some(PathSeg::Index(j)), len) if *j < width && len == p + 1 => Some(Some(*j)),
            _ => None,
        }
    };
    let top = key(0)?;
    match top {
        "tub" => match (key(1)?, segs.len()) {
            ("mass", 2) => Some(vec![Field::TubMass]),
            _ => None,
        },
        "drum" => {
            let f = match key(1)? {
                "mass" if segs.len() == 2 => Field::DrumMass,
                "center" if segs.len() == 2 => Field::DrumCenter,
                "radius" if segs.len() == 2 => Field::DrumRadius,
                "axis" => Field::DrumAxis(comp(2, 2)?),
                "inertia" => match (key(2)?, segs.len()) {
                    ("transverse", 3) => Field::DrumTransverse,
                    ("polar", 3) => Field::DrumPolar,
                    _ => return None,
                },
                _ => return None,
            };
            Some(vec![f])
        }
        "unbalance" => {
            let idx = entries(sc.unbalances.len())?;
            if segs.len() != 3 {
                return None;
            }
            let mk: fn(usize) -> Field = match key(2)? {
                "amount" => Field::UnbAmount,
                "mass" => Field::UnbMass,
                "radius" => Field::UnbRadius,
                "axial" => Field::UnbAxial,
                "phase_deg" => Field::UnbPhase,
                _ => return None,
            };
            Some(idx.into_iter().map(mk).collect())
        }
        "spring" | "damper" => {
            let (list, specs, axial, lateral) = if top == "spring" {
                (List::Spring, &sc.springs, "stiffness", "lateral_stiffness")
            } else {
                (List::Damper, &sc.dampers, "damping", "lateral_damping")
            };
            let idx = entries(specs.len())?;
            let k = key(2)?;
            let scalar = segs.len() == 3;
            let mut out = Vec::new();
            for i in idx {
                let e = &specs.get(i)?.spec;
                let f = match k {
                    _ if k == axial && scalar => Field::ElAxial(list, i),
                    _ if k == lateral && scalar => Field::ElLateral(list, i),
                    "angle_deg" if scalar => Field::ElAngle(list, i),
                    "splay" if scalar => Field::ElSplay(list, i),
                    "rotation_deg" if scalar => Field::ElRotation(list, i),
                    "attach" => Field::ElAttach(list, i, comp(3, 3)?),
                    "anchor" => {
                        let j = comp(3, 3)?;
                        if j.is_some() && e.anchor.is_none() {
                            return None;
                        }
                        Field::ElAnchor(list, i, j)
                    }
                    "components" => {
                        let j = comp(3, 3)?;
                        if j.is_some() && e.components.is_none() {
                            return None;
                        }
                        Field::ElComponents(list, i, j)
                    }
                    _ => return None,
                };
                out.push(f);
            }
            Some(out)
        }
        "probe" => {
            let idx = entries(sc.probes.len())?;
            if key(2)? != "point" {
                return None;
            }
            let j = comp(3, 3)?;
            Some(idx.into_iter().map(|i| Field::ProbePoint(i, j)).collect())
        }
        _ => None,
    }
}

/// The numbers of a value for a field of `width` components, or `None` (slow path).
pub(super) fn numbers_of(v: &Value, width: usize) -> Option<[f64; 3]> {
    let num = |v: &Value| match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let mut out = [0.0; 3];
    if width == 1 {
        out[0] = num(v)?;
        return Some(out);
    }
    match v {
        Value::Array(a) if a.len() == width => {
            for (o, x) in out.iter_mut().zip(a) {
                *o = num(x)?;
            }
            Some(out)
        }
        _ => None,
    }
}

/// One column (path) compiled against the base scenario.
pub(super) struct Column {
    pub(super) path: String,
    /// Concrete paths the column sets (a `[*]` path expanded, see [`expand_all`]).
    pub(super) subpaths: Vec<String>,
    pub(super) fields: Option<Vec<Field>>,
}

/// `list[*].field...` → the entries of `list` whose form takes `field`, all alike: the same rule as
/// [`crate::Scenario::with_changes`] ([`crate::scenario::applies`]); when no entry takes it, the
/// path is kept as it is (and `with_changes` reports that it applies to no entry).
///
/// Why: on a machine that mixes element forms (the reference's door bellows is given by
/// `components`), `spring[*].rotation_deg` or `spring[*].stiffness` would otherwise give the
/// bellows a field its form does not allow.
pub fn expand_all(sc: &Scenario, path: &str) -> Vec<String> {
    let segs = match parse_path(path) {
        Ok(s) => s,
        Err(_) => return vec![path.to_string()],
    };
    if let (Some(PathSeg::Key(list)), Some(PathSeg::All), Some(PathSeg::Key(field))) = (segs.first(), segs.get(1), segs.get(2)) {
        if let Some(Value::Array(items)) = sc.source.get(list) {
            let idx: Vec<usize> = items
                .iter()
                .enumerate()
                .filter(|(_, v)| matches!(v, Value::Table(t) if crate::scenario::applies(t, field)))
                .map(|(i, _)| i)
                .collect();
            if !idx.is_empty() {
                return idx.into_iter().map(|i| path.replacen("[*]", &format!("[{i}]"), 1)).collect();
            }
        }
    }
    vec![path.to_string()]
}

/// Whether `path` (with `[*]` expanded as in [`expand_all`]) takes the fast path of compiled spec
/// patches on this scenario (a diagnostic: both paths give the same machine).
pub fn is_fast_path(sc: &Scenario, path: &str) -> bool {
    column(sc, path).fields.is_some()
}

pub(super) fn column(sc: &Scenario, path: &str) -> Column {
    let subpaths = expand_all(sc, path);
    let mut fields = Some(Vec::new());
    for p in &subpaths {
        match (compile(sc, p), fields.as_mut()) {
            (Some(f), Some(all)) => all.extend(f),
            _ => fields = None,
        }
    }
    Column { path: path.to_string(), subpaths, fields }
}

impl Column {
    /// The fast patch of a value, when there is one.
    pub(super) fn patch(&self, v: &Value) -> Option<[f64; 3]> {
        let fields = self.fields.as_ref()?;
        let w = fields.first().map(|f| f.width()).unwrap_or(1);
        if fields.iter().any(|f| f.width() != w) {
            return None;
        }
        numbers_of(v, w)
    }
}

/// A value prepared for a column: a fast patch or the raw value for the slow path.
#[derive(Clone, Debug)]
pub(super) enum Prepared {
    Fast([f64; 3]),
    Slow(Value),
}

pub(super) fn prepare(col: &Column, v: &Value) -> Prepared {
    match col.patch(v) {
        Some(n) => Prepared::Fast(n),
        None => Prepared::Slow(v.clone()),
    }
}

pub(super) fn prepared_value(p: &Prepared, width: usize) -> Value {
    match p {
        Prepared::Slow(v) => v.clone(),
        Prepared::Fast(n) if width == 1 => Value::Float(n[0]),
        Prepared::Fast(n) => Value::Array(n.iter().take(width).map(|x| Value::Float(*x)).collect()),
    }
}


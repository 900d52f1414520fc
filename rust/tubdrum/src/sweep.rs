//! Many variants × many speeds, reduced on the fly (grid sweeps, explicit variant lists, Monte Carlo
//! samples).
//!
//! A variant is the base scenario with values assigned to change paths (the paths of
//! [`crate::Scenario::with_changes`]; `list[*].field` sets every entry that sets `field` alike,
//! see [`expand_all`]). Paths are compiled once: a numeric field that the core
//! builder validates (masses, inertias of the drum, positions, constants, angles, unbalances,
//! probe points) becomes a direct patch of the parsed specs, so building a variant costs a copy of
//! a few specs and one pass through [`tubdrum_core::MachineBuilder`] (full validation, no TOML).
//! Anything else (strings, `tub.inertia`, `drum.length`, unknown keys, absent lists) takes the
//! slow path, `with_changes` on the source table, which also produces the proper error message.
//! Both paths give the same machine (tested).
//!
//! Variants are solved in chunks in parallel (rayon); each variant's result depends only on the
//! variant, so results are bitwise identical whatever the chunk size or the thread count.
//! Reductions per output direction: `Max` (largest 0-peak amplitude over the speeds and the speed
//! where it occurs, first occurrence on ties), `At(ω)` (the amplitude at one speed), `Full` (every
//! complex amplitude, n × k × dim, only when asked and refused up front when too large).

use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::harmonic::{check_speeds, solve_error, with_best_simd, LanesOp, PointMap};
use crate::machine::Machine;
use crate::scenario::{parse_path, PathSeg, Scenario};
use rayon::prelude::*;
use toml::Value;
use tubdrum_core::element::ElementSpec;
use tubdrum_core::harmonic::SteadyStateKernel;
use tubdrum_core::model::{DrumSpec, TubSpec, UnbalanceSpec};
use tubdrum_core::{Complex, Vec3};

/// What is evaluated at every speed.
#[derive(Clone, Debug, PartialEq)]
pub enum Output {
    /// The six coordinates q (m, rad): dim 6.
    Q,
    /// A probe by index in the scenario's `[[probe]]` list (follows changes of its point): dim 3.
    Probe(usize),
    /// A fixed tub point (m): dim 3.
    Point([f64; 3]),
}

impl Output {
    /// Number of directions per speed.
    pub fn dim(&self) -> usize {
        match self {
            Output::Q => 6,
            _ => 3,
        }
    }
}

/// How the speeds are reduced per variant and direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reduce {
    /// Largest 0-peak amplitude over the speeds, and the speed (rad/s) where it occurs.
    Max,
    /// 0-peak amplitude at this speed (rad/s); the speed list is not used.
    At(f64),
    /// Every complex amplitude (n × k × dim).
    Full,
}

/// The variants to evaluate, over `paths`.
#[derive(Clone, Debug)]
pub enum Variants {
    /// All combinations of the values of each path (first path slowest, last fastest).
    Grid(Vec<Vec<Value>>),
    /// Explicit variants: one value per path each.
    Rows(Vec<Vec<Value>>),
    /// Numeric samples, row-major n × paths.len() (Monte Carlo).
    Samples(Vec<f64>),
}

/// Reduced results of a sweep.
#[derive(Clone, Debug, Default)]
pub struct SweepResult {
    /// Number of variants.
    pub n: usize,
    /// Directions per speed (3 at a point, 6 for q).
    pub dim: usize,
    /// n × dim reduced 0-peak amplitudes (m or rad), row-major; empty for `Full`.
    pub values: Vec<f64>,
    /// n × dim speed (rad/s) of each maximum (`Max`), or the evaluation speed (`At`).
    pub at_speed: Vec<f64>,
    /// n × k × dim complex amplitudes (`Full` only).
    pub full: Vec<Complex<f64>>,
}

/// Default largest `Full` result, bytes.
pub const DEFAULT_MAX_BYTES: f64 = 1.0e9;
/// Default variants per parallel task.
pub const DEFAULT_CHUNK: usize = 64;

// ---------------------------------------------------------------------------------- fast patches

#[derive(Clone, Copy, Debug, PartialEq)]
enum List {
    Spring,
    Damper,
}

/// A numeric field of the parsed specs.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Field {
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
    fn width(&self) -> usize {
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
struct Specs {
    tub: TubSpec,
    drum: DrumSpec,
    unbalances: Vec<UnbalanceSpec>,
    springs: Vec<ElementSpec>,
    dampers: Vec<ElementSpec>,
    probes: Vec<[f64; 3]>,
    gravity: f64,
}

impl Specs {
    fn of(sc: &Scenario) -> Self {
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

    fn copy_from(&mut self, o: &Specs) {
        self.tub = o.tub;
        self.drum = o.drum;
        self.unbalances.clone_from(&o.unbalances);
        self.springs.clone_from(&o.springs);
        self.dampers.clone_from(&o.dampers);
        self.probes.clone_from(&o.probes);
        self.gravity = o.gravity;
    }

    fn build(&self) -> Result<tubdrum_core::Machine<f64>> {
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

    fn list(&mut self, l: List) -> &mut Vec<ElementSpec> {
        match l {
            List::Spring => &mut self.springs,
            List::Damper => &mut self.dampers,
        }
    }

    /// Applies `v` (width components) to `f`. Indices were checked at compile time.
    fn apply(&mut self, f: Field, v: &[f64]) {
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
fn compile(sc: &Scenario, path: &str) -> Option<Vec<Field>> {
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
fn numbers_of(v: &Value, width: usize) -> Option<[f64; 3]> {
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
struct Column {
    path: String,
    /// Concrete paths the column sets (a `[*]` path expanded, see [`expand_all`]).
    subpaths: Vec<String>,
    fields: Option<Vec<Field>>,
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

fn column(sc: &Scenario, path: &str) -> Column {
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
    fn patch(&self, v: &Value) -> Option<[f64; 3]> {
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
enum Prepared {
    Fast([f64; 3]),
    Slow(Value),
}

fn prepare(col: &Column, v: &Value) -> Prepared {
    match col.patch(v) {
        Some(n) => Prepared::Fast(n),
        None => Prepared::Slow(v.clone()),
    }
}

fn prepared_value(p: &Prepared, width: usize) -> Value {
    match p {
        Prepared::Slow(v) => v.clone(),
        Prepared::Fast(n) if width == 1 => Value::Float(n[0]),
        Prepared::Fast(n) => Value::Array(n.iter().take(width).map(|x| Value::Float(*x)).collect()),
    }
}

/// Everything a worker needs to build variant `i`.
struct Plan<'a> {
    base: &'a Machine,
    base_specs: Specs,
    columns: Vec<Column>,
    /// Grid: per column, its prepared values; Rows: per variant × column; Samples: none.
    prepared: Vec<Vec<Prepared>>,
    samples: &'a [f64],
    kind: u8,
    radix: Vec<usize>,
}

impl Plan<'_> {
    fn value(&self, i: usize, c: usize) -> Prepared {
        match self.kind {
            0 => {
                // mixed radix, last column fastest
                let mut rest = i;
                for cc in (c + 1..self.columns.len()).rev() {
                    rest /= self.radix[cc].max(1);
                }
                let j = rest % self.radix[c].max(1);
                self.prepared[c][j].clone()
            }
            1 => self.prepared[i][c].clone(),
            _ => {
                let x = self.samples[i * self.columns.len() + c];
                if self.columns[c].fields.is_some() {
                    Prepared::Fast([x, 0.0, 0.0])
                } else {
                    Prepared::Slow(Value::Float(x))
                }
            }
        }
    }

    fn describe(&self, i: usize) -> String {
        let parts: Vec<String> = (0..self.columns.len())
            .map(|c| {
                let w = self.columns[c].fields.as_ref().and_then(|f| f.first()).map(|f| f.width()).unwrap_or(1);
                format!("{} = {}", self.columns[c].path, prepared_value(&self.value(i, c), w))
            })
            .collect();
        format!("variant {i} ({})", parts.join(", "))
    }

    /// Builds variant `i` into `scratch` and returns its model.
    fn build(&self, i: usize, scratch: &mut Specs) -> Result<tubdrum_core::Machine<f64>> {
        scratch.copy_from(&self.base_specs);
        let mut slow = false;
        for c in 0..self.columns.len() {
            match self.value(i, c) {
                Prepared::Fast(n) => {
                    if let Some(fields) = &self.columns[c].fields {
                        for f in fields {
                            scratch.apply(*f, &n[..f.width()]);
                        }
                    }
                }
                Prepared::Slow(_) => slow = true,
            }
        }
        let wrap = |e: Error| match e {
            Error::Scenario { path, message } => Error::scenario(path, format!("{message} (in {})", self.describe(i))),
            Error::Argument { name, message } => Error::argument(name, format!("{message} (in {})", self.describe(i))),
            other => other,
        };
        if slow {
            let mut changes: Vec<(String, Value)> = Vec::new();
            for (c, col) in self.columns.iter().enumerate() {
                let w = col.fields.as_ref().and_then(|f| f.first()).map(|f| f.width()).unwrap_or(1);
                let v = prepared_value(&self.value(i, c), w);
                for p in &col.subpaths {
                    changes.push((p.clone(), v.clone()));
                }
            }
            let sc = self.base.scenario.with_changes(&changes).map_err(wrap)?;
            *scratch = Specs::of(&sc);
        }
        scratch.build().map_err(wrap)
    }
}

/// What every chunk of variants shares.
struct ChunkCtx<'a> {
    plan: &'a Plan<'a>,
    speeds: &'a [f64],
    output: &'a Output,
    full: bool,
    k: usize,
    dim: usize,
    chunk: usize,
    cancel: Cancel<'a>,
}

/// One chunk of variants: chunk index `c`, its slices of the result arrays.
struct ChunkOp<'a, 'b> {
    ctx: &'b ChunkCtx<'a>,
    c: usize,
    vals: &'b mut [f64],
    at: &'b mut [f64],
    fullbuf: &'b mut [Complex<f64>],
}

impl LanesOp for ChunkOp<'_, '_> {
    type Output = Result<()>;

    /// Builds, solves and reduces every variant of the chunk, `L` speeds per kernel batch.
    #[inline(always)]
    fn run<const L: usize>(self) -> Result<()> {
        let ChunkCtx { plan, speeds, output, full, k, dim, chunk, cancel } = *self.ctx;
        let (vals, at, fullbuf) = (self.vals, self.at, self.fullbuf);
        let mut scratch = plan.base_specs.clone();
        let first = self.c * chunk;
        let count = if full { fullbuf.len() / (k * dim).max(1) } else { vals.len() / dim };
        for v in 0..count {
            cancel.check()?;
            let i = first + v;
            let model = plan.build(i, &mut scratch)?;
            let kernel = SteadyStateKernel::new(&model);
            // the variant's own map: about its own static equilibrium when it has one
            let point = match output {
                Output::Q => None,
                Output::Probe(p) => Some(PointMap::new(&model, model.probes().get(*p).copied().unwrap_or_else(Vec3::zeros))),
                Output::Point(r) => Some(PointMap::new(&model, Vec3::new(r[0], r[1], r[2]))),
            };
            let mut best = [-1.0f64; 6];
            let mut best_w = [0.0f64; 6];
            let mut fb = if full { fullbuf.get_mut(v * k * dim..(v + 1) * k * dim) } else { None };
            kernel
                .for_each_lanes::<L, _>(speeds, |s, w, x| {
                    let mut amp = [Complex::new(0.0, 0.0); 6];
                    match &point {
                        None => amp.copy_from_slice(x.as_slice()),
                        Some(map) => {
                            let u = map.amplitude(x);
                            amp[..3].copy_from_slice(u.as_slice());
                        }
                    }
                    if let Some(buf) = fb.as_deref_mut() {
                        if let Some(dst) = buf.get_mut(s * dim..(s + 1) * dim) {
                            dst.copy_from_slice(&amp[..dim]);
                        }
                    } else {
                        for d in 0..dim {
                            let a2 = amp[d].norm_sqr();
                            if a2 > best[d] {
                                best[d] = a2;
                                best_w[d] = w;
                            }
                        }
                    }
                    Ok(())
                })
                .map_err(|e| match solve_error(e) {
                    Error::Numerical(m) => Error::Numerical(format!("{m} (in {})", plan.describe(i))),
                    other => other,
                })?;
            if !full {
                for d in 0..dim {
                    vals[v * dim + d] = best[d].max(0.0).sqrt();
                    at[v * dim + d] = best_w[d];
                }
            }
            cancel.advance(1);
        }
        Ok(())
    }
}

/// Evaluates every variant at `speeds` and reduces on the fly.
///
/// `chunk` variants per parallel task (0: default); `threads` runs on a private pool of that many
/// threads (None: rayon's global pool, sized by `RAYON_NUM_THREADS` or the core count);
/// `max_bytes` bounds a `Full` result (refused up front, saying how much it would need).
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    base: &Machine,
    paths: &[String],
    variants: &Variants,
    speeds: &[f64],
    output: &Output,
    reduce: Reduce,
    chunk: usize,
    threads: Option<usize>,
    max_bytes: f64,
) -> Result<SweepResult> {
    sweep_with(base, paths, variants, speeds, output, reduce, chunk, threads, max_bytes, Cancel::NEVER)
}

/// [`sweep`] that stops with [`Error::Interrupted`] when `cancel` is set (checked before every
/// variant).
#[allow(clippy::too_many_arguments)]
pub fn sweep_with(
    base: &Machine,
    paths: &[String],
    variants: &Variants,
    speeds: &[f64],
    output: &Output,
    reduce: Reduce,
    chunk: usize,
    threads: Option<usize>,
    max_bytes: f64,
    cancel: Cancel<'_>,
) -> Result<SweepResult> {
    let sc = &base.scenario;
    let columns: Vec<Column> = paths.iter().map(|p| column(sc, p)).collect();
    // Validate every path once up front (so a typo fails before any work, with the path's own error).
    for c in &columns {
        if c.fields.is_none() {
            parse_path(&c.path)?;
        }
    }
    let (kind, n, prepared, radix, samples): (u8, usize, Vec<Vec<Prepared>>, Vec<usize>, &[f64]) = match variants {
        Variants::Grid(vals) => {
            if vals.len() != paths.len() {
                return Err(Error::argument("changes", "one list of values per path is required"));
            }
            let mut n: usize = 1;
            for (c, v) in vals.iter().enumerate() {
                if v.is_empty() {
                    return Err(Error::argument("changes", format!("{:?}: the list of values is empty", paths[c])));
                }
                n = n.checked_mul(v.len()).ok_or_else(|| Error::argument("changes", "the grid is too large"))?;
            }
            let prepared = vals.iter().zip(&columns).map(|(v, col)| v.iter().map(|x| prepare(col, x)).collect()).collect();
            (0, n, prepared, vals.iter().map(|v| v.len()).collect(), &[])
        }
        Variants::Rows(rows) => {
            let mut prepared = Vec::with_capacity(rows.len());
            for (i, r) in rows.iter().enumerate() {
                if r.len() != paths.len() {
                    return Err(Error::argument("changes", format!("variant {i} has {} values for {} paths", r.len(), paths.len())));
                }
                prepared.push(r.iter().zip(&columns).map(|(x, col)| prepare(col, x)).collect());
            }
            (1, rows.len(), prepared, Vec::new(), &[])
        }
        Variants::Samples(s) => {
            if paths.is_empty() || s.len() % paths.len() != 0 {
                return Err(Error::argument("samples", "the sample matrix must be n × number of paths"));
            }
            for c in &columns {
                if let Some(f) = &c.fields {
                    if f.iter().any(|f| f.width() != 1) {
                        return Err(Error::argument("distributions", format!("{:?}: only scalar fields can be sampled", c.path)));
                    }
                }
            }
            (2, s.len() / paths.len(), Vec::new(), Vec::new(), s.as_slice())
        }
    };
    if n == 0 {
        return Err(Error::argument("changes", "there are no variants to evaluate"));
    }
    let eval_speeds: Vec<f64> = match reduce {
        Reduce::At(w) => vec![w],
        _ => speeds.to_vec(),
    };
    check_speeds(if matches!(reduce, Reduce::At(_)) { "reduce" } else { "speeds" }, &eval_speeds)?;
    if let Output::Probe(p) = output {
        if *p >= sc.probes.len() {
            return Err(Error::argument("output", format!("probe index {p} out of range")));
        }
    }
    if let Output::Point(p) = output {
        if !p.iter().all(|x| x.is_finite()) {
            return Err(Error::argument("output", "the point must be finite [x, y, z] in m"));
        }
    }
    let dim = output.dim();
    let k = eval_speeds.len();
    let full = matches!(reduce, Reduce::Full);
    if full {
        let bytes = n as f64 * k as f64 * dim as f64 * 16.0;
        if bytes > max_bytes {
            return Err(Error::Resource(format!(
                "reduce=None would keep {n} variants × {k} speeds × {dim} complex amplitudes = {:.3} GB, \
                 more than the limit of {:.3} GB; use reduce=\"max\" or a value at a speed, fewer variants \
                 or speeds, or raise max_bytes",
                bytes / 1e9,
                max_bytes / 1e9
            )));
        }
    }
    let plan = Plan { base, base_specs: Specs::of(sc), columns, prepared, samples, kind, radix };
    let chunk = if chunk == 0 { DEFAULT_CHUNK } else { chunk };
    let mut res = SweepResult { n, dim, ..Default::default() };
    if full {
        res.full = vec![Complex::new(0.0, 0.0); n * k * dim];
    } else {
        res.values = vec![0.0; n * dim];
        res.at_speed = vec![0.0; n * dim];
    }
    let ctx = ChunkCtx { plan: &plan, speeds: &eval_speeds, output, full, k, dim, chunk, cancel };
    let run = |res: &mut SweepResult| -> Result<()> {
        let results: Vec<Result<()>> = if full {
            res.full
                .par_chunks_mut(chunk * k * dim)
                .enumerate()
                .map(|(c, fb)| with_best_simd(ChunkOp { ctx: &ctx, c, vals: &mut [], at: &mut [], fullbuf: fb }))
                .collect()
        } else {
            res.values
                .par_chunks_mut(chunk * dim)
                .zip(res.at_speed.par_chunks_mut(chunk * dim))
                .enumerate()
                .map(|(c, (v, a))| with_best_simd(ChunkOp { ctx: &ctx, c, vals: v, at: a, fullbuf: &mut [] }))
                .collect()
        };
        results.into_iter().collect::<Result<Vec<()>>>().map(|_| ())
    };
    match threads {
        Some(t) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t.max(1))
                .build()
                .map_err(|e| Error::Resource(format!("cannot start {t} threads: {e}")))?;
            pool.install(|| run(&mut res))?;
        }
        None => run(&mut res)?,
    }
    Ok(res)
}

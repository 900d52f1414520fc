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
use crate::harmonic::{check_speeds, with_best_simd};
use crate::machine::Machine;
use crate::scenario::parse_path;
use rayon::prelude::*;
use toml::Value;

use tubdrum_core::Complex;

mod evaluate;
mod patch;

pub use patch::{expand_all, is_fast_path};
use evaluate::*;
use patch::*;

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

//! Building and solving the variants: the plan that maps a variant index to its values, and the
//! chunk kernel that builds, solves and reduces a chunk of variants in SIMD-width speed batches.

use super::*;
use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::harmonic::{solve_error, LanesOp, PointMap};
use crate::machine::Machine;

use toml::Value;

use tubdrum_core::harmonic::SteadyStateKernel;

use tubdrum_core::{Complex, Vec3};

/// Everything a worker needs to build variant `i`.
pub(super) struct Plan<'a> {
    pub(super) base: &'a Machine,
    pub(super) base_specs: Specs,
    pub(super) columns: Vec<Column>,
    /// Grid: per column, its prepared values; Rows: per variant × column; Samples: none.
    pub(super) prepared: Vec<Vec<Prepared>>,
    pub(super) samples: &'a [f64],
    pub(super) kind: u8,
    pub(super) radix: Vec<usize>,
}

impl Plan<'_> {
    pub(super) fn value(&self, i: usize, c: usize) -> Prepared {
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

    pub(super) fn describe(&self, i: usize) -> String {
        let parts: Vec<String> = (0..self.columns.len())
            .map(|c| {
                let w = self.columns[c].fields.as_ref().and_then(|f| f.first()).map(|f| f.width()).unwrap_or(1);
                format!("{} = {}", self.columns[c].path, prepared_value(&self.value(i, c), w))
            })
            .collect();
        format!("variant {i} ({})", parts.join(", "))
    }

    /// Builds variant `i` into `scratch` and returns its model.
    pub(super) fn build(&self, i: usize, scratch: &mut Specs) -> Result<tubdrum_core::Machine<f64>> {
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
pub(super) struct ChunkCtx<'a> {
    pub(super) plan: &'a Plan<'a>,
    pub(super) speeds: &'a [f64],
    pub(super) output: &'a Output,
    pub(super) full: bool,
    pub(super) k: usize,
    pub(super) dim: usize,
    pub(super) chunk: usize,
    pub(super) cancel: Cancel<'a>,
}

/// One chunk of variants: chunk index `c`, its slices of the result arrays.
pub(super) struct ChunkOp<'a, 'b> {
    pub(super) ctx: &'b ChunkCtx<'a>,
    pub(super) c: usize,
    pub(super) vals: &'b mut [f64],
    pub(super) at: &'b mut [f64],
    pub(super) fullbuf: &'b mut [Complex<f64>],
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


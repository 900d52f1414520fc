"""Many variants × many speeds, reduced on the fly: grid sweeps and Monte Carlo.

Variants are assembled and solved in Rust in chunks on all cores (one call per run, never one per
variant). Each variant's result depends only on the variant, so the results are bitwise the same
whatever the chunk size or the number of threads.

Paths are those of :meth:`tubdrum.Machine.with_changes`:

- in :func:`sweep`, ``[*]`` changes alike every entry of the list whose form takes the field, as
  ``with_changes`` does: so ``spring[*].rotation_deg`` turns the two angled springs of the
  reference machine and leaves its door bellows (``components``) alone;
- in :func:`monte_carlo`, ``[*]`` draws every entry *that sets the field in the scenario*
  independently (production tolerances); entries that leave it out (e.g. the door bellows, given by
  ``components``, under ``spring[*].stiffness``) are left alone.

Engines: ``client=None`` runs in-process (all cores; dask is never imported). A
``dask.distributed.Client`` runs blocks of consecutive variants as tasks on its workers, each
calling the same Rust kernel (:func:`_evaluate`), and gathers them in order: the results are bitwise
those of ``client=None`` (see :mod:`tubdrum.distributed` and docs/distributed.md).

Examples
--------
>>> import numpy as np, tubdrum
>>> m = tubdrum.reference_machine()
>>> sw = m.sweep({"drum.center": [0.0, 0.09]}, tubdrum.rpm(np.linspace(50, 1200, 200)))
>>> sw.values.shape
(2, 3)
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from . import _core
from .errors import ResourceError, ArgumentError, TubdrumError
from .harmonic import DIRECTIONS, as_speeds
from .progress import Reporter
from .units import COORDINATES, RPM_PER_RAD_S

#: Samples per random block of :func:`monte_carlo`: part of the definition of the random stream
#: (block b draws from ``SeedSequence(seed).spawn(n_blocks)[b]``), not of the computation.
MC_BLOCK = 4096


def _output_args(machine, output):
    """(output name for Rust, point or None, direction names, label)."""
    if isinstance(output, str):
        if output == "q":
            if machine.has_cabinet:
                from .cabinet import COORDINATES12

                return "q", None, list(COORDINATES12), "q"
            return "q", None, list(COORDINATES), "q"
        if output not in machine.probes:
            raise ArgumentError(f"output: no probe named {output!r}; the machine's probes are "
                                f"{sorted(machine.probes)}, or use \"q\" or [x, y, z]")
        return output, None, list(DIRECTIONS), output
    try:
        p = machine.point(output)
    except ArgumentError:
        raise ArgumentError(f"output: expected a probe name, \"q\" or [x, y, z] (m), got {output!r}") from None
    return "q", [float(v) for v in p], list(DIRECTIONS), f"point {p.tolist()}"


def _reduce_args(reduce):
    """(mode, speed) for Rust."""
    if reduce is None:
        return "full", 0.0
    if isinstance(reduce, str):
        if reduce == "max":
            return "max", 0.0
        raise ArgumentError(f"reduce: unknown reduction {reduce!r}; allowed: \"max\", a speed in rad/s "
                            f"(or (\"at\", speed)), or None to keep every speed")
    if isinstance(reduce, tuple) and len(reduce) == 2 and reduce[0] == "at":
        reduce = reduce[1]
    if isinstance(reduce, (int, float, np.floating, np.integer)) and not isinstance(reduce, bool):
        w = float(reduce)
        if not (math.isfinite(w) and w >= 0):
            raise ArgumentError(f"reduce: the speed must be finite and >= 0 rad/s, got {w}")
        return "at", w
    raise ArgumentError(f"reduce: expected \"max\", a speed in rad/s, (\"at\", speed) or None, got {reduce!r}")


def _plain(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    return v


def _evaluate(machine, paths, speeds, output, point, mode, at, *, grid=None, rows=None, samples=None,
              chunk=0, threads=None, max_bytes=1e9, progress=None, model="linear"):
    """One Rust call over a block of variants: what each Dask task runs (:mod:`tubdrum.distributed`);
    ``progress`` is None or a callable given the number of finished variants while it runs.
    ``model="harmonic-balance"``: each variant's harmonic-balance path (:func:`tubdrum.friction.evaluate_hb`).
    A machine with a cabinet: each variant in the 12-coordinate model (:func:`tubdrum.cabinet.sweep_evaluate`)."""
    if model == "harmonic-balance":
        from .friction import evaluate_hb

        return evaluate_hb(machine, paths, speeds, output, point, mode, at, grid=grid, rows=rows, samples=samples,
                           progress=progress)
    if machine.has_cabinet:
        from . import cabinet

        return cabinet.sweep_evaluate(machine, paths, speeds, output, point, mode, at, grid=grid, rows=rows,
                                      samples=samples)
    return _core.sweep(machine._native, list(paths), speeds, output=output, point=point, reduce=mode, at=at,
                       grid=grid, rows=rows, samples=samples, chunk=int(chunk), threads=threads,
                       max_bytes=float(max_bytes), progress=progress)


def _check_engine(client, chunk, threads, block=None):
    if client is not None:
        from . import distributed

        distributed.check_client(client)
        distributed.check_block(block)
    if not (isinstance(chunk, (int, np.integer)) and chunk >= 0):
        raise ArgumentError(f"chunk: expected an integer >= 0 (0: default), got {chunk!r}")
    if threads is not None and not (isinstance(threads, (int, np.integer)) and threads >= 1):
        raise ArgumentError(f"threads: expected an integer >= 1 or None, got {threads!r}")


class SweepResult:
    """Reduced results of :func:`sweep` or :func:`monte_carlo`.

    Attributes
    ----------
    variants : list of dict (path -> value), in evaluation order
    values : (n, d) float, 0-peak amplitude per direction (m, or rad for α β γ): the maximum over
        ``speeds`` (reduce="max") or the value at one speed; (n, k, d) complex with reduce=None
    at_speed : (n, d) float, rad/s, where each maximum occurs (the evaluation speed for a value at
        a speed; None with reduce=None)
    directions : the d direction names ("x", "y", "z", or the six coordinates for output="q")
    """

    def __init__(self, machine, variants, speeds, output_label, directions, reduce, d, paths):
        self.machine_name = machine.name
        self.paper_projection = machine.uses_paper_projection
        self.variants = variants
        self.speeds = speeds
        self.output = output_label
        self.directions = directions
        self.reduce = reduce
        self.paths = list(paths)
        if "full" in d:
            self.values = d["full"]
            self.at_speed = None
        else:
            self.values = d["values"]
            self.at_speed = d["at_speed"]

    def __len__(self) -> int:
        return len(self.values)

    def __repr__(self) -> str:
        return f"<SweepResult {len(self)} variants, output {self.output!r}, reduce={self.reduce!r}>"

    @property
    def at_speed_rpm(self):
        """``at_speed`` in rpm."""
        return None if self.at_speed is None else self.at_speed * RPM_PER_RAD_S

    def column(self, direction: str) -> np.ndarray:
        """The values of one direction, (n,)."""
        if direction not in self.directions:
            raise ArgumentError(f"direction: expected one of {self.directions}, got {direction!r}")
        return self.values[:, self.directions.index(direction)]

    def plot(self, path: str | None = None, *, directions=None, title: str | None = None):
        """Reduced amplitude (mm / mrad) against one changed path (the first by default); with a
        second path in a grid, one line per value of it. Returns the Figure."""
        from . import plotting

        if self.at_speed is None:
            raise ArgumentError("plot: reduce=None keeps every speed; plot a reduced sweep instead")
        path = path or (self.paths[0] if self.paths else None)
        if path not in self.paths:
            raise ArgumentError(f"path: expected one of {self.paths}, got {path!r}")
        others = [p for p in self.paths if p != path]
        x = np.array([float(np.ravel(v[path])[0]) for v in self.variants])
        keys = [tuple(str(v[p]) for p in others) for v in self.variants]
        groups = list(dict.fromkeys(keys))
        dirs = directions or self.directions
        fig, ax = plotting.new_figure(1, 1)
        for gi, g in enumerate(groups[:8]):
            idx = np.array([k == g for k in keys])
            order = np.argsort(x[idx])
            for di, dname in enumerate(dirs):
                y = self.column(dname)[idx][order] * 1e3
                lab = dname if not others else f"{dname}, " + ", ".join(f"{p}={s}" for p, s in zip(others, g))
                ax.plot(x[idx][order], y, "-o", ms=3, lw=1.3,
                        color=plotting.COLORS[(gi * len(dirs) + di) % len(plotting.COLORS)], label=lab)
        what = "max over speeds" if self.reduce == "max" else f"at {self.reduce}"
        ax.set_xlabel(path, fontsize=9)
        ax.set_ylabel(f"amplitude, 0-peak [mm / mrad] ({what})", fontsize=9)
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=7)
        plotting.title(fig, self.machine_name, title or f"Sweep: {self.output}")
        return fig


class MonteCarloResult(SweepResult):
    """Results of :func:`monte_carlo`: ``samples`` maps each drawn path to its (n,) values."""

    def __init__(self, *args, samples: dict, seed, **kw):
        super().__init__(*args, **kw)
        self.samples = samples
        self.seed = seed

    def percentile(self, p) -> np.ndarray:
        """Percentile(s) ``p`` (0–100) of the reduced amplitude per direction: (d,) or (len(p), d)."""
        return np.percentile(self._real(), p, axis=0)

    def exceed_probability(self, limit_m) -> np.ndarray:
        """Fraction of samples whose reduced amplitude exceeds ``limit_m`` (m), per direction (d,)."""
        lim = float(limit_m)
        if not math.isfinite(lim):
            raise ArgumentError(f"limit_m: must be a finite number, got {limit_m!r}")
        return np.mean(self._real() > lim, axis=0)

    def _real(self):
        if self.at_speed is None:
            raise ArgumentError("reduce=None keeps complex amplitudes; percentiles need a reduction")
        return self.values


# ----------------------------------------------------------------------------- sweep
def _model(machine, model, client):
    """The sweep's model: "linear" or "harmonic-balance" ("auto": harmonic balance when the
    machine has friction dampers)."""
    allowed = ("linear", "harmonic-balance", "auto")
    if not isinstance(model, str) or model not in allowed:
        raise ArgumentError(f"model: unknown model {model!r}; allowed: \"linear\", \"harmonic-balance\", \"auto\"")
    if model == "auto":
        model = "harmonic-balance" if machine.has_friction else "linear"
    if model == "harmonic-balance" and client is not None:
        raise ArgumentError("client: the harmonic-balance sweep runs in-process (parallel over variants); use client=None")
    return model


def sweep(machine, changes, speeds, output="front edge top", reduce="max", client=None, *,
          chunk: int = 0, threads: int | None = None, max_bytes: float = 1e9, block: int | None = None,
          progress: bool | None = None, model: str = "auto") -> SweepResult:
    """Evaluates variants of ``machine`` at ``speeds`` (rad/s), reduced on the fly.

    Parameters
    ----------
    changes : dict path -> list of values (grid of all combinations, first path slowest), or a list
        of dicts path -> value (explicit variants). ``[*]`` changes every entry that sets the
        field alike.
    speeds : array of rad/s (not used when ``reduce`` is a speed).
    output : probe name, ``"q"`` (six coordinates) or [x, y, z] (m).
    reduce : ``"max"`` (maximum over speeds, with ``.at_speed``), a speed in rad/s (or
        ``("at", speed)``: the amplitude there), or ``None`` (every complex amplitude, (n, k, d);
        refused with :class:`ResourceError` when above ``max_bytes``).
    client : None (in-process, all cores), or a ``dask.distributed.Client``: blocks of ``block``
        consecutive variants become tasks on its workers (same results, bit for bit).
    chunk : variants per parallel task inside Rust (0: default); threads : private pool size (None:
        all cores, or ``RAYON_NUM_THREADS``; on a cluster, the worker's). None changes the results.
    block : variants per Dask task (None: at least four tasks per worker thread); progress : a progress
        bar of the finished variants (of the tasks on a cluster); None: only when stderr is a terminal.
    model : "linear" (the linear steady state), "harmonic-balance" (each variant's harmonic-balance
        path through folds, for friction dampers: the path's largest amplitude, or the amplitude at a
        speed; in-process only) or "auto" (harmonic balance when the machine has friction dampers).
    """
    _check_engine(client, chunk, threads, block)
    model = _model(machine, model, client)
    out, point, directions, label = _output_args(machine, output)
    mode, at = _reduce_args(reduce)
    w = as_speeds([at] if mode == "at" and speeds is None else speeds)
    if isinstance(changes, Mapping):
        paths = list(changes)
        if not paths:
            raise ArgumentError("changes: give at least one path -> list of values")
        grid = []
        for p in paths:
            if not isinstance(p, str):
                raise ArgumentError(f"changes: paths must be strings, got {p!r}")
            v = changes[p]
            vals = [_plain(x) for x in (v.tolist() if isinstance(v, np.ndarray) else v)] \
                if isinstance(v, (list, tuple, np.ndarray, range)) else None
            if vals is None:
                raise ArgumentError(f"changes[{p!r}]: expected a list of values, got {v!r}")
            if not vals:
                raise ArgumentError(f"changes[{p!r}]: the list of values is empty")
            grid.append(vals)
        n = int(np.prod([len(g) for g in grid], dtype=float))
        # the reduced result (value and speed per direction) of every variant lives in this process;
        # on a cluster the rows (one list per variant) too
        need = n * (32.0 * len(directions) + (120.0 * len(paths) if client is not None else 0.0))
        if need > float(max_bytes):
            raise ResourceError(f"changes: a grid of {n:.4g} variants would need {need / 1e9:.3g} GB in this process "
                                f"(max_bytes = {float(max_bytes) / 1e9:.3g} GB); use fewer values or raise max_bytes")
        variants = _GridVariants(paths, grid, n)
        if client is None:
            with Reporter(progress, len(variants), "sweep", "variant") as cb:
                d = _evaluate(machine, paths, w, out, point, mode, at, grid=grid, chunk=chunk, threads=threads,
                              max_bytes=max_bytes, progress=cb, model=model)
        else:
            rows = [[v[p] for p in paths] for v in variants]
    elif isinstance(changes, Sequence) and not isinstance(changes, str):
        variants = [dict(v) for v in changes]
        if not variants:
            raise ArgumentError("changes: the list of variants is empty")
        paths = list(dict.fromkeys(p for v in variants for p in v))
        for i, v in enumerate(variants):
            if set(v) != set(paths):
                raise ArgumentError(f"changes[{i}]: every variant must set the same paths {paths}")
        rows = [[_plain(v[p]) for p in paths] for v in variants]
        if client is None:
            with Reporter(progress, len(rows), "sweep", "variant") as cb:
                d = _evaluate(machine, paths, w, out, point, mode, at, rows=rows, chunk=chunk, threads=threads,
                              max_bytes=max_bytes, progress=cb, model=model)
    else:
        raise ArgumentError(f"changes: expected a dict path -> values or a list of dicts, got {type(changes).__name__}")
    if client is not None:
        d = _sweep_on_cluster(client, machine, paths, w, out, point, mode, at, rows, len(directions), chunk,
                              threads, max_bytes, block, progress)
    red = "max" if mode == "max" else (None if mode == "full" else at)
    return SweepResult(machine, variants, w, label, directions, red, d, paths)


def _sweep_on_cluster(client, machine, paths, w, out, point, mode, at, rows, dim, chunk, threads, max_bytes,
                      block, progress):
    from . import distributed

    n = len(rows)
    k = 1 if mode == "at" else len(w)
    distributed.check_full_bytes(n, k, dim, mode, max_bytes)
    block = int(block) if block is not None else distributed.default_block(client, n, 4096)
    blocks = [(s, min(block, n - s), (rows[s:s + block],)) for s in range(0, n, block)]
    res = distributed.run(client, distributed.sweep_task, blocks, (machine, paths, w, out, point, mode, at),
                          (chunk, threads, max_bytes), noun="variant", label="sweep", progress=progress)
    return distributed.concat(res, mode)


# ----------------------------------------------------------------------------- Monte Carlo
def _draw(rng, dist, n, path, base):
    name = dist[0] if isinstance(dist, (tuple, list)) and dist else None
    args = list(dist[1:]) if name else []

    def nums(k):
        try:
            v = [float(a) for a in args]
        except (TypeError, ValueError):
            v = []
        if len(v) != k or not all(math.isfinite(x) for x in v):
            raise ArgumentError(f"distributions[{path!r}]: ({name!r}, ...) needs {k} finite number(s), got {args!r}")
        return v

    if name == "uniform":
        lo, hi = nums(2)
        if hi < lo:
            raise ArgumentError(f"distributions[{path!r}]: uniform needs lo <= hi, got ({lo}, {hi})")
        return rng.uniform(lo, hi, n)
    if name == "normal":
        mu, sd = nums(2)
        if sd < 0:
            raise ArgumentError(f"distributions[{path!r}]: normal needs sd >= 0, got {sd}")
        return rng.normal(mu, sd, n)
    if name == "normal_relative":
        (rel,) = nums(1)
        if rel < 0:
            raise ArgumentError(f"distributions[{path!r}]: normal_relative needs rel_sd >= 0, got {rel}")
        if not isinstance(base, (int, float)) or isinstance(base, bool):
            raise ArgumentError(f"distributions[{path!r}]: normal_relative needs a numeric value in the scenario, got {base!r}")
        return base * (1.0 + rel * rng.standard_normal(n))
    if name == "choice":
        if len(args) != 1 or not isinstance(args[0], (list, tuple, np.ndarray)) or len(args[0]) == 0:
            raise ArgumentError(f"distributions[{path!r}]: (\"choice\", [values...]) needs a non-empty list")
        return rng.integers(0, len(args[0]), n)
    raise ArgumentError(f"distributions[{path!r}]: expected (\"uniform\", lo, hi), (\"normal\", mu, sd), "
                        f"(\"normal_relative\", rel_sd) or (\"choice\", [values]), got {dist!r}")


def _block_values(cols, entropy, n, b0, b1):
    """The values of random blocks ``b0:b1`` per path (choices mapped to their options), and whether
    they are all numeric. Block b draws from ``SeedSequence(entropy, spawn_key=(b,))``, which is
    ``SeedSequence(seed).spawn(n_blocks)[b]``: the same on the client and on any worker."""
    columns = {q: [] for q, _, _ in cols}
    for b in range(b0, b1):
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(entropy, spawn_key=(b,))))
        size = min(MC_BLOCK, n - b * MC_BLOCK)
        for q, dist, base in cols:
            columns[q].append(_draw(rng, dist, size, q, base))
    drawn = {q: np.concatenate(v) for q, v in columns.items()}
    numeric = True
    values_by_path = {}
    for q, dist, _ in cols:
        if dist[0] == "choice":
            opts = list(dist[1])
            if all(isinstance(o, (int, float, np.integer, np.floating)) and not isinstance(o, bool) for o in opts):
                values_by_path[q] = np.asarray(opts, dtype=float)[drawn[q]]
            else:
                numeric = False
                values_by_path[q] = np.array([_plain(o) for o in opts], dtype=object)[drawn[q]]
        else:
            values_by_path[q] = drawn[q].astype(float)
    return values_by_path, numeric


def _block_matrix(cols, entropy, n, start, stop, values=None):
    """("samples", (m, p) float matrix) or ("rows", list of rows) for samples ``start:stop``."""
    b0 = start // MC_BLOCK
    if values is None:
        values = _block_values(cols, entropy, n, b0, (stop - 1) // MC_BLOCK + 1)
    values_by_path, numeric = values
    lo, hi = start - b0 * MC_BLOCK, stop - b0 * MC_BLOCK
    paths = [q for q, _, _ in cols]
    if numeric:
        return "samples", np.ascontiguousarray(np.column_stack([values_by_path[q][lo:hi] for q in paths]), dtype=float)
    return "rows", [[_plain(values_by_path[q][i]) for q in paths] for i in range(lo, hi)]


def monte_carlo(machine, samples, distributions, speeds, output="front edge top", reduce="max", seed=0,
                client=None, *, chunk: int = 0, threads: int | None = None,
                max_bytes: float = 1e9, block: int | None = None, progress: bool | None = None,
                model: str = "auto") -> MonteCarloResult:
    """Random variants of ``machine``: each path drawn from its distribution, evaluated at
    ``speeds`` (rad/s) and reduced as in :func:`sweep`.

    ``distributions`` maps a path to ``("uniform", lo, hi)``, ``("normal", mu, sd)``,
    ``("normal_relative", rel_sd)`` (the scenario's value × (1 + rel_sd·N(0, 1))) or
    ``("choice", [v1, v2, ...])``. ``[*]`` draws every entry that sets the field independently.
    The same ``seed`` gives the same samples and values, bit for bit, whatever ``chunk``,
    ``threads``, ``block`` or the client: block b of :data:`MC_BLOCK` samples draws from
    ``numpy.random.SeedSequence(seed).spawn(n_blocks)[b]``, columns in the order given. With a
    ``dask.distributed.Client``, each task redraws its own samples from those streams (a task is a
    few kB); ``block`` is samples per task and ``progress`` as in :func:`sweep`. An invalid
    machine drawn by a sample fails the call with an error naming the sample's index and values.
    ``model`` as in :func:`sweep` (harmonic balance for machines with friction dampers by default).
    """
    _check_engine(client, chunk, threads, block)
    model = _model(machine, model, client)
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ArgumentError(f"samples: expected an integer >= 1, got {samples!r}")
    if not isinstance(distributions, Mapping) or not distributions:
        raise ArgumentError("distributions: expected a non-empty dict path -> distribution tuple")
    try:
        seq = np.random.SeedSequence(seed)
    except (TypeError, ValueError):
        raise ArgumentError(f"seed: expected a non-negative integer, got {seed!r}") from None
    out, point, directions, label = _output_args(machine, output)
    mode, at = _reduce_args(reduce)
    w = as_speeds([at] if mode == "at" and speeds is None else speeds)
    cols: list[tuple[str, Any]] = []
    for p, dist in distributions.items():
        if not isinstance(p, str):
            raise ArgumentError(f"distributions: paths must be strings, got {p!r}")
        # the core expands [*] to the entries that set the field, with the scenario's values
        for q, base in machine._native.resolve_path(p, f"distributions[{p!r}]"):
            cols.append((q, dist, base))
    n = int(samples)
    # the drawn samples (one float per path and sample, held twice: by path and as the matrix the
    # engine reads) and the reduced result (value and speed per direction) live in this process
    need = n * (16.0 * len(cols) + 16.0 * len(directions))
    if need > float(max_bytes):
        raise ResourceError(f"samples: {n} samples of {len(cols)} drawn values would need {need / 1e9:.3g} GB in this "
                            f"process (max_bytes = {float(max_bytes) / 1e9:.3g} GB); use fewer samples or raise max_bytes")
    n_blocks = -(-n // MC_BLOCK)
    values_by_path, numeric = _block_values(cols, seq.entropy, n, 0, n_blocks)
    paths = [q for q, _, _ in cols]
    if client is None:
        kind, block_args = _block_matrix(cols, seq.entropy, n, 0, n, values=(values_by_path, numeric))
        try:
            with Reporter(progress, n, "monte-carlo", "sample") as cb:
                d = _evaluate(machine, paths, w, out, point, mode, at, chunk=chunk, threads=threads,
                              max_bytes=max_bytes, progress=cb, model=model, **{kind: block_args})
        except TubdrumError as e:
            from .distributed import renumber

            raise type(e)(renumber(str(e), 0, "sample")) from None
    else:
        from . import distributed

        distributed.check_full_bytes(n, 1 if mode == "at" else len(w), len(directions), mode, max_bytes)
        size = int(block) if block is not None else distributed.default_block(client, n, MC_BLOCK)
        blocks = [(s, min(size, n - s), (s, min(s + size, n))) for s in range(0, n, size)]
        res = distributed.run(client, distributed.monte_carlo_task, blocks, (machine, cols, seq.entropy, n),
                              (w, out, point, mode, at, chunk, threads, max_bytes), noun="sample",
                              label="monte-carlo", progress=progress)
        d = distributed.concat(res, mode)
    variants = _LazyVariants(paths, values_by_path, n)
    red = "max" if mode == "max" else (None if mode == "full" else at)
    return MonteCarloResult(machine, variants, w, label, directions, red, d, paths,
                            samples=values_by_path, seed=seed)


class _Variants(Sequence):
    """Variants as dicts, built on access (10⁵ dicts are not built unless asked): ``variant(i)``
    makes the i-th of ``n``."""

    def __init__(self, n):
        self._n = n

    def __len__(self):
        return self._n

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(self._n))]
        if i < 0:
            i += self._n
        if not 0 <= i < self._n:
            raise IndexError(i)
        return self.variant(i)

    def variant(self, i: int) -> dict:
        raise NotImplementedError


class _GridVariants(_Variants):
    """The variants of a grid (first path slowest, as itertools.product)."""

    def __init__(self, paths, grid, n):
        super().__init__(n)
        self._paths, self._grid = paths, grid

    def variant(self, i):
        idx = np.unravel_index(i, [len(g) for g in self._grid])
        return {p: g[int(k)] for p, g, k in zip(self._paths, self._grid, idx)}


class _LazyVariants(_Variants):
    """The drawn variants of a Monte Carlo run."""

    def __init__(self, paths, values, n):
        super().__init__(n)
        self._paths, self._values = paths, values

    def variant(self, i):
        return {p: _plain(self._values[p][i]) for p in self._paths}


__all__ = ["sweep", "monte_carlo", "SweepResult", "MonteCarloResult", "MC_BLOCK"]

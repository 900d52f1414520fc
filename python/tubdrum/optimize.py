"""Optimisation of the suspension layout.

:func:`optimize` chooses scenario values (attachment coordinates, angles, stiffnesses, ...)
within bounds to minimise a vibration objective with SciPy's ``differential_evolution``, then
polishes the best point with a bounded Powell search. Each generation's whole population is
evaluated by one Rust call (``tubdrum._core.evaluate_layouts``: every candidate is rebuilt from
the scenario, validated like a file and solved over the speed grid, in parallel, GIL released).

Objectives (0-to-peak in the worst direction, the semi-major axis of the orbit):

- ``"peak_amplitude"``: the largest displacement amplitude of the probe over the speed range, m;
- ``"top_speed_amplitude"``: the probe's amplitude at the top speed, m;
- ``"peak_force"``: the largest resultant force on the cabinet over the speed range, N;
- a dict of weights, e.g. ``{"peak_amplitude": 1, "peak_force": 0.5}``: Σ wₖ·vₖ/vₖ⁰, each term
  normalised by the starting machine's value vₖ⁰;
- ``"walking_margin"`` (a machine with a cabinet only): the share of the feet's friction capacity
  the vibration uses, worst foot or yaw over the speed range (:func:`tubdrum.cabinet.friction_utilisation`;
  1 and above walks), each candidate checked in the 12-coordinate model
  (:func:`tubdrum.cabinet.optimize_walking`, which returns its own result type).

The optimiser minimises the objective divided by its starting value (so 1.0 is "no change").
Constraints are penalties (a violated candidate scores ≥ 10):

- ``"max_resonance_rpm"``: every undamped natural frequency at rest (A·φ = λ·M·φ) is below this
  speed, i.e. max f·60 ≤ limit (resonances are passed early in the run-up);
- ``"clearance_m"``: no probe of the machine moves more than this (0-to-peak, over the speed range).

The figures in ``before``/``after``: ``peak_amplitude_m`` (refined between grid points),
``mean_amplitude_m`` (the probe's amplitude averaged over the speed grid — the paper's "45–50 %
lower over the speed range" compares this kind of figure), ``top_speed_amplitude_m``,
``peak_force_n``, ``max_natural_hz`` (undamped, at rest) and ``max_probe_amplitude_m`` (largest
peak of all probes, on the grid).

The reported before/after figures are recomputed from the returned machines on a grid four times
finer than the optimiser's, with every local peak refined between grid points, so an optimum that
hides a resonance between the optimiser's grid speeds shows up in the "after" figures.

Examples
--------
>>> import tubdrum
>>> from tubdrum.optimize import optimize
>>> r = optimize(tubdrum.reference_machine(), {"spring[0].attach[2], spring[1].attach[2]": (0.15, 0.25)},
...              maxiter=2, popsize=4, polish=False)
>>> r.after["peak_amplitude_m"] <= r.before["peak_amplitude_m"]
True
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Optional

import numpy as np

from . import _core
from .fmt import short_repr
from .errors import ArgumentError, ScenarioError

OBJECTIVES = ("peak_amplitude", "top_speed_amplitude", "peak_force")
CONSTRAINTS = ("max_resonance_rpm", "clearance_m")
PENALTY = 10.0
INVALID = 1e6


def _split_paths(key) -> list[str]:
    if isinstance(key, str):
        paths = [p.strip() for p in key.split(",")]
    elif isinstance(key, tuple) and all(isinstance(p, str) for p in key):
        paths = [p.strip() for p in key]
    else:
        raise ArgumentError(f"vary: keys must be paths (str) or tuples of paths moved alike, got {key!r}")
    if not paths or any(not p for p in paths):
        raise ArgumentError(f"vary: empty path in {key!r}")
    return paths


def _get(d, path: str):
    """The current value at a change path (the first entry for [*]), or None."""
    import re

    cur: Any = d
    for part in path.split("."):
        m = re.match(r"^([A-Za-z0-9_]+)((?:\[(?:\d+|\*)\])*)$", part)
        if not m:
            return None
        cur = cur.get(m.group(1)) if isinstance(cur, dict) else None
        for idx in re.findall(r"\[(\d+|\*)\]", m.group(2)):
            if not isinstance(cur, list) or not cur:
                return None
            i = 0 if idx == "*" else int(idx)
            if i >= len(cur):
                return None
            cur = cur[i]
        if cur is None:
            return None
    return float(cur) if isinstance(cur, (int, float)) and not isinstance(cur, bool) else None


def _weights(objective) -> dict[str, float]:
    if isinstance(objective, str):
        if objective not in OBJECTIVES:
            raise ArgumentError(f"objective: unknown objective {objective!r}; choose one of {OBJECTIVES} or a dict of weights")
        return {objective: 1.0}
    if isinstance(objective, Mapping):
        w = {}
        for k, v in objective.items():
            if k not in OBJECTIVES:
                raise ArgumentError(f"objective: unknown objective {k!r}; choose from {OBJECTIVES}")
            try:
                x = float(v)
            except (TypeError, ValueError):
                raise ArgumentError(f"objective[{k!r}]: weight must be a number, got {v!r}") from None
            if not (math.isfinite(x) and x >= 0):
                raise ArgumentError(f"objective[{k!r}]: weight must be finite and >= 0, got {v!r}")
            w[k] = x
        if not w or sum(w.values()) <= 0:
            raise ArgumentError("objective: the weights must not all be zero")
        return w
    raise ArgumentError(f"objective: expected a name {OBJECTIVES} or a dict of weights, got {objective!r}")


def _constraints(c) -> dict[str, float]:
    if c is None:
        return {}
    if not isinstance(c, Mapping):
        raise ArgumentError(f"constraints: expected a dict, got {type(c).__name__}")
    out = {}
    for k, v in c.items():
        if k not in CONSTRAINTS:
            raise ArgumentError(f"constraints: unknown constraint {k!r}; known: {CONSTRAINTS}")
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise ArgumentError(f"constraints[{k!r}]: expected a number, got {v!r}") from None
        if not (math.isfinite(x) and x > 0):
            raise ArgumentError(f"constraints[{k!r}]: must be finite and > 0, got {v!r}")
        out[k] = x
    return out


@dataclass
class OptimizationResult:
    """Outcome of :func:`optimize`. ``before``/``after`` are recomputed from the machines."""

    __repr__ = short_repr

    machine: Any  #: the optimised :class:`tubdrum.Machine`
    start: Any  #: the starting machine
    x: dict  #: variable (path or "path, path") -> chosen value
    x0: dict  #: variable -> starting value (None when the path had no value)
    bounds: dict  #: variable -> (lo, hi)
    objective: dict  #: objective weights
    constraints: dict
    probe: str
    before: dict  #: figures of the starting machine (units in the keys)
    after: dict  #: figures of the optimised machine
    feasible: bool  #: the optimised machine meets every constraint
    evaluations: int  #: machines solved (each over the whole speed grid)
    generations: int
    rust_calls: int
    seconds: float
    speeds: np.ndarray = field(repr=False)  #: the optimiser's speed grid, rad/s
    verify_speeds: np.ndarray = field(repr=False, default=None)  #: 4x finer grid of before/after, rad/s
    message: str = ""

    @property
    def objective_before(self) -> float:
        return 1.0

    @property
    def objective_after(self) -> float:
        """The normalised objective of the optimised machine (1.0 = the start)."""
        return sum(w * self.after[_KEY[k]] / self.before[_KEY[k]] for k, w in self.objective.items()) / sum(self.objective.values())

    @property
    def improvement_percent(self) -> dict:
        """Reduction of each figure, % of the starting value (positive = better)."""
        return {k: 100.0 * (1.0 - self.after[k] / self.before[k]) for k in self.before if self.before[k] and not k.endswith("_rpm")}

    def summary(self) -> str:
        L = [f"Layout optimisation: {self.start.name}"]
        obj = ", ".join(f"{w:g} x {k}" for k, w in self.objective.items())
        L.append(f"  objective: {obj} at {self.probe!r}; constraints: {self.constraints or 'none'}")
        L.append("  variables (start -> optimum, bounds):")
        for k, v in self.x.items():
            lo, hi = self.bounds[k]
            s0 = "?" if self.x0[k] is None else f"{self.x0[k]:.5g}"
            L.append(f"    {k}: {s0} -> {v:.5g}  [{lo:g}, {hi:g}]")
        imp = self.improvement_percent
        L.append("  before -> after (recomputed from the machines):")
        for k, unit, scale in (("peak_amplitude_m", "mm", 1e3), ("mean_amplitude_m", "mm", 1e3), ("top_speed_amplitude_m", "mm", 1e3),
                               ("peak_force_n", "N", 1.0), ("max_natural_hz", "Hz", 1.0), ("max_probe_amplitude_m", "mm", 1e3)):
            L.append(f"    {k[:-2] if k.endswith('_m') or k.endswith('_n') else k}: {self.before[k] * scale:.2f} -> "
                     f"{self.after[k] * scale:.2f} {unit} ({-imp.get(k, 0.0):+.1f} %)")
        L.append(f"  normalised objective {self.objective_after:.3f} (start 1.000); "
                 f"{'feasible' if self.feasible else 'CONSTRAINTS VIOLATED'}")
        L.append(f"  cost: {self.evaluations} machine evaluations x {len(self.speeds)} speeds, {self.generations} generations, "
                 f"{self.rust_calls} Rust calls, {self.seconds:.1f} s")
        return "\n".join(L)

    def to_json(self) -> dict:
        return {
            "machine": self.start.name,
            "probe": self.probe,
            "objective": self.objective,
            "constraints": self.constraints,
            "x": self.x,
            "x0": self.x0,
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "before": {_json_key(k): v * (1e3 if k.endswith("_m") else 1.0) for k, v in self.before.items()},
            "after": {_json_key(k): v * (1e3 if k.endswith("_m") else 1.0) for k, v in self.after.items()},
            "improvement_percent": self.improvement_percent,
            "objective_after": self.objective_after,
            "feasible": self.feasible,
            "evaluations": self.evaluations,
            "generations": self.generations,
            "rust_calls": self.rust_calls,
            "seconds": self.seconds,
            "optimised_scenario": self.machine.to_dict(),
        }

    def plot(self):
        """Before/after: the probe's amplitude (mm) and the cabinet force (N) against speed (rpm)."""
        from .plotting import COLORS, new_figure, title

        fig, (a1, a2) = new_figure(1, 2, width=11.0, height=4.2)
        pt = self.start.point(self.probe) if self.probe in self.start.probes else np.zeros(3)
        rpm = self.verify_speeds * 30.0 / math.pi
        for m, label, col, ls in ((self.start, "before", COLORS[6], "--"), (self.machine, "after", COLORS[0], "-")):
            amp, force = _core.response_curves(m._native, pt.tolist(), self.verify_speeds)
            a1.plot(rpm, amp * 1e3, color=col, ls=ls, lw=1.8, label=label)
            a2.plot(rpm, force, color=col, ls=ls, lw=1.8, label=label)
        a1.set_xlabel("drum speed (rpm)")
        a1.set_ylabel(f"amplitude at {self.probe!r} (mm, 0-peak)")
        a2.set_xlabel("drum speed (rpm)")
        a2.set_ylabel("resultant force on the cabinet (N, 0-peak)")
        a1.legend(fontsize=9)
        imp = self.improvement_percent
        title(fig, self.start.name, f"Layout optimisation: peak amplitude {-imp['peak_amplitude_m']:+.0f} %, "
                                    f"peak force {-imp['peak_force_n']:+.0f} %")
        return fig


_KEY = {"peak_amplitude": "peak_amplitude_m", "top_speed_amplitude": "top_speed_amplitude_m", "peak_force": "peak_force_n"}


def _json_key(k: str) -> str:
    return k[:-2] + "_mm" if k.endswith("_m") else k


def _figures(machine, probe_point, speeds) -> dict:
    """Figures of one machine, recomputed (refined peaks)."""
    pts = np.vstack([probe_point] + [p for p in machine.probes.values()]) if machine.probes else np.array([probe_point])
    r = _core.evaluate_layouts(machine._native, [], np.zeros((1, 0)), pts, speeds, True, True)
    if not r["ok"][0]:
        raise ScenarioError(r["errors"][0])
    amp, _ = _core.response_curves(machine._native, np.asarray(probe_point, dtype=float).tolist(), speeds)
    return {
        "peak_amplitude_m": float(r["peak_amplitude"][0, 0]),
        "mean_amplitude_m": float(np.mean(amp)),
        "peak_amplitude_speed_rpm": float(r["peak_amplitude_speed"][0]) * 30 / math.pi,
        "top_speed_amplitude_m": float(r["top_speed_amplitude"][0, 0]),
        "peak_force_n": float(r["peak_force"][0]),
        "max_natural_hz": float(r["max_natural_hz"][0]),
        "max_probe_amplitude_m": float(np.max(r["peak_amplitude"][0, 1:])) if pts.shape[0] > 1 else float(r["peak_amplitude"][0, 0]),
    }


def optimize(
    machine,
    vary: Mapping,
    objective="peak_amplitude",
    *,
    probe: Optional[str] = None,
    constraints: Optional[Mapping] = None,
    speeds=None,
    seed: int = 0,
    maxiter: int = 30,
    popsize: int = 12,
    tol: float = 1e-3,
    polish: bool = True,
    polish_maxfev: int = 200,
) -> OptimizationResult:
    """Optimises the layout of ``machine`` (see the module docstring).

    Parameters
    ----------
    vary : dict
        ``{path: (lo, hi)}``; a path is a scenario change path (``"spring[0].attach[2]"``,
        ``"damper[*].angle_deg"``), or several separated by commas (or a tuple of paths) that are
        set to the same value (e.g. the two top springs together).
    objective : str or dict
        ``"peak_amplitude"``, ``"top_speed_amplitude"``, ``"peak_force"`` or a dict of weights.
    probe : str
        The probe of the amplitude objectives; default ``"front edge top"`` (else the first probe).
    constraints : dict
        ``{"max_resonance_rpm": rpm, "clearance_m": m}``, either or both.
    speeds : array
        Speed grid, rad/s; default 200 speeds over ``[operation] speed_rpm``.
    seed, maxiter, popsize, tol : differential-evolution settings (population = popsize × n variables).
    polish : bool
        Finish with a bounded Powell search from the best candidate (at most ``polish_maxfev`` machines).
    """
    from scipy.optimize import differential_evolution, minimize

    from .audit import _probe

    if not isinstance(vary, Mapping) or not vary:
        raise ArgumentError("vary: expected a non-empty dict {path: (lo, hi)}")
    if objective == "walking_margin":
        # the cabinet's feet: tubdrum.cabinet.optimize_walking (12-coordinate model, candidates in Python)
        from .cabinet import optimize_walking

        if constraints:
            raise ArgumentError("constraints: the walking objective takes none")
        return optimize_walking(machine, dict(vary), speeds=speeds, seed=seed, maxiter=maxiter, popsize=popsize,
                                tol=tol, polish=polish, polish_maxfev=polish_maxfev)
    if getattr(machine, "has_cabinet", False):
        raise ArgumentError("machine: the optimiser's amplitude and force objectives evaluate the 6-coordinate tub "
                            "on supports fixed to the ground, and this machine has a [cabinet]; they would leave the "
                            "cabinet out, so they refuse. Use objective=\"walking_margin\" (the feet's friction "
                            "utilisation in the 12-coordinate model), or optimise the machine without [cabinet] and "
                            "[[foot]] and check the result with m.walking()")
    weights = _weights(objective)
    cons = _constraints(constraints)
    for name, v, lo_ok in (("maxiter", maxiter, 1), ("popsize", popsize, 2), ("polish_maxfev", polish_maxfev, 1)):
        if not isinstance(v, (int, np.integer)) or v < lo_ok:
            raise ArgumentError(f"{name}: expected an integer >= {lo_ok}, got {v!r}")
    probe_name, probe_point = _probe(machine, probe)
    if speeds is None:
        lo_s, hi_s = machine.speed_range
        speeds = np.linspace(max(lo_s, hi_s / 200.0), hi_s, 200)
    speeds = np.asarray(speeds, dtype=float).ravel()
    if speeds.size == 0 or not np.all(np.isfinite(speeds)) or np.any(speeds <= 0) or np.any(np.diff(speeds) <= 0):
        raise ArgumentError("speeds: expected a strictly increasing array of finite speeds > 0, rad/s")

    names, groups, bounds = [], [], []
    d0 = machine.to_dict()
    for key, b in vary.items():
        paths = _split_paths(key)
        label = ", ".join(paths)
        try:
            lo, hi = (float(b[0]), float(b[1]))
            if len(b) != 2:
                raise TypeError
        except (TypeError, ValueError, IndexError):
            raise ArgumentError(f"vary[{label!r}]: expected bounds (lo, hi), got {b!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ArgumentError(f"vary[{label!r}]: bounds must be finite, got ({lo}, {hi})")
        if not lo < hi:
            raise ArgumentError(f"vary[{label!r}]: need lo < hi, got ({lo}, {hi})")
        # every path must name a settable number: build the machine at both bounds (raises
        # ScenarioError naming the path otherwise)
        for p in paths:
            for v in (lo, hi):
                try:
                    machine.with_changes({p: v})
                except ScenarioError as e:
                    raise ScenarioError(f"vary[{p!r}] = {v:g}: {e}") from None
                except ArgumentError as e:
                    raise ArgumentError(f"vary[{p!r}]: {e}") from None
        names.append(label)
        groups.append(paths)
        bounds.append((lo, hi))
    flat_paths = [p for g in groups for p in g]
    cols = [i for i, g in enumerate(groups) for _ in g]
    pts = np.vstack([probe_point] + [p for p in machine.probes.values()]) if machine.probes else np.array([probe_point])
    need_modes = "max_resonance_rpm" in cons

    t0 = time.perf_counter()
    # before/after are verified on a grid 4x finer than the optimiser's (same range)
    verify = np.linspace(speeds[0], speeds[-1], 4 * speeds.size - 3)
    before = _figures(machine, probe_point, verify)
    ref = {k: before[_KEY[k]] for k in weights}
    wsum = sum(weights.values())
    stats = {"evals": 0, "calls": 0}

    def batch(X: np.ndarray) -> np.ndarray:
        """X: (n_vars, S) -> normalised, penalised objective (S,)."""
        X = np.atleast_2d(X)
        vals = np.ascontiguousarray(X[cols, :].T)
        r = _core.evaluate_layouts(machine._native, flat_paths, vals, pts, speeds, True, need_modes)
        stats["evals"] += vals.shape[0]
        stats["calls"] += 1
        f = np.zeros(vals.shape[0])
        figs = {"peak_amplitude": r["peak_amplitude"][:, 0], "top_speed_amplitude": r["top_speed_amplitude"][:, 0],
                "peak_force": r["peak_force"]}
        for k, w in weights.items():
            f += w * figs[k] / ref[k]
        f /= wsum
        viol = np.zeros_like(f)
        if "max_resonance_rpm" in cons:
            viol += np.maximum(0.0, r["max_natural_hz"] * 60.0 / cons["max_resonance_rpm"] - 1.0)
        if "clearance_m" in cons:
            viol += np.maximum(0.0, np.max(r["peak_amplitude"], axis=1) / cons["clearance_m"] - 1.0)
        f = np.where(viol > 0, f + PENALTY * (1.0 + viol), f)
        return np.where(r["ok"] & np.isfinite(f), f, INVALID)

    x0 = []
    for g, (lo, hi) in zip(groups, bounds):
        v = _get(d0, g[0])
        x0.append(v)
    start = np.array([v if (v is not None and lo <= v <= hi) else 0.5 * (lo + hi) for v, (lo, hi) in zip(x0, bounds)])
    res = differential_evolution(
        batch, bounds, vectorized=True, updating="deferred", seed=seed, maxiter=maxiter, popsize=popsize,
        tol=tol, polish=False, x0=start,
    )
    x_best, f_best = np.asarray(res.x), float(res.fun)
    if polish:
        pr = minimize(lambda x: float(batch(x.reshape(-1, 1))[0]), x_best, method="Powell", bounds=bounds,
                      options={"maxfev": polish_maxfev, "xtol": 1e-4, "ftol": 1e-6})
        if pr.fun < f_best:
            x_best, f_best = np.clip(np.asarray(pr.x), [b[0] for b in bounds], [b[1] for b in bounds]), float(pr.fun)
    best = machine.with_changes({p: float(x_best[c]) for p, c in zip(flat_paths, cols)})
    after = _figures(best, probe_point, verify)
    seconds = time.perf_counter() - t0
    feasible = True
    if "max_resonance_rpm" in cons:
        feasible &= after["max_natural_hz"] * 60.0 <= cons["max_resonance_rpm"]
    if "clearance_m" in cons:
        feasible &= max(after["max_probe_amplitude_m"], after["peak_amplitude_m"]) <= cons["clearance_m"]
    return OptimizationResult(
        machine=best,
        start=machine,
        x={n: float(v) for n, v in zip(names, x_best)},
        x0=dict(zip(names, x0)),
        bounds=dict(zip(names, bounds)),
        objective=weights,
        constraints=cons,
        probe=probe_name,
        before=before,
        after=after,
        feasible=bool(feasible),
        evaluations=stats["evals"],
        generations=int(res.nit),
        rust_calls=stats["calls"],
        seconds=seconds,
        speeds=speeds,
        verify_speeds=verify,
        message=str(res.message),
    )


__all__ = ["optimize", "OptimizationResult", "OBJECTIVES", "CONSTRAINTS"]

"""Design studies for machines with friction dampers, on the harmonic-balance steady state.

A friction damper trades resonance amplitude against the force it passes to the cabinet at spin
speed: light friction slips freely and damps little at resonance; heavy friction damps (or sticks
and stiffens) at resonance but keeps pushing ±F_f into the cabinet at 1200 rpm, where the tub
hardly moves. This module evaluates that trade-off along the friction force F_f of every friction
damper alike:

- :func:`friction_study`: the front-edge resonance amplitude (the largest single-direction 0-peak
  amplitude of the probe over the speeds) and the force transmitted to the cabinet at the top
  speed (the sum of the support forces, 0-peak: the semi-major axis of its ellipse over a
  revolution) for a list of friction forces, and the friction force minimising the worse of the
  two, each normalised by its value on a reference machine (default: the reference front loader
  with its viscous dampers, linear), found by Brent's bounded minimiser (:func:`brent_minimize`);
- :func:`friction_for_peak`: the friction force that gives a target resonance amplitude (Brent's
  root finder, :func:`brent_root`), how ``machines/friction.toml`` was tuned;
- the harmonic-balance engine of :func:`tubdrum.sweep.sweep` and :func:`tubdrum.sweep.monte_carlo`
  with ``model="harmonic-balance"`` (:func:`evaluate_hb`).

Every path is one harmonic-balance continuation (Rust); a list of variants is one call, solved in
parallel with the GIL released. SciPy is not a dependency of the package, so the two scalar
methods are written here (Brent 1973, as in ``scipy.optimize.fminbound`` and ``brentq``); the
tests compare them with SciPy's.

Examples
--------
>>> import numpy as np, tubdrum
>>> from tubdrum.friction import friction_study
>>> st = friction_study(tubdrum.shipped_machine("friction"), [20.0, 56.276, 120.0],
...                     speeds=tubdrum.rpm(np.linspace(30, 1200, 300)), optimise=False)
>>> st.resonance_amplitude.shape, bool(st.transmitted_force[2] > st.transmitted_force[0])
((3,), True)
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from . import _core
from .errors import ArgumentError
from .units import RPM_PER_RAD_S, rpm

#: The speed at which the transmitted force is measured by default, rad/s (1200 rpm).
TOP_SPEED = float(rpm(1200.0))


# ----------------------------------------------------------------------------- scalar methods
def brent_minimize(f: Callable[[float], float], lo: float, hi: float, xtol: float = 1e-6,
                   maxiter: int = 200) -> tuple[float, float, int]:
    """Brent's bounded minimiser (golden section with parabolic steps) of ``f`` on [lo, hi]:
    (x, f(x), evaluations). Converges to a local minimum within ``xtol`` (absolute) plus
    √ε·|x| relative."""
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ArgumentError(f"bounds: expected finite lo < hi, got ({lo}, {hi})")
    golden = 0.5 * (3.0 - math.sqrt(5.0))
    sqrt_eps = math.sqrt(2.2e-16)
    a, b = lo, hi
    x = w = v = a + golden * (b - a)
    fx = fw = fv = f(x)
    n = 1
    d = e = 0.0
    for _ in range(maxiter):
        m = 0.5 * (a + b)
        tol1 = sqrt_eps * abs(x) + xtol / 3.0
        tol2 = 2.0 * tol1
        if abs(x - m) <= tol2 - 0.5 * (b - a):
            break
        parabolic = False
        if abs(e) > tol1:
            r = (x - w) * (fx - fv)
            q = (x - v) * (fx - fw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            if abs(p) < abs(0.5 * q * e) and p > q * (a - x) and p < q * (b - x):
                e, d = d, p / q
                u = x + d
                if (u - a) < tol2 or (b - u) < tol2:
                    d = tol1 if x < m else -tol1
                parabolic = True
        if not parabolic:
            e = (b - x) if x < m else (a - x)
            d = golden * e
        u = x + (d if abs(d) >= tol1 else (tol1 if d > 0 else -tol1))
        fu = f(u)
        n += 1
        if fu <= fx:
            if u < x:
                b = x
            else:
                a = x
            v, fv, w, fw, x, fx = w, fw, x, fx, u, fu
        else:
            if u < x:
                a = u
            else:
                b = u
            if fu <= fw or w == x:
                v, fv, w, fw = w, fw, u, fu
            elif fu <= fv or v == x or v == w:
                v, fv = u, fu
    return x, fx, n


def brent_root(f: Callable[[float], float], a: float, b: float, xtol: float = 1e-9,
               maxiter: int = 200) -> tuple[float, int]:
    """Brent's root finder (bisection, secant and inverse quadratic steps) on a bracket [a, b]
    with f(a)·f(b) ≤ 0: (root, evaluations)."""
    fa, fb = f(a), f(b)
    n = 2
    if fa * fb > 0:
        raise ArgumentError(f"bracket: f has the same sign at both ends ({a}: {fa:.4g}, {b}: {fb:.4g}); no root inside")
    if fa == 0:
        return a, n
    if fb == 0:
        return b, n
    c, fc = a, fa
    d = e = b - a
    for _ in range(maxiter):
        if fb * fc > 0:
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol1 = 2.0 * 2.2e-16 * abs(b) + 0.5 * xtol
        m = 0.5 * (c - b)
        if abs(m) <= tol1 or fb == 0:
            return b, n
        if abs(e) >= tol1 and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:
                p, q = 2.0 * m * s, 1.0 - s
            else:
                q, r = fa / fc, fb / fc
                p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0:
                q = -q
            p = abs(p)
            if 2.0 * p < min(3.0 * m * q - abs(tol1 * q), abs(e * q)):
                e, d = d, p / q
            else:
                d = e = m
        else:
            d = e = m
        a, fa = b, fb
        b += d if abs(d) > tol1 else (tol1 if m > 0 else -tol1)
        fb = f(b)
        n += 1
    return b, n


# ----------------------------------------------------------------------------- batched paths
def friction_paths(machine) -> list[str]:
    """``damper[i].friction`` of every friction damper of ``machine``."""
    return [f"damper[{i}].friction" for i, f in enumerate(machine.damper_friction) if f is not None]


def with_friction(machine, force: float):
    """``machine`` with every friction damper's friction force set to ``force`` (N)."""
    paths = friction_paths(machine)
    if not paths:
        raise ArgumentError("machine: has no friction damper (a damper with `friction`)")
    return machine.with_changes({p: float(force) for p in paths})


def hb_batch(machines: Sequence, speeds, point=None, progress=None) -> dict:
    """Harmonic-balance paths of ``machines`` over ``speeds`` in one Rust call (parallel): see
    ``tubdrum._core.harmonic_balance_batch``."""
    from .harmonic import as_speeds

    w = as_speeds(speeds)
    for i, m in enumerate(machines):
        if not m.has_friction:
            raise ArgumentError(f"variant {i}: has no friction damper; model=\"harmonic-balance\" needs one")
    pt = None if point is None else [float(v) for v in point]
    return _core.harmonic_balance_batch([m._native for m in machines], w, pt, progress=progress)


def evaluate_hb(machine, paths, speeds, output, point, mode, at, *, grid=None, rows=None, samples=None,
                progress=None) -> dict:
    """The sweep engine's block on the harmonic-balance path: the same dict as the linear one
    (values (n, dim), at_speed (n, dim)) for ``mode`` "max" (the path's largest 0-peak amplitude
    and its speed) or "at" (the amplitude at speed ``at``: the path from the first speed up to it)."""
    from .harmonic import as_speeds

    if mode == "full":
        raise ArgumentError("reduce: None (every speed) is not offered on the harmonic-balance path, whose points "
                            "are its own; use reduce=\"max\" or a speed, or m.unbalance_response(model=\"harmonic-balance\")")
    if grid is not None:
        variants = [dict(zip(paths, combo)) for combo in itertools.product(*grid)]
    elif rows is not None:
        variants = [dict(zip(paths, r)) for r in rows]
    else:
        s = np.asarray(samples, dtype=float)
        variants = [dict(zip(paths, r.tolist())) for r in s]
    machines = []
    for i, v in enumerate(variants):
        try:
            machines.append(machine.with_changes(v))
        except Exception as e:  # the variant's own error, numbered
            raise type(e)(f"variant {i}: {e}") from None
    w = as_speeds(speeds)
    if mode == "at":
        w = np.concatenate([w[w < at], [at]]) if at > 0 else np.array([at])
    if output != "q" or point is not None:
        p = point if point is not None else machine.point(output).tolist()
    else:
        p = None
    d = hb_batch(machines, w, p, progress=progress)
    if mode == "at":
        return {"values": d["end"], "at_speed": np.full_like(d["end"], at)}
    return {"values": d["peak"], "at_speed": d["peak_speed"]}


# ----------------------------------------------------------------------------- the trade-off
def _probe(machine, probe):
    if probe is None:
        names = list(machine.probes)
        if not names:
            raise ArgumentError("probe: the machine has no [[probe]]; give probe=[x, y, z] (m)")
        probe = "front edge top" if "front edge top" in names else names[0]
    return (probe if isinstance(probe, str) else "point"), machine.point(probe)


def reference_values(reference, speeds, probe_point, top_speed) -> tuple[float, float]:
    """(resonance amplitude m, transmitted force N at ``top_speed``) of a linear ``reference``
    machine: the largest single-direction 0-peak amplitude at the probe over ``speeds`` (refined
    between grid speeds) and the semi-major axis of the total support force at ``top_speed``."""
    peak = float(np.max(reference.unbalance_response(speeds, model="linear").peak_amplitudes(probe_point.tolist())[0]))
    f = reference.unbalance_response(np.array([top_speed]), model="linear").total_force[0]
    return peak, _semi_major(f)


def _semi_major(f: np.ndarray) -> float:
    a = np.stack([f.real, f.imag], axis=1)
    return float(np.linalg.svd(a, compute_uv=False)[0])


@dataclass
class FrictionStudy:
    """The friction trade-off of one machine (see the module docstring).

    Attributes
    ----------
    frictions : (n,) N — the friction force of every friction damper alike
    resonance_amplitude : (n,) m — front-edge (probe) resonance amplitude, 0-peak, largest direction
    resonance_speed : (n,) rad/s — where it occurs
    transmitted_force : (n,) N — total support force at ``top_speed``, 0-peak (ellipse semi-major axis)
    reference_amplitude, reference_force : the normalising values (the reference machine, linear)
    optimum : dict or None — friction (N), amplitude (m), force (N), worst (the larger normalised
        value), evaluations
    model : "harmonic-balance"
    """

    machine_name: str
    probe: str
    frictions: np.ndarray
    resonance_amplitude: np.ndarray
    resonance_speed: np.ndarray
    transmitted_force: np.ndarray
    top_speed: float
    reference_name: str
    reference_amplitude: float
    reference_force: float
    folds: list = field(default_factory=list)
    optimum: dict | None = None
    model: str = "harmonic-balance"

    @property
    def normalised(self) -> tuple[np.ndarray, np.ndarray]:
        """(amplitude / reference amplitude, force / reference force) per friction force."""
        return self.resonance_amplitude / self.reference_amplitude, self.transmitted_force / self.reference_force

    @property
    def worst(self) -> np.ndarray:
        """The larger of the two normalised values per friction force."""
        a, f = self.normalised
        return np.maximum(a, f)

    def table(self) -> list[dict]:
        """One row per friction force: N, mm, rpm, N, the normalised values."""
        a, f = self.normalised
        return [{"friction": float(x), "resonance_mm": float(r * 1e3), "resonance_rpm": float(s * RPM_PER_RAD_S),
                 "force_N": float(t), "amplitude_ratio": float(ar), "force_ratio": float(fr)}
                for x, r, s, t, ar, fr in zip(self.frictions, self.resonance_amplitude, self.resonance_speed,
                                               self.transmitted_force, a, f)]

    def to_dict(self) -> dict:
        """Plain data (JSON-ready)."""
        return {"machine": self.machine_name, "model": self.model, "probe": self.probe,
                "top_speed_rpm": self.top_speed * RPM_PER_RAD_S, "reference": self.reference_name,
                "reference_amplitude_m": self.reference_amplitude, "reference_force_N": self.reference_force,
                "rows": self.table(), "optimum": self.optimum}

    def text(self) -> str:
        """A readable table and the optimum."""
        rpm = self.top_speed * RPM_PER_RAD_S
        lines = [f"friction trade-off of {self.machine_name!r} (model harmonic-balance; every friction damper alike)",
                 f"normalised by {self.reference_name!r} (linear): resonance {self.reference_amplitude * 1e3:.3f} mm, "
                 f"force at {rpm:.0f} rpm {self.reference_force:.2f} N",
                 f"{'F_f [N]':>9} {'resonance [mm]':>15} {'at [rpm]':>9} {'force@' + f'{rpm:.0f}' + ' [N]':>15} "
                 f"{'amp/ref':>8} {'force/ref':>9}"]
        for row in self.table():
            lines.append(f"{row['friction']:9.2f} {row['resonance_mm']:15.3f} {row['resonance_rpm']:9.1f} "
                         f"{row['force_N']:15.2f} {row['amplitude_ratio']:8.3f} {row['force_ratio']:9.3f}")
        if self.optimum:
            o = self.optimum
            lines.append(f"optimum (Brent, bounded, {o['evaluations']} paths): F_f = {o['friction']:.3f} N, resonance "
                         f"{o['amplitude'] * 1e3:.3f} mm, force {o['force']:.2f} N, worst normalised {o['worst']:.4f}")
        return "\n".join(lines)

    def plot(self, title: str | None = None):
        """The trade-off curve: resonance amplitude (mm) against transmitted force (N), marked by
        friction force, with the reference and the optimum. Returns the Figure."""
        from . import plotting

        fig, ax = plotting.new_figure(1, 1, width=6.4, height=4.6)
        ax.plot(self.transmitted_force, self.resonance_amplitude * 1e3, "o-", color=plotting.COLORS[0], lw=1.4, ms=4,
                label="harmonic balance")
        for x, f, a in zip(self.frictions, self.transmitted_force, self.resonance_amplitude):
            ax.annotate(f"{x:.0f} N", (f, a * 1e3), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.plot([self.reference_force], [self.reference_amplitude * 1e3], "s", color=plotting.COLORS[1],
                label=f"{self.reference_name} (linear)")
        if self.optimum:
            o = self.optimum
            ax.plot([o["force"]], [o["amplitude"] * 1e3], "*", ms=12, color=plotting.COLORS[2],
                    label=f"min-max optimum {o['friction']:.1f} N")
        ax.set_xlabel(f"force to the cabinet at {self.top_speed * RPM_PER_RAD_S:.0f} rpm, 0-peak [N]", fontsize=9)
        ax.set_ylabel(f"resonance amplitude at {self.probe}, 0-peak [mm]", fontsize=9)
        ax.legend(fontsize=8)
        plotting.title(fig, self.machine_name, title or "Friction dampers: resonance against transmitted force")
        return fig


def _study_speeds(machine, speeds, top_speed):
    from .harmonic import as_speeds

    if speeds is None:
        lo = max(machine.speed_range[0], 30.0 / RPM_PER_RAD_S)
        speeds = np.linspace(lo, top_speed, 600)
    w = as_speeds(speeds)
    w = w[w <= top_speed * (1 + 1e-12)]
    if w.size == 0 or w[-1] < top_speed * (1 - 1e-12):
        w = np.append(w, top_speed)
    return w


def friction_study(machine, frictions=None, speeds=None, probe=None, top_speed: float = TOP_SPEED, reference=None,
                   bounds=None, optimise: bool = True, xtol: float = 0.01) -> FrictionStudy:
    """The trade-off of ``machine``'s friction dampers over ``frictions`` (N, every friction
    damper alike; default 12 values from F_f/4 to 3·F_f of the first friction damper), on the
    harmonic-balance path over ``speeds`` (rad/s, default 600 from 30 rpm to ``top_speed``):
    :class:`FrictionStudy`. With ``optimise``, the friction force in ``bounds`` (default the
    range of ``frictions``) minimising max(amplitude / reference amplitude, force / reference
    force) by :func:`brent_minimize` to ``xtol`` N; ``reference`` (a linear machine, default the
    reference front loader) gives the normalising values."""
    from .machine import reference_machine

    paths = friction_paths(machine)
    if not paths:
        raise ArgumentError("machine: has no friction damper (a damper with `friction`); the friction study needs one")
    base = machine.damper_friction[int(paths[0].split("[")[1].split("]")[0])][0]
    if frictions is None:
        frictions = np.geomspace(max(base, 1.0) / 4.0, max(base, 1.0) * 3.0, 12)
    fr = np.asarray(frictions, dtype=float).ravel()
    if fr.size == 0 or not np.all(np.isfinite(fr)) or np.any(fr < 0):
        raise ArgumentError(f"frictions: expected friction forces >= 0 N, got {frictions!r}")
    w = _study_speeds(machine, speeds, top_speed)
    name, point = _probe(machine, probe)
    ref = reference if reference is not None else reference_machine()
    ref_amp, ref_force = reference_values(ref, w, point, top_speed)
    ms = [with_friction(machine, x) for x in fr]
    d = hb_batch(ms, w, point.tolist())
    amp = d["peak"].max(axis=1)
    at = d["peak_speed"][np.arange(len(fr)), d["peak"].argmax(axis=1)]
    study = FrictionStudy(machine.name, name, fr, amp, at, np.asarray(d["end_force"]), float(top_speed), ref.name,
                          ref_amp, ref_force, folds=list(d["folds"]))
    if optimise:
        lo, hi = (float(fr.min()), float(fr.max())) if bounds is None else (float(bounds[0]), float(bounds[1]))
        cache: dict[float, tuple[float, float]] = {}

        def evaluate(x):
            if x not in cache:
                e = hb_batch([with_friction(machine, x)], w, point.tolist())
                cache[x] = (float(e["peak"].max()), float(e["end_force"][0]))
            return cache[x]

        def worst(x):
            a, f = evaluate(x)
            return max(a / ref_amp, f / ref_force)

        x, fx, n = brent_minimize(worst, lo, hi, xtol=xtol)
        a, f = evaluate(x)
        study.optimum = {"friction": float(x), "amplitude": a, "force": f, "worst": float(fx), "evaluations": int(n),
                         "bounds": [lo, hi]}
    return study


def friction_for_peak(machine, target: float, bracket, speeds=None, probe=None, xtol: float = 1e-6) -> tuple[float, int]:
    """The friction force (N, every friction damper alike) in ``bracket`` at which the harmonic-
    balance resonance amplitude at the probe equals ``target`` (m): Brent's root finder, one path
    per evaluation. Returns (friction N, evaluations)."""
    w = _study_speeds(machine, speeds, TOP_SPEED) if speeds is None else speeds
    _, point = _probe(machine, probe)

    def g(x):
        d = hb_batch([with_friction(machine, x)], w, point.tolist())
        return float(d["peak"].max()) - target

    return brent_root(g, float(bracket[0]), float(bracket[1]), xtol=xtol)


__all__ = ["FrictionStudy", "friction_study", "friction_for_peak", "brent_minimize", "brent_root", "evaluate_hb",
           "hb_batch", "with_friction", "friction_paths", "TOP_SPEED"]

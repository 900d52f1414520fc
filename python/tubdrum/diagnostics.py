"""Warnings on valid input whose numbers a person should not take at face value: one place.

Every result that a person reads (unbalance response, run-up, audit, ``tubdrum check``) carries a
``warnings`` list of plain sentences built here; the CLI prints them and the report shows them.
The rules and their thresholds:

=======================  ===========================================================================
rule                     warns when
=======================  ===========================================================================
rigid-body motion        a mode at rest has no stiffness (A φ = 0): no spring holds the tub in that
                         direction, so a static offset is never restored and low-speed amplitudes
                         grow without bound
low damping              a mode with damping ratio ζ < ``LOW_DAMPING`` = 0.005 is crossed by the 1×
                         unbalance line inside the speed range or up to 10 % above it (its resonance
                         amplitude ∝ 1/ζ is set by damping the model barely has)
beyond the linear range  a 0-peak amplitude of a tub point exceeds ``LINEAR_FRACTION`` = 10 % of the
                         machine's characteristic length L, or a rotation exceeds ``LINEAR_ROTATION``
                         = 0.05 rad: the equations are linearised about small motion (docs/theory.md, "Linear validity"),
                         and sin ψ ≈ ψ is off by 0.04 % at 0.05 rad but 1.6 % at 0.3 rad
under-resolved step      a fixed step h gives fewer than ``STEPS_PER_PERIOD`` = 20 steps per period
                         of the highest mode or per drum revolution at the top speed (a 2nd-order
                         method's amplitude and phase errors grow as (ω·h)²)
=======================  ===========================================================================

L is the drum radius when ``[drum] radius`` is given, else the largest distance of a probe or an
element's attachment from the tub's centre of mass, else the tub's radius of gyration
√(J_max/m₁). The amplitudes checked are the ones a result reports: at the machine's probes, or at
the tub's centre of mass when it has none (and the audit's orbit at its probe).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import TubdrumError
from .units import MAX_SPEED, RPM_PER_RAD_S

#: Damping ratio below which a mode crossed in the speed range is warned about.
LOW_DAMPING = 0.005
#: 0-peak translation amplitude, as a fraction of the characteristic length, beyond which results warn.
LINEAR_FRACTION = 0.1
#: 0-peak rotation amplitude (rad) beyond which results warn.
LINEAR_ROTATION = 0.05
#: Fewest fixed steps per period of the fastest motion that pass without a warning.
STEPS_PER_PERIOD = 20
#: The speed range is extended by this factor when looking for lightly damped modes near it.
NEAR_RANGE = 1.1


def characteristic_length(machine) -> tuple[float, str]:
    """(L in m, where it comes from) for the linear-range rule (module docstring)."""
    d = machine.to_dict()
    r = (d.get("drum") or {}).get("radius")
    if isinstance(r, (int, float)) and not isinstance(r, bool) and math.isfinite(r) and r > 0:
        return float(r), "the drum radius"
    pts = [np.asarray(p, dtype=float) for p in machine.probes.values()]
    for kind in ("spring", "damper"):
        pts += [np.asarray(e["attach"], dtype=float) for e in d.get(kind, []) if "attach" in e]
    far = max((float(np.linalg.norm(p)) for p in pts), default=0.0)
    if far > 0:
        return far, "the largest distance of a probe or attachment from the tub's centre of mass"
    J = np.asarray(d["tub"]["inertia"], dtype=float)
    jmax = float(np.max(np.linalg.eigvalsh(J if J.ndim == 2 else np.diag(J))))
    return math.sqrt(max(jmax, 0.0) / float(d["tub"]["mass"])), "the tub's radius of gyration"


def _cache(machine) -> dict:
    c = getattr(machine, "_cache", None)
    return c if isinstance(c, dict) else {}


def rigid_body_warnings(machine) -> list[str]:
    """Unsupported rigid-body motion: modes at rest without stiffness."""
    key = "rigid_body"
    c = _cache(machine)
    if key in c:
        return list(c[key])
    um = machine.undamped_modes()
    rb = np.flatnonzero(um.rigid_body)
    out = []
    if rb.size:
        dom = um.dominant_coordinates()
        which = ", ".join(f"mode {k + 1} ({dom[k]})" for k in rb)
        out.append(f"unsupported rigid-body motion: {rb.size} of the 6 modes have no stiffness ({which}); no spring holds "
                   "the tub in that direction, so a static offset is never restored and low-speed amplitudes grow without "
                   "bound. Add springs (or lateral stiffness) that resist every translation and rotation.")
    c[key] = out
    return list(out)


def low_damping_warnings(machine, top_speed: float | None = None) -> list[str]:
    """Modes with ζ < LOW_DAMPING whose 1× critical speed lies below NEAR_RANGE × ``top_speed``
    (rad/s; default the machine's ``[operation] speed_rpm`` maximum)."""
    hi = float(machine.speed_range[1] if top_speed is None else top_speed)
    if not hi > 0:
        return []
    key = ("low_damping", hi)
    c = _cache(machine)
    if key in c:
        return list(c[key])
    out = []
    try:
        cb = machine.campbell(np.linspace(0.0, min(NEAR_RANGE * hi, MAX_SPEED), 201), progress=False)
        rows = [(c_.speed, c_.mode, c_.damping_ratio, c_.frequency_hz) for c_ in cb.critical]
    except TubdrumError:
        rows = []
    seen = set()
    for w, mode, zeta, f in rows:
        if not (zeta < LOW_DAMPING) or mode in seen:
            continue
        seen.add(mode)
        state = "unstable (negative damping)" if zeta < -1e-9 else f"below {LOW_DAMPING:g}"
        out.append(f"low damping: mode {mode + 1} ({f:.3g} Hz) is crossed at {w * RPM_PER_RAD_S:.0f} rpm with "
                   f"ζ = {_zeta(zeta)}, {state}: its resonance amplitude (∝ 1/ζ) is set by damping the model barely has; "
                   "add or move dampers so that they act on this mode.")
    c[key] = out
    return list(out)


def _zeta(z: float) -> str:
    s = f"{z:.4f}"
    return s[1:] if s.startswith("-") and float(s) == 0.0 else s


def amplitude_warnings(machine, translations: dict, rotation: float | None = None, what: str = "amplitude") -> list[str]:
    """``translations``: place -> largest 0-peak translation amplitude there (m); ``rotation``: the
    largest 0-peak rotation amplitude (rad). Warns beyond the linear range (module docstring)."""
    L, src = characteristic_length(machine)
    out = []
    lim = LINEAR_FRACTION * L
    worst = max(((p, float(a)) for p, a in translations.items() if np.isfinite(a)), key=lambda t: t[1], default=None)
    if worst is not None and worst[1] > lim:
        out.append(f"beyond the linear range: the {what} {_len(worst[1])} (0-peak) at {worst[0]} exceeds "
                   f"{LINEAR_FRACTION:.0%} of the characteristic length L = {_len(L)} ({src}); the model is linearised "
                   "about small motion, so this number is not a prediction of the real machine.")
    if rotation is not None and np.isfinite(rotation) and rotation > LINEAR_ROTATION:
        out.append(f"beyond the linear range: a tub rotation of {rotation:.3g} rad (0-peak) exceeds {LINEAR_ROTATION:g} rad; "
                   "the small-rotation model no longer holds.")
    for p, a in translations.items():
        if not np.isfinite(a):
            out.append(f"the {what} at {p} is not finite: the response is unbounded (an undamped resonance hit or an "
                       "unsupported direction).")
            break
    return out


#: Element strain ε below which a linear result is stated to be within the linear range.
VALIDITY_GOOD = 0.01
#: Element strain ε beyond which a linear result is stated to be outside the linear range.
VALIDITY_POOR = 0.10


def element_lengths(machine) -> list[tuple[str, np.ndarray, float]]:
    """(name, attachment point (m), drawn length ℓ₀ (m)) of every spring and damper whose length is
    known: ``length``, or |anchor − attach| for an anchored element."""
    d = machine.to_dict()
    out = []
    names = iter(machine.support_names)
    for kind in ("spring", "damper"):
        for e in d.get(kind, []):
            name = next(names)
            a = np.asarray(e["attach"], dtype=float)
            if "length" in e:
                out.append((name, a, float(e["length"])))
            elif "anchor" in e:
                out.append((name, a, float(np.linalg.norm(np.asarray(e["anchor"], dtype=float) - a))))
    return out


def linear_validity(machine, q: np.ndarray) -> "LinearValidity":
    """How far a linear result's own amplitudes ``q`` ((k, 6), complex amplitudes or a time history)
    are from the small-motion assumption: the a-priori bound of the large-motion model.

    The terms the linear model drops are, relative to the ones it keeps, of the order of the element
    strain ε = |u(aᵢ)|/ℓᵢ (the attachment's displacement over the element's drawn length: how far
    the element's direction turns) and of the rotation angles ψ (sin ψ ≈ ψ, the follower unbalance
    force). So ε < 1 % is within the linear range, 1–10 % approximate (expect differences of order
    ε from the nonlinear model at resonance), beyond 10 % outside it.
    """
    q = np.asarray(q)
    rot = float(np.max(np.abs(q[:, 3:]))) if q.size else 0.0
    strain, worst = 0.0, None
    for name, a, length in element_lengths(machine):
        if not length > 0:
            continue
        u = q @ machine.point_map(a.tolist()).T
        e = float(np.max(np.linalg.norm(np.abs(u), axis=1))) / length if q.size else 0.0
        if e > strain:
            strain, worst = e, name
    if worst is None:
        L, src = characteristic_length(machine)
        pts = dict(machine.probes) or {"the tub's centre of mass": np.zeros(3)}
        for name, r in pts.items():
            u = q @ machine.point_map(np.asarray(r).tolist()).T
            e = float(np.max(np.linalg.norm(np.abs(u), axis=1))) / L if q.size else 0.0
            if e > strain:
                strain, worst = e, f"{name} against L = {_len(L)} ({src})"
    return LinearValidity(strain=strain, element=worst, rotation=rot)


class LinearValidity:
    """The linear model's own statement of its validity for one result (:func:`linear_validity`).

    Attributes
    ----------
    strain : float — the largest element strain ε = |u|/ℓ over the result
    element : str or None — where it occurs
    rotation : float, rad — the largest rotation amplitude
    verdict : "linear" | "approximate" | "outside"
    """

    __slots__ = ("strain", "element", "rotation")

    def __init__(self, strain: float, element, rotation: float):
        self.strain, self.element, self.rotation = float(strain), element, float(rotation)

    @property
    def verdict(self) -> str:
        m = max(self.strain, self.rotation)
        if not np.isfinite(m) or m > VALIDITY_POOR:
            return "outside"
        return "linear" if m < VALIDITY_GOOD else "approximate"

    def __str__(self) -> str:
        where = f" ({self.element})" if self.element else ""
        head = (f"linear model: element strain ε = {self.strain:.2%}{where}, rotations up to {self.rotation:.3g} rad")
        tail = {
            "linear": "within the linear range (the neglected geometric terms are below 1 %)",
            "approximate": "approximate: the neglected geometric terms are of order ε, so expect differences of that "
                           "order from the nonlinear model at resonance (simulate(..., model=\"nonlinear\") checks it)",
            "outside": "outside the linear range: use the nonlinear model (simulate(..., model=\"nonlinear\"))",
        }[self.verdict]
        return f"{head}: {tail}."

    def __repr__(self) -> str:
        return f"<LinearValidity {self.verdict}: strain {self.strain:.3g}, rotation {self.rotation:.3g} rad>"


def _len(x: float) -> str:
    from .fmt import num

    return f"{num(x * 1e3, 1)} mm" if abs(x) < 1 else f"{num(x, 3)} m"


def step_warnings(machine, method: str, step: float | None, top_speed: float) -> list[str]:
    """A fixed step ``step`` (s) with fewer than STEPS_PER_PERIOD steps per period of the highest mode
    (undamped at rest, or gyroscopic at ``top_speed``) or per drum revolution at ``top_speed`` (rad/s)."""
    if step is None or not (step > 0):
        return []
    f_mode = float(np.max(machine.undamped_modes().frequencies_hz, initial=0.0))
    if top_speed > 0:
        try:
            f_mode = max(f_mode, float(np.nanmax(machine.modes(top_speed).frequencies_hz, initial=0.0)))
        except TubdrumError:
            pass
    f_rev = top_speed / (2 * math.pi)
    cands = [(f_mode, "the highest mode"), (f_rev, "a drum revolution at the top speed")]
    f, which = max(cands, key=lambda t: t[0])
    if not f > 0:
        return []
    per = 1.0 / (f * step)
    if per >= STEPS_PER_PERIOD:
        return []
    return [f"under-resolved time step: the fixed step {step:.3g} s ({method}) gives {per:.3g} steps per period of {which} "
            f"({f:.3g} Hz), fewer than {STEPS_PER_PERIOD}; amplitudes and phases are then wrong by a large factor. "
            f"Use step <= {1.0 / (STEPS_PER_PERIOD * f):.3g} s (or leave step unset)."]


def machine_warnings(machine, top_speed: float | None = None) -> list[str]:
    """The warnings that depend on the machine alone: rigid-body motion and low damping."""
    return rigid_body_warnings(machine) + low_damping_warnings(machine, top_speed)


__all__ = [
    "LOW_DAMPING", "LINEAR_FRACTION", "LINEAR_ROTATION", "STEPS_PER_PERIOD", "characteristic_length",
    "rigid_body_warnings", "low_damping_warnings", "amplitude_warnings", "step_warnings", "machine_warnings",
    "linear_validity", "LinearValidity", "element_lengths",
]

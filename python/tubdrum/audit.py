"""Design audit: the paper's layout requirements checked on any machine.

The theory manual (docs/theory.md, "The audit: the paper's five rules") lists five rules. Rules 4 and 5 each have a centre
part and an axes part, which can fail independently and are fixed by different changes, so the
audit reports them as two rules each — seven in all:

====  =====================================================  ==========================  =======
id    requirement                                            measured value              default
====  =====================================================  ==========================  =======
1     the tub's centre of mass O lies on the spin axis       √(x_D² + z_D²), m           5 mm
2     the spin axis Y is a principal axis of the tub (J₁)    angle Y ↔ nearest axis, deg 2°
3     the balanced drum's centre of mass is at O (d = 0)     |y_D|, m (axial part of d)  10 mm
4a    the centre of stiffness is at O                        l_c = |c_A|, m              10 mm
4b    principal stiffness axes ∥ principal inertia axes     largest angle, deg          2°
5a    the centre of damping is at O                          |c_D|, m                    20 mm
5b    principal damping axes ∥ principal inertia axes       largest angle, deg          5°
====  =====================================================  ==========================  =======

Rule 3 measures only the axial part y_D of d because the radial part (x_D, z_D) is rule 1: each
miss is then counted once, and d = 0 exactly when rules 1 and 3 both hold. The limits are
engineering defaults, not the paper's (it gives none): a few millimetres for what the factory
controls (axis, drum), 10 mm for the suspension's centre (about 5 % of the spring base of a 60 cm
front loader), 2° for axes; the damping limits are looser because the paper found the damping
mismatch "insignificant". Every limit is a keyword argument of :func:`audit`.

Geometry (computed in Rust, ``tubdrum::audit``): the j-th stiffness axis is the line of action
of the reaction −A·e_j to a unit translation along X, Y or Z; its point nearest O is
p_j = F_j × M_j / |F_j|² with F_j = A[0:3, j], M_j = A[3:6, j]. The centre of stiffness is the
point nearest to all three lines (least squares) and is the *main* centre when all three pass
within ``meet_tol_m`` of it. The principal stiffness axes are the eigenvectors of A[0:3, 0:3].
The same with D gives the damping axes and centre.

Cost of a rule: the rule alone is made to hold by building the corrected machine (how is stated
per rule, e.g. "every spring's attachment shifted by (0, 0, −38.2) mm"), and the peak front-edge
amplitude and the peak resultant force on the cabinet over ``[operation] speed_rpm`` are
recomputed for it. Amplitudes and forces are 0-to-peak in the worst direction (the semi-major
axis of the orbit ellipse).

Examples
--------
>>> import tubdrum
>>> au = tubdrum.reference_machine().audit()
>>> au.stiffness_center.shape
(3,)
>>> [r.id for r in au.rules]
['1', '2', '3', '4a', '4b', '5a', '5b']
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from . import _core, fmt
from .errors import ArgumentError

#: Default limits of :func:`audit` (distances in m, angles in degrees), read from the core, which
#: evaluates the rules.
DEFAULT_LIMITS: dict[str, float] = dict(_core.AUDIT_DEFAULT_LIMITS)

_AXES = ("X", "Y", "Z")


def _mm(v: float) -> str:
    return fmt.mm(v, 1)


def _vec_mm(v) -> str:
    if not np.all(np.isfinite(np.asarray(v, dtype=float))):
        return "n/a"
    return "(" + ", ".join(fmt.num(x * 1e3, 1) for x in v) + ") mm"


def _change_percent(corrected: float, actual: float) -> float:
    """(corrected − actual)/actual in %, NaN when the actual value is 0 (no unbalance: nothing moves)."""
    return 100.0 * (corrected / actual - 1.0) if actual > 0 and math.isfinite(actual) else math.nan


def _json_num(x: float):
    return float(x) if math.isfinite(x) else None


@dataclass(frozen=True)
class Term:
    """A matrix or forcing term that a rule's miss produces."""

    symbol: str  #: e.g. ``"a15"`` or ``"M_βx = m₂·z_D"``
    value: float  #: SI value
    unit: str  #: unit of ``value``
    couples: str  #: what it couples, e.g. ``"x with β"``

    def text(self) -> str:
        return f"{self.symbol} = {self.value:.4g} {self.unit} (couples {self.couples})"


@dataclass(frozen=True)
class Cost:
    """What the miss costs: the machine's figures against the corrected machine's (rule alone)."""

    peak_amplitude_m: float  #: peak amplitude at the probe over the speed range, this machine
    peak_amplitude_corrected_m: float  #: the same with this rule alone satisfied
    peak_force_n: float  #: peak resultant force on the cabinet, this machine
    peak_force_corrected_n: float  #: the same with this rule alone satisfied
    top_speed_amplitude_m: float
    top_speed_amplitude_corrected_m: float

    @property
    def amplitude_change_percent(self) -> float:
        """(corrected − actual)/actual of the peak amplitude, % (negative: satisfying the rule helps)."""
        return _change_percent(self.peak_amplitude_corrected_m, self.peak_amplitude_m)

    @property
    def force_change_percent(self) -> float:
        """(corrected − actual)/actual of the peak cabinet force, %."""
        return _change_percent(self.peak_force_corrected_n, self.peak_force_n)

    def to_json(self) -> dict:
        return {
            "peak_amplitude_mm": self.peak_amplitude_m * 1e3,
            "peak_amplitude_corrected_mm": self.peak_amplitude_corrected_m * 1e3,
            "peak_amplitude_change_percent": _json_num(self.amplitude_change_percent),
            "peak_force_n": self.peak_force_n,
            "peak_force_corrected_n": self.peak_force_corrected_n,
            "peak_force_change_percent": _json_num(self.force_change_percent),
            "top_speed_amplitude_mm": self.top_speed_amplitude_m * 1e3,
            "top_speed_amplitude_corrected_mm": self.top_speed_amplitude_corrected_m * 1e3,
        }


@dataclass(frozen=True)
class Rule:
    """One of the paper's requirements checked on a machine.

    ``value`` and ``limit`` are in ``unit``: ``"m"`` for distances, ``"deg"`` for angles.
    """

    id: str
    name: str
    passed: bool
    value: float
    limit: float
    unit: str
    explanation: str
    terms: tuple = ()
    cost: Optional[Cost] = None
    correction: str = ""  #: how the corrected machine was built
    corrected_machine: Any = None  #: the corrected :class:`tubdrum.Machine` (None for 4b/5b)

    def value_text(self, v: Optional[float] = None) -> str:
        v = self.value if v is None else v
        if not math.isfinite(v):
            return "n/a"
        return _mm(v) if self.unit == "m" else f"{v:.2f}°"

    def to_json(self) -> dict:
        key = "mm" if self.unit == "m" else "deg"
        scale = 1e3 if self.unit == "m" else 1.0
        return {
            "id": self.id,
            "name": self.name,
            "passed": bool(self.passed),
            f"value_{key}": self.value * scale if math.isfinite(self.value) else None,
            f"limit_{key}": self.limit * scale,
            "explanation": self.explanation,
            "terms": [{"symbol": t.symbol, "value": t.value, "unit": t.unit, "couples": t.couples} for t in self.terms],
            "correction": self.correction,
            "cost": self.cost.to_json() if self.cost else None,
        }


@dataclass(frozen=True)
class ElasticGeometry:
    """Axes, centre and principal axes of the springs (A) or the dampers (D)."""

    axis_points: np.ndarray  #: (3, 3) row j: point of the j-th axis nearest O, m
    axis_directions: np.ndarray  #: (3, 3) row j: unit direction of the j-th axis
    axis_pitches: np.ndarray  #: (3,) wrench pitch of each axis, m (0 for a pure force)
    pairwise_distances: np.ndarray  #: (3,) distances X–Y, X–Z, Y–Z between the axes, m
    center: Optional[np.ndarray]  #: (3,) least-squares centre, m
    center_distances: np.ndarray  #: (3,) distance of the centre from each axis, m
    is_main_center: bool  #: all three axes meet (within ``meet_tol_m``)
    principal_values: np.ndarray  #: (3,) principal stiffnesses (N/m) or dampings (N·s/m)
    principal_axes: np.ndarray  #: (3, 3) columns: principal axes matched to the tub's inertia axes
    principal_angles_deg: np.ndarray  #: (3,) angle of each to its inertia axis, degrees

    @classmethod
    def _from(cls, d):
        if d is None:
            return None
        p = d["principal"]
        return cls(
            axis_points=np.asarray(d["axis_points"]),
            axis_directions=np.asarray(d["axis_directions"]),
            axis_pitches=np.asarray(d["axis_pitches"]),
            pairwise_distances=np.asarray(d["pairwise_distances"]),
            center=None if d["center"] is None else np.asarray(d["center"]),
            center_distances=np.asarray(d["center_distances"]),
            is_main_center=bool(d["is_main_center"]),
            principal_values=np.asarray(p["values"]),
            principal_axes=np.asarray(p["axes"]),
            principal_angles_deg=np.asarray(p["angles_deg"]),
        )

    @property
    def main_center(self) -> Optional[np.ndarray]:
        """The main centre (all three axes meet), else None."""
        return self.center if self.is_main_center else None

    def to_json(self, unit: str) -> dict:
        f = lambda a: None if a is None else [None if not math.isfinite(x) else float(x) for x in np.ravel(a)]  # noqa: E731
        return {
            "axis_points_mm": [f(p * 1e3) for p in self.axis_points],
            "axis_directions": [f(u) for u in self.axis_directions],
            "axis_pitches_mm": f(self.axis_pitches * 1e3),
            "pairwise_distances_mm": f(self.pairwise_distances * 1e3),
            "center_mm": f(None if self.center is None else self.center * 1e3),
            "center_distances_mm": f(self.center_distances * 1e3),
            "is_main_center": self.is_main_center,
            f"principal_values_{unit}": f(self.principal_values),
            "principal_axes": [f(c) for c in self.principal_axes.T],
            "principal_angles_deg": f(self.principal_angles_deg),
        }


def _speed_grid(machine, speeds):
    if speeds is None:
        lo, hi = machine.speed_range
        return np.linspace(max(lo, hi / 400.0), hi, 400)
    from .units import check_speeds

    try:
        s = np.asarray(speeds, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ArgumentError(f"speeds: expected an array of speeds in rad/s, got {speeds!r}") from None
    check_speeds(s, "speeds")
    if s.size == 0 or np.any(s <= 0) or np.any(np.diff(s) <= 0):
        raise ArgumentError("speeds: expected a strictly increasing array of finite speeds > 0, rad/s")
    return s


def _probe(machine, probe):
    if probe is None:
        probes = machine.probes
        if "front edge top" in probes:
            return "front edge top", probes["front edge top"]
        if probes:
            name = next(iter(probes))
            return name, probes[name]
        return "tub centre of mass", np.zeros(3)
    if isinstance(probe, str):
        return probe, machine.point(probe)
    return "point " + _vec_mm(machine.point(probe)), machine.point(probe)


def _json_clean(o):
    """NaN and ±inf -> None, recursively (JSON has no such numbers)."""
    if isinstance(o, dict):
        return {k: _json_clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_json_clean(v) for v in o]
    if isinstance(o, (float, np.floating)):
        return float(o) if math.isfinite(o) else None
    return o


def _pct(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{fmt.num(x, 1) if x < 0 else '+' + fmt.num(x, 1)} %"


def _explain(rid, value, limit, passed, geo, el) -> str:
    verdict = "meets" if passed else "misses"
    xd, yd, zd = geo["drum_center"]
    if rid == "1":
        s = f"The spin axis passes {_mm(value)} from the tub's centre of mass (x_D = {_mm(xd)}, z_D = {_mm(zd)})"
    elif rid == "2":
        s = f"The spin axis Y is {value:.2f}° from the nearest principal axis of the tub's inertia J₁"
    elif rid == "3":
        s = f"The balanced drum's centre of mass sits {_mm(value)} along Y from the tub's (y_D = {_mm(yd)})"
    elif rid in ("4a", "5a"):
        what = "stiffness" if rid == "4a" else "damping"
        if el is None or el.center is None:
            return f"No centre of {what}: the elements do not resist translation in enough directions."
        c = el.center
        axis = _AXES[int(np.argmax(np.abs(c)))]
        sym = "l_c" if rid == "4a" else "l_d"
        meet = (
            "all three axes meet there (main centre)"
            if el.is_main_center
            else "the three axes are skew, passing " + ", ".join(f"{_mm(d)}" for d in el.center_distances) + " from it"
        )
        s = f"The centre of {what} is at {_vec_mm(c)}, {sym} = {_mm(value)} from O, mostly along {axis}; {meet}"
    else:
        what = "stiffness" if rid == "4b" else "damping"
        if el is None:
            return f"No {what} elements."
        ang = ", ".join(f"{a:.2f}°" for a in el.principal_angles_deg)
        s = f"The principal {what} axes are turned ({ang}) from the tub's principal inertia axes"
    lim = _mm(limit) if rid in ("1", "3", "4a", "5a") else f"{limit:.2f}°"
    return f"{s}: it {verdict} the limit of {lim}."


class AuditResult:
    """The audit of one machine: geometry, rules, costs. Build it with :func:`audit`.

    Attributes
    ----------
    stiffness_center : (3,) ndarray
        Centre of stiffness, m (NaN when undefined).
    damping_center : (3,) ndarray or None
        Centre of damping, m (None without dampers).
    l_c : float
        Distance of the centre of stiffness from O, m.
    rules : list of :class:`Rule`
    stiffness, damping : :class:`ElasticGeometry`
    system_center_of_mass : (3,) ndarray, m
    tub_principal_axes, system_principal_axes : (3, 3) ndarray (columns)
    tub_principal_moments, system_principal_moments : (3,) ndarray, kg·m²
    """

    def __init__(self, machine, raw, probe_name, probe_point, speeds, meet_tol):
        self.machine = machine
        self.limits = {r["limit_name"]: float(r["limit"]) for r in raw["rules"]}
        self.probe = probe_name
        self.probe_point = np.asarray(probe_point)
        self.speeds = speeds
        self.meet_tol_m = meet_tol
        g = raw["geometry"]
        self._geo = g
        self.stiffness = ElasticGeometry._from(g["stiffness"])
        self.damping = ElasticGeometry._from(g["damping"])
        nan3 = np.full(3, np.nan)
        self.stiffness_center = self.stiffness.center if self.stiffness.center is not None else nan3
        self.damping_center = None if self.damping is None else (self.damping.center if self.damping.center is not None else nan3)
        self.main_stiffness_center = self.stiffness.main_center
        self.l_c = float(np.linalg.norm(self.stiffness_center))
        self.system_center_of_mass = np.asarray(g["system_center_of_mass"])
        self.drum_center = np.asarray(g["drum_center"])
        self.tub_principal_axes = np.asarray(g["tub_principal"]["axes"])
        self.tub_principal_moments = np.asarray(g["tub_principal"]["values"])
        self.system_principal_axes = np.asarray(g["system_principal"]["axes"])
        self.system_principal_moments = np.asarray(g["system_principal"]["values"])
        self.elements = g["elements"]
        base = raw["base"]
        self.peak_amplitude_m = float(base["peak_amplitude"][0])
        self.peak_amplitude_speed = float(base["peak_amplitude_speed"][0])
        self.peak_force_n = float(base["peak_force"])
        self.peak_force_speed = float(base["peak_force_speed"])
        self.top_speed_amplitude_m = float(base["top_speed_amplitude"][0])
        # the layout rules are the tub's in its supports (with a cabinet: the cabinet held in place)
        self.matrices = machine.tub_matrices() if getattr(machine, "has_cabinet", False) else machine.matrices()
        self._centrifugal = [Term(*t) for t in raw["centrifugal"]]
        corr = {c["rule"]: c for c in raw["corrections"]}
        self.corrected = corr
        self.rules: list[Rule] = []
        # value, limit, verdict and terms come from the core's rule checks; here they are formatted
        for r in raw["rules"]:
            rid, v, lim, passed = r["id"], float(r["value"]), float(r["limit"]), bool(r["passed"])
            el = self.stiffness if rid[0] == "4" else (self.damping if rid[0] == "5" else None)
            expl = _explain(rid, v, lim, passed, g, el) if r["applies"] else "No dampers: the rule does not apply."
            c = corr.get(rid)
            cost = None
            if c is not None:
                cm = c["metrics"]
                cost = Cost(
                    peak_amplitude_m=self.peak_amplitude_m,
                    peak_amplitude_corrected_m=float(cm["peak_amplitude"][0]),
                    peak_force_n=self.peak_force_n,
                    peak_force_corrected_n=float(cm["peak_force"]),
                    top_speed_amplitude_m=self.top_speed_amplitude_m,
                    top_speed_amplitude_corrected_m=float(cm["top_speed_amplitude"][0]),
                )
            cm_machine = None
            if c is not None and c["machine"] is not None:
                from .machine import Machine

                cm_machine = Machine(c["machine"])
            self.rules.append(
                Rule(
                    id=rid,
                    name=f"{rid}: {r['name']}",
                    passed=passed,
                    value=v,
                    limit=lim,
                    unit=r["unit"],
                    explanation=expl,
                    terms=tuple(Term(*t) for t in r["terms"]),
                    cost=cost,
                    correction=c["how"] if c else "",
                    corrected_machine=cm_machine,
                )
            )

        from .diagnostics import amplitude_warnings, machine_warnings

        self.warnings: list[str] = machine_warnings(machine, float(np.max(speeds)))
        self.warnings += amplitude_warnings(machine, {repr(probe_name): self.peak_amplitude_m}, None,
                                            "peak orbit semi-major axis")
        # with a cabinet: the floor transmissibility of the 12-coordinate model (tub + cabinet on its feet)
        self.floor_transmissibility = None
        self.floor_transmissibility_max = math.nan
        self.floor_transmissibility_speed = math.nan
        self.peak_floor_force_n = math.nan
        self.peak_floor_force_speed = math.nan
        if getattr(machine, "has_cabinet", False):
            from . import cabinet

            w = np.asarray(speeds, float)
            w = w[w > 0]
            if w.size and cabinet.unbalance_amount(machine) > 0:
                tr, ff = cabinet.floor_transmissibility(machine, w)
                self.floor_transmissibility = tr
                k, j = int(np.argmax(tr)), int(np.argmax(ff))
                self.floor_transmissibility_max, self.floor_transmissibility_speed = float(tr[k]), float(w[k])
                self.peak_floor_force_n, self.peak_floor_force_speed = float(ff[j]), float(w[j])

    # ------------------------------------------------------------------ access
    @property
    def passed(self) -> bool:
        """True when every rule passes."""
        return all(r.passed for r in self.rules)

    def rule(self, rid: str) -> Rule:
        """The rule with id ``rid`` ("1", "2", "3", "4a", "4b", "5a", "5b")."""
        for r in self.rules:
            if r.id == rid:
                return r
        raise ArgumentError(f"rule: unknown id {rid!r}; the rules are {[r.id for r in self.rules]}")

    def corrected_matrices(self, rid: str) -> dict:
        """M, A, D (6, 6) of the machine corrected for rule ``rid`` alone."""
        self.rule(rid)
        c = self.corrected[rid]
        return {"M": np.asarray(c["M"]), "A": np.asarray(c["A"]), "D": np.asarray(c["D"])}

    # ------------------------------------------------------------------ text
    def summary(self) -> str:
        """A report a designer can read."""
        L = []
        L.append(f"Design audit: {self.machine.name}")
        if self.machine.uses_paper_projection:
            L.append("  (elements use the paper's projections, docs/theory.md, 'Element tensors and projections')")
        L.append(f"  system centre of mass {_vec_mm(self.system_center_of_mass)}; drum centre d = {_vec_mm(self.drum_center)}")
        L.append(
            "  tub principal moments "
            + ", ".join(f"{v:.3f}" for v in self.tub_principal_moments)
            + " kg m^2 (axes matched to X, Y, Z)"
        )
        for label, el, unit, scale in (("stiffness", self.stiffness, "N/mm", 1e-3), ("damping", self.damping, "N s/m", 1.0)):
            if el is None:
                L.append(f"  {label}: no elements")
                continue
            L.append(f"  {label} axes (point nearest O; direction):")
            for j in range(3):
                p, u = el.axis_points[j], el.axis_directions[j]
                if not np.all(np.isfinite(p)):
                    L.append(f"    {_AXES[j]}: none (no {label} along {_AXES[j]})")
                    continue
                pitch = f", pitch {_mm(el.axis_pitches[j])}" if abs(el.axis_pitches[j]) > 1e-6 else ""
                L.append(f"    {_AXES[j]}: {_vec_mm(p)}; ({u[0]:+.3f}, {u[1]:+.3f}, {u[2]:+.3f}){pitch}")
            pd = el.pairwise_distances
            if np.any(np.isfinite(pd)):
                L.append(f"    distances between axes: X-Y {_mm(pd[0])}, X-Z {_mm(pd[1])}, Y-Z {_mm(pd[2])}")
            if el.center is not None:
                kind = "main centre (all three axes meet)" if el.is_main_center else "nearest point to the three skew axes"
                L.append(f"    centre of {label}: {_vec_mm(el.center)}, {_mm(np.linalg.norm(el.center))} from O ({kind})")
            L.append(
                f"    principal {label}: "
                + ", ".join(f"{v * scale:.3g}" if v != 0 else "0" for v in el.principal_values)
                + f" {unit}; angles to the inertia axes "
                + ", ".join(fmt.num(a, 2) for a in el.principal_angles_deg)
                + " deg"
            )
        lo, hi = self.machine.speed_range_rpm
        if self.peak_amplitude_m > 0 or self.peak_force_n > 0:
            L.append(
                f"  at {self.probe!r} over {fmt.num(lo, 0)}-{fmt.num(hi, 0)} rpm: peak orbit semi-major axis "
                f"{_mm(self.peak_amplitude_m)} (the 0-peak amplitude in the orbit's worst direction) "
                f"at {fmt.num(self.peak_amplitude_speed * 30 / math.pi, 0)} rpm; peak cabinet force {fmt.num(self.peak_force_n, 1)} N "
                f"at {fmt.num(self.peak_force_speed * 30 / math.pi, 0)} rpm (0-peak, worst direction)"
            )
        else:
            L.append(f"  at {self.probe!r} over {fmt.num(lo, 0)}-{fmt.num(hi, 0)} rpm: no unbalance, so nothing moves "
                     "(amplitude and cabinet force 0); the rules below still describe the layout")
        if self.floor_transmissibility is not None:
            L.append(
                "  floor (12-coordinate model, tub + cabinet on its feet): transmissibility (largest total floor force "
                f"over a revolution / U w^2) {fmt.num(self.floor_transmissibility_max, 3)} at "
                f"{fmt.num(self.floor_transmissibility_speed * 30 / math.pi, 0)} rpm; peak total floor force "
                f"{fmt.num(self.peak_floor_force_n, 1)} N at {fmt.num(self.peak_floor_force_speed * 30 / math.pi, 0)} rpm. "
                "The rules and their costs below are the tub's in its supports, the cabinet held in place."
            )
        n_fail = sum(not r.passed for r in self.rules)
        L.append(f"Rules ({len(self.rules) - n_fail} of {len(self.rules)} met):")
        for r in self.rules:
            L.append(f"  [{'PASS' if r.passed else 'MISS'}] {r.name}: {r.value_text()} (limit {r.value_text(r.limit)})")
            L.append(f"         {r.explanation}")
            for t in r.terms:
                L.append(f"         -> {t.text()}")
            if r.cost is not None and not (r.value <= 1e-9) and r.cost.peak_amplitude_m > 0:
                c = r.cost
                L.append(
                    f"         if met alone ({r.correction}): peak orbit semi-major axis {_mm(c.peak_amplitude_m)} -> "
                    f"{_mm(c.peak_amplitude_corrected_m)} ({_pct(c.amplitude_change_percent)}), peak force "
                    f"{fmt.num(c.peak_force_n, 1)} -> {fmt.num(c.peak_force_corrected_n, 1)} N ({_pct(c.force_change_percent)})"
                )
        clear = getattr(self, "clearance", None)
        if clear is not None:
            L.append(f"End stops (clearance - static approach - orbit excursion, {clear.model}):")
            L += [f"  [{'PASS' if m > 0 else 'MISS'}] {line}" for m, line in zip(clear.min_margin, clear.lines())]
        if self.warnings:
            L.append("Warnings:")
            L += [f"  ! {w}" for w in self.warnings]
        if self._centrifugal:
            L.append(
                "  note: centrifugal moments of stiffness "
                + ", ".join(f"{t.symbol} = {t.value:.4g} N m" for t in self._centrifugal)
                + " remain; no rule above removes them (mirror-symmetric layouts do)."
            )
        return "\n".join(L)

    def __repr__(self) -> str:
        fails = [r.id for r in self.rules if not r.passed]
        fr = f", friction dampers {self.friction}" if getattr(self, "friction", None) else ""
        return (f"<AuditResult {self.machine.name!r}: {len(self.rules) - len(fails)}/{len(self.rules)} rules met"
                f"{', misses ' + ' '.join(fails) if fails else ''}{fr}>")

    def to_json(self) -> dict:
        """A JSON-ready dict (units in the key names); values that are not finite (an undefined
        centre, a rule that does not apply) are None."""
        return _json_clean(self._json())

    def _json(self) -> dict:
        f = lambda a: [float(x) for x in np.ravel(a)]  # noqa: E731
        return {
            "machine": self.machine.name,
            "probe": self.probe,
            "speed_rpm": list(self.machine.speed_range_rpm),
            "limits": {k: v for k, v in self.limits.items()},
            "passed": self.passed,
            "system_center_of_mass_mm": f(self.system_center_of_mass * 1e3),
            "drum_center_mm": f(self.drum_center * 1e3),
            "stiffness_center_mm": [None if not math.isfinite(x) else x for x in f(self.stiffness_center * 1e3)],
            "damping_center_mm": None if self.damping_center is None else f(self.damping_center * 1e3),
            "l_c_mm": self.l_c * 1e3,
            "tub_principal_moments_kg_m2": f(self.tub_principal_moments),
            "tub_principal_axes": [f(c) for c in self.tub_principal_axes.T],
            "system_principal_moments_kg_m2": f(self.system_principal_moments),
            "system_principal_axes": [f(c) for c in self.system_principal_axes.T],
            "stiffness": self.stiffness.to_json("n_per_m"),
            "damping": None if self.damping is None else self.damping.to_json("n_s_per_m"),
            "peak_amplitude_mm": self.peak_amplitude_m * 1e3,
            "peak_amplitude_speed_rpm": self.peak_amplitude_speed * 30 / math.pi,
            "peak_force_n": self.peak_force_n,
            "peak_force_speed_rpm": self.peak_force_speed * 30 / math.pi,
            "peak_amplitude_measure": "orbit semi-major axis (0-peak amplitude in the orbit's worst direction)",
            "rules": [r.to_json() for r in self.rules],
            "floor_transmissibility_max": self.floor_transmissibility_max,
            "floor_transmissibility_speed_rpm": self.floor_transmissibility_speed * 30 / math.pi,
            "peak_floor_force_n": self.peak_floor_force_n,
            "peak_floor_force_speed_rpm": self.peak_floor_force_speed * 30 / math.pi,
            "stops": _clearance_json(getattr(self, "clearance", None)),
            "warnings": list(self.warnings),
        }

    # ------------------------------------------------------------------ picture
    def plot(self, *, element_length: float = 0.12):
        """The machine in three views (front XZ, side YZ, top XY): centre of mass, drum axis,
        centres and axes of stiffness and damping, springs and dampers drawn from their attachment
        along their main direction; misses in red. Returns a matplotlib Figure."""
        return _audit_figure(self, element_length=element_length)


def audit(
    machine,
    *,
    probe=None,
    speeds=None,
    meet_tol_m: float = 1e-6,
    axis_offset_m: float = DEFAULT_LIMITS["axis_offset_m"],
    principal_axis_deg: float = DEFAULT_LIMITS["principal_axis_deg"],
    drum_offset_m: float = DEFAULT_LIMITS["drum_offset_m"],
    stiffness_center_m: float = DEFAULT_LIMITS["stiffness_center_m"],
    stiffness_axes_deg: float = DEFAULT_LIMITS["stiffness_axes_deg"],
    damping_center_m: float = DEFAULT_LIMITS["damping_center_m"],
    damping_axes_deg: float = DEFAULT_LIMITS["damping_axes_deg"],
    limits: Optional[dict] = None,
    friction: Optional[str] = None,
) -> AuditResult:
    """Checks the paper's layout requirements on ``machine`` (see the module docstring).

    Parameters
    ----------
    probe : str or (3,) point, optional
        Where the cost is measured; default the probe ``"front edge top"`` (else the first probe).
    speeds : array, optional
        Speed grid in rad/s (strictly increasing, > 0); default 400 speeds over ``[operation] speed_rpm``.
    meet_tol_m : float
        Three axes "meet" (a main centre) when all pass within this distance of the centre, m.
    axis_offset_m ... damping_axes_deg : float
        The limits of rules 1–5b (m or degrees, >= 0); ``limits`` may give them as a dict instead.

    Examples
    --------
    >>> import tubdrum
    >>> au = tubdrum.reference_machine().audit(stiffness_center_m=0.05)
    >>> au.rule("4a").limit
    0.05
    """
    given = {
        "axis_offset_m": axis_offset_m,
        "principal_axis_deg": principal_axis_deg,
        "drum_offset_m": drum_offset_m,
        "stiffness_center_m": stiffness_center_m,
        "stiffness_axes_deg": stiffness_axes_deg,
        "damping_center_m": damping_center_m,
        "damping_axes_deg": damping_axes_deg,
    }
    if limits is not None:
        if not isinstance(limits, dict):
            raise ArgumentError(f"limits: expected a dict of limit name -> value, got {type(limits).__name__}")
        given.update(limits)
    pairs = []
    for k, v in given.items():
        if not isinstance(k, str):
            raise ArgumentError(f"limits: limit names must be strings, got {k!r}")
        try:
            pairs.append((k, float(v)))
        except (TypeError, ValueError):
            raise ArgumentError(f"{k}: expected a number, got {v!r}") from None
    try:
        tol = float(meet_tol_m)
    except (TypeError, ValueError):
        raise ArgumentError(f"meet_tol_m: expected a number, got {meet_tol_m!r}") from None
    if not (math.isfinite(tol) and tol >= 0):
        raise ArgumentError(f"meet_tol_m: must be a finite distance >= 0, m (got {meet_tol_m!r})")
    name, point = _probe(machine, probe)
    s = _speed_grid(machine, speeds)
    machine, state = machine._friction_view(friction)
    raw = _core.audit_run(machine._native, np.asarray([point], dtype=float), s, tol, True, pairs)
    out = AuditResult(machine, raw, name, point, s, tol)
    out.friction = state  # the friction dampers' state the audit took ("stuck", "slipping", None)
    # the end stops' margins of the same linear response (None without [[stop]] entries)
    out.clearance = machine.clearance(s, model="linear") if machine.stop_names else None
    return out



def _clearance_json(clear) -> list:
    """Each stop's clearance, smallest margin (and its speed) and first contact speed, JSON-ready."""
    if clear is None:
        return []
    out = []
    for j, name in enumerate(clear.stop_names):
        i = int(np.argmin(clear.margin[:, j]))
        fc = clear.first_contact_speed[j]
        out.append({"stop": name, "clearance_mm": float(clear.clearance[j] * 1e3),
                    "smallest_margin_mm": float(clear.margin[i, j] * 1e3),
                    "smallest_margin_speed_rpm": float(clear.speeds[i] * 30 / math.pi),
                    "first_contact_speed_rpm": None if fc is None else float(fc * 30 / math.pi),
                    "passed": bool(clear.margin[i, j] > 0), "model": clear.model})
    return out


_VIEWS = (("front (XZ, from the door)", 0, 2), ("side (YZ)", 1, 2), ("top (XY)", 0, 1))


def _audit_figure(au: "AuditResult", element_length: float = 0.12):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Rectangle

    from .plotting import COLORS, new_figure, title

    red, ok, grey = "#c0392b", "#27ae60", "#7f8c8d"
    spring_c, damper_c = COLORS[0], COLORS[3]
    fail = {r.id: not r.passed for r in au.rules}
    fig, axes = new_figure(1, 3, width=13.0, height=5.0)
    drum = au.machine.to_dict().get("drum", {})
    radius, length = drum.get("radius"), drum.get("length")
    d = au.drum_center * 1e3
    pts = [np.zeros(3), d] + [np.asarray(e["attach"]) * 1e3 for e in au.elements]
    for el in (au.stiffness, au.damping):
        if el is not None and el.center is not None:
            pts.append(el.center * 1e3)
    pts = np.array(pts)
    ext = np.max(np.abs(pts), axis=0)
    if radius:
        ext = np.maximum(ext, [radius * 1e3, (length or 0) * 500 + abs(d[1]), radius * 1e3])
    span = float(np.max(ext)) * 1.35 + element_length * 1e3

    def draw_line(ax, p, u, h, v, half, **kw):
        q = np.array([p[h], p[v]])
        w = np.array([u[h], u[v]])
        if np.linalg.norm(w) < 0.05:  # the line is normal to this view: a point
            ax.plot(q[0], q[1], marker="o", ms=4, mfc="none", mec=kw.get("color"), alpha=kw.get("alpha", 1.0))
            return
        w = w / np.linalg.norm(w)
        a, b = q - half * w, q + half * w
        ax.plot([a[0], b[0]], [a[1], b[1]], **kw)

    for ax, (label, h, v) in zip(axes, _VIEWS):
        ax.set_title(label, fontsize=10)
        ax.set_xlabel(f"{_AXES[h]} (mm)")
        ax.set_ylabel(f"{_AXES[v]} (mm)")
        # drum outline
        if radius:
            R = radius * 1e3
            if (h, v) == (0, 2):
                ax.add_patch(Circle((d[0], d[2]), R, fill=False, ec="#bfc9ca", lw=1.2))
            elif length:
                Ld = length * 1e3
                if h == 1:
                    ax.add_patch(Rectangle((d[1] - Ld / 2, d[2] - R), Ld, 2 * R, fill=False, ec="#bfc9ca", lw=1.2))
                else:
                    ax.add_patch(Rectangle((d[0] - R, d[1] - Ld / 2), 2 * R, Ld, fill=False, ec="#bfc9ca", lw=1.2))
        # drum axis (Y through x_D, z_D)
        axc = red if fail.get("1") else grey
        draw_line(ax, d, np.array([0.0, 1.0, 0.0]), h, v, span, color=axc, lw=1.2, ls=(0, (8, 3)))
        # tub principal axis nearest Y when rule 2 misses
        if fail.get("2"):
            draw_line(ax, np.zeros(3), au.tub_principal_axes[:, 1], h, v, span * 0.8, color=red, lw=1.0, ls=":")
        # supports
        for e in sorted(au.elements, key=lambda e: e["kind"] == "spring"):  # springs drawn over dampers
            a = np.asarray(e["attach"]) * 1e3
            K = np.asarray(e["tensor"])
            w, V = np.linalg.eigh(0.5 * (K + K.T))
            n = V[:, int(np.argmax(w))]
            if np.dot(n, a) < 0:
                n = -n
            b = a + element_length * 1e3 * n
            col = spring_c if e["kind"] == "spring" else damper_c
            ax.plot([a[h], b[h]], [a[v], b[v]], color=col, lw=2.2 if e["kind"] == "spring" else 3.2,
                    alpha=0.85, solid_capstyle="round")
            ax.plot(a[h], a[v], "o", color=col, ms=4)
        # stiffness and damping: axes, centre, principal axes
        for el, rid, col, ls in ((au.stiffness, "4", spring_c, "-"), (au.damping, "5", damper_c, "-.")):
            if el is None:
                continue
            for j in range(3):
                p, u = el.axis_points[j] * 1e3, el.axis_directions[j]
                if np.all(np.isfinite(p)):
                    draw_line(ax, p, u, h, v, span * 0.9, color=col, lw=0.8, ls=ls, alpha=0.45)
            if el.center is not None:
                c = el.center * 1e3
                cc = red if fail.get(rid + "a") else ok
                if fail.get(rid + "a"):
                    ax.plot([0, c[h]], [0, c[v]], color=red, lw=1.0, ls="--")
                ax.plot(c[h], c[v], marker="*" if rid == "4" else "P", ms=13, mfc=cc, mec="k", mew=0.6, zorder=6)
                pc = red if fail.get(rid + "b") else col
                for k in range(3):
                    u = el.principal_axes[:, k]
                    if np.hypot(u[h], u[v]) > 0.05:
                        ax.annotate("", xy=(c[h] + 40 * u[h], c[v] + 40 * u[v]), xytext=(c[h], c[v]),
                                    arrowprops=dict(arrowstyle="->", color=pc, lw=1.3))
        # centres of mass
        ax.plot(0, 0, marker="o", ms=10, mfc="white", mec="k", mew=1.4, zorder=7)
        ax.plot(0, 0, marker="+", ms=10, color="k", mew=1.4, zorder=8)
        dc = red if (fail.get("3") or fail.get("1")) else "k"
        ax.plot(d[h], d[v], marker="D", ms=6, mfc=dc, mec="k", zorder=7)
        ax.set_xlim(-span, span)
        ax.set_ylim(-span, span)
        ax.set_aspect("equal")
    handles = [
        Line2D([], [], marker="o", ls="none", mfc="white", mec="k", label="tub centre of mass O"),
        Line2D([], [], marker="D", ls="none", mfc="k", mec="k", label="drum centre of mass d"),
        Line2D([], [], color=grey, ls=(0, (8, 3)), label="drum spin axis"),
        Line2D([], [], color=spring_c, lw=2.2, label="springs (attachment, main direction)"),
        Line2D([], [], color=damper_c, lw=3.2, label="dampers"),
        Line2D([], [], marker="*", ls="none", ms=12, mfc=ok, mec="k", label="centre of stiffness"),
        Line2D([], [], marker="P", ls="none", ms=10, mfc=ok, mec="k", label="centre of damping"),
        Line2D([], [], color=spring_c, lw=0.8, alpha=0.6, label="stiffness axes"),
        Line2D([], [], color=damper_c, lw=0.8, ls="-.", alpha=0.6, label="damping axes"),
        Line2D([], [], color=red, lw=1.5, label="miss (rule not met)"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=5, fontsize=8, frameon=False)
    misses = [r.id for r in au.rules if not r.passed]
    case = "Design audit: " + ("all rules met" if not misses else "misses rule " + ", ".join(misses))
    title(fig, au.machine.name, case)
    return fig

__all__ = ["audit", "AuditResult", "Rule", "Term", "Cost", "ElasticGeometry", "DEFAULT_LIMITS"]

"""Steady-state unbalance response (docs/theory.md, "Steady state").

At constant drum speed ω the response is q(t) = Re(X·e^{iωt}) with

    (A − ω²M + iω(G(ω) + D)) X = F(ω),   F(ω) = Σ Uₖ ω² e^{iφₖ} [1, 0, i ; pₖ × (1, 0, i)]

All amplitudes are complex **0-to-peak** amplitudes in SI units (m, rad, N, N·m); peak-to-peak
is twice that and is labelled so wherever it is offered. The whole speed array is solved in one
Rust call (batched kernel, rayon across speeds, GIL released).

Examples
--------
>>> import numpy as np, tubdrum
>>> m = tubdrum.reference_machine()
>>> r = m.unbalance_response(tubdrum.rpm(np.linspace(100, 1200, 50)))
>>> r.q.shape, r.at("front edge top").shape, r.support_forces.shape
((50, 6), (50, 3), (50, 6, 3))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from . import _core
from .errors import ArgumentError
from .units import COORDINATE_LABELS, COORDINATES, RPM_PER_RAD_S, check_result_bytes, check_speeds

DIRECTIONS = ("x", "y", "z")
_UNBALANCE_KEYS = ("amount", "mass", "radius", "axial", "phase_deg", "name")


# ----------------------------------------------------------------------------- argument helpers
def as_speeds(speeds, name: str = "speeds") -> np.ndarray:
    """A 1-D float array of speeds (rad/s); raises :class:`ArgumentError` naming ``name``."""
    if speeds is None:
        raise ArgumentError(f"{name}: expected an array of speeds in rad/s, got None")
    try:
        w = np.asarray(speeds, dtype=float)  # no copy of a float array before its size is known
        if w.ndim == 0:
            w = w.reshape(1)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name}: expected an array of speeds in rad/s, got {speeds!r}") from None
    if w.ndim != 1:
        raise ArgumentError(f"{name}: expected a 1-D array of speeds, got shape {w.shape}")
    if w.size == 0:
        raise ArgumentError(f"{name}: must hold at least one speed (rad/s)")
    # the common case in two reductions (NaN fails both comparisons, ±inf one of them);
    # check_speeds names the entry at fault otherwise
    if not (w.min() >= 0.0 and w.max() <= _core.MAX_SPEED):
        check_speeds(w, name)
    return np.array(w, dtype=float, order="C")  # a copy: the result never aliases the caller's array


def _unbalance_tuples(unbalances) -> list[tuple]:
    if isinstance(unbalances, Mapping):
        unbalances = [unbalances]
    try:
        items = list(unbalances)
    except TypeError:
        raise ArgumentError("unbalances: expected a list of dicts {amount, axial, phase_deg}") from None
    out = []
    for i, u in enumerate(items):
        if not isinstance(u, Mapping):
            raise ArgumentError(f"unbalances[{i}]: expected a dict with amount (kg m) or mass + radius, axial, phase_deg")
        for k in u:
            if k not in _UNBALANCE_KEYS:
                import difflib

                near = difflib.get_close_matches(str(k), _UNBALANCE_KEYS, n=1)
                hint = f" (did you mean `{near[0]}`?)" if near else ""
                raise ArgumentError(f"unbalances[{i}].{k}: unknown key{hint}. Allowed here: {', '.join(_UNBALANCE_KEYS)}.")

        def num(key, default=None):
            v = u.get(key, default)
            if v is None:
                return None
            try:
                return float(v)
            except (TypeError, ValueError):
                raise ArgumentError(f"unbalances[{i}].{key}: expected a number, got {v!r}") from None

        out.append((num("amount"), num("mass"), num("radius"), num("axial"), num("phase_deg", 0.0)))
    return out


def static_unbalance(amount: float, axial: float | None = None, phase_deg: float = 0.0) -> list[dict]:
    """One unbalance U = m·r (kg·m) in the plane ``axial`` (m; default: the drum's centre y_D)."""
    u = {"amount": amount, "phase_deg": phase_deg}
    if axial is not None:
        u["axial"] = axial
    return [u]


def couple_unbalance(amount: float, axial_front: float, axial_back: float, phase_deg: float = 0.0) -> list[dict]:
    """A pure couple: two equal unbalances U (kg·m) 180° apart in the planes ``axial_front`` and
    ``axial_back`` (m); moment U·|Δy| (kg·m²), no net force."""
    return [
        {"amount": amount, "axial": axial_front, "phase_deg": phase_deg},
        {"amount": amount, "axial": axial_back, "phase_deg": phase_deg + 180.0},
    ]


def dynamic_unbalance(
    static_amount: float, couple_amount: float, axial_front: float, axial_back: float,
    static_axial: float | None = None, static_phase_deg: float = 0.0, couple_phase_deg: float = 90.0,
) -> list[dict]:
    """A static unbalance plus a couple (the general rigid-rotor unbalance)."""
    return static_unbalance(static_amount, static_axial, static_phase_deg) + couple_unbalance(
        couple_amount, axial_front, axial_back, couple_phase_deg
    )


# ----------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Peak:
    """A local maximum of an amplitude curve (0-peak), on the speed grid."""

    output: str
    direction: str
    speed: float  # rad/s
    amplitude: float  # 0-peak, m (or rad, N)

    @property
    def speed_rpm(self) -> float:
        """The peak's speed, rpm."""
        return self.speed * RPM_PER_RAD_S


class UnbalanceResponse:
    """Steady-state unbalance response over a set of speeds.

    Attributes
    ----------
    speeds : (k,) float, rad/s
    q : (k, 6) complex, 0-peak amplitudes of [x, y, z, α, β, γ] (m, rad)
    support_forces : (k, n, 3) complex, N: force each support transmits to the cabinet (springs
        K·T(r)·X first, then dampers iω·H·T(r)·X, file order; names in ``support_names``)
    total_force : (k, 3) complex, N: Σ of the support forces
    total_moment : (k, 3) complex, N·m: Σ rᵢ × Fᵢ about the tub's centre of mass O
    """

    def __init__(self, machine, speeds: np.ndarray, d: dict, unbalances=None):
        self.machine = machine
        self.machine_name = machine.name
        self.speeds = speeds
        self.q = d["q"]
        # support forces and totals: computed in Rust on first use (most sweeps of a response
        # need only q or a point), or given
        self._supports = d if "support_forces" in d else None
        self.support_names = machine.support_names
        self.paper_projection = machine.uses_paper_projection
        self.unbalances = unbalances
        self._warnings = None

    #: The model that produced it.
    model = "linear"
    #: How the friction dampers were taken ("stuck" or "slipping"; None without friction dampers).
    friction = None

    def __repr__(self) -> str:
        fr = f", friction dampers {self.friction}" if self.friction else ""
        return (f"<UnbalanceResponse {self.machine_name!r}: {len(self.speeds)} speeds "
                f"{self.speeds_rpm.min():.0f}–{self.speeds_rpm.max():.0f} rpm{fr}>")

    @property
    def speeds_rpm(self) -> np.ndarray:
        """The speeds, rpm."""
        return self.speeds * RPM_PER_RAD_S

    def _support_arrays(self) -> dict:
        if self._supports is None:
            n = len(self.support_names) + 2  # every support, the total force and the total moment
            check_result_bytes(2 * 48.0 * n * len(self.speeds), "support_forces",
                               f"the support forces of {n - 2} supports at {len(self.speeds)} speeds")
            self._supports = _core.support_amplitudes(self.machine._native, self.speeds, self.q)
        return self._supports

    @property
    def support_forces(self) -> np.ndarray:
        """(k, n, 3) complex, N: the force each support transmits to the cabinet."""
        return self._support_arrays()["support_forces"]

    @property
    def foot_forces(self) -> np.ndarray:
        """(k, n_feet, 3) complex, N: the floor's reaction on each foot, for a machine with a
        ``[cabinet]`` (:mod:`tubdrum.cabinet`); a machine without one has no feet."""
        raise ArgumentError("foot_forces: the machine has no [cabinet] on [[foot]] entries; its supports are fixed "
                            "to the ground (see support_forces for what they transmit)")

    @property
    def total_force(self) -> np.ndarray:
        """(k, 3) complex, N: Σ of the support forces."""
        return self._support_arrays()["total_force"]

    @property
    def total_moment(self) -> np.ndarray:
        """(k, 3) complex, N·m: Σ rᵢ × Fᵢ about the tub's centre of mass O."""
        return self._support_arrays()["total_moment"]

    def at(self, point) -> np.ndarray:
        """Complex 0-peak amplitude (k, 3), m, of a tub point: a probe name or [x, y, z] (m).

        T(r)·X = u + ψ × r.
        """
        return self.machine.linear_point_motion(self.q, point)

    def _curves(self, output) -> tuple[np.ndarray, list[str], str]:
        """Complex curves (k, m), their direction names and the output's label."""
        if output is None or (isinstance(output, str) and output == "q"):
            return self.q, list(COORDINATES), "q"
        if isinstance(output, str) and output in COORDINATES:
            j = COORDINATES.index(output)
            return self.q[:, j:j + 1], [output], output
        if isinstance(output, str) and output in ("support_force", "total_force"):
            return self.total_force, list(DIRECTIONS), "total support force"
        if isinstance(output, str) and output == "total_moment":
            return self.total_moment, list(DIRECTIONS), "total support moment"
        if isinstance(output, str) and output in self.support_names:
            i = self.support_names.index(output)
            return self.support_forces[:, i, :], list(DIRECTIONS), f"force of {output}"
        label = output if isinstance(output, str) else f"point {np.round(self.machine.point(output), 4).tolist()}"
        return self.at(output), list(DIRECTIONS), label

    def _measures(self, output) -> list:
        """The refined-peak measures (see :func:`refined_peaks`) of each curve of ``_curves(output)``."""
        if output is None or (isinstance(output, str) and output == "q"):
            return [("coordinate", j, [0.0, 0.0, 0.0]) for j in range(6)]
        if isinstance(output, str) and output in COORDINATES:
            return [("coordinate", COORDINATES.index(output), [0.0, 0.0, 0.0])]
        if isinstance(output, str) and output in ("support_force", "total_force"):
            return [("total_force", c, [0.0, 0.0, 0.0]) for c in range(3)]
        if isinstance(output, str) and output == "total_moment":
            return [("total_moment", c, [0.0, 0.0, 0.0]) for c in range(3)]
        if isinstance(output, str) and output in self.support_names:
            i = self.support_names.index(output)
            return [("support_component", 3 * i + c, [0.0, 0.0, 0.0]) for c in range(3)]
        r = self.machine.point(output).tolist()
        return [("direction", c, r) for c in range(3)]

    def amplitude(self, output="q", peak_to_peak: bool = False) -> np.ndarray:
        """Real amplitude |X| per speed and direction (0-peak; ×2 with ``peak_to_peak=True``).

        ``output``: "q" (k, 6), a coordinate name ("x" … "gamma") (k, 1), a probe name or [x, y, z]
        (k, 3), a support name, "total_force" or "total_moment" (k, 3).
        """
        c, _, _ = self._curves(output)
        return np.abs(c) * (2.0 if peak_to_peak else 1.0)

    def phase_deg(self, output="q") -> np.ndarray:
        """Phase of each complex amplitude, degrees: q(t) = |X| cos(ωt + phase), θ(0) = 0."""
        c, _, _ = self._curves(output)
        return np.degrees(np.angle(c))

    def peaks(self, output="q", min_prominence: float = 0.05) -> list[Peak]:
        """Local maxima of each direction's 0-peak amplitude (speed and size), found on the speed
        grid, ignoring bumps smaller than ``min_prominence`` × that curve's largest value, and each
        refined between its grid neighbours (:func:`refined_peaks`). A maximum at either end of the
        speed range is not a resonance peak and is not reported."""
        c, names, label = self._curves(output)
        measures = self._measures(output)
        a = np.abs(c)
        order = np.argsort(self.speeds, kind="stable")
        w, a = self.speeds[order], a[order]
        out = []
        for j, name in enumerate(names):
            y = a[:, j]
            top = y.max() if y.size else 0.0
            if not top > 0:
                continue
            for i in range(1, len(y) - 1):
                if y[i] > y[i - 1] and y[i] >= y[i + 1]:
                    left = y[: i + 1].min()
                    right = y[i:].min()
                    if y[i] - max(left, right) >= min_prominence * top:
                        v, at = self._refined([measures[j]], w[i - 1:i + 2])
                        out.append(Peak(label, name, float(at[0]), float(v[0])))
        return out

    # ------------------------------------------------------------------------- refined peaks
    def _refined(self, measures, speeds=None) -> tuple[np.ndarray, np.ndarray]:
        tup = None if self.unbalances is None else _unbalance_tuples(self.unbalances)
        return refined_peaks(self.machine, self.speeds if speeds is None else speeds, measures, tup)

    def peak_amplitudes(self, point) -> tuple[np.ndarray, np.ndarray]:
        """Largest single-direction 0-peak amplitude of a tub point (probe name or [x, y, z], m) in
        x, y and z over the speeds, each refined between grid speeds (the audit's golden-section
        search around every local maximum of the grid): (amplitudes (3,) m, speeds (3,) rad/s)."""
        r = self.machine.point(point).tolist()
        return self._refined([("direction", j, r) for j in range(3)])

    def orbit_peak(self, point) -> tuple[float, float]:
        """Largest orbit semi-major axis of a tub point over the speeds (the worst direction of the
        orbit ellipse, the audit's amplitude), refined: (m, rad/s)."""
        v, w = self._refined([("orbit", 0, self.machine.point(point).tolist())])
        return float(v[0]), float(w[0])

    def support_force_peaks(self) -> tuple[np.ndarray, np.ndarray]:
        """Largest |F| = √(Σ|F_c|²) of each support over the speeds, refined: (N (n,), rad/s (n,)),
        in :attr:`support_names` order."""
        return self._refined([("support", i, [0.0, 0.0, 0.0]) for i in range(len(self.support_names))])

    @property
    def warnings(self) -> list[str]:
        """Sentences on what in this response a person should not take at face value (rigid-body
        motion, lightly damped modes in the range, amplitudes beyond the linear range):
        :mod:`tubdrum.diagnostics`. Computed when first read."""
        if self._warnings is None:
            from .diagnostics import amplitude_warnings, machine_warnings

            top = float(np.max(self.speeds))
            out = machine_warnings(self.machine, top)
            pts = dict(self.machine.probes) or {"the tub's centre of mass": np.zeros(3)}
            trans = {repr(n) if n in self.machine.probes else n: float(np.max(self.peak_amplitudes(p)[0])) for n, p in pts.items()}
            rot = float(np.max(np.abs(self.q[:, 3:]))) if self.q.size else 0.0
            out += amplitude_warnings(self.machine, trans, rot, "steady-state amplitude")
            self._warnings = out
        return list(self._warnings)

    @property
    def linear_validity(self):
        """The linear model's statement of its own validity for this response: the largest element
        strain ε = |u|/ℓ and rotation (:func:`tubdrum.diagnostics.linear_validity`). ``str()`` of it
        is a sentence for people."""
        from .diagnostics import linear_validity

        return linear_validity(self.machine, self.q)

    def max(self, output="q") -> tuple[np.ndarray, np.ndarray]:
        """Largest 0-peak amplitude per direction and the speed (rad/s) where it occurs, refined
        between grid speeds (:func:`refined_peaks`)."""
        return self._refined(self._measures(output))

    # ------------------------------------------------------------------------- plots
    def plot(self, output="q", *, directions: Sequence[str] | None = None, log: bool = False,
             phase: bool = True, peak_to_peak: bool = False, label: str | None = None, axes=None,
             title: str | None = None):
        """Amplitude (mm or mrad; N for forces) and phase (deg) against rpm.

        ``output`` as in :meth:`amplitude`; ``directions`` selects curves (e.g. ["y"] or
        ["alpha", "gamma"]); ``log`` uses a log amplitude axis; ``axes`` (amplitude, phase) draws
        onto existing axes (for several variants on one plot, with ``label`` in the legend).
        Returns the Figure.
        """
        from . import plotting

        c, names, out_label = self._curves(output)
        sel = [i for i, n in enumerate(names) if directions is None or n in directions]
        if directions is not None and not sel:
            raise ArgumentError(f"directions: none of {list(directions)} in {names}")
        if axes is None:
            fig, ax = plotting.new_figure(2 if phase else 1, 1, sharex=True, height=5.6 if phase else 3.8)
            ax = list(np.atleast_1d(ax))
        else:
            ax = list(np.atleast_1d(axes))
            fig = ax[0].figure
        is_force = "force" in out_label
        is_moment = "moment" in out_label
        x = self.speeds_rpm
        for i in sel:
            n = names[i]
            rot = n in ("alpha", "beta", "gamma")
            scale = 1.0 if (is_force or is_moment) else 1e3
            lab = COORDINATE_LABELS[COORDINATES.index(n)] if n in COORDINATES else n
            if label is not None:
                lab = f"{label}: {lab}" if len(sel) > 1 else label
            color = plotting.COORD_COLORS.get(n) if label is None else None
            style = "--" if rot and output in (None, "q") else "-"
            ax[0].plot(x, np.abs(c[:, i]) * scale * (2 if peak_to_peak else 1), style, color=color, lw=1.4, label=lab)
            if phase and len(ax) > 1:
                ax[1].plot(x, np.degrees(np.angle(c[:, i])), style, color=color, lw=1.0, label=lab)
        kind = "peak-to-peak" if peak_to_peak else "0-peak"
        if is_force:
            unit = "N"
        elif is_moment:
            unit = "N·m"
        elif output in (None, "q") or (isinstance(output, str) and output in COORDINATES and output in ("alpha", "beta", "gamma")):
            unit = "mm, mrad"
        else:
            unit = "mm"
        ax[0].set_ylabel(f"amplitude, {kind} [{unit}]", fontsize=9)
        if log:
            ax[0].set_yscale("log")
        else:
            ax[0].set_ylim(bottom=0)
        if phase and len(ax) > 1:
            ax[1].set_ylabel("phase [deg]", fontsize=9)
            ax[1].set_ylim(-180, 180)
            ax[1].set_yticks([-180, -90, 0, 90, 180])
        ax[-1].set_xlabel("drum speed [rpm]", fontsize=9)
        ax[0].legend(fontsize=8, ncol=3 if len(sel) > 3 else 1, loc="best")
        if axes is None:
            note = " (paper projection)" if self.paper_projection else ""
            plotting.title(fig, self.machine_name + note, title or f"Unbalance response: {out_label}")
        return fig

    def plot_polar(self, point="front edge top", direction: str | None = None, title: str | None = None):
        """Polar (Nyquist-style) plot of a point's complex amplitude as speed rises: one curve per
        direction (or only ``direction``), mm, with rpm marks. Returns the Figure."""
        from . import plotting

        c, names, label = self._curves(point)
        sel = [i for i, n in enumerate(names) if direction is None or n == direction]
        if not sel:
            raise ArgumentError(f"direction: expected one of {names}, got {direction!r}")
        fig, ax = plotting.new_figure(1, 1, width=5.6, height=5.6)
        scale = 1.0 if "force" in label or "moment" in label else 1e3
        unit = "N" if scale == 1.0 else "mm"
        rpm = self.speeds_rpm
        for i in sel:
            z = c[:, i] * scale
            color = plotting.COORD_COLORS.get(names[i])
            ax.plot(z.real, z.imag, color=color, lw=1.4, label=names[i])
            # marks evenly spaced along the curve (arc length), so they spread over the loops
            # instead of piling up where the response hardly moves
            arc = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(z)))])
            targets = np.linspace(0.0, arc[-1], 9)[1:]
            marks = np.unique(np.searchsorted(arc, targets).clip(0, len(z) - 1))
            ax.plot(z.real[marks], z.imag[marks], "o", color=color, ms=3)
            for k in marks:
                ax.annotate(f"{rpm[k]:.0f}", (z.real[k], z.imag[k]), fontsize=7, color=color,
                            xytext=(3, 3), textcoords="offset points")
        ax.axhline(0, color="#7f8c8d", lw=0.6)
        ax.axvline(0, color="#7f8c8d", lw=0.6)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"Re, 0-peak [{unit}]", fontsize=9)
        ax.set_ylabel(f"Im, 0-peak [{unit}]", fontsize=9)
        ax.legend(fontsize=8)
        plotting.title(fig, self.machine_name, title or f"Polar response: {label} (marks in rpm)")
        return fig


def compare(responses: Iterable[UnbalanceResponse], labels: Iterable[str], output="q", *,
            direction: str, log: bool = False, phase: bool = False, title: str | None = None):
    """Several responses (variants) on one axes: ``direction``'s amplitude (and phase) against rpm,
    one line per response, with a legend. Returns the Figure."""
    from . import plotting

    responses, labels = list(responses), list(labels)
    if len(responses) != len(labels) or not responses:
        raise ArgumentError("labels: need one label per response (and at least one response)")
    fig, ax = plotting.new_figure(2 if phase else 1, 1, sharex=True, height=5.6 if phase else 4.2)
    ax = list(np.atleast_1d(ax))
    for k, (r, lab) in enumerate(zip(responses, labels)):
        c, names, out_label = r._curves(output)
        if direction not in names:
            raise ArgumentError(f"direction: expected one of {names}, got {direction!r}")
        j = names.index(direction)
        rot = direction in ("alpha", "beta", "gamma")
        scale = 1.0 if "force" in out_label or "moment" in out_label else 1e3
        color = plotting.COLORS[k % len(plotting.COLORS)]
        ax[0].plot(r.speeds_rpm, np.abs(c[:, j]) * scale, color=color, lw=1.4, label=lab)
        if phase:
            ax[1].plot(r.speeds_rpm, np.degrees(np.angle(c[:, j])), color=color, lw=1.0)
    first = responses[0]
    _, _, out_label = first._curves(output)
    unit = "N" if "force" in out_label else ("mrad" if direction in ("alpha", "beta", "gamma") else "mm")
    sym = COORDINATE_LABELS[COORDINATES.index(direction)] if direction in COORDINATES else direction
    ax[0].set_ylabel(f"{sym} amplitude, 0-peak [{unit}]", fontsize=9)
    if log:
        ax[0].set_yscale("log")
    else:
        ax[0].set_ylim(bottom=0)
    if phase:
        ax[1].set_ylabel("phase [deg]", fontsize=9)
        ax[1].set_ylim(-180, 180)
        ax[1].set_yticks([-180, -90, 0, 90, 180])
    ax[-1].set_xlabel("drum speed [rpm]", fontsize=9)
    ax[0].legend(fontsize=8, ncol=2 if len(responses) > 5 else 1)
    note = " (paper projection)" if first.paper_projection else ""
    plotting.title(fig, first.machine_name + note, title or f"{out_label}: {sym}")
    return fig


def refined_peaks(machine, speeds, measures, unbalances=None) -> tuple[np.ndarray, np.ndarray]:
    """The one peak refinement of every reported peak (Rust, ``tubdrum::audit::refined_peaks``, the
    audit's): per measure the grid maximum over ``speeds`` (rad/s), then every local maximum of
    the grid polished by golden section between its neighbours. ``measures``: (kind, index,
    point) with kind "direction" (index 0/1/2 = x/y/z at point, m), "orbit" (semi-major axis at
    point), "support" (|F| of support index) or "cabinet_force". ``unbalances``: tuples as
    :func:`unbalance_response` converts them. Returns (values (n,), speeds (n,) rad/s)."""
    w = np.unique(as_speeds(speeds))
    ms = [(str(k), int(i), [float(x) for x in p]) for k, i, p in measures]
    at, v = _core.refined_peaks(machine._native, np.ascontiguousarray(w), ms, unbalances)
    return np.asarray(v), np.asarray(at)


MODELS = ("linear", "harmonic-balance", "auto")


def unbalance_response(machine, speeds, unbalances: Any = None, model: str = "auto",
                       friction: str | None = None, stops: bool = False, harmonics: int = 1,
                       samples: int | None = None) -> UnbalanceResponse:
    """Steady-state response of ``machine`` at ``speeds`` (rad/s, finite, ≥ 0).

    ``model``: "linear" (the linear steady state; friction dampers taken ``friction`` = "slipping",
    the default, or "stuck"), "harmonic-balance" (first-harmonic balance with each friction
    damper's describing function, continued through folds: a :class:`HarmonicBalanceResponse`;
    needs increasing speeds and a friction damper) or "auto" (harmonic balance when the machine
    has friction dampers and no ``friction`` state is asked for, else linear). ``stops=True`` puts
    the end stops' contact forces into the harmonic balance (the first harmonic over the orbit's
    contact arcs: a stiffening that can fold the resonance); by default stops, as in the linear
    response, only set the clearance margins (:meth:`Machine.clearance`).

    ``harmonics`` (harmonic balance only): 1, the default, is the first-harmonic balance of the
    linearised structure with describing functions; 2 to 15 is the multi-harmonic balance of the
    large-motion model (alternating frequency–time: the exact element geometry, finite rotations,
    gravity and each friction loop's higher harmonics; ``samples`` per revolution, default
    32·harmonics, at least 64). It is what a long constant-speed run of the large-motion model
    settles to (7 harmonics: within 0.1 % of it at the friction machine's resonance peak), and
    costs about 100× the first-harmonic balance.

    ``unbalances`` replaces the machine's ``[[unbalance]]`` list: a list of dicts with ``amount``
    (kg·m, or ``mass`` kg and ``radius`` m), ``axial`` (m, default the drum's centre) and
    ``phase_deg``; see :func:`static_unbalance`, :func:`couple_unbalance`,
    :func:`dynamic_unbalance`. Raises :class:`ArgumentError` for bad arguments and
    :class:`NumericalError` when a speed hits an undamped resonance exactly.
    """
    if not isinstance(model, str) or model not in MODELS:
        import difflib

        near = difflib.get_close_matches(str(model), MODELS, n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise ArgumentError(f"model: unknown model {model!r}{hint}; allowed: \"linear\", \"harmonic-balance\", \"auto\"")
    if model == "auto":
        model = "harmonic-balance" if (machine.has_friction and friction is None and unbalances is None
                                       and not machine.has_cabinet) else "linear"
    if model == "harmonic-balance" and machine.has_cabinet:
        raise ArgumentError("model: the harmonic balance does not take a [cabinet]; use model=\"linear\" with "
                            "friction=\"stuck\" or \"slipping\" for the 12-coordinate response")
    harmonics = _check_harmonics(harmonics, samples)
    if harmonics > 1 and model != "harmonic-balance":
        raise ArgumentError(f"harmonics: {harmonics} harmonics are a harmonic balance; use model=\"harmonic-balance\" "
                            "(a linear response has one harmonic)")
    if model == "harmonic-balance":
        if friction is not None:
            raise ArgumentError("friction: the harmonic balance models the friction dampers themselves; "
                                "friction=\"stuck\"/\"slipping\" is for model=\"linear\"")
        if unbalances is not None:
            raise ArgumentError("unbalances: the harmonic balance uses the machine's own unbalances; change them "
                                "with m.with_changes(...)")
        return harmonic_balance(machine, speeds, stops=stops, harmonics=harmonics, samples=samples)
    if stops:
        raise ArgumentError("stops: only the harmonic balance takes the stops' contact forces; a linear response "
                            "gives their clearance margins (m.clearance)")
    # q (k, 6) complex is built twice in Rust and once in numpy, with the speeds: ≈ 300 B per speed
    # (the support forces, ≈ 48 B per support and speed, are checked when first read); checked
    # before the speeds are copied
    k = np.size(speeds) if isinstance(speeds, np.ndarray) else (len(speeds) if hasattr(speeds, "__len__") else 1)
    check_result_bytes(300.0 * k, "speeds", f"a response at {k} speeds")
    w = as_speeds(speeds)
    tup = None if unbalances is None else _unbalance_tuples(unbalances)
    m, state = machine._friction_view(friction)
    if m.has_cabinet:
        from . import cabinet

        r = cabinet.unbalance_response(m, w, unbalances)
        r.friction = state
        return r
    d = _core.unbalance_response(m._native, w, tup, supports=False)
    r = UnbalanceResponse(m, w, d, unbalances)
    r.friction = state
    return r


class HarmonicBalanceResponse(UnbalanceResponse):
    """Steady state of a machine with friction dampers by first-harmonic balance, continued in
    speed through folds (docs/theory.md, "Steady state with friction").

    Every output is given at the path's points, in path order:

    Attributes
    ----------
    path_speeds : (k,) float, rad/s — may turn back at folds (then a speed appears up to three times)
    speeds : the same array (so the linear response's methods apply)
    q : (k, 6) complex, 0-peak first-harmonic amplitudes (m, rad)
    stable : (k,) bool — slow-flow stability of each point (first-order averaging of the first
        harmonic; it agrees with the first-harmonic Hill method on the tests' paths)
    growth : (k,) float, 1/s — the largest real part of the slow-flow eigenvalues (< 0 stable)
    is_fold : (k,) bool — the point is a turning point of the path
    folds : (n,) float, rad/s — speeds of the turning points (jumps of a slow sweep)
    elongations : (k, n_f) float, m — amplitude of each friction damper's axial elongation
    friction_dampers : list of int — the friction dampers' indices among the dampers
    support_forces, total_force, total_moment : as the linear response; a friction damper's
        force is its dashpot's iω·H·T·X plus the first harmonic of its slider-and-mount chain
    model : "harmonic-balance"
    harmonics : int — 1: the first-harmonic balance of the linearised structure with describing
        functions; > 1: the multi-harmonic balance of the large-motion model (``structure`` says which)
    structure : str — the equations balanced
    q_harmonics : (k, H + 1, 6) complex — harmonics 0..H of q − q_s (h = 0 the mean offset), only
        with harmonics > 1 (then ``q`` is the first harmonic, ``at`` uses the exact point
        kinematics and the support forces are the first harmonics of the exact element forces)
    residuals : (k,) float — each point's relative residual (harmonics > 1; converged below 1e-8)
    skipped_speeds : (n,) float, rad/s — speeds of the first-harmonic path where no guess of the
        multi-harmonic balance converged (to 1e-4); they are left out of every array and named
        in ``warnings``
    steps, rejected, newton_iterations : what the continuation cost
    """

    model = "harmonic-balance"
    friction = None

    def __init__(self, machine, d: dict):
        w = np.asarray(d["path_speeds"], dtype=float)
        super().__init__(machine, w, d, None)
        self.path_speeds = w
        self.stable = np.asarray(d["stable"], dtype=bool)
        self.growth = np.asarray(d["growth"], dtype=float)
        self.is_fold = np.asarray(d["fold"], dtype=bool)
        self.folds = w[self.is_fold]
        self.elongations = np.asarray(d["elongations"], dtype=float)
        self.friction_dampers = list(d["friction_dampers"])
        self.steps = int(d["steps"])
        self.rejected = int(d["rejected"])
        self.newton_iterations = int(d["newton_iterations"])
        self.q_harmonics = d.get("harmonics")
        self.harmonics = 1 if self.q_harmonics is None else int(self.q_harmonics.shape[1]) - 1
        self.samples = d.get("samples")
        self.residuals = d.get("residuals")
        self.skipped_speeds = np.asarray(d.get("skipped_speeds", np.zeros(0)), dtype=float)
        self.structure = ("linearised structure, describing functions" if self.harmonics == 1 else
                          f"large-motion model, {self.harmonics} harmonics, {self.samples} samples per revolution")

    def __repr__(self) -> str:
        f = ", ".join(f"{x * RPM_PER_RAD_S:.1f}" for x in self.folds) or "none"
        skip = f", {self.skipped_speeds.size} speeds not converged" if self.skipped_speeds.size else ""
        return (f"<HarmonicBalanceResponse {self.machine_name!r}: {len(self.path_speeds)} path points "
                f"{self.speeds_rpm.min():.0f}–{self.speeds_rpm.max():.0f} rpm, folds at [{f}] rpm, "
                f"{int(np.count_nonzero(~self.stable))} unstable points{skip} (model harmonic-balance, {self.structure})>")

    def point_harmonics(self, point) -> np.ndarray:
        """(k, H + 1, 3) complex, m: harmonics 0..H of a tub point's displacement (a probe name or
        [x, y, z] m) by the exact point kinematics p = r + R·a (harmonics > 1; with one harmonic,
        the first harmonic T(r)·X in slot 1 and a zero mean)."""
        if self.harmonics == 1:
            out = np.zeros((len(self.path_speeds), 2, 3), complex)
            out[:, 1] = self.machine.linear_point_motion(self.q, point)
            return out
        r = [float(v) for v in self.machine.point(point)]
        return _core.multi_harmonic_point(self.machine._native, self.q_harmonics, r, int(self.samples))

    def at(self, point) -> np.ndarray:
        """Complex 0-peak first-harmonic amplitude (k, 3), m, of a tub point (a probe name or
        [x, y, z] m): T(r)·X with one harmonic, the exact kinematics' first harmonic with more."""
        if self.harmonics == 1:
            return self.machine.linear_point_motion(self.q, point)
        return self.point_harmonics(point)[:, 1, :]

    def _path_max(self, curves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = np.abs(curves)
        i = np.argmax(a, axis=0)
        return a[i, np.arange(a.shape[1])], self.path_speeds[i]

    def _refined(self, measures, speeds=None):
        """The path's own largest values (no re-solve between points: the path is the result);
        with ``speeds``, over the path points within their range only (a local peak)."""
        vals, at = [], []
        sel = np.ones(len(self.path_speeds), bool)
        if speeds is not None:
            s = np.asarray(speeds, dtype=float)
            sel = (self.path_speeds >= s.min()) & (self.path_speeds <= s.max())
        for kind, idx, point in measures:
            if kind == "coordinate":
                c = self.q[:, idx]
            elif kind == "direction":
                c = self.at(point)[:, idx]
            elif kind == "orbit":
                u = self.at(point)
                c = np.array([np.linalg.svd(np.stack([x.real, x.imag], axis=1), compute_uv=False)[0] for x in u])
            elif kind == "total_force":
                c = self.total_force[:, idx]
            elif kind == "total_moment":
                c = self.total_moment[:, idx]
            elif kind == "support_component":
                c = self.support_forces.reshape(len(self.path_speeds), -1)[:, idx]
            elif kind == "support":
                c = np.linalg.norm(self.support_forces[:, idx, :], axis=1)
            else:
                raise ArgumentError(f"measure {kind!r} is not available on a harmonic-balance path")
            a = np.where(sel, np.abs(c), -np.inf)
            j = int(np.argmax(a))
            vals.append(float(a[j]))
            at.append(float(self.path_speeds[j]))
        return np.asarray(vals), np.asarray(at)

    def peaks(self, output="q", min_prominence: float = 0.05) -> list[Peak]:
        """Local maxima of each direction's 0-peak amplitude along the path (in path order, so the
        branches of a fold are not mixed), ignoring bumps smaller than ``min_prominence`` × that
        curve's largest value; the path's own points, not refined."""
        c, names, label = self._curves(output)
        a = np.abs(c)
        out = []
        for j, name in enumerate(names):
            y = a[:, j]
            top = y.max() if y.size else 0.0
            if not top > 0:
                continue
            for i in range(1, len(y) - 1):
                if y[i] > y[i - 1] and y[i] >= y[i + 1] and y[i] - max(y[: i + 1].min(), y[i:].min()) >= min_prominence * top:
                    out.append(Peak(label, name, float(self.path_speeds[i]), float(y[i])))
        return out

    @property
    def warnings(self) -> list[str]:
        """Sentences on what a person should not take at face value: unstable path points."""
        out = []
        if np.any(~self.stable):
            w = self.path_speeds[~self.stable] * RPM_PER_RAD_S
            out.append(f"{int(np.count_nonzero(~self.stable))} path points between {w.min():.0f} and {w.max():.0f} rpm "
                       "are unstable (slow flow of the first harmonic): a slow sweep jumps across them at the folds")
        if self.skipped_speeds.size:
            rpm = ", ".join(f"{x * RPM_PER_RAD_S:.1f}" for x in self.skipped_speeds)
            out.append(f"the multi-harmonic balance did not converge at {self.skipped_speeds.size} speeds ({rpm} rpm); "
                       "they are left out of the path (fewer harmonics, or harmonics=1, may reach them)")
        if self.residuals is not None and np.any(self.residuals > 1e-8):
            bad = self.residuals > 1e-8
            w = self.path_speeds[bad] * RPM_PER_RAD_S
            out.append(f"{int(np.count_nonzero(bad))} points between {w.min():.0f} and {w.max():.0f} rpm converged only to a "
                       f"relative residual of {self.residuals.max():.1e} (Newton stalled at a kink of the friction "
                       "loops); their amplitudes are good to about that fraction")
        return out

    def table(self) -> list[dict]:
        """The path as rows: speed (rad/s, rpm), front-edge (first probe) amplitude per direction
        (m, 0-peak), stability and fold flags."""
        probe = next(iter(self.machine.probes), None)
        amp = np.abs(self.at(probe)) if probe is not None else np.abs(self.q[:, :3])
        return [{"speed": float(w), "speed_rpm": float(w * RPM_PER_RAD_S), "amplitude": amp[i].tolist(),
                 "stable": bool(self.stable[i]), "fold": bool(self.is_fold[i])}
                for i, w in enumerate(self.path_speeds)]


def _check_harmonics(harmonics, samples) -> int:
    """``harmonics`` and ``samples`` converted to ints (their ranges are the core's to check:
    harmonics 1 to 15, samples 4·harmonics + 2 to 16384), or ArgumentError naming the argument."""
    def whole(value, name):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= int(value) < 2 ** 31:
            raise ArgumentError(f"{name}: must be a whole number (got {value!r}); harmonics from 1 to 15, samples per "
                                "revolution from 4·harmonics + 2 to 16384")
        return int(value)

    h = whole(harmonics, "harmonics")
    if samples is not None:
        whole(samples, "samples")
        if h == 1:
            raise ArgumentError("samples: the first-harmonic balance (harmonics=1) is solved in closed form and takes no samples")
    return h


def harmonic_balance(machine, speeds, stops: bool = False, harmonics: int = 1,
                     samples: int | None = None) -> HarmonicBalanceResponse:
    """The harmonic-balance steady state of a machine with friction dampers over ``speeds``
    (rad/s, strictly increasing), continued through folds: :class:`HarmonicBalanceResponse`.
    One Rust call for the whole path (GIL released). ``stops``: include the end stops' contact
    forces (see :func:`unbalance_response`). ``harmonics`` > 1: at every point of the
    first-harmonic path, the multi-harmonic balance of the large-motion model (``samples`` per
    revolution), solved by Newton from the previous point's state (a sweep up in speed: where the
    exact model folds it lands on the branch a slow run-up reaches, helped there by a short time run
    of the exact model).

    Examples
    --------
    >>> import numpy as np, tubdrum
    >>> m = tubdrum.shipped_machine("friction")
    >>> r = m.unbalance_response(tubdrum.rpm(np.linspace(100, 1200, 100)), model="harmonic-balance")
    >>> r.model, r.q.shape[1], bool(r.stable.all())
    ('harmonic-balance', 6, True)
    """
    w = as_speeds(speeds)
    if not machine.has_friction:
        raise ArgumentError("model: \"harmonic-balance\" needs a friction damper (a damper with `friction`); this "
                            "machine is linear, use model=\"linear\"")
    k = w.size
    check_result_bytes(600.0 * k, "speeds", f"a harmonic-balance path over {k} speeds")
    h = _check_harmonics(harmonics, samples)
    if h == 1:
        d = _core.harmonic_balance(machine._native, w, bool(stops))
    else:
        check_result_bytes(600.0 * k * (h + 1), "speeds", f"a {h}-harmonic balance over {k} speeds")
        d = _core.multi_harmonic_balance(machine._native, w, h, bool(stops), None if samples is None else int(samples))
    r = HarmonicBalanceResponse(machine, d)
    r.with_stops = bool(stops)
    return r


__all__ = [
    "UnbalanceResponse", "HarmonicBalanceResponse", "harmonic_balance", "MODELS", "Peak", "unbalance_response", "compare", "static_unbalance", "couple_unbalance",
    "dynamic_unbalance", "as_speeds", "refined_peaks",
]

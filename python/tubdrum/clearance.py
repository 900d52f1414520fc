"""Clearance margins of the end stops (docs/theory.md, "End stops and clearance").

A ``[[stop]]`` is a tub point a with a clearance c to the cabinet in the drawn configuration,
radial (in the world XZ plane: the tub's front ring in the cabinet opening) or along a unit vector
n towards the wall. For a steady response whose 1× orbit at a is s + Re(û·e^{iθ}) (s the static
displacement of the point, û its complex 0-peak amplitude) the margin is

- radial: c − max_θ |(s + Re(û e^{iθ}))_xz|  (the orbit's ellipse in the XZ plane);
- along n: c − n·s − |n·û|.

Stops change nothing in a linear response; they set its margins. Any response with an orbit at
the stop point can be measured: the linear steady state, or the harmonic-balance path of a
machine with friction dampers (``model="harmonic-balance"``, margins along ``path_speeds``).
A time run reports its own smallest gap per stop (:attr:`TransientResult.stop_min_gaps`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _core
from .fmt import short_repr
from .errors import ArgumentError
from .units import RPM_PER_RAD_S, check_speeds

MODELS = ("auto", "linear", "harmonic-balance")


@dataclass(frozen=True)
class ClearanceResult:
    """The end stops' margins along a list of speeds.

    Attributes
    ----------
    speeds : (k,) float, rad/s — the response's speeds (a harmonic-balance path's ``path_speeds``,
        which may turn back at folds)
    margin : (k, n_stops) float, m — clearance − static approach − excursion (≤ 0: contact)
    excursion : (k, n_stops) float, m — the orbit's largest approach towards the wall beyond the
        static position
    static_approach : (n_stops,) float, m — the static displacement of the stop point towards the
        wall (|s_xz| radial, n·s along a direction)
    clearance : (n_stops,) float, m
    first_contact_speed : list of float or None, rad/s — per stop, where the margin first reaches
        zero along ``speeds`` (linear interpolation), or None
    stop_names : list of str
    model : str — the response measured: "linear", "linear (friction slipping)", "linear (friction
        stuck)" or "harmonic-balance"
    """

    __repr__ = short_repr

    machine_name: str
    speeds: np.ndarray
    margin: np.ndarray
    excursion: np.ndarray
    static_approach: np.ndarray
    clearance: np.ndarray
    first_contact_speed: list
    stop_names: list
    model: str
    stable: np.ndarray | None = field(default=None, repr=False)

    @property
    def speed_rpm(self) -> np.ndarray:
        """The speeds in rpm."""
        return self.speeds * RPM_PER_RAD_S

    @property
    def min_margin(self) -> np.ndarray:
        """(n_stops,) the smallest margin of each stop over the speeds, m."""
        return np.min(self.margin, axis=0) if len(self.speeds) else np.full(len(self.stop_names), np.nan)

    def lines(self) -> list[str]:
        """One line per stop: the smallest margin, where it occurs and the first contact speed."""
        out = []
        for j, name in enumerate(self.stop_names):
            i = int(np.argmin(self.margin[:, j]))
            fc = self.first_contact_speed[j]
            contact = "no contact" if fc is None else f"first contact at {fc * RPM_PER_RAD_S:.0f} rpm"
            out.append(f"stop {name!r}: clearance {1e3 * self.clearance[j]:.2f} mm, smallest margin "
                       f"{1e3 * self.margin[i, j]:.2f} mm at {self.speeds[i] * RPM_PER_RAD_S:.0f} rpm, {contact} "
                       f"({self.model})")
        return out

    def plot(self):
        """The margins (mm) against the speed (rpm), one line per stop, zero marked."""
        from .plotting import COLORS, new_figure, title

        fig, ax = new_figure()
        for j, name in enumerate(self.stop_names):
            ax.plot(self.speed_rpm, 1e3 * self.margin[:, j], color=COLORS[j % len(COLORS)], label=name)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel("drum speed [rpm]")
        ax.set_ylabel("clearance margin [mm]")
        ax.legend(fontsize=8)
        title(ax, self.machine_name, f"end stop clearance margins ({self.model})")
        return fig


def _model_name(response) -> str:
    model = getattr(response, "model", "linear")
    state = getattr(response, "friction", None) or getattr(response, "friction_state", None)
    if model == "linear" and isinstance(state, str):
        return f"linear (friction {state})"
    if getattr(response, "harmonics", 1) > 1:
        return f"{model} ({response.structure}; margins over the whole periodic orbit)"
    return str(model)


def clearance(machine, speeds=None, model: str = "auto", response=None, friction: str | None = None) -> ClearanceResult:
    """The end stops' clearance margins of a steady response.

    Parameters
    ----------
    machine : Machine
    speeds : array of rad/s (default: the machine's ``[operation] speed_rpm`` range, 200 speeds);
        not needed with ``response``
    model : "auto" | "linear" | "harmonic-balance" — the response measured ("auto": as
        :meth:`Machine.unbalance_response` chooses: the harmonic-balance path for a machine with
        friction dampers, else the linear steady state)
    response : a result of :meth:`Machine.unbalance_response` to measure instead (its ``.at()`` at
        the stop points, along its ``path_speeds`` or ``speeds``; for a multi-harmonic balance
        the whole periodic orbit from ``.point_harmonics``: mean offset and every harmonic)
    friction : "stuck" | "slipping" — how a linear response takes friction dampers

    Returns
    -------
    ClearanceResult

    >>> import tubdrum, numpy as np
    >>> d = tubdrum.reference_machine().to_dict()
    >>> d["stop"] = [{"attach": [0.0, 0.3, 0.0], "clearance": 0.03, "direction": "radial", "stiffness": 1e5}]
    >>> c = tubdrum.Machine.from_dict(d).clearance(np.linspace(5.0, 125.0, 50))
    >>> c.margin.shape, c.model
    ((50, 1), 'linear')
    """
    if model not in MODELS:
        raise ArgumentError(f"model: unknown model {model!r}; allowed: \"auto\", \"linear\", \"harmonic-balance\"")
    names = machine.stop_names
    if response is None:
        if speeds is None:
            lo, hi = machine.speed_range
            speeds = np.linspace(max(lo, 1e-3 * hi), hi, 200)
        speeds = check_speeds(speeds, "speeds")
        kw = {} if friction is None else {"friction": friction}
        response = machine.unbalance_response(speeds, model=model, **kw)
    w = np.asarray(getattr(response, "path_speeds", None) if getattr(response, "path_speeds", None) is not None
                   else response.speeds, dtype=float)
    w = np.ascontiguousarray(w)
    if getattr(response, "harmonics", 1) > 1:
        # the exact orbit over a revolution: its mean offset and every harmonic (k, n, H + 1, 3)
        orbits = np.zeros((len(w), len(names), response.harmonics + 1, 3), dtype=complex)
        for j, s in enumerate(machine.stops):
            orbits[:, j] = response.point_harmonics(s["attach"])
        d = _core.clearance_periodic(machine._native, w, orbits)
    else:
        # with a cabinet the gap is to the cabinet: the tub point's orbit relative to the cabinet's
        # point there (the static approach is the tub's, relative to the cabinet as drawn)
        at = getattr(response, "relative_at", response.at)
        orbits = np.zeros((len(w), 0, 3), dtype=complex) if not names else \
            np.stack([np.asarray(at(s["attach"]), dtype=complex) for s in machine.stops], axis=1)
        d = _core.clearance_margins(machine._native, w, np.ascontiguousarray(orbits))
    stable = getattr(response, "stable", None)
    return ClearanceResult(
        machine_name=machine.name,
        speeds=d["speeds"],
        margin=d["margin"],
        excursion=d["excursion"],
        static_approach=np.asarray(d["static_approach"], dtype=float),
        clearance=np.asarray(d["clearance"], dtype=float),
        first_contact_speed=list(d["first_contact_speed"]),
        stop_names=list(names),
        model=_model_name(response),
        stable=None if stable is None else np.asarray(stable),
    )

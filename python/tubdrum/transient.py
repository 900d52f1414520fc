"""Time integration: speed profiles, run-ups and coast-downs through resonance.

Solves the equations of motion (docs/theory.md, "Equations of motion") in time, with the drum speed following a profile ω(t):

    M q̈ + (G(ω(t)) + D) q̇ + (A + ω̇(t)·K_ω̇) q = Q(θ(t), ω(t), ω̇(t)),   θ(t) = ∫₀ᵗ ω dt

from rest (or from ``q0``, ``qdot0``) with θ(0) = 0. The integrators are in Rust:

- ``"exact"`` (constant speed): steady state plus the homogeneous transient through the 12×12
  state-transition matrix exp(A_s·t): no truncation error, O(1) per output sample;
- ``"dopri5"``: adaptive Dormand–Prince 5(4), error control by ``rtol``/``atol``, dense output at
  ``t_eval`` (5th order);
- ``"dop853"`` (linear model): adaptive Dormand–Prince 8(5,3), the same ``rtol``/``atol``, 7th-order
  dense output: fewer right-hand sides than ``"dopri5"`` at tight tolerances;
- ``"newmark"`` (average acceleration) and ``"generalized-alpha"`` (ρ∞ = ``rho_inf``): the
  fixed-step stepper of ``tubdrum-core`` that firmware runs (2nd order, step ``step``);
- ``"auto"``: ``"exact"`` for a constant profile, ``"dopri5"`` otherwise; ``result.method`` says which.

Examples
--------
>>> import tubdrum
>>> m = tubdrum.reference_machine()
>>> tr = m.simulate(tubdrum.Profile.constant(tubdrum.rpm(600.0)), 2.0)
>>> tr.method, tr.q.shape[1]
('exact', 6)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _core
from .fmt import short_repr
from .errors import ArgumentError
from .units import RPM_PER_RAD_S, check_speeds, rpm  # noqa: F401  (rpm: used in the doctests)

__all__ = ["Profile", "simulate", "TransientResult", "Envelope"]

_TWO_PI = 2.0 * np.pi


from .machine import _scalar as _number  # noqa: E402  (one argument check for the package)


class Profile:
    """A drum speed profile ω(t) (rad/s) with the drum angle θ(t) = ∫₀ᵗ ω dt in closed form.

    Knots (tᵢ, ωᵢ) with tᵢ strictly increasing and ωᵢ ≥ 0; the speed is held before the first knot
    and after the last. Between knots ω is linear (``kind="linear"``: ω̇ piecewise constant) or a
    cubic smoothstep (``kind="smooth"``: C¹, ω̇ = 0 at every knot). At most 64 knots.

    Examples
    --------
    >>> p = Profile.ramp(20.0, rpm(1200.0))
    >>> round(float(p.speed(10.0) * 30 / np.pi), 6), round(float(p.theta(20.0)), 6)
    (600.0, 1256.637061)
    """

    __slots__ = ("_points", "_kind")

    def __init__(self, points, kind: str = "linear"):
        if kind not in ("linear", "smooth"):
            raise ArgumentError(f"kind: must be 'linear' or 'smooth', got {kind!r}")
        try:
            pts = np.asarray(points, dtype=float)
        except (TypeError, ValueError):
            raise ArgumentError(f"profile: expected a list of (t, speed) pairs, got {points!r}") from None
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
            raise ArgumentError(f"profile: expected a list of (t, speed) pairs, got shape {pts.shape}")
        self._points = [(float(t), float(w)) for t, w in pts]
        self._kind = kind
        _core.transient_profile_check(kind, self._points)
        check_speeds(pts[:, 1], "profile")

    # --------------------------------------------------------------- constructors
    @classmethod
    def constant(cls, speed: float) -> "Profile":
        """Constant speed ω (rad/s): θ = ω·t."""
        return cls([(0.0, check_speeds(_number("speed", speed), "speed"))])

    @classmethod
    def ramp(cls, duration: float, speed_end: float, speed_start: float = 0.0, smooth: bool = False) -> "Profile":
        """Ramp from ``speed_start`` at t = 0 to ``speed_end`` at t = ``duration`` (s, rad/s), then held.
        Linear by default; ``smooth=True`` gives the C¹ smoothstep ramp."""
        d = _number("duration", duration)
        if not d > 0:
            raise ArgumentError(f"duration: must be > 0 s, got {d}")
        w0 = check_speeds(_number("speed_start", speed_start), "speed_start")
        w1 = check_speeds(_number("speed_end", speed_end), "speed_end")
        return cls([(0.0, w0), (d, w1)],
                   "smooth" if smooth else "linear")

    @classmethod
    def smooth_ramp(cls, duration: float, speed_end: float, speed_start: float = 0.0) -> "Profile":
        """C¹ ramp ω = ω₀ + (ω₁ − ω₀)·(3τ² − 2τ³), τ = t/duration (ω̇ = 0 at both ends)."""
        return cls.ramp(duration, speed_end, speed_start, smooth=True)

    @classmethod
    def table(cls, points, smooth: bool = False) -> "Profile":
        """Piecewise profile through (t s, ω rad/s) knots; ``smooth=True`` joins them with smoothsteps."""
        return cls(points, "smooth" if smooth else "linear")

    @classmethod
    def from_rpm(cls, points_rpm, smooth: bool = False) -> "Profile":
        """The same as :meth:`table` with speeds in rpm: [(t s, n rpm), ...]."""
        pts = np.asarray(points_rpm, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ArgumentError(f"profile: expected a list of (t, rpm) pairs, got shape {pts.shape}")
        return cls(np.column_stack([pts[:, 0], pts[:, 1] / RPM_PER_RAD_S]), "smooth" if smooth else "linear")

    @classmethod
    def from_machine(cls, machine) -> "Profile":
        """The machine's ``[operation] profile`` (rpm in the file), linear between knots."""
        pts = machine._info.get("profile") or []
        if not pts:
            raise ArgumentError(f"profile: the machine {machine.name!r} has no [operation] profile")
        return cls.from_rpm(pts)

    # --------------------------------------------------------------- description
    @property
    def kind(self) -> str:
        """``"linear"`` or ``"smooth"``."""
        return self._kind

    @property
    def points(self) -> np.ndarray:
        """Knots (n, 2): t (s), ω (rad/s)."""
        return np.array(self._points)

    @property
    def is_constant(self) -> bool:
        """True when every knot has the same speed."""
        return len({w for _, w in self._points}) == 1

    @property
    def duration(self) -> float:
        """Time of the last knot, s (the speed is held after it)."""
        return self._points[-1][0]

    @property
    def max_speed(self) -> float:
        """Highest speed, rad/s."""
        return max(w for _, w in self._points)

    def _eval(self, t):
        ta = np.atleast_1d(np.asarray(t, dtype=float))
        th, w, wd = _core.transient_profile_eval(self._kind, self._points, np.ascontiguousarray(ta.ravel()))
        shape = np.shape(t)
        return th.reshape(shape), w.reshape(shape), wd.reshape(shape)

    def theta(self, t):
        """Drum angle θ(t) = ∫₀ᵗ ω dt, rad (closed form)."""
        return self._eval(t)[0]

    def speed(self, t):
        """ω(t), rad/s."""
        return self._eval(t)[1]

    def accel(self, t):
        """ω̇(t), rad/s²."""
        return self._eval(t)[2]

    def __repr__(self) -> str:
        pts = ", ".join(f"({t:g} s, {w * RPM_PER_RAD_S:.0f} rpm)" for t, w in self._points)
        return f"<tubdrum.Profile {self._kind}: {pts}>"

    def plot(self, t_end: float | None = None):
        """Speed (rpm) against time."""
        from .plotting import new_figure

        t_end = t_end or max(self.duration * 1.05, 1.0)
        t = np.linspace(0.0, t_end, 800)
        fig, ax = new_figure()
        ax.plot(t, self.speed(t) * RPM_PER_RAD_S, color="#1f4e79")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("drum speed [rpm]")
        ax.set_title(f"speed profile ({self._kind})", fontsize=10)
        return fig


@dataclass(frozen=True)
class Envelope:
    """Vibration amplitude per drum revolution at a tub point, against the instantaneous speed.

    Revolution j holds the output samples with 2πj ≤ θ < 2π(j+1); the last, incomplete revolution
    is left out. Per revolution and direction:

    - ``amplitude`` = (max u − min u)/2, the 0-peak amplitude of the oscillation (directly
      comparable with the steady-state 0-peak amplitude |T(r)·X(ω)|; a quasi-static offset such as
      the tilt from the drive reaction −J_p·ω̇ does not count);
    - ``excursion`` = max |u|, the largest distance from the rest position (for clearances).

    Attributes
    ----------
    point : (3,) float, m
    t : (n,) float, s — mid-time of each revolution
    speed : (n,) float, rad/s — mean drum speed during the revolution
    amplitude, excursion : (n, 3) float, m — per direction x, y, z
    peak, peak_speed, peak_time, peak_direction : the largest ``amplitude`` (m) over revolutions and
        directions, the speed (rad/s) and time (s) of its revolution, and its direction ("x", "y", "z")
    samples_per_revolution : float — the fewest output samples in a revolution (a sampled maximum
        can miss the true one by up to 1 − cos(π/N) relative)
    """

    __repr__ = short_repr

    machine_name: str
    point_label: str
    point: np.ndarray
    t: np.ndarray
    speed: np.ndarray
    amplitude: np.ndarray
    excursion: np.ndarray
    peak: float
    peak_speed: float
    peak_time: float
    peak_direction: str
    samples_per_revolution: float
    _machine: object = field(repr=False, default=None)

    @property
    def speed_rpm(self) -> np.ndarray:
        """Mean speed per revolution, rpm."""
        return self.speed * RPM_PER_RAD_S

    @property
    def peak_speed_rpm(self) -> float:
        """Speed at the peak, rpm."""
        return self.peak_speed * RPM_PER_RAD_S

    def plot(self, steady_state: bool = True, ax=None):
        """Envelope per direction (mm) against rpm, overlaid with the steady-state amplitude (dashed)."""
        from .plotting import COLORS, new_figure, title

        if ax is None:
            fig, ax = new_figure()
        else:
            fig = ax.figure
        rpm = self.speed_rpm
        # run-up (speed rising or held) solid, coast-down (falling) dash-dotted; NaN breaks the lines
        falling = np.r_[False, np.diff(self.speed) < 0]
        for j, lab in enumerate("xyz"):
            a = 1e3 * self.amplitude[:, j]
            ax.plot(rpm, np.where(falling, np.nan, a), color=COLORS[j], lw=1.3, label=f"run-up, {lab}")
            if falling.any():
                ax.plot(rpm, np.where(falling, a, np.nan), color=COLORS[j], lw=1.0, ls="-.", alpha=0.7,
                        label=f"coast-down, {lab}")
        if steady_state and self._machine is not None and len(rpm):
            lo, hi = float(np.min(self.speed)), float(np.max(self.speed))
            w = np.linspace(max(lo, 1e-3), max(hi, 1e-2), 600)
            u = steady_state_at(self._machine, w, self.point)
            for j, lab in enumerate("xyz"):
                ax.plot(w * RPM_PER_RAD_S, 1e3 * np.abs(u[:, j]), color=COLORS[j], ls="--", lw=1.0,
                        alpha=0.8, label=f"steady state, {lab}")
        ax.plot([self.peak_speed_rpm], [1e3 * self.peak], "v", color="k", ms=6,
                label=f"run-up peak {1e3 * self.peak:.2f} mm ({self.peak_direction}) at {self.peak_speed_rpm:.0f} rpm")
        if steady_state and self._machine is not None and len(rpm):
            i, j = np.unravel_index(int(np.argmax(np.abs(u))), u.shape)
            ax.plot([w[i] * RPM_PER_RAD_S], [1e3 * abs(u[i, j])], "^", color="0.35", ms=6,
                    label=f"steady-state peak {1e3 * abs(u[i, j]):.2f} mm ({'xyz'[j]}) at {w[i] * RPM_PER_RAD_S:.0f} rpm")
        ax.set_xlabel("drum speed [rpm]")
        ax.set_ylabel("0-peak amplitude per revolution [mm]")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=8, ncol=2)
        title(ax, self.machine_name, f"envelope at {self.point_label}")
        return fig


def steady_state_at(machine, speeds, point) -> np.ndarray:
    """Steady-state complex amplitude (k, 3) of a tub point at constant speeds (rad/s).

    Uses ``machine.unbalance_response`` when the harmonic module provides it, else the core's
    harmonic solve (A − ω²M + iω(G + D))·X = F through this module's binding; both are the same solve.
    """
    w = np.ascontiguousarray(np.asarray(speeds, dtype=float).ravel())
    r = np.asarray(machine.point(point), dtype=float)
    try:
        from .harmonic import unbalance_response  # noqa: F401  (present once the harmonic issue lands)

        return np.asarray(machine.unbalance_response(w).at(r))
    except (ImportError, AttributeError, NotImplementedError, TypeError):
        x = _core.transient_steady_state(machine._native, w)
        return machine.linear_point_motion(x, r)


@dataclass(frozen=True)
class TransientResult:
    """A time history from :func:`simulate`.

    Attributes
    ----------
    t : (k,) float, s
    q, qdot : (k, 6) float — [x, y, z] in m (m/s), [α, β, γ] in rad (rad/s)
    qddot : (k, 6) float or None — only with ``accelerations=True``
    theta, speed, accel : (k,) float — drum angle (rad), speed (rad/s), acceleration (rad/s²)
    support_forces : (k, n_supports, 3) float, N — force each element transmits to the cabinet
        beyond its static share,
        springs Kᵢ·T(rᵢ)·q then dampers Hᵢ·T(rᵢ)·q̇, in :attr:`support_names` order
    model : str — the equations integrated: "linear" (the linear model of docs/theory.md, about the static
        equilibrium when there is gravity or preload) or "nonlinear" (the exact large-motion model)
    pose : (k, 6) float — the pose from the drawn configuration, q_s + q (m, rad; finite Cardan
        angles in the nonlinear model)
    method : str — the integrator used ("exact", "dopri5", "newmark", "generalized-alpha")
    step : float or None — the fixed step, s
    n_steps, n_rejected, n_rhs : int — work counters
    linearity_ratio : float — J_p·max|ω̇| / min(a₄₄, a₆₆): the run-up term K_ω̇ relative to the
        tilt stiffness. docs/theory.md, "Linear validity": where it approaches 1 the linear model itself loses accuracy.
    warnings : list of str — e.g. when ``linearity_ratio`` exceeds 0.1
    balancer_angles : (k, n) float, rad — every ball's (liquid segment's) angle on the drum,
        measured like an unbalance's phase (n = 0 without ``[[balancer]]``; :mod:`tubdrum.balancer`)
    damper_forces : (k, n_dampers) float, N — each damper's axial force, positive in tension: the
        friction chain's (Jenkins slider and mount) plus the dashpot's; viscous dampers the
        dashpot's; NaN for a ``components`` damper (no axis). In the linear model the dashpot's
        along the drawn axis, friction sliders slipping (``model`` then says so)
    stop_forces : (k, n_stops) float, N — each ``[[stop]]``'s contact force (0 in the linear model)
    stop_impacts : (n_stops,) int — contacts begun (counted at the fixed-step method's steps, on
        the output samples with "dopri5")
    stop_peak_forces : (n_stops,) float, N — the largest contact force per stop
    stop_min_gaps : (n_stops,) float, m — the smallest gap per stop over the samples: clearance
        minus the stop point's displacement towards the wall (< 0: it went into the wall, which a
        linear run does not see)
    stop_names : list of str
    """

    __repr__ = short_repr

    machine_name: str
    method: str
    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray | None
    support_names: list
    step: float | None
    n_steps: int
    n_rejected: int
    n_rhs: int
    profile: Profile
    _machine: object = field(repr=False, default=None)
    model: str = "linear"
    balancer_angles: np.ndarray = None
    stop_names: list = field(default_factory=list)
    # the run's dict: the drum states, pose, support forces, damper and stop arrays and the
    # warnings are read from it, and a linear run (which keeps only the history of q and q̇)
    # computes them there on first read, each in one Rust call for all samples
    _d: dict = field(repr=False, default=None)

    # shown by repr after the fields (short_repr), though computed on first read
    _repr_properties = ("theta", "speed", "accel", "linearity_ratio", "warnings", "pose", "support_forces",
                        "damper_forces", "stop_forces", "stop_impacts", "stop_peak_forces", "stop_min_gaps")

    def _drum(self, key: str) -> np.ndarray:
        d = self._d
        if key not in d:
            d["theta"], d["speed"], d["accel"] = self.profile._eval(self.t)
        return d[key]

    @property
    def theta(self) -> np.ndarray:
        """(k,) float, rad: the drum angle θ at the output times."""
        return self._drum("theta")

    @property
    def speed(self) -> np.ndarray:
        """(k,) float, rad/s: the drum speed ω at the output times."""
        return self._drum("speed")

    @property
    def accel(self) -> np.ndarray:
        """(k,) float, rad/s²: the drum acceleration ω̇ at the output times."""
        return self._drum("accel")

    @property
    def linearity_ratio(self) -> float:
        """J_p·max|ω̇| / min(a₄₄, a₆₆) over the output times (see the class attributes)."""
        d = self._d
        if "_linearity_ratio" not in d:
            d["_linearity_ratio"] = linearity_ratio(self._machine, self.accel)
        return d["_linearity_ratio"]

    def _derived(self, key: str, part: str) -> dict:
        """The run's dict with ``key`` in it: a linear run computes its ``part`` of the outputs
        (transient_linear_outputs: "pose", "support_forces" or "contact") on first read."""
        d = self._d
        if key not in d:
            d.update(_core.transient_linear_outputs(self._machine._native, self.q, self.qdot, [part]))
        return d

    @property
    def pose(self) -> np.ndarray:
        """(k, 6) float: the pose from the drawn configuration, q_s + q (m, rad)."""
        return self._derived("pose", "pose")["pose"]

    @property
    def support_forces(self) -> np.ndarray:
        """(k, n_supports, 3) float, N: springs Kᵢ·T(rᵢ)·q then dampers Hᵢ·T(rᵢ)·q̇ (linear model)."""
        return self._derived("support_forces", "support_forces")["support_forces"]

    def _contact(self) -> dict:
        d = self._d
        if "_contact" not in d:
            d["_contact"] = _contact_outputs(self._machine, self._derived("damper_forces", "contact"))
        return d["_contact"]

    @property
    def damper_forces(self) -> np.ndarray:
        """(k, n_dampers) float, N: each damper's axial force, positive in tension."""
        return self._contact()["damper_forces"]

    @property
    def stop_forces(self) -> np.ndarray:
        """(k, n_stops) float, N: each stop's contact force."""
        return self._contact()["stop_forces"]

    @property
    def stop_impacts(self) -> np.ndarray:
        """(n_stops,) int: contacts begun per stop."""
        return self._contact()["stop_impacts"]

    @property
    def stop_peak_forces(self) -> np.ndarray:
        """(n_stops,) float, N: the largest contact force per stop."""
        return self._contact()["stop_peak_forces"]

    @property
    def stop_min_gaps(self) -> np.ndarray:
        """(n_stops,) float, m: the smallest gap per stop over the samples."""
        return self._contact()["stop_min_gaps"]

    @property
    def warnings(self) -> list:
        """The run's warnings (:func:`_linearity`), built on first read."""
        d = self._d
        if "_warnings" not in d:
            self._drum("speed")  # the top speed is read from d
            d["_warnings"] = _linearity(self._machine, self.accel, d, self.profile, d["model"])["warnings"]
        return d["_warnings"]

    @property
    def speed_rpm(self) -> np.ndarray:
        """Drum speed, rpm."""
        return self.speed * RPM_PER_RAD_S

    def _point(self, point):
        if point is None:
            probes = self._machine.probes
            if not probes:
                raise ArgumentError("point: the machine has no probes; pass a probe name or [x, y, z]")
            name = next(iter(probes))
            return name, probes[name]
        r = self._machine.point(point)
        return (point if isinstance(point, str) else f"({r[0]:g}, {r[1]:g}, {r[2]:g}) m"), r

    def at(self, point) -> np.ndarray:
        """Displacement (k, 3) of a tub point (probe name or [x, y, z], m), m.

        Linear model: T(r)·q = u + ψ × r, the vibration about the static position (∂p/∂q·q about a
        static equilibrium). Nonlinear model: p(r) − r, the exact displacement from the drawn
        configuration (finite rotations; the static sag included). :meth:`vibration_at` is the
        displacement from the static position in both models.
        """
        _, r = self._point(point)
        native = self._machine._native
        if self.model == "nonlinear":
            return native.point_motion(np.ascontiguousarray(self.pose), r.tolist())
        return self._machine.linear_point_motion(self.q, r)

    def vibration_at(self, point) -> np.ndarray:
        """Displacement (k, 3) of a tub point from its static position, m: what the linear model's
        :meth:`at` gives, and in the nonlinear model p(r) at the pose minus p(r) at the static
        equilibrium q_s (exact)."""
        if self.model != "nonlinear":
            return self.at(point)
        _, r = self._point(point)
        native = self._machine._native
        q_s = np.ascontiguousarray(self.pose[:1] - self.q[:1])
        return native.point_motion(np.ascontiguousarray(self.pose), r.tolist()) - native.point_motion(q_s, r.tolist())

    @property
    def linear_validity(self):
        """For a linear run, its statement of its own validity (element strain ε = |u|/ℓ and rotations,
        :func:`tubdrum.diagnostics.linear_validity`); for a nonlinear run None (no small-motion
        assumption is made)."""
        if self.model == "nonlinear":
            return None
        from .diagnostics import linear_validity

        return linear_validity(self._machine, self.q)

    def velocity_at(self, point) -> np.ndarray:
        """Velocity (k, 3) of a tub point, m/s (exact, ṙ + R·(Ω × r), in the nonlinear model)."""
        _, r = self._point(point)
        native = self._machine._native
        if self.model == "nonlinear":
            return native.point_motion(np.ascontiguousarray(self.pose), r.tolist(), np.ascontiguousarray(self.qdot))
        return self._machine.linear_point_motion(self.qdot, r)

    def envelope(self, point=None) -> Envelope:
        """Vibration amplitude per drum revolution against the speed in that revolution (default point:
        the machine's first probe): see :class:`Envelope`."""
        label, r = self._point(point)
        u = self.vibration_at(r)
        rev = np.floor(self.theta / _TWO_PI).astype(np.int64)
        starts = np.flatnonzero(np.r_[True, rev[1:] != rev[:-1]])
        if len(starts) > 1:  # leave out the last, incomplete revolution
            n_keep = starts[-1]
            u, rev_t, rev_w = u[:n_keep], self.t[:n_keep], self.speed[:n_keep]
            starts = starts[:-1]
        else:
            rev_t, rev_w = self.t, self.speed
        counts = np.diff(np.r_[starts, len(rev_t)])
        hi = np.maximum.reduceat(u, starts, axis=0)
        lo = np.minimum.reduceat(u, starts, axis=0)
        amp = 0.5 * (hi - lo)
        exc = np.maximum(np.abs(hi), np.abs(lo))
        spd = np.add.reduceat(rev_w, starts) / counts
        tm = np.add.reduceat(rev_t, starts) / counts
        i, j = np.unravel_index(int(np.argmax(amp)), amp.shape)
        return Envelope(self.machine_name, label, r, tm, spd, amp, exc, float(amp[i, j]), float(spd[i]),
                        float(tm[i]), "xyz"[j], float(np.min(counts)), self._machine)

    def peak(self, point=None) -> tuple[float, float]:
        """(largest 0-peak amplitude per revolution at the point in any direction, m; the drum speed
        of that revolution, rad/s): :attr:`Envelope.peak` and :attr:`Envelope.peak_speed`."""
        e = self.envelope(point)
        return e.peak, e.peak_speed

    # --------------------------------------------------------------- plots
    def plot(self, point=None):
        """Time histories: displacement of a point (mm), support-force magnitudes (N), drum speed (rpm)."""
        from .plotting import COLORS, new_figure, title

        label, r = self._point(point)
        u = self.vibration_at(r)
        fig, axes = new_figure(3, 1, height=7.2, sharex=True)
        for j, lab in enumerate("xyz"):
            axes[0].plot(self.t, 1e3 * u[:, j], color=COLORS[j], lw=0.7, label=f"u_{lab}")
        axes[0].set_ylabel("displacement [mm]")
        axes[0].legend(fontsize=8, ncol=3, loc="upper right")
        fmag = np.linalg.norm(self.support_forces, axis=2)
        names = list(self.support_names)
        ns = self._machine.n_springs
        kinds = ["spring"] * ns + ["damper"] * (len(names) - ns)
        # per-revolution maximum (a raw trace at 1200 rpm is a solid band)
        rev = np.floor(self.theta / _TWO_PI).astype(np.int64)
        starts = np.flatnonzero(np.r_[True, rev[1:] != rev[:-1]])
        fmax = np.maximum.reduceat(fmag, starts, axis=0)
        tmid = np.add.reduceat(self.t, starts) / np.diff(np.r_[starts, len(self.t)])
        styles = ["-"] * ns + ["--"] * (len(names) - ns)
        for s_, name in enumerate(names):
            lab = name if names.count(name) == 1 else f"{name} ({kinds[s_]})"
            axes[1].plot(tmid, fmax[:, s_], color=COLORS[s_ % ns if s_ >= ns and ns else s_ % len(COLORS)],
                         ls=styles[s_], lw=1.1, label=lab)
        axes[1].set_ylim(bottom=0)
        axes[1].set_ylabel("support force |F|,\nmax per revolution [N]")
        axes[1].legend(fontsize=7, ncol=3, loc="upper right")
        axes[2].plot(self.t, self.speed_rpm, color="k", lw=1.2)
        axes[2].set_ylabel("drum speed [rpm]")
        axes[2].set_xlabel("time [s]")
        title(fig, self.machine_name, f"time history at {label} ({self.method})")
        return fig

    def plot_envelope(self, point=None, steady_state: bool = True):
        """The envelope against rpm with the steady-state amplitude overlaid: see :meth:`Envelope.plot`."""
        return self.envelope(point).plot(steady_state=steady_state)

    def plot_contacts(self):
        """Friction dampers' axial forces (N) and end stops' contact forces (N) against time, one
        line each (dampers without an axis left out)."""
        from .plotting import COLORS, new_figure, title

        fig, axes = new_figure(2, 1, height=6.0, sharex=True)
        names = list(self.support_names[self._machine.n_springs:])
        for i, name in enumerate(names):
            if self.damper_forces.shape[1] > i and not np.all(np.isnan(self.damper_forces[:, i])):
                axes[0].plot(self.t, self.damper_forces[:, i], color=COLORS[i % len(COLORS)], lw=0.7, label=name)
        axes[0].set_ylabel("damper axial force [N]\n(+ tension)")
        if names:
            axes[0].legend(fontsize=8, loc="upper right")
        for j, name in enumerate(self.stop_names):
            axes[1].plot(self.t, self.stop_forces[:, j], color=COLORS[j % len(COLORS)], lw=0.8,
                         label=f"{name}: {int(self.stop_impacts[j])} impacts, smallest gap {1e3 * self.stop_min_gaps[j]:.2f} mm")
        axes[1].set_ylabel("stop contact force [N]")
        axes[1].set_xlabel("time [s]")
        if self.stop_names:
            axes[1].legend(fontsize=8, loc="upper right")
        title(fig, self.machine_name, f"friction dampers and end stops ({self.model}, {self.method})")
        return fig

    def plot_orbit(self, point=None, t_range=None):
        """Orbit of a point in the plane normal to the spin axis (u_x against u_z, mm), coloured by rpm."""
        from matplotlib.collections import LineCollection

        from .plotting import new_figure, title

        label, r = self._point(point)
        u = 1e3 * self.vibration_at(r)
        sel = np.ones(len(self.t), bool)
        if t_range is not None:
            sel = (self.t >= t_range[0]) & (self.t <= t_range[1])
        x, z, c = u[sel, 0], u[sel, 2], self.speed_rpm[sel]
        fig, ax = new_figure(width=6.4, height=5.6)
        seg = np.stack([np.column_stack([x[:-1], z[:-1]]), np.column_stack([x[1:], z[1:]])], axis=1)
        lc = LineCollection(seg, cmap="viridis", linewidths=0.7)
        lc.set_array(c[:-1])
        ax.add_collection(lc)
        lim = 1.05 * max(np.max(np.abs(x)), np.max(np.abs(z)), 1e-9)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("u_x [mm]")
        ax.set_ylabel("u_z [mm]")
        cb = fig.colorbar(lc, ax=ax, shrink=0.85)
        cb.set_label("drum speed [rpm]")
        title(ax, self.machine_name, f"orbit of {label} in the XZ plane")
        return fig


def simulate(machine, profile, t_end, t_eval=None, method: str = "auto", rtol: float = 1e-8, atol=None,
             step=None, rho_inf: float = 0.9, q0=None, qdot0=None, accelerations: bool = False,
             model: str = "auto") -> TransientResult:
    """Integrates the equations of motion from rest (θ(0) = 0) under a speed profile.

    The tub starts at rest in its static equilibrium (the drawn configuration without gravity and
    preload).

    Parameters
    ----------
    machine : Machine
    profile : Profile, or a number (constant speed, rad/s)
    t_end : float, s (> 0)
    t_eval : array of times in [0, t_end], sorted; default: uniform, 64 samples per period of the
        fastest motion (max of the top speed and the highest natural frequency)
    method : "auto" | "exact" | "dopri5" | "dop853" | "newmark" | "generalized-alpha"
    rtol : relative tolerance of "dopri5" and "dop853" (default 1e-8)
    atol : absolute tolerance of "dopri5" for q (m, rad); default rtol × the largest steady-state
        amplitude over the profile's speeds (q̇ uses atol × that fastest circular frequency)
    step : fixed step, s, of "newmark"/"generalized-alpha" (default 1/64 of the fastest period);
        with "dopri5" it turns error control off (fixed steps, for order studies)
    rho_inf : spectral radius at infinity of "generalized-alpha", in [0, 1]
    q0, qdot0 : initial state (6,), default rest
    accelerations : also return q̈
    model : "linear" | "nonlinear" | "auto". "nonlinear" integrates the exact large-motion model
        (finite rotations, element geometry, gravity, the unbalance as point masses, the drive
        reaction; needs every element's ``length`` and, unless there is one unbalance in the drum's
        plane, each unbalance's ``mass``) with "dopri5"; "auto" is "nonlinear" for a machine with
        ``[[balancer]]`` devices (their balls are degrees of freedom of the exact model only), friction
        dampers or ``[[stop]]`` entries (their laws exist in the exact model only) and "linear"
        otherwise. Each friction slider is an internal state: "dopri5" (and "auto") integrate
        the machine as a switching system, stick/slip switches located as events on the dense
        output; "newmark" and "generalized-alpha" return-map the sliders at every step. A linear
        run of such a machine takes the sliders slipping (only the dashpots; or stuck, on a
        machine taken so) and sees no stop (``model`` says "linear (friction slipping)").

    Returns
    -------
    TransientResult
    """
    if getattr(machine, "has_cabinet", False):
        # on its feet: the 12-coordinate structure with the feet as floor contacts (or linear springs)
        from . import cabinet

        if model not in ("auto", "nonlinear", "linear"):
            raise ArgumentError(f"model: expected \"auto\", \"nonlinear\" or \"linear\", got {model!r}")
        unsupported = {"t_eval": t_eval is not None, "method": method not in ("auto", "rk4"), "atol": atol is not None,
                       "accelerations": bool(accelerations)}
        bad = [k for k, v in unsupported.items() if v]
        if bad:
            raise ArgumentError(f"{bad[0]}: a machine with a [cabinet] runs the fixed-step RK4 model of its feet "
                                "(tubdrum.cabinet.simulate); it takes profile, t_end, step, q0, qdot0 and model only")
        if not isinstance(profile, Profile):
            profile = Profile.constant(float(profile)) if isinstance(profile, (int, float)) and not isinstance(profile, bool) else profile
        return cabinet.simulate(machine, profile, t_end, step, contacts=(model != "linear"), q0=q0, qdot0=qdot0)
    if isinstance(profile, (int, float, np.floating, np.integer)) and not isinstance(profile, bool):
        profile = Profile.constant(float(profile))
    if not isinstance(profile, Profile):
        raise ArgumentError(f"profile: expected a tubdrum.Profile or a constant speed in rad/s, got {type(profile).__name__}")
    t_end = _number("t_end", t_end)
    if t_eval is not None:
        try:
            te = np.ascontiguousarray(np.asarray(t_eval, dtype=float).ravel())
        except (TypeError, ValueError):
            raise ArgumentError(f"t_eval: expected an array of times in s, got {t_eval!r}") from None
        if te.size and np.ndim(t_eval) > 1:
            raise ArgumentError(f"t_eval: expected a 1-D array of times, got shape {np.shape(t_eval)}")
    else:
        te = None
    if not isinstance(method, str):
        raise ArgumentError(f"method: expected a string, got {method!r}")
    if model not in ("linear", "nonlinear", "auto"):
        raise ArgumentError(f"model: expected \"linear\", \"nonlinear\" or \"auto\", got {model!r}")
    rtol = _number("rtol", rtol)
    atol = None if atol is None else _number("atol", atol)
    step = None if step is None else _number("step", step)
    rho_inf = _number("rho_inf", rho_inf)
    vecs = []
    for name, v in (("q0", q0), ("qdot0", qdot0)):
        if v is None:
            vecs.append(None)
            continue
        a = np.asarray(v, dtype=float).ravel()
        if a.shape != (6,) or not np.all(np.isfinite(a)):
            raise ArgumentError(f"{name}: expected 6 finite numbers (x, y, z, alpha, beta, gamma), got {v!r}")
        vecs.append(a.tolist())
    if _core.balancer_devices(machine._native):
        # [[balancer]] devices are degrees of freedom of the exact model only (tubdrum.balancer)
        if model == "linear":
            raise ArgumentError("model: a machine with [[balancer]] devices runs in the nonlinear model (\"nonlinear\" or \"auto\")")
        model = "nonlinear"
        d = _core.balancer_simulate(machine._native, profile.kind, profile._points, t_end, te, method, rtol, atol, step,
                                    vecs[0], vecs[1], bool(accelerations), model)
    else:
        d = _core.transient_simulate(machine._native, profile.kind, profile._points, t_end, te, method, rtol, atol,
                                     step, rho_inf, vecs[0], vecs[1], bool(accelerations), model)
    return TransientResult(
        machine_name=machine.name,
        method=d["method"],
        model=d["model"],
        t=d["t"],
        q=d["q"],
        qdot=d["qdot"],
        qddot=d.get("qddot"),
        support_names=machine.support_names,
        step=d["step"],
        n_steps=int(d["n_steps"]),
        n_rejected=int(d["n_rejected"]),
        n_rhs=int(d["n_rhs"]),
        profile=profile,
        _machine=machine,
        balancer_angles=d.get("balancer_angles", np.zeros((len(d["t"]), 0))),
        stop_names=machine.stop_names,
        _d=d,
    )


def _contact_outputs(machine, d) -> dict:
    """The friction dampers' and stops' arrays of a run's dict, shaped (k, n)."""
    k = len(d["t"])
    nd, ns = int(d.get("n_dampers", 0)), int(d.get("n_stops", 0))
    empty = np.zeros((k, 0))
    df = np.asarray(d["damper_forces"]).reshape(k, nd) if "damper_forces" in d else empty
    sf = np.asarray(d["stop_forces"]).reshape(k, ns) if "stop_forces" in d else empty
    return {
        "damper_forces": df,
        "stop_forces": sf,
        "stop_impacts": np.asarray(d.get("stop_impacts", []), dtype=np.int64),
        "stop_peak_forces": np.asarray(d.get("stop_peak_forces", []), dtype=float),
        "stop_min_gaps": np.asarray(d.get("stop_min_gaps", []), dtype=float),
    }


#: ``linearity_ratio`` above which a run-up result carries a warning.
LINEARITY_WARNING = 0.1


def _linearity_terms(machine, accel) -> tuple[float, float, float, float]:
    """(J_p, min(a₄₄, a₆₆), max|ω̇|, J_p·max|ω̇| / min(a₄₄, a₆₆))."""
    mat = machine.matrices()
    jp = machine.drum_polar_inertia
    tilt = float(min(mat.A[3, 3], mat.A[5, 5]))
    wdot = float(np.max(np.abs(accel))) if np.size(accel) else 0.0
    ratio = jp * wdot / tilt if tilt > 0 else (np.inf if jp * wdot > 0 else 0.0)
    return jp, tilt, wdot, float(ratio)


def linearity_ratio(machine, accel) -> float:
    """J_p·max|ω̇| / min(a₄₄, a₆₆): the run-up term K_ω̇ against the tilt stiffness (dimensionless)."""
    return _linearity_terms(machine, accel)[3]


def _linearity(machine, accel, d=None, profile=None, model="linear") -> dict:
    """J_p·max|ω̇| against the tilt stiffness min(a₄₄, a₆₆) (docs/theory.md, "Equations of motion"), and the
    other warnings of a run-up (:mod:`tubdrum.diagnostics`): rigid-body motion, lightly damped
    modes crossed, an under-resolved fixed step, amplitudes beyond the linear range."""
    jp, tilt, wdot, ratio = _linearity_terms(machine, accel)
    warnings = []
    if model == "nonlinear":
        # the exact model makes no small-motion assumption: only the machine's own warnings apply
        from .diagnostics import machine_warnings

        top = float(np.max(d["speed"])) if d is not None and np.size(d["speed"]) else None
        return {"linearity_ratio": float(ratio), "warnings": machine_warnings(machine, top)}
    if ratio > LINEARITY_WARNING and tilt > 0:  # tilt = 0: the rigid-body warning says it
        warnings.append(
            f"J_p·|ω̇| = {jp * wdot:.3g} N·m is {ratio:.0%} of the tilt stiffness min(a44, a66) = {tilt:.3g} N·m/rad: "
            "the run-up term K_ω̇ is of the order of geometric terms the linear model drops (docs/theory.md, 'Linear validity'), "
            "so this result loses accuracy")
    if d is not None:
        from .diagnostics import amplitude_warnings, machine_warnings, step_warnings

        top = float(np.max(d["speed"])) if np.size(d["speed"]) else 0.0
        warnings += machine_warnings(machine, top)
        fixed = d["method"] in ("newmark", "generalized-alpha", "generalized_alpha") or (d["method"] == "dopri5" and d["step"] is not None)
        if fixed:
            warnings += step_warnings(machine, d["method"], d["step"], top)
        q = np.asarray(d["q"])
        if q.size:
            pts = dict(machine.probes) or {"the tub's centre of mass": np.zeros(3)}
            trans = {}
            for n, r in pts.items():
                u = machine.linear_point_motion(q, r)
                trans[repr(n) if n in machine.probes else n] = float(np.max(np.abs(u)))
            warnings += amplitude_warnings(machine, trans, float(np.max(np.abs(q[:, 3:]))), "excursion")
    return {"linearity_ratio": float(ratio), "warnings": warnings}


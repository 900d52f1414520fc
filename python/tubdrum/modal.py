"""Modal analysis (docs/theory.md, "Modal analysis and whirl"): undamped modes, damped gyroscopic modes, the
Campbell diagram with tracked branches and critical speeds, and the paper's connectivity measures.

The numerics are in Rust (``tubdrum._core``): one call per analysis, the GIL released, a Campbell
diagram batched over all speeds in parallel. This module checks arguments and wraps the arrays.

Conventions: speeds ω in rad/s (``tubdrum.rpm`` converts), frequencies in Hz, eigenvalues λ in 1/s
with q(t) = Re(φ e^{λt}); the damped natural frequency is f_d = Im λ / 2π, the undamped-equivalent
|λ| / 2π and the damping ratio ζ = −Re λ / |λ|. Whirl is forward when the orbit in the plane normal
to Y turns like the drum (from +X toward −Z).

Examples
--------
>>> import tubdrum
>>> m = tubdrum.reference_machine()
>>> cm = m.modes(tubdrum.rpm(600.0))
>>> cm.frequencies_hz.shape, cm.whirl[-1]
((6,), 'forward')
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from . import _core
from . import fmt
from .fmt import short_repr
from .errors import ArgumentError
from .progress import Reporter
from .units import COORDINATE_LABELS, COORDINATES, RPM_PER_RAD_S

TWO_PI = 2.0 * np.pi
#: |whirl index| below which an orbit is a straight line ("none"); read from the core.
WHIRL_TOLERANCE: float = _core.WHIRL_TOLERANCE
#: Re λ > STABILITY_TOLERANCE·|λ| is unstable; below it Re λ is rounding noise (an undamped
#: gyroscopic system has Re λ = 0 exactly); read from the core.
STABILITY_TOLERANCE: float = _core.STABILITY_TOLERANCE
_SOLVERS = ("schur", "faer")


# ----------------------------------------------------------------------------- argument checks
def _speed(v, name="speed") -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name}: expected a number of rad/s, got {v!r}") from None
    if not np.isfinite(x):
        raise ArgumentError(f"{name}: must be a finite number of rad/s, got {x}")
    from .units import check_speeds

    return check_speeds(x, name)


def _speeds(v, name="speeds") -> np.ndarray:
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name}: expected a 1-D array of speeds in rad/s, got {type(v).__name__}") from None
    if a.ndim != 1:
        raise ArgumentError(f"{name}: expected a 1-D array of speeds in rad/s, got an array of shape {a.shape}")
    if a.size == 0:
        raise ArgumentError(f"{name}: must hold at least one speed (rad/s)")
    from .units import check_speeds

    check_speeds(a, name)
    return np.ascontiguousarray(a)


def _harmonics(h) -> list[float]:
    try:
        vals = [float(x) for x in (np.atleast_1d(np.asarray(h, dtype=float)))]
    except (TypeError, ValueError):
        raise ArgumentError(f"harmonics: expected a list of positive numbers (excitation orders k), got {h!r}") from None
    if np.ndim(h) > 1 or not vals:
        raise ArgumentError(f"harmonics: expected a non-empty 1-D list of excitation orders, got {h!r}")
    for i, x in enumerate(vals):
        if not (np.isfinite(x) and x > 0):
            raise ArgumentError(f"harmonics[{i}]: must be a finite number > 0, got {x}")
    return vals


def _solver(s) -> str:
    if s not in _SOLVERS:
        raise ArgumentError(f"solver: must be one of {_SOLVERS}, got {s!r}")
    return s


def whirl_label(index) -> str:
    """'forward', 'backward' or 'none' from a whirl index (NaN gives 'none')."""
    if not np.isfinite(index):
        return "none"
    return "forward" if index > WHIRL_TOLERANCE else "backward" if index < -WHIRL_TOLERANCE else "none"


def _box(machine) -> np.ndarray:
    """Half sizes (hx, hy, hz) of a box standing for the tub: it encloses the attachment points,
    the probes and the drum (radius, length) of the scenario. Kept with the (immutable) machine:
    every modes result carries it for its plots."""
    box = machine._cache.get("box")
    if box is None:
        box = machine._cache["box"] = _tub_box(machine)
    return box.copy()


def _tub_box(machine) -> np.ndarray:
    d = machine.to_dict()
    pts = [np.asarray(e["attach"], float) for k in ("spring", "damper") for e in d.get(k, [])]
    pts += [np.asarray(p["point"], float) for p in d.get("probe", [])]
    drum = d.get("drum", {})
    r = float(drum.get("radius", 0.0) or 0.0)
    half = 0.5 * float(drum.get("length", 0.0) or 0.0)
    ext = np.array([r, half, r])
    for p in pts:
        ext = np.maximum(ext, np.abs(p))
    ext[ext <= 0] = 0.25
    return ext


# ----------------------------------------------------------------------------- mode-shape drawing
#: (name, horizontal axis, vertical axis, horizontal axis inverted): the front view looks at the
#: door from +Y, so X grows to the left there.
_VIEWS = (("front, from the door (+Y)", 0, 2, True), ("side, from +X", 1, 2, False), ("top, from +Z", 0, 1, False))
_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]


def _corners(half) -> np.ndarray:
    return np.array([[sx * half[0], sy * half[1], sz * half[2]] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])


def _transfer(r) -> np.ndarray:
    """T(r) = [I | −[r]×]: displacement of tub point r is T(r)·q (docs/theory.md, "Equations of motion")."""
    x, y, z = r
    return np.array([[1, 0, 0, 0, z, -y], [0, 1, 0, -z, 0, x], [0, 0, 1, y, -x, 0]], float)


def _plot_shapes(shapes, labels, half, machine_name, case, amplitude=0.2, indices=None):
    """Rows: modes; columns: three views of the tub (a box) at rest (grey) and displaced (colour),
    with the orbits of the corners (thin) for complex shapes. ``amplitude`` is the largest corner
    displacement as a fraction of the box's largest half size."""
    from .plotting import COLORS, new_figure, title

    shapes = np.asarray(shapes)
    n = shapes.shape[1]
    fig, axes = new_figure(n, 3, width=9.0, height=2.35 * n + 0.8, squeeze=False)
    corners = _corners(half)
    ts = np.array([_transfer(c) for c in corners])  # (8, 3, 6)
    phase = np.linspace(0.0, TWO_PI, 73)
    lim = 1.35 * half.max()
    for k in range(n):
        phi = shapes[:6, k]  # the tub's six (with a cabinet the shape is 12 long)
        disp = ts @ phi  # (8, 3) complex
        big = np.abs(disp).max()
        s = amplitude * half.max() / big if big > 0 else 0.0
        moved = corners + s * np.real(disp)
        orbit = corners[:, None, :] + s * np.real(disp[:, None, :] * np.exp(1j * phase)[None, :, None])
        color = COLORS[(k if indices is None else indices[k]) % len(COLORS)]
        for v, (vname, i, j, flip) in enumerate(_VIEWS):
            ax = axes[k, v]
            for a, b in _EDGES:
                ax.plot(corners[[a, b], i], corners[[a, b], j], color="#aab7b8", lw=0.8, ls="--")
                ax.plot(moved[[a, b], i], moved[[a, b], j], color=color, lw=1.6)
            if np.iscomplexobj(phi) and np.abs(np.imag(phi)).max() > 1e-9 * np.abs(phi).max():
                for c in range(8):
                    ax.plot(orbit[c, :, i], orbit[c, :, j], color=color, lw=0.5, alpha=0.6)
            ax.plot([0], [0], marker="+", color="#566573", ms=6)
            ax.set_xlim(lim, -lim) if flip else ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_aspect("equal")
            ax.set_xlabel(f"{'XYZ'[i]} [m]   ({vname})", fontsize=7.5)
            ax.set_ylabel(f"{'XYZ'[j]} [m]", fontsize=7.5)
        axes[k, 1].set_title(labels[k], fontsize=9)
    title(fig, machine_name, case)
    return fig


def _names(n: int):
    if n == 12:
        from .cabinet import COORDINATE_LABELS12, COORDINATES12

        return COORDINATES12, COORDINATE_LABELS12
    return COORDINATES, COORDINATE_LABELS


def _label(name: str) -> str:
    """The symbol of a coordinate name (the tub's six or, with a cabinet, the cabinet's)."""
    names, labels = _names(12)
    return labels[names.index(name)] if name in names else name


def _dominant(energy_col) -> str:
    return _names(len(energy_col))[0][int(np.argmax(energy_col))]


def _energy_text(energy_col, top=2) -> str:
    order = np.argsort(energy_col)[::-1][:top]
    labels = _names(len(energy_col))[1]
    return " ".join(f"{labels[j]} {100 * energy_col[j]:.0f}%" for j in order if energy_col[j] >= 0.005)


# ----------------------------------------------------------------------------- undamped modes
@dataclass(frozen=True)
class UndampedModes:
    """Undamped modes of the tub at rest, A φ = λ M φ, ascending frequency.

    Attributes
    ----------
    eigenvalues : (n,) float, (rad/s)² (0 for rigid-body modes)
    frequencies_hz : (n,) float, Hz (0 for rigid-body modes, never NaN)
    shapes : (6, n) float, M-normalised (φᵀ M φ = 1), columns are modes
    rigid_body : (n,) bool, λ ≤ 1e-10·λ_max
    """

    __repr__ = short_repr

    machine_name: str
    eigenvalues: np.ndarray
    frequencies_hz: np.ndarray
    shapes: np.ndarray
    rigid_body: np.ndarray
    _box: np.ndarray = field(default=None, repr=False, compare=False)
    _mass_diag: np.ndarray = field(default=None, repr=False, compare=False)

    @classmethod
    def _from_native(cls, machine, d) -> "UndampedModes":
        return cls(machine.name, d["eigenvalues"], d["frequencies_hz"], d["shapes"], d["rigid_body"],
                   _box(machine), np.diag(machine.matrices().M).copy())

    @property
    def frequencies_rpm(self) -> np.ndarray:
        """The frequencies as drum speeds, rpm (60·f)."""
        return self.frequencies_hz * 60.0

    @property
    def energy(self) -> np.ndarray:
        """(6, n) kinetic-energy share of each coordinate in each mode, M_jj φ_j² / Σ M_kk φ_k²."""
        e = self._mass_diag[:, None] * self.shapes**2
        return e / e.sum(axis=0, keepdims=True)

    def dominant_coordinates(self) -> list[str]:
        """Name of the coordinate with the largest kinetic-energy share of each mode."""
        return [_dominant(self.energy[:, k]) for k in range(self.shapes.shape[1])]

    def table(self) -> str:
        """A readable table of the modes."""
        lines = ["mode   f [Hz]   f [rpm]  dominant  kinetic energy"]
        e = self.energy
        for k, (f, dom, rb) in enumerate(zip(self.frequencies_hz, self.dominant_coordinates(), self.rigid_body)):
            lines.append(f"{k + 1:>4} {f:8.4f} {60 * f:9.1f}  {dom:<8}  {_energy_text(e[:, k], 3)}"
                         f"{'  (rigid body)' if rb else ''}")
        return "\n".join(lines)

    def plot(self, modes=None, amplitude=0.2):
        """Mode shapes: the tub as a box in three views, at rest and displaced. Returns a Figure."""
        idx = list(range(self.shapes.shape[1])) if modes is None else list(modes)
        labels = [f"mode {k + 1}: {self.frequencies_hz[k]:.3f} Hz, {self.dominant_coordinates()[k]}" for k in idx]
        return _plot_shapes(self.shapes[:, idx], labels, self._box, self.machine_name, "Undamped mode shapes at rest",
                            amplitude, idx)


# ----------------------------------------------------------------------------- gyroscopic modes
@dataclass(frozen=True)
class GyroscopicModes:
    """Damped gyroscopic modes at one speed: (λ² M + λ (G(ω) + D) + A) φ = 0, 12×12 state space.

    Attributes
    ----------
    speed : float, rad/s
    eigenvalues : (n,) complex, 1/s; Im λ > 0, ascending |λ|
    frequencies_hz : (n,) damped natural frequencies f_d = Im λ / 2π, Hz
    undamped_hz : (n,) |λ| / 2π, Hz
    damping_ratios : (n,) ζ = −Re λ / |λ| (negative: unstable)
    shapes : (6, n) complex, φᴴ M φ = 1, largest kinetic-energy component real > 0
    whirl : list of "forward" | "backward" | "none"
    whirl_index : (n,) signed share of kinetic energy in circular whirl about Y, in [−1, 1]
    energy : (6, n) kinetic-energy share per coordinate, M_jj |φ_j|² / Σ M_kk |φ_k|²
    dominant : list of the coordinate names with the largest share
    unstable : (n,) bool, Re λ > 1e-10·|λ| (reported, never hidden; below that Re λ is rounding)
    overdamped : (r,) real eigenvalues (1/s): overdamped pairs (< 0), divergence (> 0)
    zero_eigenvalues : int, rigid-body eigenvalues λ ≈ 0 (two per free coordinate)
    """

    __repr__ = short_repr

    machine_name: str
    speed: float
    eigenvalues: np.ndarray
    shapes: np.ndarray
    whirl_index: np.ndarray
    energy: np.ndarray
    overdamped: np.ndarray
    zero_eigenvalues: int
    _box: np.ndarray = field(default=None, repr=False, compare=False)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.eigenvalues.imag / TWO_PI

    @property
    def undamped_hz(self) -> np.ndarray:
        return np.abs(self.eigenvalues) / TWO_PI

    @property
    def damping_ratios(self) -> np.ndarray:
        return -self.eigenvalues.real / np.abs(self.eigenvalues)

    @property
    def whirl(self) -> list[str]:
        return [whirl_label(w) for w in self.whirl_index]

    @property
    def dominant(self) -> list[str]:
        return [_dominant(self.energy[:, k]) for k in range(self.energy.shape[1])]

    @property
    def unstable(self) -> np.ndarray:
        return self.eigenvalues.real > STABILITY_TOLERANCE * np.abs(self.eigenvalues)

    @property
    def any_unstable(self) -> bool:
        """True when any eigenvalue, oscillatory or real, has Re λ > 0 (beyond rounding)."""
        scale = max(np.abs(self.eigenvalues).max(initial=0.0), np.abs(self.overdamped).max(initial=0.0))
        return bool(self.unstable.any() or (self.overdamped > STABILITY_TOLERANCE * scale).any())

    @property
    def speed_rpm(self) -> float:
        return self.speed * RPM_PER_RAD_S

    def table(self) -> str:
        """A readable table of the modes."""
        lines = [f"speed {self.speed:.3f} rad/s = {self.speed_rpm:.1f} rpm",
                 "mode  f_d [Hz]  |λ|/2π [Hz]     ζ      whirl     dominant  kinetic energy"]
        for k in range(len(self.eigenvalues)):
            flag = "  UNSTABLE" if self.unstable[k] else ""
            lines.append(f"{k + 1:>4} {self.frequencies_hz[k]:9.4f} {self.undamped_hz[k]:11.4f} {fmt.num(self.damping_ratios[k], 4):>7}"
                         f"  {self.whirl[k]:<9} {self.dominant[k]:<8}  {_energy_text(self.energy[:, k], 3)}{flag}")
        if self.overdamped.size:
            lines.append("overdamped / real eigenvalues [1/s]: " + ", ".join(f"{v:.4g}" for v in self.overdamped)
                         + ("  (a positive one diverges: UNSTABLE)" if self.any_unstable and not self.unstable.any() else ""))
        if self.zero_eigenvalues:
            lines.append(f"rigid-body (zero) eigenvalues: {self.zero_eigenvalues}")
        return "\n".join(lines)

    def plot(self, modes=None, amplitude=0.2):
        """Mode shapes: the tub as a box in three views, at rest and displaced (Re φ), with the
        orbits of its corners over one period. Returns a Figure."""
        idx = list(range(self.shapes.shape[1])) if modes is None else list(modes)
        whirl = [f"{w} whirl" if w != "none" else "straight orbit" for w in self.whirl]
        labels = [f"mode {k + 1}: {self.frequencies_hz[k]:.3f} Hz, ζ = {fmt.num(self.damping_ratios[k], 3)}, "
                  f"{whirl[k]}, {self.dominant[k]}{' UNSTABLE' if self.unstable[k] else ''}" for k in idx]
        return _plot_shapes(self.shapes[:, idx], labels, self._box, self.machine_name,
                            f"Damped gyroscopic mode shapes at {self.speed_rpm:.0f} rpm", amplitude, idx)


def gyroscopic_modes(machine, speed, solver: str = "schur", friction: str | None = None) -> GyroscopicModes:
    """Damped gyroscopic modes of ``machine`` at drum ``speed`` (rad/s, ≥ 0).

    ``friction``: the friction dampers "stuck" (k_m in place of the slider) or "slipping" (the
    default); the result's ``.friction`` names the state (None without friction dampers).

    ``solver="schur"`` (default): fixed-size real Schur form of the mass-normalised state matrix
    and null vectors of the 6×6 pencil; ``"faer"``: faer's eigendecomposition of the plain state
    matrix (an independent check).

    Examples
    --------
    >>> import tubdrum
    >>> cm = tubdrum.reference_machine().modes(0.0)
    >>> bool((cm.damping_ratios > 0).all())
    True
    """
    machine, state = machine._friction_view(friction)
    if machine.has_cabinet:
        from . import cabinet

        _solver(solver)
        out = cabinet.gyroscopic_modes(machine, _speed(speed))
        object.__setattr__(out, "friction", state)
        return out
    d = _core.modes(machine._native, _speed(speed), _solver(solver))
    out = GyroscopicModes(machine.name, d["speed"], d["eigenvalues"], d["shapes"], d["whirl_index"], d["energy"],
                          d["real_eigenvalues"], int(d["zero_eigenvalues"]), _box(machine))
    object.__setattr__(out, "friction", state)  # the friction dampers' state it was computed in
    return out


# ----------------------------------------------------------------------------- Campbell
@dataclass(frozen=True)
class CriticalSpeed:
    """A critical speed: a root of f_d,branch(ω) = k·ω/2π on a tracked branch."""

    __repr__ = short_repr

    speed: float
    """ω, rad/s."""
    harmonic: float
    """Excitation order k."""
    mode: int
    """Branch index: the column of ``Campbell.frequencies_hz`` (0-based)."""
    eigenvalue: complex
    """λ of the branch at ω, 1/s."""
    whirl: str
    """'forward', 'backward' or 'none'."""
    whirl_index: float
    dominant: str
    """Coordinate with the largest kinetic-energy share."""
    shape: np.ndarray = field(repr=False)
    """(6,) complex mode shape at ω."""

    @property
    def speed_rpm(self) -> float:
        return self.speed * RPM_PER_RAD_S

    @property
    def frequency_hz(self) -> float:
        return self.eigenvalue.imag / TWO_PI

    @property
    def damping_ratio(self) -> float:
        return -self.eigenvalue.real / abs(self.eigenvalue)


@dataclass(frozen=True)
class Campbell:
    """Campbell diagram: modes over a speed grid, branches tracked by MAC (not sorted).

    Attributes
    ----------
    speeds : (k,) rad/s; ``speeds_rpm``
    eigenvalues : (k, n) complex, 1/s; NaN where a branch has no oscillatory mode
    frequencies_hz : (k, n) damped natural frequencies f_d = Im λ / 2π of each tracked branch
    damping_ratios : (k, n); undamped_hz (k, n)
    whirl_index : (k, n); whirl_at (k, n) labels; whirl: list (n,) the label a branch has at most speeds
    energy : (k, n, 6) kinetic-energy shares; dominant: list (n,) the coordinate a branch is dominated by
    tracking_mac : (k, n) MAC of each branch's shape with the previous speed (1 = unchanged)
    critical_speeds : (c,) rad/s ascending; critical: list of :class:`CriticalSpeed`
    harmonics : excitation orders k of the lines f = k·ω/2π
    undamped_critical_speeds : dict k -> (m,) rad/s from the Hermitian problem (``cross_check=True``)
    """

    __repr__ = short_repr

    machine_name: str
    speeds: np.ndarray
    eigenvalues: np.ndarray
    whirl_index: np.ndarray
    energy: np.ndarray
    tracking_mac: np.ndarray
    critical: list
    harmonics: tuple
    undamped_critical_speeds: dict = field(default_factory=dict)

    @property
    def speeds_rpm(self) -> np.ndarray:
        return self.speeds * RPM_PER_RAD_S

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.eigenvalues.imag / TWO_PI

    @property
    def undamped_hz(self) -> np.ndarray:
        return np.abs(self.eigenvalues) / TWO_PI

    @property
    def damping_ratios(self) -> np.ndarray:
        with np.errstate(invalid="ignore"):
            return -self.eigenvalues.real / np.abs(self.eigenvalues)

    @property
    def whirl_at(self) -> np.ndarray:
        return np.vectorize(whirl_label, otypes=[object])(self.whirl_index)

    @property
    def whirl(self) -> list[str]:
        out = []
        for b in range(self.eigenvalues.shape[1]):
            labels = [whirl_label(w) for w in self.whirl_index[:, b] if np.isfinite(w)]
            out.append(max(("forward", "backward", "none"), key=labels.count) if labels else "none")
        return out

    @property
    def dominant(self) -> list[str]:
        return [_dominant(np.nanmean(self.energy[:, b, :], axis=0)) for b in range(self.energy.shape[1])]

    @property
    def critical_speeds(self) -> np.ndarray:
        return np.array([c.speed for c in self.critical], dtype=float)

    @property
    def unstable(self) -> np.ndarray:
        """(k, n) Re λ > 0 beyond rounding (STABILITY_TOLERANCE·|λ|)."""
        with np.errstate(invalid="ignore"):
            return self.eigenvalues.real > STABILITY_TOLERANCE * np.abs(self.eigenvalues)

    def table(self) -> str:
        """The critical speeds as a readable table."""
        lines = [f"Campbell diagram: {len(self.speeds)} speeds, {self.speeds_rpm[0]:.0f}–{self.speeds_rpm[-1]:.0f} rpm, "
                 f"{self.eigenvalues.shape[1]} branches, harmonics {', '.join(f'{h:g}×' for h in self.harmonics)}",
                 " k   speed [rpm]  speed [rad/s]   f_d [Hz]  branch  whirl        ζ     dominant"]
        for c in self.critical:
            lines.append(f"{c.harmonic:>2g}× {c.speed_rpm:12.3f} {c.speed:14.6f} {c.frequency_hz:10.5f}  {c.mode + 1:>6}  "
                         f"{c.whirl:<9} {fmt.num(c.damping_ratio, 4):>7}  {c.dominant}")
        if not self.critical:
            lines.append("  (no critical speed in the range)")
        for h, ws in self.undamped_critical_speeds.items():
            lines.append(f"undamped {h:g}× critical speeds (Hermitian problem) [rpm]: "
                         + (", ".join(f"{w * RPM_PER_RAD_S:.3f}" for w in ws) or "none"))
        return "\n".join(lines)

    def plot(self, zoom=None):
        """Campbell diagram: rpm on x, Hz on y; each tracked branch in its colour, solid where it
        whirls forward, dashed backward, dotted for a straight-line orbit; the k×ω/2π excitation
        lines in grey; critical speeds marked and labelled in rpm; red crosses where Re λ > 0.

        ``zoom`` (default: automatic) adds a second panel around the critical speeds when they
        crowd the low end of the range. Returns a Figure."""
        from .plotting import new_figure, title

        crit_rpm = [c.speed_rpm for c in self.critical]
        span = self.speeds_rpm[-1] - self.speeds_rpm[0]
        if zoom is None:
            zoom = bool(crit_rpm) and span > 0 and (max(crit_rpm) - self.speeds_rpm[0]) < 0.35 * span
        if zoom:
            fig, (ax, az) = new_figure(1, 2, width=11.0, height=5.0, gridspec_kw={"width_ratios": [1.25, 1.0]})
        else:
            fig, ax = new_figure(width=8.5, height=5.0)
            az = None
        fmax = np.nanmax(self.frequencies_hz) if np.isfinite(self.frequencies_hz).any() else 1.0
        self._draw(ax, (self.speeds_rpm[0], self.speeds_rpm[-1]), 1.12 * fmax, annotate=az is None)
        if az is not None:
            x1 = min(self.speeds_rpm[-1], self.speeds_rpm[0] + 1.4 * (max(crit_rpm) - self.speeds_rpm[0]))
            y1 = 1.25 * max(c.frequency_hz for c in self.critical)
            self._draw(az, (self.speeds_rpm[0], x1), y1, annotate=True)
            az.set_title("zoom on the critical speeds", fontsize=9)
            ax.add_patch(__import__("matplotlib.patches", fromlist=["Rectangle"]).Rectangle(
                (self.speeds_rpm[0], 0.0), x1 - self.speeds_rpm[0], y1, fill=False, ec="#7f8c8d", lw=0.8, ls="-."))
        self._legend(az if az is not None else ax)
        title(fig, self.machine_name, "Campbell diagram (branches tracked by MAC)")
        return fig

    def _legend(self, ax):
        from matplotlib.lines import Line2D

        from .plotting import COLORS

        dominant = self.dominant
        handles = [Line2D([], [], color=COLORS[b % len(COLORS)], lw=2.0,
                          label=f"mode {b + 1} ({_label(dominant[b])})")
                   for b in range(self.eigenvalues.shape[1])]
        handles += [Line2D([], [], color="#333333", ls="-", label="forward whirl"),
                    Line2D([], [], color="#333333", ls="--", label="backward whirl"),
                    Line2D([], [], color="#333333", ls=":", label="straight orbit"),
                    Line2D([], [], color="#7f8c8d", lw=1.0, label="excitation k·ω/2π"),
                    Line2D([], [], ls="", marker="o", mfc="white", mec="#c0392b", mew=1.4, label="critical speed [rpm]")]
        if self.unstable.any():
            handles.append(Line2D([], [], ls="", marker="x", color="#c0392b", label="unstable (Re λ > 0)"))
        ax.legend(handles=handles, fontsize=7.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.9)

    def _draw(self, ax, xlim, top, annotate):
        from .plotting import COLORS

        rpm = self.speeds_rpm
        f = self.frequencies_hz
        labels = self.whirl_at
        styles = {"forward": "-", "backward": "--", "none": ":"}
        for b in range(f.shape[1]):
            color = COLORS[b % len(COLORS)]
            s = 0
            while s < len(rpm):
                e = s
                while e + 1 < len(rpm) and labels[e + 1, b] == labels[s, b]:
                    e += 1
                seg = slice(s, min(e + 2, len(rpm)))  # overlap one point so that segments join
                ax.plot(rpm[seg], f[seg, b], color=color, ls=styles[labels[s, b]], lw=1.6)
                s = e + 1
            bad = self.unstable[:, b]
            if bad.any():
                ax.plot(rpm[bad], f[bad, b], "x", color="#c0392b", ms=4)
        for h in self.harmonics:
            ax.plot(rpm, h * self.speeds / TWO_PI, color="#7f8c8d", lw=1.0, zorder=1)
            # label each line just inside the panel, where it leaves it
            w_end = min(xlim[1] / RPM_PER_RAD_S, 0.97 * top * TWO_PI / h)
            ax.annotate(f"{h:g}×", xy=(w_end * RPM_PER_RAD_S, h * w_end / TWO_PI), xytext=(-14, -4),
                        textcoords="offset points", fontsize=8, color="#566573", ha="right")
        for c in self.critical:
            ax.plot([c.speed_rpm], [c.frequency_hz], "o", mfc="white", mec="#c0392b", mew=1.4, ms=6, zorder=5)
            if annotate:
                ax.annotate(f"{c.speed_rpm:.0f}", xy=(c.speed_rpm, c.frequency_hz), xytext=(5, -9),
                            textcoords="offset points", fontsize=7, color="#c0392b")
        ax.set_xlim(*xlim)
        ax.set_ylim(0.0, top)
        ax.set_xlabel("drum speed [rpm]")
        ax.set_ylabel("damped natural frequency f_d [Hz]")


def campbell(machine, speeds, harmonics: Sequence[float] = (1.0,), solver: str = "schur",
             cross_check: bool = False, progress: bool | None = None, friction: str | None = None) -> Campbell:
    """Campbell diagram of ``machine`` over ``speeds`` (1-D, rad/s, strictly ascending, ≥ 0).

    ``friction``: the friction dampers "stuck" or "slipping" (default); ``.friction`` names it.

    One call into Rust computes every speed in parallel, tracks the branches by the mass-weighted
    MAC between neighbouring speeds and refines each critical speed, a root of
    f_d,branch(ω) = k·ω/2π for each k in ``harmonics``, by Brent's method to 1e-12 relative.
    ``cross_check=True`` adds the undamped critical speeds of the Hermitian problem
    A φ = Ω² (M − i (J_p/k)(E₅₃ − E₃₅)) φ, ω = Ω/k (docs/theory.md, "Campbell diagrams and critical speeds"). ``progress``: a bar of the speeds
    solved, for grids of 4096 speeds and more (None: only when stderr is a terminal).

    Examples
    --------
    >>> import numpy as np, tubdrum
    >>> cb = tubdrum.reference_machine().campbell(np.linspace(0.0, tubdrum.rpm(1200.0), 201))
    >>> cb.frequencies_hz.shape
    (201, 6)
    """
    # eigenvalues, shapes for the tracking, energies and MACs: ≈ 3.5 kB per speed (measured peak),
    # checked before the speeds are converted
    from .units import check_result_bytes

    k = np.size(speeds) if isinstance(speeds, np.ndarray) else (len(speeds) if hasattr(speeds, "__len__") else 1)
    check_result_bytes(3500.0 * k, "speeds", f"a Campbell diagram of {k} speeds")
    machine, state = machine._friction_view(friction)
    w = _speeds(speeds)
    hs = _harmonics(harmonics)
    if machine.has_cabinet:
        from . import cabinet

        _solver(solver)
        out = cabinet.campbell(machine, w, hs, cross_check)
        object.__setattr__(out, "friction", state)
        return out
    with Reporter(progress if len(w) >= 4096 else False, len(w), "campbell", "speed") as cb:
        d = _core.campbell(machine._native, w, hs, _solver(solver), progress=cb)
    out = campbell_from_core(machine, d, w, hs, cross_check)
    object.__setattr__(out, "friction", state)  # the friction dampers' state it was computed in
    return out


def campbell_from_core(machine, d: dict, w: np.ndarray, hs, cross_check: bool, undamped=None) -> "Campbell":
    """A :class:`Campbell` from a ``_core`` Campbell dict (the tub's or the cabinet machine's),
    with the undamped critical speeds of every harmonic up to the last speed when
    ``cross_check`` (by ``undamped(machine, h)``, default this module's)."""
    undamped = undamped or undamped_critical_speeds
    c = d["critical"]
    crit = [CriticalSpeed(float(c["speed"][i]), float(c["harmonic"][i]), int(c["branch"][i]), complex(c["eigenvalues"][i]),
                          whirl_label(c["whirl_index"][i]), float(c["whirl_index"][i]), _dominant(c["energy"][:, i]),
                          c["shapes"][:, i])
            for i in range(len(c["speed"]))]
    und = {}
    if cross_check:
        for h in hs:
            ws = undamped(machine, h)
            und[h] = ws[ws <= w[-1]]
    return Campbell(machine.name, d["speeds"], d["eigenvalues"], d["whirl_index"], d["energy"], d["tracking_mac"],
                    crit, tuple(hs), und)


def undamped_critical_speeds(machine, harmonic: float = 1.0) -> np.ndarray:
    """Undamped critical speeds (rad/s, ascending) for excitation order ``harmonic``: the ω where an
    undamped branch has f = k·ω/2π, from A φ = Ω² (M − i (J_p/k)(E₅₃ − E₃₅)) φ, ω = Ω/k."""
    if machine.has_cabinet:
        from . import cabinet

        return cabinet.undamped_critical_speeds(machine, float(_harmonics([harmonic])[0]))
    return _core.undamped_critical_speeds(machine._native, float(_harmonics([harmonic])[0]))


# ----------------------------------------------------------------------------- connectivity
@dataclass(frozen=True)
class Coupling:
    """A significant normalised coupling c_ij between coordinates i < j and the terms behind it."""

    i: int
    j: int
    value: float
    causes: list

    @property
    def pair(self) -> str:
        return f"{COORDINATES[self.i]}–{COORDINATES[self.j]}"


@dataclass(frozen=True)
class Connectivity:
    """The paper's connectivity measures (docs/theory.md, "Modal analysis and whirl").

    Attributes
    ----------
    frequencies_hz : (6,) undamped natural frequencies at rest
    spread : f_max / f_min over the elastic modes
    energy : (6, 6) kinetic-energy share [coordinate, mode]; purity (6,) its column maxima
    normalized_stiffness : (6, 6) Â = M^-1/2 A M^-1/2, 1/s²
    coupling : (6, 6) c_ij = |Â_ij| / √(Â_ii Â_jj)
    significant : list of :class:`Coupling` with c_ij ≥ threshold, strongest first
    """

    __repr__ = short_repr

    machine_name: str
    frequencies_hz: np.ndarray
    rigid_body: np.ndarray
    spread: float
    energy: np.ndarray
    purity: np.ndarray
    normalized_stiffness: np.ndarray
    coupling: np.ndarray
    significant: list
    threshold: float

    @property
    def dominant(self) -> list[str]:
        return [_dominant(self.energy[:, k]) for k in range(self.energy.shape[1])]

    def table(self) -> str:
        lines = [f"spectrum spread f_max/f_min = {self.spread:.3f}",
                 "mode   f [Hz]  purity  dominant  kinetic energy"]
        for k in range(len(self.frequencies_hz)):
            lines.append(f"{k + 1:>4} {self.frequencies_hz[k]:8.4f}  {self.purity[k]:6.3f}  {self.dominant[k]:<8}  "
                         f"{_energy_text(self.energy[:, k], 3)}{'  (rigid body)' if self.rigid_body[k] else ''}")
        lines.append(f"couplings c_ij ≥ {self.threshold:g} of Â = M^-1/2 A M^-1/2:")
        for c in self.significant:
            lines.append(f"  {c.pair:<12} c = {c.value:.3f}")
            for why in c.causes:
                lines.append(f"      {why}")
        if not self.significant:
            lines.append("  none: the six motions are decoupled (the paper's aim)")
        return "\n".join(lines)

    def plot(self):
        """Heat map of the normalised coupling c_ij, and the purity of each mode. Returns a Figure."""
        from .plotting import new_figure, title

        fig, (ax1, ax2) = new_figure(1, 2, width=9.5, height=4.3, gridspec_kw={"width_ratios": [1.1, 1.0]})
        c = np.array(self.coupling, float)
        off = c.copy()
        np.fill_diagonal(off, np.nan)
        im = ax1.imshow(off, cmap="Reds", vmin=0.0, vmax=max(0.2, np.nanmax(off) if np.isfinite(off).any() else 0.2))
        ax1.grid(False)
        ax1.set_xticks(range(6), COORDINATE_LABELS)
        ax1.set_yticks(range(6), COORDINATE_LABELS)
        for i in range(6):
            for j in range(6):
                if i != j:
                    ax1.text(j, i, f"{c[i, j]:.2f}", ha="center", va="center", fontsize=7.5,
                             color="white" if c[i, j] > 0.6 * im.get_clim()[1] else "#1b2631")
        ax1.set_title("normalised coupling |Â_ij|/√(Â_ii Â_jj)", fontsize=9)
        fig.colorbar(im, ax=ax1, shrink=0.8)
        k = np.arange(len(self.frequencies_hz))
        ax2.bar(k + 1, self.purity, color="#1f4e79")
        for kk in k:
            ax2.text(kk + 1, self.purity[kk] + 0.01, f"{self.frequencies_hz[kk]:.2f} Hz\n{COORDINATE_LABELS[COORDINATES.index(self.dominant[kk])]}",
                     ha="center", va="bottom", fontsize=7)
        ax2.set_ylim(0, 1.18)
        ax2.set_xlabel("mode")
        ax2.set_ylabel("purity (largest kinetic-energy share)")
        ax2.set_title(f"mode purity; spread f_max/f_min = {self.spread:.2f}", fontsize=9)
        title(fig, self.machine_name, "Connectivity of the six motions")
        return fig


def connectivity(machine, threshold: float = 0.05) -> Connectivity:
    """The paper's connectivity measures of ``machine``: spread f_max/f_min, purity of each undamped
    mode, the normalised coupling c_ij of Â = M^-1/2 A M^-1/2, and for each c_ij ≥ ``threshold`` the
    physical terms behind it (static and centrifugal moments of stiffness, inertia products,
    drum offset d) in words.

    Examples
    --------
    >>> import tubdrum
    >>> c = tubdrum.reference_machine().connectivity()
    >>> c.coupling.shape
    (6, 6)
    """
    try:
        t = float(threshold)
    except (TypeError, ValueError):
        raise ArgumentError(f"threshold: expected a number in [0, 1], got {threshold!r}") from None
    d = _core.connectivity(machine._native, t)
    sig = [Coupling(int(i), int(j), float(v), list(c)) for i, j, v, c in d["significant"]]
    return Connectivity(machine.name, d["frequencies_hz"], d["rigid_body"], float(d["spread"]), d["energy"], d["purity"],
                        d["normalized_stiffness"], d["coupling"], sig, float(d["threshold"]))

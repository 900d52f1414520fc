"""The cabinet, its feet and the floor: the 12-coordinate linear model.

A machine whose scenario has ``[cabinet]`` and ``[[foot]]`` tables is two rigid bodies: the tub
(with the spinning drum) hangs in the cabinet on its springs and dampers, and the cabinet stands
on its feet on the floor. Every linear quantity then has 12 coordinates: the tub's six (absolute,
world axes, as without a cabinet), then the cabinet's six (translation of its centre, small
rotation). Each element acts on the relative displacement of its tub end and its cabinet end,
with lever arms at both; each foot is a 3-axis spring and damper between a cabinet point and the
ground. With gravity the tub is linearised about its static equilibrium relative to the cabinet in
its drawn pose, and the cabinet sags on its feet under the whole weight (a first-order choice: the
sag, a fraction of a millimetre, is not fed back into the tub's equilibrium).

The existing calls (``m.matrices``, ``m.modes``, ``m.campbell``, ``m.unbalance_response``,
``m.sweep``, ``m.monte_carlo``, ``m.static_equilibrium``, ``m.audit``) come here when the machine
has a cabinet; :func:`walking` is new. The numerics are in Rust (``tubdrum::cabinet``).

Examples
--------
>>> import numpy as np, tubdrum
>>> m = tubdrum.shipped_machine("cabinet")
>>> r = m.unbalance_response(tubdrum.rpm(np.array([400.0, 800.0])))
>>> r.q.shape, r.foot_forces.shape
((2, 12), (2, 4, 3))
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from . import _core
from .errors import ArgumentError, TubdrumError
from .fmt import short_repr
from .units import RPM_PER_RAD_S

#: The 12 coordinates: the tub's six, then the cabinet's six about its centre.
COORDINATES12 = ("x", "y", "z", "alpha", "beta", "gamma",
                 "cabinet_x", "cabinet_y", "cabinet_z", "cabinet_alpha", "cabinet_beta", "cabinet_gamma")
COORDINATE_LABELS12 = ("x", "y", "z", "α", "β", "γ", "x_c", "y_c", "z_c", "α_c", "β_c", "γ_c")
#: Which model produced a cabinet result.
MODEL = "linear, 12 coordinates (tub + cabinet on its feet)"


def has_cabinet(machine) -> bool:
    """True when the machine's scenario has a ``[cabinet]`` (and its ``[[foot]]`` entries)."""
    return bool(machine._info.get("cabinet", False))


def _static(machine) -> dict:
    c = machine._cache
    if "cabinet_static" not in c:
        c["cabinet_static"] = _core.cabinet_static(machine._native)
    return c["cabinet_static"]


def foot_names(machine) -> list[str]:
    """The feet's names in result order."""
    return list(machine._info.get("foot_names", []))


def warnings(machine) -> list[str]:
    """What a user could mean but should know about a cabinet: no gravity (the feet then carry no
    load, so the walking check refuses while the vibration analyses hold), and a foot that carries
    less than a tenth of an equal share of the weight at rest (it lifts at the first shake)."""
    if not has_cabinet(machine):
        return []
    out = []
    if not machine.gravity > 0:
        out.append("the cabinet stands on its feet without gravity ([environment] gravity = 0): the feet carry no "
                   "normal load, so walking cannot be checked; the 12-coordinate vibration analyses hold")
        return out
    ff = _static(machine)["foot_forces"]
    share = ff[:, 2].sum() / len(ff)
    for n, f in zip(foot_names(machine), ff):
        if f[2] < 0.1 * share:
            out.append(f"foot {n!r} carries {f[2]:.1f} N at rest, less than a tenth of an equal share "
                       f"({share:.1f} N): it lifts at the first shake")
    return out


# ----------------------------------------------------------------------------- matrices, statics
def matrices(machine, speed: float, accel: float):
    from .machine import Matrices

    d = _core.cabinet_matrices(machine._native, speed, accel)
    return Matrices(M=d["M"], G=d["G"], D=d["D"], A=d["A"], A_geometric=d["A_geometric"])


def static_equilibrium(machine, base: dict):
    """The tub's static equilibrium (``base``, the tub's own) completed with the cabinet's sag: q
    (12,), the floor's static reaction on each foot, and the weight shares of elements (of the tub's
    and drum's weight) and feet (of the whole machine's weight)."""
    from .machine import StaticEquilibrium

    s = _static(machine)
    ff = np.asarray(s["foot_forces"])
    w = float(s["weight"])
    feet = ff[:, 2] / w if w > 0 else np.full(len(ff), np.nan)
    shares = np.concatenate([np.asarray(base["weight_shares"], float), feet])
    q = np.asarray(s["q"])
    return StaticEquilibrium(q=q, sag=float(q[2]), tensions=base["tensions"], weight_shares=shares,
                             spring_forces=base["spring_forces"], A_geometric=matrices(machine, 0.0, 0.0).A_geometric,
                             model="exact potential for the tub relative to the drawn cabinet (load continuation), "
                                   "the cabinet's sag on its feet linear", foot_forces=ff)


def point_map(machine, point) -> np.ndarray:
    """(3, 12): a tub point's absolute displacement from q."""
    return _core.cabinet_point_map(machine._native, [float(v) for v in machine.point(point)])


# ----------------------------------------------------------------------------- modes
def undamped_modes(machine):
    from .modal import UndampedModes

    return UndampedModes._from_native(machine, _core.cabinet_undamped_modes(machine._native))


def gyroscopic_modes(machine, speed: float):
    from .modal import GyroscopicModes, _box

    d = _core.cabinet_modes(machine._native, float(speed))
    return GyroscopicModes(machine.name, d["speed"], d["eigenvalues"], d["shapes"], d["whirl_index"], d["energy"],
                           d["real_eigenvalues"], int(d["zero_eigenvalues"]), _box(machine))


def undamped_critical_speeds(machine, harmonic: float = 1.0) -> np.ndarray:
    """Undamped synchronous critical speeds of the 12-coordinate system (rad/s, ascending): the
    Hermitian problem A φ = Ω² (M − i G(1)/k) φ, ω = Ω/k (G(1) = G(ω)/ω on the tub's rows), with
    the damping left out."""
    import scipy.linalg

    mat1 = matrices(machine, 1.0, 0.0)
    b = mat1.M - 1j * mat1.G / float(harmonic)
    lam = scipy.linalg.eigh(mat1.A.astype(complex), b, eigvals_only=True)
    lam = lam[lam > 1e-10 * max(np.abs(lam).max(), 1e-300)]
    return np.sort(np.sqrt(lam) / float(harmonic))


def campbell(machine, w: np.ndarray, hs: list, cross_check: bool):
    from .modal import campbell_from_core

    return campbell_from_core(machine, _core.cabinet_campbell(machine._native, w, hs), w, hs, cross_check,
                              undamped=undamped_critical_speeds)


# ----------------------------------------------------------------------------- steady state
def _cabinet_curves_at(q: np.ndarray, b, center) -> np.ndarray:
    """T(b − c)·X_cab of a cabinet point b (world), (k, 3)."""
    r = np.asarray(b, float) - np.asarray(center, float)
    return q[:, 6:9] + np.cross(q[:, 9:12], r[None, :])


def _golden_max(f, a: float, b: float, iters: int = 48) -> tuple[float, float]:
    """The maximum of f on [a, b] by golden section: (value, at)."""
    g = 0.5 * (np.sqrt(5.0) - 1.0)
    x1, x2 = b - g * (b - a), a + g * (b - a)
    f1, f2 = f(x1), f(x2)
    for _ in range(iters):
        if f1 > f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - g * (b - a)
            f1 = f(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + g * (b - a)
            f2 = f(x2)
    return (f1, x1) if f1 > f2 else (f2, x2)


def _make_response_class():
    from .harmonic import UnbalanceResponse

    class CabinetResponse(UnbalanceResponse):
        """Steady-state unbalance response of a machine with a cabinet (12 coordinates).

        Attributes
        ----------
        speeds : (k,) rad/s
        q : (k, 12) complex 0-peak amplitudes: the tub's [x, y, z, α, β, γ] (absolute), then the
            cabinet's about its centre (m, rad)
        foot_forces : (k, n_feet, 3) complex, N: the floor's reaction on each foot, world axes
        floor_force : (k, 3) complex, N: Σ of the foot forces (the force the floor feels, reversed)
        support_forces : (k, n_springs + n_dampers, 3) complex, N: each element's force on the
            cabinet, K·(u_tub(a) − u_cab(b)) (dampers iω·H·(...)), springs first, file order
        model : str — which model produced it
        """

        model = MODEL

        def __init__(self, machine, speeds, d, unbalances=None):
            super().__init__(machine, speeds, {"q": d["q"]}, unbalances)
            self._d = dict(d)
            self.foot_names = foot_names(machine)

        def _forces(self) -> dict:
            # computed in Rust on first use (most uses of a response need only q or a point)
            if "foot_forces" not in self._d:
                from .units import check_result_bytes

                n = len(self.foot_names) + len(self.support_names)
                check_result_bytes(48.0 * n * len(self.speeds), "foot_forces",
                                   f"the forces of {n} feet and supports at {len(self.speeds)} speeds")
                self._d.update(_core.cabinet_forces(self.machine._native, self.speeds, self.q))
            return self._d

        def _support_arrays(self) -> dict:
            if self._supports is None:
                sf = self._forces()["support_forces"]
                pts = self._attach_points()
                self._supports = {"support_forces": sf, "total_force": sf.sum(axis=1),
                                  "total_moment": np.cross(pts[None, :, :], sf).sum(axis=1)}
            return self._supports

        def _attach_points(self) -> np.ndarray:
            d = self.machine.to_dict()
            return np.array([e["attach"] for k in ("spring", "damper") for e in d.get(k, [])], float).reshape(-1, 3)

        @property
        def foot_forces(self) -> np.ndarray:
            """(k, n_feet, 3) complex, N: the floor's reaction on each foot (world axes)."""
            return self._forces()["foot_forces"]

        @property
        def floor_force(self) -> np.ndarray:
            """(k, 3) complex, N: the total dynamic force of the floor on the feet."""
            return self.foot_forces.sum(axis=1)

        def at(self, point) -> np.ndarray:
            """Complex 0-peak amplitude (k, 3), m, of a tub point (absolute): the tub's linear point
            map of its six coordinates (T(r) = u + ψ × r, or ∂p/∂q at the static equilibrium)."""
            return self.machine.linear_point_motion(self.q, point)

        def cabinet_at(self, point) -> np.ndarray:
            """Complex 0-peak amplitude (k, 3), m, of a cabinet point [x, y, z] (world)."""
            p = np.asarray(point, float)
            if p.shape != (3,) or not np.all(np.isfinite(p)):
                raise ArgumentError(f"point: expected [x, y, z] in m (finite), got {point!r}")
            return _cabinet_curves_at(self.q, p, _static(self.machine)["center"])

        def relative_at(self, point) -> np.ndarray:
            """Complex 0-peak amplitude (k, 3), m, of a tub point relative to the cabinet's point
            where it sits in the drawn configuration (what a gap to the cabinet sees)."""
            r = self.machine.point(point)
            return self.at(r) - _cabinet_curves_at(self.q, r, _static(self.machine)["center"])

        def _curves(self, output):
            from .harmonic import DIRECTIONS

            if output is None or (isinstance(output, str) and output == "q"):
                return self.q, list(COORDINATES12), "q"
            if isinstance(output, str) and output in COORDINATES12:
                j = COORDINATES12.index(output)
                return self.q[:, j:j + 1], [output], output
            if isinstance(output, str) and output in ("floor_force", "foot_forces"):
                return self.floor_force, list(DIRECTIONS), "total floor force"
            if isinstance(output, str) and output in self.foot_names:
                i = self.foot_names.index(output)
                return self.foot_forces[:, i, :], list(DIRECTIONS), f"force on {output}"
            return super()._curves(output)

        def _measures(self, output):
            c, names, _ = self._curves(output)
            return [("curve", output, j) for j in range(c.shape[1])]

        def _refined(self, measures, speeds=None):
            """Grid maximum of each measure, every local maximum polished by golden section between
            its grid neighbours (the 12-coordinate response solved at each trial speed)."""
            w = np.unique(self.speeds if speeds is None else np.asarray(speeds, float))
            sub = _core.cabinet_response(self.machine._native, w, forces=True)
            probe = CabinetResponse(self.machine, w, sub, self.unbalances)
            vals, ats = [], []
            for m in measures:
                fn = _measure_fn(m)
                y = fn(probe)
                i0 = int(np.argmax(y))
                best, at = float(y[i0]), float(w[i0])
                for i in range(1, len(w) - 1):
                    if y[i] >= y[i - 1] and y[i] >= y[i + 1]:
                        def f(s, fn=fn):
                            one = _core.cabinet_response(self.machine._native, np.array([s]), forces=True)
                            return float(fn(CabinetResponse(self.machine, np.array([s]), one, self.unbalances))[0])
                        v, x = _golden_max(f, float(w[i - 1]), float(w[i + 1]))
                        if v > best:
                            best, at = v, x
                vals.append(best)
                ats.append(at)
            return np.asarray(vals), np.asarray(ats)

        def peak_amplitudes(self, point):
            return self._refined([("direction", j, list(self.machine.point(point))) for j in range(3)])

        def orbit_peak(self, point):
            v, w = self._refined([("orbit", 0, list(self.machine.point(point)))])
            return float(v[0]), float(w[0])

        def foot_force_peaks(self):
            """Largest |F| = √(Σ|F_c|²) of each foot's dynamic force over the speeds, refined: (N (n_feet,),
            rad/s (n_feet,)), and of the total floor force as the last entry."""
            ms = [("foot", i, [0.0, 0.0, 0.0]) for i in range(len(self.foot_names))] + [("floor_force", 0, [0.0, 0.0, 0.0])]
            return self._refined(ms)

        def support_force_peaks(self):
            return self._refined([("support", i, [0.0, 0.0, 0.0]) for i in range(len(self.support_names))])

        @property
        def linear_validity(self):
            from .diagnostics import linear_validity

            # the tub's motion relative to the cabinet (the elements strain with it), in the 12 slots
            c = np.asarray(_static(self.machine)["center"], float)
            rel = np.zeros_like(self.q)
            rel[:, :3] = self.q[:, :3] - (self.q[:, 6:9] + np.cross(self.q[:, 9:12], -c[None, :]))
            rel[:, 3:6] = self.q[:, 3:6] - self.q[:, 9:12]
            return linear_validity(self.machine, rel)

    return CabinetResponse


def orbit_semi_major(v: np.ndarray) -> np.ndarray:
    """Semi-major axis of the orbit Re(v·e^{iωt}) of complex amplitudes v (k, 3):
    a² = (|v|² + |Σ vᵢ²|)/2."""
    return np.sqrt(0.5 * (np.sum(np.abs(v) ** 2, axis=1) + np.abs(np.sum(v * v, axis=1))))


def _measure_fn(m):
    """A measure (kind, index, point) as a function of a response: (k,) real."""
    kind, idx, pt = m
    if kind == "curve":
        return lambda r: np.abs(r._curves(idx)[0][:, pt])
    if kind == "direction":
        return lambda r: np.abs(r.at(pt)[:, idx])
    if kind == "orbit":
        return lambda r: orbit_semi_major(r.at(pt))
    if kind == "coordinate":
        return lambda r: np.abs(r.q[:, idx])
    if kind == "support":
        return lambda r: np.sqrt(np.sum(np.abs(r.support_forces[:, idx, :]) ** 2, axis=1))
    if kind == "support_component":
        return lambda r: np.abs(r.support_forces[:, idx // 3, idx % 3])
    if kind == "total_force":
        return lambda r: np.abs(r.total_force[:, idx])
    if kind == "total_moment":
        return lambda r: np.abs(r.total_moment[:, idx])
    if kind == "foot":
        return lambda r: np.sqrt(np.sum(np.abs(r.foot_forces[:, idx, :]) ** 2, axis=1))
    if kind == "floor_force":
        return lambda r: np.sqrt(np.sum(np.abs(r.floor_force) ** 2, axis=1))
    raise ArgumentError(f"measure: unknown kind {kind!r}")


_RESPONSE_CLASS = None


def response_class():
    global _RESPONSE_CLASS
    if _RESPONSE_CLASS is None:
        _RESPONSE_CLASS = _make_response_class()
    return _RESPONSE_CLASS


def unbalance_response(machine, w: np.ndarray, unbalances=None):
    """The 12-coordinate steady state at speeds ``w`` (rad/s); ``unbalances`` (dicts in the
    scenario's schema) replace the machine's ``[[unbalance]]`` list."""
    m = machine
    if unbalances is not None:
        from .machine import Machine

        d = machine.to_dict()
        d["unbalance"] = [dict(u) for u in (unbalances if isinstance(unbalances, (list, tuple)) else [unbalances])]
        m = Machine.from_dict(d)
    d = _core.cabinet_response(m._native, w, forces=False)
    return response_class()(m, w, d, unbalances)


# ----------------------------------------------------------------------------- floor transmissibility
def unbalance_amount(machine) -> float:
    """Σ Uₖ of the machine's unbalances, kg·m."""
    return float(sum(abs(u[0]) for u in machine._info["unbalances"]))


def floor_transmissibility(machine, speeds) -> tuple[np.ndarray, np.ndarray]:
    """The floor transmissibility at ``speeds`` (rad/s, > 0): the largest total floor force over a
    revolution (the semi-major axis of the orbit of Σ F̂_foot) over the unbalance force U·ω²
    (U = Σ Uₖ). With gravity the floor force includes the unbalance's rotating weight (U·g), so the
    ratio grows at low speed. Returns (transmissibility (k,), total floor force amplitude (k,) N)."""
    w = np.asarray(speeds, float)
    if np.any(w <= 0):
        raise ArgumentError("speeds: the transmissibility needs speeds > 0 rad/s (U ω² is 0 at rest)")
    u = unbalance_amount(machine)
    if not u > 0:
        raise ArgumentError("machine: has no unbalance; the floor transmissibility is the floor force over U ω²")
    d = _core.cabinet_response(machine._native, w, forces=True)
    f = orbit_semi_major(d["foot_forces"].sum(axis=1))
    return f / (u * w ** 2), f


# ----------------------------------------------------------------------------- walking
@dataclass(frozen=True)
class Walking:
    """Whether the machine walks: the feet's friction margins over a revolution at each speed.

    At speed ω the floor's reaction on foot j over a revolution is F_j(θ) = F_j,s + Re(F̂_j e^{iθ})
    (static part included), N = F_z its normal load and F_t = (F_x, F_y) its tangential force.

    Attributes
    ----------
    speeds : (k,) rad/s, ascending
    margin : (k, n_feet) N — min over θ of μ·N − |F_t|; the foot slides where it is < 0
    lift_off : (k, n_feet) bool — N ≤ 0 somewhere in the revolution (min N = N_s − |N̂|)
    min_normal : (k, n_feet) N — min over θ of N
    yaw_margin : (k,) N·m — min over θ of the floor's friction torque capacity about the vertical
        through the feet's centre, Σ μ·max(N, 0)·r, minus the magnitude of the yaw moment it must give
    slip_speeds : (n_feet,) rad/s — the lowest speed at which each foot's margin crosses zero
        (linear interpolation between grid speeds; NaN: never in the range)
    lift_off_speeds : (n_feet,) rad/s, likewise for lift-off; yaw_slip_speed : float or None
    walk_speed : float or None — the lowest of all: the machine walks from there (None: never)
    static_normal : (n_feet,) N — the static loads; foot_names : list
    min_margin : (n_feet,) N — each foot's smallest margin over the range, refined between grid
        speeds (golden section around every local minimum of the grid); min_yaw_margin : N·m, likewise
    dynamic_amplitude : (k, n_feet, 3) N — |F̂| per foot and direction (0-peak)
    floor_force : (k,) N — the largest total dynamic floor force over a revolution
    model : str
    """

    __repr__ = short_repr

    machine_name: str
    speeds: np.ndarray
    margin: np.ndarray
    min_normal: np.ndarray
    yaw_margin: np.ndarray
    slip_speeds: np.ndarray
    lift_off_speeds: np.ndarray
    yaw_slip_speed: float | None
    walk_speed: float | None
    static_normal: np.ndarray
    foot_names: list
    dynamic_amplitude: np.ndarray
    floor_force: np.ndarray
    friction_coefficients: np.ndarray
    _points: np.ndarray = None
    min_margin: np.ndarray = None
    min_yaw_margin: float = None
    model: str = MODEL + "; minimum over a revolution: closed form (lift-off, yaw while every foot bears), " \
                         "else 64 phases + golden section"

    @property
    def lift_off(self) -> np.ndarray:
        return self.min_normal <= 0.0

    @property
    def speeds_rpm(self) -> np.ndarray:
        return self.speeds * RPM_PER_RAD_S

    @property
    def walks(self) -> bool:
        return self.walk_speed is not None

    @property
    def verdict(self) -> str:
        """One sentence: whether and where the machine walks, and which limit is reached first."""
        lo, hi = self.speeds_rpm[0], self.speeds_rpm[-1]
        if self.walk_speed is None:
            j = int(np.argmin(self.margin.min(axis=0)))
            k = int(np.argmin(self.margin[:, j]))
            return (f"does not walk between {lo:.0f} and {hi:.0f} rpm: the smallest foot margin is "
                    f"{self.margin[k, j]:.1f} N ({self.foot_names[j]} at {self.speeds_rpm[k]:.0f} rpm), the smallest "
                    f"yaw margin {self.yaw_margin.min():.2f} N·m")
        what = []
        ws = self.walk_speed
        for j, n in enumerate(self.foot_names):
            if np.isfinite(self.slip_speeds[j]) and abs(self.slip_speeds[j] - ws) <= 1e-9 * max(ws, 1.0):
                what.append(f"{n} slides")
            if np.isfinite(self.lift_off_speeds[j]) and abs(self.lift_off_speeds[j] - ws) <= 1e-9 * max(ws, 1.0):
                what.append(f"{n} lifts off")
        if self.yaw_slip_speed is not None and abs(self.yaw_slip_speed - ws) <= 1e-9 * max(ws, 1.0):
            what.append("the cabinet turns (yaw slip)")
        return f"walks from {ws * RPM_PER_RAD_S:.0f} rpm ({ws:.2f} rad/s): " + ", ".join(what)

    def table(self) -> str:
        lines = [f"walking check, {len(self.speeds)} speeds {self.speeds_rpm[0]:.0f}–{self.speeds_rpm[-1]:.0f} rpm "
                 f"({self.model})",
                 "foot            static N [N]   μ    min margin [N] (near rpm)  slides at [rpm]  lifts at [rpm]"]
        for j, n in enumerate(self.foot_names):
            k = int(np.argmin(self.margin[:, j]))
            # the minimum refined between grid speeds (a resonance narrower than the grid hides from it)
            low = self.margin[k, j] if self.min_margin is None else min(float(self.min_margin[j]), float(self.margin[k, j]))
            sl = self.slip_speeds[j] * RPM_PER_RAD_S
            lf = self.lift_off_speeds[j] * RPM_PER_RAD_S
            lines.append(f"{n:<15} {self.static_normal[j]:12.1f} {self.friction_coefficients[j]:5.2f} "
                         f"{low:14.1f} ({self.speeds_rpm[k]:6.0f})   "
                         f"{'never' if not np.isfinite(sl) else f'{sl:.0f}':>14}  {'never' if not np.isfinite(lf) else f'{lf:.0f}':>13}")
        k = int(np.argmin(self.yaw_margin))
        ys = self.yaw_slip_speed
        lines.append(f"yaw: min margin {self.yaw_margin[k]:.2f} N·m at {self.speeds_rpm[k]:.0f} rpm; "
                     f"turns at {'never' if ys is None else f'{ys * RPM_PER_RAD_S:.0f} rpm'}")
        lines.append("verdict: " + self.verdict)
        return "\n".join(lines)

    def to_dict(self) -> dict:
        nan = lambda v: None if v is None or not np.isfinite(v) else float(v)  # noqa: E731
        return {
            "model": self.model, "speeds_rad_s": self.speeds.tolist(), "foot_names": list(self.foot_names),
            "margin_n": self.margin.tolist(), "min_normal_n": self.min_normal.tolist(),
            "lift_off": self.lift_off.tolist(), "yaw_margin_nm": self.yaw_margin.tolist(),
            "slip_speeds_rad_s": [nan(v) for v in self.slip_speeds],
            "lift_off_speeds_rad_s": [nan(v) for v in self.lift_off_speeds],
            "yaw_slip_speed_rad_s": nan(self.yaw_slip_speed), "walk_speed_rad_s": nan(self.walk_speed),
            "static_normal_n": self.static_normal.tolist(), "verdict": self.verdict,
        }

    def plot(self):
        """Foot loads against speed: static load and dynamic amplitude per foot (normal and
        tangential), the total floor force, and the margins with the verdict. Returns a Figure."""
        from .plotting import COLORS, new_figure, title

        fig, axes = new_figure(3, 1, width=8.0, height=9.0, squeeze=False)
        x = self.speeds_rpm
        a0, a1, a2 = axes[0, 0], axes[1, 0], axes[2, 0]
        for j, n in enumerate(self.foot_names):
            c = COLORS[j % len(COLORS)]
            a0.axhline(self.static_normal[j], color=c, ls=":", lw=1.0)
            a0.plot(x, np.abs(self.dynamic_amplitude[:, j, 2]), color=c, lw=1.5, label=f"{n}: |N̂| (static dotted)")
            a0.plot(x, np.hypot(np.abs(self.dynamic_amplitude[:, j, 0]), np.abs(self.dynamic_amplitude[:, j, 1])),
                    color=c, lw=1.0, ls="--")
            a2.plot(x, self.margin[:, j], color=c, lw=1.5, label=f"{n}: μN − |F_t| min over a revolution")
        a0.set_ylabel("foot load [N]")
        a0.set_title("static normal load (dotted), dynamic normal (solid) and tangential (dashed) amplitude", fontsize=9)
        a0.legend(fontsize=7)
        a1.plot(x, self.floor_force, color=COLORS[0], lw=1.5)
        a1.set_ylabel("total floor force [N]")
        a1.set_title("largest total dynamic floor force over a revolution", fontsize=9)
        a2.axhline(0.0, color="k", lw=0.8)
        a2.set_ylabel("foot margin [N]")
        ax2 = a2.twinx()
        ax2.plot(x, self.yaw_margin, color="#566573", lw=1.0, ls="-.", label="yaw margin [N·m]")
        ax2.set_ylabel("yaw margin [N·m]")
        if self.walk_speed is not None:
            a2.axvline(self.walk_speed * RPM_PER_RAD_S, color="#c0392b", lw=1.2)
        a2.set_title(self.verdict, fontsize=8)
        a2.legend(fontsize=7, loc="lower left")
        ax2.legend(fontsize=7, loc="lower right")
        for a in (a0, a1, a2):
            a.set_xlabel("drum speed [rpm]")
        title(fig, self.machine_name, "Walking: foot loads and friction margins")
        return fig


def walking(machine, speeds=None) -> Walking:
    """Walking margins of a machine with a cabinet at ascending ``speeds`` (rad/s; default 400
    speeds over ``[operation] speed_rpm``). Needs gravity (the normal loads are the weight)."""
    from .harmonic import as_speeds

    if not has_cabinet(machine):
        raise ArgumentError("machine: has no [cabinet]; walking needs the cabinet and its [[foot]] entries")
    if speeds is None:
        lo, hi = machine.speed_range
        speeds = np.linspace(lo, hi, 400)
    w = as_speeds(speeds)
    d = _core.cabinet_walking(machine._native, w)
    r = _core.cabinet_response(machine._native, w, forces=True)
    ff = r["foot_forces"]
    ys, ws = d["yaw_slip_speed"], d["walk_speed"]
    feet = machine.to_dict()["foot"]
    mus = np.array([f["friction_coefficient"] for f in feet], float)
    pts = np.array([f["point"] for f in feet], float)
    return Walking(machine.name, d["speeds"], d["margin"], d["min_normal"], d["yaw_margin"], d["slip_speeds"],
                   d["lift_off_speeds"], None if ys is None else float(ys), None if ws is None else float(ws),
                   d["static_normal"], foot_names(machine), np.abs(ff), orbit_semi_major(ff.sum(axis=1)), mus, pts,
                   d["min_margin"], float(d["min_yaw_margin"]))


# ----------------------------------------------------------------------------- sweeps
def sweep_evaluate(machine, paths, speeds, output, point, mode, at, *, grid=None, rows=None, samples=None, **_):
    """The sweep/Monte Carlo engine for machines with a cabinet: each variant built from the
    scenario (``with_changes``) and solved in the 12-coordinate model; the same reductions as the
    6-coordinate engine (``max``: the largest 0-peak amplitude per direction on the speed grid and
    its speed; ``at``: the amplitude at one speed; ``full``: every complex amplitude)."""
    if grid is not None:
        rows = [list(c) for c in itertools.product(*grid)]
    elif samples is not None:
        rows = np.asarray(samples).tolist()
    ws = np.array([at], float) if mode == "at" else np.asarray(speeds, float)
    probe = None if output == "q" else machine.probes[output]
    if point is not None:
        probe = np.asarray(point, float)
    vals, ats, full = [], [], []
    for i, row in enumerate(rows):
        try:
            m2 = machine.with_changes(dict(zip(paths, row)))
        except TubdrumError as e:
            raise type(e)(f"variant {i} ({dict(zip(paths, row))}): {e}") from None
        q = _core.cabinet_response(m2._native, ws, forces=False)["q"]
        c = q if probe is None else m2.linear_point_motion(q, probe)
        if mode == "full":
            full.append(c)
            continue
        a = np.abs(c)
        k = np.argmax(a, axis=0)
        vals.append(a[k, np.arange(a.shape[1])])
        ats.append(ws[k])
    if mode == "full":
        return {"full": np.asarray(full)}
    return {"values": np.asarray(vals), "at_speed": np.asarray(ats)}


# ----------------------------------------------------------------------------- walking objective
def friction_utilisation(wk: Walking) -> float:
    """The share of the feet's friction capacity that the vibration uses, the worst over the feet
    and the yaw: max over j of (μ_j N_j,s − m_j)/(μ_j N_j,s), and (C_s − m_yaw)/C_s, with m the
    smallest margins over the speed range refined between grid speeds (``min_margin``,
    ``min_yaw_margin``) and C_s = Σ μ N_s r the static yaw capacity. Below 1 nothing slides (for feet
    without a static tangential load); above 1 it grows with how far the worst margin goes negative,
    so an optimiser can tell a machine that walks a little from one that walks a lot."""
    cap = wk.friction_coefficients * wk.static_normal
    feet = float(np.max((cap - wk.min_margin) / cap))
    pts = wk._points
    arm = pts[:, :2] - pts[:, :2].mean(axis=0)
    c_s = float(np.sum(cap * np.linalg.norm(arm, axis=1)))
    yaw = (c_s - wk.min_yaw_margin) / c_s if c_s > 0 else 0.0
    return max(feet, yaw)


@dataclass(frozen=True)
class WalkingOptimization:
    """Outcome of :func:`optimize_walking`: the layout that keeps the feet furthest from sliding.

    ``before``/``after``: ``friction_utilisation`` (see :func:`friction_utilisation`),
    ``min_margin_n`` (the smallest foot margin over the speeds), ``min_yaw_margin_nm`` and
    ``walk_speed_rpm`` (None: it does not walk), recomputed on a grid four times finer."""

    __repr__ = short_repr

    machine: object
    start: object
    x: dict
    x0: dict
    bounds: dict
    before: dict
    after: dict
    evaluations: int
    seconds: float
    objective: str = "walking_margin"

    def summary(self) -> str:
        L = [f"Walking optimisation: {self.start.name}", "  objective: the feet's friction utilisation by the vibration "
             "(worst foot or yaw over the speed range; >= 1 walks)", "  variables (start -> optimum, bounds):"]
        for k, v in self.x.items():
            lo, hi = self.bounds[k]
            s0 = "?" if self.x0[k] is None else f"{self.x0[k]:.5g}"
            L.append(f"    {k}: {s0} -> {v:.5g}  [{lo:g}, {hi:g}]")
        for key in ("friction_utilisation", "min_margin_n", "min_yaw_margin_nm", "walk_speed_rpm"):
            b, a = self.before[key], self.after[key]
            fmt_ = lambda v: "never" if v is None else f"{v:.4g}"  # noqa: E731
            L.append(f"    {key}: {fmt_(b)} -> {fmt_(a)}")
        L.append(f"  cost: {self.evaluations} machines, {self.seconds:.1f} s")
        return "\n".join(L)

    def to_json(self) -> dict:
        return {"machine": self.start.name, "objective": self.objective, "x": self.x, "x0": self.x0,
                "bounds": {k: list(v) for k, v in self.bounds.items()}, "before": self.before, "after": self.after,
                "evaluations": self.evaluations, "seconds": self.seconds,
                "optimised_scenario": self.machine.to_dict()}

    def plot(self):
        """Before/after: the smallest foot margin over the feet and the yaw margin against speed."""
        from .plotting import COLORS, new_figure, title

        fig, (a1, a2) = new_figure(1, 2, width=11.0, height=4.2)
        for m, label, col, ls in ((self.start, "before", COLORS[6], "--"), (self.machine, "after", COLORS[0], "-")):
            wk = walking(m)
            a1.plot(wk.speeds_rpm, wk.margin.min(axis=1), color=col, ls=ls, lw=1.6, label=label)
            a2.plot(wk.speeds_rpm, wk.yaw_margin, color=col, ls=ls, lw=1.6, label=label)
        for a, lab in ((a1, "smallest foot margin μN − |F_t| [N]"), (a2, "yaw margin [N·m]")):
            a.axhline(0.0, color="k", lw=0.8)
            a.set_xlabel("drum speed [rpm]")
            a.set_ylabel(lab)
            a.legend(fontsize=9)
        title(fig, self.start.name, "Walking optimisation: friction utilisation "
                                    f"{self.before['friction_utilisation']:.3f} -> {self.after['friction_utilisation']:.3f}")
        return fig


def _walking_figures(machine, speeds) -> dict:
    wk = walking(machine, speeds)
    return {"friction_utilisation": friction_utilisation(wk), "min_margin_n": float(wk.min_margin.min()),
            "min_yaw_margin_nm": float(wk.min_yaw_margin),
            "walk_speed_rpm": None if wk.walk_speed is None else wk.walk_speed * RPM_PER_RAD_S}


def optimize_walking(machine, vary, *, speeds=None, seed: int = 0, maxiter: int = 20, popsize: int = 8,
                     tol: float = 1e-3, polish: bool = True, polish_maxfev: int = 100) -> WalkingOptimization:
    """Chooses scenario values within bounds (``vary``: {path: (lo, hi)}, e.g. the feet's
    positions or the cabinet's mass) to minimise :func:`friction_utilisation` of a machine with a
    cabinet: SciPy's differential evolution, then a bounded Powell polish. Each candidate is built
    from the scenario (a candidate the scenario's rules refuse, such as a centre of mass outside the
    feet, scores 1e6) and checked over ``speeds`` (default 200 over ``[operation] speed_rpm``)."""
    import time

    from scipy.optimize import differential_evolution, minimize

    from .errors import ScenarioError

    if not has_cabinet(machine):
        raise ArgumentError("machine: has no [cabinet]; the walking objective needs the cabinet and its feet")
    if not isinstance(vary, dict) or not vary:
        raise ArgumentError("vary: expected a non-empty dict {path: (lo, hi)}")
    names, bounds = [], []
    for k, b in vary.items():
        try:
            lo, hi = float(b[0]), float(b[1])
        except (TypeError, ValueError, IndexError):
            raise ArgumentError(f"vary[{k!r}]: expected bounds (lo, hi), got {b!r}") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ArgumentError(f"vary[{k!r}]: need finite lo < hi, got ({lo}, {hi})")
        for v in (lo, hi):
            try:
                machine.with_changes({k: v})
            except ScenarioError as e:
                raise ScenarioError(f"vary[{k!r}] = {v:g}: {e}") from None
        names.append(k)
        bounds.append((lo, hi))
    if speeds is None:
        lo_s, hi_s = machine.speed_range
        speeds = np.linspace(max(lo_s, hi_s / 200.0), hi_s, 200)
    speeds = np.asarray(speeds, float)
    verify = np.linspace(speeds[0], speeds[-1], 4 * speeds.size - 3)
    t0 = time.perf_counter()
    before = _walking_figures(machine, verify)
    count = [0]

    def f(x) -> float:
        count[0] += 1
        try:
            m = machine.with_changes(dict(zip(names, (float(v) for v in x))))
            return friction_utilisation(walking(m, speeds))
        except TubdrumError:
            return 1e6

    d0 = machine.to_dict()
    x0 = []
    for k in names:
        try:
            from .optimize import _get

            x0.append(_get(d0, k))
        except (KeyError, IndexError, TypeError, ArgumentError):
            x0.append(None)
    start = np.array([v if (v is not None and lo <= v <= hi) else 0.5 * (lo + hi) for v, (lo, hi) in zip(x0, bounds)])
    res = differential_evolution(f, bounds, seed=seed, maxiter=maxiter, popsize=popsize, tol=tol, polish=False, x0=start)
    xb, fb = np.asarray(res.x), float(res.fun)
    if polish:
        pr = minimize(f, xb, method="Powell", bounds=bounds, options={"maxfev": polish_maxfev, "xtol": 1e-4})
        if pr.fun < fb:
            xb = np.clip(np.asarray(pr.x), [b[0] for b in bounds], [b[1] for b in bounds])
    best = machine.with_changes(dict(zip(names, (float(v) for v in xb))))
    after = _walking_figures(best, verify)
    return WalkingOptimization(best, machine, dict(zip(names, map(float, xb))), dict(zip(names, x0)),
                               dict(zip(names, bounds)), before, after, count[0], time.perf_counter() - t0)


# ----------------------------------------------------------------------------- the feet in time
@dataclass(frozen=True)
class CabinetTransient:
    """A time history of a machine on its feet (:func:`simulate`).

    Attributes
    ----------
    t : (k,) s. q, qdot : (k, 12) — the tub's six (absolute), then the cabinet's, about the static
        pose (m, rad). speed : (k,) rad/s, the drum's.
    foot_forces : (k, n_feet, 3) N — the floor's reaction on each foot, world axes, static part
        included (its z component is the normal load N; 0 while the foot is lifted).
    slide : (k, n_feet, 2) m — each foot's slide on the floor (world x, y): the cabinet's drift.
    first_slip_time, first_lift_time : (n_feet,) s — when each foot first slipped / lifted (NaN: never);
    first_slip_speed, first_lift_speed : (n_feet,) rad/s — the drum speed then.
    walk_time, walk_speed : the first of these over all feet (None: the machine did not walk).
    model : str — "12 coordinates (tub + cabinet, linear), feet as unilateral contacts with Coulomb
        friction", or the linear model with the feet as springs.
    """

    __repr__ = short_repr

    machine_name: str
    t: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    speed: np.ndarray
    foot_forces: np.ndarray
    slide: np.ndarray
    first_slip_time: np.ndarray
    first_lift_time: np.ndarray
    first_slip_speed: np.ndarray
    first_lift_speed: np.ndarray
    foot_names: list
    step: float
    steps: int
    model: str
    _machine: object = None

    @property
    def walk_time(self) -> float | None:
        t = np.concatenate([self.first_slip_time, self.first_lift_time])
        return None if not np.isfinite(t).any() else float(np.nanmin(t))

    @property
    def walk_speed(self) -> float | None:
        w = np.concatenate([self.first_slip_speed, self.first_lift_speed])
        return None if not np.isfinite(w).any() else float(np.nanmin(w))

    def at(self, point) -> np.ndarray:
        """Absolute displacement (k, 3) of a tub point (probe name or [x, y, z], m)."""
        return self.q @ point_map(self._machine, point).T

    def summary(self) -> str:
        lines = [f"{self.machine_name}: {len(self.t)} samples to {self.t[-1]:.2f} s, step {self.step:.3g} s ({self.model})"]
        for j, n in enumerate(self.foot_names):
            sl, lf = self.first_slip_speed[j], self.first_lift_speed[j]
            drift = float(np.hypot(*self.slide[-1, j]))
            lines.append(f"  {n:<15} N {self.foot_forces[:, j, 2].min():8.1f}…{self.foot_forces[:, j, 2].max():8.1f} N; "
                         f"slides {'never' if not np.isfinite(sl) else f'from {sl * RPM_PER_RAD_S:.1f} rpm'}; "
                         f"lifts {'never' if not np.isfinite(lf) else f'from {lf * RPM_PER_RAD_S:.1f} rpm'}; drift {drift * 1e3:.2f} mm")
        ws = self.walk_speed
        lines.append("walks from " + (f"{ws * RPM_PER_RAD_S:.1f} rpm" if ws is not None else "nowhere in this run"))
        return "\n".join(lines)


def default_step(machine, top_speed: float) -> float:
    """A fixed step resolving the highest undamped natural frequency (40 steps per period) and the
    drum's revolution at the top speed (64 steps), s."""
    f = float(np.max(undamped_modes(machine).frequencies_hz))
    periods = [1.0 / f / 40.0] if f > 0 else []
    if top_speed > 0:
        periods.append(2.0 * np.pi / top_speed / 64.0)
    return min(periods) if periods else 1e-3


def simulate(machine, profile, t_end: float, step: float | None = None, *, contacts: bool = True,
             start: str = "rest", q0=None, qdot0=None, max_samples: int = 20000) -> CabinetTransient:
    """The machine on its feet in time along ``profile`` (a :class:`tubdrum.Profile`) to ``t_end`` (s).

    ``contacts=True`` (the default) makes the feet unilateral contacts with Coulomb friction on the
    floor (the tub and cabinet stay the 12-coordinate linear structure); ``False`` keeps them linear
    springs. ``start``: "rest" (at the static pose) or "steady" (the
    linear steady state at the profile's initial speed, so a run at constant speed shows at once whether
    that state holds on the feet, and a slow run-up starts without a start-up transient).
    ``q0``, ``qdot0``: 12 numbers each about the static pose (with ``start="rest"``). ``step`` (s):
    default :func:`default_step`. At most ``max_samples`` samples are kept.
    """
    from .transient import Profile

    if not isinstance(profile, Profile):
        raise ArgumentError(f"profile: expected a tubdrum.Profile, got {type(profile).__name__}")
    if start not in ("rest", "steady"):
        raise ArgumentError(f"start: expected \"rest\" or \"steady\", got {start!r}")
    try:
        t_end = float(t_end)
    except (TypeError, ValueError):
        raise ArgumentError(f"t_end: expected a time in s, got {t_end!r}") from None
    if not (np.isfinite(t_end) and t_end > 0):
        raise ArgumentError(f"t_end: must be a finite time > 0, s (got {t_end!r})")
    h = default_step(machine, float(profile.max_speed)) if step is None else float(step)
    if not (np.isfinite(h) and h > 0):
        raise ArgumentError(f"step: must be a finite time > 0, s (got {step!r})")
    n = int(np.ceil(t_end / h))
    h = t_end / n  # the last step lands on t_end
    every = max(1, n // max(1, int(max_samples)))
    def twelve(name, v):
        if v is None:
            return None
        try:
            a = np.asarray(v, dtype=float).ravel()
        except (TypeError, ValueError):
            raise ArgumentError(f"{name}: expected 12 numbers (the tub's six, then the cabinet's), got {v!r}") from None
        if a.size != 12 or not np.all(np.isfinite(a)):
            raise ArgumentError(f"{name}: expected 12 finite numbers (the tub's six, then the cabinet's), got {a.size}")
        return [float(x) for x in a]

    q0, qd0 = twelve("q0", q0), twelve("qdot0", qdot0)
    if start == "steady" and (q0 is not None or qd0 is not None):
        raise ArgumentError("start: \"steady\" sets the initial state itself; give q0/qdot0 with start=\"rest\"")
    if start == "steady":
        w = float(profile.speed(np.array([0.0]))[0])
        x = unbalance_response(machine, np.array([w])).q[0]
        q0, qd0 = [float(v) for v in x.real], [float(v) for v in (1j * w * x).real]
    d = _core.cabinet_simulate(machine._native, profile.kind, profile._points, t_end, h, every, q0, qd0, bool(contacts))
    t = np.asarray(d["t"])
    speed = np.asarray(profile.speed(t))

    def times(v):
        return np.array([np.nan if x is None else float(x) for x in v])

    ts, tl = times(d["first_slip"]), times(d["first_lift"])
    at_speed = lambda tt: np.where(np.isfinite(tt), profile.speed(np.nan_to_num(tt)), np.nan)  # noqa: E731
    return CabinetTransient(machine_name=machine.name, t=t, q=np.asarray(d["q"]), qdot=np.asarray(d["qdot"]), speed=speed,
                            foot_forces=np.asarray(d["foot_forces"]), slide=np.asarray(d["slide"]),
                            first_slip_time=ts, first_lift_time=tl, first_slip_speed=at_speed(ts),
                            first_lift_speed=at_speed(tl), foot_names=foot_names(machine), step=float(d["step"]),
                            steps=int(d["steps"]), model=str(d["model"]), _machine=machine)

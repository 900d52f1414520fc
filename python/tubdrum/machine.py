"""The :class:`Machine`: a validated tub–drum machine and the entry point of every analysis.

The heavy lifting is in Rust (``tubdrum._core``); this class only converts arguments and wraps
the returned arrays into results objects. All quantities are SI: rad/s, m, rad, N, kg.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from importlib import resources
from typing import Any, Mapping

import numpy as np

from . import _core
from .audit import DEFAULT_LIMITS as _LIMITS
from .errors import ArgumentError, ScenarioError
from .units import check_speeds


@dataclass(frozen=True)
class Matrices:
    """System matrices of M q̈ + (G + D) q̇ + A q = Q at one speed (SI units, (6, 6) float64; (12, 12)
    with a cabinet: the tub's six coordinates, then the cabinet's, :mod:`tubdrum.cabinet`).

    ``A`` includes ``accel * K_ω̇`` when an acceleration was given. With gravity or a spring
    preload every matrix is the linearisation about the static equilibrium, and ``A_geometric`` is
    the part of ``A`` proportional to forces (the tensions' pendulum terms, the weights acting on
    the turned tub); it is zero in the paper's model.
    """

    M: np.ndarray
    G: np.ndarray
    D: np.ndarray
    A: np.ndarray
    A_geometric: np.ndarray = None

    def __repr__(self) -> str:
        from .fmt import short_repr

        return short_repr(self)


@dataclass(frozen=True)
class StaticEquilibrium:
    """The tub's rest position under its weight and the spring preloads (exact geometry).

    Attributes
    ----------
    q : (6,) float — q_s from the drawn configuration: x, y, z in m, α, β, γ in rad (finite
        Cardan angles, R = Rx(α)·Ry(β)·Rz(γ)); (12,) with a cabinet: the tub's six (absolute), then
        the cabinet's sag on its feet about its centre
    sag : float, m — z of the tub's centre of mass, negative when the tub sinks
    tensions : (n_springs,) float, N — each spring's tension at q_s (NaN for a ``components``
        element, which has no axis)
    weight_shares : (n_springs + n_dampers,) float — each element's vertical force on the tub as
        a fraction of the machine's weight (dampers carry none at rest; NaN without gravity); with a
        cabinet (n_springs + n_dampers + n_feet,): the elements' shares of the tub's and drum's
        weight, then each foot's share of the whole machine's
    foot_forces : (n_feet, 3) float, N — with a cabinet: the floor's static reaction on each foot
        (world axes), shared by the foot stiffnesses; None without
    spring_forces : (n_springs, 3) float, N — each spring's force on the tub, world axes
    A_geometric : (6, 6) float — the part of the linearised A due to gravity and tension
    model : str — which model produced it (the exact potential, minimised by load continuation)
    """

    q: np.ndarray
    sag: float
    tensions: np.ndarray
    weight_shares: np.ndarray
    spring_forces: np.ndarray
    A_geometric: np.ndarray
    model: str = "exact potential (large-motion model), stable minimum by load continuation"
    foot_forces: np.ndarray = None  # (n_feet, 3) N with a cabinet: the floor's static reaction on each foot

    def __repr__(self) -> str:
        t = ", ".join(f"{v:.1f}" for v in self.tensions if np.isfinite(v))
        return f"<StaticEquilibrium sag={self.sag * 1e3:.2f} mm, tensions [{t}] N>"


class Machine:
    """A validated machine. Build it with :func:`load`, :meth:`from_dict` or :func:`reference_machine`.

    Examples
    --------
    >>> import tubdrum
    >>> m = tubdrum.reference_machine()
    >>> m.matrices().M.shape
    (6, 6)
    """

    __slots__ = ("_native", "_info", "_cache")

    def __init__(self, native: "_core.Machine"):
        self._native = native
        self._info = native.info()
        self._cache = {}  # derived facts of this immutable machine (tubdrum.diagnostics)

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Machine":
        """Builds a machine from nested dicts in the scenario schema (raises :class:`ScenarioError`)."""
        if not isinstance(d, Mapping):
            raise ScenarioError(f"expected a dict (the scenario's top-level table), got {type(d).__name__}")
        return cls(_core.Machine.from_dict(dict(d)))

    @classmethod
    def from_toml(cls, text: str) -> "Machine":
        """Builds a machine from TOML text."""
        if not isinstance(text, str):
            raise ScenarioError(f"expected TOML text (str), got {type(text).__name__}")
        if len(text) > MAX_SCENARIO_BYTES:
            raise _too_large("TOML text", f"the text ({len(text)} characters)")
        return cls(_core.Machine.from_toml(text))

    def __reduce__(self):
        # Pickled as its scenario (the native machine is frozen and not picklable): what ships a
        # machine to Dask workers; from_toml(to_toml()) is the same machine, bit for bit.
        return (Machine.from_toml, (self.to_toml(),))

    def to_dict(self) -> dict:
        """The scenario as nested dicts; ``Machine.from_dict(m.to_dict())`` is the same machine."""
        return self._native.to_dict()

    def to_toml(self) -> str:
        """The scenario as TOML text; ``Machine.from_toml(m.to_toml())`` is the same machine."""
        return self._native.to_toml()

    def with_changes(self, changes: Mapping[str, Any]) -> "Machine":
        """A modified copy. Keys are paths such as ``"drum.center"``, ``"spring[0].rotation_deg"``,
        ``"spring[*].stiffness"`` (every entry alike), ``"tub.inertia"``.

        Examples
        --------
        >>> m = reference_machine().with_changes({"drum.center": 0.09})
        >>> m.to_dict()["drum"]["center"]
        0.09
        """
        if not isinstance(changes, Mapping):
            raise ArgumentError(f"changes: expected a dict of path -> value, got {type(changes).__name__}")
        items = []
        for k, v in changes.items():
            if not isinstance(k, str):
                raise ArgumentError(f"changes: paths must be strings, got {k!r}")
            items.append((k, v.tolist() if isinstance(v, np.ndarray) else v))
        return Machine(self._native.with_changes(items))

    # ----------------------------------------------------------------- description
    @property
    def name(self) -> str:
        """The scenario's ``name`` (or ``"unnamed machine"``)."""
        return self._info["name"] or "unnamed machine"

    @property
    def probes(self) -> dict[str, np.ndarray]:
        """Probe name -> point (3,), m."""
        return {n: np.array(p, dtype=float) for n, p in self._info["probes"]}

    @property
    def support_names(self) -> list[str]:
        """Names of the support elements in result order: springs first, then dampers."""
        return list(self._info["spring_names"]) + list(self._info["damper_names"])

    @property
    def damper_friction(self) -> list:
        """Each damper's friction slider, file order: ``(F_f N, k_m N/m or None)``, or ``None`` for a
        viscous damper (``k_m`` None: rigidly mounted)."""
        return [None if f is None else (float(f[0]), None if f[1] is None else float(f[1]))
                for f in self._info["damper_friction"]]

    @property
    def has_friction(self) -> bool:
        """True when any damper has a friction slider (``friction``)."""
        return any(f is not None for f in self._info["damper_friction"])

    @property
    def stop_names(self) -> list[str]:
        """Names of the ``[[stop]]`` entries, file order (``stop[i]`` when unnamed)."""
        return [s[0] for s in self._info["stops"]]

    @property
    def stops(self) -> list[dict]:
        """The end stops: name, attach (3,) m, clearance m, direction (unit (3,), or None for
        radial), stiffness N/m, damping N s/m."""
        return [{"name": n, "attach": np.array(a, dtype=float), "clearance": float(c),
                 "direction": None if d is None else np.array(d, dtype=float),
                 "stiffness": float(k), "damping": float(h)} for n, a, c, d, k, h in self._info["stops"]]

    @property
    def n_springs(self) -> int:
        """Number of ``[[spring]]`` entries."""
        return len(self._info["spring_names"])

    @property
    def speed_range(self) -> tuple[float, float]:
        """``[operation] speed_rpm`` in rad/s."""
        lo, hi = self._info["speed_rpm"]
        return (lo * np.pi / 30.0, hi * np.pi / 30.0)

    @property
    def speed_range_rpm(self) -> tuple[float, float]:
        """``[operation] speed_rpm``, rpm."""
        lo, hi = self._info["speed_rpm"]
        return (float(lo), float(hi))

    @property
    def total_mass(self) -> float:
        """m₁ + m₂, kg."""
        return float(self._info["total_mass"])

    @property
    def center_of_mass(self) -> np.ndarray:
        """System centre of mass m₂·d/(m₁+m₂), m (tub axes, origin at the tub's centre of mass)."""
        return np.array(self._info["center_of_mass"])

    @property
    def uses_paper_projection(self) -> bool:
        """True when any element uses the paper's projections (results say so)."""
        return bool(self._info["paper_projection"])

    def point(self, point) -> np.ndarray:
        """Resolves a probe name or an [x, y, z] point (m) to a (3,) array."""
        if isinstance(point, str):
            probes = self.probes
            if point not in probes:
                raise ArgumentError(f"point: no probe named {point!r}; the machine's probes are {sorted(probes)}")
            return probes[point]
        try:
            p = np.asarray(point, dtype=float)
        except (TypeError, ValueError):
            raise ArgumentError(f"point: expected a probe name or [x, y, z] in m, got {point!r}") from None
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ArgumentError(f"point: expected a probe name or [x, y, z] in m (finite), got {point!r}")
        if np.max(np.abs(p)) > MAX_LENGTH:  # the scenario's bound on every length
            raise ArgumentError(f"point: coordinates must be at most {MAX_LENGTH:g} m in magnitude, got {p.tolist()}")
        return p

    def __repr__(self) -> str:
        return f"<tubdrum.Machine {self.name!r}: {self.total_mass:.1f} kg, {len(self.support_names)} supports>"

    # ----------------------------------------------------------------- matrices
    def matrices(self, speed: float = 0.0, accel: float = 0.0, friction: str | None = None) -> Matrices:
        """M, G(ω), D and A + ω̇·K_ω̇ at ``speed`` (rad/s) and ``accel`` (rad/s²); ``friction``:
        the friction dampers "stuck" or "slipping" (default), see :meth:`with_friction_state`;
        (12, 12) with a cabinet (:mod:`tubdrum.cabinet`)."""
        m, state = self._friction_view(friction)
        if m.has_cabinet:
            from . import cabinet

            mat = cabinet.matrices(m, check_speeds(_scalar("speed", speed), "speed"), _scalar("accel", accel))
            return _tag(mat, state)
        return _tag(m.tub_matrices(speed, accel), state)

    def tub_matrices(self, speed: float = 0.0, accel: float = 0.0) -> Matrices:
        """The tub's own (6, 6) matrices, its elements' world ends held fixed (with a cabinet: the
        cabinet held in its drawn pose)."""
        d = self._native.matrices(check_speeds(_scalar("speed", speed), "speed"), _scalar("accel", accel))
        return _tag(Matrices(M=d["M"], G=d["G"], D=d["D"], A=d["A"], A_geometric=d["A_geometric"]), self.friction_state)

    # ----------------------------------------------------------------- friction dampers
    @property
    def friction_state(self) -> str | None:
        """How the linear analyses of this machine take its friction dampers: "slipping" (the
        default: slider absent, dashpot kept), "stuck" (the mount's k_m in place of the slider), or
        None for a machine without friction dampers."""
        if not self.has_friction:
            return None
        return self._cache.get("friction_state", "slipping")

    def with_friction_state(self, state: str) -> "Machine":
        """The same machine with its friction dampers taken ``state`` by every linear analysis
        (matrices, modes, Campbell, audit, linear response): "stuck" (each slider replaced by its
        mount's stiffness k_m along the damper's axis; an error names ``damper[i].mount_stiffness``
        for a rigidly mounted slider) or "slipping" (slider absent, dashpot kept)."""
        if not isinstance(state, str) or state not in FRICTION_STATES:
            raise ArgumentError(f"friction: unknown friction state {state!r}; allowed: \"stuck\" (k_m in place of "
                                f"the slider) or \"slipping\" (slider absent, dashpot kept)")
        m = Machine(_core.with_friction_state(self._native, state))
        m._cache["friction_state"] = state
        return m

    def _friction_view(self, friction):
        """(the machine to analyse, the friction state its results name) for ``friction=``."""
        if friction is None:
            return self, self.friction_state
        m = self.with_friction_state(friction)
        return m, (friction if self.has_friction else None)

    @property
    def gravity(self) -> float:
        """g, m/s² (``[environment] gravity``; 0 is the paper's model without gravity)."""
        return float(self._info["gravity"])

    @property
    def has_cabinet(self) -> bool:
        """True when the scenario has a ``[cabinet]`` on ``[[foot]]`` entries: the linear analyses
        then have 12 coordinates (:mod:`tubdrum.cabinet`)."""
        return bool(self._info.get("cabinet", False))

    @property
    def foot_names(self) -> list[str]:
        """Names of the ``[[foot]]`` entries in result order (empty without a cabinet)."""
        return list(self._info.get("foot_names", []))

    @property
    def drum_polar_inertia(self) -> float:
        """J_p, kg·m²: the drum's polar moment of inertia about its spin axis."""
        return float(self._info["drum_polar_inertia"])

    def linear_point_motion(self, q, point) -> np.ndarray:
        """The linear model's motion (k, 3) of a tub point from the coordinates q (k, 6) (complex
        amplitudes, displacements or velocities; a cabinet's six further columns are ignored):
        T(r)·q = u + ψ × r, or about a static equilibrium ∂p/∂q there (the core's point map).
        The one place every linear result's ``.at`` goes through."""
        r = self.point(point)
        q = np.asarray(q)
        if self.has_static_load:
            return q[:, :6] @ np.asarray(self._native.point_map([float(v) for v in r])).T
        # u + ψ × r written out with the operations of numpy.cross (r in q's dtype), each into the
        # result or one scratch column: fresh temporaries of a run-up's 20001 samples cost more in
        # first-touch page faults than the arithmetic (1.2 → 0.3 ms)
        dtype = np.result_type(q.dtype, np.float64)
        rx, ry, rz = np.asarray(r, dtype=dtype)
        out = np.empty((q.shape[0], 3), dtype=dtype)
        tmp = np.empty(q.shape[0], dtype=dtype)
        for c, (p, s1, p2, s2) in enumerate(((4, rz, 5, ry), (5, rx, 3, rz), (3, ry, 4, rx))):
            col = out[:, c]
            np.multiply(q[:, p], s1, out=col)
            np.multiply(q[:, p2], s2, out=tmp)
            np.subtract(col, tmp, out=col)
            np.add(q[:, c], col, out=col)
        return out

    @property
    def has_static_load(self) -> bool:
        """True when gravity or a spring preload is modelled: the linear analyses then linearise
        about :meth:`static_equilibrium` instead of the drawn configuration."""
        return bool(self._info["static_load"])

    def static_equilibrium(self) -> StaticEquilibrium:
        """The stable static equilibrium under gravity and preloads (exact element geometry).

        Without gravity and preload the drawn configuration is the equilibrium (q = 0) and the
        tensions are zero.

        Examples
        --------
        >>> import tubdrum
        >>> m = tubdrum.shipped_machine("hanging")
        >>> st = m.static_equilibrium()
        >>> round(st.sag * 1e3, 1)
        -46.2
        """
        d = self._native.static_equilibrium()
        if self.has_cabinet:
            from . import cabinet

            return cabinet.static_equilibrium(self, d)
        return StaticEquilibrium(q=d["q"], sag=float(d["q"][2]), tensions=d["tensions"],
                                 weight_shares=d["weight_shares"], spring_forces=d["spring_forces"],
                                 A_geometric=d["A_geometric"])

    def point_map(self, point) -> np.ndarray:
        """The (3, 6) map from the linear q to the displacement of a tub point (probe name or
        [x, y, z], m): T(r) = [I | −[r]×], or ∂p/∂q at the static equilibrium; (3, 12) with a cabinet."""
        if self.has_cabinet:
            from . import cabinet

            return cabinet.point_map(self, point)
        return self._native.point_map(self.point(point).tolist())

    def nonlinear_acceleration(self, pose, pose_rate, theta: float, speed: float, accel: float = 0.0) -> np.ndarray:
        """q̈ (6,) of the exact large-motion model.

        Parameters
        ----------
        pose : (6,) — x, y, z (m) of the tub's centre of mass from the drawn configuration and
            finite Cardan angles α, β, γ (rad)
        pose_rate : (6,) — their rates, m/s and rad/s
        theta : drum angle relative to the tub, rad
        speed, accel : ω (rad/s) and ω̇ (rad/s²) of the drum

        Returns
        -------
        (6,) float — m/s² and rad/s²
        """
        vecs = []
        for name, v in (("pose", pose), ("pose_rate", pose_rate)):
            a = np.asarray(v, dtype=float).ravel()
            if a.shape != (6,):
                raise ArgumentError(f"{name}: expected 6 numbers (x, y, z, alpha, beta, gamma), got {v!r}")
            vecs.append(a.tolist())
        return self._native.nonlinear_acceleration(vecs[0], vecs[1], _scalar("theta", theta),
                                                   _scalar("speed", speed), _scalar("accel", accel))

    def forcing(self, speed: float) -> np.ndarray:
        """Complex forcing amplitude F (6,) at constant ``speed`` (rad/s): Q(t) = Re(F e^{iωt});
        (12,) with a cabinet (zero on the cabinet's rows)."""
        if self.has_cabinet:
            return _core.cabinet_forcing(self._native, check_speeds(_scalar("speed", speed), "speed"))
        return self._native.forcing(check_speeds(_scalar("speed", speed), "speed"))

    def forcing_at(self, theta: float, speed: float, accel: float = 0.0) -> np.ndarray:
        """Generalized force Q(t) (6,) at drum angle ``theta`` (rad), ``speed`` (rad/s), ``accel`` (rad/s²),
        including the drive reaction −J_p·ω̇ on β; (12,) with a cabinet."""
        if self.has_cabinet:
            return _core.cabinet_forcing_at(self._native, _scalar("theta", theta),
                                            check_speeds(_scalar("speed", speed), "speed"), _scalar("accel", accel))
        return self._native.forcing_at(_scalar("theta", theta), check_speeds(_scalar("speed", speed), "speed"),
                                       _scalar("accel", accel))

    # ----------------------------------------------------------------- analyses
    def undamped_modes(self, friction: str | None = None):
        """Undamped modes at rest (A φ = λ M φ): :class:`tubdrum.modal.UndampedModes`; ``friction``
        as in :meth:`matrices`."""
        from .modal import UndampedModes

        m, state = self._friction_view(friction)
        if m.has_cabinet:
            from . import cabinet

            return _tag(cabinet.undamped_modes(m), state)
        return _tag(UndampedModes._from_native(m, m._native.undamped_modes()), state)

    # Each analysis lives in its own module (modal, harmonic, sweep, transient, audit); the
    # methods below only delegate, with the module function's parameters spelled out so that
    # help() and editors show them (the defaults are the module function's).
    def modes(self, speed, solver: str = "schur", friction: str | None = None):
        """Damped gyroscopic modes at ``speed`` (rad/s): see :func:`tubdrum.modal.gyroscopic_modes`;
        ``friction`` as in :meth:`matrices`."""
        from .modal import gyroscopic_modes

        return gyroscopic_modes(self, speed, solver=solver, friction=friction)

    def campbell(self, speeds, harmonics=(1.0,), solver: str = "schur", cross_check: bool = False,
                 progress: bool | None = None, friction: str | None = None):
        """Campbell diagram over ``speeds`` (rad/s): see :func:`tubdrum.modal.campbell`; ``friction``
        as in :meth:`matrices`."""
        from .modal import campbell

        return campbell(self, speeds, harmonics=harmonics, solver=solver, cross_check=cross_check, progress=progress,
                        friction=friction)

    def connectivity(self, threshold: float = 0.05):
        """The paper's connectivity measures: see :func:`tubdrum.modal.connectivity`."""
        from .modal import connectivity

        return connectivity(self, threshold=threshold)

    def unbalance_response(self, speeds, unbalances=None, model: str = "auto", friction: str | None = None,
                           stops: bool = False, harmonics: int = 1, samples: int | None = None):
        """Steady-state unbalance response over ``speeds`` (rad/s): see
        :func:`tubdrum.harmonic.unbalance_response` (``model`` "linear", "harmonic-balance" or
        "auto"; ``friction`` "stuck" or "slipping" for the linear one; ``harmonics`` > 1: the
        multi-harmonic balance of the large-motion model)."""
        from .harmonic import unbalance_response

        return unbalance_response(self, speeds, unbalances, model=model, friction=friction, stops=stops,
                                  harmonics=harmonics, samples=samples)

    def clearance(self, speeds=None, model: str = "auto", response=None, friction: str | None = None):
        """The end stops' clearance margins of a steady response: see :func:`tubdrum.clearance.clearance`
        (``.margin`` (k, n_stops) m, ``.first_contact_speed`` rad/s or None per stop, ``.model``)."""
        from .clearance import clearance

        return clearance(self, speeds, model=model, response=response, friction=friction)

    def sweep(self, changes, speeds, output="front edge top", reduce="max", client=None, *, chunk: int = 0,
              threads: int | None = None, max_bytes: float = 1e9, block: int | None = None,
              progress: bool | None = None, model: str = "auto"):
        """Grid of variants × speeds, reduced on the fly: see :func:`tubdrum.sweep.sweep`."""
        from .sweep import sweep

        return sweep(self, changes, speeds, output, reduce, client, chunk=chunk, threads=threads,
                     max_bytes=max_bytes, block=block, progress=progress, model=model)

    def monte_carlo(self, samples, distributions, speeds, output="front edge top", reduce="max", seed=0,
                    client=None, *, chunk: int = 0, threads: int | None = None, max_bytes: float = 1e9,
                    block: int | None = None, progress: bool | None = None, model: str = "auto"):
        """Sampled variants × speeds, reduced on the fly: see :func:`tubdrum.sweep.monte_carlo`."""
        from .sweep import monte_carlo

        return monte_carlo(self, samples, distributions, speeds, output, reduce, seed, client, chunk=chunk,
                           threads=threads, max_bytes=max_bytes, block=block, progress=progress, model=model)

    def simulate(self, profile, t_end, t_eval=None, method: str = "auto", rtol: float = 1e-8, atol=None,
                 step=None, rho_inf: float = 0.9, q0=None, qdot0=None, accelerations: bool = False,
                 model: str = "auto"):
        """Time integration from rest at the static equilibrium under a speed profile, in the linear
        or the exact large-motion model: see :func:`tubdrum.transient.simulate`."""
        from .transient import simulate

        return simulate(self, profile, t_end, t_eval=t_eval, method=method, rtol=rtol, atol=atol, step=step,
                        rho_inf=rho_inf, q0=q0, qdot0=qdot0, accelerations=accelerations, model=model)

    def walking(self, speeds=None):
        """Walking margins of the cabinet's feet (slide, lift-off, yaw) over ``speeds`` (rad/s):
        see :func:`tubdrum.cabinet.walking`."""
        from .cabinet import walking

        return walking(self, speeds)

    def balancer_efficiency(self, profile=None, *, t_end=None, probe=None, speeds=None, settle=None, rtol: float = 1e-7):
        """The ``[[balancer]]`` devices' efficiency, the paper's measure (front-edge amplitude
        without the devices over with them, nonlinear model): see
        :func:`tubdrum.balancer.balancer_efficiency`."""
        from .balancer import balancer_efficiency

        return balancer_efficiency(self, profile, t_end=t_end, probe=probe, speeds=speeds, settle=settle, rtol=rtol)

    def audit(self, *, probe=None, speeds=None, meet_tol_m: float = 1e-6,
              axis_offset_m: float = _LIMITS["axis_offset_m"], principal_axis_deg: float = _LIMITS["principal_axis_deg"],
              drum_offset_m: float = _LIMITS["drum_offset_m"], stiffness_center_m: float = _LIMITS["stiffness_center_m"],
              stiffness_axes_deg: float = _LIMITS["stiffness_axes_deg"], damping_center_m: float = _LIMITS["damping_center_m"],
              damping_axes_deg: float = _LIMITS["damping_axes_deg"], limits: dict | None = None,
              friction: str | None = None):
        """The paper's layout requirements checked on this machine: see :func:`tubdrum.audit.audit`
        (the limit defaults are :data:`tubdrum.audit.DEFAULT_LIMITS`)."""
        from .audit import audit

        return audit(self, probe=probe, speeds=speeds, meet_tol_m=meet_tol_m, axis_offset_m=axis_offset_m,
                     principal_axis_deg=principal_axis_deg, drum_offset_m=drum_offset_m,
                     stiffness_center_m=stiffness_center_m, stiffness_axes_deg=stiffness_axes_deg,
                     damping_center_m=damping_center_m, damping_axes_deg=damping_axes_deg, limits=limits, friction=friction)


#: The states a linear analysis can take friction dampers in.
FRICTION_STATES = ("stuck", "slipping")


def _tag(result, state):
    """Marks a linear result with the friction state it was computed in (``.friction``)."""
    try:
        object.__setattr__(result, "friction", state)
    except (AttributeError, TypeError):
        pass
    return result


def _scalar(name: str, v) -> float:
    """A finite float argument, or ArgumentError naming it (booleans are not numbers here)."""
    if isinstance(v, bool):
        raise ArgumentError(f"{name}: expected a number, got {v!r}")
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name}: expected a number, got {v!r}") from None
    if not np.isfinite(x):
        raise ArgumentError(f"{name}: must be a finite number, got {x}")
    return x


#: Largest length accepted anywhere, m (read from the core: no drum machine is 10 km across).
MAX_LENGTH: float = _core.MAX_LENGTH

#: Largest scenario accepted, bytes (file or TOML text). The reference machine is ≈3 kB and the
#: longest field, ``[operation] profile``, holds at most 64 pairs; a file far larger is not a
#: scenario, and refusing it keeps the parser's memory bounded.
MAX_SCENARIO_BYTES = 1 << 20


def _too_large(what: str, n: str) -> ScenarioError:
    return ScenarioError(f"{what}: {n} is larger than any scenario (at most {MAX_SCENARIO_BYTES} bytes = 1 MiB)")


def read_scenario_bytes(path: str | os.PathLike) -> bytes:
    """The bytes of a scenario file, read in bounded memory: at most MAX_SCENARIO_BYTES + 1 bytes are
    read, and only from a regular file (not a directory, device such as /dev/zero or /dev/urandom,
    FIFO or socket, which could block or never end). Raises :class:`ScenarioError`."""
    import stat

    p = os.fspath(path)
    try:
        # O_NONBLOCK: opening a FIFO with no writer returns at once instead of blocking here
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as e:
        raise ScenarioError(f"cannot read scenario file {p!r}: {e.strerror or e}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                    else "a FIFO (named pipe)" if stat.S_ISFIFO(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode)
                    else "not a regular file")
            raise ScenarioError(f"cannot read scenario file {p!r}: it is {kind}; a scenario must be a regular TOML file")
        if st.st_size > MAX_SCENARIO_BYTES:
            raise _too_large(p, f"the file ({st.st_size} bytes)")
        chunks, n = [], 0
        while n <= MAX_SCENARIO_BYTES:
            b = os.read(fd, MAX_SCENARIO_BYTES + 1 - n)
            if not b:
                break
            chunks.append(b)
            n += len(b)
        if n > MAX_SCENARIO_BYTES:  # the file grew while being read
            raise _too_large(p, "the file")
        return b"".join(chunks)
    except OSError as e:
        raise ScenarioError(f"cannot read scenario file {p!r}: {e.strerror or e}") from None
    finally:
        os.close(fd)


def load(path: str | os.PathLike) -> Machine:
    """Loads a scenario file (TOML). Raises :class:`ScenarioError` naming the bad field; a file
    larger than 1 MiB, or one that is not a regular file, is refused without being read."""
    if not isinstance(path, (str, bytes, os.PathLike)):
        raise ScenarioError(f"expected a path to a scenario file, got {type(path).__name__}")
    p = os.fspath(path)
    raw = read_scenario_bytes(p)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{p}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    try:
        return Machine.from_toml(text)
    except ScenarioError as e:
        raise ScenarioError(f"{p}: {e}") from None


#: The machines shipped inside the package, by name: the reference front loader in the paper's
#: model (no gravity) and the same machine hanging on its springs under gravity.
SHIPPED_MACHINES = ("reference", "hanging", "friction", "cabinet")


def shipped_machine(name: str) -> Machine:
    """A machine shipped with the package: ``"reference"`` (paper Table 1 + assumed geometry, the
    paper's model without gravity), ``"hanging"`` (the same tub with gravity, its springs' tension
    giving the pendulum stiffness), ``"friction"`` (the reference tub on Jenkins friction dampers,
    with a radial end stop at the front ring) or ``"cabinet"`` (the hanging machine in its cabinet
    on four rubber feet: the 12-coordinate model)."""
    if name not in SHIPPED_MACHINES:
        raise ArgumentError(f"name: unknown shipped machine {name!r}; allowed: {', '.join(SHIPPED_MACHINES)}")
    text = resources.files("tubdrum").joinpath(f"machines/{name}.toml").read_text(encoding="utf-8")
    return Machine.from_toml(text)


def reference_machine() -> Machine:
    """The reference front loader (paper Table 1 + assumed geometry), shipped with the package."""
    return shipped_machine("reference")


def reference_path() -> str:
    """Path of the shipped ``reference.toml``."""
    return str(resources.files("tubdrum").joinpath("machines/reference.toml"))

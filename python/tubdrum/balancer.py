"""Self-balancing devices on the drum (``[[balancer]]``): ball and liquid balancers and their
efficiency as the paper measures it.

The physics is in Rust (``tubdrum_core::balancer``): every ball, and every segment of a liquid
chamber, is a point mass on a ring on the drum whose angle ψ relative to the drum is a degree of
freedom; the tub, the drum and the particles are integrated together in the exact large-motion
model. A machine with devices therefore always runs in the nonlinear model
(``simulate(model="auto")`` picks it), and its results carry ``.balancer_angles`` (k, n) in rad
on the drum, measured like an unbalance's phase.

The liquid model is a discretised *viscously coupled masses* ring (Bae et al. 2002, J. Sound
Vib. 257, for the hydraulic balancer of a washing machine): ``segments`` (default 8) equal masses
per chamber, each dragged by the wall (the liquid's ``drag`` shared by mass) and coupled to its
neighbours (``coupling``), kept in order and spanning at least the arc 2π·``fill`` (default 0.5).
It shows the balls' sign change across the critical speeds and redistributes continuously; it has
no free surface, sloshing waves, radial depth or baffles. ``chambers = 2`` is the paper's
two-chamber device: two rings, at ``chamber_axial`` = [y₁, y₂] (default both at ``axial``).

With gravity a particle feels its drag only while it presses on the race's outer wall (ramped
over 5 % of its weight): so a ball below √(g/R_b) does not circulate, and a ball lying at the
bottom is picked up only when the drag can carry it through the quarter turn where it loses its
grip, drag·ω well above m_b·g·R_b (on the hanging machine at 1200 rpm: 0.05 N·m·s/rad per 0.5 kg
ball does, 0.01 does not: those balls stay at the bottom).

Efficiency (:func:`balancer_efficiency`): the front-edge amplitude without the devices over the
amplitude with them, along the same profile (or at the same steady speeds): ``at_resonance`` is
the ratio of the largest envelope values, ``mean`` the ratio of the envelopes' means.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _core
from .errors import ArgumentError
from .fmt import short_repr

__all__ = ["BalancerEfficiency", "BalancedState", "plot_angles", "balancer_efficiency", "balanced_state", "stability_boundary",
           "without_balancers", "devices"]


def devices(machine) -> list:
    """The machine's devices: one dict per ``[[balancer]]`` with ``kind``, ``particles`` (indices
    into the columns of ``.balancer_angles``) and ``rings`` (radius m, axial m, particle mass kg,
    first particle, count)."""
    return list(_core.balancer_devices(machine._native))


def without_balancers(machine):
    """The same machine with its ``[[balancer]]`` tables removed."""
    from .machine import Machine

    d = machine.to_dict()
    d.pop("balancer", None)
    return Machine.from_dict(d)


def _envelope(tr, probe) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mid-time s, speed rad/s, largest directional 0-peak amplitude m) per drum revolution."""
    env = tr.envelope(probe)
    return env.t, env.speed, np.max(env.amplitude, axis=1)


@dataclass(frozen=True)
class BalancerEfficiency:
    """The efficiency of a machine's self-balancing devices (the paper's measure).

    Attributes
    ----------
    at_resonance : float — largest envelope value without the devices over the largest with them
    mean : float — mean envelope without over mean envelope with (over the profile's revolutions,
        or over the steady speeds)
    probe : str — the point measured (the machine's first probe unless named)
    model : str — "nonlinear" (devices need the exact model)
    mode : str — "profile" (one run along a profile) or "steady" (one run per steady speed)
    speed : (n,) float, rad/s — per revolution (profile) or the steady speeds
    amplitude_with, amplitude_without : (n,) float, m — the two envelopes
    t : (n,) float, s — revolution mid-times (profile) or the settling time per speed (steady)
    with_run, without_run : the TransientResult of the profile runs (None in steady mode)
    """

    __repr__ = short_repr

    at_resonance: float
    mean: float
    probe: str
    model: str
    mode: str
    speed: np.ndarray
    amplitude_with: np.ndarray
    amplitude_without: np.ndarray
    t: np.ndarray
    with_run: object = field(repr=False, default=None)
    without_run: object = field(repr=False, default=None)

    def plot(self, ax=None):
        """The two envelopes against speed (rpm), log amplitude in mm; returns the Figure."""
        import matplotlib.pyplot as plt

        from .units import RPM_PER_RAD_S

        fig = ax.figure if ax is not None else plt.figure(figsize=(7, 4))
        ax = ax if ax is not None else fig.add_subplot(111)
        style = "-" if self.mode == "profile" else "o-"
        ax.semilogy(self.speed * RPM_PER_RAD_S, self.amplitude_without * 1e3, style, label="without devices")
        ax.semilogy(self.speed * RPM_PER_RAD_S, self.amplitude_with * 1e3, style, label="with devices")
        ax.set_xlabel("drum speed, rpm")
        ax.set_ylabel(f"0-peak amplitude at {self.probe}, mm")
        ax.set_title(f"efficiency {self.at_resonance:.2f} at resonance, {self.mean:.2f} mean ({self.model} model)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        return fig


def balancer_efficiency(machine, profile=None, *, t_end=None, probe=None, speeds=None, settle=None,
                        rtol: float = 1e-7) -> BalancerEfficiency:
    """The devices' efficiency: the amplitude at ``probe`` (default: the machine's first probe) of
    the same machine without ``[[balancer]]`` over the amplitude with them, in the nonlinear model.

    Parameters
    ----------
    profile : Profile, optional — a run-up: both machines run along it (``t_end`` defaults to its
        last knot); the envelopes are per drum revolution. Default: the file's profile.
    speeds : array of rad/s, optional — instead of a profile: one constant-speed run per speed of
        ``settle`` s (default: 200 revolutions, at least 20 s), the envelope's mean over its last
        quarter is the steady amplitude.
    probe : str or [x, y, z], optional.

    Returns
    -------
    BalancerEfficiency with ``at_resonance`` (ratio of the largest values) and ``mean`` (ratio of
    the means).
    """
    from .transient import Profile

    if not devices(machine):
        raise ArgumentError("machine: it has no [[balancer]] devices")
    bare = without_balancers(machine)
    label = probe if probe is not None else next(iter(machine.probes), None)
    if label is None:
        raise ArgumentError("probe: the machine has no probes; pass a probe name or [x, y, z]")
    if speeds is not None:
        w = np.atleast_1d(np.asarray(speeds, dtype=float))
        if w.ndim != 1 or not w.size or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ArgumentError(f"speeds: expected speeds > 0 in rad/s, got {speeds!r}")
        a_with, a_without, times = [], [], []
        for wi in w:
            te = float(settle) if settle is not None else max(20.0, 200.0 * 2.0 * np.pi / wi)
            amps = []
            for m in (machine, bare):
                tr = m.simulate(Profile.constant(float(wi)), te, model="nonlinear", rtol=rtol)
                _, _, env = _envelope(tr, label)
                amps.append(float(np.mean(env[-max(1, len(env) // 4):])))
            a_with.append(amps[0])
            a_without.append(amps[1])
            times.append(te)
        a_with, a_without = np.array(a_with), np.array(a_without)
        return BalancerEfficiency(float(a_without.max() / a_with.max()), float(a_without.mean() / a_with.mean()),
                                  str(label), "nonlinear", "steady", w, a_with, a_without, np.array(times))
    if profile is None:
        profile = Profile.from_machine(machine)
    t_end = float(t_end) if t_end is not None else float(profile.points[-1, 0])
    if not t_end > 0:
        raise ArgumentError(f"t_end: the profile's last knot is at {t_end} s; pass t_end > 0")
    runs = [m.simulate(profile, t_end, model="nonlinear", rtol=rtol) for m in (machine, bare)]
    (t, w, e_with), (_, _, e_without) = (_envelope(r, label) for r in runs)
    n = min(len(e_with), len(e_without))
    e_with, e_without, t, w = e_with[:n], e_without[:n], t[:n], w[:n]
    return BalancerEfficiency(float(e_without.max() / e_with.max()), float(e_without.mean() / e_with.mean()),
                              str(label), "nonlinear", "profile", w, e_with, e_without, t, runs[0], runs[1])


@dataclass(frozen=True)
class BalancedState:
    """The balanced steady state of one two-ball balancer at a constant speed, found directly
    (shooting over one revolution from the closed-form angles ψ = arg(−W) ± arccos(|W|/(2·m_b·R_b)),
    W = Σ Uₖ·e^{iφₖ}), and its stability from the linearisation about it.

    Attributes
    ----------
    speed : float, rad/s
    angles : (n,) float, rad on the drum — the balls on the orbit at θ = 0
    state : (12 + 2n,) float — [pose, pose rate, ψ, ψ̇] on the orbit at θ = 0
    multipliers : (12 + 2n,) complex — Floquet multipliers (eigenvalues of the one-revolution
        monodromy matrix), largest modulus first
    spectral_radius : float — the largest |multiplier|; ``stable`` when below 1
    """

    __repr__ = short_repr

    speed: float
    angles: np.ndarray
    state: np.ndarray
    multipliers: np.ndarray
    spectral_radius: float
    iterations: int
    residual: float

    @property
    def stable(self) -> bool:
        return bool(self.spectral_radius < 1.0)


def balanced_state(machine, speed: float) -> BalancedState:
    """The balanced periodic orbit at ``speed`` (rad/s) and its Floquet multipliers: see
    :class:`BalancedState`."""
    d = _core.balancer_steady_state(machine._native, float(speed))
    return BalancedState(float(d["speed"]), d["angles"], d["state"], d["multipliers"], float(d["spectral_radius"]),
                         int(d["iterations"]), float(d["residual"]))


def stability_boundary(machine, lo: float, hi: float, n_scan: int = 16):
    """The lowest speed in [lo, hi] (rad/s) above which perfect balancing is stable (scan of
    ``n_scan`` log-spaced speeds, then bisection to 1e-4), or None when it is stable nowhere."""
    return _core.balancer_stability_boundary(machine._native, float(lo), float(hi), int(n_scan))


def plot_angles(tr, devices_list=None):
    """The balls' (liquid segments') angles on the drum (degrees, mod 360) against time, with the
    drum speed on the top axis; ``tr`` a run of a machine with devices. Returns the Figure."""
    import matplotlib.pyplot as plt

    from .units import RPM_PER_RAD_S

    devs = devices_list if devices_list is not None else devices(tr._machine)
    fig, ax = plt.subplots(figsize=(7, 4))
    for dev_i, dev in enumerate(devs):
        for j in dev["particles"]:
            ax.plot(tr.t, np.degrees(tr.balancer_angles[:, j]) % 360.0, ",", color=f"C{dev_i}",
                    label=f"device {dev_i} ({dev['kind']})" if j == dev["particles"][0] else None)
    ax.set_xlabel("t, s")
    ax.set_ylabel("angle on the drum, deg")
    ax.set_ylim(0, 360)
    if np.ptp(tr.speed) > 0 and np.all(np.diff(tr.speed) >= 0):
        top = ax.secondary_xaxis("top", functions=(lambda t: np.interp(t, tr.t, tr.speed * RPM_PER_RAD_S),
                                                   lambda n: np.interp(n, tr.speed * RPM_PER_RAD_S, tr.t)))
        top.set_xlabel("drum speed, rpm")
    ax.legend(loc="upper right", markerscale=20)
    ax.grid(True, alpha=0.3)
    return fig

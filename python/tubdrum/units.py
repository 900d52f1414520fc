"""Unit helpers. tubdrum computes in SI (rad/s, m, N); rpm, Hz and mm appear only at the edges."""

from __future__ import annotations

import math

import numpy as np

from . import _core

RPM_PER_RAD_S = 30.0 / math.pi


def _num(v, name):
    from .errors import ArgumentError

    try:
        return np.asarray(v, dtype=float) if np.ndim(v) else float(v)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name}: expected a number or an array of numbers, got {v!r}") from None


def rpm(n):
    """rpm -> rad/s (omega = 2*pi*n/60). Works on scalars and arrays.

    Examples
    --------
    >>> round(rpm(1200.0), 6)
    125.663706
    """
    x = _num(n, "rpm")
    return x * (math.pi / 30.0) if np.ndim(n) else x * math.pi / 30.0


def to_rpm(omega):
    """rad/s -> rpm.

    Examples
    --------
    >>> round(to_rpm(rpm(900.0)), 9)
    900.0
    """
    return _num(omega, "to_rpm") * RPM_PER_RAD_S


def hz(f):
    """Hz -> rad/s."""
    x = _num(f, "hz")
    return x * 2.0 * math.pi


COORDINATES = ("x", "y", "z", "alpha", "beta", "gamma")
COORDINATE_LABELS = ("x", "y", "z", "α", "β", "γ")
COORDINATE_UNITS = ("m", "m", "m", "rad", "rad", "rad")


#: Highest drum speed tubdrum accepts, rad/s (≈ 95 500 rpm, far above any drum machine). Above it
#: ω²·M dwarfs the supports by more than 1e12 on any plausible machine and the 6×6 and 12×12
#: problems lose every significant digit of the suspension; refused rather than computed.
MAX_SPEED: float = _core.MAX_SPEED


def check_speeds(speeds, name: str = "speeds", unit: str = "rad/s", factor: float = 1.0):
    """The one validation of drum speeds, used by every path (analyses, profiles, the CLI).

    ``speeds`` (scalar or array) are in ``unit``, with ``factor`` converting them to rad/s; they
    must be finite, ≥ 0 and at most :data:`MAX_SPEED` rad/s. Raises :class:`ArgumentError` naming
    ``name`` (the argument or option the user wrote, e.g. ``--speeds``) and the entry at fault;
    returns the speeds in rad/s as a float array (or float for a scalar).
    """
    if isinstance(speeds, (float, int)):
        # the common scalar case without NumPy (a 1-element array's reductions cost ~20 µs);
        # anything outside the range (NaN included) takes the checks below for their messages
        w = float(speeds) * factor
        if 0.0 <= w <= MAX_SPEED:
            return w
    from .errors import ArgumentError

    try:
        a = np.asarray(speeds, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name}: expected speeds in {unit}, got {speeds!r}") from None
    flat = a.ravel()
    where = (lambda i: "") if a.ndim == 0 else (lambda i: f" (entry {i})")
    bad = ~np.isfinite(flat)
    if bad.any():
        i = int(np.argmax(bad))
        raise ArgumentError(f"{name}: speeds must be finite{where(i)}, got {flat[i]!r}")
    neg = flat < 0
    if neg.any():
        i = int(np.argmax(neg))
        raise ArgumentError(f"{name}: speeds must be >= 0 {unit} (the drum turns one way, about +Y){where(i)}, got {flat[i]:g}")
    w = a * factor
    wf = w.ravel()
    if wf.size and float(np.max(wf)) > MAX_SPEED:
        i = int(np.argmax(wf))
        in_unit = "" if unit == "rad/s" else f"{MAX_SPEED / factor:.6g} {unit} = "
        raise ArgumentError(f"{name}: {flat[i]:g} {unit}{where(i)} is above the validated range "
                            f"(at most {in_unit}{MAX_SPEED:g} rad/s = {MAX_SPEED * RPM_PER_RAD_S:.0f} rpm)")
    return float(w) if a.ndim == 0 else w


#: Largest result an analysis call builds in memory, bytes (the default ``max_bytes`` of sweeps):
#: a request beyond it is refused up front with :class:`ResourceError`, saying what it would need.
MAX_RESULT_BYTES = 1.0e9


def check_result_bytes(need: float, name: str, what: str, max_bytes: float = MAX_RESULT_BYTES) -> None:
    """Refuses (``ResourceError`` naming ``name``) a result of ``need`` bytes above ``max_bytes``."""
    from .errors import ResourceError

    if need > max_bytes:
        raise ResourceError(f"{name}: {what} would need {need / 1e9:.3g} GB (at most {max_bytes / 1e9:.3g} GB); "
                            "use fewer points, or split the call")

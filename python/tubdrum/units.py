"""Unit helpers. tubdrum computes in SI (rad/s, m, N); rpm, Hz and mm appear only at the edges."""

from __future__ import annotations

import math

import numpy as np

RPM_PER_RAD_S = 30.0 / math.pi


def rpm(n):
    """rpm -> rad/s (omega = 2*pi*n/60). Works on scalars and arrays.

    >>> round(rpm(1200.0), 6)
    125.663706
    """
    return np.asarray(n, dtype=float) * (math.pi / 30.0) if np.ndim(n) else float(n) * math.pi / 30.0


def to_rpm(omega):
    """rad/s -> rpm.

    >>> round(to_rpm(rpm(900.0)), 9)
    900.0
    """
    return np.asarray(omega, dtype=float) * RPM_PER_RAD_S if np.ndim(omega) else float(omega) * RPM_PER_RAD_S


def hz(f):
    """Hz -> rad/s."""
    return np.asarray(f, dtype=float) * 2.0 * math.pi if np.ndim(f) else float(f) * 2.0 * math.pi


COORDINATES = ("x", "y", "z", "alpha", "beta", "gamma")
COORDINATE_LABELS = ("x", "y", "z", "α", "β", "γ")
COORDINATE_UNITS = ("m", "m", "m", "rad", "rad", "rad")


#: Highest drum speed tubdrum accepts, rad/s (≈ 95 500 rpm, far above any drum machine). Above it
#: ω²·M dwarfs the supports by more than 1e12 on any plausible machine and the 6×6 and 12×12
#: problems lose every significant digit of the suspension; refused rather than computed.
MAX_SPEED = 1.0e4

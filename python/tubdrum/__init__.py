"""tubdrum: vibration of horizontal-axis drum machines (washing machines, washer-extractors, centrifuges).

The six-degree-of-freedom tub–drum model (a rigid tub on springs and dampers with an unbalanced
drum spinning inside), with a Rust core. Everything is SI (rad/s, m, rad, N); use :func:`rpm` to
convert speeds.

Examples
--------
>>> import tubdrum
>>> m = tubdrum.reference_machine()
>>> round(float(m.undamped_modes().frequencies_hz[0]), 3)
0.899
"""

from __future__ import annotations

from . import _core
from .errors import ArgumentError, NumericalError, ResourceError, ScenarioError, TubdrumError
from .machine import Machine, Matrices, StaticEquilibrium, load, reference_machine, reference_path, shipped_machine
from .transient import Profile
from .units import hz, rpm, to_rpm

__version__ = _core.__version__

__all__ = [
    "Machine",
    "Matrices",
    "Profile",
    "load",
    "reference_machine",
    "shipped_machine",
    "StaticEquilibrium",
    "reference_path",
    "rpm",
    "to_rpm",
    "hz",
    "TubdrumError",
    "ScenarioError",
    "ArgumentError",
    "NumericalError",
    "ResourceError",
]

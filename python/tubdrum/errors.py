"""The exception tree of tubdrum, defined once.

``TubdrumError`` is the root. The Rust core's errors arrive as these classes with the core's
message, which names the field (``spring[1].stiffness``) and says what is allowed.
"""

from __future__ import annotations


class TubdrumError(Exception):
    """Any error raised by tubdrum (also: an internal error caught at the Rust boundary)."""


class ScenarioError(TubdrumError, ValueError):
    """A bad scenario file or dict; the message starts with the TOML path of the field."""


class ArgumentError(TubdrumError, ValueError):
    """A bad argument to an analysis call (speeds, tolerances, point, output name...)."""


class NumericalError(TubdrumError, ArithmeticError):
    """A numerical failure on valid input: singular system (e.g. an undamped resonance hit exactly)."""


class ResourceError(TubdrumError, MemoryError):
    """A request refused up front because it would need too much memory or time."""


__all__ = ["TubdrumError", "ScenarioError", "ArgumentError", "NumericalError", "ResourceError"]

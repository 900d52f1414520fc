"""Modal analysis results: undamped modes (and, with the modal issue, gyroscopic modes and Campbell)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .units import COORDINATES


@dataclass(frozen=True)
class UndampedModes:
    """Undamped modes of the tub at rest, A φ = λ M φ, ascending frequency.

    Attributes
    ----------
    eigenvalues : (n,) float, (rad/s)² (0 for rigid-body modes)
    frequencies_hz : (n,) float, Hz
    shapes : (6, n) float, M-normalised (φᵀ M φ = 1), columns are modes
    rigid_body : (n,) bool
    """

    machine_name: str
    eigenvalues: np.ndarray
    frequencies_hz: np.ndarray
    shapes: np.ndarray
    rigid_body: np.ndarray

    @classmethod
    def _from_native(cls, machine, d) -> "UndampedModes":
        return cls(machine.name, d["eigenvalues"], d["frequencies_hz"], d["shapes"], d["rigid_body"])

    @property
    def frequencies_rpm(self) -> np.ndarray:
        """The frequencies as drum speeds, rpm (60·f)."""
        return self.frequencies_hz * 60.0

    def dominant_coordinates(self) -> list[str]:
        """Name of the coordinate with the largest shape component of each mode."""
        return [COORDINATES[int(np.argmax(np.abs(self.shapes[:, k])))] for k in range(self.shapes.shape[1])]

    def table(self) -> str:
        """A readable table of the modes."""
        lines = ["mode   f [Hz]   f [rpm]  dominant"]
        for k, (f, dom, rb) in enumerate(zip(self.frequencies_hz, self.dominant_coordinates(), self.rigid_body)):
            lines.append(f"{k + 1:>4} {f:8.4f} {60 * f:9.1f}  {dom}{'  (rigid body)' if rb else ''}")
        return "\n".join(lines)

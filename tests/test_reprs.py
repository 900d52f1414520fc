"""Every result prints in a line or a few: arrays by shape, not by value (a result of 10⁴ speeds
must not print megabytes at the prompt)."""

import numpy as np
import pytest

import tubdrum

LIMIT = 1000  # characters: one line of fields, arrays as shapes

REF = tubdrum.reference_machine()
SPEEDS = np.linspace(1.0, 130.0, 2001)


def _results():
    hang = tubdrum.shipped_machine("hanging")
    fric = tubdrum.shipped_machine("friction")
    p = tubdrum.Profile.ramp(2.0, 100.0)
    return {
        "matrices": REF.matrices(50.0),
        "undamped_modes": REF.undamped_modes(),
        "modes": REF.modes(50.0),
        "campbell": REF.campbell(np.linspace(0.0, 130.0, 1001)),
        "unbalance_response": REF.unbalance_response(SPEEDS),
        "harmonic_balance": fric.unbalance_response(np.linspace(1.0, 130.0, 201), model="harmonic-balance"),
        "simulate": REF.simulate(p, 2.0),
        "simulate_nonlinear": hang.simulate(p, 2.0, model="nonlinear"),
        "static_equilibrium": hang.static_equilibrium(),
        "audit": REF.audit(),
        "sweep": REF.sweep({"drum.center": np.linspace(0.0, 0.09, 50)}, SPEEDS, output="front edge top"),
        "machine": REF,
    }


@pytest.mark.parametrize("name,obj", sorted(_results().items()))
def test_repr_is_short(name, obj):
    text = repr(obj)
    assert 0 < len(text) <= LIMIT, f"{name}: {len(text)} characters: {text[:200]}..."

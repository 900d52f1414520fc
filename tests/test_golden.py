"""Stored outputs of the shipped machines, recomputed and compared (tests/golden/make_golden.py).

On the CPU the outputs were stored on (same model and SIMD flags) the comparison is bit for bit:
restructuring code must not change a single result. On another CPU, runtime-dispatched SIMD
kernels (faer's) may round differently, so there the check is to 1e-12 of each array's largest
value, and the test says so.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "golden"))
import make_golden  # noqa: E402

STORED = np.load(make_golden.OUT)
META = json.loads(str(STORED["__meta__"]))
SAME_CPU = META["cpu"] == make_golden.cpu_fingerprint()


@pytest.fixture(scope="module")
def current() -> dict[str, np.ndarray]:
    return make_golden.outputs()


def test_the_same_set_of_outputs(current):
    assert sorted(current) == sorted(k for k in STORED.files if k != "__meta__")


@pytest.mark.parametrize("key", [k for k in STORED.files if k != "__meta__"])
def test_output_unchanged(current, key):
    old, new = STORED[key], current[key]
    assert old.shape == new.shape and old.dtype == new.dtype, key
    if SAME_CPU:
        # bit for bit, NaN patterns included
        assert old.tobytes() == new.tobytes(), f"{key}: max diff {np.max(np.abs(old - new)) if old.size else 0}"
    else:
        scale = float(np.max(np.abs(old))) if old.size else 0.0
        np.testing.assert_allclose(new, old, rtol=0, atol=1e-12 * max(scale, 1e-300), err_msg=key)


def test_stored_set_is_not_trivial():
    """The set covers both machines and every family; a change of the generator that empties it fails."""
    keys = [k for k in STORED.files if k != "__meta__"]
    assert len(keys) >= 40
    for family in ("matrices", "modes", "campbell", "response", "audit", "simulate.linear", "simulate.nonlinear",
                   "static", "sweep", "monte_carlo"):
        assert any(f".{family}." in k for k in keys), family
    assert any(np.abs(STORED[k]).max() > 0 for k in keys if STORED[k].dtype != bool)

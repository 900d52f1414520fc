"""The large-motion model against MuJoCo (benches/multibody/mujoco_model.py, LargeMotionRun): a short
constant-speed run from rest at the static equilibrium, the front-edge probe's displacement.

Tolerance, from measurements (benches/multibody/compare_nonlinear.py and the module docstring of
mujoco_model.py): MuJoCo's own RK4 step error at 0.25 ms is 6e-7 of the peak (0.5 ms vs 0.25 ms);
its largest error is the drive, a PD servo (kp = 4e6 N·m/rad) that lags the prescribed θ(t) by the
disturbance torque / kp: 5.5e-6 (reference) and 2.7e-6 (tilted) of the peak against the sympy reference
at 600 rpm over 0.5 s (7.6e-6 over 1 s); the long tendons
standing in for the bellows' world-axis potential add < 1e-6. So 3e-5 of the peak (4× the measured
servo error) separates agreement from a model difference (the linear model about q_s differs from
MuJoCo by 3.2e-2 of the peak on this run, 5.8e-2 on the reference run-up; gravity's 1× moment U·g at
600 rpm alone is g/ω² = 2.5e-3 of the unbalance force).
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("scipy")

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benches"))

import tubdrum  # noqa: E402

from multibody import compare_nonlinear as C  # noqa: E402

TOL = 3e-5
SPEED = 600.0 * math.pi / 30.0
T_END = 0.5
HAS_NL = hasattr(tubdrum.Machine, "nonlinear_acceleration") and hasattr(tubdrum.Machine, "static_equilibrium")


@pytest.fixture(scope="module")
def mujoco_runs():
    return {case: C.run_mujoco(d, [(0.0, SPEED)], T_END, 2.5e-4, 1e-3) for case, d in C.machines().items()}


@pytest.mark.parametrize("case", ["reference", "tilted"])
def test_mujoco_matches_sympy_reference(case, mujoco_runs):
    """MuJoCo against the sympy Lagrangian (tests/large_motion_reference.py) integrated by DOP853: the
    two independent models of docs/theory.md agree, which validates the multibody model used below."""
    d = C.machines()[case]
    mj = mujoco_runs[case]
    s = C.run_sympy(d, [(0.0, SPEED)], T_END, 1e-3, rtol=1e-10)
    np.testing.assert_allclose(mj["static"], s["static"], atol=2e-7)  # long tendons: ~1e-7 m (elements.py)
    err = C.rel(mj["u"], s["u"])
    print(f"{case}: MuJoCo vs sympy {err:.2e} of the peak {np.linalg.norm(s['u'], axis=1).max() * 1e3:.2f} mm")
    assert err < TOL


@pytest.mark.skipif(not HAS_NL, reason="tubdrum's nonlinear model is not built yet")
@pytest.mark.parametrize("case", ["reference", "tilted"])
def test_tubdrum_nonlinear_matches_mujoco(case, mujoco_runs):
    d = C.machines()[case]
    mj = mujoco_runs[case]
    nl = C.run_tubdrum(d, [(0.0, SPEED)], T_END, 1e-3, "nonlinear", 1e-10)
    np.testing.assert_allclose(nl["static"], mj["static"], atol=2e-7)
    n = min(len(nl["u"]), len(mj["u"]))
    err = C.rel(nl["u"][:n], mj["u"][:n])
    lin = C.run_tubdrum(d, [(0.0, SPEED)], T_END, 1e-3, "linear", 1e-10)
    err_lin = C.rel(lin["u"][:n], mj["u"][:n])
    print(f"{case}: tubdrum nonlinear vs MuJoCo {err:.2e}, linear vs MuJoCo {err_lin:.2e}")
    assert err < TOL
    assert err < err_lin / 10  # the "at least 10x better than the linear model"

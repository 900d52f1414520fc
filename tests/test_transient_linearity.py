"""The run-up linearity warning (docs/theory.md, "Run-up terms": K_ω̇ matters only when J_p·ω̇ approaches
the tilt stiffness, where the linear model itself loses accuracy)."""

import numpy as np

import tubdrum
from tubdrum.transient import LINEARITY_WARNING, Profile


def test_reference_run_up_is_well_inside_the_linear_model(ref):
    tr = ref.simulate(Profile.from_machine(ref), 2.0)
    d = ref.to_dict()
    jp = d["drum"]["inertia"]["polar"]
    wdot = tubdrum.rpm(d["operation"]["profile"][1][1]) / d["operation"]["profile"][1][0]
    A = ref.matrices().A
    assert np.isclose(tr.linearity_ratio, jp * wdot / min(A[3, 3], A[5, 5]), rtol=1e-9)
    assert tr.linearity_ratio < LINEARITY_WARNING and tr.warnings == []


def test_violent_ramp_is_flagged(ref):
    tr = ref.simulate(Profile.ramp(0.2, tubdrum.rpm(1200.0)), 0.2)
    assert tr.linearity_ratio > LINEARITY_WARNING
    assert tr.warnings and "linear model" in tr.warnings[0]

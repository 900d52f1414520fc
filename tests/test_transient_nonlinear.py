"""The exact model's fixed-step runs (generalized-α and Newmark from the core's no-heap
nonlinear stepper) against its dopri5, on the shipped hanging machine."""

import numpy as np
import pytest

import tubdrum

POINT = "front edge top"


@pytest.fixture(scope="module")
def hanging_run():
    """The shipped hanging.toml at a constant 600 rpm for 2 s from rest at q_s, and its dopri5
    reference at rtol 1e-11 on a 1 ms grid."""
    m = tubdrum.shipped_machine("hanging")
    prof = tubdrum.Profile.constant(tubdrum.rpm(600.0))
    te = np.linspace(0.0, 2.0, 2001)
    ref = m.simulate(prof, 2.0, t_eval=te, model="nonlinear", method="dopri5", rtol=1e-11)
    return m, prof, te, ref


def _error(tr, ref):
    """Largest front-edge distance from the reference over the run, over the reference's
    largest vibration there (m/m)."""
    d = np.asarray(tr.at(POINT)) - np.asarray(ref.at(POINT))
    vib = np.asarray(ref.vibration_at(POINT))
    return np.linalg.norm(d, axis=1).max() / np.linalg.norm(vib, axis=1).max()


@pytest.mark.parametrize("method", ["generalized-alpha", "newmark"])
def test_fixed_step_nonlinear_is_second_order(hanging_run, method):
    """Order 2: the error falls by 4 per halved step while the leading term dominates, i.e. while
    ω·h ≪ 1 (ω = 62.8 rad/s; at h = 1 ms ω·h = 0.063 and the next term is O((ωh)²) ≈ 0.4 % of it,
    so 3.6–4.4 is accepted). The outputs between steps are cubic Hermite interpolants, O(h⁴).
    At h = 0.25 ms the run agrees with dopri5 to 1e-3 of the vibration amplitude."""
    m, prof, te, ref = hanging_run
    errs = []
    for h in (1e-3, 5e-4, 2.5e-4):
        tr = m.simulate(prof, 2.0, t_eval=te, model="nonlinear", method=method, step=h)
        assert tr.pose.shape == ref.pose.shape
        assert np.allclose(tr.q, tr.pose - (tr.pose[0] - tr.q[0]))
        errs.append(_error(tr, ref))
    ratios = [a / b for a, b in zip(errs, errs[1:])]
    print(f"{method}: errors {errs}, ratios {ratios}")
    for r in ratios:
        assert 3.6 < r < 4.4
    assert errs[-1] < 1e-3


def test_nonlinear_fixed_step_default_step_and_errors(hanging_run):
    """Without `step` the run takes 1/64 of the fastest period, as the linear fixed-step path; a
    bad rho_inf and the linear-only "exact" method are refused."""
    m, prof, te, ref = hanging_run
    tr = m.simulate(prof, 0.5, t_eval=te[te <= 0.5], model="nonlinear", method="generalized-alpha")
    lin = m.simulate(prof, 0.5, t_eval=te[te <= 0.5], model="linear", method="generalized-alpha")
    assert np.isfinite(tr.q).all()
    assert tr.step == pytest.approx(lin.step)
    assert tr.n_steps == lin.n_steps
    with pytest.raises(ValueError, match="rho_inf"):
        m.simulate(prof, 0.5, model="nonlinear", method="generalized-alpha", rho_inf=1.5)
    with pytest.raises(ValueError, match="exact"):
        m.simulate(prof, 0.5, model="nonlinear", method="exact")

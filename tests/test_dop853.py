"""simulate(method="dop853"): the 8th-order Dormand–Prince option through the Python API."""

import numpy as np
import pytest

import tubdrum


@pytest.fixture(scope="module")
def runup():
    m = tubdrum.reference_machine()
    p = tubdrum.Profile.ramp(20.0, tubdrum.rpm(1200.0))
    te = np.linspace(0.0, 20.0, 4001)
    ref = m.simulate(p, 20.0, t_eval=te, method="dopri5", rtol=1e-12)
    return m, p, te, ref


def test_dop853_names_itself_and_agrees_with_tight_dopri5(runup):
    m, p, te, ref = runup
    r = m.simulate(p, 20.0, t_eval=te, method="dop853", rtol=1e-10)
    assert r.method == "dop853"
    assert r.model == "linear"
    # an independent integrator (dopri5 at rtol 1e-12) on the same model: agreement at the level
    # of dop853's own tolerance (its error here is ≈ 30·rtol of the peak)
    scale = np.max(np.abs(ref.q))
    assert np.max(np.abs(r.q - ref.q)) < 1e-7 * scale
    # fewer right-hand sides than dopri5 at the same tolerance: the point of the method
    d5 = m.simulate(p, 20.0, t_eval=te, method="dopri5", rtol=1e-10)
    assert r.n_rhs < d5.n_rhs


def test_dop853_default_method_unchanged(runup):
    m, p, te, ref = runup
    r = m.simulate(p, 20.0, t_eval=te)
    assert r.method == "dopri5"


@pytest.mark.parametrize("kw, field", [
    (dict(rtol=0.0), "rtol"),
    (dict(rtol=float("nan")), "rtol"),
    (dict(step=-1.0), "step"),
])
def test_dop853_bad_arguments_name_the_field(runup, kw, field):
    m, p, _, _ = runup
    with pytest.raises(tubdrum.ArgumentError, match=field):
        m.simulate(p, 2.0, method="dop853", **kw)


def test_unknown_method_lists_dop853():
    m = tubdrum.reference_machine()
    with pytest.raises(tubdrum.ArgumentError, match="dop853"):
        m.simulate(tubdrum.Profile.ramp(2.0, 50.0), 2.0, method="dop54")

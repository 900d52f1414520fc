"""The cabinet's feet in time (tubdrum.cabinet.simulate): the 12-coordinate structure with the
feet as unilateral contacts with Coulomb friction on the floor.

Checked against independent results: the linear steady state (frequency domain) carried through
time; the linear walking margins (steady state over a phase grid), which must say where a foot
starts to slip or lift in the time runs."""

import sys
from pathlib import Path

import numpy as np
import pytest

import tubdrum
from tubdrum import cabinet

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_cabinet import light_machine  # noqa: E402

CAB = tubdrum.shipped_machine("cabinet")


def test_linear_feet_in_time_stay_on_the_steady_state():
    """Started on the linear steady state at 600 rpm, the time run's foot forces are the static loads
    plus Re(F̂·e^{iωt}) of the frequency-domain response, to 1e-6 of their amplitude (RK4 at the
    default step; measured 5e-8)."""
    w = tubdrum.rpm(600.0)
    run = cabinet.simulate(CAB, tubdrum.Profile.constant(w), 2.0, contacts=False, start="steady")
    r = CAB.unbalance_response(np.array([w]))
    st = CAB.static_equilibrium()
    want = st.foot_forces[None] + np.real(r.foot_forces[0][None] * np.exp(1j * w * run.t)[:, None, None])
    amp = np.max(np.abs(want - st.foot_forces[None]))
    assert amp > 1.0  # the feet carry a real dynamic load
    assert np.max(np.abs(run.foot_forces - want)) < 1e-6 * amp
    x = np.real(r.q[0][None, :] * np.exp(1j * w * run.t)[:, None])
    assert np.max(np.abs(run.q - x)) < 1e-6 * np.max(np.abs(x))
    assert "linear" in run.model and "Coulomb" not in run.model


def test_contacts_that_neither_slip_nor_lift_are_the_linear_feet():
    p = tubdrum.Profile.constant(tubdrum.rpm(600.0))
    a = cabinet.simulate(CAB, p, 1.0, contacts=True, start="steady")
    b = cabinet.simulate(CAB, p, 1.0, contacts=False, start="steady")
    assert not np.isfinite(a.first_slip_time).any() and not np.isfinite(a.first_lift_time).any()
    assert np.max(np.abs(a.foot_forces - b.foot_forces)) < 1e-9 * np.max(np.abs(b.foot_forces))
    assert "Coulomb" in a.model and a.walk_speed is None


@pytest.mark.parametrize("rpm", [130.0, 136.5, 137.6, 138.5, 142.0, 300.0])
def test_a_foot_slips_exactly_where_the_linear_margin_is_negative(rpm):
    """Constant speed, started on the linear steady state: a foot slips (or lifts) within 3 s where
    the linear walking margin at that speed is negative, and never where it is positive, on the
    light machine that walks at its 138 rpm resonance (margins from -30 to +47 N over these speeds;
    each more than 5 N from zero, a clear amount)."""
    m = light_machine()
    w = tubdrum.rpm(rpm)
    margin = float(m.walking(np.array([w])).margin.min())
    assert abs(margin) > 5.0
    run = cabinet.simulate(m, tubdrum.Profile.constant(w), 3.0, start="steady")
    walked = run.walk_time is not None
    assert walked == (margin < 0), (rpm, margin, run.walk_time)
    if walked:
        assert np.abs(run.slide[-1]).max() > 0  # the cabinet has moved on the floor
    else:
        assert np.abs(run.slide).max() == 0


def test_a_slow_run_up_starts_to_walk_where_the_margin_crosses_zero():
    """A slow run-up (135 → 140 rpm in 100 s, from the steady state) through the light machine's
    crossing: the first foot to slip is the one the linear verdict names, within 1 % of the linear
    walk speed (measured 0.3 % above it: the resonance's amplitude lags a moving speed; 0.15 % in
    200 s)."""
    m = light_machine()
    wk = m.walking(tubdrum.rpm(np.linspace(120.0, 160.0, 400)))
    p = tubdrum.Profile.table([(0.0, tubdrum.rpm(135.0)), (100.0, tubdrum.rpm(140.0))])
    run = cabinet.simulate(m, p, 100.0, start="steady")
    assert run.walk_speed is not None
    assert abs(run.walk_speed / wk.walk_speed - 1) < 0.01, (run.walk_speed, wk.walk_speed)
    first = int(np.nanargmin(run.first_slip_speed))
    assert run.foot_names[first] in wk.verdict


def test_a_machine_with_a_clear_margin_never_walks_on_a_run_up():
    """A tenth of the unbalance (smallest linear margin about 100 N): a 0 → 1200 rpm run-up from
    rest neither slips nor lifts a foot."""
    d = CAB.to_dict()
    for u in d["unbalance"]:
        u["amount"] = u["amount"] / 10.0
    m = tubdrum.Machine.from_dict(d)
    assert m.walking().min_margin.min() > 50.0
    run = m.simulate(tubdrum.Profile.ramp(20.0, tubdrum.rpm(1200.0)), 20.0)
    assert run.walk_time is None and np.abs(run.slide).max() == 0
    assert np.all(run.foot_forces[:, :, 2] > 0)


@pytest.mark.parametrize("kwargs, field", [
    ({"step": -1e-3}, "step"), ({"step": float("nan")}, "step"), ({"start": "warm"}, "start"),
    ({"q0": [0.0] * 6}, "q0"), ({"qdot0": "x"}, "qdot0"),
])
def test_bad_arguments_name_the_field(kwargs, field):
    with pytest.raises(tubdrum.errors.ArgumentError, match=field):
        cabinet.simulate(CAB, tubdrum.Profile.constant(50.0), 1.0, **kwargs)


@pytest.mark.parametrize("kwargs, field", [({"t_eval": [0.0, 1.0]}, "t_eval"), ({"method": "dopri5"}, "method"),
                                           ({"model": "exact"}, "model")])
def test_simulate_of_a_cabinet_machine_refuses_what_it_does_not_take(kwargs, field):
    with pytest.raises(tubdrum.errors.ArgumentError, match=field):
        CAB.simulate(tubdrum.Profile.constant(50.0), 1.0, **kwargs)


def test_cli_simulate_of_a_cabinet_machine(capsys, tmp_path):
    import json

    from tubdrum.cli import main

    assert main(["simulate", "cabinet", "--ramp", "2:300", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "Coulomb" in out["model"] and len(out["feet"]) == 4
    assert all(f["normal_min_n"] > 0 and f["slips_at_speed_rpm"] is None for f in out["feet"])
    assert main(["simulate", "cabinet", "--ramp", "1:100", "--plot", str(tmp_path)]) == 0
    assert "walks from nowhere" in capsys.readouterr().out and (tmp_path / "feet.png").exists()

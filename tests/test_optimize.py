"""Layout optimisation: reduces the objective, respects bounds and
constraints, reports "after" figures recomputed from the returned machine; bad arguments.
Budgets are small (a few generations) so the file runs in seconds."""

import math

import numpy as np
import pytest

import tubdrum
from tubdrum import _core
from tubdrum.errors import ArgumentError, ScenarioError
from tubdrum.optimize import optimize

VARY = {
    "spring[0].attach[2], spring[1].attach[2]": (0.12, 0.28),
    "damper[0].attach[1], damper[1].attach[1]": (-0.12, 0.08),
    "damper[0].angle_deg, damper[1].angle_deg": (50.0, 85.0),
}
BUDGET = dict(maxiter=6, popsize=5, seed=0, polish_maxfev=40)


@pytest.fixture(scope="module")
def result():
    return optimize(tubdrum.reference_machine(), VARY, "peak_amplitude", **BUDGET)

def fine_peak(native, point, speeds, n=2001):
    """Independent peak: a fine grid between the neighbours of every local maximum of the coarse curve."""
    amp, _ = _core.response_curves(native, list(point), speeds)
    best = 0.0
    for i in range(len(amp)):
        if (i == 0 or amp[i] >= amp[i - 1]) and (i + 1 == len(amp) or amp[i] >= amp[i + 1]):
            fine = np.linspace(speeds[max(i - 1, 0)], speeds[min(i + 1, len(speeds) - 1)], n)
            best = max(best, float(np.max(_core.response_curves(native, list(point), fine)[0])))
    return best



def test_reduces_the_objective_and_respects_bounds(result):
    assert result.after["peak_amplitude_m"] < result.before["peak_amplitude_m"]
    d = result.machine.to_dict()
    for key, (lo, hi) in VARY.items():
        v = result.x[key]
        assert lo <= v <= hi
        # every path of the group holds the chosen value in the returned scenario
        for p in key.split(", "):
            kind, rest = p.split("[", 1)
            i = int(rest.split("]")[0])
            field = p.split(".", 1)[1]
            got = d[kind][i][field.split("[")[0]]
            if "[" in field:
                got = got[int(field.split("[")[1].rstrip("]"))]
            assert got == pytest.approx(v, rel=0, abs=0)


def test_after_is_recomputed_from_the_returned_machine(result):
    m = result.machine
    pt = m.probes["front edge top"]
    amp, force = _core.response_curves(m._native, pt.tolist(), result.verify_speeds)
    assert np.max(amp) <= result.after["peak_amplitude_m"] * (1 + 1e-12)
    peak = fine_peak(m._native, pt.tolist(), result.verify_speeds)
    assert peak == pytest.approx(result.after["peak_amplitude_m"], rel=1e-4)
    assert np.mean(amp) == pytest.approx(result.after["mean_amplitude_m"], rel=1e-12)
    assert amp[-1] == pytest.approx(result.after["top_speed_amplitude_m"], rel=1e-12)
    # the audit of the returned machine agrees on the peak (independent code path)
    au = m.audit(speeds=result.verify_speeds)
    assert au.peak_amplitude_m == pytest.approx(result.after["peak_amplitude_m"], rel=1e-9)
    assert result.objective_after == pytest.approx(result.after["peak_amplitude_m"] / result.before["peak_amplitude_m"])


def test_text_json_plot(result, tmp_path):
    text = result.summary()
    assert "peak_amplitude" in text and "evaluations" in text
    js = result.to_json()
    assert js["after"]["peak_amplitude_mm"] == pytest.approx(result.after["peak_amplitude_m"] * 1e3)
    import json

    json.dumps(js)
    fig = result.plot()
    assert len(fig.axes) == 2
    assert result.evaluations > 0 and result.rust_calls <= result.evaluations


def test_constraints_are_met():
    m = tubdrum.reference_machine()
    base = m.undamped_modes().frequencies_hz.max() * 60.0
    # a resonance limit just above the start, while the objective pushes springs stiffer
    vary = {"spring[0].stiffness, spring[1].stiffness": (3000.0, 12000.0)}
    lim = base * 1.05
    clearance = 0.02
    r = optimize(m, vary, "peak_amplitude", constraints={"max_resonance_rpm": lim, "clearance_m": clearance}, **BUDGET)
    assert r.feasible
    assert r.machine.undamped_modes().frequencies_hz.max() * 60.0 <= lim
    assert r.after["max_probe_amplitude_m"] <= clearance
    # without the resonance limit the optimiser goes beyond it, so the constraint was active
    free = optimize(m, vary, "peak_amplitude", **BUDGET)
    assert free.machine.undamped_modes().frequencies_hz.max() * 60.0 > lim
    assert r.after["peak_amplitude_m"] >= free.after["peak_amplitude_m"] * (1 - 1e-9)


def test_weighted_objective():
    r = optimize(tubdrum.reference_machine(), VARY, {"peak_amplitude": 1.0, "peak_force": 1.0}, **BUDGET)
    assert r.objective_after < 1.0
    expect = 0.5 * (r.after["peak_amplitude_m"] / r.before["peak_amplitude_m"] + r.after["peak_force_n"] / r.before["peak_force_n"])
    assert r.objective_after == pytest.approx(expect)


@pytest.mark.parametrize(
    "vary, kwargs, exc, word",
    [
        ({"spring[0].stifness": (1.0, 2.0)}, {}, ScenarioError, "stifness"),
        ({"sprung[0].stiffness": (1.0, 2.0)}, {}, ScenarioError, "sprung"),
        ({"spring[0].stiffness": (2.0, 1.0)}, {}, ArgumentError, "lo < hi"),
        ({"spring[0].stiffness": (1.0, 1.0)}, {}, ArgumentError, "lo < hi"),
        ({"spring[0].stiffness": (1.0, math.inf)}, {}, ArgumentError, "finite"),
        ({"spring[0].stiffness": (-5.0, 1.0)}, {}, ScenarioError, "spring\\[0\\].stiffness"),
        ({"spring[0].stiffness": 3.0}, {}, ArgumentError, "bounds"),
        ({}, {}, ArgumentError, "vary"),
        ({"spring[0].stiffness": (1000.0, 2000.0)}, {"objective": "quietness"}, ArgumentError, "quietness"),
        ({"spring[0].stiffness": (1000.0, 2000.0)}, {"objective": {"peak_force": -1}}, ArgumentError, "peak_force"),
        ({"spring[0].stiffness": (1000.0, 2000.0)}, {"constraints": {"clearance_m": -0.01}}, ArgumentError, "clearance_m"),
        ({"spring[0].stiffness": (1000.0, 2000.0)}, {"constraints": {"max_rpm": 100}}, ArgumentError, "max_rpm"),
        ({"spring[0].stiffness": (1000.0, 2000.0)}, {"probe": "back"}, ArgumentError, "back"),
        ({"spring[0].stiffness": (1000.0, 2000.0)}, {"maxiter": 0}, ArgumentError, "maxiter"),
    ],
)
def test_bad_arguments(vary, kwargs, exc, word):
    with pytest.raises(exc, match=word):
        optimize(tubdrum.reference_machine(), vary, **kwargs)


def test_regression_resonance_hidden_between_grid_points():
    """An optimum once put a lightly damped resonance between two of the optimiser's 200 grid
    speeds: the grid-max-only refinement reported 8.45 mm where the machine reaches 22.4 mm.
    Every local maximum is now refined, so the 200-speed figure matches a fine scan."""
    m = tubdrum.reference_machine().with_changes({
        "spring[0].attach[2]": 0.10441, "spring[1].attach[2]": 0.10441,
        "spring[0].attach[1]": 0.046973, "spring[1].attach[1]": 0.046973,
        "damper[0].attach[1]": 0.095018, "damper[1].attach[1]": 0.095018,
        "damper[0].attach[2]": -0.12518, "damper[1].attach[2]": -0.12518,
        "spring[0].angle_deg": 85.775, "spring[1].angle_deg": 85.775,
        "damper[0].angle_deg": 70.961, "damper[1].angle_deg": 70.961,
    })
    lo, hi = m.speed_range
    coarse = np.linspace(hi / 200.0, hi, 200)
    pt = m.probes["front edge top"]
    r = _core.evaluate_layouts(m._native, [], np.zeros((1, 0)), np.array([pt]), coarse, True, False)
    truth = fine_peak(m._native, pt.tolist(), np.linspace(hi / 200.0, hi, 1600), n=201)
    assert float(r["peak_amplitude"][0, 0]) == pytest.approx(truth, rel=1e-4)
    # the grid alone misses it badly: this is what the refinement is for
    grid, _ = _core.response_curves(m._native, pt.tolist(), coarse)
    assert np.max(grid) < 0.7 * truth


def test_default_grid_does_not_step_over_a_narrow_resonance():
    """The optimiser's default 200-speed grid (6 rpm apart) once returned a layout whose true peak
    was 40 % above the start: a resonance narrower than the spacing fell between grid points. The
    undamped natural frequencies are now grid points of every candidate's peak search, so the
    returned layout's peak on a 20 001-speed grid is what the optimiser reported (to 1 %) and below
    the start."""
    careless = tubdrum.reference_machine().with_changes(
        {"drum.center": 0.09, "drum.axis": [0.0, -0.02], "spring[0].rotation_deg": 3.0, "spring[1].rotation_deg": 3.0})
    audited = careless.with_changes({"drum.center": 0.0, "drum.axis": [0.0, 0.0]})
    opt = optimize(audited, {"spring[0].attach[2],spring[1].attach[2]": (0.15, 0.30),
                             "damper[0].attach[2],damper[1].attach[2]": (-0.30, -0.10),
                             "damper[0].angle_deg,damper[1].angle_deg": (50.0, 88.0)},
                   objective="peak_amplitude", maxiter=15, seed=0)
    # the optimiser's measure: the orbit's semi-major axis, on a 20 001-speed grid, refined
    fine = np.linspace(tubdrum.rpm(20), tubdrum.rpm(1200), 20001)
    true_after = opt.machine.unbalance_response(fine).orbit_peak("front edge top")[0]
    true_before = audited.unbalance_response(fine).orbit_peak("front edge top")[0]
    assert true_after < true_before
    assert abs(true_after - opt.after["peak_amplitude_m"]) < 0.01 * true_after

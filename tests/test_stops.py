"""End stops: the [[stop]] schema and its errors, contact in time, clearance margins.

A stop is a tub point a with a clearance c to the cabinet in the drawn configuration, radial (the
point's displacement in the world XZ plane, the tub's front ring in the cabinet opening) or along
a unit vector towards the wall; contact force k_c*delta + c_c*delta_dot while it pushes.
"""

import copy

import numpy as np
import pytest

import tubdrum

RING = {"name": "front ring", "attach": [0.0, 0.30, 0.0], "clearance": 0.03, "direction": "radial",
        "stiffness": 1.0e5, "damping": 50.0}


def with_stops(*stops, base=None):
    d = (base or tubdrum.reference_machine()).to_dict()
    d["stop"] = [copy.deepcopy(s) for s in stops]
    return tubdrum.Machine.from_dict(d)


def test_stop_fields_round_trip_and_normalise():
    wall = {**RING, "name": "rear wall", "direction": [0.0, -2.0, 0.0], "damping": 0.0}
    m = with_stops(RING, wall)
    assert m.stop_names == ["front ring", "rear wall"]
    s = m.stops
    assert s[0]["direction"] is None and s[0]["clearance"] == 0.03
    np.testing.assert_array_equal(s[1]["direction"], [0.0, -1.0, 0.0])
    again = tubdrum.Machine.from_toml(m.to_toml())
    assert again.to_dict() == m.to_dict()
    assert tubdrum.Machine.from_dict(m.to_dict()).stops[1]["stiffness"] == 1.0e5
    m2 = m.with_changes({"stop[*].clearance": 0.05, "stop[1].damping": 7.0})
    assert [x["clearance"] for x in m2.stops] == [0.05, 0.05]
    assert m2.stops[1]["damping"] == 7.0
    # unnamed stops are named by position; damping defaults to 0
    bare = {k: v for k, v in RING.items() if k not in ("name", "damping")}
    assert with_stops(bare).stop_names == ["stop[0]"]
    assert with_stops(bare).stops[0]["damping"] == 0.0


@pytest.mark.parametrize(
    "change, path, words",
    [
        ({"clearance": 0.0}, r"stop\[0\]\.clearance", "> 0"),
        ({"clearance": -0.01}, r"stop\[0\]\.clearance", "> 0"),
        ({"clearance": float("nan")}, r"stop\[0\]\.clearance", "finite"),
        ({"stiffness": 0.0}, r"stop\[0\]\.stiffness", "> 0"),
        ({"stiffness": float("inf")}, r"stop\[0\]\.stiffness", "finite"),
        ({"damping": -1.0}, r"stop\[0\]\.damping", ">= 0"),
        ({"direction": [0.0, 0.0, 0.0]}, r"stop\[0\]\.direction", "non-zero vector"),
        ({"direction": "axial"}, r"stop\[0\]\.direction", "radial"),
        ({"direction": 3.0}, r"stop\[0\]\.direction", "radial"),
        ({"direction": [1.0, 0.0]}, r"stop\[0\]\.direction", "3"),
        ({"direction": [1.0, float("nan"), 0.0]}, r"stop\[0\]\.direction", "finite"),
        ({"attach": [0.0, 1e9, 0.0]}, r"stop\[0\]\.attach", "1e4"),
        ({"clearence": 0.03}, r"stop\[0\]", "clearance"),
    ],
)
def test_bad_stop_names_the_field(change, path, words):
    s = {**RING, **change}
    with pytest.raises(tubdrum.ScenarioError, match=path) as e:
        with_stops(s)
    assert words in str(e.value)


@pytest.mark.parametrize("missing", ["attach", "clearance", "direction", "stiffness"])
def test_missing_stop_field_is_named(missing):
    s = {k: v for k, v in RING.items() if k != missing}
    with pytest.raises(tubdrum.ScenarioError, match=rf"stop\[0\]\.{missing}"):
        with_stops(s)


def test_too_many_stops():
    with pytest.raises(tubdrum.ScenarioError, match=r"stop\[8\]"):
        with_stops(*([RING] * 9))


def test_stops_change_no_linear_analysis():
    m = tubdrum.reference_machine()
    ms = with_stops(RING)
    a, b = m.matrices(30.0), ms.matrices(30.0)
    np.testing.assert_array_equal(a.A, b.A)
    np.testing.assert_array_equal(a.D, b.D)
    speeds = np.linspace(5.0, 120.0, 7)
    np.testing.assert_array_equal(m.unbalance_response(speeds).q, ms.unbalance_response(speeds).q)


# ---------------------------------------------------------------- contact in time


def test_a_stop_out_of_reach_changes_nothing_bit_for_bit():
    m = tubdrum.reference_machine()
    far = with_stops({**RING, "clearance": 1.0}, {**RING, "name": "rear", "direction": [0.0, -1.0, 0.0],
                                                   "clearance": 2.0})
    p = tubdrum.Profile.ramp(1.5, 60.0)
    for kw in ({}, {"method": "generalized-alpha", "step": 2e-3}):
        a = m.simulate(p, 1.5, model="nonlinear", **kw)
        b = far.simulate(p, 1.5, model="nonlinear", **kw)
        assert a.method == b.method
        np.testing.assert_array_equal(a.pose, b.pose)
        np.testing.assert_array_equal(a.qdot, b.qdot)
        np.testing.assert_array_equal(b.stop_forces, 0.0)
        np.testing.assert_array_equal(b.stop_impacts, [0, 0])
        assert b.stop_forces.shape == (len(b.t), 2)
        # the smallest gap is the clearance less the largest approach (from the run's own motion)
        u = b.at(RING["attach"])
        assert b.stop_min_gaps[0] == pytest.approx(1.0 - np.max(np.hypot(u[:, 0], u[:, 2])), abs=1e-15)
        assert b.stop_min_gaps[1] == pytest.approx(2.0 + np.min(u[:, 1]), abs=1e-15)
    # model "auto" takes the nonlinear model for a machine with stops
    assert far.simulate(p, 0.2).model == "nonlinear"


def oscillator_with_stop(direction, clearance=1e-3, k_c=1.0e5, c_c=40.0):
    """A translational oscillator: six `components` springs at (±1, 0, 0), (0, ±1, 0), (0, 0, ±1),
    no dampers, no unbalance, a stop at O."""
    ks = 4000.0
    springs = [{"attach": list(p), "components": [ks, ks, ks]}
               for p in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))]
    return tubdrum.Machine.from_dict({
        "tub": {"mass": 50.0, "inertia": [2.0, 2.0, 2.0]},
        "drum": {"mass": 10.0, "inertia": {"transverse": 0.1, "polar": 0.2}},
        "spring": springs,
        "stop": [{"attach": [0.0, 0.0, 0.0], "clearance": clearance, "direction": direction,
                  "stiffness": k_c, "damping": c_c}],
    })


@pytest.mark.parametrize("direction", [[1.0, 0.0, 0.0], "radial"])
def test_energy_lost_per_impact_is_the_contact_dampers(direction):
    """No other damping, U = 0, an initial velocity into the wall: between two samples out of
    contact the energy drops by the work of the contact force, which by the contact law is
    int c_c delta_dot^2 dt over the pushing interval plus the spring energy 1/2 k_c delta_e^2 left in
    the wall where the force k_c delta + c_c delta_dot reaches 0 before delta does (released)."""
    c, k_c, c_c = 1e-3, 1.0e5, 40.0
    m = oscillator_with_stop(direction, c, k_c, c_c)
    mat = m.matrices()
    t_end = 1.0
    t = np.linspace(0.0, t_end, 200_001)
    r = m.simulate(0.0, t_end, t_eval=t, method="dopri5", rtol=1e-11, qdot0=[0.3, 0, 0, 0, 0, 0])
    assert r.model == "nonlinear"
    # pure translation: the energy is exactly quadratic (components springs), rotations stay 0
    assert np.max(np.abs(r.q[:, 3:])) < 1e-12
    energy = 0.5 * np.einsum("ki,ij,kj->k", r.qdot, mat.M, r.qdot) + 0.5 * np.einsum("ki,ij,kj->k", r.q, mat.A, r.q)
    x, v = r.q[:, 0], r.qdot[:, 0]
    d = np.abs(x) if direction == "radial" else x
    vn = np.sign(x) * v if direction == "radial" else v
    delta, delta_dot = d - c, vn
    f = r.stop_forces[:, 0]
    on = f > 0
    # the run's force is the law's, sample by sample
    np.testing.assert_allclose(f[on], k_c * delta[on] + c_c * delta_dot[on], rtol=1e-9, atol=1e-9)
    starts = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    ends = np.flatnonzero(on[:-1] & ~on[1:]) + 1
    assert len(starts) == r.stop_impacts[0] >= 3
    starts = starts[: len(ends)]  # a contact still on at t_end has no loss to compare
    assert r.stop_peak_forces[0] == pytest.approx(np.max(f), rel=1e-3)
    for i0, i1 in zip(starts, ends):
        lost = energy[i0 - 1] - energy[i1]
        sl = slice(i0 - 1, i1 + 1)
        work = np.trapezoid(f[sl] * delta_dot[sl], t[sl])
        # the release point: k_c delta + c_c delta_dot = 0 between the last two samples in contact
        g = k_c * delta + c_c * delta_dot
        a = g[i1 - 1] / (g[i1 - 1] - g[i1])
        delta_e = delta[i1 - 1] + a * (delta[i1] - delta[i1 - 1])
        dd = delta_dot.copy()
        dd[i1] = delta_dot[i1 - 1] + a * (delta_dot[i1] - delta_dot[i1 - 1])
        law = c_c * np.trapezoid(dd[i0:i1 + 1] ** 2, np.r_[t[i0:i1], t[i1 - 1] + a * (t[i1] - t[i1 - 1])]) \
            + 0.5 * k_c * delta_e**2
        assert lost > 0
        # measured: within 8e-5 (work) and 1.3e-4 (law) of the loss; the trapezoid on the samples limits
        assert lost == pytest.approx(work, rel=5e-4)
        assert lost == pytest.approx(law, rel=5e-4)


# ---------------------------------------------------------------- clearance margins

WALL = {**RING, "name": "floor", "attach": [0.1, 0.2, -0.3], "direction": [0.0, 0.2, -1.0], "clearance": 0.02}


def margins_by_definition(m, r, phases=20001):
    """c - (the largest approach of s + Re(u e^{i theta}) towards the wall) on a phase grid, from
    the response's own orbit u = r.at(a) and the static displacement s = p(q_s, a) - a."""
    q_s = np.ascontiguousarray(m.static_equilibrium().q[None, :])
    th = np.linspace(0.0, 2 * np.pi, phases)
    out = []
    for st in m.stops:
        a = st["attach"]
        s = m._native.point_motion(q_s, a.tolist())[0]
        u = np.asarray(r.at(a))
        orbit = s[None, None, :] + np.real(u[:, None, :] * np.exp(1j * th)[None, :, None])  # (k, phases, 3)
        if st["direction"] is None:
            approach = np.max(np.hypot(orbit[..., 0], orbit[..., 2]), axis=1)
        else:
            approach = np.max(orbit @ st["direction"], axis=1)
        out.append(st["clearance"] - approach)
    return np.column_stack(out)


@pytest.mark.parametrize("base", ["reference", "hanging"])
def test_margin_is_the_definition_on_the_response_orbit(base):
    m = with_stops(RING, WALL, base=tubdrum.shipped_machine(base))
    speeds = np.linspace(3.0, 130.0, 90)
    r = m.unbalance_response(speeds)
    c = m.clearance(speeds)
    assert c.model == "linear" and c.margin.shape == (90, 2) and c.stop_names == ["front ring", "floor"]
    ref = margins_by_definition(m, r)
    # the grid's maximum is below the true one by at most R (d theta)^2 / 8 ~ 1e-10 m
    assert np.all(c.margin <= ref + 1e-15)
    np.testing.assert_allclose(c.margin, ref, atol=2e-10, rtol=0)
    np.testing.assert_allclose(c.margin, c.clearance[None, :] - c.static_approach[None, :] - c.excursion, atol=1e-15)
    # a static sag counts: the hanging tub starts closer to its walls
    if base == "hanging":
        assert c.static_approach[0] > 1e-3
    # the response object itself can be measured (the same numbers)
    np.testing.assert_array_equal(m.clearance(response=r).margin, c.margin)


def test_first_contact_speed_is_where_the_margin_crosses_zero():
    m = with_stops({**RING, "clearance": 0.006}, {**WALL, "clearance": 0.5})
    speeds = np.linspace(3.0, 130.0, 128)
    c = m.clearance(speeds)
    w0 = c.first_contact_speed[0]
    assert c.first_contact_speed[1] is None
    i = int(np.argmax(c.margin[:, 0] <= 0))
    assert i > 0 and speeds[i - 1] < w0 <= speeds[i]
    # linear interpolation of the margin between the two speeds: zero at w0 ...
    lam = (w0 - speeds[i - 1]) / (speeds[i] - speeds[i - 1])
    assert (1 - lam) * c.margin[i - 1, 0] + lam * c.margin[i, 0] == pytest.approx(0.0, abs=1e-15)
    # ... and the margin evaluated there is zero to the interpolation's error (second order in the step)
    at = m.clearance([w0]).margin[0, 0]
    assert abs(at) < 0.05 * abs(c.margin[i, 0] - c.margin[i - 1, 0])
    # contact from the first speed on: that speed
    assert with_stops({**RING, "clearance": 1e-9}).clearance(speeds).first_contact_speed[0] == speeds[0]


def test_clearance_names_the_response_model():
    d = tubdrum.reference_machine().to_dict()
    for dm in d["damper"][:2]:
        dm["friction"], dm["mount_stiffness"] = 20.0, 2.0e4
    d["stop"] = [RING]
    m = tubdrum.Machine.from_dict(d)
    speeds = np.linspace(5.0, 125.0, 40)
    assert m.clearance(speeds, model="linear").model == "linear (friction slipping)"
    assert m.clearance(speeds, model="linear", friction="stuck").model == "linear (friction stuck)"
    hb = m.clearance(speeds)  # auto: the harmonic-balance path of a friction machine
    assert hb.model == "harmonic-balance" and hb.margin.shape[1] == 1
    with pytest.raises(tubdrum.ArgumentError, match="model"):
        m.clearance(speeds, model="nonlinear")
    # a machine without stops: an empty result, not an error
    e = tubdrum.reference_machine().clearance(speeds)
    assert e.margin.shape == (40, 0) and e.first_contact_speed == []


def test_time_run_reports_its_smallest_gap_against_the_margin():
    """A linear time run at constant speed, long enough to reach the steady state, closes the gap
    to the steady margin (the linear run sees no wall: the gap may go below zero)."""
    m = with_stops({**RING, "clearance": 0.03})
    w = 40.0
    tr = m.simulate(tubdrum.Profile.constant(w), 20.0, model="linear", t_eval=np.linspace(19.0, 20.0, 4001))
    assert tr.model == "linear"
    c = m.clearance([w])
    assert tr.stop_min_gaps[0] == pytest.approx(c.margin[0, 0], abs=2e-6)


def test_cli_frf_and_simulate_give_a_line_per_stop(tmp_path, capsys):
    import json

    from tubdrum.cli import main

    m = with_stops({**RING, "clearance": 0.008})
    f = tmp_path / "stops.toml"
    f.write_text(m.to_toml())
    assert main(["frf", str(f), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    (row,) = out["stops"]
    assert row["stop"] == "front ring" and row["model"] == "linear"
    assert row["clearance_mm"] == 8.0 and row["smallest_margin_mm"] < 0
    assert 0 < row["first_contact_speed_rpm"] < row["smallest_margin_at_speed_rpm"]
    assert main(["frf", str(f)]) == 0
    assert "front ring" in capsys.readouterr().out
    assert main(["simulate", str(f), "--ramp", "3:300", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "nonlinear"
    (row,) = out["stops"]
    assert row["stop"] == "front ring" and row["impacts"] >= 1 and row["smallest_gap_mm"] < 0 < row["peak_force_n"]
    assert row["first_contact_speed_rpm"] > 0


def test_audit_and_report_show_a_clearance_line_per_stop(tmp_path):
    m = with_stops({**RING, "clearance": 0.008}, {**WALL, "clearance": 0.5})
    au = m.audit()
    c = m.clearance(au.speeds, model="linear")
    np.testing.assert_array_equal(au.clearance.margin, c.margin)
    text = au.summary()
    assert "End stops" in text and "[MISS] stop 'front ring'" in text and "[PASS] stop 'floor'" in text
    js = au.to_json()["stops"]
    assert [s["stop"] for s in js] == ["front ring", "floor"] and js[0]["passed"] is False
    assert js[0]["smallest_margin_mm"] == pytest.approx(1e3 * np.min(c.margin[:, 0]))
    assert tubdrum.reference_machine().audit().to_json()["stops"] == []
    from tubdrum.report import write_report

    page = write_report(m, tmp_path)
    html = page.read_text()
    assert "End stops and clearance" in html and "first contact [rpm]" in html


def test_generalized_alpha_contacts_converge_to_dopri5():
    """Two independent integrators of the same contact problem (the reference machine run up into
    an 8 mm front ring): the fixed step (contact branches frozen per step, active-set) against the
    adaptive dopri5 at rtol 1e-10. Measured: pose differences 7.3e-5, 1.1e-5, 1.9e-6 m at steps of
    1, 0.25 and 0.0625 ms; the peak contact force 220.71 N to 4e-4 at 0.25 ms."""
    m = with_stops({**RING, "clearance": 0.008})
    p = tubdrum.Profile.ramp(3.0, tubdrum.rpm(300))
    te = np.linspace(0.0, 3.0, 30001)
    a = m.simulate(p, 3.0, t_eval=te, method="dopri5", rtol=1e-10)
    b = m.simulate(p, 3.0, t_eval=te, method="generalized-alpha", step=2.5e-4)
    assert a.stop_impacts[0] == b.stop_impacts[0] >= 5
    assert b.stop_peak_forces[0] == pytest.approx(a.stop_peak_forces[0], rel=2e-3)
    assert b.stop_min_gaps[0] == pytest.approx(a.stop_min_gaps[0], abs=2e-6)
    assert np.max(np.abs(b.pose - a.pose)) < 3e-5


def test_a_balanced_run_refuses_stops_and_friction_it_does_not_model():
    d = tubdrum.reference_machine().to_dict()
    d["balancer"] = [{"kind": "ball", "mass": 1.0, "radius": 0.2, "drag": 0.01, "count": 2, "ball_diameter": 0.03}]
    d["stop"] = [RING]
    m = tubdrum.Machine.from_dict(d)
    with pytest.raises(tubdrum.ArgumentError, match="stop"):
        m.simulate(tubdrum.Profile.constant(30.0), 0.5)


def test_plot_contacts_draws_dampers_and_stops():
    import matplotlib

    matplotlib.use("Agg")
    m = with_stops({**RING, "clearance": 0.008})
    tr = m.simulate(tubdrum.Profile.ramp(2.0, 30.0), 2.0)
    fig = tr.plot_contacts()
    assert len(fig.axes) == 2 and len(fig.axes[1].lines) == 1
    assert "impacts" in fig.axes[1].lines[0].get_label()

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

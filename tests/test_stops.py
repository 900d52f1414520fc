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

"""Friction dampers (Jenkins elements) in time: the scenario fields and their errors, the return
mapping, and time runs against independent one-DOF integrators and Den Hartog's solution.
"""

import numpy as np
import pytest

import tubdrum


def friction_machine(friction=40.0, mount=2.0e4, damping=None, base=None):
    d = (base or tubdrum.reference_machine()).to_dict()
    for dm in d["damper"][:2]:
        dm["friction"] = friction
        if mount is not None:
            dm["mount_stiffness"] = mount
        if damping is None:
            dm.pop("damping", None)
        else:
            dm["damping"] = damping
    return tubdrum.Machine.from_dict(d)


def test_friction_fields_round_trip():
    m = friction_machine()
    assert m.has_friction and not tubdrum.reference_machine().has_friction
    assert m.damper_friction == [(40.0, 2.0e4), (40.0, 2.0e4), None]
    assert tubdrum.Machine.from_toml(m.to_toml()).to_dict() == m.to_dict()
    m2 = m.with_changes({"damper[*].friction": 55.0, "damper[0].mount_stiffness": 3.0e4})
    # damper[*] skips the bellows given by components (a slider needs an axis)
    assert m2.damper_friction == [(55.0, 3.0e4), (55.0, 2.0e4), None]
    assert friction_machine(mount=None).damper_friction[0] == (40.0, None)


def test_default_linear_assembly_takes_the_slider_slipping():
    """Slipping: the slider is absent, the dashpot stays; no dashpot and no slider: D loses it."""
    ref = tubdrum.reference_machine()
    same = friction_machine(damping=175.0)
    np.testing.assert_array_equal(same.matrices(20.0).D, ref.matrices(20.0).D)
    np.testing.assert_array_equal(same.matrices(20.0).A, ref.matrices(20.0).A)
    bare = friction_machine()
    d = ref.to_dict()
    for dm in d["damper"][:2]:
        dm["damping"] = 0.0
    np.testing.assert_array_equal(bare.matrices(20.0).D, tubdrum.Machine.from_dict(d).matrices(20.0).D)


@pytest.mark.parametrize(
    "change, path, words",
    [
        ({"friction": -1.0}, r"damper\[0\]\.friction", ">= 0"),
        ({"friction": float("nan")}, r"damper\[0\]\.friction", "finite"),
        ({"friction": 10.0, "mount_stiffness": 0.0}, r"damper\[0\]\.mount_stiffness", "> 0"),
        ({"friction": 10.0, "mount_stiffness": -5.0}, r"damper\[0\]\.mount_stiffness", "> 0"),
        ({"mount_stiffness": 5.0e3}, r"damper\[0\]\.mount_stiffness", "only on a friction damper"),
        ({"friction": 10.0, "length": None}, r"damper\[0\]\.length", "l0"),
        ({"friction": 10.0, "projection": "paper"}, r"damper\[0\]\.projection", "tensor"),
        ({"friction": 10.0, "damping": -3.0}, r"damper\[0\]\.damping", ">= 0"),
    ],
)
def test_bad_friction_damper_names_the_field(change, path, words):
    d = tubdrum.reference_machine().to_dict()
    for k, v in change.items():
        if v is None:
            d["damper"][0].pop(k)
        else:
            d["damper"][0][k] = v
    with pytest.raises(tubdrum.ScenarioError, match=path) as e:
        tubdrum.Machine.from_dict(d)
    assert words in str(e.value)


def test_friction_on_components_is_refused():
    d = tubdrum.reference_machine().to_dict()
    d["damper"][2]["friction"] = 5.0
    with pytest.raises(tubdrum.ScenarioError, match=r"damper\[2\]\.components") as e:
        tubdrum.Machine.from_dict(d)
    assert "axis" in str(e.value)
    d = tubdrum.reference_machine().to_dict()
    d["spring"][0]["friction"] = 5.0
    with pytest.raises(tubdrum.ScenarioError, match=r"spring\[0\]"):
        tubdrum.Machine.from_dict(d)

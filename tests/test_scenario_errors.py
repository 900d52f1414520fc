"""Bad scenarios: each gives a ScenarioError that names the field, never a crash or numbers.

Each case mutates the reference scenario and names the path (prefix) that the message must start with.
"""

import copy
import math

import pytest

import tubdrum
from tubdrum import ScenarioError


def _set(d, path, value):
    keys = path.split(".")
    for k in keys[:-1]:
        if "[" in k:
            name, idx = k[:-1].split("[")
            d = d[name][int(idx)]
        else:
            d = d.setdefault(k, {})
    last = keys[-1]
    if "[" in last:
        name, idx = last[:-1].split("[")
        d[name][int(idx)] = value
    else:
        d[last] = value


def _del(d, path):
    keys = path.split(".")
    for k in keys[:-1]:
        if "[" in k:
            name, idx = k[:-1].split("[")
            d = d[name][int(idx)]
        else:
            d = d[k]
    del d[keys[-1]]


# (case id, mutation, expected path at the start of the message, a word the message must contain)
CASES = [
    ("tub-mass-negative", lambda d: _set(d, "tub.mass", -1.0), "tub.mass", "> 0"),
    ("tub-mass-zero", lambda d: _set(d, "tub.mass", 0.0), "tub.mass", "> 0"),
    ("tub-mass-nan", lambda d: _set(d, "tub.mass", math.nan), "tub.mass", "finite"),
    ("tub-mass-inf", lambda d: _set(d, "tub.mass", math.inf), "tub.mass", "finite"),
    ("tub-mass-string", lambda d: _set(d, "tub.mass", "48 kg"), "tub.mass", "number"),
    ("tub-mass-bool", lambda d: _set(d, "tub.mass", True), "tub.mass", "number"),
    ("tub-mass-missing", lambda d: _del(d, "tub.mass"), "tub.mass", "missing"),
    ("tub-missing", lambda d: _del(d, "tub"), "tub", "missing"),
    ("drum-missing", lambda d: _del(d, "drum"), "drum", "missing"),
    ("tub-inertia-2x3", lambda d: _set(d, "tub.inertia", [[1, 0, 0], [0, 1, 0]]), "tub.inertia", "3x3"),
    ("tub-inertia-2-numbers", lambda d: _set(d, "tub.inertia", [1.0, 2.0]), "tub.inertia", "3"),
    ("tub-inertia-asymmetric", lambda d: _set(d, "tub.inertia", [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]), "tub.inertia", "symmetric"),
    ("tub-inertia-not-pd", lambda d: _set(d, "tub.inertia", [1.0, -1.0, 1.0]), "tub.inertia", "positive definite"),
    ("tub-inertia-triangle", lambda d: _set(d, "tub.inertia", [1.0, 1.0, 3.0]), "tub.inertia", "triangle"),
    ("tub-inertia-nan", lambda d: _set(d, "tub.inertia", [1.0, math.nan, 1.0]), "tub.inertia", "finite"),
    ("drum-mass-negative", lambda d: _set(d, "drum.mass", -0.5), "drum.mass", ">= 0"),
    ("drum-polar-negative", lambda d: _set(d, "drum.inertia.polar", -0.1), "drum.inertia.polar", ">= 0"),
    ("drum-inertia-unknown", lambda d: _set(d, "drum.inertia.polr", 0.1), "drum.inertia.polr", "polar"),
    ("drum-axis-3", lambda d: _set(d, "drum.axis", [0, 0, 0]), "drum.axis", "2 numbers"),
    ("unknown-top-key", lambda d: _set(d, "sprng", []), "sprng", "spring"),
    ("unknown-spring-key", lambda d: _set(d, "spring[0].stifness", 5.0), "spring[0].stifness", "stiffness"),
    ("spring-stiffness-negative", lambda d: _set(d, "spring[1].stiffness", -6000.0), "spring[1].stiffness", ">= 0"),
    ("spring-stiffness-nan", lambda d: _set(d, "spring[1].stiffness", math.nan), "spring[1].stiffness", "finite"),
    ("spring-lateral-negative", lambda d: _set(d, "spring[0].lateral_stiffness", -1.0), "spring[0].lateral_stiffness", ">= 0"),
    ("damper-damping-negative", lambda d: _set(d, "damper[0].damping", -175.0), "damper[0].damping", ">= 0"),
    ("spring-two-directions", lambda d: _set(d, "spring[0].anchor", [0, 0, 1]), "spring[0]", "exactly one"),
    ("spring-components-and-angle", lambda d: _set(d, "spring[2].angle_deg", 45.0), "spring[2]", "exactly one"),
    ("spring-no-direction", lambda d: [_del(d, "spring[0].angle_deg"), _del(d, "spring[0].splay"), _del(d, "spring[0].rotation_deg")], "spring[0]", "direction"),
    ("spring-zero-anchor", lambda d: [_del(d, "spring[0].angle_deg"), _del(d, "spring[0].splay"), _del(d, "spring[0].rotation_deg"),
                                      _set(d, "spring[0].anchor", list(d["spring"][0]["attach"]))], "spring[0].anchor", "zero length"),
    ("spring-bad-projection", lambda d: _set(d, "spring[0].projection", "exact"), "spring[0].projection", "tensor"),
    ("spring-bad-splay", lambda d: _set(d, "spring[0].splay", 0.5), "spring[0].splay", "+1 or -1"),
    ("spring-attach-short", lambda d: _set(d, "spring[0].attach", [0.0, 0.1]), "spring[0].attach", "3 numbers"),
    ("spring-attach-string-entry", lambda d: _set(d, "spring[0].attach", [0.0, "a", 0.1]), "spring[0].attach[1]", "number"),
    ("spring-components-with-stiffness", lambda d: _set(d, "spring[2].stiffness", 100.0), "spring[2].stiffness", "not allowed"),
    ("spring-components-negative", lambda d: _set(d, "spring[2].components", [1.0, -2.0, 3.0]), "spring[2].components", ">= 0"),
    ("spring-missing-stiffness", lambda d: _del(d, "spring[0].stiffness"), "spring[0].stiffness", "required"),
    ("spring-not-a-list", lambda d: _set(d, "spring", {"attach": [0, 0, 0]}), "spring", "[[spring]]"),
    ("paper-with-lateral", lambda d: _set(d, "spring[0].projection", "paper"), "spring[0].lateral_stiffness", "not allowed"),
    ("unbalance-negative", lambda d: _set(d, "unbalance[0].amount", -0.1), "unbalance[0].amount", ">= 0"),
    ("unbalance-mass-without-radius", lambda d: [_del(d, "unbalance[0].amount"), _set(d, "unbalance[0].mass", 1.0)], "unbalance[0].radius", "required"),
    ("unbalance-radius-beyond-drum", lambda d: [_del(d, "unbalance[0].amount"), _set(d, "unbalance[0].mass", 1.0),
                                                _set(d, "unbalance[0].radius", 0.5)], "unbalance[0].radius", "range"),
    ("unbalance-phase-inf", lambda d: _set(d, "unbalance[0].phase_deg", -math.inf), "unbalance[0].phase_deg", "finite"),
    ("probe-point-nan", lambda d: _set(d, "probe[0].point", [0.0, math.nan, 0.3]), "probe[0].point", "finite"),
    ("probe-duplicate", lambda d: d["probe"].append(copy.deepcopy(d["probe"][0])), "probe[1].name", "duplicate"),
    ("operation-speed-reversed", lambda d: _set(d, "operation.speed_rpm", [1200.0, 0.0]), "operation.speed_rpm", "min < max"),
    ("operation-profile-time-backwards", lambda d: _set(d, "operation.profile", [[0, 0], [10, 600], [5, 1200]]), "operation.profile[2]", "increase"),
    ("operation-unknown", lambda d: _set(d, "operation.speed", [0, 1]), "operation.speed", "speed_rpm"),
    ("name-not-string", lambda d: _set(d, "name", 5), "name", "string"),
    ("attach-huge", lambda d: _set(d, "spring[0].attach", [-1e308, 0.0, 0.2]), "spring[0].attach", "too large"),
    ("stiffness-huge", lambda d: _set(d, "spring[1].stiffness", 1e300), "spring[1].stiffness", "too large"),
    ("tub-mass-huge", lambda d: _set(d, "tub.mass", 1e200), "tub.mass", "too large"),
    ("drum-center-huge", lambda d: _set(d, "drum.center", 1e6), "drum.center", "too large"),
    # required data is not defaulted: a drum with mass needs both moments of inertia
    ("drum-polar-missing", lambda d: _del(d, "drum.inertia.polar"), "drum.inertia.polar", "required when drum.mass > 0"),
    ("drum-transverse-missing", lambda d: _del(d, "drum.inertia.transverse"), "drum.inertia.transverse", "required"),
    ("drum-inertia-missing", lambda d: _del(d, "drum.inertia"), "drum.inertia.transverse", "required"),
    # one limit per quantity, named as written in the file
    ("speed-rpm-above-range", lambda d: _set(d, "operation.speed_rpm", [0.0, 1e9]), "operation.speed_rpm[1]", "validated range"),
    ("profile-rpm-above-range", lambda d: _set(d, "operation.profile", [[0, 0], [10, 2e5]]), "operation.profile[1][1]", "validated range"),
    ("profile-too-long", lambda d: _set(d, "operation.profile", [[float(t), 600.0] for t in range(65)]), "operation.profile", "at most 64"),
    ("angle-beyond-turn", lambda d: _set(d, "spring[0].angle_deg", 1e25), "spring[0].angle_deg", "360"),
    ("rotation-beyond-turn", lambda d: _set(d, "damper[0].rotation_deg", -720.0), "damper[0].rotation_deg", "360"),
    ("phase-beyond-turn", lambda d: _set(d, "unbalance[0].phase_deg", 1e300), "unbalance[0].phase_deg", "360"),
    # bounded sizes: refused by length before conversion
    ("profile-list-huge", lambda d: _set(d, "operation.profile", [[0.0, 0.0]] * 5000), "operation.profile", "at most 4096"),
    ("name-huge", lambda d: _set(d, "name", "x" * 100_000), "name", "at most 65536"),
]


@pytest.mark.parametrize("case,mutate,path,word", CASES, ids=[c[0] for c in CASES])
def test_bad_dict_names_field(ref_dict, case, mutate, path, word):
    mutate(ref_dict)
    with pytest.raises(ScenarioError) as ei:
        tubdrum.Machine.from_dict(ref_dict)
    msg = str(ei.value)
    assert msg.startswith(path), f"{case}: message does not start with {path!r}: {msg}"
    assert word.lower() in msg.lower(), f"{case}: {word!r} not in: {msg}"
    assert isinstance(ei.value, ValueError)


def test_error_table_is_large_enough():
    assert len(CASES) >= 25


TOML_CASES = [
    ("nan-written-as-nan", "[tub]\nmass = nan\ninertia = [1.0, 1.0, 1.0]\n[drum]\nmass = 1.0\ninertia = {transverse = 0.1, polar = 0.2}\n", "tub.mass", "finite"),
    ("not-toml", "[tub\nmass = 1", "", "TOML"),
    ("missing-drum", "[tub]\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\n", "drum", "missing"),
    ("inertia-as-string", "[tub]\nmass = 1.0\ninertia = \"big\"\n[drum]\nmass = 1.0\ninertia = {transverse = 0.1, polar = 0.2}\n", "tub.inertia", "3x3"),
    ("spring-as-table", "[tub]\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\n[drum]\nmass = 1.0\ninertia = {transverse = 0.1, polar = 0.2}\n[spring]\nattach = [0,0,0]\n", "spring", "double brackets"),
]


@pytest.mark.parametrize("case,text,path,word", TOML_CASES, ids=[c[0] for c in TOML_CASES])
def test_bad_toml_names_field(tmp_path, case, text, path, word):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ScenarioError) as ei:
        tubdrum.load(f)
    msg = str(ei.value)
    assert msg.startswith(f"{f}: {path}"), msg
    assert word.lower() in msg.lower(), msg


def test_missing_file_is_scenario_error(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read"):
        tubdrum.load(tmp_path / "nope.toml")


def test_binary_file_is_scenario_error(tmp_path):
    f = tmp_path / "bin.toml"
    f.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ScenarioError):
        tubdrum.load(f)


def test_unsupported_python_type(ref_dict):
    ref_dict["tub"]["mass"] = object()
    with pytest.raises(ScenarioError, match=r"^tub.mass: unsupported type"):
        tubdrum.Machine.from_dict(ref_dict)


def test_deep_nesting_refused(ref_dict):
    deep = 1.0
    for _ in range(100):
        deep = [deep]
    ref_dict["name"] = deep
    with pytest.raises(ScenarioError, match="nested"):
        tubdrum.Machine.from_dict(ref_dict)


def test_non_dict_refused():
    with pytest.raises(ScenarioError):
        tubdrum.Machine.from_dict([1, 2, 3])


def test_with_changes_bad_path(ref):
    with pytest.raises(ScenarioError, match=r"^spring\[7\]"):
        ref.with_changes({"spring[7].stiffness": 1.0})
    with pytest.raises(ScenarioError, match=r"^spring\[0\].stiffness"):
        ref.with_changes({"spring[*].stiffness": -1.0})
    with pytest.raises(tubdrum.ArgumentError):
        ref.with_changes({"spring[x].stiffness": 1.0})
    with pytest.raises(ScenarioError, match="did you mean `center`"):
        ref.with_changes({"drum.centre": 0.1})


def test_unknown_key_message_is_punctuated(ref_dict):
    ref_dict["drum"]["centre"] = 0.1
    with pytest.raises(ScenarioError) as ei:
        tubdrum.Machine.from_dict(ref_dict)
    assert str(ei.value) == ("drum.centre: unknown key (did you mean `center`?). "
                             "Allowed here: mass, inertia, axis, center, length, radius.")


def test_huge_value_printed_shortest(ref_dict):
    ref_dict["tub"]["mass"] = 1e300
    with pytest.raises(ScenarioError) as ei:
        tubdrum.Machine.from_dict(ref_dict)
    assert "(got 1e300)" in str(ei.value)


def test_massless_drum_may_omit_its_inertia(ref_dict):
    ref_dict.pop("unbalance")
    ref_dict["drum"] = {"mass": 0.0}
    m = tubdrum.Machine.from_dict(ref_dict)
    assert m.total_mass == ref_dict["tub"]["mass"]


def test_numpy_array_refused_by_size_before_conversion(ref_dict):
    import numpy as np

    ref_dict["operation"]["profile"] = np.zeros((100_000, 2))
    with pytest.raises(ScenarioError, match=r"^operation.profile: .*at most 4096"):
        tubdrum.Machine.from_dict(ref_dict)


@pytest.mark.parametrize("special", ["/dev/zero", "/dev/urandom", "/dev/null"])
def test_devices_refused(special):
    with pytest.raises(ScenarioError, match="a device"):
        tubdrum.load(special)


def test_directory_and_fifo_refused(tmp_path):
    import os

    with pytest.raises(ScenarioError, match="a directory"):
        tubdrum.load(tmp_path)
    os.mkfifo(tmp_path / "p")
    with pytest.raises(ScenarioError, match="FIFO"):
        tubdrum.load(tmp_path / "p")


def test_file_over_1_mib_refused_unread(tmp_path):
    f = tmp_path / "big.toml"
    f.write_text("# " + "x" * (1 << 20) + "\n")
    with pytest.raises(ScenarioError, match="at most 1048576 bytes"):
        tubdrum.load(f)
    with pytest.raises(ScenarioError, match="at most 1048576 bytes"):
        tubdrum.Machine.from_toml(f.read_text())

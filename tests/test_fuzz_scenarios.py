"""Property-based fuzzing of scenario input: random nested dicts and TOML text with wrong
types, missing and extra keys, huge/tiny/negative/NaN/±inf/subnormal numbers, long lists and deep
nesting. Every input either builds a machine whose matrices are finite, or raises ScenarioError —
never another exception, never a crash."""

import copy
import math

import os

import numpy as np
from hypothesis import HealthCheck, given, settings, strategies as st

# `make fuzz` raises the example counts through TUBDRUM_FUZZ_SCALE (1 in `make test`)
SCALE = int(os.environ.get("TUBDRUM_FUZZ_SCALE", "1"))

import tubdrum

REF = tubdrum.reference_machine().to_dict()

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 5e-324, 1e-308, 1e308, -1e308, math.nan, math.inf, -math.inf, 1e-30, 1e30]),
    st.integers(min_value=-(2**70), max_value=2**70),
)
leaves = st.one_of(numbers, st.text(max_size=8), st.booleans(), st.none())
values = st.recursive(leaves, lambda c: st.one_of(st.lists(c, max_size=6), st.dictionaries(st.text(max_size=6), c, max_size=4)),
                      max_leaves=20)


def _paths(d, prefix=()):
    if isinstance(d, dict):
        for k, v in d.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield prefix + (i,)
            yield from _paths(v, prefix + (i,))


PATHS = list(_paths(REF))


def _check(build):
    try:
        m = build()
    except tubdrum.ScenarioError as e:
        assert str(e), "an error must say something"
        return
    mat = m.matrices(speed=10.0)
    for a in (mat.M, mat.A, mat.D, mat.G):
        assert np.all(np.isfinite(a))


@settings(max_examples=300 * SCALE, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(PATHS), values), min_size=1, max_size=4), st.data())
def test_mutated_reference_dicts(mutations, data):
    d = copy.deepcopy(REF)
    for path, v in mutations:
        target = d
        try:
            for k in path[:-1]:
                target = target[k]
            if data.draw(st.booleans()) and isinstance(target, dict):
                target.pop(path[-1], None)  # missing key
            else:
                target[path[-1]] = v
        except (KeyError, IndexError, TypeError):
            continue
    if data.draw(st.booleans()):
        d[data.draw(st.text(min_size=1, max_size=6))] = data.draw(values)  # extra key
    _check(lambda: tubdrum.Machine.from_dict(d))


@settings(max_examples=200 * SCALE, deadline=None)
@given(st.dictionaries(st.text(max_size=8), values, max_size=6))
def test_random_dicts(d):
    _check(lambda: tubdrum.Machine.from_dict(d))


TOML = tubdrum.reference_machine().to_toml()


@settings(max_examples=300 * SCALE, deadline=None)
@given(st.integers(0, len(TOML) - 1), st.integers(0, 20), st.text(max_size=12))
def test_mutated_toml_text(pos, cut, insert):
    text = TOML[:pos] + insert + TOML[pos + cut:]
    _check(lambda: tubdrum.Machine.from_toml(text))


@settings(max_examples=100 * SCALE, deadline=None)
@given(st.binary(max_size=200))
def test_random_bytes_as_file(tmp_path_factory, blob):
    f = tmp_path_factory.mktemp("fz") / "x.toml"
    f.write_bytes(blob)
    _check(lambda: tubdrum.load(f))


def test_long_lists_refused_or_handled():
    d = copy.deepcopy(REF)
    d["spring"] = d["spring"] * 50  # more than the core's fixed capacity
    try:
        tubdrum.Machine.from_dict(d)
    except tubdrum.ScenarioError as e:
        assert "at most" in str(e)
    d = copy.deepcopy(REF)
    d["tub"]["inertia"] = [1.0] * 100000
    try:
        tubdrum.Machine.from_dict(d)
        raise AssertionError("a 100000-entry inertia must be refused")
    except tubdrum.ScenarioError as e:
        assert str(e).startswith("tub.inertia")


# ----------------------------------------------------------------------------- hostile-user classes
SPEEDS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e4, 1e4 + 1e-9, 1e5, 1e300, -0.0, -1.0]))
M = tubdrum.reference_machine()


def _speed_call(kind, w):
    if kind == "response":
        return M.unbalance_response([w])
    if kind == "modes":
        return M.modes(w)
    if kind == "profile":
        return M.simulate(tubdrum.Profile.constant(w), 0.5)
    if kind == "file":
        return M.with_changes({"operation.speed_rpm": [0.0, w]})
    return tubdrum.Profile.ramp(1.0, w)


@settings(max_examples=150 * SCALE, deadline=None)
@given(st.sampled_from(["response", "modes", "profile", "file", "ramp"]), SPEEDS)
def test_speeds_one_limit_on_every_path(kind, w):
    """A speed is accepted on one path exactly when it is on every other (finite, >= 0, within the
    validated range), and a refusal names the field."""
    ok = math.isfinite(w) and w >= 0 and w * (math.pi / 30.0 if kind == "file" else 1.0) <= 1e4
    if kind == "file":
        ok = ok and w > 0  # speed_rpm needs min < max
    try:
        _speed_call(kind, w)
        assert ok, (kind, w)
    except (tubdrum.ArgumentError, tubdrum.ScenarioError) as e:
        assert not ok, (kind, w, str(e))
        assert str(e).split(":")[0] in ("speeds", "speed", "speed_end", "operation.speed_rpm", "operation.speed_rpm[1]"), str(e)


SECTIONS = ["unbalance", "spring", "damper", "probe", "operation"]


@settings(max_examples=40 * SCALE, deadline=None)
@given(st.sets(st.sampled_from(SECTIONS)), st.floats(0.0, 3.0), st.floats(0.0, 3.0))
def test_valid_odd_machines_never_crash(removed, k_scale, h_scale):
    """Valid machines with sections removed and springs/dampers scaled (down to 0): check, audit
    and the unbalance response finish with finite, labelled numbers and warn about rigid-body
    motion when a mode has no stiffness."""
    d = copy.deepcopy(REF)
    for s in removed:
        d.pop(s, None)
    for e in d.get("spring", []):
        for k in ("stiffness", "lateral_stiffness"):
            if k in e:
                e[k] *= k_scale
    for e in d.get("damper", []):
        for k in ("damping", "lateral_damping"):
            if k in e:
                e[k] *= h_scale
        if "components" in e:
            e["components"] = [c * h_scale for c in e["components"]]
    m = tubdrum.Machine.from_dict(d)
    from tubdrum.cli import _check_summary
    import json

    json.dumps(_check_summary(m), allow_nan=False)
    import re

    try:
        au = m.audit()
    except tubdrum.NumericalError as e:
        # without damping the peak search converges onto the resonance itself: a named refusal
        assert "singular" in str(e)
        return
    json.dumps(au.to_json(), allow_nan=False)
    assert not re.search(r"\bnan\b", au.summary(), re.I)
    try:
        r = m.unbalance_response(np.linspace(1.0, m.speed_range[1], 101))
    except tubdrum.NumericalError:
        return  # an undamped resonance hit exactly: refused, not a number
    w = r.warnings
    if m.undamped_modes().rigid_body.any():
        assert any("rigid-body" in x for x in w)


@settings(max_examples=30 * SCALE, deadline=None)
@given(st.integers(4090, 4100), st.sampled_from(["list", "numpy"]))
def test_list_length_bound_is_sharp(n, kind):
    d = copy.deepcopy(REF)
    rows = [[float(t), 600.0] for t in range(n)] if kind == "list" else np.zeros((n, 1))
    d["operation"]["profile"] = rows
    try:
        tubdrum.Machine.from_dict(d)
        raise AssertionError("a profile this long must be refused")
    except tubdrum.ScenarioError as e:
        # at most 4096 entries convert (then the 64-knot capacity refuses them), beyond that the size
        assert ("at most 4096" in str(e)) == (n > 4096), str(e)

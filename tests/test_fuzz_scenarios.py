"""Property-based fuzzing of scenario input (issue 11): random nested dicts and TOML text with wrong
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

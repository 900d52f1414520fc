"""Sweeps and Monte Carlo: equal to a plain loop over with_changes + unbalance_response, bitwise
deterministic across chunk sizes and thread counts, bounded memory, clear errors."""

import hashlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import tubdrum

W = tubdrum.rpm(np.linspace(30.0, 1200.0, 150))
OUT = "front edge top"


def loop_max(m, variants, speeds, output=OUT):
    """The plain loop: one with_changes + unbalance_response per variant, max over speeds."""
    vals, at = [], []
    for v in variants:
        r = m.with_changes(v).unbalance_response(speeds)
        a = np.abs(r.q if output == "q" else r.at(output))
        i = np.argmax(a, axis=0)
        vals.append(a[i, np.arange(a.shape[1])])
        at.append(speeds[i])
    return np.array(vals), np.array(at)


def test_grid_equals_loop(ref):
    changes = {"drum.center": [0.0, 0.045, 0.09], "spring[0].rotation_deg": [0.0, 3.0], "unbalance[0].phase_deg": [0, 90]}
    sw = ref.sweep(changes, W)
    assert len(sw.variants) == 12 and sw.variants[1] == {"drum.center": 0.0, "spring[0].rotation_deg": 0.0, "unbalance[0].phase_deg": 90}
    vals, at = loop_max(ref, sw.variants, W)
    np.testing.assert_allclose(sw.values, vals, rtol=1e-12)
    np.testing.assert_array_equal(sw.at_speed, at)


def test_star_paths_change_the_entries_that_set_the_field(ref):
    # the reference's bellows is given by components: [*] leaves it alone
    sw = ref.sweep({"spring[*].rotation_deg": [0.0, 1.5, 3.0], "damper[*].damping": [150.0, 200.0]}, W, output="q")
    expanded = [{"spring[0].rotation_deg": v["spring[*].rotation_deg"], "spring[1].rotation_deg": v["spring[*].rotation_deg"],
                 "damper[0].damping": v["damper[*].damping"], "damper[1].damping": v["damper[*].damping"]}
                for v in sw.variants]
    vals, at = loop_max(ref, expanded, W, "q")
    np.testing.assert_allclose(sw.values, vals, rtol=1e-12)
    np.testing.assert_array_equal(sw.at_speed, at)


def test_vector_values_slow_path_and_explicit_rows_equal_loop(ref):
    # explicit variants (zipped, not a grid), a whole vector value, and a string (slow path)
    variants = [
        {"spring[0].attach": [-0.2, 0.02, 0.22], "spring[0].projection": "tensor", "drum.length": 0.2},
        {"spring[0].attach": [-0.2, 0.05, 0.22], "spring[0].projection": "tensor", "drum.length": 0.3},
        {"spring[0].attach": [-0.2, 0.05, 0.22], "spring[0].projection": "paper", "drum.length": 0.3},
    ]
    paper = {"spring[0].lateral_stiffness": 0.0}
    variants = [dict(v, **paper) for v in variants]
    sw = ref.sweep(variants, W)
    vals, at = loop_max(ref, variants, W)
    np.testing.assert_allclose(sw.values, vals, rtol=1e-12)
    # the same numbers with the fast path only
    fast = ref.sweep([{"spring[0].attach[1]": y, **paper} for y in (0.02, 0.05)], W)
    np.testing.assert_allclose(fast.values, vals[:2], rtol=1e-12)


def test_reduce_at_a_speed_and_full(ref):
    changes = {"drum.center": [0.0, 0.09]}
    w0 = tubdrum.rpm(1200.0)
    at = ref.sweep(changes, W, reduce=w0)
    full = ref.sweep(changes, W, reduce=None)
    assert full.values.shape == (2, len(W), 3) and full.values.dtype == complex
    for i, v in enumerate(at.variants):
        r = ref.with_changes(v)
        np.testing.assert_allclose(at.values[i], np.abs(r.unbalance_response([w0]).at(OUT)[0]), rtol=1e-12)
        np.testing.assert_allclose(full.values[i], r.unbalance_response(W).at(OUT), rtol=1e-12)
    np.testing.assert_array_equal(ref.sweep(changes, W, reduce=("at", w0)).values, at.values)


def test_full_too_large_is_refused_up_front(ref):
    big = {"drum.center": np.linspace(0, 0.09, 100), "unbalance[0].phase_deg": np.linspace(0, 360, 100)}
    with pytest.raises(tubdrum.ResourceError, match="GB"):
        ref.sweep(big, np.linspace(1, 120, 10_000), reduce=None)


def test_monte_carlo_equals_loop_and_is_reproducible(ref):
    dist = {"unbalance[0].amount": ("uniform", 0.0, 0.3), "unbalance[0].phase_deg": ("uniform", 0.0, 360.0),
            "spring[*].stiffness": ("normal_relative", 0.10), "drum.center": ("choice", [0.0, 0.09])}
    mc = ref.monte_carlo(40, dist, W, seed=7)
    assert mc.values.shape == (40, 3)
    assert set(mc.samples) == {"unbalance[0].amount", "unbalance[0].phase_deg", "spring[0].stiffness",
                               "spring[1].stiffness", "drum.center"}
    # [*] draws each entry independently, around its own value
    assert not np.array_equal(mc.samples["spring[0].stiffness"], mc.samples["spring[1].stiffness"])
    vals, _ = loop_max(ref, list(mc.variants), W)
    np.testing.assert_allclose(mc.values, vals, rtol=1e-12)
    again = ref.monte_carlo(40, dist, W, seed=7, chunk=3, threads=1)
    np.testing.assert_array_equal(again.values, mc.values)
    other = ref.monte_carlo(40, dist, W, seed=8)
    assert not np.array_equal(other.values, mc.values)
    # statistics helpers
    p = mc.percentile([50, 95])
    assert p.shape == (2, 3) and np.all(p[0] <= p[1])
    lim = float(np.median(mc.values[:, 0]))
    assert mc.exceed_probability(lim)[0] == pytest.approx(np.mean(mc.values[:, 0] > lim))
    assert np.all(mc.exceed_probability(10.0) == 0.0)


def test_monte_carlo_prefix_is_stable_across_sample_counts(ref):
    # block-wise seeding: the first block's samples do not depend on how many blocks follow
    dist = {"unbalance[0].amount": ("normal", 0.15, 0.02)}
    a = ref.monte_carlo(10, dist, W[:10], seed=3)
    b = ref.monte_carlo(5000, dist, W[:10], seed=3)
    np.testing.assert_array_equal(a.samples["unbalance[0].amount"], b.samples["unbalance[0].amount"][:10])
    np.testing.assert_array_equal(a.values, b.values[:10])


@pytest.mark.parametrize("chunk, threads", [(1, 1), (5, 2), (1000, None), (0, 3)])
def test_sweep_bitwise_same_whatever_chunk_and_threads(ref, chunk, threads):
    changes = {"drum.center": np.linspace(0, 0.09, 7), "spring[0].rotation_deg": np.linspace(0, 3, 5)}
    base = ref.sweep(changes, W)
    other = ref.sweep(changes, W, chunk=chunk, threads=threads)
    np.testing.assert_array_equal(base.values, other.values)
    np.testing.assert_array_equal(base.at_speed, other.at_speed)


_CHILD = r"""
import hashlib, sys, numpy as np, tubdrum
m = tubdrum.reference_machine()
w = tubdrum.rpm(np.linspace(30, 1200, 300))
mc = m.monte_carlo(300, {"unbalance[0].amount": ("uniform", 0.0, 0.3), "spring[*].stiffness": ("normal_relative", 0.1),
                         "drum.center": ("uniform", 0.0, 0.09)}, w, seed=11, chunk=int(sys.argv[1]))
print(hashlib.sha256(mc.values.tobytes() + mc.at_speed.tobytes()).hexdigest())
"""


def test_monte_carlo_bitwise_same_across_rayon_thread_counts():
    digests = set()
    for threads, chunk in (("1", 1), ("2", 17), ("3", 0)):
        env = dict(os.environ, RAYON_NUM_THREADS=threads)
        out = subprocess.run([sys.executable, "-c", _CHILD, str(chunk)], env=env, capture_output=True, text=True,
                             timeout=120, check=True)
        digests.add(out.stdout.strip())
    assert len(digests) == 1


def test_sweep_output_q_and_point(ref):
    changes = {"drum.center": [0.0, 0.09]}
    q = ref.sweep(changes, W, output="q")
    assert q.values.shape == (2, 6) and q.directions[3] == "alpha"
    p = ref.sweep(changes, W, output=ref.probes[OUT].tolist())
    np.testing.assert_array_equal(p.values, ref.sweep(changes, W).values)


def test_invalid_variant_names_itself(ref):
    with pytest.raises(tubdrum.ScenarioError, match=r"spring\[0\].stiffness.*variant 1"):
        ref.sweep({"spring[0].stiffness": [6000.0, -1.0]}, W)
    with pytest.raises(tubdrum.ScenarioError, match="stifness"):
        ref.sweep({"spring[0].stifness": [6000.0]}, W)


@pytest.mark.parametrize("kwargs, match", [
    (dict(output="back edge"), "output"),
    (dict(output=[0.0, 1.0]), "output"),
    (dict(reduce="mean"), "reduce"),
    (dict(reduce=-1.0), "reduce"),
    (dict(chunk=-1), "chunk"),
    (dict(threads=0), "threads"),
])
def test_sweep_bad_arguments(ref, kwargs, match):
    with pytest.raises(tubdrum.ArgumentError, match=match):
        ref.sweep({"drum.center": [0.0]}, W, **kwargs)


def test_sweep_and_mc_bad_inputs(ref):
    with pytest.raises(tubdrum.ArgumentError, match="speeds"):
        ref.sweep({"drum.center": [0.0]}, [np.nan])
    with pytest.raises(tubdrum.ArgumentError, match="speeds"):
        ref.sweep({"drum.center": [0.0]}, [])
    with pytest.raises(tubdrum.ArgumentError, match="empty"):
        ref.sweep({"drum.center": []}, W)
    with pytest.raises(tubdrum.ArgumentError, match="changes"):
        ref.sweep({"drum.center": 0.1}, W)
    with pytest.raises(NotImplementedError, match="dask.distributed.Client"):
        ref.sweep({"drum.center": [0.0]}, W, client=object())
    with pytest.raises(tubdrum.ArgumentError, match="samples"):
        ref.monte_carlo(0, {"drum.center": ("uniform", 0, 1)}, W)
    with pytest.raises(tubdrum.ArgumentError, match="uniform"):
        ref.monte_carlo(5, {"drum.center": ("uniform", 1.0)}, W)
    with pytest.raises(tubdrum.ArgumentError, match="expected"):
        ref.monte_carlo(5, {"drum.center": ("gamma", 1.0, 2.0)}, W)
    with pytest.raises(tubdrum.ArgumentError, match="no probe entry"):
        ref.monte_carlo(5, {"probe[*].stiffness": ("normal_relative", 0.1)}, W)
    with pytest.raises(tubdrum.ArgumentError, match="normal_relative"):
        ref.monte_carlo(5, {"drum.radius": ("normal_relative", 0.1), "unbalance[0].axial": ("normal_relative", 0.1)}, W)


FAST_PATHS = [
    ("tub.mass", [40.0, 55.0]),
    ("drum.mass", [5.0, 12.0]),
    ("drum.inertia.transverse", [0.1, 0.3]),
    ("drum.inertia.polar", [0.2, 0.9]),
    ("drum.axis", [[0.01, -0.02], [0.0, 0.03]]),
    ("drum.axis[1]", [-0.01, 0.02]),
    ("drum.center", [-0.05, 0.07]),
    ("unbalance[1].amount", [0.05, 0.2]),
    ("unbalance[*].axial", [-0.03, 0.06]),
    ("unbalance[0].phase_deg", [10, 200.0]),
    ("spring[0].stiffness", [2000.0, 7000.0]),
    ("spring[0].lateral_stiffness", [0.0, 300.0]),
    ("spring[0].anchor", [[0.1, 0.1, 0.9], [-0.2, 0.0, 0.8]]),
    ("spring[0].anchor[2]", [0.7, 1.0]),
    ("spring[1].angle_deg", [45.0, 80.0]),
    ("spring[1].splay", [-1.0, 1.0]),
    ("spring[1].rotation_deg", [-5.0, 4.0]),
    ("spring[2].components", [[100.0, 200.0, 300.0], [900.0, 800.0, 700.0]]),
    ("spring[2].components[1]", [150.0, 2500.0]),
    ("spring[*].attach[0]", [-0.1, 0.12]),
    ("damper[1].attach", [[0.1, 0.2, -0.2], [-0.1, -0.1, 0.1]]),
    ("damper[0].damping", [50.0, 400.0]),
    ("probe[0].point", [[0.1, 0.2, 0.3], [0.0, -0.2, 0.25]]),
    ("probe[0].point[1]", [0.1, 0.4]),
]


@pytest.mark.parametrize("path, values", FAST_PATHS)
def test_every_fast_path_field_equals_with_changes(path, values):
    """Each compiled spec patch gives exactly the machine with_changes builds (random machine
    with anchors, angles and components)."""
    from conftest import random_machine_dict

    d = random_machine_dict(np.random.default_rng(5))
    d["probe"] = [{"name": "p", "point": [0.05, 0.1, 0.2]}]
    m = tubdrum.Machine.from_dict(d)
    w = np.linspace(1.0, 120.0, 60)
    sw = m.sweep({path: values}, w, output="p")
    vals, at = loop_max(m, sw.variants, w, "p")
    np.testing.assert_allclose(sw.values, vals, rtol=1e-12)
    np.testing.assert_array_equal(sw.at_speed, at)

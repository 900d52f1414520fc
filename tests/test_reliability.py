"""Reliability: determinism across runs and thread counts, thread safety under
concurrent calls, bounded resources, no panic across the boundary."""

import concurrent.futures as cf
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import tubdrum
from tubdrum.transient import Profile

SPEEDS = tubdrum.rpm(np.linspace(20.0, 1200.0, 400))


def _work(m):
    """A bundle of analyses whose outputs must be bit-identical wherever they run."""
    cb = m.campbell(np.linspace(0.0, tubdrum.rpm(1200.0), 201))
    r = m.unbalance_response(SPEEDS)
    sw = m.sweep({"drum.center": [0.0, 0.03, 0.09], "spring[*].rotation_deg": [0.0, 3.0]}, SPEEDS)
    tr = m.simulate(Profile.ramp(2.0, tubdrum.rpm(300.0)), 2.0)
    return {
        "campbell": np.nan_to_num(cb.frequencies_hz).tobytes().hex(),
        "critical": np.asarray(cb.critical_speeds).tobytes().hex(),
        "response": r.q.tobytes().hex(),
        "forces": r.support_forces.tobytes().hex(),
        "sweep": np.asarray(sw.values).tobytes().hex(),
        "sim": tr.q.tobytes().hex(),
    }


SCRIPT = """
import json, sys
sys.path.insert(0, {tests!r})
import tubdrum
from test_reliability import _work
print(json.dumps(_work(tubdrum.reference_machine())))
"""


def _in_subprocess(threads):
    env = {**os.environ, "RAYON_NUM_THREADS": str(threads)}
    code = SCRIPT.format(tests=os.path.dirname(__file__))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True, timeout=300)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_bit_identical_across_runs_and_thread_counts(ref):
    here = _work(ref)
    assert _work(ref) == here, "two runs in one process differ"
    one = _in_subprocess(1)
    two = _in_subprocess(2)
    for key in here:
        assert one[key] == two[key], f"{key}: RAYON_NUM_THREADS=1 and 2 differ"
        assert one[key] == here[key], f"{key}: subprocess and this process differ"


def test_concurrent_calls_from_python_threads(ref):
    serial = _work(ref)
    other = ref.with_changes({"drum.center": 0.05})
    serial_other = _work(other)
    with cf.ThreadPoolExecutor(max_workers=4) as pool:
        futures = [pool.submit(_work, ref if i % 2 == 0 else other) for i in range(8)]
        results = [f.result(timeout=300) for f in futures]
    for i, res in enumerate(results):
        assert res == (serial if i % 2 == 0 else serial_other), f"call {i} differs under concurrency"


def test_long_calls_release_the_gil(ref):
    # While a long Rust call runs in one thread, another Python thread keeps running.
    import threading
    import time

    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=ticker)
    t.start()
    try:
        t0 = time.perf_counter()
        ref.sweep({"drum.center": np.linspace(0.0, 0.09, 2000)}, tubdrum.rpm(np.linspace(20, 1200, 1000)))
        t1 = time.perf_counter()
    finally:
        stop.set()
        t.join()
    during = [x for x in ticks if t0 < x < t1]
    # the ticker would be starved (0 ticks) if the call held the GIL; free, it ticks about every
    # 1 ms (slower on a loaded machine, hence the generous 10 %)
    free = (t1 - t0) / 0.001
    assert len(during) >= max(3, 0.1 * free), (len(during), t1 - t0)


def test_absurd_requests_are_refused_up_front(ref):
    with pytest.raises(tubdrum.ResourceError, match=r"\d"):
        ref.sweep({"drum.center": np.linspace(0.0, 0.09, 100_000)}, tubdrum.rpm(np.linspace(20, 1200, 10_000)), reduce=None)
    with pytest.raises(tubdrum.ResourceError):
        ref.simulate(Profile.constant(tubdrum.rpm(1200.0)), 1e9)


def test_results_are_finite_or_errors(ref):
    # an undamped machine driven exactly at its resonance: an error or a finite flagged result, never NaN
    d = {
        "tub": {"mass": 10.0, "inertia": [1.0, 1.0, 1.0]},
        "drum": {"mass": 0.0},
        "unbalance": [{"amount": 0.01}],
        "spring": [{"attach": [0.0, 0.0, 0.0], "components": [1000.0, 1000.0, 1000.0]},
                   {"attach": [0.0, 0.0, 0.5], "components": [500.0, 500.0, 500.0]},
                   {"attach": [0.5, 0.5, 0.0], "components": [500.0, 500.0, 500.0]}],
    }
    m = tubdrum.Machine.from_dict(d)
    w_res = 2 * np.pi * m.undamped_modes().frequencies_hz
    for w in w_res:
        try:
            r = m.unbalance_response(np.array([w]))
        except tubdrum.NumericalError as e:
            assert "singular" in str(e).lower() or "resonance" in str(e).lower()
            continue
        assert np.all(np.isfinite(r.q))


@pytest.mark.parametrize("call", ["modes", "campbell", "unbalance_response", "sweep"])
def test_speeds_beyond_the_validated_range_are_refused(ref, call):
    from tubdrum.units import MAX_SPEED

    w = 10 * MAX_SPEED
    with pytest.raises(tubdrum.ArgumentError, match="validated range"):
        if call == "modes":
            ref.modes(w)
        elif call == "campbell":
            ref.campbell(np.array([0.0, w]))
        elif call == "unbalance_response":
            ref.unbalance_response(np.array([1.0, w]))
        else:
            ref.sweep({"drum.center": [0.0]}, np.array([1.0, w]))
    # the edge of the range itself is computed, finite
    assert np.all(np.isfinite(ref.unbalance_response(np.array([MAX_SPEED])).q))

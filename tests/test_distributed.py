"""Sweeps and Monte Carlo on a dask.distributed cluster: equal to a plain loop, bitwise
equal to the embedded engine whatever the workers, blocks, chunks and threads; a worker killed
mid-run loses nothing; a real error fails the call naming the sample. Every server listens on
loopback, is bounded in time and is shut down by its fixture."""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import tubdrum

distributed = pytest.importorskip("distributed")

W = tubdrum.rpm(np.linspace(30.0, 1200.0, 120))
OUT = "front edge top"
DIST = {"unbalance[0].amount": ("uniform", 0.0, 0.3), "unbalance[0].phase_deg": ("uniform", 0.0, 360.0),
        "spring[*].stiffness": ("normal_relative", 0.10), "drum.center": ("choice", [0.0, 0.09])}
GRID = {"drum.center": np.linspace(0, 0.09, 5), "spring[*].rotation_deg": [0.0, 1.5, 3.0]}
TIMEOUT = 60


def _cluster(n_workers):
    cluster = distributed.LocalCluster(n_workers=n_workers, processes=True, threads_per_worker=1,
                                       dashboard_address=None, host="127.0.0.1", scheduler_port=0,
                                       silence_logs=40, env={"RAYON_NUM_THREADS": "1"},
                                       # the scheduler's HTTP routes (no dashboard) on a free loopback port
                                       scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    client = distributed.Client(cluster, timeout=TIMEOUT)
    client.wait_for_workers(n_workers, timeout=TIMEOUT)
    return cluster, client


def _close(cluster, client):
    client.close(timeout=TIMEOUT)
    cluster.close(timeout=TIMEOUT)


@pytest.fixture(scope="module")
def client1():
    cluster, client = _cluster(1)
    yield client
    _close(cluster, client)


@pytest.fixture(scope="module")
def client2():
    cluster, client = _cluster(2)
    yield client
    _close(cluster, client)


def loop_max(m, variants, speeds, output=OUT):
    vals, at = [], []
    for v in variants:
        a = np.abs(m.with_changes(v).unbalance_response(speeds).at(output))
        i = np.argmax(a, axis=0)
        vals.append(a[i, np.arange(3)])
        at.append(speeds[i])
    return np.array(vals), np.array(at)


def same(a, b):
    np.testing.assert_array_equal(a.values, b.values)
    if a.at_speed is not None or b.at_speed is not None:
        np.testing.assert_array_equal(a.at_speed, b.at_speed)


def test_machine_pickles_as_its_scenario(ref):
    import pickle

    m = pickle.loads(pickle.dumps(ref))
    assert m.to_toml() == ref.to_toml()
    np.testing.assert_array_equal(m.unbalance_response(W).q, ref.unbalance_response(W).q)


def test_cluster_sweep_and_monte_carlo_equal_a_plain_loop(ref, client2):
    sw = ref.sweep(GRID, W, client=client2, block=4)
    expanded = [{"drum.center": v["drum.center"], "spring[0].rotation_deg": v["spring[*].rotation_deg"],
                 "spring[1].rotation_deg": v["spring[*].rotation_deg"]} for v in sw.variants]
    vals, at = loop_max(ref, expanded, W)
    np.testing.assert_allclose(sw.values, vals, rtol=1e-12)
    np.testing.assert_array_equal(sw.at_speed, at)
    mc = ref.monte_carlo(30, DIST, W, seed=4, client=client2, block=7)
    vals, at = loop_max(ref, list(mc.variants), W)
    np.testing.assert_allclose(mc.values, vals, rtol=1e-12)
    np.testing.assert_array_equal(mc.at_speed, at)


@pytest.mark.parametrize("engine, block, chunk, threads", [
    ("1 worker", None, 0, None),
    ("1 worker", 999, 7, 1),
    ("2 workers", None, 0, None),
    ("2 workers", 1000, 3, 2),     # tasks straddle the random blocks of 4096 samples
    ("2 workers", 5000, 0, 1),     # one task over two random blocks
])
def test_bitwise_same_as_embedded_whatever_workers_blocks_chunks(ref, client1, client2, engine, block, chunk, threads):
    client = client1 if engine == "1 worker" else client2
    n = 5000
    base = ref.monte_carlo(n, DIST, W[::4], seed=21)
    other = ref.monte_carlo(n, DIST, W[::4], seed=21, client=client, block=block, chunk=chunk, threads=threads)
    same(base, other)
    for q in base.samples:
        np.testing.assert_array_equal(base.samples[q], other.samples[q])
    # grids, explicit variants, a value at a speed, every amplitude
    same(ref.sweep(GRID, W), ref.sweep(GRID, W, client=client, block=block, chunk=chunk, threads=threads))
    rows = [{"spring[0].attach[1]": y, "spring[0].projection": p, "spring[0].lateral_stiffness": 0.0} for y in (0.02, 0.05) for p in ("tensor", "paper")]
    same(ref.sweep(rows, W, output="q"), ref.sweep(rows, W, output="q", client=client, block=block or 1))
    w0 = tubdrum.rpm(1000.0)
    same(ref.sweep(GRID, W, reduce=w0), ref.sweep(GRID, W, reduce=w0, client=client, block=block))
    same(ref.sweep(GRID, W, reduce=None), ref.sweep(GRID, W, reduce=None, client=client, block=block))


def test_concurrent_callers_share_one_client(ref, client2):
    """Several Python threads submitting sweeps and Monte Carlo runs through one Client at once, on a
    shared Machine and on separate ones: each gets exactly its own embedded result (no task of one
    call lands in another's result, no state shared between calls)."""
    import concurrent.futures as cf

    other = ref.with_changes({"drum.center": 0.05})
    jobs = [
        (ref, "sweep", GRID), (other, "sweep", GRID), (ref, "mc", 11), (other, "mc", 12),
        (ref, "sweep", {"drum.center": [0.0, 0.02, 0.04, 0.06]}), (ref, "mc", 13),
    ]

    def run(job, client):
        m, kind, arg = job
        if kind == "sweep":
            return m.sweep(arg, W, client=client, block=2)
        return m.monte_carlo(40, DIST, W, seed=arg, client=client, block=9)

    expected = [run(j, None) for j in jobs]
    with cf.ThreadPoolExecutor(max_workers=len(jobs)) as pool:
        got = list(pool.map(lambda j: run(j, client2), jobs, timeout=4 * TIMEOUT))
    for i, (a, b) in enumerate(zip(expected, got)):
        np.testing.assert_array_equal(a.values, b.values, err_msg=f"job {i} ({jobs[i][1]})")
        np.testing.assert_array_equal(a.at_speed, b.at_speed, err_msg=f"job {i} ({jobs[i][1]})")


def test_string_choices_take_the_rows_path_on_a_cluster(ref, client2):
    dist = {"spring[0].projection": ("choice", ["tensor", "paper"]), "unbalance[0].amount": ("uniform", 0.0, 0.3),
            "spring[0].lateral_stiffness": ("choice", [0.0])}
    same(ref.monte_carlo(50, dist, W, seed=2), ref.monte_carlo(50, dist, W, seed=2, client=client2, block=9))


def test_a_worker_killed_mid_run_loses_nothing(ref):
    """Kill one of two worker processes while a Monte Carlo run is in progress: the scheduler runs
    its tasks again on the other (or the restarted) worker; the result equals the undisturbed run."""
    n, w = 20_000, tubdrum.rpm(np.linspace(30.0, 1200.0, 600))
    dist = {"unbalance[0].amount": ("uniform", 0.0, 0.3), "spring[*].stiffness": ("normal_relative", 0.10)}
    kw = dict(seed=5, block=400, threads=1)
    expected = ref.monte_carlo(n, dist, w, **kw)
    cluster, client = _cluster(2)
    try:
        pids = client.run(os.getpid)
        box = {}

        def work():
            try:
                box["result"] = ref.monte_carlo(n, dist, w, client=client, progress=False, **kw)
            except BaseException as e:  # noqa: BLE001 - handed to the test thread
                box["error"] = e

        t = threading.Thread(target=work, daemon=True)
        t.start()
        # wait until tasks have finished and the victim is busy with one
        deadline = time.monotonic() + TIMEOUT
        victim = None
        while time.monotonic() < deadline and t.is_alive():
            done = client.run_on_scheduler(
                lambda dask_scheduler: sum(1 for ts in dask_scheduler.tasks.values() if ts.state == "memory"))
            busy = [a for a, keys in client.processing().items() if keys and a in pids]
            if done >= 3 and busy:
                victim = busy[0]
                break
            time.sleep(0.05)
        assert victim is not None and t.is_alive(), "the run ended before a worker could be killed"
        os.kill(pids[victim], signal.SIGKILL)
        t.join(TIMEOUT)
        assert not t.is_alive(), "the run did not finish after the worker was killed"
        assert "error" not in box, box.get("error")
        mc = box["result"]
        assert mc.values.shape == (n, 3) and np.all(np.isfinite(mc.values))
        same(mc, expected)
    finally:
        _close(cluster, client)


def test_real_errors_fail_the_call_naming_the_sample(ref, client2):
    # an invalid machine drawn by a sample: the same error as the embedded engine, with the global index
    # (seed 2: sample 4181 is the first with a negative stiffness, past the first random block)
    dist = {"spring[0].stiffness": ("normal", 6000.0, 1800.0)}
    with pytest.raises(tubdrum.ScenarioError) as emb:
        ref.monte_carlo(6000, dist, W, seed=2)
    with pytest.raises(tubdrum.ScenarioError, match=r"spring\[0\]\.stiffness: must be >= 0.*in sample 4181 ") as dsk:
        ref.monte_carlo(6000, dist, W, seed=2, client=client2, block=500)
    assert str(dsk.value) == str(emb.value)
    # a bad change path
    with pytest.raises(tubdrum.ScenarioError, match="sprng"):
        ref.sweep({"sprng[0].stiffness": [1.0, 2.0]}, W, client=client2)
    with pytest.raises(tubdrum.ScenarioError, match=r"variant 7 \(spring\[0\]\.stiffness = -1"):
        ref.sweep({"spring[0].stiffness": [6000.0] * 7 + [-1.0, 5.0]}, W, client=client2, block=2)
    # the cluster is still usable afterwards
    same(ref.sweep(GRID, W), ref.sweep(GRID, W, client=client2))
    with pytest.raises(NotImplementedError, match="dask.distributed.Client"):
        ref.monte_carlo(5, dist, W, client=object())
    with pytest.raises(tubdrum.ArgumentError, match="block"):
        ref.sweep(GRID, W, client=client2, block=0)
    with pytest.raises(tubdrum.ResourceError, match="GB"):
        ref.sweep({"drum.center": np.linspace(0, 0.09, 100), "unbalance[0].phase_deg": np.linspace(0, 360, 100)},
                  np.linspace(1, 120, 10_000), reduce=None, client=client2)


def test_import_and_embedded_engine_never_import_dask():
    code = ("import sys, numpy as np, tubdrum; m = tubdrum.reference_machine(); "
            "m.monte_carlo(20, {'unbalance[0].amount': ('uniform', 0, 0.3)}, np.linspace(1, 100, 20)); "
            "m.sweep({'drum.center': [0.0, 0.1]}, np.linspace(1, 100, 20)); "
            "print(sorted(k for k in sys.modules if k.split('.')[0] in ('dask', 'distributed')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=TIMEOUT, check=True)
    assert out.stdout.strip() == "[]"


def test_cli_montecarlo_on_a_scheduler(client2):
    addr = client2.scheduler.address
    assert addr.startswith("tcp://127.0.0.1:")
    args = [sys.executable, "-m", "tubdrum", "montecarlo", "reference", "--samples", "300", "--seed", "3",
            "--vary", "unbalance[0].amount=uniform(0,0.3)", "--vary", "spring[*].stiffness=normal_relative(0.1)",
            "--limit-mm", "5", "--json"]
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    emb = subprocess.run(args, capture_output=True, text=True, timeout=TIMEOUT, env=env)
    dsk = subprocess.run(args + ["--scheduler", addr], capture_output=True, text=True, timeout=TIMEOUT, env=env)
    assert emb.returncode == 0, emb.stderr
    assert dsk.returncode == 0, dsk.stderr
    a, b = json.loads(emb.stdout), json.loads(dsk.stdout)
    assert a == b and a["samples"] == 300 and len(a["exceed_probability"]) == 3

"""Benchmark: a Monte Carlo of 10^5 samples x 10^3 speeds on the reference machine,

- embedded (client=None) with 1 and with 2 rayon threads (the scaling of the in-process engine);
- on a 2-worker LocalCluster (processes, 1 Dask thread and 1 rayon thread per worker): the cost of
  Dask (task shipping, the redraw of each task's samples, gathering) against embedded with 2 threads.

Every run's values are checked bitwise equal to the first. The load average is printed before and
after: the machine is shared, so the figures are only as good as it was quiet.

    .venv/bin/python benches/py_distributed.py [--samples 100000] [--speeds 1000] [--repeat 1] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

import tubdrum
from tubdrum.distributed import default_block
from tubdrum.sweep import MC_BLOCK

DIST = {"unbalance[0].amount": ("uniform", 0.0, 0.3), "unbalance[0].phase_deg": ("uniform", 0.0, 360.0),
        "spring[*].stiffness": ("normal_relative", 0.10)}


def timed(fn, repeat):
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--speeds", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=1, help="best of N per configuration")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    m = tubdrum.reference_machine()
    w = tubdrum.rpm(np.linspace(30.0, 1400.0, args.speeds))
    n = args.samples
    rows, ref = [], None
    load = {"before": os.getloadavg()}

    def record(name, secs, mc, extra=""):
        nonlocal ref
        if ref is None:
            ref = mc
        same = bool(np.array_equal(mc.values, ref.values) and np.array_equal(mc.at_speed, ref.at_speed))
        rows.append({"engine": name, "seconds": secs, "variant_speeds_per_s": n * len(w) / secs,
                     "bitwise_equal": same, "note": extra})
        if not args.json:
            print(f"{name:<44} {secs:8.2f} s  {n * len(w) / secs / 1e6:7.2f} M variant-speeds/s  "
                  f"bitwise equal: {same}  {extra}", flush=True)

    for threads in (1, 2):
        secs, mc = timed(lambda: m.monte_carlo(n, DIST, w, seed=0, threads=threads), args.repeat)
        record(f"embedded, {threads} thread{'s' if threads > 1 else ''}", secs, mc)

    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None,
                      host="127.0.0.1", scheduler_port=0, silence_logs=40, env={"RAYON_NUM_THREADS": "1"},
                      scheduler_kwargs={"dashboard_address": "127.0.0.1:0"}) as cluster, Client(cluster) as client:
        client.wait_for_workers(2, timeout=60)
        start = time.perf_counter() - t0
        # warm the workers (import of tubdrum, first task) outside the timing
        m.monte_carlo(100, DIST, w[:10], client=client, progress=False)
        for block in (None, 1000):
            secs, mc = timed(lambda: m.monte_carlo(n, DIST, w, seed=0, client=client, block=block, progress=False),
                             args.repeat)
            nb = -(-n // (block or default_block(client, n, MC_BLOCK)))
            record(f"LocalCluster 2 workers x 1 thread, block={block}", secs, mc,
                   f"({nb} tasks; cluster start {start:.1f} s, not counted)")
    load["after"] = os.getloadavg()
    if args.json:
        print(json.dumps({"samples": n, "speeds": len(w), "load": load, "runs": rows}, indent=2))
    else:
        print(f"load average (1, 5, 15 min) before {tuple(round(x, 2) for x in load['before'])}, "
              f"after {tuple(round(x, 2) for x in load['after'])}; {os.cpu_count()} cores")
    return 0 if all(r["bitwise_equal"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())

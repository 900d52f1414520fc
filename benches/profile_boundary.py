"""Where the time of the Python-facing calls goes, measured piece by piece in one process.

Run: .venv/bin/python benches/profile_boundary.py [--repeat N]. Prints, for the reference machine:

- unbalance_response at 10⁴ speeds: the whole Python call, the bare binding call
  (`_core.unbalance_response`), the Python wrapper's own work (speed checks and copy), a 1-speed
  call (the fixed cost), and the NumPy copy of a (10⁴, 6) complex array (the cost of one extra
  pass over the result);
- the run-up 0 → 1200 rpm in 20 s: each method's time and, where reported, its RHS count;
- Campbell at 1000 speeds: the whole call against the bare mode arrays (eigen-solves only).

Times are medians of `--repeat` runs; the load (`uptime`) is printed before and after, since the
machine is shared. Ratios between rows are the steadier figures.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import time

import numpy as np

import tubdrum
from tubdrum import _core
from tubdrum.harmonic import as_speeds


def med(f, n):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def fmt(t):
    return f"{t * 1e6:9.1f} µs" if t < 1e-2 else f"{t * 1e3:9.2f} ms"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=51)
    ap.add_argument("--only", choices=["harmonic", "transient", "campbell"], default=None)
    a = ap.parse_args()
    n = a.repeat
    print("load before:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    m = tubdrum.shipped_machine("reference")
    if a.only in (None, "harmonic"):
        w = np.linspace(1.0, 130.0, 10_000)
        ws = as_speeds(w)
        nat = m._native
        m.unbalance_response(w)
        rows = {
            "m.unbalance_response(w), 10⁴ speeds": med(lambda: m.unbalance_response(w), n),
            "_core.unbalance_response (binding only)": med(lambda: _core.unbalance_response(nat, ws, None, supports=False), n),
            "as_speeds(w) (wrapper's check + copy)": med(lambda: as_speeds(w), n),
            "m.unbalance_response([w0]), 1 speed": med(lambda: m.unbalance_response(w[:1]), n),
            "_core.unbalance_response, 1 speed": med(lambda: _core.unbalance_response(nat, ws[:1], None, supports=False), n),
        }
        q = _core.unbalance_response(nat, ws, None, supports=False)["q"]
        rows["np.copy of q (10⁴, 6) complex"] = med(lambda: q.copy(), n)
        print("\n## unbalance_response (reference machine)")
        for k, v in rows.items():
            print(f"{k:48s} {fmt(v)}   {v / 1e4 * 1e9:7.1f} ns/speed")
    if a.only in (None, "transient"):
        print("\n## run-up 0 → 1200 rpm in 20 s, 20001 outputs (the benchmark's case)")
        t_eval = np.linspace(0.0, 20.0, 20001)
        prof = tubdrum.Profile.ramp(20.0, tubdrum.rpm(1200.0))
        probe = m.probes["front edge top"]
        ref = m.simulate(prof, 20.0, t_eval=t_eval, method="dopri5", rtol=1e-12).at(probe)
        for method, rtol in [("dopri5", 1e-8), ("dopri5", 3e-8), ("dop853", 1e-6), ("dop853", 3e-7), ("dop853", 1e-7)]:
            run = lambda: m.simulate(prof, 20.0, t_eval=t_eval, method=method, rtol=rtol)
            try:
                r = run()
            except tubdrum.ArgumentError as e:  # a method this build does not have
                print(f"{method} rtol={rtol:g}: {e}")
                continue
            err = np.max(np.abs(r.at(probe) - ref)) / np.max(np.abs(ref))
            t = med(run, max(5, n // 3))
            print(f"{method:8s} rtol={rtol:<6g} {fmt(t)}  error {err:.1e}  {r.n_rhs} RHS, {r.n_steps} steps "
                  f"({t / r.n_rhs * 1e9:.0f} ns per RHS, all included)")
        # the same run: the whole call against the binding alone (the rest: the Python result's
        # own work, e.g. its linearity checks)
        import inspect

        src = inspect.getsource(tubdrum.transient.simulate)
        print("  (simulate's binding call:", "_core.transient_simulate" in src, ")")
        nat = m._native
        kw = dict(t_eval=t_eval, method="dopri5", rtol=1e-8)
        whole = med(lambda: m.simulate(prof, 20.0, **kw), max(5, n // 3))
        args = (nat, prof.kind, prof._points, 20.0, t_eval, "dopri5", 1e-8, None, None, 0.9,
                None, None, False, "auto") if hasattr(prof, "kind") and hasattr(prof, "points") else None
        if args is not None:
            try:
                bare = med(lambda: _core.transient_simulate(*args), max(5, n // 3))
                print(f"{'simulate (whole) / _core.transient_simulate':48s} {fmt(whole)} / {fmt(bare)}")
            except Exception as e:  # noqa: BLE001 - the binding's signature moved
                print("binding alone not timed:", e)
    if a.only in (None, "campbell"):
        print("\n## campbell, 1000 speeds")
        sp = np.linspace(0.0, 130.0, 1000)
        c = lambda: m.campbell(sp)
        c()
        print(f"{'m.campbell(speeds)':48s} {fmt(med(c, n))}")
    print("load after:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())


if __name__ == "__main__":
    main()

"""Harmonic balance against reaching the same steady states by time integration.

    .venv/bin/python benches/harmonic_balance.py              # 1000 speeds, 5 sampled time runs of 40 s
    .venv/bin/python benches/harmonic_balance.py --settle 20 --samples 3

1. The harmonic-balance path of the shipped friction machine over 1000 speeds from 30 to 1200 rpm
   (one Rust call: continuation, a Newton solve at every speed, Hill stability at every point):
   best of R repeats; the cost per path point and per continuation step.
2. The multi-harmonic balance of the large-motion model (`--harmonics`, default 7) over
   `--multi-speeds` of those speeds (default 300): its cost per point, once (it takes seconds).
3. The same steady states by tubdrum's own time integration (the nonlinear model with the Jenkins
   return mapping, generalized-alpha, default step): constant-speed runs from rest of `--settle`
   seconds (40 s: the tests' runs, after which the slipping states agree with an 80 s run to 0.1 %)
   at `--samples` speeds spread over the range; the mean wall time per run times 1000 is the
   extrapolated cost of the 1000 steady states (one run per speed; a sweep in time could not be
   shorter without leaving steady state, and would not follow the unstable branches at all).
Figures are printed (and --json); nothing is asserted (timings are not tests). Run it on a quiet
machine: the ratio is the point, and other users' load only ever adds time.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import tubdrum


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--speeds", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--settle", type=float, default=40.0, help="simulated seconds per constant-speed run")
    ap.add_argument("--samples", type=int, default=5, help="sampled speeds for the time runs")
    ap.add_argument("--harmonics", type=int, default=7, help="harmonics of the multi-harmonic balance")
    ap.add_argument("--multi-speeds", type=int, default=300, help="speeds of the multi-harmonic balance")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()

    m = tubdrum.shipped_machine("friction")
    w = tubdrum.rpm(np.linspace(30.0, 1200.0, a.speeds))
    m.unbalance_response(w[:50], model="harmonic-balance")  # warm-up
    best, r = np.inf, None
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        r = m.unbalance_response(w, model="harmonic-balance")
        best = min(best, time.perf_counter() - t0)
    n = len(r.path_speeds)

    wm = tubdrum.rpm(np.linspace(30.0, 1200.0, a.multi_speeds))
    t0 = time.perf_counter()
    rm = m.unbalance_response(wm, model="harmonic-balance", harmonics=a.harmonics)
    multi_wall = time.perf_counter() - t0
    n_multi = len(rm.path_speeds)

    sample = tubdrum.rpm(np.linspace(60.0, 1200.0, a.samples))
    walls = []
    for ws in sample:
        t0 = time.perf_counter()
        m.simulate(tubdrum.Profile.constant(float(ws)), a.settle, model="nonlinear", t_eval=np.array([a.settle]))
        walls.append(time.perf_counter() - t0)
    per_run = float(np.mean(walls))
    extrapolated = per_run * a.speeds
    out = {
        "machine": m.name, "speeds": a.speeds, "path_points": n, "continuation_steps": r.steps,
        "rejected_steps": r.rejected, "newton_iterations": r.newton_iterations,
        "hb_wall_s": best, "hb_per_point_us": best / n * 1e6, "hb_per_step_us": best / max(r.steps, 1) * 1e6,
        "time_runs_sampled_rpm": (sample * 30 / np.pi).round(1).tolist(), "settle_s": a.settle,
        "time_run_wall_s": walls, "time_per_run_s": per_run, "time_extrapolated_s": extrapolated,
        "ratio": extrapolated / best,
        "multi_harmonics": a.harmonics, "multi_speeds": a.multi_speeds, "multi_points": n_multi,
        "multi_skipped": int(rm.skipped_speeds.size), "multi_wall_s": multi_wall,
        "multi_per_point_ms": multi_wall / max(n_multi, 1) * 1e3,
        "multi_ratio_to_time_runs": per_run / (multi_wall / max(n_multi, 1)),
    }
    if a.json:
        print(json.dumps(out, indent=1))
    else:
        print(f"harmonic balance, {a.speeds} speeds 30-1200 rpm on {m.name!r}: {best * 1e3:.1f} ms (best of "
              f"{a.repeats}); {n} path points, {r.steps} continuation steps ({r.rejected} rejected), "
              f"{r.newton_iterations} Newton iterations; {out['hb_per_point_us']:.0f} us per point, "
              f"{out['hb_per_step_us']:.1f} us per step")
        print(f"time integration, {a.samples} constant-speed runs of {a.settle:g} s from rest at "
              f"{', '.join(f'{v:.0f}' for v in out['time_runs_sampled_rpm'])} rpm: "
              f"{', '.join(f'{v:.2f}' for v in walls)} s; mean {per_run:.2f} s per steady state")
        print(f"extrapolated to {a.speeds} steady states: {extrapolated:.0f} s; harmonic balance is "
              f"{out['ratio']:.0f}x faster")
        print(f"multi-harmonic balance of the large-motion model, {a.harmonics} harmonics, {a.multi_speeds} speeds: "
              f"{multi_wall:.1f} s, {n_multi} points ({out['multi_skipped']} not converged), "
              f"{out['multi_per_point_ms']:.1f} ms per point: {out['multi_ratio_to_time_runs']:.1f}x faster than a "
              f"{a.settle:g} s time run per steady state")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The cabinet's cost: the 12-coordinate unbalance response against the 6-coordinate one on the
same tub, and the walking check over a full speed range. Not a test: nothing passes or fails on
a time; the numbers are ratios measured in one process.

Run:  .venv/bin/python benches/cabinet.py [--repeat 7] [--json OUT.json]

- unbalance response over 10⁴ speeds (0-1200 rpm): ``hanging`` (6 coordinates, the tub on
  supports fixed to the ground) against ``cabinet`` (12 coordinates: the same tub in its cabinet
  on four feet); both with gravity, both through ``Machine.unbalance_response`` (one Rust call,
  the GIL released, q only: forces are computed on first use). The target is a ratio below 3.
- the same with the foot and support forces read (the second Rust call);
- the walking check (``Machine.walking``) over 0-1200 rpm with 400 and 4000 speeds: the response,
  the minimum over a revolution per foot and speed, the yaw margin, and the refined crossings.

Each figure is the median of ``--repeat`` runs after one warm-up.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import numpy as np

import tubdrum


def timed(fn, repeat):
    fn()  # warm-up: thread pool, caches
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return statistics.median(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", help="write the figures to this file")
    args = ap.parse_args(argv)
    six = tubdrum.shipped_machine("hanging")
    twelve = tubdrum.shipped_machine("cabinet")
    w = tubdrum.rpm(np.linspace(1.0, 1200.0, 10_000))
    t6 = timed(lambda: six.unbalance_response(w), args.repeat)
    t12 = timed(lambda: twelve.unbalance_response(w), args.repeat)
    t12f = timed(lambda: twelve.unbalance_response(w).foot_forces, args.repeat)
    t6f = timed(lambda: six.unbalance_response(w).support_forces, args.repeat)
    walk = {}
    for n in (400, 4000):
        ws = tubdrum.rpm(np.linspace(0.0, 1200.0, n))
        walk[n] = timed(lambda ws=ws: twelve.walking(ws), max(3, args.repeat // 2))
    res = {
        "threads": os.cpu_count(),
        "response_10k_speeds_s": {"6": t6, "12": t12, "ratio": t12 / t6},
        "response_per_speed_ns": {"6": t6 / len(w) * 1e9, "12": t12 / len(w) * 1e9},
        "with_forces_per_speed_ns": {"6 (support forces)": t6f / len(w) * 1e9,
                                     "12 (foot and support forces)": t12f / len(w) * 1e9},
        "walking_s": {f"{n} speeds": t for n, t in walk.items()},
    }
    print(f"unbalance response, 10^4 speeds: 6 coordinates {t6 * 1e3:.2f} ms ({t6 / len(w) * 1e9:.0f} ns/speed), "
          f"12 coordinates {t12 * 1e3:.2f} ms ({t12 / len(w) * 1e9:.0f} ns/speed): ratio {t12 / t6:.2f}")
    print(f"  with forces read: 6 coordinates {t6f / len(w) * 1e9:.0f} ns/speed, 12 coordinates "
          f"{t12f / len(w) * 1e9:.0f} ns/speed (ratio {t12f / t6f:.2f})")
    for n, t in walk.items():
        print(f"walking check over 0-1200 rpm, {n} speeds: {t * 1e3:.1f} ms ({t / n * 1e6:.1f} us/speed)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(res, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Python-side benchmark of the steady-state response, with the NumPy comparison in the same run.

    .venv/bin/python benches/py_harmonic.py            # all: kernel vs NumPy, 10^5 x 10^3 sweep
    .venv/bin/python benches/py_harmonic.py --no-sweep

1. 10 000 speeds on the reference machine, one thread (RAYON_NUM_THREADS=1 in a child process):
   - tubdrum, q only (`_core.sweep`, one variant, every speed kept): the batched kernel + conversion;
   - tubdrum `unbalance_response` (q, support forces, totals);
   - fully vectorised NumPy: Z stacked (N, 6, 6) complex from m.matrices(), `numpy.linalg.solve`.
   Best of R interleaved repeats each (other users' load only ever adds time); ratio NumPy / tubdrum.
2. 10^5 variants (drum.center x spring[*].rotation_deg grid) x 10^3 speeds, max over speeds at the
   front-edge probe, all threads: wall time and the child's peak resident memory (ru_maxrss,
   includes the interpreter and numpy).
Figures are printed; nothing is asserted (timings are not tests).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

CHILD_KERNEL = r"""
import json, time, numpy as np, tubdrum
from tubdrum import _core
m = tubdrum.reference_machine()
N, R = 10_000, int(__import__("sys").argv[1])
w = np.ascontiguousarray(tubdrum.rpm(np.linspace(0.5, 1200.0, N)))
mat = m.matrices()
F1 = m.forcing(1.0)  # F/omega^2
def numpy_solve(w):
    G1 = m.matrices(speed=1.0).G  # G(omega) = omega * G(1)
    Z = (mat.A[None] - (w**2)[:, None, None] * mat.M[None]
         + 1j * w[:, None, None] * (w[:, None, None] * G1[None] + mat.D[None]))
    return np.linalg.solve(Z, ((w**2)[:, None] * F1[None, :])[..., None])[..., 0]
def kernel_only(w):
    return _core.sweep(m._native, ["drum.center"], w, output="q", reduce="full", rows=[[0.0]])["full"][0]
FUNCS = (("tubdrum_q_only", kernel_only), ("tubdrum_unbalance_response", m.unbalance_response),
         ("numpy_stacked_solve", numpy_solve))
def timings():
    # interleaved repeats: every contender sees the same background load
    t = {name: [] for name, _ in FUNCS}
    for _ in range(R):
        for name, f in FUNCS:
            t0 = time.perf_counter(); f(w); t[name].append(time.perf_counter() - t0)
    return t
ref = numpy_solve(w)
assert np.allclose(kernel_only(w), ref, rtol=1e-9, atol=1e-15)
assert np.allclose(m.unbalance_response(w).q, ref, rtol=1e-9, atol=1e-15)
out = {}
for name, t in timings().items():
    out[name] = {"best_ns_per_speed": min(t) / N * 1e9, "median_ns_per_speed": float(np.median(t)) / N * 1e9}
print(json.dumps(out))
"""

CHILD_SWEEP = r"""
import json, resource, time, numpy as np, tubdrum
m = tubdrum.reference_machine()
w = tubdrum.rpm(np.linspace(10.0, 1200.0, 1000))
changes = {"drum.center": np.linspace(0.0, 0.09, 400), "spring[*].rotation_deg": np.linspace(0.0, 3.0, 250)}
t0 = time.perf_counter()
sw = m.sweep(changes, w, output="front edge top", reduce="max")
t = time.perf_counter() - t0
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"variants": len(sw), "speeds": len(w), "seconds": t, "peak_rss_mb": rss,
                  "threads": __import__("os").environ.get("RAYON_NUM_THREADS", "all")}))
"""


def child(code, env_extra, *args):
    env = dict(os.environ, **env_extra)
    out = subprocess.run([sys.executable, "-c", code, *args], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--no-sweep", action="store_true")
    a = ap.parse_args()
    k = child(CHILD_KERNEL, {"RAYON_NUM_THREADS": "1"}, str(a.repeats))
    print("10 000 speeds, reference machine, one thread (best / median of", a.repeats, "):")
    for name, v in k.items():
        print(f"  {name:30s} {v['best_ns_per_speed']:8.1f} ns/speed   (median {v['median_ns_per_speed']:.1f})")
    ratio = k["numpy_stacked_solve"]["best_ns_per_speed"] / k["tubdrum_q_only"]["best_ns_per_speed"]
    ratio2 = k["numpy_stacked_solve"]["best_ns_per_speed"] / k["tubdrum_unbalance_response"]["best_ns_per_speed"]
    print(f"  NumPy / tubdrum: {ratio:.1f}x (q only), {ratio2:.1f}x (unbalance_response with support forces)")
    if not a.no_sweep:
        s = child(CHILD_SWEEP, {})
        print(f"sweep {s['variants']} variants x {s['speeds']} speeds, max at the front edge, threads={s['threads']}: "
              f"{s['seconds']:.2f} s, peak RSS {s['peak_rss_mb']:.0f} MB")


if __name__ == "__main__":
    main()

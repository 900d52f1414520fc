"""Ctrl-C during a long call: the call stops within a fraction of a second with
KeyboardInterrupt, and the machine gives bit-identical results afterwards (no corrupt state).

Each case runs in a subprocess that sends itself SIGINT while the call runs: a KeyboardInterrupt
that arrived after the call had finished would surface outside the `try` and fail the script, so a
pass means the call itself was interrupted. The calls are sized to take 1-20 s uninterrupted.
"""

import json
import subprocess
import sys

import pytest

SCRIPT = r"""
import json, os, signal, threading, time
import numpy as np
import tubdrum
from tubdrum.transient import Profile

# Python's own Ctrl-C handler, even when the test runner was started with SIGINT ignored (a shell
# starts background jobs that way, and Python then installs no handler of its own)
signal.signal(signal.SIGINT, signal.default_int_handler)

m = tubdrum.reference_machine()
speeds = np.linspace(1.0, tubdrum.rpm(1200.0), 1000)
CASES = {
    # 2e5 variants x 1000 speeds: about 16 s on one core
    "sweep": (lambda: m.sweep({"drum.center": np.linspace(-0.05, 0.05, 200000)}, speeds),
              lambda: m.sweep({"drum.center": [0.0, 0.03]}, speeds).values),
    # 1.5e5 speeds: about 1.4 s on two cores
    "campbell": (lambda: m.campbell(np.linspace(0.0, 130.0, 150000)),
                 lambda: m.campbell(np.linspace(0.0, 130.0, 300)).frequencies_hz),
    # 6e7 Newmark steps: about 15 s
    "simulate": (lambda: m.simulate(Profile.ramp(60.0, tubdrum.rpm(1200.0)), 60.0, t_eval=np.array([0.0, 60.0]),
                                    method="newmark", step=1e-6),
                 lambda: m.simulate(Profile.ramp(1.0, tubdrum.rpm(300.0)), 1.0).q),
}
long_call, small_call = CASES[CASE]
before = small_call()
threading.Timer(DELAY, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
t0 = time.perf_counter()
try:
    long_call()
    outcome = "finished"
except KeyboardInterrupt:
    outcome = "interrupted"
latency = time.perf_counter() - t0 - DELAY
after = small_call()
print(json.dumps(dict(outcome=outcome, latency=latency,
                      same=bool(np.array_equal(np.nan_to_num(before), np.nan_to_num(after))))))
"""


@pytest.mark.parametrize("case,delay", [("sweep", 0.3), ("campbell", 0.1), ("simulate", 0.3)])
def test_ctrl_c_stops_a_long_call_cleanly(case, delay):
    p = subprocess.run([sys.executable, "-c", f"CASE = {case!r}\nDELAY = {delay!r}\n" + SCRIPT], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-3000:]
    r = json.loads(p.stdout.strip().splitlines()[-1])
    assert r["outcome"] == "interrupted", r
    # the poll runs every 20 ms and the work checks between variants / speeds / 4096 steps; a
    # generous bound (the uninterrupted calls take seconds) that still proves it stopped early
    assert r["latency"] < 1.0, r
    assert r["same"], "results changed after an interrupted call"

"""Benchmark (not a test): the reference machine's Campbell diagram over 1000 speeds, tubdrum
through Python (binding overhead included) against plain NumPy/SciPy implementations.

Run:  .venv/bin/python benches/py_modal.py [--speeds 1000] [--repeat 7] [--rounds 5]

The host is shared (2 cores, other jobs): the NumPy eig loop and tubdrum's Campbell are timed in
alternation, ``--rounds`` times, best of each over all rounds, and the load average is printed,
so the ratio compares like with like.

Before/after of the 12×12 eigenvalue routine (same reference machine, 1000 speeds, 2 threads):
- before (nalgebra ``Schur::try_new``, per-speed Vec allocations, MAC with 72 M·φ products per
  speed): 9.8 ms vs 48.7 ms numpy eig loop (5.0×) on a quiet host; 28.2 ms vs 68.3 ms (2.4×) at
  load 2.5;
- after (``tubdrum_core::eigen12`` Hessenberg + Francis double-shift QR, no Q; array null
  vectors; fixed-capacity per-speed modes; MAC on precomputed M·φ): see the printed figures.

Compared, in one run on the same machine (best of ``--repeat``):
- ``numpy eig loop``: ``numpy.linalg.eig`` of the 12×12 state matrix [[0, I], [−M⁻¹A, −M⁻¹(G+D)]]
  at every speed, keeping Im λ > 0 sorted by |λ| (no tracking): the floor of any NumPy version;
- ``numpy campbell``: the same plus the work tubdrum does: mass-weighted MAC tracking between
  neighbouring speeds and critical speeds refined with ``scipy.optimize.brentq`` on the tracked branch;
- ``tubdrum campbell``: ``m.campbell(speeds)`` (default Schur solver), all cores; also with
  ``solver="faer"`` and with ``RAYON_NUM_THREADS=1`` (a subprocess) for the single-core figure.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np


def best_of(fn, repeat):
    ts = []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return min(ts), out


def numpy_modes(Minv_A, Minv_D, Minv_G1, w):
    S = np.zeros((12, 12))
    S[:6, 6:] = np.eye(6)
    S[6:, :6] = -Minv_A
    S[6:, 6:] = -(Minv_D + w * Minv_G1)
    lam, vec = np.linalg.eig(S)
    keep = lam.imag > 1e-12 * np.abs(lam)
    lam, vec = lam[keep], vec[:6, keep]
    order = np.argsort(np.abs(lam))
    return lam[order], vec[:, order]


def numpy_eig_loop(mat, speeds):
    Minv = np.linalg.inv(mat["M"])
    a, d, g = Minv @ mat["A"], Minv @ mat["D"], Minv @ mat["G1"]
    return [numpy_modes(a, d, g, w)[0] for w in speeds]


def numpy_campbell(mat, speeds, harmonic=1.0):
    from scipy.optimize import brentq

    M = mat["M"]
    Minv = np.linalg.inv(M)
    a, d, g = Minv @ mat["A"], Minv @ mat["D"], Minv @ mat["G1"]

    def mac(p, Q):  # p (6,), Q (6, n)
        mp = M @ p
        num = np.abs(np.conj(Q).T @ mp) ** 2
        return num / (np.real(np.vdot(p, mp)) * np.real(np.einsum("in,ij,jn->n", np.conj(Q), M, Q)))

    lam0, vec0 = numpy_modes(a, d, g, speeds[0])
    n = len(lam0)
    lams = np.full((len(speeds), n), np.nan + 0j)
    shapes = np.zeros((len(speeds), 6, n), complex)
    lams[0], shapes[0] = lam0, vec0
    for s in range(1, len(speeds)):
        lam, vec = numpy_modes(a, d, g, speeds[s])
        table = np.array([mac(shapes[s - 1][:, b], vec) for b in range(n)])
        for _ in range(n):  # greedy assignment by largest MAC
            b, c = np.unravel_index(np.argmax(table), table.shape)
            lams[s, b], shapes[s][:, b] = lam[c], vec[:, c]
            table[b, :] = -1
            table[:, c] = -1
    crit = []
    gval = lams.imag - harmonic * speeds[:, None]
    for b in range(n):
        for s in np.nonzero(np.sign(gval[1:, b]) != np.sign(gval[:-1, b]))[0]:
            ref = shapes[s][:, b]

            def f(w):
                lam, vec = numpy_modes(a, d, g, w)
                return lam[int(np.argmax(mac(ref, vec)))].imag - harmonic * w

            crit.append(brentq(f, speeds[s], speeds[s + 1], xtol=1e-14, rtol=1e-12))
    return lams, sorted(crit)


def tubdrum_only(n_speeds, repeat, solver):
    import tubdrum

    m = tubdrum.reference_machine()
    speeds = np.linspace(0.0, tubdrum.rpm(1200.0), n_speeds)
    m.campbell(speeds, solver=solver)  # warm-up (thread pool)
    t, cb = best_of(lambda: m.campbell(speeds, solver=solver), repeat)
    return t, cb


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--speeds", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--only-tubdrum", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.only_tubdrum:
        t, _ = tubdrum_only(args.speeds, args.repeat, "schur")
        print(json.dumps({"t": t}))
        return

    import tubdrum

    m = tubdrum.reference_machine()
    speeds = np.linspace(0.0, tubdrum.rpm(1200.0), args.speeds)
    mm = m.matrices()
    mat = {"M": mm.M, "A": mm.A, "D": mm.D, "G1": m.matrices(speed=1.0).G}

    load0 = os.getloadavg()
    # Alternate the two headline timings so that both see the same load.
    t_eig, t_td = float("inf"), float("inf")
    m.campbell(speeds)  # warm-up (thread pool)
    for _ in range(args.rounds):
        t, _ = best_of(lambda: numpy_eig_loop(mat, speeds), max(1, args.repeat // 2))
        t_eig = min(t_eig, t)
        t, cb = best_of(lambda: m.campbell(speeds), args.repeat)
        t_td = min(t_td, t)
    t_np, (lams_np, crit_np) = best_of(lambda: numpy_campbell(mat, speeds), max(1, args.repeat // 2))
    t_faer, cbf = tubdrum_only(args.speeds, args.repeat, "faer")
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    one = subprocess.run([sys.executable, __file__, "--only-tubdrum", "--speeds", str(args.speeds),
                          "--repeat", str(args.repeat)], env=env, capture_output=True, text=True, check=True)
    t_one = json.loads(one.stdout.strip().splitlines()[-1])["t"]

    # Same answers?
    np.testing.assert_allclose(np.sort(cb.eigenvalues, axis=1), np.sort(lams_np, axis=1), rtol=1e-9)
    np.testing.assert_allclose(cb.critical_speeds, crit_np, rtol=1e-9)

    load1 = os.getloadavg()
    print(f"reference machine, Campbell over {args.speeds} speeds, best of {args.rounds} rounds x {args.repeat} "
          f"({os.cpu_count()} logical CPUs, load average {load0[0]:.2f} -> {load1[0]:.2f}):")
    rows = [("numpy eig loop (no tracking, no roots)", t_eig), ("numpy/scipy full Campbell (eig + MAC + brentq)", t_np),
            ("tubdrum campbell, schur, all cores", t_td), ("tubdrum campbell, schur, 1 thread", t_one),
            ("tubdrum campbell, faer, all cores", t_faer)]
    for name, t in rows:
        print(f"  {name:<48} {1e3 * t:9.2f} ms")
    print(f"  ratio numpy eig loop / tubdrum (all cores)       {t_eig / t_td:9.1f}x")
    print(f"  ratio numpy full Campbell / tubdrum (all cores)  {t_np / t_td:9.1f}x")
    print(f"  ratio numpy full Campbell / tubdrum (1 thread)   {t_np / t_one:9.1f}x")
    print(f"  critical speeds agree to 1e-9: {len(crit_np)} roots")


if __name__ == "__main__":
    main()

"""Benchmark: the reference run-up (0 -> 1200 rpm linearly in 20 s) in tubdrum against SciPy.

Run:  .venv/bin/python benches/py_transient.py [--out DIR] [--quick]

- Reference solution: tubdrum "dopri5" at rtol 1e-13, checked against SciPy DOP853 at rtol 1e-12.
- Error of a run: max over the 2001 output times (every 10 ms) and the six coordinates of
  |q - q_ref|, divided by max |q_ref| (relative to the peak).
- SciPy baseline: solve_ivp(method="DOP853") with the strongest NumPy right-hand side we could
  write: M^-1 products precomputed, the forcing split into cos/sin parts (from m.forcing_at), so one
  call costs a handful of 6x6 matrix-vector products.
- Work-precision: every method at several tolerances (adaptive) or steps (fixed), time = best of
  `repeat` runs in the same process. Writes transient_work_precision.csv and .png to --out.
- Headline: the time of each to reach 1e-6 relative error at the peak (the loosest tolerance in the
  sweep that does), and their ratio.
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from pathlib import Path

import numpy as np

import tubdrum
from tubdrum import Profile


def best_time(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def scipy_rhs(m, w_end, t_ramp):
    m0 = m.matrices(0.0, 0.0)
    Mi = np.linalg.inv(m0.M)
    MA, MD = Mi @ m0.A, Mi @ m0.D
    MG1 = Mi @ m.matrices(1.0, 0.0).G
    MK = Mi @ (m.matrices(0.0, 1.0).A - m0.A)
    # Q = w²(cosθ P0 + sinθ P1) + ẇ(sinθ P0 − cosθ P1) + ẇ Qd  (docs/theory.md forcing, linear in cos/sin)
    P0 = Mi @ m.forcing_at(0.0, 1.0, 0.0)
    P1 = Mi @ m.forcing_at(np.pi / 2, 1.0, 0.0)
    Qd = Mi @ m.forcing_at(0.0, 0.0, 1.0) + P1
    acc = w_end / t_ramp

    def f(t, z):
        q, v = z[:6], z[6:]
        w = acc * t
        th = 0.5 * acc * t * t
        c, s = np.cos(th), np.sin(th)
        a = (w * w * c + acc * s) * P0 + (w * w * s - acc * c) * P1 + acc * Qd - MD @ v - MA @ q - w * (MG1 @ v) - acc * (MK @ q)
        return np.concatenate((v, a))

    return f


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(Path(__file__).parent / "results"))
    ap.add_argument("--quick", action="store_true", help="fewer points and repeats")
    args = ap.parse_args()
    from scipy.integrate import solve_ivp

    m = tubdrum.reference_machine()
    p = Profile.from_machine(m)
    (t0, _), (t1, n1) = p.points[0], p.points[-1]
    t_end = float(t1)
    t_eval = np.linspace(0.0, t_end, 2001)
    repeat = 2 if args.quick else 5

    ref = m.simulate(p, t_end, t_eval=t_eval, method="dopri5", rtol=1e-13).q
    peak = np.max(np.abs(ref))
    f = scipy_rhs(m, float(n1), t_end)
    # check the NumPy RHS against the core's equations (q̈ at the outputs) before timing it
    tr = m.simulate(p, t_end, t_eval=t_eval[:50], accelerations=True)
    for k in range(0, 50, 7):
        z = np.concatenate((tr.q[k], tr.qdot[k]))
        assert np.allclose(f(tr.t[k], z)[6:], tr.qddot[k], rtol=1e-10, atol=1e-12 * np.abs(tr.qddot).max())
    sp_ref = solve_ivp(f, (0, t_end), np.zeros(12), method="DOP853", rtol=1e-12, atol=1e-16, t_eval=t_eval)
    ref_check = np.max(np.abs(sp_ref.y[:6].T - ref)) / peak
    print(f"reference: tubdrum dopri5 rtol 1e-13 vs SciPy DOP853 rtol 1e-12: {ref_check:.2e} of the peak ({peak * 1e3:.3f} mm/mrad)")

    rows = []

    def record(method, setting, fn):
        dt, q = best_time(fn, repeat)
        err = np.max(np.abs(q - ref)) / peak
        rows.append(dict(method=method, setting=setting, time_s=dt, rel_error=err))
        print(f"{method:>22} {setting:>14}  {dt * 1e3:10.3f} ms   error {err:.2e}")

    rtols = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11] if not args.quick else [1e-6, 1e-8, 1e-10]
    for rt in rtols:
        record("tubdrum dopri5", f"rtol={rt:.0e}", lambda rt=rt: m.simulate(p, t_end, t_eval=t_eval, method="dopri5", rtol=rt).q)
    steps = [4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4] if not args.quick else [2e-3, 5e-4]
    for h in steps:
        record("tubdrum newmark", f"h={h:.2e}", lambda h=h: m.simulate(p, t_end, t_eval=t_eval, method="newmark", step=h).q)
        record("tubdrum gen-alpha 0.9", f"h={h:.2e}", lambda h=h: m.simulate(p, t_end, t_eval=t_eval, method="generalized-alpha", step=h).q)
    atol_scale = peak
    sp_rtols = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10] if not args.quick else [1e-7, 1e-9]
    for rt in sp_rtols:
        record("scipy DOP853", f"rtol={rt:.0e}", lambda rt=rt: solve_ivp(
            f, (0, t_end), np.zeros(12), method="DOP853", rtol=rt, atol=rt * atol_scale * 1e-2, t_eval=t_eval).y[:6].T)

    os.makedirs(args.out, exist_ok=True)
    out = Path(args.out)
    with open(out / "transient_work_precision.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["method", "setting", "time_s", "rel_error"])
        w.writeheader()
        w.writerows(rows)

    def fastest_within(method, tol=1e-6):
        ok = [r for r in rows if r["method"] == method and r["rel_error"] <= tol]
        return min(ok, key=lambda r: r["time_s"]) if ok else None

    a, b = fastest_within("tubdrum dopri5"), fastest_within("scipy DOP853")
    if a and b:
        print(f"\nto 1e-6 of the peak: tubdrum dopri5 {a['time_s'] * 1e3:.2f} ms ({a['setting']}, error {a['rel_error']:.1e}) "
              f"vs SciPy DOP853 {b['time_s'] * 1e3:.1f} ms ({b['setting']}, error {b['rel_error']:.1e}): "
              f"{b['time_s'] / a['time_s']:.0f}x")
    for meth in ("tubdrum newmark", "tubdrum gen-alpha 0.9"):
        c = fastest_within(meth)
        if c:
            print(f"  {meth}: {c['time_s'] * 1e3:.1f} ms ({c['setting']}, error {c['rel_error']:.1e})")

    from tubdrum.plotting import COLORS, new_figure, save, title

    fig, ax = new_figure()
    for i, meth in enumerate(dict.fromkeys(r["method"] for r in rows)):
        rr = [r for r in rows if r["method"] == meth]
        ax.loglog([r["rel_error"] for r in rr], [r["time_s"] for r in rr], "o-", color=COLORS[i], label=meth)
    ax.axvline(1e-6, color="0.5", ls=":", lw=1)
    ax.set_xlabel("error: max |q − q_ref| / max |q_ref|")
    ax.set_ylabel("wall time [s]")
    ax.legend(fontsize=8)
    title(ax, m.name, "work–precision, reference run-up 0→1200 rpm in 20 s")
    print("saved", save(fig, out / "transient_work_precision"))


if __name__ == "__main__":
    main()

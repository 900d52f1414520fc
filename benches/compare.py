"""Benchmark comparison: the same work done by tubdrum and by the tools a user would pick
instead, in one process on one machine. Not a test: nothing here passes or fails on a time.

Run:  .venv-bench/bin/python benches/compare.py [--quick] [--json benches/out/compare.json]
      [--markdown BENCHMARKS.md --criterion-log LOG]      (``make bench`` does all of it)

Every row: the median of ``--repeat`` runs in this process (after one warm-up, so JIT compiling
and thread-pool start-up are not timed), the ratio time / tubdrum's time on the same work, and the
accuracy agreement: the max relative difference of the compared quantity against tubdrum.

- binding: per-call cost of small tubdrum calls, and intercept/slope of unbalance_response;
- unbalance response, 10⁴ speeds: stacked numpy.linalg.solve, numba per-speed elimination;
- Campbell, 1000 speeds: numpy.linalg.eig loop (and the full NumPy Campbell of benches/py_modal.py);
- ROSS on the rigid rotor on two bearings (benches/ross_case.py): Campbell and unbalance response;
- run-up 0 → 1200 rpm in 20 s: SciPy DOP853 (NumPy RHS), numba RK4, MuJoCo (benches/multibody);
  every run also goes into benches/results/transient_work_precision.{png,csv};
- run-up in Exudyn (benches/multibody/exudyn_model.py): implicit generalized-α, drum on a generic joint;
- the large-motion model's run-up (gravity, 0.22 m springs): tubdrum nonlinear against MuJoCo and Exudyn
  (benches/multibody/compare_nonlinear.py has the full comparison, with a second machine);
- scaling: sweep cost vs speeds and variants, 1 vs 2 threads (RAYON_NUM_THREADS in subprocesses).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import statistics
import subprocess
import sys
import time
import warnings
from pathlib import Path

# NumPy's OpenBLAS keeps its idle worker threads spinning for about a second after every BLAS
# call; on a 2-core machine they take the second core from whichever timed call follows (measured:
# tubdrum's all-cores unbalance response 0.58 ms right after a numpy.linalg.inv, 0.33 ms without).
# Every NumPy baseline here is small-matrix LAPACK (6×6, 12×12), which does not thread, so BLAS runs
# on one thread for all rows alike. Set before NumPy is imported; child processes inherit it.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import tubdrum  # noqa: E402
from tubdrum import Profile  # noqa: E402

from alt_impl import Model, numba_rk4_fn, numba_unbalance_fn, numpy_unbalance, point_matrix, scipy_runup  # noqa: E402

W_TOP = tubdrum.rpm(1200.0)
RESULTS: dict = {"rows": [], "scaling": [], "notes": [], "errors": []}
_LAST: dict = {}  # the fastest of the last median_time's runs
_MULTIBODY_FINEST: dict = {}  # tool -> (step, probe history): MuJoCo against Exudyn


def median_time(fn, repeat, warmup=1):
    for _ in range(warmup):
        out = fn()
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    _LAST["min"] = min(ts)
    return statistics.median(ts), out


def row(section, name, t, base, agree, quantity, runs, note=""):
    r = dict(section=section, name=name, time_s=t, ratio=(t / base if base else None), agreement=agree,
             quantity=quantity, runs=runs, note=note)
    RESULTS["rows"].append(r)
    ag = "" if agree is None else f"{agree:9.1e}"
    rt = "" if r["ratio"] is None else f"{r['ratio']:9.2f}x"
    print(f"  {section:<10} {name:<52} {1e3 * t:11.3f} ms {rt:>10} {ag:>10}  {note}", flush=True)
    return r


def rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(np.asarray(b))))


def child(code: str, threads: int) -> dict:
    """Runs ``code`` (prints one JSON line) in a fresh interpreter with RAYON_NUM_THREADS."""
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=str(HERE))
    if p.returncode != 0:
        raise RuntimeError(p.stderr[-2000:])
    return json.loads(p.stdout.strip().splitlines()[-1])


# ----------------------------------------------------------------------------- binding overhead
def bench_binding(m, repeat):
    print("binding overhead (per call, median of many):")
    n = 2000

    def per_call(fn):
        fn()
        ts = []
        for _ in range(repeat):
            t = time.perf_counter()
            for _ in range(n):
                fn()
            ts.append((time.perf_counter() - t) / n)
        return statistics.median(ts)

    w1 = np.array([100.0])
    out = {}
    for name, fn in [("m.matrices(speed, accel)", lambda: m.matrices(100.0, 1.0)),
                     ("m.forcing(speed)", lambda: m.forcing(100.0)),
                     ("m.forcing_at(theta, speed, accel)", lambda: m.forcing_at(0.3, 100.0, 1.0)),
                     ("m.unbalance_response([speed])", lambda: m.unbalance_response(w1)),
                     ("m.modes(speed)", lambda: m.modes(100.0))]:
        out[name] = per_call(fn)
        row("binding", name, out[name], None, None, "", repeat, "per call")
    # intercept + slope of unbalance_response: time(k) ≈ a + b·k
    ks = np.array([1, 10, 100, 1000, 10000])
    ts = [median_time(lambda k=k: m.unbalance_response(np.linspace(1.0, W_TOP, k)), repeat)[0] for k in ks]
    b = (ts[-1] - ts[0]) / (ks[-1] - ks[0])  # marginal cost per speed (large calls)
    a = ts[0] - b  # the rest of a one-speed call: the fixed per-call cost
    RESULTS["binding"] = dict(calls=out, ur_intercept_s=float(a), ur_per_speed_s=float(b),
                              ur_points=[(int(k), float(t)) for k, t in zip(ks, ts)])
    print(f"  unbalance_response: {1e6 * a:.1f} us per call + {1e9 * b:.1f} ns per speed (1 and 1e4 speeds)")


# ----------------------------------------------------------------------------- unbalance response
def bench_unbalance(m, repeat, n_speeds):
    print(f"unbalance response, reference machine, {n_speeds} speeds:")
    w = np.linspace(0.0, W_TOP, n_speeds)
    mdl = Model(m)
    # sub-millisecond calls: more runs (as the run-up's), so a compile on the other core or one
    # cold call moves the median less; every row of the section gets the same count
    repeat = 3 * repeat
    t_td, r = median_time(lambda: m.unbalance_response(w), repeat)
    X = r.q
    base = row("unbalance", "tubdrum unbalance_response (all cores)", t_td, t_td, 0.0, "q", repeat,
               "q; support forces are computed on first access (next row)")
    t_sf, _ = median_time(lambda: m.unbalance_response(w).support_forces, repeat)
    row("unbalance", "tubdrum unbalance_response + .support_forces (all cores)", t_sf, t_td, None,
        "q, support forces, totals", repeat, "what the NumPy/numba rows do not compute")
    # in a fresh interpreter the first calls are cold (the thread pool starting, first-touch page
    # faults of the first result arrays): three warm-up calls before the timed ones
    code = ("import json,time,statistics,numpy as np,tubdrum;m=tubdrum.reference_machine();"
            f"w=np.linspace(0,{W_TOP!r},{n_speeds});[m.unbalance_response(w) for _ in range(3)];ts=[]\n"
            f"for _ in range({repeat}):\n t=time.perf_counter();m.unbalance_response(w);ts.append(time.perf_counter()-t)\n"
            "print(json.dumps({'t':statistics.median(ts)}))")
    t1 = child(code, 1)["t"]
    row("unbalance", "tubdrum unbalance_response (1 thread)", t1, t_td, 0.0, "q", repeat, "subprocess")
    t_np, Xn = median_time(lambda: numpy_unbalance(mdl, w), repeat)
    row("unbalance", "numpy stacked linalg.solve (N,6,6)", t_np, t_td, rel(Xn, X), "q", repeat)
    f1 = numba_unbalance_fn(parallel=False)
    t_nb, Xb = median_time(lambda: f1(mdl, w), repeat)
    row("unbalance", "numba per-speed elimination (1 thread)", t_nb, t_td, rel(Xb, X), "q", repeat)
    f2 = numba_unbalance_fn(parallel=True)
    t_nb2, Xb2 = median_time(lambda: f2(mdl, w), repeat)
    row("unbalance", "numba per-speed elimination (prange, all cores)", t_nb2, t_td, rel(Xb2, X), "q", repeat)
    RESULTS["unbalance"] = dict(n=n_speeds, tubdrum=t_td, tubdrum_1=t1, numpy=t_np, numba=t_nb, numba_par=t_nb2)


# ----------------------------------------------------------------------------- Campbell
def bench_campbell(m, repeat, n_speeds):
    import py_modal

    print(f"Campbell diagram, reference machine, {n_speeds} speeds:")
    w = np.linspace(0.0, W_TOP, n_speeds)
    t_td, cb = median_time(lambda: m.campbell(w), repeat)
    row("campbell", "tubdrum campbell (MAC tracking + Brent roots)", t_td, t_td, 0.0, "f_d", repeat)
    mm = m.matrices()
    mat = {"M": mm.M, "A": mm.A, "D": mm.D, "G1": m.matrices(speed=1.0).G}
    t_eig, lams = median_time(lambda: py_modal.numpy_eig_loop(mat, w), repeat)
    f_np = np.array([np.sort(l.imag) for l in lams]) / (2 * np.pi)
    f_td = np.sort(cb.frequencies_hz, axis=1)
    row("campbell", "numpy linalg.eig loop (no tracking, no roots)", t_eig, t_td, rel(f_np, f_td), "f_d", repeat)
    t_full, (lams2, crit) = median_time(lambda: py_modal.numpy_campbell(mat, w), max(1, repeat // 3), warmup=0)
    agree = max(rel(np.sort(lams2.imag, axis=1) / (2 * np.pi), f_td), rel(crit, cb.critical_speeds))
    row("campbell", "numpy/scipy full Campbell (eig + MAC + brentq)", t_full, t_td, agree, "f_d, crit. speeds",
        max(1, repeat // 3))
    RESULTS["campbell"] = dict(n=n_speeds, tubdrum=t_td, numpy_eig=t_eig, numpy_full=t_full)


# ----------------------------------------------------------------------------- ROSS
def bench_ross(repeat, n_campbell, n_unb):
    print(f"ROSS, rigid rotor on two bearings (Campbell {n_campbell} speeds, unbalance {n_unb} speeds):")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t = time.perf_counter()
            import ross  # noqa: F401  (≈ 7-15 s: CoolProp; outside the timed regions)
            t_imp = time.perf_counter() - t
    except Exception as e:  # noqa: BLE001
        RESULTS["errors"].append(f"ROSS: import failed: {e!r}")
        print("  ROSS import failed:", e)
        return
    import ross_case as rc

    RESULTS["ross_import_s"] = t_imp
    m = rc.tubdrum_machine()
    ws = np.linspace(1.0, W_TOP, n_campbell)
    t_td, cb = median_time(lambda: m.campbell(ws), repeat)
    row("ross", "tubdrum campbell", t_td, t_td, 0.0, "f_d", repeat)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = 2  # ROSS takes ~1 s per Campbell speed here
        t_r, wd = median_time(lambda: rc.ross_campbell(ws, 4), rep, warmup=0)
    # each ROSS branch value against the nearest tubdrum branch at that speed
    f_td = cb.frequencies_hz * 2 * np.pi
    near = np.array([[f_td[i, np.argmin(np.abs(f_td[i] - x))] for x in wd[i]] for i in range(len(ws))])
    row("ross", "ROSS run_campbell (fresh rotor, ARPACK, MAC)", t_r, t_td, rel(wd, near), "f_d", rep)
    # modes at one speed: eigenvalues, damping, whirl
    w0 = 90.0
    cm = m.modes(w0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t_rm, (ev, wh) = median_time(lambda: rc.ross_modes(w0, 5), rep, warmup=0)
    t_tm, _ = median_time(lambda: m.modes(w0), repeat)
    lam = cm.eigenvalues[:5]
    ross_whirl = {0.0: "forward", 1.0: "backward"}
    pure = [(cm.whirl[i], ross_whirl[float(wv)]) for i, wv in enumerate(wh) if float(wv) in ross_whirl]
    agree_whirl = all(a == b for a, b in pure)
    row("ross", f"tubdrum modes({w0:g} rad/s)", t_tm, t_tm, 0.0, "λ", repeat)
    row("ross", f"ROSS run_modal({w0:g} rad/s) (fresh rotor)", t_rm, t_tm, rel(ev, lam), "λ (freq., damping)", rep,
        f"whirl agrees on {sum(a == b for a, b in pure)}/{len(pure)} modes ROSS labels pure")
    wu = np.linspace(1.0, W_TOP, n_unb)
    t_tu, r = median_time(lambda: m.unbalance_response(wu).at("unbalance plane"), repeat)
    row("ross", "tubdrum unbalance_response + .at(point)", t_tu, t_tu, 0.0, "u at unbalance plane", repeat)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t_ru, ur = median_time(lambda: rc.ross_unbalance(wu), rep, warmup=0)
    row("ross", "ROSS run_unbalance_response (fresh rotor)", t_ru, t_tu, rel(ur, r), "u at unbalance plane", rep)
    RESULTS["ross"] = dict(whirl_pairs=pure, whirl_agree=agree_whirl, ross_whirl_values=[float(x) for x in wh],
                           tubdrum_whirl=list(cm.whirl[:5]))


# ----------------------------------------------------------------------------- run-up
# adaptive methods besides dopri5 that the run-up's "fastest run within 1e-6" search tries (skipped
# when `simulate` does not know the name)
EXTRA_ADAPTIVE_METHODS = ("dop853",)


def bench_runup(m, repeat, quick):
    print("run-up 0 -> 1200 rpm in 20 s, reference machine (error: front-edge probe, every 1 ms, "
          "max |u - u_ref| / max |u_ref|):")
    T_END = 20.0
    prof = Profile.ramp(T_END, W_TOP)
    te = np.linspace(0.0, T_END, 20001)
    probe = m.probes["front edge top"]
    Tp = point_matrix(probe)
    ref = m.simulate(prof, T_END, t_eval=te, method="dopri5", rtol=1e-12).at(probe)
    peak = float(np.max(np.abs(ref)))
    err = lambda u: rel(u, ref)
    mdl = Model(m)
    acc = W_TOP / T_END
    wp = []  # work-precision: (tool, setting, time, error)
    fast = 3 * repeat  # ms-scale runs (tubdrum, numba): more repeats, so a compile on the other core moves the median less

    def rec(tool, setting, t, e, runs, note=""):
        if tool == "tubdrum" and t > 2 * _LAST.get("min", t):  # a skewed spread is a finding too
            note = (note + "; " if note else "") + f"min {fmt_t(_LAST['min'])}"
        wp.append(dict(tool=tool, setting=setting, time_s=t, error=e, runs=runs, note=note,
                       min_s=_LAST.get("min") if tool == "tubdrum" else None))
        print(f"  {tool:<10} {setting:<40} {1e3 * t:11.2f} ms  error {e:8.1e}  {note}", flush=True)

    # the ladder, plus the rtols between 1e-8 and 1e-7 where the fastest run within 1e-6 of the peak
    # lies (the error is ≈ 30·rtol here): the search for it sees every method and setting tubdrum offers
    for rtol in (1e-6, 1e-7, 5e-8, 3e-8, 2e-8, 1e-8, 1e-10):
        t, tr = median_time(lambda rtol=rtol: m.simulate(prof, T_END, t_eval=te, method="dopri5", rtol=rtol), fast)
        rec("tubdrum", f"dopri5 rtol={rtol:g}", t, err(tr.at(probe)), fast, note=f"{tr.n_rhs} RHS")
    for meth in EXTRA_ADAPTIVE_METHODS:  # further adaptive methods, when the build has them
        for rtol in (1e-6, 1e-7, 2e-8, 1e-8):
            try:
                t, tr = median_time(lambda meth=meth, rtol=rtol: m.simulate(prof, T_END, t_eval=te, method=meth,
                                                                              rtol=rtol), fast)
            except tubdrum.ArgumentError:
                break
            rec("tubdrum", f"{meth} rtol={rtol:g}", t, err(tr.at(probe)), fast, note=f"{tr.n_rhs} RHS")
    t, tr = median_time(lambda: m.simulate(prof, T_END, t_eval=te), fast)
    rec("tubdrum", f"auto (picked {tr.method})", t, err(tr.at(probe)), fast)
    for meth in ("newmark", "generalized-alpha"):
        for step in (2.5e-4, 1e-4):
            t, tr = median_time(lambda meth=meth, step=step: m.simulate(prof, T_END, t_eval=te, method=meth,
                                                                          step=step), repeat)
            rec("tubdrum", f"{meth} step={step:g} s", t, err(tr.at(probe)), repeat)
    # SciPy DOP853 with a NumPy RHS
    for rtol, rep in ((1e-6, repeat), (1e-8, max(1, repeat // 2)), (1e-10, 1)):
        if quick and rtol < 1e-8:
            continue
        t, (q, nfev) = median_time(lambda rtol=rtol: scipy_runup(mdl, acc, T_END, te, rtol, rtol * peak), rep, warmup=0)
        rec("scipy", f"solve_ivp DOP853 rtol={rtol:g} ({nfev} RHS)", t, err(q @ Tp.T), rep)
    # numba fixed-step RK4, sampled every 1 ms
    rk = numba_rk4_fn()
    rk(mdl, acc, 0.01, 1e-3, 1)  # compile
    for sub in (1, 2, 4):
        t, q = median_time(lambda sub=sub: rk(mdl, acc, T_END, 1e-3, sub), fast)
        rec("numba", f"RK4 fixed step {1e-3 / sub:g} s", t, err(q @ Tp.T), fast)
    RESULTS["runup_wp"] = wp
    RESULTS["runup_peak_m"] = peak
    bench_mujoco(m, repeat, quick, ref, te, peak, wp, rec)
    bench_exudyn(m, repeat, quick, ref, te, wp, rec)

    def fastest(tool, tol=1e-6):
        ok = [r for r in wp if r["tool"] == tool and r["error"] <= tol and not r.get("diagnostic")]
        return min(ok, key=lambda r: r["time_s"]) if ok else None

    base = fastest("tubdrum")
    for tool in ("tubdrum", "scipy", "numba"):
        f = fastest(tool)
        if f:
            row("run-up", f"{tool} fastest run within 1e-6 of the peak: {f['setting']}", f["time_s"],
                base["time_s"], f["error"], "front-edge history", f["runs"])
    for tool in ("mujoco", "exudyn"):
        for r in wp:
            if r["tool"] == tool and not r.get("diagnostic"):
                row("run-up", f"{tool} {r['setting']}", r["time_s"], base["time_s"], r["error"], "front-edge history",
                    r["runs"], r["note"])
    # per unit of accuracy: a multibody tool's own integration error (self-convergence against its finest
    # step) against tubdrum's fastest run at least as accurate
    for r in wp:
        if r.get("self_error") is not None:
            f = fastest("tubdrum", r["self_error"])
            if f:
                row("run-up", f"per unit of accuracy: {r['tool']} {r['setting']} (own error {r['self_error']:.1e}) "
                    f"vs tubdrum {f['setting']} (error {f['error']:.1e})", r["time_s"], f["time_s"], None,
                    "integration error", r["runs"], f"ratio = {r['tool']} time / tubdrum time at ≤ the same error")
    work_precision_plot(wp)


def bench_mujoco(m, repeat, quick, ref, te, peak, wp, rec):
    try:
        import mujoco  # noqa: F401
        from multibody.elements import check_tensors
        from multibody.mujoco_model import RunUp
    except Exception as e:  # noqa: BLE001
        RESULTS["errors"].append(f"MuJoCo: import failed: {e!r}")
        return
    RESULTS["mujoco_version"] = mujoco.__version__
    RESULTS["tendon_split_error"] = check_tensors(m)
    d = m.to_dict()
    rep = max(1, repeat // 3)
    runs = {}
    for dt in ((1e-3, 5e-4) if quick else (1e-3, 5e-4, 2.5e-4)):
        ru = RunUp(d, W_TOP, 20.0, dt, "RK4", tendon_length=0.5)
        t, (q, u, drive) = median_time(lambda ru=ru: ru.run(1e-3), rep, warmup=0)
        runs[dt] = u
        rec("mujoco", f"RK4 dt={dt:g} s, tendons 0.5 m", t, rel(u, ref), rep, f"drive phase error {drive:.1e} rad")
    # MuJoCo's own integration error: against its run at a quarter of the step
    dts = sorted(runs)
    fine = runs[dts[0]]
    _MULTIBODY_FINEST["mujoco"] = (dts[0], fine)
    for dt in dts[1:]:
        for r in wp:
            if r["tool"] == "mujoco" and r["setting"].startswith(f"RK4 dt={dt:g} s"):
                r["self_error"] = rel(runs[dt], fine)
                r["note"] += f"; self-convergence vs dt={dts[0]:g}: {r['self_error']:.1e}"
    e_ru = RunUp(d, W_TOP, 20.0, 1e-3, "implicitfast", tendon_length=0.5)
    t, (q, u, _) = median_time(lambda: e_ru.run(1e-3), 1, warmup=0)
    rec("mujoco", "implicitfast (1st order) dt=0.001 s, tendons 0.5 m", t, rel(u, ref), 1,
        f"vs MuJoCo RK4 dt={dts[0]:g}: {rel(u, fine):.1e}")
    # diagnostics: where the physics differs (one run each, not timed as rows)
    diag = []
    m0 = m.with_changes({"unbalance[0].amount": 0.0})
    ref0 = m0.simulate(Profile.ramp(20.0, W_TOP), 20.0, t_eval=te, method="dopri5", rtol=1e-12).at(m.probes["front edge top"])
    cases = [("tendons 5000 m (no tendon geometry)", dict(tendon_length=5000.0), ref),
             ("tendons 5000 m, no unbalance (drive reaction only)", dict(tendon_length=5000.0, unbalance_scale=0.0), ref0)]
    if not quick:
        cases.append(("tendons 5000 m, unbalance as applied force (balanced drum)",
                      dict(tendon_length=5000.0, unbalance_mass=False), ref))
    for name, kw, r_ref in cases:
        ru = RunUp(d, W_TOP, 20.0, 5e-4, "RK4", **kw)
        t = time.perf_counter()
        q, u, _ = ru.run(1e-3)
        el = time.perf_counter() - t
        e = rel(u, r_ref)
        diag.append(dict(case=name, error=e, time_s=el))
        wp.append(dict(tool="mujoco", setting=f"RK4 dt=0.0005 s, {name}", time_s=el, error=e, runs=1,
                       note="diagnostic", diagnostic=True))
        print(f"  mujoco     diagnostic: {name:<58} error {e:8.1e}")
    mat = m.matrices()
    beta_s = float(d["drum"]["inertia"]["polar"] * W_TOP / 20.0 / mat.A[4, 4])
    RESULTS["mujoco_diag"] = dict(cases=diag, drive_yaw_rad=beta_s)


# ----------------------------------------------------------------------------- Exudyn
def check_exudyn():
    try:
        import exudyn

        RESULTS.setdefault("exudyn", {}).update(installed=True, version=str(exudyn.__version__))
    except Exception as e:  # noqa: BLE001
        RESULTS["exudyn"] = dict(installed=False, error=repr(e))


def bench_exudyn(m, repeat, quick, ref, te, wp, rec):
    """The MuJoCo model's twin in Exudyn (benches/multibody/exudyn_model.py): implicit generalized-α,
    the drum on a generic joint with the prescribed angle θ(t)."""
    check_exudyn()
    if not RESULTS["exudyn"].get("installed"):
        return
    try:
        from multibody.exudyn_model import RunUp
    except Exception as e:  # noqa: BLE001
        RESULTS["errors"].append(f"Exudyn: model import failed: {e!r}")
        return
    d = m.to_dict()
    runs = {}
    dts = (1e-3, 5e-4) if quick else (1e-3, 5e-4, 2.5e-4)
    try:
        for dt in dts:
            rep = max(1, repeat // 3) if dt >= 1e-3 else 1  # ≈2 s per run at 1 ms
            ru = RunUp(d, W_TOP, 20.0, dt, spring_length=0.5)
            t, u = median_time(lambda ru=ru: ru.probe_at(te), rep, warmup=0)
            runs[dt] = u
            rec("exudyn", f"generalized-alpha ρ∞=0.9 dt={dt:g} s, springs 0.5 m", t, rel(u, ref), rep)
    except Exception as e:  # noqa: BLE001
        RESULTS["errors"].append(f"Exudyn: run-up failed: {e!r}")
        return
    fine_dt = min(runs)
    for dt in sorted(runs)[1:]:
        for r in wp:
            if r["tool"] == "exudyn" and r["setting"].startswith(f"generalized-alpha ρ∞=0.9 dt={dt:g} s"):
                r["self_error"] = rel(runs[dt], runs[fine_dt])
                r["note"] = f"self-convergence vs dt={fine_dt:g}: {r['self_error']:.1e}"
    # diagnostics (one run each, at 1 ms: its self-convergence error is far below what they measure)
    m0 = m.with_changes({"unbalance[0].amount": 0.0})
    ref0 = m0.simulate(Profile.ramp(20.0, W_TOP), 20.0, t_eval=te, method="dopri5", rtol=1e-12).at(m.probes["front edge top"])
    diag = []
    for name, kw, r_ref in [("springs 5000 m (no spring geometry)", dict(spring_length=5000.0), ref),
                            ("springs 5000 m, no unbalance (drive reaction only)",
                             dict(spring_length=5000.0, unbalance_scale=0.0), ref0)]:
        ru = RunUp(d, W_TOP, 20.0, 1e-3, **kw)
        t = time.perf_counter()
        u = ru.probe_at(te)
        el = time.perf_counter() - t
        e = rel(u, r_ref)
        diag.append(dict(case=name, error=e, time_s=el))
        wp.append(dict(tool="exudyn", setting=f"generalized-alpha dt=0.001 s, {name}", time_s=el, error=e, runs=1,
                       note="diagnostic", diagnostic=True))
        print(f"  exudyn     diagnostic: {name:<58} error {e:8.1e}")
    RESULTS["exudyn"]["diag"] = diag
    RESULTS["exudyn"]["self"] = {f"{dt:g}": r["self_error"] for dt in runs for r in wp
                                 if r["tool"] == "exudyn" and not r.get("diagnostic")
                                 and f"dt={dt:g} s" in r["setting"] and r.get("self_error") is not None}
    RESULTS["exudyn"]["finest_dt"] = fine_dt
    if "mujoco" in _MULTIBODY_FINEST:
        dt_mj, u_mj = _MULTIBODY_FINEST["mujoco"]
        early = te <= 0.05  # the start-up, where the joint's initial accelerations ignore θ̈(0)
        RESULTS["exudyn"]["vs_mujoco"] = dict(error=rel(runs[fine_dt], u_mj), exudyn_dt=fine_dt, mujoco_dt=dt_mj,
                                              startup=float(np.abs(runs[fine_dt][early] - u_mj[early]).max()
                                                            / np.abs(u_mj).max()))
        print(f"  exudyn     vs MuJoCo (dt {fine_dt:g} / {dt_mj:g}): {RESULTS['exudyn']['vs_mujoco']['error']:8.1e}")


def bench_nonlinear(repeat, quick):
    """The large-motion model (docs/theory.md, "Gravity and large motion") on its reference
    run-up: the reference machine with gravity and 0.22 m springs (benches/multibody/compare_nonlinear.py,
    case "reference"), 0 → 1200 rpm in 20 s from rest at the static equilibrium. tubdrum nonlinear
    (dopri5) at a ladder of rtol, agreement against its own rtol 1e-10 run; the ratio base is the fastest
    run within 1e-4 of the peak. MuJoCo / Exudyn large-motion models (benches/multibody), agreement
    against tubdrum nonlinear at rtol 1e-10; tubdrum linear (about q_s) for the physics difference."""
    import inspect

    import tubdrum.transient

    if not (hasattr(tubdrum.Machine, "nonlinear_acceleration")
            and "model" in inspect.signature(tubdrum.transient.simulate).parameters):
        RESULTS["errors"].append("nonlinear run-up: tubdrum has no simulate(model='nonlinear') yet")
        return
    from multibody import compare_nonlinear as C

    d = C.machines()["reference"]
    table = C.profile_of(d)
    t_end = 5.0 if quick else 20.0
    sample = 1e-3
    fine = C.run_tubdrum(d, table, t_end, sample, "nonlinear", 1e-10)
    u_ref = fine["u"]
    peak = float(np.linalg.norm(u_ref, axis=1).max())
    RESULTS["nonlinear_peak_m"] = peak
    runs = []

    def timed(fn, n):  # median of the tool's own timed part (run_tubdrum times simulate + .at only)
        out = [fn() for _ in range(n + 1)][1:]
        return statistics.median(r["time"] for r in out), out[-1]

    for rtol in (1e-5, 1e-6, 1e-7, 1e-8, 1e-10):
        t, r = timed(lambda rtol=rtol: C.run_tubdrum(d, table, t_end, sample, "nonlinear", rtol), repeat)
        runs.append((rtol, t, C.rel(r["u"], u_ref)))
    ok = [r for r in runs if r[2] <= 1e-4]
    base = min(ok, key=lambda r: r[1]) if ok else runs[-1]
    for rtol, t, e in runs:
        row("nonlinear", f"tubdrum nonlinear dopri5 rtol={rtol:g}", t, base[1], e, "front-edge history (vs rtol 1e-10)",
            repeat, "ratio base" if (rtol, t, e) == base else "")
    t, lin = timed(lambda: C.run_tubdrum(d, table, t_end, sample, "linear", 1e-8), repeat)
    row("nonlinear", "tubdrum linear about q_s (auto)", t, base[1], C.rel(lin["u"], u_ref),
        "front-edge history (vs nonlinear)", repeat, "the agreement column is the physics the linear model drops")
    try:
        import mujoco  # noqa: F401

        for dt in (5e-4, 2.5e-4):
            r = C.run_mujoco(d, table, t_end, dt, sample)
            t = r["time"]
            row("nonlinear", f"MuJoCo RK4 dt={dt:g} s (large-motion model)", t, base[1], C.rel(u_ref, r["u"]),
                "front-edge history (vs tubdrum nonlinear)", 1, f"drive error {r['drive']:.1e} rad")
    except ImportError as e:
        RESULTS["errors"].append(f"nonlinear run-up: MuJoCo: {e!r}")
    try:
        import exudyn  # noqa: F401

        ex = {}
        for dt in (2.5e-4, 1.25e-4):
            ex[dt] = C.run_exudyn(d, table, t_end, dt, sample)
            t = ex[dt]["time"]
            row("nonlinear", f"Exudyn generalized-α dt={dt:g} s (large-motion model)", t, base[1],
                C.rel(u_ref[:len(ex[dt]["u"])], ex[dt]["u"][:len(u_ref)]), "front-edge history (vs tubdrum nonlinear)", 1)
        n = min(len(ex[2.5e-4]["u"]), len(ex[1.25e-4]["u"]), len(u_ref))
        rich = (4 * ex[1.25e-4]["u"][:n] - ex[2.5e-4]["u"][:n]) / 3
        row("nonlinear", "Exudyn Richardson of the two steps", ex[2.5e-4]["time"] + ex[1.25e-4]["time"], base[1],
            C.rel(u_ref[:n], rich), "front-edge history (vs tubdrum nonlinear)", 1, "generalized-α is second order")
    except ImportError:
        pass


def work_precision_plot(wp):
    """benches/results/transient_work_precision.{png,csv}: wall time against error, one series per tool."""
    out = HERE / "results"
    out.mkdir(exist_ok=True)
    import csv

    with open(out / "transient_work_precision.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["tool", "setting", "time_s", "error_vs_tubdrum", "self_convergence_error", "diagnostic"])
        for r in wp:
            w.writerow([r["tool"], r["setting"], f"{r['time_s']:.6g}", f"{r['error']:.6g}",
                        "" if r.get("self_error") is None else f"{r['self_error']:.6g}", bool(r.get("diagnostic"))])
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except Exception as e:  # noqa: BLE001
        RESULTS["errors"].append(f"work-precision plot: matplotlib missing: {e!r}")
        return
    series = {}
    for r in wp:
        if r.get("diagnostic"):
            continue
        tool = r["tool"]
        if tool == "tubdrum":
            tool = "tubdrum " + ("auto" if r["setting"].startswith("auto") else
                                 "dopri5" if "dopri5" in r["setting"] else r["setting"].split()[0])
        elif tool == "mujoco":
            tool = "mujoco " + r["setting"].split()[0]
        series.setdefault(tool, []).append(r)
    style = {  # colour, marker, label
        "tubdrum dopri5": ("#1f4e79", "o", "tubdrum dopri5 (rtol 1e-6 … 1e-10)"),
        "tubdrum dop853": ("#117a65", "o", "tubdrum dop853 (rtol 1e-6 … 1e-8)"),
        "tubdrum auto": ("#1f4e79", "*", "tubdrum method=auto"),
        "tubdrum newmark": ("#2e86c1", "s", "tubdrum Newmark (fixed step)"),
        "tubdrum generalized-alpha": ("#5dade2", "D", "tubdrum generalized-α (fixed step)"),
        "scipy": ("#d68910", "o", "SciPy solve_ivp DOP853, NumPy RHS"),
        "numba": ("#8e44ad", "o", "numba RK4 (fixed step)"),
        "mujoco RK4": ("#c0392b", "^", "MuJoCo RK4"),
        "mujoco implicitfast": ("#e6a0a0", "v", "MuJoCo implicitfast (1st order)"),
        "exudyn": ("#1e8449", "P", "Exudyn generalized-α (ρ∞ 0.9)"),
    }
    fig, ax = plt.subplots(figsize=(8.0, 6.4), layout="constrained")
    ax.grid(True, which="major", color="0.85", lw=0.6)
    ax.grid(True, which="minor", color="0.94", lw=0.4)
    for tool, rr in series.items():
        rr = sorted(rr, key=lambda r: (r["error"], r["time_s"]))
        col, mk, lab = style.get(tool, ("0.3", "o", tool))
        multibody = tool.startswith(("mujoco", "exudyn"))
        ax.loglog([r["error"] for r in rr], [r["time_s"] for r in rr], mk if multibody or len(rr) == 1 else mk + "-",
                  color=col, ms=9 if mk == "*" else 6, lw=1.2, label=lab + (" — vs the linear model" if multibody else ""))
        if tool == "tubdrum dopri5" and all(r.get("min_s") for r in rr):
            ax.loglog([r["error"] for r in rr], [r["min_s"] for r in rr], mk + ":", color=col, mfc="white", ms=5,
                      lw=0.8, label=lab + " — fastest of its runs")
        own = sorted((r for r in rr if r.get("self_error") is not None), key=lambda r: r["self_error"])
        if own:
            ax.loglog([r["self_error"] for r in own], [r["time_s"] for r in own], mk + "--", color=col, mfc="white",
                      ms=6, lw=0.9, label=lab + " — own error vs its finest step")
    # the large-motion model's run-up (gravity, 0.22 m springs): errors against tubdrum nonlinear at
    # rtol 1e-10 (its own reference), so hollow like the multibody tools' own errors
    nl = [r for r in RESULTS.get("rows", []) if r.get("section") == "nonlinear" and (r.get("agreement") or 0) > 0]
    own_nl = sorted((r for r in nl if r["name"].startswith("tubdrum nonlinear")), key=lambda r: r["agreement"])
    if own_nl:
        ax.loglog([r["agreement"] for r in own_nl], [r["time_s"] for r in own_nl], "h-", color="#6c3483", mfc="white",
                  ms=7, lw=1.2, label="tubdrum nonlinear dopri5 (large-motion model, gravity) — vs its rtol 1e-10")
    for tool, col, mk in (("MuJoCo", "#c0392b", "^"), ("Exudyn", "#1e8449", "P")):
        rr = sorted((r for r in nl if r["name"].startswith(tool) and "Richardson" not in r["name"]), key=lambda r: r["agreement"])
        if rr:
            ax.loglog([r["agreement"] for r in rr], [r["time_s"] for r in rr], mk + "-.", color=col, mfc="white", ms=7,
                      lw=0.9, label=f"{tool} large-motion model — vs tubdrum nonlinear")
    ax.set_xlim(1e-11, 1.0)
    ax.axvline(1e-6, color="0.45", ls=":", lw=1)
    ax.text(1.15e-6, 0.97, "1e-6 of the peak", transform=ax.get_xaxis_transform(), va="top", fontsize=8, color="0.35")
    ax.annotate("nonlinear multibody model\n≠ linear model (physics,\nsee BENCHMARKS.md)", xy=(0.6, 0.04),
                xycoords=("data", "axes fraction"), ha="right", va="bottom", fontsize=7.5, color="0.3")
    ax.set_xlabel("error of the front-edge displacement history, max |u − u_ref| / max |u_ref|\n"
                  "(u_ref: tubdrum dopri5 rtol 1e-12, sampled every 1 ms)", fontsize=9)
    ax.set_ylabel("wall time per 20 s run-up [s]", fontsize=9)
    ax.set_title("Work–precision, reference machine run-up 0 → 1200 rpm in 20 s\n"
                 "(linear model; hollow hexagons and dash-dots: the large-motion model with gravity)", fontsize=10)
    fig.legend(fontsize=7.5, loc="outside lower center", ncol=2, frameon=False)
    fig.savefig(out / "transient_work_precision.png", dpi=130)
    plt.close(fig)
    RESULTS["work_precision_png"] = "benches/results/transient_work_precision.png"


# ----------------------------------------------------------------------------- scaling
SWEEP_CODE = """
import json, time, statistics, numpy as np, tubdrum
m = tubdrum.reference_machine()
w = np.linspace(1.0, {w_top!r}, {k})
ch = {{"drum.center": np.linspace(0, 0.09, {n}).tolist()}}
m.sweep({{"drum.center": [0.0, 0.05]}}, w[:10])
ts = []
for _ in range({rep}):
    t = time.perf_counter(); m.sweep(ch, w); ts.append(time.perf_counter() - t)
print(json.dumps({{"t": statistics.median(ts)}}))
"""


def bench_scaling(m, repeat, quick):
    RESULTS["uptime_scaling"] = sh("uptime")
    print("scaling (sweep of drum.center variants, max over speeds; subprocesses with RAYON_NUM_THREADS):")
    grid = [(100, 1000), (1000, 1000), (10000, 1000), (1000, 100), (1000, 10000)]
    if quick:
        grid = [(100, 1000), (1000, 1000), (1000, 100), (1000, 3000)]
    for n, k in grid:
        for th in (1, 2):
            rep = max(1, min(repeat, 3 if n * k <= 1e6 else 1))
            t = child(SWEEP_CODE.format(w_top=W_TOP, k=k, n=n, rep=rep), th)["t"]
            RESULTS["scaling"].append(dict(kind="sweep", variants=n, speeds=k, threads=th, time_s=t))
            print(f"  sweep {n:>6} variants x {k:>6} speeds, {th} thread(s): {1e3 * t:9.1f} ms  "
                  f"({1e9 * t / (n * k):6.1f} ns per variant-speed)", flush=True)
    for k in ((1000, 10000, 100000) if not quick else (1000, 10000)):
        for th in (1, 2):
            code = ("import json,time,statistics,numpy as np,tubdrum;m=tubdrum.reference_machine();"
                    f"w=np.linspace(1,{W_TOP!r},{k});m.unbalance_response(w);ts=[]\n"
                    f"for _ in range({repeat}):\n t=time.perf_counter();m.unbalance_response(w);ts.append(time.perf_counter()-t)\n"
                    "print(json.dumps({'t':statistics.median(ts)}))")
            t = child(code, th)["t"]
            RESULTS["scaling"].append(dict(kind="unbalance_response", variants=1, speeds=k, threads=th, time_s=t))
            print(f"  unbalance_response {k:>6} speeds, {th} thread(s): {1e3 * t:9.2f} ms "
                  f"({1e9 * t / k:6.1f} ns per speed)", flush=True)
    if not quick:
        t = child(SWEEP_CODE.format(w_top=W_TOP, k=1000, n=100000, rep=1), 2)["t"]
        RESULTS["scaling"].append(dict(kind="sweep", variants=100000, speeds=1000, threads=2, time_s=t))
        print(f"  sweep 1e5 variants x 1e3 speeds, 2 threads: {t:.2f} s", flush=True)


# ----------------------------------------------------------------------------- report
def sh(cmd):
    try:
        return subprocess.run(cmd, shell=True, capture_output=True, text=True, timeout=30).stdout.strip()
    except Exception:  # noqa: BLE001
        return ""


def criterion_rows(log_path):
    import re

    if not log_path or not Path(log_path).exists():
        return []
    rows, name = [], None
    unit = {"ps": 1e-12, "ns": 1e-9, "µs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    pat = re.compile(r"time:\s+\[([\d.]+) (\S+) ([\d.]+) (\S+) ([\d.]+) (\S+)\]")
    for line in Path(log_path).read_text(errors="replace").splitlines():
        mt = pat.search(line)
        head = line.split("time:")[0].strip()
        if head and not line.startswith(" ") and "Benchmarking" not in head and "Gnuplot" not in head:
            name = head
        if mt and name:
            rows.append((name, float(mt.group(3)) * unit.get(mt.group(4), 1.0)))
            name = None
    return rows


def fmt_t(t):
    if t is None:
        return ""
    if t < 1e-6:
        return f"{t * 1e9:.0f} ns"
    if t < 1e-3:
        return f"{t * 1e6:.1f} µs"
    if t < 1:
        return f"{t * 1e3:.2f} ms"
    return f"{t:.2f} s"


def write_markdown(path, crit_log, wall):
    R = RESULTS
    L = []
    cpu = sh("lscpu | grep -E 'Model name|^CPU\\(s\\)|Thread|MHz' | sed 's/  */ /g'")
    L += ["# Benchmarks", "",
          "Generated by `make bench` (`benches/compare.py`; do not edit by hand). Times are medians of several "
          "runs in one process on one machine; a ratio is time / tubdrum's time on the same work (> 1: tubdrum is "
          "faster); agreement is the max relative difference of the compared quantity against tubdrum "
          "(relative to its largest value). Timings are never part of a pass/fail test.", "",
          "## Machine", "",
          f"- date: {R['date']}", f"- `nproc`: {R['nproc']}; Python {platform.python_version()}; {platform.platform()}",
          *[f"- {l}" for l in cpu.splitlines()],
          f"- load (`uptime`) before: `{R['uptime_before']}`", f"- load after: `{R['uptime_after']}`",
          f"- NumPy's BLAS threads: `OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}` (idle OpenBLAS workers "
          "spin after each call and would take the second core from the next timed call; the NumPy baselines are "
          "small-matrix LAPACK that does not thread)",
          "- absolute times carry whatever load the figures above record (ratios within a section are measured "
          "back to back and are steadier).",
          f"- versions: {R['versions']}", f"- wall time of `benches/compare.py`: {wall:.0f} s", ""]
    if crit_log:
        cr = criterion_rows(crit_log)
        if cr:
            L += ["## Rust micro-benchmarks (criterion, brief: 1 s measurement)", "", "| bench | median |", "|---|---|"]
            L += [f"| `{n}` | {fmt_t(t)} |" for n, t in cr]
            L += [""]
    b = R.get("binding")
    if b:
        L += ["## Binding overhead", "", "| call | time per call |", "|---|---|"]
        L += [f"| `{k}` | {fmt_t(v)} |" for k, v in b["calls"].items()]
        L += ["", f"`unbalance_response(speeds)` costs {fmt_t(b['ur_intercept_s'])} per call plus "
              f"{b['ur_per_speed_s'] * 1e9:.0f} ns per speed (from the 1-speed and 10⁴-speed calls, all cores; "
              "q only: support forces and totals are computed when first read).", ""]
    L += _goals_text(R)
    sections = [("unbalance", "Unbalance response (reference machine, 10⁴ speeds)"),
                ("campbell", "Campbell diagram (reference machine, 1000 speeds)"),
                ("ross", "ROSS: rigid rotor on two elastic bearings"),
                ("run-up", "Run-up 0 → 1200 rpm in 20 s (reference machine)"),
                ("nonlinear", "Large-motion model: run-up 0 → 1200 rpm in 20 s (reference machine, gravity 9.81, "
                              "0.22 m springs, from the static equilibrium)")]
    for key, title in sections:
        rows = [r for r in R["rows"] if r["section"] == key]
        if not rows:
            continue
        L += [f"## {title}", "", "| implementation | time | ratio to tubdrum | agreement | compared | runs | note |",
              "|---|---|---|---|---|---|---|"]
        for r in rows:
            ratio = "" if r["ratio"] is None else f"{r['ratio']:.2f}×"
            ag = "" if r["agreement"] is None else ("—" if r["agreement"] == 0 else f"{r['agreement']:.1e}")
            L.append(f"| {r['name']} | {fmt_t(r['time_s'])} | {ratio} | {ag} | {r['quantity']} | {r['runs']} | {r['note']} |")
        L.append("")
        if key == "ross":
            L += ["The case (`benches/ross_case.py`): the reference drum (12.5 kg, J_a 0.25, J_p 0.40 kg·m²) as the disk "
                  "on a ×1e4-stiff, light 80 mm shaft; two anisotropic, damped bearings at y = −0.15 and +0.25 m "
                  "(k_x ≠ k_z, plus axial k_y); one unbalance of 0.01 kg·m at 30° in the front bearing's plane. Our "
                  "side: the same rigid body (ROSS's shaft + disk, its mass properties read from ROSS's own M and G) "
                  "as the drum, a 1 g tub, each bearing a `components` spring and damper. Axes: ROSS (x, y, z) = our "
                  "(x, −z, y). ROSS's Rotor is built afresh inside every timed run (it caches its results); "
                  f"`import ross` took {R.get('ross_import_s', float('nan')):.1f} s, outside the timings.", "",
                  "Agreement is limited by ROSS's shaft, not by either solver: a finite shaft stiffness leaves a "
                  "flexibility error ~k_bearing/k_shaft, and a stiffer shaft makes ROSS's state matrix "
                  "ill-conditioned (ARPACK shift-invert on a 1e10 stiffness range). Scanning the Young's-modulus "
                  "factor 1e3 … 1e7 and the diameter 20 … 80 mm, the best agreement was ≈1.4e-7 in eigenvalues and "
                  "≈1.8e-7 in the unbalance response (×1e4, 80 mm, used here); ×1e5 with 40 mm gave 2e-6. "
                  f"Whirl: tubdrum {R['ross'].get('tubdrum_whirl')} against ROSS's whirl values "
                  f"{R['ross'].get('ross_whirl_values')} (0 forward, 1 backward, 0.5 mixed, nan for the axial mode): "
                  "they agree wherever ROSS calls a mode pure; ROSS calls 'mixed' a mode whose nodes whirl in "
                  "opposite senses on the anisotropic bearings, while tubdrum classifies by the spin axis' tilt "
                  "orbit (docs/theory.md, \"Modal analysis and whirl\").", ""] if R.get("ross") else []
        if key == "run-up":
            L += _runup_text()
    wp = R.get("runup_wp")
    if wp:
        L += ["### Work–precision (every run; error = max over the front-edge history every 1 ms of "
              "|u − u_ref| / max |u_ref|, u_ref = tubdrum dopri5 rtol 1e-12)", "",
              "| tool | setting | time | error | note |", "|---|---|---|---|---|"]
        L += [f"| {r['tool']} | {r['setting']} | {fmt_t(r['time_s'])} | {r['error']:.1e} | {r['note']} |" for r in wp]
        L.append("")
    if R.get("work_precision_png"):
        L += ["![Work–precision of the run-up: wall time against error, one series per tool]"
              f"({R['work_precision_png']})", "",
              f"(`{R['work_precision_png']}`, data in `benches/results/transient_work_precision.csv`.) Filled markers: "
              "error against tubdrum's linear model; hollow markers (MuJoCo, Exudyn): each tool's own integration "
              "error against its finest step. The multibody tools sit at ≈10 % on the filled scale because they "
              "integrate a different (nonlinear) model, not because they integrate badly; see below.", ""]
    # the firmware estimator fed by MuJoCo (benches/multibody/estimator_check.py, run by `make bench` before this)
    est = HERE / "out" / "estimator_check.md"
    if est.exists():
        L += est.read_text(encoding="utf-8").splitlines() + [""]
    L += _exudyn_text()
    sc = R.get("scaling")
    if sc:
        L += ["## Scaling", "", "Sweeps vary `drum.center` (every variant rebuilds M), `reduce=\"max\"` at the "
              "front-edge probe; each figure is a fresh subprocess with `RAYON_NUM_THREADS` set.", "",
              "| work | variants | speeds | 1 thread | 2 threads | speed-up | ns per variant-speed (2 threads) |",
              "|---|---|---|---|---|---|---|"]
        keyed = {}
        for s in sc:
            keyed.setdefault((s["kind"], s["variants"], s["speeds"]), {})[s["threads"]] = s["time_s"]
        for (kind, n, k), d in keyed.items():
            t1, t2 = d.get(1), d.get(2)
            su = f"{t1 / t2:.2f}×" if t1 and t2 else ""
            per = f"{1e9 * (t2 or t1) / (n * k):.0f}"
            L.append(f"| {kind} | {n} | {k} | {fmt_t(t1)} | {fmt_t(t2)} | {su} | {per} |")
        L.append("")
        L += _linearity_text(keyed)
        L += [f"Load when this section started: `{R.get('uptime_scaling', 'not recorded in this run; see the load before and after above')}`. A 2-thread speed-up near 1× means "
              "the second core was busy (see the load recorded here); the 10⁴-speed unbalance response above, "
              "measured in-process at another moment, shows the thread speed-up when a core is free "
              "(1 thread vs all cores in its table).", ""]
    if R["errors"]:
        L += ["## Problems", ""] + [f"- {e}" for e in R["errors"]] + [""]
    Path(path).write_text("\n".join(L) + "\n")


# the performance goals: (what, goal, how it is read off this run's figures)
GOALS = [
    ("`m.unbalance_response(speeds)`, 10⁴ speeds, all cores: ns per speed", "≤ 70 ns", "le", 70.0,
     lambda R: R["unbalance"]["tubdrum"] / R["unbalance"]["n"] * 1e9),
    ("same vs NumPy stacked `linalg.solve` (N,6,6)", "≥ 20×", "ge", 20.0,
     lambda R: R["unbalance"]["numpy"] / R["unbalance"]["tubdrum"]),
    ("same vs numba per-speed elimination, 1 thread", "≥ 5×", "ge", 5.0,
     lambda R: R["unbalance"]["numba"] / R["unbalance"]["tubdrum"]),
    ("same vs numba per-speed elimination, prange", "≥ 5×", "ge", 5.0,
     lambda R: R["unbalance"]["numba_par"] / R["unbalance"]["tubdrum"]),
    ("Campbell 1000 speeds vs a NumPy `eigvals` loop", "≥ 15×", "ge", 15.0,
     lambda R: R["campbell"]["numpy_eig"] / R["campbell"]["tubdrum"]),
    ("run-up, fastest run within 1e-6 of the peak, vs SciPy DOP853", "≥ 1000×", "ge", 1000.0,
     lambda R: _fastest_ratio(R, "scipy")),
    ("run-up, fastest run within 1e-6 of the peak, vs numba RK4", "≥ 5×", "ge", 5.0,
     lambda R: _fastest_ratio(R, "numba")),
]


def _fastest_ratio(R, tool):
    for r in R["rows"]:
        if r["section"] == "run-up" and r["name"].startswith(f"{tool} fastest run within 1e-6"):
            return r["ratio"]
    return None


def _goals_text(R):
    out = ["## Performance goals", "", "| what | goal | this run | met |", "|---|---|---|---|"]
    for what, goal, kind, bound, get in GOALS:
        try:
            v = get(R)
        except (KeyError, TypeError, ZeroDivisionError):
            v = None
        if v is None:
            out.append(f"| {what} | {goal} | not measured in this run | |")
            continue
        met = v <= bound if kind == "le" else v >= bound
        shown = f"{v:.1f} ns" if kind == "le" else f"{v:.2f}×"
        out.append(f"| {what} | {goal} | {shown} | {'yes' if met else 'no'} |")
    return out + ["", "Ratios from the tables below (same process, back to back); with the load recorded above, "
                  "an all-cores figure on a busy second core is pessimistic.", ""]


def _linearity_text(keyed):
    out = []
    sw = {(n, k): d.get(2) or d.get(1) for (kind, n, k), d in keyed.items() if kind == "sweep"}
    per = [1e9 * t / (n * k) for (n, k), t in sw.items() if t and n * k >= 1e5]
    if per:
        out.append(f"Linearity: from 10⁵ to {max(n * k for n, k in sw):.1e} variant-speeds the cost per variant-speed "
                   f"stays within {min(per):.0f} … {max(per):.0f} ns (2 threads), i.e. the sweep is linear in "
                   "variants × speeds; below that the fixed per-call cost shows.")
        out.append("")
    ur = sorted((k, d.get(1)) for (kind, n, k), d in keyed.items() if kind == "unbalance_response" and d.get(1))
    if len(ur) >= 2:
        (k0, t0), (k1, t1) = ur[0], ur[-1]
        out.append(f"`unbalance_response` (every speed kept, with support forces) is *not* linear in the number of "
                   f"speeds: {1e9 * t0 / k0:.0f} ns per speed at {k0} speeds, {1e9 * t1 / k1:.0f} ns at {k1} (1 thread). "
                   f"At {k1} speeds its outputs are ≈{k1 * (6 + 6 * 3 + 6) * 16 / 1e6:.0f} MB of complex arrays, so the "
                   "growth is allocation and memory traffic, not arithmetic; the reduced sweep, which keeps nothing "
                   "per speed, stays flat.")
        out.append("")
    return out


def _exudyn_text():
    ex = RESULTS.get("exudyn", {})
    out = ["## Exudyn", ""]
    if not ex.get("installed"):
        return out + [f"`exudyn` could not be imported here: {ex.get('error')}", ""]
    rows = [r for r in RESULTS.get("runup_wp", []) if r["tool"] == "exudyn" and not r.get("diagnostic")]
    if not rows:
        return out + [f"`exudyn` {ex['version']} imports, but its run-up did not run in this invocation "
                      "(see Problems, or `--only`).", ""]
    cases = {c["case"]: c["error"] for c in ex.get("diag", [])}
    err = max(r["error"] for r in rows)
    self_ = ", ".join(f"dt={k} s: {v:.1e}" for k, v in ex.get("self", {}).items() if v is not None)
    vm = ex.get("vs_mujoco")
    self_pairs = sorted(ex.get("self", {}).items(), key=lambda kv: float(kv[0]), reverse=True)
    self_ = ", ".join(f"{v:.1e} at dt = {k} s" for k, v in self_pairs)
    vm = ex.get("vs_mujoco")
    wp_all = RESULTS.get("runup_wp", [])
    t_of = lambda tool, prefix: next((r["time_s"] for r in wp_all if r["tool"] == tool and r["setting"].startswith(prefix)), None)
    t_ex, t_mj = t_of("exudyn", "generalized-alpha ρ∞=0.9 dt=0.001 s"), t_of("mujoco", "RK4 dt=0.001 s")
    g = cases.get("springs 5000 m (no spring geometry)", float("nan"))
    n0 = cases.get("springs 5000 m, no unbalance (drive reaction only)", float("nan"))
    out += [f"`exudyn` {ex['version']} (PyPI manylinux wheel), `benches/multibody/exudyn_model.py`: the same multibody "
            "model as MuJoCo's — a free rigid tub (`CreateRigidBody`, Euler-parameter node), the drum a second rigid "
            "body carrying the unbalance as its own off-axis centre of mass and product of inertia, every element "
            "split into 1-D `ObjectConnectorSpringDamper`s (`CreateSpringDamper`) to ground points 0.5 m away "
            "(`elements.py`), gravity off, the probe a `SensorBody` (`Displacement`) stored every 1 ms. The drive "
            "differs from MuJoCo's servo: a `CreateGenericJoint` between tub and drum with all six relative axes "
            "locked, whose `offsetUserFunction` (a Python callback) returns the prescribed θ(t) as the rotation "
            "about the tub's +Y, so the drum angle is exact. Solver: `mbs.SolveDynamic` with implicit "
            "generalized-α (Exudyn's default ρ∞ = 0.9, index-3 constraints, modified Newton), fixed steps; the model "
            "is built inside each timed run.", "",
            f"**Exudyn disagrees with tubdrum by {err:.1e}, like MuJoCo, and for the same reason**: it integrates the "
            "nonlinear multibody model that the linear model linearises. The diagnostics:", "",
            (f"- its own integration error (self-convergence against its dt = {ex.get('finest_dt', 0):g} s run) is "
             f"{self_} — second order, ≥ {err / max(v for _, v in self_pairs):.0f}× below the disagreement." if self_ else
             "- self-convergence: not measured in this run."),
            f"- springs 5000 m long (no spring geometry): {g:.1e}, the same as MuJoCo with 5000 m tendons; the spring "
            f"geometry makes the rest of the {err:.1e}.",
            f"- no unbalance at all (drive reaction only, 5000 m springs): {n0:.1e} — the tub's yaw under the drive "
            "reaction, β ≈ J_p·ω̇/a₅₅, as in MuJoCo.",
            (f"- **Exudyn against MuJoCo directly** (Exudyn dt {vm['exudyn_dt']:g} s, MuJoCo RK4 dt {vm['mujoco_dt']:g} s, "
             f"both with 0.5 m springs): {vm['error']:.1e} of the peak, about Exudyn's own remaining step error there "
             + (f"(second-order extrapolation of its self-convergence: ≈{ex['self']['0.001'] / 15:.0e}). "
                if "0.001" in ex.get("self", {}) and ex.get("finest_dt") == 2.5e-4 else ". ")
             + "Two "
             "independent nonlinear codes with different drives (exact joint vs. servo), integrators and rotation "
             f"parametrisations agree with each other {err / vm['error']:.0f}× better than either agrees with the "
             "linear model: the ≈10 % is the linearisation (the terms the theory manual's linear model drops), not a bug on either side."
             if vm else "- MuJoCo did not run, so no direct comparison."),
            "",
            *([f"At the same 1 ms step Exudyn takes {t_ex / t_mj:.1f}× MuJoCo RK4's time (implicit Newton "
               "iterations with a Python callback for the joint offset, against MuJoCo's explicit RK4 in C); it was "
               "not tuned further.", ""] if t_ex and t_mj else []),
            "What Exudyn could not express, precisely:", "",
            "- *An explicit integrator with this drive.* `SolveDynamic(..., solverType=RK44)` aborts on this model: "
            "with Euler-parameter nodes \"explicit integrator detected node 0 which contains algebraic variables\", "
            "with Lie-group rotation-vector nodes \"explicit integrator detected object 3 which contains constraints "
            "that cannot be solved\" (the generic joint; explicit solvers only eliminate coordinate constraints to "
            "ground). So there is no explicit-RK Exudyn row beside MuJoCo's RK4; a minimal-coordinate "
            "`ObjectKinematicTree` model would be needed for one.",
            "- *A consistent start.* The offset is evaluated only in static solves and index-3 generalized-α, "
            "`offsetUserFunction_t` is marked not implemented in the Python item interface, and the documentation "
            "asks for an offset that starts with zero acceleration, while θ̈(0) = ω̇ ≠ 0 here. "
            + (f"The effect is negligible: over the first 50 ms Exudyn and MuJoCo differ by {vm['startup']:.0e} of the "
               "peak." if vm and vm.get("startup") is not None else "Its effect was not measured in this run."),
            "- The MuJoCo diagnostic \"unbalance as an applied force on a balanced drum\" was not repeated in Exudyn "
            "(it needs a Python load user function; not a limitation, just not done).", ""]
    return out


def _runup_text():
    R = RESULTS
    dg = R.get("mujoco_diag")
    out = ["The ratio column of the run-up compares each tool's fastest run that is within 1e-6 of the peak against "
           "tubdrum's fastest such run (the work–precision table below has every run). SciPy's RHS is NumPy "
           "(M⁻¹ precomputed, six 6×6 products per call); numba's RK4 is a jitted loop with no allocation.", ""]
    slow = [r for r in R.get("runup_wp", []) if r["tool"] == "tubdrum" and r.get("min_s")
            and r["time_s"] - r["min_s"] > 0.012 and "dopri5" in r["setting"]]
    if slow:
        r = max(slow, key=lambda r: r["time_s"] - r["min_s"])
        out += [f"**tubdrum's run-up medians are inflated in this run**: e.g. {r['setting']} has median "
                f"{fmt_t(r['time_s'])} but min {fmt_t(r['min_s'])} over {r['runs']} runs; a share of the calls "
                "return ≈20 ms late. That is the extension's Ctrl-C wait (`run_cancellable` in "
                "`rust/tubdrum-py/src/lib.rs`), not the integration: the caller parks for up to its 20 ms signal "
                "poll, and when the worker's `unpark` arrives before the worker thread has finished, the caller "
                "wakes, sees it unfinished and parks a full 20 ms again. Under load (other processes on the 2 "
                "cores) that race is hit often. The min (and criterion's `transient/run_up_dopri5_rtol1e-8`) is "
                "the computation itself; the ratios in the table use the medians as measured.", ""]
    if dg:
        cases = {c["case"]: c["error"] for c in dg["cases"]}
        out += ["**MuJoCo disagrees with tubdrum by several per cent, and that is physics, not integration error** "
                "(MuJoCo's self-convergence between steps is far smaller; see its notes). MuJoCo integrates the exact "
                "nonlinear multibody model; the linear model (and the paper) drops terms whose size relative to the "
                "response is of first order in the motion (products of the motion with the forces):",
                "",
                "- *tendon geometry*: a 0.5 m tendon turns as the tub moves (relative effect ≈ amplitude / length). "
                f"With 5000 m tendons the difference falls to {cases.get('tendons 5000 m (no tendon geometry)', float('nan')):.1e}.",
                "- *the tub turned by the drive reaction*: J_p·ω̇ yaws the tub by "
                f"β ≈ J_p·ω̇/a₅₅ = {dg['drive_yaw_rad']:.1e} rad, and the supports (fixed in the world) then act on a "
                "turned tub, which the theory manual names as the same order as K_ω̇. With no unbalance at all (drive reaction "
                f"only) MuJoCo and tubdrum still differ by {cases.get('tendons 5000 m, no unbalance (drive reaction only)', float('nan')):.1e} "
                "— equal to that yaw angle, as expected of a term first order in β.",
                "- *the rotating unbalance*: in MuJoCo the drum's centre of mass really circles at e = U/m₂ = 14.8 mm "
                "(time-varying inertia of order m₂·e, dropped by the linear model) and the unbalance force follows the tub's "
                "rotation (a follower force U·ω²·ψ). "
                + (f"With the unbalance applied as the linear model's force on a balanced drum the difference is "
                   f"{cases['tendons 5000 m, unbalance as applied force (balanced drum)']:.1e}, so the rotating centre "
                   "of mass is a minor part and the follower/rotation terms at 12.7 mm peak amplitude the larger."
                   if 'tendons 5000 m, unbalance as applied force (balanced drum)' in cases else ""),
                "", "So MuJoCo is the right tool to check *where the linear model stops being accurate* (here: a few "
                "per cent at the resonance passage of the reference machine with 0.5 m springs), and tubdrum the fast "
                "one for the linear model itself. MuJoCo's drive: a stiff PD servo on the hinge with J_p·ω̇ feed-forward, "
                "its targets set from `d.time` in `mjcb_control` (called at every RK4 stage); the drum angle ends "
                "within ~2e-6 rad of θ(t). The element split into tendons reproduces A and D to "
                f"{R.get('tendon_split_error', float('nan')):.0e}.", ""]
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer runs and cases (a smoke run)")
    ap.add_argument("--repeat", type=int, default=None)
    ap.add_argument("--json", default=str(HERE / "out" / "compare.json"))
    ap.add_argument("--markdown", default=None)
    ap.add_argument("--criterion-log", default=None)
    ap.add_argument("--from-json", default=None, help="only regenerate the markdown from a saved run")
    ap.add_argument("--only", default=None, help="comma list: binding,unbalance,campbell,ross,runup,nonlinear,scaling")
    args = ap.parse_args()
    repeat = args.repeat or (3 if args.quick else 7)
    if args.from_json:
        RESULTS.update(json.loads(Path(args.from_json).read_text()))
        if RESULTS.get("runup_wp"):
            work_precision_plot(RESULTS["runup_wp"])
        write_markdown(args.markdown or "BENCHMARKS.md", args.criterion_log, RESULTS.get("wall_s", 0.0))
        return
    only = set(args.only.split(",")) if args.only else None
    want = lambda s: only is None or s in only
    t0 = time.perf_counter()
    RESULTS["date"] = _dt.datetime.now().isoformat(timespec="seconds")
    RESULTS["uptime_before"] = sh("uptime")
    RESULTS["nproc"] = sh("nproc")
    import numba
    import scipy

    vers = [f"tubdrum {getattr(tubdrum, '__version__', '?')}", f"numpy {np.__version__}", f"scipy {scipy.__version__}",
            f"numba {numba.__version__}"]
    for mod in ("mujoco", "exudyn"):
        try:
            vers.append(f"{mod} {__import__(mod).__version__}")
        except Exception:  # noqa: BLE001
            pass
    try:
        from importlib.metadata import version

        vers.append(f"ross-rotordynamics {version('ross-rotordynamics')}, plotly {version('plotly')}")
    except Exception:  # noqa: BLE001
        pass
    RESULTS["versions"] = ", ".join(vers)
    print(f"{RESULTS['date']}  {RESULTS['uptime_before']}")
    m = tubdrum.reference_machine()
    if want("binding"):
        bench_binding(m, repeat)
    if want("unbalance"):
        bench_unbalance(m, repeat, 10000)
    if want("campbell"):
        bench_campbell(m, repeat, 1000)
    if want("ross"):
        bench_ross(repeat, 5 if args.quick else 8, 200)
    if want("runup"):
        bench_runup(m, repeat, args.quick)
    check_exudyn()
    if want("nonlinear"):
        bench_nonlinear(repeat, args.quick)
    if want("nonlinear") and RESULTS.get("runup_wp"):
        work_precision_plot(RESULTS["runup_wp"])  # again, now with the large-motion series
    if want("scaling"):
        bench_scaling(m, 3, args.quick)
    RESULTS["uptime_after"] = sh("uptime")
    wall = time.perf_counter() - t0
    RESULTS["wall_s"] = wall
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(RESULTS, indent=1, default=str))
    if args.markdown:
        write_markdown(args.markdown, args.criterion_log, wall)
        print("wrote", args.markdown)
    print(f"done in {wall:.0f} s")


if __name__ == "__main__":
    main()

"""The large-motion model (docs/theory.md, "Gravity and large motion") in tubdrum against
MuJoCo and Exudyn, on machines with real sag. Not a test: it prints agreement figures and wall times.

Run:  python benches/multibody/compare_nonlinear.py [--quick] [--json FILE] [--cases a,b]
      (a Python with mujoco, and exudyn / tubdrum where available)

Cases, each at constant speed (from rest at the static equilibrium, the drum spinning at ω from t = 0)
and along the reference run-up (0 → 1200 rpm in 20 s, the file's ``[operation] profile``):
- (a) ``reference``: the reference machine with gravity 9.81, 0.22 m springs, 0.20 m dampers (the
  shipped file's lengths);
- (b) ``tilted``: a machine tubdrum was not tuned for (tests/large_motion_reference.asymmetric with
  0.30 m springs and dampers): offset drum axis, full inertia, two unbalances (mass + radius) in
  different planes, anchors, rotated elements, preload, lateral stiffness and damping; it tilts by
  1.2° under its weight.

Tools: MuJoCo RK4 at 0.5 ms and 0.25 ms (its self-convergence tells its own error); Exudyn (implicit
generalized-α ρ∞ 0.9, drum on a prescribed generic joint) when installed, at 0.5, 0.25 and 0.125 ms:
it is second order (3.3e-4 → 8.4e-5 of the peak from 0.5 to 0.25 ms at 600 rpm against the sympy
reference), so the Richardson extrapolation (4u(h/2) − u(h))/3 of the two finest is also compared; tubdrum nonlinear (dopri5 at a
ladder of rtol 1e-4 … 1e-10; the coarsest reaching 1e-4 of the peak against the finest is the timed one) and
linear, when the binding has them; and the sympy reference of tests/large_motion_reference.py
integrated by SciPy DOP853 at rtol 1e-10 (slow, ~1 ms a right-hand side, but independent of all
three; with --quick only at constant speed).

Metric: max over time of |u_A(t) − u_B(t)| / max over time of |u_B(t)|, u the front-edge probe's
displacement from its static position (each tool from its own static equilibrium), on a 1 ms grid.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(ROOT / "tests"))

from multibody.elements import profile_of, rotation  # noqa: E402

import large_motion_reference as LMR  # noqa: E402

W_TOP = 1200.0 * math.pi / 30.0
RTOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-10)  # tubdrum's ladder; the last is the reference


def machines():
    ref = tomllib.loads((ROOT / "python/tubdrum/machines/reference.toml").read_text())
    a = LMR.reference_large(ref, gravity=9.81, spring_length=0.22, damper_length=0.20)  # the shipped lengths
    b = LMR.asymmetric()
    b["spring"][0]["length"] = 0.30
    b["damper"][0]["length"] = 0.30
    b["operation"] = copy.deepcopy(ref["operation"])
    return {"reference": a, "tilted": b}


def probe_displacement(d, pose, probe=0):
    """p(a) − p_s(a) for poses (k, 6) (row 0 = the static pose)."""
    a = np.asarray(d["probe"][probe]["point"], float)
    p = np.array([q[:3] + rotation(q) @ a for q in pose])
    return p - p[0]


def linear_probe(d, qs, q, probe=0):
    """T(a) at q_s (∂p(a)/∂q, central differences) times the linear model's q = pose − q_s."""
    a = np.asarray(d["probe"][probe]["point"], float)
    J = np.zeros((3, 6))
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = 1e-7
        J[:, j] = (((qs + dq)[:3] + rotation(qs + dq) @ a) - ((qs - dq)[:3] + rotation(qs - dq) @ a)) / 2e-7
    return q @ J.T


def rel(u, ref):
    return float(np.linalg.norm(u - ref, axis=1).max() / np.linalg.norm(ref, axis=1).max())


def run_mujoco(d, table, t_end, dt, sample):
    from multibody.mujoco_model import LargeMotionRun, static_pose

    t0 = time.perf_counter()
    r = LargeMotionRun(d, table, t_end, dt, "RK4")
    t, pose, u, drive = r.run(sample)
    return dict(t=t, u=u, pose=pose, time=time.perf_counter() - t0, drive=drive, static=r.pose0,
                static_residual=r.static_residual)


def run_exudyn(d, table, t_end, dt, sample):
    from multibody.exudyn_model import LargeMotionRun

    t0 = time.perf_counter()
    r = LargeMotionRun(d, table, t_end, dt)
    t, u = r.run(sample)
    return dict(t=t, u=u, time=time.perf_counter() - t0, static=r.pose0)


def tubdrum_profile(tubdrum, table):
    if len(table) == 1:
        return tubdrum.Profile.constant(table[0][1])
    return tubdrum.Profile.table([tuple(p) for p in table])


def run_tubdrum(d, table, t_end, sample, model, rtol, method=None, q0_pose=None):
    """method: dopri5 for the nonlinear model, "auto" (the exact linear integrator) for the linear;
    q0_pose: start the nonlinear run at this pose instead of tubdrum's q_s (displacements then from it)."""
    import tubdrum

    method = method or ("dopri5" if model == "nonlinear" else "auto")
    m = tubdrum.Machine.from_dict(d)
    t_eval = np.arange(int(round(t_end / sample)) + 1) * sample
    t_eval[-1] = min(t_eval[-1], t_end)
    qs = np.asarray(m.static_equilibrium().q, float)
    kw = {} if q0_pose is None else {"q0": np.asarray(q0_pose, float) - qs}
    point = d["probe"][0]["point"]
    t0 = time.perf_counter()  # timed: the run and the probe's history from it (as MuJoCo records its site)
    tr = m.simulate(tubdrum_profile(tubdrum, table), t_end, t_eval=t_eval, model=model, method=method, rtol=rtol, **kw)
    tr.at(point)
    el = time.perf_counter() - t0
    if q0_pose is not None:
        qs = np.asarray(q0_pose, float)
    if model == "nonlinear":
        pose = np.asarray(tr.pose, float)
        u = probe_displacement(d, np.vstack([qs, pose]))[1:]
    else:
        u = linear_probe(d, qs, np.asarray(tr.q, float))
    return dict(t=np.asarray(tr.t), u=u, time=el, static=qs)


def run_sympy(d, table, t_end, sample, rtol=1e-10):
    """The sympy reference (tests/large_motion_reference.py) by SciPy DOP853, from its own static
    equilibrium with the balanced drum (unbalance eccentricities 0)."""
    from scipy.integrate import solve_ivp

    from multibody.elements import Profile

    qs, _ = LMR.Reference(d, unbalance_scale=0.0).static()
    ref = LMR.Reference(d)
    prof = Profile(table)

    def f(t, y):
        th, w, wd = prof(t)
        return np.concatenate([y[6:], ref.acceleration(y[:6], y[6:], th, w, wd)])

    t_eval = np.arange(int(round(t_end / sample)) + 1) * sample
    t0 = time.perf_counter()
    sol = solve_ivp(f, (0.0, t_end), np.concatenate([qs, np.zeros(6)]), method="DOP853", rtol=rtol,
                    atol=rtol * 1e-3, t_eval=t_eval)
    el = time.perf_counter() - t0
    pose = sol.y[:6].T
    return dict(t=sol.t, u=probe_displacement(d, np.vstack([qs, pose]))[1:], time=el, static=qs, nfev=sol.nfev)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="short runs (2 s constant speed, 5 s of the run-up)")
    ap.add_argument("--cases", default="reference,tilted")
    ap.add_argument("--runs", default="constant,runup")
    ap.add_argument("--no-sympy", action="store_true")
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    try:
        import tubdrum

        have_nl = hasattr(tubdrum.Machine, "nonlinear_acceleration") and hasattr(tubdrum.Machine, "static_equilibrium")
    except ImportError:
        have_nl = False
    try:
        import exudyn  # noqa: F401
        from multibody.exudyn_model import LargeMotionRun  # noqa: F401

        have_ex = True
    except ImportError:
        have_ex = False
    sample = 1e-3
    results = {}
    for case in args.cases.split(","):
        d = machines()[case]
        for run in args.runs.split(","):
            if run == "constant":
                table, t_end = [(0.0, 600.0 * math.pi / 30.0)], (2.0 if args.quick else 4.0)
            else:
                table, t_end = profile_of(d), (5.0 if args.quick else 20.0)
            key = f"{case}/{run}"
            print(f"\n== {key}: t_end {t_end:g} s, profile {table}", flush=True)
            R = {}
            for dt in (5e-4, 2.5e-4):
                R[f"mujoco {dt:g}"] = run_mujoco(d, table, t_end, dt, sample)
                print(f"  mujoco RK4 dt={dt:g}: {R[f'mujoco {dt:g}']['time']:.2f} s, drive error "
                      f"{R[f'mujoco {dt:g}']['drive']:.1e} rad", flush=True)
            mj, mj2 = R["mujoco 0.0005"], R["mujoco 0.00025"]
            peak = float(np.linalg.norm(mj2["u"], axis=1).max())
            print(f"  peak |u| (MuJoCo 0.25 ms) {peak * 1e3:.3f} mm; MuJoCo 0.5 ms vs 0.25 ms "
                  f"{rel(mj['u'], mj2['u']):.1e}; static pose {mj2['static']} (residual {mj2['static_residual']:.1e})")
            if have_ex:
                for dt in (5e-4, 2.5e-4, 1.25e-4):
                    try:
                        R[f"exudyn {dt:g}"] = run_exudyn(d, table, t_end, dt, sample)
                        print(f"  exudyn gen-α dt={dt:g}: {R[f'exudyn {dt:g}']['time']:.2f} s", flush=True)
                    except Exception as e:  # noqa: BLE001
                        print(f"  exudyn dt={dt:g} failed: {e!r}")
                if "exudyn 0.000125" in R and "exudyn 0.00025" in R:
                    # generalized-α is second order: Richardson's extrapolation of the two finest steps
                    u1, u2 = R["exudyn 0.00025"]["u"], R["exudyn 0.000125"]["u"]
                    n = min(len(u1), len(u2))
                    R["exudyn richardson"] = dict(u=(4 * u2[:n] - u1[:n]) / 3, time=R["exudyn 0.000125"]["time"]
                                                  + R["exudyn 0.00025"]["time"])
            if have_nl:
                for rtol in RTOLS:
                    R[f"tubdrum nonlinear {rtol:g}"] = run_tubdrum(d, table, t_end, sample, "nonlinear", rtol)
                R["tubdrum linear"] = run_tubdrum(d, table, t_end, sample, "linear", 1e-10)
                # the same nonlinear run started at the multibody models' static pose (their balanced
                # drum has the unbalance masses on the axis, the theory manual's rest of the drum at d): shows
                # what is left when both start from one equilibrium
                from multibody.elements import static_pose

                q_mb, _ = static_pose(d)
                if np.abs(q_mb - R["tubdrum linear"]["static"]).max() > 1e-7:
                    R["tubdrum nonlinear from multibody q_s"] = run_tubdrum(d, table, t_end, sample, "nonlinear", 1e-10,
                                                                            q0_pose=q_mb)
                print(f"  tubdrum static pose {R['tubdrum linear']['static']}; MuJoCo's − tubdrum's "
                      f"{mj2['static'] - R['tubdrum linear']['static']}")
            if (run == "constant" or not args.quick) and not args.no_sympy and LMR.sp is not None:
                R["sympy"] = run_sympy(d, table, t_end, sample)
                print(f"  sympy reference DOP853 rtol 1e-10: {R['sympy']['time']:.1f} s, {R['sympy']['nfev']} RHS; "
                      f"static pose {R['sympy']['static']}", flush=True)
            rows = []

            def cmp(a, b, label):
                if a in R and b in R:
                    n = min(len(R[a]["u"]), len(R[b]["u"]))
                    e = rel(R[a]["u"][:n], R[b]["u"][:n])
                    rows.append((label, e))
                    print(f"  {label:<44} {e:9.2e}")

            print("  max |Δu| / peak:")
            cmp("mujoco 0.0005", "mujoco 0.00025", "MuJoCo 0.5 ms vs MuJoCo 0.25 ms")
            if "exudyn 0.000125" in R:
                cmp("exudyn 0.0005", "exudyn 0.00025", "Exudyn 0.5 ms vs Exudyn 0.25 ms")
                cmp("exudyn 0.00025", "exudyn 0.000125", "Exudyn 0.25 ms vs Exudyn 0.125 ms")
                cmp("exudyn 0.000125", "mujoco 0.00025", "Exudyn 0.125 ms vs MuJoCo 0.25 ms")
                cmp("exudyn richardson", "mujoco 0.00025", "Exudyn Richardson(0.25, 0.125) vs MuJoCo")
            if have_nl:
                fine = "tubdrum nonlinear 1e-10"
                for rtol in RTOLS[:-1]:
                    cmp(f"tubdrum nonlinear {rtol:g}", fine, f"tubdrum nonlinear rtol {rtol:g} vs rtol 1e-10")
                cmp(fine, "mujoco 0.00025", "tubdrum nonlinear vs MuJoCo 0.25 ms")
                cmp(fine, "exudyn richardson", "tubdrum nonlinear vs Exudyn Richardson")
                cmp("tubdrum nonlinear from multibody q_s", "mujoco 0.00025", "tubdrum nonlinear from MuJoCo's q_s vs MuJoCo")
                cmp("tubdrum linear", "mujoco 0.00025", "tubdrum linear vs MuJoCo 0.25 ms")
                cmp("tubdrum linear", fine, "tubdrum linear vs tubdrum nonlinear")
                if "sympy" in R:
                    cmp(fine, "sympy", "tubdrum nonlinear vs sympy reference")
            if "sympy" in R:
                cmp("sympy", "mujoco 0.00025", "sympy reference vs MuJoCo 0.25 ms")
                cmp("sympy", "exudyn 0.000125", "sympy reference vs Exudyn 0.125 ms")
                cmp("sympy", "exudyn richardson", "sympy reference vs Exudyn Richardson")
            times = {k: round(v["time"], 4) for k, v in R.items()}
            if have_nl:
                # the timed tubdrum run: the coarsest rtol within 1e-4 of the peak of the finest
                fine = R["tubdrum nonlinear 1e-10"]["u"]
                ok = [r for r in RTOLS if rel(R[f"tubdrum nonlinear {r:g}"]["u"], fine) < 1e-4 or r == 1e-10]
                best = f"tubdrum nonlinear {ok[0]:g}"
                print(f"  wall: {best} {R[best]['time']:.3f} s, MuJoCo RK4 0.5 ms {mj['time']:.2f} s "
                      f"(ratio {mj['time'] / R[best]['time']:.0f}x), tubdrum linear {R['tubdrum linear']['time']:.3f} s")
            print("  wall times (s):", times)
            results[key] = dict(peak_m=peak, agreement=dict(rows), wall_s=times)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return results


if __name__ == "__main__":
    main()

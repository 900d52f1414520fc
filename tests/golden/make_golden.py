"""Writes tests/golden/outputs.npz: a fixed set of results of the shipped machines.

`tests/test_golden.py` recomputes the same set and compares it with the stored one, so a change
of structure (moving code between modules, between Rust and Python, merging entry points) that is
meant to leave every number alone is shown to do so. Regenerate only when a result is meant to
change, and say in the commit which and why:

    .venv/bin/python tests/golden/make_golden.py             # every array
    .venv/bin/python tests/golden/make_golden.py KEY [KEY ...]   # only these, the rest kept as stored
"""

from __future__ import annotations

import json
import platform
from pathlib import Path

import numpy as np

import tubdrum

HERE = Path(__file__).resolve().parent
OUT = HERE / "outputs.npz"
FRONT = "front edge top"


def cpu_fingerprint() -> str:
    """What decides the floating-point path: the machine, the CPU model and its SIMD flags."""
    model, flags = "", ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name") and not model:
                model = line.split(":", 1)[1].strip()
            if line.startswith("flags") and not flags:
                flags = " ".join(sorted(f for f in line.split(":", 1)[1].split() if f.startswith(("avx", "sse", "fma"))))
    except OSError:
        pass
    return f"{platform.machine()} | {model} | {flags}"


def outputs() -> dict[str, np.ndarray]:
    """The results compared: linear and nonlinear, every analysis family, both shipped machines."""
    out: dict[str, np.ndarray] = {}
    ref = tubdrum.reference_machine()
    hang = tubdrum.shipped_machine("hanging")
    speeds = np.linspace(1.0, 130.0, 400)
    for tag, m in (("reference", ref), ("hanging", hang)):
        mat = m.matrices(speed=50.0, accel=3.0)
        for name in ("M", "G", "D", "A"):
            out[f"{tag}.matrices.{name}"] = np.asarray(getattr(mat, name))
        out[f"{tag}.forcing"] = np.asarray(m.forcing(100.0))
        um = m.undamped_modes()
        out[f"{tag}.undamped.frequencies_hz"] = np.asarray(um.frequencies_hz)
        out[f"{tag}.undamped.shapes"] = np.asarray(um.shapes)
        cm = m.modes(90.0)
        out[f"{tag}.modes.eigenvalues"] = np.asarray(cm.eigenvalues)
        out[f"{tag}.modes.shapes"] = np.asarray(cm.shapes)
        cb = m.campbell(np.linspace(0.0, 130.0, 101))
        out[f"{tag}.campbell.frequencies_hz"] = np.asarray(cb.frequencies_hz)
        out[f"{tag}.campbell.critical_speeds"] = np.asarray(cb.critical_speeds)
        r = m.unbalance_response(speeds)
        out[f"{tag}.response.q"] = np.asarray(r.q)
        out[f"{tag}.response.support_forces"] = np.asarray(r.support_forces)
        out[f"{tag}.response.front"] = np.asarray(r.at(m.probes[FRONT]))
        au = m.audit()
        out[f"{tag}.audit.values"] = np.array([float(rule.value) for rule in au.rules])
        out[f"{tag}.audit.passed"] = np.array([bool(rule.passed) for rule in au.rules])
        out[f"{tag}.audit.stiffness_center"] = np.asarray(au.stiffness_center)
        p = tubdrum.Profile.ramp(6.0, 125.0)
        t = np.linspace(0.0, 6.0, 301)
        lin = m.simulate(p, 6.0, t_eval=t, model="linear")
        out[f"{tag}.simulate.linear.q"] = np.asarray(lin.q)
        nl = m.simulate(p, 3.0, t_eval=t[t <= 3.0], model="nonlinear")
        out[f"{tag}.simulate.nonlinear.pose"] = np.asarray(nl.pose)
    st = hang.static_equilibrium()
    out["hanging.static.q"] = np.asarray(st.q)
    out["hanging.static.tensions"] = np.asarray(st.tensions)
    sw = ref.sweep({"drum.center": np.linspace(0.0, 0.09, 4), "spring[*].rotation_deg": [0.0, 3.0]},
                   speeds, output=FRONT, reduce="max")
    out["reference.sweep.values"] = np.asarray(sw.values)
    out["reference.sweep.at_speed"] = np.asarray(sw.at_speed)
    mc = ref.monte_carlo(16, {"unbalance[0].amount": ("uniform", 0.0, 0.3),
                              "spring[*].stiffness": ("normal_relative", 0.10)},
                         speeds, output=FRONT, reduce="max", seed=0)
    out["reference.monte_carlo.values"] = np.asarray(mc.values)
    return out


def main(keys: list[str]) -> None:
    data = outputs()
    meta = {"cpu": cpu_fingerprint(), "tubdrum": getattr(tubdrum, "__version__", "?")}
    if keys:
        stored = np.load(OUT)
        unknown = [k for k in keys if k not in data]
        if unknown:
            raise SystemExit(f"unknown keys {unknown}")
        if json.loads(str(stored["__meta__"]))["cpu"] != meta["cpu"]:
            raise SystemExit("stored on another CPU: regenerate every array instead")
        data = {k: (data[k] if k in keys else stored[k]) for k in stored.files if k != "__meta__"}
    np.savez_compressed(OUT, __meta__=np.array(json.dumps(meta)), **data)
    print(f"{OUT}: {len(data)} arrays, {len(keys) or 'all'} recomputed; {meta}")


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])

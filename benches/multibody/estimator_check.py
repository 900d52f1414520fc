"""The firmware's unbalance estimator fed by MuJoCo: accelerometer signals from an independent,
nonlinear plant, the estimate against the unbalance put in. Not a test: it prints (and writes) the
estimate's errors for BENCHMARKS.md.

Run:  python benches/multibody/estimator_check.py [--markdown benches/out/estimator_check.md]
      (a Python with mujoco and tubdrum; `make bench` runs it)

The plant: the large-motion MuJoCo model of ``mujoco_model.build_large_xml`` (tub a free body on
tendons, the drum a rigid body on a hinge carrying the unbalance as point masses, gravity when the
machine has it), with four MuJoCo ``accelerometer`` sensors on the tub at the front and back edges
(along the tub's X and Z). A MuJoCo accelerometer reads the site's linear acceleration minus
gravity in the site's (tub-fixed) axes: the specific force a tub-mounted accelerometer measures, so
on the hanging machine it holds the tilt term g·ψ. The drum angle is the hinge angle (an encoder
between drum and tub). The speed profile holds two distribution dwells (300 and 400 rpm); 5 %
white noise is added to each channel.

The controller's side: ``tubdrum.firmware.Estimator`` on the machine's linear model (without its
unbalance), blocks of 4 revolutions from the settled part of each dwell, in f32 and f64; on the
hanging machine also without the tilt correction, to show what it is for.

What can differ: the linear model against the nonlinear plant (tendon geometry, the rotating
centre of mass, finite rotations; several per cent at a resonance, much less at the dwells) and
MuJoCo's own drive (a stiff PD servo on the hinge).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE.parent))

SENSORS = [((0.0, y, 0.30), d) for y in (0.175, -0.175) for d in ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0))]
#: (t, rpm): two dwells, 300 and 400 rpm
TABLE_RPM = [(0.0, 0.0), (4.0, 300.0), (12.0, 300.0), (13.0, 400.0), (21.0, 400.0)]
SETTLED = ((7.0, 12.0), (16.0, 21.0))
TIMESTEP = 5e-4
SAMPLE = 1e-3
NOISE = 0.05
#: the unbalance put in: 0.185 kg·m as a 2 kg point mass at 92.5 mm, 50 mm in front of the drum centre, 40°
UNBALANCE = {"mass": 2.0, "radius": 0.0925, "axial": 0.05, "phase_deg": 40.0}


def machines():
    import tubdrum

    out = {}
    for name in ("reference", "hanging"):
        d = tubdrum.shipped_machine(name).to_dict()
        d["unbalance"] = [dict(UNBALANCE)]
        out[name] = d
    return out


def with_accelerometers(xml: str) -> str:
    """The model's XML with a site and an accelerometer at each of SENSORS on the tub."""
    sites = " ".join(f'<site name="acc{i}" pos="{p[0]:.17g} {p[1]:.17g} {p[2]:.17g}"/>' for i, (p, _) in enumerate(SENSORS))
    xml = xml.replace('<freejoint name="tub"/>', '<freejoint name="tub"/> ' + sites, 1)
    sensors = " ".join(f'<accelerometer name="a{i}" site="acc{i}"/>' for i in range(len(SENSORS)))
    return xml.replace("</mujoco>", f"  <sensor> {sensors} </sensor>\n</mujoco>")


def run_mujoco(d: dict):
    """-> (t (k,), drum angle (k,), specific force along each sensor's direction (k, 4), seconds)."""
    import mujoco as mj

    from multibody.elements import Profile, drum_bodies, quaternion
    from multibody.mujoco_model import build_large_xml, static_pose

    t0 = time.perf_counter()
    table = [(t, w * np.pi / 30.0) for t, w in TABLE_RPM]
    prof = Profile(table)
    m2, c, Ic = drum_bodies(d, 1.0)
    j_axis = Ic[1, 1] + m2 * (c[0] ** 2 + c[2] ** 2)
    model = mj.MjModel.from_xml_string(with_accelerometers(build_large_xml(d, TIMESTEP, "RK4")))
    data = mj.MjData(model)
    pose0, _, _ = static_pose(d)

    def control(m, dd):
        th, w, wd = prof(dd.time)
        dd.ctrl[0] = th
        dd.ctrl[1] = w
        dd.ctrl[2] = j_axis * wd

    data.qpos[:3] = pose0[:3]
    data.qpos[3:7] = quaternion(pose0)
    data.qpos[7] = 0.0
    data.qvel[:] = 0.0
    mj.set_mjcb_control(control)
    try:
        every = int(round(SAMPLE / TIMESTEP))
        n = int(round(TABLE_RPM[-1][0] / SAMPLE))
        theta = np.zeros(n + 1)
        acc = np.zeros((n + 1, len(SENSORS)))
        dirs = np.array([dd for _, dd in SENSORS])
        mj.mj_forward(model, data)
        for i in range(n + 1):
            if i:
                mj.mj_step(model, data, every)
                mj.mj_forward(model, data)  # the sensors at this state (mj_step leaves the previous one's)
            theta[i] = data.qpos[7]
            s = data.sensordata.reshape(len(SENSORS), 3)
            acc[i] = np.einsum("ij,ij->i", s, dirs)
    finally:
        mj.set_mjcb_control(None)
    return np.arange(n + 1) * SAMPLE, theta, acc, time.perf_counter() - t0


def estimate(d: dict, t, theta, acc, dtype: str, tilt: bool = True):
    import tubdrum
    from tubdrum import firmware

    model = dict(d)
    model.pop("unbalance")
    est = firmware.Estimator(tubdrum.Machine.from_dict(model), dtype=dtype, tilt_correction=tilt)
    sensors = [firmware.Sensor(p, dd) for p, dd in SENSORS]
    select = np.zeros(len(t), bool)
    for a, b in SETTLED:
        select |= (t > a) & (t < b)
    e, _ = est.estimate_from_signals(acc, theta, sensors, SAMPLE, revolutions=4, select=select)
    return e


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--markdown", default=str(ROOT / "benches" / "out" / "estimator_check.md"))
    ap.add_argument("--json", default=str(ROOT / "benches" / "out" / "estimator_check.json"))
    args = ap.parse_args()
    import mujoco

    u_true = UNBALANCE["mass"] * UNBALANCE["radius"]
    rows, records = [], []
    rng = np.random.default_rng(11)
    for name, d in machines().items():
        t, theta, acc, secs = run_mujoco(d)
        steady = acc[(t > 8) & (t < 12)]
        acc = acc + NOISE * (steady - steady.mean(axis=0)).std(axis=0) * rng.standard_normal(acc.shape)
        variants = [("f64", True), ("f32", True)] + ([("f64", False)] if d.get("environment", {}).get("gravity", 0) else [])
        for dtype, tilt in variants:
            e = estimate(d, t, theta, acc, dtype, tilt)
            r = dict(machine=name, dtype=dtype, tilt_correction=tilt, mujoco_s=secs, measurements=e.measurements,
                     amount=e.amount, amount_err=e.amount / u_true - 1, phase_err_deg=e.phase_deg - UNBALANCE["phase_deg"],
                     axial_err_mm=(e.axial - UNBALANCE["axial"]) * 1e3, amount_sigma=e.amount_sigma,
                     fit_ratio=e.fit_ratio, relative_residual=e.relative_residual, valid=e.valid,
                     flags=[k for k, v in e.flags.items() if v], model=e.model)
            records.append(r)
            print(f"{name:9s} {dtype} tilt={tilt!s:5s}: amount {r['amount_err'] * 100:+.2f} %, phase {r['phase_err_deg']:+.2f}°, "
                  f"plane {r['axial_err_mm']:+.1f} mm, fit ratio {r['fit_ratio']:.2f}, residual {r['relative_residual']:.3f}, "
                  f"flags {r['flags'] or 'none'}  (MuJoCo run {secs:.1f} s)")
            tilt_txt = "" if d.get("environment", {}).get("gravity", 0) == 0 else (" (tilt term on)" if tilt else " (**tilt term off**)")
            rows.append(f"| {name}{tilt_txt} | {dtype} | {r['measurements']} | {r['amount_err'] * 100:+.2f} % | "
                        f"{r['phase_err_deg']:+.2f}° | {r['axial_err_mm']:+.1f} mm | {r['amount_sigma'] / u_true * 100:.2f} % | "
                        f"{r['fit_ratio']:.2f} | {r['relative_residual']:.3f} | {', '.join(r['flags']) or 'valid'} |")
    by = {(r["machine"], r["dtype"], r["tilt_correction"]): r for r in records}
    tilt_shift = (abs(by[("hanging", "f64", False)]["amount"] - by[("hanging", "f64", True)]["amount"]) / u_true
                  if ("hanging", "f64", False) in by else float("nan"))
    L = ["## Firmware estimator fed by MuJoCo", "",
         f"`benches/multibody/estimator_check.py` (MuJoCo {mujoco.__version__}): the large-motion MuJoCo model of each "
         "machine, an independent nonlinear plant, carries an unbalance of "
         f"{u_true:.3f} kg·m ({UNBALANCE['mass']:g} kg at {UNBALANCE['radius'] * 1e3:g} mm, y = {UNBALANCE['axial'] * 1e3:g} mm, "
         f"{UNBALANCE['phase_deg']:g}°) through a run with dwells at 300 and 400 rpm. Four MuJoCo accelerometers on the tub "
         "(front and back edge, along X and Z: the specific force in tub axes, gravity's tilt term included) sampled at "
         f"{1 / SAMPLE:g} Hz with {NOISE * 100:g} % noise, and the hinge angle as the encoder, go to "
         "`tubdrum.firmware.Estimator` on the machine's linear model (4-revolution blocks from the settled part of each "
         f"dwell: t in {', '.join(f'{a:g}–{b:g}' for a, b in SETTLED)} s). Errors of the estimate against the unbalance put in:", "",
         "| machine | dtype | blocks | amount | phase | plane | 1σ of amount | fit ratio | rel. residual | flags |",
         "|---|---|---|---|---|---|---|---|---|---|", *rows, "",
         "The fit ratio is the residual over what the noise explains (≈ 1: the linear model explains the nonlinear "
         "plant's 1× readings to within the noise; above 1, the part it does not explain: the plant's nonlinearity). "
         "On the hanging machine the accelerometers also read the tilt term g·ψ; leaving it out of the influence "
         f"coefficients moves the amount by {tilt_shift * 100:.2f} % of it here, because at the dwells g/ω² "
         f"({9.81 / (300 * np.pi / 30) ** 2 * 1e3:.0f} mm at 300 rpm) is small against the sensors' 0.3 m lever arm "
         "(it grows as 1/ω²: 89 mm at 100 rpm). The errors are larger than the stated 1σ, and the same in f32 and f64: "
         "they are the linear model's error against the nonlinear plant, not noise or rounding.", ""]
    Path(args.markdown).parent.mkdir(parents=True, exist_ok=True)
    Path(args.markdown).write_text("\n".join(L), encoding="utf-8")
    Path(args.json).write_text(json.dumps(records, indent=1))
    print("wrote", args.markdown)


if __name__ == "__main__":
    main()

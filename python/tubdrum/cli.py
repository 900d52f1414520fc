"""The ``tubdrum`` command: every analysis from a scenario file, readable text or ``--json``.

Speeds are given and shown in rpm unless ``--hz`` or ``--rad-s`` is set; amplitudes in mm.
Exit codes: 0 success; 2 usage error, bad scenario (the message names the field) or a request
refused up front as too large; 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from . import errors, fmt
from .units import check_speeds

RAW = argparse.RawDescriptionHelpFormatter


# ----------------------------------------------------------------------------- helpers
class Units:
    """Speed units chosen on the command line (computation is always rad/s)."""

    def __init__(self, args):
        self.name = "hz" if getattr(args, "hz", False) else "rad_s" if getattr(args, "rad_s", False) else "rpm"
        self.label = {"rpm": "rpm", "hz": "Hz", "rad_s": "rad/s"}[self.name]
        self.factor = {"rpm": math.pi / 30.0, "hz": 2.0 * math.pi, "rad_s": 1.0}[self.name]  # unit -> rad/s

    def to_rad_s(self, v):
        return np.asarray(v, dtype=float) * self.factor

    def from_rad_s(self, w):
        return np.asarray(w, dtype=float) / self.factor

    def key(self, base):
        return f"{base}_{self.name}"


def _machine(path):
    from .machine import load, reference_machine

    if path is None or path == "reference":
        return reference_machine()
    if path in ("hanging", "friction", "cabinet") and not os.path.exists(path):
        from .machine import shipped_machine

        return shipped_machine(path)
    return load(path)


def _speeds(args, m, units: Units, n_default=1201):
    """Speeds in rad/s from ``--speeds START:STOP[:N]`` (in the chosen unit) or the file's range."""
    spec = getattr(args, "speeds", None)
    if spec:
        parts = spec.split(":")
        try:
            if len(parts) not in (2, 3):
                raise ValueError
            lo, hi = float(parts[0]), float(parts[1])
            n = int(parts[2]) if len(parts) == 3 else n_default
        except ValueError:
            raise errors.ArgumentError(f"--speeds: expected START:STOP[:N] in {units.label}, got {spec!r}") from None
        check_speeds([lo, hi], "--speeds", units.label, units.factor)
        if not (lo < hi and 2 <= n <= 10_000_000):
            raise errors.ArgumentError(f"--speeds: need 0 <= START < STOP and 2 <= N <= 1e7, got {spec!r}")
        return np.linspace(units.to_rad_s(lo), units.to_rad_s(hi), n)
    lo, hi = m.speed_range
    lo = max(lo, hi * 1e-3)  # a zero speed has no unbalance force; start just above it
    return np.linspace(lo, hi, n_default)


def _point_arg(m, spec):
    if spec is None:
        return None
    if spec in m.probes:
        return spec
    try:
        xyz = [float(v) for v in spec.split(",")]
    except ValueError:
        xyz = []
    if len(xyz) != 3:
        raise errors.ArgumentError(f"--point: expected a probe name {sorted(m.probes)} or x,y,z in m, got {spec!r}")
    try:
        m.point(xyz)  # the API's check of a point, named as the user wrote it
    except errors.ArgumentError as e:
        raise errors.ArgumentError("--point" + str(e)[len("point"):]) from None
    return xyz


def _emit_json(obj):
    def default(o):
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, (np.floating, np.integer)):
            return o.item()
        if isinstance(o, np.bool_):
            return bool(o)
        raise TypeError(f"not JSON serialisable: {type(o).__name__}")

    def clean(o):  # JSON has no NaN or inf: an undefined value is null
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items()}
        if isinstance(o, (list, tuple)):
            return [clean(v) for v in o]
        if isinstance(o, np.ndarray):
            return clean(o.tolist())
        if isinstance(o, (float, np.floating)):
            return float(o) if math.isfinite(o) else None
        return o

    print(json.dumps(clean(obj), indent=2, default=default, allow_nan=False))


def _write_csv(directory, name, header, columns):
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    arr = np.column_stack([np.asarray(c) for c in columns])
    path = d / f"{name}.csv"
    np.savetxt(path, arr, delimiter=",", header=",".join(header), comments="", fmt="%.10g")
    return path


def _save_plot(fig, directory, name, svg):
    from .plotting import pyplot, save

    p = save(fig, Path(directory) / name, svg=svg)
    pyplot().close(fig)
    return p


def _mm(v):
    return 1e3 * np.asarray(v)


def _print_warnings(warnings):
    """Each warning on its own line after the results (``--json`` puts them under "warnings")."""
    for w in warnings:
        print(f"warning: {w}")


# ----------------------------------------------------------------------------- commands
def _check_summary(m) -> dict:
    mat = m.matrices()
    um = m.undamped_modes()
    out = {
        "name": m.name,
        "total_mass_kg": m.total_mass,
        "center_of_mass_m": m.center_of_mass.tolist(),
        "supports": m.support_names,
        "probes_m": {k: v.tolist() for k, v in m.probes.items()},
        "speed_range_rpm": list(m.speed_range_rpm),
        "paper_projection": m.uses_paper_projection,
        "natural_frequencies_hz": um.frequencies_hz.tolist(),
        "rigid_body_modes": um.rigid_body.tolist(),
        "matrices_si": {"M": mat.M.tolist(), "G_per_rad_s": m.matrices(speed=1.0).G.tolist(),
                        "D": mat.D.tolist(), "A": mat.A.tolist()},
    }
    if m.has_cabinet:
        cab = m.to_dict()["cabinet"]
        out["cabinet"] = {"mass_kg": cab["mass"], "center_m": cab["center"], "feet": m.foot_names,
                          "model": "linear, 12 coordinates (tub + cabinet on its feet)"}
    if m.has_static_load:
        st = m.static_equilibrium()
        if st.foot_forces is not None:
            out["cabinet"]["static_foot_forces_n"] = st.foot_forces.tolist()
        out["gravity_m_s2"] = m.gravity
        out["static_equilibrium"] = {
            "q": st.q.tolist(), "sag_m": st.sag,
            "tensions_n": [None if not np.isfinite(t) else float(t) for t in st.tensions],
            "weight_shares": [None if not np.isfinite(w) else float(w) for w in st.weight_shares],
            "model": st.model}
    from .diagnostics import machine_warnings

    warnings = []
    if "speed_rpm" not in (m.to_dict().get("operation") or {}):
        lo, hi = m.speed_range_rpm
        warnings.append(f"no [operation] speed_rpm: the default range {lo:.0f}-{hi:.0f} rpm is used by every analysis")
    warnings += machine_warnings(m)
    if m.has_cabinet:
        from . import cabinet

        warnings += cabinet.warnings(m)
    try:
        from ._core import audit_geometry

        c = audit_geometry(m._native)["stiffness"]["center"]
        out["stiffness_center_m"] = None if c is None or not np.all(np.isfinite(c)) else list(map(float, c))
    except errors.TubdrumError:
        out["stiffness_center_m"] = None
    if out["stiffness_center_m"] is None:
        warnings.append("no centre of stiffness: the springs do not resist translation along X, Y and Z")
    out["warnings"] = warnings
    return out


def cmd_check(args) -> int:
    m = _machine(args.file)
    s = _check_summary(m)
    if args.json:
        _emit_json(s)
        return 0
    print(f"{m.name}: valid")
    print(f"  total mass        {m.total_mass:.2f} kg" + (" (tub + drum; the cabinet's below)" if m.has_cabinet else ""))
    c = m.center_of_mass * 1e3
    print(f"  centre of mass    ({fmt.num(c[0], 1)}, {fmt.num(c[1], 1)}, {fmt.num(c[2], 1)}) mm from the tub's centre of mass")
    if s.get("stiffness_center_m") is not None:
        k = np.array(s["stiffness_center_m"]) * 1e3
        print(f"  stiffness centre  ({fmt.num(k[0], 1)}, {fmt.num(k[1], 1)}, {fmt.num(k[2], 1)}) mm")
    else:
        print("  stiffness centre  none (the springs do not resist every translation)")
    print(f"  supports          {', '.join(m.support_names)}")
    for k, p in m.probes.items():
        print(f"  probe             {k}: ({fmt.num(p[0] * 1e3, 0)}, {fmt.num(p[1] * 1e3, 0)}, {fmt.num(p[2] * 1e3, 0)}) mm")
    lo, hi = m.speed_range_rpm
    print(f"  speed range       {fmt.num(lo, 0)}–{fmt.num(hi, 0)} rpm")
    if "static_equilibrium" in s:
        st = s["static_equilibrium"]
        q = st["q"]
        print(f"  gravity           {fmt.num(m.gravity, 3)} m/s^2: static equilibrium (exact element geometry)")
        print(f"  static pose       x, y, z = {fmt.num(q[0] * 1e3, 2)}, {fmt.num(q[1] * 1e3, 2)}, {fmt.num(q[2] * 1e3, 2)} mm; "
              f"alpha, beta, gamma = {fmt.num(q[3] * 1e3, 3)}, {fmt.num(q[4] * 1e3, 3)}, {fmt.num(q[5] * 1e3, 3)} mrad")
        names = m.support_names
        for i, t in enumerate(st["tensions_n"]):
            share = st["weight_shares"][i]
            share_txt = "" if share is None else f", carries {share:.1%} of the weight"
            if t is not None:
                print(f"  tension           {names[i]}: {fmt.num(t, 1)} N{share_txt}")
            elif share is not None and share != 0:
                print(f"  support           {names[i]}: carries {share:.1%} of the weight")
    if "cabinet" in s:
        cab = s["cabinet"]
        print(f"  cabinet           {fmt.num(cab['mass_kg'], 2)} kg on {len(cab['feet'])} feet: 12 coordinates "
              f"(the tub's six, then the cabinet's about its centre)")
        for name, ff in zip(cab["feet"], cab.get("static_foot_forces_n", [])):
            print(f"  foot              {name}: static load {fmt.num(ff[2], 1)} N")
    f = ", ".join(fmt.num(v, 3) for v in s["natural_frequencies_hz"])
    about = "about the static equilibrium" if m.has_static_load else "at rest"
    print(f"  natural freqs     {f} Hz (undamped, {about})")
    if m.uses_paper_projection:
        print("  note: some elements use the paper's projections (projection = \"paper\")")
    _print_warnings(s["warnings"])
    return 0


def cmd_modes(args) -> int:
    m = _machine(args.file)
    units = Units(args)
    um = m.undamped_modes(friction=args.friction)
    speed = None if args.speed is None else check_speeds(args.speed, "--speed", units.label, units.factor)
    cm = m.modes(speed, friction=args.friction) if speed is not None else None
    if args.json:
        out = {"name": m.name, "friction": um.friction, "undamped": {"frequencies_hz": um.frequencies_hz, "rigid_body": um.rigid_body,
                                             "dominant": um.dominant_coordinates(), "shapes": um.shapes}}
        if cm is not None:
            out["at_speed"] = {units.key("speed"): args.speed, "frequencies_hz": cm.frequencies_hz,
                               "damping_ratios": cm.damping_ratios, "whirl": list(cm.whirl),
                               "eigenvalues_re_per_s": np.real(cm.eigenvalues), "eigenvalues_im_rad_s": np.imag(cm.eigenvalues)}
        _emit_json(out)
    else:
        fr = f" (friction dampers {um.friction})" if um.friction else ""
        print(f"{m.name}\n\nUndamped modes at rest (A φ = λ M φ){fr}:")
        print(um.table())
        if cm is not None:
            print(f"\nDamped gyroscopic modes at {args.speed:g} {units.label}:")
            print(cm.table())
    if args.csv:
        _write_csv(args.csv, "undamped_modes", ["mode", "frequency_hz"], [np.arange(1, len(um.frequencies_hz) + 1), um.frequencies_hz])
    if args.plot:
        target = cm if cm is not None else um
        if hasattr(target, "plot"):
            _save_plot(target.plot(), args.plot, "modes", args.svg)
    return 0


def cmd_campbell(args) -> int:
    m = _machine(args.file)
    units = Units(args)
    speeds = _speeds(args, m, units, n_default=401)
    try:
        harmonics = tuple(float(h) for h in args.harmonics.split(",")) if args.harmonics else (1.0,)
    except ValueError:
        raise errors.ArgumentError(f"--harmonics: expected excitation orders such as 1,2, got {args.harmonics!r}") from None
    harmonics = tuple(int(h) if h.is_integer() else h for h in harmonics)
    cb = m.campbell(speeds, harmonics=harmonics, friction=args.friction)
    crit = _critical_rows(cb, units)
    if args.json:
        _emit_json({"name": m.name, "friction": cb.friction, units.key("speeds"): units.from_rad_s(cb.speeds),
                    "frequencies_hz": cb.frequencies_hz, "critical_speeds": crit})
    else:
        print(f"{m.name}\nCampbell diagram over {units.from_rad_s(speeds[0]):.0f}–{units.from_rad_s(speeds[-1]):.0f} {units.label}, "
              f"{len(speeds)} speeds, harmonics {harmonics}"
              + (f", friction dampers {cb.friction}" if cb.friction else "") + "\n")
        print(f"Critical speeds ({len(crit)}):")
        for r in crit:
            print(f"  {fmt.num(r[units.key('speed')], 2):>9} {units.label}  mode {r['mode']:<2} {r.get('whirl', ''):<8} ζ = {fmt.num(r.get('damping_ratio', float('nan')), 3)}"
                  + (f"  ({r['harmonic']}x)" if r.get("harmonic", 1) != 1 else ""))
    if args.csv:
        _write_csv(args.csv, "campbell", [units.key("speed")] + [f"branch{k}_hz" for k in range(cb.frequencies_hz.shape[1])],
                   [units.from_rad_s(cb.speeds)] + [cb.frequencies_hz[:, k] for k in range(cb.frequencies_hz.shape[1])])
    if args.plot:
        _save_plot(cb.plot(), args.plot, "campbell", args.svg)
    return 0


def _critical_rows(cb, units):
    rows = []
    details = getattr(cb, "critical", None)
    if details is not None:
        for c in details:
            rows.append({units.key("speed"): float(units.from_rad_s(c.speed)), "speed_rad_s": float(c.speed),
                         "mode": int(c.mode) + 1, "branch_index": int(c.mode), "whirl": str(c.whirl), "damping_ratio": float(c.damping_ratio),
                         "harmonic": int(getattr(c, "harmonic", 1))})
    else:
        for w in np.asarray(cb.critical_speeds):
            rows.append({units.key("speed"): float(units.from_rad_s(w)), "speed_rad_s": float(w), "mode": -1})
    return rows


def cmd_frf(args) -> int:
    m = _machine(args.file)
    units = Units(args)
    speeds = _speeds(args, m, units)
    if args.balance_harmonics != 1 and args.model == "linear":
        from .errors import ArgumentError

        raise ArgumentError("--balance-harmonics: more than one harmonic is a harmonic balance; use --model harmonic-balance")
    r = m.unbalance_response(speeds, model=args.model, friction=args.friction,
                             **({"harmonics": args.balance_harmonics} if args.balance_harmonics != 1 else {}))
    hb = r.model == "harmonic-balance"
    point = _point_arg(m, args.point)
    points = [point] if point is not None else (list(m.probes) or [[0.0, 0.0, 0.0]])
    scale, amp_label = (2.0, "peak-to-peak") if args.ptp else (1.0, "0-peak")
    peaks_how = "largest on the path" if hb else "refined between grid speeds"
    model_name = "harmonic-balance" if hb else ("linear" + (f" (friction {r.friction})" if r.friction else ""))
    out = {"name": m.name, "model": model_name, "amplitude": amp_label,
           "peaks": f"largest single-direction amplitude, {peaks_how}", "points": []}
    if hb:
        out["structure"] = r.structure
    if not args.json:
        print(f"{m.name}\nSteady-state unbalance response ({model_name}{': ' + r.structure if hb else ''}), {fmt.num(units.from_rad_s(speeds[0]), 0)}–{fmt.num(units.from_rad_s(speeds[-1]), 0)} {units.label} "
              f"({len(speeds)} speeds), {amp_label} amplitudes per direction; peaks {peaks_how}\n")
    if hb:
        out["path"] = _hb_path(r, points[0], units, scale, args.json)
    speeds = r.speeds
    for p in points:
        amp = np.abs(r.at(p)) * scale
        pk, pw = r.peak_amplitudes(p)
        name = p if isinstance(p, str) else "({:g}, {:g}, {:g}) m".format(*p)
        row = {"point": name}
        if not args.json:
            print(f"  {name}:")
        for j, ax in enumerate("xyz"):
            row[f"peak_{ax}_mm"] = float(pk[j] * scale * 1e3)
            row[f"peak_{ax}_" + units.key("speed")] = float(units.from_rad_s(pw[j]))
            row[f"top_speed_{ax}_mm"] = float(amp[-1, j] * 1e3)
            if not args.json:
                print(f"    {ax}: peak {fmt.num(pk[j] * scale * 1e3, 3):>8} mm at {fmt.num(units.from_rad_s(pw[j]), 1):>7} {units.label};"
                      f"  {fmt.num(amp[-1, j] * 1e3, 3):>7} mm at {fmt.num(units.from_rad_s(speeds[-1]), 0)} {units.label}")
        out["points"].append(row)
        if args.csv:
            safe = "".join(ch if ch.isalnum() else "_" for ch in name)
            _write_csv(args.csv, f"response_{safe}", [units.key("speed")] + [f"{a}_{amp_label}_mm" for a in "xyz"],
                       [units.from_rad_s(speeds)] + [amp[:, j] * 1e3 for j in range(3)])
    fpk, _ = r.support_force_peaks()
    out["support_force_peaks_n"] = {n: float(fpk[i]) for i, n in enumerate(m.support_names)}
    if m.has_cabinet:
        ffp, ffw = r.foot_force_peaks()
        out["foot_force_peaks_n"] = {n: float(ffp[i]) for i, n in enumerate(m.foot_names)}
        out["floor_force_peak_n"] = float(ffp[-1])
        out["floor_force_peak_" + units.key("speed")] = float(units.from_rad_s(ffw[-1]))
    out["warnings"] = r.warnings
    validity = r.linear_validity
    out["linear_validity"] = {"strain": validity.strain, "element": validity.element,
                              "rotation_rad": validity.rotation, "verdict": validity.verdict}
    clear = m.clearance(response=r) if m.stop_names else None
    if clear is not None:
        out["stops"] = _clearance_rows(clear, units)
    if not args.json:
        print("\n  support forces (peak of |F|, N, refined):")
        for i, n in enumerate(m.support_names):
            print(f"    {n:<16} {fmt.num(fpk[i], 1):>9} N")
        if m.has_cabinet:
            print("\n  foot forces (the floor's dynamic reaction, peak of |F|, N, refined; 12-coordinate model):")
            for n in m.foot_names:
                print(f"    {n:<16} {fmt.num(out['foot_force_peaks_n'][n], 1):>9} N")
            print(f"    {'total floor force':<16} {fmt.num(out['floor_force_peak_n'], 1):>9} N at "
                  f"{fmt.num(out['floor_force_peak_' + units.key('speed')], 1)} {units.label}")
        if clear is not None:
            print(f"\n  end stops (clearance margin = clearance - static approach - orbit excursion; {clear.model}):")
            for row in out["stops"]:
                print(_clearance_line(row, units))
        if getattr(r, "harmonics", 1) > 1:
            # the response is the large-motion model's own: its size is reported, not a remedy
            where = f" ({validity.element})" if validity.element else ""
            reach = {"linear": "within the linear model's range", "approximate": "where the linear model is approximate",
                     "outside": "beyond the linear model's range"}[validity.verdict]
            print(f"\n  large-motion model: element strain ε = {validity.strain:.2%}{where}, rotations up to "
                  f"{validity.rotation:.3g} rad, {reach}; this balance keeps the exact geometry there.")
        else:
            hint = (" For the steady state with the exact geometry: --balance-harmonics 7."
                    if hb and validity.verdict != "linear" else "")
            print(f"\n  {validity}{hint}")
        _print_warnings(out["warnings"])
    else:
        _emit_json(out)
    if args.plot:
        _save_plot(r.plot(points[0]), args.plot, "response", args.svg)
        _save_plot(r.plot("total_force", title="Total force transmitted to the cabinet"), args.plot, "support_force", args.svg)
        if m.has_cabinet:
            _save_plot(r.plot("floor_force", title="Total force on the floor"), args.plot, "floor_force", args.svg)
    return 0


def _hb_path(r, point, units, scale, quiet) -> dict:
    """The harmonic-balance path: JSON rows of every point, and (unless ``quiet``) a table of about
    24 points with every fold and the first and last unstable point."""
    amp = np.abs(r.at(point)) * scale
    w = units.from_rad_s(r.path_speeds)
    path = {units.key("speed"): w.tolist(), "amplitude_mm": (amp * 1e3).tolist(), "stable": r.stable.tolist(),
            "fold": r.is_fold.tolist(), "folds_" + units.key("speed"): units.from_rad_s(r.folds).tolist(),
            "steps": r.steps, "newton_iterations": r.newton_iterations,
            "stability": "slow flow of the first harmonic (first-order averaging; agrees with Hill's method)"}
    if quiet:
        return path
    n = len(w)
    show = set(np.linspace(0, n - 1, min(n, 24)).astype(int).tolist()) | set(np.nonzero(r.is_fold)[0].tolist())
    uns = np.nonzero(~r.stable)[0]
    if uns.size:
        show |= {int(uns[0]), int(uns[-1])}
    name = point if isinstance(point, str) else "point"
    folds = ", ".join(f"{fmt.num(v, 1)}" for v in units.from_rad_s(r.folds))
    folds = f"folds at {folds} {units.label}" if folds else "no folds"
    if getattr(r, "harmonics", 1) > 1:
        print(f"  multi-harmonic balance at the {n} points of the first-harmonic path ({r.newton_iterations} Newton "
              f"iterations); stability and folds below are the first-harmonic balance's: {folds}, {uns.size} unstable points")
    else:
        print(f"  harmonic-balance path: {n} points ({r.steps} continuation steps, {r.newton_iterations} Newton "
              f"iterations); {folds}; {uns.size} unstable points (slow-flow stability)")
    print(f"    {'speed [' + units.label + ']':>14} {name + ' x, y, z [mm]':>34}  stable  fold")
    for i in sorted(show):
        a = amp[i] * 1e3
        print(f"    {fmt.num(w[i], 2):>14} {fmt.num(a[0], 3):>11} {fmt.num(a[1], 3):>11} {fmt.num(a[2], 3):>11}  "
              f"{'yes' if r.stable[i] else 'NO':>6}  {'fold' if r.is_fold[i] else ''}")
    print()
    return path


def _clearance_rows(clear, units) -> list[dict]:
    """One JSON row per stop of a :class:`tubdrum.clearance.ClearanceResult`."""
    rows = []
    for j, name in enumerate(clear.stop_names):
        i = int(np.argmin(clear.margin[:, j]))
        fc = clear.first_contact_speed[j]
        rows.append({"stop": name, "clearance_mm": float(clear.clearance[j] * 1e3),
                     "smallest_margin_mm": float(clear.margin[i, j] * 1e3),
                     "smallest_margin_at_" + units.key("speed"): float(units.from_rad_s(clear.speeds[i])),
                     "first_contact_" + units.key("speed"): None if fc is None else float(units.from_rad_s(fc)),
                     "model": clear.model})
    return rows


def _clearance_line(row, units) -> str:
    fc = row["first_contact_" + units.key("speed")]
    contact = "no contact" if fc is None else f"first contact at {fmt.num(fc, 1)} {units.label}"
    return (f"    {row['stop']:<16} clearance {fmt.num(row['clearance_mm'], 2):>7} mm, smallest margin "
            f"{fmt.num(row['smallest_margin_mm'], 3):>8} mm at {fmt.num(row['smallest_margin_at_' + units.key('speed')], 1)} "
            f"{units.label}; {contact}")


def cmd_friction(args) -> int:
    from .friction import TOP_SPEED, friction_study

    m = _machine(args.file)
    units = Units(args)
    if not m.has_friction:
        raise errors.ArgumentError(f"FILE: {m.name!r} has no friction damper (a [[damper]] with `friction`)")
    speeds = _speeds(args, m, units, n_default=600)
    speeds = speeds[speeds > 0]
    top = float(units.to_rad_s(args.top_speed)) if args.top_speed is not None else TOP_SPEED
    frictions = None
    if args.frictions:
        try:
            frictions = [float(v) for v in args.frictions.split(",")]
        except ValueError:
            raise errors.ArgumentError(f"--frictions: expected comma-separated forces in N, got {args.frictions!r}") from None
    st = friction_study(m, frictions, speeds=speeds[speeds <= top], probe=_point_arg(m, args.point), top_speed=top)
    if args.json:
        _emit_json(st.to_dict())
    else:
        print(st.text())
    if args.plot:
        _save_plot(st.plot(), args.plot, "friction_tradeoff", args.svg)
    return 0


def cmd_simulate(args) -> int:
    from .transient import Profile

    m = _machine(args.file)
    units = Units(args)
    if args.ramp:
        try:
            dur, top = (float(v) for v in args.ramp.split(":"))
        except ValueError:
            raise errors.ArgumentError(f"--ramp: expected SECONDS:SPEED, got {args.ramp!r}") from None
        profile = Profile.ramp(dur, check_speeds(top, "--ramp", units.label, units.factor))
        t_end = dur if args.t_end is None else args.t_end
    else:
        try:
            profile = Profile.from_machine(m)
        except errors.ArgumentError:
            raise errors.ArgumentError("--ramp: the file has no [operation] profile; give --ramp SECONDS:SPEED "
                                       "(or add profile = [[t_s, rpm], ...] under [operation])") from None
        t_end = profile.duration if args.t_end is None else args.t_end
    if not (math.isfinite(t_end) and t_end > 0):
        raise errors.ArgumentError(f"--t-end: must be a finite time > 0 s, got {t_end:g}")
    point = _point_arg(m, args.point) or (next(iter(m.probes)) if m.probes else [0.0, 0.0, 0.0])
    tr = m.simulate(profile, t_end, method=args.method, model=args.model)
    if getattr(m, "has_cabinet", False):
        return _simulate_on_feet(args, m, tr, units)
    env = tr.envelope(point)
    validity = tr.linear_validity
    out = {"name": m.name, "model": tr.model, "method": tr.method, "t_end_s": float(t_end), "samples": int(len(tr.t)),
           "linear_validity": None if validity is None else
           {"strain": validity.strain, "element": validity.element, "rotation_rad": validity.rotation,
            "verdict": validity.verdict},
           "point": point if isinstance(point, str) else list(point),
           "peak_amplitude_mm": float(env.peak * 1e3), "peak_direction": env.peak_direction,
           "peak_at_" + units.key("speed"): float(units.from_rad_s(env.peak_speed)),
           "max_excursion_mm": float(np.max(env.excursion) * 1e3), "warnings": list(tr.warnings)}
    if tr.stop_names:
        out["stops"] = []
        for j, name in enumerate(tr.stop_names):
            hit = np.flatnonzero(tr.stop_forces[:, j] > 0)
            out["stops"].append({
                "stop": name, "smallest_gap_mm": float(tr.stop_min_gaps[j] * 1e3),
                "impacts": int(tr.stop_impacts[j]), "peak_force_n": float(tr.stop_peak_forces[j]),
                "first_contact_" + units.key("speed"): float(units.from_rad_s(tr.speed[hit[0]])) if hit.size else None,
                "first_contact_t_s": float(tr.t[hit[0]]) if hit.size else None})
    if tr.damper_forces is not None and m.has_friction:
        out["damper_force_peaks_n"] = {n: (None if np.all(np.isnan(tr.damper_forces[:, i])) else
                                           float(np.nanmax(np.abs(tr.damper_forces[:, i]))))
                                       for i, n in enumerate(m.support_names[m.n_springs:])}
    if args.json:
        _emit_json(out)
    else:
        model = "exact large-motion model" if tr.model == "nonlinear" else "linear model"
        print(f"{m.name}\nTime integration from rest to t = {t_end:g} s ({model}, {tr.method}, {len(tr.t)} samples)")
        print(f"  largest single-direction amplitude at {out['point']} (half peak-to-peak per revolution): "
              f"{fmt.num(out['peak_amplitude_mm'], 3)} mm ({env.peak_direction}) at {fmt.num(out['peak_at_' + units.key('speed')], 1)} {units.label}")
        print(f"  largest excursion from rest: {fmt.num(out['max_excursion_mm'], 3)} mm")
        for row in out.get("stops", []):
            fc = row["first_contact_" + units.key("speed")]
            contact = ("no contact" if fc is None else
                       f"first contact at {fmt.num(fc, 1)} {units.label} (t = {fmt.num(row['first_contact_t_s'], 3)} s)")
            note = " (the linear model sees no wall)" if tr.model != "nonlinear" and row["smallest_gap_mm"] < 0 else ""
            print(f"  stop {row['stop']!r}: smallest gap {fmt.num(row['smallest_gap_mm'], 3)} mm{note}, "
                  f"{row['impacts']} impacts, peak contact force {fmt.num(row['peak_force_n'], 1)} N; {contact}")
        for n, f in out.get("damper_force_peaks_n", {}).items():
            if f is not None:
                print(f"  damper {n!r}: largest axial force {fmt.num(f, 1)} N")
        if validity is not None:
            print(f"  {validity}")
        _print_warnings(out["warnings"])
    if args.csv:
        q = tr.vibration_at(point)
        _write_csv(args.csv, "simulation", ["t_s", units.key("speed"), "x_mm", "y_mm", "z_mm"],
                   [tr.t, units.from_rad_s(tr.speed)] + [q[:, j] * 1e3 for j in range(3)])
    if args.plot:
        _save_plot(tr.plot(point), args.plot, "simulation", args.svg)
        if tr.stop_names or m.has_friction:
            _save_plot(tr.plot_contacts(), args.plot, "contacts", args.svg)
        _save_plot(tr.plot_envelope(point), args.plot, "envelope", args.svg)
    return 0


def _simulate_on_feet(args, m, tr, units) -> int:
    """`simulate` of a machine on its feet: each foot's load range, when it slips or lifts, the drift."""
    sp = lambda w: None if not np.isfinite(w) else float(units.from_rad_s(w))  # noqa: E731
    out = {"name": m.name, "model": tr.model, "t_end_s": float(tr.t[-1]), "samples": int(len(tr.t)), "step_s": tr.step,
           "walk_" + units.key("speed"): None if tr.walk_speed is None else float(units.from_rad_s(tr.walk_speed)),
           "feet": [{"foot": n, "normal_min_n": float(tr.foot_forces[:, j, 2].min()),
                     "normal_max_n": float(tr.foot_forces[:, j, 2].max()),
                     "slips_at_" + units.key("speed"): sp(tr.first_slip_speed[j]),
                     "lifts_at_" + units.key("speed"): sp(tr.first_lift_speed[j]),
                     "drift_mm": float(np.hypot(*tr.slide[-1, j]) * 1e3)} for j, n in enumerate(tr.foot_names)]}
    if args.json:
        _emit_json(out)
    else:
        print(tr.summary())
    if args.plot:
        from .plotting import new_figure

        fig, (ax1, ax2) = new_figure(nrows=2, height=6.0, sharex=True)
        x = units.from_rad_s(tr.speed)
        for j, n in enumerate(tr.foot_names):
            ax1.plot(x, tr.foot_forces[:, j, 2], lw=0.6, label=n)
            ax2.plot(x, np.hypot(tr.slide[:, j, 0], tr.slide[:, j, 1]) * 1e3, lw=1.0, label=n)
        ax1.set_ylabel("normal load N [N]")
        ax1.axhline(0.0, color="k", lw=0.8)
        ax1.legend(fontsize=8)
        ax2.set_ylabel("slide on the floor [mm]")
        ax2.set_xlabel(f"drum speed [{units.label}]")
        feet = "feet as floor contacts (Coulomb friction, lift-off)" if "Coulomb" in tr.model else "feet as linear springs"
        ax1.set_title(f"{m.name}\n{feet}; tub + cabinet linear, 12 coordinates", fontsize=9)
        _save_plot(fig, args.plot, "feet", args.svg)
    return 0


def cmd_balance(args) -> int:
    from . import balancer
    from .transient import Profile

    m = _machine(args.file)
    units = Units(args)
    devices = balancer.devices(m)
    if not devices:
        raise errors.ArgumentError(f"{args.file}: the machine has no [[balancer]] devices")
    if args.ramp:
        try:
            dur, top = (float(v) for v in args.ramp.split(":"))
        except ValueError:
            raise errors.ArgumentError(f"--ramp: expected SECONDS:SPEED, got {args.ramp!r}") from None
        profile = Profile.ramp(dur, check_speeds(top, "--ramp", units.label, units.factor))
        t_end = dur
    else:
        try:
            profile = Profile.from_machine(m)
        except errors.ArgumentError:
            raise errors.ArgumentError("--ramp: the file has no [operation] profile; give --ramp SECONDS:SPEED") from None
        t_end = profile.duration
    point = _point_arg(m, args.point) or (next(iter(m.probes)) if m.probes else None)
    eff = m.balancer_efficiency(profile, t_end=t_end, probe=point)
    out = {"name": m.name, "model": eff.model, "point": eff.probe, "devices": devices,
           "efficiency_at_resonance": eff.at_resonance, "efficiency_mean": eff.mean,
           "peak_with_mm": float(eff.amplitude_with.max() * 1e3), "peak_without_mm": float(eff.amplitude_without.max() * 1e3),
           "final_angles_deg": [float(a) for a in np.degrees(eff.with_run.balancer_angles[-1]) % 360.0]}
    if args.steady:
        sp = [check_speeds(float(v), "--steady", units.label, units.factor) for v in args.steady.split(",")]
        st = m.balancer_efficiency(speeds=sp, probe=point)
        out["steady"] = {units.key("speeds"): [float(units.from_rad_s(w)) for w in st.speed],
                         "amplitude_with_mm": (st.amplitude_with * 1e3).tolist(),
                         "amplitude_without_mm": (st.amplitude_without * 1e3).tolist(),
                         "efficiency_at_resonance": st.at_resonance, "efficiency_mean": st.mean}
    if args.json:
        _emit_json(out)
    else:
        print(f"{m.name}\nSelf-balancing devices along the run-up to t = {t_end:g} s (exact large-motion model)")
        for i, dev in enumerate(devices):
            rings = ", ".join(f"R = {r[0] * 1e3:g} mm at y = {r[1] * 1e3:g} mm ({r[4]} x {r[2]:g} kg)" for r in dev["rings"])
            print(f"  device {i}: {dev['kind']}, {rings}")
        print(f"  efficiency at {eff.probe} (amplitude without / with): at resonance {fmt.num(eff.at_resonance, 3)}, "
              f"mean over the run {fmt.num(eff.mean, 3)}")
        print(f"  peak amplitude {fmt.num(out['peak_without_mm'], 3)} mm without, {fmt.num(out['peak_with_mm'], 3)} mm with")
        print("  final angles on the drum: " + ", ".join(f"{a:.1f} deg" for a in out["final_angles_deg"]))
        if args.steady:
            stt = out["steady"]
            for w, a1, a0 in zip(stt[units.key("speeds")], stt["amplitude_with_mm"], stt["amplitude_without_mm"]):
                print(f"  steady {fmt.num(w, 1)} {units.label}: {fmt.num(a0, 3)} mm without, {fmt.num(a1, 3)} mm with")
            print(f"  steady efficiency: at resonance {fmt.num(stt['efficiency_at_resonance'], 3)}, mean {fmt.num(stt['efficiency_mean'], 3)}")
    if args.plot:
        _save_plot(eff.plot(), args.plot, "balancer_envelopes", args.svg)
        _save_plot(balancer.plot_angles(eff.with_run, devices), args.plot, "balancer_angles", args.svg)
    return 0


def cmd_walking(args) -> int:
    m = _machine(args.file)
    if not m.has_cabinet:
        raise errors.ArgumentError(f"{args.file}: the machine has no [cabinet] on [[foot]] entries; walking needs them")
    units = Units(args)
    w = _speeds(args, m, units, n_default=400)
    wk = m.walking(w)
    if args.json:
        out = {"name": m.name, **wk.to_dict()}
        out[units.key("speeds")] = [float(v) for v in units.from_rad_s(wk.speeds)]
        _emit_json(out)
    else:
        print(m.name)
        print(wk.table())
    if args.plot:
        _save_plot(wk.plot(), args.plot, "walking", args.svg)
    return 0


def cmd_audit(args) -> int:
    m = _machine(args.file)
    au = m.audit(friction=args.friction)
    if args.json:
        _emit_json({**au.to_json(), "friction": au.friction})
    else:
        if au.friction:
            print(f"(friction dampers {au.friction})")
        print(au.summary())
    if args.plot:
        _save_plot(au.plot(), args.plot, "audit", args.svg)
    return 0 if all(r.passed for r in au.rules) or not args.strict else 1


def _parse_range(spec, what):
    if "=" not in spec:
        raise errors.ArgumentError(f"{what}: expected PATH=LO:HI, got {spec!r}")
    path, rng = spec.split("=", 1)
    try:
        lo, hi = (float(v) for v in rng.split(":"))
    except ValueError:
        raise errors.ArgumentError(f"{what}: expected PATH=LO:HI with numbers, got {spec!r}") from None
    return path.strip(), (lo, hi)


def cmd_optimize(args) -> int:
    from .optimize import optimize

    m = _machine(args.file)
    if not args.vary:
        raise errors.ArgumentError("--vary: give at least one PATH=LO:HI, e.g. --vary 'spring[*].angle_deg=60:85'")
    vary = dict(_parse_range(v, "--vary") for v in args.vary)
    res = optimize(m, vary=vary, objective=args.objective, seed=args.seed, maxiter=args.maxiter)
    if args.json:
        _emit_json(res.to_json())
    else:
        print(res.summary())
    if args.output:
        Path(args.output).parent.mkdir(parents=True, exist_ok=True)
        Path(args.output).write_text(res.machine.to_toml())
        if not args.json:
            print(f"\noptimised machine written to {args.output}")
    if args.plot:
        _save_plot(res.plot(), args.plot, "optimize", args.svg)
    return 0


def _parse_dist(spec):
    if "=" not in spec:
        raise errors.ArgumentError(f"--vary: expected PATH=DIST(ARGS), e.g. 'unbalance[0].amount=uniform(0,0.3)', got {spec!r}")
    path, dist = spec.split("=", 1)
    dist = dist.strip()
    if "(" not in dist or not dist.endswith(")"):
        raise errors.ArgumentError(f"--vary: distribution must look like name(a,b), got {dist!r}")
    name, argstr = dist[:-1].split("(", 1)
    try:
        vals = [float(v) for v in argstr.split(",") if v.strip()]
    except ValueError:
        raise errors.ArgumentError(f"--vary: distribution arguments must be numbers, got {dist!r}") from None
    if name.strip() == "choice":
        return path.strip(), ("choice", vals)
    return path.strip(), (name.strip(), *vals)


def cmd_montecarlo(args) -> int:
    m = _machine(args.file)
    units = Units(args)
    if not args.vary:
        raise errors.ArgumentError("--vary: give at least one PATH=DIST, e.g. --vary 'unbalance[0].amount=uniform(0,0.3)'")
    dists = dict(_parse_dist(v) for v in args.vary)
    speeds = _speeds(args, m, units, n_default=301)
    client = None
    if args.scheduler:
        try:
            from dask.distributed import Client
        except ImportError:
            raise errors.ArgumentError("--scheduler: needs dask; pip install \"tubdrum[dask]\"") from None
        client = Client(args.scheduler, timeout="30s")
    try:
        mc = m.monte_carlo(args.samples, dists, speeds, output=args.output or (next(iter(m.probes)) if m.probes else "q"),
                           reduce="max", seed=args.seed, client=client,
                           **({"progress": not args.quiet and sys.stderr.isatty()} if client is not None else {}))
    finally:
        if client is not None:
            client.close()
    vals = np.asarray(mc.values)
    pct = {p: np.percentile(vals, p, axis=0) for p in (5, 50, 95, 99)}
    model = "harmonic-balance" if m.has_friction else "linear"  # the sweep engine's "auto"
    out = {"name": m.name, "model": model, "samples": args.samples, "seed": args.seed,
           "percentiles_mm": {str(p): _mm(v).tolist() for p, v in pct.items()}}
    if args.limit_mm is not None:
        out["limit_mm"] = args.limit_mm
        out["exceed_probability"] = np.asarray(mc.exceed_probability(args.limit_mm * 1e-3)).tolist()
    if args.json:
        _emit_json(out)
    else:
        print(f"{m.name}\nMonte Carlo: {args.samples} samples, seed {args.seed}, peak 0-peak amplitude over the speed range "
              f"({model})")
        cols = "xyz" if vals.shape[1] == 3 else ["x", "y", "z", "α", "β", "γ"]
        print("  percentile " + "".join(f"{c:>10}" for c in cols) + "   (mm or mrad)")
        for p, v in pct.items():
            print(f"  {p:>9}% " + "".join(f"{x:10.3f}" for x in _mm(v)))
        if args.limit_mm is not None:
            pr = out["exceed_probability"]
            print(f"  P(amplitude > {args.limit_mm:g} mm): " + ", ".join(f"{c} {x:.4f}" for c, x in zip(cols, np.atleast_1d(pr))))
    return 0


def cmd_paper(args) -> int:
    from .paper import run_studies

    m = None if args.file in (None, "reference") else _machine(args.file)
    outdir = Path(args.output)
    res = run_studies(outdir, machine=m, source=None if m is None else os.path.abspath(args.file))
    if args.json:
        _emit_json({"output_dir": str(outdir), **res})
    else:
        geo = "the geometry is assumed" if res["reference"] else "the geometry is the scenario's"
        print(f"The paper's studies on {res['machine']} (paper projection; {geo}, see geometry.txt)")
        print(f"written to {outdir}/ ({len(res['files'])} files):")
        for p in res["files"]:
            print(f"  {p}")
        print("findings:")

        def short(v):
            if isinstance(v, float):
                return f"{v:.4g}"
            if isinstance(v, (list, tuple)):
                return "[" + ", ".join(short(x) for x in v) + "]"
            return str(v)

        for k, v in res["findings"].items():
            print(f"  {k}: {short(v)}")
    return 0


def cmd_report(args) -> int:
    from .report import write_report

    m = _machine(args.file)
    path = write_report(m, args.output, force=args.force, progress=not args.quiet and sys.stderr.isatty(), svg=args.svg)
    if args.json:
        _emit_json({"report_html": str(path)})
    else:
        print(f"report written to {path}")
    return 0


def cmd_demo(args) -> int:
    from .report import demo_summary, write_report

    m = _machine(None)
    summary = demo_summary(m)
    outdir = Path(args.output)
    path = write_report(m, outdir, force=True, progress=not args.quiet and sys.stderr.isatty(), svg=False)
    summary["report_html"] = str(path)
    summary["hanging"] = _demo_hanging()
    if args.json:
        _emit_json(summary)
        return 0
    print(summary["text"])
    print(summary["hanging"]["text"])
    print(f"\nreport: {path}")
    return 0


def _demo_hanging() -> dict:
    """The same machine hanging on its springs under gravity: the static equilibrium, the frequencies
    about it, and its run-up in the linear and the exact large-motion model."""
    from .machine import shipped_machine
    from .transient import Profile

    h = shipped_machine("hanging")
    st = h.static_equilibrium()
    f = h.undamped_modes().frequencies_hz
    p = Profile.from_machine(h)
    lin = h.simulate(p, p.duration, model="linear")
    nl = h.simulate(p, p.duration, t_eval=lin.t, model="nonlinear", rtol=1e-7)
    probe = next(iter(h.probes))
    el, en = lin.envelope(probe), nl.envelope(probe)
    tensions = [float(t) for t in st.tensions if np.isfinite(t)]
    text = (f"\nthe same machine hanging under gravity (tubdrum check hanging):\n"
            f"  sag {fmt.num(st.sag * 1e3, 1)} mm, spring tensions {', '.join(fmt.num(t, 1) for t in tensions)} N\n"
            f"  natural frequencies about the static equilibrium: {', '.join(fmt.num(v, 2) for v in f)} Hz\n"
            f"  run-up peak at {probe}: {fmt.num(el.peak * 1e3, 2)} mm (linear model), "
            f"{fmt.num(en.peak * 1e3, 2)} mm (exact large-motion model)")
    return {"sag_m": float(st.sag), "tensions_n": tensions, "natural_frequencies_hz": f.tolist(),
            "runup_peak_linear_m": float(el.peak), "runup_peak_nonlinear_m": float(en.peak), "text": text}


# ----------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    import tubdrum

    p = argparse.ArgumentParser(
        prog="tubdrum",
        description="Vibration of horizontal-axis drum machines (washing machines, washer-extractors, centrifuges):\n"
                    "natural and gyroscopic modes, Campbell diagrams and critical speeds, unbalance response at any\n"
                    "point and every support, run-ups through resonance, the paper's layout audit and studies.",
        epilog="examples:\n  tubdrum demo\n  tubdrum check my_machine.toml\n  tubdrum frf my_machine.toml --speeds 0:1400:701 --json\n\n"
               "Use 'reference' as FILE for the shipped reference machine.",
        formatter_class=RAW,
    )
    p.add_argument("--version", action="version", version=f"tubdrum {tubdrum.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="machine-readable output (units in the keys)")
    common.add_argument("--quiet", "-q", action="store_true", help="no progress bars")
    speed_units = argparse.ArgumentParser(add_help=False)
    g = speed_units.add_mutually_exclusive_group()
    g.add_argument("--hz", action="store_true", help="speeds in Hz (default rpm)")
    g.add_argument("--rad-s", action="store_true", help="speeds in rad/s (default rpm)")
    outputs = argparse.ArgumentParser(add_help=False)
    outputs.add_argument("--csv", metavar="DIR", help="write the arrays as CSV files into DIR")
    outputs.add_argument("--plot", metavar="DIR", help="save the plot(s) as PNG into DIR")
    outputs.add_argument("--svg", action="store_true", help="also save SVG next to each PNG")
    speeds = argparse.ArgumentParser(add_help=False)
    speeds.add_argument("--speeds", metavar="START:STOP[:N]",
                        help="speed grid in the chosen unit (default: the file's [operation] speed_rpm)")

    def add(name, func, help, example, parents, file=True):
        sp = sub.add_parser(name, parents=parents, help=help, description=help,
                            epilog="example:\n  " + example, formatter_class=RAW)
        if file:
            sp.add_argument("file", help="scenario TOML file, or 'reference' for the shipped reference machine")
        sp.set_defaults(func=func)
        return sp

    d = add("demo", cmd_demo, "the reference machine: summary printed, HTML report in ./tubdrum-demo/",
            "tubdrum demo", [common], file=False)
    d.add_argument("-o", "--output", default="tubdrum-demo", help="report directory (default ./tubdrum-demo)")
    add("check", cmd_check, "validate a scenario and echo derived quantities (mass, centre of mass, stiffness centre)",
        "tubdrum check reference --json", [common])
    s = add("modes", cmd_modes, "undamped modes, and damped gyroscopic modes at --speed",
            "tubdrum modes reference --speed 1200", [common, speed_units, outputs])
    s.add_argument("--speed", type=float, help="drum speed for the gyroscopic modes (chosen unit)")
    s.add_argument("--friction", choices=["stuck", "slipping"],
                   help="friction dampers stuck (k_m in place of the slider) or slipping (default)")
    s = add("campbell", cmd_campbell, "Campbell diagram with tracked branches and critical speeds",
            "tubdrum campbell reference --speeds 0:1200:401 --plot out/", [common, speed_units, outputs, speeds])
    s.add_argument("--harmonics", default="1", help="excitation orders, e.g. 1,2 (default 1)")
    s.add_argument("--friction", choices=["stuck", "slipping"],
                   help="friction dampers stuck (k_m in place of the slider) or slipping (default)")
    s = add("frf", cmd_frf, "steady-state unbalance response at the probes and the support forces",
            "tubdrum frf reference --point 'front edge top' --ptp", [common, speed_units, outputs, speeds])
    s.add_argument("--point", help="a probe name or x,y,z in m (default: every probe)")
    s.add_argument("--ptp", action="store_true", help="peak-to-peak amplitudes (default 0-peak)")
    s.add_argument("--model", default="auto", choices=["auto", "linear", "harmonic-balance"],
                   help="linear, or harmonic-balance (friction dampers by their describing functions, continued "
                        "through folds); default auto = harmonic-balance for a machine with friction dampers")
    s.add_argument("--friction", choices=["stuck", "slipping"],
                   help="with --model linear: friction dampers stuck (k_m in place of the slider) or slipping")
    s.add_argument("--balance-harmonics", type=int, default=1, metavar="H",
                   help="harmonic balance: 1 (default) the first-harmonic balance of the linearised structure; 2 to 15 "
                        "the multi-harmonic balance of the large-motion model (exact geometry and friction loops; "
                        "about 100x slower)")
    s = add("friction", cmd_friction, "friction dampers: resonance amplitude against the force to the cabinet at "
            "1200 rpm over the friction force (harmonic balance), and the min-max optimum",
            "tubdrum friction friction --frictions 10,20,40,80,160 --plot out/", [common, speed_units, outputs, speeds])
    s.add_argument("--frictions", metavar="F1,F2,...", help="friction forces, N, of every friction damper alike "
                   "(default: 12 from a quarter to three times the file's)")
    s.add_argument("--top-speed", type=float, help="where the transmitted force is measured (chosen unit; default 1200 rpm)")
    s.add_argument("--point", help="a probe name or x,y,z in m (default: the probe 'front edge top', else the first)")
    s = add("simulate", cmd_simulate, "time integration of a run-up from rest ([operation] profile or --ramp)",
            "tubdrum simulate reference --ramp 20:1200", [common, speed_units, outputs])
    s.add_argument("--ramp", metavar="SECONDS:SPEED", help="linear ramp from rest (default: the file's profile)")
    s.add_argument("--t-end", type=float, help="end time, s (default: end of the profile)")
    s.add_argument("--method", default="auto", help="auto | dopri5 | newmark | generalized_alpha | exact")
    s.add_argument("--model", default="auto", choices=["auto", "linear", "nonlinear"],
                   help="linear (small motion) or nonlinear (exact large-motion model: finite rotations, element "
                        "geometry, gravity); default auto = linear, or nonlinear for a machine with friction dampers, "
                        "end stops or balancers")
    s.add_argument("--point", help="a probe name or x,y,z in m")
    s = add("balance", cmd_balance, "self-balancing devices ([[balancer]]): efficiency along the run-up "
            "(amplitude without / with), angle history, steady speeds", "tubdrum balance my_machine.toml --plot out/",
            [common, speed_units, outputs])
    s.add_argument("--ramp", metavar="SECONDS:SPEED", help="linear ramp from rest (default: the file's profile)")
    s.add_argument("--steady", metavar="SPEED[,SPEED...]", help="also the efficiency at these steady speeds (chosen unit)")
    s.add_argument("--point", help="a probe name or x,y,z in m (default: the first probe)")
    s = add("walking", cmd_walking, "does the cabinet walk? each foot's friction margin (slide, lift-off) and the yaw "
            "margin over a revolution, against speed", "tubdrum walking cabinet --plot out/",
            [common, speed_units, outputs, speeds])
    s = add("audit", cmd_audit, "check the paper's five layout requirements and what each miss costs",
            "tubdrum audit reference", [common, outputs])
    s.add_argument("--strict", action="store_true", help="exit 1 when a rule fails")
    s.add_argument("--friction", choices=["stuck", "slipping"],
                   help="friction dampers stuck (k_m in place of the slider) or slipping (default)")
    s = add("optimize", cmd_optimize, "optimise the suspension layout within bounds",
            "tubdrum optimize reference --vary 'spring[*].angle_deg=60:85' --vary 'damper[*].attach[1]=-0.1:0.1'",
            [common, outputs])
    s.add_argument("--vary", action="append", metavar="PATH=LO:HI", help="a parameter and its bounds (repeatable)")
    s.add_argument("--objective", default="peak_amplitude", help="peak_amplitude | top_speed_amplitude | peak_force | walking_margin (with a cabinet)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--maxiter", type=int, default=30)
    s.add_argument("-o", "--output", help="write the optimised machine as TOML to this file")
    s = add("montecarlo", cmd_montecarlo, "Monte Carlo over production tolerances and laundry unbalance",
            "tubdrum montecarlo reference --samples 10000 --vary 'unbalance[0].amount=uniform(0,0.3)' "
            "--vary 'spring[*].stiffness=normal_relative(0.1)' --limit-mm 20", [common, speed_units, speeds])
    s.add_argument("--samples", type=int, default=1000)
    s.add_argument("--vary", action="append", metavar="PATH=DIST(ARGS)",
                   help="uniform(lo,hi) | normal(mu,sd) | normal_relative(rel_sd) | choice(a,b,...) (repeatable)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--output", help="probe name or 'q' (default: the first probe)")
    s.add_argument("--limit-mm", type=float, help="report the probability of exceeding this amplitude")
    s.add_argument("--scheduler", metavar="ADDRESS", help="a dask.distributed scheduler, e.g. tcp://host:8786")
    s = add("paper", cmd_paper, "the paper's parameter studies (figures 5-11, l_c) as PNG + CSV",
            "tubdrum paper reference -o paper-figures", [common])
    s.add_argument("-o", "--output", default="tubdrum-paper", help="output directory")
    s = add("report", cmd_report, "a self-contained HTML report of the machine",
            "tubdrum report my_machine.toml -o report/", [common])
    s.add_argument("-o", "--output", required=True, help="report directory")
    s.add_argument("--force", action="store_true", help="overwrite an existing report in the directory")
    s.add_argument("--svg", action="store_true", help="also write SVG figures")
    return p


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return int(e.code) if isinstance(e.code, int) else 2
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (errors.ScenarioError, errors.ArgumentError, errors.ResourceError) as e:
        # a bad file, a bad option, or a request refused up front as too large: the input's fault
        print(f"tubdrum {args.command}: error: {e}", file=sys.stderr)
        return 2
    except errors.TubdrumError as e:
        print(f"tubdrum {args.command}: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("tubdrum: interrupted", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0
    except OSError as e:  # an output directory that cannot be written, a full disk, ...
        print(f"tubdrum {args.command}: error: {e.strerror or e}{f': {e.filename}' if e.filename else ''}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())

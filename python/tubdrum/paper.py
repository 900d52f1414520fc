"""The paper's parameter studies (Drach, Goroshko, Dwornicka; figures 5–11 and the stiffness-centre
offset l_c), reproduced on a machine in the paper's projection.

The paper does not publish its geometry. The studies run on the reference machine
(``machines/reference.toml``: paper Table 1 plus *assumed* attachment points, inertias, door
bellows and front-edge probe) with every angled spring and damper switched to
``projection = "paper"`` (K = diag(k cos χ cos φ, k cos χ |sin φ|, k sin χ cos φ); lateral stiffness
removed, as that mode allows none). Every figure title and CSV header says so, and
``geometry.txt`` lists the geometry used.

Examples
--------
>>> from tubdrum.paper import paper_machine
>>> import tubdrum
>>> paper_machine(tubdrum.reference_machine()).uses_paper_projection
True
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .units import COORDINATE_LABELS, COORDINATES, RPM_PER_RAD_S, rpm

#: y_D values of figure 6, m (the paper: 0 … y_Dmax = 90 mm).
Y_D = np.linspace(0.0, 0.09, 7)
#: Rotation angles φ of springs and dampers, degrees (figures 10 and 11: 0 … 3°).
PHI_DEG = np.linspace(0.0, 3.0, 7)
#: Stiffness-centre offsets l_c along Y studied, m.
L_C = np.linspace(-0.06, 0.09, 11)
Y_D_MAX = 0.09


def paper_machine(machine):
    """``machine`` with every spring and damper given by angles or an anchor switched to the
    paper's projection (lateral stiffness/damping removed); ``components`` elements unchanged."""
    from .machine import Machine

    d = machine.to_dict()
    for kind in ("spring", "damper"):
        for e in d.get(kind, []):
            if "angle_deg" in e or "anchor" in e:
                e["projection"] = "paper"
                e.pop("lateral_stiffness", None)
                e.pop("lateral_damping", None)
    return Machine.from_dict(d)


def angled_elements(machine) -> list[str]:
    """Paths (``spring[i]``, ``damper[i]``) of the elements given by angles: the ones the paper
    rotates by φ."""
    d = machine.to_dict()
    return [f"{k}[{i}]" for k in ("spring", "damper") for i, e in enumerate(d.get(k, [])) if "angle_deg" in e]


def stiffness_center_y(machine) -> float:
    """y of the vertical stiffness axis, m: the resultant of the vertical reactions to a unit
    vertical translation, y_c = a₃₄/a₃₃ = Σ C_z·y / Σ C_z (the paper's a₃₄; docs/theory.md, "The audit: the paper's five rules")."""
    a = machine.matrices().A
    return float(a[2, 3] / a[2, 2])


def _springs_shifted(machine, dy: float):
    """The angled springs moved along Y by ``dy`` (m): changes for ``with_changes``."""
    d = machine.to_dict()
    return {f"spring[{i}].attach[1]": float(e["attach"][1]) + dy
            for i, e in enumerate(d.get("spring", [])) if "angle_deg" in e}


def lc_changes(machine, l_c: float) -> dict:
    """Changes that shift the angled springs along Y so that the vertical stiffness axis sits at
    y = ``l_c`` (m). The offset is linear in the shift; the slope is measured on the machine."""
    y0 = stiffness_center_y(machine)
    probe = 0.01
    slope = (stiffness_center_y(machine.with_changes(_springs_shifted(machine, probe))) - y0) / probe
    if not abs(slope) > 1e-9:
        raise ValueError("moving the angled springs along Y does not move the stiffness centre")
    return _springs_shifted(machine, (l_c - y0) / slope)


def is_reference(machine) -> bool:
    """True when ``machine`` is the shipped reference machine (the same scenario, value for value)."""
    from .machine import reference_machine

    return machine.to_dict() == reference_machine().to_dict()


def _geometry_text(m, base, source: str) -> str:
    """geometry.txt: the machine the studies ran on and where it came from. Only the reference
    machine's data are described as the paper's Table 1 plus assumed geometry; any other machine's
    are the user's file, stated as such."""
    d = m.to_dict()
    ref = is_reference(base)
    if ref:
        head = ["Geometry assumed for the paper studies (the paper publishes masses, constants and angles only).",
                f"Machine: {m.name}",
                "Source: tubdrum machines/reference.toml (paper Table 1 + assumed geometry), with every angled"]
        tag = " (assumed)"
    else:
        head = ["Geometry of the machine the paper studies ran on (the user's scenario, not the paper's machine).",
                f"Machine: {m.name}",
                f"Source: {source}, with every angled"]
        tag = " (from the scenario)"
    unb = m._info["unbalances"]  # (U kg m, axial m, phase rad) as resolved by the core
    if unb:
        u_text = "; ".join(f"U = {u * 1e3:.4g} g m at y = {y * 1e3:.4g} mm, phase {np.degrees(ph):.4g} deg" for u, y, ph in unb)
    else:
        u_text = "none"
    if ref:
        u_text += " (U = m2 e = 12.5 kg x 14.8 mm; plane follows drum.center = y_D)"
    lines = head + [
        "spring and damper in projection = \"paper\" (K = diag(k cos chi cos phi, k cos chi |sin phi|,",
        "k sin chi cos phi)), lateral stiffness removed. Components elements (door bellows) unchanged.",
        "",
        f"tub: mass {d['tub']['mass']} kg, inertia {d['tub']['inertia']} kg m^2{tag}",
        f"drum: mass {d['drum']['mass']} kg, inertia {d['drum'].get('inertia')} kg m^2{tag}, axis {d['drum'].get('axis', [0, 0])} m",
        f"unbalance: {u_text}",
    ]
    for kind in ("spring", "damper"):
        for i, e in enumerate(d.get(kind, [])):
            what = {k: v for k, v in e.items() if k != "name"}
            lines.append(f"{kind}[{i}] {e.get('name', '')}: {what}")
    for p in d.get("probe", []):
        lines.append(f"probe {p.get('name', '')!r}: {p['point']} m" + (" (assumed front edge of the tub)" if ref else ""))
    lines.append(f"stiffness centre (vertical axis) y_c = {stiffness_center_y(m) * 1e3:.2f} mm from the tub's centre of mass")
    return "\n".join(lines) + "\n"


def _speed_axis(ax, lo, hi):
    """A logarithmic rpm axis: the resonances (tens of rpm) and the spin range both readable."""
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    ticks = [t for t in (20, 30, 50, 100, 200, 300, 500, 800, 1200, 1600) if lo <= t <= hi]
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("drum speed [rpm] (log scale)", fontsize=9)


def _csv(path: Path, header: str, columns: dict[str, np.ndarray]):
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    np.savetxt(path, data, delimiter=",", header=header + "\n" + ",".join(names), comments="# ", fmt="%.9g")
    return path


def run_studies(outdir, machine=None, n_speeds: int = 600, source: str | None = None) -> dict:
    """Runs the paper's studies and writes PNG plots and CSV tables into ``outdir``.

    ``machine``: the machine to study (default: the reference machine); it is switched to the
    paper projection first. Returns a dict with the written files and the key findings (each a
    number or a bool, as also written to ``findings.json``).

    Files: fig05_lateral, fig06_longitudinal_yD, fig07_all_yD0, fig08_all_yD90,
    fig10_vertical_rotation, fig11_longitudinal_rotation (.png and .csv), lc_study (.png, .csv),
    geometry.txt, findings.json.
    """
    from . import plotting
    from .machine import reference_machine

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    base = machine if machine is not None else reference_machine()
    ref = is_reference(base)
    m = paper_machine(base)
    note = "paper projection, assumed geometry (geometry.txt)" if ref else "paper projection, the scenario's geometry (geometry.txt)"
    short = m.name.split(" (")[0]
    name = f"{short}: {note}"
    lo, hi = m.speed_range_rpm
    n_rpm = np.linspace(max(lo, 20.0), hi, int(n_speeds))
    w = rpm(n_rpm)
    w_top = rpm(hi)
    probe = "front edge top" if "front edge top" in m.probes else (next(iter(m.probes)) if m.probes else None)
    files: list[str] = []
    findings: dict = {"geometry": ("assumed (the paper does not publish it); see geometry.txt" if ref
                                   else f"the scenario's ({source or 'a machine given as an argument'}); see geometry.txt"),
                      "projection": "paper"}
    (out / "geometry.txt").write_text(_geometry_text(m, base, source or "a machine given as an argument"), encoding="utf-8")
    files.append(str(out / "geometry.txt"))
    header = f"{name}; speeds in rpm; amplitudes 0-peak in mm (translations) and mrad (rotations)"

    def at_yd(yd):
        return m.with_changes({"drum.center": float(yd)})

    # ---------------------------------------------------------------- figure 5: lateral response
    r0 = at_yd(0.0).unbalance_response(w)
    fig, ax = plotting.new_figure(1, 1)
    for j, lab in ((0, "x (lateral)"), (2, "z (vertical)")):
        ax.plot(n_rpm, np.abs(r0.q[:, j]) * 1e3, color=plotting.COORD_COLORS[COORDINATES[j]], lw=1.5, label=f"tub {lab}")
    if probe:
        fe = np.abs(r0.at(probe)) * 1e3
        ax.plot(n_rpm, fe[:, 0], "--", color=plotting.COORD_COLORS["x"], lw=1.0, label=f"{probe}: x")
        ax.plot(n_rpm, fe[:, 2], "--", color=plotting.COORD_COLORS["z"], lw=1.0, label=f"{probe}: z")
    _speed_axis(ax, n_rpm[0], n_rpm[-1])
    ax.set_ylabel("amplitude, 0-peak [mm]", fontsize=9)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    plotting.title(fig, name, "Fig. 5: transverse response to the static unbalance (y_D = 0)")
    files.append(str(plotting.save(fig, out / "fig05_lateral.png")))
    cols = {"speed_rpm": n_rpm, "x_mm": np.abs(r0.q[:, 0]) * 1e3, "z_mm": np.abs(r0.q[:, 2]) * 1e3}
    files.append(str(_csv(out / "fig05_lateral.csv", header + "; y_D = 0", cols)))
    findings["fig05_peak_x_mm"] = float(np.abs(r0.q[:, 0]).max() * 1e3)
    findings["fig05_peak_z_mm"] = float(np.abs(r0.q[:, 2]).max() * 1e3)

    # ---------------------------------------------------------------- figure 6: y for y_D = 0 … 90 mm
    fig, ax = plotting.new_figure(1, 1)
    cols = {"speed_rpm": n_rpm}
    peaks = {"y": [], "alpha": [], "gamma": []}
    lateral_top = []
    curves = {}
    for k, yd in enumerate(Y_D):
        r = at_yd(yd).unbalance_response(w)
        curves[yd] = r
        a = np.abs(r.q)
        ax.plot(n_rpm, a[:, 1] * 1e3, color=plotting.COLORS[k % len(plotting.COLORS)], lw=1.4, label=f"y_D = {yd * 1e3:.0f} mm")
        cols[f"y_mm_yD{yd * 1e3:.0f}"] = a[:, 1] * 1e3
        for c in peaks:
            peaks[c].append(float(a[:, COORDINATES.index(c)].max()))
        top = np.abs(at_yd(yd).unbalance_response([w_top]).q[0])
        lateral_top.append((float(top[0]), float(top[2])))
    _speed_axis(ax, n_rpm[0], n_rpm[-1])
    ax.set_ylabel("longitudinal amplitude y, 0-peak [mm]", fontsize=9)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    plotting.title(fig, name, "Fig. 6: longitudinal response for drum load position y_D = 0 … 90 mm")
    files.append(str(plotting.save(fig, out / "fig06_longitudinal_yD.png")))
    files.append(str(_csv(out / "fig06_longitudinal_yD.csv", header + "; drum.center = y_D, unbalance plane follows", cols)))
    findings["fig06_y_D_mm"] = [float(v * 1e3) for v in Y_D]
    findings["fig06_peak_y_mm"] = [v * 1e3 for v in peaks["y"]]
    findings["fig06_peak_alpha_mrad"] = [v * 1e3 for v in peaks["alpha"]]
    findings["fig06_peak_gamma_mrad"] = [v * 1e3 for v in peaks["gamma"]]
    findings["fig06_monotonic_y_alpha_gamma"] = bool(all(np.all(np.diff(peaks[c]) > 0) for c in peaks))
    lt = np.array(lateral_top)
    change = np.abs(lt / lt[0] - 1.0).max(axis=0)
    findings[f"fig06_lateral_change_at_{hi:.0f}rpm_x_z"] = [float(change[0]), float(change[1])]

    # ---------------------------------------------------------------- figures 7–8: all coordinates
    for fig_no, yd in ((7, 0.0), (8, Y_D_MAX)):
        r = curves.get(yd) or at_yd(yd).unbalance_response(w)
        fig, ax = plotting.new_figure(2, 1, sharex=True, height=5.8)
        cols = {"speed_rpm": n_rpm}
        for j, c in enumerate(COORDINATES):
            a = np.abs(r.q[:, j]) * 1e3
            axis = ax[0] if j < 3 else ax[1]
            axis.plot(n_rpm, a, color=plotting.COORD_COLORS[c], lw=1.4, label=COORDINATE_LABELS[j])
            cols[f"{c}_{'mm' if j < 3 else 'mrad'}"] = a
        ax[0].set_ylabel("translation, 0-peak [mm]", fontsize=9)
        ax[1].set_ylabel("rotation, 0-peak [mrad]", fontsize=9)
        _speed_axis(ax[1], n_rpm[0], n_rpm[-1])
        for a_ in ax:
            a_.set_ylim(bottom=0)
            a_.legend(fontsize=8, ncol=3)
        plotting.title(fig, name, f"Fig. {fig_no}: all coordinates at y_D = {yd * 1e3:.0f} mm")
        stem = f"fig0{fig_no}_all_yD{yd * 1e3:.0f}"
        files.append(str(plotting.save(fig, out / f"{stem}.png")))
        files.append(str(_csv(out / f"{stem}.csv", header + f"; y_D = {yd * 1e3:.0f} mm", cols)))

    # ---------------------------------------------------------------- figures 10–11: rotation φ
    mm = at_yd(Y_D_MAX)
    elems = angled_elements(mm)
    rows = [{f"{e}.rotation_deg": float(p) for e in elems} for p in PHI_DEG]
    out_pt = probe or "q"
    full = mm.sweep(rows, w, output=out_pt, reduce=None)
    fullq = mm.sweep(rows, w, output="q", reduce=None)
    fig, ax = plotting.new_figure(1, 1)
    cols = {"speed_rpm": n_rpm}
    for k, p in enumerate(PHI_DEG):
        a = np.abs(full.values[k, :, 2]) * 1e3
        ax.plot(n_rpm, a, color=plotting.COLORS[k % len(plotting.COLORS)], lw=1.3, label=f"φ = {p:.1f}°")
        cols[f"z_mm_phi{p:.1f}"] = a
        cols[f"tub_z_mm_phi{p:.1f}"] = np.abs(fullq.values[k, :, 2]) * 1e3
    _speed_axis(ax, n_rpm[0], n_rpm[-1])
    ax.set_ylabel(f"vertical amplitude z at {out_pt}, 0-peak [mm]", fontsize=9)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8, ncol=2)
    plotting.title(fig, name, f"Fig. 10: vertical response, springs and dampers rotated φ = 0 … 3° (y_D = {Y_D_MAX * 1e3:.0f} mm)")
    files.append(str(plotting.save(fig, out / "fig10_vertical_rotation.png")))
    files.append(str(_csv(out / "fig10_vertical_rotation.csv", header + f"; y_D = 90 mm; rotated: {', '.join(elems)}", cols)))
    zmax = np.abs(full.values[:, :, 2]).max(axis=1)
    findings["fig10_peak_front_z_mm"] = [float(v * 1e3) for v in zmax]
    findings["fig10_peak_tub_z_mm"] = [float(v * 1e3) for v in np.abs(fullq.values[:, :, 2]).max(axis=1)]

    ylong = np.abs(full.values[:, :, 1]) * 1e3
    fig, ax = plotting.new_figure(1, 2, width=11.0, height=4.4)
    rel = (ylong / ylong[0][None, :] - 1.0) * 100.0
    lim = float(np.abs(rel).max()) or 1.0
    im = ax[0].pcolormesh(n_rpm, PHI_DEG, rel, shading="auto", cmap="RdBu_r", vmin=-lim, vmax=lim)
    fig.colorbar(im, ax=ax[0], label="change of y amplitude vs φ = 0 [%]")
    _speed_axis(ax[0], n_rpm[0], n_rpm[-1])
    ax[0].set_ylabel("rotation φ of springs and dampers [deg]", fontsize=9)
    ax[0].grid(False)
    for k, p in enumerate(PHI_DEG):
        ax[1].plot(n_rpm, ylong[k], color=plotting.COLORS[k % len(plotting.COLORS)], lw=1.2, label=f"φ = {p:.1f}°")
    _speed_axis(ax[1], n_rpm[0], n_rpm[-1])
    ax[1].set_ylabel(f"y amplitude at {out_pt}, 0-peak [mm]", fontsize=9)
    ax[1].set_ylim(bottom=0)
    ax[1].legend(fontsize=7, ncol=2)
    plotting.title(fig, name, f"Fig. 11: longitudinal response at {out_pt} against rotation φ and speed (y_D = 90 mm)")
    files.append(str(plotting.save(fig, out / "fig11_longitudinal_rotation.png")))
    cols = {"speed_rpm": n_rpm}
    for k, p in enumerate(PHI_DEG):
        cols[f"y_mm_phi{p:.1f}"] = ylong[k]
    files.append(str(_csv(out / "fig11_longitudinal_rotation.csv", header + f"; y_D = 90 mm; point {out_pt}", cols)))
    ymax = ylong.max(axis=1)
    findings["fig11_phi_deg"] = [float(p) for p in PHI_DEG]
    findings["fig11_peak_front_y_mm"] = [float(v) for v in ymax]
    findings["fig11_monotonic"] = bool(np.all(np.diff(ymax) > 0))

    # ---------------------------------------------------------------- l_c: stiffness centre offset
    fig, ax = plotting.new_figure(1, 2, width=10.5, height=4.2)
    cols = {"l_c_mm": L_C * 1e3}
    for k, yd in enumerate((0.0, Y_D_MAX)):
        mv = at_yd(yd)
        rows = [lc_changes(mv, float(lc)) for lc in L_C]
        sw = mv.sweep(rows, w, output="q", reduce="max")
        for c, style in (("alpha", "-o"), ("gamma", "-s"), ("beta", "-^")):
            j = COORDINATES.index(c)
            v = sw.values[:, j] * 1e3
            ax[0].plot(L_C * 1e3, v, style, ms=3, lw=1.2, color=plotting.COORD_COLORS[c],
                       alpha=1.0 if k == 0 else 0.55, label=f"{COORDINATE_LABELS[j]}, y_D = {yd * 1e3:.0f} mm")
            cols[f"peak_{c}_mrad_yD{yd * 1e3:.0f}"] = v
        if k == 0:
            findings["lc_mm"] = [float(v * 1e3) for v in L_C]
            findings["lc_peak_alpha_mrad_yD0"] = [float(v) for v in sw.values[:, 3] * 1e3]
            findings["lc_peak_gamma_mrad_yD0"] = [float(v) for v in sw.values[:, 5] * 1e3]
        else:
            findings["lc_peak_alpha_mrad_yD90"] = [float(v) for v in sw.values[:, 3] * 1e3]
            findings["lc_peak_gamma_mrad_yD90"] = [float(v) for v in sw.values[:, 5] * 1e3]
    ax[0].axvline(0.0, color="#7f8c8d", lw=0.7)
    ax[0].set_xlabel("stiffness-centre offset l_c along Y [mm]", fontsize=9)
    ax[0].set_ylabel("peak rotation over the speed range, 0-peak [mrad]", fontsize=9)
    ax[0].set_ylim(bottom=0)
    ax[0].legend(fontsize=7, ncol=2)
    m0 = at_yd(0.0)
    for k, lc in enumerate((0.0, 0.03, 0.06, 0.09)):
        r = m0.with_changes(lc_changes(m0, lc)).unbalance_response(w)
        ax[1].plot(n_rpm, np.abs(r.q[:, 3]) * 1e3, color=plotting.COLORS[k], lw=1.3, label=f"α, l_c = {lc * 1e3:.0f} mm")
    _speed_axis(ax[1], n_rpm[0], n_rpm[-1])
    ax[1].set_ylabel("α amplitude, 0-peak [mrad] (y_D = 0)", fontsize=9)
    ax[1].set_ylim(bottom=0)
    ax[1].legend(fontsize=7)
    plotting.title(fig, name, "Stiffness centre off the centre of mass along Y (angled springs shifted)")
    files.append(str(plotting.save(fig, out / "lc_study.png")))
    files.append(str(_csv(out / "lc_study.csv", f"{name}; peaks over {lo:.0f}-{hi:.0f} rpm in mrad; l_c = y of the vertical stiffness axis", cols)))

    (out / "findings.json").write_text(json.dumps(findings, indent=2), encoding="utf-8")
    files.append(str(out / "findings.json"))
    return {"files": files, "findings": findings, "machine": m.name, "speeds_rpm": (float(n_rpm[0]), float(n_rpm[-1])),
            "reference": ref}


__all__ = ["run_studies", "paper_machine", "lc_changes", "stiffness_center_y", "angled_elements", "is_reference"]
